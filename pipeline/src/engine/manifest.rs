//! What a run leaves behind: the exported outputs, the manifest that says
//! where each came from, the JSON-lines run log and the closing summary.

use std::collections::BTreeMap;
use std::fs;
use std::io::Write;
use std::path::Path;
use std::sync::Mutex;

use anyhow::{Result, bail};

use super::{Outcome, Project, Status};
use crate::code_version;
use crate::store;

impl Project {
    /// Copies exported outputs to the output directory (atomically, only
    /// when changed), each checked against the digest recorded when it was
    /// published: damaged cached bytes are never published.
    pub(super) fn export(&self, outcomes: &[Outcome]) -> Result<()> {
        for o in outcomes {
            let stage = self.stage(&o.stage)?;
            for (output, dest) in &stage.exports {
                let recorded = o.outputs.get(output);
                let dest = self.out_dir().join(dest);
                if dest.is_file() && store::hash_file(&dest).ok().as_ref() == recorded {
                    continue;
                }
                let src = self.store.outputs_dir(&o.key).join(output);
                let bytes = fs::read(&src)?;
                let digest = blake3::hash(&bytes).to_hex().to_string();
                if Some(&digest) != recorded {
                    self.store.evict(&o.key)?;
                    bail!(
                        "the cached `{output}` of stage `{}` does not match its recorded digest; \
                         the entry was removed, run again to recompute it",
                        o.stage
                    );
                }
                store::write_atomic(&dest, &bytes)?;
            }
        }
        Ok(())
    }

    /// Provenance of everything in the run: `<out>/manifest.json`.
    pub(super) fn write_manifest(&self, outcomes: &[Outcome]) -> Result<()> {
        let stages: Vec<serde_json::Value> = outcomes
            .iter()
            .map(|o| {
                let metrics: serde_json::Value =
                    fs::read(self.store.outputs_dir(&o.key).join("metrics.json"))
                        .ok()
                        .and_then(|b| serde_json::from_slice(&b).ok())
                        .unwrap_or_default();
                serde_json::json!({
                    "stage": o.stage,
                    "key": o.key,
                    "code_version": o.parts.code,
                    "parameters": o.parts.params,
                    "seed": o.parts.seed,
                    "context": o.parts.context,
                    "inputs": o.parts.inputs,
                    "outputs": o.outputs,
                    "metrics": metrics,
                    "exports": self.stage(&o.stage).map(|s| s.exports.clone()).unwrap_or_default(),
                })
            })
            .collect();
        let manifest = serde_json::json!({
            "profile": self.profile,
            "seed": self.config.seed,
            "tools": code_version::tools(),
            "stages": stages,
        });
        store::write_atomic(
            &self.out_dir().join("manifest.json"),
            serde_json::to_string_pretty(&manifest)?.as_bytes(),
        )
    }
}

pub(super) fn print_summary(outcomes: &[Outcome], failed: &BTreeMap<String, String>) {
    let ran = outcomes.iter().filter(|o| o.status == Status::Ran).count();
    let total: f64 = outcomes.iter().map(|o| o.seconds).sum();
    println!("{:<30} {:>8} {:>10}", "stage", "status", "seconds");
    for o in outcomes {
        println!("{:<30} {:>8} {:>10.2}", o.stage, o.status, o.seconds);
    }
    for (n, e) in failed {
        println!("{n:<30} {:>8}   {e}", "failed");
    }
    println!(
        "{} stages: {ran} ran, {} cached, {} failed; {total:.2} s of stage time",
        outcomes.len() + failed.len(),
        outcomes.len() - ran,
        failed.len()
    );
}

/// The JSON-lines log of one run, under `.springwing/runs/`.
pub(super) struct RunLog {
    file: Mutex<fs::File>,
}

impl RunLog {
    pub(super) fn open(dir: &Path) -> Result<Self> {
        fs::create_dir_all(dir)?;
        let now = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH)?;
        let path = dir.join(format!("{}-{}.jsonl", now.as_secs(), std::process::id()));
        Ok(RunLog {
            file: Mutex::new(fs::File::create(path)?),
        })
    }
    pub(super) fn event(&self, value: &serde_json::Value) {
        let now = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0.0, |d| d.as_secs_f64());
        let mut v = value.clone();
        v["time"] = now.into();
        let _ = writeln!(self.file.lock().unwrap(), "{v}");
    }
}
