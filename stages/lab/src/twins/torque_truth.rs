//! What the torque-driven roboflapper twin knows about a trial it ran: the
//! true wing angle, velocity and motor torque of the run itself (never the
//! encoder record), and the contacts with an obstacle.
//!
//! Each quantity is defined over a window of the record; the windows are
//! part of the quantity's definition and the analyses use the same ones
//! (`springwing_metrics::oscillation::robots`):
//! - a free run's steady motion: the final quarter of the record after the
//!   start pulse; it *oscillates* when the true wing swings at least 2°
//!   peak-to-peak there and its amplitude over the last tenth of the record
//!   is at least 90 % of that over the tenth before (not decaying away);
//! - before an event at t*: `[t*/2, t*)`; after it: the second half of what
//!   follows the restart;
//! - a collision: first contact of the post with the block; stopped once the
//!   true angle stays within [`STOP_TOL_DEG`] over every half-period window
//!   (period of the motion before) until the block is removed;
//! - a forced run: its last `window_s` (its second half when shorter than two
//!   windows); its frequency is stated only when the motion is periodic
//!   (cycle periods within [`PERIODIC_CV`]), its power is the motor's true
//!   work over the whole cycles there divided by their duration.
use std::f64::consts::TAU;

use super::torque::{Controller, Motion, Output, Run, motion_of};
use crate::truth::Truth;

/// A stopped wing stays within this range (deg) over every half period.
pub const STOP_TOL_DEG: f64 = 1.0;
/// A motion is periodic when its cycle periods vary by less than this (cv).
pub const PERIODIC_CV: f64 = 0.01;
/// Entrained: periodic at the drive frequency within this (relative).
pub const LOCK_TOL: f64 = 0.002;
/// The window of a forced run (§D.1.5: the last 15 s of each run).
pub const GRID_WINDOW_S: f64 = 15.0;

struct Rec<'a> {
    out: &'a Output,
    trial: &'a str,
    values: Vec<Truth>,
}

impl Rec<'_> {
    fn end(&self) -> f64 {
        self.out.t.last().copied().unwrap_or(0.0)
    }
    fn motion(&self, from: f64, to: f64) -> Option<Motion> {
        motion_of(&self.out.t, &self.out.true_angle, from, to)
    }
    fn push(&mut self, quantity: &str, value: f64) {
        if value.is_finite() {
            self.values.push(Truth::new(quantity, self.trial, value));
        }
    }
    fn push_motion(&mut self, m: Option<Motion>, pp: &str, f: &str) {
        if let Some(m) = m {
            self.push(pp, m.pp_deg);
            self.push(f, m.f_hz);
        }
    }
}

fn start_of_free_motion(run: &Run) -> f64 {
    run.pulses.first().map_or(0.0, |p| p.time_s + p.width_s)
}

/// Whether the true wing still oscillates at the end of `[t_start, end]`.
fn sustained(r: &Rec, t_start: f64) -> Option<Motion> {
    let end = r.end();
    let tail = r.motion(end - 0.25 * (end - t_start), end + 1.0)?;
    let tenth = 0.1 * (end - t_start);
    let last = r.motion(end - tenth, end + 1.0)?;
    let before = r.motion(end - 2.0 * tenth, end - tenth)?;
    (last.pp_deg >= 0.9 * before.pp_deg).then_some(tail)
}

/// Time from `t_contact` until the true angle stays within [`STOP_TOL_DEG`]
/// over every window of `window` seconds up to `t_until`; `None` if never.
fn stop_time(t: &[f64], x: &[f64], t_contact: f64, t_until: f64, window: f64) -> Option<f64> {
    let i0 = t.partition_point(|&v| v < t_contact);
    let i1 = t.partition_point(|&v| v < t_until);
    let tol = STOP_TOL_DEG.to_radians();
    if i1 <= i0 + 1 {
        return None;
    }
    // the earliest window start from which every complete window up to
    // `t_until` spans less than `tol`: walk back from the last complete one
    let last_start = t[i0..i1].partition_point(|&v| v + window <= t[i1 - 1]) + i0;
    let mut settled = None;
    for s in (i0..last_start).rev() {
        let k = t.partition_point(|&v| v < t[s] + window).min(i1);
        let (lo, hi) = x[s..k]
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |a, &v| {
                (a.0.min(v), a.1.max(v))
            });
        if hi - lo >= tol {
            break;
        }
        settled = Some(t[s]);
    }
    settled.map(|s| s - t_contact)
}

/// The Ch3 dSA runs (free, with an inertia change, or with an obstacle) and
/// the synchronous comparison.
pub fn ch3(run: &Run, out: &Output, trial: &str) -> Vec<Truth> {
    let mut r = Rec {
        out,
        trial,
        values: Vec::new(),
    };
    let t_start = start_of_free_motion(run);
    let end = r.end();
    if let Some(ic) = &run.inertia_change {
        let (b, a) = (
            r.motion(0.5 * ic.time_s, ic.time_s),
            r.motion(ic.time_s + 0.5 * (end - ic.time_s), end + 1.0),
        );
        r.push_motion(b, "pp_before_deg", "f_before_hz");
        r.push_motion(a, "pp_after_deg", "f_after_hz");
    } else if let Some(ob) = &run.obstacle {
        let before = r.motion(0.5 * ob.insert_s, ob.insert_s);
        r.push_motion(before, "pp_before_deg", "f_before_hz");
        let restart = run
            .pulses
            .iter()
            .map(|p| p.time_s)
            .filter(|&v| v > ob.remove_s)
            .fold(ob.remove_s, f64::max);
        let after = r.motion(restart + 0.5 * (end - restart), end + 1.0);
        r.push_motion(after, "pp_after_deg", "f_after_hz");
        let contact = out
            .contacts
            .iter()
            .find(|c| c.0 >= ob.insert_s)
            .map(|c| c.0);
        if let Some(tc) = contact {
            r.push("contact_s", tc);
            if let Some(b) = before {
                let period = 1.0 / b.f_hz;
                let stop = stop_time(&out.t, &out.true_angle, tc, ob.remove_s, 0.5 * period);
                if let Some(s) = stop {
                    r.push("stop_periods", s / period);
                }
            }
        }
    } else {
        let m = sustained(&r, t_start);
        r.push("oscillates", if m.is_some() { 1.0 } else { 0.0 });
        r.push_motion(m, "pp_deg", "f_hz");
    }
    r.values
}

/// Window of a forced run: the last `window_s`, or the second half.
pub(crate) fn forced_window(end: f64, window_s: f64) -> (f64, f64) {
    let w = if end >= 2.0 * window_s {
        window_s
    } else {
        0.5 * end
    };
    (end - w, end + 1.0)
}

/// The motor's true work over the whole cycles of `[from, to)` (between the
/// first and last upward crossings of the window's mean angle) divided by
/// their duration (W).
fn true_power(out: &Output, from: f64, to: f64) -> Option<f64> {
    let t = &out.t;
    let i0 = t.partition_point(|&v| v < from);
    let i1 = t.partition_point(|&v| v < to);
    let x = &out.true_angle[i0..i1];
    if x.len() < 10 {
        return None;
    }
    let mean = x.iter().sum::<f64>() / x.len() as f64;
    let ups: Vec<usize> = (i0 + 1..i1)
        .filter(|&i| out.true_angle[i - 1] < mean && out.true_angle[i] >= mean)
        .collect();
    let (a, b) = (*ups.first()?, *ups.last()?);
    if b <= a {
        return None;
    }
    let p = |i: usize| out.applied_torque[i] * out.true_velocity[i];
    let work: f64 = (a + 1..=b)
        .map(|i| 0.5 * (p(i) + p(i - 1)) * (t[i] - t[i - 1]))
        .sum();
    Some(work / (t[b] - t[a]))
}

/// A Ch4 grid cell: whether it oscillates, its frequency and power over the
/// window, and the commanded K_r and t0/T_n (T_n of the trial's true
/// stiffness).
pub fn grid(run: &Run, out: &Output, trial: &str, window_s: f64) -> Vec<Truth> {
    let mut r = Rec {
        out,
        trial,
        values: Vec::new(),
    };
    let (from, to) = forced_window(r.end(), window_s);
    let m = r.motion(from, to);
    r.push("oscillates", if m.is_some() { 1.0 } else { 0.0 });
    if let Some(m) = m {
        if m.period_cv < PERIODIC_CV {
            r.push("f_hz", m.f_hz);
        }
        if let Some(p) = true_power(out, from, to) {
            r.push("power_w", p);
        }
    }
    if let Controller::Combined { t0, kr, .. } = &run.controller {
        let tn = TAU * (run.inertia / out.stiffness).sqrt();
        r.push("t0_over_tn", t0 / tn);
        if let Some(k) = kr.first() {
            r.push("kr", k.1);
        }
    }
    r.values
}

/// A K_r transition run: the asynchronous motion over the second half of
/// its first and last K_r = 0 holds, the synchronous motion over the second
/// half of its first K_r = 1 hold.
pub fn transitions(
    out: &Output,
    trial: &str,
    hold_async: f64,
    ramp: f64,
    hold_sync: f64,
) -> Vec<Truth> {
    let mut r = Rec {
        out,
        trial,
        values: Vec::new(),
    };
    let end = r.end();
    let first = r.motion(0.5 * hold_async, hold_async);
    let last = r.motion(end - 0.5 * hold_async, end + 1.0);
    let s0 = hold_async + ramp;
    let sync = r.motion(s0 + 0.5 * hold_sync, s0 + hold_sync);
    r.push_motion(first, "pp_async_first_deg", "f_async_first_hz");
    r.push_motion(last, "pp_async_last_deg", "f_async_last_hz");
    r.push_motion(sync, "pp_sync_deg", "f_sync_hz");
    r.values
}

/// An entrainment run at drive frequency `f_s`: over the second half, the
/// frequency (when periodic), whether it is entrained (periodic at f_s) and
/// the amplitude fluctuation (sd of the cycles' peak-to-peak, when at least 1°).
pub fn entrainment(out: &Output, trial: &str, f_s: f64, window_s: f64) -> Vec<Truth> {
    let mut r = Rec {
        out,
        trial,
        values: Vec::new(),
    };
    let (from, to) = forced_window(r.end(), window_s);
    let m = r.motion(from, to);
    let locked =
        m.is_some_and(|m| m.period_cv < PERIODIC_CV && (m.f_hz / f_s - 1.0).abs() < LOCK_TOL);
    r.push("entrained", if locked { 1.0 } else { 0.0 });
    if let Some(m) = m {
        if m.period_cv < PERIODIC_CV {
            r.push("f_hz", m.f_hz);
        }
        if m.pp_sd_deg >= 1.0 {
            r.push("pp_sd_deg", m.pp_sd_deg);
        }
    }
    r.values
}

/// The entrained band of each forcing level: the widest run of consecutive
/// drive frequencies (ascending) whose trials are entrained, as its lowest
/// and highest f_s (`band_lo_hz`, `band_hi_hz` of configuration `level<F>`).
/// `trials`: (level, f_s, entrained) per trial.
pub fn entrained_bands(trials: &[(f64, f64, bool)]) -> Vec<Truth> {
    let mut levels: Vec<f64> = trials.iter().map(|t| t.0).collect();
    levels.sort_by(f64::total_cmp);
    levels.dedup();
    let mut out = Vec::new();
    for lv in levels {
        let mut v: Vec<(f64, bool)> = trials
            .iter()
            .filter(|t| t.0 == lv)
            .map(|t| (t.1, t.2))
            .collect();
        v.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut best: Option<(f64, f64, usize)> = None;
        let mut run: Option<(f64, f64, usize)> = None;
        for (f, locked) in v {
            run = match (run, locked) {
                (None, true) => Some((f, f, 1)),
                (Some((lo, _, n)), true) => Some((lo, f, n + 1)),
                (r, false) => {
                    if let Some(r) = r
                        && best.is_none_or(|b| r.2 > b.2)
                    {
                        best = Some(r);
                    }
                    None
                }
            };
        }
        if let Some(r) = run
            && best.is_none_or(|b| r.2 > b.2)
        {
            best = Some(r);
        }
        if let Some((lo, hi, _)) = best {
            let id = format!("level{lv}");
            out.push(Truth::new("band_lo_hz", id.clone(), lo));
            out.push(Truth::new("band_hi_hz", id, hi));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_widest_locked_run_is_the_band() {
        let t = [
            (0.1, 3.0, false),
            (0.1, 3.2, true),
            (0.1, 3.4, false),
            (0.2, 2.8, true),
            (0.2, 3.0, false),
            (0.2, 3.2, true),
            (0.2, 3.4, true),
            (0.3, 3.0, false),
        ];
        let b = entrained_bands(&t);
        let get = |q: &str, id: &str| {
            b.iter()
                .find(|x| x.quantity == q && x.trial == id)
                .map(|x| x.value)
        };
        assert_eq!(get("band_lo_hz", "level0.1"), Some(3.2));
        assert_eq!(get("band_hi_hz", "level0.1"), Some(3.2));
        assert_eq!(get("band_lo_hz", "level0.2"), Some(3.2));
        assert_eq!(get("band_hi_hz", "level0.2"), Some(3.4));
        assert_eq!(get("band_lo_hz", "level0.3"), None);
    }

    /// The true motion's extremes fall between samples: at 180 Hz sampled
    /// at 10 kHz the sampled peak-to-peak falls short by up to 0.16 % (the
    /// robobee's ~27° stroke by up to 0.04°, typically 0.01°), more than the
    /// analysis's error; the refined extremes are those of the continuous
    /// motion.
    #[test]
    fn true_extremes_lie_between_the_samples() {
        let (f, fs) = (180.0, 1e4);
        let mut worst_sampled: f64 = 0.0;
        let mut worst_refined: f64 = 0.0;
        for k in 0..20 {
            let ph = 0.3 * k as f64;
            let x: Vec<f64> = (0..200)
                .map(|i| (TAU * f * i as f64 / fs + ph).sin())
                .collect();
            let (hi, lo) = super::super::torque::extremes_between(&x, 1, 120);
            let (shi, slo) = x[1..120]
                .iter()
                .fold((f64::MIN, f64::MAX), |a, &v| (a.0.max(v), a.1.min(v)));
            worst_sampled = worst_sampled.max((2.0 - (shi - slo)).abs());
            worst_refined = worst_refined.max((2.0 - (hi - lo)).abs());
        }
        assert!(worst_sampled > 2e-4, "{worst_sampled}");
        assert!(worst_refined < 1e-5, "{worst_refined}");
    }

    #[test]
    fn stop_time_is_when_the_wing_stays_still() {
        let t: Vec<f64> = (0..4000).map(|i| i as f64 * 1e-3).collect();
        // moving until 1.3 s, then still
        let x: Vec<f64> = t
            .iter()
            .map(|&s| {
                if s < 1.3 {
                    (20.0 * s).sin()
                } else {
                    (20.0f64 * 1.3).sin()
                }
            })
            .collect();
        let s = stop_time(&t, &x, 1.0, 3.5, 0.1).unwrap();
        assert!((s - 0.3).abs() < 2e-3, "{s}");
        assert_eq!(stop_time(&t, &x, 1.0, 1.25, 0.1), None);
    }
}
