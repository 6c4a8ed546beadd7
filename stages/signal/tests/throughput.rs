//! Throughput of the Ch1 per-trial chain (resample → filtfilt → gradient ×2 →
//! sine fit) on a 30 s, 1 kHz record. Run with
//! `cargo test -p springwing-signal --release --test throughput -- --ignored --nocapture`.

use std::f64::consts::PI;
use std::time::Instant;

use springwing_signal::pipeline::{KinematicsOptions, kinematics};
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
    for _ in 0..trials {
        let k = kinematics(&t, &x, &KinematicsOptions::default()).unwrap();
        let fit = sine_fit_uniform(&k.position, k.fs, k.t0, &SineFitOptions::default()).unwrap();
        assert!((fit.amplitude - 0.6).abs() < 1e-3);
    }
    let dt = start.elapsed().as_secs_f64();
    let samples = (trials * t.len()) as f64;
    println!(
        "{trials} encoder records: {:.3} s, {:.2e} samples/s, {:.1} ms per record",
        dt,
        samples / dt,
        1e3 * dt / trials as f64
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
    for _ in 0..n {
        kinematics(&t, &x, &KinematicsOptions::default()).unwrap();
    }
    println!(
        "kinematics {:.2} ms",
        1e3 * s.elapsed().as_secs_f64() / n as f64
    );
    let tf = butter(5, 10.0, fs, FilterKind::LowPass).unwrap();
    let s = Instant::now();
    for _ in 0..n {
        filtfilt(&tf, &x, None).unwrap();
    }
    println!(
        "filtfilt {:.2} ms",
        1e3 * s.elapsed().as_secs_f64() / n as f64
    );
    let s = Instant::now();
    for _ in 0..n {
        fft_peak_frequency(&x, fs).unwrap();
    }
    println!("fft {:.2} ms", 1e3 * s.elapsed().as_secs_f64() / n as f64);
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
