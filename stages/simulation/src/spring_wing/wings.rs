//! The three spring-wing models of Ch1 as driven systems: the dimensional
//! series wing (Eq 1.2 + 1.5), the dimensional parallel wing (Eq 1.1/1.7)
//! and the non-dimensional form of either (Eq 1.8/1.11), each with its
//! drive, actuator torque, powers and stored energy.

use super::{
    Arrangement, DrivenWing, GAMMA_DRAG, GAMMA_HAWKMOTH, Powers, harmonic_balance,
    natural_frequency_hz, series_resonance_khat,
};
use crate::ode::System;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Series-elastic spring-wing (Eq 1.2 + Eq 1.5), state `[θ, θ']`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SeriesWing {
    /// Total inertia I_t (kg m²).
    pub inertia: f64,
    /// Series stiffness k_s (N m rad⁻¹).
    pub stiffness: f64,
    /// Drag torque coefficient Γ (kg m²).
    pub drag: f64,
    /// Structural loss factor γ (0 = Eq 1.2 without damping).
    pub loss_factor: f64,
    /// Motor amplitude φ0 (rad).
    pub motor_amplitude: f64,
    /// Drive frequency f (Hz).
    pub frequency: f64,
}

impl Default for SeriesWing {
    /// The Fig 1.4b configuration: K2 = 0.416 N m rad⁻¹, I_t = 10.5e-4 kg m²,
    /// φ0 = 31°, f = 2.9 Hz, Γ = 1.07e-3, γ = 0.
    fn default() -> Self {
        Self::ch1(0.416, 10.5e-4, 31.0, 2.9)
    }
}

impl SeriesWing {
    /// Ch1 wing with Γ = 1.07e-3, no structural damping.
    pub fn ch1(stiffness: f64, inertia: f64, motor_amplitude_deg: f64, frequency: f64) -> Self {
        Self {
            inertia,
            stiffness,
            drag: GAMMA_DRAG,
            loss_factor: 0.0,
            motor_amplitude: motor_amplitude_deg.to_radians(),
            frequency,
        }
    }
    fn w(&self) -> f64 {
        2.0 * PI * self.frequency
    }
    /// Damping coefficient γ k/ω.
    pub fn damping_coefficient(&self) -> f64 {
        self.loss_factor * self.stiffness / self.w()
    }
    /// Motor angle and rate.
    pub fn motor(&self, t: f64) -> (f64, f64) {
        let w = self.w();
        let (s, c) = (w * t).sin_cos();
        (self.motor_amplitude * s, self.motor_amplitude * w * c)
    }
}

impl System for SeriesWing {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&self, t: f64, y: &[f64], d: &mut [f64]) {
        let (p, pd) = self.motor(t);
        let c = self.damping_coefficient();
        d[0] = y[1];
        d[1] = (self.stiffness * (p - y[0]) + c * (pd - y[1]) - self.drag * y[1].abs() * y[1])
            / self.inertia;
    }
}

impl DrivenWing for SeriesWing {
    fn omega(&self) -> f64 {
        self.w()
    }
    fn drive_amplitude(&self) -> f64 {
        self.motor_amplitude
    }
    fn drive(&self, t: f64) -> f64 {
        self.motor(t).0
    }
    fn actuator_torque(&self, t: f64, y: &[f64]) -> f64 {
        let (p, pd) = self.motor(t);
        self.stiffness * (p - y[0]) + self.damping_coefficient() * (pd - y[1])
    }
    fn powers(&self, t: f64, y: &[f64]) -> Powers {
        let (_, pd) = self.motor(t);
        let c = self.damping_coefficient();
        let rel = pd - y[1];
        Powers {
            input: self.actuator_torque(t, y) * pd,
            aero: self.drag * y[1].abs().powi(3),
            damping: c * rel * rel,
        }
    }
    fn stored_energy(&self, t: f64, y: &[f64]) -> f64 {
        let (p, _) = self.motor(t);
        0.5 * self.inertia * y[1] * y[1] + 0.5 * self.stiffness * (p - y[0]).powi(2)
    }
    fn inertia_and_drag(&self) -> (f64, f64) {
        (self.inertia, self.drag)
    }
    fn stiffness(&self) -> f64 {
        self.stiffness
    }
}

/// Parallel-elastic spring-wing driven by a torque (Eq 1.1/1.7), state `[θ, θ']`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ParallelWing {
    pub inertia: f64,
    /// Parallel stiffness k_p (N m rad⁻¹).
    pub stiffness: f64,
    pub drag: f64,
    pub loss_factor: f64,
    /// Torque amplitude T0 (N m); T_m = T0 sin ωt.
    pub torque_amplitude: f64,
    /// Drive frequency f (Hz).
    pub frequency: f64,
}

impl Default for ParallelWing {
    /// K2 and I_t = 10.5e-4 driven at its natural frequency (K̂ = 1) with
    /// T0 = 0.02 N m, γ = 0 [example values: the thesis runs no dimensional
    /// parallel simulation].
    fn default() -> Self {
        Self {
            inertia: 10.5e-4,
            stiffness: 0.416,
            drag: GAMMA_DRAG,
            loss_factor: 0.0,
            torque_amplitude: 0.02,
            frequency: natural_frequency_hz(0.416, 10.5e-4),
        }
    }
}

impl ParallelWing {
    fn w(&self) -> f64 {
        2.0 * PI * self.frequency
    }
    pub fn damping_coefficient(&self) -> f64 {
        self.loss_factor * self.stiffness / self.w()
    }
}

impl System for ParallelWing {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&self, t: f64, y: &[f64], d: &mut [f64]) {
        let tm = self.torque_amplitude * (self.w() * t).sin();
        d[0] = y[1];
        d[1] = (tm
            - self.stiffness * y[0]
            - self.damping_coefficient() * y[1]
            - self.drag * y[1].abs() * y[1])
            / self.inertia;
    }
}

impl DrivenWing for ParallelWing {
    fn omega(&self) -> f64 {
        self.w()
    }
    fn drive_amplitude(&self) -> f64 {
        self.torque_amplitude
    }
    fn drive(&self, t: f64) -> f64 {
        self.torque_amplitude * (self.w() * t).sin()
    }
    fn actuator_torque(&self, t: f64, _y: &[f64]) -> f64 {
        self.drive(t)
    }
    fn powers(&self, t: f64, y: &[f64]) -> Powers {
        Powers {
            input: self.drive(t) * y[1],
            aero: self.drag * y[1].abs().powi(3),
            damping: self.damping_coefficient() * y[1] * y[1],
        }
    }
    fn stored_energy(&self, _t: f64, y: &[f64]) -> f64 {
        0.5 * self.inertia * y[1] * y[1] + 0.5 * self.stiffness * y[0] * y[0]
    }
    fn inertia_and_drag(&self) -> (f64, f64) {
        (self.inertia, self.drag)
    }
    fn stiffness(&self) -> f64 {
        self.stiffness
    }
}

/// Non-dimensional spring-wing (Eq 1.8 / 1.11), time τ = ωt (drive period 2π),
/// state `[q, q']`. `n` is the N that appears in the equation; it equals the
/// Weis-Fogh number of the motion only when the steady amplitude of q is 1
/// (see [`solve_unit_amplitude`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NondimWing {
    pub arrangement: Arrangement,
    pub n: f64,
    pub khat: f64,
    pub gamma: f64,
    /// Series: â = φ0/θ0; parallel: T̂0 = T0/(I θ0 ω²).
    pub drive: f64,
}

impl Default for NondimWing {
    /// Series wing on its undamped resonance at N = 3 with γ = 0.1 and the
    /// harmonic-balance drive for unit amplitude.
    fn default() -> Self {
        let n = 3.0;
        let khat = series_resonance_khat(n);
        let gamma = GAMMA_HAWKMOTH;
        Self {
            arrangement: Arrangement::Series,
            n,
            khat,
            gamma,
            drive: harmonic_balance(Arrangement::Series, n, khat, gamma).0,
        }
    }
}

impl NondimWing {
    fn input_angle(&self, tau: f64) -> (f64, f64) {
        let (s, c) = tau.sin_cos();
        (self.drive * s, self.drive * c)
    }
}

impl System for NondimWing {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&self, tau: f64, y: &[f64], d: &mut [f64]) {
        d[0] = y[1];
        let aero = y[1].abs() * y[1] / self.n;
        d[1] = match self.arrangement {
            Arrangement::Series => {
                let (p, pd) = self.input_angle(tau);
                self.khat * (p - y[0]) + self.gamma * self.khat * (pd - y[1]) - aero
            }
            Arrangement::Parallel => {
                self.drive * tau.sin() - self.khat * y[0] - self.gamma * self.khat * y[1] - aero
            }
        };
    }
}

impl DrivenWing for NondimWing {
    fn omega(&self) -> f64 {
        1.0
    }
    fn drive_amplitude(&self) -> f64 {
        self.drive
    }
    fn drive(&self, tau: f64) -> f64 {
        self.drive * tau.sin()
    }
    fn actuator_torque(&self, tau: f64, y: &[f64]) -> f64 {
        match self.arrangement {
            Arrangement::Series => {
                let (p, pd) = self.input_angle(tau);
                self.khat * (p - y[0]) + self.gamma * self.khat * (pd - y[1])
            }
            Arrangement::Parallel => self.drive * tau.sin(),
        }
    }
    fn powers(&self, tau: f64, y: &[f64]) -> Powers {
        let aero = y[1].abs().powi(3) / self.n;
        match self.arrangement {
            Arrangement::Series => {
                let (_, pd) = self.input_angle(tau);
                let rel = pd - y[1];
                Powers {
                    input: self.actuator_torque(tau, y) * pd,
                    aero,
                    damping: self.gamma * self.khat * rel * rel,
                }
            }
            Arrangement::Parallel => Powers {
                input: self.drive * tau.sin() * y[1],
                aero,
                damping: self.gamma * self.khat * y[1] * y[1],
            },
        }
    }
    fn stored_energy(&self, tau: f64, y: &[f64]) -> f64 {
        let spring = match self.arrangement {
            Arrangement::Series => self.input_angle(tau).0 - y[0],
            Arrangement::Parallel => y[0],
        };
        0.5 * y[1] * y[1] + 0.5 * self.khat * spring * spring
    }
    fn inertia_and_drag(&self) -> (f64, f64) {
        (1.0, 1.0 / self.n)
    }
    fn stiffness(&self) -> f64 {
        self.khat
    }
}
