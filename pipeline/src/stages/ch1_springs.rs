//! Chapter 1 spring characterisation (Fig 1.3b–e, §1.3.1, App A.4.2) from the
//! spring tester's logs, and the overview of the data processing (Fig 1.4)
//! on one trial and one resonance curve of the Ch1 sweep.

use std::collections::BTreeMap;

use anyhow::{Context, Result, bail};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use springwing_figures::panels::Chart;
use springwing_figures::{
    ErrorBarChart, Heatmap, LineChart, Series, SeriesStyle, errorbar::ErrorSeries, panels,
};
use springwing_ingest::read_table_expect;
use springwing_metrics::ch1::{TrialOptions, analyze_trial, resonance_summary};
use springwing_metrics::damping::{LoopFit, compare_models};
use springwing_metrics::resonance::PeakFitOptions;
use springwing_metrics::spring_tests::{
    CyclicOptions, Plateau, PlateauOptions, SpringCurve, cyclic_loop, r4_coefficient,
    small_twist_stiffness, static_plateaus, static_stiffness,
};
use springwing_metrics::torques::SeriesParams;
use springwing_signal::pipeline::kinematics;

use super::ch1_experiment::Ch1Analysis;
use super::evidence::{self, Estimate, Finding};
use super::figure::{self, Source};
use crate::rules::{Rule, all_positive, between, positive, within};
use crate::stage::{Ctx, NoParams, Params, Stage};
use crate::table::{self, Col};

const ANGLE: &str = "/spring_tester/angle_encoder";
const TORQUE: &str = "/spring_tester/torque";
const MOTOR: &str = "/roboflapper/motor_encoder";
const WING: &str = "/roboflapper/wing_encoder";

/// Analysis of the spring bench tests. The thesis states none of these
/// choices (Fig 1.3 gaps).
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpringTests {
    /// A static hold counts when it lasts this fraction of the protocol's hold time.
    pub min_hold_fraction: f64,
    /// Largest angle excursion within one hold (deg).
    pub hold_tolerance_deg: f64,
    /// Fraction of each hold skipped before averaging (relaxation).
    pub settle_fraction: f64,
    /// Cyclic tests: uniform rate (Hz), Butterworth order and cutoff (Hz) of
    /// the zero-phase filter applied to angle and torque alike.
    pub cyclic_fs: f64,
    pub cyclic_order: usize,
    pub cyclic_cutoff_hz: f64,
    /// Radius of each spring's cylindrical region (mm), §1.3.1.
    pub radii_mm: BTreeMap<String, f64>,
    /// Spring whose loop Fig 1.3b shows.
    pub loop_spring: String,
}

impl Default for SpringTests {
    fn default() -> Self {
        let p = PlateauOptions::default();
        let c = CyclicOptions::default();
        Self {
            min_hold_fraction: 0.5,
            hold_tolerance_deg: p.tolerance_rad.to_degrees(),
            settle_fraction: p.settle_fraction,
            cyclic_fs: c.fs,
            cyclic_order: c.order,
            cyclic_cutoff_hz: c.cutoff_hz,
            radii_mm: BTreeMap::from([
                ("K1".into(), 13.0),
                ("K2".into(), 16.0),
                ("K3".into(), 18.0),
            ]),
            loop_spring: "K2".into(),
        }
    }
}

impl Params for SpringTests {
    fn check(&self) -> Rule {
        between("min_hold_fraction", self.min_hold_fraction, 0.0, 1.0)?;
        positive("hold_tolerance_deg", self.hold_tolerance_deg)?;
        between("settle_fraction", self.settle_fraction, 0.0, 0.99)?;
        positive("cyclic_fs", self.cyclic_fs)?;
        between("cyclic_order", self.cyclic_order as f64, 1.0, 10.0)?;
        positive("cyclic_cutoff_hz", self.cyclic_cutoff_hz)?;
        // a digital low-pass cuts below the Nyquist frequency
        within(
            ("cyclic_cutoff_hz", self.cyclic_cutoff_hz),
            ("cyclic_fs / 2", self.cyclic_fs / 2.0),
        )?;
        let radii: Vec<f64> = self.radii_mm.values().copied().collect();
        all_positive("radii_mm", &radii)
    }
}

pub fn spring_tests() -> Stage {
    Stage::new("spring_tests", file!(), run_spring_tests)
        .input("ingest_spring_characterization", "samples/")
        .input("ingest_spring_characterization", "trials.parquet")
        .outputs(&[
            "plateaus.parquet",
            "cyclic.parquet",
            "springs.parquet",
            "loop.parquet",
            evidence::ESTIMATES,
            evidence::FINDINGS,
        ])
}

/// A fitted loop's (angle, torque, model torque).
type Trace = (Vec<f64>, Vec<f64>, Vec<f64>);
/// One cyclic test of a spring: amplitude (deg), frequency (Hz), its fit or why it failed.
type CyclicTest = (f64, f64, Result<LoopFit, String>);

/// The experiment whose truth the spring estimates recover.
const EXPERIMENT: &str = "spring_characterization";

/// What one log yields.
enum Test {
    Static {
        spring: String,
        k_nominal: f64,
        points: Vec<Plateau>,
    },
    Cyclic {
        trial: String,
        spring: String,
        amp_deg: f64,
        f_hz: f64,
        fit: Result<LoopFit, String>,
        trace: Option<Trace>,
    },
}

fn run_spring_tests(ctx: &Ctx, p: &SpringTests) -> Result<()> {
    let index_path = ctx.input("ingest_spring_characterization", "trials.parquet")?;
    let index = table::read(index_path)?;
    let files = table::strs(&index, "file", index_path)?;
    let experiments = table::strs(&index, "experiment", index_path)?;
    let chosen: Vec<&String> = files
        .iter()
        .zip(&experiments)
        .filter(|(_, e)| *e == "spring_characterization")
        .map(|(f, _)| f)
        .collect();
    if chosen.is_empty() {
        bail!("no spring_characterization logs among the ingested trials");
    }
    let tables = ctx.input("ingest_spring_characterization", "samples/")?;
    let bar = ctx.progress(chosen.len() as u64, "spring tests analysed");
    let copts = CyclicOptions {
        fs: p.cyclic_fs,
        order: p.cyclic_order,
        cutoff_hz: p.cyclic_cutoff_hz,
    };
    let tests: Vec<Result<Test>> = chosen
        .par_iter()
        .map(|rel| {
            let trial = read_table_expect(&tables.join(rel), &[ANGLE, TORQUE])?;
            let angle = trial.channel(ANGLE)?;
            let torque = trial.channel(TORQUE)?;
            let t = angle.time_s();
            let spring = trial.param("spring")?.to_string();
            let k_nominal = trial.param_f64("k_nominal")?;
            let test = match trial.param("test")? {
                "static" => {
                    let opts = PlateauOptions {
                        min_hold_s: p.min_hold_fraction * trial.param_f64("hold_s")?,
                        tolerance_rad: p.hold_tolerance_deg.to_radians(),
                        settle_fraction: p.settle_fraction,
                    };
                    let pl = static_plateaus(&t, &angle.values, &torque.values, &opts)?;
                    Test::Static {
                        spring,
                        k_nominal,
                        points: pl,
                    }
                }
                "cyclic" => {
                    let f_hz = trial.param_f64("f_hz")?;
                    let r = cyclic_loop(
                        &t,
                        &angle.values,
                        &torque.values,
                        f_hz,
                        trial.param_f64("warmup_cycles")?,
                        trial.param_f64("cycles")?,
                        &copts,
                    );
                    let trace = r
                        .as_ref()
                        .ok()
                        .map(|l| (l.theta.clone(), l.torque.clone(), l.model.clone()));
                    Test::Cyclic {
                        trial: trial.trial_id.clone(),
                        spring,
                        amp_deg: trial.param_f64("amplitude_deg")?,
                        f_hz,
                        fit: r.map(|l| l.fit).map_err(|e| e.to_string()),
                        trace,
                    }
                }
                other => bail!("trial {}: unknown spring test `{other}`", trial.trial_id),
            };
            bar.inc(1);
            Ok(test)
        })
        .collect();
    bar.finish_and_clear();
    let tests: Vec<Test> = tests.into_iter().collect::<Result<_>>()?;

    // Static tests: every plateau, and one stiffness per spring.
    let mut plateaus: BTreeMap<String, (f64, Vec<Plateau>)> = BTreeMap::new();
    let mut cyclic: BTreeMap<String, Vec<CyclicTest>> = BTreeMap::new();
    let mut loops: Vec<(String, f64, f64, Trace)> = Vec::new();
    let mut estimates = Vec::new();
    for t in tests {
        match t {
            Test::Static {
                spring,
                k_nominal,
                points,
            } => plateaus
                .entry(spring)
                .or_insert((k_nominal, Vec::new()))
                .1
                .extend(points),
            Test::Cyclic {
                trial,
                spring,
                amp_deg,
                f_hz,
                fit,
                trace,
            } => {
                if let Ok(l) = &fit {
                    estimates.push(Estimate::new(
                        EXPERIMENT,
                        "storage_stiffness_n_m_per_rad",
                        trial.clone(),
                        l.stiffness,
                    ));
                    estimates.push(Estimate::new(
                        EXPERIMENT,
                        "loss_factor",
                        trial,
                        l.loss_factor,
                    ));
                }
                if let Some(tr) = trace {
                    loops.push((spring.clone(), amp_deg, f_hz, tr));
                }
                cyclic.entry(spring).or_default().push((amp_deg, f_hz, fit));
            }
        }
    }
    let springs: Vec<String> = plateaus
        .keys()
        .chain(cyclic.keys())
        .cloned()
        .collect::<std::collections::BTreeSet<_>>()
        .into_iter()
        .collect();
    let mut s_cols: BTreeMap<&str, Vec<f64>> = BTreeMap::new();
    let mut preferred = Vec::new();
    // (spring, static R², viscous CV %, structural CV %) for the findings
    let mut checks: Vec<(String, f64, f64, f64)> = Vec::new();
    for s in &springs {
        let mut push = |k: &'static str, v: f64| s_cols.entry(k).or_default().push(v);
        let (k_nom, pl) = plateaus.get(s).cloned().unwrap_or((f64::NAN, Vec::new()));
        push("k_nominal", k_nom);
        push("radius_mm", p.radii_mm.get(s).copied().unwrap_or(f64::NAN));
        // the straight line's R² tests linearity; the stiffness is the
        // small-twist slope, less large-twist stiffening and the holds'
        // unfinished relaxation
        match static_stiffness(&pl).and_then(|fit| Ok((fit, small_twist_stiffness(&pl)?))) {
            Ok((fit, k)) => {
                push("k_static", k.value);
                push("k_static_ci_lo", k.ci95[0]);
                push("k_static_ci_hi", k.ci95[1]);
                push("static_r_squared", fit.gof.r_squared);
                checks.push((s.clone(), fit.gof.r_squared, f64::NAN, f64::NAN));
                ctx.metric(&format!("k_static_{s}"), k.value)?;
                estimates.push(
                    Estimate::new(
                        EXPERIMENT,
                        "static_stiffness_n_m_per_rad",
                        s.clone(),
                        k.value,
                    )
                    .interval(k.ci95[0], k.ci95[1]),
                );
            }
            Err(_) => {
                for k in [
                    "k_static",
                    "k_static_ci_lo",
                    "k_static_ci_hi",
                    "static_r_squared",
                ] {
                    push(k, f64::NAN);
                }
            }
        }
        let fits: Vec<LoopFit> = cyclic
            .get(s)
            .map(|v| {
                v.iter()
                    .filter_map(|(_, _, f)| f.as_ref().ok().copied())
                    .collect()
            })
            .unwrap_or_default();
        // The storage stiffness against ln f, for the Ch1 sweep's analysis.
        match SpringCurve::fit(&fits) {
            Ok(c) => {
                push("k_1hz", c.k_1hz);
                push("k_slope_per_ln_hz", c.slope_per_ln_hz);
                push("curve_loss_factor", c.loss_factor);
                push("loss_modulus_0", c.loss_modulus_0);
                push("loss_modulus_per_hz", c.loss_modulus_per_hz);
                ctx.metric(&format!("k_1hz_{s}"), c.k_1hz)?;
            }
            Err(_) => {
                for k in [
                    "k_1hz",
                    "k_slope_per_ln_hz",
                    "curve_loss_factor",
                    "loss_modulus_0",
                    "loss_modulus_per_hz",
                ] {
                    push(k, f64::NAN);
                }
            }
        }
        match compare_models(fits) {
            Ok(cmp) => {
                for (k, v) in [
                    ("viscous_mean", cmp.viscous.mean),
                    ("viscous_sd", cmp.viscous.sd),
                    ("viscous_cv_percent", cmp.viscous.cv_percent),
                    ("loss_factor_mean", cmp.structural.mean),
                    ("loss_factor_sd", cmp.structural.sd),
                    ("structural_cv_percent", cmp.structural.cv_percent),
                    ("k_dynamic_mean", cmp.stiffness.mean),
                    ("cyclic_tests", cmp.fits.len() as f64),
                ] {
                    push(k, v);
                }
                ctx.metric(&format!("viscous_cv_percent_{s}"), cmp.viscous.cv_percent)?;
                ctx.metric(
                    &format!("structural_cv_percent_{s}"),
                    cmp.structural.cv_percent,
                )?;
                ctx.metric(&format!("loss_factor_{s}"), cmp.structural.mean)?;
                match checks.iter_mut().find(|c| &c.0 == s) {
                    Some(c) => (c.2, c.3) = (cmp.viscous.cv_percent, cmp.structural.cv_percent),
                    None => checks.push((
                        s.clone(),
                        f64::NAN,
                        cmp.viscous.cv_percent,
                        cmp.structural.cv_percent,
                    )),
                }
                preferred.push(cmp.preferred.to_string());
            }
            Err(e) => {
                for k in [
                    "viscous_mean",
                    "viscous_sd",
                    "viscous_cv_percent",
                    "loss_factor_mean",
                    "loss_factor_sd",
                    "structural_cv_percent",
                    "k_dynamic_mean",
                    "cyclic_tests",
                ] {
                    push(k, f64::NAN);
                }
                preferred.push(format!("not compared: {e}"));
            }
        }
    }
    let excluded: usize = cyclic
        .values()
        .flatten()
        .filter(|(_, _, f)| f.is_err())
        .count();
    ctx.metric("cyclic_tests_excluded", excluded)?;
    let mut cols = vec![
        Col::str("spring", springs.clone()),
        Col::str("preferred_model", preferred),
    ];
    cols.extend(s_cols.into_iter().map(|(k, v)| Col::f64(k, v)));
    table::write(&ctx.output("springs.parquet")?, cols)?;
    evidence::write_estimates(ctx, &estimates)?;
    let linear: Vec<&(String, f64, f64, f64)> = checks.iter().filter(|c| c.1.is_finite()).collect();
    let compared: Vec<&(String, f64, f64, f64)> = checks
        .iter()
        .filter(|c| c.2.is_finite() && c.3.is_finite())
        .collect();
    let list = |v: &[&(String, f64, f64, f64)], f: &dyn Fn(&(String, f64, f64, f64)) -> String| {
        v.iter().map(|c| f(c)).collect::<Vec<_>>().join("; ")
    };
    evidence::write_findings(
        ctx,
        &[
            Finding::new(
                "Figure 1.3",
                "the spring torque response was linear over the range of angles tested",
                "§1.3.1",
                !linear.is_empty() && linear.iter().all(|c| c.1 >= 0.99),
                format!(
                    "static torque–angle R² (holds if ≥ 0.99 for every spring): {}",
                    list(&linear, &|c| format!("{} {:.4}", c.0, c.1))
                ),
            ),
            Finding::new(
                "Figure 1.3",
                "the structural damping model's coefficient varies less across frequencies than the viscous model's",
                "§1.3.1",
                !compared.is_empty() && compared.iter().all(|c| c.3 < c.2),
                format!(
                    "SD as % of mean, viscous vs structural: {}",
                    list(&compared, &|c| format!("{} {:.1} vs {:.1}", c.0, c.2, c.3))
                ),
            ),
        ],
    )?;

    let (mut ps, mut pa, mut pt) = (Vec::new(), Vec::new(), Vec::new());
    for (s, (_, pts)) in &plateaus {
        for q in pts {
            ps.push(s.clone());
            pa.push(q.angle);
            pt.push(q.torque);
        }
    }
    table::write(
        &ctx.output("plateaus.parquet")?,
        vec![
            Col::str("spring", ps),
            Col::f64("angle_rad", pa),
            Col::f64("torque_nm", pt),
        ],
    )?;

    let mut c: BTreeMap<&str, Vec<f64>> = BTreeMap::new();
    let (mut cs, mut cstatus) = (Vec::new(), Vec::new());
    for (s, v) in &cyclic {
        for (amp, f, fit) in v {
            cs.push(s.clone());
            let nan = LoopFit {
                frequency_hz: *f,
                stiffness: f64::NAN,
                viscous: f64::NAN,
                loss_factor: f64::NAN,
                r_squared: f64::NAN,
            };
            let l = fit.as_ref().copied().unwrap_or(nan);
            cstatus.push(
                fit.as_ref()
                    .err()
                    .map_or("ok".to_string(), |e| format!("excluded: {e}")),
            );
            for (k, x) in [
                ("amplitude_deg", *amp),
                ("f_hz", *f),
                ("stiffness", l.stiffness),
                ("viscous", l.viscous),
                ("loss_factor", l.loss_factor),
                ("r_squared", l.r_squared),
            ] {
                c.entry(k).or_default().push(x);
            }
        }
    }
    let mut cols = vec![Col::str("spring", cs), Col::str("status", cstatus)];
    cols.extend(c.into_iter().map(|(k, v)| Col::f64(k, v)));
    table::write(&ctx.output("cyclic.parquet")?, cols)?;

    // Fig 1.3b's loop: the chosen spring (or the first), largest amplitude, lowest frequency.
    let pick = loops.iter().min_by(|a, b| {
        ((a.0 != p.loop_spring), -a.1, a.2)
            .partial_cmp(&((b.0 != p.loop_spring), -b.1, b.2))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    let (name, amp, f, (th, tq, model)) = pick.cloned().unwrap_or_default();
    let step = (th.len() / 1500).max(1);
    let every = |v: &[f64]| v.iter().step_by(step).copied().collect::<Vec<f64>>();
    let n = every(&th).len();
    table::write(
        &ctx.output("loop.parquet")?,
        vec![
            Col::str("spring", vec![name; n]),
            Col::f64("amplitude_deg", vec![amp; n]),
            Col::f64("f_hz", vec![f; n]),
            Col::f64("angle_rad", every(&th)),
            Col::f64("torque_nm", every(&tq)),
            Col::f64("model_nm", every(&model)),
        ],
    )
}

/// Where an experiment's logs came from (twin, with its seed, or imported).
fn source_of(ctx: &Ctx, experiment: &str) -> Result<Source> {
    let path = super::ingest::index_path(ctx, experiment)?;
    let df = table::read(path)?;
    let src = table::strs(&df, "source", path)?;
    let seeds: Vec<String> = table::strs(&df, "metadata", path)?
        .iter()
        .map(|m| {
            serde_json::from_str::<BTreeMap<String, String>>(m)
                .ok()
                .and_then(|m| m.get("twin_seed").cloned())
                .unwrap_or_default()
        })
        .collect();
    Ok(super::figure::data_source(&src, &seeds))
}

pub fn fig1_3() -> Stage {
    Stage::new("fig1_3", file!(), run_fig1_3)
        .input("ingest_spring_characterization", "trials.parquet")
        .input("spring_tests", "plateaus.parquet")
        .input("spring_tests", "cyclic.parquet")
        .input("spring_tests", "springs.parquet")
        .input("spring_tests", "loop.parquet")
        .outputs(&figure::OUTPUTS)
}

/// Thesis's SD-as-%-of-mean of the fitted coefficients (§1.3.1), K1–K3.
const THESIS_VISCOUS_CV: [(&str, f64); 3] = [("K1", 74.8), ("K2", 83.2), ("K3", 62.1)];
const THESIS_STRUCTURAL_CV: [(&str, f64); 3] = [("K1", 11.7), ("K2", 6.0), ("K3", 22.3)];

fn run_fig1_3(ctx: &Ctx, _: &NoParams) -> Result<()> {
    let read = |out: &str| -> Result<(polars::prelude::DataFrame, std::path::PathBuf)> {
        let p = ctx.input("spring_tests", out)?.to_path_buf();
        Ok((table::read(&p)?, p))
    };
    let (lp, lpath) = read("loop.parquet")?;
    let (pl, ppath) = read("plateaus.parquet")?;
    let (sp, spath) = read("springs.parquet")?;
    let f = |df: &polars::prelude::DataFrame, c: &str, p: &std::path::Path| table::f64s(df, c, p);
    let deg = |v: Vec<f64>| v.into_iter().map(f64::to_degrees).collect::<Vec<f64>>();

    // (b) one cyclic loop.
    let loop_spring = table::strs(&lp, "spring", &lpath)?
        .first()
        .cloned()
        .unwrap_or_default();
    let (la, lt, lm) = (
        deg(f(&lp, "angle_rad", &lpath)?),
        f(&lp, "torque_nm", &lpath)?,
        f(&lp, "model_nm", &lpath)?,
    );
    let (amp, fr) = (
        f(&lp, "amplitude_deg", &lpath)?
            .first()
            .copied()
            .unwrap_or(f64::NAN),
        f(&lp, "f_hz", &lpath)?.first().copied().unwrap_or(f64::NAN),
    );
    let b = LineChart {
        x_label: "angle (deg)".into(),
        y_label: "torque (N m)".into(),
        series: vec![
            Series {
                label: format!("{loop_spring}, {amp:.0}° at {fr:.0} Hz (filtered)"),
                x: la.clone(),
                y: lt,
                style: SeriesStyle::Line,
                colour: Some(0),
            },
            Series {
                label: "fit kθ + cθ̇ + τ0".into(),
                x: la,
                y: lm,
                style: SeriesStyle::Dashed,
                colour: Some(7),
            },
        ],
        legend: true,
        ..Default::default()
    };

    // (c) static plateaus per spring with the fitted lines.
    let springs = table::strs(&sp, "spring", &spath)?;
    let (k_static, k_lo, k_hi, radius) = (
        f(&sp, "k_static", &spath)?,
        f(&sp, "k_static_ci_lo", &spath)?,
        f(&sp, "k_static_ci_hi", &spath)?,
        f(&sp, "radius_mm", &spath)?,
    );
    let (g_mean, g_sd) = (
        f(&sp, "loss_factor_mean", &spath)?,
        f(&sp, "loss_factor_sd", &spath)?,
    );
    let (cv_v, cv_s) = (
        f(&sp, "viscous_cv_percent", &spath)?,
        f(&sp, "structural_cv_percent", &spath)?,
    );
    let (ps, pa, pt) = (
        table::strs(&pl, "spring", &ppath)?,
        f(&pl, "angle_rad", &ppath)?,
        f(&pl, "torque_nm", &ppath)?,
    );
    let mut c_series = Vec::new();
    for (i, s) in springs.iter().enumerate() {
        let idx: Vec<usize> = (0..ps.len()).filter(|&j| &ps[j] == s).collect();
        if idx.is_empty() {
            continue;
        }
        let xs: Vec<f64> = idx.iter().map(|&j| pa[j].to_degrees()).collect();
        c_series.push(Series {
            label: format!("{s}: k = {:.3} N m/rad", k_static[i]),
            x: xs.clone(),
            y: idx.iter().map(|&j| pt[j]).collect(),
            style: SeriesStyle::Points,
            colour: Some(i),
        });
        let (lo, hi) = xs.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |a, &v| {
            (a.0.min(v), a.1.max(v))
        });
        let icpt = idx
            .iter()
            .map(|&j| pt[j] - k_static[i] * pa[j])
            .sum::<f64>()
            / idx.len() as f64;
        c_series.push(Series {
            label: String::new(),
            x: vec![lo, hi],
            y: vec![
                k_static[i] * lo.to_radians() + icpt,
                k_static[i] * hi.to_radians() + icpt,
            ],
            style: SeriesStyle::Line,
            colour: Some(i),
        });
    }
    let c = LineChart {
        x_label: "angle (deg)".into(),
        y_label: "torque (N m)".into(),
        series: c_series,
        legend: false,
        ..Default::default()
    };

    // (d) stiffness against radius with k = aR⁴ (Eq A.8).
    let ok: Vec<usize> = (0..springs.len())
        .filter(|&i| k_static[i].is_finite() && radius[i].is_finite())
        .collect();
    let (rs, ks): (Vec<f64>, Vec<f64>) = (
        ok.iter().map(|&i| radius[i]).collect(),
        ok.iter().map(|&i| k_static[i]).collect(),
    );
    let a = r4_coefficient(&rs, &ks).unwrap_or(f64::NAN);
    let rr: Vec<f64> = (0..50).map(|i| 10.0 + 10.0 * i as f64 / 49.0).collect();
    let d = ErrorBarChart {
        x_label: "radius of the cylindrical region (mm)".into(),
        y_label: "static stiffness k (N m/rad)".into(),
        points: vec![ErrorSeries {
            label: "static load tests (95 % CI)".into(),
            x: rs.clone(),
            y: ks.clone(),
            y_err: Some(ok.iter().map(|&i| 0.5 * (k_hi[i] - k_lo[i])).collect()),
            colour: Some(0),
            ..Default::default()
        }],
        lines: vec![Series {
            label: "k = a R⁴ (Eq A.8)".into(),
            x: rr.clone(),
            y: rr.iter().map(|r| a * r.powi(4)).collect(),
            style: SeriesStyle::Dashed,
            colour: Some(7),
        }],
        legend: true,
        ..Default::default()
    };

    // (e) loss factor per spring; (f) coefficient of variation of the two readings.
    let e = ErrorBarChart {
        x_label: "spring (1 = K1, 2 = K2, 3 = K3)".into(),
        y_label: "structural loss factor γ".into(),
        points: vec![ErrorSeries {
            label: "γ = cω/k, mean ± SD over tests".into(),
            x: springs.iter().map(|s| spring_index(s)).collect(),
            y: g_mean.clone(),
            y_err: Some(g_sd.clone()),
            colour: Some(0),
            ..Default::default()
        }],
        lines: vec![
            Series {
                label: "hawkmoth thorax, γ = 0.1".into(),
                x: vec![0.5, 3.5],
                y: vec![0.1, 0.1],
                style: SeriesStyle::Dashed,
                colour: Some(2),
            },
            Series {
                label: "cockroach legs, γ = 0.2".into(),
                x: vec![0.5, 3.5],
                y: vec![0.2, 0.2],
                style: SeriesStyle::Dashed,
                colour: Some(1),
            },
        ],
        x_range: Some((0.5, 3.5)),
        y_range: Some((0.0, 0.25)),
        legend: true,
        ..Default::default()
    };
    let thesis = |t: &[(&str, f64)]| -> (Vec<f64>, Vec<f64>) {
        t.iter().map(|(s, v)| (spring_index(s) + 0.1, *v)).unzip()
    };
    let (tvx, tvy) = thesis(&THESIS_VISCOUS_CV);
    let (tsx, tsy) = thesis(&THESIS_STRUCTURAL_CV);
    let xs: Vec<f64> = springs.iter().map(|s| spring_index(s)).collect();
    let fchart = ErrorBarChart {
        x_label: "spring (1 = K1, 2 = K2, 3 = K3)".into(),
        y_label: "SD of coefficient (% of mean)".into(),
        points: vec![
            ErrorSeries {
                label: "viscous c".into(),
                x: xs.clone(),
                y: cv_v.clone(),
                colour: Some(1),
                ..Default::default()
            },
            ErrorSeries {
                label: "structural γ".into(),
                x: xs,
                y: cv_s.clone(),
                colour: Some(0),
                ..Default::default()
            },
            ErrorSeries {
                label: "thesis, viscous".into(),
                x: tvx,
                y: tvy,
                colour: Some(4),
                ..Default::default()
            },
            ErrorSeries {
                label: "thesis, structural".into(),
                x: tsx,
                y: tsy,
                colour: Some(5),
                ..Default::default()
            },
        ],
        x_range: Some((0.5, 3.5)),
        legend: true,
        ..Default::default()
    };
    let svg = panels::small_multiples(&[
        ("b  cyclic loading", &b),
        ("c  static load tests", &c),
        ("d  stiffness and radius", &d),
        ("e  structural loss factor", &e),
        ("e′  damping-model selection (§1.3.1)", &fchart),
    ])
    .map_err(anyhow::Error::msg)?;
    let summary: Vec<String> = (0..springs.len())
        .map(|i| {
            format!(
                "{}: k = {:.3} N m/rad, γ = {:.3} ± {:.3}, CV viscous {:.1} %, structural {:.1} %",
                springs[i], k_static[i], g_mean[i], g_sd[i], cv_v[i], cv_s[i]
            )
        })
        .collect();
    let caption = format!(
        "Bench tests of the silicone torsion springs, from the spring tester's logs. (b) Torque against twist over the analysed cycles of one cyclic test, with the least-squares fit $tau = k theta + c dot(theta) + tau_0$. (c) Static load test: torque at each held twist (mean over the second half of the hold, after relaxation) and the straight-line fit whose slope is the stiffness. (d) Static stiffness against the radius of the spring's cylindrical region with $k = a R^4$ (Eq. A.8, $a$ fitted through the origin; the thesis gives neither the length nor the shear modulus). (e) Structural loss factor $gamma = c omega \\/ k$ of each cyclic test, mean ± SD over tests, with the hawkmoth and cockroach values the thesis quotes. (e′, added) The model-selection criterion of §1.3.1: SD of each model's coefficient across tests as % of its mean (viscous $c$ vs structural $gamma$), next to the thesis's values. Gaps we filled: cycles, frequency steps, static angles and holds are our protocol choices (`data/protocols/spring_characterization.toml`); angle and torque are low-passed alike (zero-phase Butterworth) before the fit; coefficients are pooled over all amplitudes and frequencies of a spring. Calibrated: each spring's viscous coefficient is fitted so that the twin's structural SD is the thesis's (11.7, 6, 22.3 %); the viscous SDs are then predictions of that two-part (structural plus viscous) damping. Photo (a) is a separate placeholder. {}.",
        summary.join("; ")
    );
    figure::publish(
        ctx,
        "Figure 1.3b–e",
        "Characterization of silicone torsion springs",
        &caption,
        source_of(ctx, "spring_characterization")?,
        &svg,
        vec![
            Col::str("spring", springs),
            Col::f64("radius_mm", radius),
            Col::f64("k_static", k_static),
            Col::f64("loss_factor_mean", g_mean),
            Col::f64("loss_factor_sd", g_sd),
            Col::f64("viscous_cv_percent", cv_v),
            Col::f64("structural_cv_percent", cv_s),
        ],
    )
}

/// K1 → 1, K2 → 2, …; anything else → 0.
fn spring_index(s: &str) -> f64 {
    s.trim_start_matches('K').parse().unwrap_or(0.0)
}

/// Fig 1.4's example: the thesis's configuration (§1.3.3 caption of Fig 1.4).
const EXAMPLE_K: f64 = 0.416;
const EXAMPLE_I: f64 = 10.5e-4;
const EXAMPLE_PHI0: f64 = 31.0;

pub fn fig1_4() -> Stage {
    Stage::new("fig1_4", file!(), run_fig1_4)
        .section("ch1_analysis")
        .input("ingest_ch1_sweep", "samples/")
        .input("ingest_ch1_sweep", "trials.parquet")
        .input("ch1_trials", "trials.parquet")
        .outputs(&figure::OUTPUTS)
}

fn run_fig1_4(ctx: &Ctx, p: &Ch1Analysis) -> Result<()> {
    let path = ctx.input("ch1_trials", "trials.parquet")?;
    let df = table::read(path)?;
    let (ids, status) = (
        table::strs(&df, "trial_id", path)?,
        table::strs(&df, "status", path)?,
    );
    let (ks, its, phi0, fs, gain, wamp) = (
        table::f64s(&df, "k_s", path)?,
        table::f64s(&df, "i_t", path)?,
        table::f64s(&df, "phi0_deg", path)?,
        table::f64s(&df, "f_hz", path)?,
        table::f64s(&df, "gain", path)?,
        table::f64s(&df, "wing_amplitude", path)?,
    );
    if ids.is_empty() {
        bail!("no analysed Ch1 trials");
    }
    // The configuration nearest the thesis's example (relative distance in k and I), then the amplitude nearest 31°.
    let dist = |i: usize| {
        ((ks[i] - EXAMPLE_K) / EXAMPLE_K).abs() + ((its[i] - EXAMPLE_I) / EXAMPLE_I).abs()
    };
    let best = (0..ids.len())
        .min_by(|&a, &b| dist(a).total_cmp(&dist(b)))
        .unwrap();
    let (k, it) = (ks[best], its[best]);
    let config: Vec<usize> = (0..ids.len())
        .filter(|&i| ks[i] == k && its[i] == it)
        .collect();
    let amp = config
        .iter()
        .map(|&i| phi0[i])
        .min_by(|a, b| {
            (a - EXAMPLE_PHI0)
                .abs()
                .total_cmp(&(b - EXAMPLE_PHI0).abs())
        })
        .unwrap();
    let mut curve: Vec<usize> = config.iter().copied().filter(|&i| phi0[i] == amp).collect();
    curve.sort_by(|&a, &b| fs[a].total_cmp(&fs[b]));
    ctx.metric("example_k_s", k)?;
    ctx.metric("example_i_t", it)?;
    ctx.metric("example_phi0_deg", amp)?;

    // (b) the resonance curve with its polynomial and half-maximum width.
    let ok: Vec<usize> = curve
        .iter()
        .copied()
        .filter(|&i| status[i] == "ok")
        .collect();
    let (cf, cg, ca): (Vec<f64>, Vec<f64>, Vec<f64>) = (
        ok.iter().map(|&i| fs[i]).collect(),
        ok.iter().map(|&i| gain[i]).collect(),
        ok.iter().map(|&i| wamp[i]).collect(),
    );
    let params = SeriesParams {
        inertia: it,
        drag_coefficient: p.drag_coefficient,
        stiffness: k,
        loss_factor: p.loss_factor,
    };
    let mut b_series = vec![Series {
        label: "tests (sine-fit G_K)".into(),
        x: cf.clone(),
        y: cg.clone(),
        style: SeriesStyle::Points,
        colour: Some(0),
    }];
    let mut b_note = String::new();
    let mut f_r = None;
    match resonance_summary(&cf, &cg, &ca, &params, &PeakFitOptions::default()) {
        Ok(r) => {
            let [lo, hi] = r.peak.fit_range_hz;
            let xs: Vec<f64> = (0..100).map(|i| lo + (hi - lo) * i as f64 / 99.0).collect();
            b_series.push(Series {
                label: format!("5th-order fit, {} points", r.peak.fitted_indices.len()),
                x: xs.clone(),
                y: xs.iter().map(|&x| r.peak.poly.eval(x)).collect(),
                style: SeriesStyle::Line,
                colour: Some(1),
            });
            b_series.push(Series {
                label: format!(
                    "peak G_K = {:.2} at f_r = {:.2} Hz",
                    r.peak.peak_gain, r.peak.f_r_hz
                ),
                x: vec![r.peak.f_r_hz],
                y: vec![r.peak.peak_gain],
                style: SeriesStyle::Points,
                colour: Some(7),
            });
            ctx.metric("example_f_r_hz", r.peak.f_r_hz)?;
            f_r = Some(r.peak.f_r_hz);
            ctx.metric("example_peak_gain", r.peak.peak_gain)?;
            match &r.q_half_maximum {
                Ok(q) => {
                    b_series.push(Series {
                        label: format!("half maximum: Δf = {:.2} Hz, Q = {:.2}", q.width_hz, q.q),
                        x: vec![q.f_lo_hz, q.f_hi_hz],
                        y: vec![q.level_gain, q.level_gain],
                        style: SeriesStyle::Dashed,
                        colour: Some(2),
                    });
                    ctx.metric("example_q_half_maximum", q.q)?;
                }
                Err(e) => b_note = format!(" The half-maximum width could not be taken: {e}."),
            }
            if r.peak.at_fit_edge {
                b_note.push_str(" The fitted peak lies at the edge of the tested range.");
            }
        }
        Err(e) => b_note = format!(" No resonance fit on this curve: {e}."),
    }
    let b = LineChart {
        x_label: "driving frequency (Hz)".into(),
        y_label: "kinematic gain G_K".into(),
        series: b_series,
        legend: true,
        ..Default::default()
    };

    // (a) three trials of the curve: lowest, middle and highest tested frequency.
    let picks: Vec<usize> = {
        // Nearest resonance when the fit found it, else the middle test.
        let mid = f_r
            .and_then(|fr| {
                curve
                    .iter()
                    .copied()
                    .min_by(|&a, &b| (fs[a] - fr).abs().total_cmp(&(fs[b] - fr).abs()))
            })
            .unwrap_or(curve[curve.len() / 2]);
        let mut v = vec![curve[0], mid, curve[curve.len() - 1]];
        v.dedup();
        v
    };
    let index_path = ctx.input("ingest_ch1_sweep", "trials.parquet")?;
    let index = table::read(index_path)?;
    let (files, tids, exps) = (
        table::strs(&index, "file", index_path)?,
        table::strs(&index, "trial_id", index_path)?,
        table::strs(&index, "experiment", index_path)?,
    );
    let tables = ctx.input("ingest_ch1_sweep", "samples/")?;
    let mut opts = TrialOptions::default();
    opts.kinematics.order = p.filter_order;
    opts.kinematics.cutoff_hz = p.cutoff_hz;
    opts.skip_s = p.skip_s;
    let mut panels_a = Vec::new();
    let mut data: BTreeMap<&str, Vec<f64>> = BTreeMap::new();
    let mut data_trial = Vec::new();
    for &i in &picks {
        let row = (0..files.len())
            .find(|&j| tids[j] == ids[i] && exps[j] == "ch1_sweep")
            .with_context(|| format!("trial {} not in the ingest index", ids[i]))?;
        let trial = read_table_expect(&tables.join(&files[row]), &[MOTOR, WING])?;
        let (m, w) = (trial.channel(MOTOR)?, trial.channel(WING)?);
        let t = m.time_s();
        let km = kinematics(&t, &m.values, &opts.kinematics)?;
        let kw = kinematics(&t, &w.values, &opts.kinematics)?;
        let fit = analyze_trial(&t, &m.values, &w.values, &params, &opts);
        // Three periods from the start of the analysis window.
        let t0 = p.skip_s.min(t.last().copied().unwrap_or(0.0) * 0.5);
        let t1 = t0 + 3.0 / fs[i];
        let raw: Vec<usize> = (0..t.len()).filter(|&j| t[j] >= t0 && t[j] <= t1).collect();
        let filt: Vec<usize> = (0..km.position.len().min(kw.position.len()))
            .filter(|&j| (km.t0 + j as f64 / km.fs) >= t0 && (km.t0 + j as f64 / km.fs) <= t1)
            .collect();
        let step = (raw.len() / 400).max(1);
        let tr: Vec<f64> = raw.iter().step_by(step).map(|&j| t[j]).collect();
        let tf: Vec<f64> = filt.iter().map(|&j| km.t0 + j as f64 / km.fs).collect();
        let mut series = vec![
            Series {
                label: "motor, raw".into(),
                x: tr.clone(),
                y: raw
                    .iter()
                    .step_by(step)
                    .map(|&j| m.values[j].to_degrees())
                    .collect(),
                style: SeriesStyle::Points,
                colour: Some(0),
            },
            Series {
                label: "wing, raw".into(),
                x: tr.clone(),
                y: raw
                    .iter()
                    .step_by(step)
                    .map(|&j| w.values[j].to_degrees())
                    .collect(),
                style: SeriesStyle::Points,
                colour: Some(1),
            },
            Series {
                label: "filtered".into(),
                x: tf.clone(),
                y: filt.iter().map(|&j| km.position[j].to_degrees()).collect(),
                style: SeriesStyle::Line,
                colour: Some(0),
            },
            Series {
                label: String::new(),
                x: tf.clone(),
                y: filt.iter().map(|&j| kw.position[j].to_degrees()).collect(),
                style: SeriesStyle::Line,
                colour: Some(1),
            },
        ];
        let title = match &fit {
            Ok(f) => {
                series.push(Series {
                    label: "sine fits".into(),
                    x: tf.clone(),
                    y: tf.iter().map(|&x| f.motor.eval(x).to_degrees()).collect(),
                    style: SeriesStyle::Dashed,
                    colour: Some(7),
                });
                series.push(Series {
                    label: String::new(),
                    x: tf.clone(),
                    y: tf.iter().map(|&x| f.wing.eval(x).to_degrees()).collect(),
                    style: SeriesStyle::Dashed,
                    colour: Some(7),
                });
                format!("a  {:.1} Hz: G_K = {:.2}", fs[i], f.gain)
            }
            Err(e) => format!("a  {:.1} Hz: excluded ({e})", fs[i]),
        };
        data_trial.extend(std::iter::repeat_n(ids[i].clone(), tf.len()));
        data.entry("t_s").or_default().extend(&tf);
        data.entry("motor_filtered_deg")
            .or_default()
            .extend(filt.iter().map(|&j| km.position[j].to_degrees()));
        data.entry("wing_filtered_deg")
            .or_default()
            .extend(filt.iter().map(|&j| kw.position[j].to_degrees()));
        let chart = LineChart {
            x_label: "time (s)".into(),
            y_label: "angle (deg)".into(),
            series,
            legend: panels_a.is_empty(),
            ..Default::default()
        };
        panels_a.push((title, Box::new(chart) as Box<dyn Chart>));
    }

    // (c) G_K over amplitude and frequency for the same configuration.
    let amps = unique(config.iter().map(|&i| phi0[i]));
    let freqs = unique(config.iter().map(|&i| fs[i]));
    let mut z = vec![vec![f64::NAN; freqs.len()]; amps.len()];
    for &i in &config {
        let (ix, iy) = (
            freqs.iter().position(|&f| f == fs[i]).unwrap(),
            amps.iter().position(|&a| a == phi0[i]).unwrap(),
        );
        z[iy][ix] = if status[i] == "ok" { gain[i] } else { f64::NAN };
    }
    let c = Heatmap {
        x: freqs,
        y: amps,
        z,
        x_label: "frequency (Hz)".into(),
        y_label: "motor amplitude (deg)".into(),
        z_label: "kinematic gain G_K".into(),
        missing_label: Some("excluded".into()),
        ..Default::default()
    };

    let mut all = panels_a;
    all.push(("b  resonance curve".into(), Box::new(b)));
    all.push(("c  all amplitudes and frequencies".into(), Box::new(c)));
    let refs: Vec<(&str, &dyn Chart)> = all.iter().map(|(l, c)| (l.as_str(), c.as_ref())).collect();
    let svg = panels::small_multiples(&refs).map_err(anyhow::Error::msg)?;
    let exact = (k - EXAMPLE_K).abs() < 1e-9
        && (it - EXAMPLE_I).abs() < 1e-9
        && (amp - EXAMPLE_PHI0).abs() < 1e-9;
    let which = if exact {
        "the thesis's example".to_string()
    } else {
        "the nearest present to the thesis's example (31°, 0.416 N m/rad, 10.5 × 10⁻⁴ kg m²)"
            .to_string()
    };
    let caption = format!(
        "The §1.3.3 / §A.4.3 analysis on one configuration of the Ch1 sweep: k#sub[s] = {k} N m/rad, I#sub[t] = {:.1} × 10⁻⁴ kg m², motor amplitude {amp}° — {which}. (a) Motor (blue) and wing (orange) encoder angles of the curve's lowest tested frequency, the test nearest the fitted resonance and the highest tested frequency over three periods from the start of the analysis window ({} s skipped): raw samples (dots), after the zero-phase {}th-order Butterworth low-pass at {} Hz (lines) and the nonlinear least-squares sine fits (dashed) whose amplitudes give $G_K = theta_0 \\/ phi_0$. (b) The resonance curve: G#sub[K] of every test, the 5th-order polynomial fitted to the 12 tests nearest the measured peak, its maximum (peak gain and resonant frequency) and the full width at half the peak gain that gives Q (Eq. 1.16).{b_note} (c) G#sub[K] over every amplitude and frequency of the configuration (grey: excluded tests).",
        it * 1e4,
        p.skip_s,
        p.filter_order,
        p.cutoff_hz
    );
    let mut cols = vec![Col::str("trial_id", data_trial)];
    cols.extend(data.into_iter().map(|(k, v)| Col::f64(k, v)));
    figure::publish(
        ctx,
        "Figure 1.4",
        "Overview of data processing method",
        &caption,
        source_of(ctx, "ch1_sweep")?,
        &svg,
        cols,
    )
}

fn unique(v: impl Iterator<Item = f64>) -> Vec<f64> {
    let mut u: Vec<f64> = v.collect();
    u.sort_by(|a, b| a.total_cmp(b));
    u.dedup();
    u
}
