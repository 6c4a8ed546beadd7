//! The robobee wing (Ch3 §3.4, Ch4 §4.6.3, Figs 4.3h–i, D.6) from the
//! cycles `ch3_4_trials` found in its logs: estimates of each run's steady
//! amplitude and frequency (what the twin knows), the real-time transitions
//! summarised by `springwing_metrics::transition`, and the figures with the
//! thesis's findings tested.

use anyhow::{Result, anyhow};
use springwing_figures::{LineChart, Series, SeriesStyle, panels};
use springwing_metrics::oscillation::{Cycle, mean_sd};
use springwing_metrics::transition::{self as tr, KrPhases, TransitionSummary};
use springwing_signal::moving_average::moving_average;

use super::evidence::{self, ESTIMATES, Estimate, FINDINGS, Finding};
use super::figure::{self, Source, data_source};
use crate::stage::{Ctx, NoParams, Stage};
use crate::table::{self, Col};

const TRANSITIONS: &str = "robobee_transitions";
const DSA: &str = "robobee_dsa";
/// Smallest peak-to-peak amplitude that counts as oscillation (deg), as
/// `ch3_4_analysis.min_pp_deg`.
const MIN_PP_DEG: f64 = 2.0;

fn with_trials(s: Stage) -> Stage {
    s.input("ch3_4_trials", "trials.parquet")
        .input("ch3_4_trials", "cycles.parquet")
        .input("ch3_4_trials", "traces.parquet")
}

/// One robobee run read back.
struct Run {
    id: String,
    experiment: String,
    status: String,
    f_s: f64,
    duration: f64,
    cycles: Vec<Cycle>,
    /// (t, K_r) of the decimated trace.
    kr: Vec<(f64, f64)>,
}

struct Runs {
    source: Source,
    runs: Vec<Run>,
}

fn read(ctx: &Ctx) -> Result<Runs> {
    let path = ctx.input("ch3_4_trials", "trials.parquet")?;
    let df = table::read(path)?;
    let s = |c| table::strs(&df, c, path);
    let (id, exp, status) = (s("trial_id")?, s("experiment")?, s("status")?);
    let (f_s, dur) = (
        table::f64s(&df, "f_s_hz", path)?,
        table::f64s(&df, "duration_s", path)?,
    );
    let bee: Vec<usize> = (0..id.len())
        .filter(|&i| exp[i] == TRANSITIONS || exp[i] == DSA)
        .collect();
    let origin = s("source")?;
    let seeds = s("twin_seed")?;
    let pick = |v: &[String]| bee.iter().map(|&i| v[i].clone()).collect::<Vec<_>>();
    let source = data_source(&pick(&origin), &pick(&seeds));
    use super::ch3_4_experiment::{CYCLES, TRACES};
    let cyc = table::read_series(ctx.input("ch3_4_trials", "cycles.parquet")?, CYCLES)?;
    let trc = table::read_series(ctx.input("ch3_4_trials", "traces.parquet")?, TRACES)?;
    let runs = bee
        .iter()
        .map(|&i| Run {
            id: id[i].clone(),
            experiment: exp[i].clone(),
            status: status[i].clone(),
            f_s: f_s[i],
            duration: dur[i],
            cycles: cyc
                .get(&id[i])
                .map(|v| {
                    v.iter()
                        .map(|c| Cycle {
                            t: c[0],
                            pp: c[1],
                            period: 1.0 / c[2],
                        })
                        .collect()
                })
                .unwrap_or_default(),
            kr: trc
                .get(&id[i])
                .map(|v| v.iter().map(|c| (c[0], c[2])).collect())
                .unwrap_or_default(),
        })
        .collect();
    Ok(Runs { source, runs })
}

impl Run {
    fn phases(&self) -> Result<KrPhases> {
        let (t, k): (Vec<f64>, Vec<f64>) = self.kr.iter().copied().unzip();
        tr::kr_phases(&t, &k).map_err(|e| anyhow!("{}: {e}", self.id))
    }
    fn summary(&self) -> Result<TransitionSummary> {
        tr::summarise(&self.cycles, &self.phases()?, MIN_PP_DEG)
            .map_err(|e| anyhow!("{}: {e}", self.id))
    }
    /// Where the steady oscillation is measured: the last quarter of a dSA
    /// run; the second half of the fully asynchronous phase of a transition.
    fn steady_window(&self) -> Result<(f64, f64)> {
        if self.experiment == TRANSITIONS {
            let ph = self.phases()?;
            Ok((0.5 * (ph.async_start + ph.end), ph.end))
        } else {
            Ok((0.75 * self.duration, self.duration))
        }
    }
}

// ------------------------------------------------------------ estimates

pub fn robobee_analysis() -> Stage {
    with_trials(Stage::new("robobee_analysis", file!(), run_analysis))
        .outputs(&["transitions.parquet", ESTIMATES])
}

fn run_analysis(ctx: &Ctx, _: &NoParams) -> Result<()> {
    let r = read(ctx)?;
    let mut est = Vec::new();
    for run in r.runs.iter().filter(|r| r.status == "ok") {
        let Ok((a, b)) = run.steady_window() else {
            continue;
        };
        let sel: Vec<&Cycle> = run
            .cycles
            .iter()
            .filter(|c| c.t >= a && c.t < b && c.pp >= MIN_PP_DEG)
            .collect();
        if sel.len() < 3 {
            continue;
        }
        let (pp, pp_sd) = mean_sd(&sel.iter().map(|c| c.pp).collect::<Vec<_>>());
        let (f, f_sd) = mean_sd(&sel.iter().map(|c| c.frequency()).collect::<Vec<_>>());
        let n = (sel.len() as f64).sqrt();
        let e = |q: &str, v: f64, sd: f64| {
            Estimate::new(&run.experiment, q, run.id.clone(), v)
                .interval(v - 1.96 * sd / n, v + 1.96 * sd / n)
        };
        est.push(e("pp_deg", pp, pp_sd));
        est.push(e("frequency_hz", f, f_sd));
    }
    let rows: Vec<(&Run, Result<TransitionSummary>)> = r
        .runs
        .iter()
        .filter(|r| r.experiment == TRANSITIONS)
        .map(|r| (r, r.summary()))
        .collect();
    let f = |g: &dyn Fn(&TransitionSummary) -> f64| {
        rows.iter()
            .map(|(_, s)| s.as_ref().map_or(f64::NAN, g))
            .collect::<Vec<_>>()
    };
    table::write(
        &ctx.output("transitions.parquet")?,
        vec![
            Col::str("trial_id", rows.iter().map(|(r, _)| r.id.clone()).collect()),
            Col::f64("f_s_hz", rows.iter().map(|(r, _)| r.f_s).collect()),
            Col::f64("sync_pp_deg", f(&|s| s.sync_pp)),
            Col::f64("sync_f_hz", f(&|s| s.sync_f)),
            Col::f64("async_pp_deg", f(&|s| s.async_pp)),
            Col::f64("async_f_hz", f(&|s| s.async_f)),
            Col::f64("ramp_pp_min_ratio", f(&|s| s.ramp_pp_min_ratio)),
            Col::f64("ramp_pp_max_ratio", f(&|s| s.ramp_pp_max_ratio)),
            Col::f64("ramp_pp_fluctuation", f(&|s| s.ramp_pp_fluctuation)),
            Col::f64("ramp_f_fluctuation", f(&|s| s.ramp_f_fluctuation)),
        ],
    )?;
    evidence::write_estimates(ctx, &est)
}

// ------------------------------------------------------------ figures

fn chart(x: &str, y: &str, series: Vec<Series>) -> LineChart {
    LineChart {
        x_label: x.into(),
        y_label: y.into(),
        series,
        legend: true,
        ..Default::default()
    }
}

/// One run's whole course and its asynchronous onset: each cycle's
/// peak-to-peak amplitude and frequency (9-cycle mean), f_s and the phases.
fn panels_of(run: &Run) -> Result<[(String, LineChart); 2]> {
    let ct: Vec<f64> = run.cycles.iter().map(|c| c.t).collect();
    let cpp: Vec<f64> = run.cycles.iter().map(|c| c.pp).collect();
    let cf: Vec<f64> = run.cycles.iter().map(|c| c.frequency()).collect();
    let fsm = if cf.len() >= 9 {
        moving_average(&cf, 9)?
    } else {
        cf.clone()
    };
    let end = run.duration;
    let mut s = vec![
        Series {
            label: "peak-to-peak amplitude (deg)".into(),
            x: ct.clone(),
            y: cpp,
            style: SeriesStyle::Points,
            colour: Some(0),
        },
        Series {
            label: "frequency (Hz, 9-cycle mean)".into(),
            x: ct,
            y: fsm,
            style: SeriesStyle::Line,
            colour: Some(1),
        },
        Series {
            label: format!("f_s = {} Hz", run.f_s),
            x: vec![0.0, end],
            y: vec![run.f_s, run.f_s],
            style: SeriesStyle::Dashed,
            colour: Some(7),
        },
    ];
    if !run.kr.is_empty() {
        s.push(Series {
            label: "K_r × 100".into(),
            x: run.kr.iter().map(|k| k.0).collect(),
            y: run.kr.iter().map(|k| k.1 * 100.0).collect(),
            style: SeriesStyle::Dashed,
            colour: Some(3),
        });
    }
    let y = "amplitude (deg) / frequency (Hz)";
    let full = chart("time (s)", y, s.clone());
    let mut z = chart("time (s)", y, s);
    if let Ok(ph) = run.phases() {
        let w = 0.25 * (ph.end - ph.ramp_start);
        z.x_range = Some(((ph.async_start - w).max(0.0), (ph.async_start + w).min(end)));
    }
    Ok([
        (format!("f_s = {} Hz: full course", run.f_s), full),
        (format!("f_s = {} Hz: onset of asynchrony", run.f_s), z),
    ])
}

/// The transitions sorted by f_s, with their summaries (or why none).
fn transitions(r: &Runs) -> Result<Vec<(&Run, Result<TransitionSummary>)>> {
    let mut v: Vec<&Run> = r
        .runs
        .iter()
        .filter(|r| r.experiment == TRANSITIONS)
        .collect();
    if v.is_empty() {
        return Err(anyhow!("no robobee_transitions trials"));
    }
    v.sort_by(|a, b| a.f_s.total_cmp(&b.f_s));
    Ok(v.into_iter()
        .map(|r| {
            let s = if r.status == "ok" {
                r.summary()
            } else {
                Err(anyhow!("{}: {}", r.id, r.status))
            };
            (r, s)
        })
        .collect())
}

fn describe(run: &Run, s: &Result<TransitionSummary>) -> String {
    match s {
        Ok(s) => format!(
            "f_s = {} Hz: synchronous {:.1}° at {:.1} Hz, asynchronous {:.1}° at {:.1} Hz; during the ramp amplitude {:.2}–{:.2} × synchronous, cycle-to-cycle change {:.1} % (amplitude) and {:.1} % (frequency)",
            run.f_s,
            s.sync_pp,
            s.sync_f,
            s.async_pp,
            s.async_f,
            s.ramp_pp_min_ratio,
            s.ramp_pp_max_ratio,
            s.ramp_pp_fluctuation * 100.0,
            s.ramp_f_fluctuation * 100.0
        ),
        Err(e) => format!("f_s = {} Hz: not summarised ({e:#})", run.f_s),
    }
}

/// The run whose f_s lies nearest its own asynchronous frequency (matched)
/// and the thesis's mismatched f_s = 20 Hz (else the farthest).
fn matched_and_mismatched<'a>(
    v: &'a [(&'a Run, Result<TransitionSummary>)],
) -> (Option<usize>, Option<usize>) {
    let gap = |i: usize| match &v[i].1 {
        Ok(s) if s.async_f.is_finite() => (v[i].0.f_s - s.async_f).abs() / s.async_f,
        _ => f64::NAN,
    };
    let ok: Vec<usize> = (0..v.len()).filter(|&i| gap(i).is_finite()).collect();
    let h = ok
        .iter()
        .copied()
        .min_by(|&a, &b| gap(a).total_cmp(&gap(b)));
    let i = ok
        .iter()
        .copied()
        .find(|&i| v[i].0.f_s == 20.0)
        .or_else(|| {
            ok.iter()
                .copied()
                .max_by(|&a, &b| gap(a).total_cmp(&gap(b)))
        })
        .filter(|&i| Some(i) != h);
    (h, i)
}

/// A mismatch of f_s and f_a of at most this share counts as matched (the
/// thesis sets f_s "to match the emergent oscillation frequency").
const MATCH_TOL: f64 = 0.05;

/// The thesis's matched case against its own model: §4.6.3 matches f_s to
/// an asynchronous frequency of 67 Hz, but the combined forcing at K_r = 0
/// only stiffens the wing ([`tr::dsa_added_stiffness`]), so f_a lies above
/// the natural frequency of Table D.3 (k = 197.7 N/m at the actuator,
/// I = 5.55e-11 kg m², T = 3333 rad/m; r3 = 225 s⁻¹, r4 = 135 s⁻¹).
fn matched_frequency_note() -> String {
    let (k, inertia, t): (f64, f64, f64) = (197.7, 5.55e-11, 3333.0);
    let (r3, r4) = (225.0, 135.0);
    let f_n = (k / (t * t) / inertia).sqrt() / std::f64::consts::TAU;
    let w = std::f64::consts::TAU * 67.0;
    format!(
        "The thesis contradicts itself here: it matches f_s to f_a = 67 Hz (§4.6.3), but by Eq 4.1 with Eq D.7 at K_r = 0 the asynchronous term adds the stiffness (F_a/T)·r3 r4 (r3 + r4) ω² / ((r3 r4 − ω²)² + (r3 + r4)² ω²) > 0 ({:.0} s⁻¹ × F_a/T at 67 Hz), so for any gain and any r3, r4 > 0 the emergent frequency lies above f_n = {f_n:.1} Hz of Table D.3 (k = {k} N/m, I = {inertia:e} kg m², T = {t} rad/m) and 67 Hz cannot be the asynchronous frequency of that wing",
        tr::dsa_added_stiffness(r3, r4, w)
    )
}

fn findings(v: &[(&Run, Result<TransitionSummary>)]) -> Vec<Finding> {
    let (h, i) = matched_and_mismatched(v);
    let mut out = Vec::new();
    let smooth = h.and_then(|h| {
        let (run, s) = &v[h];
        let s = s.as_ref().ok()?;
        let gap = (run.f_s - s.async_f).abs() / s.async_f;
        Some((
            gap <= MATCH_TOL && s.smooth(),
            format!(
                "{} (f_s − f_a = {:.1} % of f_a; matched within {:.0} %; smooth: every ramp cycle within ×{} of the synchronous amplitude and cycle-to-cycle changes below {:.0} %)",
                describe(run, &v[h].1),
                gap * 100.0,
                MATCH_TOL * 100.0,
                tr::SMOOTH_BAND,
                tr::SMOOTH_FLUCTUATION * 100.0
            ),
        ))
    });
    let (holds, detail) = smooth.unwrap_or((false, "no transition could be summarised".into()));
    let detail = format!("{detail}. {}", matched_frequency_note());
    out.push(Finding::new(
        "Figure 4.3h",
        "when f_s = f_a, there is no appreciable change in amplitude, and high-power oscillations are maintained across the full range of K_r",
        "§4.6.3",
        holds,
        detail,
    ));
    if let Some(i) = i {
        let (run, s) = &v[i];
        let holds = s.as_ref().is_ok_and(|s| s.fluctuates());
        out.push(Finding::new(
            "Figure 4.3i",
            "when the synchronous frequency substantially differs from the asynchronous frequency, interference between synchronous and asynchronous dynamics causes the oscillation amplitude and emergent frequency to fluctuate during the transition regime",
            "Fig 4.3 caption, §4.6.3",
            holds,
            format!(
                "{} (fluctuating: a cycle-to-cycle change above {:.0} %)",
                describe(run, s),
                tr::FLUCTUATING * 100.0
            ),
        ));
    }
    let ok: Vec<String> = v
        .iter()
        .filter(|(_, s)| !s.as_ref().is_ok_and(|s| s.both_modes_oscillate(MIN_PP_DEG)))
        .map(|(r, _)| format!("{} Hz", r.f_s))
        .collect();
    out.push(Finding::new(
        "Figure D.6",
        "we could generate stable oscillations in both the fully asynchronous and fully synchronous modes",
        "§4.6.3",
        ok.is_empty(),
        if ok.is_empty() {
            format!(
                "all {} runs oscillate (≥ {MIN_PP_DEG}° peak-to-peak) in the second half of both the synchronous and the asynchronous phase",
                v.len()
            )
        } else {
            format!("not in both phases at f_s = {}", ok.join(", "))
        },
    ));
    out
}

fn fig_stage(name: &str, run: fn(&Ctx, &NoParams) -> Result<()>) -> Stage {
    with_trials(Stage::new(name, file!(), run))
        .outputs(&figure::OUTPUTS)
        .outputs(&[FINDINGS])
}

const ROBOBEE: &str = "Robobee wing: K#sub[r] = 1 (synchronous at f#sub[s]), then K#sub[r] linearly to 0, then fully asynchronous (dSA r#sub[3] = 225 s⁻¹, r#sub[4] = 135 s⁻¹). Each cycle's peak-to-peak amplitude and its frequency from the spacing of the peaks, smoothed over 9 cycles (the thesis's smoothing is not stated). Wing angle from the displacement sensor via the linearised calibration and transmission. Smooth (our criterion; the thesis says it in words): every cycle of the ramp within ×1.25 of the synchronous amplitude and cycle-to-cycle changes of amplitude and frequency below 5 % RMS; fluctuating: above 10 %.";

fn table_of(v: &[(&Run, Result<TransitionSummary>)]) -> Vec<Col> {
    let f = |g: &dyn Fn(&TransitionSummary) -> f64| {
        v.iter()
            .map(|(_, s)| s.as_ref().map_or(f64::NAN, g))
            .collect::<Vec<_>>()
    };
    vec![
        Col::str("trial_id", v.iter().map(|(r, _)| r.id.clone()).collect()),
        Col::f64("f_s_hz", v.iter().map(|(r, _)| r.f_s).collect()),
        Col::f64("sync_pp_deg", f(&|s| s.sync_pp)),
        Col::f64("async_pp_deg", f(&|s| s.async_pp)),
        Col::f64("async_f_hz", f(&|s| s.async_f)),
        Col::f64("ramp_pp_min_ratio", f(&|s| s.ramp_pp_min_ratio)),
        Col::f64("ramp_pp_fluctuation", f(&|s| s.ramp_pp_fluctuation)),
        Col::f64("ramp_f_fluctuation", f(&|s| s.ramp_f_fluctuation)),
    ]
}

fn verdicts(found: &[Finding]) -> String {
    found
        .iter()
        .map(|f| {
            format!(
                "{} ({}): {}.",
                f.figure,
                f.place,
                if f.holds { "holds" } else { "does not hold" }
            )
        })
        .collect::<Vec<_>>()
        .join(" ")
}

pub fn fig_d6() -> Stage {
    fig_stage("fig_d6", run_fig_d6)
}

fn run_fig_d6(ctx: &Ctx, _: &NoParams) -> Result<()> {
    let r = read(ctx)?;
    let v = transitions(&r)?;
    let mut p = Vec::new();
    for (run, s) in &v {
        p.extend(panels_of(run)?);
        if let Ok(s) = s {
            ctx.metric(&format!("async_f_hz_fs{}", run.f_s), s.async_f)?;
            ctx.metric(
                &format!("ramp_pp_fluctuation_fs{}", run.f_s),
                s.ramp_pp_fluctuation,
            )?;
        }
    }
    let found: Vec<Finding> = findings(&v)
        .into_iter()
        .filter(|f| f.figure == "Figure D.6")
        .collect();
    evidence::write_findings(ctx, &found)?;
    let runs: Vec<String> = v.iter().map(|(r, s)| describe(r, s)).collect();
    figure::publish(
        ctx,
        "Figure D.6",
        "Synchronous to asynchronous transitions in the robobee wing",
        &format!(
            "{ROBOBEE} Left: the whole run; right: the onset of the fully asynchronous phase. {}. {}",
            runs.join("; "),
            verdicts(&found)
        ),
        r.source.clone(),
        &panels::small_multiples_of(&p).map_err(anyhow::Error::msg)?,
        table_of(&v),
    )
}

pub fn fig4_3hi() -> Stage {
    fig_stage("fig4_3hi", run_fig4_3hi)
}

fn run_fig4_3hi(ctx: &Ctx, _: &NoParams) -> Result<()> {
    let r = read(ctx)?;
    let v = transitions(&r)?;
    let (h, i) = matched_and_mismatched(&v);
    let mut p = Vec::new();
    let mut shown = Vec::new();
    for (panel, k) in [("h", h), ("i", i)] {
        let Some(k) = k else { continue };
        let [(title, full), _] = panels_of(v[k].0)?;
        p.push((format!("({panel}) {title}"), full));
        if let Ok(s) = &v[k].1 {
            ctx.metric(
                &format!("mismatch_hz_{panel}"),
                (v[k].0.f_s - s.async_f).abs(),
            )?;
            ctx.metric(
                &format!("ramp_pp_fluctuation_{panel}"),
                s.ramp_pp_fluctuation,
            )?;
            ctx.metric(&format!("ramp_f_fluctuation_{panel}"), s.ramp_f_fluctuation)?;
            ctx.metric(&format!("ramp_pp_min_ratio_{panel}"), s.ramp_pp_min_ratio)?;
        }
        shown.push(k);
    }
    if p.is_empty() {
        return Err(anyhow!("no robobee transition could be summarised"));
    }
    let found: Vec<Finding> = findings(&v)
        .into_iter()
        .filter(|f| f.figure != "Figure D.6")
        .collect();
    evidence::write_findings(ctx, &found)?;
    let runs: Vec<String> = shown.iter().map(|&k| describe(v[k].0, &v[k].1)).collect();
    let sub: Vec<(&Run, Result<TransitionSummary>)> =
        shown.iter().map(|&k| (v[k].0, v[k].0.summary())).collect();
    figure::publish(
        ctx,
        "Figure 4.3h–i",
        "Real-time synchronous-to-asynchronous transitions in the robobee wing",
        &format!(
            "{ROBOBEE} (h) the run whose f#sub[s] lies nearest the wing's own asynchronous frequency; (i) the thesis's mismatched case f#sub[s] = 20 Hz{}. {}. {} All runs are in Fig. D.6.",
            if i.is_none() {
                " (not run in this profile)"
            } else {
                ""
            },
            runs.join("; "),
            verdicts(&found)
        ),
        r.source.clone(),
        &panels::small_multiples_of(&p).map_err(anyhow::Error::msg)?,
        table_of(&sub),
    )
}
