//! Chapter 1 figures (Figs 1.3–1.8): what each panel draws from the
//! analyses' results (the science crate's rows). Every label, colour and
//! axis of these figures is chosen here.

use springwing_metrics::ch1_example::{CurveRow, ExampleRow, PanelRow, TraceRow};
use springwing_metrics::ch1_sweep::{CurveResonance, SweepCurve, TrialRow, configs, sweep_grid};
use springwing_metrics::dimensionless::optimal_reduced_stiffness;
use springwing_metrics::spring_bench::{LoopRow, PlateauRow, SpringRow};
use springwing_metrics::spring_tests::r4_coefficient;

use crate::errorbar::{ErrorBarChart, ErrorSeries};
use crate::heatmap::Heatmap;
use crate::line::{LineChart, Series, SeriesStyle};
use crate::panels::{self, Chart};

pub mod model;
pub mod theory;

/// `n` evenly spaced values from `lo` to `hi`.
pub(crate) fn span(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
        .collect()
}

/// K1 → 1, K2 → 2, …; anything else → 0 (the x position of a spring).
pub fn spring_index(s: &str) -> f64 {
    s.trim_start_matches('K').parse().unwrap_or(0.0)
}

/// The thesis's SD-as-%-of-mean of each damping model's coefficient, per spring.
pub struct ThesisCv<'a> {
    pub viscous: &'a [(&'a str, f64)],
    pub structural: &'a [(&'a str, f64)],
}

/// Fig 1.3b–e′: the loop, the static tests, stiffness against radius with
/// `k = a R⁴` (Eq A.8, `a` fitted through the origin), the loss factors and
/// the damping-model selection beside the thesis's values.
pub fn spring_bench(
    lp: &[LoopRow],
    springs: &[SpringRow],
    plateaus: &[PlateauRow],
    thesis: &ThesisCv,
) -> Result<String, String> {
    let first = lp.first();
    let (name, amp, f) = first.map_or((String::new(), f64::NAN, f64::NAN), |r| {
        (r.spring.clone(), r.amplitude_deg, r.f_hz)
    });
    let angle: Vec<f64> = lp.iter().map(|r| r.angle_rad.to_degrees()).collect();
    let b = LineChart {
        x_label: "angle (deg)".into(),
        y_label: "torque (N m)".into(),
        series: vec![
            Series::styled(
                format!("{name}, {amp:.0}° at {f:.0} Hz (filtered)"),
                angle.clone(),
                lp.iter().map(|r| r.torque_nm).collect(),
                SeriesStyle::Line,
                0,
            ),
            Series::styled(
                "fit kθ + cθ̇ + τ0",
                angle,
                lp.iter().map(|r| r.model_nm).collect(),
                SeriesStyle::Dashed,
                7,
            ),
        ],
        legend: true,
        ..Default::default()
    };
    let c = LineChart {
        x_label: "angle (deg)".into(),
        y_label: "torque (N m)".into(),
        series: static_lines(springs, plateaus),
        legend: false,
        ..Default::default()
    };
    let ok: Vec<&SpringRow> = springs
        .iter()
        .filter(|s| s.k_static.is_finite() && s.radius_mm.is_finite())
        .collect();
    let (rs, ks): (Vec<f64>, Vec<f64>) = ok.iter().map(|s| (s.radius_mm, s.k_static)).unzip();
    let a = r4_coefficient(&rs, &ks).unwrap_or(f64::NAN);
    let rr = span(10.0, 20.0, 50);
    let d = ErrorBarChart {
        x_label: "radius of the cylindrical region (mm)".into(),
        y_label: "static stiffness k (N m/rad)".into(),
        points: vec![ErrorSeries {
            label: "static load tests (95 % CI)".into(),
            x: rs,
            y: ks,
            y_err: Some(
                ok.iter()
                    .map(|s| 0.5 * (s.k_static_ci_hi - s.k_static_ci_lo))
                    .collect(),
            ),
            colour: Some(0),
            ..Default::default()
        }],
        lines: vec![Series::styled(
            "k = a R⁴ (Eq A.8)",
            rr.clone(),
            rr.iter().map(|r| a * r.powi(4)).collect(),
            SeriesStyle::Dashed,
            7,
        )],
        legend: true,
        ..Default::default()
    };
    let xs: Vec<f64> = springs.iter().map(|s| spring_index(&s.spring)).collect();
    let reference = |label: &str, g: f64, colour| {
        Series::styled(
            label,
            vec![0.5, 3.5],
            vec![g, g],
            SeriesStyle::Dashed,
            colour,
        )
    };
    let e = ErrorBarChart {
        x_label: "spring (1 = K1, 2 = K2, 3 = K3)".into(),
        y_label: "structural loss factor γ".into(),
        points: vec![ErrorSeries {
            label: "γ = cω/k, mean ± SD over tests".into(),
            x: xs.clone(),
            y: springs.iter().map(|s| s.loss_factor_mean).collect(),
            y_err: Some(springs.iter().map(|s| s.loss_factor_sd).collect()),
            colour: Some(0),
            ..Default::default()
        }],
        lines: vec![
            reference("hawkmoth thorax, γ = 0.1", 0.1, 2),
            reference("cockroach legs, γ = 0.2", 0.2, 1),
        ],
        x_range: Some((0.5, 3.5)),
        y_range: Some((0.0, 0.25)),
        legend: true,
        ..Default::default()
    };
    let f = damping_selection(springs, &xs, thesis);
    panels::small_multiples(&[
        ("b  cyclic loading", &b),
        ("c  static load tests", &c),
        ("d  stiffness and radius", &d),
        ("e  structural loss factor", &e),
        ("e′  damping-model selection (§1.3.1)", &f),
    ])
}

/// Fig 1.3c: each spring's holds and the line of its static stiffness
/// through their mean offset.
fn static_lines(springs: &[SpringRow], plateaus: &[PlateauRow]) -> Vec<Series> {
    let mut out = Vec::new();
    for (i, s) in springs.iter().enumerate() {
        let holds: Vec<&PlateauRow> = plateaus.iter().filter(|p| p.spring == s.spring).collect();
        if holds.is_empty() {
            continue;
        }
        let k = s.k_static;
        let xs: Vec<f64> = holds.iter().map(|p| p.angle_rad.to_degrees()).collect();
        out.push(Series::styled(
            format!("{}: k = {:.3} N m/rad", s.spring, k),
            xs.clone(),
            holds.iter().map(|p| p.torque_nm).collect(),
            SeriesStyle::Points,
            i,
        ));
        let (lo, hi) = xs.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |a, &v| {
            (a.0.min(v), a.1.max(v))
        });
        let icpt = holds
            .iter()
            .map(|p| p.torque_nm - k * p.angle_rad)
            .sum::<f64>()
            / holds.len() as f64;
        out.push(Series::styled(
            String::new(),
            vec![lo, hi],
            vec![k * lo.to_radians() + icpt, k * hi.to_radians() + icpt],
            SeriesStyle::Line,
            i,
        ));
    }
    out
}

/// Fig 1.3e′: the two models' coefficients of variation beside the thesis's.
fn damping_selection(springs: &[SpringRow], xs: &[f64], thesis: &ThesisCv) -> ErrorBarChart {
    let points = |label: &str, x: Vec<f64>, y: Vec<f64>, colour| ErrorSeries {
        label: label.into(),
        x,
        y,
        colour: Some(colour),
        ..Default::default()
    };
    let shifted = |t: &[(&str, f64)]| -> (Vec<f64>, Vec<f64>) {
        t.iter().map(|(s, v)| (spring_index(s) + 0.1, *v)).unzip()
    };
    let (tvx, tvy) = shifted(thesis.viscous);
    let (tsx, tsy) = shifted(thesis.structural);
    ErrorBarChart {
        x_label: "spring (1 = K1, 2 = K2, 3 = K3)".into(),
        y_label: "SD of coefficient (% of mean)".into(),
        points: vec![
            points(
                "viscous c",
                xs.to_vec(),
                springs.iter().map(|s| s.viscous_cv_percent).collect(),
                1,
            ),
            points(
                "structural γ",
                xs.to_vec(),
                springs.iter().map(|s| s.structural_cv_percent).collect(),
                0,
            ),
            points("thesis, viscous", tvx, tvy, 4),
            points("thesis, structural", tsx, tsy, 5),
        ],
        x_range: Some((0.5, 3.5)),
        legend: true,
        ..Default::default()
    }
}

/// The configuration's G_K over amplitude and frequency (Fig 1.4c).
pub struct GainGrid {
    pub f_hz: Vec<f64>,
    pub phi0_deg: Vec<f64>,
    pub gain: Vec<Vec<f64>>,
}

/// The grid of every test of the configuration (k_s, I_t) of `ex`.
pub fn example_grid(trials: &[TrialRow], ex: &ExampleRow) -> GainGrid {
    let config: Vec<usize> = (0..trials.len())
        .filter(|&i| trials[i].k_s == ex.k_s && trials[i].i_t == ex.i_t)
        .collect();
    let col = |f: fn(&TrialRow) -> f64| trials.iter().map(f).collect::<Vec<f64>>();
    let ok: Vec<bool> = trials.iter().map(TrialRow::ok).collect();
    let (f_hz, phi0_deg, gain) = sweep_grid(
        &config,
        &col(|t| t.f_hz),
        &col(|t| t.phi0_deg),
        &ok,
        &col(|t| t.gain),
    );
    GainGrid {
        f_hz,
        phi0_deg,
        gain,
    }
}

/// Fig 1.4a: one traced trial over three periods (raw dots, filtered lines,
/// dashed sine fits when it was analysed); the legend on the first panel.
fn trace_panel(p: &PanelRow, traces: &[TraceRow], legend: bool) -> (String, LineChart) {
    let of = |w: &str| -> Vec<&TraceRow> {
        traces
            .iter()
            .filter(|r| r.trial_id == p.trial_id && r.window == w)
            .collect()
    };
    let (raw, filt) = (of("raw"), of("filtered"));
    let col = |rows: &[&TraceRow], f: fn(&TraceRow) -> f64| {
        rows.iter().map(|r| f(r)).collect::<Vec<f64>>()
    };
    let (tr, tf) = (col(&raw, |r| r.t_s), col(&filt, |r| r.t_s));
    let mut s = vec![
        Series::styled(
            "motor, raw",
            tr.clone(),
            col(&raw, |r| r.motor_deg),
            SeriesStyle::Points,
            0,
        ),
        Series::styled(
            "wing, raw",
            tr,
            col(&raw, |r| r.wing_deg),
            SeriesStyle::Points,
            1,
        ),
        Series::styled(
            "filtered",
            tf.clone(),
            col(&filt, |r| r.motor_deg),
            SeriesStyle::Line,
            0,
        ),
        Series::styled(
            "",
            tf.clone(),
            col(&filt, |r| r.wing_deg),
            SeriesStyle::Line,
            1,
        ),
    ];
    let title = if p.status == "ok" {
        s.push(Series::styled(
            "sine fits",
            tf.clone(),
            col(&filt, |r| r.motor_fit_deg),
            SeriesStyle::Dashed,
            7,
        ));
        s.push(Series::styled(
            "",
            tf,
            col(&filt, |r| r.wing_fit_deg),
            SeriesStyle::Dashed,
            7,
        ));
        format!("a  {:.1} Hz: G_{{K}} = {:.2}", p.f_hz, p.gain)
    } else {
        format!("a  {:.1} Hz: excluded ({})", p.f_hz, p.status)
    };
    let chart = LineChart {
        x_label: "time (s)".into(),
        y_label: "angle (deg)".into(),
        series: s,
        legend,
        ..Default::default()
    };
    (title, chart)
}

/// Fig 1.4b: the curve's tests, its peak polynomial, the peak and the
/// width at half the peak gain.
fn resonance_panel(ex: &ExampleRow, curve: &[CurveRow]) -> LineChart {
    let pts = |s: &str| -> (Vec<f64>, Vec<f64>) {
        curve
            .iter()
            .filter(|c| c.series == s)
            .map(|c| (c.f_hz, c.gain))
            .unzip()
    };
    let (cf, cg) = pts("test");
    let mut s = vec![Series::styled(
        "tests (sine-fit G_{K})",
        cf,
        cg,
        SeriesStyle::Points,
        0,
    )];
    if ex.fitted_points.is_finite() {
        let (xs, ys) = pts("fit");
        s.push(Series::styled(
            format!("5th-order fit, {} points", ex.fitted_points),
            xs,
            ys,
            SeriesStyle::Line,
            1,
        ));
        s.push(Series::styled(
            format!(
                "peak G_{{K}} = {:.2} at f_{{r}} = {:.2} Hz",
                ex.peak_gain, ex.f_r_hz
            ),
            vec![ex.f_r_hz],
            vec![ex.peak_gain],
            SeriesStyle::Points,
            7,
        ));
        if ex.half_maximum_found {
            s.push(Series::styled(
                format!(
                    "half maximum: Δf = {:.2} Hz, Q = {:.2}",
                    ex.width_hz, ex.q_half_maximum
                ),
                vec![ex.f_lo_hz, ex.f_hi_hz],
                vec![ex.level_gain, ex.level_gain],
                SeriesStyle::Dashed,
                2,
            ));
        }
    }
    LineChart {
        x_label: "driving frequency (Hz)".into(),
        y_label: "kinematic gain G_{K}".into(),
        series: s,
        legend: true,
        ..Default::default()
    }
}

/// Fig 1.4: three traced trials (a), the resonance curve (b) and G_K over
/// the configuration's amplitudes and frequencies (c).
pub fn data_processing(
    ex: &ExampleRow,
    curve: &[CurveRow],
    panels_a: &[PanelRow],
    traces: &[TraceRow],
    grid: GainGrid,
) -> Result<String, String> {
    let mut all: Vec<(String, Box<dyn Chart>)> = panels_a
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let (title, chart) = trace_panel(p, traces, i == 0);
            (title, Box::new(chart) as Box<dyn Chart>)
        })
        .collect();
    all.push((
        "b  resonance curve".into(),
        Box::new(resonance_panel(ex, curve)),
    ));
    let c = Heatmap {
        x: grid.f_hz,
        y: grid.phi0_deg,
        z: grid.gain,
        x_label: "frequency (Hz)".into(),
        y_label: "motor amplitude (deg)".into(),
        z_label: "kinematic gain G_{K}".into(),
        missing_label: Some("excluded".into()),
        ..Default::default()
    };
    all.push(("c  all amplitudes and frequencies".into(), Box::new(c)));
    let refs: Vec<(&str, &dyn Chart)> = all.iter().map(|(l, c)| (l.as_str(), c.as_ref())).collect();
    panels::small_multiples(&refs)
}

/// A sweep's tests as the map of one configuration reads them: frequency,
/// motor amplitude, whether analysed, and the quantity drawn.
pub(crate) struct SweepColumns {
    pub f: Vec<f64>,
    pub phi0: Vec<f64>,
    pub ok: Vec<bool>,
    pub value: Vec<f64>,
}

impl SweepColumns {
    pub(crate) fn of<T>(
        tests: &[T],
        (f, phi0, ok, value): (fn(&T) -> f64, fn(&T) -> f64, fn(&T) -> bool, fn(&T) -> f64),
    ) -> Self {
        SweepColumns {
            f: tests.iter().map(f).collect(),
            phi0: tests.iter().map(phi0).collect(),
            ok: tests.iter().map(ok).collect(),
            value: tests.iter().map(value).collect(),
        }
    }

    /// One configuration's (`rows`) heatmap over frequency and motor
    /// amplitude, titled `title`, with `overlays` and failed tests grey.
    pub(crate) fn map(
        &self,
        rows: &[usize],
        title: String,
        z_label: &str,
        overlays: Vec<Series>,
        missing: &str,
    ) -> (String, Heatmap) {
        let (x, y, z) = sweep_grid(rows, &self.f, &self.phi0, &self.ok, &self.value);
        let heatmap = Heatmap {
            x,
            y,
            z,
            x_label: "frequency (Hz)".into(),
            y_label: "motor amplitude (deg)".into(),
            z_label: z_label.into(),
            overlays,
            missing_label: Some(missing.into()),
            ..Default::default()
        };
        (title, heatmap)
    }
}

/// Figs 1.5 and 1.7: one heatmap per configuration of a trial quantity
/// (`value`) over frequency and motor amplitude, with the simulated
/// resonance (solid black, where a simulated configuration within 1 %
/// matches) and the measured one (dashed).
pub fn sweep_maps(
    trials: &[TrialRow],
    value: fn(&TrialRow) -> f64,
    measured: &[SweepCurve],
    simulated: &[CurveResonance],
    z_label: &str,
) -> Result<String, String> {
    let cols = SweepColumns::of(trials, (|t| t.f_hz, |t| t.phi0_deg, TrialRow::ok, value));
    let close = |a: f64, b: f64| (a - b).abs() <= 0.01 * b.abs();
    let mut maps = Vec::new();
    for ((spring, inertia), rows) in configs(trials) {
        let t0 = &trials[rows[0]];
        let mut sim: Vec<(f64, f64)> = simulated
            .iter()
            .filter(|s| s.status == "ok" && close(s.k_s, t0.k_s) && close(s.i_t, t0.i_t))
            .map(|s| (s.f_r_hz, s.phi0_deg))
            .collect();
        sim.sort_by(|a, b| a.1.total_cmp(&b.1));
        let (sx, sy) = sim.into_iter().unzip();
        let (ex, ey) = measured
            .iter()
            .filter(|c| c.spring == spring && c.inertia == inertia && c.resonance.status == "ok")
            .map(|c| (c.resonance.f_r_hz, c.resonance.phi0_deg))
            .unzip();
        // The first overlay is drawn black: the simulation, as in the thesis.
        let overlay = |label: &str, x, y, style| Series {
            label: label.into(),
            x,
            y,
            style,
            colour: None,
        };
        let overlays = vec![
            overlay("resonance (simulation)", sx, sy, SeriesStyle::Line),
            overlay("resonance (experiment)", ex, ey, SeriesStyle::Dashed),
        ];
        let title = format!("spring {spring}, inertia {inertia}");
        maps.push(cols.map(&rows, title, z_label, overlays, "excluded"));
    }
    Heatmap::grid_svg(&maps, 3)
}

/// Fig 1.8a: Q against N with the fitted line of Eq 1.24 (`fit`: c1, c2)
/// when there is one, and the thesis's line (`thesis`: c1, c2).
pub fn quality_factor(
    n: &[f64],
    q: &[f64],
    fit: Option<(f64, f64)>,
    thesis: (f64, f64),
) -> Result<String, String> {
    let (lo, hi) = n.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |a, &v| {
        (a.0.min(v), a.1.max(v))
    });
    let (lo, hi) = if lo.is_finite() { (lo, hi) } else { (1.0, 5.0) };
    let xs = span(lo, hi, 50);
    let line = |c1: f64, c2: f64| xs.iter().map(|x| c1 * x + c2).collect::<Vec<f64>>();
    let mut s = vec![
        Series::styled(
            "resonance curves",
            n.to_vec(),
            q.to_vec(),
            SeriesStyle::Points,
            0,
        ),
        Series::styled(
            format!("thesis: Q = {} N + {}", thesis.0, thesis.1),
            xs.clone(),
            line(thesis.0, thesis.1),
            SeriesStyle::Dashed,
            7,
        ),
    ];
    if let Some((c1, c2)) = fit {
        let label = format!("fit: Q = {c1:.3} N + {c2:.3}");
        s.insert(
            1,
            Series::styled(label, xs.clone(), line(c1, c2), SeriesStyle::Line, 1),
        );
    }
    LineChart {
        x_label: "Weis-Fogh number N".into(),
        y_label: "quality factor Q".into(),
        series: s,
        legend: true,
        ..Default::default()
    }
    .to_svg()
}

/// Fig 1.8b: K̂ against N with Eq 1.25, `K̂ = √(1 + 4/N²)`.
pub fn reduced_stiffness(n: &[f64], khat: &[f64]) -> Result<String, String> {
    let hi = n.iter().copied().fold(1.0, f64::max);
    let xs = span(0.5, hi, 100);
    LineChart {
        x_label: "Weis-Fogh number N".into(),
        y_label: "reduced stiffness K̂".into(),
        series: vec![
            Series::styled(
                "resonance curves",
                n.to_vec(),
                khat.to_vec(),
                SeriesStyle::Points,
                0,
            ),
            Series::styled(
                "Eq 1.25: K̂ = √(1 + 4/N^{2})",
                xs.clone(),
                xs.iter().map(|&x| optimal_reduced_stiffness(x)).collect(),
                SeriesStyle::Line,
                7,
            ),
        ],
        legend: true,
        ..Default::default()
    }
    .to_svg()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spring_names_map_to_their_number() {
        assert_eq!(spring_index("K2"), 2.0);
        assert_eq!(spring_index("soft"), 0.0);
    }

    #[test]
    fn evenly_spaced_values_include_both_ends() {
        let v = span(10.0, 20.0, 50);
        assert_eq!((v[0], v[49], v.len()), (10.0, 20.0, 50));
    }

    #[test]
    fn a_spring_without_holds_draws_no_static_line() {
        let hold = |angle_rad: f64| PlateauRow {
            spring: "K1".into(),
            angle_rad,
            torque_nm: 0.4 * angle_rad,
        };
        let row = |name: &str| SpringRow {
            spring: name.into(),
            preferred_model: "structural".into(),
            curve_loss_factor: 0.1,
            cyclic_tests: 4.0,
            k_1hz: 0.4,
            k_dynamic_mean: 0.4,
            k_nominal: 0.4,
            k_slope_per_ln_hz: 0.01,
            k_static: 0.4,
            k_static_ci_hi: 0.41,
            k_static_ci_lo: 0.39,
            loss_factor_mean: 0.1,
            loss_factor_sd: 0.01,
            loss_modulus_0: 0.04,
            loss_modulus_per_hz: 0.0,
            radius_mm: 13.0,
            static_r_squared: 1.0,
            structural_cv_percent: 10.0,
            viscous_cv_percent: 70.0,
            viscous_mean: 0.01,
            viscous_sd: 0.007,
        };
        let springs = [row("K1"), row("K2")];
        let holds = [hold(0.1), hold(0.2)];
        let lines = static_lines(&springs, &holds);
        assert_eq!(lines.len(), 2);
        // the line passes through the holds of a linear spring
        assert!((lines[1].y[0] - 0.04).abs() < 1e-12);
        let thesis = ThesisCv {
            viscous: &[("K1", 74.8)],
            structural: &[("K1", 11.7)],
        };
        let svg = spring_bench(&[], &springs, &holds, &thesis).unwrap();
        assert!(svg.contains("cyclic loading") && svg.contains("damping-model selection"));
    }

    #[test]
    fn the_q_chart_draws_without_a_fit() {
        assert!(quality_factor(&[], &[], None, (0.18, 1.11)).is_ok());
        assert!(reduced_stiffness(&[1.0, 2.0], &[2.0, 1.5]).is_ok());
    }
}
