//! The modal sum of a frequency response above the highest mode, with its cancelling leading
//! terms replaced by exact moments.
//!
//! Far above the modes the terms `N_r(s)/d_r(ω)` of a real-mode response (`s = iω`,
//! `d_r = e_r − ω²`, `e_r = ω_r² + iω c_r`) each fall as 1/ω², while the response at a
//! coordinate the input reaches only through others falls faster: the terms cancel, and the
//! sum keeps the eigen-decomposition's rounding rather than the response. Expanding
//! `1/d = −Σ_{j<k} e^j/ω^{2(j+1)} + e^k/(ω^{2k} d)` splits the sum into moments and a
//! remainder:
//!
//! `Σ_r N_r/d_r = −Σ_{j<k} S_j(s)/ω^{2(j+1)} + ω^{−2k} Σ_r N_r e_r^k/d_r`,
//!
//! where `S_j(s) = Σ_r N_r e_r^j = w(s)ᵀ (M⁻¹(K + sC))^j M⁻¹ b(s)` (because
//! `Φ E^j Φᵀ = (M⁻¹(K + sC))^j M⁻¹` for mass-normalised modes that diagonalise C) are real
//! polynomials in s computed from the matrices themselves: the moments that vanish by the
//! model's structure come out exactly zero, and the remainder's terms are smaller by
//! `(ω_r/ω)^{2k}`. Each k is accepted only when its error bound (the moments' products in
//! absolute values, the remainder's terms' sizes) is within the response's cancellation limit;
//! otherwise the caller solves the frequency directly.
//!
//! M must be diagonal, so that `M⁻¹` is exact to one rounding per entry; the bound of the
//! moments then follows from the products alone.

use nalgebra::{Complex, DMatrix};

use super::modes::is_diagonal;
use crate::model::LinearSystem;

/// The moments' polynomials, grown on demand.
pub(super) struct HighFrequency {
    /// `M⁻¹K` and `M⁻¹C`.
    p: DMatrix<f64>,
    q: DMatrix<f64>,
    /// The response's weights in coordinates, multiplying 1, s and s².
    weights: [Vec<f64>; 3],
    /// The coefficients (s⁰ first, one vector of n each) of `v_j(s) = (M⁻¹(K + sC))^j M⁻¹ b(s)`
    /// for the last j computed, and the same products in absolute values.
    v: Vec<Vec<f64>>,
    v_bound: Vec<Vec<f64>>,
    /// Per moment j: the coefficients of `S_j(s)` and of its bound, s⁰ first.
    moments: Vec<(Vec<f64>, Vec<f64>)>,
    /// Number of coordinates.
    n: usize,
    /// Scratch of one size per mode.
    sizes: Vec<f64>,
}

/// Most moments tried: the response at the far end of a chain of n masses cancels to depth
/// about n.
fn most_moments(n: usize) -> usize {
    2 * n + 2
}

impl HighFrequency {
    /// `None` unless M is diagonal with positive entries.
    pub(super) fn new(
        lin: &LinearSystem,
        input: usize,
        weights: &[Vec<f64>; 3],
    ) -> Option<HighFrequency> {
        let n = lin.m.nrows();
        let m = &lin.m;
        let positive = (0..n).all(|i| m[(i, i)] > 0.0);
        if !is_diagonal(m.as_slice(), n) || !positive {
            return None;
        }
        let inverse: Vec<f64> = (0..n).map(|i| 1.0 / m[(i, i)]).collect();
        let p = DMatrix::from_fn(n, n, |i, j| inverse[i] * lin.k[(i, j)]);
        let q = DMatrix::from_fn(n, n, |i, j| inverse[i] * lin.c[(i, j)]);
        let v: Vec<Vec<f64>> = [&lin.b_u, &lin.b_ud, &lin.b_udd]
            .iter()
            .map(|b| (0..n).map(|i| inverse[i] * b[(i, input)]).collect())
            .collect();
        let v_bound = v
            .iter()
            .map(|c| c.iter().map(|x| x.abs()).collect())
            .collect();
        let mut expansion = HighFrequency {
            p,
            q,
            weights: weights.clone(),
            v,
            v_bound,
            moments: Vec::new(),
            n,
            sizes: Vec::new(),
        };
        expansion.push_moment();
        Some(expansion)
    }

    /// `S_j` of the current `v_j`, appended.
    fn push_moment(&mut self) {
        let degree = self.v.len() + 2;
        let (mut s, mut bound) = (vec![0.0; degree], vec![0.0; degree]);
        for (a, w) in self.weights.iter().enumerate() {
            for (p, (v, vb)) in self.v.iter().zip(&self.v_bound).enumerate() {
                let dot: f64 = w.iter().zip(v).map(|(w, v)| w * v).sum();
                let size: f64 = w.iter().zip(vb).map(|(w, v)| w.abs() * v).sum();
                s[a + p] += dot;
                bound[a + p] += size;
            }
        }
        self.moments.push((s, bound));
    }

    /// Advances `v_j` to `v_{j+1} = M⁻¹K v_j + s M⁻¹C v_j` and appends its moment.
    fn grow(&mut self) {
        let n = self.n;
        let times = |m: &DMatrix<f64>, x: &[f64], absolute: bool| -> Vec<f64> {
            (0..n)
                .map(|i| {
                    (0..n)
                        .map(|j| {
                            let a = m[(i, j)];
                            if absolute { a.abs() * x[j] } else { a * x[j] }
                        })
                        .sum()
                })
                .collect()
        };
        let grown = |v: &[Vec<f64>], absolute: bool| -> Vec<Vec<f64>> {
            let mut next = vec![vec![0.0; n]; v.len() + 1];
            for (p, c) in v.iter().enumerate() {
                for (x, y) in next[p].iter_mut().zip(times(&self.p, c, absolute)) {
                    *x += y;
                }
                for (x, y) in next[p + 1].iter_mut().zip(times(&self.q, c, absolute)) {
                    *x += y;
                }
            }
            next
        };
        self.v = grown(&self.v, false);
        self.v_bound = grown(&self.v_bound, true);
        self.push_moment();
    }

    /// `direct + Σ_r N_r/d_r` at `w` (rad/s, above every mode) from the `terms` `N_r/d_r`
    /// (overwritten) and the modes' `e_r = ω_r² + iω c_r`: the first expansion whose error, in the size units of
    /// the plain sum's test (a term's size standing for a few units of rounding of it), is
    /// within `limit` of the value; `None` when none up to [`most_moments`] is.
    pub(super) fn sum(
        &mut self,
        w: f64,
        terms: &mut [Complex<f64>],
        e: &[Complex<f64>],
        direct: Complex<f64>,
        limit: f64,
    ) -> Option<Complex<f64>> {
        let w2 = w * w;
        // The largest |e_r|: every e_r is exact to rounding of it (ω_r² to rounding of
        // ω_top², ω c_r to rounding of the largest modal damping).
        let top = e.iter().fold(0.0f64, |m, e| m.max(e.l1_norm()));
        let s = Complex::new(0.0, w);
        // Per mode |N_r/d_r| |e_r|^{k−1}, the remainder's terms' size before the last factor.
        self.sizes.clear();
        self.sizes.extend(terms.iter().map(|t| t.l1_norm()));
        // ω^{−2k}, and the moments' sum and error bound so far.
        let mut scale = 1.0;
        let mut moments = Complex::new(0.0, 0.0);
        let mut moments_error = 0.0;
        for k in 1..=most_moments(self.n) {
            if self.moments.len() < k {
                self.grow();
            }
            // −S_{k−1}(s)/ω^{2k}, its coefficients by Horner in s, their bound in ω.
            let (coefficients, bound) = &self.moments[k - 1];
            let value = coefficients
                .iter()
                .rev()
                .fold(Complex::new(0.0, 0.0), |acc, &a| acc * s + a);
            let bound_at = bound.iter().rev().fold(0.0, |acc, &a| acc * w + a);
            scale /= w2;
            if scale < f64::MIN_POSITIVE {
                // ω^{−2k} underflows: the remainder and every error bound would vanish with it
                // and a truncated sum pass the test.
                return None;
            }
            moments -= value * scale;
            // A product of k matrices and two weights rounds (k + 2)·(n + 3) times at most.
            moments_error += (((k + 2) * (self.n + 3)) as f64) * f64::EPSILON * bound_at * scale;
            // The remainder Σ N_r e_r^k / d_r. Each e_r^k carries k errors of the size of the
            // largest e: a term's size is |N_r/d_r| |e_r|^{k−1} (|e_r| + k max|e|).
            let mut sum = Complex::new(0.0, 0.0);
            let mut size = direct.l1_norm();
            for ((term, e), before) in terms.iter_mut().zip(e).zip(self.sizes.iter_mut()) {
                *term *= *e;
                sum += *term;
                let e_size = e.l1_norm();
                size += *before * (e_size + k as f64 * top);
                *before *= e_size;
            }
            let total = direct + moments + sum * scale;
            // The moments' error in the size units of the terms (each exact to a few units of
            // rounding: a term's size stands for ≈ 4 ε of it).
            let error = size * scale + moments_error / (4.0 * f64::EPSILON);
            if error <= limit * total.l1_norm() {
                return Some(total);
            }
        }
        None
    }
}
