//! Benchmark: `asr` on a deep chain of single-child nodes (a tree the
//! reader accepts and a per-node walk would make quadratic).
//!
//! `cargo bench -p springwing-phylogenetics --bench asr_chain`
//! Prints the time of the whole reconstruction (parse, ER fit, marginals,
//! joint, node rows) per depth; linear work doubles with the depth.
use springwing_phylogenetics::mk::ModelKind;
use springwing_phylogenetics::run::{AsrOptions, run_asr};
use std::time::Instant;

fn chain(depth: usize) -> String {
    format!("{}(A:1,B:1):1{};", "(".repeat(depth), "):1".repeat(depth))
}

fn main() {
    let states = "tip,state\nA,sync\nB,async\n";
    let mut last: Option<f64> = None;
    for depth in [50_000usize, 100_000, 200_000] {
        let tree = chain(depth);
        let t0 = Instant::now();
        let r = run_asr(&tree, states, &AsrOptions::new(ModelKind::ER)).expect("asr");
        let s = t0.elapsed().as_secs_f64();
        std::hint::black_box(r);
        let ratio = last.map_or(String::new(), |l| {
            format!("  ({:.2}× the half depth)", s / l)
        });
        println!("asr on a chain of {depth} single-child nodes: {s:.3} s{ratio}");
        last = Some(s);
    }
}
