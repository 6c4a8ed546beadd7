//! Resonance of the series spring-wing. The peak of a G_K(f) curve and its
//! quality factor are found exactly as for measured data, by
//! [`springwing_metrics::resonance`] (§1.3.3: 5th-order polynomial on the 12
//! points closest to the sampled peak; Q by the width of Eq 1.16), re-exported
//! here. This module adds the closed-form resonance line (Eq A.15 with a
//! first-harmonic relation between motor and wing amplitude) for Fig 1.5.

use super::{GAMMA_DRAG, series_resonance_khat, series_resonant_omega, weis_fogh_number};
use serde::Serialize;
use std::f64::consts::PI;

pub use springwing_metrics::resonance::{
    PeakFitOptions, QualityFactor, ResonancePeak, WidthLevel, quality_factor, quality_factor_upper,
    resonance_peak,
};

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
        let p = resonance_peak(&f, &g, &PeakFitOptions::default()).unwrap();
        // A quintic over 12 points of a sharp Lorentzian underestimates the
        // peak (numpy.polyfit gives the same 2.8222 at 2.0397).
        assert!((p.f_r_hz - 2.0396511).abs() < 1e-5, "{p:?}");
        assert!((p.peak_gain - 2.8222488).abs() < 1e-5, "{p:?}");
        let q = quality_factor(&f, &g, &p, WidthLevel::HalfMaximum)
            .unwrap()
            .q;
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
        let p = resonance_peak(&f, &g, &PeakFitOptions::default()).unwrap();
        assert!(
            (p.f_r_hz - 1.9).abs() < 1e-6 && (p.peak_gain - 2.0).abs() < 1e-9,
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
