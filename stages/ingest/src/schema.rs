//! What each experiment's analysis reads from every trial's metadata. A log
//! that lacks one of these keys (or holds a word where a number belongs) is
//! excluded at ingest, naming the key, instead of failing the experiment's
//! whole analysis later. Keys read only by some kinds of trial (a collision
//! trial's obstacle, a ramp's K_r schedule) are checked where they are read.

use crate::{IngestError, Trial};

/// A metadata value the analysis parses as a number, or reads as text.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Value {
    Number,
    Text,
}

use Value::{Number, Text};

/// What both Chapter 2 experiments read of every trial.
const CH2: [(&str, Value); 6] = [
    ("n_target", Number),
    ("spring", Text),
    ("inertia", Text),
    ("i_t", Number),
    ("f_hz", Number),
    ("rate_hz", Number),
];

/// The metadata every trial of `experiment` must carry.
pub fn required_metadata(experiment: &str) -> Vec<(&'static str, Value)> {
    let keys: &[(&str, Value)] = match experiment {
        "spring_characterization" => &[("spring", Text), ("k_nominal", Number), ("test", Text)],
        "ch1_sweep" => &[
            ("spring", Text),
            ("inertia", Text),
            ("k_s", Number),
            ("i_t", Number),
            ("phi0_deg", Number),
            ("f_hz", Number),
        ],
        // every Chapter 2 trial: its configuration, drive and sample rate
        "ch2_step" => {
            return [
                CH2.as_slice(),
                &[("periods_before", Number), ("periods_after", Number)],
            ]
            .concat();
        }
        "ch2_crossflow" => {
            return [CH2.as_slice(), &[("pump", Text), ("periods", Number)]].concat();
        }
        "moth_ergometer" => &[("csa_m2", Number), ("muscle_length_m", Number)],
        _ => &[],
    };
    keys.to_vec()
}

/// The first required key the trial lacks or cannot parse, as the error
/// that names file, trial and key.
pub fn check_metadata(trial: &Trial) -> Result<(), IngestError> {
    for (key, value) in required_metadata(&trial.experiment) {
        match value {
            Number => trial.param_f64(key).map(drop)?,
            Text => trial.param(key).map(drop)?,
        }
    }
    Ok(())
}
