//! Criterion benches of the `wrapping` crate (issue 5 targets: sphere or cylinder wrap under
//! 0.5 µs per path; warm-started ellipsoid/torus under 5 µs).
//!
//! Each bench cycles through 64 deterministic end-point pairs (all wrapped, checked before
//! timing) and reports the time per path solve including the length gradients. The warm-
//! started benches move the end point by 1e-4 of the obstacle size between calls, as in a
//! simulation step. Default path-error tolerance 1e-12; the `_tol_0p1deg` variants use
//! Simbody CableSpan's default smoothness tolerance (0.1°).

use criterion::{Criterion, criterion_group, criterion_main};
use liegroup::{SE3, SO3};
use nalgebra::Vector3;
use std::hint::black_box;
use wrapping::{Obstacle, Surface, WirePath, WrapData, WrapSettings, solve_path, wrap_sphere};

/// 64 end-point pairs on the two sides of an obstacle of unit size at the origin, all of
/// whose straight segments pass within 0.5 of the centre.
fn pairs() -> Vec<[Vector3<f64>; 2]> {
    (0..64_u32)
        .map(|i| {
            let t = f64::from(i);
            let q1 = (t * 0.618_033_988_749_895).fract() - 0.5;
            let q2 = (t * 0.754_877_666_246_693).fract() - 0.5;
            let q3 = (t * 0.569_840_290_998_053).fract() - 0.5;
            [
                Vector3::new(3.0, 0.6 * q1, 0.4 * q2),
                Vector3::new(-3.0, 0.6 * q3, -0.4 * q1),
            ]
        })
        .collect()
}

fn bench_closed_forms(c: &mut Criterion) {
    let pts = pairs();
    let x = [SE3::new(
        SO3::exp(&Vector3::new(0.0, 0.0, 0.0)),
        Vector3::zeros(),
    )];
    for (name, surface) in [
        ("sphere", Surface::Sphere { radius: 1.0 }),
        ("cylinder", Surface::Cylinder { radius: 1.0 }),
        // contacts on the cylindrical part: the cylinder closed form after parry's
        // segment test
        (
            "capsule",
            Surface::Capsule {
                radius: 1.0,
                half_height: 1.0,
            },
        ),
    ] {
        // cylinder and capsule axis along y so the wires wrap around it
        let pose = if name != "sphere" {
            [SE3::new(
                SO3::exp(&Vector3::new(std::f64::consts::FRAC_PI_2, 0.0, 0.0)),
                Vector3::zeros(),
            )]
        } else {
            x
        };
        let path = WirePath::single_span(name, vec![Obstacle::new(name, surface)]).unwrap();
        let mut data = WrapData::new(&path);
        let s = WrapSettings::default();
        for p in &pts {
            solve_path(&path, &mut data, p, &pose, &s).unwrap();
            assert!(data.contacts[0].active, "{name}: unwrapped bench case");
        }
        let mut i = 0;
        c.bench_function(&format!("wrapping/{name}_closed_form_path"), |b| {
            b.iter(|| {
                i = (i + 1) % pts.len();
                black_box(solve_path(&path, &mut data, black_box(&pts[i]), &pose, &s).unwrap())
            })
        });
    }
    // the bare eye fast path (no path bookkeeping)
    let mut i = 0;
    c.bench_function("wrapping/wrap_sphere_fn", |b| {
        b.iter(|| {
            i = (i + 1) % pts.len();
            black_box(wrap_sphere(black_box(&pts[i][0]), &pts[i][1], 1.0, None).length)
        })
    });
}

fn bench_warm_started(c: &mut Criterion) {
    let pts = pairs();
    let s = WrapSettings::default();
    let general = WrapSettings {
        closed_form: false,
        ..s
    };
    for (name, surface, pose, settings) in [
        (
            "ellipsoid",
            Surface::Ellipsoid {
                semi_axes: Vector3::new(1.0, 0.8, 1.2),
            },
            SE3::identity(),
            s,
        ),
        (
            "torus",
            Surface::Torus {
                major_radius: 1.0,
                minor_radius: 0.4,
            },
            // axis along x: the wires run over the tube at y ≈ 1
            SE3::new(
                SO3::exp(&Vector3::new(0.0, std::f64::consts::FRAC_PI_2, 0.0)),
                Vector3::new(0.0, -1.0, 0.0),
            ),
            s,
        ),
        // axis along y, half-height 0.15: the wire's contact runs from the cylindrical part
        // over the seam onto a cap (the solver on the composed helix/great-circle geodesic)
        (
            "capsule_seam",
            Surface::Capsule {
                radius: 1.0,
                half_height: 0.15,
            },
            SE3::new(
                SO3::exp(&Vector3::new(std::f64::consts::FRAC_PI_2, 0.0, 0.0)),
                Vector3::zeros(),
            ),
            s,
        ),
        (
            "sphere_newton",
            Surface::Sphere { radius: 1.0 },
            SE3::identity(),
            general,
        ),
        // Simbody CableSpan's default smoothness tolerance (0.1°), as in OpenSim's
        // Scholz2015GeometryPath
        (
            "sphere_newton_tol_0p1deg",
            Surface::Sphere { radius: 1.0 },
            SE3::identity(),
            WrapSettings {
                tolerance: 0.1f64.to_radians(),
                ..general
            },
        ),
        (
            "ellipsoid_tol_0p1deg",
            Surface::Ellipsoid {
                semi_axes: Vector3::new(1.0, 0.8, 1.2),
            },
            SE3::identity(),
            WrapSettings {
                tolerance: 0.1f64.to_radians(),
                ..s
            },
        ),
    ] {
        let path = WirePath::single_span(name, vec![Obstacle::new(name, surface)]).unwrap();
        let mut data = WrapData::new(&path);
        // the contact of a seam-crossing wrap has one end within the cylindrical part
        // (|y| < 0.15) and one beyond it
        let crosses = |data: &WrapData| {
            let (a, b) = (data.contacts[0].start.y.abs(), data.contacts[0].end.y.abs());
            data.contacts[0].active && a.min(b) < 0.15 && a.max(b) > 0.15
        };
        // pair 3, except on the capsule, where it wraps a cap only: the first pair that
        // crosses the seam
        let p = if name == "capsule_seam" {
            *pts.iter()
                .find(|p| {
                    let mut d = WrapData::new(&path);
                    solve_path(&path, &mut d, &p[..], &[pose], &settings).is_ok() && crosses(&d)
                })
                .expect("capsule_seam: no seam-crossing pair")
        } else {
            pts[3]
        };
        solve_path(&path, &mut data, &p, &[pose], &settings).unwrap();
        assert!(data.contacts[0].active, "{name}: unwrapped bench case");
        assert!(
            name != "capsule_seam" || crosses(&data),
            "capsule_seam: no seam crossing"
        );
        let mut k = 0_u32;
        c.bench_function(&format!("wrapping/{name}_warm_path"), |b| {
            b.iter(|| {
                k = (k + 1) % 200;
                // back and forth by 1e-4 per call
                let s = if k < 100 {
                    f64::from(k)
                } else {
                    f64::from(200 - k)
                } * 1e-4;
                let q = [p[0] + Vector3::new(0.0, s, 0.0), p[1]];
                black_box(solve_path(&path, &mut data, &q, &[pose], &settings).unwrap())
            })
        });
    }
}

criterion_group!(benches, bench_closed_forms, bench_warm_started);
criterion_main!(benches);
