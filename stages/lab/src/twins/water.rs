//! The water the roboflappers' wings move in, as both twins (series-elastic
//! and torque-controlled) model it: drag that lags the wing through its
//! wake, with a coefficient scaled by the Reynolds number of the motion and
//! the Keulegan–Carpenter number of its (filtered) amplitude.
use crate::protocol::{Protocol, ProtocolError};

/// The water's `[twin]` constants for one trial.
#[derive(Debug, Clone)]
pub struct Water {
    /// Wake lag (s) and the share of the drag that acts on the wake's velocity.
    pub tau_w: f64,
    pub alpha_w: f64,
    /// Kinematic viscosity (m²/s), with the trial's variation.
    pub nu: f64,
    /// Reynolds scaling of the drag coefficient: exponent and reference.
    pub re_exp: f64,
    pub re_ref: f64,
    /// Keulegan–Carpenter scaling: coefficient and reference number.
    pub kc_c: f64,
    pub kc_ref: f64,
    /// Time constant of the amplitude filter the KC number is taken from (s).
    pub tau_a: f64,
}

impl Water {
    /// `m_nu`: the trial's viscosity factor (1 on the nominal rig).
    pub fn new(p: &Protocol, m_nu: f64) -> Result<Self, ProtocolError> {
        let g = |k: &str| p.param(k);
        Ok(Water {
            tau_w: g("wake_lag")?,
            alpha_w: g("wake_fraction")?,
            nu: g("water_viscosity")? * m_nu,
            re_exp: g("drag_re_exponent")?,
            re_ref: g("drag_re_ref")?,
            kc_c: g("drag_kc_coeff")?,
            kc_ref: g("drag_kc_ref")?,
            tau_a: g("amplitude_filter")?,
        })
    }
}
