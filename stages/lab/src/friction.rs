//! Bearing friction shared by the twins: the LuGre bristle model
//! (Canudas de Wit et al. 1995), whose Coulomb, stiction and Stribeck levels
//! set the steady friction `g(v)` and whose bristles give presliding.

/// Rate of the mean bristle deflection, `ż = v − σ0 |v| z / g(v)`.
///
/// A frictionless bearing (Coulomb and stiction torque zero, so `g = 0` and
/// `σ0 = 0`) has no bristles to deflect: `ż = v` keeps `z` finite where the
/// formula would give 0/0. For `g > 0` this is the formula, bit for bit.
#[inline(always)]
pub fn bristle_rate(v: f64, z: f64, g: f64, sigma0: f64) -> f64 {
    if g > 0.0 {
        v - sigma0 * v.abs() * z / g
    } else {
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bristles_settle_at_the_steady_friction_and_vanish_without_friction() {
        // steady sliding: ż = 0 at z = g/σ0 · sign(v), so σ0 z = g
        let (g, sigma0, v) = (4e-4, 0.08, 0.3);
        let z = g / sigma0;
        assert!(bristle_rate(v, z, g, sigma0).abs() < 1e-15);
        assert!(bristle_rate(-v, -z, g, sigma0).abs() < 1e-15);
        // frictionless: finite, and σ0 z = 0 whatever z is
        let r = bristle_rate(v, 0.0, 0.0, 0.0);
        assert_eq!(r, v);
        assert!(r.is_finite());
    }
}
