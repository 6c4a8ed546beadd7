//! Benchmarks of the Ch3–4 models (not timed tests). Run with
//! `cargo bench -p springwing-simulation --bench ch34`; grid size from
//! SPRINGWING_BENCH_N (default 100).
use springwing_simulation::async_wing::{self, AsyncWingParams, Fig37Grid, LimitCycleSettings};
use springwing_simulation::synch_asynch::sweep::{HybridGrid, sweep};
use springwing_simulation::synch_asynch::*;
use std::time::Instant;

const TUNED_GAIN: f64 = 0.103368643590339;

fn time<R>(label: &str, reps: usize, mut f: impl FnMut() -> R) -> f64 {
    let _ = f();
    let t = Instant::now();
    for _ in 0..reps {
        std::hint::black_box(f());
    }
    let s = t.elapsed().as_secs_f64() / reps as f64;
    println!("{label:<58} {s:>10.4} s");
    s
}

fn main() {
    let n: usize = std::env::var("SPRINGWING_BENCH_N")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(100);
    println!("threads: {}", rayon::current_num_threads());
    let mut ref10 = SimOptions::thesis();
    ref10.duration = 10.0;
    let m = HybridModel::hawkmoth(0.5, 0.2, TUNED_GAIN);
    for (label, t0) in [("t0/Tn = 0.2", 0.2), ("t0/Tn = 1.0 (5340 taps)", 1.0)] {
        for (name, imp) in [
            ("recursive", DsaImpl::Recursive),
            ("direct FIR", DsaImpl::Fir),
        ] {
            let mut o = ref10;
            o.dsa = imp;
            let mm = m.with_point(0.5, t0);
            time(
                &format!("hawkmoth 10 s @ 10 kHz, {label}, {name}"),
                20,
                || simulate(&mm, &o, &Keep::default()),
            );
        }
    }
    let g = HybridGrid::thesis(n);
    time(
        &format!("hawkmoth grid {n}x{n}, 10 s each, recursive"),
        1,
        || sweep(&m, &g, &ref10),
    );
    time(
        &format!("hawkmoth grid {n}x{n}, 5 s each (thesis), recursive"),
        1,
        || sweep(&m, &g, &SimOptions::thesis()),
    );
    let p = AsyncWingParams::bumblebee();
    time("bumblebee limit cycle (200 periods)", 20, || {
        async_wing::simulate_limit_cycle(&p, &LimitCycleSettings::default())
    });
    time(&format!("Fig 3.7 grid {n}x{n}"), 1, || {
        async_wing::sweep_fig37(&p, &Fig37Grid::thesis(n), &LimitCycleSettings::default())
    });
}
