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
use std::f64::consts::TAU;

use super::{Ch2Config, Ch2FlowDesign, Named, err, lookup, series};
use crate::protocol::{Protocol, ProtocolError};
use crate::truth::Truth;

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

/// One Experiment 1 portion of a true trajectory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Portion {
    /// Fundamental amplitude of the last [`FINAL_PERIODS`] (rad).
    pub amplitude: f64,
    /// Mean half-stroke peak of the same periods (rad).
    pub final_peak: f64,
    /// t̂95 of the thesis's exponential fit, in drive periods (NaN if the
    /// fit has no rate).
    pub t95_strokes: f64,
    /// The true 95 % crossing of the envelope, in drive periods (NaN if the
    /// envelope never gets there).
    pub crossing_strokes: f64,
}

/// The start-up portion (`[0, t_step)`) and the step portion (`[t_step,
/// end)`) of a true Experiment 1 trajectory sampled at `rate_hz`.
pub fn step_portions(theta: &[f64], rate_hz: f64, f_hz: f64, t_step: f64) -> (Portion, Portion) {
    let peaks = half_stroke_peaks(theta, rate_hz);
    let end = theta.len() as f64 / rate_hz;
    let tail = FINAL_PERIODS / f_hz;
    let margin = FINAL_MARGIN_PERIODS / f_hz;
    let portion = |t0: f64, t1: f64, base: f64, base_amplitude: f64| {
        let (i0, i1) = (
            ((t1 - margin - tail) * rate_hz).round() as usize,
            (((t1 - margin) * rate_hz).round() as usize).min(theta.len()),
        );
        let amplitude = fundamental(&theta[i0..i1], rate_hz, f_hz).amplitude;
        let final_peak = mean_peak(&peaks, t1 - margin - tail, t1 - margin);
        let crossing = rise_time(&peaks, t0, base, final_peak, RISE_FRACTION)
            .map_or(f64::NAN, |t| (t - t0) * f_hz);
        // §2.3.3: peaks of the portion, θ0 its final (sine) amplitude; after
        // the step, the rise above the start-up amplitude
        let rise: Vec<(f64, f64)> = peaks
            .iter()
            .filter(|(t, _)| *t > t0 && *t < t1)
            .map(|&(t, v)| (t - t0, v - base_amplitude))
            .collect();
        let t95 = exp_rise_rate(&rise, amplitude - base_amplitude)
            .map_or(f64::NAN, |l| -(1.0 - RISE_FRACTION).ln() / l * f_hz);
        Portion {
            amplitude,
            final_peak,
            t95_strokes: t95,
            crossing_strokes: crossing,
        }
    };
    let start = portion(0.0, t_step, 0.0, 0.0);
    let step = portion(t_step, end, start.final_peak, start.amplitude);
    (start, step)
}

/// The truth of one Experiment 1 trial from its true trajectory.
pub fn step_truth(
    p: &Protocol,
    trial: &str,
    inertia_total: f64,
    theta: &[f64],
    rate_hz: f64,
    f_hz: f64,
    t_step: f64,
) -> Result<Vec<Truth>, ProtocolError> {
    let gamma = p.param("drag_coefficient_gamma")?;
    let (start, step) = step_portions(theta, rate_hz, f_hz, t_step);
    let n = |a: f64| inertia_total / (gamma * a);
    Ok(vec![
        Truth::new("t95_start_strokes", trial, start.t95_strokes),
        Truth::new("t95_step_strokes", trial, step.t95_strokes),
        Truth::new("t95_crossing_start_strokes", trial, start.crossing_strokes),
        Truth::new("t95_crossing_step_strokes", trial, step.crossing_strokes),
        Truth::new("weis_fogh_start", trial, n(start.amplitude)),
        Truth::new("weis_fogh_step", trial, n(step.amplitude)),
    ])
}

/// Periods at the very end of a cross-flow trial left out of its steady
/// state. The analysis leaves out the last half period (the zero-phase
/// filter's edge); the truth is taken over the same stretch of flapping, so
/// that both speak of the same periods where the state is not exactly
/// periodic yet.
pub const STEADY_END_MARGIN_PERIODS: f64 = 0.5;

/// Configuration `n` of a Chapter 2 design on the nominal rig, with the
/// input amplitude the E2.0 program finds for it.
fn nominal<'a>(
    p: &Protocol,
    configs: &'a [Ch2Config],
    springs: &[Named],
    inertias: &[Named],
    calibration: &super::Calibration,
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

/// Noise-free start-up and step portions of one configuration of the
/// Experiment 1 design on the nominal rig, its input amplitude found by the
/// E2.0 program as in the experiment.
pub fn step_pair(p: &Protocol, n: u32) -> Result<(Portion, Portion), ProtocolError> {
    let d: super::Ch2StepDesign = p.design()?;
    let (c, rig, phi0) = nominal(p, &d.configs, &d.springs, &d.inertias, &d.calibration, n)?;
    let rate = p.rate_hz(c.frequency_hz)?;
    let t_step = d.periods_before / c.frequency_hz;
    let drive = series::Drive {
        phi0,
        f_hz: c.frequency_hz,
        step: Some((t_step, d.step_factor)),
        jet: false,
    };
    let duration = (d.periods_before + d.periods_after) / c.frequency_hz;
    let o = series::simulate(&rig, &drive, duration, rate, None);
    Ok(step_portions(&o.wing_true, rate, c.frequency_hz, t_step))
}

/// Least-squares line `(slope, intercept)` of the noise-free start-up t̂95
/// against the noise-free start-up N (N = I_t/(Γ θ0), θ0 the portion's
/// final amplitude) over the configurations the design runs (`n_values`):
/// the Fig 2.4b fit of §2.4.1 on the nominal rig.
pub fn step_startup_line(p: &Protocol) -> Result<(f64, f64), ProtocolError> {
    let d: super::Ch2StepDesign = p.design()?;
    let gamma = p.param("drag_coefficient_gamma")?;
    let mut pts = Vec::new();
    for &n in &d.n_values {
        let c = d
            .configs
            .iter()
            .find(|c| c.n == n)
            .ok_or_else(|| err(p, "design.n_values", format!("no config for N = {n}")))?;
        let i_t = lookup(p, &d.inertias, &c.inertia, "design.configs.inertia")?;
        let (start, _) = step_pair(p, n)?;
        pts.push((i_t / (gamma * start.amplitude), start.t95_strokes));
    }
    if pts.len() < 2 {
        return Err(err(
            p,
            "design.n_values",
            "a start-up line needs at least two configurations",
        ));
    }
    let m = pts.len() as f64;
    let (mx, my) = (
        pts.iter().map(|q| q.0).sum::<f64>() / m,
        pts.iter().map(|q| q.1).sum::<f64>() / m,
    );
    let sxy: f64 = pts.iter().map(|q| (q.0 - mx) * (q.1 - my)).sum();
    let sxx: f64 = pts.iter().map(|q| (q.0 - mx).powi(2)).sum();
    let slope = sxy / sxx;
    Ok((slope, my - slope * mx))
}

/// Linearised SD of the start-up N over the repeats of configuration N = n.
/// Each repeat draws the spring's stiffness, the water's viscosity and the
/// bearing friction (`trial_*_cv`, as [`series::Rig::new`] draws them)
/// while the input amplitude stays the one the E2.0 program found on the
/// nominal rig, as in the experiment. N = I_t/(Γ θ0), so its relative SD is
/// that of the steady start-up amplitude θ0 (last 5 periods before the
/// step), from central differences of noise-free runs at ±1 % of each drawn
/// value, the three draws independent.
pub fn step_sd_n(p: &Protocol, n: u32) -> Result<f64, ProtocolError> {
    let d: super::Ch2StepDesign = p.design()?;
    let (c, rig, phi0) = nominal(p, &d.configs, &d.springs, &d.inertias, &d.calibration, n)?;
    let k_s = lookup(p, &d.springs, &c.spring, "design.configs.spring")?;
    let i_t = lookup(p, &d.inertias, &c.inertia, "design.configs.inertia")?;
    let f = c.frequency_hz;
    let rate = p.rate_hz(f)?;
    let drive = series::Drive {
        phi0,
        f_hz: f,
        step: None,
        jet: false,
    };
    let duration = d.periods_before / f;
    let amp = |r: &series::Rig| {
        series::steady_amplitude(
            &series::simulate(r, &drive, duration, rate, None),
            rate,
            f,
            5.0,
        )
    };
    let a0 = amp(&rig);
    const H: f64 = 0.01;
    // relative change of θ0 per relative change of one drawn value
    let sensitivity = |up: series::Rig, down: series::Rig| (amp(&up) - amp(&down)) / (2.0 * H * a0);
    let s_k = sensitivity(
        series::Rig::new(p, &c.spring, k_s * (1.0 + H), i_t, None)?,
        series::Rig::new(p, &c.spring, k_s * (1.0 - H), i_t, None)?,
    );
    let scaled = |key: &str, by: f64| -> Result<series::Rig, ProtocolError> {
        let mut q = p.clone();
        q.twin
            .get_mut(key)
            .ok_or_else(|| err(p, &format!("twin.{key}"), "missing twin parameter"))?
            .value *= by;
        series::Rig::new(&q, &c.spring, k_s, i_t, None)
    };
    let s_nu = sensitivity(
        scaled("water_viscosity", 1.0 + H)?,
        scaled("water_viscosity", 1.0 - H)?,
    );
    let s_f = sensitivity(
        scaled("coulomb_torque", 1.0 + H)?,
        scaled("coulomb_torque", 1.0 - H)?,
    );
    let rel = ((s_k * p.param("trial_stiffness_cv")?).powi(2)
        + (s_nu * p.param("trial_viscosity_cv")?).powi(2)
        + (s_f * p.param("trial_friction_cv")?).powi(2))
    .sqrt();
    Ok(i_t / (p.param("drag_coefficient_gamma")? * a0) * rel)
}

/// The Experiment 1 observables a calibration may target:
/// `t95_start_strokes_N<n>` and `t95_step_strokes_N<n>` (the thesis's t̂95,
/// noise free) of configuration N = n, and `t95_start_slope` (the slope of
/// [`step_startup_line`], what Eq 2.26 reports), and `sd_n_start_N<n>`
/// (the spread of N over repeats, [`step_sd_n`]: Table 2.3).
pub fn step_observe(p: &Protocol, quantity: &str) -> Result<f64, ProtocolError> {
    let parse = |prefix: &str| {
        quantity
            .strip_prefix(prefix)
            .and_then(|n| n.parse::<u32>().ok())
    };
    if quantity == "t95_start_slope" {
        Ok(step_startup_line(p)?.0)
    } else if let Some(n) = parse("t95_start_strokes_N") {
        Ok(step_pair(p, n)?.0.t95_strokes)
    } else if let Some(n) = parse("t95_step_strokes_N") {
        Ok(step_pair(p, n)?.1.t95_strokes)
    } else if let Some(n) = parse("sd_n_start_N") {
        step_sd_n(p, n)
    } else {
        Err(err(
            p,
            "calibration.targets",
            format!(
                "twin kind `ch2_step` has no observable `{quantity}` (known: t95_start_slope, t95_start_strokes_N<n>, t95_step_strokes_N<n>, sd_n_start_N<n>)"
            ),
        ))
    }
}

/// The steady state of a cross-flow trial: the fundamental of the `periods`
/// that end [`STEADY_END_MARGIN_PERIODS`] before its end.
pub fn steady_state(theta: &[f64], rate_hz: f64, f_hz: f64, periods: f64) -> Fundamental {
    let per = rate_hz / f_hz;
    let end = theta
        .len()
        .saturating_sub((STEADY_END_MARGIN_PERIODS * per).round() as usize);
    let m = (periods * per).round() as usize;
    fundamental(&theta[end.saturating_sub(m)..end], rate_hz, f_hz)
}

/// The truth of one cross-flow trial from its true trajectory.
pub fn flow_truth(
    p: &Protocol,
    trial: &str,
    theta: &[f64],
    rate_hz: f64,
    f_hz: f64,
) -> Result<Vec<Truth>, ProtocolError> {
    let d: Ch2FlowDesign = p.design()?;
    let s = steady_state(theta, rate_hz, f_hz, steady_periods(&d));
    Ok(vec![
        Truth::new("amplitude_rad", trial, s.amplitude),
        Truth::new("sine_fit_nrmse", trial, s.nrmse()),
        Truth::new("sine_fit_nrmse_free_offset", trial, s.nrmse_free_offset()),
    ])
}

fn steady_periods(d: &Ch2FlowDesign) -> f64 {
    d.steady_periods.unwrap_or(STEADY_PERIODS)
}

/// Truths that need several trials: each cross-flow configuration's
/// amplitude with the pump on over the amplitude with it off, per repeat
/// (trial `N01_r1` from `N01_on_r1` / `N01_off_r1`).
pub fn flow_ratios(values: &[Truth]) -> Vec<Truth> {
    let amp = |id: &str| {
        values
            .iter()
            .find(|t| t.quantity == "amplitude_rad" && t.trial == id)
            .map(|t| t.value)
    };
    values
        .iter()
        .filter(|t| t.quantity == "amplitude_rad" && t.trial.contains("_on_"))
        .filter_map(|on| {
            let off = amp(&on.trial.replace("_on_", "_off_"))?;
            Some(Truth::new(
                "relative_amplitude",
                on.trial.replace("_on_", "_"),
                on.value / off,
            ))
        })
        .collect()
}

/// Noise-free pump-off and pump-on steady states of one configuration of the
/// cross-flow design on the nominal rig, its input amplitude found by the
/// E2.0 program as in the experiment.
pub fn flow_pair(p: &Protocol, n: u32) -> Result<(Fundamental, Fundamental), ProtocolError> {
    let d: Ch2FlowDesign = p.design()?;
    let (c, rig, phi0) = nominal(p, &d.configs, &d.springs, &d.inertias, &d.calibration, n)?;
    let rate = p.rate_hz(c.frequency_hz)?;
    let run = |jet: bool| {
        let drive = series::Drive {
            phi0,
            f_hz: c.frequency_hz,
            step: None,
            jet,
        };
        let o = series::simulate(&rig, &drive, d.periods / c.frequency_hz, rate, None);
        steady_state(&o.wing_true, rate, c.frequency_hz, steady_periods(&d))
    };
    Ok((run(false), run(true)))
}

/// The cross-flow observables a calibration may target:
/// `relative_amplitude_N<n>` (pump on over pump off),
/// `sine_fit_nrmse_flow_N<n>` (pump on, the mean counted as error) and
/// `sine_fit_nrmse_free_offset_flow_N<n>` (pump on, the mean removed) of
/// configuration N = n.
pub fn flow_observe(p: &Protocol, quantity: &str) -> Result<f64, ProtocolError> {
    let parse = |prefix: &str| {
        quantity
            .strip_prefix(prefix)
            .and_then(|n| n.parse::<u32>().ok())
    };
    if let Some(n) = parse("relative_amplitude_N") {
        let (off, on) = flow_pair(p, n)?;
        Ok(on.amplitude / off.amplitude)
    } else if let Some(n) = parse("sine_fit_nrmse_flow_N") {
        Ok(flow_pair(p, n)?.1.nrmse())
    } else if let Some(n) = parse("sine_fit_nrmse_free_offset_flow_N") {
        Ok(flow_pair(p, n)?.1.nrmse_free_offset())
    } else {
        Err(err(
            p,
            "calibration.targets",
            format!(
                "twin kind `ch2_crossflow` has no observable `{quantity}` (known: relative_amplitude_N<n>, sine_fit_nrmse_flow_N<n>, sine_fit_nrmse_free_offset_flow_N<n>)"
            ),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fundamental_of_a_sine_with_offset_and_harmonic() {
        let (rate, f) = (1000.0, 2.0);
        let x: Vec<f64> = (0..2000)
            .map(|i| {
                let t = i as f64 / rate;
                0.7 * (TAU * f * t + 0.3).sin() + 0.05 + 0.02 * (3.0 * TAU * f * t).sin()
            })
            .collect();
        let s = fundamental(&x, rate, f);
        assert!((s.amplitude - 0.7).abs() < 1e-12);
        assert!((s.mean - 0.05).abs() < 1e-12);
        // harmonic alone: RMS 0.02/√2; with the mean: √(0.05² + 0.02²/2)
        assert!((s.rms_about_sine_and_mean - 0.02 / 2f64.sqrt()).abs() < 1e-12);
        assert!((s.rms_about_sine - (0.05f64.powi(2) + 0.0002).sqrt()).abs() < 1e-12);
        let pure: Vec<f64> = (0..1000).map(|i| (TAU * i as f64 / 500.0).sin()).collect();
        assert!(fundamental(&pure, 1000.0, 2.0).nrmse() < 1e-12);
    }

    #[test]
    fn rise_time_of_an_exponential_envelope() {
        // x = (1 − e^(−λt)) sin(ωt): half-stroke peaks near the sine's peaks;
        // the envelope reaches 95 % at −ln(0.05)/λ
        let (rate, f, lam) = (2000.0, 1.0, 0.8);
        let x: Vec<f64> = (0..(20.0 * rate) as usize)
            .map(|i| {
                let t = i as f64 / rate;
                (1.0 - (-lam * t).exp()) * (TAU * f * t).sin()
            })
            .collect();
        let peaks = half_stroke_peaks(&x, rate);
        assert_eq!(peaks.len(), 39);
        let t95 = rise_time(&peaks, 0.0, 0.0, 1.0, 0.95).unwrap();
        let exact = -(0.05f64).ln() / lam;
        // linear between half strokes: within a few percent of a stroke
        assert!((t95 - exact).abs() < 0.05, "{t95} vs {exact}");
        assert!(rise_time(&peaks, 0.0, 0.0, 2.0, 0.95).is_none());
        // a falling envelope
        let fall = [(1.0, 0.8), (2.0, 0.4), (3.0, 0.2)];
        // level 1 + 0.5 (0.2 − 1) = 0.6, halfway from (1, 0.8) to (2, 0.4)
        let t = rise_time(&fall, 0.0, 1.0, 0.2, 0.5).unwrap();
        assert!((t - 1.5).abs() < 1e-12, "{t}");
    }

    #[test]
    fn exp_rise_rate_recovers_an_exact_exponential() {
        let pts: Vec<(f64, f64)> = (1..30)
            .map(|i| {
                let t = 0.1 * i as f64;
                (t, 0.6 * (1.0 - (-1.7 * t).exp()))
            })
            .collect();
        let l = exp_rise_rate(&pts, 0.6).unwrap();
        assert!((l - 1.7).abs() < 1e-7, "{l}");
        assert!(exp_rise_rate(&pts, 0.0).is_none());
        assert!(exp_rise_rate(&[(0.0, 0.1)], 0.6).is_none());
    }

    /// The truth of a trajectory whose envelope is exactly exponential in
    /// both portions is the exponential's own t95, to within what half
    /// strokes of a sine can resolve; the crossing agrees with it there.
    #[test]
    fn step_portions_of_exponential_envelopes() {
        let (rate, f, t_step) = (2000.0, 1.5, 10.0);
        let (a0, a1, l0, l1) = (0.5, 0.75, 1.2, 0.8);
        let x: Vec<f64> = (0..(2.0 * t_step * rate) as usize)
            .map(|i| {
                let t = i as f64 / rate;
                let env = if t < t_step {
                    a0 * (1.0 - (-l0 * t).exp())
                } else {
                    let a = a0 * (1.0 - (-l0 * t_step).exp());
                    a + (a1 - a) * (1.0 - (-l1 * (t - t_step)).exp())
                };
                env * (TAU * f * t).sin()
            })
            .collect();
        let (start, step) = step_portions(&x, rate, f, t_step);
        let want = |l: f64| -(0.05f64).ln() / l * f;
        assert!(
            (start.t95_strokes / want(l0) - 1.0).abs() < 0.02,
            "{start:?}"
        );
        assert!((step.t95_strokes / want(l1) - 1.0).abs() < 0.02, "{step:?}");
        assert!((start.crossing_strokes - want(l0)).abs() < 0.5, "{start:?}");
        assert!((step.crossing_strokes - want(l1)).abs() < 0.5, "{step:?}");
    }

    /// §2.3.2: "we require the forcing frequency be at the resonant
    /// frequency, defined by Eq. A.15", ω_r² = ω_n²/√(1 + 4/N²). Every
    /// configuration both Chapter 2 protocols run must be driven there (to
    /// the two decimals Table 2.2 prints), with θ0 = I/(ΓN) (to its one).
    #[test]
    fn every_configuration_is_driven_at_its_series_resonance() {
        for name in ["ch2_step", "ch2_crossflow"] {
            let f = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join(format!("../../data/protocols/{name}.toml"));
            let p = crate::load_protocol(&f, crate::Profile::Full).unwrap();
            let (springs, inertias, configs) = if name == "ch2_crossflow" {
                let d: Ch2FlowDesign = p.design().unwrap();
                (d.springs, d.inertias, d.configs)
            } else {
                let d: super::super::Ch2StepDesign = p.design().unwrap();
                (d.springs, d.inertias, d.configs)
            };
            let gamma = p.param("drag_coefficient_gamma").unwrap();
            assert_eq!(configs.len(), 10);
            for c in &configs {
                let k = lookup(&p, &springs, &c.spring, "s").unwrap();
                let i = lookup(&p, &inertias, &c.inertia, "i").unwrap();
                let n = f64::from(c.n);
                let f_r = (k / i).sqrt() / (1.0 + 4.0 / (n * n)).powf(0.25) / TAU;
                assert!(
                    (f_r - c.frequency_hz).abs() < 0.011,
                    "{name} N = {n}: {}+{} resonates at {f_r:.3} Hz, driven at {}",
                    c.spring,
                    c.inertia,
                    c.frequency_hz
                );
                // N = 7's printed 36.8° is N = 6.93 (Table 2.3: 6.9)
                let theta0 = (i / (gamma * n)).to_degrees();
                let tol = if c.n == 7 { 0.5 } else { 0.15 };
                assert!(
                    (theta0 - c.amplitude_deg).abs() < tol,
                    "{name} N = {n}: θ0 {theta0:.2}"
                );
            }
        }
    }

    /// The Experiment 1 observables parse their configuration and refuse
    /// what they do not know.
    #[test]
    fn step_observables() {
        let f = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../data/protocols/ch2_step.toml");
        let p = crate::load_protocol(&f, crate::Profile::Full).unwrap();
        let (start, step) = step_pair(&p, 2).unwrap();
        assert_eq!(
            step_observe(&p, "t95_start_strokes_N2").unwrap(),
            start.t95_strokes
        );
        assert_eq!(
            step_observe(&p, "t95_step_strokes_N2").unwrap(),
            step.t95_strokes
        );
        // a low-N system is at full amplitude within a few strokes
        assert!(
            start.t95_strokes > 0.0 && start.t95_strokes < 3.0,
            "{start:?}"
        );
        assert!(step_observe(&p, "t95_start_strokes_N11").is_err());
        assert!(step_observe(&p, "rise").is_err());
    }

    /// The linearised spread of N is the spread the twin's own trial draws
    /// give: a Monte Carlo of repeats (each rig drawn as a trial draws it,
    /// the nominal E2.0 input kept) at N = 10 agrees with it, it grows with
    /// the stiffness CV in proportion when the stiffness draw dominates, and
    /// it vanishes without draws.
    #[test]
    fn spread_of_n_is_the_spread_of_the_trial_draws() {
        let f = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../data/protocols/ch2_step.toml");
        let p = crate::load_protocol(&f, crate::Profile::Full).unwrap();
        let sd = step_sd_n(&p, 10).unwrap();
        assert_eq!(step_observe(&p, "sd_n_start_N10").unwrap(), sd);
        let d: super::super::Ch2StepDesign = p.design().unwrap();
        let (c, _, phi0) =
            nominal(&p, &d.configs, &d.springs, &d.inertias, &d.calibration, 10).unwrap();
        let k_s = lookup(&p, &d.springs, &c.spring, "k").unwrap();
        let i_t = lookup(&p, &d.inertias, &c.inertia, "i").unwrap();
        let gamma = p.param("drag_coefficient_gamma").unwrap();
        let f_hz = c.frequency_hz;
        let rate = p.rate_hz(f_hz).unwrap();
        let drive = series::Drive {
            phi0,
            f_hz,
            step: None,
            jet: false,
        };
        let mut rng = crate::rng::Rng::from_seed(11);
        let ns: Vec<f64> = (0..24)
            .map(|_| {
                let rig = series::Rig::new(&p, &c.spring, k_s, i_t, Some(&mut rng)).unwrap();
                let o = series::simulate(&rig, &drive, d.periods_before / f_hz, rate, None);
                i_t / (gamma * series::steady_amplitude(&o, rate, f_hz, 5.0))
            })
            .collect();
        let m = ns.iter().sum::<f64>() / ns.len() as f64;
        let mc = (ns.iter().map(|n| (n - m).powi(2)).sum::<f64>() / (ns.len() - 1) as f64).sqrt();
        // 24 repeats estimate an SD to about ±15 % (1 SD)
        assert!(
            (mc / sd - 1.0).abs() < 0.45,
            "Monte Carlo {mc} vs linearised {sd}"
        );
        let with = |key: &str, v: f64| {
            let mut q = p.clone();
            q.twin.get_mut(key).unwrap().value = v;
            q
        };
        let cv = p.param("trial_stiffness_cv").unwrap();
        let twice = step_sd_n(&with("trial_stiffness_cv", 2.0 * cv), 10).unwrap();
        assert!((twice / sd - 2.0).abs() < 0.05, "{twice} vs 2 x {sd}");
        let none = with("trial_stiffness_cv", 0.0);
        let none = with_all(
            &none,
            &[("trial_viscosity_cv", 0.0), ("trial_friction_cv", 0.0)],
        );
        assert_eq!(step_sd_n(&none, 10).unwrap(), 0.0);
        assert!(step_observe(&p, "sd_n_start_N11").is_err());
    }

    fn with_all(p: &Protocol, values: &[(&str, f64)]) -> Protocol {
        let mut q = p.clone();
        for (k, v) in values {
            q.twin.get_mut(*k).unwrap().value = *v;
        }
        q
    }

    /// The start-up slope observable is the least-squares line through the
    /// configurations' own noise-free (N, t̂95), computed here independently
    /// from two configurations (a line through two points is exact), and the
    /// higher-N system takes longer (§2.4.1).
    #[test]
    fn startup_slope_is_the_line_through_the_configurations() {
        let f = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../data/protocols/ch2_step.toml");
        let mut p = crate::load_protocol(&f, crate::Profile::Full).unwrap();
        let mut d: super::super::Ch2StepDesign = p.design().unwrap();
        d.n_values = vec![2, 8];
        p.design.insert(
            "n_values".into(),
            toml::Value::Array(vec![toml::Value::Integer(2), toml::Value::Integer(8)]),
        );
        let gamma = p.param("drag_coefficient_gamma").unwrap();
        let point = |n: u32| {
            let c = d.configs.iter().find(|c| c.n == n).unwrap();
            let i = lookup(&p, &d.inertias, &c.inertia, "i").unwrap();
            let (start, _) = step_pair(&p, n).unwrap();
            (i / (gamma * start.amplitude), start.t95_strokes)
        };
        let (a, b) = (point(2), point(8));
        let want = (b.1 - a.1) / (b.0 - a.0);
        let (slope, intercept) = step_startup_line(&p).unwrap();
        assert!(
            (slope - want).abs() < 1e-9 * want.abs(),
            "{slope} vs {want}"
        );
        assert!((intercept - (a.1 - want * a.0)).abs() < 1e-9, "{intercept}");
        assert!(slope > 0.0, "{slope}");
        assert_eq!(step_observe(&p, "t95_start_slope").unwrap(), slope);
        // one configuration has no line
        p.design.insert(
            "n_values".into(),
            toml::Value::Array(vec![toml::Value::Integer(2)]),
        );
        assert!(step_startup_line(&p).is_err());
    }

    /// The cross-flow error observables are the pump-on steady state's, and
    /// removing the mean can only lower the RMS about the fundamental.
    #[test]
    fn flow_error_observables() {
        let f = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../data/protocols/ch2_crossflow.toml");
        let p = crate::load_protocol(&f, crate::Profile::Full).unwrap();
        let (off, on) = flow_pair(&p, 2).unwrap();
        let free = flow_observe(&p, "sine_fit_nrmse_free_offset_flow_N2").unwrap();
        let with_mean = flow_observe(&p, "sine_fit_nrmse_flow_N2").unwrap();
        assert_eq!(free, on.nrmse_free_offset());
        assert_eq!(with_mean, on.nrmse());
        assert!(free <= with_mean, "{free} {with_mean}");
        // the jet makes the strokes less sinusoidal than without it
        assert!(free > off.nrmse_free_offset(), "{free} vs {off:?}");
        assert!(flow_observe(&p, "sine_fit_nrmse_free_offset_flow_N11").is_err());
    }

    #[test]
    fn flow_ratios_pair_pump_states() {
        let v = vec![
            Truth::new("amplitude_rad", "N01_off_r1", 0.5),
            Truth::new("amplitude_rad", "N01_on_r1", 0.4),
            Truth::new("amplitude_rad", "N02_on_r1", 0.4),
        ];
        let r = flow_ratios(&v);
        assert_eq!(r, vec![Truth::new("relative_amplitude", "N01_r1", 0.8)]);
    }
}
