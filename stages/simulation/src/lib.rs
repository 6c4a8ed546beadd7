//! The thesis's models, simulated: every figure that shows a model rather
//! than a measurement is computed here. The crate knows nothing of the
//! pipeline; each model's closed forms and findings have their tests.
//!
//! By chapter:
//! * Ch1 — [`spring_wing`]: the series and parallel spring-wings, dimensional
//!   and non-dimensional (Eq 1.1–1.12), their steady state, efficiency and
//!   resonance, and the parameter sweeps (Figs 1.5–1.7, 1.10).
//! * Ch2 — [`oscillator`]: the forced linear oscillator with its closed-form
//!   transient and cross-flow bias.
//! * Ch3 — [`dsa`]: the delayed-stretch-activation muscle (§3.2, App C.2);
//!   [`async_wing`]: the asynchronous spring-wing (Eq 3.25) and its
//!   limit cycles, mapped in [`limit_cycle_map`] (Fig 3.7) and tested in
//!   [`async_wing_findings`].
//! * Ch4 — [`synch_asynch`]: the synchronous/asynchronous model (Eq 4.1–4.2,
//!   App D.1), its runs, sweeps and tuning; [`hawkmoth`]: the hawkmoth study
//!   built on it, tested in [`hawkmoth_findings`].
//!
//! Shared: [`ode`], the integrators every model uses (`ode45`'s
//! Dormand–Prince and Simulink's fixed-step methods); [`single`], one run of
//! any model by name with `key=value` parameters (`springwing simulate`).
pub mod async_wing;
pub mod async_wing_findings;
pub mod dsa;
pub mod hawkmoth;
pub mod hawkmoth_findings;
pub mod limit_cycle_map;
pub mod ode;
pub mod oscillator;
pub mod single;
pub mod spring_wing;
pub mod synch_asynch;
