//! Frequency responses of a linearised model to one harmonic input.
//!
//! For `u = U e^{iωt}` the steady state `q = X e^{iωt}` solves
//! `(K − ω² M + iω C) X = (B_u + iω B_u̇ − ω² B_ü) U`, one complex solve per frequency. The
//! force driving the input follows from the linearised input forces,
//! `F = (F_q + iω F_q̇ − ω² F_q̈) X + (F_u + iω F_u̇ − ω² F_ü) U`. From these: the transmissibility
//! `X_j / U` of a coordinate (for absolute coordinates also the ratio of the accelerations,
//! `−ω² X_j / (−ω² U)`), the apparent mass `F / ü = F / (−ω² U)` and the driving-point mechanical
//! impedance `F / u̇ = F / (iω U)`.
//!
//! With constraints the multipliers' amplitudes Λ join the unknowns: `Φ_q X + Φ_u U = 0` and
//! `−Φ_qᵀ Λ` on the left of the equations of motion; the input feels `−Φ_uᵀ Λ` more. With
//! massless coordinates M is singular and the same solve applies as it stands.

use std::f64::consts::TAU;

use nalgebra::{Complex, DMatrix, DVector};

use super::high_frequency::HighFrequency;
use super::sparse_ldl::{DynamicStiffness, SparseLdl};

use crate::lanes::{LaneKernel, run_widest};
use crate::model::LinearSystem;
use crate::symbolic::format_number;

/// What to compute.
#[derive(Clone, PartialEq, Debug)]
pub enum Response {
    /// `X_j / U` of coordinate `j` (dimensionless for like units).
    Transmissibility(usize),
    /// `Y / U` of a linear combination `Y = c·X + d U` (an output linearised about the state:
    /// `c` its row of ∂y/∂q, `d` its ∂y/∂u for the driven input; see [`output_response`](super::output_response)).
    Combination {
        /// Coefficients of the coordinates.
        coefficients: Vec<f64>,
        /// Coefficient of the input.
        direct: f64,
    },
    /// `F / ü` at the driven input, kg (or kg·m² for a rotation).
    ApparentMass,
    /// `F / u̇` at the driven input, N·s/m.
    Impedance,
}

/// Why a frequency response cannot be computed.
#[derive(Clone, PartialEq, Debug, thiserror::Error)]
pub enum FrfError {
    /// The dynamic stiffness is singular at a frequency (an undamped resonance hit exactly).
    #[error("the dynamic stiffness is singular at {freq_hz:?} Hz (an undamped resonance)")]
    Singular {
        /// The frequency, Hz.
        freq_hz: f64,
    },
    /// No such input.
    #[error("input {input} is out of range (the model has {count})")]
    NoSuchInput {
        /// The index asked for.
        input: usize,
        /// Inputs of the model.
        count: usize,
    },
    /// No such coordinate.
    #[error("coordinate {coordinate} is out of range (the model has {count})")]
    NoSuchCoordinate {
        /// The index asked for.
        coordinate: usize,
        /// Coordinates of the model.
        count: usize,
    },
    /// A bad frequency sweep.
    #[error("the sweep {reason} (from {} Hz to {} Hz, {points} points)", format_number(*.from), format_number(*.to))]
    InvalidSweep {
        /// Lowest frequency, Hz.
        from: f64,
        /// Highest frequency, Hz.
        to: f64,
        /// Number of points.
        points: usize,
        /// What is wrong.
        reason: &'static str,
    },
    /// A driving-point quantity at zero frequency.
    #[error(
        "apparent mass and impedance are undefined at {freq_hz} Hz (they divide by the frequency)"
    )]
    ZeroFrequency {
        /// The frequency, Hz.
        freq_hz: f64,
    },
}

/// A frequency response: complex values at frequencies.
#[derive(Clone, PartialEq, Debug)]
pub struct FrequencyResponse {
    /// Frequencies, Hz.
    pub freq_hz: Vec<f64>,
    /// Complex response at each frequency.
    pub values: Vec<Complex<f64>>,
}

impl FrequencyResponse {
    /// |H| at each frequency.
    pub fn magnitude(&self) -> Vec<f64> {
        self.values.iter().map(|z| z.norm()).collect()
    }

    /// arg H at each frequency, degrees in (−180, 180].
    pub fn phase_deg(&self) -> Vec<f64> {
        self.values.iter().map(|z| z.arg().to_degrees()).collect()
    }
}

/// Highest frequency a sweep may reach, Hz: (2πf)² stays far inside the floating-point range.
pub const MAX_FREQUENCY_HZ: f64 = 1e150;

/// Most frequencies a sweep may have.
pub const MAX_POINTS: usize = 10_000_000;

/// `points` frequencies from `from` to `to` Hz, evenly spaced or (with `log`) geometrically.
pub fn sweep(from: f64, to: f64, points: usize, log: bool) -> Result<Vec<f64>, FrfError> {
    let bad = |reason| FrfError::InvalidSweep {
        from,
        to,
        points,
        reason,
    };
    if !(from.is_finite() && to.is_finite()) || from < 0.0 || to <= from {
        return Err(bad("needs finite frequencies with 0 ≤ from < to"));
    }
    if to > MAX_FREQUENCY_HZ {
        return Err(bad(
            "needs frequencies below 1e150 Hz (ω² must be a finite number)",
        ));
    }
    if points < 2 {
        return Err(bad("needs at least 2 points"));
    }
    if points > MAX_POINTS {
        return Err(bad("may have at most 10⁷ points"));
    }
    if log && from <= 0.0 {
        return Err(bad("is logarithmic and needs from > 0"));
    }
    let last = (points - 1) as f64;
    Ok((0..points)
        .map(|i| {
            let s = i as f64 / last;
            if log {
                from * (to / from).powf(s)
            } else {
                from + (to - from) * s
            }
        })
        .collect())
}

/// Solves `A x = b` in place by Gaussian elimination with partial pivoting; `b` becomes `x`.
/// Works on preallocated storage so that a sweep allocates nothing per frequency.
fn solve_in_place(a: &mut DMatrix<Complex<f64>>, b: &mut DVector<Complex<f64>>) -> bool {
    let n = a.nrows();
    // Sizes by |re| + |im| (LAPACK's cabs1): within √2 of the modulus, without a hypot.
    let scale = a.iter().fold(0.0f64, |s, z| s.max(z.l1_norm()));
    for col in 0..n {
        let (mut pivot, mut best) = (col, a[(col, col)].l1_norm());
        for r in col + 1..n {
            let v = a[(r, col)].l1_norm();
            if v > best {
                (pivot, best) = (r, v);
            }
        }
        // Also catches NaN pivots.
        if best.partial_cmp(&(1e-14 * scale)) != Some(std::cmp::Ordering::Greater) {
            return false;
        }
        if pivot != col {
            a.swap_rows(col, pivot);
            b.swap_rows(col, pivot);
        }
        let inverse = a[(col, col)].inv();
        for r in col + 1..n {
            let factor = a[(r, col)] * inverse;
            if factor == Complex::new(0.0, 0.0) {
                continue;
            }
            for c in col..n {
                let v = a[(col, c)];
                a[(r, c)] -= factor * v;
            }
            let v = b[col];
            b[r] -= factor * v;
        }
    }
    for col in (0..n).rev() {
        let mut s = b[col];
        for c in col + 1..n {
            s -= a[(col, c)] * b[c];
        }
        b[col] = s / a[(col, col)];
    }
    true
}

/// The response to input `input` at the frequencies `freq_hz`.
///
/// Without constraints and with a positive definite M the response is a sum over modes,
/// `X = Σ_r s_r β_r(ω) / d_r(ω)`, after one eigenproblem and O(N) per frequency:
///
/// - C zero or proportional (the undamped modes diagonalise it): the real modes of
///   `(M, K)`, `s_r = φ_r`, `β_r = φ_rᵀ b(ω)`, `d_r = ω_r² − ω² + iω c_r`;
/// - any other damping: the complex modes of the first-order system
///   `A = [[0, I], [−M⁻¹K, −M⁻¹C]] = V Λ V⁻¹` (balanced first), `s_r` the q-rows of `v_r`,
///   `β_r = (V⁻¹ [0; M⁻¹ b(ω)])_r`, `d_r = iω − λ_r`.
///
/// Where the modal terms cancel (far above the modes, at a coordinate the input reaches
/// through others), real modes with a diagonal M first replace the cancelling leading terms by
/// exact moments `w(s)ᵀ (M⁻¹(K + sC))^j M⁻¹ b(s)` of the matrices, as long as the error bound
/// of that expansion stays within the cancellation limit. Otherwise a frequency is solved
/// directly instead: for real modes by LDLᵀ in the
/// model's sparsity without pivoting (a chain or tree of masses factors without fill; above
/// the highest mode the real part of the dynamic stiffness is definite and this is stable,
/// below it the solution is kept only when its backward error is ≤ 1e-13), else, and for
/// complex modes, by pivoted elimination of the dense system. So is every frequency of a model
/// with constraints, a singular M, an ill-conditioned eigenbasis or fewer frequencies than
/// coordinates. [`frequency_response_direct`] solves the dynamic stiffness at every frequency:
/// the general path, and the oracle the modal paths are tested against.
pub fn frequency_response(
    lin: &LinearSystem,
    input: usize,
    response: &Response,
    freq_hz: &[f64],
) -> Result<FrequencyResponse, FrfError> {
    check_request(lin, input, response, freq_hz)?;
    if freq_hz.len() >= lin.m.nrows().max(4)
        && let Some(modal) = ModalBasis::of(lin, input)
    {
        return modal.response(lin, input, response, freq_hz);
    }
    frequency_response_direct(lin, input, response, freq_hz)
}

/// Largest ratio of the modal terms' summed sizes to their sum that the modal superposition
/// accepts for real modes (each term is exact to a few units of rounding: 1e3 keeps the sum
/// within ≈ 1e-12); complex modes carry the eigenbasis' condition number κ as well, and
/// accept a ratio of 1e4 / κ.
const CANCELLATION_LIMIT: f64 = 1e3;

/// Largest condition number of a complex eigenbasis used for a frequency response.
const MAX_MODAL_CONDITION: f64 = 1e3;

/// The modes of an unconstrained linearisation, as the terms of a frequency response.
struct ModalBasis {
    /// The denominators' form.
    poles: Poles,
    /// The q-part of each mode, one column per mode.
    shapes: DMatrix<Complex<f64>>,
    /// Each mode's participation of the input columns `b_u`, `b_u̇`, `b_ü`.
    participation: [Vec<Complex<f64>>; 3],
    /// The cancellation ratio above which a frequency is solved directly.
    limit: f64,
}

/// The modal denominators `d_r(ω)`.
enum Poles {
    /// `ω_r² − ω² + iω c_r` with `(ω_r², c_r)`, real modes.
    Real(Vec<(f64, f64)>),
    /// `iω − λ_r`, complex modes.
    Complex(Vec<Complex<f64>>),
}

impl ModalBasis {
    /// `None` when no modal path applies: constraints, M not positive definite, K
    /// indefinite, an eigenbasis that is ill-conditioned or fails its check.
    fn of(lin: &LinearSystem, input: usize) -> Option<ModalBasis> {
        if lin.constraint_count() > 0 || lin.m.nrows() == 0 {
            return None;
        }
        let columns = |phi: &DMatrix<f64>| -> [Vec<Complex<f64>>; 3] {
            [&lin.b_u, &lin.b_ud, &lin.b_udd].map(|b| {
                (0..phi.ncols())
                    .map(|r| Complex::from(phi.column(r).dot(&b.column(input))))
                    .collect()
            })
        };
        if let Ok(modes) = super::modes::undamped_modes(&lin.m, &lin.k) {
            let phi = modes.shapes;
            let modal_c = phi.transpose() * &lin.c * &phi;
            let n = phi.ncols();
            let c_scale = lin.c.amax();
            let diagonal =
                (0..n).all(|i| (0..n).all(|j| i == j || modal_c[(i, j)].abs() <= 1e-13 * c_scale));
            if diagonal {
                return Some(ModalBasis {
                    poles: Poles::Real(
                        modes
                            .omega
                            .iter()
                            .zip(modal_c.diagonal().iter())
                            .map(|(w, c)| (w * w, *c))
                            .collect(),
                    ),
                    participation: columns(&phi),
                    shapes: phi.map(Complex::from),
                    limit: CANCELLATION_LIMIT,
                });
            }
        }
        Self::complex(lin, input)
    }

    /// The complex modes of the first-order form.
    fn complex(lin: &LinearSystem, input: usize) -> Option<ModalBasis> {
        use super::eigenbasis::{Modal, balance};
        use super::state_space::first_order_form;
        let n = lin.m.nrows();
        if !super::state_space::massless_rows(&lin.m).is_empty() {
            return None;
        }
        let b = DMatrix::from_columns(&[
            lin.b_u.column(input),
            lin.b_ud.column(input),
            lin.b_udd.column(input),
        ]);
        let form = first_order_form(lin, &b).ok()?;
        if form.a.iter().chain(form.g.iter()).any(|v| !v.is_finite()) {
            return None;
        }
        // In balanced coordinates x̃ = D⁻¹x the slow modes' eigenvalues keep their digits.
        let (a, d) = balance(&form.a);
        let modal = Modal::new(&a, MAX_MODAL_CONDITION)?;
        let g = DMatrix::from_fn(2 * n, 3, |i, j| Complex::from(form.g[(i, j)] / d[i]));
        let p = &modal.v_inv * g;
        let shapes = DMatrix::from_fn(n, 2 * n, |i, r| modal.v[(i, r)] * d[i]);
        Some(ModalBasis {
            poles: Poles::Complex(modal.lambda.clone()),
            shapes,
            participation: [0, 1, 2].map(|j| p.column(j).iter().copied().collect()),
            limit: 10.0 * CANCELLATION_LIMIT / modal.condition.max(1.0),
        })
    }

    /// Each mode's numerator `ρ_r β_r` as a polynomial in s = iω, coefficients of s⁰ … s⁴ (β
    /// and ρ are quadratics in s: −ω² = s²), for the response rows `weights` (see
    /// [`response_rows`]), beside the poles.
    fn terms(&self, weights: &[Vec<f64>; 3]) -> ModalTerms {
        let phi = &self.shapes;
        let (n, modes) = phi.shape();
        // The rows in modal coordinates.
        let row = |weights: &[f64]| -> Vec<Complex<f64>> {
            (0..modes)
                .map(|r| (0..n).map(|j| phi[(j, r)] * weights[j]).sum())
                .collect()
        };
        let [r0, r1, r2] = [row(&weights[0]), row(&weights[1]), row(&weights[2])];
        let [p0, p1, p2] = &self.participation;
        let numerators = (0..modes).map(|r| {
            let (rho, beta) = ([r0[r], r1[r], r2[r]], [p0[r], p1[r], p2[r]]);
            let mut coefficients = [Complex::new(0.0, 0.0); 5];
            for (a, rho) in rho.iter().enumerate() {
                for (b, beta) in beta.iter().enumerate() {
                    coefficients[a + b] += rho * beta;
                }
            }
            coefficients
        });
        match &self.poles {
            // Real shapes and participations: the imaginary parts are zero.
            Poles::Real(poles) => ModalTerms::Real {
                poles: poles.clone(),
                numerators: numerators.map(|a| a.map(|a| a.re)).collect(),
            },
            Poles::Complex(poles) => ModalTerms::Complex {
                poles: poles.clone(),
                numerators: numerators.collect(),
            },
        }
    }

    fn response(
        &self,
        lin: &LinearSystem,
        input: usize,
        response: &Response,
        freq_hz: &[f64],
    ) -> Result<FrequencyResponse, FrfError> {
        let c = |re: f64, im: f64| Complex::new(re, im);
        let n = self.shapes.nrows();
        let (weights, direct) = response_rows(lin, input, response);
        let modal = self.terms(&weights);
        // The modal sum and the terms' summed size at every frequency.
        let sums = modal.sums(direct, freq_hz);
        // For real modes, the highest undamped ω², above which the dynamic stiffness' real
        // part is negative definite, and the sparse factorisation's plan. (For complex modes the
        // cancelled frequencies are solved densely: at the lowest frequencies the apparent
        // mass divides a force that cancels by ω², and the two solves' rounding there differs
        // beyond 1e-10.)
        let stiffness = DynamicStiffness {
            k: &lin.k,
            m: &lin.m,
            c: &lin.c,
        };
        let top = match &self.poles {
            Poles::Real(p) => Some(p.iter().map(|&(w2, _)| w2).fold(0.0, f64::max)),
            Poles::Complex(_) => None,
        };
        let cancels = |sum: &Option<(Complex<f64>, f64)>| {
            sum.is_some_and(|(value, size)| size > self.limit * value.l1_norm())
        };
        // Above the modes, where the terms cancel, the expansion by moments.
        let mut expanded = vec![None; freq_hz.len()];
        if let (ModalTerms::Real { poles, numerators }, Some(top)) = (&modal, top) {
            let above: Vec<usize> = (0..freq_hz.len())
                .filter(|&i| {
                    let w = TAU * freq_hz[i];
                    cancels(&sums[i]) && w * w > top
                })
                .collect();
            if !above.is_empty()
                && let Some(mut expansion) = HighFrequency::new(lin, input, &weights)
            {
                let w: Vec<f64> = above.iter().map(|&i| TAU * freq_hz[i]).collect();
                let sums = expansion.sums(poles, numerators, direct, &w, self.limit);
                for (&i, sum) in above.iter().zip(sums) {
                    expanded[i] = sum;
                }
            }
        }
        let mut values = Vec::with_capacity(freq_hz.len());
        let mut ldl: Option<SparseLdl> = None;
        let (mut x, mut b) = (vec![c(0.0, 0.0); n], vec![c(0.0, 0.0); n]);
        // Other frequencies where the modal terms cancel, solved directly afterwards.
        let mut cancelled = Vec::new();
        for ((&f, sum), expanded) in freq_hz.iter().zip(sums).zip(expanded) {
            let w = TAU * f;
            // Where the terms cancel, the sum keeps fewer digits than the terms, and this
            // frequency is computed otherwise below.
            let (mut value, mut size) = sum.ok_or(FrfError::Singular { freq_hz: f })?;
            if let Some(sum) = expanded {
                value = sum;
                size = 0.0;
            }
            if size > self.limit * value.l1_norm() {
                // LDLᵀ in the model's sparsity, without pivoting. Above the highest undamped
                // mode the dynamic stiffness' real part is negative definite and that is
                // stable; below it (near an antiresonance) the solution is kept when its
                // residual shows the backward error of a pivoted solve.
                if let Some(top) = top {
                    for (i, (x, b)) in x.iter_mut().zip(b.iter_mut()).enumerate() {
                        *b = input_force(lin, input, i, w);
                        *x = *b;
                    }
                    // Planned at the first cancelled frequency: most sweeps of few coordinates
                    // never need it.
                    let ldl = ldl.get_or_insert_with(|| SparseLdl::new(&stiffness));
                    if ldl.solve(w, &mut x)
                        && (w * w > top || ldl.backward_error(w, &x, &b) <= 1e-13)
                    {
                        values.push(response_value(lin, input, response, w, &x));
                        continue;
                    }
                }
                cancelled.push(values.len());
                values.push(value);
                continue;
            }
            values.push(per_motion(response, w, value));
        }
        if !cancelled.is_empty() {
            let at: Vec<f64> = cancelled.iter().map(|&i| freq_hz[i]).collect();
            let solved = solve_direct(lin, input, response, &at)?;
            for (&i, v) in cancelled.iter().zip(solved.values) {
                values[i] = v;
            }
        }
        Ok(FrequencyResponse {
            freq_hz: freq_hz.to_vec(),
            values,
        })
    }
}

/// The terms `N_r/d_r` of one response: each mode's pole and numerator.
enum ModalTerms {
    /// Real modes: `(ω_r², c_r)` and the numerators' real coefficients of s⁰ … s⁴.
    Real {
        poles: Vec<(f64, f64)>,
        numerators: Vec<[f64; 5]>,
    },
    /// Complex modes: `λ_r` and the numerators' coefficients.
    Complex {
        poles: Vec<Complex<f64>>,
        numerators: Vec<[Complex<f64>; 5]>,
    },
}

/// A response's direct part `[d₀, d₁, d₂]`, multiplying 1, s and s², at `w` (rad/s):
/// `d₀ − ω² d₂ + iω d₁`.
#[inline(always)]
pub(super) fn direct_at(direct: [f64; 3], w: f64) -> Complex<f64> {
    Complex::new(direct[0] - w * w * direct[2], w * direct[1])
}

/// One real mode's term `N/d` at `w` (rad/s), `minus_w2 = −ω²`, as (re, im), and `|d|²`:
/// `d = ω_r² − ω² + iω c_r`, `N = p + iq` summed by even and odd powers of s = iω (s² = −ω² is
/// real, so no complex product is needed), and `N/d = N d̄ / |d|²`.
#[inline(always)]
pub(super) fn real_term(
    (w2r, cr): (f64, f64),
    [a0, a1, a2, a3, a4]: [f64; 5],
    w: f64,
    minus_w2: f64,
) -> (f64, f64, f64) {
    let (x, y) = (w2r + minus_w2, w * cr);
    let p = a0 + (a2 + a4 * minus_w2) * minus_w2;
    let q = (a1 + a3 * minus_w2) * w;
    let size_squared = x * x + y * y;
    let inverse = 1.0 / size_squared;
    (
        (p * x + q * y) * inverse,
        (q * x - p * y) * inverse,
        size_squared,
    )
}

/// One complex mode's term `N/d` at `w` (rad/s), `minus_w2 = −ω²`, as (re, im), and `|d|²`:
/// `d = iω − λ_r`, `N` summed by even and odd powers of s = iω as for real modes (the one
/// complex product is the one by iω, written out), and `N/d = N d̄ / |d|²`.
#[inline(always)]
fn complex_term(
    l: Complex<f64>,
    [a0, a1, a2, a3, a4]: [Complex<f64>; 5],
    w: f64,
    minus_w2: f64,
) -> (f64, f64, f64) {
    let c = |re: f64, im: f64| Complex::new(re, im);
    // z · iω without a full complex product.
    let times_iw = |z: Complex<f64>| c(-z.im * w, z.re * w);
    let denominator = c(0.0, w) - l;
    let size_squared = denominator.norm_sqr();
    let numerator = a0 + (a2 + a4 * minus_w2) * minus_w2 + times_iw(a1 + a3 * minus_w2);
    let term = numerator * denominator.conj() * (1.0 / size_squared);
    (term.re, term.im, size_squared)
}

impl ModalTerms {
    /// The modal sum `direct + Σ_r N_r/d_r` at `w` (rad/s) and the terms' summed sizes
    /// (|re| + |im|, within √2 of the modulus). `None` when a denominator is zero.
    fn at(&self, direct: Complex<f64>, w: f64) -> Option<(Complex<f64>, f64)> {
        let c = |re: f64, im: f64| Complex::new(re, im);
        let minus_w2 = -w * w;
        let (mut value, mut size) = (direct, direct.l1_norm());
        let mut singular = false;
        let mut add = |(re, im, size_squared): (f64, f64, f64)| {
            singular |= size_squared == 0.0;
            size += re.abs() + im.abs();
            value += c(re, im);
        };
        match self {
            ModalTerms::Real { poles, numerators } => {
                for (&pole, &a) in poles.iter().zip(numerators) {
                    add(real_term(pole, a, w, minus_w2));
                }
            }
            ModalTerms::Complex { poles, numerators } => {
                for (&l, &a) in poles.iter().zip(numerators) {
                    add(complex_term(l, a, w, minus_w2));
                }
            }
        }
        (!singular).then_some((value, size))
    }

    /// [`ModalTerms::at`]'s sum and size at every frequency `freq_hz` of a sweep, with the
    /// response's direct part `direct` multiplying 1, s and s², in SIMD lanes of frequencies
    /// (see [`Sweep`]).
    fn sums(&self, direct: [f64; 3], freq_hz: &[f64]) -> Vec<Option<(Complex<f64>, f64)>> {
        let mut sums = Vec::with_capacity(freq_hz.len());
        match self {
            ModalTerms::Real { poles, numerators } => run_widest(Sweep {
                poles,
                numerators,
                term: real_term,
                direct,
                freq_hz,
                sums: &mut sums,
            }),
            ModalTerms::Complex { poles, numerators } => run_widest(Sweep {
                poles,
                numerators,
                term: complex_term,
                direct,
                freq_hz,
                sums: &mut sums,
            }),
        }
        // A zero denominator (or an overflow) shows as a size that is not finite; the
        // one-by-one sum tells which.
        for (sum, &f) in sums.iter_mut().zip(freq_hz) {
            if sum.is_some_and(|(_, size)| !size.is_finite()) {
                let w = TAU * f;
                *sum = self.at(direct_at(direct, w), w);
            }
        }
        sums
    }
}

/// Frequencies the modal sweep takes at once: its five arrays of them stay in the first-level
/// cache.
const SWEEP_BLOCK: usize = 256;

/// The modal sums `direct + Σ_r N_r/d_r` and the terms' summed sizes (|re| + |im|) at every
/// frequency of a sweep, each mode's term by `term` (its pole, its numerator, ω and −ω²):
/// the same operations in the same order as [`ModalTerms::at`] and so the same values bit for
/// bit. The modes are the outer loop and a block of frequencies the inner one: each frequency
/// keeps its own sums, so the inner loop runs in SIMD lanes of frequencies without reordering
/// any sum.
struct Sweep<'a, P, A, T> {
    /// Each mode's pole.
    poles: &'a [P],
    /// Each mode's numerator, coefficients of s⁰ … s⁴.
    numerators: &'a [A],
    /// A mode's term as (re, im, |d|²).
    term: T,
    /// The response's direct part, multiplying 1, s and s².
    direct: [f64; 3],
    freq_hz: &'a [f64],
    sums: &'a mut Vec<Option<(Complex<f64>, f64)>>,
}

impl<P: Copy, A: Copy, T: Fn(P, A, f64, f64) -> (f64, f64, f64)> LaneKernel for Sweep<'_, P, A, T> {
    type Output = ();

    #[inline(always)]
    fn run<I: crate::lanes::Isa>(self, _: I) {
        let [mut w, mut minus_w2, mut re, mut im, mut size] = [[0.0; SWEEP_BLOCK]; 5];
        for block in self.freq_hz.chunks(SWEEP_BLOCK) {
            let n = block.len();
            let (w, minus_w2) = (&mut w[..n], &mut minus_w2[..n]);
            let (re, im, size) = (&mut re[..n], &mut im[..n], &mut size[..n]);
            for i in 0..n {
                w[i] = TAU * block[i];
                minus_w2[i] = -w[i] * w[i];
                let direct = direct_at(self.direct, w[i]);
                (re[i], im[i], size[i]) = (direct.re, direct.im, direct.l1_norm());
            }
            for (&pole, &a) in self.poles.iter().zip(self.numerators) {
                for i in 0..n {
                    let (t_re, t_im, _) = (self.term)(pole, a, w[i], minus_w2[i]);
                    re[i] += t_re;
                    im[i] += t_im;
                    size[i] += t_re.abs() + t_im.abs();
                }
            }
            self.sums.extend(
                re.iter()
                    .zip(im.iter())
                    .zip(size.iter())
                    .map(|((&re, &im), &size)| Some((Complex::new(re, im), size))),
            );
        }
    }
}

/// What every way of computing a response checks first.
fn check_request(
    lin: &LinearSystem,
    input: usize,
    response: &Response,
    freq_hz: &[f64],
) -> Result<(), FrfError> {
    let n = lin.m.nrows();
    let inputs = lin.b_u.ncols();
    if input >= inputs {
        return Err(FrfError::NoSuchInput {
            input,
            count: inputs,
        });
    }
    if let Response::Transmissibility(j) = response
        && *j >= n
    {
        return Err(FrfError::NoSuchCoordinate {
            coordinate: *j,
            count: n,
        });
    }
    if let Response::Combination { coefficients, .. } = response
        && coefficients.len() != n
    {
        return Err(FrfError::NoSuchCoordinate {
            coordinate: coefficients.len(),
            count: n,
        });
    }
    if matches!(response, Response::ApparentMass | Response::Impedance)
        && let Some(&f) = freq_hz.iter().find(|&&f| f <= 0.0)
    {
        return Err(FrfError::ZeroFrequency { freq_hz: f });
    }
    Ok(())
}

/// [`frequency_response`] by solving the dynamic stiffness (with the constraints' rows) at
/// every frequency: the general path.
pub fn frequency_response_direct(
    lin: &LinearSystem,
    input: usize,
    response: &Response,
    freq_hz: &[f64],
) -> Result<FrequencyResponse, FrfError> {
    check_request(lin, input, response, freq_hz)?;
    solve_direct(lin, input, response, freq_hz)
}

/// The direct solve of a request already checked.
fn solve_direct(
    lin: &LinearSystem,
    input: usize,
    response: &Response,
    freq_hz: &[f64],
) -> Result<FrequencyResponse, FrfError> {
    let n = lin.m.nrows();
    let c = |re: f64, im: f64| Complex::new(re, im);
    let k = lin.constraint_count();
    let stiffness = DynamicStiffness {
        k: &lin.k,
        m: &lin.m,
        c: &lin.c,
    };
    let mut a = DMatrix::from_element(n + k, n + k, c(0.0, 0.0));
    let mut x = DVector::from_element(n + k, c(0.0, 0.0));
    let phi_scale = lin.phi_q.amax();
    let mut values = Vec::with_capacity(freq_hz.len());
    for &f in freq_hz {
        let w = TAU * f;
        let mut scale: f64 = 0.0;
        for i in 0..n {
            for j in 0..n {
                a[(i, j)] = stiffness.at(i, j, w);
                scale = scale.max(a[(i, j)].l1_norm());
            }
            x[i] = input_force(lin, input, i, w);
        }
        // The constraint rows and the multipliers' columns, scaled like the dynamic
        // stiffness so that pivoting sees comparable sizes: the unknowns are Λ / σ.
        let sigma = if phi_scale > 0.0 && scale > 0.0 {
            scale / phi_scale
        } else {
            1.0
        };
        for r in 0..k {
            for j in 0..n {
                let v = sigma * lin.phi_q[(r, j)];
                a[(n + r, j)] = c(v, 0.0);
                a[(j, n + r)] = c(-v, 0.0);
            }
            for j in 0..k {
                a[(n + r, n + j)] = c(0.0, 0.0);
            }
            x[n + r] = c(-sigma * lin.phi_u[(r, input)], 0.0);
        }
        if !solve_in_place(&mut a, &mut x) {
            return Err(FrfError::Singular { freq_hz: f });
        }
        for r in 0..k {
            x[n + r] *= sigma;
        }
        let value = response_value(lin, input, response, w, x.as_slice());
        values.push(value);
    }
    Ok(FrequencyResponse {
        freq_hz: freq_hz.to_vec(),
        values,
    })
}

/// The response's weights of the coordinates, multiplying 1, s = iω and s² = −ω², and its
/// direct part (the input's own terms), multiplying the same.
fn response_rows(
    lin: &LinearSystem,
    input: usize,
    response: &Response,
) -> ([Vec<f64>; 3], [f64; 3]) {
    let n = lin.m.nrows();
    let k = input;
    let none = vec![0.0; n];
    match response {
        Response::Transmissibility(j) => (
            [
                (0..n).map(|i| f64::from(i == *j)).collect(),
                none.clone(),
                none,
            ],
            [0.0; 3],
        ),
        Response::Combination {
            coefficients,
            direct,
        } => (
            [coefficients.clone(), none.clone(), none],
            [*direct, 0.0, 0.0],
        ),
        Response::ApparentMass | Response::Impedance => (
            [&lin.f_q, &lin.f_qd, &lin.f_qdd].map(|f| (0..n).map(|j| f[(k, j)]).collect()),
            [lin.f_u[(k, k)], lin.f_ud[(k, k)], lin.f_udd[(k, k)]],
        ),
    }
}

/// Row `i` of the force the input drives, `b_u − ω² b_ü + iω b_u̇` of input `input`, at angular
/// frequency `w` (rad/s).
fn input_force(lin: &LinearSystem, input: usize, i: usize, w: f64) -> Complex<f64> {
    Complex::new(
        lin.b_u[(i, input)] - w * w * lin.b_udd[(i, input)],
        w * lin.b_ud[(i, input)],
    )
}

/// The response at angular frequency `w` (rad/s) from the solution `x` of the dynamic
/// stiffness (coordinates, then the multipliers of the constraints).
fn response_value(
    lin: &LinearSystem,
    input: usize,
    response: &Response,
    w: f64,
    x: &[Complex<f64>],
) -> Complex<f64> {
    let c = |re: f64, im: f64| Complex::new(re, im);
    let n = lin.m.nrows();
    match response {
        Response::Transmissibility(j) => x[*j],
        Response::Combination {
            coefficients,
            direct,
        } => {
            coefficients
                .iter()
                .enumerate()
                .map(|(j, c)| x[j] * *c)
                .sum::<Complex<f64>>()
                + c(*direct, 0.0)
        }
        Response::ApparentMass | Response::Impedance => {
            let k = input;
            let mut force = c(
                lin.f_u[(k, k)] - w * w * lin.f_udd[(k, k)],
                w * lin.f_ud[(k, k)],
            );
            for (j, x) in x[..n].iter().enumerate() {
                force += c(
                    lin.f_q[(k, j)] - w * w * lin.f_qdd[(k, j)],
                    w * lin.f_qd[(k, j)],
                ) * x;
            }
            for r in 0..lin.constraint_count() {
                force -= x[n + r] * lin.phi_u[(r, k)];
            }
            per_motion(response, w, force)
        }
    }
}

/// The apparent mass `F/ü = F/(−ω² U)` or the impedance `F/u̇ = F/(iω U)` of the force `value`
/// per unit input at `w` (rad/s); any other response's value as it is.
fn per_motion(response: &Response, w: f64, value: Complex<f64>) -> Complex<f64> {
    match response {
        Response::ApparentMass => value / Complex::new(-w * w, 0.0),
        Response::Impedance => value / Complex::new(0.0, w),
        _ => value,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Base-excited single oscillator: m ẍ + c (ẋ − u̇) + k (x − u) = 0.
    fn oscillator(m: f64, c: f64, k: f64) -> LinearSystem {
        let one = |v: f64| DMatrix::from_element(1, 1, v);
        LinearSystem {
            m: one(m),
            c: one(c),
            k: one(k),
            b_u: one(k),
            b_ud: one(c),
            b_udd: one(0.0),
            // Force on the base: k (u − x) + c (u̇ − ẋ).
            f_q: one(-k),
            f_qd: one(-c),
            f_qdd: one(0.0),
            f_u: one(k),
            f_ud: one(c),
            f_udd: one(0.0),
            phi_q: DMatrix::zeros(0, 1),
            phi_u: DMatrix::zeros(0, 1),
        }
    }

    /// A base-excited two-mass chain with damping `c` (2 × 2).
    fn chain(c: DMatrix<f64>) -> LinearSystem {
        let (k1, k2) = (4.0e4, 1.5e4);
        LinearSystem {
            m: DMatrix::from_row_slice(2, 2, &[3.0, 0.0, 0.0, 1.0]),
            k: DMatrix::from_row_slice(2, 2, &[k1 + k2, -k2, -k2, k2]),
            c,
            b_u: DMatrix::from_row_slice(2, 1, &[k1, 0.0]),
            ..LinearSystem::zeros_generic(nalgebra::Dyn(2), nalgebra::Dyn(1))
        }
    }

    #[test]
    fn real_modes_for_proportional_damping_complex_modes_otherwise_and_both_agree() {
        let undamped = chain(DMatrix::zeros(2, 2));
        let rayleigh = {
            let l = chain(DMatrix::zeros(2, 2));
            chain(&l.m * 3.0 + &l.k * 2e-4)
        };
        // A damper at the upper mass alone couples the modes.
        let coupled = chain(DMatrix::from_row_slice(2, 2, &[0.0, 0.0, 0.0, 40.0]));
        let real = |l: &LinearSystem| {
            ModalBasis::of(l, 0).is_some_and(|m| matches!(m.poles, Poles::Real(_)))
        };
        assert!(real(&undamped) && real(&rayleigh) && !real(&coupled));
        // The coupled damping takes the complex modes.
        assert!(ModalBasis::of(&coupled, 0).is_some());
        let f = sweep(0.5, 50.0, 60, true).unwrap();
        for lin in [&undamped, &rayleigh, &coupled] {
            let modal = ModalBasis::of(lin, 0)
                .unwrap()
                .response(lin, 0, &Response::Transmissibility(1), &f)
                .unwrap();
            let direct = solve_direct(lin, 0, &Response::Transmissibility(1), &f).unwrap();
            for (a, b) in modal.values.iter().zip(&direct.values) {
                assert!((a - b).norm() <= 1e-12 * b.norm(), "{a} vs {b}");
            }
        }
    }

    /// A base-excited chain of 5 masses with Rayleigh damping `C = αM + βK` (real modes).
    fn rayleigh_chain() -> LinearSystem {
        let n = 5;
        let masses = [2.0, 1.5, 1.0, 0.7, 0.4];
        let springs = [3.0e4, 2.0e4, 1.2e4, 8.0e3, 5.0e3];
        let (alpha, beta) = (2.0, 1e-4);
        let mut k = DMatrix::zeros(n, n);
        for (i, &s) in springs.iter().enumerate() {
            k[(i, i)] += s;
            if i > 0 {
                k[(i - 1, i - 1)] += s;
                k[(i - 1, i)] -= s;
                k[(i, i - 1)] -= s;
            }
        }
        let m = DMatrix::from_diagonal(&DVector::from_column_slice(&masses));
        let c = &m * alpha + &k * beta;
        let mut b_u = DMatrix::zeros(n, 1);
        b_u[(0, 0)] = springs[0];
        let b_ud = &b_u * beta;
        let mut f_q = DMatrix::zeros(1, n);
        f_q[(0, 0)] = -springs[0];
        let f_qd = &f_q * beta;
        LinearSystem {
            m,
            k,
            c,
            b_u,
            b_ud,
            f_q,
            f_qd,
            f_u: DMatrix::from_element(1, 1, springs[0]),
            f_ud: DMatrix::from_element(1, 1, springs[0] * beta),
            ..LinearSystem::zeros_generic(nalgebra::Dyn(n), nalgebra::Dyn(1))
        }
    }

    #[test]
    /// Far above the modes, where the modal terms cancel, the expansion by exact moments
    /// (`high_frequency`) gives the direct solve's response at every coordinate of a
    /// base-excited chain of five masses with Rayleigh damping, and its apparent mass.
    fn far_above_the_modes_the_moments_keep_the_digits() {
        let n = 5;
        let lin = rayleigh_chain();
        let f = sweep(0.5, 1.0e5, 300, true).unwrap();
        let mut responses: Vec<Response> = (0..n).map(Response::Transmissibility).collect();
        responses.push(Response::ApparentMass);
        let basis = ModalBasis::of(&lin, 0).unwrap();
        let top = match &basis.poles {
            Poles::Real(p) => p.iter().map(|&(w2, _)| w2).fold(0.0, f64::max),
            Poles::Complex(_) => panic!("Rayleigh damping keeps the real modes"),
        };
        let mut served = 0;
        for r in &responses {
            let modal = frequency_response(&lin, 0, r, &f).unwrap();
            let direct = solve_direct(&lin, 0, r, &f).unwrap();
            for ((a, b), fi) in modal.values.iter().zip(&direct.values).zip(&f) {
                assert!(
                    (a - b).norm() <= 1e-12 * b.norm(),
                    "{r:?} at {fi} Hz: {a} vs {b}"
                );
            }
            // The expansion itself, where the plain modal sum cancels above the modes: it
            // serves every such frequency beyond twice the top mode, to the direct solve's digits.
            let (weights, d) = response_rows(&lin, 0, r);
            let ModalTerms::Real { poles, numerators } = basis.terms(&weights) else {
                panic!("real modes")
            };
            let modal = basis.terms(&weights);
            let (w, want): (Vec<f64>, Vec<Complex<f64>>) = f
                .iter()
                .zip(&direct.values)
                .map(|(fi, want)| (TAU * fi, *want))
                .filter(|&(w, _)| {
                    let direct = Complex::new(d[0] - w * w * d[2], w * d[1]);
                    let (value, size) = modal.at(direct, w).unwrap();
                    w * w > 4.0 * top && size > basis.limit * value.l1_norm()
                })
                .unzip();
            let mut expansion = HighFrequency::new(&lin, 0, &weights).unwrap();
            let sums = expansion.sums(&poles, &numerators, d, &w, basis.limit);
            for ((sum, w), want) in sums.iter().zip(&w).zip(&want) {
                let f = w / TAU;
                let sum = sum.unwrap_or_else(|| panic!("{r:?} at {f} Hz: no expansion"));
                let got = per_motion(r, *w, sum);
                assert!(
                    (got - want).norm() <= 1e-12 * want.norm(),
                    "{r:?} at {f} Hz"
                );
                served += 1;
            }
        }
        assert!(
            served >= 500,
            "only {served} frequencies served by the expansion"
        );
    }

    #[test]
    fn modal_sums_in_lanes_are_the_one_by_one_sums_bit_for_bit() {
        // Real modes (Rayleigh damping) and complex ones (the chain with a second damper
        // between the last two masses alone, which couples the modes).
        let real = rayleigh_chain();
        let mut complex = rayleigh_chain();
        complex.c[(3, 3)] += 40.0;
        complex.c[(4, 4)] += 40.0;
        complex.c[(3, 4)] -= 40.0;
        complex.c[(4, 3)] -= 40.0;
        // Across two blocks of the sweep and a short last one.
        let f = sweep(0.5, 1.0e5, 2 * SWEEP_BLOCK + 37, true).unwrap();
        let bits =
            |(v, size): (Complex<f64>, f64)| (v.re.to_bits(), v.im.to_bits(), size.to_bits());
        for (lin, kind) in [(&real, "real"), (&complex, "complex")] {
            let n = lin.m.nrows();
            let basis = ModalBasis::of(lin, 0).unwrap();
            for r in (0..n)
                .map(Response::Transmissibility)
                .chain([Response::ApparentMass])
            {
                let (weights, d) = response_rows(lin, 0, &r);
                let modal = basis.terms(&weights);
                assert_eq!(
                    matches!(modal, ModalTerms::Real { .. }),
                    kind == "real",
                    "{kind} modes"
                );
                let sums = modal.sums(d, &f);
                assert_eq!(sums.len(), f.len());
                for (sum, fi) in sums.iter().zip(&f) {
                    let w = TAU * fi;
                    let one = modal
                        .at(Complex::new(d[0] - w * w * d[2], w * d[1]), w)
                        .unwrap();
                    assert_eq!(sum.map(bits), Some(bits(one)), "{kind}, {r:?} at {fi} Hz");
                }
            }
        }
    }

    #[test]
    fn an_undamped_resonance_hit_exactly_is_a_typed_error() {
        // ω_n² = (2π · 10 Hz)² exactly, so that the sweep's 10 Hz zeroes the denominator.
        let w0 = TAU * 10.0;
        let lin = oscillator(1.0, 0.0, w0 * w0);
        let f = [2.0, 5.0, 10.0, 20.0, 40.0];
        for path in [frequency_response, frequency_response_direct] {
            assert_eq!(
                path(&lin, 0, &Response::Transmissibility(0), &f),
                Err(FrfError::Singular { freq_hz: 10.0 })
            );
        }
    }

    #[test]
    fn closed_form_transmissibility_and_apparent_mass() {
        let (m, c, k) = (2.0, 30.0, 8.0e4);
        let lin = oscillator(m, c, k);
        let f = sweep(0.5, 100.0, 50, true).unwrap();
        let t = frequency_response(&lin, 0, &Response::Transmissibility(0), &f).unwrap();
        let am = frequency_response(&lin, 0, &Response::ApparentMass, &f).unwrap();
        let z = frequency_response(&lin, 0, &Response::Impedance, &f).unwrap();
        for (i, &fi) in f.iter().enumerate() {
            let w = TAU * fi;
            let h = Complex::new(k, c * w) / Complex::new(k - m * w * w, c * w);
            assert!((t.values[i] - h).norm() <= 1e-12 * h.norm());
            // Apparent mass of a base-excited mass: m·H.
            assert!((am.values[i] - h * m).norm() <= 1e-12 * m * h.norm());
            // Impedance F/u̇ = iω m H.
            let zi = h * Complex::new(0.0, w * m);
            assert!((z.values[i] - zi).norm() <= 1e-12 * zi.norm());
        }
    }

    #[test]
    fn in_place_solve_matches_nalgebra() {
        let a0 = DMatrix::from_fn(5, 5, |i, j| {
            Complex::new(
                ((i * 7 + j * 3) % 5) as f64 - 2.0,
                (i as f64 - j as f64) * 0.3,
            )
        });
        let b0 = DVector::from_fn(5, |i, _| Complex::new(i as f64, 1.0));
        let (mut a, mut b) = (a0.clone(), b0.clone());
        assert!(solve_in_place(&mut a, &mut b));
        let x = a0.clone().lu().solve(&b0).unwrap();
        assert!((b - x).norm() < 1e-12);
    }

    #[test]
    fn bad_sweeps() {
        assert!(sweep(0.0, 10.0, 10, true).is_err());
        assert!(sweep(5.0, 1.0, 10, false).is_err());
        assert!(sweep(1.0, 10.0, 1, false).is_err());
        let s = sweep(1.0, 100.0, 3, true).unwrap();
        assert!((s[1] - 10.0).abs() < 1e-12);
    }
}
