//! The typed designs of the protocols (`[design]` of each twin kind), as
//! the protocol files spell them; the plans turn them into trials.
use std::f64::consts::TAU;

use serde::Deserialize;

use super::robobee;
use super::torque::{InertiaChange, Obstacle, Pulse};
use crate::protocol::{Axis, Protocol, ProtocolError};

/// A named hardware value (spring K1, inertia IA, ...).
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Named {
    pub name: String,
    pub value: f64,
}

/// `ch1_sweep` design (E1.2).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ch1Design {
    /// k_s, N m/rad.
    pub springs: Vec<Named>,
    /// Total inertia I_t (system + added mass), kg m².
    pub inertias: Vec<Named>,
    pub amplitudes_deg: Axis,
    pub frequencies_hz: Axis,
    pub duration_s: f64,
}

/// One Table 2.2 configuration.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ch2Config {
    pub n: u32,
    pub spring: String,
    pub inertia: String,
    /// Target wing amplitude (half peak-to-peak), deg.
    pub amplitude_deg: f64,
    pub frequency_hz: f64,
}

/// Calibration program settings (E2.0).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Calibration {
    pub periods: f64,
    pub tolerance_deg: f64,
    pub max_iterations: usize,
}

/// `ch2_step` design (E2.1).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ch2StepDesign {
    pub springs: Vec<Named>,
    pub inertias: Vec<Named>,
    pub configs: Vec<Ch2Config>,
    /// Which N values run (all by default).
    pub n_values: Vec<u32>,
    pub periods_before: f64,
    pub periods_after: f64,
    pub step_factor: f64,
    pub repeats: u32,
    pub calibration: Calibration,
}

/// `ch2_crossflow` design (E2.2).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ch2FlowDesign {
    pub springs: Vec<Named>,
    pub inertias: Vec<Named>,
    pub configs: Vec<Ch2Config>,
    pub n_values: Vec<u32>,
    /// Periods per pump state.
    pub periods: f64,
    pub pump: Vec<String>,
    pub repeats: u32,
    pub calibration: Calibration,
    /// Periods of the steady state the truth is taken over (default
    /// [`ch2::STEADY_PERIODS`]); the analysis fits the same number
    /// (`ch2_crossflow.crossflow_fit_periods`).
    #[serde(default)]
    pub steady_periods: Option<f64>,
}

/// `spring_tester` design (E1.1).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpringDesign {
    pub springs: Vec<Named>,
    /// Static load test: twist levels visited in order, deg.
    pub static_angles_deg: Axis,
    pub static_hold_s: f64,
    pub static_ramp_deg_s: f64,
    pub cyclic_amplitudes_deg: Axis,
    pub cyclic_frequencies_hz: Axis,
    pub cyclic_cycles: f64,
    pub cyclic_warmup_cycles: f64,
}

/// One explicit trial of a `ch3_async` design (unset fields: design defaults).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ch3Trial {
    pub id: String,
    pub mu: f64,
    pub inertia: Option<f64>,
    pub duration_s: Option<f64>,
    /// `dsa` (default) or `sync` (synchronous comparison forcing).
    pub controller: Option<String>,
    pub sync_torque: Option<f64>,
    pub sync_f_hz: Option<f64>,
    pub pulses: Option<Vec<Pulse>>,
    pub inertia_change: Option<InertiaChange>,
    pub obstacle: Option<Obstacle>,
}

/// `ch3_async` design (E3.1-E3.3).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ch3Design {
    pub stiffness: f64,
    pub inertia: f64,
    pub r3: f64,
    pub kappa: f64,
    pub duration_s: f64,
    pub pulses: Vec<Pulse>,
    /// Trials `mu_<value>` with the defaults.
    #[serde(default)]
    pub mu_sweep: Vec<f64>,
    /// Inertias for trials `I_<value>` at `mu_fixed`.
    #[serde(default)]
    pub inertia_sweep: Vec<f64>,
    pub mu_fixed: Option<f64>,
    #[serde(default)]
    pub trials: Vec<Ch3Trial>,
}

/// Shared part of the Ch4 designs (Table D.2 rig + start pulse). The
/// experimenter's tuned settings (t0/T_n of the free run, the asynchronous
/// gain A and the synchronous torque F_s) are `[twin]` values, fitted by the
/// protocol's `[calibration]`; the grid's F_s was set by hand (§D.1.5) and is
/// given here.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ch4Rig {
    pub stiffness: f64,
    pub inertia: f64,
    pub r4_ratio: f64,
    /// Synchronous torque amplitude F_s set by hand (N m); without it, the
    /// tuned `[twin]` value `sync_torque`.
    pub sync_torque: Option<f64>,
    pub pulses: Vec<Pulse>,
}

/// [`Ch4Rig`] with the experimenter's settings resolved.
#[derive(Debug, Clone)]
pub struct Ch4Gains {
    /// Asynchronous gain A (DC gain of the unit-area kernel), N m s/rad.
    pub async_gain: f64,
    /// Synchronous torque amplitude F_s, N m.
    pub sync_torque: f64,
    /// t0/T_n of the tuned free run (transitions, entrainment).
    pub t0_over_tn: f64,
}

impl Ch4Rig {
    pub fn natural_period(&self) -> f64 {
        TAU * (self.inertia / self.stiffness).sqrt()
    }
    pub fn gains(&self, p: &Protocol) -> Result<Ch4Gains, ProtocolError> {
        let opt = |k: &str| p.twin.get(k).map(|v| v.value);
        Ok(Ch4Gains {
            async_gain: p.param("async_gain")?,
            sync_torque: match self.sync_torque {
                Some(v) => v,
                None => p.param("sync_torque")?,
            },
            t0_over_tn: opt("dsa_t0_over_tn").unwrap_or(f64::NAN),
        })
    }
}

/// `ch4_grid` design (E4.2).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ch4GridDesign {
    pub rig: Ch4Rig,
    pub kr: Axis,
    pub t0_over_tn: Axis,
    pub f_s_hz: f64,
    pub duration_s: f64,
}

/// `ch4_transitions` design (E4.4); t0/T_n is the tuned `[twin]` value.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ch4TransDesign {
    pub rig: Ch4Rig,
    pub f_a_hz: f64,
    pub ratios: Vec<f64>,
    pub hold_async_s: f64,
    pub ramp_s: f64,
    pub hold_sync_s: f64,
    pub cycles: u32,
}

/// `ch4_entrainment` design (E4.3); t0/T_n is the tuned `[twin]` value.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ch4EntrainDesign {
    pub rig: Ch4Rig,
    /// The free asynchronous frequency the settings are tuned at (Hz).
    pub f_a_hz: f64,
    pub f_s_hz: Axis,
    /// F_s* as fractions of F_s.
    pub levels: Vec<f64>,
    pub duration_s: f64,
}

/// One `robobee_dsa` trial.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BeeDsaTrial {
    pub id: String,
    /// mu / I (s^-2), so values carry over between rigs of different inertia.
    pub mu_hat: f64,
    /// Ramp mu_hat linearly to this value over the run.
    pub mu_hat_end: Option<f64>,
    pub vortices: Option<Vec<robobee::Vortex>>,
    pub duration_s: Option<f64>,
}

/// `robobee_dsa` design (E3.4).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BeeDsaDesign {
    pub v_max: f64,
    /// r3 in rad/s.
    pub r3: f64,
    pub kappa: f64,
    pub duration_s: f64,
    pub theta0_deg: f64,
    pub vortices: Vec<robobee::Vortex>,
    pub trials: Vec<BeeDsaTrial>,
}

/// `robobee_transitions` design (E4.5).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BeeTransDesign {
    pub v_max: f64,
    /// r3 (s^-1) and r4/r3 of the dSA kernel.
    pub r3: f64,
    pub r4_ratio: f64,
    pub f_s_hz: Vec<f64>,
    pub sync_s: f64,
    pub ramp_s: f64,
    pub async_s: f64,
    pub theta0_deg: f64,
}

impl BeeTransDesign {
    /// Time to peak of the dSA kernel (s), Eq D.5.
    pub fn t0(&self) -> f64 {
        (1.0 / self.r4_ratio).ln() / ((1.0 - self.r4_ratio) * self.r3)
    }
}
