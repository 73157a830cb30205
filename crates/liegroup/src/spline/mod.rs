//! Uniform cumulative cubic B-splines on a Lie group (SO(3), SE(3)) with analytic body
//! velocity and acceleration.
//!
//! # Definition
//! Control points P₀ … P_{n−1} (n ≥ 4) sit on uniform knots of spacing `dt` (s). On segment
//! i ∈ {0, …, n−4}, with u ∈ [0, 1] the normalised time, the curve is the cumulative form of
//! Kim, Kim & Shin (SIGGRAPH 1995):
//!
//! X(u) = P_i ∏_{j=1..3} exp(B̃_j(u) d_j),  d_j = log(P_{i+j−1}⁻¹ P_{i+j}),
//!
//! with the cumulative basis of the uniform cubic B-spline (the bottom three rows of Sophus's
//! matrix C, times [1, u, u², u³]ᵀ):
//!
//! B̃₁ = (5 + 3u − 3u² + u³)/6,  B̃₂ = (1 + 3u + 3u² − 2u³)/6,  B̃₃ = u³/6.
//!
//! Each B̃_j is the sum of the ordinary cubic B-spline weights b_j + … + b₃, so on an abelian
//! group (pure translations in SE(3)) the curve is the ordinary cubic B-spline
//! Σ b_k(u) P_{i+k}; on any group it is C² and passes near, not through, the control points.
//! Consecutive control points must differ by a rotation of less than π for d_j to be
//! well defined (at exactly π the direction is the one `log` picks).
//!
//! # Time
//! Segment i covers t ∈ [t0 + i·dt, t0 + (i+1)·dt], so the domain is
//! [t0, t0 + (n−3)·dt] (both ends included) and control point k "belongs" to time
//! t0 + (k−1)·dt. On a one-parameter subgroup, P_k = exp(k ξ), the curve is exactly
//! X(t) = exp(((t − t0)/dt + 1) ξ), with constant body velocity ξ/dt.
//!
//! # Derivatives
//! The body velocity ω = (X⁻¹Ẋ)^∨ and its derivative ω̇ (for SE(3) the body twist (v, ω)
//! and its derivative, translation first) follow the O(k) recursion of Sommer, Demmel,
//! Usenko et al., "Efficient derivative computation for cumulative B-splines on Lie
//! groups" (CVPR 2020), with A_j = exp(B̃_j d_j), ω₀ = ω̇₀ = 0:
//!
//! ω_j = Ad(A_j⁻¹) ω_{j−1} + B̃′_j d_j,
//! ω̇_j = Ad(A_j⁻¹) ω̇_{j−1} + B̃″_j d_j + [ω_j, B̃′_j d_j],
//!
//! where [a, b] = ad_a b is [`LieGroup::bracket`]. The bracket sign follows from
//! d/du (A⁻¹ W A) = [A⁻¹ W A, A⁻¹ A′] and [B̃′d, B̃′d] = 0. Derivatives with respect to u are
//! divided by dt and dt² to give physical time (rad/s, rad/s², and m/s, m/s² for the
//! translational part of SE(3)).
//!
//! # Building a spline
//! * [`CubicBSpline::new`] from control points;
//! * [`CubicBSpline::interpolate_keys`] through poses at uniform times (natural end
//!   conditions, Newton on the control points), in `interpolate.rs`;
//! * [`CubicBSpline::fit`] by least squares to timed samples (Levenberg–Marquardt), in
//!   `fit.rs`.
//!
//! Evaluation uses only the [`LieGroup`] trait; the two fitting functions also need the
//! tangent to be an nalgebra vector `SVector<f64, DOF>` (true of SO(3) and SE(3)) for their
//! Jacobians.

use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::error::LieError;
use crate::group::LieGroup;

mod fit;
mod interpolate;

/// Minimum number of control points of a cubic B-spline.
const MIN_CONTROL_POINTS: usize = 4;

/// A pose of a spline with its body velocity and body acceleration.
///
/// For SO(3) `velocity` is the body angular velocity ω (rad/s) with Ṙ = R ω^, and
/// `acceleration` is ω̇ (rad/s²). For SE(3) they are the body twist (v, ω) with
/// Ẋ = X (v, ω)^ (m/s, rad/s; translation first, v = Rᵀṫ) and its time derivative.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(bound(
    serialize = "G: Serialize, G::Tangent: Serialize",
    deserialize = "G: Deserialize<'de>, G::Tangent: Deserialize<'de>"
))]
pub struct SplineSample<G: LieGroup> {
    /// The pose X(t).
    pub pose: G,
    /// Body velocity (X⁻¹Ẋ)^∨ in physical time.
    pub velocity: G::Tangent,
    /// Time derivative of the body velocity.
    pub acceleration: G::Tangent,
}

/// A uniform cumulative cubic B-spline on the group `G`; see the [module docs](self) for the
/// definition, the domain and the derivative recursion.
///
/// The increments d_k = log(P_k⁻¹ P_{k+1}) are computed once at construction, so an
/// evaluation costs three `exp`, three compositions and a few adjoint actions, and
/// allocates nothing. Serialised as `{ t0, dt, control_points }`; deserialising validates
/// as [`CubicBSpline::new`].
///
/// # Example
/// Control points on the one-parameter subgroup exp(k ξ), ξ = 0.1 rad about z, knots every
/// 0.5 s from t0 = 0: the curve is exp(((t − t0)/dt + 1) ξ), here a rotation of 0.15 rad at
/// t = 0.25 s, turning at 0.1/0.5 = 0.2 rad/s without acceleration.
///
/// ```
/// use liegroup::{SO3, spline::CubicBSpline};
/// use nalgebra::Vector3;
/// let xi = Vector3::new(0.0, 0.0, 0.1);
/// let points: Vec<SO3> = (0..5).map(|k| SO3::exp(&(xi * k as f64))).collect();
/// let spline = CubicBSpline::new(0.0, 0.5, points).unwrap();
/// assert_eq!((spline.start_time(), spline.end_time()), (0.0, 1.0));
/// let s = spline.evaluate(0.25).unwrap();
/// assert!((s.pose.log() - Vector3::new(0.0, 0.0, 0.15)).norm() < 1e-15);
/// assert!((s.velocity - Vector3::new(0.0, 0.0, 0.2)).norm() < 1e-15);
/// assert!(s.acceleration.norm() < 1e-15);
/// assert!(spline.evaluate(1.5).is_err()); // outside [0, 1]
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct CubicBSpline<G: LieGroup> {
    /// Start of the domain (s): the time of u = 0 on segment 0.
    t0: f64,
    /// Knot spacing (s), > 0.
    dt: f64,
    /// Control points P₀ … P_{n−1}, n ≥ 4.
    control_points: Vec<G>,
    /// d_k = log(P_k⁻¹ P_{k+1}), k = 0 … n−2.
    increments: Vec<G::Tangent>,
}

/// Cumulative basis B̃_j(u) (j = 1, 2, 3) and its first and second derivatives in u.
#[inline]
fn cumulative_basis(u: f64) -> ([f64; 3], [f64; 3], [f64; 3]) {
    let u2 = u * u;
    let u3 = u2 * u;
    let one_minus = 1.0 - u;
    (
        [
            (5.0 + 3.0 * u - 3.0 * u2 + u3) * (1.0 / 6.0),
            (1.0 + 3.0 * u + 3.0 * u2 - 2.0 * u3) * (1.0 / 6.0),
            u3 * (1.0 / 6.0),
        ],
        [0.5 * one_minus * one_minus, 0.5 + u - u2, 0.5 * u2],
        [-one_minus, 1.0 - 2.0 * u, u],
    )
}

/// Checks the time grid of a spline; `t0` must be finite and `dt` finite and > 0.
fn check_grid(t0: f64, dt: f64) -> Result<(), LieError> {
    if !t0.is_finite() {
        return Err(LieError::NonFinite {
            what: "spline start time t0 (s)".to_owned(),
            value: t0,
        });
    }
    if !dt.is_finite() {
        return Err(LieError::NonFinite {
            what: "spline knot spacing dt (s)".to_owned(),
            value: dt,
        });
    }
    if dt <= 0.0 {
        return Err(LieError::InvalidParameter {
            name: "dt",
            value: dt,
            requirement: "> 0 s",
        });
    }
    Ok(())
}

impl<G: LieGroup> CubicBSpline<G> {
    /// Builds a spline from its control points.
    ///
    /// # Arguments
    /// * `t0` - start of the domain (s), the time at which segment 0 begins.
    /// * `dt` - knot spacing (s).
    /// * `control_points` - P₀ … P_{n−1}, n ≥ 4; valid (finite) group elements, as every
    ///   checked constructor of [`crate::SO3`] and [`crate::SE3`] guarantees.
    ///
    /// # Returns
    /// A spline defined on [t0, t0 + (n−3)·dt].
    ///
    /// # Errors
    /// * [`LieError::NonFinite`] if `t0` or `dt` is NaN or ±∞;
    /// * [`LieError::InvalidParameter`] if `dt` ≤ 0, or if the end time overflows;
    /// * [`LieError::TooFewPoints`] for fewer than 4 control points.
    pub fn new(t0: f64, dt: f64, control_points: Vec<G>) -> Result<Self, LieError> {
        check_grid(t0, dt)?;
        let n = control_points.len();
        if n < MIN_CONTROL_POINTS {
            return Err(LieError::TooFewPoints {
                what: "control points",
                needed: MIN_CONTROL_POINTS,
                got: n,
            });
        }
        // n − 3 is far below 2⁵³ for any Vec, so the conversion is exact
        let end = t0 + (n - 3) as f64 * dt;
        if !end.is_finite() {
            return Err(LieError::InvalidParameter {
                name: "dt",
                value: dt,
                requirement: "small enough that the spline's end time t0 + (n − 3)·dt is finite",
            });
        }
        let increments = control_points
            .windows(2)
            .map(|w| w[0].between(&w[1]).log())
            .collect();
        Ok(Self {
            t0,
            dt,
            control_points,
            increments,
        })
    }

    /// Start of the domain (s).
    pub fn start_time(&self) -> f64 {
        self.t0
    }

    /// End of the domain (s), t0 + (n − 3)·dt; evaluating exactly here is allowed.
    pub fn end_time(&self) -> f64 {
        self.t0 + (self.control_points.len() - 3) as f64 * self.dt
    }

    /// Knot spacing (s).
    pub fn knot_spacing(&self) -> f64 {
        self.dt
    }

    /// The control points P₀ … P_{n−1}.
    pub fn control_points(&self) -> &[G] {
        &self.control_points
    }

    /// Number of segments, n − 3.
    pub fn segment_count(&self) -> usize {
        self.control_points.len() - 3
    }

    /// The segment index i and normalised time u ∈ [0, 1] of time `t` (s).
    #[inline]
    fn locate(&self, t: f64) -> Result<(usize, f64), LieError> {
        let end = self.end_time();
        // written so that NaN fails too
        if !(t >= self.t0 && t <= end) {
            return Err(LieError::OutOfDomain {
                t,
                start: self.t0,
                end,
            });
        }
        let s = (t - self.t0) / self.dt;
        let last = self.control_points.len() - 4;
        // s ≥ 0, so truncation is the floor (and cheaper than a libm call); it saturates
        // and is clamped to the last segment, where s = n − 3 lands
        let i = (s as usize).min(last);
        let u = (s - i as f64).clamp(0.0, 1.0);
        Ok((i, u))
    }

    /// The pose on segment `i` at normalised time `u` (precondition: i ≤ n − 4).
    #[inline]
    fn segment_pose(&self, i: usize, u: f64) -> G {
        let (b, _, _) = cumulative_basis(u);
        let d = &self.increments[i..i + 3];
        let mut pose = self.control_points[i];
        for j in 0..3 {
            pose = pose.compose(&G::exp(&(d[j] * b[j])));
        }
        pose
    }

    /// Pose, body velocity and acceleration on segment `i` at normalised time `u`
    /// (precondition: i ≤ n − 4).
    #[inline]
    fn segment_sample(&self, i: usize, u: f64) -> SplineSample<G> {
        let (b, db, ddb) = cumulative_basis(u);
        let d = &self.increments[i..i + 3];
        // j = 1: ω₀ = ω̇₀ = 0, and [ω₁, B̃′₁d₁] = 0
        let mut pose = self.control_points[i].compose(&G::exp(&(d[0] * b[0])));
        let mut vel = d[0] * db[0];
        let mut acc = d[0] * ddb[0];
        // j = 2, 3: carry ω and ω̇ into the frame of the next factor
        for j in 1..3 {
            let a = G::exp(&(d[j] * b[j]));
            pose = pose.compose(&a);
            let a_inv = a.inverse();
            let dv = d[j] * db[j];
            vel = a_inv.adjoint_action(&vel) + dv;
            acc = a_inv.adjoint_action(&acc) + d[j] * ddb[j] + G::bracket(&vel, &dv);
        }
        let inv_dt = 1.0 / self.dt;
        SplineSample {
            pose,
            velocity: vel * inv_dt,
            acceleration: acc * (inv_dt * inv_dt),
        }
    }

    /// The pose X(t) at time `t` (s).
    ///
    /// # Errors
    /// [`LieError::OutOfDomain`] if `t` is outside [`start_time`](Self::start_time),
    /// [`end_time`](Self::end_time)] or NaN.
    pub fn pose(&self, t: f64) -> Result<G, LieError> {
        let (i, u) = self.locate(t)?;
        Ok(self.segment_pose(i, u))
    }

    /// The pose X(t) at time `t` (s), its body velocity and its body acceleration
    /// (Sommer et al. 2020 recursion, see the [module docs](self)). Allocates nothing.
    ///
    /// # Errors
    /// [`LieError::OutOfDomain`] if `t` is outside [`start_time`](Self::start_time),
    /// [`end_time`](Self::end_time)] or NaN.
    pub fn evaluate(&self, t: f64) -> Result<SplineSample<G>, LieError> {
        let (i, u) = self.locate(t)?;
        Ok(self.segment_sample(i, u))
    }
}

/// Serialised form of a spline (borrowed, for serialising).
#[derive(Serialize)]
struct SplineRef<'a, G> {
    t0: f64,
    dt: f64,
    control_points: &'a [G],
}

/// Serialised form of a spline (owned, for deserialising).
#[derive(Deserialize)]
struct SplineOwned<G> {
    t0: f64,
    dt: f64,
    control_points: Vec<G>,
}

impl<G: LieGroup + Serialize> Serialize for CubicBSpline<G> {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        SplineRef {
            t0: self.t0,
            dt: self.dt,
            control_points: &self.control_points,
        }
        .serialize(serializer)
    }
}

impl<'de, G: LieGroup + Deserialize<'de>> Deserialize<'de> for CubicBSpline<G> {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let raw = SplineOwned::<G>::deserialize(deserializer)?;
        Self::new(raw.t0, raw.dt, raw.control_points).map_err(serde::de::Error::custom)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{SE3, SO3};
    use nalgebra::{Vector3, Vector6};

    /// Deterministic pseudo-random numbers in [-1, 1] (SplitMix64).
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> f64 {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^= z >> 31;
            (z >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        }
        fn vec3(&mut self) -> Vector3<f64> {
            Vector3::new(self.next(), self.next(), self.next())
        }
    }

    fn random_so3_spline(seed: u64, n: usize) -> CubicBSpline<SO3> {
        let mut rng = Rng(seed);
        let mut p = SO3::exp(&(rng.vec3() * 3.0));
        let mut points = vec![p];
        for _ in 1..n {
            p = p.compose(&SO3::exp(&(rng.vec3() * 0.8)));
            points.push(p);
        }
        CubicBSpline::new(-0.3, 0.07, points).unwrap()
    }

    fn random_se3_spline(seed: u64, n: usize) -> CubicBSpline<SE3> {
        let mut rng = Rng(seed);
        let mut points = Vec::new();
        let mut p = SE3::identity();
        for _ in 0..n {
            let xi = Vector6::new(
                rng.next(),
                rng.next(),
                rng.next(),
                rng.next(),
                rng.next(),
                rng.next(),
            );
            p = p.compose(&SE3::exp(&(xi * 0.8)));
            points.push(p);
        }
        CubicBSpline::new(2.0, 0.2, points).unwrap()
    }

    /// The end of segment i and the start of segment i + 1 agree in pose, velocity and
    /// acceleration (C²) to rounding.
    #[test]
    fn segments_join_c2() {
        let so3 = random_so3_spline(1, 12);
        for i in 0..so3.segment_count() - 1 {
            let (a, b) = (so3.segment_sample(i, 1.0), so3.segment_sample(i + 1, 0.0));
            assert!(
                a.pose.minus(&b.pose).norm() < 1e-14,
                "pose jump at knot {i}"
            );
            assert!((a.velocity - b.velocity).norm() < 1e-12 * a.velocity.norm());
            assert!((a.acceleration - b.acceleration).norm() < 1e-12 * a.acceleration.norm());
        }
        let se3 = random_se3_spline(2, 12);
        for i in 0..se3.segment_count() - 1 {
            let (a, b) = (se3.segment_sample(i, 1.0), se3.segment_sample(i + 1, 0.0));
            assert!(
                a.pose.minus(&b.pose).norm() < 1e-14,
                "pose jump at knot {i}"
            );
            assert!((a.velocity - b.velocity).norm() < 1e-12 * a.velocity.norm());
            assert!((a.acceleration - b.acceleration).norm() < 1e-12 * a.acceleration.norm());
        }
    }

    /// `pose` and `evaluate` give the same pose bit for bit.
    #[test]
    fn pose_matches_evaluate() {
        let s = random_so3_spline(3, 8);
        for k in 0..=100 {
            let t = s.start_time() + (s.end_time() - s.start_time()) * f64::from(k) / 100.0;
            assert_eq!(s.pose(t).unwrap(), s.evaluate(t).unwrap().pose);
        }
    }

    /// Locating the exact ends and the knots.
    #[test]
    fn locate_ends_and_knots() {
        let s = random_so3_spline(4, 7);
        assert_eq!(s.locate(s.start_time()).unwrap(), (0, 0.0));
        assert_eq!(s.locate(s.end_time()).unwrap(), (3, 1.0));
        assert!(s.locate(s.end_time() + 1e-12).is_err());
        assert!(s.locate(s.start_time() - 1e-12).is_err());
    }
}
