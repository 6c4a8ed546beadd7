use super::*;
use crate::{Profile, load_protocol};

fn protocol() -> Protocol {
    let f = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../data/protocols/moth_ergometer.toml");
    load_protocol(&f, Profile::Quick).unwrap()
}

fn mean_moth(p: &Protocol) -> Moth {
    Moth {
        length: p.param("length_mean").unwrap(),
        csa: p.param("csa_mean").unwrap(),
        stress: p.param("tetanic_stress_mean").unwrap(),
        stretch_sensitivity: p.param("stretch_sensitivity").unwrap(),
        kinetics: 1.0,
    }
}

/// Phases of a force record after a step stretch ending at index `e`,
/// released at index `r`: (phase-1 peak, phase-2 minimum index, phase-3
/// peak index, level at the end of the hold).
fn phases(f: &[f64], s: usize, e: usize, r: usize, win: usize) -> (f64, usize, usize, f64) {
    let p1 = f[s..e + win / 4].iter().cloned().fold(f64::MIN, f64::max);
    let imin = (e..e + win).min_by(|&a, &b| f[a].total_cmp(&f[b])).unwrap();
    let ipk = (imin..r).max_by(|&a, &b| f[a].total_cmp(&f[b])).unwrap();
    (p1, imin, ipk, f[r - 1])
}

#[test]
fn step_stretch_shows_the_four_phases() {
    let p = protocol();
    let d: ErgoDesign = p.design().unwrap();
    let h = 1e-4;
    let tr = model_trace(&p, &d, &mean_moth(&p), h).unwrap();
    let idx = |t: f64| (t / h).round() as usize;
    let [t_s, t_h, t_r, _, _] = tr.marks;
    let (s, e, r) = (idx(t_s), idx(t_h), idx(t_r));
    let total: Vec<f64> = tr
        .active
        .iter()
        .zip(&tr.passive)
        .map(|(a, b)| a + b)
        .collect();
    let plateau = total[idx(t_s - 0.02)..s].iter().sum::<f64>() / (s - idx(t_s - 0.02)) as f64;
    for (name, f) in [("total", &total), ("active", &tr.active)] {
        // the minimum is searched in the 20 ms after the end of the stretch
        let (p1, imin, ipk, end) = phases(f, s, e, r, idx(0.02));
        println!(
            "{name}: plateau {plateau:.4} N, phase 1 {p1:.4}, minimum {:.4} at {:.1} ms, peak {:.4} at {:.1} ms, end of hold {end:.4}",
            f[imin],
            (imin - e) as f64 * h * 1e3,
            f[ipk],
            (ipk - e) as f64 * h * 1e3
        );
        // phase 1: force rises with the stretch above what follows
        assert!(p1 > f[imin] && p1 > plateau, "{name}: phase 1");
        // phase 2: a fall to an interior local minimum (not the window's end)
        assert!(imin > e && imin < e + idx(0.02) - 1, "{name}: phase 2");
        // phase 3: a later maximum above the minimum, clearly after it
        assert!(
            f[ipk] > f[imin] && ipk > imin + idx(0.002),
            "{name}: phase 3"
        );
        // phase 4: the force declines again during the hold
        assert!(end < f[ipk], "{name}: phase 4");
    }
    // the delayed rise is the recruitment: the strongly bound fraction
    // keeps rising after the end of the stretch and peaks during the hold
    let b = &tr.bound;
    let ib = (e..r).max_by(|&x, &y| b[x].total_cmp(&b[y])).unwrap();
    assert!(ib > e + idx(0.005) && ib < r - 1 && b[r - 1] < b[ib]);
}

#[test]
fn without_stretch_sensitivity_there_is_no_delayed_rise() {
    let p = protocol();
    let d: ErgoDesign = p.design().unwrap();
    let h = 1e-4;
    let moth = Moth {
        stretch_sensitivity: 1e9,
        ..mean_moth(&p)
    };
    let tr = model_trace(&p, &d, &moth, h).unwrap();
    let idx = |t: f64| (t / h).round() as usize;
    let (e, r) = (idx(tr.marks[1]), idx(tr.marks[2]));
    // the bound fraction stays at its calcium level (no recruitment) ...
    let b0 = tr.bound[idx(tr.marks[0]) - 1];
    assert!(tr.bound[e..r].iter().all(|&v| (v - b0).abs() < 1e-3 * b0));
    // ... and after the phase-2 transient the force only declines
    let a = &tr.active;
    let start = e + idx(0.01);
    assert!((start..r).all(|i| a[i] <= a[start] + 1e-9 * a[start]));
}

#[test]
fn no_delayed_shortening_deactivation() {
    let p = protocol();
    let d: ErgoDesign = p.design().unwrap();
    let h = 1e-4;
    let tr = model_trace(&p, &d, &mean_moth(&p), h).unwrap();
    let idx = |t: f64| (t / h).round() as usize;
    let [t_s, _, _, t_e, off] = tr.marks;
    // calcium level: the lowest point of the stimulation ripple before the stretch
    let b0 = tr.bound[idx(t_s - 0.02)..idx(t_s)]
        .iter()
        .cloned()
        .fold(f64::MAX, f64::min);
    // after the release the tether is slack: the bound fraction returns
    // to its calcium level from above and never drops below it
    let low = tr.bound[idx(t_e)..idx(off)]
        .iter()
        .cloned()
        .fold(f64::MAX, f64::min);
    assert!(low >= b0 * (1.0 - 1e-4), "{low} vs {b0}");
}

#[test]
fn the_truths_hold_ends_before_the_release_reaches_its_period_mean() {
    let p = protocol();
    let d: ErgoDesign = p.design().unwrap();
    let m = nominal(&p).unwrap();
    let t = dsa_truth(&p, &d, &m).unwrap();
    let tl = Timeline::new(&d);
    // the last sample of the hold, plus half the averaging period, is
    // still before the release command
    let last = tl.t_h + t.t_min_s + t.hold.0.last().unwrap();
    assert!(
        last + 0.5 / d.stim_hz <= tl.t_r + 1e-9,
        "{last} vs {}",
        tl.t_r
    );
}

#[test]
fn nominal_dsa_truth_is_a_delayed_rise() {
    let p = protocol();
    let d: ErgoDesign = p.design().unwrap();
    let m = nominal(&p).unwrap();
    let t = dsa_truth(&p, &d, &m).unwrap();
    let k = best_phase34(&t.hold.0, &t.hold.1);
    println!(
        "tetanus {:.1} kPa, F_a {:.2} kPa, t_min {:.2} ms, delay {:.2} ms, kernel {k:?}",
        t.tetanus_pa / 1e3,
        t.f_a_pa / 1e3,
        t.t_min_s * 1e3,
        t.delay_s * 1e3
    );
    assert!(t.f_a_pa > 0.0 && t.delay_s > t.t_min_s);
}

#[test]
fn more_anchorage_creep_means_more_phase_four_decay() {
    // the calibration fits the creep share on kappa: that only works if
    // the share is what sets the decay of the recruited force against
    // its rise (kappa = r4/r3 of the response's own phase-3-4 form)
    let p = protocol();
    let at = |frac: f64| {
        let mut q = p.clone();
        q.twin.get_mut("tether_creep_fraction").unwrap().value = frac;
        observe(&q, "kappa").unwrap().unwrap()
    };
    let k: Vec<f64> = [0.0, 0.3, 0.6].iter().map(|&f| at(f)).collect();
    println!("kappa at creep share 0, 0.3, 0.6 (uncalibrated rates): {k:?}");
    assert!(k[0] < k[1] && k[1] < k[2], "{k:?}");
    // the observable is the truth the twin writes for the nominal individual
    let d: ErgoDesign = p.design().unwrap();
    let m = nominal(&p).unwrap();
    let truth = truths(&p, &d, &m, "nominal").unwrap();
    let tk = truth.iter().find(|t| t.quantity == "kappa").unwrap().value;
    assert_eq!(tk, observe(&p, "kappa").unwrap().unwrap());
    assert!(observe(&p, "no_such_quantity").unwrap().is_none());
}
