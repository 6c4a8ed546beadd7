//! Insect-scale robobee wing (E3.4, E4.5): a PZT bimorph drives the wing
//! through the SCM transmission; a fibre-optic displacement sensor at the
//! actuator tip feeds a real-time controller (10 kHz) that outputs the PZT
//! control voltage through a high-voltage amplifier.
//!
//! Physics: wing rotation with inertia, transmission stiffness (with flexure
//! stiffening), quadratic air drag relative to a passing vortex ring's flow,
//! flexure damping; PZT force proportional to the amplified voltage with
//! rate-independent (Duhem) hysteresis; amplifier bandwidth and the 0–V_max
//! signal limits; fibre-optic sensor with its nonlinear front-slope curve,
//! noise and ADC; the controller inverts a linearised calibration, and
//! differentiates (backward difference).
//!
//! The wing, actuator and sensor are in [`wing`], the controller in
//! [`controller`]; this module runs them and holds the twin's truth and
//! calibration observables.
use serde::Deserialize;

use crate::daq::{rk4, sample_times};
use crate::protocol::{Protocol, ProtocolError};
use crate::rng::Rng;
use crate::truth::Truth;

mod controller;
mod wing;

use controller::Controller;
use wing::{Sensor, Wing};

pub const PARAMS: &[&str] = &[
    "stiffness",
    "inertia",
    "drag_gamma",
    "transmission",
    "flexure_stiffening",
    "flexure_damping",
    "pzt_force_per_volt",
    "pzt_hysteresis",
    "pzt_hysteresis_rate",
    "amplifier_bandwidth_hz",
    "sensor_peak_volts",
    "sensor_peak_gap",
    "sensor_standoff",
    "sensor_noise",
    "sensor_bits",
    "control_rate_hz",
    "daq_jitter",
    "daq_tick_ns",
    "sim_dt",
    "trial_stiffness_cv",
];

/// The experimenter's control settings of the transitions (E4.5), kept with
/// the twin's values so that the protocol's `[calibration]` can fit them
/// (App D.1.6 does not state them).
pub const TRANSITION_SETTINGS: &[&str] = &["async_gain", "sync_force"];

/// A vortex ring passing the wing: air velocity (as wing-rate equivalent,
/// rad/s) with a Gaussian time course.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Vortex {
    pub time_s: f64,
    pub peak_rad_s: f64,
    pub width_s: f64,
}

#[derive(Debug, Clone)]
pub enum Law {
    /// Eq 3.15; `mu` may ramp linearly from `mu` to `mu_end` over the run.
    Dsa {
        mu: f64,
        mu_end: f64,
        r3: f64,
        kappa: f64,
    },
    /// Ch4 combined forcing (force units at the actuator, N).
    Combined {
        t0: f64,
        r4_ratio: f64,
        async_gain: f64,
        sync_force: f64,
        f_s: f64,
        kr: Vec<(f64, f64)>,
    },
}

#[derive(Debug, Clone)]
pub struct BeeRun {
    pub duration: f64,
    pub v_max: f64,
    pub law: Law,
    pub vortices: Vec<Vortex>,
    /// Small initial wing angle (rad), as left by the last run.
    pub theta0: f64,
}

pub struct BeeOutput {
    pub time_ns: Vec<u64>,
    pub sensor_v: Vec<f32>,
    pub drive_v: Vec<f32>,
    pub kr: Vec<f32>,
    /// The true wing angle at each sample (rad): the twin's own knowledge,
    /// never logged.
    pub angle: Vec<f64>,
}

pub fn simulate(p: &Protocol, run: &BeeRun, rng: &mut Rng) -> Result<BeeOutput, ProtocolError> {
    let g = |k: &str| p.param(k);
    let wing = Wing::new(p, rng)?;
    let sensor = Sensor::new(p)?;
    let rate = g("control_rate_hz")?;
    let dt_c = 1.0 / rate;
    let mut rt = rng.fork("daq");
    let mut rs = rng.fork("sensor");
    let (ts, time_ns) = sample_times(
        rate,
        run.duration,
        g("daq_jitter")?,
        g("daq_tick_ns")? as u64,
        &mut rt,
    );
    let h = g("sim_dt")?;
    let v_mid = 0.5 * run.v_max;
    // state: phi, phid, amplifier voltage, hysteresis
    let mut x = [run.theta0, 0.0, v_mid, 0.0];
    let mut v_cmd = v_mid;
    let mut t = 0.0;
    let mut k = 0;
    let n = ts.len();
    let mut out = BeeOutput {
        time_ns,
        sensor_v: Vec::with_capacity(n),
        drive_v: Vec::with_capacity(n),
        kr: Vec::with_capacity(n),
        angle: Vec::with_capacity(n),
    };
    let mut controller = Controller::new(&run.law, dt_c);
    while k < n {
        let vflow: f64 = run
            .vortices
            .iter()
            .map(|v| v.peak_rad_s * (-0.5 * ((t - v.time_s) / v.width_s).powi(2)).exp())
            .sum();
        let mut f = |_t: f64, s: &[f64; 4], d: &mut [f64; 4]| wing.rates(s, d, v_cmd, v_mid, vflow);
        let x1 = rk4(&x, t, h, &mut f);
        while k < n && ts[k] <= t + h {
            let s = ((ts[k] - t) / h).clamp(0.0, 1.0);
            let ph = x[0] + s * (x1[0] - x[0]);
            let sv = sensor.read(ph / wing.tr, &mut rs);
            let xm = sensor.calibrated(sv); // calibrated displacement, m
            let (u, krv) = controller.tick(&run.law, run.duration, wing.tr, k, xm);
            v_cmd = (v_mid + u / wing.alpha).clamp(0.0, run.v_max);
            out.sensor_v.push(sv);
            out.drive_v.push(v_cmd as f32);
            out.kr.push(krv as f32);
            out.angle.push(ph);
            k += 1;
        }
        x = x1;
        t += h;
    }
    Ok(out)
}

/// Cycles of a noise-free wing angle: from one upward crossing of its mean
/// (over the window) to the next; (start time, peak-to-peak, frequency).
pub fn true_cycles(t: &[f64], angle: &[f64]) -> Vec<(f64, f64, f64)> {
    if angle.len() < 3 {
        return Vec::new();
    }
    let mean = angle.iter().sum::<f64>() / angle.len() as f64;
    let up: Vec<usize> = (1..angle.len())
        .filter(|&i| angle[i - 1] < mean && angle[i] >= mean)
        .collect();
    // crossing time by linear interpolation
    let at = |i: usize| {
        let (a, b) = (angle[i - 1] - mean, angle[i] - mean);
        t[i - 1] + (t[i] - t[i - 1]) * (-a / (b - a))
    };
    up.windows(2)
        .map(|w| {
            // the extremes between the samples (the sampled ones fall short)
            let (hi, lo) = super::torque::extremes_between(angle, w[0], w[1]);
            let (t0, t1) = (at(w[0]), at(w[1]));
            (t0, hi - lo, 1.0 / (t1 - t0))
        })
        .collect()
}

/// A true oscillation has cycles of at least this peak-to-peak (deg): below
/// it the wing is at rest within the sensor's resolution.
pub const MIN_TRUE_PP_DEG: f64 = 0.5;

/// The twin's truth of one robobee run: the mean peak-to-peak amplitude
/// (deg) and frequency (Hz) of its true wing angle over the cycles that start
/// in `[t0, t1)`, if it oscillates there.
pub fn truths(trial: &str, out: &BeeOutput, t0: f64, t1: f64) -> Vec<Truth> {
    let t: Vec<f64> = out.time_ns.iter().map(|&n| n as f64 * 1e-9).collect();
    let (a, b) = (
        t.partition_point(|&v| v < t0),
        t.partition_point(|&v| v < t1),
    );
    // beyond the window by 0.1 s (two periods at 20 Hz), so the cycles that
    // start in it are whole
    let b = t.partition_point(|&v| v < t[b.min(t.len() - 1)] + 0.1);
    let a = a.saturating_sub(2);
    let cycles: Vec<(f64, f64, f64)> = true_cycles(&t[a..b], &out.angle[a..b])
        .into_iter()
        .filter(|c| c.0 >= t0 && c.0 < t1)
        .collect();
    if cycles.len() < 3 || cycles.iter().any(|c| c.1.to_degrees() < MIN_TRUE_PP_DEG) {
        return Vec::new();
    }
    let n = cycles.len() as f64;
    vec![
        Truth::new(
            "pp_deg",
            trial,
            cycles.iter().map(|c| c.1.to_degrees()).sum::<f64>() / n,
        ),
        Truth::new(
            "frequency_hz",
            trial,
            cycles.iter().map(|c| c.2).sum::<f64>() / n,
        ),
    ]
}

/// Where a run's steady oscillation is measured: under dSA control the last
/// quarter of the record; in a sync-to-async transition the second half of
/// the fully asynchronous phase (K_r = 0).
pub fn steady_window(run: &BeeRun) -> (f64, f64) {
    match &run.law {
        Law::Dsa { .. } => (0.75 * run.duration, run.duration),
        Law::Combined { kr, .. } => {
            let t_async = kr
                .iter()
                .rev()
                .take_while(|k| k.1 == 0.0)
                .last()
                .map_or(run.duration, |k| k.0);
            (0.5 * (t_async + run.duration), run.duration)
        }
    }
}

/// Length of a calibration observation run (s); measured over its second half.
pub const OBSERVE_RUN_S: f64 = 1.0;

/// The protocol as a nominal rig: no run-to-run variation, no sensor noise,
/// no DAQ jitter (the twin's noise-free view of itself).
fn nominal(p: &Protocol) -> Protocol {
    let mut q = p.clone();
    for k in ["trial_stiffness_cv", "sensor_noise", "daq_jitter"] {
        if let Some(v) = q.twin.get_mut(k) {
            v.value = 0.0;
        }
    }
    q
}

/// Mean peak-to-peak (deg) and frequency (Hz) of the true wing angle over
/// the second half of a noise-free [`OBSERVE_RUN_S`] run at constant K_r
/// (`None` when it does not oscillate there).
fn observe_run(
    p: &Protocol,
    kernel: (f64, f64),
    v_max: f64,
    theta0: f64,
    kr: f64,
    f_s: f64,
) -> Result<Option<(f64, f64)>, ProtocolError> {
    let q = nominal(p);
    let run = BeeRun {
        duration: OBSERVE_RUN_S,
        v_max,
        law: Law::Combined {
            t0: kernel.0,
            r4_ratio: kernel.1,
            async_gain: q.param("async_gain")?,
            sync_force: q.param("sync_force")?,
            f_s,
            kr: vec![(0.0, kr)],
        },
        vortices: vec![],
        theta0,
    };
    let out = simulate(&q, &run, &mut Rng::from_seed(0))?;
    let v = truths("observe", &out, 0.5 * OBSERVE_RUN_S, OBSERVE_RUN_S);
    let get = |k: &str| v.iter().find(|t| t.quantity == k).map(|t| t.value);
    Ok(get("pp_deg").zip(get("frequency_hz")))
}

/// The transitions' calibration observables (App D.1.6, D.1.4's iterative
/// force tuning): `free_pp_deg` and `free_f_hz` of the K_r = 0 run, and
/// `sync_over_free_pp`, the K_r = 1 amplitude at f_s = f_a over the free
/// one. No oscillation reads as 0° (ratio 0) and a NaN frequency.
/// `kernel` = (t0 s, r4/r3).
pub fn observe_transitions(
    p: &Protocol,
    kernel: (f64, f64),
    v_max: f64,
    theta0: f64,
    quantity: &str,
) -> Result<f64, ProtocolError> {
    if !["free_pp_deg", "free_f_hz", "sync_over_free_pp"].contains(&quantity) {
        return Err(ProtocolError {
            file: p.file.clone(),
            key: "calibration.targets".into(),
            detail: format!(
                "twin kind `{}` has no calibration observable `{quantity}` (free_pp_deg, free_f_hz, sync_over_free_pp)",
                p.experiment.kind
            ),
        });
    }
    let free = observe_run(p, kernel, v_max, theta0, 0.0, 100.0)?;
    Ok(match (quantity, free) {
        ("free_pp_deg", f) => f.map_or(0.0, |f| f.0),
        ("free_f_hz", f) => f.map_or(f64::NAN, |f| f.1),
        (_, None) => 0.0,
        (_, Some((pp, f_a))) => {
            observe_run(p, kernel, v_max, theta0, 1.0, f_a)?.map_or(0.0, |s| s.0 / pp)
        }
    })
}
