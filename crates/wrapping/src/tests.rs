//! Unit tests: closed forms, OpenSim's cylinder cases, the solver against the closed forms,
//! Jacobian and length-rate self-checks, lift-off continuity and bad input; capsule and
//! capped cylinder against the cylinder and sphere closed forms, across the capsule seam,
//! and parry's queries against the analytic implicit functions.

use std::f64::consts::PI;

use liegroup::{SE3, SO3};
use nalgebra::{Vector3, Vector6};

use crate::*;

/// Prints a measured error when `WRAPPING_REPORT` is set (for the issue report).
#[allow(clippy::print_stderr)]
fn report(what: &str, value: f64) {
    if std::env::var("WRAPPING_REPORT").is_ok() {
        eprintln!("REPORT {what}: {value:e}");
    }
}

/// Tiny deterministic generator (xorshift), uniform in [lo, hi).
struct Rng(u64);
impl Rng {
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        lo + (hi - lo) * ((self.0 >> 11) as f64 / (1u64 << 53) as f64)
    }
    fn vec(&mut self, r: f64) -> Vector3<f64> {
        Vector3::new(
            self.uniform(-r, r),
            self.uniform(-r, r),
            self.uniform(-r, r),
        )
    }
}

fn single(surface: Surface) -> WirePath {
    WirePath::single_span("test", vec![Obstacle::new("obs", surface)]).unwrap()
}

fn general() -> WrapSettings {
    WrapSettings {
        closed_form: false,
        ..WrapSettings::default()
    }
}

#[test]
fn great_circle_between_surface_points() {
    // points on the sphere: the wire is the great-circle arc R·acos(p̂·q̂)
    let r = 1.3;
    let mut rng = Rng(7);
    for _ in 0..100 {
        let p = rng.vec(1.0).normalize() * r;
        let q = rng.vec(1.0).normalize() * r;
        let w = wrap_sphere(&p, &q, r, None);
        let expected = r * p.normalize().dot(&q.normalize()).clamp(-1.0, 1.0).acos();
        assert!(
            (w.length - expected).abs() < 1e-12,
            "{} vs {}",
            w.length,
            expected
        );
    }
}

#[test]
fn sphere_wrap_matches_planar_formula() {
    // L = √(p²−R²) + √(q²−R²) + R(θ − acos(R/p) − acos(R/q)) when it wraps
    let r = 0.7;
    let mut rng = Rng(11);
    let mut nwrap = 0;
    for _ in 0..500 {
        let p = rng.vec(3.0);
        let q = rng.vec(3.0);
        if p.norm() <= r || q.norm() <= r {
            continue;
        }
        let w = wrap_sphere(&p, &q, r, None);
        let (dp, dq) = (p.norm(), q.norm());
        let theta = p.normalize().dot(&q.normalize()).clamp(-1.0, 1.0).acos();
        let arc = theta - (r / dp).acos() - (r / dq).acos();
        let expected = if arc > 0.0 {
            (dp * dp - r * r).sqrt() + (dq * dq - r * r).sqrt() + r * arc
        } else {
            (p - q).norm()
        };
        assert!((w.length - expected).abs() < 1e-12);
        assert_eq!(w.wrapped, arc > 0.0);
        if w.wrapped {
            nwrap += 1;
            // contact points on the surface, segments tangent to it
            for (t, u) in [
                (w.contact_start, w.direction_start),
                (w.contact_end, w.direction_end),
            ] {
                assert!((t.norm() - r).abs() < 1e-12);
                assert!(t.dot(&u).abs() < 1e-12);
            }
            assert!((w.arc_length - r * arc).abs() < 1e-12);
        }
    }
    assert!(nwrap > 30, "{nwrap}");
}

#[test]
fn sphere_side_hint_goes_the_long_way() {
    let p = Vector3::new(2.0, 0.1, 0.0);
    let q = Vector3::new(-2.0, 0.1, 0.0);
    let short = wrap_sphere(&p, &q, 1.0, None);
    let long = wrap_sphere(&p, &q, 1.0, Some(&Vector3::new(0.0, -1.0, 0.0)));
    assert!(short.contact_start.y > 0.0 && long.contact_start.y < 0.0);
    // the two ways differ by the angle 2·atan(0.1/2) of the arcs, times R
    let dtheta = 2.0 * 2.0 * (0.1f64 / 2.0).atan();
    assert!((long.length - short.length - dtheta).abs() < 1e-12);
}

/// OpenSim testWrapCylinder.cpp: r = 1, axis z; expected tangent points and *wrap* (arc)
/// lengths, tolerance 1e-9; also with start and end swapped.
#[test]
fn opensim_wrap_cylinder_cases() {
    let cases = [
        (
            Vector3::new(2.0, 0.9, 0.0),
            Vector3::new(-2.0, 1.0, 0.0),
            Vector3::new(0.0505759009075089, 0.998720220205536, 0.0),
            Vector3::new(0.0, 1.0, 0.0),
            0.0505974872969326,
        ),
        (
            Vector3::new(2.0, -2.0, 0.0),
            Vector3::new(-2.0, 2.1, 0.0),
            Vector3::new(0.911437827766147, 0.411437827766148, 0.0),
            Vector3::new(0.441911556159668, 0.897058624913969, 0.0),
            0.689036814042993,
        ),
    ];
    for (p, q, r1, r2, arc) in cases {
        for reversed in [false, true] {
            let (a, b, t1, t2) = if reversed {
                (q, p, r2, r1)
            } else {
                (p, q, r1, r2)
            };
            let w = wrap_cylinder(&a, &b, 1.0, None);
            assert!(w.wrapped);
            assert!(
                (w.arc_length - arc).abs() < 1e-9,
                "{} vs {arc}",
                w.arc_length
            );
            assert!((w.contact_start - t1).amax() < 1e-9);
            assert!((w.contact_end - t2).amax() < 1e-9);
            // the total path length these numbers imply
            let total = (w.contact_start - a).norm() + arc + (b - w.contact_end).norm();
            assert!((w.length - total).abs() < 1e-9);
        }
    }
    // inside the cylinder: OpenSim reports no wrap; we refuse it as an error
    let path = single(Surface::Cylinder { radius: 1.0 });
    let mut data = WrapData::new(&path);
    let e = solve_path(
        &path,
        &mut data,
        &[Vector3::zeros(), Vector3::zeros()],
        &[SE3::identity()],
        &WrapSettings::default(),
    );
    assert!(matches!(
        e,
        Err(WrapError::PointInsideObstacle { point: 0, .. })
    ));
}

#[test]
fn cylinder_helix_closed_forms() {
    let r = 0.8;
    let mut rng = Rng(3);
    for _ in 0..300 {
        let p = rng.vec(3.0);
        let q = rng.vec(3.0);
        if p.xy().norm() <= r || q.xy().norm() <= r {
            continue;
        }
        let w = wrap_cylinder(&p, &q, r, None);
        let flat = wrap_cylinder(
            &Vector3::new(p.x, p.y, 0.0),
            &Vector3::new(q.x, q.y, 0.0),
            r,
            None,
        );
        assert!((w.length - flat.length.hypot(q.z - p.z)).abs() < 1e-12);
        if w.wrapped {
            // helix on the surface: √((Rφ)² + Δz²) with φ the unwrapped angle
            let phi = flat.arc_length / r;
            let dz = w.contact_end.z - w.contact_start.z;
            assert!((w.arc_length - (r * phi).hypot(dz)).abs() < 1e-12);
            for (t, u) in [
                (w.contact_start, w.direction_start),
                (w.contact_end, w.direction_end),
            ] {
                assert!((t.xy().norm() - r).abs() < 1e-12);
                assert!(Vector3::new(t.x, t.y, 0.0).dot(&u).abs() < 1e-12);
            }
        }
    }
}

fn fd_check(
    path: &WirePath,
    pts: &[Vector3<f64>],
    poses: &[SE3],
    settings: &WrapSettings,
    tol: f64,
) {
    let mut data = WrapData::new(path);
    solve_path(path, &mut data, pts, poses, settings).unwrap();
    let g = data.clone();
    let h = 1e-6;
    let mut worst: f64 = 0.0;
    let mut d2 = WrapData::new(path);
    let len = |pts: &[Vector3<f64>], poses: &[SE3], d2: &mut WrapData| {
        d2.clone_from(&g);
        solve_path(path, d2, pts, poses, settings).unwrap()
    };
    // points
    for i in 0..pts.len() {
        for j in 0..3 {
            let (mut a, mut b) = (pts.to_vec(), pts.to_vec());
            a[i][j] += h;
            b[i][j] -= h;
            let fd = (len(&a, poses, &mut d2) - len(&b, poses, &mut d2)) / (2.0 * h);
            worst = worst.max((fd - g.dlen_dpoint[i][j]).abs());
            assert!(
                (fd - g.dlen_dpoint[i][j]).abs() < tol,
                "point {i}.{j}: fd {fd} vs {}",
                g.dlen_dpoint[i][j]
            );
        }
    }
    // obstacle twists: world_from_obstacle ← exp(ξ) ∘ world_from_obstacle with ξ about the
    // obstacle origin (v, ω world)
    for o in 0..poses.len() {
        for j in 0..6 {
            let moved = |s: f64| {
                let mut xs = poses.to_vec();
                let mut xi = Vector6::zeros();
                xi[j] = s;
                let c = xs[o].translation;
                let rot = SO3::exp(&Vector3::new(xi[3], xi[4], xi[5]));
                xs[o] = SE3::new(
                    rot.compose(&xs[o].rotation),
                    c + Vector3::new(xi[0], xi[1], xi[2]),
                );
                xs
            };
            let fd = (len(pts, &moved(h), &mut d2) - len(pts, &moved(-h), &mut d2)) / (2.0 * h);
            worst = worst.max((fd - g.dlen_dobstacle[o][j]).abs());
            assert!(
                (fd - g.dlen_dobstacle[o][j]).abs() < tol,
                "obstacle {o}.{j}: fd {fd} vs {}",
                g.dlen_dobstacle[o][j]
            );
        }
    }
    report(
        &format!(
            "{:?} gradient vs central FD (abs)",
            path.obstacles[0].surface
        ),
        worst,
    );
}

fn pose(rng: &mut Rng) -> SE3 {
    SE3::new(SO3::exp(&rng.vec(1.5)), rng.vec(0.5))
}

#[test]
fn closed_form_gradients_match_finite_differences() {
    let mut rng = Rng(21);
    for surface in [
        Surface::Sphere { radius: 0.9 },
        Surface::Cylinder { radius: 0.6 },
    ] {
        let path = single(surface);
        let mut n = 0;
        while n < 20 {
            let x = pose(&mut rng);
            let pts = [x.act(&rng.vec(3.0)), x.act(&rng.vec(3.0))];
            let mut d = WrapData::new(&path);
            let Ok(_) = solve_path(&path, &mut d, &pts, &[x], &WrapSettings::default()) else {
                continue;
            };
            if !d.contacts[0].active {
                continue;
            }
            fd_check(&path, &pts, &[x], &WrapSettings::default(), 1e-7);
            n += 1;
        }
    }
}

#[test]
fn solver_matches_closed_forms_on_sphere_and_cylinder() {
    let mut rng = Rng(5);
    for surface in [
        Surface::Sphere { radius: 1.0 },
        Surface::Cylinder { radius: 0.5 },
    ] {
        let path = single(surface);
        let mut n = 0;
        let mut worst: f64 = 0.0;
        let mut iters = 0;
        while n < 30 {
            let x = pose(&mut rng);
            let pts = [x.act(&rng.vec(3.0)), x.act(&rng.vec(3.0))];
            let mut d = WrapData::new(&path);
            let Ok(exact) = solve_path(&path, &mut d, &pts, &[x], &WrapSettings::default()) else {
                continue;
            };
            if !d.contacts[0].active || d.contacts[0].arc_length < 0.05 {
                continue;
            }
            // Newton from a warm start of perturbed end points (the cold start would already
            // be the closed form)
            let mut g = WrapData::new(&path);
            let off = [pts[0] + rng.vec(0.15), pts[1] + rng.vec(0.15)];
            if solve_path(&path, &mut g, &off, &[x], &general()).is_err() || !g.contacts[0].active {
                continue;
            }
            let l = solve_path(&path, &mut g, &pts, &[x], &general()).unwrap();
            assert!(g.iterations >= 2, "{}", g.iterations);
            iters = iters.max(g.iterations);
            // the warm start may keep the other way around (homotopy continuation): compare
            // with the closed form on the side of the Newton arc
            let c = g.contacts[0];
            let inv = x.inverse();
            let side = inv.act(&c.start) + inv.act(&c.end);
            let (pl, ql) = (inv.act(&pts[0]), inv.act(&pts[1]));
            let same_side = match surface {
                Surface::Sphere { radius } => wrap_sphere(&pl, &ql, radius, Some(&side)),
                Surface::Cylinder { radius } => wrap_cylinder(&pl, &ql, radius, Some(&side)),
                _ => unreachable!(),
            };
            assert!(
                same_side.length >= exact - 1e-12,
                "{} < {exact}",
                same_side.length
            );
            worst = worst.max((l - same_side.length).abs());
            n += 1;
        }
        report(&format!("{surface:?} Newton vs closed form (m)"), worst);
        report(
            &format!("{surface:?} Newton max iterations from perturbed warm start"),
            iters as f64,
        );
        assert!(worst < 1e-10, "{surface:?}: {worst}");
    }
}

/// Simbody `CableSubsystemTestHelper` check (a): perturb each natural correction by 1e-5 and
/// compare the change of the path error with the Jacobian's prediction (0.1 %).
#[test]
fn path_error_jacobian_matches_perturbation() {
    use crate::ngv::{Workspace, apply_correction, evaluate, path_error};
    let surfaces = [
        Surface::Sphere { radius: 1.0 },
        Surface::Ellipsoid {
            semi_axes: Vector3::new(1.0, 1.5, 0.8),
        },
        Surface::Torus {
            major_radius: 2.0,
            minor_radius: 0.6,
        },
        Surface::Cylinder { radius: 0.7 },
        // half-height 0.5: random geodesics of length 0.2–1.5 often cross a seam
        Surface::Capsule {
            radius: 0.7,
            half_height: 0.5,
        },
    ];
    let mut rng = Rng(99);
    let step = 0.002;
    for trial in 0..10 {
        // three obstacles in a row along x, random geodesic states (not a solution)
        let m = 3;
        let picks: Vec<Surface> = (0..m)
            .map(|i| surfaces[(trial + i) % surfaces.len()])
            .collect();
        let poses: Vec<SE3> = (0..m)
            .map(|i| {
                SE3::new(
                    SO3::exp(&rng.vec(1.0)),
                    Vector3::new(6.0 * i as f64, 0.0, 0.0),
                )
            })
            .collect();
        let mut contacts: Vec<Contact> = Vec::new();
        for s in &picks {
            let p = s.project(&rng.vec(2.0));
            let n = s.normal(&p);
            let t = rng.vec(1.0);
            let t = (t - n * n.dot(&t)).normalize();
            let mut c = Contact {
                obstacle: contacts.len(),
                active: true,
                start: Vector3::zeros(),
                end: Vector3::zeros(),
                start_tangent: Vector3::zeros(),
                end_tangent: Vector3::zeros(),
                arc_length: rng.uniform(0.2, 1.5),
                local_start: p,
                local_tangent: t,
            };
            c.local_tangent = t;
            contacts.push(c);
        }
        let a = Vector3::new(-4.0, 1.0, 0.5);
        let b = Vector3::new(6.0 * m as f64 + 3.0, -1.0, 0.3);
        let mut ws = Workspace::new(m, m);
        let fill = |ws: &mut Workspace, cs: &[Contact]| {
            for k in 0..m {
                ws.geo[k] = evaluate(&picks[k], &poses[k], &cs[k], step * picks[k].length_scale());
            }
        };
        fill(&mut ws, &contacts);
        path_error(&mut ws, m, &a, &b, true);
        let (jac, err0) = (ws.jac.clone(), ws.err[..4 * m].to_vec());
        let n = 4 * m;
        let eps = 1e-5;
        let mut worst: f64 = 0.0;
        for col in 0..n {
            let mut cs = contacts.clone();
            let mut q = [0.0; 4];
            q[col % 4] = eps;
            apply_correction(&picks[col / 4], &mut cs[col / 4], &q);
            fill(&mut ws, &cs);
            path_error(&mut ws, m, &a, &b, false);
            let mut num = 0.0;
            let mut den = 0.0;
            for row in 0..n {
                let fd = (ws.err[row] - err0[row]) / eps;
                num += (fd - jac[row * n + col]).powi(2);
                den += jac[row * n + col].powi(2);
            }
            let rel = (num / den.max(1e-30)).sqrt();
            worst = worst.max(rel);
            assert!(
                rel < 1e-3,
                "trial {trial} column {col} ({:?}): relative error {rel}",
                picks[col / 4]
            );
        }
        report(
            &format!("jacobian trial {trial} worst column relative error"),
            worst,
        );
    }
}

fn world_path(obstacles: Vec<Obstacle>) -> WirePath {
    WirePath::single_span("multi", obstacles).unwrap()
}

/// Simbody TestCableSpan.cpp `testSimpleCable`: torus, ellipsoid, torus, cylinder placed so
/// that every contact is a quarter circle; L = 1 + 3.5 + 3 + 6 + 1.5 + ½π(1 + 1 + 1.5 + 2).
#[test]
fn simbody_simple_cable_quarter_arcs() {
    let ry = SO3::exp(&Vector3::new(0.0, 0.5 * PI, 0.0));
    let obstacles = vec![
        Obstacle::new(
            "torus",
            Surface::Torus {
                major_radius: 10.0,
                minor_radius: 1.0,
            },
        )
        .with_contact_hint(Vector3::new(0.0, -9.0, 0.0)),
        Obstacle::new(
            "ellipsoid",
            Surface::Ellipsoid {
                semi_axes: Vector3::new(1.0, 1.0, 6.0),
            },
        )
        .with_contact_hint(Vector3::new(1.0, 1.0, 0.5)),
        Obstacle::new(
            "torus2",
            Surface::Torus {
                major_radius: 10.0,
                minor_radius: 1.5,
            },
        )
        .with_contact_hint(Vector3::new(0.0, 1.0, 0.0)),
        Obstacle::new("cylinder", Surface::Cylinder { radius: 2.0 })
            .with_contact_hint(Vector3::new(0.0, -1.0, 0.0)),
    ];
    let poses = [
        SE3::new(ry, Vector3::new(1.0, 11.0, 0.0)),
        SE3::new(SO3::identity(), Vector3::new(4.5, 1.0, 0.0)),
        SE3::new(ry, Vector3::new(4.0, -12.0, 0.0)),
        SE3::new(SO3::identity(), Vector3::new(-2.0, -1.5, 0.0)),
    ];
    let path = world_path(obstacles);
    let mut data = WrapData::new(&path);
    let pts = [Vector3::zeros(), Vector3::new(-4.0, 0.0, 0.0)];
    let settings = WrapSettings {
        integrator_step: 0.005,
        ..WrapSettings::default()
    };
    let l = solve_path(&path, &mut data, &pts, &poses, &settings).unwrap();
    let expected = 15.0 + 0.5 * PI * 5.5;
    assert!((expected - 23.6394).abs() < 1e-4);
    report(
        "simbody simple cable length error (m)",
        (l - expected).abs(),
    );
    report("simbody simple cable iterations", data.iterations as f64);
    assert!(
        (l - expected).abs() < 1e-9,
        "length {l} vs {expected}: {:e}",
        l - expected
    );
    let arcs = [1.0, 1.0, 1.5, 2.0];
    let ends = [
        (Vector3::new(0.0, 1.0, 0.0), Vector3::new(1.0, 2.0, 0.0)),
        (Vector3::new(4.5, 2.0, 0.0), Vector3::new(5.5, 1.0, 0.0)),
        (Vector3::new(5.5, -2.0, 0.0), Vector3::new(4.0, -3.5, 0.0)),
        (Vector3::new(-2.0, -3.5, 0.0), Vector3::new(-4.0, -1.5, 0.0)),
    ];
    for (i, c) in data.contacts.iter().enumerate() {
        assert!(c.active);
        assert!(
            (c.arc_length - 0.5 * PI * arcs[i]).abs() < 1e-9,
            "{i}: {}",
            c.arc_length
        );
        assert!(
            (c.start - ends[i].0).norm() < 1e-8 && (c.end - ends[i].1).norm() < 1e-8,
            "{i}: {c:?}"
        );
    }
}

#[test]
fn torus_circles_and_round_ellipsoid() {
    let s = general();
    // outer equator of a torus (R + r)·θ: wire in the z = 0 plane around the outside
    let (rr, r) = (2.0, 0.5);
    // the chord between the end points crosses the tube twice and grazes the inner equator;
    // the contact hint picks the outer-equator homotopy class
    let torus = Obstacle::new(
        "obs",
        Surface::Torus {
            major_radius: rr,
            minor_radius: r,
        },
    );
    let path = WirePath::single_span(
        "t",
        vec![torus.clone().with_contact_hint(Vector3::new(3.0, 0.0, 0.0))],
    )
    .unwrap();
    let mut d = WrapData::new(&path);
    let big = rr + r;
    // points on tangent lines of the outer equator: tangent at angle ±a, then length 1
    let a = 0.6f64;
    let at = |s: f64| {
        let t = Vector3::new(big * (s * a).cos(), big * (s * a).sin(), 0.0);
        let u = Vector3::new(-(s * a).sin(), (s * a).cos(), 0.0) * s;
        t + u * 1.0
    };
    let l = solve_path(&path, &mut d, &[at(-1.0), at(1.0)], &[SE3::identity()], &s).unwrap();
    let expected = 2.0 + big * 2.0 * a;
    report("torus outer equator error (m)", (l - expected).abs());
    assert!(
        (l - expected).abs() < 1e-9,
        "torus equator {l} vs {expected}: {:e}",
        l - expected
    );
    // meridian of the tube r·θ: wire over the tube in the xz plane at x = R
    let b = 0.8f64;
    let mer = |s: f64| {
        let n = Vector3::new((s * b).sin(), 0.0, (s * b).cos());
        let t = Vector3::new(rr, 0.0, 0.0) + n * r;
        let u = Vector3::new((s * b).cos(), 0.0, -(s * b).sin()) * s;
        t + u * 1.0
    };
    let path = WirePath::single_span(
        "t",
        vec![torus.with_contact_hint(Vector3::new(rr, 0.0, 1.0))],
    )
    .unwrap();
    let mut d = WrapData::new(&path);
    let l = solve_path(
        &path,
        &mut d,
        &[mer(-1.0), mer(1.0)],
        &[SE3::identity()],
        &s,
    )
    .unwrap();
    let expected = 2.0 + r * 2.0 * b;
    report("torus meridian error (m)", (l - expected).abs());
    assert!(
        (l - expected).abs() < 5e-9,
        "torus meridian {l} vs {expected}: {:e}",
        l - expected
    );
    // an ellipsoid with equal semi-axes is a sphere: integrated geodesics vs the closed form
    let mut rng = Rng(17);
    let ell = single(Surface::Ellipsoid {
        semi_axes: Vector3::new(0.9, 0.9, 0.9),
    });
    let mut n = 0;
    let mut worst: f64 = 0.0;
    while n < 10 {
        let (p, q) = (rng.vec(3.0), rng.vec(3.0));
        let w = wrap_sphere(&p, &q, 0.9, None);
        if p.norm() < 1.0 || q.norm() < 1.0 || !w.wrapped || w.arc_length < 0.1 {
            continue;
        }
        let mut d = WrapData::new(&ell);
        let l = solve_path(&ell, &mut d, &[p, q], &[SE3::identity()], &s).unwrap();
        worst = worst.max((l - w.length).abs());
        n += 1;
    }
    report("round ellipsoid vs sphere closed form (m)", worst);
    assert!(worst < 1e-9, "round ellipsoid vs sphere: {worst:e}");
}

#[test]
fn solver_gradients_match_finite_differences_on_all_surfaces() {
    let mut rng = Rng(8);
    let surfaces = [
        Surface::Ellipsoid {
            semi_axes: Vector3::new(0.6, 0.9, 1.2),
        },
        Surface::Torus {
            major_radius: 1.5,
            minor_radius: 0.5,
        },
        Surface::Sphere { radius: 0.8 },
        Surface::Cylinder { radius: 0.6 },
        Surface::Capsule {
            radius: 0.6,
            half_height: 0.4,
        },
        Surface::CappedCylinder {
            radius: 0.6,
            half_height: 2.0,
        },
    ];
    for surface in surfaces {
        let path = single(surface);
        let mut n = 0;
        let mut tries = 0;
        while n < 5 && tries < 500 {
            tries += 1;
            let x = pose(&mut rng);
            let pts = [x.act(&rng.vec(3.0)), x.act(&rng.vec(3.0))];
            let mut d = WrapData::new(&path);
            let Ok(_) = solve_path(&path, &mut d, &pts, &[x], &general()) else {
                continue;
            };
            if !d.contacts[0].active || d.contacts[0].arc_length < 0.05 {
                continue;
            }
            fd_check(&path, &pts, &[x], &general(), 1e-6);
            n += 1;
        }
        assert_eq!(n, 5, "{surface:?}: too few wrapped samples");
    }
}

/// Length rate against a central difference of the length along a random motion of the
/// points and obstacles (Simbody: 5e-3 relative); several obstacles and a via point.
#[test]
fn length_rate_matches_finite_difference() {
    let obstacles = vec![
        Obstacle::new(
            "ell",
            Surface::Ellipsoid {
                semi_axes: Vector3::new(0.5, 0.7, 0.9),
            },
        ),
        Obstacle::new(
            "tor",
            Surface::Torus {
                major_radius: 1.0,
                minor_radius: 0.3,
            },
        ),
        Obstacle::new("sph", Surface::Sphere { radius: 0.5 }),
        Obstacle::new("cyl", Surface::Cylinder { radius: 0.4 }),
    ];
    let path = WirePath::new("rate", obstacles, vec![vec![0, 1], vec![2, 3]]).unwrap();
    let pts = [
        Vector3::new(-3.0, 0.3, 0.1),
        Vector3::new(3.2, 0.2, 0.0),
        Vector3::new(6.0, -0.3, 0.2),
    ];
    let poses0 = [
        SE3::new(
            SO3::exp(&Vector3::new(0.2, 0.1, 0.0)),
            Vector3::new(-1.5, -0.2, 0.0),
        ),
        SE3::new(
            SO3::exp(&Vector3::new(1.5, 0.0, 0.2)),
            Vector3::new(1.0, 0.9, 0.0),
        ),
        SE3::new(SO3::identity(), Vector3::new(4.0, -0.6, 0.0)),
        SE3::new(
            SO3::exp(&Vector3::new(1.3, 0.2, 0.0)),
            Vector3::new(5.0, 0.2, 0.0),
        ),
    ];
    let mut rng = Rng(4);
    let vel: Vec<Vector3<f64>> = (0..3).map(|_| rng.vec(1.0)).collect();
    let tw: Vec<Vector6<f64>> = (0..4)
        .map(|_| {
            let (v, w) = (rng.vec(0.5), rng.vec(0.5));
            Vector6::new(v.x, v.y, v.z, w.x, w.y, w.z)
        })
        .collect();
    let at = |t: f64| {
        let p: Vec<Vector3<f64>> = pts.iter().zip(&vel).map(|(p, v)| p + v * t).collect();
        let x: Vec<SE3> = poses0
            .iter()
            .zip(&tw)
            .map(|(x, xi)| {
                let rot = SO3::exp(&(Vector3::new(xi[3], xi[4], xi[5]) * t));
                SE3::new(
                    rot.compose(&x.rotation),
                    x.translation + Vector3::new(xi[0], xi[1], xi[2]) * t,
                )
            })
            .collect();
        (p, x)
    };
    let mut d = WrapData::new(&path);
    let (p, x) = at(0.0);
    solve_path(&path, &mut d, &p, &x, &general()).unwrap();
    assert!(
        d.contacts.iter().filter(|c| c.active).count() >= 2,
        "{:?}",
        d.contacts
    );
    let rate = length_rate(&d, &vel, &tw).unwrap();
    let h = 1e-6;
    let mut e = d.clone();
    let (p, x) = at(h);
    let lp = solve_path(&path, &mut e, &p, &x, &general()).unwrap();
    let mut e = d.clone();
    let (p, x) = at(-h);
    let lm = solve_path(&path, &mut e, &p, &x, &general()).unwrap();
    let fd = (lp - lm) / (2.0 * h);
    report(
        "length rate relative error vs FD",
        (rate - fd).abs() / rate.abs(),
    );
    assert!(
        (rate - fd).abs() < 1e-6 * rate.abs().max(1.0),
        "rate {rate} vs fd {fd}"
    );
}

/// Simbody testViaPoints: straight segments through three via points, 1 + 2 + 4 + √5.
#[test]
fn via_points_only() {
    let path = WirePath::new("via", vec![], vec![vec![]; 4]).unwrap();
    let mut d = WrapData::new(&path);
    let pts = [
        Vector3::zeros(),
        Vector3::new(0.0, 1.0, 0.0),
        Vector3::new(0.0, 1.0, 2.0),
        Vector3::new(-4.0, 1.0, 2.0),
        Vector3::new(-4.0, 0.0, 0.0),
    ];
    let l = solve_path(&path, &mut d, &pts, &[], &WrapSettings::default()).unwrap();
    assert!((l - (7.0 + 5f64.sqrt())).abs() < 1e-14);
    // force directions: the origin is pulled toward the first via point
    assert_eq!(d.direction_next[0], Vector3::new(0.0, 1.0, 0.0));
    assert_eq!(d.direction_prev[0], Vector3::zeros());
}

/// Simbody testSolverOptimum: unit sphere, ends at (tan 22.5°, ±1, 0). The shortest path
/// touches at (cos 45°, ±sin 45°, 0); plain Scholz Newton can end on the longest one.
#[test]
fn shortest_not_longest_path() {
    let path = single(Surface::Sphere { radius: 1.0 });
    let t = (22.5f64).to_radians().tan();
    let pts = [Vector3::new(t, 1.0, 0.0), Vector3::new(t, -1.0, 0.0)];
    let mut d = WrapData::new(&path);
    solve_path(&path, &mut d, &pts, &[SE3::identity()], &general()).unwrap();
    let c = d.contacts[0];
    let s = 0.5f64.sqrt();
    let (a, b) = (Vector3::new(s, s, 0.0), Vector3::new(s, -s, 0.0));
    assert!(
        (c.start - a).norm() < 1e-6 && (c.end - b).norm() < 1e-6,
        "{c:?}"
    );
}

#[test]
fn warm_start_saves_iterations_and_swapping_ends_keeps_length() {
    let path = single(Surface::Torus {
        major_radius: 1.5,
        minor_radius: 0.5,
    });
    let (p, q) = (Vector3::new(-3.0, 1.5, 0.3), Vector3::new(3.0, 1.6, -0.2));
    let x = SE3::new(SO3::exp(&Vector3::new(0.1, 0.2, 0.0)), Vector3::zeros());
    let mut d = WrapData::new(&path);
    let l0 = solve_path(&path, &mut d, &[p, q], &[x], &general()).unwrap();
    let cold = d.iterations;
    assert!(d.contacts[0].active);
    let dp = Vector3::new(1e-3, 0.0, 0.0);
    let l1 = solve_path(&path, &mut d, &[p + dp, q], &[x], &general()).unwrap();
    let warm = d.iterations;
    assert!(warm < cold && warm <= 3, "warm {warm} cold {cold}");
    assert!((l1 - l0 - d.dlen_dpoint[0].dot(&dp)).abs() < 1e-6);
    let mut e = WrapData::new(&path);
    let lr = solve_path(&path, &mut e, &[q, p + dp], &[x], &general()).unwrap();
    assert!((lr - l1).abs() < 1e-9, "{lr} vs {l1}");
}

#[test]
fn bad_input_is_a_typed_error() {
    let e = WirePath::single_span(
        "x",
        vec![Obstacle::new("s", Surface::Sphere { radius: -1.0 })],
    );
    assert!(matches!(
        e,
        Err(WrapError::DegenerateObstacle {
            dimension: "radius",
            ..
        })
    ));
    let e = WirePath::single_span(
        "x",
        vec![Obstacle::new(
            "t",
            Surface::Torus {
                major_radius: 0.5,
                minor_radius: 1.0,
            },
        )],
    );
    assert!(matches!(e, Err(WrapError::DegenerateObstacle { .. })));
    let e = WirePath::single_span(
        "x",
        vec![Obstacle::new(
            "e",
            Surface::Ellipsoid {
                semi_axes: Vector3::new(1.0, f64::NAN, 1.0),
            },
        )],
    );
    assert!(matches!(e, Err(WrapError::DegenerateObstacle { .. })));
    let e = WirePath::new("x", vec![], vec![vec![3]]);
    assert!(matches!(e, Err(WrapError::InvalidModel { .. })));
    let path = single(Surface::Ellipsoid {
        semi_axes: Vector3::new(1.0, 2.0, 3.0),
    });
    let mut d = WrapData::new(&path);
    let id = [SE3::identity()];
    let s = WrapSettings::default();
    let inside = solve_path(
        &path,
        &mut d,
        &[Vector3::new(0.0, 1.9, 0.0), Vector3::new(5.0, 0.0, 0.0)],
        &id,
        &s,
    );
    match inside {
        Err(WrapError::PointInsideObstacle {
            obstacle,
            point,
            value,
        }) => {
            assert_eq!((obstacle.as_str(), point), ("obs", 0));
            assert!(value < 0.0);
        }
        other => panic!("{other:?}"),
    }
    let nan = solve_path(
        &path,
        &mut d,
        &[
            Vector3::new(f64::NAN, 0.0, 0.0),
            Vector3::new(5.0, 0.0, 0.0),
        ],
        &id,
        &s,
    );
    assert!(matches!(
        nan,
        Err(WrapError::NonFinite {
            what: "point",
            index: 0
        })
    ));
    let short = solve_path(&path, &mut d, &[Vector3::new(5.0, 0.0, 0.0)], &id, &s);
    assert!(matches!(short, Err(WrapError::DimensionMismatch { .. })));
    let zero_step = WrapSettings {
        integrator_step: 0.0,
        ..general()
    };
    let e = solve_path(
        &path,
        &mut d,
        &[Vector3::new(-5.0, 0.1, 0.2), Vector3::new(5.0, 0.0, 0.3)],
        &id,
        &zero_step,
    );
    assert!(matches!(
        e,
        Err(WrapError::InvalidSettings {
            setting: "integrator_step",
            ..
        })
    ));
    let other = single(Surface::Sphere { radius: 1.0 });
    let mut wrong = WrapData::new(&WirePath::new("two", vec![], vec![vec![], vec![]]).unwrap());
    let e = solve_path(
        &other,
        &mut wrong,
        &[Vector3::new(5.0, 0.0, 0.0), Vector3::new(-5.0, 0.0, 0.0)],
        &id,
        &s,
    );
    assert!(matches!(e, Err(WrapError::InvalidModel { .. })));
    // an iteration limit too small: NoConvergence naming the obstacle, finite residual
    let tight = WrapSettings {
        max_iterations: 1,
        ..general()
    };
    let r = solve_path(
        &path,
        &mut d,
        &[Vector3::new(-5.0, 0.1, 0.2), Vector3::new(5.0, 0.0, 0.3)],
        &id,
        &tight,
    );
    match r {
        Err(WrapError::NoConvergence {
            obstacle, residual, ..
        }) => {
            assert_eq!(obstacle, "obs");
            assert!(residual.is_finite() && residual > 0.0);
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn serde_round_trip() {
    let path = WirePath::single_span(
        "p",
        vec![Obstacle::new("s", Surface::Sphere { radius: 1.0 }).with_side(Vector3::y())],
    )
    .unwrap();
    let json = serde_json::to_string(&path).unwrap();
    let back: WirePath = serde_json::from_str(&json).unwrap();
    assert_eq!(back, path);
    let mut d = WrapData::new(&path);
    let pts = [Vector3::new(2.0, 0.0, 0.1), Vector3::new(-2.0, 0.0, 0.0)];
    let l = solve_path(&path, &mut d, &pts, &[SE3::identity()], &general()).unwrap();
    let mut d2: WrapData = serde_json::from_str(&serde_json::to_string(&d).unwrap()).unwrap();
    assert_eq!(d2.length, l);
    // a deserialised workspace regrows once and warm-starts
    let l2 = solve_path(&path, &mut d2, &pts, &[SE3::identity()], &general()).unwrap();
    assert!((l2 - l).abs() < 1e-12 && d2.iterations == 0);
}

/// Dense sweep of an end point through lift-off/touchdown: the length is continuous, its
/// analytic slope matches the finite difference at every sample and has no jump (C¹).
/// Sweeps the end point from `b0` to `b1` in `n` steps over one obstacle; asserts C¹
/// (trapezoid rule on the analytic slope predicts each length step to 0.1 h², slope steps
/// below 0.02) and that the sweep crosses lift-off.
fn sweep(
    surface: Surface,
    settings: WrapSettings,
    x: SE3,
    a: Vector3<f64>,
    b0: Vector3<f64>,
    b1: Vector3<f64>,
) {
    let path = single(surface);
    let mut d = WrapData::new(&path);
    let n = 400;
    let db = (b1 - b0) / n as f64;
    let h = db.norm();
    let dir = db / h;
    let mut prev: Option<(f64, f64)> = None;
    let (mut wrapped, mut free) = (0, 0);
    let mut worst: f64 = 0.0;
    for i in 0..=n {
        let b = b0 + db * i as f64;
        let l = solve_path(&path, &mut d, &[a, b], &[x], &settings).unwrap();
        let slope = d.dlen_dpoint[1].dot(&dir);
        if d.contacts[0].active {
            wrapped += 1
        } else {
            free += 1
        }
        if let Some((lp, sp)) = prev {
            let predicted = 0.5 * (sp + slope) * h;
            worst = worst.max((l - lp - predicted).abs() / (h * h));
            assert!(
                (l - lp - predicted).abs() < 0.1 * h * h,
                "{surface:?} step {i}: {} vs {predicted}",
                l - lp
            );
            assert!(
                (slope - sp).abs() < 0.02,
                "{surface:?} step {i}: slope jump {sp} → {slope}"
            );
        }
        prev = Some((l, slope));
    }
    report(
        &format!(
            "{surface:?} closed_form={} sweep worst |ΔL − trapezoid|/h²",
            settings.closed_form
        ),
        worst,
    );
    assert!(
        wrapped > 20 && free > 20,
        "{surface:?}: {wrapped} wrapped, {free} free"
    );
}

/// Dense sweeps of an end point through lift-off/touchdown on every surface: the length is
/// continuous and its analytic slope has no jump (C¹).
#[test]
fn sweeps_through_lift_off_are_c1() {
    let a = Vector3::new(3.0, 0.6, 0.2);
    let (b0, b1) = (Vector3::new(-3.0, 0.2, -0.1), Vector3::new(-3.0, 1.8, -0.1));
    let id = SE3::identity();
    sweep(
        Surface::Sphere { radius: 1.0 },
        WrapSettings::default(),
        id,
        a,
        b0,
        b1,
    );
    sweep(
        Surface::Cylinder { radius: 1.0 },
        WrapSettings::default(),
        id,
        a,
        b0,
        b1,
    );
    sweep(Surface::Sphere { radius: 1.0 }, general(), id, a, b0, b1);
    sweep(Surface::Cylinder { radius: 1.0 }, general(), id, a, b0, b1);
    sweep(
        Surface::Ellipsoid {
            semi_axes: Vector3::new(1.0, 0.8, 1.3),
        },
        general(),
        id,
        a,
        b0,
        b1,
    );
    // torus with its axis along x: the wire runs over the top of the tube (y = R + r = 1)
    let x = SE3::new(
        SO3::exp(&Vector3::new(0.0, 0.5 * PI, 0.0)),
        Vector3::zeros(),
    );
    sweep(
        Surface::Torus {
            major_radius: 0.7,
            minor_radius: 0.3,
        },
        general(),
        x,
        Vector3::new(3.0, 0.9, 0.0),
        Vector3::new(-3.0, 0.8, 0.05),
        Vector3::new(-3.0, 1.6, 0.05),
    );
}

/// eye.md §4: a wire wrapped on the globe (sphere, centre O) has the moment vector m = T × u
/// of norm R (u toward the pulley), and rotating the insertion I (the globe) about an axis
/// changes the length at dL/dθ = dlen_dpoint · (axis × I) = −m · axis.
#[test]
fn eye_globe_moment_arm_is_the_radius() {
    let r = 0.012;
    let path = single(Surface::Sphere { radius: r });
    let mut d = WrapData::new(&path);
    let mut rng = Rng(12);
    let mut n = 0;
    while n < 50 {
        // pulley 20–30 mm from the centre, insertion on the globe
        let p = rng.vec(1.0).normalize() * rng.uniform(0.02, 0.03);
        let ins = rng.vec(1.0).normalize() * r;
        solve_path(
            &path,
            &mut d,
            &[p, ins],
            &[SE3::identity()],
            &WrapSettings::default(),
        )
        .unwrap();
        if !d.contacts[0].active || d.contacts[0].arc_length < 1e-4 {
            continue;
        }
        let c = d.contacts[0];
        // moment vector of the wire at the tangent point, about the centre
        let u = (p - c.start).normalize();
        let m = c.start.cross(&u);
        assert!((m.norm() - r).abs() < 1e-12);
        let axis = rng.vec(1.0).normalize();
        let rate = d.dlen_dpoint[1].dot(&axis.cross(&ins));
        assert!(
            (rate + m.dot(&axis)).abs() < 1e-14,
            "{rate} vs {}",
            -m.dot(&axis)
        );
        n += 1;
    }
}

#[test]
fn warm_start_iterations_in_small_steps() {
    // as in the bench: the end point moves 1e-4 per call
    for surface in [
        Surface::Ellipsoid {
            semi_axes: Vector3::new(1.0, 0.8, 1.2),
        },
        Surface::Sphere { radius: 1.0 },
    ] {
        let path = single(surface);
        let mut d = WrapData::new(&path);
        let p = [Vector3::new(3.0, 0.1, 0.05), Vector3::new(-3.0, -0.1, 0.1)];
        solve_path(&path, &mut d, &p, &[SE3::identity()], &general()).unwrap();
        let mut total = 0;
        for k in 1..=100 {
            let q = [p[0] + Vector3::new(0.0, 1e-4 * k as f64, 0.0), p[1]];
            solve_path(&path, &mut d, &q, &[SE3::identity()], &general()).unwrap();
            total += d.iterations;
        }
        report(
            &format!("{surface:?} mean warm iterations per 1e-4 step"),
            total as f64 / 100.0,
        );
        assert!(total <= 300, "{total}");
    }
}

/// Simbody testRobustInitialPath: the wire hooks over the tube of a torus (2, 0.5) far from
/// the straight line; from the contact hint the solver must reach L = 5.6513 ± 1e-3.
#[test]
fn simbody_robust_initial_path() {
    let torus = Obstacle::new(
        "torus",
        Surface::Torus {
            major_radius: 2.0,
            minor_radius: 0.5,
        },
    )
    .with_contact_hint(Vector3::new(0.0, -0.1, 0.0));
    let path = WirePath::single_span("robust", vec![torus]).unwrap();
    let mut d = WrapData::new(&path);
    let x = SE3::new(
        SO3::exp(&Vector3::new(0.0, 0.5 * PI, 0.0)),
        Vector3::new(0.0, 4.0, 0.0),
    );
    let settings = WrapSettings {
        max_iterations: 100,
        ..WrapSettings::default()
    };
    let pts = [Vector3::new(-0.1, 0.0, 0.0), Vector3::new(0.1, 0.0, 0.0)];
    let l = solve_path(&path, &mut d, &pts, &[x], &settings).unwrap();
    report("simbody robust initial path length", l);
    report(
        "simbody robust initial path iterations",
        d.iterations as f64,
    );
    assert!((l - 5.6513).abs() < 1e-3, "{l}");
}

// ---- capsule, capped cylinder and the parry queries ----

/// Random points at distance 1.2–3 from the axis with |z| ≤ `zmax`.
fn around_axis(rng: &mut Rng, zmax: f64) -> Vector3<f64> {
    let phi = rng.uniform(0.0, 2.0 * PI);
    let rho = rng.uniform(1.2, 3.0);
    Vector3::new(rho * phi.cos(), rho * phi.sin(), rng.uniform(-zmax, zmax))
}

/// A capsule wrap whose helix lies on the cylindrical part is the infinite cylinder's closed
/// form, by the closed form and by the solver on the composed geodesic; so is a capped
/// cylinder's.
#[test]
fn capsule_lateral_wraps_equal_the_cylinder_closed_form() {
    let (r, h) = (0.6, 1.5);
    let mut rng = Rng(31);
    let mut worst: f64 = 0.0;
    let mut n = 0;
    for _ in 0..1000 {
        let (p, q) = (around_axis(&mut rng, 1.2), around_axis(&mut rng, 1.2));
        let x = pose(&mut rng);
        let w = wrap_cylinder(&p, &q, r, None);
        if !w.wrapped || w.contact_start.z.abs() > h || w.contact_end.z.abs() > h {
            continue;
        }
        n += 1;
        for surface in [
            Surface::Capsule {
                radius: r,
                half_height: h,
            },
            Surface::CappedCylinder {
                radius: r,
                half_height: h,
            },
        ] {
            let path = single(surface);
            for settings in [WrapSettings::default(), general()] {
                let mut d = WrapData::new(&path);
                let l =
                    solve_path(&path, &mut d, &[x.act(&p), x.act(&q)], &[x], &settings).unwrap();
                worst = worst.max((l - w.length).abs());
                assert!(
                    (l - w.length).abs() < 1e-12,
                    "{surface:?} closed_form={}: {l} vs {}",
                    settings.closed_form,
                    w.length
                );
                let c = &d.contacts[0];
                assert!((c.start - x.act(&w.contact_start)).norm() < 1e-9);
            }
        }
    }
    report(
        "capsule/capped lateral wrap vs cylinder closed form (abs, m)",
        worst,
    );
    assert!(n > 150, "only {n} lateral wraps");
}

/// A capsule wrap over a hemisphere only is the sphere's closed form about the cap centre.
#[test]
fn capsule_cap_wraps_equal_the_sphere_closed_form() {
    let (r, h) = (0.7, 1.0);
    let surface = Surface::Capsule {
        radius: r,
        half_height: h,
    };
    let path = single(surface);
    let mut rng = Rng(41);
    let mut worst: f64 = 0.0;
    let mut n = 0;
    for _ in 0..1500 {
        let cap = if rng.uniform(0.0, 1.0) < 0.5 {
            1.0
        } else {
            -1.0
        };
        let c = Vector3::new(0.0, 0.0, cap * h);
        // ends above the cap, the straight line through the cap sphere
        let mut p = rng.vec(2.0);
        p.z = cap * rng.uniform(0.4, 2.0);
        let mut q = -p + rng.vec(0.3);
        q.z = cap * rng.uniform(0.4, 2.0);
        let s = wrap_sphere(&p, &q, r, None);
        let half = 0.5 * s.arc_length / r;
        let mid = s.contact_start * half.cos() + s.direction_start * (r * half.sin());
        if !s.wrapped
            || p.norm() <= r
            || q.norm() <= r
            || [s.contact_start, s.contact_end, mid]
                .iter()
                .any(|v| cap * v.z < 0.01)
        {
            continue;
        }
        n += 1;
        let x = pose(&mut rng);
        let pts = [x.act(&(p + c)), x.act(&(q + c))];
        for settings in [WrapSettings::default(), general()] {
            let mut d = WrapData::new(&path);
            let l = solve_path(&path, &mut d, &pts, &[x], &settings).unwrap();
            worst = worst.max((l - s.length).abs());
            assert!(
                (l - s.length).abs() < 1e-12,
                "closed_form={}: {l} vs {}",
                settings.closed_form,
                s.length
            );
        }
    }
    report("capsule cap wrap vs sphere closed form (abs, m)", worst);
    assert!(n > 50, "only {n} cap wraps");
}

/// A wire whose contact crosses a capsule seam: the solver's exact gradients match central
/// differences, and the length rate matches the finite difference.
#[test]
fn capsule_seam_crossing_gradients_and_rate() {
    let surface = Surface::Capsule {
        radius: 1.0,
        half_height: 1.0,
    };
    let path = single(surface);
    // the wire of the seam sweep below, the capsule at the first height (tilted a little)
    // where the contact crosses the seam z = 1 well
    let pts = [Vector3::new(3.0, 0.4, 0.5), Vector3::new(-3.0, 0.3, 3.5)];
    let mut d = WrapData::new(&path);
    let x = (0..100)
        .map(|i| {
            SE3::new(
                SO3::exp(&Vector3::new(0.05, -0.03, 0.1)),
                Vector3::new(0.0, 0.0, -1.0 + 0.035 * i as f64),
            )
        })
        .find(|x| {
            d.reset();
            solve_path(&path, &mut d, &pts, &[*x], &WrapSettings::default()).unwrap();
            let c = d.contacts[0];
            let (z0, z1) = (x.inverse().act(&c.start).z, x.inverse().act(&c.end).z);
            c.active && z0.min(z1) < 0.95 && z0.max(z1) > 1.05
        })
        .expect("no seam crossing");
    assert!(d.iterations > 0, "expected the solver, not a closed form");
    fd_check(&path, &pts, &[x], &WrapSettings::default(), 1e-6);
    // length rate along a random motion
    let mut rng = Rng(5);
    let vel = [rng.vec(1.0), rng.vec(1.0)];
    let xi = {
        let (v, w) = (rng.vec(0.5), rng.vec(0.5));
        Vector6::new(v.x, v.y, v.z, w.x, w.y, w.z)
    };
    let rate = length_rate(&d, &vel, &[xi]).unwrap();
    let at = |t: f64| {
        let p = [pts[0] + vel[0] * t, pts[1] + vel[1] * t];
        let rot = SO3::exp(&(Vector3::new(xi[3], xi[4], xi[5]) * t));
        let xs = SE3::new(
            rot.compose(&x.rotation),
            x.translation + Vector3::new(xi[0], xi[1], xi[2]) * t,
        );
        let mut e = d.clone();
        solve_path(&path, &mut e, &p, &[xs], &WrapSettings::default()).unwrap()
    };
    let hh = 1e-6;
    let fd = (at(hh) - at(-hh)) / (2.0 * hh);
    report(
        "capsule seam length rate relative error vs FD",
        (rate - fd).abs() / rate.abs(),
    );
    assert!(
        (rate - fd).abs() < 1e-6 * rate.abs().max(1.0),
        "rate {rate} vs fd {fd}"
    );
}

/// Dense sweep of the capsule along its axis under a fixed wire: free → cap wrap (sphere
/// closed form) → seam crossing (solver) → lateral wrap (cylinder closed form). Length and
/// its analytic slope are continuous (C¹) throughout.
#[test]
fn capsule_sweep_across_the_seam_is_c1() {
    let surface = Surface::Capsule {
        radius: 1.0,
        half_height: 1.0,
    };
    let path = single(surface);
    // inclined by about 27°, so that the contact spans 0.3 in z and crosses a seam over a
    // good part of the sweep
    let (a, b) = (Vector3::new(3.0, 0.4, 0.5), Vector3::new(-3.0, 0.3, 3.5));
    let mut d = WrapData::new(&path);
    let (z0, z1, n) = (-1.0, 2.5, 700);
    let h = (z1 - z0) / n as f64;
    let mut prev: Option<(f64, f64)> = None;
    let (mut free, mut cap, mut seam, mut lateral) = (0, 0, 0, 0);
    let mut worst: f64 = 0.0;
    for i in 0..=n {
        let z = z0 + h * i as f64;
        let x = SE3::new(SO3::identity(), Vector3::new(0.0, 0.0, z));
        let l = solve_path(&path, &mut d, &[a, b], &[x], &WrapSettings::default()).unwrap();
        let slope = d.dlen_dobstacle[0][2];
        let c = d.contacts[0];
        if !c.active {
            free += 1;
        } else {
            let (za, zb) = (c.start.z - z, c.end.z - z);
            match (za > 1.0, zb > 1.0) {
                (true, true) => cap += 1,
                (false, false) => lateral += 1,
                _ => seam += 1,
            }
        }
        if let Some((lp, sp)) = prev {
            let predicted = 0.5 * (sp + slope) * h;
            worst = worst.max((l - lp - predicted).abs() / (h * h));
            assert!(
                (l - lp - predicted).abs() < 0.1 * h * h,
                "step {i} (z {z}): {} vs {predicted}",
                l - lp
            );
            assert!(
                (slope - sp).abs() < 0.02,
                "step {i}: slope jump {sp} → {slope}"
            );
        }
        prev = Some((l, slope));
    }
    report("capsule seam sweep worst |ΔL − trapezoid|/h²", worst);
    assert!(
        free > 20 && cap > 20 && seam > 20 && lateral > 20,
        "free {free}, cap {cap}, seam {seam}, lateral {lateral}"
    );
}

/// parry's point-inside (signed clearance), segment-entry and tracking-point queries agree
/// with the analytic implicit functions and distances on random points and segments.
#[test]
fn parry_queries_agree_with_implicit_functions() {
    let (r, h) = (0.8, 0.9);
    let surfaces = [
        Surface::Sphere { radius: r },
        Surface::Cylinder { radius: r },
        Surface::Capsule {
            radius: r,
            half_height: h,
        },
        Surface::CappedCylinder {
            radius: r,
            half_height: h,
        },
    ];
    let mut rng = Rng(77);
    for s in surfaces {
        // analytic signed distance to the solid
        let exact = |x: &Vector3<f64>| match s {
            Surface::Sphere { radius } => x.norm() - radius,
            Surface::Cylinder { radius } => x.xy().norm() - radius,
            Surface::Capsule {
                radius,
                half_height,
            } => (x - Vector3::new(0.0, 0.0, x.z.clamp(-half_height, half_height))).norm() - radius,
            _ => {
                let (dr, dz) = (x.xy().norm() - r, x.z.abs() - h);
                if dr < 0.0 && dz < 0.0 {
                    dr.max(dz)
                } else {
                    dr.max(0.0).hypot(dz.max(0.0))
                }
            }
        };
        let (mut ins, mut outs) = (0, 0);
        for _ in 0..4000 {
            let x = rng.vec(2.0);
            let (c, e) = (s.clearance(&x), exact(&x));
            assert!(
                (c - e).abs() < 1e-12,
                "{s:?} at {x:?}: clearance {c} vs {e}"
            );
            if e.abs() < 1e-9 {
                continue;
            }
            // the implicit function has the sign of the distance (the lateral one inside the
            // caps for the capped cylinder)
            if !matches!(s, Surface::CappedCylinder { .. }) || x.z.abs() < h {
                assert_eq!(s.value(&x) < 0.0, e < 0.0, "{s:?} at {x:?}");
            }
            if e < 0.0 { ins += 1 } else { outs += 1 }
        }
        assert!(
            ins > 100 && outs > 100,
            "{s:?}: {ins} inside, {outs} outside"
        );
        // segments: entry iff the densely sampled distance goes negative; the tracking point
        // is at least as deep in the implicit function as every sample
        let (mut hits, mut misses) = (0, 0);
        for _ in 0..1500 {
            let (a, b) = (rng.vec(2.5), rng.vec(2.5));
            if exact(&a) < 0.0 || exact(&b) < 0.0 {
                continue;
            }
            const N: usize = 2000;
            let (mut closest, mut deepest) = (f64::INFINITY, f64::INFINITY);
            for k in 0..=N {
                let x = a + (b - a) * (k as f64 / N as f64);
                closest = closest.min(exact(&x));
                deepest = deepest.min(s.value(&x));
            }
            if closest.abs() < 1e-3 {
                continue; // grazing: sampling cannot decide
            }
            let enters = closest < 0.0;
            let got = s.segment_entry(&a, &b);
            assert_eq!(got.is_some(), enters, "{s:?}: segment {a:?} → {b:?}");
            if let Some(p) = got {
                hits += 1;
                assert!((p - a).cross(&(b - a)).norm() < 1e-9 * (b - a).norm_squared());
                if !matches!(s, Surface::CappedCylinder { .. }) {
                    let v = s.value(&p);
                    assert!(v <= deepest + 1e-12, "{s:?}: {v} > {deepest}");
                }
            } else {
                misses += 1;
            }
        }
        assert!(
            hits > 50 && misses > 50,
            "{s:?}: {hits} hits, {misses} misses"
        );
    }
}

/// Capped cylinder: a wire past the end stays straight (where the infinite cylinder would
/// wrap); a helix that would run over a cap edge is `OffLateralSurface`, by the closed form
/// and by the solver; a point beyond a cap but within the radius is not inside.
#[test]
fn capped_cylinder_edges() {
    let surface = Surface::CappedCylinder {
        radius: 1.0,
        half_height: 1.0,
    };
    let path = single(surface);
    let id = [SE3::identity()];
    // passes above the top cap: straight (the infinite cylinder wraps)
    let (a, b) = (Vector3::new(2.0, 0.3, 1.5), Vector3::new(-2.0, 0.2, 1.6));
    assert!(wrap_cylinder(&a, &b, 1.0, None).wrapped);
    for settings in [WrapSettings::default(), general()] {
        let mut d = WrapData::new(&path);
        let l = solve_path(&path, &mut d, &[a, b], &id, &settings).unwrap();
        assert!((l - (b - a).norm()).abs() < 1e-15 && !d.contacts[0].active);
    }
    // from beside the cylinder to high above it: the helix's end would be at z > 1
    let (a, b) = (Vector3::new(2.0, 0.3, 0.0), Vector3::new(-2.0, 0.2, 3.0));
    let w = wrap_cylinder(&a, &b, 1.0, None);
    assert!(w.wrapped && w.contact_end.z > 1.0);
    for settings in [WrapSettings::default(), general()] {
        let mut d = WrapData::new(&path);
        match solve_path(&path, &mut d, &[a, b], &id, &settings) {
            Err(WrapError::OffLateralSurface {
                obstacle,
                z,
                half_height,
            }) => {
                assert_eq!(obstacle, "obs");
                assert!(z > 1.0 && half_height == 1.0, "z {z}");
            }
            other => panic!("closed_form={}: {other:?}", settings.closed_form),
        }
        // the failed solve left no warm start and no NaN
        assert!(!d.contacts[0].active && d.length.is_finite());
    }
    // a point beyond the cap within the radius is outside the solid
    let (a, b) = (Vector3::new(0.1, 0.0, 1.2), Vector3::new(0.3, 0.2, 2.0));
    let mut d = WrapData::new(&path);
    let l = solve_path(&path, &mut d, &[a, b], &id, &WrapSettings::default()).unwrap();
    assert!((l - (b - a).norm()).abs() < 1e-15);
    // … and one inside is an error with its clearance
    let e = solve_path(
        &path,
        &mut d,
        &[Vector3::new(0.2, 0.0, 0.7), b],
        &id,
        &WrapSettings::default(),
    );
    match e {
        Err(WrapError::PointInsideObstacle {
            point: 0, value, ..
        }) => {
            assert!((value + 0.3).abs() < 1e-12, "{value}")
        }
        other => panic!("{other:?}"),
    }
    // serde of the new variants
    let both = WirePath::single_span(
        "p",
        vec![
            Obstacle::new("cap", surface),
            Obstacle::new(
                "caps",
                Surface::Capsule {
                    radius: 0.5,
                    half_height: 0.25,
                },
            ),
        ],
    )
    .unwrap();
    let json = serde_json::to_string(&both).unwrap();
    assert_eq!(serde_json::from_str::<WirePath>(&json).unwrap(), both);
    // degenerate dimensions
    for bad in [
        Surface::CappedCylinder {
            radius: 1.0,
            half_height: 0.0,
        },
        Surface::Capsule {
            radius: f64::NAN,
            half_height: 1.0,
        },
    ] {
        assert!(matches!(
            WirePath::single_span("p", vec![Obstacle::new("o", bad)]),
            Err(WrapError::DegenerateObstacle { .. })
        ));
    }
}

/// A sphere and a capsule in one span (the solver, the capsule contact crossing its seam):
/// the exact length rate against the central difference.
#[test]
fn sphere_then_capsule_span_length_rate() {
    let path = WirePath::single_span(
        "two",
        vec![
            Obstacle::new("sph", Surface::Sphere { radius: 0.5 }),
            Obstacle::new(
                "caps",
                Surface::Capsule {
                    radius: 0.5,
                    half_height: 0.3,
                },
            ),
        ],
    )
    .unwrap();
    let poses = [
        SE3::new(SO3::identity(), Vector3::new(-1.5, 0.0, 0.0)),
        SE3::new(
            SO3::exp(&Vector3::new(0.3, 0.0, 0.2)),
            Vector3::new(1.5, 0.1, 0.0),
        ),
    ];
    // raise the insertion in small warm-started steps until the (short) capsule contact
    // crosses the seam |z| = 0.3
    let mut d = WrapData::new(&path);
    let a = Vector3::new(-4.0, 0.2, 0.1);
    let b = (0..=1000)
        .map(|i| Vector3::new(4.0, 0.1, -1.0 + 0.002 * i as f64))
        .find(|b| {
            solve_path(&path, &mut d, &[a, *b], &poses, &WrapSettings::default()).unwrap();
            let c = d.contacts[1];
            let z = |p: &Vector3<f64>| poses[1].inverse().act(p).z.abs();
            d.contacts.iter().all(|c| c.active)
                && z(&c.start).min(z(&c.end)) < 0.3
                && z(&c.start).max(z(&c.end)) > 0.3
        })
        .expect("no seam crossing");
    report("two-obstacle seam case insertion z", b.z);
    // exact length rate along a random motion of both points and both obstacles against
    // the central difference (warm-started from the seam-crossing solution)
    let mut rng = Rng(12);
    let vel = [rng.vec(1.0), rng.vec(1.0)];
    let tw: Vec<Vector6<f64>> = (0..2)
        .map(|_| {
            let (v, w) = (rng.vec(0.5), rng.vec(0.5));
            Vector6::new(v.x, v.y, v.z, w.x, w.y, w.z)
        })
        .collect();
    let rate = length_rate(&d, &vel, &tw).unwrap();
    let at = |t: f64| {
        let p = [a + vel[0] * t, b + vel[1] * t];
        let xs: Vec<SE3> = poses
            .iter()
            .zip(&tw)
            .map(|(x, xi)| {
                let rot = SO3::exp(&(Vector3::new(xi[3], xi[4], xi[5]) * t));
                SE3::new(
                    rot.compose(&x.rotation),
                    x.translation + Vector3::new(xi[0], xi[1], xi[2]) * t,
                )
            })
            .collect();
        let mut e = d.clone();
        solve_path(&path, &mut e, &p, &xs, &WrapSettings::default()).unwrap()
    };
    let h = 1e-6;
    let fd = (at(h) - at(-h)) / (2.0 * h);
    report(
        "sphere + capsule seam length rate relative error vs FD",
        (rate - fd).abs() / rate.abs(),
    );
    assert!(
        (rate - fd).abs() < 1e-6 * rate.abs().max(1.0),
        "rate {rate} vs fd {fd}"
    );
}

// ---- the geodesic integrators ----

/// A random geodesic start on `surface`: point, unit tangent and length in [0.3, 3]
/// (negative, backwards, for every third).
fn random_shot_start(
    rng: &mut Rng,
    surface: &Surface,
    i: usize,
) -> (Vector3<f64>, Vector3<f64>, f64) {
    let p = surface.project(&rng.vec(2.0));
    let n = surface.normal(&p);
    let t = rng.vec(1.0);
    let t = (t - n * n.dot(&t)).normalize();
    let l = rng.uniform(0.3, 3.0);
    (p, t, if i % 3 == 2 { -l } else { l })
}

/// Largest difference of two shots' end points, tangents and Jacobi fields.
fn shot_difference(a: &crate::surface::Shot, b: &crate::surface::Shot) -> f64 {
    [
        (a.point - b.point).amax(),
        (a.tangent - b.tangent).amax(),
        (a.shift.0 - b.shift.0).abs(),
        (a.shift.1 - b.shift.1).abs(),
        (a.turn.0 - b.turn.0).abs(),
        (a.turn.1 - b.turn.1).abs(),
    ]
    .into_iter()
    .fold(0.0, f64::max)
}

/// The Gragg–Bulirsch–Stoer step is of order 8: on y′ = y (exact eʰ) halving the step
/// divides the local error by about 2⁹ = 512; the band [300, 900] allows for the next term
/// of the expansion, and both errors stay far above rounding (about 6e-9 and 1e-11).
#[test]
fn gbs_step_is_order_eight() {
    let f = |y: &[f64; 1]| [y[0]];
    let err = |h: f64| (crate::surface::gbs_step(f, &[1.0], h)[0] - h.exp()).abs();
    let (e1, e2) = (err(0.5), err(0.25));
    report("gbs local error h = 0.5", e1);
    report("gbs local error h = 0.25", e2);
    assert!(e1 < 1e-7 && e2 > 1e-13, "{e1:e} {e2:e}");
    let ratio = e1 / e2;
    assert!((300.0..900.0).contains(&ratio), "error ratio {ratio}");
}

/// The embedded-space integrator against closed forms: great circles on a sphere (the
/// generic shape-operator terms) and on a round ellipsoid (the ellipsoid's terms): end point,
/// tangent and Jacobi fields (cos, sin of s/R) within 1e-9 at the default step, on geodesics
/// up to 3 m long over radius 0.9 (more than half a turn).
#[test]
fn embedded_integrator_matches_great_circles() {
    let mut rng = Rng(23);
    let r = 0.9;
    let step = WrapSettings::default().integrator_step * r;
    for surface in [
        Surface::Sphere { radius: r },
        Surface::Ellipsoid {
            semi_axes: Vector3::new(r, r, r),
        },
    ] {
        let mut worst: f64 = 0.0;
        for i in 0..20 {
            let (p, t, l) = random_shot_start(&mut rng, &surface, i);
            let exact = Surface::Sphere { radius: r }.shoot(&p, &t, l, step);
            let num = surface.integrate_embedded(&p, &t, l, step);
            worst = worst.max(shot_difference(&exact, &num));
        }
        report(&format!("{surface:?} embedded vs great circle"), worst);
        assert!(worst < 1e-9, "{surface:?}: {worst:e}");
    }
}

/// The torus's Clairaut-reduced integrator (production) against the independent embedded
/// integration (3-D geodesic equation with projection, a tenth of the step): end points,
/// tangents and Jacobi fields agree within 1e-9 at the default step (measured 2e-10 and 4e-11)
/// on geodesics up to 3 m long, forwards and backwards, over two tori.
#[test]
fn torus_clairaut_matches_embedded_integration() {
    let mut rng = Rng(31);
    for surface in [
        Surface::Torus {
            major_radius: 1.0,
            minor_radius: 0.4,
        },
        Surface::Torus {
            major_radius: 2.0,
            minor_radius: 0.5,
        },
    ] {
        let step = WrapSettings::default().integrator_step * surface.length_scale();
        let mut worst: f64 = 0.0;
        for i in 0..30 {
            let (p, t, l) = random_shot_start(&mut rng, &surface, i);
            let clairaut = surface.shoot(&p, &t, l, step);
            let embedded = surface.integrate_embedded(&p, &t, l, 0.1 * step);
            // the Clairaut end point is on the torus by construction
            assert!(surface.value(&clairaut.point).abs() < 1e-12);
            worst = worst.max(shot_difference(&clairaut, &embedded));
        }
        report(&format!("{surface:?} Clairaut vs embedded"), worst);
        assert!(worst < 1e-9, "{surface:?}: {worst:e}");
    }
}

/// The shot cache is keyed by the surface too: editing an obstacle's dimensions between
/// solves with the same `WrapData` gives the same length as a fresh workspace (a stale
/// cached geodesic would keep the old torus's), and an unchanged re-solve takes no
/// iteration and returns the same length to the last bit.
#[test]
fn shot_cache_follows_the_surface() {
    let mut path = single(Surface::Torus {
        major_radius: 1.5,
        minor_radius: 0.5,
    });
    let (p, q) = (Vector3::new(-3.0, 1.5, 0.3), Vector3::new(3.0, 1.6, -0.2));
    let x = [SE3::new(
        SO3::exp(&Vector3::new(0.1, 0.2, 0.0)),
        Vector3::zeros(),
    )];
    let mut d = WrapData::new(&path);
    let l0 = solve_path(&path, &mut d, &[p, q], &x, &general()).unwrap();
    let again = solve_path(&path, &mut d, &[p, q], &x, &general()).unwrap();
    assert!(again == l0 && d.iterations == 0, "{again} vs {l0}");
    path.obstacles[0].surface = Surface::Torus {
        major_radius: 1.5,
        minor_radius: 0.55,
    };
    let l1 = solve_path(&path, &mut d, &[p, q], &x, &general()).unwrap();
    let mut fresh = WrapData::new(&path);
    let lf = solve_path(&path, &mut fresh, &[p, q], &x, &general()).unwrap();
    assert!((l1 - l0).abs() > 1e-3, "{l1} vs {l0}");
    assert!((l1 - lf).abs() < 1e-9, "{l1} vs fresh {lf}");
}

/// Warm-started solves (shot cache and first-order final Newton steps) against fresh solves
/// (every geodesic integrated) along the bench's motion, 1e-4 m per call over 100 calls, on
/// the ellipsoid and the torus: lengths within 1e-12 m (the length is stationary in the
/// path error, so the two differ by rounding and the 1e-12 tolerance's second-order effect)
/// and contact points within 1e-9 m (first order in the path error, which is ≤ 1e-12 on both
/// sides, times lever arms of a few m).
#[test]
fn warm_solves_match_fresh_solves() {
    for (surface, pose) in [
        (
            Surface::Ellipsoid {
                semi_axes: Vector3::new(1.0, 0.8, 1.2),
            },
            SE3::identity(),
        ),
        (
            Surface::Torus {
                major_radius: 1.0,
                minor_radius: 0.4,
            },
            SE3::new(
                SO3::exp(&Vector3::new(0.0, 0.5 * PI, 0.0)),
                Vector3::new(0.0, -1.0, 0.0),
            ),
        ),
    ] {
        let path = single(surface);
        let p = [
            Vector3::new(3.0, -0.1, 0.05),
            Vector3::new(-3.0, 0.1, -0.06),
        ];
        let mut warm = WrapData::new(&path);
        solve_path(&path, &mut warm, &p, &[pose], &general()).unwrap();
        let (mut worst_len, mut worst_point): (f64, f64) = (0.0, 0.0);
        let mut iterations = 0;
        for k in 1..=100 {
            let q = [p[0] + Vector3::new(0.0, 1e-4 * k as f64, 0.0), p[1]];
            let lw = solve_path(&path, &mut warm, &q, &[pose], &general()).unwrap();
            iterations += warm.iterations;
            let mut fresh = WrapData::new(&path);
            let lf = solve_path(&path, &mut fresh, &q, &[pose], &general()).unwrap();
            worst_len = worst_len.max((lw - lf).abs());
            let (cw, cf) = (&warm.contacts[0], &fresh.contacts[0]);
            worst_point = worst_point
                .max((cw.start - cf.start).norm())
                .max((cw.end - cf.end).norm());
        }
        report(&format!("{surface:?} warm vs fresh length (m)"), worst_len);
        report(
            &format!("{surface:?} warm vs fresh contact points (m)"),
            worst_point,
        );
        report(
            &format!("{surface:?} warm iterations per call"),
            iterations as f64 / 100.0,
        );
        assert!(worst_len < 1e-12, "{surface:?}: length {worst_len:e}");
        assert!(
            worst_point < 1e-9,
            "{surface:?}: contact point {worst_point:e}"
        );
    }
}
