//! The bundled innervation table (`assets/neuro/innervation.csv`): coverage of the three bundled
//! OpenSim models, anatomy checks against Gray's Anatomy (1918), the connectivity `C`, and
//! typed errors for malformed CSV.

use std::collections::BTreeSet;

use apps::neuromuscular::innervation::{
    Division, InnervationError, InnervationTable, RAMUS_COUNT, Ramus, Segment, Side, ramus_groups,
};

const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../");
const TABLE: &str = "assets/neuro/innervation.csv";

fn table() -> InnervationTable {
    InnervationTable::from_csv(format!("{ROOT}{TABLE}")).unwrap()
}

/// Muscle names of a bundled model, in model order, from our OpenSim importer.
fn model_muscles(path: &str) -> Vec<String> {
    let m = musculoskeletal::osim::import(format!("{ROOT}{path}")).unwrap();
    m.muscles.iter().map(|m| m.name.clone()).collect()
}

const MODELS: [(&str, &str, usize); 3] = [
    (
        "fullbody",
        "assets/opensim/fullbody/cyclistFullBodyMuscle.osim",
        520,
    ),
    (
        "gait2392",
        "assets/opensim/gait2392/subject01_simbody.osim",
        92,
    ),
    ("arm26", "assets/opensim/arm26/arm26.osim", 6),
];

fn segs(list: &str) -> Vec<Segment> {
    list.split(';').map(|s| s.parse().unwrap()).collect()
}

#[test]
fn every_muscle_of_the_bundled_models_has_a_row() {
    let t = table();
    assert_eq!(t.models(), vec!["fullbody", "gait2392", "arm26"]);
    for (model, path, n) in MODELS {
        let muscles = model_muscles(path);
        assert_eq!(muscles.len(), n, "{model}: muscle count");
        assert_eq!(t.rows_for_model(model).count(), n, "{model}: row count");
        let w = t.connectivity(model, &muscles).unwrap();
        assert!(
            w.unmatched.is_empty(),
            "{model}: unmatched {:?}",
            w.unmatched
        );
        assert_eq!(w.connectivity.nwire(), n);
        assert_eq!(w.connectivity.nramus(), RAMUS_COUNT);
        for (j, name) in muscles.iter().enumerate() {
            assert!(
                !w.connectivity.wire_rami(j).is_empty(),
                "{model}: wire {name} has no ramus"
            );
        }
        // rows and the model agree on the set of names (no stale rows)
        let rows: BTreeSet<&str> = t.rows_for_model(model).map(|r| r.muscle.as_str()).collect();
        let names: BTreeSet<&str> = muscles.iter().map(String::as_str).collect();
        assert_eq!(rows, names, "{model}");
    }
    assert_eq!(t.rows().len(), 618);
}

#[test]
fn rows_are_well_formed() {
    let t = table();
    for r in t.rows() {
        assert!(!r.roots.is_empty(), "{}: no roots", r.muscle);
        assert!(r.source.starts_with("Gray 1918"), "{}: source", r.muscle);
        // the side column agrees with the name suffix where there is one
        let suffix = r.muscle.rsplit('_').next().unwrap();
        match suffix {
            "r" | "R" => assert_eq!(r.side, Side::Right, "{}", r.muscle),
            "l" | "L" => assert_eq!(r.side, Side::Left, "{}", r.muscle),
            _ => assert_eq!(
                r.side,
                Side::Right,
                "{}: unsuffixed muscles are right",
                r.muscle
            ),
        }
        // plexus rami: limb and body-wall muscles are ventral; dorsal only for back muscles
        if r.division == Division::Dorsal {
            assert!(
                [
                    "multifidus",
                    "longissimus",
                    "iliocostalis",
                    "splenius",
                    "semispinalis",
                    "erector spinae"
                ]
                .iter()
                .any(|m| r.anatomical_muscle.contains(m)),
                "{}: dorsal ramus for {}",
                r.muscle,
                r.anatomical_muscle
            );
        }
    }
}

#[test]
fn ramus_names_round_trip_and_count_124() {
    let all = Ramus::all();
    assert_eq!(all.len(), 124);
    for (k, r) in all.iter().enumerate() {
        assert_eq!(r.index(), k);
        assert_eq!(r.name().parse::<Ramus>().unwrap(), *r);
    }
    assert_eq!(all[0].name(), "C1_ventral_r");
    assert_eq!(all[30].name(), "Co1_ventral_r");
    assert_eq!(all[31].name(), "C1_dorsal_r");
    assert_eq!(all[123].name(), "Co1_dorsal_l");
    for bad in ["C9", "T13", "L0", "L05", "S6", "Co2", "X1", "", "l3"] {
        assert!(bad.parse::<Segment>().is_err(), "{bad:?} accepted");
    }
    assert!("L3_ventral".parse::<Ramus>().is_err());
    assert!("L3_lateral_r".parse::<Ramus>().is_err());
}

fn check(t: &InnervationTable, model: &str, muscle: &str, nerve: &str, roots: &str) {
    let r = t
        .row(model, muscle)
        .unwrap_or_else(|| panic!("{model}:{muscle} missing"));
    assert!(
        r.nerve.contains(nerve),
        "{model}:{muscle}: nerve {} (expected {nerve})",
        r.nerve
    );
    assert_eq!(r.roots, segs(roots), "{model}:{muscle}");
}

/// Known anatomy (Gray 1918 root values of the nerves; see the table's README).
#[test]
fn known_anatomy() {
    let t = table();
    // quadriceps and sartorius: femoral, L2-L4 (Gray p. 955); the patellar-reflex rami
    for m in ["recfem_r", "vasint_r", "vaslat140_r", "vasmed_l", "sart_l"] {
        check(&t, "fullbody", m, "femoral", "L2;L3;L4");
    }
    for m in ["rect_fem_r", "vas_med_r", "vas_int_l", "vas_lat_l", "sar_r"] {
        check(&t, "gait2392", m, "femoral", "L2;L3;L4");
    }
    // triceps surae: tibial nerve, which Gray derives from L4-S3 (includes S1, S2)
    for m in ["soleus_r", "gasmed_l", "gaslat140_r"] {
        check(&t, "fullbody", m, "tibial", "L4;L5;S1;S2;S3");
    }
    for m in ["soleus_l", "med_gas_r", "lat_gas_r"] {
        check(&t, "gait2392", m, "tibial", "L4;L5;S1;S2;S3");
    }
    // gluteus maximus: inferior gluteal L5-S2 (Gray p. 959)
    for m in ["glmax1_r", "glmax2_r", "glmax3_l"] {
        check(&t, "fullbody", m, "inferior gluteal", "L5;S1;S2");
    }
    for m in ["glut_max1_r", "glut_max3_l"] {
        check(&t, "gait2392", m, "inferior gluteal", "L5;S1;S2");
    }
    // gluteus medius/minimus and TFL: superior gluteal L4-S1 (Gray p. 959)
    for m in ["glmed1_r", "glmin3_l", "tfl_r"] {
        check(&t, "fullbody", m, "superior gluteal", "L4;L5;S1");
    }
    // biceps brachii: musculocutaneous, Gray's table 5, 6, 7 C (includes C5-C6)
    for m in ["BIClong", "BICshort", "BRA"] {
        check(&t, "arm26", m, "musculocutaneous", "C5;C6;C7");
    }
    check(&t, "fullbody", "BIClong_l", "musculocutaneous", "C5;C6;C7");
    // triceps: radial
    check(&t, "arm26", "TRIlong", "radial", "C6;C7;C8;T1");
    // deltoid: axillary C5-C6; serratus anterior: long thoracic C5-C7 (Gray p. 933)
    check(&t, "fullbody", "DELT2_l", "axillary", "C5;C6");
    check(&t, "fullbody", "SerrAnt5_1_R", "long thoracic", "C5;C6;C7");
    // hamstrings: tibial portion; biceps short head: common peroneal L4-S2
    check(&t, "fullbody", "semiten_r", "tibial", "L4;L5;S1;S2;S3");
    check(&t, "fullbody", "bfsh140_r", "peroneal", "L4;L5;S1;S2");
    check(&t, "gait2392", "tib_ant_r", "peroneal", "L4;L5;S1;S2");
    // adductors and gracilis: obturator L2-L4
    check(&t, "gait2392", "grac_l", "obturator", "L2;L3;L4");
    // lumbar multifidus: dorsal ramus of its own segment
    let mf = t.row("fullbody", "MF_m3t_2_l").unwrap();
    assert_eq!(mf.division, Division::Dorsal);
    assert_eq!(mf.roots, segs("L3"));
    assert_eq!(mf.side, Side::Left);
}

/// Columns of `C` for the knee extensors include L2-L4 ventral rami of their side and no
/// sacral ramus; the hip extensor gluteus maximus has no L2-L4 ramus (the patellar reflex test
/// of study B drives L2-L4).
#[test]
fn connectivity_for_the_patellar_reflex() {
    let t = table();
    let muscles = model_muscles(MODELS[0].1);
    let w = t.connectivity("fullbody", &muscles).unwrap();
    let c = &w.connectivity;
    let ramus = |name: &str| name.parse::<Ramus>().unwrap().index();
    let wire = |name: &str| muscles.iter().position(|m| m == name).unwrap();
    for s in ["L2", "L3", "L4"] {
        let r = ramus(&format!("{s}_ventral_r"));
        assert!(c.is_connected(r, wire("vaslat140_r")));
        assert!(c.is_connected(r, wire("recfem_r")));
        assert!(!c.is_connected(r, wire("vaslat140_l")), "side mixed up");
        assert!(!c.is_connected(r, wire("glmax1_r")));
    }
    assert!(!c.is_connected(ramus("S1_ventral_r"), wire("vaslat140_r")));
    assert_eq!(w.ramus_names[ramus("L3_ventral_r")], "L3_ventral_r");
    // paper-style groups: rami reaching identical wire sets merged; none empty, all disjoint
    let groups = ramus_groups(c);
    let used: usize = (0..c.nramus())
        .filter(|&r| !c.ramus_entries(r).is_empty())
        .count();
    let grouped: usize = groups.iter().map(Vec::len).sum();
    assert_eq!(grouped, used);
    assert!(groups.len() <= used);
    // T7-T11 ventral right reach exactly the abdominal-wall strands (lower intercostal
    // nerves), so they form one group; T12 also reaches quadratus lumborum, L2 and L3 differ
    // (L2 also reaches quadratus lumborum), as do the two sides
    let g_of = |r: usize| groups.iter().position(|g| g.contains(&r)).unwrap();
    for s in ["T8", "T9", "T10", "T11"] {
        assert_eq!(
            g_of(ramus("T7_ventral_r")),
            g_of(ramus(&format!("{s}_ventral_r")))
        );
    }
    assert_ne!(g_of(ramus("T11_ventral_r")), g_of(ramus("T12_ventral_r")));
    assert_ne!(g_of(ramus("L2_ventral_r")), g_of(ramus("L3_ventral_r")));
    assert_ne!(g_of(ramus("T7_ventral_r")), g_of(ramus("T7_ventral_l")));
    assert_eq!(c.ramus_entries(ramus("T7_ventral_r")).len(), 20);
    // measured on the bundled table (documented in assets/neuro/README.md)
    assert_eq!(used, 94);
    assert_eq!(groups.len(), 82);
    assert_eq!(c.nnz(), 1386);
}

#[test]
fn unmatched_and_duplicate_wires_are_reported() {
    let t = table();
    let w = t
        .connectivity("arm26", &["BIClong", "NOPE", "TRIlat"])
        .unwrap();
    assert_eq!(w.unmatched, vec!["NOPE".to_string()]);
    assert!(w.connectivity.wire_rami(1).is_empty());
    assert!(!w.connectivity.wire_rami(2).is_empty());
    // the same muscle name in another model does not match
    let w = t.connectivity("nomodel", &["BIClong"]).unwrap();
    assert_eq!(w.unmatched, vec!["BIClong".to_string()]);
    match t.connectivity("arm26", &["BIClong", "TRIlat", "BIClong"]) {
        Err(InnervationError::DuplicateWire {
            name,
            first: 0,
            second: 2,
        }) => assert_eq!(name, "BIClong"),
        other => panic!("{other:?}"),
    }
}

const HEADER: &str =
    "model,muscle,side,anatomical_muscle,nerve,division,roots,basis,evidence,source,url,note\n";

fn parse(body: &str) -> Result<InnervationTable, InnervationError> {
    InnervationTable::parse(&format!("{HEADER}{body}"), "bad.csv")
}

#[test]
fn quoted_fields_with_commas_quotes_and_newlines() {
    let t = parse(
        "m,a_r,r,\"vastus, lateral\",femoral,ventral,L2;L3;L4,nerve,retrieved,\"Gray 1918, \"\"p. 955\"\"\",,\"two\nlines\"\r\n\
         \n\
         m,b_l,l,x,y,dorsal, L1 ,rule,rule,Gray 1918,,\n",
    )
    .unwrap();
    assert_eq!(t.rows().len(), 2);
    let a = &t.rows()[0];
    assert_eq!(a.anatomical_muscle, "vastus, lateral");
    assert_eq!(a.source, "Gray 1918, \"p. 955\"");
    assert_eq!(a.note, "two\nlines");
    assert_eq!(a.line, 2);
    // the second record starts after the multi-line field and a blank line
    assert_eq!(t.rows()[1].line, 5);
    assert_eq!(t.rows()[1].roots, segs("L1"));
    // header columns may come in any order; extra columns are ignored
    let t = InnervationTable::parse(
        "extra,muscle,model,side,anatomical_muscle,nerve,division,roots,basis,evidence,source,url,note\n\
         z,a_r,m,r,x,y,ventral,C5,nerve,recalled,Gray 1918,,\n",
        "reordered.csv",
    )
    .unwrap();
    assert_eq!(t.row("m", "a_r").unwrap().roots, segs("C5"));
}

#[test]
fn malformed_csv_gives_typed_errors_with_positions() {
    // unterminated quote: reported where the quote opens
    match parse("m,a_r,r,x,y,ventral,L2,nerve,recalled,\"Gray 1918,,\n") {
        Err(InnervationError::Syntax {
            line, column, path, ..
        }) => {
            assert_eq!((line, column), (2, 39));
            assert_eq!(path.to_str(), Some("bad.csv"));
        }
        other => panic!("{other:?}"),
    }
    // stray quote inside an unquoted field
    match parse("m,a_r,r,x\"y,y,ventral,L2,nerve,recalled,Gray,,\n") {
        Err(InnervationError::Syntax {
            line: 2,
            column: 10,
            ..
        }) => {}
        other => panic!("{other:?}"),
    }
    // text after a closing quote
    match parse("m,a_r,r,\"x\"y,y,ventral,L2,nerve,recalled,Gray,,\n") {
        Err(InnervationError::Syntax {
            line: 2,
            column: 12,
            ..
        }) => {}
        other => panic!("{other:?}"),
    }
    // wrong field count
    match parse("m,a_r,r,x,y,ventral,L2,nerve,recalled,Gray,\n") {
        Err(InnervationError::FieldCount {
            line: 2,
            expected: 12,
            found: 11,
            ..
        }) => {}
        other => panic!("{other:?}"),
    }
    // bad values, each named by line, column number and column name
    let cases = [
        ("m,a_r,x,x,y,ventral,L2,nerve,recalled,Gray,,\n", 3, "side"),
        (
            "m,a_r,r,x,y,lateral,L2,nerve,recalled,Gray,,\n",
            6,
            "division",
        ),
        (
            "m,a_r,r,x,y,ventral,L2;L9,nerve,recalled,Gray,,\n",
            7,
            "roots",
        ),
        (
            "m,a_r,r,x,y,ventral,L2;L2,nerve,recalled,Gray,,\n",
            7,
            "roots",
        ),
        ("m,a_r,r,x,y,ventral,,nerve,recalled,Gray,,\n", 7, "roots"),
        ("m,a_r,r,x,y,ventral,L2,guess,recalled,Gray,,\n", 8, "basis"),
        ("m,a_r,r,x,y,ventral,L2,nerve,maybe,Gray,,\n", 9, "evidence"),
        ("m,a_r,r,x,y,ventral,L2,nerve,recalled,,,\n", 10, "source"),
        ("m,,r,x,y,ventral,L2,nerve,recalled,Gray,,\n", 2, "muscle"),
    ];
    for (body, col, col_name) in cases {
        let text = format!("m,ok_r,r,x,y,ventral,L2,nerve,recalled,Gray,,\n{body}");
        match parse(&text) {
            Err(e @ InnervationError::Field { .. }) => {
                let InnervationError::Field {
                    line, column, name, ..
                } = &e
                else {
                    unreachable!()
                };
                assert_eq!((*line, *column, *name), (3, col, col_name), "{body}");
                let msg = e.to_string();
                assert!(msg.starts_with("bad.csv:3: column"), "{msg}");
            }
            other => panic!("{body}: {other:?}"),
        }
    }
    // duplicate row
    match parse(
        "m,a_r,r,x,y,ventral,L2,nerve,recalled,Gray,,\nm,b_r,r,x,y,ventral,L2,nerve,recalled,Gray,,\nm,a_r,r,x,y,ventral,L3,nerve,recalled,Gray,,\n",
    ) {
        Err(InnervationError::DuplicateRow {
            line: 4, first: 2, ..
        }) => {}
        other => panic!("{other:?}"),
    }
    // missing header column, empty file, missing file
    match InnervationTable::parse("model,muscle\nm,a\n", "h.csv") {
        Err(InnervationError::MissingColumn { name: "side", .. }) => {}
        other => panic!("{other:?}"),
    }
    assert!(matches!(
        InnervationTable::parse("", "empty.csv"),
        Err(InnervationError::MissingColumn { .. })
    ));
    match InnervationTable::from_csv("/nonexistent/innervation.csv") {
        Err(e @ InnervationError::Io { .. }) => {
            assert!(e.to_string().starts_with("/nonexistent/innervation.csv"))
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn table_round_trips_through_serde() {
    let t = table();
    let json = serde_json::to_string(&t).unwrap();
    let back: InnervationTable = serde_json::from_str(&json).unwrap();
    assert_eq!(back, t);
    assert!(back.row("fullbody", "glmax1_r").is_some());
}
