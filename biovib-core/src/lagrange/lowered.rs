//! A derived model lowered into tapes: what the macro emits as Rust and what the interpreter of
//! model files runs. Both read the same [`Lowered`], so what is tested is what is emitted.

use super::differentiated::LinearizationMethod;
use super::{Equations, System};
use crate::symbolic::{Id, Node, Op, SymbolKind, Tape};

/// The tapes of a model. Every tape's loads are the system's symbols.
#[derive(Clone, PartialEq, Debug)]
pub struct Lowered {
    /// Number of coordinates.
    pub n: usize,
    /// Number of inputs.
    pub nu: usize,
    /// Number of constraints.
    pub k: usize,
    /// The coordinates without inertia.
    pub massless: Vec<usize>,
    /// The upper triangle of M, row by row (see [`Lowered::upper_index`]).
    pub mass: Tape,
    /// f.
    pub forcing: Tape,
    /// The upper triangle of M, then f, sharing their subexpressions.
    pub mass_and_forcing: Tape,
    /// F_u (reads q̈).
    pub input_forces: Tape,
    /// The upper triangle of M, then the blocks of [`LINEARIZATION_BLOCKS`], each row by row;
    /// `None` for a model linearised at run time ([`Differentiated`](super::Differentiated);
    /// see [`LinearizationMethod`]).
    pub linearization: Option<Tape>,
    /// Where the equilibrium search starts, per coordinate (reads parameters only).
    pub rest: Tape,
    /// φ, Φ_q, Φ_u (each row by row), ν, γ, sharing their subexpressions (empty without
    /// constraints).
    pub constraints: Tape,
    /// ∂(Φ_qᵀλ)/∂q, ∂(Φ_qᵀλ)/∂u, ∂(Φ_uᵀλ)/∂q, ∂(Φ_uᵀλ)/∂u, each row by row (reads λ).
    pub constraint_forces: Tape,
    /// Number of outputs.
    pub ny: usize,
    /// y, ẏ, ÿ of the outputs (reads q̈ and ü).
    pub outputs: Tape,
    /// ∂y/∂q and ∂y/∂u, row by row.
    pub output_jacobians: Tape,
    /// M depends on the parameters only.
    pub constant_mass: bool,
    /// M is diagonal.
    pub diagonal_mass: bool,
    /// The equations are linear with constant coefficients.
    pub linear: bool,
    /// The forcing switches between branches (a piecewise law, `if` on a value).
    pub piecewise: bool,
}

/// Position of `M[i][j]` (either triangle) in the upper triangle of an `n × n` M, row by row.
pub fn upper_index(n: usize, i: usize, j: usize) -> usize {
    let (a, b) = if i <= j { (i, j) } else { (j, i) };
    // Rows 0..a hold n, n−1, …, n−a+1 entries.
    a * n - a * (a.saturating_sub(1)) / 2 + (b - a)
}

/// The linearisation's blocks after M, in the order of the fields of
/// [`LinearSystem`](crate::model::LinearSystem) (`m` first, then these) with their shapes as
/// (rows, columns) in coordinates `n` and inputs `u`.
pub const LINEARIZATION_BLOCKS: [(&str, char, char); 11] = [
    ("c", 'n', 'n'),
    ("k", 'n', 'n'),
    ("b_u", 'n', 'u'),
    ("b_ud", 'n', 'u'),
    ("b_udd", 'n', 'u'),
    ("f_q", 'u', 'n'),
    ("f_qd", 'u', 'n'),
    ("f_qdd", 'u', 'n'),
    ("f_u", 'u', 'u'),
    ("f_ud", 'u', 'u'),
    ("f_udd", 'u', 'u'),
];

impl Lowered {
    /// Lowers the derived equations of `system` and its rest posture (one expression per
    /// coordinate), with the linearisation `method` chooses.
    pub fn build(
        system: &mut System,
        eq: &Equations,
        rest: &[Id],
        method: LinearizationMethod,
    ) -> Lowered {
        let n = system.dof();
        let nu = system.inputs.len();
        let upper: Vec<Id> = (0..n)
            .flat_map(|i| (i..n).map(move |j| (i, j)))
            .map(|(i, j)| eq.mass[i][j])
            .collect();
        let mut joint = upper.clone();
        joint.extend(&eq.forcing);
        let only_params = |sys: &System, roots: &[Id]| {
            sys.arena
                .free_symbols(roots)
                .into_iter()
                .all(|s| matches!(sys.kind_of(s), SymbolKind::Param(_)))
        };
        let constant_mass = only_params(system, &upper);
        let diagonal_mass = (0..n).all(|i| {
            (i + 1..n).all(
                |j| matches!(system.arena.node(eq.mass[i][j]), Node::Num(v) if v.value() == 0.0),
            )
        });
        // Structure is read off the expanded forms, in which what cancels has cancelled; the
        // coefficients C, K and B matter only when M is constant.
        let a = &mut system.arena;
        let expanded_forcing: Vec<Id> = eq.forcing.iter().map(|&e| a.expand(e)).collect();
        let explicit_time = system
            .arena
            .free_symbols(&expanded_forcing)
            .into_iter()
            .any(|s| system.kind_of(s) == SymbolKind::Time);
        // Constrained models are stepped by the general methods (no exact stepping).
        let linear = constant_mass && !explicit_time && eq.constraint.count() == 0 && {
            let mut coefficients = Vec::new();
            for block in &eq.linearization_blocks()[..5] {
                for &e in block.iter().flatten() {
                    coefficients.push(system.arena.expand(e));
                }
            }
            only_params(system, &coefficients)
        };
        let c = &eq.constraint;
        let mut constraint_roots = c.phi.clone();
        for block in [&c.jac_q, &c.jac_u] {
            constraint_roots.extend(block.iter().flatten());
        }
        constraint_roots.extend(&c.rate);
        constraint_roots.extend(&c.gamma);
        let mut force_roots = Vec::new();
        for block in [&c.force_q, &c.force_u, &c.input_q, &c.input_u] {
            force_roots.extend(block.iter().flatten());
        }
        let o = &eq.output;
        let mut output_roots = o.y.clone();
        output_roots.extend(&o.yd);
        output_roots.extend(&o.ydd);
        let mut output_jacobian_roots: Vec<Id> = o.jac_q.iter().flatten().copied().collect();
        output_jacobian_roots.extend(o.jac_u.iter().flatten());
        let a = &mut system.arena;
        let forcing = Tape::build(a, &eq.forcing);
        let mass_and_forcing = Tape::build(a, &joint);
        let linearization = method.is_symbolic(mass_and_forcing.ops.len()).then(|| {
            let mut lin = upper.clone();
            for block in eq.linearization_blocks() {
                lin.extend(block.iter().flatten());
            }
            Tape::build(a, &lin)
        });
        let piecewise = forcing.ops.iter().any(|op| matches!(op, Op::Select(..)));
        Lowered {
            n,
            nu,
            ny: o.count(),
            outputs: Tape::build(a, &output_roots),
            output_jacobians: Tape::build(a, &output_jacobian_roots),
            k: c.count(),
            massless: eq.massless.clone(),
            constraints: Tape::build(a, &constraint_roots),
            constraint_forces: Tape::build(a, &force_roots),
            mass: Tape::build(a, &upper),
            forcing,
            mass_and_forcing,
            input_forces: Tape::build(a, &eq.input_forces),
            linearization,
            rest: Tape::build(a, rest),
            constant_mass,
            diagonal_mass,
            linear,
            piecewise,
        }
    }

    /// Number of entries of M's upper triangle.
    pub fn upper_len(&self) -> usize {
        self.n * (self.n + 1) / 2
    }

    /// Position of `M[i][j]` (either triangle) in the upper-triangle outputs.
    pub fn upper_index(&self, i: usize, j: usize) -> usize {
        upper_index(self.n, i, j)
    }

    /// The rows and columns of a linearisation block shape.
    pub fn shape(&self, rows: char, cols: char) -> (usize, usize) {
        block_shape(self.n, self.nu, rows, cols)
    }
}

/// The rows and columns of a linearisation block shape (see [`LINEARIZATION_BLOCKS`]) with `n`
/// coordinates and `nu` inputs.
pub fn block_shape(n: usize, nu: usize, rows: char, cols: char) -> (usize, usize) {
    let size = |c: char| if c == 'n' { n } else { nu };
    (size(rows), size(cols))
}

#[cfg(test)]
mod tests {
    #[test]
    fn upper_triangle_positions() {
        for n in 1..6 {
            let l = super::Lowered {
                n,
                nu: 0,
                k: 0,
                massless: Vec::new(),
                constraints: Default::default(),
                constraint_forces: Default::default(),
                ny: 0,
                outputs: Default::default(),
                output_jacobians: Default::default(),
                mass: Default::default(),
                forcing: Default::default(),
                mass_and_forcing: Default::default(),
                input_forces: Default::default(),
                linearization: Default::default(),
                rest: Default::default(),
                constant_mass: true,
                diagonal_mass: true,
                linear: true,
                piecewise: false,
            };
            let mut k = 0;
            for i in 0..n {
                for j in i..n {
                    assert_eq!(l.upper_index(i, j), k);
                    assert_eq!(l.upper_index(j, i), k);
                    k += 1;
                }
            }
            assert_eq!(k, l.upper_len());
        }
    }
}
