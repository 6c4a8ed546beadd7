//! Fig 2.7, the tradeoffs of the Weis-Fogh number, drawn from this
//! project's own results: (a) the Ch1 resonances, (b) Eq 2.4 (the
//! `efficiency_theory` curves), (c) the Experiment 1 start-ups of Fig 2.4b,
//! (d) the Experiment 2 cross-flow pairs of Fig 2.5c; and (e) the insects
//! whose N the text gives (`data/literature/weis_fogh_numbers/`).

use anyhow::{Context, Result, anyhow};
use serde::{Deserialize, Serialize};
use serde_json::json;
use springwing_figures::ch2 as charts;
use springwing_metrics::ch1_sweep::ResonanceRow;
use springwing_metrics::ch2::step_response::StepTrialRow;
use springwing_metrics::ch2::tradeoffs::{Flier, Tradeoffs, Trend, place, tradeoffs};

use super::ch1_experiment::RESONANCES;
use super::ch1_theory::{EFFICIENCY_CURVES, EfficiencyPoint};
use super::ch2_experiment::{PAIRS, STEP_TRIALS};
use super::figure::{self, Caption, Source};
use crate::rules::{Rule, all_positive};
use crate::stage::{Ctx, Params, Stage};
use crate::table::Col;

pub const LITERATURE: &str = "data/literature/weis_fogh_numbers";
/// The band of N the thesis marks in Fig 2.7e ("N = 1 − 8").
const BAND: (f64, f64) = (1.0, 8.0);

/// `fliers.toml`: the fliers whose N a source gives, and what is missing.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Fliers {
    #[serde(default)]
    flier: Vec<Flier>,
    #[serde(default)]
    missing: Vec<Missing>,
}

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Missing {
    what: String,
    source: String,
}

/// Fig 2.7b: the thesis does not state the γ it draws; these are on the
/// `efficiency_theory` grid (0 to 0.5 in steps of 0.05).
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Fig27 {
    pub gammas: Vec<f64>,
}

impl Default for Fig27 {
    fn default() -> Self {
        Self {
            gammas: vec![0.05, 0.1, 0.2],
        }
    }
}

impl Params for Fig27 {
    fn check(&self) -> Rule {
        all_positive("gammas", &self.gammas)
    }
}

pub fn fig2_7() -> Stage {
    Stage::new("fig2_7", file!(), run_fig2_7)
        .reads(&RESONANCES)
        .reads(&EFFICIENCY_CURVES)
        .reads(&STEP_TRIALS)
        .reads(&PAIRS)
        .path(LITERATURE, &[".toml"])
        .outputs(&figure::OUTPUTS)
}

fn fliers(ctx: &Ctx) -> Result<Fliers> {
    let file = ctx.path(LITERATURE)?.join("fliers.toml");
    let text =
        std::fs::read_to_string(&file).with_context(|| format!("reading {}", file.display()))?;
    toml::from_str(&text).map_err(|e| anyhow!("{}: {}", file.display(), e))
}

/// A trend's fit as the chart and the caption take it.
fn fitted(t: &Trend) -> (Option<(f64, f64)>, serde_json::Value) {
    let fit = t.fit.as_ref().ok();
    let line = fit.map(|f| (f.slope.value, f.intercept.value));
    let vars = json!({
        "points": t.n.len(), "rising": t.direction(),
        "slope": fit.map(|f| f.slope.value), "fit_error": t.fit.as_ref().err(),
    });
    (line, vars)
}

fn run_fig2_7(ctx: &Ctx, p: &Fig27) -> Result<()> {
    let (resonances, steps) = (RESONANCES.read(ctx)?, STEP_TRIALS.read(ctx)?);
    let t = tradeoffs(&resonances, &steps, &PAIRS.read(ctx)?);
    let efficiency = efficiency_at(&EFFICIENCY_CURVES.read(ctx)?, &p.gammas)?;
    let lit = fliers(ctx)?;
    let (placed, unplaced) =
        place(&lit.flier).map_err(|e| anyhow!("{LITERATURE}/fliers.toml: {e}"))?;
    for (f, n) in &placed {
        ctx.metric(&format!("N {}", f.name), *n)?;
    }
    let described = |v: &[(&Flier, f64)]| -> Vec<serde_json::Value> {
        v.iter()
            .map(|(f, n)| json!({ "name": f.name, "n": n, "bound": f.upper_bound, "source": f.source, "mass_ug": f.body_mass_kg.map(|m| m * 1e9) }))
            .collect()
    };
    let (placed_vars, unplaced_vars) = (described(&placed), described(&unplaced));
    let drawn = placed
        .iter()
        .map(|(f, n)| charts::Placed {
            name: f.name.clone(),
            mass_ug: f.body_mass_kg.unwrap_or(f64::NAN) * 1e9,
            mass_sd_ug: f.body_mass_sd_kg.unwrap_or(0.0) * 1e9,
            n: *n,
        })
        .collect();
    let (a_line, a) = fitted(&t.amplitude);
    let (c_line, c) = fitted(&t.response);
    let (d_line, d) = fitted(&t.perturbed);
    let (u_line, _) = fitted(&t.unperturbed);
    let svg = charts::tradeoffs(&charts::Tradeoffs {
        amplitude: against(&t.amplitude, a_line),
        efficiency: efficiency
            .iter()
            .map(|(g, n, e)| (*g, n.as_slice(), e.as_slice()))
            .collect(),
        response: against(&t.response, c_line),
        perturbed: against(&t.perturbed, d_line),
        unperturbed: against(&t.unperturbed, u_line),
        fliers: drawn,
        band: BAND,
    })
    .map_err(anyhow::Error::msg)?;
    figure::publish(
        ctx,
        "Figure 2.7",
        "Tradeoffs of the Weis-Fogh number",
        Caption::template(json!({
            "amplitude": a, "gammas": p.gammas, "response": c, "perturbed": d,
            "placed": placed_vars, "unplaced": unplaced_vars, "missing": lit.missing, "band": [BAND.0, BAND.1],
        })),
        source_of(&resonances, &steps),
        &svg,
        columns(&t),
    )
}

/// Eq 2.4's η against N at each of `gammas`, from the grid of `curves`.
fn efficiency_at(
    curves: &[EfficiencyPoint],
    gammas: &[f64],
) -> Result<Vec<(f64, Vec<f64>, Vec<f64>)>> {
    gammas
        .iter()
        .map(|&g| {
            let (n, eta): (Vec<f64>, Vec<f64>) = curves
                .iter()
                .filter(|r| (r.gamma - g).abs() < 1e-9)
                .map(|r| (r.n, r.eta))
                .unzip();
            anyhow::ensure!(
                !n.is_empty(),
                "fig2_7: gammas contains {g}, which is not on the efficiency_theory grid"
            );
            Ok((g, n, eta))
        })
        .collect()
}

/// Where the experiment panels' trials came from (Ch1 and Experiment 1).
fn source_of(resonances: &[ResonanceRow], steps: &[StepTrialRow]) -> Source {
    let origins = resonances.iter().map(|r| (&r.source, &r.twin_seed));
    let origins = origins.chain(steps.iter().map(|r| (&r.source, &r.twin_seed)));
    let (origin, seed): (Vec<String>, Vec<String>) =
        origins.map(|(o, s)| (o.clone(), s.clone())).unzip();
    figure::data_source(&origin, &seed)
}

/// The plotted points of panels a, c and d, one row per point.
fn columns(t: &Tradeoffs) -> Vec<Col> {
    let panels = [
        ("a", &t.amplitude),
        ("c", &t.response),
        ("d flow", &t.perturbed),
        ("d no flow", &t.unperturbed),
    ];
    vec![
        Col::str(
            "panel",
            panels
                .iter()
                .flat_map(|(k, tr)| vec![k.to_string(); tr.n.len()])
                .collect(),
        ),
        Col::f64(
            "N",
            panels.iter().flat_map(|(_, tr)| tr.n.clone()).collect(),
        ),
        Col::f64(
            "value",
            panels.iter().flat_map(|(_, tr)| tr.y.clone()).collect(),
        ),
    ]
}

/// A trend as Fig 2.7 draws it.
fn against(t: &Trend, fit: Option<(f64, f64)>) -> charts::Against<'_> {
    charts::Against {
        n: &t.n,
        y: &t.y,
        fit,
    }
}
