//! Nonlinear least-squares fit of `y(t) = A sin(ωt + ψ) + c` (Eq 1.13–1.14,
//! §A.4.3, §2.3.3–2.3.4).
//!
//! Starting values: the frequency of the largest non-DC peak of the
//! zero-padded FFT of the de-meaned signal, refined by parabolic interpolation
//! of the peak's magnitude; amplitude, phase and offset from the linear
//! least-squares fit of `a sin ωt + b cos ωt + c` at that frequency. The fit
//! itself is Levenberg–Marquardt (`levenberg-marquardt` crate) in the
//! well-conditioned parametrisation `a sin ωτ + b cos ωτ + c` with `τ = t − t̄`,
//! converted back to amplitude/phase relative to `t = 0` of the given time
//! axis.
//!
//! Reported goodness of fit: `rmse = √(SSE/n)`, `rmse_dfe = √(SSE/(n − p))`
//! (MATLAB's `fit` convention), `nrmse = rmse / amplitude` (§2.3.4) and
//! `R² = 1 − SSE/SST`.

use nalgebra::DMatrix;
use realfft::RealFftPlanner;
use serde::{Deserialize, Serialize};

use crate::SignalError;
use crate::nls::{self, Model};

/// Saturation detector: a signal whose global maximum or minimum is held for
/// a long run of samples (flat top, e.g. a clipped sensor or a motor at its
/// limit) is rejected.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SaturationCheck {
    /// Longest allowed run at the extreme, as a fraction of one period of the
    /// estimated frequency. A clean sine quantised at 4096 counts/rev holds
    /// its extreme for a few percent of a period, so the default is 0.15.
    pub max_plateau_fraction: f64,
    /// Samples within this absolute distance of the extreme count as "at" it;
    /// `0` means `1e-9 × (max − min)`.
    pub tolerance: f64,
}

impl Default for SaturationCheck {
    fn default() -> Self {
        Self {
            max_plateau_fraction: 0.15,
            tolerance: 0.0,
        }
    }
}

/// Options of [`sine_fit`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SineFitOptions {
    /// Fit the offset `c` (otherwise `c = 0`). Default true.
    pub fit_offset: bool,
    /// Hold the frequency at this value (Hz) instead of fitting it. With a
    /// free phase the model is then linear in its parameters and the fit is
    /// the exact linear least-squares solution (no iterations, ~10× faster):
    /// e.g. fit the motor with free frequency and the wing at the motor's.
    pub fixed_frequency_hz: Option<f64>,
    /// Hold the phase at this value (rad), e.g. `Some(0.0)` for Eq 1.13's
    /// `φ0 sin(ωt)`. If the fitted amplitude comes out negative the result is
    /// reported with `|A|` and phase `ψ + π`.
    pub fixed_phase: Option<f64>,
    /// Reject the signal if the frequency estimate lies outside `[lo, hi]` Hz
    /// (e.g. above a low-pass cutoff).
    pub frequency_band_hz: Option<(f64, f64)>,
    /// Minimum record length in periods of the estimated frequency.
    pub min_periods: f64,
    /// Minimum number of samples.
    pub min_samples: usize,
    /// Saturation detection; `None` disables it.
    pub saturation: Option<SaturationCheck>,
    /// Maximum number of residual evaluations of the optimiser.
    pub max_evaluations: usize,
}

impl Default for SineFitOptions {
    fn default() -> Self {
        Self {
            fit_offset: true,
            fixed_frequency_hz: None,
            fixed_phase: None,
            frequency_band_hz: None,
            min_periods: 1.0,
            min_samples: 16,
            saturation: Some(SaturationCheck::default()),
            max_evaluations: 200,
        }
    }
}

/// Starting values of the fit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SineStart {
    pub frequency_hz: f64,
    pub amplitude: f64,
    pub phase: f64,
    pub offset: f64,
}

/// Result of [`sine_fit`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SineFit {
    /// Zero-to-peak amplitude `A ≥ 0` (units of `y`).
    pub amplitude: f64,
    /// Frequency (Hz).
    pub frequency_hz: f64,
    /// Angular frequency ω = 2πf (rad/s).
    pub omega: f64,
    /// Phase ψ (rad, in (−π, π]) relative to `t = 0` of the time axis.
    pub phase: f64,
    /// Offset `c`.
    pub offset: f64,
    /// √(SSE/n).
    pub rmse: f64,
    /// √(SSE/(n − p)) with p fitted parameters (MATLAB `fit` convention).
    pub rmse_dfe: f64,
    /// rmse / amplitude (unitless; §2.3.4).
    pub nrmse: f64,
    /// 1 − SSE/SST.
    pub r_squared: f64,
    /// Number of samples fitted.
    pub n: usize,
    /// Number of fitted parameters.
    pub n_params: usize,
    /// Residual evaluations used by the optimiser.
    pub evaluations: usize,
    /// Starting values.
    pub start: SineStart,
}

impl SineFit {
    /// Evaluate the fitted sine at `t`.
    pub fn eval(&self, t: f64) -> f64 {
        self.amplitude * (self.omega * t + self.phase).sin() + self.offset
    }
}

/// Wrap an angle to (−π, π].
pub fn wrap_phase(x: f64) -> f64 {
    use std::f64::consts::PI;
    let mut y = x.rem_euclid(2.0 * PI);
    if y > PI {
        y -= 2.0 * PI;
    }
    y
}

/// Phase of `wing` relative to `motor` (ψ of Eq 1.14 when the motor is fitted
/// with free phase), wrapped to (−π, π].
pub fn relative_phase(wing: &SineFit, motor: &SineFit) -> f64 {
    wrap_phase(wing.phase - motor.phase)
}

/// FFT-peak frequency estimate (Hz) of uniformly sampled `y` at rate `fs`,
/// zero-padded to the next power of two ≥ 2n, with parabolic interpolation of
/// the peak magnitude.
pub fn fft_peak_frequency(y: &[f64], fs: f64) -> Result<f64, SignalError> {
    let n = y.len();
    if n < 4 {
        return Err(SignalError::TooShort { needed: 4, got: n });
    }
    let mean = y.iter().sum::<f64>() / n as f64;
    let nfft = (2 * n).next_power_of_two();
    thread_local! {
        static PLANNER: std::cell::RefCell<RealFftPlanner<f64>> = std::cell::RefCell::new(RealFftPlanner::new());
    }
    let fft = PLANNER.with(|p| p.borrow_mut().plan_fft_forward(nfft));
    let mut input = fft.make_input_vec();
    for (dst, v) in input.iter_mut().zip(y) {
        *dst = v - mean;
    }
    let mut spec = fft.make_output_vec();
    fft.process(&mut input, &mut spec)
        .map_err(|e| SignalError::InvalidParameter(format!("fft: {e}")))?;
    // the peak by squared magnitude (no square roots), interpolated on magnitude
    let (k, peak) = spec
        .iter()
        .map(|c| c.norm_sqr())
        .enumerate()
        .skip(1)
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .ok_or(SignalError::NoOscillation)?;
    if !(peak > 0.0) {
        return Err(SignalError::NoOscillation);
    }
    let delta = if k + 1 < spec.len() {
        let (a, b, c) = (spec[k - 1].norm(), spec[k].norm(), spec[k + 1].norm());
        let den = a - 2.0 * b + c;
        if den != 0.0 { 0.5 * (a - c) / den } else { 0.0 }
    } else {
        0.0
    };
    Ok((k as f64 + delta) * fs / nfft as f64)
}

/// Linear least squares `a sin(ωτ) + b cos(ωτ) (+ c)` by the normal
/// equations (3 × 3, well conditioned over ≥ 1 period); returns `[a, b, c]`.
fn linear_sine(tau: &[f64], y: &[f64], omega: f64, offset: bool) -> Option<[f64; 3]> {
    let k = if offset { 3 } else { 2 };
    let mut ata = nalgebra::Matrix3::<f64>::zeros();
    let mut atb = nalgebra::Vector3::<f64>::zeros();
    for_each_sin_cos(tau, omega, 0.0, |i, s, c| {
        let (row, v) = ([s, c, 1.0], y[i]);
        for i in 0..k {
            atb[i] += row[i] * v;
            for j in 0..k {
                ata[(i, j)] += row[i] * row[j];
            }
        }
    });
    if !offset {
        ata[(2, 2)] = 1.0;
    }
    let sol = ata.cholesky()?.solve(&atb);
    Some([sol[0], sol[1], if offset { sol[2] } else { 0.0 }])
}

fn check_converged(out: &nls::NlsOutcome) -> Result<(), SignalError> {
    if out.converged() {
        Ok(())
    } else {
        Err(SignalError::NotConverged(format!("{:?}", out.termination)))
    }
}

/// Records longer than twice this are pre-fitted on a subsample of about
/// this many points.
const PRESOLVE_SAMPLES: usize = 2000;

/// Free-phase model in (a, b, [ω], [c]) with τ = t − t̄.
struct FreePhase<'a> {
    tau: &'a [f64],
    y: &'a [f64],
    omega: Option<f64>,
    offset: bool,
}

impl FreePhase<'_> {
    fn unpack(&self, p: &[f64]) -> (f64, f64, f64, f64) {
        let mut i = 2;
        let w = match self.omega {
            Some(w) => w,
            None => {
                i += 1;
                p[2]
            }
        };
        let c = if self.offset { p[i] } else { 0.0 };
        (p[0], p[1], w, c)
    }
}

impl Model for FreePhase<'_> {
    fn n_params(&self) -> usize {
        2 + usize::from(self.omega.is_none()) + usize::from(self.offset)
    }
    fn n_data(&self) -> usize {
        self.y.len()
    }
    fn residuals(&self, p: &[f64], out: &mut [f64]) {
        let (a, b, w, c) = self.unpack(p);
        for_each_sin_cos(self.tau, w, 0.0, |i, s, co| {
            out[i] = a * s + b * co + c - self.y[i];
        });
    }
    fn jacobian(&self, p: &[f64], jac: &mut DMatrix<f64>) {
        let (a, b, w, _) = self.unpack(p);
        for_each_sin_cos(self.tau, w, 0.0, |i, s, co| {
            let t = self.tau[i];
            jac[(i, 0)] = s;
            jac[(i, 1)] = co;
            let mut j = 2;
            if self.omega.is_none() {
                jac[(i, 2)] = t * (a * co - b * s);
                j += 1;
            }
            if self.offset {
                jac[(i, j)] = 1.0;
            }
        });
    }
}

/// Fixed-phase model `A sin(ωt + ψ0) (+ c)` in (A, [ω], [c]).
struct FixedPhase<'a> {
    t: &'a [f64],
    y: &'a [f64],
    psi: f64,
    omega: Option<f64>,
    offset: bool,
}

impl FixedPhase<'_> {
    fn unpack(&self, p: &[f64]) -> (f64, f64, f64) {
        let mut i = 1;
        let w = match self.omega {
            Some(w) => w,
            None => {
                i += 1;
                p[1]
            }
        };
        let c = if self.offset { p[i] } else { 0.0 };
        (p[0], w, c)
    }
}

impl Model for FixedPhase<'_> {
    fn n_params(&self) -> usize {
        1 + usize::from(self.omega.is_none()) + usize::from(self.offset)
    }
    fn n_data(&self) -> usize {
        self.y.len()
    }
    fn residuals(&self, p: &[f64], out: &mut [f64]) {
        let (a, w, c) = self.unpack(p);
        for_each_sin_cos(self.t, w, self.psi, |i, s, _| {
            out[i] = a * s + c - self.y[i];
        });
    }
    fn jacobian(&self, p: &[f64], jac: &mut DMatrix<f64>) {
        let (a, w, _) = self.unpack(p);
        for_each_sin_cos(self.t, w, self.psi, |i, s, co| {
            let t = self.t[i];
            jac[(i, 0)] = s;
            let mut j = 1;
            if self.omega.is_none() {
                jac[(i, 1)] = a * t * co;
                j += 1;
            }
            if self.offset {
                jac[(i, j)] = 1.0;
            }
        });
    }
}

/// Calls `f(i, sin(ωtᵢ + φ), cos(ωtᵢ + φ))` for every `tᵢ`. Evaluating the
/// sine is most of a fit's cost, so on a uniform axis the values come from
/// rotating by `ωΔt`, with an exact `sin_cos` every [`RESEED`] samples to
/// keep the error at rounding level; any other axis gets one `sin_cos` each.
fn for_each_sin_cos(t: &[f64], omega: f64, phase: f64, mut f: impl FnMut(usize, f64, f64)) {
    let exact = |i: usize| (omega * t[i] + phase).sin_cos();
    let Some(step) = uniform_step(t) else {
        for i in 0..t.len() {
            let (s, c) = exact(i);
            f(i, s, c);
        }
        return;
    };
    let (ds, dc) = (omega * step).sin_cos();
    for start in (0..t.len()).step_by(RESEED) {
        let (mut s, mut c) = exact(start);
        for i in start..(start + RESEED).min(t.len()) {
            f(i, s, c);
            (s, c) = (s * dc + c * ds, c * dc - s * ds);
        }
    }
}

/// Samples between exact evaluations in [`for_each_sin_cos`].
const RESEED: usize = 256;

/// The spacing of `t` if every sample lies within 1e-9 steps of a uniform grid.
fn uniform_step(t: &[f64]) -> Option<f64> {
    let n = t.len();
    if n < 3 {
        return None;
    }
    let step = (t[n - 1] - t[0]) / (n - 1) as f64;
    let tol = 1e-9 * step.abs();
    let uniform = step > 0.0
        && t.iter()
            .enumerate()
            .all(|(i, &v)| (v - (t[0] + i as f64 * step)).abs() <= tol);
    uniform.then_some(step)
}

fn longest_run_at(y: &[f64], target: f64, tol: f64) -> usize {
    let mut best = 0;
    let mut run = 0;
    for &v in y {
        if (v - target).abs() <= tol {
            run += 1;
            best = best.max(run);
        } else {
            run = 0;
        }
    }
    best
}

/// Fit `A sin(ωt + ψ) + c` to samples `y` at times `t` (approximately
/// uniformly spaced; resample first if not). See the module documentation.
pub fn sine_fit(t: &[f64], y: &[f64], opts: &SineFitOptions) -> Result<SineFit, SignalError> {
    let Record {
        n,
        span,
        fs,
        ymin,
        ymax,
    } = check_record(t, y, opts)?;
    let f0 = start_frequency(y, fs, opts)?;
    let periods = span * f0;
    if periods < opts.min_periods {
        return Err(SignalError::TooFewPeriods {
            periods,
            needed: opts.min_periods,
        });
    }
    if let Some(sat) = opts.saturation {
        check_saturation(y, &sat, (ymin, ymax), fs / f0)?;
    }
    let tm = 0.5 * (t[0] + t[n - 1]);
    let tau: Vec<f64> = t.iter().map(|v| v - tm).collect();
    let w0 = 2.0 * std::f64::consts::PI * f0;
    let [a0, b0, c0] =
        linear_sine(&tau, y, w0, opts.fit_offset).ok_or(SignalError::NoOscillation)?;
    let amp0 = a0.hypot(b0);
    // phase about t = 0: a sin ωτ + b cos ωτ = A sin(ωτ + φ), φ = atan2(b, a); ψ = φ − ω t̄
    let start = SineStart {
        frequency_hz: f0,
        amplitude: amp0,
        phase: wrap_phase(b0.atan2(a0) - w0 * tm),
        offset: c0,
    };
    let linear = Linear {
        a: a0,
        b: b0,
        c: c0,
        omega: w0,
        tm,
    };
    let fit_w = opts.fixed_frequency_hz.is_none();
    let Optimum {
        amp,
        w,
        psi,
        c,
        sse,
        evaluations,
        k,
    } = match opts.fixed_phase {
        // fixed frequency, free phase: the model is linear in (a, b, c) and the
        // linear least-squares start is already the exact optimum
        None if !fit_w => linear.optimum(&tau, y, opts.fit_offset),
        None => free_phase_optimum(&tau, y, &linear, opts)?,
        Some(psi0) => fixed_phase_optimum(t, y, psi0, &linear, opts)?,
    };
    if !(w > 0.0 && amp.is_finite()) {
        return Err(SignalError::NotConverged(format!(
            "degenerate optimum ω = {w}, A = {amp}"
        )));
    }
    let mean = y.iter().sum::<f64>() / n as f64;
    let sst: f64 = y.iter().map(|v| (v - mean).powi(2)).sum();
    let rmse = (sse / n as f64).sqrt();
    Ok(SineFit {
        amplitude: amp,
        frequency_hz: w / (2.0 * std::f64::consts::PI),
        omega: w,
        phase: wrap_phase(psi),
        offset: c,
        rmse,
        rmse_dfe: if n > k {
            (sse / (n - k) as f64).sqrt()
        } else {
            f64::NAN
        },
        nrmse: rmse / amp,
        r_squared: 1.0 - sse / sst,
        n,
        n_params: k,
        evaluations,
        start,
    })
}

/// What [`sine_fit`] needs of a record it accepts.
struct Record {
    n: usize,
    span: f64,
    /// Mean sample rate.
    fs: f64,
    ymin: f64,
    ymax: f64,
}

/// Refuses records of unequal length, too short, non-finite, with a time
/// axis that does not increase, or constant.
fn check_record(t: &[f64], y: &[f64], opts: &SineFitOptions) -> Result<Record, SignalError> {
    let n = y.len();
    if t.len() != n {
        return Err(SignalError::LengthMismatch {
            left: t.len(),
            right: n,
        });
    }
    if n < opts.min_samples.max(4) {
        return Err(SignalError::TooShort {
            needed: opts.min_samples.max(4),
            got: n,
        });
    }
    if t.iter().chain(y).any(|v| !v.is_finite()) {
        return Err(SignalError::NonFinite);
    }
    let span = t[n - 1] - t[0];
    if !(span > 0.0) {
        return Err(SignalError::InvalidParameter(
            "time axis must increase".into(),
        ));
    }
    let fs = (n - 1) as f64 / span;
    let (ymin, ymax) = y
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        });
    if !(ymax > ymin) {
        return Err(SignalError::NoOscillation);
    }
    Ok(Record {
        n,
        span,
        fs,
        ymin,
        ymax,
    })
}

/// The frequency the fit starts from (the fixed one, else the FFT peak),
/// refused outside the options' band.
fn start_frequency(y: &[f64], fs: f64, opts: &SineFitOptions) -> Result<f64, SignalError> {
    let f0 = match opts.fixed_frequency_hz {
        Some(f) if f.is_finite() && f > 0.0 => f,
        Some(f) => {
            return Err(SignalError::InvalidParameter(format!(
                "fixed frequency {f} must be > 0"
            )));
        }
        None => fft_peak_frequency(y, fs)?,
    };
    if let Some((lo, hi)) = opts.frequency_band_hz
        && !(f0 >= lo && f0 <= hi)
    {
        return Err(SignalError::OutOfBand {
            frequency_hz: f0,
            lo,
            hi,
        });
    }
    Ok(f0)
}

/// Refuses a record that sits at its extreme `(ymin, ymax)` for longer than
/// the allowed fraction of a period of `period_samples`.
fn check_saturation(
    y: &[f64],
    sat: &SaturationCheck,
    (ymin, ymax): (f64, f64),
    period_samples: f64,
) -> Result<(), SignalError> {
    let tol = if sat.tolerance > 0.0 {
        sat.tolerance
    } else {
        1e-9 * (ymax - ymin)
    };
    let run = longest_run_at(y, ymax, tol).max(longest_run_at(y, ymin, tol));
    if run as f64 > sat.max_plateau_fraction * period_samples {
        return Err(SignalError::Saturated {
            plateau_samples: run,
            period_samples,
        });
    }
    Ok(())
}

/// The linear least-squares fit at the start frequency,
/// `a sin ωτ + b cos ωτ + c` with τ = t − `tm`.
struct Linear {
    a: f64,
    b: f64,
    c: f64,
    omega: f64,
    tm: f64,
}

/// The optimum of one of the fits: amplitude, ω, phase ψ, offset, the sum of
/// squared residuals, the model's evaluations and its parameter count.
struct Optimum {
    amp: f64,
    w: f64,
    psi: f64,
    c: f64,
    sse: f64,
    evaluations: usize,
    k: usize,
}

impl Linear {
    /// The linear fit as the optimum at its own (fixed) frequency.
    fn optimum(&self, tau: &[f64], y: &[f64], offset: bool) -> Optimum {
        let Linear { a, b, c, omega, tm } = *self;
        let k = 2 + usize::from(offset);
        let mut sse = 0.0;
        for_each_sin_cos(tau, omega, 0.0, |i, s, co| {
            sse += (a * s + b * co + c - y[i]).powi(2)
        });
        Optimum {
            amp: a.hypot(b),
            w: omega,
            psi: b.atan2(a) - omega * tm,
            c,
            sse,
            evaluations: 0,
            k,
        }
    }
}

/// The nonlinear fit with a free phase (and free frequency unless fixed),
/// from the linear fit.
fn free_phase_optimum(
    tau: &[f64],
    y: &[f64],
    linear: &Linear,
    opts: &SineFitOptions,
) -> Result<Optimum, SignalError> {
    let n = y.len();
    let fit_w = opts.fixed_frequency_hz.is_none();
    let w0 = linear.omega;
    let model = FreePhase {
        tau,
        y,
        omega: (!fit_w).then_some(w0),
        offset: opts.fit_offset,
    };
    let mut p0 = vec![linear.a, linear.b];
    if fit_w {
        p0.push(w0);
    }
    if opts.fit_offset {
        p0.push(linear.c);
    }
    // Long records: converge first on every k-th sample, then solve the
    // full problem from there (same optimum, far fewer full-size
    // Jacobians and QR factorisations).
    if n > 2 * PRESOLVE_SAMPLES {
        let k = n.div_ceil(PRESOLVE_SAMPLES);
        let tau_s: Vec<f64> = tau.iter().step_by(k).copied().collect();
        let y_s: Vec<f64> = y.iter().step_by(k).copied().collect();
        let sub = FreePhase {
            tau: &tau_s,
            y: &y_s,
            ..model
        };
        let pre = nls::solve(&sub, &p0, opts.max_evaluations, false);
        if pre.converged() {
            p0 = pre.params;
        }
    }
    let out = nls::solve(&model, &p0, opts.max_evaluations, false);
    check_converged(&out)?;
    let (a, b, w, c) = model.unpack(&out.params);
    let psi = b.atan2(a) - w * linear.tm;
    Ok(Optimum {
        amp: a.hypot(b),
        w,
        psi,
        c,
        sse: out.sse,
        evaluations: out.evaluations,
        k: model.n_params(),
    })
}

/// The nonlinear fit at the fixed phase `psi0` (the amplitude may come out
/// negative: then it is the phase opposite), from the linear fit.
fn fixed_phase_optimum(
    t: &[f64],
    y: &[f64],
    psi0: f64,
    linear: &Linear,
    opts: &SineFitOptions,
) -> Result<Optimum, SignalError> {
    let fit_w = opts.fixed_frequency_hz.is_none();
    let Linear {
        a: a0,
        b: b0,
        c: c0,
        omega: w0,
        tm,
    } = *linear;
    let model = FixedPhase {
        t,
        y,
        psi: psi0,
        omega: (!fit_w).then_some(w0),
        offset: opts.fit_offset,
    };
    // project the linear start onto the fixed phase
    let amp0 = a0.hypot(b0);
    let a_start = amp0 * ((b0.atan2(a0) - w0 * tm) - psi0).cos();
    let mut p0 = vec![a_start];
    if fit_w {
        p0.push(w0);
    }
    if opts.fit_offset {
        p0.push(c0);
    }
    let out = nls::solve(&model, &p0, opts.max_evaluations, false);
    let (a, w, c) = model.unpack(&out.params);
    check_converged(&out)?;
    let (amp, psi) = if a < 0.0 {
        (-a, psi0 + std::f64::consts::PI)
    } else {
        (a, psi0)
    };
    Ok(Optimum {
        amp,
        w,
        psi,
        c,
        sse: out.sse,
        evaluations: out.evaluations,
        k: model.n_params(),
    })
}

/// [`sine_fit`] of uniformly sampled `y` (rate `fs`, first sample at `t0`).
pub fn sine_fit_uniform(
    y: &[f64],
    fs: f64,
    t0: f64,
    opts: &SineFitOptions,
) -> Result<SineFit, SignalError> {
    let t: Vec<f64> = (0..y.len()).map(|i| t0 + i as f64 / fs).collect();
    sine_fit(&t, y, opts)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The rotated sines agree with direct evaluation to rounding level over
    /// a long record, and a jittered axis falls back to direct evaluation.
    #[test]
    fn rotation_matches_direct_sin_cos() {
        let (w, phase) = (2.0 * std::f64::consts::PI * 3.7, 0.4);
        let uniform: Vec<f64> = (0..30_000).map(|i| -15.0 + i as f64 * 1e-3).collect();
        let mut jittered = uniform.clone();
        jittered[17] += 2e-4;
        assert!(uniform_step(&uniform).is_some());
        assert!(uniform_step(&jittered).is_none());
        for t in [&uniform, &jittered] {
            let mut worst: f64 = 0.0;
            let mut seen = 0;
            for_each_sin_cos(t, w, phase, |i, s, c| {
                let (se, ce) = (w * t[i] + phase).sin_cos();
                worst = worst.max((s - se).abs()).max((c - ce).abs());
                seen += 1;
            });
            assert_eq!(seen, t.len());
            assert!(worst < 1e-12, "worst error {worst:e}");
        }
    }
}
