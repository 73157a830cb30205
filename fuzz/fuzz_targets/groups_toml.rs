//! `sinew tensions --groups FILE`: the equalisation groups TOML, checked against arm26's
//! muscles and resolved into wire groups as the tension LP uses them.
#![no_main]

use std::path::Path;
use std::sync::OnceLock;

use libfuzzer_sys::fuzz_target;
use musculoskeletal::Model;
use musculoskeletal::tensions::{GroupSource, resolve_groups};

static ARM26: OnceLock<Model> = OnceLock::new();

fuzz_target!(|data: &[u8]| {
    let model = ARM26.get_or_init(|| {
        let text = include_str!("../../assets/opensim/arm26/arm26.osim");
        Model::new(musculoskeletal::osim::import_str(text, Path::new("arm26.osim")).unwrap())
            .unwrap()
    });
    if let Ok(text) = std::str::from_utf8(data)
        && let Ok(groups) = apps::tensions::parse_groups(Path::new("groups.toml"), text, model)
    {
        let wires: Vec<usize> = (0..model.nmuscle()).collect();
        let _ = resolve_groups(model, &wires, &GroupSource::Named(groups));
    }
});
