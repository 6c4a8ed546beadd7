//! One analysis per kind of robot experiment (Ch3 §3.3, Ch4 §4.6, App
//! D.1.5–D.1.6), each on a wing-angle record and what the protocol says
//! about the trial (perturbation, inertia change, obstacle, window):
//!
//! - [`free_run`]: a dSA run from a perturbation (Figs 3.9, 3.12c, the
//!   inertia sweep of Fig 3.10): regime and steady motion over the final part
//!   of the record;
//! - [`mass_change`]: the motion before and after mass is added (Fig 3.10a);
//! - [`collision`]: the motion before a block is met, the instant it is met,
//!   how long the wing takes to stop, and the motion after the restart
//!   (Fig 3.11);
//! - [`steady_window`]: the final window of a forced run (Figs 4.3e–f, D.5):
//!   amplitude, spectral frequency, cycle-averaged power;
//! - [`transition`]: a run whose K_r changes while it runs (Figs 4.6, D.6).
//!
//! Steady means carry a 95 % interval (Student t over the cycles).

use serde::Serialize;

use super::{
    Cycle, CycleOptions, Regime, RegimeOptions, Steady, classify, cycle_power, cycles,
    fft_peak_frequency, steady, time_to_stop,
};
use crate::MetricError;

/// Settings shared by the robot analyses.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RobotOptions {
    pub cycles: CycleOptions,
    pub regime: RegimeOptions,
    /// Band (Hz) searched for the spectral peak.
    pub fft_band: (f64, f64),
    /// The wing counts as stopped when it stays within this range (rad) over
    /// every half-period window.
    pub stop_tol: f64,
}

/// A wing-angle record (time s, angle rad) and its cycles.
#[derive(Debug, Clone)]
pub struct Record<'a> {
    pub t: &'a [f64],
    pub angle: &'a [f64],
    pub cycles: Vec<Cycle>,
    /// Mean sample rate (Hz).
    pub fs: f64,
    /// Quantisation step of the record (units of the angle; 0 when it has
    /// none that matters, e.g. below its noise).
    pub resolution: f64,
}

impl<'a> Record<'a> {
    pub fn new(t: &'a [f64], angle: &'a [f64], o: &CycleOptions) -> Result<Self, MetricError> {
        let cycles = cycles(t, angle, o)?;
        let fs = (t.len() - 1) as f64 / (t[t.len() - 1] - t[0]);
        Ok(Record {
            t,
            angle,
            cycles,
            fs,
            resolution: 0.0,
        })
    }
    /// The record of an encoder (or ADC) with quantisation step `q`.
    pub fn with_resolution(mut self, q: f64) -> Self {
        self.resolution = q;
        self
    }
    /// Time of the last sample.
    pub fn end(&self) -> f64 {
        self.t[self.t.len() - 1]
    }
    fn index_at(&self, time: f64) -> usize {
        self.t.partition_point(|&v| v < time)
    }
}

/// A mean with its 95 % interval.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Mean {
    pub value: f64,
    pub ci: (f64, f64),
}

impl Mean {
    /// Mean ± √((t(0.975, n − 1)·sd/√n)² + (1.96·u_sys)²); NaN interval for
    /// fewer than two values. `u_sys` is a standard uncertainty shared by
    /// every cycle (an error that repeats from cycle to cycle does not
    /// shrink with their number; GUM type B, combined in quadrature).
    fn of(mean: f64, sd: f64, n: usize, u_sys: f64) -> Self {
        let half = if n >= 2 {
            let stat = springwing_signal::fits::t_quantile(0.95, n - 1).unwrap_or(f64::NAN) * sd
                / (n as f64).sqrt();
            stat.hypot(1.96 * u_sys)
        } else {
            f64::NAN
        };
        Mean {
            value: mean,
            ci: (mean - half, mean + half),
        }
    }
}

/// Steady amplitude and frequency of the cycles starting in a window.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SteadyMotion {
    pub from: f64,
    pub to: f64,
    pub summary: Steady,
    /// Mean peak-to-peak amplitude (rad).
    pub pp: Mean,
    /// Mean cycle frequency (Hz).
    pub f: Mean,
}

/// Standard uncertainty of a peak-to-peak amplitude read from a record
/// quantised in steps of `q`: each extreme is placed within ±q/2 (uniform),
/// so their difference is within a triangular ±q, sd q/√6. In a periodic
/// motion the same rounding recurs every cycle, so this part of the error
/// is common to all cycles (it is the whole error when every cycle reads
/// the same number of counts).
pub fn pp_resolution_uncertainty(q: f64) -> f64 {
    q / 6f64.sqrt()
}

/// [`SteadyMotion`] of the cycles of at least `min_pp` starting in `[from, to)`
/// of a record quantised in steps of `resolution`.
pub fn steady_motion(
    cycles: &[Cycle],
    from: f64,
    to: f64,
    min_pp: f64,
    resolution: f64,
) -> SteadyMotion {
    let s = steady(cycles, from, to, min_pp);
    SteadyMotion {
        from,
        to,
        summary: s,
        pp: Mean::of(
            s.pp_mean,
            s.pp_sd,
            s.cycles,
            pp_resolution_uncertainty(resolution),
        ),
        f: Mean::of(s.f_mean, s.f_sd, s.cycles, 0.0),
    }
}

/// A dSA run from a perturbation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FreeRun {
    pub regime: Regime,
    /// Over the final `tail_fraction` of the record after the perturbation.
    pub tail: SteadyMotion,
    /// Spectral-peak frequency over the same window (Hz), when it oscillates.
    pub f_fft: Option<f64>,
}

/// Regime of the record after `t_start` (the end of the perturbation) and
/// its motion over the final `tail_fraction` of it.
pub fn free_run(r: &Record, t_start: f64, o: &RobotOptions) -> Result<FreeRun, MetricError> {
    let end = r.end();
    let t_tail = end - o.regime.tail_fraction * (end - t_start);
    let tail = steady_motion(&r.cycles, t_tail, end + 1.0, o.cycles.min_pp, r.resolution);
    let f_fft = if tail.summary.cycles >= 2 {
        fft_peak_frequency(
            &r.angle[r.index_at(t_tail)..],
            r.fs,
            o.fft_band.0,
            o.fft_band.1,
        )
        .ok()
    } else {
        None
    };
    Ok(FreeRun {
        regime: classify(&r.cycles, t_start, end, &o.regime),
        tail,
        f_fft,
    })
}

/// The motion before and after an event at `t_event`: before over the
/// cycles that lie wholly in `[t_event/2, t_event)` (the one the event
/// interrupts is not the motion before it), after over the second half of
/// `[t_restart, end]`.
fn before_after(r: &Record, t_event: f64, t_restart: f64, min_pp: f64) -> [SteadyMotion; 2] {
    let end = r.end();
    let whole: Vec<Cycle> = r
        .cycles
        .iter()
        .copied()
        .filter(|c| c.t + c.period <= t_event)
        .collect();
    [
        steady_motion(&whole, 0.5 * t_event, t_event, min_pp, r.resolution),
        steady_motion(
            &r.cycles,
            t_restart + 0.5 * (end - t_restart),
            end + 1.0,
            min_pp,
            r.resolution,
        ),
    ]
}

/// Mass added at `t_change` (Fig 3.10a).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MassChange {
    pub regime: Regime,
    pub before: SteadyMotion,
    pub after: SteadyMotion,
}

pub fn mass_change(r: &Record, t_start: f64, t_change: f64, o: &RobotOptions) -> MassChange {
    let [before, after] = before_after(r, t_change, t_change, o.cycles.min_pp);
    MassChange {
        regime: classify(&r.cycles, t_start, r.end(), &o.regime),
        before,
        after,
    }
}

/// A rigid block in the post's path at `angle` (rad) between two times.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Block {
    pub insert_s: f64,
    pub remove_s: f64,
    pub angle: f64,
}

/// A collision with a block (Fig 3.11).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Collision {
    pub regime: Regime,
    pub before: SteadyMotion,
    pub after: SteadyMotion,
    /// When the post meets the block (s), see [`contact_time`].
    pub contact_s: Option<f64>,
    /// Time from the contact until the wing stays within `stop_tol` over
    /// every half-period window up to the block's removal (s); `None` if it
    /// does not stop.
    pub stop_s: Option<f64>,
    /// `stop_s` in periods of the motion before the block; ∞ if it does not
    /// stop, NaN if there was no steady motion before it.
    pub stop_periods: f64,
    /// Bounds of `stop_periods` from the record's resolution q: a range read
    /// from quantised samples is the true range within ±q (each extreme
    /// within ±q/2), so the true range is below the tolerance when the read
    /// one is below tol − q (surely) and only if it is below tol + q; the
    /// stop times at those two tolerances bracket the true one. The bracket
    /// is wide when the wing, pressed against the block, still moves by a
    /// good part of the tolerance (a synchronous drive keeps pushing it). NaN
    /// bounds when either stop does not occur or the record has no resolution.
    pub stop_periods_bounds: (f64, f64),
}

/// The instant the post meets the block: the first crossing of the block's
/// angle after its insertion *into* the side the wing rests on when the block
/// is removed (the post presses slightly into the block, so it rests just
/// across its angle). An outward swing past the block's angle before the
/// block arrives behind the post crosses the other way and is not a contact.
/// Without such a crossing, the first crossing of either kind.
pub fn contact_time(t: &[f64], x: &[f64], b: &Block) -> Option<f64> {
    let i0 = t.partition_point(|&v| v < b.insert_s);
    let i1 = t.partition_point(|&v| v < b.remove_s);
    if i1 < i0 + 2 {
        return None;
    }
    // +1 at or above the block's angle, −1 below it
    let side = |v: f64| if v >= b.angle { 1.0 } else { -1.0 };
    let rest_side = side(x[i1 - 1]);
    let crossing = |into: Option<f64>| {
        (i0 + 1..i1).find_map(|i| {
            let (from, to) = (side(x[i - 1]), side(x[i]));
            (from != to && into.is_none_or(|s| to == s)).then(|| {
                let (a, c) = (x[i - 1] - b.angle, x[i] - b.angle);
                t[i - 1] + a / (a - c) * (t[i] - t[i - 1])
            })
        })
    };
    crossing(Some(rest_side)).or_else(|| crossing(None))
}

/// Motion before the block, the contact, the stop, and the motion after the
/// restart (`t_restart`: the block's removal or a later perturbation).
pub fn collision(
    r: &Record,
    t_start: f64,
    block: &Block,
    t_restart: f64,
    o: &RobotOptions,
) -> Result<Collision, MetricError> {
    let [before, after] = before_after(r, block.insert_s, t_restart, o.cycles.min_pp);
    let contact_s = contact_time(r.t, r.angle, block);
    let period = 1.0 / before.f.value;
    let stop_s = match contact_s {
        Some(tc) if period.is_finite() => {
            time_to_stop(r.t, r.angle, tc, block.remove_s, 0.5 * period, o.stop_tol)?
        }
        _ => None,
    };
    let stop_periods = if !period.is_finite() {
        f64::NAN
    } else {
        stop_s.map_or(f64::INFINITY, |s| s / period)
    };
    let stop_at = |tol: f64| -> Result<f64, MetricError> {
        Ok(match contact_s {
            Some(tc) if period.is_finite() && tol > 0.0 && r.resolution > 0.0 => {
                time_to_stop(r.t, r.angle, tc, block.remove_s, 0.5 * period, tol)?
                    .map_or(f64::NAN, |s| s / period)
            }
            _ => f64::NAN,
        })
    };
    let stop_periods_bounds = (
        stop_at(o.stop_tol + r.resolution)?,
        stop_at(o.stop_tol - r.resolution)?,
    );
    Ok(Collision {
        regime: classify(&r.cycles, t_start, r.end(), &o.regime),
        before,
        after,
        contact_s,
        stop_s,
        stop_periods,
        stop_periods_bounds,
    })
}

impl Collision {
    /// When the wing is held still (s): the contact plus the time it took to
    /// stop (`stop_s` is a duration from the contact, not an instant).
    pub fn held_from(&self) -> Option<f64> {
        Some(self.contact_s? + self.stop_s?)
    }
}

/// Range (max − min) of a logged signal over `[a, b)`; NaN without samples.
pub fn range_over(t: &[f64], v: &[f64], a: f64, b: f64) -> f64 {
    let (lo, hi) = t
        .iter()
        .zip(v)
        .filter(|(t, _)| **t >= a && **t < b)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |r, (_, &v)| {
            (r.0.min(v), r.1.max(v))
        });
    if hi >= lo { hi - lo } else { f64::NAN }
}

/// Fig 3.11: the range of the actuator command `(t, cmd)` over the motion
/// before the block (`[insert/2, insert)`, the window of the motion before)
/// and while the block holds the wing: from a tenth of the held time after
/// the wing stopped (the dSA filter rings down for tens of ms after the
/// velocity reaches zero) to the block's removal. A wing that never stops is
/// "held" from its contact on. `None` without a contact.
pub fn command_ranges(t: &[f64], cmd: &[f64], block: &Block, c: &Collision) -> Option<(f64, f64)> {
    let held = c.held_from().or(c.contact_s)?;
    let from = held + 0.1 * (block.remove_s - held);
    Some((
        range_over(t, cmd, 0.5 * block.insert_s, block.insert_s),
        range_over(t, cmd, from, block.remove_s),
    ))
}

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
            && self.f_fft.is_some_and(|f| super::entrained(f, f_s, tol))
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
    use std::f64::consts::PI;

    fn grid(fs: f64, dur: f64) -> Vec<f64> {
        (0..(fs * dur) as usize).map(|i| i as f64 / fs).collect()
    }

    fn opts() -> RobotOptions {
        RobotOptions {
            cycles: CycleOptions {
                f_max: 15.0,
                min_pp: 2f64.to_radians(),
            },
            regime: RegimeOptions::default(),
            fft_band: (0.3, 10.0),
            stop_tol: 1f64.to_radians(),
        }
    }

    /// Rounds to a 4096-count encoder, as the logs are.
    fn encoder(x: f64) -> f64 {
        let q = 2.0 * PI / 4096.0;
        (x / q).round() * q
    }

    /// splitmix64 uniform in [0, 1) and a Box–Muller normal.
    struct Rand(u64);
    impl Rand {
        fn u(&mut self) -> f64 {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
        }
        fn n(&mut self) -> f64 {
            (-2.0 * (1.0 - self.u()).ln()).sqrt() * (TAU * self.u()).cos()
        }
    }
    use std::f64::consts::TAU;

    /// Monte Carlo coverage of the steady amplitude's 95 % interval with a
    /// known truth: limit cycles (a sine with a 10 % third harmonic, so the
    /// peaks are not those of a sine) at random amplitude, frequency and
    /// phase, recorded (a) by a 4096-count encoder with 0.15 count of read
    /// noise at 1 kHz, as the roboflapper, and (b) with white noise of
    /// 0.15° at 10 kHz, as the robobee's sensor. The truth is the waveform's
    /// exact peak-to-peak. With the raw highest and lowest samples (the
    /// former estimator) (a) read the same counts every cycle, a zero-width
    /// interval that missed the truth in most runs, and (b) overshot by the
    /// noise at both ends (+1.5 % at 8°) in every cycle alike.
    #[test]
    fn amplitude_intervals_cover_the_truth_at_their_level() {
        let mut rng = Rand(20230601);
        for (case, fs, noise_deg, counts) in [
            ("encoder", 1000.0, 0.0f64, Some(4096u32)),
            ("sensor", 1e4, 0.15, None),
        ] {
            let (runs, mut covered, mut rel) = (300, 0, Vec::new());
            for _ in 0..runs {
                let pp_deg = if counts.is_some() {
                    3.0 + 100.0 * rng.u()
                } else {
                    5.0 + 40.0 * rng.u()
                };
                let f = if counts.is_some() {
                    2.0 + 4.0 * rng.u()
                } else {
                    60.0 + 40.0 * rng.u()
                };
                let ph = TAU * rng.u();
                let dur = 40.0 / f;
                let t = grid(fs, dur);
                let wave = |s: f64| {
                    let w = TAU * f * s + ph;
                    w.sin() + 0.1 * (3.0 * w).sin()
                };
                // exact peak-to-peak of sin w + 0.1 sin 3w: its extrema are where cos w + 0.3 cos 3w = 0
                let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
                for i in 0..200_000 {
                    let w = TAU * i as f64 / 200_000.0;
                    let v = w.sin() + 0.1 * (3.0 * w).sin();
                    lo = lo.min(v);
                    hi = hi.max(v);
                }
                let scale = pp_deg.to_radians() / (hi - lo);
                let truth = pp_deg.to_radians();
                let q = counts.map_or(0.0, |c| TAU / c as f64);
                let x: Vec<f64> = t
                    .iter()
                    .map(|&s| {
                        let v = scale * wave(s);
                        match counts {
                            Some(_) => (v / q + 0.15 * rng.n()).round() * q,
                            None => v + noise_deg.to_radians() * rng.n(),
                        }
                    })
                    .collect();
                let mut o = opts();
                o.cycles.f_max = 2.0 * f;
                let r = Record::new(&t, &x, &o.cycles).unwrap().with_resolution(q);
                let m = steady_motion(&r.cycles, 0.25 * dur, dur + 1.0, o.cycles.min_pp, q);
                if m.pp.ci.0 <= truth && truth <= m.pp.ci.1 {
                    covered += 1;
                }
                rel.push((m.pp.value / truth - 1.0).abs());
            }
            rel.sort_by(f64::total_cmp);
            let share = covered as f64 / runs as f64;
            let median = rel[rel.len() / 2];
            println!("{case}: coverage {share:.3}, median |relative error| {median:.2e}");
            assert!(
                share >= 0.9,
                "{case}: 95 % intervals cover the truth in {share:.3} of runs"
            );
            assert!(median < 2e-3, "{case}: median relative error {median:.2e}");
        }
    }

    #[test]
    fn fitted_extremum_of_a_harmonic_wave_is_its_peak() {
        // a peak between samples (phase offset), with a third harmonic
        let w = |j: f64| {
            let p = TAU * (j - 50.3) / 101.0;
            2.0 * (p.cos() + 0.1 * (3.0 * p).cos())
        };
        let x: Vec<f64> = (0..300).map(|j| w(j as f64)).collect();
        let v = crate::oscillation::extremum(&x, 50, 101.0, true).unwrap();
        assert!((v - 2.2).abs() < 1e-6, "{v}");
        let lo = crate::oscillation::extremum(&x, 101, 101.0, false).unwrap();
        let exact = (0..100_000)
            .map(|j| w(50.3 + 101.0 * j as f64 / 100_000.0))
            .fold(f64::INFINITY, f64::min);
        assert!((lo - exact).abs() < 1e-6, "{lo} vs {exact}");
        // the period leaves the record, or is too short to fit
        assert_eq!(crate::oscillation::extremum(&x, 20, 101.0, true), None);
        assert_eq!(crate::oscillation::extremum(&x, 20, 11.0, true), None);
    }

    #[test]
    fn free_run_recovers_a_limit_cycle_with_intervals_that_cover_it() {
        let t = grid(1000.0, 20.0);
        // grows from the pulse to 0.6 rad amplitude (1.2 rad peak-to-peak) at 5.1 Hz
        let x: Vec<f64> = t
            .iter()
            .map(|&s| encoder(0.6 * (1.0 - (-(s / 1.5)).exp()) * (2.0 * PI * 5.1 * s).sin()))
            .collect();
        let r = Record::new(&t, &x, &opts().cycles).unwrap();
        let f = free_run(&r, 0.6, &opts()).unwrap();
        assert_eq!(f.regime, Regime::Stable);
        let pp_true = 1.2 * (1.0 - (-(17.0f64 / 1.5)).exp());
        assert!((f.tail.pp.value / pp_true - 1.0).abs() < 2e-3, "{f:?}");
        assert!(f.tail.pp.ci.0 <= pp_true + 2e-3 && pp_true - 2e-3 <= f.tail.pp.ci.1);
        assert!((f.tail.f.value - 5.1).abs() < 5e-3, "{f:?}");
        assert!(f.tail.f.ci.0 < 5.1 && 5.1 < f.tail.f.ci.1, "{f:?}");
        assert!((f.f_fft.unwrap() - 5.1).abs() < 5e-3);
    }

    #[test]
    fn a_decaying_run_is_no_oscillation_without_a_frequency() {
        let t = grid(1000.0, 10.0);
        let x: Vec<f64> = t
            .iter()
            .map(|&s| encoder(0.3 * (-4.0 * s).exp() * (2.0 * PI * 2.3 * s).sin()))
            .collect();
        let r = Record::new(&t, &x, &opts().cycles).unwrap();
        let f = free_run(&r, 0.6, &opts()).unwrap();
        assert_eq!(f.regime, Regime::NoOscillation);
        assert_eq!(f.tail.summary.cycles, 0);
        assert_eq!(f.f_fft, None);
    }

    #[test]
    fn mass_change_sees_both_motions() {
        let t = grid(1000.0, 20.0);
        let x: Vec<f64> = t
            .iter()
            .map(|&s| {
                let (a, f) = if s < 10.0 { (0.5, 5.0) } else { (0.3, 4.0) };
                encoder(a * (2.0 * PI * f * s).sin())
            })
            .collect();
        let r = Record::new(&t, &x, &opts().cycles).unwrap();
        let m = mass_change(&r, 0.6, 10.0, &opts());
        assert!((m.before.pp.value - 1.0).abs() < 3e-3, "{m:?}");
        assert!((m.before.f.value - 5.0).abs() < 0.01);
        assert!((m.after.pp.value - 0.6).abs() < 3e-3, "{m:?}");
        assert!((m.after.f.value - 4.0).abs() < 0.01);
    }

    /// A wing at 5 Hz, ±40°, meets a block at +20° on its way back at
    /// `t_c`: it presses 0.5° into it for 5 ms, bounces 5° off it for 60 ms
    /// and rests pressed into it until the block goes at 12 s. The block
    /// arrived behind it while it swung outwards, after crossing +20° going up.
    fn collided(t_c: f64) -> (Vec<f64>, Vec<f64>) {
        let t = grid(1000.0, 14.0);
        let b = 20f64.to_radians();
        let pressed = b - 0.5f64.to_radians();
        let x: Vec<f64> = t
            .iter()
            .map(|&s| {
                let v = if s < t_c {
                    40f64.to_radians() * (2.0 * PI * 5.0 * s).sin()
                } else if s < t_c + 0.005 {
                    pressed
                } else if s < t_c + 0.065 {
                    b + 5f64.to_radians() * (PI * (s - t_c - 0.005) / 0.06).sin()
                } else if s < 12.0 {
                    pressed
                } else {
                    40f64.to_radians() * (2.0 * PI * 5.0 * (s - 12.0) + 0.5).sin()
                };
                encoder(v)
            })
            .collect();
        (t, x)
    }

    /// A 5 Hz wing meeting a block at +20° inserted at 10 s (removed at
    /// 12 s): the contact time, the record and the block.
    fn blocked() -> (f64, Vec<f64>, Vec<f64>, Block) {
        let t_c = 10.0 + (0.5 - (0.5f64).asin() / PI) / 5.0;
        let (t, x) = collided(t_c);
        let b = Block {
            insert_s: 10.0,
            remove_s: 12.0,
            angle: 20f64.to_radians(),
        };
        (t_c, t, x, b)
    }

    #[test]
    fn contact_is_the_return_onto_the_block_not_the_outward_swing() {
        // the wing crosses +20° going up at 10.0138 s, peaks at 10.05 s and
        // comes back down through +20° at 10.0862 s: that is the contact
        let (t_c, t, x, b) = blocked();
        let c = contact_time(&t, &x, &b).unwrap();
        assert!((c - t_c).abs() < 2e-3, "{c} vs {t_c}");
        let r = Record::new(&t, &x, &opts().cycles).unwrap();
        let col = collision(&r, 0.6, &b, 12.0, &opts()).unwrap();
        // stops when the bounce (5° high, 60 ms) is over
        let stop = col.stop_s.unwrap();
        assert!((stop - 0.065).abs() < 0.01, "{col:?}");
        assert!((col.stop_periods - 0.325).abs() < 0.05, "{col:?}");
        // without a resolution no bounds; with one they bracket the estimate
        assert!(col.stop_periods_bounds.0.is_nan());
        let q = 2.0 * PI / 4096.0;
        let rq = Record::new(&t, &x, &opts().cycles)
            .unwrap()
            .with_resolution(q);
        let cq = collision(&rq, 0.6, &b, 12.0, &opts()).unwrap();
        let (lo, hi) = cq.stop_periods_bounds;
        assert!(lo <= cq.stop_periods && cq.stop_periods <= hi, "{cq:?}");
        assert!((col.before.f.value - 5.0).abs() < 0.01);
        assert!((col.after.f.value - 5.0).abs() < 0.01);
    }

    /// The held window starts when the wing has stopped: at the contact plus
    /// the stop time. (It was taken from the stop *duration* as if it were an
    /// instant, so the "held" window began near t = 1 s and contained all the
    /// flapping before the block: identical command ranges before and while
    /// held, whatever the controller did.)
    #[test]
    fn command_range_while_held_is_measured_after_the_stop() {
        let (t_c, t, x, b) = blocked();
        let r = Record::new(&t, &x, &opts().cycles).unwrap();
        let col = collision(&r, 0.6, &b, 12.0, &opts()).unwrap();
        let held = col.held_from().unwrap();
        assert!((held - (t_c + 0.065)).abs() < 0.01, "{held}");
        // a dSA-like command: ±1 N m while flapping, ringing down after the
        // contact with a 20 ms time constant, zero while held, back after 12 s
        let cmd: Vec<f64> = t
            .iter()
            .map(|&s| {
                if s < t_c {
                    (2.0 * PI * 5.0 * s).cos()
                } else if s < 12.0 {
                    (-(s - t_c) / 0.02).exp()
                } else {
                    (2.0 * PI * 5.0 * s).cos()
                }
            })
            .collect();
        let (before, while_held) = command_ranges(&t, &cmd, &b, &col).unwrap();
        assert!((before - 2.0).abs() < 1e-3, "{before}");
        assert!(while_held < 1e-3 * before, "{while_held}");
        // a command that keeps going keeps its range
        let sync: Vec<f64> = t
            .iter()
            .map(|&s| 0.1 * (2.0 * PI * 2.3 * s).sin())
            .collect();
        let (b0, h0) = command_ranges(&t, &sync, &b, &col).unwrap();
        assert!((h0 / b0 - 1.0).abs() < 1e-3, "{b0} {h0}");
        assert!(range_over(&t, &cmd, 20.0, 21.0).is_nan());
    }

    #[test]
    fn a_wing_that_keeps_flapping_never_stops() {
        let t = grid(1000.0, 14.0);
        let x: Vec<f64> = t
            .iter()
            .map(|&s| encoder(0.5 * (2.0 * PI * 5.0 * s).sin()))
            .collect();
        let r = Record::new(&t, &x, &opts().cycles).unwrap();
        let b = Block {
            insert_s: 10.0,
            remove_s: 12.0,
            angle: 20f64.to_radians(),
        };
        let col = collision(&r, 0.6, &b, 12.0, &opts()).unwrap();
        assert!(col.contact_s.is_some());
        assert_eq!(col.stop_s, None);
        assert!(col.stop_periods.is_infinite());
    }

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
