//! Work and power of a work-loop recording, per cycle, defined as the
//! muscle-physiology reference package workloopR (rOpenSci) defines them in
//! `select_cycles` and `analyze_workloop`:
//! - Cycles: the length record low-pass filtered (R `signal::butter(2,
//!   0.05)` with R's zero-padded `filtfilt`), peaks as runs of at least
//!   `floor(0.25 fs / f) − 1` rises and falls (`pracma::findpeaks`), and
//!   cycles by one of workloopR's three definitions ([`CycleDef`]): L0 to L0
//!   between the midpoints of each trough and peak (R's `round`, half to
//!   even), from the first trough to the last peak; peak to peak; trough to
//!   trough (each peak's preceding trough, and the last peak's following
//!   one). The span after the last boundary joins cycle 0, which is never
//!   kept.
//! - Work: `−∮ F dL` by the trapezoidal rule over the cycle (J, from mN and
//!   mm), positive when the muscle does work on the lever.
//! - Net power: the mean of `F v` over the cycle, `v` the backward difference
//!   of length times `fs` and the velocity multiplier (−1: shortening is
//!   positive), low-pass filtered as the length was (W).
//!
//! The gear ratio (`fix_GR`) scales length by `1/GR` and force by `GR`
//! before anything else.

use serde::Serialize;
use springwing_signal::butterworth::{FilterKind, butter};
use springwing_signal::filtfilt::filtfilt_zero_padded;
use springwing_signal::findpeaks::findpeaks;

use crate::MetricError;

/// Where a cycle starts and ends (workloopR's `cycle_def`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CycleDef {
    /// `lo`: from L0 (the rest length, midway up the lengthening) to L0.
    #[default]
    LoToLo,
    /// `p2p`: from one length peak to the next.
    PeakToPeak,
    /// `t2t`: from one length trough to the next.
    TroughToTrough,
}

impl CycleDef {
    /// workloopR's name of the definition: `lo`, `p2p` or `t2t`.
    pub fn name(self) -> &'static str {
        match self {
            CycleDef::LoToLo => "lo",
            CycleDef::PeakToPeak => "p2p",
            CycleDef::TroughToTrough => "t2t",
        }
    }
}

impl std::str::FromStr for CycleDef {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "lo" => Ok(CycleDef::LoToLo),
            "p2p" => Ok(CycleDef::PeakToPeak),
            "t2t" => Ok(CycleDef::TroughToTrough),
            _ => Err(format!(
                "`{s}` is not a cycle definition: lo (L0 to L0), p2p (peak to peak) or t2t (trough to trough)"
            )),
        }
    }
}

/// How a work loop is split into cycles and its power computed.
#[derive(Debug, Clone, PartialEq)]
pub struct WorkLoopOptions {
    /// Where each cycle starts and ends.
    pub cycle_def: CycleDef,
    /// Lever gear ratio (length / GR, force × GR).
    pub gear_ratio: f64,
    /// Cycles to analyse, numbered from 1 as workloopR numbers them.
    pub keep_cycles: Vec<usize>,
    /// Order and cutoff (fraction of Nyquist) of the length filter.
    pub filter_order: usize,
    pub filter_cutoff: f64,
    /// Cutoff of the velocity filter (fraction of Nyquist, order 2).
    pub velocity_cutoff: f64,
    /// Sign of velocity (−1: shortening counts as positive).
    pub velocity_multiplier: f64,
}

impl Default for WorkLoopOptions {
    /// workloopR's defaults (`cycle_def = "lo"`, `keep_cycles = 4:6`,
    /// `bworth_order = 2`, `bworth_freq = 0.05`, `vel_bf = 0.05`, `M = −1`),
    /// gear ratio 1.
    fn default() -> Self {
        Self {
            cycle_def: CycleDef::LoToLo,
            gear_ratio: 1.0,
            keep_cycles: vec![4, 5, 6],
            filter_order: 2,
            filter_cutoff: 0.05,
            velocity_cutoff: 0.05,
            velocity_multiplier: -1.0,
        }
    }
}

/// One analysed cycle.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct WorkLoopCycle {
    /// `a`, `b`, … in the order of the kept cycles.
    pub label: char,
    /// The cycle's number in the whole recording (from 1).
    pub number: usize,
    /// Samples `start..end` of the recording.
    pub start: usize,
    pub end: usize,
    /// Net work over the cycle (J).
    pub work_j: f64,
    /// Mean instantaneous power over the cycle (W).
    pub net_power_w: f64,
}

/// R's `round` of `n / 2` for an integer `n`: halves go to the even neighbour.
fn half_round_even(n: usize) -> usize {
    let q = n / 2;
    if n % 2 == 1 && q % 2 == 1 { q + 1 } else { q }
}

/// The cycle number of every sample (0 for the spans before the first and
/// after the last boundary), cycles as `def` defines them.
pub fn cycle_numbers(
    length_mm: &[f64],
    fs: f64,
    cycle_hz: f64,
    def: CycleDef,
    order: usize,
    cutoff: f64,
) -> Result<Vec<usize>, MetricError> {
    if !(fs > 0.0 && cycle_hz > 0.0 && cycle_hz < fs) {
        return Err(MetricError::Invalid(format!(
            "cycle frequency {cycle_hz} Hz and sampling {fs} Hz: need 0 < cycle < sampling"
        )));
    }
    let tf = butter(order, cutoff, 2.0, FilterKind::LowPass)?;
    let smooth = filtfilt_zero_padded(&tf, length_mm)?;
    let runs = ((0.25 * fs / cycle_hz).floor() as usize).saturating_sub(1);
    let peaks = findpeaks(&smooth, runs, runs);
    if peaks.is_empty() {
        return Err(MetricError::Invalid(format!(
            "no length cycle found (runs of {runs} rises and falls at {cycle_hz} Hz)"
        )));
    }
    // boundaries as R's 1-based sample counts
    let last = peaks.len() - 1;
    let splits: Vec<usize> = match def {
        // the first trough, the trough–peak midpoints, the last peak
        CycleDef::LoToLo => {
            let mut s: Vec<usize> = peaks
                .iter()
                .map(|p| half_round_even(p.start + 1 + p.peak + 1))
                .collect();
            s[0] = peaks[0].start + 1;
            s[last] = peaks[last].peak + 1;
            s
        }
        CycleDef::PeakToPeak => peaks.iter().map(|p| p.peak + 1).collect(),
        // each peak's preceding trough and the last peak's following one
        CycleDef::TroughToTrough => peaks
            .iter()
            .map(|p| p.start + 1)
            .chain([peaks[last].end + 1])
            .collect(),
    };
    let mut bounds = vec![0];
    bounds.extend(splits);
    bounds.push(length_mm.len());
    let mut number = vec![0; length_mm.len()];
    for (i, w) in bounds.windows(2).enumerate() {
        for n in number.iter_mut().take(w[1]).skip(w[0]) {
            *n = i;
        }
    }
    // the span after the last boundary is not a cycle
    let top = number.iter().copied().max().unwrap_or(0);
    for n in number.iter_mut().filter(|n| **n == top) {
        *n = 0;
    }
    Ok(number)
}

/// The stimulus phase as workloopR's `read_ddf` gives it: the time from the
/// length maximum to the first stimulus (the first maximum of each record),
/// in cycles of `cycle_hz`, as a percentage wrapped to [−50, 50): positive
/// when the stimulus comes after the peak. Measured from the peak
/// (`from_peak`, workloopR's `phase_from_peak = TRUE`) or, its default, from
/// L0 on the way up, a quarter cycle before the peak (+25 %).
pub fn stimulus_phase(
    length_mm: &[f64],
    stim: &[f64],
    fs: f64,
    cycle_hz: f64,
    from_peak: bool,
) -> Result<f64, MetricError> {
    crate::check_len(length_mm.len(), stim.len())?;
    if length_mm.is_empty() || !(fs > 0.0 && cycle_hz > 0.0) {
        return Err(MetricError::Invalid(format!(
            "stimulus phase of {} samples at {fs} Hz, cycle {cycle_hz} Hz",
            length_mm.len()
        )));
    }
    // R's which.max: the first maximum
    let first_max = |x: &[f64]| {
        x.iter()
            .enumerate()
            .fold(0, |best, (i, v)| if *v > x[best] { i } else { best })
    };
    let mut phase = (first_max(stim) as f64 - first_max(length_mm) as f64) / fs * cycle_hz;
    if !from_peak {
        phase += 0.25;
    }
    Ok(((phase + 0.5).rem_euclid(1.0) - 0.5) * 100.0)
}

/// `−∫ F dL` by the trapezoidal rule, in J from mN and mm.
fn work(length_mm: &[f64], force_mn: &[f64]) -> f64 {
    -0.5 * length_mm
        .windows(2)
        .zip(force_mn.windows(2))
        .map(|(l, f)| (l[1] - l[0]) / 1000.0 * (f[1] + f[0]) / 1000.0)
        .sum::<f64>()
}

/// Work and net power of the kept cycles of a work loop (length in mm,
/// force in mN, both as recorded: the gear ratio is applied here).
pub fn work_loop(
    length_mm: &[f64],
    force_mn: &[f64],
    fs: f64,
    cycle_hz: f64,
    opts: &WorkLoopOptions,
) -> Result<Vec<WorkLoopCycle>, MetricError> {
    crate::check_len(length_mm.len(), force_mn.len())?;
    let gr = opts.gear_ratio;
    if !(gr > 0.0) {
        return Err(MetricError::Invalid(format!(
            "gear ratio {gr}: must be positive"
        )));
    }
    let length: Vec<f64> = length_mm.iter().map(|l| l / gr).collect();
    let force: Vec<f64> = force_mn.iter().map(|f| f * gr).collect();
    let number = cycle_numbers(
        &length,
        fs,
        cycle_hz,
        opts.cycle_def,
        opts.filter_order,
        opts.filter_cutoff,
    )?;
    let velocity_filter = butter(2, opts.velocity_cutoff, 2.0, FilterKind::LowPass)?;
    let mut kept: Vec<usize> = opts.keep_cycles.clone();
    kept.sort_unstable();
    kept.dedup();
    let mut cycles = Vec::new();
    for k in kept.into_iter().filter(|&k| k > 0) {
        let Some(start) = number.iter().position(|&n| n == k) else {
            continue; // workloopR ignores cycles that do not exist
        };
        let end = start + number[start..].iter().take_while(|&&n| n == k).count();
        let (l, f) = (&length[start..end], &force[start..end]);
        if l.len() < 3 {
            return Err(MetricError::TooFewPoints {
                needed: 3,
                got: l.len(),
            });
        }
        let v: Vec<f64> = l
            .windows(2)
            .map(|w| (w[1] - w[0]) * fs / 1000.0 * opts.velocity_multiplier)
            .collect();
        let v = filtfilt_zero_padded(&velocity_filter, &v)?;
        let power: f64 = f[1..].iter().zip(&v).map(|(f, v)| f * v / 1000.0).sum();
        cycles.push(WorkLoopCycle {
            label: (b'a' + cycles.len() as u8) as char,
            number: k,
            start,
            end,
            work_j: work(l, f),
            net_power_w: power / v.len() as f64,
        });
    }
    Ok(cycles)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn halves_round_to_even_as_r_does() {
        // R: round(c(0.5, 1.5, 2.5, 3.5)) is 0 2 2 4
        assert_eq!([1, 3, 5, 7].map(half_round_even), [0, 2, 2, 4]);
        assert_eq!([2, 4, 6].map(half_round_even), [1, 2, 3]);
    }

    /// A muscle as a linear spring-damper driven sinusoidally: over a whole
    /// cycle the elastic work vanishes and the damper absorbs
    /// π c ω A² (closed form), so the muscle's net work is −π c ω A².
    #[test]
    fn a_damper_absorbs_pi_c_omega_a_squared_per_cycle() {
        let (fs, f, a, c) = (10_000.0, 25.0, 1.0, 2.0); // mm, mN s/mm
        let w = 2.0 * std::f64::consts::PI * f;
        let n = (fs / f * 8.0) as usize;
        let t: Vec<f64> = (0..n).map(|i| i as f64 / fs).collect();
        let length: Vec<f64> = t.iter().map(|t| a * (w * t).sin()).collect();
        // force resisting lengthening: F = k L + c dL/dt
        let force: Vec<f64> = t
            .iter()
            .map(|t| 50.0 * a * (w * t).sin() + c * a * w * (w * t).cos())
            .collect();
        let cycles = work_loop(&length, &force, fs, f, &WorkLoopOptions::default()).unwrap();
        assert_eq!(cycles.iter().map(|c| c.label).collect::<String>(), "abc");
        let expected = -std::f64::consts::PI * c * w * a * a * 1e-6; // J
        for cy in &cycles {
            // one sample per 400 in a cycle: the L0 boundary is sampled
            assert!(
                (cy.work_j - expected).abs() < 0.01 * expected.abs(),
                "{} vs {expected}",
                cy.work_j
            );
            assert!((cy.end - cy.start) as f64 - fs / f <= 2.0);
            // net power is work per cycle times frequency, less a few per
            // cent: each cycle's velocity is filtered on its own, from rest
            // (as workloopR does), so its first samples carry a transient
            let p = expected * f;
            assert!(
                (cy.net_power_w - p).abs() < 0.05 * p.abs(),
                "{} vs {p}",
                cy.net_power_w
            );
        }
    }

    /// On a pure sine of length the three definitions start their cycles
    /// where the definitions say: at the peaks (p2p), at the troughs (t2t),
    /// at rest length on the way up (lo); each cycle is one period long.
    #[test]
    fn each_cycle_definition_starts_its_cycles_where_it_says() {
        let (fs, f) = (10_000.0, 25.0);
        let period = (fs / f) as usize; // 400 samples
        let n = period * 6 + 150;
        let w = 2.0 * std::f64::consts::PI * f / fs;
        // phase chosen so no extremum falls exactly between two samples
        let length: Vec<f64> = (0..n).map(|i| (w * i as f64 + 0.3).sin()).collect();
        for (def, phase_of_start) in [
            (CycleDef::PeakToPeak, std::f64::consts::FRAC_PI_2),
            (CycleDef::TroughToTrough, -std::f64::consts::FRAC_PI_2),
            (CycleDef::LoToLo, 0.0),
        ] {
            let number = cycle_numbers(&length, fs, f, def, 2, 0.05).unwrap();
            let top = *number.iter().max().unwrap();
            assert!(top >= 4, "{def:?}: {top} cycles");
            // the inner cycles: workloopR ends the last lo cycle at the last
            // peak, and warns that the first and last extrema may be off
            for k in 2..top {
                let start = number.iter().position(|&c| c == k).unwrap();
                let len = number.iter().filter(|&&c| c == k).count();
                assert!(
                    len.abs_diff(period) <= 2,
                    "{def:?} cycle {k}: {len} samples"
                );
                // the start's phase, modulo a period, within 2 samples
                let phase = (w * start as f64 + 0.3 - phase_of_start)
                    .rem_euclid(2.0 * std::f64::consts::PI);
                let off = phase.min(2.0 * std::f64::consts::PI - phase) / w;
                assert!(off <= 2.0, "{def:?} cycle {k} starts {off} samples off");
            }
        }
        assert_eq!("t2t".parse::<CycleDef>(), Ok(CycleDef::TroughToTrough));
        assert!("peak".parse::<CycleDef>().unwrap_err().contains("p2p"));
    }

    /// A stimulus a known time after the length peak: its phase is that time
    /// in cycles, wrapped to ±50 %, and a quarter cycle more from L0.
    #[test]
    fn the_stimulus_phase_is_the_delay_after_the_peak_in_cycles() {
        let (fs, f) = (10_000.0, 25.0); // the peak at 10 ms, period 40 ms
        let n = 2000;
        let length: Vec<f64> = (0..n)
            .map(|i| (2.0 * std::f64::consts::PI * f * i as f64 / fs).sin())
            .collect();
        for (stim_at, from_peak, want) in [
            (110, true, 2.5),   // 1 ms after the peak: 1/40 cycle
            (50, true, -12.5),  // 5 ms before it
            (50, false, 12.5),  // the same from L0
            (330, true, -42.5), // 23 ms after: wraps to 17 ms before
        ] {
            let mut stim = vec![0.0; n];
            stim[stim_at] = 1.0;
            stim[stim_at + 400] = 1.0; // later pulses do not count
            let p = stimulus_phase(&length, &stim, fs, f, from_peak).unwrap();
            assert!(
                (p - want).abs() < 1e-9,
                "{stim_at} {from_peak}: {p} vs {want}"
            );
            assert!((-50.0..50.0).contains(&p));
        }
    }

    #[test]
    fn a_recording_without_cycles_is_a_named_error() {
        let flat = vec![0.0; 1000];
        let e = work_loop(&flat, &flat, 1000.0, 10.0, &WorkLoopOptions::default()).unwrap_err();
        assert!(e.to_string().contains("no length cycle found"), "{e}");
        let e =
            work_loop(&flat, &flat[1..], 1000.0, 10.0, &WorkLoopOptions::default()).unwrap_err();
        assert!(matches!(e, MetricError::LengthMismatch { .. }));
    }
}
