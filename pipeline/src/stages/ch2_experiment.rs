//! Chapter 2 experiments: the hardware and configurations (Tables 2.1, 2.2),
//! Experiment 1 — start from rest, then a +50 % input step (Fig 2.4, 2.6, B.1,
//! Table 2.3) — and Experiment 2 — constant cross-flow (Fig 2.5). Each trial
//! is analysed once (filter → sine fits → envelope fits) into a table; the
//! figure stages read those tables. A trial whose analysis fails keeps its
//! row with the reason and is left out of every fit.

use std::collections::BTreeMap;

use anyhow::{Context, Result};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use springwing_figures::{Arrow, ErrorBarChart, ErrorSeries, LineChart, Series, SeriesStyle};
use springwing_ingest::read_table_expect;
use springwing_metrics::ch2::findings::{self as claims, Tested};
use springwing_metrics::ch2::{
    Exclusion, SelectionConstraints, SelectionPolicy, TipSpeed, TransientOptions, TransientResult,
    actual_n, analyze_transient, check_table_2_2, crossflow, select_configurations,
    table_2_1_inertias, table_2_1_springs, table_2_2,
};
use springwing_metrics::comparison::group_spread;
use springwing_signal::fits::{linear_fit, power_law, power_law_inverse};
use springwing_signal::pipeline::{KinematicsOptions, kinematics};
use springwing_signal::sine_fit::{SineFit, SineFitOptions, sine_fit_uniform};

use super::evidence::{self, Estimate, Finding};
use super::figure::{self, Source, TableBody, data_source};
use crate::rules::{Rule, all_positive, butterworth, non_negative, positive};
use crate::stage::{Ctx, NoParams, Params, Stage};
use crate::table::{self, Col};

const MOTOR: &str = "/roboflapper/motor_encoder";
const WING: &str = "/roboflapper/wing_encoder";
/// Samples an Experiment 1 record may lack at its end (see [`transient_of`]).
const MAX_PAD_SAMPLES: usize = 2;
const TABLE_SOURCE: &str = "Lynch 2023, Springs and Wings, Ch. 2 (hardware values as printed)";

/// The analysis of §2.3.3–2.3.4.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ch2Analysis {
    /// Butterworth low-pass before every fit: order and cutoff (Hz), as in
    /// Ch1 (§A.4.3: 5th order, 10 Hz; the Ch2 drive is ≤ 2.9 Hz).
    pub filter_order: usize,
    pub cutoff_hz: f64,
    /// Γ (kg m²) of N = I/(Γθ0).
    pub drag_coefficient: f64,
    /// Final amplitude of each portion: sine fit of its last periods (5, §2.3.3).
    pub fit_last_periods: f64,
    /// Hold θ0 of the envelope at the sine-fit amplitude (the text fits the
    /// sine first); false fits θ0 too.
    pub fix_theta0: bool,
    /// Cross-flow: periods of the steady record fitted (not stated; the last
    /// 10 of 30), ending half a period before the end (filter edge).
    pub crossflow_fit_periods: f64,
    /// Cross-flow sine fit with a free offset (not stated), so the flow's
    /// steady deflection of the spring is not fit error: §2.3.4 measures the
    /// "deviation from a symmetrical sine wave", §2.4.2 calls sinusoidal
    /// "circular in phase space", and §2.5.3 expects the flow to cause "a
    /// consistent off-center stretch in the spring" (Eq 2.20) beside the
    /// non-sinusoidality. `false` counts the centre shift as error (MATLAB's
    /// `sin1` has no offset term).
    pub crossflow_fit_offset: bool,
    /// Periods drawn in the phase plots of Fig 2.5b (2, caption).
    pub phase_plot_periods: f64,
    /// Target N of the example trial of Fig 2.4a (not stated).
    pub example_n: f64,
    /// Target N values drawn in Fig 2.5b (not stated).
    pub phase_plot_n: Vec<f64>,
}

impl Default for Ch2Analysis {
    fn default() -> Self {
        Self {
            filter_order: 5,
            cutoff_hz: 10.0,
            drag_coefficient: 1.07e-3,
            fit_last_periods: 5.0,
            fix_theta0: true,
            crossflow_fit_periods: 10.0,
            crossflow_fit_offset: true,
            phase_plot_periods: 2.0,
            example_n: 5.0,
            phase_plot_n: vec![1.0, 2.0, 4.0, 7.0, 9.0, 10.0],
        }
    }
}

impl Params for Ch2Analysis {
    fn check(&self) -> Rule {
        butterworth(
            ("filter_order", self.filter_order),
            ("cutoff_hz", self.cutoff_hz),
        )?;
        positive("drag_coefficient", self.drag_coefficient)?;
        positive("fit_last_periods", self.fit_last_periods)?;
        positive("crossflow_fit_periods", self.crossflow_fit_periods)?;
        positive("phase_plot_periods", self.phase_plot_periods)?;
        positive("example_n", self.example_n)?;
        all_positive("phase_plot_n", &self.phase_plot_n)
    }
}

impl Ch2Analysis {
    fn kinematics(&self, fs: f64) -> KinematicsOptions {
        KinematicsOptions {
            fs,
            order: self.filter_order,
            cutoff_hz: self.cutoff_hz,
        }
    }
    fn sine(&self) -> SineFitOptions {
        SineFitOptions {
            frequency_band_hz: Some((0.0, self.cutoff_hz)),
            ..Default::default()
        }
    }
}

fn fmt_opt(v: f64, digits: usize) -> String {
    if v.is_finite() {
        format!("{v:.digits$}")
    } else {
        "–".into()
    }
}

// ---------------------------------------------------------------------------
// Tables 2.1 and 2.2

/// Writes the tested findings of a figure stage (declared output
/// [`evidence::FINDINGS`]) and returns the caption's sentence on them; a
/// finding that cannot be tested on this run (too few configurations) is
/// named in the sentence instead.
fn record_findings(ctx: &Ctx, tested: Vec<Result<Option<Tested>, String>>) -> Result<String> {
    let mut rows = Vec::new();
    let mut text = Vec::new();
    for t in tested {
        match t {
            Ok(Some(t)) => {
                text.push(format!(
                    "Thesis finding ({}): “{}” — {} on this run: {}.",
                    t.claim.place,
                    springwing_figures::caption::escape_markup(t.claim.finding),
                    if t.holds { "holds" } else { "does not hold" },
                    t.detail
                ));
                rows.push(Finding::new(
                    t.claim.figure,
                    t.claim.finding,
                    t.claim.place,
                    t.holds,
                    t.detail,
                ));
            }
            Ok(None) => {}
            Err(e) => text.push(format!(
                "A thesis finding could not be tested on this run ({e})."
            )),
        }
    }
    evidence::write_findings(ctx, &rows)?;
    // The caption is Typst markup: the findings' words are text.
    let mut out = String::new();
    for ch in text.join(" ").chars() {
        if matches!(ch, '_' | '*' | '$' | '@' | '<' | '#' | '`' | '\\') {
            out.push('\\');
        }
        out.push(ch);
    }
    Ok(out)
}

/// A finding test's result for [`record_findings`].
fn found(r: Result<Tested, springwing_metrics::MetricError>) -> Result<Option<Tested>, String> {
    r.map(Some).map_err(|e| e.to_string())
}

pub fn table2_1() -> Stage {
    Stage::new("table2_1", file!(), run_table2_1).outputs(&figure::TABLE_OUTPUTS)
}

fn run_table2_1(ctx: &Ctx, _: &NoParams) -> Result<()> {
    let (inertias, springs) = (table_2_1_inertias(), table_2_1_springs());
    let rows: Vec<Vec<String>> = (0..inertias.len().max(springs.len()))
        .map(|i| {
            let cell = |v: Option<&springwing_metrics::ch2::Labeled>| {
                v.map_or((String::new(), String::new()), |l| {
                    (l.label.clone(), format!("{}", l.value))
                })
            };
            let (il, iv) = cell(inertias.get(i));
            let (sl, sv) = cell(springs.get(i));
            vec![il, iv, sl, sv]
        })
        .collect();
    let labels: Vec<String> = inertias
        .iter()
        .chain(&springs)
        .map(|l| l.label.clone())
        .collect();
    let kinds: Vec<String> = inertias
        .iter()
        .map(|_| "inertia (kg m²)".to_string())
        .chain(springs.iter().map(|_| "stiffness (N m/rad)".to_string()))
        .collect();
    let values: Vec<f64> = inertias.iter().chain(&springs).map(|l| l.value).collect();
    figure::publish_table(
        ctx,
        "Table 2.1",
        "Inertia and spring stiffness values for the roboflapper",
        "The four inertias and three silicone springs of the Chapter 2 roboflapper, as printed. We take the inertias as total inertias $I_t$ (system plus added mass): IA equals the Chapter 1 total inertia of $10.5 times 10^(-4)$ kg m². K1 is printed 0.164 here and 0.163 in Chapter 1.",
        Source::Literature {
            citation: TABLE_SOURCE.into(),
        },
        &TableBody {
            header: vec![
                "Inertia".into(),
                "Value (kg m²)".into(),
                "Spring".into(),
                "Value (N m rad⁻¹)".into(),
            ],
            rows,
        },
        vec![
            Col::str("label", labels),
            Col::str("kind", kinds),
            Col::f64("value", values),
        ],
    )
}

/// Step 4 of §2.3.2 and the unstated parts of step 3.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Table22Params {
    /// Stand-in for step 4 ("select a configuration … from the non-excluded").
    pub policy: SelectionPolicy,
    /// Definition of Ū_tip in Re (not defined in the text).
    pub tip_speed: TipSpeed,
    /// ν (m²/s), not given: water at 20 °C.
    pub kinematic_viscosity: f64,
    /// Lower amplitude limit from "≈ 30–120° peak-to-peak" (deg zero-to-peak); 0 disables.
    pub min_amplitude_deg: f64,
}

impl Default for Table22Params {
    fn default() -> Self {
        let c = SelectionConstraints::default();
        Self {
            policy: SelectionPolicy::MinReynoldsRangeMaxFrequency,
            tip_speed: c.tip_speed,
            kinematic_viscosity: c.kinematic_viscosity,
            min_amplitude_deg: c.min_amplitude_deg.unwrap_or(0.0),
        }
    }
}

impl Params for Table22Params {
    fn check(&self) -> Rule {
        positive("kinematic_viscosity", self.kinematic_viscosity)?;
        non_negative("min_amplitude_deg", self.min_amplitude_deg)
    }
}

pub fn table2_2() -> Stage {
    Stage::new("table2_2", file!(), run_table2_2).outputs(&figure::TABLE_OUTPUTS)
}

fn exclusion_text(e: Exclusion) -> &'static str {
    match e {
        Exclusion::AmplitudeAbove => "θ0 > 60°",
        Exclusion::AmplitudeBelow => "θ0 below the control limit",
        Exclusion::FrequencyOutOfRange => "f_r outside 1–3 Hz",
        Exclusion::ReynoldsAbove => "Re > 15 000",
    }
}

fn run_table2_2(ctx: &Ctx, p: &Table22Params) -> Result<()> {
    let c = SelectionConstraints {
        tip_speed: p.tip_speed,
        kinematic_viscosity: p.kinematic_viscosity,
        min_amplitude_deg: (p.min_amplitude_deg > 0.0).then_some(p.min_amplitude_deg),
        ..Default::default()
    };
    let printed = table_2_2();
    let ns: Vec<f64> = printed.iter().map(|r| r.n).collect();
    let sel = select_configurations(
        &ns,
        &table_2_1_inertias(),
        &table_2_1_springs(),
        &c,
        p.policy,
    );
    let checks = check_table_2_2(&sel, &c);
    let mut rows = Vec::new();
    let mut cols: BTreeMap<&str, Vec<String>> = BTreeMap::new();
    let mut nums: BTreeMap<&str, Vec<f64>> = BTreeMap::new();
    for ((row, chk), chosen) in printed.iter().zip(&checks).zip(&sel.chosen) {
        // Why a printed row is not what §2.3.2 gives, in words.
        let mut why: Vec<String> = Vec::new();
        if !chk.printed_survives {
            let cand = sel
                .candidates
                .iter()
                .flatten()
                .find(|x| x.n == row.n && x.spring == row.spring && x.inertia == row.inertia);
            let reason = cand
                .and_then(|x| x.excluded)
                .map_or("excluded", exclusion_text);
            why.push(format!("printed configuration fails steps 1–3 ({reason})"));
        }
        if !chk.amplitude_matches {
            why.push(format!(
                "θ0 = I/(ΓN) gives {:.2}°, printed {}°",
                chk.amplitude_deg, row.amplitude_deg
            ));
        }
        if !chk.frequency_matches {
            let alt = if chk.springs_matching_frequency.is_empty() {
                String::new()
            } else {
                format!(
                    " (printed value matches {} + {})",
                    chk.springs_matching_frequency.join("/"),
                    row.inertia
                )
            };
            why.push(format!(
                "Eq A.15 gives {:.3} Hz, printed {} Hz{alt}",
                chk.frequency_hz, row.frequency_hz
            ));
        }
        if !chk.policy_matches {
            why.push("our step-4 policy picks another survivor".into());
        }
        let status = if why.is_empty() {
            "reproduced".to_string()
        } else {
            why.join("; ")
        };
        let (cs, ci, ca, cf, cr) = match chosen {
            Some(x) => (
                x.spring.clone(),
                x.inertia.clone(),
                x.amplitude_deg,
                x.f_r_hz,
                x.reynolds,
            ),
            None => ("none".into(), "none".into(), f64::NAN, f64::NAN, f64::NAN),
        };
        rows.push(vec![
            format!("{}", row.n),
            row.spring.to_string(),
            row.inertia.to_string(),
            format!("{}", row.amplitude_deg),
            format!("{:.2}", row.frequency_hz),
            format!("{cs} + {ci}"),
            fmt_opt(ca, 2),
            fmt_opt(cf, 3),
            fmt_opt(cr, 0),
            status.clone(),
        ]);
        cols.entry("printed_spring")
            .or_default()
            .push(row.spring.into());
        cols.entry("printed_inertia")
            .or_default()
            .push(row.inertia.into());
        cols.entry("our_spring").or_default().push(cs);
        cols.entry("our_inertia").or_default().push(ci);
        cols.entry("status").or_default().push(status);
        nums.entry("N").or_default().push(row.n);
        nums.entry("printed_amplitude_deg")
            .or_default()
            .push(row.amplitude_deg);
        nums.entry("printed_frequency_hz")
            .or_default()
            .push(row.frequency_hz);
        nums.entry("printed_config_amplitude_deg")
            .or_default()
            .push(chk.amplitude_deg);
        nums.entry("printed_config_frequency_hz")
            .or_default()
            .push(chk.frequency_hz);
        nums.entry("our_amplitude_deg").or_default().push(ca);
        nums.entry("our_frequency_hz").or_default().push(cf);
        nums.entry("our_reynolds").or_default().push(cr);
    }
    let count = |f: fn(&springwing_metrics::ch2::Table22Check) -> bool| {
        checks.iter().filter(|c| f(c)).count()
    };
    ctx.metric("rows_policy_reproduced", count(|c| c.policy_matches))?;
    ctx.metric("rows_amplitude_reproduced", count(|c| c.amplitude_matches))?;
    ctx.metric("rows_frequency_reproduced", count(|c| c.frequency_matches))?;
    ctx.metric("rows_printed_survive", count(|c| c.printed_survives))?;
    if let Some(w) = sel.reynolds_window {
        ctx.metric("reynolds_window", w)?;
    }
    let caption = format!(
        "Left: Table 2.2 as printed (amplitude zero-to-peak, frequency in Hz); this is what the experiments run. Right: the configuration our implementation of the selection of §2.3.2 picks for each N, with θ0 = I/(ΓN), f#sub[r] from Eq. A.15 and Re = Ū#sub[tip] c̄/ν. Step 4 of the text is not a rule; we stand in for it with the policy `{:?}` (narrowest Re window holding a survivor for every N, then the highest f#sub[r]). Ū#sub[tip] (`{:?}`) and ν = {} m²/s are not given in the text. The last column says for each printed row why it is not reproduced: {} of 10 rows match our choice, {} printed amplitudes and {} printed frequencies match the formulas (N = 7: 36.8° is N ≈ 6.93; N = 6, 7: 1.45 Hz is K2 + ID, not the printed K3).",
        p.policy,
        p.tip_speed,
        p.kinematic_viscosity,
        count(|c| c.policy_matches),
        count(|c| c.amplitude_matches),
        count(|c| c.frequency_matches)
    );
    let mut data: Vec<Col> = cols.into_iter().map(|(k, v)| Col::str(k, v)).collect();
    data.extend(nums.into_iter().map(|(k, v)| Col::f64(k, v)));
    figure::publish_table(
        ctx,
        "Table 2.2",
        "Configurations for each value of N: as printed and as the selection of §2.3.2 gives them",
        &caption,
        Source::Analytic {
            equations: "θ0 = I/(ΓN), Eq. A.15, Re filter (§2.3.2)".into(),
        },
        &TableBody {
            header: [
                "N",
                "Spring",
                "Inertia",
                "Amplitude (deg)",
                "Frequency (Hz)",
                "Ours",
                "θ0 (deg)",
                "f_r (Hz)",
                "Re",
                "Printed row vs §2.3.2",
            ]
            .iter()
            .map(|s| s.to_string())
            .collect(),
            rows,
        },
        data,
    )
}

// ---------------------------------------------------------------------------
// Experiment 1: start-up and step (§2.3.3)

pub fn ch2_transients() -> Stage {
    Stage::new("ch2_transients", file!(), run_transients)
        .section("ch2_analysis")
        .input("ingest_ch2_step", "samples/")
        .input("ingest_ch2_step", "trials.parquet")
        .outputs(&["trials.parquet", evidence::ESTIMATES])
}

/// Metadata of one Experiment 1 or 2 trial.
struct Meta {
    file: String,
    trial: String,
    origin: String,
    seed: String,
    n_target: f64,
    repeat: f64,
    spring: String,
    inertia: String,
    i_t: f64,
    f_hz: f64,
    rate_hz: f64,
}

fn meta(rel: &str, t: &springwing_ingest::Trial) -> Result<Meta> {
    let num = |k: &str| t.param_f64(k).map_err(anyhow::Error::from);
    Ok(Meta {
        file: rel.to_string(),
        trial: t.trial_id.clone(),
        origin: t.source.clone(),
        seed: t.metadata.get("twin_seed").cloned().unwrap_or_default(),
        n_target: num("n_target")?,
        repeat: t
            .metadata
            .get("repeat")
            .and_then(|r| r.parse().ok())
            .unwrap_or(0.0),
        spring: t.param("spring")?.to_string(),
        inertia: t.param("inertia")?.to_string(),
        i_t: num("i_t")?,
        f_hz: num("f_hz")?,
        rate_hz: num("rate_hz")?,
    })
}

fn meta_cols(m: &[&Meta]) -> Vec<Col> {
    vec![
        Col::str("file", m.iter().map(|r| r.file.clone()).collect()),
        Col::str("trial_id", m.iter().map(|r| r.trial.clone()).collect()),
        Col::str("source", m.iter().map(|r| r.origin.clone()).collect()),
        Col::str("twin_seed", m.iter().map(|r| r.seed.clone()).collect()),
        Col::f64("n_target", m.iter().map(|r| r.n_target).collect()),
        Col::f64("repeat", m.iter().map(|r| r.repeat).collect()),
        Col::str("spring", m.iter().map(|r| r.spring.clone()).collect()),
        Col::str("inertia", m.iter().map(|r| r.inertia.clone()).collect()),
        Col::f64("i_t", m.iter().map(|r| r.i_t).collect()),
        Col::f64("f_hz", m.iter().map(|r| r.f_hz).collect()),
    ]
}

/// Filter the wing angle and run the §2.3.3 analysis on one trial.
/// One Experiment 1 trial analysed, with the filtered angles (rad) for plots.
struct Analysed {
    m: Meta,
    r: Result<TransientResult, String>,
    wing: Vec<f64>,
    motor: Vec<f64>,
    fs: f64,
    periods_per_portion: f64,
}

fn transient_of(path: &std::path::Path, rel: &str, p: &Ch2Analysis) -> Result<Analysed> {
    let trial = read_table_expect(path, &[MOTOR, WING])?;
    let m = meta(rel, &trial)?;
    let before = trial.param_f64("periods_before")?;
    let after = trial.param_f64("periods_after")?;
    let wing = trial.channel(WING)?;
    let motor = trial.channel(MOTOR)?;
    let analysed = (|| -> Result<(TransientResult, Vec<f64>, Vec<f64>, f64), String> {
        if (before - after).abs() > 1e-9 {
            return Err(format!(
                "portions of unequal length ({before} and {after} periods)"
            ));
        }
        let mut kw = kinematics(&wing.time_s(), &wing.values, &p.kinematics(m.rate_hz))
            .map_err(|e| e.to_string())?;
        // The uniform grid ends at the last sample's (jittered) time, so a
        // record of exactly 2 × 15 periods can come out a sample short. Up to
        // MAX_PAD_SAMPLES are filled with the last value (they only enter the
        // final-amplitude sine fit of the step portion); a larger shortfall
        // is reported as too short.
        let need = 2 * (before * kw.fs / m.f_hz).round() as usize;
        pad_end(&mut kw.position, need, MAX_PAD_SAMPLES);
        let km = kinematics(&motor.time_s(), &motor.values, &p.kinematics(m.rate_hz))
            .map_err(|e| e.to_string())?;
        let opts = TransientOptions {
            periods_per_portion: before,
            fit_last_periods: p.fit_last_periods,
            fix_theta0: p.fix_theta0,
            sine: p.sine(),
            ..Default::default()
        };
        let r = analyze_transient(
            &kw.position,
            kw.fs,
            m.f_hz,
            m.i_t,
            p.drag_coefficient,
            &opts,
        )
        .map_err(|e| e.to_string())?;
        for (name, portion) in [("start-up", &r.start), ("step", &r.step)] {
            let l = portion.envelope.lambda.value;
            if !(l > 0.0 && l.is_finite()) {
                return Err(format!("{name} envelope rate λ = {l} is not positive"));
            }
        }
        Ok((r, kw.position, km.position, kw.fs))
    })();
    Ok(match analysed {
        Ok((r, wing, motor, fs)) => Analysed {
            m,
            r: Ok(r),
            wing,
            motor,
            fs,
            periods_per_portion: before,
        },
        Err(e) => Analysed {
            m,
            r: Err(e),
            wing: Vec::new(),
            motor: Vec::new(),
            fs: f64::NAN,
            periods_per_portion: before,
        },
    })
}

/// Extend `v` to `need` samples with its last value if it lacks at most
/// `max` of them; returns how many were added.
fn pad_end(v: &mut Vec<f64>, need: usize, max: usize) -> usize {
    let short = need.saturating_sub(v.len());
    match v.last() {
        Some(&last) if short > 0 && short <= max => {
            v.extend(std::iter::repeat_n(last, short));
            short
        }
        _ => 0,
    }
}

fn run_transients(ctx: &Ctx, p: &Ch2Analysis) -> Result<()> {
    let (tables, files) = super::ingest::experiment_files(ctx, "ch2_step")?;
    let bar = ctx.progress(files.len() as u64, "ch2 step trials analysed");
    let rows: Vec<Result<(Meta, Result<TransientResult, String>)>> = files
        .par_iter()
        .map(|rel| {
            let a = transient_of(&tables.join(rel), rel, p)
                .with_context(|| format!("reading {rel}"))?;
            bar.inc(1);
            Ok((a.m, a.r))
        })
        .collect();
    bar.finish_and_clear();
    let mut rows: Vec<(Meta, Result<TransientResult, String>)> =
        rows.into_iter().collect::<Result<_>>()?;
    rows.sort_by(|a, b| {
        a.0.n_target
            .total_cmp(&b.0.n_target)
            .then(a.0.repeat.total_cmp(&b.0.repeat))
    });
    ctx.metric("trials", rows.len())?;
    ctx.metric("excluded", rows.iter().filter(|r| r.1.is_err()).count())?;
    let metas: Vec<&Meta> = rows.iter().map(|r| &r.0).collect();
    let mut cols = meta_cols(&metas);
    cols.push(Col::str(
        "status",
        rows.iter()
            .map(|r| {
                r.1.as_ref()
                    .map_or_else(|e| format!("excluded: {e}"), |_| "ok".into())
            })
            .collect(),
    ));
    let get = |f: &dyn Fn(&TransientResult) -> f64| {
        rows.iter()
            .map(|r| r.1.as_ref().map_or(f64::NAN, f))
            .collect::<Vec<f64>>()
    };
    cols.push(Col::f64(
        "start_amplitude_rad",
        get(&|r| r.start.sine.amplitude),
    ));
    cols.push(Col::f64(
        "start_lambda",
        get(&|r| r.start.envelope.lambda.value),
    ));
    cols.push(Col::f64(
        "start_envelope_r2",
        get(&|r| r.start.envelope.gof.r_squared),
    ));
    cols.push(Col::f64("start_t95", get(&|r| r.start.t95_strokes)));
    cols.push(Col::f64("start_N", get(&|r| r.start.weis_fogh)));
    cols.push(Col::f64(
        "step_amplitude_rad",
        get(&|r| r.step.sine.amplitude),
    ));
    cols.push(Col::f64(
        "step_lambda",
        get(&|r| r.step.envelope.lambda.value),
    ));
    cols.push(Col::f64(
        "step_envelope_r2",
        get(&|r| r.step.envelope.gof.r_squared),
    ));
    cols.push(Col::f64("step_t95", get(&|r| r.step.t95_strokes)));
    cols.push(Col::f64("step_N", get(&|r| r.step.weis_fogh)));
    table::write(&ctx.output("trials.parquet")?, cols)?;
    // Estimates of what the twin knows, named as its truth: t̂95 with its
    // interval (correlated envelope residuals and the measured θ0, see
    // `t95_uncertainty`), and N of each portion.
    let mut est = Vec::new();
    for (m, r) in &rows {
        let Ok(r) = r else { continue };
        for (phase, portion) in [("start", &r.start), ("step", &r.step)] {
            let [lo, hi] = portion.t95.ci95;
            let mut e = Estimate::new(
                "ch2_step",
                &format!("t95_{phase}_strokes"),
                &m.trial,
                portion.t95_strokes,
            );
            if lo.is_finite() && hi.is_finite() {
                e = e.interval(lo, hi);
            }
            est.push(e);
            est.push(Estimate::new(
                "ch2_step",
                &format!("weis_fogh_{phase}"),
                &m.trial,
                portion.weis_fogh,
            ));
        }
    }
    evidence::write_estimates(ctx, &est)
}

/// The Experiment 1 table read back.
struct Transients {
    source: Source,
    file: Vec<String>,
    status: Vec<String>,
    c: BTreeMap<&'static str, Vec<f64>>,
}

impl Transients {
    fn read(ctx: &Ctx) -> Result<Self> {
        let path = ctx.input("ch2_transients", "trials.parquet")?;
        let df = table::read(path)?;
        let mut c = BTreeMap::new();
        for k in [
            "n_target",
            "repeat",
            "i_t",
            "f_hz",
            "start_amplitude_rad",
            "start_t95",
            "start_N",
            "step_t95",
            "step_N",
        ] {
            c.insert(k, table::f64s(&df, k, path)?);
        }
        Ok(Transients {
            source: data_source(
                &table::strs(&df, "source", path)?,
                &table::strs(&df, "twin_seed", path)?,
            ),
            file: table::strs(&df, "file", path)?,
            status: table::strs(&df, "status", path)?,
            c,
        })
    }
    fn ok(&self) -> Vec<usize> {
        (0..self.status.len())
            .filter(|&i| self.status[i] == "ok")
            .collect()
    }
    fn pick(&self, col: &str, idx: &[usize]) -> Vec<f64> {
        idx.iter().map(|&i| self.c[col][i]).collect()
    }
    fn excluded_note(&self) -> String {
        let ex: Vec<String> = (0..self.status.len())
            .filter(|&i| self.status[i] != "ok")
            .map(|i| format!("{} ({})", self.file[i], self.status[i]))
            .collect();
        if ex.is_empty() {
            "No trial was excluded.".into()
        } else {
            format!("Excluded from the fits: {}.", ex.join("; "))
        }
    }
}

pub fn table2_3() -> Stage {
    Stage::new("table2_3", file!(), run_table2_3)
        .section("ch2_analysis")
        .input("ch2_transients", "trials.parquet")
        .outputs(&figure::TABLE_OUTPUTS)
}

/// Table 2.3 as printed: goal N → (mean, SD).
const TABLE_2_3: [(f64, f64, f64); 10] = [
    (1.0, 1.0, 0.01),
    (2.0, 2.0, 0.01),
    (3.0, 3.0, 0.01),
    (4.0, 4.0, 0.01),
    (5.0, 5.0, 0.04),
    (6.0, 6.0, 0.01),
    (7.0, 6.9, 0.02),
    (8.0, 8.0, 0.02),
    (9.0, 9.0, 0.03),
    (10.0, 10.0, 0.03),
];

fn run_table2_3(ctx: &Ctx, p: &Ch2Analysis) -> Result<()> {
    let t = Transients::read(ctx)?;
    let mut goals: Vec<f64> = t.c["n_target"].clone();
    goals.sort_by(|a, b| a.total_cmp(b));
    goals.dedup();
    let (mut rows, mut g_col, mut mean_col, mut sd_col, mut n_col) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for g in goals {
        let all: Vec<usize> = (0..t.status.len())
            .filter(|&i| t.c["n_target"][i] == g)
            .collect();
        let ok: Vec<usize> = all
            .iter()
            .copied()
            .filter(|&i| t.status[i] == "ok")
            .collect();
        let inertia = t.c["i_t"][all[0]];
        let amps = t.pick("start_amplitude_rad", &ok);
        let printed = TABLE_2_3
            .iter()
            .find(|r| r.0 == g)
            .map_or("–".to_string(), |r| format!("{:.1} ± {:.2}", r.1, r.2));
        let (mean, sd) = if amps.is_empty() {
            (f64::NAN, f64::NAN)
        } else {
            let a = actual_n(g, inertia, p.drag_coefficient, &amps);
            (a.values.mean, a.values.sd)
        };
        ctx.metric(&format!("N_goal{g}"), mean)?;
        ctx.metric(&format!("N_sd_goal{g}"), sd)?;
        rows.push(vec![
            format!("{g}"),
            format!("{} ± {}", fmt_opt(mean, 2), fmt_opt(sd, 3)),
            printed,
            format!("{} of {}", ok.len(), all.len()),
        ]);
        g_col.push(g);
        mean_col.push(mean);
        sd_col.push(sd);
        n_col.push(ok.len() as i64);
    }
    figure::publish_table(
        ctx,
        "Table 2.3",
        "Mean experimental N values and standard deviations",
        &format!(
            "Weis-Fogh number N = I/(Γθ0) of each start-up portion, θ0 from a sine fit to its last {} periods (§2.3.3), as mean ± sample SD over the repeats of each goal N, beside the thesis's values. {}",
            p.fit_last_periods,
            t.excluded_note()
        ),
        t.source.clone(),
        &TableBody {
            header: vec![
                "Goal N".into(),
                "Actual N (ours)".into(),
                "Actual N (thesis)".into(),
                "Repeats used".into(),
            ],
            rows,
        },
        vec![
            Col::f64("goal_N", g_col),
            Col::f64("N_mean", mean_col),
            Col::f64("N_sd", sd_col),
            Col::i64("repeats_used", n_col),
        ],
    )
}

pub fn fig2_4a() -> Stage {
    Stage::new("fig2_4a", file!(), run_fig2_4a)
        .section("ch2_analysis")
        .input("ingest_ch2_step", "samples/")
        .input("ch2_transients", "trials.parquet")
        .outputs(&figure::OUTPUTS)
}

fn run_fig2_4a(ctx: &Ctx, p: &Ch2Analysis) -> Result<()> {
    let t = Transients::read(ctx)?;
    let ok = t.ok();
    let &i = ok
        .iter()
        .min_by(|&&a, &&b| {
            (t.c["n_target"][a] - p.example_n)
                .abs()
                .total_cmp(&(t.c["n_target"][b] - p.example_n).abs())
                .then(t.c["repeat"][a].total_cmp(&t.c["repeat"][b]))
        })
        .context("no analysed Experiment 1 trial to draw")?;
    let rel = t.file[i].clone();
    let a = transient_of(
        &ctx.input("ingest_ch2_step", "samples/")?.join(&rel),
        &rel,
        p,
    )?;
    let (m, wing, motor, fs) = (&a.m, &a.wing, &a.motor, a.fs);
    let r = a.r.as_ref().map_err(|e| anyhow::anyhow!("{e}"))?;
    let every = (wing.len() / 3000).max(1);
    let ts: Vec<f64> = (0..wing.len())
        .step_by(every)
        .map(|k| k as f64 / fs)
        .collect();
    let deg = |v: &[f64]| {
        (0..v.len())
            .step_by(every)
            .map(|k| v[k].to_degrees())
            .collect::<Vec<f64>>()
    };
    let (wd, md) = (deg(wing), deg(motor));
    // Envelope fits: start-up from 0, step from the start-up amplitude.
    // The step portion starts where analyze_transient starts it.
    let t_step = (a.periods_per_portion * fs / m.f_hz).round() / fs;
    let fit_t: Vec<f64> = (0..200).map(|k| k as f64 / 199.0 * t_step).collect();
    let start_fit: Vec<f64> = fit_t
        .iter()
        .map(|&x| r.start.envelope.eval(x).to_degrees())
        .collect();
    let step_fit: Vec<f64> = fit_t
        .iter()
        .map(|&x| (r.start.sine.amplitude + r.step.envelope.eval(x)).to_degrees())
        .collect();
    let mut peak_t: Vec<f64> = r.start.peak_times.clone();
    peak_t.extend(r.step.peak_times.iter().map(|x| x + t_step));
    let peak_v: Vec<f64> = r
        .start
        .peak_values
        .iter()
        .chain(&r.step.peak_values)
        .map(|v| v.to_degrees())
        .collect();
    let chart = LineChart {
        x_label: "time (s)".into(),
        y_label: "angle (deg)".into(),
        series: vec![
            Series {
                label: "servo (motor) angle".into(),
                x: ts.clone(),
                y: md,
                style: SeriesStyle::Line,
                colour: Some(0),
            },
            Series {
                label: "wing angle".into(),
                x: ts.clone(),
                y: wd.clone(),
                style: SeriesStyle::Line,
                colour: Some(1),
            },
            Series {
                label: "peaks of |θ|".into(),
                x: peak_t.clone(),
                y: peak_v.clone(),
                style: SeriesStyle::Points,
                colour: Some(7),
            },
            Series {
                label: "start-up fit".into(),
                x: fit_t.clone(),
                y: start_fit,
                style: SeriesStyle::Dashed,
                colour: Some(4),
            },
            Series {
                label: "step fit".into(),
                x: fit_t.iter().map(|x| x + t_step).collect(),
                y: step_fit,
                style: SeriesStyle::Dashed,
                colour: Some(3),
            },
        ],
        legend: true,
        ..Default::default()
    };
    let svg = chart.to_svg().map_err(anyhow::Error::msg)?;
    figure::publish(
        ctx,
        "Figure 2.4a",
        "Responsiveness experiment: start-up and step response",
        &format!(
            "Trial {} (goal N = {}, {} + {}, f = {} Hz): servo angle and wing angle (filtered, 5th-order Butterworth at {} Hz), the peaks of |θ| and the fits θ0(1 − e#super[−λt]) with θ0 {} the sine-fit amplitude of the last {} periods of each portion but its final half period (kept out for the zero-phase filter's edge at the end of the record). After the step the exponential is fitted to the rise above the start-up amplitude (the text does not say how the non-zero initial amplitude is handled). Start-up: t̂#sub[95] = {:.2} strokes, N = {:.2}; step: t̂#sub[95] = {:.2} strokes, N = {:.2}.",
            m.trial,
            m.n_target,
            m.spring,
            m.inertia,
            m.f_hz,
            p.cutoff_hz,
            if p.fix_theta0 {
                "held at"
            } else {
                "fitted, started from"
            },
            p.fit_last_periods,
            r.start.t95_strokes,
            r.start.weis_fogh,
            r.step.t95_strokes,
            r.step.weis_fogh
        ),
        t.source.clone(),
        &svg,
        vec![Col::f64("t_s", ts), Col::f64("wing_deg", wd)],
    )
}

/// Linear fit of t̂95 against N with the thesis's line; records the fit.
#[allow(clippy::too_many_arguments)]
/// Fig 2.4b/c: t̂95 against N for one phase of the runs (`start` or `step`
/// columns of the transient table), with its linear fit and the thesis's.
fn t95_panel(
    ctx: &Ctx,
    number: &str,
    title: &str,
    phase: &str,
    thesis: (f64, f64),
    what: &str,
) -> Result<()> {
    let t = Transients::read(ctx)?;
    let ok = t.ok();
    let (n, t95) = (
        t.pick(&format!("{phase}_N"), &ok),
        t.pick(&format!("{phase}_t95"), &ok),
    );
    let fit = linear_fit(&n, &t95);
    let tested = if phase == "start" {
        vec![
            found(claims::increases_linearly(claims::START_LINEAR, &n, &t95)),
            claims::strokes_to_full_amplitude(&t.pick("n_target", &ok), &t95)
                .map_err(|e| e.to_string()),
        ]
    } else {
        vec![
            found(claims::increases_linearly(claims::STEP_LINEAR, &n, &t95)),
            found(claims::step_lowers_n(
                &t.pick("start_N", &ok),
                &t.pick("step_N", &ok),
            )),
        ]
    };
    let found_text = record_findings(ctx, tested)?;
    let (lo, hi) = n.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |a, &v| {
        (a.0.min(v), a.1.max(v))
    });
    let (lo, hi) = if lo.is_finite() {
        (lo.min(1.0), hi.max(10.0))
    } else {
        (1.0, 10.0)
    };
    let xs: Vec<f64> = (0..50).map(|i| lo + (hi - lo) * i as f64 / 49.0).collect();
    let mut series = vec![Series {
        label: "trials".into(),
        x: n.clone(),
        y: t95.clone(),
        style: SeriesStyle::Points,
        colour: Some(0),
    }];
    let fit_text = match &fit {
        Ok(f) => {
            ctx.metric("slope", f.slope.value)?;
            ctx.metric("slope_ci95", f.slope.ci95)?;
            ctx.metric("intercept", f.intercept.value)?;
            ctx.metric("r_squared", f.gof.r_squared)?;
            series.push(Series {
                label: format!("fit: {:.3} N {:+.3}", f.slope.value, f.intercept.value),
                x: xs.clone(),
                y: xs.iter().map(|&x| f.eval(x)).collect(),
                style: SeriesStyle::Line,
                colour: Some(1),
            });
            format!(
                "Linear fit: t̂#sub[95] = {:.3} N {:+.3} (slope 95 % CI [{:.3}, {:.3}], R² = {:.3}, {} trials)",
                f.slope.value,
                f.intercept.value,
                f.slope.ci95[0],
                f.slope.ci95[1],
                f.gof.r_squared,
                n.len()
            )
        }
        Err(e) => format!("No linear fit ({e}; {} trials)", n.len()),
    };
    ctx.metric("trials_used", n.len())?;
    series.push(Series {
        label: format!("thesis: {} N {:+}", thesis.0, thesis.1),
        x: xs.clone(),
        y: xs.iter().map(|&x| thesis.0 * x + thesis.1).collect(),
        style: SeriesStyle::Dashed,
        colour: Some(7),
    });
    let chart = LineChart {
        x_label: "Weis-Fogh number N".into(),
        y_label: "t̂95 (wing strokes)".into(),
        series,
        legend: true,
        ..Default::default()
    };
    let svg = chart.to_svg().map_err(anyhow::Error::msg)?;
    figure::publish(
        ctx,
        number,
        title,
        &format!(
            "Time to 95 % of the final amplitude, t̂#sub[95] = −ln(0.05) λ#super[−1] f#sub[r] in wing strokes (§2.3.3), {what}. {fit_text}; the thesis reports {} N {:+}. {} {found_text}",
            thesis.0,
            thesis.1,
            t.excluded_note()
        ),
        t.source.clone(),
        &svg,
        vec![Col::f64("N", n), Col::f64("t95_strokes", t95)],
    )
}

/// A figure stage drawn from the start-up and step analysis.
fn transients_figure(name: &str, run: fn(&Ctx, &Ch2Analysis) -> Result<()>) -> Stage {
    Stage::new(name, file!(), run)
        .section("ch2_analysis")
        .input("ch2_transients", "trials.parquet")
        .outputs(&[figure::OUTPUTS.as_slice(), &[evidence::FINDINGS]].concat())
}

pub fn fig2_4b() -> Stage {
    transients_figure("fig2_4b", run_fig2_4b)
}

fn run_fig2_4b(ctx: &Ctx, _: &Ch2Analysis) -> Result<()> {
    t95_panel(
        ctx,
        "Figure 2.4b",
        "Time to full amplitude at start-up against N",
        "start",
        (0.486, -0.243),
        "from rest, against N of the start-up amplitude",
    )
}

pub fn fig2_4c() -> Stage {
    transients_figure("fig2_4c", run_fig2_4c)
}

fn run_fig2_4c(ctx: &Ctx, _: &Ch2Analysis) -> Result<()> {
    t95_panel(
        ctx,
        "Figure 2.4c",
        "Time to full amplitude after the input step against effective N",
        "step",
        (0.503, -0.376),
        "after the +50 % input step, against the effective N of the post-step amplitude (lower than the goal because the amplitude grows)",
    )
}

pub fn fig2_6() -> Stage {
    transients_figure("fig2_6", run_fig2_6)
}

fn run_fig2_6(ctx: &Ctx, _: &Ch2Analysis) -> Result<()> {
    let t = Transients::read(ctx)?;
    let ok = t.ok();
    let (ns, ts, nq, tq) = (
        t.pick("start_N", &ok),
        t.pick("start_t95", &ok),
        t.pick("step_N", &ok),
        t.pick("step_t95", &ok),
    );
    let arrows: Vec<Arrow> = (0..ns.len())
        .map(|i| Arrow {
            from: (ns[i], ts[i]),
            to: (nq[i], tq[i]),
        })
        .collect();
    let mut all_n = ns.clone();
    all_n.extend(&nq);
    let mut all_t = ts.clone();
    all_t.extend(&tq);
    let mut lines = Vec::new();
    let fit_text = match linear_fit(&all_n, &all_t) {
        Ok(f) => {
            ctx.metric("slope", f.slope.value)?;
            ctx.metric("intercept", f.intercept.value)?;
            ctx.metric("r_squared", f.gof.r_squared)?;
            let (lo, hi) = all_n
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |a, &v| {
                    (a.0.min(v), a.1.max(v))
                });
            let xs = vec![lo, hi];
            lines.push(Series {
                label: format!("trend: {:.3} N {:+.3}", f.slope.value, f.intercept.value),
                x: xs.clone(),
                y: xs.iter().map(|&x| f.eval(x)).collect(),
                style: SeriesStyle::Line,
                colour: Some(7),
            });
            format!(
                "Trendline: least squares through all start-up and step points, t̂#sub[95] = {:.3} N {:+.3} (R² = {:.3})",
                f.slope.value, f.intercept.value, f.gof.r_squared
            )
        }
        Err(e) => format!("No trendline ({e})"),
    };
    // How well each arrow follows the trend: mean slope of the arrows.
    let arrow_slopes: Vec<f64> = arrows
        .iter()
        .map(|a| (a.to.1 - a.from.1) / (a.to.0 - a.from.0))
        .filter(|s| s.is_finite())
        .collect();
    if !arrow_slopes.is_empty() {
        ctx.metric(
            "mean_arrow_slope",
            arrow_slopes.iter().sum::<f64>() / arrow_slopes.len() as f64,
        )?;
    }
    // The findings test each arrow against the start-up trend (Fig 2.4b).
    let claim_arrows: Vec<claims::Arrow> = arrows
        .iter()
        .map(|a| claims::Arrow {
            from: a.from,
            to: a.to,
        })
        .collect();
    let tested = match linear_fit(&ns, &ts)
        .map_err(|e| e.to_string())
        .and_then(|f| {
            claims::arrow_findings(&claim_arrows, f.slope.value).map_err(|e| e.to_string())
        }) {
        Ok(v) => v.into_iter().map(|t| Ok(Some(t))).collect(),
        Err(e) => vec![Err(format!("{} arrows: {e}", claim_arrows.len()))],
    };
    let found_text = record_findings(ctx, tested)?;
    let chart = ErrorBarChart {
        x_label: "Weis-Fogh number N".into(),
        y_label: "t̂95 (wing strokes)".into(),
        points: vec![
            ErrorSeries {
                label: "start-up".into(),
                x: ns.clone(),
                y: ts.clone(),
                colour: Some(0),
                ..Default::default()
            },
            ErrorSeries {
                label: "after the step".into(),
                x: nq.clone(),
                y: tq.clone(),
                colour: Some(1),
                ..Default::default()
            },
        ],
        lines,
        arrows,
        arrow_label: Some("start-up → step".into()),
        legend: true,
        ..Default::default()
    };
    let svg = chart.to_svg().map_err(anyhow::Error::msg)?;
    figure::publish(
        ctx,
        "Figure 2.6",
        "Changes in N and t̂95 after the input step",
        &format!(
            "Each arrow joins a trial's start-up point (N, t̂#sub[95]) to its point after the +50 % input step: N falls as the amplitude grows and the transient gets shorter. {fit_text}; the thesis does not say which trendline it drew. {} {found_text}",
            t.excluded_note()
        ),
        t.source.clone(),
        &svg,
        vec![
            Col::f64("N_start", ns),
            Col::f64("t95_start", ts),
            Col::f64("N_step", nq),
            Col::f64("t95_step", tq),
        ],
    )
}

pub fn fig_b1() -> Stage {
    transients_figure("fig_b1", run_fig_b1)
}

fn run_fig_b1(ctx: &Ctx, _: &Ch2Analysis) -> Result<()> {
    let t = Transients::read(ctx)?;
    let ok = t.ok();
    let goals = t.pick("n_target", &ok);
    let gn = group_spread(&goals, &t.pick("start_N", &ok))?;
    let gt = group_spread(&goals, &t.pick("start_t95", &ok))?;
    let get = |g: &[springwing_metrics::comparison::Group],
               f: fn(&springwing_metrics::damping::Spread) -> f64| {
        g.iter().map(|x| f(&x.values)).collect::<Vec<f64>>()
    };
    let (nm, nsd, tm, tsd) = (
        get(&gn[..], |s| s.mean),
        get(&gn[..], |s| s.sd),
        get(&gt[..], |s| s.mean),
        get(&gt[..], |s| s.sd),
    );
    for (g, (m, s)) in gt.iter().zip(tm.iter().zip(&tsd)) {
        ctx.metric(&format!("t95_mean_goal{}", g.key), m)?;
        ctx.metric(&format!("t95_sd_goal{}", g.key), s)?;
    }
    let found_text = record_findings(
        ctx,
        vec![
            claims::small_spread(&goals, &t.pick("start_N", &ok), &t.pick("start_t95", &ok))
                .map_err(|e| e.to_string()),
        ],
    )?;
    let xs = vec![1.0, 10.0];
    let chart = ErrorBarChart {
        x_label: "Weis-Fogh number N".into(),
        y_label: "t̂95 (wing strokes)".into(),
        points: vec![ErrorSeries {
            label: "mean ± SD per goal N".into(),
            x: nm.clone(),
            y: tm.clone(),
            x_err: Some(nsd.clone()),
            y_err: Some(tsd.clone()),
            colour: Some(0),
        }],
        lines: vec![Series {
            label: "thesis: 0.486 N − 0.243".into(),
            x: xs.clone(),
            y: xs.iter().map(|x| 0.486 * x - 0.243).collect(),
            style: SeriesStyle::Dashed,
            colour: Some(7),
        }],
        legend: true,
        ..Default::default()
    };
    let svg = chart.to_svg().map_err(anyhow::Error::msg)?;
    figure::publish(
        ctx,
        "Figure B.1",
        "Rise time with error bars",
        &format!(
            "Mean start-up t̂#sub[95] against mean N for each goal N, with the sample standard deviation over the repeats as vertical and horizontal error bars (the horizontal spread is the SD of Table 2.3; the text mentions spread in both directions). {} {found_text}",
            t.excluded_note()
        ),
        t.source.clone(),
        &svg,
        vec![
            Col::f64("goal_N", gn.iter().map(|g| g.key).collect()),
            Col::f64("N_mean", nm),
            Col::f64("N_sd", nsd),
            Col::f64("t95_mean", tm),
            Col::f64("t95_sd", tsd),
        ],
    )
}

// ---------------------------------------------------------------------------
// Experiment 2: constant cross-flow (§2.3.4)

pub fn ch2_crossflow() -> Stage {
    Stage::new("ch2_crossflow", file!(), run_crossflow)
        .section("ch2_analysis")
        .input("ingest_ch2_crossflow", "samples/")
        .input("ingest_ch2_crossflow", "trials.parquet")
        .outputs(&[
            "trials.parquet",
            "pairs.parquet",
            "cycles.parquet",
            evidence::ESTIMATES,
        ])
}

/// The pump-off and pump-on trials of one configuration and repeat.
type PumpPair<'a> = (Option<&'a FlowTrial>, Option<&'a FlowTrial>);

struct FlowTrial {
    m: Meta,
    pump: String,
    fit: Result<SineFit, String>,
    /// Last periods for the phase plot: θ (rad) and θ' (rad/s).
    theta: Vec<f64>,
    omega: Vec<f64>,
}

fn flow_trial(path: &std::path::Path, rel: &str, p: &Ch2Analysis) -> Result<FlowTrial> {
    let trial = read_table_expect(path, &[MOTOR, WING])?;
    let m = meta(rel, &trial)?;
    let pump = trial.param("pump")?.to_string();
    let periods = trial.param_f64("periods")?;
    let wing = trial.channel(WING)?;
    let (mut theta, mut omega) = (Vec::new(), Vec::new());
    let fit = (|| -> Result<SineFit, String> {
        let k = kinematics(&wing.time_s(), &wing.values, &p.kinematics(m.rate_hz))
            .map_err(|e| e.to_string())?;
        let per = k.fs / m.f_hz;
        let end = ((periods - 0.5) * per).round() as usize;
        let begin = ((periods - 0.5 - p.crossflow_fit_periods) * per).round();
        if begin < 0.0 || end > k.position.len() {
            return Err(format!(
                "record of {} samples too short for {} fitted periods",
                k.position.len(),
                p.crossflow_fit_periods
            ));
        }
        let begin = begin as usize;
        let opts = SineFitOptions {
            fit_offset: p.crossflow_fit_offset,
            ..p.sine()
        };
        let f = sine_fit_uniform(&k.position[begin..end], k.fs, begin as f64 / k.fs, &opts)
            .map_err(|e| e.to_string())?;
        let plot_begin = end.saturating_sub((p.phase_plot_periods * per).round() as usize);
        let every = ((end - plot_begin) / 400).max(1);
        theta = (plot_begin..end)
            .step_by(every)
            .map(|i| k.position[i])
            .collect();
        omega = (plot_begin..end)
            .step_by(every)
            .map(|i| k.velocity[i])
            .collect();
        Ok(f)
    })();
    Ok(FlowTrial {
        m,
        pump,
        fit,
        theta,
        omega,
    })
}

fn run_crossflow(ctx: &Ctx, p: &Ch2Analysis) -> Result<()> {
    let (tables, files) = super::ingest::experiment_files(ctx, "ch2_crossflow")?;
    let bar = ctx.progress(files.len() as u64, "ch2 cross-flow trials analysed");
    let trials: Vec<Result<FlowTrial>> = files
        .par_iter()
        .map(|rel| {
            let r = flow_trial(&tables.join(rel), rel, p).with_context(|| format!("reading {rel}"));
            bar.inc(1);
            r
        })
        .collect();
    bar.finish_and_clear();
    let mut trials: Vec<FlowTrial> = trials.into_iter().collect::<Result<_>>()?;
    trials.sort_by(|a, b| {
        a.m.n_target
            .total_cmp(&b.m.n_target)
            .then(a.m.repeat.total_cmp(&b.m.repeat))
            .then(a.pump.cmp(&b.pump))
    });
    ctx.metric("trials", trials.len())?;
    ctx.metric("excluded", trials.iter().filter(|t| t.fit.is_err()).count())?;
    let metas: Vec<&Meta> = trials.iter().map(|t| &t.m).collect();
    let mut cols = meta_cols(&metas);
    cols.push(Col::str(
        "pump",
        trials.iter().map(|t| t.pump.clone()).collect(),
    ));
    cols.push(Col::str(
        "status",
        trials
            .iter()
            .map(|t| {
                t.fit
                    .as_ref()
                    .map_or_else(|e| format!("excluded: {e}"), |_| "ok".into())
            })
            .collect(),
    ));
    let get = |f: fn(&SineFit) -> f64| {
        trials
            .iter()
            .map(|t| t.fit.as_ref().map_or(f64::NAN, f))
            .collect::<Vec<f64>>()
    };
    cols.push(Col::f64("amplitude_rad", get(|f| f.amplitude)));
    cols.push(Col::f64("offset_rad", get(|f| f.offset)));
    cols.push(Col::f64("nrmse", get(|f| f.nrmse)));
    cols.push(Col::f64("r_squared", get(|f| f.r_squared)));
    table::write(&ctx.output("trials.parquet")?, cols)?;
    // Estimates of what the twin knows, named as its truth.
    let nrmse_name = if p.crossflow_fit_offset {
        "sine_fit_nrmse_free_offset"
    } else {
        "sine_fit_nrmse"
    };
    let mut est = Vec::new();
    for t in &trials {
        let Ok(f) = &t.fit else { continue };
        est.push(Estimate::new(
            "ch2_crossflow",
            "amplitude_rad",
            &t.m.trial,
            f.amplitude,
        ));
        est.push(Estimate::new(
            "ch2_crossflow",
            nrmse_name,
            &t.m.trial,
            f.nrmse,
        ));
    }
    // Pair pump off with pump on per (goal N, repeat).
    let mut pairs: BTreeMap<(i64, i64), PumpPair> = BTreeMap::new();
    for t in &trials {
        let e = pairs
            .entry(((t.m.n_target * 1000.0).round() as i64, t.m.repeat as i64))
            .or_default();
        if t.pump == "off" {
            e.0 = Some(t)
        } else {
            e.1 = Some(t)
        }
    }
    let (mut goal, mut n_off, mut nr_off, mut nr_on, mut rel, mut status) = (
        Vec::new(),
        Vec::new(),
        Vec::new(),
        Vec::new(),
        Vec::new(),
        Vec::new(),
    );
    for ((_, _), (off, on)) in pairs {
        let Some(any) = off.or(on) else { continue };
        goal.push(any.m.n_target);
        match (off.map(|t| &t.fit), on.map(|t| &t.fit)) {
            (Some(Ok(a)), Some(Ok(b))) => {
                let c = crossflow(a, b);
                if let Some(on) = on {
                    est.push(Estimate::new(
                        "ch2_crossflow",
                        "relative_amplitude",
                        on.m.trial.replace("_on_", "_"),
                        c.relative_amplitude,
                    ));
                }
                n_off.push(any.m.i_t / (p.drag_coefficient * a.amplitude));
                nr_off.push(c.nrmse_no_flow);
                nr_on.push(c.nrmse_flow);
                rel.push(c.relative_amplitude);
                status.push("ok".to_string());
            }
            (x, y) => {
                for v in [&mut n_off, &mut nr_off, &mut nr_on, &mut rel] {
                    v.push(f64::NAN);
                }
                let why = |s: Option<&Result<SineFit, String>>, name: &str| match s {
                    None => Some(format!("no {name} trial")),
                    Some(Err(e)) => Some(format!("{name} trial excluded: {e}")),
                    Some(Ok(_)) => None,
                };
                status.push(format!(
                    "excluded: {}",
                    [why(x, "pump-off"), why(y, "pump-on")]
                        .into_iter()
                        .flatten()
                        .collect::<Vec<_>>()
                        .join("; ")
                ));
            }
        }
    }
    table::write(
        &ctx.output("pairs.parquet")?,
        vec![
            Col::f64("n_target", goal),
            Col::str("status", status),
            Col::f64("N_no_flow", n_off),
            Col::f64("nrmse_no_flow", nr_off),
            Col::f64("nrmse_flow", nr_on),
            Col::f64("relative_amplitude", rel),
        ],
    )?;
    let (mut cg, mut cp, mut ct, mut cw) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for t in &trials {
        cg.extend(std::iter::repeat_n(t.m.n_target, t.theta.len()));
        cp.extend(std::iter::repeat_n(t.pump.clone(), t.theta.len()));
        ct.extend(t.theta.iter().map(|v| v.to_degrees()));
        cw.extend(t.omega.iter().map(|v| v.to_degrees()));
    }
    table::write(
        &ctx.output("cycles.parquet")?,
        vec![
            Col::f64("n_target", cg),
            Col::str("pump", cp),
            Col::f64("theta_deg", ct),
            Col::f64("omega_deg_s", cw),
        ],
    )?;
    evidence::write_estimates(ctx, &est)
}

/// Cross-flow pairs read back.
struct Pairs {
    source: Source,
    status: Vec<String>,
    goal: Vec<f64>,
    n: Vec<f64>,
    off: Vec<f64>,
    on: Vec<f64>,
    rel: Vec<f64>,
}

impl Pairs {
    fn read(ctx: &Ctx) -> Result<Self> {
        let tp = ctx.input("ch2_crossflow", "trials.parquet")?;
        let tdf = table::read(tp)?;
        let path = ctx.input("ch2_crossflow", "pairs.parquet")?;
        let df = table::read(path)?;
        let all = Pairs {
            source: data_source(
                &table::strs(&tdf, "source", tp)?,
                &table::strs(&tdf, "twin_seed", tp)?,
            ),
            status: table::strs(&df, "status", path)?,
            goal: table::f64s(&df, "n_target", path)?,
            n: table::f64s(&df, "N_no_flow", path)?,
            off: table::f64s(&df, "nrmse_no_flow", path)?,
            on: table::f64s(&df, "nrmse_flow", path)?,
            rel: table::f64s(&df, "relative_amplitude", path)?,
        };
        Ok(all)
    }
    fn ok(&self) -> Vec<usize> {
        (0..self.status.len())
            .filter(|&i| self.status[i] == "ok")
            .collect()
    }
    fn excluded_note(&self) -> String {
        let ex: Vec<String> = (0..self.status.len())
            .filter(|&i| self.status[i] != "ok")
            .map(|i| format!("goal N = {} ({})", self.goal[i], self.status[i]))
            .collect();
        if ex.is_empty() {
            "No configuration was excluded.".into()
        } else {
            format!("Excluded: {}.", ex.join("; "))
        }
    }
}

fn pick(v: &[f64], idx: &[usize]) -> Vec<f64> {
    idx.iter().map(|&i| v[i]).collect()
}

pub fn fig2_5b() -> Stage {
    Stage::new("fig2_5b", file!(), run_fig2_5b)
        .section("ch2_analysis")
        .input("ch2_crossflow", "trials.parquet")
        .input("ch2_crossflow", "pairs.parquet")
        .input("ch2_crossflow", "cycles.parquet")
        .outputs(&[figure::OUTPUTS.as_slice(), &[evidence::FINDINGS]].concat())
}

fn run_fig2_5b(ctx: &Ctx, p: &Ch2Analysis) -> Result<()> {
    let tp = ctx.input("ch2_crossflow", "trials.parquet")?;
    let tdf = table::read(tp)?;
    let source = data_source(
        &table::strs(&tdf, "source", tp)?,
        &table::strs(&tdf, "twin_seed", tp)?,
    );
    let path = ctx.input("ch2_crossflow", "cycles.parquet")?;
    let df = table::read(path)?;
    let (g, pump, th, om) = (
        table::f64s(&df, "n_target", path)?,
        table::strs(&df, "pump", path)?,
        table::f64s(&df, "theta_deg", path)?,
        table::f64s(&df, "omega_deg_s", path)?,
    );
    let mut goals: Vec<f64> = g.clone();
    goals.sort_by(|a, b| a.total_cmp(b));
    goals.dedup();
    let wanted: Vec<f64> = goals
        .iter()
        .copied()
        .filter(|x| p.phase_plot_n.is_empty() || p.phase_plot_n.contains(x))
        .collect();
    let drawn = if wanted.is_empty() { goals } else { wanted };
    let found_text = record_findings(ctx, crossflow_claims(&Pairs::read(ctx)?, "Figure 2.5b"))?;
    let mut series = Vec::new();
    for (c, &n) in drawn.iter().enumerate() {
        for (state, style) in [("off", SeriesStyle::Line), ("on", SeriesStyle::Dashed)] {
            let idx: Vec<usize> = (0..g.len())
                .filter(|&i| g[i] == n && pump[i] == state)
                .collect();
            if idx.is_empty() {
                continue;
            }
            series.push(Series {
                label: format!("N = {n}, pump {state}"),
                x: pick(&th, &idx),
                y: pick(&om, &idx),
                style,
                colour: Some(c),
            });
        }
    }
    let chart = LineChart {
        x_label: "wing angle θ (deg)".into(),
        y_label: "wing velocity θ' (deg/s)".into(),
        series,
        legend: true,
        ..Default::default()
    };
    let svg = chart.to_svg().map_err(anyhow::Error::msg)?;
    figure::publish(
        ctx,
        "Figure 2.5b",
        "Limit cycles with and without cross-flow",
        &format!(
            "Phase plots of the last {} periods of steady flapping (filtered wing angle and its derivative), pump off (solid) and on (dashed), for goal N = {:?}. Panel (a) of the thesis is a schematic of the jet and is not redrawn. {found_text}",
            p.phase_plot_periods, drawn
        ),
        source,
        &svg,
        vec![
            Col::f64("n_target", g),
            Col::str("pump", pump),
            Col::f64("theta_deg", th),
            Col::f64("omega_deg_s", om),
        ],
    )
}

/// A figure stage drawn from the flow-on/flow-off pairs of the cross-flow analysis.
fn crossflow_figure(name: &str, run: fn(&Ctx, &Ch2Analysis) -> Result<()>) -> Stage {
    Stage::new(name, file!(), run)
        .section("ch2_analysis")
        .input("ch2_crossflow", "trials.parquet")
        .input("ch2_crossflow", "pairs.parquet")
        .outputs(&[figure::OUTPUTS.as_slice(), &[evidence::FINDINGS]].concat())
}

/// The Fig 2.5 findings of the thesis that belong to `figure`, tested on the
/// configurations' pairs.
fn crossflow_claims(d: &Pairs, figure: &str) -> Vec<Result<Option<Tested>, String>> {
    let ok = d.ok();
    match claims::crossflow_findings(
        &pick(&d.n, &ok),
        &pick(&d.off, &ok),
        &pick(&d.on, &ok),
        &pick(&d.rel, &ok),
    ) {
        Ok(all) => all
            .into_iter()
            .filter(|t| t.claim.figure == figure)
            .map(|t| Ok(Some(t)))
            .collect(),
        Err(e) => vec![Err(format!("{} configurations: {e}", ok.len()))],
    }
}

pub fn fig2_5c() -> Stage {
    crossflow_figure("fig2_5c", run_fig2_5c)
}

fn run_fig2_5c(ctx: &Ctx, p: &Ch2Analysis) -> Result<()> {
    let d = Pairs::read(ctx)?;
    let ok = d.ok();
    let (n, off, on) = (pick(&d.n, &ok), pick(&d.off, &ok), pick(&d.on, &ok));
    // C is our own no-flow baseline, as the thesis fixes C at its no-flow error.
    let c = if off.is_empty() {
        f64::NAN
    } else {
        off.iter().sum::<f64>() / off.len() as f64
    };
    ctx.metric("baseline_nrmse", c)?;
    if let Some(m) = on
        .iter()
        .copied()
        .filter(|v| v.is_finite())
        .reduce(f64::max)
    {
        ctx.metric("max_nrmse_flow", m)?;
    }
    let (lo, hi) = n.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |a, &v| {
        (a.0.min(v), a.1.max(v))
    });
    let (lo, hi) = if lo.is_finite() {
        (lo.min(1.0), hi.max(10.0))
    } else {
        (1.0, 10.0)
    };
    let xs: Vec<f64> = (0..100).map(|i| lo + (hi - lo) * i as f64 / 99.0).collect();
    let mut series = vec![
        Series {
            label: "no flow".into(),
            x: n.clone(),
            y: off.clone(),
            style: SeriesStyle::Points,
            colour: Some(0),
        },
        Series {
            label: "flow".into(),
            x: n.clone(),
            y: on.clone(),
            style: SeriesStyle::Points,
            colour: Some(1),
        },
    ];
    let found_text = record_findings(ctx, crossflow_claims(&d, "Figure 2.5c"))?;
    let mut notes = Vec::new();
    match power_law_inverse(&n, &on, Some(c)) {
        Ok(f) => {
            ctx.metric("inverse_A", f.a.value)?;
            ctx.metric("inverse_r_squared", f.gof.r_squared)?;
            series.push(Series {
                label: format!("{:.3} N⁻¹ + C", f.a.value),
                x: xs.clone(),
                y: xs.iter().map(|&x| f.eval(x)).collect(),
                style: SeriesStyle::Line,
                colour: Some(2),
            });
            notes.push(format!(
                "A N#super[−1] + C: A = {:.3}, R² = {:.2} (thesis 0.053, 0.80)",
                f.a.value, f.gof.r_squared
            ));
        }
        Err(e) => notes.push(format!("no A N#super[−1] + C fit ({e})")),
    }
    match power_law(&n, &on, Some(c)) {
        Ok(f) => {
            ctx.metric("power_A", f.a.value)?;
            ctx.metric("power_B", f.b.value)?;
            ctx.metric("power_r_squared", f.gof.r_squared)?;
            series.push(Series {
                label: format!(
                    "{:.3} N{} + C",
                    f.a.value,
                    springwing_figures::style::superscript(&format!("−{:.2}", f.b.value))
                ),
                x: xs.clone(),
                y: xs.iter().map(|&x| f.eval(x)).collect(),
                style: SeriesStyle::Line,
                colour: Some(3),
            });
            notes.push(format!(
                "A N#super[−B] + C: A = {:.3}, B = {:.2}, R² = {:.2} (thesis 0.073, 1.745, 0.97)",
                f.a.value, f.b.value, f.gof.r_squared
            ));
        }
        Err(e) => notes.push(format!("no A N#super[−B] + C fit ({e})")),
    }
    series.push(Series {
        label: format!(
            "thesis: 0.073 N{} + 0.0076",
            springwing_figures::style::superscript("−1.745")
        ),
        x: xs.clone(),
        y: xs
            .iter()
            .map(|&x| 0.073 * x.powf(-1.745) + 0.0076)
            .collect(),
        style: SeriesStyle::Dashed,
        colour: Some(7),
    });
    let chart = LineChart {
        x_label: "Weis-Fogh number N".into(),
        y_label: "sine-fit RMSE / amplitude".into(),
        series,
        legend: true,
        ..Default::default()
    };
    let svg = chart.to_svg().map_err(anyhow::Error::msg)?;
    figure::publish(
        ctx,
        "Figure 2.5c",
        "Normalised sine-fit error with and without cross-flow",
        &format!(
            "RMSE of a sine fit to the last {} steady periods of the wing angle, divided by the fitted amplitude (§2.3.4), against N of the pump-off amplitude, pump off and on. The offset C of both fits is held at our mean no-flow error, C = {:.4} (the thesis holds it at its no-flow error, 0.0076). Fits to the flow points: {}. The sine fit has {} offset. {} {found_text}",
            p.crossflow_fit_periods,
            c,
            notes.join("; "),
            if p.crossflow_fit_offset {
                "a free"
            } else {
                "no"
            },
            d.excluded_note()
        ),
        d.source.clone(),
        &svg,
        vec![
            Col::f64("N", n),
            Col::f64("nrmse_no_flow", off),
            Col::f64("nrmse_flow", on),
        ],
    )
}

pub fn fig2_5d() -> Stage {
    crossflow_figure("fig2_5d", run_fig2_5d)
}

fn run_fig2_5d(ctx: &Ctx, _: &Ch2Analysis) -> Result<()> {
    let d = Pairs::read(ctx)?;
    let ok = d.ok();
    let (n, rel) = (pick(&d.n, &ok), pick(&d.rel, &ok));
    let mean = if rel.is_empty() {
        f64::NAN
    } else {
        rel.iter().sum::<f64>() / rel.len() as f64
    };
    ctx.metric("mean_relative_amplitude", mean)?;
    ctx.metric("mean_amplitude_reduction_percent", 100.0 * (1.0 - mean))?;
    let found_text = record_findings(ctx, crossflow_claims(&d, "Figure 2.5d"))?;
    let (lo, hi) = n.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |a, &v| {
        (a.0.min(v), a.1.max(v))
    });
    let xs = if lo.is_finite() {
        vec![lo, hi]
    } else {
        vec![1.0, 10.0]
    };
    let chart = LineChart {
        x_label: "Weis-Fogh number N".into(),
        y_label: "amplitude with flow / without".into(),
        series: vec![
            Series {
                label: "configurations".into(),
                x: n.clone(),
                y: rel.clone(),
                style: SeriesStyle::Points,
                colour: Some(0),
            },
            Series {
                label: format!("mean {:.3}", mean),
                x: xs.clone(),
                y: vec![mean; 2],
                style: SeriesStyle::Line,
                colour: Some(1),
            },
            Series {
                label: "thesis mean 0.84".into(),
                x: xs.clone(),
                y: vec![0.84; 2],
                style: SeriesStyle::Dashed,
                colour: Some(7),
            },
        ],
        legend: true,
        ..Default::default()
    };
    let svg = chart.to_svg().map_err(anyhow::Error::msg)?;
    figure::publish(
        ctx,
        "Figure 2.5d",
        "Relative flapping amplitude under cross-flow",
        &format!(
            "Sine-fit amplitude with the pump on divided by the amplitude with it off, per configuration, against N of the pump-off amplitude. Mean {:.3} (a {:.1} % reduction; the thesis reports about 16.4 %, a mean at 84 %). {} {found_text}",
            mean,
            100.0 * (1.0 - mean),
            d.excluded_note()
        ),
        d.source.clone(),
        &svg,
        vec![Col::f64("N", n), Col::f64("relative_amplitude", rel)],
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pad_end_fills_only_small_shortfalls() {
        let mut v = vec![1.0, 2.0, 3.0];
        assert_eq!(pad_end(&mut v, 5, 2), 2);
        assert_eq!(v, vec![1.0, 2.0, 3.0, 3.0, 3.0]);
        let mut w = vec![1.0];
        assert_eq!(pad_end(&mut w, 5, 2), 0);
        assert_eq!(w.len(), 1);
        assert_eq!(pad_end(&mut w, 1, 2), 0);
        assert_eq!(pad_end(&mut Vec::new(), 1, 2), 0);
    }

    #[test]
    fn table_2_3_goals_are_the_table_2_2_targets() {
        let goals: Vec<f64> = TABLE_2_3.iter().map(|r| r.0).collect();
        let targets: Vec<f64> = table_2_2().iter().map(|r| r.n).collect();
        assert_eq!(goals, targets);
        // the one goal the text reports missed: N = 7 measured 6.9
        assert_eq!(TABLE_2_3[6], (7.0, 6.9, 0.02));
    }

    /// The cross-flow calibration fits the jet to the error as this analysis
    /// measures it: with a free offset, the mean removed; without, counted.
    #[test]
    fn crossflow_calibration_measures_the_error_as_the_analysis_does() {
        let f = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../data/protocols/ch2_crossflow.toml");
        let proto = springwing_lab::load_protocol(&f, springwing_lab::Profile::Full).unwrap();
        let spec = proto.calibration.as_ref().expect("a [calibration] table");
        let error_targets: Vec<&str> = spec
            .targets
            .iter()
            .map(|t| t.quantity.as_str())
            .filter(|q| q.starts_with("sine_fit_nrmse"))
            .collect();
        assert!(!error_targets.is_empty());
        let free = Ch2Analysis::default().crossflow_fit_offset;
        for q in error_targets {
            assert_eq!(q.starts_with("sine_fit_nrmse_free_offset"), free, "{q}");
        }
    }

    #[test]
    fn table_2_2_defaults_are_the_metrics_defaults() {
        let p = Table22Params::default();
        let c = SelectionConstraints::default();
        assert_eq!(p.tip_speed, c.tip_speed);
        assert_eq!(p.kinematic_viscosity, c.kinematic_viscosity);
        assert_eq!(Some(p.min_amplitude_deg), c.min_amplitude_deg);
        // and the default policy reproduces 7 of the 10 printed rows (metrics report)
        let ns: Vec<f64> = table_2_2().iter().map(|r| r.n).collect();
        let sel = select_configurations(
            &ns,
            &table_2_1_inertias(),
            &table_2_1_springs(),
            &c,
            p.policy,
        );
        let hits = check_table_2_2(&sel, &c)
            .iter()
            .filter(|k| k.policy_matches)
            .count();
        assert_eq!(hits, 7);
    }
}
