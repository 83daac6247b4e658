//! Models whose size is known only at run time: the object-safe [`DynModel`] every analysis
//! works on, the state it is evaluated at, and [`Erased`], which makes any compiled
//! [`Lagrangian`] model one.

use nalgebra::{DMatrix, DVector, SVector};

use crate::equations::EquationText;
use crate::model::{
    ConstraintForceJacobians, ConstraintValues, Lagrangian, LinearSystem, ModelError, OutputValues,
    ParamField, State, Structure,
};

/// A state given as slices, for models whose size is known only at run time.
#[derive(Clone, PartialEq, Debug, Default)]
pub struct DynState {
    /// Time, s.
    pub t: f64,
    /// Coordinates.
    pub q: Vec<f64>,
    /// Velocities.
    pub qd: Vec<f64>,
    /// Inputs.
    pub u: Vec<f64>,
    /// Input rates.
    pub ud: Vec<f64>,
    /// Input accelerations.
    pub udd: Vec<f64>,
}

impl DynState {
    /// At rest at `q` with `inputs` inputs all zero, time 0.
    pub fn at_rest(q: &[f64], inputs: usize) -> DynState {
        DynState {
            t: 0.0,
            q: q.to_vec(),
            qd: vec![0.0; q.len()],
            u: vec![0.0; inputs],
            ud: vec![0.0; inputs],
            udd: vec![0.0; inputs],
        }
    }

    /// All zero for a model of `n` coordinates and `nu` inputs.
    pub fn zeros(n: usize, nu: usize) -> DynState {
        DynState::at_rest(&vec![0.0; n], nu)
    }
}

/// Evaluation of a model at a [`DynState`]: M, f, q̈ and, with constraints, λ and φ.
#[derive(Clone, PartialEq, Debug)]
pub struct DynEvaluation {
    /// Mass matrix.
    pub mass_matrix: DMatrix<f64>,
    /// Forcing.
    pub forcing: DVector<f64>,
    /// Accelerations (of the full equations: the KKT solution with constraints).
    pub accelerations: DVector<f64>,
    /// Multipliers λ (empty without constraints).
    pub multipliers: DVector<f64>,
    /// The constraint residuals φ at the state (empty without constraints).
    pub constraint_residual: DVector<f64>,
}

/// Object-safe view of a model, for code that picks models at run time (the command line,
/// model files) and for every analysis. Wrap a compiled model with [`Erased`].
///
/// Evaluation writes into caller-provided storage, so that a solver's loop allocates nothing.
pub trait DynModel: Send + Sync {
    /// Number of coordinates.
    fn dof(&self) -> usize;
    /// Number of inputs.
    fn input_count(&self) -> usize;
    /// Coordinate names.
    fn coordinates(&self) -> Vec<&str>;
    /// Input names.
    fn inputs(&self) -> Vec<&str>;
    /// Parameter names (flattened).
    fn parameters(&self) -> Vec<&str>;
    /// The fields of `Params`.
    fn parameter_fields(&self) -> &[ParamField];
    /// The fields of `Coords`, with their units.
    fn coordinate_fields(&self) -> &[ParamField];
    /// The fields of `Inputs`, with their units.
    fn input_fields(&self) -> &[ParamField];
    /// Output names (flattened).
    fn outputs(&self) -> Vec<&str>;
    /// The fields of `Outputs`, with their units.
    fn output_fields(&self) -> &[ParamField];
    /// The outputs y, ẏ, ÿ at `s` with accelerations `qdd`.
    fn output_values(
        &self,
        s: &DynState,
        qdd: &[f64],
        out: &mut OutputValues,
    ) -> Result<(), ModelError>;
    /// `∂y/∂q` (n_y × N) and `∂y/∂u` (n_y × NU) at `s`.
    fn output_jacobians(
        &self,
        s: &DynState,
        jac_q: &mut DMatrix<f64>,
        jac_u: &mut DMatrix<f64>,
    ) -> Result<(), ModelError>;
    /// Parameter values.
    fn parameter_values(&self) -> Vec<f64>;
    /// Replaces the parameter values.
    fn set_parameter_values(&mut self, values: &[f64]) -> Result<(), ModelError>;
    /// Equations as text.
    fn equations(&self) -> &EquationText;
    /// What the equations' form allows an analysis to assume.
    fn structure(&self) -> Structure;
    /// Where the static-equilibrium search starts.
    fn rest_guess(&self) -> Vec<f64>;
    /// Number of holonomic constraints K.
    fn constraint_count(&self) -> usize;
    /// The coordinates without inertia, ascending.
    fn massless(&self) -> &[usize];
    /// φ, Φ_q, Φ_u, ν and γ at `s` (storage from [`ConstraintValues::zeros`]).
    fn constraints(&self, s: &DynState, out: &mut ConstraintValues) -> Result<(), ModelError>;
    /// The derivatives of the constraint forces at multipliers `lambda`.
    fn constraint_force_jacobians(
        &self,
        s: &DynState,
        lambda: &[f64],
        out: &mut ConstraintForceJacobians,
    ) -> Result<(), ModelError>;
    /// M and f at `s` (`m` is N × N, `f` has N entries).
    fn mass_and_forcing(
        &self,
        s: &DynState,
        m: &mut DMatrix<f64>,
        f: &mut DVector<f64>,
    ) -> Result<(), ModelError>;
    /// f at `s` alone.
    fn forcing(&self, s: &DynState, f: &mut [f64]) -> Result<(), ModelError>;
    /// q̈ at `s`: of `M q̈ = f`, or of the full equations of a model with constraints or
    /// massless coordinates (see [`crate::analysis::accelerations`], which gives λ as well).
    fn accelerations(&self, s: &DynState, qdd: &mut [f64]) -> Result<(), ModelError>;
    /// The forces driving the inputs at `s` with accelerations `qdd` (with constraints, less
    /// `Φ_uᵀλ` at the multipliers that balance the equations at `(s, qdd)`).
    fn input_forces(&self, s: &DynState, qdd: &[f64], out: &mut [f64]) -> Result<(), ModelError>;
    /// Linearisation about `s` with accelerations `qdd`; for a constrained model with the
    /// constraint forces' derivatives and Φ_q, Φ_u (see
    /// [`linearize_with`](crate::analysis::linearize_with)).
    fn linearize(&self, s: &DynState, qdd: &[f64]) -> Result<LinearSystem, ModelError>;
    /// A copy of the model (for parallel studies).
    fn boxed_clone(&self) -> Box<dyn DynModel>;
}

impl dyn DynModel + '_ {
    /// M, f, q̈, λ and φ at a state (see [`crate::analysis::accelerations`]).
    pub fn evaluate(&self, s: &DynState) -> Result<DynEvaluation, ModelError> {
        let (n, k) = (self.dof(), self.constraint_count());
        let mut m = DMatrix::zeros(n, n);
        let mut f = DVector::zeros(n);
        self.mass_and_forcing(s, &mut m, &mut f)?;
        let a = super::constraints::accelerations(self, s)?;
        let mut values = ConstraintValues::zeros(k, n, self.input_count());
        self.constraints(s, &mut values)?;
        Ok(DynEvaluation {
            mass_matrix: m,
            forcing: f,
            accelerations: DVector::from_vec(a.qdd),
            multipliers: DVector::from_vec(a.multipliers),
            constraint_residual: values.phi,
        })
    }
}

/// Wraps a [`Lagrangian`] model as a [`DynModel`].
#[derive(Clone, Copy, Debug)]
pub struct Erased<M, const N: usize, const NU: usize>(pub M);

fn fixed<const K: usize>(v: &[f64], what: &'static str) -> Result<SVector<f64, K>, ModelError> {
    if v.len() != K {
        return Err(ModelError::WrongLength {
            what,
            expected: K,
            got: v.len(),
        });
    }
    Ok(SVector::from_column_slice(v))
}

/// Copies `src` into `dst`, an error naming `what` when their lengths differ.
pub(crate) fn copy_out(src: &[f64], dst: &mut [f64], what: &'static str) -> Result<(), ModelError> {
    if dst.len() != src.len() {
        return Err(ModelError::WrongLength {
            what,
            expected: src.len(),
            got: dst.len(),
        });
    }
    dst.copy_from_slice(src);
    Ok(())
}

impl<M: Lagrangian<N, NU>, const N: usize, const NU: usize> Erased<M, N, NU> {
    /// Wraps `model` (its sizes are inferred from its [`Lagrangian`] implementation).
    pub fn new(model: M) -> Self {
        Erased(model)
    }

    /// The static state of a run-time one.
    pub fn state(&self, s: &DynState) -> Result<State<N, NU>, ModelError> {
        Ok(State::<N, NU> {
            t: s.t,
            q: fixed(&s.q, "the coordinates")?,
            qd: fixed(&s.qd, "the velocities")?,
            u: fixed(&s.u, "the inputs")?,
            ud: fixed(&s.ud, "the input rates")?,
            udd: fixed(&s.udd, "the input accelerations")?,
        })
    }
}

impl<M, const N: usize, const NU: usize> DynModel for Erased<M, N, NU>
where
    M: Lagrangian<N, NU> + Clone + Send + Sync + 'static,
{
    fn dof(&self) -> usize {
        N
    }
    fn input_count(&self) -> usize {
        NU
    }
    fn coordinates(&self) -> Vec<&str> {
        M::COORDINATES.to_vec()
    }
    fn inputs(&self) -> Vec<&str> {
        M::INPUTS.to_vec()
    }
    fn parameters(&self) -> Vec<&str> {
        M::PARAMETERS.to_vec()
    }
    fn parameter_fields(&self) -> &[ParamField] {
        M::PARAMETER_FIELDS
    }
    fn coordinate_fields(&self) -> &[ParamField] {
        M::COORDINATE_FIELDS
    }
    fn input_fields(&self) -> &[ParamField] {
        M::INPUT_FIELDS
    }
    fn outputs(&self) -> Vec<&str> {
        M::OUTPUTS.to_vec()
    }
    fn output_fields(&self) -> &[ParamField] {
        M::OUTPUT_FIELDS
    }
    fn output_values(
        &self,
        s: &DynState,
        qdd: &[f64],
        out: &mut OutputValues,
    ) -> Result<(), ModelError> {
        let st = self.state(s)?;
        let a = fixed(qdd, "the accelerations")?;
        self.0.outputs(&st, &a, out)
    }
    fn output_jacobians(
        &self,
        s: &DynState,
        jac_q: &mut DMatrix<f64>,
        jac_u: &mut DMatrix<f64>,
    ) -> Result<(), ModelError> {
        let st = self.state(s)?;
        self.0.output_jacobians(&st, jac_q, jac_u)
    }
    fn parameter_values(&self) -> Vec<f64> {
        self.0.parameter_values()
    }
    fn set_parameter_values(&mut self, values: &[f64]) -> Result<(), ModelError> {
        self.0.set_parameter_values(values)
    }
    fn equations(&self) -> &EquationText {
        self.0.equations()
    }
    fn structure(&self) -> Structure {
        M::STRUCTURE
    }
    fn rest_guess(&self) -> Vec<f64> {
        self.0.rest_guess().iter().copied().collect()
    }
    fn constraint_count(&self) -> usize {
        M::CONSTRAINT_COUNT
    }
    fn massless(&self) -> &[usize] {
        M::MASSLESS
    }
    fn constraints(&self, s: &DynState, out: &mut ConstraintValues) -> Result<(), ModelError> {
        let st = self.state(s)?;
        self.0.constraints(&st, out)
    }
    fn constraint_force_jacobians(
        &self,
        s: &DynState,
        lambda: &[f64],
        out: &mut ConstraintForceJacobians,
    ) -> Result<(), ModelError> {
        let st = self.state(s)?;
        self.0.constraint_force_jacobians(&st, lambda, out)
    }
    fn mass_and_forcing(
        &self,
        s: &DynState,
        m: &mut DMatrix<f64>,
        f: &mut DVector<f64>,
    ) -> Result<(), ModelError> {
        let st = self.state(s)?;
        let (ms, fs) = self.0.mass_and_forcing(&st);
        if m.shape() != (N, N) {
            *m = DMatrix::zeros(N, N);
        }
        m.copy_from_slice(ms.as_slice());
        copy_out(fs.as_slice(), f.as_mut_slice(), "the forcing")
    }
    fn forcing(&self, s: &DynState, f: &mut [f64]) -> Result<(), ModelError> {
        let st = self.state(s)?;
        copy_out(self.0.forcing(&st).as_slice(), f, "the forcing")
    }
    fn accelerations(&self, s: &DynState, qdd: &mut [f64]) -> Result<(), ModelError> {
        if M::CONSTRAINT_COUNT > 0 || !M::MASSLESS.is_empty() {
            let a = super::constraints::accelerations(self, s)?;
            return copy_out(&a.qdd, qdd, "the accelerations");
        }
        let st = self.state(s)?;
        copy_out(
            self.0.accelerations(&st)?.as_slice(),
            qdd,
            "the accelerations",
        )
    }
    fn input_forces(&self, s: &DynState, qdd: &[f64], out: &mut [f64]) -> Result<(), ModelError> {
        let st = self.state(s)?;
        let a = fixed(qdd, "the accelerations")?;
        copy_out(
            self.0.input_forces(&st, &a).as_slice(),
            out,
            "the input forces",
        )?;
        super::constraints::subtract_input_reactions(self, s, qdd, out)
    }
    fn linearize(&self, s: &DynState, qdd: &[f64]) -> Result<LinearSystem, ModelError> {
        let st = self.state(s)?;
        let a = fixed(qdd, "the accelerations")?;
        let lin = self.0.linearize(&st, &a).to_dynamic();
        super::constraints::linearize_with(self, s, qdd, lin)
    }
    fn boxed_clone(&self) -> Box<dyn DynModel> {
        Box::new(self.clone())
    }
}
