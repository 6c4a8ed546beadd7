//! Figures of the Chapter 3 and 4 robot experiments (Figs 3.9–3.12c,
//! 4.3e–f, 4.6, D.5), drawn from the `ch3_4_trials` tables.

use std::collections::BTreeMap;

use anyhow::{Context, Result, anyhow};
use serde_json::json;
use springwing_figures::ch3::{self, Trace};
use springwing_metrics::oscillation::ch4_robots;
use springwing_metrics::oscillation::experiments::{self, Tested};
use springwing_metrics::oscillation::trials::{CycleRow, TraceRow, TrialRow};
use springwing_metrics::oscillation::{self as osc};
use springwing_signal::fits::LinearFit;
use springwing_simulation::async_wing::StatedRobot;

use super::ch3_4_experiment::{CYCLE_TABLE, Ch34Analysis, TRACE_TABLE, TRIALS};
use super::evidence::{self, Finding};
use super::figure::{self, Caption, Source, data_source};
use crate::stage::{Ctx, Stage};
use crate::table::Col;

/// The analysed trials read back.
struct Trials {
    source: Source,
    rows: Vec<TrialRow>,
    cycles: BTreeMap<String, Vec<CycleRow>>,
    traces: BTreeMap<String, Vec<TraceRow>>,
}

/// A figure's data table: the trials' ids, status and regime, and every
/// numeric column (by name) that any of them has.
fn table_of(rows: &[TrialRow]) -> Vec<Col> {
    let pick = |f: fn(&TrialRow) -> &String| rows.iter().map(|r| f(r).clone()).collect();
    let mut cols = vec![
        Col::str("trial_id", pick(|r| &r.trial_id)),
        Col::str("status", pick(|r| &r.status)),
        Col::str("regime", pick(|r| &r.regime)),
    ];
    let nums: Vec<_> = rows.iter().map(|r| r.numbers()).collect();
    let mut names: Vec<(usize, &str)> = TrialRow::default()
        .numbers()
        .iter()
        .enumerate()
        .map(|(j, (k, _))| (j, *k))
        .collect();
    names.sort_by_key(|&(_, k)| k);
    for (j, k) in names {
        if nums.iter().any(|n| n[j].1.is_finite()) {
            cols.push(Col::f64(k, nums.iter().map(|n| n[j].1).collect()));
        }
    }
    cols
}

/// Rows grouped by trial.
fn by_trial<R>(rows: Vec<R>, id: fn(&R) -> &str) -> BTreeMap<String, Vec<R>> {
    let mut out: BTreeMap<String, Vec<R>> = BTreeMap::new();
    for r in rows {
        out.entry(id(&r).to_string()).or_default().push(r);
    }
    out
}

impl Trials {
    fn read(ctx: &Ctx) -> Result<Self> {
        let rows = TRIALS.read(ctx)?;
        let origin: Vec<String> = rows.iter().map(|r| r.source.clone()).collect();
        let seeds: Vec<String> = rows.iter().map(|r| r.twin_seed.clone()).collect();
        Ok(Trials {
            source: data_source(&origin, &seeds),
            rows,
            cycles: by_trial(CYCLE_TABLE.read(ctx)?, |r| &r.trial_id),
            traces: by_trial(TRACE_TABLE.read(ctx)?, |r| &r.trial_id),
        })
    }
    /// The rows of experiment `exp`, in table order.
    fn of_rows(&self, exp: &str) -> Vec<TrialRow> {
        self.rows
            .iter()
            .filter(|r| r.experiment == exp)
            .cloned()
            .collect()
    }
    /// Time, wing angle (deg) and K_r of a trial's trace.
    fn trace_of(&self, id: &str) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let v = self.traces.get(id);
        let v = v.map_or(&[][..], |v| v.as_slice());
        (
            v.iter().map(|a| a.t).collect(),
            v.iter().map(|a| a.angle_deg).collect(),
            v.iter().map(|a| a.kr).collect(),
        )
    }
    /// Time, peak-to-peak (deg) and frequency of a trial's cycles.
    fn cycles_of(&self, id: &str) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let v = self.cycles.get(id);
        let v = v.map_or(&[][..], |v| v.as_slice());
        (
            v.iter().map(|a| a.t).collect(),
            v.iter().map(|a| a.pp_deg).collect(),
            v.iter().map(|a| a.f_hz).collect(),
        )
    }
}

fn fig_stage(name: &str, run: fn(&Ctx, &Ch34Analysis) -> Result<()>) -> Stage {
    Stage::new(name, file!(), run)
        .section("ch3_4_analysis")
        .reads(&TRIALS)
        .reads(&CYCLE_TABLE)
        .reads(&TRACE_TABLE)
        .outputs(&figure::OUTPUTS)
}

/// A figure stage that also tests the thesis's findings on its data.
fn tested_fig_stage(name: &str, run: fn(&Ctx, &Ch34Analysis) -> Result<()>) -> Stage {
    fig_stage(name, run).outputs(&[evidence::FINDINGS])
}

/// A finding from an [`osc::findings::Outcome`].
fn finding(figure: &str, text: &str, place: &str, o: osc::findings::Outcome) -> Finding {
    Finding::new(figure, text, place, o.holds, o.detail)
        .untestable(o.untestable)
        .contradicted_by(o.contradicted_by)
}

/// Writes the tested findings and returns them for the caption.
fn write_tested(ctx: &Ctx, tested: &[Tested]) -> Result<Vec<Finding>> {
    let found: Vec<Finding> = tested
        .iter()
        .map(|t| finding(t.figure, t.finding, t.place, t.outcome.clone()))
        .collect();
    evidence::write_findings(ctx, &found)?;
    Ok(found)
}

/// The thesis's own Ch3 model at a trial's stated rig, with inertia `inertia`.
fn ch3_model(r: &TrialRow, inertia: f64) -> (f64, f64) {
    StatedRobot {
        stiffness: r.stiffness,
        inertia,
        gamma: r.gamma,
        kappa: r.kappa,
        r3: r.r3,
        mu: r.mu,
    }
    .limit_cycle()
}

/// The regime rule's settings, for the captions that state it.
fn rule(p: &Ch34Analysis) -> serde_json::Value {
    json!({ "min_pp_deg": p.min_pp_deg, "min_cycles": p.min_cycles })
}

/// Trials whose analysis failed, for the caption.
fn failed(rows: &[TrialRow]) -> serde_json::Value {
    rows.iter()
        .filter(|r| r.status != "ok")
        .map(|r| json!({ "trial": r.trial_id, "status": r.status }))
        .collect()
}

fn svg_of(r: Result<String, String>) -> Result<String> {
    r.map_err(anyhow::Error::msg)
}

pub fn fig3_9() -> Stage {
    tested_fig_stage("fig3_9", run_fig3_9)
}

fn run_fig3_9(ctx: &Ctx, p: &Ch34Analysis) -> Result<()> {
    let t = Trials::read(ctx)?;
    let s = experiments::mu_sweep(&t.of_rows("ch3_mu_sweep"), &ch3_model)
        .context("amplitude and frequency trends")?;
    if let Some((fa, ff)) = &s.trends {
        ctx.metric("amplitude_slope_deg_per_mu", fa.slope.value)?;
        ctx.metric("frequency_slope_hz_per_mu", ff.slope.value)?;
        ctx.metric("amplitude_r_squared", fa.gof.r_squared)?;
    }
    if let Some((lo, hi)) = s.threshold {
        ctx.metric("mu_threshold_upper", hi)?;
        ctx.metric("mu_threshold_lower", lo)?;
    }
    let found = write_tested(ctx, &s.tested)?;
    let traces = s.examples.iter().map(|(k, r)| {
        let (x, y, _) = t.trace_of(&r.trial_id);
        Trace::new(format!("{} (μ = {})", r.regime, r.mu), x, y, *k)
    });
    let fitted = |f: &LinearFit| (f.slope.value, s.mu.iter().map(|&m| f.eval(m)).collect());
    let fits = s.trends.as_ref().map(|(fa, ff)| (fitted(fa), fitted(ff)));
    let svg = svg_of(ch3::fig3_9(traces.collect(), &s.mu, &s.pp, &s.f, fits))?;
    let outcomes: Vec<_> = s
        .trials
        .iter()
        .map(|r| json!({ "mu": r.mu, "regime": r.regime }))
        .collect();
    let trend = s.trends.as_ref().map(|(fa, ff)| {
        json!({ "amplitude_slope": fa.slope.value, "r_squared": fa.gof.r_squared, "frequency_slope": ff.slope.value })
    });
    let vars = json!({
        "rule": rule(p), "outcomes": outcomes, "trend": trend, "findings": found, "failed": failed(&s.trials),
    });
    figure::publish(
        ctx,
        "Figure 3.9",
        "Experimental control of amplitude and frequency",
        Caption::template(vars),
        t.source.clone(),
        &svg,
        table_of(&s.trials),
    )
}

pub fn fig3_10() -> Stage {
    tested_fig_stage("fig3_10", run_fig3_10)
}

fn run_fig3_10(ctx: &Ctx, _: &Ch34Analysis) -> Result<()> {
    let t = Trials::read(ctx)?;
    let e = experiments::inertia_experiment(&t.of_rows("ch3_inertia"), &ch3_model);
    if let Some((_, s)) = &e.change {
        ctx.metric("before_pp_deg", s.before_pp_deg)?;
        ctx.metric("after_pp_deg", s.after_pp_deg)?;
        ctx.metric("before_f_hz", s.before_f_hz)?;
        ctx.metric("after_f_hz", s.after_f_hz)?;
        ctx.metric("amp_freq_product_ratio", s.product_ratio())?;
    }
    let spread = experiments::product_spread(&e.product);
    if let Some((m, sd)) = spread {
        ctx.metric("sweep_amp_freq_product_cv", sd / m)?;
    }
    let found = write_tested(ctx, &e.tested)?;
    let change = e.change.as_ref().map(|(r, _)| ch3::MassChangePlot {
        t_change_s: r.t_change_s,
        trace: {
            let (x, y, _) = t.trace_of(&r.trial_id);
            (x, y)
        },
        cycles: t.cycles_of(&r.trial_id),
    });
    let svg = svg_of(ch3::fig3_10(change, &e.inertia, &e.pp, &e.f, &e.product))?;
    let mut all: Vec<TrialRow> = e.change.iter().map(|c| c.0.clone()).collect();
    all.extend(e.sweep.iter().cloned());
    let step = e.change.as_ref().map(|(_, s)| {
        json!({ "before_pp": s.before_pp_deg, "before_f": s.before_f_hz, "after_pp": s.after_pp_deg,
                "after_f": s.after_f_hz, "ratio": s.product_ratio() })
    });
    let product = spread.map(|(m, sd)| json!({ "n": e.product.len(), "mean": m, "sd": sd }));
    let vars =
        json!({ "step": step, "product": product, "findings": found, "failed": failed(&all) });
    figure::publish(
        ctx,
        "Figure 3.10",
        "Adaptation to changes in natural frequency",
        Caption::template(vars),
        t.source.clone(),
        &svg,
        table_of(&all),
    )
}

pub fn fig3_11() -> Stage {
    tested_fig_stage("fig3_11", run_fig3_11)
}

fn run_fig3_11(ctx: &Ctx, _: &Ch34Analysis) -> Result<()> {
    let t = Trials::read(ctx)?;
    let rows = t.of_rows("ch3_collision");
    let c = experiments::collision_experiment(&rows);
    for run in &c.runs {
        let r = &run.trial;
        let which = if run.synchronous { "sync" } else { "dsa" };
        ctx.metric(&format!("{which}_stopped"), r.stop_periods.is_finite())?;
        if r.stop_periods.is_finite() {
            ctx.metric(&format!("{which}_stop_periods"), r.stop_periods)?;
        }
        if !run.synchronous {
            ctx.metric(
                "dsa_restart_amplitude_ratio",
                r.after_pp_deg / r.before_pp_deg,
            )?;
            ctx.metric("dsa_restart_frequency_ratio", r.after_f_hz / r.before_f_hz)?;
        }
    }
    let found = write_tested(ctx, &c.tested)?;
    let traces = c.runs.iter().map(|run| {
        let (x, y, _) = t.trace_of(&run.trial.trial_id);
        (run.synchronous, x, y)
    });
    let svg = svg_of(ch3::fig3_11(traces.collect()))?;
    let runs: Vec<_> = c.runs.iter().map(|run| {
        let r = &run.trial;
        // a stop time is infinite when the wing never stops, NaN when not measured
        json!({ "synchronous": run.synchronous, "never_stops": r.stop_periods.is_infinite(),
                "stop_periods": r.stop_periods, "before_pp": r.before_pp_deg, "before_f": r.before_f_hz,
                "after_pp": r.after_pp_deg, "after_f": r.after_f_hz })
    }).collect();
    let vars = json!({ "runs": runs, "findings": found, "failed": failed(&rows) });
    figure::publish(
        ctx,
        "Figure 3.11",
        "Adaptation to collisions",
        Caption::template(vars),
        t.source.clone(),
        &svg,
        table_of(&rows),
    )
}

pub fn fig3_12c() -> Stage {
    fig_stage("fig3_12c", run_fig3_12c)
}

fn run_fig3_12c(ctx: &Ctx, p: &Ch34Analysis) -> Result<()> {
    let t = Trials::read(ctx)?;
    let rows = t.of_rows("robobee_dsa");
    if let Some(r) = rows.iter().find(|r| r.trial_id == "mu_high") {
        ctx.metric("mu_high_pp_deg", r.pp_deg)?;
        ctx.metric("mu_high_f_hz", r.f_peaks_hz)?;
    }
    let runs = rows.iter().map(|r| {
        let (x, y, _) = t.trace_of(&r.trial_id);
        ch3::BeeRun {
            trial: r.trial_id.clone(),
            mu_hat: r.mu_hat,
            regime: r.regime.clone(),
            t: x,
            angle_deg: y,
        }
    });
    let svg = svg_of(ch3::fig3_12c(runs.collect()))?;
    let runs: Vec<_> = rows.iter().map(|r| {
        json!({ "trial": r.trial_id, "regime": r.regime, "pp": r.pp_deg, "f": r.f_peaks_hz })
    }).collect();
    let vars = json!({ "runs": runs, "rule": rule(p), "failed": failed(&rows) });
    figure::publish(
        ctx,
        "Figure 3.12c",
        "Asynchronous robobee below and above the μ threshold",
        Caption::template(vars),
        t.source.clone(),
        &svg,
        table_of(&rows),
    )
}

pub fn fig4_3ef() -> Stage {
    tested_fig_stage("fig4_3ef", run_fig4_3ef)
}

fn run_fig4_3ef(ctx: &Ctx, p: &Ch34Analysis) -> Result<()> {
    let t = Trials::read(ctx)?;
    let rows = t.of_rows("ch4_grid");
    let g = ch4_robots::grid(&rows, p.entrain_tol)?;
    ctx.metric("cells", rows.len())?;
    ctx.metric("cells_no_oscillation", g.no_oscillation.len())?;
    ctx.metric("cells_failed", g.failed)?;
    ctx.metric("kr0_max_oscillating_t0_over_tn", g.kr0_max_oscillating)?;
    if let Some(t_n) = g.t_n_s {
        ctx.metric("t_n_s", t_n)?;
    }
    let found = write_tested(ctx, &g.tested)?;
    let svg = svg_of(ch3::fig4_3ef(&g.kr, &g.t0_over_tn, g.power_mw, g.f_over_fs))?;
    let vars = json!({
        "n_kr": g.kr.len(), "n_t0": g.t0_over_tn.len(), "window_s": p.grid_window_s,
        "no_oscillation": g.no_oscillation.len(), "failed": g.failed,
        "kr0_max": g.kr0_max_oscillating, "rule": rule(p), "findings": found,
    });
    figure::publish(
        ctx,
        "Figure 4.3e–f",
        "Synchronous–asynchronous parameter sweep on the roboflapper",
        Caption::template(vars),
        t.source.clone(),
        &svg,
        table_of(&rows),
    )
}

pub fn fig4_6() -> Stage {
    tested_fig_stage("fig4_6", run_fig4_6)
}

fn run_fig4_6(ctx: &Ctx, _: &Ch34Analysis) -> Result<()> {
    let t = Trials::read(ctx)?;
    let rows = t.of_rows("ch4_transitions");
    if rows.is_empty() {
        return Err(anyhow!("no ch4_transitions trials"));
    }
    let tr = ch4_robots::transitions(&rows, &|id| t.cycles.get(id).cloned().unwrap_or_default())?;
    for run in &tr.runs {
        ctx.metric(&format!("pp_cv_ratio_{}", run.trial.fs_over_fa), run.pp_cv)?;
    }
    // the free asynchronous motion (first K_r = 0 hold) and the synchronous
    // one of the matched trial (§4.6.2: f_a = 3.2 Hz, ~100°, same amplitude)
    if let Some(r) = &tr.matched {
        ctx.metric("async_f_hz_matched", r.async_first_f_hz)?;
        ctx.metric("async_pp_deg_matched", r.async_first_pp_deg)?;
        ctx.metric("sync_pp_deg_matched", r.sync_pp_deg)?;
    }
    let found = write_tested(ctx, &tr.tested)?;
    let panels = tr.runs.iter().map(|run| ch3::TransitionPanel {
        label: format!("f_s/f_a = {}", run.trial.fs_over_fa),
        trace: t.trace_of(&run.trial.trial_id),
        cycles: (run.t.clone(), run.pp.clone(), run.f_mean.clone()),
        f_s: run.trial.f_s_hz,
    });
    let svg = svg_of(ch3::fig4_6(panels.collect()))?;
    let sorted: Vec<TrialRow> = tr.runs.iter().map(|r| r.trial.clone()).collect();
    let vars = json!({ "findings": found, "failed": failed(&sorted) });
    figure::publish(
        ctx,
        "Figure 4.6",
        "Reversible transitions across the synchronous–asynchronous bridge",
        Caption::template(vars),
        t.source.clone(),
        &svg,
        table_of(&sorted),
    )
}

pub fn fig_d5() -> Stage {
    tested_fig_stage("fig_d5", run_fig_d5)
}

fn run_fig_d5(ctx: &Ctx, p: &Ch34Analysis) -> Result<()> {
    let t = Trials::read(ctx)?;
    let rows = t.of_rows("ch4_entrainment");
    let e = ch4_robots::entrainment(&rows)?;
    for lv in &e.levels {
        if let Some((lo, hi)) = lv.widest {
            ctx.metric(&format!("band_lo_hz_level{}", lv.level), lo)?;
            ctx.metric(&format!("band_hi_hz_level{}", lv.level), hi)?;
        }
    }
    let found = write_tested(ctx, &e.tested)?;
    let plot = e.levels.iter().map(|lv| ch3::EntrainmentLevel {
        level: lv.level,
        f_s: lv.f_s.clone(),
        f: lv.f.clone(),
        pp_sd: lv.pp_sd.clone(),
    });
    let svg = svg_of(ch3::fig_d5(plot.collect()))?;
    let bands: Vec<_> = e
        .levels
        .iter()
        .map(|lv| json!({ "level": lv.level, "bands": lv.bands }))
        .collect();
    let vars = json!({
        "periodic_cv": p.periodic_cv, "entrain_tol": p.entrain_tol, "lock_slip_cycles": p.lock_slip_cycles,
        "levels": bands, "findings": found, "failed": failed(&rows),
    });
    figure::publish(
        ctx,
        "Figure D.5",
        "Synchronous entrainment of asynchronous oscillations",
        Caption::template(vars),
        t.source.clone(),
        &svg,
        table_of(&rows),
    )
}
