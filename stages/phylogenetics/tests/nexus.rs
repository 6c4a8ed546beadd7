//! The annotated NEXUS reads back: with our own reader (topology, labels,
//! lengths) and with Biopython's NEXUS reader, an independent parser of the
//! `[&…]` comments FigTree writes, which gives every node's posterior back.
use springwing_phylogenetics::mk::ModelKind;
use springwing_phylogenetics::nexus::annotated_nexus;
use springwing_phylogenetics::run::{AsrOptions, run_asr};
use springwing_phylogenetics::states::{code_tips, read_tip_states};
use springwing_phylogenetics::tree::parse_newick;

const DATED: &str =
    include_str!("../../../data/phylogeny/misof_2014_fig1_insecta_orders_dated.nwk");
const PRIMARY: &str = include_str!("../../../data/phylogeny/tip_states.csv");

fn nexus() -> (String, springwing_phylogenetics::run::AsrResult) {
    let tree = parse_newick(DATED).unwrap();
    let data = code_tips(&tree, &read_tip_states(PRIMARY).unwrap(), None).unwrap();
    let result = run_asr(DATED, PRIMARY, &AsrOptions::new(ModelKind::ER)).unwrap();
    (annotated_nexus(&tree, &result, &data), result)
}

#[test]
fn the_annotated_tree_is_the_tree_with_its_posteriors() {
    let (text, result) = nexus();
    assert!(text.starts_with("#NEXUS\n"));
    let line = text
        .lines()
        .find_map(|l| l.trim().strip_prefix("TREE reconstruction = [&R] "))
        .unwrap();
    // our reader skips the comments: the same nodes, labels and lengths
    // (the tree's name moves to the NEXUS block)
    assert_eq!(
        parse_newick(line).unwrap().nodes,
        parse_newick(DATED).unwrap().nodes
    );
    assert_eq!(line.matches("p_sync=").count(), result.n_internal);
    assert_eq!(line.matches("[&state=").count(), result.n_tips);
}

#[test]
fn biopython_reads_every_posterior_back() {
    let (text, result) = nexus();
    let dir = tempfile_dir();
    let path = dir.join("asr.nex");
    std::fs::write(&path, &text).unwrap();
    // a prerequisite of `make test` (tools/prerequisites.sh installs it)
    let script = r#"
import sys, json
from Bio import Phylo
tree = Phylo.read(sys.argv[1], "nexus")
rows = []
for c in tree.find_clades():
    if c.is_terminal():
        continue
    tips = sorted(t.name for t in c.get_terminals())
    rows.append({"tips": tips, "comment": c.comment})
print(json.dumps(rows))
"#;
    let out = std::process::Command::new("python3")
        .args(["-c", script])
        .arg(&path)
        .output()
        .expect("python3 is a prerequisite of make test");
    assert!(
        out.status.success(),
        "Biopython could not read the NEXUS (pip install biopython; tools/prerequisites.sh does): {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let rows: Vec<serde_json::Value> = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(rows.len(), result.n_internal);
    let si = result.states.iter().position(|s| s == "sync").unwrap();
    for row in rows {
        let tips: Vec<String> = serde_json::from_value(row["tips"].clone()).unwrap();
        let comment = row["comment"].as_str().unwrap();
        let node = result.nodes.iter().find(|n| n.tips == tips).unwrap();
        let p_sync: f64 = comment
            .split(',')
            .find_map(|kv| kv.trim_start_matches('&').strip_prefix("p_sync="))
            .unwrap()
            .parse()
            .unwrap();
        // written in shortest round-trip form: read back bit for bit
        assert_eq!(p_sync, node.probs[si], "{tips:?}");
    }
}

fn tempfile_dir() -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("springwing-nexus-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}
