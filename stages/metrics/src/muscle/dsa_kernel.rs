//! The two-rate dSA kernel of Eq D.2, its fit to the phases 3–4 of a
//! response, and the infinite-impulse-response correction of §D.1.2 with
//! the sampled kernel of the thesis's code.

use serde::Serialize;
use springwing_signal::curve_fit::{Bound, CurveFit, curve_fit};
use springwing_signal::fits::Estimate;

use super::slow_rate;
use crate::MetricError;

/// Eq D.2 kernel `(e^(−r4 t) − e^(−r3 t)) / g0`, with g0 its peak value, so
/// the kernel peaks at 1 at t0 = ln(r3/r4)/(r3 − r4).
pub fn kernel(t: f64, r3: f64, r4: f64) -> f64 {
    let t0 = kernel_peak_time(r3, r4);
    let g0 = (-r4 * t0).exp() - (-r3 * t0).exp();
    ((-r4 * t).exp() - (-r3 * t).exp()) / g0
}

pub fn kernel_peak_time(r3: f64, r4: f64) -> f64 {
    (r3 / r4).ln() / (r3 - r4)
}

/// The two-rate fit of Eq D.2.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct KernelFit {
    pub r3: Estimate,
    pub r4: Estimate,
    /// κ = r4/r3 and t0 (kernel peak time) at the fitted values.
    pub kappa: f64,
    /// 95 % interval of κ (fitted directly, so from its own standard error).
    pub kappa_ci95: [f64; 2],
    pub t0_s: f64,
    /// Amplitudes of the falling (phase 4, `K4`) and rising (phase 3, `K3`)
    /// exponentials and the level `b` the response settles to.
    pub k4: f64,
    pub k3: f64,
    pub offset: f64,
    pub r_squared: f64,
}

/// Phases 3–4 with the rates of Eq D.2: `b + K4 e^(−r4 t) − K3 e^(−r3 t)`.
/// With `K3 = K4 = −b` this is the kernel itself; in general the level after
/// phase 4 differs from the level at the start of phase 3.
pub fn phase34(t: f64, r3: f64, r4: f64, k3: f64, k4: f64, b: f64) -> f64 {
    b + k4 * (-r4 * t).exp() - k3 * (-r3 * t).exp()
}

/// Fit the rates (r3, r4) of Eq D.2 to the phases 3–4 of a response (`t`
/// from the minimum after the stretch; `y` in any units, the pipeline gives
/// it normalised to 0 at the minimum and 1 at the peak).
///
/// The thesis obtains the kernel by dropping the phase-2 term (K2, r2) from
/// Eq D.1, leaving `K3 (1 − e^(−r3 t)) + K4 e^(−r4 t) + c`, i.e. the model of
/// [`phase34`] with free amplitudes and level: the force after phase 4 need
/// not return to the minimum it rose from (the passive stress keeps relaxing
/// under the dSA, and the recruited force need not decay fully). Fitting the
/// bare kernel, which starts and ends at the same level, fails on such a
/// trace. The rates are fitted with r4 = κ r3, κ in (0, 1).
pub fn fit_kernel(t: &[f64], y: &[f64]) -> Result<KernelFit, MetricError> {
    crate::check_len(t.len(), y.len())?;
    if t.len() < 8 {
        return Err(MetricError::TooFewPoints {
            needed: 8,
            got: t.len(),
        });
    }
    let ipk = (0..y.len()).max_by(|&a, &b| y[a].total_cmp(&y[b])).unwrap();
    let tpk = (t[ipk] - t[0]).max(1e-6);
    // Parameters (r3, κ, K3, K4, b).
    let model = |x: f64, q: &[f64]| phase34(x, q[0], q[0] * q[1], q[2], q[3], q[4]);
    let bounds = [
        Bound::positive(),
        Bound::between(1e-3, 0.999),
        Bound::positive(),
        Bound::positive(),
        Bound::FREE,
    ];
    // Starts: rate pairs placing the kernel peak near the data's peak (and a
    // factor 3 either side), the amplitudes and level by linear least squares.
    let mut starts: Vec<(f64, [f64; 5])> = Vec::new();
    for kap in [0.05, 0.2, 0.5, 0.8] {
        for scale in [1.0 / 3.0, 1.0, 3.0] {
            let r3 = (1.0f64 / kap).ln() / ((1.0 - kap) * tpk) * scale;
            let e4: Vec<f64> = t.iter().map(|&x| (-kap * r3 * x).exp()).collect();
            let e3: Vec<f64> = t.iter().map(|&x| -(-r3 * x).exp()).collect();
            let ones = vec![1.0; t.len()];
            let Ok((est, gof)) = springwing_signal::fits::regress(&[&e4, &e3, &ones], y) else {
                continue;
            };
            let floor = 1e-9 * (1.0 + est[0].value.abs() + est[1].value.abs());
            starts.push((
                gof.sse,
                [
                    r3,
                    kap,
                    est[1].value.max(floor),
                    est[0].value.max(floor),
                    est[2].value,
                ],
            ));
        }
    }
    starts.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut best: Option<CurveFit> = None;
    let mut last_err = String::new();
    for (_, p0) in starts.iter().take(4) {
        match curve_fit(&model, t, y, p0, &bounds) {
            Ok(f) => {
                if best.as_ref().is_none_or(|b| f.gof.sse < b.gof.sse) {
                    best = Some(f);
                }
            }
            Err(e) => last_err = format!("{e} from {p0:?}"),
        }
    }
    let f = best.ok_or_else(|| MetricError::Invalid(format!("Eq D.2 fit failed: {last_err}")))?;
    let (r3, kap) = (f.params[0], f.params[1]);
    let r4 = slow_rate(&f, (0, 1), t.len() - 5)?;
    let r4v = r4.value;
    Ok(KernelFit {
        r3,
        r4,
        kappa: kap.value,
        kappa_ci95: kap.ci95,
        t0_s: kernel_peak_time(r3.value, r4v),
        k3: f.params[2].value,
        k4: f.params[3].value,
        offset: f.params[4].value,
        r_squared: f.gof.r_squared,
    })
}

/// The infinite-impulse-response correction of §D.1.2: the model's dSA
/// kernel (Eq D.2, `e^(−r4 t) − e^(−r3 t)`, K3 = K4) is the muscle's response
/// to an ideal impulse of strain rate; the stretch actually imposed is a
/// rectangular strain-rate pulse of width `pulse_width_s` and the same
/// strain. Both responses are computed as the thesis's public code computes
/// its dSA force: the kernel sampled at the system rate, cut one sample after
/// it falls below 1 % of its peak, normalised to unit area (trapezoidal), and
/// applied as a plain FIR tap sum to the sampled strain rate. Each response's
/// dSA magnitude is measured as F_a is (§D.1.2): from the lowest force
/// immediately after the stretch (the last sample of the pulse; for the
/// impulse, its first) to the following peak. The factor is their ratio (the
/// thesis prints 2.29); it does not depend on the kernel's normalisation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct IirCorrection {
    pub pulse_width_s: f64,
    pub rate_hz: f64,
    pub r3: f64,
    pub r4: f64,
    /// Samples of the pulse (`round(pulse_width_s · rate_hz)`, at least 1).
    pub pulse_samples: usize,
    /// dSA magnitudes of the pulse response (as measured) and of the impulse
    /// response (IIR), per unit strain and unit kernel area.
    pub pulse_magnitude: f64,
    pub iir_magnitude: f64,
    /// `iir_magnitude / pulse_magnitude`.
    pub factor: f64,
}

/// The sampled dSA kernel of the thesis's code: `e^(−r4 t) − e^(−r3 t)` at
/// `t = k/rate_hz`, cut one sample after it first falls below 1 % of its
/// peak (after the peak), divided by its trapezoidal area.
pub fn fir_kernel(r3: f64, r4: f64, rate_hz: f64) -> Result<Vec<f64>, MetricError> {
    if !(r3 > r4 && r4 > 0.0 && rate_hz > 0.0 && r3.is_finite()) {
        return Err(MetricError::Invalid(format!(
            "dSA kernel with r3 = {r3}, r4 = {r4} at {rate_hz} Hz (needs r3 > r4 > 0)"
        )));
    }
    let dt = 1.0 / rate_hz;
    let peak = (-r4 * kernel_peak_time(r3, r4)).exp() - (-r3 * kernel_peak_time(r3, r4)).exp();
    let n_max = ((60.0 / r4) * rate_hz).ceil() as usize + 2;
    if n_max > 50_000_000 {
        return Err(MetricError::Invalid(format!(
            "dSA kernel of {n_max} taps (r4 = {r4} at {rate_hz} Hz)"
        )));
    }
    let t_pk = kernel_peak_time(r3, r4);
    let mut g = Vec::new();
    for k in 0..n_max {
        let t = k as f64 * dt;
        let v = (-r4 * t).exp() - (-r3 * t).exp();
        g.push(v);
        if t > t_pk && v < 0.01 * peak {
            break;
        }
    }
    let area: f64 = g.windows(2).map(|w| 0.5 * (w[0] + w[1]) * dt).sum();
    if !(area > 0.0) {
        return Err(MetricError::Invalid(format!(
            "dSA kernel with r3 = {r3}, r4 = {r4} has no area at {rate_hz} Hz"
        )));
    }
    Ok(g.into_iter().map(|v| v / area).collect())
}

/// [`IirCorrection`] for kernel rates `r3 > r4 > 0`, a pulse of
/// `pulse_width_s` (≥ 0) sampled at `rate_hz`.
pub fn iir_correction(
    r3: f64,
    r4: f64,
    pulse_width_s: f64,
    rate_hz: f64,
) -> Result<IirCorrection, MetricError> {
    if !(pulse_width_s >= 0.0 && pulse_width_s.is_finite()) {
        return Err(MetricError::Invalid(format!(
            "IIR correction for a {pulse_width_s} s pulse"
        )));
    }
    let g = fir_kernel(r3, r4, rate_hz)?;
    let dt = 1.0 / rate_hz;
    let n = ((pulse_width_s * rate_hz).round() as usize).max(1);
    // unit strain: the pulse is 1/(n dt) for n samples, the impulse 1/dt for one
    let len = g.len() + n;
    let pulse: Vec<f64> = (0..len)
        .map(|k| {
            let lo = k.saturating_sub(n - 1);
            (lo..=k.min(g.len() - 1)).map(|j| g[j]).sum::<f64>() / (n as f64 * dt)
        })
        .collect();
    let impulse: Vec<f64> = g.iter().map(|v| v / dt).collect();
    let magnitude = |y: &[f64], from: usize| {
        y[from..].iter().copied().fold(f64::NEG_INFINITY, f64::max) - y[from]
    };
    let (pm, im) = (magnitude(&pulse, n - 1), magnitude(&impulse, 0));
    if !(pm > 0.0) {
        return Err(MetricError::Invalid(format!(
            "the response to a {pulse_width_s} s pulse (r3 = {r3}, r4 = {r4}) does not rise after it"
        )));
    }
    Ok(IirCorrection {
        pulse_width_s,
        rate_hz,
        r3,
        r4,
        pulse_samples: n,
        pulse_magnitude: pm,
        iir_magnitude: im,
        factor: im / pm,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::muscle::tests::noise;

    #[test]
    fn kernel_fit_recovers_rates_and_t0() {
        let (r3, r4) = (123.4, 0.62 * 123.4);
        let t: Vec<f64> = (0..600).map(|i| i as f64 * 1e-4).collect();
        let y: Vec<f64> = t
            .iter()
            .enumerate()
            .map(|(i, &s)| kernel(s, r3, r4) + 0.003 * noise(i))
            .collect();
        let f = fit_kernel(&t, &y).unwrap();
        assert!((f.r3.value - r3).abs() / r3 < 0.05, "{f:?}");
        assert!((f.kappa - 0.62).abs() < 0.05, "{f:?}");
        assert!((f.t0_s - kernel_peak_time(r3, r4)).abs() < 3e-4);
        // Eq D.5: r3 = ln(1/κ) / ((1 − κ) t0).
        assert!(((1.0f64 / 0.62).ln() / (0.38 * kernel_peak_time(r3, r4)) - r3).abs() < 1e-9);
    }

    #[test]
    fn kernel_fit_when_phase_four_settles_below_the_start() {
        // Phase 3–4 of Eq D.1 without the phase-2 term, amplitudes unequal:
        // the force rises from the minimum, peaks, and settles below it.
        let (r3, kap, k3, k4) = (120.0, 0.3, 1.0, 1.5);
        let b = k3 - k4; // starts at 0
        let t: Vec<f64> = (0..1400).map(|i| i as f64 * 1e-4).collect();
        let y0: Vec<f64> = t
            .iter()
            .map(|&s| phase34(s, r3, kap * r3, k3, k4, b))
            .collect();
        let pk = y0.iter().cloned().fold(f64::MIN, f64::max);
        assert!(y0[0].abs() < 1e-12 && pk > 0.0 && *y0.last().unwrap() < 0.0);
        // normalised as the pipeline does: 0 at the minimum, 1 at the peak
        let y: Vec<f64> = y0
            .iter()
            .enumerate()
            .map(|(i, &v)| v / pk + 0.003 * noise(i))
            .collect();
        let f = fit_kernel(&t, &y).unwrap();
        assert!(f.r_squared > 0.99, "{f:?}");
        assert!((f.r3.value - r3).abs() / r3 < 0.05, "{f:?}");
        assert!((f.kappa - kap).abs() < 0.03, "{f:?}");
        assert!((f.offset - b / pk).abs() < 0.05, "{f:?}");
        assert!(f.r3.ci95[0] < r3 && r3 < f.r3.ci95[1], "{f:?}");
    }

    /// The continuous limit of [`iir_correction`], by closed form: the kernel
    /// g(t) = e^(−r4 t) − e^(−r3 t) peaks at t0 with g(t0); its response to a
    /// unit-strain rectangular pulse of width w is (G(t) − G(t − w))/w with
    /// G(t) = (1 − e^(−r4 t))/r4 − (1 − e^(−r3 t))/r3, which peaks after the
    /// pulse where g(t) = g(t − w) (bisection).
    fn iir_closed_form(r3: f64, r4: f64, w: f64) -> f64 {
        let g = |t: f64| (-r4 * t).exp() - (-r3 * t).exp();
        let big_g = |t: f64| (1.0 - (-r4 * t).exp()) / r4 - (1.0 - (-r3 * t).exp()) / r3;
        let y = |t: f64| (big_g(t) - big_g((t - w).max(0.0))) / w;
        let (mut lo, mut hi) = (w, w + 50.0 / r4);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if g(mid) - g(mid - w) > 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let t0 = kernel_peak_time(r3, r4);
        let area = 1.0 / r4 - 1.0 / r3;
        (g(t0) / area) / ((y(lo) - y(w)) / area)
    }

    #[test]
    fn iir_correction_converges_to_the_closed_form() {
        for &(r3, k, w) in &[
            (123.4, 0.62, 0.00637),
            (60.0, 0.3, 0.01),
            (300.0, 0.8, 0.004),
        ] {
            let r4 = k * r3;
            let reference = iir_closed_form(r3, r4, w);
            // a fine FIR (the pulse an exact number of samples) is the continuous response
            let fine = iir_correction(r3, r4, w, 4.0 / w * 1000.0).unwrap();
            assert_eq!(fine.pulse_samples, 4000);
            assert!(
                (fine.factor - reference).abs() < 2e-3 * reference,
                "{r3} {k} {w}: {} vs {reference}",
                fine.factor
            );
            // and the 1 % cut of the kernel does not change the peaks
            assert!(fine.iir_magnitude > fine.pulse_magnitude);
        }
    }

    #[test]
    fn iir_correction_limits() {
        let (r3, r4) = (123.4, 0.62 * 123.4);
        // a pulse of one sample is the impulse itself: no correction
        let c = iir_correction(r3, r4, 0.0, 1e4).unwrap();
        assert_eq!(c.pulse_samples, 1);
        assert!((c.factor - 1.0).abs() < 1e-12, "{c:?}");
        // a longer pulse needs a larger correction
        let a = iir_correction(r3, r4, 0.00637, 1e4).unwrap().factor;
        let b = iir_correction(r3, r4, 0.02, 1e4).unwrap().factor;
        assert!(a > 1.0 && b > a, "{a} {b}");
        // the kernel's normalisation does not enter: the factor at 10 kHz is
        // the discrete pulse's (64 samples), close to the continuous one
        let cont = iir_closed_form(r3, r4, 64e-4);
        assert!((a - cont).abs() < 0.03 * cont, "{a} vs {cont}");
        assert!(iir_correction(r3, r3, 0.01, 1e4).is_err());
        assert!(iir_correction(r3, 2.0 * r3, 0.01, 1e4).is_err());
        assert!(iir_correction(r3, r4, f64::NAN, 1e4).is_err());
        // the FIR kernel has unit trapezoidal area and ends below 1 % of its peak
        let g = fir_kernel(r3, r4, 1e4).unwrap();
        let area: f64 = g.windows(2).map(|w| 0.5 * (w[0] + w[1]) * 1e-4).sum();
        assert!((area - 1.0).abs() < 1e-12);
        let pk = g.iter().cloned().fold(0.0, f64::max);
        assert!(*g.last().unwrap() < 0.01 * pk && g[g.len() - 2] >= 0.01 * pk);
    }
}
