//! A model's linearisation differentiated at run time from the tapes of its equations, for
//! models too large for a symbolic one (see [`SYMBOLIC_LINEARIZATION_LIMIT`]).
//!
//! With the residual `r = M q̈ − f` of the equations, `C = ∂r/∂q̇`, `K = ∂r/∂q` and
//! `B = −∂r/∂(u, u̇, ü)`, where `∂(M q̈)ᵢ = Σⱼ ∂Mᵢⱼ q̈ⱼ` at the given q̈; the input forces'
//! blocks are the derivatives of F_u. One forward-mode pass over the joint tape of M and f
//! (see [`TapeRef::derivatives`]) gives every derivative of M and f along q, q̇, u, u̇ and ü,
//! and one over F_u's tape those along q̈ too: the same quantities as the symbolic blocks, to
//! rounding, in the same layout.

use super::lowered::{LINEARIZATION_BLOCKS, block_shape, upper_index};
use crate::symbolic::{SymbolKind, TapeRef};

/// Largest joint tape of M and f (instructions) whose model gets a symbolic linearisation,
/// derived and compiled with the model, unless the attribute says otherwise
/// ([`LinearizationMethod`]). Beyond it the linearisation is differentiated from that tape at
/// run time ([`Differentiated`]): the symbolic Jacobians of a large model make a tape about
/// three times the size of M and f's (9 745 against 3 128 instructions for a 16-link pendulum
/// chain), half of the model's compile time, while a run-time linearisation is needed once per
/// operating point. Every model of the catalogue stays below it, the three-dimensional knee
/// (2 130 instructions) included, whose equilibrium paths linearise it at every pose.
pub const SYMBOLIC_LINEARIZATION_LIMIT: usize = 2500;

/// How a model's linearisation is computed: chosen by `#[lagrangian(linearize = …)]` (in a
/// crate or in a model file), [`Auto`](LinearizationMethod::Auto) unless the attribute says
/// otherwise.
#[derive(Clone, Copy, PartialEq, Eq, Debug, Default)]
pub enum LinearizationMethod {
    /// [`Symbolic`](Self::Symbolic) up to [`SYMBOLIC_LINEARIZATION_LIMIT`] instructions of M
    /// and f, [`Forward`](Self::Forward) beyond.
    #[default]
    Auto,
    /// The Jacobians derived symbolically and compiled with the model: the fastest at run time
    /// (3.75 µs for a 16-link pendulum chain), the slowest to compile.
    Symbolic,
    /// Forward-mode differentiation of the tape of M and f at each call ([`Differentiated`]):
    /// no tape of the Jacobians to build, emit or compile (their expressions are still derived
    /// with the equations, which is cheap), at about 12 times the symbolic form's run time
    /// (44.5 µs for that chain).
    Forward,
}

impl LinearizationMethod {
    /// Whether a model whose joint tape of M and f has `instructions` instructions gets the
    /// symbolic linearisation.
    pub fn is_symbolic(self, instructions: usize) -> bool {
        match self {
            LinearizationMethod::Auto => instructions <= SYMBOLIC_LINEARIZATION_LIMIT,
            LinearizationMethod::Symbolic => true,
            LinearizationMethod::Forward => false,
        }
    }
}

/// The values of a model's symbols at a state, by their kind: parameters, the state's
/// coordinates, velocities and inputs with their rates, the accelerations q̈ and the
/// multipliers λ (either may be empty when a tape does not read them: they read as zero).
#[derive(Clone, Copy, Debug)]
pub struct SymbolValues<'a> {
    /// The parameters, flattened.
    pub params: &'a [f64],
    /// Time, s.
    pub t: f64,
    /// Coordinates q.
    pub q: &'a [f64],
    /// Velocities q̇.
    pub qd: &'a [f64],
    /// Accelerations q̈ (or empty).
    pub qdd: &'a [f64],
    /// Inputs u.
    pub u: &'a [f64],
    /// Input rates u̇.
    pub ud: &'a [f64],
    /// Input accelerations ü.
    pub udd: &'a [f64],
    /// Lagrange multipliers λ (or empty).
    pub lambda: &'a [f64],
}

impl SymbolValues<'_> {
    /// The value of a symbol of kind `kind` (NaN for a free symbol, which no model's tape
    /// loads).
    pub fn of(&self, kind: SymbolKind) -> f64 {
        let at = |v: &[f64], i: usize| v.get(i).copied().unwrap_or(0.0);
        match kind {
            SymbolKind::Param(i) => at(self.params, i),
            SymbolKind::Coord { index, order: 0 } => at(self.q, index),
            SymbolKind::Coord { index, order: 1 } => at(self.qd, index),
            SymbolKind::Coord { index, .. } => at(self.qdd, index),
            SymbolKind::Input { index, order: 0 } => at(self.u, index),
            SymbolKind::Input { index, order: 1 } => at(self.ud, index),
            SymbolKind::Input { index, .. } => at(self.udd, index),
            SymbolKind::Time => self.t,
            SymbolKind::Multiplier(k) => at(self.lambda, k),
            SymbolKind::Free => f64::NAN,
        }
    }
}

/// What a model's linearisation is differentiated from at run time (see the module
/// documentation): the joint tape of M's upper triangle and f, the tape of the input forces
/// F_u, and the kind of each symbol the two load (indexed by [`Sym::index`]).
///
/// [`Sym::index`]: crate::symbolic::Sym::index
#[derive(Clone, Copy, Debug)]
pub struct Differentiated<'a> {
    /// Number of coordinates.
    pub n: usize,
    /// Number of inputs.
    pub nu: usize,
    /// M's upper triangle row by row, then f.
    pub mass_and_forcing: TapeRef<'a>,
    /// F_u (reads q̈).
    pub input_forces: TapeRef<'a>,
    /// The kind of every symbol, by index.
    pub kinds: &'a [SymbolKind],
}

impl Differentiated<'_> {
    /// The linearisation at `at` (whose q̈ is the accelerations it is taken with), laid out as
    /// the symbolic linearisation's outputs: M's upper triangle row by row, then the blocks of
    /// [`LINEARIZATION_BLOCKS`], each row by row.
    pub fn linearization(&self, at: &SymbolValues<'_>) -> Vec<f64> {
        let (n, nu) = (self.n, self.nu);
        let upper = n * (n + 1) / 2;
        // Directions of M and f: q, q̇, u, u̇, ü; of F_u also q̈, after q̇.
        let direction = |kind: SymbolKind, with_qdd: bool| {
            let after_qd = if with_qdd { 3 * n } else { 2 * n };
            match kind {
                SymbolKind::Coord { index, order } if order < 2 => Some(order as usize * n + index),
                SymbolKind::Coord { index, order: 2 } if with_qdd => Some(2 * n + index),
                SymbolKind::Input { index, order } if order < 3 => {
                    Some(after_qd + order as usize * nu + index)
                }
                _ => None,
            }
        };
        let load = |with_qdd: bool| {
            move |s: crate::symbolic::Sym| {
                let kind = self.kinds[s.index()];
                (at.of(kind), direction(kind, with_qdd))
            }
        };
        let mf = self
            .mass_and_forcing
            .derivatives(&load(false), 2 * n + 3 * nu);
        let fu = self.input_forces.derivatives(&load(true), 3 * n + 3 * nu);

        // ∂r/∂x for every direction x of M and f, row by row.
        let dirs = mf.directions;
        let mut residual = vec![0.0; n * dirs];
        for (i, row) in residual.chunks_exact_mut(dirs.max(1)).enumerate() {
            for j in 0..n {
                let qdd = at.of(SymbolKind::Coord { index: j, order: 2 });
                if qdd != 0.0 {
                    for (r, g) in row.iter_mut().zip(mf.gradient(upper_index(n, i, j))) {
                        *r += g * qdd;
                    }
                }
            }
            for (r, g) in row.iter_mut().zip(mf.gradient(upper + i)) {
                *r -= g;
            }
        }
        let mut out = Vec::with_capacity(upper + LINEARIZATION_BLOCKS.len() * (n + nu).pow(2));
        out.extend_from_slice(&mf.values[..upper]);
        // Each block's rows are a range of columns of ∂r (row stride `dirs`) or of ∂F_u.
        let (r, f) = ((&residual[..], dirs), (&fu.gradients[..], fu.directions));
        let (u0, f_u0) = (2 * n, 3 * n);
        for (name, rows, cols) in LINEARIZATION_BLOCKS {
            let (rows, cols) = block_shape(n, nu, rows, cols);
            let ((grads, stride), from, sign) = match name {
                "c" => (r, n, 1.0),
                "k" => (r, 0, 1.0),
                "b_u" => (r, u0, -1.0),
                "b_ud" => (r, u0 + nu, -1.0),
                "b_udd" => (r, u0 + 2 * nu, -1.0),
                "f_q" => (f, 0, 1.0),
                "f_qd" => (f, n, 1.0),
                "f_qdd" => (f, 2 * n, 1.0),
                "f_u" => (f, f_u0, 1.0),
                "f_ud" => (f, f_u0 + nu, 1.0),
                "f_udd" => (f, f_u0 + 2 * nu, 1.0),
                other => unreachable!("a linearisation block `{other}` without a rule"),
            };
            for i in 0..rows {
                out.extend(grads[i * stride + from..][..cols].iter().map(|g| sign * g));
            }
        }
        out
    }
}
