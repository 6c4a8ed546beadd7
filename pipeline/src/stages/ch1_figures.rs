//! Chapter 1 experiment figures (Figs 1.3–1.8) drawn from the analyses of
//! `ch1_springs` and `ch1_experiment`: each row reads their tables, tests
//! its finding (`springwing_metrics::ch1_findings`), draws its chart
//! (`springwing_figures::ch1`) and publishes with its caption template
//! (`reports/captions/ch1.typ`).

use std::collections::BTreeMap;

use anyhow::{Context, Result};
use serde::Deserialize;
use serde_json::json;
use springwing_figures::ch1 as charts;
use springwing_metrics::ch1_example::TraceRow;
use springwing_metrics::ch1_findings as findings;
use springwing_metrics::ch1_sweep::{CurveResonance, SweepCurve, TrialRow};
use springwing_metrics::spring_bench::SpringRow;
use springwing_metrics::{Check, ch1_findings::INSECT_WEIS_FOGH};

use super::ch1_experiment::{EXAMPLE, EXAMPLE_CURVE, PANELS, RESONANCES, TRACES, TRIALS};
use super::ch1_simulation::{SIM_RESONANCES, SIM_SWEEP};
use super::ch1_springs::{LOOP, PLATEAUS, SPRINGS};
use super::evidence::{self, Finding};
use super::figure::{self, Caption, Source, data_source};
use crate::artifact::read_rows;
use crate::stage::{Ctx, NoParams, Stage};
use crate::table::Col;

/// Thesis's SD-as-%-of-mean of the fitted coefficients (§1.3.1), K1–K3.
const THESIS_VISCOUS_CV: [(&str, f64); 3] = [("K1", 74.8), ("K2", 83.2), ("K3", 62.1)];
const THESIS_STRUCTURAL_CV: [(&str, f64); 3] = [("K1", 11.7), ("K2", 6.0), ("K3", 22.3)];
/// Eq 1.24 as the thesis fitted it: Q = 0.18 N + 1.11 (§1.5.1).
const THESIS_EQ1_24: (f64, f64) = (0.18, 1.11);

fn finding(figure: &str, statement: &str, place: &str, c: Check) -> Finding {
    Finding::new(figure, statement, place, c.holds, c.detail)
}

/// The columns of an ingest index that say where each log came from.
#[derive(Deserialize)]
struct IndexRow {
    source: String,
    metadata: String,
}

/// Where an experiment's logs came from (twin, with its seed, or imported).
fn source_of(ctx: &Ctx, experiment: &str) -> Result<Source> {
    let index: Vec<IndexRow> = read_rows(super::ingest::index_path(ctx, experiment)?)?;
    let src: Vec<String> = index.iter().map(|r| r.source.clone()).collect();
    let seeds: Vec<String> = index
        .iter()
        .map(|r| {
            serde_json::from_str::<BTreeMap<String, String>>(&r.metadata)
                .ok()
                .and_then(|m| m.get("twin_seed").cloned())
                .unwrap_or_default()
        })
        .collect();
    Ok(data_source(&src, &seeds))
}

pub fn fig1_3() -> Stage {
    Stage::new("fig1_3", file!(), run_fig1_3)
        .input("ingest_spring_characterization", "trials.parquet")
        .reads(&PLATEAUS)
        .reads(&SPRINGS)
        .reads(&LOOP)
        .outputs(&figure::OUTPUTS)
}

fn run_fig1_3(ctx: &Ctx, _: &NoParams) -> Result<()> {
    let (lp, springs, plateaus) = (LOOP.read(ctx)?, SPRINGS.read(ctx)?, PLATEAUS.read(ctx)?);
    let thesis = charts::ThesisCv {
        viscous: &THESIS_VISCOUS_CV,
        structural: &THESIS_STRUCTURAL_CV,
    };
    let svg =
        charts::spring_bench(&lp, &springs, &plateaus, &thesis).map_err(anyhow::Error::msg)?;
    let vars: Vec<_> = springs
        .iter()
        .map(|s| {
            json!({"spring": s.spring, "k": s.k_static, "gamma": s.loss_factor_mean,
                "gamma_sd": s.loss_factor_sd, "cv_viscous": s.viscous_cv_percent,
                "cv_structural": s.structural_cv_percent})
        })
        .collect();
    let col = |n: &str, f: fn(&SpringRow) -> f64| Col::f64(n, springs.iter().map(f).collect());
    figure::publish(
        ctx,
        "Figure 1.3b–e",
        "Characterization of silicone torsion springs",
        Caption::template(json!({ "springs": vars })),
        source_of(ctx, "spring_characterization")?,
        &svg,
        vec![
            Col::str("spring", springs.iter().map(|s| s.spring.clone()).collect()),
            col("radius_mm", |s| s.radius_mm),
            col("k_static", |s| s.k_static),
            col("loss_factor_mean", |s| s.loss_factor_mean),
            col("loss_factor_sd", |s| s.loss_factor_sd),
            col("viscous_cv_percent", |s| s.viscous_cv_percent),
            col("structural_cv_percent", |s| s.structural_cv_percent),
        ],
    )
}

pub fn fig1_4() -> Stage {
    Stage::new("fig1_4", file!(), run_fig1_4)
        .input("ingest_ch1_sweep", "trials.parquet")
        .reads(&TRIALS)
        .reads(&EXAMPLE)
        .reads(&EXAMPLE_CURVE)
        .reads(&PANELS)
        .reads(&TRACES)
        .outputs(&figure::OUTPUTS)
}

fn run_fig1_4(ctx: &Ctx, _: &NoParams) -> Result<()> {
    let ex = EXAMPLE
        .read(ctx)?
        .into_iter()
        .next()
        .context("no Fig 1.4 example")?;
    let (curve, panels, traces) = (
        EXAMPLE_CURVE.read(ctx)?,
        PANELS.read(ctx)?,
        TRACES.read(ctx)?,
    );
    let grid = charts::example_grid(&TRIALS.read(ctx)?, &ex);
    let svg =
        charts::data_processing(&ex, &curve, &panels, &traces, grid).map_err(anyhow::Error::msg)?;
    let vars = json!({"k_s": ex.k_s, "i_t": ex.i_t, "phi0_deg": ex.phi0_deg,
        "thesis_example": ex.thesis_example, "skip_s": ex.skip_s,
        "filter_order": ex.filter_order, "cutoff_hz": ex.cutoff_hz, "note": ex.note});
    let filt: Vec<&TraceRow> = traces.iter().filter(|r| r.window == "filtered").collect();
    let col = |n: &str, f: fn(&TraceRow) -> f64| Col::f64(n, filt.iter().map(|r| f(r)).collect());
    figure::publish(
        ctx,
        "Figure 1.4",
        "Overview of data processing method",
        Caption::template(vars),
        source_of(ctx, "ch1_sweep")?,
        &svg,
        vec![
            Col::str(
                "trial_id",
                filt.iter().map(|r| r.trial_id.clone()).collect(),
            ),
            col("motor_filtered_deg", |r| r.motor_deg),
            col("t_s", |r| r.t_s),
            col("wing_filtered_deg", |r| r.wing_deg),
        ],
    )
}

/// The measured curves and where their tests came from.
pub(crate) fn measured(ctx: &Ctx) -> Result<(Vec<SweepCurve>, Source)> {
    let rows = RESONANCES.read(ctx)?;
    let src: Vec<String> = rows.iter().map(|r| r.source.clone()).collect();
    let seeds: Vec<String> = rows.iter().map(|r| r.twin_seed.clone()).collect();
    Ok((
        rows.iter().map(|r| r.curve()).collect(),
        data_source(&src, &seeds),
    ))
}

fn resonances_of(curves: &[SweepCurve]) -> Vec<CurveResonance> {
    curves.iter().map(|c| c.resonance.clone()).collect()
}

/// Figs 1.5 and 1.7 read the trials and both resonance tables.
fn sweep_stage(name: &str, run: fn(&Ctx, &NoParams) -> Result<()>) -> Stage {
    Stage::new(name, file!(), run)
        .reads(&TRIALS)
        .reads(&RESONANCES)
        .reads(&SIM_RESONANCES)
        .outputs(&figure::OUTPUTS)
        .outputs(&[evidence::FINDINGS])
}

pub fn fig1_5() -> Stage {
    sweep_stage("fig1_5", run_fig1_5)
}

fn run_fig1_5(ctx: &Ctx, _: &NoParams) -> Result<()> {
    let (trials, (measured, _)) = (TRIALS.read(ctx)?, measured(ctx)?);
    let sim = SIM_RESONANCES.read(ctx)?;
    let svg = charts::sweep_maps(&trials, |t| t.gain, &measured, &sim, "kinematic gain G_K")
        .map_err(anyhow::Error::msg)?;
    let pts = findings::curve_points(&measured);
    let found = [
        finding(
            "Figure 1.5",
            "resonant frequency decreases as motor amplitude increases",
            "§1.4.1",
            findings::ridge_check(&pts),
        ),
        finding(
            "Figure 1.5",
            "peak G_K at the lowest actuation amplitudes for all combinations",
            "§1.4.1",
            findings::peak_gain_check(&pts),
        ),
    ];
    evidence::write_findings(ctx, &found)?;
    let source = trials_source(&trials);
    let col = |n: &str, f: fn(&TrialRow) -> f64| Col::f64(n, trials.iter().map(f).collect());
    figure::publish(
        ctx,
        "Figure 1.5",
        "Parameter sweep experiments: kinematic gain",
        Caption::template(json!({"ridge": found[0], "peak": found[1]})),
        source,
        &svg,
        vec![
            col("f_hz", |t| t.f_hz),
            col("phi0_deg", |t| t.phi0_deg),
            col("gain", |t| t.gain),
            Col::str("spring", trials.iter().map(|t| t.spring.clone()).collect()),
            Col::str(
                "inertia",
                trials.iter().map(|t| t.inertia.clone()).collect(),
            ),
        ],
    )
}

fn trials_source(trials: &[TrialRow]) -> Source {
    let origin: Vec<String> = trials.iter().map(|t| t.source.clone()).collect();
    let seeds: Vec<String> = trials.iter().map(|t| t.twin_seed.clone()).collect();
    data_source(&origin, &seeds)
}

pub fn fig1_7() -> Stage {
    sweep_stage("fig1_7", run_fig1_7).reads(&SIM_SWEEP)
}

fn run_fig1_7(ctx: &Ctx, _: &NoParams) -> Result<()> {
    let (trials, (measured, _)) = (TRIALS.read(ctx)?, measured(ctx)?);
    let sim = SIM_RESONANCES.read(ctx)?;
    let svg = charts::sweep_maps(&trials, |t| t.eta, &measured, &sim, "dynamic efficiency η")
        .map_err(anyhow::Error::msg)?;
    let e = findings::efficiency_findings(&trials, &measured, &SIM_SWEEP.read(ctx)?, &sim);
    if let Some(m) = e.median_shift_hz {
        ctx.metric("eta_peak_shift_median_hz", m)?;
    }
    if let Some(share) = e.model_share {
        ctx.metric("eta_peak_near_resonance_simulated", share)?;
    }
    let found = [
        finding(
            "Figure 1.7",
            "dynamic efficiency η = W_aero/W_tot is at most 1",
            "§1.3.3, Eq 1.21",
            e.at_most_one,
        ),
        finding(
            "Figure 1.7",
            "η is maximal along the resonance curves",
            "§1.4.3",
            e.along_resonance,
        ),
    ];
    evidence::write_findings(ctx, &found)?;
    let col = |n: &str, f: fn(&TrialRow) -> f64| Col::f64(n, trials.iter().map(f).collect());
    figure::publish(
        ctx,
        "Figure 1.7",
        "Dynamic efficiency of the experimental system",
        Caption::template(json!({"at_most_one": found[0], "along_resonance": found[1]})),
        trials_source(&trials),
        &svg,
        vec![
            col("f_hz", |t| t.f_hz),
            col("phi0_deg", |t| t.phi0_deg),
            col("eta", |t| t.eta),
        ],
    )
}

pub fn fig1_8a() -> Stage {
    Stage::new("fig1_8a", file!(), run_fig1_8a)
        .reads(&RESONANCES)
        .outputs(&figure::OUTPUTS)
        .outputs(&[evidence::FINDINGS])
}

fn run_fig1_8a(ctx: &Ctx, _: &NoParams) -> Result<()> {
    let (curves, source) = measured(ctx)?;
    // Too few usable curves (e.g. the quick profile) gives the points and says so, no fit.
    let e = findings::eq1_24(&resonances_of(&curves)).context("fitting Q = c1 N + c2 (Eq 1.24)")?;
    if let Some(fit) = &e.fit {
        ctx.metric("c1", fit.slope.value)?;
        ctx.metric("c1_ci95", fit.slope.ci95)?;
        ctx.metric("c2", fit.intercept.value)?;
        ctx.metric("c2_ci95", fit.intercept.ci95)?;
        ctx.metric("r_squared", fit.gof.r_squared)?;
        // §1.5.1: Q of insects from Eq 1.24 with Weis-Fogh's N
        for (name, n_insect) in INSECT_WEIS_FOGH {
            ctx.metric(&format!("q_{name}"), fit.eval(n_insect))?;
        }
    }
    ctx.metric("curves_used", e.n.len())?;
    ctx.metric("n_min", e.n.iter().copied().fold(f64::NAN, f64::min))?;
    ctx.metric("n_max", e.n.iter().copied().fold(f64::NAN, f64::max))?;
    let found = finding(
        "Figure 1.8a",
        "the quality factor grows approximately linearly with the Weis-Fogh number",
        "§1.5.1",
        findings::eq1_24_check(&e),
    );
    evidence::write_findings(ctx, std::slice::from_ref(&found))?;
    let line = e.fit.as_ref().map(|f| (f.slope.value, f.intercept.value));
    let svg =
        charts::quality_factor(&e.n, &e.q, line, THESIS_EQ1_24).map_err(anyhow::Error::msg)?;
    let fit = e.fit.as_ref().map(|f| {
        json!({"c1": f.slope.value, "c1_ci95": f.slope.ci95, "c2": f.intercept.value,
            "c2_ci95": f.intercept.ci95, "r_squared": f.gof.r_squared})
    });
    figure::publish(
        ctx,
        "Figure 1.8a",
        "Quality factor against Weis-Fogh number",
        Caption::template(json!({"curves": e.n.len(), "fit": fit, "finding": found})),
        source,
        &svg,
        vec![Col::f64("N", e.n), Col::f64("Q", e.q)],
    )
}

pub fn fig1_8b() -> Stage {
    Stage::new("fig1_8b", file!(), run_fig1_8b)
        .reads(&RESONANCES)
        .reads(&SIM_RESONANCES)
        .outputs(&figure::OUTPUTS)
        .outputs(&[evidence::FINDINGS])
}

fn run_fig1_8b(ctx: &Ctx, _: &NoParams) -> Result<()> {
    let (curves, source) = measured(ctx)?;
    let e = findings::eq1_25(&resonances_of(&curves))?;
    // The thesis's own model (Eq 1.2 simulated on the same grid, analysed
    // by the same code): where its gain peaks lie against Eq 1.25.
    let model = findings::eq1_25(&SIM_RESONANCES.read(ctx)?)?;
    for (name, g) in [
        ("eq1_25", &e.eq1_25),
        ("gain_peak_locus", &e.gain_peak_locus),
    ] {
        if let Some(g) = g {
            ctx.metric(&format!("{name}_r_squared"), g.r_squared)?;
            ctx.metric(&format!("{name}_rmse"), g.rmse)?;
        }
    }
    if let (Some(g), Some(hb)) = (&model.eq1_25, &model.gain_peak_locus) {
        ctx.metric("eq1_25_r_squared_simulated", g.r_squared)?;
        ctx.metric("gain_peak_locus_r_squared_simulated", hb.r_squared)?;
    }
    let found = finding(
        "Figure 1.8b",
        "the experimental resonances follow the optimal stiffness–damping relationship K̂ = √(1 + 4/N²) (Eq 1.25)",
        "§1.5.1",
        findings::eq1_25_check(&e, &model),
    )
    .contradicted_by(findings::eq1_25_contradicted_by(&e, &model));
    evidence::write_findings(ctx, std::slice::from_ref(&found))?;
    let svg = charts::reduced_stiffness(&e.n, &e.khat).map_err(anyhow::Error::msg)?;
    let gof = e
        .eq1_25
        .as_ref()
        .map(|g| json!({"r_squared": g.r_squared, "rmse": g.rmse}));
    figure::publish(
        ctx,
        "Figure 1.8b",
        "Reduced stiffness against Weis-Fogh number",
        Caption::template(json!({"curves": e.n.len(), "eq1_25": gof, "finding": found})),
        source,
        &svg,
        vec![Col::f64("N", e.n), Col::f64("khat", e.khat)],
    )
}
