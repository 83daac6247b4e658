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

use nalgebra::{Complex, DMatrix, DVector};

use super::modes::is_diagonal;
use crate::model::LinearSystem;

/// The moments' polynomials, grown on demand.
pub(super) struct HighFrequency {
    /// `M⁻¹K` and `M⁻¹C`, and the same in absolute values (for the bound).
    p: DMatrix<f64>,
    q: DMatrix<f64>,
    p_abs: DMatrix<f64>,
    q_abs: DMatrix<f64>,
    /// The response's weights in coordinates, multiplying 1, s and s².
    weights: [DVector<f64>; 3],
    /// The coefficients (s⁰ first) of `v_j(s) = (M⁻¹(K + sC))^j M⁻¹ b(s)` for the last j
    /// computed, and the same products in absolute values.
    v: Vec<DVector<f64>>,
    v_bound: Vec<DVector<f64>>,
    /// Per moment j: the coefficients of `S_j(s)` and of its bound, s⁰ first.
    moments: Vec<(Vec<f64>, Vec<f64>)>,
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
        let inverse = DVector::from_fn(n, |i, _| 1.0 / m[(i, i)]);
        let over_m = |x: &DMatrix<f64>| {
            DMatrix::from_fn(x.nrows(), x.ncols(), |i, j| inverse[i] * x[(i, j)])
        };
        let (p, q) = (over_m(&lin.k), over_m(&lin.c));
        let v: Vec<DVector<f64>> = [&lin.b_u, &lin.b_ud, &lin.b_udd]
            .iter()
            .map(|b| over_m(b).column(input).into_owned())
            .collect();
        let mut expansion = HighFrequency {
            p_abs: p.abs(),
            q_abs: q.abs(),
            p,
            q,
            weights: weights.each_ref().map(|w| DVector::from_column_slice(w)),
            v_bound: v.iter().map(|c| c.abs()).collect(),
            v,
            moments: Vec::new(),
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
                s[a + p] += w.dot(v);
                bound[a + p] += w.abs().dot(vb);
            }
        }
        self.moments.push((s, bound));
    }

    /// Advances `v_j` to `v_{j+1} = M⁻¹K v_j + s M⁻¹C v_j` and appends its moment.
    fn grow(&mut self) {
        let grown = |v: &[DVector<f64>], p: &DMatrix<f64>, q: &DMatrix<f64>| {
            let mut next = vec![DVector::zeros(p.nrows()); v.len() + 1];
            for (k, c) in v.iter().enumerate() {
                next[k] += p * c;
                next[k + 1] += q * c;
            }
            next
        };
        self.v = grown(&self.v, &self.p, &self.q);
        self.v_bound = grown(&self.v_bound, &self.p_abs, &self.q_abs);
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
        for k in 1..=most_moments(self.p.nrows()) {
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
            moments_error +=
                (((k + 2) * (self.p.nrows() + 3)) as f64) * f64::EPSILON * bound_at * scale;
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
