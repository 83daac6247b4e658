//! Static equilibrium: the coordinates at which a model at rest stays at rest.
//!
//! At rest (q̇ = q̈ = 0) with fixed inputs the equations reduce to `f(q) = 0`, i.e. `∂V/∂q = 0`
//! plus whatever the inputs impose. Newton's method uses the generated stiffness
//! `K = −∂f/∂q` as the Jacobian, with a backtracking line search on ‖f‖.
//!
//! With constraints the equilibrium solves `f(q) + Φ_qᵀλ = 0`, `φ(q) = 0`: the guess is first
//! projected onto the constraints, then Newton's method runs on the KKT system
//! `[[−K, Φ_qᵀ], [Φ_q, 0]] [δq; δλ] = −[f + Φ_qᵀλ; φ]` (K with the constraint forces'
//! derivatives), λ re-estimated at each iterate as the multipliers that balance f best.

use nalgebra::{DMatrix, DVector};

use super::dynamic::{DynModel, DynState};
use crate::model::ModelError;

/// Why no equilibrium was found.
#[derive(Clone, PartialEq, Debug, thiserror::Error)]
pub enum EquilibriumError {
    /// Newton's method stopped improving or ran out of iterations.
    #[error(
        "no static equilibrium found after {iterations} Newton iterations (residual force {residual:.3e})"
    )]
    NoConvergence {
        /// Iterations done.
        iterations: usize,
        /// ‖f‖∞ at the last iterate, N or N·m.
        residual: f64,
    },
    /// The stiffness matrix is singular at an iterate (a mechanism, or a neutral direction).
    #[error("no static equilibrium: the stiffness matrix is singular at q = {q:?}")]
    SingularStiffness {
        /// The iterate.
        q: Vec<f64>,
    },
    /// The forcing is not finite at the starting point or an iterate.
    #[error("the forcing is not finite at q = {q:?}")]
    NotFinite {
        /// The iterate.
        q: Vec<f64>,
    },
    /// The guess could not be brought onto the constraints.
    #[error(transparent)]
    Projection(#[from] super::constraints::ProjectionError),
    /// The model could not be evaluated.
    #[error(transparent)]
    Model(#[from] ModelError),
}

/// Maximum Newton iterations.
pub const MAX_ITERATIONS: usize = 100;

/// The equilibrium nearest (in Newton's sense) to `guess.q`, with `guess`'s time and inputs;
/// velocities are set to zero.
pub fn static_equilibrium(
    model: &dyn DynModel,
    guess: &DynState,
) -> Result<DynState, EquilibriumError> {
    let n = model.dof();
    let zero = vec![0.0; n];
    let mut s = DynState {
        qd: zero.clone(),
        ..guess.clone()
    };
    if model.constraint_count() > 0 {
        return constrained_equilibrium(model, s);
    }
    let norm = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let mut f = vec![0.0; n];
    model.forcing(&s, &mut f)?;
    if f.iter().any(|v| !v.is_finite()) {
        return Err(EquilibriumError::NotFinite { q: s.q.clone() });
    }
    let mut ft = vec![0.0; n];
    for iteration in 0..MAX_ITERATIONS {
        let k: DMatrix<f64> = model.linearize(&s, &zero)?.k;
        // Converged when the force left is round-off of the forces the stiffness carries.
        let force_scale = k.amax() * (1.0 + norm(&s.q));
        if norm(&f) <= 1e-13 * force_scale.max(f64::MIN_POSITIVE) {
            return Ok(s);
        }
        let step = k
            .lu()
            .solve(&DVector::from_column_slice(&f))
            .filter(|x| x.iter().all(|v| v.is_finite()))
            .ok_or_else(|| EquilibriumError::SingularStiffness { q: s.q.clone() })?;
        let mut t = 1.0;
        let mut improved = false;
        for _ in 0..40 {
            let mut trial = s.clone();
            for (qi, di) in trial.q.iter_mut().zip(step.iter()) {
                *qi += t * di;
            }
            model.forcing(&trial, &mut ft)?;
            if ft.iter().all(|v| v.is_finite()) && norm(&ft) < norm(&f) {
                s = trial;
                std::mem::swap(&mut f, &mut ft);
                improved = true;
                break;
            }
            t *= 0.5;
        }
        if !improved {
            // No decrease along the Newton direction: at round-off level this is convergence.
            if norm(step.as_slice()) <= 1e-12 * (1.0 + norm(&s.q)) {
                return Ok(s);
            }
            return Err(EquilibriumError::NoConvergence {
                iterations: iteration + 1,
                residual: norm(&f),
            });
        }
    }
    Err(EquilibriumError::NoConvergence {
        iterations: MAX_ITERATIONS,
        residual: norm(&f),
    })
}

/// Newton's method on the KKT system of a constrained equilibrium (see the module
/// documentation).
fn constrained_equilibrium(
    model: &dyn DynModel,
    start: DynState,
) -> Result<DynState, EquilibriumError> {
    use super::constraints::{balancing_multipliers, project};
    use crate::model::ConstraintValues;
    let (n, nu, k) = (model.dof(), model.input_count(), model.constraint_count());
    let zero = vec![0.0; n];
    let (mut s, _) = project(model, &start)?;
    let mut values = ConstraintValues::zeros(k, n, nu);
    let mut f = vec![0.0; n];
    let norm = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    // The unbalanced force at q: f + Φ_qᵀλ with the best λ, and the residuals φ.
    let residual = |s: &DynState,
                    f: &mut Vec<f64>,
                    values: &mut ConstraintValues|
     -> Result<(f64, f64), EquilibriumError> {
        model.forcing(s, f)?;
        if f.iter().any(|v| !v.is_finite()) {
            return Err(EquilibriumError::NotFinite { q: s.q.clone() });
        }
        model.constraints(s, values)?;
        let lambda = balancing_multipliers(model, s, &zero, values)?;
        let unbalanced = DVector::from_column_slice(f) + values.jac_q.transpose() * &lambda;
        Ok((unbalanced.amax(), values.phi.amax()))
    };
    let (mut force, mut phi) = residual(&s, &mut f, &mut values)?;
    // Once within tolerance, one more Newton step polishes the forces to round-off (the
    // tolerance is relative to the stiffest spring; the balance of the soft ones is wanted
    // too), kept only if it improves.
    let mut polishing = false;
    for iteration in 0..MAX_ITERATIONS {
        let lin = model.linearize(&s, &zero)?;
        let force_scale = lin.k.amax() * (1.0 + norm(&s.q));
        let length_tol = 1e-14 * (1.0 + norm(&s.q));
        if force <= 1e-13 * force_scale.max(f64::MIN_POSITIVE) && phi <= length_tol {
            if polishing {
                return Ok(s);
            }
            polishing = true;
        }
        let lambda = balancing_multipliers(model, &s, &zero, &values)?;
        let mut kkt = DMatrix::zeros(n + k, n + k);
        kkt.view_mut((0, 0), (n, n)).copy_from(&(-&lin.k));
        kkt.view_mut((0, n), (n, k))
            .copy_from(&values.jac_q.transpose());
        kkt.view_mut((n, 0), (k, n)).copy_from(&values.jac_q);
        let mut rhs = DVector::zeros(n + k);
        let unbalanced = DVector::from_column_slice(&f) + values.jac_q.transpose() * &lambda;
        rhs.rows_mut(0, n).copy_from(&(-unbalanced));
        rhs.rows_mut(n, k).copy_from(&(-&values.phi));
        let step = kkt
            .lu()
            .solve(&rhs)
            .filter(|x| x.iter().all(|v| v.is_finite()))
            .ok_or_else(|| EquilibriumError::SingularStiffness { q: s.q.clone() })?;
        // Backtracking on the larger of the two residuals, each relative to its scale.
        let merit = |force: f64, phi: f64| {
            force / force_scale.max(f64::MIN_POSITIVE) + phi / (1.0 + norm(&s.q))
        };
        let current = merit(force, phi);
        let mut t = 1.0;
        let mut improved = false;
        for _ in 0..40 {
            let mut trial = s.clone();
            for (qi, di) in trial.q.iter_mut().zip(step.iter()) {
                *qi += t * di;
            }
            if let Ok((tf, tp)) = residual(&trial, &mut f, &mut values)
                && merit(tf, tp) < current
            {
                s = trial;
                (force, phi) = (tf, tp);
                improved = true;
                break;
            }
            t *= 0.5;
        }
        if !improved {
            // Re-evaluate at the current iterate (the trials overwrote the buffers).
            (force, _) = residual(&s, &mut f, &mut values)?;
            if polishing || norm(&step.as_slice()[..n]) <= 1e-12 * (1.0 + norm(&s.q)) {
                return Ok(s);
            }
            return Err(EquilibriumError::NoConvergence {
                iterations: iteration + 1,
                residual: force,
            });
        }
    }
    Err(EquilibriumError::NoConvergence {
        iterations: MAX_ITERATIONS,
        residual: force,
    })
}
