//! `springwing asr`: ancestral-state reconstruction on any Newick tree and
//! tip-state table (Mk models ER, SYM, ARD), as text, JSON or annotated
//! NEXUS.
use std::process::ExitCode;

use anyhow::Result;

use super::{AsrModel, AsrRootPrior};

pub fn asr(
    tree: &std::path::Path,
    states: &std::path::Path,
    model: AsrModel,
    fix: &[String],
    root_prior: AsrRootPrior,
    json: bool,
    nexus: bool,
) -> Result<ExitCode> {
    use anyhow::Context;
    use springwing_phylogenetics::mk::{ModelKind, RootPrior};
    use springwing_phylogenetics::run::{AsrOptions, format_asr, parse_fix, run_asr};
    let tree_text =
        std::fs::read_to_string(tree).with_context(|| format!("reading {}", tree.display()))?;
    let states_text =
        std::fs::read_to_string(states).with_context(|| format!("reading {}", states.display()))?;
    let mut opts = AsrOptions::new(match model {
        AsrModel::ER => ModelKind::ER,
        AsrModel::SYM => ModelKind::SYM,
        AsrModel::ARD => ModelKind::ARD,
    });
    opts.root_prior = match root_prior {
        AsrRootPrior::Equal => RootPrior::Equal,
        AsrRootPrior::Fitzjohn => RootPrior::FitzJohn,
    };
    for f in fix {
        opts.fixed.push(parse_fix(f)?);
    }
    let result = run_asr(&tree_text, &states_text, &opts)
        .with_context(|| format!("{} with {}", tree.display(), states.display()))?;
    if json {
        println!("{}", serde_json::to_string_pretty(&result)?);
    } else if nexus {
        use springwing_phylogenetics::states::{code_tips, read_tip_states};
        let tree = springwing_phylogenetics::tree::parse_newick(&tree_text)?;
        let data = code_tips(&tree, &read_tip_states(&states_text)?, None)?;
        let text = springwing_phylogenetics::nexus::annotated_nexus(&tree, &result, &data);
        print!("{text}");
    } else {
        print!("{}", format_asr(&result));
    }
    Ok(ExitCode::SUCCESS)
}
