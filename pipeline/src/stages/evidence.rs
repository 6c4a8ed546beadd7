//! What a run proves beyond its figures: the estimates an analysis makes of
//! what a twin knows (`truth_estimates.json`, compared with the truth by the
//! `recovery` stage) and the thesis's qualitative findings tested on this
//! run's data (`findings.json`, gathered by the `findings` stage).
//!
//! A stage that writes either declares it among its outputs
//! ([`ESTIMATES`], [`FINDINGS`]); the gathering stages find them there.

use anyhow::Result;
use serde::{Deserialize, Serialize};

use crate::stage::Ctx;

pub const ESTIMATES: &str = "truth_estimates.json";
pub const FINDINGS: &str = "findings.json";

/// Where the trials a compute stage analysed came from (`source` and
/// `twin_seed` of each), written as [`ORIGINS`]; its figure stages name
/// their data source from it (`figure::data_source`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Origins {
    pub source: Vec<String>,
    pub twin_seed: Vec<String>,
}

pub const ORIGINS: &str = "origins.json";

/// Writes a stage's [`Origins`] (declared output [`ORIGINS`]).
pub fn write_origins(ctx: &Ctx, origins: &Origins) -> Result<()> {
    std::fs::write(ctx.output(ORIGINS)?, serde_json::to_string_pretty(origins)?)?;
    Ok(())
}

/// One estimate of a quantity a twin knows the truth of.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Estimate {
    pub experiment: String,
    /// Named as the twin names its truth (`natural_frequency_hz`, ...).
    pub quantity: String,
    /// The trial, or the configuration, it is about.
    pub trial: String,
    pub estimate: f64,
    /// 95 % interval, when the analysis gives one.
    pub ci_low: Option<f64>,
    pub ci_high: Option<f64>,
}

impl Estimate {
    pub fn new(experiment: &str, quantity: &str, trial: impl Into<String>, estimate: f64) -> Self {
        Estimate {
            experiment: experiment.into(),
            quantity: quantity.into(),
            trial: trial.into(),
            estimate,
            ci_low: None,
            ci_high: None,
        }
    }
    /// With a 95 % interval.
    pub fn interval(mut self, low: f64, high: f64) -> Self {
        self.ci_low = Some(low);
        self.ci_high = Some(high);
        self
    }
}

/// A qualitative finding of the thesis, tested on this run's data.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Finding {
    /// The thesis's label, e.g. "Figure 1.7".
    pub figure: String,
    /// As the thesis states it (not loosened to pass).
    pub finding: String,
    /// The section that states it.
    #[serde(rename = "where")]
    pub place: String,
    pub holds: bool,
    /// The numbers the test looked at.
    pub detail: String,
    /// Why this run cannot test the finding: its input is a stand-in for
    /// data the thesis used and that are not available (the substitute's
    /// result stays in `detail`). Such a finding is counted apart, never as
    /// holding or failing.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub untestable: Option<String>,
    /// The thesis's own model or fit (named, with what it gives) that fails
    /// the finding too: the thesis contradicts itself, so no faithful twin
    /// can show it. Counted apart among the findings that fail.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contradicted_by: Option<String>,
}

impl Finding {
    pub fn new(figure: &str, finding: &str, place: &str, holds: bool, detail: String) -> Self {
        Finding {
            figure: figure.into(),
            finding: finding.into(),
            place: place.into(),
            holds,
            detail,
            untestable: None,
            contradicted_by: None,
        }
    }

    /// Failed on the thesis's own model or fit `by` too (when there is one).
    pub fn contradicted_by(mut self, by: Option<String>) -> Self {
        self.contradicted_by = by;
        self
    }

    /// Not testable on this run's inputs, for `reason` (when there is one).
    pub fn untestable(mut self, reason: Option<String>) -> Self {
        self.untestable = reason;
        self
    }

    /// Tested, and holds.
    pub fn passes(&self) -> bool {
        self.untestable.is_none() && self.holds
    }

    /// Tested, fails, and the thesis's own model or fit fails it too.
    pub fn self_contradicted(&self) -> bool {
        self.untestable.is_none() && !self.holds && self.contradicted_by.is_some()
    }
}

/// Writes a stage's estimates (declared output [`ESTIMATES`]).
pub fn write_estimates(ctx: &Ctx, estimates: &[Estimate]) -> Result<()> {
    ctx.metric("estimates", estimates.len())?;
    std::fs::write(
        ctx.output(ESTIMATES)?,
        serde_json::to_string_pretty(estimates)?,
    )?;
    Ok(())
}

/// Writes a stage's tested findings (declared output [`FINDINGS`]); each is
/// also a metric, so `diff` shows a finding that changes.
pub fn write_findings(ctx: &Ctx, findings: &[Finding]) -> Result<()> {
    for f in findings {
        ctx.metric(&format!("finding {}: {}", f.figure, f.finding), f.holds)?;
    }
    std::fs::write(
        ctx.output(FINDINGS)?,
        serde_json::to_string_pretty(findings)?,
    )?;
    Ok(())
}

/// Writes a figure's tested findings (`(finding, (holds, detail))`, stated
/// in `place`) and returns the caption's sentence on them.
pub fn publish_findings(
    ctx: &Ctx,
    figure: &str,
    place: &str,
    tests: &[(&str, (bool, String))],
) -> Result<String> {
    let rows: Vec<Finding> = tests
        .iter()
        .map(|(f, (holds, detail))| Finding::new(figure, f, place, *holds, detail.clone()))
        .collect();
    write_findings(ctx, &rows)?;
    Ok(tests
        .iter()
        .map(|(f, (holds, detail))| {
            let shows = if *holds {
                "This run shows"
            } else {
                "This run does not show"
            };
            format!("{shows} the thesis's finding \"{f}\" ({detail}).")
        })
        .collect::<Vec<_>>()
        .join(" "))
}

/// Reads every `kind` file (estimates or findings) among a stage's inputs.
pub fn gather<T: serde::de::DeserializeOwned>(ctx: &Ctx, kind: &str) -> Result<Vec<T>> {
    let suffix = format!(":{kind}");
    let mut out = Vec::new();
    for id in ctx.input_digests().keys().filter(|k| k.ends_with(&suffix)) {
        let stage = id.trim_end_matches(&suffix);
        let path = ctx.input(stage, kind)?;
        let rows: Vec<T> = serde_json::from_slice(&std::fs::read(path)?)
            .map_err(|e| anyhow::anyhow!("{} of stage `{stage}`: {e}", kind))?;
        out.extend(rows);
    }
    Ok(out)
}
