//! Forward kinematics of a general serial chain: what a URDF describes (each joint an
//! `origin` and an `axis`, revolute or prismatic, fixed joints in between) and what
//! modified (Craig) DH describes. Both are built through [`SerialChainBuilder`].
//!
//! The builder turns every joint frame so that the joint's axis is its z axis, folding
//! the turn into the fixed placement before the joint and its inverse into the one after.
//! The chain then only ever turns about or slides along z, which keeps the position
//! routine to a 3×3 product and one sine/cosine pair per joint. Like [`super::DhChain`],
//! the position maps the tip point back to the base, last joint first, without allocating.

use super::{JointKind, MAX_JOINTS, Reach, sin_cos};
use nalgebra::{Isometry3, Matrix3, Translation3, Unit, UnitQuaternion, Vector3};

/// A rigid placement as a rotation matrix and a translation; matrices rather than
/// quaternions because applying one to a point is the hot path.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Placement {
    r: Matrix3<f64>,
    t: Vector3<f64>,
}

impl Placement {
    const IDENTITY: Placement = Placement {
        r: Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0),
        t: Vector3::new(0.0, 0.0, 0.0),
    };

    fn from_isometry(iso: &Isometry3<f64>) -> Self {
        Self {
            r: iso.rotation.to_rotation_matrix().into_inner(),
            t: iso.translation.vector,
        }
    }

    #[inline(always)]
    fn apply(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.r * p + self.t
    }

    /// `self ∘ other`.
    fn then(&self, other: &Placement) -> Placement {
        Placement {
            r: self.r * other.r,
            t: self.r * other.t + self.t,
        }
    }

    /// `self ∘ motion(q)`: a turn about or slide along the local z axis.
    fn moved(&self, motion: JointKind, q: f64) -> Placement {
        match motion {
            JointKind::Revolute => {
                let (s, c) = sin_cos(q);
                let (x, y) = (self.r.column(0).into_owned(), self.r.column(1).into_owned());
                let mut r = self.r;
                r.set_column(0, &(x * c + y * s));
                r.set_column(1, &(y * c - x * s));
                Placement { r, t: self.t }
            }
            JointKind::Prismatic => Placement {
                r: self.r,
                t: self.t + self.r.column(2) * q,
            },
        }
    }
}

/// One joint: where its frame sits in the previous joint's moving frame, and how it moves.
#[derive(Debug, Clone, PartialEq)]
struct Segment {
    placement: Placement,
    motion: JointKind,
}

/// A serial chain of revolute and prismatic joints, each moving about or along its own z.
#[derive(Debug, Clone, PartialEq)]
pub struct SerialChain {
    segments: Vec<Segment>,
    /// The end-effector frame in the last joint's moving frame (the tip link, offset by
    /// the tool point).
    tip: Placement,
}

/// Builds a [`SerialChain`] from fixed placements and joint axes, base first.
#[derive(Debug, Clone)]
pub struct SerialChainBuilder {
    segments: Vec<Segment>,
    pending: Isometry3<f64>,
}

impl Default for SerialChainBuilder {
    fn default() -> Self {
        Self {
            segments: Vec::new(),
            pending: Isometry3::identity(),
        }
    }
}

impl SerialChainBuilder {
    /// A fixed placement (a URDF fixed joint, a joint's `origin`, a DH row's constant part).
    pub fn fixed(&mut self, placement: Isometry3<f64>) -> &mut Self {
        self.pending *= placement;
        self
    }

    /// A joint moving about or along `axis`, given in the current frame.
    pub fn joint(&mut self, axis: Unit<Vector3<f64>>, motion: JointKind) -> &mut Self {
        let align = UnitQuaternion::rotation_between(&Vector3::z(), &axis).unwrap_or_else(|| {
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
        });
        let frame = self.pending * align;
        self.segments.push(Segment {
            placement: Placement::from_isometry(&frame),
            motion,
        });
        self.pending = Isometry3::from_parts(Translation3::identity(), align.inverse());
        self
    }

    /// The chain, with the end effector at `tool_point` in the current frame.
    pub fn finish(&self, tool_point: Vector3<f64>) -> SerialChain {
        let tip = self.pending * Translation3::from(tool_point);
        SerialChain {
            segments: self.segments.clone(),
            tip: Placement::from_isometry(&tip),
        }
    }
}

impl SerialChain {
    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.segments.len()
    }

    /// A ball every tip position lies in for joint values within `travel` (per joint,
    /// the largest `|q|` its limits allow; only a prismatic joint's is read): the tip
    /// keeps its distance from the first joint's origin as it turns, and each later
    /// placement, the tip's and each prismatic slide add at most their lengths to it.
    pub fn reach(&self, travel: &[f64]) -> Reach {
        let Some((first, rest)) = self.segments.split_first() else {
            return Reach {
                center: self.tip.t,
                radius: 0.0,
            };
        };
        let slides: f64 = self
            .segments
            .iter()
            .zip(travel)
            .filter(|(s, _)| s.motion == JointKind::Prismatic)
            .map(|(_, t)| *t)
            .sum();
        let placements: f64 = rest.iter().map(|s| s.placement.t.norm()).sum();
        Reach {
            center: first.placement.t,
            radius: placements + self.tip.t.norm() + slides,
        }
    }

    /// End-effector position for joint values `q` (rad or m).
    #[inline]
    pub fn position(&self, q: &[f64]) -> Vector3<f64> {
        debug_assert_eq!(q.len(), self.segments.len());
        let mut p = self.tip.t;
        for (seg, &qi) in self.segments.iter().zip(q).rev() {
            match seg.motion {
                JointKind::Revolute => {
                    if p.x != 0.0 || p.y != 0.0 {
                        let (s, c) = sin_cos(qi);
                        p = Vector3::new(c * p.x - s * p.y, s * p.x + c * p.y, p.z);
                    }
                }
                JointKind::Prismatic => p.z += qi,
            }
            p = seg.placement.apply(&p);
        }
        p
    }

    /// Walks the chain from the base, calling `at_joint(i, frame)` with joint `i`'s frame
    /// before it moves, and returns the end-effector frame.
    fn walk(&self, q: &[f64], mut at_joint: impl FnMut(usize, &Placement)) -> Placement {
        let mut f = Placement::IDENTITY;
        for (i, (seg, &qi)) in self.segments.iter().zip(q).enumerate() {
            f = f.then(&seg.placement);
            at_joint(i, &f);
            f = f.moved(seg.motion, qi);
        }
        f.then(&self.tip)
    }

    /// Rotation and origin of the end-effector frame in the base frame.
    pub fn frame(&self, q: &[f64]) -> (Matrix3<f64>, Vector3<f64>) {
        let f = self.walk(q, |_, _| {});
        (f.r, f.t)
    }

    /// Full pose of the end-effector frame in the base frame.
    pub fn pose(&self, q: &[f64]) -> Isometry3<f64> {
        let (r, t) = self.frame(q);
        super::pose_of(r, t)
    }

    /// Position Jacobian `∂p/∂q` into `columns`, returning the end-effector position.
    /// A revolute column is `z × (p − o)`, a prismatic one is `z`.
    pub fn position_jacobian(&self, q: &[f64], columns: &mut [Vector3<f64>]) -> Vector3<f64> {
        self.jacobian(q, columns, None).t
    }

    /// [`SerialChain::position_jacobian`], with the angular Jacobian's columns in `axes`
    /// (a revolute joint's axis, zero for a prismatic one); returns the end-effector
    /// frame's rotation and origin.
    pub fn pose_jacobian(
        &self,
        q: &[f64],
        columns: &mut [Vector3<f64>],
        axes: &mut [Vector3<f64>],
    ) -> (Matrix3<f64>, Vector3<f64>) {
        let f = self.jacobian(q, columns, Some(axes));
        (f.r, f.t)
    }

    fn jacobian(
        &self,
        q: &[f64],
        columns: &mut [Vector3<f64>],
        mut axes: Option<&mut [Vector3<f64>]>,
    ) -> Placement {
        debug_assert_eq!(q.len(), self.segments.len());
        debug_assert_eq!(columns.len(), self.segments.len());
        let mut origins = [Vector3::zeros(); MAX_JOINTS];
        let f = self.walk(q, |i, f| {
            columns[i] = f.r.column(2).into_owned();
            origins[i] = f.t;
            if let Some(axes) = axes.as_deref_mut() {
                axes[i] = match self.segments[i].motion {
                    JointKind::Revolute => columns[i],
                    JointKind::Prismatic => Vector3::zeros(),
                };
            }
        });
        super::revolute_columns(columns, &origins, f.t, |i| {
            self.segments[i].motion == JointKind::Revolute
        });
        f
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn arm() -> SerialChain {
        let mut b = SerialChainBuilder::default();
        b.fixed(Isometry3::translation(0.0, 0.0, 0.3))
            .joint(Vector3::z_axis(), JointKind::Revolute)
            .fixed(Isometry3::new(
                Vector3::new(0.1, 0.0, 0.2),
                Vector3::new(0.4, 0.0, 0.0),
            ))
            .joint(-Vector3::y_axis(), JointKind::Revolute)
            .fixed(Isometry3::translation(0.3, 0.0, 0.0))
            .joint(
                Unit::new_normalize(Vector3::new(1.0, 1.0, 0.0)),
                JointKind::Prismatic,
            )
            .fixed(Isometry3::new(
                Vector3::new(0.0, 0.05, 0.1),
                Vector3::new(0.0, 0.3, 0.2),
            ))
            .joint(Vector3::x_axis(), JointKind::Revolute);
        b.finish(Vector3::new(0.02, -0.01, 0.05))
    }

    #[test]
    fn position_equals_pose_origin_and_the_jacobian_matches_differences() {
        let chain = arm();
        let q = [0.4, -0.8, 0.12, 1.3];
        let p = chain.position(&q);
        assert!((p - chain.pose(&q).translation.vector).norm() < 1e-14);
        crate::kinematics::assert_jacobian_matches_differences(
            &crate::kinematics::Chain::Serial(chain),
            &q,
        );
    }

    #[test]
    fn a_joint_moves_about_its_own_axis() {
        // One revolute joint about -y at the origin, tool 1 m along x: a positive angle
        // turns the tool towards +z (right-hand rule about -y).
        let mut b = SerialChainBuilder::default();
        b.joint(-Vector3::y_axis(), JointKind::Revolute);
        let chain = b.finish(Vector3::new(1.0, 0.0, 0.0));
        let p = chain.position(&[std::f64::consts::FRAC_PI_2]);
        assert!((p - Vector3::new(0.0, 0.0, 1.0)).norm() < 1e-15, "{p}");
        // A prismatic joint along x slides the tool by q.
        let mut b = SerialChainBuilder::default();
        b.joint(Vector3::x_axis(), JointKind::Prismatic);
        let chain = b.finish(Vector3::new(0.0, 0.2, 0.0));
        assert!((chain.position(&[0.3]) - Vector3::new(0.3, 0.2, 0.0)).norm() < 1e-15);
    }
}
