//! Ingest throughput on Ch1-shaped logs (two 4096-CPR encoders, 1 kHz with
//! timing jitter, 30 s): writes SPRINGWING_BENCH_FILES files (default 3249,
//! the full Ch1 set), then does what the ingest stage does (reads each and
//! writes its table, in parallel), then reads them all with `read_logs`.
//! With SPRINGWING_RAW=<dir>, reads the `.mcap` files under that directory
//! instead (e.g. data/raw/ch1_sweep written by the lab).
//! `cargo bench -p springwing-ingest --bench ingest`.
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::Instant;

use springwing_ingest::*;

#[path = "../../bench_support.rs"]
mod bench_support;
use bench_support::{cpu_seconds, peak_rss_mib};

fn synthetic(i: usize) -> RawTrial {
    let n = 30_000;
    let mut x: u64 = 0x9E37_79B9_7F4A_7C15 ^ i as u64;
    let mut rnd = || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        (x >> 11) as f64 / (1u64 << 53) as f64
    };
    let time_ns: Vec<u64> = (0..n as u64)
        .map(|k| {
            if k == 0 {
                0
            } else {
                ((k as f64 * 1e6 + (rnd() - 0.5) * 5e4) / 10.0).round() as u64 * 10
            }
        })
        .collect();
    let f = 0.5 + (i % 19) as f64 * 0.2;
    let enc = |a: f64, ph: f64| -> Vec<i32> {
        (0..n)
            .map(|k| {
                (a * (std::f64::consts::TAU * f * k as f64 * 1e-3 + ph).sin() * 4096.0
                    / std::f64::consts::TAU)
                    .floor() as i32
            })
            .collect()
    };
    let mut md = BTreeMap::new();
    for (k, v) in [
        ("experiment", "ch1_sweep"),
        ("rig", "roboflapper"),
        ("source", "twin"),
        ("twin_seed", "1"),
    ] {
        md.insert(k.to_string(), v.to_string());
    }
    md.insert("trial_id".into(), format!("t{i:04}"));
    let mut t = RawTrial {
        metadata: md,
        channels: vec![
            RawChannel {
                topic: "/roboflapper/motor_encoder".into(),
                metadata: BTreeMap::new(),
                time_ns: time_ns.clone(),
                data: RawData::Encoder {
                    counts_per_rev: 4096,
                    counts: enc(0.6, 0.0),
                },
            },
            RawChannel {
                topic: "/roboflapper/wing_encoder".into(),
                metadata: BTreeMap::new(),
                time_ns,
                data: RawData::Encoder {
                    counts_per_rev: 4096,
                    counts: enc(0.9, -0.7),
                },
            },
        ],
    };
    t.declare_channels();
    t
}

fn main() {
    let tmp = tempfile::tempdir().unwrap();
    let files: Vec<PathBuf> = if let Ok(dir) = std::env::var("SPRINGWING_RAW") {
        let mut v: Vec<PathBuf> = std::fs::read_dir(&dir)
            .unwrap()
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "mcap"))
            .collect();
        v.sort();
        v
    } else {
        let n: usize = std::env::var("SPRINGWING_BENCH_FILES")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(3249);
        use rayon::prelude::*;
        let t0 = Instant::now();
        let v: Vec<PathBuf> = (0..n)
            .into_par_iter()
            .map(|i| {
                let p = tmp.path().join(format!("t{i:04}.mcap"));
                write_log(&p, &synthetic(i), &WriteConfig::default()).unwrap();
                p
            })
            .collect();
        println!(
            "wrote {n} synthetic files in {:.1} s",
            t0.elapsed().as_secs_f64()
        );
        v
    };
    let bytes: u64 = files
        .iter()
        .map(|f| std::fs::metadata(f).unwrap().len())
        .sum();
    println!(
        "{} files, {:.1} MiB, {} threads",
        files.len(),
        bytes as f64 / (1 << 20) as f64,
        rayon::current_num_threads()
    );
    // the ingest stage's work: read every log and write its table, in parallel
    // (first, so its peak memory is not that of read_logs, which keeps every trial)
    let tables = tmp.path().join("tables");
    for round in 0..2 {
        use rayon::prelude::*;
        peak_rss_mib(true);
        let t1 = Instant::now();
        let c1 = cpu_seconds();
        let samples: usize = files
            .par_iter()
            .enumerate()
            .map(|(i, f)| {
                let trial = read_log(f).unwrap();
                write_table(&tables.join(format!("t{i:04}.parquet")), &trial).unwrap();
                trial.n_samples()
            })
            .sum();
        let s = t1.elapsed().as_secs_f64();
        let cpu = cpu_seconds() - c1;
        let table_bytes: u64 = std::fs::read_dir(&tables)
            .unwrap()
            .map(|e| e.unwrap().metadata().unwrap().len())
            .sum();
        println!(
            "read + write_table round {round}: {s:.2} s wall, {cpu:.2} s CPU, {:.1} M samples/s wall, tables {:.1} MiB, peak RSS {:.0} MiB",
            samples as f64 / s / 1e6,
            table_bytes as f64 / (1 << 20) as f64,
            peak_rss_mib(false)
        );
    }
    for round in 0..3 {
        let t1 = Instant::now();
        let c1 = cpu_seconds();
        let r = read_logs(&files);
        let s = t1.elapsed().as_secs_f64();
        let cpu = cpu_seconds() - c1;
        let samples: usize = r.iter().map(|t| t.as_ref().unwrap().n_samples()).sum();
        println!(
            "read_logs round {round}: {s:.2} s wall, {cpu:.2} s CPU, {samples} samples, {:.1} M samples/s wall, {:.1} M samples per CPU-second, {:.0} MiB/s",
            samples as f64 / s / 1e6,
            samples as f64 / cpu.max(1e-9) / 1e6,
            bytes as f64 / s / (1 << 20) as f64
        );
    }
    // single-thread breakdown on one file
    let f = &files[0];
    let b = std::fs::read(f).unwrap();
    let reps = 50;
    let t2 = Instant::now();
    for _ in 0..reps {
        std::hint::black_box(read_raw_bytes(&b, f).unwrap());
    }
    let raw_s = t2.elapsed().as_secs_f64() / reps as f64;
    let t3 = Instant::now();
    for _ in 0..reps {
        std::hint::black_box(read_log_bytes(&b, f).unwrap());
    }
    let log_s = t3.elapsed().as_secs_f64() / reps as f64;
    let trial = read_log_bytes(&b, f).unwrap();
    let table = tmp.path().join("one.parquet");
    let t4 = Instant::now();
    for _ in 0..reps {
        write_table(&table, &trial).unwrap();
    }
    let write_s = t4.elapsed().as_secs_f64() / reps as f64;
    let t5 = Instant::now();
    for _ in 0..reps {
        std::hint::black_box(read_table(&table).unwrap());
    }
    let table_s = t5.elapsed().as_secs_f64() / reps as f64;
    println!(
        "one file, one thread: read_raw {:.2} ms, read_log {:.2} ms, write_table {:.2} ms, read_table {:.2} ms",
        raw_s * 1e3,
        log_s * 1e3,
        write_s * 1e3,
        table_s * 1e3
    );
}
