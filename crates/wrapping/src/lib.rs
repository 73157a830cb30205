//! Geodesic wire paths (muscles, tendons, ligaments) from an origin through via points to an
//! insertion, wrapping over sphere, cylinder (infinite or capped), capsule, ellipsoid and
//! torus obstacles: straight between contacts, a geodesic on each obstacle, locally shortest
//! overall.
//!
//! * Model: a [`WirePath`] holds [`Obstacle`]s ([`Surface`] + optional side and contact
//!   hints) and, per span between consecutive path points, the ordered obstacles it may wrap.
//!   The caller supplies the points (world, m) and the poses `world_from_obstacle`
//!   ([`liegroup::SE3`]) each time; [`WrapData`] is the reusable workspace, sized once, that
//!   also carries the warm start.
//! * Solve: [`solve_path`]. A span with one sphere, cylinder or capsule uses the closed form
//!   ([`wrap_sphere`]: tangent–great-circle arc–tangent in the plane through the centre, the
//!   eye's fast path; [`wrap_cylinder`]: the planar circle wrap of the projections with a
//!   helix, exact because the cylinder is developable; [`wrap_capsule`]: one of these when
//!   the contact stays on the cylindrical part or on one cap). Otherwise the natural-geodesic-
//!   variation Newton solver runs (Scholz et al. 2015, Simbody `CableSpan`): 4 corrections per
//!   contact geodesic, the path error at both geodesic ends, the analytic block-tridiagonal
//!   Jacobian from the Jacobi fields, a 10° step cap and a backtracking line search; closed-form
//!   geodesics on the sphere, cylinders and capsule (on the capsule, helix and great-circle
//!   pieces joined at the seams, with their Jacobi transfer matrices multiplied), integrated
//!   geodesics on the ellipsoid (in space, with projection) and torus (reduced to one degree
//!   of freedom by Clairaut's relation) by order-8 Gragg–Bulirsch–Stoer steps. A warm solve
//!   reuses the previous solve's geodesic (cached per contact) and applies its last, tiny
//!   Newton step to the geodesic ends through the Jacobi fields, so it integrates each
//!   geodesic once when the path moves a little. Touchdown: an
//!   inactive obstacle whose straight part enters it starts at the tracking point (closest
//!   approach); lift-off: a geodesic whose length turns negative is dropped; the contact set
//!   is iterated until stable.
//! * Segment and point queries: parry3d-f64's `Ball`, `Capsule` and `Cylinder` (the infinite
//!   cylinder as a long enough finite one) decide whether a straight part enters an obstacle
//!   (ray cast), give its tracking point (closest approach to the centre or axis segment) and
//!   the signed clearance of the path points ([`Surface::clearance`], for
//!   [`WrapError::PointInsideObstacle`]); one conversion module holds the nalgebra ↔ glam
//!   bridge. The ellipsoid and torus, which parry lacks, use their implicit functions.
//! * Outputs (in [`WrapData`]): length, [`Contact`]s (start and end points, tangents, arc
//!   length; sampled geodesic points by [`geodesic_points`]), unit directions at every path
//!   point, and the **exact** gradients
//!   `dlen_dpoint` (per point) and `dlen_dobstacle` (per obstacle, w.r.t. its world twist);
//!   [`length_rate`] combines them with velocities. They are exact, not finite differences,
//!   because the solved path is stationary: to first order the contacts' slip along the
//!   surfaces does not change the length (envelope theorem), so dL = Σ segment direction ·
//!   (motion of its far end − motion of its near end), contacts moving with their obstacle.
//!
//! Frames and units: SI (m, rad); obstacle frames are centred on the obstacle, cylinder,
//! capsule and torus axes along local z. Twists are (v, ω), translation first, v the velocity of the
//! obstacle-frame origin, both in the world frame.
//!
//! ```
//! use liegroup::SE3;
//! use nalgebra::Vector3;
//! use wrapping::{solve_path, Obstacle, Surface, WirePath, WrapData, WrapSettings};
//! // a wire over a unit sphere from (2, 0, 0) to (−2, 0, 0.0001): two tangents √3 plus the
//! // arc π − 2·acos(1/2) = π/3 (nearly antipodal ends, so nearly exactly)
//! let path = WirePath::single_span("wire", vec![Obstacle::new("ball", Surface::Sphere { radius: 1.0 })])?;
//! let mut data = WrapData::new(&path);
//! let pts = [Vector3::new(2.0, 0.0, 0.0), Vector3::new(-2.0, 0.0, 1e-4)];
//! let l = solve_path(&path, &mut data, &pts, &[SE3::identity()], &WrapSettings::default())?;
//! assert!((l - (2.0 * 3f64.sqrt() + std::f64::consts::PI / 3.0)).abs() < 1e-4);
//! // moving the origin along the wire direction shortens it at unit rate
//! let u = data.direction_next[0];
//! assert!((data.dlen_dpoint[0].dot(&u) + 1.0).abs() < 1e-12);
//! # Ok::<(), wrapping::WrapError>(())
//! ```
//!
//! # Behaviour to know
//! * Side hints ([`Obstacle::side`]) choose which way around an obstacle the wire goes when it
//!   wraps (MuJoCo's side site; OpenSim's quadrant has a similar role). A straight segment that
//!   does not enter the obstacle stays straight whatever the hint. Without a hint the closed
//!   forms take the shorter way: the length is continuous but its gradient flips where both
//!   ways are equally long.
//! * Contact hints ([`Obstacle::contact_hint`]) are Simbody's: a cold obstacle with a hint
//!   starts in contact there (zero-length geodesic, tangent from the previous to the next
//!   initial path point; on the sphere and cylinder the closed-form wrap on the hint's side).
//!   They choose the homotopy class of torus and ellipsoid wraps.
//! * The solver does not check that the straight segments stay outside the obstacles or that a
//!   stationary path is a local minimum (Simbody's `MinimumLength` variant is not
//!   implemented); its guard against the longest path is the closed-form/tracking-point
//!   initial guess, the step cap and the line search. Simbody's `testSolverOptimum` case
//!   converges to the shortest path, and its `testRobustInitialPath` (a wire hooked over a
//!   torus far from the straight line) reaches 5.6513 m (tested).
//! * OpenSim's classic `WrapCylinder` is not a geodesic when the wire has a pitch along the
//!   axis: on the fixture its lengths exceed ours (the true shortest) by up to 1.4e-4 m on
//!   5–30 cm wires; planar cylinder cases and all `WrapSphere` cases agree to 1e-15 m.
//! * Ellipsoid and torus geodesics are integrated with a fixed number of order-8 Gragg–
//!   Bulirsch–Stoer steps (at most [`WrapSettings::integrator_step`] × the smallest radius of
//!   curvature; 17 right-hand-side evaluations each). At the default (0.2) geodesic ends and
//!   Jacobi fields agree with great circles on a round ellipsoid and with the torus's
//!   embedded-space integration within 3e-10 on unit-size obstacles (tests: 1e-9); lengths
//!   agree with closed forms (torus equator and meridian, round ellipsoid) within 3e-12 m
//!   and with OpenSim's `Scholz2015GeometryPath` within 3e-12 relative (measured; the tests
//!   assert 1e-9 m, 5e-9 m and 1e-6). A warm-started solve (end point moved 1e-4 m,
//!   tolerance 1e-12) takes 5.0 µs on the ellipsoid and 2.4 µs on the torus (criterion
//!   medians on an idle 2-core machine, `benches/wrapping.rs`; about 56 and 13–21 µs with the
//!   earlier RK4 integrator), 0.67 µs at Simbody's 0.1°: the ellipsoid sits at the 5 µs
//!   target, the torus under it; a good part of the rest is Newton bookkeeping.
//! * On one of 32 `Scholz2015GeometryPath` fixture cases (a cylinder) Simbody's length is
//!   below the closed-form shortest path outside the cylinder; ours is the closed form.
//! * Capsule ([`Surface::Capsule`]): C¹, so lengths and gradients stay continuous when a
//!   contact crosses a seam between the cylinder and a cap (tested on a dense sweep through
//!   free, cap, seam-crossing and lateral wraps). A seam-crossing single-obstacle span needs
//!   the Newton solver (no closed form), so it costs more than the closed-form cases; the
//!   shape operator jumps at the seam, which makes the path-error Jacobian discontinuous
//!   there (Newton still converges from warm starts; tested). Seen once in a sphere +
//!   capsule span: a cold start (no warm start, no hint) that stops at `NoConvergence`
//!   (path error 6e-3) where the warm-started sweep through the same geometry converges;
//!   there, cold and warm starts also end on different contacts for the same input.
//! * Capped cylinder ([`Surface::CappedCylinder`]): the wire wraps the lateral surface only.
//!   A straight part that passes beyond an end does not touch it (parry's finite cylinder
//!   decides). A contact that would run over a cap edge is the typed error
//!   [`WrapError::OffLateralSurface`] (contact z and half-height), never a length: the true
//!   path over the sharp edge is not modelled, and the failing span's warm start is
//!   cleared. A wire that may slide off the end wants a capsule.
//!
//! # OpenSim-compatible mode
//! [`classic`] reimplements OpenSim 4.x's classic `WrapSphere`, `WrapCylinder`,
//! `WrapEllipsoid` and `WrapTorus` and `GeometryPath::applyWrapObjects` (segment choice by
//! least length change, mandatory wraps, quadrants, points inside objects, up to 8 passes over
//! several wrap objects, the ellipsoid methods) with OpenSim's moment-arm semantics, to
//! reproduce OpenSim's lengths and moment arms rather than the shortest path:
//! [`classic_path`].

pub mod classic;
mod closed_form;
mod error;
mod ngv;
mod parry_bridge;
mod path;
mod surface;

pub use classic::{
    ClassicMethod, ClassicObstacle, ClassicPath, ClassicQuadrant, ClassicShape, ClassicState,
    ClassicWrap, classic_path, classic_path_into,
};
pub use closed_form::{ClosedFormWrap, wrap_capsule, wrap_cylinder, wrap_sphere};
pub use error::WrapError;
pub use path::{
    Contact, Obstacle, WirePath, WrapData, WrapSettings, geodesic_points, length_rate, solve_path,
};
pub use surface::Surface;

#[cfg(test)]
mod tests;
