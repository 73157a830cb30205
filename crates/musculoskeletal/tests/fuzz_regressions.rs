//! Inputs from fuzzing and from reviewing the parsers for it (`fuzz/`, docs/robustness.md):
//! each once crashed or could crash a parser; each now gives a typed error or a value.

use musculoskeletal::MusculoskeletalError;
use musculoskeletal::expression::Expression;

/// Nesting deep enough to overflow the stack of a recursive-descent parser (or of the
/// recursive evaluation and drop of its tree) is refused with a position, not a crash.
#[test]
fn deeply_nested_expressions_are_refused() {
    let n = 100_000;
    let cases = [
        format!("{}q{}", "(".repeat(n), ")".repeat(n)),
        format!("{}q", "-".repeat(n)),
        format!("q{}", "^q".repeat(n)),
        format!("q{}", "+q".repeat(n)),
        format!("q{}", "*q".repeat(n)),
        format!("{}q{}", "sin(".repeat(n), ")".repeat(n)),
    ];
    for text in &cases {
        match Expression::parse(text) {
            Err(MusculoskeletalError::Expression { message, .. }) => {
                assert!(message.contains("nested"), "{message}")
            }
            other => panic!("{}…: {other:?}", &text[..20]),
        }
    }
}

/// Real formulas, however long, stay far below the nesting limit.
#[test]
fn long_but_shallow_expressions_parse() {
    let poly: String = (0..200).map(|k| format!("+{k}e-3*q^{}", k % 7)).collect();
    let e = Expression::parse(&poly).unwrap();
    assert!(e.eval(0.5, 0.0).is_finite());
    let nested = format!("{}q{}", "(".repeat(100), ")".repeat(100));
    assert_eq!(Expression::parse(&nested).unwrap().eval(2.0, 0.0), 2.0);
}
