//! The reconstruction as annotated NEXUS, the form FigTree, treeio/ggtree
//! and ape's `read.nexus` open: each internal node carries its marginal
//! posterior per state and its joint (Pupko) state in a `[&…]` comment, each
//! tip its coded state.

use crate::run::AsrResult;
use crate::states::CharacterData;
use crate::tree::{Tree, quote_label};

/// A state label as an annotation key (`p_<state>`): letters, digits and `_`.
fn key(state: &str) -> String {
    let k: String = state
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    format!("p_{k}")
}

/// A tip's coded state: its label, `a|b` when ambiguous, `?` when unknown.
fn coded(states: &[String], liks: &[f64]) -> String {
    let possible: Vec<&str> = states
        .iter()
        .zip(liks)
        .filter(|(_, l)| **l > 0.0)
        .map(|(s, _)| s.as_str())
        .collect();
    if possible.len() == states.len() && states.len() > 1 {
        "?".into()
    } else {
        possible.join("|")
    }
}

/// NEXUS text (a TAXA and a TREES block) of the reconstructed tree.
pub fn annotated_nexus(tree: &Tree, result: &AsrResult, tips: &CharacterData) -> String {
    let node_of = |v: usize| result.nodes.iter().position(|n| n.node == v + 1);
    let note = |v: usize| -> Option<String> {
        if tree.is_tip(v) {
            let state = coded(&tips.states, tips.tip_liks.get(v)?);
            return Some(format!("&state=\"{state}\""));
        }
        let i = node_of(v)?;
        let probs = result.states.iter().zip(&result.nodes[i].probs);
        let mut parts: Vec<String> = probs.map(|(s, p)| format!("{}={p:?}", key(s))).collect();
        if let Some(j) = result.joint_states.get(i) {
            parts.push(format!("joint=\"{j}\""));
        }
        Some(format!("&{}", parts.join(",")))
    };
    let taxa: Vec<String> = (0..tree.n_tips)
        .map(|v| quote_label(tree.nodes[v].label.as_deref().unwrap_or_default()))
        .collect();
    // the NEXUS block names the tree; a Newick name prefix would be read as a label
    let unnamed = Tree {
        name: None,
        ..tree.clone()
    };
    format!(
        "#NEXUS\n\nBEGIN TAXA;\n\tDIMENSIONS NTAX={};\n\tTAXLABELS\n\t\t{}\n\t;\nEND;\n\n\
         BEGIN TREES;\n\tTREE reconstruction = [&R] {}\nEND;\n",
        tree.n_tips,
        taxa.join("\n\t\t"),
        unnamed.to_newick_with(&note)
    )
}
