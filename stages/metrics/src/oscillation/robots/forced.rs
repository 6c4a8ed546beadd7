//! Forced runs of the Ch4 robots (Figs 4.3e–f, 4.6, D.5–D.6): the final
//! window of a run at one K_r (amplitude, spectral frequency, power, whether
//! the motion is entrained by the drive), and a run whose K_r changes while
//! it runs, held level by level.

use serde::Serialize;

use super::{Record, RobotOptions, SteadyMotion, steady_motion};
use crate::MetricError;
use crate::oscillation::{cycle_power, entrained, fft_peak_frequency};

/// The final window of a forced run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Window {
    /// At least `min_cycles` cycles of `min_pp` in the window.
    pub oscillating: bool,
    pub motion: SteadyMotion,
    /// Spectral-peak frequency (Hz), when oscillating.
    pub f_fft: Option<f64>,
    /// Cycle-averaged power ∮τ dθ / time (W), when oscillating and a torque
    /// record is given.
    pub power: Option<f64>,
}

impl Window {
    /// Periodic: the cycle frequencies vary by less than `periodic_cv`
    /// (coefficient of variation).
    pub fn periodic(&self, periodic_cv: f64) -> bool {
        let s = &self.motion.summary;
        self.oscillating && s.f_sd / s.f_mean < periodic_cv
    }
    /// Entrained to a drive at `f_s`: periodic, at the drive frequency
    /// (spectral peak within `tol`, relative), and keeping phase with the
    /// drive: over the window's cycles it falls behind or runs ahead of the
    /// drive by at most `max_slip` cycles ("forced to oscillate exactly at
    /// the frequency of an external driving frequency", §4.5.2). A slowly
    /// beating quasi-periodic motion near the edge of the tongue has its
    /// spectral peak at f_s too, but its cycle periods vary with the beat;
    /// a periodic motion just outside the tongue, detuned by less than the
    /// spectrum's resolution (1/window), slips against the drive.
    pub fn entrained(&self, f_s: f64, tol: f64, periodic_cv: f64, max_slip: f64) -> bool {
        self.periodic(periodic_cv)
            && self.f_fft.is_some_and(|f| entrained(f, f_s, tol))
            && self.slip_cycles(f_s) <= max_slip
    }
    /// Cycles the motion gains on or loses to a drive at `f_s` over the
    /// window: n cycles at mean frequency f take n/f, in which the drive makes
    /// n f_s/f cycles.
    pub fn slip_cycles(&self, f_s: f64) -> f64 {
        let s = &self.motion.summary;
        if !(s.f_mean > 0.0) {
            return f64::INFINITY;
        }
        s.cycles as f64 * (f_s / s.f_mean - 1.0).abs()
    }
}

/// The last `window_s` of the record (its second half if it is shorter than
/// two windows).
pub fn steady_window(
    r: &Record,
    torque: Option<&[f64]>,
    window_s: f64,
    o: &RobotOptions,
) -> Result<Window, MetricError> {
    let end = r.end();
    let w = if end >= 2.0 * window_s {
        window_s
    } else {
        0.5 * end
    };
    let motion = steady_motion(&r.cycles, end - w, end + 1.0, o.cycles.min_pp, r.resolution);
    let oscillating = motion.summary.cycles >= o.regime.min_cycles;
    if !oscillating {
        return Ok(Window {
            oscillating,
            motion,
            f_fft: None,
            power: None,
        });
    }
    let f_fft = fft_peak_frequency(
        &r.angle[r.index_at(end - w)..],
        r.fs,
        o.fft_band.0,
        o.fft_band.1,
    )?;
    let power = match torque {
        Some(tq) => Some(cycle_power(r.t, r.angle, tq, end - w)?.0),
        None => None,
    };
    Ok(Window {
        oscillating,
        motion,
        f_fft: Some(f_fft),
        power,
    })
}

/// A run whose K_r changes while it runs (schedule: piecewise-linear
/// breakpoints (time s, K_r), the last value held to the end).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Transition {
    pub oscillating: bool,
    /// Over the whole run after the perturbation.
    pub motion: SteadyMotion,
    /// Coefficient of variation of the cycles' peak-to-peak amplitude after
    /// the perturbation (how smooth the transitions are).
    pub pp_cv: f64,
    /// RMS of the cycle-to-cycle relative change of peak-to-peak amplitude
    /// over the transitions: every cycle from the end of the first K_r = 0
    /// hold (the free oscillation has built up from the start pulse) to the
    /// end of the run ([`crate::transition::fluctuation`], the measure of
    /// Figs 4.3h–i). NaN without a first hold or with fewer than 3 cycles.
    pub transitions_fluctuation: f64,
    /// Over the second half of the first and of the last K_r = 0 hold, and of
    /// the first K_r = 1 hold.
    pub async_first: Option<SteadyMotion>,
    pub async_last: Option<SteadyMotion>,
    pub sync_first: Option<SteadyMotion>,
}

/// The holds of a K_r schedule at `level`: intervals over which K_r stays
/// there (the last breakpoint's value lasts until `end`).
pub fn holds(schedule: &[(f64, f64)], level: f64, end: f64) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    for (i, &(t, k)) in schedule.iter().enumerate() {
        if (k - level).abs() > 1e-9 {
            continue;
        }
        let next = schedule.get(i + 1);
        match next {
            Some(&(t1, k1)) if (k1 - level).abs() <= 1e-9 && t1 > t => out.push((t, t1)),
            None if end > t => out.push((t, end)),
            _ => {}
        }
    }
    out
}

pub fn transition(
    r: &Record,
    t_start: f64,
    schedule: &[(f64, f64)],
    o: &RobotOptions,
) -> Transition {
    let end = r.end();
    let min_pp = o.cycles.min_pp;
    let q = r.resolution;
    let motion = steady_motion(&r.cycles, t_start, end + 1.0, min_pp, q);
    let half = |h: (f64, f64)| steady_motion(&r.cycles, 0.5 * (h.0 + h.1), h.1, min_pp, q);
    let asyn = holds(schedule, 0.0, end);
    // the transitions start where the first asynchronous hold ends
    let transitions_fluctuation = match asyn.first() {
        Some(&(_, t1)) => {
            let pp: Vec<f64> = r
                .cycles
                .iter()
                .filter(|c| c.t >= t1 && c.t <= end)
                .map(|c| c.pp)
                .collect();
            if pp.len() >= 3 {
                crate::transition::fluctuation(&pp)
            } else {
                f64::NAN
            }
        }
        None => f64::NAN,
    };
    Transition {
        transitions_fluctuation,
        oscillating: motion.summary.cycles >= o.regime.min_cycles,
        motion,
        pp_cv: motion.summary.pp_sd / motion.summary.pp_mean,
        async_first: asyn.first().map(|&h| half(h)),
        async_last: asyn.last().map(|&h| half(h)),
        sync_first: holds(schedule, 1.0, end).first().map(|&h| half(h)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::oscillation::robots::tests::{encoder, grid, opts};
    use std::f64::consts::PI;

    #[test]
    fn holds_of_a_schedule_and_their_motions() {
        let s = [(0.0, 0.0), (3.0, 0.0), (6.0, 1.0), (9.0, 1.0), (12.0, 0.0)];
        assert_eq!(holds(&s, 0.0, 15.0), vec![(0.0, 3.0), (12.0, 15.0)]);
        assert_eq!(holds(&s, 1.0, 15.0), vec![(6.0, 9.0)]);
        let bee = [(0.0, 1.0), (1.0, 1.0), (3.0, 0.0)];
        assert_eq!(holds(&bee, 0.0, 5.0), vec![(3.0, 5.0)]);
        let t = grid(1000.0, 15.0);
        let x: Vec<f64> = t
            .iter()
            .map(|&s| {
                let a = if (6.0..9.0).contains(&s) { 0.6 } else { 0.5 };
                encoder(a * (2.0 * PI * 3.2 * s).sin())
            })
            .collect();
        let r = Record::new(&t, &x, &opts().cycles).unwrap();
        let tr = transition(&r, 0.3, &s, &opts());
        assert!((tr.async_first.unwrap().pp.value - 1.0).abs() < 3e-3);
        assert!((tr.async_last.unwrap().pp.value - 1.0).abs() < 3e-3);
        assert!((tr.sync_first.unwrap().pp.value - 1.2).abs() < 3e-3);
        assert!((tr.async_last.unwrap().f.value - 3.2).abs() < 0.01);
        assert!(tr.pp_cv > 0.05 && tr.oscillating);
        // two steps (+20 %, −1/6) among the ~38 cycles after the first hold
        let expect = ((0.2f64.powi(2) + (1.0f64 / 6.0).powi(2)) / 37.0).sqrt();
        assert!(
            (tr.transitions_fluctuation - expect).abs() < 0.4 * expect,
            "{}",
            tr.transitions_fluctuation
        );
    }

    #[test]
    fn transitions_fluctuation_ignores_the_build_up_from_the_start_pulse() {
        // the free oscillation grows from 0.05 to 1 rad over the first
        // 2.5 s, then the amplitude stays at 1 through the schedule
        let s = [(0.0, 0.0), (3.0, 0.0), (6.0, 1.0), (9.0, 1.0), (12.0, 0.0)];
        let t = grid(1000.0, 15.0);
        let x: Vec<f64> = t
            .iter()
            .map(|&v| {
                let a = 0.5 * (0.05 + 0.95 * (v / 2.5).min(1.0));
                encoder(a * (2.0 * PI * 3.2 * v).sin())
            })
            .collect();
        let r = Record::new(&t, &x, &opts().cycles).unwrap();
        let tr = transition(&r, 0.3, &s, &opts());
        assert!(tr.pp_cv > 0.1, "{}", tr.pp_cv);
        assert!(
            tr.transitions_fluctuation < 0.01,
            "{}",
            tr.transitions_fluctuation
        );
    }

    #[test]
    fn a_beating_motion_with_its_spectral_peak_at_the_drive_is_not_entrained() {
        // phase-modulated at 0.1 Hz (β = 1): the carrier at f_s dominates the
        // spectrum, but the cycle frequencies swing by ±0.1 Hz (±3 %)
        let f_s = 3.0;
        let t = grid(1000.0, 30.0);
        let beat: Vec<f64> = t
            .iter()
            .map(|&s| {
                let m = (2.0 * PI * 0.1 * s).sin();
                encoder(0.5 * (1.0 + 0.2 * m) * (2.0 * PI * f_s * s + m).sin())
            })
            .collect();
        let r = Record::new(&t, &beat, &opts().cycles).unwrap();
        let w = steady_window(&r, None, 15.0, &opts()).unwrap();
        let f = w.f_fft.unwrap();
        assert!((f / f_s - 1.0).abs() < 0.02, "{f}");
        assert!(
            !w.periodic(0.02) && !w.entrained(f_s, 0.02, 0.02, 0.1),
            "{w:?}"
        );
        // a locked motion at f_s is
        let locked: Vec<f64> = t
            .iter()
            .map(|&s| encoder(0.5 * (2.0 * PI * f_s * s).sin()))
            .collect();
        let r = Record::new(&t, &locked, &opts().cycles).unwrap();
        let w = steady_window(&r, None, 15.0, &opts()).unwrap();
        assert!(w.entrained(f_s, 0.02, 0.02, 0.1), "{w:?}");
        assert!(!w.entrained(1.05 * f_s, 0.02, 0.02, 0.1));
    }

    #[test]
    fn a_periodic_motion_slightly_off_the_drive_slips_and_is_not_entrained() {
        // just outside the tongue: periodic at 0.5 % above f_s, inside the
        // spectral peak's tolerance, but 0.22 cycles ahead of the drive after
        // the 15 s window's 45 cycles
        let f_s = 3.0;
        let t = grid(1000.0, 30.0);
        let x: Vec<f64> = t
            .iter()
            .map(|&s| encoder(0.5 * (2.0 * PI * 1.005 * f_s * s).sin()))
            .collect();
        let r = Record::new(&t, &x, &opts().cycles).unwrap();
        let w = steady_window(&r, None, 15.0, &opts()).unwrap();
        let f = w.f_fft.unwrap();
        assert!((f / f_s - 1.0).abs() < 0.02 && w.periodic(0.02), "{w:?}");
        let slip = w.slip_cycles(f_s);
        assert!((slip - 0.005 * 45.0).abs() < 0.03, "{slip}");
        assert!(!w.entrained(f_s, 0.02, 0.02, 0.1), "{w:?}");
        // and the same motion driven at its own frequency is
        assert!(w.entrained(1.005 * f_s, 0.02, 0.02, 0.1), "{w:?}");
    }

    #[test]
    fn window_power_and_frequency_of_a_driven_sine() {
        let t = grid(1000.0, 30.5);
        let (a, w, b) = (0.5, 2.0 * PI * 2.4, 0.02);
        let x: Vec<f64> = t.iter().map(|&s| a * (w * s).sin()).collect();
        let tq: Vec<f64> = t.iter().map(|&s| b * a * w * (w * s).cos()).collect();
        let r = Record::new(&t, &x, &opts().cycles).unwrap();
        let win = steady_window(&r, Some(&tq), 15.0, &opts()).unwrap();
        assert!(win.oscillating);
        assert!((win.f_fft.unwrap() - 2.4).abs() < 2e-3);
        let exact = b * a * a * w * w / 2.0;
        assert!((win.power.unwrap() / exact - 1.0).abs() < 1e-3);
        assert!((win.motion.from - (r.end() - 15.0)).abs() < 1e-12);
        let still = vec![0.0; t.len()];
        let r = Record::new(&t, &still, &opts().cycles).unwrap();
        let win = steady_window(&r, Some(&tq), 15.0, &opts()).unwrap();
        assert!(!win.oscillating && win.power.is_none());
    }
}
