//! The RoboBee's mechanics and its displacement sensor: wing rotation
//! through the SCM transmission with flexure stiffening and damping,
//! quadratic drag relative to a passing vortex ring's flow, the PZT's force
//! with rate-independent (Duhem) hysteresis behind the amplifier's
//! bandwidth; the fibre-optic sensor's front-slope curve, its ADC, and the
//! controller's linearised calibration of it.
use std::f64::consts::TAU;

use crate::daq::Adc;
use crate::protocol::{Protocol, ProtocolError};
use crate::rng::Rng;

/// The wing and actuator of one run (the transmission's stiffness with the
/// run's variation drawn).
pub(super) struct Wing {
    /// Transmission ratio (actuator displacement to wing angle).
    pub(super) tr: f64,
    k_rot: f64,
    inertia: f64,
    gamma: f64,
    c3: f64,
    b: f64,
    /// PZT force per volt (N/V).
    pub(super) alpha: f64,
    hys: f64,
    hys_rate: f64,
    tau_amp: f64,
}

impl Wing {
    /// Draws the run's stiffness from `rng` (the run's first draw).
    pub(super) fn new(p: &Protocol, rng: &mut Rng) -> Result<Self, ProtocolError> {
        let g = |k: &str| p.param(k);
        let tr = g("transmission")?;
        let k_rot = rng.vary(g("stiffness")?, g("trial_stiffness_cv")?) / (tr * tr);
        let inertia = g("inertia")?;
        Ok(Wing {
            tr,
            k_rot,
            inertia,
            gamma: g("drag_gamma")?,
            c3: g("flexure_stiffening")?,
            b: g("flexure_damping")? * 2.0 * (k_rot * inertia).sqrt(),
            alpha: g("pzt_force_per_volt")?,
            hys: g("pzt_hysteresis")?,
            hys_rate: g("pzt_hysteresis_rate")?,
            tau_amp: 1.0 / (TAU * g("amplifier_bandwidth_hz")?),
        })
    }

    /// Rates of (wing angle, its rate, amplifier voltage, hysteresis) under
    /// the commanded voltage `v_cmd` about the mid voltage `v_mid`, in air
    /// moving at `vflow` (wing-rate equivalent, rad/s).
    pub(super) fn rates(&self, s: &[f64; 4], d: &mut [f64; 4], v_cmd: f64, v_mid: f64, vflow: f64) {
        let (ph, phd, vamp, hy) = (s[0], s[1], s[2], s[3]);
        let vd = (v_cmd - vamp) / self.tau_amp;
        d[2] = vd;
        d[3] = self.hys_rate * vd.abs() * (self.hys * (vamp - v_mid) - hy);
        let force = self.alpha * (vamp - v_mid - hy);
        let u = phd - vflow;
        d[0] = phd;
        d[1] = (force / self.tr
            - self.k_rot * (ph + self.c3 * ph * ph * ph)
            - self.gamma * u.abs() * u
            - self.b * phd)
            / self.inertia;
    }
}

/// The fibre-optic displacement sensor and the controller's calibration.
pub(super) struct Sensor {
    vp: f64,
    gp: f64,
    g0: f64,
    adc: Adc,
    /// The calibration, linearised about the standoff: volts at zero
    /// displacement and volts per metre.
    v_at0: f64,
    slope: f64,
}

impl Sensor {
    pub(super) fn new(p: &Protocol) -> Result<Self, ProtocolError> {
        let g = |k: &str| p.param(k);
        let mut s = Sensor {
            vp: g("sensor_peak_volts")?,
            gp: g("sensor_peak_gap")?,
            g0: g("sensor_standoff")?,
            adc: Adc {
                range: 10.0,
                bits: g("sensor_bits")? as u32,
                noise: g("sensor_noise")?,
            },
            v_at0: 0.0,
            slope: 0.0,
        };
        s.v_at0 = s.curve(0.0);
        s.slope = (s.curve(1e-6) - s.curve(-1e-6)) / 2e-6;
        Ok(s)
    }

    /// The sensor's output (V) at actuator displacement `x` (m).
    fn curve(&self, x: f64) -> f64 {
        let gap = (self.g0 + x).max(0.0);
        self.vp * (gap / self.gp) * (1.0 - gap / self.gp).exp()
    }

    /// The logged sample at displacement `x` (m), noise and ADC included.
    pub(super) fn read(&self, x: f64, rng: &mut Rng) -> f32 {
        self.adc.read(self.curve(x), rng)
    }

    /// The displacement (m) the controller's calibration reads from a sample.
    pub(super) fn calibrated(&self, sv: f32) -> f64 {
        (sv as f64 - self.v_at0) / self.slope
    }
}
