//! The `sinew` binary on bad input: a non-zero exit code, a one-line message naming the file,
//! and no output file.

use std::process::Command;

const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/");

fn sinew(args: &[&str]) -> (bool, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_sinew"))
        .arg("--quiet")
        .args(args)
        .output()
        .unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stderr).to_string(),
    )
}

#[test]
fn missing_model_file_fails_with_one_line() {
    let dir = tempdir("missing");
    let (ok, err) = sinew(&[
        "analyze",
        "--model",
        "no/such.osim",
        "--coordinates",
        "x.mot",
        "--out",
        &dir,
    ]);
    assert!(!ok);
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(err.contains("no/such.osim"), "{err}");
    assert!(!std::path::Path::new(&dir).join("lengths.sto").exists());
}

#[test]
fn motion_with_nan_fails_naming_the_line() {
    let dir = tempdir("nan");
    let mot = format!("{dir}/bad.mot");
    std::fs::write(&mot, "bad\nversion=1\nnRows=2\nnColumns=3\ninDegrees=no\nendheader\ntime\tr_shoulder_elev\tr_elbow_flex\n0\t0.1\t0.2\n0.01\tNaN\t0.2\n").unwrap();
    let model = format!("{ROOT}assets/opensim/arm26/arm26.osim");
    let out = format!("{dir}/out");
    let (ok, err) = sinew(&[
        "analyze",
        "--model",
        &model,
        "--coordinates",
        &mot,
        "--out",
        &out,
    ]);
    assert!(!ok);
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(err.contains("bad.mot") && err.contains(":9"), "{err}");
    assert!(!std::path::Path::new(&out).join("lengths.sto").exists());
}

#[test]
fn analyze_writes_opensim_layout() {
    let dir = tempdir("ok");
    let model = format!("{ROOT}assets/opensim/arm26/arm26.osim");
    let mot = format!("{ROOT}assets/opensim/arm26/reference/arm26_InverseKinematics.mot");
    let (ok, err) = sinew(&[
        "analyze",
        "--model",
        &model,
        "--coordinates",
        &mot,
        "--out",
        &dir,
    ]);
    assert!(ok, "{err}");
    let text = std::fs::read_to_string(format!("{dir}/lengths.sto")).unwrap();
    assert!(
        text.contains("endheader\ntime\tTRIlong\tTRIlat\tTRImed\tBIClong\tBICshort\tBRA\n"),
        "{}",
        &text[..300.min(text.len())]
    );
    assert!(
        std::path::Path::new(&dir)
            .join("moment_arms_r_elbow_flex.sto")
            .exists()
    );
}

fn tempdir(tag: &str) -> String {
    let d = std::env::temp_dir().join(format!("sinew-cli-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d.display().to_string()
}
