//! The cross-flow experiment (E2.2): the steady state of each trial, the
//! pump-on over pump-off ratios, and the noise-free observables of its
//! calibration.
use super::{Fundamental, STEADY_PERIODS, fundamental, nominal};
use crate::protocol::{Protocol, ProtocolError};
use crate::truth::Truth;
use crate::twins::{Ch2FlowDesign, err, series};

/// Periods at the very end of a cross-flow trial left out of its steady
/// state. The analysis leaves out the last half period (the zero-phase
/// filter's edge); the truth is taken over the same stretch of flapping, so
/// that both speak of the same periods where the state is not exactly
/// periodic yet.
pub const STEADY_END_MARGIN_PERIODS: f64 = 0.5;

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
