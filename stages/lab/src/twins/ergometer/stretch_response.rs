//! What the twin knows of an individual's stretch-hold response: the
//! delayed rise F_a, its delay, and r3 and κ of the Eq D.2 phase-3–4 form
//! fitted to the twin's own noise-free, cycle-averaged stress.
use super::muscle::model_trace;
use super::{ErgoDesign, Moth};
use crate::protocol::{Protocol, ProtocolError};
use crate::truth::Truth;

/// What the twin knows of one individual's stretch-hold response, from its
/// own noise-free kinetics, on the stress averaged over one stimulation
/// period (the fused-tetanus force level, without the 150 Hz ripple).
#[derive(Debug, Clone, PartialEq)]
pub struct DsaTruth {
    /// Tetanic stress: the individual's plateau at 0 % strain (Pa).
    pub tetanus_pa: f64,
    /// F_a: the phase-2 minimum after the stretch (the first local minimum
    /// after the phase-1 peak) to the following peak before the release (Pa).
    pub f_a_pa: f64,
    /// From the end of the commanded stretch to that peak, and to the minimum (s).
    pub delay_s: f64,
    pub t_min_s: f64,
    /// Cycle-averaged stress (Pa) from the minimum to one stimulation period
    /// before the release, its times from the minimum (s).
    pub hold: (Vec<f64>, Vec<f64>),
}

/// Samples per stimulation period of the twin's own measurements.
const PER_PERIOD: usize = 64;

/// The stimulation-period mean of `x` sampled `n` times per period, centred
/// (trapezoidal weights over exactly one period); the ends keep `x`.
fn period_mean(x: &[f64], n: usize) -> Vec<f64> {
    let half = n / 2;
    (0..x.len())
        .map(|i| {
            if i < half || i + half >= x.len() {
                return x[i];
            }
            let inner: f64 = x[i + 1 - half..i + half].iter().sum();
            (inner + 0.5 * (x[i - half] + x[i + half])) / n as f64
        })
        .collect()
}

/// The noise-free dSA response of `moth` (see [`DsaTruth`]).
pub fn dsa_truth(p: &Protocol, d: &ErgoDesign, moth: &Moth) -> Result<DsaTruth, ProtocolError> {
    let h = 1.0 / (d.stim_hz * PER_PERIOD as f64);
    let tr = model_trace(p, d, moth, h)?;
    let stress: Vec<f64> = tr
        .active
        .iter()
        .zip(&tr.passive)
        .map(|(a, b)| (a + b) / moth.csa)
        .collect();
    let avg = period_mean(&stress, PER_PERIOD);
    let idx = |t: f64| ((t / h).round() as usize).min(avg.len() - 1);
    let [_, t_h, t_r, _, _] = tr.marks;
    // the hold ends one stimulation period before the release: the period
    // mean of a later sample averages in the release's fall of force
    let (e, r) = (idx(t_h), idx(t_r - 1.0 / d.stim_hz));
    // up to the phase-1 peak, then down to the first local minimum
    let mut i = e;
    while i + 1 < r && avg[i + 1] >= avg[i] {
        i += 1;
    }
    while i + 1 < r && avg[i + 1] < avg[i] {
        i += 1;
    }
    if i + 2 >= r {
        // the force only falls during the hold: no delayed rise
        return Ok(DsaTruth {
            tetanus_pa: moth.stress,
            f_a_pa: 0.0,
            delay_s: f64::NAN,
            t_min_s: f64::NAN,
            hold: (Vec::new(), Vec::new()),
        });
    }
    let imin = i;
    let ipk = (imin..r)
        .max_by(|&a, &b| avg[a].total_cmp(&avg[b]))
        .unwrap();
    Ok(DsaTruth {
        tetanus_pa: moth.stress,
        f_a_pa: avg[ipk] - avg[imin],
        delay_s: tr.t[ipk] - t_h,
        t_min_s: tr.t[imin] - t_h,
        hold: (
            tr.t[imin..r].iter().map(|t| t - tr.t[imin]).collect(),
            avg[imin..r].to_vec(),
        ),
    })
}

/// The individual's truth as the analysis names it: tetanic stress, F_a
/// (kN/m²), delay (ms), and r3, κ of the Eq D.2 phase-3–4 form
/// `b + K4 e^(−κ r3 t) − K3 e^(−r3 t)` that best fits (least squares) its
/// own cycle-averaged response from the minimum to the release.
pub fn truths(
    p: &Protocol,
    d: &ErgoDesign,
    moth: &Moth,
    trial: &str,
) -> Result<Vec<Truth>, ProtocolError> {
    let t = dsa_truth(p, d, moth)?;
    let mut out = vec![
        Truth::new("tetanic_stress_kpa", trial, t.tetanus_pa / 1e3),
        Truth::new("f_a_kpa", trial, t.f_a_pa / 1e3),
    ];
    if t.delay_s.is_finite() {
        out.push(Truth::new("dsa_delay_ms", trial, t.delay_s * 1e3));
    }
    if let Some((r3, kappa)) = best_phase34(&t.hold.0, &t.hold.1) {
        out.push(Truth::new("r3_per_s", trial, r3));
        out.push(Truth::new("kappa", trial, kappa));
    }
    Ok(out)
}

/// Least-squares amplitudes (b, K4, K3) of the phase-3–4 form at rates
/// (r3, κ r3) and the residual sum of squares (variable projection).
fn phase34_sse(t: &[f64], y: &[f64], r3: f64, kappa: f64) -> f64 {
    let cols = |x: f64| [1.0, (-kappa * r3 * x).exp(), -(-r3 * x).exp()];
    let mut a = [[0.0f64; 3]; 3];
    let mut rhs = [0.0f64; 3];
    for (&x, &v) in t.iter().zip(y) {
        let c = cols(x);
        for i in 0..3 {
            rhs[i] += c[i] * v;
            for j in 0..3 {
                a[i][j] += c[i] * c[j];
            }
        }
    }
    let Some(beta) = solve3(a, rhs) else {
        return f64::INFINITY;
    };
    t.iter()
        .zip(y)
        .map(|(&x, &v)| {
            let c = cols(x);
            let r = v - (0..3).map(|i| beta[i] * c[i]).sum::<f64>();
            r * r
        })
        .sum()
}

/// Gaussian elimination with partial pivoting of a 3×3 system.
fn solve3(mut a: [[f64; 3]; 3], mut b: [f64; 3]) -> Option<[f64; 3]> {
    for k in 0..3 {
        let p = (k..3).max_by(|&i, &j| a[i][k].abs().total_cmp(&a[j][k].abs()))?;
        if a[p][k].abs() < 1e-300 {
            return None;
        }
        a.swap(k, p);
        b.swap(k, p);
        for i in k + 1..3 {
            let f = a[i][k] / a[k][k];
            for j in k..3 {
                a[i][j] -= f * a[k][j];
            }
            b[i] -= f * b[k];
        }
    }
    let mut x = [0.0; 3];
    for k in (0..3).rev() {
        x[k] = (b[k] - (k + 1..3).map(|j| a[k][j] * x[j]).sum::<f64>()) / a[k][k];
    }
    Some(x)
}

/// (r3, κ) minimising [`phase34_sse`]: the best point of a grid (r3 log-spaced
/// over 2–5000 s⁻¹, κ over 0.02–0.98), refined by Nelder–Mead in
/// (ln r3, logit κ).
pub(super) fn best_phase34(t: &[f64], y: &[f64]) -> Option<(f64, f64)> {
    use argmin::core::{CostFunction, Error, Executor, State};
    use argmin::solver::neldermead::NelderMead;
    struct Sse<'a>(&'a [f64], &'a [f64]);
    impl CostFunction for Sse<'_> {
        type Param = Vec<f64>;
        type Output = f64;
        fn cost(&self, q: &Vec<f64>) -> Result<f64, Error> {
            let kappa = 1.0 / (1.0 + (-q[1]).exp());
            Ok(phase34_sse(self.0, self.1, q[0].exp(), kappa))
        }
    }
    if t.len() < 8 {
        return None;
    }
    let (lo, hi) = (2.0f64.ln(), 5000.0f64.ln());
    let logit = |k: f64| (k / (1.0 - k)).ln();
    let mut start = (0.0, 0.0, f64::INFINITY);
    for i in 0..=60 {
        let l = lo + i as f64 * (hi - lo) / 60.0;
        for j in 1..50 {
            let v = phase34_sse(t, y, l.exp(), j as f64 / 50.0);
            if v < start.2 {
                start = (l, logit(j as f64 / 50.0), v);
            }
        }
    }
    if !start.2.is_finite() {
        return None;
    }
    let (l, k) = (start.0, start.1);
    let simplex = vec![vec![l, k], vec![l + 0.05, k], vec![l, k + 0.1]];
    let solver = NelderMead::new(simplex).with_sd_tolerance(1e-12).ok()?;
    let res = Executor::new(Sse(t, y), solver)
        .configure(|c| c.max_iters(400))
        .run()
        .ok()?;
    let q = res.state().get_best_param()?.clone();
    Some((q[0].exp(), 1.0 / (1.0 + (-q[1]).exp())))
}
