//! The virtual lab: one stage per experiment runs its protocol on the twin
//! and writes the raw logs a real rig would write, with the twin's truth
//! beside them; an experiment whose protocol declares a calibration has a
//! `calibrate_<experiment>` stage before it.

use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};
use springwing_lab::{
    Calibrated, ExperimentTruth, Profile, Protocol, apply_calibration, calibrate, load_protocol,
    plan, run_protocol_with_truth,
};

use crate::rules::{Rule, one_of};
use crate::stage::{Ctx, NoParams, Params, Stage};

pub const PROTOCOLS: &str = "data/protocols";

/// Every experiment of the virtual lab (a protocol file each), in thesis order.
pub const EXPERIMENTS: [&str; 13] = [
    "spring_characterization",
    "ch1_sweep",
    "ch2_step",
    "ch2_crossflow",
    "ch3_mu_sweep",
    "ch3_inertia",
    "ch3_collision",
    "robobee_dsa",
    "moth_ergometer",
    "ch4_grid",
    "ch4_transitions",
    "ch4_entrainment",
    "robobee_transitions",
];

/// The protocol file of an experiment, relative to the project root.
pub fn protocol_file(experiment: &str) -> String {
    format!("{PROTOCOLS}/{experiment}.toml")
}

/// The lab stage of an experiment.
pub fn stage_name(experiment: &str) -> String {
    format!("lab_{experiment}")
}

/// The calibration stage of an experiment.
pub fn calibrate_name(experiment: &str) -> String {
    format!("calibrate_{experiment}")
}

/// The lab's parameters: the protocol variant, and whether the twins write
/// their truth (a test turns it off to show no analysis reads it).
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Lab {
    /// `full` (the thesis's protocols) or `quick` (small subsets for tests).
    pub protocols: String,
    pub truth: bool,
}

impl Default for Lab {
    fn default() -> Self {
        Self {
            protocols: "full".into(),
            truth: true,
        }
    }
}

impl Params for Lab {
    fn check(&self) -> Rule {
        one_of("protocols", &self.protocols, &["full", "quick"])
    }
}

fn load(ctx: &Ctx, profile: Profile) -> Result<Protocol> {
    let file = protocol_file(ctx.context("experiment")?);
    Ok(load_protocol(ctx.path(&file)?, profile)?)
}

/// `calibrate_<experiment>`: fits the protocol's declared unknowns. It reads
/// the full protocol whatever the profile, so that the quick profile runs
/// the very twin the full one does, on fewer trials.
pub fn calibrate_stage(experiment: &str) -> Stage {
    Stage::new(&calibrate_name(experiment), file!(), run_calibrate)
        .path(&protocol_file(experiment), &[])
        .context("experiment", experiment)
        .outputs(&["calibration.json"])
}

fn run_calibrate(ctx: &Ctx, _: &NoParams) -> Result<()> {
    let protocol = load(ctx, Profile::Full)?;
    let c = calibrate(&protocol)?
        .with_context(|| format!("{} has no [calibration] table", protocol.file.display()))?;
    for t in &c.targets {
        ctx.metric(&format!("{} twin", t.quantity), t.twin)?;
    }
    for (k, v) in &c.parameters {
        ctx.metric(&format!("fitted {k}"), v)?;
    }
    ctx.metric("evaluations", c.evaluations)?;
    std::fs::write(
        ctx.output("calibration.json")?,
        serde_json::to_string_pretty(&c)?,
    )?;
    Ok(())
}

/// The spring bench, whose calibration fits the springs' own damping.
pub const SPRING_BENCH: &str = "spring_characterization";

/// Experiments that mount the bench's springs and whose analysis reads the
/// bench's loss curves: their twins take the bench's fitted spring values.
pub const MOUNTS_BENCH_SPRINGS: [&str; 1] = ["ch1_sweep"];

/// `lab_<experiment>`: runs every trial of the (calibrated) protocol.
pub fn lab(experiment: &str, calibrated: bool) -> Stage {
    let stage = Stage::new(&stage_name(experiment), file!(), run_lab)
        .section("lab")
        .path(&protocol_file(experiment), &[])
        .context("experiment", experiment)
        .seeded()
        .outputs(&["logs/", "truth.json"]);
    let stage = if MOUNTS_BENCH_SPRINGS.contains(&experiment) {
        stage.input(&calibrate_name(SPRING_BENCH), "calibration.json")
    } else {
        stage
    };
    if calibrated {
        stage.input(&calibrate_name(experiment), "calibration.json")
    } else {
        stage
    }
}

fn run_lab(ctx: &Ctx, p: &Lab) -> Result<()> {
    let experiment = ctx.context("experiment")?;
    let profile: Profile = p
        .protocols
        .parse()
        .map_err(|e| anyhow::anyhow!("[stages.lab] protocols: {e}"))?;
    let mut protocol = load(ctx, profile)?;
    if MOUNTS_BENCH_SPRINGS.contains(&experiment) {
        let path = ctx.input(&calibrate_name(SPRING_BENCH), "calibration.json")?;
        let c: Calibrated = serde_json::from_slice(&std::fs::read(path)?)
            .with_context(|| format!("reading {}", path.display()))?;
        protocol = apply_calibration(&protocol, &c)?;
    }
    if let Ok(path) = ctx.input(&calibrate_name(experiment), "calibration.json") {
        let c: Calibrated = serde_json::from_slice(&std::fs::read(path)?)
            .with_context(|| format!("reading {}", path.display()))?;
        protocol = apply_calibration(&protocol, &c)?;
    }
    let bar = ctx.progress(plan(&protocol)?.len() as u64, "virtual-lab trials");
    let out = ctx.output("logs/")?;
    let (written, truth) = run_protocol_with_truth(
        &protocol,
        ctx.seed()?,
        &out,
        &|_: &springwing_lab::Progress| bar.inc(1),
    )?;
    bar.finish_and_clear();
    let truth = if p.truth {
        truth
    } else {
        ExperimentTruth::new(experiment, Vec::new())
    };
    std::fs::write(
        ctx.output("truth.json")?,
        serde_json::to_string_pretty(&truth)?,
    )?;
    ctx.metric("trials", written.len())?;
    ctx.metric("bytes", written.iter().map(|w| w.bytes).sum::<u64>())?;
    ctx.metric("truth values", truth.values.len())?;
    Ok(())
}
