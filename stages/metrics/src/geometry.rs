//! Added-mass inertia (App A.1) and drag-torque coefficient (Eq 1.4,
//! A.6–A.7) computed from wing geometry, and their comparison with the values
//! the text quotes.
//!
//! The geometry is data ([`WingGeometry`], `Deserialize`) that the pipeline
//! passes in; [`WingGeometry::chapter1`] and [`WingGeometry::appendix_a1`]
//! hold the two inconsistent sets of inputs the text prints.

use std::f64::consts::PI;

use serde::{Deserialize, Serialize};

/// Planform of a wing for the blade-element integrals.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Planform {
    /// Constant chord equal to `chord_m` over the span.
    Rectangular,
    /// Chord `c(r)` sampled at radii `r` (m, from the hinge, increasing,
    /// covering `[0, span]`), integrated with the trapezoidal rule.
    Profile { r_m: Vec<f64>, chord_m: Vec<f64> },
}

/// Wing and fluid inputs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WingGeometry {
    /// Span R from hinge to tip (m).
    pub span_m: f64,
    /// Mean chord c̄ (m).
    pub chord_m: f64,
    /// Fluid density ρ (kg/m³).
    pub fluid_density: f64,
    /// Pitch angle α (rad); 0 = vertical wing.
    pub pitch_rad: f64,
    /// Drag coefficient; `None` uses Eq A.7 at `pitch_rad`.
    pub drag_coefficient: Option<f64>,
    pub planform: Planform,
}

impl WingGeometry {
    /// §1.3.1: rectangular 10 × 3.6 cm wing, water ρ = 997 kg/m³, α = 0,
    /// `C_D(0) = 3.4` ("taking this value from [35]").
    pub fn chapter1() -> Self {
        Self {
            span_m: 0.10,
            chord_m: 0.036,
            fluid_density: 997.0,
            pitch_rad: 0.0,
            drag_coefficient: Some(3.4),
            planform: Planform::Rectangular,
        }
    }

    /// App A.1 / A.4.1: c̄ = 3.5 cm, R = 10 cm, ρ = 977 kg/m³, C_D from
    /// Eq A.7 (3.35 at α = 0).
    pub fn appendix_a1() -> Self {
        Self {
            span_m: 0.10,
            chord_m: 0.035,
            fluid_density: 977.0,
            pitch_rad: 0.0,
            drag_coefficient: None,
            planform: Planform::Rectangular,
        }
    }

    /// C_D used for Γ.
    pub fn drag_coefficient(&self) -> f64 {
        self.drag_coefficient
            .unwrap_or_else(|| dickinson_drag_coefficient(self.pitch_rad))
    }

    /// Wing area S (m²).
    pub fn area(&self) -> f64 {
        match &self.planform {
            Planform::Rectangular => self.span_m * self.chord_m,
            Planform::Profile { r_m, chord_m } => trapz_xy(r_m, chord_m, |_, c| c),
        }
    }

    /// Aspect ratio of one wing `AR = R²/S` (= R/c̄ for a rectangle).
    pub fn aspect_ratio(&self) -> f64 {
        self.span_m * self.span_m / self.area()
    }

    /// Non-dimensional third moment of area `r̂3³ = ∫ c r³ dr / (S R³)`
    /// (1/4 for a rectangle).
    pub fn r3_hat_cubed(&self) -> f64 {
        match &self.planform {
            Planform::Rectangular => 0.25,
            Planform::Profile { r_m, chord_m } => {
                trapz_xy(r_m, chord_m, |r, c| c * r.powi(3)) / (self.area() * self.span_m.powi(3))
            }
        }
    }
}

fn trapz_xy(x: &[f64], y: &[f64], f: impl Fn(f64, f64) -> f64) -> f64 {
    x.windows(2)
        .zip(y.windows(2))
        .map(|(xw, yw)| 0.5 * (xw[1] - xw[0]) * (f(xw[0], yw[0]) + f(xw[1], yw[1])))
        .sum()
}

/// Eq A.7 (Dickinson et al., Re ≈ 200): `C_D(α) = 1.92 − 1.55 cos(2.04α − 9.82)`
/// with α in radians (degrees would give 0.39 at α = 0).
pub fn dickinson_drag_coefficient(alpha_rad: f64) -> f64 {
    1.92 - 1.55 * (2.04 * alpha_rad - 9.82).cos()
}

/// Added-mass inertia (App A.1): a fluid cylinder of radius c̄/2 and length R
/// rotating about its base, `m_A = ρ(π/4)Rc̄²`, `I_A = m_A c̄²/16 + m_A R²/3`.
pub fn added_mass_inertia(g: &WingGeometry) -> f64 {
    let m_a = g.fluid_density * PI / 4.0 * g.span_m * g.chord_m.powi(2);
    m_a * g.chord_m.powi(2) / 16.0 + m_a * g.span_m.powi(2) / 3.0
}

/// Drag-torque coefficient by Eq 1.4: `Γ = ½ρC_D (R⁵/AR) r̂3³` (kg m²).
pub fn drag_torque_coefficient(g: &WingGeometry) -> f64 {
    0.5 * g.fluid_density * g.drag_coefficient() * g.span_m.powi(5) / g.aspect_ratio()
        * g.r3_hat_cubed()
}

/// Drag-torque coefficient by integrating the blade element torque of
/// Eq A.6, `Γ = ½ρC_D ∫ c(r) r³ dr` — identical to Eq 1.4 by construction;
/// kept as an independent computation.
pub fn drag_torque_coefficient_blade_element(g: &WingGeometry) -> f64 {
    let integral = match &g.planform {
        Planform::Rectangular => g.chord_m * g.span_m.powi(4) / 4.0,
        Planform::Profile { r_m, chord_m } => trapz_xy(r_m, chord_m, |r, c| c * r.powi(3)),
    };
    0.5 * g.fluid_density * g.drag_coefficient() * integral
}

/// Values printed in the text.
pub mod quoted {
    /// I_A (§1.3.1, App A.1), kg m².
    pub const ADDED_MASS_INERTIA: f64 = 3.465e-4;
    /// Γ (§1.3.1, §2.3.2), kg m².
    pub const DRAG_TORQUE_COEFFICIENT: f64 = 1.07e-3;
    /// Γ of Table D.2 for the same wing, kg m².
    pub const DRAG_TORQUE_COEFFICIENT_TABLE_D2: f64 = 1.7e-3;
    /// C_D(0) of App A.4.1.
    pub const DRAG_COEFFICIENT_A41: f64 = 3.35;
    /// C_D(0) of §1.3.1.
    pub const DRAG_COEFFICIENT_131: f64 = 3.4;
}

/// One computed-vs-quoted comparison.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Disagreement {
    pub quantity: &'static str,
    pub computed: f64,
    pub quoted: f64,
    /// (computed − quoted)/quoted.
    pub relative_difference: f64,
    pub note: String,
}

impl Disagreement {
    fn new(quantity: &'static str, computed: f64, quoted: f64, note: String) -> Self {
        Self {
            quantity,
            computed,
            quoted,
            relative_difference: (computed - quoted) / quoted,
            note,
        }
    }
}

/// Compare I_A, Γ and C_D(0) computed from `g` with the text's values.
pub fn compare_with_text(g: &WingGeometry) -> Vec<Disagreement> {
    let inputs = format!(
        "R = {} m, c̄ = {} m, ρ = {} kg/m³, C_D = {:.4}, AR = {:.3}, r̂3³ = {:.4}",
        g.span_m,
        g.chord_m,
        g.fluid_density,
        g.drag_coefficient(),
        g.aspect_ratio(),
        g.r3_hat_cubed()
    );
    let gamma = drag_torque_coefficient(g);
    // r̂3³ that would reproduce the quoted Γ with the other inputs unchanged
    let r3_needed = g.r3_hat_cubed() * quoted::DRAG_TORQUE_COEFFICIENT / gamma;
    vec![
        Disagreement::new(
            "added_mass_inertia",
            added_mass_inertia(g),
            quoted::ADDED_MASS_INERTIA,
            format!(
                "App A.1 formula with {inputs}; the quoted 3.465e-4 is reproduced by c̄ = 3.6 cm with ρ = 997"
            ),
        ),
        Disagreement::new(
            "drag_torque_coefficient",
            gamma,
            quoted::DRAG_TORQUE_COEFFICIENT,
            format!("Eq 1.4 with {inputs}; reproducing 1.07e-3 needs r̂3³ = {r3_needed:.4}"),
        ),
        Disagreement::new(
            "drag_torque_coefficient_table_d2",
            gamma,
            quoted::DRAG_TORQUE_COEFFICIENT_TABLE_D2,
            "Table D.2 gives Γ = 0.0017 kg m² for the same wing".into(),
        ),
        Disagreement::new(
            "drag_coefficient_alpha0",
            dickinson_drag_coefficient(0.0),
            quoted::DRAG_COEFFICIENT_A41,
            "Eq A.7 at α = 0 (radians) vs App A.4.1".into(),
        ),
        Disagreement::new(
            "drag_coefficient_alpha0_vs_1_3_1",
            dickinson_drag_coefficient(0.0),
            quoted::DRAG_COEFFICIENT_131,
            "Eq A.7 at α = 0 vs §1.3.1's C_D(0) = 3.4 from [35]".into(),
        ),
    ]
}
