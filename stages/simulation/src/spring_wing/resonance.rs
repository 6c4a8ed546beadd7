//! Resonance of the series spring-wing: the peak of a G_K(f) curve as the
//! thesis finds it (§1.3.3: 5th-order polynomial on the 12 points closest to
//! the measured peak), the quality factor by full width at half maximum
//! (Eq 1.16), and the closed-form resonance line (Eq A.15 with a first-harmonic
//! relation between motor and wing amplitude) for Fig 1.5.

use super::{GAMMA_DRAG, series_resonance_khat, series_resonant_omega, weis_fogh_number};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Peak of a resonance curve.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ResonancePeak {
    /// Resonant frequency (units of the input frequencies).
    pub frequency: f64,
    /// Peak gain.
    pub gain: f64,
    /// Index of the largest sampled gain.
    pub sample_index: usize,
}

/// Least-squares polynomial of `degree` through (x, y), in the variable
/// (x − centre)/scale. Returns coefficients c[0] + c[1] u + ...
fn polyfit(x: &[f64], y: &[f64], degree: usize, centre: f64, scale: f64) -> Option<Vec<f64>> {
    let m = degree + 1;
    if x.len() < m {
        return None;
    }
    // Normal equations (well-conditioned after centring/scaling for 12 points).
    let mut a = vec![vec![0.0; m + 1]; m];
    for (&xi, &yi) in x.iter().zip(y) {
        let u = (xi - centre) / scale;
        let mut pw = vec![1.0; 2 * m];
        for k in 1..2 * m {
            pw[k] = pw[k - 1] * u;
        }
        for r in 0..m {
            for c in 0..m {
                a[r][c] += pw[r + c];
            }
            a[r][m] += pw[r] * yi;
        }
    }
    // Gaussian elimination with partial pivoting.
    for col in 0..m {
        let piv = (col..m).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if a[piv][col].abs() < 1e-300 {
            return None;
        }
        a.swap(col, piv);
        for r in 0..m {
            if r != col {
                let f = a[r][col] / a[col][col];
                for c in col..=m {
                    a[r][c] -= f * a[col][c];
                }
            }
        }
    }
    Some((0..m).map(|r| a[r][m] / a[r][r]).collect())
}

fn polyval(c: &[f64], u: f64) -> f64 {
    c.iter().rev().fold(0.0, |acc, &ci| acc * u + ci)
}

/// Resonant frequency and peak gain as in §1.3.3: fit a polynomial of
/// `degree` (5) to the `points` (12) samples closest in frequency to the
/// sampled maximum, and take the maximum of the polynomial within the span of
/// those samples. `freqs` must be sorted ascending. Falls back to the sampled
/// maximum when there are fewer samples than coefficients.
pub fn resonance_peak(
    freqs: &[f64],
    gains: &[f64],
    degree: usize,
    points: usize,
) -> Option<ResonancePeak> {
    let n = freqs.len().min(gains.len());
    if n == 0 {
        return None;
    }
    let imax = (0..n).max_by(|&i, &j| gains[i].total_cmp(&gains[j]))?;
    let mut idx: Vec<usize> = (0..n).collect();
    idx.sort_by(|&i, &j| {
        (freqs[i] - freqs[imax])
            .abs()
            .total_cmp(&(freqs[j] - freqs[imax]).abs())
            .then(i.cmp(&j))
    });
    idx.truncate(points.min(n));
    idx.sort();
    let xs: Vec<f64> = idx.iter().map(|&i| freqs[i]).collect();
    let ys: Vec<f64> = idx.iter().map(|&i| gains[i]).collect();
    let (lo, hi) = (xs[0], xs[xs.len() - 1]);
    let sampled = ResonancePeak {
        frequency: freqs[imax],
        gain: gains[imax],
        sample_index: imax,
    };
    if xs.len() < degree + 1 || hi <= lo {
        return Some(sampled);
    }
    let centre = 0.5 * (lo + hi);
    let scale = 0.5 * (hi - lo);
    let c = polyfit(&xs, &ys, degree, centre, scale)?;
    // Dense scan then golden-section refinement.
    let m = 2000;
    let mut best = (f64::NEG_INFINITY, 0.0);
    for k in 0..=m {
        let u = -1.0 + 2.0 * k as f64 / m as f64;
        let v = polyval(&c, u);
        if v > best.0 {
            best = (v, u);
        }
    }
    let (mut a, mut b) = (
        (best.1 - 2.0 / m as f64).max(-1.0),
        (best.1 + 2.0 / m as f64).min(1.0),
    );
    let g = (5f64.sqrt() - 1.0) / 2.0;
    for _ in 0..60 {
        let x1 = b - g * (b - a);
        let x2 = a + g * (b - a);
        if polyval(&c, x1) > polyval(&c, x2) {
            b = x2;
        } else {
            a = x1;
        }
    }
    let u = 0.5 * (a + b);
    Some(ResonancePeak {
        frequency: centre + scale * u,
        gain: polyval(&c, u),
        sample_index: imax,
    })
}

/// How the width Δω of Eq 1.16 is measured.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum QualityMethod {
    /// Full width at half maximum of G_K (Eq 1.16 as written); needs both
    /// crossings inside the swept band.
    HalfMaximum,
    /// Full width at 1/√2 of the peak (half power), both crossings.
    HalfPower,
    /// Twice the upper half-width at half maximum. A series wing's G_K tends
    /// to 1 at low frequency, so the lower half-maximum crossing does not exist
    /// whenever the peak gain is below 2.
    UpperHalfMaximum,
    /// Twice the upper half-width at 1/√2 of the peak.
    UpperHalfPower,
}

/// Quality factor Q = f_r / Δf (Eq 1.16) by `method`, crossings found by
/// linear interpolation of the sampled curve on each side of the peak;
/// `None` when a needed crossing is outside the sampled range.
pub fn quality_factor(
    freqs: &[f64],
    gains: &[f64],
    peak: &ResonancePeak,
    method: QualityMethod,
) -> Option<f64> {
    let level = match method {
        QualityMethod::HalfMaximum | QualityMethod::UpperHalfMaximum => 0.5,
        QualityMethod::HalfPower | QualityMethod::UpperHalfPower => std::f64::consts::FRAC_1_SQRT_2,
    } * peak.gain;
    let n = freqs.len().min(gains.len());
    let i0 = peak.sample_index.min(n.checked_sub(1)?);
    let mut left = None;
    for i in (1..=i0).rev() {
        if gains[i - 1] < level && gains[i] >= level {
            let s = (level - gains[i - 1]) / (gains[i] - gains[i - 1]);
            left = Some(freqs[i - 1] + s * (freqs[i] - freqs[i - 1]));
            break;
        }
    }
    let mut right = None;
    for i in i0..n.saturating_sub(1) {
        if gains[i] >= level && gains[i + 1] < level {
            let s = (gains[i] - level) / (gains[i] - gains[i + 1]);
            right = Some(freqs[i] + s * (freqs[i + 1] - freqs[i]));
            break;
        }
    }
    let width = match method {
        QualityMethod::HalfMaximum | QualityMethod::HalfPower => right? - left?,
        QualityMethod::UpperHalfMaximum | QualityMethod::UpperHalfPower => {
            2.0 * (right? - peak.frequency)
        }
    };
    (width > 0.0).then(|| peak.frequency / width)
}

/// Q by full width at half maximum ([`QualityMethod::HalfMaximum`]).
pub fn quality_factor_fwhm(freqs: &[f64], gains: &[f64], peak: &ResonancePeak) -> Option<f64> {
    quality_factor(freqs, gains, peak, QualityMethod::HalfMaximum)
}

/// A point of the closed-form series resonance line.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ResonanceLinePoint {
    /// Motor amplitude φ0 (deg).
    pub motor_amplitude_deg: f64,
    /// Wing amplitude θ0 at resonance (deg).
    pub wing_amplitude_deg: f64,
    /// Resonant frequency from Eq A.15 (Hz).
    pub frequency_hz: f64,
    /// Kinematic gain θ0/φ0 at resonance (first-harmonic estimate).
    pub gain: f64,
    pub weis_fogh: f64,
    pub reduced_stiffness: f64,
}

/// Closed-form resonance line of Fig 1.5 (§1.5.1: "solving Eqn. 1.25 in terms
/// of the actual resonant frequency"): for each motor amplitude φ0, the wing
/// amplitude θ0 satisfying both Eq A.15 and the first-harmonic balance of
/// Eq 1.2 with θ = θ0 sin ωt,
/// φ0/θ0 = √((1 − 1/K̂)² + (8/(3π N K̂))²) at K̂ = √(1 + 4/N²),
/// solved by bisection on θ0. [inference: the text does not say how φ0 is
/// mapped to θ0 for the line.]
pub fn series_resonance_line(
    stiffness: f64,
    inertia: f64,
    gamma_drag: f64,
    motor_amplitudes_deg: &[f64],
) -> Vec<ResonanceLinePoint> {
    let ratio = |theta0: f64| {
        let n = weis_fogh_number(inertia, gamma_drag, theta0);
        let kh = series_resonance_khat(n);
        ((1.0 - 1.0 / kh).powi(2) + (8.0 / (3.0 * PI * n * kh)).powi(2)).sqrt()
    };
    motor_amplitudes_deg
        .iter()
        .map(|&pd| {
            let phi0 = pd.to_radians();
            // φ(θ0) = θ0 ratio(θ0) is increasing in θ0; bracket and bisect.
            let (mut lo, mut hi) = (0.0f64, phi0.max(1e-9));
            while hi * ratio(hi) < phi0 {
                hi *= 2.0;
            }
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                if mid * ratio(mid) < phi0 {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            let th = 0.5 * (lo + hi);
            let w = series_resonant_omega(stiffness, inertia, gamma_drag, th);
            let n = weis_fogh_number(inertia, gamma_drag, th);
            ResonanceLinePoint {
                motor_amplitude_deg: pd,
                wing_amplitude_deg: th.to_degrees(),
                frequency_hz: w / (2.0 * PI),
                gain: th / phi0,
                weis_fogh: n,
                reduced_stiffness: series_resonance_khat(n),
            }
        })
        .collect()
}

/// [`series_resonance_line`] with the Ch1 Γ.
pub fn ch1_resonance_line(
    stiffness: f64,
    inertia: f64,
    motor_amplitudes_deg: &[f64],
) -> Vec<ResonanceLinePoint> {
    series_resonance_line(stiffness, inertia, GAMMA_DRAG, motor_amplitudes_deg)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn polynomial_peak_of_a_smooth_curve() {
        let f: Vec<f64> = (0..19).map(|i| 0.5 + 0.2 * i as f64).collect();
        let g: Vec<f64> = f
            .iter()
            .map(|&x| 3.0 / (1.0 + ((x - 2.03) / 0.6f64).powi(2)))
            .collect();
        let p = resonance_peak(&f, &g, 5, 12).unwrap();
        // A quintic over 12 points of a sharp Lorentzian underestimates the
        // peak (numpy.polyfit gives the same 2.8222 at 2.0397).
        assert!((p.frequency - 2.0396511).abs() < 1e-5, "{p:?}");
        assert!((p.gain - 2.8222488).abs() < 1e-5, "{p:?}");
        let q = quality_factor_fwhm(&f, &g, &p).unwrap();
        // Lorentzian: FWHM = 2 × 0.6.
        // Linear interpolation of the sampled half-maximum crossings.
        // Half of the fitted peak (2.822): exact Lorentzian width gives 1.602.
        assert!((q - 1.602).abs() < 0.03, "{q}");
    }

    #[test]
    fn exact_quintic_recovered() {
        let f: Vec<f64> = (0..19).map(|i| 0.5 + 0.2 * i as f64).collect();
        let g: Vec<f64> = f
            .iter()
            .map(|&x| 2.0 - (x - 1.9).powi(2) + 0.01 * (x - 1.9).powi(5))
            .collect();
        let p = resonance_peak(&f, &g, 5, 12).unwrap();
        assert!(
            (p.frequency - 1.9).abs() < 1e-6 && (p.gain - 2.0).abs() < 1e-9,
            "{p:?}"
        );
    }

    #[test]
    fn resonance_line_consistent() {
        let pts = ch1_resonance_line(0.416, 10.5e-4, &[10.0, 31.0, 64.0]);
        for p in &pts {
            assert!(p.frequency_hz < super::super::natural_frequency_hz(0.416, 10.5e-4));
            assert!(p.gain > 1.0);
        }
        // Resonant frequency falls with amplitude.
        assert!(
            pts[0].frequency_hz > pts[1].frequency_hz && pts[1].frequency_hz > pts[2].frequency_hz
        );
    }
}
