//! Parameter sweeps of Chapter 1, run in parallel with rayon. Results are
//! small records (no trajectories are kept).
//!
//! * [`Ch1Grid`]: the dimensional series-wing sweep behind Fig 1.5–1.7
//!   (springs × inertias × motor amplitudes × frequencies).
//! * [`efficiency_map`]: η over the (N, K̂) plane (Fig 1.10a; a parallel map
//!   for comparison with Fig 1.9b).
//! * [`resonance_efficiency`]: η along K̂ = √(1 + 4/N²) for several γ with the
//!   parallel closed form (Fig 1.10b) and [`sum_sq_difference`] (Fig 1.10c).

use super::{
    Arrangement, GAMMA_DRAG, INERTIAS, NondimOptions, SPRINGS, SeriesWing, SteadyOptions,
    parallel_efficiency, series_resonance_khat, solve_unit_amplitude, steady_state,
};
use crate::ode::Tolerances;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// `start, start + step, ...` up to `stop` inclusive (rounded to the step).
pub fn range_inclusive(start: f64, stop: f64, step: f64) -> Vec<f64> {
    let n = ((stop - start) / step + 1e-9).floor() as usize;
    (0..=n).map(|i| start + i as f64 * step).collect()
}

/// `n` evenly spaced values from `a` to `b` inclusive.
pub fn linspace(a: f64, b: f64, n: usize) -> Vec<f64> {
    match n {
        0 => vec![],
        1 => vec![a],
        _ => (0..n)
            .map(|i| a + (b - a) * i as f64 / (n - 1) as f64)
            .collect(),
    }
}

/// Grid and protocol of the Ch1 dimensional series-wing sweep.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Ch1Grid {
    /// Series stiffnesses (N m rad⁻¹).
    pub springs: Vec<f64>,
    /// Inertias (kg m²) as given; `added_mass` is added to each.
    pub inertias: Vec<f64>,
    /// Added-mass inertia added to every inertia (0: the values are already
    /// totals, as §1.3.1 says "total inertias"; I_A = 3.465e-4 otherwise).
    pub added_mass: f64,
    /// Motor amplitudes φ0 (deg).
    pub amplitudes_deg: Vec<f64>,
    /// Drive frequencies (Hz).
    pub frequencies_hz: Vec<f64>,
    /// Drag torque coefficient Γ (kg m²).
    pub drag: f64,
    /// Structural loss factor γ per spring (same length as `springs`), or one
    /// value for all. Fig 1.3e's measured values are not printed; default 0
    /// (Eq 1.1/1.2 "based off" which the simulations were built).
    pub loss_factors: Vec<f64>,
    /// Simulated time per test (s); 30 s as the experiments (§1.3.1).
    pub duration_s: f64,
    /// Analysed window at the end of each run (s) [inference: not stated].
    pub window_s: f64,
    pub samples_per_cycle: usize,
    pub tol: Tolerances,
}

impl Default for Ch1Grid {
    /// [`Ch1Grid::thesis_3249`].
    fn default() -> Self {
        Self::thesis_3249()
    }
}

impl Ch1Grid {
    fn base(amplitudes_deg: Vec<f64>, frequencies_hz: Vec<f64>) -> Self {
        Self {
            springs: SPRINGS.to_vec(),
            inertias: INERTIAS.to_vec(),
            added_mass: 0.0,
            amplitudes_deg,
            frequencies_hz,
            drag: GAMMA_DRAG,
            loss_factors: vec![0.0],
            duration_s: 30.0,
            window_s: 10.0,
            samples_per_cycle: 128,
            tol: Tolerances::THESIS,
        }
    }

    /// The grid that matches "3249 tests" and "10-64 deg amplitude, 0.5 to
    /// 4.1 Hz": φ0 = 10:3:64° (19) × f = 0.5:0.2:4.1 Hz (19) × 9 = 3249.
    pub fn thesis_3249() -> Self {
        Self::base(
            range_inclusive(10.0, 64.0, 3.0),
            range_inclusive(0.5, 4.1, 0.2),
        )
    }

    /// The grid as printed in §1.3.1: φ0 = 10:5:65° (12) × f = 0.5:0.2:3.9 Hz
    /// (18, "[0.5 − 4] Hz in increments of 0.2") × 9 = 1944.
    pub fn printed_1944() -> Self {
        Self::base(
            range_inclusive(10.0, 65.0, 5.0),
            range_inclusive(0.5, 4.0, 0.2),
        )
    }

    /// A small grid for the quick profile: 4 amplitudes × 7 frequencies × 9.
    pub fn quick() -> Self {
        let mut g = Self::base(vec![10.0, 28.0, 46.0, 64.0], range_inclusive(0.5, 4.1, 0.6));
        g.duration_s = 15.0;
        g.window_s = 5.0;
        g.samples_per_cycle = 64;
        g
    }

    /// Number of tests.
    pub fn len(&self) -> usize {
        self.springs.len()
            * self.inertias.len()
            * self.amplitudes_deg.len()
            * self.frequencies_hz.len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    fn loss_factor(&self, spring_index: usize) -> f64 {
        match self.loss_factors.len() {
            0 => 0.0,
            1 => self.loss_factors[0],
            _ => self.loss_factors[spring_index.min(self.loss_factors.len() - 1)],
        }
    }

    /// Test `index` (row-major: spring, inertia, amplitude, frequency).
    pub fn point(&self, index: usize) -> Ch1Point {
        let nf = self.frequencies_hz.len();
        let na = self.amplitudes_deg.len();
        let ni = self.inertias.len();
        let fi = index % nf;
        let ai = (index / nf) % na;
        let ii = (index / (nf * na)) % ni;
        let si = index / (nf * na * ni);
        Ch1Point {
            index,
            spring_index: si,
            inertia_index: ii,
            amplitude_index: ai,
            frequency_index: fi,
            wing: SeriesWing {
                inertia: self.inertias[ii] + self.added_mass,
                stiffness: self.springs[si],
                drag: self.drag,
                loss_factor: self.loss_factor(si),
                motor_amplitude: self.amplitudes_deg[ai].to_radians(),
                frequency: self.frequencies_hz[fi],
            },
        }
    }

    /// Steady-state protocol for one drive frequency.
    pub fn steady_options(&self, frequency: f64) -> SteadyOptions {
        let mut o = SteadyOptions::for_duration(frequency, self.duration_s, self.window_s);
        o.samples_per_cycle = self.samples_per_cycle;
        o.ode.tol = self.tol;
        o
    }
}

/// One test of a [`Ch1Grid`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Ch1Point {
    pub index: usize,
    pub spring_index: usize,
    pub inertia_index: usize,
    pub amplitude_index: usize,
    pub frequency_index: usize,
    pub wing: SeriesWing,
}

/// Flat result of one Ch1 test (one table row).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Ch1Record {
    pub index: usize,
    pub spring_index: usize,
    pub inertia_index: usize,
    /// k_s (N m rad⁻¹).
    pub stiffness: f64,
    /// I_t (kg m²).
    pub inertia: f64,
    pub loss_factor: f64,
    pub motor_amplitude_deg: f64,
    pub frequency_hz: f64,
    /// Sine-fit wing amplitude θ_o (deg).
    pub wing_amplitude_deg: f64,
    /// Wing phase relative to the motor (deg).
    pub phase_deg: f64,
    /// Kinematic gain G_K = θ_o/φ0 (Eq 1.15).
    pub gain: f64,
    /// N = I_t/(Γ θ_o).
    pub weis_fogh: f64,
    /// K̂ = k/(I_t ω²).
    pub reduced_stiffness: f64,
    /// Dynamic efficiency (Eq 1.21, rectified motor power).
    pub efficiency: f64,
    /// Eq 1.23 taken literally (motor torque integrated over dθ).
    pub efficiency_wing_angle: f64,
    /// Mean motor power (W).
    pub mean_power: f64,
    /// Works per cycle (J).
    pub work_input: f64,
    pub work_input_positive: f64,
    pub work_aero: f64,
    pub work_damping: f64,
    pub energy_residual: f64,
    /// RMS non-sinusoidality of θ relative to θ_o.
    pub fit_error: f64,
    pub steps: usize,
    /// False when the integration failed (values are NaN then).
    pub ok: bool,
}

/// Simulate one Ch1 test.
pub fn run_ch1_point(grid: &Ch1Grid, index: usize) -> Ch1Record {
    let p = grid.point(index);
    let w = p.wing;
    let opts = grid.steady_options(w.frequency);
    let base = Ch1Record {
        index,
        spring_index: p.spring_index,
        inertia_index: p.inertia_index,
        stiffness: w.stiffness,
        inertia: w.inertia,
        loss_factor: w.loss_factor,
        motor_amplitude_deg: w.motor_amplitude.to_degrees(),
        frequency_hz: w.frequency,
        wing_amplitude_deg: f64::NAN,
        phase_deg: f64::NAN,
        gain: f64::NAN,
        weis_fogh: f64::NAN,
        reduced_stiffness: f64::NAN,
        efficiency: f64::NAN,
        efficiency_wing_angle: f64::NAN,
        mean_power: f64::NAN,
        work_input: f64::NAN,
        work_input_positive: f64::NAN,
        work_aero: f64::NAN,
        work_damping: f64::NAN,
        energy_residual: f64::NAN,
        fit_error: f64::NAN,
        steps: 0,
        ok: false,
    };
    match steady_state(&w, &[0.0, 0.0], &opts) {
        Ok(s) => Ch1Record {
            wing_amplitude_deg: s.amplitude.to_degrees(),
            phase_deg: s.phase.to_degrees(),
            gain: s.gain,
            weis_fogh: s.weis_fogh,
            reduced_stiffness: s.reduced_stiffness,
            efficiency: s.efficiency,
            efficiency_wing_angle: s.efficiency_wing_angle,
            mean_power: s.mean_power,
            work_input: s.work_input,
            work_input_positive: s.work_input_positive,
            work_aero: s.work_aero,
            work_damping: s.work_damping,
            energy_residual: s.energy_residual,
            fit_error: s.fit_error,
            steps: s.stats.accepted,
            ok: true,
            ..base
        },
        Err(_) => base,
    }
}

/// Run every test of `grid` in parallel and hand each record to `sink` as it
/// completes (in no particular order). Memory stays bounded.
pub fn ch1_sweep_for_each(grid: &Ch1Grid, sink: impl Fn(Ch1Record) + Sync + Send) {
    (0..grid.len())
        .into_par_iter()
        .for_each(|i| sink(run_ch1_point(grid, i)));
}

/// Run every test of `grid` in parallel; records in index order.
pub fn ch1_sweep(grid: &Ch1Grid) -> Vec<Ch1Record> {
    (0..grid.len())
        .into_par_iter()
        .map(|i| run_ch1_point(grid, i))
        .collect()
}

/// Resonance of one (spring, inertia, motor amplitude) frequency sweep, found
/// as in §1.3.3 (5th-order polynomial on the 12 frequencies nearest the
/// sampled peak G_K), with the quantities the thesis reports "on resonance"
/// taken from the test closest in frequency (Fig 1.5–1.8).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Ch1Resonance {
    pub spring_index: usize,
    pub inertia_index: usize,
    pub stiffness: f64,
    pub inertia: f64,
    pub motor_amplitude_deg: f64,
    /// Polynomial-peak resonant frequency (Hz).
    pub resonant_frequency_hz: f64,
    /// Polynomial-peak kinematic gain.
    pub peak_gain: f64,
    /// Q = f_r/FWHM of G_K (Eq 1.16); NaN when the half-maximum is not
    /// crossed on both sides inside the swept band.
    pub quality_factor: f64,
    /// Q from twice the upper half-width at half maximum (NaN if not crossed).
    pub quality_factor_upper: f64,
    /// Q from the full width at 1/√2 of the peak (half power).
    pub quality_factor_half_power: f64,
    /// Frequency of the test closest to f_r.
    pub closest_frequency_hz: f64,
    /// N = I_t/(Γ θ_o) of that test (Eq 1.6).
    pub weis_fogh: f64,
    /// K̂ = k/(I_t ω_r²) at the polynomial resonant frequency.
    pub reduced_stiffness: f64,
    /// η of the closest test.
    pub efficiency: f64,
    /// Wing amplitude of the closest test (deg).
    pub wing_amplitude_deg: f64,
    /// Closed-form resonance (Eq A.15 + first-harmonic balance) at this φ0 (Hz).
    pub closed_form_frequency_hz: f64,
}

/// Per-amplitude resonances of a Ch1 sweep (`records` in any order, one per
/// test of `grid`), analysed by [`springwing_metrics::resonance`] as the
/// measured sweeps are: the quintic on the 12 (or, for shorter sweeps, all)
/// valid frequencies nearest the sampled peak. Sweeps with fewer than 6 valid
/// points (too few for the quintic) are skipped.
pub fn ch1_resonances(grid: &Ch1Grid, records: &[Ch1Record]) -> Vec<Ch1Resonance> {
    use super::resonance::{
        PeakFitOptions, WidthLevel, quality_factor, quality_factor_upper, resonance_peak,
        series_resonance_line,
    };
    let thesis_fit = PeakFitOptions::default();
    use std::collections::BTreeMap;
    let mut groups: BTreeMap<(usize, usize, usize), Vec<&Ch1Record>> = BTreeMap::new();
    for r in records.iter().filter(|r| r.ok && r.gain.is_finite()) {
        let p = grid.point(r.index);
        groups
            .entry((p.spring_index, p.inertia_index, p.amplitude_index))
            .or_default()
            .push(r);
    }
    let mut out = vec![];
    for ((si, ii, _ai), mut rs) in groups {
        if rs.len() < thesis_fit.degree + 1 {
            continue;
        }
        rs.sort_by(|a, b| a.frequency_hz.total_cmp(&b.frequency_hz));
        let f: Vec<f64> = rs.iter().map(|r| r.frequency_hz).collect();
        let g: Vec<f64> = rs.iter().map(|r| r.gain).collect();
        let fit = PeakFitOptions {
            n_points: thesis_fit.n_points.min(f.len()),
            ..thesis_fit
        };
        let Ok(peak) = resonance_peak(&f, &g, &fit) else {
            continue;
        };
        // NaN when a needed crossing lies outside the swept band.
        let positive = |q: f64| {
            if q > 0.0 && q.is_finite() {
                q
            } else {
                f64::NAN
            }
        };
        let qf = |level| quality_factor(&f, &g, &peak, level).map_or(f64::NAN, |q| positive(q.q));
        let q = qf(WidthLevel::HalfMaximum);
        let q_upper =
            quality_factor_upper(&f, &g, &peak, WidthLevel::HalfMaximum).map_or(f64::NAN, positive);
        let closest = rs
            .iter()
            .min_by(|a, b| {
                (a.frequency_hz - peak.f_r_hz)
                    .abs()
                    .total_cmp(&(b.frequency_hz - peak.f_r_hz).abs())
            })
            .unwrap();
        let r0 = rs[0];
        let wr = peak.omega_r;
        let line = series_resonance_line(
            r0.stiffness,
            r0.inertia,
            grid.drag,
            &[r0.motor_amplitude_deg],
        );
        out.push(Ch1Resonance {
            spring_index: si,
            inertia_index: ii,
            stiffness: r0.stiffness,
            inertia: r0.inertia,
            motor_amplitude_deg: r0.motor_amplitude_deg,
            resonant_frequency_hz: peak.f_r_hz,
            peak_gain: peak.peak_gain,
            quality_factor: q,
            quality_factor_upper: q_upper,
            quality_factor_half_power: qf(WidthLevel::HalfPower),
            closest_frequency_hz: closest.frequency_hz,
            weis_fogh: closest.weis_fogh,
            reduced_stiffness: r0.stiffness / (r0.inertia * wr * wr),
            efficiency: closest.efficiency,
            wing_amplitude_deg: closest.wing_amplitude_deg,
            closed_form_frequency_hz: line[0].frequency_hz,
        });
    }
    out
}

/// Ordinary least squares y = c1 x + c2 over finite pairs: (c1, c2, n).
/// (For Eq 1.24 from [`ch1_resonances`]; confidence intervals are the
/// analysis stage's job.)
pub fn linear_fit(x: &[f64], y: &[f64]) -> Option<(f64, f64, usize)> {
    let pts: Vec<(f64, f64)> = x
        .iter()
        .zip(y)
        .filter(|(a, b)| a.is_finite() && b.is_finite())
        .map(|(a, b)| (*a, *b))
        .collect();
    let n = pts.len();
    if n < 2 {
        return None;
    }
    let nf = n as f64;
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / nf;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / nf;
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    (sxx > 0.0).then(|| {
        let c1 = sxy / sxx;
        (c1, my - c1 * mx, n)
    })
}

/// One point of a non-dimensional sweep.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct NondimRecord {
    pub arrangement: Arrangement,
    pub n: f64,
    pub khat: f64,
    pub gamma: f64,
    /// Drive giving unit wing amplitude (â or T̂0).
    pub drive: f64,
    /// Dynamic efficiency η = W̃_aero / W̃_tot (rectified).
    pub efficiency: f64,
    /// Eq 1.30 at this N and γ (the parallel resonance closed form).
    pub parallel_closed_form: f64,
    /// Wing phase relative to the drive (rad).
    pub phase: f64,
    /// First-harmonic amplitude reached (1 when converged).
    pub amplitude: f64,
    pub work_aero: f64,
    pub work_input_positive: f64,
    pub work_damping: f64,
    pub energy_residual: f64,
    pub fit_error: f64,
    pub iterations: usize,
    pub converged: bool,
}

/// Solve one non-dimensional point (see [`solve_unit_amplitude`]).
pub fn run_nondim_point(
    arrangement: Arrangement,
    n: f64,
    khat: f64,
    gamma: f64,
    opts: &NondimOptions,
) -> NondimRecord {
    let closed = parallel_efficiency(n, gamma);
    match solve_unit_amplitude(arrangement, n, khat, gamma, opts) {
        Ok(r) => NondimRecord {
            arrangement,
            n,
            khat,
            gamma,
            drive: r.drive,
            efficiency: r.steady.efficiency,
            parallel_closed_form: closed,
            phase: r.steady.phase,
            amplitude: r.steady.amplitude,
            work_aero: r.steady.work_aero,
            work_input_positive: r.steady.work_input_positive,
            work_damping: r.steady.work_damping,
            energy_residual: r.steady.energy_residual,
            fit_error: r.steady.fit_error,
            iterations: r.iterations,
            converged: r.converged,
        },
        Err(_) => NondimRecord {
            arrangement,
            n,
            khat,
            gamma,
            drive: f64::NAN,
            efficiency: f64::NAN,
            parallel_closed_form: closed,
            phase: f64::NAN,
            amplitude: f64::NAN,
            work_aero: f64::NAN,
            work_input_positive: f64::NAN,
            work_damping: f64::NAN,
            energy_residual: f64::NAN,
            fit_error: f64::NAN,
            iterations: 0,
            converged: false,
        },
    }
}

/// Fig 1.10a: η over the (N, K̂) plane for one γ (row-major: N outer, K̂ inner).
pub fn efficiency_map(
    arrangement: Arrangement,
    n_values: &[f64],
    khat_values: &[f64],
    gamma: f64,
    opts: &NondimOptions,
) -> Vec<NondimRecord> {
    let nk = khat_values.len();
    (0..n_values.len() * nk)
        .into_par_iter()
        .map(|i| {
            run_nondim_point(
                arrangement,
                n_values[i / nk],
                khat_values[i % nk],
                gamma,
                opts,
            )
        })
        .collect()
}

/// Fig 1.10a dashed lines: for each N row of an [`efficiency_map`] (N outer,
/// K̂ inner, `nk` K̂ values), the K̂ where η is largest (parabolic refinement of
/// the sampled maximum) and that η: the ridge along which ∇η = 0 across K̂.
/// The thesis's lines are hand-drawn "estimates of the line of minimum
/// gradient"; this is the computed counterpart [inference]. Returns
/// (N, K̂_ridge, η_max sampled) per row.
pub fn efficiency_ridge(map: &[NondimRecord], nk: usize) -> Vec<(f64, f64, f64)> {
    map.chunks(nk)
        .filter(|row| !row.is_empty())
        .map(|row| {
            let (j, best) = row
                .iter()
                .enumerate()
                .filter(|(_, r)| r.efficiency.is_finite())
                .max_by(|a, b| a.1.efficiency.total_cmp(&b.1.efficiency))
                .map(|(j, r)| (j, *r))
                .unwrap_or((0, row[0]));
            if j == 0 || j + 1 >= row.len() {
                return (best.n, best.khat, best.efficiency);
            }
            let (x0, x1, x2) = (row[j - 1].khat, row[j].khat, row[j + 1].khat);
            let (y0, y1, y2) = (
                row[j - 1].efficiency,
                row[j].efficiency,
                row[j + 1].efficiency,
            );
            let d = (x0 - x1) * (x0 - x2) * (x1 - x2);
            let a = (x2 * (y1 - y0) + x1 * (y0 - y2) + x0 * (y2 - y1)) / d;
            let b = (x2 * x2 * (y0 - y1) + x1 * x1 * (y2 - y0) + x0 * x0 * (y1 - y2)) / d;
            if a >= 0.0 || !a.is_finite() {
                return (best.n, best.khat, best.efficiency);
            }
            let xv = (-b / (2.0 * a)).clamp(x0, x2);
            // η itself is reported at the sampled maximum: a parabola across
            // the kink of a flat η ≈ 1 ridge (γ = 0) can overshoot 1.
            (best.n, xv, best.efficiency)
        })
        .collect()
}

/// Fig 1.10b: η along the undamped series resonance K̂ = √(1 + 4/N²) for each
/// γ (γ outer, N inner); each record carries Eq 1.30 for the dashed lines.
pub fn resonance_efficiency(
    n_values: &[f64],
    gammas: &[f64],
    opts: &NondimOptions,
) -> Vec<NondimRecord> {
    let nn = n_values.len();
    (0..gammas.len() * nn)
        .into_par_iter()
        .map(|i| {
            let n = n_values[i % nn];
            run_nondim_point(
                Arrangement::Series,
                n,
                series_resonance_khat(n),
                gammas[i / nn],
                opts,
            )
        })
        .collect()
}

/// Fig 1.10c: Σ_N (η_series − η_parallel)² per γ, from [`resonance_efficiency`]
/// records. Returns (γ, sum, number of points), γ in first-seen order.
pub fn sum_sq_difference(records: &[NondimRecord]) -> Vec<(f64, f64, usize)> {
    let mut out: Vec<(f64, f64, usize)> = vec![];
    for r in records.iter().filter(|r| r.efficiency.is_finite()) {
        let d = (r.efficiency - r.parallel_closed_form).powi(2);
        match out.iter_mut().find(|e| e.0 == r.gamma) {
            Some(e) => {
                e.1 += d;
                e.2 += 1;
            }
            None => out.push((r.gamma, d, 1)),
        }
    }
    out
}

/// Fig 1.9b / 1.10b dashed: Eq 1.30 curves, (γ, N, η) rows.
pub fn parallel_efficiency_curves(n_values: &[f64], gammas: &[f64]) -> Vec<(f64, f64, f64)> {
    gammas
        .iter()
        .flat_map(|&g| {
            n_values
                .iter()
                .map(move |&n| (g, n, parallel_efficiency(n, g)))
        })
        .collect()
}

/// Grids of the non-dimensional figures (Fig 1.9b, 1.10a–c). The text gives
/// no N or K̂ ranges or spacing [inference: N ∈ [1, 10] (§1.5.4, Fig 1.11),
/// K̂ ∈ [0.5, 2.5], which contains K̂ = √(1 + 4/N²) for N ≥ 0.9].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NondimFigureGrid {
    /// N values of the Fig 1.10a maps.
    pub map_n: Vec<f64>,
    /// K̂ values of the Fig 1.10a maps.
    pub map_khat: Vec<f64>,
    /// γ of the four Fig 1.10a maps.
    pub map_gammas: Vec<f64>,
    /// N values along the resonance curve (Fig 1.10b, c) and of Fig 1.9b.
    pub curve_n: Vec<f64>,
    /// γ values of Fig 1.10b/c and Fig 1.9b (0 to 0.5 step 0.05).
    pub curve_gammas: Vec<f64>,
}

impl NondimFigureGrid {
    /// Full profile: maps 37 N (step 0.25) × 41 K̂ (step 0.05) × 4 γ; curves
    /// 91 N (step 0.1) × 11 γ.
    pub fn full() -> Self {
        Self {
            map_n: range_inclusive(1.0, 10.0, 0.25),
            map_khat: range_inclusive(0.5, 2.5, 0.05),
            map_gammas: FIG1_10A_GAMMAS.to_vec(),
            curve_n: range_inclusive(1.0, 10.0, 0.1),
            curve_gammas: fig1_10b_gammas(),
        }
    }
    /// Quick profile: maps 7 × 9 × 4; curves 10 N × 11 γ.
    pub fn quick() -> Self {
        Self {
            map_n: range_inclusive(1.0, 10.0, 1.5),
            map_khat: range_inclusive(0.5, 2.5, 0.25),
            map_gammas: FIG1_10A_GAMMAS.to_vec(),
            curve_n: range_inclusive(1.0, 10.0, 1.0),
            curve_gammas: fig1_10b_gammas(),
        }
    }
}

impl Default for NondimFigureGrid {
    fn default() -> Self {
        Self::full()
    }
}

/// Default γ values of Fig 1.10b: 0 to 0.5 in steps of 0.05.
pub fn fig1_10b_gammas() -> Vec<f64> {
    (0..=10).map(|i| i as f64 * 0.05).collect()
}

/// Default γ values of the four Fig 1.10a maps [inference: not listed; the
/// text names γ = 0 and 0.1].
pub const FIG1_10A_GAMMAS: [f64; 4] = [0.0, 0.1, 0.2, 0.3];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grids() {
        assert_eq!(Ch1Grid::thesis_3249().len(), 3249);
        assert_eq!(Ch1Grid::printed_1944().len(), 1944);
        let g = Ch1Grid::thesis_3249();
        assert_eq!(g.amplitudes_deg.len(), 19);
        assert!((g.frequencies_hz[18] - 4.1).abs() < 1e-12);
        let p = g.point(3248);
        assert_eq!(
            (
                p.spring_index,
                p.inertia_index,
                p.amplitude_index,
                p.frequency_index
            ),
            (2, 2, 18, 18)
        );
        assert!(g.amplitudes_deg.contains(&31.0));
    }
}
