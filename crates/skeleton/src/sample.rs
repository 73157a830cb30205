//! Seeded sample models and states for tests and benchmarks (Pinocchio's
//! `sample-models` idea), with a tiny deterministic generator (SplitMix64).

use crate::Function;
use crate::description::*;
use crate::model::Model;
use nalgebra::DVector;

/// SplitMix64: a small, fast, seeded generator (not cryptographic).
#[derive(Debug, Clone)]
pub struct Rng(u64);

impl Rng {
    /// A generator from a seed.
    pub fn new(seed: u64) -> Self {
        Rng(seed ^ 0x9E37_79B9_7F4A_7C15)
    }
    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * ((self.next_u64() >> 11) as f64 / (1u64 << 53) as f64)
    }
    /// A vector of `n` uniform entries in [lo, hi).
    pub fn vector(&mut self, n: usize, lo: f64, hi: f64) -> DVector<f64> {
        DVector::from_fn(n, |_, _| self.uniform(lo, hi))
    }
    /// A uniformly random unit 3-vector, by rejection sampling in the ball.
    pub fn unit3(&mut self) -> [f64; 3] {
        loop {
            let v = [
                self.uniform(-1.0, 1.0),
                self.uniform(-1.0, 1.0),
                self.uniform(-1.0, 1.0),
            ];
            let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            if n > 0.1 && n <= 1.0 {
                return [v[0] / n, v[1] / n, v[2] / n];
            }
        }
    }
    /// A uniformly random unit quaternion (x, y, z, w), by rejection sampling in the 4-ball.
    pub fn quaternion(&mut self) -> [f64; 4] {
        loop {
            let v = [
                self.uniform(-1.0, 1.0),
                self.uniform(-1.0, 1.0),
                self.uniform(-1.0, 1.0),
                self.uniform(-1.0, 1.0),
            ];
            let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2] + v[3] * v[3]).sqrt();
            if n > 0.1 && n <= 1.0 {
                return [v[0] / n, v[1] / n, v[2] / n, v[3] / n];
            }
        }
    }
}

/// A random configuration (dim nq): coordinates uniform in [−1, 1] (within ranges when
/// bounded), random unit quaternions, free-joint positions in [−1, 1].
pub fn random_configuration(model: &Model, rng: &mut Rng) -> DVector<f64> {
    let mut q = rng.vector(model.nq(), -1.0, 1.0);
    for i in 1..=model.nbody() {
        if let Some(o) = model.joint(i).quaternion_offset() {
            let qq = rng.quaternion();
            q.rows_mut(model.idx_q(i) + o, 4).copy_from_slice(&qq);
        }
    }
    for c in model.coordinates() {
        if let (Some(k), [lo, hi]) = (c.q_index, c.range)
            && lo.is_finite()
            && hi.is_finite()
        {
            q[k] = rng.uniform(lo, hi);
        }
    }
    q
}

fn body(
    rng: &mut Rng,
    name: &str,
    parent: &str,
    kind: JointKindDescription,
    coordinates: Vec<CoordinateDescription>,
) -> BodyDescription {
    let (a, b, c) = (
        rng.uniform(0.02, 0.1),
        rng.uniform(0.02, 0.1),
        rng.uniform(0.005, 0.02),
    );
    BodyDescription {
        name: name.to_string(),
        mass: rng.uniform(0.5, 5.0),
        com: [
            rng.uniform(-0.1, 0.1),
            rng.uniform(-0.1, 0.1),
            rng.uniform(-0.1, 0.1),
        ],
        inertia: [
            a + c,
            b + c,
            a + b,
            rng.uniform(-0.004, 0.004),
            rng.uniform(-0.004, 0.004),
            rng.uniform(-0.004, 0.004),
        ],
        joint: JointDescription {
            name: format!("{name}_joint"),
            parent: parent.to_string(),
            kind,
            parent_offset: PoseDescription {
                translation: [
                    rng.uniform(-0.3, 0.3),
                    rng.uniform(-0.3, 0.3),
                    rng.uniform(-0.3, 0.3),
                ],
                rotation: rng.quaternion(),
            },
            child_offset: PoseDescription {
                translation: [
                    rng.uniform(-0.1, 0.1),
                    rng.uniform(-0.1, 0.1),
                    rng.uniform(-0.1, 0.1),
                ],
                rotation: rng.quaternion(),
            },
            coordinates,
        },
    }
}

/// A Pinocchio-`humanoidRandom`-like model: free-flyer pelvis, two 6-dof legs, a 2-dof torso,
/// two 6-dof arms (revolute joints about random axes): nq 33, nv 32. Every joint has random
/// parent and child offsets, so body frames differ from joint frames.
pub fn humanoid_random(seed: u64) -> ModelDescription {
    let mut rng = Rng::new(seed);
    let mut bodies = vec![body(
        &mut rng,
        "pelvis",
        "world",
        JointKindDescription::Free,
        vec![],
    )];
    let chain =
        |rng: &mut Rng, bodies: &mut Vec<BodyDescription>, prefix: &str, parent: &str, n: usize| {
            let mut p = parent.to_string();
            for k in 0..n {
                let name = format!("{prefix}{k}");
                let axis = rng.unit3();
                bodies.push(body(
                    rng,
                    &name,
                    &p,
                    JointKindDescription::Revolute { axis },
                    vec![],
                ));
                p = name;
            }
            p
        };
    chain(&mut rng, &mut bodies, "lleg", "pelvis", 6);
    chain(&mut rng, &mut bodies, "rleg", "pelvis", 6);
    let chest = chain(&mut rng, &mut bodies, "torso", "pelvis", 2);
    chain(&mut rng, &mut bodies, "larm", &chest, 6);
    chain(&mut rng, &mut bodies, "rarm", &chest, 6);
    ModelDescription {
        name: format!("humanoid_random_{seed}"),
        gravity: [0.0, 0.0, -9.81],
        bodies,
        frames: vec![],
    }
}

/// A random tree using every joint kind — free root, spherical, revolute, prismatic,
/// planar, weld, and custom joints (spline, polynomial, linear and coupled axes) —
/// with `n` bodies below the root attached to random earlier bodies (depth-first order is
/// *not* assumed: the builder renumbers).
pub fn mixed_random(seed: u64, n: usize) -> ModelDescription {
    let mut rng = Rng::new(seed);
    let mut bodies = vec![body(
        &mut rng,
        "root",
        "world",
        JointKindDescription::Free,
        vec![],
    )];
    for k in 0..n {
        let parent = bodies[(rng.next_u64() % bodies.len() as u64) as usize]
            .name
            .clone();
        let name = format!("b{k}");
        let (kind, coords) = match k % 7 {
            0 => (JointKindDescription::Spherical, vec![]),
            1 | 5 => (JointKindDescription::Revolute { axis: rng.unit3() }, vec![]),
            2 => (
                JointKindDescription::Prismatic { axis: rng.unit3() },
                vec![],
            ),
            3 => (JointKindDescription::Planar, vec![]),
            4 => (JointKindDescription::Weld, vec![]),
            _ => custom(&mut rng, &name),
        };
        bodies.push(body(&mut rng, &name, &parent, kind, coords));
    }
    ModelDescription {
        name: format!("mixed_random_{seed}"),
        gravity: [0.1, -0.3, -9.81],
        bodies,
        frames: vec![],
    }
}

/// A custom joint with two independent coordinates and one coupled coordinate.
fn custom(rng: &mut Rng, name: &str) -> (JointKindDescription, Vec<CoordinateDescription>) {
    let (c1, c2, c3) = (
        format!("{name}_flex"),
        format!("{name}_abd"),
        format!("{name}_coupled"),
    );
    let spline = |rng: &mut Rng| Function::NaturalCubicSpline {
        x: vec![-2.0, -1.0, 0.0, 0.7, 2.0],
        y: (0..5).map(|_| rng.uniform(-0.05, 0.05)).collect(),
    };
    let axes = vec![
        TransformAxisDescription {
            axis: rng.unit3(),
            coordinate: Some(c1.clone()),
            function: Function::Linear {
                slope: 1.0,
                intercept: 0.0,
            },
        },
        TransformAxisDescription {
            axis: rng.unit3(),
            coordinate: Some(c2.clone()),
            function: Function::Polynomial {
                coefficients: vec![0.1, 0.8, -0.2, 0.05],
            },
        },
        TransformAxisDescription {
            axis: rng.unit3(),
            coordinate: Some(c3.clone()),
            function: Function::Linear {
                slope: 0.5,
                intercept: 0.0,
            },
        },
        TransformAxisDescription {
            axis: rng.unit3(),
            coordinate: Some(c1.clone()),
            function: spline(rng),
        },
        TransformAxisDescription {
            axis: rng.unit3(),
            coordinate: Some(c2.clone()),
            function: Function::SimmSpline {
                x: vec![-2.0, -0.5, 0.5, 1.0, 2.0],
                y: (0..5).map(|_| rng.uniform(-0.05, 0.05)).collect(),
            },
        },
        TransformAxisDescription {
            axis: [0.0, 0.0, 1.0],
            coordinate: None,
            function: Function::Constant { value: 0.02 },
        },
    ];
    let coord = |name: String, coupled| CoordinateDescription {
        name,
        default: 0.0,
        range: None,
        locked: false,
        coupled,
    };
    let coords = vec![
        coord(c1.clone(), None),
        coord(c2, None),
        coord(
            c3,
            Some(CouplingDescription {
                independent: c1,
                function: Function::Polynomial {
                    coefficients: vec![0.0, 0.7, 0.3],
                },
            }),
        ),
    ];
    (JointKindDescription::Custom { axes }, coords)
}
