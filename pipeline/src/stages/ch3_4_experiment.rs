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
use springwing_figures::{Heatmap, LineChart, Series, SeriesStyle, panels};
use springwing_ingest::{Trial, read_table};
use springwing_metrics::oscillation::{self as osc, CycleOptions, RegimeOptions};
use springwing_signal::moving_average::moving_average;

use super::figure::{self, Source, data_source};
use crate::stage::{Ctx, Stage};
use crate::table::{self, Col};

const WING: &str = "/roboflapper/wing_encoder";
const TORQUE: &str = "/roboflapper/torque_command";
const KR: &str = "/roboflapper/kr";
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
        }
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
    super::ingest::reads(stage, &EXPERIMENTS)
        .outputs(&["trials.parquet", "cycles.parquet", "traces.parquet"])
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
}

const NUMS: [&str; 22] = [
    "mu",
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
];

/// Wing angle (rad) and time of a trial: encoder for the roboflapper; for the
/// robobee the sensor voltage through the linearised calibration the
/// controller uses (twin parameters in the metadata) times the transmission.
fn wing_angle(trial: &Trial) -> Result<(Vec<f64>, Vec<f64>)> {
    if let Ok(ch) = trial.channel(WING) {
        return Ok((ch.time_s(), ch.values.clone()));
    }
    let ch = trial.channel(BEE)?;
    let g = |k: &str| trial.param_f64(&format!("twin.{k}"));
    let (vp, gp, g0, tr) = (
        g("sensor_peak_volts")?,
        g("sensor_peak_gap")?,
        g("sensor_standoff")?,
        g("transmission")?,
    );
    let curve = |x: f64| {
        let gap = (g0 + x).max(0.0);
        vp * (gap / gp) * (1.0 - gap / gp).exp()
    };
    let (v0, slope) = (curve(0.0), (curve(1e-6) - curve(-1e-6)) / 2e-6);
    Ok((
        ch.time_s(),
        ch.values.iter().map(|v| tr * (v - v0) / slope).collect(),
    ))
}

fn opt(trial: &Trial, k: &str) -> f64 {
    trial.param_f64(k).unwrap_or(f64::NAN)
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
    let set = |row: &mut Row, k: &'static str, v: f64| {
        row.num.insert(k, v);
    };
    let keys: [(&'static str, &str); 10] = [
        ("mu", "mu"),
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
        set(&mut row, k, opt(trial, meta));
    }
    let (t, x) = wing_angle(trial)?;
    let dur = *t.last().ok_or_else(|| anyhow!("empty wing channel"))?;
    set(&mut row, "duration_s", dur);
    let is_bee = trial.rig == "robobee";
    let f_max = if is_bee { 400.0 } else { 15.0 };
    let min_pp = p.min_pp_deg.to_radians();
    let cyc = osc::cycles(&t, &x, &CycleOptions { f_max, min_pp })?;
    // Decimated trace for the figures (wing angle in degrees and K_r where logged).
    let fs = (t.len() - 1) as f64 / dur.max(1e-9);
    let rate = if is_bee {
        p.trace_rate_hz * 20.0
    } else {
        p.trace_rate_hz
    };
    let step = ((fs / rate).round() as usize).max(1);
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
    // The perturbation ends before this time; cycles before it are not the robot's own.
    let t_start = match trial.experiment.as_str() {
        "robobee_dsa" => 0.35,
        _ => 0.6,
    };
    let ro = RegimeOptions {
        min_pp,
        min_cycles: p.min_cycles,
        tail_fraction: p.tail_fraction,
        sustain_ratio: p.sustain_ratio,
    };
    let deg = |v: f64| v.to_degrees();
    match trial.experiment.as_str() {
        "ch4_grid" | "ch4_entrainment" => {
            let w = if dur >= 2.0 * p.grid_window_s {
                p.grid_window_s
            } else {
                dur / 2.0
            };
            let s = osc::steady(&cyc, dur - w, dur + 1.0, min_pp);
            let i0 = t.partition_point(|&v| v < dur - w);
            set(&mut row, "pp_deg", deg(s.pp_mean));
            set(&mut row, "pp_sd_deg", deg(s.pp_sd));
            set(&mut row, "f_peaks_hz", s.f_mean);
            if s.cycles < p.min_cycles {
                row.regime = "no oscillation".into();
            } else {
                row.regime = "oscillating".into();
                set(
                    &mut row,
                    "f_fft_hz",
                    osc::fft_peak_frequency(&x[i0..], fs, 0.3, 10.0)?,
                );
                let torque = trial.channel(TORQUE)?;
                if torque.len() == x.len() {
                    set(
                        &mut row,
                        "power_w",
                        osc::cycle_power(&t, &x, &torque.values, dur - w)?.0,
                    );
                } else {
                    row.status = format!("torque has {} samples, angle {}", torque.len(), x.len());
                }
            }
        }
        "ch4_transitions" | "robobee_transitions" => {
            let s = osc::steady(&cyc, t_start, dur + 1.0, min_pp);
            set(&mut row, "pp_deg", deg(s.pp_mean));
            set(&mut row, "f_peaks_hz", s.f_mean);
            row.regime = if s.cycles >= p.min_cycles {
                "oscillating".into()
            } else {
                "no oscillation".into()
            };
        }
        _ => {
            // Ch3: regime, steady amplitude/frequency over the final quarter,
            // before/after an inertia change or a collision.
            let t_tail = dur - p.tail_fraction * (dur - t_start);
            let regime = osc::classify(&cyc, t_start, dur, &ro);
            row.regime = regime.as_str().into();
            let change = opt(trial, "inertia_change_s");
            let insert = opt(trial, "obstacle_insert_s");
            let (a, b) = if change.is_finite() {
                (change, change)
            } else if insert.is_finite() {
                (insert, opt(trial, "obstacle_remove_s"))
            } else {
                (f64::NAN, f64::NAN)
            };
            if a.is_finite() {
                set(&mut row, "t_event_s", a);
                let before = osc::steady(&cyc, 0.5 * a, a, min_pp);
                set(&mut row, "before_pp_deg", deg(before.pp_mean));
                set(&mut row, "before_f_hz", before.f_mean);
                // After: the second half of what follows the event (or the restart pulse).
                let restart = trial
                    .metadata
                    .get("pulses")
                    .and_then(|s| last_pulse_time(s))
                    .filter(|&v| v > b)
                    .unwrap_or(b);
                let after = osc::steady(&cyc, restart + 0.5 * (dur - restart), dur + 1.0, min_pp);
                set(&mut row, "after_pp_deg", deg(after.pp_mean));
                set(&mut row, "after_f_hz", after.f_mean);
                if insert.is_finite() && before.f_mean.is_finite() {
                    let period = 1.0 / before.f_mean;
                    let stop = osc::time_to_stop(
                        &t,
                        &x,
                        insert,
                        b,
                        0.5 * period,
                        p.stop_tol_deg.to_radians(),
                    )?;
                    set(
                        &mut row,
                        "stop_periods",
                        stop.map_or(f64::INFINITY, |s| s / period),
                    );
                }
                let s = osc::steady(&cyc, restart + 0.5 * (dur - restart), dur + 1.0, min_pp);
                set(&mut row, "pp_deg", deg(s.pp_mean));
                set(&mut row, "f_peaks_hz", s.f_mean);
            } else {
                let s = osc::steady(&cyc, t_tail, dur + 1.0, min_pp);
                set(&mut row, "pp_deg", deg(s.pp_mean));
                set(&mut row, "pp_sd_deg", deg(s.pp_sd));
                set(&mut row, "f_peaks_hz", s.f_mean);
                if s.cycles >= 2 {
                    let i0 = t.partition_point(|&v| v < t_tail);
                    set(
                        &mut row,
                        "f_fft_hz",
                        osc::fft_peak_frequency(
                            &x[i0..],
                            fs,
                            0.3,
                            if is_bee { 400.0 } else { 10.0 },
                        )
                        .unwrap_or(f64::NAN),
                    );
                }
            }
        }
    }
    row.cycles = cyc;
    Ok(row)
}

/// The time of the last pulse in the `pulses` metadata ("0.5s:0.1Nm:0.1s,13s:0.1Nm:0.1s").
fn last_pulse_time(s: &str) -> Option<f64> {
    s.split(',')
        .filter_map(|item| {
            item.split(':')
                .next()?
                .trim()
                .trim_end_matches('s')
                .parse::<f64>()
                .ok()
        })
        .reduce(f64::max)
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
    let (mut ct, mut cx, mut cpp, mut cf) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let (mut tt, mut tx, mut ty, mut tk) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for r in &rows {
        for c in &r.cycles {
            ct.push(r.trial.clone());
            cx.push(c.t);
            cpp.push(c.pp.to_degrees());
            cf.push(c.frequency());
        }
        for &(a, b, k) in &r.trace {
            tt.push(r.trial.clone());
            tx.push(a);
            ty.push(b);
            tk.push(k);
        }
    }
    table::write(
        &ctx.output("cycles.parquet")?,
        vec![
            Col::str("trial_id", ct),
            Col::f64("t", cx),
            Col::f64("pp_deg", cpp),
            Col::f64("f_hz", cf),
        ],
    )?;
    table::write(
        &ctx.output("traces.parquet")?,
        vec![
            Col::str("trial_id", tt),
            Col::f64("t", tx),
            Col::f64("angle_deg", ty),
            Col::f64("kr", tk),
        ],
    )
}

/// The analysed trials read back.
struct Trials {
    source: Source,
    trial: Vec<String>,
    experiment: Vec<String>,
    status: Vec<String>,
    regime: Vec<String>,
    controller: Vec<String>,
    num: BTreeMap<String, Vec<f64>>,
    cycles: BTreeMap<String, Vec<(f64, f64, f64)>>,
    traces: BTreeMap<String, Vec<(f64, f64, f64)>>,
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
        let group = |out: &str,
                     a: &str,
                     b: &str,
                     c: &str|
         -> Result<BTreeMap<String, Vec<(f64, f64, f64)>>> {
            let path = ctx.input("ch3_4_trials", out)?;
            let df = table::read(path)?;
            let id = table::strs(&df, "trial_id", path)?;
            let (x, y, z) = (
                table::f64s(&df, a, path)?,
                table::f64s(&df, b, path)?,
                table::f64s(&df, c, path)?,
            );
            let mut m: BTreeMap<String, Vec<(f64, f64, f64)>> = BTreeMap::new();
            for i in 0..id.len() {
                m.entry(id[i].clone()).or_default().push((x[i], y[i], z[i]));
            }
            Ok(m)
        };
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
            cycles: group("cycles.parquet", "t", "pp_deg", "f_hz")?,
            traces: group("traces.parquet", "t", "angle_deg", "kr")?,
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
            v.iter().map(|a| a.0).collect(),
            v.iter().map(|a| a.1).collect(),
            v.iter().map(|a| a.2).collect(),
        )
    }
    fn cyc(&self, i: usize) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let v = self.cycles.get(&self.trial[i]).cloned().unwrap_or_default();
        (
            v.iter().map(|a| a.0).collect(),
            v.iter().map(|a| a.1).collect(),
            v.iter().map(|a| a.2).collect(),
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

fn grid_svg(p: Vec<(String, String)>, cols: usize) -> Result<String> {
    panels::grid(&p, cols).map_err(anyhow::Error::msg)
}

fn fig_stage(name: &str, run: fn(&Ctx, &Ch34Analysis) -> Result<()>) -> Stage {
    Stage::new(name, file!(), run)
        .section("ch3_4_analysis")
        .input("ch3_4_trials", "trials.parquet")
        .input("ch3_4_trials", "cycles.parquet")
        .input("ch3_4_trials", "traces.parquet")
        .outputs(&figure::OUTPUTS)
}

const RULE: &str = "Regimes by our rule (the text describes them in words only): no oscillation when fewer than 3 cycles of at least 2° peak-to-peak follow the start pulse; stable when such cycles continue into the last quarter of the record at no less than half the earlier mean amplitude; borderline otherwise.";

pub fn fig3_9() -> Stage {
    fig_stage("fig3_9", run_fig3_9)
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
    let svg = grid_svg(
        vec![
            (
                "a".into(),
                svg(chart("time (s)", "wing angle (deg)", traces))?,
            ),
            (
                "b".into(),
                svg(chart("μ", "peak-to-peak amplitude (deg)", amp_series))?,
            ),
            ("c".into(), svg(chart("μ", "frequency (Hz)", freq_series))?),
        ],
        3,
    )?;
    figure::publish(
        ctx,
        "Figure 3.9",
        "Experimental control of amplitude and frequency",
        &format!(
            "dSA-controlled roboflapper (k = 0.416 N m/rad, I = 1.96 × 10⁻³ kg m², r#sub[3] = 35 s⁻¹, κ = 0.5), started by a 0.1 N m, 0.1 s torque pulse. (a) one trial of each regime; (b, c) steady peak-to-peak amplitude and frequency (from peak spacing, last quarter of each run) against μ for the stable runs. {RULE} Outcomes: {}. The μ levels, pulse and durations are our choices (the thesis gives none).{trend}{}",
            regimes.join(", "),
            t.failures("ch3_mu_sweep")
        ),
        t.source.clone(),
        &svg,
        t.table(&rows),
    )
}

pub fn fig3_10() -> Stage {
    fig_stage("fig3_10", run_fig3_10)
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
    let mut panels_ = Vec::new();
    let mut text = String::new();
    if let Some(&i) = change.first() {
        let (x, y, _) = t.trace(i);
        let (ct, cpp, cf) = t.cyc(i);
        let ts = t.n("t_change_s", i);
        panels_.push((
            "a".to_string(),
            svg(chart(
                "time (s)",
                "wing angle (deg)",
                vec![line(format!("inertia change at t* = {ts} s"), x, y, 0)],
            ))?,
        ));
        panels_.push((
            "a (cycles)".to_string(),
            svg(chart(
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
            ))?,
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
        text.push_str(&format!(" Across the {} inertias the product amplitude × frequency is {m:.1} ± {sd:.1} deg Hz (mean ± sd).", prod.len()));
    }
    panels_.push((
        "b".to_string(),
        svg(chart(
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
        ))?,
    ));
    let svg = grid_svg(panels_, 3)?;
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
    fig_stage("fig3_11", run_fig3_11)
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
    let mut p = Vec::new();
    let mut text = Vec::new();
    for &i in &rows {
        let (x, y, _) = t.trace(i);
        let mh = t.n("mu_hat", i);
        p.push((
            format!("{} (μ̂ = {:.1e} s⁻²): {}", t.trial[i], mh, t.regime[i]),
            svg(chart(
                "time (s)",
                "wing angle (deg)",
                vec![line(t.trial[i].clone(), x, y, 0)],
            ))?,
        ));
        text.push(format!(
            "{}: {}, {:.1}° peak-to-peak at {:.1} Hz",
            t.trial[i],
            t.regime[i],
            t.n("pp_deg", i),
            t.n("f_peaks_hz", i)
        ));
        if t.trial[i] == "mu_high" {
            ctx.metric("mu_high_pp_deg", t.n("pp_deg", i))?;
            ctx.metric("mu_high_f_hz", t.n("f_peaks_hz", i))?;
        }
    }
    if p.is_empty() {
        p.push((
            "no robobee_dsa trials".into(),
            svg(chart("time (s)", "wing angle (deg)", vec![]))?,
        ));
    }
    let svg = grid_svg(p, 1)?;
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
    fig_stage("fig4_3ef", run_fig4_3ef)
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
    let a = hm(power, "cycle-averaged power (mW)")
        .to_svg()
        .map_err(anyhow::Error::msg)?;
    let b = hm(freq, "f / f_s").to_svg().map_err(anyhow::Error::msg)?;
    let svg = grid_svg(vec![("e".into(), a), ("f".into(), b)], 2)?;
    let data = t.table(&rows);
    figure::publish(
        ctx,
        "Figure 4.3e–f",
        "Synchronous–asynchronous parameter sweep on the roboflapper",
        &format!(
            "Roboflapper (Table D.2) under the combined law K#sub[r] F#sub[s] sin(2π f#sub[s] t) − (1 − K#sub[r]) A·dSA(θ̇), one 30 s trial per cell of the {}×{} grid (K#sub[r] linear, t0/T#sub[n] log-spaced; spacing and gains are our choices, see the protocol). Per cell, from the last {} s: (e) cycle-averaged power ∮τ dθ over the whole cycles divided by their duration (τ = commanded torque), (f) FFT-peak frequency over f#sub[s]. Grey cells: no oscillation (fewer than 3 cycles of ≥ 2° peak-to-peak in the window: {} cells) or failed analysis ({failed} cells, reasons in the data table). At K#sub[r] = 0 the largest oscillating t0/T#sub[n] is {:.3} (thesis: oscillation fails above ≈ 0.3).",
            kr.len(),
            tt.len(),
            p.grid_window_s,
            no_osc.len(),
            k0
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
) -> Result<Vec<(String, String)>> {
    let mut out = Vec::new();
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
        out.push((format!("{}: wing angle, K_r", label(i)), svg(a)?));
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
            svg(chart("time (s)", "amplitude (deg) / frequency (Hz)", s2))?,
        ));
    }
    Ok(out)
}

pub fn fig4_6() -> Stage {
    fig_stage("fig4_6", run_fig4_6)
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
    let svg = grid_svg(p, 2)?;
    figure::publish(
        ctx,
        "Figure 4.6",
        "Reversible transitions across the synchronous–asynchronous bridge",
        &format!(
            "Roboflapper with K#sub[r] ramped between 0 (asynchronous) and 1 (synchronous) while running, one row per f#sub[s]/f#sub[a]: wing angle with the K#sub[r] schedule (dashed, scaled), and each cycle's peak-to-peak amplitude and frequency (5-cycle moving mean) with f#sub[s]. f#sub[a] = 3.2 Hz nominal; holds and ramps of 3 s; t0/T#sub[n], the asynchronous gain and F#sub[s] come from the virtual experimenter's calibration to a free 106° at 3.2 Hz (data/protocols/ch4_transitions.toml), as the thesis's experimenter set them.{}",
            t.failures("ch4_transitions")
        ),
        t.source.clone(),
        &svg,
        t.table(&rows),
    )
}

pub fn fig_d5() -> Stage {
    fig_stage("fig_d5", run_fig_d5)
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
        let bands = osc::entrainment_bands(&fs, &f, p.entrain_tol)?;
        let widest = bands
            .iter()
            .copied()
            .max_by(|a, b| (a.1 - a.0).total_cmp(&(b.1 - b.0)));
        if let Some((lo, hi)) = widest {
            ctx.metric(&format!("band_lo_hz_level{lv}"), lo)?;
            ctx.metric(&format!("band_hi_hz_level{lv}"), hi)?;
        }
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
    let svg = grid_svg(
        vec![
            (
                "b".into(),
                svg(chart(
                    "drive frequency f_s (Hz)",
                    "emergent frequency (Hz, FFT peak)",
                    fser,
                ))?,
            ),
            (
                "c".into(),
                svg(chart(
                    "drive frequency f_s (Hz)",
                    "sd of peak-to-peak amplitude (deg)",
                    aser,
                ))?,
            ),
        ],
        2,
    )?;
    figure::publish(
        ctx,
        "Figure D.5",
        "Synchronous entrainment of asynchronous oscillations",
        &format!(
            "Roboflapper under full asynchronous forcing plus F#sub[s]#super[\\*] sin(2π f#sub[s] t), three forcing levels. (b) emergent frequency (peak of the Hann-windowed spectrum of the wing angle over the second half of each run) against f#sub[s]; entrained band (|f/f#sub[s] − 1| ≤ {}, our threshold): {}. (c) amplitude fluctuation, the sd of the cycles' peak-to-peak angles. Run length, f#sub[s] spacing and analysis window are not in the thesis and are our choices. The trace panel (a) is not drawn.{}",
            p.entrain_tol,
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
    fn pulse_times_parse_the_lab_format() {
        assert_eq!(
            last_pulse_time("0.5s:0.1Nm:0.1s,13s:0.1Nm:0.1s"),
            Some(13.0)
        );
        assert_eq!(last_pulse_time("0.2s:0.1Nm:0.1s"), Some(0.2));
        assert_eq!(last_pulse_time(""), None);
    }

}
