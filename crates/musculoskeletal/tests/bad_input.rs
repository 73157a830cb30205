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

#[test]
fn path_point_fixed_inside_its_own_wrap_obstacle() {
    // TRIlat-P4 moved to the centre of the `TRI` cylinder (radius 16 mm, length 50 mm), both
    // on r_humerus: found when the model is built, with the radius as depth (the nearer of
    // side and ends); the model loads (OpenSim runs it, skipping that wrap) and the strict
    // check refuses it
    let text = arm26();
    let clean = Model::new(import_str(&text, Path::new("arm26.osim")).unwrap()).unwrap();
    assert!(clean.points_inside_wrap_obstacles().is_empty());
    let p4 = text.find("<PathPoint name=\"TRIlat-P4\">").unwrap();
    let loc = p4 + text[p4..].find("<location>").unwrap();
    let end = loc + text[loc..].find("</location>").unwrap() + "</location>".len();
    let text = format!(
        "{}<location>0.0028 -0.2919 -0.0069</location>{}",
        &text[..loc],
        &text[end..]
    );
    let model = Model::new(import_str(&text, Path::new("inside.osim")).unwrap()).unwrap();
    let inside = model.points_inside_wrap_obstacles();
    assert_eq!(inside.len(), 1, "{inside:?}");
    let p = &inside[0];
    assert_eq!(
        (p.muscle.as_str(), p.point.as_str(), p.wrap.as_str()),
        ("TRIlat", "TRIlat-P4", "TRI")
    );
    assert!((p.depth - 0.016).abs() < 1e-12, "{}", p.depth);
    let e = model.refuse_points_inside_wraps().unwrap_err();
    assert!(
        matches!(&e, MusculoskeletalError::PointInsideWrapObstacle { point, .. } if point == "TRIlat-P4"),
        "{e}"
    );
}

#[test]
fn walk3d_gastrocnemius_origin_lies_inside_its_condyle_wrap() {
    // a real instance in a distributed OpenSim model: gasmed_r-P1 (femur) is 0.9 mm inside the
    // ellipsoid GasMed_at_condyles_r (femur), so OpenSim never wraps that span either
    let model = Model::import(format!(
        "{ROOT}assets/opensim/walk3d/subject_walk_scaled.osim"
    ))
    .unwrap();
    let inside = model.points_inside_wrap_obstacles();
    let gasmed = inside
        .iter()
        .find(|p| p.point == "gasmed_r-P1")
        .unwrap_or_else(|| panic!("{inside:?}"));
    assert_eq!(gasmed.wrap, "GasMed_at_condyles_r");
    assert!(
        gasmed.depth > 0.0 && gasmed.depth < 2e-3,
        "{}",
        gasmed.depth
    );
}
