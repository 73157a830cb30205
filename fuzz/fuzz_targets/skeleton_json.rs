//! The native rigid-body model description (`skeleton::ModelDescription`, JSON), built into a
//! `Model` and run through RNEA at its neutral configuration.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(desc) = serde_json::from_slice::<skeleton::ModelDescription>(data) else {
        return;
    };
    let Ok(model) = skeleton::Model::new(desc) else {
        return;
    };
    let mut d = skeleton::Data::new(&model);
    let q = skeleton::neutral(&model);
    let z = nalgebra::DVector::zeros(model.nv());
    let _ = skeleton::rnea(&model, &mut d, &q, &z, &z);
});
