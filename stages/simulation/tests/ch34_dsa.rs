//! Ch3 dSA muscle: closed forms vs numerics (Eq 3.2–3.19, App C.2).
use realfft::num_complex::Complex64;
use springwing_simulation::dsa::*;

#[test]
fn peak_time_matches_numerical_maximum_without_phase2() {
    // Eq 3.4 is exact when phase 2 is absent.
    for &(r3, kappa, k3, k4) in &[
        (628.0, 0.1, 1.0, 1.0),
        (100.0, 0.3, 1.0, 2.0),
        (2.0 * std::f64::consts::PI * 40.0, 0.05, 2.0, 1.5),
    ] {
        let mut p = DsaParams::unit_gains(r3, 5.0, kappa).without_phase2();
        p.k3 = k3;
        p.k4 = k4;
        let (t_num, f_num) = p.numerical_peak(20.0 / r3 / kappa);
        let t_star = p.peak_time();
        assert!(
            (t_num - t_star).abs() < 1e-9 * t_star.max(1.0) + 1e-9,
            "{t_num} vs {t_star}"
        );
        assert!(
            (f_num - p.peak_tension()).abs() < 1e-12,
            "{f_num} vs {}",
            p.peak_tension()
        );
        // Eq 3.5 inverts Eq 3.4
        assert!((p.r3_for_peak_time(t_star) - r3).abs() < 1e-9 * r3);
        // Eq 3.6 equals Eq 3.2
        for i in 0..20 {
            let t = i as f64 * t_star / 5.0;
            assert!((p.step_response_from_peak_time(t_star, t) - p.step_response(t)).abs() < 1e-12);
        }
    }
}

#[test]
fn fig3_3_peak_and_phase2_effect() {
    // §X.5: t* = 4.074 ms, F_max = 0.6968 (r3 = 628, κ = 0.1, K3 = K4 = 1, C = 0).
    let p = DsaParams::fig3_3();
    assert!((p.peak_time() - 4.074e-3).abs() < 1e-6);
    assert!((p.peak_tension() - 0.6968).abs() < 1e-4);
    // with phase 2 (ψ = 5, K2 = 1) the numerical peak time stays close to Eq 3.4
    let (t_num, f_num) = p.numerical_peak(0.05);
    assert!(
        (t_num - p.peak_time()).abs() / p.peak_time() < 0.01,
        "{t_num}"
    );
    assert!((f_num - p.peak_tension()).abs() < 1e-3);
    // first peak Eq 3.3
    assert!((p.first_peak() - p.step_response(0.0)).abs() < 1e-15);
}

#[test]
fn rational_form_matches_partial_fractions() {
    let mut p = DsaParams::unit_gains(300.0, 7.0, 0.15);
    p.k2 = 0.7;
    p.k3 = 1.3;
    p.k4 = 0.9;
    p.offset = 0.4;
    let (num, den) = p.rational_coefficients();
    for &w in &[1.0, 37.0, 300.0, 5000.0] {
        let s = Complex64::new(0.3 * w, w);
        let n = ((num[0] * s + num[1]) * s + num[2]) * s + num[3];
        let d = (((den[0] * s + den[1]) * s + den[2]) * s + den[3]) * s + den[4];
        let z = p.tension_laplace(s);
        assert!((n / d - z).norm() < 1e-12 * z.norm());
    }
}

#[test]
fn eq3_14_and_simplified_forms() {
    // Eq 3.14 (K2 = K3 = K4 = 1, C = 0) vs the partial fractions.
    let (r3, psi, k) = (150.0, 6.0, 0.2);
    let p = DsaParams::unit_gains(r3, psi, k);
    let s = Complex64::new(10.0, 420.0);
    let num = s * s + 2.0 * r3 * s + (k - k * psi + psi) * r3 * r3;
    let den = s * s * s
        + (1.0 + psi + k) * r3 * s * s
        + (psi + psi * k + k) * r3 * r3 * s
        + psi * k * r3.powi(3);
    assert!((num / den - p.tension_laplace(s)).norm() < 1e-12 * (num / den).norm());
    // Eq 3.15 equals G(s) without phase 2
    let q = p.without_phase2();
    let sd = SimplifiedDsa {
        mu: 1.0,
        r3,
        kappa: k,
    };
    assert!((sd.g(s) - q.g(s)).norm() < 1e-14);
    // DC gain and the kernel area
    assert!((sd.g(Complex64::new(1e-9, 0.0)).re - sd.dc_gain()).abs() < 1e-9);
    assert!((sd.area() - (1.0 - k) / (k * r3)).abs() < 1e-15);
    assert!((sd.g_normalized(Complex64::new(0.0, 0.0)).re + 1.0).abs() < 1e-12);
    assert!((sd.cutoff() - r3 * k.sqrt()).abs() < 1e-12);
}

#[test]
fn nyquist_zero_crossings_fig3_4() {
    // §Fig 3.4 [check]: zeros of the loss modulus at ω/r3 = 0.370 and 2.024.
    let r3 = 2.0 * std::f64::consts::PI * 100.0;
    let p = DsaParams::unit_gains(r3, 5.0, 0.1);
    let z = p.loss_zero_crossings(
        2.0 * std::f64::consts::PI,
        2.0 * std::f64::consts::PI * 1000.0,
    );
    assert_eq!(z.len(), 2, "{z:?}");
    assert!((z[0] / r3 - 0.370).abs() < 1e-3, "{}", z[0] / r3);
    assert!((z[1] / r3 - 2.024).abs() < 1e-3, "{}", z[1] / r3);
    // K2 = 0: single crossing at √κ r3
    let z0 = p.without_phase2().loss_zero_crossings(1.0, 1e6);
    assert_eq!(z0.len(), 1);
    assert!((z0[0] / r3 - 0.1f64.sqrt()).abs() < 1e-6);
    // maxima of work and power (Fig 3.5 [check]: 0.895 and 1.163)
    assert!((p.max_work_frequency(0.1 * r3, 10.0 * r3) / r3 - 0.895).abs() < 2e-3);
    assert!((p.max_power_frequency(0.1 * r3, 10.0 * r3) / r3 - 1.163).abs() < 2e-3);
}

#[test]
fn work_per_cycle_matches_time_domain_integral() {
    // Drive the strain sinusoidally and integrate W = ∫ f_dSA v dt over one
    // steady cycle with f_dSA = −g * v (Eq 3.9), g = step response.
    let p = DsaParams::unit_gains(200.0, 5.0, 0.1);
    let w = 180.0;
    let x = 0.01;
    let per = 2.0 * std::f64::consts::PI / w;
    let dt = per / 2000.0;
    // steady-state force from the modulus: tension = Re(E* x e^{iωt}·(-i)) for x sin ωt
    let e = p.dynamic_modulus(w);
    let mut wsum = 0.0;
    for i in 0..2000 {
        let t = (i as f64 + 0.5) * dt;
        let tension = x * (e.re * (w * t).sin() + e.im * (w * t).cos());
        let v = x * w * (w * t).cos();
        wsum += -tension * v * dt;
    }
    let wpc = p.work_per_cycle(w, x, 1.0);
    assert!(
        (wsum - wpc).abs() < 1e-6 * wpc.abs().max(1e-12),
        "{wsum} {wpc}"
    );
    assert!((p.cycle_power(w, x, 1.0) - wpc * w / (2.0 * std::f64::consts::PI)).abs() < 1e-15);
}

#[test]
fn maxwell_model_reproduces_fit_function() {
    let m = MaxwellModel {
        e_o: 3.0,
        e2: 2.0,
        eta2: 0.002,
        e3: 1.5,
        eta3: 0.01,
        e4: 1.2,
        eta4: 0.1,
        area: 0.5,
        eps0: 0.01,
    };
    let p = m.to_dsa();
    for i in 0..50 {
        let t = i as f64 * 0.004;
        let sig = m.stress_step(t) * m.area;
        assert!((sig - p.step_response(t)).abs() < 1e-12, "t = {t}");
    }
    // modulus: stress per strain × A ε0 equals tension modulus of the fit
    for &w in &[5.0, 150.0, 2000.0] {
        let a = m.modulus(w) * (m.area * m.eps0);
        let b = p.dynamic_modulus(w);
        assert!((a - b).norm() < 1e-12 * b.norm());
    }
}
