//! Exact stepping of linear models.
//!
//! A model whose M, C, K and input matrices are constant (see
//! [`Structure::linear`](crate::model::Structure)) is the state-space system
//! `ẋ = A x + G w(t) + g₀` with `x = [q; q̇]`, `w = [u; u̇; ü]`,
//! `A = [[0, I], [−M⁻¹K, −M⁻¹C]]`, `G = [0; M⁻¹[B_u B_u̇ B_ü]]` and `g₀ = [0; M⁻¹ f₀]`. In the
//! eigenbasis `A = V Λ V⁻¹` every mode `zᵢ` obeys `żᵢ = λᵢ zᵢ + (V⁻¹(G w + g₀))ᵢ`, whose
//! solution over a step of length h is a closed form:
//!
//! - a harmonic input `e^{μt}` contributes `∫₀ʰ e^{λ(h−s)} e^{μ(t+s)} ds`, computed without
//!   cancellation near resonance through `φ₁`;
//! - a polynomial input `sᵏ` contributes `∫₀ʰ e^{λ(h−s)} sᵏ ds = k! h^{k+1} φ_{k+1}(λh)` with the
//!   φ-functions of exponential integrators.
//!
//! A real A has its complex eigenvalues in conjugate pairs; each pair is stepped as one
//! coordinate (see [`Stepped`]), which halves the work per step and per output.
//!
//! Sines are harmonic, so a sine-driven run is exact to rounding at any step. Sampled inputs
//! (a natural cubic spline) are cubic between their samples: steps end at the samples and the
//! quintic Hermite interpolant of u, u̇, ü at a step's ends reproduces the cubic exactly. Sweeps
//! are neither: their steps are short enough (ω h ≤ 0.04) that the Hermite interpolant's error,
//! ≤ A (ωh)⁶/46080, stays below 10⁻¹³ of the amplitude.

use std::f64::consts::TAU;

use nalgebra::{Complex, DMatrix, DVector};

use super::{OutputTimes, SimulationError, Statistics};
use crate::analysis::dynamic::{DynModel, DynState};
use crate::analysis::eigenbasis::{Modal, balance};
use crate::analysis::signals::Signal;
use crate::lanes::{LANES, LaneKernel, run_widest};
use crate::model::ModelError;

type C64 = Complex<f64>;

/// Largest ω·h of a step over a sweep (see the module documentation).
const SWEEP_STEP: f64 = 0.04;

/// Above this condition number of V the eigenbasis is not trusted (a defective or nearly
/// defective state matrix, such as a free rigid-body mode).
const MAX_CONDITION: f64 = 1e8;

/// φ₀(z) … φ₆(z): φ₀ = eᶻ, φₖ(z) = Σⱼ zʲ/(j+k)!, so that `∫₀ʰ e^{λ(h−s)} sᵏ ds = k! h^{k+1}
/// φ_{k+1}(λh)`.
fn phis(z: C64) -> [C64; 7] {
    let mut p = [C64::new(0.0, 0.0); 7];
    if z.norm() < 1.0 {
        // φ₆ by its Taylor series (25 terms are far below rounding for |z| < 1), the others
        // by the backward recurrence φₖ = 1/k! + z φₖ₊₁, which is stable for |z| < 1.
        let mut term = C64::new(1.0 / factorial(6), 0.0);
        let mut sum = term;
        for j in 1..25 {
            term *= z / (j + 6) as f64;
            sum += term;
        }
        p[6] = sum;
        for k in (0..6).rev() {
            p[k] = z * p[k + 1] + 1.0 / factorial(k);
        }
    } else {
        p[0] = z.exp();
        for k in 1..7 {
            p[k] = (p[k - 1] - C64::new(1.0 / factorial(k - 1), 0.0)) / z;
        }
    }
    p
}

fn factorial(k: usize) -> f64 {
    (1..=k).map(|i| i as f64).product()
}

/// `∫₀ʰ e^{λ(h−s)} e^{μs} ds`, without cancellation when μ is near λ.
fn harmonic_integral(lambda: C64, mu: C64, h: f64) -> C64 {
    let d = (mu - lambda) * h;
    if d.norm() < 1.0 {
        (lambda * h).exp() * h * phis(d)[1]
    } else {
        ((mu * h).exp() - (lambda * h).exp()) / (mu - lambda)
    }
}

/// One sine term of one input, at ω or (the conjugate half of a real input, see [`Stepped`])
/// at −ω.
struct Harmonic {
    /// Angular frequency, rad/s (negative for the conjugate half).
    omega: f64,
    /// Forcing of each stepped mode per unit of `e^{iωt}`.
    forcing: Vec<C64>,
}

/// A mode as it is stepped. A real state matrix has its complex eigenvalues in conjugate
/// pairs (λ, λ̄) with conjugate eigenvectors (v, v̄), and the pair's contribution to the state
/// is `Re(v z + v̄ z') = Re(v ζ)` with `ζ = z + z̄'`. So one coordinate ζ, obeying
/// `ζ̇ = λ ζ + f + f̄'`, carries the pair: half the modes to step and to project, at the price
/// of a second harmonic term (−ω, from the conjugate of the partner's forcing).
#[derive(Clone, Copy)]
struct Stepped {
    /// Column of V (and row of V⁻¹) of the mode.
    column: usize,
    /// The conjugate partner folded into it, if any.
    partner: Option<usize>,
}

impl Stepped {
    /// This mode's value of a modal quantity given per eigenvalue by `of`: its own, plus the
    /// partner's conjugate.
    fn fold(&self, of: impl Fn(usize) -> C64) -> C64 {
        of(self.column) + self.partner.map_or(C64::new(0.0, 0.0), |k| of(k).conj())
    }
}

/// The stepped modes: each complex eigenvalue with an exactly conjugate partner (eigenvalue
/// and eigenvector, as a real eigen-solver returns them) folded into one; every other
/// eigenvalue by itself (always correct, merely slower).
fn stepped_modes(modal: &Modal) -> Vec<Stepped> {
    let n = modal.lambda.len();
    let mut taken = vec![false; n];
    let mut stepped = Vec::with_capacity(n);
    for j in 0..n {
        if taken[j] {
            continue;
        }
        taken[j] = true;
        let lj = modal.lambda[j];
        let partner = (lj.im != 0.0)
            .then(|| {
                (j + 1..n).find(|&k| {
                    !taken[k]
                        && modal.lambda[k] == lj.conj()
                        && modal
                            .v
                            .column(k)
                            .iter()
                            .zip(modal.v.column(j).iter())
                            .all(|(a, b)| *a == b.conj())
                })
            })
            .flatten();
        if let Some(k) = partner {
            taken[k] = true;
        }
        stepped.push(Stepped { column: j, partner });
    }
    stepped
}

/// Steps between exact evaluations of the harmonic inputs' phase `e^{iωt}`; in between it
/// advances by multiplication with `e^{iωh}` (one rounding per step: ≤ 64 ulps).
const PHASE_ANCHOR: usize = 64;

/// The coefficients `a₀ … a₅` of the quintic through `u, u̇, ü` at both ends of `[0, h]`.
fn hermite(start: [f64; 3], end: [f64; 3], h: f64) -> [f64; 6] {
    let [u0, v0, a0] = start;
    let [u1, v1, a1] = end;
    // With p(s) = u0 + v0 s + a0/2 s² + c3 s³ + c4 s⁴ + c5 s⁵, match the end values.
    let r0 = u1 - (u0 + v0 * h + 0.5 * a0 * h * h);
    let r1 = v1 - (v0 + a0 * h);
    let r2 = a1 - a0;
    let (h2, h3) = (h * h, h * h * h);
    let c3 = (10.0 * r0 - 4.0 * r1 * h + 0.5 * r2 * h2) / h3;
    let c4 = (-15.0 * r0 + 7.0 * r1 * h - r2 * h2) / (h3 * h);
    let c5 = (6.0 * r0 - 3.0 * r1 * h + 0.5 * r2 * h2) / (h3 * h2);
    [u0, v0, 0.5 * a0, c3, c4, c5]
}

/// The state-space form of a linear model: `A`, `G` and `g₀` (see the module documentation).
pub(crate) struct StateSpace {
    pub a: DMatrix<f64>,
    pub g: DMatrix<f64>,
    pub g0: DVector<f64>,
}

impl StateSpace {
    /// The state-space form of a linear model about the zero state, in the first-order form
    /// of [`crate::analysis::state_space`] (`x = [q; q̇]`, or `[q; q̇_r]` with massless
    /// coordinates): the constant forcing enters as one more input column.
    pub(crate) fn of(model: &dyn DynModel) -> Result<StateSpace, ModelError> {
        use crate::analysis::state_space::{FormError, first_order_form, input_columns};
        let (n, nu) = (model.dof(), model.input_count());
        let zero = DynState::zeros(n, nu);
        let lin = model.linearize(&zero, &vec![0.0; n])?;
        let mut f0 = vec![0.0; n];
        model.forcing(&zero, &mut f0)?;
        let mut columns = input_columns(&lin).insert_column(3 * nu, 0.0);
        columns.column_mut(3 * nu).copy_from_slice(&f0);
        let form = first_order_form(&lin, &columns).map_err(|e| match e {
            FormError::MassNotPositiveDefinite => ModelError::MassNotPositiveDefinite { t: 0.0 },
            FormError::MasslessUndamped => ModelError::MasslessUndetermined {
                t: 0.0,
                block: "damping",
            },
        })?;
        let g = form.g.columns(0, 3 * nu).into_owned();
        let g0 = form.g.column(3 * nu).into_owned();
        Ok(StateSpace { a: form.a, g, g0 })
    }
}

/// Why exact stepping does not apply.
pub(crate) enum NotExact {
    /// The state matrix has no well-conditioned eigenbasis.
    Defective,
    /// The model could not be evaluated.
    Model(ModelError),
}

/// Steps a linear model exactly through the output times, passing each sample to `sink`.
pub(crate) fn integrate(
    sys: &super::FirstOrder<'_>,
    y0: &[f64],
    times: &OutputTimes,
    progress: &mut dyn FnMut(f64),
    sink: &mut dyn FnMut(f64, &[f64]) -> std::io::Result<()>,
) -> Result<Result<Statistics, SimulationError>, NotExact> {
    let (model, inputs) = (sys.model(), sys.inputs());
    let ss = StateSpace::of(model).map_err(NotExact::Model)?;
    if ss
        .a
        .iter()
        .chain(ss.g.iter())
        .chain(ss.g0.iter())
        .any(|v| !v.is_finite())
    {
        return Ok(Err(SimulationError::NonFiniteLinearisation));
    }
    // Work in balanced coordinates x̃ = D⁻¹ x (see `balance`).
    let (a, d) = balance(&ss.a);
    let scale_rows = |m: &mut DMatrix<f64>| {
        for (i, di) in d.iter().enumerate() {
            m.row_mut(i).scale_mut(1.0 / di);
        }
    };
    let mut g = ss.g.clone();
    scale_rows(&mut g);
    let g0 = DVector::from_iterator(d.len(), ss.g0.iter().zip(&d).map(|(v, di)| v / di));
    let balanced = StateSpace { a, g, g0 };
    let modal = Modal::new(&balanced.a, MAX_CONDITION).ok_or(NotExact::Defective)?;
    let y0: Vec<f64> = y0.iter().zip(&d).map(|(v, di)| v / di).collect();
    let mut unscaled = vec![0.0; d.len()];
    let mut to_model = |t: f64, y: &[f64]| {
        for ((u, v), di) in unscaled.iter_mut().zip(y).zip(&d) {
            *u = v * di;
        }
        sink(t, &unscaled)
    };
    Ok(run_widest(Exact {
        ss: &balanced,
        modal: &modal,
        modes: &stepped_modes(&modal),
        inputs,
        y0: &y0,
        times,
        progress,
        sink: &mut to_model,
    }))
}

/// [`run`] compiled for the widest vector unit (see [`run_widest`]): the steps and the
/// projection run in SIMD lanes of modes and of state rows.
struct Exact<'a> {
    ss: &'a StateSpace,
    modal: &'a Modal,
    modes: &'a [Stepped],
    inputs: &'a [Signal],
    y0: &'a [f64],
    times: &'a OutputTimes,
    progress: &'a mut dyn FnMut(f64),
    sink: &'a mut dyn FnMut(f64, &[f64]) -> std::io::Result<()>,
}

impl LaneKernel for Exact<'_> {
    type Output = Result<Statistics, SimulationError>;

    #[inline(always)]
    fn run(self) -> Self::Output {
        run(
            self.ss,
            self.modal,
            self.modes,
            self.inputs,
            self.y0,
            self.times,
            self.progress,
            self.sink,
        )
    }
}

/// A state in parts (`z_re`, `z_im`) beside a coefficient in parts (`a_re`, `a_im`), by whole
/// lanes of [`LANES`] modes.
#[inline(always)]
fn in_lanes<'a>(
    z_re: &'a mut [f64],
    z_im: &'a mut [f64],
    a_re: &'a [f64],
    a_im: &'a [f64],
) -> impl Iterator<
    Item = (
        &'a mut [f64; LANES],
        &'a mut [f64; LANES],
        &'a [f64; LANES],
        &'a [f64; LANES],
    ),
> {
    z_re.as_chunks_mut::<LANES>()
        .0
        .iter_mut()
        .zip(z_im.as_chunks_mut::<LANES>().0.iter_mut())
        .zip(a_re.as_chunks::<LANES>().0)
        .zip(a_im.as_chunks::<LANES>().0)
        .map(|(((zr, zi), a), b)| (zr, zi, a, b))
}

/// Steps the balanced system `ss` with eigenbasis `modal` through `modes` (from
/// [`stepped_modes`], or every mode alone).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn run(
    ss: &StateSpace,
    modal: &Modal,
    modes: &[Stepped],
    inputs: &[Signal],
    y0: &[f64],
    times: &OutputTimes,
    progress: &mut dyn FnMut(f64),
    sink: &mut dyn FnMut(f64, &[f64]) -> std::io::Result<()>,
) -> Result<Statistics, SimulationError> {
    let n2 = ss.a.nrows();
    let nu = inputs.len();
    let to_c = |m: &DMatrix<f64>| m.map(|x| C64::new(x, 0.0));
    let h_full = &modal.v_inv * to_c(&ss.g);
    let h0_full = &modal.v_inv * ss.g0.map(|x| C64::new(x, 0.0));
    let z0 = &modal.v_inv * DVector::from_iterator(n2, y0.iter().map(|&x| C64::new(x, 0.0)));
    let ns = modes.len();
    let paired = modes.iter().any(|m| m.partner.is_some());
    let h_modal = DMatrix::from_fn(ns, 3 * nu, |i, c| modes[i].fold(|r| h_full[(r, c)]));
    let h0: Vec<C64> = modes.iter().map(|m| m.fold(|r| h0_full[r])).collect();
    let lambda: Vec<C64> = modes.iter().map(|m| modal.lambda[m.column]).collect();

    // Harmonic inputs, and the inputs that are stepped as polynomials.
    let mut harmonics = Vec::new();
    let mut polynomial: Vec<usize> = Vec::new();
    let mut knots: Vec<f64> = Vec::new();
    let mut max_sweep_omega: f64 = 0.0;
    for (k, sig) in inputs.iter().enumerate() {
        match sig {
            Signal::Zero => {}
            Signal::Sines(terms) => {
                for s in terms {
                    let w = TAU * s.frequency_hz;
                    // u = A sin(ωt + φ) = Re(û e^{iωt}) with û = −i A e^{iφ}.
                    let uhat = C64::new(0.0, -s.amplitude) * C64::from_polar(1.0, s.phase_rad);
                    let wvec = [uhat, uhat * C64::new(0.0, w), uhat * (-w * w)];
                    let of_row = |row: usize| {
                        (0..3)
                            .map(|d| h_full[(row, d * nu + k)] * wvec[d])
                            .sum::<C64>()
                    };
                    let forcing = modes.iter().map(|m| of_row(m.column)).collect();
                    harmonics.push(Harmonic { omega: w, forcing });
                    if paired {
                        let forcing = modes
                            .iter()
                            .map(|m| m.partner.map_or(C64::new(0.0, 0.0), |p| of_row(p).conj()))
                            .collect();
                        harmonics.push(Harmonic { omega: -w, forcing });
                    }
                }
            }
            Signal::Sweep { from_hz, to_hz, .. } => {
                polynomial.push(k);
                max_sweep_omega = max_sweep_omega.max(TAU * from_hz.max(*to_hz));
            }
            Signal::Samples(s) => {
                polynomial.push(k);
                knots.extend_from_slice(s.times());
            }
        }
    }
    knots.sort_by(f64::total_cmp);
    knots.dedup();
    let max_piece = if max_sweep_omega > 0.0 {
        SWEEP_STEP / max_sweep_omega
    } else {
        f64::INFINITY
    };

    // The stepped modes' state in parts (structure of arrays), so that a step runs in SIMD
    // lanes of modes; padded to whole lanes with modes that stay zero (their decay and
    // forcing are zero).
    let padded = ns.div_ceil(LANES) * LANES;
    let (mut z_re, mut z_im) = (vec![0.0; padded], vec![0.0; padded]);
    for (i, m) in modes.iter().enumerate() {
        let z = m.fold(|r| z0[r]);
        (z_re[i], z_im[i]) = (z.re, z.im);
    }
    let mut y = vec![0.0; n2];
    // y = Re(Σ v ζ) = Re V · Re ζ − Im V · Im ζ over the stepped modes' columns, V split once
    // into its parts (column-major, so that the inner loop runs down contiguous columns).
    let part = |of: fn(&C64) -> f64| -> Vec<f64> {
        modes
            .iter()
            .flat_map(|m| modal.v.column(m.column).iter().map(of).collect::<Vec<_>>())
            .collect()
    };
    let (v_re, v_im) = (part(|c| c.re), part(|c| c.im));
    let emit = |z_re: &[f64], z_im: &[f64], y: &mut [f64]| {
        y.fill(0.0);
        for (((zr, zi), re), im) in z_re
            .iter()
            .zip(z_im)
            .zip(v_re.chunks_exact(n2))
            .zip(v_im.chunks_exact(n2))
        {
            for ((yi, a), b) in y.iter_mut().zip(re).zip(im) {
                *yi += a * zr - b * zi;
            }
        }
    };
    let output = |t: f64, y: &[f64], sink: &mut dyn FnMut(f64, &[f64]) -> std::io::Result<()>| {
        if y.iter().any(|v| !v.is_finite()) {
            return Err(SimulationError::Diverged { t });
        }
        sink(t, y).map_err(|e| SimulationError::Output {
            message: e.to_string(),
        })
    };
    // The first sample is the initial state itself (not its modal round trip).
    output(times.get(0), y0, sink)?;

    let mut steps = 0usize;
    let mut next_knot = 0usize;
    let nh = harmonics.len();
    // Whether any forcing is stepped as a polynomial (sampled inputs, sweeps, a constant
    // load); without, a step is one complex multiply-add per mode and harmonic.
    let zero = C64::new(0.0, 0.0);
    let polynomial_forcing = !polynomial.is_empty() || h0.iter().any(|c| *c != zero);
    let mut cached_h: Option<f64> = None;
    // Per step length: e^{λh}, the kernels p!·h^{p+1}·φ_{p+1}(λh) of the powers s^p, each
    // harmonic's modal forcing times its integral over the step, and its phase's advance.
    let (mut decay_re, mut decay_im) = (vec![0.0; padded], vec![0.0; padded]);
    let mut kernels = vec![[zero; 6]; ns];
    // Harmonic k's weight of mode i at k · padded + i, in parts.
    let (mut weights_re, mut weights_im) = (vec![0.0; padded * nh], vec![0.0; padded * nh]);
    let mut advance = vec![zero; nh];
    let mut rotation = vec![zero; nh];
    let mut since_anchor = PHASE_ANCHOR;
    let mut d = vec![[zero; 6]; ns];
    let mut t = times.get(0);
    for i in 1..times.len() {
        let target = times.get(i);
        while t < target {
            // The piece ends at the next knot, the output time or the sweep's step limit.
            while next_knot < knots.len() && knots[next_knot] <= t {
                next_knot += 1;
            }
            let mut end = target.min(t + max_piece);
            if next_knot < knots.len() && knots[next_knot] < end {
                end = knots[next_knot];
            }
            let h = end - t;
            if h <= 0.0 {
                break;
            }
            // The step's φ-functions and harmonic integrals depend on h only: computed once
            // per step length (output steps are all alike but the last). Steps between
            // equally spaced outputs differ by the rounding of t only (h is the difference of
            // two output times): lengths within a few ulps of t count as equal, an error no
            // larger than the one the time grid itself carries.
            let ulps_of_t = 4.0 * f64::EPSILON * end.abs().max(t.abs());
            if cached_h.is_none_or(|c| (c - h).abs() > ulps_of_t) {
                for (i, &lam) in lambda.iter().enumerate() {
                    let ph = phis(lam * h);
                    (decay_re[i], decay_im[i]) = (ph[0].re, ph[0].im);
                    let mut hk = h;
                    for p in 0..6 {
                        // Over a very long step h^{p+1} alone may overflow: such a power's
                        // coefficient is then skipped where it is zero (below).
                        kernels[i][p] = ph[p + 1] * (factorial(p) * hk);
                        hk *= h;
                    }
                    for (k, hm) in harmonics.iter().enumerate() {
                        let w = hm.forcing[i] * harmonic_integral(lam, C64::new(0.0, hm.omega), h);
                        (weights_re[k * padded + i], weights_im[k * padded + i]) = (w.re, w.im);
                    }
                }
                for (a, hm) in advance.iter_mut().zip(&harmonics) {
                    *a = C64::from_polar(1.0, hm.omega * h);
                }
                cached_h = Some(h);
                since_anchor = PHASE_ANCHOR;
            }
            if polynomial_forcing {
                // Polynomial coefficients of the modal forcing, per power of s.
                for (row, h0m) in d.iter_mut().zip(&h0) {
                    *row = [zero; 6];
                    row[0] = *h0m;
                }
                for &k in &polynomial {
                    let start = inputs[k].eval(t);
                    let stop = inputs[k].eval(end);
                    let a = hermite(start, stop, h);
                    for (i, row) in d.iter_mut().enumerate() {
                        let (hu, hud, hudd) = (
                            h_modal[(i, k)],
                            h_modal[(i, nu + k)],
                            h_modal[(i, 2 * nu + k)],
                        );
                        for p in 0..6 {
                            let mut c = hu * a[p];
                            if p + 1 < 6 {
                                c += hud * ((p + 1) as f64 * a[p + 1]);
                            }
                            if p + 2 < 6 {
                                c += hudd * ((p + 2) as f64 * (p + 1) as f64 * a[p + 2]);
                            }
                            row[p] += c;
                        }
                    }
                }
            }
            // e^{iωt} at the step's start: exact every PHASE_ANCHOR steps and after a change
            // of step length, otherwise advanced from the previous step's.
            if since_anchor == PHASE_ANCHOR {
                for (r, hm) in rotation.iter_mut().zip(&harmonics) {
                    *r = C64::from_polar(1.0, hm.omega * t);
                }
                since_anchor = 0;
            }
            // ζ ← e^{λh} ζ + the step's forcing, the products written out as `Complex`'s
            // (re = a.re b.re − a.im b.im, im = a.re b.im + a.im b.re) and each mode's sum in
            // the same order as one mode at a time: the decay, the polynomial terms, the
            // harmonics.
            for (zr, zi, dr, di) in in_lanes(&mut z_re, &mut z_im, &decay_re, &decay_im) {
                // Whole lanes loaded and stored at once: no store can be taken to alias a
                // later load, and the compiler keeps the lanes in one register.
                let (re, im, dr, di) = (*zr, *zi, *dr, *di);
                *zr = std::array::from_fn(|l| dr[l] * re[l] - di[l] * im[l]);
                *zi = std::array::from_fn(|l| dr[l] * im[l] + di[l] * re[l]);
            }
            if polynomial_forcing {
                // ∫₀ʰ e^{λ(h−s)} s^p ds = p! h^{p+1} φ_{p+1}(λh); absent powers skipped.
                for (((zr, zi), d), kernels) in
                    z_re.iter_mut().zip(z_im.iter_mut()).zip(&d).zip(&kernels)
                {
                    let mut next = C64::new(*zr, *zi);
                    for (c, kernel) in d.iter().zip(kernels) {
                        if *c != zero {
                            next += *c * *kernel;
                        }
                    }
                    (*zr, *zi) = (next.re, next.im);
                }
            }
            for (k, r) in rotation.iter().enumerate() {
                let rows = k * padded..(k + 1) * padded;
                let (w_re, w_im) = (&weights_re[rows.clone()], &weights_im[rows]);
                let (r_re, r_im) = (r.re, r.im);
                for (zr, zi, a, b) in in_lanes(&mut z_re, &mut z_im, w_re, w_im) {
                    let (re, im, a, b) = (*zr, *zi, *a, *b);
                    *zr = std::array::from_fn(|l| re[l] + (a[l] * r_re - b[l] * r_im));
                    *zi = std::array::from_fn(|l| im[l] + (a[l] * r_im + b[l] * r_re));
                }
            }
            for (r, a) in rotation.iter_mut().zip(&advance) {
                *r *= *a;
            }
            since_anchor += 1;
            steps += 1;
            t = end;
        }
        t = target;
        emit(&z_re, &z_im, &mut y);
        output(target, &y, sink)?;
        progress(target);
    }
    Ok(Statistics {
        rhs_evaluations: 0,
        jacobian_evaluations: 1,
        steps,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn phi_functions_match_their_integrals() {
        // φ_k from the series and from the recurrence agree where both are accurate.
        for z in [C64::new(0.9, 0.3), C64::new(-1.1, 0.2), C64::new(0.0, 1.05)] {
            let p = phis(z);
            assert!((p[0] - z.exp()).norm() < 1e-14);
            assert!((p[1] - (z.exp() - 1.0) / z).norm() < 1e-13);
        }
        let p = phis(C64::new(0.0, 0.0));
        for (k, pk) in p.iter().enumerate() {
            assert!((pk.re - 1.0 / factorial(k)).abs() < 1e-16);
        }
        // Stiff arguments: φ_k(z) → 1/((k−1)!·(−z)) as z → −∞.
        let p = phis(C64::new(-1e6, 0.0));
        assert!((p[1].re - 1e-6).abs() < 1e-18);
    }

    #[test]
    fn hermite_reproduces_quintics() {
        let poly =
            |s: f64| 1.0 - 2.0 * s + 0.5 * s * s + 3.0 * s.powi(3) - s.powi(4) + 0.25 * s.powi(5);
        let d1 = |s: f64| -2.0 + s + 9.0 * s * s - 4.0 * s.powi(3) + 1.25 * s.powi(4);
        let d2 = |s: f64| 1.0 + 18.0 * s - 12.0 * s * s + 5.0 * s.powi(3);
        let h = 0.7;
        let a = hermite([poly(0.0), d1(0.0), d2(0.0)], [poly(h), d1(h), d2(h)], h);
        let expect = [1.0, -2.0, 0.5, 3.0, -1.0, 0.25];
        for (x, e) in a.iter().zip(expect) {
            assert!((x - e).abs() < 1e-12, "{a:?}");
        }
    }

    /// The state matrix of three masses in a chain, k = 100 N/m, each mass damped to ground
    /// by `c` (N s/m), m = 1 kg.
    fn chain(c: f64) -> DMatrix<f64> {
        let k = DMatrix::from_row_slice(
            3,
            3,
            &[
                200.0, -100.0, 0.0, -100.0, 200.0, -100.0, 0.0, -100.0, 100.0,
            ],
        );
        let mut a = DMatrix::zeros(6, 6);
        for i in 0..3 {
            a[(i, i + 3)] = 1.0;
            a[(i + 3, i + 3)] = -c;
            for j in 0..3 {
                a[(i + 3, j)] = -k[(i, j)];
            }
        }
        a
    }

    #[test]
    fn conjugate_pairs_fold_into_one_stepped_mode() {
        // Underdamped: three pairs, three stepped modes.
        let modal = Modal::new(&chain(0.5), MAX_CONDITION).unwrap();
        let modes = stepped_modes(&modal);
        assert_eq!(modes.len(), 3);
        assert!(modes.iter().all(|m| m.partner.is_some()));
        // Heavily damped: every eigenvalue real, each stepped alone.
        let modal = Modal::new(&chain(100.0), MAX_CONDITION).unwrap();
        assert!(modal.lambda.iter().all(|l| l.im == 0.0));
        let modes = stepped_modes(&modal);
        assert_eq!(modes.len(), 6);
        // Every column appears once, as a mode or a partner.
        let mut seen: Vec<usize> = modes
            .iter()
            .flat_map(|m| std::iter::once(m.column).chain(m.partner))
            .collect();
        seen.sort_unstable();
        assert_eq!(seen, (0..6).collect::<Vec<_>>());
    }

    /// Folding the pairs changes the arithmetic, not the result: the chain under a sine on one
    /// mass and a sampled force on another, every mode stepped alone against the pairs folded.
    #[test]
    fn folded_pairs_step_as_the_modes_alone() {
        use crate::analysis::signals::{Samples, Sine};
        let a = chain(0.5);
        // Inputs: u₁ forces mass 1 (u̇, ü columns zero), u₂ forces mass 3; a constant load on 2.
        let mut g = DMatrix::zeros(6, 6);
        g[(3, 0)] = 1.0;
        g[(5, 1)] = 1.0;
        let mut g0 = DVector::zeros(6);
        g0[4] = 0.3;
        let ss = StateSpace {
            a: a.clone(),
            g,
            g0,
        };
        let modal = Modal::new(&a, MAX_CONDITION).unwrap();
        let alone: Vec<Stepped> = (0..6)
            .map(|column| Stepped {
                column,
                partner: None,
            })
            .collect();
        let folded = stepped_modes(&modal);
        assert_eq!(folded.len(), 3);
        let t: Vec<f64> = (0..=40).map(|i| 0.05 * i as f64).collect();
        let y: Vec<f64> = t.iter().map(|t| (3.0 * t).sin() + 0.2 * t).collect();
        let inputs = [
            Signal::Sines(vec![Sine {
                amplitude: 2.0,
                frequency_hz: 1.7,
                phase_rad: 0.4,
            }]),
            Signal::Samples(Samples::new(t, y).unwrap()),
        ];
        let times = OutputTimes::new(2.0, 0.013).unwrap();
        let y0 = [0.01, -0.02, 0.005, 0.1, 0.0, -0.05];
        let record = |modes: &[Stepped]| {
            let mut out = Vec::new();
            run(
                &ss,
                &modal,
                modes,
                &inputs,
                &y0,
                &times,
                &mut |_| {},
                &mut |_, y| {
                    out.extend_from_slice(y);
                    Ok(())
                },
            )
            .unwrap();
            out
        };
        let (x, y) = (record(&alone), record(&folded));
        let scale = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let worst = x
            .iter()
            .zip(&y)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        assert!(worst <= 1e-14 * scale, "{worst:e} of {scale:e}");
        assert!(x.len() == 6 * times.len() && scale > 0.01);
    }

    #[test]
    fn near_resonance_is_continuous() {
        let lam = C64::new(-0.01, 5.0);
        let h = 0.1;
        let exact = harmonic_integral(lam, lam, h);
        let near = harmonic_integral(lam, lam + C64::new(0.0, 1e-9), h);
        assert!((exact - near).norm() < 1e-9);
        assert!((exact - (lam * h).exp() * h).norm() < 1e-15);
    }
}
