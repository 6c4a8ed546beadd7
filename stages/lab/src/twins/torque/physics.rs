//! The roboflapper's mechanics: the shaft's equations of motion (spring,
//! LuGre bearing friction, cogging, drag with wake lag and Reynolds and
//! amplitude dependence, the motor's current loop) and the Hunt–Crossley
//! contact with the obstacle block.
use std::f64::consts::FRAC_PI_2;

use super::{N, Obstacle};
use crate::friction::bristle_rate;
use crate::protocol::{Protocol, ProtocolError};
use crate::spring::SpringModel;
use crate::twins::water::Water;

/// The rig's physical constants for one trial (with the trial's
/// day-to-day variation of viscosity, stiffness and friction).
pub(super) struct Physics {
    spring: SpringModel,
    gamma: f64,
    span: f64,
    chord: f64,
    tau_i: f64,
    t_max: f64,
    cog_a: f64,
    cog_n: f64,
    t_c: f64,
    t_s: f64,
    v_s: f64,
    sigma0: f64,
    b_v: f64,
    k_c: f64,
    c_c: f64,
    water: Water,
    /// Radius (m) at which the stroke amplitude enters the
    /// Keulegan–Carpenter number (0.6 of the span).
    r2: f64,
}

impl Physics {
    /// The protocol's `[twin]` constants; `stiffness` already varied, `m_nu`
    /// and `m_f` the trial's viscosity and friction factors.
    pub(super) fn new(
        p: &Protocol,
        stiffness: f64,
        m_nu: f64,
        m_f: f64,
    ) -> Result<Self, ProtocolError> {
        let g = |k: &str| p.param(k);
        let spring = SpringModel::new(
            stiffness,
            g("spring_loss_factor")?,
            g("spring_stiffening")?,
            g("spring_viscous")?,
        );
        let t_c = g("coulomb_torque")? * m_f;
        let span = g("wing_span")?;
        Ok(Physics {
            spring,
            gamma: g("drag_coefficient_gamma")?,
            span,
            chord: g("wing_chord")?,
            tau_i: g("current_loop_lag")?,
            t_max: g("torque_limit")?,
            cog_a: g("cogging_torque")?,
            cog_n: g("cogging_periods")?,
            t_c,
            t_s: t_c * g("stiction_ratio")?,
            v_s: g("stribeck_velocity")?,
            sigma0: t_c / g("presliding_angle")?,
            b_v: g("bearing_viscous")?,
            water: Water::new(p, m_nu)?,
            k_c: g("contact_stiffness")?,
            c_c: g("contact_damping")?,
            r2: 0.6 * span,
        })
    }

    /// The drag coefficient over the next step: Γ scaled by the Reynolds
    /// number of the current velocity and the Keulegan–Carpenter number of
    /// the filtered amplitude (held over the step).
    pub(super) fn drag_coefficient(&self, x: &[f64; N]) -> f64 {
        let re = (x[1].abs() * self.span * self.chord / self.water.nu).max(50.0);
        let m_re = (self.water.re_ref / re)
            .powf(self.water.re_exp)
            .clamp(0.85, 1.5);
        let kc = (2.0 * x[4] * self.r2 / self.chord).max(0.3);
        self.gamma * m_re * (1.0 + self.water.kc_c / kc)
            / (1.0 + self.water.kc_c / self.water.kc_ref)
    }

    /// The state's rates: angle, velocity, LuGre bristle, wake, filtered
    /// amplitude, motor torque, then the spring's internal states.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn rates(
        &self,
        s: &[f64; N],
        d: &mut [f64; N],
        inertia: f64,
        gam: f64,
        pulse: f64,
        cmd_applied: f64,
        obstacle: Option<(f64, f64)>,
    ) {
        let (th, thd, z, wf, a, tm) = (s[0], s[1], s[2], s[3], s[4], s[5]);
        let tsp = self.spring.torque(th, thd, &s[6..]);
        self.spring.rates(th, &s[6..], &mut d[6..]);
        let gf = self.t_c + (self.t_s - self.t_c) * (-(thd / self.v_s).powi(2)).exp();
        let zd = bristle_rate(thd, z, gf, self.sigma0);
        let tf = self.sigma0 * z + 0.5 * 2.0 * (self.sigma0 * inertia).sqrt() * zd + self.b_v * thd;
        let ta = gam
            * ((1.0 - self.water.alpha_w) * thd.abs() * thd + self.water.alpha_w * wf.abs() * wf);
        let cog = self.cog_a * (self.cog_n * th).sin();
        let contact = match obstacle {
            Some((ob, side)) if side * (th - ob) > 0.0 => {
                // side = +1: the post is below the block and pushes into it going up
                let dpen = side * (th - ob);
                let p15 = dpen * dpen.sqrt();
                -side * (self.k_c * p15 + self.c_c * p15 * side * thd).max(0.0)
            }
            _ => 0.0,
        };
        d[0] = thd;
        d[1] = (tm + pulse - tsp - tf - ta - cog + contact) / inertia;
        d[2] = zd;
        d[3] = (thd - wf) / self.water.tau_w;
        d[4] = (FRAC_PI_2 * th.abs() - a) / self.water.tau_a;
        d[5] = (cmd_applied.clamp(-self.t_max, self.t_max) - tm) / self.tau_i;
    }
}

/// The obstacle block as the post meets it: which side of the block the
/// post is held on while it is in, and the intervals of contact.
#[derive(Default)]
pub(super) struct Block {
    side: Option<f64>,
    touching: bool,
}

impl Block {
    /// The block's angle and the post's side at time `t` and post angle
    /// `angle` (`None` while the block is out), recording the start and end
    /// of each contact in `contacts`.
    pub(super) fn at(
        &mut self,
        obstacle: Option<&Obstacle>,
        t: f64,
        angle: f64,
        contacts: &mut Vec<(f64, f64)>,
    ) -> Option<(f64, f64)> {
        let block = match obstacle {
            Some(o) if t >= o.insert_s && t < o.remove_s => {
                let ob = o.angle_deg.to_radians();
                let past = ob.signum() * (angle - ob) > 0.0;
                if self.side.is_none() && (!o.behind_post || past) {
                    // the post stays on the side of the block it is on now
                    self.side = Some(if angle >= ob { -1.0 } else { 1.0 });
                }
                self.side.map(|side| (ob, side))
            }
            _ => {
                self.side = None;
                None
            }
        };
        let touch = block.is_some_and(|(ob, side)| side * (angle - ob) > 0.0);
        if touch && !self.touching {
            contacts.push((t, t));
        }
        if self.touching && !touch {
            if let Some(c) = contacts.last_mut() {
                c.1 = t;
            }
        }
        self.touching = touch;
        block
    }

    /// Closes a contact still open at the end of the run (time `t`).
    pub(super) fn finish(&self, t: f64, contacts: &mut [(f64, f64)]) {
        if self.touching
            && let Some(c) = contacts.last_mut()
        {
            c.1 = t;
        }
    }
}
