//! Iterative force tuning (§D.1.4): F_s such that K_r = 1 gives the target
//! peak-to-peak amplitude, and the asynchronous gain such that K_r = 0 gives
//! the same amplitude within 1 %.

use super::model::{HybridModel, SimOptions};
use super::run::{Keep, simulate};
use rayon::prelude::*;
use serde::Serialize;

/// Outcome of a tuning run.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct TuningResult {
    /// Tuned value (F_s in N, or the asynchronous gain).
    pub value: f64,
    /// Amplitude reached (deg, peak-to-peak).
    pub amplitude_pp_deg: f64,
    pub target_pp_deg: f64,
    pub iterations: usize,
    pub converged: bool,
    /// (value, amplitude) of every evaluation.
    pub history: Vec<(f64, f64)>,
}

fn amp(m: &HybridModel, opt: &SimOptions) -> f64 {
    let s = simulate(m, opt, &Keep::default()).summary;
    if s.ok && s.amplitude_pp_deg.is_finite() {
        s.amplitude_pp_deg
    } else {
        0.0
    }
}

/// Generic monotone tuning: geometric increments of `step` from `start`
/// until the target is bracketed, then bisection (in log) until within
/// `rel_tol` ("we slowly increment the value of μ until the steady-state
/// amplitude is within 1 % of the desired amplitude").
pub fn tune_monotone(
    eval: impl Fn(f64) -> f64,
    start: f64,
    step: f64,
    target: f64,
    rel_tol: f64,
    max_iter: usize,
) -> TuningResult {
    let mut hist = Vec::new();
    let mut x = start;
    let a = eval(x);
    hist.push((x, a));
    let within = |a: f64| ((a - target) / target).abs() <= rel_tol;
    let mut it = 1;
    if within(a) {
        return TuningResult {
            value: x,
            amplitude_pp_deg: a,
            target_pp_deg: target,
            iterations: it,
            converged: true,
            history: hist,
        };
    }
    let up = a < target;
    let (mut lo, mut hi);
    loop {
        let xn = if up { x * step } else { x / step };
        let an = eval(xn);
        hist.push((xn, an));
        it += 1;
        if within(an) {
            return TuningResult {
                value: xn,
                amplitude_pp_deg: an,
                target_pp_deg: target,
                iterations: it,
                converged: true,
                history: hist,
            };
        }
        if (an >= target) == up {
            if up {
                lo = x;
                hi = xn;
            } else {
                lo = xn;
                hi = x;
            }
            break;
        }
        x = xn;
        if it >= max_iter {
            return TuningResult {
                value: xn,
                amplitude_pp_deg: an,
                target_pp_deg: target,
                iterations: it,
                converged: false,
                history: hist,
            };
        }
    }
    let mut best = *hist.last().unwrap();
    while it < max_iter {
        let mid = (lo * hi).sqrt();
        let am = eval(mid);
        hist.push((mid, am));
        it += 1;
        if (am - target).abs() < (best.1 - target).abs() {
            best = (mid, am);
        }
        if within(am) {
            return TuningResult {
                value: mid,
                amplitude_pp_deg: am,
                target_pp_deg: target,
                iterations: it,
                converged: true,
                history: hist,
            };
        }
        if am < target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    TuningResult {
        value: best.0,
        amplitude_pp_deg: best.1,
        target_pp_deg: target,
        iterations: it,
        converged: false,
        history: hist,
    }
}

/// F_s for the target amplitude under purely synchronous forcing (K_r = 1).
/// The thesis reports 2720 mN for 117° (Table D.1).
pub fn tune_sync_force(base: &HybridModel, target_pp_deg: f64, opt: &SimOptions) -> TuningResult {
    let eval = |fs: f64| {
        let mut m = base.with_point(1.0, base.t0_over_tn());
        m.forcing.f_sync = fs;
        amp(&m, opt)
    };
    tune_monotone(
        eval,
        base.forcing.f_sync.max(1e-12),
        1.25,
        target_pp_deg,
        0.01,
        60,
    )
}

/// Where the K_r = 0 amplitude is measured during asynchronous tuning.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub enum AsyncTarget {
    /// At one t0/T_n.
    At(f64),
    /// The maximum over several t0/T_n (the public code matches the largest
    /// K_r = 0 response over its r3 range to the K_r = 1 response).
    MaxOver(Vec<f64>),
}

/// Asynchronous gain such that K_r = 0 reaches the target amplitude (1 %).
pub fn tune_async_gain(
    base: &HybridModel,
    at: &AsyncTarget,
    target_pp_deg: f64,
    opt: &SimOptions,
) -> TuningResult {
    let eval = |g: f64| {
        let pts: Vec<f64> = match at {
            AsyncTarget::At(x) => vec![*x],
            AsyncTarget::MaxOver(v) => v.clone(),
        };
        pts.par_iter()
            .map(|&t0| {
                let mut m = base.with_point(0.0, t0);
                m.forcing.async_gain = g;
                amp(&m, opt)
            })
            .reduce(|| 0.0, f64::max)
    };
    tune_monotone(
        eval,
        base.forcing.async_gain.max(1e-12),
        1.25,
        target_pp_deg,
        0.01,
        60,
    )
}
