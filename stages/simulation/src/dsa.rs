//! Delayed stretch activation (dSA) muscle model, Chapter 3 §3.2 and App C.2.
//!
//! Conventions (stated once, used throughout):
//! * The stretch-hold *tension* (Eq 3.1/3.2) is positive when the muscle pulls.
//!   It is the response to a unit step in strain, i.e. the impulse response to
//!   strain *rate*.
//! * The dSA *force* of Eq 3.9 is `f_dSA = -g * v`, so its strain-rate transfer
//!   function (Eq 3.15) is `G(s) = -T(s)`, with `T(s)` the Laplace transform of
//!   the tension (Eq 3.10 right-hand side).
//! * The dynamic modulus `E* = E' + iE''` (Fig 3.4) is the tension-per-strain
//!   transfer function `s·T(s)` evaluated at `s = iω` (biology convention:
//!   passive stiffness gives `E' > 0`). Work done *by* the muscle on a
//!   sinusoidal strain of amplitude `X` is `W_pc = -π X² E''(ω)` (Eq 3.18), so a
//!   negative loss modulus means positive work; `P_ca = W_pc f` (Eq 3.19).

use realfft::num_complex::Complex64;
use serde::Serialize;

/// Parameters of the stretch-hold fit, Eq 3.2 form (ψ = r2/r3, κ = r4/r3,
/// C = c + K3 is the final tension).
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct DsaParams {
    pub k2: f64,
    pub k3: f64,
    pub k4: f64,
    /// Final tension `C = c + K3` of Eq 3.2 (the offset of the Eq 3.2 form).
    /// Eq 3.10 as printed adds `c/s`, which is the Laplace transform of
    /// Eq 3.2 only if its `c` is read as this `C` (the K3/s term of Eq 3.1 is
    /// absorbed, §X.35); that reading is used for Eq 3.10/3.11 here, so that
    /// the transfer function is exactly the transform of the step response.
    pub offset: f64,
    /// Stretch-activation rate r3 (rad s⁻¹ = s⁻¹).
    pub r3: f64,
    /// ψ = r2/r3.
    pub psi: f64,
    /// κ = r4/r3.
    pub kappa: f64,
}

impl DsaParams {
    /// Fig 3.3 example: r3 = 628 s⁻¹ (100 Hz), ψ = 5, κ = 0.1, K2 = K3 = K4 = 1,
    /// C = 0 (the text does not state the gains or the offset).
    pub fn fig3_3() -> Self {
        Self::unit_gains(628.0, 5.0, 0.1)
    }

    /// K2 = K3 = K4 = 1, C = 0 (Eq 3.13/3.14 form with μ = 1).
    pub fn unit_gains(r3: f64, psi: f64, kappa: f64) -> Self {
        Self {
            k2: 1.0,
            k3: 1.0,
            k4: 1.0,
            offset: 0.0,
            r3,
            psi,
            kappa,
        }
    }

    /// Same parameters with the phase-2 term removed (K2 = 0).
    pub fn without_phase2(mut self) -> Self {
        self.k2 = 0.0;
        self
    }

    /// Set the final tension `C` of Eq 3.2.
    pub fn with_final_tension(mut self, big_c: f64) -> Self {
        self.offset = big_c;
        self
    }

    /// Build from the Eq 3.1 form (K2, K3, K4, c, r2, r3, r4).
    pub fn from_eq3_1(k2: f64, k3: f64, k4: f64, c: f64, r2: f64, r3: f64, r4: f64) -> Self {
        Self {
            k2,
            k3,
            k4,
            offset: c + k3,
            r3,
            psi: r2 / r3,
            kappa: r4 / r3,
        }
    }

    /// `c` of Eq 3.1 (= C − K3).
    pub fn c_eq3_1(&self) -> f64 {
        self.offset - self.k3
    }

    pub fn r2(&self) -> f64 {
        self.psi * self.r3
    }
    pub fn r4(&self) -> f64 {
        self.kappa * self.r3
    }
    /// C = c + K3 (Eq 3.2).
    pub fn final_tension(&self) -> f64 {
        self.offset
    }

    /// Step response (tension) Eq 3.1 ≡ Eq 3.2.
    pub fn step_response(&self, t: f64) -> f64 {
        self.k2 * (-self.r2() * t).exp() - self.k3 * (-self.r3 * t).exp()
            + self.k4 * (-self.r4() * t).exp()
            + self.final_tension()
    }

    /// Eq 3.3: tension immediately after the stretch.
    pub fn first_peak(&self) -> f64 {
        self.k2 - self.k3 + self.k4 + self.final_tension()
    }

    /// Eq 3.4: time of the stretch-activation peak (phase 2 neglected).
    pub fn peak_time(&self) -> f64 {
        ((self.k4 / self.k3) * self.kappa).ln() / (self.r3 * (self.kappa - 1.0))
    }

    /// Eq 3.7: peak tension F_max = K4 (1-κ)(ρ4 κ)^{κ/(1-κ)} + C, ρ4 = K4/K3
    /// (phase 2 neglected). Eq 3.8 as printed drops the K4 factor (§X.34).
    pub fn peak_tension(&self) -> f64 {
        let rho4 = self.k4 / self.k3;
        let k = self.kappa;
        self.k4 * (1.0 - k) * (rho4 * k).powf(k / (1.0 - k)) + self.final_tension()
    }

    /// c3 of Eq 3.5, so that r3 = c3 / t*. Inverting Eq 3.4 gives
    /// c3 = ln(ρ4 κ)/(κ − 1); Eq 3.5 prints the reciprocal (κ − 1)/ln(ρ4 κ).
    pub fn c3(&self) -> f64 {
        ((self.k4 / self.k3) * self.kappa).ln() / (self.kappa - 1.0)
    }

    /// Eq 3.5: the r3 that puts the peak at `t_star`.
    pub fn r3_for_peak_time(&self, t_star: f64) -> f64 {
        self.c3() / t_star
    }

    /// Eq 3.6: step response written in terms of the peak time (with the printed
    /// typo of the third exponent corrected, §X.33).
    pub fn step_response_from_peak_time(&self, t_star: f64, t: f64) -> f64 {
        let c3 = self.c3();
        self.k2 * (-c3 * self.psi * t / t_star).exp() - self.k3 * (-c3 * t / t_star).exp()
            + self.k4 * (-c3 * self.kappa * t / t_star).exp()
            + self.final_tension()
    }

    /// Numerical maximum of the step response (second peak) on (0, t_max],
    /// by dense sampling and golden-section refinement. Returns (t, F).
    pub fn numerical_peak(&self, t_max: f64) -> (f64, f64) {
        let n = 20_000;
        // skip the initial phase-2 drop: start the search after the minimum
        let mut best = (0.0, f64::NEG_INFINITY);
        let mut past_min = false;
        let mut prev = self.step_response(0.0);
        for i in 1..=n {
            let t = t_max * i as f64 / n as f64;
            let f = self.step_response(t);
            if !past_min && f > prev {
                past_min = true;
            }
            if past_min && f > best.1 {
                best = (t, f);
            }
            prev = f;
        }
        let h = t_max / n as f64;
        let (mut a, mut b) = ((best.0 - h).max(0.0), best.0 + h);
        let gr = (5f64.sqrt() - 1.0) / 2.0;
        for _ in 0..100 {
            let c = b - gr * (b - a);
            let d = a + gr * (b - a);
            if self.step_response(c) > self.step_response(d) {
                b = d;
            } else {
                a = c;
            }
        }
        let t = 0.5 * (a + b);
        (t, self.step_response(t))
    }

    /// Laplace transform of the tension, Eq 3.10 right-hand side:
    /// K2/(s+r2) − K3/(s+r3) + K4/(s+r4) + C/s.
    pub fn tension_laplace(&self, s: Complex64) -> Complex64 {
        self.k2 / (s + self.r2()) - self.k3 / (s + self.r3)
            + self.k4 / (s + self.r4())
            + self.offset / s
    }

    /// Eq 3.9/3.10: strain-rate-to-force transfer function, G(s) = −T(s).
    pub fn g(&self, s: Complex64) -> Complex64 {
        -self.tension_laplace(s)
    }

    /// Strain-to-force transfer function G'(s) = s G(s).
    pub fn g_prime(&self, s: Complex64) -> Complex64 {
        s * self.g(s)
    }

    /// Dynamic modulus E*(ω) = E' + iE'' (tension per strain, Fig 3.4).
    pub fn dynamic_modulus(&self, omega: f64) -> Complex64 {
        let s = Complex64::new(0.0, omega);
        s * self.tension_laplace(s)
    }

    /// Eq 3.11 coefficients: numerator [a3, a2, a1, a0], denominator
    /// [1, b3, b2, b1, 0] (descending powers of s) of −F̃(s), with the text's
    /// `c` read as the offset C (see [`DsaParams::offset`]).
    pub fn rational_coefficients(&self) -> ([f64; 4], [f64; 5]) {
        let (k2, k3, k4, c) = (self.k2, self.k3, self.k4, self.offset);
        let (r2, r3, r4) = (self.r2(), self.r3, self.r4());
        let a3 = k2 - k3 + k4 + c;
        let a2 = k2 * (r3 + r4) - k3 * (r2 + r4) + k4 * (r2 + r3) + c * (r2 + r3 + r4);
        let a1 = k2 * r3 * r4 - k3 * r2 * r4 + k4 * r2 * r3 + c * (r2 * r3 + r2 * r4 + r3 * r4);
        let a0 = c * r2 * r3 * r4;
        let b3 = r2 + r3 + r4;
        let b2 = r2 * r3 + r2 * r4 + r3 * r4;
        let b1 = r2 * r3 * r4;
        ([a3, a2, a1, a0], [1.0, b3, b2, b1, 0.0])
    }

    /// Work per cycle done by the muscle on a sinusoidal strain of amplitude
    /// `x_amp` at angular frequency ω (Eq 3.18), scaled by gain μ.
    pub fn work_per_cycle(&self, omega: f64, x_amp: f64, mu: f64) -> f64 {
        -std::f64::consts::PI * x_amp * x_amp * mu * self.dynamic_modulus(omega).im
    }

    /// Cycle-averaged power P = W f (Eq 3.19).
    pub fn cycle_power(&self, omega: f64, x_amp: f64, mu: f64) -> f64 {
        self.work_per_cycle(omega, x_amp, mu) * omega / (2.0 * std::f64::consts::PI)
    }

    /// Angular frequencies in [w_lo, w_hi] where the loss modulus changes sign
    /// (the work/power crossovers of Figs 3.4–3.6), log-sampled + bisection.
    pub fn loss_zero_crossings(&self, w_lo: f64, w_hi: f64) -> Vec<f64> {
        sign_changes(|w| self.dynamic_modulus(w).im, w_lo, w_hi, 4000)
    }

    /// Angular frequency of maximum work per cycle in [w_lo, w_hi].
    pub fn max_work_frequency(&self, w_lo: f64, w_hi: f64) -> f64 {
        log_argmax(|w| -self.dynamic_modulus(w).im, w_lo, w_hi)
    }

    /// Angular frequency of maximum cycle power in [w_lo, w_hi].
    pub fn max_power_frequency(&self, w_lo: f64, w_hi: f64) -> f64 {
        log_argmax(|w| -w * self.dynamic_modulus(w).im, w_lo, w_hi)
    }
}

/// The simplified (phase-2-free, offset-free, single-gain) transfer function
/// of Eq 3.15, G(s) = −μ r3 (1−κ) / (s² + r3(1+κ)s + κ r3²).
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct SimplifiedDsa {
    pub mu: f64,
    pub r3: f64,
    pub kappa: f64,
}

impl SimplifiedDsa {
    /// α1 = r3(1−κ), α2 = r3(1+κ), α3 = κ r3² (Eq 3.20).
    pub fn alphas(&self) -> (f64, f64, f64) {
        let (r3, k) = (self.r3, self.kappa);
        (r3 * (1.0 - k), r3 * (1.0 + k), k * r3 * r3)
    }
    pub fn g(&self, s: Complex64) -> Complex64 {
        let (a1, a2, a3) = self.alphas();
        -self.mu * a1 / (s * s + a2 * s + a3)
    }
    pub fn g_prime(&self, s: Complex64) -> Complex64 {
        s * self.g(s)
    }
    /// Dynamic modulus (tension per strain) = −G'(iω).
    pub fn dynamic_modulus(&self, omega: f64) -> Complex64 {
        -self.g_prime(Complex64::new(0.0, omega))
    }
    /// Cutoff ω_c = r3 √κ.
    pub fn cutoff(&self) -> f64 {
        self.r3 * self.kappa.sqrt()
    }
    /// Damping ratio ξ = (1+κ)/(2√κ).
    pub fn damping_ratio(&self) -> f64 {
        (1.0 + self.kappa) / (2.0 * self.kappa.sqrt())
    }
    /// DC gain G(0) = −μ(1−κ)/(κ r3). The text prints −μ(1−κ)/√κ (§X.37).
    pub fn dc_gain(&self) -> f64 {
        -self.mu * (1.0 - self.kappa) / (self.kappa * self.r3)
    }
    /// Area under −e^{−r3 t} + e^{−r4 t}: (1−κ)/(κ r3). Eq 3.16 prints the
    /// reciprocal κ r3/(1−κ) (§X.38).
    pub fn area(&self) -> f64 {
        (1.0 - self.kappa) / (self.kappa * self.r3)
    }
    /// Eq 3.17 normalised low-pass Ḡ(s) = −μ κ r3² / (s² + r3(1+κ)s + κ r3²),
    /// i.e. G(s) divided by the true kernel area (unit DC gain × μ).
    pub fn g_normalized(&self, s: Complex64) -> Complex64 {
        self.g(s) / self.area()
    }
    pub fn work_per_cycle(&self, omega: f64, x_amp: f64) -> f64 {
        -std::f64::consts::PI * x_amp * x_amp * self.dynamic_modulus(omega).im
    }
    pub fn cycle_power(&self, omega: f64, x_amp: f64) -> f64 {
        self.work_per_cycle(omega, x_amp) * omega / (2.0 * std::f64::consts::PI)
    }
}

/// Generalized Maxwell model of App C.2 (Fig C.4): parallel spring E_o, two
/// passive Maxwell elements (E2, η2), (E4, η4) and one negative element
/// (−E3, −η3). Pole of the negative element at s = −E3/η3 (Eq C.3 prints
/// s − E3/η3, Eq C.5 uses e^{−(E3/η3)t}; the decaying form is used, §X.41).
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct MaxwellModel {
    pub e_o: f64,
    pub e2: f64,
    pub eta2: f64,
    pub e3: f64,
    pub eta3: f64,
    pub e4: f64,
    pub eta4: f64,
    /// Cross-sectional area A (tension = stress × A).
    pub area: f64,
    /// Step strain ε0.
    pub eps0: f64,
}

impl MaxwellModel {
    /// Stress per strain step, Eq C.5.
    pub fn stress_step(&self, t: f64) -> f64 {
        (self.e2 * (-t * self.e2 / self.eta2).exp() - self.e3 * (-t * self.e3 / self.eta3).exp()
            + self.e4 * (-t * self.e4 / self.eta4).exp()
            + self.e_o)
            * self.eps0
    }
    /// Complex modulus (stress per strain), Eq C.3 with the decaying pole.
    pub fn modulus(&self, omega: f64) -> Complex64 {
        let s = Complex64::new(0.0, omega);
        let el = |e: f64, eta: f64| s * e / (s + e / eta);
        Complex64::new(self.e_o, 0.0) + el(self.e2, self.eta2) + el(self.e4, self.eta4)
            - el(self.e3, self.eta3)
    }
    /// Map to the fit parameters (App C.2): K_i = E_i A ε0 (the text omits A
    /// for K2; A is applied to all three here), c = (E_o − E3) A ε0,
    /// r_i = E_i/η_i.
    pub fn to_dsa(&self) -> DsaParams {
        let s = self.area * self.eps0;
        let r2 = self.e2 / self.eta2;
        let r3 = self.e3 / self.eta3;
        let r4 = self.e4 / self.eta4;
        DsaParams {
            k2: self.e2 * s,
            k3: self.e3 * s,
            k4: self.e4 * s,
            offset: self.e_o * s,
            r3,
            psi: r2 / r3,
            kappa: r4 / r3,
        }
    }
}

/// One row of the Fig 3.4/3.5/3.6 frequency tables.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct FrequencyPoint {
    pub freq_hz: f64,
    pub omega: f64,
    pub storage: f64,
    pub loss: f64,
    pub work_per_cycle: f64,
    pub power: f64,
}

/// Frequency response of a parameter set over log-spaced frequencies
/// (Hz), strain amplitude `x_amp`, gain μ.
pub fn frequency_response(
    p: &DsaParams,
    f_lo_hz: f64,
    f_hi_hz: f64,
    n: usize,
    x_amp: f64,
    mu: f64,
) -> Vec<FrequencyPoint> {
    (0..n)
        .map(|i| {
            let f = f_lo_hz * (f_hi_hz / f_lo_hz).powf(i as f64 / (n.max(2) - 1) as f64);
            let w = 2.0 * std::f64::consts::PI * f;
            let e = p.dynamic_modulus(w) * mu;
            FrequencyPoint {
                freq_hz: f,
                omega: w,
                storage: e.re,
                loss: e.im,
                work_per_cycle: p.work_per_cycle(w, x_amp, mu),
                power: p.cycle_power(w, x_amp, mu),
            }
        })
        .collect()
}

/// One row of the Fig 3.3 step-response table.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct StepPoint {
    pub t: f64,
    pub with_phase2: f64,
    pub without_phase2: f64,
}

pub fn step_response_table(p: &DsaParams, t_max: f64, n: usize) -> Vec<StepPoint> {
    let q = p.without_phase2();
    (0..n)
        .map(|i| {
            let t = t_max * i as f64 / (n.max(2) - 1) as f64;
            StepPoint {
                t,
                with_phase2: p.step_response(t),
                without_phase2: q.step_response(t),
            }
        })
        .collect()
}

/// Sign changes of `f` on a log grid of `n` intervals in [lo, hi], refined by
/// bisection.
pub fn sign_changes_pub(f: impl Fn(f64) -> f64, lo: f64, hi: f64, n: usize) -> Vec<f64> {
    sign_changes(f, lo, hi, n)
}

pub(crate) fn sign_changes(f: impl Fn(f64) -> f64, lo: f64, hi: f64, n: usize) -> Vec<f64> {
    let mut out = Vec::new();
    let x = |i: usize| lo * (hi / lo).powf(i as f64 / n as f64);
    let mut xa = x(0);
    let mut fa = f(xa);
    for i in 1..=n {
        let xb = x(i);
        let fb = f(xb);
        if fa == 0.0 {
            out.push(xa);
        } else if fa * fb < 0.0 {
            let (mut a, mut b, mut fa2) = (xa, xb, fa);
            for _ in 0..200 {
                let m = 0.5 * (a + b);
                let fm = f(m);
                if fm * fa2 <= 0.0 {
                    b = m;
                } else {
                    a = m;
                    fa2 = fm;
                }
                if (b - a) < 1e-14 * b {
                    break;
                }
            }
            out.push(0.5 * (a + b));
        }
        xa = xb;
        fa = fb;
    }
    out
}

fn log_argmax(f: impl Fn(f64) -> f64, lo: f64, hi: f64) -> f64 {
    let n = 4000;
    let x = |i: usize| lo * (hi / lo).powf(i as f64 / n as f64);
    let mut bi = 0;
    let mut bv = f64::NEG_INFINITY;
    for i in 0..=n {
        let v = f(x(i));
        if v > bv {
            bv = v;
            bi = i;
        }
    }
    let (mut a, mut b) = (x(bi.saturating_sub(1)).ln(), x((bi + 1).min(n)).ln());
    let gr = (5f64.sqrt() - 1.0) / 2.0;
    for _ in 0..200 {
        let c = b - gr * (b - a);
        let d = a + gr * (b - a);
        if f(c.exp()) > f(d.exp()) {
            b = d;
        } else {
            a = c;
        }
    }
    (0.5 * (a + b)).exp()
}

/// One curve of Fig 3.6: the work per cycle and cycle-averaged power of the
/// dSA muscle (unit strain, unit μ) against ω/r3 at one phase-2 gain K2.
#[derive(Debug, Clone, PartialEq)]
pub struct K2Curve {
    pub k2: f64,
    pub w_over_r3: Vec<f64>,
    pub work: Vec<f64>,
    pub power: Vec<f64>,
    /// ω/r3 of the greatest work (NaN when no work is positive).
    pub max_work_w_over_r3: f64,
    /// ω/r3 where the work changes sign (the loss modulus crosses zero).
    pub crossovers: Vec<f64>,
}

/// Fig 3.6: the K2 family with K3 = K4 = 1, C = 0, over ω/r3 in `w_range`
/// (log-spaced, `n` frequencies).
pub fn k2_curves(
    r3: f64,
    psi: f64,
    kappa: f64,
    k2s: &[f64],
    w_range: (f64, f64),
    n: usize,
) -> Vec<K2Curve> {
    let two_pi = 2.0 * std::f64::consts::PI;
    let (f_lo, f_hi) = (w_range.0 * r3 / two_pi, w_range.1 * r3 / two_pi);
    let (lo, hi) = (w_range.0 * r3, w_range.1 * r3);
    k2s.iter()
        .map(|&k2| {
            let mut d = DsaParams::unit_gains(r3, psi, kappa);
            d.k2 = k2;
            let pts = frequency_response(&d, f_lo, f_hi, n, 1.0, 1.0);
            let work: Vec<f64> = pts.iter().map(|q| q.work_per_cycle).collect();
            let positive = work.iter().any(|&v| v > 0.0);
            K2Curve {
                k2,
                w_over_r3: pts.iter().map(|q| q.omega / r3).collect(),
                power: pts.iter().map(|q| q.power).collect(),
                work,
                max_work_w_over_r3: if positive {
                    d.max_work_frequency(lo, hi) / r3
                } else {
                    f64::NAN
                },
                crossovers: d
                    .loss_zero_crossings(lo, hi)
                    .iter()
                    .map(|w| w / r3)
                    .collect(),
            }
        })
        .collect()
}

/// ω/r3 range over which the positive-work band of the unit-gain model is
/// sought (the band lies within a decade of r3 for every ψ, κ < 1).
const BAND_SEARCH: (f64, f64) = (1e-3, 1e3);

/// Fig 3.5d: the band of frequencies (ω/r3, lower and upper crossover) in
/// which the unit-gain dSA muscle (K2 = K3 = K4 = 1, C = 0) does positive
/// work on a sinusoidal strain; `None` when it does positive work nowhere.
/// It does not depend on r3 or μ, which only scale frequency and work.
pub fn positive_work_band(psi: f64, kappa: f64) -> Option<(f64, f64)> {
    let d = DsaParams::unit_gains(1.0, psi, kappa);
    let c = d.loss_zero_crossings(BAND_SEARCH.0, BAND_SEARCH.1);
    match c.as_slice() {
        [lo, hi] => Some((*lo, *hi)),
        _ => None,
    }
}

/// Fig 3.5d(ii): the smallest κ = r4/r3 in (0, 1) at which the unit-gain
/// muscle with ψ = r2/r3 does no positive work at any frequency (bisection
/// to `tol`); `None` when it still does at κ just below 1.
pub fn critical_kappa(psi: f64, tol: f64) -> Option<f64> {
    let works = |k: f64| positive_work_band(psi, k).is_some();
    let (mut lo, mut hi) = (1e-6, 1.0 - 1e-6);
    if !works(lo) || works(hi) {
        return None;
    }
    while hi - lo > tol {
        let m = 0.5 * (lo + hi);
        if works(m) {
            lo = m;
        } else {
            hi = m;
        }
    }
    Some(0.5 * (lo + hi))
}

#[cfg(test)]
mod band_tests {
    use super::*;

    #[test]
    fn the_positive_work_band_matches_the_nyquist_crossings() {
        // spec [check]: ψ = 5, κ = 0.1 crosses at ω/r3 = 0.370 and 2.024;
        // κ = 0.3 narrows it to 0.789–1.460; ψ = 10 keeps 0.993–1.713 at κ = 0.5
        let close =
            |(a, b): (f64, f64), (x, y): (f64, f64)| (a - x).abs() < 5e-3 && (b - y).abs() < 5e-3;
        assert!(close(positive_work_band(5.0, 0.1).unwrap(), (0.370, 2.024)));
        assert!(close(positive_work_band(5.0, 0.3).unwrap(), (0.789, 1.460)));
        assert!(close(
            positive_work_band(10.0, 0.5).unwrap(),
            (0.993, 1.713)
        ));
        // inside the band the muscle does positive work, outside it absorbs it
        let d = DsaParams::unit_gains(1.0, 5.0, 0.1);
        assert!(d.work_per_cycle(1.0, 1.0, 1.0) > 0.0);
        assert!(d.work_per_cycle(0.2, 1.0, 1.0) < 0.0 && d.work_per_cycle(4.0, 1.0, 1.0) < 0.0);
    }

    #[test]
    fn the_critical_kappa_separates_work_from_none_and_grows_with_psi() {
        let k5 = critical_kappa(5.0, 1e-6).unwrap();
        let k10 = critical_kappa(10.0, 1e-6).unwrap();
        // spec [check]: for ψ = 5 the band vanishes between κ = 0.3 and 0.4,
        // for ψ = 10 it persists at κ = 0.5 (Fig 3.5d: smaller for ψ = 5)
        assert!((0.3..0.4).contains(&k5), "{k5}");
        assert!(k10 > 0.5 && k10 > k5, "{k10}");
        for k in [k5, k10] {
            let psi = if k == k5 { 5.0 } else { 10.0 };
            assert!(positive_work_band(psi, k - 1e-4).is_some());
            assert!(positive_work_band(psi, k + 1e-4).is_none());
        }
    }

    #[test]
    fn gain_scales_work_and_r3_scales_power_and_frequency() {
        // Fig 3.5c: work ∝ μ at every frequency; at the same ω/r3, power ∝ r3
        let (a, b) = (
            DsaParams::unit_gains(100.0, 5.0, 0.1),
            DsaParams::unit_gains(200.0, 5.0, 0.1),
        );
        for w in [30.0, 90.0, 150.0, 400.0] {
            let w1 = a.work_per_cycle(w, 1.0, 1.0);
            assert!((a.work_per_cycle(w, 1.0, 2.5) - 2.5 * w1).abs() < 1e-12 * w1.abs().max(1.0));
            let p1 = a.cycle_power(w, 1.0, 1.0);
            let p2 = b.cycle_power(2.0 * w, 1.0, 1.0);
            assert!(
                (p2 - 2.0 * p1).abs() < 1e-9 * p1.abs().max(1e-9),
                "{p1} {p2}"
            );
        }
        let (f1, f2) = (
            a.max_power_frequency(1.0, 1e4),
            b.max_power_frequency(1.0, 1e4),
        );
        assert!((f2 / f1 - 2.0).abs() < 1e-6);
    }
}

#[cfg(test)]
mod k2_tests {
    use super::*;

    #[test]
    fn fig3_6_gains_show_the_texts_two_effects() {
        // §3.2.4: a large phase-2 gain leaves no positive work; K2 = 0 removes
        // the upper crossover (positive work up to arbitrarily high frequency).
        // the Fig 3.6 defaults: r3 = 100, ψ = 5, κ = 0.1, ω/r3 over 0.01–100, K2 up to 4
        let (r3, psi, kappa) = (100.0, 5.0, 0.1);
        let (lo, hi) = (0.01 * r3, 100.0 * r3);
        let with = |k2: f64| {
            let mut d = DsaParams::unit_gains(r3, psi, kappa);
            d.k2 = k2;
            d
        };
        let big = with(4.0);
        let n = 2000;
        let positive = |d: &DsaParams| {
            (0..=n)
                .any(|i| d.work_per_cycle(lo * (hi / lo).powf(i as f64 / n as f64), 1.0, 1.0) > 0.0)
        };
        assert!(!positive(&big));
        assert_eq!(with(0.0).loss_zero_crossings(lo, hi).len(), 1);
        assert_eq!(with(1.0).loss_zero_crossings(lo, hi).len(), 2);
        // and the frequency of greatest work rises as K2 → 0 (0.895 → 1.184 r3)
        let w1 = with(1.0).max_work_frequency(lo, 10.0 * r3) / r3;
        let w0 = with(0.0).max_work_frequency(lo, 10.0 * r3) / r3;
        assert!(
            (w1 - 0.895).abs() < 0.005 && (w0 - 1.184).abs() < 0.005,
            "{w1} {w0}"
        );
    }

    #[test]
    fn the_k2_family_spans_the_range_and_finds_the_work_peak_inside_it() {
        let c = k2_curves(100.0, 5.0, 0.1, &[0.0, 1.0], (0.01, 100.0), 50);
        assert_eq!(c.len(), 2);
        for k in &c {
            assert_eq!(k.w_over_r3.len(), 50);
            assert!((k.w_over_r3[0] - 0.01).abs() < 1e-9);
            assert!((k.w_over_r3[49] - 100.0).abs() < 1e-6);
            if k.max_work_w_over_r3.is_finite() {
                assert!((0.01..=100.0).contains(&k.max_work_w_over_r3));
            }
            // every crossover lies in the range, in order
            assert!(k.crossovers.windows(2).all(|w| w[0] < w[1]));
        }
    }
}

/// Index and value of the first largest value (0 and −∞ if there is none):
/// where a response curve peaks.
pub fn first_max(values: impl Iterator<Item = f64>) -> (usize, f64) {
    values
        .enumerate()
        .fold((0, f64::NEG_INFINITY), |best, (i, v)| {
            if v > best.1 { (i, v) } else { best }
        })
}

#[cfg(test)]
mod first_max_tests {
    use super::first_max;

    #[test]
    fn the_first_of_equal_peaks_is_taken() {
        assert_eq!(first_max([1.0, 3.0, 3.0, 2.0].into_iter()), (1, 3.0));
        assert_eq!(first_max(std::iter::empty()), (0, f64::NEG_INFINITY));
        // NaN never wins
        assert_eq!(first_max([f64::NAN, 1.0].into_iter()), (1, 1.0));
    }
}
