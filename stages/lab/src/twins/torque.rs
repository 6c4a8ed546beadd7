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
use std::collections::VecDeque;
use std::f64::consts::{FRAC_PI_2, TAU};

use serde::Deserialize;

use super::{Ch4Gains, Ch4Rig};
use crate::daq::{Encoder, hermite, rk4, sample_times};
use crate::friction::bristle_rate;
use crate::protocol::{Protocol, ProtocolError};
use crate::rng::Rng;
use crate::spring::{NB, SpringModel};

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

fn kr_at(s: &[(f64, f64)], t: f64) -> f64 {
    if s.is_empty() {
        return 0.0;
    }
    let i = s.partition_point(|k| k.0 <= t);
    if i == 0 {
        return s[0].1;
    }
    if i >= s.len() {
        return s[s.len() - 1].1;
    }
    let (t0, a) = s[i - 1];
    let (t1, b) = s[i];
    a + (b - a) * (t - t0) / (t1 - t0).max(1e-12)
}

/// The dSA kernel (unit area at step `dt`), cut after it falls below 1 % of
/// its peak.
pub fn kernel(t0: f64, r4_ratio: f64, dt: f64) -> Vec<f64> {
    let r3 = (1.0 / r4_ratio).ln() / ((1.0 - r4_ratio) * t0);
    let r4 = r4_ratio * r3;
    let mut k = Vec::new();
    let mut peak = 0.0f64;
    for j in 0..200_000 {
        let t = j as f64 * dt;
        let v = (-r4 * t).exp() - (-r3 * t).exp();
        peak = peak.max(v);
        k.push(v);
        if t > t0 && v < 0.01 * peak {
            break;
        }
    }
    let area: f64 = k.iter().sum::<f64>() * dt;
    k.iter().map(|v| v / area).collect()
}

const N: usize = 6 + NB;

pub fn simulate(p: &Protocol, run: &Run, rng: &mut Rng) -> Result<Output, ProtocolError> {
    let g = |k: &str| p.param(k);
    let m_nu = rng.vary(1.0, g("trial_viscosity_cv")?);
    let m_k = rng.vary(1.0, g("trial_stiffness_cv")?);
    let m_f = rng.vary(1.0, g("trial_friction_cv")?);
    let mut r_t = rng.fork("daq");
    let mut r_e = rng.fork("wing_encoder");
    let spring = SpringModel::new(
        run.stiffness * m_k,
        g("spring_loss_factor")?,
        g("spring_stiffening")?,
        g("spring_viscous")?,
    );
    let gamma = g("drag_coefficient_gamma")?;
    let span = g("wing_span")?;
    let chord = g("wing_chord")?;
    let rate = g("control_rate_hz")?;
    let latency = g("usb_latency")?;
    let tau_i = g("current_loop_lag")?;
    let t_max = g("torque_limit")?;
    let (cog_a, cog_n) = (g("cogging_torque")?, g("cogging_periods")?);
    let t_c = g("coulomb_torque")? * m_f;
    let t_s = t_c * g("stiction_ratio")?;
    let v_s = g("stribeck_velocity")?;
    let sigma0 = t_c / g("presliding_angle")?;
    let b_v = g("bearing_viscous")?;
    let (tau_w, alpha_w) = (g("wake_lag")?, g("wake_fraction")?);
    let nu = g("water_viscosity")? * m_nu;
    let (re_exp, re_ref) = (g("drag_re_exponent")?, g("drag_re_ref")?);
    let (kc_c, kc_ref) = (g("drag_kc_coeff")?, g("drag_kc_ref")?);
    let tau_a = g("amplitude_filter")?;
    let (k_c, c_c) = (g("contact_stiffness")?, g("contact_damping")?);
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
    let dt_c = 1.0 / rate;
    let r2 = 0.6 * span;
    // controller state
    let mut prev_angle = 0.0;
    let (mut bq_x, mut bq_y) = ([0.0f64; 2], [0.0f64; 2]);
    let biquad = match run.controller {
        Controller::Dsa { mu, r3, kappa } => {
            // Tustin: G(s) = b0 / (s² + a1 s + a0)
            let (b0, a1, a0) = (
                -mu * r3 * (1.0 - kappa),
                r3 * (1.0 + kappa),
                kappa * r3 * r3,
            );
            let c = 2.0 / dt_c;
            let d0 = c * c + a1 * c + a0;
            Some((
                [b0 / d0, 2.0 * b0 / d0, b0 / d0],
                [(2.0 * a0 - 2.0 * c * c) / d0, (c * c - a1 * c + a0) / d0],
            ))
        }
        _ => None,
    };
    let (kern, mut vhist) = match &run.controller {
        Controller::Combined { t0, r4_ratio, .. } => {
            let k = kernel(*t0, *r4_ratio, dt_c);
            let l = k.len();
            (k, VecDeque::from(vec![0.0; l]))
        }
        _ => (Vec::new(), VecDeque::new()),
    };
    let mut queue: VecDeque<(f64, f64)> = VecDeque::new();
    let mut cmd_applied = 0.0;
    let mut inertia = run.inertia;
    let mut changed = false;
    let mut ob_side: Option<f64> = None;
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
    let mut touching = false;
    let mut x = [0.0f64; N];
    let mut t = 0.0;
    let mut k = 0usize;
    while k < n {
        if let Some(ic) = &run.inertia_change
            && !changed
            && t >= ic.time_s
        {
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
        let obstacle = match run.obstacle.as_ref() {
            Some(o) if t >= o.insert_s && t < o.remove_s => {
                let ob = o.angle_deg.to_radians();
                let past = ob.signum() * (x[0] - ob) > 0.0;
                if ob_side.is_none() && (!o.behind_post || past) {
                    // the post stays on the side of the block it is on now
                    ob_side = Some(if x[0] >= ob { -1.0 } else { 1.0 });
                }
                ob_side.map(|side| (ob, side))
            }
            _ => {
                ob_side = None;
                None
            }
        };
        let touch = obstacle.is_some_and(|(ob, side)| side * (x[0] - ob) > 0.0);
        if touch && !touching {
            out.contacts.push((t, t));
        }
        if touching && !touch {
            if let Some(c) = out.contacts.last_mut() {
                c.1 = t;
            }
        }
        touching = touch;
        let pulse: f64 = run
            .pulses
            .iter()
            .filter(|q| t >= q.time_s && t < q.time_s + q.width_s)
            .map(|q| q.torque)
            .sum();
        let gam = {
            let re = (x[1].abs() * span * chord / nu).max(50.0);
            let m_re = (re_ref / re).powf(re_exp).clamp(0.85, 1.5);
            let kc = (2.0 * x[4] * r2 / chord).max(0.3);
            gamma * m_re * (1.0 + kc_c / kc) / (1.0 + kc_c / kc_ref)
        };
        let mut f = |_t: f64, s: &[f64; N], d: &mut [f64; N]| {
            let (th, thd, z, wf, a, tm) = (s[0], s[1], s[2], s[3], s[4], s[5]);
            let tsp = spring.torque(th, thd, &s[6..]);
            spring.rates(th, &s[6..], &mut d[6..]);
            let gf = t_c + (t_s - t_c) * (-(thd / v_s).powi(2)).exp();
            let zd = bristle_rate(thd, z, gf, sigma0);
            let tf = sigma0 * z + 0.5 * 2.0 * (sigma0 * inertia).sqrt() * zd + b_v * thd;
            let ta = gam * ((1.0 - alpha_w) * thd.abs() * thd + alpha_w * wf.abs() * wf);
            let cog = cog_a * (cog_n * th).sin();
            let contact = match obstacle {
                Some((ob, side)) if side * (th - ob) > 0.0 => {
                    // side = +1: the post is below the block and pushes into it going up
                    let dpen = side * (th - ob);
                    let p15 = dpen * dpen.sqrt();
                    -side * (k_c * p15 + c_c * p15 * side * thd).max(0.0)
                }
                _ => 0.0,
            };
            d[0] = thd;
            d[1] = (tm + pulse - tsp - tf - ta - cog + contact) / inertia;
            d[2] = zd;
            d[3] = (thd - wf) / tau_w;
            d[4] = (FRAC_PI_2 * th.abs() - a) / tau_a;
            d[5] = (cmd_applied.clamp(-t_max, t_max) - tm) / tau_i;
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
            let vel = if k == 0 {
                0.0
            } else {
                (ang - prev_angle) / dt_c
            };
            prev_angle = ang;
            let tn = k as f64 * dt_c; // controller's model time
            let (cmd, sync, asy, kr) = match &run.controller {
                Controller::Dsa { .. } => {
                    let (b, a) = biquad.unwrap_or(([0.0; 3], [0.0; 2]));
                    let y = b[0] * vel + b[1] * bq_x[0] + b[2] * bq_x[1]
                        - a[0] * bq_y[0]
                        - a[1] * bq_y[1];
                    bq_x = [vel, bq_x[0]];
                    bq_y = [y, bq_y[0]];
                    (y, 0.0, y, 0.0)
                }
                Controller::Sync { torque, f_hz } => {
                    let y = torque * (TAU * f_hz * tn).sin();
                    (y, y, 0.0, 1.0)
                }
                Controller::Combined {
                    async_gain,
                    sync_torque,
                    f_s,
                    kr,
                    sync_fixed,
                    ..
                } => {
                    vhist.pop_back();
                    vhist.push_front(vel);
                    let fir: f64 = kern
                        .iter()
                        .zip(vhist.iter())
                        .map(|(a, b)| a * b)
                        .sum::<f64>()
                        * dt_c;
                    let krv = kr_at(kr, tn).clamp(0.0, 1.0);
                    let sy = (krv * sync_torque + sync_fixed) * (TAU * f_s * tn).sin();
                    let asy = -(1.0 - krv) * async_gain * fir;
                    (sy + asy, sy, asy, krv)
                }
            };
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
    if touching && let Some(c) = out.contacts.last_mut() {
        c.1 = t;
    }
    Ok(out)
}

/// Steady motion over a window: frequency from the upward crossings of the
/// window's mean angle and the mean (and sd) peak-to-peak amplitude of the
/// cycles between them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Motion {
    pub f_hz: f64,
    pub pp_deg: f64,
    pub cycles: usize,
    /// Sample sd of the cycles' peak-to-peak amplitudes (deg).
    pub pp_sd_deg: f64,
    /// Coefficient of variation of the cycle periods (0 for a periodic motion).
    pub period_cv: f64,
}

/// [`Motion`] of `out`'s encoder record over `[t_from, end]` (`None` when
/// fewer than three cycles of at least 2° peak-to-peak).
pub fn motion(out: &Output, t_from: f64) -> Option<Motion> {
    let x: Vec<f64> = out
        .wing_counts
        .iter()
        .map(|&c| springwing_ingest::counts_to_rad(c, out.cpr))
        .collect();
    motion_of(&out.t, &x, t_from, f64::INFINITY)
}

/// [`Motion`] of the angle `x(t)` (rad) over `[from, to)`; upward crossings
/// with a hysteresis of 0.5° (against encoder noise on a logged record).
pub fn motion_of(t: &[f64], x: &[f64], from: f64, to: f64) -> Option<Motion> {
    let i0 = t.partition_point(|&v| v < from);
    let i1 = t.partition_point(|&v| v < to);
    if i1 < i0 + 10 {
        return None;
    }
    let (t, x) = (&t[i0..i1], &x[i0..i1]);
    let mean = x.iter().sum::<f64>() / x.len() as f64;
    let hyst = 0.5f64.to_radians();
    let mut ups = Vec::new();
    let mut armed = false;
    for i in 1..x.len() {
        if x[i] < mean - hyst {
            armed = true;
        }
        if armed && x[i - 1] < mean && x[i] >= mean {
            let s = (mean - x[i - 1]) / (x[i] - x[i - 1]);
            ups.push((i, t[i - 1] + s * (t[i] - t[i - 1])));
            armed = false;
        }
    }
    if ups.len() < 4 {
        return None;
    }
    let pp: Vec<f64> = ups
        .windows(2)
        .map(|w| {
            let (hi, lo) = extremes_between(x, w[0].0, w[1].0);
            (hi - lo).to_degrees()
        })
        .collect();
    let periods: Vec<f64> = ups.windows(2).map(|w| w[1].1 - w[0].1).collect();
    let (pp_deg, pp_sd_deg) = mean_sd(&pp);
    if pp_deg < 2.0 {
        return None;
    }
    let (p_mean, p_sd) = mean_sd(&periods);
    let n = ups.len() - 1;
    Some(Motion {
        f_hz: n as f64 / (ups[n].1 - ups[0].1),
        pp_deg,
        cycles: n,
        pp_sd_deg,
        period_cv: p_sd / p_mean,
    })
}

/// Highest and lowest value of a sampled smooth signal over `x[a..b]`, each
/// refined by the parabola through its sample and the two neighbours: the
/// true motion's extremes fall between samples, and the sampled ones fall
/// short of them by up to (π f/f_s)²/2 of the amplitude at each end (0.16 %
/// at 180 Hz sampled at 10 kHz), alike in every cycle.
pub fn extremes_between(x: &[f64], a: usize, b: usize) -> (f64, f64) {
    let arg = |better: fn(f64, f64) -> bool| {
        (a..b).fold(a, |i, j| if better(x[j], x[i]) { j } else { i })
    };
    let refine = |i: usize| {
        if i == 0 || i + 1 >= x.len() {
            return x[i];
        }
        let (y0, y1, y2) = (x[i - 1], x[i], x[i + 1]);
        let c = y0 - 2.0 * y1 + y2;
        if c == 0.0 {
            y1
        } else {
            y1 - (y2 - y0).powi(2) / (8.0 * c)
        }
    };
    (refine(arg(|u, v| u > v)), refine(arg(|u, v| u < v)))
}

fn mean_sd(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
    (m, var.sqrt())
}

/// Length of a calibration observation run (s); measured over its second half.
pub const OBSERVE_RUN_S: f64 = 12.0;

/// The protocol as a nominal rig: no day-to-day variation, no sensor noise,
/// no DAQ jitter (the twin's noise-free view of itself).
fn nominal(p: &Protocol) -> Protocol {
    let mut q = p.clone();
    for k in [
        "trial_viscosity_cv",
        "trial_stiffness_cv",
        "trial_friction_cv",
        "encoder_noise_counts",
        "daq_jitter",
    ] {
        if let Some(v) = q.twin.get_mut(k) {
            v.value = 0.0;
        }
    }
    q
}

thread_local! {
    /// Observation runs already made (the calibration asks for several
    /// observables of one run), keyed by the run's twin values and setting.
    static SEEN: std::cell::RefCell<std::collections::HashMap<String, Option<Motion>>> =
        Default::default();
}

/// The noise-free steady motion of the Ch4 rig over the second half of an
/// [`OBSERVE_RUN_S`] run: at K_r = 0 (the free asynchronous run at the tuned
/// t0/T_n and gain A) or at K_r = 1 (synchronous drive F_s at f_s = f_a).
fn ch4_motion(
    p: &Protocol,
    rig: &Ch4Rig,
    g: &Ch4Gains,
    f_a: f64,
    kr: f64,
) -> Result<Option<Motion>, ProtocolError> {
    let q = nominal(p);
    let key = format!(
        "{kr} {f_a} {:?} {:?} {:?}",
        q.twin
            .iter()
            .map(|(k, v)| (k, v.value.to_bits()))
            .collect::<Vec<_>>(),
        (rig.stiffness, rig.inertia, rig.r4_ratio),
        rig.pulses
    );
    if let Some(m) = SEEN.with(|c| c.borrow().get(&key).copied()) {
        return Ok(m);
    }
    let run = Run {
        stiffness: rig.stiffness,
        inertia: rig.inertia,
        duration: OBSERVE_RUN_S,
        controller: Controller::Combined {
            t0: g.t0_over_tn * rig.natural_period(),
            r4_ratio: rig.r4_ratio,
            async_gain: g.async_gain,
            sync_torque: g.sync_torque,
            f_s: f_a,
            kr: vec![(0.0, kr)],
            sync_fixed: 0.0,
        },
        pulses: rig.pulses.clone(),
        inertia_change: None,
        obstacle: None,
    };
    let out = simulate(&q, &run, &mut Rng::from_seed(0))?;
    let m = motion_of(&out.t, &out.true_angle, 0.5 * OBSERVE_RUN_S, f64::INFINITY);
    SEEN.with(|c| c.borrow_mut().insert(key, m));
    Ok(m)
}

/// The Ch4 calibration's observables (App D.1.5, E4.4): `free_f_hz` and
/// `free_pp_deg` of the K_r = 0 run, `sync_pp_deg` of the K_r = 1 run at
/// f_s = f_a. No oscillation reads as 0° and a NaN frequency.
pub fn observe_ch4(
    p: &Protocol,
    rig: &Ch4Rig,
    g: &Ch4Gains,
    f_a: f64,
    quantity: &str,
) -> Result<f64, ProtocolError> {
    let (kr, what) = match quantity {
        "free_f_hz" => (0.0, 'f'),
        "free_pp_deg" => (0.0, 'a'),
        "sync_pp_deg" => (1.0, 'a'),
        _ => {
            return Err(ProtocolError {
                file: p.file.clone(),
                key: "calibration.targets".into(),
                detail: format!(
                    "twin kind `{}` has no calibration observable `{quantity}` (free_f_hz, free_pp_deg, sync_pp_deg)",
                    p.experiment.kind
                ),
            });
        }
    };
    let m = ch4_motion(p, rig, g, f_a, kr)?;
    Ok(match (m, what) {
        (Some(m), 'f') => m.f_hz,
        (Some(m), _) => m.pp_deg,
        (None, 'f') => f64::NAN,
        (None, _) => 0.0,
    })
}

/// A noise-free run of the grid rig at constant K_r and `t0_over_tn`,
/// driven at `f_s`.
fn grid_run(rig: &Ch4Rig, g: &Ch4Gains, duration: f64, f_s: f64, kr: f64, t0_over_tn: f64) -> Run {
    Run {
        stiffness: rig.stiffness,
        inertia: rig.inertia,
        duration,
        controller: Controller::Combined {
            t0: t0_over_tn * rig.natural_period(),
            r4_ratio: rig.r4_ratio,
            async_gain: g.async_gain,
            sync_torque: g.sync_torque,
            f_s,
            kr: vec![(0.0, kr)],
            sync_fixed: 0.0,
        },
        pulses: rig.pulses.clone(),
        inertia_change: None,
        obstacle: None,
    }
}

/// The noise-free grid rig's steady peak-to-peak amplitude (deg; 0 when it
/// does not oscillate) at constant K_r over the grid's own window (the last
/// [`super::torque_truth::GRID_WINDOW_S`], or the second half).
fn grid_pp_deg(
    q: &Protocol,
    rig: &Ch4Rig,
    g: &Ch4Gains,
    duration: f64,
    f_s: f64,
    kr: f64,
    t0_over_tn: f64,
) -> Result<f64, ProtocolError> {
    let run = grid_run(rig, g, duration, f_s, kr, t0_over_tn);
    let out = simulate(q, &run, &mut Rng::from_seed(0))?;
    let end = out.t.last().copied().unwrap_or(0.0);
    let (from, to) = super::torque_truth::forced_window(end, super::torque_truth::GRID_WINDOW_S);
    Ok(motion_of(&out.t, &out.true_angle, from, to).map_or(0.0, |m| m.pp_deg))
}

/// t0/T_n of the grid's force tuning: 12 log-spaced points over the grid's
/// range 0.02..1 (App D.1.5), as the hawkmoth simulation's tuning looks for
/// the largest K_r = 0 response over its t0/T_n range.
fn tuning_t0_over_tn() -> Vec<f64> {
    let (a, b, n) = (0.02f64.ln(), 1.0f64.ln(), 12);
    (0..n)
        .map(|i| (a + (b - a) * i as f64 / (n - 1) as f64).exp())
        .collect()
}

/// The grid's force-tuning observable `kr0_peak_over_kr1_pp`: the largest
/// K_r = 0 peak-to-peak amplitude over [`tuning_t0_over_tn`] divided by the
/// K_r = 1 amplitude under the synchronous drive F_s at f_s (App D.1.5: the
/// asynchronous gain "set using the same iterative force tuning procedure",
/// §D.1.4: K_r = 0 reaches the K_r = 1 amplitude within 1 %).
fn kr0_peak_over_kr1(
    q: &Protocol,
    rig: &Ch4Rig,
    g: &Ch4Gains,
    duration: f64,
    f_s: f64,
) -> Result<f64, ProtocolError> {
    let sync = grid_pp_deg(q, rig, g, duration, f_s, 1.0, 0.5)?;
    let mut best = 0.0f64;
    for r in tuning_t0_over_tn() {
        best = best.max(grid_pp_deg(q, rig, g, duration, f_s, 0.0, r)?);
    }
    Ok(if sync > 0.0 { best / sync } else { f64::NAN })
}

/// Whether a noise-free K_r = 0 run of the grid rig at `t0_over_tn` still
/// oscillates over its last [`torque_truth::GRID_WINDOW_S`] (the grid's own
/// definition, [`torque_truth::grid`]).
fn kr0_oscillates(
    q: &Protocol,
    rig: &Ch4Rig,
    g: &Ch4Gains,
    duration: f64,
    t0_over_tn: f64,
) -> Result<bool, ProtocolError> {
    let run = grid_run(
        rig,
        g,
        duration,
        1.0 / rig.natural_period(),
        0.0,
        t0_over_tn,
    );
    let out = simulate(q, &run, &mut Rng::from_seed(0))?;
    let t = super::torque_truth::grid(&run, &out, "cut-off", super::torque_truth::GRID_WINDOW_S);
    Ok(t.iter()
        .any(|v| v.quantity == "oscillates" && v.value == 1.0))
}

/// Bisection steps of the K_r = 0 cut-off (resolution 0.9 / 2^8 in t0/T_n).
const CUTOFF_STEPS: usize = 8;

/// The Ch4 grid's calibration observables: `kr0_cutoff_t0_over_tn`, the
/// largest t0/T_n in [0.1, 1] at which the noise-free K_r = 0 run still
/// oscillates (bisection from the first of 0.1, 0.15, 0.2 that oscillates; 1
/// when it oscillates at 1, 0.1 when none of those does); and
/// `kr0_peak_over_kr1_pp`, the force tuning's ratio ([`kr0_peak_over_kr1`],
/// drive at `f_s`).
pub fn observe_grid(
    p: &Protocol,
    rig: &Ch4Rig,
    g: &Ch4Gains,
    duration: f64,
    f_s: f64,
    quantity: &str,
) -> Result<f64, ProtocolError> {
    if quantity == "kr0_peak_over_kr1_pp" {
        return kr0_peak_over_kr1(&nominal(p), rig, g, duration, f_s);
    }
    if quantity != "kr0_cutoff_t0_over_tn" {
        return Err(ProtocolError {
            file: p.file.clone(),
            key: "calibration.targets".into(),
            detail: format!(
                "twin kind `{}` has no calibration observable `{quantity}` (kr0_cutoff_t0_over_tn, kr0_peak_over_kr1_pp)",
                p.experiment.kind
            ),
        });
    }
    let q = nominal(p);
    let mut hi: f64 = 1.0;
    if kr0_oscillates(&q, rig, g, duration, hi)? {
        return Ok(hi);
    }
    // the lower end: the first of a few small t0/T_n that oscillates (the
    // kernel's phase lag is too short for any oscillation at the smallest)
    let mut lo = f64::NAN;
    for r in [0.1, 0.15, 0.2] {
        if kr0_oscillates(&q, rig, g, duration, r)? {
            lo = r;
            break;
        }
    }
    if lo.is_nan() {
        return Ok(0.1);
    }
    for _ in 0..CUTOFF_STEPS {
        let mid = 0.5 * (lo + hi);
        if kr0_oscillates(&q, rig, g, duration, mid)? {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(0.5 * (lo + hi))
}
