//! `ode45`'s dense output (`ntrp45`): the solution on a requested time grid,
//! interpolated to 4th order inside each accepted step from its stages, so
//! the step sequence does not depend on the grid.

use super::OdeError;

// Dense output (ntrp45): y(t + s h) = y + h * sum_j K_j * (BI[j] . [s, s^2, s^3, s^4]).
pub(super) const BI: [[f64; 4]; 7] = [
    [1.0, -183.0 / 64.0, 37.0 / 12.0, -145.0 / 128.0],
    [0.0, 0.0, 0.0, 0.0],
    [0.0, 1500.0 / 371.0, -1000.0 / 159.0, 1000.0 / 371.0],
    [0.0, -125.0 / 32.0, 125.0 / 12.0, -375.0 / 64.0],
    [0.0, 9477.0 / 3392.0, -729.0 / 106.0, 25515.0 / 6784.0],
    [0.0, -11.0 / 7.0, 11.0 / 3.0, -55.0 / 28.0],
    [0.0, 3.0 / 2.0, -4.0, 5.0 / 2.0],
];

/// The grid still to observe and the interpolated state.
pub(super) struct DenseOutput<'a> {
    grid: &'a [f64],
    /// Index of the next grid time to observe.
    next: usize,
    /// +1 forwards, −1 backwards.
    dir: f64,
    yout: Vec<f64>,
}

impl<'a> DenseOutput<'a> {
    /// Refuses a grid that is not finite and monotone from `t0` in the
    /// direction of integration.
    pub(super) fn new(grid: &'a [f64], t0: f64, dir: f64, n: usize) -> Result<Self, OdeError> {
        let mut prev = t0;
        for &tg in grid {
            if !tg.is_finite() || dir * (tg - prev) < 0.0 {
                return Err(OdeError::InvalidInput(
                    "output grid must be finite and monotone from t0".into(),
                ));
            }
            prev = tg;
        }
        Ok(Self {
            grid,
            next: 0,
            dir,
            yout: vec![0.0; n],
        })
    }

    /// Observe the grid times inside the accepted step from `(t_left, y)` of
    /// size `h` to `(t_right, ynew)` with stages `k` (every remaining time on
    /// the `last` step; a step of size 0 observes `ynew`).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn emit(
        &mut self,
        t_left: f64,
        h: f64,
        t_right: f64,
        y: &[f64],
        ynew: &[f64],
        k: &[Vec<f64>],
        observer: &mut dyn FnMut(f64, &[f64]),
        last: bool,
    ) {
        while self.next < self.grid.len() {
            let tg = self.grid[self.next];
            if self.dir * (tg - t_right) > 0.0 && !last {
                break;
            }
            if tg == t_right || h == 0.0 {
                observer(tg, ynew);
            } else if tg == t_left {
                observer(tg, y);
            } else {
                let s = (tg - t_left) / h;
                let s2 = s * s;
                let s3 = s2 * s;
                let s4 = s3 * s;
                let yout = &mut self.yout;
                for i in 0..yout.len() {
                    let mut acc = 0.0;
                    for (j, bi) in BI.iter().enumerate() {
                        if j == 1 {
                            continue;
                        }
                        acc += k[j][i] * (bi[0] * s + bi[1] * s2 + bi[2] * s3 + bi[3] * s4);
                    }
                    yout[i] = y[i] + h * acc;
                }
                observer(tg, yout);
            }
            self.next += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::dormand_prince::{B1, B3, B4, B5, B6};
    use super::*;

    #[test]
    fn dense_coefficients_reduce_to_b_at_s1() {
        let b = [B1, 0.0, B3, B4, B5, B6, 0.0];
        for j in 0..7 {
            let s: f64 = BI[j].iter().sum();
            assert!((s - b[j]).abs() < 1e-14, "row {j}");
        }
    }
}
