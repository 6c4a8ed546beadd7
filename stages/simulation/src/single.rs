//! One simulation of any model of the crate outside the report, for
//! `springwing simulate MODEL --set key=value ... [--json] [--trajectory FILE]`.
//!
//! Each model has a flat set of named parameters whose defaults are the
//! thesis's values (or the crate's documented example values where the text
//! gives none). `--set` values are applied through serde: the default
//! parameter structs are serialised to a JSON map, each value is parsed as a
//! bool, a number or else a string and put under its key, and the map is
//! deserialised back (`deny_unknown_fields` where the struct is ours). An
//! unknown key is refused with the list of valid keys, an unparsable value
//! names its key and value.
//!
//! Models ([`models`]):
//! * `series-wing`, `parallel-wing`: the dimensional Ch1 spring-wings
//!   ([`SeriesWing`], [`ParallelWing`]) run for `duration` s, the last
//!   `window` s analysed by [`crate::spring_wing::steady_state`].
//! * `nondim-wing`: [`crate::spring_wing::NondimWing`] (Eq 1.8/1.11); with `unit_amplitude` the
//!   drive is iterated so that the steady amplitude of q is 1
//!   ([`crate::spring_wing::solve_unit_amplitude`]) and `n` is the Weis-Fogh number of the motion.
//! * `linear-oscillator`: [`crate::oscillator::LinearOscillator`] (Eq 2.7/2.20), closed forms in
//!   the details.
//! * `async-wing`: the Ch3 asynchronous spring-wing (Eq 3.25, Table 3.1
//!   bumblebee, [`crate::async_wing::simulate_limit_cycle`]).
//! * `hybrid-hawkmoth`, `hybrid-roboflapper`, `hybrid-robobee`: the Ch4
//!   synchronous/asynchronous model ([`crate::synch_asynch::simulate`]) with
//!   the mechanics of Tables D.1–D.3.
//!
//! Summary conventions: `amplitude` is zero-to-peak in the model's angle unit
//! (rad; q for `nondim-wing`, x for `linear-oscillator`), `phase` is ψ of
//! θ = θ_o sin(ωt + ψ) against the drive sin ωt (driven models only),
//! `kinematic_gain` is θ_o/φ0 (Eq 1.15; series drive only, and for the linear
//! oscillator the dynamic amplification R ω_n²/F_m), `power` is the
//! cycle-averaged actuator (or muscle) power in model units (W for the
//! dimensional and Ch4 models). Fields that do not apply are `None`.
//! `details` holds the model's full steady-state summary.
//!
//! Here: the public types and the dispatch by model name. The model table is
//! in `catalogue`, the `--set` parsing, range checks and budget in
//! `parameters`, the run settings in `settings`, each family's run in `runs`.

mod catalogue;
mod parameters;
mod runs;
mod settings;

pub use catalogue::{model_names, models};
pub use parameters::{Budget, MAX_CYCLES, MAX_STEPS, parse_set};

use crate::spring_wing::{ParallelWing, SeriesWing};
use catalogue::{ASYNC, NAMES, NONDIM, OSC, PARALLEL, SERIES};
use serde::Serialize;
use serde_json::Value;
use std::fmt;

/// One parameter of a model.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParameterInfo {
    /// Key for `--set key=value`.
    pub name: String,
    /// Default value (the thesis's, or the documented example value).
    pub default: Value,
    pub unit: &'static str,
    pub doc: &'static str,
}

/// A model that [`simulate`] can run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModelInfo {
    pub name: &'static str,
    pub description: &'static str,
    pub parameters: Vec<ParameterInfo>,
}

/// Steady-state headline numbers of one run (see the module doc for units).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Zero-to-peak amplitude of the main coordinate.
    pub amplitude: f64,
    /// Frequency of the steady motion (Hz; cycles per unit τ for
    /// `nondim-wing`): the drive frequency for driven models, the emergent
    /// one for self-excited ones (`None` if no oscillation).
    pub frequency_hz: Option<f64>,
    /// Phase ψ of the first harmonic against the drive (rad).
    pub phase: Option<f64>,
    pub kinematic_gain: Option<f64>,
    /// Cycle-averaged actuator / muscle power.
    pub power: Option<f64>,
    /// Dynamic efficiency η (Eq 1.21) of the spring-wings.
    pub efficiency: Option<f64>,
    /// Weis-Fogh number of the motion (Eq 1.6) of the spring-wings.
    pub weis_fogh: Option<f64>,
    /// Whether the run reached a steady (converged) state without failure.
    pub ok: bool,
    /// The model's own steady-state summary.
    pub details: Value,
}

/// Sampled time series, as named columns of equal length (first `t`).
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct Trajectory {
    pub columns: Vec<(String, Vec<f64>)>,
}

impl Trajectory {
    /// Rows in each column.
    pub fn len(&self) -> usize {
        self.columns.first().map_or(0, |c| c.1.len())
    }
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Column by name.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.columns
            .iter()
            .find(|c| c.0 == name)
            .map(|c| c.1.as_slice())
    }
}

/// Result of [`simulate`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SingleRun {
    pub model: String,
    /// Every parameter as used (defaults with the `--set` values applied).
    pub parameters: Value,
    pub summary: Summary,
    pub trajectory: Option<Trajectory>,
}

/// Why [`simulate`] refused or failed.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "error", rename_all = "snake_case")]
pub enum SimulateError {
    UnknownModel {
        model: String,
        models: Vec<String>,
    },
    UnknownParameter {
        model: String,
        key: String,
        valid: Vec<String>,
    },
    BadValue {
        model: String,
        key: String,
        value: String,
        reason: String,
    },
    Failed {
        model: String,
        reason: String,
    },
}

impl fmt::Display for SimulateError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SimulateError::UnknownModel { model, models } => {
                write!(f, "unknown model `{model}`; models: {}", models.join(", "))
            }
            SimulateError::UnknownParameter { model, key, valid } => write!(
                f,
                "model `{model}` has no parameter `{key}`; parameters: {}",
                valid.join(", ")
            ),
            SimulateError::BadValue {
                model,
                key,
                value,
                reason,
            } => write!(f, "{model}: bad value `{value}` for `{key}`: {reason}"),
            SimulateError::Failed { model, reason } => {
                write!(f, "{model}: simulation failed: {reason}")
            }
        }
    }
}

impl std::error::Error for SimulateError {}

/// Run one simulation of `model` with its default parameters changed by
/// `sets` (key, value text), keeping the time series if `want_trajectory`.
pub fn simulate(
    model: &str,
    sets: &[(String, String)],
    want_trajectory: bool,
) -> Result<SingleRun, SimulateError> {
    simulate_within(model, sets, want_trajectory, &Budget::DEFAULT)
}

/// [`simulate`] within another budget (a random search of the parameters
/// uses a small one, so it explores values rather than run time).
pub fn simulate_within(
    model: &str,
    sets: &[(String, String)],
    want_trajectory: bool,
    budget: &Budget,
) -> Result<SingleRun, SimulateError> {
    let name = model.trim().to_ascii_lowercase().replace('_', "-");
    let Some(&name) = NAMES.iter().find(|n| **n == name) else {
        return Err(SimulateError::UnknownModel {
            model: model.into(),
            models: NAMES.iter().map(|s| s.to_string()).collect(),
        });
    };
    let (parameters, summary, trajectory) = match name {
        SERIES => runs::dimensional::<SeriesWing>(name, sets, budget, true, want_trajectory)?,
        PARALLEL => runs::dimensional::<ParallelWing>(name, sets, budget, false, want_trajectory)?,
        NONDIM => runs::nondim(name, sets, budget, want_trajectory)?,
        OSC => runs::oscillator(name, sets, budget, want_trajectory)?,
        ASYNC => runs::async_wing(name, sets, budget, want_trajectory)?,
        _ => runs::hybrid(name, sets, budget, want_trajectory)?,
    };
    Ok(SingleRun {
        model: name.to_string(),
        parameters,
        summary,
        trajectory,
    })
}
