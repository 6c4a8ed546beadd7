//! Chapter 4 / App. D simulations of the hawkmoth under combined synchronous
//! and delayed-stretch-activated forcing: force tuning (§D.1.4), the
//! K_r × t0/T_n sweep (Figs 4.3b–c, D.8b), the kernel (Fig 4.4a), spectra
//! (Fig 4.5), the K_r = 0 linearisation (Fig D.7), amplitude traces
//! (Fig D.8a), the K_r and IIR estimates (§D.1.2, Eq D.11–D.12) and the
//! parameter tables D.1–D.3.

use std::sync::Mutex;

use anyhow::{Result, anyhow, bail};
use serde::{Deserialize, Serialize};
use springwing_figures::caption::printed;
use springwing_figures::{Heatmap, LineChart, Series, SeriesStyle};
use springwing_metrics::muscle::iir_correction;
use springwing_simulation::ode::FixedMethod;
use springwing_simulation::synch_asynch::analysis::find_peaks;
use springwing_simulation::synch_asynch::kernel::t0_coefficient;
use springwing_simulation::synch_asynch::linear::{
    HawkmothMorphology, async_ratio, bridge_origin, effective_gain, fig_d7 as fig_d7_points,
    kr_estimate, stretch_duration, t0_for_linear_frequency,
};
use springwing_simulation::synch_asynch::model::HAWKMOTH_ASYNC_GAIN_START;
use springwing_simulation::synch_asynch::sweep::{
    FIG4_5_ROWS_REFERENCE, HybridGrid, Spacing, spectrum_rows, sweep_for_each,
};
use springwing_simulation::synch_asynch::tuning::{AsyncTarget, tune_async_gain, tune_sync_force};
use springwing_simulation::synch_asynch::{
    DsaImpl, FirConvention, FirKernel, HybridModel, KAPPA_MSEXTA, Keep, Kernel, Mechanics,
    Saturation, SimOptions, SteadyState, VelocityInput, simulate,
};

use springwing_simulation::hawkmoth_findings::{
    Cell, entrained_near_bridge, frequency_falls_with_t0, oscillation_emerges_with_t0,
    power_only_on_bridge,
};

use super::ch3_simulation::marker;
use super::evidence;
use super::figure::{self, Source, TableBody};
use crate::rules::{
    MAX_POINTS, Rule, all_positive, at_least, at_most, between, non_negative, one_of, positive,
    positive_range, step_budget,
};
use crate::stage::{Ctx, NoParams, Params, Stage};
use crate::table::{self, Col};
use springwing_simulation::single::MAX_STEPS;

const MODEL: &str = "hawkmoth spring-wing (Eq. 4.2, Table D.1) with antagonistic synchronous + dSA muscles (Eq. 4.1, D.2, D.7), fixed-step ode3";

// ---------------------------------------------------------------------------
// Run settings and force tuning.

/// The hawkmoth simulation of §D.1.4 and its force tuning.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ch4Sim {
    /// Fixed step Δt (s, also the FIR sample time) and duration (s).
    pub dt: f64,
    pub duration: f64,
    /// Initial wing angle (rad).
    pub phi0: f64,
    /// Analysed final fraction (the last 2.5 s of 5 s) and whole cycles for the power.
    pub window: f64,
    pub power_cycles: usize,
    /// `euler`, `ode3` (Simulink's choice for the public model) or `rk4`.
    pub method: String,
    /// `recursive` (exact O(1) form of the truncated FIR), `fir` (direct taps) or `recursive_untruncated`.
    pub dsa: String,
    /// FIR normalisation: `text` (§D.1.3) or `reference` (public code).
    pub fir: String,
    /// Filter input: `exact` velocity or `backward_difference` of the angle (public code).
    pub velocity: String,
    /// Synchronous drive frequency f_s (Hz) and κ = r4/r3.
    pub freq_sync: f64,
    pub kappa: f64,
    /// Target peak-to-peak amplitude of the tuning (deg; 117° in vivo).
    pub target_pp_deg: f64,
    /// Tune F_s (K_r = 1) from `f_sync_start`; if false, F_s = `f_sync_start`.
    pub tune_sync: bool,
    pub f_sync_start: f64,
    /// The asynchronous gain is tuned so that the largest K_r = 0 amplitude
    /// over `tuning_points` log-spaced t0/T_n in `tuning_t0_range` is the
    /// target (the text does not say at which t0/T_n; the public code matches
    /// the largest response over its r3 range).
    pub async_gain_start: f64,
    pub tuning_points: usize,
    pub tuning_t0_range: (f64, f64),
}

impl Default for Ch4Sim {
    fn default() -> Self {
        let o = SimOptions::thesis();
        Self {
            dt: o.dt,
            duration: o.duration,
            phi0: o.phi0,
            window: o.window,
            power_cycles: o.power_cycles,
            method: "ode3".into(),
            dsa: "recursive".into(),
            fir: "text".into(),
            velocity: "exact".into(),
            freq_sync: 25.0,
            kappa: KAPPA_MSEXTA,
            target_pp_deg: 117.0,
            tune_sync: true,
            f_sync_start: 1.0,
            async_gain_start: HAWKMOTH_ASYNC_GAIN_START,
            tuning_points: 12,
            tuning_t0_range: (0.01, 1.0),
        }
    }
}

impl Params for Ch4Sim {
    fn check(&self) -> Rule {
        // the same budget as `simulate`: a run longer than this is refused
        step_budget(("duration", self.duration), ("dt", self.dt), MAX_STEPS)?;
        between("window", self.window, f64::MIN_POSITIVE, 1.0)?;
        at_least("power_cycles", self.power_cycles, 1)?;
        one_of("method", &self.method, &["euler", "ode3", "rk4"])?;
        one_of(
            "dsa",
            &self.dsa,
            &["recursive", "fir", "recursive_untruncated"],
        )?;
        one_of("fir", &self.fir, &["text", "reference"])?;
        one_of(
            "velocity",
            &self.velocity,
            &["exact", "backward_difference"],
        )?;
        positive("freq_sync", self.freq_sync)?;
        positive("kappa", self.kappa)?;
        positive("target_pp_deg", self.target_pp_deg)?;
        positive("f_sync_start", self.f_sync_start)?;
        positive("async_gain_start", self.async_gain_start)?;
        at_least("tuning_points", self.tuning_points, 1)?;
        positive_range("tuning_t0_range", self.tuning_t0_range)
    }
}

impl Ch4Sim {
    fn options(&self) -> Result<SimOptions> {
        let method = match self.method.as_str() {
            "euler" => FixedMethod::Euler,
            "ode3" => FixedMethod::Ode3,
            "rk4" => FixedMethod::Rk4,
            m => bail!("method `{m}`: expected euler, ode3 or rk4"),
        };
        let dsa = match self.dsa.as_str() {
            "recursive" => DsaImpl::Recursive,
            "fir" => DsaImpl::Fir,
            "recursive_untruncated" => DsaImpl::RecursiveUntruncated,
            m => bail!("dsa `{m}`: expected recursive, fir or recursive_untruncated"),
        };
        let fir = match self.fir.as_str() {
            "text" => FirConvention::Text,
            "reference" => FirConvention::Reference,
            m => bail!("fir `{m}`: expected text or reference"),
        };
        let velocity = match self.velocity.as_str() {
            "exact" => VelocityInput::Exact,
            "backward_difference" => VelocityInput::BackwardDifference,
            m => bail!("velocity `{m}`: expected exact or backward_difference"),
        };
        Ok(SimOptions {
            dt: self.dt,
            duration: self.duration,
            phi0: self.phi0,
            method,
            dsa,
            fir,
            velocity,
            saturation: Saturation::Separate,
            window: self.window,
            power_cycles: self.power_cycles,
        })
    }
    fn model(&self, f_sync: f64, async_gain: f64) -> HybridModel {
        HybridModel::with_mechanics(
            Mechanics::hawkmoth(),
            0.0,
            0.2,
            f_sync,
            self.freq_sync,
            async_gain,
            self.kappa,
        )
    }
}

/// What the tuning stage hands on: its settings and the tuned forces.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Tuned {
    sim: Ch4Sim,
    f_sync: f64,
    async_gain: f64,
    sync_amplitude_pp_deg: f64,
    sync_converged: bool,
    async_amplitude_pp_deg: f64,
    async_converged: bool,
    async_t0_points: Vec<f64>,
}

/// The tuned base model (K_r = 0, t0/T_n = 0.2) and run options.
struct Base {
    tuned: Tuned,
    model: HybridModel,
    opt: SimOptions,
}

fn load(ctx: &Ctx) -> Result<Base> {
    let tuned: Tuned =
        serde_json::from_slice(&std::fs::read(ctx.input("ch4_tuning", "tuning.json")?)?)?;
    let opt = tuned.sim.options()?;
    let model = tuned.sim.model(tuned.f_sync, tuned.async_gain);
    Ok(Base { tuned, model, opt })
}

fn log_points(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    if n < 2 {
        return vec![lo];
    }
    (0..n)
        .map(|i| lo * (hi / lo).powf(i as f64 / (n - 1) as f64))
        .collect()
}

fn with_tuning(s: Stage) -> Stage {
    s.input("ch4_tuning", "tuning.json")
}

pub fn ch4_tuning() -> Stage {
    Stage::new("ch4_tuning", file!(), run_tuning)
        .section("ch4_sim")
        .outputs(&["tuning.json"])
}

fn run_tuning(ctx: &Ctx, p: &Ch4Sim) -> Result<()> {
    let opt = p.options()?;
    let start = p.model(p.f_sync_start, p.async_gain_start);
    let (f_sync, sync_amp, sync_ok) = if p.tune_sync {
        let t = tune_sync_force(&start, p.target_pp_deg, &opt);
        ctx.metric("sync_iterations", t.iterations)?;
        (t.value, t.amplitude_pp_deg, t.converged)
    } else {
        let s = simulate(&start.with_point(1.0, 0.2), &opt, &Keep::default()).summary;
        (p.f_sync_start, s.amplitude_pp_deg, true)
    };
    let points = log_points(p.tuning_t0_range.0, p.tuning_t0_range.1, p.tuning_points);
    let mut base = start;
    base.forcing.f_sync = f_sync;
    let a = tune_async_gain(
        &base,
        &AsyncTarget::MaxOver(points.clone()),
        p.target_pp_deg,
        &opt,
    );
    ctx.metric("f_sync_n", f_sync)?;
    ctx.metric("sync_amplitude_pp_deg", sync_amp)?;
    // §D.1.4 run settings (inputs)
    ctx.metric("dt_s", p.dt)?;
    ctx.metric("duration_s", p.duration)?;
    ctx.metric("initial_angle_rad", p.phi0)?;
    ctx.metric("analysed_window_s", p.duration * p.window)?;
    ctx.metric("power_cycles", p.power_cycles)?;
    ctx.metric("sync_frequency_hz", p.freq_sync)?;
    ctx.metric("async_gain", a.value)?;
    ctx.metric("async_amplitude_pp_deg", a.amplitude_pp_deg)?;
    ctx.metric("async_iterations", a.iterations)?;
    if !sync_ok || !a.converged {
        bail!(
            "force tuning did not converge (synchronous: {sync_ok}, asynchronous: {}); last amplitudes {sync_amp:.1}° and {:.1}°",
            a.converged,
            a.amplitude_pp_deg
        );
    }
    let tuned = Tuned {
        sim: p.clone(),
        f_sync,
        async_gain: a.value,
        sync_amplitude_pp_deg: sync_amp,
        sync_converged: sync_ok,
        async_amplitude_pp_deg: a.amplitude_pp_deg,
        async_converged: a.converged,
        async_t0_points: points,
    };
    std::fs::write(
        ctx.output("tuning.json")?,
        serde_json::to_string_pretty(&tuned)?,
    )?;
    Ok(())
}

fn settings_note(t: &Tuned) -> String {
    format!(
        "Runs: Δt = {} s, {} s, φ(0) = {} rad, {} integration, FIR per §D.1.3 ({} normalisation, {} form, {} velocity input), f#sub[s] = {} Hz, κ = {}. Forces tuned as in §D.1.4: F#sub[s] = {:.3} N gives {:.1}° at K#sub[r] = 1 (thesis: 2.72 N, 117°); the asynchronous gain μF#sub[a]/(LT) = {:.4} N rad#super[−1] gives {:.1}° as the largest K#sub[r] = 0 amplitude over {} log-spaced t#sub[0]/T#sub[n] (where the thesis tuned is not stated).",
        t.sim.dt,
        t.sim.duration,
        t.sim.phi0,
        t.sim.method,
        t.sim.fir,
        t.sim.dsa.replace('_', " "),
        t.sim.velocity.replace('_', " "),
        t.sim.freq_sync,
        t.sim.kappa,
        t.f_sync,
        t.sync_amplitude_pp_deg,
        t.async_gain,
        t.async_amplitude_pp_deg,
        t.async_t0_points.len()
    )
}

// ---------------------------------------------------------------------------
// The K_r × t0/T_n sweep.

/// Fig 4.3b–c grid and the bridge-origin search.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ch4Sweep {
    /// K_r points over [0, 1] and t0/T_n points over `t0_range` (the text
    /// gives the ranges only; the public code uses 100 × 100, log-spaced t0).
    pub n_kr: usize,
    pub n_t0: usize,
    pub t0_range: (f64, f64),
    pub log_spacing: bool,
    /// Bracket and bisection steps of the bridge origin (K_r = 0, f = f_s).
    pub bridge_bracket: (f64, f64),
    pub bridge_iterations: usize,
}

impl Default for Ch4Sweep {
    fn default() -> Self {
        Self {
            n_kr: 100,
            n_t0: 100,
            t0_range: (0.01, 1.0),
            log_spacing: true,
            bridge_bracket: (0.1, 0.4),
            bridge_iterations: 12,
        }
    }
}

impl Params for Ch4Sweep {
    fn check(&self) -> Rule {
        at_least("n_kr", self.n_kr, 2)?;
        at_least("n_t0", self.n_t0, 2)?;
        at_most(
            "n_kr × n_t0",
            self.n_kr.saturating_mul(self.n_t0),
            MAX_POINTS,
        )?;
        positive_range("t0_range", self.t0_range)?;
        positive_range("bridge_bracket", self.bridge_bracket)?;
        at_least("bridge_iterations", self.bridge_iterations, 1)?;
        at_most("bridge_iterations", self.bridge_iterations, 60)
    }
}

pub fn fig4_3_sweep() -> Stage {
    with_tuning(Stage::new("fig4_3_sweep", file!(), run_sweep).section("ch4_sweep"))
        .outputs(&["cells.parquet", "summary.json"])
}

fn run_sweep(ctx: &Ctx, p: &Ch4Sweep) -> Result<()> {
    let b = load(ctx)?;
    let grid = HybridGrid {
        k_r: (0.0, 1.0),
        n_kr: p.n_kr,
        t0_over_tn: p.t0_range,
        n_t0: p.n_t0,
        t0_spacing: if p.log_spacing {
            Spacing::Log
        } else {
            Spacing::Linear
        },
    };
    let bar = ctx.progress(grid.len() as u64, "hawkmoth cells");
    let cells: Mutex<Vec<Option<SteadyState>>> = Mutex::new(vec![None; grid.len()]);
    sweep_for_each(&b.model, &grid, &b.opt, |i, s| {
        cells.lock().unwrap()[i] = Some(s);
        bar.inc(1);
    });
    bar.finish_and_clear();
    let cells: Vec<SteadyState> = cells
        .into_inner()
        .unwrap()
        .into_iter()
        .collect::<Option<_>>()
        .ok_or_else(|| anyhow!("a sweep cell did not report"))?;
    let origin = bridge_origin(
        &b.model,
        &b.opt,
        p.bridge_bracket.0,
        p.bridge_bracket.1,
        p.bridge_iterations,
    );
    ctx.metric("bridge_origin_t0_over_tn", origin.unwrap_or(f64::NAN))?;
    let summary = serde_json::json!({ "bridge_origin_t0_over_tn": origin });
    std::fs::write(
        ctx.output("summary.json")?,
        serde_json::to_string_pretty(&summary)?,
    )?;
    ctx.metric("cells", cells.len())?;
    ctx.metric("cells_failed", cells.iter().filter(|c| !c.ok).count())?;
    ctx.metric(
        "cells_entrained",
        cells
            .iter()
            .filter(|c| (c.f_over_fs - 1.0).abs() < 0.01)
            .count(),
    )?;
    let f = |g: fn(&SteadyState) -> f64| cells.iter().map(g).collect::<Vec<f64>>();
    table::write(
        &ctx.output("cells.parquet")?,
        vec![
            Col::f64("k_r", f(|c| c.k_r)),
            Col::f64("t0_over_tn", f(|c| c.t0_over_tn)),
            Col::f64("r3", f(|c| c.r3)),
            Col::f64("frequency_hz", f(|c| c.frequency_refined_hz)),
            Col::f64("f_over_fs", f(|c| c.f_over_fs)),
            Col::f64("amplitude_pp_deg", f(|c| c.amplitude_pp_deg)),
            Col::f64("amplitude_sd_deg", f(|c| c.amplitude_sd_deg)),
            Col::f64("power_w", f(|c| c.power_w)),
            Col::f64("aero_power_w", f(|c| c.aero_power_w)),
            Col::f64("max_async_force_n", f(|c| c.max_async_force_n)),
            Col::i64("ok", cells.iter().map(|c| c.ok as i64).collect()),
        ],
    )
}

/// The sweep read back on its grid (x = K_r, y = log10 t0/T_n).
struct Cells {
    kr: Vec<f64>,
    t0: Vec<f64>,
    cols: std::collections::BTreeMap<&'static str, Vec<f64>>,
    ux: Vec<f64>,
    uy: Vec<f64>,
}

fn read_cells(ctx: &Ctx) -> Result<Cells> {
    let path = ctx.input("fig4_3_sweep", "cells.parquet")?;
    let df = table::read(path)?;
    let kr = table::f64s(&df, "k_r", path)?;
    let t0 = table::f64s(&df, "t0_over_tn", path)?;
    let mut cols = std::collections::BTreeMap::new();
    for c in [
        "f_over_fs",
        "power_w",
        "amplitude_sd_deg",
        "amplitude_pp_deg",
    ] {
        cols.insert(c, table::f64s(&df, c, path)?);
    }
    let uniq = |v: &[f64]| {
        let mut u = v.to_vec();
        u.sort_by(|a, b| a.total_cmp(b));
        u.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
        u
    };
    let (ux, uy) = (uniq(&kr), uniq(&t0));
    Ok(Cells {
        kr,
        t0,
        cols,
        ux,
        uy,
    })
}

impl Cells {
    fn heatmap(&self, col: &str, scale: f64, z_label: &str) -> Result<Heatmap> {
        let v = &self.cols[col];
        let mut z = vec![vec![f64::NAN; self.ux.len()]; self.uy.len()];
        for k in 0..v.len() {
            let i = self
                .ux
                .iter()
                .position(|&x| (x - self.kr[k]).abs() < 1e-12)
                .ok_or_else(|| anyhow!("K_r off the grid"))?;
            let j = self
                .uy
                .iter()
                .position(|&x| (x - self.t0[k]).abs() < 1e-12)
                .ok_or_else(|| anyhow!("t0/T_n off the grid"))?;
            z[j][i] = v[k] * scale;
        }
        Ok(Heatmap {
            x: self.ux.clone(),
            y: self.uy.iter().map(|v| v.log10()).collect(),
            z,
            x_label: "K_r".into(),
            y_label: "log10 t0/T_n".into(),
            z_label: z_label.into(),
            ..Default::default()
        })
    }
    fn data(&self, col: &'static str) -> Vec<Col> {
        vec![
            Col::f64("k_r", self.kr.clone()),
            Col::f64("t0_over_tn", self.t0.clone()),
            Col::f64(col, self.cols[col].clone()),
        ]
    }
    /// The cells as the §4.5.2 findings read them.
    fn finding_cells(&self) -> Vec<Cell> {
        (0..self.kr.len())
            .map(|k| Cell {
                k_r: self.kr[k],
                t0_over_tn: self.t0[k],
                f_over_fs: self.cols["f_over_fs"][k],
                power_w: self.cols["power_w"][k],
            })
            .collect()
    }
    fn grid_note(&self) -> String {
        format!(
            "{} K#sub[r] × {} t#sub[0]/T#sub[n] cells, t#sub[0]/T#sub[n] {:.2}–{:.2} on a log axis (the text gives the ranges, not the resolution)",
            self.ux.len(),
            self.uy.len(),
            self.uy[0],
            self.uy[self.uy.len() - 1]
        )
    }
}

/// Entrained: |f/f_s − 1| below this (as the sweep's `cells_entrained`).
const ENTRAINED_TOL: f64 = 0.01;

/// M. sexta's K_r and t0/T_n as computed by `ch4_estimates`.
fn msexta_point(ctx: &Ctx) -> Result<(f64, f64)> {
    let e: Estimates = serde_json::from_slice(&std::fs::read(
        ctx.input("ch4_estimates", "estimates.json")?,
    )?)?;
    Ok((e.k_r, e.msexta_t0_over_tn))
}

pub fn fig4_3b() -> Stage {
    with_tuning(Stage::new("fig4_3b", file!(), run_fig4_3b))
        .input("fig4_3_sweep", "cells.parquet")
        .input("ch4_estimates", "estimates.json")
        .outputs(&[figure::OUTPUTS.as_slice(), &[evidence::FINDINGS]].concat())
}

fn run_fig4_3b(ctx: &Ctx, _: &NoParams) -> Result<()> {
    let b = load(ctx)?;
    let c = read_cells(ctx)?;
    let (kr, t0) = msexta_point(ctx)?;
    let verdict = evidence::publish_findings(
        ctx,
        "Figure 4.3b",
        "Fig 4.3b caption, §4.5.2",
        &[(
            "We observed high-power flapping at both extremes, but intermediate modes only generated significant power along a bridge where the rate of stretch activation produces asynchronous wingstrokes at the same frequency as the synchronous drive (25 Hz)",
            power_only_on_bridge(&c.finding_cells(), 0.5, ENTRAINED_TOL),
        )],
    )?;
    let mut map = c.heatmap("power_w", 1e3, "cycle-averaged power (mW)")?;
    map.overlays.extend(marker(kr, t0.log10(), 0.03, 0.06));
    let svg = map.to_svg().map_err(anyhow::Error::msg)?;
    figure::publish(
        ctx,
        "Figure 4.3b",
        "Power of emergent wingbeats over K_r × t0/T_n (simulated hawkmoth)",
        &format!(
            "Cycle-averaged muscle power, ∮(F#sub[m]/T) dφ over the last {} whole cycles divided by their duration, of every cell of the sweep ({}). +: M. sexta at the K#sub[r] = {kr:.2} and t#sub[0]/T#sub[n] = {t0:.2} we compute (thesis: 0.6 and 0.54). The thesis's colour scale is not stated; ours is linear in mW. {verdict} {}",
            b.tuned.sim.power_cycles,
            c.grid_note(),
            settings_note(&b.tuned)
        ),
        Source::Simulation {
            model: MODEL.into(),
        },
        &svg,
        c.data("power_w"),
    )
}

pub fn fig4_3c() -> Stage {
    with_tuning(Stage::new("fig4_3c", file!(), run_fig4_3c))
        .input("fig4_3_sweep", "cells.parquet")
        .input("fig4_3_sweep", "summary.json")
        .input("ch4_estimates", "estimates.json")
        .outputs(&[figure::OUTPUTS.as_slice(), &[evidence::FINDINGS]].concat())
}

fn run_fig4_3c(ctx: &Ctx, _: &NoParams) -> Result<()> {
    let b = load(ctx)?;
    let c = read_cells(ctx)?;
    let (kr, t0) = msexta_point(ctx)?;
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(ctx.input("fig4_3_sweep", "summary.json")?)?)?;
    let origin = summary["bridge_origin_t0_over_tn"].as_f64();
    let verdict = evidence::publish_findings(
        ctx,
        "Figure 4.3c",
        "§4.5.2",
        &[(
            "As the synchronous forcing becomes stronger relative to the asynchronous dynamics, the region near the bridge origin (t0/T_n ≈ 0.2) becomes entrained to the synchronous frequency",
            entrained_near_bridge(
                &c.finding_cells(),
                origin.unwrap_or(f64::NAN),
                ENTRAINED_TOL,
            ),
        )],
    )?;
    let mut map = c.heatmap("f_over_fs", 1.0, "f / f_s")?;
    map.overlays.extend(marker(kr, t0.log10(), 0.03, 0.06));
    if let Some(o) = origin {
        map.overlays.extend(marker(0.0, o.log10(), 0.03, 0.06));
    }
    let origin_txt = origin.map_or("not bracketed".to_string(), |o| format!("t#sub[0]/T#sub[n] = {o:.3} (+ on the K#sub[r] = 0 edge; thesis ≈ 0.2), by bisection of K#sub[r] = 0 runs independent of the grid"));
    let svg = map.to_svg().map_err(anyhow::Error::msg)?;
    figure::publish(
        ctx,
        "Figure 4.3c",
        "Emergent frequency over K_r × t0/T_n (simulated hawkmoth)",
        &format!(
            "Emergent wingbeat frequency (FFT peak of the last {} % of each run, refined by parabolic interpolation of the log magnitude) divided by the drive f#sub[s] = {} Hz; f/f#sub[s] = 1 is entrainment, the bridge runs from K#sub[r] = 0 at the bridge origin, {origin_txt}. The thesis's grey boundary line is not defined in the text and is not drawn. +: M. sexta (K#sub[r] = {kr:.2}, t#sub[0]/T#sub[n] = {t0:.2}). Grid: {}. {verdict} {}",
            b.tuned.sim.window * 100.0,
            b.tuned.sim.freq_sync,
            c.grid_note(),
            settings_note(&b.tuned)
        ),
        Source::Simulation {
            model: MODEL.into(),
        },
        &svg,
        c.data("f_over_fs"),
    )
}

// ---------------------------------------------------------------------------
// Fig 4.4a: the one-parameter kernel.

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Fig44a {
    /// r3 (s⁻¹): the M. sexta mean of Fig 4.2d (the fitted r3, r4 are not given).
    pub r3: f64,
    pub kappa: f64,
    /// FIR sample time and run length (s) of §D.1.3.
    pub dt: f64,
    pub duration: f64,
}

impl Default for Fig44a {
    fn default() -> Self {
        Self {
            r3: 123.4,
            kappa: KAPPA_MSEXTA,
            dt: 1e-4,
            duration: 5.0,
        }
    }
}

impl Params for Fig44a {
    fn check(&self) -> Rule {
        positive("r3", self.r3)?;
        positive("kappa", self.kappa)?;
        step_budget(("duration", self.duration), ("dt", self.dt), MAX_STEPS)
    }
}

pub fn fig4_4a() -> Stage {
    Stage::new("fig4_4a", file!(), run_fig4_4a).outputs(&figure::OUTPUTS)
}

fn run_fig4_4a(ctx: &Ctx, p: &Fig44a) -> Result<()> {
    let k = Kernel::new(p.r3, p.kappa);
    let fir = FirKernel::build(&k, p.dt, p.duration, FirConvention::Text);
    let t_cut = fir.len() as f64 * p.dt;
    let t_end = t_cut * 1.3;
    let n = 400;
    let t: Vec<f64> = (0..=n).map(|i| t_end * i as f64 / n as f64).collect();
    let peak = k.g(k.t0());
    let g: Vec<f64> = t.iter().map(|&x| k.g(x) / peak).collect();
    let every = (fir.len() / 60).max(1);
    let tap_t: Vec<f64> = (0..fir.len())
        .step_by(every)
        .map(|i| i as f64 * p.dt * 1e3)
        .collect();
    let tap_v: Vec<f64> = (0..fir.len())
        .step_by(every)
        .map(|i| fir.taps[i] / p.dt / peak)
        .collect();
    ctx.metric("t0_coefficient", t0_coefficient(p.kappa))?;
    ctx.metric("t0_ms", k.t0() * 1e3)?;
    ctx.metric("fir_taps", fir.len())?;
    ctx.metric("fir_dc_gain", fir.dc_gain())?;
    let chart = LineChart {
        x_label: "time after stretch (ms)".into(),
        y_label: "g(t) / g(t0)".into(),
        series: vec![
            Series {
                label: "Eq. D.2 kernel".into(),
                x: t.iter().map(|x| x * 1e3).collect(),
                y: g.clone(),
                style: SeriesStyle::Line,
                colour: Some(0),
            },
            Series {
                label: "FIR taps / Δt (every few)".into(),
                x: tap_t.clone(),
                y: tap_v.clone(),
                style: SeriesStyle::Points,
                colour: Some(1),
            },
            Series {
                label: format!("t0 = {:.2} ms", k.t0() * 1e3),
                x: vec![k.t0() * 1e3; 2],
                y: vec![0.0, 1.0],
                style: SeriesStyle::Dashed,
                colour: Some(7),
            },
            Series {
                label: "1 % truncation".into(),
                x: vec![t_cut * 1e3; 2],
                y: vec![0.0, 0.2],
                style: SeriesStyle::Dashed,
                colour: Some(2),
            },
        ],
        legend: true,
        ..Default::default()
    };
    let svg = chart.to_svg().map_err(anyhow::Error::msg)?;
    figure::publish(
        ctx,
        "Figure 4.4a",
        "The one-parameter delayed-stretch-activation kernel",
        &format!(
            "The reduced kernel g(t) = (−e#super[−r#sub[3]t] + e#super[−r#sub[4]t])/g#sub[0] (Eq. D.2) with r#sub[4] = κ r#sub[3], κ = {}, normalised to its peak at t#sub[0] = ln κ/(r#sub[3] (κ − 1)) = {:.4}/r#sub[3] (Eq. D.4–D.5), and the {} taps of its FIR (sampled every {} s, unit area, truncated below 1 % of the peak; §D.1.3). The thesis fits r#sub[3] and r#sub[4] to the M. sexta stress trace; the fitted values are not printed, so we draw the kernel at the reported mean r#sub[3] = {} s#super[−1] (Fig. 4.2d) and do not show the data.",
            p.kappa,
            t0_coefficient(p.kappa),
            fir.len(),
            p.dt,
            p.r3
        ),
        Source::Analytic {
            equations: "Eq. D.2–D.5".into(),
        },
        &svg,
        vec![
            Col::f64("t_ms", t.iter().map(|x| x * 1e3).collect()),
            Col::f64("g_over_peak", g),
        ],
    )
}

// ---------------------------------------------------------------------------
// Fig 4.5: spectra along K_r at six t0/T_n.

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Fig45 {
    /// t0/T_n of the six rows (the text does not list them; these are the
    /// public code's spectrum figures).
    pub rows: Vec<f64>,
    pub n_kr: usize,
    /// Frequency axis 0–`fmax_hz`, pooled to at most `frequency_bins` cells.
    pub fmax_hz: f64,
    pub frequency_bins: usize,
}

impl Default for Fig45 {
    fn default() -> Self {
        Self {
            rows: FIG4_5_ROWS_REFERENCE.to_vec(),
            n_kr: 50,
            fmax_hz: 75.0,
            frequency_bins: 100,
        }
    }
}

impl Params for Fig45 {
    fn check(&self) -> Rule {
        all_positive("rows", &self.rows)?;
        at_least("n_kr", self.n_kr, 2)?;
        at_most("n_kr", self.n_kr, 10_000)?;
        positive("fmax_hz", self.fmax_hz)?;
        at_least("frequency_bins", self.frequency_bins, 1)?;
        at_most("frequency_bins", self.frequency_bins, 10_000)
    }
}

pub fn fig4_5() -> Stage {
    with_tuning(Stage::new("fig4_5", file!(), run_fig4_5)).outputs(&figure::OUTPUTS)
}

fn run_fig4_5(ctx: &Ctx, p: &Fig45) -> Result<()> {
    let b = load(ctx)?;
    let mut rows_sorted = p.rows.clone();
    rows_sorted.sort_by(|a, c| c.total_cmp(a)); // t0 decreasing, top to bottom
    let rows = spectrum_rows(&b.model, &rows_sorted, p.n_kr, p.fmax_hz, &b.opt);
    let (mut c_t0, mut c_kr, mut c_f, mut c_a) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut panels = Vec::new();
    for row in &rows {
        let n_bins = row
            .spectra
            .iter()
            .map(|s| s.amplitude.len())
            .min()
            .unwrap_or(0);
        if n_bins == 0 {
            bail!("empty spectrum at t0/T_n = {}", row.t0_over_tn);
        }
        let df = row.spectra[0].df_hz;
        let pool = n_bins.div_ceil(p.frequency_bins.max(1));
        let n_cells = n_bins.div_ceil(pool);
        let fy: Vec<f64> = (0..n_cells)
            .map(|j| (j * pool) as f64 * df + 0.5 * (pool - 1) as f64 * df)
            .collect();
        let mut z = vec![vec![0.0; row.k_r.len()]; n_cells];
        for (i, s) in row.spectra.iter().enumerate() {
            let top = s.amplitude[1..n_bins]
                .iter()
                .copied()
                .fold(1e-300, f64::max);
            for j in 0..n_cells {
                let hi = ((j + 1) * pool).min(n_bins);
                let v = s.amplitude[j * pool..hi]
                    .iter()
                    .copied()
                    .fold(0.0, f64::max)
                    / top;
                z[j][i] = v.min(1.0);
                c_t0.push(row.t0_over_tn);
                c_kr.push(row.k_r[i]);
                c_f.push(fy[j]);
                c_a.push(v);
            }
        }
        panels.push((
            format!("t0/T_n = {}", row.t0_over_tn),
            Heatmap {
                x: row.k_r.clone(),
                y: fy,
                z,
                x_label: "K_r".into(),
                y_label: "frequency (Hz)".into(),
                z_label: "FFT amplitude / peak".into(),
                z_range: Some((0.0, 1.0)),
                ..Default::default()
            },
        ));
    }
    let svg = Heatmap::grid_svg(&panels, 2).map_err(anyhow::Error::msg)?;
    let list = rows_sorted
        .iter()
        .map(|v| v.to_string())
        .collect::<Vec<_>>()
        .join(", ");
    figure::publish(
        ctx,
        "Figure 4.5",
        "Fourier transform of simulated wingbeats against K_r",
        &format!(
            "Right-hand panels of Fig. 4.5: single-sided FFT amplitude of the wing angle over the last {} % of each run, 0–{} Hz (max-pooled to about {} bins), against K#sub[r] ({} values) at t#sub[0]/T#sub[n] = {list} (decreasing down the page; the thesis does not list its six rows, these are the public code's). Each K#sub[r] column is divided by its own largest non-DC amplitude (the thesis's normalisation is not stated). The left-hand panel (f/f#sub[s] over K#sub[r] × t#sub[0]/T#sub[n]) is Fig. 4.3c. {}",
            b.tuned.sim.window * 100.0,
            p.fmax_hz,
            p.frequency_bins,
            p.n_kr,
            settings_note(&b.tuned)
        ),
        Source::Simulation {
            model: MODEL.into(),
        },
        &svg,
        vec![
            Col::f64("t0_over_tn", c_t0),
            Col::f64("k_r", c_kr),
            Col::f64("f_hz", c_f),
            Col::f64("amplitude_over_peak", c_a),
        ],
    )
}

// ---------------------------------------------------------------------------
// Fig D.7: K_r = 0 frequency, simulation against the linearisation.

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FigD7 {
    pub n_points: usize,
    pub t0_range: (f64, f64),
    /// Runs below this peak-to-peak amplitude (deg) count as stationary.
    pub min_amplitude_deg: f64,
}

impl Default for FigD7 {
    fn default() -> Self {
        Self {
            n_points: 60,
            t0_range: (0.01, 1.0),
            min_amplitude_deg: 1.0,
        }
    }
}

impl Params for FigD7 {
    fn check(&self) -> Rule {
        at_least("n_points", self.n_points, 2)?;
        at_most("n_points", self.n_points, 10_000)?;
        positive_range("t0_range", self.t0_range)?;
        non_negative("min_amplitude_deg", self.min_amplitude_deg)
    }
}

pub fn fig_d7() -> Stage {
    with_tuning(Stage::new("fig_d7", file!(), run_fig_d7))
        .outputs(&[figure::OUTPUTS.as_slice(), &[evidence::FINDINGS]].concat())
}

fn run_fig_d7(ctx: &Ctx, p: &FigD7) -> Result<()> {
    let b = load(ctx)?;
    let t0s = log_points(p.t0_range.0, p.t0_range.1, p.n_points);
    let (pts, cp) = fig_d7_points(&b.model, &t0s, &b.opt);
    let g = effective_gain(&b.model, &b.opt);
    let kappa = b.model.forcing.kernel.kappa;
    let fs = b.model.forcing.freq_sync;
    let lin_bridge =
        t0_for_linear_frequency(&b.model.mech, kappa, g, fs, p.t0_range.0, p.t0_range.1);
    ctx.metric("critical_t0_over_tn", cp.t0_over_tn)?;
    ctx.metric("critical_frequency_hz", cp.frequency_hz)?;
    ctx.metric("critical_t0_over_tn_zero_gain", cp.t0_over_tn_zero_gain)?;
    ctx.metric("linear_bridge_t0_over_tn", lin_bridge.unwrap_or(f64::NAN))?;
    let osc: Vec<_> = pts
        .iter()
        .filter(|q| q.sim_amplitude_pp_deg >= p.min_amplitude_deg)
        .collect();
    let lin: Vec<_> = pts
        .iter()
        .filter(|q| q.t0_over_tn >= cp.t0_over_tn)
        .collect();
    // the FFT's bin over f_s is the resolution of the simulated f/f_s
    let resolution = 1.0 / (b.tuned.sim.duration * b.tuned.sim.window * b.model.forcing.freq_sync);
    let verdict = evidence::publish_findings(
        ctx,
        "Figure D.7",
        "App D.1.4, Fig D.7",
        &[
            (
                "As the time to peak force from delayed stretch activation (t0) is increased the system undergoes a bifurcation in which steady wingbeats emerge",
                oscillation_emerges_with_t0(
                    &pts.iter()
                        .map(|q| (q.t0_over_tn, q.sim_amplitude_pp_deg))
                        .collect::<Vec<_>>(),
                    p.min_amplitude_deg,
                    cp.t0_over_tn,
                ),
            ),
            (
                "The emergent wingbeat frequency in simulation decreases as t0 is increased",
                frequency_falls_with_t0(
                    &osc.iter()
                        .map(|q| (q.t0_over_tn, q.sim_f_over_fs))
                        .collect::<Vec<_>>(),
                    resolution,
                ),
            ),
        ],
    )?;
    let x = |v: f64| v.log10();
    let y_hi = osc
        .iter()
        .map(|q| q.sim_f_over_fs)
        .chain(lin.iter().map(|q| q.linear_f_over_fs))
        .fold(1.2, f64::max);
    let chart = LineChart {
        x_label: "log10 t0/T_n".into(),
        y_label: "f / f_s".into(),
        series: vec![
            Series {
                label: "simulation (K_r = 0)".into(),
                x: osc.iter().map(|q| x(q.t0_over_tn)).collect(),
                y: osc.iter().map(|q| q.sim_f_over_fs).collect(),
                style: SeriesStyle::Points,
                colour: Some(0),
            },
            Series {
                label: "linearised frequency".into(),
                x: lin.iter().map(|q| x(q.t0_over_tn)).collect(),
                y: lin.iter().map(|q| q.linear_f_over_fs).collect(),
                style: SeriesStyle::Line,
                colour: Some(1),
            },
            Series {
                label: format!("critical t0/T_n = {:.3}", cp.t0_over_tn),
                x: vec![x(cp.t0_over_tn); 2],
                y: vec![0.0, y_hi],
                style: SeriesStyle::Dashed,
                colour: Some(7),
            },
            Series {
                label: "f = f_s".into(),
                x: vec![x(p.t0_range.0), x(p.t0_range.1)],
                y: vec![1.0, 1.0],
                style: SeriesStyle::Dashed,
                colour: Some(2),
            },
        ],
        y_range: Some((0.0, y_hi)),
        legend: true,
        ..Default::default()
    };
    let svg = chart.to_svg().map_err(anyhow::Error::msg)?;
    figure::publish(
        ctx,
        "Figure D.7",
        "Emergent frequency at K_r = 0: simulation and linearisation",
        &format!(
            "Emergent frequency over f#sub[s] of purely asynchronous (K#sub[r] = 0) runs at {} log-spaced t#sub[0]/T#sub[n] (points; runs whose amplitude stays below {}° are left out), and of the linearisation about rest (line). The thesis's linear analysis is in its SI; ours adapts the Ch3 Hopf analysis (Eq. 3.26–3.31) to Eq. 4.2 with the unit-area kernel of Eq. D.2 and the effective gain of the discrete filter ({g:.4} N rad#super[−1]): oscillations grow above the critical t#sub[0]/T#sub[n] = {:.3} (dashed; {:.3} in the zero-gain limit), at {:.1} Hz there. The linear frequency equals f#sub[s] at t#sub[0]/T#sub[n] = {}. {verdict} {}",
            p.n_points,
            p.min_amplitude_deg,
            cp.t0_over_tn,
            cp.t0_over_tn_zero_gain,
            cp.frequency_hz,
            lin_bridge.map_or("— (not bracketed)".to_string(), |v| format!("{v:.3}")),
            settings_note(&b.tuned)
        ),
        Source::Simulation {
            model: MODEL.into(),
        },
        &svg,
        vec![
            Col::f64("t0_over_tn", pts.iter().map(|q| q.t0_over_tn).collect()),
            Col::f64(
                "sim_f_over_fs",
                pts.iter().map(|q| q.sim_f_over_fs).collect(),
            ),
            Col::f64(
                "sim_amplitude_pp_deg",
                pts.iter().map(|q| q.sim_amplitude_pp_deg).collect(),
            ),
            Col::f64(
                "linear_growth_rate",
                pts.iter().map(|q| q.linear_growth_rate).collect(),
            ),
            Col::f64(
                "linear_f_over_fs",
                pts.iter().map(|q| q.linear_f_over_fs).collect(),
            ),
        ],
    )
}

// ---------------------------------------------------------------------------
// Fig D.8: amplitude variation.

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FigD8 {
    /// K_r of panel (a) (0.2 in the thesis).
    pub k_r: f64,
    /// The three t0/T_n of panel (a), (i)–(iii) (not given in the text).
    pub t0_over_tn: Vec<f64>,
    /// Seconds shown at the end of each run, and the vertical offset (deg) between traces.
    pub show_s: f64,
    pub offset_deg: f64,
}

impl Default for FigD8 {
    fn default() -> Self {
        Self {
            k_r: 0.2,
            t0_over_tn: vec![0.5, 0.2, 0.1],
            show_s: 0.5,
            offset_deg: 250.0,
        }
    }
}

impl Params for FigD8 {
    fn check(&self) -> Rule {
        between("k_r", self.k_r, 0.0, 1.0)?;
        all_positive("t0_over_tn", &self.t0_over_tn)?;
        positive("show_s", self.show_s)?;
        non_negative("offset_deg", self.offset_deg)
    }
}

pub fn fig_d8a() -> Stage {
    with_tuning(Stage::new("fig_d8a", file!(), run_fig_d8a).section("fig_d8"))
        .outputs(&figure::OUTPUTS)
}

fn run_fig_d8a(ctx: &Ctx, p: &FigD8) -> Result<()> {
    let b = load(ctx)?;
    let keep = Keep {
        trajectory_every: 1,
        spectrum_max_hz: None,
    };
    let labels = ["i", "ii", "iii", "iv", "v", "vi"];
    let mut series = Vec::new();
    let (mut c_case, mut c_t, mut c_phi) = (Vec::new(), Vec::new(), Vec::new());
    for (k, &t0) in p.t0_over_tn.iter().enumerate() {
        let run = simulate(&b.model.with_point(p.k_r, t0), &b.opt, &keep);
        let tr = run
            .trajectory
            .ok_or_else(|| anyhow!("trajectory not kept"))?;
        let t_end = *tr.t.last().unwrap_or(&0.0);
        let from =
            tr.t.iter()
                .position(|&t| t >= t_end - p.show_s)
                .unwrap_or(0);
        let off = -(k as f64) * p.offset_deg;
        let t: Vec<f64> = tr.t[from..].to_vec();
        let phi: Vec<f64> = tr.phi[from..].iter().map(|v| v.to_degrees()).collect();
        let mean = phi.iter().sum::<f64>() / phi.len().max(1) as f64;
        let peaks = find_peaks(&phi, mean);
        let label = labels.get(k).copied().unwrap_or("");
        ctx.metric(
            &format!("amplitude_sd_deg_{label}"),
            run.summary.amplitude_sd_deg,
        )?;
        series.push(Series {
            label: format!(
                "({label}) t0/T_n = {t0}, SD {:.2}°",
                run.summary.amplitude_sd_deg
            ),
            x: t.clone(),
            y: phi.iter().map(|v| v + off).collect(),
            style: SeriesStyle::Line,
            colour: Some(k),
        });
        series.push(Series {
            label: format!("peaks ({label})"),
            x: peaks.iter().map(|&i| t[i]).collect(),
            y: peaks.iter().map(|&i| phi[i] + off).collect(),
            style: SeriesStyle::Points,
            colour: Some(3),
        });
        c_case.extend(std::iter::repeat_n(label.to_string(), t.len()));
        c_t.extend(t);
        c_phi.extend(phi);
    }
    let chart = LineChart {
        x_label: "time (s)".into(),
        y_label: "wing angle (deg, traces offset)".into(),
        series,
        legend: true,
        ..Default::default()
    };
    let svg = chart.to_svg().map_err(anyhow::Error::msg)?;
    let list = p
        .t0_over_tn
        .iter()
        .map(|v| v.to_string())
        .collect::<Vec<_>>()
        .join(", ");
    figure::publish(
        ctx,
        "Figure D.8a",
        "Wing angle at three t0/T_n for K_r = 0.2",
        &format!(
            "The last {} s of the wing angle at K#sub[r] = {} and t#sub[0]/T#sub[n] = {list} (our choice: the text does not give its three values), each trace shifted down by {}°; dots mark the positive peaks (local maxima above the mean) used for the stroke-to-stroke amplitude variation, the standard deviation of peak-to-peak angles (in the legend). {}",
            p.show_s,
            p.k_r,
            p.offset_deg,
            settings_note(&b.tuned)
        ),
        Source::Simulation {
            model: MODEL.into(),
        },
        &svg,
        vec![
            Col::str("case", c_case),
            Col::f64("t_s", c_t),
            Col::f64("phi_deg", c_phi),
        ],
    )
}

pub fn fig_d8b() -> Stage {
    with_tuning(Stage::new("fig_d8b", file!(), run_fig_d8b).section("fig_d8"))
        .input("fig4_3_sweep", "cells.parquet")
        .outputs(&figure::OUTPUTS)
}

fn run_fig_d8b(ctx: &Ctx, p: &FigD8) -> Result<()> {
    let b = load(ctx)?;
    let c = read_cells(ctx)?;
    let mut map = c.heatmap(
        "amplitude_sd_deg",
        1.0,
        "SD of peak-to-peak amplitude (deg)",
    )?;
    for &t0 in &p.t0_over_tn {
        map.overlays.extend(marker(p.k_r, t0.log10(), 0.03, 0.06));
    }
    let svg = map.to_svg().map_err(anyhow::Error::msg)?;
    figure::publish(
        ctx,
        "Figure D.8b",
        "Stroke-to-stroke amplitude variation over K_r × t0/T_n",
        &format!(
            "Standard deviation of the peak-to-peak wing angles in the last {} % of every run of the sweep ({}); large at the regime boundaries, small on the bridge and in the entrained region. +: the three runs of panel (a). {}",
            b.tuned.sim.window * 100.0,
            c.grid_note(),
            settings_note(&b.tuned)
        ),
        Source::Simulation {
            model: MODEL.into(),
        },
        &svg,
        c.data("amplitude_sd_deg"),
    )
}

// ---------------------------------------------------------------------------
// K_r of M. sexta (Eq D.11–D.12) and the IIR correction (§D.1.2).

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ch4Estimates {
    /// F_a/(F_a + F_tet) of Eq D.11 as printed (≈ 0.12).
    pub ratio: f64,
    /// Mean dSA and tetanic stresses (kN m⁻², §4.3.3), for the ratio they imply.
    pub f_a_kpa: f64,
    pub f_tet_kpa: f64,
    /// M. sexta t0: the delay of the dSA peak after the end of the stretch
    /// (29.0 ms) plus the stretch ramp at the in-vivo rate (our reading; it
    /// reproduces t0/T_n = 0.54).
    pub dsa_delay_s: f64,
    pub wingbeat_hz: f64,
    /// Kernel of the IIR correction: the reported mean r3 (s⁻¹) and κ, K3 = K4
    /// (the 7-parameter fit of Eq D.1 is not printed).
    pub r3: f64,
    pub kappa: f64,
    /// System rate of the dSA FIR filter (the thesis's Δt = 1e-4 s, §D.1.3).
    pub fir_rate_hz: f64,
}

impl Default for Ch4Estimates {
    fn default() -> Self {
        Self {
            ratio: 0.12,
            f_a_kpa: 32.1,
            f_tet_kpa: 203.0,
            dsa_delay_s: 0.029,
            wingbeat_hz: 25.0,
            r3: 123.4,
            kappa: KAPPA_MSEXTA,
            fir_rate_hz: 10_000.0,
        }
    }
}

impl Params for Ch4Estimates {
    fn check(&self) -> Rule {
        between("ratio", self.ratio, f64::MIN_POSITIVE, 1.0 - f64::EPSILON)?;
        positive("f_a_kpa", self.f_a_kpa)?;
        positive("f_tet_kpa", self.f_tet_kpa)?;
        positive("dsa_delay_s", self.dsa_delay_s)?;
        positive("wingbeat_hz", self.wingbeat_hz)?;
        positive("r3", self.r3)?;
        between("kappa", self.kappa, f64::MIN_POSITIVE, 1.0 - f64::EPSILON)?;
        positive("fir_rate_hz", self.fir_rate_hz)
    }
}

#[derive(Debug, Serialize, Deserialize)]
struct Estimates {
    k_r: f64,
    k_r_from_stresses: f64,
    msexta_t0_over_tn: f64,
    max_async_force_n: f64,
    f_sync_n: f64,
    iir_correction_factor: f64,
    pulse_width_s: f64,
}

pub fn ch4_estimates() -> Stage {
    with_tuning(Stage::new("ch4_estimates", file!(), run_estimates)).outputs(&["estimates.json"])
}

/// K_r (Eq D.11 = D.12) and t0/T_n of M. sexta from a dSA/total force ratio
/// and a dSA delay after a stretch ramp of width `ramp_s`: the largest
/// asynchronous force of the purely asynchronous wingbeat at that t0/T_n.
fn kr_and_t0(
    ctx: &Ctx,
    b: &Base,
    ratio: f64,
    delay_s: f64,
    ramp_s: f64,
) -> Result<(f64, f64, f64)> {
    let tn = b.model.mech.natural_period();
    let t0_ratio = (delay_s + ramp_s) / tn;
    let s = simulate(&b.model.with_point(0.0, t0_ratio), &b.opt, &Keep::default()).summary;
    if !s.ok || !s.max_async_force_n.is_finite() {
        bail!("the K_r = 0 run at t0/T_n = {t0_ratio:.3} failed");
    }
    let est = kr_estimate(ratio, s.max_async_force_n, b.tuned.f_sync);
    ctx.metric("msexta_t0_over_tn", t0_ratio)?;
    ctx.metric("max_async_force_n", s.max_async_force_n)?;
    ctx.metric("kr_estimate", est.k_r)?;
    Ok((est.k_r, t0_ratio, s.max_async_force_n))
}

/// The estimates from the numbers the thesis prints (reproduced).
fn run_estimates(ctx: &Ctx, p: &Ch4Estimates) -> Result<()> {
    let b = load(ctx)?;
    let w = stretch_duration(p.wingbeat_hz);
    let (k_r, t0_ratio, max_async) = kr_and_t0(ctx, &b, p.ratio, p.dsa_delay_s, w)?;
    let est_stress = kr_estimate(
        async_ratio(p.f_a_kpa, p.f_tet_kpa),
        max_async,
        b.tuned.f_sync,
    );
    // the printed kernel (r3, κ r3) as the ideal response (Eq D.2), against its
    // response to the ramp's rectangular strain-rate pulse
    let iir = iir_correction(p.r3, p.kappa * p.r3, w, p.fir_rate_hz)?;
    ctx.metric("kr_estimate_from_stresses", est_stress.k_r)?;
    ctx.metric("iir_correction_factor", iir.factor)?;
    // Eq D.11 from the mean stresses of §4.3.1 (the text prints ≈ 0.12)
    ctx.metric(
        "async_ratio_from_stresses",
        async_ratio(p.f_a_kpa, p.f_tet_kpa),
    )?;
    ctx.metric("dsa_over_tetanus_iir", iir.factor * p.f_a_kpa / p.f_tet_kpa)?;
    let out = Estimates {
        k_r,
        k_r_from_stresses: est_stress.k_r,
        msexta_t0_over_tn: t0_ratio,
        max_async_force_n: max_async,
        f_sync_n: b.tuned.f_sync,
        iir_correction_factor: iir.factor,
        pulse_width_s: w,
    };
    std::fs::write(
        ctx.output("estimates.json")?,
        serde_json::to_string_pretty(&out)?,
    )?;
    Ok(())
}

/// The same estimates from the lab's own Fig 4.2 fits (predicted): Eq D.11
/// from its mean F_a and tetanic stress, t0 from its mean delay and ramp,
/// and the IIR factor of its Eq D.1 fit.
pub fn ch4_estimates_lab() -> Stage {
    with_tuning(Stage::new("ch4_estimates_lab", file!(), run_estimates_lab))
        .input("fig4_2", "fits.json")
        .outputs(&["estimates.json"])
}

fn run_estimates_lab(ctx: &Ctx, _: &NoParams) -> Result<()> {
    let b = load(ctx)?;
    let f: super::ch4_muscle::MothFits =
        serde_json::from_slice(&std::fs::read(ctx.input("fig4_2", "fits.json")?)?)?;
    let ratio = async_ratio(f.f_a_kpa, f.tetanus_kpa);
    ctx.metric("eq_d11_ratio", ratio)?;
    let (k_r, t0_ratio, max_async) = kr_and_t0(ctx, &b, ratio, f.delay_s, f.ramp_s)?;
    // t0 of the kernel fits (Eq D.4) instead of delay + ramp, for comparison
    let t0_kernel = (1.0 / f.kappa).ln() / ((1.0 - f.kappa) * f.r3_per_s);
    ctx.metric(
        "msexta_t0_over_tn_eq_d4",
        t0_kernel / b.model.mech.natural_period(),
    )?;
    // the IIR factor of the Eq D.1 fit's rates, as Fig 4.2 computed it
    let iir = f.iir_factor;
    ctx.metric("iir_correction_factor", iir.unwrap_or(f64::NAN))?;
    let out = Estimates {
        k_r,
        k_r_from_stresses: k_r,
        msexta_t0_over_tn: t0_ratio,
        max_async_force_n: max_async,
        f_sync_n: b.tuned.f_sync,
        iir_correction_factor: iir.unwrap_or(f64::NAN),
        pulse_width_s: f.ramp_s,
    };
    std::fs::write(
        ctx.output("estimates.json")?,
        serde_json::to_string_pretty(&out)?,
    )?;
    Ok(())
}

// ---------------------------------------------------------------------------
// Tables D.1–D.3.

/// One row of Tables D.1–D.3: variable, value as printed, description, value.
type MechRow = (String, String, String, f64);

fn row(variable: &str, shown: String, description: impl Into<String>, value: f64) -> MechRow {
    (variable.into(), shown, description.into(), value)
}

fn mech_rows(m: &Mechanics, k_unit: &str, i_unit: &str) -> Vec<MechRow> {
    vec![
        row(
            "k",
            format!("{}", m.k),
            format!("stiffness ({k_unit})"),
            m.k,
        ),
        row(
            "I",
            format!("{:e}", m.inertia),
            format!("inertia ({i_unit})"),
            m.inertia,
        ),
        row(
            "Γ",
            format!("{:e}", m.gamma),
            "damping coefficient (kg m#super[2])",
            m.gamma,
        ),
        row(
            "T",
            format!("{}", m.transmission),
            "transmission ratio (rad m#super[−1])",
            m.transmission,
        ),
        row(
            "T#sub[n] (derived)",
            format!("{:.4}", m.natural_period()),
            "natural period 2π√(I T#super[2]/k) (s)",
            m.natural_period(),
        ),
        row(
            "f#sub[n] (derived)",
            format!("{:.2}", 1.0 / m.natural_period()),
            "natural frequency (Hz)",
            1.0 / m.natural_period(),
        ),
    ]
}

/// A parameter table's k, I, Γ and T as metrics (the printed inputs).
fn mech_metrics(ctx: &Ctx, m: &Mechanics) -> Result<()> {
    ctx.metric("stiffness", m.k)?;
    ctx.metric("inertia", m.inertia)?;
    ctx.metric("damping_coefficient", m.gamma)?;
    ctx.metric("transmission", m.transmission)?;
    Ok(())
}

fn publish_mech_table(
    ctx: &Ctx,
    number: &str,
    title: &str,
    caption: &str,
    source: Source,
    rows: Vec<MechRow>,
) -> Result<()> {
    let body = TableBody {
        header: vec!["variable".into(), "value".into(), "description".into()],
        rows: rows
            .iter()
            .map(|r| vec![r.0.clone(), r.1.clone(), r.2.clone()])
            .collect(),
    };
    figure::publish_table(
        ctx,
        number,
        title,
        caption,
        source,
        &body,
        vec![
            Col::str("variable", rows.iter().map(|r| r.0.clone()).collect()),
            Col::f64("value", rows.iter().map(|r| r.3).collect()),
            Col::str("description", rows.iter().map(|r| r.2.clone()).collect()),
        ],
    )
}

pub fn table_d1() -> Stage {
    Stage::new("table_d1", file!(), run_table_d1).outputs(&figure::TABLE_OUTPUTS)
}

fn run_table_d1(ctx: &Ctx, _: &NoParams) -> Result<()> {
    let m = Mechanics::hawkmoth();
    let h = HawkmothMorphology::table_d1();
    ctx.metric("inertia_eq_d8", h.inertia())?;
    ctx.metric("gamma_eq_d10", h.gamma())?;
    ctx.metric("transmission_pp", h.transmission_pp())?;
    ctx.metric("natural_period_s", m.natural_period())?;
    // the printed values the simulation takes as inputs
    mech_metrics(ctx, &m)?;
    for (name, v) in [
        ("r2_m", h.r2_m),
        ("r2_v", h.r2_v),
        ("r2_s", h.r2_s),
        ("wing_mass_g", h.m_w * 1e3),
        ("added_mass_v_hat", h.v_hat),
        ("air_density", h.rho),
        ("wing_area_mm2", h.a_w * 1e6),
        ("aspect_ratio", h.aspect_ratio),
        ("wing_length_mm", h.l_w * 1e3),
        ("drag_coefficient", h.c_d),
        ("centre_of_pressure_mm", h.l_cp * 1e3),
        ("stroke_pp_deg", h.phi0_deg),
        ("muscle_displacement_pp_mm", h.x0 * 1e3),
    ] {
        ctx.metric(name, v)?;
    }
    publish_mech_table(
        ctx,
        "Table D.1",
        "Hawkmoth simulation variables and values",
        TABLE_D1_CAPTION,
        Source::Literature {
            citation: "Table D.1: Willmott & Ellington; Gau et al.; Tu & Daniel; Han et al.".into(),
        },
        table_d1_rows(&m, &h),
    )
}

/// Table D.1 as printed, then the values derived from it.
fn table_d1_rows(m: &Mechanics, h: &HawkmothMorphology) -> Vec<MechRow> {
    let mut rows = mech_rows(m, "N m#super[−1], thoracic", "kg m#super[2]");
    let more: Vec<MechRow> = vec![
        row(
            "$R_2(m)$",
            format!("{}", printed(h.r2_m)),
            "radius of 2nd moment of wing mass",
            h.r2_m,
        ),
        row(
            "$R_2(v)$",
            format!("{}", printed(h.r2_v)),
            "radius of 2nd moment of added mass",
            h.r2_v,
        ),
        row(
            "$R_2(s)$",
            format!("{}", printed(h.r2_s)),
            "radius of 2nd moment of wing shape",
            h.r2_s,
        ),
        row(
            "m#sub[w]",
            format!("{} g", printed(h.m_w * 1e3)),
            "wing mass (both wings)",
            h.m_w,
        ),
        row(
            "v̂",
            format!("{}", printed(h.v_hat)),
            "non-dimensional added mass",
            h.v_hat,
        ),
        row(
            "ρ",
            format!("{} kg m#super[−3]", printed(h.rho)),
            "air density",
            h.rho,
        ),
        row(
            "A#sub[w]",
            format!("{} mm#super[2]", printed(h.a_w * 1e6)),
            "wing area (both)",
            h.a_w,
        ),
        row(
            "AR",
            format!("{}", printed(h.aspect_ratio)),
            "aspect ratio (both wings)",
            h.aspect_ratio,
        ),
        row(
            "L#sub[w]",
            format!("{} mm", printed(h.l_w * 1e3)),
            "wing length",
            h.l_w,
        ),
        row(
            "C̃#sub[D]",
            format!("{}", printed(h.c_d)),
            "drag coefficient",
            h.c_d,
        ),
        row(
            "l#sub[cp]",
            format!("{} mm", printed(h.l_cp * 1e3)),
            "aerodynamic centre of pressure",
            h.l_cp,
        ),
        row(
            "φ#sub[0]",
            format!("{}°", printed(h.phi0_deg)),
            "peak-to-peak stroke amplitude",
            h.phi0_deg,
        ),
        row(
            "X#sub[0]",
            format!("{} mm", printed(h.x0 * 1e3)),
            "peak-to-peak muscle displacement",
            h.x0,
        ),
        row(
            "F#sub[s]",
            "2.72 N".into(),
            "zero-to-peak muscle force amplitude (tuned value: stage ch4_tuning)",
            2.72,
        ),
        row(
            "I from Eq. D.8 (derived)",
            format!("{:.3e}", h.inertia()),
            "$R_2^2(m) m_w L_w^2 + R_2^2(v) v L_w^2$",
            h.inertia(),
        ),
        row(
            "Γ from Eq. D.10 (derived)",
            format!("{:.3e}", h.gamma()),
            "$1/2 rho tilde(C)_D A_w R_2^2(s) L_w^2 l_(c p)$",
            h.gamma(),
        ),
        row(
            "φ#sub[0]/X#sub[0] (derived)",
            format!("{:.0}", h.transmission_pp()),
            "T from both peak-to-peak values (rad m#super[−1])",
            h.transmission_pp(),
        ),
    ];
    rows.extend(more);
    rows
}

const TABLE_D1_CAPTION: &str = "Table D.1 as printed (nominal values, ± omitted) with values we derive from it. Eq. D.8 and D.10 reproduce I and Γ; T = φ#sub[0]/X#sub[0] with both amplitudes peak-to-peak gives 4439 rad m#super[−1], twice the printed 2230 (which matches half the stroke over X#sub[0]); the simulations use the printed 2230 and the rotational stiffness k/T#super[2] for T#sub[n]. The resting muscle length L of Eq. D.7 is not listed; it is absorbed in the tuned asynchronous gain.";

pub fn table_d2() -> Stage {
    Stage::new("table_d2", file!(), run_table_d2).outputs(&figure::TABLE_OUTPUTS)
}

fn run_table_d2(ctx: &Ctx, _: &NoParams) -> Result<()> {
    let m = Mechanics::roboflapper();
    ctx.metric("natural_period_s", m.natural_period())?;
    mech_metrics(ctx, &m)?;
    publish_mech_table(
        ctx,
        "Table D.2",
        "Dynamically-scaled robophysical system parameters",
        "Table D.2 as printed (k printed in N m; as a torsion spring it is N m rad#super[−1]; T = 1) with the natural period and frequency derived from it (the text gives T#sub[n] = 0.416 s).",
        Source::Literature {
            citation: "Table D.2 (measured stiffness and inertia, Γ calculated)".into(),
        },
        mech_rows(&m, "N m rad#super[−1]", "kg m#super[2]"),
    )
}

pub fn table_d3() -> Stage {
    Stage::new("table_d3", file!(), run_table_d3).outputs(&figure::TABLE_OUTPUTS)
}

fn run_table_d3(ctx: &Ctx, _: &NoParams) -> Result<()> {
    let m = Mechanics::robobee();
    ctx.metric("natural_frequency_hz", 1.0 / m.natural_period())?;
    mech_metrics(ctx, &m)?;
    publish_mech_table(
        ctx,
        "Table D.3",
        "Robobee parameters",
        "Table D.3 as printed, with k read as a linear stiffness in N m#super[−1] (printed \"N m\"; with T in rad m#super[−1] it must be N m#super[−1]) and the derived natural period and frequency. The text does not say how the values were obtained.",
        Source::Literature {
            citation: "Table D.3 (derivation not given)".into(),
        },
        mech_rows(&m, "N m#super[−1]", "kg m#super[2]"),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_run_settings_are_the_thesis_options() {
        assert_eq!(Ch4Sim::default().options().unwrap(), SimOptions::thesis());
        let bad = Ch4Sim {
            fir: "trapz".into(),
            ..Ch4Sim::default()
        };
        assert!(bad.options().unwrap_err().to_string().contains("trapz"));
        let m = Ch4Sim::default().model(2.72, 0.1);
        assert!((m.t0_over_tn() - 0.2).abs() < 1e-12);
        assert_eq!(m.mech, Mechanics::hawkmoth());
    }

    #[test]
    fn log_points_span_the_range() {
        let v = log_points(0.01, 1.0, 12);
        assert_eq!(v.len(), 12);
        assert!((v[0] - 0.01).abs() < 1e-15 && (v[11] - 1.0).abs() < 1e-12);
        // the public code's point nearest the bridge (0.2848) is one of them
        assert!(v.iter().any(|x| (x - 0.2848).abs() < 1e-4));
        assert_eq!(log_points(0.3, 1.0, 1), vec![0.3]);
    }

    #[test]
    fn msexta_t0_reading_gives_the_printed_ratio() {
        // 29.0 ms delay + the 6.37 ms ramp over T_n = 65.8 ms ≈ 0.54 (§4.5.2)
        let e = Ch4Estimates::default();
        let r = (e.dsa_delay_s + stretch_duration(e.wingbeat_hz))
            / Mechanics::hawkmoth().natural_period();
        assert!((r - 0.538).abs() < 2e-3, "{r}");
    }
    #[test]
    fn every_stage_resolves_its_defaults_and_quick_overrides() {
        use crate::stages::ch3_simulation as c3;
        let text =
            std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../pipeline.toml"))
                .unwrap();
        let cfg: toml::Table = text.parse().unwrap();
        let quick = cfg["profile"]["quick"]["stages"].as_table().unwrap();
        let stages = [
            c3::fig3_6(),
            c3::table3_1(),
            c3::fig3_7_sweep(),
            c3::fig3_7a(),
            c3::fig3_7b(),
            table_d1(),
            table_d2(),
            table_d3(),
            ch4_tuning(),
            ch4_estimates(),
            fig4_3_sweep(),
            fig4_3b(),
            fig4_3c(),
            fig4_4a(),
            fig4_5(),
            fig_d7(),
            fig_d8a(),
            fig_d8b(),
        ];
        for s in &stages {
            s.resolve_params(&toml::Table::new()).unwrap();
            if let Some(t) = quick.get(&s.section).and_then(|v| v.as_table()) {
                s.resolve_params(t)
                    .unwrap_or_else(|e| panic!("{}: {e:#}", s.name));
            }
        }
    }
    #[test]
    fn table_cells_evaluate_as_typst_markup() {
        let mut cells: Vec<String> = vec![TABLE_D1_CAPTION.to_string()];
        let h = HawkmothMorphology::table_d1();
        let mut rows = table_d1_rows(&Mechanics::hawkmoth(), &h);
        rows.extend(mech_rows(
            &Mechanics::robobee(),
            "N m#super[−1]",
            "kg m#super[2]",
        ));
        for r in rows {
            cells.extend([r.0, r.1, r.2]);
        }
        // one document, each cell evaluated on its own as the report does
        let body: String = cells
            .iter()
            .map(|c| {
                format!(
                    "#eval({}, mode: \"markup\")\n\n",
                    serde_json::to_string(c).unwrap()
                )
            })
            .collect();
        let mut files = std::collections::BTreeMap::new();
        files.insert("c.typ".to_string(), body.into_bytes());
        let doc = springwing_report::Document {
            main: "c.typ".into(),
            files,
            date: (2023, 6, 1),
            ident: "cells".into(),
        };
        springwing_report::compile_pdf(&doc).expect("every cell is valid markup");
        // the check has teeth: an undefined function fails to evaluate
        let mut bad = std::collections::BTreeMap::new();
        bad.insert(
            "c.typ".to_string(),
            b"#eval(\"#subscript[2] x\", mode: \"markup\")".to_vec(),
        );
        let doc = springwing_report::Document {
            main: "c.typ".into(),
            files: bad,
            date: (2023, 6, 1),
            ident: "cells".into(),
        };
        assert!(springwing_report::compile_pdf(&doc).is_err());
    }
}
