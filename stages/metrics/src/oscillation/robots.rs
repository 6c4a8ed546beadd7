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
    Cycle, CycleOptions, Regime, RegimeOptions, Steady, classify, cycles, fft_peak_frequency,
    steady,
};
use crate::MetricError;

mod forced;
mod obstacle;

pub use forced::{Transition, Window, holds, steady_window, transition};
pub use obstacle::{Block, Collision, collision, command_ranges, contact_time, range_over};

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

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    pub(super) fn grid(fs: f64, dur: f64) -> Vec<f64> {
        (0..(fs * dur) as usize).map(|i| i as f64 / fs).collect()
    }

    pub(super) fn opts() -> RobotOptions {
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
    pub(super) fn encoder(x: f64) -> f64 {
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
}
