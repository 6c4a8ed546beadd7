//! The `--set key=value` machinery of [`super::simulate`]: the text of a
//! value read as JSON, applied to a model's default parameter structs
//! through a serde map round trip (so a bad key or type names its key), and
//! the range checks and run budget that refuse a value before anything runs.

use super::SimulateError;
use super::catalogue::{ASYNC, NONDIM, OSC, PARALLEL, SERIES};
use super::settings::adaptive_steps;
use serde::Serialize;
use serde::de::DeserializeOwned;
use serde_json::{Map, Value};
use std::fmt;

/// Split a `--set key=value` argument (the value may contain `=`).
pub fn parse_set(arg: &str) -> Result<(String, String), String> {
    match arg.split_once('=') {
        Some((k, v)) if !k.trim().is_empty() => Ok((k.trim().to_string(), v.trim().to_string())),
        _ => Err(format!("expected key=value, got `{arg}`")),
    }
}

/// The parts of a model's parameter set (each a flat struct); their keys are
/// disjoint and together form the model's flat parameter map.
pub(super) trait Part: Serialize + DeserializeOwned {}
impl<T: Serialize + DeserializeOwned> Part for T {}

pub(super) fn to_map<T: Serialize>(v: &T) -> Map<String, Value> {
    match serde_json::to_value(v) {
        Ok(Value::Object(m)) => m,
        other => panic!("parameter struct does not serialise to a map: {other:?}"),
    }
}

/// `--set` text as JSON: bool, integer, float, else string.
pub(super) fn parse_value(text: &str) -> Result<Value, String> {
    let t = text.trim();
    match t {
        "true" => return Ok(Value::Bool(true)),
        "false" => return Ok(Value::Bool(false)),
        _ => {}
    }
    if let Ok(i) = t.parse::<i64>() {
        return Ok(Value::from(i));
    }
    if let Ok(x) = t.parse::<f64>() {
        return serde_json::Number::from_f64(x)
            .map(Value::Number)
            .ok_or_else(|| "not a finite number".to_string());
    }
    Ok(Value::String(t.to_string()))
}

/// Apply `sets` to the defaults of two parts `a` and `b`, returning the new
/// parts and the effective flat parameter map.
pub(super) fn configure<A: Part, B: Part>(
    model: &str,
    a: &A,
    b: &B,
    sets: &[(String, String)],
) -> Result<(A, B, Value), SimulateError> {
    let (ma, mb) = (to_map(a), to_map(b));
    debug_assert!(ma.keys().all(|k| !mb.contains_key(k)));
    let valid: Vec<String> = ma.keys().chain(mb.keys()).cloned().collect();
    let rebuild = |ma: Map<String, Value>, mb: Map<String, Value>| -> Result<(A, B), String> {
        let a = serde_json::from_value(Value::Object(ma)).map_err(|e| e.to_string())?;
        let b = serde_json::from_value(Value::Object(mb)).map_err(|e| e.to_string())?;
        Ok((a, b))
    };
    let (mut ca, mut cb) = (ma.clone(), mb.clone());
    for (key, text) in sets {
        let bad = |reason: String| SimulateError::BadValue {
            model: model.into(),
            key: key.clone(),
            value: text.clone(),
            reason,
        };
        let value = parse_value(text).map_err(bad)?;
        let (which, single) = if ma.contains_key(key) {
            (&mut ca, (ma.clone(), mb.clone(), true))
        } else if mb.contains_key(key) {
            (&mut cb, (ma.clone(), mb.clone(), false))
        } else {
            return Err(SimulateError::UnknownParameter {
                model: model.into(),
                key: key.clone(),
                valid: valid.clone(),
            });
        };
        // The value alone on the defaults: a type error names this key.
        let (mut sa, mut sb, in_a) = single;
        if in_a {
            sa.insert(key.clone(), value.clone());
        } else {
            sb.insert(key.clone(), value.clone());
        }
        rebuild(sa, sb).map_err(bad)?;
        which.insert(key.clone(), value);
    }
    let (a, b) = rebuild(ca, cb).map_err(|reason| SimulateError::Failed {
        model: model.into(),
        reason,
    })?;
    let mut eff = to_map(&a);
    eff.extend(to_map(&b));
    Ok((a, b, Value::Object(eff)))
}

pub(super) fn invalid(model: &str, key: &str, value: f64, reason: &str) -> SimulateError {
    SimulateError::BadValue {
        model: model.into(),
        key: key.into(),
        value: value.to_string(),
        reason: reason.into(),
    }
}

/// Refuse non-positive (or non-finite) values of the named keys.
pub(super) fn require_positive(
    model: &str,
    params: &Value,
    keys: &[&str],
) -> Result<(), SimulateError> {
    for k in keys {
        if let Some(v) = params.get(*k).and_then(Value::as_f64)
            && !(v > 0.0 && v.is_finite())
        {
            return Err(invalid(model, k, v, "must be positive"));
        }
    }
    Ok(())
}

/// Refuse a count below `min` (a fit needs samples to fit).
pub(super) fn require_at_least(
    model: &str,
    params: &Value,
    key: &str,
    min: f64,
) -> Result<(), SimulateError> {
    match params.get(key).and_then(Value::as_f64) {
        Some(v) if !(v >= min) => Err(invalid(model, key, v, &format!("must be at least {min}"))),
        _ => Ok(()),
    }
}

/// Refuse a part longer than its whole (an analysed window beyond the run),
/// rather than clamping it silently.
pub(super) fn require_within(
    model: &str,
    params: &Value,
    part: &str,
    whole: &str,
) -> Result<(), SimulateError> {
    let get = |k: &str| params.get(k).and_then(Value::as_f64);
    match (get(part), get(whole)) {
        (Some(p), Some(w)) if !(p > 0.0 && p <= w) => Err(invalid(
            model,
            part,
            p,
            &format!("must be positive and at most {whole} = {w}"),
        )),
        _ => Ok(()),
    }
}

/// The most drive cycles (or natural periods) one `simulate` may run, and the
/// most fixed steps of a hybrid model: a request beyond them is refused with
/// the number it would need, instead of running for hours.
pub const MAX_CYCLES: f64 = 100_000.0;
pub const MAX_STEPS: f64 = 20_000_000.0;

/// What one run may cost: drive cycles (or natural periods) and samples
/// (or fixed steps).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Budget {
    pub cycles: f64,
    pub steps: f64,
}

impl Budget {
    /// The command line's budget: [`MAX_CYCLES`] and [`MAX_STEPS`].
    pub const DEFAULT: Budget = Budget {
        cycles: MAX_CYCLES,
        steps: MAX_STEPS,
    };
    /// The adaptive steps a run may take: the budget's steps, at most the
    /// integrator's own limit.
    pub(super) fn adaptive_steps(&self) -> usize {
        (self.steps.min(adaptive_steps() as f64)) as usize
    }
}

/// Refuses a run whose length (in cycles, or fixed steps) exceeds the budget,
/// and an analysis window sampled more finely than the budget allows.
pub(super) fn require_budget(
    model: &str,
    params: &Value,
    budget: &Budget,
) -> Result<(), SimulateError> {
    let (max_cycles, max_steps) = (budget.cycles, budget.steps);
    let get = |k: &str| params.get(k).and_then(Value::as_f64);
    if let Some(spc) = get("samples_per_cycle") {
        // the analysed cycles, each sampled `samples_per_cycle` times
        let cycles = match (get("window"), get("frequency"), get("measure_cycles")) {
            (Some(w), Some(f), _) => w * f,
            (_, _, Some(m)) => m,
            _ => get("cycles").unwrap_or(1.0),
        };
        let need = cycles.max(1.0) * spc;
        if need > max_steps {
            return Err(invalid(
                model,
                "samples_per_cycle",
                spc,
                &format!("would need {need:.3e} samples; the limit is {max_steps:.0e}"),
            ));
        }
    }
    let (key, need, limit, unit) = match model {
        SERIES | PARALLEL => match (get("duration"), get("frequency")) {
            (Some(d), Some(f)) => ("duration", d * f, max_cycles, "drive cycles"),
            _ => return Ok(()),
        },
        NONDIM | OSC => (
            "cycles",
            get("cycles").unwrap_or(0.0),
            max_cycles,
            "drive cycles",
        ),
        ASYNC => match get("samples_per_period") {
            // the run's length in samples is what costs
            Some(spp) => (
                "periods",
                get("periods").unwrap_or(0.0) * spp,
                max_steps,
                "samples",
            ),
            None => (
                "periods",
                get("periods").unwrap_or(0.0),
                max_cycles,
                "natural periods",
            ),
        },
        _ => match (get("duration"), get("dt")) {
            (Some(d), Some(dt)) => ("duration", d / dt, max_steps, "steps of dt"),
            _ => return Ok(()),
        },
    };
    if unit == "steps of dt" && !(need >= 2.0) {
        return Err(invalid(
            model,
            "dt",
            get("dt").unwrap_or(f64::NAN),
            &format!("gives {need:.3e} steps over the duration; at least 2 are needed"),
        ));
    }
    if need > limit {
        return Err(invalid(
            model,
            key,
            get(key).unwrap_or(f64::NAN),
            &format!("would need {need:.3e} {unit}; the limit is {limit:.0e}"),
        ));
    }
    Ok(())
}

pub(super) fn failed(model: &str, e: impl fmt::Display) -> SimulateError {
    SimulateError::Failed {
        model: model.into(),
        reason: e.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_parse_by_shape() {
        assert_eq!(parse_value("true").unwrap(), Value::Bool(true));
        assert_eq!(parse_value("60").unwrap(), Value::from(60));
        assert_eq!(parse_value("1e-3").unwrap(), Value::from(1e-3));
        assert_eq!(parse_value("Parallel").unwrap(), Value::from("Parallel"));
        assert!(parse_value("inf").is_err());
        assert_eq!(parse_set(" q = 5").unwrap(), ("q".into(), "5".into()));
        assert_eq!(parse_set("a=b=c").unwrap(), ("a".into(), "b=c".into()));
        assert!(parse_set("q").is_err() && parse_set("=5").is_err());
    }
}
