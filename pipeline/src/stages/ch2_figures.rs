//! Chapter 2 experiments, the figures and tables: the hardware and
//! configurations (Tables 2.1, 2.2), Experiment 1 (Fig 2.4, 2.6, B.1,
//! Table 2.3) and Experiment 2 (Fig 2.5) drawn from the tables of
//! `ch2_experiment.rs`. Charts are `springwing_figures::ch2`, captions
//! `reports/captions/ch2.typ`.

use anyhow::Result;
use serde_json::{Value, json};
use springwing_figures::ch2 as charts;
use springwing_metrics::ch2::cross_flow::{self as flow, PhasePlots, PumpPair};
use springwing_metrics::ch2::findings::Tested;
use springwing_metrics::ch2::step_response::{self as step, StepExample, StepTrialRow};
use springwing_metrics::ch2::t95_trends::{self as trends, Portion};

use super::ch2_experiment::{
    CYCLES, EXAMPLE, FLOW_SETTINGS, FLOW_TRIALS, GOALS, PAIRS, STEP_SETTINGS, STEP_TRIALS,
};
use super::evidence::{self, Finding};
use super::figure::{self, Caption, Source, TableBody, data_source};
use crate::rules::{Rule, all_positive};
use crate::stage::{Ctx, NoParams, Params, Stage};
use crate::table::Col;

/// Writes the tested findings of a figure stage (declared output
/// [`evidence::FINDINGS`]) and returns them for its caption, in order, with
/// the reason of each finding this run could not test (too few trials).
fn record_findings(ctx: &Ctx, tested: Vec<Result<Option<Tested>, String>>) -> Result<Value> {
    let (mut rows, mut found) = (Vec::new(), Vec::new());
    for t in tested {
        match t {
            Ok(Some(t)) => {
                let f = Finding::new(
                    t.claim.figure,
                    t.claim.finding,
                    t.claim.place,
                    t.holds,
                    t.detail,
                )
                .contradicted_by(t.contradicted_by);
                found.push(serde_json::to_value(&f)?);
                rows.push(f);
            }
            Ok(None) => {}
            Err(e) => found.push(json!({ "error": e })),
        }
    }
    evidence::write_findings(ctx, &rows)?;
    Ok(Value::Array(found))
}

/// Where trials came from, from their rows' `source` and `twin_seed`.
fn source_of<'a>(rows: impl Iterator<Item = (&'a String, &'a String)>) -> Source {
    let (origin, seed): (Vec<String>, Vec<String>) =
        rows.map(|(o, s)| (o.clone(), s.clone())).unzip();
    data_source(&origin, &seed)
}

// ---------------------------------------------------------------------------
// Experiment 1: start-up and step (§2.3.3)

/// The Experiment 1 trials read back.
struct Transients {
    source: Source,
    rows: Vec<StepTrialRow>,
}

impl Transients {
    fn read(ctx: &Ctx) -> Result<Self> {
        let rows = STEP_TRIALS.read(ctx)?;
        let source = source_of(rows.iter().map(|r| (&r.source, &r.twin_seed)));
        Ok(Transients { source, rows })
    }
    /// `f` of each analysed trial.
    fn ok(&self, f: fn(&StepTrialRow) -> f64) -> Vec<f64> {
        self.rows.iter().filter(|r| r.ok()).map(f).collect()
    }
    /// The trials left out of the fits, for the captions.
    fn excluded(&self) -> Value {
        self.rows
            .iter()
            .filter(|r| !r.ok())
            .map(|r| json!({ "file": r.file, "status": r.status }))
            .collect()
    }
}

fn transients_input(name: &str, run: fn(&Ctx, &NoParams) -> Result<()>) -> Stage {
    Stage::new(name, file!(), run).reads(&STEP_TRIALS)
}

/// A figure stage drawn from the start-up and step analysis.
fn transients_figure(name: &str, run: fn(&Ctx, &NoParams) -> Result<()>) -> Stage {
    transients_input(name, run)
        .outputs(&[figure::OUTPUTS.as_slice(), &[evidence::FINDINGS]].concat())
}

pub fn table2_3() -> Stage {
    let s = transients_input("table2_3", run_table2_3).reads(&GOALS);
    STEP_SETTINGS.declare(s).outputs(&figure::TABLE_OUTPUTS)
}

fn run_table2_3(ctx: &Ctx, _: &NoParams) -> Result<()> {
    let t = Transients::read(ctx)?;
    let p = STEP_SETTINGS.read(ctx)?;
    let goals = GOALS.read(ctx)?;
    for g in &goals {
        ctx.metric(&format!("N_goal{}", g.goal), g.mean)?;
        ctx.metric(&format!("N_sd_goal{}", g.goal), g.sd)?;
    }
    let col = |f: fn(&step::GoalN) -> f64| goals.iter().map(f).collect::<Vec<f64>>();
    figure::publish_table(
        ctx,
        "Table 2.3",
        "Mean experimental N values and standard deviations",
        Caption::template(
            json!({ "fit_last_periods": p.fit_last_periods, "excluded": t.excluded() }),
        ),
        t.source.clone(),
        &TableBody {
            header: [
                "Goal N",
                "Actual N (ours)",
                "Actual N (thesis)",
                "Repeats used",
            ]
            .map(String::from)
            .to_vec(),
            rows: goals.iter().map(step::GoalN::cells).collect(),
        },
        vec![
            Col::f64("goal_N", col(|g| g.goal)),
            Col::f64("N_mean", col(|g| g.mean)),
            Col::f64("N_sd", col(|g| g.sd)),
            Col::i64(
                "repeats_used",
                goals.iter().map(|g| g.used as i64).collect(),
            ),
        ],
    )
}

pub fn fig2_4a() -> Stage {
    let s = transients_input("fig2_4a", run_fig2_4a).reads(&EXAMPLE);
    STEP_SETTINGS.declare(s).outputs(&figure::OUTPUTS)
}

fn run_fig2_4a(ctx: &Ctx, _: &NoParams) -> Result<()> {
    let t = Transients::read(ctx)?;
    let p = STEP_SETTINGS.read(ctx)?;
    let points = EXAMPLE.read(ctx)?;
    let series = |name: &str| StepExample::series(&points, name);
    let (motor, wing, peaks) = (series("motor"), series("wing"), series("peaks"));
    let (start_fit, step_fit) = (series("start_fit"), series("step_fit"));
    let svg = charts::step_response(&charts::StepTraces {
        t_s: &wing.0,
        motor_deg: &motor.1,
        wing_deg: &wing.1,
        peaks: (&peaks.0, &peaks.1),
        start_fit: (&start_fit.0, &start_fit.1),
        step_fit: (&step_fit.0, &step_fit.1),
    })
    .map_err(anyhow::Error::msg)?;
    let r = t
        .rows
        .iter()
        .find(|r| points.first().map(|p| &p.trial_id) == Some(&r.trial_id))
        .ok_or_else(|| anyhow::anyhow!("the example trial is not in the trial table"))?;
    figure::publish(
        ctx,
        "Figure 2.4a",
        "Responsiveness experiment: start-up and step response",
        Caption::template(json!({
            "trial": r.trial_id, "n_target": r.n_target, "spring": r.spring, "inertia": r.inertia,
            "f_hz": r.f_hz, "filter_order": p.filter_order, "cutoff_hz": p.cutoff_hz,
            "fix_theta0": p.fix_theta0, "fit_last_periods": p.fit_last_periods,
            "start_t95": r.start_t95, "start_n": r.start_N, "step_t95": r.step_t95, "step_n": r.step_N,
        })),
        t.source.clone(),
        &svg,
        vec![Col::f64("t_s", wing.0), Col::f64("wing_deg", wing.1)],
    )
}

/// Figs 2.4b/c: t̂95 against N for one portion of the runs, with its
/// linear fit and the thesis's.
fn t95_panel(ctx: &Ctx, number: &str, title: &str, portion: Portion) -> Result<()> {
    let t = Transients::read(ctx)?;
    let trend = trends::t95_trend(portion, &t.rows);
    let found = record_findings(ctx, trend.tested)?;
    if let Ok(f) = &trend.fit {
        ctx.metric("slope", f.slope.value)?;
        ctx.metric("slope_ci95", f.slope.ci95)?;
        ctx.metric("intercept", f.intercept.value)?;
        ctx.metric("r_squared", f.gof.r_squared)?;
    }
    ctx.metric("trials_used", trend.n.len())?;
    let (n, t95, thesis, xs) = (trend.n, trend.t95, trend.thesis, trend.n_axis);
    let line = trend.fit.as_ref().ok().map(|f| charts::Line {
        slope: f.slope.value,
        intercept: f.intercept.value,
        x: &xs,
        y: &trend.fit_y,
    });
    let svg = charts::t95_against_n(&n, &t95, line, thesis, &xs).map_err(anyhow::Error::msg)?;
    let fit = trend.fit.as_ref().ok().map(|f| {
        json!({ "slope": f.slope.value, "intercept": f.intercept.value, "ci95": f.slope.ci95, "r_squared": f.gof.r_squared })
    });
    figure::publish(
        ctx,
        number,
        title,
        Caption::template(json!({
            "fit": fit, "fit_error": trend.fit.as_ref().err(), "trials": n.len(),
            "thesis": { "slope": thesis.0, "intercept": thesis.1 },
            "excluded": t.excluded(), "found": found,
        })),
        t.source.clone(),
        &svg,
        vec![Col::f64("N", n), Col::f64("t95_strokes", t95)],
    )
}

pub fn fig2_4b() -> Stage {
    transients_figure("fig2_4b", run_fig2_4b)
}

fn run_fig2_4b(ctx: &Ctx, _: &NoParams) -> Result<()> {
    t95_panel(
        ctx,
        "Figure 2.4b",
        "Time to full amplitude at start-up against N",
        Portion::StartUp,
    )
}

pub fn fig2_4c() -> Stage {
    transients_figure("fig2_4c", run_fig2_4c)
}

fn run_fig2_4c(ctx: &Ctx, _: &NoParams) -> Result<()> {
    t95_panel(
        ctx,
        "Figure 2.4c",
        "Time to full amplitude after the input step against effective N",
        Portion::Step,
    )
}

pub fn fig2_6() -> Stage {
    transients_figure("fig2_6", run_fig2_6)
}

fn run_fig2_6(ctx: &Ctx, _: &NoParams) -> Result<()> {
    let t = Transients::read(ctx)?;
    let (ns, ts) = (t.ok(|r| r.start_N), t.ok(|r| r.start_t95));
    let (nq, tq) = (t.ok(|r| r.step_N), t.ok(|r| r.step_t95));
    let a = trends::step_arrows(&ns, &ts, &nq, &tq);
    if let Ok(f) = &a.trend {
        ctx.metric("slope", f.slope.value)?;
        ctx.metric("intercept", f.intercept.value)?;
        ctx.metric("r_squared", f.gof.r_squared)?;
    }
    if let Some(s) = a.mean_arrow_slope {
        ctx.metric("mean_arrow_slope", s)?;
    }
    let found = record_findings(ctx, a.tested)?;
    let line = a.trend.as_ref().ok().map(|f| charts::Line {
        slope: f.slope.value,
        intercept: f.intercept.value,
        x: &a.trend_n,
        y: &a.trend_y,
    });
    let svg = charts::step_arrows((&ns, &ts), (&nq, &tq), line).map_err(anyhow::Error::msg)?;
    let trend = a.trend.as_ref().ok().map(|f| {
        json!({ "slope": f.slope.value, "intercept": f.intercept.value, "r_squared": f.gof.r_squared })
    });
    figure::publish(
        ctx,
        "Figure 2.6",
        "Changes in N and t̂95 after the input step",
        Caption::template(json!({
            "trend": trend, "trend_error": a.trend.as_ref().err(), "excluded": t.excluded(), "found": found,
        })),
        t.source.clone(),
        &svg,
        vec![
            Col::f64("N_start", ns),
            Col::f64("t95_start", ts),
            Col::f64("N_step", nq),
            Col::f64("t95_step", tq),
        ],
    )
}

pub fn fig_b1() -> Stage {
    transients_figure("fig_b1", run_fig_b1)
}

fn run_fig_b1(ctx: &Ctx, _: &NoParams) -> Result<()> {
    let t = Transients::read(ctx)?;
    let goals = t.ok(|r| r.n_target);
    let s = trends::rise_spread(&goals, &t.ok(|r| r.start_N), &t.ok(|r| r.start_t95))?;
    let get = |g: &[springwing_metrics::comparison::Group],
               f: fn(&springwing_metrics::damping::Spread) -> f64| {
        g.iter().map(|x| f(&x.values)).collect::<Vec<f64>>()
    };
    let (nm, nsd) = (get(&s.n, |s| s.mean), get(&s.n, |s| s.sd));
    let (tm, tsd) = (get(&s.t95, |s| s.mean), get(&s.t95, |s| s.sd));
    for (g, (m, sd)) in s.t95.iter().zip(tm.iter().zip(&tsd)) {
        ctx.metric(&format!("t95_mean_goal{}", g.key), m)?;
        ctx.metric(&format!("t95_sd_goal{}", g.key), sd)?;
    }
    let found = record_findings(ctx, s.tested)?;
    let svg = charts::rise_spread((&nm, &nsd), (&tm, &tsd), trends::THESIS_START_LINE)
        .map_err(anyhow::Error::msg)?;
    figure::publish(
        ctx,
        "Figure B.1",
        "Rise time with error bars",
        Caption::template(json!({ "excluded": t.excluded(), "found": found })),
        t.source.clone(),
        &svg,
        vec![
            Col::f64("goal_N", s.n.iter().map(|g| g.key).collect()),
            Col::f64("N_mean", nm),
            Col::f64("N_sd", nsd),
            Col::f64("t95_mean", tm),
            Col::f64("t95_sd", tsd),
        ],
    )
}

// ---------------------------------------------------------------------------
// Experiment 2: constant cross-flow (§2.3.4)

/// Cross-flow pairs read back: all of them, and the analysed ones' columns.
struct Pairs {
    source: Source,
    all: Vec<PumpPair>,
    n: Vec<f64>,
    off: Vec<f64>,
    on: Vec<f64>,
    rel: Vec<f64>,
}

impl Pairs {
    fn read(ctx: &Ctx) -> Result<Self> {
        let trials = FLOW_TRIALS.read(ctx)?;
        let all = PAIRS.read(ctx)?;
        let ok = |f: fn(&PumpPair) -> f64| all.iter().filter(|p| p.ok()).map(f).collect();
        Ok(Pairs {
            source: source_of(trials.iter().map(|r| (&r.source, &r.twin_seed))),
            n: ok(|p| p.n_no_flow),
            off: ok(|p| p.nrmse_no_flow),
            on: ok(|p| p.nrmse_flow),
            rel: ok(|p| p.relative_amplitude),
            all,
        })
    }
    /// The configurations left out, for the captions.
    fn excluded(&self) -> Value {
        self.all
            .iter()
            .filter(|p| !p.ok())
            .map(|p| json!({ "goal": p.n_target, "status": p.status }))
            .collect()
    }
    /// The thesis's Fig 2.5 findings that belong to `figure`.
    fn findings(&self, figure: &str) -> Vec<Result<Option<Tested>, String>> {
        flow::findings_of(figure, &self.n, &self.off, &self.on, &self.rel)
    }
}

/// A figure stage drawn from the flow-on/flow-off pairs of the cross-flow analysis.
fn crossflow_figure(name: &str, run: fn(&Ctx, &NoParams) -> Result<()>) -> Stage {
    Stage::new(name, file!(), run)
        .reads(&FLOW_TRIALS)
        .reads(&PAIRS)
        .outputs(&[figure::OUTPUTS.as_slice(), &[evidence::FINDINGS]].concat())
}

impl Params for PhasePlots {
    fn check(&self) -> Rule {
        all_positive("phase_plot_n", &self.phase_plot_n)
    }
}

pub fn fig2_5b() -> Stage {
    let s = Stage::new("fig2_5b", file!(), run_fig2_5b)
        .reads(&FLOW_TRIALS)
        .reads(&PAIRS)
        .reads(&CYCLES);
    FLOW_SETTINGS
        .declare(s)
        .outputs(&[figure::OUTPUTS.as_slice(), &[evidence::FINDINGS]].concat())
}

fn run_fig2_5b(ctx: &Ctx, p: &PhasePlots) -> Result<()> {
    let a = FLOW_SETTINGS.read(ctx)?;
    let cycles = CYCLES.read(ctx)?;
    let g: Vec<f64> = cycles.iter().map(|c| c.n_target).collect();
    let pump: Vec<String> = cycles.iter().map(|c| c.pump.clone()).collect();
    let th: Vec<f64> = cycles.iter().map(|c| c.theta_deg).collect();
    let om: Vec<f64> = cycles.iter().map(|c| c.omega_deg_s).collect();
    let drawn = flow::phase_plot_goals(&g, &p.phase_plot_n);
    let d = Pairs::read(ctx)?;
    let found = record_findings(ctx, d.findings("Figure 2.5b"))?;
    let cycles = charts::Cycles {
        n_target: &g,
        pump: &pump,
        theta_deg: &th,
        omega_deg_s: &om,
    };
    let svg = charts::limit_cycles(&cycles, &drawn).map_err(anyhow::Error::msg)?;
    figure::publish(
        ctx,
        "Figure 2.5b",
        "Limit cycles with and without cross-flow",
        Caption::template(json!({
            "phase_plot_periods": a.phase_plot_periods, "drawn": drawn, "found": found,
        })),
        d.source,
        &svg,
        vec![
            Col::f64("n_target", g),
            Col::str("pump", pump),
            Col::f64("theta_deg", th),
            Col::f64("omega_deg_s", om),
        ],
    )
}

pub fn fig2_5c() -> Stage {
    FLOW_SETTINGS.declare(crossflow_figure("fig2_5c", run_fig2_5c))
}

fn run_fig2_5c(ctx: &Ctx, _: &NoParams) -> Result<()> {
    let a = FLOW_SETTINGS.read(ctx)?;
    let d = Pairs::read(ctx)?;
    let f = flow::error_fits(&d.n, &d.off, &d.on);
    ctx.metric("baseline_nrmse", f.baseline)?;
    if let Some(m) = f.max_flow {
        ctx.metric("max_nrmse_flow", m)?;
    }
    let found = record_findings(ctx, d.findings("Figure 2.5c"))?;
    if let Ok(p) = &f.inverse {
        ctx.metric("inverse_A", p.a)?;
        ctx.metric("inverse_r_squared", p.r_squared)?;
    }
    if let Ok(p) = &f.power {
        ctx.metric("power_A", p.a)?;
        ctx.metric("power_B", p.b)?;
        ctx.metric("power_r_squared", p.r_squared)?;
    }
    fn drawn(r: &Result<flow::FittedLaw, String>) -> Option<charts::PowerCurve<'_>> {
        let p = r.as_ref().ok()?;
        Some(charts::PowerCurve {
            a: p.a,
            b: p.b,
            y: &p.y,
        })
    }
    let (ta, tb, tc) = flow::THESIS_POWER_LAW;
    let laws = (drawn(&f.inverse), drawn(&f.power));
    let svg = charts::fit_errors(
        &d.n,
        (&d.off, &d.on),
        &f.n_axis,
        laws,
        (ta, tb, tc, &f.thesis_y),
    )
    .map_err(anyhow::Error::msg)?;
    figure::publish(
        ctx,
        "Figure 2.5c",
        "Normalised sine-fit error with and without cross-flow",
        Caption::template(json!({
            "fit_periods": a.crossflow_fit_periods, "free_offset": a.crossflow_fit_offset, "c": f.baseline,
            "inverse": f.inverse.as_ref().ok(), "inverse_error": f.inverse.as_ref().err(),
            "power": f.power.as_ref().ok(), "power_error": f.power.as_ref().err(),
            "excluded": d.excluded(), "found": found,
        })),
        d.source.clone(),
        &svg,
        vec![
            Col::f64("N", d.n),
            Col::f64("nrmse_no_flow", d.off),
            Col::f64("nrmse_flow", d.on),
        ],
    )
}

pub fn fig2_5d() -> Stage {
    crossflow_figure("fig2_5d", run_fig2_5d)
}

fn run_fig2_5d(ctx: &Ctx, _: &NoParams) -> Result<()> {
    let d = Pairs::read(ctx)?;
    let mean = flow::mean_relative_amplitude(&d.rel);
    ctx.metric("mean_relative_amplitude", mean)?;
    ctx.metric("mean_amplitude_reduction_percent", 100.0 * (1.0 - mean))?;
    let found = record_findings(ctx, d.findings("Figure 2.5d"))?;
    let svg = charts::relative_amplitude(&d.n, &d.rel, mean, flow::THESIS_RELATIVE_AMPLITUDE)
        .map_err(anyhow::Error::msg)?;
    figure::publish(
        ctx,
        "Figure 2.5d",
        "Relative flapping amplitude under cross-flow",
        Caption::template(json!({
            "mean": mean, "reduction": 1.0 - mean, "excluded": d.excluded(), "found": found,
        })),
        d.source.clone(),
        &svg,
        vec![Col::f64("N", d.n), Col::f64("relative_amplitude", d.rel)],
    )
}
