//! Spring bench tests of Fig 1.3 (§1.3.1, App A.4.2) from raw tester logs.
//!
//! - Static load test: the twist is stepped and held; [`static_plateaus`]
//!   finds the holds in the measured angle (no protocol timing needed), and
//!   [`static_stiffness`] fits torque = k·θ + τ0 over the settled part of each
//!   hold (slope with 95 % CI).
//! - Cyclic test: [`cyclic_loop`] resamples angle and torque onto a uniform
//!   grid, low-passes both with the same zero-phase Butterworth filter (so the
//!   loop's phase is untouched), differentiates the angle, keeps the analysed
//!   cycles after the warm-up and fits `τ = kθ + cθ̇ + τ0` with
//!   [`crate::damping::fit_loop`]; [`crate::damping::compare_models`] then
//!   compares the viscous (`c`) and structural (`γ = cω/k`) readings across
//!   tests.
//!
//! The thesis gives no filter, hold or cycle details for these tests (Fig 1.3
//! gaps); the defaults here are our choices and are parameters of the stage.

use serde::{Deserialize, Serialize};
use springwing_signal::SignalError;
use springwing_signal::butterworth::{FilterKind, butter_sos};
use springwing_signal::filtfilt::sosfiltfilt;
use springwing_signal::fits::{Estimate, LinearFit, linear_fit, regress};
use springwing_signal::gradient::{EdgeOrder, gradient};
use springwing_signal::resample::resample_uniform;

use crate::damping::{LoopFit, fit_loop};
use crate::{MetricError, check_len};

/// How holds are recognised in a static load test.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PlateauOptions {
    /// Shortest hold (s) that counts as a load step.
    pub min_hold_s: f64,
    /// Largest angle excursion (rad) within one hold.
    pub tolerance_rad: f64,
    /// Fraction of each hold discarded at its start (servo settling and
    /// stress relaxation); the rest, less the hold's last tenth, is averaged.
    pub settle_fraction: f64,
}

impl Default for PlateauOptions {
    fn default() -> Self {
        Self {
            min_hold_s: 0.5,
            tolerance_rad: 0.25f64.to_radians(),
            settle_fraction: 0.5,
        }
    }
}

/// One held twist level: mean angle and torque over its settled part.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Plateau {
    pub angle: f64,
    pub torque: f64,
    pub start_s: f64,
    pub end_s: f64,
    /// Samples averaged.
    pub samples: usize,
}

/// Holds of a static load test: maximal runs of samples whose angle stays
/// within `tolerance_rad` of the run's first sample and that last at least
/// `min_hold_s`.
pub fn static_plateaus(
    t: &[f64],
    theta: &[f64],
    torque: &[f64],
    opts: &PlateauOptions,
) -> Result<Vec<Plateau>, MetricError> {
    check_len(t.len(), theta.len())?;
    check_len(t.len(), torque.len())?;
    if !(opts.tolerance_rad > 0.0)
        || !(opts.min_hold_s > 0.0)
        || !(0.0..1.0).contains(&opts.settle_fraction)
    {
        return Err(MetricError::Invalid(format!("plateau options {opts:?}")));
    }
    let mut out = Vec::new();
    let mut start = 0;
    let n = t.len();
    for i in 1..=n {
        let breaks = i == n || (theta[i] - theta[start]).abs() > opts.tolerance_rad;
        if breaks {
            let end = i; // exclusive
            if end > start + 1 && t[end - 1] - t[start] >= opts.min_hold_s {
                // The run may end with the first samples of the next ramp
                // (still within tolerance): drop its last tenth as well.
                let len = (end - start) as f64;
                let from = start + (len * opts.settle_fraction).floor() as usize;
                let to = (end - (len * 0.1).ceil() as usize).max(from + 1);
                let m = (to - from) as f64;
                out.push(Plateau {
                    angle: theta[from..to].iter().sum::<f64>() / m,
                    torque: torque[from..to].iter().sum::<f64>() / m,
                    start_s: t[start],
                    end_s: t[end - 1],
                    samples: to - from,
                });
            }
            start = i;
        }
    }
    Ok(out)
}

/// Static stiffness: straight line through the plateaus' (angle, torque).
pub fn static_stiffness(plateaus: &[Plateau]) -> Result<LinearFit, MetricError> {
    let x: Vec<f64> = plateaus.iter().map(|p| p.angle).collect();
    let y: Vec<f64> = plateaus.iter().map(|p| p.torque).collect();
    Ok(linear_fit(&x, &y)?)
}

/// Small-twist static stiffness from the holds, in their order: the least
/// squares `τ = k θ + k₃ θ³ + h s + τ0`, with `s = ±1` the direction from
/// which each hold was approached (from the previous hold, the first from
/// 0). A straight line through the holds reads two things as stiffness: a
/// cast silicone cylinder stiffens at large twist (`k₃`, +1.3 % on the slope
/// over ±60°), and a few seconds' hold leaves the slowest relaxation
/// unfinished, so each hold's torque still leans towards the side it came
/// from (`h`: hysteresis, which a staircase up on the positive side and
/// down on the negative side turns into slope). Returns `k` with its 95 %
/// interval; with fewer than 6 holds, the straight line's slope.
pub fn small_twist_stiffness(plateaus: &[Plateau]) -> Result<Estimate, MetricError> {
    if plateaus.len() < 6 {
        return Ok(static_stiffness(plateaus)?.slope);
    }
    let x: Vec<f64> = plateaus.iter().map(|p| p.angle).collect();
    let y: Vec<f64> = plateaus.iter().map(|p| p.torque).collect();
    let cube: Vec<f64> = x.iter().map(|v| v * v * v).collect();
    let mut prev = 0.0;
    let side: Vec<f64> = x
        .iter()
        .map(|&a| {
            let s = if a >= prev { 1.0 } else { -1.0 };
            prev = a;
            s
        })
        .collect();
    let ones = vec![1.0; x.len()];
    let (est, _) = regress(&[&x, &cube, &side, &ones], &y)?;
    Ok(est[0])
}

/// Filtering of a cyclic test.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CyclicOptions {
    /// Uniform rate to resample to (Hz).
    pub fs: f64,
    pub order: usize,
    /// Low-pass cutoff (Hz); must be at least twice the test frequency.
    pub cutoff_hz: f64,
}

impl Default for CyclicOptions {
    fn default() -> Self {
        Self {
            fs: 2000.0,
            order: 5,
            cutoff_hz: 40.0,
        }
    }
}

/// A fitted loop and the samples it was fitted to (for plotting).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CyclicLoop {
    pub fit: LoopFit,
    /// Filtered angle (rad), torque (N m) and the model's torque over the
    /// analysed cycles.
    pub theta: Vec<f64>,
    pub torque: Vec<f64>,
    pub model: Vec<f64>,
    /// Torque offset τ0 of the fit.
    pub offset: f64,
}

/// Fit one cyclic test at `f_hz`: the `cycles` whole cycles after
/// `warmup_cycles` (as many as the record holds, at least one).
pub fn cyclic_loop(
    t: &[f64],
    theta: &[f64],
    torque: &[f64],
    f_hz: f64,
    warmup_cycles: f64,
    cycles: f64,
    opts: &CyclicOptions,
) -> Result<CyclicLoop, MetricError> {
    check_len(t.len(), theta.len())?;
    check_len(t.len(), torque.len())?;
    if !(f_hz > 0.0) {
        return Err(MetricError::Invalid(format!("test frequency {f_hz} Hz")));
    }
    if !(opts.cutoff_hz >= 2.0 * f_hz) {
        return Err(SignalError::OutOfBand {
            frequency_hz: f_hz,
            lo: 0.0,
            hi: opts.cutoff_hz / 2.0,
        }
        .into());
    }
    let th = resample_uniform(t, theta, opts.fs)?;
    let tq = resample_uniform(t, torque, opts.fs)?;
    let sos = butter_sos(opts.order, opts.cutoff_hz, opts.fs, FilterKind::LowPass)?;
    let thf = sosfiltfilt(&sos, &th.values, None)?;
    let tqf = sosfiltfilt(&sos, &tq.values, None)?;
    let n = thf.len().min(tqf.len());
    let dth = gradient(&thf[..n], 1.0 / opts.fs, EdgeOrder::First)?;
    let per = opts.fs / f_hz;
    let a = ((warmup_cycles.max(0.0) / f_hz - th.t0) * opts.fs)
        .round()
        .max(0.0) as usize;
    let avail = n.saturating_sub(a) as f64 / per;
    let whole = cycles.min(avail).floor();
    if !(whole >= 1.0) {
        return Err(SignalError::TooFewPeriods {
            periods: avail,
            needed: 1.0,
        }
        .into());
    }
    let b = a + (whole * per).round() as usize;
    let b = b.min(n);
    let fit = fit_loop(&thf[a..b], &dth[a..b], &tqf[a..b], f_hz)?;
    let offset = (a..b)
        .map(|i| tqf[i] - fit.stiffness * thf[i] - fit.viscous * dth[i])
        .sum::<f64>()
        / (b - a) as f64;
    let model = (a..b)
        .map(|i| fit.stiffness * thf[i] + fit.viscous * dth[i] + offset)
        .collect();
    Ok(CyclicLoop {
        fit,
        theta: thf[a..b].to_vec(),
        torque: tqf[a..b].to_vec(),
        model,
        offset,
    })
}

/// Fit `k = a·R⁴` (Eq A.8, `k = μπR⁴/(2L)`) through the origin by least
/// squares; returns `a`.
pub fn r4_coefficient(radii: &[f64], stiffness: &[f64]) -> Result<f64, MetricError> {
    check_len(radii.len(), stiffness.len())?;
    if radii.is_empty() {
        return Err(MetricError::TooFewPoints { needed: 1, got: 0 });
    }
    let (num, den) = radii
        .iter()
        .zip(stiffness)
        .fold((0.0, 0.0), |(n, d), (r, k)| {
            (n + r.powi(4) * k, d + r.powi(8))
        });
    Ok(num / den)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::damping::compare_models;
    use std::f64::consts::TAU;

    /// A staircase of holds joined by ramps, torque = k θ + τ0 + small noise.
    fn staircase(k: f64, levels: &[f64]) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let (fs, hold, ramp) = (500.0, 1.0, 0.5);
        let (mut t, mut th) = (Vec::new(), Vec::new());
        let mut last = 0.0;
        let mut now = 0.0;
        for &l in levels {
            for i in 0..(ramp * fs) as usize {
                t.push(now);
                th.push(last + (l - last) * i as f64 / (ramp * fs));
                now += 1.0 / fs;
            }
            for _ in 0..(hold * fs) as usize {
                t.push(now);
                th.push(l);
                now += 1.0 / fs;
            }
            last = l;
        }
        let tq = th
            .iter()
            .enumerate()
            .map(|(i, x)| k * x + 0.002 + 1e-5 * ((i * 7919 % 13) as f64 - 6.0))
            .collect();
        (t, th, tq)
    }

    #[test]
    fn plateaus_and_stiffness_recover_the_staircase() {
        let levels: Vec<f64> = [20.0, 40.0, 0.0, -20.0, -40.0]
            .iter()
            .map(|d: &f64| d.to_radians())
            .collect();
        let (t, th, tq) = staircase(0.416, &levels);
        let p = static_plateaus(&t, &th, &tq, &PlateauOptions::default()).unwrap();
        assert_eq!(p.len(), levels.len(), "{p:?}");
        for (pl, l) in p.iter().zip(&levels) {
            assert!((pl.angle - l).abs() < 1e-12);
        }
        let fit = static_stiffness(&p).unwrap();
        assert!((fit.slope.value - 0.416).abs() < 1e-4, "{fit:?}");
        assert!((fit.intercept.value - 0.002).abs() < 1e-4);
        assert!(fit.slope.ci95[0] <= 0.416 && 0.416 <= fit.slope.ci95[1]);
    }

    /// Issue 13: the static stiffness of Fig 1.3 covered the spring's
    /// small-twist stiffness in 0 of 3 springs. Holds of a spring with
    /// cubic stiffening (k₃ = 0.05 k/3, the lab's) and a relaxation residue
    /// towards the side each hold came from (0.3 % of k per radian of the
    /// largest hold): the straight line's slope is 1.3 % high and its
    /// interval misses k; the small-twist fit recovers k inside its interval.
    #[test]
    fn small_twist_stiffness_separates_stiffening_and_relaxation() {
        let k = 0.416;
        let k3 = 0.05 * k / 3.0;
        let h = 0.003 * k;
        let degs = [10, 20, 30, 40, 50, 60, 0, -10, -20, -30, -40, -50, -60];
        let mut prev = 0.0;
        let p: Vec<Plateau> = degs
            .iter()
            .enumerate()
            .map(|(i, &d)| {
                let a = (d as f64).to_radians();
                let s = if a >= prev { 1.0 } else { -1.0 };
                prev = a;
                // a little noise so the fit has residuals
                let noise = 2e-5 * ((i * 7919 % 13) as f64 - 6.0) / 6.0;
                Plateau {
                    angle: a,
                    torque: k * a + k3 * a.powi(3) + h * s + 1e-3 + noise,
                    start_s: i as f64,
                    end_s: i as f64 + 1.0,
                    samples: 100,
                }
            })
            .collect();
        let line = static_stiffness(&p).unwrap();
        assert!(line.slope.value / k - 1.0 > 0.01, "{:?}", line.slope);
        assert!(line.slope.ci95[0] > k, "{:?}", line.slope);
        let e = small_twist_stiffness(&p).unwrap();
        assert!((e.value / k - 1.0).abs() < 1e-3, "{e:?}");
        assert!(e.ci95[0] <= k && k <= e.ci95[1], "{e:?}");
        // too few holds for four coefficients: the straight line
        let few = small_twist_stiffness(&p[..3]).unwrap();
        assert_eq!(few.value, static_stiffness(&p[..3]).unwrap().slope.value);
    }

    #[test]
    fn short_holds_are_not_plateaus() {
        let levels: Vec<f64> = [10.0, 20.0].iter().map(|d: &f64| d.to_radians()).collect();
        let (t, th, tq) = staircase(0.2, &levels);
        let opts = PlateauOptions {
            min_hold_s: 2.0,
            ..Default::default()
        };
        assert!(static_plateaus(&t, &th, &tq, &opts).unwrap().is_empty());
        assert!(static_stiffness(&[]).is_err());
    }

    /// τ = kθ + (γk/ω)θ̇ exactly (a structurally damped spring).
    fn structural_test(k: f64, gamma: f64, f: f64, amp: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let fs = 2000.0;
        let n = (6.0 / f * fs) as usize;
        let w = TAU * f;
        let t: Vec<f64> = (0..n).map(|i| i as f64 / fs).collect();
        let th = t.iter().map(|&t| amp * (w * t).sin()).collect();
        let tq = t
            .iter()
            .map(|&t| k * amp * (w * t).sin() + gamma * k / w * amp * w * (w * t).cos())
            .collect();
        (t, th, tq)
    }

    #[test]
    fn cyclic_fit_recovers_structural_damping_and_prefers_it() {
        let (k, gamma) = (0.416, 0.1);
        let mut fits = Vec::new();
        for f in [1.0, 2.0, 5.0, 10.0] {
            let (t, th, tq) = structural_test(k, gamma, f, 0.35);
            let l = cyclic_loop(&t, &th, &tq, f, 2.0, 3.0, &CyclicOptions::default()).unwrap();
            assert!((l.fit.stiffness - k).abs() / k < 1e-3, "f {f}: {:?}", l.fit);
            assert!(
                (l.fit.loss_factor - gamma).abs() < 2e-3,
                "f {f}: {:?}",
                l.fit
            );
            assert!(l.offset.abs() < 1e-4);
            assert_eq!(l.theta.len(), l.model.len());
            fits.push(l.fit);
        }
        let cmp = compare_models(fits).unwrap();
        assert_eq!(cmp.preferred, "structural");
        assert!(cmp.structural.cv_percent < 2.0, "{cmp:?}");
        // c = γk/ω falls as 1/f: its CV over 1, 2, 5, 10 Hz is large.
        assert!(cmp.viscous.cv_percent > 50.0, "{cmp:?}");
    }

    #[test]
    fn cyclic_rejects_a_frequency_above_the_band_and_a_short_record() {
        let (t, th, tq) = structural_test(0.4, 0.1, 25.0, 0.3);
        let err = cyclic_loop(&t, &th, &tq, 25.0, 2.0, 3.0, &CyclicOptions::default()).unwrap_err();
        assert!(
            matches!(err, MetricError::Signal(SignalError::OutOfBand { .. })),
            "{err}"
        );
        let (t, th, tq) = structural_test(0.4, 0.1, 2.0, 0.3);
        let err = cyclic_loop(&t, &th, &tq, 2.0, 5.9, 3.0, &CyclicOptions::default()).unwrap_err();
        assert!(
            matches!(err, MetricError::Signal(SignalError::TooFewPeriods { .. })),
            "{err}"
        );
    }

    #[test]
    fn r4_recovers_its_coefficient() {
        let r = [0.013, 0.016, 0.018];
        let k: Vec<f64> = r.iter().map(|r: &f64| 2.0e7 * r.powi(4)).collect();
        assert!((r4_coefficient(&r, &k).unwrap() - 2.0e7).abs() < 1e-3);
    }
}

/// A spring's dynamic stiffness as its cyclic tests measured it: storage
/// stiffness `k(f) = k_1 + b ln(f / 1 Hz)` and one loss factor γ (mean
/// over the tests). A constant loss factor forces the storage stiffness to
/// rise with the logarithm of frequency (Kramers–Kronig: `dk/d ln f ≈
/// 2γk/π`), so a silicone spring is stiffer at 3 Hz than in a static test;
/// a Ch1 resonance must be computed with `k(f)`, not the static slope.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SpringCurve {
    /// Storage stiffness at 1 Hz, N m/rad, with its 95 % interval.
    pub k_1hz: f64,
    pub k_1hz_ci95: [f64; 2],
    /// Rise per unit ln f, N m/rad.
    pub slope_per_ln_hz: f64,
    /// Mean structural loss factor γ of the tests.
    pub loss_factor: f64,
    /// Loss stiffness `k''(f) = γ(f) k(f) = k''_0 + b'' f` (N m/rad): a
    /// structural part that does not depend on frequency and a viscous part
    /// `c ω` (`b'' = 2π c`). Silicone has both (Fig 1.3 fits), so its loss
    /// factor rises with frequency; the mean γ of tests at 1–10 Hz
    /// overstates the loss at a 2 Hz resonance.
    pub loss_modulus_0: f64,
    pub loss_modulus_per_hz: f64,
}

impl SpringCurve {
    /// Fits the storage stiffness of the cyclic tests (at least three
    /// frequencies) against ln f.
    pub fn fit(fits: &[LoopFit]) -> Result<SpringCurve, MetricError> {
        let ok: Vec<&LoopFit> = fits
            .iter()
            .filter(|l| {
                l.stiffness.is_finite() && l.loss_factor.is_finite() && l.frequency_hz > 0.0
            })
            .collect();
        let x: Vec<f64> = ok.iter().map(|l| l.frequency_hz.ln()).collect();
        let y: Vec<f64> = ok.iter().map(|l| l.stiffness).collect();
        let lf = linear_fit(&x, &y)?;
        let f: Vec<f64> = ok.iter().map(|l| l.frequency_hz).collect();
        let kl: Vec<f64> = ok.iter().map(|l| l.loss_factor * l.stiffness).collect();
        let loss = linear_fit(&f, &kl)?;
        Ok(SpringCurve {
            k_1hz: lf.intercept.value,
            k_1hz_ci95: lf.intercept.ci95,
            slope_per_ln_hz: lf.slope.value,
            loss_factor: ok.iter().map(|l| l.loss_factor).sum::<f64>() / ok.len() as f64,
            loss_modulus_0: loss.intercept.value,
            loss_modulus_per_hz: loss.slope.value,
        })
    }

    /// Storage stiffness at `f_hz`.
    pub fn at(&self, f_hz: f64) -> f64 {
        self.k_1hz + self.slope_per_ln_hz * f_hz.ln()
    }

    /// Loss factor at `f_hz`: the loss stiffness over the storage stiffness.
    pub fn loss_factor_at(&self, f_hz: f64) -> f64 {
        (self.loss_modulus_0 + self.loss_modulus_per_hz * f_hz) / self.at(f_hz)
    }

    /// Natural frequency (Hz) with inertia `inertia`: the root of
    /// `I (2πf)² = k(f)`, by fixed-point iteration from the 1 Hz stiffness.
    pub fn natural_frequency_hz(&self, inertia: f64) -> f64 {
        let tau = std::f64::consts::TAU;
        let mut f = (self.k_1hz / inertia).sqrt() / tau;
        for _ in 0..200 {
            let next = (self.at(f).max(0.0) / inertia).sqrt() / tau;
            if (next - f).abs() < 1e-12 * f {
                return next;
            }
            f = next;
        }
        f
    }
}

#[cfg(test)]
mod curve_tests {
    use super::*;

    fn fit_at(f: f64, k: f64, g: f64) -> LoopFit {
        LoopFit {
            frequency_hz: f,
            stiffness: k,
            viscous: g * k / (std::f64::consts::TAU * f),
            loss_factor: g,
            r_squared: 1.0,
        }
    }

    /// Recovers an exact log-linear stiffness, and its natural frequency
    /// solves I ω² = k(f) (closed form: with k(f) = a + b ln f the root is
    /// checked by substitution); a constant stiffness gives √(k/I)/2π.
    #[test]
    fn log_linear_stiffness_and_natural_frequency() {
        let (a, b) = (0.48, 0.03);
        let fits: Vec<LoopFit> = [1.0, 2.0, 4.0, 8.0]
            .iter()
            .map(|&f: &f64| fit_at(f, a + b * f.ln(), 0.08))
            .collect();
        let c = SpringCurve::fit(&fits).unwrap();
        assert!((c.k_1hz - a).abs() < 1e-12 && (c.slope_per_ln_hz - b).abs() < 1e-12);
        assert!((c.loss_factor - 0.08).abs() < 1e-12);
        let i = 10.5e-4;
        let f = c.natural_frequency_hz(i);
        let w = std::f64::consts::TAU * f;
        assert!((i * w * w / c.at(f) - 1.0).abs() < 1e-10);
        assert!(f > (a / i).sqrt() / std::f64::consts::TAU);
        // a structural part and a viscous part (k'' = 0.04 + 2π·0.002 f):
        // the loss factor at 2 Hz is recovered, where the mean over 1–8 Hz
        // is 26 % too high
        let c_v = 0.002;
        let lossy: Vec<LoopFit> = [1.0, 2.0, 4.0, 8.0]
            .iter()
            .map(|&f: &f64| {
                let k = a + b * f.ln();
                fit_at(f, k, (0.04 + std::f64::consts::TAU * c_v * f) / k)
            })
            .collect();
        let c = SpringCurve::fit(&lossy).unwrap();
        let k2 = a + b * 2f64.ln();
        let g2 = (0.04 + std::f64::consts::TAU * c_v * 2.0) / k2;
        assert!((c.loss_factor_at(2.0) / g2 - 1.0).abs() < 1e-9, "{c:?}");
        assert!((c.loss_modulus_per_hz / (std::f64::consts::TAU * c_v) - 1.0).abs() < 1e-9);
        assert!(c.loss_factor / g2 > 1.2, "{} vs {g2}", c.loss_factor);
        let flat: Vec<LoopFit> = [1.0, 3.0, 9.0]
            .iter()
            .map(|&f| fit_at(f, 0.416, 0.1))
            .collect();
        let c = SpringCurve::fit(&flat).unwrap();
        let expect = (0.416f64 / i).sqrt() / std::f64::consts::TAU;
        assert!((c.natural_frequency_hz(i) / expect - 1.0).abs() < 1e-10);
        // too few frequencies: an error, not a guess
        assert!(SpringCurve::fit(&flat[..2]).is_err());
    }
}
