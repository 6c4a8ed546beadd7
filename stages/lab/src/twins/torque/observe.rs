//! The roboflapper's noise-free calibration observables (App D.1.5, E4.4):
//! the free and synchronous runs of the transitions and entrainment rigs,
//! and the grid's force tuning and K_r = 0 cut-off.
use super::{Controller, Motion, Run, motion_of, simulate};
use crate::protocol::{Protocol, ProtocolError};
use crate::rng::Rng;
use crate::twins::{Ch4Gains, Ch4Rig, torque_truth};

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
/// [`torque_truth::GRID_WINDOW_S`], or the second half).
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
    let (from, to) = torque_truth::forced_window(end, torque_truth::GRID_WINDOW_S);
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
    let t = torque_truth::grid(&run, &out, "cut-off", torque_truth::GRID_WINDOW_S);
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
