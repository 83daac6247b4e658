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
//!
//! The expansion runs over blocks of frequencies at once, each frequency with sums of its own,
//! so that its loops run in SIMD lanes of frequencies in the order a single frequency would
//! sum them.

use nalgebra::{Complex, DMatrix, DVector};

use super::frf::{direct_at, real_term};
use super::modes::is_diagonal;
use crate::lanes::{LaneKernel, run_widest};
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

    /// `direct + Σ_r N_r/d_r` at each angular frequency of `w` (rad/s, every one above every
    /// mode) for the real modes' `poles` `(ω_r², c_r)` and `numerators` (see
    /// [`real_term`]), with the response's direct part `direct` multiplying 1, s and s²: the
    /// first expansion whose error, in the size units of the plain sum's test (a term's size
    /// standing for a few units of rounding of it), is within `limit` of the value; `None`
    /// where none up to [`most_moments`] is.
    pub(super) fn sums(
        &mut self,
        poles: &[(f64, f64)],
        numerators: &[[f64; 5]],
        direct: [f64; 3],
        w: &[f64],
        limit: f64,
    ) -> Vec<Option<Complex<f64>>> {
        let mut out = vec![None; w.len()];
        let mut rows = vec![0.0; 3 * poles.len() * BLOCK];
        for (w, out) in w.chunks(BLOCK).zip(out.chunks_mut(BLOCK)) {
            run_widest(Block {
                expansion: &mut *self,
                poles,
                numerators,
                direct,
                w,
                limit,
                rows: &mut rows,
                out,
            });
        }
        out
    }
}

/// Frequencies the expansion takes at once.
const BLOCK: usize = 64;

/// [`HighFrequency::sums`] at one block of at most [`BLOCK`] frequencies. Every frequency
/// keeps its own sums, so that the loops over a block run in SIMD lanes of frequencies; the
/// moments, shared by all, are grown between the orders.
struct Block<'a> {
    expansion: &'a mut HighFrequency,
    poles: &'a [(f64, f64)],
    numerators: &'a [[f64; 5]],
    direct: [f64; 3],
    w: &'a [f64],
    limit: f64,
    /// Scratch of three rows of [`BLOCK`] per mode.
    rows: &'a mut [f64],
    out: &'a mut [Option<Complex<f64>>],
}

impl LaneKernel for Block<'_> {
    type Output = ();

    #[inline(always)]
    fn run<I: crate::lanes::Isa>(self, _: I) {
        let Block {
            expansion,
            poles,
            numerators,
            direct,
            w,
            limit,
            rows,
            out,
        } = self;
        let f = w.len();
        let n = expansion.p.nrows();
        let block = || [0.0f64; BLOCK];
        // Per mode (rows of f): the terms N_r/d_r, multiplied by e_r at each order, and their
        // sizes |N_r/d_r| |e_r|^{k−1}, the remainder's terms' size before the last factor.
        let (t_re, rest) = rows.split_at_mut(poles.len() * BLOCK);
        let (t_im, before) = rest.split_at_mut(poles.len() * BLOCK);
        let row = |r: usize| r * BLOCK..r * BLOCK + f;
        // The largest |e_r|: every e_r is exact to rounding of it (ω_r² to rounding of
        // ω_top², ω c_r to rounding of the largest modal damping).
        let mut top = block();
        for (r, (&pole, &a)) in poles.iter().zip(numerators).enumerate() {
            let (t_re, t_im, before) = (&mut t_re[row(r)], &mut t_im[row(r)], &mut before[row(r)]);
            for i in 0..f {
                let (re, im, _) = real_term(pole, a, w[i], -w[i] * w[i]);
                (t_re[i], t_im[i], before[i]) = (re, im, re.abs() + im.abs());
                top[i] = top[i].max(pole.0.abs() + (w[i] * pole.1).abs());
            }
        }
        let (mut direct_re, mut direct_im) = (block(), block());
        for i in 0..f {
            let d = direct_at(direct, w[i]);
            (direct_re[i], direct_im[i]) = (d.re, d.im);
        }
        // ω^{−2k}, and the moments' sum and error bound so far.
        let mut scale = [1.0; BLOCK];
        let (mut moments_re, mut moments_im, mut moments_error) = (block(), block(), block());
        let (mut value_re, mut value_im, mut bound_at) = (block(), block(), block());
        let (mut sum_re, mut sum_im, mut size) = (block(), block(), block());
        // A frequency is open until its expansion is accepted or has failed.
        let mut open = [false; BLOCK];
        open[..f].fill(true);
        for k in 1..=most_moments(n) {
            if expansion.moments.len() < k {
                expansion.grow();
            }
            // −S_{k−1}(s)/ω^{2k}, its coefficients by Horner in s = iω, their bound in ω.
            let (coefficients, bound) = &expansion.moments[k - 1];
            value_re[..f].fill(0.0);
            value_im[..f].fill(0.0);
            bound_at[..f].fill(0.0);
            for (&a, &b) in coefficients.iter().zip(bound).rev() {
                for i in 0..f {
                    (value_re[i], value_im[i]) = (a - value_im[i] * w[i], value_re[i] * w[i]);
                    bound_at[i] = bound_at[i] * w[i] + b;
                }
            }
            for i in 0..f {
                scale[i] /= w[i] * w[i];
                moments_re[i] -= value_re[i] * scale[i];
                moments_im[i] -= value_im[i] * scale[i];
                // A product of k matrices and two weights rounds (k + 2)·(n + 3) times at
                // most.
                moments_error[i] +=
                    (((k + 2) * (n + 3)) as f64) * f64::EPSILON * bound_at[i] * scale[i];
                (sum_re[i], sum_im[i]) = (0.0, 0.0);
                size[i] = direct_re[i].abs() + direct_im[i].abs();
            }
            // The remainder Σ N_r e_r^k / d_r. Each e_r^k carries k errors of the size of the
            // largest e: a term's size is |N_r/d_r| |e_r|^{k−1} (|e_r| + k max|e|).
            for (r, &(w2r, cr)) in poles.iter().enumerate() {
                let (t_re, t_im, before) =
                    (&mut t_re[row(r)], &mut t_im[row(r)], &mut before[row(r)]);
                for i in 0..f {
                    // e_r from the pole itself: d_r + ω² would lose ω_r²'s digits to ω².
                    let (e_re, e_im) = (w2r, w[i] * cr);
                    (t_re[i], t_im[i]) = (
                        t_re[i] * e_re - t_im[i] * e_im,
                        t_re[i] * e_im + t_im[i] * e_re,
                    );
                    sum_re[i] += t_re[i];
                    sum_im[i] += t_im[i];
                    let e_size = e_re.abs() + e_im.abs();
                    size[i] += before[i] * (e_size + k as f64 * top[i]);
                    before[i] *= e_size;
                }
            }
            for i in 0..f {
                if !open[i] {
                    continue;
                }
                if scale[i] < f64::MIN_POSITIVE {
                    // ω^{−2k} underflows: the remainder and every error bound would vanish
                    // with it and a truncated sum pass the test.
                    open[i] = false;
                    continue;
                }
                let total = Complex::new(
                    direct_re[i] + moments_re[i] + sum_re[i] * scale[i],
                    direct_im[i] + moments_im[i] + sum_im[i] * scale[i],
                );
                // The moments' error in the size units of the terms (each exact to a few
                // units of rounding: a term's size stands for ≈ 4 ε of it).
                let error = size[i] * scale[i] + moments_error[i] / (4.0 * f64::EPSILON);
                if error <= limit * total.l1_norm() {
                    out[i] = Some(total);
                    open[i] = false;
                }
            }
            if !open.contains(&true) {
                break;
            }
        }
    }
}
