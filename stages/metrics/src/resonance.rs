//! Kinematic gain, resonance peak and quality factor (§1.3.3).

use serde::{Deserialize, Serialize};
use springwing_signal::fits::{Polynomial, polyfit, regress};

use crate::{MetricError, check_len};

/// Kinematic gain `G_K = θ0/φ0` (Eq 1.15; wing amplitude over motor amplitude).
pub fn kinematic_gain(theta0: f64, phi0: f64) -> f64 {
    theta0 / phi0
}

/// Settings of the resonance-peak fit; defaults are the thesis's.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PeakFitOptions {
    /// Number of tested frequencies nearest the measured peak to fit (12).
    pub n_points: usize,
    /// Polynomial degree (5).
    pub degree: usize,
}

impl Default for PeakFitOptions {
    fn default() -> Self {
        Self {
            n_points: 12,
            degree: 5,
        }
    }
}

/// Resonance of one gain-vs-frequency curve (one configuration and motor
/// amplitude).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ResonancePeak {
    /// Resonant frequency: abscissa of the polynomial maximum (Hz).
    pub f_r_hz: f64,
    /// 2π f_r (rad/s).
    pub omega_r: f64,
    /// Peak gain: the polynomial maximum.
    pub peak_gain: f64,
    /// Index (into the input slices) of the largest measured gain.
    pub measured_peak_index: usize,
    /// Indices (into the input slices) of the points fitted, by frequency.
    pub fitted_indices: Vec<usize>,
    /// Frequency span of the fitted points (Hz).
    pub fit_range_hz: [f64; 2],
    /// True if the polynomial maximum lies on the edge of the fitted span
    /// (peak not bracketed: the resonance may be outside the tested range).
    pub at_fit_edge: bool,
    /// R² of the polynomial on the fitted points.
    pub fit_r_squared: f64,
    /// The polynomial itself.
    pub poly: Polynomial,
    /// Index of the tested frequency nearest f_r ("on resonance", §1.3.3).
    pub on_resonance_index: usize,
}

/// Fit a degree-`degree` polynomial to the `n_points` tested frequencies
/// nearest (in frequency) the largest measured gain and take its maximum over
/// the fitted span as the resonance.
pub fn resonance_peak(
    freqs_hz: &[f64],
    gains: &[f64],
    opts: &PeakFitOptions,
) -> Result<ResonancePeak, MetricError> {
    check_len(freqs_hz.len(), gains.len())?;
    let n = freqs_hz.len();
    let needed = opts.n_points.max(opts.degree + 1);
    if n < needed {
        return Err(MetricError::TooFewPoints { needed, got: n });
    }
    if freqs_hz.iter().chain(gains).any(|v| !v.is_finite()) {
        return Err(MetricError::Invalid("non-finite frequency or gain".into()));
    }
    let imax = (0..n)
        .max_by(|&a, &b| gains[a].total_cmp(&gains[b]))
        .unwrap();
    let fpk = freqs_hz[imax];
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| {
        (freqs_hz[a] - fpk)
            .abs()
            .total_cmp(&(freqs_hz[b] - fpk).abs())
            .then(freqs_hz[a].total_cmp(&freqs_hz[b]))
    });
    let mut sel: Vec<usize> = order[..opts.n_points].to_vec();
    sel.sort_by(|&a, &b| freqs_hz[a].total_cmp(&freqs_hz[b]));
    let x: Vec<f64> = sel.iter().map(|&i| freqs_hz[i]).collect();
    let y: Vec<f64> = sel.iter().map(|&i| gains[i]).collect();
    let fit = polyfit(&x, &y, opts.degree)?;
    let (lo, hi) = (x[0], x[x.len() - 1]);
    let (f_r, g) = fit.poly.argmax(lo, hi);
    let tol = 1e-6 * (hi - lo);
    let on = (0..n)
        .min_by(|&a, &b| {
            (freqs_hz[a] - f_r)
                .abs()
                .total_cmp(&(freqs_hz[b] - f_r).abs())
        })
        .unwrap();
    Ok(ResonancePeak {
        f_r_hz: f_r,
        omega_r: 2.0 * std::f64::consts::PI * f_r,
        peak_gain: g,
        measured_peak_index: imax,
        fitted_indices: sel,
        fit_range_hz: [lo, hi],
        at_fit_edge: f_r - lo < tol || hi - f_r < tol,
        fit_r_squared: fit.gof.r_squared,
        poly: fit.poly,
        on_resonance_index: on,
    })
}

/// Index of the tested frequency nearest `f_r_hz` ("on resonance").
pub fn nearest_index(freqs_hz: &[f64], f_r_hz: f64) -> Option<usize> {
    (0..freqs_hz.len()).min_by(|&a, &b| {
        (freqs_hz[a] - f_r_hz)
            .abs()
            .total_cmp(&(freqs_hz[b] - f_r_hz).abs())
    })
}

/// Level at which the width of the gain peak is taken.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum WidthLevel {
    /// Half the peak gain — "full width at half maximum" as §1.3.3 writes.
    /// For a lightly damped linear oscillator this width is √3 times the
    /// half-power width, so `ω_r/Δω` is then ≈ Q/√3, not Q.
    HalfMaximum,
    /// Peak gain /√2 (half power): `ω_r/Δω` equals the linear oscillator's Q
    /// for light damping (the textbook definition).
    HalfPower,
    /// Any other fraction of the peak gain.
    Fraction(f64),
}

impl WidthLevel {
    pub fn fraction(&self) -> f64 {
        match self {
            WidthLevel::HalfMaximum => 0.5,
            WidthLevel::HalfPower => std::f64::consts::FRAC_1_SQRT_2,
            WidthLevel::Fraction(f) => *f,
        }
    }
}

/// Result of [`quality_factor`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct QualityFactor {
    /// `Q = ω_r/Δω = f_r/Δf` (Eq 1.16).
    pub q: f64,
    /// Lower and upper crossing of the level (Hz).
    pub f_lo_hz: f64,
    pub f_hi_hz: f64,
    /// Δf = f_hi − f_lo (Hz).
    pub width_hz: f64,
    /// The gain level used.
    pub level_gain: f64,
}

/// Quality factor from the width of the measured gain curve at `level` of the
/// fitted peak gain. Crossings are found by walking outwards from the measured
/// peak along the tested frequencies and interpolating linearly between the
/// last point above and the first point below the level. (The thesis does not
/// say whether the width was taken on the raw points or the polynomial; the
/// 12-point polynomial usually does not reach the half level.)
pub fn quality_factor(
    freqs_hz: &[f64],
    gains: &[f64],
    peak: &ResonancePeak,
    level: WidthLevel,
) -> Result<QualityFactor, MetricError> {
    let (lo, hi, lvl) = level_crossings(freqs_hz, gains, peak, level)?;
    let lo = lo.ok_or(MetricError::HalfLevelNotReached {
        side: "low-frequency",
    })?;
    let hi = hi.ok_or(MetricError::HalfLevelNotReached {
        side: "high-frequency",
    })?;
    let w = hi - lo;
    Ok(QualityFactor {
        q: peak.f_r_hz / w,
        f_lo_hz: lo,
        f_hi_hz: hi,
        width_hz: w,
        level_gain: lvl,
    })
}

/// Quality factor from twice the upper half-width at `level`,
/// `Q = f_r / (2 (f_hi − f_r))`, with the upper crossing found as in
/// [`quality_factor`]. A series wing's G_K tends to 1 at low frequency, so the
/// lower half-maximum crossing does not exist whenever the peak gain is
/// below 2; this width needs only the upper one.
pub fn quality_factor_upper(
    freqs_hz: &[f64],
    gains: &[f64],
    peak: &ResonancePeak,
    level: WidthLevel,
) -> Result<f64, MetricError> {
    let (_, hi, _) = level_crossings(freqs_hz, gains, peak, level)?;
    let hi = hi.ok_or(MetricError::HalfLevelNotReached {
        side: "high-frequency",
    })?;
    Ok(peak.f_r_hz / (2.0 * (hi - peak.f_r_hz)))
}

/// Lower and upper crossings (Hz) of `level` × the fitted peak gain, walking
/// outwards from the measured peak along the tested frequencies, and the gain
/// level used.
fn level_crossings(
    freqs_hz: &[f64],
    gains: &[f64],
    peak: &ResonancePeak,
    level: WidthLevel,
) -> Result<(Option<f64>, Option<f64>, f64), MetricError> {
    check_len(freqs_hz.len(), gains.len())?;
    let mut order: Vec<usize> = (0..freqs_hz.len()).collect();
    order.sort_by(|&a, &b| freqs_hz[a].total_cmp(&freqs_hz[b]));
    let f: Vec<f64> = order.iter().map(|&i| freqs_hz[i]).collect();
    let g: Vec<f64> = order.iter().map(|&i| gains[i]).collect();
    let ipk = order
        .iter()
        .position(|&i| i == peak.measured_peak_index)
        .unwrap_or(0);
    let lvl = level.fraction() * peak.peak_gain;
    let cross = |a: usize, b: usize| f[a] + (lvl - g[a]) * (f[b] - f[a]) / (g[b] - g[a]);
    let mut lo = None;
    for i in (0..ipk).rev() {
        if g[i] < lvl {
            lo = Some(cross(i, i + 1));
            break;
        }
    }
    let mut hi = None;
    for i in ipk + 1..f.len() {
        if g[i] < lvl {
            hi = Some(cross(i - 1, i));
            break;
        }
    }
    Ok((lo, hi, lvl))
}

/// Exact `ω_r/Δω` of the linear oscillator `|G(r)| = 1/√((1 − r²)² + (r/Q)²)`,
/// with Δω the width at `fraction` of the peak (for tests and for converting
/// between width conventions).
pub fn linear_oscillator_width_q(q: f64, fraction: f64) -> Option<f64> {
    let s_star = 1.0 - 1.0 / (2.0 * q * q);
    if s_star <= 0.0 {
        return None;
    }
    let m = 1.0 / (q * q) - 1.0 / (4.0 * q.powi(4));
    let disc = s_star * s_star - 1.0 + m / (fraction * fraction);
    if disc < 0.0 {
        return None;
    }
    let s1 = s_star - disc.sqrt();
    let s2 = s_star + disc.sqrt();
    if s1 < 0.0 {
        return None;
    }
    Some(s_star.sqrt() / (s2.sqrt() - s1.sqrt()))
}

/// Peak of a gain curve from a local resonance model: a linear oscillator's
/// `1/|G|²` is exactly quadratic in `s = f²`, so a least-squares quadratic in
/// `f²` through the tests whose gain is within 10 % of the largest measured
/// one (contiguous around it, at least 3) gives the peak `(f, G)` in closed
/// form. The thesis's 5th-order polynomial on 12 tests spanning 2.2 Hz
/// flattens a narrow peak (Q ≈ 2.6 at 1.3 Hz: its half-power level came out
/// low and Q 20 % low); near its top even the rig's nonlinear curve is a
/// linear oscillator's. `None` when the quadratic has no minimum.
pub fn local_peak(
    freqs_hz: &[f64],
    gains: &[f64],
    measured_peak_index: usize,
) -> Option<(f64, f64)> {
    let mut order: Vec<usize> = (0..freqs_hz.len()).collect();
    order.sort_by(|&a, &b| freqs_hz[a].total_cmp(&freqs_hz[b]));
    let f: Vec<f64> = order.iter().map(|&i| freqs_hz[i]).collect();
    let g: Vec<f64> = order.iter().map(|&i| gains[i]).collect();
    let ipk = order.iter().position(|&i| i == measured_peak_index)?;
    if ipk == 0 || ipk + 1 == g.len() {
        return None;
    }
    let floor = 0.9 * g[ipk];
    let (mut a, mut b) = (ipk - 1, ipk + 1);
    while a > 0 && g[a - 1] >= floor {
        a -= 1;
    }
    while b + 1 < g.len() && g[b + 1] >= floor {
        b += 1;
    }
    let s: Vec<f64> = f[a..=b].iter().map(|x| x * x).collect();
    let y: Vec<f64> = g[a..=b].iter().map(|x| 1.0 / (x * x)).collect();
    let (c0, c1, c2) = if s.len() == 3 {
        // exact interpolation (no residual degree of freedom for `regress`)
        let (x0, x1, x2) = (s[0], s[1], s[2]);
        let d01 = (y[1] - y[0]) / (x1 - x0);
        let d12 = (y[2] - y[1]) / (x2 - x1);
        let c2 = (d12 - d01) / (x2 - x0);
        let c1 = d01 - c2 * (x0 + x1);
        (y[0] - c1 * x0 - c2 * x0 * x0, c1, c2)
    } else {
        let s2: Vec<f64> = s.iter().map(|x| x * x).collect();
        let ones = vec![1.0; s.len()];
        let (est, _) = regress(&[&ones, &s, &s2], &y).ok()?;
        (est[0].value, est[1].value, est[2].value)
    };
    let s_min = -c1 / (2.0 * c2);
    let y_min = c0 - c1 * c1 / (4.0 * c2);
    (c2 > 0.0 && y_min > 0.0 && s_min > 0.0).then(|| (s_min.sqrt(), 1.0 / y_min.sqrt()))
}

/// Half-power Q (`f_r/Δf`, `peak.f_r_hz`) with the level set by the
/// [`local_peak`] gain (the polynomial's where the local model has no
/// peak), its crossings interpolated between tests as [`quality_factor`].
pub fn quality_factor_half_power_local(
    freqs_hz: &[f64],
    gains: &[f64],
    peak: &ResonancePeak,
) -> Result<QualityFactor, MetricError> {
    let mut at = peak.clone();
    if let Some((_, g)) = local_peak(freqs_hz, gains, peak.measured_peak_index) {
        at.peak_gain = g;
    }
    quality_factor(freqs_hz, gains, &at, WidthLevel::HalfPower)
}

#[cfg(test)]
mod local_q_tests {
    use super::*;

    /// Issue 13: a linear oscillator sampled every 0.2 Hz (the sweep's
    /// grid), |G| = 1/√((1 − r²)² + (r/Q)²), peak 1/√(1/Q² − 1/(4Q⁴)):
    /// the local model recovers the peak exactly; the 5th-order polynomial
    /// on 12 tests falls short of a narrow one, and its half-power Q is
    /// further from the closed form than the local level's.
    #[test]
    fn local_peak_recovers_a_coarsely_sampled_linear_oscillator() {
        for (q, f_n) in [(2.6, 1.3), (4.0, 2.0)] {
            let f: Vec<f64> = (0..19).map(|i| 0.5 + 0.2 * i as f64).collect();
            let g: Vec<f64> = f
                .iter()
                .map(|&x| {
                    let r: f64 = x / f_n;
                    1.0 / ((1.0 - r * r).powi(2) + (r / q).powi(2)).sqrt()
                })
                .collect();
            let pk = resonance_peak(&f, &g, &PeakFitOptions::default()).unwrap();
            let g_true = 1.0 / (1.0 / (q * q) - 1.0 / (4.0 * q.powi(4))).sqrt();
            let f_true = f_n * (1.0 - 1.0 / (2.0 * q * q)).sqrt();
            let (f_l, g_l) = local_peak(&f, &g, pk.measured_peak_index).unwrap();
            assert!(
                (g_l / g_true - 1.0).abs() < 1e-9,
                "Q {q}: {g_l} vs {g_true}"
            );
            assert!(
                (f_l / f_true - 1.0).abs() < 1e-9,
                "Q {q}: {f_l} vs {f_true}"
            );
            assert!(
                pk.peak_gain < 0.99 * g_true,
                "Q {q}: polynomial {}",
                pk.peak_gain
            );
            let want = linear_oscillator_width_q(q, std::f64::consts::FRAC_1_SQRT_2).unwrap();
            let new = quality_factor_half_power_local(&f, &g, &pk).unwrap().q * f_true / pk.f_r_hz;
            let old = quality_factor(&f, &g, &pk, WidthLevel::HalfPower)
                .unwrap()
                .q
                * f_true
                / pk.f_r_hz;
            assert!(
                (new / want - 1.0).abs() < (old / want - 1.0).abs(),
                "Q {q}: local {new}, polynomial level {old}, closed form {want}"
            );
        }
    }
}
