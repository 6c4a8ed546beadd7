//! Range rules for a stage's parameters ([`crate::stage::Stage::check`]).
//!
//! A rule refuses a value with the key, the value and what it must be, so a
//! bad `pipeline.toml` is reported where it is written (the engine adds the
//! file, line and section) before anything runs.

use std::fmt;

/// A refused parameter value.
#[derive(Debug, Clone, PartialEq)]
pub struct Refusal {
    /// The top-level key of the stage's section.
    pub key: String,
    /// The value as written and what is wrong with it.
    pub message: String,
}

impl Refusal {
    pub fn new(key: &str, message: impl Into<String>) -> Self {
        Refusal {
            key: key.to_string(),
            message: message.into(),
        }
    }
}

impl fmt::Display for Refusal {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.key.as_str() {
            "" => f.write_str(&self.message),
            key => write!(f, "`{key}` {}", self.message),
        }
    }
}

impl std::error::Error for Refusal {}

pub type Rule = Result<(), Refusal>;

/// The most points a stage may be asked to compute on one curve or grid:
/// a bound on memory, so a mistyped size is refused rather than attempted.
pub const MAX_POINTS: usize = 1_000_000;

fn rule(ok: bool, key: &str, message: impl FnOnce() -> String) -> Rule {
    if ok {
        Ok(())
    } else {
        Err(Refusal::new(key, message()))
    }
}

/// A positive, finite number.
pub fn positive(key: &str, v: f64) -> Rule {
    rule(v > 0.0 && v.is_finite(), key, || {
        format!("= {v}: must be a positive finite number")
    })
}

/// Zero or a positive finite number.
pub fn non_negative(key: &str, v: f64) -> Rule {
    rule(v >= 0.0 && v.is_finite(), key, || {
        format!("= {v}: must be zero or a positive finite number")
    })
}

/// A number in the closed range `lo ..= hi`.
pub fn between(key: &str, v: f64, lo: f64, hi: f64) -> Rule {
    rule((lo..=hi).contains(&v), key, || {
        format!("= {v}: must lie between {lo} and {hi}")
    })
}

/// A count of at least `min`.
pub fn at_least(key: &str, v: usize, min: usize) -> Rule {
    rule(v >= min, key, || format!("= {v}: must be at least {min}"))
}

/// A count of at most `max` (a bound on the work a stage may be asked for).
pub fn at_most(key: &str, v: usize, max: usize) -> Rule {
    rule(v <= max, key, || format!("= {v}: must be at most {max}"))
}

/// A part (`inner`) no longer than the whole (`outer`).
pub fn within(inner: (&str, f64), outer: (&str, f64)) -> Rule {
    rule(inner.1 <= outer.1, inner.0, || {
        format!("= {}: must not exceed `{}` = {}", inner.1, outer.0, outer.1)
    })
}

/// Two keys that bound a range: `lo` below `hi`.
pub fn below(lo: (&str, f64), hi: (&str, f64)) -> Rule {
    rule(lo.1 < hi.1, lo.0, || {
        format!("= {}: must be below `{}` = {}", lo.1, hi.0, hi.1)
    })
}

/// A fixed-step run: a positive duration and step, and no more steps than
/// `max` (the budget that keeps a mistyped step from running for hours).
pub fn step_budget(duration: (&str, f64), step: (&str, f64), max: f64) -> Rule {
    positive(duration.0, duration.1)?;
    positive(step.0, step.1)?;
    let steps = duration.1 / step.1;
    rule(steps <= max, step.0, || {
        format!(
            "= {}: gives {steps:.3e} steps over `{}` = {}; the limit is {max:.0e}",
            step.1, duration.0, duration.1
        )
    })
}

/// A Butterworth low-pass: an order from 1 to 10 and a positive cutoff.
pub fn butterworth(order: (&str, usize), cutoff: (&str, f64)) -> Rule {
    between(order.0, order.1 as f64, 1.0, 10.0)?;
    positive(cutoff.0, cutoff.1)
}

/// A range `(lo, hi)` of finite numbers with lo < hi.
pub fn increasing(key: &str, (lo, hi): (f64, f64)) -> Rule {
    rule(lo < hi && lo.is_finite() && hi.is_finite(), key, || {
        format!("= ({lo}, {hi}): must be a range from low to high")
    })
}

/// A range `(lo, hi)` of positive numbers with lo < hi (log-spaced axes).
pub fn positive_range(key: &str, range: (f64, f64)) -> Rule {
    increasing(key, range)?;
    positive(key, range.0)
}

/// A non-empty list of positive finite numbers.
pub fn all_positive(key: &str, values: &[f64]) -> Rule {
    rule(!values.is_empty(), key, || "= []: must not be empty".into())?;
    match values.iter().find(|v| !(**v > 0.0 && v.is_finite())) {
        Some(v) => Err(Refusal::new(
            key,
            format!("contains {v}: every value must be a positive finite number"),
        )),
        None => Ok(()),
    }
}

/// One of a fixed set of words.
pub fn one_of(key: &str, v: &str, words: &[&str]) -> Rule {
    rule(words.contains(&v), key, || {
        format!("= \"{v}\": must be one of {}", words.join(", "))
    })
}

/// A `[start, stop, step]` grid with a positive step and start ≤ stop.
pub fn grid(key: &str, [start, stop, step]: [f64; 3]) -> Rule {
    rule(step > 0.0 && step.is_finite() && start <= stop, key, || {
        format!(
            "= [{start}, {stop}, {step}]: must be [start, stop, step] with start ≤ stop and a positive step"
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_rule_refuses_naming_key_and_value_and_accepts_the_boundary() {
        let refused = [
            positive("x", 0.0),
            positive("x", f64::INFINITY),
            non_negative("x", -1.0),
            between("x", 1.5, 0.0, 1.0),
            at_least("x", 1, 2),
            at_most("x", 3, 2),
            within(("x", 2.0), ("y", 1.0)),
            below(("x", 1.0), ("y", 1.0)),
            increasing("x", (1.0, 1.0)),
            positive_range("x", (0.0, 1.0)),
            all_positive("x", &[]),
            all_positive("x", &[1.0, -2.0]),
            one_of("x", "rk5", &["rk4"]),
            grid("x", [0.0, 1.0, 0.0]),
            grid("x", [2.0, 1.0, 0.5]),
            step_budget(("y", 10.0), ("x", 1e-9), 1e6),
            step_budget(("y", 10.0), ("x", 0.0), 1e6),
        ];
        for r in refused {
            let e = r.unwrap_err();
            assert_eq!(e.key, "x");
            assert!(e.to_string().starts_with("`x` "), "{e}");
        }
        let accepted = [
            positive("x", 1e-300),
            non_negative("x", 0.0),
            between("x", 1.0, 0.0, 1.0),
            at_least("x", 2, 2),
            at_most("x", 2, 2),
            within(("x", 1.0), ("y", 1.0)),
            below(("x", 0.5), ("y", 1.0)),
            increasing("x", (-1.0, 1.0)),
            positive_range("x", (0.1, 1.0)),
            all_positive("x", &[1.0]),
            one_of("x", "rk4", &["rk4"]),
            grid("x", [1.0, 1.0, 0.5]),
            step_budget(("y", 10.0), ("x", 1e-5), 1e6),
        ];
        for r in accepted {
            r.unwrap();
        }
    }

    #[test]
    fn a_refusal_says_the_value_and_the_range() {
        let e = between("tail_fraction", 1.5, 0.0, 1.0).unwrap_err();
        assert_eq!(
            e.to_string(),
            "`tail_fraction` = 1.5: must lie between 0 and 1"
        );
        let e = within(("window_s", 40.0), ("duration_s", 30.0)).unwrap_err();
        assert_eq!(
            e.to_string(),
            "`window_s` = 40: must not exceed `duration_s` = 30"
        );
    }
}
