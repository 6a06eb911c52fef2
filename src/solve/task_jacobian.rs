//! The Jacobian of one sample's task and its residual: three position rows, or, when the
//! sample asks an orientation, six rows `[J_p; s·J_ω]` with the residual `[e_p; s·e_ω]`
//! (`s` the rotation scale, `e_ω` the rotation vector to the target). With a free axis
//! the angular rows are projected onto the plane perpendicular to the tool axis: one of
//! the six rows is then zero, and the damped solves below treat it exactly as a 5×n
//! Jacobian would (its equation reads `μ²·y = 0`).
//!
//! DLS steps with it and the task-direction projector (`task_space.rs`) is built from it;
//! the position-only case keeps the 3×3 arithmetic, bit for bit what it was.

use nalgebra::{Matrix3, Matrix6, SMatrix, SVector, Vector3, Vector6};

/// A task Jacobian at one configuration, with its residual.
#[derive(Debug, Clone)]
pub(crate) struct TaskJacobian {
    /// Position columns (one per joint); also the position part of a pose Jacobian.
    pub(crate) linear: Vec<Vector3<f64>>,
    /// Angular columns, scratch for a pose Jacobian.
    pub(crate) angular: Vec<Vector3<f64>>,
    /// Pose columns `[J_p; s·J_ω]`, when the task has an orientation.
    pub(crate) pose: Vec<Vector6<f64>>,
    /// Whether the rows are the pose's (six) or the position's (three).
    pub(crate) is_pose: bool,
    /// The tip position `p`.
    pub(crate) tip: Vector3<f64>,
    /// The position residual `p_d − p`.
    pub(crate) residual: Vector3<f64>,
    /// The pose residual `[p_d − p; s·e_ω]`.
    pub(crate) pose_residual: Vector6<f64>,
}

/// `(JJᵀ + μ²I)` from the columns of `J`, the damping added last.
fn damped_gram<const R: usize>(columns: &[SVector<f64, R>], mu2: f64) -> SMatrix<f64, R, R> {
    let jjt: SMatrix<f64, R, R> = columns.iter().map(|c| c * c.transpose()).sum();
    jjt + SMatrix::<f64, R, R>::identity() * mu2
}

/// `step = Jᵀ(JJᵀ + μ²I)⁻¹e` from the columns of `J` (the damping first, then each
/// column's product, as DLS always summed them); false when it does not factor.
fn damped_solve<const R: usize>(
    columns: &[SVector<f64, R>],
    e: &SVector<f64, R>,
    mu2: f64,
    step: &mut [f64],
) -> bool {
    let mut a = SMatrix::<f64, R, R>::identity() * mu2;
    for c in columns {
        a += c * c.transpose();
    }
    let Some(y) = a.cholesky().map(|ch| ch.solve(e)) else {
        return false;
    };
    transpose_times(columns, &y, step);
    true
}

/// [`damped_solve`] for the three position rows, written out on the six entries of the
/// symmetric `JJᵀ + μ²I` that a Cholesky factor reads: the same operations in the same
/// order as nalgebra's generic factor and triangular solves (the same bits), without
/// their loops over views (the generic form was 12% of a DLS solve in `perf`).
fn damped_solve_position(
    columns: &[Vector3<f64>],
    e: &Vector3<f64>,
    mu2: f64,
    step: &mut [f64],
) -> bool {
    let (mut a00, mut a10, mut a20, mut a11, mut a21, mut a22) = (mu2, 0.0, 0.0, mu2, 0.0, mu2);
    for c in columns {
        a00 += c.x * c.x;
        a10 += c.y * c.x;
        a20 += c.z * c.x;
        a11 += c.y * c.y;
        a21 += c.z * c.y;
        a22 += c.z * c.z;
    }
    // A pivot that is not positive (or not a number) does not factor.
    let root = |v: f64| (v > 0.0).then(|| v.sqrt());
    let Some(d0) = root(a00) else { return false };
    let (l10, l20) = (a10 / d0, a20 / d0);
    let Some(d1) = root(a11 - l10 * l10) else {
        return false;
    };
    let l21 = (a21 - l10 * l20) / d1;
    let Some(d2) = root(a22 - l20 * l20 - l21 * l21) else {
        return false;
    };
    // L·z = e, then Lᵀ·y = z.
    let z0 = e.x / d0;
    let z1 = (e.y - z0 * l10) / d1;
    let z2 = (e.z - z0 * l20 - z1 * l21) / d2;
    let y2 = z2 / d2;
    let y1 = (z1 - l21 * y2) / d1;
    let y0 = (z0 - (l10 * y1 + l20 * y2)) / d0;
    transpose_times(columns, &Vector3::new(y0, y1, y2), step);
    true
}

/// `out = Jᵀ·y`, one entry per column.
fn transpose_times<const R: usize>(
    columns: &[SVector<f64, R>],
    y: &SVector<f64, R>,
    out: &mut [f64],
) {
    for (o, c) in out.iter_mut().zip(columns) {
        *o = c.dot(y);
    }
}

/// `J·d`.
fn times<const R: usize>(columns: &[SVector<f64, R>], d: &[f64]) -> SVector<f64, R> {
    columns.iter().zip(d).map(|(c, x)| c * *x).sum()
}

/// `(JJᵀ + μ²I)⁻¹` as [`super::task_space::TaskSpace`] keeps it. One lives in each
/// solver and is rewritten every sample, so the larger variant stays inline.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, Copy)]
pub(crate) enum DampedInverse {
    Position(Matrix3<f64>),
    Pose(Matrix6<f64>),
}

impl TaskJacobian {
    /// Room for `dof` joints.
    pub(crate) fn new(dof: usize) -> Self {
        Self {
            linear: vec![Vector3::zeros(); dof],
            angular: vec![Vector3::zeros(); dof],
            pose: vec![Vector6::zeros(); dof],
            is_pose: false,
            tip: Vector3::zeros(),
            residual: Vector3::zeros(),
            pose_residual: Vector6::zeros(),
        }
    }

    /// The damped least-squares step `Jᵀ(JJᵀ + μ²I)⁻¹e` into `step`; false when the
    /// damped matrix does not factor (non-finite input).
    pub(crate) fn damped_step(&self, mu2: f64, step: &mut [f64]) -> bool {
        if self.is_pose {
            damped_solve(&self.pose, &self.pose_residual, mu2, step)
        } else {
            damped_solve_position(&self.linear, &self.residual, mu2, step)
        }
    }

    /// `(JJᵀ + μ²I)⁻¹`, zero when it does not exist (non-finite input).
    pub(crate) fn damped_inverse(&self, mu2: f64) -> DampedInverse {
        if self.is_pose {
            let inverse = damped_gram(&self.pose, mu2)
                .cholesky()
                .map(|c| c.inverse())
                .unwrap_or_else(Matrix6::zeros);
            DampedInverse::Pose(inverse)
        } else {
            let inverse = damped_gram(&self.linear, mu2)
                .try_inverse()
                .unwrap_or_else(Matrix3::zeros);
            DampedInverse::Position(inverse)
        }
    }

    /// `dir ← Jᵀ·inverse·r`: the joint move (damped least squares) that moves the task by
    /// `r` (its first three entries position, the next three scaled rotation).
    pub(crate) fn pull(&self, inverse: &DampedInverse, r: &[f64; 6], dir: &mut [f64]) {
        match inverse {
            DampedInverse::Position(m) => {
                transpose_times(&self.linear, &(m * Vector3::new(r[0], r[1], r[2])), dir)
            }
            DampedInverse::Pose(m) => transpose_times(&self.pose, &(m * Vector6::from(*r)), dir),
        }
    }

    /// `dir ← Jᵀ·inverse·J·dir` (the damped projector onto the task directions); returns
    /// the new squared length.
    pub(crate) fn project(&self, inverse: &DampedInverse, dir: &mut [f64]) -> f64 {
        match inverse {
            DampedInverse::Position(m) => {
                let pulled = m * times(&self.linear, dir);
                transpose_times(&self.linear, &pulled, dir);
            }
            DampedInverse::Pose(m) => {
                let pulled = m * times(&self.pose, dir);
                transpose_times(&self.pose, &pulled, dir);
            }
        }
        dir.iter().map(|d| d * d).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// The written-out position solve gives nalgebra's generic Cholesky solve bit for
    /// bit, on well and badly conditioned Jacobians, and refuses what it refuses.
    #[test]
    fn the_position_solve_is_the_generic_one_bit_for_bit() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        for case in 0..2000 {
            let scale = [1.0, 1e-3, 1e-6][case % 3];
            let columns: Vec<Vector3<f64>> = (0..7)
                .map(|_| Vector3::from_fn(|_, _| rng.random_range(-1.0..1.0) * scale))
                .collect();
            let e = Vector3::from_fn(|_, _| rng.random_range(-1e-3..1e-3));
            let mu2 = [1e-4, 1e-12, 0.0][case % 3];
            let (mut ours, mut generic) = ([0.0; 7], [0.0; 7]);
            let solved = damped_solve_position(&columns, &e, mu2, &mut ours);
            assert_eq!(solved, damped_solve(&columns, &e, mu2, &mut generic));
            let bits = |s: &[f64; 7]| s.map(f64::to_bits);
            assert_eq!(bits(&ours), bits(&generic), "case {case}");
        }
        let singular = vec![Vector3::new(1.0, 0.0, 0.0); 7];
        let mut step = [0.0; 7];
        assert!(!damped_solve_position(
            &singular,
            &Vector3::x(),
            0.0,
            &mut step
        ));
        let nan = vec![Vector3::new(f64::NAN, 0.0, 0.0); 7];
        assert!(!damped_solve_position(&nan, &Vector3::x(), 1e-4, &mut step));
    }
}
