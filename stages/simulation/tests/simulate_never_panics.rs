//! `simulate` takes any `key=value` a user types: whatever the value, it
//! answers with a result or a named error, never a panic, and a request
//! beyond the run budget is refused (with the number it would need) rather
//! than run for hours.

use proptest::prelude::*;
use springwing_simulation::single::{Budget, SimulateError, models, simulate, simulate_within};

/// Values at the edges: zero, negative, tiny, huge, not finite, not a number.
const EDGES: &[&str] = &[
    "0", "-1", "1e-300", "1e300", "nan", "inf", "-inf", "0.5", "3", "abc", "",
];

/// The random search's budget: every default run fits (the longest default,
/// the Ch1 wings, is 87 drive cycles of 3,840 samples), while a value that
/// asks for more is refused at once, so 10,000 cases explore values rather
/// than run time. The full budget's boundary has its own tests below.
const SEARCH: Budget = Budget {
    cycles: 1_000.0,
    steps: 1_000_000.0,
};

/// The answer to one `key=value`: a result, or an error that says something.
fn answers(model: &str, key: &str, value: &str) -> Result<(), String> {
    answers_within(model, key, value, &Budget::DEFAULT)
}

fn answers_within(model: &str, key: &str, value: &str, budget: &Budget) -> Result<(), String> {
    let set = vec![(key.to_string(), value.to_string())];
    match simulate_within(model, &set, false, budget) {
        Err(e) if e.to_string().is_empty() => Err(format!("{model} {key}={value}: empty error")),
        _ => Ok(()),
    }
}

/// Else the search would meet only refusals.
#[test]
fn every_default_run_fits_the_search_budget() {
    for model in models() {
        if let Err(e) = simulate_within(model.name, &[], false, &SEARCH) {
            panic!("{}: {e}", model.name);
        }
    }
}

#[test]
fn every_edge_value_of_every_parameter_gives_a_result_or_a_named_error() {
    for model in models() {
        for p in &model.parameters {
            for v in EDGES {
                answers(model.name, &p.name, v).unwrap();
            }
        }
    }
}

/// Any value a user may type: an edge, any float, a float of everyday size,
/// any integer.
fn any_value() -> impl Strategy<Value = String> {
    prop_oneof![
        prop::sample::select(EDGES).prop_map(str::to_string),
        any::<f64>().prop_map(|x| x.to_string()),
        (-1e3..1e3f64).prop_map(|x| x.to_string()),
        any::<i64>().prop_map(|x| x.to_string()),
    ]
}

/// `PROPTEST_CASES` random values per model (e.g. 10000 for a long search),
/// within the search budget;
/// `SIMULATE_MODELS` (comma-separated names) searches only those, so a long
/// search can run one process per model.
#[test]
fn any_value_of_any_parameter_gives_a_result_or_a_named_error() {
    use proptest::test_runner::{Config, TestRunner};
    let cases = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(16);
    let only = std::env::var("SIMULATE_MODELS").ok();
    let chosen = |name: &str| {
        only.as_ref()
            .is_none_or(|o| o.split(',').any(|m| m.trim() == name))
    };
    for model in models().into_iter().filter(|m| chosen(m.name)) {
        let started = std::time::Instant::now();
        // make test draws the same cases every time (a run of the suite is
        // reproducible); a longer search (PROPTEST_CASES set) draws new ones
        let rng_seed = match std::env::var_os("PROPTEST_CASES") {
            Some(_) => proptest::test_runner::RngSeed::Random,
            None => proptest::test_runner::RngSeed::Fixed(20230601),
        };
        let mut runner = TestRunner::new(Config {
            cases,
            failure_persistence: None,
            rng_seed,
            ..Config::default()
        });
        let keys: Vec<String> = model.parameters.iter().map(|p| p.name.clone()).collect();
        runner
            .run(
                &(prop::sample::select(keys), any_value()),
                |(key, value)| {
                    answers_within(model.name, &key, &value, &SEARCH).map_err(TestCaseError::fail)
                },
            )
            .unwrap();
        println!(
            "{}: {cases} cases in {:.1} s",
            model.name,
            started.elapsed().as_secs_f64()
        );
    }
}

#[test]
fn a_run_beyond_the_budget_is_refused_with_what_it_would_need() {
    for (model, key, value) in [
        ("series-wing", "duration", "1e9"),
        ("linear-oscillator", "cycles", "100000000"),
        ("hybrid-hawkmoth", "dt", "1e-12"),
        // found by the random search: an allocation of 1.4e18 bytes (abort)
        ("series-wing", "samples_per_cycle", "100000000000"),
        ("parallel-wing", "samples_per_cycle", "8568522763968448520"),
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
        // found by the random search in CI: an allocation of 6e18 bytes
        (
            "nondim-wing",
            "measure_cycles",
            "6492793190250394632",
            "at most cycles",
        ),
        (
            "linear-oscillator",
            "measure_cycles",
            "1000000000",
            "at most cycles",
        ),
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
