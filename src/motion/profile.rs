//! Ruckig's profiles as the motion uses them: read into buffers kept with the profile,
//! and measured from their own phases (the largest acceleration and jerk, the lowest
//! and highest position), so that a piece is checked against the limits from what it
//! will evaluate to.

use rsruckig::prelude::{DataArrayOrVec, Trajectory};

/// Per joint, the largest |acceleration| and |jerk| anywhere on a Ruckig profile (its
/// phases are of constant jerk, so acceleration peaks at phase boundaries).
pub(super) fn profile_peaks(traj: &Trajectory<0>, dof: usize) -> Vec<(f64, f64)> {
    let section = &traj.get_profiles()[0];
    (0..dof)
        .map(|i| {
            let p = &section[i];
            let mut a_max = p.a.iter().fold(0.0f64, |m, a| m.max(a.abs()));
            let mut j_max = (0..7)
                .filter(|&n| p.t[n] > 0.0)
                .fold(0.0f64, |m, n| m.max(p.j[n].abs()));
            for b in [&p.brake, &p.accel] {
                if b.duration > 0.0 {
                    // A brake of one phase leaves its second unwritten.
                    for n in (0..2).filter(|&n| b.t[n] > 0.0) {
                        a_max = a_max.max(b.a[n].abs());
                        j_max = j_max.max(b.j[n].abs());
                    }
                }
            }
            (a_max, j_max)
        })
        .collect()
}

/// Per joint, the lowest and highest position anywhere on a Ruckig profile, from its
/// phases of constant jerk: each a cubic in time, at its ends and where its velocity
/// (a quadratic) crosses zero inside it. Computed here rather than taken from
/// `rsruckig`'s extrema, which can miss a turn inside a phase of constant acceleration.
pub(super) fn profile_range(traj: &Trajectory<0>, dof: usize) -> Vec<(f64, f64)> {
    let section = &traj.get_profiles()[0];
    (0..dof)
        .map(|i| {
            let p = &section[i];
            let mut range = (f64::INFINITY, f64::NEG_INFINITY);
            let mut take = |p0: f64, v0: f64, a0: f64, j: f64, t: f64| {
                let at = |tau: f64| p0 + tau * (v0 + tau * (a0 / 2.0 + tau * j / 6.0));
                let mut consider = |tau: f64| {
                    if (0.0..=t).contains(&tau) {
                        let q = at(tau);
                        range = (range.0.min(q), range.1.max(q));
                    }
                };
                consider(0.0);
                consider(t);
                // v(τ) = v0 + a0·τ + j·τ²/2 = 0.
                if j == 0.0 {
                    if a0 != 0.0 {
                        consider(-v0 / a0);
                    }
                } else {
                    let disc = a0 * a0 - 2.0 * j * v0;
                    if disc >= 0.0 {
                        let root = disc.sqrt();
                        consider((-a0 + root) / j);
                        consider((-a0 - root) / j);
                    }
                }
            };
            for b in [&p.brake, &p.accel] {
                if b.duration > 0.0 {
                    for n in (0..2).filter(|&n| b.t[n] > 0.0) {
                        take(b.p[n], b.v[n], b.a[n], b.j[n], b.t[n]);
                    }
                }
            }
            for n in 0..7 {
                take(p.p[n], p.v[n], p.a[n], p.j[n], p.t[n]);
            }
            range
        })
        .collect()
}

/// Ruckig's profile, and the buffers it is read into (only this shape needs them).
#[derive(Debug)]
pub(super) struct Profile {
    pub(super) trajectory: Trajectory<0>,
    pub(super) q: DataArrayOrVec<f64, 0>,
    pub(super) v: DataArrayOrVec<f64, 0>,
    pub(super) a: DataArrayOrVec<f64, 0>,
}

impl Profile {
    /// The state at `t` into `q`, and into `v` and `a` when `full`.
    pub(super) fn read(&mut self, t: f64, full: bool) {
        let Profile {
            trajectory,
            q,
            v,
            a,
        } = self;
        let (mut v, mut a) = if full {
            (Some(v), Some(a))
        } else {
            (None, None)
        };
        trajectory.at_time(t, &mut Some(q), &mut v, &mut a, &mut None, &mut None);
    }
}
