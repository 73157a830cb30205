//! Byte-identical outputs (issue 14): `sinew so` on gait2392 and the eye study, run twice with
//! the default thread pool and once with `RAYON_NUM_THREADS=1`; every file each run writes is
//! compared byte for byte.
//!
//! The one exception is measured wall-clock time: the eye study reports its ID + SO time per
//! frame (`summary.json`'s `static_optimization_us_per_frame` and the report row "ID + SO time
//! per frame"), which no two runs share. Those values are masked before comparing; every
//! number computed from the inputs is compared as written.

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
fn assert_deterministic(tag: &str, args: &[&str], mask: fn(&Path, Vec<u8>) -> Vec<u8>) {
    let dir = scratch(tag);
    let runs: Vec<BTreeMap<PathBuf, Vec<u8>>> = [("a", false), ("b", false), ("one", true)]
        .iter()
        .map(|(name, one)| {
            let out = dir.join(name);
            run(args, &out, *one);
            files(&out)
                .into_iter()
                .map(|(p, b)| {
                    let b = mask(&p, b);
                    (p, b)
                })
                .collect()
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

fn no_mask(_: &Path, b: Vec<u8>) -> Vec<u8> {
    b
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
        no_mask,
    );
}

/// Replaces the measured time per frame in the eye study's outputs by `#`.
fn mask_eye_timing(path: &Path, bytes: Vec<u8>) -> Vec<u8> {
    let name = path.file_name().unwrap().to_string_lossy();
    let key = match name.as_ref() {
        "summary.json" => "\"static_optimization_us_per_frame\": ",
        "section.html" | "eye.html" => "<td>ID + SO time per frame</td><td>",
        _ => return bytes,
    };
    let text = String::from_utf8(bytes).unwrap();
    let Some(i) = text.find(key) else {
        return text.into_bytes();
    };
    let start = i + key.len();
    let end = start
        + text[start..]
            .find(|c: char| !(c.is_ascii_digit() || c == '.' || c == 'e' || c == '-'))
            .unwrap_or(text.len() - start);
    format!("{}#{}", &text[..start], &text[end..]).into_bytes()
}

#[test]
fn eye_study_is_byte_identical() {
    assert_deterministic("eye", &["eye"], mask_eye_timing);
}
