//! Chapter 4 and Appendix D charts: the simulated hawkmoth's K_r × t0/T_n
//! maps (Figs 4.3b–c, D.8b), its kernel (Fig 4.4a), spectra (Fig 4.5), the
//! K_r = 0 linearisation (Fig D.7) and wing-angle traces (Fig D.8a).
//! Every function takes plain data and returns the SVG.

use crate::heatmap::plus_marker;
use crate::{Heatmap, LineChart, RightAxis, Series, SeriesStyle};

/// Half-widths of the "+" marking a point on a K_r × log10 t0/T_n map.
const MARK: (f64, f64) = (0.03, 0.06);

/// Sorted distinct values (within 1e-12).
fn distinct(v: &[f64]) -> Vec<f64> {
    let mut u = v.to_vec();
    u.sort_by(|a, b| a.total_cmp(b));
    u.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
    u
}

/// A quantity of the sweep's cells (`k_r`, `t0_over_tn`, `value` per cell,
/// any order) on the K_r × log10 t0/T_n grid, times `scale`, with a "+" at
/// each of `marks` (K_r, t0/T_n).
pub fn sweep_map(
    k_r: &[f64],
    t0_over_tn: &[f64],
    value: &[f64],
    scale: f64,
    z_label: &str,
    marks: &[(f64, f64)],
) -> Result<String, String> {
    if k_r.len() != value.len() || t0_over_tn.len() != value.len() {
        return Err(format!(
            "{} K_r, {} t0/T_n and {} values",
            k_r.len(),
            t0_over_tn.len(),
            value.len()
        ));
    }
    let (ux, uy) = (distinct(k_r), distinct(t0_over_tn));
    let mut z = vec![vec![f64::NAN; ux.len()]; uy.len()];
    for k in 0..value.len() {
        let at = |grid: &[f64], v: f64, what: &str| {
            grid.iter()
                .position(|&x| (x - v).abs() < 1e-12)
                .ok_or_else(|| format!("{what} off the grid"))
        };
        let i = at(&ux, k_r[k], "K_{r}")?;
        let j = at(&uy, t0_over_tn[k], "t_{0}/T_{n}")?;
        z[j][i] = value[k] * scale;
    }
    let mut map = Heatmap {
        x: ux,
        y: uy.iter().map(|v| v.log10()).collect(),
        z,
        x_label: "K_{r}".into(),
        y_label: "log_{10} t_{0}/T_{n}".into(),
        z_label: z_label.into(),
        ..Default::default()
    };
    for &(x, t0) in marks {
        map.overlays
            .extend(plus_marker(x, t0.log10(), MARK.0, MARK.1));
    }
    map.to_svg()
}

/// The kernel of Fig 4.4a (ms against g/g(t0)), every few FIR taps, its
/// peak time and its truncation (ms).
pub fn kernel(
    t_ms: &[f64],
    g: &[f64],
    taps: (&[f64], &[f64]),
    t0_ms: f64,
    truncation_ms: f64,
) -> Result<String, String> {
    LineChart {
        x_label: "time after stretch (ms)".into(),
        y_label: "g(t) / g(t_{0})".into(),
        series: vec![
            Series::styled(
                "Eq. D.2 kernel",
                t_ms.to_vec(),
                g.to_vec(),
                SeriesStyle::Line,
                0,
            ),
            Series::styled(
                "FIR taps / Δt (every few)",
                taps.0.to_vec(),
                taps.1.to_vec(),
                SeriesStyle::Points,
                1,
            ),
            Series::styled(
                format!("t_{{0}} = {t0_ms:.2} ms"),
                vec![t0_ms; 2],
                vec![0.0, 1.0],
                SeriesStyle::Dashed,
                7,
            ),
            Series::styled(
                "1 % truncation",
                vec![truncation_ms; 2],
                vec![0.0, 0.2],
                SeriesStyle::Dashed,
                2,
            ),
        ],
        legend: true,
        ..Default::default()
    }
    .to_svg()
}

/// Position of `v` in `seen`, appended when new (values compared exactly:
/// they are copies of one another).
fn slot(seen: &mut Vec<f64>, v: f64) -> usize {
    seen.iter().position(|&x| x == v).unwrap_or_else(|| {
        seen.push(v);
        seen.len() - 1
    })
}

/// Fig 4.5 right: one heatmap per t0/T_n (in order of appearance), two per
/// row, from the pooled spectra in long form (one value per t0/T_n, K_r and
/// frequency cell, amplitude over the column's peak), clipped at 1.
pub fn spectra(
    t0_over_tn: &[f64],
    k_r: &[f64],
    f_hz: &[f64],
    amplitude: &[f64],
) -> Result<String, String> {
    let mut rows: Vec<f64> = Vec::new();
    let mut axes: Vec<(Vec<f64>, Vec<f64>, Vec<(usize, usize, f64)>)> = Vec::new();
    for k in 0..amplitude.len() {
        let r = slot(&mut rows, t0_over_tn[k]);
        if r == axes.len() {
            axes.push(Default::default());
        }
        let (x, y, cells) = &mut axes[r];
        let (i, j) = (slot(x, k_r[k]), slot(y, f_hz[k]));
        cells.push((i, j, amplitude[k].min(1.0)));
    }
    let maps: Vec<(String, Heatmap)> = rows
        .iter()
        .zip(axes)
        .map(|(t0, (x, y, cells))| {
            let mut z = vec![vec![0.0; x.len()]; y.len()];
            for (i, j, v) in cells {
                z[j][i] = v;
            }
            let map = Heatmap {
                x,
                y,
                z,
                x_label: "K_{r}".into(),
                y_label: "frequency (Hz)".into(),
                z_label: "FFT amplitude / peak".into(),
                z_range: Some((0.0, 1.0)),
                ..Default::default()
            };
            (format!("t_{{0}}/T_{{n}} = {t0}"), map)
        })
        .collect();
    Heatmap::grid_svg(&maps, 2)
}

/// Counts and range of a sweep's grid: distinct K_r, distinct t0/T_n, and
/// the smallest and largest t0/T_n.
pub fn grid_extent(k_r: &[f64], t0_over_tn: &[f64]) -> (usize, usize, f64, f64) {
    let (x, y) = (distinct(k_r), distinct(t0_over_tn));
    let lo = y.first().copied().unwrap_or(f64::NAN);
    let hi = y.last().copied().unwrap_or(f64::NAN);
    (x.len(), y.len(), lo, hi)
}

/// Fig D.7: simulated f/f_s of the oscillating K_r = 0 runs and the
/// linearised f/f_s above the critical point, against t0/T_n (log10 axis);
/// the critical t0/T_n and f = f_s across `range`.
pub fn linearisation(
    simulated: &[(f64, f64)],
    linear: &[(f64, f64)],
    critical: f64,
    range: (f64, f64),
) -> Result<String, String> {
    let x = |v: f64| v.log10();
    let y_hi = simulated
        .iter()
        .chain(linear)
        .map(|q| q.1)
        .fold(1.2, f64::max);
    let split =
        |v: &[(f64, f64)]| -> (Vec<f64>, Vec<f64>) { v.iter().map(|q| (x(q.0), q.1)).unzip() };
    let ((sx, sy), (lx, ly)) = (split(simulated), split(linear));
    LineChart {
        x_label: "log_{10} t_{0}/T_{n}".into(),
        y_label: "f / f_{s}".into(),
        series: vec![
            Series::styled("simulation (K_{r} = 0)", sx, sy, SeriesStyle::Points, 0),
            Series::styled("linearised frequency", lx, ly, SeriesStyle::Line, 1),
            Series::styled(
                format!("critical t_{{0}}/T_{{n}} = {critical:.3}"),
                vec![x(critical); 2],
                vec![0.0, y_hi],
                SeriesStyle::Dashed,
                7,
            ),
            Series::styled(
                "f = f_{s}",
                vec![x(range.0), x(range.1)],
                vec![1.0, 1.0],
                SeriesStyle::Dashed,
                2,
            ),
        ],
        y_range: Some((0.0, y_hi)),
        legend: true,
        ..Default::default()
    }
    .to_svg()
}

/// One wing-angle trace of Fig D.8a and the indices of its peaks.
pub struct AngleTrace<'a> {
    pub label: &'a str,
    pub t0_over_tn: f64,
    pub t: &'a [f64],
    pub phi_deg: &'a [f64],
    pub peaks: &'a [usize],
    pub amplitude_sd_deg: f64,
}

/// Fig D.8a: the traces, each shifted down by `offset_deg` from the one
/// before, with dots on their peaks.
pub fn angle_traces(traces: &[AngleTrace], offset_deg: f64) -> Result<String, String> {
    let mut s = Vec::new();
    for (k, tr) in traces.iter().enumerate() {
        let off = -(k as f64) * offset_deg;
        s.push(Series::styled(
            format!(
                "({}) t_{{0}}/T_{{n}} = {}, SD {:.2}°",
                tr.label, tr.t0_over_tn, tr.amplitude_sd_deg
            ),
            tr.t.to_vec(),
            tr.phi_deg.iter().map(|v| v + off).collect(),
            SeriesStyle::Line,
            k,
        ));
        s.push(Series::styled(
            format!("peaks ({})", tr.label),
            tr.peaks.iter().map(|&i| tr.t[i]).collect(),
            tr.peaks.iter().map(|&i| tr.phi_deg[i] + off).collect(),
            SeriesStyle::Points,
            3,
        ));
    }
    LineChart {
        x_label: "time (s)".into(),
        y_label: "wing angle (deg, traces offset)".into(),
        series: s,
        legend: true,
        ..Default::default()
    }
    .to_svg()
}

/// One robobee run's course as Figs 4.3h–i and D.6 draw it.
pub struct RunCourse<'a> {
    pub f_s: f64,
    pub duration: f64,
    /// Each cycle's start, peak-to-peak amplitude and smoothed frequency.
    pub t: &'a [f64],
    pub pp: &'a [f64],
    pub f_smoothed: &'a [f64],
    /// The window around the onset of asynchrony (s).
    pub onset: Option<(f64, f64)>,
}

/// A run's whole course and its onset of asynchrony, titled by f_s: the
/// amplitude (deg) on the left axis, the frequency and f_s (Hz) on the
/// right. The onset panel shows the cycles inside its window only.
pub fn course_panels(c: &RunCourse) -> [(String, LineChart); 2] {
    let chart = |window: Option<(f64, f64)>| {
        let inside = |t: &f64| window.is_none_or(|(a, b)| (a..=b).contains(t));
        let keep = |v: &[f64]| -> Vec<f64> {
            c.t.iter()
                .zip(v)
                .filter(|(t, _)| inside(t))
                .map(|p| *p.1)
                .collect()
        };
        let t = keep(c.t);
        let (t0, t1) = window.unwrap_or((0.0, c.duration));
        LineChart {
            x_label: "time (s)".into(),
            y_label: "amplitude (deg)".into(),
            series: vec![Series::styled(
                "peak-to-peak amplitude",
                t.clone(),
                keep(c.pp),
                SeriesStyle::Points,
                0,
            )],
            right: Some(RightAxis {
                label: "frequency (Hz)".into(),
                series: vec![
                    Series::styled(
                        "frequency (9-cycle mean)",
                        t,
                        keep(c.f_smoothed),
                        SeriesStyle::Line,
                        1,
                    ),
                    Series::styled(
                        format!("f_{{s}} = {} Hz", c.f_s),
                        vec![t0, t1],
                        vec![c.f_s, c.f_s],
                        SeriesStyle::Dashed,
                        7,
                    ),
                ],
                range: None,
            }),
            x_range: window,
            legend: true,
            ..Default::default()
        }
    };
    [
        (format!("f_{{s}} = {} Hz: full course", c.f_s), chart(None)),
        (
            format!("f_{{s}} = {} Hz: onset of asynchrony", c.f_s),
            chart(c.onset),
        ),
    ]
}

/// The K_r schedule of each run (f_s, times, K_r), one colour per run: the
/// panel above the courses (K_r has no unit to share an axis with).
pub fn kr_schedules(runs: &[(f64, &[f64], &[f64])]) -> (String, LineChart) {
    let series = runs
        .iter()
        .enumerate()
        .map(|(i, (f_s, t, kr))| {
            let label = format!("f_{{s}} = {f_s} Hz");
            Series::styled(label, t.to_vec(), kr.to_vec(), SeriesStyle::Line, 2 + i)
        })
        .collect();
    let chart = LineChart {
        x_label: "time (s)".into(),
        y_label: "K_{r}".into(),
        series,
        y_range: Some((0.0, 1.0)),
        legend: runs.len() > 1,
        ..Default::default()
    };
    ("K_{r} schedule".into(), chart)
}

/// Panels as small multiples.
pub fn multiples(panels: &[(String, LineChart)]) -> Result<String, String> {
    crate::panels::small_multiples_of(panels)
}

/// Fig 4.2's drawn data: each individual's trace (t s, strain %, stress /
/// tetanus), the mean trace, the hold with its Eq D.1 fit, and F_a and
/// tetanic stress per individual with their means.
pub struct MuscleFigure<'a> {
    pub individuals: Vec<(&'a [f64], &'a [f64], &'a [f64])>,
    pub mean: (&'a [f64], &'a [f64]),
    pub hold: (&'a [f64], &'a [f64]),
    /// The fit over the hold and its R² (`None`: it failed).
    pub fit: Option<(&'a [f64], f64)>,
    pub f_a_kpa: &'a [f64],
    pub tetanus_kpa: &'a [f64],
    pub means_kpa: (f64, f64),
}

fn ms(v: &[f64]) -> Vec<f64> {
    v.iter().map(|x| x * 1e3).collect()
}

/// Fig 4.2 b (individuals, mean, strain), c (hold and fit) and e (stresses).
pub fn muscle(m: &MuscleFigure) -> Result<String, String> {
    use crate::panels::{Chart, small_multiples};
    let mut b: Vec<Series> = m
        .individuals
        .iter()
        .enumerate()
        .map(|(n, (t, _, y))| {
            let label = if n == 0 { "individuals" } else { "" };
            Series::styled(label, ms(t), y.to_vec(), SeriesStyle::Line, 7)
        })
        .collect();
    b.push(Series::styled(
        "mean",
        ms(m.mean.0),
        m.mean.1.to_vec(),
        SeriesStyle::Line,
        0,
    ));
    if let Some((t, strain, _)) = m.individuals.first() {
        let y = strain.iter().map(|s| s / 10.0).collect();
        b.push(Series::styled(
            "strain (%) / 10",
            ms(t),
            y,
            SeriesStyle::Dashed,
            3,
        ));
    }
    let mut c = vec![Series::styled(
        "mean",
        ms(m.hold.0),
        m.hold.1.to_vec(),
        SeriesStyle::Line,
        0,
    )];
    if let Some((fit, r2)) = m.fit {
        let label = format!("Eq D.1 fit (R^{{2}} = {r2:.3})");
        c.push(Series::styled(
            label,
            ms(m.hold.0),
            fit.to_vec(),
            SeriesStyle::Line,
            1,
        ));
    }
    let n = m.f_a_kpa.len();
    let box_x: Vec<f64> = (0..n)
        .map(|_| 1.0)
        .chain((0..m.tetanus_kpa.len()).map(|_| 2.0))
        .collect();
    let box_y: Vec<f64> = m.f_a_kpa.iter().chain(m.tetanus_kpa).copied().collect();
    let means = vec![m.means_kpa.0, m.means_kpa.1];
    let e = LineChart {
        x_label: "1 = F_{a} (dSA), 2 = tetanus".into(),
        y_label: "stress (kN/m^{2})".into(),
        series: vec![
            Series::styled("individuals", box_x, box_y, SeriesStyle::Points, 0),
            Series::styled("mean", vec![1.0, 2.0], means, SeriesStyle::Points, 1),
        ],
        legend: true,
        x_range: Some((0.5, 2.5)),
        ..Default::default()
    };
    let trace = |series| LineChart {
        x_label: "time from end of stretch (ms)".into(),
        y_label: "stress / tetanic stress".into(),
        series,
        legend: true,
        ..Default::default()
    };
    let (b, c) = (trace(b), trace(c));
    let panels: [(&str, &dyn Chart); 3] = [("b", &b), ("c", &c), ("e", &e)];
    small_multiples(&panels)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sweep_map_places_cells_in_any_order_and_refuses_strays() {
        let kr = [1.0, 0.0, 1.0, 0.0];
        let t0 = [0.1, 0.1, 1.0, 1.0];
        let v = [1.0, 2.0, 3.0, 4.0];
        let svg = sweep_map(&kr, &t0, &v, 1e3, "mW", &[(0.5, 0.3)]).unwrap();
        assert!(svg.starts_with("<svg"));
        assert_eq!(distinct(&[1.0, 0.0, 1.0 + 1e-13, 0.5]), vec![0.0, 0.5, 1.0]);
        // columns of different lengths are refused
        assert!(sweep_map(&kr, &t0[..2], &v, 1.0, "x", &[]).is_err());
    }

    #[test]
    fn line_figures_draw() {
        let t = [0.0, 1.0, 2.0];
        let g = [0.0, 1.0, 0.5];
        assert!(kernel(&t, &g, (&t, &g), 1.0, 2.0).is_ok());
        assert!(linearisation(&[(0.1, 1.1)], &[(0.2, 1.0), (0.5, 0.9)], 0.15, (0.01, 1.0)).is_ok());
        let tr = AngleTrace {
            label: "i",
            t0_over_tn: 0.2,
            t: &t,
            phi_deg: &g,
            peaks: &[1],
            amplitude_sd_deg: 0.1,
        };
        assert!(angle_traces(&[tr], 250.0).is_ok());
        // two rows, two K_r, two frequencies each
        let t0 = [0.3, 0.3, 0.3, 0.3, 0.1, 0.1, 0.1, 0.1];
        let kr = [0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 1.0, 1.0];
        let f = [0.5, 1.5, 0.5, 1.5, 0.5, 1.5, 0.5, 1.5];
        let a = [1.0, 0.2, 2.0, 0.1, 0.3, 1.0, 0.0, 1.0];
        assert!(spectra(&t0, &kr, &f, &a).is_ok());
        let c = RunCourse {
            f_s: 20.0,
            duration: 2.0,
            t: &t,
            pp: &g,
            f_smoothed: &g,
            onset: Some((0.5, 1.5)),
        };
        let [(a, full), (b, onset)] = course_panels(&c);
        assert_eq!(
            (a.as_str(), b.as_str()),
            (
                "f_{s} = 20 Hz: full course",
                "f_{s} = 20 Hz: onset of asynchrony"
            )
        );
        // amplitude left, frequency and f_s right; the onset keeps its window's cycles
        let right = |c: &LineChart| c.right.as_ref().map(|r| r.series.len());
        assert_eq!(
            (full.series.len(), right(&full), full.x_range, onset.x_range),
            (1, Some(2), None, Some((0.5, 1.5)))
        );
        assert_eq!(onset.series[0].x, [1.0]);
        let (title, schedule) = kr_schedules(&[(20.0, &t, &g)]);
        assert_eq!(
            (title.as_str(), schedule.series.len()),
            ("K_{r} schedule", 1)
        );
        assert!(multiples(&[(a, full), (b, onset)]).is_ok());
        let m = MuscleFigure {
            individuals: vec![(&t, &g, &g), (&t, &g, &g)],
            mean: (&t, &g),
            hold: (&t[1..], &g[1..]),
            fit: Some((&g[1..], 0.99)),
            f_a_kpa: &[30.0, 35.0],
            tetanus_kpa: &[200.0, 210.0],
            means_kpa: (32.5, 205.0),
        };
        assert!(muscle(&m).is_ok());
        assert_eq!(grid_extent(&kr, &t0), (2, 2, 0.1, 0.3));
    }
}
