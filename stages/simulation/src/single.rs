//! One simulation of any model of the crate outside the report, for
//! `springwing simulate MODEL --set key=value ... [--json] [--trajectory FILE]`.
//!
//! Each model has a flat set of named parameters whose defaults are the
//! thesis's values (or the crate's documented example values where the text
//! gives none). `--set` values are applied through serde: the default
//! parameter structs are serialised to a JSON map, each value is parsed as a
//! bool, a number or else a string and put under its key, and the map is
//! deserialised back (`deny_unknown_fields` where the struct is ours). An
//! unknown key is refused with the list of valid keys, an unparsable value
//! names its key and value.
//!
//! Models ([`models`]):
//! * `series-wing`, `parallel-wing`: the dimensional Ch1 spring-wings
//!   ([`SeriesWing`], [`ParallelWing`]) run for `duration` s, the last
//!   `window` s analysed by [`steady_state`].
//! * `nondim-wing`: [`NondimWing`] (Eq 1.8/1.11); with `unit_amplitude` the
//!   drive is iterated so that the steady amplitude of q is 1
//!   ([`solve_unit_amplitude`]) and `n` is the Weis-Fogh number of the motion.
//! * `linear-oscillator`: [`LinearOscillator`] (Eq 2.7/2.20), closed forms in
//!   the details.
//! * `async-wing`: the Ch3 asynchronous spring-wing (Eq 3.25, Table 3.1
//!   bumblebee, [`simulate_limit_cycle`]).
//! * `hybrid-hawkmoth`, `hybrid-roboflapper`, `hybrid-robobee`: the Ch4
//!   synchronous/asynchronous model ([`crate::synch_asynch::simulate`]) with
//!   the mechanics of Tables D.1–D.3.
//!
//! Summary conventions: `amplitude` is zero-to-peak in the model's angle unit
//! (rad; q for `nondim-wing`, x for `linear-oscillator`), `phase` is ψ of
//! θ = θ_o sin(ωt + ψ) against the drive sin ωt (driven models only),
//! `kinematic_gain` is θ_o/φ0 (Eq 1.15; series drive only, and for the linear
//! oscillator the dynamic amplification R ω_n²/F_m), `power` is the
//! cycle-averaged actuator (or muscle) power in model units (W for the
//! dimensional and Ch4 models). Fields that do not apply are `None`.
//! `details` holds the model's full steady-state summary.

use crate::async_wing::{
    AsyncWingParams, LimitCycleSettings, ScaledAsyncWing, simulate_limit_cycle,
};
use crate::ode::{self, Dopri5Options, System, Tolerances};
use crate::oscillator::LinearOscillator;
use crate::spring_wing::{
    DrivenWing, NondimOptions, NondimWing, ParallelWing, Powers, SeriesWing, SteadyOptions,
    SteadyState, solve_unit_amplitude, steady_state, trajectory,
};
use crate::synch_asynch::kernel::Kernel;
use crate::synch_asynch::model::{Forcing, HybridModel, Keep, Mechanics, SimOptions};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};
use std::f64::consts::PI;
use std::fmt;

/// One parameter of a model.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParameterInfo {
    /// Key for `--set key=value`.
    pub name: String,
    /// Default value (the thesis's, or the documented example value).
    pub default: Value,
    pub unit: &'static str,
    pub doc: &'static str,
}

/// A model that [`simulate`] can run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModelInfo {
    pub name: &'static str,
    pub description: &'static str,
    pub parameters: Vec<ParameterInfo>,
}

/// Steady-state headline numbers of one run (see the module doc for units).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Zero-to-peak amplitude of the main coordinate.
    pub amplitude: f64,
    /// Frequency of the steady motion (Hz; cycles per unit τ for
    /// `nondim-wing`): the drive frequency for driven models, the emergent
    /// one for self-excited ones (`None` if no oscillation).
    pub frequency_hz: Option<f64>,
    /// Phase ψ of the first harmonic against the drive (rad).
    pub phase: Option<f64>,
    pub kinematic_gain: Option<f64>,
    /// Cycle-averaged actuator / muscle power.
    pub power: Option<f64>,
    /// Dynamic efficiency η (Eq 1.21) of the spring-wings.
    pub efficiency: Option<f64>,
    /// Weis-Fogh number of the motion (Eq 1.6) of the spring-wings.
    pub weis_fogh: Option<f64>,
    /// Whether the run reached a steady (converged) state without failure.
    pub ok: bool,
    /// The model's own steady-state summary.
    pub details: Value,
}

/// Sampled time series, as named columns of equal length (first `t`).
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct Trajectory {
    pub columns: Vec<(String, Vec<f64>)>,
}

impl Trajectory {
    /// Rows in each column.
    pub fn len(&self) -> usize {
        self.columns.first().map_or(0, |c| c.1.len())
    }
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Column by name.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.columns
            .iter()
            .find(|c| c.0 == name)
            .map(|c| c.1.as_slice())
    }
}

/// Result of [`simulate`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SingleRun {
    pub model: String,
    /// Every parameter as used (defaults with the `--set` values applied).
    pub parameters: Value,
    pub summary: Summary,
    pub trajectory: Option<Trajectory>,
}

/// Why [`simulate`] refused or failed.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "error", rename_all = "snake_case")]
pub enum SimulateError {
    UnknownModel {
        model: String,
        models: Vec<String>,
    },
    UnknownParameter {
        model: String,
        key: String,
        valid: Vec<String>,
    },
    BadValue {
        model: String,
        key: String,
        value: String,
        reason: String,
    },
    Failed {
        model: String,
        reason: String,
    },
}

impl fmt::Display for SimulateError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SimulateError::UnknownModel { model, models } => {
                write!(f, "unknown model `{model}`; models: {}", models.join(", "))
            }
            SimulateError::UnknownParameter { model, key, valid } => write!(
                f,
                "model `{model}` has no parameter `{key}`; parameters: {}",
                valid.join(", ")
            ),
            SimulateError::BadValue {
                model,
                key,
                value,
                reason,
            } => write!(f, "{model}: bad value `{value}` for `{key}`: {reason}"),
            SimulateError::Failed { model, reason } => {
                write!(f, "{model}: simulation failed: {reason}")
            }
        }
    }
}

impl std::error::Error for SimulateError {}

// ---------------------------------------------------------------------------
// Parameter handling through serde.

/// The parts of a model's parameter set (each a flat struct); their keys are
/// disjoint and together form the model's flat parameter map.
trait Part: Serialize + DeserializeOwned {}
impl<T: Serialize + DeserializeOwned> Part for T {}

fn to_map<T: Serialize>(v: &T) -> Map<String, Value> {
    match serde_json::to_value(v) {
        Ok(Value::Object(m)) => m,
        other => panic!("parameter struct does not serialise to a map: {other:?}"),
    }
}

/// `--set` text as JSON: bool, integer, float, else string.
fn parse_value(text: &str) -> Result<Value, String> {
    let t = text.trim();
    match t {
        "true" => return Ok(Value::Bool(true)),
        "false" => return Ok(Value::Bool(false)),
        _ => {}
    }
    if let Ok(i) = t.parse::<i64>() {
        return Ok(Value::from(i));
    }
    if let Ok(x) = t.parse::<f64>() {
        return serde_json::Number::from_f64(x)
            .map(Value::Number)
            .ok_or_else(|| "not a finite number".to_string());
    }
    Ok(Value::String(t.to_string()))
}

/// Apply `sets` to the defaults of two parts `a` and `b`, returning the new
/// parts and the effective flat parameter map.
fn configure<A: Part, B: Part>(
    model: &str,
    a: &A,
    b: &B,
    sets: &[(String, String)],
) -> Result<(A, B, Value), SimulateError> {
    let (ma, mb) = (to_map(a), to_map(b));
    debug_assert!(ma.keys().all(|k| !mb.contains_key(k)));
    let valid: Vec<String> = ma.keys().chain(mb.keys()).cloned().collect();
    let rebuild = |ma: Map<String, Value>, mb: Map<String, Value>| -> Result<(A, B), String> {
        let a = serde_json::from_value(Value::Object(ma)).map_err(|e| e.to_string())?;
        let b = serde_json::from_value(Value::Object(mb)).map_err(|e| e.to_string())?;
        Ok((a, b))
    };
    let (mut ca, mut cb) = (ma.clone(), mb.clone());
    for (key, text) in sets {
        let bad = |reason: String| SimulateError::BadValue {
            model: model.into(),
            key: key.clone(),
            value: text.clone(),
            reason,
        };
        let value = parse_value(text).map_err(bad)?;
        let (which, single) = if ma.contains_key(key) {
            (&mut ca, (ma.clone(), mb.clone(), true))
        } else if mb.contains_key(key) {
            (&mut cb, (ma.clone(), mb.clone(), false))
        } else {
            return Err(SimulateError::UnknownParameter {
                model: model.into(),
                key: key.clone(),
                valid: valid.clone(),
            });
        };
        // The value alone on the defaults: a type error names this key.
        let (mut sa, mut sb, in_a) = single;
        if in_a {
            sa.insert(key.clone(), value.clone());
        } else {
            sb.insert(key.clone(), value.clone());
        }
        rebuild(sa, sb).map_err(bad)?;
        which.insert(key.clone(), value);
    }
    let (a, b) = rebuild(ca, cb).map_err(|reason| SimulateError::Failed {
        model: model.into(),
        reason,
    })?;
    let mut eff = to_map(&a);
    eff.extend(to_map(&b));
    Ok((a, b, Value::Object(eff)))
}

fn invalid(model: &str, key: &str, value: f64, reason: &str) -> SimulateError {
    SimulateError::BadValue {
        model: model.into(),
        key: key.into(),
        value: value.to_string(),
        reason: reason.into(),
    }
}

/// Refuse non-positive (or non-finite) values of the named keys.
fn require_positive(model: &str, params: &Value, keys: &[&str]) -> Result<(), SimulateError> {
    for k in keys {
        if let Some(v) = params.get(*k).and_then(Value::as_f64)
            && !(v > 0.0 && v.is_finite())
        {
            return Err(invalid(model, k, v, "must be positive"));
        }
    }
    Ok(())
}

/// Refuse a count below `min` (a fit needs samples to fit).
fn require_at_least(model: &str, params: &Value, key: &str, min: f64) -> Result<(), SimulateError> {
    match params.get(key).and_then(Value::as_f64) {
        Some(v) if !(v >= min) => Err(invalid(model, key, v, &format!("must be at least {min}"))),
        _ => Ok(()),
    }
}

/// Refuse a part longer than its whole (an analysed window beyond the run),
/// rather than clamping it silently.
fn require_within(
    model: &str,
    params: &Value,
    part: &str,
    whole: &str,
) -> Result<(), SimulateError> {
    let get = |k: &str| params.get(k).and_then(Value::as_f64);
    match (get(part), get(whole)) {
        (Some(p), Some(w)) if !(p > 0.0 && p <= w) => Err(invalid(
            model,
            part,
            p,
            &format!("must be positive and at most {whole} = {w}"),
        )),
        _ => Ok(()),
    }
}

/// The most drive cycles (or natural periods) one `simulate` may run, and the
/// most fixed steps of a hybrid model: a request beyond them is refused with
/// the number it would need, instead of running for hours.
pub const MAX_CYCLES: f64 = 100_000.0;
pub const MAX_STEPS: f64 = 20_000_000.0;

/// What one run may cost: drive cycles (or natural periods) and samples
/// (or fixed steps).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Budget {
    pub cycles: f64,
    pub steps: f64,
}

impl Budget {
    /// The command line's budget: [`MAX_CYCLES`] and [`MAX_STEPS`].
    pub const DEFAULT: Budget = Budget {
        cycles: MAX_CYCLES,
        steps: MAX_STEPS,
    };
}

/// Refuses a run whose length (in cycles, or fixed steps) exceeds the budget,
/// and an analysis window sampled more finely than the budget allows.
fn require_budget(model: &str, params: &Value, budget: &Budget) -> Result<(), SimulateError> {
    let (max_cycles, max_steps) = (budget.cycles, budget.steps);
    let get = |k: &str| params.get(k).and_then(Value::as_f64);
    if let Some(spc) = get("samples_per_cycle") {
        // the analysed cycles, each sampled `samples_per_cycle` times
        let cycles = match (get("window"), get("frequency"), get("measure_cycles")) {
            (Some(w), Some(f), _) => w * f,
            (_, _, Some(m)) => m,
            _ => get("cycles").unwrap_or(1.0),
        };
        let need = cycles.max(1.0) * spc;
        if need > max_steps {
            return Err(invalid(
                model,
                "samples_per_cycle",
                spc,
                &format!("would need {need:.3e} samples; the limit is {max_steps:.0e}"),
            ));
        }
    }
    let (key, need, limit, unit) = match model {
        SERIES | PARALLEL => match (get("duration"), get("frequency")) {
            (Some(d), Some(f)) => ("duration", d * f, max_cycles, "drive cycles"),
            _ => return Ok(()),
        },
        NONDIM | OSC => (
            "cycles",
            get("cycles").unwrap_or(0.0),
            max_cycles,
            "drive cycles",
        ),
        ASYNC => match get("samples_per_period") {
            // the run's length in samples is what costs
            Some(spp) => (
                "periods",
                get("periods").unwrap_or(0.0) * spp,
                max_steps,
                "samples",
            ),
            None => (
                "periods",
                get("periods").unwrap_or(0.0),
                max_cycles,
                "natural periods",
            ),
        },
        _ => match (get("duration"), get("dt")) {
            (Some(d), Some(dt)) => ("duration", d / dt, max_steps, "steps of dt"),
            _ => return Ok(()),
        },
    };
    if unit == "steps of dt" && !(need >= 2.0) {
        return Err(invalid(
            model,
            "dt",
            get("dt").unwrap_or(f64::NAN),
            &format!("gives {need:.3e} steps over the duration; at least 2 are needed"),
        ));
    }
    if need > limit {
        return Err(invalid(
            model,
            key,
            get(key).unwrap_or(f64::NAN),
            &format!("would need {need:.3e} {unit}; the limit is {limit:.0e}"),
        ));
    }
    Ok(())
}

fn failed(model: &str, e: impl fmt::Display) -> SimulateError {
    SimulateError::Failed {
        model: model.into(),
        reason: e.to_string(),
    }
}

// ---------------------------------------------------------------------------
// Run settings (ours, so unknown keys are denied by serde as well).

/// Run settings of the dimensional spring-wings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct DimRun {
    /// Simulated time (s), truncated to whole drive cycles.
    duration: f64,
    /// Analysed window at the end (s).
    window: f64,
    samples_per_cycle: usize,
    rtol: f64,
    atol: f64,
    /// Most adaptive steps of the integrator (from the run's budget).
    #[serde(skip, default = "adaptive_steps")]
    max_steps: usize,
}

impl Default for DimRun {
    /// §1.3.1–1.3.2: 30 s runs, ode45 tolerances 1e-6 / 1e-3; the Ch1 sweep's
    /// 10 s analysis window.
    fn default() -> Self {
        Self {
            duration: 30.0,
            window: 10.0,
            samples_per_cycle: 128,
            rtol: Tolerances::THESIS.rel,
            atol: Tolerances::THESIS.abs,
            max_steps: adaptive_steps(),
        }
    }
}

impl DimRun {
    fn options(&self, frequency: f64) -> SteadyOptions {
        let mut o = SteadyOptions::for_duration(frequency, self.duration, self.window);
        o.samples_per_cycle = self.samples_per_cycle;
        o.ode = Dopri5Options::new(Tolerances::new(self.atol, self.rtol));
        o.ode.max_steps = self.max_steps;
        o
    }
}

/// The integrator's default limit on adaptive steps (a stiff request, e.g.
/// a tiny inertia, stops there with a named error).
fn adaptive_steps() -> usize {
    Dopri5Options::new(Tolerances::THESIS).max_steps
}

impl Budget {
    /// The adaptive steps a run may take: the budget's steps, at most the
    /// integrator's own limit.
    fn adaptive_steps(&self) -> usize {
        (self.steps.min(adaptive_steps() as f64)) as usize
    }
}

/// Run settings of the non-dimensional wing.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct NondimRun {
    /// Iterate the drive for unit steady amplitude (so N is the motion's).
    unit_amplitude: bool,
    /// Drive cycles of a run (the first run when iterating).
    cycles: usize,
    /// Last cycles analysed.
    measure_cycles: usize,
    rtol: f64,
    atol: f64,
    /// Most adaptive steps of the integrator (from the run's budget).
    #[serde(skip, default = "adaptive_steps")]
    max_steps: usize,
}

impl Default for NondimRun {
    fn default() -> Self {
        let o = SteadyOptions::nondim();
        Self {
            unit_amplitude: true,
            cycles: o.total_cycles,
            measure_cycles: o.measure_cycles,
            rtol: o.ode.tol.rel,
            atol: o.ode.tol.abs,
            max_steps: adaptive_steps(),
        }
    }
}

impl NondimRun {
    fn steady(&self) -> SteadyOptions {
        let mut o = SteadyOptions::nondim();
        o.total_cycles = self.cycles;
        o.measure_cycles = self.measure_cycles;
        o.ode = Dopri5Options::new(Tolerances::new(self.atol, self.rtol));
        o.ode.max_steps = self.max_steps;
        o
    }
}

/// Run settings of the linear oscillator.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct OscRun {
    /// Forcing cycles simulated from rest.
    cycles: usize,
    /// Last cycles analysed.
    measure_cycles: usize,
    rtol: f64,
    atol: f64,
    /// Most adaptive steps of the integrator (from the run's budget).
    #[serde(skip, default = "adaptive_steps")]
    max_steps: usize,
}

impl Default for OscRun {
    fn default() -> Self {
        Self {
            cycles: 60,
            measure_cycles: 4,
            rtol: 1e-10,
            atol: 1e-12,
            max_steps: adaptive_steps(),
        }
    }
}

/// Run settings of the asynchronous spring-wing ([`LimitCycleSettings`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct AsyncRun {
    theta0: f64,
    periods: f64,
    window: f64,
    samples_per_period: usize,
    rtol: f64,
    atol: f64,
    min_amplitude: f64,
}

impl From<LimitCycleSettings> for AsyncRun {
    fn from(s: LimitCycleSettings) -> Self {
        Self {
            theta0: s.theta0,
            periods: s.periods,
            window: s.window,
            samples_per_period: s.samples_per_period,
            rtol: s.tol.rel,
            atol: s.tol.abs,
            min_amplitude: s.min_amplitude,
        }
    }
}

impl AsyncRun {
    fn settings(&self) -> LimitCycleSettings {
        LimitCycleSettings {
            theta0: self.theta0,
            periods: self.periods,
            window: self.window,
            samples_per_period: self.samples_per_period,
            tol: Tolerances::new(self.atol, self.rtol),
            min_amplitude: self.min_amplitude,
        }
    }
}

/// Eq 3.25 parameters through serde ([`AsyncWingParams`] is serialise-only).
#[derive(Serialize, Deserialize)]
#[serde(remote = "AsyncWingParams", deny_unknown_fields)]
struct AsyncWingParamsDef {
    k: f64,
    inertia: f64,
    gamma: f64,
    transmission: f64,
    length: f64,
    kappa: f64,
    r3: f64,
    mu: f64,
}

#[derive(Serialize, Deserialize)]
#[serde(transparent)]
struct AsyncParams(#[serde(with = "AsyncWingParamsDef")] AsyncWingParams);

/// Parameters of the Ch4 model: mechanics (Eq 4.2), forcing (Eq 4.1, D.2–D.7).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct HybridParams {
    k: f64,
    inertia: f64,
    gamma: f64,
    transmission: f64,
    viscous: f64,
    k_r: f64,
    t0_over_tn: f64,
    kappa: f64,
    f_sync: f64,
    freq_sync: f64,
    async_gain: f64,
}

impl HybridParams {
    /// The given mechanics at K_r = 0.5, t0/T_n = 0.2 (the bridge origin of
    /// Fig 4.3, §4.5), κ = 0.62.
    fn with(mech: Mechanics, f_sync: f64, freq_sync: f64, async_gain: f64) -> Self {
        Self {
            k: mech.k,
            inertia: mech.inertia,
            gamma: mech.gamma,
            transmission: mech.transmission,
            viscous: mech.viscous,
            k_r: 0.5,
            t0_over_tn: 0.2,
            kappa: crate::synch_asynch::KAPPA_MSEXTA,
            f_sync,
            freq_sync,
            async_gain,
        }
    }
    /// Table D.1, F_s = 2.72 N, f_s = 25 Hz, and the asynchronous gain that
    /// `tune_async_gain` gives with the thesis options (0.1034, the value the
    /// Ch4 tests regenerate).
    fn hawkmoth() -> Self {
        Self::with(Mechanics::hawkmoth(), 2.72, 25.0, HAWKMOTH_TUNED_GAIN)
    }
    /// Table D.2/D.3 mechanics. The text gives no F_s, f_s or gains for the
    /// robots' simulations [example values]: f_s = the natural frequency,
    /// F_s for about 1 rad amplitude at resonance by the quadratic-drag
    /// balance F_s/T = (8/3π) Γ ω² θ², the gain scaled from the hawkmoth's by
    /// F_s and 1/ω_n.
    fn robot(mech: Mechanics) -> Self {
        let wn = mech.omega_n();
        let f_sync = 8.0 / (3.0 * PI) * mech.gamma * wn * wn * mech.transmission;
        let moth = Mechanics::hawkmoth();
        let gain = HAWKMOTH_TUNED_GAIN / 2.72 * f_sync * moth.omega_n() / wn;
        Self::with(mech, f_sync, wn / (2.0 * PI), gain)
    }
    fn model(&self) -> HybridModel {
        let mech = Mechanics {
            k: self.k,
            inertia: self.inertia,
            gamma: self.gamma,
            transmission: self.transmission,
            viscous: self.viscous,
        };
        HybridModel {
            mech,
            forcing: Forcing {
                k_r: self.k_r,
                f_sync: self.f_sync,
                freq_sync: self.freq_sync,
                async_gain: self.async_gain,
                kernel: Kernel::from_t0(self.t0_over_tn * mech.natural_period(), self.kappa),
            },
        }
    }
}

/// Hawkmoth asynchronous gain from `tune_async_gain` (thesis options).
const HAWKMOTH_TUNED_GAIN: f64 = 0.103368643590339;

/// Run settings of the Ch4 model (§D.1.4: Δt = 1e-4 s, 5 s, φ(0) = 0.1 rad).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct HybridRun {
    dt: f64,
    duration: f64,
    phi0: f64,
    /// Analysed fraction at the end of the run.
    window: f64,
    power_cycles: usize,
    /// Keep every n-th sample in the trajectory.
    trajectory_every: usize,
}

impl HybridRun {
    fn thesis(dt: f64) -> Self {
        let o = SimOptions::thesis();
        Self {
            dt,
            duration: o.duration,
            phi0: o.phi0,
            window: o.window,
            power_cycles: o.power_cycles,
            trajectory_every: 1,
        }
    }
    fn options(&self) -> SimOptions {
        SimOptions {
            dt: self.dt,
            duration: self.duration,
            phi0: self.phi0,
            window: self.window,
            power_cycles: self.power_cycles,
            ..SimOptions::thesis()
        }
    }
}

// ---------------------------------------------------------------------------
// Model table.

const SERIES: &str = "series-wing";
const PARALLEL: &str = "parallel-wing";
const NONDIM: &str = "nondim-wing";
const OSC: &str = "linear-oscillator";
const ASYNC: &str = "async-wing";
const HAWKMOTH: &str = "hybrid-hawkmoth";
const ROBOFLAPPER: &str = "hybrid-roboflapper";
const ROBOBEE: &str = "hybrid-robobee";

const NAMES: [&str; 8] = [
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

/// Split a `--set key=value` argument (the value may contain `=`).
pub fn parse_set(arg: &str) -> Result<(String, String), String> {
    match arg.split_once('=') {
        Some((k, v)) if !k.trim().is_empty() => Ok((k.trim().to_string(), v.trim().to_string())),
        _ => Err(format!("expected key=value, got `{arg}`")),
    }
}

/// Model names accepted by [`simulate`] (`_` may stand for `-`).
pub fn model_names() -> Vec<&'static str> {
    NAMES.to_vec()
}

// ---------------------------------------------------------------------------
// Running.

/// Run one simulation of `model` with its default parameters changed by
/// `sets` (key, value text), keeping the time series if `want_trajectory`.
pub fn simulate(
    model: &str,
    sets: &[(String, String)],
    want_trajectory: bool,
) -> Result<SingleRun, SimulateError> {
    simulate_within(model, sets, want_trajectory, &Budget::DEFAULT)
}

/// [`simulate`] within another budget (a random search of the parameters
/// uses a small one, so it explores values rather than run time).
pub fn simulate_within(
    model: &str,
    sets: &[(String, String)],
    want_trajectory: bool,
    budget: &Budget,
) -> Result<SingleRun, SimulateError> {
    let name = model.trim().to_ascii_lowercase().replace('_', "-");
    let Some(&name) = NAMES.iter().find(|n| **n == name) else {
        return Err(SimulateError::UnknownModel {
            model: model.into(),
            models: NAMES.iter().map(|s| s.to_string()).collect(),
        });
    };
    let (parameters, summary, trajectory) = match name {
        SERIES => {
            let (w, mut r, p) = configure(name, &SeriesWing::default(), &DimRun::default(), sets)?;
            r.max_steps = budget.adaptive_steps();
            require_positive(name, &p, &["inertia", "stiffness", "frequency", "duration"])?;
            require_at_least(name, &p, "samples_per_cycle", 4.0)?;
            require_within(name, &p, "window", "duration")?;
            require_budget(name, &p, budget)?;
            let (s, t) = run_dimensional(name, &w, &r, true, want_trajectory)?;
            (p, s, t)
        }
        PARALLEL => {
            let (w, mut r, p) =
                configure(name, &ParallelWing::default(), &DimRun::default(), sets)?;
            r.max_steps = budget.adaptive_steps();
            require_positive(name, &p, &["inertia", "stiffness", "frequency", "duration"])?;
            require_at_least(name, &p, "samples_per_cycle", 4.0)?;
            require_within(name, &p, "window", "duration")?;
            require_budget(name, &p, budget)?;
            let (s, t) = run_dimensional(name, &w, &r, false, want_trajectory)?;
            (p, s, t)
        }
        NONDIM => {
            let (w, mut r, p) =
                configure(name, &NondimWing::default(), &NondimRun::default(), sets)?;
            r.max_steps = budget.adaptive_steps();
            require_positive(name, &p, &["n", "cycles", "measure_cycles"])?;
            require_within(name, &p, "measure_cycles", "cycles")?;
            require_budget(name, &p, budget)?;
            let (s, t) = run_nondim(name, w, &r, want_trajectory)?;
            (p, s, t)
        }
        OSC => {
            let (o, mut r, p) =
                configure(name, &LinearOscillator::default(), &OscRun::default(), sets)?;
            r.max_steps = budget.adaptive_steps();
            require_positive(
                name,
                &p,
                &["omega_n", "q", "omega", "cycles", "measure_cycles"],
            )?;
            require_within(name, &p, "measure_cycles", "cycles")?;
            require_budget(name, &p, budget)?;
            let (s, t) = run_oscillator(name, &o, &r, want_trajectory)?;
            (p, s, t)
        }
        ASYNC => {
            let (a, r, p) = configure(
                name,
                &AsyncParams(AsyncWingParams::bumblebee()),
                &AsyncRun::from(LimitCycleSettings::default()),
                sets,
            )?;
            require_positive(
                name,
                &p,
                &[
                    "k",
                    "inertia",
                    "transmission",
                    "length",
                    "periods",
                    "window",
                ],
            )?;
            require_at_least(name, &p, "samples_per_period", 4.0)?;
            require_budget(name, &p, budget)?;
            let (s, t) = run_async(name, &a.0, &r, want_trajectory)?;
            (p, s, t)
        }
        _ => {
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
            let (s, t) = run_hybrid(&h, &r, want_trajectory);
            (p, s, t)
        }
    };
    Ok(SingleRun {
        model: name.to_string(),
        parameters,
        summary,
        trajectory,
    })
}

/// Serialise a library summary, dropping bulky or internal fields.
fn details<T: Serialize>(v: &T, drop: &[&str]) -> Value {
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

fn run_dimensional<W: DrivenWing>(
    name: &str,
    w: &W,
    r: &DimRun,
    series: bool,
    want_trajectory: bool,
) -> Result<(Summary, Option<Trajectory>), SimulateError> {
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
    Ok((summary, tr))
}

fn run_nondim(
    name: &str,
    mut w: NondimWing,
    r: &NondimRun,
    want_trajectory: bool,
) -> Result<(Summary, Option<Trajectory>), SimulateError> {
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
    Ok((summary, tr))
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

fn run_oscillator(
    name: &str,
    o: &LinearOscillator,
    r: &OscRun,
    want_trajectory: bool,
) -> Result<(Summary, Option<Trajectory>), SimulateError> {
    let sys = DrivenOscillator(*o);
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
    Ok((summary, tr))
}

fn run_async(
    name: &str,
    p: &AsyncWingParams,
    r: &AsyncRun,
    want_trajectory: bool,
) -> Result<(Summary, Option<Trajectory>), SimulateError> {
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
    Ok((summary, tr))
}

fn run_hybrid(
    h: &HybridParams,
    r: &HybridRun,
    want_trajectory: bool,
) -> (Summary, Option<Trajectory>) {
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
    (summary, tr)
}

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

    #[test]
    fn values_parse_by_shape() {
        assert_eq!(parse_value("true").unwrap(), Value::Bool(true));
        assert_eq!(parse_value("60").unwrap(), Value::from(60));
        assert_eq!(parse_value("1e-3").unwrap(), Value::from(1e-3));
        assert_eq!(parse_value("Parallel").unwrap(), Value::from("Parallel"));
        assert!(parse_value("inf").is_err());
        assert_eq!(parse_set(" q = 5").unwrap(), ("q".into(), "5".into()));
        assert_eq!(parse_set("a=b=c").unwrap(), ("a".into(), "b=c".into()));
        assert!(parse_set("q").is_err() && parse_set("=5").is_err());
    }
}
