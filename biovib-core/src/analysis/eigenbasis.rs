//! The eigenbasis `A = V Λ V⁻¹` of a real state matrix (faer's eigen-solver, each eigenpair
//! refined by Newton's method), checked: the exact stepping of linear models and the
//! complex-mode frequency responses use it.

use nalgebra::{Complex, DMatrix, DVector};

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

/// How much worse conditioned than the eigen-solver's a refined basis may be and still be
/// preferred. Exact stepping's rounding grows with the condition of V, so a factor of two
/// costs at most a bit, against the one to two digits the refinement gains; within a cluster
/// of nearly repeated eigenvalues, where every vector of the cluster's subspace has a small
/// residual, a Newton step can turn the vectors towards one another, and the condition is
/// what shows it (in the tests' two weakly coupled oscillators, 35 051 against the
/// eigen-solver's 15.2). No model of the catalogue comes near: each refined basis is as well
/// conditioned as the eigen-solver's, to four digits.
const CONDITION_GROWTH: f64 = 2.0;

impl Modal {
    /// The eigenbasis of `a`, or `None` when the condition number of V (1-norm) exceeds
    /// `max_condition` or the decomposition does not reproduce `A V = V Λ`. The eigenpairs are
    /// refined (see [`refine`]); the eigen-solver's basis is kept instead when the refined one
    /// fails these checks or is more than [`CONDITION_GROWTH`] times worse conditioned, and
    /// the eigen-solver's passes them.
    pub(crate) fn new(a: &DMatrix<f64>, max_condition: f64) -> Option<Modal> {
        let (lambda, v) = eigen(a)?;
        let v_inv = v.clone().try_inverse()?;
        let (refined_lambda, refined_v) = refine(a, &lambda, &v, &v_inv);
        let refined = refined_v
            .clone()
            .try_inverse()
            .and_then(|inv| Self::checked(a, refined_lambda, refined_v, inv, max_condition));
        match refined {
            Some(r) if r.condition <= CONDITION_GROWTH * condition(&v, &v_inv) => Some(r),
            refined => Self::checked(a, lambda, v, v_inv, max_condition).or(refined),
        }
    }

    /// The basis `(λ, V)` with its V⁻¹, if it passes the checks of [`Modal::new`].
    fn checked(
        a: &DMatrix<f64>,
        lambda: Vec<C64>,
        v: DMatrix<C64>,
        v_inv: DMatrix<C64>,
        max_condition: f64,
    ) -> Option<Modal> {
        let n = a.nrows();
        let condition = condition(&v, &v_inv);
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

/// The eigen-solver's eigenvalues and eigenvectors of `a` (faer's, unrefined).
fn eigen(a: &DMatrix<f64>) -> Option<(Vec<C64>, DMatrix<C64>)> {
    let n = a.nrows();
    let fa = faer::Mat::<f64>::from_fn(n, n, |i, j| a[(i, j)]);
    let eig = faer::linalg::solvers::Eigen::new_from_real(fa.as_ref()).ok()?;
    let (u, s) = (eig.U(), eig.S());
    let v = DMatrix::from_fn(n, n, |i, j| {
        let z = u[(i, j)];
        C64::new(z.re, z.im)
    });
    let lambda = (0..n)
        .map(|i| {
            let z = s.column_vector()[i];
            C64::new(z.re, z.im)
        })
        .collect();
    Some((lambda, v))
}

/// The condition number ‖V‖₁‖V⁻¹‖₁ of a basis.
fn condition(v: &DMatrix<C64>, v_inv: &DMatrix<C64>) -> f64 {
    let norm1 = |m: &DMatrix<C64>| {
        (0..m.ncols())
            .map(|j| m.column(j).iter().map(|z| z.norm()).sum::<f64>())
            .fold(0.0, f64::max)
    };
    norm1(v) * norm1(v_inv)
}

/// Each eigenpair `j` with its exactly conjugate partner, if any (`(j, Some(k))`, j < k, the
/// partner not listed again): the eigenvalue `λₖ = λ̄ⱼ` and the eigenvector `vₖ = v̄ⱼ` bit for
/// bit, as a real eigen-solver returns them. The refinement keeps such pairs conjugate and
/// exact stepping steps each as one coordinate.
pub(crate) fn conjugate_pairs(lambda: &[C64], v: &DMatrix<C64>) -> Vec<(usize, Option<usize>)> {
    let n = lambda.len();
    let mut taken = vec![false; n];
    let mut pairs = Vec::with_capacity(n);
    for j in 0..n {
        if taken[j] {
            continue;
        }
        taken[j] = true;
        let partner = (lambda[j].im != 0.0)
            .then(|| {
                (j + 1..n).find(|&k| {
                    !taken[k]
                        && lambda[k] == lambda[j].conj()
                        && v.column(k)
                            .iter()
                            .zip(v.column(j).iter())
                            .all(|(x, y)| *x == y.conj())
                })
            })
            .flatten();
        if let Some(k) = partner {
            taken[k] = true;
        }
        pairs.push((j, partner));
    }
    pairs
}

/// The eigenpairs `(λ, V)` of `a` (with `V⁻¹`), each refined by a Newton step on
/// `A v = λ v` (see [`newton_step`]), the residual `r = A v − λ v` summed in twice the working
/// precision (each product's rounding error kept by Dekker's product, each sum's by Knuth's
/// two-sum). A backward-stable eigen-solver leaves residuals of the order of ε‖A‖, which for
/// the slow modes of a stiff model are many ulps of λ‖v‖: on the ISO body (modes from 34 to
/// 16 340 1/s) the eigenvectors' residuals were up to 3.7e-15 of λ‖v‖ and exact stepping from
/// a displaced start 5.1e-12 of the amplitude off a 40-digit solution after 2 s; refined,
/// 2.5e-16 and 1.0e-14 (`tests/reference/exact_reference.py`). Every pair is refined: leaving
/// out those whose residual was already within 4 ulps of λ‖v‖ left the ISO body's fastest
/// mode as it was, and exact stepping 5.0e-12 off again. A pair of exactly conjugate
/// eigenpairs ([`conjugate_pairs`]) is refined once and kept conjugate, so that exact stepping
/// still folds it. A pair whose step does not lower its residual is kept as it was.
fn refine(
    a: &DMatrix<f64>,
    lambda: &[C64],
    v: &DMatrix<C64>,
    v_inv: &DMatrix<C64>,
) -> (Vec<C64>, DMatrix<C64>) {
    let (mut refined_lambda, mut refined_v) = (lambda.to_vec(), v.clone());
    for (j, partner) in conjugate_pairs(lambda, v) {
        if let Some((lj, vj)) = newton_step(a, lambda, v, v_inv, j) {
            refined_lambda[j] = lj;
            refined_v.set_column(j, &vj);
            if let Some(k) = partner {
                refined_lambda[k] = lj.conj();
                refined_v.set_column(k, &vj.map(|z| z.conj()));
            }
        }
    }
    (refined_lambda, refined_v)
}

/// One Newton step on the eigenpair j of the basis `(λ, V)`: the correction of `(A − λⱼI) δv −
/// δλ vⱼ = −r` solved in the basis itself, `V⁻¹ r = e`: `δλ = eⱼ` and `δv = Σₖ≠ⱼ vₖ eₖ / (λⱼ −
/// λₖ)`, two products with `V⁻¹` and V (an LU factorisation of `A − λⱼI` for each pair made the
/// refinement 1.2–1.4 times as slow, with the same eigenvalues). The basis's own errors enter
/// only the correction, itself of the order of ε‖A‖ for well-separated eigenvalues: the step
/// (nearly) squares the pair's error, leaving the residual's own rounding, and gives the ISO
/// body's eigenvalues as a 20-digit reference rounds them (see the test). Within a cluster of
/// nearly repeated eigenvalues the small gaps make the correction large, a turn of v within the
/// cluster's subspace: the Goel body's five overdamped modes at 0.015 1/s moved by up to 2.4e-4
/// of themselves, and refined so it was stepped exactly to 6.6e-14 of a 40-digit solution,
/// against 2.7e-12 with those steps refused (`Modal::new` keeps the eigen-solver's basis should
/// the refined one be much worse conditioned). `None` if the step does not reduce the residual
/// relative to ‖v‖, or is not finite (Dekker's product overflows beyond 2⁹⁹⁶).
fn newton_step(
    a: &DMatrix<f64>,
    lambda: &[C64],
    v: &DMatrix<C64>,
    v_inv: &DMatrix<C64>,
    j: usize,
) -> Option<(C64, DVector<C64>)> {
    let vj = v.column(j).into_owned();
    let r = residual(a, lambda[j], &vj);
    let e = v_inv * &r;
    let mut next = vj.clone();
    for (k, ek) in e.iter().enumerate() {
        let gap = lambda[j] - lambda[k];
        if k != j && gap != C64::new(0.0, 0.0) {
            next.axpy(*ek / gap, &v.column(k), C64::new(1.0, 0.0));
        }
    }
    let mut next_lambda = lambda[j] + e[j];
    if lambda[j].im == 0.0 && vj.iter().all(|z| z.im == 0.0) {
        // A real pair stays real: the conjugate modes' terms cancel in exact arithmetic.
        next_lambda.im = 0.0;
        next.iter_mut().for_each(|z| z.im = 0.0);
    }
    let better = residual(a, next_lambda, &next).norm() / next.norm() < r.norm() / vj.norm();
    better.then_some((next_lambda, next))
}

/// `x · y` and its rounding error exactly, `x y = p + e` (Dekker's product of Veltkamp's
/// halves: plain operations, where a fused multiply-add without the processor's instruction
/// is a library call), for |x|, |y| below 2⁹⁹⁶ and products above the underflow (≈ 2⁻⁹⁶⁹).
pub(crate) fn two_product(x: f64, y: f64) -> (f64, f64) {
    let split = |a: f64| {
        let c = 134_217_729.0 * a; // 2²⁷ + 1
        let hi = c - (c - a);
        (hi, a - hi)
    };
    let p = x * y;
    let ((xh, xl), (yh, yl)) = (split(x), split(y));
    (p, ((xh * yh - p) + xh * yl + xl * yh) + xl * yl)
}

/// `A v − λ v`, each entry summed in twice the working precision (Ogita, Rump and Oishi's
/// `Dot2`): the products' rounding errors by Dekker's product, the sums' by two-sum.
fn residual(a: &DMatrix<f64>, lambda: C64, v: &DVector<C64>) -> DVector<C64> {
    /// A sum and its accumulated rounding errors.
    #[derive(Clone, Copy, Default)]
    struct Dot2 {
        sum: f64,
        error: f64,
    }
    impl Dot2 {
        fn add(&mut self, x: f64, y: f64) {
            let (p, e) = two_product(x, y);
            let t = self.sum + p;
            let z = t - self.sum;
            self.error += ((self.sum - (t - z)) + (p - z)) + e;
            self.sum = t;
        }
    }
    let n = a.nrows();
    // By columns of A (its storage order), each entry's terms still in the order j = 0, 1, …;
    // A's zeros add nothing and are skipped.
    let mut parts = vec![[Dot2::default(); 2]; n];
    for (column, vj) in a.column_iter().zip(v.iter()) {
        for (part, x) in parts.iter_mut().zip(column.iter()) {
            if *x != 0.0 {
                part[0].add(*x, vj.re);
                part[1].add(*x, vj.im);
            }
        }
    }
    DVector::from_fn(n, |i, _| {
        let [mut re, mut im] = parts[i];
        let (vr, vi) = (v[i].re, v[i].im);
        re.add(-lambda.re, vr);
        re.add(lambda.im, vi);
        im.add(-lambda.re, vi);
        im.add(-lambda.im, vr);
        C64::new(re.sum + re.error, im.sum + im.error)
    })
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The state matrix of the ISO 4-DOF body (its published parameters, as `biovib
    /// linearize body-4dof-iso` prints it), whose slowest mode (|λ| = 34 1/s) sits beside one
    /// at 16 340 1/s, against its eigenvalues to 20 digits (mpmath's `eig` at 40 digits on the
    /// same entries). Unrefined, the eigenvalues were off by up to 1.9e-15 of themselves and
    /// the eigenvectors' residuals 4.7e-16 (the fastest mode) to 3.7e-15 of λ‖v‖; refined, the
    /// eigenvalues are the reference's, rounded, and the residuals ≤ 2.5e-16 of λ‖v‖
    /// (measured), so that the bound of 4e-16 fails if any pair is left unrefined.
    #[test]
    fn refined_eigenvalues_are_accurate_relative_to_themselves() {
        #[rustfmt::skip]
        let rows: [[f64; 8]; 8] = [
            [0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0],
            [0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0],
            [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0],
            [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0],
            [-267014720.87378636, 24429.611650485436, 0.0, 0.0,
             -160.93446601941744, 70.14563106796116, 0.0, 0.0],
            [25006.21118012422, -36007.45341614907, 11001.242236024844, 0.0,
             71.80124223602485, -440.0, 368.19875776397515, 0.0],
            [0.0, 1974.5819397993307, -2787.7369007803786, 813.1549609810478,
             0.0, 66.08695652173913, -86.19397993311037, 20.10702341137123],
            [0.0, 0.0, 2631.313131313131, -2631.313131313131,
             0.0, 0.0, 65.06493506493506, -65.06493506493506],
        ];
        let a = DMatrix::from_fn(8, 8, |i, j| rows[i][j]);
        #[allow(clippy::excessive_precision)]
        let want = [
            C64::new(-11.953729596658961373, 31.339838347070925602),
            C64::new(-53.969284642868098836, 0.0),
            C64::new(-48.532707123316285599, 52.763828562360415109),
            C64::new(-416.3119176702807618, 0.0),
            C64::new(-80.469652632181757186, 16340.232852766816685),
        ];
        let (balanced, _) = balance(&a);
        let modal = Modal::new(&balanced, 1e8).unwrap();
        let mut worst = 0.0f64;
        for w in want {
            let got = modal
                .lambda
                .iter()
                .map(|l| C64::new(l.re, l.im.abs()))
                .min_by(|x, y| (x - w).norm().total_cmp(&(y - w).norm()))
                .unwrap();
            worst = worst.max((got - w).norm() / w.norm());
        }
        assert!(
            worst <= 4.0 * f64::EPSILON,
            "off by {worst:.1e} of the eigenvalue"
        );
        // Each eigenvector's residual, summed in twice the precision, relative to its own
        // eigenvalue rather than to ‖A‖.
        let residual_worst = (0..8)
            .map(|j| {
                let v = modal.v.column(j).into_owned();
                residual(&balanced, modal.lambda[j], &v).norm()
                    / (modal.lambda[j].norm() * v.norm())
            })
            .fold(0.0, f64::max);
        assert!(
            residual_worst <= 4e-16,
            "residual {residual_worst:.1e} of λ‖v‖"
        );
        // The pairs stay exactly conjugate, so that exact stepping folds them.
        for j in 0..8 {
            assert!((0..8).any(|k| {
                modal.lambda[k] == modal.lambda[j].conj()
                    && (0..8).all(|i| modal.v[(i, k)] == modal.v[(i, j)].conj())
            }));
        }
    }

    /// Two equal oscillators (1 kg, 100 N/m, 0.1 N s/m each to the ground) coupled by a
    /// spring of `coupling` N/m: their eigenvalues are about `coupling / 20` 1/s apart.
    fn oscillators(coupling: f64) -> DMatrix<f64> {
        let (k, c, kc) = (100.0, 0.1, coupling);
        #[rustfmt::skip]
        let a = DMatrix::from_row_slice(4, 4, &[
            0.0, 0.0, 1.0, 0.0,
            0.0, 0.0, 0.0, 1.0,
            -(k + kc), kc, -c, 0.0,
            kc, -(k + kc), 0.0, -c,
        ]);
        a
    }

    /// The largest residual of a basis's eigenpairs, relative to |λ| ‖v‖.
    fn largest_residual(a: &DMatrix<f64>, modal: &Modal) -> f64 {
        (0..a.nrows())
            .map(|j| {
                let v = modal.v.column(j).into_owned();
                let lambda = modal.lambda[j];
                residual(a, lambda, &v).norm() / (lambda.norm() * v.norm())
            })
            .fold(0.0, f64::max)
    }

    /// The oscillators coupled by 10⁻⁶ N/m (eigenvalues 5·10⁻⁸ 1/s apart, so that a Newton
    /// step turns each eigenvector within their plane): the basis stays as well conditioned
    /// as the eigen-solver's (22) and each residual falls to rounding (≤ 1.7e-16 of λ‖v‖,
    /// measured; up to 3.0e-14 unrefined). By 10⁻¹¹ N/m (5·10⁻¹³ 1/s apart) the
    /// eigen-solver's vectors miss `A V = V Λ` by up to 1e-3 of ‖A‖, and the checks refuse
    /// them; refined, their residuals are ≤ 2.3e-15 of λ‖v‖ and the condition 22.4
    /// (measured). Uncoupled, the eigenvalues are exactly repeated and the steps within the
    /// pair are left out (a zero gap).
    #[test]
    fn nearly_repeated_eigenvalues_keep_their_basis() {
        for (kc, bound) in [(1e-6, 4e-16), (1e-11, 1e-14), (0.0, 4e-16)] {
            let a = oscillators(kc);
            let modal = Modal::new(&a, 1e8).unwrap();
            assert!(
                modal.condition < 30.0,
                "{kc}: condition {}",
                modal.condition
            );
            let r = largest_residual(&a, &modal);
            assert!(r <= bound, "{kc}: residual {r:.1e}");
        }
    }

    /// Over 200 couplings from 10⁻⁶ to 10⁻¹⁶ N/m, a twentieth of a decade apart, every basis
    /// is accepted, its residuals within 2e-14 of λ‖v‖ (≤ 1.3e-14 measured), and never more
    /// than `CONDITION_GROWTH` times worse conditioned than the eigen-solver's where that one
    /// passes the checks. The eigen-solver's basis fails them at 87 of the couplings, and is
    /// kept over a refined one more than twice as badly conditioned at 3 (35 051 against 15.2
    /// at worst), measured: which couplings depends on the eigen-solver's roundings, so the
    /// test asks that the choice be made right and that the eigen-solver's basis be kept at
    /// least once, the branch it is there to reach.
    #[test]
    fn weak_couplings_keep_the_better_basis() {
        let mut kept = 0;
        for e in 0..200 {
            let a = oscillators(10f64.powf(-6.0 - f64::from(e) / 20.0));
            let (lambda, v) = eigen(&a).unwrap();
            let v_inv = v.clone().try_inverse().unwrap();
            let (refined_lambda, refined_v) = refine(&a, &lambda, &v, &v_inv);
            let refined_inv = refined_v.clone().try_inverse().unwrap();
            let refined = Modal::checked(&a, refined_lambda, refined_v, refined_inv, 1e8);
            let solver = Modal::checked(&a, lambda, v, v_inv, 1e8);
            let modal = Modal::new(&a, 1e8).unwrap();
            let r = largest_residual(&a, &modal);
            assert!(r <= 2e-14, "coupling {e}: residual {r:.1e}");
            let chosen = match (refined, solver) {
                (Some(r), Some(s)) if r.condition > CONDITION_GROWTH * s.condition => {
                    kept += 1;
                    s
                }
                (Some(r), _) => r,
                (None, s) => s.unwrap(),
            };
            assert!(
                modal.v == chosen.v && modal.lambda == chosen.lambda,
                "coupling {e}"
            );
        }
        assert!(
            kept > 0,
            "no coupling reached the choice of the eigen-solver's basis"
        );
    }
}
