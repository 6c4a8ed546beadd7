//! The reproduction scorecard: each headline number of the thesis beside
//! ours, with the difference and whether it is within the reviewed tolerance.

use std::collections::BTreeMap;

use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};

use crate::stage::{Ctx, NoParams, Stage};

pub const HEADLINES: &str = "data/thesis/headline_numbers.toml";
pub const TOLERANCES: &str = "reports/tolerances.toml";

/// One reported number of the thesis (`data/thesis/headline_numbers.toml`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Headline {
    pub id: String,
    pub quantity: String,
    /// Where in the thesis, e.g. "Eq 1.24, Fig 1.8a".
    #[serde(rename = "where")]
    pub place: String,
    pub thesis: f64,
    #[serde(default)]
    pub uncertainty: Option<f64>,
    #[serde(default)]
    pub unit: String,
    /// `stage:metric` that holds our value.
    #[serde(default)]
    pub metric: Option<String>,
    /// Why this number cannot be reproduced here, when it cannot.
    #[serde(default)]
    pub not_reproducible: Option<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Headlines {
    number: Vec<Headline>,
}

/// `reports/tolerances.toml`: a default relative tolerance and per-number overrides.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Tolerances {
    pub default_rel: f64,
    #[serde(default)]
    pub number: BTreeMap<String, Tolerance>,
    /// Tolerances for `springwing diff --fail-on` (read there).
    #[serde(default)]
    pub diff: Option<toml::Table>,
}

#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Tolerance {
    #[serde(default)]
    pub abs: Option<f64>,
    #[serde(default)]
    pub rel: Option<f64>,
}

impl Tolerances {
    /// Largest difference that still counts as a match.
    pub fn allowed(&self, id: &str, thesis: f64) -> f64 {
        let t = self.number.get(id);
        let abs = t.and_then(|t| t.abs).unwrap_or(0.0);
        let rel = t
            .and_then(|t| t.rel)
            .unwrap_or(if t.and_then(|t| t.abs).is_some() {
                0.0
            } else {
                self.default_rel
            });
        abs.max(rel * thesis.abs())
    }
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Row {
    pub id: String,
    pub quantity: String,
    #[serde(rename = "where")]
    pub place: String,
    pub thesis: f64,
    pub uncertainty: Option<f64>,
    pub unit: String,
    pub ours: Option<f64>,
    pub difference: Option<f64>,
    pub tolerance: Option<f64>,
    /// `matches`, `differs`, `not reproducible here` or `not computed yet`.
    pub status: String,
    pub note: String,
}

/// Scores every headline against the metrics of the run.
pub fn score(
    headlines: &[Headline],
    tolerances: &Tolerances,
    metrics: &BTreeMap<String, serde_json::Value>,
) -> Vec<Row> {
    headlines
        .iter()
        .map(|h| {
            let mut row = Row {
                id: h.id.clone(),
                quantity: h.quantity.clone(),
                place: h.place.clone(),
                thesis: h.thesis,
                uncertainty: h.uncertainty,
                unit: h.unit.clone(),
                ours: None,
                difference: None,
                tolerance: None,
                status: String::new(),
                note: String::new(),
            };
            if let Some(why) = &h.not_reproducible {
                row.status = "not reproducible here".into();
                row.note = why.clone();
                return row;
            }
            let value = h
                .metric
                .as_ref()
                .and_then(|m| metrics.get(m))
                .and_then(|v| v.as_f64());
            match value {
                None => {
                    row.status = "not computed yet".into();
                    row.note = h
                        .metric
                        .as_ref()
                        .map_or("no stage computes it".into(), |m| {
                            format!("metric {m} is not produced by this run")
                        });
                }
                Some(v) => {
                    let allowed = tolerances.allowed(&h.id, h.thesis);
                    row.ours = Some(v);
                    row.difference = Some(v - h.thesis);
                    row.tolerance = Some(allowed);
                    row.status = if (v - h.thesis).abs() <= allowed {
                        "matches"
                    } else {
                        "differs"
                    }
                    .into();
                }
            }
            row
        })
        .collect()
}

pub fn scorecard(stages: &[Stage]) -> Stage {
    let mut stage = Stage::new("scorecard", file!(), run_scorecard)
        .path(HEADLINES, &[])
        .path(TOLERANCES, &[])
        .outputs(&["scorecard.json", "scorecard.csv"])
        .export("scorecard.csv", "scorecard.csv");
    for s in stages {
        stage = stage.input(&s.name, "metrics.json");
    }
    stage
}

fn run_scorecard(ctx: &Ctx, _: &NoParams) -> Result<()> {
    let headlines: Headlines = toml::from_str(&std::fs::read_to_string(ctx.path(HEADLINES)?)?)
        .with_context(|| format!("reading {HEADLINES}"))?;
    let tolerances: Tolerances = toml::from_str(&std::fs::read_to_string(ctx.path(TOLERANCES)?)?)
        .with_context(|| format!("reading {TOLERANCES}"))?;
    for id in tolerances.number.keys() {
        if !headlines.number.iter().any(|h| &h.id == id) {
            bail!(
                "{TOLERANCES} sets a tolerance for `{id}`, which is not a headline number in {HEADLINES}"
            );
        }
    }
    let mut metrics = BTreeMap::new();
    for id in ctx
        .input_digests()
        .keys()
        .filter(|k| k.ends_with(":metrics.json"))
    {
        let stage = id.trim_end_matches(":metrics.json");
        let m: BTreeMap<String, serde_json::Value> =
            serde_json::from_slice(&std::fs::read(ctx.input(stage, "metrics.json")?)?)?;
        for (k, v) in m {
            metrics.insert(format!("{stage}:{k}"), v);
        }
    }
    let rows = score(&headlines.number, &tolerances, &metrics);
    for status in [
        "matches",
        "differs",
        "not reproducible here",
        "not computed yet",
    ] {
        ctx.metric(
            &format!("count {status}"),
            rows.iter().filter(|r| r.status == status).count(),
        )?;
    }
    std::fs::write(
        ctx.output("scorecard.json")?,
        serde_json::to_string_pretty(&rows)?,
    )?;
    let mut csv = String::from(
        "id,quantity,where,thesis,uncertainty,unit,ours,difference,tolerance,status,note\n",
    );
    let num = |v: Option<f64>| v.map_or(String::new(), |v| format!("{v}"));
    for r in &rows {
        let fields = [
            r.id.clone(),
            r.quantity.clone(),
            r.place.clone(),
            format!("{}", r.thesis),
            num(r.uncertainty),
            r.unit.clone(),
            num(r.ours),
            num(r.difference),
            num(r.tolerance),
            r.status.clone(),
            r.note.clone(),
        ];
        let quoted: Vec<String> = fields
            .iter()
            .map(|f| format!("\"{}\"", f.replace('"', "\"\"")))
            .collect();
        csv.push_str(&quoted.join(","));
        csv.push('\n');
    }
    std::fs::write(ctx.output("scorecard.csv")?, csv)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn h(id: &str, thesis: f64, metric: Option<&str>) -> Headline {
        Headline {
            id: id.into(),
            quantity: id.into(),
            place: "x".into(),
            thesis,
            uncertainty: None,
            unit: String::new(),
            metric: metric.map(String::from),
            not_reproducible: None,
        }
    }

    #[test]
    fn scores_match_differ_missing_and_unreproducible() {
        let tol: Tolerances =
            toml::from_str("default_rel = 0.1\n[number.b]\nabs = 0.001\n").unwrap();
        let mut metrics = BTreeMap::new();
        metrics.insert("s:a".to_string(), serde_json::json!(1.05));
        metrics.insert("s:b".to_string(), serde_json::json!(1.05));
        let mut d = h("d", 3.0, None);
        d.not_reproducible = Some("needs the species-level tree".into());
        let rows = score(
            &[
                h("a", 1.0, Some("s:a")),
                h("b", 1.0, Some("s:b")),
                h("c", 1.0, Some("s:c")),
                d,
            ],
            &tol,
            &metrics,
        );
        let status: Vec<&str> = rows.iter().map(|r| r.status.as_str()).collect();
        assert_eq!(
            status,
            [
                "matches",
                "differs",
                "not computed yet",
                "not reproducible here"
            ]
        );
        assert!((rows[0].difference.unwrap() - 0.05).abs() < 1e-12);
        assert_eq!(rows[1].tolerance, Some(0.001));
        assert_eq!(rows[3].note, "needs the species-level tree");
    }
}
