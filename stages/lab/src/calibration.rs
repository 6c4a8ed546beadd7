//! Calibration in the open: fitting a twin's unknowns to thesis observations.
//!
//! A twin parameter that neither the thesis nor a cited source fixes (a wake
//! time constant, a cross-bridge rate) may be fitted, but only as declared
//! code. The protocol's `[calibration]` table names
//!
//! * `procedure`: one paragraph saying what is fitted to what, and why;
//! * `parameters`: the `[twin]` keys fitted, each with bounds (their `[twin]`
//!   values are the starting point);
//! * `targets`: the thesis observations, each with its section (`where`) and,
//!   when the scorecard reports it, the headline id.
//!
//! [`calibrate`] then minimises the squared relative misfit of the twin's own
//! noise-free observables ([`crate::twins::observe`]) to the targets: Brent's
//! method for one parameter, Nelder–Mead in the bounds-normalised box for
//! more (argmin). It is deterministic, cached as the `calibrate_<experiment>`
//! stage, and printed in the report; the lab runs the calibrated protocol.
//! Targets are chosen so that most rows stay predictions: a headline that a
//! calibration targets is scored `calibrated`, never `predicted`.
use std::collections::BTreeMap;

use argmin::core::{CostFunction, Error as ArgminError, Executor, State};
use argmin::solver::brent::BrentOpt;
use argmin::solver::neldermead::NelderMead;
use serde::{Deserialize, Serialize};

use crate::protocol::{Protocol, ProtocolError};

/// `[calibration]` of a protocol.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CalibrationSpec {
    pub procedure: String,
    pub parameters: Vec<FreeParameter>,
    pub targets: Vec<Target>,
    /// Largest number of twin evaluations (default 200).
    #[serde(default)]
    pub max_evaluations: Option<usize>,
}

/// A fitted `[twin]` key and its bounds.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FreeParameter {
    pub name: String,
    pub lower: f64,
    pub upper: f64,
    /// Search on a log scale (both bounds > 0).
    #[serde(default)]
    pub log: bool,
}

/// A thesis observation the twin is fitted to.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Target {
    /// The twin observable ([`crate::twins::observe`] knows its name).
    pub quantity: String,
    /// The thesis's value.
    pub value: f64,
    /// Where the thesis reports it.
    #[serde(rename = "where")]
    pub place: String,
    /// The scorecard headline this target is (scored `calibrated`).
    #[serde(default)]
    pub headline: Option<String>,
}

/// What a calibration found (the `calibrate_<experiment>` stage's output).
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
pub struct Calibrated {
    pub experiment: String,
    pub procedure: String,
    /// Fitted values of the free parameters.
    pub parameters: BTreeMap<String, f64>,
    pub targets: Vec<TargetFit>,
    pub evaluations: usize,
}

/// One target after the fit.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
pub struct TargetFit {
    pub quantity: String,
    #[serde(rename = "where")]
    pub place: String,
    pub thesis: f64,
    pub twin: f64,
}

impl CalibrationSpec {
    /// Checks bounds, starting points and that every parameter is a twin key.
    pub fn validate(&self, p: &Protocol) -> Result<(), ProtocolError> {
        let err = |key: String, detail: String| ProtocolError {
            file: p.file.clone(),
            key,
            detail,
        };
        if self.parameters.is_empty() || self.targets.is_empty() {
            return Err(err(
                "calibration".into(),
                "give at least one parameter and one target".into(),
            ));
        }
        for f in &self.parameters {
            let key = format!("calibration.parameters.{}", f.name);
            let start = p.param(&f.name).map_err(|_| {
                err(
                    key.clone(),
                    format!("`{}` is not a [twin] parameter", f.name),
                )
            })?;
            if !(f.lower < f.upper) || (f.log && f.lower <= 0.0) {
                return Err(err(key, format!("bad bounds [{}, {}]", f.lower, f.upper)));
            }
            if !(f.lower..=f.upper).contains(&start) {
                return Err(err(
                    key,
                    format!("start {start} outside [{}, {}]", f.lower, f.upper),
                ));
            }
        }
        for t in &self.targets {
            if !t.value.is_finite() || t.value == 0.0 {
                return Err(err(
                    format!("calibration.targets.{}", t.quantity),
                    "a target needs a finite, non-zero value (the misfit is relative)".into(),
                ));
            }
        }
        Ok(())
    }
}

impl FreeParameter {
    fn to_unit(&self, x: f64) -> f64 {
        if self.log {
            (x.ln() - self.lower.ln()) / (self.upper.ln() - self.lower.ln())
        } else {
            (x - self.lower) / (self.upper - self.lower)
        }
    }
    fn from_unit(&self, u: f64) -> f64 {
        let u = u.clamp(0.0, 1.0);
        if self.log {
            (self.lower.ln() + u * (self.upper.ln() - self.lower.ln())).exp()
        } else {
            self.lower + u * (self.upper - self.lower)
        }
    }
}

/// The protocol with the calibrated values in its `[twin]` table.
pub fn apply(p: &Protocol, c: &Calibrated) -> Result<Protocol, ProtocolError> {
    let mut out = p.clone();
    for (name, value) in &c.parameters {
        let param = out.twin.get_mut(name).ok_or_else(|| ProtocolError {
            file: p.file.clone(),
            key: format!("twin.{name}"),
            detail: "the calibration fitted a parameter the protocol does not have".into(),
        })?;
        param.value = *value;
    }
    Ok(out)
}

/// Fits the protocol's free parameters to its targets with the twin's own
/// observables; `None` without a `[calibration]` table.
pub fn calibrate(p: &Protocol) -> Result<Option<Calibrated>, ProtocolError> {
    calibrate_with(p, &crate::twins::observe)
}

/// What the twin shows for an observable, given a protocol's `[twin]` values.
pub type Observe = dyn Fn(&Protocol, &str) -> Result<f64, ProtocolError>;

/// [`calibrate`] with the observables given.
pub fn calibrate_with(
    p: &Protocol,
    observe: &Observe,
) -> Result<Option<Calibrated>, ProtocolError> {
    let Some(spec) = &p.calibration else {
        return Ok(None);
    };
    spec.validate(p)?;
    let evaluations = std::cell::Cell::new(0usize);
    let first_error = std::cell::RefCell::new(None::<ProtocolError>);
    let at = |u: &[f64]| -> Protocol {
        let mut q = p.clone();
        for (f, ui) in spec.parameters.iter().zip(u) {
            q.twin.get_mut(&f.name).expect("validated").value = f.from_unit(*ui);
        }
        q
    };
    let observe_all = |q: &Protocol| -> Result<Vec<f64>, ProtocolError> {
        spec.targets
            .iter()
            .map(|t| observe(q, &t.quantity))
            .collect()
    };
    let cost = |u: &[f64]| -> f64 {
        evaluations.set(evaluations.get() + 1);
        match observe_all(&at(u)) {
            Ok(obs) => spec
                .targets
                .iter()
                .zip(obs)
                .map(|(t, o)| {
                    let r = (o - t.value) / t.value;
                    if r.is_finite() { r * r } else { 1e6 }
                })
                .sum(),
            Err(e) => {
                first_error.borrow_mut().get_or_insert(e);
                f64::INFINITY
            }
        }
    };
    let start: Vec<f64> = spec
        .parameters
        .iter()
        .map(|f| f.to_unit(p.param(&f.name).expect("validated")))
        .collect();
    let max = spec.max_evaluations.unwrap_or(200) as u64;
    let solver_err = |e: ArgminError| ProtocolError {
        file: p.file.clone(),
        key: "calibration".into(),
        detail: format!("optimiser: {e}"),
    };
    let best: Vec<f64> = if start.len() == 1 {
        let res = Executor::new(
            Cost1(&cost),
            BrentOpt::new(0.0, 1.0).set_tolerance(1e-6, 1e-9),
        )
        .configure(|s| s.max_iters(max))
        .run()
        .map_err(solver_err)?;
        vec![*res.state().get_best_param().unwrap_or(&start[0])]
    } else {
        let mut simplex = vec![start.clone()];
        for i in 0..start.len() {
            let mut v = start.clone();
            v[i] += if v[i] + 0.1 > 1.0 { -0.1 } else { 0.1 };
            simplex.push(v);
        }
        let solver = NelderMead::new(simplex)
            .with_sd_tolerance(1e-8)
            .map_err(solver_err)?;
        let res = Executor::new(CostN(&cost), solver)
            .configure(|s| s.max_iters(max))
            .run()
            .map_err(solver_err)?;
        res.state().get_best_param().cloned().unwrap_or(start)
    };
    if let Some(e) = first_error.into_inner() {
        return Err(e);
    }
    let fitted = at(&best);
    let obs = observe_all(&fitted)?;
    Ok(Some(Calibrated {
        experiment: p.experiment.id.clone(),
        procedure: spec.procedure.clone(),
        parameters: spec
            .parameters
            .iter()
            .map(|f| (f.name.clone(), fitted.twin[&f.name].value))
            .collect(),
        targets: spec
            .targets
            .iter()
            .zip(obs)
            .map(|(t, o)| TargetFit {
                quantity: t.quantity.clone(),
                place: t.place.clone(),
                thesis: t.value,
                twin: o,
            })
            .collect(),
        evaluations: evaluations.get(),
    }))
}

struct Cost1<'f, F: Fn(&[f64]) -> f64>(&'f F);
impl<F: Fn(&[f64]) -> f64> CostFunction for Cost1<'_, F> {
    type Param = f64;
    type Output = f64;
    fn cost(&self, u: &f64) -> Result<f64, ArgminError> {
        Ok((self.0)(&[*u]))
    }
}

struct CostN<'f, F: Fn(&[f64]) -> f64>(&'f F);
impl<F: Fn(&[f64]) -> f64> CostFunction for CostN<'_, F> {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, u: &Vec<f64>) -> Result<f64, ArgminError> {
        Ok((self.0)(u))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn protocol(calibration: &str) -> Protocol {
        let dir = tempfile::tempdir().unwrap();
        let text = std::fs::read_to_string(
            std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("../../data/protocols/ch1_sweep.toml"),
        )
        .unwrap();
        let f = dir.path().join("ch1_sweep.toml");
        std::fs::write(&f, format!("{text}\n[calibration]\n{calibration}")).unwrap();
        crate::load_protocol(&f, crate::Profile::Quick).unwrap()
    }

    /// Closed-form observables of two twin parameters.
    fn observe(p: &Protocol, q: &str) -> Result<f64, ProtocolError> {
        let (a, b) = (p.param("wake_lag")?, p.param("wake_fraction")?);
        match q {
            "lag_ms" => Ok(1e3 * a),
            "mix" => Ok(a * 100.0 + b),
            "ratio" => Ok(b / a),
            _ => Err(ProtocolError {
                file: p.file.clone(),
                key: "calibration.targets".into(),
                detail: format!("no observable `{q}`"),
            }),
        }
    }

    #[test]
    fn one_parameter_hits_its_target_and_is_applied() {
        let p = protocol(
            "procedure = \"lag to 35 ms\"\nparameters = [{ name = \"wake_lag\", lower = 0.001, upper = 0.1 }]\n\
             targets = [{ quantity = \"lag_ms\", value = 35.0, where = \"§x\" }]\n",
        );
        let c = calibrate_with(&p, &observe).unwrap().unwrap();
        assert!((c.parameters["wake_lag"] - 0.035).abs() < 1e-6, "{c:?}");
        assert!((c.targets[0].twin - 35.0).abs() < 1e-3);
        let q = apply(&p, &c).unwrap();
        assert_eq!(q.param("wake_lag").unwrap(), c.parameters["wake_lag"]);
        // deterministic
        assert_eq!(calibrate_with(&p, &observe).unwrap().unwrap(), c);
    }

    #[test]
    fn two_parameters_on_two_targets_and_a_log_scale() {
        let p = protocol(
            "procedure = \"two\"\nparameters = [{ name = \"wake_lag\", lower = 0.001, upper = 0.1, log = true }, \
             { name = \"wake_fraction\", lower = 0.0, upper = 1.0 }]\n\
             targets = [{ quantity = \"mix\", value = 4.0, where = \"§x\" }, { quantity = \"ratio\", value = 20.0, where = \"§y\" }]\n\
             max_evaluations = 400\n",
        );
        // a + b/100 = 0.04 and b = 20 a: a = 0.03333, b = 0.6667
        let c = calibrate_with(&p, &observe).unwrap().unwrap();
        assert!(
            (c.parameters["wake_lag"] - 1.0 / 30.0).abs() < 1e-3,
            "{c:?}"
        );
        assert!(
            (c.parameters["wake_fraction"] - 2.0 / 3.0).abs() < 2e-2,
            "{c:?}"
        );
    }

    #[test]
    fn an_unknown_observable_is_an_error_naming_it() {
        let p = protocol(
            "procedure = \"x\"\nparameters = [{ name = \"wake_lag\", lower = 0.001, upper = 0.1 }]\n\
             targets = [{ quantity = \"nonesuch\", value = 1.0, where = \"§x\" }]\n",
        );
        let e = calibrate_with(&p, &observe).unwrap_err();
        assert!(e.to_string().contains("nonesuch"), "{e}");
        let e = calibrate(&p).unwrap_err();
        assert!(
            e.to_string()
                .contains("no calibration observable `nonesuch`"),
            "{e}"
        );
    }
}
