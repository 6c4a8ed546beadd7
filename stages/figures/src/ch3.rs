//! Chapter 3's figures: the dSA model's curves (Figs 3.3–3.7), the robot
//! experiments (Figs 3.9–3.12c) and the Chapter 4 experiments on the same
//! roboflapper (Figs 4.3e–f, 4.6, D.5). Each takes plain data (curves,
//! traces, per-trial values, fitted slopes) and returns the SVG.

use crate::panels::{self, Chart};
use crate::{Heatmap, LineChart, Series, SeriesStyle};

/// A labelled line or point series (x, y) in one palette colour.
#[derive(Debug, Clone, PartialEq)]
pub struct Trace {
    pub label: String,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub colour: usize,
}

impl Trace {
    pub fn new(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>, colour: usize) -> Self {
        Trace {
            label: label.into(),
            x,
            y,
            colour,
        }
    }
}

/// A line chart with a legend.
pub fn chart(x: &str, y: &str, series: Vec<Series>) -> LineChart {
    LineChart {
        x_label: x.into(),
        y_label: y.into(),
        series,
        legend: true,
        ..Default::default()
    }
}

/// A solid line series.
pub fn line(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>, colour: usize) -> Series {
    Series {
        label: label.into(),
        x,
        y,
        style: SeriesStyle::Line,
        colour: Some(colour),
    }
}

/// A point series.
pub fn points(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>, colour: usize) -> Series {
    Series {
        label: label.into(),
        x,
        y,
        style: SeriesStyle::Points,
        colour: Some(colour),
    }
}

/// Labelled panels of a small-multiples figure.
pub type Panels = Vec<(String, Box<dyn Chart>)>;

/// Small multiples, each panel sized so the figure prints readably.
pub fn grid_svg(p: Panels) -> Result<String, String> {
    let refs: Vec<(&str, &dyn Chart)> = p.iter().map(|(l, c)| (l.as_str(), c.as_ref())).collect();
    panels::small_multiples(&refs)
}

/// Colour of reference lines and of the synchronous drive.
const GREY: usize = 7;

/// Fig 3.9: (a) one trace per regime, (b, c) the stable trials' amplitude
/// and frequency against μ with their linear trends (`fits`: the slopes and
/// fitted values at each μ of amplitude, then frequency).
pub fn fig3_9(
    traces: Vec<Trace>,
    mu: &[f64],
    pp: &[f64],
    f: &[f64],
    fits: Option<((f64, Vec<f64>), (f64, Vec<f64>))>,
) -> Result<String, String> {
    let traces = traces
        .into_iter()
        .map(|t| line(t.label, t.x, t.y, t.colour))
        .collect();
    let mut amp = vec![points("stable trials", mu.to_vec(), pp.to_vec(), 0)];
    let mut freq = vec![points("stable trials", mu.to_vec(), f.to_vec(), 1)];
    if let Some(((sa, ya), (sf, yf))) = fits {
        amp.push(line(
            format!("linear fit ({sa:.1}°/unit μ)"),
            mu.to_vec(),
            ya,
            GREY,
        ));
        freq.push(line(
            format!("linear fit ({sf:.3} Hz/unit μ)"),
            mu.to_vec(),
            yf,
            GREY,
        ));
    }
    grid_svg(vec![
        (
            "a".into(),
            Box::new(chart("time (s)", "wing angle (deg)", traces)),
        ),
        (
            "b".into(),
            Box::new(chart("μ", "peak-to-peak amplitude (deg)", amp)),
        ),
        ("c".into(), Box::new(chart("μ", "frequency (Hz)", freq))),
    ])
}

/// The mass change of Fig 3.10a: the wing angle (`trace`), and each
/// cycle's time, peak-to-peak (deg) and frequency (Hz).
pub struct MassChangePlot {
    pub t_change_s: f64,
    pub trace: (Vec<f64>, Vec<f64>),
    pub cycles: (Vec<f64>, Vec<f64>, Vec<f64>),
}

/// Fig 3.10: (a) the mass change, when there is one; (b) the sweep's
/// amplitude, frequency and their product against inertia (kg m²).
pub fn fig3_10(
    change: Option<MassChangePlot>,
    inertia: &[f64],
    pp: &[f64],
    f: &[f64],
    product: &[f64],
) -> Result<String, String> {
    let mut p: Panels = Vec::new();
    let scaled = |v: &[f64], k: f64| v.iter().map(|v| v * k).collect::<Vec<_>>();
    if let Some(c) = change {
        let (x, y) = c.trace;
        let (ct, cpp, cf) = c.cycles;
        let label = format!("inertia change at t* = {} s", c.t_change_s);
        p.push((
            "a".to_string(),
            Box::new(chart(
                "time (s)",
                "wing angle (deg)",
                vec![line(label, x, y, 0)],
            )),
        ));
        p.push((
            "a (cycles)".to_string(),
            Box::new(chart(
                "time (s)",
                "amplitude (deg) / frequency (Hz × 10)",
                vec![
                    points("peak-to-peak amplitude", ct.clone(), cpp, 0),
                    points("frequency × 10", ct, scaled(&cf, 10.0), 1),
                ],
            )),
        ));
    }
    let i = scaled(inertia, 1e3);
    p.push((
        "b".to_string(),
        Box::new(chart(
            "inertia (10⁻³ kg m²)",
            "amplitude (deg) / frequency (Hz × 10)",
            vec![
                points("peak-to-peak amplitude", i.clone(), pp.to_vec(), 0),
                points("frequency × 10", i.clone(), scaled(f, 10.0), 1),
                points(
                    "amplitude × frequency / 10",
                    i,
                    product.iter().map(|v| v / 10.0).collect(),
                    2,
                ),
            ],
        )),
    ));
    grid_svg(p)
}

/// Fig 3.11: the wing angle of each run against the obstacle, the
/// synchronous drive (`synchronous`) in grey.
pub fn fig3_11(runs: Vec<(bool, Vec<f64>, Vec<f64>)>) -> Result<String, String> {
    let series = runs
        .into_iter()
        .enumerate()
        .map(|(k, (sync, x, y))| {
            let label = if sync { "synchronous forcing" } else { "dSA" };
            line(label, x, y, if sync { GREY } else { k })
        })
        .collect();
    chart("time (s)", "wing angle (deg)", series).to_svg()
}

/// One robobee run of Fig 3.12c: trial id, μ̂ (s⁻²), regime and trace.
pub struct BeeRun {
    pub trial: String,
    pub mu_hat: f64,
    pub regime: String,
    pub t: Vec<f64>,
    pub angle_deg: Vec<f64>,
}

/// Fig 3.12c: one wing-angle panel per robobee run.
pub fn fig3_12c(runs: Vec<BeeRun>) -> Result<String, String> {
    let mut p: Panels = runs
        .into_iter()
        .map(|r| {
            let title = format!("{} (μ̂ = {:.1e} s⁻²): {}", r.trial, r.mu_hat, r.regime);
            let c = chart(
                "time (s)",
                "wing angle (deg)",
                vec![line(r.trial, r.t, r.angle_deg, 0)],
            );
            (title, Box::new(c) as Box<dyn Chart>)
        })
        .collect();
    if p.is_empty() {
        p.push((
            "no robobee_dsa trials".into(),
            Box::new(chart("time (s)", "wing angle (deg)", vec![])),
        ));
    }
    grid_svg(p)
}

/// Fig 4.3e–f: (e) cycle-averaged power (mW) and (f) emergent frequency
/// over f_s on the K_r × t0/T_n grid (`[t0/T_n][K_r]`, NaN: grey).
pub fn fig4_3ef(
    kr: &[f64],
    t0_over_tn: &[f64],
    power_mw: Vec<Vec<f64>>,
    f_over_fs: Vec<Vec<f64>>,
) -> Result<String, String> {
    let hm = |z: Vec<Vec<f64>>, label: &str| Heatmap {
        x: kr.to_vec(),
        y: t0_over_tn.to_vec(),
        z,
        x_label: "K_r".into(),
        y_label: "t0/T_n".into(),
        z_label: label.into(),
        missing_label: Some("no oscillation / failed".into()),
        ..Default::default()
    };
    let a = hm(power_mw, "cycle-averaged power (mW)");
    let b = hm(f_over_fs, "f / f_s");
    grid_svg(vec![("e".into(), Box::new(a)), ("f".into(), Box::new(b))])
}

/// One transition run of Fig 4.6: its trace (time, angle deg, K_r) and
/// its cycles (time, peak-to-peak deg, moving-mean frequency Hz), with
/// the drive frequency f_s (Hz; NaN: none).
pub struct TransitionPanel {
    pub label: String,
    pub trace: (Vec<f64>, Vec<f64>, Vec<f64>),
    pub cycles: (Vec<f64>, Vec<f64>, Vec<f64>),
    pub f_s: f64,
}

/// Fig 4.6: per run, the wing angle with the K_r schedule (scaled to the
/// amplitude), and each cycle's amplitude and frequency with f_s.
pub fn fig4_6(runs: Vec<TransitionPanel>) -> Result<String, String> {
    let mut out: Panels = Vec::new();
    for r in runs {
        let (x, y, k) = r.trace;
        let (ct, cpp, fsm) = r.cycles;
        let mut s = vec![line("wing angle (deg)", x.clone(), y, 0)];
        // the schedule (0 to 1) drawn at half the largest amplitude (at least 10°)
        let ymax = cpp.iter().copied().fold(10.0, f64::max);
        if k.iter().any(|v| v.is_finite()) {
            s.push(Series {
                label: format!("K_r × {:.0}", ymax / 2.0),
                x: x.clone(),
                y: k.iter().map(|v| v * ymax / 2.0).collect(),
                style: SeriesStyle::Dashed,
                colour: Some(GREY),
            });
        }
        let a = chart("time (s)", "wing angle (deg)", s);
        out.push((format!("{}: wing angle, K_r", r.label), Box::new(a)));
        let mut s2 = vec![
            points("peak-to-peak amplitude (deg)", ct.clone(), cpp, 0),
            line("frequency (Hz, 5-cycle mean)", ct.clone(), fsm, 1),
        ];
        if r.f_s.is_finite() {
            s2.push(Series {
                label: format!("f_s = {:.1} Hz", r.f_s),
                x: vec![
                    ct.first().copied().unwrap_or(0.0),
                    ct.last().copied().unwrap_or(1.0),
                ],
                y: vec![r.f_s, r.f_s],
                style: SeriesStyle::Dashed,
                colour: Some(GREY),
            });
        }
        out.push((
            format!("{}: amplitude, frequency", r.label),
            Box::new(chart("time (s)", "amplitude (deg) / frequency (Hz)", s2)),
        ));
    }
    grid_svg(out)
}

/// One forcing level of Fig D.5: F_s*/F_s, and by drive frequency f_s the
/// emergent frequency and the sd of the peak-to-peak amplitude.
pub struct EntrainmentLevel {
    pub level: f64,
    pub f_s: Vec<f64>,
    pub f: Vec<f64>,
    pub pp_sd: Vec<f64>,
}

/// Fig D.5: (b) emergent frequency against f_s (with f = f_s) and (c) the
/// amplitude fluctuation, one colour per forcing level.
pub fn fig_d5(levels: Vec<EntrainmentLevel>) -> Result<String, String> {
    let (mut fser, mut aser) = (Vec::new(), Vec::new());
    for (k, lv) in levels.into_iter().enumerate() {
        let label = format!("F_s*/F_s = {}", lv.level);
        fser.push(points(label.clone(), lv.f_s.clone(), lv.f, k));
        aser.push(points(label, lv.f_s.clone(), lv.pp_sd, k));
        if let (Some(a), Some(b), 0) = (lv.f_s.first(), lv.f_s.last(), k) {
            fser.push(Series {
                label: "f = f_s".into(),
                x: vec![*a, *b],
                y: vec![*a, *b],
                style: SeriesStyle::Dashed,
                colour: Some(GREY),
            });
        }
    }
    let f_axis = "drive frequency f_s (Hz)";
    grid_svg(vec![
        (
            "b".into(),
            Box::new(chart(f_axis, "emergent frequency (Hz, FFT peak)", fser)),
        ),
        (
            "c".into(),
            Box::new(chart(f_axis, "sd of peak-to-peak amplitude (deg)", aser)),
        ),
    ])
}

/// Fig 3.6: work (solid) and power (dashed) against log10 ω/r3, one colour
/// per K2 (`(K2, ω/r3, work, power)`), each divided by its largest positive
/// value over all curves so the curves share one scale.
pub fn fig3_6(curves: &[(f64, Vec<f64>, Vec<f64>, Vec<f64>)]) -> Result<String, String> {
    let max_w = curves
        .iter()
        .flat_map(|c| c.2.iter().copied())
        .fold(1e-300, f64::max);
    let max_p = curves
        .iter()
        .flat_map(|c| c.3.iter().copied())
        .fold(1e-300, f64::max);
    let mut series = Vec::new();
    for (i, (k2, w, work, power)) in curves.iter().enumerate() {
        let x: Vec<f64> = w.iter().map(|v| v.log10()).collect();
        series.push(line(
            format!("work, K2 = {k2}"),
            x.clone(),
            work.iter().map(|v| v / max_w).collect(),
            i,
        ));
        series.push(Series {
            label: format!("power, K2 = {k2}"),
            x,
            y: power.iter().map(|v| v / max_p).collect(),
            style: SeriesStyle::Dashed,
            colour: Some(i),
        });
    }
    LineChart {
        x_label: "log10 ω / r3".into(),
        y_label: "work per cycle, power (normalised)".into(),
        series,
        y_range: Some((-1.0, 1.05)),
        legend: true,
        ..Default::default()
    }
    .to_svg()
}

/// Fig 3.7a (amplitude, saturated at 180°) or b (frequency): a heatmap
/// over r3/ω_n × μ (`z[iμ][ir3]`) with the Eq 3.31 boundary (`boundary`,
/// dashed), μ = 0 and a "+" at the bumblebee point.
pub fn fig3_7(
    r3: &[f64],
    mu: &[f64],
    z: Vec<Vec<f64>>,
    amplitude: bool,
    boundary: &[(f64, f64)],
    bumblebee: (f64, f64),
) -> Result<String, String> {
    let (lo, hi) = (r3[0], r3[r3.len() - 1]);
    let mut overlays = vec![
        Series {
            label: "Eq. 3.31".into(),
            x: boundary.iter().map(|p| p.0).collect(),
            y: boundary.iter().map(|p| p.1).collect(),
            style: SeriesStyle::Dashed,
            colour: None,
        },
        Series {
            label: "μ = 0".into(),
            x: vec![lo, hi],
            y: vec![0.0, 0.0],
            style: SeriesStyle::Dashed,
            colour: None,
        },
    ];
    overlays.extend(crate::heatmap::plus_marker(
        bumblebee.0,
        bumblebee.1,
        0.12,
        6.0,
    ));
    let (z_label, z_range, missing) = if amplitude {
        (
            "peak-to-peak amplitude (deg)",
            Some((0.0, 180.0)),
            "run failed",
        )
    } else {
        ("frequency (Hz)", None, "stationary")
    };
    Heatmap {
        x: r3.to_vec(),
        y: mu.to_vec(),
        z,
        x_label: "r3 / ω_n".into(),
        y_label: "μ (N m rad⁻¹)".into(),
        z_label: z_label.into(),
        z_range,
        overlays,
        missing_label: Some(missing.to_string()),
    }
    .to_svg()
}

/// Fig 3.3: tension after a step stretch (time in ms), with and without
/// the phase-2 term.
pub fn fig3_3(t_ms: &[f64], with: &[f64], without: &[f64]) -> Result<String, String> {
    let mut without = line("without phase 2", t_ms.to_vec(), without.to_vec(), 1);
    without.style = SeriesStyle::Dashed;
    chart(
        "time after stretch (ms)",
        "tension (normalised)",
        vec![
            line("with phase 2", t_ms.to_vec(), with.to_vec(), 0),
            without,
        ],
    )
    .to_svg()
}

const STORAGE: &str = "elastic (storage) modulus E′";
const LOSS: &str = "viscous (loss) modulus E″";

/// Fig 3.4: (b) the dynamic modulus as a Nyquist plot (storage against
/// loss), (c) the same for each phase-2 gain K2 (`(K2, storage, loss)`).
/// Panel a (Glasheen et al.'s fly muscle data) is not drawn.
pub fn fig3_4(b: (&[f64], &[f64]), c: &[(f64, Vec<f64>, Vec<f64>)]) -> Result<String, String> {
    let mut nyquist = chart(
        STORAGE,
        LOSS,
        vec![line("G′(iω)", b.0.to_vec(), b.1.to_vec(), 0)],
    );
    // one curve: no legend to cover it
    nyquist.legend = false;
    let family: Vec<Series> = c
        .iter()
        .enumerate()
        .map(|(i, (k2, e1, e2))| line(format!("K2 = {k2}"), e1.clone(), e2.clone(), i + 1))
        .collect();
    grid_svg(vec![
        ("b".into(), Box::new(nyquist)),
        ("c".into(), Box::new(chart(STORAGE, LOSS, family))),
    ])
}

/// The curves of Fig 3.5, each against log10 frequency (Hz).
pub struct WorkPower {
    /// (b) two stretch-activation rates: (i) power, (ii) work.
    pub compare_power: Vec<Trace>,
    pub compare_work: Vec<Trace>,
    /// (c) (i) work for several gains μ, (ii) power for several r3.
    pub gain_work: Vec<Trace>,
    pub rate_power: Vec<Trace>,
    /// (d) (i) work for several ψ, (ii) for several κ, dashed where `.1`.
    pub psi_work: Vec<Trace>,
    pub kappa_work: Vec<(Trace, bool)>,
}

/// Fig 3.5b–d: work per cycle and cycle-averaged power of the dSA model
/// against frequency. Panel a (Glasheen et al.'s measured power) is not
/// drawn.
pub fn fig3_5(w: WorkPower) -> Result<String, String> {
    const F: &str = "log10 frequency (Hz)";
    const WORK: &str = "work per cycle (unit strain)";
    const POWER: &str = "power (unit strain)";
    let panel = |traces: Vec<(Trace, bool)>, y: &str| -> Box<dyn Chart> {
        let s: Vec<Series> = traces
            .into_iter()
            .map(|(t, dashed)| {
                let style = if dashed {
                    SeriesStyle::Dashed
                } else {
                    SeriesStyle::Line
                };
                Series::styled(t.label, t.x, t.y, style, t.colour)
            })
            .collect();
        Box::new(chart(F, y, s))
    };
    let solid = |t: Vec<Trace>| t.into_iter().map(|t| (t, false)).collect::<Vec<_>>();
    grid_svg(vec![
        ("b (i)".into(), panel(solid(w.compare_power), POWER)),
        ("b (ii)".into(), panel(solid(w.compare_work), WORK)),
        ("c (i)".into(), panel(solid(w.gain_work), WORK)),
        ("c (ii)".into(), panel(solid(w.rate_power), POWER)),
        ("d (i)".into(), panel(solid(w.psi_work), WORK)),
        ("d (ii)".into(), panel(w.kappa_work, WORK)),
    ])
}

/// The Table 3.1 bumblebee: the four printed mechanical parameters (SI),
/// the §3.2.7 muscle constants and the derived ω_n (rad/s) and I L T².
pub struct Table31 {
    pub k: f64,
    pub inertia: f64,
    pub gamma: f64,
    pub transmission: f64,
    pub length: f64,
    pub kappa: f64,
    pub omega_n: f64,
    pub ilt2: f64,
}

/// Table 3.1's rows: (parameter, value as printed, unit) as Typst markup,
/// and the value in SI units. The printed parameters keep the thesis's
/// digits; the constants and derived values are printed from `b`.
pub fn table3_1_rows(b: &Table31) -> Vec<(String, String, String, f64)> {
    let f_n = b.omega_n / (2.0 * std::f64::consts::PI);
    let row = |n: &str, v: String, u: &str, si: f64| (n.to_string(), v, u.to_string(), si);
    vec![
        row("Stiffness k", "5400".into(), "N m#super[−1]", b.k),
        row(
            "Inertia I",
            "2.4 × 10#super[−11]".into(),
            "kg m#super[2]",
            b.inertia,
        ),
        row(
            "Drag Γ",
            "1.4 × 10#super[−11]".into(),
            "kg m#super[2]",
            b.gamma,
        ),
        row(
            "Transmission T",
            "30500".into(),
            "rad m#super[−1]",
            b.transmission,
        ),
        row(
            "Resting muscle length L (§3.2.7)",
            format!("{}", b.length * 1e3),
            "mm",
            b.length,
        ),
        row(
            "κ = r#sub[4]/r#sub[3] (§3.2.7)",
            format!("{}", b.kappa),
            "",
            b.kappa,
        ),
        row(
            "ω#sub[n] = √(k/(I T#super[2])) (derived)",
            format!("{:.1}", b.omega_n),
            "rad s#super[−1]",
            b.omega_n,
        ),
        row("f#sub[n] (derived)", format!("{f_n:.2}"), "Hz", f_n),
        row(
            "I L T#super[2] (μ = μ̂ I L T#super[2], derived)",
            format!("{:.3e}", b.ilt2),
            "kg m#super[3]",
            b.ilt2,
        ),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_robot_figures_draw_from_plain_data() {
        let t = vec![0.0, 0.5, 1.0];
        let y = vec![0.0, 10.0, -10.0];
        let a = fig3_9(
            vec![Trace::new("stable (μ = 5)", t.clone(), y.clone(), 2)],
            &[3.0, 4.0, 5.0],
            &[40.0, 60.0, 80.0],
            &[2.1, 2.0, 1.9],
            Some(((20.0, vec![40.0, 60.0, 80.0]), (-0.1, vec![2.1, 2.0, 1.9]))),
        )
        .unwrap();
        assert!(a.starts_with("<svg") || a.contains("<svg"));
        assert!(fig3_10(None, &[1e-3], &[50.0], &[2.0], &[100.0]).is_ok());
        let c = fig3_11(vec![(false, t.clone(), y.clone()), (true, t, y)]).unwrap();
        assert!(c.contains("<svg"));
        // no runs still draws a labelled empty panel
        assert!(fig3_12c(vec![]).unwrap().contains("<svg"));
    }
}
