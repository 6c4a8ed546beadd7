//! Chapter 2 and Appendix B charts: the linear oscillator's transients and
//! rise times (Fig 2.2), and of the roboflapper experiments the start-up
//! and step response (Fig 2.4a), t̂95 against N (Figs 2.4b–c, 2.6, B.1) and
//! the cross-flow limit cycles, errors and amplitudes (Fig 2.5b–d). Each
//! takes the plotted numbers and returns the SVG.

use crate::style::superscript;
use crate::{Arrow, ErrorBarChart, ErrorSeries, LineChart, Series, SeriesStyle};

const N_LABEL: &str = "Weis-Fogh number N";
const T95_LABEL: &str = "t̂95 (wing strokes)";

/// One quality factor's transient of Fig 2.2a–b: time (periods),
/// displacement and envelope (deg).
#[derive(Debug, Clone, Copy)]
pub struct Transient<'a> {
    pub q: f64,
    pub t: &'a [f64],
    pub x_deg: &'a [f64],
    pub envelope_deg: &'a [f64],
}

/// Fig 2.1a's stroke: the Eq 1.26 torques against the normalised wing
/// angle q, the actuator torque with and without a resonant spring, and
/// the Weis-Fogh number N they are drawn at.
#[derive(Debug, Clone, Copy)]
pub struct StrokeTorques<'a> {
    pub q: &'a [f64],
    pub aero: &'a [f64],
    pub inertial: &'a [f64],
    pub elastic: &'a [f64],
    pub structural: &'a [f64],
    pub with_spring: &'a [f64],
    pub without_spring: &'a [f64],
    pub n: f64,
}

/// Fig 2.1a: the Weis-Fogh diagram. The torques are solid, the actuator's
/// dashed, and N is marked on the torque axis by a reference line (the
/// unsprung actuator torque reaches it at the end of the stroke).
pub fn weis_fogh_stroke(t: &StrokeTorques) -> Result<String, String> {
    let curve = |label: &str, y: &[f64], style: SeriesStyle, colour: usize| {
        Series::styled(label, t.q.to_vec(), y.to_vec(), style, colour)
    };
    let n_line = Series::styled(
        format!("N = {}", t.n),
        vec![-1.0, 1.0],
        vec![t.n, t.n],
        SeriesStyle::Dashed,
        7,
    );
    LineChart {
        x_label: "normalised wing angle q".into(),
        y_label: "torque / peak aerodynamic torque".into(),
        series: vec![
            curve("aerodynamic", t.aero, SeriesStyle::Line, 0),
            curve("inertial", t.inertial, SeriesStyle::Line, 1),
            curve("elastic (K̂ = 1)", t.elastic, SeriesStyle::Line, 2),
            curve("internal damping", t.structural, SeriesStyle::Line, 3),
            curve(
                "actuator, resonant spring",
                t.with_spring,
                SeriesStyle::Dashed,
                4,
            ),
            curve(
                "actuator, no spring",
                t.without_spring,
                SeriesStyle::Dashed,
                5,
            ),
            n_line,
        ],
        legend: true,
        ..Default::default()
    }
    .to_svg()
}

/// Fig 2.2a–b: one panel per quality factor, lettered from a as the thesis
/// draws them, the transient (solid) with its envelope (dashed); each
/// panel has its own colours so no colour repeats in the figure.
pub fn oscillator_transients(panels: &[Transient]) -> Result<String, String> {
    let charts: Vec<(String, LineChart)> = panels
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let letter = char::from(b'a' + (i % 26) as u8);
            let chart = LineChart {
                x_label: "time (natural periods)".into(),
                y_label: "displacement (deg)".into(),
                series: vec![
                    Series::styled(
                        format!("Q = {}", p.q),
                        p.t.to_vec(),
                        p.x_deg.to_vec(),
                        SeriesStyle::Line,
                        2 * i,
                    ),
                    Series::styled(
                        format!("envelope, Q = {}", p.q),
                        p.t.to_vec(),
                        p.envelope_deg.to_vec(),
                        SeriesStyle::Dashed,
                        2 * i + 1,
                    ),
                ],
                legend: true,
                ..Default::default()
            };
            (letter.to_string(), chart)
        })
        .collect();
    crate::panels::small_multiples_of(&charts)
}

/// Fig 2.2c: the rise time t̂_p against Q, one curve per fraction p
/// (`curves` = p, Q, t̂_p).
pub fn rise_times(curves: &[(f64, &[f64], &[f64])]) -> Result<String, String> {
    LineChart {
        x_label: "quality factor Q".into(),
        y_label: "rise time t̂_p (periods)".into(),
        series: curves
            .iter()
            .enumerate()
            .map(|(i, (p, q, t))| {
                Series::styled(
                    format!("p = {p}"),
                    q.to_vec(),
                    t.to_vec(),
                    SeriesStyle::Line,
                    i,
                )
            })
            .collect(),
        legend: true,
        ..Default::default()
    }
    .to_svg()
}

/// The traces of one Experiment 1 trial (s, deg), as Fig 2.4a draws them.
#[derive(Debug, Clone, Copy)]
pub struct StepTraces<'a> {
    pub t_s: &'a [f64],
    pub motor_deg: &'a [f64],
    pub wing_deg: &'a [f64],
    pub peaks: (&'a [f64], &'a [f64]),
    pub start_fit: (&'a [f64], &'a [f64]),
    pub step_fit: (&'a [f64], &'a [f64]),
}

/// Fig 2.4a: servo and wing angle, the peaks of |θ| and both envelope fits.
pub fn step_response(d: &StepTraces) -> Result<String, String> {
    LineChart {
        x_label: "time (s)".into(),
        y_label: "angle (deg)".into(),
        series: vec![
            Series::styled(
                "servo (motor) angle",
                d.t_s.to_vec(),
                d.motor_deg.to_vec(),
                SeriesStyle::Line,
                0,
            ),
            Series::styled(
                "wing angle",
                d.t_s.to_vec(),
                d.wing_deg.to_vec(),
                SeriesStyle::Line,
                1,
            ),
            Series::styled(
                "peaks of |θ|",
                d.peaks.0.to_vec(),
                d.peaks.1.to_vec(),
                SeriesStyle::Points,
                7,
            ),
            Series::styled(
                "start-up fit",
                d.start_fit.0.to_vec(),
                d.start_fit.1.to_vec(),
                SeriesStyle::Dashed,
                4,
            ),
            Series::styled(
                "step fit",
                d.step_fit.0.to_vec(),
                d.step_fit.1.to_vec(),
                SeriesStyle::Dashed,
                3,
            ),
        ],
        legend: true,
        ..Default::default()
    }
    .to_svg()
}

/// A straight line t̂95 = slope N + intercept drawn over `x`.
#[derive(Debug, Clone, Copy)]
pub struct Line<'a> {
    pub slope: f64,
    pub intercept: f64,
    pub x: &'a [f64],
    pub y: &'a [f64],
}

/// Figs 2.4b–c: the trials' t̂95 against N, our least-squares line (if it
/// was fitted) and the thesis's (`thesis` = slope, intercept) over `x`.
pub fn t95_against_n(
    n: &[f64],
    t95: &[f64],
    fit: Option<Line>,
    thesis: (f64, f64),
    x: &[f64],
) -> Result<String, String> {
    let mut lines = vec![Series::styled(
        "trials",
        n.to_vec(),
        t95.to_vec(),
        SeriesStyle::Points,
        0,
    )];
    if let Some(f) = fit {
        lines.push(Series::styled(
            format!("fit: {:.3} N {:+.3}", f.slope, f.intercept),
            f.x.to_vec(),
            f.y.to_vec(),
            SeriesStyle::Line,
            1,
        ));
    }
    lines.push(Series::styled(
        format!("thesis: {} N {:+}", thesis.0, thesis.1),
        x.to_vec(),
        x.iter().map(|&v| thesis.0 * v + thesis.1).collect(),
        SeriesStyle::Dashed,
        7,
    ));
    LineChart {
        x_label: N_LABEL.into(),
        y_label: T95_LABEL.into(),
        series: lines,
        legend: true,
        ..Default::default()
    }
    .to_svg()
}

/// Fig 2.6: each trial's arrow from its start-up point (`start` = N, t̂95)
/// to its point after the step (`step`), with the trend through all points.
pub fn step_arrows(
    start: (&[f64], &[f64]),
    step: (&[f64], &[f64]),
    trend: Option<Line>,
) -> Result<String, String> {
    let arrows = (0..start.0.len())
        .map(|i| Arrow {
            from: (start.0[i], start.1[i]),
            to: (step.0[i], step.1[i]),
        })
        .collect();
    let lines = trend
        .map(|f| {
            Series::styled(
                format!("trend: {:.3} N {:+.3}", f.slope, f.intercept),
                f.x.to_vec(),
                f.y.to_vec(),
                SeriesStyle::Line,
                7,
            )
        })
        .into_iter()
        .collect();
    let points = |label: &str, (x, y): (&[f64], &[f64]), colour| ErrorSeries {
        label: label.into(),
        x: x.to_vec(),
        y: y.to_vec(),
        colour: Some(colour),
        ..Default::default()
    };
    ErrorBarChart {
        x_label: N_LABEL.into(),
        y_label: T95_LABEL.into(),
        points: vec![
            points("start-up", start, 0),
            points("after the step", step, 1),
        ],
        lines,
        arrows,
        arrow_label: Some("start-up → step".into()),
        legend: true,
        ..Default::default()
    }
    .to_svg()
}

/// Fig B.1: mean start-up t̂95 against mean N per goal, SDs as error bars in
/// both directions, with the thesis's start-up line (slope, intercept).
pub fn rise_spread(
    n: (&[f64], &[f64]),
    t95: (&[f64], &[f64]),
    thesis: (f64, f64),
) -> Result<String, String> {
    let xs = vec![1.0, 10.0];
    ErrorBarChart {
        x_label: N_LABEL.into(),
        y_label: T95_LABEL.into(),
        points: vec![ErrorSeries {
            label: "mean ± SD per goal N".into(),
            x: n.0.to_vec(),
            y: t95.0.to_vec(),
            x_err: Some(n.1.to_vec()),
            y_err: Some(t95.1.to_vec()),
            colour: Some(0),
        }],
        lines: vec![Series::styled(
            format!("thesis: {} N − {}", thesis.0, -thesis.1),
            xs.clone(),
            xs.iter().map(|x| thesis.0 * x + thesis.1).collect(),
            SeriesStyle::Dashed,
            7,
        )],
        legend: true,
        ..Default::default()
    }
    .to_svg()
}

/// The phase-plot samples of Fig 2.5b, one row per sample.
#[derive(Debug, Clone, Copy)]
pub struct Cycles<'a> {
    pub n_target: &'a [f64],
    pub pump: &'a [String],
    pub theta_deg: &'a [f64],
    pub omega_deg_s: &'a [f64],
}

/// Fig 2.5b: limit cycles of each goal in `drawn` (one colour each), pump
/// off solid and on dashed.
pub fn limit_cycles(c: &Cycles, drawn: &[f64]) -> Result<String, String> {
    let pick = |v: &[f64], idx: &[usize]| idx.iter().map(|&i| v[i]).collect::<Vec<f64>>();
    let mut lines = Vec::new();
    for (colour, &n) in drawn.iter().enumerate() {
        for (state, style) in [("off", SeriesStyle::Line), ("on", SeriesStyle::Dashed)] {
            let idx: Vec<usize> = (0..c.n_target.len())
                .filter(|&i| c.n_target[i] == n && c.pump[i] == state)
                .collect();
            if idx.is_empty() {
                continue;
            }
            lines.push(Series::styled(
                format!("N = {n}, pump {state}"),
                pick(c.theta_deg, &idx),
                pick(c.omega_deg_s, &idx),
                style,
                colour,
            ));
        }
    }
    LineChart {
        x_label: "wing angle θ (deg)".into(),
        y_label: "wing velocity θ' (deg/s)".into(),
        series: lines,
        legend: true,
        ..Default::default()
    }
    .to_svg()
}

/// A fitted curve A N^(−B) + C drawn over the N axis.
#[derive(Debug, Clone, Copy)]
pub struct PowerCurve<'a> {
    pub a: f64,
    pub b: f64,
    pub y: &'a [f64],
}

/// Fig 2.5c: the normalised sine-fit errors without and with flow against
/// N, the fits to the flow errors (A N⁻¹ + C, A N^(−B) + C) and the
/// thesis's curve (`thesis` = its A and B and its values over `x`).
pub fn fit_errors(
    n: &[f64],
    (off, on): (&[f64], &[f64]),
    x: &[f64],
    (inverse, power): (Option<PowerCurve>, Option<PowerCurve>),
    thesis: (f64, f64, f64, &[f64]),
) -> Result<String, String> {
    let mut lines = vec![
        Series::styled("no flow", n.to_vec(), off.to_vec(), SeriesStyle::Points, 0),
        Series::styled("flow", n.to_vec(), on.to_vec(), SeriesStyle::Points, 1),
    ];
    if let Some(f) = inverse {
        lines.push(Series::styled(
            format!("{:.3} N⁻¹ + C", f.a),
            x.to_vec(),
            f.y.to_vec(),
            SeriesStyle::Line,
            2,
        ));
    }
    if let Some(f) = power {
        let label = format!("{:.3} N{} + C", f.a, superscript(&format!("−{:.2}", f.b)));
        lines.push(Series::styled(
            label,
            x.to_vec(),
            f.y.to_vec(),
            SeriesStyle::Line,
            3,
        ));
    }
    let (a, b, c, y) = thesis;
    lines.push(Series::styled(
        format!("thesis: {a} N{} + {c}", superscript(&format!("−{b}"))),
        x.to_vec(),
        y.to_vec(),
        SeriesStyle::Dashed,
        7,
    ));
    LineChart {
        x_label: N_LABEL.into(),
        y_label: "sine-fit RMSE / amplitude".into(),
        series: lines,
        legend: true,
        ..Default::default()
    }
    .to_svg()
}

/// Fig 2.5d: each configuration's A_on/A_off against N, our mean and the
/// thesis's, as lines over the data's N range (1–10 with no data).
pub fn relative_amplitude(
    n: &[f64],
    rel: &[f64],
    mean: f64,
    thesis_mean: f64,
) -> Result<String, String> {
    let (lo, hi) = n.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |a, &v| {
        (a.0.min(v), a.1.max(v))
    });
    let xs = if lo.is_finite() {
        vec![lo, hi]
    } else {
        vec![1.0, 10.0]
    };
    LineChart {
        x_label: N_LABEL.into(),
        y_label: "amplitude with flow / without".into(),
        series: vec![
            Series::styled(
                "configurations",
                n.to_vec(),
                rel.to_vec(),
                SeriesStyle::Points,
                0,
            ),
            Series::styled(
                format!("mean {:.3}", mean),
                xs.clone(),
                vec![mean; 2],
                SeriesStyle::Line,
                1,
            ),
            Series::styled(
                format!("thesis mean {thesis_mean}"),
                xs,
                vec![thesis_mean; 2],
                SeriesStyle::Dashed,
                7,
            ),
        ],
        legend: true,
        ..Default::default()
    }
    .to_svg()
}

/// One quantity against N as Fig 2.7 draws it: the points and, when it
/// was fitted, the least-squares line over their N range.
#[derive(Debug, Clone, Copy)]
pub struct Against<'a> {
    pub n: &'a [f64],
    pub y: &'a [f64],
    pub fit: Option<(f64, f64)>,
}

/// A flier of Fig 2.7e with its body mass (μg, with SD) and N.
#[derive(Debug, Clone)]
pub struct Placed {
    pub name: String,
    pub mass_ug: f64,
    pub mass_sd_ug: f64,
    pub n: f64,
}

/// The panels of Fig 2.7 (a, c, d from this project's experiments, b from
/// Eq 2.4, e from the literature).
pub struct Tradeoffs<'a> {
    /// (a) kinematic gain at resonance against N.
    pub amplitude: Against<'a>,
    /// (b) η against N, one curve per γ: (γ, N, η).
    pub efficiency: Vec<(f64, &'a [f64], &'a [f64])>,
    /// (c) t̂95 from rest against N.
    pub response: Against<'a>,
    /// (d) sine-fit error with and without cross-flow against N.
    pub perturbed: Against<'a>,
    pub unperturbed: Against<'a>,
    /// (e) fliers with a body mass, and the band of N the thesis marks.
    pub fliers: Vec<Placed>,
    pub band: (f64, f64),
}

fn against(label: &str, a: &Against, colour: usize) -> Vec<Series> {
    let mut s = vec![Series::styled(
        label,
        a.n.to_vec(),
        a.y.to_vec(),
        SeriesStyle::Points,
        colour,
    )];
    if let Some((slope, intercept)) = a.fit {
        let (lo, hi) =
            a.n.iter()
                .fold((f64::MAX, f64::MIN), |(l, h), v| (l.min(*v), h.max(*v)));
        s.push(Series::styled(
            format!("fit: {slope:.3} N {intercept:+.3}"),
            vec![lo, hi],
            vec![slope * lo + intercept, slope * hi + intercept],
            SeriesStyle::Dashed,
            colour,
        ));
    }
    s
}

/// Fig 2.7a–e: the tradeoffs of the Weis-Fogh number, five panels.
pub fn tradeoffs(t: &Tradeoffs) -> Result<String, String> {
    let chart = |y: &str, series: Vec<Series>| LineChart {
        x_label: N_LABEL.into(),
        y_label: y.into(),
        series,
        legend: true,
        ..Default::default()
    };
    let a = chart(
        "gain θ0/φ0 at resonance",
        against("Ch1 resonances", &t.amplitude, 0),
    );
    let b = chart(
        "efficiency η (Eq 2.4)",
        t.efficiency
            .iter()
            .enumerate()
            .map(|(i, (g, n, eta))| {
                Series::styled(
                    format!("γ = {g}"),
                    n.to_vec(),
                    eta.to_vec(),
                    SeriesStyle::Line,
                    i + 1,
                )
            })
            .collect(),
    );
    let c = chart(T95_LABEL, against("start-ups", &t.response, 4));
    let mut d = against("flow", &t.perturbed, 5);
    d.extend(against("no flow", &t.unperturbed, 6));
    let d = chart("sine-fit RMSE / amplitude", d);
    let hi = t
        .fliers
        .iter()
        .map(|f| f.mass_ug + f.mass_sd_ug)
        .fold(1.0, f64::max)
        * 1.2;
    let (lo_n, hi_n) = t.band;
    let band = Series::styled(
        format!("N = {lo_n}–{hi_n}"),
        vec![0.0, hi, hi, 0.0, 0.0],
        vec![lo_n, lo_n, hi_n, hi_n, lo_n],
        SeriesStyle::Dashed,
        7,
    );
    let e = ErrorBarChart {
        x_label: "body mass (μg)".into(),
        y_label: N_LABEL.into(),
        points: t
            .fliers
            .iter()
            .enumerate()
            .map(|(i, f)| ErrorSeries {
                label: f.name.clone(),
                x: vec![f.mass_ug],
                y: vec![f.n],
                x_err: Some(vec![f.mass_sd_ug]),
                y_err: None,
                colour: Some(i),
            })
            .collect(),
        lines: vec![band],
        x_range: Some((0.0, hi)),
        legend: true,
        ..Default::default()
    };
    let panels: [(&str, &dyn crate::panels::Chart); 5] =
        [("a", &a), ("b", &b), ("c", &c), ("d", &d), ("e", &e)];
    crate::panels::small_multiples(&panels)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_chart_draws_with_and_without_data() {
        let (n, t) = ([1.0, 2.0, 3.0], [0.3, 0.7, 1.2]);
        let x = [1.0, 10.0];
        let line = Line {
            slope: 0.5,
            intercept: -0.2,
            x: &x,
            y: &[0.3, 4.8],
        };
        assert!(
            t95_against_n(&n, &t, Some(line), (0.486, -0.243), &x)
                .unwrap()
                .contains("0.486")
        );
        assert!(t95_against_n(&[], &[], None, (0.486, -0.243), &x).is_ok());
        assert!(step_arrows((&n, &t), (&t, &n), Some(line)).is_ok());
        assert!(
            rise_spread((&n, &t), (&t, &n), (0.486, -0.243))
                .unwrap()
                .contains("0.243")
        );
        let pump: Vec<String> = ["off", "on", "off"].iter().map(|s| s.to_string()).collect();
        let cycles = Cycles {
            n_target: &n,
            pump: &pump,
            theta_deg: &t,
            omega_deg_s: &t,
        };
        assert!(limit_cycles(&cycles, &[1.0, 2.0]).is_ok());
        let curve = PowerCurve {
            a: 0.05,
            b: 1.0,
            y: &[0.06, 0.01],
        };
        let svg = fit_errors(
            &n,
            (&t, &t),
            &x,
            (Some(curve), None),
            (0.073, 1.745, 0.0076, &[0.08, 0.01]),
        )
        .unwrap();
        assert!(svg.contains("0.073"));
        assert!(relative_amplitude(&[], &[], f64::NAN, 0.84).is_ok());
        let tr = Transient {
            q: 2.0,
            t: &n,
            x_deg: &t,
            envelope_deg: &t,
        };
        assert!(oscillator_transients(&[tr]).unwrap().contains("Q = 2"));
        assert!(rise_times(&[(0.95, &n, &t)]).unwrap().contains("p = 0.95"));
    }
}
