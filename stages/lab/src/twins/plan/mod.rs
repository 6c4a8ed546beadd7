//! A protocol's trials: ids, metadata and the job each runs, one module per
//! family of protocols. Planning is cheap and draws no random numbers.
use std::collections::BTreeMap;

use super::torque::Pulse;
use super::{Job, ergometer, err};
use crate::TrialPlan;
use crate::protocol::{Protocol, ProtocolError};

mod ch3;
mod ch4;
mod robobee;
mod series;
mod spring_tester;

pub(crate) fn plan(p: &Protocol) -> Result<Vec<TrialPlan>, ProtocolError> {
    match p.experiment.kind.as_str() {
        "ch1_sweep" => series::ch1_sweep(p),
        "ch2_step" => series::ch2_step(p),
        "ch2_crossflow" => series::ch2_crossflow(p),
        "spring_tester" => spring_tester::spring_tester(p),
        "ch3_async" => ch3::ch3_async(p),
        "robobee_dsa" => robobee::dsa(p),
        "robobee_transitions" => robobee::transitions(p),
        "ergometer" => {
            let d: ergometer::ErgoDesign = p.design()?;
            Ok(ergometer::plan(&d)
                .into_iter()
                .map(|(id, m)| TrialPlan {
                    id,
                    metadata: m,
                    job: Job::Ergometer(d.clone()),
                })
                .collect())
        }
        "ch4_grid" => ch4::grid(p),
        "ch4_transitions" => ch4::transitions(p),
        "ch4_entrainment" => ch4::entrainment(p),
        k => Err(err(
            p,
            "experiment.kind",
            format!("unknown twin kind `{k}`"),
        )),
    }
}

fn md(pairs: &[(&str, String)]) -> BTreeMap<String, String> {
    pairs
        .iter()
        .map(|(k, v)| (k.to_string(), v.clone()))
        .collect()
}

/// Start pulses as trial metadata: `<time>s:<torque>Nm:<width>s`, comma-separated.
fn pulses_md(pulses: &[Pulse]) -> String {
    pulses
        .iter()
        .map(|q| format!("{}s:{}Nm:{}s", q.time_s, q.torque, q.width_s))
        .collect::<Vec<_>>()
        .join(",")
}

/// A K_r schedule as trial metadata: `<time>:<K_r>`, comma-separated.
fn kr_schedule_md(kr: &[(f64, f64)]) -> String {
    kr.iter()
        .map(|(a, b)| format!("{a}:{b}"))
        .collect::<Vec<_>>()
        .join(",")
}
