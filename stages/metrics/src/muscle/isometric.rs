//! Twitch and tetanus timing of an isometric recording, defined as the
//! field's reference package, workloopR (rOpenSci), defines them in its
//! `isometric_timing`: the stimulus is the first sample at the stimulus
//! trace's maximum, the peak the first sample at the force maximum; a rising
//! set point p is the first sample whose force exceeds F_stim + p (F_peak −
//! F_stim), a relaxing one the last such sample (times are the samples',
//! not interpolated).

use serde::Serialize;

/// The force reached at one set point, with its time.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SetPoint {
    /// Percent of the rise from the stimulus to the peak.
    pub percent: f64,
    pub time_s: f64,
    pub force: f64,
}

/// Timing of one twitch or tetanus.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct IsometricTiming {
    pub time_stim_s: f64,
    pub force_stim: f64,
    pub time_peak_s: f64,
    pub force_peak: f64,
    pub rising: Vec<SetPoint>,
    pub relaxing: Vec<SetPoint>,
}

impl IsometricTiming {
    /// Time from the stimulus to the peak force (s).
    pub fn time_to_peak_s(&self) -> f64 {
        self.time_peak_s - self.time_stim_s
    }
}

/// Index of the first maximum (R's `which.max`); `None` for no samples.
fn first_max(v: &[f64]) -> Option<usize> {
    (0..v.len()).reduce(|best, i| if v[i] > v[best] { i } else { best })
}

/// The timing of a recording (`time`, `force` and `stim` sample for
/// sample) at the rising and relaxing set points given in percent (0–100;
/// workloopR's defaults are 10, 90 and 90, 50; a tetanus takes no relaxing
/// points). An error says which input is unusable.
pub fn isometric_timing(
    time: &[f64],
    force: &[f64],
    stim: &[f64],
    rising: &[f64],
    relaxing: &[f64],
) -> Result<IsometricTiming, String> {
    if time.len() != force.len() || force.len() != stim.len() {
        return Err(format!(
            "time, force and stimulus differ in length ({}, {}, {})",
            time.len(),
            force.len(),
            stim.len()
        ));
    }
    if let Some(p) = rising
        .iter()
        .chain(relaxing)
        .find(|p| !(0.0..=100.0).contains(*p))
    {
        return Err(format!("set point {p} %: must lie between 0 and 100"));
    }
    let s = first_max(stim).ok_or("no samples")?;
    let pk = first_max(force).ok_or("no samples")?;
    let (f_stim, f_peak) = (force[s], force[pk]);
    let level = |p: f64| f_stim + p / 100.0 * (f_peak - f_stim);
    let point = |p: f64, i: Option<usize>| {
        i.map(|i| SetPoint {
            percent: p,
            time_s: time[i],
            force: force[i],
        })
        .ok_or(format!("the force never exceeds the {p} % set point"))
    };
    let rising = rising
        .iter()
        .map(|&p| point(p, force.iter().position(|&f| f > level(p))))
        .collect::<Result<_, _>>()?;
    let relaxing = relaxing
        .iter()
        .map(|&p| point(p, force.iter().rposition(|&f| f > level(p))))
        .collect::<Result<_, _>>()?;
    Ok(IsometricTiming {
        time_stim_s: time[s],
        force_stim: f_stim,
        time_peak_s: time[pk],
        force_peak: f_peak,
        rising,
        relaxing,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_triangle_twitch_has_its_set_points_where_its_lines_cross_them() {
        // force rises from 0 at t = 1 to 10 at t = 11, falls back by t = 21
        let time: Vec<f64> = (0..30).map(f64::from).collect();
        let force: Vec<f64> = time
            .iter()
            .map(|&t| {
                if t < 1.0 {
                    0.0
                } else if t <= 11.0 {
                    t - 1.0
                } else {
                    (21.0 - t).max(0.0)
                }
            })
            .collect();
        let mut stim = vec![0.0; 30];
        stim[1] = 1.0;
        let r = isometric_timing(&time, &force, &stim, &[10.0, 90.0], &[90.0, 50.0]).unwrap();
        assert_eq!((r.time_stim_s, r.force_stim), (1.0, 0.0));
        assert_eq!((r.time_peak_s, r.force_peak), (11.0, 10.0));
        // first sample above 1 and above 9; last above 9 and above 5
        assert_eq!(r.rising[0].time_s, 3.0);
        assert_eq!(r.rising[1].time_s, 11.0);
        assert_eq!(r.relaxing[0].time_s, 11.0);
        assert_eq!(r.relaxing[1].time_s, 15.0);
        assert_eq!(r.time_to_peak_s(), 10.0);
    }

    #[test]
    fn unusable_input_is_named() {
        let e = isometric_timing(&[0.0], &[1.0], &[], &[], &[]).unwrap_err();
        assert!(e.contains("differ in length"), "{e}");
        let e = isometric_timing(&[0.0], &[1.0], &[1.0], &[120.0], &[]).unwrap_err();
        assert!(e.contains("120"), "{e}");
        let e = isometric_timing(&[0.0, 1.0], &[1.0, 0.0], &[1.0, 0.0], &[50.0], &[]).unwrap_err();
        assert!(e.contains("never exceeds"), "{e}");
    }
}
