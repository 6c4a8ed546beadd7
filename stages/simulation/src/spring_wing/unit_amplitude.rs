//! The non-dimensional wing at unit amplitude: its drive iterated (from the
//! harmonic-balance estimate, by secant steps) until the steady amplitude of
//! q is 1, so that N is the Weis-Fogh number of the motion itself.

use super::{Arrangement, NondimWing, SteadyOptions, SteadyState, harmonic_balance, steady_state};
use crate::ode::OdeError;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Result of a self-consistent non-dimensional run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NondimResult {
    pub arrangement: Arrangement,
    /// Target Weis-Fogh number (appears in the equation).
    pub n: f64,
    pub khat: f64,
    pub gamma: f64,
    /// Drive that gives unit first-harmonic amplitude.
    pub drive: f64,
    /// Drive iterations used.
    pub iterations: usize,
    /// Whether |amplitude − 1| ≤ tolerance was reached.
    pub converged: bool,
    pub steady: SteadyState,
}

/// Options of [`solve_unit_amplitude`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct NondimOptions {
    /// First run.
    pub steady: SteadyOptions,
    /// Cycles of each later (warm-started) run.
    pub refine_cycles: usize,
    /// Tolerance on |amplitude − 1|.
    pub amplitude_tol: f64,
    pub max_iterations: usize,
    /// Size the runs from the transient decay time instead of the fixed cycle
    /// counts: settling cycles = `settle_efolds` (first run) or
    /// `refine_efolds` (later runs) e-folding times of the linearised damping
    /// γK̂ + 4/(πN), never more than the fixed counts.
    pub adaptive: bool,
    pub settle_efolds: f64,
    pub refine_efolds: f64,
}

impl Default for NondimOptions {
    fn default() -> Self {
        Self {
            steady: SteadyOptions::nondim(),
            refine_cycles: 30,
            amplitude_tol: 1e-4,
            max_iterations: 12,
            adaptive: true,
            settle_efolds: 12.0,
            refine_efolds: 8.0,
        }
    }
}

/// Run the non-dimensional model with the drive adjusted so that the steady
/// first-harmonic amplitude of q is 1, so that `n` is the Weis-Fogh number of
/// the emergent motion (the text does not say how this was done [inference]).
/// Start: harmonic-balance drive and phase; then secant iteration on
/// ln(drive) vs ln(amplitude), warm-starting from the rescaled end state.
pub fn solve_unit_amplitude(
    arrangement: Arrangement,
    n: f64,
    khat: f64,
    gamma: f64,
    opts: &NondimOptions,
) -> Result<NondimResult, OdeError> {
    let (a0, psi) = harmonic_balance(arrangement, n, khat, gamma);
    let mut wing = NondimWing {
        arrangement,
        n,
        khat,
        gamma,
        drive: a0,
    };
    let mut y = vec![psi.sin(), psi.cos()];
    let mut so = opts.steady;
    // Transient e-folding time in cycles: decay rate c/2 per unit τ with the
    // linearised damping c = γK̂ + 2⟨|q'|⟩/N = γK̂ + 4/(πN) about unit motion.
    let efold_cycles = 2.0 / ((gamma * khat + 4.0 / (PI * n)) * 2.0 * PI);
    let cycles_for = |efolds: f64, cap: usize| -> usize {
        let c = (efolds * efold_cycles).ceil() as usize + so.measure_cycles;
        // at least four settling cycles, but never beyond the cap (a short
        // user-set run wins over the settling rule instead of panicking)
        c.max(so.measure_cycles + 4)
            .min(cap.max(so.measure_cycles + 1))
    };
    if opts.adaptive {
        so.total_cycles = cycles_for(opts.settle_efolds, opts.steady.total_cycles);
    }
    let mut prev: Option<(f64, f64)> = None;
    let mut iterations = 0;
    loop {
        iterations += 1;
        let st = steady_state(&wing, &y, &so)?;
        let amp = st.amplitude;
        let done = (amp - 1.0).abs() <= opts.amplitude_tol;
        if done || iterations >= opts.max_iterations || !(amp > 0.0) {
            return Ok(NondimResult {
                arrangement,
                n,
                khat,
                gamma,
                drive: wing.drive,
                iterations,
                converged: done,
                steady: st,
            });
        }
        let (la, lr) = (wing.drive.ln(), amp.ln());
        let slope = match prev {
            Some((pa, pr)) if (la - pa).abs() > 1e-12 => ((lr - pr) / (la - pa)).clamp(0.25, 2.0),
            _ => 1.0,
        };
        prev = Some((la, lr));
        let new_drive = (la - lr / slope).exp();
        let scale = new_drive / wing.drive;
        y = st.final_state.iter().map(|v| v * scale).collect();
        wing.drive = new_drive;
        so.total_cycles = if opts.adaptive {
            cycles_for(opts.refine_efolds, opts.refine_cycles)
        } else {
            opts.refine_cycles.max(so.measure_cycles + 1)
        };
    }
}
