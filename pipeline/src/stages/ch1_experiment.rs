//! Chapter 1 experiments: the series-elastic resonance sweep analysed trial by
//! trial (filter, sine fits, gain, N, K̂, efficiency), then per resonance
//! curve (peak, Q), and the figures built on them (Figs 1.5, 1.7, 1.8).

use std::collections::BTreeMap;

use anyhow::{Context, Result};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use springwing_figures::{Heatmap, LineChart, Series, SeriesStyle};
use springwing_ingest::read_table_expect;
use springwing_metrics::ch1::{
    CurvePoint, TrialOptions, analyze_trial, efficiency_peak_offset, efficiency_peak_shift,
    eq125_goodness, gain_peak_locus_goodness, peak_gain_at_lowest_amplitude, resonance_summary,
    ridge_bends_to_lower_frequency,
};
use springwing_metrics::dimensionless::optimal_reduced_stiffness;
use springwing_metrics::resonance::PeakFitOptions;
use springwing_metrics::spring_tests::SpringCurve;
use springwing_metrics::torques::SeriesParams;
use springwing_signal::fits::linear_fit;

use super::evidence::{self, Estimate, Finding};
use super::figure::{self, Source, data_source};
use crate::rules::{Rule, butterworth, non_negative, positive};
use crate::stage::{Ctx, Params, Stage};
use crate::table::{self, Col};

const MOTOR: &str = "/roboflapper/motor_encoder";
const WING: &str = "/roboflapper/wing_encoder";

/// The analysis of §1.3.3 and its physical constants.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ch1Analysis {
    /// Butterworth low-pass: order and cutoff (Hz); thesis: 5th order, 10 Hz.
    pub filter_order: usize,
    pub cutoff_hz: f64,
    /// Seconds skipped at the start of each 30 s trial (the text does not say).
    pub skip_s: f64,
    /// Drag-torque coefficient Γ (kg m²), §1.3.1.
    pub drag_coefficient: f64,
    /// Structural loss factor γ of the springs (Fig 1.3e prints no value),
    /// used only for a spring the bench tests did not measure.
    pub loss_factor: f64,
    /// Take each spring's storage stiffness and loss factor at the driving
    /// frequency from its bench tests (`spring_tests`), as the thesis takes
    /// k_s from Fig 1.3; else the nominal k_s of the trial's metadata.
    pub springs_from_bench_tests: bool,
}

impl Default for Ch1Analysis {
    fn default() -> Self {
        Self {
            filter_order: 5,
            cutoff_hz: 10.0,
            skip_s: 10.0,
            drag_coefficient: 1.07e-3,
            loss_factor: 0.0,
            springs_from_bench_tests: true,
        }
    }
}

impl Params for Ch1Analysis {
    fn check(&self) -> Rule {
        butterworth(
            ("filter_order", self.filter_order),
            ("cutoff_hz", self.cutoff_hz),
        )?;
        non_negative("skip_s", self.skip_s)?;
        positive("drag_coefficient", self.drag_coefficient)?;
        non_negative("loss_factor", self.loss_factor)
    }
}

pub fn ch1_trials() -> Stage {
    Stage::new("ch1_trials", file!(), run_trials)
        .section("ch1_analysis")
        .input("ingest_ch1_sweep", "samples/")
        .input("ingest_ch1_sweep", "trials.parquet")
        .input("spring_tests", "springs.parquet")
        .outputs(&["trials.parquet", evidence::ESTIMATES])
}

/// The resonance-table column that Eq 1.24 (`Q = c1 N + c2`) is fitted to,
/// for the experiment (Fig 1.8a) and the simulated sweep alike (§1.3.3:
/// "identical analysis of both simulation and experimental data"). Δω of
/// Eq 1.16 is taken as the full width at half maximum of the resonance's
/// power (G_K at 1/√2 of its peak); the width at half the peak gain is kept
/// as `Q_half_maximum` (it exists only where G_K falls below half its peak
/// on both sides, i.e. peak gains above 2 for a series wing).
pub const EQ1_24_Q: &str = "Q_half_power";

/// The experiment whose truth the sweep's estimates recover.
const EXPERIMENT: &str = "ch1_sweep";

/// Each spring's bench-test stiffness curve, by name (springs whose curve
/// could not be fitted are absent).
pub(crate) fn spring_curves(ctx: &Ctx, p: &Ch1Analysis) -> Result<BTreeMap<String, SpringCurve>> {
    let mut out = BTreeMap::new();
    if !p.springs_from_bench_tests {
        return Ok(out);
    }
    let path = ctx.input("spring_tests", "springs.parquet")?;
    let df = table::read(path)?;
    let names = table::strs(&df, "spring", path)?;
    let (k1, b, g) = (
        table::f64s(&df, "k_1hz", path)?,
        table::f64s(&df, "k_slope_per_ln_hz", path)?,
        table::f64s(&df, "curve_loss_factor", path)?,
    );
    let (l0, l1) = (
        table::f64s(&df, "loss_modulus_0", path)?,
        table::f64s(&df, "loss_modulus_per_hz", path)?,
    );
    for (i, n) in names.iter().enumerate() {
        if [k1[i], b[i], g[i], l0[i], l1[i]]
            .iter()
            .all(|v| v.is_finite())
        {
            out.insert(
                n.clone(),
                SpringCurve {
                    k_1hz: k1[i],
                    k_1hz_ci95: [f64::NAN; 2],
                    slope_per_ln_hz: b[i],
                    loss_factor: g[i],
                    loss_modulus_0: l0[i],
                    loss_modulus_per_hz: l1[i],
                },
            );
        }
    }
    Ok(out)
}

/// Stiffness at `f_hz` and loss factor of a spring: its bench-test curve if
/// measured, else the nominal `k_s` and the stage's γ.
fn spring_at(
    curves: &BTreeMap<String, SpringCurve>,
    spring: &str,
    k_s: f64,
    f_hz: f64,
    p: &Ch1Analysis,
) -> (f64, f64) {
    match curves.get(spring) {
        Some(c) => (c.at(f_hz), c.loss_factor_at(f_hz)),
        None => (k_s, p.loss_factor),
    }
}

/// One analysed trial (or the reason it was excluded).
struct Row {
    trial: String,
    origin: String,
    seed: String,
    spring: String,
    inertia: String,
    k_s: f64,
    i_t: f64,
    phi0_deg: f64,
    f_hz: f64,
    status: String,
    gain: f64,
    wing_amp: f64,
    n: f64,
    khat: f64,
    eta: f64,
}

fn run_trials(ctx: &Ctx, p: &Ch1Analysis) -> Result<()> {
    let index_path = ctx.input("ingest_ch1_sweep", "trials.parquet")?;
    let index = table::read(index_path)?;
    let files = table::strs(&index, "file", index_path)?;
    let experiments = table::strs(&index, "experiment", index_path)?;
    let tables = ctx.input("ingest_ch1_sweep", "samples/")?;
    let chosen: Vec<&String> = files
        .iter()
        .zip(&experiments)
        .filter(|(_, e)| *e == "ch1_sweep")
        .map(|(f, _)| f)
        .collect();
    let curves = spring_curves(ctx, p)?;
    let bar = ctx.progress(chosen.len() as u64, "ch1 trials analysed");
    let mut opts = TrialOptions::default();
    opts.kinematics.order = p.filter_order;
    opts.kinematics.cutoff_hz = p.cutoff_hz;
    opts.skip_s = p.skip_s;
    let rows: Vec<Result<Row>> = chosen
        .par_iter()
        .map(|rel| {
            let path = tables.join(rel);
            let trial = read_table_expect(&path, &[MOTOR, WING])?;
            let num = |k: &str| trial.param_f64(k);
            let (k_s, i_t, phi0_deg, f_hz) =
                (num("k_s")?, num("i_t")?, num("phi0_deg")?, num("f_hz")?);
            let motor = trial.channel(MOTOR)?;
            let wing = trial.channel(WING)?;
            let (k_f, gamma) = spring_at(&curves, trial.param("spring")?, k_s, f_hz, p);
            let params = SeriesParams {
                inertia: i_t,
                drag_coefficient: p.drag_coefficient,
                stiffness: k_f,
                loss_factor: gamma,
            };
            let mut row = Row {
                trial: trial.trial_id.clone(),
                origin: trial.source.clone(),
                seed: trial.metadata.get("twin_seed").cloned().unwrap_or_default(),
                spring: trial.param("spring")?.to_string(),
                inertia: trial.param("inertia")?.to_string(),
                k_s,
                i_t,
                phi0_deg,
                f_hz,
                status: "ok".into(),
                gain: f64::NAN,
                wing_amp: f64::NAN,
                n: f64::NAN,
                khat: f64::NAN,
                eta: f64::NAN,
            };
            match analyze_trial(&motor.time_s(), &motor.values, &wing.values, &params, &opts) {
                Ok(m) => {
                    row.gain = m.gain;
                    row.wing_amp = m.wing.amplitude;
                    row.n = m.weis_fogh;
                    row.khat = m.reduced_stiffness;
                    row.eta = m.efficiency.eta;
                }
                // A trial that cannot be analysed is kept, with the reason, and left out of fits.
                Err(e) => row.status = format!("excluded: {e}"),
            }
            bar.inc(1);
            Ok(row)
        })
        .collect();
    bar.finish_and_clear();
    let rows: Vec<Row> = rows.into_iter().collect::<Result<_>>()?;
    ctx.metric("trials", rows.len())?;
    let mut estimates = Vec::new();
    for r in rows.iter().filter(|r| r.status == "ok") {
        for (q, v) in [
            ("wing_amplitude_rad", r.wing_amp),
            ("kinematic_gain", r.gain),
            ("weis_fogh_number", r.n),
            ("dynamic_efficiency", r.eta),
        ] {
            estimates.push(Estimate::new(EXPERIMENT, q, r.trial.clone(), v));
        }
    }
    evidence::write_estimates(ctx, &estimates)?;
    let etas: Vec<f64> = rows
        .iter()
        .filter(|r| r.status == "ok")
        .map(|r| r.eta)
        .collect();
    ctx.metric("eta_max", etas.iter().copied().fold(f64::NAN, f64::max))?;
    ctx.metric("eta_above_one", etas.iter().filter(|e| **e > 1.0).count())?;
    ctx.metric("excluded", rows.iter().filter(|r| r.status != "ok").count())?;
    table::write(
        &ctx.output("trials.parquet")?,
        vec![
            Col::str("trial_id", rows.iter().map(|r| r.trial.clone()).collect()),
            Col::str("source", rows.iter().map(|r| r.origin.clone()).collect()),
            Col::str("twin_seed", rows.iter().map(|r| r.seed.clone()).collect()),
            Col::str("spring", rows.iter().map(|r| r.spring.clone()).collect()),
            Col::str("inertia", rows.iter().map(|r| r.inertia.clone()).collect()),
            Col::f64("k_s", rows.iter().map(|r| r.k_s).collect()),
            Col::f64("i_t", rows.iter().map(|r| r.i_t).collect()),
            Col::f64("phi0_deg", rows.iter().map(|r| r.phi0_deg).collect()),
            Col::f64("f_hz", rows.iter().map(|r| r.f_hz).collect()),
            Col::str("status", rows.iter().map(|r| r.status.clone()).collect()),
            Col::f64("gain", rows.iter().map(|r| r.gain).collect()),
            Col::f64("wing_amplitude", rows.iter().map(|r| r.wing_amp).collect()),
            Col::f64("N", rows.iter().map(|r| r.n).collect()),
            Col::f64("khat", rows.iter().map(|r| r.khat).collect()),
            Col::f64("eta", rows.iter().map(|r| r.eta).collect()),
        ],
    )
}

/// The analysed trials, grouped into resonance curves by (spring, inertia, amplitude).
struct Trials {
    source: Source,
    trial: Vec<String>,
    spring: Vec<String>,
    inertia: Vec<String>,
    k_s: Vec<f64>,
    i_t: Vec<f64>,
    phi0: Vec<f64>,
    f: Vec<f64>,
    ok: Vec<bool>,
    gain: Vec<f64>,
    amp: Vec<f64>,
    eta: Vec<f64>,
}

impl Trials {
    fn read(ctx: &Ctx) -> Result<Self> {
        let path = ctx.input("ch1_trials", "trials.parquet")?;
        let df = table::read(path)?;
        let f = |c| table::f64s(&df, c, path);
        let s = |c| table::strs(&df, c, path);
        Ok(Trials {
            source: data_source(&s("source")?, &s("twin_seed")?),
            trial: s("trial_id")?,
            spring: s("spring")?,
            inertia: s("inertia")?,
            k_s: f("k_s")?,
            i_t: f("i_t")?,
            phi0: f("phi0_deg")?,
            f: f("f_hz")?,
            ok: s("status")?.iter().map(|x| x == "ok").collect(),
            gain: f("gain")?,
            amp: f("wing_amplitude")?,
            eta: f("eta")?,
        })
    }
    /// Row indices per configuration "spring/inertia", sorted.
    fn configs(&self) -> BTreeMap<(String, String), Vec<usize>> {
        let mut m: BTreeMap<(String, String), Vec<usize>> = BTreeMap::new();
        for i in 0..self.f.len() {
            m.entry((self.spring[i].clone(), self.inertia[i].clone()))
                .or_default()
                .push(i);
        }
        m
    }
}

pub fn sorted_unique(v: impl Iterator<Item = f64>) -> Vec<f64> {
    let mut u: Vec<f64> = v.collect();
    u.sort_by(|a, b| a.total_cmp(b));
    u.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
    u
}

/// The frequency × amplitude grid of one configuration's tests: the tested
/// frequencies, the amplitudes, and `value` per cell (NaN where a test failed).
pub fn sweep_grid(
    rows: &[usize],
    f: &[f64],
    phi0: &[f64],
    ok: &[bool],
    value: &[f64],
) -> (Vec<f64>, Vec<f64>, Vec<Vec<f64>>) {
    let fs = sorted_unique(rows.iter().map(|&i| f[i]));
    let amps = sorted_unique(rows.iter().map(|&i| phi0[i]));
    let mut z = vec![vec![f64::NAN; fs.len()]; amps.len()];
    for &i in rows {
        let ix = fs.iter().position(|&x| (x - f[i]).abs() < 1e-9).unwrap();
        let iy = amps
            .iter()
            .position(|&a| (a - phi0[i]).abs() < 1e-9)
            .unwrap();
        z[iy][ix] = if ok[i] { value[i] } else { f64::NAN };
    }
    (fs, amps, z)
}

pub fn ch1_resonance() -> Stage {
    Stage::new("ch1_resonance", file!(), run_resonance)
        .section("ch1_analysis")
        .input("ch1_trials", "trials.parquet")
        .input("spring_tests", "springs.parquet")
        .outputs(&["resonances.parquet", "configs.parquet", evidence::ESTIMATES])
}

fn run_resonance(ctx: &Ctx, p: &Ch1Analysis) -> Result<()> {
    let t = Trials::read(ctx)?;
    let curves = spring_curves(ctx, p)?;
    // Natural frequency of each configuration from its spring's bench-test
    // stiffness curve and the total inertia: the root of I_t ω² = k(f).
    let mut estimates = Vec::new();
    let mut f_n_of: BTreeMap<(String, String), f64> = BTreeMap::new();
    let (mut c_spring, mut c_inertia, mut c_fn, mut c_fn_static) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for ((spring, inertia), rows) in t.configs() {
        let (k_s, i_t) = (t.k_s[rows[0]], t.i_t[rows[0]]);
        let f_static = springwing_metrics::dimensionless::natural_frequency_hz(k_s, i_t);
        let f_n = curves
            .get(&spring)
            .map_or(f_static, |c| c.natural_frequency_hz(i_t));
        estimates.push(Estimate::new(
            EXPERIMENT,
            "natural_frequency_hz",
            format!("{spring}_{inertia}"),
            f_n,
        ));
        f_n_of.insert((spring.clone(), inertia.clone()), f_n);
        c_spring.push(spring.clone());
        c_inertia.push(inertia.clone());
        c_fn.push(f_n);
        c_fn_static.push(f_static);
    }
    table::write(
        &ctx.output("configs.parquet")?,
        vec![
            Col::str("spring", c_spring),
            Col::str("inertia", c_inertia),
            Col::f64("f_n_hz", c_fn),
            Col::f64("f_n_static_hz", c_fn_static),
        ],
    )?;
    let mut out: BTreeMap<&str, Vec<f64>> = BTreeMap::new();
    let (mut springs, mut inertias, mut status) = (Vec::new(), Vec::new(), Vec::new());
    for ((spring, inertia), rows) in t.configs() {
        for phi0 in sorted_unique(rows.iter().map(|&i| t.phi0[i])) {
            let mut curve: Vec<usize> = rows
                .iter()
                .copied()
                .filter(|&i| (t.phi0[i] - phi0).abs() < 1e-9 && t.ok[i])
                .collect();
            curve.sort_by(|&a, &b| t.f[a].total_cmp(&t.f[b]));
            let (fs, gs, amps): (Vec<f64>, Vec<f64>, Vec<f64>) = (
                curve.iter().map(|&i| t.f[i]).collect(),
                curve.iter().map(|&i| t.gain[i]).collect(),
                curve.iter().map(|&i| t.amp[i]).collect(),
            );
            let i0 = rows[0];
            let params = SeriesParams {
                inertia: t.i_t[i0],
                drag_coefficient: p.drag_coefficient,
                stiffness: t.k_s[i0],
                loss_factor: p.loss_factor,
            };
            springs.push(spring.clone());
            inertias.push(inertia.clone());
            out.entry("f_n_hz")
                .or_default()
                .push(f_n_of[&(spring.clone(), inertia.clone())]);
            let etas: Vec<f64> = curve.iter().map(|&i| t.eta[i]).collect();
            let k_at = |f: f64| spring_at(&curves, &spring, t.k_s[i0], f, p).0;
            status.push(resonance_row_with(
                &mut out,
                &Curve {
                    phi0_deg: phi0,
                    params,
                    f: &fs,
                    gain: &gs,
                    wing_amplitude: &amps,
                    eta: &etas,
                },
                &k_at,
            ));
            // Q = f_r/Δf at half power estimates the same width on the rig's
            // own gain curve: filed under the curve (a trial id less its
            // frequency).
            if let Some(&first) = curve.first()
                && let Some((id, _)) = t.trial[first].rsplit_once("_f")
            {
                for (col, quantity) in [
                    ("Q_half_power", "half_power_q"),
                    ("f_r_hz", "resonant_frequency_hz"),
                ] {
                    if let Some(v) = out[col].last().copied().filter(|v| v.is_finite()) {
                        estimates.push(Estimate::new(EXPERIMENT, quantity, id.to_string(), v));
                    }
                }
            }
        }
    }
    ctx.metric("curves", status.len())?;
    ctx.metric(
        "curves excluded",
        status.iter().filter(|s| s.starts_with("excluded")).count(),
    )?;
    let n_curves = status.len();
    let (origin, seed) = match &t.source {
        Source::VirtualLab { seed } => ("twin".to_string(), seed.to_string()),
        _ => ("import".to_string(), String::new()),
    };
    let mut cols = vec![
        Col::str("spring", springs),
        Col::str("inertia", inertias),
        Col::str("status", status),
        Col::str("source", vec![origin; n_curves]),
        Col::str("twin_seed", vec![seed; n_curves]),
    ];
    cols.extend(out.into_iter().map(|(k, v)| Col::f64(k, v)));
    evidence::write_estimates(ctx, &estimates)?;
    table::write(&ctx.output("resonances.parquet")?, cols)
}

/// One resonance curve of the sweep, measured or simulated, sorted by frequency.
pub struct Curve<'a> {
    pub phi0_deg: f64,
    pub params: SeriesParams,
    pub f: &'a [f64],
    pub gain: &'a [f64],
    /// Wing amplitude θ0 (rad) of each test.
    pub wing_amplitude: &'a [f64],
    pub eta: &'a [f64],
}

/// Analyses one curve as §1.3.3 does, identically for experiment and
/// simulation: appends its row to `out` and returns its status.
pub fn resonance_row(out: &mut BTreeMap<&'static str, Vec<f64>>, c: &Curve) -> String {
    resonance_row_with(out, c, &|_| c.params.stiffness)
}

/// [`resonance_row`] with the spring's stiffness a function of frequency
/// (Hz): K̂ = k(f_r)/(I_t ω_r²) takes the stiffness at the resonance.
pub fn resonance_row_with(
    out: &mut BTreeMap<&'static str, Vec<f64>>,
    c: &Curve,
    stiffness_at: &dyn Fn(f64) -> f64,
) -> String {
    let mut push = |k: &'static str, v: f64| out.entry(k).or_default().push(v);
    push("phi0_deg", c.phi0_deg);
    push("k_s", c.params.stiffness);
    push("i_t", c.params.inertia);
    match resonance_summary(
        c.f,
        c.gain,
        c.wing_amplitude,
        &c.params,
        &PeakFitOptions::default(),
    ) {
        Ok(r) => {
            push("f_r_hz", r.peak.f_r_hz);
            push("peak_gain", r.peak.peak_gain);
            push(
                "Q_half_maximum",
                r.q_half_maximum.as_ref().map_or(f64::NAN, |q| q.q),
            );
            push(
                "Q_half_power",
                r.q_half_power.as_ref().map_or(f64::NAN, |q| q.q),
            );
            push("N", r.weis_fogh);
            push(
                "khat",
                stiffness_at(r.peak.f_r_hz) / (c.params.inertia * r.peak.omega_r * r.peak.omega_r),
            );
            push("eta_on_resonance", c.eta[r.peak.on_resonance_index]);
            if r.peak.at_fit_edge {
                "peak at edge of tested range".into()
            } else {
                "ok".into()
            }
        }
        Err(e) => {
            for k in [
                "f_r_hz",
                "peak_gain",
                "Q_half_maximum",
                "Q_half_power",
                "N",
                "khat",
                "eta_on_resonance",
            ] {
                push(k, f64::NAN);
            }
            format!("excluded: {e}")
        }
    }
}

/// Resonance curves read back.
struct Resonances {
    source: Source,
    spring: Vec<String>,
    inertia: Vec<String>,
    status: Vec<String>,
    cols: BTreeMap<String, Vec<f64>>,
}

impl Resonances {
    fn read(ctx: &Ctx) -> Result<Self> {
        Self::read_from(ctx, "ch1_resonance")
    }
    /// The resonance table of `stage` (the measured or the simulated sweep).
    fn read_from(ctx: &Ctx, stage: &str) -> Result<Self> {
        let path = ctx.input(stage, "resonances.parquet")?;
        let df = table::read(path)?;
        let strs_or = |c: &str, n: usize| {
            table::strs(&df, c, path).unwrap_or_else(|_| vec![String::new(); n])
        };
        let mut cols = BTreeMap::new();
        for c in [
            "phi0_deg",
            "f_r_hz",
            "peak_gain",
            "Q_half_maximum",
            "Q_half_power",
            "N",
            "khat",
            "eta_on_resonance",
        ] {
            cols.insert(c.to_string(), table::f64s(&df, c, path)?);
        }
        let status = table::strs(&df, "status", path)?;
        let n = status.len();
        Ok(Resonances {
            source: data_source(&strs_or("source", n), &strs_or("twin_seed", n)),
            spring: strs_or("spring", n),
            inertia: strs_or("inertia", n),
            status,
            cols,
        })
    }
    fn col(&self, c: &str) -> &[f64] {
        &self.cols[c]
    }
    /// Curves usable in fits: analysed, peak bracketed, all values finite.
    fn usable(&self, cols: &[&str]) -> Vec<usize> {
        (0..self.status.len())
            .filter(|&i| self.status[i] == "ok" && cols.iter().all(|c| self.col(c)[i].is_finite()))
            .collect()
    }
}

impl Resonances {
    /// The bracketed curves as finding inputs.
    fn points(&self) -> Vec<CurvePoint> {
        self.usable(&["f_r_hz", "peak_gain"])
            .into_iter()
            .map(|i| CurvePoint {
                config: format!("{}_{}", self.spring[i], self.inertia[i]),
                phi0_deg: self.col("phi0_deg")[i],
                f_r_hz: self.col("f_r_hz")[i],
                peak_gain: self.col("peak_gain")[i],
            })
            .collect()
    }
}

/// The simulated resonance of each (k_s, I_t, amplitude) curve, for the solid lines.
struct SimulatedLine {
    k_s: Vec<f64>,
    i_t: Vec<f64>,
    phi0: Vec<f64>,
    f_r: Vec<f64>,
    ok: Vec<bool>,
}

impl SimulatedLine {
    fn read(ctx: &Ctx) -> Result<Self> {
        let path = ctx.input("ch1_sim_resonance", "resonances.parquet")?;
        let df = table::read(path)?;
        let f = |c| table::f64s(&df, c, path);
        Ok(SimulatedLine {
            k_s: f("k_s")?,
            i_t: f("i_t")?,
            phi0: f("phi0_deg")?,
            f_r: f("f_r_hz")?,
            ok: table::strs(&df, "status", path)?
                .iter()
                .map(|s| s == "ok")
                .collect(),
        })
    }
    /// (f_r, φ0) of the curves of one configuration, by amplitude.
    fn of(&self, k_s: f64, i_t: f64) -> (Vec<f64>, Vec<f64>) {
        let close = |a: f64, b: f64| (a - b).abs() <= 0.01 * b.abs();
        let mut pts: Vec<(f64, f64)> = (0..self.k_s.len())
            .filter(|&j| self.ok[j] && close(self.k_s[j], k_s) && close(self.i_t[j], i_t))
            .map(|j| (self.f_r[j], self.phi0[j]))
            .collect();
        pts.sort_by(|a, b| a.1.total_cmp(&b.1));
        pts.into_iter().unzip()
    }
}

/// Heatmap panels (frequency × amplitude) of one trial quantity per configuration.
fn sweep_panels(
    t: &Trials,
    value: &[f64],
    res: Option<&Resonances>,
    sim: Option<&SimulatedLine>,
    z_label: &str,
) -> Vec<(String, Heatmap)> {
    let mut panels = Vec::new();
    for ((spring, inertia), rows) in t.configs() {
        let (fs, amps, z) = sweep_grid(&rows, &t.f, &t.phi0, &t.ok, value);
        let mut overlays = Vec::new();
        // The first overlay is drawn black: the simulation, as in the thesis.
        if let Some(sim) = sim {
            let (x, y) = sim.of(t.k_s[rows[0]], t.i_t[rows[0]]);
            overlays.push(Series {
                label: "resonance (simulation)".into(),
                x,
                y,
                style: SeriesStyle::Line,
                colour: None,
            });
        }
        if let Some(r) = res {
            let idx: Vec<usize> = (0..r.spring.len())
                .filter(|&j| {
                    r.spring[j] == spring && r.inertia[j] == inertia && r.status[j] == "ok"
                })
                .collect();
            overlays.push(Series {
                label: "resonance (experiment)".into(),
                x: idx.iter().map(|&j| r.col("f_r_hz")[j]).collect(),
                y: idx.iter().map(|&j| r.col("phi0_deg")[j]).collect(),
                style: SeriesStyle::Dashed,
                colour: None,
            });
        }
        panels.push((
            format!("spring {spring}, inertia {inertia}"),
            Heatmap {
                x: fs,
                y: amps,
                z,
                x_label: "frequency (Hz)".into(),
                y_label: "motor amplitude (deg)".into(),
                z_label: z_label.into(),
                overlays,
                missing_label: Some("excluded".into()),
                ..Default::default()
            },
        ));
    }
    panels
}

pub fn fig1_5() -> Stage {
    Stage::new("fig1_5", file!(), run_fig1_5)
        .section("ch1_analysis")
        .input("ch1_trials", "trials.parquet")
        .input("ch1_resonance", "resonances.parquet")
        .input("ch1_sim_resonance", "resonances.parquet")
        .outputs(&figure::OUTPUTS)
        .outputs(&[evidence::FINDINGS])
}

fn run_fig1_5(ctx: &Ctx, _: &Ch1Analysis) -> Result<()> {
    let t = Trials::read(ctx)?;
    let r = Resonances::read(ctx)?;
    let svg = Heatmap::grid_svg(
        &sweep_panels(
            &t,
            &t.gain,
            Some(&r),
            Some(&SimulatedLine::read(ctx)?),
            "kinematic gain G_K",
        ),
        3,
    )
    .map_err(anyhow::Error::msg)?;
    let source = t.source.clone();
    let pts = r.points();
    let (n_ridge, ok_ridge) = ridge_bends_to_lower_frequency(&pts);
    let (n_peak, ok_peak) = peak_gain_at_lowest_amplitude(&pts);
    let findings = [
        Finding::new(
            "Figure 1.5",
            "resonant frequency decreases as motor amplitude increases",
            "§1.4.1",
            n_ridge > 0 && ok_ridge == n_ridge,
            format!(
                "{ok_ridge} of {n_ridge} configurations with two or more bracketed resonances: f_r at the largest amplitude below f_r at the smallest, negative slope of f_r against amplitude"
            ),
        ),
        Finding::new(
            "Figure 1.5",
            "peak G_K at the lowest actuation amplitudes for all combinations",
            "§1.4.1",
            n_peak > 0 && ok_peak == n_peak,
            format!(
                "{ok_peak} of {n_peak} configurations have their largest peak gain at their smallest bracketed amplitude"
            ),
        ),
    ];
    evidence::write_findings(ctx, &findings)?;
    let verdict = |f: &Finding| if f.holds { "holds" } else { "does not hold" };
    let finding_text = format!(
        " Tested on these data: the ridge bending to lower frequency with amplitude {} ({}); the peak gain at the lowest amplitude {} ({}).",
        verdict(&findings[0]),
        findings[0].detail,
        verdict(&findings[1]),
        findings[1].detail
    );
    figure::publish(
        ctx,
        "Figure 1.5",
        "Parameter sweep experiments: kinematic gain",
        &format!(
            "Kinematic gain $G_K = theta_0 \\/ phi_0$ (Eq. 1.15) of every trial of the series-elastic sweep, one panel per spring and inertia, against driving frequency and motor amplitude; dashed: the resonant frequency of each amplitude's curve (5th-order polynomial on the 12 points nearest the peak). Solid black: the resonance of the same sweep simulated with the quasi-steady model (Eq. 1.2, Γ = 1.07 × 10#super[−3] kg m²) and analysed identically, where the simulated configuration matches. Grey cells are trials excluded by the analysis (the reason is in the data table).{finding_text}"
        ),
        source,
        &svg,
        vec![
            Col::f64("f_hz", t.f.clone()),
            Col::f64("phi0_deg", t.phi0.clone()),
            Col::f64("gain", t.gain.clone()),
            Col::str("spring", t.spring.clone()),
            Col::str("inertia", t.inertia.clone()),
        ],
    )
}

pub fn fig1_7() -> Stage {
    Stage::new("fig1_7", file!(), run_fig1_7)
        .section("ch1_analysis")
        .input("ch1_trials", "trials.parquet")
        .input("ch1_resonance", "resonances.parquet")
        .input("ch1_sim_resonance", "resonances.parquet")
        .input("ch1_sim_sweep", "sweep.parquet")
        .outputs(&figure::OUTPUTS)
        .outputs(&[evidence::FINDINGS])
}

fn run_fig1_7(ctx: &Ctx, _: &Ch1Analysis) -> Result<()> {
    let t = Trials::read(ctx)?;
    let r = Resonances::read(ctx)?;
    let svg = Heatmap::grid_svg(
        &sweep_panels(
            &t,
            &t.eta,
            Some(&r),
            Some(&SimulatedLine::read(ctx)?),
            "dynamic efficiency η",
        ),
        3,
    )
    .map_err(anyhow::Error::msg)?;
    // Findings: η ≤ 1 everywhere, and each curve's η maximum near its resonance.
    let ok_eta: Vec<f64> = (0..t.eta.len())
        .filter(|&i| t.ok[i] && t.eta[i].is_finite())
        .map(|i| t.eta[i])
        .collect();
    let above = ok_eta.iter().filter(|e| **e > 1.0).count();
    let eta_max = ok_eta.iter().copied().fold(f64::NAN, f64::max);
    let step = 0.2; // Hz: the sweep's frequency step
    let (mut n_curves, mut near) = (0usize, 0usize);
    let mut shifts = Vec::new();
    for j in r.usable(&["f_r_hz"]) {
        let rows: Vec<usize> = (0..t.f.len())
            .filter(|&i| {
                t.ok[i]
                    && t.spring[i] == r.spring[j]
                    && t.inertia[i] == r.inertia[j]
                    && (t.phi0[i] - r.col("phi0_deg")[j]).abs() < 1e-9
            })
            .collect();
        let f: Vec<f64> = rows.iter().map(|&i| t.f[i]).collect();
        let e: Vec<f64> = rows.iter().map(|&i| t.eta[i]).collect();
        if let Some(d) = efficiency_peak_shift(&f, &e, r.col("f_r_hz")[j]) {
            n_curves += 1;
            shifts.push(d);
            if d.abs() <= step + 1e-9 {
                near += 1;
            }
        }
    }
    shifts.sort_by(f64::total_cmp);
    let shift = if shifts.is_empty() {
        String::new()
    } else {
        let m = shifts[shifts.len() / 2];
        ctx.metric("eta_peak_shift_median_hz", m)?;
        format!(
            "; median η-peak frequency minus resonance {m:+.2} Hz ({} of {} below)",
            shifts.iter().filter(|d| **d < -1e-9).count(),
            shifts.len()
        )
    };
    // The same count on the thesis's own model (Eq 1.2 simulated on the
    // grid, its gain-peak resonances found by the same code).
    let model = {
        let path = ctx.input("ch1_sim_sweep", "sweep.parquet")?;
        let df = table::read(path)?;
        let f = |c| table::f64s(&df, c, path);
        let (k, i_t, phi0, fs, eta) = (f("k_s")?, f("i_t")?, f("phi0_deg")?, f("f_hz")?, f("eta")?);
        let ok: Vec<bool> = table::strs(&df, "status", path)?
            .iter()
            .map(|s| s == "ok")
            .collect();
        let path = ctx.input("ch1_sim_resonance", "resonances.parquet")?;
        let df = table::read(path)?;
        let g = |c| table::f64s(&df, c, path);
        let (rk, ri, rphi, rf) = (g("k_s")?, g("i_t")?, g("phi0_deg")?, g("f_r_hz")?);
        let rok = table::strs(&df, "status", path)?;
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b.abs().max(1.0);
        let (mut n, mut near) = (0usize, 0usize);
        for j in (0..rf.len()).filter(|&j| rok[j] == "ok" && rf[j].is_finite()) {
            let rows: Vec<usize> = (0..fs.len())
                .filter(|&i| {
                    ok[i] && close(k[i], rk[j]) && close(i_t[i], ri[j]) && close(phi0[i], rphi[j])
                })
                .collect();
            let ff: Vec<f64> = rows.iter().map(|&i| fs[i]).collect();
            let e: Vec<f64> = rows.iter().map(|&i| eta[i]).collect();
            if let Some(d) = efficiency_peak_offset(&ff, &e, rf[j]) {
                n += 1;
                if d <= step + 1e-9 {
                    near += 1;
                }
            }
        }
        if n > 0 {
            ctx.metric("eta_peak_near_resonance_simulated", near as f64 / n as f64)?;
            format!(
                "; the thesis's own model (Eq 1.2 simulated on the same grid and analysed identically) has {near} of {n}"
            )
        } else {
            String::new()
        }
    };
    let findings = [
        Finding::new(
            "Figure 1.7",
            "dynamic efficiency η = W_aero/W_tot is at most 1",
            "§1.3.3, Eq 1.21",
            !ok_eta.is_empty() && above == 0,
            format!(
                "{above} of {} analysed trials above 1; largest η {eta_max:.3}",
                ok_eta.len()
            ),
        ),
        Finding::new(
            "Figure 1.7",
            "η is maximal along the resonance curves",
            "§1.4.3",
            n_curves > 0 && near * 10 >= n_curves * 9,
            format!(
                "{near} of {n_curves} bracketed curves have their largest η within one frequency step ({step} Hz) of their resonance (holds for ≥ 90 %){shift}{model}"
            ),
        ),
    ];
    evidence::write_findings(ctx, &findings)?;
    let verdict = |f: &Finding| if f.holds { "holds" } else { "does not hold" };
    figure::publish(
        ctx,
        "Figure 1.7",
        "Dynamic efficiency of the experimental system",
        &format!(
            "Dynamic efficiency η = W#sub[aero]/W#sub[tot] (Eq. 1.21–1.23) of every trial, from torques computed from the measured kinematics (Eq. 1.17–1.20) with each spring's stiffness at the driving frequency and loss factor from its bench tests (Fig. 1.3). The aerodynamic work is the work the spring delivers to the wing less the inertial work (inverse dynamics, T#sub[aero] = T#sub[motor] − I#sub[t] θ̈), not Γ|θ̇|θ̇ with the model's Γ: where the water takes less than the quasi-steady model, the model's aerodynamic work exceeds the motor's and η comes out above 1. The bearings' friction is counted with the water (a fit separating dry friction from quadratic drag read part of the rig's drag as friction), so η is overstated where the wing moves slowly. The rectified actuator work is taken over the motor displacement (integrating over the wing angle, as Eq. 1.23 is printed, gives η < 1 even for a lossless system at resonance). Dashed: the experimental resonance; solid black: the simulated resonance (same model and analysis as Figure 1.5). Tested on these data: η ≤ 1 {} ({}); η maximal along the resonance curves {} ({}).",
            verdict(&findings[0]),
            findings[0].detail,
            verdict(&findings[1]),
            findings[1].detail
        ),
        t.source.clone(),
        &svg,
        vec![
            Col::f64("f_hz", t.f.clone()),
            Col::f64("phi0_deg", t.phi0.clone()),
            Col::f64("eta", t.eta.clone()),
        ],
    )
}

pub fn fig1_8a() -> Stage {
    Stage::new("fig1_8a", file!(), run_fig1_8a)
        .section("ch1_analysis")
        .input("ch1_resonance", "resonances.parquet")
        .outputs(&figure::OUTPUTS)
        .outputs(&[evidence::FINDINGS])
}

fn run_fig1_8a(ctx: &Ctx, _: &Ch1Analysis) -> Result<()> {
    let r = Resonances::read(ctx)?;
    // Δω of Eq 1.16 is the full width at half maximum of the resonance's
    // power (energy) peak, i.e. where the gain (an amplitude ratio) is
    // 1/√2 of its peak; the width at half the peak *gain* is √3 times wider
    // for a linear oscillator and gives Q/√3.
    let use_ = r.usable(&["N", EQ1_24_Q]);
    let n: Vec<f64> = use_.iter().map(|&i| r.col("N")[i]).collect();
    let q: Vec<f64> = use_.iter().map(|&i| r.col(EQ1_24_Q)[i]).collect();
    // Too few usable curves (e.g. the quick profile) gives the points and says so, no fit.
    let fit = if n.len() >= 3 {
        Some(linear_fit(&n, &q).context("fitting Q = c1 N + c2 (Eq 1.24)")?)
    } else {
        None
    };
    let (lo, hi) = n.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |a, &v| {
        (a.0.min(v), a.1.max(v))
    });
    let (lo, hi) = if lo.is_finite() { (lo, hi) } else { (1.0, 5.0) };
    let xs: Vec<f64> = (0..50).map(|i| lo + (hi - lo) * i as f64 / 49.0).collect();
    let line = |c1: f64, c2: f64| xs.iter().map(|x| c1 * x + c2).collect::<Vec<f64>>();
    let mut series = vec![
        Series {
            label: "resonance curves".into(),
            x: n.clone(),
            y: q.clone(),
            style: SeriesStyle::Points,
            colour: Some(0),
        },
        Series {
            label: "thesis: Q = 0.18 N + 1.11".into(),
            x: xs.clone(),
            y: line(0.18, 1.11),
            style: SeriesStyle::Dashed,
            colour: Some(7),
        },
    ];
    let fit_text = match &fit {
        Some(fit) => {
            ctx.metric("c1", fit.slope.value)?;
            ctx.metric("c1_ci95", fit.slope.ci95)?;
            ctx.metric("c2", fit.intercept.value)?;
            ctx.metric("c2_ci95", fit.intercept.ci95)?;
            ctx.metric("r_squared", fit.gof.r_squared)?;
            // §1.5.1: Q of insects from Eq 1.24 with Weis-Fogh's N
            for (name, n_insect) in [("fruitfly", 1.0), ("hawkmoth", 3.6), ("bumblebee", 3.1)] {
                ctx.metric(&format!("q_{name}"), fit.eval(n_insect))?;
            }
            series.insert(
                1,
                Series {
                    label: format!(
                        "fit: Q = {:.3} N + {:.3}",
                        fit.slope.value, fit.intercept.value
                    ),
                    x: xs.clone(),
                    y: line(fit.slope.value, fit.intercept.value),
                    style: SeriesStyle::Line,
                    colour: Some(1),
                },
            );
            format!(
                "Linear fit (Eq. 1.24): c#sub[1] = {:.3} [{:.3}, {:.3}], c#sub[2] = {:.3} [{:.3}, {:.3}] (95 % CI), R² = {:.3}",
                fit.slope.value,
                fit.slope.ci95[0],
                fit.slope.ci95[1],
                fit.intercept.value,
                fit.intercept.ci95[0],
                fit.intercept.ci95[1],
                fit.gof.r_squared
            )
        }
        None => format!(
            "Only {} usable curves: too few for the fit of Eq. 1.24, which is not drawn",
            n.len()
        ),
    };
    ctx.metric("curves_used", n.len())?;
    ctx.metric("n_min", n.iter().copied().fold(f64::NAN, f64::min))?;
    ctx.metric("n_max", n.iter().copied().fold(f64::NAN, f64::max))?;
    let finding = Finding::new(
        "Figure 1.8a",
        "the quality factor grows approximately linearly with the Weis-Fogh number",
        "§1.5.1",
        fit.as_ref()
            .is_some_and(|f| f.slope.ci95[0] > 0.0 && f.gof.r_squared >= 0.5),
        match &fit {
            Some(f) => format!(
                "Q = {:.3} N + {:.3}, slope 95 % CI [{:.3}, {:.3}], R² = {:.3} over {} curves (holds if the slope is positive beyond its interval and R² ≥ 0.5)",
                f.slope.value,
                f.intercept.value,
                f.slope.ci95[0],
                f.slope.ci95[1],
                f.gof.r_squared,
                n.len()
            ),
            None => format!("{} usable curves: too few to fit", n.len()),
        },
    );
    evidence::write_findings(ctx, std::slice::from_ref(&finding))?;
    let chart = LineChart {
        x_label: "Weis-Fogh number N".into(),
        y_label: "quality factor Q".into(),
        series,
        legend: true,
        ..Default::default()
    };
    let svg = chart.to_svg().map_err(anyhow::Error::msg)?;
    figure::publish(
        ctx,
        "Figure 1.8a",
        "Quality factor against Weis-Fogh number",
        &format!(
            "Q = ω#sub[r]/Δω (Eq. 1.16) with Δω the full width at half maximum of the resonance's power, i.e. where G#sub[K] falls to 1/√2 of its peak (the peak gain from a local linear-oscillator fit, 1/G#sub[K]² quadratic in f², of the tests within 10 % of the largest gain; the crossings interpolated between tests), against N of the test nearest resonance (Eq. 1.6), for the {} resonance curves whose peak lies inside the tested range and whose half-power crossings exist. (The width at half the peak gain, an amplitude, is √3 times wider for a linear oscillator and gives Q/√3; it is kept in the resonance table as Q_half_maximum.) {fit_text}; the thesis reports c#sub[1] = 0.18 ± 0.01, c#sub[2] = 1.11 ± 0.03. Tested on these data: Q growing linearly with N {} ({}).",
            n.len(),
            if finding.holds {
                "holds"
            } else {
                "does not hold"
            },
            finding.detail
        ),
        r.source.clone(),
        &svg,
        vec![Col::f64("N", n), Col::f64("Q", q)],
    )
}

pub fn fig1_8b() -> Stage {
    Stage::new("fig1_8b", file!(), run_fig1_8b)
        .section("ch1_analysis")
        .input("ch1_resonance", "resonances.parquet")
        .input("ch1_sim_resonance", "resonances.parquet")
        .outputs(&figure::OUTPUTS)
        .outputs(&[evidence::FINDINGS])
}

fn run_fig1_8b(ctx: &Ctx, _: &Ch1Analysis) -> Result<()> {
    let r = Resonances::read(ctx)?;
    let use_ = r.usable(&["N", "khat"]);
    let n: Vec<f64> = use_.iter().map(|&i| r.col("N")[i]).collect();
    let k: Vec<f64> = use_.iter().map(|&i| r.col("khat")[i]).collect();
    let gof = if n.len() >= 2 {
        Some(eq125_goodness(&n, &k)?)
    } else {
        None
    };
    if let Some(gof) = &gof {
        ctx.metric("eq1_25_r_squared", gof.r_squared)?;
        ctx.metric("eq1_25_rmse", gof.rmse)?;
    }
    let agreement = gof.as_ref().map_or(
        format!(
            "Too few usable curves ({}) to measure the agreement with Eq. 1.25",
            n.len()
        ),
        |g| {
            format!(
                "Agreement with Eq. 1.25: R² = {:.3}, RMSE = {:.3} over {} curves",
                g.r_squared,
                g.rmse,
                n.len()
            )
        },
    );
    let below_one = k.iter().filter(|v| **v < 1.0).count();
    // The thesis's own model (Eq 1.2 simulated on the same grid, analysed
    // by the same code): where its gain peaks lie against Eq 1.25.
    let sim = Resonances::read_from(ctx, "ch1_sim_resonance")?;
    let sim_use = sim.usable(&["N", "khat"]);
    let (sn, sk): (Vec<f64>, Vec<f64>) = sim_use
        .iter()
        .map(|&i| (sim.col("N")[i], sim.col("khat")[i]))
        .unzip();
    let model = if sn.len() >= 2 {
        let g = eq125_goodness(&sn, &sk)?;
        ctx.metric("eq1_25_r_squared_simulated", g.r_squared)?;
        // Where the model's gain peaks lie instead: harmonic balance of Eq 1.2.
        let hb = gain_peak_locus_goodness(&sn, &sk)?;
        ctx.metric("gain_peak_locus_r_squared_simulated", hb.r_squared)?;
        format!(
            "; the thesis's own model (Eq 1.2 simulated and analysed identically) gives R² = {:.3} over {} curves{}; its gain peaks follow K̂ = 1 + (8/(3πN))² (harmonic balance of Eq 1.2: R² = {:.3}, RMSE = {:.3}), which Eq 1.25 exceeds at every N",
            g.r_squared,
            sn.len(),
            if g.r_squared < 0.8 {
                ": its gain peaks do not follow Eq 1.25 either (Eq A.15 is the frequency at which the actuator power never turns negative, App A.5, not the peak of G_K)"
            } else {
                ""
            },
            hb.r_squared,
            hb.rmse
        )
    } else {
        String::new()
    };
    let measured_locus = if n.len() >= 2 {
        let hb = gain_peak_locus_goodness(&n, &k)?;
        ctx.metric("gain_peak_locus_r_squared", hb.r_squared)?;
        ctx.metric("gain_peak_locus_rmse", hb.rmse)?;
        format!(
            "; against the model's gain-peak locus K̂ = 1 + (8/(3πN))² the experimental points give R² = {:.3}, RMSE = {:.3}",
            hb.r_squared, hb.rmse
        )
    } else {
        String::new()
    };
    let finding = Finding::new(
        "Figure 1.8b",
        "the experimental resonances follow the optimal stiffness–damping relationship K̂ = √(1 + 4/N²) (Eq 1.25)",
        "§1.5.1",
        gof.as_ref().is_some_and(|g| g.r_squared >= 0.8),
        match &gof {
            Some(g) => format!(
                "R² = {:.3}, RMSE = {:.3} over {} curves; {below_one} with K̂ < 1 (Eq 1.25 gives K̂ > 1); holds if R² ≥ 0.8 (thesis 0.868){model}{measured_locus}",
                g.r_squared,
                g.rmse,
                n.len()
            ),
            None => format!("{} usable curves: too few", n.len()),
        },
    );
    evidence::write_findings(ctx, std::slice::from_ref(&finding))?;
    let hi = n.iter().copied().fold(1.0, f64::max);
    let xs: Vec<f64> = (0..100)
        .map(|i| 0.5 + (hi - 0.5) * i as f64 / 99.0)
        .collect();
    let chart = LineChart {
        x_label: "Weis-Fogh number N".into(),
        y_label: "reduced stiffness K̂".into(),
        series: vec![
            Series {
                label: "resonance curves".into(),
                x: n.clone(),
                y: k.clone(),
                style: SeriesStyle::Points,
                colour: Some(0),
            },
            Series {
                label: "Eq 1.25: K̂ = √(1 + 4/N²)".into(),
                x: xs.clone(),
                y: xs.iter().map(|&x| optimal_reduced_stiffness(x)).collect(),
                style: SeriesStyle::Line,
                colour: Some(7),
            },
        ],
        legend: true,
        ..Default::default()
    };
    let svg = chart.to_svg().map_err(anyhow::Error::msg)?;
    figure::publish(
        ctx,
        "Figure 1.8b",
        "Reduced stiffness against Weis-Fogh number",
        &format!(
            "K̂ = k#sub[s]/(I#sub[t] ω#sub[r]²) at each curve's resonance against N, with the optimal stiffness–damping relation of Eq. 1.25; k#sub[s] is the spring's storage stiffness at f#sub[r] from its bench tests (Fig. 1.3): the silicone is stiffer at the resonance than in a static test, and the static slope puts every point below Eq. 1.25. {agreement} (thesis: R² = 0.868, RMSE = 0.22). Tested on these data: agreement with Eq. 1.25 {} ({}).",
            if finding.holds {
                "holds"
            } else {
                "does not hold"
            },
            finding.detail
        ),
        r.source.clone(),
        &svg,
        vec![Col::f64("N", n), Col::f64("khat", k)],
    )
}
