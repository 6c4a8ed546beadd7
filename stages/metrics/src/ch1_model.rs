//! The thesis's own model of the Ch1 sweep against the experiment (§1.3.2,
//! §1.4.2): the simulated sweep's resonance curves, found by the code that
//! analyses the measured ones ([`simulated_resonances`]), the natural
//! frequency against the low-amplitude resonance (Fig 1.6a) and the
//! measured curves paired with their simulated twins (Figs 1.6b–c).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};
use springwing_signal::fits::{LinearFit, linear_fit};

use crate::Check;
use crate::ch1::gain_peak_frequency_ratio;
use crate::ch1_sweep::{Curve, CurveResonance, SweepCurve, curve_resonance, sorted_unique};
use crate::comparison::{Paired, paired};
use crate::dimensionless::natural_frequency_hz;
use crate::torques::SeriesParams;

/// Fig 1.6a "agrees extremely well": every relative difference within ±5 %.
pub const NATURAL_FREQUENCY_TOLERANCE: f64 = 0.05;

/// A parameter value as a map key (parts per billion), so values that
/// differ by rounding only are one configuration.
pub type Key = i64;
pub fn key(v: f64) -> Key {
    (v * 1e9).round() as i64
}

/// One simulated test (a row of `ch1_sim_sweep`'s `sweep.parquet`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct SimTestRow {
    pub k_s: f64,
    pub i_t: f64,
    pub phi0_deg: f64,
    pub f_hz: f64,
    /// "ok" or "excluded: integration failed".
    pub status: String,
    pub gain: f64,
    pub wing_amplitude_deg: f64,
    #[serde(rename = "N")]
    pub n: f64,
    pub khat: f64,
    pub eta: f64,
}

impl SimTestRow {
    pub fn ok(&self) -> bool {
        self.status == "ok"
    }
}

/// Row indices per simulated configuration (k_s, I_t), in key order.
pub fn sim_configs(tests: &[SimTestRow]) -> BTreeMap<(Key, Key), Vec<usize>> {
    let mut m: BTreeMap<(Key, Key), Vec<usize>> = BTreeMap::new();
    for (r, t) in tests.iter().enumerate() {
        m.entry((key(t.k_s), key(t.i_t))).or_default().push(r);
    }
    m
}

/// Every simulated curve's resonance, found as the measured ones are
/// (§1.3.3: "identical analysis of both simulation and experimental data"),
/// with the model's constant stiffness.
pub fn simulated_resonances(
    tests: &[SimTestRow],
    drag_coefficient: f64,
    loss_factor: f64,
) -> Vec<CurveResonance> {
    let mut out = Vec::new();
    for rows in sim_configs(tests).values() {
        let t0 = &tests[rows[0]];
        for phi0 in sorted_unique(rows.iter().map(|&r| tests[r].phi0_deg)) {
            let mut curve: Vec<&SimTestRow> = rows
                .iter()
                .map(|&r| &tests[r])
                .filter(|t| (t.phi0_deg - phi0).abs() < 1e-9 && t.ok() && t.gain.is_finite())
                .collect();
            curve.sort_by(|a, b| a.f_hz.total_cmp(&b.f_hz));
            let col = |f: fn(&SimTestRow) -> f64| curve.iter().map(|t| f(t)).collect::<Vec<f64>>();
            let params = SeriesParams {
                inertia: t0.i_t,
                drag_coefficient,
                stiffness: t0.k_s,
                loss_factor,
            };
            let (f, gain, eta) = (col(|t| t.f_hz), col(|t| t.gain), col(|t| t.eta));
            let amps = col(|t| t.wing_amplitude_deg.to_radians());
            let c = Curve {
                phi0_deg: phi0,
                params,
                f: &f,
                gain: &gain,
                wing_amplitude: &amps,
                eta: &eta,
            };
            out.push(curve_resonance(&c, &|_| params.stiffness));
        }
    }
    out
}

/// The least-squares line of `q` (a Q column) against N over the
/// bracketed curves with both values, when one can be fitted, with the
/// number of curves.
pub fn q_against_n(
    curves: &[CurveResonance],
    q: fn(&CurveResonance) -> f64,
) -> Option<(LinearFit, usize)> {
    let (n, qs): (Vec<f64>, Vec<f64>) = curves
        .iter()
        .filter(|c| c.status == "ok" && c.n.is_finite() && q(c).is_finite())
        .map(|c| (c.n, q(c)))
        .unzip();
    linear_fit(&n, &qs).ok().map(|f| (f, n.len()))
}

/// A curve with a resonance (analysed, peak bracketed).
fn has_resonance(c: &CurveResonance) -> bool {
    c.status == "ok" && c.f_r_hz.is_finite()
}

/// How a configuration is labelled in Figs 1.6a–c.
pub fn config_label(k: f64, i: f64) -> String {
    format!("k = {k}, I = {:.2e}", i)
}

/// Fig 1.6a: each configuration's natural frequency against the resonance
/// of its lowest-amplitude curve.
#[derive(Debug, Clone, PartialEq)]
pub struct NaturalFrequency {
    pub labels: Vec<String>,
    pub measured_f_r: Vec<f64>,
    pub f_n: Vec<f64>,
    pub stats: Option<Paired>,
    /// (lowest, highest) relative offset of f_n above f_r that the
    /// thesis's model expects at these curves' N.
    pub model_offset: Option<(f64, f64)>,
    pub check: Check,
}

impl NaturalFrequency {
    /// The thesis's own model fails Fig 1.6a's finding too where the offset
    /// of f_n above f_r it expects at these curves' N exceeds the finding's
    /// tolerance and the measured offsets do as well.
    pub fn contradicted_by(&self) -> Option<String> {
        let (lo, hi) = self.model_offset?;
        let beyond = lo.abs().max(hi.abs()) > NATURAL_FREQUENCY_TOLERANCE;
        (!self.check.holds && self.stats.is_some() && beyond).then(|| {
            format!(
                "Eq 1.2 (gain peak at f_n/√(1 + (8/(3πN))²)): f_n above f_r by {:+.1} % to {:+.1} % at these curves' N",
                100.0 * lo,
                100.0 * hi
            )
        })
    }
}

/// f_n from each spring's bench-test storage stiffness (the measured
/// curve's `f_n_hz`: the root of I_t ω² = k(f)), √(k_s/I_t)/2π with the
/// nominal k_s where the experiment gives none, against the measured
/// resonance of each configuration's lowest amplitude with one.
pub fn natural_frequency(curves: &[SweepCurve]) -> NaturalFrequency {
    let mut lowest: BTreeMap<(Key, Key), usize> = BTreeMap::new();
    for (i, c) in curves
        .iter()
        .enumerate()
        .filter(|(_, c)| has_resonance(&c.resonance))
    {
        let r = &c.resonance;
        let e = lowest.entry((key(r.k_s), key(r.i_t))).or_insert(i);
        if r.phi0_deg < curves[*e].resonance.phi0_deg {
            *e = i;
        }
    }
    let picked: Vec<&SweepCurve> = lowest.into_values().map(|i| &curves[i]).collect();
    let measured: Vec<f64> = picked.iter().map(|c| c.resonance.f_r_hz).collect();
    let f_n: Vec<f64> = picked
        .iter()
        .map(|c| match c.f_n_hz {
            v if v.is_finite() => v,
            _ => natural_frequency_hz(c.resonance.k_s, c.resonance.i_t),
        })
        .collect();
    let stats = paired(&measured, &f_n).ok();
    let above = measured.iter().zip(&f_n).filter(|(r, n)| r > n).count();
    // The thesis's own model (Eq 1.2) puts its gain peak at
    // f_n/√(1 + (8/(3πN))²), below f_n.
    let expected: Vec<f64> = picked
        .iter()
        .map(|c| 1.0 / gain_peak_frequency_ratio(c.resonance.n) - 1.0)
        .filter(|v| v.is_finite())
        .collect();
    let model_offset = (!expected.is_empty()).then(|| {
        expected
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |a, &v| {
                (a.0.min(v), a.1.max(v))
            })
    });
    let model_text = model_offset.map_or(String::new(), |(lo, hi)| {
        format!(
            "; at these curves' N the thesis's own model (Eq 1.2, gain peak at f_n/√(1 + (8/(3πN))²)) expects f_n above f_r by {:+.1} % to {:+.1} %",
            100.0 * lo,
            100.0 * hi
        )
    });
    let check = match &stats {
        Some(s) => Check {
            holds: s.min_relative.abs().max(s.max_relative.abs()) <= NATURAL_FREQUENCY_TOLERANCE,
            detail: format!(
                "relative differences {:+.1} % to {:+.1} % over {} configurations (holds within ±5 %); {above} measured resonances above f_n (Eq 1.25 puts f_r below f_n){model_text}",
                100.0 * s.min_relative,
                100.0 * s.max_relative,
                s.n
            ),
        },
        None => Check {
            holds: false,
            detail: "no configuration with a low-amplitude resonance".into(),
        },
    };
    NaturalFrequency {
        labels: picked
            .iter()
            .map(|c| config_label(c.resonance.k_s, c.resonance.i_t))
            .collect(),
        measured_f_r: measured,
        f_n,
        stats,
        model_offset,
        check,
    }
}

/// Figs 1.6b–c: one quantity of every measured curve and of the simulated
/// curve of the same configuration and amplitude.
#[derive(Debug, Clone, PartialEq)]
pub struct Matched {
    pub labels: Vec<String>,
    pub measured: Vec<f64>,
    pub simulated: Vec<f64>,
    pub stats: Option<Paired>,
}

/// Pairs each measured curve with a resonance with the simulated curve of
/// the same (k_s, I_t, φ0) and compares `value` of the two.
pub fn matched(
    measured: &[CurveResonance],
    simulated: &[CurveResonance],
    value: fn(&CurveResonance) -> f64,
) -> Matched {
    let id = |c: &CurveResonance| (key(c.k_s), key(c.i_t), key(c.phi0_deg));
    let by_id: BTreeMap<(Key, Key, Key), &CurveResonance> = simulated
        .iter()
        .filter(|c| has_resonance(c))
        .map(|c| (id(c), c))
        .collect();
    let pairs: Vec<(&CurveResonance, &CurveResonance)> = measured
        .iter()
        .filter(|c| has_resonance(c))
        .filter_map(|c| by_id.get(&id(c)).map(|s| (c, *s)))
        .collect();
    let m: Vec<f64> = pairs.iter().map(|p| value(p.0)).collect();
    let s: Vec<f64> = pairs.iter().map(|p| value(p.1)).collect();
    Matched {
        labels: pairs
            .iter()
            .map(|p| config_label(p.0.k_s, p.0.i_t))
            .collect(),
        stats: paired(&m, &s).ok(),
        measured: m,
        simulated: s,
    }
}

/// One point of the non-dimensional series wing on its resonance curve
/// (a row of `ch1_nondim_curves`' `curves.parquet`, Figs 1.10b–c).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct NondimCurveRow {
    pub gamma: f64,
    #[serde(rename = "N")]
    pub n: f64,
    pub khat: f64,
    /// η of the simulated series wing (NaN where the unit-amplitude drive
    /// was not found) and the parallel closed form, Eq 1.30.
    pub eta: f64,
    pub eta_parallel: f64,
    pub status: String,
}

/// One point of Fig 1.10a's maps (`ch1_nondim_maps`' `maps.parquet`):
/// η of the series wing at (N, K̂) for one γ, in the simulation's N-major
/// order (`eta` as computed; `status` says whether the drive was found).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct MapRow {
    pub gamma: f64,
    #[serde(rename = "N")]
    pub n: f64,
    pub khat: f64,
    pub eta: f64,
    pub status: String,
}

/// Where η is largest across K̂ at one N of one γ's map (`ridges.parquet`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct RidgeRow {
    pub gamma: f64,
    #[serde(rename = "N")]
    pub n: f64,
    pub khat: f64,
}

/// The rows of each γ, γ ascending.
pub fn by_gamma(rows: &[NondimCurveRow]) -> Vec<(f64, Vec<&NondimCurveRow>)> {
    sorted_unique(rows.iter().map(|r| r.gamma))
        .into_iter()
        .map(|g| {
            (
                g,
                rows.iter()
                    .filter(|r| (r.gamma - g).abs() < 1e-12)
                    .collect(),
            )
        })
        .collect()
}

/// The N at which Fig 1.10b reports η on each curve.
pub const REPORTED_N: [f64; 4] = [1.0, 2.0, 5.0, 10.0];

/// Fig 1.10b's numbers: the smallest η of the undamped curve (§1.5.3: η = 1
/// for all N when γ = 0) and η of every curve at [`REPORTED_N`].
pub fn resonance_curve_metrics(rows: &[NondimCurveRow]) -> Vec<(String, f64)> {
    let mut out = Vec::new();
    for (g, rows) in by_gamma(rows) {
        if g == 0.0
            && let Some(m) = rows
                .iter()
                .map(|r| r.eta)
                .filter(|v| v.is_finite())
                .reduce(f64::min)
        {
            out.push(("eta_gamma0_min".to_string(), m));
        }
        for n in REPORTED_N {
            if let Some(r) = rows.iter().find(|r| (r.n - n).abs() < 1e-9) {
                out.push((format!("eta_gamma{g:.2}_N{n}"), r.eta));
            }
        }
    }
    out
}

/// Fig 1.10c: per γ, the sum over N of (η_series − η_parallel)² and the
/// number of points summed (those whose drive was found).
pub fn series_parallel_difference(rows: &[NondimCurveRow]) -> Vec<(f64, f64, usize)> {
    by_gamma(rows)
        .into_iter()
        .map(|(g, rows)| {
            let ok: Vec<&&NondimCurveRow> = rows.iter().filter(|r| r.eta.is_finite()).collect();
            let s: f64 = ok.iter().map(|r| (r.eta - r.eta_parallel).powi(2)).sum();
            (g, s, ok.len())
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn res(k: f64, i: f64, phi0: f64, f_r: f64, n: f64) -> CurveResonance {
        CurveResonance {
            status: "ok".into(),
            phi0_deg: phi0,
            k_s: k,
            i_t: i,
            f_r_hz: f_r,
            peak_gain: 2.0,
            q_half_maximum: f64::NAN,
            q_half_power: 1.5,
            n,
            khat: 1.2,
            eta_on_resonance: 0.5,
        }
    }

    #[test]
    fn the_series_parallel_difference_skips_points_without_a_drive() {
        let row = |gamma: f64, n: f64, eta: f64| NondimCurveRow {
            gamma,
            n,
            khat: 1.0,
            eta,
            eta_parallel: 0.5,
            status: "ok".into(),
        };
        let rows = [
            row(0.1, 1.0, 0.6),
            row(0.1, 2.0, f64::NAN),
            row(0.0, 1.0, 1.0),
            row(0.0, 2.0, 0.9),
        ];
        let d = series_parallel_difference(&rows);
        assert_eq!(d.len(), 2);
        assert_eq!(d[0].0, 0.0);
        assert!((d[0].1 - (0.25 + 0.16)).abs() < 1e-12);
        assert_eq!((d[1].2, (d[1].1 * 100.0).round()), (1, 1.0));
        let m = resonance_curve_metrics(&rows);
        assert_eq!(m[0], ("eta_gamma0_min".to_string(), 0.9));
        assert!(m.iter().any(|(k, v)| k == "eta_gamma0.10_N1" && *v == 0.6));
    }

    #[test]
    fn keys_match_values_that_differ_by_rounding_only() {
        assert_eq!(key(0.163), key(0.163 + 1e-13));
        assert_ne!(key(10.5e-4), key(15.9e-4));
        assert_eq!(key(3.0 * 0.1 * 10.0), key(3.0));
    }

    #[test]
    fn the_lowest_amplitude_curve_of_each_configuration_is_compared() {
        let curve = |phi0: f64, f_r: f64| SweepCurve {
            spring: "K1".into(),
            inertia: "I1".into(),
            f_n_hz: 2.0,
            resonance: res(0.4, 1e-3, phi0, f_r, 2.0),
        };
        let nf = natural_frequency(&[curve(40.0, 1.5), curve(10.0, 1.96), curve(25.0, 1.8)]);
        assert_eq!(nf.measured_f_r, vec![1.96]);
        assert_eq!(nf.f_n, vec![2.0]);
        assert!(nf.check.holds, "{}", nf.check.detail);
        let (lo, hi) = nf.model_offset.unwrap();
        assert!(lo > 0.0 && lo == hi);
        assert!(nf.contradicted_by().is_none(), "it holds");
        assert!(!natural_frequency(&[]).check.holds);
        assert!(natural_frequency(&[]).contradicted_by().is_none());
        // at N = 0.5 the model itself puts f_r at about half of f_n (Eq 1.2): a
        // measured offset as large fails, and the model fails it too
        let low_n = |f_r: f64| SweepCurve {
            resonance: res(0.4, 1e-3, 10.0, f_r, 0.5),
            ..curve(10.0, f_r)
        };
        let nf = natural_frequency(&[low_n(1.2)]);
        assert!(!nf.check.holds);
        assert!(nf.contradicted_by().unwrap().starts_with("Eq 1.2"));
        // an offset the model does not expect (N = 20: 0.1 %) is the run's own
        let high_n = SweepCurve {
            resonance: res(0.4, 1e-3, 10.0, 1.2, 20.0),
            ..curve(10.0, 1.2)
        };
        let nf = natural_frequency(&[high_n]);
        assert!(!nf.check.holds && nf.contradicted_by().is_none());
    }

    #[test]
    fn curves_are_matched_on_configuration_and_amplitude() {
        let m = [
            res(0.4, 1e-3, 10.0, 2.0, 1.0),
            res(0.4, 1e-3, 13.0, 1.9, 1.0),
        ];
        let s = [
            res(0.4 + 1e-13, 1e-3, 10.0, 2.2, 1.0),
            res(0.6, 1e-3, 13.0, 3.0, 1.0),
        ];
        let r = matched(&m, &s, |c| c.f_r_hz);
        assert_eq!(
            (r.measured.clone(), r.simulated.clone()),
            (vec![2.0], vec![2.2])
        );
        assert!((r.stats.unwrap().max_relative - 0.1).abs() < 1e-12);
    }

    #[test]
    fn a_line_needs_three_curves() {
        let c: Vec<CurveResonance> = (1..=3)
            .map(|i| res(0.4, 1e-3, 10.0, 2.0, i as f64))
            .collect();
        let (fit, n) = q_against_n(&c, |c| c.q_half_power).unwrap();
        assert_eq!(n, 3);
        assert!(fit.slope.value.abs() < 1e-12);
        assert!(q_against_n(&c[..2], |c| c.q_half_power).is_none());
    }
}
