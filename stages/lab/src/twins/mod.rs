//! Twin kinds: their typed designs ([`design`]), trial plans ([`plan`]),
//! runs ([`run`], logging their channels with [`logging`]) and what each
//! knows of a protocol beyond one trial ([`protocol_truth`]). One module per
//! rig holds its physics.
use serde::Deserialize;

use crate::protocol::{Protocol, ProtocolError};

pub mod ch2;
pub mod combined;
pub mod design;
pub mod ergometer;
mod logging;
mod plan;
mod protocol_truth;
pub mod robobee;
mod run;
pub mod series;
pub mod spring_tester;
pub mod torque;
pub mod torque_truth;
pub mod water;

pub use design::*;
pub(crate) use plan::plan;
pub(crate) use protocol_truth::{derived, summarise, truth};
pub(crate) use run::run;

#[derive(Debug, Clone)]
pub(crate) enum Job {
    Bee(robobee::BeeRun),
    Ergometer(ergometer::ErgoDesign),
    Torque(torque::Run),
    Series(SeriesRun),
    SpringStatic {
        k_s: f64,
        angles: Vec<f64>,
        hold: f64,
        ramp: f64,
    },
    SpringCyclic {
        k_s: f64,
        amp: f64,
        f: f64,
        cycles: f64,
        warmup: f64,
    },
}

/// One run of the series-elastic rig.
#[derive(Debug, Clone)]
pub(crate) struct SeriesRun {
    pub k_s: f64,
    pub i_t: f64,
    pub drive: series::Drive,
    pub duration: f64,
    pub rate: f64,
    /// Target wing amplitude (rad) and the calibration program that finds
    /// the drive amplitude for it.
    pub calibrate: Option<(f64, Calibration)>,
    /// Account the steady state from this time on (s) and write it as
    /// the trial's truth (the Ch1 sweep).
    pub truth_from: Option<f64>,
}

fn err(p: &Protocol, key: &str, detail: impl Into<String>) -> ProtocolError {
    ProtocolError {
        file: p.file.clone(),
        key: key.to_string(),
        detail: detail.into(),
    }
}

fn lookup(p: &Protocol, list: &[Named], name: &str, key: &str) -> Result<f64, ProtocolError> {
    list.iter()
        .find(|n| n.name == name)
        .map(|n| n.value)
        .ok_or_else(|| err(p, key, format!("`{name}` is not listed")))
}

/// The names of the springs a design mounts (every series design lists them).
fn design_springs(p: &Protocol) -> Result<Vec<String>, ProtocolError> {
    #[derive(Deserialize)]
    struct Springs {
        springs: Vec<Named>,
    }
    let d: Springs = p.design()?;
    Ok(d.springs.into_iter().map(|s| s.name).collect())
}

pub(crate) fn validate(p: &Protocol) -> Result<(), ProtocolError> {
    match p.experiment.kind.as_str() {
        "ch1_sweep" | "ch2_step" | "ch2_crossflow" => {
            spring_tester::expect_params_with_springs(p, series::PARAMS, &design_springs(p)?)?
        }
        "spring_tester" => {
            let d: SpringDesign = p.design()?;
            let names: Vec<String> = d.springs.iter().map(|s| s.name.clone()).collect();
            spring_tester::expect_params_with_springs(p, spring_tester::PARAMS, &names)?
        }
        "ergometer" => p.expect_params(ergometer::PARAMS)?,
        "robobee_dsa" => p.expect_params(robobee::PARAMS)?,
        "robobee_transitions" => {
            p.expect_params(&[robobee::PARAMS, robobee::TRANSITION_SETTINGS].concat())?
        }
        "ch3_async" => p.expect_params(torque::PARAMS)?,
        "ch4_grid" => p.expect_params(&[torque::PARAMS, torque::CH4_GRID_SETTINGS].concat())?,
        "ch4_transitions" | "ch4_entrainment" => {
            p.expect_params(&[torque::PARAMS, torque::CH4_SETTINGS].concat())?
        }
        k => {
            return Err(err(
                p,
                "experiment.kind",
                format!(
                    "unknown twin kind `{k}` (known: {})",
                    crate::KINDS.join(", ")
                ),
            ));
        }
    }
    let trials = plan(p)?;
    let mut seen = std::collections::HashSet::new();
    for t in &trials {
        if !seen.insert(t.id.clone()) {
            return Err(err(p, "design", format!("duplicate trial id `{}`", t.id)));
        }
    }
    if trials.is_empty() {
        return Err(err(p, "design", "the design has no trials"));
    }
    Ok(())
}

/// A twin's noise-free observable, for calibration (see
/// [`crate::calibration`]): what the rig would show for `quantity` with the
/// protocol's current `[twin]` values.
pub fn observe(p: &Protocol, quantity: &str) -> Result<f64, ProtocolError> {
    match p.experiment.kind.as_str() {
        "ch2_crossflow" => ch2::flow_observe(p, quantity),
        "ch2_step" => ch2::step_observe(p, quantity),
        "ch4_grid" => {
            let d: Ch4GridDesign = p.design()?;
            torque::observe_grid(
                p,
                &d.rig,
                &d.rig.gains(p)?,
                d.duration_s,
                d.f_s_hz,
                quantity,
            )
        }
        "ch4_transitions" => {
            let d: Ch4TransDesign = p.design()?;
            torque::observe_ch4(p, &d.rig, &d.rig.gains(p)?, d.f_a_hz, quantity)
        }
        "ch4_entrainment" => {
            let d: Ch4EntrainDesign = p.design()?;
            torque::observe_ch4(p, &d.rig, &d.rig.gains(p)?, d.f_a_hz, quantity)
        }
        "robobee_transitions" => {
            let d: BeeTransDesign = p.design()?;
            robobee::observe_transitions(
                p,
                (d.t0(), d.r4_ratio),
                d.v_max,
                d.theta0_deg.to_radians(),
                quantity,
            )
        }
        "spring_tester" => spring_tester::observe(p, quantity)?.ok_or_else(|| {
            err(
                p,
                "calibration.targets",
                format!("the spring tester has no calibration observable `{quantity}`"),
            )
        }),
        "ergometer" => ergometer::observe(p, quantity)?.ok_or_else(|| {
            err(
                p,
                "calibration.targets",
                format!("the ergometer twin has no calibration observable `{quantity}`"),
            )
        }),
        _ => Err(err(
            p,
            "calibration.targets",
            format!(
                "twin kind `{}` has no calibration observable `{quantity}`",
                p.experiment.kind
            ),
        )),
    }
}
