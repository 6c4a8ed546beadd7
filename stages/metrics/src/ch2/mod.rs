//! Chapter 2 metrics: the Table 2.2 configuration selection (§2.3.2), time to
//! 95 % amplitude t̂95 (§2.3.3), actual N from measured amplitudes
//! (Table 2.3), the crossflow metrics of §2.3.4, and the tradeoffs of N
//! gathered from all three (Fig 2.7).

pub mod cross_flow;
pub mod findings;
pub mod step_response;
pub mod t95_trends;
pub mod table_2_2_check;
pub mod tradeoffs;

use std::f64::consts::PI;

use serde::{Deserialize, Serialize};
use springwing_signal::peaks::ExpRiseFit;
use springwing_signal::sine_fit::SineFit;

use crate::damping::{Spread, spread};
use crate::dimensionless::{amplitude_for_weis_fogh, series_resonance_hz_from_n, weis_fogh_number};

/// A labelled hardware value (inertia in kg m² or stiffness in N m/rad).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Labeled {
    pub label: String,
    pub value: f64,
}

impl Labeled {
    pub fn new(label: &str, value: f64) -> Self {
        Self {
            label: label.into(),
            value,
        }
    }
}

/// Table 2.1 inertias IA–ID (kg m²).
pub fn table_2_1_inertias() -> Vec<Labeled> {
    vec![
        Labeled::new("IA", 0.00105),
        Labeled::new("IB", 0.00149),
        Labeled::new("IC", 0.00233),
        Labeled::new("ID", 0.00476),
    ]
}

/// Table 2.1 springs K1–K3 (N m/rad).
pub fn table_2_1_springs() -> Vec<Labeled> {
    vec![
        Labeled::new("K1", 0.164),
        Labeled::new("K2", 0.416),
        Labeled::new("K3", 0.632),
    ]
}

/// Definition of the mean tip speed in `Re = Ū_tip c̄/ν` (not defined in the
/// text).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum TipSpeed {
    /// `2θ0 f R` — the mean tip speed if θ0 were the peak-to-peak stroke
    /// (§2.2.1's wording); the only convention under which every Table 2.2
    /// row passes the Re filter.
    TwoThetaFR,
    /// `4θ0 f R` — the true mean tip speed for a zero-to-peak amplitude θ0;
    /// excludes every N = 1 configuration (K1 + IA gives Re ≈ 18 800).
    FourThetaFR,
    /// `2πθ0 f R` — the peak tip speed.
    Peak,
}

impl TipSpeed {
    pub fn speed(&self, theta0: f64, f: f64, r: f64) -> f64 {
        match self {
            TipSpeed::TwoThetaFR => 2.0 * theta0 * f * r,
            TipSpeed::FourThetaFR => 4.0 * theta0 * f * r,
            TipSpeed::Peak => 2.0 * PI * theta0 * f * r,
        }
    }
}

/// Constraints of §2.3.2 steps 1–3.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SelectionConstraints {
    /// Γ (kg m²); the text's 1.07e-3.
    pub drag_coefficient: f64,
    /// Step 1: exclude θ0 above this (60°).
    pub max_amplitude_deg: f64,
    /// Control limit "≈ 30–120° peak-to-peak": exclude θ0 below this
    /// (15°); `None` disables. Not one of the numbered steps, but stated in
    /// the same section.
    pub min_amplitude_deg: Option<f64>,
    /// Step 2: resonant frequency bounds (1–3 Hz).
    pub min_frequency_hz: f64,
    pub max_frequency_hz: f64,
    /// Step 3: Reynolds-number ceiling (≈ 15 000).
    pub max_reynolds: f64,
    /// Wing length and chord (10 cm, 3.6 cm).
    pub span_m: f64,
    pub chord_m: f64,
    /// ν (m²/s); not given in the text, water at 20 °C assumed.
    pub kinematic_viscosity: f64,
    pub tip_speed: TipSpeed,
}

impl Default for SelectionConstraints {
    fn default() -> Self {
        Self {
            drag_coefficient: 1.07e-3,
            max_amplitude_deg: 60.0,
            min_amplitude_deg: Some(15.0),
            min_frequency_hz: 1.0,
            max_frequency_hz: 3.0,
            max_reynolds: 15_000.0,
            span_m: 0.10,
            chord_m: 0.036,
            kinematic_viscosity: 1.0e-6,
            tip_speed: TipSpeed::TwoThetaFR,
        }
    }
}

/// Why a configuration was excluded.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Exclusion {
    AmplitudeAbove,
    AmplitudeBelow,
    FrequencyOutOfRange,
    ReynoldsAbove,
}

/// One (spring, inertia) configuration for a target N.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Candidate {
    pub n: f64,
    pub spring: String,
    pub inertia: String,
    pub stiffness: f64,
    pub inertia_value: f64,
    /// θ0 = I/(ΓN), zero-to-peak.
    pub amplitude_rad: f64,
    pub amplitude_deg: f64,
    /// Eq A.15.
    pub f_r_hz: f64,
    pub reynolds: f64,
    /// `None` if the configuration survives steps 1–3.
    pub excluded: Option<Exclusion>,
}

/// Steps 1–3 for one target N: every spring × inertia with its exclusion.
pub fn candidates(
    n: f64,
    inertias: &[Labeled],
    springs: &[Labeled],
    c: &SelectionConstraints,
) -> Vec<Candidate> {
    let mut out = Vec::new();
    for i in inertias {
        let th = amplitude_for_weis_fogh(i.value, c.drag_coefficient, n);
        let deg = th.to_degrees();
        for k in springs {
            let f = series_resonance_hz_from_n(k.value, i.value, n);
            let re = c.tip_speed.speed(th, f, c.span_m) * c.chord_m / c.kinematic_viscosity;
            let excluded = if deg > c.max_amplitude_deg {
                Some(Exclusion::AmplitudeAbove)
            } else if c.min_amplitude_deg.is_some_and(|m| deg < m) {
                Some(Exclusion::AmplitudeBelow)
            } else if f > c.max_frequency_hz || f < c.min_frequency_hz {
                Some(Exclusion::FrequencyOutOfRange)
            } else if re > c.max_reynolds {
                Some(Exclusion::ReynoldsAbove)
            } else {
                None
            };
            out.push(Candidate {
                n,
                spring: k.label.clone(),
                inertia: i.label.clone(),
                stiffness: k.value,
                inertia_value: i.value,
                amplitude_rad: th,
                amplitude_deg: deg,
                f_r_hz: f,
                reynolds: re,
                excluded,
            });
        }
    }
    out
}

/// Step 4 ("select a configuration … from the non-excluded configurations")
/// is not a rule in the text; these are explicit stand-ins.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum SelectionPolicy {
    /// Find the narrowest Reynolds-number window containing a survivor for
    /// every N ("we seek to minimize the range of Reynolds number across
    /// tests"), then take the survivor with the highest f_r inside it.
    /// Reproduces the spring and inertia of 7 of the 10 Table 2.2 rows.
    MinReynoldsRangeMaxFrequency,
    /// Same window, then the survivor with Re nearest the window centre.
    MinReynoldsRangeCentre,
}

/// Result of [`select_configurations`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Selection {
    pub policy: SelectionPolicy,
    /// Per target N (same order as requested): all candidates with exclusions.
    pub candidates: Vec<Vec<Candidate>>,
    /// Chosen configuration per N (`None` if nothing survived).
    pub chosen: Vec<Option<Candidate>>,
    /// The Reynolds window `[lo, hi]` (if every N has a survivor).
    pub reynolds_window: Option<[f64; 2]>,
}

/// Run §2.3.2 for the target values `ns`.
pub fn select_configurations(
    ns: &[f64],
    inertias: &[Labeled],
    springs: &[Labeled],
    c: &SelectionConstraints,
    policy: SelectionPolicy,
) -> Selection {
    let all: Vec<Vec<Candidate>> = ns
        .iter()
        .map(|&n| candidates(n, inertias, springs, c))
        .collect();
    let surv: Vec<Vec<&Candidate>> = all
        .iter()
        .map(|v| v.iter().filter(|c| c.excluded.is_none()).collect())
        .collect();
    let window = if surv.iter().all(|s| !s.is_empty()) {
        // narrowest window: for each candidate Re as the lower bound, the
        // upper bound is the max over N of the smallest Re ≥ lo
        let mut best: Option<[f64; 2]> = None;
        for lo in surv.iter().flatten().map(|c| c.reynolds) {
            let hi = surv
                .iter()
                .map(|s| {
                    s.iter()
                        .map(|c| c.reynolds)
                        .filter(|&r| r >= lo)
                        .fold(f64::INFINITY, f64::min)
                })
                .fold(f64::NEG_INFINITY, f64::max);
            if hi.is_finite() && best.is_none_or(|b| hi - lo < b[1] - b[0]) {
                best = Some([lo, hi]);
            }
        }
        best
    } else {
        None
    };
    let chosen = surv
        .iter()
        .map(|s| {
            let pool: Vec<&&Candidate> = s
                .iter()
                .filter(|c| {
                    window.is_none_or(|w| c.reynolds >= w[0] - 1e-9 && c.reynolds <= w[1] + 1e-9)
                })
                .collect();
            let pick = match policy {
                SelectionPolicy::MinReynoldsRangeMaxFrequency => pool
                    .into_iter()
                    .max_by(|a, b| a.f_r_hz.total_cmp(&b.f_r_hz)),
                SelectionPolicy::MinReynoldsRangeCentre => {
                    let mid = window.map_or(0.0, |w| 0.5 * (w[0] + w[1]));
                    pool.into_iter().min_by(|a, b| {
                        (a.reynolds - mid)
                            .abs()
                            .total_cmp(&(b.reynolds - mid).abs())
                    })
                }
            };
            pick.map(|c| (*c).clone())
        })
        .collect();
    Selection {
        policy,
        candidates: all,
        chosen,
        reynolds_window: window,
    }
}

/// A row of Table 2.2 as printed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Table22Row {
    pub n: f64,
    pub spring: &'static str,
    pub inertia: &'static str,
    pub amplitude_deg: f64,
    pub frequency_hz: f64,
}

/// Table 2.2 exactly as printed (amplitude = half the peak-to-peak stroke).
pub fn table_2_2() -> Vec<Table22Row> {
    let rows = [
        (1.0, "K1", "IA", 56.2, 1.33),
        (2.0, "K1", "IB", 40.0, 1.40),
        (3.0, "K2", "IA", 18.7, 2.89),
        (4.0, "K2", "IB", 20.0, 2.51),
        (5.0, "K2", "IC", 25.0, 2.05),
        (6.0, "K3", "ID", 42.5, 1.45),
        (7.0, "K3", "ID", 36.8, 1.45),
        (8.0, "K3", "ID", 31.8, 1.80),
        (9.0, "K3", "ID", 28.3, 1.81),
        (10.0, "K3", "ID", 25.5, 1.82),
    ];
    rows.iter()
        .map(
            |&(n, spring, inertia, amplitude_deg, frequency_hz)| Table22Row {
                n,
                spring,
                inertia,
                amplitude_deg,
                frequency_hz,
            },
        )
        .collect()
}

/// θ0 = I/(ΓN) (§2.3.2 step 1) and the Eq A.15 resonance of one printed
/// Table 2.2 configuration (its spring and inertia from Table 2.1).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Table22ClosedForm {
    pub n: f64,
    pub amplitude_deg: f64,
    pub frequency_hz: f64,
}

/// [`Table22ClosedForm`] of every printed row, with drag coefficient Γ.
pub fn table_2_2_closed_forms(drag_coefficient: f64) -> Vec<Table22ClosedForm> {
    let inertias = table_2_1_inertias();
    let springs = table_2_1_springs();
    table_2_2()
        .iter()
        .map(|row| {
            let i = inertias.iter().find(|i| i.label == row.inertia).unwrap();
            let k = springs.iter().find(|k| k.label == row.spring).unwrap();
            Table22ClosedForm {
                n: row.n,
                amplitude_deg: amplitude_for_weis_fogh(i.value, drag_coefficient, row.n)
                    .to_degrees(),
                frequency_hz: series_resonance_hz_from_n(k.value, i.value, row.n),
            }
        })
        .collect()
}

/// Check of one printed Table 2.2 row against §2.3.2.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Table22Check {
    pub n: f64,
    /// The printed configuration survives steps 1–3.
    pub printed_survives: bool,
    /// θ0 = I/(ΓN) for the printed inertia (deg) and whether it is within the
    /// tolerance of the printed amplitude.
    pub amplitude_deg: f64,
    pub amplitude_matches: bool,
    /// Eq A.15 for the printed spring and inertia, and whether it is within
    /// the tolerance of the printed frequency.
    pub frequency_hz: f64,
    pub frequency_matches: bool,
    /// Springs (with the printed inertia) whose Eq A.15 frequency is within
    /// the tolerance of the printed one.
    pub springs_matching_frequency: Vec<String>,
    /// The policy's choice equals the printed spring and inertia.
    pub policy_matches: bool,
}

/// Tolerances for comparing computed with printed Table 2.2 values. The
/// printed values are neither consistently rounded nor truncated (θ0 = 39.89°
/// is printed 40.0, 31.86° is printed 31.8; f_r = 1.806 Hz is printed 1.80,
/// 2.049 Hz is printed 2.05), hence the defaults 0.15° and 0.01 Hz.
pub const TABLE_2_2_AMPLITUDE_TOL_DEG: f64 = 0.15;
pub const TABLE_2_2_FREQUENCY_TOL_HZ: f64 = 0.01;

/// Check every printed row against `selection` (which must have been run for
/// N = 1…10 with the Table 2.1 hardware), with the default tolerances.
pub fn check_table_2_2(selection: &Selection, c: &SelectionConstraints) -> Vec<Table22Check> {
    check_table_2_2_with(
        selection,
        c,
        TABLE_2_2_AMPLITUDE_TOL_DEG,
        TABLE_2_2_FREQUENCY_TOL_HZ,
    )
}

/// [`check_table_2_2`] with explicit tolerances.
pub fn check_table_2_2_with(
    selection: &Selection,
    c: &SelectionConstraints,
    amplitude_tol_deg: f64,
    frequency_tol_hz: f64,
) -> Vec<Table22Check> {
    let inertias = table_2_1_inertias();
    let springs = table_2_1_springs();
    let closed = table_2_2_closed_forms(c.drag_coefficient);
    table_2_2()
        .iter()
        .enumerate()
        .map(|(idx, row)| {
            let i = inertias.iter().find(|i| i.label == row.inertia).unwrap();
            let (amp, f) = (closed[idx].amplitude_deg, closed[idx].frequency_hz);
            let cand = candidates(row.n, &inertias, &springs, c);
            let printed_survives = cand.iter().any(|x| {
                x.spring == row.spring && x.inertia == row.inertia && x.excluded.is_none()
            });
            let springs_matching_frequency = springs
                .iter()
                .filter(|s| {
                    (series_resonance_hz_from_n(s.value, i.value, row.n) - row.frequency_hz).abs()
                        <= frequency_tol_hz
                })
                .map(|s| s.label.clone())
                .collect();
            let policy_matches = selection
                .chosen
                .get(idx)
                .and_then(|c| c.as_ref())
                .is_some_and(|c| c.spring == row.spring && c.inertia == row.inertia);
            Table22Check {
                n: row.n,
                printed_survives,
                amplitude_deg: amp,
                amplitude_matches: (amp - row.amplitude_deg).abs() <= amplitude_tol_deg,
                frequency_hz: f,
                frequency_matches: (f - row.frequency_hz).abs() <= frequency_tol_hz,
                springs_matching_frequency,
                policy_matches,
            }
        })
        .collect()
}

/// Time to 95 % of the final amplitude in wing strokes,
/// `t̂95 = −ln(0.05) λ⁻¹ f_r` (§2.3.3).
pub fn t95_strokes(lambda: f64, f_r_hz: f64) -> f64 {
    -(0.05f64).ln() / lambda * f_r_hz
}

/// t̂95 from an exponential envelope fit.
pub fn t95_from_fit(fit: &ExpRiseFit, f_r_hz: f64) -> f64 {
    t95_strokes(fit.lambda.value, f_r_hz)
}

/// How sure one t̂95 is ([`t95_uncertainty`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct T95Uncertainty {
    /// Lag-1 autocorrelation of the envelope fit's residuals (small-sample
    /// bias corrected, held in [0, 0.95]).
    pub residual_lag1: f64,
    /// Half strokes fitted, and as many independent ones as they are worth
    /// for the rate (n (1 − ρρ_J)/(1 + ρρ_J)).
    pub n: usize,
    pub n_eff: f64,
    /// Standard errors of the rate λ (1/s) and of ln t̂95.
    pub lambda_se: f64,
    pub log_t95_se: f64,
    /// 95 % interval of t̂95 (wing strokes).
    pub ci95: [f64; 2],
}

/// Standard error of the mean of a portion's final stroke amplitudes: the
/// half-stroke peaks (times `t`, values `y`) in `[from, to)`, averaged in
/// consecutive pairs (one up and one down stroke: a centre offset of the
/// stroke cancels), over the number of pairs. 0 with fewer than two pairs.
pub fn final_amplitude_se(t: &[f64], y: &[f64], from: f64, to: f64) -> f64 {
    let tail: Vec<f64> = t
        .iter()
        .zip(y)
        .filter(|(t, _)| **t >= from && **t < to)
        .map(|(_, y)| *y)
        .collect();
    let pairs: Vec<f64> = tail.chunks_exact(2).map(|c| 0.5 * (c[0] + c[1])).collect();
    let n = pairs.len();
    if n < 2 {
        return 0.0;
    }
    let m = pairs.iter().sum::<f64>() / n as f64;
    let var = pairs.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (n - 1) as f64;
    (var / n as f64).sqrt()
}

/// Uncertainty of t̂95 from the envelope fit `y = θ0(1 − e^(−λt))` (θ0
/// held at the final amplitude) to the half-stroke peaks `(t, y)`.
///
/// Two things the fit's own covariance leaves out make t̂95 uncertain:
/// * the peaks' deviations from the envelope are not independent: stroke
///   amplitudes wander over several strokes, and after the zero-phase
///   Butterworth filter neighbouring peaks share noise. With residuals of
///   lag-1 autocorrelation ρ and a rate sensitivity J_i = ∂y_i/∂λ of lag-1
///   autocorrelation ρ_J, the variance of a least-squares coefficient under
///   AR(1) errors is σ²/ΣJ² · (1 + ρρ_J)/(1 − ρρ_J), and the half strokes
///   are worth n (1 − ρρ_J)/(1 + ρρ_J) independent ones for the t quantile;
/// * θ0 is itself measured (standard error `theta0_se`), and after the step
///   so is the start-up amplitude the rise is counted from (`base_se`; the
///   peaks and θ0 are both taken relative to it). Their errors move λ by
///   the implicit derivative of the normal equation, dλ/dθ0 = −Σ g J / Σ J²
///   with g = 1 − e^(−λt), and dλ/db = −Σ (1 − g) J / Σ J².
///
/// The interval is taken on ln t̂95 (t̂95 > 0, and 1/λ is skewed).
pub fn t95_uncertainty(
    t: &[f64],
    y: &[f64],
    theta0: f64,
    lambda: f64,
    f_hz: f64,
    theta0_se: f64,
    base_se: f64,
) -> Result<T95Uncertainty, crate::MetricError> {
    crate::check_len(t.len(), y.len())?;
    let n = t.len();
    if n < 3 {
        return Err(springwing_signal::SignalError::TooShort { needed: 3, got: n }.into());
    }
    let g: Vec<f64> = t.iter().map(|&t| 1.0 - (-lambda * t).exp()).collect();
    let j: Vec<f64> = t
        .iter()
        .map(|&t| theta0 * t * (-lambda * t).exp())
        .collect();
    let r: Vec<f64> = y.iter().zip(&g).map(|(y, g)| y - theta0 * g).collect();
    let lag1 = |v: &[f64]| {
        let ss: f64 = v.iter().map(|x| x * x).sum();
        if ss > 0.0 {
            v.windows(2).map(|w| w[0] * w[1]).sum::<f64>() / ss
        } else {
            0.0
        }
    };
    // E[ρ̂] ≈ ρ − (1 + 3ρ)/n for an AR(1) series of length n
    let rho_hat = lag1(&r);
    let rho = (rho_hat + (1.0 + 3.0 * rho_hat) / n as f64).clamp(0.0, 0.95);
    let rho_j = lag1(&j).clamp(0.0, 1.0);
    let c = (1.0 + rho * rho_j) / (1.0 - rho * rho_j);
    let sjj: f64 = j.iter().map(|x| x * x).sum();
    let s2 = r.iter().map(|x| x * x).sum::<f64>() / (n - 1) as f64;
    let d_theta0 = -g.iter().zip(&j).map(|(g, j)| g * j).sum::<f64>() / sjj;
    let d_base = -g.iter().zip(&j).map(|(g, j)| (1.0 - g) * j).sum::<f64>() / sjj;
    let var = s2 / sjj * c + (d_theta0 * theta0_se).powi(2) + (d_base * base_se).powi(2);
    let lambda_se = var.sqrt();
    let log_t95_se = lambda_se / lambda;
    let n_eff = n as f64 / c;
    let dof = ((n_eff.floor() as usize).saturating_sub(1)).max(1);
    let q = springwing_signal::fits::t_quantile(0.95, dof)?;
    let t95 = t95_strokes(lambda, f_hz);
    Ok(T95Uncertainty {
        residual_lag1: rho,
        n,
        n_eff,
        lambda_se,
        log_t95_se,
        ci95: [t95 * (-q * log_t95_se).exp(), t95 * (q * log_t95_se).exp()],
    })
}

/// Linear-oscillator rise time to the fraction `1 − ε` in natural periods,
/// `t̂_p = −ln(ε) Q/π` (Eq 2.18).
pub fn linear_oscillator_rise_periods(q: f64, epsilon: f64) -> f64 {
    -epsilon.ln() * q / PI
}

/// Actual N of repeated runs at one target (Table 2.3): `N = I/(Γθ0)` from
/// each measured amplitude, mean ± sample SD.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ActualN {
    pub goal: f64,
    pub values: Spread,
}

pub fn actual_n(goal: f64, inertia: f64, drag_coefficient: f64, amplitudes_rad: &[f64]) -> ActualN {
    let ns: Vec<f64> = amplitudes_rad
        .iter()
        .map(|&a| weis_fogh_number(inertia, drag_coefficient, a))
        .collect();
    ActualN {
        goal,
        values: spread(&ns),
    }
}

/// Crossflow metrics of one configuration (§2.3.4).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Crossflow {
    /// Sine-fit RMSE normalised by the fitted amplitude, without and with flow.
    pub nrmse_no_flow: f64,
    pub nrmse_flow: f64,
    /// `A_flow / A_no_flow` (the text reports a mean of ≈ 0.84).
    pub relative_amplitude: f64,
    /// `A_flow / A_no_flow − 1` (≈ −0.164).
    pub amplitude_change: f64,
}

pub fn crossflow(no_flow: &SineFit, flow: &SineFit) -> Crossflow {
    let r = flow.amplitude / no_flow.amplitude;
    Crossflow {
        nrmse_no_flow: no_flow.nrmse,
        nrmse_flow: flow.nrmse,
        relative_amplitude: r,
        amplitude_change: r - 1.0,
    }
}

/// Options of [`analyze_transient`] (§2.3.3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TransientOptions {
    /// Drive periods before the input step (15) and after it (15).
    pub periods_per_portion: f64,
    /// Final amplitude θ0 of each portion: sine fit of its last periods (5).
    pub fit_last_periods: f64,
    /// ... ending this many periods before the portion's end (0.5): the
    /// step portion ends with the record, where the zero-phase filter's edge
    /// bends the last fraction of a period (its amplitude came out 0.3 % off
    /// the true one). Both portions use the same window.
    #[serde(default = "default_final_margin")]
    pub final_margin_periods: f64,
    /// Hold θ0 of the exponential at the sine-fit amplitude (the text fits the
    /// sine first, then "an exponential curve f(t) = θ0(1 − e^(−λt))");
    /// `false` fits θ0 too.
    pub fix_theta0: bool,
    pub sine: springwing_signal::sine_fit::SineFitOptions,
}

fn default_final_margin() -> f64 {
    0.5
}

impl Default for TransientOptions {
    fn default() -> Self {
        Self {
            periods_per_portion: 15.0,
            fit_last_periods: 5.0,
            final_margin_periods: default_final_margin(),
            fix_theta0: true,
            sine: Default::default(),
        }
    }
}

/// One portion (start-up or after the step) of an Experiment 1 run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PortionResult {
    /// Sine fit of the last periods of the portion.
    pub sine: SineFit,
    /// Envelope fit. For the step portion it is fitted to the growth above
    /// the start-up amplitude, `|θ|peaks − θ0,start = Δθ0(1 − e^(−λt))` with
    /// `Δθ0 = θ0,step − θ0,start` (the text writes the same θ0(1 − e^(−λt))
    /// for both portions without saying how the non-zero initial amplitude is
    /// handled).
    pub envelope: ExpRiseFit,
    /// Peak times (s, from the portion start) and |θ| values used.
    pub peak_times: Vec<f64>,
    pub peak_values: Vec<f64>,
    /// t̂95 in wing strokes, `−ln(0.05) λ⁻¹ f_r`.
    pub t95_strokes: f64,
    /// Its uncertainty and 95 % interval ([`t95_uncertainty`]).
    pub t95: T95Uncertainty,
    /// Standard error of the final amplitude ([`final_amplitude_se`]).
    pub amplitude_se: f64,
    /// N from the portion's final amplitude.
    pub weis_fogh: f64,
}

/// Start-up and step portions of one run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TransientResult {
    pub start: PortionResult,
    pub step: PortionResult,
}

/// Analyse one Experiment 1 run: uniformly sampled wing angle `theta` (rad)
/// at rate `fs`, drive starting at sample 0 with frequency `f_hz` (the
/// configuration's f_r), the step after `periods_per_portion` periods.
pub fn analyze_transient(
    theta: &[f64],
    fs: f64,
    f_hz: f64,
    inertia: f64,
    drag_coefficient: f64,
    opts: &TransientOptions,
) -> Result<TransientResult, crate::MetricError> {
    use springwing_signal::peaks::{PeakOptions, abs_peaks, exp_rise_fit};
    use springwing_signal::sine_fit::sine_fit_uniform;
    let per = fs / f_hz;
    let len = (opts.periods_per_portion * per).round() as usize;
    if theta.len() < 2 * len {
        return Err(springwing_signal::SignalError::TooShort {
            needed: 2 * len,
            got: theta.len(),
        }
        .into());
    }
    let tail = (opts.fit_last_periods * per).round() as usize;
    let margin = (opts.final_margin_periods * per).round() as usize;
    if tail + margin > len {
        return Err(crate::MetricError::Invalid(format!(
            "final amplitude over {} periods ending {} before the end of a {}-period portion",
            opts.fit_last_periods, opts.final_margin_periods, opts.periods_per_portion
        )));
    }
    let portion =
        |s: usize, base: f64, base_se: f64| -> Result<PortionResult, crate::MetricError> {
            let seg = &theta[s..s + len];
            let final_from = len - margin - tail;
            let sine = sine_fit_uniform(&seg[final_from..len - margin], fs, 0.0, &opts.sine)?;
            let t: Vec<f64> = (0..len).map(|i| i as f64 / fs).collect();
            let (pt, pv) = abs_peaks(
                &t,
                seg,
                &PeakOptions {
                    distance: Some((0.4 * per) as usize),
                    ..Default::default()
                },
            )?;
            let y: Vec<f64> = pv.iter().map(|v| v - base).collect();
            let target = sine.amplitude - base;
            let envelope = exp_rise_fit(&pt, &y, opts.fix_theta0.then_some(target))?;
            let amplitude_se =
                final_amplitude_se(&pt, &pv, final_from as f64 / fs, (len - margin) as f64 / fs);
            // θ0 held: its error is the final amplitude's; fitted, the fit's
            // residuals carry it
            let theta0_se = if opts.fix_theta0 { amplitude_se } else { 0.0 };
            let t95 = t95_uncertainty(
                &pt,
                &y,
                envelope.theta0.value,
                envelope.lambda.value,
                f_hz,
                theta0_se,
                base_se,
            )?;
            Ok(PortionResult {
                t95_strokes: t95_from_fit(&envelope, f_hz),
                t95,
                amplitude_se,
                weis_fogh: weis_fogh_number(inertia, drag_coefficient, sine.amplitude),
                sine,
                envelope,
                peak_times: pt,
                peak_values: pv,
            })
        };
    let start = portion(0, 0.0, 0.0)?;
    let step = portion(len, start.sine.amplitude, start.amplitude_se)?;
    Ok(TransientResult { start, step })
}
