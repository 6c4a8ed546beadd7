//! What every figure stage publishes: the SVG, its plotted data, and a
//! description the report lays out (thesis number, caption, data source,
//! provenance).

use std::collections::BTreeMap;

use anyhow::Result;
use serde::{Deserialize, Serialize};

use crate::stage::Ctx;
use crate::table::{self, Col};

/// The outputs of a figure stage.
pub const OUTPUTS: [&str; 3] = ["figure.svg", "figure.json", "data.parquet"];
/// The outputs of a table stage (a thesis table, rendered by the report).
pub const TABLE_OUTPUTS: [&str; 3] = ["table.json", "figure.json", "data.parquet"];

/// Where the numbers in a figure come from.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Source {
    /// Closed-form curves from equations of the thesis.
    Analytic { equations: String },
    /// Our numerical simulations of the thesis's models.
    Simulation { model: String },
    /// Logs of the virtual lab's digital twins (not the original recordings).
    VirtualLab { seed: u64 },
    /// Logs recorded on a real rig and imported.
    Recorded { description: String },
    /// Some trials from the virtual lab, some recorded and imported.
    Mixed { seed: u64, description: String },
    /// Values taken from the literature.
    Literature { citation: String },
    /// Our own inference (e.g. an ancestral-state reconstruction) on data
    /// taken from the literature: the method is ours, the data are cited.
    Reconstruction { method: String, data: String },
    /// A drawn schematic of a thesis diagram (no data).
    Schematic,
    /// A photo or diagram not regenerated here; says what the original shows.
    Placeholder { original: String },
}

/// Where trials came from, from their `source` and `twin_seed` metadata:
/// the virtual lab (with its seed) when every trial is a twin's, recorded
/// logs when none is, and both when they are mixed.
pub fn data_source(origin: &[String], seeds: &[String]) -> Source {
    let twin: Vec<usize> = (0..origin.len()).filter(|&i| origin[i] == "twin").collect();
    let seed = || {
        twin.first()
            .and_then(|&i| seeds.get(i))
            .and_then(|s| s.parse().ok())
            .unwrap_or(0)
    };
    if !origin.is_empty() && twin.len() == origin.len() {
        Source::VirtualLab { seed: seed() }
    } else if twin.is_empty() {
        Source::Recorded {
            description: "imported lab logs".into(),
        }
    } else {
        Source::Mixed {
            seed: seed(),
            description: format!(
                "{} virtual-lab and {} imported trials",
                twin.len(),
                origin.len() - twin.len()
            ),
        }
    }
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Provenance {
    pub stage: String,
    pub key: String,
    pub params_digest: String,
    pub inputs: BTreeMap<String, String>,
}

/// A figure or table as the report sees it.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct FigureMeta {
    /// "figure" or "table".
    pub kind: String,
    /// The thesis's label, e.g. "Figure 1.9b".
    pub number: String,
    /// Chapter or appendix it belongs to ("1".."4", "A".."D").
    pub chapter: String,
    pub title: String,
    /// Our own words; Typst markup. Empty when a caption template writes it.
    pub caption: String,
    /// What the figure's caption template (`reports/captions/`, keyed by
    /// the thesis number) is fed: the stage's numbers and verdicts, so the
    /// caption can say only what this run computed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vars: Option<serde_json::Value>,
    pub source: Source,
    pub provenance: Provenance,
}

/// A figure's caption: our words as Typst markup, or the values its
/// template in `reports/captions/` is fed (numbers are formatted there).
#[derive(Debug, Clone)]
pub enum Caption {
    Text(String),
    Template(serde_json::Value),
}

impl From<&str> for Caption {
    fn from(text: &str) -> Self {
        Caption::Text(text.into())
    }
}

impl From<&String> for Caption {
    fn from(text: &String) -> Self {
        Caption::Text(text.clone())
    }
}

impl From<String> for Caption {
    fn from(text: String) -> Self {
        Caption::Text(text)
    }
}

impl Caption {
    /// The values a caption template reads, as a JSON object.
    pub fn template(vars: serde_json::Value) -> Self {
        Caption::Template(vars)
    }
}

/// A rendered table: column headings and rows of cell text (Typst markup).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TableBody {
    pub header: Vec<String>,
    pub rows: Vec<Vec<String>>,
}

/// Writes a figure stage's three outputs.
pub fn publish(
    ctx: &Ctx,
    number: &str,
    title: &str,
    caption: impl Into<Caption>,
    source: Source,
    svg: &str,
    data: Vec<Col>,
) -> Result<()> {
    let meta = describe(ctx, "figure", number, title, caption.into(), source);
    std::fs::write(ctx.output("figure.svg")?, svg)?;
    std::fs::write(
        ctx.output("figure.json")?,
        serde_json::to_string_pretty(&meta)?,
    )?;
    table::write(&ctx.output("data.parquet")?, data)
}

/// Writes a table stage's three outputs.
pub fn publish_table(
    ctx: &Ctx,
    number: &str,
    title: &str,
    caption: impl Into<Caption>,
    source: Source,
    body: &TableBody,
    data: Vec<Col>,
) -> Result<()> {
    let meta = describe(ctx, "table", number, title, caption.into(), source);
    std::fs::write(
        ctx.output("table.json")?,
        serde_json::to_string_pretty(body)?,
    )?;
    std::fs::write(
        ctx.output("figure.json")?,
        serde_json::to_string_pretty(&meta)?,
    )?;
    table::write(&ctx.output("data.parquet")?, data)
}

fn describe(
    ctx: &Ctx,
    kind: &str,
    number: &str,
    title: &str,
    caption: Caption,
    source: Source,
) -> FigureMeta {
    let (caption, vars) = match caption {
        Caption::Text(text) => (text, None),
        Caption::Template(vars) => (String::new(), Some(vars)),
    };
    let chapter = number
        .trim_start_matches("Figure ")
        .trim_start_matches("Table ")
        .split('.')
        .next()
        .unwrap_or("")
        .to_string();
    // Supplementary tables (S…) belong with Appendix D.
    let chapter = if chapter.starts_with('S') {
        "D".to_string()
    } else {
        chapter
    };
    FigureMeta {
        kind: kind.into(),
        number: number.into(),
        chapter,
        title: title.into(),
        caption,
        vars,
        source,
        provenance: Provenance {
            stage: ctx.stage.clone(),
            key: ctx.key.clone(),
            params_digest: ctx.params_digest().into(),
            inputs: ctx.input_digests(),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trials_name_their_source() {
        let s = |v: &[&str]| v.iter().map(|x| x.to_string()).collect::<Vec<_>>();
        assert_eq!(
            data_source(&s(&["twin", "twin"]), &s(&["7", "7"])),
            Source::VirtualLab { seed: 7 }
        );
        assert_eq!(
            data_source(&s(&["import", "twin"]), &s(&["", "7"])),
            Source::Mixed {
                seed: 7,
                description: "1 virtual-lab and 1 imported trials".into()
            }
        );
        assert!(matches!(
            data_source(&s(&["import"]), &s(&[""])),
            Source::Recorded { .. }
        ));
        assert!(matches!(data_source(&[], &[]), Source::Recorded { .. }));
    }
}
