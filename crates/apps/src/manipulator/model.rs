//! Study-C models in `flexbody`: the wheeled, suspended platform and the serial or
//! five-bar arm (rigid or floating-frame Timoshenko links, ideal or flexible joints), the
//! minimum-jerk end-effector task and its closed-form inverse kinematics.
//!
//! Frames: world x forward, y up; the platform frame sits at the platform's centre of mass.
//! The arm base centre is (0, `mount_height`) in the platform frame; the serial shoulder is
//! there, the five-bar's actuated joints at (∓`base_width`/2, `mount_height`). The task is
//! given in the platform frame relative to the arm base centre.

use flexbody::beam::{BeamSection, StraightBeam};
use flexbody::{
    Body, Bump, Constraint, ConstraintKind, FlexibleBody, Force, ForceKind, Marker, Model,
    ModelDescription, Reduction, ReferenceConditions, RigidBody, RoadProfile, TimeFunction,
};
use nalgebra::{Matrix2, Vector2};

use super::config::{ArmKind, ManipulatorConfig, config_error};
use crate::error::Result;

/// Knot spacing of the joint-trajectory tables (s).
const KNOT_SPACING: f64 = 1e-3;

/// What to build.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BuildOptions {
    /// Hold the platform fixed to the ground (no wheels, no drive): the stationary-base
    /// reference.
    pub stationary: bool,
    /// Include the arm (false: the platform alone, for the suspension check).
    pub arm: bool,
    /// Multiply the links' Young's modulus (and joint stiffness) by this factor (for the
    /// rigid-limit convergence check).
    pub stiffness_scale: f64,
}

impl Default for BuildOptions {
    fn default() -> Self {
        Self {
            stationary: false,
            arm: true,
            stiffness_scale: 1.0,
        }
    }
}

/// One link of the built model.
#[derive(Debug, Clone)]
pub struct LinkInfo {
    /// Name.
    pub name: String,
    /// Body index.
    pub body: usize,
    /// Marker at the link's start (joint on its carrier).
    pub start: Marker,
    /// Marker at the link's end.
    pub end: Marker,
    /// Tip node (flexible links).
    pub tip_node: Option<usize>,
    /// Length (m).
    pub length: f64,
}

/// Indices into a built model.
#[derive(Debug, Clone)]
pub struct Built {
    /// The model.
    pub model: Model,
    /// Platform body.
    pub platform: usize,
    /// Links, in configuration order.
    pub links: Vec<LinkInfo>,
    /// The two actuated drivers (constraint indices).
    pub drivers: Vec<usize>,
    /// End-effector marker.
    pub end_effector: Option<Marker>,
    /// Wheel bodies (rear, front).
    pub wheels: Vec<usize>,
    /// Platform centre at t = 0 before settling (m).
    pub platform_start: [f64; 2],
}

/// A point of the minimum-jerk straight-line task: position, velocity and acceleration
/// (platform frame, relative to the arm base centre).
pub fn task_point(cfg: &ManipulatorConfig, t: f64) -> [Vector2<f64>; 3] {
    let big_t = cfg.simulation.duration;
    let tau = (t / big_t).clamp(0.0, 1.0);
    let (s, ds, dds) = if t <= 0.0 || t >= big_t {
        (tau, 0.0, 0.0)
    } else {
        let (t2, t3) = (tau * tau, tau * tau * tau);
        (
            10.0 * t3 - 15.0 * t3 * tau + 6.0 * t3 * t2,
            (30.0 * t2 - 60.0 * t3 + 30.0 * t2 * t2) / big_t,
            (60.0 * tau - 180.0 * t2 + 120.0 * t3) / (big_t * big_t),
        )
    };
    let a = Vector2::from(cfg.task.start);
    let d = Vector2::from(cfg.task.end) - a;
    [a + d * s, d * ds, d * dds]
}

/// A two-link leg from `base` with lengths (l1, l2) reaching `p` (with velocity `v` and
/// acceleration `a`): absolute angles θ (first link) and φ (second link) with their rates
/// and accelerations. `sign` picks the assembly branch (+1: the knee counter-clockwise of
/// the line base → p).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegState {
    /// First-link angle and its derivatives (rad, rad/s, rad/s²).
    pub theta: [f64; 3],
    /// Second-link angle and its derivatives.
    pub phi: [f64; 3],
}

/// Closed-form leg inverse kinematics; `None` outside the annulus or at a singular
/// (stretched or folded) configuration.
pub fn leg(
    base: Vector2<f64>,
    l1: f64,
    l2: f64,
    p: [Vector2<f64>; 3],
    sign: f64,
) -> Option<LegState> {
    let d = p[0] - base;
    let r = d.norm();
    let c = (r * r + l1 * l1 - l2 * l2) / (2.0 * l1 * r);
    if c.is_nan() || c.abs() >= 1.0 - 1e-9 || r < 1e-12 {
        return None;
    }
    let th = d.y.atan2(d.x) + sign * c.acos();
    let knee = base + l1 * Vector2::new(th.cos(), th.sin());
    let e = p[0] - knee;
    let ph = e.y.atan2(e.x);
    let (u1p, u2p) = (
        Vector2::new(-th.sin(), th.cos()),
        Vector2::new(-ph.sin(), ph.cos()),
    );
    let jac = Matrix2::from_columns(&[u1p * l1, u2p * l2]);
    let inv = jac.try_inverse()?;
    if jac.determinant().abs() < 1e-6 * l1 * l2 {
        return None;
    }
    let rates = inv * p[1];
    let (u1, u2) = (
        Vector2::new(th.cos(), th.sin()),
        Vector2::new(ph.cos(), ph.sin()),
    );
    let centripetal = -u1 * (l1 * rates[0] * rates[0]) - u2 * (l2 * rates[1] * rates[1]);
    let acc = inv * (p[2] - centripetal);
    Some(LegState {
        theta: [th, rates[0], acc[0]],
        phi: [ph, rates[1], acc[1]],
    })
}

/// Joint-space solution of the task at time t: for the serial arm (θ₁, φ₂) of the single
/// leg; for the five-bar the left and right legs.
pub fn inverse_kinematics(cfg: &ManipulatorConfig, file: &str, t: f64) -> Result<Vec<LegState>> {
    let p = task_point(cfg, t);
    let links = &cfg.links.link;
    let b = cfg.task.branch;
    let fail = |what: &str| {
        config_error(
            file,
            "task",
            format!("({:.4}, {:.4}) m at t = {t:.4} s", p[0].x, p[0].y),
            what,
        )
    };
    match cfg.arm {
        ArmKind::Serial => Ok(vec![
            leg(Vector2::zeros(), links[0].length, links[1].length, p, b)
                .ok_or_else(|| fail("outside the serial arm's workspace or singular"))?,
        ]),
        ArmKind::Parallel => {
            let w = 0.5 * cfg.platform.base_width;
            let left = leg(
                Vector2::new(-w, 0.0),
                links[0].length,
                links[2].length,
                p,
                b,
            )
            .ok_or_else(|| {
                fail("the closed loop cannot be assembled (left leg out of reach or singular)")
            })?;
            let right = leg(
                Vector2::new(w, 0.0),
                links[1].length,
                links[3].length,
                p,
                -b,
            )
            .ok_or_else(|| {
                fail("the closed loop cannot be assembled (right leg out of reach or singular)")
            })?;
            // the passive links must not be aligned (the loop's own singularity)
            let cross = (left.phi[0] - right.phi[0]).sin();
            if cross.abs() < 1e-3 {
                return Err(fail("the closed loop is singular (passive links aligned)"));
            }
            Ok(vec![left, right])
        }
    }
}

/// Quintic Hermite tables of the two actuated joint angles (relative to their carriers).
fn joint_functions(cfg: &ManipulatorConfig, file: &str) -> Result<[TimeFunction; 2]> {
    let big_t = cfg.simulation.duration;
    let n = ((big_t / KNOT_SPACING).ceil() as usize).max(2);
    let mut times = Vec::with_capacity(n + 1);
    let mut v1 = Vec::with_capacity(n + 1);
    let mut v2 = Vec::with_capacity(n + 1);
    for k in 0..=n {
        let t = big_t * k as f64 / n as f64;
        let legs = inverse_kinematics(cfg, file, t)?;
        times.push(t);
        match cfg.arm {
            ArmKind::Serial => {
                let l = legs[0];
                v1.push(l.theta);
                v2.push([
                    l.phi[0] - l.theta[0],
                    l.phi[1] - l.theta[1],
                    l.phi[2] - l.theta[2],
                ]);
            }
            ArmKind::Parallel => {
                v1.push(legs[0].theta);
                v2.push(legs[1].theta);
            }
        }
    }
    // keep the relative angles continuous (no 2π jumps between knots)
    for v in [&mut v1, &mut v2] {
        for k in 1..v.len() {
            let d = v[k][0] - v[k - 1][0];
            v[k][0] -= std::f64::consts::TAU * (d / std::f64::consts::TAU).round();
        }
    }
    Ok([
        TimeFunction::Hermite {
            times: times.clone(),
            values: v1,
        },
        TimeFunction::Hermite { times, values: v2 },
    ])
}

fn rigid(name: &str, mass: f64, inertia: f64, position: Vector2<f64>, angle: f64) -> Body {
    Body::Rigid(RigidBody {
        name: name.to_string(),
        mass,
        inertia,
        position: [position.x, position.y],
        angle,
        velocity: [0.0, 0.0],
        angular_velocity: 0.0,
    })
}

/// Total mass of the arm (links, rotors, payload) (kg).
fn arm_mass(cfg: &ManipulatorConfig) -> f64 {
    let rotors = if cfg.flexible_joints {
        cfg.joints.rotor_mass.iter().sum()
    } else {
        0.0
    };
    cfg.links.link.iter().map(|l| l.mass).sum::<f64>() + rotors + cfg.simulation.payload
}

/// Builds the model of `cfg` (`file` names it in errors).
///
/// # Errors
/// [`crate::error::AppError::Usage`] when the task is outside the workspace or the loop
/// cannot be assembled; [`crate::error::AppError::Flex`] for a model `flexbody` rejects.
pub fn build(cfg: &ManipulatorConfig, file: &str, options: BuildOptions) -> Result<Built> {
    let p = &cfg.platform;
    let g = cfg.simulation.gravity;
    let mut bodies = Vec::new();
    let mut constraints = Vec::new();
    let mut forces = Vec::new();
    let con = |name: &str, kind| Constraint {
        name: name.to_string(),
        kind,
    };
    // platform height guess: tyres and springs compressed by a half share of the weight each
    let sprung = p.mass + if options.arm { arm_mass(cfg) } else { 0.0 };
    let wheel_y = p.wheel_radius - (sprung + 2.0 * p.wheel_mass) * g / 2.0 / p.tyre_stiffness;
    let platform_y = wheel_y + p.suspension_free_length - sprung * g / 2.0 / p.suspension_stiffness;
    let x0 = 0.0;
    let origin = Vector2::new(x0, platform_y);
    bodies.push(rigid("platform", p.mass, p.inertia, origin, 0.0));
    let platform = 0;
    let mut wheels = Vec::new();
    if options.stationary {
        constraints.push(con(
            "platform fixed",
            ConstraintKind::Fixed {
                a: Marker::ground(origin.x, origin.y),
                b: Marker::local(0, 0.0, 0.0),
                angle: 0.0,
            },
        ));
    } else {
        constraints.push(con(
            "platform drive x = x0 + v t",
            ConstraintKind::PointDriver {
                marker: Marker::local(0, 0.0, 0.0),
                direction: [1.0, 0.0],
                function: TimeFunction::Linear {
                    slope: cfg.simulation.speed,
                    offset: x0,
                },
            },
        ));
        let road = RoadProfile {
            level: 0.0,
            bumps: vec![Bump {
                start: x0 + p.front_wheel_offset + cfg.road.bump_start,
                length: cfg.road.bump_length,
                height: cfg.road.bump_height,
            }],
        };
        for (name, dx) in [
            ("rear wheel", -p.rear_wheel_offset),
            ("front wheel", p.front_wheel_offset),
        ] {
            let w = bodies.len();
            bodies.push(rigid(
                name,
                p.wheel_mass,
                p.wheel_inertia,
                Vector2::new(x0 + dx, wheel_y),
                0.0,
            ));
            wheels.push(w);
            let station = Marker::local(platform, dx, 0.0);
            constraints.push(con(
                &format!("{name} strut"),
                ConstraintKind::Prismatic {
                    a: station.clone(),
                    b: Marker::local(w, 0.0, 0.0),
                    axis: [0.0, 1.0],
                    angle: 0.0,
                },
            ));
            forces.push(Force {
                name: format!("{name} suspension"),
                kind: ForceKind::SpringDamper {
                    a: station,
                    b: Marker::local(w, 0.0, 0.0),
                    stiffness: p.suspension_stiffness,
                    damping: p.suspension_damping,
                    free_length: p.suspension_free_length,
                },
            });
            forces.push(Force {
                name: format!("{name} tyre"),
                kind: ForceKind::TyreContact {
                    wheel: Marker::local(w, 0.0, 0.0),
                    radius: p.wheel_radius,
                    stiffness: p.tyre_stiffness,
                    damping: p.tyre_damping,
                    road: road.clone(),
                },
            });
        }
    }
    let mut links = Vec::new();
    let mut drivers = Vec::new();
    let mut end_effector = None;
    if options.arm {
        let legs = inverse_kinematics(cfg, file, 0.0)?;
        let fns = joint_functions(cfg, file)?;
        let base = origin + Vector2::new(0.0, p.mount_height);
        let l = &cfg.links;
        let section = |mass: f64, length: f64| {
            let area = std::f64::consts::PI * l.diameter * l.diameter / 4.0;
            BeamSection::circle(
                l.youngs_modulus * options.stiffness_scale,
                l.poisson,
                mass / (area * length),
                l.diameter,
            )
        };
        let mut add_link = |bodies: &mut Vec<Body>, k: usize, start: Vector2<f64>, angle: f64| {
            let spec = &l.link[k];
            let i = bodies.len();
            let u = Vector2::new(angle.cos(), angle.sin());
            if cfg.flexible_links {
                bodies.push(Body::Flexible(FlexibleBody {
                    name: spec.name.clone(),
                    beam: StraightBeam {
                        length: spec.length,
                        elements: l.elements,
                        section: section(spec.mass, spec.length),
                    },
                    reference: ReferenceConditions::Clamped { node: 0 },
                    reduction: Reduction::None,
                    geometric_stiffening: false,
                    stiffness_damping: l.structural_damping,
                    position: [start.x, start.y],
                    angle,
                    velocity: [0.0, 0.0],
                    angular_velocity: 0.0,
                }));
                links.push(LinkInfo {
                    name: spec.name.clone(),
                    body: i,
                    start: Marker::node(i, 0),
                    end: Marker::node(i, l.elements),
                    tip_node: Some(l.elements),
                    length: spec.length,
                });
            } else {
                let c = start + u * (0.5 * spec.length);
                bodies.push(rigid(
                    &spec.name,
                    spec.mass,
                    spec.mass * spec.length * spec.length / 12.0,
                    c,
                    angle,
                ));
                links.push(LinkInfo {
                    name: spec.name.clone(),
                    body: i,
                    start: Marker::local(i, -0.5 * spec.length, 0.0),
                    end: Marker::local(i, 0.5 * spec.length, 0.0),
                    tip_node: None,
                    length: spec.length,
                });
            }
            start + u * spec.length
        };
        // (carrier marker, carrier angle, link index, joint index)
        let mut actuate = |bodies: &mut Vec<Body>,
                           constraints: &mut Vec<Constraint>,
                           forces: &mut Vec<Force>,
                           carrier: Marker,
                           link_start: Marker,
                           at: Vector2<f64>,
                           angle: f64,
                           j: usize,
                           function: TimeFunction| {
            let name = format!("actuator {}", j + 1);
            if cfg.flexible_joints {
                let r = bodies.len();
                bodies.push(rigid(
                    &format!("rotor {}", j + 1),
                    cfg.joints.rotor_mass[j],
                    cfg.joints.rotor_inertia[j],
                    at,
                    angle,
                ));
                let rotor = Marker::local(r, 0.0, 0.0);
                constraints.push(con(
                    &format!("rotor {} bearing", j + 1),
                    ConstraintKind::Revolute {
                        a: carrier.clone(),
                        b: rotor.clone(),
                    },
                ));
                drivers.push(constraints.len());
                constraints.push(con(
                    &name,
                    ConstraintKind::AngleDriver {
                        a: carrier.clone(),
                        b: rotor.clone(),
                        function,
                    },
                ));
                constraints.push(con(
                    &format!("joint {} bearing", j + 1),
                    ConstraintKind::Revolute {
                        a: carrier,
                        b: link_start.clone(),
                    },
                ));
                forces.push(Force {
                    name: format!("flexible joint {}", j + 1),
                    kind: ForceKind::RotationalSpringDamper {
                        a: rotor,
                        b: link_start,
                        stiffness: cfg.joints.stiffness[j] * options.stiffness_scale,
                        damping: cfg.joints.damping[j],
                        angle: 0.0,
                    },
                });
            } else {
                constraints.push(con(
                    &format!("joint {} bearing", j + 1),
                    ConstraintKind::Revolute {
                        a: carrier.clone(),
                        b: link_start.clone(),
                    },
                ));
                drivers.push(constraints.len());
                constraints.push(con(
                    &name,
                    ConstraintKind::AngleDriver {
                        a: carrier,
                        b: link_start,
                        function,
                    },
                ));
            }
        };
        let [f1, f2] = fns;
        match cfg.arm {
            ArmKind::Serial => {
                let leg = legs[0];
                let elbow = add_link(&mut bodies, 0, base, leg.theta[0]);
                add_link(&mut bodies, 1, elbow, leg.phi[0]);
                let (a, b) = (links[0].clone(), links[1].clone());
                actuate(
                    &mut bodies,
                    &mut constraints,
                    &mut forces,
                    Marker::local(platform, 0.0, p.mount_height),
                    a.start.clone(),
                    base,
                    leg.theta[0],
                    0,
                    f1,
                );
                actuate(
                    &mut bodies,
                    &mut constraints,
                    &mut forces,
                    a.end.clone(),
                    b.start.clone(),
                    elbow,
                    leg.phi[0],
                    1,
                    f2,
                );
                end_effector = Some(b.end.clone());
            }
            ArmKind::Parallel => {
                let w = 0.5 * p.base_width;
                let (ba, bb) = (base - Vector2::new(w, 0.0), base + Vector2::new(w, 0.0));
                let (left, right) = (legs[0], legs[1]);
                let knee_l = add_link(&mut bodies, 0, ba, left.theta[0]);
                let knee_r = add_link(&mut bodies, 1, bb, right.theta[0]);
                add_link(&mut bodies, 2, knee_l, left.phi[0]);
                add_link(&mut bodies, 3, knee_r, right.phi[0]);
                let ls: Vec<LinkInfo> = links.clone();
                actuate(
                    &mut bodies,
                    &mut constraints,
                    &mut forces,
                    Marker::local(platform, -w, p.mount_height),
                    ls[0].start.clone(),
                    ba,
                    left.theta[0],
                    0,
                    f1,
                );
                actuate(
                    &mut bodies,
                    &mut constraints,
                    &mut forces,
                    Marker::local(platform, w, p.mount_height),
                    ls[1].start.clone(),
                    bb,
                    right.theta[0],
                    1,
                    f2,
                );
                for (name, a, b) in [
                    ("passive joint D", ls[0].end.clone(), ls[2].start.clone()),
                    ("passive joint E", ls[1].end.clone(), ls[3].start.clone()),
                    ("closure C", ls[2].end.clone(), ls[3].end.clone()),
                ] {
                    constraints.push(con(name, ConstraintKind::Revolute { a, b }));
                }
                end_effector = Some(ls[2].end.clone());
            }
        }
        if cfg.simulation.payload > 0.0 {
            let ee = end_effector
                .clone()
                .unwrap_or_else(|| Marker::ground(0.0, 0.0));
            let holder = ee.body.unwrap_or(0);
            let at = origin + Vector2::new(0.0, p.mount_height) + task_point(cfg, 0.0)[0];
            let holder_angle = match &bodies[holder] {
                Body::Rigid(r) => r.angle,
                Body::Flexible(f) => f.angle,
            };
            let i = bodies.len();
            bodies.push(rigid(
                "payload",
                cfg.simulation.payload,
                cfg.simulation.payload_inertia,
                at,
                holder_angle,
            ));
            constraints.push(con(
                "payload mount",
                ConstraintKind::Fixed {
                    a: ee,
                    b: Marker::local(i, 0.0, 0.0),
                    angle: 0.0,
                },
            ));
        }
    }
    let model = Model::new(ModelDescription {
        bodies,
        constraints,
        forces,
        gravity: [0.0, -g],
    })?;
    Ok(Built {
        model,
        platform,
        links,
        drivers,
        end_effector,
        wheels,
        platform_start: [origin.x, origin.y],
    })
}
