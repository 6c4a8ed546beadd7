//! springwing's virtual lab: seeded digital twins of each rig that run an
//! experiment's protocol (`data/protocols/*.toml`) and write the raw logs a
//! real rig would (MCAP, via `springwing-ingest`).
//!
//! * [`load_protocol`] / [`load_all`]: typed protocols, `full` or `quick`;
//! * [`plan`]: the trials of a protocol (ids + metadata), cheap;
//! * [`run_trial`]: one trial's [`RawTrial`], a pure function of
//!   (protocol, trial, seed);
//! * [`run_protocol`]: every trial, in parallel (rayon), written to
//!   `out_dir/<experiment>/<trial_id>.mcap`, with the twin's [`truth`] of
//!   the trials beside (never inside) the logs;
//! * [`calibration`]: a protocol's declared calibration of twin unknowns to
//!   thesis observations.
//!
//! Every trial's random stream is derived from (seed, experiment, trial id)
//! only, so output does not depend on order or thread count.
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;
use springwing_ingest::{IngestError, RawTrial, WriteConfig, write_log};

pub mod calibration;
pub mod daq;
pub mod friction;
pub mod protocol;
pub mod rng;
pub mod spring;
pub mod truth;
pub mod twins;

pub use calibration::{Calibrated, CalibrationSpec, apply as apply_calibration, calibrate};
pub use protocol::{Axis, Profile, Protocol, ProtocolError, load_all, load_protocol};
pub use truth::{ExperimentTruth, Truth};

/// Twin kinds a protocol's `experiment.kind` may name.
pub const KINDS: &[&str] = &[
    "spring_tester",
    "ch1_sweep",
    "ch2_step",
    "ch2_crossflow",
    "ch3_async",
    "ch4_grid",
    "ch4_transitions",
    "ch4_entrainment",
    "ergometer",
    "robobee_dsa",
    "robobee_transitions",
];

/// Errors of the lab.
#[derive(Debug, thiserror::Error)]
pub enum LabError {
    #[error(transparent)]
    Protocol(#[from] ProtocolError),
    #[error(transparent)]
    Ingest(Box<IngestError>),
    /// A twin produced a value that is not a number: a bug of the twin or a
    /// protocol outside its physics, never data to analyse.
    #[error(
        "experiment `{experiment}`: the twin's true {quantity} of `{trial}` is {value}, not a finite number"
    )]
    NonFiniteTruth {
        experiment: String,
        quantity: String,
        trial: String,
        value: f64,
    },
}

impl From<IngestError> for LabError {
    fn from(e: IngestError) -> Self {
        LabError::Ingest(Box::new(e))
    }
}

/// One planned trial.
#[derive(Debug, Clone)]
pub struct TrialPlan {
    pub id: String,
    /// Trial metadata (protocol parameters of this trial, without the
    /// protocol-wide keys of [`Protocol::base_metadata`]).
    pub metadata: BTreeMap<String, String>,
    pub(crate) job: twins::Job,
}

/// A file the lab wrote.
#[derive(Debug, Clone)]
pub struct WrittenFile {
    pub path: PathBuf,
    pub trial_id: String,
    pub bytes: u64,
    pub samples: usize,
}

/// Progress report passed to the callback after each trial.
#[derive(Debug, Clone)]
pub struct Progress<'a> {
    pub experiment: &'a str,
    pub trial_id: &'a str,
    pub done: usize,
    pub total: usize,
}

/// Checks a protocol's design and twin table for its kind.
pub fn validate(p: &Protocol) -> Result<(), ProtocolError> {
    twins::validate(p)
}

/// The trials of a protocol, in a fixed order.
pub fn plan(p: &Protocol) -> Result<Vec<TrialPlan>, ProtocolError> {
    twins::plan(p)
}

/// Runs one trial and returns its raw log (not written).
pub fn run_trial(p: &Protocol, t: &TrialPlan, seed: u64) -> Result<RawTrial, LabError> {
    Ok(run_trial_with_truth(p, t, seed)?.0)
}

/// Runs one trial: its raw log (not written) and the twin's truth about it.
pub fn run_trial_with_truth(
    p: &Protocol,
    t: &TrialPlan,
    seed: u64,
) -> Result<(RawTrial, Vec<Truth>), LabError> {
    let mut rng = rng::Rng::for_trial(seed, &p.experiment.id, &t.id);
    let (mut raw, truth) = twins::run(p, t, &mut rng)?;
    let mut md = p.base_metadata(seed);
    md.extend(t.metadata.clone());
    md.extend(std::mem::take(&mut raw.metadata));
    md.insert("trial_id".into(), t.id.clone());
    raw.metadata = md;
    raw.declare_channels();
    // the protocol's declared channels must be what the twin logs
    let logged = raw.metadata["channels"].clone();
    let want = p.logging.channels.join(",");
    if logged != want {
        return Err(ProtocolError {
            file: p.file.clone(),
            key: "logging.channels".into(),
            detail: format!("twin logs `{logged}` but the protocol declares `{want}`"),
        }
        .into());
    }
    Ok((raw, truth))
}

/// The file a trial is written to.
pub fn trial_path(out_dir: &Path, experiment: &str, trial_id: &str) -> PathBuf {
    out_dir.join(experiment).join(format!("{trial_id}.mcap"))
}

/// Runs every trial of a protocol in parallel and writes the logs to
/// `out_dir/<experiment>/<trial_id>.mcap`. Returns the files in plan order.
pub fn run_protocol(
    p: &Protocol,
    seed: u64,
    out_dir: &Path,
    progress: &(dyn Fn(&Progress) + Sync),
) -> Result<Vec<WrittenFile>, LabError> {
    Ok(run_protocol_with_truth(p, seed, out_dir, progress)?.0)
}

/// [`run_protocol`], also returning the twin's truth about the experiment:
/// its configurations' true values and every trial's.
pub fn run_protocol_with_truth(
    p: &Protocol,
    seed: u64,
    out_dir: &Path,
    progress: &(dyn Fn(&Progress) + Sync),
) -> Result<(Vec<WrittenFile>, ExperimentTruth), LabError> {
    let trials = plan(p)?;
    let done = AtomicUsize::new(0);
    let total = trials.len();
    let runs: Vec<(WrittenFile, Vec<Truth>)> = trials
        .par_iter()
        .map(|t| {
            let (raw, truth) = run_trial_with_truth(p, t, seed)?;
            let path = trial_path(out_dir, &p.experiment.id, &t.id);
            let bytes = write_log(&path, &raw, &WriteConfig::default())?;
            let samples = raw.channels.iter().map(|c| c.time_ns.len()).sum();
            let d = done.fetch_add(1, Ordering::Relaxed) + 1;
            progress(&Progress {
                experiment: &p.experiment.id,
                trial_id: &t.id,
                done: d,
                total,
            });
            let file = WrittenFile {
                path,
                trial_id: t.id.clone(),
                bytes,
                samples,
            };
            Ok((file, truth))
        })
        .collect::<Result<_, LabError>>()?;
    let mut values = twins::truth(p)?;
    let mut files = Vec::with_capacity(runs.len());
    for (file, truth) in runs {
        files.push(file);
        values.extend(truth);
    }
    twins::summarise(p, &trials, &mut values);
    let derived = twins::derived(p, &values);
    values.extend(derived);
    if let Some(t) = values.iter().find(|t| !t.value.is_finite()) {
        return Err(LabError::NonFiniteTruth {
            experiment: p.experiment.id.clone(),
            quantity: t.quantity.clone(),
            trial: t.trial.clone(),
            value: t.value,
        });
    }
    Ok((files, ExperimentTruth::new(&p.experiment.id, values)))
}

/// Runs every protocol of `protocol_dir` (profile `profile`) and writes the
/// logs under `out_dir`; returns the files written per experiment.
pub fn run_all(
    protocol_dir: &Path,
    profile: Profile,
    seed: u64,
    out_dir: &Path,
    progress: &(dyn Fn(&Progress) + Sync),
) -> Result<Vec<(String, Vec<WrittenFile>)>, LabError> {
    let mut out = Vec::new();
    for p in load_all(protocol_dir, profile)? {
        let files = run_protocol(&p, seed, out_dir, progress)?;
        out.push((p.experiment.id.clone(), files));
    }
    Ok(out)
}

/// The files a protocol writes (for cache checks), in plan order.
pub fn planned_paths(p: &Protocol, out_dir: &Path) -> Result<Vec<PathBuf>, ProtocolError> {
    Ok(plan(p)?
        .iter()
        .map(|t| trial_path(out_dir, &p.experiment.id, &t.id))
        .collect())
}
