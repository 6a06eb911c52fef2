//! The orientation the path asks of the tip frame: held from the start, fixed, or one per
//! point of a polyline or samples path (slerped between points over the same times),
//! with an optional free axis and the weight of its error against the position error.
//!
//! Validation also refuses what the robot cannot do at all: an arm whose joints all
//! turn about parallel axes (a planar arm) can only turn its tool about that axis, so an
//! orientation that tilts it is a 422 saying so, not a plan flagged at every sample.

use super::path::Between;
use super::request::{OrientationKind, PathRequest};
use crate::kinematics::OrientationGoal;
use crate::robot::Robot;
use crate::validation::{Documented, Problems, Range};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};

/// How far from unit length a quaternion may be and still be normalised.
const UNIT_TOLERANCE: f64 = 1e-6;
/// `rotation_scale` when the request gives none (m/rad): bio_ik's default. An arm of
/// this size moves its tip by about half a metre per radian of joint motion, so at this
/// weight a joint step changes both errors alike, which is what eq. 12 assumes when it
/// sizes BAS's antenna (in radians) by the error (in metres).
const DEFAULT_ROTATION_SCALE: f64 = 0.5;
/// Range of `rotation_scale` (m/rad).
const ROTATION_SCALE: Range = Range::positive(100.0);
/// Largest turn between consecutive per-point orientations (rad): slerp is not defined
/// at a half turn.
const MAX_TURN_BETWEEN_POINTS: f64 = 179.0 * std::f64::consts::PI / 180.0;
/// Axes closer to parallel than this (sine of their angle) count as parallel.
const PARALLEL: f64 = 1e-9;

/// The validated orientation target of a path.
#[derive(Debug, Clone, PartialEq)]
pub struct Orientation {
    target: Target,
    free_axis: Option<Vector3<f64>>,
    /// Weight of the orientation error (m/rad).
    scale: f64,
}

/// The orientation over time.
#[derive(Debug, Clone, PartialEq)]
enum Target {
    /// The same throughout (`hold` and `fixed`).
    Fixed(UnitQuaternion<f64>),
    /// One per polyline vertex, at the vertices' times.
    Polyline(Vec<UnitQuaternion<f64>>, Vec<f64>),
    /// One per sample.
    Samples(Vec<UnitQuaternion<f64>>),
}

/// The orientation of `qs` at `at`, slerped between points.
fn between(qs: &[UnitQuaternion<f64>], at: Between) -> UnitQuaternion<f64> {
    match at {
        Between::At(i) => qs[i],
        Between::Along(i, u) => slerp(&qs[i], &qs[i + 1], u),
    }
}

/// `a` turned towards `b` by the fraction `u` of the shortest way.
fn slerp(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>, u: f64) -> UnitQuaternion<f64> {
    // Validation keeps consecutive targets short of a half turn, where slerp is undefined.
    a.try_slerp(b, u, 1e-12).unwrap_or(*a)
}

impl Orientation {
    /// The orientation at path time `tau` of a plan sampled every `ts` (as
    /// [`super::Path::at_progress`]).
    pub fn at_progress(&self, tau: f64, ts: f64) -> UnitQuaternion<f64> {
        match &self.target {
            Target::Fixed(q) => *q,
            Target::Polyline(qs, times) => between(qs, Between::timed(times, tau)),
            Target::Samples(qs) => between(qs, Between::sampled(qs.len(), tau, ts)),
        }
    }

    /// The orientation of sample `k` at time `t` (as [`super::Path::at`]).
    pub fn at(&self, k: usize, t: f64) -> UnitQuaternion<f64> {
        match &self.target {
            Target::Samples(qs) => qs[k.min(qs.len() - 1)],
            _ => self.at_progress(t, 1.0),
        }
    }

    /// The goal of a sample whose target orientation is `q`.
    pub fn goal(&self, q: &UnitQuaternion<f64>) -> OrientationGoal {
        OrientationGoal::new(q, self.free_axis)
    }

    /// Weight of the orientation error against the position error (m/rad).
    pub fn scale(&self) -> f64 {
        self.scale
    }

    /// Every target orientation the path names (one for `hold` and `fixed`).
    fn targets(&self) -> &[UnitQuaternion<f64>] {
        match &self.target {
            Target::Fixed(q) => std::slice::from_ref(q),
            Target::Polyline(qs, _) | Target::Samples(qs) => qs,
        }
    }
}

/// A unit quaternion `[w, x, y, z]` at `pointer`, normalised, or `None` (recorded).
fn unit_quaternion(p: &mut Problems, pointer: &str, q: [f64; 4]) -> Option<UnitQuaternion<f64>> {
    if q.iter().any(|v| !v.is_finite()) {
        p.push(pointer, "must hold four finite numbers [w, x, y, z]");
        return None;
    }
    let quat = Quaternion::new(q[0], q[1], q[2], q[3]);
    let length = quat.norm();
    if (length - 1.0).abs() > UNIT_TOLERANCE {
        p.push(
            pointer,
            format!("must be a unit quaternion [w, x, y, z] (length 1 within {UNIT_TOLERANCE}; got {length})"),
        );
        return None;
    }
    Some(UnitQuaternion::from_quaternion(quat))
}

/// What an orientation is checked against, once each part is valid.
pub(crate) struct Context<'a> {
    /// The robot.
    pub robot: &'a Robot,
    /// Its start configuration.
    pub start: &'a [f64],
    /// The orientation band (rad).
    pub orientation_band: f64,
    /// Whether the time law is rest to rest.
    pub rest_to_rest: bool,
}

/// The validated orientation of `path` for the context's robot from its start
/// configuration, accepted within its orientation band. A `rest_to_rest` plan must start on its orientation path, as
/// it starts at rest: a joint at rest cannot also close a gap within the acceleration
/// bounds and stay on the path. Without a context (its problems recorded) the
/// orientation's own fields are still checked, and the result is `None`.
pub(crate) fn validate_orientation(
    p: &mut Problems,
    path: &PathRequest,
    context: Option<Context>,
) -> Option<Orientation> {
    let req = path.orientation()?;
    const AT: &str = "/path/orientation";
    // The context with the start configuration's orientation.
    let started = context.map(|c| {
        let frame = c.robot.chain().frame(c.start).0;
        let orientation = UnitQuaternion::from_rotation_matrix(
            &nalgebra::Rotation3::from_matrix_unchecked(frame),
        );
        (c, orientation)
    });
    let misplaced = |p: &mut Problems, field: &str, kind: &str| {
        p.push(
            format!("{AT}/{field}"),
            format!("is not taken by type '{kind}'"),
        );
    };
    let target = match req.kind {
        OrientationKind::Hold => {
            for (given, field) in [
                (req.quaternion.is_some(), "quaternion"),
                (req.quaternions.is_some(), "quaternions"),
            ] {
                if given {
                    misplaced(p, field, "hold");
                }
            }
            started.as_ref().map(|&(_, q)| Target::Fixed(q))
        }
        OrientationKind::Fixed => {
            if req.quaternions.is_some() {
                misplaced(p, "quaternions", "fixed");
            }
            match req.quaternion {
                Some(q) => unit_quaternion(p, &format!("{AT}/quaternion"), q).map(Target::Fixed),
                None => {
                    p.push(format!("{AT}/quaternion"), "is required by type 'fixed'");
                    None
                }
            }
        }
        OrientationKind::Points => {
            if req.quaternion.is_some() {
                misplaced(p, "quaternion", "points");
            }
            per_point(p, path, req.quaternions.as_deref())
        }
    };
    let free_axis = req.free_axis.and_then(|a| {
        let v = p
            .point(&format!("{AT}/free_axis"), a, 1e3)
            .map(Vector3::from)?;
        let axis = v.try_normalize(1e-12);
        if axis.is_none() {
            p.push(format!("{AT}/free_axis"), "must not be the zero vector");
        }
        axis
    });
    let scale = match req.rotation_scale {
        Some(s) => p.within(&format!("{AT}/rotation_scale"), s, ROTATION_SCALE),
        None => Some(DEFAULT_ROTATION_SCALE),
    };
    let o = Orientation {
        target: target?,
        free_axis: if req.free_axis.is_some() {
            Some(free_axis?)
        } else {
            None
        },
        scale: scale?,
    };
    let (c, start_orientation) = started?;
    let orientation_band = c.orientation_band;
    check_reachable(
        p,
        &o,
        c.robot,
        c.start,
        &start_orientation,
        orientation_band,
    );
    if c.rest_to_rest {
        let first = OrientationGoal::new(&o.at_progress(0.0, 1.0), o.free_axis);
        let off = first.angle(&start_orientation.to_rotation_matrix().into_inner());
        if off > orientation_band {
            p.push(
                AT,
                format!(
                    "under the rest_to_rest time law the plan starts at rest on the path, but the first target orientation is {:.3}° from the start configuration's (orientation_band {orientation_band} rad): start from a configuration with that orientation, use type 'hold', ask an \"approach\" to it, or use timing {{\"law\": \"constant\"}}, whose first samples may converge",
                    off.to_degrees()
                ),
            );
        }
    }
    Some(o)
}

/// The per-point orientations of a polyline or samples path: one per point, unit, and
/// consecutive ones less than [`MAX_TURN_BETWEEN_POINTS`] apart.
fn per_point(
    p: &mut Problems,
    path: &PathRequest,
    quaternions: Option<&[[f64; 4]]>,
) -> Option<Target> {
    const AT: &str = "/path/orientation/quaternions";
    let (points, times) = match path {
        PathRequest::Polyline(l) => (l.points.len(), Some(&l.times)),
        PathRequest::Samples(s) => (s.points.len(), None),
        _ => {
            p.push(
                "/path/orientation/type",
                "'points' needs a polyline or samples path, whose points it follows",
            );
            return None;
        }
    };
    let Some(qs) = quaternions else {
        p.push(AT, "is required by type 'points'");
        return None;
    };
    if qs.len() != points {
        p.push(
            AT,
            format!(
                "must hold one orientation per path point ({points}), got {}",
                qs.len()
            ),
        );
        return None;
    }
    let checked: Vec<_> = qs
        .iter()
        .enumerate()
        .map(|(i, q)| unit_quaternion(p, &format!("{AT}/{i}"), *q))
        .collect();
    let qs: Vec<UnitQuaternion<f64>> = checked.into_iter().collect::<Option<_>>()?;
    let mut ok = true;
    for (i, pair) in qs.windows(2).enumerate() {
        let turn = pair[0].angle_to(&pair[1]);
        if turn > MAX_TURN_BETWEEN_POINTS {
            p.push(
                format!("{AT}/{}", i + 1),
                format!(
                    "must turn less than 179° from the orientation before it (turns {:.1}°): slerp between half-turned orientations is not defined",
                    turn.to_degrees()
                ),
            );
            ok = false;
        }
    }
    ok.then(|| match times {
        Some(times) => Target::Polyline(qs, times.clone()),
        None => Target::Samples(qs),
    })
}

/// Refuses a target the robot cannot reach from `start` by any joint motion: when all of
/// its revolute joints turn about one axis `u` (a planar arm; axes parallel at one
/// configuration stay parallel at all, since turning about `u` keeps them along it), the
/// tool can only turn about `u`, so a target that tilts `u`'s image by more than the
/// band is impossible.
fn check_reachable(
    p: &mut Problems,
    o: &Orientation,
    robot: &Robot,
    start: &[f64],
    start_orientation: &UnitQuaternion<f64>,
    band: f64,
) {
    let dof = robot.dof();
    let (mut columns, mut axes) = (vec![Vector3::zeros(); dof], vec![Vector3::zeros(); dof]);
    robot.chain().pose_jacobian(start, &mut columns, &mut axes);
    let turning: Vec<Vector3<f64>> = axes.iter().filter_map(|a| a.try_normalize(1e-12)).collect();
    let u = turning.first().copied();
    if turning
        .iter()
        .any(|a| a.cross(&u.unwrap_or(*a)).norm() > PARALLEL)
    {
        return;
    }
    let r0 = start_orientation.to_rotation_matrix().into_inner();
    for (i, q) in o.targets().iter().enumerate() {
        let r = q.to_rotation_matrix().into_inner();
        // How far the target is from every orientation the robot can take.
        let tilt = match (u, o.free_axis) {
            (Some(u), Some(a)) => ((u.dot(&(r * a))).clamp(-1.0, 1.0).acos()
                - (u.dot(&(r0 * a))).clamp(-1.0, 1.0).acos())
            .abs(),
            (Some(u), None) => (r * r0.transpose() * u).angle(&u),
            (None, _) => OrientationGoal::new(q, o.free_axis).angle(&r0),
        };
        if tilt > band {
            let turns = match u {
                Some(u) => format!(
                    "can only turn its tool about one axis ([{:.3}, {:.3}, {:.3}] in the base frame)",
                    u.x, u.y, u.z
                ),
                None => "cannot turn its tool at all".to_owned(),
            };
            let which = if o.targets().len() > 1 {
                format!("orientation {i}")
            } else {
                "the orientation".to_owned()
            };
            p.push(
                "/path/orientation",
                format!(
                    "robot '{}' {turns}, so it cannot hold {which}: it is {:.2}° away from any orientation the robot can take",
                    robot.id(),
                    tilt.to_degrees()
                ),
            );
            return;
        }
    }
}

/// The documented bounds of the orientation request.
pub(crate) fn documented() -> Vec<Documented> {
    vec![
        Documented::number("OrientationRequest", "rotation_scale", ROTATION_SCALE),
        Documented::length("OrientationRequest", "quaternion", 4),
        Documented::length("OrientationRequest", "free_axis", 3),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slerp_takes_the_shortest_way_at_constant_speed() {
        let a = UnitQuaternion::from_euler_angles(0.1, 0.2, 0.3);
        let turn = UnitQuaternion::from_scaled_axis(Vector3::new(0.0, 0.6, 0.8) * 1.2);
        let b = turn * a;
        // The same rotation with the opposite sign is interpolated the same short way.
        let minus_b = UnitQuaternion::new_unchecked(-b.into_inner());
        for other in [b, minus_b] {
            let m = slerp(&a, &other, 0.25);
            assert!((m.angle_to(&a) - 0.3).abs() < 1e-12);
            assert!((m.angle_to(&b) - 0.9).abs() < 1e-12);
        }
    }
}
