//! The virtual lab: its twins run every experiment's protocol and write the
//! raw logs a real rig would write.

use anyhow::Result;
use serde::{Deserialize, Serialize};
use springwing_lab::{Profile, load_all, plan, run_protocol};

use crate::stage::{Ctx, Stage};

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
