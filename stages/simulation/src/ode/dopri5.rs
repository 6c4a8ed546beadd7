//! The adaptive Dormand–Prince 5(4) driver, as MATLAB's `ode45` runs it: the
//! public entry points, input checks, `ode45`'s initial-step heuristic, and
//! its step-size control (a rejected step shrinks by the error, at most to a
//! tenth, then halves; an accepted one grows by at most 5). The step itself
//! is in [`super::dormand_prince`], the observation on a grid in
//! [`super::dense`].

use super::dense::DenseOutput;
use super::dormand_prince::Step;
use super::{Dopri5Options, OdeError, Stats, System, Tolerances};

/// Integrate `sys` from `t0` to `t1` (either direction) with Dormand–Prince 5(4),
/// calling `observer(t, y)` at `t0` and after every accepted step.
pub fn dopri5<S: System>(
    sys: &S,
    t0: f64,
    t1: f64,
    y0: &[f64],
    tol: Tolerances,
    observer: impl FnMut(f64, &[f64]),
) -> Result<Stats, OdeError> {
    integrate(
        sys,
        t0,
        t1,
        y0,
        &Dopri5Options::new(tol),
        Output::Steps,
        observer,
    )
}

/// As [`dopri5`] with full options.
pub fn dopri5_with<S: System>(
    sys: &S,
    t0: f64,
    t1: f64,
    y0: &[f64],
    opts: &Dopri5Options,
    observer: impl FnMut(f64, &[f64]),
) -> Result<Stats, OdeError> {
    integrate(sys, t0, t1, y0, opts, Output::Steps, observer)
}

/// Integrate from `t0` to the last time of `grid` and call `observer(t, y)` at
/// each time of `grid` (monotone in the direction of integration, every entry
/// on the far side of or at `t0`), using `ode45`'s dense output between steps
/// — the equivalent of `ode45(f, [t0 grid...], y0)`. The step sequence does not
/// depend on the grid (as in `ode45` with a long `tspan`, except that `ode45`
/// derives its first trial step from `tspan(2) - tspan(1)`; here the default
/// initial step uses `|t1 - t0|`, set [`Dopri5Options::initial_step`] to mimic).
pub fn dopri5_dense<S: System>(
    sys: &S,
    t0: f64,
    y0: &[f64],
    grid: &[f64],
    opts: &Dopri5Options,
    observer: impl FnMut(f64, &[f64]),
) -> Result<Stats, OdeError> {
    let Some(&t1) = grid.last() else {
        return Ok(Stats::default());
    };
    integrate(sys, t0, t1, y0, opts, Output::Grid(grid), observer)
}

/// Observe on the uniform grid `t0, t0 + dt, ..., t0 + n dt` (`n + 1` samples).
/// Times are computed as `t0 + i dt` (no accumulated rounding).
pub fn dopri5_uniform<S: System>(
    sys: &S,
    t0: f64,
    dt: f64,
    n: usize,
    y0: &[f64],
    opts: &Dopri5Options,
    observer: impl FnMut(f64, &[f64]),
) -> Result<Stats, OdeError> {
    let grid: Vec<f64> = (0..=n).map(|i| t0 + i as f64 * dt).collect();
    dopri5_dense(sys, t0, y0, &grid, opts, observer)
}

/// When to call the observer.
enum Output<'a> {
    /// At `t0` and at the end of every accepted step.
    Steps,
    /// At each time of a non-decreasing grid inside `[t0, t1]`, by dense output.
    Grid(&'a [f64]),
}

/// Spacing of f64 at |t| (MATLAB's eps(t)).
fn eps_at(t: f64) -> f64 {
    let a = t.abs();
    if a < f64::MIN_POSITIVE {
        return f64::MIN_POSITIVE;
    }
    let e = a.log2().floor();
    2f64.powf(e - 52.0)
}

/// Refuses a state of the wrong length, non-positive tolerances and a
/// non-finite span.
fn check_inputs(n: usize, y0: &[f64], tol: Tolerances, t0: f64, t1: f64) -> Result<(), OdeError> {
    if y0.len() != n {
        return Err(OdeError::InvalidInput(format!(
            "y0 has length {} but the system has dimension {n}",
            y0.len()
        )));
    }
    if !(tol.rel > 0.0 && tol.abs > 0.0) {
        return Err(OdeError::InvalidInput("tolerances must be positive".into()));
    }
    if !(t0.is_finite() && t1.is_finite()) {
        return Err(OdeError::InvalidInput("non-finite time span".into()));
    }
    Ok(())
}

/// `ode45`'s first trial step: at most `hmax`, and such that the first
/// step's change, scaled as the error is, is about `0.8 rtol^(1/5)`.
fn initial_step(
    k0: &[f64],
    y: &[f64],
    threshold: f64,
    rtol: f64,
    hmax: f64,
    span: f64,
    t: f64,
) -> f64 {
    let mut absh = hmax.min(span);
    let mut rh = 0.0f64;
    for i in 0..k0.len() {
        rh = rh.max((k0[i] / y[i].abs().max(threshold)).abs());
    }
    rh /= 0.8 * rtol.powf(POW);
    if absh * rh > 1.0 {
        absh = 1.0 / rh;
    }
    absh.max(16.0 * eps_at(t))
}

/// The step of size `absh` from `t` towards `t1` in direction `dir`, stretched
/// to end on `t1` when it comes within 10 % of it: (h, |h|, last step).
fn toward_end(absh: f64, dir: f64, t: f64, t1: f64) -> (f64, f64, bool) {
    if 1.1 * absh >= (t1 - t).abs() {
        let h = t1 - t;
        (h, h.abs(), true)
    } else {
        (dir * absh, absh, false)
    }
}

/// Exponent of the step-size update (1 / (order + 1)).
const POW: f64 = 1.0 / 5.0;

fn integrate<S: System>(
    sys: &S,
    t0: f64,
    t1: f64,
    y0: &[f64],
    opts: &Dopri5Options,
    output: Output<'_>,
    mut observer: impl FnMut(f64, &[f64]),
) -> Result<Stats, OdeError> {
    let n = sys.dim();
    let tol = opts.tol;
    check_inputs(n, y0, tol, t0, t1)?;
    let rtol = tol.rel.max(100.0 * f64::EPSILON);
    let threshold = tol.abs / rtol;
    let dir = if t1 >= t0 { 1.0 } else { -1.0 };
    let mut dense = match output {
        Output::Grid(g) => Some(DenseOutput::new(g, t0, dir, n)?),
        Output::Steps => None,
    };
    let mut stats = Stats::default();
    let mut y = y0.to_vec();
    let mut step = Step::new(n);

    if t0 == t1 {
        match dense.as_mut() {
            None => observer(t0, &y),
            Some(d) => d.emit(t0, 0.0, t0, &y, &y, &step.k, &mut observer, true),
        }
        return Ok(stats);
    }

    sys.rhs(t0, &y, &mut step.k[0]);
    stats.rhs_evals += 1;
    if step.k[0].iter().any(|v| !v.is_finite()) {
        return Err(OdeError::NonFinite { t: t0 });
    }
    if dense.is_none() {
        observer(t0, &y);
    }

    let span = (t1 - t0).abs();
    let hmax = opts.max_step.unwrap_or(0.1 * span).min(span).abs();
    let mut t = t0;
    let mut absh = match opts.initial_step {
        Some(h) => h.abs().min(hmax),
        None => initial_step(&step.k[0], &y, threshold, rtol, hmax, span, t),
    };

    let mut done = false;
    while !done {
        let hmin = 16.0 * eps_at(t);
        absh = absh.min(hmax).max(hmin);
        let mut h;
        (h, absh, done) = toward_end(absh, dir, t, t1);
        let mut nofailed = true;
        let (tnew, errn) = loop {
            if stats.accepted + stats.rejected >= opts.max_steps {
                return Err(OdeError::TooManySteps {
                    t,
                    max_steps: opts.max_steps,
                });
            }
            let tnew = if done { t1 } else { t + h };
            step.attempt(sys, t, h, tnew, &y);
            stats.rhs_evals += 6;
            let hp = tnew - t;
            let errn = hp.abs() * step.error_norm(&y, threshold);
            let finite = step.finite();
            if finite && errn <= rtol {
                break (tnew, errn);
            }
            stats.rejected += 1;
            if absh <= hmin {
                if !finite {
                    return Err(OdeError::NonFinite { t });
                }
                return Err(OdeError::StepSizeTooSmall { t });
            }
            if nofailed && finite {
                nofailed = false;
                absh = hmin.max(absh * 0.1f64.max(0.8 * (rtol / errn).powf(POW)));
            } else {
                absh = hmin.max(0.5 * absh);
            }
            (h, absh, done) = toward_end(absh, dir, t, t1);
        };
        stats.accepted += 1;
        let h = tnew - t;
        match dense.as_mut() {
            None => observer(tnew, &step.ynew),
            Some(d) => d.emit(t, h, tnew, &y, &step.ynew, &step.k, &mut observer, done),
        }
        if nofailed {
            let temp = 1.25 * (errn / rtol).powf(POW);
            if temp > 0.2 {
                absh /= temp;
            } else {
                absh *= 5.0;
            }
        }
        t = tnew;
        std::mem::swap(&mut y, &mut step.ynew);
        // FSAL: the last stage is the first stage of the next step.
        step.k.swap(0, 6);
    }
    Ok(stats)
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Decay;
    impl System for Decay {
        fn dim(&self) -> usize {
            1
        }
        fn rhs(&self, _t: f64, y: &[f64], d: &mut [f64]) {
            d[0] = -y[0];
        }
    }

    #[test]
    fn exponential_decay() {
        let mut last = (0.0, 0.0);
        let st = dopri5(
            &Decay,
            0.0,
            5.0,
            &[1.0],
            Tolerances::new(1e-12, 1e-10),
            |t, y| last = (t, y[0]),
        )
        .unwrap();
        assert_eq!(last.0, 5.0);
        assert!((last.1 - (-5.0f64).exp()).abs() < 1e-10);
        assert!(st.accepted > 0);
    }

    #[test]
    fn backward_integration() {
        let mut last = 0.0;
        dopri5(
            &Decay,
            1.0,
            0.0,
            &[1.0],
            Tolerances::new(1e-12, 1e-10),
            |_, y| last = y[0],
        )
        .unwrap();
        assert!((last - 1f64.exp()).abs() < 1e-9);
    }

    #[test]
    fn dense_grid_includes_endpoints() {
        let mut ts = vec![];
        let stats = dopri5_uniform(
            &Decay,
            0.0,
            0.1,
            30,
            &[1.0],
            &Dopri5Options::new(Tolerances::new(1e-10, 1e-10)),
            |t, y| {
                assert!((y[0] - (-t).exp()).abs() < 1e-8, "t = {t}");
                ts.push(t);
            },
        )
        .unwrap();
        assert_eq!(ts.len(), 31);
        assert_eq!(ts[0], 0.0);
        assert!((ts[30] - 3.0).abs() < 1e-15);
        assert!(stats.accepted > 0);
    }

    #[test]
    fn bad_input_rejected() {
        let r = dopri5(&Decay, 0.0, 1.0, &[1.0, 2.0], Tolerances::THESIS, |_, _| {});
        assert!(matches!(r, Err(OdeError::InvalidInput(_))));
    }
}
