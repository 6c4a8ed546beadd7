//! The Ch4 model itself: body mechanics (Eq 4.2), antagonistic muscles with
//! synchronous and delayed-stretch-activated forcing (Eq 4.1, D.6–D.7), and
//! the numerical options of a run. Running it is [`super::run`]'s.

use super::kernel::{FirConvention, Kernel};
use crate::ode::FixedMethod;
use serde::Serialize;

/// Spring-wing mechanics of Eq 4.2: F_m/T = Iφ̈ + Γ|φ̇|φ̇ + (k/T²)φ (+ c_v φ̇).
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct Mechanics {
    /// Stiffness k (N m⁻¹, or N m rad⁻¹ when T = 1).
    pub k: f64,
    /// Inertia I (kg m²).
    pub inertia: f64,
    /// Quadratic drag coefficient Γ (kg m²).
    pub gamma: f64,
    /// Transmission ratio T (rad m⁻¹; 1 for the robots).
    pub transmission: f64,
    /// Optional linear damping c_v (N m s rad⁻¹); 0 in the thesis.
    pub viscous: f64,
}

impl Mechanics {
    /// Table D.1 (*M. sexta*): k = 2582 N m⁻¹, I = 5.69e-8, Γ = 3.69e-8,
    /// T = 2230 rad m⁻¹.
    pub fn hawkmoth() -> Self {
        Self {
            k: 2582.0,
            inertia: 5.69e-8,
            gamma: 3.69e-8,
            transmission: 2230.0,
            viscous: 0.0,
        }
    }
    /// Table D.2 roboflapper: k = 0.525 N m rad⁻¹, I = 0.0023, Γ = 0.0017, T = 1.
    pub fn roboflapper() -> Self {
        Self {
            k: 0.525,
            inertia: 0.0023,
            gamma: 0.0017,
            transmission: 1.0,
            viscous: 0.0,
        }
    }
    /// Table D.3 robobee: k = 197.7 (read as N m⁻¹), I = 5.55e-11,
    /// Γ = 5.68e-11, T = 3333 rad m⁻¹.
    pub fn robobee() -> Self {
        Self {
            k: 197.7,
            inertia: 5.55e-11,
            gamma: 5.68e-11,
            transmission: 3333.0,
            viscous: 0.0,
        }
    }
    /// Rotational stiffness k/T².
    pub fn k_rot(&self) -> f64 {
        self.k / (self.transmission * self.transmission)
    }
    pub fn omega_n(&self) -> f64 {
        (self.k_rot() / self.inertia).sqrt()
    }
    /// Natural period, Eq 4.3 with the rotational stiffness k/T² (§X.40).
    pub fn natural_period(&self) -> f64 {
        2.0 * std::f64::consts::PI / self.omega_n()
    }
}

/// How the dSA convolution is evaluated.
#[derive(Debug, Clone, Copy, Serialize, PartialEq, Eq)]
pub enum DsaImpl {
    /// Direct FIR tap sum (§D.1.3), O(taps) per step.
    Fir,
    /// Exact O(1) recursive equivalent of the truncated FIR.
    Recursive,
    /// O(1) recursion of the untruncated sampled kernel.
    RecursiveUntruncated,
}

/// Which velocity the filter sees.
#[derive(Debug, Clone, Copy, Serialize, PartialEq, Eq)]
pub enum VelocityInput {
    /// The integrator's angular velocity at each step (the text: "the wing
    /// rotational velocity is then an input").
    Exact,
    /// Backward difference of the position, 0 at t = 0 (Simulink Derivative
    /// block, reference code).
    BackwardDifference,
}

/// Where the tension-only saturation sits in each muscle block.
#[derive(Debug, Clone, Copy, Serialize, PartialEq, Eq)]
pub enum Saturation {
    /// §D.1.4: the synchronous and the asynchronous force of each muscle are
    /// saturated separately, then weighted and summed.
    Separate,
    /// Fig 4.4b caption: the weighted sum is saturated.
    Sum,
}

/// Numerical and modelling options of one run.
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct SimOptions {
    /// Fixed step Δt (s); also the FIR sample time.
    pub dt: f64,
    /// Duration (s).
    pub duration: f64,
    /// Initial wing angle (rad).
    pub phi0: f64,
    pub method: FixedMethod,
    pub dsa: DsaImpl,
    pub fir: FirConvention,
    pub velocity: VelocityInput,
    pub saturation: Saturation,
    /// Analysis window: the last `window` fraction of the run.
    pub window: f64,
    /// Whole cycles used for the power integral.
    pub power_cycles: usize,
}

impl SimOptions {
    /// §D.1.4: Δt = 1e-4 s, 5 s, φ(0) = 0.1 rad, ode3, analysis of the last
    /// 2.5 s, power over 5 periods; FIR per the text with the O(1) exact
    /// recursion; the integrator's velocity.
    pub fn thesis() -> Self {
        Self {
            dt: 1e-4,
            duration: 5.0,
            phi0: 0.1,
            method: FixedMethod::Ode3,
            dsa: DsaImpl::Recursive,
            fir: FirConvention::Text,
            velocity: VelocityInput::Exact,
            saturation: Saturation::Separate,
            window: 0.5,
            power_cycles: 5,
        }
    }
    /// Public-code conventions (reference-notes.md): 10 s at 10 kHz, backward
    /// difference velocity, reference FIR normalisation, power over 5 periods
    /// (10 zero-crossing intervals), FFT over the last half (the reference
    /// uses the whole trace; see [`super::analysis`]).
    pub fn reference() -> Self {
        Self {
            duration: 10.0,
            fir: FirConvention::Reference,
            velocity: VelocityInput::BackwardDifference,
            ..Self::thesis()
        }
    }
    pub fn steps(&self) -> usize {
        (self.duration / self.dt).round() as usize
    }
}

/// Forcing of Eq 4.1 for one run.
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct Forcing {
    /// Interpolation factor K_r ∈ [0, 1].
    pub k_r: f64,
    /// Synchronous amplitude F_s (N), zero-to-peak.
    pub f_sync: f64,
    /// Synchronous frequency f_s (Hz).
    pub freq_sync: f64,
    /// Asynchronous gain μF_a/(LT) of Eq D.7 (N per unit filter output, i.e.
    /// N rad⁻¹ with [`FirConvention::Text`]).
    pub async_gain: f64,
    /// dSA kernel.
    pub kernel: Kernel,
}

/// A full Ch4 model: mechanics + forcing.
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct HybridModel {
    pub mech: Mechanics,
    pub forcing: Forcing,
}

/// Default asynchronous gain for the hawkmoth with the text convention: the
/// public code's starting value asynch_gain = 1/75000 times its gain constant
/// (≈ F_s) times fs, i.e. 2.72/75000·1e4 ≈ 0.363 N rad⁻¹. The thesis tunes
/// this (§D.1.4); see [`super::tuning`].
pub const HAWKMOTH_ASYNC_GAIN_START: f64 = 2.72 / 75000.0 * 1e4;

impl HybridModel {
    /// *M. sexta*: Table D.1 mechanics, F_s = 2.72 N, f_s = 25 Hz, κ = 0.62,
    /// the given K_r, t0/T_n and asynchronous gain.
    pub fn hawkmoth(k_r: f64, t0_over_tn: f64, async_gain: f64) -> Self {
        let mech = Mechanics::hawkmoth();
        let t0 = t0_over_tn * mech.natural_period();
        Self {
            mech,
            forcing: Forcing {
                k_r,
                f_sync: 2.72,
                freq_sync: 25.0,
                async_gain,
                kernel: Kernel::from_t0(t0, super::kernel::KAPPA_MSEXTA),
            },
        }
    }
    /// Any mechanics (e.g. [`Mechanics::roboflapper`], [`Mechanics::robobee`])
    /// with synchronous amplitude/frequency, gain and κ given explicitly (the
    /// text gives no F_s, f_s or gains for the robots' simulations).
    #[allow(clippy::too_many_arguments)]
    pub fn with_mechanics(
        mech: Mechanics,
        k_r: f64,
        t0_over_tn: f64,
        f_sync: f64,
        freq_sync: f64,
        async_gain: f64,
        kappa: f64,
    ) -> Self {
        Self {
            mech,
            forcing: Forcing {
                k_r,
                f_sync,
                freq_sync,
                async_gain,
                kernel: Kernel::from_t0(t0_over_tn * mech.natural_period(), kappa),
            },
        }
    }
    /// Same model with another K_r and t0/T_n.
    pub fn with_point(mut self, k_r: f64, t0_over_tn: f64) -> Self {
        self.forcing.k_r = k_r;
        self.forcing.kernel = Kernel::from_t0(
            t0_over_tn * self.mech.natural_period(),
            self.forcing.kernel.kappa,
        );
        self
    }
    pub fn t0_over_tn(&self) -> f64 {
        self.forcing.kernel.t0() / self.mech.natural_period()
    }
}

/// Forces of the two antagonistic muscles (tension ≥ 0) and the net force
/// on the wing coordinate (positive = +φ).
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct MuscleForces {
    pub upstroke: f64,
    pub downstroke: f64,
    pub net: f64,
}

/// Muscle blocks of Fig 4.4b–c. `sync_phase` = 2π f_s t; `filtered` =
/// (g * φ̇)(t) (filter output for the upstroke muscle, whose length grows
/// with +φ). Stretch produces tension; the upstroke muscle pulls towards −φ
/// and its sine has phase 0, the downstroke muscle pulls towards +φ, sees
/// −φ̇ and has phase π.
pub fn muscle_forces(f: &Forcing, sync_phase: f64, filtered: f64, sat: Saturation) -> MuscleForces {
    let s_up = f.f_sync * sync_phase.sin();
    let s_dn = -s_up; // sin(θ + π) = −sin θ
    let a_up = f.async_gain * filtered;
    let a_dn = -a_up;
    let (kr, ka) = (f.k_r, 1.0 - f.k_r);
    let (up, dn) = match sat {
        Saturation::Separate => (
            kr * s_up.max(0.0) + ka * a_up.max(0.0),
            kr * s_dn.max(0.0) + ka * a_dn.max(0.0),
        ),
        Saturation::Sum => (
            (kr * s_up + ka * a_up).max(0.0),
            (kr * s_dn + ka * a_dn).max(0.0),
        ),
    };
    MuscleForces {
        upstroke: up,
        downstroke: dn,
        net: dn - up,
    }
}

/// Net force on φ given s = sin(2π f_s t) and the filter output: equal (to
/// rounding) to `muscle_forces(..).net` for either saturation placement,
/// since max(0, x) − max(0, −x) = x.
#[inline]
pub fn net_force(f: &Forcing, sync_sin: f64, filtered: f64) -> f64 {
    -(f.k_r * f.f_sync * sync_sin + (1.0 - f.k_r) * f.async_gain * filtered)
}
