//! The qualitative findings of §3.2.7 about the asynchronous spring-wing's
//! parameter space (Fig 3.7), tested on the cells of a sweep. Each returns
//! whether the finding holds and the counts it looked at.
use crate::async_wing::LimitCycle;

/// A cell keeps oscillating: a settled or still-growing oscillation in the
/// measured window (a decaying transient is not an oscillation).
fn oscillates(c: &LimitCycle) -> bool {
    c.ok && c.frequency_hz.is_some() && c.amplitude_ratio >= 0.99
}

/// A cell oscillates or settles onto a limit cycle smaller than its start:
/// it decays from the start but grows (or has settled) from a start a
/// hundred times smaller
/// ([`crate::async_wing::simulate_from_both_sides`]). Only the two runs
/// decide, not the linearisation.
fn oscillatory(c: &LimitCycle) -> bool {
    oscillates(c) || (c.ok && c.ratio_from_small >= 0.99)
}

/// "The stability boundary in Eq. 3.31 does divide the plane into
/// oscillatory and non-oscillatory regions": every cell the linearisation
/// calls unstable (largest Re λ > 0) oscillates and every stable one comes to
/// rest. Cells whose linear growth or decay over the window (`window_s`
/// seconds) changes the amplitude by less than 10 % cannot tell and are left
/// out (counted in the detail).
pub fn boundary_divides(cells: &[LimitCycle], window_s: f64) -> (bool, String) {
    let decided: Vec<&LimitCycle> = cells
        .iter()
        .filter(|c| c.ok && (c.linear_growth_rate * window_s).abs() >= 0.1)
        .collect();
    // the two ways to disagree: unstable at rest, stable yet oscillating
    let at_rest = decided
        .iter()
        .filter(|c| c.linear_growth_rate > 0.0 && !oscillatory(c))
        .count();
    let sustained = decided
        .iter()
        .filter(|c| c.linear_growth_rate <= 0.0 && oscillatory(c))
        .count();
    let onto_small = decided
        .iter()
        .filter(|c| !oscillates(c) && oscillatory(c))
        .count();
    let wrong = at_rest + sustained;
    let failed = cells.iter().filter(|c| !c.ok).count();
    (
        wrong == 0 && !decided.is_empty(),
        format!(
            "{} of {} decided cells agree with the sign of the linear growth rate ({at_rest} unstable but not oscillating, {sustained} stable but oscillating; {onto_small} of the oscillating ones decay from the start onto a smaller limit cycle, growing from a start 100 × smaller; {} too close to the boundary to tell in the window, {failed} failed runs)",
            decided.len() - wrong,
            decided.len(),
            cells.len() - decided.len() - failed
        ),
    )
}

/// "Systems in the region where μ < 0 oscillate at frequencies below the
/// natural frequency" (`below` = true) / "when μ > 0 ... above the natural
/// frequency" (`below` = false), over the oscillating cells of that sign.
pub fn frequency_side(cells: &[LimitCycle], natural_hz: f64, below: bool) -> (bool, String) {
    let side: Vec<f64> = cells
        .iter()
        .filter(|c| oscillates(c) && if below { c.mu < 0.0 } else { c.mu > 0.0 })
        .filter_map(|c| c.frequency_hz)
        .collect();
    let ok = side
        .iter()
        .filter(|&&f| {
            if below {
                f < natural_hz
            } else {
                f > natural_hz
            }
        })
        .count();
    let (lo, hi) = side
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &f| {
            (a.min(f), b.max(f))
        });
    (
        !side.is_empty() && ok == side.len(),
        format!(
            "{ok} of {} oscillating cells with μ {} 0 are {} f_n = {natural_hz:.1} Hz (frequencies {lo:.1}–{hi:.1} Hz)",
            side.len(),
            if below { "<" } else { ">" },
            if below { "below" } else { "above" }
        ),
    )
}

/// "While increasing μ always increases amplitude" (μ > 0): along every r3
/// of the grid, the peak-to-peak amplitude of the oscillating cells never
/// falls as μ grows, beyond `resolution` (relative; the sampled peak-to-peak
/// measure's error).
pub fn amplitude_rises_with_mu(cells: &[LimitCycle], resolution: f64) -> (bool, String) {
    let mut columns: Vec<f64> = cells.iter().map(|c| c.r3_over_wn).collect();
    columns.sort_by(f64::total_cmp);
    columns.dedup();
    let (mut pairs, mut falls) = (0usize, Vec::new());
    for &r in &columns {
        let mut col: Vec<&LimitCycle> = cells
            .iter()
            .filter(|c| c.r3_over_wn == r && c.mu > 0.0 && oscillates(c))
            .collect();
        col.sort_by(|a, b| a.mu.total_cmp(&b.mu));
        for w in col.windows(2) {
            pairs += 1;
            if w[1].amplitude_pp_deg < w[0].amplitude_pp_deg * (1.0 - resolution) {
                falls.push(format!(
                    "r3 = {r:.2} ω_n, μ {:.1} → {:.1}",
                    w[0].mu, w[1].mu
                ));
            }
        }
    }
    (
        pairs > 0 && falls.is_empty(),
        format!(
            "{} of {pairs} steps in μ (μ > 0, oscillating) raise the amplitude (resolution {:.1} %){}",
            pairs - falls.len(),
            100.0 * resolution,
            if falls.is_empty() {
                String::new()
            } else {
                format!(
                    "; falls at {}",
                    falls.iter().take(3).cloned().collect::<Vec<_>>().join("; ")
                )
            }
        ),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cell(r: f64, mu: f64, amp: f64, f: Option<f64>, ratio: f64, growth: f64) -> LimitCycle {
        LimitCycle {
            r3: r,
            mu,
            r3_over_wn: r,
            amplitude_pp_deg: amp,
            amplitude_pp_deg_clipped: amp.min(180.0),
            frequency_hz: f,
            amplitude_ratio: ratio,
            steady: (ratio - 1.0).abs() < 0.01,
            linear_growth_rate: growth,
            ratio_from_small: f64::NAN,
            ok: true,
        }
    }

    #[test]
    fn a_decay_onto_a_smaller_limit_cycle_is_an_oscillation() {
        // unstable, decaying from the start; grows from the small start
        let mut c = cell(3.0, 1.0, 0.6, Some(90.0), 0.85, 5.0);
        let (holds, detail) = boundary_divides(&[c], 1.0);
        assert!(!holds, "{detail}");
        c.ratio_from_small = 1.4;
        let (holds, detail) = boundary_divides(&[c], 1.0);
        assert!(
            holds && detail.contains("1 of the oscillating ones"),
            "{detail}"
        );
        // stable, decaying from both starts: at rest
        let mut d = cell(3.0, -1.0, 0.6, Some(90.0), 0.85, -5.0);
        d.ratio_from_small = 0.8;
        assert!(boundary_divides(&[c, d], 1.0).0);
    }

    #[test]
    fn boundary_needs_every_decided_cell_to_agree() {
        let good = [
            cell(1.0, 50.0, 90.0, Some(100.0), 1.0, 5.0),
            cell(1.0, -50.0, 0.0, None, f64::NAN, -5.0),
            // a decaying transient is at rest, as the linearisation says
            cell(2.0, -10.0, 3.0, Some(60.0), 0.5, -5.0),
            // too slow to tell: left out
            cell(3.0, 0.0, 3.0, Some(60.0), 0.5, 1e-3),
        ];
        let (holds, detail) = boundary_divides(&good, 1.0);
        assert!(holds, "{detail}");
        assert!(detail.contains("3 of 3"), "{detail}");
        let mut bad = good.to_vec();
        bad.push(cell(4.0, 20.0, 0.0, None, f64::NAN, 5.0));
        let (holds, detail) = boundary_divides(&bad, 1.0);
        assert!(
            !holds && detail.contains("1 unstable but not oscillating, 0 stable"),
            "{detail}"
        );
    }

    #[test]
    fn frequency_side_is_checked_per_sign_of_mu() {
        let cells = [
            cell(1.0, -20.0, 50.0, Some(60.0), 1.0, 1.0),
            cell(1.0, 20.0, 50.0, Some(90.0), 1.0, 1.0),
        ];
        assert!(frequency_side(&cells, 78.0, true).0);
        assert!(frequency_side(&cells, 78.0, false).0);
        // a μ > 0 cell below f_n breaks the second
        let mut c = cells.to_vec();
        c.push(cell(2.0, 30.0, 50.0, Some(70.0), 1.0, 1.0));
        assert!(!frequency_side(&c, 78.0, false).0);
        // no oscillating cell of a sign: nothing shows the finding
        assert!(!frequency_side(&cells[1..], 78.0, true).0);
    }

    #[test]
    fn amplitude_must_not_fall_as_mu_grows() {
        let up = [
            cell(1.0, 10.0, 50.0, Some(90.0), 1.0, 1.0),
            cell(1.0, 20.0, 80.0, Some(90.0), 1.0, 1.0),
            cell(2.0, 10.0, 40.0, Some(90.0), 1.0, 1.0),
            cell(2.0, 20.0, 39.9, Some(90.0), 1.0, 1.0),
        ];
        assert!(amplitude_rises_with_mu(&up, 0.005).0);
        let (holds, detail) = amplitude_rises_with_mu(&up, 0.0);
        assert!(!holds && detail.contains("falls at r3 = 2.00"), "{detail}");
    }
}
