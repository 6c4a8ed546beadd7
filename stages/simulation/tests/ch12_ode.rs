//! Integrators against the closed-form forced linear oscillator (Eq 2.8–2.13).

use springwing_simulation::ode::{
    Dopri5Options, FixedMethod, Tolerances, dopri5, dopri5_uniform, fixed_step, ode3_step, rk4_step,
};
use springwing_simulation::oscillator::LinearOscillator;
use std::f64::consts::PI;

fn oscillator() -> LinearOscillator {
    // A Ch1-like case: f_n = 2 Hz, Q = 3, forced slightly off resonance,
    // steady amplitude of about 0.5 rad.
    let mut o = LinearOscillator {
        omega_n: 2.0 * PI * 2.0,
        q: 3.0,
        f_m: 1.0,
        omega: 2.0 * PI * 1.8,
        flow: 0.0,
    };
    o.f_m = o.forcing_for_amplitude(0.5);
    o
}

/// Max error of dopri5 on a uniform grid vs the exact solution.
fn dopri5_max_error(tol: Tolerances) -> (f64, usize) {
    let osc = oscillator();
    let exact = osc.solution(0.0, 0.0, 0.0);
    let mut max_err = 0.0f64;
    let stats = dopri5_uniform(
        &osc,
        0.0,
        1e-3,
        10_000,
        &[0.0, 0.0],
        &Dopri5Options::new(tol),
        |t, y| {
            let (x, _) = exact.eval(t);
            max_err = max_err.max((y[0] - x).abs());
        },
    )
    .unwrap();
    (max_err, stats.accepted)
}

#[test]
fn dopri5_thesis_tolerances_on_linear_oscillator() {
    let (err, steps) = dopri5_max_error(Tolerances::THESIS);
    eprintln!("dopri5 THESIS tolerances: max |x - exact| = {err:.3e} over 10 s ({steps} steps)");
    // ode45's error test scales by max(|y|, atol/rtol) = max(|y|, 1000), so at
    // the thesis tolerances the local error bound is effectively atol = 1e-3
    // (rtol plays no part for |y| < 1000). Observed: ~1.3e-4 rad on 0.5 rad.
    assert!(err < 5e-4, "error {err}");
}

#[test]
fn dopri5_error_decreases_with_tolerance() {
    let (e1, s1) = dopri5_max_error(Tolerances::new(1e-6, 1e-6));
    let (e2, s2) = dopri5_max_error(Tolerances::new(1e-10, 1e-10));
    eprintln!("dopri5 1e-6: {e1:.3e} ({s1} steps); 1e-10: {e2:.3e} ({s2} steps)");
    assert!(e2 < 1e-8, "{e2}");
    assert!(e2 < e1 / 100.0);
    assert!(s2 > s1);
}

#[test]
fn dopri5_step_observer_endpoint_exact() {
    let osc = oscillator();
    let exact = osc.solution(0.0, 0.1, 0.0);
    let mut last = (0.0, [0.0; 2]);
    let mut n = 0;
    dopri5(
        &osc,
        0.0,
        3.0,
        &[0.1, 0.0],
        Tolerances::new(1e-9, 1e-9),
        |t, y| {
            last = (t, [y[0], y[1]]);
            n += 1;
        },
    )
    .unwrap();
    assert_eq!(last.0, 3.0);
    let (x, v) = exact.eval(3.0);
    assert!((last.1[0] - x).abs() < 1e-7 && (last.1[1] - v).abs() < 1e-6);
    assert!(n > 10);
}

fn fixed_error(method: FixedMethod, dt: f64) -> f64 {
    let osc = oscillator();
    let exact = osc.solution(0.0, 0.0, 0.0);
    let n = (2.0 / dt).round() as usize;
    let mut err = 0.0f64;
    fixed_step(method, &osc, 0.0, dt, n, &[0.0, 0.0], |t, y| {
        err = err.max((y[0] - exact.eval(t).0).abs());
    });
    err
}

#[test]
fn fixed_step_orders_of_convergence() {
    for (m, expected) in [
        (FixedMethod::Euler, 1.0),
        (FixedMethod::Ode3, 3.0),
        (FixedMethod::Rk4, 4.0),
    ] {
        let e1 = fixed_error(m, 2e-3);
        let e2 = fixed_error(m, 1e-3);
        let order = (e1 / e2).log2();
        eprintln!("{m:?}: err(2e-3) = {e1:.3e}, err(1e-3) = {e2:.3e}, observed order {order:.3}");
        assert!((order - expected).abs() < 0.15, "{m:?}: order {order}");
    }
}

#[test]
fn step_functions_match_fixed_step() {
    let osc = oscillator();
    let f = |t: f64, y: &[f64], d: &mut [f64]| {
        use springwing_simulation::ode::System;
        osc.rhs(t, y, d)
    };
    let mut y3 = [0.0, 0.0];
    let mut y4 = [0.0, 0.0];
    for i in 0..100 {
        ode3_step(f, i as f64 * 1e-4, &mut y3, 1e-4);
        rk4_step(f, i as f64 * 1e-4, &mut y4, 1e-4);
    }
    let mut last = [0.0; 2];
    fixed_step(
        FixedMethod::Ode3,
        &osc,
        0.0,
        1e-4,
        100,
        &[0.0, 0.0],
        |_, y| last = [y[0], y[1]],
    );
    assert_eq!(last, y3);
    // Simulink ode3 vs rk4 at Δt = 1e-4: tiny difference.
    assert!((y3[0] - y4[0]).abs() < 1e-9);
}
