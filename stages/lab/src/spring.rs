//! Silicone torsion spring: a generalized Maxwell (Prony) element whose
//! branches are log-spaced over 1 ms – 1 s so that the loss factor is nearly
//! frequency independent (structural hysteresis) over 0.3–30 Hz, plus a cubic
//! large-twist stiffening and a small viscous part.

/// Number of Maxwell branches.
pub const NB: usize = 7;

/// Relaxation times of the branches (s): 10^(-3 + i/2).
pub fn taus() -> [f64; NB] {
    let mut t = [0.0; NB];
    for (i, ti) in t.iter_mut().enumerate() {
        *ti = 10f64.powf(-3.0 + 0.5 * i as f64);
    }
    t
}

/// Sum over half-decade-spaced branches of x/(1+x²) ≈ (π/2)/(0.5 ln 10).
const LOSS_SUM: f64 = std::f64::consts::FRAC_PI_2 / (0.5 * std::f64::consts::LN_10);

#[derive(Debug, Clone)]
pub struct SpringModel {
    /// Static (fully relaxed) stiffness, N m/rad.
    pub k_inf: f64,
    /// Cubic stiffening coefficient, N m/rad³.
    pub k3: f64,
    /// Viscous coefficient, N m s/rad.
    pub c_visc: f64,
    /// Stiffness of each Maxwell branch, N m/rad.
    pub w: f64,
    pub tau: [f64; NB],
}

impl SpringModel {
    /// `k_static`: static stiffness; `gamma`: structural loss factor;
    /// `stiffening`: relative stiffness increase at 1 rad twist;
    /// `c_visc`: viscous part.
    pub fn new(k_static: f64, gamma: f64, stiffening: f64, c_visc: f64) -> Self {
        SpringModel {
            k_inf: k_static,
            k3: stiffening * k_static / 3.0,
            c_visc,
            w: gamma * k_static / LOSS_SUM,
            tau: taus(),
        }
    }

    /// Torque transmitted for twist `d`, twist rate `dd` and branch states.
    #[inline]
    pub fn torque(&self, d: f64, dd: f64, br: &[f64]) -> f64 {
        let mut t = self.k_inf * d + self.k3 * d * d * d + self.c_visc * dd;
        for b in br.iter().take(NB) {
            t += self.w * (d - b);
        }
        t
    }

    /// Rates of the branch states (each relaxes towards the twist).
    #[inline]
    pub fn rates(&self, d: f64, br: &[f64], out: &mut [f64]) {
        for i in 0..NB {
            out[i] = (d - br[i]) / self.tau[i];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn loss_factor_nearly_constant() {
        let s = SpringModel::new(0.4, 0.1, 0.0, 0.0);
        for f in [0.5, 1.0, 2.0, 5.0, 10.0] {
            let w = std::f64::consts::TAU * f;
            let (mut re, mut im) = (s.k_inf, 0.0);
            for t in s.tau {
                let x = w * t;
                re += s.w * x * x / (1.0 + x * x);
                im += s.w * x / (1.0 + x * x);
            }
            let eta = im / re;
            assert!(eta > 0.06 && eta < 0.11, "f {f}: {eta}");
        }
    }
}
