//! The manipulator study's TOML configurations (parse and validate, then the inverse
//! kinematics of the task at t = 0, which is the first thing a run does with a config).
#![no_main]

use apps::manipulator::config::ManipulatorConfig;
use apps::manipulator::model::inverse_kinematics;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data)
        && let Ok(cfg) = ManipulatorConfig::from_toml("fuzz.toml", text)
    {
        let _ = inverse_kinematics(&cfg, "fuzz.toml", 0.0);
    }
});
