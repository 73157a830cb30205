//! The `ExpressionBasedCoordinateForce` formula parser and evaluator.
#![no_main]

use libfuzzer_sys::fuzz_target;
use musculoskeletal::expression::Expression;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data)
        && let Ok(e) = Expression::parse(text)
    {
        for (q, qdot) in [(0.0, 0.0), (0.3, -1.2), (-2.0, 1e3)] {
            let _ = e.eval(q, qdot);
        }
    }
});
