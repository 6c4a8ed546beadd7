//! What the series-elastic twin knows about the Chapter 2 experiments (E2.1
//! start-up and step, E2.2 cross-flow), and the noise-free observables of
//! the cross-flow calibration.
//!
//! Every true value comes from the trial's own wing trajectory as the twin
//! integrated it (its physics with the trial's rig, before the encoders and
//! the DAQ), with the thesis's definitions (§2.3.3–2.3.4):
//! * amplitude θ0: the fundamental at the drive frequency over whole drive
//!   periods (what a sine fit converges to on a periodic record);
//! * N = I_t/(Γ θ0), Γ the thesis's drag coefficient (Eq 2.1);
//! * t̂95 (the thesis's estimand, §2.3.3): the half-stroke peaks of |θ| of
//!   the portion fitted by least squares with θ0(1 − e^(−λt)), θ0 the
//!   fundamental amplitude of the portion's last 5 periods but the last half
//!   (the analysis's window, see [`FINAL_MARGIN_PERIODS`]; for the step
//!   portion, the rise above the start-up amplitude), and t̂95 = −ln(0.05) f/λ
//!   in drive periods. This is what the analysis estimates, so it is the
//!   truth; it is evaluated on the true trajectory (no encoder, no DAQ, no
//!   filter), so whatever the exponential does not capture of the twin's
//!   envelope is part of the estimand, not an error of the estimate;
//! * the true 95 % crossing (`t95_crossing_*`): the time at which the
//!   half-stroke envelope (linear between half strokes) first gets 95 % of
//!   the way from its value at the start of the portion to its final value
//!   (the mean half-stroke peak of the last 5 periods). It is what t̂95 means
//!   physically, kept beside it to show how far the exponential model is
//!   from the twin's envelope (no analysis estimates it);
//! * normalised sine-fit error: RMS of the trajectory about its fundamental,
//!   over the fundamental's amplitude, with the mean counted as error (a sine
//!   without offset, MATLAB's `sin1`) or removed (`_free_offset`).
//!
//! The start-up and step experiment is in [`step`], the cross-flow one in
//! [`crossflow`]; this module holds what both measure on a trajectory.
use std::f64::consts::TAU;

use super::{Calibration, Ch2Config, Named, err, lookup, series};
use crate::protocol::{Protocol, ProtocolError};

pub mod crossflow;
pub mod step;
#[cfg(test)]
mod tests;

pub use crossflow::*;
pub use step::*;

/// Periods at the end of each Experiment 1 portion that give its final
/// amplitude (§2.3.3: "the last 5 periods").
pub const FINAL_PERIODS: f64 = 5.0;
/// The final-amplitude periods end this far (periods) before the portion's
/// end: the analysis keeps the zero-phase filter's edge at the end of the
/// record out of them, and the truth is taken over the same periods.
pub const FINAL_MARGIN_PERIODS: f64 = 0.5;
/// Periods at the end of a cross-flow trial taken as its steady state.
pub const STEADY_PERIODS: f64 = 10.0;
/// Fraction of the final amplitude that defines t̂95.
pub const RISE_FRACTION: f64 = 0.95;

/// The fundamental of a uniformly sampled record spanning whole periods.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fundamental {
    /// Zero-to-peak amplitude of the drive-frequency component.
    pub amplitude: f64,
    /// Mean of the record.
    pub mean: f64,
    /// RMS about the fundamental alone (the mean counted as error).
    pub rms_about_sine: f64,
    /// RMS about the fundamental plus the mean.
    pub rms_about_sine_and_mean: f64,
}

impl Fundamental {
    /// Normalised sine-fit error without an offset in the sine.
    pub fn nrmse(&self) -> f64 {
        self.rms_about_sine / self.amplitude
    }
    /// Normalised sine-fit error with a free offset.
    pub fn nrmse_free_offset(&self) -> f64 {
        self.rms_about_sine_and_mean / self.amplitude
    }
}

/// Fourier projection of `x` (sample `i` at `i/rate_hz`) on the drive
/// frequency; exact when `x` spans whole periods of `f_hz`.
pub fn fundamental(x: &[f64], rate_hz: f64, f_hz: f64) -> Fundamental {
    let n = x.len() as f64;
    let w = TAU * f_hz / rate_hz;
    let (mut a, mut b, mut m) = (0.0, 0.0, 0.0);
    for (i, &v) in x.iter().enumerate() {
        let (s, c) = (w * i as f64).sin_cos();
        a += v * s;
        b += v * c;
        m += v;
    }
    let (a, b, m) = (2.0 * a / n, 2.0 * b / n, m / n);
    let (mut e0, mut e1) = (0.0, 0.0);
    for (i, &v) in x.iter().enumerate() {
        let (s, c) = (w * i as f64).sin_cos();
        let r = v - a * s - b * c;
        e0 += r * r;
        e1 += (r - m) * (r - m);
    }
    Fundamental {
        amplitude: a.hypot(b),
        mean: m,
        rms_about_sine: (e0 / n).sqrt(),
        rms_about_sine_and_mean: (e1 / n).sqrt(),
    }
}

/// The half strokes of a trajectory: for each run of samples between sign
/// changes, the time (s, sample `i` at `i/rate_hz`) and value of its largest
/// |x|. The last run is left out (the record may end inside it).
pub fn half_stroke_peaks(x: &[f64], rate_hz: f64) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let (mut best, mut at) = (0.0f64, 0usize);
    for i in 0..x.len() {
        if i > 0 && (x[i] < 0.0) != (x[i - 1] < 0.0) {
            out.push((at as f64 / rate_hz, best));
            best = 0.0;
        }
        if x[i].abs() > best {
            best = x[i].abs();
            at = i;
        }
    }
    out
}

/// First time the envelope through `(t0, base)` and then the `peaks` (times
/// after `t0`, linear in between) reaches `base + p (fin − base)`; `None`
/// if it never does.
pub fn rise_time(peaks: &[(f64, f64)], t0: f64, base: f64, fin: f64, p: f64) -> Option<f64> {
    let level = base + p * (fin - base);
    let rising = fin > base;
    let reached = |v: f64| if rising { v >= level } else { v <= level };
    let mut prev = (t0, base);
    for &(t, v) in peaks.iter().filter(|(t, _)| *t > t0) {
        if reached(v) {
            let s = (level - prev.1) / (v - prev.1);
            return Some(prev.0 + s.clamp(0.0, 1.0) * (t - prev.0));
        }
        prev = (t, v);
    }
    None
}

/// Least-squares rate λ (1/s) of `y = θ0 (1 − e^(−λt))` through the points
/// `(t, y)` with θ0 held: a scan over log λ, then golden-section refinement
/// (S(λ) is smooth and, for a rising envelope, has one minimum in the
/// bracket). Independent of the analysis's Gauss-Newton fit on purpose.
/// `None` without a point at t > 0 or if θ0 is not positive.
pub fn exp_rise_rate(points: &[(f64, f64)], theta0: f64) -> Option<f64> {
    if !(theta0 > 0.0) || !points.iter().any(|p| p.0 > 0.0) {
        return None;
    }
    let cost = |ln_l: f64| {
        let l = ln_l.exp();
        points
            .iter()
            .map(|&(t, y)| (y - theta0 * (1.0 - (-l * t).exp())).powi(2))
            .sum::<f64>()
    };
    // λ from 1e-3 to 1e4 per second: t̂95 from ~3e-4 s to ~50 min
    let (lo, hi, steps) = ((1e-3f64).ln(), (1e4f64).ln(), 400);
    let at = |k: usize| lo + (hi - lo) * k as f64 / steps as f64;
    let best = (0..=steps)
        .min_by(|&a, &b| cost(at(a)).total_cmp(&cost(at(b))))
        .unwrap_or(0);
    let (mut a, mut b) = (at(best.saturating_sub(1)), at((best + 1).min(steps)));
    let g = (5f64.sqrt() - 1.0) / 2.0;
    for _ in 0..100 {
        let (c, d) = (b - g * (b - a), a + g * (b - a));
        if cost(c) < cost(d) {
            b = d;
        } else {
            a = c;
        }
    }
    Some((0.5 * (a + b)).exp())
}

/// Mean half-stroke peak over `[from, to)` seconds.
fn mean_peak(peaks: &[(f64, f64)], from: f64, to: f64) -> f64 {
    let v: Vec<f64> = peaks
        .iter()
        .filter(|(t, _)| *t >= from && *t < to)
        .map(|p| p.1)
        .collect();
    v.iter().sum::<f64>() / v.len() as f64
}

/// Configuration `n` of a Chapter 2 design on the nominal rig, with the
/// input amplitude the E2.0 program finds for it.
fn nominal<'a>(
    p: &Protocol,
    configs: &'a [Ch2Config],
    springs: &[Named],
    inertias: &[Named],
    calibration: &Calibration,
    n: u32,
) -> Result<(&'a Ch2Config, series::Rig, f64), ProtocolError> {
    let c = configs
        .iter()
        .find(|c| c.n == n)
        .ok_or_else(|| err(p, "design.configs", format!("no config for N = {n}")))?;
    let k_s = lookup(p, springs, &c.spring, "design.configs.spring")?;
    let i_t = lookup(p, inertias, &c.inertia, "design.configs.inertia")?;
    let rig = series::Rig::new(p, &c.spring, k_s, i_t, None)?;
    let (phi0, _, _) = series::calibrate(
        &rig,
        c.frequency_hz,
        c.amplitude_deg.to_radians(),
        calibration.periods,
        calibration.tolerance_deg.to_radians(),
        calibration.max_iterations,
    );
    Ok((c, rig, phi0))
}
