//! What the Chapter 4 roboflapper experiments show, read from the analysed
//! trials ([`TrialRow`]): the K_r × t0/T_n grid (Fig 4.3e–f), the
//! transitions across the synchronous–asynchronous bridge (Fig 4.6) and the
//! entrainment bands (Fig D.5), each with the thesis's findings tested on it.

use springwing_signal::moving_average::moving_average;

use super::experiments::Tested;
use super::findings::{self, GridCell, Outcome};
use super::trials::{CycleRow, TrialRow};
use super::{entrained_bands, mean_sd};
use crate::MetricError;
use crate::transition::{FLUCTUATING, SMOOTH_FLUCTUATION};

/// Grid values closer than this are one level of K_r or t0/T_n.
const SAME_LEVEL: f64 = 1e-9;

/// The thesis's K_r = 0 cut-off (§4.6.1: no oscillation above t0/T_n ≈ 0.3)
/// and how far from it the largest oscillating t0/T_n may lie.
pub const ASYNC_CUTOFF: f64 = 0.3;
pub const ASYNC_CUTOFF_SLACK: f64 = 0.1;

/// "High power at both extremes": the best cell of each end column reaches
/// this share of the grid's highest power; the bridge is sought in the
/// columns with K_r in this range.
pub const END_POWER_SHARE: f64 = 0.5;
pub const BRIDGE_KR: (f64, f64) = (0.2, 0.8);

/// Reversible: the last asynchronous hold's amplitude is within this
/// fraction of the first one's.
pub const REVERSIBLE_TOL: f64 = 0.05;

/// The frequency trace of Fig 4.6 is a moving mean over this many cycles.
pub const FREQUENCY_MEAN_CYCLES: usize = 5;

/// Amplitude fluctuations "disappear" once entrained: their sd stays below
/// this (deg) inside the band.
pub const ENTRAINED_SD_DEG: f64 = 1.0;

fn tested(figure: &'static str, finding: &'static str, place: &'static str, o: Outcome) -> Tested {
    Tested {
        figure,
        finding,
        place,
        outcome: o,
    }
}

/// The sorted distinct finite values (within [`SAME_LEVEL`]).
fn levels(v: impl Iterator<Item = f64>) -> Vec<f64> {
    let mut u: Vec<f64> = v.filter(|v| v.is_finite()).collect();
    u.sort_by(|a, b| a.total_cmp(b));
    u.dedup_by(|a, b| (*a - *b).abs() < SAME_LEVEL);
    u
}

/// The sweep of Fig 4.3e–f.
#[derive(Debug, Clone)]
pub struct Grid {
    /// The grid's K_r (columns) and t0/T_n (rows) levels.
    pub kr: Vec<f64>,
    pub t0_over_tn: Vec<f64>,
    /// Cycle-averaged power (mW) and FFT frequency over f_s per cell
    /// (`[t0/T_n][K_r]`; NaN without oscillation or analysis).
    pub power_mw: Vec<Vec<f64>>,
    pub f_over_fs: Vec<Vec<f64>>,
    /// Cells without oscillation, as (K_r, t0/T_n), and failed cells.
    pub no_oscillation: Vec<(f64, f64)>,
    pub failed: usize,
    /// Largest t0/T_n at K_r = 0 that still oscillates (NaN: none does).
    pub kr0_max_oscillating: f64,
    /// T_n = 2π √(I/k) from the first trial's stated rig (Eq 4.3).
    pub t_n_s: Option<f64>,
    pub tested: Vec<Tested>,
}

/// Fig 4.3e–f from the `ch4_grid` trials; `entrain_tol` is the tolerance
/// of "the emergent frequency equals the drive".
pub fn grid(rows: &[TrialRow], entrain_tol: f64) -> Result<Grid, MetricError> {
    let (kr, tt) = (
        levels(rows.iter().map(|r| r.kr)),
        levels(rows.iter().map(|r| r.t0_over_tn)),
    );
    if kr.is_empty() || tt.is_empty() {
        return Err(MetricError::Invalid(
            "no analysable ch4_grid trials (every trial lacks K_r or t0/T_n)".into(),
        ));
    }
    let oscillating = |r: &TrialRow| r.regime == "oscillating";
    let mut power = vec![vec![f64::NAN; kr.len()]; tt.len()];
    let mut freq = power.clone();
    for r in rows {
        let (Some(ix), Some(iy)) = (
            kr.iter().position(|&v| (v - r.kr).abs() < SAME_LEVEL),
            tt.iter()
                .position(|&v| (v - r.t0_over_tn).abs() < SAME_LEVEL),
        ) else {
            continue;
        };
        if r.status == "ok" && oscillating(r) {
            power[iy][ix] = r.power_w * 1e3;
            freq[iy][ix] = r.f_fft_hz / r.f_s_hz;
        }
    }
    let at_kr0 = |r: &&TrialRow| r.kr.abs() < SAME_LEVEL;
    let kr0_max_oscillating = rows
        .iter()
        .filter(|r| at_kr0(r) && oscillating(r))
        .map(|r| r.t0_over_tn)
        .fold(f64::NAN, f64::max);
    let k0: Vec<&TrialRow> = rows
        .iter()
        .filter(|r| at_kr0(r) && r.status == "ok")
        .collect();
    let cells: Vec<GridCell> = rows
        .iter()
        .filter(|r| r.status == "ok")
        .map(|r| GridCell {
            kr: r.kr,
            power: if oscillating(r) { r.power_w } else { f64::NAN },
            f_over_fs: r.f_fft_hz / r.f_s_hz,
        })
        .collect();
    let tested = vec![
        tested(
            "Figure 4.3e–f",
            "At low K_r and high t0/T_n emergent asynchronous wingbeats were not produced due to system friction: at K_r = 0 the robot fails to oscillate when t0/T_n exceeds about 0.3",
            "§4.6.1, Fig 4.3 caption",
            findings::async_cutoff(
                &k0.iter().map(|r| r.t0_over_tn).collect::<Vec<_>>(),
                &k0.iter().map(|r| oscillating(r)).collect::<Vec<_>>(),
                ASYNC_CUTOFF,
                ASYNC_CUTOFF_SLACK,
            ),
        ),
        tested(
            "Figure 4.3e–f",
            "Qualitatively similar to the simulation: high-power flapping at both extremes of K_r, and at intermediate K_r significant power only along a bridge where the emergent frequency equals the synchronous drive",
            "§4.6.1, Fig 4.3 caption",
            findings::regimes_and_bridge(&cells, END_POWER_SHARE, BRIDGE_KR, entrain_tol),
        ),
    ];
    Ok(Grid {
        kr,
        t0_over_tn: tt,
        power_mw: power,
        f_over_fs: freq,
        no_oscillation: rows
            .iter()
            .filter(|r| r.regime == "no oscillation")
            .map(|r| (r.kr, r.t0_over_tn))
            .collect(),
        failed: rows.iter().filter(|r| r.status != "ok").count(),
        kr0_max_oscillating,
        t_n_s: rows
            .first()
            .map(|r| std::f64::consts::TAU * (r.inertia / r.stiffness).sqrt()),
        tested,
    })
}

/// One transition run of Fig 4.6 and its cycles.
#[derive(Debug, Clone)]
pub struct TransitionRun {
    pub trial: TrialRow,
    /// Each cycle's time (s), peak-to-peak (deg) and the frequency's moving
    /// mean over [`FREQUENCY_MEAN_CYCLES`] cycles (Hz).
    pub t: Vec<f64>,
    pub pp: Vec<f64>,
    pub f_mean: Vec<f64>,
    /// sd/mean of the cycles' peak-to-peak amplitude.
    pub pp_cv: f64,
}

/// The transitions of Fig 4.6.
#[derive(Debug, Clone)]
pub struct Transitions {
    /// The runs by f_s/f_a.
    pub runs: Vec<TransitionRun>,
    /// The run with f_s = f_a.
    pub matched: Option<TrialRow>,
    pub tested: Vec<Tested>,
}

/// Fig 4.6 from the `ch4_transitions` trials and their cycles (`cycles(id)`).
pub fn transitions(
    rows: &[TrialRow],
    cycles: &dyn Fn(&str) -> Vec<CycleRow>,
) -> Result<Transitions, MetricError> {
    let mut rows = rows.to_vec();
    rows.sort_by(|a, b| a.fs_over_fa.total_cmp(&b.fs_over_fa));
    let runs = rows
        .iter()
        .map(|r| {
            let c = cycles(&r.trial_id);
            let pp: Vec<f64> = c.iter().map(|c| c.pp_deg).collect();
            let f: Vec<f64> = c.iter().map(|c| c.f_hz).collect();
            let (m, sd) = mean_sd(&pp);
            Ok(TransitionRun {
                trial: r.clone(),
                t: c.iter().map(|c| c.t).collect(),
                f_mean: moving_average(&f, FREQUENCY_MEAN_CYCLES)?,
                pp,
                pp_cv: sd / m,
            })
        })
        .collect::<Result<Vec<_>, MetricError>>()?;
    let first_last: Vec<(f64, f64, f64)> = rows
        .iter()
        .map(|r| (r.fs_over_fa, r.async_first_pp_deg, r.async_last_pp_deg))
        .collect();
    let fluct: Vec<(f64, f64)> = rows
        .iter()
        .map(|r| (r.fs_over_fa, r.transitions_fluct))
        .collect();
    let tested = vec![
        tested(
            "Figure 4.6",
            "Transitions across the parameter space are robust and reversible",
            "§4.6.2, Fig 4.6",
            findings::transitions_reversible(&first_last, REVERSIBLE_TOL),
        ),
        tested(
            "Figure 4.6",
            "Smooth transitions occur only when the synchronous and emergent asynchronous frequencies are matched; in all other cases, including nearly matched, there is interference",
            "§4.6.2, Fig 4.6 caption",
            findings::smooth_only_when_matched(&fluct, SMOOTH_FLUCTUATION, FLUCTUATING),
        ),
    ];
    Ok(Transitions {
        matched: rows
            .iter()
            .find(|r| (r.fs_over_fa - 1.0).abs() < SAME_LEVEL)
            .cloned(),
        runs,
        tested,
    })
}

/// One forcing level of Fig D.5.
#[derive(Debug, Clone)]
pub struct ForcingLevel {
    /// F_s*/F_s.
    pub level: f64,
    /// Drive frequency (Hz), emergent FFT frequency (Hz; NaN where the
    /// analysis failed) and sd of the cycles' peak-to-peak (deg), by f_s.
    pub f_s: Vec<f64>,
    pub f: Vec<f64>,
    pub pp_sd: Vec<f64>,
    /// The runs of entrained drive frequencies, as (lowest, highest) f_s.
    pub bands: Vec<(f64, f64)>,
    /// The widest band.
    pub widest: Option<(f64, f64)>,
}

/// The entrainment experiment of Fig D.5.
#[derive(Debug, Clone)]
pub struct Entrainment {
    pub levels: Vec<ForcingLevel>,
    pub tested: Vec<Tested>,
}

/// Fig D.5 from the `ch4_entrainment` trials.
pub fn entrainment(rows: &[TrialRow]) -> Result<Entrainment, MetricError> {
    let mut values: Vec<f64> = rows
        .iter()
        .map(|r| r.level)
        .filter(|v| v.is_finite())
        .collect();
    values.sort_by(|a, b| a.total_cmp(b));
    values.dedup();
    let mut levels = Vec::new();
    let (mut widths, mut fluct) = (Vec::new(), Vec::new());
    for lv in values {
        let mut r: Vec<&TrialRow> = rows.iter().filter(|r| r.level == lv).collect();
        r.sort_by(|a, b| a.f_s_hz.total_cmp(&b.f_s_hz));
        let f_s: Vec<f64> = r.iter().map(|r| r.f_s_hz).collect();
        let locked: Vec<bool> = r.iter().map(|r| r.entrained == 1.0).collect();
        let bands = entrained_bands(&f_s, &locked)?;
        let widest = bands
            .iter()
            .copied()
            .max_by(|a, b| (a.1 - a.0).total_cmp(&(b.1 - b.0)));
        let pp_sd: Vec<f64> = r.iter().map(|r| r.pp_sd_deg).collect();
        if let Some(band) = widest {
            // a run without oscillation has no fluctuation
            let sd0: Vec<f64> = pp_sd
                .iter()
                .map(|v| if v.is_finite() { *v } else { 0.0 })
                .collect();
            let o = findings::fluctuation_rises_toward_band(&f_s, &sd0, band, ENTRAINED_SD_DEG);
            fluct.push((lv, o));
        }
        widths.push((lv, widest.map_or(0.0, |(a, b)| b - a)));
        levels.push(ForcingLevel {
            level: lv,
            f: r.iter()
                .map(|r| {
                    if r.status == "ok" {
                        r.f_fft_hz
                    } else {
                        f64::NAN
                    }
                })
                .collect(),
            f_s,
            pp_sd,
            bands,
            widest,
        });
    }
    let all = fluct.iter().all(|(_, o)| o.holds);
    let fluctuation = if fluct.is_empty() {
        Outcome::untested("no entrained band")
    } else {
        Outcome::new(
            all,
            fluct
                .iter()
                .map(|(lv, o)| format!("F_s*/F_s = {lv}: {}", o.detail))
                .collect::<Vec<_>>()
                .join("; "),
        )
    };
    let tested = vec![
        tested(
            "Figure D.5",
            "When the synchronous drive is close enough to the asynchronous frequency the emergent frequency entrains to it (an Arnold tongue, wider at stronger synchronous forcing)",
            "App D.1.5, Fig D.5 caption",
            findings::band_widens(&widths),
        ),
        tested(
            "Figure D.5",
            "The amplitude fluctuations increase as the synchronous frequency approaches the asynchronous frequency, and disappear once the emergent frequency is entrained",
            "App D.1.5, Fig D.5 caption",
            fluctuation,
        ),
    ];
    Ok(Entrainment { levels, tested })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cell(kr: f64, tt: f64, oscillating: bool, power_w: f64) -> TrialRow {
        TrialRow {
            kr,
            t0_over_tn: tt,
            status: "ok".into(),
            regime: if oscillating {
                "oscillating"
            } else {
                "no oscillation"
            }
            .into(),
            power_w,
            f_fft_hz: 2.0,
            f_s_hz: 2.0,
            inertia: 1e-3,
            stiffness: 0.4,
            ..Default::default()
        }
    }

    #[test]
    fn the_grid_places_cells_and_finds_the_kr0_cutoff() {
        let rows = vec![
            cell(0.0, 0.1, true, 0.002),
            cell(0.0, 0.3, true, 0.001),
            cell(0.0, 1.0, false, f64::NAN),
            cell(1.0, 0.1, true, 0.002),
            cell(1.0, 0.3, true, 0.002),
            cell(1.0, 1.0, true, 0.002),
        ];
        let g = grid(&rows, 0.02).unwrap();
        assert_eq!(g.kr, [0.0, 1.0]);
        assert_eq!(g.t0_over_tn, [0.1, 0.3, 1.0]);
        assert_eq!(g.power_mw[0][0], 2.0);
        assert!(g.power_mw[2][0].is_nan());
        assert_eq!(g.kr0_max_oscillating, 0.3);
        assert_eq!(g.no_oscillation, [(0.0, 1.0)]);
        let t_n = std::f64::consts::TAU * (1e-3f64 / 0.4).sqrt();
        assert_eq!(g.t_n_s, Some(t_n));
        assert!(g.tested[0].outcome.holds, "{:?}", g.tested[0]);
    }

    #[test]
    fn a_grid_without_levels_is_refused() {
        assert!(grid(&[TrialRow::default()], 0.02).is_err());
    }

    #[test]
    fn entrainment_bands_widen_with_the_forcing() {
        let run = |level: f64, f_s: f64, locked: bool| TrialRow {
            level,
            f_s_hz: f_s,
            entrained: if locked { 1.0 } else { 0.0 },
            pp_sd_deg: if locked { 0.1 } else { 5.0 },
            status: "ok".into(),
            ..Default::default()
        };
        let mut rows = Vec::new();
        for (k, f) in [2.8, 3.0, 3.2, 3.4, 3.6].iter().enumerate() {
            rows.push(run(0.5, *f, k == 2));
            rows.push(run(1.0, *f, (1..=3).contains(&k)));
        }
        let e = entrainment(&rows).unwrap();
        assert_eq!(e.levels.len(), 2);
        assert_eq!(e.levels[0].widest, Some((3.2, 3.2)));
        assert_eq!(e.levels[1].widest, Some((3.0, 3.4)));
        assert!(e.tested[0].outcome.holds, "{:?}", e.tested[0]);
    }
}
