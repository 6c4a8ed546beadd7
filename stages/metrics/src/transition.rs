//! Real-time synchronous → asynchronous transitions of the robobee wing
//! (Ch4 §4.6.3, Figs 4.3h–i, D.6): the phases of a run from its logged K_r,
//! the steady amplitude and frequency of its fully synchronous and fully
//! asynchronous phases, and how much its cycles fluctuate while K_r is
//! ramped.
//!
//! Definitions (the thesis describes the transitions in words only):
//! - Phases from the K_r record: synchronous while K_r ≥ 0.999, the ramp
//!   until K_r first reaches ≤ 0.001, then fully asynchronous.
//! - Steady values: mean cycle peak-to-peak and frequency over the cycles that
//!   start in the second half of a phase (the first half settles).
//! - Fluctuation of a sequence of cycle values during the ramp: the RMS of
//!   the relative change from one cycle to the next. A smooth change of
//!   amplitude over the 2 s ramp (hundreds of cycles) adds almost nothing;
//!   beating between f_s and f_a changes the amplitude and the peak spacing
//!   from cycle to cycle.
//! - "No appreciable change in amplitude" (§4.6.3): every ramp cycle within
//!   [`SMOOTH_BAND`] of the synchronous amplitude, and the ramp's amplitude
//!   and frequency fluctuations below [`SMOOTH_FLUCTUATION`]. "Fluctuate":
//!   a fluctuation of amplitude or frequency above [`FLUCTUATING`].

use serde::Serialize;

use crate::MetricError;
use crate::oscillation::{Cycle, mean_sd};

/// K_r at or above this is fully synchronous, at or below `1 −` it fully asynchronous.
const KR_FULL: f64 = 0.999;

/// Start of the K_r ramp and of the fully asynchronous phase (s).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct KrPhases {
    pub ramp_start: f64,
    pub async_start: f64,
    pub end: f64,
}

/// The phases of a run from its K_r record sampled at `t`.
pub fn kr_phases(t: &[f64], kr: &[f64]) -> Result<KrPhases, MetricError> {
    crate::check_len(t.len(), kr.len())?;
    if t.len() < 3 {
        return Err(MetricError::TooFewPoints {
            needed: 3,
            got: t.len(),
        });
    }
    let ramp = (0..kr.len())
        .find(|&i| kr[i].is_finite() && kr[i] < KR_FULL)
        .ok_or_else(|| MetricError::Invalid("K_r never leaves 1".into()))?;
    if ramp == 0 {
        return Err(MetricError::Invalid(
            "the run does not start fully synchronous".into(),
        ));
    }
    let asy = (ramp..kr.len())
        .find(|&i| kr[i] <= 1.0 - KR_FULL)
        .ok_or_else(|| MetricError::Invalid("K_r never reaches 0".into()))?;
    Ok(KrPhases {
        ramp_start: t[ramp],
        async_start: t[asy],
        end: t[t.len() - 1],
    })
}

/// One transition run summarised; amplitudes in the cycles' units.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TransitionSummary {
    pub phases: KrPhases,
    /// Steady fully synchronous and fully asynchronous amplitude and frequency.
    pub sync_pp: f64,
    pub sync_f: f64,
    pub async_pp: f64,
    pub async_f: f64,
    /// Cycles during the ramp, their smallest and largest amplitude over the
    /// synchronous amplitude, and the fluctuations of amplitude and frequency.
    pub ramp_cycles: usize,
    pub ramp_pp_min_ratio: f64,
    pub ramp_pp_max_ratio: f64,
    pub ramp_pp_fluctuation: f64,
    pub ramp_f_fluctuation: f64,
}

/// Ramp cycles within this factor of the synchronous amplitude (either way)
/// are "no appreciable change".
pub const SMOOTH_BAND: f64 = 1.25;
/// Cycle-to-cycle RMS change below this is smooth ...
pub const SMOOTH_FLUCTUATION: f64 = 0.05;
/// ... and above this it fluctuates.
pub const FLUCTUATING: f64 = 0.10;

/// RMS of the relative change from one value to the next.
pub fn fluctuation(v: &[f64]) -> f64 {
    let d: Vec<f64> = v
        .windows(2)
        .filter(|w| w[0] > 0.0 && w[1].is_finite())
        .map(|w| (w[1] - w[0]) / w[0])
        .collect();
    if d.is_empty() {
        return f64::NAN;
    }
    (d.iter().map(|x| x * x).sum::<f64>() / d.len() as f64).sqrt()
}

/// Summarises a run from its cycles (start time, peak-to-peak, period) and
/// its phases; cycles below `min_pp` are not oscillation.
pub fn summarise(
    cycles: &[Cycle],
    ph: &KrPhases,
    min_pp: f64,
) -> Result<TransitionSummary, MetricError> {
    let within = |a: f64, b: f64| -> Vec<&Cycle> {
        cycles
            .iter()
            .filter(|c| c.t >= a && c.t < b && c.pp >= min_pp)
            .collect()
    };
    let steady = |a: f64, b: f64| -> (f64, f64) {
        let sel = within(0.5 * (a + b), b);
        let pp = mean_sd(&sel.iter().map(|c| c.pp).collect::<Vec<_>>()).0;
        let f = mean_sd(&sel.iter().map(|c| c.frequency()).collect::<Vec<_>>()).0;
        (pp, f)
    };
    let t0 = cycles.first().map_or(0.0, |c| c.t.min(0.0));
    let (sync_pp, sync_f) = steady(t0, ph.ramp_start);
    let (async_pp, async_f) = steady(ph.async_start, ph.end);
    // every cycle that starts in the ramp counts, oscillating or not
    let ramp: Vec<&Cycle> = cycles
        .iter()
        .filter(|c| c.t >= ph.ramp_start && c.t < ph.async_start)
        .collect();
    if ramp.len() < 3 || !(sync_pp > 0.0) {
        return Err(MetricError::Invalid(format!(
            "{} cycles during the ramp, synchronous amplitude {sync_pp}",
            ramp.len()
        )));
    }
    let pp: Vec<f64> = ramp.iter().map(|c| c.pp).collect();
    let f: Vec<f64> = ramp.iter().map(|c| c.frequency()).collect();
    let lo = pp.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = pp.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    Ok(TransitionSummary {
        phases: *ph,
        sync_pp,
        sync_f,
        async_pp,
        async_f,
        ramp_cycles: ramp.len(),
        ramp_pp_min_ratio: lo / sync_pp,
        ramp_pp_max_ratio: hi / sync_pp,
        ramp_pp_fluctuation: fluctuation(&pp),
        ramp_f_fluctuation: fluctuation(&f),
    })
}

impl TransitionSummary {
    /// §4.6.3 "no appreciable change in amplitude, and high-power
    /// oscillations are maintained across the full range of K_r".
    pub fn smooth(&self) -> bool {
        self.ramp_pp_min_ratio >= 1.0 / SMOOTH_BAND
            && self.ramp_pp_max_ratio <= SMOOTH_BAND
            && self.ramp_pp_fluctuation < SMOOTH_FLUCTUATION
            && self.ramp_f_fluctuation < SMOOTH_FLUCTUATION
    }
    /// Fig 4.3 caption: "interference ... causes the oscillation amplitude
    /// and emergent frequency to fluctuate during the transition regime".
    pub fn fluctuates(&self) -> bool {
        self.ramp_pp_fluctuation > FLUCTUATING || self.ramp_f_fluctuation > FLUCTUATING
    }
    /// Stable oscillation in both fully synchronous and fully asynchronous
    /// phases (§4.6.3): both steady amplitudes at least `min_pp`.
    pub fn both_modes_oscillate(&self, min_pp: f64) -> bool {
        self.sync_pp >= min_pp && self.async_pp >= min_pp
    }
}

/// The stiffness (per unit gain F_a/T, N m/rad) that the asynchronous term
/// of the combined forcing adds at angular frequency `omega` (rad/s), from
/// its linearisation: F_async = −(F_a/T)(g ∗ φ̇) (Eq D.7) with the unit-area
/// kernel g(t) ∝ e^(−r4 t) − e^(−r3 t), H(s) = r3 r4 / ((s + r3)(s + r4)),
/// so I φ̈ + k φ = −(F_a/T) s H(s) φ and the real part of s H(s) at s = iω,
/// −ω Im H(iω) = r3 r4 (r3 + r4) ω² / ((r3 r4 − ω²)² + (r3 + r4)² ω²), adds
/// to k. It is positive for every ω, r3, r4 > 0: at K_r = 0 the emergent
/// frequency lies above the natural frequency √(k/I) at any gain.
pub fn dsa_added_stiffness(r3: f64, r4: f64, omega: f64) -> f64 {
    let w2 = omega * omega;
    r3 * r4 * (r3 + r4) * w2 / ((r3 * r4 - w2).powi(2) + (r3 + r4).powi(2) * w2)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::oscillation::{CycleOptions, cycles};
    use std::f64::consts::TAU;

    /// A run: K_r = 1 for 1 s, ramp to 0 over 1 s, 0 for 1 s; the angle is
    /// K_r·A_s sin(2π f_s t) + (1 − K_r)·A_a sin(2π f_a t).
    fn run(f_s: f64, f_a: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let fs = 10_000.0;
        let t: Vec<f64> = (0..30_000).map(|i| i as f64 / fs).collect();
        let kr: Vec<f64> = t
            .iter()
            .map(|&s| {
                if s < 1.0 {
                    1.0
                } else if s < 2.0 {
                    2.0 - s
                } else {
                    0.0
                }
            })
            .collect();
        let x = t
            .iter()
            .zip(&kr)
            .map(|(&s, &k)| k * (TAU * f_s * s).sin() + (1.0 - k) * (TAU * f_a * s).sin())
            .collect();
        (t, x, kr)
    }

    fn summary(f_s: f64, f_a: f64) -> TransitionSummary {
        let (t, x, kr) = run(f_s, f_a);
        let ph = kr_phases(&t, &kr).unwrap();
        let c = cycles(
            &t,
            &x,
            &CycleOptions {
                f_max: 400.0,
                min_pp: 0.05,
            },
        )
        .unwrap();
        summarise(&c, &ph, 0.05).unwrap()
    }

    #[test]
    fn dsa_term_stiffens_at_every_frequency() {
        let (r3, r4) = (225.0, 135.0);
        for f in [1.0, 20.0, 67.0, 90.1, 300.0, 5000.0] {
            let w = TAU * f;
            // Re[iω H(iω)] by complex arithmetic
            let (dr, di) = (r3 * r4 - w * w, w * (r3 + r4));
            let (hr, hi) = (
                r3 * r4 * dr / (dr * dr + di * di),
                -r3 * r4 * di / (dr * dr + di * di),
            );
            let re = -w * hi;
            let _ = hr;
            let k = dsa_added_stiffness(r3, r4, w);
            assert!(
                k > 0.0 && (k - re).abs() <= 1e-12 * re.abs(),
                "{f}: {k} vs {re}"
            );
        }
    }

    #[test]
    fn phases_from_the_kr_record() {
        let (t, _, kr) = run(67.0, 67.0);
        let ph = kr_phases(&t, &kr).unwrap();
        assert!((ph.ramp_start - 1.0).abs() < 2e-3 && (ph.async_start - 2.0).abs() < 2e-3);
        assert!(kr_phases(&t, &vec![1.0; t.len()]).is_err());
        assert!(kr_phases(&t, &vec![0.0; t.len()]).is_err());
    }

    #[test]
    fn matched_frequencies_transition_smoothly() {
        let s = summary(67.0, 67.0);
        assert!(
            (s.sync_f - 67.0).abs() < 0.5 && (s.async_f - 67.0).abs() < 0.5,
            "{s:?}"
        );
        assert!((s.sync_pp - 2.0).abs() < 0.01 && (s.async_pp - 2.0).abs() < 0.01);
        assert!(s.smooth() && !s.fluctuates(), "{s:?}");
        assert!(s.both_modes_oscillate(1.0));
    }

    #[test]
    fn mismatched_frequencies_beat_during_the_ramp() {
        // 20 Hz drive, 67 Hz own oscillation: the sum beats while both act
        let s = summary(20.0, 67.0);
        assert!(
            (s.sync_f - 20.0).abs() < 0.5 && (s.async_f - 67.0).abs() < 0.5,
            "{s:?}"
        );
        assert!(!s.smooth() && s.fluctuates(), "{s:?}");
        // the amplitude passes below its synchronous level (destructive interference)
        assert!(s.ramp_pp_min_ratio < 0.8, "{s:?}");
    }

    #[test]
    fn fluctuation_of_a_slow_trend_is_small() {
        let v: Vec<f64> = (0..200).map(|i| 1.0 + i as f64 / 200.0).collect();
        assert!(fluctuation(&v) < 0.01);
        let alt: Vec<f64> = (0..200)
            .map(|i| if i % 2 == 0 { 1.0 } else { 1.5 })
            .collect();
        assert!(fluctuation(&alt) > 0.3);
        assert!(fluctuation(&[1.0]).is_nan());
    }
}
