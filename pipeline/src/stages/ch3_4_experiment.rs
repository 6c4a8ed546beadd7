//! Chapter 3 and 4 experiments on the raw logs: the asynchronous roboflapper
//! and robobee (Figs 3.9–3.12c) and the Ch4 robots (Figs 4.3e–f, 4.6, D.5);
//! the hawkmoth muscle (Fig 4.2) is in `ch4_muscle`, the robobee transitions
//! (Figs 4.3h–i, D.6) in `ch4_robobee`. The analysis is in
//! `springwing_metrics::oscillation`; this file reads the logs, picks the
//! windows and draws.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, anyhow};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use springwing_figures::panels::Chart;
use springwing_figures::{Heatmap, LineChart, Series, SeriesStyle, panels};
use springwing_ingest::{Trial, read_table};
use springwing_metrics::oscillation::robots::{Block, Mean, Record, RobotOptions, SteadyMotion};
use springwing_metrics::oscillation::{self as osc, CycleOptions, Regime, RegimeOptions};
use springwing_signal::moving_average::moving_average;

use super::evidence::{self, Estimate, Finding};
use super::figure::{self, Source, data_source};
use crate::rules::{Rule, at_least, between, non_negative, positive};
use crate::stage::{Ctx, Params, Stage};
use crate::table::{self, Col};

const WING: &str = "/roboflapper/wing_encoder";
const TORQUE: &str = "/roboflapper/torque_command";
const KR: &str = "/roboflapper/kr";
const SYNC: &str = "/roboflapper/torque_sync";
const BEE: &str = "/robobee/displacement_sensor";
const BEE_KR: &str = "/robobee/kr";
const EXPERIMENTS: [&str; 8] = [
    "ch3_mu_sweep",
    "ch3_inertia",
    "ch3_collision",
    "robobee_dsa",
    "ch4_grid",
    "ch4_transitions",
    "ch4_entrainment",
    "robobee_transitions",
];

/// The roboflapper experiments (the rest are the robobee's).
const ROBOFLAPPER: [&str; 6] = [
    "ch3_mu_sweep",
    "ch3_inertia",
    "ch3_collision",
    "ch4_grid",
    "ch4_transitions",
    "ch4_entrainment",
];

/// The analysis of the oscillating robots (§3.3.2, §4.6, App D.1.5–D.1.6).
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ch34Analysis {
    /// Smallest peak-to-peak amplitude that counts as oscillation (deg); the
    /// thesis gives none. 2° is 23 encoder counts, well above the noise.
    pub min_pp_deg: f64,
    /// Regime rule (see `springwing_metrics::oscillation`): cycles needed,
    /// final fraction of the record that must still oscillate, and the
    /// amplitude ratio below which it counts as decaying.
    pub min_cycles: usize,
    pub tail_fraction: f64,
    pub sustain_ratio: f64,
    /// Steady window of the Ch4 grid: the last 15 s of each trial (§D.1.5);
    /// shorter records use their second half.
    pub grid_window_s: f64,
    /// A stop after the collision: the wing stays within this range (deg)
    /// over half a period.
    pub stop_tol_deg: f64,
    /// Entrained when |f/f_s − 1| is at most this (the thesis states no threshold).
    pub entrain_tol: f64,
    /// Samples per second kept in the plotted traces.
    pub trace_rate_hz: f64,
    /// The robobee's vortex (at 0.3 s, 10 ms wide) has passed by this time.
    #[serde(default = "bee_perturbation_end")]
    pub robobee_perturbation_end_s: f64,
    /// A forced run's frequency is stated when its cycle frequencies vary
    /// by less than this (coefficient of variation): a periodic motion.
    #[serde(default = "periodic_cv")]
    pub periodic_cv: f64,
    /// Entrained only when the motion keeps phase with the drive: it gains
    /// or loses at most this many cycles on it over the steady window.
    #[serde(default = "lock_slip_cycles")]
    pub lock_slip_cycles: f64,
}

fn bee_perturbation_end() -> f64 {
    0.35
}

fn periodic_cv() -> f64 {
    0.02
}

fn lock_slip_cycles() -> f64 {
    0.1
}

impl Default for Ch34Analysis {
    fn default() -> Self {
        Self {
            min_pp_deg: 2.0,
            min_cycles: 3,
            tail_fraction: 0.25,
            sustain_ratio: 0.5,
            grid_window_s: 15.0,
            stop_tol_deg: 1.0,
            entrain_tol: 0.02,
            trace_rate_hz: 200.0,
            robobee_perturbation_end_s: bee_perturbation_end(),
            periodic_cv: periodic_cv(),
            lock_slip_cycles: lock_slip_cycles(),
        }
    }
}

impl Params for Ch34Analysis {
    fn check(&self) -> Rule {
        non_negative("min_pp_deg", self.min_pp_deg)?;
        at_least("min_cycles", self.min_cycles, 1)?;
        between("tail_fraction", self.tail_fraction, 0.0, 1.0)?;
        between("sustain_ratio", self.sustain_ratio, 0.0, 1.0)?;
        positive("grid_window_s", self.grid_window_s)?;
        positive("stop_tol_deg", self.stop_tol_deg)?;
        positive("entrain_tol", self.entrain_tol)?;
        positive("trace_rate_hz", self.trace_rate_hz)?;
        non_negative(
            "robobee_perturbation_end_s",
            self.robobee_perturbation_end_s,
        )?;
        positive("periodic_cv", self.periodic_cv)?;
        positive("lock_slip_cycles", self.lock_slip_cycles)
    }
}

/// A trial's id from its table's file name (for a table that cannot be read).
fn trial_stem(path: &Path) -> String {
    path.file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// The trial tables of `wanted` experiments: (path, experiment).
fn index_files(ctx: &Ctx, wanted: &[&str]) -> Result<Vec<(PathBuf, String)>> {
    let mut out = Vec::new();
    for e in wanted {
        let (dir, files) = super::ingest::experiment_files(ctx, e)?;
        out.extend(files.into_iter().map(|f| (dir.join(f), e.to_string())));
    }
    Ok(out)
}

pub fn ch3_4_trials() -> Stage {
    let stage = Stage::new("ch3_4_trials", file!(), run_trials).section("ch3_4_analysis");
    super::ingest::reads(stage, &EXPERIMENTS).outputs(&[
        "trials.parquet",
        "cycles.parquet",
        "traces.parquet",
        evidence::ESTIMATES,
    ])
}

/// One analysed trial (numbers NaN where not applicable or failed).
#[derive(Default)]
struct Row {
    trial: String,
    experiment: String,
    origin: String,
    seed: String,
    status: String,
    regime: String,
    controller: String,
    num: BTreeMap<&'static str, f64>,
    cycles: Vec<osc::Cycle>,
    trace: Vec<(f64, f64, f64)>,
    /// Estimates of what the twin knows about this trial.
    estimates: Vec<Estimate>,
}

impl Row {
    fn set(&mut self, k: &'static str, v: f64) {
        self.num.insert(k, v);
    }
    /// An estimate without an interval.
    fn guess(&mut self, quantity: &str, v: f64) {
        if v.is_finite() {
            self.estimates
                .push(Estimate::new(&self.experiment, quantity, &self.trial, v));
        }
    }
    /// A steady mean and its 95 % interval (rad → deg when `deg`).
    fn estimate(&mut self, quantity: &str, m: &Mean, deg: bool) {
        let u = |v: f64| if deg { v.to_degrees() } else { v };
        if m.value.is_finite() {
            let mut e = Estimate::new(&self.experiment, quantity, &self.trial, u(m.value));
            if m.ci.0.is_finite() && m.ci.1.is_finite() {
                e = e.interval(u(m.ci.0), u(m.ci.1));
            }
            self.estimates.push(e);
        }
    }
    /// The steady motion columns (`pp_deg`, `pp_sd_deg`, `f_peaks_hz`).
    fn motion(&mut self, _prefix: &str, m: &SteadyMotion) {
        self.set("pp_deg", m.summary.pp_mean.to_degrees());
        self.set("pp_sd_deg", m.summary.pp_sd.to_degrees());
        self.set("f_peaks_hz", m.summary.f_mean);
    }
    /// Motion before and after an event: columns and estimates.
    fn before_after(&mut self, before: &SteadyMotion, after: &SteadyMotion) {
        self.set("before_pp_deg", before.summary.pp_mean.to_degrees());
        self.set("before_f_hz", before.summary.f_mean);
        self.set("after_pp_deg", after.summary.pp_mean.to_degrees());
        self.set("after_f_hz", after.summary.f_mean);
        self.estimate("pp_before_deg", &before.pp, true);
        self.estimate("f_before_hz", &before.f, false);
        self.estimate("pp_after_deg", &after.pp, true);
        self.estimate("f_after_hz", &after.f, false);
    }
}

const NUMS: [&str; 36] = [
    "mu",
    "stiffness",
    "r3",
    "kappa",
    "gamma",
    "inertia",
    "inertia_after",
    "t_change_s",
    "kr",
    "t0_over_tn",
    "f_s_hz",
    "level",
    "fs_over_fa",
    "duration_s",
    "pp_deg",
    "pp_sd_deg",
    "f_peaks_hz",
    "f_fft_hz",
    "power_w",
    "before_pp_deg",
    "before_f_hz",
    "after_pp_deg",
    "after_f_hz",
    "stop_periods",
    "t_event_s",
    "mu_hat",
    "contact_s",
    "pp_cv",
    "transitions_fluct",
    "entrained",
    "torque_range_before",
    "torque_range_held",
    "async_first_pp_deg",
    "async_last_pp_deg",
    "async_first_f_hz",
    "sync_pp_deg",
];

/// Wing angle (rad) and time of a trial: encoder for the roboflapper; for the
/// robobee the sensor voltage through the sensor's calibration curve (twin
/// parameters in the metadata) times the transmission. The curve is
/// inverted exactly on its front slope: its linearisation about the
/// standoff (what the real-time controller uses for the velocity) stretches
/// the stroke by its curvature, by several percent at 40° peak-to-peak.
fn wing_angle(trial: &Trial) -> Result<(Vec<f64>, Vec<f64>)> {
    if let Ok(ch) = trial.channel(WING) {
        return Ok((ch.time_s(), ch.values.clone()));
    }
    let ch = trial.channel(BEE)?;
    let g = |k: &str| trial.param_f64(&format!("twin.{k}"));
    let curve = springwing_metrics::oscillation::FrontSlope {
        peak_volts: g("sensor_peak_volts")?,
        peak_gap: g("sensor_peak_gap")?,
        standoff: g("sensor_standoff")?,
    };
    let tr = g("transmission")?;
    Ok((
        ch.time_s(),
        ch.values
            .iter()
            .map(|&v| tr * curve.displacement(v))
            .collect(),
    ))
}

fn opt(trial: &Trial, k: &str) -> f64 {
    trial.param_f64(k).unwrap_or(f64::NAN)
}

/// The analysis settings for one rig (the robobee flaps near 100 Hz).
fn robot_options(p: &Ch34Analysis, is_bee: bool) -> RobotOptions {
    let f_max = if is_bee { 400.0 } else { 15.0 };
    RobotOptions {
        cycles: CycleOptions {
            f_max,
            min_pp: p.min_pp_deg.to_radians(),
        },
        regime: RegimeOptions {
            min_pp: p.min_pp_deg.to_radians(),
            min_cycles: p.min_cycles,
            tail_fraction: p.tail_fraction,
            sustain_ratio: p.sustain_ratio,
        },
        fft_band: (0.3, if is_bee { 400.0 } else { 10.0 }),
        stop_tol: p.stop_tol_deg.to_radians(),
    }
}

/// (time, K_r) breakpoints of the `kr_schedule` metadata ("0:0,3:0,6:1").
fn kr_schedule(trial: &Trial) -> Result<Vec<(f64, f64)>> {
    let s = trial.param("kr_schedule")?;
    s.split(',')
        .map(|item| {
            let (a, b) = item
                .split_once(':')
                .ok_or_else(|| anyhow!("kr_schedule item `{item}` is not time:K_r"))?;
            Ok((a.trim().parse::<f64>()?, b.trim().parse::<f64>()?))
        })
        .collect()
}

/// (time, torque, width) of the `pulses` metadata ("0.5s:0.1Nm:0.1s,13s:0.1Nm:0.1s").
fn pulses(s: &str) -> Vec<(f64, f64, f64)> {
    s.split(',')
        .filter_map(|item| {
            let mut it = item.split(':');
            let mut num = |unit: &str| -> Option<f64> {
                it.next()?.trim().trim_end_matches(unit).parse().ok()
            };
            Some((num("s")?, num("Nm")?, num("s")?))
        })
        .collect()
}

/// When the perturbation that starts a run is over: the end of the first
/// start pulse (roboflapper) or the passage of the vortex (robobee).
fn perturbation_end(trial: &Trial, p: &Ch34Analysis) -> f64 {
    if trial.rig == "robobee" {
        return p.robobee_perturbation_end_s;
    }
    let ps = trial
        .metadata
        .get("pulses")
        .map(|s| pulses(s))
        .unwrap_or_default();
    ps.first().map_or(0.0, |q| q.0 + q.2)
}

/// What a trial is, from its metadata.
enum Kind {
    /// A forced run read over its final window (Ch4 grid, entrainment).
    Forced,
    /// K_r changes during the run.
    Transition(Vec<(f64, f64)>),
    MassChange(f64),
    Collision(Block, f64),
    Free,
}

fn kind(trial: &Trial) -> Result<Kind> {
    Ok(match trial.experiment.as_str() {
        "ch4_grid" | "ch4_entrainment" => Kind::Forced,
        "ch4_transitions" | "robobee_transitions" => Kind::Transition(kr_schedule(trial)?),
        _ => {
            let change = opt(trial, "inertia_change_s");
            let insert = opt(trial, "obstacle_insert_s");
            if change.is_finite() {
                Kind::MassChange(change)
            } else if insert.is_finite() {
                let remove = trial.param_f64("obstacle_remove_s")?;
                let block = Block {
                    insert_s: insert,
                    remove_s: remove,
                    angle: trial.param_f64("obstacle_angle_deg")?.to_radians(),
                };
                // the restart: the block's removal, or a pulse after it
                let restart = trial
                    .metadata
                    .get("pulses")
                    .map(|s| pulses(s))
                    .unwrap_or_default()
                    .iter()
                    .map(|q| q.0)
                    .filter(|&v| v > remove)
                    .fold(remove, f64::max);
                Kind::Collision(block, restart)
            } else {
                Kind::Free
            }
        }
    })
}

fn analyse(trial: &Trial, p: &Ch34Analysis) -> Result<Row> {
    let mut row = Row {
        trial: trial.trial_id.clone(),
        experiment: trial.experiment.clone(),
        origin: trial.source.clone(),
        seed: trial.metadata.get("twin_seed").cloned().unwrap_or_default(),
        status: "ok".into(),
        controller: trial
            .metadata
            .get("controller")
            .cloned()
            .unwrap_or_default(),
        ..Default::default()
    };
    for k in NUMS {
        row.num.insert(k, f64::NAN);
    }
    let keys: [(&'static str, &str); 14] = [
        ("mu", "mu"),
        ("stiffness", "stiffness"),
        ("r3", "r3"),
        ("kappa", "kappa"),
        ("gamma", "twin.drag_coefficient_gamma"),
        ("inertia", "inertia"),
        ("inertia_after", "inertia_after"),
        ("t_change_s", "inertia_change_s"),
        ("kr", "kr"),
        ("t0_over_tn", "t0_over_tn"),
        ("f_s_hz", "f_s_hz"),
        ("level", "fs_star_over_fs"),
        ("fs_over_fa", "fs_over_fa"),
        ("mu_hat", "mu_hat"),
    ];
    for (k, meta) in keys {
        row.set(k, opt(trial, meta));
    }
    let (t, x) = wing_angle(trial)?;
    let dur = *t.last().ok_or_else(|| anyhow!("empty wing channel"))?;
    row.set("duration_s", dur);
    let is_bee = trial.rig == "robobee";
    let o = robot_options(p, is_bee);
    // the encoder's count is the record's resolution (the robobee's ADC step
    // lies far below its sensor noise)
    let q = trial
        .channel(WING)
        .ok()
        .and_then(|c| c.counts_per_rev)
        .map_or(0.0, |cpr| std::f64::consts::TAU / cpr as f64);
    let rec = Record::new(&t, &x, &o.cycles)?.with_resolution(q);
    // Decimated trace for the figures (wing angle in degrees and K_r where logged).
    let rate = if is_bee {
        p.trace_rate_hz * 20.0
    } else {
        p.trace_rate_hz
    };
    let step = ((rec.fs / rate).round() as usize).max(1);
    let kr = trial.channel(KR).or_else(|_| trial.channel(BEE_KR)).ok();
    if trial.experiment != "ch4_grid" {
        row.trace = (0..t.len())
            .step_by(step)
            .map(|i| {
                (
                    t[i],
                    x[i].to_degrees(),
                    kr.and_then(|k| k.values.get(i).copied())
                        .unwrap_or(f64::NAN),
                )
            })
            .collect();
    }
    let t_start = perturbation_end(trial, p);
    match kind(trial)? {
        Kind::Forced => forced_row(&mut row, trial, &rec, p, &o)?,
        Kind::Transition(schedule) => {
            let tr = osc::robots::transition(&rec, t_start, &schedule, &o);
            row.regime = oscillating(tr.oscillating);
            row.motion("", &tr.motion);
            row.set("pp_cv", tr.pp_cv);
            row.set("transitions_fluct", tr.transitions_fluctuation);
            for (name, m) in [
                ("async_first", tr.async_first),
                ("async_last", tr.async_last),
                ("sync", tr.sync_first),
            ] {
                if let Some(m) = m {
                    match name {
                        "async_first" => {
                            row.set("async_first_pp_deg", m.summary.pp_mean.to_degrees());
                            row.set("async_first_f_hz", m.summary.f_mean);
                        }
                        "sync" => row.set("sync_pp_deg", m.summary.pp_mean.to_degrees()),
                        "async_last" => {
                            row.set("async_last_pp_deg", m.summary.pp_mean.to_degrees())
                        }
                        _ => {}
                    }
                    row.estimate(&format!("pp_{name}_deg"), &m.pp, true);
                    row.estimate(&format!("f_{name}_hz"), &m.f, false);
                }
            }
        }
        Kind::MassChange(tc) => {
            let m = osc::robots::mass_change(&rec, t_start, tc, &o);
            row.regime = m.regime.as_str().into();
            row.set("t_event_s", tc);
            row.before_after(&m.before, &m.after);
            row.motion("", &m.after);
        }
        Kind::Collision(block, restart) => {
            let c = osc::robots::collision(&rec, t_start, &block, restart, &o)?;
            row.regime = c.regime.as_str().into();
            row.set("t_event_s", block.insert_s);
            row.before_after(&c.before, &c.after);
            row.motion("", &c.after);
            row.set("stop_periods", c.stop_periods);
            if let Some(tc) = c.contact_s {
                row.set("contact_s", tc);
                row.guess("contact_s", tc);
            }
            if c.stop_periods.is_finite() {
                let (lo, hi) = c.stop_periods_bounds;
                let mut e =
                    Estimate::new(&row.experiment, "stop_periods", &row.trial, c.stop_periods);
                if lo.is_finite() && hi.is_finite() {
                    e = e.interval(lo.min(c.stop_periods), hi.max(c.stop_periods));
                }
                row.estimates.push(e);
            }
            // the command's range before the block and while it holds the wing
            if let Ok(tq) = trial.channel(TORQUE) {
                if let Some((before, held)) =
                    osc::robots::command_ranges(&tq.time_s(), &tq.values, &block, &c)
                {
                    row.set("torque_range_before", before);
                    row.set("torque_range_held", held);
                }
            }
        }
        Kind::Free => {
            let f = osc::robots::free_run(&rec, t_start, &o)?;
            row.regime = f.regime.as_str().into();
            row.motion("", &f.tail);
            row.set("f_fft_hz", f.f_fft.unwrap_or(f64::NAN));
            let stable = f.regime == Regime::Stable;
            row.guess("oscillates", if stable { 1.0 } else { 0.0 });
            if stable {
                row.estimate("pp_deg", &f.tail.pp, true);
                row.estimate("f_hz", &f.tail.f, false);
            }
        }
    }
    row.cycles = rec.cycles;
    Ok(row)
}

fn oscillating(yes: bool) -> String {
    if yes { "oscillating" } else { "no oscillation" }.into()
}

/// A Ch4 grid cell or entrainment run: its final window.
fn forced_row(
    row: &mut Row,
    trial: &Trial,
    rec: &Record,
    p: &Ch34Analysis,
    o: &RobotOptions,
) -> Result<()> {
    let torque = trial.channel(TORQUE)?;
    let tq = (torque.len() == rec.t.len()).then_some(torque.values.as_slice());
    if tq.is_none() {
        row.status = format!("torque has {} samples, angle {}", torque.len(), rec.t.len());
    }
    let w = osc::robots::steady_window(rec, tq, p.grid_window_s, o)?;
    row.regime = oscillating(w.oscillating);
    row.motion("", &w.motion);
    row.set("f_fft_hz", w.f_fft.unwrap_or(f64::NAN));
    row.set("power_w", w.power.unwrap_or(f64::NAN));
    row.guess("oscillates", if w.oscillating { 1.0 } else { 0.0 });
    let periodic = w.motion.summary.f_sd / w.motion.summary.f_mean < p.periodic_cv;
    if let (Some(f), true) = (w.f_fft, periodic) {
        row.guess("f_hz", f);
    }
    if let Some(pw) = w.power {
        row.guess("power_w", pw);
    }
    if trial.experiment == "ch4_grid" {
        row.guess("t0_over_tn", opt(trial, "t0_over_tn"));
        // K_r from the logged synchronous command: its amplitude over F_s
        if let Ok(sync) = trial.channel(SYNC) {
            let amp = sync.values.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            row.guess("kr", amp / trial.param_f64("sync_torque")?);
        }
    } else {
        // entrained: periodic at the drive frequency. A quasi-periodic
        // motion beating slowly near the tongue's edge also has its spectral
        // peak within the tolerance of f_s, but its cycle periods vary.
        let f_s = opt(trial, "f_s_hz");
        let locked = w.entrained(f_s, p.entrain_tol, p.periodic_cv, p.lock_slip_cycles);
        row.set("entrained", if locked { 1.0 } else { 0.0 });
        row.guess("entrained", if locked { 1.0 } else { 0.0 });
        let sd = w.motion.summary.pp_sd.to_degrees();
        if sd >= 1.0 {
            row.guess("pp_sd_deg", sd);
        }
    }
    Ok(())
}

fn run_trials(ctx: &Ctx, p: &Ch34Analysis) -> Result<()> {
    let chosen = index_files(ctx, &EXPERIMENTS)?;
    let bar = ctx.progress(chosen.len() as u64, "ch3/ch4 robot trials analysed");
    let rows: Vec<Row> = chosen
        .par_iter()
        .map(|(path, exp)| {
            let row = match read_table(path) {
                Ok(trial) => analyse(&trial, p).unwrap_or_else(|e| Row {
                    trial: trial.trial_id.clone(),
                    experiment: trial.experiment.clone(),
                    origin: trial.source.clone(),
                    seed: trial.metadata.get("twin_seed").cloned().unwrap_or_default(),
                    status: format!("excluded: {e:#}"),
                    num: NUMS.iter().map(|&k| (k, f64::NAN)).collect(),
                    ..Default::default()
                }),
                Err(e) => Row {
                    trial: trial_stem(path),
                    experiment: exp.clone(),
                    status: format!("excluded: {e}"),
                    num: NUMS.iter().map(|&k| (k, f64::NAN)).collect(),
                    ..Default::default()
                },
            };
            bar.inc(1);
            row
        })
        .collect();
    bar.finish_and_clear();
    ctx.metric("trials", rows.len())?;
    ctx.metric("excluded", rows.iter().filter(|r| r.status != "ok").count())?;
    // the roboflapper twin's truth is what these estimate (the robobee's is not defined here)
    let estimates: Vec<Estimate> = rows
        .iter()
        .filter(|r| ROBOFLAPPER.contains(&r.experiment.as_str()))
        .flat_map(|r| r.estimates.iter().cloned())
        .collect();
    evidence::write_estimates(ctx, &estimates)?;
    let s = |f: &dyn Fn(&Row) -> String| rows.iter().map(f).collect::<Vec<String>>();
    let mut cols = vec![
        Col::str("trial_id", s(&|r| r.trial.clone())),
        Col::str("experiment", s(&|r| r.experiment.clone())),
        Col::str("source", s(&|r| r.origin.clone())),
        Col::str("twin_seed", s(&|r| r.seed.clone())),
        Col::str("status", s(&|r| r.status.clone())),
        Col::str("regime", s(&|r| r.regime.clone())),
        Col::str("controller", s(&|r| r.controller.clone())),
    ];
    cols.extend(
        NUMS.iter()
            .map(|&k| Col::f64(k, rows.iter().map(|r| r.num[k]).collect())),
    );
    table::write(&ctx.output("trials.parquet")?, cols)?;
    table::write_series(
        &ctx.output("cycles.parquet")?,
        CYCLES,
        rows.iter().flat_map(|r| {
            r.cycles
                .iter()
                .map(|c| (r.trial.as_str(), [c.t, c.pp.to_degrees(), c.frequency()]))
        }),
    )?;
    table::write_series(
        &ctx.output("traces.parquet")?,
        TRACES,
        rows.iter().flat_map(|r| {
            r.trace
                .iter()
                .map(|&(a, b, k)| (r.trial.as_str(), [a, b, k]))
        }),
    )
}

/// Columns of the per-trial cycle and trace tables.
pub(super) const CYCLES: [&str; 4] = ["trial_id", "t", "pp_deg", "f_hz"];
pub(super) const TRACES: [&str; 4] = ["trial_id", "t", "angle_deg", "kr"];

/// The analysed trials read back.
struct Trials {
    source: Source,
    trial: Vec<String>,
    experiment: Vec<String>,
    status: Vec<String>,
    regime: Vec<String>,
    controller: Vec<String>,
    num: BTreeMap<String, Vec<f64>>,
    cycles: BTreeMap<String, Vec<[f64; 3]>>,
    traces: BTreeMap<String, Vec<[f64; 3]>>,
}

impl Trials {
    fn read(ctx: &Ctx) -> Result<Self> {
        let path = ctx.input("ch3_4_trials", "trials.parquet")?;
        let df = table::read(path)?;
        let s = |c| table::strs(&df, c, path);
        let mut num = BTreeMap::new();
        for k in NUMS {
            num.insert(k.to_string(), table::f64s(&df, k, path)?);
        }
        let group = |out: &str, names| table::read_series(ctx.input("ch3_4_trials", out)?, names);
        let origin = s("source")?;
        let seeds = s("twin_seed")?;
        Ok(Trials {
            source: data_source(&origin, &seeds),
            trial: s("trial_id")?,
            experiment: s("experiment")?,
            status: s("status")?,
            regime: s("regime")?,
            controller: s("controller")?,
            num,
            cycles: group("cycles.parquet", CYCLES)?,
            traces: group("traces.parquet", TRACES)?,
        })
    }
    fn of(&self, exp: &str) -> Vec<usize> {
        (0..self.trial.len())
            .filter(|&i| self.experiment[i] == exp)
            .collect()
    }
    fn n(&self, k: &str, i: usize) -> f64 {
        self.num[k][i]
    }
    fn trace(&self, i: usize) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let v = self.traces.get(&self.trial[i]).cloned().unwrap_or_default();
        (
            v.iter().map(|a| a[0]).collect(),
            v.iter().map(|a| a[1]).collect(),
            v.iter().map(|a| a[2]).collect(),
        )
    }
    fn cyc(&self, i: usize) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let v = self.cycles.get(&self.trial[i]).cloned().unwrap_or_default();
        (
            v.iter().map(|a| a[0]).collect(),
            v.iter().map(|a| a[1]).collect(),
            v.iter().map(|a| a[2]).collect(),
        )
    }
    /// Trials of `exp` whose analysis failed, as caption text.
    fn failures(&self, exp: &str) -> String {
        let bad: Vec<String> = self
            .of(exp)
            .into_iter()
            .filter(|&i| self.status[i] != "ok")
            .map(|i| format!("{} ({})", self.trial[i], self.status[i]))
            .collect();
        if bad.is_empty() {
            String::new()
        } else {
            format!(
                " Trials whose analysis failed, shown as gaps: {}.",
                bad.join("; ")
            )
        }
    }
    fn table(&self, rows: &[usize]) -> Vec<Col> {
        let mut cols = vec![
            Col::str(
                "trial_id",
                rows.iter().map(|&i| self.trial[i].clone()).collect(),
            ),
            Col::str(
                "status",
                rows.iter().map(|&i| self.status[i].clone()).collect(),
            ),
            Col::str(
                "regime",
                rows.iter().map(|&i| self.regime[i].clone()).collect(),
            ),
        ];
        for (k, v) in &self.num {
            if rows.iter().any(|&i| v[i].is_finite()) {
                cols.push(Col::f64(k.clone(), rows.iter().map(|&i| v[i]).collect()));
            }
        }
        cols
    }
}

fn svg(chart: LineChart) -> Result<String> {
    chart.to_svg().map_err(anyhow::Error::msg)
}

fn chart(x: &str, y: &str, series: Vec<Series>) -> LineChart {
    LineChart {
        x_label: x.into(),
        y_label: y.into(),
        series,
        legend: true,
        ..Default::default()
    }
}

fn line(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>, colour: usize) -> Series {
    Series {
        label: label.into(),
        x,
        y,
        style: SeriesStyle::Line,
        colour: Some(colour),
    }
}

fn points(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>, colour: usize) -> Series {
    Series {
        label: label.into(),
        x,
        y,
        style: SeriesStyle::Points,
        colour: Some(colour),
    }
}

type Panels = Vec<(String, Box<dyn Chart>)>;

/// Small multiples, each panel sized so the figure prints readably.
fn grid_svg(p: Panels) -> Result<String> {
    let refs: Vec<(&str, &dyn Chart)> = p.iter().map(|(l, c)| (l.as_str(), c.as_ref())).collect();
    panels::small_multiples(&refs).map_err(anyhow::Error::msg)
}

fn fig_stage(name: &str, run: fn(&Ctx, &Ch34Analysis) -> Result<()>) -> Stage {
    Stage::new(name, file!(), run)
        .section("ch3_4_analysis")
        .input("ch3_4_trials", "trials.parquet")
        .input("ch3_4_trials", "cycles.parquet")
        .input("ch3_4_trials", "traces.parquet")
        .outputs(&figure::OUTPUTS)
}

/// A figure stage that also tests the thesis's findings on its data.
fn tested_fig_stage(name: &str, run: fn(&Ctx, &Ch34Analysis) -> Result<()>) -> Stage {
    fig_stage(name, run).outputs(&[evidence::FINDINGS])
}

/// A finding from an [`osc::findings::Outcome`].
fn finding(figure: &str, text: &str, place: &str, o: osc::findings::Outcome) -> Finding {
    Finding::new(figure, text, place, o.holds, o.detail)
}

/// The thesis's own Ch3 model (Eq 3.15 dSA on Eq 3.25 mechanics, L = T = 1)
/// at a trial's stated rig and controller: its limit cycle (pp deg, Hz).
fn ch3_model(t: &Trials, i: usize, inertia: f64) -> (f64, f64) {
    let g = |k: &str| t.n(k, i);
    let gamma = t.n("gamma", i);
    let p = springwing_simulation::async_wing::AsyncWingParams {
        k: g("stiffness"),
        inertia,
        gamma: if gamma.is_finite() { gamma } else { 1.07e-3 },
        transmission: 1.0,
        length: 1.0,
        kappa: g("kappa"),
        r3: g("r3"),
        mu: g("mu"),
    };
    let lc = springwing_simulation::async_wing::simulate_limit_cycle(&p, &Default::default());
    if lc.ok && lc.steady {
        (lc.amplitude_pp_deg, lc.frequency_hz.unwrap_or(f64::NAN))
    } else {
        (0.0, f64::NAN)
    }
}

/// A regime back from its name in the trials table.
fn regime_of(name: &str) -> Regime {
    match name {
        "stable" => Regime::Stable,
        "borderline" => Regime::Borderline,
        _ => Regime::NoOscillation,
    }
}

/// Least-squares slope (NaN with fewer than three points).
fn slope_of(x: &[f64], y: &[f64]) -> f64 {
    springwing_signal::fits::linear_fit(x, y).map_or(f64::NAN, |f| f.slope.value)
}

const RULE: &str = "Regimes by our rule (the text describes them in words only): stable when cycles of at least 2° peak-to-peak continue into the last quarter of the record at no less than half the earlier mean amplitude; a motion that dies out is borderline (“oscillates for a few periods before decaying”) when its first 3 such cycles after the start pulse all keep at least half the first one's amplitude, and no oscillation (the perturbation decays) when it falls below half sooner or fewer than 3 such cycles follow the pulse.";

pub fn fig3_9() -> Stage {
    tested_fig_stage("fig3_9", run_fig3_9)
}

fn run_fig3_9(ctx: &Ctx, _: &Ch34Analysis) -> Result<()> {
    let t = Trials::read(ctx)?;
    let mut rows = t.of("ch3_mu_sweep");
    rows.sort_by(|&a, &b| t.n("mu", a).total_cmp(&t.n("mu", b)));
    let mut traces = Vec::new();
    for (k, regime) in ["no oscillation", "borderline", "stable"]
        .iter()
        .enumerate()
    {
        if let Some(&i) = rows.iter().find(|&&i| t.regime[i] == *regime) {
            let (x, y, _) = t.trace(i);
            traces.push(line(format!("{regime} (μ = {})", t.n("mu", i)), x, y, k));
        }
    }
    let ok: Vec<usize> = rows
        .iter()
        .copied()
        .filter(|&i| t.status[i] == "ok" && t.regime[i] == "stable")
        .collect();
    let mu: Vec<f64> = ok.iter().map(|&i| t.n("mu", i)).collect();
    let pp: Vec<f64> = ok.iter().map(|&i| t.n("pp_deg", i)).collect();
    let f: Vec<f64> = ok.iter().map(|&i| t.n("f_peaks_hz", i)).collect();
    let mut amp_series = vec![points("stable trials", mu.clone(), pp.clone(), 0)];
    let mut freq_series = vec![points("stable trials", mu.clone(), f.clone(), 1)];
    let mut trend = String::new();
    if mu.len() >= 3 {
        let fa = springwing_signal::fits::linear_fit(&mu, &pp).context("amplitude trend")?;
        let ff = springwing_signal::fits::linear_fit(&mu, &f).context("frequency trend")?;
        ctx.metric("amplitude_slope_deg_per_mu", fa.slope.value)?;
        ctx.metric("frequency_slope_hz_per_mu", ff.slope.value)?;
        ctx.metric("amplitude_r_squared", fa.gof.r_squared)?;
        amp_series.push(line(
            format!("linear fit ({:.1}°/unit μ)", fa.slope.value),
            mu.clone(),
            mu.iter().map(|&m| fa.eval(m)).collect(),
            7,
        ));
        freq_series.push(line(
            format!("linear fit ({:.3} Hz/unit μ)", ff.slope.value),
            mu.clone(),
            mu.iter().map(|&m| ff.eval(m)).collect(),
            7,
        ));
        trend = format!(
            " Linear trends: amplitude {:.1}° per unit μ (R² = {:.2}), frequency {:+.3} Hz per unit μ.",
            fa.slope.value, fa.gof.r_squared, ff.slope.value
        );
    }
    // The μ threshold: the lowest μ with a stable oscillation, bracketed by the highest below it without.
    let first_stable = rows.iter().copied().find(|&i| t.regime[i] == "stable");
    let threshold = first_stable.map(|i| {
        let hi = t.n("mu", i);
        let lo = rows
            .iter()
            .copied()
            .filter(|&j| t.n("mu", j) < hi)
            .map(|j| t.n("mu", j))
            .fold(f64::NAN, f64::max);
        (lo, hi)
    });
    if let Some((lo, hi)) = threshold {
        ctx.metric("mu_threshold_upper", hi)?;
        ctx.metric("mu_threshold_lower", lo)?;
    }
    let regimes: Vec<String> = rows
        .iter()
        .map(|&i| format!("μ = {}: {}", t.n("mu", i), t.regime[i]))
        .collect();
    let all_mu: Vec<f64> = rows.iter().map(|&i| t.n("mu", i)).collect();
    let all_regime: Vec<Regime> = rows.iter().map(|&i| regime_of(&t.regime[i])).collect();
    // the thesis's own model at the same rig and μ: which way does it say the frequency goes?
    let model: Vec<(f64, f64, f64)> = ok
        .iter()
        .map(|&i| {
            let (a, f) = ch3_model(&t, i, t.n("inertia", i));
            (t.n("mu", i), a, f)
        })
        .filter(|m| m.2.is_finite())
        .collect();
    let model_slope = slope_of(
        &model.iter().map(|m| m.0).collect::<Vec<_>>(),
        &model.iter().map(|m| m.2).collect::<Vec<_>>(),
    );
    let mut freq = osc::findings::falls_with(&mu, &f, "frequency vs μ");
    if model_slope > 0.0 && !freq.holds {
        freq.detail.push_str(&format!(
            ". The thesis contradicts itself here: its dSA law (Eq 3.15) adds the stiffness μ r3² (1 − κ²) ω² / |κ r3² − ω² + i r3 (1 + κ) ω|² > 0, which grows with μ, so its own model (Eq 3.25 with Eq 3.15) at these k, I, Γ, r3, κ and μ gives the frequency rising with μ ({model_slope:+.3} Hz per unit μ: {})",
            model
                .iter()
                .map(|m| format!("μ = {}: {:.2} Hz", m.0, m.2))
                .collect::<Vec<_>>()
                .join(", ")
        ));
    }
    let found = [
        finding(
            "Figure 3.9",
            "With μ too low the perturbation decays; at a borderline μ the robot oscillates for a few periods and then decays; above it the oscillation is stable",
            "§3.3.2, Fig 3.9a",
            osc::findings::regimes_ordered_by_mu(&all_mu, &all_regime),
        ),
        finding(
            "Figure 3.9",
            "The amplitude of oscillation increases with μ (a roughly linear relationship)",
            "§3.3.2, Fig 3.9b",
            osc::findings::amplitude_rises_linearly_with_mu(&mu, &pp, 0.9),
        ),
        finding(
            "Figure 3.9",
            "The frequency decreases slightly with increasing μ",
            "§3.3.2, Fig 3.9b",
            freq,
        ),
    ];
    evidence::write_findings(ctx, &found)?;
    let verdicts =
        springwing_figures::caption::verdicts(found.iter().map(|f| (f.finding.as_str(), f.holds)));
    let svg = grid_svg(vec![
        (
            "a".into(),
            Box::new(chart("time (s)", "wing angle (deg)", traces)),
        ),
        (
            "b".into(),
            Box::new(chart("μ", "peak-to-peak amplitude (deg)", amp_series)),
        ),
        (
            "c".into(),
            Box::new(chart("μ", "frequency (Hz)", freq_series)),
        ),
    ])?;
    figure::publish(
        ctx,
        "Figure 3.9",
        "Experimental control of amplitude and frequency",
        &format!(
            "dSA-controlled roboflapper (k = 0.416 N m/rad, I = 1.96 × 10⁻³ kg m², r#sub[3] = 35 s⁻¹, κ = 0.5), started by a 0.1 N m, 0.1 s torque pulse. (a) one trial of each regime; (b, c) steady peak-to-peak amplitude and frequency (from peak spacing, last quarter of each run) against μ for the stable runs. {RULE} Outcomes: {}. The μ levels, pulse and durations are our choices (the thesis gives none).{trend} Tested findings: {verdicts}.{}",
            regimes.join(", "),
            t.failures("ch3_mu_sweep")
        ),
        t.source.clone(),
        &svg,
        t.table(&rows),
    )
}

pub fn fig3_10() -> Stage {
    tested_fig_stage("fig3_10", run_fig3_10)
}

fn run_fig3_10(ctx: &Ctx, _: &Ch34Analysis) -> Result<()> {
    let t = Trials::read(ctx)?;
    let rows = t.of("ch3_inertia");
    let change: Vec<usize> = rows
        .iter()
        .copied()
        .filter(|&i| t.n("t_change_s", i).is_finite())
        .collect();
    let mut sweep: Vec<usize> = rows
        .iter()
        .copied()
        .filter(|&i| !t.n("t_change_s", i).is_finite())
        .collect();
    sweep.sort_by(|&a, &b| t.n("inertia", a).total_cmp(&t.n("inertia", b)));
    let mut panels_: Panels = Vec::new();
    let mut text = String::new();
    if let Some(&i) = change.first() {
        let (x, y, _) = t.trace(i);
        let (ct, cpp, cf) = t.cyc(i);
        let ts = t.n("t_change_s", i);
        panels_.push((
            "a".to_string(),
            Box::new(chart(
                "time (s)",
                "wing angle (deg)",
                vec![line(format!("inertia change at t* = {ts} s"), x, y, 0)],
            )),
        ));
        panels_.push((
            "a (cycles)".to_string(),
            Box::new(chart(
                "time (s)",
                "amplitude (deg) / frequency (Hz × 10)",
                vec![
                    points("peak-to-peak amplitude", ct.clone(), cpp, 0),
                    points(
                        "frequency × 10",
                        ct,
                        cf.iter().map(|v| v * 10.0).collect(),
                        1,
                    ),
                ],
            )),
        ));
        let (b_pp, b_f, a_pp, a_f) = (
            t.n("before_pp_deg", i),
            t.n("before_f_hz", i),
            t.n("after_pp_deg", i),
            t.n("after_f_hz", i),
        );
        ctx.metric("before_pp_deg", b_pp)?;
        ctx.metric("after_pp_deg", a_pp)?;
        ctx.metric("before_f_hz", b_f)?;
        ctx.metric("after_f_hz", a_f)?;
        ctx.metric("amp_freq_product_ratio", (a_pp * a_f) / (b_pp * b_f))?;
        text = format!(
            " Before t#super[\\*]: {b_pp:.1}° at {b_f:.3} Hz; after: {a_pp:.1}° at {a_f:.3} Hz; amplitude × frequency changes by a factor {:.3}.",
            (a_pp * a_f) / (b_pp * b_f)
        );
    }
    let ok: Vec<usize> = sweep
        .iter()
        .copied()
        .filter(|&i| t.status[i] == "ok" && t.n("pp_deg", i).is_finite())
        .collect();
    let inertia: Vec<f64> = ok.iter().map(|&i| t.n("inertia", i) * 1e3).collect();
    let pp: Vec<f64> = ok.iter().map(|&i| t.n("pp_deg", i)).collect();
    let f: Vec<f64> = ok.iter().map(|&i| t.n("f_peaks_hz", i)).collect();
    let prod: Vec<f64> = pp.iter().zip(&f).map(|(a, b)| a * b).collect();
    if !prod.is_empty() {
        let (m, sd) = osc::mean_sd(&prod);
        ctx.metric("sweep_amp_freq_product_cv", sd / m)?;
        text.push_str(&if prod.len() > 1 {
            format!(" Across the {} inertias the product amplitude × frequency is {m:.1} ± {sd:.1} deg Hz (mean ± sd).", prod.len())
        } else {
            format!(" At the one inertia of the sweep the product amplitude × frequency is {m:.1} deg Hz (one value: no spread).")
        });
    }
    panels_.push((
        "b".to_string(),
        Box::new(chart(
            "inertia (10⁻³ kg m²)",
            "amplitude (deg) / frequency (Hz × 10)",
            vec![
                points("peak-to-peak amplitude", inertia.clone(), pp, 0),
                points(
                    "frequency × 10",
                    inertia.clone(),
                    f.iter().map(|v| v * 10.0).collect(),
                    1,
                ),
                points(
                    "amplitude × frequency / 10",
                    inertia,
                    prod.iter().map(|v| v / 10.0).collect(),
                    2,
                ),
            ],
        )),
    ));
    let mut found = Vec::new();
    if let Some(&i) = change.first() {
        let mut step = osc::findings::higher_amplitude_lower_frequency(
            (t.n("before_pp_deg", i), t.n("before_f_hz", i)),
            (t.n("after_pp_deg", i), t.n("after_f_hz", i)),
        );
        // the thesis's own model at the inertias before and after t*
        let (i0, i1) = (t.n("inertia", i), t.n("inertia_after", i));
        let ((a0, f0), (a1, f1)) = (ch3_model(&t, i, i0), ch3_model(&t, i, i1));
        if !step.holds && a1 < a0 {
            let (k, r3, ka) = (t.n("stiffness", i), t.n("r3", i), t.n("kappa", i));
            let mu_c = |ii: f64| ii * (1.0 + ka) / (1.0 - ka) * (ka * r3 * r3 - k / ii);
            step.detail.push_str(&format!(
                ". The thesis contradicts itself at the stated κ and fixed μ = {}: by Eq 3.25 with Eq 3.15 the Hopf threshold (Eq 3.31) μ_c = I (1 + κ)/(1 − κ) (κ r3² − k/I) rises from {:.2} to {:.2} with the added inertia, so its own model gives the amplitude falling (I = {:.2}e-3: {a0:.1}° at {f0:.2} Hz, I = {:.2}e-3: {a1:.1}°{})",
                t.n("mu", i),
                mu_c(i0),
                mu_c(i1),
                i0 * 1e3,
                i1 * 1e3,
                if f1.is_finite() { format!(" at {f1:.2} Hz") } else { ", no oscillation".into() }
            ));
        }
        found.push(finding(
            "Figure 3.10",
            "As soon as the inertia changes at t = t*, the asynchronous flapper adjusts to the new loads, increasing in amplitude and decreasing in frequency",
            "§3.3.2, Fig 3.10a",
            step,
        ));
    }
    // every inertia of the sweep: one without oscillation has amplitude 0
    let all_i: Vec<f64> = sweep.iter().map(|&i| t.n("inertia", i)).collect();
    let all_pp: Vec<f64> = sweep
        .iter()
        .map(|&i| {
            let v = t.n("pp_deg", i);
            if v.is_finite() { v } else { 0.0 }
        })
        .collect();
    let all_f: Vec<f64> = sweep.iter().map(|&i| t.n("f_peaks_hz", i)).collect();
    let mut trend = osc::findings::inertia_trend(&all_i, &all_pp, &all_f);
    // the thesis's own model at the same rig, r3, κ and μ
    let model: Vec<(f64, f64, f64)> = sweep
        .iter()
        .map(|&i| {
            let (a, f) = ch3_model(&t, i, t.n("inertia", i));
            (t.n("inertia", i), a, f)
        })
        .collect();
    let model_amp_slope = slope_of(
        &model.iter().map(|m| m.0).collect::<Vec<_>>(),
        &model.iter().map(|m| m.1).collect::<Vec<_>>(),
    );
    let contradiction = if model_amp_slope < 0.0 {
        let row = sweep.first().copied();
        let mu_c: Vec<String> = sweep
            .iter()
            .map(|&i| {
                let (ii, k, r3, ka) = (
                    t.n("inertia", i),
                    t.n("stiffness", i),
                    t.n("r3", i),
                    t.n("kappa", i),
                );
                format!(
                    "{:.2}",
                    ii * (1.0 + ka) / (1.0 - ka) * (ka * r3 * r3 - k / ii)
                )
            })
            .collect();
        format!(
            ". The thesis contradicts itself at the stated κ and fixed μ{}: by Eq 3.25 with Eq 3.15 the Hopf threshold (Eq 3.31) μ_c = I (1 + κ)/(1 − κ) (κ r3² − k/I) rises with I ({}), so its own model gives the amplitude falling with inertia ({})",
            row.map_or(String::new(), |i| format!(" = {}", t.n("mu", i))),
            mu_c.join(", "),
            model
                .iter()
                .map(|m| match m.2.is_finite() {
                    true => format!("I = {:.2}e-3: {:.1}° at {:.2} Hz", m.0 * 1e3, m.1, m.2),
                    false => format!("I = {:.2}e-3: {:.1}°, no oscillation", m.0 * 1e3, m.1),
                })
                .collect::<Vec<_>>()
                .join(", ")
        )
    } else {
        String::new()
    };
    if !trend.holds {
        trend.detail.push_str(&contradiction);
    }
    found.push(finding(
        "Figure 3.10",
        "Increasing inertia decreases the frequency and increases the amplitude of the wingbeat",
        "§3.3.2, Fig 3.10b",
        trend,
    ));
    let osc_pp: Vec<f64> = all_pp.iter().copied().filter(|v| *v > 0.0).collect();
    let osc_f: Vec<f64> = all_pp
        .iter()
        .zip(&all_f)
        .filter(|(p, _)| **p > 0.0)
        .map(|(_, f)| *f)
        .collect();
    let mut product = osc::findings::product_roughly_constant(&osc_pp, &osc_f, 0.1);
    if osc_pp.len() < all_pp.len() {
        product.holds = false;
        product.detail.push_str(&format!(
            "; {} of the {} inertias do not oscillate",
            all_pp.len() - osc_pp.len(),
            all_pp.len()
        ));
    }
    if !product.holds {
        product.detail.push_str(&contradiction);
    }
    found.push(finding(
        "Figure 3.10",
        "The product of amplitude and frequency remains roughly constant as inertia increases",
        "§3.3.2, Fig 3.10b",
        product,
    ));
    evidence::write_findings(ctx, &found)?;
    text.push_str(&format!(
        " Tested findings: {}.",
        springwing_figures::caption::verdicts(found.iter().map(|f| (f.finding.as_str(), f.holds)))
    ));
    let svg = grid_svg(panels_)?;
    let mut all = change.clone();
    all.extend(&sweep);
    figure::publish(
        ctx,
        "Figure 3.10",
        "Adaptation to changes in natural frequency",
        &format!(
            "(a) dSA roboflapper (μ = 5) with mass added to the inertia plate at t#super[\\*] (angular momentum conserved): wing angle, and each cycle's peak-to-peak amplitude and frequency; (b) steady amplitude, frequency and their product at each inertia of the sweep (same μ, r#sub[3], κ). Inertias, added mass, μ and t#super[\\*] are not in the thesis and were chosen (see the protocol).{text}{}",
            t.failures("ch3_inertia")
        ),
        t.source.clone(),
        &svg,
        t.table(&all),
    )
}

pub fn fig3_11() -> Stage {
    tested_fig_stage("fig3_11", run_fig3_11)
}

fn run_fig3_11(ctx: &Ctx, _: &Ch34Analysis) -> Result<()> {
    let t = Trials::read(ctx)?;
    let rows = t.of("ch3_collision");
    let mut series = Vec::new();
    let mut text = Vec::new();
    for (k, &i) in rows.iter().enumerate() {
        let (x, y, _) = t.trace(i);
        let label = if t.controller[i] == "sync" {
            "synchronous forcing"
        } else {
            "dSA"
        };
        series.push(line(
            label,
            x,
            y,
            if t.controller[i] == "sync" { 7 } else { k },
        ));
        let stop = t.n("stop_periods", i);
        let stop_txt = if stop.is_infinite() {
            "does not stop while the obstacle is in place".to_string()
        } else if stop.is_nan() {
            "stop time not measured (no steady oscillation before the collision)".to_string()
        } else {
            format!("stops {stop:.2} periods after the collision")
        };
        let which = if t.controller[i] == "sync" {
            "sync"
        } else {
            "dsa"
        };
        ctx.metric(&format!("{which}_stopped"), stop.is_finite())?;
        if stop.is_finite() {
            ctx.metric(&format!("{which}_stop_periods"), stop)?;
        }
        if which == "dsa" {
            ctx.metric(
                "dsa_restart_amplitude_ratio",
                t.n("after_pp_deg", i) / t.n("before_pp_deg", i),
            )?;
            ctx.metric(
                "dsa_restart_frequency_ratio",
                t.n("after_f_hz", i) / t.n("before_f_hz", i),
            )?;
        }
        text.push(format!(
            "{label}: {stop_txt}; before {:.1}° at {:.3} Hz, after the restart {:.1}° at {:.3} Hz",
            t.n("before_pp_deg", i),
            t.n("before_f_hz", i),
            t.n("after_pp_deg", i),
            t.n("after_f_hz", i)
        ));
    }
    let dsa = rows.iter().copied().find(|&i| t.controller[i] != "sync");
    let sync = rows.iter().copied().find(|&i| t.controller[i] == "sync");
    let mut found = Vec::new();
    if let Some(i) = dsa {
        found.push(finding(
            "Figure 3.11",
            "When a post collides with an obstacle the system stops almost immediately, well within a single period",
            "§3.3.2, Fig 3.11",
            osc::findings::stops_within(t.n("stop_periods", i), 1.0),
        ));
        found.push(finding(
            "Figure 3.11",
            "Very shortly after the angular velocity is reduced to zero the dSA feedback goes to zero, while a synchronous actuator continues to apply torque to the stopped wing",
            "§3.3.2, Fig 3.11",
            osc::findings::dsa_releases_sync_keeps_pushing(
                (t.n("torque_range_before", i), t.n("torque_range_held", i)),
                sync.map(|j| (t.n("torque_range_before", j), t.n("torque_range_held", j))),
                0.1,
            ),
        ));
        found.push(finding(
            "Figure 3.11",
            "As soon as the system is perturbed again, clear of the obstacle, it resumes flapping at the same amplitude and frequency",
            "§3.3.2, Fig 3.11",
            osc::findings::resumes_same_motion(
                (t.n("before_pp_deg", i), t.n("before_f_hz", i)),
                (t.n("after_pp_deg", i), t.n("after_f_hz", i)),
                0.05,
            ),
        ));
    }
    evidence::write_findings(ctx, &found)?;
    text.push(format!(
        "tested findings: {}",
        springwing_figures::caption::verdicts(found.iter().map(|f| (f.finding.as_str(), f.holds)))
    ));
    let svg = svg(chart("time (s)", "wing angle (deg)", series))?;
    figure::publish(
        ctx,
        "Figure 3.11",
        "Adaptation to collisions",
        &format!(
            "Wing angle of the dSA roboflapper (μ = 5) whose post meets a rigid stop slid in at +20° behind it after t#super[\\*] (so the spring holds it against the stop), until the stop is removed and the released wing restarts; grey: the synchronous drive (0.1 N m at 2.3 Hz) against the same stop. The protocol (data/protocols/ch3_collision.toml) gives the obstacle and its timing. Stop time = first time after t#super[\\*] from which the wing stays within 1° over every half-period window until the stop is removed, in periods of the oscillation before t#super[\\*]. {}. Obstacle, timings and the synchronous drive are our choices (not in the thesis).{}",
            text.join("; "),
            t.failures("ch3_collision")
        ),
        t.source.clone(),
        &svg,
        t.table(&rows),
    )
}

pub fn fig3_12c() -> Stage {
    fig_stage("fig3_12c", run_fig3_12c)
}

fn run_fig3_12c(ctx: &Ctx, _: &Ch34Analysis) -> Result<()> {
    let t = Trials::read(ctx)?;
    let rows = t.of("robobee_dsa");
    let mut p: Panels = Vec::new();
    let mut text = Vec::new();
    for &i in &rows {
        let (x, y, _) = t.trace(i);
        let mh = t.n("mu_hat", i);
        p.push((
            format!("{} (μ̂ = {:.1e} s⁻²): {}", t.trial[i], mh, t.regime[i]),
            Box::new(chart(
                "time (s)",
                "wing angle (deg)",
                vec![line(t.trial[i].clone(), x, y, 0)],
            )),
        ));
        let (pp, f) = (t.n("pp_deg", i), t.n("f_peaks_hz", i));
        text.push(if pp.is_finite() && f.is_finite() {
            format!(
                "{}: {}, {pp:.1}° peak-to-peak at {f:.1} Hz",
                t.trial[i], t.regime[i]
            )
        } else {
            format!(
                "{}: {}, no steady oscillation to measure",
                t.trial[i], t.regime[i]
            )
        });
        if t.trial[i] == "mu_high" {
            ctx.metric("mu_high_pp_deg", t.n("pp_deg", i))?;
            ctx.metric("mu_high_f_hz", t.n("f_peaks_hz", i))?;
        }
    }
    if p.is_empty() {
        p.push((
            "no robobee_dsa trials".into(),
            Box::new(chart("time (s)", "wing angle (deg)", vec![])),
        ));
    }
    let svg = grid_svg(p)?;
    figure::publish(
        ctx,
        "Figure 3.12c",
        "Asynchronous robobee below and above the μ threshold",
        &format!(
            "Robobee wing under dSA control (Table D.3 rig, r#sub[3] = 2π·225 rad/s, κ = 0.5) perturbed by a vortex ring at 0.3 s; wing angle from the displacement sensor through the controller's linearised calibration and the transmission ratio. μ values are our choices around the scaled Eq 3.31 threshold. {}. {RULE}{}",
            text.join("; "),
            t.failures("robobee_dsa")
        ),
        t.source.clone(),
        &svg,
        t.table(&rows),
    )
}

pub fn fig4_3ef() -> Stage {
    tested_fig_stage("fig4_3ef", run_fig4_3ef)
}

fn run_fig4_3ef(ctx: &Ctx, p: &Ch34Analysis) -> Result<()> {
    let t = Trials::read(ctx)?;
    let rows = t.of("ch4_grid");
    let uniq = |k: &str| {
        let mut u: Vec<f64> = rows
            .iter()
            .map(|&i| t.n(k, i))
            .filter(|v| v.is_finite())
            .collect();
        u.sort_by(|a, b| a.total_cmp(b));
        u.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
        u
    };
    let (kr, tt) = (uniq("kr"), uniq("t0_over_tn"));
    if kr.is_empty() || tt.is_empty() {
        return Err(anyhow!(
            "no analysable ch4_grid trials (every trial lacks K_r or t0/T_n)"
        ));
    }
    let mut power = vec![vec![f64::NAN; kr.len()]; tt.len()];
    let mut freq = power.clone();
    for &i in &rows {
        let (Some(ix), Some(iy)) = (
            kr.iter().position(|&v| (v - t.n("kr", i)).abs() < 1e-9),
            tt.iter()
                .position(|&v| (v - t.n("t0_over_tn", i)).abs() < 1e-9),
        ) else {
            continue;
        };
        if t.status[i] == "ok" && t.regime[i] == "oscillating" {
            power[iy][ix] = t.n("power_w", i) * 1e3;
            freq[iy][ix] = t.n("f_fft_hz", i) / t.n("f_s_hz", i);
        }
    }
    let no_osc: Vec<String> = rows
        .iter()
        .filter(|&&i| t.regime[i] == "no oscillation")
        .map(|&i| {
            format!(
                "(K_r {:.2}, t0/T_n {:.3})",
                t.n("kr", i),
                t.n("t0_over_tn", i)
            )
        })
        .collect();
    let failed = rows.iter().filter(|&&i| t.status[i] != "ok").count();
    ctx.metric("cells", rows.len())?;
    ctx.metric("cells_no_oscillation", no_osc.len())?;
    ctx.metric("cells_failed", failed)?;
    // Largest t0/T_n at K_r = 0 that still oscillates (the thesis: fails above ≈ 0.3).
    let k0 = rows
        .iter()
        .copied()
        .filter(|&i| t.n("kr", i).abs() < 1e-9 && t.regime[i] == "oscillating")
        .map(|i| t.n("t0_over_tn", i))
        .fold(f64::NAN, f64::max);
    ctx.metric("kr0_max_oscillating_t0_over_tn", k0)?;
    if let Some(&i) = rows.first() {
        // Eq 4.3 from the trials' stated stiffness and inertia
        ctx.metric(
            "t_n_s",
            std::f64::consts::TAU * (t.n("inertia", i) / t.n("stiffness", i)).sqrt(),
        )?;
    }
    let k0_rows: Vec<usize> = rows
        .iter()
        .copied()
        .filter(|&i| t.n("kr", i).abs() < 1e-9 && t.status[i] == "ok")
        .collect();
    let cells: Vec<osc::findings::GridCell> = rows
        .iter()
        .filter(|&&i| t.status[i] == "ok")
        .map(|&i| osc::findings::GridCell {
            kr: t.n("kr", i),
            power: if t.regime[i] == "oscillating" {
                t.n("power_w", i)
            } else {
                f64::NAN
            },
            f_over_fs: t.n("f_fft_hz", i) / t.n("f_s_hz", i),
        })
        .collect();
    let found = [
        finding(
            "Figure 4.3e–f",
            "At low K_r and high t0/T_n emergent asynchronous wingbeats were not produced due to system friction: at K_r = 0 the robot fails to oscillate when t0/T_n exceeds about 0.3",
            "§4.6.1, Fig 4.3 caption",
            osc::findings::async_cutoff(
                &k0_rows
                    .iter()
                    .map(|&i| t.n("t0_over_tn", i))
                    .collect::<Vec<_>>(),
                &k0_rows
                    .iter()
                    .map(|&i| t.regime[i] == "oscillating")
                    .collect::<Vec<_>>(),
                0.3,
                0.1,
            ),
        ),
        finding(
            "Figure 4.3e–f",
            "Qualitatively similar to the simulation: high-power flapping at both extremes of K_r, and at intermediate K_r significant power only along a bridge where the emergent frequency equals the synchronous drive",
            "§4.6.1, Fig 4.3 caption",
            osc::findings::regimes_and_bridge(&cells, 0.5, (0.2, 0.8), p.entrain_tol),
        ),
    ];
    evidence::write_findings(ctx, &found)?;
    let verdicts =
        springwing_figures::caption::verdicts(found.iter().map(|f| (f.finding.as_str(), f.holds)));
    let hm = |z: Vec<Vec<f64>>, label: &str| Heatmap {
        x: kr.clone(),
        y: tt.clone(),
        z,
        x_label: "K_r".into(),
        y_label: "t0/T_n".into(),
        z_label: label.into(),
        missing_label: Some("no oscillation / failed".into()),
        ..Default::default()
    };
    let a = hm(power, "cycle-averaged power (mW)");
    let b = hm(freq, "f / f_s");
    let svg = grid_svg(vec![("e".into(), Box::new(a)), ("f".into(), Box::new(b))])?;
    let data = t.table(&rows);
    figure::publish(
        ctx,
        "Figure 4.3e–f",
        "Synchronous–asynchronous parameter sweep on the roboflapper",
        &format!(
            "Roboflapper (Table D.2) under the combined law K#sub[r] F#sub[s] sin(2π f#sub[s] t) − (1 − K#sub[r]) A·dSA(θ̇), one 30 s trial per cell of the {}×{} grid (K#sub[r] linear, t0/T#sub[n] log-spaced; spacing and gains are our choices, see the protocol). Per cell, from the last {} s: (e) cycle-averaged power ∮τ dθ over the whole cycles divided by their duration (τ = commanded torque), (f) FFT-peak frequency over f#sub[s]. Grey cells: no oscillation (fewer than 3 cycles of ≥ 2° peak-to-peak in the window: {} cells) or failed analysis ({failed} cells, reasons in the data table). At K#sub[r] = 0 {} (thesis: oscillation fails above ≈ 0.3 “due to system friction”; the unmeasured friction is calibrated on that observation and the unstated asynchronous gain is force-tuned so that the best K#sub[r] = 0 amplitude equals the K#sub[r] = 1 one, App D.1.5; see the protocol). Tested findings: {verdicts}.",
            kr.len(),
            tt.len(),
            p.grid_window_s,
            no_osc.len(),
            if k0.is_finite() {
                format!("the largest oscillating t0/T#sub[n] is {k0:.3}")
            } else {
                "no cell oscillates".to_string()
            }
        ),
        t.source.clone(),
        &svg,
        data,
    )
}

/// Amplitude and instantaneous frequency (cycles) vs time with K_r, one panel pair per trial.
fn transition_panels(
    t: &Trials,
    rows: &[usize],
    label: &dyn Fn(usize) -> String,
    zoom: Option<f64>,
) -> Result<Panels> {
    let mut out: Panels = Vec::new();
    for &i in rows {
        let (x, y, k) = t.trace(i);
        let (ct, cpp, cf) = t.cyc(i);
        let fsm = moving_average(&cf, 5)?;
        let mut s = vec![line("wing angle (deg)", x.clone(), y, 0)];
        let ymax = cpp.iter().copied().fold(10.0, f64::max);
        if k.iter().any(|v| v.is_finite()) {
            s.push(Series {
                label: format!("K_r × {:.0}", ymax / 2.0),
                x: x.clone(),
                y: k.iter().map(|v| v * ymax / 2.0).collect(),
                style: SeriesStyle::Dashed,
                colour: Some(7),
            });
        }
        let mut a = chart("time (s)", "wing angle (deg)", s);
        if let Some(z) = zoom {
            let end = x.last().copied().unwrap_or(1.0);
            a.x_range = Some((end - z, end));
        }
        out.push((format!("{}: wing angle, K_r", label(i)), Box::new(a)));
        let f_s = t.n("f_s_hz", i);
        let mut s2 = vec![
            points("peak-to-peak amplitude (deg)", ct.clone(), cpp, 0),
            line("frequency (Hz, 5-cycle mean)", ct.clone(), fsm, 1),
        ];
        if f_s.is_finite() {
            s2.push(Series {
                label: format!("f_s = {f_s:.1} Hz"),
                x: vec![
                    ct.first().copied().unwrap_or(0.0),
                    ct.last().copied().unwrap_or(1.0),
                ],
                y: vec![f_s, f_s],
                style: SeriesStyle::Dashed,
                colour: Some(7),
            });
        }
        out.push((
            format!("{}: amplitude, frequency", label(i)),
            Box::new(chart("time (s)", "amplitude (deg) / frequency (Hz)", s2)),
        ));
    }
    Ok(out)
}

pub fn fig4_6() -> Stage {
    tested_fig_stage("fig4_6", run_fig4_6)
}

fn run_fig4_6(ctx: &Ctx, _: &Ch34Analysis) -> Result<()> {
    let t = Trials::read(ctx)?;
    let mut rows = t.of("ch4_transitions");
    rows.sort_by(|&a, &b| t.n("fs_over_fa", a).total_cmp(&t.n("fs_over_fa", b)));
    let p = transition_panels(
        &t,
        &rows,
        &|i| format!("f_s/f_a = {}", t.n("fs_over_fa", i)),
        None,
    )?;
    if p.is_empty() {
        return Err(anyhow!("no ch4_transitions trials"));
    }
    for &i in &rows {
        let (_, cpp, _) = t.cyc(i);
        let (m, sd) = osc::mean_sd(&cpp);
        ctx.metric(&format!("pp_cv_ratio_{}", t.n("fs_over_fa", i)), sd / m)?;
    }
    // the free asynchronous motion (first K_r = 0 hold) and the synchronous
    // one of the matched trial (§4.6.2: f_a = 3.2 Hz, ~100°, same amplitude)
    if let Some(&i) = rows
        .iter()
        .find(|&&i| (t.n("fs_over_fa", i) - 1.0).abs() < 1e-9)
    {
        ctx.metric("async_f_hz_matched", t.n("async_first_f_hz", i))?;
        ctx.metric("async_pp_deg_matched", t.n("async_first_pp_deg", i))?;
        ctx.metric("sync_pp_deg_matched", t.n("sync_pp_deg", i))?;
    }
    let first_last: Vec<(f64, f64, f64)> = rows
        .iter()
        .map(|&i| {
            (
                t.n("fs_over_fa", i),
                t.n("async_first_pp_deg", i),
                t.n("async_last_pp_deg", i),
            )
        })
        .collect();
    let fluct: Vec<(f64, f64)> = rows
        .iter()
        .map(|&i| (t.n("fs_over_fa", i), t.n("transitions_fluct", i)))
        .collect();
    let found = [
        finding(
            "Figure 4.6",
            "Transitions across the parameter space are robust and reversible",
            "§4.6.2, Fig 4.6",
            osc::findings::transitions_reversible(&first_last, 0.05),
        ),
        finding(
            "Figure 4.6",
            "Smooth transitions occur only when the synchronous and emergent asynchronous frequencies are matched; in all other cases, including nearly matched, there is interference",
            "§4.6.2, Fig 4.6 caption",
            osc::findings::smooth_only_when_matched(
                &fluct,
                springwing_metrics::transition::SMOOTH_FLUCTUATION,
                springwing_metrics::transition::FLUCTUATING,
            ),
        ),
    ];
    evidence::write_findings(ctx, &found)?;
    let verdicts =
        springwing_figures::caption::verdicts(found.iter().map(|f| (f.finding.as_str(), f.holds)));
    let svg = grid_svg(p)?;
    figure::publish(
        ctx,
        "Figure 4.6",
        "Reversible transitions across the synchronous–asynchronous bridge",
        &format!(
            "Roboflapper with K#sub[r] ramped between 0 (asynchronous) and 1 (synchronous) while running, one row per f#sub[s]/f#sub[a]: wing angle with the K#sub[r] schedule (dashed, scaled), and each cycle's peak-to-peak amplitude and frequency (5-cycle moving mean) with f#sub[s]. f#sub[a] = 3.2 Hz nominal; holds and ramps of 3 s; t0/T#sub[n], the asynchronous gain and F#sub[s] come from the virtual experimenter's calibration to a free 106° at 3.2 Hz (data/protocols/ch4_transitions.toml), as the thesis's experimenter set them. Tested findings: {verdicts}.{}",
            t.failures("ch4_transitions")
        ),
        t.source.clone(),
        &svg,
        t.table(&rows),
    )
}

pub fn fig_d5() -> Stage {
    tested_fig_stage("fig_d5", run_fig_d5)
}

fn run_fig_d5(ctx: &Ctx, p: &Ch34Analysis) -> Result<()> {
    let t = Trials::read(ctx)?;
    let rows = t.of("ch4_entrainment");
    let mut levels: Vec<f64> = rows
        .iter()
        .map(|&i| t.n("level", i))
        .filter(|v| v.is_finite())
        .collect();
    levels.sort_by(|a, b| a.total_cmp(b));
    levels.dedup();
    let (mut fser, mut aser, mut bands_txt) = (Vec::new(), Vec::new(), Vec::new());
    let (mut widths, mut fluct) = (Vec::new(), Vec::new());
    for (k, &lv) in levels.iter().enumerate() {
        let mut r: Vec<usize> = rows
            .iter()
            .copied()
            .filter(|&i| t.n("level", i) == lv)
            .collect();
        r.sort_by(|&a, &b| t.n("f_s_hz", a).total_cmp(&t.n("f_s_hz", b)));
        let fs: Vec<f64> = r.iter().map(|&i| t.n("f_s_hz", i)).collect();
        let f: Vec<f64> = r
            .iter()
            .map(|&i| {
                if t.status[i] == "ok" {
                    t.n("f_fft_hz", i)
                } else {
                    f64::NAN
                }
            })
            .collect();
        let sd: Vec<f64> = r.iter().map(|&i| t.n("pp_sd_deg", i)).collect();
        let locked: Vec<bool> = r.iter().map(|&i| t.n("entrained", i) == 1.0).collect();
        let bands = osc::entrained_bands(&fs, &locked)?;
        let widest = bands
            .iter()
            .copied()
            .max_by(|a, b| (a.1 - a.0).total_cmp(&(b.1 - b.0)));
        if let Some((lo, hi)) = widest {
            ctx.metric(&format!("band_lo_hz_level{lv}"), lo)?;
            ctx.metric(&format!("band_hi_hz_level{lv}"), hi)?;
            let sd0: Vec<f64> = sd
                .iter()
                .map(|v| if v.is_finite() { *v } else { 0.0 })
                .collect();
            fluct.push((
                lv,
                osc::findings::fluctuation_rises_toward_band(&fs, &sd0, (lo, hi), 1.0),
            ));
        }
        widths.push((lv, widest.map_or(0.0, |(a, b)| b - a)));
        bands_txt.push(format!(
            "F#sub[s]#super[\\*]\\/F#sub[s] = {lv}: {}",
            if bands.is_empty() {
                "no entrained point".to_string()
            } else {
                bands
                    .iter()
                    .map(|(a, b)| format!("{a:.3}–{b:.3} Hz"))
                    .collect::<Vec<_>>()
                    .join(", ")
            }
        ));
        fser.push(Series {
            label: format!("F_s*/F_s = {lv}"),
            x: fs.clone(),
            y: f,
            style: SeriesStyle::Points,
            colour: Some(k),
        });
        aser.push(Series {
            label: format!("F_s*/F_s = {lv}"),
            x: fs.clone(),
            y: sd,
            style: SeriesStyle::Points,
            colour: Some(k),
        });
        if let (Some(a), Some(b)) = (fs.first(), fs.last()) {
            if k == 0 {
                fser.push(Series {
                    label: "f = f_s".into(),
                    x: vec![*a, *b],
                    y: vec![*a, *b],
                    style: SeriesStyle::Dashed,
                    colour: Some(7),
                });
            }
        }
    }
    let svg = grid_svg(vec![
        (
            "b".into(),
            Box::new(chart(
                "drive frequency f_s (Hz)",
                "emergent frequency (Hz, FFT peak)",
                fser,
            )),
        ),
        (
            "c".into(),
            Box::new(chart(
                "drive frequency f_s (Hz)",
                "sd of peak-to-peak amplitude (deg)",
                aser,
            )),
        ),
    ])?;
    let mut found = vec![finding(
        "Figure D.5",
        "When the synchronous drive is close enough to the asynchronous frequency the emergent frequency entrains to it (an Arnold tongue, wider at stronger synchronous forcing)",
        "App D.1.5, Fig D.5 caption",
        osc::findings::band_widens(&widths),
    )];
    let all = fluct.iter().all(|(_, o)| o.holds);
    found.push(Finding::new(
        "Figure D.5",
        "The amplitude fluctuations increase as the synchronous frequency approaches the asynchronous frequency, and disappear once the emergent frequency is entrained",
        "App D.1.5, Fig D.5 caption",
        all && !fluct.is_empty(),
        if fluct.is_empty() {
            "not testable on this run: no entrained band".into()
        } else {
            fluct
                .iter()
                .map(|(lv, o)| format!("F_s*/F_s = {lv}: {}", o.detail))
                .collect::<Vec<_>>()
                .join("; ")
        },
    ));
    evidence::write_findings(ctx, &found)?;
    let verdicts =
        springwing_figures::caption::verdicts(found.iter().map(|f| (f.finding.as_str(), f.holds)));
    figure::publish(
        ctx,
        "Figure D.5",
        "Synchronous entrainment of asynchronous oscillations",
        &format!(
            "Roboflapper under full asynchronous forcing plus F#sub[s]#super[\\*] sin(2π f#sub[s] t), three forcing levels. (b) emergent frequency (peak of the Hann-windowed spectrum of the wing angle over the second half of each run) against f#sub[s]; entrained band (periodic, the cycle frequencies' coefficient of variation below {}, at |f/f#sub[s] − 1| ≤ {}, and keeping phase with the drive, at most {} cycles gained or lost on it over the window: our thresholds): {}. (c) amplitude fluctuation, the sd of the cycles' peak-to-peak angles. Run length, f#sub[s] spacing and analysis window are not in the thesis and are our choices. The trace panel (a) is not drawn. Tested findings: {verdicts}.{}",
            p.periodic_cv,
            p.entrain_tol,
            p.lock_slip_cycles,
            bands_txt.join("; "),
            t.failures("ch4_entrainment")
        ),
        t.source.clone(),
        &svg,
        t.table(&rows),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pulses_parse_the_lab_format() {
        assert_eq!(
            pulses("0.5s:0.1Nm:0.1s,13s:0.2Nm:0.05s"),
            vec![(0.5, 0.1, 0.1), (13.0, 0.2, 0.05)]
        );
        assert_eq!(pulses(""), vec![]);
    }
}
