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

    /// Complex stiffness of the linear part at angular frequency `omega`
    /// (rad/s): (storage, loss) in N m/rad, so that a twist `d0 sin(ωt)`
    /// in steady state gives the torque `d0 (storage sin ωt + loss cos ωt)`.
    /// Each Maxwell branch adds `w x²/(1+x²)` and `w x/(1+x²)`, `x = ωτ`.
    pub fn complex_stiffness(&self, omega: f64) -> (f64, f64) {
        let (mut re, mut im) = (self.k_inf, self.c_visc * omega);
        for t in self.tau {
            let x = omega * t;
            re += self.w * x * x / (1.0 + x * x);
            im += self.w * x / (1.0 + x * x);
        }
        (re, im)
    }

    /// Storage stiffness and loss factor of a steady sinusoidal twist of
    /// amplitude `d0` (rad) at `omega`, the cubic stiffening linearised by
    /// harmonic balance (`k3 x³` → `(3/4) k3 d0²` per unit twist).
    pub fn dynamic(&self, omega: f64, d0: f64) -> (f64, f64) {
        let (re, im) = self.complex_stiffness(omega);
        let re = re + 0.75 * self.k3 * d0 * d0;
        (re, im / re)
    }

    /// Undamped natural frequency (Hz) of this spring with inertia `inertia`
    /// on its free end, small twists: the root of `I ω² = storage(ω)` (the
    /// storage stiffness rises with frequency, so it is found by iteration).
    pub fn natural_frequency_hz(&self, inertia: f64) -> f64 {
        let mut w = (self.k_inf / inertia).sqrt();
        for _ in 0..100 {
            let next = (self.complex_stiffness(w).0 / inertia).sqrt();
            if (next - w).abs() < 1e-13 * w {
                return next / std::f64::consts::TAU;
            }
            w = next;
        }
        w / std::f64::consts::TAU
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

    /// The closed-form storage and loss agree with a brute-force steady
    /// sinusoidal run of the branch equations (Fourier projection of the
    /// torque over whole cycles after the branches have settled).
    #[test]
    fn complex_stiffness_matches_steady_run() {
        let s = SpringModel::new(0.416, 0.1, 0.0, 5e-4);
        for f in [0.7, 2.0, 6.0] {
            let w = std::f64::consts::TAU * f;
            let h = 1e-5;
            let mut br = [0.0; NB];
            let (mut ss, mut sc, mut n) = (0.0, 0.0, 0usize);
            let settle = 8.0; // s: > 5 x the slowest branch (1 s)
            let end = settle + 4.0 / f;
            let mut t = 0.0;
            while t < end {
                let tw = (w * t).sin();
                let twd = w * (w * t).cos();
                if t >= settle {
                    let tq = s.torque(tw, twd, &br);
                    ss += tq * (w * t).sin();
                    sc += tq * (w * t).cos();
                    n += 1;
                }
                // exact update of each branch over h, the twist taken linear
                for i in 0..NB {
                    let (tau, a) = (s.tau[i], (-h / s.tau[i]).exp());
                    br[i] = tw + twd * h - tau * twd + (br[i] - tw + tau * twd) * a;
                }
                t += h;
            }
            let (re, im) = s.complex_stiffness(w);
            let (re_run, im_run) = (2.0 * ss / n as f64, 2.0 * sc / n as f64);
            assert!(
                (re_run / re - 1.0).abs() < 2e-3,
                "f {f}: storage {re_run} vs {re}"
            );
            assert!(
                (im_run / im - 1.0).abs() < 5e-3,
                "f {f}: loss {im_run} vs {im}"
            );
        }
    }

    /// The natural frequency solves I ω² = storage(ω), and it lies above the
    /// static √(k/I) because the storage stiffness rises with frequency.
    #[test]
    fn natural_frequency_is_self_consistent() {
        let s = SpringModel::new(0.416, 0.1, 0.05, 5e-4);
        let i = 10.5e-4;
        let f = s.natural_frequency_hz(i);
        let w = std::f64::consts::TAU * f;
        assert!((i * w * w / s.complex_stiffness(w).0 - 1.0).abs() < 1e-10);
        let f_static = (0.416f64 / i).sqrt() / std::f64::consts::TAU;
        assert!(f > 1.05 * f_static, "{f} vs {f_static}");
        // a spring without branches has the static natural frequency
        let plain = SpringModel::new(0.416, 0.0, 0.0, 0.0);
        assert!((plain.natural_frequency_hz(i) / f_static - 1.0).abs() < 1e-12);
    }
}
