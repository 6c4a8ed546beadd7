//! Throughput of the Ch1 per-trial chain (resample → filtfilt → gradient ×2 →
//! sine fit) on a 30 s, 1 kHz record. Run with
//! `cargo test -p springwing-signal --release --test throughput -- --ignored --nocapture`.

use std::f64::consts::PI;
use std::time::Instant;

use springwing_signal::pipeline::{KinematicsOptions, kinematics};

/// CPU time of this thread (s) from /proc (the machine is shared, so wall
/// time overstates the cost); falls back to 0 where unavailable.
fn cpu_seconds() -> f64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| {
            s.split_whitespace()
                .next()
                .and_then(|v| v.parse::<f64>().ok())
        })
        .map_or(0.0, |ns| ns * 1e-9)
}
use springwing_signal::sine_fit::{SineFitOptions, sine_fit_uniform};

#[test]
#[ignore]
fn ch1_trial_throughput() {
    let fs = 1000.0;
    let t: Vec<f64> = (0..30_000).map(|i| i as f64 / fs).collect();
    let x: Vec<f64> = t
        .iter()
        .map(|t| 0.6 * (2.0 * PI * 2.3 * t + 0.4).sin())
        .collect();
    let trials = 50;
    let start = Instant::now();
    let cpu0 = cpu_seconds();
    for _ in 0..trials {
        let k = kinematics(&t, &x, &KinematicsOptions::default()).unwrap();
        let fit = sine_fit_uniform(&k.position, k.fs, k.t0, &SineFitOptions::default()).unwrap();
        assert!((fit.amplitude - 0.6).abs() < 1e-3);
    }
    let dt = start.elapsed().as_secs_f64();
    let cpu = cpu_seconds() - cpu0;
    let samples = (trials * t.len()) as f64;
    println!(
        "{trials} encoder records: wall {dt:.3} s, cpu {cpu:.3} s; {:.2e} samples/s per core (cpu), {:.1} ms cpu per record",
        samples / cpu,
        1e3 * cpu / trials as f64
    );
}

#[test]
#[ignore]
fn ch1_component_times() {
    use springwing_signal::butterworth::{FilterKind, butter};
    use springwing_signal::filtfilt::filtfilt;
    use springwing_signal::sine_fit::fft_peak_frequency;
    let fs = 1000.0;
    let t: Vec<f64> = (0..30_000).map(|i| i as f64 / fs).collect();
    let x: Vec<f64> = t
        .iter()
        .map(|t| 0.6 * (2.0 * PI * 2.3 * t + 0.4).sin())
        .collect();
    let n = 20;
    let s = Instant::now();
    let c = cpu_seconds();
    for _ in 0..n {
        kinematics(&t, &x, &KinematicsOptions::default()).unwrap();
    }
    println!(
        "kinematics {:.2} ms wall, {:.2} ms cpu",
        1e3 * s.elapsed().as_secs_f64() / n as f64,
        1e3 * (cpu_seconds() - c) / n as f64
    );
    let tf = butter(5, 10.0, fs, FilterKind::LowPass).unwrap();
    let s = Instant::now();
    let c = cpu_seconds();
    for _ in 0..n {
        filtfilt(&tf, &x, None).unwrap();
    }
    println!(
        "filtfilt {:.2} ms wall, {:.2} ms cpu",
        1e3 * s.elapsed().as_secs_f64() / n as f64,
        1e3 * (cpu_seconds() - c) / n as f64
    );
    let s = Instant::now();
    let c = cpu_seconds();
    for _ in 0..n {
        fft_peak_frequency(&x, fs).unwrap();
    }
    println!(
        "fft {:.2} ms wall, {:.2} ms cpu",
        1e3 * s.elapsed().as_secs_f64() / n as f64,
        1e3 * (cpu_seconds() - c) / n as f64
    );
    let s = Instant::now();
    let mut ev = 0;
    for _ in 0..n {
        ev = sine_fit_uniform(&x, fs, 0.0, &SineFitOptions::default())
            .unwrap()
            .evaluations;
    }
    println!(
        "sine fit {:.2} ms ({ev} evaluations)",
        1e3 * s.elapsed().as_secs_f64() / n as f64
    );
}

/// Minimum wall time of `f` over `reps` calls (robust to a loaded machine).
fn min_ms(reps: usize, mut f: impl FnMut()) -> f64 {
    (0..reps)
        .map(|_| {
            let s = Instant::now();
            f();
            s.elapsed().as_secs_f64() * 1e3
        })
        .fold(f64::INFINITY, f64::min)
}

#[test]
#[ignore]
fn ch1_component_min_times() {
    use springwing_signal::butterworth::{FilterKind, butter};
    use springwing_signal::filtfilt::filtfilt;
    use springwing_signal::sine_fit::fft_peak_frequency;
    let fs = 1000.0;
    let t: Vec<f64> = (0..30_000).map(|i| i as f64 / fs).collect();
    let x: Vec<f64> = t
        .iter()
        .map(|t| 0.6 * (2.0 * PI * 2.3 * t + 0.4).sin())
        .collect();
    let tf = butter(5, 10.0, fs, FilterKind::LowPass).unwrap();
    let o = SineFitOptions::default();
    let k = min_ms(30, || {
        kinematics(&t, &x, &KinematicsOptions::default()).unwrap();
    });
    let ff = min_ms(30, || {
        filtfilt(&tf, &x, None).unwrap();
    });
    let fft = min_ms(30, || {
        fft_peak_frequency(&x, fs).unwrap();
    });
    let sf = min_ms(30, || {
        sine_fit_uniform(&x, fs, 0.0, &o).unwrap();
    });
    let fixed = SineFitOptions {
        fixed_frequency_hz: Some(2.3),
        ..Default::default()
    };
    let sf_fixed = min_ms(30, || {
        sine_fit_uniform(&x, fs, 0.0, &fixed).unwrap();
    });
    println!(
        "min wall per 30 s record: kinematics {k:.2} ms (filtfilt {ff:.2}), sine fit {sf:.2} ms (fft {fft:.2}), \
         fixed-frequency sine fit {sf_fixed:.2} ms"
    );
    println!(
        "→ per trial (2 encoders, motor free + wing at the motor frequency): {:.1} ms",
        2.0 * k + sf + sf_fixed
    );
    println!(
        "→ {:.1} ms per encoder record, {:.2e} samples/s per core",
        k + sf,
        30_000.0 / ((k + sf) * 1e-3)
    );
}
