//! Chapter 4 synchronous/asynchronous flapping models (§4.4–4.5, App D.1.2–D.1.4).
//!
//! * [`kernel`]: the one-parameter dSA kernel (Eq D.2–D.5), the FIR of §D.1.3
//!   and its exact O(1) recursive equivalent.
//! * [`model`]: mechanics (Eq 4.2; Tables D.1–D.3), antagonistic muscles
//!   (Fig 4.4b–c), the K_r interpolation (Eq 4.1) and a run's options.
//! * [`analysis`]: emergent frequency, power, amplitude variation of a
//!   run's analysis window.
//! * [`run`]: one fixed-step run, or a batch in lock step as vector lanes
//!   (the lanes' dSA filters in `lane_dsa`, their step in `lane_step`).
//! * [`sweep`]: K_r × t0/T_n grids in parallel, summaries only.
//! * [`tuning`]: the iterative force tuning of §D.1.4.
//! * [`linear`]: linearised critical t0/T_n and frequency (Fig D.7), the K_r
//!   estimate (Eq D.11–D.12), the IIR correction (§D.1.2), Table D.1 values.
//!
//! Sign conventions: φ is the wing angle; the upstroke muscle lengthens with
//! +φ and pulls towards −φ; the net muscle force on φ is
//! F_m = −K_r F_s sin(2πf_s t) − (1−K_r)·gain·(g * φ̇) whichever saturation is
//! chosen (max(0,x) − max(0,−x) = x for the symmetric pair), the public
//! code's net force (reference-notes.md).
//!
//! Dependencies run one way: `kernel` ← `model` ← `analysis` ← `run` ←
//! `sweep`, `tuning`.

pub mod analysis;
pub mod kernel;
mod lane_dsa;
mod lane_step;
pub mod linear;
pub mod model;
pub mod run;
pub mod sweep;
pub mod tuning;

pub use analysis::{Spectrum, SteadyState};
pub use kernel::{FirConvention, FirKernel, KAPPA_MSEXTA, Kernel};
pub use model::{DsaImpl, Forcing, HybridModel, Mechanics, Saturation, SimOptions, VelocityInput};
pub use run::{HybridRun, Keep, Trajectory, simulate};
