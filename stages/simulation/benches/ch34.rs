//! Benchmarks of the Ch3–4 models (not timed tests). Run with
//! `cargo bench -p springwing-simulation --bench ch34`; grid size from
//! SPRINGWING_BENCH_N (default 100).
use springwing_simulation::async_wing::{self, AsyncWingParams, Fig37Grid, LimitCycleSettings};
use springwing_simulation::synch_asynch::sweep::{HybridGrid, sweep};
use springwing_simulation::synch_asynch::*;
use std::time::Instant;

#[path = "../../bench_support.rs"]
mod bench_support;
use bench_support::{cpu_seconds, peak_rss_mib};

const TUNED_GAIN: f64 = 0.103368643590339;

fn time<R>(label: &str, reps: usize, mut f: impl FnMut() -> R) -> f64 {
    if reps > 1 {
        let _ = f();
    }
    peak_rss_mib(true);
    let c0 = cpu_seconds();
    let t = Instant::now();
    for _ in 0..reps {
        std::hint::black_box(f());
    }
    let s = t.elapsed().as_secs_f64() / reps as f64;
    let cpu = (cpu_seconds() - c0) / reps as f64;
    println!(
        "{label:<58} {s:>10.4} s wall {cpu:>10.4} s CPU, peak RSS {:.0} MiB",
        peak_rss_mib(false)
    );
    s
}

fn main() {
    let n: usize = std::env::var("SPRINGWING_BENCH_N")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(100);
    println!("threads: {}", rayon::current_num_threads());
    #[cfg(target_arch = "x86_64")]
    println!(
        "lane loop: {}",
        if std::is_x86_feature_detected!("avx2") {
            "AVX2"
        } else {
            "SSE2"
        }
    );
    if let Ok(l) = std::fs::read_to_string("/proc/loadavg") {
        println!("load average at start: {}", l.trim());
    }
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
    let ms: Vec<HybridModel> = (0..8).map(|i| m.with_point(i as f64 / 7.0, 0.2)).collect();
    time("hawkmoth 10 s @ 10 kHz, batch of 8 (per batch)", 5, || {
        run::simulate_batch(&ms, &ref10, &Keep::default())
    });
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
