//! Per-trial and per-curve analysis of the Chapter 1 resonance sweep (§1.3.3,
//! §A.4.3), composed from [`springwing_signal`] and the metric modules, so a
//! pipeline stage can call one function per trial and one per resonance curve.

use serde::{Deserialize, Serialize};
use springwing_signal::SignalError;
use springwing_signal::fits::GoodnessOfFit;
use springwing_signal::pipeline::{Kinematics, KinematicsOptions, kinematics};
use springwing_signal::sine_fit::{SineFit, SineFitOptions, relative_phase, sine_fit_uniform};

use crate::MetricError;
use crate::dimensionless::{optimal_reduced_stiffness, reduced_stiffness, weis_fogh_number};
use crate::resonance::{
    PeakFitOptions, QualityFactor, ResonancePeak, WidthLevel, kinematic_gain, quality_factor,
    quality_factor_half_power_local, resonance_peak,
};
use crate::torques::{
    Efficiency, EfficiencyOptions, SeriesParams, dynamic_efficiency_with_basis, friction_basis,
    torques, whole_cycles,
};
use springwing_signal::butterworth::{FilterKind, butter};
use springwing_signal::filtfilt::filtfilt;

/// Options of [`analyze_trial`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialOptions {
    pub kinematics: KinematicsOptions,
    pub sine: SineFitOptions,
    /// Seconds discarded at the start (start-up transient; the thesis does
    /// not say which portion was fitted). Default 10 s of the 30 s record.
    pub skip_s: f64,
    /// Seconds discarded at the end (filter edge effects). Default 0.5 s.
    pub trim_end_s: f64,
    pub efficiency: EfficiencyOptions,
}

impl Default for TrialOptions {
    fn default() -> Self {
        Self {
            kinematics: KinematicsOptions::default(),
            sine: SineFitOptions::default(),
            skip_s: 10.0,
            trim_end_s: 0.5,
            efficiency: EfficiencyOptions::default(),
        }
    }
}

/// Metrics of one test (one configuration, motor amplitude and frequency).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrialMetrics {
    /// Sine fit of the filtered motor angle (Eq 1.13, free phase).
    pub motor: SineFit,
    /// Sine fit of the filtered wing angle (Eq 1.14) at the motor's ω.
    pub wing: SineFit,
    /// `G_K = θ0/φ0` (Eq 1.15).
    pub gain: f64,
    /// ψ: wing phase relative to the motor (rad).
    pub phase: f64,
    /// Driving frequency from the motor fit (Hz).
    pub frequency_hz: f64,
    /// `N = I_t/(Γθ0)` with the fitted wing amplitude.
    pub weis_fogh: f64,
    /// `K̂ = k_s/(I_t ω²)` at the driving frequency.
    pub reduced_stiffness: f64,
    /// Works and η over the whole cycles of the analysis window.
    pub efficiency: Efficiency,
    /// Analysis window (sample indices of the uniform record).
    pub window: [usize; 2],
}

fn window(k: &Kinematics, opts: &TrialOptions) -> Result<(usize, usize), MetricError> {
    let n = k.position.len();
    let a = (opts.skip_s * k.fs).round() as usize;
    let e = (opts.trim_end_s * k.fs).round() as usize;
    if a + e + 2 >= n {
        return Err(SignalError::TooShort {
            needed: a + e + 3,
            got: n,
        }
        .into());
    }
    Ok((a, n - e))
}

/// Analyse one trial from raw encoder angles (rad) at times `t` (s):
/// resample → filter → differentiate (both encoders), sine fits on the
/// analysis window, gain, phase, N, K̂, torques and dynamic efficiency. Any
/// failure (too short, saturated, not converged, frequency above the filter
/// cutoff) is returned as the error that excludes the trial.
pub fn analyze_trial(
    t: &[f64],
    motor_angle: &[f64],
    wing_angle: &[f64],
    params: &SeriesParams,
    opts: &TrialOptions,
) -> Result<TrialMetrics, MetricError> {
    let km = kinematics(t, motor_angle, &opts.kinematics)?;
    let kw = kinematics(t, wing_angle, &opts.kinematics)?;
    let (a, b) = window(&kw, opts)?;
    let b = b.min(km.position.len());
    let mut sine = opts.sine.clone();
    if sine.frequency_band_hz.is_none() {
        sine.frequency_band_hz = Some((0.0, opts.kinematics.cutoff_hz));
    }
    let t0 = kw.t0 + a as f64 / kw.fs;
    let motor = sine_fit_uniform(&km.position[a..b], km.fs, t0, &sine)?;
    // Eq 1.13–1.14 share one ω: the wing is fitted at the motor's frequency
    // (amplitude, phase and offset free; an exact linear least squares).
    let at_motor = SineFitOptions {
        fixed_frequency_hz: Some(motor.frequency_hz),
        ..sine
    };
    let wing = sine_fit_uniform(&kw.position[a..b], kw.fs, t0, &at_motor)?;
    let f = motor.frequency_hz;
    let omega = motor.omega;
    let r = whole_cycles(b - a, kw.fs, f, usize::MAX).ok_or(SignalError::TooFewPeriods {
        periods: (b - a) as f64 / kw.fs * f,
        needed: 1.0,
    })?;
    let (s, e) = (a + r.start, a + r.end);
    let tq = torques(
        &kw.position[s..e],
        &kw.velocity[s..e],
        &kw.acceleration[s..e],
        &km.position[s..e],
        &km.velocity[s..e],
        omega,
        params,
    )?;
    // the dry-friction fit's columns through the kinematics' own filter
    let (q, c) = friction_basis(&kw.velocity);
    let tf = butter(
        opts.kinematics.order,
        opts.kinematics.cutoff_hz,
        kw.fs,
        FilterKind::LowPass,
    )?;
    let (q, c) = (filtfilt(&tf, &q, None)?, filtfilt(&tf, &c, None)?);
    let efficiency = dynamic_efficiency_with_basis(
        &tq,
        &kw.velocity[s..e],
        &km.velocity[s..e],
        kw.fs,
        &opts.efficiency,
        (&q[s..e], &c[s..e]),
    )?;
    Ok(TrialMetrics {
        gain: kinematic_gain(wing.amplitude, motor.amplitude),
        phase: relative_phase(&wing, &motor),
        frequency_hz: f,
        weis_fogh: weis_fogh_number(params.inertia, params.drag_coefficient, wing.amplitude),
        reduced_stiffness: reduced_stiffness(params.stiffness, params.inertia, omega),
        efficiency,
        window: [a, b],
        motor,
        wing,
    })
}

/// Resonance of one curve (one configuration and motor amplitude) with the
/// quantities Fig 1.8 plots.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ResonanceSummary {
    pub peak: ResonancePeak,
    /// Q from the width at half the peak gain (as §1.3.3 writes); `Err` holds
    /// the reason it could not be taken.
    pub q_half_maximum: Result<QualityFactor, MetricError>,
    /// Q from the half-power width (textbook definition), from the local
    /// resonance model [`quality_factor_half_power_local`].
    pub q_half_power: Result<QualityFactor, MetricError>,
    /// N of the test nearest resonance.
    pub weis_fogh: f64,
    /// `K̂ = k_s/(I_t ω_r²)` with the fitted ω_r.
    pub reduced_stiffness: f64,
    /// Eq 1.25 at that N.
    pub reduced_stiffness_eq125: f64,
}

/// Summarise one resonance curve: `freqs_hz` and `gains` of its tests,
/// `wing_amplitudes` (rad) to evaluate N at the test nearest resonance.
pub fn resonance_summary(
    freqs_hz: &[f64],
    gains: &[f64],
    wing_amplitudes: &[f64],
    params: &SeriesParams,
    opts: &PeakFitOptions,
) -> Result<ResonanceSummary, MetricError> {
    crate::check_len(freqs_hz.len(), wing_amplitudes.len())?;
    let peak = resonance_peak(freqs_hz, gains, opts)?;
    let n = weis_fogh_number(
        params.inertia,
        params.drag_coefficient,
        wing_amplitudes[peak.on_resonance_index],
    );
    Ok(ResonanceSummary {
        q_half_maximum: quality_factor(freqs_hz, gains, &peak, WidthLevel::HalfMaximum),
        q_half_power: quality_factor_half_power_local(freqs_hz, gains, &peak),
        weis_fogh: n,
        reduced_stiffness: reduced_stiffness(params.stiffness, params.inertia, peak.omega_r),
        reduced_stiffness_eq125: optimal_reduced_stiffness(n),
        peak,
    })
}

/// Reduced stiffness at the kinematic-gain peak of the thesis's own series
/// model (Eq 1.2, quadratic drag, no structural damping) driven at a fixed
/// motor amplitude: `K̂ = 1 + (8/(3πN))²`, N from the wing amplitude at the
/// peak (Eq 1.6). By harmonic balance the drag's fundamental is
/// `(8/3π) Γ θ0² ω²`, a viscous term `d = 8/(3πN)` per `I_t θ0 ω²`, and
/// `G_K = K̂/|K̂ − 1 + i d|` with `θ0 = G_K φ0`; `dθ0/dω = 0` gives
/// `K̂ − 1 = d²`. Eq 1.25, `√(1 + 4/N²)`, is Bennett's condition that the
/// actuator power never turns negative (App A.5), not this peak: it lies
/// above it at every N (2.24 against 1.72 at N = 1).
pub fn gain_peak_reduced_stiffness(n: f64) -> f64 {
    let d = 8.0 / (3.0 * std::f64::consts::PI * n);
    1.0 + d * d
}

/// Frequency ratio `f_r/f_n = 1/√K̂` of that gain peak (see
/// [`gain_peak_reduced_stiffness`]): how far below the natural frequency
/// the thesis's model puts a resonance of Weis-Fogh number `n`.
pub fn gain_peak_frequency_ratio(n: f64) -> f64 {
    1.0 / gain_peak_reduced_stiffness(n).sqrt()
}

/// Goodness of the gain-peak locus [`gain_peak_reduced_stiffness`] against
/// measured `(N, K̂)` points (no fitted parameters).
pub fn gain_peak_locus_goodness(n: &[f64], khat: &[f64]) -> Result<GoodnessOfFit, MetricError> {
    let pred: Vec<f64> = n.iter().map(|&v| gain_peak_reduced_stiffness(v)).collect();
    Ok(GoodnessOfFit::new(khat, &pred, 0)?)
}

/// Goodness of Eq 1.25 `K̂ = √(1 + 4/N²)` against measured `(N, K̂)` points
/// (Fig 1.8b; the text reports R² = 0.868, RMSE = 0.22). No fitted
/// parameters.
pub fn eq125_goodness(n: &[f64], khat: &[f64]) -> Result<GoodnessOfFit, MetricError> {
    let pred: Vec<f64> = n.iter().map(|&v| optimal_reduced_stiffness(v)).collect();
    Ok(GoodnessOfFit::new(khat, &pred, 0)?)
}

/// One resonance curve's summary for the Fig 1.5 and 1.7 findings.
#[derive(Debug, Clone, PartialEq)]
pub struct CurvePoint {
    /// Configuration (spring, inertia) the curve belongs to.
    pub config: String,
    pub phi0_deg: f64,
    pub f_r_hz: f64,
    pub peak_gain: f64,
}

/// Fig 1.5: "resonant frequency decreases as motor amplitude increases" —
/// per configuration with at least two curves, the resonance of the largest
/// amplitude lies below that of the smallest, and f_r falls on average
/// (negative least-squares slope against amplitude). Returns
/// (configurations tested, configurations where it holds).
pub fn ridge_bends_to_lower_frequency(curves: &[CurvePoint]) -> (usize, usize) {
    per_config(curves, |c| {
        let (x, y): (Vec<f64>, Vec<f64>) = c.iter().map(|p| (p.phi0_deg, p.f_r_hz)).unzip();
        let first = c.first().map(|p| p.f_r_hz);
        let last = c.last().map(|p| p.f_r_hz);
        last < first && slope(&x, &y) < 0.0
    })
}

/// Fig 1.5: "peak G_K at the lowest actuation amplitudes for all
/// combinations" — per configuration, the largest peak gain is that of the
/// smallest amplitude. Returns (configurations tested, holding).
pub fn peak_gain_at_lowest_amplitude(curves: &[CurvePoint]) -> (usize, usize) {
    per_config(curves, |c| {
        let best = c
            .iter()
            .max_by(|a, b| a.peak_gain.total_cmp(&b.peak_gain))
            .map(|p| p.phi0_deg);
        best == c.first().map(|p| p.phi0_deg)
    })
}

fn per_config(curves: &[CurvePoint], test: impl Fn(&[&CurvePoint]) -> bool) -> (usize, usize) {
    let mut by: std::collections::BTreeMap<&str, Vec<&CurvePoint>> = Default::default();
    for c in curves.iter().filter(|c| c.f_r_hz.is_finite()) {
        by.entry(&c.config).or_default().push(c);
    }
    let (mut n, mut ok) = (0, 0);
    for v in by.values_mut() {
        if v.len() < 2 {
            continue;
        }
        v.sort_by(|a, b| a.phi0_deg.total_cmp(&b.phi0_deg));
        n += 1;
        if test(v) {
            ok += 1;
        }
    }
    (n, ok)
}

fn slope(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx) * (a - mx)).sum();
    sxy / sxx
}

/// Fig 1.7: distance (Hz) from a curve's resonance to the tested frequency
/// of its largest dynamic efficiency (`f`, `eta` of one curve's tests).
pub fn efficiency_peak_offset(f: &[f64], eta: &[f64], f_r_hz: f64) -> Option<f64> {
    efficiency_peak_shift(f, eta, f_r_hz).map(f64::abs)
}

/// Fig 1.7: the tested frequency of a curve's largest η minus its resonance
/// (Hz; negative when η peaks below resonance).
pub fn efficiency_peak_shift(f: &[f64], eta: &[f64], f_r_hz: f64) -> Option<f64> {
    (0..f.len())
        .filter(|&i| eta[i].is_finite())
        .max_by(|&a, &b| eta[a].total_cmp(&eta[b]))
        .map(|i| f[i] - f_r_hz)
}

#[cfg(test)]
mod finding_tests {
    use super::*;

    fn pt(config: &str, phi0: f64, f_r: f64, g: f64) -> CurvePoint {
        CurvePoint {
            config: config.into(),
            phi0_deg: phi0,
            f_r_hz: f_r,
            peak_gain: g,
        }
    }

    #[test]
    fn ridge_and_peak_gain_findings() {
        let c = vec![
            pt("A", 10.0, 3.0, 4.0),
            pt("A", 40.0, 2.6, 2.0),
            pt("A", 25.0, 2.8, 3.0),
            pt("B", 10.0, 2.0, 2.0),
            pt("B", 40.0, 2.2, 3.0), // bends up, peak gain at the largest amplitude
            pt("C", 10.0, 1.0, 1.0), // a single curve: not tested
        ];
        assert_eq!(ridge_bends_to_lower_frequency(&c), (2, 1));
        assert_eq!(peak_gain_at_lowest_amplitude(&c), (2, 1));
        assert_eq!(
            efficiency_peak_offset(&[1.0, 2.0, 3.0], &[0.2, 0.9, f64::NAN], 2.1),
            Some(0.10000000000000009)
        );
        assert_eq!(efficiency_peak_offset(&[1.0], &[f64::NAN], 2.1), None);
        assert!(
            (efficiency_peak_shift(&[1.0, 2.0, 3.0], &[0.9, 0.2, 0.1], 2.1).unwrap() + 1.1).abs()
                < 1e-12
        );
    }
}

#[cfg(test)]
mod gain_peak_tests {
    use super::*;
    use std::f64::consts::{PI, TAU};

    /// Steady wing amplitude of Eq 1.2, `I θ̈ + Γ|θ̇|θ̇ = k(φ0 sin ωt − θ)`,
    /// by RK4 from rest: the fundamental's amplitude over the last 10 cycles
    /// of 60 (an independent integrator, not the pipeline's simulation).
    fn wing_amplitude(k: f64, i: f64, gamma: f64, phi0: f64, f: f64) -> f64 {
        let w = TAU * f;
        let steps = 400;
        let h = 1.0 / (f * steps as f64);
        let acc = |t: f64, th: f64, om: f64| {
            (k * (phi0 * (w * t).sin() - th) - gamma * om.abs() * om) / i
        };
        let (mut th, mut om, mut t) = (0.0f64, 0.0f64, 0.0f64);
        let (mut s, mut c) = (0.0, 0.0);
        let (cycles, kept) = (60, 10);
        for n in 0..cycles * steps {
            let (k1, l1) = (om, acc(t, th, om));
            let (k2, l2) = (
                om + 0.5 * h * l1,
                acc(t + 0.5 * h, th + 0.5 * h * k1, om + 0.5 * h * l1),
            );
            let (k3, l3) = (
                om + 0.5 * h * l2,
                acc(t + 0.5 * h, th + 0.5 * h * k2, om + 0.5 * h * l2),
            );
            let (k4, l4) = (om + h * l3, acc(t + h, th + h * k3, om + h * l3));
            th += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
            om += h / 6.0 * (l1 + 2.0 * l2 + 2.0 * l3 + l4);
            t += h;
            if n >= (cycles - kept) * steps {
                s += th * (w * t).sin();
                c += th * (w * t).cos();
            }
        }
        2.0 * (s * s + c * c).sqrt() / (kept * steps) as f64
    }

    /// The peak of G_K over frequency (golden section) of Eq 1.2 for the
    /// thesis's Γ and two rig configurations at a small and a large motor
    /// amplitude: K̂ at the peak follows `1 + (8/(3πN))²` within 2 %, and
    /// Eq 1.25 lies above it (by more than 10 % where N < 1.5), so the
    /// model's own resonances cannot follow Eq 1.25 (Fig 1.8b).
    #[test]
    fn gain_peak_of_the_series_model_follows_harmonic_balance_not_eq_1_25() {
        let gamma = 1.07e-3;
        for (k, i, phi0_deg) in [
            (0.416f64, 10.5e-4f64, 10.0f64),
            (0.416, 10.5e-4, 55.0),
            (0.163, 23.2e-4, 25.0),
        ] {
            let phi0 = f64::to_radians(phi0_deg);
            let f_n = (k / i).sqrt() / TAU;
            let g = |f: f64| wing_amplitude(k, i, gamma, phi0, f) / phi0;
            let (mut a, mut b) = (0.5 * f_n, 1.05 * f_n);
            let r = (5f64.sqrt() - 1.0) / 2.0;
            for _ in 0..30 {
                let (x1, x2) = (b - r * (b - a), a + r * (b - a));
                if g(x1) > g(x2) {
                    b = x2;
                } else {
                    a = x1;
                }
            }
            let f_r = 0.5 * (a + b);
            let theta0 = g(f_r) * phi0;
            let n = i / (gamma * theta0);
            let khat = k / (i * (TAU * f_r).powi(2));
            let hb = gain_peak_reduced_stiffness(n);
            assert!(
                (khat / hb - 1.0).abs() < 0.02,
                "k {k} φ0 {phi0_deg}: K̂ {khat} at N {n}, harmonic balance {hb}"
            );
            let eq125 = crate::dimensionless::optimal_reduced_stiffness(n);
            assert!(
                eq125 > khat,
                "N {n}: Eq 1.25 {eq125} not above the peak {khat}"
            );
            if n < 1.5 {
                assert!(eq125 > 1.1 * khat, "N {n}: Eq 1.25 {eq125} vs peak {khat}");
            }
            assert!((gain_peak_frequency_ratio(n) - (f_r / f_n)).abs() < 0.01);
        }
        // the closed form itself: d = 8/(3πN)
        assert!(
            (gain_peak_reduced_stiffness(1.0) - (1.0 + (8.0 / (3.0 * PI)).powi(2))).abs() < 1e-15
        );
        let g = gain_peak_locus_goodness(&[1.0, 2.0], &[gain_peak_reduced_stiffness(1.0), 1.5])
            .unwrap();
        assert!(g.rmse > 0.0);
    }
}
