//! A fast `(sin, cos)` for joint angles: the kinematics hot path spends much of its time
//! here, and libm's general routines branch on the argument's size.

use std::num::Wrapping;
use std::ops::{Add, BitAnd, BitOr, BitXor, Mul, Not, Sub};
use wide::{f64x2, u64x2};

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

/// `(sin x, cos x)` for `|x| ≤ 1e5`, accurate to a couple of ulp: a Cody–Waite reduction
/// by π/2 in three parts, then the fdlibm minimax polynomials on `[−π/4, π/4]`.
/// Joint angles are validated to far below that bound, so no slow path is needed, and
/// without branches the evaluations for several joints overlap in the pipeline.
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    kernel(x)
}

/// [`sin_cos`] of two angles in the two lanes of one SIMD register, lane for lane the
/// same operations, so the same bits.
#[inline(always)]
pub fn sin_cos_x2(x: f64x2) -> (f64x2, f64x2) {
    kernel(x)
}

/// A number, or the lanes of a SIMD register, as the kernel and the kinematics that use
/// it compute with: arithmetic, constants, and the bits as an unsigned integer.
pub(crate) trait Lanes:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self>
{
    type Bits: Copy
        + BitAnd<Output = Self::Bits>
        + BitOr<Output = Self::Bits>
        + BitXor<Output = Self::Bits>
        + Not<Output = Self::Bits>
        + Sub<Output = Self::Bits>;
    fn splat(v: f64) -> Self;
    fn shl(b: Self::Bits, n: u32) -> Self::Bits;
    fn bits(v: u64) -> Self::Bits;
    fn to_bits(self) -> Self::Bits;
    fn from_bits(b: Self::Bits) -> Self;
}

impl Lanes for f64 {
    type Bits = Wrapping<u64>;
    #[inline(always)]
    fn splat(v: f64) -> Self {
        v
    }
    #[inline(always)]
    fn shl(b: Self::Bits, n: u32) -> Self::Bits {
        Wrapping(b.0 << n)
    }
    #[inline(always)]
    fn bits(v: u64) -> Self::Bits {
        Wrapping(v)
    }
    #[inline(always)]
    fn to_bits(self) -> Self::Bits {
        Wrapping(f64::to_bits(self))
    }
    #[inline(always)]
    fn from_bits(b: Self::Bits) -> Self {
        f64::from_bits(b.0)
    }
}

impl Lanes for f64x2 {
    type Bits = u64x2;
    #[inline(always)]
    fn splat(v: f64) -> Self {
        f64x2::splat(v)
    }
    #[inline(always)]
    fn shl(b: Self::Bits, n: u32) -> Self::Bits {
        b << n
    }
    #[inline(always)]
    fn bits(v: u64) -> Self::Bits {
        u64x2::splat(v)
    }
    #[inline(always)]
    fn to_bits(self) -> Self::Bits {
        wide::bytemuck::cast(self)
    }
    #[inline(always)]
    fn from_bits(b: Self::Bits) -> Self {
        wide::bytemuck::cast(b)
    }
}

/// The kernel of [`sin_cos`], for one number or for the lanes of a SIMD register.
#[inline(always)]
fn kernel<L: Lanes>(x: L) -> (L, L) {
    let c = L::splat;
    let k = (x * c(TWO_OVER_PI) + c(ROUNDER)) - c(ROUNDER);
    let r = ((x - k * c(P1)) - k * c(P2)) - k * c(P3);
    let z = r * r;
    let poly = |k: &[f64; 6]| {
        c(k[0]) + z * (c(k[1]) + z * (c(k[2]) + z * (c(k[3]) + z * (c(k[4]) + z * c(k[5])))))
    };
    let s = r + r * z * poly(&S);
    let co = c(1.0) - c(0.5) * z + z * z * poly(&C);
    // The low bits of `x·2/π + ROUNDER` hold k mod 4 (two's complement in the mantissa);
    // the quadrant is applied by bit masks rather than branches.
    let quadrant = (x * c(TWO_OVER_PI) + c(ROUNDER)).to_bits();
    let swap = L::bits(0) - (quadrant & L::bits(1));
    let (sb, cb) = (s.to_bits(), co.to_bits());
    let sin = (sb & !swap) | (cb & swap);
    let cos = ((cb & !swap) | (sb & swap)) ^ (swap & L::bits(SIGN));
    let flip = L::shl(quadrant & L::bits(2), 62);
    (L::from_bits(sin ^ flip), L::from_bits(cos ^ flip))
}

/// Sign bit of an f64.
const SIGN: u64 = 1 << 63;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_sin_cos_matches_libm() {
        let mut worst: f64 = 0.0;
        for i in 0..200_001 {
            let x = -700.0 + 1400.0 * i as f64 / 200_000.0;
            let (s, c) = sin_cos(x);
            worst = worst.max((s - x.sin()).abs()).max((c - x.cos()).abs());
            let (s2, c2) = sin_cos_x2(f64x2::from([x, -0.5 * x]));
            let (sh, ch) = sin_cos(-0.5 * x);
            assert_eq!(s2.to_array().map(f64::to_bits), [s, sh].map(f64::to_bits));
            assert_eq!(c2.to_array().map(f64::to_bits), [c, ch].map(f64::to_bits));
        }
        assert!(worst < 4e-16, "worst deviation {worst}");
    }
}
