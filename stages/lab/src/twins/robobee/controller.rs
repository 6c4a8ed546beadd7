//! The RoboBee's real-time controller (10 kHz): it differentiates the
//! calibrated displacement (backward difference) and computes the actuator
//! force of the run's [`Law`]: the dSA of Eq 3.15 (Tustin biquad, its mu
//! ramped over the run) or the Ch4 combined forcing (FIR of the dSA kernel,
//! K_r schedule).
use std::f64::consts::TAU;

use super::Law;
use crate::twins::combined::{KernelFir, kr_at};

/// The controller's state between ticks.
pub(super) struct Controller {
    /// Tick period (s).
    dt_c: f64,
    prev_x: f64,
    bx: [f64; 2],
    by: [f64; 2],
    /// The kernel's FIR of the combined forcing.
    fir: Option<KernelFir>,
}

impl Controller {
    pub(super) fn new(law: &Law, dt_c: f64) -> Self {
        let fir = match law {
            Law::Combined { t0, r4_ratio, .. } => Some(KernelFir::new(*t0, *r4_ratio, dt_c)),
            _ => None,
        };
        Controller {
            dt_c,
            prev_x: 0.0,
            bx: [0.0f64; 2],
            by: [0.0f64; 2],
            fir,
        }
    }

    /// Tick `k` of a run of `duration` s on the calibrated displacement
    /// `xm` (m), with transmission ratio `tr`: the actuator force (N) and K_r.
    pub(super) fn tick(
        &mut self,
        law: &Law,
        duration: f64,
        tr: f64,
        k: usize,
        xm: f64,
    ) -> (f64, f64) {
        let dt_c = self.dt_c;
        let vel = if k == 0 {
            0.0
        } else {
            (xm - self.prev_x) * tr / dt_c
        }; // wing rad/s
        self.prev_x = xm;
        let tn = k as f64 * dt_c;
        match law {
            Law::Dsa {
                mu,
                mu_end,
                r3,
                kappa,
            } => {
                let (bx, by) = (self.bx, self.by);
                let m = mu + (mu_end - mu) * tn / duration;
                let (b0, a1, a0) = (-m * r3 * (1.0 - kappa), r3 * (1.0 + kappa), kappa * r3 * r3);
                let c = 2.0 / dt_c;
                let d0 = c * c + a1 * c + a0;
                let (n0, n1, n2) = (b0 / d0, 2.0 * b0 / d0, b0 / d0);
                let (m1, m2) = ((2.0 * a0 - 2.0 * c * c) / d0, (c * c - a1 * c + a0) / d0);
                let y = n0 * vel + n1 * bx[0] + n2 * bx[1] - m1 * by[0] - m2 * by[1];
                self.bx = [vel, bx[0]];
                self.by = [y, by[0]];
                // controller output (wing torque) -> actuator force: F = tau * T
                (y * tr, 0.0)
            }
            Law::Combined {
                async_gain,
                sync_force,
                f_s,
                kr,
                ..
            } => {
                let fir = self.fir.as_mut().map_or(0.0, |f| f.push(vel));
                let kk = kr_at(kr, tn).clamp(0.0, 1.0);
                (
                    kk * sync_force * (TAU * f_s * tn).sin() - (1.0 - kk) * async_gain * fir,
                    kk,
                )
            }
        }
    }
}
