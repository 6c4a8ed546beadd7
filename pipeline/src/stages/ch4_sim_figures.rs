//! Figures of the Chapter 4 / App. D hawkmoth simulations (Figs 4.3b–c,
//! 4.4a, 4.5, D.7, D.8a–b), drawn from the rows of `ch4_simulation` by
//! `springwing_figures::ch4`, captioned by `reports/captions/{ch4,app_d}.typ`.

use anyhow::{Result, anyhow};
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};
use springwing_figures::ch4 as chart;
use springwing_simulation::hawkmoth::grid::{CellRow, ENTRAINED_TOL};
use springwing_simulation::hawkmoth::kernel_curve::kernel_curve;
use springwing_simulation::hawkmoth_findings::fluctuations_at_the_boundaries;
use springwing_simulation::single::MAX_STEPS;
use springwing_simulation::synch_asynch::KAPPA_MSEXTA;
use springwing_simulation::synch_asynch::kernel::t0_coefficient;

use super::ch4_simulation::{self as sim, TUNING, with_tuning};
use super::evidence::{self, Finding};
use super::figure::{self, Caption, Source};
use crate::artifact::{Artifact, Json};
use crate::rules::{Rule, non_negative, positive, step_budget};
use crate::stage::{Ctx, NoParams, Params, Stage};
use crate::table::Col;

const MODEL: &str = "hawkmoth spring-wing (Eq. 4.2, Table D.1) with antagonistic synchronous + dSA muscles (Eq. 4.1, D.2, D.7), fixed-step ode3";

fn simulation() -> Source {
    Source::Simulation {
        model: MODEL.into(),
    }
}

/// The run settings and tuned forces every caption closes with, and the
/// analysed window.
fn settings(ctx: &Ctx) -> Result<Value> {
    let t = TUNING.read_json(ctx)?;
    let s = &t.sim;
    Ok(json!({
        "dt": s.dt, "duration": s.duration, "phi0": s.phi0, "method": s.method, "fir": s.fir,
        "dsa": s.dsa, "velocity": s.velocity, "freq_sync": s.freq_sync, "kappa": s.kappa,
        "f_sync": t.f_sync, "sync_pp": t.sync_amplitude_pp_deg, "async_gain": t.async_gain,
        "async_pp": t.async_amplitude_pp_deg, "points": t.async_t0_points.len(),
        "window": s.window, "power_cycles": s.power_cycles,
    }))
}

/// The findings a compute stage tested for `figure`.
fn findings_for(ctx: &Ctx, a: &Artifact<Json<Vec<Finding>>>, figure: &str) -> Result<Value> {
    let all = a.read_json(ctx)?;
    let mine: Vec<Finding> = all.into_iter().filter(|f| f.figure == figure).collect();
    Ok(serde_json::to_value(mine)?)
}

fn publish(
    ctx: &Ctx,
    number: &str,
    title: &str,
    vars: Value,
    svg: &str,
    data: Vec<Col>,
) -> Result<()> {
    let cap = Caption::template(vars);
    figure::publish(ctx, number, title, cap, simulation(), svg, data)
}

// ---------------------------------------------------------------------------
// The K_r × t0/T_n maps.

fn map_stage(name: &str, run: fn(&Ctx, &NoParams) -> Result<()>) -> Stage {
    with_tuning(Stage::new(name, file!(), run))
        .reads(&sim::CELLS)
        .outputs(&figure::OUTPUTS)
}

/// A map of one quantity of the sweep's cells (times `scale`), with a "+"
/// at each of `marks`, captioned with the grid, the settings and `vars`.
fn publish_map(
    ctx: &Ctx,
    (number, title): (&str, &str),
    (name, quantity, scale, z_label): (&str, fn(&CellRow) -> f64, f64, &str),
    marks: &[(f64, f64)],
    mut vars: Value,
) -> Result<()> {
    let cells = sim::CELLS.read(ctx)?;
    let col = |f: fn(&CellRow) -> f64| cells.iter().map(f).collect::<Vec<f64>>();
    let (kr, t0, v) = (col(|c| c.k_r), col(|c| c.t0_over_tn), col(quantity));
    let svg = chart::sweep_map(&kr, &t0, &v, scale, z_label, marks).map_err(|e| anyhow!(e))?;
    let (nx, ny, lo, hi) = chart::grid_extent(&kr, &t0);
    vars["grid"] = json!({ "n_kr": nx, "n_t0": ny, "t0_lo": lo, "t0_hi": hi });
    vars["settings"] = settings(ctx)?;
    let data = vec![
        Col::f64("k_r", kr),
        Col::f64("t0_over_tn", t0),
        Col::f64(name, v),
    ];
    publish(ctx, number, title, vars, &svg, data)
}

pub fn fig4_3b() -> Stage {
    map_stage("fig4_3b", run_fig4_3b)
        .reads(&sim::ESTIMATES)
        .reads(&sim::SWEEP_FINDINGS)
}

fn run_fig4_3b(ctx: &Ctx, _: &NoParams) -> Result<()> {
    let e = sim::ESTIMATES.read_json(ctx)?;
    let found = findings_for(ctx, &sim::SWEEP_FINDINGS, "Figure 4.3b")?;
    publish_map(
        ctx,
        (
            "Figure 4.3b",
            "Power of emergent wingbeats over K_r × t0/T_n (simulated hawkmoth)",
        ),
        ("power_w", |c| c.power_w, 1e3, "cycle-averaged power (mW)"),
        &[(e.k_r, e.msexta_t0_over_tn)],
        json!({ "k_r": e.k_r, "t0": e.msexta_t0_over_tn, "findings": found }),
    )
}

pub fn fig4_3c() -> Stage {
    map_stage("fig4_3c", run_fig4_3c)
        .reads(&sim::SWEEP)
        .reads(&sim::SWEEP_FINDINGS)
        .reads(&sim::ESTIMATES)
}

fn run_fig4_3c(ctx: &Ctx, _: &NoParams) -> Result<()> {
    let e = sim::ESTIMATES.read_json(ctx)?;
    let origin = sim::SWEEP.read_json(ctx)?.bridge_origin_t0_over_tn;
    let found = findings_for(ctx, &sim::SWEEP_FINDINGS, "Figure 4.3c")?;
    let mut marks = vec![(e.k_r, e.msexta_t0_over_tn)];
    marks.extend(origin.map(|o| (0.0, o)));
    publish_map(
        ctx,
        (
            "Figure 4.3c",
            "Emergent frequency over K_r × t0/T_n (simulated hawkmoth)",
        ),
        ("f_over_fs", |c| c.f_over_fs, 1.0, "f / f_s"),
        &marks,
        json!({ "k_r": e.k_r, "t0": e.msexta_t0_over_tn, "origin": origin, "findings": found }),
    )
}

pub fn fig_d8b() -> Stage {
    map_stage("fig_d8b", run_fig_d8b)
        .reads(&sim::TRACES_RUN)
        .outputs(&[evidence::FINDINGS])
}

fn run_fig_d8b(ctx: &Ctx, _: &NoParams) -> Result<()> {
    let r = sim::TRACES_RUN.read_json(ctx)?;
    let marks: Vec<(f64, f64)> = r.traces.iter().map(|t| (r.k_r, t.t0_over_tn)).collect();
    let (holds, detail) = fluctuations_at_the_boundaries(&sim::CELLS.read(ctx)?, ENTRAINED_TOL);
    let found = Finding::new(
        "Figure D.8b",
        "The boundaries between the synchronous and asynchronous regimes exhibit large amplitude fluctuations, while the bridge connects the synchronous and asynchronous regimes with smooth sinusoidal emergent wingbeats",
        "Fig D.8 caption",
        holds,
        detail,
    );
    evidence::write_findings(ctx, std::slice::from_ref(&found))?;
    publish_map(
        ctx,
        (
            "Figure D.8b",
            "Stroke-to-stroke amplitude variation over K_r × t0/T_n",
        ),
        (
            "amplitude_sd_deg",
            |c| c.amplitude_sd_deg,
            1.0,
            "SD of peak-to-peak amplitude (deg)",
        ),
        &marks,
        json!({ "finding": found }),
    )
}

// ---------------------------------------------------------------------------
// Fig 4.4a: the one-parameter kernel (closed form, drawn here).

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
    let c = kernel_curve(p.r3, p.kappa, p.dt, p.duration);
    ctx.metric("t0_coefficient", t0_coefficient(p.kappa))?;
    ctx.metric("t0_ms", c.t0_ms)?;
    ctx.metric("fir_taps", c.taps)?;
    ctx.metric("fir_dc_gain", c.dc_gain)?;
    let taps = (c.tap_t_ms.as_slice(), c.tap_over_peak.as_slice());
    let svg = chart::kernel(&c.t_ms, &c.g_over_peak, taps, c.t0_ms, c.truncation_ms)
        .map_err(|e| anyhow!(e))?;
    let vars = json!({
        "kappa": p.kappa, "coefficient": t0_coefficient(p.kappa), "taps": c.taps,
        "dt": p.dt, "r3": p.r3,
    });
    let title = "The one-parameter delayed-stretch-activation kernel";
    let analytic = Source::Analytic {
        equations: "Eq. D.2–D.5".into(),
    };
    let data = vec![
        Col::f64("t_ms", c.t_ms),
        Col::f64("g_over_peak", c.g_over_peak),
    ];
    let cap = Caption::template(vars);
    figure::publish(ctx, "Figure 4.4a", title, cap, analytic, &svg, data)
}

// ---------------------------------------------------------------------------
// Fig 4.5, D.7 and D.8a.

pub fn fig4_5() -> Stage {
    with_tuning(Stage::new("fig4_5", file!(), run_fig4_5))
        .reads(&sim::SPECTRA)
        .reads(&sim::SPECTRA_RUN)
        .outputs(&figure::OUTPUTS)
}

fn run_fig4_5(ctx: &Ctx, _: &NoParams) -> Result<()> {
    let run = sim::SPECTRA_RUN.read_json(ctx)?;
    let cells = sim::SPECTRA.read(ctx)?;
    let col = |f: fn(&springwing_simulation::hawkmoth::spectra::SpectrumCell) -> f64| {
        cells.iter().map(f).collect::<Vec<f64>>()
    };
    let (t0, kr) = (col(|c| c.t0_over_tn), col(|c| c.k_r));
    let (f, a) = (col(|c| c.f_hz), col(|c| c.amplitude_over_peak));
    let svg = chart::spectra(&t0, &kr, &f, &a).map_err(|e| anyhow!(e))?;
    let mut vars = serde_json::to_value(&run)?;
    vars["settings"] = settings(ctx)?;
    let data = vec![
        Col::f64("t0_over_tn", t0),
        Col::f64("k_r", kr),
        Col::f64("f_hz", f),
        Col::f64("amplitude_over_peak", a),
    ];
    let title = "Fourier transform of simulated wingbeats against K_r";
    publish(ctx, "Figure 4.5", title, vars, &svg, data)
}

pub fn fig_d7() -> Stage {
    with_tuning(Stage::new("fig_d7", file!(), run_fig_d7))
        .reads(&sim::LINEAR)
        .reads(&sim::LINEAR_RUN)
        .reads(&sim::LINEAR_FINDINGS)
        .outputs(&figure::OUTPUTS)
}

fn run_fig_d7(ctx: &Ctx, _: &NoParams) -> Result<()> {
    let l = sim::LINEAR_RUN.read_json(ctx)?;
    let rows = sim::LINEAR.read(ctx)?;
    // drawn: the runs that oscillate, and the linearisation where it grows
    let sim: Vec<(f64, f64)> = rows
        .iter()
        .filter(|q| q.sim_amplitude_pp_deg >= l.min_amplitude_deg)
        .map(|q| (q.t0_over_tn, q.sim_f_over_fs))
        .collect();
    let lin: Vec<(f64, f64)> = rows
        .iter()
        .filter(|q| q.t0_over_tn >= l.critical_t0_over_tn)
        .map(|q| (q.t0_over_tn, q.linear_f_over_fs))
        .collect();
    let svg = chart::linearisation(&sim, &lin, l.critical_t0_over_tn, l.t0_range)
        .map_err(|e| anyhow!(e))?;
    let mut vars = serde_json::to_value(&l)?;
    vars["findings"] = findings_for(ctx, &sim::LINEAR_FINDINGS, "Figure D.7")?;
    vars["settings"] = settings(ctx)?;
    let col =
        |name: &str, f: fn(&springwing_simulation::hawkmoth::linearised::LinearRow) -> f64| {
            Col::f64(name, rows.iter().map(f).collect())
        };
    let data = vec![
        col("t0_over_tn", |q| q.t0_over_tn),
        col("sim_f_over_fs", |q| q.sim_f_over_fs),
        col("sim_amplitude_pp_deg", |q| q.sim_amplitude_pp_deg),
        col("linear_growth_rate", |q| q.linear_growth_rate),
        col("linear_f_over_fs", |q| q.linear_f_over_fs),
    ];
    let title = "Emergent frequency at K_r = 0: simulation and linearisation";
    publish(ctx, "Figure D.7", title, vars, &svg, data)
}

/// Fig D.8a's drawing: the offset between its traces.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FigD8a {
    /// Vertical offset (deg) between traces.
    pub offset_deg: f64,
}

impl Default for FigD8a {
    fn default() -> Self {
        Self { offset_deg: 250.0 }
    }
}

impl Params for FigD8a {
    fn check(&self) -> Rule {
        non_negative("offset_deg", self.offset_deg)
    }
}

pub fn fig_d8a() -> Stage {
    with_tuning(Stage::new("fig_d8a", file!(), run_fig_d8a))
        .reads(&sim::TRACES)
        .reads(&sim::TRACES_RUN)
        .outputs(&figure::OUTPUTS)
}

fn run_fig_d8a(ctx: &Ctx, p: &FigD8a) -> Result<()> {
    let r = sim::TRACES_RUN.read_json(ctx)?;
    let samples = sim::TRACES.read(ctx)?;
    let t: Vec<f64> = samples.iter().map(|s| s.t_s).collect();
    let phi: Vec<f64> = samples.iter().map(|s| s.phi_deg).collect();
    let mut from = 0;
    let mut traces = Vec::new();
    for m in &r.traces {
        let at = from..from + m.samples;
        traces.push(chart::AngleTrace {
            label: &m.label,
            t0_over_tn: m.t0_over_tn,
            t: &t[at.clone()],
            phi_deg: &phi[at],
            peaks: &m.peaks,
            amplitude_sd_deg: m.amplitude_sd_deg,
        });
        from += m.samples;
    }
    let svg = chart::angle_traces(&traces, p.offset_deg).map_err(|e| anyhow!(e))?;
    let t0: Vec<f64> = r.traces.iter().map(|m| m.t0_over_tn).collect();
    let vars = json!({
        "show_s": r.show_s, "k_r": r.k_r, "t0": t0, "offset": p.offset_deg,
        "settings": settings(ctx)?,
    });
    let case = samples.into_iter().map(|s| s.case).collect();
    let data = vec![
        Col::str("case", case),
        Col::f64("t_s", t),
        Col::f64("phi_deg", phi),
    ];
    let title = "Wing angle at three t0/T_n for K_r = 0.2";
    publish(ctx, "Figure D.8a", title, vars, &svg, data)
}

#[cfg(test)]
mod tests {
    use crate::stages::{
        app_d_tables as t, ch4_muscle as m, ch4_robobee as r, ch4_simulation as s,
    };
    use crate::stages::{ch4_muscle_figures as mf, ch4_robobee_figures as rf};

    #[test]
    fn every_ch4_stage_resolves_its_defaults_and_quick_overrides() {
        let text =
            std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../pipeline.toml"))
                .unwrap();
        let cfg: toml::Table = text.parse().unwrap();
        let quick = cfg["profile"]["quick"]["stages"].as_table().unwrap();
        let stages = [
            t::table_d1(),
            t::table_d2(),
            t::table_d3(),
            s::ch4_tuning(),
            s::ch4_estimates(),
            s::ch4_estimates_lab(),
            s::fig4_3_sweep(),
            s::fig4_5_spectra(),
            s::fig_d7_runs(),
            s::fig_d8_traces(),
            super::fig4_3b(),
            super::fig4_3c(),
            super::fig4_4a(),
            super::fig4_5(),
            super::fig_d7(),
            super::fig_d8a(),
            super::fig_d8b(),
            r::robobee_analysis(),
            rf::fig4_3hi(),
            rf::fig_d6(),
            m::moth_trials(),
            m::moth_fits(),
            mf::fig4_2(),
        ];
        for s in &stages {
            s.resolve_params(&toml::Table::new()).unwrap();
            if let Some(t) = quick.get(&s.section).and_then(|v| v.as_table()) {
                s.resolve_params(t)
                    .unwrap_or_else(|e| panic!("{}: {e:#}", s.name));
            }
        }
        // every quick override of a Ch4 stage names a stage's own section
        for name in [
            "ch4_tuning",
            "fig4_3_sweep",
            "fig4_5_spectra",
            "fig_d7_runs",
        ] {
            assert!(quick.contains_key(name), "{name}");
            assert!(stages.iter().any(|s| s.name == name && s.section == name));
        }
    }
}
