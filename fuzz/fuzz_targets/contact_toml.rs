//! `sinew tensions --contact`: the contact-point setup (TOML in `ContactSetup`'s layout).
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = toml::from_str::<musculoskeletal::tensions::ContactSetup>(text);
    }
});
