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

use crate::ode::{Dopri5Options, OdeError, Stats, System, Tolerances, dopri5_dense};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

pub mod resonance;
pub mod startup;
pub mod sweep;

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

/// Series or parallel arrangement of the spring.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Arrangement {
    #[serde(alias = "series")]
    Series,
    #[serde(alias = "parallel")]
    Parallel,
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

/// How long to run and which cycles to analyse.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SteadyOptions {
    /// Whole drive cycles simulated from the initial state.
    pub total_cycles: usize,
    /// Last whole cycles analysed (≤ total_cycles).
    pub measure_cycles: usize,
    /// Uniform samples per cycle used for the fits and work integrals.
    pub samples_per_cycle: usize,
    pub ode: Dopri5Options,
}

impl SteadyOptions {
    /// Thesis-like protocol for a drive of `frequency` Hz: a run of `duration`
    /// seconds (30 s in §1.3.1) truncated to whole cycles, analysing the whole
    /// cycles of the last `window` seconds (at least one), ode45 tolerances of
    /// §1.3.2. [inference: the analysed portion is not stated in the text.]
    pub fn for_duration(frequency: f64, duration: f64, window: f64) -> Self {
        let total = ((duration * frequency).floor() as usize).max(2);
        let measure = ((window * frequency).floor() as usize).clamp(1, total - 1);
        Self {
            total_cycles: total,
            measure_cycles: measure,
            samples_per_cycle: 128,
            ode: Dopri5Options::new(Tolerances::THESIS),
        }
    }
    /// Default for the non-dimensional models: up to 60 cycles, last 4 analysed,
    /// tolerances 1e-7 (the text states none for these runs).
    pub fn nondim() -> Self {
        Self {
            total_cycles: 60,
            measure_cycles: 4,
            samples_per_cycle: 128,
            ode: Dopri5Options::new(Tolerances::new(1e-7, 1e-7)),
        }
    }
}

/// Steady-state summary of one run (model units; per cycle for works).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SteadyState {
    /// Drive frequency in cycles per model time unit (Hz for dimensional models).
    pub frequency: f64,
    /// First-harmonic (sine-fit) wing amplitude θ_o (Eq 1.14).
    pub amplitude: f64,
    /// Phase ψ of θ = θ_o sin(ωt + ψ) relative to the drive sin ωt (rad, (−π, π]).
    pub phase: f64,
    /// Mean wing angle over the analysed cycles.
    pub mean: f64,
    /// Half the peak-to-peak wing excursion.
    pub half_range: f64,
    /// RMS of (θ − sine fit) / θ_o: non-sinusoidality.
    pub fit_error: f64,
    /// Drive amplitude (φ0, T0 or â).
    pub drive_amplitude: f64,
    /// amplitude / drive_amplitude: the kinematic gain G_K (Eq 1.15) for the
    /// series models.
    pub gain: f64,
    /// Weis-Fogh number of the motion, I/(Γ θ_o) (Eq 1.6).
    pub weis_fogh: f64,
    /// Reduced stiffness k/(I ω²) (Eq 1.9).
    pub reduced_stiffness: f64,
    /// Net actuator work per cycle.
    pub work_input: f64,
    /// Rectified (positive-only) actuator work per cycle (Eq 1.23).
    pub work_input_positive: f64,
    /// Aerodynamic work per cycle (Eq 1.22).
    pub work_aero: f64,
    /// Structural-damping work per cycle.
    pub work_damping: f64,
    /// Change of stored energy per cycle over the analysed window.
    pub energy_drift: f64,
    /// (W_in − W_aero − W_damp − ΔE) / W_in: energy-balance residual.
    pub energy_residual: f64,
    /// Dynamic efficiency η = W_aero / W_tot (Eq 1.21), W_tot rectified.
    pub efficiency: f64,
    /// Eq 1.23 taken literally, W_tot = ∮ R(T_motor) dθ = ∮ R(T_motor θ') dt
    /// (the actuator torque against the *wing* angle; equal to `efficiency`
    /// for the parallel wing).
    pub efficiency_wing_angle: f64,
    /// Mean actuator power (W_in × frequency).
    pub mean_power: f64,
    /// Cycles analysed.
    pub cycles: usize,
    /// State at the end of the run.
    pub final_state: Vec<f64>,
    /// Integrator counters.
    pub stats: Stats,
}

/// Run `sys` from `y0` at t = 0 for `opts.total_cycles` drive cycles and
/// analyse the last `opts.measure_cycles` (see [`SteadyState`]).
pub fn steady_state<W: DrivenWing>(
    sys: &W,
    y0: &[f64],
    opts: &SteadyOptions,
) -> Result<SteadyState, OdeError> {
    let w = sys.omega();
    let period = 2.0 * PI / w;
    let total = opts.total_cycles.max(1);
    let m = opts.measure_cycles.clamp(1, total);
    let spc = opts.samples_per_cycle.max(8);
    let t_end = total as f64 * period;
    let t_start = (total - m) as f64 * period;
    let n_samples = m * spc;
    let dt = period / spc as f64;
    let grid: Vec<f64> = (0..=n_samples)
        .map(|i| {
            if i == n_samples {
                t_end
            } else {
                t_start + i as f64 * dt
            }
        })
        .collect();
    let (mut sa, mut ca, mut sum) = (0.0, 0.0, 0.0);
    let (mut wi, mut wip, mut wa, mut wd, mut wth) = (0.0, 0.0, 0.0, 0.0, 0.0);
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    let mut thetas = Vec::with_capacity(n_samples);
    let mut e_start = 0.0;
    let mut e_end = 0.0;
    let mut final_state = y0.to_vec();
    let mut idx = 0usize;
    let stats = dopri5_dense(sys, 0.0, y0, &grid, &opts.ode, |t, y| {
        if idx == 0 {
            e_start = sys.stored_energy(t, y);
        }
        // Works by the trapezoidal rule over the window (end samples weighted
        // 1/2): exact to spectral accuracy for periodic motion and O(dt²) when
        // a transient at another frequency remains.
        let wt = if idx == 0 || idx == n_samples {
            0.5
        } else {
            1.0
        };
        let p = sys.powers(t, y);
        wi += wt * p.input;
        wip += wt * p.input.max(0.0);
        wth += wt * (sys.actuator_torque(t, y) * y[1]).max(0.0);
        wa += wt * p.aero;
        wd += wt * p.damping;
        if idx < n_samples {
            let ph = w * t;
            let (s, c) = ph.sin_cos();
            sa += y[0] * s;
            ca += y[0] * c;
            sum += y[0];
            lo = lo.min(y[0]);
            hi = hi.max(y[0]);
            thetas.push((ph, y[0]));
        } else {
            e_end = sys.stored_energy(t, y);
            final_state.copy_from_slice(y);
        }
        idx += 1;
    })?;
    let nf = n_samples as f64;
    // Least-squares sine fit at the drive frequency = Fourier projection over
    // whole, uniformly sampled cycles: θ ≈ mean + a sin ωt + b cos ωt.
    let a = 2.0 * sa / nf;
    let b = 2.0 * ca / nf;
    let mean = sum / nf;
    let amplitude = a.hypot(b);
    let phase = b.atan2(a);
    let mut se = 0.0;
    for &(ph, th) in &thetas {
        let r = th - mean - a * ph.sin() - b * ph.cos();
        se += r * r;
    }
    let fit_error = if amplitude > 0.0 {
        (se / nf).sqrt() / amplitude
    } else {
        0.0
    };
    let mf = m as f64;
    let per_cycle = dt / mf;
    let (work_input, work_input_positive, work_aero, work_damping) = (
        wi * per_cycle,
        wip * per_cycle,
        wa * per_cycle,
        wd * per_cycle,
    );
    let energy_drift = (e_end - e_start) / mf;
    let energy_residual = if work_input != 0.0 {
        (work_input - work_aero - work_damping - energy_drift) / work_input
    } else {
        0.0
    };
    let (inertia, drag) = sys.inertia_and_drag();
    let drive_amplitude = sys.drive_amplitude();
    Ok(SteadyState {
        frequency: w / (2.0 * PI),
        amplitude,
        phase,
        mean,
        half_range: 0.5 * (hi - lo),
        fit_error,
        drive_amplitude,
        gain: amplitude / drive_amplitude,
        weis_fogh: weis_fogh_number(inertia, drag, amplitude),
        reduced_stiffness: reduced_stiffness(sys.stiffness(), inertia, w),
        work_input,
        work_input_positive,
        work_aero,
        work_damping,
        energy_drift,
        energy_residual,
        efficiency: if work_input_positive > 0.0 {
            work_aero / work_input_positive
        } else {
            0.0
        },
        efficiency_wing_angle: if wth > 0.0 {
            work_aero / (wth * per_cycle)
        } else {
            0.0
        },
        mean_power: work_input * w / (2.0 * PI),
        cycles: m,
        final_state,
        stats,
    })
}

/// Sampled trajectory (for plots, `--trajectory` and reference tests).
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct Trajectory {
    pub t: Vec<f64>,
    /// Wing angle θ (or q).
    pub wing_angle: Vec<f64>,
    /// Wing angular velocity.
    pub wing_velocity: Vec<f64>,
    /// Drive: motor angle φ (series) or torque (parallel).
    pub drive: Vec<f64>,
    /// Actuator torque.
    pub actuator_torque: Vec<f64>,
}

/// Sample `sys` from `y0` at t = 0 on `t = 0, dt, ..., n dt`.
pub fn trajectory<W: DrivenWing>(
    sys: &W,
    y0: &[f64],
    dt: f64,
    n: usize,
    ode: &Dopri5Options,
) -> Result<Trajectory, OdeError> {
    let mut out = Trajectory::default();
    crate::ode::dopri5_uniform(sys, 0.0, dt, n, y0, ode, |t, y| {
        out.t.push(t);
        out.wing_angle.push(y[0]);
        out.wing_velocity.push(y[1]);
        out.drive.push(sys.drive(t));
        out.actuator_torque.push(sys.actuator_torque(t, y));
    })?;
    Ok(out)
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

/// Result of a self-consistent non-dimensional run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NondimResult {
    pub arrangement: Arrangement,
    /// Target Weis-Fogh number (appears in the equation).
    pub n: f64,
    pub khat: f64,
    pub gamma: f64,
    /// Drive that gives unit first-harmonic amplitude.
    pub drive: f64,
    /// Drive iterations used.
    pub iterations: usize,
    /// Whether |amplitude − 1| ≤ tolerance was reached.
    pub converged: bool,
    pub steady: SteadyState,
}

/// Options of [`solve_unit_amplitude`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct NondimOptions {
    /// First run.
    pub steady: SteadyOptions,
    /// Cycles of each later (warm-started) run.
    pub refine_cycles: usize,
    /// Tolerance on |amplitude − 1|.
    pub amplitude_tol: f64,
    pub max_iterations: usize,
    /// Size the runs from the transient decay time instead of the fixed cycle
    /// counts: settling cycles = `settle_efolds` (first run) or
    /// `refine_efolds` (later runs) e-folding times of the linearised damping
    /// γK̂ + 4/(πN), never more than the fixed counts.
    pub adaptive: bool,
    pub settle_efolds: f64,
    pub refine_efolds: f64,
}

impl Default for NondimOptions {
    fn default() -> Self {
        Self {
            steady: SteadyOptions::nondim(),
            refine_cycles: 30,
            amplitude_tol: 1e-4,
            max_iterations: 12,
            adaptive: true,
            settle_efolds: 12.0,
            refine_efolds: 8.0,
        }
    }
}

/// Run the non-dimensional model with the drive adjusted so that the steady
/// first-harmonic amplitude of q is 1, so that `n` is the Weis-Fogh number of
/// the emergent motion (the text does not say how this was done [inference]).
/// Start: harmonic-balance drive and phase; then secant iteration on
/// ln(drive) vs ln(amplitude), warm-starting from the rescaled end state.
pub fn solve_unit_amplitude(
    arrangement: Arrangement,
    n: f64,
    khat: f64,
    gamma: f64,
    opts: &NondimOptions,
) -> Result<NondimResult, OdeError> {
    let (a0, psi) = harmonic_balance(arrangement, n, khat, gamma);
    let mut wing = NondimWing {
        arrangement,
        n,
        khat,
        gamma,
        drive: a0,
    };
    let mut y = vec![psi.sin(), psi.cos()];
    let mut so = opts.steady;
    // Transient e-folding time in cycles: decay rate c/2 per unit τ with the
    // linearised damping c = γK̂ + 2⟨|q'|⟩/N = γK̂ + 4/(πN) about unit motion.
    let efold_cycles = 2.0 / ((gamma * khat + 4.0 / (PI * n)) * 2.0 * PI);
    let cycles_for = |efolds: f64, cap: usize| -> usize {
        let c = (efolds * efold_cycles).ceil() as usize + so.measure_cycles;
        // at least four settling cycles, but never beyond the cap (a short
        // user-set run wins over the settling rule instead of panicking)
        c.max(so.measure_cycles + 4)
            .min(cap.max(so.measure_cycles + 1))
    };
    if opts.adaptive {
        so.total_cycles = cycles_for(opts.settle_efolds, opts.steady.total_cycles);
    }
    let mut prev: Option<(f64, f64)> = None;
    let mut iterations = 0;
    loop {
        iterations += 1;
        let st = steady_state(&wing, &y, &so)?;
        let amp = st.amplitude;
        let done = (amp - 1.0).abs() <= opts.amplitude_tol;
        if done || iterations >= opts.max_iterations || !(amp > 0.0) {
            return Ok(NondimResult {
                arrangement,
                n,
                khat,
                gamma,
                drive: wing.drive,
                iterations,
                converged: done,
                steady: st,
            });
        }
        let (la, lr) = (wing.drive.ln(), amp.ln());
        let slope = match prev {
            Some((pa, pr)) if (la - pa).abs() > 1e-12 => ((lr - pr) / (la - pa)).clamp(0.25, 2.0),
            _ => 1.0,
        };
        prev = Some((la, lr));
        let new_drive = (la - lr / slope).exp();
        let scale = new_drive / wing.drive;
        y = st.final_state.iter().map(|v| v * scale).collect();
        wing.drive = new_drive;
        so.total_cycles = if opts.adaptive {
            cycles_for(opts.refine_efolds, opts.refine_cycles)
        } else {
            opts.refine_cycles.max(so.measure_cycles + 1)
        };
    }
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
