//! Closed-form and synthetic-signal checks.

use std::f64::consts::PI;

use springwing_signal::SignalError;
use springwing_signal::butterworth::{FilterKind, butter, butter_sos};
use springwing_signal::fits::{linear_fit, polyfit};
use springwing_signal::peaks::{PeakOptions, abs_peaks, exp_rise_fit};
use springwing_signal::pipeline::{KinematicsOptions, kinematics};
use springwing_signal::sine_fit::{
    SaturationCheck, SineFitOptions, relative_phase, sine_fit, sine_fit_uniform,
};

/// Deterministic Gaussian noise (xorshift + Box–Muller).
struct Noise(u64);
impl Noise {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn gauss(&mut self) -> f64 {
        let u1 = self.uniform().max(1e-300);
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (2.0 * PI * u2).cos()
    }
}

#[test]
fn butterworth_half_power_at_cutoff() {
    for order in 1..=8 {
        for (fc, fs) in [(10.0, 1000.0), (3.0, 100.0), (200.0, 1000.0)] {
            for kind in [FilterKind::LowPass, FilterKind::HighPass] {
                let sos = butter_sos(order, fc, fs, kind).unwrap();
                let m = sos.response(fc, fs).norm();
                assert!(
                    (m - 0.5f64.sqrt()).abs() < 1e-10,
                    "order {order} {kind:?} {fc}/{fs}: {m}"
                );
                // b/a form: conditioning degrades with order and fc/fs
                if order <= 5 {
                    let tf = butter(order, fc, fs, kind).unwrap();
                    let m = tf.magnitude(fc, fs);
                    assert!(
                        (m - 0.5f64.sqrt()).abs() < 1e-6,
                        "b/a order {order} {kind:?} {fc}/{fs}: {m}"
                    );
                }
            }
            let lp = butter_sos(order, fc, fs, FilterKind::LowPass).unwrap();
            assert!((lp.response(0.0, fs).norm() - 1.0).abs() < 1e-12);
            assert!(lp.response(fs / 2.0, fs).norm() < 1e-12);
        }
    }
    assert!(butter(5, 600.0, 1000.0, FilterKind::LowPass).is_err());
    assert!(butter(0, 10.0, 1000.0, FilterKind::LowPass).is_err());
}

#[test]
fn sine_fit_recovers_parameters_under_noise() {
    let mut noise = Noise(0x5eed_1234);
    for &(a, f, psi, c, sigma) in &[
        (0.5, 1.3, 0.4, 0.0, 0.01),
        (1.1, 3.7, -2.9, 0.2, 0.05),
        (0.17, 0.5, 1.5, -0.03, 0.005),
        (0.9, 2.05, 3.1, 0.0, 0.1),
    ] {
        let fs = 1000.0;
        let n = (10.0 * fs) as usize;
        let y: Vec<f64> = (0..n)
            .map(|i| {
                let t = i as f64 / fs;
                a * (2.0 * PI * f * t + psi).sin() + c + sigma * noise.gauss()
            })
            .collect();
        let fit = sine_fit_uniform(&y, fs, 0.0, &SineFitOptions::default()).unwrap();
        // standard errors ~ σ√(2/n); allow 6σ
        let se_a = sigma * (2.0 / n as f64).sqrt();
        assert!((fit.amplitude - a).abs() < 6.0 * se_a + 1e-12, "A {fit:?}");
        assert!((fit.frequency_hz - f).abs() < 1e-3, "f {fit:?}");
        let dpsi = springwing_signal::sine_fit::wrap_phase(fit.phase - psi);
        assert!(dpsi.abs() < 0.01, "ψ {fit:?}");
        assert!(
            (fit.offset - c).abs() < 6.0 * sigma / (n as f64).sqrt(),
            "c {fit:?}"
        );
        assert!(
            (fit.rmse - sigma).abs() < 0.05 * sigma,
            "rmse {} vs σ {sigma}",
            fit.rmse
        );
        assert!((fit.nrmse - sigma / a).abs() < 0.05 * sigma / a);
        assert!(fit.r_squared > 0.9);
    }
}

#[test]
fn sine_fit_fixed_phase_and_relative_phase() {
    let fs = 500.0;
    let t: Vec<f64> = (0..3000).map(|i| i as f64 / fs).collect();
    let motor: Vec<f64> = t
        .iter()
        .map(|t| 0.54 * (2.0 * PI * 2.1 * t).sin())
        .collect();
    let wing: Vec<f64> = t
        .iter()
        .map(|t| 0.8 * (2.0 * PI * 2.1 * t - 1.2).sin())
        .collect();
    let eq113 = SineFitOptions {
        fixed_phase: Some(0.0),
        fit_offset: false,
        ..Default::default()
    };
    let m = sine_fit(&t, &motor, &eq113).unwrap();
    assert!((m.amplitude - 0.54).abs() < 1e-9 && m.phase.abs() < 1e-12 && m.n_params == 2);
    let m_free = sine_fit(&t, &motor, &SineFitOptions::default()).unwrap();
    let w = sine_fit(&t, &wing, &SineFitOptions::default()).unwrap();
    assert!((relative_phase(&w, &m_free) + 1.2).abs() < 1e-8);
    assert!((w.amplitude / m.amplitude - 0.8 / 0.54).abs() < 1e-8);
    let fixed_f = SineFitOptions {
        fixed_frequency_hz: Some(2.1),
        ..Default::default()
    };
    let w2 = sine_fit(&t, &wing, &fixed_f).unwrap();
    assert!((w2.frequency_hz - 2.1).abs() < 1e-15 && (w2.amplitude - 0.8).abs() < 1e-9);
}

#[test]
fn sine_fit_flags_bad_input() {
    let fs = 1000.0;
    let sine = |n: usize, f: f64| -> Vec<f64> {
        (0..n)
            .map(|i| (2.0 * PI * f * i as f64 / fs).sin())
            .collect()
    };
    let o = SineFitOptions::default();
    assert!(matches!(
        sine_fit_uniform(&sine(8, 2.0), fs, 0.0, &o),
        Err(SignalError::TooShort { .. })
    ));
    // half a period only
    assert!(matches!(
        sine_fit_uniform(&sine(200, 1.0), fs, 0.0, &o),
        Err(SignalError::TooFewPeriods { .. }) | Err(SignalError::Saturated { .. })
    ));
    // clipped at ±0.6: long flat tops
    let clipped: Vec<f64> = sine(5000, 2.0).iter().map(|v| v.clamp(-0.6, 0.6)).collect();
    assert!(matches!(
        sine_fit_uniform(&clipped, fs, 0.0, &o),
        Err(SignalError::Saturated { .. })
    ));
    // the same sine unclipped but quantised to 4096 counts/rev passes
    let q = 2.0 * PI / 4096.0;
    let quant: Vec<f64> = sine(5000, 2.0)
        .iter()
        .map(|v| (0.3 * v / q).round() * q)
        .collect();
    assert!(sine_fit_uniform(&quant, fs, 0.0, &o).is_ok());
    let loose = SineFitOptions {
        saturation: Some(SaturationCheck {
            max_plateau_fraction: 0.5,
            tolerance: 0.0,
        }),
        ..Default::default()
    };
    assert!(sine_fit_uniform(&clipped, fs, 0.0, &loose).is_ok());
    assert!(matches!(
        sine_fit_uniform(&[1.0; 100], fs, 0.0, &o),
        Err(SignalError::NoOscillation)
    ));
    let band = SineFitOptions {
        frequency_band_hz: Some((0.1, 10.0)),
        ..Default::default()
    };
    assert!(matches!(
        sine_fit_uniform(&sine(5000, 15.0), fs, 0.0, &band),
        Err(SignalError::OutOfBand { .. })
    ));
    let mut nan = sine(500, 3.0);
    nan[7] = f64::NAN;
    assert!(matches!(
        sine_fit_uniform(&nan, fs, 0.0, &o),
        Err(SignalError::NonFinite)
    ));
}

#[test]
fn kinematics_chain_differentiates_a_sine() {
    // irregular timestamps around 1 kHz, 30 s, 2 Hz sine of 0.5 rad
    let mut noise = Noise(42);
    let mut t = Vec::new();
    let mut tt = 0.0;
    while tt < 30.0 {
        t.push(tt);
        tt += 1e-3 * (1.0 + 0.2 * (noise.uniform() - 0.5));
    }
    let w = 2.0 * PI * 2.0;
    let x: Vec<f64> = t.iter().map(|t| 0.5 * (w * t).sin()).collect();
    let k = kinematics(&t, &x, &KinematicsOptions::default()).unwrap();
    let n = k.position.len();
    // away from the ends (filter and one-sided differences)
    for i in (2000..n - 2000).step_by(97) {
        let ti = k.t0 + i as f64 / k.fs;
        assert!((k.position[i] - 0.5 * (w * ti).sin()).abs() < 1e-4);
        assert!((k.velocity[i] - 0.5 * w * (w * ti).cos()).abs() < 2e-3 * 0.5 * w);
        assert!((k.acceleration[i] + 0.5 * w * w * (w * ti).sin()).abs() < 2e-3 * 0.5 * w * w);
    }
}

#[test]
fn exponential_envelope_of_a_linear_oscillator_start_up() {
    // x(t) = θ0 (1 − e^{−λt}) sin(ωt): peaks of |x| lie on the envelope
    let (th0, lam, f) = (0.7, 1.3, 1.5);
    let fs = 1000.0;
    let t: Vec<f64> = (0..10_000).map(|i| i as f64 / fs).collect();
    let x: Vec<f64> = t
        .iter()
        .map(|&t| th0 * (1.0 - (-lam * t).exp()) * (2.0 * PI * f * t).sin())
        .collect();
    let (tp, yp) = abs_peaks(
        &t,
        &x,
        &PeakOptions {
            distance: Some((0.5 * fs / f * 0.8) as usize),
            ..Default::default()
        },
    )
    .unwrap();
    assert!(tp.len() > 20);
    let fit = exp_rise_fit(&tp, &yp, None).unwrap();
    // peaks of (1 − e^{−λt}) sin ωt sit slightly off the envelope: 1 % tolerance
    assert!((fit.theta0.value - th0).abs() < 0.01 * th0, "{fit:?}");
    assert!((fit.lambda.value - lam).abs() < 0.02 * lam, "{fit:?}");
    let fixed = exp_rise_fit(&tp, &yp, Some(th0)).unwrap();
    assert!((fixed.lambda.value - lam).abs() < 0.02 * lam);
    // t95 = −ln(0.05)/λ
    assert!((fixed.time_to_fraction(0.95) - (-(0.05f64).ln() / fixed.lambda.value)).abs() < 1e-12);
}

#[test]
fn regression_closed_forms() {
    let x: Vec<f64> = (0..10).map(|i| i as f64).collect();
    let y: Vec<f64> = x.iter().map(|x| 2.0 * x - 1.0).collect();
    let l = linear_fit(&x, &y).unwrap();
    assert!((l.slope.value - 2.0).abs() < 1e-12 && (l.intercept.value + 1.0).abs() < 1e-12);
    assert!((l.gof.r_squared - 1.0).abs() < 1e-12 && l.slope.se < 1e-10);
    // polynomial max of −(x − 1.7)² + 3 found by argmax
    let xs: Vec<f64> = (0..12).map(|i| 1.0 + 0.2 * i as f64).collect();
    let ys: Vec<f64> = xs.iter().map(|x| -(x - 1.7f64).powi(2) + 3.0).collect();
    let p = polyfit(&xs, &ys, 5).unwrap();
    let (xm, ym) = p.poly.argmax(xs[0], xs[11]);
    assert!((xm - 1.7).abs() < 1e-7 && (ym - 3.0).abs() < 1e-10);
    let d = p.poly.derivative();
    assert!(d.eval(1.7).abs() < 1e-8);
}
