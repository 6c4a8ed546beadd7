//! Raw data: the virtual lab writes every experiment's logs; ingest reads
//! them (or a lab's own imported logs), checks each file, and lists the
//! trials and the exclusions.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};
use springwing_ingest::{Exclusion, list_logs, read_logs};
use springwing_lab::{Profile, load_all, plan, run_protocol};

use crate::stage::{Ctx, Stage};
use crate::table::{self, Col};

pub const PROTOCOLS: &str = "data/protocols";

/// Which protocol variant the twins run.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Lab {
    /// `full` (the thesis's protocols) or `quick` (small subsets for tests).
    pub protocols: String,
}

impl Default for Lab {
    fn default() -> Self {
        Self {
            protocols: "full".into(),
        }
    }
}

pub fn lab() -> Stage {
    Stage::new("lab", file!(), run_lab)
        .path(PROTOCOLS, &[".toml"])
        .seeded()
        .outputs(&["logs/"])
}

fn run_lab(ctx: &Ctx, p: &Lab) -> Result<()> {
    let profile: Profile = p
        .protocols
        .parse()
        .map_err(|e| anyhow::anyhow!("[stages.lab] protocols: {e}"))?;
    let protocols = load_all(ctx.path(PROTOCOLS)?, profile)?;
    let total: usize = protocols
        .iter()
        .map(|p| plan(p).map_or(0, |t| t.len()))
        .sum();
    let bar = ctx.progress(total as u64, "virtual-lab trials");
    let out = ctx.output("logs/")?;
    let seed = ctx.seed()?;
    let (mut files, mut bytes) = (0usize, 0u64);
    for proto in &protocols {
        let written = run_protocol(proto, seed, &out, &|_: &springwing_lab::Progress| {
            bar.inc(1)
        })?;
        files += written.len();
        bytes += written.iter().map(|w| w.bytes).sum::<u64>();
        ctx.metric(&format!("trials {}", proto.experiment.id), written.len())?;
    }
    bar.finish_and_clear();
    ctx.metric("trials", files)?;
    ctx.metric("bytes", bytes)?;
    Ok(())
}

/// Where ingest reads logs from: the virtual lab's output, or a directory of
/// real (imported) logs given as `raw_data` in pipeline.toml.
pub fn ingest(raw_data: Option<&Path>) -> Stage {
    let stage = Stage::new("ingest", file!(), run_ingest).outputs(&[
        "logs/",
        "trials.parquet",
        "exclusions.parquet",
    ]);
    match raw_data {
        Some(dir) => stage
            .path(&dir.to_string_lossy(), &[".mcap"])
            .context("raw_data", dir.to_string_lossy()),
        None => stage
            .input("lab", "logs/")
            .context("raw_data", "virtual lab"),
    }
}

#[derive(Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ingest {}

fn run_ingest(ctx: &Ctx, _: &Ingest) -> Result<()> {
    let source = ctx.context("raw_data")?;
    let dir: PathBuf = if source == "virtual lab" {
        ctx.input("lab", "logs/")?.to_path_buf()
    } else {
        ctx.path(source)?.to_path_buf()
    };
    let files = list_logs(&dir).with_context(|| format!("listing logs in {}", dir.display()))?;
    let bar = ctx.progress(files.len() as u64, "logs read");
    let out = ctx.output("logs/")?;
    let mut index = TrialIndex::default();
    let mut excluded: Vec<Exclusion> = Vec::new();
    // Read in batches so memory stays bounded by one batch of trials.
    for batch in files.chunks(64) {
        for (file, result) in batch.iter().zip(read_logs(batch)) {
            bar.inc(1);
            let rel = file.strip_prefix(&dir).unwrap_or(file).to_path_buf();
            match result {
                Ok(trial) => {
                    let dest = out.join(&rel);
                    std::fs::create_dir_all(dest.parent().unwrap())?;
                    // A hard link shares the bytes; a copy where links cannot cross devices.
                    if std::fs::hard_link(file, &dest).is_err() {
                        std::fs::copy(file, &dest)?;
                    }
                    index.push(&rel, &trial);
                }
                Err(e) => excluded.push(Exclusion::from(&e)),
            }
        }
    }
    bar.finish_and_clear();
    ctx.metric("trials", index.file.len())?;
    ctx.metric("excluded", excluded.len())?;
    ctx.metric("samples", index.samples.iter().sum::<i64>())?;
    table::write(&ctx.output("trials.parquet")?, index.columns())?;
    table::write(
        &ctx.output("exclusions.parquet")?,
        vec![
            Col::str(
                "file",
                excluded
                    .iter()
                    .map(|e| {
                        e.file
                            .strip_prefix(&dir)
                            .unwrap_or(&e.file)
                            .display()
                            .to_string()
                    })
                    .collect(),
            ),
            Col::str(
                "trial",
                excluded
                    .iter()
                    .map(|e| e.trial.clone().unwrap_or_default())
                    .collect(),
            ),
            Col::str("kind", excluded.iter().map(|e| e.kind.clone()).collect()),
            Col::str(
                "field",
                excluded
                    .iter()
                    .map(|e| e.field.clone().unwrap_or_default())
                    .collect(),
            ),
            Col::str(
                "message",
                excluded.iter().map(|e| e.message.clone()).collect(),
            ),
        ],
    )?;
    Ok(())
}

/// One row per readable trial: where it is, what it is, and its metadata.
#[derive(Default)]
struct TrialIndex {
    file: Vec<String>,
    experiment: Vec<String>,
    trial: Vec<String>,
    rig: Vec<String>,
    source: Vec<String>,
    samples: Vec<i64>,
    metadata: Vec<String>,
}

impl TrialIndex {
    fn push(&mut self, rel: &Path, t: &springwing_ingest::Trial) {
        self.file.push(rel.to_string_lossy().replace('\\', "/"));
        self.experiment.push(t.experiment.clone());
        self.trial.push(t.trial_id.clone());
        self.rig.push(t.rig.clone());
        self.source.push(t.source.clone());
        self.samples.push(t.n_samples() as i64);
        self.metadata
            .push(serde_json::to_string(&t.metadata).unwrap_or_default());
    }
    fn columns(self) -> Vec<Col> {
        vec![
            Col::str("file", self.file),
            Col::str("experiment", self.experiment),
            Col::str("trial_id", self.trial),
            Col::str("rig", self.rig),
            Col::str("source", self.source),
            Col::i64("samples", self.samples),
            Col::str("metadata", self.metadata),
        ]
    }
}
