//! Eigenvalues and eigenvectors of a small real symmetric matrix, in place.
//!
//! The classical pair: Householder reduction to tridiagonal form with the transformations
//! accumulated, then the QL algorithm with implicit Wilkinson-type shifts on the tridiagonal
//! matrix, its rotations applied to the accumulated transformation (EISPACK's `tred2` and
//! `tql2`; Wilkinson & Reinsch, *Handbook for Automatic Computation II: Linear Algebra*,
//! 1971, contributions II/2 and II/3; Press et al., *Numerical Recipes*, 2nd ed., §11.2–11.3).
//! Both are backward stable: the eigenvalues are exact for a matrix within a few ulps of the
//! input (relative to its norm), and the eigenvectors are orthonormal to rounding.
//!
//! Why not the linear-algebra crates' solvers: at the sizes of the body's models (2–16
//! coordinates) nalgebra's `SymmetricEigen` takes 2.9 µs for an 8×8 matrix and faer's 5.8 µs,
//! most of it in generic views and per-rotation bookkeeping; these loops on one column-major
//! slice take a fraction of that (the `modes` benchmark). Where QL does not converge in
//! [`MAX_SWEEPS`] shifts per eigenvalue (not seen in practice for finite input) the caller
//! falls back to nalgebra's solver.

/// Shifted QL sweeps allowed per eigenvalue before giving up (EISPACK allows 30).
const MAX_SWEEPS: usize = 30;

/// Decomposes the symmetric `n × n` matrix stored column-major in `a` (only its lower triangle
/// is read). On success the eigenvalues, in no particular order, are in `values`, and when
/// `vectors` is set column `j` of `a` is the unit eigenvector of `values[j]`; otherwise `a`
/// is overwritten with scratch. `off` is scratch of length `n`. Returns `false` (and leaves
/// `a` and `values` unspecified) when the QL iteration does not converge.
///
/// The entries must be finite.
pub(crate) fn symmetric_eigen(
    a: &mut [f64],
    values: &mut [f64],
    off: &mut [f64],
    vectors: bool,
) -> bool {
    let n = values.len();
    debug_assert!(a.len() == n * n && off.len() == n);
    if n == 0 {
        return true;
    }
    // Scale by a power of two (exact) so that the squares in the rotations can neither
    // overflow nor underflow: a hypotenuse by plain `sqrt` then costs a fraction of `hypot`.
    let largest = (0..n)
        .flat_map(|j| (j..n).map(move |i| i + j * n))
        .fold(0.0f64, |m, ij| m.max(a[ij].abs()));
    if largest == 0.0 {
        values.fill(0.0);
        if vectors {
            identity(a, n);
        }
        return true;
    }
    let exponent = (largest.log2().ceil() as i32).clamp(-1000, 1000);
    let scale = 2f64.powi(-exponent);
    for j in 0..n {
        for i in j..n {
            a[i + j * n] *= scale;
        }
    }
    tridiagonalise(a, n, values, off, vectors);
    if !ql_implicit(values, off, if vectors { a } else { &mut [] }, n) {
        return false;
    }
    let unscale = 1.0 / scale;
    for v in values.iter_mut() {
        *v *= unscale;
    }
    true
}

fn identity(a: &mut [f64], n: usize) {
    a.fill(0.0);
    for i in 0..n {
        a[i + i * n] = 1.0;
    }
}

/// Householder reduction of the symmetric matrix in `a` (lower triangle, column-major:
/// entry (i, j) at `a[i + j n]`) to tridiagonal form: the diagonal into `d`, the subdiagonal
/// into `e[1..]` (`e[i]` couples rows i − 1 and i; `e[0] = 0`). With `vectors`, `a` is left
/// holding the orthogonal Q of `Qᵀ A Q = T`.
fn tridiagonalise(a: &mut [f64], n: usize, d: &mut [f64], e: &mut [f64], vectors: bool) {
    let at = |i: usize, j: usize| i + j * n;
    for i in (1..n).rev() {
        let l = i - 1;
        let mut h = 0.0;
        if l > 0 {
            let scale: f64 = (0..i).map(|k| a[at(i, k)].abs()).sum();
            if scale == 0.0 {
                // Row i is already reduced.
                e[i] = a[at(i, l)];
            } else {
                for k in 0..i {
                    a[at(i, k)] /= scale;
                    h += a[at(i, k)] * a[at(i, k)];
                }
                let f = a[at(i, l)];
                let g = if f >= 0.0 { -h.sqrt() } else { h.sqrt() };
                e[i] = scale * g;
                h -= f * g;
                a[at(i, l)] = f - g;
                // p = A u / h into e[..i], and f = uᵀ p.
                let mut f = 0.0;
                for j in 0..i {
                    // u / h kept in the upper triangle for the accumulation of Q.
                    a[at(j, i)] = a[at(i, j)] / h;
                    let mut g = 0.0;
                    for k in 0..=j {
                        g += a[at(j, k)] * a[at(i, k)];
                    }
                    for k in j + 1..i {
                        g += a[at(k, j)] * a[at(i, k)];
                    }
                    e[j] = g / h;
                    f += e[j] * a[at(i, j)];
                }
                // A ← A − u qᵀ − q uᵀ with q = p − (uᵀp / 2h) u.
                let hh = f / (h + h);
                for j in 0..i {
                    let f = a[at(i, j)];
                    let g = e[j] - hh * f;
                    e[j] = g;
                    for k in 0..=j {
                        a[at(j, k)] -= f * e[k] + g * a[at(i, k)];
                    }
                }
            }
        } else {
            e[i] = a[at(i, l)];
        }
        d[i] = h;
    }
    d[0] = 0.0;
    e[0] = 0.0;
    for i in 0..n {
        if vectors {
            // Accumulate the reflections (the ones with h ≠ 0) into Q.
            if d[i] != 0.0 {
                for j in 0..i {
                    let g: f64 = (0..i).map(|k| a[at(i, k)] * a[at(k, j)]).sum();
                    for k in 0..i {
                        a[at(k, j)] -= g * a[at(k, i)];
                    }
                }
            }
            d[i] = a[at(i, i)];
            a[at(i, i)] = 1.0;
            for j in 0..i {
                a[at(j, i)] = 0.0;
                a[at(i, j)] = 0.0;
            }
        } else {
            d[i] = a[at(i, i)];
        }
    }
}

/// QL with implicit shifts on the tridiagonal matrix (`d`, `e[1..]`): the eigenvalues into
/// `d`; when `z` is not empty its columns (column-major, n × n) are rotated along, so that a
/// Q from [`tridiagonalise`] becomes the eigenvectors. `false` when an eigenvalue needs more
/// than [`MAX_SWEEPS`] sweeps.
fn ql_implicit(d: &mut [f64], e: &mut [f64], z: &mut [f64], n: usize) -> bool {
    for i in 1..n {
        e[i - 1] = e[i];
    }
    e[n - 1] = 0.0;
    for l in 0..n {
        let mut sweeps = 0;
        loop {
            // The first negligible subdiagonal entry at or after l splits the matrix.
            let mut m = l;
            while m + 1 < n {
                let dd = d[m].abs() + d[m + 1].abs();
                if e[m].abs() <= f64::EPSILON * dd {
                    break;
                }
                m += 1;
            }
            if m == l {
                break;
            }
            sweeps += 1;
            if sweeps > MAX_SWEEPS {
                return false;
            }
            // Shift: the eigenvalue of the leading 2 × 2 block nearer d[l].
            let mut g = (d[l + 1] - d[l]) / (2.0 * e[l]);
            let mut r = (g * g + 1.0).sqrt();
            g = d[m] - d[l] + e[l] / (g + r.copysign(g));
            let (mut s, mut c, mut p) = (1.0f64, 1.0f64, 0.0f64);
            let mut underflow = false;
            for i in (l..m).rev() {
                let f = s * e[i];
                let b = c * e[i];
                let q = f * f + g * g;
                // 1/r as √q · (1/q): the root and the division run side by side instead of
                // one after the other on this recurrence's critical path (≈ 1 ulp more).
                r = q.sqrt();
                let inverse = r * (1.0 / q);
                e[i + 1] = r;
                if r == 0.0 {
                    // Recover from underflow: deflate and sweep again.
                    d[i + 1] -= p;
                    e[m] = 0.0;
                    underflow = true;
                    break;
                }
                s = f * inverse;
                c = g * inverse;
                g = d[i + 1] - p;
                r = (d[i] - g) * s + 2.0 * c * b;
                p = s * r;
                d[i + 1] = g + p;
                g = c * r - b;
                if !z.is_empty() {
                    let (left, right) = z.split_at_mut((i + 1) * n);
                    let zi = &mut left[i * n..];
                    let zi1 = &mut right[..n];
                    for (x, y) in zi.iter_mut().zip(zi1.iter_mut()) {
                        let f = *y;
                        *y = s * *x + c * f;
                        *x = c * *x - s * f;
                    }
                }
            }
            if underflow {
                continue;
            }
            d[l] -= p;
            e[l] = g;
            e[m] = 0.0;
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{DMatrix, SymmetricEigen};

    /// A deterministic pseudo-random symmetric matrix (SplitMix64 entries in [−1, 1)).
    fn random_symmetric(n: usize, seed: u64) -> DMatrix<f64> {
        let mut state = seed;
        let mut next = move || {
            state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = state;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^= z >> 31;
            (z >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        };
        let mut a = DMatrix::zeros(n, n);
        for j in 0..n {
            for i in j..n {
                let v = next();
                a[(i, j)] = v;
                a[(j, i)] = v;
            }
        }
        a
    }

    /// Decomposes `a` and checks the residual ‖A V − V Λ‖, the orthonormality ‖VᵀV − I‖ and the
    /// eigenvalues against nalgebra's, all relative to ‖A‖.
    fn check(a: &DMatrix<f64>) {
        let n = a.nrows();
        let mut work = a.clone();
        // Only the lower triangle may be read: spoil the upper one.
        for j in 1..n {
            for i in 0..j {
                work[(i, j)] = f64::NAN;
            }
        }
        let mut values = vec![0.0; n];
        let mut off = vec![0.0; n];
        assert!(symmetric_eigen(
            work.as_mut_slice(),
            &mut values,
            &mut off,
            true
        ));
        let norm = a.amax().max(f64::MIN_POSITIVE);
        let v = work;
        let lambda = DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(&values));
        let residual = (a * &v - &v * lambda).amax() / norm;
        let orthogonality = (v.transpose() * &v - DMatrix::identity(n, n)).amax();
        let tol = 1e-14 * n as f64;
        assert!(residual <= tol, "residual {residual:e} at n = {n}");
        assert!(orthogonality <= tol, "orthogonality {orthogonality:e}");
        let sorted = |mut v: Vec<f64>| {
            v.sort_by(f64::total_cmp);
            v
        };
        let same = |x: &[f64], y: &[f64], what: &str| {
            for (x, y) in x.iter().zip(y) {
                assert!((x - y).abs() <= tol * norm, "{x} vs {y} ({what})");
            }
        };
        let ours = sorted(values);
        let theirs = sorted(
            SymmetricEigen::new(a.clone())
                .eigenvalues
                .iter()
                .copied()
                .collect(),
        );
        same(&ours, &theirs, "nalgebra's");
        // The eigenvalues alone are the same numbers.
        let mut alone = a.clone();
        let mut only = vec![0.0; n];
        assert!(symmetric_eigen(
            alone.as_mut_slice(),
            &mut only,
            &mut off,
            false
        ));
        same(&sorted(only), &ours, "without vectors");
    }

    #[test]
    fn random_matrices_of_every_small_size() {
        for n in 1..=17 {
            for seed in 0..20 {
                check(&random_symmetric(n, seed * 31 + n as u64));
            }
        }
    }

    #[test]
    fn repeated_zero_and_diagonal_eigenvalues() {
        check(&DMatrix::identity(6, 6));
        check(&DMatrix::zeros(5, 5));
        check(&DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![
            3.0, -1.0, 3.0, 0.0, 2.0, 3.0,
        ])));
        // A tridiagonal matrix with a zero subdiagonal entry in the middle (already split).
        let mut t = DMatrix::zeros(6, 6);
        for i in 0..6 {
            t[(i, i)] = 2.0;
            if i + 1 < 6 && i != 2 {
                t[(i + 1, i)] = -1.0;
                t[(i, i + 1)] = -1.0;
            }
        }
        check(&t);
        // Rank one: five zero eigenvalues and one of 6.
        check(&DMatrix::from_element(6, 6, 1.0));
    }

    #[test]
    fn extreme_scales_neither_overflow_nor_underflow() {
        for scale in [1e-300, 1e-150, 1e150, 1e300] {
            check(&(random_symmetric(8, 7) * scale));
        }
        // Entries spanning many orders of magnitude (stiff springs beside soft ones).
        let mut graded = random_symmetric(8, 3);
        for j in 0..8 {
            for i in 0..8 {
                graded[(i, j)] *= 10f64.powi(i as i32 + j as i32);
            }
        }
        check(&graded);
    }
}
