//! Desired end-effector paths `p_d(t)`: the paper's circle (eq. 14), straight lines,
//! timed polylines, and explicit per-sample targets. A validated [`Path`] is total: it
//! answers a finite point for every sample of its task.

use super::request::{CircleRequest, LineRequest, PathRequest, PolylineRequest, SamplesRequest};
use super::timing::{MAX_DURATION_S, Timing};
use crate::kinematics::sin_cos_x2;
use crate::validation::{Documented, Problems, Range};
use nalgebra::Vector3;
use std::f64::consts::TAU;
use wide::f64x2;

/// Largest coordinate accepted anywhere in a path or workspace (m).
pub const MAX_COORDINATE_M: f64 = 1_000.0;
/// Range of every coordinate (m).
pub(crate) const COORDINATE: Range = Range::closed(-MAX_COORDINATE_M, MAX_COORDINATE_M);
/// Most vertices in a polyline path.
const MAX_POLYLINE_POINTS: usize = 100_000;
/// Range of a circle's diameter (m).
const DIAMETER: Range = Range::positive(MAX_COORDINATE_M);
/// Range of a circle's period (s).
const PERIOD: Range = Range::positive(MAX_DURATION_S);
/// Range of a polyline's times (s).
const TIME: Range = Range::closed(0.0, MAX_DURATION_S);

/// A validated path.
#[derive(Debug, Clone, PartialEq)]
pub enum Path {
    /// `center + r·cos(2πt/period)·a + r·sin(2πt/period)·b`, with `a ⟂ b` unit vectors.
    Circle(Circle),
    /// From `from` at t = 0 to `to` at t = `duration`, at constant speed.
    Line {
        /// Start (m).
        from: Vector3<f64>,
        /// End (m).
        to: Vector3<f64>,
        /// Time to reach `to` (s): the task's duration.
        duration: f64,
    },
    /// Through `points` at strictly increasing `times`, linear in between, holding the
    /// first point before its time and the last point after it.
    Polyline {
        /// Vertices (m).
        points: Vec<Vector3<f64>>,
        /// Their times (s), strictly increasing.
        times: Vec<f64>,
    },
    /// One explicit target per sample, sample 0 first.
    Samples(Vec<Vector3<f64>>),
}

/// A circle of the paper's eq. 14, run at constant speed.
#[derive(Debug, Clone, PartialEq)]
pub struct Circle {
    /// Centre `p0` (m).
    pub center: Vector3<f64>,
    /// Radius `D/2` (m).
    pub radius: f64,
    /// First in-plane direction, unit length.
    pub a: Vector3<f64>,
    /// Second in-plane direction, unit length, perpendicular to `a`.
    pub b: Vector3<f64>,
    /// Time of one revolution (s).
    pub period: f64,
}

impl Circle {
    /// The angle at path time `t` (rad).
    fn angle(&self, t: f64) -> f64 {
        TAU * t / self.period
    }

    /// The point at the angle whose sine and cosine are `(s, c)`.
    fn point(&self, (s, c): (f64, f64)) -> Vector3<f64> {
        self.center + self.a * (self.radius * c) + self.b * (self.radius * s)
    }
}

/// Where a path time falls among timed points: on one, or a fraction of the way from
/// one to the next. Positions interpolate linearly between points, orientations by slerp.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Between {
    /// At point `i`.
    At(usize),
    /// The fraction `u` (in (0, 1)) of the way from point `i` to point `i + 1`.
    Along(usize, f64),
}

impl Between {
    /// Time `t` among points at strictly increasing `times`, held at the first point
    /// before its time and at the last after its.
    pub(crate) fn timed(times: &[f64], t: f64) -> Self {
        let i = times.partition_point(|&ti| ti <= t);
        if i == 0 {
            Between::At(0)
        } else if i == times.len() {
            Between::At(i - 1)
        } else {
            Between::Along(i - 1, (t - times[i - 1]) / (times[i] - times[i - 1]))
        }
    }

    /// Path time `tau` among `n` per-sample points, one every `ts`.
    pub(crate) fn sampled(n: usize, tau: f64, ts: f64) -> Self {
        let u = (tau / ts).max(0.0);
        let k = (u.floor() as usize).min(n - 1);
        let frac = u - k as f64;
        if k + 1 < n && frac > 0.0 {
            Between::Along(k, frac)
        } else {
            Between::At(k)
        }
    }
}

impl Path {
    /// The target at path time `tau` of a plan sampled every `ts`: as [`Path::at`], and
    /// for per-sample targets the straight line between the two samples around
    /// `tau / ts`.
    pub fn at_progress(&self, tau: f64, ts: f64) -> Vector3<f64> {
        match self {
            Path::Samples(points) => lerp(points, Between::sampled(points.len(), tau, ts)),
            _ => self.at(0, tau),
        }
    }

    /// [`Path::at_progress`] at two path times: for the many points between samples
    /// at which the plan measures its path deviation. A circle takes both sines and
    /// cosines from one SIMD kernel (within a couple of ulp of the standard library's,
    /// which the samples' own targets keep).
    pub fn at_progress_pair(&self, tau: [f64; 2], ts: f64) -> [Vector3<f64>; 2] {
        match self {
            Path::Circle(circle) => {
                let (s, c) = sin_cos_x2(f64x2::from(tau.map(|t| circle.angle(t))));
                let (s, c) = (s.to_array(), c.to_array());
                [0, 1].map(|l| circle.point((s[l], c[l])))
            }
            _ => tau.map(|t| self.at_progress(t, ts)),
        }
    }

    /// The target of sample `k`, at time `t = k·Ts`.
    pub fn at(&self, k: usize, t: f64) -> Vector3<f64> {
        match self {
            Path::Circle(circle) => circle.point(circle.angle(t).sin_cos()),
            Path::Line { from, to, duration } => from + (to - from) * (t / duration).min(1.0),
            Path::Polyline { points, times } => lerp(points, Between::timed(times, t)),
            Path::Samples(points) => points[k.min(points.len() - 1)],
        }
    }
}

/// The point of `points` at `at`, linear between points.
fn lerp(points: &[Vector3<f64>], at: Between) -> Vector3<f64> {
    match at {
        Between::At(i) => points[i],
        Between::Along(i, u) => points[i] + (points[i + 1] - points[i]) * u,
    }
}

/// The validated path of a request over the time grid `timing`. Without a valid grid
/// (its problems recorded) the path's own fields are still checked, so that a request
/// hears of all its problems at once, and the result is `None`.
pub(crate) fn validate_path(
    p: &mut Problems,
    req: &PathRequest,
    timing: Option<Timing>,
) -> Option<Path> {
    const M: f64 = MAX_COORDINATE_M;
    let duration = timing.map(|t| t.duration);
    match req {
        PathRequest::Circle(CircleRequest {
            center,
            diameter,
            a,
            b,
            period,
            ..
        }) => {
            let c = p.point("/path/center", *center, M);
            let d = p.within("/path/diameter", *diameter, DIAMETER);
            let av = p.point("/path/a", *a, M);
            let bv = p.point("/path/b", *b, M);
            let period = match period {
                Some(v) => p.within("/path/period", *v, PERIOD),
                None => duration,
            };
            let (av, bv) = (vec3(av?), vec3(bv?));
            let (na, nb) = (av.norm(), bv.norm());
            if na < 1e-12 {
                p.push("/path/a", "must not be the zero vector");
            }
            if nb < 1e-12 {
                p.push("/path/b", "must not be the zero vector");
            }
            if na < 1e-12 || nb < 1e-12 {
                return None;
            }
            let (ua, ub) = (av / na, bv / nb);
            if ua.dot(&ub).abs() > 1e-9 {
                p.push("/path/b", "must be perpendicular to /path/a");
                return None;
            }
            Some(Path::Circle(Circle {
                center: vec3(c?),
                radius: d? / 2.0,
                a: ua,
                b: ub,
                period: period?,
            }))
        }
        PathRequest::Line(LineRequest { from, to, .. }) => {
            let f = p.point("/path/from", *from, M);
            let t = p.point("/path/to", *to, M);
            Some(Path::Line {
                from: vec3(f?),
                to: vec3(t?),
                duration: duration?,
            })
        }
        PathRequest::Polyline(PolylineRequest { points, times, .. }) => {
            if points.is_empty() || points.len() > MAX_POLYLINE_POINTS {
                p.push(
                    "/path/points",
                    format!(
                        "must hold 1 to {MAX_POLYLINE_POINTS} points (got {})",
                        points.len()
                    ),
                );
            }
            if times.len() != points.len() {
                p.push(
                    "/path/times",
                    format!(
                        "must hold one time per point ({}), got {}",
                        points.len(),
                        times.len()
                    ),
                );
            }
            let pts = validate_points(p, points);
            let mut ok = !points.is_empty()
                && points.len() <= MAX_POLYLINE_POINTS
                && times.len() == points.len();
            for (i, &t) in times.iter().enumerate() {
                ok &= p.within(&format!("/path/times/{i}"), t, TIME).is_some();
                if i > 0 && t.is_finite() && t <= times[i - 1] {
                    p.push(
                        format!("/path/times/{i}"),
                        "must be greater than the previous time",
                    );
                    ok = false;
                }
            }
            let pts = pts.filter(|_| ok)?;
            Some(Path::Polyline {
                points: pts,
                times: times.clone(),
            })
        }
        PathRequest::Samples(SamplesRequest { points, .. }) => {
            let n = timing.map(|t| t.samples);
            if let Some(n) = n.filter(|&n| n != points.len()) {
                p.push(
                    "/path/points",
                    format!("must hold one target per sample (duration/sample_interval + 1 = {n}), got {}", points.len()),
                );
                return None;
            }
            let points = validate_points(p, points);
            n.and(points).map(Path::Samples)
        }
    }
}

/// Every point of `/path/points`, or `None` (with the bad ones recorded).
fn validate_points(p: &mut Problems, points: &[[f64; 3]]) -> Option<Vec<Vector3<f64>>> {
    let checked: Vec<_> = points
        .iter()
        .enumerate()
        .map(|(i, pt)| p.point(&format!("/path/points/{i}"), *pt, MAX_COORDINATE_M))
        .collect();
    checked.into_iter().map(|v| v.map(vec3)).collect()
}

fn vec3(v: [f64; 3]) -> Vector3<f64> {
    Vector3::from(v)
}

/// The documented bounds of the path kinds.
pub(crate) fn documented() -> Vec<Documented> {
    let mut out = vec![
        Documented::number("CircleRequest", "diameter", DIAMETER),
        Documented::number("CircleRequest", "period", PERIOD),
        Documented::number("PolylineRequest", "times[]", TIME),
    ];
    for (schema, properties) in [
        ("CircleRequest", &["center[]", "a[]", "b[]"][..]),
        ("LineRequest", &["from[]", "to[]"]),
        ("WorkspaceRequest", &["min[]", "max[]"]),
    ] {
        out.extend(
            properties
                .iter()
                .map(|p| Documented::number(schema, p, COORDINATE)),
        );
        // Each is a point or direction in space: exactly three coordinates.
        out.extend(
            properties
                .iter()
                .map(|p| Documented::length(schema, p.trim_end_matches("[]"), 3)),
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Without a valid time grid each kind of path still has its own fields checked and
    /// named, and no path is built; with one, the same good path is built.
    #[test]
    fn a_path_is_checked_without_a_time_grid() {
        let grid = Timing {
            duration: 1.0,
            sample_interval: 0.5,
            samples: 3,
        };
        let check = |json: &str, timing| {
            let req: PathRequest = serde_json::from_str(json).expect("path request");
            let mut p = Problems::default();
            let built = validate_path(&mut p, &req, timing).is_some();
            let named: Vec<String> = p.finish().err().map_or(Vec::new(), |e| {
                e.errors.into_iter().map(|e| e.pointer).collect()
            });
            (built, named)
        };
        let far = 2.0 * MAX_COORDINATE_M;
        let cases = [
            (
                r#"{"type":"circle","center":[0,0,0],"diameter":0.2,"a":[1,0,0],"b":[0,1,0]}"#
                    .to_owned(),
                format!(
                    r#"{{"type":"circle","center":[0,0,{far}],"diameter":-1,"a":[1,0,0],"b":[0,1,0]}}"#
                ),
                vec!["/path/center/2", "/path/diameter"],
            ),
            (
                r#"{"type":"line","from":[0,0,0],"to":[0,0,1]}"#.to_owned(),
                format!(r#"{{"type":"line","from":[0,0,0],"to":[{far},0,1]}}"#),
                vec!["/path/to/0"],
            ),
            (
                r#"{"type":"samples","points":[[0,0,0],[0,0,1],[0,0,2]]}"#.to_owned(),
                format!(r#"{{"type":"samples","points":[[0,0,0],[0,{far},1]]}}"#),
                vec!["/path/points/1/1"],
            ),
        ];
        for (good, bad, pointers) in cases {
            assert_eq!(check(&good, Some(grid)), (true, vec![]), "{good}");
            assert_eq!(check(&good, None), (false, vec![]), "{good}");
            let (built, named) = check(&bad, None);
            assert!(!built, "{bad}");
            assert_eq!(named, pointers, "{bad}");
        }
    }

    #[test]
    fn circle_follows_eq_14() {
        let c = Path::Circle(Circle {
            center: Vector3::new(4.0, 1.0, 0.0),
            radius: 0.7,
            a: Vector3::x(),
            b: Vector3::y(),
            period: 30.0,
        });
        assert!((c.at(0, 0.0) - Vector3::new(4.7, 1.0, 0.0)).norm() < 1e-15);
        assert!((c.at(0, 7.5) - Vector3::new(4.0, 1.7, 0.0)).norm() < 1e-12);
        assert!((c.at(0, 30.0) - c.at(0, 0.0)).norm() < 1e-12);
    }

    /// A pair of path times gives the targets one at a time does: a circle's within a
    /// few ulp (its sines come from another kernel), any other path's to the bit.
    #[test]
    fn a_pair_of_targets_is_two_targets() {
        let circle = Path::Circle(Circle {
            center: Vector3::new(0.3, 0.3, 1.0),
            radius: 0.1,
            a: Vector3::x(),
            b: Vector3::new(0.0, 0.6, 0.8),
            period: 30.0,
        });
        let line = Path::Line {
            from: Vector3::zeros(),
            to: Vector3::new(0.0, 1.0, 2.0),
            duration: 4.0,
        };
        for k in 0..2000 {
            let tau = [k as f64 * 0.0173, k as f64 * 0.0173 + 0.00625];
            let pair = circle.at_progress_pair(tau, 0.2);
            for (p, t) in pair.into_iter().zip(tau) {
                assert!((p - circle.at_progress(t, 0.2)).norm() < 1e-15, "{t}");
            }
            assert_eq!(
                line.at_progress_pair(tau, 0.2),
                tau.map(|t| line.at_progress(t, 0.2))
            );
        }
    }

    #[test]
    fn polyline_interpolates_and_holds_ends() {
        let p = Path::Polyline {
            points: vec![
                Vector3::zeros(),
                Vector3::new(1.0, 0.0, 0.0),
                Vector3::new(1.0, 2.0, 0.0),
            ],
            times: vec![1.0, 2.0, 4.0],
        };
        assert_eq!(p.at(0, 0.0), Vector3::zeros());
        assert!((p.at(0, 1.5) - Vector3::new(0.5, 0.0, 0.0)).norm() < 1e-15);
        assert!((p.at(0, 3.0) - Vector3::new(1.0, 1.0, 0.0)).norm() < 1e-15);
        assert_eq!(p.at(0, 9.0), Vector3::new(1.0, 2.0, 0.0));
    }

    #[test]
    fn line_reaches_its_end_at_the_duration() {
        let l = Path::Line {
            from: Vector3::zeros(),
            to: Vector3::new(0.0, 0.0, 2.0),
            duration: 4.0,
        };
        assert!((l.at(0, 1.0) - Vector3::new(0.0, 0.0, 0.5)).norm() < 1e-15);
        assert_eq!(l.at(0, 4.0), Vector3::new(0.0, 0.0, 2.0));
    }
}
