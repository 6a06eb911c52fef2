//! Forward kinematics of a serial chain given by standard (distal) Denavit–Hartenberg
//! parameters: the end-effector position (the planners' hot path), the full flange pose,
//! and the position Jacobian used by the damped-least-squares baseline.
//!
//! Frame `i` is reached from frame `i-1` by `Rz(θ_i + offset_i) · Tz(d_i) · Tx(a_i) · Rx(α_i)`
//! (Spong/Siciliano convention). Joint `i` turns about the z axis of frame `i-1`, positive
//! by the right-hand rule, which is also the sense of a URDF `<axis>`.
//!
//! The position routine keeps only three rotation columns and a point and never
//! allocates, because BAS and its rivals call it hundreds of times per sample: it maps the
//! tip back to the base point-wise (a third of the arithmetic of composing frames), and
//! takes its sines and cosines from [`sin_cos`], a branch-free fdlibm-style kernel.

use super::{Lanes, MAX_JOINTS, Reach, sin_cos, sin_cos_x2};
use nalgebra::{Isometry3, Matrix3, Vector3};
use wide::f64x2;

/// One link of a standard-DH chain, with the sine and cosine of its twist precomputed.
#[derive(Debug, Clone, PartialEq)]
pub struct DhLink {
    d: f64,
    a: f64,
    twist: Twist,
    theta_offset: f64,
}

/// The twist `Rx(α)`, with the right angles of most industrial arms kept exact: the
/// published twist is exactly ±90°, whose cosine in floating point would be 6e-17, and
/// the exact form also costs no multiplications.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Twist {
    None,
    Quarter(f64),
    General { cos: f64, sin: f64 },
}

impl DhLink {
    /// A link from its offset `d` (m), length `a` (m), twist `alpha` (rad) and the joint
    /// zero offset `theta_offset` (rad) that maps the manufacturer's zero onto DH's.
    pub fn new(d: f64, a: f64, alpha: f64, theta_offset: f64) -> Self {
        let quarters = alpha / std::f64::consts::FRAC_PI_2;
        let twist = if alpha == 0.0 {
            Twist::None
        } else if (quarters.abs() - 1.0).abs() < 1e-12 {
            Twist::Quarter(quarters.signum())
        } else {
            Twist::General {
                cos: alpha.cos(),
                sin: alpha.sin(),
            }
        };
        Self {
            d,
            a,
            twist,
            theta_offset,
        }
    }
}

/// Joints whose sines and cosines [`DhChain::position`] computes together.
const BATCH: usize = 8;

/// A serial chain of revolute joints in standard DH form.
#[derive(Debug, Clone, PartialEq)]
pub struct DhChain {
    links: Vec<DhLink>,
    /// The joint zero offsets, padded with zeros to [`BATCH`] joints when the chain has
    /// at most that many.
    offsets: Option<[f64; BATCH]>,
    /// The links at the tip's end whose joints turn about an axis through the tip (the
    /// iiwa's and the UR's flange joint): their turns cannot move the tip, so the
    /// position routines start from the point they leave, [`TipOnAxis`].
    tip_on_axis: TipOnAxis,
}

/// How many links at the tip's end leave the tip on their joints' axes, and the tip's
/// height `z` along the axis of the first of them (the sum of their offsets `d`).
#[derive(Debug, Clone, Copy, PartialEq)]
struct TipOnAxis {
    links: usize,
    z: f64,
}

impl TipOnAxis {
    /// Walks back from the tip, as [`DhChain::tip_to_base`] does, while the point stays
    /// at `(0, 0, z)`: a link keeps it there when it has no length `a` and no twist to
    /// turn `z` off the axis. The sum runs in the same order as there, so the point is
    /// the same to the bit.
    fn of(links: &[DhLink]) -> Self {
        let mut on = Self { links: 0, z: 0.0 };
        for link in links.iter().rev() {
            let twist_keeps = matches!(link.twist, Twist::None) || on.z == 0.0;
            if link.a != 0.0 || !twist_keeps {
                break;
            }
            on.links += 1;
            on.z += link.d;
        }
        on
    }
}

/// Rotation columns and origin of the frame reached so far along the chain.
#[derive(Clone, Copy)]
struct Frame {
    x: Vector3<f64>,
    y: Vector3<f64>,
    z: Vector3<f64>,
    p: Vector3<f64>,
}

impl Frame {
    const BASE: Frame = Frame {
        x: Vector3::new(1.0, 0.0, 0.0),
        y: Vector3::new(0.0, 1.0, 0.0),
        z: Vector3::new(0.0, 0.0, 1.0),
        p: Vector3::new(0.0, 0.0, 0.0),
    };

    /// Applies `Rz(θ) Tz(d) Tx(a)` given `(sin θ, cos θ)` of the full joint angle;
    /// returns the rotated y axis needed for the twist.
    #[inline(always)]
    fn turn_and_shift(&mut self, link: &DhLink, (s, c): (f64, f64)) -> Vector3<f64> {
        let x = self.x * c + self.y * s;
        let y = self.y * c - self.x * s;
        if link.d != 0.0 {
            self.p += self.z * link.d;
        }
        if link.a != 0.0 {
            self.p += x * link.a;
        }
        self.x = x;
        y
    }

    /// Applies `Rx(α)` given the y axis after the turn.
    #[inline(always)]
    fn twist(&mut self, link: &DhLink, y: Vector3<f64>) {
        let z = self.z;
        match link.twist {
            Twist::None => self.y = y,
            Twist::Quarter(sign) => {
                self.y = z * sign;
                self.z = -y * sign;
            }
            Twist::General { cos, sin } => {
                self.y = y * cos + z * sin;
                self.z = z * cos - y * sin;
            }
        }
    }
}

impl DhChain {
    /// A chain from its links, base first.
    pub fn new(links: Vec<DhLink>) -> Self {
        let offsets = (links.len() <= BATCH).then(|| {
            let mut o = [0.0; BATCH];
            for (o, l) in o.iter_mut().zip(&links) {
                *o = l.theta_offset;
            }
            o
        });
        let tip_on_axis = TipOnAxis::of(&links);
        Self {
            links,
            offsets,
            tip_on_axis,
        }
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.links.len()
    }

    /// A ball every tip position lies in, whatever the joints: the first joint turns
    /// about the base z axis, so the tip keeps its distance from the point the first
    /// link's offset `d` reaches along it, and that distance is at most the first
    /// link's length `a` plus each later link's `|(d, a)|` (turns keep lengths).
    pub fn reach(&self) -> Reach {
        let Some((first, rest)) = self.links.split_first() else {
            return Reach {
                center: Vector3::zeros(),
                radius: 0.0,
            };
        };
        let radius = first.a.abs() + rest.iter().map(|l| l.d.hypot(l.a)).sum::<f64>();
        Reach {
            center: Vector3::new(0.0, 0.0, first.d),
            radius,
        }
    }

    /// The joints that can move the tip: all but those of [`TipOnAxis`], base first.
    fn turning(&self) -> usize {
        self.links.len() - self.tip_on_axis.links
    }

    /// Walks the chain from the base, calling `before_joint(i, frame)` with the frame
    /// whose z axis is joint `i`'s axis, and returns the last frame. The last twist is
    /// skipped unless `full` is set, since a position does not need it.
    #[inline(always)]
    fn walk(&self, q: &[f64], full: bool, mut before_joint: impl FnMut(usize, &Frame)) -> Frame {
        match self.batch_sin_cos::<BATCH>(q) {
            Some((sin, cos)) => self.walk_with(|i| (sin[i], cos[i]), full, before_joint),
            None => self.walk_with(
                |i| sin_cos(q[i] + self.links[i].theta_offset),
                full,
                &mut before_joint,
            ),
        }
    }

    /// [`DhChain::walk`] with joint `i`'s `(sin θ, cos θ)` from `sin_cos(i)`.
    #[inline(always)]
    fn walk_with(
        &self,
        sin_cos: impl Fn(usize) -> (f64, f64),
        full: bool,
        mut before_joint: impl FnMut(usize, &Frame),
    ) -> Frame {
        let mut f = Frame::BASE;
        let last = self.links.len().saturating_sub(1);
        for (i, link) in self.links.iter().enumerate() {
            before_joint(i, &f);
            let y = f.turn_and_shift(link, sin_cos(i));
            if full || i < last {
                f.twist(link, y);
            }
        }
        f
    }

    /// Up to `N` ≤ [`BATCH`] joints, the sines and cosines of the first `N` joint angles
    /// (past the chain's end, of its padding zeros), in one loop over a fixed-size array:
    /// the kernel has no branches, so the compiler runs it on two angles per instruction,
    /// the same operations lane for lane (the same bits as one joint at a time). `None`
    /// for a chain longer than [`BATCH`].
    #[inline(always)]
    fn batch_sin_cos<const N: usize>(&self, q: &[f64]) -> Option<([f64; N], [f64; N])> {
        let offsets = self.offsets?;
        let mut angle = [0.0; N];
        for ((a, &o), &qi) in angle.iter_mut().zip(&offsets).zip(q) {
            *a = o + qi;
        }
        let (mut sin, mut cos) = ([0.0; N], [0.0; N]);
        for ((s, c), &a) in sin.iter_mut().zip(&mut cos).zip(&angle) {
            (*s, *c) = sin_cos(a);
        }
        Some((sin, cos))
    }

    /// End-effector (last frame origin) position for joint angles `q` (rad).
    /// `q` must hold exactly [`DhChain::dof`] values.
    ///
    /// Up to eight joints, all the sines and cosines it needs come first, in one loop
    /// (47 ns for the iiwa against 56 ns one joint at a time), in as few lanes as the
    /// joints that can move the tip fill (six of the iiwa's seven).
    #[inline]
    pub fn position(&self, q: &[f64]) -> Vector3<f64> {
        debug_assert_eq!(q.len(), self.links.len());
        let batched = match self.turning() {
            0..=4 => self.position_batched::<4>(q),
            5 | 6 => self.position_batched::<6>(q),
            _ => self.position_batched::<BATCH>(q),
        };
        let [x, y, z] = batched
            .unwrap_or_else(|| self.tip_to_base(|i| sin_cos(q[i] + self.links[i].theta_offset)));
        Vector3::new(x, y, z)
    }

    /// [`DhChain::position`] from `N` joints' sines and cosines computed together.
    #[inline(always)]
    fn position_batched<const N: usize>(&self, q: &[f64]) -> Option<[f64; 3]> {
        let (sin, cos) = self.batch_sin_cos::<N>(q)?;
        Some(self.tip_to_base(|i| (sin[i], cos[i])))
    }

    /// [`DhChain::position`] of `a` and of `b` at once, one in each lane of the same SIMD
    /// instructions (BAS's two antennae): the same operations lane for lane, so the same
    /// bits as two calls.
    #[inline]
    pub fn position_pair(&self, a: &[f64], b: &[f64]) -> [Vector3<f64>; 2] {
        debug_assert!(a.len() == self.links.len() && b.len() == self.links.len());
        let [x, y, z] = self.tip_to_base(|i| {
            sin_cos_x2(f64x2::from([a[i], b[i]]) + f64x2::splat(self.links[i].theta_offset))
        });
        let (x, y, z) = (x.to_array(), y.to_array(), z.to_array());
        [0, 1].map(|l| Vector3::new(x[l], y[l], z[l]))
    }

    /// Maps the tip point back to the base, `p ← Rz(θ)(Rx(α)p + a·x̂) + d·ẑ`, last link
    /// first (a point costs about a third of the arithmetic of a frame), with joint `i`'s
    /// `(sin θ, cos θ)` from `sin_cos(i)`: for one joint vector, or for one per lane.
    /// The links that leave the tip on their axes are not walked and their joints'
    /// sines not asked for: each would turn the point `(0, 0, z)` into itself.
    #[inline(always)]
    fn tip_to_base<L: Lanes>(&self, sin_cos: impl Fn(usize) -> (L, L)) -> [L; 3] {
        let c = L::splat;
        let (mut x, mut y, mut z) = (c(0.0), c(0.0), c(self.tip_on_axis.z));
        for (i, link) in self.links[..self.turning()].iter().enumerate().rev() {
            (y, z) = match link.twist {
                Twist::None => (y, z),
                Twist::Quarter(sign) => (z * c(-sign), y * c(sign)),
                Twist::General { cos, sin } => (y * c(cos) - z * c(sin), y * c(sin) + z * c(cos)),
            };
            x = x + c(link.a);
            let (s, co) = sin_cos(i);
            (x, y) = (x * co - y * s, x * s + y * co);
            z = z + c(link.d);
        }
        [x, y, z]
    }

    /// Rotation (its columns the flange's axes) and origin of the last frame (the
    /// flange) in the base frame.
    pub fn frame(&self, q: &[f64]) -> (Matrix3<f64>, Vector3<f64>) {
        let f = self.walk(q, true, |_, _| {});
        (Matrix3::from_columns(&[f.x, f.y, f.z]), f.p)
    }

    /// Full pose of the last frame (the flange) in the base frame.
    pub fn pose(&self, q: &[f64]) -> Isometry3<f64> {
        let (r, p) = self.frame(q);
        super::pose_of(r, p)
    }

    /// Position Jacobian `∂p/∂q` written column by column into `columns` (one per joint),
    /// returning the end-effector position. Column `i` is `z_{i-1} × (p − o_{i-1})`.
    pub fn position_jacobian(&self, q: &[f64], columns: &mut [Vector3<f64>]) -> Vector3<f64> {
        self.jacobian(q, columns, None).p
    }

    /// [`DhChain::position_jacobian`], with each joint's axis (the angular Jacobian's
    /// column) in `axes`; returns the flange's rotation and origin.
    pub fn pose_jacobian(
        &self,
        q: &[f64],
        columns: &mut [Vector3<f64>],
        axes: &mut [Vector3<f64>],
    ) -> (Matrix3<f64>, Vector3<f64>) {
        let f = self.jacobian(q, columns, Some(axes));
        (Matrix3::from_columns(&[f.x, f.y, f.z]), f.p)
    }

    /// The position Jacobian into `columns`, and the joint axes into `axes` when given
    /// (the last frame is then complete); returns the last frame.
    fn jacobian(
        &self,
        q: &[f64],
        columns: &mut [Vector3<f64>],
        mut axes: Option<&mut [Vector3<f64>]>,
    ) -> Frame {
        debug_assert_eq!(q.len(), self.links.len());
        debug_assert_eq!(columns.len(), self.links.len());
        // Record each joint's axis in `columns` and its origin on the side (a short
        // chain's origins in a short array: zeroing 32 of them was a tenth of the call).
        let (mut short, mut long);
        let origins: &mut [Vector3<f64>] = if self.links.len() <= BATCH {
            short = [Vector3::zeros(); BATCH];
            &mut short
        } else {
            long = [Vector3::zeros(); MAX_JOINTS];
            &mut long
        };
        let f = self.walk(q, axes.is_some(), |i, f| {
            columns[i] = f.z;
            origins[i] = f.p;
            if let Some(axes) = axes.as_deref_mut() {
                axes[i] = f.z;
            }
        });
        super::revolute_columns(columns, origins, f.p, |_| true);
        f
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    fn planar(n: usize) -> DhChain {
        DhChain::new((0..n).map(|_| DhLink::new(0.0, 1.0, 0.0, 0.0)).collect())
    }

    #[test]
    fn planar_chain_matches_closed_form() {
        let chain = planar(3);
        let q = [0.3, -0.5, 1.1];
        let (mut x, mut y, mut s) = (0.0, 0.0, 0.0);
        for qi in q {
            s += qi;
            x += f64::cos(s);
            y += f64::sin(s);
        }
        let p = chain.position(&q);
        assert!((p - Vector3::new(x, y, 0.0)).norm() < 1e-14);
    }

    #[test]
    fn pose_origin_equals_position() {
        let chain = DhChain::new(vec![
            DhLink::new(0.34, 0.0, -FRAC_PI_2, 0.0),
            DhLink::new(0.0, 0.2, FRAC_PI_2, 0.1),
            DhLink::new(0.4, 0.05, 0.3, 0.0),
        ]);
        let q = [0.4, -1.0, 2.0];
        let pose = chain.pose(&q);
        assert!((pose.translation.vector - chain.position(&q)).norm() < 1e-14);
    }

    /// The two lanes compute what two calls do, bit for bit.
    #[test]
    fn a_pair_is_two_positions() {
        let chain = DhChain::new(vec![
            DhLink::new(0.34, 0.0, -FRAC_PI_2, 0.0),
            DhLink::new(0.0, 0.1, FRAC_PI_2, 0.3),
            DhLink::new(0.4, 0.05, 0.3, 0.0),
            DhLink::new(0.0, 0.0, 0.0, -0.2),
        ]);
        for k in 0..100 {
            let a: Vec<f64> = (0..4).map(|i| (k * 7 + i) as f64 * 0.37 - 3.0).collect();
            let b: Vec<f64> = a.iter().map(|q| 1.3 - 0.9 * q).collect();
            let [pa, pb] = chain.position_pair(&a, &b);
            let bits = |p: Vector3<f64>| p.map(f64::to_bits);
            assert_eq!(bits(pa), bits(chain.position(&a)));
            assert_eq!(bits(pb), bits(chain.position(&b)));
        }
    }

    /// The links that leave the tip on their axes are counted from the tip, and leaving
    /// them out of the walk gives the position of the whole walk (equal coordinates;
    /// only the sign of an exact zero could differ).
    #[test]
    fn a_joint_about_the_tip_is_not_walked() {
        let iiwa = [
            (0.34, -FRAC_PI_2),
            (0.0, FRAC_PI_2),
            (0.4, FRAC_PI_2),
            (0.0, -FRAC_PI_2),
            (0.4, -FRAC_PI_2),
            (0.0, FRAC_PI_2),
            (0.126, 0.0),
        ];
        let links = |rows: &[(f64, f64)]| {
            rows.iter()
                .map(|&(d, alpha)| DhLink::new(d, 0.0, alpha, 0.1))
                .collect()
        };
        let one = DhChain::new(links(&iiwa));
        assert_eq!(one.tip_on_axis, TipOnAxis { links: 1, z: 0.126 });
        // A twist at the tip itself keeps the point: it is still at the origin there.
        let two = DhChain::new(links(&[
            (0.3, FRAC_PI_2),
            (0.0, FRAC_PI_2),
            (0.05, 0.0),
            (0.1, 0.7),
        ]));
        assert_eq!(
            two.tip_on_axis,
            TipOnAxis {
                links: 2,
                z: 0.1 + 0.05
            }
        );
        assert_eq!(planar(3).tip_on_axis.links, 0);
        for chain in [one, two] {
            let walked_whole = DhChain {
                tip_on_axis: TipOnAxis { links: 0, z: 0.0 },
                ..chain.clone()
            };
            for k in 0..50 {
                let q: Vec<f64> = (0..chain.dof())
                    .map(|i| (k * 5 + i) as f64 * 0.41 - 2.5)
                    .collect();
                assert_eq!(chain.position(&q), walked_whole.position(&q));
                let b: Vec<f64> = q.iter().map(|x| 0.7 - x).collect();
                assert_eq!(
                    chain.position_pair(&q, &b),
                    walked_whole.position_pair(&q, &b)
                );
                assert!((chain.pose(&q).translation.vector - chain.position(&q)).norm() < 1e-14);
            }
        }
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        let chain = DhChain::new(vec![
            DhLink::new(0.34, 0.0, -FRAC_PI_2, 0.0),
            DhLink::new(0.0, 0.1, FRAC_PI_2, 0.0),
            DhLink::new(0.4, 0.0, FRAC_PI_2, 0.2),
            DhLink::new(0.0, 0.0, -FRAC_PI_2, 0.0),
            DhLink::new(0.126, 0.0, 0.0, 0.0),
        ]);
        crate::kinematics::assert_jacobian_matches_differences(
            &crate::kinematics::Chain::Dh(chain),
            &[0.3, 0.7, -0.4, 1.2, 0.5],
        );
    }
}
