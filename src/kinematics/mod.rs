//! Forward kinematics: the end-effector position (the planners' hot path), the full pose,
//! and the position Jacobian used by the damped-least-squares baseline.
//!
//! A robot's chain is one of two forms. Standard DH ([`DhChain`]) keeps its own routine
//! because it is the fastest (exact quarter twists, three rotation columns); everything
//! else — URDF chains, modified DH, prismatic joints, a tool point — is a [`SerialChain`].
//! [`Chain`] is what the rest of the service holds; the planners never see the form.

mod dh;
mod joint;
mod orientation;
mod serial;
mod sincos;

pub use dh::{DhChain, DhLink};
pub use joint::{JointKind, MAX_JOINTS, Unit};
pub use orientation::OrientationGoal;
pub use serial::{SerialChain, SerialChainBuilder};
use sincos::Lanes;
pub use sincos::{sin_cos, sin_cos_x2};

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};

/// The pose with rotation matrix `r` (orthonormal by construction) and origin `t`.
fn pose_of(r: Matrix3<f64>, t: Vector3<f64>) -> Isometry3<f64> {
    let r = Rotation3::from_matrix_unchecked(r);
    Isometry3::from_parts(
        Translation3::from(t),
        UnitQuaternion::from_rotation_matrix(&r),
    )
}

/// Turns the joint axes in `columns` into position-Jacobian columns for the end effector
/// at `p`: `z × (p − o)` for a revolute joint whose axis passes through `o`. A prismatic
/// joint's column is its axis itself, left as it is.
fn revolute_columns(
    columns: &mut [Vector3<f64>],
    origins: &[Vector3<f64>],
    p: Vector3<f64>,
    revolute: impl Fn(usize) -> bool,
) {
    for (i, (col, o)) in columns.iter_mut().zip(origins).enumerate() {
        if revolute(i) {
            *col = col.cross(&(p - o));
        }
    }
}

/// Test check shared by both chain forms: the Jacobian's columns equal central finite
/// differences of the position at `q`, and its returned position equals `position`.
#[cfg(test)]
fn assert_jacobian_matches_differences(chain: &Chain, q: &[f64]) {
    let mut cols = vec![Vector3::zeros(); q.len()];
    let p = chain.position_jacobian(q, &mut cols);
    assert!((p - chain.position(q)).norm() < 1e-14);
    let h = 1e-6;
    for (i, col) in cols.iter().enumerate() {
        let (mut qp, mut qm) = (q.to_vec(), q.to_vec());
        qp[i] += h;
        qm[i] -= h;
        let fd = (chain.position(&qp) - chain.position(&qm)) / (2.0 * h);
        assert!((fd - col).norm() < 1e-8, "column {i}: {fd} vs {col}");
    }
}

/// A ball that holds every position the tip can reach: a point farther than `radius`
/// from `center` is out of reach whatever the joints (the converse does not hold).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reach {
    /// Centre (m), in the base frame.
    pub center: Vector3<f64>,
    /// Radius (m); infinite for a chain with an unbounded slide.
    pub radius: f64,
}

/// A robot's kinematic chain.
#[derive(Debug, Clone, PartialEq)]
pub enum Chain {
    /// Revolute joints in standard DH form.
    Dh(DhChain),
    /// Revolute and prismatic joints with general placements.
    Serial(SerialChain),
}

impl Chain {
    /// Number of joints.
    pub fn dof(&self) -> usize {
        match self {
            Chain::Dh(c) => c.dof(),
            Chain::Serial(c) => c.dof(),
        }
    }

    /// The ball the tip stays in for joint values within `travel` (per joint, the largest
    /// `|q|` its limits allow; read for prismatic joints only).
    pub fn reach(&self, travel: &[f64]) -> Reach {
        match self {
            Chain::Dh(c) => c.reach(),
            Chain::Serial(c) => c.reach(travel),
        }
    }

    /// End-effector position for joint values `q` (rad, or m for prismatic joints);
    /// `q` must hold exactly [`Chain::dof`] values.
    #[inline]
    pub fn position(&self, q: &[f64]) -> Vector3<f64> {
        match self {
            Chain::Dh(c) => c.position(q),
            Chain::Serial(c) => c.position(q),
        }
    }

    /// [`Chain::position`] of `a` and of `b`, side by side where the chain's form allows
    /// it (standard DH).
    #[inline]
    pub fn position_pair(&self, a: &[f64], b: &[f64]) -> [Vector3<f64>; 2] {
        match self {
            Chain::Dh(c) => c.position_pair(a, b),
            Chain::Serial(c) => [c.position(a), c.position(b)],
        }
    }

    /// Full pose of the end-effector frame in the base frame.
    pub fn pose(&self, q: &[f64]) -> Isometry3<f64> {
        match self {
            Chain::Dh(c) => c.pose(q),
            Chain::Serial(c) => c.pose(q),
        }
    }

    /// Rotation (its columns the tip frame's axes) and origin of the tip frame in the
    /// base frame: [`Chain::pose`] without the conversion to a quaternion.
    #[inline]
    pub fn frame(&self, q: &[f64]) -> (Matrix3<f64>, Vector3<f64>) {
        match self {
            Chain::Dh(c) => c.frame(q),
            Chain::Serial(c) => c.frame(q),
        }
    }

    /// Position Jacobian columns (one per joint) into `columns`; returns the position.
    pub fn position_jacobian(&self, q: &[f64], columns: &mut [Vector3<f64>]) -> Vector3<f64> {
        match self {
            Chain::Dh(c) => c.position_jacobian(q, columns),
            Chain::Serial(c) => c.position_jacobian(q, columns),
        }
    }

    /// The position Jacobian into `columns` and the angular one into `axes` (a revolute
    /// joint's axis in the base frame, zero for a prismatic joint); returns the tip
    /// frame's rotation and origin.
    pub fn pose_jacobian(
        &self,
        q: &[f64],
        columns: &mut [Vector3<f64>],
        axes: &mut [Vector3<f64>],
    ) -> (Matrix3<f64>, Vector3<f64>) {
        match self {
            Chain::Dh(c) => c.pose_jacobian(q, columns, axes),
            Chain::Serial(c) => c.pose_jacobian(q, columns, axes),
        }
    }
}
