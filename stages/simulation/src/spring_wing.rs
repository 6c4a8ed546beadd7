//! Chapter 1 spring-wing models (Lynch, *Springs and Wings*, §1.2–1.5, App A).
//!
//! * Dimensional series wing (Eq 1.2 with the structural damping of Eq 1.5/A.2):
//!   `I θ'' + Γ|θ'|θ' + (γk/ω)(θ' − φ') = k(φ − θ)`, `φ = φ0 sin ωt`
//!   ([`SeriesWing`]).
//! * Dimensional parallel wing (Eq 1.1/1.7):
//!   `I θ'' + kθ + (γk/ω)θ' + Γ|θ'|θ' = T0 sin ωt` ([`ParallelWing`]).
//! * Non-dimensional forms (Eq 1.8, 1.11, 1.12/A.3–A.5) in τ = ωt, q = θ/θ0:
//!   `q'' + K̂q + γK̂q' + N⁻¹|q'|q' = T̂(τ)` with `T̂_s = K̂ â (sin τ + γ cos τ)`
//!   (series, â = φ0/θ0) or `T̂_p = â sin τ` (parallel) ([`NondimWing`]).
//! * Closed forms: Weis-Fogh number (Eq 1.6), series resonance (Eq 1.25/A.15),
//!   parallel efficiency at K̂ = 1 (Eq 1.30), Weis-Fogh torques (Eq 1.26).
//! * Steady-state extraction over whole cycles after transients
//!   ([`steady_state`]): first-harmonic amplitude and phase (the sine fit of
//!   Eq 1.13–1.14), kinematic gain (Eq 1.15), works and dynamic efficiency
//!   (Eq 1.21–1.23) and an energy balance.
//!
//! Conventions (decisions, see the module report):
//! * Actuator work is the rectified actuator *power* integrated over time,
//!   `W_tot = ∮ R(T_motor · φ') dt` for the series wing (the motor moves through
//!   φ) and `∮ R(T_m · θ') dt` for the parallel wing. Eq 1.23 as printed
//!   integrates over dθ; with the series motor that is not the actuator's work.
//!   With this convention η = 1 along K̂ = √(1 + 4/N²) at γ = 0, as §1.5.3 states.
//! * The structural damping torque uses (φ' − θ') (Eq 1.5); Eq 1.20 prints
//!   (φ − θ'), a typo.
//! * Amplitudes are zero-to-peak (Eq 1.6, Table 2.2).

use crate::ode::System;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

pub mod resonance;
pub mod startup;
mod steady;
pub mod sweep;
mod unit_amplitude;
mod wings;

pub use steady::{SteadyOptions, SteadyState, Trajectory, steady_state, trajectory};
pub use unit_amplitude::{NondimOptions, NondimResult, solve_unit_amplitude};
pub use wings::{NondimWing, ParallelWing, SeriesWing};

/// Drag torque coefficient of the Ch1 wing, Γ = 1.07e-3 kg m² (§1.3.1).
pub const GAMMA_DRAG: f64 = 1.07e-3;
/// Added-mass inertia I_A = 3.465e-4 kg m² (§1.3.1, App A.1).
pub const ADDED_MASS_INERTIA: f64 = 3.465e-4;
/// Spring stiffnesses K1–K3 (N m rad⁻¹, §1.3.1).
pub const SPRINGS: [f64; 3] = [0.163, 0.416, 0.632];
/// Total inertias (kg m², §1.3.1: "total inertias of I_t = [10.5, 15.9, 23.2] × 10⁻⁴").
pub const INERTIAS: [f64; 3] = [10.5e-4, 15.9e-4, 23.2e-4];
/// Structural loss factor of the hawkmoth thorax (γ = 0.1, [76]).
pub const GAMMA_HAWKMOTH: f64 = 0.1;
/// Structural loss factor of cockroach legs (γ = 0.2, [86]).
pub const GAMMA_COCKROACH: f64 = 0.2;

// The closed forms of Ch1 / App A.5 live in the metrics crate (the same
// formulas serve measured and simulated data); re-exported or wrapped here
// under the simulation's names and argument orders.
/// Weis-Fogh number N = I/(Γ θ0) (Eq 1.6), reduced stiffness K̂ = k/(I ω²)
/// (Eq 1.9), natural frequency f_n = √(k/I)/(2π) in Hz (Fig 1.6a).
pub use springwing_metrics::dimensionless::{
    natural_frequency_hz, reduced_stiffness, weis_fogh_number,
};

/// Series resonance relation K̂ = √(1 + 4/N²) (Eq 1.25/A.14).
pub fn series_resonance_khat(n: f64) -> f64 {
    springwing_metrics::dimensionless::optimal_reduced_stiffness(n)
}

/// Series resonant angular frequency for wing amplitude θ0 (Eq A.15):
/// ω_r² = k/√(I² + 4Γ²θ0²) = ω_n²/√(1 + 4/N²).
pub fn series_resonant_omega(stiffness: f64, inertia: f64, gamma_drag: f64, theta0: f64) -> f64 {
    springwing_metrics::dimensionless::series_resonance_omega(
        stiffness, inertia, gamma_drag, theta0,
    )
}

/// Dynamic efficiency of a parallel spring-wing at resonance (K̂ = 1),
/// η = 1/(1 + 3πγN/8) (Eq 1.30).
pub fn parallel_efficiency(n: f64, gamma: f64) -> f64 {
    springwing_metrics::dimensionless::parallel_efficiency(gamma, n)
}

/// Non-dimensional works over a half stroke at parallel resonance:
/// W̃_aero = 4/3 (Eq 1.27), W̃_structural = (π/2)γN (Eq 1.28).
pub fn parallel_works(n: f64, gamma: f64) -> (f64, f64) {
    (4.0 / 3.0, PI / 2.0 * gamma * n)
}

/// Normalised hinge torques of the parallel wing vs normalised angle q
/// (Eq 1.26, App A.6), normalised by the peak aerodynamic torque.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct WeisFoghTorques {
    pub q: f64,
    /// Q̃_aero = 1 − q².
    pub aero: f64,
    /// Q̃_inertial = −Nq.
    pub inertial: f64,
    /// Q̃_elastic = K̂Nq.
    pub elastic: f64,
    /// Q̃_structural = γK̂N√(1 − q²).
    pub structural: f64,
    /// Q̃_viscous = 2ζN√(K̂(1 − q²)) (Eq A.19), with ζ = the `zeta` argument.
    pub viscous: f64,
}

/// Eq 1.26 (and A.19 with damping ratio `zeta`) at one q ∈ [−1, 1].
pub fn weis_fogh_torques(q: f64, n: f64, khat: f64, gamma: f64, zeta: f64) -> WeisFoghTorques {
    let c = (1.0 - q * q).max(0.0);
    WeisFoghTorques {
        q,
        aero: c,
        inertial: -n * q,
        elastic: khat * n * q,
        structural: gamma * khat * n * c.sqrt(),
        viscous: 2.0 * zeta * n * (khat * c).sqrt(),
    }
}

impl WeisFoghTorques {
    /// The torque the actuator supplies: the sum of the Eq 1.26 torques
    /// (pass either structural or viscous damping; the other is zero).
    /// A resonant spring (K̂ = 1) cancels the inertial torque, leaving
    /// 1 − q² + γN√(1 − q²); without one (K̂ = 0) it is 1 − q² − Nq, which
    /// reaches N at the end of the stroke (the N of Weis-Fogh's diagram).
    pub fn actuator(&self) -> f64 {
        self.aero + self.inertial + self.elastic + self.structural + self.viscous
    }
}

/// Eq 1.26 on `points` evenly spaced q in [−1, 1] (Fig 1.1b, 1.9a, 2.1a).
pub fn weis_fogh_diagram(
    n: f64,
    khat: f64,
    gamma: f64,
    zeta: f64,
    points: usize,
) -> Vec<WeisFoghTorques> {
    let m = points.max(2);
    (0..m)
        .map(|i| {
            let q = -1.0 + 2.0 * i as f64 / (m - 1) as f64;
            weis_fogh_torques(q, n, khat, gamma, zeta)
        })
        .collect()
}

/// Non-dimensional aerodynamic and structural works over a half stroke,
/// ∫ Q̃ dq over q ∈ [−1, 1] of the Eq 1.26 torques, by the trapezoidal rule
/// on `points` nodes (Eq 1.27–1.28 give 4/3 and (π/2)γK̂N in closed form).
pub fn half_stroke_works(n: f64, khat: f64, gamma: f64, points: usize) -> (f64, f64) {
    let d = weis_fogh_diagram(n, khat, gamma, 0.0, points);
    let (mut aero, mut structural) = (0.0, 0.0);
    for w in d.windows(2) {
        let h = w[1].q - w[0].q;
        aero += 0.5 * h * (w[0].aero + w[1].aero);
        structural += 0.5 * h * (w[0].structural + w[1].structural);
    }
    (aero, structural)
}

/// Series or parallel arrangement of the spring.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Arrangement {
    #[serde(alias = "series")]
    Series,
    #[serde(alias = "parallel")]
    Parallel,
}

/// First-harmonic (describing-function) estimate for unit amplitude
/// q = sin(τ + ψ): returns (drive, ψ). |q'|q' ≈ (8/3π) cos.
pub fn harmonic_balance(arrangement: Arrangement, n: f64, khat: f64, gamma: f64) -> (f64, f64) {
    let c = gamma * khat + 8.0 / (3.0 * PI * n);
    let mag = ((khat - 1.0).powi(2) + c * c).sqrt();
    let delta = c.atan2(khat - 1.0);
    match arrangement {
        Arrangement::Series => {
            let beta = gamma.atan();
            (mag / (khat * (1.0 + gamma * gamma).sqrt()), beta - delta)
        }
        Arrangement::Parallel => (mag, -delta),
    }
}

/// Instantaneous powers of a driven oscillator (model units).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Powers {
    /// Actuator power (may be negative).
    pub input: f64,
    /// Aerodynamic dissipation Γ|θ'|³ (≥ 0).
    pub aero: f64,
    /// Structural-damping dissipation (≥ 0).
    pub damping: f64,
}

/// A sinusoidally driven spring-wing whose steady state can be analysed.
pub trait DrivenWing: System {
    /// Angular drive frequency (model time units).
    fn omega(&self) -> f64;
    /// Drive amplitude: motor angle φ0 (series), torque T0 (parallel),
    /// normalised â (non-dimensional).
    fn drive_amplitude(&self) -> f64;
    /// Drive signal (motor angle or torque) at t.
    fn drive(&self, t: f64) -> f64;
    /// Torque the actuator applies (series: spring + damper torque).
    fn actuator_torque(&self, t: f64, y: &[f64]) -> f64;
    /// Instantaneous powers.
    fn powers(&self, t: f64, y: &[f64]) -> Powers;
    /// Stored (kinetic + elastic) energy.
    fn stored_energy(&self, t: f64, y: &[f64]) -> f64;
    /// Inertia and drag coefficient used for N = I/(Γ θ0).
    fn inertia_and_drag(&self) -> (f64, f64);
    /// Stiffness (for K̂ = k/(I ω²)).
    fn stiffness(&self) -> f64;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closed_forms() {
        assert!((parallel_efficiency(1.0, 0.1) - 0.895).abs() < 1e-3);
        assert!((parallel_efficiency(10.0, 0.1) - 0.459).abs() < 1e-3);
        assert_eq!(parallel_efficiency(7.0, 0.0), 1.0);
        let (wa, ws) = parallel_works(2.0, 0.1);
        assert!((1.0 / (1.0 + ws / wa) - parallel_efficiency(2.0, 0.1)).abs() < 1e-15);
        // A.15 equals ω_n²/√(1 + 4/N²).
        let (k, i, g, th) = (0.416, 10.5e-4, 1.07e-3, 0.5);
        let n = weis_fogh_number(i, g, th);
        let wr = series_resonant_omega(k, i, g, th);
        assert!((wr * wr - (k / i) / series_resonance_khat(n)).abs() < 1e-9);
        assert!((natural_frequency_hz(0.416, 10.5e-4) - 3.168).abs() < 1e-3);
    }

    #[test]
    fn the_actuator_torque_is_what_the_spring_leaves() {
        let peak = |n: f64, khat: f64, gamma: f64| {
            weis_fogh_diagram(n, khat, gamma, 0.0, 2001)
                .iter()
                .map(WeisFoghTorques::actuator)
                .fold(f64::NEG_INFINITY, f64::max)
        };
        for (n, gamma) in [(0.5, 0.0), (3.0, 0.1), (8.0, 0.3)] {
            // a resonant spring cancels inertia: the peak is 1 + γN at mid-stroke
            assert!((peak(n, 1.0, gamma) - (1.0 + gamma * n)).abs() < 1e-12);
            // no spring: max of 1 − q² − Nq on [−1, 1] is 1 + N²/4 (vertex
            // q = −N/2) for N < 2, else N at the stroke's end
            let bare = if n < 2.0 { 1.0 + n * n / 4.0 } else { n };
            assert!((peak(n, 0.0, gamma) - bare).abs() < 1e-6, "{n}");
        }
        // pointwise: the sum is 1 − q² + γK̂N√(1 − q²) + (K̂ − 1)Nq
        let t = weis_fogh_torques(0.3, 4.0, 0.7, 0.2, 0.0);
        let c: f64 = 1.0 - 0.09;
        let closed = c + 0.2 * 0.7 * 4.0 * c.sqrt() + (0.7 - 1.0) * 4.0 * 0.3;
        assert!((t.actuator() - closed).abs() < 1e-12);
    }

    #[test]
    fn weis_fogh_integrals() {
        // ∫(1 − q²) dq = 4/3, ∫ γK̂N√(1 − q²) dq = (π/2)γN at K̂ = 1.
        let (a, s) = half_stroke_works(3.0, 1.0, 0.1, 20001);
        assert!((a - 4.0 / 3.0).abs() < 1e-6);
        assert!((s - PI / 2.0 * 0.1 * 3.0).abs() < 1e-4);
        // the structural work scales with K̂ (Eq 1.26) and the quadrature
        // converges: a coarse rule is further from the closed form
        let (_, s2) = half_stroke_works(3.0, 2.0, 0.1, 20001);
        assert!((s2 - 2.0 * s).abs() < 1e-12);
        let (_, coarse) = half_stroke_works(3.0, 1.0, 0.1, 11);
        assert!((coarse - PI / 2.0 * 0.3).abs() > 10.0 * (s - PI / 2.0 * 0.3).abs());
    }
}
