//! Appendix C and Fig 4.2d: the Eq C.1 sum-of-exponentials fits to Molloy et
//! al.'s (1987) stretch-hold tension curves, and r3 against wingbeat
//! frequency. The thesis's digitised curves are not distributed; whoever has
//! digitised curves puts one CSV per insect (columns: time in s, tension)
//! in `data/literature/molloy1987/` and lists it in `curves.toml` there.
//! Without curves the figures say what is missing.

use std::path::Path;

use anyhow::{Context, Result, anyhow};
use serde::{Deserialize, Serialize};
use serde_json::json;
use springwing_figures::app_c as charts;
use springwing_figures::schematic::placeholder_svg;
use springwing_metrics::molloy::{self, InsectFit, Param};
use springwing_metrics::muscle::SumExpOptions;

use super::figure::{self, Caption, Source};
use crate::rules::{Rule, between};
use crate::stage::{Ctx, NoParams, Params, Stage};
use crate::table::Col;

pub const DIR: &str = "data/literature/molloy1987";
const CITATION: &str = "Molloy, Kyrtatas, Sparrow & White (1987), Kinetics of flight muscles from insects with different wingbeat frequencies, Nature 328, 449–451 [thesis ref. 73]";

/// `curves.toml`: the digitised curves present.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct Catalogue {
    #[serde(default)]
    curve: Vec<CurveEntry>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct CurveEntry {
    /// e.g. "giant waterbug".
    name: String,
    /// CSV file in the same directory.
    file: String,
    /// Fit the phase-2 term (the thesis sets K2 = 0 for the waterbug).
    #[serde(default = "yes")]
    phase2: bool,
    /// Wingbeat frequency (Hz), for Fig 4.2d.
    wingbeat_hz: Option<f64>,
    /// Where the digitised trace comes from (figure and panel).
    source: String,
}

fn yes() -> bool {
    true
}

/// Bounds of §C.1.2.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MolloyFits {
    /// Upper bound of κ = r4/r3.
    pub kappa_max: f64,
    /// Bound the offset c below the last data point.
    pub c_below_last: bool,
}

impl Default for MolloyFits {
    fn default() -> Self {
        Self {
            kappa_max: 0.5,
            c_below_last: true,
        }
    }
}

impl Params for MolloyFits {
    fn check(&self) -> Rule {
        between("kappa_max", self.kappa_max, 0.0, 1.0)
    }
}

pub fn fig_c1() -> Stage {
    Stage::new("fig_c1", file!(), run_c1)
        .path(DIR, &[".csv", ".toml"])
        .outputs(&figure::OUTPUTS)
}

pub fn fig_c2() -> Stage {
    Stage::new("fig_c2", file!(), run_c2)
        .section("molloy_fits")
        .path(DIR, &[".csv", ".toml"])
        .outputs(&["figure.svg", "figure.json", "data.parquet", "fits.json"])
}

pub fn fig_c3() -> Stage {
    Stage::new("fig_c3", file!(), run_c3)
        .section("molloy_fits")
        .input("fig_c2", "fits.json")
        .outputs(&figure::OUTPUTS)
}

pub fn fig4_2d() -> Stage {
    Stage::new("fig4_2d", file!(), run_4_2d)
        .section("molloy_fits")
        .input("fig_c2", "fits.json")
        .input("moth_fits", "metrics.json")
        .input("moth_trials", "trials.parquet")
        .outputs(&figure::OUTPUTS)
}

/// `(t, tension)` of one listed curve.
fn read_curve(path: &Path) -> Result<(Vec<f64>, Vec<f64>)> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    molloy::parse_curve(&text).map_err(|e| anyhow!("{} {e}", path.display()))
}

fn catalogue(ctx: &Ctx) -> Result<(std::path::PathBuf, Catalogue)> {
    let dir = ctx.path(DIR)?.to_path_buf();
    let file = dir.join("curves.toml");
    let text =
        std::fs::read_to_string(&file).with_context(|| format!("reading {}", file.display()))?;
    let cat = toml::from_str(&text).with_context(|| format!("parsing {}", file.display()))?;
    Ok((dir, cat))
}

/// Fig C.1: the digitised traces listed, and which of the thesis's four
/// insects have none.
fn run_c1(ctx: &Ctx, _: &NoParams) -> Result<()> {
    let (dir, cat) = catalogue(ctx)?;
    let curves = cat
        .curve
        .iter()
        .map(|c| Ok((c.name.as_str(), read_curve(&dir.join(&c.file))?)))
        .collect::<Result<Vec<_>>>()?;
    let names: Vec<&str> = curves.iter().map(|c| c.0).collect();
    let missing = molloy::missing_insects(&names);
    let drawn: Vec<(&str, &[f64], &[f64])> = curves
        .iter()
        .map(|(n, (t, y))| (*n, t.as_slice(), y.as_slice()))
        .collect();
    let (svg, source) = if drawn.is_empty() {
        let what = "stretch-hold tension against time for the giant waterbug, cranefly, hoverfly and fruitfly, digitised from Molloy et al. (1987)";
        let original = "the four digitised Molloy et al. (1987) traces".into();
        (
            placeholder_svg("Figure C.1", what, molloy::MISSING),
            Source::Placeholder { original },
        )
    } else {
        let citation = CITATION.into();
        (
            charts::digitised_traces(&drawn).map_err(|e| anyhow!(e))?,
            Source::Literature { citation },
        )
    };
    let sources: Vec<&str> = cat.curve.iter().map(|c| c.source.as_str()).collect();
    figure::publish(
        ctx,
        "Figure C.1",
        "Digitised stretch-hold traces from Molloy et al. (1987)",
        Caption::template(json!({ "drawn": names, "sources": sources, "missing": missing })),
        source,
        &svg,
        vec![
            Col::str(
                "insect",
                curves
                    .iter()
                    .flat_map(|(n, (t, _))| vec![n.to_string(); t.len()])
                    .collect(),
            ),
            Col::f64("t_s", curves.iter().flat_map(|c| c.1.0.clone()).collect()),
            Col::f64(
                "tension",
                curves.iter().flat_map(|c| c.1.1.clone()).collect(),
            ),
        ],
    )
}

fn run_c2(ctx: &Ctx, p: &MolloyFits) -> Result<()> {
    let (dir, cat) = catalogue(ctx)?;
    let mut curves = Vec::new();
    for c in &cat.curve {
        let (t, y) = read_curve(&dir.join(&c.file))?;
        let opts = SumExpOptions {
            phase2: c.phase2,
            kappa_max: p.kappa_max,
            c_below_last: p.c_below_last,
        };
        let fitted = molloy::fit_curve(t, y, &opts)
            .with_context(|| format!("Eq C.1 fit of {} ({})", c.name, c.file))?;
        ctx.metric(&format!("r_squared {}", c.name), fitted.fit.r_squared)?;
        ctx.metric(&format!("r3 {}", c.name), fitted.fit.values()[3])?;
        curves.push((c, fitted));
    }
    let fits: Vec<InsectFit> = curves
        .iter()
        .map(|(c, f)| InsectFit::from_fit(&c.name, c.wingbeat_hz, &f.fit))
        .collect();
    std::fs::write(ctx.output("fits.json")?, serde_json::to_vec_pretty(&fits)?)?;
    let drawn: Vec<charts::Curve> = curves
        .iter()
        .map(|(c, f)| charts::Curve {
            name: &c.name,
            t: &f.t,
            tension: &f.tension,
            model: &f.model,
        })
        .collect();
    let (svg, source) = if curves.is_empty() {
        let what = "digitised stretch-hold tension traces of four insects with their Eq C.1 fits";
        let original = "Molloy et al. (1987) traces with Eq C.1 fits".into();
        (
            placeholder_svg("Figure C.2", what, molloy::MISSING),
            Source::Placeholder { original },
        )
    } else {
        let svg = charts::stretch_hold_fits(&drawn).map_err(|e| anyhow!(e))?;
        (
            svg,
            Source::Literature {
                citation: CITATION.into(),
            },
        )
    };
    let each = |f: fn(&molloy::FittedCurve) -> &Vec<f64>| {
        curves
            .iter()
            .flat_map(|c| f(&c.1).clone())
            .collect::<Vec<f64>>()
    };
    let notes: Vec<_> = fits
        .iter()
        .map(|f| json!({ "name": f.name, "r_squared": f.r_squared, "rmse": f.rmse }))
        .collect();
    figure::publish(
        ctx,
        "Figure C.2",
        "Stretch-hold curves from Molloy et al. and their Eq. C.1 fits",
        Caption::template(
            json!({ "kappa_max": p.kappa_max, "fits": notes, "missing": molloy::MISSING }),
        ),
        source,
        &svg,
        vec![
            Col::str(
                "insect",
                curves
                    .iter()
                    .flat_map(|(c, f)| vec![c.name.clone(); f.t.len()])
                    .collect(),
            ),
            Col::f64("t_s", each(|f| &f.t)),
            Col::f64("tension", each(|f| &f.tension)),
            Col::f64("fit", each(|f| &f.model)),
        ],
    )
}

fn read_fits(ctx: &Ctx) -> Result<Vec<InsectFit>> {
    Ok(serde_json::from_slice(&std::fs::read(
        ctx.input("fig_c2", "fits.json")?,
    )?)?)
}

fn run_c3(ctx: &Ctx, _: &MolloyFits) -> Result<()> {
    let fits = read_fits(ctx)?;
    let caption =
        Caption::template(json!({ "drawn": !fits.is_empty(), "missing": molloy::MISSING }));
    let Some(first) = fits.first() else {
        return figure::publish(
            ctx,
            "Figure C.3",
            "Eq. C.1 fit parameters per insect",
            caption,
            Source::Placeholder {
                original: "K2, K3, K4, r2, r3, r4, c, λ and κ per insect with 95 % CIs".into(),
            },
            &placeholder_svg(
                "Figure C.3",
                "the Eq C.1 parameters of each insect with 95 % confidence intervals",
                molloy::MISSING,
            ),
            vec![
                Col::str("insect", vec![]),
                Col::str("parameter", vec![]),
                Col::f64("value", vec![]),
            ],
        );
    };
    // Per parameter, across the insects; the data table insect by insect within each.
    let k_all = 0..first.params.len();
    let across =
        |k: usize, f: fn(&Param) -> f64| fits.iter().map(|i| f(&i.params[k])).collect::<Vec<f64>>();
    let values: Vec<Vec<f64>> = k_all.clone().map(|k| across(k, Param::value)).collect();
    let widths: Vec<Vec<f64>> = k_all
        .clone()
        .map(|k| across(k, Param::half_width))
        .collect();
    let shown: Vec<charts::Parameter> = k_all
        .clone()
        .map(|k| charts::Parameter {
            name: &first.params[k].name,
            values: &values[k],
            half_widths: &widths[k],
        })
        .collect();
    let insects: Vec<&str> = fits.iter().map(|f| f.name.as_str()).collect();
    let svg = charts::fit_parameters(&insects, &shown).map_err(|e| anyhow!(e))?;
    let flat = |f: fn(&Param) -> f64| {
        k_all
            .clone()
            .flat_map(|k| across(k, f))
            .collect::<Vec<f64>>()
    };
    figure::publish(
        ctx,
        "Figure C.3",
        "Eq. C.1 fit parameters per insect",
        caption,
        Source::Literature {
            citation: CITATION.into(),
        },
        &svg,
        vec![
            Col::str(
                "insect",
                k_all
                    .clone()
                    .flat_map(|_| insects.iter().map(|s| s.to_string()))
                    .collect(),
            ),
            Col::str(
                "parameter",
                k_all
                    .clone()
                    .flat_map(|k| vec![first.params[k].name.clone(); fits.len()])
                    .collect(),
            ),
            Col::f64("value", flat(Param::value)),
            Col::f64("ci95_low", flat(|p| p.ci()[0])),
            Col::f64("ci95_high", flat(|p| p.ci()[1])),
        ],
    )
}

fn run_4_2d(ctx: &Ctx, _: &MolloyFits) -> Result<()> {
    let fits = read_fits(ctx)?;
    let m: serde_json::Value =
        serde_json::from_slice(&std::fs::read(ctx.input("moth_fits", "metrics.json")?)?)?;
    let (r3, sd) = (
        m["r3_mean"].as_f64().unwrap_or(f64::NAN),
        m["r3_sd"].as_f64().unwrap_or(f64::NAN),
    );
    let moth = ctx.input("moth_trials", "trials.parquet")?;
    let df = crate::table::read(moth)?;
    let source = figure::data_source(
        &crate::table::strs(&df, "source", moth)?,
        &crate::table::strs(&df, "twin_seed", moth)?,
    );
    let lit: Vec<&InsectFit> = fits.iter().filter(|f| f.wingbeat_hz.is_some()).collect();
    let points: Vec<(f64, f64)> = lit
        .iter()
        .map(|f| (f.wingbeat_hz.unwrap(), f.r3()))
        .collect();
    let svg = charts::r3_against_wingbeat((r3, sd), &points).map_err(|e| anyhow!(e))?;
    figure::publish(
        ctx,
        "Figure 4.2d",
        "Delayed stretch activation rate r3 against wingbeat frequency",
        Caption::template(
            json!({ "r3": r3, "sd": sd, "literature": !lit.is_empty(), "citation": CITATION }),
        ),
        source,
        &svg,
        vec![
            Col::str(
                "insect",
                std::iter::once("M. sexta".to_string())
                    .chain(lit.iter().map(|f| f.name.clone()))
                    .collect(),
            ),
            Col::f64(
                "wingbeat_hz",
                std::iter::once(charts::MANDUCA_WINGBEAT_HZ)
                    .chain(points.iter().map(|p| p.0))
                    .collect(),
            ),
            Col::f64(
                "r3_per_s",
                std::iter::once(r3)
                    .chain(points.iter().map(|p| p.1))
                    .collect(),
            ),
        ],
    )
}
