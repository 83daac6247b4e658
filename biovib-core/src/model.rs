//! The interface every compiled model implements, the state it is evaluated at and its
//! linearisation. What is computed from a model lives in [`crate::analysis`]; the trait's
//! provided methods for constrained and massless models call into it.

use std::borrow::Cow;

use nalgebra::allocator::Allocator;
use nalgebra::{Const, DMatrix, DVector, DefaultAllocator, Dim, Dyn, OMatrix, SMatrix, SVector};

use crate::equations::EquationText;
use crate::lanes::{Isa, LANES, LaneKernel, run_widest};

/// Where a model is evaluated: time, coordinates, velocities and the inputs with their first
/// two derivatives. SI units throughout (m or rad, m/s or rad/s, …, s).
#[derive(Clone, Copy, PartialEq, Debug)]
pub struct State<const N: usize, const NU: usize> {
    /// Time t, s.
    pub t: f64,
    /// Generalised coordinates q.
    pub q: SVector<f64, N>,
    /// Generalised velocities q̇.
    pub qd: SVector<f64, N>,
    /// Inputs u.
    pub u: SVector<f64, NU>,
    /// Input rates u̇.
    pub ud: SVector<f64, NU>,
    /// Input accelerations ü.
    pub udd: SVector<f64, NU>,
}

impl<const N: usize, const NU: usize> Default for State<N, NU> {
    fn default() -> Self {
        State {
            t: 0.0,
            q: SVector::zeros(),
            qd: SVector::zeros(),
            u: SVector::zeros(),
            ud: SVector::zeros(),
            udd: SVector::zeros(),
        }
    }
}

impl<const N: usize, const NU: usize> State<N, NU> {
    /// At rest at `q`, time 0, inputs 0.
    pub fn at_rest(q: [f64; N]) -> Self {
        State {
            q: SVector::from(q),
            ..Default::default()
        }
    }

    /// With positions and velocities, time 0, inputs 0.
    pub fn new(q: [f64; N], qd: [f64; N]) -> Self {
        State {
            q: SVector::from(q),
            qd: SVector::from(qd),
            ..Default::default()
        }
    }
}

/// The storage a [`LinearSystem`] of `N` coordinates and `U` inputs needs: nalgebra's
/// allocator for every block. Implemented for every allocator that has them (static sizes and
/// [`Dyn`] alike); write `where DefaultAllocator: LinearAlloc<N, U>` in generic code.
pub trait LinearAlloc<N: Dim, U: Dim>:
    Allocator<N, N> + Allocator<N, U> + Allocator<U, N> + Allocator<U, U> + Allocator<N> + Allocator<U>
{
}

impl<N: Dim, U: Dim, A> LinearAlloc<N, U> for A where
    A: Allocator<N, N>
        + Allocator<N, U>
        + Allocator<U, N>
        + Allocator<U, U>
        + Allocator<N>
        + Allocator<U>
{
}

/// A linearisation `M δq̈ + C δq̇ + K δq = B_u δu + B_u̇ δu̇ + B_ü δü` about a state, with the
/// linearised input forces `δF_u = F_q δq + F_q̇ δq̇ + F_q̈ δq̈ + F_u δu + F_u̇ δu̇ + F_ü δü`.
///
/// `N` is the number of coordinates and `U` of inputs: static sizes for a compiled model
/// ([`Linearization`]), [`Dyn`] where the size is known only at run time. Units follow the
/// coordinates and inputs (kg, N·s/m, N/m for displacements; kg·m², N·m·s/rad, N·m/rad for
/// angles).
#[derive(Clone, PartialEq, Debug)]
pub struct LinearSystem<N: Dim = Dyn, U: Dim = Dyn>
where
    DefaultAllocator: LinearAlloc<N, U>,
{
    /// Mass matrix M.
    pub m: OMatrix<f64, N, N>,
    /// Damping matrix C = ∂(M q̈ − f)/∂q̇.
    pub c: OMatrix<f64, N, N>,
    /// Stiffness matrix K = ∂(M q̈ − f)/∂q (at the given q̈).
    pub k: OMatrix<f64, N, N>,
    /// Input matrix of u.
    pub b_u: OMatrix<f64, N, U>,
    /// Input matrix of u̇.
    pub b_ud: OMatrix<f64, N, U>,
    /// Input matrix of ü.
    pub b_udd: OMatrix<f64, N, U>,
    /// ∂F_u/∂q of the input forces (U × N).
    pub f_q: OMatrix<f64, U, N>,
    /// ∂F_u/∂q̇.
    pub f_qd: OMatrix<f64, U, N>,
    /// ∂F_u/∂q̈.
    pub f_qdd: OMatrix<f64, U, N>,
    /// ∂F_u/∂u (U × U).
    pub f_u: OMatrix<f64, U, U>,
    /// ∂F_u/∂u̇.
    pub f_ud: OMatrix<f64, U, U>,
    /// ∂F_u/∂ü.
    pub f_udd: OMatrix<f64, U, U>,
    /// Φ_q, the constraints' Jacobian (K × N; no rows for a model without constraints, and
    /// for the Lagrangian part alone that [`Lagrangian::linearize`] returns). With constraints,
    /// `K`, `B_u`, `F_q` and `F_u` include the derivatives of the constraint forces at the
    /// multipliers of the state, and the linearised constraints `Φ_q δq + Φ_u δu = 0` complete
    /// the equations `M δq̈ + C δq̇ + K δq = B δu + Φ_qᵀ δλ` (the inputs feel `−Φ_uᵀ δλ` more).
    pub phi_q: DMatrix<f64>,
    /// Φ_u = ∂φ/∂u (K × U).
    pub phi_u: DMatrix<f64>,
}

/// The linearisation of a compiled model, in static sizes.
pub type Linearization<const N: usize, const NU: usize> = LinearSystem<Const<N>, Const<NU>>;

impl<N: Dim, U: Dim> LinearSystem<N, U>
where
    DefaultAllocator: LinearAlloc<N, U>,
{
    /// A system of zero matrices with `n` coordinates and `nu` inputs.
    pub fn zeros_generic(n: N, nu: U) -> Self {
        LinearSystem {
            m: OMatrix::zeros_generic(n, n),
            c: OMatrix::zeros_generic(n, n),
            k: OMatrix::zeros_generic(n, n),
            b_u: OMatrix::zeros_generic(n, nu),
            b_ud: OMatrix::zeros_generic(n, nu),
            b_udd: OMatrix::zeros_generic(n, nu),
            f_q: OMatrix::zeros_generic(nu, n),
            f_qd: OMatrix::zeros_generic(nu, n),
            f_qdd: OMatrix::zeros_generic(nu, n),
            f_u: OMatrix::zeros_generic(nu, nu),
            f_ud: OMatrix::zeros_generic(nu, nu),
            f_udd: OMatrix::zeros_generic(nu, nu),
            phi_q: DMatrix::zeros(0, n.value()),
            phi_u: DMatrix::zeros(0, nu.value()),
        }
    }

    /// The system from its values laid out as a model's linearisation tape computes them
    /// (see [`Lowered`](crate::lagrange::Lowered)): M's upper triangle row by row, then C, K,
    /// B_u, B_u̇, B_ü, F_q, F_q̇, F_q̈, F_u, F_u̇ and F_ü, each row by row; without constraints.
    ///
    /// # Panics
    ///
    /// If `values` is shorter than that layout (`n(n+1)/2 + 2n² + 6n·nu + 3nu²` values).
    pub fn from_layout(n: N, nu: U, values: &[f64]) -> Self {
        let (nn, nuu) = (n.value(), nu.value());
        let upper = nn * (nn + 1) / 2;
        let m =
            OMatrix::from_fn_generic(n, n, |i, j| values[crate::lagrange::upper_index(nn, i, j)]);
        let mut at = upper;
        let mut block = |rows: usize, cols: usize| {
            let from = at;
            at += rows * cols;
            move |i: usize, j: usize| values[from + i * cols + j]
        };
        LinearSystem {
            m,
            c: OMatrix::from_fn_generic(n, n, block(nn, nn)),
            k: OMatrix::from_fn_generic(n, n, block(nn, nn)),
            b_u: OMatrix::from_fn_generic(n, nu, block(nn, nuu)),
            b_ud: OMatrix::from_fn_generic(n, nu, block(nn, nuu)),
            b_udd: OMatrix::from_fn_generic(n, nu, block(nn, nuu)),
            f_q: OMatrix::from_fn_generic(nu, n, block(nuu, nn)),
            f_qd: OMatrix::from_fn_generic(nu, n, block(nuu, nn)),
            f_qdd: OMatrix::from_fn_generic(nu, n, block(nuu, nn)),
            f_u: OMatrix::from_fn_generic(nu, nu, block(nuu, nuu)),
            f_ud: OMatrix::from_fn_generic(nu, nu, block(nuu, nuu)),
            f_udd: OMatrix::from_fn_generic(nu, nu, block(nuu, nuu)),
            phi_q: DMatrix::zeros(0, nn),
            phi_u: DMatrix::zeros(0, nuu),
        }
    }

    /// Number of constraints.
    pub fn constraint_count(&self) -> usize {
        self.phi_q.nrows()
    }

    /// Number of coordinates.
    pub fn dof(&self) -> usize {
        self.m.nrows()
    }

    /// Number of inputs.
    pub fn input_count(&self) -> usize {
        self.b_u.ncols()
    }

    /// The same system in run-time sizes.
    pub fn to_dynamic(&self) -> LinearSystem {
        let d = |m: &dyn DynCopy| m.dynamic();
        LinearSystem::<Dyn, Dyn> {
            m: d(&self.m),
            c: d(&self.c),
            k: d(&self.k),
            b_u: d(&self.b_u),
            b_ud: d(&self.b_ud),
            b_udd: d(&self.b_udd),
            f_q: d(&self.f_q),
            f_qd: d(&self.f_qd),
            f_qdd: d(&self.f_qdd),
            f_u: d(&self.f_u),
            f_ud: d(&self.f_ud),
            f_udd: d(&self.f_udd),
            phi_q: self.phi_q.clone(),
            phi_u: self.phi_u.clone(),
        }
    }
}

/// Copies a matrix of any storage into run-time sizes.
trait DynCopy {
    fn dynamic(&self) -> OMatrix<f64, Dyn, Dyn>;
}

impl<R: Dim, C: Dim> DynCopy for OMatrix<f64, R, C>
where
    DefaultAllocator: Allocator<R, C>,
{
    fn dynamic(&self) -> OMatrix<f64, Dyn, Dyn> {
        OMatrix::<f64, Dyn, Dyn>::from_column_slice(self.nrows(), self.ncols(), self.as_slice())
    }
}

/// Errors of model evaluation.
#[derive(Clone, PartialEq, Debug, thiserror::Error)]
pub enum ModelError {
    /// The mass matrix is not symmetric positive definite (or has non-finite entries), so
    /// M q̈ = f cannot be solved.
    #[error("the mass matrix is not positive definite at t = {t:?} s (check masses and inertias)")]
    MassNotPositiveDefinite {
        /// Time of the state, s.
        t: f64,
    },
    /// The forcing has a non-finite entry.
    #[error("the forcing is not finite at t = {t:?} s (component {index})")]
    NonFiniteForcing {
        /// Time of the state, s.
        t: f64,
        /// Component.
        index: usize,
    },
    /// The constraints' Jacobian Φ_q has lost rank: the constraints are dependent (or
    /// the mechanism is at a singular configuration), so the multipliers are not determined.
    #[error(
        "the constraints are dependent at t = {t:?} s, q = {q:?}: their Jacobian has rank \
         {rank}, not {count}"
    )]
    DependentConstraints {
        /// Time of the state, s.
        t: f64,
        /// The coordinates of the state.
        q: Vec<f64>,
        /// Numerical rank of Φ_q.
        rank: usize,
        /// Number of constraints.
        count: usize,
    },
    /// The massless coordinates' own equations cannot be solved for their velocities (or
    /// positions): the block of the damping (or stiffness) matrix on them is singular.
    #[error(
        "the massless coordinates are not determined at t = {t:?} s: the {block} matrix on them \
         is singular"
    )]
    MasslessUndetermined {
        /// Time of the state, s.
        t: f64,
        /// `"damping"` or `"stiffness"`.
        block: &'static str,
    },
    /// A state drifted off the constraints could not be brought back.
    #[error(
        "the state could not be brought back onto the constraints at t = {t:?} s (largest \
         residual {residual:.3e}): a singular configuration of the mechanism?"
    )]
    ConstraintDrift {
        /// Time, s.
        t: f64,
        /// Largest |φ| reached.
        residual: f64,
    },
    /// A value vector has the wrong length.
    #[error("expected {expected} values for {what}, got {got}")]
    WrongLength {
        /// What the values are.
        what: &'static str,
        /// How many the model has.
        expected: usize,
        /// How many were given.
        got: usize,
    },
}

/// The constraints of a model evaluated at a state: `φ`, `Φ_q`, `Φ_u`, and the right-hand
/// sides `ν` of `Φ_q q̇ = ν` and `γ` of `Φ_q q̈ = γ` (see [`crate::lagrange`]). Units follow
/// the residuals (m or rad) per coordinate and input unit, per second and per second squared.
#[derive(Clone, PartialEq, Debug)]
pub struct ConstraintValues {
    /// Residuals φ (K).
    pub phi: DVector<f64>,
    /// Φ_q = ∂φ/∂q (K × N).
    pub jac_q: DMatrix<f64>,
    /// Φ_u = ∂φ/∂u (K × NU).
    pub jac_u: DMatrix<f64>,
    /// ν = −(Φ_u u̇ + ∂φ/∂t) (K).
    pub rate: DVector<f64>,
    /// γ = −φ̈ at q̈ = 0 (K).
    pub gamma: DVector<f64>,
}

impl ConstraintValues {
    /// Storage for `k` constraints on `n` coordinates and `nu` inputs, all zero.
    pub fn zeros(k: usize, n: usize, nu: usize) -> Self {
        ConstraintValues {
            phi: DVector::zeros(k),
            jac_q: DMatrix::zeros(k, n),
            jac_u: DMatrix::zeros(k, nu),
            rate: DVector::zeros(k),
            gamma: DVector::zeros(k),
        }
    }

    /// Checks that the storage fits `k` constraints on `n` coordinates and `nu` inputs.
    pub fn check(&self, k: usize, n: usize, nu: usize) -> Result<(), ModelError> {
        let fits = self.phi.len() == k
            && self.jac_q.shape() == (k, n)
            && self.jac_u.shape() == (k, nu)
            && self.rate.len() == k
            && self.gamma.len() == k;
        if fits {
            Ok(())
        } else {
            Err(ModelError::WrongLength {
                what: "the constraint storage (constraints)",
                expected: k,
                got: self.phi.len(),
            })
        }
    }
}

/// The derivatives of the constraint forces at given multipliers λ: of `Φ_qᵀλ` on the
/// coordinates and of `Φ_uᵀλ` on the inputs.
#[derive(Clone, PartialEq, Debug)]
pub struct ConstraintForceJacobians {
    /// ∂(Φ_qᵀλ)/∂q (N × N).
    pub force_q: DMatrix<f64>,
    /// ∂(Φ_qᵀλ)/∂u (N × NU).
    pub force_u: DMatrix<f64>,
    /// ∂(Φ_uᵀλ)/∂q (NU × N).
    pub input_q: DMatrix<f64>,
    /// ∂(Φ_uᵀλ)/∂u (NU × NU).
    pub input_u: DMatrix<f64>,
}

impl ConstraintForceJacobians {
    /// Storage for `n` coordinates and `nu` inputs, all zero.
    pub fn zeros(n: usize, nu: usize) -> Self {
        ConstraintForceJacobians {
            force_q: DMatrix::zeros(n, n),
            force_u: DMatrix::zeros(n, nu),
            input_q: DMatrix::zeros(nu, n),
            input_u: DMatrix::zeros(nu, nu),
        }
    }

    /// Checks that the storage fits `n` coordinates and `nu` inputs.
    pub fn check(&self, n: usize, nu: usize) -> Result<(), ModelError> {
        let fits = self.force_q.shape() == (n, n)
            && self.force_u.shape() == (n, nu)
            && self.input_q.shape() == (nu, n)
            && self.input_u.shape() == (nu, nu);
        if fits {
            Ok(())
        } else {
            Err(ModelError::WrongLength {
                what: "the constraint-force storage (coordinates)",
                expected: n,
                got: self.force_q.nrows(),
            })
        }
    }
}

/// `NonFiniteForcing` at the first value of `f` that is not finite (a forcing, or what the
/// caller computed from one), at time `t` (s).
pub(crate) fn finite_forcing(f: &[f64], t: f64) -> Result<(), ModelError> {
    match f.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(ModelError::NonFiniteForcing { t, index }),
        None => Ok(()),
    }
}

/// Solves `M x = f` for a symmetric M by LDLᵀ (unrolled for the static size, see the crate's
/// `spd` module), with a typed error when f is not finite or M is not positive definite
/// (or its lower triangle is not finite). Only M's lower triangle is read.
pub fn solve_spd<const N: usize>(
    m: SMatrix<f64, N, N>,
    f: SVector<f64, N>,
    t: f64,
) -> Result<SVector<f64, N>, ModelError> {
    finite_forcing(f.as_slice(), t)?;
    // A non-finite entry of M's lower triangle, the part read, makes a pivot non-finite.
    crate::spd::ldlt_solve(&m, &f).ok_or(ModelError::MassNotPositiveDefinite { t })
}

/// `M⁻¹ f` for a diagonal M (its off-diagonal entries are not read), with the checks of
/// [`solve_spd`].
pub fn solve_diagonal<const N: usize>(
    m: &SMatrix<f64, N, N>,
    mut f: SVector<f64, N>,
    t: f64,
) -> Result<SVector<f64, N>, ModelError> {
    finite_forcing(f.as_slice(), t)?;
    if !crate::spd::diagonal_solve_in(|i| m[(i, i)], f.as_mut_slice()) {
        return Err(ModelError::MassNotPositiveDefinite { t });
    }
    Ok(f)
}

/// What the form of a model's equations lets an analysis assume, read off its derived
/// equations at compile time.
#[derive(Clone, Copy, PartialEq, Eq, Debug, Default)]
pub struct Structure {
    /// M depends on the parameters only (it can be factored once).
    pub constant_mass: bool,
    /// M is diagonal.
    pub diagonal_mass: bool,
    /// M, C, K and the input matrices depend on the parameters only and f has no explicit
    /// time: the equations are linear with constant coefficients (and exactly solvable).
    pub linear: bool,
    /// The forcing switches between branches (a piecewise law such as a tension-only
    /// ligament): its derivatives jump where a branch changes.
    pub piecewise: bool,
}

/// One field of a model struct (`Params`, `Coords`, `Inputs` or `Outputs`).
#[derive(Clone, PartialEq, Eq, Debug)]
pub struct ParamField {
    /// Field name.
    pub name: Cow<'static, str>,
    /// Array length, `None` for a scalar.
    pub len: Option<usize>,
    /// The field's documentation (first paragraph), which ends with its unit (the struct's
    /// unit is appended when the field names none).
    pub doc: Cow<'static, str>,
}

impl ParamField {
    /// The unit at the end of the documentation (`"Segment masses, kg."` → `"kg"`), or `""`.
    pub fn unit(&self) -> &str {
        crate::units::unit_of(&self.doc)
    }
}

/// The unit of each flattened value of `fields` (`x_0`, `x_1`, … share their field's).
pub fn flat_units(fields: &[ParamField]) -> Vec<&str> {
    fields
        .iter()
        .flat_map(|f| std::iter::repeat_n(f.unit(), f.len.unwrap_or(1)))
        .collect()
}

/// The unit of the flattened value `name` of `fields` (`k` of a scalar field, `k_3` of an
/// array field), or `""` when no field has it.
pub fn flat_unit<'a>(fields: &'a [ParamField], name: &str) -> &'a str {
    fields
        .iter()
        .find(|f| match f.len {
            None => f.name == name,
            Some(n) => name
                .strip_prefix(f.name.as_ref())
                .and_then(|rest| rest.strip_prefix('_'))
                .and_then(|i| i.parse::<usize>().ok())
                .is_some_and(|i| i < n),
        })
        .map_or("", ParamField::unit)
}

/// The outputs of a model at a state: y, ẏ and ÿ, one entry per (flattened) output.
#[derive(Clone, PartialEq, Debug, Default)]
pub struct OutputValues {
    /// y.
    pub y: Vec<f64>,
    /// ẏ.
    pub yd: Vec<f64>,
    /// ÿ.
    pub ydd: Vec<f64>,
}

impl OutputValues {
    /// Storage for `ny` outputs, all zero.
    pub fn zeros(ny: usize) -> Self {
        OutputValues {
            y: vec![0.0; ny],
            yd: vec![0.0; ny],
            ydd: vec![0.0; ny],
        }
    }

    /// Checks that the storage fits `ny` outputs.
    pub fn check(&self, ny: usize) -> Result<(), ModelError> {
        if self.y.len() == ny && self.yd.len() == ny && self.ydd.len() == ny {
            Ok(())
        } else {
            Err(ModelError::WrongLength {
                what: "the output storage",
                expected: ny,
                got: self.y.len(),
            })
        }
    }
}

/// A model compiled by `#[lagrangian]`: N coordinates, NU inputs.
///
/// The methods are generated straight-line code (no allocation). `mass_and_forcing` shares
/// every common subexpression between M and f and is what solvers should call.
pub trait Lagrangian<const N: usize, const NU: usize>:
    Sized + Clone + Send + Sync + 'static
{
    /// Coordinate names (array elements as `x_0`, `x_1`, …).
    const COORDINATES: [&'static str; N];
    /// Input names.
    const INPUTS: [&'static str; NU];
    /// Parameter names, flattened like the coordinates.
    const PARAMETERS: &'static [&'static str];
    /// The fields of `Params`, in order (their flattened values are [`Self::PARAMETERS`]).
    const PARAMETER_FIELDS: &'static [ParamField];
    /// The model's documentation (the module's doc comment, Markdown); its first line is the
    /// title.
    const DESCRIPTION: &'static str;
    /// The names of the module's `#[preset]` parameter sets, the default first.
    const PRESETS: &'static [&'static str];
    /// The documentation of each preset (Markdown; its first line is a title), in the order
    /// of [`Self::PRESETS`].
    const PRESET_DOCS: &'static [&'static str];
    /// What the form of the equations allows an analysis to assume.
    const STRUCTURE: Structure;
    /// The fields of `Coords`, with their units.
    const COORDINATE_FIELDS: &'static [ParamField] = &[];
    /// The fields of `Inputs`, with their units.
    const INPUT_FIELDS: &'static [ParamField] = &[];
    /// Output names, flattened like the coordinates.
    const OUTPUTS: &'static [&'static str] = &[];
    /// The fields of `Outputs`, with their units.
    const OUTPUT_FIELDS: &'static [ParamField] = &[];
    /// Number of holonomic constraints K.
    const CONSTRAINT_COUNT: usize = 0;
    /// The coordinates without inertia (zero rows of M), ascending.
    const MASSLESS: &'static [usize] = &[];

    /// The model with the parameters of preset `name` (`None`: no such preset).
    fn with_preset(name: &str) -> Option<Self>;

    /// Parameter values in the order of [`Self::PARAMETERS`].
    fn parameter_values(&self) -> Vec<f64>;

    /// Replaces the parameter values (order of [`Self::PARAMETERS`]).
    fn set_parameter_values(&mut self, values: &[f64]) -> Result<(), ModelError>;

    /// The energies and the derived equations as infix text.
    fn equations(&self) -> &'static EquationText;

    /// Where the static-equilibrium search starts (the module's `rest`, or the origin).
    fn rest_guess(&self) -> SVector<f64, N>;

    /// Mass matrix M(q, u, t).
    fn mass_matrix(&self, s: &State<N, NU>) -> SMatrix<f64, N, N>;

    /// Forcing f with M q̈ = f.
    fn forcing(&self, s: &State<N, NU>) -> SVector<f64, N>;

    /// M and f together, sharing their common subexpressions.
    fn mass_and_forcing(&self, s: &State<N, NU>) -> (SMatrix<f64, N, N>, SVector<f64, N>);

    /// [`mass_and_forcing`](Self::mass_and_forcing) at [`LANES`] states at once, into `out`:
    /// [`mass_and_forcing_lanes_on`](Self::mass_and_forcing_lanes_on) on the widest
    /// instruction set the processor has (see [`run_widest`]).
    fn mass_and_forcing_lanes(
        &self,
        s: &[State<N, NU>; LANES],
        out: &mut [(SMatrix<f64, N, N>, SVector<f64, N>); LANES],
    ) where
        Self: Sized,
    {
        run_widest(Batch {
            model: self,
            states: s,
            out,
        });
    }

    /// M and f at [`LANES`] states on the instruction set `isa`, for callers already running
    /// inside [`run_widest`] (such as [`mass_and_forcing_batch`](Self::mass_and_forcing_batch),
    /// which chooses the instruction set once for all its groups).
    ///
    /// Generated models evaluate their tape on [`Lanes`](crate::lanes::Lanes) of `isa` (SIMD
    /// arithmetic and a vectorised sine and cosine), giving the scalar call's results bit for
    /// bit: the scalar call takes its sines and cosines from the same polynomial
    /// ([`lanes::sin_cos`](crate::lanes::sin_cos)). A tape with comparisons or selections, and
    /// this default, evaluate the states one by one.
    #[inline(always)]
    fn mass_and_forcing_lanes_on<I: Isa>(
        &self,
        _isa: I,
        s: &[State<N, NU>; LANES],
        out: &mut [(SMatrix<f64, N, N>, SVector<f64, N>); LANES],
    ) where
        Self: Sized,
    {
        for (s, out) in s.iter().zip(out) {
            *out = self.mass_and_forcing(s);
        }
    }

    /// M and f at every state of `states`, into `out` of the same length: groups of
    /// [`LANES`] through [`mass_and_forcing_lanes_on`](Self::mass_and_forcing_lanes_on), the
    /// rest one by one, the instruction set chosen once for the whole batch (see
    /// [`run_widest`]). For many states with one set of parameters (ensembles, grids, sampled
    /// trajectories) this is the faster path.
    fn mass_and_forcing_batch(
        &self,
        states: &[State<N, NU>],
        out: &mut [(SMatrix<f64, N, N>, SVector<f64, N>)],
    ) -> Result<(), ModelError>
    where
        Self: Sized,
    {
        if out.len() != states.len() {
            return Err(ModelError::WrongLength {
                what: "the batch's outputs",
                expected: states.len(),
                got: out.len(),
            });
        }
        run_widest(Batch {
            model: self,
            states,
            out,
        });
        Ok(())
    }

    /// Forces driving the inputs, F_u, given the accelerations q̈ at `s`. N for a
    /// displacement input, N·m for a rotation.
    fn input_forces(&self, s: &State<N, NU>, qdd: &SVector<f64, N>) -> SVector<f64, NU>;

    /// Linearisation of the Lagrangian part `M q̈ − f` about `s` with accelerations `qdd` (zero
    /// at an equilibrium); without the constraint forces, which need the multipliers (see
    /// [`DynModel::linearize`](crate::analysis::DynModel::linearize) for the whole).
    fn linearize(&self, s: &State<N, NU>, qdd: &SVector<f64, N>) -> Linearization<N, NU>;

    /// Writes φ, Φ_q, Φ_u, ν and γ at `s` into `out` (sized by
    /// [`ConstraintValues::zeros`]`(K, N, NU)`); generated code, sharing subexpressions.
    fn constraints(&self, s: &State<N, NU>, out: &mut ConstraintValues) -> Result<(), ModelError> {
        let _ = s;
        out.check(0, N, NU)
    }

    /// Writes the outputs y, ẏ, ÿ at `s` with accelerations `qdd` into `out` (sized by
    /// [`OutputValues::zeros`]); generated code, sharing subexpressions.
    fn outputs(
        &self,
        s: &State<N, NU>,
        qdd: &SVector<f64, N>,
        out: &mut OutputValues,
    ) -> Result<(), ModelError> {
        let _ = (s, qdd);
        out.check(0)
    }

    /// Writes `∂y/∂q` (n_y × N) and `∂y/∂u` (n_y × NU) at `s`.
    fn output_jacobians(
        &self,
        s: &State<N, NU>,
        jac_q: &mut DMatrix<f64>,
        jac_u: &mut DMatrix<f64>,
    ) -> Result<(), ModelError> {
        let _ = s;
        if jac_q.shape() == (0, N) && jac_u.shape() == (0, NU) {
            Ok(())
        } else {
            Err(ModelError::WrongLength {
                what: "the output Jacobians (rows)",
                expected: 0,
                got: jac_q.nrows(),
            })
        }
    }

    /// Writes the derivatives of the constraint forces at multipliers `lambda` into `out`.
    fn constraint_force_jacobians(
        &self,
        s: &State<N, NU>,
        lambda: &[f64],
        out: &mut ConstraintForceJacobians,
    ) -> Result<(), ModelError> {
        let _ = (s, lambda);
        out.check(N, NU)
    }

    /// Accelerations q̈: `M⁻¹ f` (a division by the diagonal when the derived M is diagonal,
    /// by LDLᵀ otherwise, see [`solve_spd`]), or for a model with constraints or massless
    /// coordinates the solution of the full equations (see
    /// [`analysis::accelerations`](crate::analysis::accelerations)).
    fn accelerations(&self, s: &State<N, NU>) -> Result<SVector<f64, N>, ModelError> {
        if Self::CONSTRAINT_COUNT == 0 && Self::MASSLESS.is_empty() {
            let (m, f) = self.mass_and_forcing(s);
            return if Self::STRUCTURE.diagonal_mass {
                solve_diagonal(&m, f, s.t)
            } else {
                solve_spd(m, f, s.t)
            };
        }
        let dynamic = crate::analysis::Erased::new(self.clone());
        let a = crate::analysis::accelerations(&dynamic, &dynamic_state(s))?;
        Ok(SVector::from_column_slice(&a.qdd))
    }
}

/// The run-time form of a state.
pub(crate) fn dynamic_state<const N: usize, const NU: usize>(
    s: &State<N, NU>,
) -> crate::analysis::DynState {
    crate::analysis::DynState {
        t: s.t,
        q: s.q.as_slice().to_vec(),
        qd: s.qd.as_slice().to_vec(),
        u: s.u.as_slice().to_vec(),
        ud: s.ud.as_slice().to_vec(),
        udd: s.udd.as_slice().to_vec(),
    }
}

/// M and f at states of one model, groups of [`LANES`] through
/// [`Lagrangian::mass_and_forcing_lanes_on`] and the rest one by one: the kernel of
/// [`Lagrangian::mass_and_forcing_batch`] and of [`Lagrangian::mass_and_forcing_lanes`].
struct Batch<'a, M, const N: usize, const NU: usize> {
    model: &'a M,
    states: &'a [State<N, NU>],
    out: &'a mut [(SMatrix<f64, N, N>, SVector<f64, N>)],
}

impl<M: Lagrangian<N, NU>, const N: usize, const NU: usize> LaneKernel for Batch<'_, M, N, NU> {
    type Output = ();

    #[inline(always)]
    fn run<I: Isa>(self, isa: I) {
        let (groups, rest) = self.states.as_chunks::<LANES>();
        let (out_groups, out_rest) = self.out.as_chunks_mut::<LANES>();
        for (s, out) in groups.iter().zip(out_groups) {
            self.model.mass_and_forcing_lanes_on(isa, s, out);
        }
        for (s, out) in rest.iter().zip(out_rest) {
            *out = self.model.mass_and_forcing(s);
        }
    }
}
