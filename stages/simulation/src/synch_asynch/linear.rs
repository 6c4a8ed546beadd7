//! Linearised K_r = 0 analysis (Fig D.7), the K_r estimate for *M. sexta*
//! (Eq D.11–D.12), the IIR correction factor (§D.1.2) and the derived
//! Table D.1 values (Eq D.8–D.10).

use super::kernel::{Kernel, r3_from_t0};
use super::model::Mechanics;
use crate::async_wing::poly;
use serde::Serialize;

/// Characteristic polynomial (descending powers) of the K_r = 0 system
/// linearised about rest, with the continuous unit-area kernel of Eq D.2 and
/// effective gain `g_eff` (N per rad of g * φ̇):
/// (I s² + c_v s + k/T²)(s + r3)(s + r4) + (g_eff/T) r3 r4 s = 0.
/// (The quadratic drag has no linear part at rest.) Same structure as Eq 3.27.
pub fn char_poly(m: &Mechanics, k: &Kernel, g_eff: f64) -> [f64; 5] {
    let (r3, r4) = (k.r3, k.r4());
    let (i, c, kr) = (m.inertia, m.viscous, m.k_rot());
    [
        i,
        i * (r3 + r4) + c,
        i * r3 * r4 + c * (r3 + r4) + kr,
        c * r3 * r4 + kr * (r3 + r4) + g_eff / m.transmission * r3 * r4,
        kr * r3 * r4,
    ]
}

/// Linear growth rate and frequency at one t0/T_n.
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct LinearPoint {
    pub t0_over_tn: f64,
    /// Largest real part among the roots (s⁻¹); > 0: oscillations grow.
    pub growth_rate: f64,
    /// |Im|/2π of that root (Hz).
    pub frequency_hz: f64,
}

pub fn linear_point(m: &Mechanics, kappa: f64, g_eff: f64, t0_over_tn: f64) -> LinearPoint {
    let k = Kernel::from_t0(t0_over_tn * m.natural_period(), kappa);
    let r = poly::roots(&char_poly(m, &k, g_eff));
    let best = r
        .iter()
        .filter(|z| z.im.abs() > 1e-9)
        .max_by(|a, b| a.re.partial_cmp(&b.re).unwrap())
        .or_else(|| r.iter().max_by(|a, b| a.re.partial_cmp(&b.re).unwrap()))
        .copied()
        .unwrap();
    LinearPoint {
        t0_over_tn,
        growth_rate: best.re,
        frequency_hz: best.im.abs() / (2.0 * std::f64::consts::PI),
    }
}

/// Critical point of the Hopf bifurcation (the Ch3 analysis Eq 3.28–3.31
/// adapted to Eq 4.2 + D.2, c_v = 0): oscillation needs
/// g_eff κ r3/(T I) > (1+κ)(κ r3² − ω_n²); the critical r3 is the positive
/// root, t0 = ln(1/κ)/((1−κ) r3) and ω = √κ r3 = √(r3 r4).
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct CriticalPoint {
    pub t0_over_tn: f64,
    pub r3: f64,
    pub frequency_hz: f64,
    /// The g_eff → 0 limit: r3* = ω_n/√κ (Eq 3.32).
    pub t0_over_tn_zero_gain: f64,
}

pub fn critical_point(m: &Mechanics, kappa: f64, g_eff: f64) -> CriticalPoint {
    let wn = m.omega_n();
    let b = g_eff * kappa / (m.transmission * m.inertia);
    let a = (1.0 + kappa) * kappa;
    let c = (1.0 + kappa) * wn * wn;
    let r3 = (b + (b * b + 4.0 * a * c).sqrt()) / (2.0 * a);
    let tn = m.natural_period();
    let t0 = super::kernel::t0_coefficient(kappa) / r3;
    let r3z = wn / kappa.sqrt();
    CriticalPoint {
        t0_over_tn: t0 / tn,
        r3,
        frequency_hz: kappa.sqrt() * r3 / (2.0 * std::f64::consts::PI),
        t0_over_tn_zero_gain: super::kernel::t0_coefficient(kappa) / r3z / tn,
    }
}

/// t0/T_n at which the linearised emergent frequency equals `f_hz`
/// (bisection on a log grid of t0/T_n in [lo, hi]); None if not bracketed.
pub fn t0_for_linear_frequency(
    m: &Mechanics,
    kappa: f64,
    g_eff: f64,
    f_hz: f64,
    lo: f64,
    hi: f64,
) -> Option<f64> {
    let f = |x: f64| linear_point(m, kappa, g_eff, x).frequency_hz - f_hz;
    let z = crate::dsa::sign_changes_pub(f, lo, hi, 400);
    z.first().copied()
}

/// Eq D.11–D.12 solved for K_r: K_r = A(1−r)/(A(1−r) + r F_s).
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct KrEstimate {
    /// Experimental F_a/(F_a + F_tet).
    pub ratio: f64,
    /// max(F_async | K_r = 0) from simulation (N).
    pub async_max_n: f64,
    pub f_sync_n: f64,
    pub k_r: f64,
}

pub fn kr_estimate(ratio: f64, async_max_n: f64, f_sync_n: f64) -> KrEstimate {
    let a = async_max_n * (1.0 - ratio);
    KrEstimate {
        ratio,
        async_max_n,
        f_sync_n,
        k_r: a / (a + ratio * f_sync_n),
    }
}

/// Ratio of Eq D.11 from stresses: F_a/(F_a + F_tet). With the reported
/// means (32.1 and 203 kN m⁻²) this is 0.137; the text prints ≈ 0.12.
pub fn async_ratio(f_a: f64, f_tet: f64) -> f64 {
    f_a / (f_a + f_tet)
}

/// Stretch-ramp duration of the §D.1.2 protocol: strain ε0 at rate 2π f ε0,
/// i.e. 1/(2π f) (6.37 ms at 25 Hz).
pub fn stretch_duration(f_hz: f64) -> f64 {
    1.0 / (2.0 * std::f64::consts::PI * f_hz)
}

/// r3 of a kernel with the given t0 (Eq D.5 generalised), re-exported here
/// for the Fig D.7 tables.
pub fn r3_for_t0(t0: f64, kappa: f64) -> f64 {
    r3_from_t0(t0, kappa)
}

/// Morphology of Table D.1 and the derived mechanics (Eq D.8–D.10, T = φ0/X0).
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct HawkmothMorphology {
    pub r2_m: f64,
    pub r2_v: f64,
    pub r2_s: f64,
    /// Wing mass, both wings (kg).
    pub m_w: f64,
    pub v_hat: f64,
    pub rho: f64,
    /// Wing area, both (m²).
    pub a_w: f64,
    pub aspect_ratio: f64,
    /// Wing length (m).
    pub l_w: f64,
    pub c_d: f64,
    /// Centre of pressure (m).
    pub l_cp: f64,
    /// Peak-to-peak stroke amplitude (deg).
    pub phi0_deg: f64,
    /// Peak-to-peak muscle displacement (m).
    pub x0: f64,
}

impl HawkmothMorphology {
    pub fn table_d1() -> Self {
        Self {
            r2_m: 0.383,
            r2_v: 0.482,
            r2_s: 0.518,
            m_w: 0.092e-3,
            v_hat: 1.08,
            rho: 1.225,
            a_w: 1881e-6,
            aspect_ratio: 5.53,
            l_w: 51e-3,
            c_d: 1.5,
            l_cp: 30.6e-3,
            phi0_deg: 117.0,
            x0: 0.46e-3,
        }
    }
    /// Added mass v = 2ρπ v̂ L_w³/AR² (Eq D.8).
    pub fn added_mass(&self) -> f64 {
        2.0 * self.rho * std::f64::consts::PI * self.v_hat * self.l_w.powi(3)
            / self.aspect_ratio.powi(2)
    }
    /// I = R2²(m) m_w L_w² + R2²(v) v L_w² (Eq D.8).
    pub fn inertia(&self) -> f64 {
        self.r2_m.powi(2) * self.m_w * self.l_w.powi(2)
            + self.r2_v.powi(2) * self.added_mass() * self.l_w.powi(2)
    }
    /// Γ = ½ρ C_D A_w R2²(s) L_w² l_cp (Eq D.10).
    pub fn gamma(&self) -> f64 {
        0.5 * self.rho * self.c_d * self.a_w * self.r2_s.powi(2) * self.l_w.powi(2) * self.l_cp
    }
    /// T = φ0/X0 with both peak-to-peak (4439 rad m⁻¹; Table D.1 prints 2230,
    /// which matches (φ0/2)/X0, §X.14).
    pub fn transmission_pp(&self) -> f64 {
        self.phi0_deg.to_radians() / self.x0
    }
    pub fn transmission_half(&self) -> f64 {
        0.5 * self.transmission_pp()
    }
}

/// Continuous-equivalent gain of the model's discrete dSA filter:
/// async_gain × DC gain of the untruncated sampled kernel (≈ async_gain for
/// [`super::kernel::FirConvention::Text`], ≈ async_gain·fs for `Reference`).
pub fn effective_gain(model: &super::model::HybridModel, opt: &super::model::SimOptions) -> f64 {
    let fir = super::kernel::FirKernel::build(&model.forcing.kernel, opt.dt, opt.duration, opt.fir);
    model.forcing.async_gain * fir.untruncated_dc_gain()
}

/// One point of Fig D.7: simulated K_r = 0 wingbeat vs the linearisation.
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct FigD7Point {
    pub t0_over_tn: f64,
    pub sim_frequency_hz: f64,
    pub sim_f_over_fs: f64,
    pub sim_amplitude_pp_deg: f64,
    pub linear_growth_rate: f64,
    pub linear_frequency_hz: f64,
    pub linear_f_over_fs: f64,
}

/// Fig D.7 data at K_r = 0 for the given t0/T_n values (simulations batched
/// and run in parallel), plus the critical point of the linearisation.
pub fn fig_d7(
    base: &super::model::HybridModel,
    t0s: &[f64],
    opt: &super::model::SimOptions,
) -> (Vec<FigD7Point>, CriticalPoint) {
    use rayon::prelude::*;
    let fs = base.forcing.freq_sync;
    let kappa = base.forcing.kernel.kappa;
    let g = effective_gain(base, opt);
    let pts: Vec<FigD7Point> = t0s
        .par_chunks(super::run::MAX_BATCH)
        .flat_map_iter(|chunk| {
            let models: Vec<_> = chunk.iter().map(|&x| base.with_point(0.0, x)).collect();
            let runs = super::run::simulate_batch(&models, opt, &super::run::Keep::default());
            chunk
                .iter()
                .zip(runs)
                .map(|(&x, r)| {
                    let lp = linear_point(&base.mech, kappa, g, x);
                    FigD7Point {
                        t0_over_tn: x,
                        sim_frequency_hz: r.summary.frequency_refined_hz,
                        sim_f_over_fs: r.summary.f_over_fs,
                        sim_amplitude_pp_deg: r.summary.amplitude_pp_deg,
                        linear_growth_rate: lp.growth_rate,
                        linear_frequency_hz: lp.frequency_hz,
                        linear_f_over_fs: lp.frequency_hz / fs,
                    }
                })
                .collect::<Vec<_>>()
        })
        .collect();
    (pts, critical_point(&base.mech, kappa, g))
}

/// Bridge origin (§4.5.2): the t0/T_n on the K_r = 0 axis where the
/// simulated emergent frequency equals f_s, by bisection (log t0/T_n) between
/// `lo` (faster than f_s) and `hi` (slower); `iters` simulations.
pub fn bridge_origin(
    base: &super::model::HybridModel,
    opt: &super::model::SimOptions,
    lo: f64,
    hi: f64,
    iters: usize,
) -> Option<f64> {
    let fs = base.forcing.freq_sync;
    let f = |x: f64| {
        let r = super::run::simulate(&base.with_point(0.0, x), opt, &super::run::Keep::default());
        r.summary.frequency_refined_hz - fs
    };
    let (mut a, mut b) = (lo, hi);
    let (fa, fb) = (f(a), f(b));
    if !(fa > 0.0 && fb < 0.0) {
        return None;
    }
    for _ in 0..iters {
        let m = (a * b).sqrt();
        if f(m) > 0.0 {
            a = m;
        } else {
            b = m;
        }
    }
    Some((a * b).sqrt())
}
