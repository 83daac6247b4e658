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
//! An output projects the modes' state onto the model's state, `x = D Re(V ζ)` (see
//! [`Projection`]). For a form `x = [q; q̇]` it also projects `ζ̇ = λ ζ + F(t)` onto q̈ in the
//! same pass (see [`Motion`]) and takes the sines' values from their phases (see [`Rates`]):
//! no output evaluates the model or a sine, and each is handed on as a whole sample.
//!
//! Sines are harmonic, so a sine-driven run is exact to rounding at any step; and so that the
//! steps' roundings do not accumulate over a long run, its state is evaluated from the start in
//! one exact step every [`STATE_ANCHOR`] steps. Sampled inputs (a natural cubic spline) are
//! cubic between their samples: steps end at the samples and the quintic Hermite interpolant of
//! u, u̇, ü at a step's ends reproduces the cubic exactly. Sweeps are neither: their steps are
//! short enough (ω h ≤ 0.04) that the Hermite interpolant's error, ≤ A (ωh)⁶/46080, stays below
//! 10⁻¹³ of the amplitude.

use std::f64::consts::TAU;

use nalgebra::{Complex, DMatrix, DVector};

use super::{OutputTimes, Point, SimulationError, Statistics};
use crate::analysis::dynamic::{DynModel, DynState};
use crate::analysis::eigenbasis::{Modal, balance, conjugate_pairs, two_product};
use crate::analysis::signals::Signal;
use crate::lanes::{Isa, LANES, LaneKernel, run_widest};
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
    harmonic_integral_given(lambda, mu, h, (lambda * h).exp(), (mu * h).exp())
}

/// [`harmonic_integral`] given `e^{λh}` and `e^{μh}`.
fn harmonic_integral_given(lambda: C64, mu: C64, h: f64, e_lambda: C64, e_mu: C64) -> C64 {
    let d = (mu - lambda) * h;
    if d.norm() < 1.0 {
        e_lambda * h * phis(d)[1]
    } else {
        (e_mu - e_lambda) / (mu - lambda)
    }
}

/// One sine term of one input, at ω or (the conjugate half of a real input, see [`Stepped`])
/// at −ω.
struct Harmonic {
    /// Angular frequency, rad/s (negative for the conjugate half).
    omega: f64,
    /// Forcing of each stepped mode per unit of `e^{iωt}`.
    forcing: Vec<C64>,
    /// The input whose sine this is, with its complex amplitude û (`u = Re(û e^{iωt})`);
    /// `None` for the conjugate half.
    input: Option<(usize, C64)>,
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
    conjugate_pairs(&modal.lambda, &modal.v)
        .into_iter()
        .map(|(column, partner)| Stepped { column, partner })
        .collect()
}

/// Steps between exact evaluations of the harmonic inputs' phase `e^{iωt}`; in between it
/// advances by multiplication with `e^{iωh}` (one rounding per step: ≤ 64 ulps).
const PHASE_ANCHOR: usize = 64;

/// Steps between exact evaluations of the modes' state from the start, when every input is
/// harmonic (no sampled input, sweep or constant load):
/// `ζ(t) = e^{λτ} ζ(t₀) + Σ F e^{iωt₀} ∫₀^τ e^{λ(τ−s)} e^{iωs} ds`, `τ = t − t₀`. In between,
/// the state is stepped, and the rounding of a step, the same rounded `e^{λh}` in every step,
/// accumulates: over 10 s at 10 kHz the hand–arm model's q was 2.3e-12 of its largest value
/// off a 40-digit solution, and is 1.2e-13 so (7.3e-14 with the steps' correction for their
/// length, see [`LATE`]; `tests/reference/exact_reference.py`); a
/// lightly damped oscillator over 200 000 steps 1.7e-12 and 2.8e-13 (`tests/simulate.rs`).
/// Every 1 024 steps left the hand–arm model 1.2e-12 off. The cost, a complex exponential
/// per mode and one per harmonic every 256 steps: 1.5–2.9 % of a run at 1 or 10 kHz.
const STATE_ANCHOR: usize = 256;

/// `e^{iωt}` with the product ωt carried in twice the precision: `ωt = p + e` exactly
/// (Dekker's product), `e^{iωt} = e^{ip} (1 + ie)` to within `e²/2`. Rounded to f64, ωt is off
/// by up to half an ulp of itself (3e-14 rad at 10 s and 5 Hz), and each such error is a jump
/// of the forcing's phase at an anchor; where the modes' contributions to q̇ cancel, as the ISO
/// body's do, the jumps showed: its q̇ over 10 s at 1 kHz was 1.9e-12 of its largest value off a
/// 40-digit solution, and is 4.5e-13 so (1.6e-13 with the steps' correction for their length,
/// see [`LATE`]; `tests/reference/exact_reference.py`).
fn phase(omega: f64, t: f64) -> C64 {
    let (p, e) = two_product(omega, t);
    C64::from_polar(1.0, p) * C64::new(1.0, e)
}

/// The largest difference `late` between a step's length and the cached one, relative to the
/// cached length and to the time scale of the fastest mode or harmonic, for which the step is
/// taken as the cached length and corrected to first order, `ζ(t + h) = ζ(t + h_c) + late ·
/// ζ̇(t + h_c)` (and the forcing's phase by `iω late`); beyond, the step's exponentials are
/// computed anew. The steps between output times such as 0.0001·k differ by a few ulps of t.
/// Computed anew for each such length, the exponentials' roundings differ from step to step,
/// and taken as the cached length uncorrected, the state lags the forcing by the difference:
/// either way the ISO body, whose modes' contributions to q̇ cancel, showed it in q̇, 1.3e-11
/// (and 2.2e-11 computed anew) of its largest value off a 40-digit solution over 10 s at 10
/// kHz; corrected, 4.3e-13 (`tests/reference/exact_reference.py`). The correction's second
/// order, `(late · rate)²/2` for the modes and harmonics and `(late / h)²` for a polynomial
/// forcing, stays below 1e-16. It costs 1.13–1.16 times the time of a run at 1 or 10 kHz (its
/// outputs' steps all differ by ulps from the first).
const LATE: f64 = 1e-8;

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
    /// of [`crate::analysis::state_space`](mod@crate::analysis::state_space) (`x = [q; q̇]`, or `[q; q̇_r]` with massless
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
///
/// A model without massless coordinates gets whole samples (see [`Motion`]): its
/// accelerations and inputs from the modal solution, so that no output evaluates the model.
pub(crate) fn integrate(
    sys: &super::FirstOrder<'_>,
    y0: &[f64],
    times: &OutputTimes,
    progress: &mut dyn FnMut(f64),
    sink: &mut dyn FnMut(&Point<'_>) -> std::io::Result<()>,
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
    let (a, scale) = balance(&ss.a);
    let scale_rows = |m: &mut DMatrix<f64>| {
        for (i, di) in scale.iter().enumerate() {
            m.row_mut(i).scale_mut(1.0 / di);
        }
    };
    let mut g = ss.g.clone();
    scale_rows(&mut g);
    let g0 = DVector::from_iterator(scale.len(), ss.g0.iter().zip(&scale).map(|(v, di)| v / di));
    let balanced = StateSpace { a, g, g0 };
    let modal = Modal::new(&balanced.a, MAX_CONDITION).ok_or(NotExact::Defective)?;
    let plain_form = (sys.shape() == super::first_order::Shape::Plain).then_some(sys.dof());
    Ok(run_widest(Exact {
        ss: &balanced,
        modal: &modal,
        modes: &stepped_modes(&modal),
        scale: &scale,
        plain_form,
        inputs,
        y0,
        times,
        progress,
        sink,
    }))
}

/// [`run`] compiled for the widest vector unit (see [`run_widest`]): the steps and the
/// projection run in SIMD lanes of modes and of state rows.
struct Exact<'a> {
    /// The balanced system `D⁻¹ A D`, `D⁻¹ G`, `D⁻¹ g₀`.
    ss: &'a StateSpace,
    /// Its eigenbasis.
    modal: &'a Modal,
    /// The modes to step (from [`stepped_modes`], or every mode alone).
    modes: &'a [Stepped],
    /// The balancing `D` (powers of two): the model's state is `D` times the balanced one.
    scale: &'a [f64],
    /// `Some(n)` for a form `[q; q̇]` of n coordinates, whose outputs are whole samples: q̈
    /// and the inputs at their time included (see [`Motion`]).
    plain_form: Option<usize>,
    inputs: &'a [Signal],
    /// The initial state, in the model's coordinates.
    y0: &'a [f64],
    times: &'a OutputTimes,
    progress: &'a mut dyn FnMut(f64),
    sink: &'a mut dyn FnMut(&Point<'_>) -> std::io::Result<()>,
}

impl LaneKernel for Exact<'_> {
    type Output = Result<Statistics, SimulationError>;

    #[inline(always)]
    fn run<I: Isa>(self, isa: I) -> Self::Output {
        run(self, isa)
    }
}

/// [`LANES`] complex numbers in parts, the unit a step works on: one value per stepped mode,
/// whole lanes loaded and stored at once. Each array of them is one pointer, so that the
/// compiler has no overlap of separate real and imaginary arrays to rule out at run time
/// (checking every pair of them cost more than a step of the 8-DOF model).
#[derive(Clone, Copy, Default)]
struct ComplexLanes {
    re: [f64; LANES],
    im: [f64; LANES],
}

impl ComplexLanes {
    /// Values padded with zeros to whole lanes.
    fn of(values: &[C64]) -> Vec<ComplexLanes> {
        let mut lanes = vec![ComplexLanes::default(); values.len().div_ceil(LANES)];
        for (i, v) in values.iter().enumerate() {
            lanes[i / LANES].set(i % LANES, *v);
        }
        lanes
    }

    fn get(&self, l: usize) -> C64 {
        C64::new(self.re[l], self.im[l])
    }

    fn set(&mut self, l: usize, v: C64) {
        (self.re[l], self.im[l]) = (v.re, v.im);
    }

    /// The lanes in `isa`'s vectors.
    #[inline(always)]
    fn load<I: Isa>(&self, isa: I) -> Wide<I> {
        Wide {
            re: isa.load(self.re),
            im: isa.load(self.im),
        }
    }
}

/// [`ComplexLanes`] in an instruction set's vectors, for the arithmetic of a step and of an
/// output: written with [`Isa`]'s operations, the values stay in registers from one
/// operation to the next (as arrays the compiler split them into halves and kept several on
/// the stack). The products are written out as `Complex`'s (re = a.re b.re − a.im b.im,
/// im = a.re b.im + a.im b.re): the same IEEE operations in either instruction set.
#[derive(Clone, Copy)]
struct Wide<I: Isa> {
    re: I::Vector,
    im: I::Vector,
}

impl<I: Isa> Wide<I> {
    /// The lanes as stored.
    #[inline(always)]
    fn store(self, isa: I) -> ComplexLanes {
        ComplexLanes {
            re: isa.store(self.re),
            im: isa.store(self.im),
        }
    }

    /// `self · z` lane by lane.
    #[inline(always)]
    fn times(self, isa: I, z: Self) -> Self {
        Wide {
            re: isa.sub(isa.mul(self.re, z.re), isa.mul(self.im, z.im)),
            im: isa.add(isa.mul(self.re, z.im), isa.mul(self.im, z.re)),
        }
    }

    /// `self + w · r` lane by lane, for one `r`.
    #[inline(always)]
    fn plus_scaled(self, isa: I, w: Self, r: C64) -> Self {
        let (rr, ri) = (isa.splat(r.re), isa.splat(r.im));
        Wide {
            re: isa.add(self.re, isa.sub(isa.mul(w.re, rr), isa.mul(w.im, ri))),
            im: isa.add(self.im, isa.add(isa.mul(w.re, ri), isa.mul(w.im, rr))),
        }
    }

    /// `self + w` lane by lane.
    #[inline(always)]
    fn plus(self, isa: I, w: Self) -> Self {
        Wide {
            re: isa.add(self.re, w.re),
            im: isa.add(self.im, w.im),
        }
    }
}

/// `y = D Re(Σᵢ vᵢ ζᵢ) = Σᵢ D Re vᵢ · Re ζᵢ − D Im vᵢ · Im ζᵢ`, the whole state,
/// over the stepped modes' columns of V. `D V` is split once into its parts (D holds powers of
/// two: exact) and held by whole lanes of rows, chunk c of mode i at `c · modes + i` (the
/// modes padded to whole lanes with zero columns): each chunk of y sums its modes in one
/// register, from contiguous memory, in the modes' order.
struct Projection {
    re: Vec<[f64; LANES]>,
    im: Vec<[f64; LANES]>,
    /// Number of columns (the stepped modes, padded).
    modes: usize,
    /// Number of rows (the last chunk is padded with zeros).
    rows: usize,
    out: Vec<[f64; LANES]>,
}

impl Projection {
    fn new(modal: &Modal, modes: &[Stepped], scale: &[f64]) -> Self {
        let rows = modal.v.nrows();
        let chunks = rows.div_ceil(LANES);
        let padded = modes.len().div_ceil(LANES) * LANES;
        let mut re = vec![[0.0; LANES]; chunks * padded];
        let mut im = re.clone();
        for (r, d) in scale.iter().enumerate() {
            for (i, m) in modes.iter().enumerate() {
                let v = modal.v[(r, m.column)] * *d;
                let (c, l) = (r / LANES * padded + i, r % LANES);
                (re[c][l], im[c][l]) = (v.re, v.im);
            }
        }
        Projection {
            re,
            im,
            modes: padded,
            rows,
            out: vec![[0.0; LANES]; chunks],
        }
    }

    /// The rows at the modes' state `ζ`, `None` if any is not finite.
    #[inline(always)]
    fn at(&mut self, z: &[ComplexLanes]) -> Option<&[f64]> {
        let ns = self.modes;
        // 0 · y is zero for every finite y and NaN otherwise: summed on whole lanes, one
        // test per projection instead of one per row (the padding rows are zero).
        let mut finite = [0.0; LANES];
        // Each chunk's columns by offset, not `chunks_exact(ns)`: that divides by `ns` to count
        // its chunks, and two such divisions per projection cost as much as a chunk's sum.
        for (c, y) in self.out.iter_mut().enumerate() {
            let (re, im) = (&self.re[c * ns..][..ns], &self.im[c * ns..][..ns]);
            let mut sum = [0.0; LANES];
            for ((re, im), z) in re.chunks_exact(LANES).zip(im.chunks_exact(LANES)).zip(z) {
                for m in 0..LANES {
                    let (a, b, zr, zi) = (re[m], im[m], z.re[m], z.im[m]);
                    sum = std::array::from_fn(|l| sum[l] + (a[l] * zr - b[l] * zi));
                }
            }
            *y = sum;
            finite = std::array::from_fn(|l| finite[l] + sum[l] * 0.0);
        }
        finite
            .iter()
            .all(|v| *v == 0.0)
            .then(|| &self.out.as_flattened()[..self.rows])
    }
}

/// Chunks of rows that [`Motion`] sums at once, their sums held in registers.
const BLOCK: usize = 2;

/// Block b of rows of one mode's column: chunks of rows of `D V`'s q rows (`[0]`) and q̇ rows
/// (`[1]`).
type Column = [[[f64; LANES]; BLOCK]; 2];

/// q, q̇ and q̈ of a form `x = [q; q̇]` in one pass: `q = Re(V_q ζ)`, `q̇ = Re(V_q̇ ζ)` and
/// `q̈ = Re(V_q̇ ζ̇)` over the q rows `V_q` and the q̇ rows `V_q̇` of `D V`. Each block of rows
/// loads each entry of the two once and each mode's `ζ` and `ζ̇` once for its three sums,
/// where a projection per quantity loads `V_q̇` twice and every mode's values for each chunk
/// of rows again. Each row sums its modes in their order, as [`Projection`] does.
///
/// (`V_q̇ = V_q Λ` for an exact eigenbasis, which would make `V_q̇` unnecessary; but an
/// eigen-solver's residual in the first block row then enters q̈ multiplied by λ: for the
/// worst-conditioned model of the catalogue q̈ was off by 1.5e-11 of its largest value
/// against the model's own accelerations, against 1.8e-13 this way, both measured before the
/// eigenpairs were refined.)
struct Motion {
    /// Block b, mode i at `b · modes + i`: the real and imaginary parts.
    re: Vec<Column>,
    im: Vec<Column>,
    /// Number of columns (the stepped modes, padded to whole lanes).
    modes: usize,
    /// Blocks of rows.
    blocks: usize,
    /// The last output's sample: q and q̇ from here, t and the inputs from the stepper.
    sample: DynState,
    /// q̈ at the last output.
    qdd: Vec<f64>,
}

impl Motion {
    fn new(modal: &Modal, modes: &[Stepped], scale: &[f64], n: usize, inputs: usize) -> Self {
        let blocks = n.div_ceil(BLOCK * LANES);
        let padded = modes.len().div_ceil(LANES) * LANES;
        let mut re = vec![[[[0.0; LANES]; BLOCK]; 2]; blocks * padded];
        let mut im = re.clone();
        for r in 0..n {
            let (b, c, l) = (r / (BLOCK * LANES), r / LANES % BLOCK, r % LANES);
            for (i, m) in modes.iter().enumerate() {
                for (part, row) in [r, n + r].into_iter().enumerate() {
                    let v = modal.v[(row, m.column)] * scale[row];
                    let k = b * padded + i;
                    (re[k][part][c][l], im[k][part][c][l]) = (v.re, v.im);
                }
            }
        }
        Motion {
            re,
            im,
            modes: padded,
            blocks,
            sample: DynState::zeros(n, inputs),
            qdd: vec![0.0; n],
        }
    }

    /// q, q̇ and q̈ at the modes' state `ζ` and rate `ζ̇` (into the sample and `qdd`); false if
    /// any is not finite. Written in `isa`'s vectors: left to the compiler, the sums of a block
    /// went to the stack in halves of vectors.
    #[inline(always)]
    fn at<I: Isa>(&mut self, isa: I, z: &[ComplexLanes], zd: &[ComplexLanes]) -> bool {
        let ns = self.modes;
        // 0 · y is zero for every finite y and NaN otherwise (see `Projection::at`).
        let zero = isa.splat(0.0);
        let mut finite = zero;
        for b in 0..self.blocks {
            let (re, im) = (&self.re[b * ns..][..ns], &self.im[b * ns..][..ns]);
            // q, q̇ and q̈, each by chunks of the block's rows.
            let mut sums = [[zero; BLOCK]; 3];
            let columns = re.chunks_exact(LANES).zip(im.chunks_exact(LANES));
            for ((re, im), (z, zd)) in columns.zip(z.iter().zip(zd)) {
                for m in 0..LANES {
                    let (zr, zi) = (isa.splat(z.re[m]), isa.splat(z.im[m]));
                    let (dr, di) = (isa.splat(zd.re[m]), isa.splat(zd.im[m]));
                    for c in 0..BLOCK {
                        let (pr, pi) = (isa.load(re[m][0][c]), isa.load(im[m][0][c]));
                        let (vr, vi) = (isa.load(re[m][1][c]), isa.load(im[m][1][c]));
                        let term = |ar, ai, wr, wi| isa.sub(isa.mul(ar, wr), isa.mul(ai, wi));
                        sums[0][c] = isa.add(sums[0][c], term(pr, pi, zr, zi));
                        sums[1][c] = isa.add(sums[1][c], term(vr, vi, zr, zi));
                        sums[2][c] = isa.add(sums[2][c], term(vr, vi, dr, di));
                    }
                }
            }
            let first = b * BLOCK * LANES;
            for (k, quantity) in sums.iter().enumerate() {
                let mut rows = [[0.0; LANES]; BLOCK];
                for (row, s) in rows.iter_mut().zip(quantity) {
                    finite = isa.add(finite, isa.mul(*s, zero));
                    *row = isa.store(*s);
                }
                let to = match k {
                    0 => &mut self.sample.q[first..],
                    1 => &mut self.sample.qd[first..],
                    _ => &mut self.qdd[first..],
                };
                // A whole block by a copy of constant length (inlined, not a library call):
                // `to` holds one exactly when the block is whole.
                let flat = rows.as_flattened();
                match (
                    to.first_chunk_mut::<{ BLOCK * LANES }>(),
                    flat.first_chunk(),
                ) {
                    (Some(to), Some(flat)) => *to = *flat,
                    _ => to.copy_from_slice(&flat[..to.len()]),
                }
            }
        }
        isa.store(finite).iter().all(|v| *v == 0.0)
    }
}

/// The modes' rate `ζ̇ = λ ζ + F(t)` by whole lanes of modes, like the modes' state: the
/// eigenvalues and the harmonics' forcing. An output's rates and a step's correction for its
/// length (see [`LATE`]) both take it.
struct ModalRate {
    /// The stepped modes' eigenvalues.
    lambda: Vec<ComplexLanes>,
    /// Harmonic k's forcing, lanes `k · chunks ..`.
    forcing: Vec<ComplexLanes>,
}

impl ModalRate {
    fn new(lambda: &[C64], harmonics: &[Harmonic]) -> Self {
        ModalRate {
            lambda: ComplexLanes::of(lambda),
            forcing: harmonics
                .iter()
                .flat_map(|hm| ComplexLanes::of(&hm.forcing))
                .collect(),
        }
    }

    /// ζ̇ of lane `c` of `chunks`: `λ ζ + other`, plus each harmonic's forcing at its phase
    /// `rotation`, in the order one mode at a time would take (`other` holds the load and the
    /// polynomial terms).
    #[inline(always)]
    fn lane<I: Isa>(
        &self,
        isa: I,
        c: usize,
        z: Wide<I>,
        other: Wide<I>,
        rotation: &[C64],
    ) -> Wide<I> {
        let chunks = self.lambda.len();
        let mut sum = self.lambda[c].load(isa).times(isa, z).plus(isa, other);
        for (k, r) in rotation.iter().enumerate() {
            sum = sum.plus_scaled(isa, self.forcing[k * chunks + c].load(isa), *r);
        }
        sum
    }
}

/// What each output's rates need besides the [`ModalRate`]: the constant load, and ζ̇.
struct Rates {
    /// The constant load's modal forcing.
    load: Vec<ComplexLanes>,
    /// ζ̇ of each stepped mode.
    zd: Vec<ComplexLanes>,
}

impl Rates {
    /// The time t and the inputs at t (into `sample`), and `ζ̇ = λ ζ + F(t)` (whose
    /// projection is the rates), `F` the modal
    /// forcing at `t`: the constant load, the polynomial inputs' and each harmonic's at its
    /// phase `rotation`. A sine's value comes from its phase too (`Re(û e^{iωt})`, within the
    /// phase's ≤ 64 ulps of `Signal::eval`), so that no sine is evaluated per output.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn at<I: Isa>(
        &mut self,
        isa: I,
        sample: &mut DynState,
        t: f64,
        z: &[ComplexLanes],
        rate: &ModalRate,
        h_modal: &DMatrix<C64>,
        polynomial: &[usize],
        inputs: &[Signal],
        harmonics: &[Harmonic],
        rotation: &[C64],
    ) {
        sample.t = t;
        for (k, sig) in inputs.iter().enumerate() {
            [sample.u[k], sample.ud[k], sample.udd[k]] = match sig {
                Signal::Sines(_) => [0.0; 3],
                other => other.eval(t),
            };
        }
        // In the terms' order, as `Signal::eval` sums them.
        for (hm, r) in harmonics.iter().zip(rotation) {
            if let Some((k, uhat)) = hm.input {
                let (u, w) = (uhat * r, hm.omega);
                sample.u[k] += u.re;
                sample.ud[k] -= w * u.im;
                sample.udd[k] -= w * w * u.re;
            }
        }
        // F: the constant load, the polynomial inputs (one mode at a time: rare), then λζ
        // and the harmonics on whole lanes of modes.
        let nu = inputs.len();
        self.zd.copy_from_slice(&self.load);
        for &k in polynomial {
            let (u, ud, udd) = (sample.u[k], sample.ud[k], sample.udd[k]);
            for i in 0..h_modal.nrows() {
                let f = h_modal[(i, k)] * u
                    + h_modal[(i, nu + k)] * ud
                    + h_modal[(i, 2 * nu + k)] * udd;
                let lane = &mut self.zd[i / LANES];
                lane.set(i % LANES, lane.get(i % LANES) + f);
            }
        }
        // Each lane of modes at once, in the order one mode at a time would take: λζ, plus the
        // load and the polynomial terms, plus the harmonics.
        for (c, (zd, z)) in self.zd.iter_mut().zip(z).enumerate() {
            *zd = rate
                .lane(isa, c, z.load(isa), zd.load(isa), rotation)
                .store(isa);
        }
    }
}

/// What an output is made from (one value per run, so its size does not matter).
#[allow(clippy::large_enum_variant)]
enum Outputs {
    /// The state y, by projection.
    State(Projection),
    /// The whole sample of a form `[q; q̇]`.
    Samples(Rates, Motion),
}

/// Steps the balanced system through the stepped modes, see [`Exact`].
#[inline(always)]
fn run<I: Isa>(e: Exact<'_>, isa: I) -> Result<Statistics, SimulationError> {
    let Exact {
        ss,
        modal,
        modes,
        scale,
        plain_form,
        inputs,
        y0,
        times,
        progress,
        sink,
    } = e;
    let n2 = ss.a.nrows();
    let nu = inputs.len();
    let to_c = |m: &DMatrix<f64>| m.map(|x| C64::new(x, 0.0));
    let h_full = &modal.v_inv * to_c(&ss.g);
    let h0_full = &modal.v_inv * ss.g0.map(|x| C64::new(x, 0.0));
    let z0 = &modal.v_inv
        * DVector::from_iterator(n2, y0.iter().zip(scale).map(|(&x, d)| C64::new(x / d, 0.0)));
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
                    harmonics.push(Harmonic {
                        omega: w,
                        forcing,
                        input: Some((k, uhat)),
                    });
                    if paired {
                        let forcing = modes
                            .iter()
                            .map(|m| m.partner.map_or(C64::new(0.0, 0.0), |p| of_row(p).conj()))
                            .collect();
                        harmonics.push(Harmonic {
                            omega: -w,
                            forcing,
                            input: None,
                        });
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

    // The stepped modes' state by whole lanes of modes, so that a step runs in SIMD lanes;
    // padded with modes that stay zero (their decay and forcing are zero).
    let folded: Vec<C64> = modes.iter().map(|m| m.fold(|r| z0[r])).collect();
    let mut z = ComplexLanes::of(&folded);
    let chunks = z.len();
    let rate = ModalRate::new(&lambda, &harmonics);
    // A form [q; q̇] gets whole samples (see `Motion`), any other its state y = D Re(Σ v ζ).
    let mut outputs = match plain_form {
        None => Outputs::State(Projection::new(modal, modes, scale)),
        Some(n) => Outputs::Samples(
            Rates {
                load: ComplexLanes::of(&h0),
                zd: vec![ComplexLanes::default(); chunks],
            },
            Motion::new(modal, modes, scale, n, nu),
        ),
    };
    let output = |point: &Point<'_>, sink: &mut dyn FnMut(&Point<'_>) -> std::io::Result<()>| {
        sink(point).map_err(|e| SimulationError::Output {
            message: e.to_string(),
        })
    };
    // The first sample is the initial state itself (not its modal round trip).
    let first = Point::State {
        t: times.get(0),
        y: y0,
    };
    output(&first, sink)?;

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
    let mut decay = vec![ComplexLanes::default(); chunks];
    let mut kernels = vec![[zero; 6]; ns];
    // Harmonic k's weights, lanes `k · chunks ..`.
    let mut weights = vec![ComplexLanes::default(); chunks * nh];
    let mut advance = vec![zero; nh];
    let mut rotation = vec![zero; nh];
    let mut since_anchor = PHASE_ANCHOR;
    let mut since_state_anchor = 0usize;
    let mut d = vec![[zero; 6]; ns];
    let mut t = times.get(0);
    let start = t;
    let start_rotation: Vec<C64> = harmonics.iter().map(|hm| phase(hm.omega, start)).collect();
    let mut anchor_rotation = vec![zero; nh];
    // For a step longer than the cached length by `late`: the phases and the polynomial
    // forcing at its end (zero without one).
    let mut end_rotation = vec![zero; nh];
    let mut polynomial_end = vec![ComplexLanes::default(); chunks];
    // The fastest rate of the modes and the harmonics, 1/s: it bounds `late`'s second order.
    let fastest = lambda
        .iter()
        .map(|l| l.norm())
        .chain(harmonics.iter().map(|hm| hm.omega.abs()))
        .fold(0.0, f64::max);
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
            // two output times): such a step is taken as the cached length and corrected to
            // first order for the difference (see LATE).
            if cached_h.is_none_or(|c| (c - h).abs() > LATE * c.min(1.0 / fastest)) {
                for (i, &lam) in lambda.iter().enumerate() {
                    let ph = phis(lam * h);
                    decay[i / LANES].set(i % LANES, ph[0]);
                    let mut hk = h;
                    for p in 0..6 {
                        // Over a very long step h^{p+1} alone may overflow: such a power's
                        // coefficient is then skipped where it is zero (below).
                        kernels[i][p] = ph[p + 1] * (factorial(p) * hk);
                        hk *= h;
                    }
                    for (k, hm) in harmonics.iter().enumerate() {
                        let w = hm.forcing[i] * harmonic_integral(lam, C64::new(0.0, hm.omega), h);
                        weights[k * chunks + i / LANES].set(i % LANES, w);
                    }
                }
                for (a, hm) in advance.iter_mut().zip(&harmonics) {
                    *a = C64::from_polar(1.0, hm.omega * h);
                }
                cached_h = Some(h);
                since_anchor = PHASE_ANCHOR;
            }
            let late = cached_h.map_or(0.0, |c| h - c);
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
                    *r = phase(hm.omega, t);
                }
                since_anchor = 0;
            }
            if late != 0.0 {
                for ((e, r), a) in end_rotation.iter_mut().zip(&rotation).zip(&advance) {
                    *e = *r * *a;
                }
                if polynomial_forcing {
                    for (i, row) in d.iter().enumerate() {
                        let mut value = zero;
                        let mut sp = 1.0;
                        for coefficient in row {
                            value += *coefficient * sp;
                            sp *= h;
                        }
                        polynomial_end[i / LANES].set(i % LANES, value);
                    }
                }
            }
            // ζ ← e^{λh} ζ + the step's forcing, the products written out as `Complex`'s
            // (re = a.re b.re − a.im b.im, im = a.re b.im + a.im b.re) and each mode's sum in
            // the same order as one mode at a time: the decay, the polynomial terms, the
            // harmonics.
            for (c, z) in z.iter_mut().enumerate() {
                let mut next = decay[c].load(isa).times(isa, z.load(isa));
                if polynomial_forcing {
                    // ∫₀ʰ e^{λ(h−s)} s^p ds = p! h^{p+1} φ_{p+1}(λh); absent powers skipped.
                    let mut lane = next.store(isa);
                    for (l, (d, kernels)) in d
                        .iter()
                        .zip(&kernels)
                        .skip(c * LANES)
                        .take(LANES)
                        .enumerate()
                    {
                        let mut sum = lane.get(l);
                        for (coefficient, kernel) in d.iter().zip(kernels) {
                            if *coefficient != zero {
                                sum += *coefficient * *kernel;
                            }
                        }
                        lane.set(l, sum);
                    }
                    next = lane.load(isa);
                }
                for (k, r) in rotation.iter().enumerate() {
                    next = next.plus_scaled(isa, weights[k * chunks + c].load(isa), *r);
                }
                if late != 0.0 {
                    let other = polynomial_end[c].load(isa);
                    let zd = rate.lane(isa, c, next, other, &end_rotation);
                    next = next.plus_scaled(isa, zd, C64::new(late, 0.0));
                }
                *z = next.store(isa);
            }
            since_state_anchor += 1;
            if !polynomial_forcing && since_state_anchor == STATE_ANCHOR {
                // The state at `end` from the start's in one exact step (see STATE_ANCHOR).
                let tau = end - start;
                for (e, hm) in anchor_rotation.iter_mut().zip(&harmonics) {
                    *e = phase(hm.omega, tau);
                }
                for (i, (&lam, &z0)) in lambda.iter().zip(&folded).enumerate() {
                    let e_lambda = (lam * tau).exp();
                    let mut zi = e_lambda * z0;
                    for ((hm, r0), e_mu) in
                        harmonics.iter().zip(&start_rotation).zip(&anchor_rotation)
                    {
                        let mu = C64::new(0.0, hm.omega);
                        zi += hm.forcing[i]
                            * harmonic_integral_given(lam, mu, tau, e_lambda, *e_mu)
                            * r0;
                    }
                    z[i / LANES].set(i % LANES, zi);
                }
                since_state_anchor = 0;
            }
            if late == 0.0 {
                for (r, a) in rotation.iter_mut().zip(&advance) {
                    *r *= *a;
                }
            } else {
                // The phases at the cached length's end, advanced by `late` to first order.
                for ((r, e), hm) in rotation.iter_mut().zip(&end_rotation).zip(&harmonics) {
                    *r = *e + *e * C64::new(0.0, hm.omega * late);
                }
            }
            since_anchor += 1;
            steps += 1;
            t = end;
        }
        t = target;
        let point = match &mut outputs {
            Outputs::Samples(r, motion) => {
                r.at(
                    isa,
                    &mut motion.sample,
                    target,
                    &z,
                    &rate,
                    &h_modal,
                    &polynomial,
                    inputs,
                    &harmonics,
                    &rotation,
                );
                if !motion.at(isa, &z, &r.zd) {
                    return Err(SimulationError::Diverged { t: target });
                }
                Point::Sample {
                    state: &motion.sample,
                    qdd: &motion.qdd,
                }
            }
            Outputs::State(state) => Point::State {
                t: target,
                y: state
                    .at(&z)
                    .ok_or(SimulationError::Diverged { t: target })?,
            },
        };
        output(&point, sink)?;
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
                Exact {
                    ss: &ss,
                    modal: &modal,
                    modes,
                    scale: &[1.0; 6],
                    plain_form: Some(3),
                    inputs: &inputs,
                    y0: &y0,
                    times: &times,
                    progress: &mut |_| {},
                    sink: &mut |p| {
                        match p {
                            Point::State { y, .. } => out.extend_from_slice(y),
                            Point::Sample { state, qdd } => {
                                out.extend(state.q.iter().chain(&state.qd).chain(*qdd));
                            }
                        }
                        Ok(())
                    },
                },
                crate::lanes::Portable,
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
        assert!(x.len() == 9 * times.len() - 3 && scale > 0.01);
    }

    /// The whole samples of a form `[q; q̇]` against the state's projection of the same run:
    /// a chain of 11 masses (two blocks of rows, the second partial: three chunks of four),
    /// dampers between neighbours and, at every third mass, to ground (not proportional to the
    /// springs: the modes are complex and coupled), under a sine on the first mass and a
    /// constant load on the last. q and q̇ are the same bit for bit (the same sums in the same
    /// order); q̈ is the state equation's `A x + G w + g₀` at each sample, to rounding
    /// (measured: 1.1e-14 of the largest q̈). Both run on the widest vector unit and on
    /// arrays, with the same results bit for bit.
    #[test]
    fn whole_samples_match_the_state_and_its_equation() {
        use crate::analysis::signals::Sine;
        let n = 11;
        let mut a = DMatrix::zeros(2 * n, 2 * n);
        for i in 0..n {
            a[(i, n + i)] = 1.0;
            // Springs of 100 N/m and dampers of 0.3 N s/m between neighbours (and to ground
            // at the first mass), masses of 1 kg.
            for (j, w) in [(i, 2.0), (i.wrapping_sub(1), -1.0), (i + 1, -1.0)] {
                if j < n {
                    let w = if i == n - 1 && j == i { 1.0 } else { w };
                    a[(n + i, j)] = -100.0 * w;
                    a[(n + i, n + j)] = -0.3 * w;
                }
            }
            if i % 3 == 0 {
                a[(n + i, n + i)] -= 0.5;
            }
        }
        let mut g = DMatrix::zeros(2 * n, 3);
        g[(n, 0)] = 1.0;
        let mut g0 = DVector::zeros(2 * n);
        g0[2 * n - 1] = 0.2;
        let ss = StateSpace {
            a: a.clone(),
            g: g.clone(),
            g0: g0.clone(),
        };
        let modal = Modal::new(&a, MAX_CONDITION).unwrap();
        let modes = stepped_modes(&modal);
        let inputs = [Signal::Sines(vec![Sine {
            amplitude: 1.5,
            frequency_hz: 2.3,
            phase_rad: 0.2,
        }])];
        let times = OutputTimes::new(3.0, 0.01).unwrap();
        let y0: Vec<f64> = (0..2 * n).map(|i| 0.01 * (i as f64 - 7.0)).collect();
        let record = |plain_form: Option<usize>, widest: bool| {
            let mut out: Vec<(Vec<f64>, Vec<f64>, [f64; 3])> = Vec::new();
            let exact = Exact {
                ss: &ss,
                modal: &modal,
                modes: &modes,
                scale: &vec![1.0; 2 * n],
                plain_form,
                inputs: &inputs,
                y0: &y0,
                times: &times,
                progress: &mut |_| {},
                sink: &mut |p| {
                    out.push(match p {
                        Point::State { y, .. } => (y.to_vec(), Vec::new(), [0.0; 3]),
                        Point::Sample { state, qdd } => (
                            state.q.iter().chain(&state.qd).copied().collect(),
                            qdd.to_vec(),
                            [state.u[0], state.ud[0], state.udd[0]],
                        ),
                    });
                    Ok(())
                },
            };
            if widest {
                run_widest(exact)
            } else {
                run(exact, crate::lanes::Portable)
            }
            .unwrap();
            out
        };
        let (whole, state) = (record(Some(n), true), record(None, true));
        assert!(whole == record(Some(n), false) && state == record(None, false));
        assert_eq!(whole.len(), times.len());
        let (mut worst, mut largest) = (0.0f64, 0.0f64);
        for (i, ((y, qdd, w), (x, ..))) in whole.iter().zip(&state).enumerate().skip(1) {
            assert_eq!(y, x, "sample {i}");
            let w = DVector::from_column_slice(w);
            let xdot = &a * DVector::from_column_slice(y) + &g * w + &g0;
            for (got, want) in qdd.iter().zip(xdot.rows(n, n).iter()) {
                worst = worst.max((got - want).abs());
                largest = largest.max(want.abs());
            }
        }
        assert!(
            largest > 0.1 && worst <= 1e-12 * largest,
            "{worst:e} of {largest:e}"
        );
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
