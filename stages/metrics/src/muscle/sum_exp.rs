//! The sum of exponentials of Eq D.1 (= Eq C.1) fitted to a muscle's
//! response after a stretch, and the dSA magnitude of a fitted response.
//! Parameters `[K2, r2, K3, r3, K4, r4, c]`; r4 is fitted as κ r3 so that κ
//! can be bounded (§C.1.2).

use serde::Serialize;
use springwing_signal::curve_fit::{Bound, CurveFit, curve_fit};
use springwing_signal::fits::Estimate;

use super::slow_rate;
use crate::MetricError;

/// Eq D.1 / C.1: `K2 e^(−r2 t) + K3 (1 − e^(−r3 t)) + K4 e^(−r4 t) + c`.
pub fn sum_of_exponentials(t: f64, p: &[f64; 7]) -> f64 {
    let [k2, r2, k3, r3, k4, r4, c] = *p;
    k2 * (-r2 * t).exp() + k3 * (1.0 - (-r3 * t).exp()) + k4 * (-r4 * t).exp() + c
}

/// Options of the Eq D.1 / C.1 fit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SumExpOptions {
    /// Fit the phase-2 term (the waterbug curve of App C has K2 = 0).
    pub phase2: bool,
    /// Upper bound of κ = r4/r3 (§C.1.2: 0.5); 1 keeps r4 < r3 only.
    pub kappa_max: f64,
    /// Bound c below the last data point (§C.1.2).
    pub c_below_last: bool,
}

impl Default for SumExpOptions {
    fn default() -> Self {
        Self {
            phase2: true,
            kappa_max: 1.0,
            c_below_last: false,
        }
    }
}

/// A fitted Eq D.1 / C.1 with CIs; `r4` and its interval by the delta method
/// from (r3, κ).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SumExpFit {
    /// `[K2, r2, K3, r3, K4, r4, c]`.
    pub params: [Estimate; 7],
    pub kappa: Estimate,
    pub r_squared: f64,
    pub rmse: f64,
    pub at_bound: bool,
}

impl SumExpFit {
    pub fn values(&self) -> [f64; 7] {
        std::array::from_fn(|i| self.params[i].value)
    }
    pub fn eval(&self, t: f64) -> f64 {
        sum_of_exponentials(t, &self.values())
    }
}

const NAN_EST: Estimate = Estimate {
    value: 0.0,
    se: f64::NAN,
    ci95: [f64::NAN, f64::NAN],
};

/// Bounded fit of Eq D.1 / C.1 to `(t, y)` (t from the end of the stretch),
/// several starts derived from the data, the best kept.
pub fn fit_sum_of_exponentials(
    t: &[f64],
    y: &[f64],
    o: &SumExpOptions,
) -> Result<SumExpFit, MetricError> {
    crate::check_len(t.len(), y.len())?;
    if t.len() < 12 {
        return Err(MetricError::TooFewPoints {
            needed: 12,
            got: t.len(),
        });
    }
    let last = *y.last().unwrap();
    let imin = (0..y.len() / 2)
        .min_by(|&a, &b| y[a].total_cmp(&y[b]))
        .unwrap();
    let ipk = (imin..y.len())
        .max_by(|&a, &b| y[a].total_cmp(&y[b]))
        .unwrap();
    let span = (t[t.len() - 1] - t[0]).max(1e-9);
    let rise = (t[ipk] - t[imin]).max(span / 50.0);
    let c_hi = if o.c_below_last {
        last.max(0.0)
    } else {
        f64::INFINITY
    };
    let with2 = o.phase2;
    // Parameter vector: [K2, r2, K3, r3, K4, κ, c] (phase-2 pair dropped if not fitted).
    let model = move |x: f64, q: &[f64]| {
        let (k2, r2, rest) = if with2 {
            (q[0], q[1], &q[2..])
        } else {
            (0.0, 0.0, q)
        };
        sum_of_exponentials(
            x,
            &[
                k2,
                r2,
                rest[0],
                rest[1],
                rest[2],
                rest[3] * rest[1],
                rest[4],
            ],
        )
    };
    let mut bounds = vec![
        Bound::positive(),
        Bound::positive(),
        Bound::positive(),
        Bound::between(0.0, o.kappa_max),
        Bound::between(0.0, c_hi.max(1e-12)),
    ];
    if with2 {
        bounds.splice(0..0, [Bound::positive(), Bound::positive()]);
    }
    let grid = start_grid(t, y, o, c_hi, rise);
    let mut best: Option<CurveFit> = None;
    for (_, g) in grid.iter().take(4) {
        let [k2, r2, k3, r3, k4, kap, c] = *g;
        let floor = 1e-9 * (1.0 + k3.abs() + k4.abs());
        let mut p0 = vec![k3.max(floor), r3, k4.max(floor), kap, c.max(0.0)];
        if with2 {
            p0.splice(0..0, [k2.max(floor), r2]);
        }
        if let Ok(f) = curve_fit(&model, t, y, &p0, &bounds) {
            if best.as_ref().is_none_or(|b| f.gof.sse < b.gof.sse) {
                best = Some(f);
            }
        }
    }
    let f =
        best.ok_or_else(|| MetricError::Invalid("Eq D.1 fit failed from every start".into()))?;
    fitted(&f, with2, t.len())
}

/// Starting points of the fit, best first: a grid over the rates (r3, κ,
/// λ = r2/r3) around the response's rise time, with the linear coefficients
/// (K2, K3, K4, c) by least squares at each grid point (variable
/// projection); each start is `(sse, [K2, r2, K3, r3, K4, κ, c])`.
fn start_grid(
    t: &[f64],
    y: &[f64],
    o: &SumExpOptions,
    c_hi: f64,
    rise: f64,
) -> Vec<(f64, [f64; 7])> {
    let with2 = o.phase2;
    let mut grid: Vec<(f64, [f64; 7])> = Vec::new();
    let lambdas: &[f64] = if with2 { &[3.0, 10.0, 30.0] } else { &[0.0] };
    for i in 0..16 {
        let r3 = (0.5 / rise) * 10f64.powf(i as f64 * 2.0 / 15.0 - 0.5);
        for &kap in &[0.05, 0.1, 0.2, 0.3, 0.45, 0.6, 0.8, 0.95] {
            if kap >= o.kappa_max {
                continue;
            }
            for &lam in lambdas {
                let (r2, r4) = (lam * r3, kap * r3);
                let c3: Vec<f64> = t.iter().map(|&x| 1.0 - (-r3 * x).exp()).collect();
                let c4: Vec<f64> = t.iter().map(|&x| (-r4 * x).exp()).collect();
                let c2: Vec<f64> = t.iter().map(|&x| (-r2 * x).exp()).collect();
                let ones = vec![1.0; t.len()];
                let cols: Vec<&[f64]> = if with2 {
                    vec![&c2, &c3, &c4, &ones]
                } else {
                    vec![&c3, &c4, &ones]
                };
                let Ok((est, gof)) = springwing_signal::fits::regress(&cols, y) else {
                    continue;
                };
                let v: Vec<f64> = est.iter().map(|e| e.value.max(0.0)).collect();
                let (k2, k3, k4, c) = if with2 {
                    (v[0], v[1], v[2], v[3])
                } else {
                    (0.0, v[0], v[1], v[2])
                };
                grid.push((
                    gof.sse,
                    [k2, r2, k3, r3, k4, kap, c.min(0.99 * c_hi.max(1e-12))],
                ));
            }
        }
    }
    grid.sort_by(|a, b| a.0.total_cmp(&b.0));
    grid
}

/// The fitted Eq D.1 from the bounded fit of `[K2, r2,] K3, r3, K4, κ, c` to
/// `n` points: r4 = κ r3 with its standard error by the delta method.
fn fitted(f: &CurveFit, with2: bool, n: usize) -> Result<SumExpFit, MetricError> {
    let off = if with2 { 2 } else { 0 };
    let est = &f.params;
    let (r3, kap) = (est[off + 1], est[off + 3]);
    let r4 = slow_rate(f, (off + 1, off + 3), n - est.len())?;
    let (k2, r2) = if with2 {
        (est[0], est[1])
    } else {
        (NAN_EST, NAN_EST)
    };
    Ok(SumExpFit {
        params: [k2, r2, est[off], r3, est[off + 2], r4, est[off + 4]],
        kappa: kap,
        r_squared: f.gof.r_squared,
        rmse: f.gof.rmse,
        at_bound: f.at_bound.iter().any(|&b| b),
    })
}

/// dSA magnitude of an Eq D.1 response (t from the end of the stretch), as
/// F_a is measured: from the lowest value of its initial fall to the
/// highest value after it (dense sampling over ten slowest time constants).
pub fn dsa_magnitude(p: &[f64; 7]) -> f64 {
    let slowest = [p[1], p[3], p[5]]
        .into_iter()
        .filter(|r| *r > 0.0)
        .fold(f64::INFINITY, f64::min);
    // the delayed rise peaks within a few 1/r3 (unless κ is absurdly small)
    let t_end = (10.0 / slowest).min(50.0 / p[3].max(1e-9));
    let n = 20_000;
    let (mut lo, mut hi, mut falling) = (f64::INFINITY, f64::NEG_INFINITY, true);
    let mut prev = sum_of_exponentials(0.0, p);
    for i in 0..=n {
        let v = sum_of_exponentials(t_end * i as f64 / n as f64, p);
        if falling && i > 0 && v > prev {
            falling = false;
        }
        if falling {
            lo = lo.min(v);
        } else {
            hi = hi.max(v);
        }
        prev = v;
    }
    (hi.max(lo) - lo).max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::muscle::tests::noise;

    #[test]
    fn eq_d1_fit_recovers_known_parameters() {
        let truth = [0.3, 600.0, 0.5, 120.0, 0.5, 20.0, 0.6];
        let t: Vec<f64> = (0..1500).map(|i| i as f64 * 1e-4).collect();
        let y: Vec<f64> = t
            .iter()
            .enumerate()
            .map(|(i, &s)| sum_of_exponentials(s, &truth) + 0.002 * noise(i))
            .collect();
        let f = fit_sum_of_exponentials(&t, &y, &SumExpOptions::default()).unwrap();
        assert!(f.r_squared > 0.999, "{f:?}");
        let r3 = f.params[3];
        assert!((r3.value - 120.0).abs() < 10.0, "{r3:?}");
        assert!(r3.ci95[0] < 120.0 && 120.0 < r3.ci95[1], "{r3:?}");
        assert!((f.params[5].value - 20.0).abs() < 4.0, "{:?}", f.params[5]);
    }

    #[test]
    fn eq_c1_without_phase_two_and_with_kappa_bound() {
        let truth = [0.0, 0.0, 1.0, 50.0, 0.8, 10.0, 0.2];
        let t: Vec<f64> = (0..400).map(|i| i as f64 * 5e-4).collect();
        let y: Vec<f64> = t
            .iter()
            .enumerate()
            .map(|(i, &s)| sum_of_exponentials(s, &truth) + 0.001 * noise(i))
            .collect();
        let o = SumExpOptions {
            phase2: false,
            kappa_max: 0.5,
            c_below_last: true,
        };
        let f = fit_sum_of_exponentials(&t, &y, &o).unwrap();
        assert!(f.kappa.value <= 0.5 && f.params[6].value <= *y.last().unwrap());
        assert!((f.params[3].value - 50.0).abs() < 5.0, "{f:?}");
        assert!(f.params[0].se.is_nan());
    }
}
