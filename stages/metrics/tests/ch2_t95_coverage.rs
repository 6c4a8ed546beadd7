//! Monte Carlo check of t̂95 and its 95 % interval (§2.3.3): many noisy
//! realisations of a flapping record with a known start-up and step
//! envelope, analysed as the Chapter 2 analysis does (5th-order Butterworth
//! at 10 Hz, zero phase; half-stroke peaks; envelope fit with θ0 held at the
//! final sine amplitude). The truth of each configuration is the same
//! analysis of the noise-free record (what the twin's truth is), itself
//! within a stated tolerance of the exponential's own t95.

use springwing_metrics::ch2::{TransientOptions, TransientResult, analyze_transient};
use springwing_signal::butterworth::{FilterKind, butter};
use springwing_signal::filtfilt::filtfilt;

const F_HZ: f64 = 2.0;
const PER_PERIOD: f64 = 200.0;
const PERIODS: f64 = 15.0;
const REALISATIONS: usize = 400;

/// splitmix64 and Box–Muller: a self-contained seeded normal stream.
struct Rng(u64);
impl Rng {
    fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn normal(&mut self) -> f64 {
        let (u, v) = (self.uniform().max(1e-300), self.uniform());
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
}

/// A known envelope: rise to `a0` at rate `l0` from rest, then after the
/// step from there to `a1` at rate `l1`.
#[derive(Clone, Copy)]
struct Envelope {
    a0: f64,
    l0: f64,
    a1: f64,
    l1: f64,
}

/// What disturbs a realisation: white sensor noise (rad) and a wander of
/// the stroke amplitude from half stroke to half stroke (AR(1) with
/// coefficient `rho`, relative SD `sd`), as water left moving by earlier
/// strokes does.
#[derive(Clone, Copy)]
struct Noise {
    white: f64,
    wander_sd: f64,
    wander_rho: f64,
}

fn record(e: Envelope, noise: Option<(Noise, &mut Rng)>) -> Vec<f64> {
    let fs = PER_PERIOD * F_HZ;
    let t_step = PERIODS / F_HZ;
    let n = (2.0 * PERIODS * PER_PERIOD) as usize;
    let half_strokes = (4.0 * PERIODS) as usize + 2;
    let (mut white, mut wander) = (vec![0.0; n], vec![0.0; half_strokes]);
    if let Some((z, rng)) = noise {
        let mut u = z.wander_sd * rng.normal();
        for w in wander.iter_mut() {
            *w = u;
            u = z.wander_rho * u + (1.0 - z.wander_rho.powi(2)).sqrt() * z.wander_sd * rng.normal();
        }
        for w in white.iter_mut() {
            *w = z.white * rng.normal();
        }
    }
    let a_step = e.a0 * (1.0 - (-e.l0 * t_step).exp());
    (0..n)
        .map(|i| {
            let t = i as f64 / fs;
            let env = if t < t_step {
                e.a0 * (1.0 - (-e.l0 * t).exp())
            } else {
                a_step + (e.a1 - a_step) * (1.0 - (-e.l1 * (t - t_step)).exp())
            };
            // wander known at half strokes, linear in between
            let k = t * 2.0 * F_HZ;
            let (k0, s) = (k.floor() as usize, k.fract());
            let u = wander[k0] * (1.0 - s) + wander[k0 + 1] * s;
            env * (1.0 + u) * (std::f64::consts::TAU * F_HZ * t).sin() + white[i]
        })
        .collect()
}

fn analyse(x: &[f64], filter: bool) -> TransientResult {
    let fs = PER_PERIOD * F_HZ;
    let x = if filter {
        let tf = butter(5, 10.0, fs, FilterKind::LowPass).unwrap();
        filtfilt(&tf, x, None).unwrap()
    } else {
        x.to_vec()
    };
    let opts = TransientOptions {
        periods_per_portion: PERIODS,
        ..Default::default()
    };
    analyze_transient(&x, fs, F_HZ, 1e-3, 1e-3, &opts).unwrap()
}

/// Per portion (start-up, step): coverage of the new interval, of the
/// envelope fit's own λ interval carried through t̂95 ∝ 1/λ (the old one),
/// and the median relative error of t̂95.
fn monte_carlo(e: Envelope, z: Noise, seed: u64) -> [(f64, f64, f64); 2] {
    let truth = analyse(&record(e, None), false);
    let exact = |l: f64| -(0.05f64).ln() / l * F_HZ;
    // the noise-free estimand is the exponential's t95 up to what half
    // strokes of a sine resolve
    for (got, l) in [
        (truth.start.t95_strokes, e.l0),
        (truth.step.t95_strokes, e.l1),
    ] {
        assert!((got / exact(l) - 1.0).abs() < 0.03, "{got} vs {}", exact(l));
    }
    let mut rng = Rng(seed);
    let mut acc = [(0usize, 0usize, Vec::new()), (0usize, 0usize, Vec::new())];
    for _ in 0..REALISATIONS {
        let r = analyse(&record(e, Some((z, &mut rng))), true);
        for (k, (p, want)) in [
            (&r.start, truth.start.t95_strokes),
            (&r.step, truth.step.t95_strokes),
        ]
        .into_iter()
        .enumerate()
        {
            let [lo, hi] = p.t95.ci95;
            acc[k].0 += usize::from(lo <= want && want <= hi);
            let l = p.envelope.lambda.ci95;
            let old = [exact_t95(l[1]), exact_t95(l[0])];
            acc[k].1 += usize::from(l[0] > 0.0 && old[0] <= want && want <= old[1]);
            acc[k].2.push(p.t95_strokes / want - 1.0);
        }
    }
    let n = REALISATIONS as f64;
    acc.map(|(a, b, mut c)| {
        c.sort_by(f64::total_cmp);
        (a as f64 / n, b as f64 / n, c[c.len() / 2])
    })
}

fn exact_t95(lambda: f64) -> f64 {
    -(0.05f64).ln() / lambda * F_HZ
}

const SLOW: Envelope = Envelope {
    a0: 0.5,
    l0: 1.5,
    a1: 0.7,
    l1: 2.0,
};
const FAST: Envelope = Envelope {
    a0: 0.6,
    l0: 3.0,
    a1: 0.85,
    l1: 4.0,
};

fn check(name: &str, e: Envelope, z: Noise, seed: u64) -> [(f64, f64, f64); 2] {
    let r = monte_carlo(e, z, seed);
    for (portion, (cover, old, bias)) in ["start-up", "step"].iter().zip(r) {
        eprintln!(
            "{name} {portion}: coverage {cover:.3} (fit's own interval {old:.3}), median relative error {bias:+.4}"
        );
        assert!(
            (0.88..=0.995).contains(&cover),
            "{name} {portion}: 95 % interval covers the truth in {cover:.3} of {REALISATIONS}"
        );
        // median-unbiased within 2 %, the recovery criterion (t̂95 ∝ 1/λ̂ is
        // skewed, so its mean is not the measure). The largest, −1.6 %, is a
        // step rise complete within 1.5 strokes under amplitude wander: three
        // peaks on the rise, counted from a start-up amplitude that wanders
        assert!(
            bias.abs() < 0.02,
            "{name} {portion}: median relative error {bias}"
        );
    }
    r
}

/// White sensor noise only, large enough (10 mrad) to dominate what the
/// exponential misses of a sine's half-stroke peaks: the interval is neither
/// too narrow nor inflated. (With much less noise the residuals are mostly
/// that misfit, which is no error of the estimate, and the interval is
/// conservative: see the next test's low-noise check.)
#[test]
fn t95_interval_covers_under_white_noise() {
    let z = Noise {
        white: 1e-2,
        wander_sd: 0.0,
        wander_rho: 0.0,
    };
    check("white, slow", SLOW, z, 1);
    check("white, fast", FAST, z, 2);
}

/// Stroke amplitudes that wander over a few strokes (1.5 %, ρ = 0.8 per half
/// stroke): the peaks' deviations from the envelope are correlated, and the
/// fit's own interval, which takes them as independent and θ0 as known,
/// covers the truth far less often than it says.
#[test]
fn t95_interval_covers_under_correlated_amplitude_wander() {
    let z = Noise {
        white: 1e-3,
        wander_sd: 0.015,
        wander_rho: 0.8,
    };
    let slow = check("wander, slow", SLOW, z, 3);
    let fast = check("wander, fast", FAST, z, 4);
    let old = slow.iter().chain(&fast).map(|r| r.1).fold(1.0, f64::min);
    assert!(
        old < 0.8,
        "the fit's own interval covered in at least {old}"
    );
}
