//! One run of each model family of [`super::simulate`], once its parameters
//! are configured and checked: the library's steady-state analysis, its
//! summary in the common [`Summary`] form, and the optional time series.

use super::catalogue::{HAWKMOTH, ROBOFLAPPER};
use super::parameters::{
    Budget, Part, configure, failed, invalid, require_at_least, require_budget, require_positive,
    require_within, to_map,
};
use super::settings::{AsyncParams, AsyncRun, DimRun, HybridParams, HybridRun, NondimRun, OscRun};
use super::{SimulateError, Summary, Trajectory};
use crate::async_wing::{
    AsyncWingParams, LimitCycleSettings, ScaledAsyncWing, simulate_limit_cycle,
};
use crate::ode::{self, Dopri5Options, System, Tolerances};
use crate::oscillator::LinearOscillator;
use crate::spring_wing::{
    DrivenWing, NondimOptions, NondimWing, Powers, SteadyOptions, SteadyState,
    solve_unit_amplitude, steady_state, trajectory,
};
use crate::synch_asynch::{Keep, Mechanics};
use serde::Serialize;
use serde_json::Value;
use std::f64::consts::PI;

/// A configured run: the parameters as used, the summary, the time series.
pub(super) type Configured = (Value, Summary, Option<Trajectory>);

/// Serialise a library summary, dropping bulky or internal fields.
pub(super) fn details<T: Serialize>(v: &T, drop: &[&str]) -> Value {
    let mut m = to_map(v);
    for k in drop {
        m.remove(*k);
    }
    Value::Object(m)
}

fn wing_trajectory<W: DrivenWing>(
    name: &str,
    w: &W,
    y0: &[f64],
    opts: &SteadyOptions,
    labels: [&str; 4],
) -> Result<Trajectory, SimulateError> {
    let spc = 64usize;
    let period = 2.0 * PI / w.omega();
    let n = opts.total_cycles * spc;
    let tr = trajectory(w, y0, period / spc as f64, n, &opts.ode).map_err(|e| failed(name, e))?;
    Ok(Trajectory {
        columns: vec![
            ("t".into(), tr.t),
            (labels[0].into(), tr.wing_angle),
            (labels[1].into(), tr.wing_velocity),
            (labels[2].into(), tr.drive),
            (labels[3].into(), tr.actuator_torque),
        ],
    })
}

/// Summary of a spring-wing steady state; the kinematic gain only for a
/// series (motor-angle) drive.
fn wing_summary(st: &SteadyState, series: bool, ok: bool, details: Value) -> Summary {
    Summary {
        amplitude: st.amplitude,
        frequency_hz: Some(st.frequency),
        phase: Some(st.phase),
        kinematic_gain: series.then_some(st.gain),
        power: Some(st.mean_power),
        efficiency: Some(st.efficiency),
        weis_fogh: Some(st.weis_fogh),
        ok: ok && st.amplitude.is_finite(),
        details,
    }
}

/// A dimensional spring-wing; `series`: driven through its spring by the
/// motor angle, else by a torque on the wing.
pub(super) fn dimensional<W: DrivenWing + Part + Default>(
    name: &str,
    sets: &[(String, String)],
    budget: &Budget,
    series: bool,
    want_trajectory: bool,
) -> Result<Configured, SimulateError> {
    let (w, mut r, p) = configure(name, &W::default(), &DimRun::default(), sets)?;
    r.max_steps = budget.adaptive_steps();
    require_positive(name, &p, &["inertia", "stiffness", "frequency", "duration"])?;
    require_at_least(name, &p, "samples_per_cycle", 4.0)?;
    require_within(name, &p, "window", "duration")?;
    require_budget(name, &p, budget)?;
    let w = &w;
    let f = w.omega() / (2.0 * PI);
    let opts = r.options(f);
    let y0 = [0.0, 0.0];
    let st = steady_state(w, &y0, &opts).map_err(|e| failed(name, e))?;
    let summary = wing_summary(&st, series, true, details(&st, &["final_state"]));
    let tr = if want_trajectory {
        let drive = if series {
            "motor_angle"
        } else {
            "drive_torque"
        };
        Some(wing_trajectory(
            name,
            w,
            &y0,
            &opts,
            ["wing_angle", "wing_velocity", drive, "actuator_torque"],
        )?)
    } else {
        None
    };
    Ok((p, summary, tr))
}

/// The non-dimensional wing, its drive iterated to unit amplitude if asked.
pub(super) fn nondim(
    name: &str,
    sets: &[(String, String)],
    budget: &Budget,
    want_trajectory: bool,
) -> Result<Configured, SimulateError> {
    let (mut w, mut r, p) = configure(name, &NondimWing::default(), &NondimRun::default(), sets)?;
    r.max_steps = budget.adaptive_steps();
    require_positive(name, &p, &["n", "cycles", "measure_cycles"])?;
    require_within(name, &p, "measure_cycles", "cycles")?;
    require_budget(name, &p, budget)?;
    let so = r.steady();
    let (st, converged, iterations) = if r.unit_amplitude {
        let opts = NondimOptions {
            steady: so,
            ..NondimOptions::default()
        };
        let res = solve_unit_amplitude(w.arrangement, w.n, w.khat, w.gamma, &opts)
            .map_err(|e| failed(name, e))?;
        w.drive = res.drive;
        (res.steady, res.converged, res.iterations)
    } else {
        let st = steady_state(&w, &[0.0, 0.0], &so).map_err(|e| failed(name, e))?;
        (st, true, 1)
    };
    let mut d = details(&st, &["final_state"]);
    if let Value::Object(m) = &mut d {
        m.insert("drive_used".into(), Value::from(w.drive));
        m.insert("unit_amplitude_converged".into(), Value::from(converged));
        m.insert("drive_iterations".into(), Value::from(iterations));
    }
    let series = w.arrangement == crate::spring_wing::Arrangement::Series;
    let summary = wing_summary(&st, series, converged, d);
    let tr = if want_trajectory {
        // From rest with the final drive, as many cycles as the first run.
        Some(wing_trajectory(
            name,
            &w,
            &[0.0, 0.0],
            &so,
            ["q", "q_dot", "drive", "actuator_torque"],
        )?)
    } else {
        None
    };
    Ok((p, summary, tr))
}

/// The linear oscillator as a driven system (unit mass), so that its steady
/// state goes through the same analysis as the spring-wings.
struct DrivenOscillator(LinearOscillator);

impl System for DrivenOscillator {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&self, t: f64, y: &[f64], d: &mut [f64]) {
        self.0.rhs(t, y, d)
    }
}

impl DrivenWing for DrivenOscillator {
    fn omega(&self) -> f64 {
        self.0.omega
    }
    fn drive_amplitude(&self) -> f64 {
        self.0.f_m
    }
    fn drive(&self, t: f64) -> f64 {
        self.0.f_m * (self.0.omega * t).sin()
    }
    fn actuator_torque(&self, t: f64, _y: &[f64]) -> f64 {
        self.drive(t) + self.0.omega_n / self.0.q * self.0.flow
    }
    fn powers(&self, t: f64, y: &[f64]) -> Powers {
        Powers {
            input: self.actuator_torque(t, y) * y[1],
            aero: 0.0,
            damping: self.0.omega_n / self.0.q * y[1] * y[1],
        }
    }
    fn stored_energy(&self, _t: f64, y: &[f64]) -> f64 {
        0.5 * y[1] * y[1] + 0.5 * self.0.omega_n * self.0.omega_n * y[0] * y[0]
    }
    fn inertia_and_drag(&self) -> (f64, f64) {
        (1.0, 0.0)
    }
    fn stiffness(&self) -> f64 {
        self.0.omega_n * self.0.omega_n
    }
}

/// The forced linear oscillator, with its closed forms in the details.
pub(super) fn oscillator(
    name: &str,
    sets: &[(String, String)],
    budget: &Budget,
    want_trajectory: bool,
) -> Result<Configured, SimulateError> {
    let (o, mut r, p) = configure(name, &LinearOscillator::default(), &OscRun::default(), sets)?;
    r.max_steps = budget.adaptive_steps();
    require_positive(
        name,
        &p,
        &["omega_n", "q", "omega", "cycles", "measure_cycles"],
    )?;
    require_within(name, &p, "measure_cycles", "cycles")?;
    require_budget(name, &p, budget)?;
    let sys = DrivenOscillator(o);
    let opts = SteadyOptions {
        total_cycles: r.cycles,
        measure_cycles: r.measure_cycles,
        samples_per_cycle: 128,
        ode: Dopri5Options {
            max_steps: r.max_steps,
            ..Dopri5Options::new(Tolerances::new(r.atol, r.rtol))
        },
    };
    let y0 = [0.0, 0.0];
    let st = steady_state(&sys, &y0, &opts).map_err(|e| failed(name, e))?;
    let mut d = details(
        &st,
        &["final_state", "weis_fogh", "work_aero", "efficiency"],
    );
    if let Value::Object(m) = &mut d {
        let num = |x: f64| serde_json::to_value(x).unwrap_or(Value::Null);
        m.insert("closed_form_amplitude".into(), num(o.steady_amplitude()));
        m.insert("closed_form_phase".into(), num(-o.steady_phase()));
        m.insert("flow_bias".into(), num(o.flow_bias()));
        m.insert("decay_rate".into(), num(o.decay_rate()));
        m.insert(
            "damped_frequency".into(),
            o.damped_frequency().map_or(Value::Null, num),
        );
    }
    let summary = Summary {
        amplitude: st.amplitude,
        frequency_hz: Some(st.frequency),
        phase: Some(st.phase),
        kinematic_gain: Some(st.amplitude * o.omega_n * o.omega_n / o.f_m),
        power: Some(st.mean_power),
        efficiency: None,
        weis_fogh: None,
        ok: st.amplitude.is_finite(),
        details: d,
    };
    let tr = if want_trajectory {
        Some(wing_trajectory(
            name,
            &sys,
            &y0,
            &opts,
            ["x", "x_dot", "forcing", "total_forcing"],
        )?)
    } else {
        None
    };
    Ok((p, summary, tr))
}

/// The Ch3 asynchronous spring-wing's limit cycle.
pub(super) fn async_wing(
    name: &str,
    sets: &[(String, String)],
    budget: &Budget,
    want_trajectory: bool,
) -> Result<Configured, SimulateError> {
    let (a, r, params) = configure(
        name,
        &AsyncParams(AsyncWingParams::bumblebee()),
        &AsyncRun::from(LimitCycleSettings::default()),
        sets,
    )?;
    require_positive(
        name,
        &params,
        &[
            "k",
            "inertia",
            "transmission",
            "length",
            "periods",
            "window",
        ],
    )?;
    require_at_least(name, &params, "samples_per_period", 4.0)?;
    require_budget(name, &params, budget)?;
    let p = &a.0;
    let s = r.settings();
    let lc = simulate_limit_cycle(p, &s);
    let summary = Summary {
        amplitude: (0.5 * lc.amplitude_pp_deg).to_radians(),
        frequency_hz: lc.frequency_hz,
        phase: None,
        kinematic_gain: None,
        power: None,
        efficiency: None,
        weis_fogh: Some(p.inertia / (p.gamma * (0.5 * lc.amplitude_pp_deg).to_radians())),
        ok: lc.ok && lc.steady,
        details: details(&lc, &[]),
    };
    let tr = if want_trajectory {
        // Same integration as `simulate_limit_cycle`, every sample kept.
        let wn = p.omega_n();
        let tn = 2.0 * PI / wn;
        let n = (s.periods * s.samples_per_period as f64).round() as usize;
        let dt = s.periods * tn / n as f64;
        let sys = ScaledAsyncWing::new(p);
        let z0 = p.to_scaled([s.theta0, 0.0, 0.0, 0.0]);
        let mut opts = Dopri5Options::new(s.tol);
        opts.max_step = Some(tn / 8.0);
        let mut cols: [Vec<f64>; 5] = Default::default();
        ode::dopri5_uniform(&sys, 0.0, dt, n, &z0, &opts, |t, z| {
            let x = p.from_scaled([z[0], z[1], z[2], z[3]]);
            cols[0].push(t);
            for (c, v) in cols[1..].iter_mut().zip(x) {
                c.push(v);
            }
        })
        .map_err(|e| failed(name, e))?;
        let [t, th, thd, fd, fdd] = cols;
        Some(Trajectory {
            columns: vec![
                ("t".into(), t),
                ("theta".into(), th),
                ("theta_dot".into(), thd),
                ("f_d".into(), fd),
                ("f_d_dot".into(), fdd),
            ],
        })
    } else {
        None
    };
    Ok((params, summary, tr))
}

/// The Ch4 synchronous/asynchronous model with the mechanics of `name`.
pub(super) fn hybrid(
    name: &str,
    sets: &[(String, String)],
    budget: &Budget,
    want_trajectory: bool,
) -> Result<Configured, SimulateError> {
    let (h, r) = match name {
        HAWKMOTH => (HybridParams::hawkmoth(), HybridRun::thesis(1e-4)),
        ROBOFLAPPER => (
            HybridParams::robot(Mechanics::roboflapper()),
            HybridRun::thesis(1e-3),
        ),
        _ => (
            HybridParams::robot(Mechanics::robobee()),
            HybridRun::thesis(1e-4),
        ),
    };
    let (h, r, p) = configure(name, &h, &r, sets)?;
    require_positive(
        name,
        &p,
        &[
            "k",
            "inertia",
            "transmission",
            "t0_over_tn",
            "kappa",
            "dt",
            "duration",
        ],
    )?;
    require_budget(name, &p, budget)?;
    if h.kappa.is_nan() || h.kappa >= 1.0 {
        return Err(invalid(name, "kappa", h.kappa, "must be below 1"));
    }
    if !(r.window > 0.0 && r.window <= 1.0) {
        return Err(invalid(name, "window", r.window, "must be in (0, 1]"));
    }
    let keep = Keep {
        trajectory_every: if want_trajectory {
            r.trajectory_every.max(1)
        } else {
            0
        },
        spectrum_max_hz: None,
    };
    let run = crate::synch_asynch::simulate(&h.model(), &r.options(), &keep);
    let st = run.summary;
    let mut d = details(&st, &[]);
    if let Value::Object(m) = &mut d {
        m.insert("fir_taps".into(), Value::from(run.fir_taps));
    }
    let summary = Summary {
        amplitude: (0.5 * st.amplitude_pp_deg).to_radians(),
        frequency_hz: Some(st.frequency_refined_hz),
        phase: None,
        kinematic_gain: None,
        power: Some(st.power_w),
        efficiency: None,
        weis_fogh: None,
        ok: st.ok,
        details: d,
    };
    let tr = run.trajectory.map(|t| Trajectory {
        columns: vec![
            ("t".into(), t.t),
            ("phi".into(), t.phi),
            ("phi_dot".into(), t.phi_dot),
            ("force".into(), t.force),
            ("async_force".into(), t.async_force),
        ],
    });
    Ok((p, summary, tr))
}
