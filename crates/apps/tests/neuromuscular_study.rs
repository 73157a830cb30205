//! Study B, steps 4–5 on the static-optimisation muscle forces of gait2392 (OpenSim 4.6,
//! `assets/reference/so/gait2392_opensim46_force.sto`, 92 muscles × 151 frames) used as the
//! tension matrix: the ICA reconstruction sweep against its PCA closed form, `P = C · W_ICA`
//! against a direct sum, the masked network (mask, errors, sign tables, middle→output map) and
//! the report files.
#![allow(clippy::print_stderr)]

use std::sync::OnceLock;

use apps::neuromuscular::ica::{
    ComponentChoice, IcaStudy, IcaStudyOptions, StudyError, ica_study, write_ica_report,
};
use apps::neuromuscular::innervation::{InnervationTable, RAMUS_COUNT};
use apps::neuromuscular::network::{
    NetworkOptions, NetworkStudy, network_study, normalise_function, write_report,
};
use musculoskeletal::motion::Storage;
use musculoskeletal::osim::GroupDescription;
use neuro::faer::Mat;
use neuro::{Activation, MIN_FRAMES_PER_COMPONENT};

const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../");

/// Training frames on the 151-frame trial (the paper's 338 do not fit); 51 held out.
const TRAIN_FRAMES: usize = 100;

struct Fixture {
    tensions: Mat<f64>,
    wires: Vec<String>,
    groups: Vec<GroupDescription>,
    table: InnervationTable,
    ica: IcaStudy,
    net: NetworkStudy,
}

fn fixture() -> &'static Fixture {
    static F: OnceLock<Fixture> = OnceLock::new();
    F.get_or_init(|| {
        let model = musculoskeletal::osim::import(format!(
            "{ROOT}assets/opensim/gait2392/subject01_simbody.osim"
        ))
        .unwrap();
        let so = Storage::from_file(format!(
            "{ROOT}assets/reference/so/gait2392_opensim46_force.sto"
        ))
        .unwrap();
        let wires: Vec<String> = model.muscles.iter().map(|m| m.name.clone()).collect();
        assert_eq!(wires.len(), 92);
        let cols: Vec<Vec<f64>> = wires
            .iter()
            .map(|w| so.column_by_label(w).unwrap())
            .collect();
        let tensions = Mat::from_fn(wires.len(), so.nrow(), |i, t| cols[i][t]);
        let table =
            InnervationTable::from_csv(format!("{ROOT}assets/neuro/innervation.csv")).unwrap();
        let ica = ica_study(
            tensions.as_ref(),
            &wires,
            &table,
            "gait2392",
            &IcaStudyOptions::default(),
        )
        .unwrap();
        let net = network_study(
            &ica,
            tensions.as_ref(),
            &model.groups,
            &NetworkOptions {
                train_frames: TRAIN_FRAMES,
                ..NetworkOptions::default()
            },
        )
        .unwrap();
        Fixture {
            tensions,
            wires,
            groups: model.groups,
            table,
            ica,
            net,
        }
    })
}

#[test]
fn reconstruction_error_falls_with_n_and_matches_the_pca_closed_form() {
    let f = fixture();
    let s = &f.ica;
    assert_eq!(s.nframe, 151);
    assert!(s.rank <= 92, "rank {}", s.rank);
    let mut last = f64::INFINITY;
    for p in &s.reconstruction {
        eprintln!(
            "N={:3} fpc={:6.2} few={} over_rank={} mean={:?} max={:?} frob={:?} pca={:?} conv={:?} it={:?} {:.3}s",
            p.n_components,
            p.frames_per_component,
            p.few_frames_per_component,
            p.exceeds_rank,
            p.mean_relative,
            p.max_relative,
            p.relative_frobenius,
            p.pca_relative_frobenius,
            p.converged,
            p.iterations,
            p.seconds
        );
        assert_eq!(
            p.few_frames_per_component,
            (151.0 / p.n_components as f64) < MIN_FRAMES_PER_COMPONENT as f64
        );
        if p.n_components > s.rank {
            assert!(p.exceeds_rank && p.mean_relative.is_none());
            continue;
        }
        let frob = p.relative_frobenius.unwrap();
        let pca = p.pca_relative_frobenius.unwrap();
        // the ICA reconstruction from all N components is the rank-N PCA projection
        // (Eckart–Young): equal up to rounding of the eigen-decomposition (absolute 1e-7 on a
        // quantity ≤ 1; the Gram eigen-solver resolves variances to ~1e-13 of the largest).
        assert!(
            (frob - pca).abs() < 1e-7,
            "N={}: measured {frob} vs PCA {pca}",
            p.n_components
        );
        assert!(
            frob <= last + 1e-12,
            "N={}: error rose {last} → {frob}",
            p.n_components
        );
        last = frob;
    }
    // the paper's 94 and 120 cannot be decomposed from 92 wires: stated, not computed
    for n in [94, 120] {
        assert!(s.point(n).unwrap().exceeds_rank);
    }
    let full = s.point(s.rank).unwrap();
    assert!(full.full_rank);
    assert!(
        full.relative_frobenius.unwrap() < 1e-8,
        "{:?}",
        full.relative_frobenius
    );
    assert!(full.max_relative.unwrap() < 1e-8);
    // one component cannot carry 92 muscles of a gait cycle
    assert!(s.point(1).unwrap().relative_frobenius.unwrap() > 0.1);
}

/// The sweep against numpy's SVD truncation of the same matrix
/// (`scripts/reference/neuromuscular_pca_truncation.py`): the reconstruction from all N ICA
/// components is the rank-N PCA projection, so the Frobenius and per-wire errors must agree.
/// Observed differences are ~1e-14; the tolerance 1e-9 (absolute, on errors ≤ 1 whose smallest
/// non-zero value here is 1.5e-4) allows another eigen-solver's rounding and nothing more.
#[test]
fn reconstruction_sweep_matches_numpy_svd_truncation() {
    let f = fixture();
    let text = std::fs::read_to_string(format!(
        "{ROOT}assets/reference/neuromuscular/gait2392_so_pca_truncation.csv"
    ))
    .unwrap();
    let mut rows = 0;
    for line in text.lines().filter(|l| !l.starts_with('#')).skip(1) {
        let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        let p = f.ica.point(v[0] as usize).unwrap();
        for (ours, numpy, what) in [
            (p.relative_frobenius.unwrap(), v[1], "frobenius"),
            (p.mean_relative.unwrap(), v[2], "mean"),
            (p.max_relative.unwrap(), v[3], "max"),
        ] {
            assert!(
                (ours - numpy).abs() < 1e-9,
                "N={} {what}: {ours} vs numpy {numpy}",
                v[0]
            );
        }
        rows += 1;
    }
    assert_eq!(rows, 9);
    assert!(text.contains("numerical rank 92") && f.ica.rank == 92);
}

#[test]
fn projection_is_c_times_the_mixing_and_peaks_are_reported() {
    let f = fixture();
    let s = &f.ica;
    eprintln!(
        "rank {} groups {} n_ica {} fpc {:.2} stability mean {:.3} min {:.3} stable {}/{} peaks {}/{} outstanding (thr {}), shuffled {:?}, distinct {}, median prom {:.2}; timings {:?}; warnings {:?}",
        s.rank,
        s.ramus_groups.len(),
        s.n_ica,
        s.frames_per_component,
        s.stability.mean_abs_correlation,
        s.stability.min_abs_correlation,
        s.stability.stable_components,
        s.stability.components.len(),
        s.projection.peaks.iter().filter(|p| p.outstanding).count(),
        s.projection.peaks.len(),
        s.projection.threshold,
        s.projection.shuffled_outstanding_fraction,
        s.projection.distinct_peak_components,
        s.projection.median_prominence,
        s.timings,
        s.warnings()
    );
    assert_eq!(s.n_ica, s.ramus_groups.len());
    let p = &s.projection.p;
    assert_eq!(p.len(), RAMUS_COUNT);
    // direct sum over the table's rows: P[r][k] = Σ_{wires j of ramus r} W_ICA[j][k]
    let w = &s.decomposition.mixing;
    let rows: Vec<_> = (0..f.wires.len())
        .map(|j| f.table.row("gait2392", &f.wires[j]).unwrap())
        .collect();
    for (r, name) in s.innervation.ramus_names.iter().enumerate() {
        assert_eq!(p[r].len(), s.n_ica);
        for k in 0..s.n_ica {
            let direct: f64 = rows
                .iter()
                .enumerate()
                .filter(|(_, row)| row.rami().any(|ra| ra.name() == *name))
                .map(|(j, _)| w[(j, k)])
                .sum();
            assert!((p[r][k] - direct).abs() <= 1e-9 * (1.0 + direct.abs()));
        }
    }
    let pr = &s.projection;
    let frac = pr.peaks.iter().filter(|x| x.outstanding).count() as f64 / pr.peaks.len() as f64;
    assert_eq!(frac, pr.outstanding_fraction);
    for x in &pr.peaks {
        assert_eq!(x.outstanding, x.peak.prominence >= pr.threshold);
    }
    // stability over 3 seeds: every component matched with |r| in (0, 1]
    assert_eq!(s.stability.seeds.len(), 3);
    assert!(
        s.stability.min_abs_correlation > 0.0 && s.stability.mean_abs_correlation <= 1.0 + 1e-12
    );
}

#[test]
fn network_respects_the_anatomical_mask_and_fits_the_training_block() {
    let f = fixture();
    let n = &f.net;
    let s = &f.ica;
    eprintln!(
        "net: in {} groups {} wires {} conn {} params {}; train {:?} epochs {} evals {} loss {:.3e}->{:.3e}; train max {:.4} mean {:.4} peak {:.4}/{:.4}; test max {:.4} mean {:.4} peak {:.4}/{:.4} worst {}; signs {:?}; timings {:?}",
        n.ninput,
        n.ngroup,
        n.nwire,
        n.nconnection,
        n.nparam,
        n.train_report.status,
        n.train_report.epochs,
        n.train_report.evaluations,
        n.train_report.loss_history[0],
        n.train_report.final_loss,
        n.train_errors.max_relative,
        n.train_errors.mean_relative,
        n.train_errors.max_peak_error,
        n.train_errors.mean_peak_error,
        n.test_errors.max_relative,
        n.test_errors.mean_relative,
        n.test_errors.max_peak_error,
        n.test_errors.mean_peak_error,
        n.test_errors.worst_wire,
        n.sign_summary,
        n.timings
    );
    let net = &n.trained.network;
    let c = &s.innervation.connectivity;
    // the mask is C merged by groups: a weight exists iff every ramus of the group reaches the wire
    for (g, group) in s.ramus_groups.iter().enumerate() {
        for j in 0..f.wires.len() {
            let anatomy = c.is_connected(group[0], j);
            for &r in group {
                assert_eq!(c.is_connected(r, j), anatomy);
            }
            assert_eq!(
                net.output_weight(g, j).is_some(),
                anatomy,
                "group {g} wire {j}"
            );
        }
    }
    let dense = net.dense_output_weights();
    for j in 0..dense.nrows() {
        for g in 0..dense.ncols() {
            if !c.is_connected(s.ramus_groups[g][0], j) {
                assert_eq!(dense[(j, g)], 0.0);
            }
        }
    }
    assert_eq!(n.train_block, (0, TRAIN_FRAMES));
    assert_eq!(n.test_errors.frames, 151 - TRAIN_FRAMES);
    // training-block bound (RMS / whole-trial peak): average ≤ 12 %, maximum ≤ 30 %. The floor
    // of this masked architecture on these data is ~9 % average (2000 L-BFGS iterations reach
    // 9.4 %, Adam 9.5 %; a linear middle layer 9.4 %): 18 ramus-group signals must carry 92
    // wires with ~3 groups per wire. 200 iterations give 8.7 % / 19.6 %; the bound catches a
    // broken trainer or mask, and an untrained network is far above it (checked below).
    assert!(n.train_errors.mean_relative < 0.12, "{:?}", n.train_errors);
    assert!(n.train_errors.max_relative < 0.30, "{:?}", n.train_errors);
    // the loss falls by more than 20× (measured: 0.251 → 0.0060, 42×)
    assert!(n.train_report.final_loss < 0.05 * n.train_report.loss_history[0]);
    // a network with the same structure but untrained is much worse
    let untrained = neuro::MaskedNetwork::new(
        n.ninput,
        net.connectivity().clone(),
        Activation::Tanh,
        Activation::Linear,
        0,
    )
    .unwrap();
    let mut raw = untrained.predict(s.decomposition.sources.as_ref()).unwrap();
    for j in 0..raw.nrows() {
        for t in 0..raw.ncols() {
            raw[(j, t)] *= n.trained.wire_scale[j];
        }
    }
    let e0 = neuro::ChannelErrors::between(f.tensions.as_ref(), raw.as_ref()).unwrap();
    assert!(e0.mean_relative > 4.0 * n.train_errors.mean_relative);
}

#[test]
fn sign_tables_and_the_middle_layer_map_agree_with_the_trained_weights() {
    let f = fixture();
    let n = &f.net;
    let tn = &n.trained;
    assert!(n.functional_groups_found);
    assert!(!n.sign_tables.is_empty());
    for t in &n.sign_tables {
        eprintln!("table {} (group {} = {})", t.ramus, t.group, t.group_name);
        assert_eq!(tn.group_of(&t.ramus).unwrap(), t.group);
        for e in &t.entries {
            let j = f.wires.iter().position(|w| *w == e.wire).unwrap();
            let w = tn.weight_newtons(t.group, j).unwrap();
            assert_eq!(w, e.weight);
            assert_eq!(
                e.sign,
                if w > 0.0 {
                    1
                } else if w < 0.0 {
                    -1
                } else {
                    0
                }
            );
            eprintln!("  {:12} {:+10.3} {:?}", e.wire, e.weight, e.functions);
        }
    }
    for c in &n.sign_checks {
        let ag: Vec<f64> = c
            .agonists
            .iter()
            .map(|a| {
                let j = f.wires.iter().position(|w| w == a).unwrap();
                tn.weight_newtons(c.group, j).unwrap()
            })
            .collect();
        let an: Vec<f64> = c
            .antagonists
            .iter()
            .map(|a| {
                let j = f.wires.iter().position(|w| w == a).unwrap();
                tn.weight_newtons(c.group, j).unwrap()
            })
            .collect();
        let sign = ag.iter().sum::<f64>().signum();
        let holds = ag.iter().all(|w| w * sign > 0.0) && an.iter().all(|w| w * sign < 0.0);
        assert_eq!(holds, c.holds, "{c:?}");
    }
    eprintln!("sign summary {:?}", n.sign_summary);
    // the middle→output map reproduces the network: h = tanh(W1 x + b1) by hand, then W2
    let net = &tn.network;
    let x = &f.ica.decomposition.sources;
    let params = net.params();
    let (nin, nmid) = (net.ninput(), net.nhidden());
    let pred = tn.predict(x.as_ref()).unwrap();
    for t in [0, 57, 150] {
        let h: Vec<f64> = (0..nmid)
            .map(|r| {
                let mut u = params[nin * nmid + r];
                for i in 0..nin {
                    u += net.input_weight(r, i).unwrap() * x[(i, t)];
                }
                u.tanh()
            })
            .collect();
        let y = tn.tensions_from_middle(&h, true).unwrap();
        for j in 0..y.len() {
            assert!((y[j] - pred[(j, t)]).abs() <= 1e-9 * (1.0 + pred[(j, t)].abs()));
        }
    }
    // a unit signal on the groups of L2–L4 (right) moves only wires those groups reach
    let (a, skipped) = tn
        .activation_on(&["L2_ventral_r", "L3_ventral_r", "L4_ventral_r"], 1.0)
        .unwrap();
    assert!(skipped.is_empty());
    let df = tn.tensions_from_middle(&a, false).unwrap();
    let conn = net.connectivity();
    for (j, v) in df.iter().enumerate() {
        let reached = (0..nmid).any(|g| a[g] != 0.0 && conn.is_connected(g, j));
        if !reached {
            assert_eq!(*v, 0.0, "{}", f.wires[j]);
        }
    }
    let vas = f.wires.iter().position(|w| w == "vas_lat_r").unwrap();
    assert!(
        df[vas] != 0.0,
        "vastus lateralis (femoral, L2–L4) must respond"
    );
    // oriented toward the quadriceps: the vasti pull (positive tension increment)
    let quads = ["vas_med_r", "vas_int_r", "vas_lat_r", "rect_fem_r"];
    let (a, _) = tn
        .activation_toward(&["L2_ventral_r", "L3_ventral_r", "L4_ventral_r"], &quads)
        .unwrap();
    let df = tn.tensions_from_middle(&a, false).unwrap();
    let quad_sum: f64 = quads
        .iter()
        .map(|q| df[f.wires.iter().position(|w| w == q).unwrap()])
        .sum();
    eprintln!(
        "L2–L4 toward quadriceps: activation {a:?}; quadriceps {:?}",
        quads
            .iter()
            .map(|q| (q, df[f.wires.iter().position(|w| w == q).unwrap()]))
            .collect::<Vec<_>>()
    );
    assert!(quad_sum > 0.0);
    assert!(a.iter().filter(|v| **v != 0.0).all(|v| v.abs() == 1.0));
    assert!(matches!(
        tn.activation_toward(&["L3_ventral_r"], &["no_such_wire"]),
        Err(StudyError::InvalidOption { .. })
    ));
    assert!(matches!(
        tn.tensions_from_middle(&[1.0], false),
        Err(StudyError::Activation { .. })
    ));
}

#[test]
fn functional_group_names_normalise() {
    assert_eq!(
        normalise_function("R_knee_bend"),
        ("knee_flex".into(), Some('r'))
    );
    assert_eq!(
        normalise_function("hip_flex_l"),
        ("hip_flex".into(), Some('l'))
    );
    assert_eq!(normalise_function("back_ext"), ("back_ext".into(), None));
    let f = fixture();
    assert!(f.groups.iter().any(|g| g.name == "R_knee_ext"));
}

#[test]
fn bad_input_is_named() {
    let f = fixture();
    let opts = IcaStudyOptions::default();
    let short = &f.wires[..91];
    assert!(matches!(
        ica_study(f.tensions.as_ref(), short, &f.table, "gait2392", &opts),
        Err(StudyError::WireCount {
            rows: 92,
            wires: 91
        })
    ));
    assert!(matches!(
        ica_study(
            f.tensions.as_ref(),
            &f.wires,
            &f.table,
            "gait2392",
            &IcaStudyOptions {
                seeds: vec![0, 1],
                ..opts.clone()
            }
        ),
        Err(StudyError::InvalidOption { name: "seeds", .. })
    ));
    assert!(matches!(
        ica_study(
            f.tensions.as_ref(),
            &f.wires,
            &f.table,
            "gait2392",
            &IcaStudyOptions {
                components: ComponentChoice::Fixed(94),
                component_counts: vec![2],
                ..opts.clone()
            }
        ),
        Err(StudyError::ComponentsExceedRank { requested: 94, .. })
    ));
    assert!(matches!(
        ica_study(f.tensions.as_ref(), &f.wires, &f.table, "nomodel", &opts),
        Err(StudyError::NoInnervation { .. })
    ));
    let mut bad = f.tensions.clone();
    bad[(3, 7)] = f64::NAN;
    match ica_study(bad.as_ref(), &f.wires, &f.table, "gait2392", &opts) {
        Err(StudyError::NonFiniteTension { wire, frame: 7, .. }) => assert_eq!(wire, f.wires[3]),
        other => panic!("{other:?}"),
    }
    // the paper's 338-frame block does not fit in 151 frames
    assert!(matches!(
        network_study(
            &f.ica,
            f.tensions.as_ref(),
            &f.groups,
            &NetworkOptions::default()
        ),
        Err(StudyError::TrainingBlock {
            len: 338,
            frames: 151,
            ..
        })
    ));
    assert!(matches!(
        f.net.trained.group_of("L9_ventral_r"),
        Err(StudyError::Ramus { .. })
    ));
}

#[test]
fn report_files_are_written() {
    let f = fixture();
    let dir =
        std::env::temp_dir().join(format!("sinew-neuromuscular-study-{}", std::process::id()));
    let sec = write_report(&f.ica, &f.net, &dir).unwrap();
    let html = sec.to_html();
    assert!(html.contains("Fig. 5") && html.contains("Tables II"));
    for file in [
        "ica_reconstruction.svg",
        "ica_reconstruction.png",
        "ica_reconstruction.csv",
        "ica_projection.svg",
        "ica_projection.csv",
        "ica_peaks.svg",
        "ica_stability.csv",
        "network_loss.svg",
        "network_signs.csv",
        "network_sign_checks.csv",
    ] {
        let p = dir.join(file);
        assert!(p.metadata().map(|m| m.len() > 0).unwrap_or(false), "{file}");
    }
    let csv = std::fs::read_to_string(dir.join("ica_reconstruction.csv")).unwrap();
    assert!(
        csv.lines()
            .any(|l| l.starts_with("120,") && l.contains(",true,"))
    );
    let single = write_ica_report(&f.ica, &dir).unwrap();
    assert!(!single.to_html().contains("NaN"));
    // SINEW_KEEP_REPORT=1 keeps the files for inspection
    if std::env::var_os("SINEW_KEEP_REPORT").is_none() {
        std::fs::remove_dir_all(&dir).unwrap();
    } else {
        std::fs::write(
            dir.join("index.html"),
            apps::report::html_page("study B", &[sec]),
        )
        .unwrap();
        eprintln!("report kept in {}", dir.display());
    }
}

#[test]
/// Full-body size (520 wires × 1350 frames, synthetic rank-150 tensions with the full-body
/// innervation): the paper's N = 94 and 120 are computed and the full rank reconstructs
/// exactly. About 75 s in the dev profile on 2 loaded cores, so not in CI.
#[ignore = "full-body size, about 75 s"]
fn fullbody_size_synthetic_tensions() {
    let model = musculoskeletal::osim::import(format!(
        "{ROOT}assets/opensim/fullbody/cyclistFullBodyMuscle.osim"
    ))
    .unwrap();
    let wires: Vec<String> = model.muscles.iter().map(|m| m.name.clone()).collect();
    let table = InnervationTable::from_csv(format!("{ROOT}assets/neuro/innervation.csv")).unwrap();
    let (p, n, k) = (wires.len(), 1350, 150);
    let mut state = 12345u64;
    let mut rnd = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let freq: Vec<(f64, f64)> = (0..k)
        .map(|_| (0.5 + 5.0 * rnd(), std::f64::consts::TAU * rnd()))
        .collect();
    let src = Mat::from_fn(k, n, |i, t| {
        (freq[i].0 * t as f64 * 0.033 + freq[i].1).sin().powi(3)
    });
    let a = Mat::from_fn(p, k, |_, _| if rnd() < 0.1 { 100.0 * rnd() } else { 0.0 });
    let tensions = &a * &src;
    let t0 = std::time::Instant::now();
    let ica = ica_study(
        tensions.as_ref(),
        &wires,
        &table,
        "fullbody",
        &IcaStudyOptions::default(),
    )
    .unwrap();
    eprintln!(
        "fullbody-size ICA: rank {} groups {} n_ica {} total {:.2}s timings {:?}",
        ica.rank,
        ica.ramus_groups.len(),
        ica.n_ica,
        t0.elapsed().as_secs_f64(),
        ica.timings
    );
    for pt in &ica.reconstruction {
        eprintln!(
            "  N={} {:.3}s it={:?} conv={:?}",
            pt.n_components, pt.seconds, pt.iterations, pt.converged
        );
    }
    let t0 = std::time::Instant::now();
    let net = network_study(
        &ica,
        tensions.as_ref(),
        &model.groups,
        &NetworkOptions::default(),
    )
    .unwrap();
    eprintln!(
        "fullbody-size network: {:.2}s timings {:?} train {:.4}/{:.4} test {:.4}/{:.4} signs {:?}",
        t0.elapsed().as_secs_f64(),
        net.timings,
        net.train_errors.mean_relative,
        net.train_errors.max_relative,
        net.test_errors.mean_relative,
        net.test_errors.max_relative,
        net.sign_summary
    );
}
