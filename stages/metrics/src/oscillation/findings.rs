//! The thesis's qualitative findings about the oscillating robots, each a
//! test on a run's numbers (Figs 3.9–3.11, 4.3e–f, 4.6, D.5). Every test
//! returns whether the finding holds and the numbers it looked at; where a
//! test needs a threshold the thesis does not give, the threshold is an
//! argument and the detail prints it.

use serde::Serialize;
use springwing_signal::fits::{LinearFit, linear_fit};

use super::Regime;

/// Whether a finding holds, and the numbers behind the verdict.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Outcome {
    pub holds: bool,
    pub detail: String,
    /// Why this run cannot test the finding (too few trials, say): then it
    /// neither holds nor fails.
    pub untestable: Option<String>,
    /// The thesis's own model or fit that fails the finding too, when it
    /// does: no faithful twin can show what the thesis's equations rule out.
    pub contradicted_by: Option<String>,
}

impl Outcome {
    pub(crate) fn new(holds: bool, detail: String) -> Self {
        Outcome {
            holds,
            detail,
            untestable: None,
            contradicted_by: None,
        }
    }
    pub(crate) fn untested(why: &str) -> Self {
        Outcome {
            untestable: Some(format!("not testable on this run: {why}")),
            ..Outcome::new(false, format!("not testable on this run: {why}"))
        }
    }
    /// Records that `by` (the thesis's equation or fit) fails the finding
    /// too, and says how in the detail.
    pub(crate) fn contradicted(&mut self, by: &str, how: &str) {
        self.detail.push_str(how);
        self.contradicted_by = Some(by.to_string());
    }
}

/// Sign of a fitted slope: +1 / −1 when its 95 % interval excludes zero, 0
/// otherwise; `None` with fewer than three points.
fn trend(x: &[f64], y: &[f64]) -> Option<(i8, LinearFit)> {
    let fit = linear_fit(x, y).ok()?;
    let [lo, hi] = fit.slope.ci95;
    let sign = if lo > 0.0 {
        1
    } else if hi < 0.0 {
        -1
    } else {
        0
    };
    Some((sign, fit))
}

fn slope_text(fit: &LinearFit, unit: &str) -> String {
    format!(
        "slope {:+.4} {unit} (95 % CI {:+.4} to {:+.4}), R² = {:.3}",
        fit.slope.value, fit.slope.ci95[0], fit.slope.ci95[1], fit.gof.r_squared
    )
}

fn rank(r: Regime) -> u8 {
    match r {
        Regime::NoOscillation => 0,
        Regime::Borderline => 1,
        Regime::Stable => 2,
    }
}

/// Fig 3.9a: with increasing μ a perturbation first decays (no
/// oscillation), then oscillates a few periods and decays (borderline), then
/// grows into stable oscillation: all three occur, in that order of μ.
pub fn regimes_ordered_by_mu(mu: &[f64], regime: &[Regime]) -> Outcome {
    let mut v: Vec<(f64, Regime)> = mu.iter().copied().zip(regime.iter().copied()).collect();
    v.sort_by(|a, b| a.0.total_cmp(&b.0));
    let ordered = v.windows(2).all(|w| rank(w[0].1) <= rank(w[1].1));
    let all = [Regime::NoOscillation, Regime::Borderline, Regime::Stable]
        .iter()
        .all(|r| v.iter().any(|x| x.1 == *r));
    let list: Vec<String> = v
        .iter()
        .map(|(m, r)| format!("μ = {m}: {}", r.as_str()))
        .collect();
    Outcome::new(
        ordered && all,
        format!(
            "{}; {}; {}",
            list.join(", "),
            if all {
                "all three regimes occur"
            } else {
                "not all three regimes occur"
            },
            if ordered {
                "in order of μ"
            } else {
                "not in order of μ"
            }
        ),
    )
}

/// Fig 3.9b: the amplitude of the stable oscillations increases with μ,
/// roughly linearly (slope's 95 % interval above zero and R² ≥ `min_r2`).
pub fn amplitude_rises_linearly_with_mu(mu: &[f64], pp_deg: &[f64], min_r2: f64) -> Outcome {
    match trend(mu, pp_deg) {
        None => Outcome::untested("fewer than 3 stable trials"),
        Some((s, fit)) => Outcome::new(
            s > 0 && fit.gof.r_squared >= min_r2,
            format!(
                "peak-to-peak amplitude vs μ over {} stable trials: {} (linear: R² ≥ {min_r2})",
                mu.len(),
                slope_text(&fit, "deg per unit μ")
            ),
        ),
    }
}

/// A quantity falls with another: the fitted slope's 95 % interval is below
/// zero (Fig 3.9b: frequency with μ).
pub fn falls_with(x: &[f64], y: &[f64], what: &str) -> Outcome {
    match trend(x, y) {
        None => Outcome::untested("fewer than 3 points"),
        Some((s, fit)) => Outcome::new(
            s < 0,
            format!("{what} over {} points: {}", x.len(), slope_text(&fit, "")),
        ),
    }
}

/// Fig 3.10a: after mass is added the wing oscillates at a higher amplitude
/// and a lower frequency.
pub fn higher_amplitude_lower_frequency(before: (f64, f64), after: (f64, f64)) -> Outcome {
    let (bp, bf) = before;
    let (ap, af) = after;
    if ![bp, bf, ap, af].iter().all(|v| v.is_finite()) {
        return Outcome::untested("no steady motion before or after the change");
    }
    Outcome::new(
        ap > bp && af < bf,
        format!("before {bp:.1}° at {bf:.3} Hz, after {ap:.1}° at {af:.3} Hz"),
    )
}

/// Fig 3.10b: over the inertias (ascending), the frequency decreases and the
/// amplitude increases from each inertia to the next; an inertia without
/// oscillation (NaN) breaks the trend.
pub fn inertia_trend(inertia: &[f64], pp_deg: &[f64], f_hz: &[f64]) -> Outcome {
    if inertia.len() < 2 {
        return Outcome::untested("fewer than 2 inertias");
    }
    let mut v: Vec<(f64, f64, f64)> = (0..inertia.len())
        .map(|i| (inertia[i], pp_deg[i], f_hz[i]))
        .collect();
    v.sort_by(|a, b| a.0.total_cmp(&b.0));
    let f_down = v.windows(2).all(|w| w[1].2 < w[0].2);
    let a_up = v.windows(2).all(|w| w[1].1 > w[0].1);
    let list: Vec<String> = v
        .iter()
        .map(|(i, p, f)| match f.is_finite() {
            true => format!("I = {:.2}e-3: {p:.1}° at {f:.3} Hz", i * 1e3),
            false => format!(
                "I = {:.2}e-3: {p:.1}°, no frequency (no steady oscillation)",
                i * 1e3
            ),
        })
        .collect();
    Outcome::new(
        f_down && a_up,
        format!(
            "{}; frequency {} and amplitude {} with inertia",
            list.join(", "),
            if f_down {
                "decreases"
            } else {
                "does not decrease"
            },
            if a_up {
                "increases"
            } else {
                "does not increase"
            }
        ),
    )
}

/// Fig 3.10b: amplitude × frequency is roughly constant across the
/// inertias: its coefficient of variation is at most `max_cv`.
pub fn product_roughly_constant(pp_deg: &[f64], f_hz: &[f64], max_cv: f64) -> Outcome {
    let prod: Vec<f64> = pp_deg.iter().zip(f_hz).map(|(a, b)| a * b).collect();
    if prod.len() < 2 {
        return Outcome::untested("fewer than 2 inertias");
    }
    let (m, sd) = super::mean_sd(&prod);
    let cv = sd / m;
    Outcome::new(
        cv.is_finite() && cv <= max_cv,
        format!(
            "amplitude × frequency {} deg Hz: coefficient of variation {cv:.3} (roughly constant: ≤ {max_cv})",
            prod.iter()
                .map(|p| format!("{p:.1}"))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    )
}

/// Fig 3.11: the wing stops within `limit` periods of meeting the obstacle.
pub fn stops_within(stop_periods: f64, limit: f64) -> Outcome {
    if stop_periods.is_nan() {
        return Outcome::untested("no steady motion before the collision");
    }
    Outcome::new(
        stop_periods < limit,
        if stop_periods.is_infinite() {
            "the wing does not stop while the obstacle is in place".into()
        } else {
            format!("stops {stop_periods:.2} periods after meeting the obstacle (limit {limit})")
        },
    )
}

/// Fig 3.11: once the wing is held, the dSA command falls to (nearly) zero
/// while a synchronous drive keeps applying its torque. Arguments are the
/// ranges of the torque command before the collision and while held;
/// "nearly zero" is at most `fraction` of the range before, "keeps
/// applying" at least 1 − `fraction` of it.
pub fn dsa_releases_sync_keeps_pushing(
    dsa: (f64, f64),
    sync: Option<(f64, f64)>,
    fraction: f64,
) -> Outcome {
    let released = dsa.1 <= fraction * dsa.0;
    let mut detail = format!(
        "dSA command range {:.3} N m before, {:.3} N m while held",
        dsa.0, dsa.1
    );
    let pushing = match sync {
        Some((b, h)) => {
            detail.push_str(&format!(
                "; synchronous command range {b:.3} N m before, {h:.3} N m while held"
            ));
            h >= (1.0 - fraction) * b
        }
        None => {
            detail.push_str("; no synchronous trial");
            false
        }
    };
    Outcome::new(released && pushing, detail)
}

/// Fig 3.11: after the restart the wing flaps at the same amplitude and
/// frequency as before the collision (each within `tol`, relative).
pub fn resumes_same_motion(before: (f64, f64), after: (f64, f64), tol: f64) -> Outcome {
    let (da, df) = (after.0 / before.0 - 1.0, after.1 / before.1 - 1.0);
    if !(da.is_finite() && df.is_finite()) {
        return Outcome::untested("no steady motion before the collision or after the restart");
    }
    Outcome::new(
        da.abs() <= tol && df.abs() <= tol,
        format!(
            "before {:.1}° at {:.3} Hz, after {:.1}° at {:.3} Hz ({} %, {} %; same: within {:.0} %)",
            before.0,
            before.1,
            after.0,
            after.1,
            signed_percent(da),
            signed_percent(df),
            100.0 * tol
        ),
    )
}

/// §4.6.1: at K_r = 0 the robot does not oscillate when t0/T_n exceeds
/// `claimed` (≈, within `slack`): no cell above `claimed + slack`
/// oscillates, and one at or below `claimed` does, the largest no lower
/// than `claimed − slack`.
pub fn async_cutoff(t0_over_tn: &[f64], oscillating: &[bool], claimed: f64, slack: f64) -> Outcome {
    let largest = t0_over_tn
        .iter()
        .zip(oscillating)
        .filter(|(_, o)| **o)
        .map(|(t, _)| *t)
        .fold(f64::NAN, f64::max);
    let above: Vec<f64> = t0_over_tn
        .iter()
        .zip(oscillating)
        .filter(|(t, o)| **o && **t > claimed + slack)
        .map(|(t, _)| *t)
        .collect();
    let holds = above.is_empty() && largest.is_finite() && largest >= claimed - slack;
    Outcome::new(
        holds,
        format!(
            "K_r = 0: {}; {} oscillating cells above {:.2}",
            if largest.is_finite() {
                format!("largest oscillating t0/T_n = {largest:.3}")
            } else {
                "no cell oscillates".to_string()
            },
            above.len(),
            claimed + slack
        ),
    )
}

/// A relative change in percent with its sign, one decimal; a change that
/// rounds to nothing reads 0.0, never −0.0.
fn signed_percent(x: f64) -> String {
    let v = (1000.0 * x).round() / 10.0;
    if v == 0.0 {
        "0.0".into()
    } else {
        format!("{v:+.1}")
    }
}

/// A power in mW, or what its absence means.
fn milliwatts(watts: f64) -> String {
    if watts.is_finite() {
        format!("{:.0} mW", 1e3 * watts)
    } else {
        "none (no oscillation)".to_string()
    }
}

/// One cell of the Fig 4.3e–f grid (power in W; NaN without oscillation).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GridCell {
    pub kr: f64,
    pub power: f64,
    pub f_over_fs: f64,
}

/// Fig 4.3e–f: high power at both ends (the best cell at K_r = 0 and at
/// K_r = 1 reach at least `share` of the grid's highest power) and a bridge
/// between them: in every intermediate column (`mid` range of K_r) the
/// highest-power cell is entrained (|f/f_s − 1| ≤ `tol`).
pub fn regimes_and_bridge(cells: &[GridCell], share: f64, mid: (f64, f64), tol: f64) -> Outcome {
    let best = |pred: &dyn Fn(f64) -> bool| {
        cells
            .iter()
            .filter(|c| pred(c.kr) && c.power.is_finite())
            .max_by(|a, b| a.power.total_cmp(&b.power))
    };
    let top = best(&|_| true).map_or(f64::NAN, |c| c.power);
    let p0 = best(&|k| k.abs() < 1e-9).map_or(f64::NAN, |c| c.power);
    let p1 = best(&|k| (k - 1.0).abs() < 1e-9).map_or(f64::NAN, |c| c.power);
    let mut cols: Vec<f64> = cells
        .iter()
        .map(|c| c.kr)
        .filter(|&k| k >= mid.0 && k <= mid.1)
        .collect();
    cols.sort_by(f64::total_cmp);
    cols.dedup();
    let bridge: Vec<(f64, bool)> = cols
        .iter()
        .map(|&k| {
            let c = best(&|x| (x - k).abs() < 1e-9);
            (k, c.is_some_and(|c| (c.f_over_fs - 1.0).abs() <= tol))
        })
        .collect();
    let ends = p0 >= share * top && p1 >= share * top;
    let on_bridge = !bridge.is_empty() && bridge.iter().all(|b| b.1);
    Outcome::new(
        ends && on_bridge,
        format!(
            "highest power {}; best at K_r = 0 {}, at K_r = 1 {} (high: ≥ {:.0} %); highest-power cell entrained (|f/f_s − 1| ≤ {tol}) in {} of {} columns with {} ≤ K_r ≤ {}",
            milliwatts(top),
            milliwatts(p0),
            milliwatts(p1),
            100.0 * share,
            bridge.iter().filter(|b| b.1).count(),
            bridge.len(),
            mid.0,
            mid.1
        ),
    )
}

/// Fig 4.6: the transitions are reversible: after every excursion to
/// K_r = 1 the wing returns to its asynchronous motion (the amplitude in
/// the last asynchronous hold within `tol` of the first, every trial).
pub fn transitions_reversible(first_last_pp: &[(f64, f64, f64)], tol: f64) -> Outcome {
    if first_last_pp.is_empty() {
        return Outcome::untested("no transition trials");
    }
    let ok = first_last_pp
        .iter()
        .all(|(_, a, b)| (b / a - 1.0).abs() <= tol);
    let list: Vec<String> = first_last_pp
        .iter()
        .map(|(r, a, b)| format!("f_s/f_a = {r}: {a:.1}° → {b:.1}°"))
        .collect();
    Outcome::new(
        ok,
        format!(
            "asynchronous amplitude in the first and last K_r = 0 holds: {} (returns: within {:.0} %)",
            list.join(", "),
            100.0 * tol
        ),
    )
}

/// Fig 4.6: smooth only on the bridge. `ratio_fluct` holds each trial's
/// f_s/f_a and the RMS cycle-to-cycle change of its amplitude over the
/// transitions; smooth and interference are read as in Figs 4.3h–i
/// ([`crate::transition`]): the matched trial (f_s = f_a) changes by less
/// than `smooth` from cycle to cycle, every other trial by more than
/// `interference`.
pub fn smooth_only_when_matched(
    ratio_fluct: &[(f64, f64)],
    smooth: f64,
    interference: f64,
) -> Outcome {
    let matched = ratio_fluct.iter().find(|(r, _)| (r - 1.0).abs() < 1e-9);
    let Some(&(_, m)) = matched else {
        return Outcome::untested("no trial with f_s = f_a");
    };
    let others: Vec<&(f64, f64)> = ratio_fluct
        .iter()
        .filter(|(r, _)| (r - 1.0).abs() >= 1e-9)
        .collect();
    if others.is_empty() {
        return Outcome::untested("no trial with f_s ≠ f_a");
    }
    let ok = m < smooth && others.iter().all(|(_, v)| *v > interference);
    let list: Vec<String> = ratio_fluct
        .iter()
        .map(|(r, v)| format!("f_s/f_a = {r}: {:.1} %", 100.0 * v))
        .collect();
    Outcome::new(
        ok,
        format!(
            "RMS cycle-to-cycle change of the peak-to-peak amplitude over the transitions (from the end of the first K_r = 0 hold): {} (smooth: below {:.0} % when matched; interference: above {:.0} % in every other trial, the definitions of Figs 4.3h–i)",
            list.join(", "),
            100.0 * smooth,
            100.0 * interference
        ),
    )
}

/// Fig D.5b: the entrained band widens with the forcing: its width grows
/// strictly from each forcing level to the next (levels ascending).
pub fn band_widens(level_width: &[(f64, f64)]) -> Outcome {
    if level_width.len() < 2 {
        return Outcome::untested("fewer than 2 forcing levels");
    }
    let mut v = level_width.to_vec();
    v.sort_by(|a, b| a.0.total_cmp(&b.0));
    let ok = v.windows(2).all(|w| w[1].1 > w[0].1);
    let list: Vec<String> = v
        .iter()
        .map(|(l, w)| format!("F_s*/F_s = {l}: {w:.3} Hz"))
        .collect();
    Outcome::new(ok, format!("entrained band width {}", list.join(", ")))
}

/// Fig D.5c: "the amplitude fluctuations increase as the synchronous
/// frequency approaches the asynchronous frequency ... when the emergent
/// frequency becomes entrained ... the amplitude fluctuations disappear":
/// on each side of the entrained band with at least three drive
/// frequencies, the fluctuation falls with the distance from the band (the
/// fitted slope's 95 % interval below zero), and inside the band it is
/// below `small` (deg) everywhere.
pub fn fluctuation_rises_toward_band(
    f_s: &[f64],
    sd_deg: &[f64],
    band: (f64, f64),
    small: f64,
) -> Outcome {
    let inside = |f: f64| f >= band.0 - 1e-9 && f <= band.1 + 1e-9;
    let max_in = f_s
        .iter()
        .zip(sd_deg)
        .filter(|(f, _)| inside(**f))
        .map(|(_, s)| *s)
        .fold(0.0, f64::max);
    let side = |below: bool| -> (Vec<f64>, Vec<f64>) {
        f_s.iter()
            .zip(sd_deg)
            .filter(|(f, s)| s.is_finite() && if below { **f < band.0 } else { **f > band.1 })
            .map(|(f, s)| (if below { band.0 - f } else { f - band.1 }, *s))
            .unzip()
    };
    let mut rises = true;
    let mut tested = 0;
    let mut parts = Vec::new();
    for (below, name) in [(true, "below"), (false, "above")] {
        let (d, v) = side(below);
        match trend(&d, &v) {
            Some((sign, fit)) => {
                tested += 1;
                rises &= sign < 0;
                parts.push(format!(
                    "{name} the band ({} drive frequencies) fluctuation vs distance from it: {}",
                    d.len(),
                    slope_text(&fit, "deg per Hz")
                ));
            }
            None => parts.push(format!("{name} the band: fewer than 3 drive frequencies")),
        }
    }
    Outcome::new(
        tested > 0 && rises && max_in < small,
        format!(
            "{}; inside the band at most {max_in:.2}° (vanishes: < {small}°)",
            parts.join("; ")
        ),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn regimes_must_all_occur_in_order_of_mu() {
        use Regime::*;
        let mu = [1.0, 2.0, 3.0, 4.0];
        assert!(regimes_ordered_by_mu(&mu, &[NoOscillation, Borderline, Stable, Stable]).holds);
        assert!(!regimes_ordered_by_mu(&mu, &[NoOscillation, Stable, Borderline, Stable]).holds);
        assert!(!regimes_ordered_by_mu(&mu, &[NoOscillation, NoOscillation, Stable, Stable]).holds);
    }

    #[test]
    fn linear_rise_and_a_fall_are_told_apart_from_noise() {
        let mu = [3.0, 4.0, 5.0, 6.0, 8.0, 10.0];
        let pp: Vec<f64> = mu.iter().map(|m| 10.0 * m + 5.0).collect();
        assert!(amplitude_rises_linearly_with_mu(&mu, &pp, 0.9).holds);
        let curved: Vec<f64> = mu.iter().map(|m| (m - 6.0f64).powi(2)).collect();
        assert!(!amplitude_rises_linearly_with_mu(&mu, &curved, 0.9).holds);
        let f: Vec<f64> = mu.iter().map(|m| 5.0 - 0.01 * m).collect();
        assert!(falls_with(&mu, &f, "frequency").holds);
        let flat = [5.0, 5.01, 4.99, 5.0, 5.01, 4.99];
        assert!(!falls_with(&mu, &flat, "frequency").holds);
        assert!(!falls_with(&mu[..2], &f[..2], "frequency").holds);
    }

    #[test]
    fn inertia_findings() {
        assert!(higher_amplitude_lower_frequency((50.0, 5.0), (60.0, 4.5)).holds);
        assert!(!higher_amplitude_lower_frequency((50.0, 5.0), (40.0, 4.5)).holds);
        let i = [1.96e-3, 2.4e-3, 2.9e-3];
        assert!(inertia_trend(&i, &[50.0, 60.0, 70.0], &[5.0, 4.6, 4.2]).holds);
        assert!(!inertia_trend(&i, &[50.0, 40.0, 30.0], &[5.0, 4.6, 4.2]).holds);
        assert!(!inertia_trend(&i, &[50.0, 60.0, f64::NAN], &[5.0, 4.6, f64::NAN]).holds);
        assert!(product_roughly_constant(&[50.0, 55.0, 60.0], &[5.0, 4.6, 4.2], 0.1).holds);
        assert!(!product_roughly_constant(&[75.0, 63.0, 39.0], &[5.2, 4.8, 4.4], 0.1).holds);
    }

    #[test]
    fn collision_findings() {
        assert!(stops_within(0.4, 1.0).holds);
        assert!(!stops_within(1.3, 1.0).holds);
        assert!(!stops_within(f64::INFINITY, 1.0).holds);
        assert!(dsa_releases_sync_keeps_pushing((0.6, 0.01), Some((0.2, 0.2)), 0.05).holds);
        assert!(!dsa_releases_sync_keeps_pushing((0.6, 0.2), Some((0.2, 0.2)), 0.05).holds);
        assert!(!dsa_releases_sync_keeps_pushing((0.6, 0.01), Some((0.2, 0.05)), 0.05).holds);
        assert!(resumes_same_motion((75.0, 5.2), (74.0, 5.21), 0.05).holds);
        assert!(!resumes_same_motion((75.0, 5.2), (60.0, 5.21), 0.05).holds);
    }

    #[test]
    fn cutoff_needs_no_oscillation_above_and_some_below() {
        let t = [0.1, 0.2, 0.3, 0.4, 0.6, 1.0];
        assert!(async_cutoff(&t, &[true, true, true, false, false, false], 0.3, 0.05).holds);
        assert!(!async_cutoff(&t, &[true; 6], 0.3, 0.05).holds);
        assert!(!async_cutoff(&t, &[true, false, false, false, false, false], 0.3, 0.05).holds);
    }

    #[test]
    fn bridge_needs_entrained_best_cells_in_the_middle() {
        let cell = |kr, power, f_over_fs| GridCell {
            kr,
            power,
            f_over_fs,
        };
        let good = [
            cell(0.0, 4.0, 1.3),
            cell(0.0, 1.0, 1.0),
            cell(0.5, 3.0, 1.0),
            cell(0.5, 1.0, 1.4),
            cell(1.0, 5.0, 1.0),
        ];
        assert!(regimes_and_bridge(&good, 0.5, (0.3, 0.7), 0.02).holds);
        let bad = [
            cell(0.0, 4.0, 1.3),
            cell(0.5, 3.0, 1.2),
            cell(0.5, 1.0, 1.0),
            cell(1.0, 5.0, 1.0),
        ];
        assert!(!regimes_and_bridge(&bad, 0.5, (0.3, 0.7), 0.02).holds);
        let weak_async = [
            cell(0.0, 1.0, 1.3),
            cell(0.5, 3.0, 1.0),
            cell(1.0, 5.0, 1.0),
        ];
        assert!(!regimes_and_bridge(&weak_async, 0.5, (0.3, 0.7), 0.02).holds);
    }

    #[test]
    fn transition_findings() {
        assert!(transitions_reversible(&[(0.5, 100.0, 103.0), (1.0, 106.0, 105.0)], 0.1).holds);
        assert!(!transitions_reversible(&[(0.5, 100.0, 60.0)], 0.1).holds);
        let f = [(0.5, 0.2), (1.0, 0.02), (1.1, 0.12), (1.5, 0.3)];
        assert!(smooth_only_when_matched(&f, 0.05, 0.1).holds);
        // nearly matched without interference
        let g = [(0.5, 0.2), (1.0, 0.02), (1.1, 0.08), (1.5, 0.3)];
        assert!(!smooth_only_when_matched(&g, 0.05, 0.1).holds);
        // the matched trial itself not smooth
        let h = [(0.5, 0.2), (1.0, 0.06), (1.1, 0.12), (1.5, 0.3)];
        assert!(!smooth_only_when_matched(&h, 0.05, 0.1).holds);
    }

    #[test]
    fn entrainment_findings() {
        assert!(band_widens(&[(0.3, 0.9), (0.1, 0.3), (0.2, 0.6)]).holds);
        assert!(!band_widens(&[(0.1, 0.3), (0.2, 0.3), (0.3, 0.9)]).holds);
        // f_s 2.0–4.4 Hz in 0.1 Hz steps, entrained 3.1–3.3 Hz
        let fs: Vec<f64> = (0..25).map(|i| 2.0 + 0.1 * i as f64).collect();
        let band = (3.1 - 1e-9, 3.3 + 1e-9);
        let dist = |f: f64| (band.0 - f).max(f - band.1).max(0.0);
        let with = |g: &dyn Fn(f64) -> f64| -> Vec<f64> {
            fs.iter()
                .map(|&f| if dist(f) == 0.0 { 0.1 } else { g(dist(f)) })
                .collect()
        };
        let rising = with(&|d| 10.0 / (1.0 + 5.0 * d));
        assert!(fluctuation_rises_toward_band(&fs, &rising, band, 1.0).holds);
        // a dip at the point next to the band does not undo the rise
        let mut dip = rising.clone();
        dip[10] = 5.0;
        assert!(fluctuation_rises_toward_band(&fs, &dip, band, 1.0).holds);
        // largest far from the band below it
        let mut far = rising.clone();
        for (k, v) in far.iter_mut().enumerate().take(11) {
            *v = 2.0 + 0.8 * (10 - k) as f64;
        }
        assert!(!fluctuation_rises_toward_band(&fs, &far, band, 1.0).holds);
        // fluctuating inside the band
        let mut inside = rising.clone();
        inside[12] = 3.0;
        assert!(!fluctuation_rises_toward_band(&fs, &inside, band, 1.0).holds);
    }
}
