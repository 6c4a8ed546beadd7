//! Non-dimensional groups and closed forms of Chapter 1 / App A.5.

use std::f64::consts::PI;

/// Weis-Fogh number `N = I_t/(Γθ0)` (Eq 1.6), θ0 zero-to-peak in radians.
pub fn weis_fogh_number(inertia: f64, drag_coefficient: f64, theta0_rad: f64) -> f64 {
    inertia / (drag_coefficient * theta0_rad)
}

/// Amplitude giving a target N: `θ0 = I/(ΓN)` (§2.3.2 step 1), radians.
pub fn amplitude_for_weis_fogh(inertia: f64, drag_coefficient: f64, n: f64) -> f64 {
    inertia / (drag_coefficient * n)
}

/// Reduced stiffness `K̂ = k/(I_t ω²)` (Eq 1.9).
pub fn reduced_stiffness(stiffness: f64, inertia: f64, omega: f64) -> f64 {
    stiffness / (inertia * omega * omega)
}

/// Natural frequency `f_n = √(k/I)/(2π)` (Hz).
pub fn natural_frequency_hz(stiffness: f64, inertia: f64) -> f64 {
    (stiffness / inertia).sqrt() / (2.0 * PI)
}

/// Series spring-wing resonance (Eq A.15): `ω_r² = k/√(I² + 4Γ²θ0²) =
/// ω_n²/√(1 + 4N⁻²)`; returns ω_r (rad/s).
pub fn series_resonance_omega(
    stiffness: f64,
    inertia: f64,
    drag_coefficient: f64,
    theta0_rad: f64,
) -> f64 {
    (stiffness / (inertia * inertia + 4.0 * drag_coefficient.powi(2) * theta0_rad.powi(2)).sqrt())
        .sqrt()
}

/// Eq A.15 in terms of N: `f_r = f_n (1 + 4/N²)^(−1/4)` (Hz).
pub fn series_resonance_hz_from_n(stiffness: f64, inertia: f64, n: f64) -> f64 {
    natural_frequency_hz(stiffness, inertia) / (1.0 + 4.0 / (n * n)).powf(0.25)
}

/// Optimal series reduced stiffness `K̂ = √(1 + 4/N²)` (Eq 1.25 / A.14).
pub fn optimal_reduced_stiffness(n: f64) -> f64 {
    (1.0 + 4.0 / (n * n)).sqrt()
}

/// Parallel spring-wing efficiency at resonance `η = 1/(1 + (3π/8)γN)`
/// (Eq 1.30).
pub fn parallel_efficiency(loss_factor: f64, n: f64) -> f64 {
    1.0 / (1.0 + 3.0 * PI / 8.0 * loss_factor * n)
}

/// Eq 1.24 `Q = c1 N + c2` with the printed `c1 = 0.18`, `c2 = 1.11`.
pub fn quality_factor_eq124(n: f64) -> f64 {
    0.18 * n + 1.11
}

/// Peak aerodynamic torque `Γ θ0² (2πf)²` (§2.3.4), N m.
pub fn peak_aero_torque(drag_coefficient: f64, theta0_rad: f64, f_hz: f64) -> f64 {
    drag_coefficient * theta0_rad.powi(2) * (2.0 * PI * f_hz).powi(2)
}

/// Weis-Fogh number from peak powers, `N = 2|P_i|max/|P_a|max` (Eq B.6).
pub fn weis_fogh_from_powers(peak_inertial_power: f64, peak_aero_power: f64) -> f64 {
    2.0 * peak_inertial_power / peak_aero_power
}
