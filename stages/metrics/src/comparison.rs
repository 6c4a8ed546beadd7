//! Comparing two estimates of the same quantities — simulation against
//! experiment (Fig 1.6b–c), a closed form against measurement (Fig 1.6a) —
//! and summarising repeated measurements per group (Table 2.3, Fig B.1).

use serde::Serialize;

use crate::MetricError;
use crate::damping::{Spread, spread};

/// Paired differences `predicted − measured` over the pairs where both are
/// finite (and the measured value is non-zero for the relative ones).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Paired {
    /// Pairs used.
    pub n: usize,
    /// √(mean (p − m)²).
    pub rmse: f64,
    /// Mean of (p − m)/m.
    pub mean_relative: f64,
    /// Largest (p − m)/m: the largest over-prediction (negative if every
    /// prediction is low).
    pub max_relative: f64,
    /// Smallest (p − m)/m.
    pub min_relative: f64,
    /// 1 − Σ(p − m)²/Σ(m − m̄)²: agreement with the identity line p = m.
    pub r_squared_identity: f64,
}

/// Compare `predicted` with `measured` pair by pair.
pub fn paired(measured: &[f64], predicted: &[f64]) -> Result<Paired, MetricError> {
    crate::check_len(measured.len(), predicted.len())?;
    let pairs: Vec<(f64, f64)> = measured
        .iter()
        .zip(predicted)
        .filter(|(m, p)| m.is_finite() && p.is_finite())
        .map(|(m, p)| (*m, *p))
        .collect();
    if pairs.is_empty() {
        return Err(MetricError::TooFewPoints { needed: 1, got: 0 });
    }
    let n = pairs.len() as f64;
    let sse: f64 = pairs.iter().map(|(m, p)| (p - m).powi(2)).sum();
    let mean_m = pairs.iter().map(|(m, _)| m).sum::<f64>() / n;
    let sst: f64 = pairs.iter().map(|(m, _)| (m - mean_m).powi(2)).sum();
    let rel: Vec<f64> = pairs
        .iter()
        .filter(|(m, _)| *m != 0.0)
        .map(|(m, p)| (p - m) / m)
        .collect();
    let (lo, hi) = rel
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &r| {
            (a.min(r), b.max(r))
        });
    Ok(Paired {
        n: pairs.len(),
        rmse: (sse / n).sqrt(),
        mean_relative: if rel.is_empty() {
            f64::NAN
        } else {
            rel.iter().sum::<f64>() / rel.len() as f64
        },
        max_relative: if rel.is_empty() { f64::NAN } else { hi },
        min_relative: if rel.is_empty() { f64::NAN } else { lo },
        r_squared_identity: if sst > 0.0 { 1.0 - sse / sst } else { f64::NAN },
    })
}

/// One group of repeated measurements.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Group {
    pub key: f64,
    pub values: Spread,
}

/// Mean ± sample SD of the finite `values` of each distinct `key`, keys in
/// ascending order (groups with no finite value are left out).
pub fn group_spread(keys: &[f64], values: &[f64]) -> Result<Vec<Group>, MetricError> {
    crate::check_len(keys.len(), values.len())?;
    let mut distinct: Vec<f64> = keys.iter().copied().filter(|k| k.is_finite()).collect();
    distinct.sort_by(|a, b| a.total_cmp(b));
    distinct.dedup();
    Ok(distinct
        .into_iter()
        .filter_map(|k| {
            let v: Vec<f64> = keys
                .iter()
                .zip(values)
                .filter(|(kk, v)| **kk == k && v.is_finite())
                .map(|(_, v)| *v)
                .collect();
            (!v.is_empty()).then(|| Group {
                key: k,
                values: spread(&v),
            })
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paired_known_values() {
        let m = [1.0, 2.0, 4.0, f64::NAN];
        let p = [1.1, 2.0, 3.0, 5.0];
        let r = paired(&m, &p).unwrap();
        assert_eq!(r.n, 3);
        assert!((r.max_relative - 0.1).abs() < 1e-12);
        assert!((r.min_relative + 0.25).abs() < 1e-12);
        assert!((r.mean_relative - (0.1 + 0.0 - 0.25) / 3.0).abs() < 1e-12);
        assert!((r.rmse - ((0.01 + 1.0) / 3.0f64).sqrt()).abs() < 1e-12);
    }

    #[test]
    fn identical_predictions_are_perfect() {
        let m = [1.0, 2.0, 3.0];
        let r = paired(&m, &m).unwrap();
        assert_eq!(r.rmse, 0.0);
        assert_eq!(r.max_relative, 0.0);
        assert_eq!(r.r_squared_identity, 1.0);
    }

    #[test]
    fn paired_rejects_empty_and_mismatched() {
        assert!(paired(&[f64::NAN], &[1.0]).is_err());
        assert!(paired(&[1.0, 2.0], &[1.0]).is_err());
    }

    #[test]
    fn groups_mean_and_sample_sd() {
        let k = [2.0, 1.0, 2.0, 1.0, 3.0];
        let v = [4.0, 1.0, 6.0, 3.0, f64::NAN];
        let g = group_spread(&k, &v).unwrap();
        assert_eq!(g.len(), 2);
        assert_eq!(g[0].key, 1.0);
        assert!((g[0].values.mean - 2.0).abs() < 1e-12);
        assert!((g[0].values.sd - 2f64.sqrt()).abs() < 1e-12);
        assert!((g[1].values.mean - 5.0).abs() < 1e-12);
        assert_eq!(g[1].values.n, 2);
    }
}
