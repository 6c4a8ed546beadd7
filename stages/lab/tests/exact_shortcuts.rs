//! The series twin's speed-ups must not change a bit of any log: each
//! shortcut is checked here to give exactly the bits of the expression it
//! replaces (skipped `exp` underflow, skipped `powf` under the drag clamp,
//! the inlined RK4 step).
use springwing_lab::daq::{Rhs, rk4, rk4_with};
use springwing_lab::rng::Rng;
use springwing_lab::twins::series::{EXP_ZERO_BELOW, ReFactor, exp_or_zero};

/// `n` ulp steps up (n > 0) or down from `x`.
fn ulps(x: f64, n: i64) -> f64 {
    let mut y = x;
    for _ in 0..n.unsigned_abs() {
        y = if n > 0 { y.next_up() } else { y.next_down() };
    }
    y
}

fn same(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
}

#[test]
fn exp_or_zero_is_exp_bit_for_bit() {
    let mut xs = vec![
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        0.0,
        -0.0,
        1.0,
        -1.0,
        -708.0,
        -709.8,
        -745.0,
        -745.133_219_101_941_2,
        -745.2,
        -1024.0,
        -1e300,
        f64::MIN,
    ];
    // around the threshold, ulp by ulp
    for n in -20_000..20_000 {
        xs.push(ulps(EXP_ZERO_BELOW, n));
    }
    // the subnormal / underflow band and the range the Stribeck term spans
    let mut r = Rng::from_seed(7);
    for _ in 0..200_000 {
        xs.push(-1100.0 + 420.0 * r.uniform());
        xs.push(-1e5 * r.uniform());
    }
    for &x in &xs {
        assert!(same(exp_or_zero(x), x.exp()), "x = {x:e}");
    }
    // the property the skip rests on: exp is +0 below the threshold
    for n in 1..20_000 {
        let x = ulps(EXP_ZERO_BELOW, -n);
        assert_eq!(x.exp().to_bits(), 0.0f64.to_bits(), "x = {x:e}");
    }
}

#[test]
fn re_factor_is_clamped_powf_bit_for_bit() {
    let exps = [
        -0.5, 0.0, 1e-4, 1e-3, 0.01, 0.05, 0.1, 0.1, 0.2, 0.5, 1.0, 2.5, 7.0,
    ];
    let mut r = Rng::from_seed(11);
    for &e in &exps {
        let f = ReFactor::new(e);
        let mut ratios = vec![
            0.0,
            -0.0,
            -1.0,
            1.0,
            f64::NAN,
            f64::INFINITY,
            f64::MIN_POSITIVE,
            1e-300,
        ];
        // around the clamp edges in ratio space, ulp by ulp and relatively
        if e > 0.0 {
            for edge in [ReFactor::LO.powf(1.0 / e), ReFactor::HI.powf(1.0 / e)] {
                for n in -3000..3000 {
                    ratios.push(ulps(edge, n));
                }
                for k in -2000..2000 {
                    ratios.push(edge * (1.0 + k as f64 * 1e-9));
                }
            }
        }
        // Re from the floor of 50 to 10^6 against Re_ref 5000, and wider
        for _ in 0..100_000 {
            ratios.push(5000.0 / (50.0 * 10f64.powf(4.3 * r.uniform())));
            ratios.push(10f64.powf(-12.0 + 24.0 * r.uniform()));
        }
        for &q in &ratios {
            assert!(
                same(f.eval(q), q.powf(e).clamp(0.85, 1.5)),
                "e = {e}, ratio = {q:e}"
            );
        }
    }
}

/// A stiff, nonlinear test system with a division and a transcendental,
/// as a closure and as an inlined right-hand side.
fn rhs(t: f64, s: &[f64; 5], d: &mut [f64; 5]) {
    d[0] = s[1];
    d[1] = -(2.0 * s[0] + 0.3 * s[1] + s[0] * s[0] * s[0]) / 1.7 + (3.0 * t).sin();
    d[2] = (s[0] - s[2]) / 1e-3;
    d[3] = -(s[3] / 0.02).powi(2);
    d[4] = s[2] * s[3] - s[4];
}

struct Sys;

impl Rhs<5> for Sys {
    #[inline(always)]
    fn eval(&mut self, t: f64, x: &[f64; 5], dx: &mut [f64; 5]) {
        rhs(t, x, dx)
    }
}

#[test]
fn rk4_with_matches_rk4_and_the_rk4_polynomial() {
    let h = 2.5e-4;
    let (mut a, mut b) = ([0.3, -0.1, 0.0, 0.01, 0.2], [0.3, -0.1, 0.0, 0.01, 0.2]);
    let mut t = 0.0;
    for _ in 0..20_000 {
        a = rk4(&a, t, h, &mut rhs);
        b = rk4_with(&b, t, h, &mut Sys);
        t += h;
        for i in 0..5 {
            assert_eq!(a[i].to_bits(), b[i].to_bits(), "component {i} at t = {t}");
        }
    }
    // on dx/dt = -x one RK4 step is the degree-4 Taylor polynomial of e^-h
    let mut decay = |_t: f64, s: &[f64; 1], d: &mut [f64; 1]| d[0] = -s[0];
    for h in [1e-3, 0.1, 0.5] {
        let x = rk4(&[1.0], 0.0, h, &mut decay)[0];
        let p = 1.0 - h + h * h / 2.0 - h * h * h / 6.0 + h * h * h * h / 24.0;
        assert!((x - p).abs() < 1e-15, "h = {h}: {x} vs {p}");
    }
}
