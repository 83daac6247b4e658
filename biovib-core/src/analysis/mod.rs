//! What is computed from a model: static equilibrium, vibration modes, frequency responses,
//! excitation signals and time histories. Every analysis works on a [`DynModel`] (a compiled
//! model wrapped in [`Erased`], or a model read at run time).
//!
//! - [`accelerations`], [`project`]: the full equations of constrained and massless models
//!   (KKT system, consistent states).
//! - [`static_equilibrium`]: Newton on the generated forcing with the generated stiffness
//!   (on the KKT system with constraints).
//! - [`modal_analysis`]: undamped modes of (M, K) and complex modes of (M, C, K) about it.
//! - [`frequency_response`]: transmissibility, apparent mass and impedance of a
//!   [`LinearSystem`].
//! - [`equilibrium_path`]: equilibria, constraint forces, outputs and modes along a parameter.
//! - [`LigamentLaw`]: the ligament force–elongation law (published and the seed's printed form).
//! - [`population`](fn@population): natural frequencies of many subjects with parameters drawn from
//!   distributions, in parallel and reproducibly.
//! - [`Signal`]: sines, sweeps, sampled inputs, with consistent u, u̇, ü.
//! - [`simulate_into`] / [`simulate`](fn@simulate): time histories, streamed sample by sample, by exact
//!   stepping for linear models or adaptive integration (feature `ode`).

mod constraints;
mod dynamic;
mod eigenbasis;
mod equilibrium;
mod exposure;
mod frf;
mod high_frequency;
mod ligament;
mod modes;
mod population;
mod signals;
#[cfg(feature = "ode")]
mod simulate;
mod sparse_ldl;
mod state_space;
mod sweep;
mod symmetric_eigen;
mod weighting;

#[cfg(feature = "codegen")]
pub(crate) use constraints::subtract_input_reactions;
pub use constraints::{
    Accelerations, PROJECTION_STEPS, Projection, ProjectionError, accelerations,
    balancing_multipliers, linearize_with, null_space, project, rank,
};
#[cfg(feature = "codegen")]
pub(crate) use dynamic::copy_out;
pub use dynamic::{DynEvaluation, DynModel, DynState, Erased};
pub use equilibrium::{EquilibriumError, MAX_ITERATIONS, static_equilibrium};
pub use exposure::{
    Axis, DirectiveValue, Exposure, ExposureError, Metrics, RUNNING_RMS_TAU, daily_exposure,
    daily_vdv, hours_to_reach_a8, hours_to_reach_vdv, metrics, running_rms,
};
pub use frf::{
    FrequencyResponse, FrfError, MAX_POINTS, Response, frequency_response,
    frequency_response_direct, sweep,
};
pub use ligament::{LigamentLaw, TOE_STRAIN};
pub use modes::{
    DampedMode, DampedModes, ModalError, Modes, condensed_undamped_modes, damped_modes,
    natural_frequencies_of, undamped_modes, undamped_modes_of,
};
pub use population::{
    Distribution, MAX_SUBJECTS, PeakSearch, PeakTarget, Population, PopulationError, SampleSummary,
    Variation, population, summarize,
};
pub use signals::{Samples, Signal, SignalError, Sine};
#[cfg(feature = "ode")]
pub use simulate::{
    ATOL_RANGE, AUTO_TIGHTENING, Column, Columns, ConstraintReport, DEFAULT_MAX_STEPS, MAX_SAMPLES,
    Method, Options, OutputTimes, Quantity, RTOL_RANGE, RowIter, Rows, Sample, SimulationError,
    Spectrum, Statistics, Summary, Trajectory, choose_method, force_unit, simulate, simulate_dyn,
    simulate_into,
};
pub use state_space::{StateSpace, StateSpaceError, massless_rows, state_space};
pub use sweep::{EquilibriumPoint, SweepError, equilibrium_path, parameter_values};
pub use weighting::{
    DigitalWeighting, Weighting, WeightingError, WeightingParameters, db_ratio, phase_deg,
    third_octaves,
};

use crate::model::{LinearSystem, ModelError};

/// Why a modal analysis of a model failed.
#[derive(Clone, PartialEq, Debug, thiserror::Error)]
pub enum AnalysisError {
    /// No static equilibrium.
    #[error(transparent)]
    Equilibrium(#[from] EquilibriumError),
    /// The eigenproblem failed.
    #[error(transparent)]
    Modal(#[from] ModalError),
    /// The model could not be evaluated.
    #[error(transparent)]
    Model(#[from] ModelError),
}

/// Modal analysis about a static equilibrium.
#[derive(Clone, PartialEq, Debug)]
pub struct ModalAnalysis {
    /// The equilibrium coordinates.
    pub equilibrium: Vec<f64>,
    /// Degrees of freedom of the linearised system: coordinates less constraints (massless
    /// coordinates count; they are condensed in [`ModalAnalysis::undamped`]).
    pub dof: usize,
    /// The massless coordinates, condensed statically for the undamped modes.
    pub condensed: Vec<usize>,
    /// Undamped modes of (M, K).
    pub undamped: Modes,
    /// Complex modes of (M, C, K); `None` when C is zero.
    pub damped: Option<DampedModes>,
}

/// The static equilibrium of `model` from its rest guess (inputs zero, t = 0).
pub fn equilibrium(model: &dyn DynModel) -> Result<DynState, EquilibriumError> {
    let guess = DynState::at_rest(&model.rest_guess(), model.input_count());
    static_equilibrium(model, &guess)
}

/// The linearisation of `model` about its static equilibrium, with the equilibrium.
pub fn linearize_at_equilibrium(
    model: &dyn DynModel,
) -> Result<(DynState, LinearSystem), AnalysisError> {
    let s = equilibrium(model)?;
    let lin = model.linearize(&s, &vec![0.0; model.dof()])?;
    Ok((s, lin))
}

/// Modal analysis of `model` about its static equilibrium (searched from its rest guess).
pub fn modal_analysis(model: &dyn DynModel) -> Result<ModalAnalysis, AnalysisError> {
    modal_analysis_from(model, &model.rest_guess())
}

/// Modal analysis of `model` about the static equilibrium nearest to `q_guess` (inputs zero,
/// t = 0).
pub fn modal_analysis_from(
    model: &dyn DynModel,
    q_guess: &[f64],
) -> Result<ModalAnalysis, AnalysisError> {
    let s = static_equilibrium(model, &DynState::at_rest(q_guess, model.input_count()))?;
    let lin = model.linearize(&s, &vec![0.0; model.dof()])?;
    Ok(modes_of(&lin, s.q)?)
}

/// Undamped and (if C ≠ 0) damped modes of a linearisation: on the tangent space of the
/// constraints (the null space Z of Φ_q: the modes of `(ZᵀMZ, ZᵀCZ, ZᵀKZ)`, shapes mapped back
/// by Z), with massless coordinates condensed for the undamped modes.
pub fn modes_of(lin: &LinearSystem, equilibrium: Vec<f64>) -> Result<ModalAnalysis, ModalError> {
    let k = lin.constraint_count();
    let n = lin.dof();
    use std::borrow::Cow;
    let (m, c, stiffness, basis) = if k > 0 {
        let r = rank(&lin.phi_q);
        if r < k {
            return Err(ModalError::DependentConstraints { rank: r, count: k });
        }
        let z = null_space(&lin.phi_q);
        let reduce = |a: &nalgebra::DMatrix<f64>| {
            let x = z.transpose() * a * &z;
            Cow::Owned((&x + x.transpose()) * 0.5)
        };
        let c = Cow::Owned(z.transpose() * &lin.c * &z);
        (reduce(&lin.m), c, reduce(&lin.k), Some(z))
    } else {
        (
            Cow::Borrowed(&lin.m),
            Cow::Borrowed(&lin.c),
            Cow::Borrowed(&lin.k),
            None,
        )
    };
    let massless = massless_rows(&m);
    let mut undamped = if massless.is_empty() {
        undamped_modes(&m, &stiffness)?
    } else {
        condensed_undamped_modes(&m, &stiffness, &massless)?
    };
    let damped = if c.iter().any(|&v| v != 0.0) {
        Some(damped_modes(&m, &c, &stiffness)?)
    } else {
        None
    };
    if let Some(z) = basis {
        undamped.shapes = z * &undamped.shapes;
    }
    Ok(ModalAnalysis {
        equilibrium,
        dof: n - k,
        condensed: massless,
        undamped,
        damped,
    })
}

/// The response of output `index` of `model` to input `input` about the state `s`: its row
/// of ∂y/∂q and its ∂y/∂u (exact for a rest state, where δy = Y_q δq + Y_u δu and the
/// acceleration ratio δÿ/δü equals δy/δu).
pub fn output_response(
    model: &dyn DynModel,
    s: &DynState,
    index: usize,
    input: usize,
) -> Result<Response, ModelError> {
    let (n, nu, ny) = (model.dof(), model.input_count(), model.outputs().len());
    let mut jq = nalgebra::DMatrix::zeros(ny, n);
    let mut ju = nalgebra::DMatrix::zeros(ny, nu);
    model.output_jacobians(s, &mut jq, &mut ju)?;
    if index >= ny || input >= nu {
        return Err(ModelError::WrongLength {
            what: "the outputs or inputs (index out of range)",
            expected: ny,
            got: index,
        });
    }
    Ok(Response::Combination {
        coefficients: jq.row(index).iter().copied().collect(),
        direct: ju[(index, input)],
    })
}
