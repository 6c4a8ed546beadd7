//! The spread of one quantity over an ensemble of seeds: mean, standard
//! deviation and the 5 % and 95 % quantiles, so a reader can tell a result of
//! the physics from one seed's noise.

use serde::Serialize;

/// Summary of a sample; NaN fields for an empty sample (and `sd` for one value).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Spread {
    pub n: usize,
    pub mean: f64,
    /// Sample standard deviation (n − 1 in the denominator).
    pub sd: f64,
    pub q05: f64,
    pub q95: f64,
}

/// The `p` quantile by linear interpolation between order statistics
/// (Hyndman & Fan type 7, the default of R's `quantile` and NumPy).
pub fn quantile(sorted: &[f64], p: f64) -> f64 {
    match sorted.len() {
        0 => f64::NAN,
        n => {
            let h = (n - 1) as f64 * p.clamp(0.0, 1.0);
            let (lo, hi) = (h.floor() as usize, h.ceil() as usize);
            sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo])
        }
    }
}

/// The spread of the finite values of `values` (NaN ones are not counted).
pub fn spread(values: &[f64]) -> Spread {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    v.sort_by(f64::total_cmp);
    let n = v.len();
    let mean = v.iter().sum::<f64>() / n as f64;
    let sd = if n > 1 {
        (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
    } else {
        f64::NAN
    };
    Spread {
        n,
        mean,
        sd,
        q05: quantile(&v, 0.05),
        q95: quantile(&v, 0.95),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_to_ten_has_the_textbook_spread() {
        let v: Vec<f64> = (1..=10).map(f64::from).collect();
        let s = spread(&v);
        assert_eq!(s.n, 10);
        assert_eq!(s.mean, 5.5);
        // sqrt(Σ(x − 5.5)² / 9) = sqrt(82.5 / 9)
        assert!((s.sd - (82.5f64 / 9.0).sqrt()).abs() < 1e-15);
        // type 7: h = 9 p, so 1 + 0.45 and 1 + 8.55 (numpy.quantile)
        assert!((s.q05 - 1.45).abs() < 1e-12);
        assert!((s.q95 - 9.55).abs() < 1e-12);
    }

    #[test]
    fn order_does_not_matter_and_nan_is_left_out() {
        let a = spread(&[3.0, 1.0, f64::NAN, 2.0]);
        let b = spread(&[1.0, 2.0, 3.0]);
        assert_eq!(a, b);
        assert_eq!(a.q05, 1.1);
        assert!(spread(&[4.0]).sd.is_nan());
        assert_eq!(spread(&[4.0]).q95, 4.0);
        assert!(spread(&[]).mean.is_nan());
    }
}
