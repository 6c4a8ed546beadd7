//! Runs one planned trial: the twin's simulation, the channels it logs
//! ([`super::logging`]) and its truth about the trial.
use std::collections::BTreeMap;

use springwing_ingest::RawTrial;

use super::{Ch4TransDesign, Job, SeriesRun, ergometer, logging, robobee, series};
use super::{ch2, spring_tester, torque, torque_truth};
use crate::TrialPlan;
use crate::protocol::{Protocol, ProtocolError, fmt_f};
use crate::rng::Rng;
use crate::truth::Truth;

/// Runs one trial: its raw log and what the twin knows about it.
pub(crate) fn run(
    p: &Protocol,
    t: &TrialPlan,
    rng: &mut Rng,
) -> Result<(RawTrial, Vec<Truth>), ProtocolError> {
    match &t.job {
        Job::Series(job) => run_series(p, t, job, rng),
        Job::Ergometer(d) => ergometer::run(p, d, &t.id, rng),
        Job::Bee(run) => {
            let o = robobee::simulate(p, run, rng)?;
            let channels = logging::robobee_channels(p, &o)?;
            let (t0, t1) = robobee::steady_window(run);
            Ok((
                RawTrial {
                    metadata: BTreeMap::new(),
                    channels,
                },
                robobee::truths(&t.id, &o, t0, t1),
            ))
        }
        Job::Torque(run) => {
            let o = torque::simulate(p, run, rng)?;
            let truth = torque_trial_truth(p, run, &o, &t.id)?;
            let channels = logging::torque_channels(p, &o)?;
            Ok((
                RawTrial {
                    metadata: BTreeMap::new(),
                    channels,
                },
                truth,
            ))
        }
        Job::SpringStatic { .. } | Job::SpringCyclic { .. } => {
            let name = t.metadata.get("spring").map_or("", |s| s.as_str());
            spring_tester::run(p, &t.job, name, &t.id, rng)
        }
    }
}

/// The spring a trial mounts (its plan's metadata).
fn spring_of(t: &TrialPlan) -> &str {
    t.metadata.get("spring").map_or("", |s| s.as_str())
}

/// A series-elastic trial: the drive amplitude calibrated on the nominal
/// rig first when the protocol asks for it, then the trial's own rig.
fn run_series(
    p: &Protocol,
    t: &TrialPlan,
    job: &SeriesRun,
    rng: &mut Rng,
) -> Result<(RawTrial, Vec<Truth>), ProtocolError> {
    let SeriesRun {
        k_s,
        i_t,
        drive,
        duration,
        rate,
        calibrate,
        truth_from,
    } = job;
    let mut drive = drive.clone();
    let mut extra = BTreeMap::new();
    if let Some((target, cal)) = calibrate {
        let nominal = series::Rig::new(p, spring_of(t), *k_s, *i_t, None)?;
        let (phi0, got, it) = series::calibrate(
            &nominal,
            drive.f_hz,
            *target,
            cal.periods,
            cal.tolerance_deg.to_radians(),
            cal.max_iterations,
        );
        drive.phi0 = phi0;
        extra.insert("phi0_deg".to_string(), fmt_f(phi0.to_degrees()));
        extra.insert(
            "calibration_theta0_deg".to_string(),
            fmt_f(got.to_degrees()),
        );
        extra.insert("calibration_iterations".to_string(), it.to_string());
    }
    let r = series::Rig::new(p, spring_of(t), *k_s, *i_t, Some(rng))?;
    let window = truth_from.map(|a| (a, *duration));
    let (o, account) = series::simulate_accounted(&r, &drive, *duration, *rate, Some(rng), window);
    let truth = match (p.experiment.kind.as_str(), drive.step, account) {
        (_, _, Some(a)) => series_truth(&t.id, &r, &a),
        ("ch2_step", Some((t_step, _)), None) => {
            ch2::step_truth(p, &t.id, *i_t, &o.wing_true, *rate, drive.f_hz, t_step)?
        }
        ("ch2_crossflow", _, None) => ch2::flow_truth(p, &t.id, &o.wing_true, *rate, drive.f_hz)?,
        _ => Vec::new(),
    };
    let channels = logging::series_channels(&p.experiment.rig, r.cpr, o);
    // calibration results are trial metadata
    Ok((
        RawTrial {
            metadata: extra,
            channels,
        },
        truth,
    ))
}

/// A Ch1 sweep trial's truth from the rig's own account of its steady
/// state: the fundamental amplitudes of the true wing and motor angles,
/// N of Eq 1.6 with the true wing amplitude (and the rig's Γ), the
/// dynamic efficiency from the rig's own fluid and motor work.
fn series_truth(trial: &str, r: &series::Rig, a: &series::Account) -> Vec<Truth> {
    let theta0 = a.wing_amplitude();
    vec![
        Truth::new("wing_amplitude_rad", trial, theta0),
        Truth::new("kinematic_gain", trial, theta0 / a.motor_amplitude()),
        Truth::new(
            "weis_fogh_number",
            trial,
            r.inertia_total / (r.gamma * theta0),
        ),
        Truth::new("dynamic_efficiency", trial, a.dynamic_efficiency()),
    ]
}

/// The roboflapper's truth about one trial (see [`torque_truth`]).
fn torque_trial_truth(
    p: &Protocol,
    run: &torque::Run,
    o: &torque::Output,
    id: &str,
) -> Result<Vec<Truth>, ProtocolError> {
    Ok(match p.experiment.kind.as_str() {
        "ch3_async" => torque_truth::ch3(run, o, id),
        "ch4_grid" => torque_truth::grid(run, o, id, torque_truth::GRID_WINDOW_S),
        "ch4_transitions" => {
            let d: Ch4TransDesign = p.design()?;
            torque_truth::transitions(o, id, d.hold_async_s, d.ramp_s, d.hold_sync_s)
        }
        "ch4_entrainment" => match &run.controller {
            torque::Controller::Combined { f_s, .. } => {
                torque_truth::entrainment(o, id, *f_s, torque_truth::GRID_WINDOW_S)
            }
            _ => Vec::new(),
        },
        _ => Vec::new(),
    })
}
