//! Checks against independent numpy computations (`fixtures/make_fixtures.py`).

use serde_json::Value;
use springwing_metrics::ch2::{
    SelectionConstraints, candidates, table_2_1_inertias, table_2_1_springs,
};
use springwing_metrics::resonance::{PeakFitOptions, WidthLevel, quality_factor, resonance_peak};
use springwing_metrics::torques::{
    AeroWork, EfficiencyOptions, SeriesParams, WorkVariable, dynamic_efficiency, torques,
};

fn load() -> Value {
    let p = format!("{}/fixtures/metrics.json", env!("CARGO_MANIFEST_DIR"));
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

fn v(x: &Value) -> Vec<f64> {
    x.as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect()
}

fn f(x: &Value) -> f64 {
    x.as_f64().unwrap()
}

#[test]
fn resonance_and_q_match_numpy() {
    let j = load();
    let r = &j["resonance"];
    let (fr, g) = (v(&r["freqs"]), v(&r["gains"]));
    let pk = resonance_peak(&fr, &g, &PeakFitOptions::default()).unwrap();
    let idx: Vec<u64> = pk.fitted_indices.iter().map(|&i| i as u64).collect();
    let want: Vec<u64> = r["fitted_indices"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap())
        .collect();
    assert_eq!(idx, want);
    // numpy's argmax is on a 2e6-point grid (spacing ~1e-6 Hz)
    assert!(
        (pk.f_r_hz - f(&r["f_r"])).abs() < 5e-6,
        "{} vs {}",
        pk.f_r_hz,
        r["f_r"]
    );
    assert!((pk.peak_gain - f(&r["peak_gain"])).abs() < 1e-9);
    let hm = quality_factor(&fr, &g, &pk, WidthLevel::HalfMaximum).unwrap();
    assert!((hm.q - f(&r["q_half_max"])).abs() < 1e-5);
    let hp = quality_factor(&fr, &g, &pk, WidthLevel::HalfPower).unwrap();
    assert!((hp.q - f(&r["q_half_power"])).abs() < 1e-5);
}

#[test]
fn table_2_2_candidates_match_numpy() {
    let j = load();
    let c = SelectionConstraints::default();
    let (inertias, springs) = (table_2_1_inertias(), table_2_1_springs());
    let want = j["table_2_2_candidates"].as_array().unwrap();
    let mut k = 0;
    for n in 1..=10 {
        for cand in candidates(n as f64, &inertias, &springs, &c) {
            let w = &want[k];
            assert_eq!(cand.inertia, w["inertia"].as_str().unwrap());
            assert_eq!(cand.spring, w["spring"].as_str().unwrap());
            assert!((cand.amplitude_deg - f(&w["amplitude_deg"])).abs() < 1e-10);
            assert!((cand.f_r_hz - f(&w["f_r"])).abs() < 1e-12);
            assert!((cand.reynolds - f(&w["reynolds"])).abs() < 1e-7);
            k += 1;
        }
    }
    assert_eq!(k, want.len());
}

#[test]
fn efficiency_matches_numpy_trapezoid() {
    let j = load();
    let e = &j["efficiency"];
    let p = SeriesParams {
        inertia: f(&e["inertia"]),
        drag_coefficient: f(&e["drag"]),
        stiffness: f(&e["stiffness"]),
        loss_factor: f(&e["loss_factor"]),
    };
    let (th, thd, thdd, ph, phd) = (
        v(&e["theta"]),
        v(&e["theta_dot"]),
        v(&e["theta_ddot"]),
        v(&e["phi"]),
        v(&e["phi_dot"]),
    );
    let t = torques(&th, &thd, &thdd, &ph, &phd, f(&e["omega"]), &p).unwrap();
    let fs = f(&e["fs"]);
    let run = |work_variable, include_damping| {
        dynamic_efficiency(
            &t,
            &thd,
            &phd,
            fs,
            &EfficiencyOptions {
                work_variable,
                include_damping,
                aero: AeroWork::QuasiSteady,
            },
        )
        .unwrap()
    };
    let m = run(WorkVariable::Motor, false);
    assert!((m.w_aero - f(&e["w_aero"])).abs() < 1e-12);
    assert!((m.w_total - f(&e["w_total_motor"])).abs() < 1e-12);
    let w = run(WorkVariable::Wing, false);
    assert!((w.w_total - f(&e["w_total_wing"])).abs() < 1e-12);
    let d = run(WorkVariable::Motor, true);
    assert!((d.w_total - f(&e["w_total_motor_damped"])).abs() < 1e-12);
}
