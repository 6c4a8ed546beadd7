//! `simulate` takes any `key=value` a user types: whatever the value, it
//! answers with a result or a named error, never a panic, and a request
//! beyond the run budget is refused (with the number it would need) rather
//! than run for hours.

use proptest::prelude::*;
use springwing_simulation::single::{SimulateError, models, simulate};

/// Values at the edges: zero, negative, tiny, huge, not finite, not a number.
const EDGES: &[&str] = &[
    "0", "-1", "1e-300", "1e300", "nan", "inf", "-inf", "0.5", "3", "abc", "",
];

proptest! {
    #![proptest_config(ProptestConfig::with_cases(
        std::env::var("PROPTEST_CASES").ok().and_then(|s| s.parse().ok()).unwrap_or(64)
    ))]
    #[test]
    fn any_single_value_gives_a_result_or_a_named_error(
        m in 0usize..64, k in 0usize..64, v in 0usize..EDGES.len()
    ) {
        let all = models();
        let model = &all[m % all.len()];
        let key = &model.parameters[k % model.parameters.len()].name;
        let set = vec![(key.clone(), EDGES[v].to_string())];
        match simulate(model.name, &set, false) {
            Ok(_) => {}
            Err(e) => prop_assert!(!e.to_string().is_empty()),
        }
    }
}

#[test]
fn a_run_beyond_the_budget_is_refused_with_what_it_would_need() {
    for (model, key, value) in [
        ("series-wing", "duration", "1e9"),
        ("linear-oscillator", "cycles", "100000000"),
        ("hybrid-hawkmoth", "dt", "1e-12"),
    ] {
        let set = vec![(key.to_string(), value.to_string())];
        let e = simulate(model, &set, false).unwrap_err();
        let text = e.to_string();
        assert!(matches!(e, SimulateError::BadValue { .. }), "{text}");
        assert!(
            text.contains("would need") && text.contains("the limit is"),
            "{text}"
        );
    }
}

#[test]
fn a_window_beyond_the_run_or_too_few_samples_is_refused_not_clamped() {
    for (model, key, value, reason) in [
        ("series-wing", "window", "100", "at most duration = 30"),
        ("parallel-wing", "window", "0", "must be positive"),
        ("series-wing", "samples_per_cycle", "0", "at least 4"),
        ("async-wing", "samples_per_period", "1", "at least 4"),
    ] {
        let set = vec![(key.to_string(), value.to_string())];
        let e = simulate(model, &set, false).unwrap_err();
        let text = e.to_string();
        assert!(
            matches!(e, SimulateError::BadValue { .. })
                && text.contains(key)
                && text.contains(reason),
            "{model} {key}={value}: {text}"
        );
    }
}

/// Inputs the property test found panicking (window outside the run, a
/// clamp with its bounds crossed, a sample count below the window).
#[test]
fn the_found_panics_are_answers_now() {
    for (model, key, value) in [
        ("hybrid-hawkmoth", "dt", "1e300"),
        ("async-wing", "periods", "1e-300"),
        ("nondim-wing", "cycles", "3"),
    ] {
        let set = vec![(key.to_string(), value.to_string())];
        let _ = simulate(model, &set, false);
    }
}
