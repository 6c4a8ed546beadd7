//! The run settings of each model of [`super::simulate`] (our structs, so
//! serde refuses unknown keys) and the Ch4 model's flat parameters, each with
//! the thesis's defaults and the conversion into the library's options.

use crate::async_wing::{AsyncWingParams, LimitCycleSettings};
use crate::ode::{Dopri5Options, Tolerances};
use crate::spring_wing::SteadyOptions;
use crate::synch_asynch::kernel::Kernel;
use crate::synch_asynch::model::{Forcing, HybridModel, Mechanics, SimOptions};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Run settings of the dimensional spring-wings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct DimRun {
    /// Simulated time (s), truncated to whole drive cycles.
    pub(super) duration: f64,
    /// Analysed window at the end (s).
    pub(super) window: f64,
    pub(super) samples_per_cycle: usize,
    pub(super) rtol: f64,
    pub(super) atol: f64,
    /// Most adaptive steps of the integrator (from the run's budget).
    #[serde(skip, default = "adaptive_steps")]
    pub(super) max_steps: usize,
}

impl Default for DimRun {
    /// §1.3.1–1.3.2: 30 s runs, ode45 tolerances 1e-6 / 1e-3; the Ch1 sweep's
    /// 10 s analysis window.
    fn default() -> Self {
        Self {
            duration: 30.0,
            window: 10.0,
            samples_per_cycle: 128,
            rtol: Tolerances::THESIS.rel,
            atol: Tolerances::THESIS.abs,
            max_steps: adaptive_steps(),
        }
    }
}

impl DimRun {
    pub(super) fn options(&self, frequency: f64) -> SteadyOptions {
        let mut o = SteadyOptions::for_duration(frequency, self.duration, self.window);
        o.samples_per_cycle = self.samples_per_cycle;
        o.ode = Dopri5Options::new(Tolerances::new(self.atol, self.rtol));
        o.ode.max_steps = self.max_steps;
        o
    }
}

/// The integrator's default limit on adaptive steps (a stiff request, e.g.
/// a tiny inertia, stops there with a named error).
pub(super) fn adaptive_steps() -> usize {
    Dopri5Options::new(Tolerances::THESIS).max_steps
}

/// Run settings of the non-dimensional wing.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct NondimRun {
    /// Iterate the drive for unit steady amplitude (so N is the motion's).
    pub(super) unit_amplitude: bool,
    /// Drive cycles of a run (the first run when iterating).
    pub(super) cycles: usize,
    /// Last cycles analysed.
    pub(super) measure_cycles: usize,
    pub(super) rtol: f64,
    pub(super) atol: f64,
    /// Most adaptive steps of the integrator (from the run's budget).
    #[serde(skip, default = "adaptive_steps")]
    pub(super) max_steps: usize,
}

impl Default for NondimRun {
    fn default() -> Self {
        let o = SteadyOptions::nondim();
        Self {
            unit_amplitude: true,
            cycles: o.total_cycles,
            measure_cycles: o.measure_cycles,
            rtol: o.ode.tol.rel,
            atol: o.ode.tol.abs,
            max_steps: adaptive_steps(),
        }
    }
}

impl NondimRun {
    pub(super) fn steady(&self) -> SteadyOptions {
        let mut o = SteadyOptions::nondim();
        o.total_cycles = self.cycles;
        o.measure_cycles = self.measure_cycles;
        o.ode = Dopri5Options::new(Tolerances::new(self.atol, self.rtol));
        o.ode.max_steps = self.max_steps;
        o
    }
}

/// Run settings of the linear oscillator.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct OscRun {
    /// Forcing cycles simulated from rest.
    pub(super) cycles: usize,
    /// Last cycles analysed.
    pub(super) measure_cycles: usize,
    pub(super) rtol: f64,
    pub(super) atol: f64,
    /// Most adaptive steps of the integrator (from the run's budget).
    #[serde(skip, default = "adaptive_steps")]
    pub(super) max_steps: usize,
}

impl Default for OscRun {
    fn default() -> Self {
        Self {
            cycles: 60,
            measure_cycles: 4,
            rtol: 1e-10,
            atol: 1e-12,
            max_steps: adaptive_steps(),
        }
    }
}

/// Run settings of the asynchronous spring-wing ([`LimitCycleSettings`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct AsyncRun {
    pub(super) theta0: f64,
    pub(super) periods: f64,
    pub(super) window: f64,
    pub(super) samples_per_period: usize,
    pub(super) rtol: f64,
    pub(super) atol: f64,
    pub(super) min_amplitude: f64,
}

impl From<LimitCycleSettings> for AsyncRun {
    fn from(s: LimitCycleSettings) -> Self {
        Self {
            theta0: s.theta0,
            periods: s.periods,
            window: s.window,
            samples_per_period: s.samples_per_period,
            rtol: s.tol.rel,
            atol: s.tol.abs,
            min_amplitude: s.min_amplitude,
        }
    }
}

impl AsyncRun {
    pub(super) fn settings(&self) -> LimitCycleSettings {
        LimitCycleSettings {
            theta0: self.theta0,
            periods: self.periods,
            window: self.window,
            samples_per_period: self.samples_per_period,
            tol: Tolerances::new(self.atol, self.rtol),
            min_amplitude: self.min_amplitude,
        }
    }
}

/// Eq 3.25 parameters through serde ([`AsyncWingParams`] is serialise-only).
#[derive(Serialize, Deserialize)]
#[serde(remote = "AsyncWingParams", deny_unknown_fields)]
pub(super) struct AsyncWingParamsDef {
    pub(super) k: f64,
    pub(super) inertia: f64,
    pub(super) gamma: f64,
    pub(super) transmission: f64,
    pub(super) length: f64,
    pub(super) kappa: f64,
    pub(super) r3: f64,
    pub(super) mu: f64,
}

#[derive(Serialize, Deserialize)]
#[serde(transparent)]
pub(super) struct AsyncParams(#[serde(with = "AsyncWingParamsDef")] pub(super) AsyncWingParams);

/// Parameters of the Ch4 model: mechanics (Eq 4.2), forcing (Eq 4.1, D.2–D.7).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct HybridParams {
    pub(super) k: f64,
    pub(super) inertia: f64,
    pub(super) gamma: f64,
    pub(super) transmission: f64,
    pub(super) viscous: f64,
    pub(super) k_r: f64,
    pub(super) t0_over_tn: f64,
    pub(super) kappa: f64,
    pub(super) f_sync: f64,
    pub(super) freq_sync: f64,
    pub(super) async_gain: f64,
}

impl HybridParams {
    /// The given mechanics at K_r = 0.5, t0/T_n = 0.2 (the bridge origin of
    /// Fig 4.3, §4.5), κ = 0.62.
    pub(super) fn with(mech: Mechanics, f_sync: f64, freq_sync: f64, async_gain: f64) -> Self {
        Self {
            k: mech.k,
            inertia: mech.inertia,
            gamma: mech.gamma,
            transmission: mech.transmission,
            viscous: mech.viscous,
            k_r: 0.5,
            t0_over_tn: 0.2,
            kappa: crate::synch_asynch::KAPPA_MSEXTA,
            f_sync,
            freq_sync,
            async_gain,
        }
    }
    /// Table D.1, F_s = 2.72 N, f_s = 25 Hz, and the asynchronous gain that
    /// `tune_async_gain` gives with the thesis options (0.1034, the value the
    /// Ch4 tests regenerate).
    pub(super) fn hawkmoth() -> Self {
        Self::with(Mechanics::hawkmoth(), 2.72, 25.0, HAWKMOTH_TUNED_GAIN)
    }
    /// Table D.2/D.3 mechanics. The text gives no F_s, f_s or gains for the
    /// robots' simulations [example values]: f_s = the natural frequency,
    /// F_s for about 1 rad amplitude at resonance by the quadratic-drag
    /// balance F_s/T = (8/3π) Γ ω² θ², the gain scaled from the hawkmoth's by
    /// F_s and 1/ω_n.
    pub(super) fn robot(mech: Mechanics) -> Self {
        let wn = mech.omega_n();
        let f_sync = 8.0 / (3.0 * PI) * mech.gamma * wn * wn * mech.transmission;
        let moth = Mechanics::hawkmoth();
        let gain = HAWKMOTH_TUNED_GAIN / 2.72 * f_sync * moth.omega_n() / wn;
        Self::with(mech, f_sync, wn / (2.0 * PI), gain)
    }
    pub(super) fn model(&self) -> HybridModel {
        let mech = Mechanics {
            k: self.k,
            inertia: self.inertia,
            gamma: self.gamma,
            transmission: self.transmission,
            viscous: self.viscous,
        };
        HybridModel {
            mech,
            forcing: Forcing {
                k_r: self.k_r,
                f_sync: self.f_sync,
                freq_sync: self.freq_sync,
                async_gain: self.async_gain,
                kernel: Kernel::from_t0(self.t0_over_tn * mech.natural_period(), self.kappa),
            },
        }
    }
}

/// Hawkmoth asynchronous gain from `tune_async_gain` (thesis options).
pub(super) const HAWKMOTH_TUNED_GAIN: f64 = 0.103368643590339;

/// Run settings of the Ch4 model (§D.1.4: Δt = 1e-4 s, 5 s, φ(0) = 0.1 rad).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct HybridRun {
    pub(super) dt: f64,
    pub(super) duration: f64,
    pub(super) phi0: f64,
    /// Analysed fraction at the end of the run.
    pub(super) window: f64,
    pub(super) power_cycles: usize,
    /// Keep every n-th sample in the trajectory.
    pub(super) trajectory_every: usize,
}

impl HybridRun {
    pub(super) fn thesis(dt: f64) -> Self {
        let o = SimOptions::thesis();
        Self {
            dt,
            duration: o.duration,
            phi0: o.phi0,
            window: o.window,
            power_cycles: o.power_cycles,
            trajectory_every: 1,
        }
    }
    pub(super) fn options(&self) -> SimOptions {
        SimOptions {
            dt: self.dt,
            duration: self.duration,
            phi0: self.phi0,
            window: self.window,
            power_cycles: self.power_cycles,
            ..SimOptions::thesis()
        }
    }
}

// ---------------------------------------------------------------------------
