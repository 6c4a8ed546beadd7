//! The start-up and step experiment (E2.1): the truth of each trial's
//! portions and the noise-free observables of its calibration.
use super::{
    FINAL_MARGIN_PERIODS, FINAL_PERIODS, RISE_FRACTION, exp_rise_rate, fundamental,
    half_stroke_peaks, mean_peak, nominal, rise_time,
};
use crate::protocol::{Protocol, ProtocolError};
use crate::truth::Truth;
use crate::twins::{Ch2StepDesign, err, lookup, series};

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

/// Noise-free start-up and step portions of one configuration of the
/// Experiment 1 design on the nominal rig, its input amplitude found by the
/// E2.0 program as in the experiment.
pub fn step_pair(p: &Protocol, n: u32) -> Result<(Portion, Portion), ProtocolError> {
    let d: Ch2StepDesign = p.design()?;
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
    let d: Ch2StepDesign = p.design()?;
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
    let d: Ch2StepDesign = p.design()?;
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
