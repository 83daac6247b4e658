//! The first-order form of a model under input signals, in one of three shapes:
//!
//! - every coordinate massive, no constraints: `y = [q; q̇]`, `ẏ = [q̇; M⁻¹ f]`, with the exact
//!   Jacobian `[[0, I], [−M⁻¹K, −M⁻¹C]]` from the generated linearisation;
//! - massless coordinates z: `y = [q; q̇_r]`, the velocities of z solved from their equations
//!   at every evaluation, `ẏ = [q̇; M_rr⁻¹ f_r]`, with the exact Jacobian of `state_space`;
//! - constraints: `y = [q; q̇]`, `ẏ = [q̇; q̈]` with q̈ from the KKT system, the state projected
//!   back onto the constraints after every accepted step, and a finite-difference Jacobian.

use std::cell::{Cell, RefCell};

use nalgebra::DMatrix;

use super::Statistics;
use crate::analysis::constraints::{Dynamics, MasslessSolver, Projector};
use crate::analysis::dynamic::{DynModel, DynState};
use crate::analysis::signals::Signal;
use crate::analysis::state_space::{FormError, first_order_form};
use crate::model::ModelError;

/// Which first-order form a model takes.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub(crate) enum Shape {
    /// `y = [q; q̇]`.
    Plain,
    /// `y = [q; q̇_r]`.
    Massless,
    /// `y = [q; q̇]` on the constraints.
    Constrained,
}

/// A constant mass matrix, factored once.
enum MassFactor {
    /// The reciprocals of a diagonal M's entries.
    Diagonal(Vec<f64>),
    /// `M = L D Lᵀ`.
    Ldlt(crate::spd::Ldlt),
}

impl MassFactor {
    /// The factor of M at `s` (a model whose M is constant: any state gives the same).
    fn of(model: &dyn DynModel, s: &DynState) -> Result<MassFactor, ModelError> {
        let n = model.dof();
        let mut m = DMatrix::zeros(n, n);
        let mut f = nalgebra::DVector::zeros(n);
        model.mass_and_forcing(s, &mut m, &mut f)?;
        // Both checks solve one right-hand side on the way (M⁻¹ f, not needed here).
        if model.structure().diagonal_mass {
            // The checks of the division by a diagonal M: each entry positive and finite (the
            // others are zero by the model's structure).
            if !crate::spd::diagonal_solve_in(|i| m[(i, i)], f.as_mut_slice()) {
                return Err(ModelError::MassNotPositiveDefinite { t: s.t });
            }
            Ok(MassFactor::Diagonal(
                m.diagonal().iter().map(|v| 1.0 / v).collect(),
            ))
        } else {
            let mut factors = crate::spd::Ldlt::with_size(n);
            factors.factor_mass(&m, f.as_mut_slice(), s.t)?;
            Ok(MassFactor::Ldlt(factors))
        }
    }

    /// `x ← M⁻¹ x`.
    fn solve(&self, x: &mut [f64]) {
        match self {
            MassFactor::Diagonal(inv) => x.iter_mut().zip(inv).for_each(|(v, d)| *v *= d),
            MassFactor::Ldlt(factors) => factors.solve(x),
        }
    }
}

/// A model driven by one signal per input, as a first-order system.
pub(crate) struct FirstOrder<'a> {
    model: &'a dyn DynModel,
    inputs: &'a [Signal],
    n: usize,
    shape: Shape,
    /// The massive coordinates (all of them unless massless ones exist).
    massive: Vec<usize>,
    /// The state being evaluated, reused between calls; for a massless model it keeps the
    /// last velocities of z, the next Newton solve's starting point.
    scratch: RefCell<DynState>,
    dynamics: RefCell<Dynamics>,
    projector: RefCell<Projector>,
    massless: RefCell<MasslessSolver>,
    multipliers: RefCell<Vec<f64>>,
    /// The accelerations of the last evaluation (a buffer, so that no call allocates).
    qdd: RefCell<Vec<f64>>,
    /// M factored at the first evaluation, when the model's structure says that M is
    /// constant (every later right-hand side needs only the forcing and a solve).
    mass: RefCell<Option<MassFactor>>,
    rhs_count: Cell<usize>,
    jac_count: Cell<usize>,
    /// Largest |φ| met by [`FirstOrder::project`].
    drift: Cell<f64>,
}

impl<'a> FirstOrder<'a> {
    pub(crate) fn new(model: &'a dyn DynModel, inputs: &'a [Signal]) -> Self {
        let n = model.dof();
        let shape = if model.constraint_count() > 0 {
            Shape::Constrained
        } else if !model.massless().is_empty() {
            Shape::Massless
        } else {
            Shape::Plain
        };
        let massive = (0..n).filter(|i| !model.massless().contains(i)).collect();
        FirstOrder {
            model,
            inputs,
            n,
            shape,
            massive,
            scratch: RefCell::new(DynState::zeros(n, inputs.len())),
            dynamics: RefCell::new(Dynamics::new(model)),
            projector: RefCell::new(Projector::new(model)),
            massless: RefCell::new(MasslessSolver::new(model)),
            multipliers: RefCell::new(vec![0.0; model.constraint_count()]),
            qdd: RefCell::new(vec![0.0; n]),
            mass: RefCell::new(None),
            rhs_count: Cell::new(0),
            jac_count: Cell::new(0),
            drift: Cell::new(0.0),
        }
    }

    /// Number of coordinates.
    pub(crate) fn dof(&self) -> usize {
        self.n
    }

    /// The form's shape.
    pub(crate) fn shape(&self) -> Shape {
        self.shape
    }

    /// The model.
    pub(crate) fn model(&self) -> &'a dyn DynModel {
        self.model
    }

    /// The input signals.
    pub(crate) fn inputs(&self) -> &'a [Signal] {
        self.inputs
    }

    /// Length of y.
    pub(crate) fn len(&self) -> usize {
        self.n + self.massive.len()
    }

    /// y of a mechanical state.
    pub(crate) fn pack(&self, q: &[f64], qd: &[f64]) -> Vec<f64> {
        let mut y = q.to_vec();
        y.extend(self.massive.iter().map(|&i| qd[i]));
        y
    }

    /// Writes the mechanical state at `(t, y)` into `s` (for a massless model solving the
    /// velocities of z, from those `s` holds).
    pub(crate) fn fill(&self, t: f64, y: &[f64], s: &mut DynState) -> Result<(), ModelError> {
        self.place(t, y, s);
        for (k, sig) in self.inputs.iter().enumerate() {
            let [u, ud, udd] = sig.eval(t);
            s.u[k] = u;
            s.ud[k] = ud;
            s.udd[k] = udd;
        }
        if self.shape == Shape::Massless {
            self.massless.borrow_mut().solve(self.model, s)?;
        }
        Ok(())
    }

    /// `ẏ` at `(t, y)`, written to `dy`.
    pub(crate) fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) -> Result<(), ModelError> {
        self.rhs_count.set(self.rhs_count.get() + 1);
        let n = self.n;
        let mut s = self.scratch.borrow_mut();
        self.fill(t, y, &mut s)?;
        let mut qdd = self.qdd.borrow_mut();
        match self.shape {
            Shape::Plain => self.plain_accelerations(&s, &mut qdd)?,
            Shape::Massless | Shape::Constrained => {
                let mut lambda = self.multipliers.borrow_mut();
                self.dynamics
                    .borrow_mut()
                    .solve(self.model, &s, &mut qdd, &mut lambda)?
            }
        }
        dy[..n].copy_from_slice(&s.qd);
        for (d, &i) in dy[n..].iter_mut().zip(&self.massive) {
            *d = qdd[i];
        }
        crate::model::finite_forcing(dy, t)
    }

    /// q̈ of a model without constraints and massless coordinates: with M factored once
    /// when it is constant, so that each call evaluates the forcing alone.
    fn plain_accelerations(&self, s: &DynState, qdd: &mut [f64]) -> Result<(), ModelError> {
        if !self.model.structure().constant_mass {
            return self.model.accelerations(s, qdd);
        }
        let mut factor = self.mass.borrow_mut();
        let factor = match &mut *factor {
            Some(f) => f,
            empty => empty.insert(MassFactor::of(self.model, s)?),
        };
        self.model.forcing(s, qdd)?;
        factor.solve(qdd);
        Ok(())
    }

    /// The Jacobian `∂ẏ/∂y` at `(t, y)`: exact from the linearisation (it keeps the
    /// `(∂M/∂q) q̈` term), or by central differences for a constrained model.
    pub(crate) fn jacobian(&self, t: f64, y: &[f64]) -> Result<DMatrix<f64>, ModelError> {
        self.jac_count.set(self.jac_count.get() + 1);
        if self.shape == Shape::Constrained {
            return self.difference_jacobian(t, y);
        }
        let n = self.n;
        let (s, qdd) = {
            let mut s = self.scratch.borrow_mut();
            self.fill(t, y, &mut s)?;
            let mut qdd = vec![0.0; n];
            if self.shape == Shape::Plain {
                self.model.accelerations(&s, &mut qdd)?;
            } else {
                self.dynamics
                    .borrow_mut()
                    .solve(self.model, &s, &mut qdd, &mut [])?;
            }
            (s.clone(), qdd)
        };
        let lin = self.model.linearize(&s, &qdd)?;
        match first_order_form(&lin, &DMatrix::zeros(n, 0)) {
            Ok(form) => Ok(form.a),
            Err(FormError::MassNotPositiveDefinite) => {
                Err(ModelError::MassNotPositiveDefinite { t })
            }
            Err(FormError::MasslessUndamped) => Err(ModelError::MasslessUndetermined {
                t,
                block: "damping",
            }),
        }
    }

    /// Central differences of the right-hand side, column by column.
    fn difference_jacobian(&self, t: f64, y: &[f64]) -> Result<DMatrix<f64>, ModelError> {
        let len = self.len();
        let mut j = DMatrix::zeros(len, len);
        let (mut plus, mut minus) = (vec![0.0; len], vec![0.0; len]);
        let mut x = y.to_vec();
        for c in 0..len {
            let h = f64::EPSILON.cbrt() * y[c].abs().max(1e-3);
            x[c] = y[c] + h;
            self.rhs(t, &x, &mut plus)?;
            x[c] = y[c] - h;
            self.rhs(t, &x, &mut minus)?;
            x[c] = y[c];
            for r in 0..len {
                j[(r, c)] = (plus[r] - minus[r]) / (2.0 * h);
            }
        }
        Ok(j)
    }

    /// Moves `y` back onto the constraints (after an accepted step), returning the largest
    /// |φ| it had. Other shapes are left alone.
    pub(crate) fn project(&self, t: f64, y: &mut [f64]) -> Result<f64, ModelError> {
        if self.shape != Shape::Constrained {
            return Ok(0.0);
        }
        let n = self.n;
        let mut s = self.scratch.borrow_mut();
        self.fill(t, y, &mut s)?;
        let p = self
            .projector
            .borrow_mut()
            .project(self.model, &mut s)
            .map_err(|e| match e {
                crate::analysis::ProjectionError::Model(m) => m,
                crate::analysis::ProjectionError::NoConvergence { residual, .. } => {
                    ModelError::ConstraintDrift { t, residual }
                }
            })?;
        y[..n].copy_from_slice(&s.q);
        y[n..].copy_from_slice(&s.qd);
        self.drift.set(self.drift.get().max(p.residual_before));
        Ok(p.residual_before)
    }

    /// The largest |φ| any projection met.
    pub(crate) fn drift(&self) -> f64 {
        self.drift.get()
    }

    /// The mechanical state, accelerations and multipliers at `(t, y)`, for output: a
    /// constrained state is projected first. Returns the largest |φ| before that projection.
    pub(crate) fn sample(
        &self,
        t: f64,
        y: &[f64],
        s: &mut DynState,
        qdd: &mut [f64],
        lambda: &mut [f64],
    ) -> Result<f64, ModelError> {
        let mut drift = 0.0;
        let mut projected;
        let mut y = y;
        if self.shape == Shape::Constrained {
            projected = y.to_vec();
            drift = self.project(t, &mut projected)?;
            y = &projected;
        }
        {
            // Start z's Newton solve where the integration's is.
            let scratch = self.scratch.borrow();
            s.qd.clone_from(&scratch.qd);
        }
        self.fill(t, y, s)?;
        match self.shape {
            Shape::Plain => self.plain_accelerations(s, qdd)?,
            Shape::Massless | Shape::Constrained => self
                .dynamics
                .borrow_mut()
                .solve(self.model, s, qdd, lambda)?,
        }
        Ok(drift)
    }

    /// Time, coordinates and the massive coordinates' velocities at `(t, y)` into `s`.
    fn place(&self, t: f64, y: &[f64], s: &mut DynState) {
        let n = self.n;
        s.t = t;
        s.q.copy_from_slice(&y[..n]);
        if self.massive.len() == n {
            // Every coordinate massive (the usual case): one copy instead of a scatter.
            s.qd.copy_from_slice(&y[n..]);
        } else {
            for (&i, v) in self.massive.iter().zip(&y[n..]) {
                s.qd[i] = *v;
            }
        }
    }

    /// Work counted so far (steps not included).
    pub(crate) fn counts(&self) -> Statistics {
        Statistics {
            rhs_evaluations: self.rhs_count.get(),
            jacobian_evaluations: self.jac_count.get(),
            steps: 0,
        }
    }
}
