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

use crate::robot::MAX_JOINTS;
use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};

/// `(sin x, cos x)` for `|x| ≤ 1e5`, accurate to a couple of ulp: a Cody–Waite reduction
/// by π/2 in three parts, then the fdlibm minimax polynomials on `[−π/4, π/4]`.
/// Joint angles are validated to far below that bound, so no slow path is needed, and
/// without branches the evaluations for several joints overlap in the pipeline.
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    // π/2 split so that k·P1 and k·P2 are exact for |k| < 2^20 (fdlibm's pio2_1, pio2_2,
    // pio2_2t), and 2/π.
    const P1: f64 = 1.570_796_326_734_125_6;
    const P2: f64 = 6.077_100_506_303_966e-11;
    const P3: f64 = 2.022_266_248_795_950_6e-21;
    const TWO_OVER_PI: f64 = std::f64::consts::FRAC_2_PI;
    // Adding and subtracting 1.5·2^52 rounds to the nearest integer without a libm call.
    const ROUNDER: f64 = 6_755_399_441_055_744.0;
    // fdlibm's __kernel_sin and __kernel_cos coefficients, digits as published.
    #[allow(clippy::excessive_precision)]
    const S: [f64; 6] = [
        -1.666_666_666_666_663_2e-1,
        8.333_333_333_322_49e-3,
        -1.984_126_982_985_795e-4,
        2.755_731_370_707_006_8e-6,
        -2.505_076_025_340_686_3e-8,
        1.589_690_995_211_55e-10,
    ];
    #[allow(clippy::excessive_precision)]
    const C: [f64; 6] = [
        4.166_666_666_666_660_2e-2,
        -1.388_888_888_887_411e-3,
        2.480_158_728_947_673e-5,
        -2.755_731_435_139_066_3e-7,
        2.087_572_321_298_175e-9,
        -1.135_964_755_778_819_5e-11,
    ];
    let k = (x * TWO_OVER_PI + ROUNDER) - ROUNDER;
    let r = ((x - k * P1) - k * P2) - k * P3;
    let z = r * r;
    let s = r + r * z * (S[0] + z * (S[1] + z * (S[2] + z * (S[3] + z * (S[4] + z * S[5])))));
    let c = 1.0 - 0.5 * z
        + z * z * (C[0] + z * (C[1] + z * (C[2] + z * (C[3] + z * (C[4] + z * C[5])))));
    // The low bits of `x·2/π + ROUNDER` hold k mod 4 (two's complement in the mantissa);
    // the quadrant is applied by bit masks rather than branches.
    let quadrant = (x * TWO_OVER_PI + ROUNDER).to_bits();
    let swap = 0u64.wrapping_sub(quadrant & 1);
    let (sb, cb) = (s.to_bits(), c.to_bits());
    let sin = (sb & !swap) | (cb & swap);
    let cos = ((cb & !swap) | (sb & swap)) ^ (swap & SIGN);
    let flip = (quadrant & 2) << 62;
    (f64::from_bits(sin ^ flip), f64::from_bits(cos ^ flip))
}

/// Sign bit of an f64.
const SIGN: u64 = 1 << 63;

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

/// A serial chain of revolute joints in standard DH form.
#[derive(Debug, Clone, PartialEq)]
pub struct DhChain {
    links: Vec<DhLink>,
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
        Self { links }
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.links.len()
    }

    /// Walks the chain from the base, calling `before_joint(i, frame)` with the frame
    /// whose z axis is joint `i`'s axis, and returns the last frame. The last twist is
    /// skipped unless `full` is set, since a position does not need it.
    #[inline(always)]
    fn walk(&self, q: &[f64], full: bool, mut before_joint: impl FnMut(usize, &Frame)) -> Frame {
        let mut f = Frame::BASE;
        let last = self.links.len().saturating_sub(1);
        for (i, (link, &qi)) in self.links.iter().zip(q).enumerate() {
            before_joint(i, &f);
            let y = f.turn_and_shift(link, sin_cos(qi + link.theta_offset));
            if full || i < last {
                f.twist(link, y);
            }
        }
        f
    }

    /// End-effector (last frame origin) position for joint angles `q` (rad).
    /// `q` must hold exactly [`DhChain::dof`] values.
    #[inline]
    pub fn position(&self, q: &[f64]) -> Vector3<f64> {
        debug_assert_eq!(q.len(), self.links.len());
        // Map the tip point back to the base, `p ← Rz(θ)(Rx(α)p + a·x̂) + d·ẑ`, last link
        // first: a point costs about a third of the arithmetic of a frame.
        let (mut x, mut y, mut z) = (0.0, 0.0, 0.0);
        for (link, &qi) in self.links.iter().zip(q).rev() {
            (y, z) = match link.twist {
                Twist::None => (y, z),
                Twist::Quarter(sign) => (-z * sign, y * sign),
                Twist::General { cos, sin } => (y * cos - z * sin, y * sin + z * cos),
            };
            x += link.a;
            // A point on the joint axis does not move with the joint (the iiwa's flange
            // centre and A7): skip its trigonometry.
            if x != 0.0 || y != 0.0 {
                let (s, c) = sin_cos(qi + link.theta_offset);
                (x, y) = (x * c - y * s, x * s + y * c);
            }
            z += link.d;
        }
        Vector3::new(x, y, z)
    }

    /// Full pose of the last frame (the flange) in the base frame.
    pub fn pose(&self, q: &[f64]) -> Isometry3<f64> {
        let f = self.walk(q, true, |_, _| {});
        let r = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[f.x, f.y, f.z]));
        Isometry3::from_parts(
            Translation3::from(f.p),
            UnitQuaternion::from_rotation_matrix(&r),
        )
    }

    /// Position Jacobian `∂p/∂q` written column by column into `columns` (one per joint),
    /// returning the end-effector position. Column `i` is `z_{i-1} × (p − o_{i-1})`.
    pub fn position_jacobian(&self, q: &[f64], columns: &mut [Vector3<f64>]) -> Vector3<f64> {
        debug_assert_eq!(q.len(), self.links.len());
        debug_assert_eq!(columns.len(), self.links.len());
        // Record each joint's axis in `columns` and its origin on the side.
        let mut origins = [Vector3::zeros(); MAX_JOINTS];
        let f = self.walk(q, false, |i, f| {
            columns[i] = f.z;
            origins[i] = f.p;
        });
        let p = f.p;
        for (col, o) in columns.iter_mut().zip(&origins) {
            *col = col.cross(&(p - o));
        }
        p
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
    fn fast_sin_cos_matches_libm() {
        let mut worst: f64 = 0.0;
        for i in 0..200_001 {
            let x = -700.0 + 1400.0 * i as f64 / 200_000.0;
            let (s, c) = sin_cos(x);
            worst = worst.max((s - x.sin()).abs()).max((c - x.cos()).abs());
        }
        assert!(worst < 4e-16, "worst deviation {worst}");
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

    #[test]
    fn jacobian_matches_finite_differences() {
        let chain = DhChain::new(vec![
            DhLink::new(0.34, 0.0, -FRAC_PI_2, 0.0),
            DhLink::new(0.0, 0.1, FRAC_PI_2, 0.0),
            DhLink::new(0.4, 0.0, FRAC_PI_2, 0.2),
            DhLink::new(0.0, 0.0, -FRAC_PI_2, 0.0),
            DhLink::new(0.126, 0.0, 0.0, 0.0),
        ]);
        let q = [0.3, 0.7, -0.4, 1.2, 0.5];
        let mut cols = vec![Vector3::zeros(); 5];
        let p = chain.position_jacobian(&q, &mut cols);
        assert!((p - chain.position(&q)).norm() < 1e-14);
        let h = 1e-6;
        for i in 0..5 {
            let mut qp = q;
            let mut qm = q;
            qp[i] += h;
            qm[i] -= h;
            let fd = (chain.position(&qp) - chain.position(&qm)) / (2.0 * h);
            assert!(
                (fd - cols[i]).norm() < 1e-8,
                "column {i}: {fd} vs {}",
                cols[i]
            );
        }
    }
}
