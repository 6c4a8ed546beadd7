//! Throughput of the Chapter 1 per-trial analysis (`cargo bench -p
//! springwing-metrics --bench ch1_analysis`): resample → 5th-order 10 Hz
//! `filtfilt` → velocity and acceleration for both encoders, the motor sine
//! fit (free frequency), the wing fit at the motor's ω, torques and dynamic
//! efficiency, for the 3,249 trials of the full sweep (30 s at 1 kHz each),
//! on every core. Prints samples/s; no assertions.
//!
//! Records are synthetic (a sine with a start-up transient, sensor noise and
//! 4096-count quantisation) because the cost does not depend on the physics;
//! 64 distinct records are analysed in turn. `--quick` runs 200 trials.

use std::f64::consts::PI;
use std::time::Instant;

#[path = "../../bench_support.rs"]
mod bench_support;
use bench_support::{cpu_seconds, peak_rss_mib};

use rayon::prelude::*;
use springwing_metrics::ch1::{TrialOptions, analyze_trial};
use springwing_metrics::torques::SeriesParams;

const TRIALS: usize = 3249;
const RECORD_S: f64 = 30.0;
const FS: f64 = 1000.0;

struct Record {
    t: Vec<f64>,
    motor: Vec<f64>,
    wing: Vec<f64>,
}

/// A quantised, noisy sine at `f` Hz whose amplitude settles over ~2 s.
fn record(i: usize) -> Record {
    let f = 0.5 + 0.2 * (i % 18) as f64;
    let phi0 = (10.0 + 5.0 * (i % 12) as f64).to_radians();
    let gain = 0.6 + 0.05 * (i % 7) as f64;
    let count = 2.0 * PI / 4096.0;
    let quantise = |x: f64| (x / count).round() * count;
    let mut noise = 0x9e37_79b9_7f4a_7c15_u64 ^ i as u64;
    let mut jitter = move || {
        noise ^= noise << 13;
        noise ^= noise >> 7;
        noise ^= noise << 17;
        (noise >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let n = (RECORD_S * FS) as usize;
    let t: Vec<f64> = (0..n).map(|k| k as f64 / FS).collect();
    let motor = t
        .iter()
        .map(|&t| quantise(phi0 * (2.0 * PI * f * t).sin()))
        .collect();
    let wing = t
        .iter()
        .map(|&t| {
            let envelope = 1.0 - (-t / 2.0).exp();
            quantise(gain * phi0 * envelope * (2.0 * PI * f * t - 0.7).sin() + 2e-3 * jitter())
        })
        .collect();
    Record { t, motor, wing }
}

fn main() {
    let trials = if std::env::args().any(|a| a == "--quick") {
        200
    } else {
        TRIALS
    };
    let records: Vec<Record> = (0..64).into_par_iter().map(record).collect();
    let params = SeriesParams {
        inertia: 1.05e-3,
        drag_coefficient: 1.07e-3,
        stiffness: 0.416,
        loss_factor: 0.0,
    };
    let opts = TrialOptions::default();
    let threads = rayon::current_num_threads();
    peak_rss_mib(true);
    let (start, cpu0) = (Instant::now(), cpu_seconds());
    let failed = (0..trials)
        .into_par_iter()
        .filter(|&i| {
            let r = &records[i % records.len()];
            analyze_trial(&r.t, &r.motor, &r.wing, &params, &opts).is_err()
        })
        .count();
    let (wall, cpu) = (start.elapsed().as_secs_f64(), cpu_seconds() - cpu0);
    let samples = trials as f64 * 2.0 * RECORD_S * FS;
    println!(
        "ch1 analysis: {trials} trials × 2 encoders × {RECORD_S} s at {FS} Hz on {threads} threads: \
         {wall:.2} s wall, {cpu:.2} s CPU ({:.1} ms CPU per trial); {:.2e} samples/s wall, \
         {:.2e} samples per CPU-second; {failed} trials excluded; peak RSS {:.0} MiB",
        1e3 * cpu / trials as f64,
        samples / wall,
        samples / cpu,
        peak_rss_mib(false)
    );
    println!(
        "  → full set of {TRIALS} trials on {threads} idle threads ≈ {:.1} s",
        cpu * TRIALS as f64 / trials as f64 / threads as f64
    );
}
