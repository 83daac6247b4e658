//! The full equations of models with holonomic constraints or massless coordinates.
//!
//! **Constraints.** `M q̈ = f + Φ_qᵀ λ`, `Φ_q q̈ = γ` is solved as it stands (no stabilisation
//! terms), through the LDLᵀ factors of M and of the Schur complement `S = Φ_q M⁻¹ Φ_qᵀ`
//! (the crate's own, [`crate::spd`], kept in storage allocated once per integration):
//! `S λ = γ − Φ_q M⁻¹ f`, `q̈ = M⁻¹ (f + Φ_qᵀ λ)`. A Schur complement that is singular means
//! dependent constraints (or a singular configuration of the mechanism): a typed error with the
//! numerical rank of Φ_q.
//!
//! Consistent initial conditions ([`project`]) are the nearest ones in the metric of the
//! kinetic energy: Newton steps `δq = −M⁻¹Φ_qᵀ S⁻¹ φ` onto `φ = 0`, then the velocity correction
//! `δq̇ = −M⁻¹Φ_qᵀ S⁻¹ (Φ_q q̇ − ν)`. With as many constraints as coordinates the same steps are
//! Newton's method on the square system.
//!
//! **Massless coordinates** z (the others r) have zero rows of M. Their own equations
//! `f_z(q, q̇, u, u̇, ü, t) = 0` hold at every instant and, with a damper on each (the block
//! `C_zz` of the damping matrix regular), fix their velocities: `q̇_z` is found by Newton's
//! method with the Jacobian `−∂f_z/∂q̇_z = C_zz`. The massive coordinates then follow
//! `M_rr q̈_r = f_r`. The accelerations of z come from differentiating `f_z = 0` in time.

use nalgebra::{DMatrix, DVector};

use super::dynamic::{DynModel, DynState};
use crate::model::{ConstraintForceJacobians, ConstraintValues, LinearSystem, ModelError};
use crate::spd::Ldlt;

/// Accelerations and multipliers at a state.
#[derive(Clone, PartialEq, Debug)]
pub struct Accelerations {
    /// q̈ (coordinate units per s²).
    pub qdd: Vec<f64>,
    /// λ, one per constraint (N for a constraint on a position in m, N·m for an angle).
    pub multipliers: Vec<f64>,
}

/// q̈ and λ at `s`: the solution of the KKT system for a constrained model, of the split
/// system for one with massless coordinates, of `M q̈ = f` otherwise.
pub fn accelerations<M: DynModel + ?Sized>(
    model: &M,
    s: &DynState,
) -> Result<Accelerations, ModelError> {
    let mut d = Dynamics::new(model);
    let mut out = Accelerations {
        qdd: vec![0.0; model.dof()],
        multipliers: vec![0.0; model.constraint_count()],
    };
    d.solve(model, s, &mut out.qdd, &mut out.multipliers)?;
    Ok(out)
}

/// Storage for evaluating a constrained model's full equations repeatedly without allocating
/// (a model with massless coordinates still allocates per call, in its own path).
pub(crate) struct Dynamics {
    m: DMatrix<f64>,
    f: DVector<f64>,
    values: ConstraintValues,
    /// The factors of M (N × N).
    mass: Ldlt,
    /// M⁻¹Φ_qᵀ (N × K).
    y: DMatrix<f64>,
    /// Φ_q M⁻¹ Φ_qᵀ (K × K), its lower triangle (the part the factorisation reads).
    schur: DMatrix<f64>,
    /// Its factors.
    schur_factors: Ldlt,
    /// A right-hand side of the Schur complement's system (K).
    rhs: DVector<f64>,
    /// A step of the coordinates, or scratch (N).
    step: DVector<f64>,
}

impl Dynamics {
    pub(crate) fn new<M: DynModel + ?Sized>(model: &M) -> Self {
        let (n, nu, k) = (model.dof(), model.input_count(), model.constraint_count());
        Dynamics {
            m: DMatrix::zeros(n, n),
            f: DVector::zeros(n),
            values: ConstraintValues::zeros(k, n, nu),
            mass: Ldlt::with_size(n),
            y: DMatrix::zeros(n, k),
            schur: DMatrix::zeros(k, k),
            schur_factors: Ldlt::with_size(k),
            rhs: DVector::zeros(k),
            step: DVector::zeros(n),
        }
    }

    /// q̈ into `qdd` and λ into `lambda` at `s` (on an error, their contents are unspecified).
    pub(crate) fn solve<M: DynModel + ?Sized>(
        &mut self,
        model: &M,
        s: &DynState,
        qdd: &mut [f64],
        lambda: &mut [f64],
    ) -> Result<(), ModelError> {
        let (n, k) = (model.dof(), model.constraint_count());
        for (what, expected, got) in [
            ("the accelerations", n, qdd.len()),
            ("the multipliers", k, lambda.len()),
        ] {
            if expected != got {
                return Err(ModelError::WrongLength {
                    what,
                    expected,
                    got,
                });
            }
        }
        model.mass_and_forcing(s, &mut self.m, &mut self.f)?;
        crate::model::finite_forcing(self.f.as_slice(), s.t)?;
        if !model.massless().is_empty() {
            return massless_accelerations(model, s, &self.m, &self.f, qdd);
        }
        // a₀ = M⁻¹ f, in qdd.
        qdd.copy_from_slice(self.f.as_slice());
        self.mass.factor_mass(&self.m, qdd, s.t)?;
        if k == 0 {
            return Ok(());
        }
        model.constraints(s, &mut self.values)?;
        // λ = S⁻¹ (γ − Φ_q a₀), then q̈ = a₀ + Y λ.
        let a0 = nalgebra::DVectorView::from_slice(qdd, n);
        self.rhs.copy_from(&self.values.gamma);
        self.rhs.gemv(-1.0, &self.values.jac_q, &a0, 1.0);
        self.schur_solve(s)?;
        lambda.copy_from_slice(self.rhs.as_slice());
        let mut q2 = nalgebra::DVectorViewMut::from_slice(qdd, n);
        q2.gemv(
            1.0,
            &self.y,
            &nalgebra::DVectorView::from_slice(lambda, k),
            1.0,
        );
        if let Some(index) = qdd.iter().chain(lambda.iter()).position(|v| !v.is_finite()) {
            return Err(ModelError::NonFiniteForcing { t: s.t, index });
        }
        Ok(())
    }

    /// Forms `Y = M⁻¹Φ_qᵀ` (M factored) and `S = Φ_q Y` from the current constraint values,
    /// factors S and solves `rhs ← S⁻¹ rhs`; [`ModelError::DependentConstraints`] when S is
    /// singular.
    fn schur_solve(&mut self, s: &DynState) -> Result<(), ModelError> {
        let jac = &self.values.jac_q;
        self.y.tr_copy_from(jac);
        for mut column in self.y.column_iter_mut() {
            self.mass.solve(column.as_mut_slice());
        }
        // The lower triangle of S = Φ_q Y, by hand: nalgebra's dynamic gemm allocates a
        // packing buffer at these sizes, and would compute the upper triangle too.
        let (k, n) = jac.shape();
        for j in 0..k {
            for i in j..k {
                self.schur[(i, j)] = (0..n).map(|c| jac[(i, c)] * self.y[(c, j)]).sum();
            }
        }
        schur_factor(
            &mut self.schur_factors,
            &self.schur,
            jac,
            s,
            self.rhs.as_mut_slice(),
        )
    }

    /// `step = Y S⁻¹ r` for a residual r of the constraints in `rhs`, at the current
    /// constraint values (M factored): the step of the coordinates that removes r, nearest in
    /// the kinetic-energy metric.
    fn correct(&mut self, s: &DynState) -> Result<(), ModelError> {
        self.schur_solve(s)?;
        self.step.gemv(1.0, &self.y, &self.rhs, 0.0);
        Ok(())
    }
}

/// Relative size of a pivot of the Schur complement below which the constraints count as
/// dependent: their Jacobian's condition number is then beyond 10⁶ (the pivots are squares).
const DEPENDENT_PIVOT: f64 = 1e-12;

/// Factors `S = Φ_q M⁻¹ Φ_qᵀ` into `factors` and solves `x ← S⁻¹ x` on the way, or reports
/// the rank of Φ_q when S is (nearly) singular.
fn schur_factor(
    factors: &mut Ldlt,
    schur: &DMatrix<f64>,
    jac: &DMatrix<f64>,
    s: &DynState,
    x: &mut [f64],
) -> Result<(), ModelError> {
    let scale = (0..schur.nrows())
        .map(|i| schur[(i, i)])
        .fold(0.0f64, f64::max);
    let dependent = || ModelError::DependentConstraints {
        t: s.t,
        q: s.q.clone(),
        rank: rank(jac),
        count: jac.nrows(),
    };
    if !(scale > 0.0 && scale.is_finite()) {
        return Err(dependent());
    }
    if !factors.factor_solve(schur, x) || factors.smallest_pivot() < DEPENDENT_PIVOT * scale {
        return Err(dependent());
    }
    Ok(())
}

/// Numerical rank of a matrix: its singular values above 10⁻⁹ of the largest.
pub fn rank(a: &DMatrix<f64>) -> usize {
    if a.is_empty() {
        return 0;
    }
    let sv = a.clone().svd(false, false).singular_values;
    let largest = sv.iter().copied().fold(0.0f64, f64::max);
    sv.iter().filter(|&&v| v > 1e-9 * largest).count()
}

/// An orthonormal basis of the null space of `a` (K × N of rank K): N × (N − K), from the
/// SVD of `a`.
pub fn null_space(a: &DMatrix<f64>) -> DMatrix<f64> {
    let (k, n) = a.shape();
    if k == 0 {
        return DMatrix::identity(n, n);
    }
    // The SVD of the N × N matrix [a; 0] gives every right singular vector.
    let mut padded = DMatrix::zeros(n.max(k), n);
    padded.rows_mut(0, k).copy_from(a);
    let svd = padded.svd(false, true);
    let v_t = svd.v_t.expect("asked for V");
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&i, &j| svd.singular_values[j].total_cmp(&svd.singular_values[i]));
    let free = n.saturating_sub(k);
    DMatrix::from_fn(n, free, |row, col| v_t[(order[k + col], row)])
}

/// How far [`project`] moved a state onto the constraints.
#[derive(Clone, Copy, PartialEq, Debug, Default)]
pub struct Projection {
    /// Largest |φ| before, in the constraints' units.
    pub residual_before: f64,
    /// Largest |φ| after.
    pub residual_after: f64,
    /// Largest change of a coordinate.
    pub moved_q: f64,
    /// Largest change of a velocity.
    pub moved_qd: f64,
}

/// Why a state could not be made consistent with the constraints.
#[derive(Clone, PartialEq, Debug, thiserror::Error)]
pub enum ProjectionError {
    /// Newton's method did not reach the constraints.
    #[error(
        "cannot satisfy the constraints from this state: after {iterations} Newton steps the \
         largest residual is {residual:.3e} (start closer to a configuration that satisfies them)"
    )]
    NoConvergence {
        /// Steps taken.
        iterations: usize,
        /// Largest |φ| reached.
        residual: f64,
    },
    /// The model could not be evaluated.
    #[error(transparent)]
    Model(#[from] ModelError),
}

/// Most Newton steps of a projection.
pub const PROJECTION_STEPS: usize = 50;

/// The residual a projection reaches: round-off of the terms φ sums, for a model whose
/// lengths are of order `scale`.
fn projection_tolerance(scale: f64) -> f64 {
    1e-14 * scale.max(1.0)
}

/// The state nearest to `s` (in the kinetic-energy metric) that satisfies the constraints at
/// position and velocity level, and how far it moved. A model without constraints is
/// returned as it is; one with massless coordinates gets the velocities of z that its
/// equations require.
pub fn project<M: DynModel + ?Sized>(
    model: &M,
    s: &DynState,
) -> Result<(DynState, Projection), ProjectionError> {
    let mut out = s.clone();
    let mut p = Projection::default();
    if !model.massless().is_empty() {
        let before = out.qd.clone();
        massless_velocities(model, &mut out)?;
        p.moved_qd = max_change(&before, &out.qd);
        return Ok((out, p));
    }
    if model.constraint_count() == 0 {
        return Ok((out, p));
    }
    let mut w = Projector::new(model);
    p = w.project(model, &mut out)?;
    Ok((out, p))
}

fn max_change(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

/// Storage for projecting states onto the constraints repeatedly.
pub(crate) struct Projector {
    dynamics: Dynamics,
    /// The coordinates and velocities before a projection.
    start_q: Vec<f64>,
    start_qd: Vec<f64>,
}

impl Projector {
    pub(crate) fn new<M: DynModel + ?Sized>(model: &M) -> Self {
        Projector {
            dynamics: Dynamics::new(model),
            start_q: vec![0.0; model.dof()],
            start_qd: vec![0.0; model.dof()],
        }
    }

    /// Moves `s` onto `φ = 0` and `Φ_q q̇ = ν` (M fixed at the starting point: the metric
    /// only chooses which consistent state is nearest).
    pub(crate) fn project<M: DynModel + ?Sized>(
        &mut self,
        model: &M,
        s: &mut DynState,
    ) -> Result<Projection, ProjectionError> {
        let d = &mut self.dynamics;
        // Checks the state's lengths too (a typed error), before they are copied.
        model.mass_and_forcing(s, &mut d.m, &mut d.f)?;
        self.start_q.copy_from_slice(&s.q);
        self.start_qd.copy_from_slice(&s.qd);
        // The factorisation solves one right-hand side on the way: M⁻¹ f, not needed here.
        d.step.copy_from(&d.f);
        d.mass.factor_mass(&d.m, d.step.as_mut_slice(), s.t)?;
        let scale = 1.0 + max_abs(&s.q);
        let tol = projection_tolerance(scale);
        model.constraints(s, &mut d.values)?;
        let mut residual = d.values.phi.amax();
        let residual_before = residual;
        let mut iterations = 0;
        while residual > tol {
            if iterations == PROJECTION_STEPS {
                return Err(ProjectionError::NoConvergence {
                    iterations,
                    residual,
                });
            }
            d.rhs.copy_from(&d.values.phi);
            d.correct(s)?;
            for (q, dq) in s.q.iter_mut().zip(d.step.iter()) {
                *q -= dq;
            }
            iterations += 1;
            model.constraints(s, &mut d.values)?;
            let next = d.values.phi.amax();
            if !next.is_finite() {
                return Err(ProjectionError::NoConvergence {
                    iterations,
                    residual: next,
                });
            }
            // Stalled at round-off of a model with long lengths: good enough.
            if next >= 0.5 * residual && next <= 1e3 * tol {
                residual = next;
                break;
            }
            residual = next;
        }
        // Velocities: remove the part that violates Φ_q q̇ = ν, r = Φ_q q̇ − ν.
        d.rhs.copy_from(&d.values.rate);
        let qd = nalgebra::DVectorView::from_slice(&s.qd, s.qd.len());
        d.rhs.gemv(1.0, &d.values.jac_q, &qd, -1.0);
        d.correct(s)?;
        for (v, dv) in s.qd.iter_mut().zip(d.step.iter()) {
            *v -= dv;
        }
        Ok(Projection {
            residual_before,
            residual_after: residual,
            moved_q: max_change(&self.start_q, &s.q),
            moved_qd: max_change(&self.start_qd, &s.qd),
        })
    }
}

/// The linearisation of the full equations about `s` with accelerations `qdd`: the
/// Lagrangian part from `lagrangian`, and for a constrained model the constraint forces'
/// derivatives at the multipliers that balance the equations at `(s, qdd)` —
/// `Φ_qᵀλ = M q̈ − f`, solved in the least-squares sense (exactly when `qdd` are the KKT
/// accelerations, or zero at a constrained equilibrium) — with Φ_q and Φ_u.
pub fn linearize_with<M: DynModel + ?Sized>(
    model: &M,
    s: &DynState,
    qdd: &[f64],
    mut lin: LinearSystem,
) -> Result<LinearSystem, ModelError> {
    let (n, nu, k) = (model.dof(), model.input_count(), model.constraint_count());
    if k == 0 {
        return Ok(lin);
    }
    let mut values = ConstraintValues::zeros(k, n, nu);
    model.constraints(s, &mut values)?;
    let lambda = balancing_multipliers(model, s, qdd, &values)?;
    let mut g = ConstraintForceJacobians::zeros(n, nu);
    model.constraint_force_jacobians(s, lambda.as_slice(), &mut g)?;
    lin.k -= &g.force_q;
    lin.b_u += &g.force_u;
    lin.f_q -= &g.input_q;
    lin.f_u -= &g.input_u;
    lin.phi_q = values.jac_q;
    lin.phi_u = values.jac_u;
    Ok(lin)
}

/// The inputs feel the constraint forces too: subtracts `Φ_uᵀλ` (λ the multipliers that
/// balance the state at accelerations `qdd`) from the Lagrangian input forces `out`. Nothing
/// to do without constraints.
pub(crate) fn subtract_input_reactions<M: DynModel + ?Sized>(
    model: &M,
    s: &DynState,
    qdd: &[f64],
    out: &mut [f64],
) -> Result<(), ModelError> {
    let k = model.constraint_count();
    if k == 0 {
        return Ok(());
    }
    let mut values = ConstraintValues::zeros(k, model.dof(), model.input_count());
    model.constraints(s, &mut values)?;
    let lambda = balancing_multipliers(model, s, qdd, &values)?;
    let reaction = values.jac_u.transpose() * lambda;
    for (o, r) in out.iter_mut().zip(reaction.iter()) {
        *o -= r;
    }
    Ok(())
}

/// The multipliers with `Φ_qᵀλ = M q̈ − f` at `(s, qdd)`, least squares.
pub fn balancing_multipliers<M: DynModel + ?Sized>(
    model: &M,
    s: &DynState,
    qdd: &[f64],
    values: &ConstraintValues,
) -> Result<DVector<f64>, ModelError> {
    let n = model.dof();
    let mut m = DMatrix::zeros(n, n);
    let mut f = DVector::zeros(n);
    model.mass_and_forcing(s, &mut m, &mut f)?;
    let residual = m * DVector::from_column_slice(qdd) - f;
    let jac = &values.jac_q;
    let normal = jac * jac.transpose();
    let mut lambda = jac * residual;
    schur_factor(
        &mut Ldlt::with_size(jac.nrows()),
        &normal,
        jac,
        s,
        lambda.as_mut_slice(),
    )?;
    Ok(lambda)
}

/// The massive and massless index sets of a model.
pub(crate) fn split(n: usize, massless: &[usize]) -> (Vec<usize>, Vec<usize>) {
    let r = (0..n).filter(|i| !massless.contains(i)).collect();
    (r, massless.to_vec())
}

/// The submatrix of `a` on rows `rows` and columns `cols`.
pub(crate) fn block(a: &DMatrix<f64>, rows: &[usize], cols: &[usize]) -> DMatrix<f64> {
    DMatrix::from_fn(rows.len(), cols.len(), |i, j| a[(rows[i], cols[j])])
}

/// Most Newton steps for the velocities of massless coordinates.
const MASSLESS_STEPS: usize = 30;

/// Sets the velocities of the massless coordinates of `s` so that their equations hold,
/// `f_z(q, q̇, …) = 0`, by Newton's method with `C_zz` (exact in one step for linear dampers).
pub(crate) fn massless_velocities<M: DynModel + ?Sized>(
    model: &M,
    s: &mut DynState,
) -> Result<(), ModelError> {
    MasslessSolver::new(model).solve(model, s)
}

/// Newton's method for the velocities of massless coordinates, keeping the factor of `C_zz`
/// between calls (a chord method: refreshed only when convergence slows).
pub(crate) struct MasslessSolver {
    z: Vec<usize>,
    f: Vec<f64>,
    lu: Option<nalgebra::LU<f64, nalgebra::Dyn, nalgebra::Dyn>>,
}

impl MasslessSolver {
    pub(crate) fn new<M: DynModel + ?Sized>(model: &M) -> Self {
        MasslessSolver {
            z: model.massless().to_vec(),
            f: vec![0.0; model.dof()],
            lu: None,
        }
    }

    /// Solves `f_z = 0` for the velocities of z in `s`, starting from those in `s`.
    pub(crate) fn solve<M: DynModel + ?Sized>(
        &mut self,
        model: &M,
        s: &mut DynState,
    ) -> Result<(), ModelError> {
        let n = model.dof();
        let undetermined = ModelError::MasslessUndetermined {
            t: s.t,
            block: "damping",
        };
        let mut previous = f64::INFINITY;
        let mut fresh = false;
        for _ in 0..MASSLESS_STEPS {
            model.forcing(s, &mut self.f)?;
            crate::model::finite_forcing(self.f.as_slice(), s.t)?;
            let fz = DVector::from_iterator(self.z.len(), self.z.iter().map(|&i| self.f[i]));
            let size = fz.amax();
            if size <= 1e-14 * max_abs(&self.f).max(f64::MIN_POSITIVE) || size == 0.0 {
                return Ok(());
            }
            // A stale factor that does not halve the residual is refreshed.
            if self.lu.is_none() || (size > 0.5 * previous && !fresh) {
                let lin = model.linearize(s, &vec![0.0; n])?;
                self.lu = Some(block(&lin.c, &self.z, &self.z).lu());
                fresh = true;
            } else {
                fresh = false;
            }
            previous = size;
            let lu = self.lu.as_ref().expect("factored above");
            // f_z + ∂f_z/∂q̇_z δ = 0 with ∂f_z/∂q̇_z = −C_zz.
            let step = lu
                .solve(&fz)
                .filter(|d| d.iter().all(|v| v.is_finite()))
                .ok_or_else(|| undetermined.clone())?;
            for (&i, d) in self.z.iter().zip(step.iter()) {
                s.qd[i] += d;
            }
        }
        let fz = self.z.iter().map(|&i| self.f[i].abs()).fold(0.0, f64::max);
        if fz <= 1e-9 * max_abs(&self.f).max(f64::MIN_POSITIVE) {
            Ok(())
        } else {
            Err(undetermined)
        }
    }
}

/// q̈ of a model with massless coordinates at `s`: `M_rr q̈_r = f_r`, and for z the time
/// derivative of `f_z = 0`, `C_zz q̈_z = −(K q̇)_z − C_zr q̈_r + (B_u u̇ + B_u̇ ü)_z + ∂f_z/∂t`,
/// with the linearisation at `s` (∂f_z/∂t by a central difference, exact when f_z has no
/// explicit time).
fn massless_accelerations<M: DynModel + ?Sized>(
    model: &M,
    s: &DynState,
    m: &DMatrix<f64>,
    f: &DVector<f64>,
    qdd: &mut [f64],
) -> Result<(), ModelError> {
    let n = model.dof();
    let (r, z) = split(n, model.massless());
    let mut ar: Vec<f64> = r.iter().map(|&i| f[i]).collect();
    Ldlt::with_size(r.len()).factor_mass(&block(m, &r, &r), &mut ar, s.t)?;
    qdd.fill(0.0);
    for (&i, a) in r.iter().zip(ar.iter()) {
        qdd[i] = *a;
    }
    let lin = model.linearize(s, qdd)?;
    if z.iter()
        .any(|&i| lin.b_udd.row(i).iter().any(|&v| v != 0.0))
    {
        // d/dt f_z would need the third derivative of an input.
        return Err(ModelError::MasslessUndetermined {
            t: s.t,
            block: "input-acceleration",
        });
    }
    let h = 1e-6 * (1.0 + s.t.abs());
    let mut ahead = s.clone();
    let mut behind = s.clone();
    ahead.t += h;
    behind.t -= h;
    let (mut fa, mut fb) = (vec![0.0; n], vec![0.0; n]);
    model.forcing(&ahead, &mut fa)?;
    model.forcing(&behind, &mut fb)?;
    let qd = DVector::from_column_slice(&s.qd);
    let ud = DVector::from_column_slice(&s.ud);
    let udd = DVector::from_column_slice(&s.udd);
    let kq = &lin.k * &qd;
    let bu = &lin.b_u * &ud + &lin.b_ud * &udd;
    let rhs = DVector::from_iterator(
        z.len(),
        z.iter().map(|&i| {
            let coupling: f64 = r.iter().map(|&j| lin.c[(i, j)] * qdd[j]).sum();
            -kq[i] - coupling + bu[i] + (fa[i] - fb[i]) / (2.0 * h)
        }),
    );
    let az = block(&lin.c, &z, &z)
        .lu()
        .solve(&rhs)
        .filter(|d| d.iter().all(|v| v.is_finite()))
        .ok_or(ModelError::MasslessUndetermined {
            t: s.t,
            block: "damping",
        })?;
    for (&i, a) in z.iter().zip(az.iter()) {
        qdd[i] = *a;
    }
    Ok(())
}
