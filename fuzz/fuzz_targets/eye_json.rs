//! The eye study's native JSON model (`sinew eye --model`), and the plant built from it.
#![no_main]

use apps::eye::{EyeModel, EyePlant, InsertionHandling};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(model) = serde_json::from_slice::<EyeModel>(data) {
        let _ = EyePlant::new(&model, InsertionHandling::AsModelled);
    }
});
