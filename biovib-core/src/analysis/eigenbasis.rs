//! The eigenbasis `A = V Λ V⁻¹` of a real state matrix (faer's eigen-solver), checked: the
//! exact stepping of linear models and the complex-mode frequency responses use it.

use nalgebra::{Complex, DMatrix};

type C64 = Complex<f64>;

/// The eigenbasis of a state matrix.
pub(crate) struct Modal {
    /// Eigenvalues λᵢ.
    pub lambda: Vec<C64>,
    /// Eigenvectors, one column each.
    pub v: DMatrix<C64>,
    /// V⁻¹.
    pub v_inv: DMatrix<C64>,
    /// The condition number of V, ‖V‖₁‖V⁻¹‖₁.
    pub condition: f64,
}

impl Modal {
    /// The eigenbasis of `a`, or `None` when the condition number of V (1-norm) exceeds
    /// `max_condition` or the decomposition does not reproduce `A V = V Λ`.
    pub(crate) fn new(a: &DMatrix<f64>, max_condition: f64) -> Option<Modal> {
        let n = a.nrows();
        let fa = faer::Mat::<f64>::from_fn(n, n, |i, j| a[(i, j)]);
        let eig = faer::linalg::solvers::Eigen::new_from_real(fa.as_ref()).ok()?;
        let (u, s) = (eig.U(), eig.S());
        let v = DMatrix::from_fn(n, n, |i, j| {
            let z = u[(i, j)];
            C64::new(z.re, z.im)
        });
        let lambda: Vec<C64> = (0..n)
            .map(|i| {
                let z = s.column_vector()[i];
                C64::new(z.re, z.im)
            })
            .collect();
        let v_inv = v.clone().try_inverse()?;
        let norm1 = |m: &DMatrix<C64>| {
            (0..m.ncols())
                .map(|j| m.column(j).iter().map(|z| z.norm()).sum::<f64>())
                .fold(0.0, f64::max)
        };
        let condition = norm1(&v) * norm1(&v_inv);
        if !condition.is_finite() || condition > max_condition {
            return None;
        }
        // Check the decomposition itself: A V = V Λ.
        let av = a.map(|x| C64::new(x, 0.0)) * &v;
        let scale = a.amax().max(f64::MIN_POSITIVE);
        for j in 0..n {
            for i in 0..n {
                if (av[(i, j)] - v[(i, j)] * lambda[j]).norm() > 1e-9 * scale {
                    return None;
                }
            }
        }
        Some(Modal {
            lambda,
            v,
            v_inv,
            condition,
        })
    }
}

/// Diagonal scaling `d` (powers of two, so exact) that balances `a`: `D⁻¹ A D` has rows and
/// columns of comparable norms (Parlett and Reinsch's algorithm, as LAPACK's `gebal`). A
/// mechanical state matrix `[[0, I], [−M⁻¹K, −M⁻¹C]]` has entries from 1 to ω²ₘₐₓ; balanced,
/// its entries are of the order of ωₘₐₓ, and the eigenvalues of its slow modes are computed
/// to far better relative accuracy (absolute errors scale with the matrix's norm).
pub(crate) fn balance(a: &DMatrix<f64>) -> (DMatrix<f64>, Vec<f64>) {
    let n = a.nrows();
    let mut b = a.clone();
    let mut d = vec![1.0; n];
    for _ in 0..100 {
        let mut converged = true;
        for i in 0..n {
            let (mut c, mut r) = (0.0f64, 0.0f64);
            for j in 0..n {
                if j != i {
                    c += b[(j, i)].abs();
                    r += b[(i, j)].abs();
                }
            }
            if c == 0.0 || r == 0.0 {
                continue;
            }
            let total = c + r;
            let mut f = 1.0;
            while c < r / 2.0 {
                c *= 2.0;
                r /= 2.0;
                f *= 2.0;
            }
            while c >= r * 2.0 {
                c /= 2.0;
                r *= 2.0;
                f /= 2.0;
            }
            if c + r < 0.95 * total {
                converged = false;
                d[i] *= f;
                for j in 0..n {
                    b[(i, j)] /= f;
                    b[(j, i)] *= f;
                }
            }
        }
        if converged {
            break;
        }
    }
    (b, d)
}
