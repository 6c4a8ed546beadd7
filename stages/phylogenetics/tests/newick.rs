//! Newick reader/writer: dialect, numbering, queries, errors, fuzzing.
#![allow(clippy::needless_range_loop, clippy::identity_op, clippy::erasing_op)]
use proptest::prelude::*;
use springwing_phylogenetics::tree::{parse_newick, random_tree};

const DATED: &str =
    include_str!("../../../data/phylogeny/misof_2014_fig1_insecta_orders_dated.nwk");
const UNDATED: &str = include_str!("../../../data/phylogeny/misof_2014_fig1_insecta_orders.nwk");

#[test]
fn shipped_trees_parse_with_ape_numbering() {
    let d = parse_newick(DATED).expect("dated");
    let u = parse_newick(UNDATED).expect("undated");
    assert_eq!(d.name.as_deref(), Some("misof_2014_orders"));
    assert_eq!(d.n_tips, 26);
    assert_eq!(d.n_internal(), 25);
    assert!(d.is_binary());
    assert_eq!(d.tip_labels()[0], "Archaeognatha");
    assert_eq!(d.tip_labels()[25], "Diptera");
    assert_eq!(u.tip_labels()[13], "Blattodea_s_lat");
    // root is ape 27, its internal label in the undated file is "136"
    assert_eq!(d.root(), 26);
    assert_eq!(u.nodes[u.root()].label.as_deref(), Some("136"));
    // preorder internal numbering: ape 28 = (Zygentoma, ...) = "135"
    assert_eq!(u.nodes[27].label.as_deref(), Some("135"));
    // same topology and internal labels in both files
    let du: Vec<_> = d.nodes.iter().skip(26).map(|n| n.label.clone()).collect();
    let uu: Vec<_> = u.nodes.iter().skip(26).map(|n| n.label.clone()).collect();
    assert_eq!(&du[1..], &uu[1..]);
    // ultrametric to 1e-3 Myr; height 440.6291
    let depths = d.depths();
    for i in 0..26 {
        assert!((depths[i] - 440.6291).abs() < 1e-3, "{}", depths[i]);
    }
    assert!(u.require_lengths().is_err());
}

#[test]
fn queries() {
    let t = parse_newick("((A:1,B:1)x:1,(C:1,(D:1,E:1)y:1)z:1)r;").expect("t");
    // ape: tips 1..5, root 6, then x=7, z=8, y=9
    assert_eq!(t.nodes[6].label.as_deref(), Some("x"));
    assert_eq!(t.nodes[7].label.as_deref(), Some("z"));
    assert_eq!(t.nodes[8].label.as_deref(), Some("y"));
    assert_eq!(t.tips_below(7), vec!["C", "D", "E"]);
    let e = t.tip("E").expect("E");
    let path: Vec<usize> = t.path_to_root(e).iter().map(|&v| v + 1).collect();
    assert_eq!(path, vec![5, 9, 8, 6]);
    assert_eq!(t.mrca(&["D", "C"]).expect("m") + 1, 8);
    assert_eq!(t.mrca(&["A", "E"]).expect("m") + 1, 6);
    assert_eq!(t.mrca(&["D"]).expect("m") + 1, 4);
    assert!(t.mrca(&["Q"]).is_err());
    assert!(t.mrca::<&str>(&[]).is_err());
}

#[test]
fn dialect_quotes_comments_polytomies() {
    let t = parse_newick(
        "[&R] tree1 = ('a b':1.5e0,'it''s':2,\"dq \"\"x\"\"\":0,(C,D,E)[comment]lab:0.25):3;\n",
    )
    .expect("t");
    assert_eq!(t.name.as_deref(), Some("tree1"));
    assert_eq!(
        t.tip_labels(),
        vec!["a b", "it's", "dq \"x\"", "C", "D", "E"]
    );
    assert_eq!(t.root_edge, Some(3.0));
    assert!(!t.is_binary());
    assert_eq!(t.nodes[7].label.as_deref(), Some("lab"));
    let back = parse_newick(&t.to_newick()).expect("round trip");
    assert_eq!(back, t);
    // single tip
    let s = parse_newick("A;").expect("one tip");
    assert_eq!(s.n_tips, 1);
}

#[test]
fn errors_carry_line_and_column() {
    let e = parse_newick("((A:1,B:-2):1,C:1);").unwrap_err();
    assert_eq!((e.line, e.column), (1, 9));
    assert!(e.message.contains("negative"), "{e}");
    let e = parse_newick("(A:1,\n B:x);").unwrap_err();
    assert_eq!((e.line, e.column), (2, 4));
    let e = parse_newick("(A,B)").unwrap_err();
    assert!(e.message.contains("';'"), "{e}");
    let e = parse_newick("(A,'B);").unwrap_err();
    assert!(e.message.contains("unterminated"), "{e}");
    let e = parse_newick("(A,B);(C,D);").unwrap_err();
    assert!(e.message.contains("after the end"), "{e}");
    let e = parse_newick("(A,B)[x;").unwrap_err();
    assert!(e.message.contains("comment"), "{e}");
    assert!(parse_newick("").is_err());
    assert!(parse_newick("(A:nan,B);").is_err());
    assert!(parse_newick("(A:inf,B);").is_err());
}

#[test]
fn deep_caterpillar_does_not_overflow() {
    let n = 20_000;
    let mut s = String::new();
    for _ in 0..n {
        s.push('(');
    }
    s.push_str("A:1");
    for i in 0..n {
        s.push_str(&format!(",B{i}:1):1"));
    }
    s.push(';');
    let t = parse_newick(&s).expect("deep");
    assert_eq!(t.n_tips, n + 1);
    let back = parse_newick(&t.to_newick()).expect("back");
    assert_eq!(back.n_tips, n + 1);
}

proptest! {
    // PROPTEST_CASES=10000 for a longer search
    #![proptest_config(ProptestConfig::with_cases(
        std::env::var("PROPTEST_CASES").ok().and_then(|s| s.parse().ok()).unwrap_or(2000)
    ))]
    #[test]
    fn reader_never_panics(s in "\\PC{0,80}") {
        let _ = parse_newick(&s);
    }

    #[test]
    fn state_table_reader_never_panics(s in "(tip,state(,source,note)?\n)?[A-Za-z0-9,\"? &\n-]{0,120}") {
        let _ = springwing_phylogenetics::states::read_tip_states(&s);
    }

    #[test]
    fn reader_never_panics_on_newick_like(s in "[(),:;'\"\\[\\]A-C0-9. =\\n-]{0,60}") {
        match parse_newick(&s) {
            Ok(t) => {
                // whatever parses, writes and parses back to the same tree
                let back = parse_newick(&t.to_newick()).expect("writer output parses");
                prop_assert_eq!(back, t);
            }
            Err(e) => {
                prop_assert!(e.line >= 1 && e.column >= 1);
            }
        }
    }

    #[test]
    fn round_trip(n in 1usize..30, seed in 0u64..1000,
                  labels in prop::collection::vec("\\PC{0,6}", 60),
                  lens in prop::collection::vec(prop::option::of(0.0f64..1e6), 60),
                  named in any::<bool>()) {
        let mut t = random_tree(n, seed);
        for (i, node) in t.nodes.iter_mut().enumerate() {
            node.label = if i < n || i % 3 == 0 { Some(labels[i % 60].clone()) } else { None };
            if node.parent.is_some() { node.length = lens[i % 60]; }
        }
        if named && n > 1 { t.name = Some("tr".into()); }
        let text = t.to_newick();
        let back = parse_newick(&text).expect("parses");
        prop_assert_eq!(back, t);
    }
}

proptest! {
    // every node's clade from the one-pass `clades` is its own `tips_below`
    #[test]
    fn clades_are_the_tips_below_every_node(n in 2usize..60, seed in 0u64..1000) {
        let t = random_tree(n, seed);
        let clades = t.clades();
        for v in 0..t.n_nodes() {
            prop_assert_eq!(&clades[v], &t.tips_below(v));
        }
    }
}

#[test]
fn a_chain_of_single_child_nodes_has_the_same_clade_all_the_way_up() {
    let depth = 1000;
    let t = parse_newick(&format!(
        "{}(B:1,A:1):1{};",
        "(".repeat(depth),
        "):1".repeat(depth)
    ))
    .expect("chain");
    let clades = t.clades();
    assert_eq!(clades.len(), depth + 3);
    assert!(t.internal_nodes().iter().all(|&v| clades[v] == ["A", "B"]));
}
