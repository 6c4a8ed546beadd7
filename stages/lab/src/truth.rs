//! Known truth: what a twin knows about the trials it ran.
//!
//! Every analysis estimates something about the rig (a spring's stiffness, a
//! configuration's natural frequency, a muscle's stretch-activation delay).
//! A twin knows the true value, so it writes it beside its logs, never inside
//! them: ingest and every analysis read only the logs, and the `recovery`
//! stage alone compares the estimates with these values.
use serde::{Deserialize, Serialize};

/// One true value: a quantity of one trial, or of one configuration shared
/// by several trials (then `trial` names the configuration, e.g. `K2_I1`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Truth {
    /// What is known, named as the estimate that recovers it
    /// (`natural_frequency_hz`, `stiffness_n_m_per_rad`, ...).
    pub quantity: String,
    /// The trial id, or the id of the configuration the value belongs to.
    pub trial: String,
    pub value: f64,
}

impl Truth {
    pub fn new(quantity: &str, trial: impl Into<String>, value: f64) -> Self {
        Truth {
            quantity: quantity.to_string(),
            trial: trial.into(),
            value,
        }
    }
}

/// The truth of one experiment, as the lab writes it (`truth.json`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ExperimentTruth {
    pub experiment: String,
    /// Sorted by (quantity, trial).
    pub values: Vec<Truth>,
}

impl ExperimentTruth {
    pub fn new(experiment: &str, mut values: Vec<Truth>) -> Self {
        values.sort_by(|a, b| (&a.quantity, &a.trial).cmp(&(&b.quantity, &b.trial)));
        ExperimentTruth {
            experiment: experiment.to_string(),
            values,
        }
    }
}
