//! Physical behaviour of the torque-controlled roboflapper twin in the Ch3
//! collision and inertia-change experiments and the Ch4 calibration and
//! entrainment (E3.2, E3.3, E4.3, E4.4).
use std::path::{Path, PathBuf};

use springwing_ingest::{RawData, RawTrial, counts_to_rad};
use springwing_lab::rng::Rng;
use springwing_lab::twins::torque::{self, Controller, Run};
use springwing_lab::*;

fn protocols() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/protocols")
}

fn load(name: &str, prof: Profile) -> Protocol {
    load_protocol(&protocols().join(name), prof).unwrap()
}

/// Time (s), wing angle (rad) and torque command (N m) of a trial.
fn series(raw: &RawTrial) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let enc = raw
        .channels
        .iter()
        .find(|c| c.topic == "/roboflapper/wing_encoder")
        .unwrap();
    let RawData::Encoder {
        counts,
        counts_per_rev,
    } = &enc.data
    else {
        panic!("encoder channel")
    };
    let tq = raw
        .channels
        .iter()
        .find(|c| c.topic == "/roboflapper/torque_command")
        .unwrap();
    let RawData::Scalar { values, .. } = &tq.data else {
        panic!("torque channel")
    };
    (
        enc.time_ns.iter().map(|&v| v as f64 * 1e-9).collect(),
        counts
            .iter()
            .map(|&c| counts_to_rad(c, *counts_per_rev))
            .collect(),
        values.iter().map(|&v| v as f64).collect(),
    )
}

fn range(v: &[f64]) -> f64 {
    let (lo, hi) = v.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |a, &x| {
        (a.0.min(x), a.1.max(x))
    });
    hi - lo
}

fn window<'a>(t: &[f64], v: &'a [f64], a: f64, b: f64) -> &'a [f64] {
    let i0 = t.partition_point(|&x| x < a);
    let i1 = t.partition_point(|&x| x < b);
    &v[i0..i1]
}

/// Mean-crossing frequency and mean peak-to-peak amplitude over [a, b).
fn freq_pp(t: &[f64], x: &[f64], a: f64, b: f64) -> (f64, f64) {
    let i0 = t.partition_point(|&v| v < a);
    let i1 = t.partition_point(|&v| v < b);
    let (t, x) = (&t[i0..i1], &x[i0..i1]);
    let m = x.iter().sum::<f64>() / x.len() as f64;
    let h = 0.5f64.to_radians();
    let mut ups = Vec::new();
    let mut armed = false;
    for i in 1..x.len() {
        if x[i] < m - h {
            armed = true;
        }
        if armed && x[i - 1] < m && x[i] >= m {
            ups.push(i);
            armed = false;
        }
    }
    if ups.len() < 3 {
        return (f64::NAN, range(x));
    }
    let n = ups.len() - 1;
    let f = n as f64 / (t[ups[n]] - t[ups[0]]);
    let pp = ups.windows(2).map(|w| range(&x[w[0]..w[1]])).sum::<f64>() / n as f64;
    (f, pp)
}

fn meta(t: &TrialPlan, k: &str) -> f64 {
    t.metadata[k].parse().unwrap()
}

/// The dSA wing stops within one period of meeting the block and its command
/// falls to zero; the synchronous actuator keeps pushing on the held wing;
/// after the block is removed the dSA wing returns to the same limit cycle.
#[test]
fn dsa_wing_stops_at_the_obstacle_and_restarts_sync_keeps_pushing() {
    let p = load("ch3_collision.toml", Profile::Full);
    for seed in [1u64, 7, 20230601] {
        for t in plan(&p).unwrap() {
            let raw = run_trial(&p, &t, seed).unwrap();
            let (tt, x, cmd) = series(&raw);
            let (ins, rem) = (meta(&t, "obstacle_insert_s"), meta(&t, "obstacle_remove_s"));
            let ob = meta(&t, "obstacle_angle_deg").to_radians();
            let (f0, pp0) = freq_pp(&tt, &x, ins - 4.0, ins);
            let cmd0 = range(window(&tt, &cmd, ins - 4.0, ins));
            let period = 1.0 / f0;
            // contact: the post, past the block, comes back to it
            let i_past = (tt.partition_point(|&v| v < ins)..tt.len())
                .find(|&i| x[i] > ob + 1f64.to_radians())
                .unwrap();
            let i_c = (i_past..tt.len())
                .find(|&i| x[i] < ob + 0.5f64.to_radians())
                .unwrap();
            let t_c = tt[i_c];
            assert!(t_c < ins + 1.5 * period, "{}: contact at {t_c}", t.id);
            let held = window(&tt, &x, t_c + period, rem);
            let moved = range(held);
            let cmd_held = range(window(&tt, &cmd, t_c + period, rem));
            println!(
                "seed {seed} {}: before {:.1} deg pp at {f0:.2} Hz, contact {:.3} s after insertion, \
                 range over [t_c + T, removal] {:.2} deg, command range {cmd0:.3} -> {cmd_held:.3} N m",
                t.id,
                pp0.to_degrees(),
                t_c - ins,
                moved.to_degrees()
            );
            match t.metadata["controller"].as_str() {
                "dsa" => {
                    assert!(moved < 0.05 * pp0, "{}: still moving {moved}", t.id);
                    assert!(
                        (held[0] - ob).abs() < 2f64.to_radians(),
                        "held at the block"
                    );
                    assert!(cmd_held < 0.05 * cmd0, "{}: dSA command {cmd_held}", t.id);
                    let (f1, pp1) = freq_pp(&tt, &x, rem + 4.0, rem + 8.0);
                    println!(
                        "   after removal: {:.1} deg pp at {f1:.2} Hz",
                        pp1.to_degrees()
                    );
                    assert!((pp1 / pp0 - 1.0).abs() < 0.05, "{pp1} vs {pp0}");
                    assert!((f1 / f0 - 1.0).abs() < 0.05, "{f1} vs {f0}");
                }
                "sync" => {
                    // the feed-forward torque does not notice the collision
                    assert!(cmd_held > 0.95 * cmd0, "{}: sync command {cmd_held}", t.id);
                }
                c => panic!("controller {c}"),
            }
        }
    }
}

/// Without the behind-the-post timing, a block met on the outward stroke only
/// clips the stroke: the dSA throws the wing back off it and it keeps flapping.
#[test]
fn block_met_on_the_outward_stroke_does_not_stop_the_dsa_wing() {
    let p = load("ch3_collision.toml", Profile::Full);
    let base = Rng::from_seed(3);
    let mut moved = Vec::new();
    for ang in [0.0, 20.0] {
        let run = Run {
            stiffness: 0.416,
            inertia: 1.96e-3,
            duration: 12.0,
            controller: Controller::Dsa {
                mu: 5.0,
                r3: 35.0,
                kappa: 0.5,
            },
            pulses: vec![torque::Pulse {
                time_s: 0.5,
                torque: 0.1,
                width_s: 0.1,
            }],
            inertia_change: None,
            obstacle: Some(torque::Obstacle {
                insert_s: 6.0,
                remove_s: 12.0,
                angle_deg: ang,
                behind_post: false,
            }),
        };
        // start on the rest side of the block: insert when the wing is below it
        let mut ins = 6.0;
        let o = loop {
            let mut r = run.clone();
            r.obstacle.as_mut().unwrap().insert_s = ins;
            let o = torque::simulate(&p, &r, &mut base.clone()).unwrap();
            let k = (ins * 1000.0) as usize;
            if counts_to_rad(o.wing_counts[k], o.cpr) < ang.to_radians() - 0.05 {
                break o;
            }
            ins += 0.01;
        };
        let x: Vec<f64> = o
            .wing_counts
            .iter()
            .map(|&c| counts_to_rad(c, o.cpr))
            .collect();
        let r = range(&x[10_000..12_000]).to_degrees();
        println!("block at {ang} deg met from the rest side: range over 10-12 s {r:.1} deg");
        moved.push(r);
    }
    assert!(moved.iter().all(|&r| r > 20.0), "{moved:?}");
}

/// Adding mass lowers the frequency (mid-run and across the sweep); at fixed
/// mu the Eq 3.31 threshold mu_c = I (1+kappa)/(1-kappa) (kappa r3^2 - k/I)
/// rises with I, so at the inertia where mu_c > mu the wing cannot sustain a
/// large oscillation.
#[test]
fn added_inertia_lowers_the_frequency() {
    let p = load("ch3_inertia.toml", Profile::Full);
    let mut sweep = Vec::new();
    for t in plan(&p).unwrap() {
        let raw = run_trial(&p, &t, 11).unwrap();
        let (tt, x, _) = series(&raw);
        let dur = *tt.last().unwrap();
        if let Some(tc) = t.metadata.get("inertia_change_s") {
            let tc: f64 = tc.parse().unwrap();
            let (f0, pp0) = freq_pp(&tt, &x, tc - 4.0, tc);
            let (f1, pp1) = freq_pp(&tt, &x, dur - 4.0, dur);
            println!(
                "{}: {:.1} deg at {f0:.2} Hz -> {:.1} deg at {f1:.2} Hz",
                t.id,
                pp0.to_degrees(),
                pp1.to_degrees()
            );
            assert!(f1 < 0.95 * f0, "frequency after the mass {f1} vs {f0}");
        } else {
            let (f, pp) = freq_pp(&tt, &x, dur - 5.0, dur);
            let (i, mu, r3, kappa, k) = (
                meta(&t, "inertia"),
                meta(&t, "mu"),
                meta(&t, "r3"),
                meta(&t, "kappa"),
                meta(&t, "stiffness"),
            );
            let mu_c = i * (1.0 + kappa) / (1.0 - kappa) * (kappa * r3 * r3 - k / i);
            println!(
                "{}: {:.1} deg at {f:.2} Hz (mu_c = {mu_c:.2})",
                t.id,
                pp.to_degrees()
            );
            sweep.push((i, f, pp, mu_c < mu));
        }
    }
    sweep.sort_by(|a, b| a.0.total_cmp(&b.0));
    let osc: Vec<_> = sweep.iter().filter(|s| s.3).collect();
    assert!(osc.len() >= 3);
    assert!(osc.windows(2).all(|w| w[1].1 < w[0].1), "{sweep:?}");
    let big = osc[0].2;
    for s in sweep.iter().filter(|s| !s.3) {
        assert!(s.2 < 0.2 * big, "I = {} above threshold: {}", s.0, s.2);
    }
}

const F_A: f64 = 3.2;

/// The protocol with its `[calibration]` fitted and applied.
fn calibrated(name: &str) -> (Protocol, Calibrated) {
    let p = load(name, Profile::Full);
    let c = calibrate(&p).unwrap().expect("a [calibration] table");
    (apply_calibration(&p, &c).unwrap(), c)
}

fn rig_value(p: &Protocol, key: &str) -> f64 {
    p.design["rig"][key].as_float().unwrap()
}

/// The transitions' calibration reaches its targets (App D.1.5, E4.4), and
/// free runs at the fitted settings on other days (trial variation, noise)
/// stay within 4 deg and 2 % of the targeted amplitude and 3.2 Hz.
#[test]
fn ch4_calibration_meets_its_targets_on_other_days_too() {
    let (p, c) = calibrated("ch4_transitions.toml");
    println!("{c:?}");
    for t in &c.targets {
        assert!(
            (t.twin / t.thesis - 1.0).abs() < 0.01,
            "{}: twin {} vs thesis {}",
            t.quantity,
            t.twin,
            t.thesis
        );
    }
    let tn = std::f64::consts::TAU * (rig_value(&p, "inertia") / rig_value(&p, "stiffness")).sqrt();
    for seed in [1u64, 2, 3] {
        let run = Run {
            stiffness: rig_value(&p, "stiffness"),
            inertia: rig_value(&p, "inertia"),
            duration: 12.0,
            controller: Controller::Combined {
                t0: c.parameters["dsa_t0_over_tn"] * tn,
                r4_ratio: rig_value(&p, "r4_ratio"),
                async_gain: c.parameters["async_gain"],
                sync_torque: c.parameters["sync_torque"],
                f_s: F_A,
                kr: vec![(0.0, 0.0)],
                sync_fixed: 0.0,
            },
            pulses: vec![torque::Pulse {
                time_s: 0.2,
                torque: 0.1,
                width_s: 0.1,
            }],
            inertia_change: None,
            obstacle: None,
        };
        let mut rng = Rng::for_trial(seed, "ch4_transitions", "free");
        let o = torque::simulate(&p, &run, &mut rng).unwrap();
        let m = torque::motion(&o, 6.0).unwrap();
        println!("seed {seed}: free {:.3} Hz, {:.1} deg", m.f_hz, m.pp_deg);
        let pp = c
            .targets
            .iter()
            .find(|t| t.quantity == "free_pp_deg")
            .unwrap()
            .thesis;
        assert!((m.f_hz / F_A - 1.0).abs() < 0.02, "{m:?}");
        assert!((m.pp_deg - pp).abs() < 4.0, "{m:?}");
    }
}

/// The grid's calibration puts the K_r = 0 cut-off where the thesis saw it
/// with a force-tuned gain (the best K_r = 0 amplitude equals the K_r = 1
/// one, App D.1.5); a smaller gain moves the cut-off down (less negative
/// damping against the same friction and drag), a larger one up.
#[test]
fn grid_gain_sets_the_kr0_cutoff_and_it_moves_with_the_gain() {
    let (p, c) = calibrated("ch4_grid.toml");
    println!("{c:?}");
    let fit = &c.targets[0];
    assert!((fit.twin - 0.3).abs() < 0.02, "cut-off {}", fit.twin);
    let tuned = springwing_lab::twins::observe(&p, "kr0_peak_over_kr1_pp").unwrap();
    assert!(
        (tuned - 1.0).abs() < 0.01,
        "K_r = 0 over K_r = 1 amplitude {tuned}"
    );
    let a = c.parameters["async_gain"];
    let at = |gain: f64| {
        let mut q = p.clone();
        q.twin.get_mut("async_gain").unwrap().value = gain;
        springwing_lab::twins::observe(&q, "kr0_cutoff_t0_over_tn").unwrap()
    };
    let (lo, hi) = (at(0.7 * a), at(1.5 * a));
    println!("cut-off {lo} at 0.7 A, {} at A, {hi} at 1.5 A", fit.twin);
    assert!(lo < fit.twin && fit.twin < hi);
}

/// The entrainment sweep: locked (f = f_s) at f_s = f_a, free far from it,
/// and the locked band is at least as wide at the strongest forcing as at
/// the weakest.
#[test]
fn entrained_band_around_f_a_widens_with_forcing() {
    let (p, _) = calibrated("ch4_entrainment.toml");
    let mut band = std::collections::BTreeMap::<String, Vec<f64>>::new();
    let plans: Vec<TrialPlan> = plan(&p)
        .unwrap()
        .into_iter()
        .filter(|t| {
            let f = meta(t, "f_s_hz");
            let lv = t.metadata["fs_star_over_fs"].clone();
            (lv == "0.1" || lv == "0.3") && ((2.7..3.8).contains(&f) || f < 1.0 || f > 6.4)
        })
        .collect();
    for t in &plans {
        let raw = run_trial(&p, t, 5).unwrap();
        let (tt, x, _) = series(&raw);
        let dur = *tt.last().unwrap();
        let (f, pp) = freq_pp(&tt, &x, dur - 10.0, dur);
        let fs = meta(t, "f_s_hz");
        let locked = (f / fs - 1.0).abs() < 0.005;
        println!(
            "{}: f = {f:.3} Hz, {:.1} deg{}",
            t.id,
            pp.to_degrees(),
            if locked { "  locked" } else { "" }
        );
        if !(2.7..3.8).contains(&fs) {
            assert!(!locked, "{}: far from f_a yet locked", t.id);
            assert!((f / F_A - 1.0).abs() < 0.03, "{}: free at {f}", t.id);
        }
        if locked {
            band.entry(t.metadata["fs_star_over_fs"].clone())
                .or_default()
                .push(fs);
        }
    }
    let width = |lv: &str| band.get(lv).map_or(0, |v| v.len());
    println!("locked points: {band:?}");
    for lv in ["0.1", "0.3"] {
        assert!(
            band.get(lv)
                .is_some_and(|v| v.iter().any(|&f| (f - F_A).abs() < 0.1)),
            "F* = {lv}: not locked at f_a"
        );
    }
    assert!(width("0.3") > width("0.1"), "{band:?}");
}
