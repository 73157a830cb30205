//! Study B end to end, scaled down to gait2392 and 0.8 s of subject01_walk1 (the bundled
//! full-body run is `sinew neuromuscular`): tensions, contact validation, static
//! optimisation, ICA, the ramus network, the patellar reflex and the report.

use apps::neuromuscular::study::{StudyConfig, report_section, run_with};

#[test]
fn gait2392_study_runs_end_to_end() {
    let out = std::env::temp_dir().join(format!("sinew-nm-e2e-{}", std::process::id()));
    let r = run_with(&StudyConfig::gait2392_quick(), &out, true).unwrap();
    // 0.6–1.4 s at 60 Hz… after the 6 Hz filter's resampling: every frame of the range solved
    assert!(
        r.tensions.tensions.nrow() > 40,
        "{}",
        r.tensions.tensions.nrow()
    );
    assert_eq!(r.tensions.tensions.ncol(), 92);
    assert!(r.tensions.skipped.is_empty());
    // without loads the contact QP supplies the ground forces; the leg and back rows balance
    assert!(
        r.tensions.max_slack < 1e-6,
        "slack {}",
        r.tensions.max_slack
    );
    // SO on the same frames solves them exactly (reserves included)
    assert!(r.so.so_max_torque_error < 1e-6);
    assert!(r.so.frames > 5);
    // the ICA sweep's error falls with N
    let errs: Vec<f64> = r
        .ica
        .reconstruction
        .iter()
        .filter_map(|p| p.mean_relative)
        .collect();
    assert!(errs.windows(2).all(|w| w[1] <= w[0] + 1e-12), "{errs:?}");
    // the knee extends under the L2–L4 signal
    assert!(
        r.reflex.peak_extension_deg > 1.0,
        "peak extension {}",
        r.reflex.peak_extension_deg
    );
    let sec = report_section(&r).unwrap();
    let html = sec.to_html();
    assert!(html.contains("Patellar tendon reflex") && html.contains("force plates"));
    for f in ["tensions.sto", "summary.json", "gait2392_contact.svg"] {
        assert!(out.join(f).is_file(), "{f}");
    }
    let _ = std::fs::remove_dir_all(&out);
}
