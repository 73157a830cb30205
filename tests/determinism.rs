//! Byte-identical outputs (issue 14): `sinew so` on gait2392 and the eye study, run twice with
//! the default thread pool and once with `RAYON_NUM_THREADS=1`; every file each run writes is
//! compared byte for byte.
//! Nothing is masked: measured times are printed by the commands, never written to files.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

const ASSETS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/");

fn scratch(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sinew-det-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs `sinew` with `args` and `--out out`, optionally on one rayon thread.
fn run(args: &[&str], out: &Path, one_thread: bool) {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_sinew"));
    cmd.arg("--quiet").args(args).arg("--out").arg(out);
    if one_thread {
        cmd.env("RAYON_NUM_THREADS", "1");
    } else {
        cmd.env_remove("RAYON_NUM_THREADS");
    }
    let o = cmd.output().unwrap();
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// Every file under `dir` (relative path → bytes).
fn files(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let bytes = std::fs::read(&p).unwrap();
                out.insert(p.strip_prefix(dir).unwrap().to_path_buf(), bytes);
            }
        }
    }
    out
}

/// Runs the tool three times (default, default, one thread) and compares all outputs.
fn assert_deterministic(tag: &str, args: &[&str]) {
    let dir = scratch(tag);
    let runs: Vec<BTreeMap<PathBuf, Vec<u8>>> = [("a", false), ("b", false), ("one", true)]
        .iter()
        .map(|(name, one)| {
            let out = dir.join(name);
            run(args, &out, *one);
            files(&out)
        })
        .collect();
    assert!(!runs[0].is_empty(), "{tag}: no output");
    for (k, other) in runs.iter().enumerate().skip(1) {
        let names: Vec<_> = runs[0].keys().collect();
        let other_names: Vec<_> = other.keys().collect();
        assert_eq!(names, other_names, "{tag}: run {k} wrote other files");
        for (p, bytes) in &runs[0] {
            assert!(
                bytes == &other[p],
                "{tag}: {} differs between run 0 and run {k} (RAYON_NUM_THREADS=1: {})",
                p.display(),
                k == 2
            );
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn gait2392_static_optimization_is_byte_identical() {
    let so = format!("{ASSETS}opensim/gait2392/so/");
    let (model, kin, loads, residuals) = (
        format!("{so}subject01_simbody_adjusted.osim"),
        format!("{so}subject01_walk1_Kinematics.sto"),
        format!("{so}foot_floor_loads.xml"),
        format!("{so}gait2392_SO_weak_Residual_Actuators.xml"),
    );
    // the bundled setup's inputs and filter, on a 0.2 s window every 5th row (41 frames)
    assert_deterministic(
        "so",
        &[
            "so",
            "--model",
            &model,
            "--coordinates",
            &kin,
            "--external-loads",
            &loads,
            "--actuators",
            &residuals,
            "--lowpass",
            "6",
            "--time-range",
            "0.6",
            "0.8",
            "--step-interval",
            "5",
        ],
    );
}

#[test]
fn eye_study_is_byte_identical() {
    assert_deterministic("eye", &["eye"]);
}
