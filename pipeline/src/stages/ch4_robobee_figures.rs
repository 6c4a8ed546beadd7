//! Figures of the robobee transitions (Figs 4.3h–i, D.6), drawn from the
//! rows `robobee_analysis` wrote by `springwing_figures::ch4`, captioned by
//! `reports/captions/{ch4,app_d}.typ`.

use std::collections::BTreeMap;

use anyhow::{Result, anyhow};
use serde_json::json;
use springwing_figures::LineChart;
use springwing_figures::ch4::{self as chart, RunCourse};
use springwing_metrics::robobee::{MIN_PP_DEG, SMOOTHING_CYCLES, ShownRow};
use springwing_metrics::transition::{FLUCTUATING, SMOOTH_BAND, SMOOTH_FLUCTUATION};

use super::ch4_robobee::{BEE_FINDINGS, BEE_ORIGINS, COURSES, KR, SHOWN};
use super::figure::{self, Caption, data_source};
use crate::stage::{Ctx, NoParams, Stage};
use crate::table::Col;

/// The transitions as `robobee_analysis` shows them (sorted by f_s), each
/// run's cycles (t, pp, smoothed f) and K_r trace (t, K_r).
struct Shown {
    rows: Vec<ShownRow>,
    courses: BTreeMap<String, [Vec<f64>; 3]>,
    kr: BTreeMap<String, [Vec<f64>; 2]>,
}

fn read(ctx: &Ctx) -> Result<Shown> {
    let mut courses: BTreeMap<String, [Vec<f64>; 3]> = BTreeMap::new();
    for c in COURSES.read(ctx)? {
        let e = courses.entry(c.trial_id).or_default();
        e[0].push(c.t);
        e[1].push(c.pp_deg);
        e[2].push(c.f_smoothed_hz);
    }
    let mut kr: BTreeMap<String, [Vec<f64>; 2]> = BTreeMap::new();
    for k in KR.read(ctx)? {
        let e = kr.entry(k.trial_id).or_default();
        e[0].push(k.t);
        e[1].push(k.k_r);
    }
    Ok(Shown {
        rows: SHOWN.read(ctx)?,
        courses,
        kr,
    })
}

impl Shown {
    fn panels(&self, k: usize) -> [(String, LineChart); 2] {
        let r = &self.rows[k];
        let none = Default::default();
        let [t, pp, f] = self.courses.get(&r.trial_id).unwrap_or(&none);
        let onset = (r.onset_from_s, r.onset_to_s);
        chart::course_panels(&RunCourse {
            f_s: r.f_s_hz,
            duration: r.duration_s,
            t,
            pp,
            f_smoothed: f,
            onset: onset.0.is_finite().then_some(onset),
        })
    }
    /// The K_r schedules of the runs `rows`, the panel above their courses.
    fn schedules(&self, rows: &[usize]) -> (String, LineChart) {
        let none: [Vec<f64>; 2] = Default::default();
        let runs: Vec<(f64, &[f64], &[f64])> = rows
            .iter()
            .map(|&k| {
                let r = &self.rows[k];
                let [t, kr] = self.kr.get(&r.trial_id).unwrap_or(&none);
                (r.f_s_hz, t.as_slice(), kr.as_slice())
            })
            .collect();
        chart::kr_schedules(&runs)
    }
    /// The figure's data: each shown run's summary.
    fn data(&self, rows: &[usize]) -> Vec<Col> {
        let r = |k: &usize| &self.rows[*k];
        let f = |name: &str, g: fn(&ShownRow) -> f64| {
            Col::f64(name, rows.iter().map(|k| g(r(k))).collect())
        };
        vec![
            Col::str(
                "trial_id",
                rows.iter().map(|k| r(k).trial_id.clone()).collect(),
            ),
            f("f_s_hz", |r| r.f_s_hz),
            f("sync_pp_deg", |r| r.sync_pp_deg),
            f("async_pp_deg", |r| r.async_pp_deg),
            f("async_f_hz", |r| r.async_f_hz),
            f("ramp_pp_min_ratio", |r| r.ramp_pp_min_ratio),
            f("ramp_pp_fluctuation", |r| r.ramp_pp_fluctuation),
            f("ramp_f_fluctuation", |r| r.ramp_f_fluctuation),
        ]
    }
}

fn fig_stage(name: &str, run: fn(&Ctx, &NoParams) -> Result<()>) -> Stage {
    Stage::new(name, file!(), run)
        .reads(&SHOWN)
        .reads(&COURSES)
        .reads(&KR)
        .reads(&BEE_FINDINGS)
        .reads(&BEE_ORIGINS)
        .outputs(&figure::OUTPUTS)
}

/// Publishes `panels` of the runs `rows`, captioned with the criteria, those
/// runs and the findings of `figures`.
fn publish(
    ctx: &Ctx,
    r: &Shown,
    (number, title): (&str, &str),
    panels: &[(String, LineChart)],
    rows: &[usize],
    figures: &[&str],
) -> Result<()> {
    let svg = chart::multiples(panels).map_err(|e| anyhow!(e))?;
    let mut found = BEE_FINDINGS.read_json(ctx)?;
    found.retain(|f| figures.contains(&f.figure.as_str()));
    let runs: Vec<&ShownRow> = rows.iter().map(|&k| &r.rows[k]).collect();
    let mut runs = serde_json::to_value(runs)?;
    for v in runs.as_array_mut().into_iter().flatten() {
        if v["not_summarised"] == "" {
            v["not_summarised"] = json!(null);
        }
    }
    let vars = json!({
        "runs": runs, "findings": found, "smoothing": SMOOTHING_CYCLES, "band": SMOOTH_BAND,
        "smooth": SMOOTH_FLUCTUATION, "fluctuating": FLUCTUATING, "min_pp": MIN_PP_DEG,
        "mismatched_shown": r.rows.iter().any(|p| p.panel == "i"),
    });
    let o = BEE_ORIGINS.read_json(ctx)?;
    let source = data_source(&o.source, &o.twin_seed);
    let cap = Caption::template(vars);
    figure::publish(ctx, number, title, cap, source, &svg, r.data(rows))
}

pub fn fig_d6() -> Stage {
    fig_stage("fig_d6", run_fig_d6)
}

fn run_fig_d6(ctx: &Ctx, _: &NoParams) -> Result<()> {
    let r = read(ctx)?;
    let rows: Vec<usize> = (0..r.rows.len()).collect();
    let mut panels = vec![r.schedules(&rows)];
    panels.extend(rows.iter().flat_map(|&k| r.panels(k)));
    let title = "Synchronous to asynchronous transitions in the robobee wing";
    publish(
        ctx,
        &r,
        ("Figure D.6", title),
        &panels,
        &rows,
        &["Figure D.6"],
    )
}

pub fn fig4_3hi() -> Stage {
    fig_stage("fig4_3hi", run_fig4_3hi)
}

fn run_fig4_3hi(ctx: &Ctx, _: &NoParams) -> Result<()> {
    let r = read(ctx)?;
    let mut rows = Vec::new();
    let mut panels = Vec::new();
    for panel in ["h", "i"] {
        let Some(k) = r.rows.iter().position(|p| p.panel == panel) else {
            continue;
        };
        let [(title, full), _] = r.panels(k);
        panels.push((format!("({panel}) {title}"), full));
        rows.push(k);
    }
    if panels.is_empty() {
        return Err(anyhow!("no robobee transition could be summarised"));
    }
    panels.insert(0, r.schedules(&rows));
    let title = "Real-time synchronous-to-asynchronous transitions in the robobee wing";
    let figures = ["Figure 4.3h", "Figure 4.3i"];
    publish(ctx, &r, ("Figure 4.3h–i", title), &panels, &rows, &figures)
}
