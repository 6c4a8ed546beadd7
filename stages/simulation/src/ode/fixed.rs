//! Fixed-step explicit Runge–Kutta methods (Simulink's `ode1`, `ode3`,
//! `ode4`): one step in place, and a run of equal steps with an observer.

use super::System;
use serde::{Deserialize, Serialize};

/// Fixed-step explicit Runge–Kutta methods.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum FixedMethod {
    /// Forward Euler (Simulink `ode1`).
    Euler,
    /// Bogacki–Shampine 3rd order (Simulink `ode3`).
    Ode3,
    /// Classical 4th-order Runge–Kutta (Simulink `ode4`).
    Rk4,
}

impl FixedMethod {
    /// Order of accuracy.
    pub fn order(self) -> u32 {
        match self {
            FixedMethod::Euler => 1,
            FixedMethod::Ode3 => 3,
            FixedMethod::Rk4 => 4,
        }
    }
}

const STACK_DIM: usize = 16;

/// Run `body` with `m` scratch slices of length `n`, on the stack when small.
#[inline]
fn with_scratch<const M: usize, R>(n: usize, body: impl FnOnce(&mut [&mut [f64]; M]) -> R) -> R {
    if n <= STACK_DIM {
        let mut bufs = [[0.0f64; STACK_DIM]; M];
        let mut it = bufs.iter_mut();
        let mut refs: [&mut [f64]; M] = std::array::from_fn(|_| &mut it.next().unwrap()[..n]);
        body(&mut refs)
    } else {
        let mut bufs: Vec<Vec<f64>> = (0..M).map(|_| vec![0.0; n]).collect();
        let mut it = bufs.iter_mut();
        let mut refs: [&mut [f64]; M] = std::array::from_fn(|_| it.next().unwrap().as_mut_slice());
        body(&mut refs)
    }
}

/// One forward-Euler step in place.
pub fn euler_step(f: impl Fn(f64, &[f64], &mut [f64]), t: f64, y: &mut [f64], dt: f64) {
    with_scratch::<1, _>(y.len(), |[k1]| {
        f(t, y, k1);
        for i in 0..y.len() {
            y[i] += dt * k1[i];
        }
    })
}

/// One Bogacki–Shampine (Simulink `ode3`) step in place:
/// `k1 = f(t, y)`, `k2 = f(t + h/2, y + h k1/2)`, `k3 = f(t + 3h/4, y + 3h k2/4)`,
/// `y += h (2 k1 + 3 k2 + 4 k3) / 9`.
pub fn ode3_step(f: impl Fn(f64, &[f64], &mut [f64]), t: f64, y: &mut [f64], dt: f64) {
    with_scratch::<4, _>(y.len(), |[k1, k2, k3, tmp]| {
        let n = y.len();
        f(t, y, k1);
        for i in 0..n {
            tmp[i] = y[i] + 0.5 * dt * k1[i];
        }
        f(t + 0.5 * dt, tmp, k2);
        for i in 0..n {
            tmp[i] = y[i] + 0.75 * dt * k2[i];
        }
        f(t + 0.75 * dt, tmp, k3);
        for i in 0..n {
            y[i] += dt * (2.0 / 9.0 * k1[i] + 1.0 / 3.0 * k2[i] + 4.0 / 9.0 * k3[i]);
        }
    })
}

/// One classical Runge–Kutta 4 step in place.
pub fn rk4_step(f: impl Fn(f64, &[f64], &mut [f64]), t: f64, y: &mut [f64], dt: f64) {
    with_scratch::<5, _>(y.len(), |[k1, k2, k3, k4, tmp]| {
        let n = y.len();
        f(t, y, k1);
        for i in 0..n {
            tmp[i] = y[i] + 0.5 * dt * k1[i];
        }
        f(t + 0.5 * dt, tmp, k2);
        for i in 0..n {
            tmp[i] = y[i] + 0.5 * dt * k2[i];
        }
        f(t + 0.5 * dt, tmp, k3);
        for i in 0..n {
            tmp[i] = y[i] + dt * k3[i];
        }
        f(t + dt, tmp, k4);
        for i in 0..n {
            y[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    })
}

/// One step of `method` in place.
pub fn step_with(
    method: FixedMethod,
    f: impl Fn(f64, &[f64], &mut [f64]),
    t: f64,
    y: &mut [f64],
    dt: f64,
) {
    match method {
        FixedMethod::Euler => euler_step(f, t, y, dt),
        FixedMethod::Ode3 => ode3_step(f, t, y, dt),
        FixedMethod::Rk4 => rk4_step(f, t, y, dt),
    }
}

/// Integrate `n_steps` fixed steps of size `dt` from `(t0, y0)`, calling
/// `observer(t, y)` at `t0` and after every step (`n_steps + 1` calls). Times are
/// `t0 + i dt`.
pub fn fixed_step<S: System>(
    method: FixedMethod,
    sys: &S,
    t0: f64,
    dt: f64,
    n_steps: usize,
    y0: &[f64],
    mut observer: impl FnMut(f64, &[f64]),
) {
    let mut y = y0.to_vec();
    observer(t0, &y);
    let f = |t: f64, y: &[f64], d: &mut [f64]| sys.rhs(t, y, d);
    for i in 0..n_steps {
        let t = t0 + i as f64 * dt;
        step_with(method, f, t, &mut y, dt);
        observer(t0 + (i + 1) as f64 * dt, &y);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn large_system_uses_heap_scratch() {
        // dim > STACK_DIM exercises the heap path of the fixed-step helpers.
        let n = 20;
        let f = |_t: f64, y: &[f64], d: &mut [f64]| {
            for i in 0..y.len() {
                d[i] = -(i as f64 + 1.0) * 0.1 * y[i];
            }
        };
        for m in [FixedMethod::Euler, FixedMethod::Ode3, FixedMethod::Rk4] {
            let mut y = vec![1.0; n];
            for i in 0..1000 {
                step_with(m, f, i as f64 * 1e-3, &mut y, 1e-3);
            }
            for (i, v) in y.iter().enumerate() {
                let exact = (-(i as f64 + 1.0) * 0.1).exp();
                assert!((v - exact).abs() < 1e-3, "{m:?} {i}");
            }
        }
    }
}
