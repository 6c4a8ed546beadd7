//! One Dormand–Prince 5(4) step as `ode45` takes it: the tableau, the six
//! new stages of a trial step, the 5th-order solution (FSAL: its derivative is
//! the next step's first stage) and the embedded error estimate with
//! `ode45`'s mixed absolute/relative infinity norm. Whether the step is
//! accepted, and the next step size, is the driver's ([`super::dopri5`]).

use super::System;

// Dormand–Prince 5(4) tableau (as in ode45.m).
pub(super) const C2: f64 = 1.0 / 5.0;
pub(super) const C3: f64 = 3.0 / 10.0;
pub(super) const C4: f64 = 4.0 / 5.0;
pub(super) const C5: f64 = 8.0 / 9.0;
pub(super) const A21: f64 = 1.0 / 5.0;
pub(super) const A31: f64 = 3.0 / 40.0;
pub(super) const A32: f64 = 9.0 / 40.0;
pub(super) const A41: f64 = 44.0 / 45.0;
pub(super) const A42: f64 = -56.0 / 15.0;
pub(super) const A43: f64 = 32.0 / 9.0;
pub(super) const A51: f64 = 19372.0 / 6561.0;
pub(super) const A52: f64 = -25360.0 / 2187.0;
pub(super) const A53: f64 = 64448.0 / 6561.0;
pub(super) const A54: f64 = -212.0 / 729.0;
pub(super) const A61: f64 = 9017.0 / 3168.0;
pub(super) const A62: f64 = -355.0 / 33.0;
pub(super) const A63: f64 = 46732.0 / 5247.0;
pub(super) const A64: f64 = 49.0 / 176.0;
pub(super) const A65: f64 = -5103.0 / 18656.0;
pub(super) const B1: f64 = 35.0 / 384.0;
pub(super) const B3: f64 = 500.0 / 1113.0;
pub(super) const B4: f64 = 125.0 / 192.0;
pub(super) const B5: f64 = -2187.0 / 6784.0;
pub(super) const B6: f64 = 11.0 / 84.0;
// Error weights E = b5 - b4 (ode45's E vector).
pub(super) const E1: f64 = 71.0 / 57600.0;
pub(super) const E3: f64 = -71.0 / 16695.0;
pub(super) const E4: f64 = 71.0 / 1920.0;
pub(super) const E5: f64 = -17253.0 / 339200.0;
pub(super) const E6: f64 = 22.0 / 525.0;
pub(super) const E7: f64 = -1.0 / 40.0;
/// Work arrays of a step: the stage derivatives `k[0..7]` (`k[0]` = f(t, y)
/// on entry, `k[6]` = f(t_new, y_new) after a step), the 5th-order solution
/// and the error estimate.
pub(super) struct Step {
    pub(super) k: Vec<Vec<f64>>,
    pub(super) ynew: Vec<f64>,
    pub(super) err: Vec<f64>,
    ytmp: Vec<f64>,
}

impl Step {
    pub(super) fn new(n: usize) -> Self {
        Self {
            k: (0..7).map(|_| vec![0.0; n]).collect(),
            ynew: vec![0.0; n],
            err: vec![0.0; n],
            ytmp: vec![0.0; n],
        }
    }

    /// A trial step of size `h` from `(t, y)` to `tnew` (`t + h`, or the end
    /// of the span on the last step): the stages at `t + c_i h`, the solution
    /// with the step actually taken, `tnew − t` (ode45 "purifies" h), and
    /// the error estimate. Six evaluations of the right-hand side.
    pub(super) fn attempt<S: System>(&mut self, sys: &S, t: f64, h: f64, tnew: f64, y: &[f64]) {
        let n = y.len();
        let (k, ytmp) = (&mut self.k, &mut self.ytmp);
        for i in 0..n {
            ytmp[i] = y[i] + h * (A21 * k[0][i]);
        }
        sys.rhs(t + C2 * h, ytmp, &mut k[1]);
        for i in 0..n {
            ytmp[i] = y[i] + h * (A31 * k[0][i] + A32 * k[1][i]);
        }
        sys.rhs(t + C3 * h, ytmp, &mut k[2]);
        for i in 0..n {
            ytmp[i] = y[i] + h * (A41 * k[0][i] + A42 * k[1][i] + A43 * k[2][i]);
        }
        sys.rhs(t + C4 * h, ytmp, &mut k[3]);
        for i in 0..n {
            ytmp[i] = y[i] + h * (A51 * k[0][i] + A52 * k[1][i] + A53 * k[2][i] + A54 * k[3][i]);
        }
        sys.rhs(t + C5 * h, ytmp, &mut k[4]);
        for i in 0..n {
            ytmp[i] = y[i]
                + h * (A61 * k[0][i]
                    + A62 * k[1][i]
                    + A63 * k[2][i]
                    + A64 * k[3][i]
                    + A65 * k[4][i]);
        }
        sys.rhs(t + h, ytmp, &mut k[5]);
        let hp = tnew - t;
        let ynew = &mut self.ynew;
        for i in 0..n {
            ynew[i] = y[i]
                + hp * (B1 * k[0][i] + B3 * k[2][i] + B4 * k[3][i] + B5 * k[4][i] + B6 * k[5][i]);
        }
        sys.rhs(tnew, ynew, &mut k[6]);
        for i in 0..n {
            self.err[i] = E1 * k[0][i]
                + E3 * k[2][i]
                + E4 * k[3][i]
                + E5 * k[4][i]
                + E6 * k[5][i]
                + E7 * k[6][i];
        }
    }

    /// `ode45`'s norm of the error estimate per unit step:
    /// max_i |err_i| / max(|y_i|, |ynew_i|, threshold), a NaN taken as the max.
    pub(super) fn error_norm(&self, y: &[f64], threshold: f64) -> f64 {
        let (err, ynew) = (&self.err, &self.ynew);
        let mut m = 0.0f64;
        for i in 0..err.len() {
            let sc = y[i].abs().max(ynew[i].abs()).max(threshold);
            let v = (err[i] / sc).abs();
            if v > m || v.is_nan() {
                m = v;
            }
        }
        m
    }

    /// Whether the new state and its derivative are finite.
    pub(super) fn finite(&self) -> bool {
        self.ynew
            .iter()
            .chain(self.k[6].iter())
            .all(|v| v.is_finite())
    }
}
