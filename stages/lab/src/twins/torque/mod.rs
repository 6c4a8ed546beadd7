//! Torque-controlled roboflapper (Ch3, Ch4): a brushless motor (ODrive
//! D6374, closed-loop torque control) drives the wing shaft directly; the
//! silicone spring acts in parallel (shaft to frame); wing in water. A
//! real-time controller runs at its own rate (1 kHz, with tick jitter) on
//! the quantised encoder angle, differentiates it (backward difference) and
//! computes a torque command that reaches the motor after a USB latency and
//! the drive's current-loop lag, saturated at the current limit.
//!
//! Physics beyond the analysis models: LuGre bearing friction, spring
//! hysteresis ([`crate::spring::SpringModel`]), motor cogging, drag with a
//! wake lag and Reynolds/amplitude-dependent coefficient, added mass, a
//! Hunt–Crossley contact with a block the post cannot cross (from the side it
//! is on when the block arrives), a mid-run inertia change with
//! conservation of angular momentum, encoder quantisation, DAQ jitter.
//!
//! The rig's mechanics are in [`physics`], its real-time program in
//! [`controller`]; [`steady`] measures a record's steady motion and
//! [`observe`] holds the calibration observables.
use std::collections::VecDeque;

use serde::Deserialize;

use crate::daq::{Encoder, hermite, rk4, sample_times};
use crate::protocol::{Protocol, ProtocolError};
use crate::rng::Rng;
use crate::spring::NB;

mod controller;
pub mod observe;
mod physics;
pub mod steady;

pub use crate::twins::combined::kernel;
pub use observe::{OBSERVE_RUN_S, observe_ch4, observe_grid};
use physics::{Block, Physics};
pub use steady::{Motion, extremes_between, motion, motion_of};

pub const PARAMS: &[&str] = &[
    "drag_coefficient_gamma",
    "encoder_cpr",
    "wing_span",
    "wing_chord",
    "control_rate_hz",
    "usb_latency",
    "current_loop_lag",
    "torque_limit",
    "cogging_torque",
    "cogging_periods",
    "coulomb_torque",
    "stiction_ratio",
    "stribeck_velocity",
    "presliding_angle",
    "bearing_viscous",
    "spring_loss_factor",
    "spring_stiffening",
    "spring_viscous",
    "wake_lag",
    "wake_fraction",
    "water_viscosity",
    "drag_re_exponent",
    "drag_re_ref",
    "drag_kc_coeff",
    "drag_kc_ref",
    "amplitude_filter",
    "contact_stiffness",
    "contact_damping",
    "encoder_noise_counts",
    "daq_jitter",
    "daq_tick_ns",
    "sim_dt",
    "trial_viscosity_cv",
    "trial_stiffness_cv",
    "trial_friction_cv",
];

/// The experimenter's setting of the Ch4 grid that is tuned (App D.1.5): the
/// asynchronous gain.
pub const CH4_GRID_SETTINGS: &[&str] = &["async_gain"];
/// ... and of the transitions and entrainment runs: also the synchronous
/// torque that gives the same amplitude at f_s = f_a (E4.4).
pub const CH4_SETTINGS: &[&str] = &["dsa_t0_over_tn", "async_gain", "sync_torque"];

/// A torque pulse that starts the oscillation.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Pulse {
    pub time_s: f64,
    pub torque: f64,
    pub width_s: f64,
}

/// Extra inertia added at a time (mass placed on the inertia plate).
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct InertiaChange {
    pub time_s: f64,
    pub inertia: f64,
}

/// A rigid block brought into the post's path at `angle_deg` between two
/// times. The post cannot cross it from the side it is on when the block
/// arrives. With `behind_post`, the experimenter slides the block in at the
/// first instant after `insert_s` at which the post has swung past it (farther
/// from the rest angle), so the post meets it on its way back and the spring
/// then holds the post against it; otherwise the block arrives at `insert_s`
/// wherever the post is.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Obstacle {
    pub insert_s: f64,
    pub remove_s: f64,
    pub angle_deg: f64,
    #[serde(default)]
    pub behind_post: bool,
}

/// The controller the real-time program runs.
#[derive(Debug, Clone)]
pub enum Controller {
    /// Eq 3.15 on the differentiated encoder angle (Tustin biquad).
    Dsa { mu: f64, r3: f64, kappa: f64 },
    /// Pure synchronous torque.
    Sync { torque: f64, f_hz: f64 },
    /// Ch4 combined forcing: K_r·F_s·sin(2π f_s t) − (1 − K_r)·A·FIR(v),
    /// kernel e^(−r4 t) − e^(−r3 t) (unit area), K_r piecewise linear in t.
    Combined {
        t0: f64,
        r4_ratio: f64,
        async_gain: f64,
        sync_torque: f64,
        f_s: f64,
        kr: Vec<(f64, f64)>,
        /// Synchronous torque added regardless of K_r (superposition).
        sync_fixed: f64,
    },
}

/// One run of the rig.
#[derive(Debug, Clone)]
pub struct Run {
    pub stiffness: f64,
    pub inertia: f64,
    pub duration: f64,
    pub controller: Controller,
    pub pulses: Vec<Pulse>,
    pub inertia_change: Option<InertiaChange>,
    pub obstacle: Option<Obstacle>,
}

/// Logged output, and the twin's own state at the sample instants (never
/// logged: the truth is computed from it).
pub struct Output {
    pub time_ns: Vec<u64>,
    pub wing_counts: Vec<i32>,
    pub torque_cmd: Vec<f32>,
    pub torque_sync: Vec<f32>,
    pub torque_async: Vec<f32>,
    pub kr: Vec<f32>,
    pub cpr: u32,
    /// Sample instants (s).
    pub t: Vec<f64>,
    /// True wing angle (rad) and angular velocity (rad/s).
    pub true_angle: Vec<f64>,
    pub true_velocity: Vec<f64>,
    /// Torque the motor applies (N m): the command after latency, current
    /// loop and current limit.
    pub applied_torque: Vec<f64>,
    /// Intervals (s) during which the post touches the obstacle.
    pub contacts: Vec<(f64, f64)>,
    /// The trial's true stiffness (N m/rad, with its day-to-day variation).
    pub stiffness: f64,
}

/// State size: the shaft's six states and the spring's internal ones.
const N: usize = 6 + NB;

pub fn simulate(p: &Protocol, run: &Run, rng: &mut Rng) -> Result<Output, ProtocolError> {
    let g = |k: &str| p.param(k);
    let m_nu = rng.vary(1.0, g("trial_viscosity_cv")?);
    let m_k = rng.vary(1.0, g("trial_stiffness_cv")?);
    let m_f = rng.vary(1.0, g("trial_friction_cv")?);
    let mut r_t = rng.fork("daq");
    let mut r_e = rng.fork("wing_encoder");
    let rig = Physics::new(p, run.stiffness * m_k, m_nu, m_f)?;
    let rate = g("control_rate_hz")?;
    let latency = g("usb_latency")?;
    let h = g("sim_dt")?;
    let cpr = g("encoder_cpr")? as u32;
    let enc = Encoder::new(cpr, g("encoder_noise_counts")?, &mut r_e);
    let (ts, time_ns) = sample_times(
        rate,
        run.duration,
        g("daq_jitter")?,
        g("daq_tick_ns")? as u64,
        &mut r_t,
    );
    let n = ts.len();
    let mut controller = controller::RealTime::new(&run.controller, 1.0 / rate);
    let mut queue: VecDeque<(f64, f64)> = VecDeque::new();
    let mut cmd_applied = 0.0;
    let mut inertia = run.inertia;
    let mut changed = false;
    let mut block = Block::default();
    let mut out = Output {
        time_ns,
        wing_counts: Vec::with_capacity(n),
        torque_cmd: Vec::with_capacity(n),
        torque_sync: Vec::with_capacity(n),
        torque_async: Vec::with_capacity(n),
        kr: Vec::with_capacity(n),
        cpr,
        t: ts.clone(),
        true_angle: Vec::with_capacity(n),
        true_velocity: Vec::with_capacity(n),
        applied_torque: Vec::with_capacity(n),
        contacts: Vec::new(),
        stiffness: run.stiffness * m_k,
    };
    let mut x = [0.0f64; N];
    let mut t = 0.0;
    let mut k = 0usize;
    while k < n {
        if let Some(ic) = &run.inertia_change
            && !changed
            && t >= ic.time_s
        {
            // angular momentum is conserved: the velocity drops
            x[1] *= inertia / ic.inertia;
            inertia = ic.inertia;
            changed = true;
        }
        while let Some(&(ta, v)) = queue.front() {
            if ta <= t + 0.5 * h {
                cmd_applied = v;
                queue.pop_front();
            } else {
                break;
            }
        }
        let obstacle = block.at(run.obstacle.as_ref(), t, x[0], &mut out.contacts);
        let pulse: f64 = run
            .pulses
            .iter()
            .filter(|q| t >= q.time_s && t < q.time_s + q.width_s)
            .map(|q| q.torque)
            .sum();
        let gam = rig.drag_coefficient(&x);
        let mut f = |_t: f64, s: &[f64; N], d: &mut [f64; N]| {
            rig.rates(s, d, inertia, gam, pulse, cmd_applied, obstacle)
        };
        let x1 = rk4(&x, t, h, &mut f);
        let t1 = t + h;
        while k < n && ts[k] <= t1 {
            let s = ((ts[k] - t) / h).clamp(0.0, 1.0);
            let th = hermite(x[0], x[1], x1[0], x1[1], h, s);
            out.true_angle.push(th);
            out.true_velocity.push(x[1] + s * (x1[1] - x[1]));
            out.applied_torque.push(x[5] + s * (x1[5] - x[5]));
            let c = enc.count(th, &mut r_e);
            let ang = springwing_ingest::counts_to_rad(c, cpr);
            let (cmd, sync, asy, kr) = controller.tick(&run.controller, k, ang);
            queue.push_back((ts[k] + latency, cmd));
            out.wing_counts.push(c);
            out.torque_cmd.push(cmd as f32);
            out.torque_sync.push(sync as f32);
            out.torque_async.push(asy as f32);
            out.kr.push(kr as f32);
            k += 1;
        }
        x = x1;
        t = t1;
    }
    block.finish(t, &mut out.contacts);
    Ok(out)
}
