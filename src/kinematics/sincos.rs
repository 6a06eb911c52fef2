//! A fast `(sin, cos)` for joint angles: the kinematics hot path spends much of its time
//! here, and libm's general routines branch on the argument's size.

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
        }
        assert!(worst < 4e-16, "worst deviation {worst}");
    }
}
