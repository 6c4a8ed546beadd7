//! The thesis's findings on the Ch1 sweep, tested on its trial and
//! resonance tables: the resonance ridge and peak gain against amplitude
//! (Fig 1.5), dynamic efficiency at most 1 and maximal along the resonance
//! (Fig 1.7), Q linear in N (Eq 1.24, Fig 1.8a) and the optimal stiffness
//! relation (Eq 1.25, Fig 1.8b).

use springwing_signal::fits::{GoodnessOfFit, LinearFit, linear_fit};

use crate::ch1::{
    CurvePoint, efficiency_peak_offset, efficiency_peak_shift, eq125_goodness,
    gain_peak_locus_goodness, peak_gain_at_lowest_amplitude, ridge_bends_to_lower_frequency,
};
use crate::ch1_model::SimTestRow;
use crate::ch1_sweep::{CurveResonance, GRID_TOLERANCE, SweepCurve, TrialRow};
use crate::{Check, MetricError};

/// The sweep's frequency step (Hz): η peaks "at" resonance within one step.
pub const SWEEP_FREQUENCY_STEP_HZ: f64 = 0.2;
/// η is "maximal along the resonance curves" when this many tenths of the
/// curves have their η peak within one step of the resonance.
pub const NEAR_RESONANCE_TENTHS: usize = 9;
/// Eq 1.24 "linear": a positive slope beyond its 95 % interval and at least this R².
pub const EQ1_24_MIN_R_SQUARED: f64 = 0.5;
/// Eq 1.25 "followed": at least this R² (the thesis reports 0.868).
pub const EQ1_25_MIN_R_SQUARED: f64 = 0.8;
/// Weis-Fogh numbers of the insects §1.5.1 applies Eq 1.24 to.
pub const INSECT_WEIS_FOGH: [(&str, f64); 3] =
    [("fruitfly", 1.0), ("hawkmoth", 3.6), ("bumblebee", 3.1)];

impl CurveResonance {
    /// Analysed, with its peak inside the tested range.
    pub fn bracketed(&self) -> bool {
        self.status == "ok"
    }
}

/// Fig 1.5's curves: bracketed, with a resonance and a peak gain.
pub fn curve_points(curves: &[SweepCurve]) -> Vec<CurvePoint> {
    curves
        .iter()
        .filter(|c| {
            let r = &c.resonance;
            r.bracketed() && r.f_r_hz.is_finite() && r.peak_gain.is_finite()
        })
        .map(|c| CurvePoint {
            config: format!("{}_{}", c.spring, c.inertia),
            phi0_deg: c.resonance.phi0_deg,
            f_r_hz: c.resonance.f_r_hz,
            peak_gain: c.resonance.peak_gain,
        })
        .collect()
}

/// Fig 1.5: "resonant frequency decreases as motor amplitude increases".
pub fn ridge_check(pts: &[CurvePoint]) -> Check {
    let (n, ok) = ridge_bends_to_lower_frequency(pts);
    Check {
        holds: n > 0 && ok == n,
        detail: format!(
            "{ok} of {n} configurations with two or more bracketed resonances: f_r at the largest amplitude below f_r at the smallest, negative slope of f_r against amplitude"
        ),
    }
}

/// Fig 1.5: "peak G_K at the lowest actuation amplitudes for all combinations".
pub fn peak_gain_check(pts: &[CurvePoint]) -> Check {
    let (n, ok) = peak_gain_at_lowest_amplitude(pts);
    Check {
        holds: n > 0 && ok == n,
        detail: format!(
            "{ok} of {n} configurations have their largest peak gain at their smallest bracketed amplitude"
        ),
    }
}

/// Fig 1.7's two findings and the numbers its caption and scorecard give.
#[derive(Debug, Clone, PartialEq)]
pub struct EfficiencyFindings {
    /// η = W_aero/W_tot is at most 1.
    pub at_most_one: Check,
    /// η is maximal along the resonance curves.
    pub along_resonance: Check,
    /// Median of each curve's η-peak frequency minus its resonance (Hz).
    pub median_shift_hz: Option<f64>,
    /// Share of the simulated curves whose η peaks within one step.
    pub model_share: Option<f64>,
}

/// Tests Fig 1.7's findings on the analysed trials and the measured
/// curves, and counts the same on the thesis's own model (the simulated
/// sweep and its curves, analysed by the same code).
pub fn efficiency_findings(
    trials: &[TrialRow],
    curves: &[SweepCurve],
    model: &[SimTestRow],
    model_curves: &[CurveResonance],
) -> EfficiencyFindings {
    let ok_eta: Vec<f64> = trials
        .iter()
        .filter(|t| t.ok() && t.eta.is_finite())
        .map(|t| t.eta)
        .collect();
    let above = ok_eta.iter().filter(|e| **e > 1.0).count();
    let eta_max = ok_eta.iter().copied().fold(f64::NAN, f64::max);
    let step = SWEEP_FREQUENCY_STEP_HZ;
    let (mut n_curves, mut near, mut shifts) = (0usize, 0usize, Vec::new());
    for c in curves
        .iter()
        .filter(|c| c.resonance.bracketed() && c.resonance.f_r_hz.is_finite())
    {
        let rows: Vec<&TrialRow> = trials
            .iter()
            .filter(|t| {
                t.ok()
                    && t.spring == c.spring
                    && t.inertia == c.inertia
                    && (t.phi0_deg - c.resonance.phi0_deg).abs() < GRID_TOLERANCE
            })
            .collect();
        let f: Vec<f64> = rows.iter().map(|t| t.f_hz).collect();
        let e: Vec<f64> = rows.iter().map(|t| t.eta).collect();
        if let Some(d) = efficiency_peak_shift(&f, &e, c.resonance.f_r_hz) {
            n_curves += 1;
            shifts.push(d);
            if d.abs() <= step + 1e-9 {
                near += 1;
            }
        }
    }
    shifts.sort_by(f64::total_cmp);
    let median = (!shifts.is_empty()).then(|| shifts[shifts.len() / 2]);
    let shift = match median {
        Some(m) => format!(
            "; median η-peak frequency minus resonance {m:+.2} Hz ({} of {} below)",
            shifts.iter().filter(|d| **d < -1e-9).count(),
            shifts.len()
        ),
        None => String::new(),
    };
    let (n_model, near_model) = model_near_resonance(model, model_curves);
    let model_text = if n_model > 0 {
        format!(
            "; the thesis's own model (Eq 1.2 simulated on the same grid and analysed identically) has {near_model} of {n_model}"
        )
    } else {
        String::new()
    };
    EfficiencyFindings {
        at_most_one: Check {
            holds: !ok_eta.is_empty() && above == 0,
            detail: format!(
                "{above} of {} analysed trials above 1; largest η {eta_max:.3}",
                ok_eta.len()
            ),
        },
        along_resonance: Check {
            holds: n_curves > 0 && near * 10 >= n_curves * NEAR_RESONANCE_TENTHS,
            detail: format!(
                "{near} of {n_curves} bracketed curves have their largest η within one frequency step ({step} Hz) of their resonance (holds for ≥ 90 %){shift}{model_text}"
            ),
        },
        median_shift_hz: median,
        model_share: (n_model > 0).then(|| near_model as f64 / n_model as f64),
    }
}

/// (curves, curves whose η peaks within one step of the resonance) on the
/// simulated sweep.
fn model_near_resonance(model: &[SimTestRow], curves: &[CurveResonance]) -> (usize, usize) {
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b.abs().max(1.0);
    let (mut n, mut near) = (0usize, 0usize);
    for c in curves
        .iter()
        .filter(|c| c.status == "ok" && c.f_r_hz.is_finite())
    {
        let rows: Vec<&SimTestRow> = model
            .iter()
            .filter(|p| {
                p.ok()
                    && close(p.k_s, c.k_s)
                    && close(p.i_t, c.i_t)
                    && close(p.phi0_deg, c.phi0_deg)
            })
            .collect();
        let f: Vec<f64> = rows.iter().map(|p| p.f_hz).collect();
        let e: Vec<f64> = rows.iter().map(|p| p.eta).collect();
        if let Some(d) = efficiency_peak_offset(&f, &e, c.f_r_hz) {
            n += 1;
            if d <= SWEEP_FREQUENCY_STEP_HZ + 1e-9 {
                near += 1;
            }
        }
    }
    (n, near)
}

/// Eq 1.24 `Q = c1 N + c2` on the bracketed curves with both values
/// (Q at half power, [`CurveResonance::q_half_power`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Eq124 {
    pub n: Vec<f64>,
    pub q: Vec<f64>,
    /// The line; `None` with fewer than three curves (no fit is drawn).
    pub fit: Option<LinearFit>,
}

/// Fits Eq 1.24 to the bracketed curves.
pub fn eq1_24(curves: &[CurveResonance]) -> Result<Eq124, MetricError> {
    let (n, q): (Vec<f64>, Vec<f64>) = curves
        .iter()
        .filter(|c| c.bracketed() && c.n.is_finite() && c.q_half_power.is_finite())
        .map(|c| (c.n, c.q_half_power))
        .unzip();
    let fit = if n.len() >= 3 {
        Some(linear_fit(&n, &q)?)
    } else {
        None
    };
    Ok(Eq124 { n, q, fit })
}

/// Fig 1.8a: "the quality factor grows approximately linearly with the
/// Weis-Fogh number".
pub fn eq1_24_check(e: &Eq124) -> Check {
    Check {
        holds: e
            .fit
            .as_ref()
            .is_some_and(|f| f.slope.ci95[0] > 0.0 && f.gof.r_squared >= EQ1_24_MIN_R_SQUARED),
        detail: match &e.fit {
            Some(f) => format!(
                "Q = {:.3} N + {:.3}, slope 95 % CI [{:.3}, {:.3}], R² = {:.3} over {} curves (holds if the slope is positive beyond its interval and R² ≥ 0.5)",
                f.slope.value,
                f.intercept.value,
                f.slope.ci95[0],
                f.slope.ci95[1],
                f.gof.r_squared,
                e.n.len()
            ),
            None => format!("{} usable curves: too few to fit", e.n.len()),
        },
    }
}

/// Eq 1.25 against the bracketed curves' (N, K̂), and the thesis model's
/// gain-peak locus against the same points.
#[derive(Debug, Clone, PartialEq)]
pub struct Eq125 {
    pub n: Vec<f64>,
    pub khat: Vec<f64>,
    /// `None` with fewer than two curves.
    pub eq1_25: Option<GoodnessOfFit>,
    pub gain_peak_locus: Option<GoodnessOfFit>,
}

/// Eq 1.25 and the gain-peak locus on the bracketed curves.
pub fn eq1_25(curves: &[CurveResonance]) -> Result<Eq125, MetricError> {
    let (n, khat): (Vec<f64>, Vec<f64>) = curves
        .iter()
        .filter(|c| c.bracketed() && c.n.is_finite() && c.khat.is_finite())
        .map(|c| (c.n, c.khat))
        .unzip();
    let (eq, locus) = if n.len() >= 2 {
        (
            Some(eq125_goodness(&n, &khat)?),
            Some(gain_peak_locus_goodness(&n, &khat)?),
        )
    } else {
        (None, None)
    };
    Ok(Eq125 {
        n,
        khat,
        eq1_25: eq,
        gain_peak_locus: locus,
    })
}

/// Fig 1.8b's finding fails on the thesis's own model too (`model`, the
/// simulated sweep analysed identically) where the run's points and the
/// model's both fall short of the R² the finding needs.
pub fn eq1_25_contradicted_by(e: &Eq125, model: &Eq125) -> Option<String> {
    let fails = |x: &Eq125| {
        x.eq1_25
            .as_ref()
            .is_some_and(|g| g.r_squared < EQ1_25_MIN_R_SQUARED)
    };
    (fails(e) && fails(model)).then(|| {
        let g = model.eq1_25.as_ref().expect("checked by `fails`");
        format!(
            "Eq 1.2 simulated on the same grid and analysed identically: R² = {:.3} against Eq 1.25 (its gain peaks follow K̂ = 1 + (8/(3πN))²)",
            g.r_squared
        )
    })
}

/// Fig 1.8b: "the experimental resonances follow the optimal
/// stiffness–damping relationship" (Eq 1.25), with what the thesis's own
/// model (`model`, the simulated sweep analysed identically) shows.
pub fn eq1_25_check(e: &Eq125, model: &Eq125) -> Check {
    let below_one = e.khat.iter().filter(|v| **v < 1.0).count();
    let model_text = match (&model.eq1_25, &model.gain_peak_locus) {
        (Some(g), Some(hb)) => format!(
            "; the thesis's own model (Eq 1.2 simulated and analysed identically) gives R² = {:.3} over {} curves{}; its gain peaks follow K̂ = 1 + (8/(3πN))² (harmonic balance of Eq 1.2: R² = {:.3}, RMSE = {:.3}), which Eq 1.25 exceeds at every N",
            g.r_squared,
            model.n.len(),
            if g.r_squared < EQ1_25_MIN_R_SQUARED {
                ": its gain peaks do not follow Eq 1.25 either (Eq A.15 is the frequency at which the actuator power never turns negative, App A.5, not the peak of G_K)"
            } else {
                ""
            },
            hb.r_squared,
            hb.rmse
        ),
        _ => String::new(),
    };
    let measured_locus = match &e.gain_peak_locus {
        Some(hb) => format!(
            "; against the model's gain-peak locus K̂ = 1 + (8/(3πN))² the experimental points give R² = {:.3}, RMSE = {:.3}",
            hb.r_squared, hb.rmse
        ),
        None => String::new(),
    };
    Check {
        holds: e
            .eq1_25
            .as_ref()
            .is_some_and(|g| g.r_squared >= EQ1_25_MIN_R_SQUARED),
        detail: match &e.eq1_25 {
            Some(g) => format!(
                "R² = {:.3}, RMSE = {:.3} over {} curves; {below_one} with K̂ < 1 (Eq 1.25 gives K̂ > 1); holds if R² ≥ 0.8 (thesis 0.868){model_text}{measured_locus}",
                g.r_squared,
                g.rmse,
                e.n.len()
            ),
            None => format!("{} usable curves: too few", e.n.len()),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dimensionless::optimal_reduced_stiffness;

    fn curve(n: f64, q: f64, khat: f64, status: &str) -> CurveResonance {
        CurveResonance {
            status: status.into(),
            phi0_deg: 30.0,
            k_s: 0.4,
            i_t: 1e-3,
            f_r_hz: 2.0,
            peak_gain: 2.0,
            q_half_maximum: f64::NAN,
            q_half_power: q,
            n,
            khat,
            eta_on_resonance: 0.5,
        }
    }

    #[test]
    fn eq1_24_is_fitted_to_bracketed_curves_only_and_recovers_a_line() {
        let mut curves: Vec<CurveResonance> = (1..=5)
            .map(|i| {
                let n = i as f64;
                curve(n, 0.18 * n + 1.11, 1.0, "ok")
            })
            .collect();
        curves.push(curve(9.0, 100.0, 1.0, "peak at edge of tested range"));
        let e = eq1_24(&curves).unwrap();
        assert_eq!(e.n.len(), 5);
        let f = e.fit.as_ref().unwrap();
        assert!((f.slope.value - 0.18).abs() < 1e-9);
        assert!((f.intercept.value - 1.11).abs() < 1e-9);
        assert!(eq1_24_check(&e).holds);
        // two curves: no fit, and the finding cannot hold
        let e = eq1_24(&curves[..2]).unwrap();
        assert!(e.fit.is_none());
        let c = eq1_24_check(&e);
        assert!(!c.holds);
        assert_eq!(c.detail, "2 usable curves: too few to fit");
    }

    #[test]
    fn points_on_eq1_25_follow_it_and_the_model_is_reported() {
        let curves: Vec<CurveResonance> = [0.8, 1.0, 2.0, 4.0]
            .iter()
            .map(|&n| curve(n, 1.0, optimal_reduced_stiffness(n), "ok"))
            .collect();
        let e = eq1_25(&curves).unwrap();
        assert!((e.eq1_25.as_ref().unwrap().r_squared - 1.0).abs() < 1e-12);
        let none = eq1_25(&[]).unwrap();
        let c = eq1_25_check(&e, &none);
        assert!(c.holds);
        assert!(!c.detail.contains("own model"));
        assert!(c.detail.contains("0 with K̂ < 1"));
        let c = eq1_25_check(&e, &e);
        assert!(c.detail.contains("own model"));
        assert!(eq1_25_contradicted_by(&e, &e).is_none(), "it holds");
        // points on the model's gain-peak locus miss Eq 1.25 (R² < 0.8 at
        // low N); the same points as the model fail it too
        let locus: Vec<CurveResonance> = [0.6, 0.8, 1.0, 1.5, 3.0]
            .iter()
            .map(|&n| {
                curve(
                    n,
                    1.0,
                    1.0 + (8.0 / (3.0 * std::f64::consts::PI * n)).powi(2),
                    "ok",
                )
            })
            .collect();
        let off = eq1_25(&locus).unwrap();
        assert!(!eq1_25_check(&off, &off).holds);
        assert!(
            eq1_25_contradicted_by(&off, &off)
                .unwrap()
                .contains("Eq 1.2")
        );
        assert!(
            eq1_25_contradicted_by(&off, &e).is_none(),
            "the model follows it"
        );
        assert!(eq1_25_contradicted_by(&off, &none).is_none(), "no model");
    }

    #[test]
    fn efficiency_above_one_fails_the_first_finding() {
        let t = |f: f64, eta: f64| TrialRow {
            trial_id: format!("a_f{f}"),
            source: "twin".into(),
            twin_seed: "1".into(),
            spring: "K1".into(),
            inertia: "I1".into(),
            k_s: 0.4,
            i_t: 1e-3,
            phi0_deg: 30.0,
            f_hz: f,
            status: "ok".into(),
            gain: 1.0,
            wing_amplitude: 0.5,
            n: 1.0,
            khat: 1.0,
            eta,
        };
        let trials = vec![t(1.8, 0.5), t(2.0, 1.2), t(2.2, 0.6)];
        let curves = vec![SweepCurve {
            spring: "K1".into(),
            inertia: "I1".into(),
            f_n_hz: 2.5,
            resonance: curve(1.0, 1.0, 1.0, "ok"),
        }];
        let f = efficiency_findings(&trials, &curves, &[], &[]);
        assert!(!f.at_most_one.holds);
        assert!(
            f.at_most_one
                .detail
                .starts_with("1 of 3 analysed trials above 1")
        );
        // η peaks at 2.0 Hz, the resonance: along the resonance holds
        assert!(f.along_resonance.holds);
        assert_eq!(f.median_shift_hz, Some(0.0));
        assert_eq!(f.model_share, None);
    }
}
