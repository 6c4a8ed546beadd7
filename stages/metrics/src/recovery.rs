//! Recovery of known truth: each estimate an analysis makes beside the value
//! the virtual lab's twin knows, its relative error, and whether its 95 %
//! interval covers the truth. A systematic error here is an analysis bug
//! until shown otherwise.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

/// A true value the twin knows.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Known {
    pub experiment: String,
    pub quantity: String,
    pub trial: String,
    pub truth: f64,
}

/// An analysis's estimate of a known value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Guess {
    pub experiment: String,
    pub quantity: String,
    pub trial: String,
    pub estimate: f64,
    pub ci_low: Option<f64>,
    pub ci_high: Option<f64>,
}

/// One row of `recovery.csv`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Recovered {
    pub experiment: String,
    pub quantity: String,
    pub trial: String,
    pub truth: f64,
    pub estimate: f64,
    pub ci_low: Option<f64>,
    pub ci_high: Option<f64>,
}

impl Recovered {
    /// (estimate − truth) / |truth|; `None` when the truth is 0 or either is not finite.
    pub fn relative_error(&self) -> Option<f64> {
        let e = (self.estimate - self.truth) / self.truth.abs();
        (self.truth != 0.0 && e.is_finite()).then_some(e)
    }
    /// Whether the interval covers the truth; `None` without an interval.
    pub fn covered(&self) -> Option<bool> {
        match (self.ci_low, self.ci_high) {
            (Some(lo), Some(hi)) if lo.is_finite() && hi.is_finite() => {
                Some(lo <= self.truth && self.truth <= hi)
            }
            _ => None,
        }
    }
}

/// Pairs every estimate with its truth (by experiment, quantity and trial).
/// Estimates without a truth, and truths without an estimate, are returned
/// apart so that a renamed quantity cannot drop out unnoticed.
pub fn pair(known: &[Known], guesses: &[Guess]) -> (Vec<Recovered>, Vec<Guess>, Vec<Known>) {
    let key = |e: &str, q: &str, t: &str| (e.to_string(), q.to_string(), t.to_string());
    let mut truth: BTreeMap<(String, String, String), &Known> = known
        .iter()
        .map(|k| (key(&k.experiment, &k.quantity, &k.trial), k))
        .collect();
    let mut rows = Vec::new();
    let mut orphans = Vec::new();
    for g in guesses {
        match truth.remove(&key(&g.experiment, &g.quantity, &g.trial)) {
            Some(k) => rows.push(Recovered {
                experiment: g.experiment.clone(),
                quantity: g.quantity.clone(),
                trial: g.trial.clone(),
                truth: k.truth,
                estimate: g.estimate,
                ci_low: g.ci_low,
                ci_high: g.ci_high,
            }),
            None => orphans.push(g.clone()),
        }
    }
    rows.sort_by(|a, b| {
        (&a.experiment, &a.quantity, &a.trial).cmp(&(&b.experiment, &b.quantity, &b.trial))
    });
    (rows, orphans, truth.into_values().cloned().collect())
}

/// Recovery of one experiment or one quantity.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    pub rows: usize,
    /// Median of |relative error| over rows with a non-zero truth.
    pub median_abs_rel_error: f64,
    /// Median relative error (signed: the bias).
    pub median_rel_error: f64,
    /// Rows with an interval, and how many of those cover the truth.
    pub with_interval: usize,
    pub covered: usize,
}

impl Summary {
    pub fn coverage(&self) -> Option<f64> {
        (self.with_interval > 0).then(|| self.covered as f64 / self.with_interval as f64)
    }
}

/// Median of a sample (mean of the middle two for an even count); NaN when empty.
pub fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

pub fn summarise<'a>(rows: impl IntoIterator<Item = &'a Recovered>) -> Summary {
    let rows: Vec<&Recovered> = rows.into_iter().collect();
    let errors: Vec<f64> = rows.iter().filter_map(|r| r.relative_error()).collect();
    let covers: Vec<bool> = rows.iter().filter_map(|r| r.covered()).collect();
    Summary {
        rows: rows.len(),
        median_abs_rel_error: median(errors.iter().map(|e| e.abs()).collect()),
        median_rel_error: median(errors),
        with_interval: covers.len(),
        covered: covers.iter().filter(|&&c| c).count(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn k(q: &str, t: &str, v: f64) -> Known {
        Known {
            experiment: "e".into(),
            quantity: q.into(),
            trial: t.into(),
            truth: v,
        }
    }
    fn g(q: &str, t: &str, v: f64, ci: Option<(f64, f64)>) -> Guess {
        Guess {
            experiment: "e".into(),
            quantity: q.into(),
            trial: t.into(),
            estimate: v,
            ci_low: ci.map(|c| c.0),
            ci_high: ci.map(|c| c.1),
        }
    }

    #[test]
    fn pairs_by_key_and_keeps_orphans_on_both_sides() {
        let known = [k("f", "a", 2.0), k("f", "b", 4.0), k("q", "a", 1.0)];
        let guesses = [
            g("f", "b", 5.0, Some((4.5, 5.5))),
            g("f", "a", 2.2, Some((1.9, 2.5))),
            g("f", "c", 1.0, None),
        ];
        let (rows, orphans, unmatched) = pair(&known, &guesses);
        assert_eq!(rows.len(), 2);
        assert_eq!(rows[0].trial, "a");
        assert!((rows[0].relative_error().unwrap() - 0.1).abs() < 1e-12);
        assert_eq!(rows[0].covered(), Some(true));
        assert_eq!(rows[1].covered(), Some(false));
        assert_eq!(orphans.len(), 1);
        assert_eq!(unmatched, vec![k("q", "a", 1.0)]);
        let s = summarise(&rows);
        assert_eq!((s.rows, s.with_interval, s.covered), (2, 2, 1));
        assert!((s.median_abs_rel_error - 0.175).abs() < 1e-12);
        assert_eq!(s.coverage(), Some(0.5));
    }

    #[test]
    fn zero_truth_has_no_relative_error_and_no_interval_no_coverage() {
        let (rows, _, _) = pair(&[k("x", "a", 0.0)], &[g("x", "a", 0.1, None)]);
        assert_eq!(rows[0].relative_error(), None);
        assert_eq!(rows[0].covered(), None);
        let s = summarise(&rows);
        assert!(s.median_abs_rel_error.is_nan());
        assert_eq!(s.coverage(), None);
    }

    #[test]
    fn median_of_odd_even_and_empty() {
        assert_eq!(median(vec![3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(vec![4.0, 1.0, 2.0, 3.0]), 2.5);
        assert!(median(vec![]).is_nan());
    }
}
