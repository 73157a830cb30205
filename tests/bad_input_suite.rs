//! The `sinew` tools on the bad input users really produce (issue 14): every case exits
//! non-zero with a one-line message naming the file and the line, element or column, and
//! leaves no output file — neither under its final name nor as a temporary. `tests/cli.rs`
//! has the missing-file and NaN-in-a-motion cases; the library-level `.osim` errors are in
//! `crates/musculoskeletal/tests/bad_input.rs`.
//!
//! Inputs are mutated copies of the bundled assets, written to a per-test temporary
//! directory (never into `assets/`).

use std::path::{Path, PathBuf};
use std::process::Command;

const ASSETS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/");

fn asset(rel: &str) -> String {
    format!("{ASSETS}{rel}")
}

fn read(rel: &str) -> String {
    std::fs::read_to_string(asset(rel)).unwrap()
}

const ARM26: &str = "opensim/arm26/arm26.osim";
const ARM26_IK: &str = "opensim/arm26/reference/arm26_InverseKinematics.mot";
const ARM26_TRC: &str = "opensim/arm26/arm26_elbow_flex.trc";

/// A fresh scratch directory for one test.
fn scratch(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sinew-bad-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Writes `text` to `dir/name` and returns the path as a string.
fn put(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

/// The first `n` lines of `text`, each with its newline.
fn lines(text: &str, n: usize) -> String {
    text.split_inclusive('\n').take(n).collect()
}

/// `text` with the `<location>` of path point `point` replaced by `location`.
fn with_point_location(text: &str, point: &str, location: &str) -> String {
    let p = text.find(&format!("<PathPoint name=\"{point}\">")).unwrap();
    let loc = p + text[p..].find("<location>").unwrap();
    let end = loc + text[loc..].find("</location>").unwrap() + "</location>".len();
    format!(
        "{}<location>{location}</location>{}",
        &text[..loc],
        &text[end..]
    )
}

fn sinew(args: &[&str]) -> (bool, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_sinew"))
        .arg("--quiet")
        .args(args)
        .output()
        .unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Runs `args`, which must fail with one line of stderr containing every one of `expect`,
/// and leave nothing in `out` (a directory the tool was told to write into).
fn fails(args: &[&str], expect: &[&str], out: &Path) -> String {
    let (ok, err) = sinew(args);
    assert!(!ok, "{args:?} succeeded");
    assert_eq!(err.trim().lines().count(), 1, "not one line: {err}");
    for e in expect {
        assert!(err.contains(e), "`{e}` not in: {err}");
    }
    assert_no_output(out);
    err
}

/// `out` does not exist, or holds no file at all (final or temporary).
fn assert_no_output(out: &Path) {
    if let Ok(entries) = std::fs::read_dir(out) {
        let names: Vec<String> = entries
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert!(names.is_empty(), "{} holds {names:?}", out.display());
    }
}

/// `sinew analyze` on arm26 with a coordinates file, writing into `dir/out`.
fn analyze_fails(dir: &Path, mot: &str, expect: &[&str]) -> String {
    let out = dir.join("out");
    let model = asset(ARM26);
    fails(
        &[
            "analyze",
            "--model",
            &model,
            "--coordinates",
            mot,
            "--out",
            out.to_str().unwrap(),
        ],
        expect,
        &out,
    )
}

#[test]
fn truncated_model_names_the_file_and_position() {
    let dir = scratch("trunc-osim");
    let text = read(ARM26);
    let model = put(&dir, "trunc.osim", &text[..text.len() / 2]);
    let out = dir.join("out");
    let mot = asset(ARM26_IK);
    fails(
        &[
            "analyze",
            "--model",
            &model,
            "--coordinates",
            &mot,
            "--out",
            out.to_str().unwrap(),
        ],
        &["trunc.osim:", "malformed XML"],
        &out,
    );
}

#[test]
fn truncated_motion_row_names_the_line() {
    // a file cut off inside its last row: fewer values than column labels
    let dir = scratch("trunc-mot");
    let text = lines(&read(ARM26_IK), 13);
    let cut = text.trim_end().rsplit_once('\t').unwrap().0;
    let mot = put(&dir, "cut.mot", &format!("{cut}\n"));
    analyze_fails(&dir, &mot, &["cut.mot:13", "2 values", "3 columns"]);
}

#[test]
fn marker_row_with_missing_columns_names_the_line() {
    let dir = scratch("trc-cols");
    let text = read(ARM26_TRC);
    let row13: Vec<&str> = text.lines().nth(12).unwrap().split('\t').take(8).collect();
    let trc = put(
        &dir,
        "short.trc",
        &format!("{}{}\n", lines(&text, 12), row13.join("\t")),
    );
    let out = dir.join("out");
    let model = asset(ARM26);
    let mot = out.join("ik.mot");
    fails(
        &[
            "ik",
            "--model",
            &model,
            "--markers",
            &trc,
            "--out",
            mot.to_str().unwrap(),
        ],
        &["short.trc:13", "8 values", "11 columns"],
        &out,
    );
}

#[test]
fn infinite_value_names_line_and_column() {
    let dir = scratch("inf");
    let text = lines(&read(ARM26_IK), 13);
    let mut rows: Vec<String> = text.lines().map(str::to_string).collect();
    let mut fields: Vec<&str> = rows[11].split('\t').collect();
    fields[1] = "inf";
    rows[11] = fields.join("\t");
    let mot = put(&dir, "inf.mot", &(rows.join("\n") + "\n"));
    analyze_fails(&dir, &mot, &["inf.mot:12", "r_shoulder_elev", "not finite"]);
}

#[test]
fn in_degrees_header_that_is_neither_yes_nor_no() {
    let dir = scratch("deg");
    let text = lines(&read(ARM26_IK), 20);
    assert!(text.contains("inDegrees=yes"));
    let mot = put(
        &dir,
        "rad.mot",
        &text.replace("inDegrees=yes", "inDegrees=radians"),
    );
    analyze_fails(&dir, &mot, &["rad.mot:5", "inDegrees", "radians"]);
}

#[test]
fn motion_without_a_model_coordinate() {
    let dir = scratch("unknown-coord");
    let text = lines(&read(ARM26_IK), 20)
        .replace("r_shoulder_elev", "shoulder")
        .replace("r_elbow_flex", "elbow");
    let mot = put(&dir, "renamed.mot", &text);
    analyze_fails(&dir, &mot, &["renamed.mot", "no column matches", "arm26"]);
}

#[test]
fn actuator_file_with_an_unknown_coordinate() {
    let dir = scratch("unknown-act");
    let text = read("opensim/arm26/arm26_Reserve_Actuators.xml").replace(
        "<coordinate> r_elbow_flex </coordinate>",
        "<coordinate> r_elbow_bogus </coordinate>",
    );
    let act = put(&dir, "reserves.xml", &text);
    let out = dir.join("out");
    let (model, mot) = (asset(ARM26), asset(ARM26_IK));
    fails(
        &[
            "so",
            "--model",
            &model,
            "--coordinates",
            &mot,
            "--actuators",
            &act,
            "--out",
            out.to_str().unwrap(),
        ],
        &[
            "reserves.xml",
            "CoordinateActuator `r_elbow_flex_reserve`",
            "r_elbow_bogus",
        ],
        &out,
    );
}

#[test]
fn group_file_with_an_unknown_muscle() {
    let dir = scratch("unknown-muscle");
    let groups = put(
        &dir,
        "groups.toml",
        "[[group]]\nname = \"triceps\"\nmembers = [\"TRIlong\", \"TRIbogus\"]\n",
    );
    let out = dir.join("out");
    let (model, mot) = (asset(ARM26), asset(ARM26_IK));
    fails(
        &[
            "tensions",
            "--model",
            &model,
            "--coordinates",
            &mot,
            "--groups",
            &groups,
            "--out",
            out.to_str().unwrap(),
        ],
        &["groups.toml", "triceps", "TRIbogus"],
        &out,
    );
}

#[test]
fn empty_motion_and_empty_marker_file() {
    let dir = scratch("empty");
    // the header and the column labels, no rows
    let mot = put(&dir, "empty.mot", &lines(&read(ARM26_IK), 11));
    analyze_fails(&dir, &mot, &["empty.mot", "no rows"]);

    let trc = put(&dir, "empty.trc", &lines(&read(ARM26_TRC), 6));
    let out = dir.join("ik-out");
    let model = asset(ARM26);
    let ik = out.join("ik.mot");
    fails(
        &[
            "ik",
            "--model",
            &model,
            "--markers",
            &trc,
            "--out",
            ik.to_str().unwrap(),
        ],
        &["empty.trc", "no frames"],
        &out,
    );
}

#[test]
fn muscle_on_a_missing_body_names_line_and_element() {
    let dir = scratch("no-body");
    let text = read(ARM26).replacen(
        "<socket_parent_frame>/bodyset/r_humerus</socket_parent_frame>",
        "<socket_parent_frame>/bodyset/no_such_body</socket_parent_frame>",
        1,
    );
    let model = put(&dir, "nobody.osim", &text);
    let out = dir.join("out");
    let mot = asset(ARM26_IK);
    fails(
        &[
            "analyze",
            "--model",
            &model,
            "--coordinates",
            &mot,
            "--out",
            out.to_str().unwrap(),
        ],
        &["nobody.osim:", "PathPoint[TRIlong-P2]", "no_such_body"],
        &out,
    );
}

#[test]
fn invalid_xml_tag_name_is_a_clear_error() {
    // OpenSim's examples (ToyLanding, BouncingBlock) write `HuntCrossleyForce::ContactParametersSet`,
    // which is not an XML name; the reader reports it with its position instead of panicking
    let dir = scratch("tag");
    let text = read(ARM26).replacen(
        "<BodySet",
        "<HuntCrossleyForce::ContactParametersSet/><BodySet",
        1,
    );
    let line = text[..text.find("<HuntCrossleyForce::").unwrap()]
        .matches('\n')
        .count()
        + 1;
    let model = put(&dir, "contact.osim", &text);
    let out = dir.join("out");
    let mot = asset(ARM26_IK);
    fails(
        &[
            "analyze",
            "--model",
            &model,
            "--coordinates",
            &mot,
            "--out",
            out.to_str().unwrap(),
        ],
        &[&format!("contact.osim:{line}:"), "invalid name token"],
        &out,
    );
}

#[test]
fn path_point_inside_a_wrap_obstacle_warns_or_with_strict_fails() {
    // TRIlat-P4 moved to the centre of the `TRI` wrap cylinder, both on r_humerus: the point
    // moves with the obstacle, so no pose brings it out and that wrap never engages. OpenSim
    // runs such models (walk3d has one), so by default the run goes on with one warning line
    // naming file, muscle, point and obstacle; `--strict` refuses it with the same names.
    let dir = scratch("wrap");
    let text = with_point_location(&read(ARM26), "TRIlat-P4", "0.0028 -0.2919 -0.0069");
    let model = put(&dir, "inside.osim", &text);
    let out = dir.join("out");
    let mot = asset(ARM26_IK);
    let args = [
        "analyze",
        "--model",
        &model,
        "--coordinates",
        &mot,
        "--out",
        out.to_str().unwrap(),
    ];
    let names = [
        "inside.osim",
        "`TRIlat`",
        "`TRIlat-P4`",
        "wrap object `TRI`",
    ];
    let (ok, err) = sinew(&args);
    assert!(ok, "{err}");
    let warning: Vec<&str> = err.lines().filter(|l| l.contains("warning")).collect();
    assert_eq!(warning.len(), 1, "{err}");
    for n in names {
        assert!(warning[0].contains(n), "`{n}` not in: {}", warning[0]);
    }
    let strict = dir.join("strict");
    let mut args = args.to_vec();
    let s = strict.to_str().unwrap();
    args[6] = s;
    args.insert(0, "--strict");
    fails(&args, &names, &strict);
}

#[test]
fn path_point_entering_a_wrap_obstacle_in_some_poses_is_not_wrapped_there() {
    // A point on another body than the obstacle is not refused when the model is built: the
    // bodies move relative to each other, and while an end point is inside OpenSim skips the
    // wrap (the path runs straight), as Sinew does. TRIlat-P5 (on the ulna) is moved to the
    // `TRI` cylinder's centre at zero flexion (humerus → ulna offset 0.0061 −0.2904 −0.0123);
    // the run must give finite, positive lengths at every frame.
    let dir = scratch("wrap-some");
    let text = with_point_location(&read(ARM26), "TRIlat-P5", "-0.0033 -0.0015 0.0054");
    let model = put(&dir, "some.osim", &text);
    let out = dir.join("out");
    let mot = asset(ARM26_IK);
    let (ok, err) = sinew(&[
        "analyze",
        "--model",
        &model,
        "--coordinates",
        &mot,
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    // the reader refuses non-finite values, so reading it back checks them all
    let lengths = musculoskeletal::motion::Storage::from_file(out.join("lengths.sto")).unwrap();
    assert_eq!(lengths.nrow(), 121);
    let tri = lengths.column_by_label("TRIlat").unwrap();
    assert!(tri.iter().all(|l| l.is_finite() && *l > 0.0));
}

#[test]
fn infeasible_static_optimisation_frame_names_file_and_time() {
    // 1 N muscles and no reserve actuators cannot hold the arm
    let dir = scratch("infeasible");
    let text = read(ARM26);
    let mut weak = String::new();
    let mut rest = text.as_str();
    while let Some(i) = rest.find("<max_isometric_force>") {
        let j = i + rest[i..].find("</max_isometric_force>").unwrap();
        weak.push_str(&rest[..i]);
        weak.push_str("<max_isometric_force>1");
        rest = &rest[j..];
    }
    weak.push_str(rest);
    let model = put(&dir, "weak.osim", &weak);
    let out = dir.join("out");
    let mot = asset(ARM26_IK);
    fails(
        &[
            "so",
            "--model",
            &model,
            "--coordinates",
            &mot,
            "--time-range",
            "0",
            "0.05",
            "--out",
            out.to_str().unwrap(),
        ],
        &["arm26_InverseKinematics.mot", "frame t = 0", "infeasible"],
        &out,
    );
}

#[test]
fn manipulator_config_errors_name_file_key_and_line() {
    let dir = scratch("toml");
    let text = read("manipulator/sflm.toml");
    let out = dir.join("out");
    // a non-physical value
    let bad = put(
        &dir,
        "negative.toml",
        &text.replacen("mass = 20.0", "mass = -20.0", 1),
    );
    fails(
        &[
            "manipulator",
            "--config",
            &bad,
            "--out",
            out.to_str().unwrap(),
        ],
        &["negative.toml", "mass", "-20"],
        &out,
    );
    // a file cut off in the middle of a table header
    let cut = text.find("[platform]").unwrap() + 4;
    let bad = put(&dir, "cut.toml", &text[..cut]);
    let line = text[..cut].matches('\n').count() + 1;
    fails(
        &[
            "manipulator",
            "--config",
            &bad,
            "--out",
            out.to_str().unwrap(),
        ],
        &["cut.toml", &format!("line {line}")],
        &out,
    );
}

#[test]
fn truncated_eye_model_names_line_and_column() {
    let dir = scratch("eye-json");
    let text = read("reference/eye/upat_v3_model.json");
    let model = put(&dir, "eye.json", &text[..text.len() / 3]);
    let out = dir.join("out");
    fails(
        &["eye", "--model", &model, "--out", out.to_str().unwrap()],
        &["eye.json", "line", "column"],
        &out,
    );
}

#[test]
fn outputs_never_replace_inputs() {
    let dir = scratch("overwrite");
    // analyze: the coordinates file is where an output would go
    let out = dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    let original = read(ARM26_IK);
    let mot = put(&out, "lengths.sto", &original);
    let model = asset(ARM26);
    let (ok, err) = sinew(&[
        "analyze",
        "--model",
        &model,
        "--coordinates",
        &mot,
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!ok);
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(err.contains("lengths.sto"), "{err}");
    assert_eq!(std::fs::read_to_string(&mot).unwrap(), original);

    // id: --out is the coordinates file
    let mot = put(&dir, "coords.mot", &original);
    let (ok, err) = sinew(&[
        "id",
        "--model",
        &model,
        "--coordinates",
        &mot,
        "--out",
        &mot,
    ]);
    assert!(!ok);
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(err.contains("coords.mot"), "{err}");
    assert_eq!(std::fs::read_to_string(&mot).unwrap(), original);
    // no temporary left beside either
    for d in [&dir, &out] {
        for e in std::fs::read_dir(d).unwrap() {
            let name = e.unwrap().file_name().to_string_lossy().into_owned();
            assert!(!name.ends_with(".tmp"), "{name} left in {}", d.display());
        }
    }
}

#[test]
fn report_tables_refuse_non_finite_values() {
    use apps::report::{ReportError, Table};
    let e = Table::new(
        vec!["t".into(), "x".into(), "y".into()],
        vec![vec![0.0, 1.0, 2.0], vec![0.25, 3.0, f64::NAN]],
    )
    .unwrap_err();
    assert!(
        matches!(&e, ReportError::NonFinite { column, row: 1, first_value, .. }
            if column == "y" && *first_value == 0.25),
        "{e}"
    );
    assert!(e.to_string().contains("`y` at t = 0.25"), "{e}");
}

#[test]
fn report_writer_is_atomic() {
    let dir = scratch("atomic");
    let path = dir.join("sub").join("table.csv");
    apps::report::write_file(&path, "t,x\n0,1\n").unwrap();
    apps::report::write_file(&path, "t,x\n0,2\n").unwrap();
    assert_eq!(std::fs::read_to_string(&path).unwrap(), "t,x\n0,2\n");
    let names: Vec<_> = std::fs::read_dir(dir.join("sub"))
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names, ["table.csv"]);
    // a failed write (the target is a directory) leaves no temporary behind
    let blocked = dir.join("sub").join("blocked");
    std::fs::create_dir_all(blocked.join("x")).unwrap();
    assert!(apps::report::write_file(&blocked, "x").is_err());
    let names: Vec<_> = std::fs::read_dir(dir.join("sub"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(names.iter().all(|n| !n.ends_with(".tmp")), "{names:?}");
}

#[test]
fn an_output_named_like_an_input_is_refused_and_the_input_kept() {
    // the eye study's model (JSON form) saved as `summary.json` in the output directory: the
    // run must stop before replacing it, name the file, and leave its bytes unchanged
    let dir = scratch("eye-overwrite");
    let text = read("reference/eye/upat_v3_model.json");
    let model = put(&dir, "summary.json", &text);
    let (ok, err) = sinew(&["eye", "--model", &model, "--out", dir.to_str().unwrap()]);
    assert!(!ok, "eye replaced its input");
    assert_eq!(err.trim().lines().count(), 1, "not one line: {err}");
    assert!(
        err.contains("summary.json") && err.contains("refusing to overwrite"),
        "{err}"
    );
    assert_eq!(std::fs::read_to_string(&model).unwrap(), text);
}
