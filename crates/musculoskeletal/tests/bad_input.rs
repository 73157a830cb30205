//! Bad `.osim` input gets a typed error naming the file, line and element — never a panic.

mod common;
use common::ROOT;

use std::path::Path;

use musculoskeletal::osim::import_str;
use musculoskeletal::{Model, MusculoskeletalError, PathData};

fn arm26() -> String {
    std::fs::read_to_string(format!("{ROOT}assets/opensim/arm26/arm26.osim")).unwrap()
}

/// `text` with the first `<tag>…</tag>`'s content replaced by `value`.
fn with_value(text: &str, tag: &str, value: &str) -> String {
    let open = format!("<{tag}>");
    let start = text.find(&open).unwrap() + open.len();
    let end = start + text[start..].find(&format!("</{tag}>")).unwrap();
    format!("{}{value}{}", &text[..start], &text[end..])
}

fn err(text: &str) -> MusculoskeletalError {
    import_str(text, Path::new("bad.osim"))
        .and_then(Model::new)
        .unwrap_err()
}

#[test]
fn malformed_xml_names_line_and_column() {
    let text = arm26().replacen("</BodySet>", "</BodySe>", 1);
    let e = err(&text);
    assert!(
        matches!(e, MusculoskeletalError::Xml { line, .. } if line > 1),
        "{e}"
    );
    assert!(e.to_string().starts_with("bad.osim:"), "{e}");
}

#[test]
fn invalid_tag_names_are_reported() {
    // as in OpenSim's ToyLanding/BouncingBlock examples
    let text = arm26().replacen(
        "<BodySet",
        "<HuntCrossleyForce::ContactParametersSet/><BodySet",
        1,
    );
    assert!(text.contains("::ContactParametersSet"));
    let e = err(&text);
    assert!(matches!(e, MusculoskeletalError::Xml { .. }), "{e}");
}

#[test]
fn path_point_on_a_missing_body() {
    let text = arm26().replacen(
        "<socket_parent_frame>/bodyset/r_humerus</socket_parent_frame>",
        "<socket_parent_frame>/bodyset/no_such_body</socket_parent_frame>",
        1,
    );
    let e = err(&text);
    assert!(
        matches!(&e, MusculoskeletalError::UnknownReference { name, .. } if name.contains("no_such_body")),
        "{e}"
    );
}

#[test]
fn non_finite_and_malformed_numbers() {
    let text = with_value(&arm26(), "max_isometric_force", "NaN");
    let e = err(&text);
    assert!(
        matches!(&e, MusculoskeletalError::Element { element, .. } if element.contains("max_isometric_force")),
        "{e}"
    );
    let text = with_value(&arm26(), "mass", "heavy");
    let e = err(&text);
    assert!(
        matches!(&e, MusculoskeletalError::Element { line, .. } if *line > 1),
        "{e}"
    );
}

#[test]
fn unknown_wrap_object_and_joint_type() {
    let text = arm26().replacen(
        "<wrap_object>TRI</wrap_object>",
        "<wrap_object>nowhere</wrap_object>",
        1,
    );
    let e = err(&text);
    assert!(
        matches!(
            &e,
            MusculoskeletalError::UnknownReference {
                kind: "wrap object",
                ..
            }
        ),
        "{e}"
    );
    let text = arm26()
        .replacen(
            "<CustomJoint name=\"r_shoulder\">",
            "<EllipsoidJoint name=\"r_shoulder\">",
            1,
        )
        .replacen("</CustomJoint>", "</EllipsoidJoint>", 1);
    let e = err(&text);
    assert!(
        matches!(
            &e,
            MusculoskeletalError::Unsupported {
                what: "joint type",
                ..
            }
        ),
        "{e}"
    );
}

#[test]
fn non_finite_coordinates_are_rejected_by_name() {
    let model = Model::import(format!("{ROOT}assets/opensim/arm26/arm26.osim")).unwrap();
    let mut data = PathData::new(&model);
    let e = model
        .muscle_lengths(&mut data, &[0.1, f64::NAN])
        .unwrap_err();
    assert!(e.to_string().contains("r_elbow_flex"), "{e}");
    let e = model.muscle_lengths(&mut data, &[0.1]).unwrap_err();
    assert!(
        matches!(e, MusculoskeletalError::InvalidInput { .. }),
        "{e}"
    );
}
