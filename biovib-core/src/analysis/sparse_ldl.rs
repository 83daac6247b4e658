//! The dynamic stiffness `Z(ω) = K − ω²M + iωC` solved by LDLᵀ without pivoting, in an
//! elimination order that keeps the sparsity of the model.
//!
//! Lumped models of the body are chains and trees of masses: eliminating leaves first creates
//! no fill, and a solve costs a few operations per coupling instead of the n³/3 of a dense
//! factorisation. Without pivoting the factorisation is only safe where `Z`'s real part is
//! definite; [`frequency_response`](super::frequency_response) uses it above the highest
//! undamped mode (ω² > λ_max of (K, M), where `K − ω²M` is negative definite), exactly the
//! band where the modal sum cancels and a direct solve is needed. A pivot that is not clearly
//! non-zero makes [`SparseLdl::solve`] decline, and the caller solves densely.

use nalgebra::Complex;
use nalgebra::DMatrix;

/// K, M and C, whose `K − ω²M + iωC` is solved.
#[derive(Clone, Copy)]
pub(crate) struct DynamicStiffness<'a> {
    /// Stiffness K.
    pub k: &'a DMatrix<f64>,
    /// Mass M.
    pub m: &'a DMatrix<f64>,
    /// Damping C.
    pub c: &'a DMatrix<f64>,
}

impl DynamicStiffness<'_> {
    /// Entry (i, j) at angular frequency `w` (rad/s).
    pub(crate) fn at(&self, i: usize, j: usize, w: f64) -> Complex<f64> {
        entry(self.k[(i, j)], self.m[(i, j)], self.c[(i, j)], w, w * w)
    }
}

/// `k − ω²m + iωc` at angular frequency `w` (rad/s), `w2 = ω²`: one entry of `Z(ω)`.
#[inline]
fn entry(k: f64, m: f64, c: f64, w: f64, w2: f64) -> Complex<f64> {
    Complex::new(k - w2 * m, w * c)
}

/// One structurally non-zero entry (i, j), i ≤ j, of K, M and C, with its values.
#[derive(Debug, Clone, Copy)]
struct Coupling {
    /// Row and column in coordinates.
    i: usize,
    j: usize,
    /// Its place in the factorisation's scratch (see [`SparseLdl::solve`]).
    place: usize,
    /// `K_ij`, `M_ij` and `C_ij`.
    k: f64,
    m: f64,
    c: f64,
}

impl Coupling {
    /// `Z_ij(ω)` at angular frequency `w` (rad/s), `w2 = ω²`.
    #[inline]
    fn at(&self, w: f64, w2: f64) -> Complex<f64> {
        entry(self.k, self.m, self.c, w, w2)
    }
}

/// The elimination order and the filled pattern of `Z` with its entries' values, computed
/// once for a sweep, and the scratch its solves reuse so that a sweep allocates once.
#[derive(Debug, Clone)]
pub(crate) struct SparseLdl {
    /// Coordinate eliminated at each step.
    order: Vec<usize>,
    /// For each step p, the later steps coupled to it (after fill), ascending.
    below: Vec<Vec<usize>>,
    /// The structurally non-zero entries of K, M and C.
    entries: Vec<Coupling>,
    /// Every place of the scratch the factorisation reads or writes (the filled pattern).
    filled: Vec<usize>,
    /// The factor's lower triangle in elimination steps (entry (r, q), r ≥ q, at r · n + q),
    /// the pivots' inverses and the permuted right-hand side.
    factor: Vec<Complex<f64>>,
    inverses: Vec<Complex<f64>>,
    y: Vec<Complex<f64>>,
    /// The residual and the rows' sizes of a backward error.
    residual: Vec<Complex<f64>>,
    row_size: Vec<f64>,
}

impl SparseLdl {
    /// The minimum-degree order of the coupling graph of K, M and C (ties by index, so the
    /// order is reproducible) and its fill.
    pub(crate) fn new(z: &DynamicStiffness) -> SparseLdl {
        let DynamicStiffness { k, m, c } = *z;
        let n = k.nrows();
        let coupled = |i: usize, j: usize| k[(i, j)] != 0.0 || m[(i, j)] != 0.0 || c[(i, j)] != 0.0;
        let pairs: Vec<(usize, usize)> = (0..n)
            .flat_map(|i| (i..n).map(move |j| (i, j)))
            .filter(|&(i, j)| coupled(i, j) || coupled(j, i) || i == j)
            .collect();
        let mut graph = vec![vec![false; n]; n];
        for &(i, j) in &pairs {
            if i != j {
                graph[i][j] = true;
                graph[j][i] = true;
            }
        }
        let mut eliminated = vec![false; n];
        let mut order = Vec::with_capacity(n);
        let mut neighbours_at_elimination = Vec::with_capacity(n);
        for _ in 0..n {
            let degree = |v: usize| (0..n).filter(|&u| !eliminated[u] && graph[v][u]).count();
            let Some(v) = (0..n)
                .filter(|&v| !eliminated[v])
                .min_by_key(|&v| (degree(v), v))
            else {
                break;
            };
            let neighbours: Vec<usize> =
                (0..n).filter(|&u| !eliminated[u] && graph[v][u]).collect();
            for &a in &neighbours {
                for &b in &neighbours {
                    if a != b {
                        graph[a][b] = true;
                    }
                }
            }
            eliminated[v] = true;
            order.push(v);
            neighbours_at_elimination.push(neighbours);
        }
        let mut step = vec![0; n];
        for (p, &v) in order.iter().enumerate() {
            step[v] = p;
        }
        let below: Vec<Vec<usize>> = neighbours_at_elimination
            .into_iter()
            .map(|neighbours| {
                let mut steps: Vec<usize> = neighbours.into_iter().map(|u| step[u]).collect();
                steps.sort_unstable();
                steps
            })
            .collect();
        let entries = pairs
            .iter()
            .map(|&(i, j)| {
                let (a, b) = (step[i].max(step[j]), step[i].min(step[j]));
                Coupling {
                    i,
                    j,
                    place: a * n + b,
                    k: k[(i, j)],
                    m: m[(i, j)],
                    c: c[(i, j)],
                }
            })
            .collect();
        let mut filled: Vec<usize> = (0..n).map(|p| p * n + p).collect();
        for (p, below) in below.iter().enumerate() {
            for (x, &q) in below.iter().enumerate() {
                filled.push(q * n + p);
                filled.extend(below[x..].iter().map(|&r| r * n + q));
            }
        }
        filled.sort_unstable();
        filled.dedup();
        let zero = Complex::new(0.0, 0.0);
        SparseLdl {
            order,
            below,
            entries,
            filled,
            factor: vec![zero; n * n],
            inverses: vec![zero; n],
            y: vec![zero; n],
            residual: vec![zero; n],
            row_size: vec![0.0; n],
        }
    }

    /// Solves `Z(ω) x = rhs` in place (`rhs` becomes x; coordinates as in K). Returns false,
    /// with `rhs` unspecified, when a pivot is not clearly non-zero (|d| ≤ 1e-14 of Z's
    /// largest entry, or not finite).
    pub(crate) fn solve(&mut self, w: f64, rhs: &mut [Complex<f64>]) -> bool {
        let n = self.order.len();
        let zero = Complex::new(0.0, 0.0);
        let (work, inverses, y) = (&mut self.factor, &mut self.inverses, &mut self.y);
        // Only the filled pattern is ever touched.
        for &at in &self.filled {
            work[at] = zero;
        }
        let w2 = w * w;
        let mut scale: f64 = 0.0;
        for entry in &self.entries {
            let v = entry.at(w, w2);
            scale = scale.max(v.l1_norm());
            work[entry.place] = v;
        }
        for p in 0..n {
            let d = work[p * n + p];
            if d.l1_norm().partial_cmp(&(1e-14 * scale)) != Some(std::cmp::Ordering::Greater) {
                return false;
            }
            let inverse = d.inv();
            let below = &self.below[p];
            for (x, &q) in below.iter().enumerate() {
                let l_q = work[q * n + p] * inverse;
                for &r in &below[x..] {
                    let v = work[r * n + p];
                    work[r * n + q] -= l_q * v;
                }
            }
            for &q in below {
                work[q * n + p] *= inverse;
            }
            // The pivot's inverse, so that the solve below multiplies instead of dividing.
            inverses[p] = inverse;
        }
        for (p, &v) in self.order.iter().enumerate() {
            y[p] = rhs[v];
        }
        for p in 0..n {
            let yp = y[p];
            for &q in &self.below[p] {
                y[q] -= work[q * n + p] * yp;
            }
        }
        for (v, inverse) in y.iter_mut().zip(inverses.iter()) {
            *v *= *inverse;
        }
        for p in (0..n).rev() {
            let mut s = y[p];
            for &q in &self.below[p] {
                s -= work[q * n + p] * y[q];
            }
            y[p] = s;
        }
        for (p, &v) in self.order.iter().enumerate() {
            rhs[v] = y[p];
        }
        true
    }

    /// The normwise backward error of a solution `x` of `Z(ω) x = b`:
    /// ‖Zx − b‖ / (‖Z‖‖x‖ + ‖b‖), in the ∞-norm with sizes by |re| + |im|. A solve by
    /// pivoted elimination reaches a few units of rounding.
    pub(crate) fn backward_error(&mut self, w: f64, x: &[Complex<f64>], b: &[Complex<f64>]) -> f64 {
        let (residual, row_size) = (&mut self.residual, &mut self.row_size);
        for ((r, size), b) in residual.iter_mut().zip(row_size.iter_mut()).zip(b) {
            (*r, *size) = (-b, 0.0);
        }
        let w2 = w * w;
        for entry in &self.entries {
            let (i, j) = (entry.i, entry.j);
            let v = entry.at(w, w2);
            let size = v.l1_norm();
            residual[i] += v * x[j];
            row_size[i] += size;
            if i != j {
                residual[j] += v * x[i];
                row_size[j] += size;
            }
        }
        let norm = |v: &[Complex<f64>]| v.iter().fold(0.0f64, |s, z| s.max(z.l1_norm()));
        let z_norm = row_size.iter().fold(0.0f64, |s, &r| s.max(r));
        let scale = z_norm * norm(x) + norm(b);
        if scale > 0.0 {
            norm(residual) / scale
        } else {
            0.0
        }
    }

    /// Operations of one factorisation (updates of the elimination), for tests and notes.
    #[cfg(test)]
    pub(crate) fn updates(&self) -> usize {
        self.below.iter().map(|b| b.len() * (b.len() + 1) / 2).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DVector;

    /// A star of five masses on a hub, the hub on a chain of two (the hand–arm model's
    /// pattern), with damping between two leaves.
    fn star() -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
        let n = 8;
        let mut k = DMatrix::zeros(n, n);
        let mut spring = |a: usize, b: usize, s: f64| {
            k[(a, a)] += s;
            k[(b, b)] += s;
            k[(a, b)] -= s;
            k[(b, a)] -= s;
        };
        for leaf in 0..5 {
            spring(leaf, 5, 1e3 * (leaf as f64 + 1.0));
        }
        spring(5, 6, 4e4);
        spring(6, 7, 2e5);
        k[(7, 7)] += 1e5;
        let m = DMatrix::from_diagonal(&DVector::from_fn(n, |i, _| 0.1 + 0.3 * i as f64));
        let mut c = DMatrix::zeros(n, n);
        c[(0, 0)] = 2.0;
        c[(1, 1)] = 2.0;
        c[(0, 1)] = -2.0;
        c[(1, 0)] = -2.0;
        (k, m, c)
    }

    fn stiffness<'a>(
        k: &'a DMatrix<f64>,
        m: &'a DMatrix<f64>,
        c: &'a DMatrix<f64>,
    ) -> DynamicStiffness<'a> {
        DynamicStiffness { k, m, c }
    }

    #[test]
    fn a_tree_factors_without_fill_and_solves_as_the_dense_system() {
        let (k, m, c) = star();
        let z = stiffness(&k, &m, &c);
        let mut ldl = SparseLdl::new(&z);
        // Leaves first: each step couples to one later step, the coupled leaves to two.
        assert!(ldl.updates() <= 12, "{}", ldl.updates());
        for w in [0.0, 3.0, 40.0, 700.0, 5000.0] {
            let dense = DMatrix::from_fn(8, 8, |i, j| z.at(i, j, w));
            let b = DVector::from_fn(8, |i, _| Complex::new(1.0 + i as f64, 0.5 - i as f64));
            let mut x = b.as_slice().to_vec();
            assert!(ldl.solve(w, &mut x));
            let x = DVector::from_column_slice(&x);
            let residual = (&dense * &x - &b).camax();
            let scale = dense.camax() * x.camax() + b.camax();
            assert!(
                residual <= 1e-14 * scale,
                "ω = {w}: residual {residual:e} of {scale:e}"
            );
        }
    }

    #[test]
    fn the_backward_error_of_a_solve_is_rounding_and_of_a_wrong_answer_is_not() {
        let (k, m, c) = star();
        let z = stiffness(&k, &m, &c);
        let mut ldl = SparseLdl::new(&z);
        let b: Vec<Complex<f64>> = (0..8).map(|i| Complex::new(1.0, i as f64)).collect();
        let mut x = b.clone();
        assert!(ldl.solve(50.0, &mut x));
        assert!(ldl.backward_error(50.0, &x, &b) <= 1e-15);
        x[3] *= 1.0 + 1e-9;
        assert!(ldl.backward_error(50.0, &x, &b) > 1e-13);
    }

    #[test]
    fn a_zero_pivot_declines() {
        let (k, m, _) = star();
        let c0 = DMatrix::zeros(8, 8);
        let undamped = stiffness(&k, &m, &c0);
        let mut ldl = SparseLdl::new(&undamped);
        // At ω² = k/m of the first eliminated row the first pivot vanishes.
        let v = ldl.order[0];
        let w = (k[(v, v)] / m[(v, v)]).sqrt();
        let mut x = vec![Complex::new(1.0, 0.0); 8];
        assert!(!ldl.solve(w, &mut x));
    }
}
