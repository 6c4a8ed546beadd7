//! Chapter 2 transients of the nonlinear series spring-wing: start from rest
//! and a step of the input amplitude (the protocol of Experiment 1, §2.3.3),
//! analysed as the thesis analyses the robot (§2.4.1): the final amplitude
//! of each portion from a sine fit of its last 5 periods, an exponential
//! approach fitted to the peaks of |θ|, t̂95 = −ln(0.05) f_r/λ in wing strokes,
//! and N = I/(Γθ_0) from the measured amplitude. This is the nonlinear
//! counterpart of the linear rise time of Eq 2.18 (t̂95 ≈ Q ≈ N with the secant
//! approximation, Eq 2.24–2.25; the experiment found t̂95 ≈ 0.486N, Eq 2.26).

use super::{GAMMA_DRAG, SeriesWing, SteadyOptions, steady_state};
use crate::ode::{Dopri5Options, OdeError, Tolerances, dopri5_uniform};
use crate::oscillator::fit_rise_time;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Tables 2.1 and 2.2 as printed, from the metrics crate (one copy of the
/// thesis's tables). Table 2.2 rows N = 6, 7 list K3 + ID at 1.45 Hz, which
/// Eq A.15 gives for K2 + ID (see the report); K1 = 0.164 in Table 2.1,
/// 0.163 in Ch1.
pub use springwing_metrics::ch2::{
    Labeled, Table22Row, table_2_1_inertias, table_2_1_springs, table_2_2,
};

/// Value of the Table 2.1 entry `label` (NaN if absent).
fn table_2_1_value(rows: &[Labeled], label: &str) -> f64 {
    rows.iter()
        .find(|r| r.label == label)
        .map_or(f64::NAN, |r| r.value)
}

/// Motor amplitude φ0 (rad) that gives steady wing amplitude `theta0` (rad)
/// for `wing` (its `motor_amplitude` is ignored): secant iteration on the
/// steady-state sine-fit amplitude (the calibration step E2.0; the thesis's
/// iteration rule is not stated). Relative tolerance `rtol` on θ_o.
pub fn calibrate_motor_amplitude(
    wing: &SeriesWing,
    theta0: f64,
    rtol: f64,
    opts: &SteadyOptions,
) -> Result<f64, OdeError> {
    let mut w = *wing;
    // First guess: linear gain at this frequency.
    let omega = 2.0 * PI * w.frequency;
    let lin = (w.stiffness / (w.stiffness - w.inertia * omega * omega))
        .abs()
        .min(5.0);
    w.motor_amplitude = theta0 / lin.max(0.2);
    let mut prev: Option<(f64, f64)> = None;
    for _ in 0..30 {
        let s = steady_state(&w, &[0.0, 0.0], opts)?;
        let err = s.amplitude / theta0;
        if (err - 1.0).abs() <= rtol {
            break;
        }
        let (la, lr) = (w.motor_amplitude.ln(), err.ln());
        let slope = match prev {
            Some((pa, pr)) if (la - pa).abs() > 1e-12 => ((lr - pr) / (la - pa)).clamp(0.2, 3.0),
            _ => 1.0,
        };
        prev = Some((la, lr));
        w.motor_amplitude = (la - lr / slope).exp();
    }
    Ok(w.motor_amplitude)
}

/// Protocol of a start-up + step run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct StartupSpec {
    /// Wing (motor_amplitude = the first portion's input amplitude).
    pub wing: SeriesWing,
    /// Flapping periods of the start-up portion (15 in §2.3.3).
    pub periods_start: usize,
    /// Input-amplitude factor of the step (1.5: "increased by 50%").
    pub step_factor: f64,
    /// Flapping periods after the step (15).
    pub periods_step: usize,
    /// Samples per period (the robot logged 1000 per period).
    pub samples_per_period: usize,
    /// Periods at the end of each portion used for its final amplitude (5).
    pub fit_periods: usize,
    pub tol: Tolerances,
}

impl Default for StartupSpec {
    fn default() -> Self {
        Self {
            wing: SeriesWing::default(),
            periods_start: 15,
            step_factor: 1.5,
            periods_step: 15,
            samples_per_period: 1000,
            fit_periods: 5,
            tol: Tolerances::new(1e-9, 1e-9),
        }
    }
}

/// Analysis of one portion.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PortionFit {
    /// Final amplitude θ_0 from the sine fit of the last `fit_periods` (rad).
    pub theta0: f64,
    /// Fitted exponential rate λ (1/s); NaN if the fit failed.
    pub lambda: f64,
    /// t̂95 = −ln(0.05) f/λ (wing strokes).
    pub t95_strokes: f64,
    /// N = I/(Γ θ_0).
    pub weis_fogh: f64,
    pub n_peaks: usize,
    /// Strokes until |θ| first reaches 0.95 θ_0 (direct, no fit; defined
    /// also when the rise is too fast for the exponential fit, e.g. N = 1).
    pub t95_direct_strokes: f64,
}

/// Result of [`startup`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StartupResult {
    pub spec: StartupSpec,
    pub start: PortionFit,
    pub step: PortionFit,
    pub t: Vec<f64>,
    pub wing_angle: Vec<f64>,
    pub motor_angle: Vec<f64>,
}

fn fit_portion(
    wing: &SeriesWing,
    t: &[f64],
    th: &[f64],
    spp: usize,
    fit_periods: usize,
) -> PortionFit {
    let n = th.len();
    let m = (fit_periods * spp).min(n);
    let w = 2.0 * PI * wing.frequency;
    let (mut sa, mut ca, mut mean) = (0.0, 0.0, 0.0);
    for i in n - m..n {
        mean += th[i];
    }
    mean /= m as f64;
    for i in n - m..n {
        let (s, c) = (w * t[i]).sin_cos();
        sa += (th[i] - mean) * s;
        ca += (th[i] - mean) * c;
    }
    let theta0 = (2.0 * sa / m as f64).hypot(2.0 * ca / m as f64);
    let fit = fit_rise_time(t, th, theta0, 0.95, 2e-3);
    let (lambda, n_peaks) = fit.map(|f| (f.lambda, f.n_peaks)).unwrap_or((f64::NAN, 0));
    let t95_direct = t
        .iter()
        .zip(th)
        .find(|(_, x)| x.abs() >= 0.95 * theta0)
        .map(|(tt, _)| (tt - t[0]) * wing.frequency)
        .unwrap_or(f64::NAN);
    PortionFit {
        theta0,
        lambda,
        t95_strokes: springwing_metrics::ch2::t95_strokes(lambda, wing.frequency),
        weis_fogh: super::weis_fogh_number(wing.inertia, wing.drag, theta0),
        n_peaks,
        t95_direct_strokes: t95_direct,
    }
}

/// Run the start-up and step portions from rest and fit both.
pub fn startup(spec: &StartupSpec) -> Result<StartupResult, OdeError> {
    let spp = spec.samples_per_period.max(16);
    let period = 1.0 / spec.wing.frequency;
    let dt = period / spp as f64;
    let opts = Dopri5Options::new(spec.tol);
    let mut out = StartupResult {
        spec: *spec,
        start: PortionFit {
            theta0: f64::NAN,
            lambda: f64::NAN,
            t95_strokes: f64::NAN,
            weis_fogh: f64::NAN,
            n_peaks: 0,
            t95_direct_strokes: f64::NAN,
        },
        step: PortionFit {
            theta0: f64::NAN,
            lambda: f64::NAN,
            t95_strokes: f64::NAN,
            weis_fogh: f64::NAN,
            n_peaks: 0,
            t95_direct_strokes: f64::NAN,
        },
        t: vec![],
        wing_angle: vec![],
        motor_angle: vec![],
    };
    let n1 = spec.periods_start * spp;
    let mut y_end = [0.0, 0.0];
    dopri5_uniform(&spec.wing, 0.0, dt, n1, &[0.0, 0.0], &opts, |t, y| {
        out.t.push(t);
        out.wing_angle.push(y[0]);
        out.motor_angle.push(spec.wing.motor(t).0);
        y_end = [y[0], y[1]];
    })?;
    let mut w2 = spec.wing;
    w2.motor_amplitude *= spec.step_factor;
    let t1 = n1 as f64 * dt;
    let n2 = spec.periods_step * spp;
    let mut first = true;
    dopri5_uniform(&w2, t1, dt, n2, &y_end, &opts, |t, y| {
        if first {
            first = false;
            return;
        }
        out.t.push(t);
        out.wing_angle.push(y[0]);
        out.motor_angle.push(w2.motor(t).0);
    })?;
    let fp = spec.fit_periods.max(1);
    out.start = fit_portion(&spec.wing, &out.t[..=n1], &out.wing_angle[..=n1], spp, fp);
    out.step = fit_portion(&w2, &out.t[n1..], &out.wing_angle[n1..], spp, fp);
    Ok(out)
}

/// Start-up spec for a Table 2.2 row: wing from Table 2.1 with Γ = 1.07e-3,
/// loss factor `gamma`, motor amplitude calibrated for the row's wing
/// amplitude at its frequency.
pub fn table_2_2_spec(r: &Table22Row, gamma: f64) -> Result<StartupSpec, OdeError> {
    let mut wing = SeriesWing {
        inertia: table_2_1_value(&table_2_1_inertias(), r.inertia),
        stiffness: table_2_1_value(&table_2_1_springs(), r.spring),
        drag: GAMMA_DRAG,
        loss_factor: gamma,
        motor_amplitude: 0.0,
        frequency: r.frequency_hz,
    };
    let mut so = SteadyOptions::for_duration(r.frequency_hz, 40.0, 5.0);
    so.ode = Dopri5Options::new(Tolerances::new(1e-8, 1e-8));
    wing.motor_amplitude =
        calibrate_motor_amplitude(&wing, r.amplitude_deg.to_radians(), 1e-4, &so)?;
    Ok(StartupSpec {
        wing,
        ..StartupSpec::default()
    })
}
