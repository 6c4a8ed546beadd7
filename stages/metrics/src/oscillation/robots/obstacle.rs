//! A wing that meets a rigid block (Fig 3.11): the motion before the block
//! is inserted, the instant the post meets it, how long the wing takes to
//! stop, the command held meanwhile and the motion after the restart.

use serde::Serialize;

use super::{Record, RobotOptions, SteadyMotion, before_after};
use crate::MetricError;
use crate::oscillation::{Regime, classify, time_to_stop};

/// A rigid block in the post's path at `angle` (rad) between two times.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Block {
    pub insert_s: f64,
    pub remove_s: f64,
    pub angle: f64,
}

/// A collision with a block (Fig 3.11).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Collision {
    pub regime: Regime,
    pub before: SteadyMotion,
    pub after: SteadyMotion,
    /// When the post meets the block (s), see [`contact_time`].
    pub contact_s: Option<f64>,
    /// Time from the contact until the wing stays within `stop_tol` over
    /// every half-period window up to the block's removal (s); `None` if it
    /// does not stop.
    pub stop_s: Option<f64>,
    /// `stop_s` in periods of the motion before the block; ∞ if it does not
    /// stop, NaN if there was no steady motion before it.
    pub stop_periods: f64,
    /// Bounds of `stop_periods` from the record's resolution q: a range read
    /// from quantised samples is the true range within ±q (each extreme
    /// within ±q/2), so the true range is below the tolerance when the read
    /// one is below tol − q (surely) and only if it is below tol + q; the
    /// stop times at those two tolerances bracket the true one. The bracket
    /// is wide when the wing, pressed against the block, still moves by a
    /// good part of the tolerance (a synchronous drive keeps pushing it). NaN
    /// bounds when either stop does not occur or the record has no resolution.
    pub stop_periods_bounds: (f64, f64),
}

/// The instant the post meets the block: the first crossing of the block's
/// angle after its insertion *into* the side the wing rests on when the block
/// is removed (the post presses slightly into the block, so it rests just
/// across its angle). An outward swing past the block's angle before the
/// block arrives behind the post crosses the other way and is not a contact.
/// Without such a crossing, the first crossing of either kind.
pub fn contact_time(t: &[f64], x: &[f64], b: &Block) -> Option<f64> {
    let i0 = t.partition_point(|&v| v < b.insert_s);
    let i1 = t.partition_point(|&v| v < b.remove_s);
    if i1 < i0 + 2 {
        return None;
    }
    // +1 at or above the block's angle, −1 below it
    let side = |v: f64| if v >= b.angle { 1.0 } else { -1.0 };
    let rest_side = side(x[i1 - 1]);
    let crossing = |into: Option<f64>| {
        (i0 + 1..i1).find_map(|i| {
            let (from, to) = (side(x[i - 1]), side(x[i]));
            (from != to && into.is_none_or(|s| to == s)).then(|| {
                let (a, c) = (x[i - 1] - b.angle, x[i] - b.angle);
                t[i - 1] + a / (a - c) * (t[i] - t[i - 1])
            })
        })
    };
    crossing(Some(rest_side)).or_else(|| crossing(None))
}

/// Motion before the block, the contact, the stop, and the motion after the
/// restart (`t_restart`: the block's removal or a later perturbation).
pub fn collision(
    r: &Record,
    t_start: f64,
    block: &Block,
    t_restart: f64,
    o: &RobotOptions,
) -> Result<Collision, MetricError> {
    let [before, after] = before_after(r, block.insert_s, t_restart, o.cycles.min_pp);
    let contact_s = contact_time(r.t, r.angle, block);
    let period = 1.0 / before.f.value;
    let stop_s = match contact_s {
        Some(tc) if period.is_finite() => {
            time_to_stop(r.t, r.angle, tc, block.remove_s, 0.5 * period, o.stop_tol)?
        }
        _ => None,
    };
    let stop_periods = if !period.is_finite() {
        f64::NAN
    } else {
        stop_s.map_or(f64::INFINITY, |s| s / period)
    };
    let stop_at = |tol: f64| -> Result<f64, MetricError> {
        Ok(match contact_s {
            Some(tc) if period.is_finite() && tol > 0.0 && r.resolution > 0.0 => {
                time_to_stop(r.t, r.angle, tc, block.remove_s, 0.5 * period, tol)?
                    .map_or(f64::NAN, |s| s / period)
            }
            _ => f64::NAN,
        })
    };
    let stop_periods_bounds = (
        stop_at(o.stop_tol + r.resolution)?,
        stop_at(o.stop_tol - r.resolution)?,
    );
    Ok(Collision {
        regime: classify(&r.cycles, t_start, r.end(), &o.regime),
        before,
        after,
        contact_s,
        stop_s,
        stop_periods,
        stop_periods_bounds,
    })
}

impl Collision {
    /// When the wing is held still (s): the contact plus the time it took to
    /// stop (`stop_s` is a duration from the contact, not an instant).
    pub fn held_from(&self) -> Option<f64> {
        Some(self.contact_s? + self.stop_s?)
    }
}

/// Range (max − min) of a logged signal over `[a, b)`; NaN without samples.
pub fn range_over(t: &[f64], v: &[f64], a: f64, b: f64) -> f64 {
    let (lo, hi) = t
        .iter()
        .zip(v)
        .filter(|(t, _)| **t >= a && **t < b)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |r, (_, &v)| {
            (r.0.min(v), r.1.max(v))
        });
    if hi >= lo { hi - lo } else { f64::NAN }
}

/// Fig 3.11: the range of the actuator command `(t, cmd)` over the motion
/// before the block (`[insert/2, insert)`, the window of the motion before)
/// and while the block holds the wing: from a tenth of the held time after
/// the wing stopped (the dSA filter rings down for tens of ms after the
/// velocity reaches zero) to the block's removal. A wing that never stops is
/// "held" from its contact on. `None` without a contact.
pub fn command_ranges(t: &[f64], cmd: &[f64], block: &Block, c: &Collision) -> Option<(f64, f64)> {
    let held = c.held_from().or(c.contact_s)?;
    let from = held + 0.1 * (block.remove_s - held);
    Some((
        range_over(t, cmd, 0.5 * block.insert_s, block.insert_s),
        range_over(t, cmd, from, block.remove_s),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::oscillation::robots::tests::{encoder, grid, opts};
    use std::f64::consts::PI;

    /// A wing at 5 Hz, ±40°, meets a block at +20° on its way back at
    /// `t_c`: it presses 0.5° into it for 5 ms, bounces 5° off it for 60 ms
    /// and rests pressed into it until the block goes at 12 s. The block
    /// arrived behind it while it swung outwards, after crossing +20° going up.
    fn collided(t_c: f64) -> (Vec<f64>, Vec<f64>) {
        let t = grid(1000.0, 14.0);
        let b = 20f64.to_radians();
        let pressed = b - 0.5f64.to_radians();
        let x: Vec<f64> = t
            .iter()
            .map(|&s| {
                let v = if s < t_c {
                    40f64.to_radians() * (2.0 * PI * 5.0 * s).sin()
                } else if s < t_c + 0.005 {
                    pressed
                } else if s < t_c + 0.065 {
                    b + 5f64.to_radians() * (PI * (s - t_c - 0.005) / 0.06).sin()
                } else if s < 12.0 {
                    pressed
                } else {
                    40f64.to_radians() * (2.0 * PI * 5.0 * (s - 12.0) + 0.5).sin()
                };
                encoder(v)
            })
            .collect();
        (t, x)
    }

    /// A 5 Hz wing meeting a block at +20° inserted at 10 s (removed at
    /// 12 s): the contact time, the record and the block.
    fn blocked() -> (f64, Vec<f64>, Vec<f64>, Block) {
        let t_c = 10.0 + (0.5 - (0.5f64).asin() / PI) / 5.0;
        let (t, x) = collided(t_c);
        let b = Block {
            insert_s: 10.0,
            remove_s: 12.0,
            angle: 20f64.to_radians(),
        };
        (t_c, t, x, b)
    }

    #[test]
    fn contact_is_the_return_onto_the_block_not_the_outward_swing() {
        // the wing crosses +20° going up at 10.0138 s, peaks at 10.05 s and
        // comes back down through +20° at 10.0862 s: that is the contact
        let (t_c, t, x, b) = blocked();
        let c = contact_time(&t, &x, &b).unwrap();
        assert!((c - t_c).abs() < 2e-3, "{c} vs {t_c}");
        let r = Record::new(&t, &x, &opts().cycles).unwrap();
        let col = collision(&r, 0.6, &b, 12.0, &opts()).unwrap();
        // stops when the bounce (5° high, 60 ms) is over
        let stop = col.stop_s.unwrap();
        assert!((stop - 0.065).abs() < 0.01, "{col:?}");
        assert!((col.stop_periods - 0.325).abs() < 0.05, "{col:?}");
        // without a resolution no bounds; with one they bracket the estimate
        assert!(col.stop_periods_bounds.0.is_nan());
        let q = 2.0 * PI / 4096.0;
        let rq = Record::new(&t, &x, &opts().cycles)
            .unwrap()
            .with_resolution(q);
        let cq = collision(&rq, 0.6, &b, 12.0, &opts()).unwrap();
        let (lo, hi) = cq.stop_periods_bounds;
        assert!(lo <= cq.stop_periods && cq.stop_periods <= hi, "{cq:?}");
        assert!((col.before.f.value - 5.0).abs() < 0.01);
        assert!((col.after.f.value - 5.0).abs() < 0.01);
    }

    /// The held window starts when the wing has stopped: at the contact plus
    /// the stop time. (It was taken from the stop *duration* as if it were an
    /// instant, so the "held" window began near t = 1 s and contained all the
    /// flapping before the block: identical command ranges before and while
    /// held, whatever the controller did.)
    #[test]
    fn command_range_while_held_is_measured_after_the_stop() {
        let (t_c, t, x, b) = blocked();
        let r = Record::new(&t, &x, &opts().cycles).unwrap();
        let col = collision(&r, 0.6, &b, 12.0, &opts()).unwrap();
        let held = col.held_from().unwrap();
        assert!((held - (t_c + 0.065)).abs() < 0.01, "{held}");
        // a dSA-like command: ±1 N m while flapping, ringing down after the
        // contact with a 20 ms time constant, zero while held, back after 12 s
        let cmd: Vec<f64> = t
            .iter()
            .map(|&s| {
                if s < t_c {
                    (2.0 * PI * 5.0 * s).cos()
                } else if s < 12.0 {
                    (-(s - t_c) / 0.02).exp()
                } else {
                    (2.0 * PI * 5.0 * s).cos()
                }
            })
            .collect();
        let (before, while_held) = command_ranges(&t, &cmd, &b, &col).unwrap();
        assert!((before - 2.0).abs() < 1e-3, "{before}");
        assert!(while_held < 1e-3 * before, "{while_held}");
        // a command that keeps going keeps its range
        let sync: Vec<f64> = t
            .iter()
            .map(|&s| 0.1 * (2.0 * PI * 2.3 * s).sin())
            .collect();
        let (b0, h0) = command_ranges(&t, &sync, &b, &col).unwrap();
        assert!((h0 / b0 - 1.0).abs() < 1e-3, "{b0} {h0}");
        assert!(range_over(&t, &cmd, 20.0, 21.0).is_nan());
    }

    #[test]
    fn a_wing_that_keeps_flapping_never_stops() {
        let t = grid(1000.0, 14.0);
        let x: Vec<f64> = t
            .iter()
            .map(|&s| encoder(0.5 * (2.0 * PI * 5.0 * s).sin()))
            .collect();
        let r = Record::new(&t, &x, &opts().cycles).unwrap();
        let b = Block {
            insert_s: 10.0,
            remove_s: 12.0,
            angle: 20f64.to_radians(),
        };
        let col = collision(&r, 0.6, &b, 12.0, &opts()).unwrap();
        assert!(col.contact_s.is_some());
        assert_eq!(col.stop_s, None);
        assert!(col.stop_periods.is_infinite());
    }
}
