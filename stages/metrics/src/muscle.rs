//! Hawkmoth flight-muscle physiology (Ch4 §4.3, App D.1.2) and the Molloy
//! stretch-hold fits (App C.1): stress normalised to tetanus, the phases of a
//! stretch-hold-release-hold trial, the dSA magnitude F_a and its delay, the
//! sum-of-exponentials fit (Eq D.1 = Eq C.1), the two-rate kernel fit
//! (Eq D.2), the infinite-impulse-response correction (§D.1.2) and the
//! asynchronous force ratio (Eq D.11).
//!
//! Definitions used (the text gives them in words):
//! - Phases from the length record: the stretch starts where the length first
//!   exceeds 2 % of its maximum and ends where it first reaches 98 %; the
//!   release starts where it last is at 98 % and ends where it falls below 2 %.
//! - Tetanic stress: mean stress over the `tetanus_window` seconds before the
//!   stretch (constant activation at 0 % strain).
//! - F_a: "the difference between the lowest force immediately following
//!   stretch to the peak force during the plateau": lowest force in the first
//!   `min_search` seconds after the phase-1 peak (a maximum in the first third
//!   of that window after the end of the stretch, else the end of the
//!   stretch), then the highest force
//!   after it until the release; the delay is from the end of the stretch to
//!   that peak.
//! - Eq D.1 parameters `[K2, r2, K3, r3, K4, r4, c]`, fitted with r4 written
//!   as κ r3 so κ can be bounded (§C.1.2: κ < 0.5 for Molloy's curves).

use serde::Serialize;
use springwing_signal::curve_fit::CurveFit;
use springwing_signal::fits::Estimate;

use crate::MetricError;

mod dsa_kernel;
pub mod isometric;
pub mod population;
pub mod reduced_kernel;
mod sum_exp;
pub mod trial;
pub mod work_loop;

pub use dsa_kernel::{
    IirCorrection, KernelFit, fir_kernel, fit_kernel, iir_correction, kernel, kernel_peak_time,
    phase34,
};
pub use population::MothFits;
pub use sum_exp::{
    SumExpFit, SumExpOptions, dsa_magnitude, fit_sum_of_exponentials, sum_of_exponentials,
};

/// Sample indices of the phases of a stretch-hold-release-hold trial.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Phases {
    pub stretch_start: usize,
    pub stretch_end: usize,
    pub release_start: usize,
    pub release_end: usize,
}

/// Phases from the length change (lengthening positive).
pub fn phases(length: &[f64]) -> Result<Phases, MetricError> {
    let max = length.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if !(max > 0.0) {
        return Err(MetricError::Invalid(
            "no stretch in the length record".into(),
        ));
    }
    let lo = 0.02 * max;
    let hi = 0.98 * max;
    let find = |from: usize, f: &dyn Fn(f64) -> bool| (from..length.len()).find(|&i| f(length[i]));
    let stretch_start = find(0, &|v| v > lo).ok_or(MetricError::Invalid("stretch start".into()))?;
    let stretch_end =
        find(stretch_start, &|v| v >= hi).ok_or(MetricError::Invalid("stretch end".into()))?;
    let release_start = (stretch_end..length.len())
        .rev()
        .find(|&i| length[i] >= hi)
        .unwrap();
    let release_end = find(release_start, &|v| v < lo).ok_or(MetricError::Invalid(
        "the muscle is not returned to rest length".into(),
    ))?;
    if release_start <= stretch_end + 2 {
        return Err(MetricError::Invalid("no hold after the stretch".into()));
    }
    Ok(Phases {
        stretch_start,
        stretch_end,
        release_start,
        release_end,
    })
}

/// The dSA response of one trial, in the units of the force signal given.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DsaResponse {
    /// Mean over the window before the stretch (tetanic level).
    pub tetanus: f64,
    /// Lowest force just after the stretch.
    pub minimum: f64,
    /// Peak force during the hold, after the minimum.
    pub peak: f64,
    /// F_a = peak − minimum.
    pub f_a: f64,
    /// Time from the end of the stretch to the peak (s).
    pub delay_s: f64,
    /// Time from the end of the stretch to the minimum (s).
    pub t_min_s: f64,
    /// Sample indices of the minimum and the peak.
    pub i_min: usize,
    pub i_peak: usize,
}

/// F_a, its delay and the tetanic level of a (filtered) force record. The
/// tetanic window of `tetanus_window` seconds ends `guard` seconds before the
/// stretch starts (a centred average of the force over one stimulation
/// period mixes the stretch's phase-1 rise into the half period before it).
pub fn dsa_response(
    t: &[f64],
    force: &[f64],
    ph: &Phases,
    tetanus_window: f64,
    guard: f64,
    min_search: f64,
) -> Result<DsaResponse, MetricError> {
    crate::check_len(t.len(), force.len())?;
    let t_s = t[ph.stretch_start];
    let b = t
        .partition_point(|&v| v < t_s - guard.max(0.0))
        .min(ph.stretch_start);
    let a = t.partition_point(|&v| v < t_s - guard.max(0.0) - tetanus_window);
    if b <= a + 1 {
        return Err(MetricError::Invalid("no record before the stretch".into()));
    }
    let tetanus = force[a..b].iter().sum::<f64>() / (b - a) as f64;
    let t_e = t[ph.stretch_end];
    // A filtered (period-averaged) force still climbs to its phase-1 peak
    // after the end of the stretch: the minimum is searched after that peak,
    // else the smoothed phase-1 rise itself would count as the delayed rise.
    // (the first third of the search window holds that peak; a force still
    // rising at its end has no phase-1 peak after the stretch)
    let w = t
        .partition_point(|&v| v < t_e + min_search / 3.0)
        .clamp(ph.stretch_end + 1, ph.release_start);
    let top = (ph.stretch_end..w)
        .max_by(|&i, &j| force[i].total_cmp(&force[j]))
        .unwrap();
    let p1 = if top + 1 < w { top } else { ph.stretch_end };
    let m_end = t
        .partition_point(|&v| v < t[p1] + min_search)
        .clamp(p1 + 1, ph.release_start);
    let imin = (p1..m_end)
        .min_by(|&i, &j| force[i].total_cmp(&force[j]))
        .unwrap();
    let ipk = (imin..ph.release_start)
        .max_by(|&i, &j| force[i].total_cmp(&force[j]))
        .unwrap();
    Ok(DsaResponse {
        tetanus,
        minimum: force[imin],
        peak: force[ipk],
        f_a: force[ipk] - force[imin],
        delay_s: t[ipk] - t_e,
        t_min_s: t[imin] - t_e,
        i_min: imin,
        i_peak: ipk,
    })
}

/// r4 = κ r3 of a fit with r3 and κ at `(i, j)` of its parameters, its
/// standard error by the delta method from their covariance and its 95 %
/// interval with `dof` degrees of freedom.
fn slow_rate(f: &CurveFit, (i, j): (usize, usize), dof: usize) -> Result<Estimate, MetricError> {
    let (r3, kap) = (f.params[i], f.params[j]);
    let value = r3.value * kap.value;
    let se = f.covariance.as_ref().map_or(f64::NAN, |c| {
        (kap.value.powi(2) * c[i][i]
            + r3.value.powi(2) * c[j][j]
            + 2.0 * r3.value * kap.value * c[i][j])
            .max(0.0)
            .sqrt()
    });
    let tq = springwing_signal::fits::t_quantile(0.95, dof)?;
    Ok(Estimate {
        value,
        se,
        ci95: [value - tq * se, value + tq * se],
    })
}

/// Eq D.11: the asynchronous share of total force F_a/(F_a + F_tet).
pub fn async_force_ratio(f_a: f64, f_tet: f64) -> f64 {
    f_a / (f_a + f_tet)
}

#[cfg(test)]
mod tests {
    use super::*;

    pub(super) fn noise(i: usize) -> f64 {
        ((i as f64 * 12.9898).sin() * 43758.5453).rem_euclid(1.0) - 0.5
    }

    #[test]
    fn phases_and_dsa_of_a_synthetic_trial() {
        let fs = 10_000.0;
        let t: Vec<f64> = (0..6000).map(|i| i as f64 / fs).collect();
        let ramp = 0.00637;
        let len: Vec<f64> = t
            .iter()
            .map(|&s| {
                let x = if s < 0.2 {
                    0.0
                } else if s < 0.2 + ramp {
                    (s - 0.2) / ramp
                } else if s < 0.35 + ramp {
                    1.0
                } else if s < 0.35 + 2.0 * ramp {
                    1.0 - (s - 0.35 - ramp) / ramp
                } else {
                    0.0
                };
                x * 1e-3
            })
            .collect();
        let ph = phases(&len).unwrap();
        assert!((t[ph.stretch_end] - (0.2 + ramp)).abs() < 2e-4);
        let te = t[ph.stretch_end];
        // Tetanus 1.0; after stretch: drop to 0.8 then a dSA bump of 0.2 peaking 20 ms later.
        let force: Vec<f64> = t
            .iter()
            .map(|&s| {
                if s < te {
                    1.0
                } else {
                    0.8 + 0.2 * kernel(s - te, 100.0, 60.0)
                }
            })
            .collect();
        let d = dsa_response(&t, &force, &ph, 0.05, 0.0, 0.01).unwrap();
        assert!((d.tetanus - 1.0).abs() < 1e-12);
        assert!((d.f_a - 0.2).abs() < 1e-3, "{d:?}");
        assert!((d.delay_s - kernel_peak_time(100.0, 60.0)).abs() < 2e-4);
        assert!((async_force_ratio(d.f_a, d.tetanus) - 0.2 / 1.2).abs() < 1e-3);
        assert!(phases(&[0.0; 10]).is_err());
    }

    #[test]
    fn the_tetanic_window_stops_short_of_the_averaged_stretch() {
        // a force of 1 that steps to 2 when the stretch starts, averaged over
        // one 150 Hz period (67 samples at 10 kHz), as the trial analysis does
        let fs = 10_000.0;
        let t: Vec<f64> = (0..3000).map(|i| i as f64 / fs).collect();
        let len: Vec<f64> = t
            .iter()
            .map(|&s| ((s - 0.2) / 0.005).clamp(0.0, 1.0) * (s < 0.25) as u8 as f64)
            .collect();
        let ph = phases(&len).unwrap();
        let raw: Vec<f64> = (0..t.len())
            .map(|i| if i >= ph.stretch_start { 2.0 } else { 1.0 })
            .collect();
        let avg = springwing_signal::moving_average::moving_average(&raw, 67).unwrap();
        let guarded = dsa_response(&t, &avg, &ph, 0.02, 1.0 / 150.0, 0.01).unwrap();
        assert!((guarded.tetanus - 1.0).abs() < 1e-12, "{guarded:?}");
        // without the guard the averaged step leaks into the tetanic level
        let bare = dsa_response(&t, &avg, &ph, 0.02, 0.0, 0.01).unwrap();
        assert!(bare.tetanus > 1.01, "{bare:?}");
    }
}
