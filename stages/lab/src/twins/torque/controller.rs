//! The real-time program of the roboflapper: it differentiates the
//! quantised encoder angle (backward difference) at its own rate and
//! computes the torque command of the run's [`Controller`]: the dSA
//! (Tustin biquad of Eq 3.15), a pure synchronous torque, or the Ch4
//! combined forcing (FIR of the dSA kernel, K_r schedule).
use std::f64::consts::TAU;

use super::Controller;
use crate::twins::combined::{KernelFir, kr_at};

/// The controller's state between ticks.
pub(super) struct RealTime {
    /// Tick period (s).
    dt_c: f64,
    prev_angle: f64,
    /// Tustin coefficients (b, a) of the dSA biquad.
    biquad: Option<([f64; 3], [f64; 2])>,
    bq_x: [f64; 2],
    bq_y: [f64; 2],
    /// The kernel's FIR of the combined forcing.
    fir: Option<KernelFir>,
}

impl RealTime {
    pub(super) fn new(controller: &Controller, dt_c: f64) -> Self {
        let biquad = match *controller {
            Controller::Dsa { mu, r3, kappa } => {
                // Tustin: G(s) = b0 / (s² + a1 s + a0)
                let (b0, a1, a0) = (
                    -mu * r3 * (1.0 - kappa),
                    r3 * (1.0 + kappa),
                    kappa * r3 * r3,
                );
                let c = 2.0 / dt_c;
                let d0 = c * c + a1 * c + a0;
                Some((
                    [b0 / d0, 2.0 * b0 / d0, b0 / d0],
                    [(2.0 * a0 - 2.0 * c * c) / d0, (c * c - a1 * c + a0) / d0],
                ))
            }
            _ => None,
        };
        let fir = match controller {
            Controller::Combined { t0, r4_ratio, .. } => Some(KernelFir::new(*t0, *r4_ratio, dt_c)),
            _ => None,
        };
        RealTime {
            dt_c,
            prev_angle: 0.0,
            biquad,
            bq_x: [0.0f64; 2],
            bq_y: [0.0f64; 2],
            fir,
        }
    }

    /// Tick `k` on the encoder angle `ang` (rad): the command and its
    /// synchronous and asynchronous parts (N m), and K_r.
    pub(super) fn tick(
        &mut self,
        controller: &Controller,
        k: usize,
        ang: f64,
    ) -> (f64, f64, f64, f64) {
        let dt_c = self.dt_c;
        let vel = if k == 0 {
            0.0
        } else {
            (ang - self.prev_angle) / dt_c
        };
        self.prev_angle = ang;
        let tn = k as f64 * dt_c; // controller's model time
        match controller {
            Controller::Dsa { .. } => {
                let (bq_x, bq_y) = (self.bq_x, self.bq_y);
                let (b, a) = self.biquad.unwrap_or(([0.0; 3], [0.0; 2]));
                let y =
                    b[0] * vel + b[1] * bq_x[0] + b[2] * bq_x[1] - a[0] * bq_y[0] - a[1] * bq_y[1];
                self.bq_x = [vel, bq_x[0]];
                self.bq_y = [y, bq_y[0]];
                (y, 0.0, y, 0.0)
            }
            Controller::Sync { torque, f_hz } => {
                let y = torque * (TAU * f_hz * tn).sin();
                (y, y, 0.0, 1.0)
            }
            Controller::Combined {
                async_gain,
                sync_torque,
                f_s,
                kr,
                sync_fixed,
                ..
            } => {
                let fir = self.fir.as_mut().map_or(0.0, |f| f.push(vel));
                let krv = kr_at(kr, tn).clamp(0.0, 1.0);
                let sy = (krv * sync_torque + sync_fixed) * (TAU * f_s * tn).sin();
                let asy = -(1.0 - krv) * async_gain * fir;
                (sy + asy, sy, asy, krv)
            }
        }
    }
}
