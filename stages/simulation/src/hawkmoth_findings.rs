//! The qualitative findings of §4.5.2 and App D.1.4 about the simulated
//! hawkmoth (Figs 4.3b–c, D.7), tested on a run's cells. Each returns
//! whether the finding holds and the numbers it looked at, in words.

use crate::hawkmoth::grid::CellRow;

/// One cell of the K_r × t0/T_n sweep, as the figures read it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cell {
    pub k_r: f64,
    pub t0_over_tn: f64,
    pub f_over_fs: f64,
    pub power_w: f64,
}

/// Entrained: oscillating at the drive frequency (|f/f_s − 1| < `tol`).
fn entrained(c: &Cell, tol: f64) -> bool {
    (c.f_over_fs - 1.0).abs() < tol
}

/// "As the synchronous forcing becomes stronger relative to the asynchronous
/// dynamics, the region near t0/T_n ≈ 0.2 becomes entrained" (§4.5.2): in
/// every K_r > 0 column, the cell nearest the bridge origin `origin` (in log
/// t0/T_n) is entrained.
pub fn entrained_near_bridge(cells: &[Cell], origin: f64, tol: f64) -> (bool, String) {
    let mut columns: Vec<f64> = cells.iter().map(|c| c.k_r).filter(|&k| k > 0.0).collect();
    columns.sort_by(f64::total_cmp);
    columns.dedup();
    let mut off = Vec::new();
    for &k in &columns {
        let near = cells
            .iter()
            .filter(|c| c.k_r == k)
            .min_by(|a, b| {
                let d = |c: &Cell| (c.t0_over_tn.ln() - origin.ln()).abs();
                d(a).total_cmp(&d(b))
            })
            .expect("a column has cells");
        if !entrained(near, tol) {
            off.push(format!("K_r = {k:.2}: f/f_s = {:.3}", near.f_over_fs));
        }
    }
    (
        !columns.is_empty() && off.is_empty() && origin.is_finite(),
        format!(
            "{} of {} columns with K_r > 0 are entrained (|f/f_s − 1| < {tol}) at the grid t0/T_n nearest the bridge origin {origin:.3}{}",
            columns.len() - off.len(),
            columns.len(),
            if off.is_empty() {
                String::new()
            } else {
                format!(
                    "; not at {}",
                    off.iter().take(3).cloned().collect::<Vec<_>>().join(", ")
                )
            }
        ),
    )
}

/// "We observed high-power flapping at both extremes, but intermediate modes
/// only generated significant power along a bridge" (Fig 4.3b): the fully
/// synchronous (K_r = 1) and fully asynchronous (K_r = 0) columns both reach
/// high power, and every intermediate cell with significant power is
/// entrained. "Significant" and "high" are taken as at least `fraction` of
/// the median power of the K_r = 1 column (the text gives no threshold).
pub fn power_only_on_bridge(cells: &[Cell], fraction: f64, tol: f64) -> (bool, String) {
    let mut sync: Vec<f64> = cells
        .iter()
        .filter(|c| c.k_r == 1.0 && c.power_w.is_finite())
        .map(|c| c.power_w)
        .collect();
    if sync.is_empty() {
        return (false, "no K_r = 1 cells".into());
    }
    sync.sort_by(f64::total_cmp);
    let threshold = fraction * sync[sync.len() / 2];
    let strong = |c: &&Cell| c.power_w >= threshold;
    let async_strong = cells.iter().filter(|c| c.k_r == 0.0).filter(strong).count();
    let mid: Vec<&Cell> = cells
        .iter()
        .filter(|c| c.k_r > 0.0 && c.k_r < 1.0)
        .filter(strong)
        .collect();
    let off_cells: Vec<&&Cell> = mid.iter().filter(|c| !entrained(c, tol)).collect();
    let off = off_cells.len();
    // where the strong cells off the bridge lie
    let span = |v: &mut dyn Iterator<Item = f64>| {
        v.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(x), b.max(x))
        })
    };
    let where_off = if off == 0 {
        String::new()
    } else {
        let k = span(&mut off_cells.iter().map(|c| c.k_r));
        let t = span(&mut off_cells.iter().map(|c| c.t0_over_tn));
        let f = span(&mut off_cells.iter().map(|c| c.f_over_fs));
        format!(
            "; the {off} others lie at K_r {:.2}–{:.2}, t0/T_n {:.3}–{:.3}, f/f_s {:.3}–{:.3}",
            k.0, k.1, t.0, t.1, f.0, f.1
        )
    };
    (
        async_strong > 0 && !mid.is_empty() && off == 0,
        format!(
            "threshold {:.2} mW ({fraction} × the median K_r = 1 power); {async_strong} K_r = 0 cells reach it; {} of {} intermediate cells that reach it are entrained (|f/f_s − 1| < {tol}){where_off}",
            1e3 * threshold,
            mid.len() - off,
            mid.len()
        ),
    )
}

/// "The emergent wingbeat frequency in simulation decreases as t0 is
/// increased" (Fig D.7): over the oscillating K_r = 0 runs (t0/T_n, f/f_s),
/// no step to a larger t0 raises f/f_s by more than `resolution`.
pub fn frequency_falls_with_t0(points: &[(f64, f64)], resolution: f64) -> (bool, String) {
    let mut p: Vec<(f64, f64)> = points.iter().copied().filter(|q| q.1.is_finite()).collect();
    p.sort_by(|a, b| a.0.total_cmp(&b.0));
    let rises: Vec<String> = p
        .windows(2)
        .filter(|w| w[1].1 > w[0].1 + resolution)
        .map(|w| {
            format!(
                "t0/T_n {:.3} → {:.3}: f/f_s {:.3} → {:.3}",
                w[0].0, w[1].0, w[0].1, w[1].1
            )
        })
        .collect();
    let span = match (p.first(), p.last()) {
        (Some(a), Some(b)) => format!(
            "f/f_s {:.3} at t0/T_n = {:.3} to {:.3} at {:.3}",
            a.1, a.0, b.1, b.0
        ),
        _ => "no oscillating run".into(),
    };
    (
        p.len() >= 2 && rises.is_empty() && p[p.len() - 1].1 < p[0].1,
        format!(
            "{span}; {} of {} steps rise by more than {resolution}{}",
            rises.len(),
            p.len().saturating_sub(1),
            if rises.is_empty() {
                String::new()
            } else {
                format!(
                    " ({})",
                    rises.iter().take(3).cloned().collect::<Vec<_>>().join("; ")
                )
            }
        ),
    )
}

/// "As t0 is increased the system undergoes a bifurcation in which steady
/// wingbeats emerge" (Fig D.7): over (t0/T_n, peak-to-peak amplitude) runs at
/// K_r = 0, every run below some t0 is at rest (amplitude < `min_amplitude`)
/// and every run above it oscillates. Reports where the switch is against
/// the linearised critical value.
pub fn oscillation_emerges_with_t0(
    points: &[(f64, f64)],
    min_amplitude: f64,
    critical: f64,
) -> (bool, String) {
    let mut p = points.to_vec();
    p.sort_by(|a, b| a.0.total_cmp(&b.0));
    let osc: Vec<bool> = p.iter().map(|q| q.1 >= min_amplitude).collect();
    let switches = osc.windows(2).filter(|w| w[0] != w[1]).count();
    let first = osc.iter().position(|&o| o);
    let holds = switches == 1 && !osc[0];
    let detail = match first {
        Some(i) if i > 0 => format!(
            "runs at rest up to t0/T_n = {:.3}, oscillating from {:.3} (linearised critical {critical:.3}); {switches} switch(es) between rest and oscillation over {} runs",
            p[i - 1].0,
            p[i].0,
            p.len()
        ),
        Some(_) => format!(
            "the shortest t0/T_n run already oscillates; {switches} switch(es) over {} runs",
            p.len()
        ),
        None => format!("no run of {} oscillates", p.len()),
    };
    (holds, detail)
}

/// The least stroke-to-stroke amplitude SD (deg) that counts as a large
/// fluctuation on wingbeats of about 100° peak to peak.
pub const LARGE_FLUCTUATION_DEG: f64 = 0.5;

/// "The boundaries between the synchronous and asynchronous regimes exhibit
/// large amplitude fluctuations, while the bridge connects [them] with smooth
/// sinusoidal emergent wingbeats" (Fig D.8b): the median stroke-to-stroke
/// amplitude SD of the boundary cells (not entrained, beside an entrained
/// cell on the K_r × t0/T_n grid) exceeds that of the entrained cells with
/// no such neighbour (the bridge and the entrained region inside it). The
/// text gives no threshold: "large" is read as at least twice the bridge's
/// and at least [`LARGE_FLUCTUATION_DEG`] (our choices).
pub fn fluctuations_at_the_boundaries(cells: &[CellRow], tol: f64) -> (bool, String) {
    let axis = |f: fn(&CellRow) -> f64| {
        let mut v: Vec<f64> = cells.iter().map(f).collect();
        v.sort_by(f64::total_cmp);
        v.dedup();
        v
    };
    let (ks, ts) = (axis(|c| c.k_r), axis(|c| c.t0_over_tn));
    let at = |v: &[f64], x: f64| v.iter().position(|&y| y == x).unwrap_or(0) as i64;
    let mut grid = std::collections::HashMap::new();
    for c in cells {
        grid.insert((at(&ks, c.k_r), at(&ts, c.t0_over_tn)), c);
    }
    let locked = |c: &CellRow| (c.f_over_fs - 1.0).abs() < tol;
    let beside_other = |c: &CellRow| {
        let (i, j) = (at(&ks, c.k_r), at(&ts, c.t0_over_tn));
        [(1, 0), (-1, 0), (0, 1), (0, -1)]
            .iter()
            .filter_map(|(di, dj)| grid.get(&(i + di, j + dj)))
            .any(|n| locked(n) != locked(c))
    };
    let median = |mut v: Vec<f64>| {
        v.retain(|x| x.is_finite());
        v.sort_by(f64::total_cmp);
        (!v.is_empty()).then(|| v[v.len() / 2])
    };
    let sd = |keep: &dyn Fn(&CellRow) -> bool| {
        let v: Vec<f64> = cells
            .iter()
            .filter(|c| keep(c))
            .map(|c| c.amplitude_sd_deg)
            .collect();
        (v.len(), median(v))
    };
    let (nb, boundary) = sd(&|c| !locked(c) && beside_other(c));
    let (ni, bridge) = sd(&|c| locked(c) && !beside_other(c));
    let show = |m: Option<f64>| m.map_or("none".to_string(), |v| format!("{v:.3}°"));
    (
        matches!((boundary, bridge), (Some(b), Some(i)) if b >= 2.0 * i && b >= LARGE_FLUCTUATION_DEG),
        format!(
            "median SD of peak-to-peak amplitude {} over {nb} boundary cells (not entrained, beside an entrained one), {} over {ni} entrained cells inside the bridge (|f/f_s − 1| < {tol})",
            show(boundary),
            show(bridge)
        ),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A grid of 4 K_r columns entrained in `width` t0/T_n rows from the
    /// third (the bridge), with `boundary` and `inside` the amplitude SDs of
    /// the rows beside the bridge and on it, and 0.1° elsewhere.
    fn bridge_grid(width: usize, boundary: f64, inside: f64) -> Vec<CellRow> {
        let mut cells = Vec::new();
        for i in 0..4 {
            for j in 0..width + 4 {
                let on = (2..2 + width).contains(&j);
                let beside = j == 1 || j == 2 + width;
                cells.push(CellRow {
                    k_r: i as f64 / 3.0,
                    t0_over_tn: 0.1 * (j + 1) as f64,
                    r3: 1.0,
                    frequency_hz: 25.0,
                    f_over_fs: if on { 1.0 } else { 1.3 },
                    amplitude_pp_deg: 100.0,
                    amplitude_sd_deg: if on {
                        inside
                    } else if beside {
                        boundary
                    } else {
                        0.1
                    },
                    power_w: 1e-3,
                    aero_power_w: 1e-3,
                    max_async_force_n: 1.0,
                    ok: 1,
                });
            }
        }
        cells
    }

    #[test]
    fn fluctuations_are_larger_beside_the_bridge_than_on_it() {
        let (holds, detail) = fluctuations_at_the_boundaries(&bridge_grid(3, 5.0, 0.2), 0.01);
        assert!(holds, "{detail}");
        // two rows of four beside the bridge, its middle row of four inside it
        assert!(
            detail.contains("over 8 boundary cells") && detail.contains("over 4 entrained"),
            "{detail}"
        );
        // a bridge as rough as its edges breaks the finding, and so does a
        // boundary whose fluctuation is negligible however smooth the bridge
        assert!(!fluctuations_at_the_boundaries(&bridge_grid(3, 0.2, 5.0), 0.01).0);
        assert!(!fluctuations_at_the_boundaries(&bridge_grid(3, 4e-4, 1e-12), 0.01).0);
    }

    #[test]
    fn a_bridge_with_no_inside_or_no_bridge_cannot_show_it() {
        // every entrained cell touches the boundary: nothing to compare with
        let (holds, detail) = fluctuations_at_the_boundaries(&bridge_grid(2, 5.0, 0.2), 0.01);
        assert!(
            !holds && detail.contains("none over 0 entrained"),
            "{detail}"
        );
        // nothing entrained: no boundary either
        let (holds, detail) = fluctuations_at_the_boundaries(&bridge_grid(0, 5.0, 0.2), 0.01);
        assert!(
            !holds && detail.contains("over 0 boundary cells"),
            "{detail}"
        );
    }

    fn c(k_r: f64, t0: f64, f: f64, p: f64) -> Cell {
        Cell {
            k_r,
            t0_over_tn: t0,
            f_over_fs: f,
            power_w: p,
        }
    }

    #[test]
    fn entrainment_is_checked_in_every_column_at_the_origin() {
        let cells = [
            c(0.0, 0.2, 1.0, 1.0),
            c(0.5, 0.1, 1.4, 1.0),
            c(0.5, 0.21, 1.0, 1.0),
            c(1.0, 0.21, 1.0, 1.0),
        ];
        let (holds, detail) = entrained_near_bridge(&cells, 0.2, 0.01);
        assert!(holds, "{detail}");
        assert!(detail.contains("2 of 2"), "{detail}");
        let mut bad = cells.to_vec();
        bad[2].f_over_fs = 1.05;
        assert!(!entrained_near_bridge(&bad, 0.2, 0.01).0);
        // no origin found: nothing shows the finding
        assert!(!entrained_near_bridge(&cells, f64::NAN, 0.01).0);
    }

    #[test]
    fn significant_power_off_the_bridge_breaks_the_finding() {
        let cells = [
            c(1.0, 0.1, 1.0, 10.0),
            c(1.0, 0.5, 1.0, 10.0),
            c(0.0, 0.5, 0.8, 12.0),
            c(0.5, 0.2, 1.0, 9.0),
            c(0.5, 0.5, 0.9, 1.0),
        ];
        assert!(power_only_on_bridge(&cells, 0.5, 0.01).0);
        let mut bad = cells.to_vec();
        bad[4].power_w = 8.0;
        let (holds, detail) = power_only_on_bridge(&bad, 0.5, 0.01);
        assert!(!holds && detail.contains("1 of 2"), "{detail}");
        // no strong asynchronous extreme
        let mut weak = cells.to_vec();
        weak[2].power_w = 1.0;
        assert!(!power_only_on_bridge(&weak, 0.5, 0.01).0);
    }

    #[test]
    fn frequency_must_fall_with_t0() {
        let falling = [(0.3, 1.2), (0.2, 1.4), (0.5, 0.9), (0.4, 1.0)];
        assert!(frequency_falls_with_t0(&falling, 0.01).0);
        let mut bad = falling.to_vec();
        bad.push((0.6, 1.1));
        let (holds, detail) = frequency_falls_with_t0(&bad, 0.01);
        assert!(!holds && detail.contains("0.500 → 0.600"), "{detail}");
        // a rise within the resolution is not a rise
        let mut flat = falling.to_vec();
        flat.push((0.6, 0.905));
        assert!(frequency_falls_with_t0(&flat, 0.01).0);
    }

    #[test]
    fn oscillation_must_switch_on_once() {
        let good = [(0.05, 0.0), (0.1, 0.2), (0.2, 90.0), (0.5, 120.0)];
        let (holds, detail) = oscillation_emerges_with_t0(&good, 1.0, 0.15);
        assert!(holds, "{detail}");
        assert!(detail.contains("up to t0/T_n = 0.100"), "{detail}");
        let mut bad = good.to_vec();
        bad.push((0.8, 0.0));
        assert!(!oscillation_emerges_with_t0(&bad, 1.0, 0.15).0);
        assert!(!oscillation_emerges_with_t0(&[(0.1, 5.0), (0.2, 5.0)], 1.0, 0.15).0);
    }
}
