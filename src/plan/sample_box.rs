//! The box of one step k → k+1, per joint: the paper's searching limit `R(·)` (eq. 10)
//! with more bounds for samples a controller can follow.
//!
//! - **Velocity** (the paper's): `θ_k ± Ts·limit_i(t_k)`, shrunk by [`VELOCITY_MARGIN`]
//!   so that the reported `|θ̇| / limit` is at most 1 rather than 1 + 1 ulp; then made
//!   exact in floating point: each end is moved by ulps towards `θ_k` until `θ_k − lower`
//!   and `upper − θ_k`, as the checker computes them, are within the reach. (With a tiny
//!   `Ts·limit` next to a large `θ`, the relative margin alone is smaller than one ulp of
//!   `θ`.)
//!
//! Unless the time law is the paper's constant one:
//! - **Acceleration**: the step's velocity may differ from the last step's by at most
//!   `Ts·a`, i.e. `θ_{k+1} ∈ θ_k + v_k·Ts ± a·Ts²` (the start is at rest);
//! - **Jerk**: the step's acceleration may differ from the last step's by at most `Ts·j`,
//!   i.e. `θ_{k+1} ∈ θ_k + v_k·Ts + a_k·Ts² ± j·Ts³`. At a gateway's own rate this is
//!   what keeps a searcher's step-to-step noise from asking for more jerk than the
//!   joint has;
//! - **Braking room**: moving towards a position limit, the step's velocity must leave
//!   room to stop before it at `a`: `v² ≤ 2a · (distance left after the step)`.
//!
//! Here `a` and `j` are shares of the joint's limits ([`ACCELERATION_SHARE`],
//! [`JERK_SHARE`]): the smooth motion through the samples (`crate::motion`) rises above
//! the samples' own differences between them, and the rest of each limit is its room.
//!
//! The bounds always meet for a validated task from rest (the velocity limit is held to
//! change slower than the joints can follow). Where they could not, the jerk bound gives
//! way first, then the acceleration bound: the velocity and position bounds always hold,
//! and the step keeps as close to the dropped bound as they allow. The paper's limits
//! are never broken, and the executable motion absorbs the difference.

use crate::robot::Joint;
use crate::task::{ACCELERATION_SHARE, JERK_SHARE};

/// Relative shrink of the velocity reach, to keep rounding inside the limit.
pub(crate) const VELOCITY_MARGIN: f64 = 4e-9;

/// One joint's motion over the last steps: the last step's velocity and the change of
/// velocity from the one before, per second (both 0 at the start, which is at rest).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Recent {
    pub velocity: f64,
    pub acceleration: f64,
}

/// The acceleration and jerk limits the samples are held to (whole limits; the box takes
/// its share).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Rates {
    pub acceleration: f64,
    pub jerk: f64,
}

/// One joint's bounds of one step, and which bound had to give way.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Bounds {
    pub lower: f64,
    pub upper: f64,
    pub acceleration_capped: bool,
}

/// Moves `bound` by ulps towards `theta` until `|theta − bound|` is at most `reach`.
fn within_reach(theta: f64, bound: f64, reach: f64) -> f64 {
    let mut b = bound;
    if b < theta {
        while theta - b > reach {
            b = b.next_up();
        }
    } else {
        while b - theta > reach {
            b = b.next_down();
        }
    }
    b
}

/// The furthest a step may go towards a limit `distance` away and still stop before it
/// at deceleration `a` over steps of `ts`: the positive root of `x²/ts² = 2a(distance −
/// x)`.
fn braking_room(distance: f64, acceleration: f64, ts: f64) -> f64 {
    let half = 0.5 * acceleration * ts * ts;
    (half * half + 2.0 * half * distance.max(0.0)).sqrt() - half
}

/// `[lo, hi]` ∩ `[a, b]`, if not empty.
fn meet((lo, hi): (f64, f64), (a, b): (f64, f64)) -> Option<(f64, f64)> {
    let (l, u) = (lo.max(a), hi.min(b));
    (l <= u).then_some((l, u))
}

/// The bounds of joint `joint` for the step from `theta`, over `ts` under velocity limit
/// `limit` and, when given, the joint's `recent` motion held to the samples' `rates`
/// (without them: the paper's box alone, which needs no recent motion).
pub(crate) fn bounds(
    joint: &Joint,
    theta: f64,
    ts: f64,
    limit: f64,
    smooth: Option<(Recent, Rates)>,
) -> Bounds {
    let reach = ts * limit * (1.0 - VELOCITY_MARGIN);
    let paper = (
        within_reach(theta, theta - reach, reach).max(joint.min),
        within_reach(theta, theta + reach, reach).min(joint.max),
    );
    let Some((recent, rates)) = smooth else {
        return Bounds {
            lower: paper.0,
            upper: paper.1,
            acceleration_capped: false,
        };
    };
    let (a, j) = (
        ACCELERATION_SHARE * rates.acceleration,
        JERK_SHARE * rates.jerk,
    );
    let drift = theta + recent.velocity * ts;
    let turn = a * ts * ts;
    let mut accel = (drift - turn, drift + turn);
    if joint.max.is_finite() {
        accel.1 = accel.1.min(theta + braking_room(joint.max - theta, a, ts));
    }
    if joint.min.is_finite() {
        accel.0 = accel.0.max(theta - braking_room(theta - joint.min, a, ts));
    }
    let curve = drift + recent.acceleration * ts * ts;
    let jerk = (curve - j * ts * ts * ts, curve + j * ts * ts * ts);
    let bounded = meet(paper, accel);
    let chosen = bounded.and_then(|b| meet(b, jerk));
    if let Some((lower, upper)) = chosen {
        return Bounds {
            lower,
            upper,
            acceleration_capped: false,
        };
    }
    // A bound gives way: the point of what remains nearest the dropped one's centre.
    let (box_, aim) = match bounded {
        Some(b) => (b, curve),
        None => (paper, drift),
    };
    let nearest = aim.clamp(box_.0, box_.1);
    Bounds {
        lower: nearest,
        upper: nearest,
        acceleration_capped: true,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::JointKind;
    use proptest::prelude::*;

    fn joint(min: f64, max: f64) -> Joint {
        Joint {
            name: "j".into(),
            kind: JointKind::Revolute,
            min,
            max,
            max_speed: None,
            max_acceleration: 20.0,
            max_jerk: 1e6,
        }
    }

    const RATES: Rates = Rates {
        acceleration: 20.0,
        jerk: 1e6,
    };

    /// A joint moving at `velocity` with no recent change, held to [`RATES`].
    fn moving(velocity: f64) -> Option<(Recent, Rates)> {
        let recent = Recent {
            velocity,
            acceleration: 0.0,
        };
        Some((recent, RATES))
    }

    #[test]
    fn the_tightest_bound_wins() {
        let j = joint(-3.0, 3.0);
        // A wide velocity box: the acceleration bound decides (0.2 rad/s ± 10·0.1 m/s).
        let b = bounds(&j, 0.0, 0.1, 100.0, moving(0.2));
        assert!((b.lower - (0.02 - 0.1)).abs() < 1e-9 && (b.upper - (0.02 + 0.1)).abs() < 1e-9);
        assert!(!b.acceleration_capped);
        // A narrow one: the velocity bound decides.
        let b = bounds(&j, 0.0, 0.1, 0.1, moving(0.0));
        assert!((b.upper - 0.01).abs() < 1e-6 && (b.lower + 0.01).abs() < 1e-6);
        // Near the upper limit there is room only to stop: v²/a ≤ distance left.
        let b = bounds(&j, 2.999, 0.1, 100.0, moving(0.0));
        let x = b.upper - 2.999;
        assert!(
            x > 0.0 && (x / 0.1).powi(2) / 10.0 <= 3.0 - b.upper + 1e-12,
            "{b:?}"
        );
        assert!(b.upper < 3.0);
        // Without rates, the paper's box.
        let b = bounds(&j, 0.0, 0.1, 1.0, None);
        assert_eq!(
            (b.lower, b.upper),
            (
                -0.1 * (1.0 - VELOCITY_MARGIN),
                0.1 * (1.0 - VELOCITY_MARGIN)
            )
        );
    }

    #[test]
    fn the_jerk_bound_holds_the_change_of_acceleration() {
        // At 4 ms with a jerk limit of 20000 rad/s³ (2000 for the samples), from a step
        // that accelerated at 2 rad/s²: the next acceleration is 2 ± 8 rad/s², cut at the
        // samples' 10 rad/s².
        let j = Joint {
            max_jerk: 20000.0,
            ..joint(-3.0, 3.0)
        };
        let rates = Rates {
            acceleration: 20.0,
            jerk: 20000.0,
        };
        let recent = Recent {
            velocity: 0.1,
            acceleration: 2.0,
        };
        let ts = 0.004;
        let b = bounds(&j, 0.0, ts, 100.0, Some((recent, rates)));
        let acceleration = |x: f64| (x / ts - 0.1) / ts;
        assert!((acceleration(b.upper) - 10.0).abs() < 1e-6, "{b:?}");
        assert!((acceleration(b.lower) + 6.0).abs() < 1e-6, "{b:?}");
    }

    #[test]
    fn a_velocity_that_cannot_slow_enough_keeps_the_velocity_limit() {
        // Moving at 5 rad/s into a step whose limit is 1 rad/s, with 10 rad/s² over 0.1 s:
        // the acceleration bound cannot be met; the velocity bound holds.
        let b = bounds(&joint(-3.0, 3.0), 0.0, 0.1, 1.0, moving(5.0));
        assert!(b.acceleration_capped);
        assert!(b.upper - 0.0 <= 0.1 * 1.0);
        assert_eq!(b.lower, b.upper);
    }

    proptest! {
        /// At any magnitude, every joint value inside the box is within `Ts·limit` of
        /// `θ` as the checker computes it, and within the position limits.
        #[test]
        fn the_velocity_box_is_exact_in_floating_point(
            theta in prop_oneof![-1e4..1e4f64, -4.0..4.0f64, Just(std::f64::consts::PI), Just(-std::f64::consts::PI)],
            ts in prop_oneof![1e-4..1e-3f64, 1e-3..1.0f64],
            limit in prop_oneof![1e-9..1e-3f64, 1e-3..1e3f64],
            velocity in -1.0..1.0f64,
            u in 0.0..=1.0f64,
            paper in any::<bool>(),
        ) {
            let j = joint(-1e5, 1e5);
            let rates = Rates { acceleration: 1e12, jerk: 1e15 };
            let recent = Recent { velocity, acceleration: 0.0 };
            let b = bounds(&j, theta, ts, limit, (!paper).then_some((recent, rates)));
            prop_assert!(b.lower <= b.upper);
            for q in [b.lower, b.upper, b.lower + u * (b.upper - b.lower)] {
                let q = q.clamp(b.lower, b.upper);
                let step = (q - theta).abs();
                prop_assert!(step <= ts * limit, "step {step} > {}", ts * limit);
                prop_assert!((step / ts) / limit <= 1.0);
            }
        }
    }
}
