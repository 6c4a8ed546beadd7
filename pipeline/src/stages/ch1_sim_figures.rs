//! Chapter 1 figures of the thesis's model, drawn from `ch1_simulation`'s
//! tables: the simulated sweep's maps (Figs 1.5 and 1.7 simulated), the
//! model against the experiment (Fig 1.6; `springwing_metrics::ch1_model`)
//! and the non-dimensional series wing (Fig 1.10). Charts in
//! `springwing_figures::ch1::model`, captions in `reports/captions/ch1.typ`.

use anyhow::Result;
use serde_json::json;
use springwing_figures::ch1::model as charts;
use springwing_metrics::ch1_model::{
    self, Matched, NondimCurveRow, SimTestRow, by_gamma, natural_frequency,
    resonance_curve_metrics, series_parallel_difference,
};
use springwing_metrics::ch1_sweep::CurveResonance;

use super::ch1_experiment::RESONANCES;
use super::ch1_figures::measured;
use super::ch1_simulation::{
    Ch1Nondim, Ch1Simulation, NONDIM_CURVES, NONDIM_MAPS, RIDGES, SIM_RESONANCES, SIM_SWEEP, axis,
};
use super::evidence::{self, Finding};
use super::figure::{self, Caption, Source};
use crate::stage::{Ctx, NoParams, Stage};
use crate::table::Col;

const MODEL: &str = "series spring-wing, Eq. 1.2 with Eq. 1.5 damping (Dormand–Prince 5(4), tolerances 1e-3 / 1e-6)";
const NONDIM_MODEL: &str =
    "non-dimensional series spring-wing, Eq. 1.11–1.12, drive set for unit amplitude";

fn simulation() -> Source {
    Source::Simulation {
        model: MODEL.into(),
    }
}

fn nondim() -> Source {
    Source::Simulation {
        model: NONDIM_MODEL.into(),
    }
}

/// The measured curves, and where they came from (the model's own when
/// the experiment has none).
fn experiment(ctx: &Ctx) -> Result<(Vec<CurveResonance>, Source)> {
    let (curves, source) = measured(ctx)?;
    let source = if curves.is_empty() {
        simulation()
    } else {
        source
    };
    Ok((curves.into_iter().map(|c| c.resonance).collect(), source))
}

fn sim_figure_stage(name: &str, run: fn(&Ctx, &Ch1Simulation) -> Result<()>) -> Stage {
    Stage::new(name, file!(), run)
        .section("ch1_simulation")
        .reads(&SIM_SWEEP)
        .reads(&SIM_RESONANCES)
        .reads(&RESONANCES)
        .outputs(&figure::OUTPUTS)
}

/// A simulated map of Figs 1.5/1.7: one heatmap per configuration of
/// `column` (`value` of each test), simulated and measured resonances over it.
fn sim_map(
    ctx: &Ctx,
    (number, title, caption): (&str, &str, Caption),
    (column, label): (&str, &str),
    value: fn(&SimTestRow) -> f64,
) -> Result<()> {
    let tests = SIM_SWEEP.read(ctx)?;
    let (sim, (exp, _)) = (SIM_RESONANCES.read(ctx)?, experiment(ctx)?);
    let svg = charts::sim_maps(&tests, value, &sim, &exp, label).map_err(anyhow::Error::msg)?;
    let col = |n: &str, f: fn(&SimTestRow) -> f64| Col::f64(n, tests.iter().map(f).collect());
    figure::publish(
        ctx,
        number,
        title,
        caption,
        simulation(),
        &svg,
        vec![
            col("f_hz", |t| t.f_hz),
            col("phi0_deg", |t| t.phi0_deg),
            col("k_s", |t| t.k_s),
            col("i_t", |t| t.i_t),
            col(column, value),
        ],
    )
}

pub fn fig1_5_sim() -> Stage {
    sim_figure_stage("fig1_5_sim", run_fig1_5_sim)
}

fn run_fig1_5_sim(ctx: &Ctx, p: &Ch1Simulation) -> Result<()> {
    let vars = json!({"drag": p.drag_coefficient, "loss_factor": p.loss_factor,
        "duration_s": p.duration_s, "window_s": p.window_s});
    let title = "Parameter sweep in simulation: kinematic gain";
    let figure = ("Figure 1.5 (simulation)", title, Caption::template(vars));
    sim_map(ctx, figure, ("gain", "kinematic gain G_K"), |t| t.gain)
}

pub fn fig1_7_sim() -> Stage {
    sim_figure_stage("fig1_7_sim", run_fig1_7_sim)
}

fn run_fig1_7_sim(ctx: &Ctx, p: &Ch1Simulation) -> Result<()> {
    let vars = json!({ "loss_factor": p.loss_factor });
    let title = "Dynamic efficiency of the simulated system";
    let figure = ("Figure 1.7 (simulation)", title, Caption::template(vars));
    sim_map(ctx, figure, ("eta", "dynamic efficiency η"), |t| t.eta)
}

pub fn fig1_6a() -> Stage {
    Stage::new("fig1_6a", file!(), run_fig1_6a)
        .reads(&RESONANCES)
        .outputs(&figure::OUTPUTS)
        .outputs(&[evidence::FINDINGS])
}

fn run_fig1_6a(ctx: &Ctx, _: &NoParams) -> Result<()> {
    let (curves, source) = measured(ctx)?;
    let source = if curves.is_empty() {
        simulation()
    } else {
        source
    };
    let nf = natural_frequency(&curves);
    if let Some(s) = &nf.stats {
        ctx.metric("rmse_hz", s.rmse)?;
        ctx.metric("max_relative_difference", s.max_relative)?;
        ctx.metric("min_relative_difference", s.min_relative)?;
        ctx.metric("configurations", s.n)?;
    }
    if let Some((_, hi)) = nf.model_offset {
        ctx.metric("model_expected_max_relative_difference", hi)?;
    }
    let c = nf.check.clone();
    let finding = Finding::new(
        "Figure 1.6a",
        "the calculated natural frequency agrees extremely well with the measured low-amplitude resonant frequency",
        "§1.4.2",
        c.holds,
        c.detail,
    )
    .contradicted_by(nf.contradicted_by());
    evidence::write_findings(ctx, std::slice::from_ref(&finding))?;
    let svg = charts::identity_chart(
        "measured low-amplitude resonance f_r (Hz)",
        "natural frequency f_n (Hz)",
        &nf.measured_f_r,
        &nf.f_n,
        &nf.labels,
    )
    .map_err(anyhow::Error::msg)?;
    let stats = nf.stats.as_ref().map(|s| {
        json!({"n": s.n, "rmse": s.rmse, "min_relative": s.min_relative, "max_relative": s.max_relative})
    });
    figure::publish(
        ctx,
        "Figure 1.6a",
        "Natural frequency against measured low-amplitude resonance",
        Caption::template(json!({ "stats": stats, "finding": finding })),
        source,
        &svg,
        vec![
            Col::str("configuration", nf.labels),
            Col::f64("f_r_measured_hz", nf.measured_f_r),
            Col::f64("f_n_hz", nf.f_n),
        ],
    )
}

fn comparison_stage(name: &str, run: fn(&Ctx, &NoParams) -> Result<()>) -> Stage {
    Stage::new(name, file!(), run)
        .reads(&RESONANCES)
        .reads(&SIM_RESONANCES)
        .outputs(&figure::OUTPUTS)
}

pub fn fig1_6b() -> Stage {
    comparison_stage("fig1_6b", run_fig1_6b)
}

pub fn fig1_6c() -> Stage {
    comparison_stage("fig1_6c", run_fig1_6c)
}

fn run_fig1_6b(ctx: &Ctx, _: &NoParams) -> Result<()> {
    let figure = (
        "Figure 1.6b",
        "Simulated against experimental resonant frequency",
    );
    compare(ctx, figure, ("resonant frequency", "Hz"), |c| c.f_r_hz)
}

fn run_fig1_6c(ctx: &Ctx, _: &NoParams) -> Result<()> {
    let figure = (
        "Figure 1.6c",
        "Simulated against experimental kinematic gain at resonance",
    );
    compare(ctx, figure, ("peak kinematic gain", ""), |c| c.peak_gain)
}

/// Figs 1.6b–c: `value` of each measured curve against its simulated twin.
fn compare(
    ctx: &Ctx,
    (number, title): (&str, &str),
    (what, unit): (&str, &str),
    value: fn(&CurveResonance) -> f64,
) -> Result<()> {
    let ((exp, source), sim) = (experiment(ctx)?, SIM_RESONANCES.read(ctx)?);
    let Matched {
        labels,
        measured,
        simulated,
        stats,
    } = ch1_model::matched(&exp, &sim, value);
    if let Some(s) = &stats {
        ctx.metric("rmse", s.rmse)?;
        ctx.metric("max_overprediction_percent", 100.0 * s.max_relative)?;
        ctx.metric("mean_difference_percent", 100.0 * s.mean_relative)?;
        ctx.metric("min_difference_percent", 100.0 * s.min_relative)?;
        ctx.metric("r_squared_identity", s.r_squared_identity)?;
        ctx.metric("curves", s.n)?;
    }
    let u = if unit.is_empty() {
        String::new()
    } else {
        format!(" ({unit})")
    };
    let (x, y) = (
        format!("experiment: {what}{u}"),
        format!("simulation: {what}{u}"),
    );
    let svg = charts::identity_chart(&x, &y, &measured, &simulated, &labels)
        .map_err(anyhow::Error::msg)?;
    let stats = stats.map(|s| {
        json!({"n": s.n, "rmse": s.rmse, "min_relative": s.min_relative,
            "max_relative": s.max_relative, "mean_relative": s.mean_relative,
            "r_squared_identity": s.r_squared_identity})
    });
    figure::publish(
        ctx,
        number,
        title,
        Caption::template(json!({ "stats": stats, "unit": unit })),
        source,
        &svg,
        vec![
            Col::str("configuration", labels),
            Col::f64("experiment", measured),
            Col::f64("simulation", simulated),
        ],
    )
}

pub fn fig1_10a() -> Stage {
    Stage::new("fig1_10a", file!(), run_fig1_10a)
        .section("ch1_nondim")
        .reads(&NONDIM_MAPS)
        .reads(&RIDGES)
        .outputs(&figure::OUTPUTS)
}

fn run_fig1_10a(ctx: &Ctx, p: &Ch1Nondim) -> Result<()> {
    let (ns, ks) = (axis(p.map_n)?, axis(p.map_khat)?);
    let (rows, ridges) = (NONDIM_MAPS.read(ctx)?, RIDGES.read(ctx)?);
    let maps: Vec<charts::EfficiencyMap> = p
        .map_gammas
        .iter()
        .map(|&g| charts::EfficiencyMap {
            gamma: g,
            eta: rows
                .iter()
                .filter(|r| r.gamma == g)
                .map(|r| if r.status == "ok" { r.eta } else { f64::NAN })
                .collect(),
            ridge: ridges
                .iter()
                .filter(|r| r.gamma == g)
                .map(|r| (r.n, r.khat))
                .collect(),
        })
        .collect();
    let svg = charts::efficiency_maps(&ns, &ks, &maps).map_err(anyhow::Error::msg)?;
    let vars = json!({"gammas": p.map_gammas, "map_n": p.map_n, "map_khat": p.map_khat});
    figure::publish(
        ctx,
        "Figure 1.10a",
        "Simulated dynamic efficiency of a series spring-wing over N and K̂",
        Caption::template(vars),
        nondim(),
        &svg,
        vec![
            Col::f64("gamma", rows.iter().map(|r| r.gamma).collect()),
            Col::f64("N", rows.iter().map(|r| r.n).collect()),
            Col::f64("khat", rows.iter().map(|r| r.khat).collect()),
            Col::f64("eta", rows.iter().map(|r| r.eta).collect()),
            Col::str("status", rows.iter().map(|r| r.status.clone()).collect()),
        ],
    )
}

pub fn fig1_10b() -> Stage {
    Stage::new("fig1_10b", file!(), run_fig1_10b)
        .reads(&NONDIM_CURVES)
        .reads(&RESONANCES)
        .outputs(&figure::OUTPUTS)
}

fn run_fig1_10b(ctx: &Ctx, _: &NoParams) -> Result<()> {
    let rows = NONDIM_CURVES.read(ctx)?;
    for (name, v) in resonance_curve_metrics(&rows) {
        ctx.metric(&name, v)?;
    }
    // Inset: the experimental spring-wing at resonance.
    let (exp, _) = experiment(ctx)?;
    let inset: (Vec<f64>, Vec<f64>) = exp
        .iter()
        .filter(|c| c.status == "ok" && c.f_r_hz.is_finite())
        .filter(|c| c.n.is_finite() && c.eta_on_resonance.is_finite())
        .map(|c| (c.n, c.eta_on_resonance))
        .unzip();
    let curves = inset.0.len();
    let gammas = by_gamma(&rows);
    let svg = charts::resonance_efficiency(&gammas, inset).map_err(anyhow::Error::msg)?;
    let g: Vec<f64> = gammas.iter().map(|c| c.0).collect();
    let col = |n: &str, f: fn(&NondimCurveRow) -> f64| Col::f64(n, rows.iter().map(f).collect());
    figure::publish(
        ctx,
        "Figure 1.10b",
        "Dynamic efficiency along the series resonance curve",
        Caption::template(json!({ "gammas": g, "curves": curves })),
        nondim(),
        &svg,
        vec![
            col("gamma", |r| r.gamma),
            col("N", |r| r.n),
            col("eta_series", |r| r.eta),
            col("eta_parallel", |r| r.eta_parallel),
        ],
    )
}

pub fn fig1_10c() -> Stage {
    Stage::new("fig1_10c", file!(), run_fig1_10c)
        .reads(&NONDIM_CURVES)
        .outputs(&figure::OUTPUTS)
}

fn run_fig1_10c(ctx: &Ctx, _: &NoParams) -> Result<()> {
    let d = series_parallel_difference(&NONDIM_CURVES.read(ctx)?);
    for (g, s, _) in &d {
        ctx.metric(&format!("ssd_gamma{g:.2}"), s)?;
    }
    let (gs, ssd): (Vec<f64>, Vec<f64>) = d.iter().map(|r| (r.0, r.1)).unzip();
    let counts: Vec<i64> = d.iter().map(|r| r.2 as i64).collect();
    let svg = charts::series_parallel_difference(&gs, &ssd).map_err(anyhow::Error::msg)?;
    figure::publish(
        ctx,
        "Figure 1.10c",
        "Difference between series simulation and parallel closed form",
        Caption::template(json!({ "points": counts.first().copied().unwrap_or(0) })),
        nondim(),
        &svg,
        vec![
            Col::f64("gamma", gs),
            Col::f64("sum_sq_difference", ssd),
            Col::i64("points", counts),
        ],
    )
}
