//! Metric checks against closed forms and the text's own numbers.

use std::f64::consts::PI;

use springwing_metrics::ch2::{
    self, SelectionConstraints, SelectionPolicy, TipSpeed, check_table_2_2, select_configurations,
    t95_from_fit, table_2_1_inertias, table_2_1_springs,
};
use springwing_metrics::damping::{compare_models, fit_loop};
use springwing_metrics::dimensionless::*;
use springwing_metrics::geometry::{
    Planform, WingGeometry, added_mass_inertia, compare_with_text, dickinson_drag_coefficient,
    drag_torque_coefficient, drag_torque_coefficient_blade_element,
};
use springwing_metrics::resonance::{
    PeakFitOptions, WidthLevel, kinematic_gain, linear_oscillator_width_q, nearest_index,
    quality_factor, resonance_peak,
};
use springwing_metrics::torques::{
    AeroWork, EfficiencyOptions, SeriesParams, WorkVariable, coulomb_part, dynamic_efficiency,
    torques, whole_cycles,
};
use springwing_signal::peaks::{PeakOptions, abs_peaks, exp_rise_fit};

fn lin_gain(f: f64, fn_: f64, q: f64) -> f64 {
    let r = f / fn_;
    1.0 / ((1.0 - r * r).powi(2) + (r / q).powi(2)).sqrt()
}

#[test]
fn q_by_width_of_linear_oscillator_gain_curve() {
    let fn_ = 2.0;
    for q in [2.0, 3.0, 5.0, 10.0] {
        let f: Vec<f64> = (0..8000).map(|i| 0.001 + i as f64 * 0.0005).collect();
        let g: Vec<f64> = f.iter().map(|&f| lin_gain(f, fn_, q)).collect();
        let pk = resonance_peak(&f, &g, &PeakFitOptions::default()).unwrap();
        let fr = fn_ * (1.0 - 1.0 / (2.0 * q * q)).sqrt();
        assert!((pk.f_r_hz - fr).abs() < 1e-6, "f_r {} vs {fr}", pk.f_r_hz);
        let gmax = q / (1.0 - 1.0 / (4.0 * q * q)).sqrt();
        assert!((pk.peak_gain - gmax).abs() < 1e-8 * gmax);
        // half power: the textbook Q (exact formula, and ≈ Q)
        let hp = quality_factor(&f, &g, &pk, WidthLevel::HalfPower).unwrap();
        let exact = linear_oscillator_width_q(q, std::f64::consts::FRAC_1_SQRT_2).unwrap();
        assert!(
            (hp.q - exact).abs() < 2e-3 * exact,
            "Q {q}: {} vs {exact}",
            hp.q
        );
        if q >= 3.0 {
            assert!(
                (hp.q - q).abs() < 1.0 / q,
                "Q {q}: half-power estimate {}",
                hp.q
            );
        }
        // half maximum as §1.3.3 writes: ≈ Q/√3 for light damping
        let hm = quality_factor(&f, &g, &pk, WidthLevel::HalfMaximum).unwrap();
        let exact = linear_oscillator_width_q(q, 0.5).unwrap();
        assert!((hm.q - exact).abs() < 2e-3 * exact);
        if q >= 5.0 {
            assert!((hm.q * 3f64.sqrt() / q - 1.0).abs() < 0.05);
        }
    }
}

#[test]
fn resonance_on_the_thesis_frequency_grid() {
    // 0.5:0.2:4.1 Hz, f_n = 2.0 Hz. For Q = 1.5 (the experiments' range) the
    // 12-point quintic finds the peak within 1 %; for a sharper Q = 3 peak it
    // is biased low by ≈ 3 % on this coarse grid.
    let f: Vec<f64> = (0..19).map(|i| 0.5 + 0.2 * i as f64).collect();
    let g3: Vec<f64> = f.iter().map(|&f| lin_gain(f, 2.0, 3.0)).collect();
    let pk3 = resonance_peak(&f, &g3, &PeakFitOptions::default()).unwrap();
    let fr3 = 2.0 * (1.0 - 1.0 / 18.0f64).sqrt();
    assert!(
        (pk3.f_r_hz - fr3).abs() < 0.04 * fr3,
        "{} vs {fr3}",
        pk3.f_r_hz
    );
    let g: Vec<f64> = f.iter().map(|&f| lin_gain(f, 2.0, 1.5)).collect();
    let pk = resonance_peak(&f, &g, &PeakFitOptions::default()).unwrap();
    let fr = 2.0 * (1.0 - 1.0 / (2.0 * 1.5 * 1.5f64)).sqrt();
    assert!((pk.f_r_hz - fr).abs() < 0.01 * fr, "{} vs {fr}", pk.f_r_hz);
    assert_eq!(pk.fitted_indices.len(), 12);
    assert!(!pk.at_fit_edge);
    assert_eq!(
        f[pk.on_resonance_index],
        f[nearest_index(&f, pk.f_r_hz).unwrap()]
    );
    assert!((f[pk.on_resonance_index] - fr).abs() <= 0.1 + 1e-12);
    assert!((kinematic_gain(0.5, 0.25) - 2.0).abs() < 1e-15);
    // a curve whose high side never falls to half maximum is flagged
    let g2: Vec<f64> = f.iter().map(|&f| lin_gain(f, 3.9, 3.0)).collect();
    let pk2 = resonance_peak(&f, &g2, &PeakFitOptions::default()).unwrap();
    assert!(quality_factor(&f, &g2, &pk2, WidthLevel::HalfMaximum).is_err());
}

/// Sinusoidal wing motion and the motor motion that produces it through the
/// series spring (no structural damping): φ = θ + (Iθ̈ + Γ|θ̇|θ̇)/k.
fn series_motion(
    p: &SeriesParams,
    theta0: f64,
    omega: f64,
    fs: f64,
    cycles: usize,
) -> [Vec<f64>; 5] {
    let n = (cycles as f64 * 2.0 * PI / omega * fs).round() as usize + 1;
    let mut out: [Vec<f64>; 5] = Default::default();
    for i in 0..n {
        let t = i as f64 / fs;
        let th = theta0 * (omega * t).sin();
        let thd = theta0 * omega * (omega * t).cos();
        let thdd = -omega * omega * th;
        let thddd = -omega * omega * thd;
        let phi = th + (p.inertia * thdd + p.drag_coefficient * thd.abs() * thd) / p.stiffness;
        let phid =
            thd + (p.inertia * thddd + 2.0 * p.drag_coefficient * thd.abs() * thdd) / p.stiffness;
        for (v, x) in out.iter_mut().zip([th, thd, thdd, phi, phid]) {
            v.push(x);
        }
    }
    out
}

#[test]
fn efficiency_is_one_at_series_resonance_with_motor_work() {
    let p = SeriesParams {
        inertia: 1.05e-3,
        drag_coefficient: 1.07e-3,
        stiffness: 0.416,
        loss_factor: 0.0,
    };
    let theta0 = 0.5;
    let fs = 20_000.0;
    let n_wf = weis_fogh_number(p.inertia, p.drag_coefficient, theta0);
    let w_r = series_resonance_omega(p.stiffness, p.inertia, p.drag_coefficient, theta0);
    assert!(
        (reduced_stiffness(p.stiffness, p.inertia, w_r) - optimal_reduced_stiffness(n_wf)).abs()
            < 1e-12
    );
    let [th, thd, thdd, phi, phid] = series_motion(&p, theta0, w_r, fs, 4);
    let t = torques(&th, &thd, &thdd, &phi, &phid, w_r, &p).unwrap();
    let motor = EfficiencyOptions {
        work_variable: WorkVariable::Motor,
        include_damping: false,
        aero: AeroWork::QuasiSteady,
    };
    let e = dynamic_efficiency(&t, &thd, &phid, fs, &motor).unwrap();
    // W_aero per cycle = (8/3) Γ θ0³ ω²
    let w_aero = 4.0 * 8.0 / 3.0 * p.drag_coefficient * theta0.powi(3) * w_r * w_r;
    assert!(
        (e.w_aero - w_aero).abs() < 1e-4 * w_aero,
        "{} vs {w_aero}",
        e.w_aero
    );
    assert!((e.eta - 1.0).abs() < 1e-4, "η at K̂ = √(1+4/N²): {}", e.eta);
    // off resonance the rectified motor work exceeds the aerodynamic work
    let [th, thd, thdd, phi, phid] = series_motion(&p, theta0, 1.3 * w_r, fs, 4);
    let t = torques(&th, &thd, &thdd, &phi, &phid, 1.3 * w_r, &p).unwrap();
    let e = dynamic_efficiency(&t, &thd, &phid, fs, &motor).unwrap();
    assert!(e.eta < 0.95, "off-resonance η {}", e.eta);
    // Eq 1.23 as printed (dθ) counts the positive inertial power too: η < 1
    let [th, thd, thdd, phi, phid] = series_motion(&p, theta0, w_r, fs, 4);
    let t = torques(&th, &thd, &thdd, &phi, &phid, w_r, &p).unwrap();
    let wing = EfficiencyOptions {
        work_variable: WorkVariable::Wing,
        include_damping: false,
        aero: AeroWork::QuasiSteady,
    };
    assert_eq!(
        EfficiencyOptions::default().work_variable,
        WorkVariable::Motor
    );
    let e = dynamic_efficiency(&t, &thd, &phid, fs, &wing).unwrap();
    // closed form ∫|cos|³ / ∫max(|cos|cos² − N sin cos, 0) = 0.71289 at N = 1.963
    assert!((n_wf - 1.9626).abs() < 1e-3);
    assert!((e.eta - 0.712_885).abs() < 2e-4, "{e:?}");
    assert!(e.w_inertial.abs() < 1e-4 * e.w_aero, "{e:?}");
    // the damping torque with γ > 0 is (k_sγ/ω)(φ̇ − θ̇)
    let pd = SeriesParams {
        loss_factor: 0.1,
        ..p
    };
    let t = torques(&th, &thd, &thdd, &phi, &phid, w_r, &pd).unwrap();
    assert!((t.damping[10] - 0.416 * 0.1 / w_r * (phid[10] - thd[10])).abs() < 1e-15);
    let r = whole_cycles(30_001, 1000.0, 2.0, 10).unwrap();
    assert_eq!(r.len(), 5001);
    assert_eq!(r.end, 30_001);
}

#[test]
fn dimensionless_closed_forms() {
    assert!((natural_frequency_hz(0.416, 10.5e-4) - 3.168).abs() < 1e-3); // Fig 1.6 check
    assert!((parallel_efficiency(0.1, 5.0) - 0.629).abs() < 1e-3); // Fig 1.9 check
    assert!((quality_factor_eq124(3.6) - 1.758).abs() < 1e-12);
    // §2.3.4 N = 1: Γθ0²(2πf)² = 0.0719 N m (printed "0.072 mNm")
    assert!((peak_aero_torque(1.07e-3, 56.2f64.to_radians(), 1.33) - 0.0719).abs() < 1e-4);
    assert!((weis_fogh_from_powers(7.8, 110.0) - 0.1418).abs() < 1e-3); // App B.2
    let w = series_resonance_omega(0.632, 0.00476, 1.07e-3, 31.8f64.to_radians());
    let n = weis_fogh_number(0.00476, 1.07e-3, 31.8f64.to_radians());
    assert!((w / (2.0 * PI) - series_resonance_hz_from_n(0.632, 0.00476, n)).abs() < 1e-12);
}

#[test]
fn geometry_reproduces_the_catalogue_checks() {
    let g = WingGeometry::chapter1();
    assert!((added_mass_inertia(&g) - 3.4649e-4).abs() < 1e-8);
    assert!((drag_torque_coefficient(&g) - 1.525e-3).abs() < 1e-6);
    assert!(
        (drag_torque_coefficient_blade_element(&g) - drag_torque_coefficient(&g)).abs() < 1e-15
    );
    let a1 = WingGeometry::appendix_a1();
    assert!((added_mass_inertia(&a1) - 3.205e-4).abs() < 1e-7);
    assert!((dickinson_drag_coefficient(0.0) - 3.3505).abs() < 1e-4);
    // a sampled constant-chord profile equals the rectangle
    let r: Vec<f64> = (0..=1000).map(|i| 0.1 * i as f64 / 1000.0).collect();
    let prof = WingGeometry {
        planform: Planform::Profile {
            r_m: r.clone(),
            chord_m: vec![0.036; r.len()],
        },
        ..WingGeometry::chapter1()
    };
    assert!((prof.r3_hat_cubed() - 0.25).abs() < 1e-6);
    assert!((drag_torque_coefficient(&prof) - drag_torque_coefficient(&g)).abs() < 1e-8);
    let d = compare_with_text(&g);
    let ia = d
        .iter()
        .find(|d| d.quantity == "added_mass_inertia")
        .unwrap();
    assert!(ia.relative_difference.abs() < 1e-3);
    let gam = d
        .iter()
        .find(|d| d.quantity == "drag_torque_coefficient")
        .unwrap();
    assert!(
        (gam.relative_difference - 0.425).abs() < 0.01,
        "Γ disagreement {}",
        gam.relative_difference
    );
}

#[test]
fn table_2_2_closed_forms_are_the_independent_checks() {
    // figures.md [check] values, computed with python from Table 2.1 and
    // Γ = 1.07e-3: θ0 = I/(ΓN) and Eq A.15 for the printed configurations
    let amp = [
        56.22, 39.89, 18.74, 19.95, 24.95, 42.48, 36.41, 31.86, 28.32, 25.49,
    ];
    let f = [
        1.330, 1.404, 2.890, 2.515, 2.049, 1.786, 1.798, 1.806, 1.812, 1.816,
    ];
    let rows = ch2::table_2_2_closed_forms(1.07e-3);
    assert_eq!(rows.len(), 10);
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(r.n, (i + 1) as f64);
        assert!(
            (r.amplitude_deg - amp[i]).abs() < 0.006,
            "N = {}: {}",
            r.n,
            r.amplitude_deg
        );
        assert!(
            (r.frequency_hz - f[i]).abs() < 6e-4,
            "N = {}: {}",
            r.n,
            r.frequency_hz
        );
    }
    // θ0 ∝ 1/Γ
    let half = ch2::table_2_2_closed_forms(2.14e-3);
    assert!((half[0].amplitude_deg - rows[0].amplitude_deg / 2.0).abs() < 1e-12);
}

#[test]
fn table_2_2_selection() {
    let c = SelectionConstraints::default();
    let ns: Vec<f64> = (1..=10).map(f64::from).collect();
    let sel = select_configurations(
        &ns,
        &table_2_1_inertias(),
        &table_2_1_springs(),
        &c,
        SelectionPolicy::MinReynoldsRangeMaxFrequency,
    );
    let checks = check_table_2_2(&sel, &c);
    for k in &checks {
        // every printed configuration survives steps 1–3
        assert!(k.printed_survives, "N = {}", k.n);
        // amplitudes reproduce θ0 = I/(ΓN) except N = 7 (36.41° vs printed 36.8°)
        assert_eq!(
            k.amplitude_matches,
            k.n != 7.0,
            "N = {} amplitude {}",
            k.n,
            k.amplitude_deg
        );
        // frequencies reproduce Eq A.15 except N = 6, 7, whose 1.45 Hz is K2 + ID
        assert_eq!(
            k.frequency_matches,
            k.n != 6.0 && k.n != 7.0,
            "N = {} f {}",
            k.n,
            k.frequency_hz
        );
        if k.n == 6.0 || k.n == 7.0 {
            assert_eq!(k.springs_matching_frequency, vec!["K2".to_string()]);
        }
    }
    let matched: Vec<f64> = checks
        .iter()
        .filter(|k| k.policy_matches)
        .map(|k| k.n)
        .collect();
    assert_eq!(matched, vec![1.0, 3.0, 4.0, 7.0, 8.0, 9.0, 10.0]);
    let w = sel.reynolds_window.unwrap();
    assert!(
        (w[0] - 5817.0).abs() < 1.0 && (w[1] - 9398.0).abs() < 1.0,
        "{w:?}"
    );
    // with the true mean tip speed 4θ0fR nothing survives for N = 1
    let c4 = SelectionConstraints {
        tip_speed: TipSpeed::FourThetaFR,
        ..c
    };
    let cands = ch2::candidates(1.0, &table_2_1_inertias(), &table_2_1_springs(), &c4);
    assert!(cands.iter().all(|c| c.excluded.is_some()));
}

#[test]
fn t95_of_a_linear_oscillator_start_up() {
    // ẍ + (ω_n/Q)ẋ + ω_n² x = ω_n² sin(ω_n t) from rest (RK4); the peaks of |x|
    // follow R(1 − e^{−λt}), λ = ω_n/(2Q), so t̂95 = −ln(0.05) Q/π strokes.
    for q in [4.0, 8.0] {
        let wn = 2.0 * PI * 1.5;
        let fs = 2000.0;
        let dt = 1.0 / fs;
        let rhs = |t: f64, x: f64, v: f64| (v, wn * wn * (wn * t).sin() - wn / q * v - wn * wn * x);
        let (mut x, mut v) = (0.0, 0.0);
        let n = (12.0 * q / 1.5 * fs) as usize;
        let mut ts = Vec::with_capacity(n);
        let mut xs = Vec::with_capacity(n);
        for i in 0..n {
            let t = i as f64 * dt;
            ts.push(t);
            xs.push(x);
            let (k1x, k1v) = rhs(t, x, v);
            let (k2x, k2v) = rhs(t + dt / 2.0, x + dt / 2.0 * k1x, v + dt / 2.0 * k1v);
            let (k3x, k3v) = rhs(t + dt / 2.0, x + dt / 2.0 * k2x, v + dt / 2.0 * k2v);
            let (k4x, k4v) = rhs(t + dt, x + dt * k3x, v + dt * k3v);
            x += dt / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
            v += dt / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
        }
        let (tp, yp) = abs_peaks(
            &ts,
            &xs,
            &PeakOptions {
                distance: Some((0.4 * fs / 1.5) as usize),
                ..Default::default()
            },
        )
        .unwrap();
        let fit = exp_rise_fit(&tp, &yp, None).unwrap();
        assert!(
            (fit.theta0.value - q).abs() < 0.02 * q,
            "R {} vs {q}",
            fit.theta0.value
        );
        let t95 = t95_from_fit(&fit, 1.5);
        let want = ch2::linear_oscillator_rise_periods(q, 0.05);
        assert!((want - 0.9536 * q).abs() < 1e-3 * q);
        assert!(
            (t95 - want).abs() < 0.05 * want,
            "Q {q}: t95 {t95} vs {want}"
        );
    }
    assert!((ch2::t95_strokes(1.0, 1.0) - 2.995_732_273_553_991).abs() < 1e-12);
}

#[test]
fn actual_n_and_crossflow() {
    let a = ch2::actual_n(7.0, 0.00476, 1.07e-3, &[36.8f64.to_radians(); 3]);
    assert!((a.values.mean - 6.926).abs() < 1e-3 && a.values.sd.abs() < 1e-12);
    let fit = |amp: f64, nrmse: f64| springwing_signal::sine_fit::SineFit {
        amplitude: amp,
        frequency_hz: 1.0,
        omega: 2.0 * PI,
        phase: 0.0,
        offset: 0.0,
        rmse: nrmse * amp,
        rmse_dfe: nrmse * amp,
        nrmse,
        r_squared: 1.0,
        n: 100,
        n_params: 4,
        evaluations: 1,
        start: springwing_signal::sine_fit::SineStart {
            frequency_hz: 1.0,
            amplitude: amp,
            phase: 0.0,
            offset: 0.0,
        },
    };
    let c = ch2::crossflow(&fit(0.5, 0.0076), &fit(0.418, 0.05));
    assert!(
        (c.relative_amplitude - 0.836).abs() < 1e-12 && (c.amplitude_change + 0.164).abs() < 1e-12
    );
}

#[test]
fn structural_damping_is_preferred_for_a_structural_spring() {
    let (k, gamma) = (0.416, 0.15);
    let mut fits = Vec::new();
    for f in [1.0, 2.0, 4.0, 7.0, 10.0] {
        let w = 2.0 * PI * f;
        let fs = 2000.0;
        let n = (3.0 / f * fs) as usize;
        let th: Vec<f64> = (0..n).map(|i| 0.3 * (w * i as f64 / fs).sin()).collect();
        let thd: Vec<f64> = (0..n)
            .map(|i| 0.3 * w * (w * i as f64 / fs).cos())
            .collect();
        let tau: Vec<f64> = th
            .iter()
            .zip(&thd)
            .map(|(a, b)| k * a + gamma * k / w * b)
            .collect();
        fits.push(fit_loop(&th, &thd, &tau, f).unwrap());
    }
    let cmp = compare_models(fits).unwrap();
    assert_eq!(cmp.preferred, "structural");
    assert!(cmp.structural.cv_percent < 1e-6 && (cmp.structural.mean - gamma).abs() < 1e-9);
    assert!(cmp.viscous.cv_percent > 50.0);
}

#[test]
fn transient_analysis_of_a_linear_oscillator_run() {
    // start from rest at resonance for 15 periods, then forcing ×1.5 for 15
    let (q, f) = (3.0, 1.4);
    let wn = 2.0 * PI * f;
    let fs = 1000.0 * f; // 1000 samples per period, as §2.3.3
    let dt = 1.0 / fs;
    let n = (30.0 * fs / f) as usize;
    let force = |t: f64| if t < 15.0 / f { 1.0 } else { 1.5 } * wn * wn * 0.1 * (wn * t).sin();
    let rhs = |t: f64, x: f64, v: f64| (v, force(t) - wn / q * v - wn * wn * x);
    let (mut x, mut v) = (0.0, 0.0);
    let mut xs = Vec::with_capacity(n);
    for i in 0..n {
        let t = i as f64 * dt;
        xs.push(x);
        let k1 = rhs(t, x, v);
        let k2 = rhs(t + dt / 2.0, x + dt / 2.0 * k1.0, v + dt / 2.0 * k1.1);
        let k3 = rhs(t + dt / 2.0, x + dt / 2.0 * k2.0, v + dt / 2.0 * k2.1);
        let k4 = rhs(t + dt, x + dt * k3.0, v + dt * k3.1);
        x += dt / 6.0 * (k1.0 + 2.0 * k2.0 + 2.0 * k3.0 + k4.0);
        v += dt / 6.0 * (k1.1 + 2.0 * k2.1 + 2.0 * k3.1 + k4.1);
    }
    let r =
        ch2::analyze_transient(&xs, fs, f, 1e-3, 1e-3, &ch2::TransientOptions::default()).unwrap();
    assert!(
        (r.start.sine.amplitude - 0.1 * q).abs() < 0.01 * 0.1 * q,
        "{:?}",
        r.start.sine
    );
    assert!((r.step.sine.amplitude - 0.15 * q).abs() < 0.01 * 0.15 * q);
    let want = ch2::linear_oscillator_rise_periods(q, 0.05);
    assert!(
        (r.start.t95_strokes - want).abs() < 0.1 * want,
        "start {} vs {want}",
        r.start.t95_strokes
    );
    assert!(
        (r.step.t95_strokes - want).abs() < 0.1 * want,
        "step {} vs {want}",
        r.step.t95_strokes
    );
    assert!((r.start.weis_fogh - 1.0 / (0.1 * q)).abs() < 0.02 / (0.1 * q));
}

#[test]
fn results_and_errors_serialize() {
    use springwing_metrics::MetricError;
    use springwing_signal::SignalError;
    for e in [
        MetricError::Signal(SignalError::NotConverged("LostPatience".into())),
        MetricError::Signal(SignalError::Saturated {
            plateau_samples: 90,
            period_samples: 500.0,
        }),
        MetricError::HalfLevelNotReached {
            side: "high-frequency",
        },
    ] {
        let s = serde_json::to_string(&e).unwrap();
        assert!(s.contains("reason"), "{s}");
    }
    let sel = select_configurations(
        &[1.0, 2.0],
        &table_2_1_inertias(),
        &table_2_1_springs(),
        &SelectionConstraints::default(),
        SelectionPolicy::MinReynoldsRangeCentre,
    );
    assert!(
        serde_json::to_string(&sel)
            .unwrap()
            .contains("reynolds_window")
    );
    let f: Vec<f64> = (0..19).map(|i| 0.5 + 0.2 * i as f64).collect();
    let g: Vec<f64> = f.iter().map(|&f| lin_gain(f, 2.0, 1.5)).collect();
    let pk = resonance_peak(&f, &g, &PeakFitOptions::default()).unwrap();
    assert!(serde_json::to_string(&pk).unwrap().contains("f_r_hz"));
}

#[test]
fn upper_half_width_q_needs_only_the_upper_crossing() {
    use springwing_metrics::resonance::quality_factor_upper;
    // A symmetric peak: twice the upper half-width is the full width.
    let f: Vec<f64> = (0..401).map(|i| 1.0 + i as f64 * 0.005).collect();
    let g: Vec<f64> = f
        .iter()
        .map(|&x| 1.0 / (1.0 + ((x - 2.0) / 0.1f64).powi(2)))
        .collect();
    let pk = resonance_peak(&f, &g, &PeakFitOptions::default()).unwrap();
    let full = quality_factor(&f, &g, &pk, WidthLevel::HalfMaximum).unwrap();
    let upper = quality_factor_upper(&f, &g, &pk, WidthLevel::HalfMaximum).unwrap();
    assert!(
        (upper - full.q).abs() < 1e-3 * full.q,
        "{upper} vs {}",
        full.q
    );
    assert!((full.q - 10.0).abs() < 0.05, "{}", full.q);
    // A series-wing-like curve that tends to 1 below resonance with a peak
    // below 2 never crosses half maximum on the low side.
    let g2: Vec<f64> = f
        .iter()
        .map(|&x| 1.0 + 0.8 / (1.0 + ((x - 2.0) / 0.1f64).powi(2)) - 0.4 * (x - 1.0))
        .map(|v: f64| v.max(0.0))
        .collect();
    let pk2 = resonance_peak(&f, &g2, &PeakFitOptions::default()).unwrap();
    assert!(quality_factor(&f, &g2, &pk2, WidthLevel::HalfMaximum).is_err());
    let q2 = quality_factor_upper(&f, &g2, &pk2, WidthLevel::HalfMaximum).unwrap();
    assert!(q2 > 0.0 && q2.is_finite());
}

/// Issue 13, Fig 1.7: the rig's real drag below the model's Γ made the
/// quasi-steady aerodynamic work exceed the motor's work (η up to 1.58).
/// A lossless spring-wing whose water takes 0.7 Γ, driven at its own
/// resonance (K̂ = √(1+4/N²) with its own N), has η = 1 exactly; analysed
/// with the model's Γ, the quasi-steady work gives η = 1/0.7, the inverse
/// dynamics (T_aero = T_motor − I θ̈) gives 1 whatever Γ the model assumes.
#[test]
fn efficiency_by_inverse_dynamics_needs_no_drag_model() {
    let model = SeriesParams {
        inertia: 1.05e-3,
        drag_coefficient: 1.07e-3,
        stiffness: 0.416,
        loss_factor: 0.0,
    };
    let rig = SeriesParams {
        drag_coefficient: 0.7 * model.drag_coefficient,
        ..model
    };
    let (theta0, fs) = (0.5, 20_000.0);
    let w_r = series_resonance_omega(rig.stiffness, rig.inertia, rig.drag_coefficient, theta0);
    let [th, thd, thdd, phi, phid] = series_motion(&rig, theta0, w_r, fs, 4);
    let t = torques(&th, &thd, &thdd, &phi, &phid, w_r, &model).unwrap();
    let qs = EfficiencyOptions {
        aero: AeroWork::QuasiSteady,
        ..Default::default()
    };
    let e_qs = dynamic_efficiency(&t, &thd, &phid, fs, &qs).unwrap();
    assert!(
        (e_qs.eta - 1.0 / 0.7).abs() < 1e-3,
        "quasi-steady η {}",
        e_qs.eta
    );
    let e = dynamic_efficiency(&t, &thd, &phid, fs, &EfficiencyOptions::default()).unwrap();
    assert!((e.eta - 1.0).abs() < 1e-4, "inverse-dynamics η {}", e.eta);
    // the aerodynamic work is the rig's own: (8/3) Γ_rig θ0³ ω² per cycle
    let w_aero = 4.0 * 8.0 / 3.0 * rig.drag_coefficient * theta0.powi(3) * w_r * w_r;
    assert!(
        (e.w_aero / w_aero - 1.0).abs() < 1e-3,
        "{} vs {w_aero}",
        e.w_aero
    );
    // off resonance, any drag: η stays below 1
    for (f, g) in [(0.6, 0.5), (1.4, 1.3), (2.0, 1.0)] {
        let r = SeriesParams {
            drag_coefficient: g * model.drag_coefficient,
            ..model
        };
        let [th, thd, thdd, phi, phid] = series_motion(&r, theta0, f * w_r, fs, 4);
        let t = torques(&th, &thd, &thdd, &phi, &phid, f * w_r, &model).unwrap();
        let e = dynamic_efficiency(&t, &thd, &phid, fs, &EfficiencyOptions::default()).unwrap();
        assert!(
            e.eta <= 1.0 + 1e-9 && e.eta > 0.0,
            "f {f} drag {g}: η {}",
            e.eta
        );
    }
}

/// Issue 13, Fig 1.7: bearing friction is counted with the water. A wing
/// moving as θ0 sin ωt against quadratic drag Γ|θ̇|θ̇ and dry friction T_c
/// (smoothed over 1e-3 rad/s) does (8/3) Γ θ0³ ω² on the water and 4 T_c θ0
/// on the bearings per cycle (closed forms). The inverse-dynamics work
/// counts both; separating the speed-independent part recovers the water's
/// alone, and T_c itself.
#[test]
fn efficiency_separates_dry_friction_from_the_water() {
    let p = SeriesParams {
        inertia: 1.05e-3,
        drag_coefficient: 1.07e-3,
        stiffness: 0.163,
        loss_factor: 0.0,
    };
    let (theta0, omega, fs, cycles, t_c) = (0.2, 2.0 * PI * 0.7, 20_000.0, 4usize, 4e-4);
    let n = (cycles as f64 * 2.0 * PI / omega * fs).round() as usize + 1;
    let (mut th, mut thd, mut thdd, mut phi) = (vec![], vec![], vec![], vec![]);
    for i in 0..n {
        let t = i as f64 / fs;
        let (x, v, a) = (
            theta0 * (omega * t).sin(),
            theta0 * omega * (omega * t).cos(),
            -omega * omega * theta0 * (omega * t).sin(),
        );
        let torque = p.inertia * a + p.drag_coefficient * v.abs() * v + t_c * (v / 1e-3).tanh();
        th.push(x);
        thd.push(v);
        thdd.push(a);
        phi.push(x + torque / p.stiffness);
    }
    let phid: Vec<f64> = (0..n)
        .map(|i| {
            let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
            (phi[b] - phi[a]) * fs / (b - a) as f64
        })
        .collect();
    let t = torques(&th, &thd, &thdd, &phi, &phid, omega, &p).unwrap();
    let fluid = cycles as f64 * 8.0 / 3.0 * p.drag_coefficient * theta0.powi(3) * omega * omega;
    let bearings = cycles as f64 * 4.0 * t_c * theta0;
    let all = EfficiencyOptions {
        aero: AeroWork::InverseDynamics,
        ..Default::default()
    };
    let e_all = dynamic_efficiency(&t, &thd, &phid, fs, &all).unwrap();
    assert!(
        (e_all.w_aero / (fluid + bearings) - 1.0).abs() < 2e-3,
        "{} vs {}",
        e_all.w_aero,
        fluid + bearings
    );
    let less = EfficiencyOptions {
        aero: AeroWork::InverseDynamicsLessFriction,
        ..Default::default()
    };
    let e = dynamic_efficiency(&t, &thd, &phid, fs, &less).unwrap();
    assert!(
        (e.w_aero / fluid - 1.0).abs() < 5e-3,
        "{} vs {fluid}",
        e.w_aero
    );
    assert!(
        (e.coulomb_torque / t_c - 1.0).abs() < 0.02,
        "{}",
        e.coulomb_torque
    );
    assert!(e_all.eta / e.eta > 1.1, "{} vs {}", e_all.eta, e.eta);
    // speed-squared and sign columns that cannot be told apart give no friction
    assert_eq!(coulomb_part(&[1.0, -1.0], &[1.0, -1.0], &[1.0, -1.0]), 0.0);
}
