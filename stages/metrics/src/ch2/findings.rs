//! The qualitative findings of Chapter 2's experiments (Figs 2.4–2.6, B.1),
//! as the thesis states them, and the tests that decide on a run's data
//! whether each holds. Vague words get one stated criterion each (in the
//! test's detail): "linearly" is a positive slope whose 95 % interval
//! excludes zero with R² ≥ [`LINEAR_R2`]; "roughly aligned" is an arrow slope
//! within a factor [`ALIGNED_FACTOR`] of the trendline's; "regardless of N"
//! is a slope against N whose 95 % interval contains zero; "falls with N" is
//! a Spearman rank correlation that is negative at the 5 % level.

use serde::Serialize;
use springwing_signal::fits::{linear_fit, t_quantile};

use crate::MetricError;
use crate::comparison::group_spread;

/// A finding of the thesis: where it is shown and stated, and its words.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Claim {
    pub figure: &'static str,
    pub finding: &'static str,
    pub place: &'static str,
}

/// A claim tested on this run's data.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Tested {
    pub claim: Claim,
    pub holds: bool,
    /// The numbers the test looked at, and its criterion.
    pub detail: String,
    /// The thesis's own fit or model where that fails the claim too.
    pub contradicted_by: Option<String>,
}

/// R² above which a straight line counts as "linear".
pub const LINEAR_R2: f64 = 0.9;
/// "Roughly aligned": the arrow's slope within this factor of the trend's.
pub const ALIGNED_FACTOR: f64 = 2.0;
/// "Very close to sinusoidal": a normalised sine-fit error at most this.
pub const NEAR_SINUSOIDAL: f64 = 0.02;
/// "A small amount of spread": a coefficient of variation at most this (%).
pub const SMALL_SPREAD_CV: f64 = 10.0;

pub const START_LINEAR: Claim = Claim {
    figure: "Figure 2.4b",
    finding: "The measured time (in wing strokes) to full amplitude at start-up increases linearly with N",
    place: "§2.4.1, Fig 2.4 caption",
};
pub const START_STROKES: Claim = Claim {
    figure: "Figure 2.4b",
    finding: "Configurations with N = 1 or 2 are at full amplitude within a single wingstroke, whereas N = 8 − 10 systems take four or more wingstrokes",
    place: "§2.4.1",
};
pub const STEP_LINEAR: Claim = Claim {
    figure: "Figure 2.4c",
    finding: "The response time after a step increase in input also has a clear linear relationship with N",
    place: "§2.4.1",
};
pub const STEP_LOWER_N: Claim = Claim {
    figure: "Figure 2.4c",
    finding: "The effective value for N is less than prescribed after the step due to an increase in flapping amplitude",
    place: "Fig 2.4 caption, §2.4.1",
};
pub const ARROWS_DOWN: Claim = Claim {
    figure: "Figure 2.6",
    finding: "Amplitude increases due to a step increase in input amplitude lead to commensurate decreases in N and transient time",
    place: "Fig 2.6 caption, §2.5.1",
};
pub const ARROWS_ALIGNED: Claim = Claim {
    figure: "Figure 2.6",
    finding: "The arrows are all roughly aligned with the trendline",
    place: "Fig 2.6 caption, §2.5.1",
};
pub const ARROWS_LONGER: Claim = Claim {
    figure: "Figure 2.6",
    finding: "The length of the arrow is greater for larger starting values of N",
    place: "§2.5.1",
};
pub const NO_FLOW_SINUSOIDAL: Claim = Claim {
    figure: "Figure 2.5b",
    finding: "When there is no flow across the wing, wingstrokes are very close to sinusoidal regardless of N",
    place: "§2.4.2",
};
pub const FLOW_ERROR_FALLS: Claim = Claim {
    figure: "Figure 2.5c",
    finding: "Increasing N results in more sinusoidal flapping kinematics in the presence of perturbations: the error at low N is much higher than at high N",
    place: "§2.4.2",
};
pub const AMPLITUDE_REDUCED: Claim = Claim {
    figure: "Figure 2.5d",
    finding: "With the flow on, the flapping amplitude is reduced",
    place: "§2.4.2, Fig 2.5d caption",
};
pub const REDUCTION_REGARDLESS: Claim = Claim {
    figure: "Figure 2.5d",
    finding: "The amplitude was consistently reduced regardless of N",
    place: "§2.4.2",
};
pub const SMALL_SPREAD: Claim = Claim {
    figure: "Figure B.1",
    finding: "There is a small amount of spread both vertically and horizontally for each value of N",
    place: "§2.4.1, App B",
};

fn tested(claim: Claim, holds: bool, detail: String) -> Tested {
    Tested {
        claim,
        holds,
        detail,
        contradicted_by: None,
    }
}

/// The thesis's start-up fit (§2.4.1, Fig 2.4b): t̂95 = 0.486 N − 0.243.
pub fn thesis_start_fit(n: f64) -> f64 {
    0.486 * n - 0.243
}

/// Whether mean t̂95 at the goals 1, 2 is at most one stroke and at the
/// goals 8–10 at least four (the claim of [`START_STROKES`]).
fn strokes_claim_holds(fast: &[f64], slow: &[f64]) -> bool {
    fast.iter().all(|&t| t <= 1.0) && slow.iter().all(|&t| t >= 4.0)
}

/// "Increases linearly with N": slope > 0 with its 95 % interval above zero,
/// and R² ≥ [`LINEAR_R2`].
pub fn increases_linearly(claim: Claim, n: &[f64], t95: &[f64]) -> Result<Tested, MetricError> {
    let f = linear_fit(n, t95)?;
    let holds = f.slope.ci95[0] > 0.0 && f.gof.r_squared >= LINEAR_R2;
    Ok(tested(
        claim,
        holds,
        format!(
            "t̂95 = {:.3} N {:+.3} over {} trials, slope 95 % CI [{:.3}, {:.3}], R² = {:.3} (criterion: interval above 0 and R² ≥ {LINEAR_R2})",
            f.slope.value,
            f.intercept.value,
            n.len(),
            f.slope.ci95[0],
            f.slope.ci95[1],
            f.gof.r_squared
        ),
    ))
}

/// Mean t̂95 of the goals 1, 2 at most one stroke and of the goals 8–10 at
/// least four; `None` unless the run has every one of those goals.
pub fn strokes_to_full_amplitude(
    goals: &[f64],
    t95: &[f64],
) -> Result<Option<Tested>, MetricError> {
    let g = group_spread(goals, t95)?;
    let mean = |k: f64| g.iter().find(|x| x.key == k).map(|x| x.values.mean);
    let (fast, slow): (Option<Vec<f64>>, Option<Vec<f64>>) = (
        [1.0, 2.0].iter().map(|&k| mean(k)).collect(),
        [8.0, 9.0, 10.0].iter().map(|&k| mean(k)).collect(),
    );
    let (Some(fast), Some(slow)) = (fast, slow) else {
        return Ok(None);
    };
    let holds = strokes_claim_holds(&fast, &slow);
    // the same claim on the thesis's own fit line
    let on_fit = |k: &[f64]| k.iter().map(|&n| thesis_start_fit(n)).collect::<Vec<_>>();
    let (fit_fast, fit_slow) = (on_fit(&[1.0, 2.0]), on_fit(&[8.0, 9.0, 10.0]));
    let fit_holds = strokes_claim_holds(&fit_fast, &fit_slow);
    let list = |v: &[f64]| {
        v.iter()
            .map(|t| format!("{t:.2}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let mut t = tested(
        START_STROKES,
        holds,
        format!(
            "mean t̂95 at goal N = 1, 2: {} strokes (criterion ≤ 1); at N = 8, 9, 10: {} strokes (criterion ≥ 4). The thesis's own fit 0.486 N − 0.243 gives {} and {} strokes",
            list(&fast),
            list(&slow),
            list(&fit_fast),
            list(&fit_slow)
        ),
    );
    if !holds && !fit_holds {
        t.contradicted_by = Some(format!(
            "the thesis's start-up fit t̂95 = 0.486 N − 0.243 (§2.4.1): {} strokes at N = 8, 9, 10",
            list(&fit_slow)
        ));
    }
    Ok(Some(t))
}

/// Every trial's N after the step below its N before it.
pub fn step_lowers_n(n_start: &[f64], n_step: &[f64]) -> Result<Tested, MetricError> {
    crate::check_len(n_start.len(), n_step.len())?;
    let below = n_start.iter().zip(n_step).filter(|(a, b)| b < a).count();
    let ratio: Vec<f64> = n_start.iter().zip(n_step).map(|(a, b)| b / a).collect();
    let (lo, hi) = min_max(&ratio);
    Ok(tested(
        STEP_LOWER_N,
        below == n_start.len() && !n_start.is_empty(),
        format!(
            "N after the step is below N before it in {below} of {} trials (N_step/N_start from {lo:.3} to {hi:.3})",
            n_start.len()
        ),
    ))
}

fn min_max(v: &[f64]) -> (f64, f64) {
    v.iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| {
            (lo.min(x), hi.max(x))
        })
}

/// One trial's move in the (N, t̂95) plane after the input step.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Arrow {
    pub from: (f64, f64),
    pub to: (f64, f64),
}

impl Arrow {
    pub fn dn(&self) -> f64 {
        self.to.0 - self.from.0
    }
    pub fn dt(&self) -> f64 {
        self.to.1 - self.from.1
    }
    pub fn slope(&self) -> f64 {
        self.dt() / self.dn()
    }
    pub fn length(&self) -> f64 {
        self.dn().hypot(self.dt())
    }
}

/// The Fig 2.6 findings: arrows point to lower N and lower t̂95; each is
/// roughly aligned with `trend_slope` (the start-up fit of Fig 2.4b); and
/// longer for larger starting N.
pub fn arrow_findings(arrows: &[Arrow], trend_slope: f64) -> Result<Vec<Tested>, MetricError> {
    let n = arrows.len();
    let down = arrows
        .iter()
        .filter(|a| a.dn() < 0.0 && a.dt() < 0.0)
        .count();
    let ratios: Vec<f64> = arrows.iter().map(|a| a.slope() / trend_slope).collect();
    let aligned = ratios
        .iter()
        .filter(|r| **r >= 1.0 / ALIGNED_FACTOR && **r <= ALIGNED_FACTOR)
        .count();
    let (lo, hi) = min_max(&ratios);
    let starts: Vec<f64> = arrows.iter().map(|a| a.from.0).collect();
    let lengths: Vec<f64> = arrows.iter().map(Arrow::length).collect();
    let len_fit = linear_fit(&starts, &lengths)?;
    Ok(vec![
        tested(
            ARROWS_DOWN,
            n > 0 && down == n,
            format!("{down} of {n} arrows point to lower N and lower t̂95"),
        ),
        tested(
            ARROWS_ALIGNED,
            n > 0 && aligned == n && trend_slope > 0.0,
            format!(
                "{aligned} of {n} arrows have a slope within a factor {ALIGNED_FACTOR} of the start-up trendline's {trend_slope:.3} (arrow slope / trend slope from {lo:.2} to {hi:.2})"
            ),
        ),
        tested(
            ARROWS_LONGER,
            len_fit.slope.ci95[0] > 0.0,
            format!(
                "arrow length against starting N: slope {:.3} per unit N, 95 % CI [{:.3}, {:.3}] (criterion: interval above 0)",
                len_fit.slope.value, len_fit.slope.ci95[0], len_fit.slope.ci95[1]
            ),
        ),
    ])
}

/// Ranks (1-based, ties averaged).
fn ranks(v: &[f64]) -> Vec<f64> {
    let mut idx: Vec<usize> = (0..v.len()).collect();
    idx.sort_by(|&a, &b| v[a].total_cmp(&v[b]));
    let mut r = vec![0.0; v.len()];
    let mut i = 0;
    while i < idx.len() {
        let mut j = i;
        while j + 1 < idx.len() && v[idx[j + 1]] == v[idx[i]] {
            j += 1;
        }
        for &k in &idx[i..=j] {
            r[k] = 0.5 * (i + j) as f64 + 1.0;
        }
        i = j + 1;
    }
    r
}

/// Spearman's rank correlation and whether it differs from zero at the 5 %
/// level (two-sided, t approximation with n − 2 degrees of freedom).
pub fn spearman(x: &[f64], y: &[f64]) -> Result<(f64, bool), MetricError> {
    crate::check_len(x.len(), y.len())?;
    if x.len() < 4 {
        return Err(MetricError::TooFewPoints {
            needed: 4,
            got: x.len(),
        });
    }
    let (rx, ry) = (ranks(x), ranks(y));
    let m = (x.len() + 1) as f64 / 2.0;
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for (a, b) in rx.iter().zip(&ry) {
        sxy += (a - m) * (b - m);
        sxx += (a - m).powi(2);
        syy += (b - m).powi(2);
    }
    let rho = sxy / (sxx * syy).sqrt();
    let dof = x.len() - 2;
    let t = rho * (dof as f64 / (1.0 - rho * rho).max(1e-300)).sqrt();
    Ok((rho, t.abs() > t_quantile(0.95, dof)?))
}

/// The Fig 2.5 findings from each configuration's N (pump off), sine-fit
/// errors without and with flow, and amplitude ratio.
pub fn crossflow_findings(
    n: &[f64],
    error_off: &[f64],
    error_on: &[f64],
    relative_amplitude: &[f64],
) -> Result<Vec<Tested>, MetricError> {
    crate::check_len(n.len(), error_off.len())?;
    crate::check_len(n.len(), error_on.len())?;
    let (_, worst_off) = min_max(error_off);
    let (rho, significant) = spearman(n, error_on)?;
    let reduced = relative_amplitude.iter().filter(|r| **r < 1.0).count();
    let trend = linear_fit(n, relative_amplitude)?;
    let k = n.len();
    Ok(vec![
        tested(
            NO_FLOW_SINUSOIDAL,
            worst_off <= NEAR_SINUSOIDAL,
            format!(
                "largest no-flow sine-fit error {:.2} % of the amplitude over {k} configurations (criterion ≤ {} %)",
                100.0 * worst_off,
                100.0 * NEAR_SINUSOIDAL
            ),
        ),
        tested(
            FLOW_ERROR_FALLS,
            rho < 0.0 && significant,
            format!(
                "Spearman ρ(N, error with flow) = {rho:.2} over {k} configurations ({}; criterion: negative at the 5 % level)",
                if significant {
                    "significant"
                } else {
                    "not significant"
                }
            ),
        ),
        tested(
            AMPLITUDE_REDUCED,
            reduced == k && k > 0,
            format!(
                "amplitude with flow below amplitude without in {reduced} of {k} configurations"
            ),
        ),
        tested(
            REDUCTION_REGARDLESS,
            trend.slope.ci95[0] <= 0.0 && trend.slope.ci95[1] >= 0.0,
            format!(
                "relative amplitude against N: slope {:.4} per unit N, 95 % CI [{:.4}, {:.4}] (criterion: interval contains 0)",
                trend.slope.value, trend.slope.ci95[0], trend.slope.ci95[1]
            ),
        ),
    ])
}

/// Fig B.1: at every goal N with at least two repeats, the SD of t̂95 and
/// of N is positive and at most [`SMALL_SPREAD_CV`] % of the mean; `None`
/// if no goal has two repeats.
pub fn small_spread(goals: &[f64], n: &[f64], t95: &[f64]) -> Result<Option<Tested>, MetricError> {
    let (gn, gt) = (group_spread(goals, n)?, group_spread(goals, t95)?);
    let pairs: Vec<_> = gn
        .iter()
        .zip(&gt)
        .filter(|(a, b)| a.values.n >= 2 && b.values.n >= 2)
        .collect();
    if pairs.is_empty() {
        return Ok(None);
    }
    let small = |cv: f64| cv > 0.0 && cv <= SMALL_SPREAD_CV;
    let ok = pairs
        .iter()
        .filter(|(a, b)| small(a.values.cv_percent) && small(b.values.cv_percent))
        .count();
    let cv_n: Vec<f64> = pairs.iter().map(|p| p.0.values.cv_percent).collect();
    let cv_t: Vec<f64> = pairs.iter().map(|p| p.1.values.cv_percent).collect();
    let ((n_lo, n_hi), (t_lo, t_hi)) = (min_max(&cv_n), min_max(&cv_t));
    Ok(Some(tested(
        SMALL_SPREAD,
        ok == pairs.len(),
        format!(
            "{ok} of {} goals have both SDs positive and at most {SMALL_SPREAD_CV} % of the mean (CV of N {n_lo:.2}–{n_hi:.2} %, of t̂95 {t_lo:.1}–{t_hi:.1} %)",
            pairs.len()
        ),
    )))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_rise_holds_and_fails() {
        let n: Vec<f64> = (1..=10).map(f64::from).collect();
        let t: Vec<f64> = n.iter().map(|x| 0.5 * x - 0.2).collect();
        assert!(increases_linearly(START_LINEAR, &n, &t).unwrap().holds);
        // flat, and strongly curved
        let flat: Vec<f64> = n.iter().map(|x| 1.0 + 0.01 * (x * 7.0).sin()).collect();
        assert!(!increases_linearly(START_LINEAR, &n, &flat).unwrap().holds);
        let bent: Vec<f64> = n.iter().map(|x| (x - 5.5).powi(2)).collect();
        assert!(!increases_linearly(START_LINEAR, &n, &bent).unwrap().holds);
    }

    #[test]
    fn strokes_need_every_goal() {
        let goals = [1.0, 2.0, 8.0, 9.0, 10.0];
        let good = strokes_to_full_amplitude(&goals, &[0.3, 0.9, 4.1, 4.5, 5.0]).unwrap();
        assert!(good.as_ref().unwrap().holds);
        let slow = strokes_to_full_amplitude(&goals, &[0.3, 1.2, 4.1, 4.5, 5.0]).unwrap();
        assert!(!slow.as_ref().unwrap().holds);
        let fast = strokes_to_full_amplitude(&goals, &[0.3, 0.9, 3.6, 4.5, 5.0]).unwrap();
        assert!(!fast.unwrap().holds);
        // the thesis's own fit line fails the claim at N = 8 (3.645 strokes):
        // a failing run is marked as contradicted by it, a passing one not
        assert!((thesis_start_fit(8.0) - 3.645).abs() < 1e-12);
        let slow = slow.unwrap();
        assert!(
            slow.contradicted_by
                .unwrap()
                .contains("strokes at N = 8, 9, 10")
        );
        assert!(good.unwrap().contradicted_by.is_none());
        assert!(
            strokes_to_full_amplitude(&[3.0, 8.0], &[1.0, 4.0])
                .unwrap()
                .is_none()
        );
    }

    #[test]
    fn step_lowers_n_every_trial() {
        assert!(step_lowers_n(&[5.0, 8.0], &[3.5, 5.6]).unwrap().holds);
        assert!(!step_lowers_n(&[5.0, 8.0], &[3.5, 8.1]).unwrap().holds);
        assert!(!step_lowers_n(&[], &[]).unwrap().holds);
    }

    fn arrow(n0: f64, t0: f64, n1: f64, t1: f64) -> Arrow {
        Arrow {
            from: (n0, t0),
            to: (n1, t1),
        }
    }

    #[test]
    fn arrows_along_the_trend_and_against_it() {
        // along t = 0.5 N, longer for larger N
        let good: Vec<Arrow> = (1..=10)
            .map(|k| {
                let n = k as f64;
                arrow(n, 0.5 * n, 0.7 * n, 0.35 * n + 0.01 * (k % 3) as f64)
            })
            .collect();
        let f = arrow_findings(&good, 0.5).unwrap();
        assert!(f.iter().all(|t| t.holds), "{f:?}");
        // one arrow points up the trend, one across it
        let mut bad = good.clone();
        bad[5] = arrow(6.0, 3.0, 4.2, 3.4);
        bad[6] = arrow(7.0, 3.5, 4.9, 3.4);
        let f = arrow_findings(&bad, 0.5).unwrap();
        assert!(!f[0].holds && !f[1].holds);
        // equal lengths everywhere: not longer for larger N
        let same: Vec<Arrow> = (1..=10)
            .map(|k| {
                let n = k as f64;
                arrow(n, 0.5 * n, n - 1.0 + 0.01 * (k % 2) as f64, 0.5 * n - 0.5)
            })
            .collect();
        assert!(!arrow_findings(&same, 0.5).unwrap()[2].holds);
    }

    #[test]
    fn spearman_of_monotone_and_tied_data() {
        let x = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
        let (rho, sig) = spearman(&x, &[10.0, 8.0, 7.0, 3.0, 2.0, 1.0]).unwrap();
        assert!((rho + 1.0).abs() < 1e-12 && sig);
        let (rho, _) = spearman(&x, &[1.0, 1.0, 2.0, 2.0, 3.0, 3.0]).unwrap();
        // ranks 1.5,1.5,3.5,3.5,5.5,5.5 against 1..6: ρ = 0.956
        assert!((rho - 0.956).abs() < 1e-3, "{rho}");
        let (_, sig) = spearman(&x, &[3.0, 1.0, 4.0, 1.5, 5.0, 2.0]).unwrap();
        assert!(!sig);
    }

    #[test]
    fn crossflow_findings_hold_and_fail() {
        let n: Vec<f64> = (1..=10).map(f64::from).collect();
        let off = vec![0.008; 10];
        let on: Vec<f64> = n.iter().map(|x| 0.073 * x.powf(-1.745) + 0.0076).collect();
        let rel: Vec<f64> = (0..10)
            .map(|k| 0.84 + 0.01 * ((k * 3) % 5) as f64)
            .collect();
        let f = crossflow_findings(&n, &off, &on, &rel).unwrap();
        assert!(f.iter().all(|t| t.holds), "{f:?}");
        // error rising with N, no-flow error large, amplitude up, strong trend
        let rising: Vec<f64> = on.iter().rev().copied().collect();
        let mut noisy = off.clone();
        noisy[3] = 0.05;
        let trend: Vec<f64> = n.iter().map(|x| 0.8 + 0.025 * x).collect();
        let f = crossflow_findings(&n, &noisy, &rising, &trend).unwrap();
        assert!(f.iter().all(|t| !t.holds), "{f:?}");
    }

    #[test]
    fn spread_small_large_and_absent() {
        let goals = [1.0, 1.0, 5.0, 5.0];
        let n = [1.0, 1.01, 5.0, 5.05];
        let t = [0.5, 0.52, 2.4, 2.5];
        assert!(small_spread(&goals, &n, &t).unwrap().unwrap().holds);
        let wide = [0.5, 0.9, 2.4, 2.5];
        assert!(!small_spread(&goals, &n, &wide).unwrap().unwrap().holds);
        let none = [0.5, 0.5, 2.4, 2.5];
        assert!(!small_spread(&goals, &n, &none).unwrap().unwrap().holds);
        assert!(
            small_spread(&[1.0, 5.0], &[1.0, 5.0], &[0.5, 2.4])
                .unwrap()
                .is_none()
        );
    }
}
