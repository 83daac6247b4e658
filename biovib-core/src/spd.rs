//! `M x = f` for a symmetric positive definite M by LDLᵀ: the solve of every right-hand side
//! of a model whose mass matrix depends on its coordinates, compiled ([`ldlt_solve`], static
//! size) or read from a model file ([`ldlt_solve_dynamic`]). Both run one [`solve_in`], so a
//! model file's accelerations equal its compiled model's bit for bit (their M and f do).
//! [`Ldlt`] runs it too and keeps the factors for more right-hand sides: the KKT systems of
//! constrained models (M, with the forcing and one right-hand side per constraint, and the
//! Schur complement of the constraints) and the constant M an integrator factors once.
//!
//! nalgebra's `Cholesky` of static size is general code: its loops and its square roots
//! take 390 ns for an 8 × 8 mass matrix on the development machine, twice the time of the
//! model's whole M and f (the 8-link pendulum chain, 175 ns). The factorisation here has
//! constant bounds the compiler unrolls (the static size reaches [`solve_in`] through
//! inlining), no square root, one division per pivot, and folds the forward substitution into
//! the factorisation: 133 ns for the same matrix (a temporary harness timing both on the
//! chain's M, best of seven runs of two million calls, pinned; measured before the static
//! solve shared [`solve_in`] with the dynamic one, after which the criterion benchmark of
//! the chain's right-hand side was unchanged). LDLᵀ without pivoting is
//! backward stable for a positive definite M, as Cholesky is.

use nalgebra::{DMatrix, SMatrix, SVector};

use crate::model::ModelError;

/// `M⁻¹ f` for M of static size (see [`solve_in`]); `None` when M is not positive definite or
/// its lower triangle is not finite.
#[inline]
pub(crate) fn ldlt_solve<const N: usize>(
    m: &SMatrix<f64, N, N>,
    f: &SVector<f64, N>,
) -> Option<SVector<f64, N>> {
    let mut l = [[0.0; N]; N];
    let mut row = [0.0; N];
    let mut inverse_pivot = [0.0; N];
    let mut x = *f;
    let solved = solve_in(
        N,
        |i, j| m[(i, j)],
        x.as_mut_slice(),
        l.as_flattened_mut(),
        &mut row,
        &mut inverse_pivot,
    );
    solved.then_some(x)
}

/// [`ldlt_solve`] for M of any size: `f` becomes `M⁻¹ f`; `false` (and `f` undefined) when M
/// is not positive definite or its lower triangle is not finite.
// Model files (the interpreter, features `codegen` and `numerics`) are its only callers.
#[cfg_attr(not(feature = "codegen"), allow(dead_code))]
pub(crate) fn ldlt_solve_dynamic(m: &DMatrix<f64>, f: &mut [f64]) -> bool {
    Ldlt::with_size(m.nrows()).factor_solve(m, f)
}

/// The LDLᵀ factors of a positive definite matrix of run-time size, kept to solve more
/// right-hand sides: M of a constrained model (its forcing and one right-hand side per
/// constraint), and the constant M an integrator factors once. The Schur complement of the
/// constraints is factored by it too, solving its one right-hand side on the way, and its
/// smallest pivot tells dependent constraints. Its storage is allocated once, by
/// [`Ldlt::with_size`]; factoring and solving allocate nothing.
#[derive(Clone, Debug)]
pub(crate) struct Ldlt {
    n: usize,
    /// L row by row (`l[i n + j]`, j < i).
    l: Vec<f64>,
    row: Vec<f64>,
    /// 1/dᵢ.
    inverse_pivot: Vec<f64>,
}

impl Ldlt {
    /// Storage for the factors of an n × n matrix.
    pub(crate) fn with_size(n: usize) -> Self {
        Ldlt {
            n,
            l: vec![0.0; n * n],
            row: vec![0.0; n],
            inverse_pivot: vec![0.0; n],
        }
    }

    /// Factors `m` (its lower triangle; n × n) and solves `x ← M⁻¹ x` on the way, by
    /// [`solve_in`]: `false` (the factors and x undefined) when M is not positive definite or
    /// its lower triangle is not finite.
    pub(crate) fn factor_solve(&mut self, m: &DMatrix<f64>, x: &mut [f64]) -> bool {
        debug_assert!(m.nrows() == self.n && m.ncols() == self.n && x.len() == self.n);
        solve_in(
            self.n,
            |i, j| m[(i, j)],
            x,
            &mut self.l,
            &mut self.row,
            &mut self.inverse_pivot,
        )
    }

    /// [`Ldlt::factor_solve`] for a model's mass matrix at time `t` (s), with
    /// [`ModelError::MassNotPositiveDefinite`] when M is not positive definite or not finite:
    /// every entry is checked here, since the factorisation reads the lower triangle only.
    pub(crate) fn factor_mass(
        &mut self,
        m: &DMatrix<f64>,
        x: &mut [f64],
        t: f64,
    ) -> Result<(), ModelError> {
        if m.iter().any(|v| !v.is_finite()) || !self.factor_solve(m, x) {
            return Err(ModelError::MassNotPositiveDefinite { t });
        }
        Ok(())
    }

    /// `x ← M⁻¹ x` with the factors of the last [`Ldlt::factor_solve`], which must have
    /// returned `true`: a failed one leaves the factors of two matrices mixed.
    pub(crate) fn solve(&self, x: &mut [f64]) {
        let (n, l) = (self.n, &self.l[..]);
        let x = &mut x[..n];
        for i in 0..n {
            let mut yi = x[i];
            for j in 0..i {
                yi -= l[i * n + j] * x[j];
            }
            x[i] = yi;
        }
        back_substitute(n, l, &self.inverse_pivot, x);
    }

    /// The smallest pivot dᵢ of the last factorisation, which must have succeeded (see
    /// [`Ldlt::solve`]): the square of Cholesky's smallest diagonal entry; +∞ for a 0 × 0
    /// matrix.
    pub(crate) fn smallest_pivot(&self) -> f64 {
        1.0 / self.inverse_pivot.iter().copied().fold(0.0, f64::max)
    }
}

/// `x ← D⁻¹ x` for the diagonal `d(i)` of a diagonal M; `false` when an entry of the
/// diagonal is not positive and finite. The compiled and the model-file solves of a diagonal
/// M both run it.
#[inline(always)]
pub(crate) fn diagonal_solve_in(d: impl Fn(usize) -> f64, x: &mut [f64]) -> bool {
    for (i, v) in x.iter_mut().enumerate() {
        let d = d(i);
        // `!(d > 0)` also catches NaN.
        if !(d > 0.0 && d.is_finite()) {
            return false;
        }
        *v /= d;
    }
    true
}

/// `x ← M⁻¹ x` for the n × n matrix whose entries `m(i, j)` gives, reading its lower triangle
/// only; `false` when a pivot is not a positive normal number (M is not positive definite, or
/// its lower triangle is not finite). `l` (n², L row by row), `row` and `inverse_pivot` (n)
/// are scratch; each entry is written before it is read, so their contents do not matter.
///
/// A non-finite entry always reaches its row's pivot: NaN propagates, and an infinite
/// `Mᵢⱼ` makes `aᵢⱼ` and `Lᵢⱼ` infinite of one sign (the pivots are positive), so that
/// `aᵢⱼ Lᵢⱼ` is +∞ and the pivot −∞ or NaN. A positive pivot below the smallest normal
/// number (≈ 2.2e-308) is declined too: its reciprocal would overflow and turn the solution
/// into infinities or NaN, where a mass matrix in SI units has no such pivot.
///
/// Row by row (each needs only the rows above it): with `aᵢⱼ = Lᵢⱼ dⱼ`,
/// `aᵢⱼ = Mᵢⱼ − Σ_{k<j} aᵢₖ Lⱼₖ`, `Lᵢⱼ = aᵢⱼ / dⱼ`, `dᵢ = Mᵢᵢ − Σ_{k<i} aᵢₖ Lᵢₖ`, and
/// `yᵢ = xᵢ − Σ_{j<i} Lᵢⱼ yⱼ` (so `y = L⁻¹ x`, written over x); then `x = L⁻ᵀ D⁻¹ y`. That is
/// n³/6 multiply-adds, half those of a factorisation that scales each row by its pivot anew.
#[inline(always)]
fn solve_in(
    n: usize,
    m: impl Fn(usize, usize) -> f64,
    x: &mut [f64],
    l: &mut [f64],
    row: &mut [f64],
    inverse_pivot: &mut [f64],
) -> bool {
    let (x, l, a, inverse_pivot) = (
        &mut x[..n],
        &mut l[..n * n],
        &mut row[..n],
        &mut inverse_pivot[..n],
    );
    for i in 0..n {
        let mut yi = x[i];
        for j in 0..i {
            let mut s = m(i, j);
            for k in 0..j {
                s -= a[k] * l[j * n + k];
            }
            a[j] = s;
            let lij = s * inverse_pivot[j];
            l[i * n + j] = lij;
            yi -= lij * x[j];
        }
        let mut d = m(i, i);
        for k in 0..i {
            d -= a[k] * l[i * n + k];
        }
        // Normal: neither zero, subnormal, infinite nor NaN.
        if !(d > 0.0 && d.is_normal()) {
            return false;
        }
        inverse_pivot[i] = 1.0 / d;
        x[i] = yi;
    }
    back_substitute(n, l, inverse_pivot, x);
    true
}

/// `x ← L⁻ᵀ D⁻¹ x` for the factors [`solve_in`] leaves in `l` and `inverse_pivot`.
#[inline(always)]
fn back_substitute(n: usize, l: &[f64], inverse_pivot: &[f64], x: &mut [f64]) {
    for i in (0..n).rev() {
        let mut s = x[i] * inverse_pivot[i];
        for k in i + 1..n {
            s -= l[k * n + i] * x[k];
        }
        x[i] = s;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// `A Aᵀ + c I` from the entries of A: positive definite for `c > 0`.
    fn spd<const N: usize>(entries: &[f64], c: f64) -> SMatrix<f64, N, N> {
        let a = SMatrix::<f64, N, N>::from_fn(|i, j| entries[i * N + j]);
        a * a.transpose() + SMatrix::identity() * c
    }

    /// The normwise backward error `‖M x − f‖ / (‖M‖ ‖x‖ + ‖f‖)` (∞-norms).
    fn backward_error<const N: usize>(
        m: &SMatrix<f64, N, N>,
        x: &SVector<f64, N>,
        f: &SVector<f64, N>,
    ) -> f64 {
        let norm = (0..N).map(|i| m.row(i).abs().sum()).fold(0.0, f64::max);
        (m * x - f).amax() / (norm * x.amax() + f.amax())
    }

    /// n² ε: LDLᵀ of a positive definite matrix, like Cholesky, is backward stable with a
    /// normwise backward error of a small multiple of n ε (Higham, *Accuracy and Stability of
    /// Numerical Algorithms*, 2nd ed., ch. 10); n² ε leaves that multiple room up to n.
    fn rounding(n: usize) -> f64 {
        (n * n) as f64 * f64::EPSILON
    }

    proptest! {
        #[test]
        fn solves_positive_definite_systems_as_cholesky_does(
            entries in prop::collection::vec(-2.0f64..2.0, 64),
            rhs in prop::collection::vec(-5.0f64..5.0, 8),
            c in 0.05f64..3.0,
        ) {
            let m = spd::<8>(&entries, c);
            let f = SVector::<f64, 8>::from_column_slice(&rhs);
            let x = ldlt_solve(&m, &f).expect("positive definite");
            let reference = m.cholesky().expect("positive definite").solve(&f);
            // Both backward stable: the backward error is rounding, and the two solutions
            // agree to the condition number times rounding (a forward error is at most the
            // condition number times the backward error).
            let error = backward_error(&m, &x, &f);
            prop_assert!(error < rounding(8), "backward error {error}");
            let cond = {
                let e = m.symmetric_eigenvalues();
                e.max() / e.min()
            };
            let gap = (x - reference).amax() / reference.amax();
            prop_assert!(gap < 2.0 * rounding(8) * cond, "gap {gap}, condition {cond}");
        }
    }

    #[test]
    fn reads_the_lower_triangle_only() {
        let mut m = spd::<4>(
            &[
                0.3, -1.0, 0.5, 2.0, 1.0, 0.2, -0.7, 0.1, 0.4, 0.9, -0.2, 0.6, 1.5, -0.3, 0.8, 0.05,
            ],
            0.5,
        );
        let f = SVector::<f64, 4>::new(1.0, -2.0, 0.5, 3.0);
        let x = ldlt_solve(&m, &f).unwrap();
        for i in 0..4 {
            for j in i + 1..4 {
                m[(i, j)] = f64::NAN;
            }
        }
        assert_eq!(ldlt_solve(&m, &f).unwrap(), x);
    }

    #[test]
    fn declines_what_is_not_positive_definite() {
        let f = SVector::<f64, 2>::new(1.0, 1.0);
        // Indefinite, semidefinite, negative, zero, a subnormal pivot, and not finite.
        for m in [
            [[1.0, 2.0], [2.0, 1.0]],
            [[1.0, 1.0], [1.0, 1.0]],
            [[-1.0, 0.0], [0.0, 1.0]],
            [[0.0, 0.0], [0.0, 0.0]],
            [[1.0, 0.0], [0.0, 1e-310]],
            [[1e-310, 0.0], [0.0, 1.0]],
            [[f64::NAN, 0.0], [0.0, 1.0]],
            [[1.0, 0.0], [f64::NAN, 1.0]],
            [[f64::INFINITY, 0.0], [0.0, 1.0]],
            [[1.0, 0.0], [0.0, f64::NEG_INFINITY]],
        ] {
            let m = SMatrix::<f64, 2, 2>::from_fn(|i, j| m[i][j]);
            assert_eq!(ldlt_solve(&m, &f), None, "{m}");
        }
    }

    /// Every entry of the lower triangle of a 3 × 3 positive definite matrix set in turn to
    /// NaN, +∞ and −∞ (in both triangles, as a symmetric M has it): each is declined, the
    /// last row's too.
    #[test]
    fn a_non_finite_entry_anywhere_below_the_diagonal_is_declined() {
        let base = spd::<3>(&[0.9, -0.4, 0.3, 0.2, 1.1, -0.5, 0.7, 0.1, 0.8], 0.5);
        let f = SVector::<f64, 3>::new(0.5, -1.0, 2.0);
        assert!(ldlt_solve(&base, &f).is_some());
        for i in 0..3 {
            for j in 0..=i {
                for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                    let mut m = base;
                    (m[(i, j)], m[(j, i)]) = (bad, bad);
                    assert_eq!(ldlt_solve(&m, &f), None, "{bad} at ({i}, {j})");
                }
            }
        }
    }

    #[test]
    fn the_dynamic_solve_is_the_static_one() {
        let m = spd::<5>(
            &[
                0.3, -1.0, 0.5, 2.0, 1.0, 0.2, -0.7, 0.1, 0.4, 0.9, -0.2, 0.6, 1.5, -0.3, 0.8,
                0.05, 0.7, -0.9, 0.3, 0.2, 1.2, -0.4, 0.6, 0.1, -0.8,
            ],
            0.3,
        );
        let f = SVector::<f64, 5>::new(1.0, -2.0, 0.5, 3.0, -0.25);
        let mut x = f.as_slice().to_vec();
        let dynamic = DMatrix::from_fn(5, 5, |i, j| m[(i, j)]);
        assert!(ldlt_solve_dynamic(&dynamic, &mut x));
        assert_eq!(x, ldlt_solve(&m, &f).unwrap().as_slice());
        let mut indefinite = dynamic.clone();
        indefinite[(4, 4)] = -1.0;
        assert!(!ldlt_solve_dynamic(&indefinite, &mut x));
    }

    /// The kept factors solve every further right-hand side as a fresh factorisation would, to
    /// the bit (the forward substitution runs in the same order), and their smallest pivot is
    /// Cholesky's smallest diagonal entry squared.
    #[test]
    fn kept_factors_solve_more_right_hand_sides() {
        let m = spd::<6>(
            &(0..36)
                .map(|k| ((k * 7 % 11) as f64 - 5.0) / 3.0)
                .collect::<Vec<_>>(),
            0.05,
        );
        let dynamic = DMatrix::from_fn(6, 6, |i, j| m[(i, j)]);
        let mut factors = Ldlt::with_size(6);
        let mut first = vec![1.0, 0.0, -2.0, 0.5, 3.0, 1.0];
        assert!(factors.factor_solve(&dynamic, &mut first));
        for k in 0..6 {
            let rhs: Vec<f64> = (0..6).map(|i| ((i + k) as f64).sin()).collect();
            let (mut kept, mut fresh) = (rhs.clone(), rhs);
            factors.solve(&mut kept);
            assert!(ldlt_solve_dynamic(&dynamic, &mut fresh));
            assert_eq!(kept, fresh);
        }
        let chol = nalgebra::Cholesky::new(dynamic).unwrap();
        let smallest = (0..6)
            .map(|i| chol.l_dirty()[(i, i)].powi(2))
            .fold(f64::INFINITY, f64::min);
        assert!((factors.smallest_pivot() - smallest).abs() <= 1e-12 * smallest);
        assert_eq!(Ldlt::with_size(0).smallest_pivot(), f64::INFINITY);
    }

    #[test]
    fn one_by_one_is_a_division() {
        let m = SMatrix::<f64, 1, 1>::new(4.0);
        let f = SVector::<f64, 1>::new(2.0);
        assert_eq!(ldlt_solve(&m, &f).unwrap()[0], 0.5);
    }
}
