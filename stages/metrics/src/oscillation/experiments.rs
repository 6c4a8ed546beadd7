//! What each Chapter 3 robot experiment shows, read from the analysed
//! trials ([`TrialRow`]): the μ sweep (Fig 3.9), the inertia change and
//! sweep (Fig 3.10), the collision (Fig 3.11) and the robobee (Fig 3.12c),
//! each with the thesis's findings tested on it. Where a finding fails, the
//! thesis's own model (Eq 3.25 with Eq 3.15) at the trial's stated rig says
//! whether the thesis contradicts itself; that model is the caller's
//! (`model(row, inertia) → (pp deg, Hz)`), so this crate needs no simulator.

use springwing_signal::fits::{LinearFit, linear_fit};

use super::findings::{self, Outcome};
use super::trials::TrialRow;
use super::{Regime, mean_sd};
use crate::MetricError;

/// A finding of the thesis and its test on this run.
#[derive(Debug, Clone, PartialEq)]
pub struct Tested {
    pub figure: &'static str,
    pub finding: &'static str,
    pub place: &'static str,
    pub outcome: Outcome,
}

fn tested(figure: &'static str, finding: &'static str, place: &'static str, o: Outcome) -> Tested {
    Tested {
        figure,
        finding,
        place,
        outcome: o,
    }
}

/// The thesis's own model at a trial's rig with this inertia: (pp deg, Hz),
/// (0, NaN) without a limit cycle.
pub type Model<'a> = &'a dyn Fn(&TrialRow, f64) -> (f64, f64);

/// The Hopf threshold of Eq 3.31 at a trial's stated rig with inertia `i`:
/// μ_c = I (1 + κ)/(1 − κ) (κ r3² − k/I).
pub fn mu_threshold(r: &TrialRow, i: f64) -> f64 {
    let (k, r3, ka) = (r.stiffness, r.r3, r.kappa);
    i * (1.0 + ka) / (1.0 - ka) * (ka * r3 * r3 - k / i)
}

/// A regime back from its name in the trials table.
pub fn regime_of(name: &str) -> Regime {
    match name {
        "stable" => Regime::Stable,
        "borderline" => Regime::Borderline,
        _ => Regime::NoOscillation,
    }
}

/// Least-squares slope (NaN with fewer than three points).
fn slope_of(x: &[f64], y: &[f64]) -> f64 {
    linear_fit(x, y).map_or(f64::NAN, |f| f.slope.value)
}

/// The μ sweep of Fig 3.9.
#[derive(Debug, Clone)]
pub struct MuSweep {
    /// The trials by μ.
    pub trials: Vec<TrialRow>,
    /// One trial of each regime that occurs, with the regime's place in
    /// (no oscillation, borderline, stable), for the traces.
    pub examples: Vec<(usize, TrialRow)>,
    /// μ, steady peak-to-peak (deg) and frequency (Hz) of the stable trials.
    pub mu: Vec<f64>,
    pub pp: Vec<f64>,
    pub f: Vec<f64>,
    /// Linear trends of amplitude and frequency with μ (three or more stable trials).
    pub trends: Option<(LinearFit, LinearFit)>,
    /// The μ threshold: (highest μ below the first stable one, that μ).
    pub threshold: Option<(f64, f64)>,
    pub tested: Vec<Tested>,
}

/// Fig 3.9 from the `ch3_mu_sweep` trials.
pub fn mu_sweep(trials: &[TrialRow], model: Model) -> Result<MuSweep, MetricError> {
    let mut rows = trials.to_vec();
    rows.sort_by(|a, b| a.mu.total_cmp(&b.mu));
    let examples = ["no oscillation", "borderline", "stable"]
        .iter()
        .enumerate()
        .filter_map(|(k, regime)| Some((k, rows.iter().find(|r| r.regime == *regime)?.clone())))
        .collect();
    let ok: Vec<&TrialRow> = rows
        .iter()
        .filter(|r| r.status == "ok" && r.regime == "stable")
        .collect();
    let mu: Vec<f64> = ok.iter().map(|r| r.mu).collect();
    let pp: Vec<f64> = ok.iter().map(|r| r.pp_deg).collect();
    let f: Vec<f64> = ok.iter().map(|r| r.f_peaks_hz).collect();
    let trends = if mu.len() >= 3 {
        Some((linear_fit(&mu, &pp)?, linear_fit(&mu, &f)?))
    } else {
        None
    };
    let threshold = rows.iter().find(|r| r.regime == "stable").map(|first| {
        let hi = first.mu;
        let lo = rows
            .iter()
            .filter(|r| r.mu < hi)
            .map(|r| r.mu)
            .fold(f64::NAN, f64::max);
        (lo, hi)
    });
    let all_mu: Vec<f64> = rows.iter().map(|r| r.mu).collect();
    let all_regime: Vec<Regime> = rows.iter().map(|r| regime_of(&r.regime)).collect();
    // the thesis's own model at the same rig and μ: which way does it say the frequency goes?
    let modelled: Vec<(f64, f64, f64)> = ok
        .iter()
        .map(|r| {
            let (a, f) = model(r, r.inertia);
            (r.mu, a, f)
        })
        .filter(|m| m.2.is_finite())
        .collect();
    let model_slope = slope_of(
        &modelled.iter().map(|m| m.0).collect::<Vec<_>>(),
        &modelled.iter().map(|m| m.2).collect::<Vec<_>>(),
    );
    let mut freq = findings::falls_with(&mu, &f, "frequency vs μ");
    if model_slope > 0.0 && !freq.holds {
        freq.contradicted("Eq 3.25 with Eq 3.15: the frequency rises with μ", &format!(
            ". The thesis contradicts itself here: its dSA law (Eq 3.15) adds the stiffness μ r3² (1 − κ²) ω² / |κ r3² − ω² + i r3 (1 + κ) ω|² > 0, which grows with μ, so its own model (Eq 3.25 with Eq 3.15) at these k, I, Γ, r3, κ and μ gives the frequency rising with μ ({model_slope:+.3} Hz per unit μ: {})",
            modelled
                .iter()
                .map(|m| format!("μ = {}: {:.2} Hz", m.0, m.2))
                .collect::<Vec<_>>()
                .join(", ")
        ));
    }
    let tested = vec![
        tested(
            "Figure 3.9",
            "With μ too low the perturbation decays; at a borderline μ the robot oscillates for a few periods and then decays; above it the oscillation is stable",
            "§3.3.2, Fig 3.9a",
            findings::regimes_ordered_by_mu(&all_mu, &all_regime),
        ),
        tested(
            "Figure 3.9",
            "The amplitude of oscillation increases with μ (a roughly linear relationship)",
            "§3.3.2, Fig 3.9b",
            findings::amplitude_rises_linearly_with_mu(&mu, &pp, 0.9),
        ),
        tested(
            "Figure 3.9",
            "The frequency decreases slightly with increasing μ",
            "§3.3.2, Fig 3.9b",
            freq,
        ),
    ];
    Ok(MuSweep {
        trials: rows,
        examples,
        mu,
        pp,
        f,
        trends,
        threshold,
        tested,
    })
}

/// Motion before and after the inertia change of Fig 3.10a.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    pub before_pp_deg: f64,
    pub before_f_hz: f64,
    pub after_pp_deg: f64,
    pub after_f_hz: f64,
}

impl Step {
    /// (after amplitude × frequency) / (before amplitude × frequency).
    pub fn product_ratio(&self) -> f64 {
        (self.after_pp_deg * self.after_f_hz) / (self.before_pp_deg * self.before_f_hz)
    }
}

/// The inertia experiment of Fig 3.10.
#[derive(Debug, Clone)]
pub struct InertiaExperiment {
    /// The trial with the mass change, and its motion before and after.
    pub change: Option<(TrialRow, Step)>,
    /// The sweep's trials by inertia.
    pub sweep: Vec<TrialRow>,
    /// Inertia (kg m²), steady peak-to-peak (deg), frequency (Hz) and
    /// their product of the sweep's analysed trials.
    pub inertia: Vec<f64>,
    pub pp: Vec<f64>,
    pub f: Vec<f64>,
    pub product: Vec<f64>,
    pub tested: Vec<Tested>,
}

/// Fig 3.10 from the `ch3_inertia` trials.
pub fn inertia_experiment(trials: &[TrialRow], model: Model) -> InertiaExperiment {
    let change: Vec<&TrialRow> = trials.iter().filter(|r| r.t_change_s.is_finite()).collect();
    let mut sweep: Vec<TrialRow> = trials
        .iter()
        .filter(|r| !r.t_change_s.is_finite())
        .cloned()
        .collect();
    sweep.sort_by(|a, b| a.inertia.total_cmp(&b.inertia));
    let step = change.first().map(|r| {
        let s = Step {
            before_pp_deg: r.before_pp_deg,
            before_f_hz: r.before_f_hz,
            after_pp_deg: r.after_pp_deg,
            after_f_hz: r.after_f_hz,
        };
        ((*r).clone(), s)
    });
    let ok: Vec<&TrialRow> = sweep
        .iter()
        .filter(|r| r.status == "ok" && r.pp_deg.is_finite())
        .collect();
    let pp: Vec<f64> = ok.iter().map(|r| r.pp_deg).collect();
    let f: Vec<f64> = ok.iter().map(|r| r.f_peaks_hz).collect();
    let mut tested = Vec::new();
    if let Some((r, s)) = &step {
        tested.push(tested_step(r, s, model));
    }
    tested.extend(tested_sweep(&sweep, model));
    InertiaExperiment {
        change: step,
        inertia: ok.iter().map(|r| r.inertia).collect(),
        product: pp.iter().zip(&f).map(|(a, b)| a * b).collect(),
        pp,
        f,
        sweep,
        tested,
    }
}

/// Fig 3.10's findings fail on the thesis's own model too when its
/// amplitude falls with the added inertia (κ and μ of E3.2 are not stated:
/// E3.1's are used).
const CONTRADICTED_AMPLITUDE: &str =
    "Eq 3.25 with Eq 3.15 and Eq 3.31 at E3.1's κ: the amplitude falls with inertia";

/// The step of Fig 3.10a, with the model's view where it fails.
fn tested_step(r: &TrialRow, s: &Step, model: Model) -> Tested {
    let mut step = findings::higher_amplitude_lower_frequency(
        (s.before_pp_deg, s.before_f_hz),
        (s.after_pp_deg, s.after_f_hz),
    );
    // the thesis's own model at the inertias before and after t*
    let (i0, i1) = (r.inertia, r.inertia_after);
    let ((a0, f0), (a1, f1)) = (model(r, i0), model(r, i1));
    if !step.holds && a1 < a0 {
        step.contradicted(CONTRADICTED_AMPLITUDE, &format!(
            ". The thesis contradicts itself at the stated κ and fixed μ = {}: by Eq 3.25 with Eq 3.15 the Hopf threshold (Eq 3.31) μ_c = I (1 + κ)/(1 − κ) (κ r3² − k/I) rises from {:.2} to {:.2} with the added inertia, so its own model gives the amplitude falling (I = {:.2}e-3: {a0:.1}° at {f0:.2} Hz, I = {:.2}e-3: {a1:.1}°{})",
            r.mu,
            mu_threshold(r, i0),
            mu_threshold(r, i1),
            i0 * 1e3,
            i1 * 1e3,
            if f1.is_finite() {
                format!(" at {f1:.2} Hz")
            } else {
                ", no oscillation".into()
            }
        ));
    }
    tested(
        "Figure 3.10",
        "As soon as the inertia changes at t = t*, the asynchronous flapper adjusts to the new loads, increasing in amplitude and decreasing in frequency",
        "§3.3.2, Fig 3.10a",
        step,
    )
}

/// The sweep of Fig 3.10b: trends with inertia and the product, with the
/// model's view where they fail.
fn tested_sweep(sweep: &[TrialRow], model: Model) -> [Tested; 2] {
    // every inertia of the sweep: one without oscillation has amplitude 0
    let all_i: Vec<f64> = sweep.iter().map(|r| r.inertia).collect();
    let all_pp: Vec<f64> = sweep
        .iter()
        .map(|r| if r.pp_deg.is_finite() { r.pp_deg } else { 0.0 })
        .collect();
    let all_f: Vec<f64> = sweep.iter().map(|r| r.f_peaks_hz).collect();
    let mut trend = findings::inertia_trend(&all_i, &all_pp, &all_f);
    // the thesis's own model at the same rig, r3, κ and μ
    let modelled: Vec<(f64, f64, f64)> = sweep
        .iter()
        .map(|r| {
            let (a, f) = model(r, r.inertia);
            (r.inertia, a, f)
        })
        .collect();
    let model_amp_slope = slope_of(
        &modelled.iter().map(|m| m.0).collect::<Vec<_>>(),
        &modelled.iter().map(|m| m.1).collect::<Vec<_>>(),
    );
    let contradiction = if model_amp_slope < 0.0 {
        let mu_c: Vec<String> = sweep
            .iter()
            .map(|r| format!("{:.2}", mu_threshold(r, r.inertia)))
            .collect();
        format!(
            ". The thesis contradicts itself at the stated κ and fixed μ{}: by Eq 3.25 with Eq 3.15 the Hopf threshold (Eq 3.31) μ_c = I (1 + κ)/(1 − κ) (κ r3² − k/I) rises with I ({}), so its own model gives the amplitude falling with inertia ({})",
            sweep
                .first()
                .map_or(String::new(), |r| format!(" = {}", r.mu)),
            mu_c.join(", "),
            modelled
                .iter()
                .map(|m| match m.2.is_finite() {
                    true => format!("I = {:.2}e-3: {:.1}° at {:.2} Hz", m.0 * 1e3, m.1, m.2),
                    false => format!("I = {:.2}e-3: {:.1}°, no oscillation", m.0 * 1e3, m.1),
                })
                .collect::<Vec<_>>()
                .join(", ")
        )
    } else {
        String::new()
    };
    if !trend.holds && !contradiction.is_empty() {
        trend.contradicted(CONTRADICTED_AMPLITUDE, &contradiction);
    }
    let osc_pp: Vec<f64> = all_pp.iter().copied().filter(|v| *v > 0.0).collect();
    let osc_f: Vec<f64> = all_pp
        .iter()
        .zip(&all_f)
        .filter(|(p, _)| **p > 0.0)
        .map(|(_, f)| *f)
        .collect();
    let mut product = findings::product_roughly_constant(&osc_pp, &osc_f, 0.1);
    if osc_pp.len() < all_pp.len() {
        product.holds = false;
        product.detail.push_str(&format!(
            "; {} of the {} inertias do not oscillate",
            all_pp.len() - osc_pp.len(),
            all_pp.len()
        ));
    }
    if !product.holds && !contradiction.is_empty() {
        product.contradicted(CONTRADICTED_AMPLITUDE, &contradiction);
    }
    [
        tested(
            "Figure 3.10",
            "Increasing inertia decreases the frequency and increases the amplitude of the wingbeat",
            "§3.3.2, Fig 3.10b",
            trend,
        ),
        tested(
            "Figure 3.10",
            "The product of amplitude and frequency remains roughly constant as inertia increases",
            "§3.3.2, Fig 3.10b",
            product,
        ),
    ]
}

/// Mean and sd of the product amplitude × frequency across the sweep
/// (`None` without analysed trials).
pub fn product_spread(product: &[f64]) -> Option<(f64, f64)> {
    (!product.is_empty()).then(|| mean_sd(product))
}

/// One controller's run against the obstacle of Fig 3.11.
#[derive(Debug, Clone)]
pub struct CollisionRun {
    pub trial: TrialRow,
    /// The synchronous drive (else dSA).
    pub synchronous: bool,
}

/// The collision experiment of Fig 3.11.
#[derive(Debug, Clone)]
pub struct CollisionExperiment {
    pub runs: Vec<CollisionRun>,
    pub tested: Vec<Tested>,
}

/// Fig 3.11 from the `ch3_collision` trials (the synchronous drive's
/// trial has controller `sync`).
pub fn collision_experiment(trials: &[TrialRow]) -> CollisionExperiment {
    let runs: Vec<CollisionRun> = trials
        .iter()
        .map(|r| CollisionRun {
            trial: r.clone(),
            synchronous: r.controller == "sync",
        })
        .collect();
    let dsa = runs.iter().find(|r| !r.synchronous).map(|r| &r.trial);
    let sync = runs.iter().find(|r| r.synchronous).map(|r| &r.trial);
    let mut tested_ = Vec::new();
    if let Some(d) = dsa {
        tested_.push(tested(
            "Figure 3.11",
            "When a post collides with an obstacle the system stops almost immediately, well within a single period",
            "§3.3.2, Fig 3.11",
            findings::stops_within(d.stop_periods, 1.0),
        ));
        tested_.push(tested(
            "Figure 3.11",
            "Very shortly after the angular velocity is reduced to zero the dSA feedback goes to zero, while a synchronous actuator continues to apply torque to the stopped wing",
            "§3.3.2, Fig 3.11",
            findings::dsa_releases_sync_keeps_pushing(
                (d.torque_range_before, d.torque_range_held),
                sync.map(|s| (s.torque_range_before, s.torque_range_held)),
                0.1,
            ),
        ));
        tested_.push(tested(
            "Figure 3.11",
            "As soon as the system is perturbed again, clear of the obstacle, it resumes flapping at the same amplitude and frequency",
            "§3.3.2, Fig 3.11",
            findings::resumes_same_motion(
                (d.before_pp_deg, d.before_f_hz),
                (d.after_pp_deg, d.after_f_hz),
                0.05,
            ),
        ));
    }
    CollisionExperiment {
        runs,
        tested: tested_,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn trial(mu: f64, regime: &str, pp: f64, f: f64) -> TrialRow {
        TrialRow {
            mu,
            regime: regime.into(),
            status: "ok".into(),
            pp_deg: pp,
            f_peaks_hz: f,
            stiffness: 0.416,
            inertia: 1.96e-3,
            r3: 35.0,
            kappa: 0.5,
            ..Default::default()
        }
    }

    fn no_model(_: &TrialRow, _: f64) -> (f64, f64) {
        (0.0, f64::NAN)
    }

    #[test]
    fn the_mu_sweep_finds_its_threshold_regimes_and_trend() {
        let rows = vec![
            trial(4.0, "stable", 60.0, 2.0),
            trial(1.0, "no oscillation", f64::NAN, f64::NAN),
            trial(2.0, "borderline", f64::NAN, f64::NAN),
            trial(3.0, "stable", 40.0, 2.1),
            trial(5.0, "stable", 80.0, 1.9),
        ];
        let s = mu_sweep(&rows, &no_model).unwrap();
        assert_eq!(s.threshold, Some((2.0, 3.0)));
        assert_eq!(s.mu, [3.0, 4.0, 5.0]);
        assert_eq!(s.examples.len(), 3);
        let (amp, freq) = s.trends.unwrap();
        assert!((amp.slope.value - 20.0).abs() < 1e-9);
        assert!((freq.slope.value + 0.1).abs() < 1e-9);
        assert!(s.tested.iter().all(|t| t.outcome.holds), "{:?}", s.tested);
    }

    #[test]
    fn the_threshold_is_eq_3_31() {
        let r = trial(5.0, "stable", 1.0, 1.0);
        let i = 1.96e-3;
        let want = i * 1.5 / 0.5 * (0.5 * 35.0 * 35.0 - 0.416 / i);
        assert!((mu_threshold(&r, i) - want).abs() < 1e-12);
        assert!(mu_threshold(&r, 2.0 * i) > mu_threshold(&r, i));
    }

    #[test]
    fn an_inertia_that_does_not_oscillate_breaks_the_constant_product() {
        let mut rows = vec![
            trial(5.0, "stable", 50.0, 2.0),
            trial(5.0, "stable", 55.0, 1.8),
            trial(5.0, "no oscillation", f64::NAN, f64::NAN),
        ];
        for (k, r) in rows.iter_mut().enumerate() {
            r.inertia = 1e-3 * (k + 1) as f64;
            r.t_change_s = f64::NAN;
        }
        let e = inertia_experiment(&rows, &no_model);
        assert!(e.change.is_none());
        assert_eq!(e.pp.len(), 2);
        let product = &e.tested[1];
        assert!(!product.outcome.holds);
        assert!(product.outcome.detail.contains("1 of the 3 inertias"));
    }

    #[test]
    fn a_collision_without_the_dsa_run_tests_nothing() {
        let mut r = trial(5.0, "stable", 50.0, 2.0);
        r.controller = "sync".into();
        let c = collision_experiment(&[r]);
        assert!(c.runs[0].synchronous);
        assert!(c.tested.is_empty());
    }
}
