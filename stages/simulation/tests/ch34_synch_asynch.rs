//! Ch4 hybrid synchronous/asynchronous model: kernel, FIR vs recursive,
//! energy balance, linearisation, K_r estimate, reference trajectory.
use springwing_simulation::synch_asynch::kernel::*;
use springwing_simulation::synch_asynch::linear::*;
use springwing_simulation::synch_asynch::model::*;
use springwing_simulation::synch_asynch::run::*;
use springwing_simulation::synch_asynch::sweep::*;
use springwing_simulation::synch_asynch::*;

/// Asynchronous gain tuned by `tune_async_gain` (MaxOver 12 log-spaced
/// t0/T_n in 0.01–1, thesis options); regenerated in `tuning_reaches_target`.
const TUNED_GAIN: f64 = 0.103368643590339;

#[test]
fn kernel_t0_and_area() {
    // Eq D.5: t0 = 1.258/r3 for κ = 0.62
    assert!((t0_coefficient(KAPPA_MSEXTA) - 1.258).abs() < 5e-4);
    let k = Kernel::new(123.4, KAPPA_MSEXTA);
    // t0 is the maximum of the shape
    let (a, b, c) = (
        k.shape(k.t0() - 1e-6),
        k.shape(k.t0()),
        k.shape(k.t0() + 1e-6),
    );
    assert!(b > a && b > c);
    assert!((Kernel::from_t0(k.t0(), KAPPA_MSEXTA).r3 - 123.4).abs() < 1e-9);
    // unit area
    let n = 200_000;
    let dt = 20.0 / k.r4() / n as f64;
    let area: f64 = (0..n).map(|i| k.g((i as f64 + 0.5) * dt) * dt).sum();
    assert!((area - 1.0).abs() < 1e-6);
}

#[test]
fn fir_construction_follows_d1_3() {
    let k = Kernel::from_t0(0.2 * Mechanics::hawkmoth().natural_period(), KAPPA_MSEXTA);
    let dt = 1e-4;
    let fir = FirKernel::build(&k, dt, 5.0, FirConvention::Text);
    let peak = fir.taps.iter().cloned().fold(0.0, f64::max);
    let last = *fir.taps.last().unwrap();
    // truncated at the first sample below 1 % of the peak (last kept ≥ 1 %)
    assert!(last >= 0.01 * peak && last < 0.0102 * peak, "{last} {peak}");
    let next = fir.amp * (fir.q4.powi(fir.len() as i32) - fir.q3.powi(fir.len() as i32));
    assert!(next < 0.01 * peak);
    // unit area before truncation, so the truncated DC gain is just below 1
    assert!((fir.untruncated_dc_gain() - 1.0).abs() < 1e-3);
    assert!(
        fir.dc_gain() < 1.0 && fir.dc_gain() > 0.97,
        "{}",
        fir.dc_gain()
    );
    // reference convention: unit trapezoid area with the stretched step, no dt
    let r = FirKernel::build(&k, dt, 5.0, FirConvention::Reference);
    let h = r.tap_step;
    let tr: f64 = r.taps.windows(2).map(|w| 0.5 * (w[0] + w[1]) * h).sum();
    assert!((tr - 1.0).abs() < 1e-12);
    assert!(h > dt && h < dt * 1.01);
    assert!((r.dc_gain() * dt - 1.0).abs() < 0.02);
}

#[test]
fn fir_and_recursive_forms_agree() {
    // random-ish input through the direct FIR, the exact recursion and the
    // untruncated recursion
    for &(t0, conv) in &[
        (0.01, FirConvention::Text),
        (0.2, FirConvention::Text),
        (1.0, FirConvention::Reference),
    ] {
        let k = Kernel::from_t0(t0 * Mechanics::hawkmoth().natural_period(), KAPPA_MSEXTA);
        let fir = FirKernel::build(&k, 1e-4, 5.0, conv);
        let mut d = kernel::DirectFir::new(&fir);
        let mut r = kernel::RecursiveFir::new(&fir, true);
        let mut u = kernel::RecursiveFir::new(&fir, false);
        use kernel::DsaFilter;
        let (mut max_dr, mut max_du, mut max_y) = (0.0f64, 0.0f64, 0.0f64);
        for i in 0..30_000 {
            let t = i as f64 * 1e-4;
            let x = (2.0 * std::f64::consts::PI * 25.0 * t).sin() * 50.0
                + ((i * 7919) % 101) as f64
                - 50.0;
            let (yd, yr, yu) = (d.push(x), r.push(x), u.push(x));
            max_y = max_y.max(yd.abs());
            max_dr = max_dr.max((yd - yr).abs());
            max_du = max_du.max((yd - yu).abs());
        }
        // exact equivalent: rounding only
        assert!(max_dr < 1e-10 * max_y, "t0 {t0}: {max_dr} vs {max_y}");
        // untruncated: within the tail bound Σ_{i≥M} |tap_i| · max|x|
        let tail = fir.untruncated_dc_gain() - fir.dc_gain();
        assert!(
            max_du <= tail * 100.0 + 1e-12,
            "t0 {t0}: {max_du} tail {tail}"
        );
    }
    // whole-model agreement: FIR vs exact recursion trajectories
    let m = HybridModel::hawkmoth(0.3, 0.25, TUNED_GAIN);
    let mut o = SimOptions::thesis();
    o.duration = 1.0;
    let keep = Keep {
        trajectory_every: 1,
        spectrum_max_hz: None,
    };
    o.dsa = DsaImpl::Fir;
    let a = simulate(&m, &o, &keep).trajectory.unwrap();
    o.dsa = DsaImpl::Recursive;
    let b = simulate(&m, &o, &keep).trajectory.unwrap();
    let dmax = a
        .phi
        .iter()
        .zip(&b.phi)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    assert!(dmax < 1e-9, "{dmax}");
}

#[test]
fn saturation_placement_does_not_change_net_force() {
    let f = Forcing {
        k_r: 0.4,
        f_sync: 2.72,
        freq_sync: 25.0,
        async_gain: 0.3,
        kernel: Kernel::new(100.0, 0.62),
    };
    for i in 0..100 {
        let ph = i as f64 * 0.37;
        let z = (i as f64 * 0.71).sin() * 3.0;
        let a = muscle_forces(&f, ph, z, Saturation::Separate);
        let b = muscle_forces(&f, ph, z, Saturation::Sum);
        assert!(
            a.upstroke >= 0.0 && a.downstroke >= 0.0 && b.upstroke >= 0.0 && b.downstroke >= 0.0
        );
        let net = -0.4 * 2.72 * ph.sin() - 0.6 * 0.3 * z;
        assert!((a.net - net).abs() < 1e-12 && (b.net - net).abs() < 1e-12);
        assert!((net_force(&f, ph.sin(), z) - a.net).abs() < 1e-14 * (1.0 + a.net.abs()));
        assert!((a.net - b.net).abs() < 1e-14 * (1.0 + a.net.abs()));
    }
    // fully synchronous output is one sinusoid
    let f1 = Forcing { k_r: 1.0, ..f };
    let x = muscle_forces(&f1, 0.3, 5.0, Saturation::Separate);
    assert!((x.net + 2.72 * 0.3f64.sin()).abs() < 1e-12 && x.downstroke == 0.0);
}

#[test]
fn synchronous_hawkmoth_amplitude_and_energy_balance() {
    // F_s = 2.72 N at K_r = 1 gives 117° (Table D.1, §D.1.4)
    let m = HybridModel::hawkmoth(1.0, 0.2, TUNED_GAIN);
    let s = simulate(&m, &SimOptions::thesis(), &Keep::default()).summary;
    assert!((s.amplitude_pp_deg - 117.0).abs() < 1.0, "{s:?}");
    assert!((s.f_over_fs - 1.0).abs() < 1e-3, "{s:?}");
    assert!(s.amplitude_sd_deg < 1e-6);
    // input work = aerodynamic work over whole steady cycles
    assert!(
        (s.power_w - s.aero_power_w).abs() < 1e-3 * s.aero_power_w,
        "{s:?}"
    );
    assert_eq!(s.power_cycles, 5);
    // asynchronous steady cycle: the work the held dSA force does balances drag
    let a = simulate(
        &m.with_point(0.0, 0.2),
        &SimOptions::thesis(),
        &Keep::default(),
    )
    .summary;
    assert!(a.amplitude_pp_deg > 100.0, "{a:?}");
    assert!(
        (a.power_held_w - a.aero_power_w).abs() < 2e-3 * a.aero_power_w,
        "{a:?}"
    );
    assert!(
        (a.power_w - a.aero_power_w).abs() < 3e-2 * a.aero_power_w,
        "{a:?}"
    );
}

#[test]
fn linearisation_predicts_onset_and_frequency() {
    let mech = Mechanics::hawkmoth();
    let cp = critical_point(&mech, KAPPA_MSEXTA, TUNED_GAIN);
    // the eigenvalues cross the axis at the critical point with ω = √(r3 r4)
    let lp = linear_point(&mech, KAPPA_MSEXTA, TUNED_GAIN, cp.t0_over_tn);
    assert!(lp.growth_rate.abs() < 1e-6 * mech.omega_n(), "{lp:?}");
    assert!((lp.frequency_hz - cp.frequency_hz).abs() < 1e-6 * cp.frequency_hz);
    assert!(linear_point(&mech, KAPPA_MSEXTA, TUNED_GAIN, cp.t0_over_tn * 0.9).growth_rate < 0.0);
    assert!(linear_point(&mech, KAPPA_MSEXTA, TUNED_GAIN, cp.t0_over_tn * 1.1).growth_rate > 0.0);
    // zero-gain limit r3* = ω_n/√κ (Eq 3.32 analogue)
    assert!((cp.t0_over_tn_zero_gain - 0.1576).abs() < 1e-3);
    // simulation: stationary below, oscillating above the critical t0/T_n
    let m = HybridModel::hawkmoth(0.0, 0.2, TUNED_GAIN);
    let o = SimOptions::thesis();
    let lo = simulate(
        &m.with_point(0.0, cp.t0_over_tn * 0.7),
        &o,
        &Keep::default(),
    )
    .summary;
    let hi = simulate(
        &m.with_point(0.0, cp.t0_over_tn * 1.5),
        &o,
        &Keep::default(),
    )
    .summary;
    assert!(
        lo.amplitude_pp_deg < 0.01 && hi.amplitude_pp_deg > 10.0,
        "{lo:?} {hi:?}"
    );
    // bridge origin: linear 25 Hz point near t0/T_n ≈ 0.2 (§4.5.2)
    let b = t0_for_linear_frequency(&mech, KAPPA_MSEXTA, TUNED_GAIN, 25.0, 0.01, 1.0).unwrap();
    assert!((b - 0.2).abs() < 0.03, "{b}");
    // the simulated K_r = 0 frequency crosses 25 Hz near there too
    let f1 = simulate(&m.with_point(0.0, 0.18), &o, &Keep::default())
        .summary
        .frequency_refined_hz;
    let f2 = simulate(&m.with_point(0.0, 0.26), &o, &Keep::default())
        .summary
        .frequency_refined_hz;
    assert!(f1 > 25.0 && f2 < 25.0, "{f1} {f2}");
}

#[test]
fn kr_estimate_for_manduca() {
    // Eq D.12 with max(F_async | K_r = 0) at the M. sexta t0/T_n = 0.54
    let m = HybridModel::hawkmoth(0.0, 0.54, TUNED_GAIN);
    let s = simulate(&m, &SimOptions::thesis(), &Keep::default()).summary;
    let e = kr_estimate(0.12, s.max_async_force_n, 2.72);
    assert!((e.k_r - 0.6).abs() < 0.05, "{e:?} {s:?}");
    // closed form consistency
    let r = (1.0 - e.k_r) * e.async_max_n / ((1.0 - e.k_r) * e.async_max_n + e.k_r * 2.72);
    assert!((r - 0.12).abs() < 1e-12);
    assert!((async_ratio(32.1, 203.0) - 0.1365).abs() < 1e-3);
}

#[test]
fn table_d1_derived_values() {
    let h = HawkmothMorphology::table_d1();
    assert!((h.gamma() - 3.691e-8).abs() < 0.002e-8, "{}", h.gamma());
    assert!((h.inertia() - 5.689e-8).abs() < 0.003e-8, "{}", h.inertia());
    assert!((h.transmission_pp() - 4439.0).abs() < 2.0);
    assert!((Mechanics::hawkmoth().natural_period() - 0.0658).abs() < 1e-4);
    assert!((Mechanics::roboflapper().natural_period() - 0.4159).abs() < 1e-3);
    assert!((1.0 / Mechanics::robobee().natural_period() - 90.1).abs() < 0.1);
}

#[test]
fn stretch_ramp_of_the_protocol() {
    // strain ε0 at the in-vivo rate 2π f ε0 (§D.1.2) takes 1/(2π f)
    assert!((stretch_duration(25.0) - 6.366e-3).abs() < 1e-6);
}

#[test]
fn reference_trajectory_fixed() {
    // fixed reference values of this implementation (thesis options, 0.5 s)
    let m = HybridModel::hawkmoth(0.5, 0.2, TUNED_GAIN);
    let mut o = SimOptions::thesis();
    o.duration = 0.5;
    let keep = Keep {
        trajectory_every: 1000,
        spectrum_max_hz: None,
    };
    let tr = simulate(&m, &o, &keep).trajectory.unwrap();
    let got: Vec<f64> = tr.phi.clone();
    println!("{got:?}");
    let want = REF_PHI;
    assert_eq!(got.len(), want.len());
    for (g, w) in got.iter().zip(want) {
        assert!((g - w).abs() < 1e-9, "{g} vs {w}");
    }
}

const REF_PHI: [f64; 6] = [
    0.1,
    -0.9307620938057121,
    0.7950500156045808,
    -0.793698279914272,
    0.7929774166637512,
    -0.7931062797928008,
];

#[test]
fn tuning_reaches_target() {
    use springwing_simulation::synch_asynch::tuning::*;
    let o = SimOptions::thesis();
    let m = HybridModel::hawkmoth(0.0, 0.2, HAWKMOTH_ASYNC_GAIN_START);
    let t = tune_async_gain(&m, &AsyncTarget::At(0.2848), 117.0, &o);
    assert!(
        t.converged && (t.amplitude_pp_deg - 117.0).abs() <= 1.17,
        "{t:?}"
    );
    assert!((t.value / TUNED_GAIN - 1.0).abs() < 0.03, "{t:?}");
    // F_s: starting low, the procedure lands near the thesis's 2.72 N
    let mut m1 = m;
    m1.forcing.f_sync = 1.5;
    let s = tune_sync_force(&m1, 117.0, &o);
    assert!(s.converged && (s.value - 2.72).abs() < 0.05, "{s:?}");
}

#[test]
fn small_sweep_streams_summaries() {
    let m = HybridModel::hawkmoth(0.0, 0.2, TUNED_GAIN);
    let g = HybridGrid::thesis(3);
    let mut o = SimOptions::thesis();
    o.duration = 1.0;
    let cells = sweep(&m, &g, &o);
    assert_eq!(cells.len(), 9);
    assert!(cells.iter().all(|c| c.ok));
    // K_r = 1 column is entrained
    for j in 0..3 {
        assert!(
            (cells[j * 3 + 2].f_over_fs - 1.0).abs() < 0.01,
            "{:?}",
            cells[j * 3 + 2]
        );
    }
    let count = std::sync::atomic::AtomicUsize::new(0);
    sweep_for_each(&m, &g, &o, |_, _| {
        count.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    });
    assert_eq!(count.into_inner(), 9);
    let rows = spectrum_rows(&m, &[0.2], 2, 100.0, &o);
    assert_eq!(rows[0].spectra.len(), 2);
    assert!(rows[0].spectra[0].amplitude.len() > 10);
}

#[test]
fn fig_d7_points() {
    let m = HybridModel::hawkmoth(0.0, 0.2, TUNED_GAIN);
    let mut o = SimOptions::thesis();
    o.duration = 2.0;
    let (pts, cp) = fig_d7(&m, &[0.02, 0.1, 0.3, 0.6], &o);
    assert_eq!(pts.len(), 4);
    // below the critical t0/T_n: no wingbeat; above: linear and simulated
    // frequencies agree to ~10 % and fall with t0
    assert!(
        pts[0].t0_over_tn < cp.t0_over_tn && pts[0].sim_amplitude_pp_deg < 1.0,
        "{:?}",
        pts[0]
    );
    for w in pts[1..].windows(2) {
        assert!(w[1].sim_frequency_hz < w[0].sim_frequency_hz);
        assert!(w[1].linear_frequency_hz < w[0].linear_frequency_hz);
    }
    for p in &pts[1..] {
        assert!(
            (p.sim_frequency_hz / p.linear_frequency_hz - 1.0).abs() < 0.1,
            "{p:?}"
        );
    }
    assert!((effective_gain(&m, &o) / TUNED_GAIN - 1.0).abs() < 1e-3);
    // headline: bridge origin at t0/T_n ≈ 0.2 (§4.5.2)
    let b = bridge_origin(&m, &SimOptions::thesis(), 0.1, 0.4, 8).unwrap();
    assert!((b - 0.2).abs() < 0.03, "{b}");
}
