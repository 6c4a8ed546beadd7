//! Benchmark: generate the full Ch1 dataset (ch1_sweep, full profile), report
//! time, size on disk, then ingest it all (read_logs, parallel) and report
//! throughput. `cargo bench -p springwing-lab --bench ch1`.
//!
//! Env: SPRINGWING_BENCH_OUT (keep the files there; default a temp dir),
//! SPRINGWING_BENCH_LIMIT (only the first N trials, for a quick look),
//! SPRINGWING_BENCH_PROFILE (full | quick), SPRINGWING_BENCH_PROTOCOL (another
//! protocol's stem, e.g. ch4_grid).
use std::path::Path;
use std::time::Instant;

use springwing_lab::*;

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/protocols");
    let profile: Profile = std::env::var("SPRINGWING_BENCH_PROFILE")
        .unwrap_or_else(|_| "full".into())
        .parse()
        .unwrap();
    let name = std::env::var("SPRINGWING_BENCH_PROTOCOL").unwrap_or_else(|_| "ch1_sweep".into());
    let p = load_protocol(&root.join(format!("{name}.toml")), profile).expect("protocol");
    let tmp = tempfile::tempdir().unwrap();
    let out = std::env::var("SPRINGWING_BENCH_OUT")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|_| tmp.path().to_path_buf());
    let mut trials = plan(&p).unwrap();
    if let Some(n) = std::env::var("SPRINGWING_BENCH_LIMIT")
        .ok()
        .and_then(|s| s.parse::<usize>().ok())
    {
        trials.truncate(n);
    }
    let n = trials.len();
    println!(
        "{name} ({}): {n} trials, {} threads",
        profile.name(),
        rayon::current_num_threads()
    );
    let t0 = Instant::now();
    let c0 = cpu_s();
    use rayon::prelude::*;
    let written: Vec<(u64, usize)> = trials
        .par_iter()
        .map(|t| {
            let raw = run_trial(&p, t, 1).unwrap();
            let path = trial_path(&out, &p.experiment.id, &t.id);
            let b = springwing_ingest::write_log(&path, &raw, &Default::default()).unwrap();
            (b, raw.channels.iter().map(|c| c.time_ns.len()).sum())
        })
        .collect();
    let gen_s = t0.elapsed().as_secs_f64();
    let gen_cpu = cpu_s() - c0;
    let bytes: u64 = written.iter().map(|w| w.0).sum();
    let samples: usize = written.iter().map(|w| w.1).sum();
    println!(
        "generate: {gen_s:.1} s wall, {gen_cpu:.1} s CPU ({:.1} ms CPU/trial), {} files, {:.1} MiB on disk ({:.2} bytes/sample), {samples} samples",
        gen_cpu * 1e3 / n as f64,
        n,
        bytes as f64 / (1 << 20) as f64,
        bytes as f64 / samples as f64
    );
    let files: Vec<_> = trials
        .iter()
        .map(|t| trial_path(&out, &p.experiment.id, &t.id))
        .collect();
    for round in 0..2 {
        let t1 = Instant::now();
        let c1 = cpu_s();
        let r = springwing_ingest::read_logs(&files);
        let s = t1.elapsed().as_secs_f64();
        let cpu = cpu_s() - c1;
        let ok: usize = r
            .iter()
            .map(|t| t.as_ref().map(|t| t.n_samples()).unwrap_or(0))
            .sum();
        assert_eq!(ok, samples);
        println!(
            "ingest (round {round}): {s:.2} s wall, {cpu:.2} s CPU for {n} files, {:.1} M samples/s wall, {:.1} M samples per CPU-second, {:.0} MiB/s",
            samples as f64 / s / 1e6,
            samples as f64 / cpu.max(1e-9) / 1e6,
            bytes as f64 / s / (1 << 20) as f64
        );
    }
}

/// CPU seconds this process has used (user + system), from /proc/self/stat.
fn cpu_s() -> f64 {
    let s = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let after = s.rsplit(')').next().unwrap_or("");
    let f: Vec<&str> = after.split_whitespace().collect();
    let tick = 100.0;
    let u: f64 = f.get(11).and_then(|x| x.parse().ok()).unwrap_or(0.0);
    let k: f64 = f.get(12).and_then(|x| x.parse().ok()).unwrap_or(0.0);
    (u + k) / tick
}
