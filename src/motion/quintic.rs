//! The smooth shape of a piece: per joint, the quintic polynomial that leaves one state
//! (position, velocity, acceleration) and arrives at another in exactly `Ts` (quintic
//! Hermite interpolation). Through samples whose velocities and accelerations are the
//! samples' own central differences, consecutive quintics join with continuous position,
//! velocity and acceleration and follow the planned path closely between samples.
//!
//! A quintic is used only where it keeps every limit, checked exactly: its extremes on
//! `[0, Ts]` are at the ends or where its derivative vanishes, and each derivative's
//! roots are found between the roots of the next (bisection on monotone stretches), so
//! the checks hold over continuous time, not at sample points.

/// `q(t) = Σ c[n] tⁿ` over `[0, duration]`.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Quintic {
    pub c: [f64; 6],
}

impl Quintic {
    /// The quintic from `(q0, v0, a0)` at 0 to `(q1, v1, a1)` at `t`.
    pub(crate) fn hermite(from: (f64, f64, f64), to: (f64, f64, f64), t: f64) -> Self {
        let ((q0, v0, a0), (q1, v1, a1)) = (from, to);
        let (t2, t3) = (t * t, t * t * t);
        let (t4, t5) = (t3 * t, t3 * t2);
        let dq = q1 - q0;
        Self {
            c: [
                q0,
                v0,
                0.5 * a0,
                (20.0 * dq - (8.0 * v1 + 12.0 * v0) * t - (3.0 * a0 - a1) * t2) / (2.0 * t3),
                (-30.0 * dq + (14.0 * v1 + 16.0 * v0) * t + (3.0 * a0 - 2.0 * a1) * t2)
                    / (2.0 * t4),
                (12.0 * dq - 6.0 * (v1 + v0) * t - (a0 - a1) * t2) / (2.0 * t5),
            ],
        }
    }

    /// Position at `t`: the `q` of [`Quintic::at`], by the same operations.
    pub(crate) fn position(&self, t: f64) -> f64 {
        let c = &self.c;
        c[0] + t * (c[1] + t * (c[2] + t * (c[3] + t * (c[4] + t * c[5]))))
    }

    /// Position, velocity and acceleration at `t`.
    pub(crate) fn at(&self, t: f64) -> (f64, f64, f64) {
        let c = &self.c;
        let q = self.position(t);
        let v = c[1] + t * (2.0 * c[2] + t * (3.0 * c[3] + t * (4.0 * c[4] + t * 5.0 * c[5])));
        let a = 2.0 * c[2] + t * (6.0 * c[3] + t * (12.0 * c[4] + t * 20.0 * c[5]));
        (q, v, a)
    }

    /// The polynomial's `n`-th derivative's coefficients (lowest power first).
    fn derivative(&self, n: usize) -> Poly {
        (0..n).fold(self.c, |p, _| differentiate(&p))
    }

    /// (min, max) of the `n`-th derivative over `[0, t]`.
    pub(crate) fn range(&self, n: usize, t: f64) -> (f64, f64) {
        let p = self.derivative(n);
        let degree = 5 - n.min(5);
        let mut at = [0.0; MAX_ROOTS];
        let found = roots(
            &differentiate(&p),
            degree.saturating_sub(1),
            0.0,
            t,
            &mut at,
        );
        at[..found]
            .iter()
            .chain(&[0.0, t])
            .map(|&x| eval(&p, degree, x))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), y| {
                (lo.min(y), hi.max(y))
            })
    }

    /// Largest magnitude of the `n`-th derivative over `[0, t]`.
    pub(crate) fn peak(&self, n: usize, t: f64) -> f64 {
        let (lo, hi) = self.range(n, t);
        lo.abs().max(hi.abs())
    }
}

/// A polynomial of degree at most 5, lowest power first.
type Poly = [f64; 6];
/// Most real roots such a polynomial has.
const MAX_ROOTS: usize = 5;
/// Bisection stops when the bracket is this fraction of the interval: the value at an
/// extreme found so is off by the square of it, far below any limit's margin.
const RESOLUTION: f64 = 1e-10;

fn differentiate(p: &Poly) -> Poly {
    [p[1], 2.0 * p[2], 3.0 * p[3], 4.0 * p[4], 5.0 * p[5], 0.0]
}

fn eval(p: &Poly, degree: usize, x: f64) -> f64 {
    p[..=degree].iter().rev().fold(0.0, |acc, c| acc * x + c)
}

/// The real roots of `p` (of degree `degree`) in `[lo, hi]`, ascending, into `out`;
/// returns how many. Between consecutive roots of its derivative `p` is monotone, so
/// each sign change there is one root, found by bisection.
fn roots(p: &Poly, degree: usize, lo: f64, hi: f64, out: &mut [f64; MAX_ROOTS]) -> usize {
    if degree == 0 {
        return 0;
    }
    if degree == 1 {
        if p[1] == 0.0 {
            return 0;
        }
        let x = -p[0] / p[1];
        out[0] = x;
        return usize::from((lo..=hi).contains(&x));
    }
    if degree == 2 && p[2] != 0.0 {
        // Closed form, in the cancellation-free arrangement.
        let disc = p[1] * p[1] - 4.0 * p[2] * p[0];
        if disc < 0.0 {
            return 0;
        }
        let h = -0.5 * (p[1] + disc.sqrt().copysign(p[1]));
        let mut pair = [h / p[2], if h != 0.0 { p[0] / h } else { h / p[2] }];
        pair.sort_by(f64::total_cmp);
        let mut found = 0;
        for x in pair {
            if (lo..=hi).contains(&x) && (found == 0 || out[found - 1] != x) {
                out[found] = x;
                found += 1;
            }
        }
        return found;
    }
    let mut edges = [0.0; MAX_ROOTS + 2];
    edges[0] = lo;
    let mut inner = [0.0; MAX_ROOTS];
    let k = roots(&differentiate(p), degree - 1, lo, hi, &mut inner);
    edges[1..=k].copy_from_slice(&inner[..k]);
    edges[k + 1] = hi;
    let mut found = 0;
    for w in edges[..k + 2].windows(2) {
        if let Some(x) = bisect(p, degree, w[0], w[1], RESOLUTION * (hi - lo)) {
            out[found] = x;
            found += 1;
        }
    }
    found
}

/// The root of `p` in `[a, b]` where it changes sign, to within `tolerance`.
fn bisect(p: &Poly, degree: usize, mut a: f64, mut b: f64, tolerance: f64) -> Option<f64> {
    let (mut fa, fb) = (eval(p, degree, a), eval(p, degree, b));
    if fa == 0.0 {
        return Some(a);
    }
    if fa.signum() == fb.signum() {
        return None;
    }
    while b - a > tolerance {
        let m = 0.5 * (a + b);
        if m <= a || m >= b {
            break;
        }
        let fm = eval(p, degree, m);
        if fm.signum() == fa.signum() {
            (a, fa) = (m, fm);
        } else {
            b = m;
        }
    }
    Some(0.5 * (a + b))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hermite_meets_both_states() {
        let q = Quintic::hermite((0.3, -0.2, 1.5), (0.5, 0.4, -2.0), 0.2);
        let close = |a: (f64, f64, f64), b: (f64, f64, f64)| {
            (a.0 - b.0).abs() < 1e-12 && (a.1 - b.1).abs() < 1e-10 && (a.2 - b.2).abs() < 1e-8
        };
        assert!(close(q.at(0.0), (0.3, -0.2, 1.5)));
        assert!(close(q.at(0.2), (0.5, 0.4, -2.0)), "{:?}", q.at(0.2));
    }

    #[test]
    fn extremes_are_exact_over_the_interval() {
        let q = Quintic::hermite((0.0, 1.0, 0.0), (0.0, 1.0, 0.0), 1.0);
        // Dense sampling never exceeds the computed ranges, and comes within 1e-6.
        for n in 0..4 {
            let (lo, hi) = q.range(n, 1.0);
            let (mut s_lo, mut s_hi) = (f64::INFINITY, f64::NEG_INFINITY);
            let p = q.derivative(n);
            for i in 0..=100_000 {
                let y = eval(&p, 5 - n, i as f64 / 100_000.0);
                s_lo = s_lo.min(y);
                s_hi = s_hi.max(y);
            }
            assert!(
                s_lo >= lo - 1e-12 && s_hi <= hi + 1e-12,
                "{n}: {lo} {hi} vs {s_lo} {s_hi}"
            );
            assert!(s_lo - lo < 1e-6 && hi - s_hi < 1e-6, "{n}");
        }
    }

    proptest::proptest! {
        /// On random quintics, no point of a dense sampling is outside the computed
        /// range of any derivative.
        #[test]
        fn no_sampled_point_leaves_the_range(
            from in proptest::array::uniform3(-5.0..5.0f64),
            to in proptest::array::uniform3(-5.0..5.0f64),
            t in 0.001..1.0f64,
        ) {
            let q = Quintic::hermite((from[0], from[1], from[2]), (to[0], to[1], to[2]), t);
            for n in 0..4 {
                let (lo, hi) = q.range(n, t);
                let p = q.derivative(n);
                let slack = 1e-9 * (lo.abs().max(hi.abs()) + 1.0);
                for i in 0..=2000 {
                    let y = eval(&p, 5 - n, t * i as f64 / 2000.0);
                    proptest::prop_assert!(y >= lo - slack && y <= hi + slack, "{n}: {y} outside [{lo}, {hi}]");
                }
            }
        }
    }
}
