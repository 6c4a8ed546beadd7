//! Steady motion of a record: frequency, peak-to-peak amplitude and their
//! cycle-to-cycle spread, as the Ch3/Ch4 truths and calibration measure it.
use super::Output;

/// Steady motion over a window: frequency from the upward crossings of the
/// window's mean angle and the mean (and sd) peak-to-peak amplitude of the
/// cycles between them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Motion {
    pub f_hz: f64,
    pub pp_deg: f64,
    pub cycles: usize,
    /// Sample sd of the cycles' peak-to-peak amplitudes (deg).
    pub pp_sd_deg: f64,
    /// Coefficient of variation of the cycle periods (0 for a periodic motion).
    pub period_cv: f64,
}

/// [`Motion`] of `out`'s encoder record over `[t_from, end]` (`None` when
/// fewer than three cycles of at least 2° peak-to-peak).
pub fn motion(out: &Output, t_from: f64) -> Option<Motion> {
    let x: Vec<f64> = out
        .wing_counts
        .iter()
        .map(|&c| springwing_ingest::counts_to_rad(c, out.cpr))
        .collect();
    motion_of(&out.t, &x, t_from, f64::INFINITY)
}

/// [`Motion`] of the angle `x(t)` (rad) over `[from, to)`; upward crossings
/// with a hysteresis of 0.5° (against encoder noise on a logged record).
pub fn motion_of(t: &[f64], x: &[f64], from: f64, to: f64) -> Option<Motion> {
    let i0 = t.partition_point(|&v| v < from);
    let i1 = t.partition_point(|&v| v < to);
    if i1 < i0 + 10 {
        return None;
    }
    let (t, x) = (&t[i0..i1], &x[i0..i1]);
    let mean = x.iter().sum::<f64>() / x.len() as f64;
    let hyst = 0.5f64.to_radians();
    let mut ups = Vec::new();
    let mut armed = false;
    for i in 1..x.len() {
        if x[i] < mean - hyst {
            armed = true;
        }
        if armed && x[i - 1] < mean && x[i] >= mean {
            let s = (mean - x[i - 1]) / (x[i] - x[i - 1]);
            ups.push((i, t[i - 1] + s * (t[i] - t[i - 1])));
            armed = false;
        }
    }
    if ups.len() < 4 {
        return None;
    }
    let pp: Vec<f64> = ups
        .windows(2)
        .map(|w| {
            let (hi, lo) = extremes_between(x, w[0].0, w[1].0);
            (hi - lo).to_degrees()
        })
        .collect();
    let periods: Vec<f64> = ups.windows(2).map(|w| w[1].1 - w[0].1).collect();
    let (pp_deg, pp_sd_deg) = mean_sd(&pp);
    if pp_deg < 2.0 {
        return None;
    }
    let (p_mean, p_sd) = mean_sd(&periods);
    let n = ups.len() - 1;
    Some(Motion {
        f_hz: n as f64 / (ups[n].1 - ups[0].1),
        pp_deg,
        cycles: n,
        pp_sd_deg,
        period_cv: p_sd / p_mean,
    })
}

/// Highest and lowest value of a sampled smooth signal over `x[a..b]`, each
/// refined by the parabola through its sample and the two neighbours: the
/// true motion's extremes fall between samples, and the sampled ones fall
/// short of them by up to (π f/f_s)²/2 of the amplitude at each end (0.16 %
/// at 180 Hz sampled at 10 kHz), alike in every cycle.
pub fn extremes_between(x: &[f64], a: usize, b: usize) -> (f64, f64) {
    let arg = |better: fn(f64, f64) -> bool| {
        (a..b).fold(a, |i, j| if better(x[j], x[i]) { j } else { i })
    };
    let refine = |i: usize| {
        if i == 0 || i + 1 >= x.len() {
            return x[i];
        }
        let (y0, y1, y2) = (x[i - 1], x[i], x[i + 1]);
        let c = y0 - 2.0 * y1 + y2;
        if c == 0.0 {
            y1
        } else {
            y1 - (y2 - y0).powi(2) / (8.0 * c)
        }
    };
    (refine(arg(|u, v| u > v)), refine(arg(|u, v| u < v)))
}

fn mean_sd(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
    (m, var.sqrt())
}
