//! The models [`super::simulate`] runs: their names, one-line descriptions,
//! the unit and meaning of every parameter key, and the default parameter
//! map (a model's two parameter structs serialised together).

use super::settings::{AsyncParams, AsyncRun, DimRun, HybridParams, HybridRun, NondimRun, OscRun};
use super::{ModelInfo, ParameterInfo};
use crate::async_wing::{AsyncWingParams, LimitCycleSettings};
use crate::oscillator::LinearOscillator;
use crate::spring_wing::{NondimWing, ParallelWing, SeriesWing};
use crate::synch_asynch::model::Mechanics;
use serde_json::Value;

pub(super) const SERIES: &str = "series-wing";
pub(super) const PARALLEL: &str = "parallel-wing";
pub(super) const NONDIM: &str = "nondim-wing";
pub(super) const OSC: &str = "linear-oscillator";
pub(super) const ASYNC: &str = "async-wing";
pub(super) const HAWKMOTH: &str = "hybrid-hawkmoth";
pub(super) const ROBOFLAPPER: &str = "hybrid-roboflapper";
pub(super) const ROBOBEE: &str = "hybrid-robobee";

pub(super) const NAMES: [&str; 8] = [
    SERIES,
    PARALLEL,
    NONDIM,
    OSC,
    ASYNC,
    HAWKMOTH,
    ROBOFLAPPER,
    ROBOBEE,
];

/// (unit, doc) of each parameter key.
fn describe(model: &str, key: &str) -> (&'static str, &'static str) {
    let dim = model == SERIES || model == PARALLEL;
    let hybrid = model.starts_with("hybrid-");
    match key {
        "inertia" if dim => ("kg m^2", "total inertia I_t"),
        "stiffness" if model == SERIES => ("N m/rad", "series stiffness k_s"),
        "stiffness" => ("N m/rad", "parallel stiffness k_p"),
        "drag" => ("kg m^2", "drag torque coefficient Gamma (Eq 1.4)"),
        "loss_factor" => ("1", "structural loss factor gamma (Eq 1.5)"),
        "motor_amplitude" => ("rad", "motor amplitude phi0 (zero-to-peak)"),
        "torque_amplitude" => ("N m", "drive torque amplitude T0"),
        "frequency" => ("Hz", "drive frequency f"),
        "duration" if hybrid => ("s", "simulated time"),
        "duration" => ("s", "simulated time, truncated to whole drive cycles"),
        "window" if dim => ("s", "analysed window at the end of the run"),
        "window" => ("1", "analysed fraction at the end of the run"),
        "samples_per_cycle" => ("1", "uniform samples per cycle for fits and works"),
        "samples_per_period" => ("1", "output samples per natural period"),
        "rtol" => ("1", "relative tolerance of the Dormand-Prince integrator"),
        "atol" => ("1", "absolute tolerance of the Dormand-Prince integrator"),
        "arrangement" => ("", "Series or Parallel"),
        "n" => ("1", "Weis-Fogh number N in Eq 1.8/1.11"),
        "khat" => ("1", "reduced stiffness K^ = k/(I w^2) (Eq 1.9)"),
        "gamma" if model == NONDIM => ("1", "structural loss factor gamma"),
        "gamma" => ("kg m^2", "quadratic drag coefficient Gamma"),
        "drive" => (
            "1",
            "series: a^ = phi0/theta0; parallel: T^0 = T0/(I theta0 w^2)",
        ),
        "unit_amplitude" => ("", "iterate the drive for unit steady amplitude of q"),
        "cycles" => ("1", "drive cycles simulated"),
        "measure_cycles" => ("1", "last whole cycles analysed"),
        "omega_n" => ("rad/s", "natural angular frequency"),
        "q" => ("1", "quality factor Q = 1/(2 xi)"),
        "f_m" => ("1/s^2", "forcing amplitude per unit mass F_m = F0/m"),
        "omega" => ("rad/s", "forcing angular frequency"),
        "flow" => ("x/s", "cross-flow velocity v (Eq 2.19)"),
        "k" if model == ASYNC => ("N/m", "linear stiffness k (Table 3.1)"),
        "k" => ("N/m", "stiffness k (N m/rad when T = 1)"),
        "inertia" => ("kg m^2", "inertia I"),
        "transmission" => ("rad/m", "transmission ratio T"),
        "length" => ("m", "resting muscle length L"),
        "kappa" => ("1", "kappa = r4/r3"),
        "r3" => ("1/s", "stretch-activation rate r3"),
        "mu" => ("N m/rad", "dSA gain mu (mu^ = mu/(I L T^2))"),
        "theta0" => ("rad", "initial wing angle"),
        "periods" => ("1", "duration in natural periods"),
        "min_amplitude" => (
            "rad",
            "peak-to-peak amplitude below which the wing is at rest",
        ),
        "viscous" => ("N m s/rad", "linear damping c_v (0 in the thesis)"),
        "k_r" => (
            "1",
            "interpolation K_r between synchronous (1) and asynchronous (0) (Eq 4.1)",
        ),
        "t0_over_tn" => ("1", "kernel time to peak t0 over the natural period T_n"),
        "f_sync" => ("N", "synchronous force amplitude F_s"),
        "freq_sync" => ("Hz", "synchronous frequency f_s"),
        "async_gain" => ("N/rad", "asynchronous gain (Eq D.7, text convention)"),
        "dt" => ("s", "fixed step (ode3) and FIR sample time"),
        "phi0" => ("rad", "initial wing angle"),
        "power_cycles" => ("1", "whole cycles of the power integral"),
        "trajectory_every" => ("1", "keep every n-th sample in the trajectory"),
        _ => ("", ""),
    }
}

fn description(model: &str) -> &'static str {
    match model {
        SERIES => "Ch1 dimensional series spring-wing (Eq 1.2 + 1.5), Fig 1.4b configuration",
        PARALLEL => "Ch1 dimensional parallel spring-wing (Eq 1.1/1.7) at its natural frequency",
        NONDIM => "Ch1 non-dimensional spring-wing (Eq 1.8/1.11), series or parallel",
        OSC => "Ch2 forced linear oscillator (Eq 2.7/2.20) with its closed forms",
        ASYNC => "Ch3 asynchronous spring-wing (Eq 3.25), Table 3.1 bumblebee",
        HAWKMOTH => "Ch4 synchronous/asynchronous model, M. sexta (Table D.1)",
        ROBOFLAPPER => "Ch4 synchronous/asynchronous model, roboflapper (Table D.2)",
        ROBOBEE => "Ch4 synchronous/asynchronous model, robobee (Table D.3)",
        _ => "",
    }
}

/// Default parameter map of a model (both parts).
fn default_parameters(model: &str) -> Option<Value> {
    let pair = |a: Value, b: Value| {
        let (Value::Object(mut a), Value::Object(b)) = (a, b) else {
            unreachable!()
        };
        a.extend(b);
        Value::Object(a)
    };
    let j = |v: Result<Value, serde_json::Error>| v.expect("parameters serialise");
    Some(match model {
        SERIES => pair(
            j(serde_json::to_value(SeriesWing::default())),
            j(serde_json::to_value(DimRun::default())),
        ),
        PARALLEL => pair(
            j(serde_json::to_value(ParallelWing::default())),
            j(serde_json::to_value(DimRun::default())),
        ),
        NONDIM => pair(
            j(serde_json::to_value(NondimWing::default())),
            j(serde_json::to_value(NondimRun::default())),
        ),
        OSC => pair(
            j(serde_json::to_value(LinearOscillator::default())),
            j(serde_json::to_value(OscRun::default())),
        ),
        ASYNC => pair(
            j(serde_json::to_value(AsyncParams(
                AsyncWingParams::bumblebee(),
            ))),
            j(serde_json::to_value(AsyncRun::from(
                LimitCycleSettings::default(),
            ))),
        ),
        HAWKMOTH => pair(
            j(serde_json::to_value(HybridParams::hawkmoth())),
            j(serde_json::to_value(HybridRun::thesis(1e-4))),
        ),
        ROBOFLAPPER => pair(
            j(serde_json::to_value(HybridParams::robot(
                Mechanics::roboflapper(),
            ))),
            j(serde_json::to_value(HybridRun::thesis(1e-3))),
        ),
        ROBOBEE => pair(
            j(serde_json::to_value(HybridParams::robot(
                Mechanics::robobee(),
            ))),
            j(serde_json::to_value(HybridRun::thesis(1e-4))),
        ),
        _ => return None,
    })
}

/// Every model [`simulate`] runs, with its parameters and defaults.
pub fn models() -> Vec<ModelInfo> {
    NAMES
        .iter()
        .map(|&name| {
            let Some(Value::Object(m)) = default_parameters(name) else {
                unreachable!()
            };
            ModelInfo {
                name,
                description: description(name),
                parameters: m
                    .into_iter()
                    .map(|(k, default)| {
                        let (unit, doc) = describe(name, &k);
                        ParameterInfo {
                            name: k,
                            default,
                            unit,
                            doc,
                        }
                    })
                    .collect(),
            }
        })
        .collect()
}

/// Model names accepted by [`simulate`] (`_` may stand for `-`).
pub fn model_names() -> Vec<&'static str> {
    NAMES.to_vec()
}

// ---------------------------------------------------------------------------
// Running.

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parameter_keys_are_unique_and_documented() {
        for m in models() {
            let mut names: Vec<&str> = m.parameters.iter().map(|p| p.name.as_str()).collect();
            let n = names.len();
            names.sort();
            names.dedup();
            assert_eq!(names.len(), n, "{}: duplicate keys", m.name);
            for p in &m.parameters {
                assert!(!p.doc.is_empty(), "{}: {} undocumented", m.name, p.name);
            }
        }
    }
}
