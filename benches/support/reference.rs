//! The planner benchmark's references, run in the same process as basplan so that every
//! ratio in the README comes from one run:
//!
//! * a minimal forward-kinematics chain of 3×3 rotations, read from a URDF: per joint a
//!   translation, a fixed rotation (the origin's, with the axis folded in so that every
//!   joint turns about z) and the turn, with the standard library's `sin_cos`;
//! * a minimal damped least squares on that chain: the 3×n position Jacobian, a Cholesky
//!   solve of `JJᵀ + μ²I`, the step `Jᵀy`, stopping at the same tolerance and iteration
//!   count as basplan's DLS, each sample seeded with the previous solution;
//! * the `k` crate's `JacobianIkSolver` (a dev-dependency), position only or with the
//!   full pose constrained, on the same URDF, each sample seeded with the previous
//!   solution.

use nalgebra::{Cholesky, Matrix3, Rotation3, Vector3};

/// One revolute joint of the minimal chain, in a frame whose z axis is the joint's axis.
struct Joint {
    /// The joint's origin in the frame before it.
    t: Vector3<f64>,
    /// The fixed rotation from the frame before to this joint's frame (the URDF origin's
    /// rotation, and the turn that takes z onto the joint's axis).
    r: Matrix3<f64>,
}

/// A serial chain of revolute joints from a URDF, base to tip: per joint a translation,
/// a fixed 3×3 rotation and a turn about z.
pub struct MinimalChain {
    joints: Vec<Joint>,
    tip: Vector3<f64>,
}

/// Rotation of a URDF `rpy` (fixed axes x, y, z).
fn rpy(r: [f64; 3]) -> Matrix3<f64> {
    *Rotation3::from_euler_angles(r[0], r[1], r[2]).matrix()
}

/// A rotation taking z onto `axis`.
fn z_onto(axis: Vector3<f64>) -> Matrix3<f64> {
    let axis = axis.normalize();
    *Rotation3::rotation_between(&Vector3::z(), &axis)
        .unwrap_or_else(|| Rotation3::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI))
        .matrix()
}

/// `r·Rz(q)`: the first two columns turned by `q`.
fn turn(r: &mut Matrix3<f64>, q: f64) {
    let (s, c) = q.sin_cos();
    let (x, y) = (r.column(0).into_owned(), r.column(1).into_owned());
    r.set_column(0, &(x * c + y * s));
    r.set_column(1, &(y * c - x * s));
}

impl MinimalChain {
    /// The chain of the URDF's revolute joints, in file order, to the fixed joint
    /// `tip_joint`.
    pub fn from_urdf(text: &str, tip_joint: &str) -> Self {
        let robot = urdf_rs::read_from_string(text).expect("URDF");
        let mut joints = Vec::new();
        let mut tip = None;
        // The frame the chain is in so far, relative to the URDF link frame.
        let mut to_link = Matrix3::identity();
        for j in &robot.joints {
            let t = to_link.transpose() * Vector3::from(j.origin.xyz.0);
            match j.joint_type {
                urdf_rs::JointType::Revolute => {
                    let onto = z_onto(Vector3::from(j.axis.xyz.0));
                    joints.push(Joint {
                        t,
                        r: to_link.transpose() * rpy(j.origin.rpy.0) * onto,
                    });
                    to_link = onto;
                }
                _ if j.name == tip_joint => tip = Some(t),
                _ => {}
            }
        }
        Self {
            joints,
            tip: tip.expect("tip joint"),
        }
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// Tip position at `q`.
    pub fn position(&self, q: &[f64]) -> Vector3<f64> {
        let mut r = Matrix3::identity();
        let mut p = Vector3::zeros();
        for (j, &qi) in self.joints.iter().zip(q) {
            p += r * j.t;
            r *= j.r;
            turn(&mut r, qi);
        }
        p + r * self.tip
    }

    /// Tip position and the position Jacobian's columns `z × (p − o)` at `q`.
    pub fn jacobian(&self, q: &[f64], columns: &mut [Vector3<f64>]) -> Vector3<f64> {
        let mut r = Matrix3::identity();
        let mut p = Vector3::zeros();
        let mut origins = [Vector3::zeros(); 8];
        for (i, (j, &qi)) in self.joints.iter().zip(q).enumerate() {
            p += r * j.t;
            r *= j.r;
            origins[i] = p;
            columns[i] = r.column(2).into_owned();
            turn(&mut r, qi);
        }
        let tip = p + r * self.tip;
        for (c, o) in columns.iter_mut().zip(&origins) {
            *c = c.cross(&(tip - o));
        }
        tip
    }
}

/// What [`minimal_dls`] returns: the least a planner answers.
pub struct MinimalPlan {
    /// Every sample's joints, one row of `dof` after another.
    pub joints: Vec<f64>,
    /// The largest final error over the samples after the first `settle` (m).
    pub worst: f64,
}

/// Minimal DLS along `targets` from `start`: per sample at most `iterations` steps
/// `Δθ = Jᵀ(JJᵀ + μ²I)⁻¹e`, stopping once `‖e‖ ≤ tolerance`. It keeps every sample's
/// joints, as a planner must (basplan's solve time includes building its trajectory):
/// without them it would do less than a plan, and would not be charged for the heap
/// state the code before it left (see the planner bench's cold DLS).
pub fn minimal_dls(
    chain: &MinimalChain,
    targets: &[Vector3<f64>],
    start: &[f64],
    (damping, iterations, tolerance): (f64, u32, f64),
    settle: usize,
) -> MinimalPlan {
    let mut joints = Vec::with_capacity(targets.len() * start.len());
    let mut q = start.to_vec();
    let mut columns = vec![Vector3::zeros(); chain.dof()];
    let mu2 = damping * damping;
    let mut worst: f64 = 0.0;
    for (k, target) in targets.iter().enumerate() {
        let mut error = f64::INFINITY;
        for _ in 0..iterations {
            let p = chain.jacobian(&q, &mut columns);
            let e = target - p;
            error = e.norm();
            if error <= tolerance {
                break;
            }
            let mut a = Matrix3::identity() * mu2;
            for c in &columns {
                a += c * c.transpose();
            }
            let Some(ch) = Cholesky::new(a) else { break };
            let y = ch.solve(&e);
            for (qi, c) in q.iter_mut().zip(&columns) {
                *qi += c.dot(&y);
            }
        }
        if error > tolerance {
            error = (target - chain.position(&q)).norm();
        }
        if k >= settle {
            worst = worst.max(error);
        }
        joints.extend_from_slice(&q);
    }
    MinimalPlan { joints, worst }
}

/// The `k` crate's Jacobian IK on the same URDF, position only or with the flange's
/// orientation held.
pub struct KArm {
    arm: k::SerialChain<f64>,
    solver: k::JacobianIkSolver<f64>,
    constraints: k::Constraints,
    /// The orientation every sample asks, when the full pose is constrained.
    rotation: Option<k::UnitQuaternion<f64>>,
}

impl KArm {
    /// `k`'s chain from the URDF at `path` up to `tip_joint`, solving to `distance` (m)
    /// with steps of `multiplier` times the least-squares step (`k`'s default 0.5, or 1
    /// for full Gauss–Newton steps) and up to `tries` iterations per sample.
    pub fn new(path: &str, tip_joint: &str, distance: f64, multiplier: f64, tries: usize) -> Self {
        let chain = k::Chain::<f64>::from_urdf_file(path).expect("k reads the URDF");
        let arm = k::SerialChain::from_end(chain.find(tip_joint).expect("tip joint"));
        let constraints = k::Constraints {
            rotation_x: false,
            rotation_y: false,
            rotation_z: false,
            ..Default::default()
        };
        Self {
            arm,
            solver: k::JacobianIkSolver::new(distance, f64::INFINITY, multiplier, tries),
            constraints,
            rotation: None,
        }
    }

    /// As [`KArm::new`], with all six constraints: every sample also asks the flange's
    /// orientation at `start`, to within `angle` (rad).
    pub fn holding(
        path: &str,
        tip_joint: &str,
        (distance, angle): (f64, f64),
        multiplier: f64,
        tries: usize,
        start: &[f64],
    ) -> Self {
        let mut arm = Self::new(path, tip_joint, distance, multiplier, tries);
        arm.solver = k::JacobianIkSolver::new(distance, angle, multiplier, tries);
        arm.constraints = k::Constraints::default();
        arm.arm.set_joint_positions_unchecked(start);
        arm.rotation = Some(arm.arm.end_transform().rotation);
        arm
    }

    /// Tip position at `q` (`k`'s forward kinematics).
    pub fn position(&self, q: &[f64]) -> Vector3<f64> {
        self.arm.set_joint_positions_unchecked(q);
        let t = self.arm.end_transform().translation.vector;
        Vector3::new(t.x, t.y, t.z)
    }

    /// Solves the targets in order from `start`; returns the largest final position
    /// and orientation errors after the first `settle` samples (m, rad; the latter 0
    /// without an orientation) and how many samples `k` reported as not converged.
    pub fn circle(&self, targets: &[Vector3<f64>], start: &[f64], settle: usize) -> Solved {
        use k::InverseKinematicsSolver;
        self.arm.set_joint_positions_unchecked(start);
        let (mut worst, mut turn, mut failed) = (0.0f64, 0.0f64, 0);
        let rotation = self.rotation.unwrap_or_else(k::UnitQuaternion::identity);
        for (i, t) in targets.iter().enumerate() {
            let pose = k::Isometry3::from_parts(k::Translation3::new(t.x, t.y, t.z), rotation);
            if self
                .solver
                .solve_with_constraints(&self.arm, &pose, &self.constraints)
                .is_err()
            {
                failed += 1;
            }
            if i >= settle {
                let end = self.arm.end_transform();
                let p = end.translation.vector;
                worst = worst.max((Vector3::new(p.x, p.y, p.z) - t).norm());
                if self.rotation.is_some() {
                    turn = turn.max(end.rotation.angle_to(&rotation));
                }
            }
        }
        Solved {
            position: worst,
            orientation: turn,
            failed,
        }
    }
}

/// What a reference solve of a circle reached.
#[derive(Debug, Clone, Copy, Default)]
pub struct Solved {
    /// Largest final position error after the settling samples (m).
    pub position: f64,
    /// Largest final orientation error after them (rad).
    pub orientation: f64,
    /// Samples the solver reported as not converged.
    pub failed: usize,
}
