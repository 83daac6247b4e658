//! Time integration of a model under prescribed inputs.
//!
//! The equations `M(q) q̈ = f(t, q, q̇, u, u̇, ü)` become the first-order system
//! `y = [q; q̇]`, `ẏ = [q̇; M⁻¹ f]`, with the exact Jacobian
//! `∂ẏ/∂y = [[0, I], [−M⁻¹ K, −M⁻¹ C]]` from the generated linearisation. Linear models with
//! constant coefficients are stepped exactly ([`Method::Exact`]); others go to diffsol's
//! adaptive explicit and stiff methods, or to a fixed-step classical Runge–Kutta.
//!
//! Samples are passed to a sink as they are computed ([`simulate_into`]), so a run of any
//! length needs memory for one state only; [`simulate`] collects them.
//!
//! Constrained models integrate `y = [q; q̇]` with the KKT accelerations and are projected
//! back onto the constraints (position and velocity) after every accepted step; output samples
//! are projected too, and the run reports the largest residual met before a projection (the
//! drift) and in the output. A model with as many constraints as coordinates has no freedom:
//! its motion is solved from the constraints at each output time ([`Method::Kinematic`]).
//! Massless coordinates have their velocities solved from their own equations at each
//! evaluation (an index-1 DAE reduced to an ODE in `[q; q̇_r]`).
//!
//! [`Method::Auto`] picks exact stepping when the model is linear; otherwise a stiff method
//! only when the linearised spectrum has fast *decaying* components (a fast eigenvalue's decay
//! rate over 100 times the slowest eigenvalue and over 10⁴ explicit steps' worth over the
//! run). A fast *oscillation* that is lightly damped is not stiffness: it has to be followed
//! by any method that is to be accurate, and an L-stable method would damp it away.

mod adaptive;
mod columns;
pub(crate) mod exact;
mod first_order;
mod rows;

use std::f64::consts::TAU;

use nalgebra::DMatrix;

pub use columns::{Column, Columns, Quantity, force_unit};
pub(crate) use first_order::FirstOrder;
pub use rows::{RowIter, Rows};

use super::dynamic::{DynModel, Erased};
use super::signals::Signal;
use crate::model::{Lagrangian, ModelError};

/// Integration methods.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Method {
    /// [`Method::Exact`] for a linear model, otherwise TR-BDF2 when the problem is stiff and
    /// Tsit45 when not (see the module documentation).
    Auto,
    /// Exact stepping of a linear model with constant coefficients through its eigenbasis:
    /// exact to the rounding of the eigen-decomposition for sines and sampled inputs (about
    /// 10⁻¹⁶·|λ|max/|λ|min of the amplitude: 10⁻¹² for the seed's chains, 10⁻⁹ for a model whose
    /// eigenvalues span eight decades), to 10⁻¹³ of the amplitude for sweeps.
    Exact,
    /// Adaptive explicit Runge–Kutta (diffsol's Tsitouras 5(4)).
    Tsit45,
    /// Adaptive variable-order BDF (diffsol), with the analytic Jacobian.
    Bdf,
    /// Adaptive singly diagonally implicit Runge–Kutta (diffsol's TR-BDF2), with the analytic
    /// Jacobian.
    TrBdf2,
    /// Adaptive explicit-first-stage SDIRK of order 3(4) (diffsol's ESDIRK34), with the
    /// analytic Jacobian.
    Esdirk34,
    /// Classical fourth-order Runge–Kutta with a fixed step.
    Rk4,
    /// For a model with as many constraints as coordinates: the positions solved from the
    /// constraints at each output time by Newton's method, the velocities and accelerations
    /// from their derivatives (no integration).
    Kinematic,
}

impl Method {
    /// The method's name on the command line and in output.
    pub fn name(self) -> &'static str {
        match self {
            Method::Auto => "auto",
            Method::Exact => "exact",
            Method::Tsit45 => "tsit45",
            Method::Bdf => "bdf",
            Method::TrBdf2 => "tr-bdf2",
            Method::Esdirk34 => "esdirk34",
            Method::Rk4 => "rk4",
            Method::Kinematic => "kinematic",
        }
    }

    fn explicit(self) -> bool {
        matches!(self, Method::Tsit45 | Method::Rk4)
    }
}

/// Settings of a simulation.
#[derive(Clone, Copy, PartialEq, Debug)]
pub struct Options {
    /// End time, s (the run starts at 0).
    pub t_end: f64,
    /// Output interval, s.
    pub dt_out: f64,
    /// Relative tolerance of the adaptive methods, in [`RTOL_RANGE`].
    pub rtol: f64,
    /// Absolute tolerance of the adaptive methods (units of the coordinates), in
    /// [`ATOL_RANGE`].
    pub atol: f64,
    /// Method.
    pub method: Method,
    /// Step of [`Method::Rk4`], s (`None`: the output interval divided by 10).
    pub rk4_step: Option<f64>,
    /// Most integration steps the run may take (`None`: [`DEFAULT_MAX_STEPS`]). A run whose
    /// estimated work exceeds it is refused before it starts.
    pub max_steps: Option<u64>,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            t_end: 1.0,
            dt_out: 1e-3,
            rtol: 1e-8,
            atol: 1e-10,
            method: Method::Auto,
            rk4_step: None,
            max_steps: None,
        }
    }
}

/// Relative tolerances accepted.
pub const RTOL_RANGE: (f64, f64) = (1e-14, 0.1);
/// Absolute tolerances accepted.
pub const ATOL_RANGE: (f64, f64) = (1e-20, 1.0);
/// How much tighter than asked [`Method::Auto`] sets an adaptive method's local tolerances,
/// so that the global error stays within about the tolerance asked for (cubed for a
/// piecewise forcing, see [`Structure::piecewise`](crate::model::Structure)).
pub const AUTO_TIGHTENING: f64 = 10.0;
/// Steps a run may take unless told otherwise.
pub const DEFAULT_MAX_STEPS: u64 = 50_000_000;
/// Most output samples of one run.
pub const MAX_SAMPLES: usize = 1_000_000_000;

/// Why a simulation stopped.
#[derive(Clone, PartialEq, Debug, thiserror::Error)]
pub enum SimulationError {
    /// The state became NaN or infinite.
    #[error("the solution diverged (not finite) at t = {t:?} s")]
    Diverged {
        /// Time, s.
        t: f64,
    },
    /// The solver could not continue (step size collapse, convergence failure).
    #[error("the integrator failed at t = {t:?} s: {message}")]
    Solver {
        /// Time reached, s.
        t: f64,
        /// The solver's message.
        message: String,
    },
    /// The run used up its step budget.
    #[error(
        "gave up at t = {t:?} s after {steps} steps: the solution changes far faster than the \
         model's modes ({fastest_hz:.3e} Hz) and the excitation suggest; check the amplitudes \
         and the initial state, or raise the step limit"
    )]
    StepBudget {
        /// Time reached, s.
        t: f64,
        /// Steps taken.
        steps: u64,
        /// Fastest linearised frequency at the start, Hz.
        fastest_hz: f64,
    },
    /// The run would need more steps than allowed; refused before starting.
    #[error(
        "this run needs about {estimated:.1e} steps (following {rate_hz:.3e} Hz over {t_end:?} s), \
         more than the limit of {limit}; shorten the run or raise the step limit"
    )]
    TooMuchWork {
        /// Estimated steps.
        estimated: f64,
        /// The fastest rate to follow, Hz.
        rate_hz: f64,
        /// Duration asked for, s.
        t_end: f64,
        /// The step limit.
        limit: u64,
    },
    /// An option is out of range.
    #[error("{option} = {value:e} is out of range: {expected}")]
    InvalidOption {
        /// The option.
        option: &'static str,
        /// Its value.
        value: f64,
        /// What it must be.
        expected: &'static str,
    },
    /// The initial state is not finite.
    #[error("the initial state must be finite")]
    NonFiniteInitialState,
    /// An input signal's value or derivatives are not finite numbers.
    #[error("input {input}: {message}")]
    InvalidSignal {
        /// The input's index.
        input: usize,
        /// What is wrong.
        message: String,
    },
    /// The linearised model is not finite at the initial state.
    #[error(
        "the linearised model is not finite at the initial state (parameters or initial state out of range)"
    )]
    NonFiniteLinearisation,
    /// Exact stepping was asked for but does not apply.
    #[error("exact stepping does not apply: {0}")]
    NotExact(&'static str),
    /// The method asked for does not apply to this model.
    #[error("{0}")]
    NotApplicable(&'static str),
    /// The initial state could not be made consistent with the constraints.
    #[error("the initial state: {0}")]
    InconsistentInitialState(super::constraints::ProjectionError),
    /// Writing a sample failed.
    #[error("cannot write the output: {message}")]
    Output {
        /// The writer's message.
        message: String,
    },
    /// The model could not be evaluated (M not positive definite, forcing not finite, …).
    #[error(transparent)]
    Model(#[from] ModelError),
}

/// One output sample: the state (time, q, q̇ and the inputs u, u̇, ü), the accelerations and
/// the multipliers.
#[derive(Clone, Copy, PartialEq, Debug)]
pub struct Sample<'a> {
    /// The state: time, coordinates, velocities and the inputs with their derivatives.
    pub state: &'a crate::analysis::DynState,
    /// Accelerations q̈ of the full equations. Exact stepping of a model without massless
    /// coordinates takes them, and the inputs, from its modal solution rather than from the
    /// model (the same to rounding: within 2e-13 of the largest on the seed's linear models).
    pub qdd: &'a [f64],
    /// Multipliers λ of the constraints (empty without constraints).
    pub multipliers: &'a [f64],
}

impl Sample<'_> {
    /// Time, s.
    pub fn t(&self) -> f64 {
        self.state.t
    }

    /// Coordinates.
    pub fn q(&self) -> &[f64] {
        &self.state.q
    }

    /// Velocities.
    pub fn qd(&self) -> &[f64] {
        &self.state.qd
    }
}

/// How well a constrained run kept to its constraints, in the constraints' units.
#[derive(Clone, Copy, PartialEq, Debug, Default)]
pub struct ConstraintReport {
    /// How far the initial state was moved onto the constraints.
    pub initial: super::constraints::Projection,
    /// Largest |φ| of the output samples, as written.
    pub residual_max: f64,
    /// Largest |φ| the integration reached before a projection (the drift it corrected).
    pub drift_max: f64,
}

/// Work counters of a run.
#[derive(Clone, Copy, PartialEq, Eq, Debug, Default)]
pub struct Statistics {
    /// Right-hand-side evaluations (one q̈ each).
    pub rhs_evaluations: usize,
    /// Jacobian evaluations (one linearisation each).
    pub jacobian_evaluations: usize,
    /// Accepted steps.
    pub steps: usize,
}

/// What a run did.
#[derive(Clone, Copy, PartialEq, Debug)]
pub struct Summary {
    /// The method actually used.
    pub method: Method,
    /// Work done.
    pub statistics: Statistics,
    /// Samples written.
    pub samples: usize,
    /// Constraint residuals (all zero without constraints).
    pub constraints: ConstraintReport,
}

/// A simulated time history at the output times.
#[derive(Clone, PartialEq, Debug)]
pub struct Trajectory {
    /// Output times, s.
    pub t: Vec<f64>,
    /// Coordinates at each output time: `q[i]` is the row of output time `i`.
    pub q: Rows,
    /// Velocities at each output time.
    pub qd: Rows,
    /// Accelerations at each output time.
    pub qdd: Rows,
    /// Multipliers at each output time (rows of no entries without constraints).
    pub multipliers: Rows,
    /// The method actually used.
    pub method: Method,
    /// Work done.
    pub statistics: Statistics,
    /// Constraint residuals.
    pub constraints: ConstraintReport,
}

/// The output times `0, dt, 2dt, …, t_end` (the last one exactly `t_end`), without storing
/// them.
#[derive(Clone, Copy, PartialEq, Debug)]
pub struct OutputTimes {
    dt: f64,
    t_end: f64,
    len: usize,
}

impl OutputTimes {
    /// The output times of a run, checked.
    pub fn new(t_end: f64, dt_out: f64) -> Result<OutputTimes, SimulationError> {
        if !(t_end > 0.0 && t_end.is_finite()) {
            return Err(SimulationError::InvalidOption {
                option: "t_end",
                value: t_end,
                expected: "a positive number of seconds",
            });
        }
        if !(dt_out > 0.0 && dt_out <= t_end) {
            return Err(SimulationError::InvalidOption {
                option: "dt_out",
                value: dt_out,
                expected: "positive and at most the end time",
            });
        }
        let intervals = (t_end / dt_out - 1e-9).ceil();
        if intervals.is_nan() || intervals >= MAX_SAMPLES as f64 {
            return Err(SimulationError::InvalidOption {
                option: "dt_out",
                value: dt_out,
                expected: "at most 10⁹ output samples",
            });
        }
        Ok(OutputTimes {
            dt: dt_out,
            t_end,
            len: intervals as usize + 1,
        })
    }

    /// Number of output times.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether there are none (never: a run has at least its start and end).
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Output time number `i`.
    pub fn get(&self, i: usize) -> f64 {
        if i + 1 >= self.len {
            self.t_end
        } else {
            i as f64 * self.dt
        }
    }
}

/// What the linearised spectrum at the start says about a run.
#[derive(Clone, Copy, PartialEq, Debug, Default)]
pub struct Spectrum {
    /// Largest |λ|, 1/s.
    pub fastest: f64,
    /// Largest decay rate −Re λ, 1/s.
    pub decay: f64,
    /// Smallest non-zero |λ|, 1/s.
    pub slowest: f64,
    /// Largest |Im λ| among the components that do not decay within the run, rad/s.
    pub oscillation: f64,
}

impl Spectrum {
    /// The spectrum of a first-order Jacobian for a run of `t_end` s.
    pub fn of(jacobian: &DMatrix<f64>, t_end: f64) -> Spectrum {
        let eig = jacobian.complex_eigenvalues();
        let mut s = Spectrum {
            slowest: f64::INFINITY,
            ..Default::default()
        };
        for z in eig.iter() {
            let m = z.norm();
            s.fastest = s.fastest.max(m);
            s.decay = s.decay.max(-z.re);
            if m > 1e-9 {
                s.slowest = s.slowest.min(m);
            }
            if -z.re * t_end < 10.0 {
                s.oscillation = s.oscillation.max(z.im.abs());
            }
        }
        if !s.slowest.is_finite() {
            s.slowest = 0.0;
        }
        s
    }

    /// Stiff: fast decaying components, far faster than the slowest motion and over 10⁴
    /// explicit steps' worth over the run.
    pub fn is_stiff(&self, t_end: f64) -> bool {
        self.decay * t_end > 1e4 && self.decay > 100.0 * self.slowest
    }
}

/// The fastest frequency a signal contains, Hz (for samples: half the highest sampling rate).
fn signal_rate_hz(s: &Signal) -> f64 {
    match s {
        Signal::Zero => 0.0,
        Signal::Sines(terms) => terms.iter().map(|t| t.frequency_hz).fold(0.0, f64::max),
        Signal::Sweep { from_hz, to_hz, .. } => from_hz.max(*to_hz),
        Signal::Samples(samples) => samples
            .times()
            .windows(2)
            .map(|w| 0.5 / (w[1] - w[0]))
            .fold(0.0, f64::max),
    }
}

/// Steps a method needs at least: ten per period of the fastest oscillation or excitation it
/// must follow, and for explicit methods as many as stability demands (|λ|·h ≲ 3).
fn estimated_steps(spec: &Spectrum, signal_hz: f64, t_end: f64, method: Method) -> (f64, f64) {
    let follow_hz = (spec.oscillation / TAU).max(signal_hz);
    let mut per_second = 10.0 * follow_hz;
    if method.explicit() {
        per_second = per_second.max(spec.fastest / 3.0);
    }
    (t_end * per_second, per_second / 10.0)
}

/// Checks every option and input before any work.
fn check(
    model: &dyn DynModel,
    inputs: &[Signal],
    y0: &[f64],
    options: &Options,
) -> Result<OutputTimes, SimulationError> {
    let times = OutputTimes::new(options.t_end, options.dt_out)?;
    let in_range = |v: f64, (lo, hi): (f64, f64)| v >= lo && v <= hi;
    if !in_range(options.rtol, RTOL_RANGE) {
        return Err(SimulationError::InvalidOption {
            option: "rtol",
            value: options.rtol,
            expected: "between 1e-14 and 0.1",
        });
    }
    if !in_range(options.atol, ATOL_RANGE) {
        return Err(SimulationError::InvalidOption {
            option: "atol",
            value: options.atol,
            expected: "between 1e-20 and 1",
        });
    }
    if let Some(h) = options.rk4_step
        && !(h > 0.0 && h.is_finite())
    {
        return Err(SimulationError::InvalidOption {
            option: "rk4_step",
            value: h,
            expected: "a positive number of seconds",
        });
    }
    let n = model.dof();
    for (what, expected, got) in [
        ("the input signals", model.input_count(), inputs.len()),
        ("the initial state", 2 * n, y0.len()),
    ] {
        if expected != got {
            return Err(ModelError::WrongLength {
                what,
                expected,
                got,
            }
            .into());
        }
    }
    if y0.iter().any(|v| !v.is_finite()) {
        return Err(SimulationError::NonFiniteInitialState);
    }
    for (k, s) in inputs.iter().enumerate() {
        s.check_finite()
            .map_err(|message| SimulationError::InvalidSignal { input: k, message })?;
    }
    Ok(times)
}

/// The spectrum of the first-order Jacobian at the start (an eigen-solver never finishes on a
/// matrix that is not finite: that is an error here).
fn spectrum(sys: &FirstOrder<'_>, y0: &[f64], t_end: f64) -> Result<Spectrum, SimulationError> {
    let j = sys.jacobian(0.0, y0)?;
    if j.iter().any(|v| !v.is_finite()) {
        return Err(SimulationError::NonFiniteLinearisation);
    }
    Ok(Spectrum::of(&j, t_end))
}

/// The method [`Method::Auto`] chooses for a run from `y0` (and the spectrum it looked at).
pub fn choose_method(
    model: &dyn DynModel,
    inputs: &[Signal],
    y0: &[f64],
    t_end: f64,
) -> Result<(Method, Spectrum), SimulationError> {
    if model.constraint_count() == model.dof() {
        return Ok((Method::Kinematic, Spectrum::default()));
    }
    let sys = FirstOrder::new(model, inputs);
    let (q0, qd0) = y0.split_at(model.dof());
    let spec = spectrum(&sys, &sys.pack(q0, qd0), t_end)?;
    if model.structure().linear {
        return Ok((Method::Exact, spec));
    }
    let method = if spec.is_stiff(t_end) {
        Method::TrBdf2
    } else {
        Method::Tsit45
    };
    Ok((method, spec))
}

/// Simulates `model` from `(q0, qd0)` at t = 0 under one signal per input, passing each
/// output sample to `sink` as it is computed and the time reached to `progress`.
///
/// A constrained model's initial state is first projected onto its constraints (how far, in
/// [`Summary::constraints`]); a massless model's velocities of z are set by their equations.
pub fn simulate_into(
    model: &dyn DynModel,
    inputs: &[Signal],
    q0: &[f64],
    qd0: &[f64],
    options: &Options,
    progress: &mut dyn FnMut(f64),
    sink: &mut dyn FnMut(&Sample<'_>) -> std::io::Result<()>,
) -> Result<Summary, SimulationError> {
    let mut y0 = q0.to_vec();
    y0.extend_from_slice(qd0);
    let times = check(model, inputs, &y0, options)?;
    let limit = options.max_steps.unwrap_or(DEFAULT_MAX_STEPS);
    let n = model.dof();
    // The initial state, consistent with the constraints and the massless equations.
    let mut start = crate::analysis::DynState::zeros(n, inputs.len());
    start.q.copy_from_slice(q0);
    start.qd.copy_from_slice(qd0);
    for (k, sig) in inputs.iter().enumerate() {
        [start.u[k], start.ud[k], start.udd[k]] = sig.eval(times.get(0));
    }
    let (start, initial) = super::constraints::project(model, &start)
        .map_err(SimulationError::InconsistentInitialState)?;
    let kinematic = model.constraint_count() == n;
    match options.method {
        Method::Kinematic if !kinematic => {
            return Err(SimulationError::NotApplicable(
                "kinematic stepping needs as many constraints as coordinates",
            ));
        }
        Method::Auto | Method::Kinematic => {}
        _ if kinematic => {
            return Err(SimulationError::NotApplicable(
                "the model has no degrees of freedom (as many constraints as coordinates): its \
                 motion follows from the constraints; use the method `auto` or `kinematic`",
            ));
        }
        _ => {}
    }
    let sys = FirstOrder::new(model, inputs);
    let mut report = ConstraintReport {
        initial,
        ..Default::default()
    };
    // Internal states become samples; an error on the way is kept and reported as itself.
    let failure: std::cell::RefCell<Option<SimulationError>> = Default::default();
    let mut samples = 0usize;
    let mut sample_state = crate::analysis::DynState::zeros(n, inputs.len());
    sample_state.qd.clone_from(&start.qd);
    let mut lambda = vec![0.0; model.constraint_count()];
    let mut qdd = vec![0.0; n];
    let mut residual =
        crate::model::ConstraintValues::zeros(model.constraint_count(), n, inputs.len());
    let constrained = model.constraint_count() > 0;
    let mut emit = |p: &Point<'_>| -> std::io::Result<()> {
        let (sampled, state, accelerations) = match *p {
            Point::State { t, y } => (
                sys.sample(t, y, &mut sample_state, &mut qdd, &mut lambda),
                &sample_state,
                &qdd[..],
            ),
            Point::Sample { state, qdd: known } => (Ok(0.0), state, known),
        };
        let drift = sampled.and_then(|d| {
            if constrained {
                model.constraints(state, &mut residual)?;
            }
            Ok(d)
        });
        match drift {
            Ok(d) => {
                report.drift_max = report.drift_max.max(d);
                if constrained {
                    report.residual_max = report.residual_max.max(residual.phi.amax());
                }
            }
            Err(e) => {
                failure.replace(Some(model_error(e)));
                return Err(std::io::Error::other("the model failed"));
            }
        }
        samples += 1;
        sink(&Sample {
            state,
            qdd: accelerations,
            multipliers: &lambda,
        })
    };
    let y_start = sys.pack(&start.q, &start.qd);
    let (method, statistics) = {
        let outcome = run_method(&sys, &y_start, &times, options, limit, progress, &mut emit);
        match (outcome, failure.take()) {
            (Err(_), Some(e)) => return Err(e),
            (Err(e), None) => return Err(e),
            (Ok(r), _) => r,
        }
    };
    report.drift_max = report.drift_max.max(sys.drift());
    Ok(Summary {
        method,
        statistics,
        samples,
        constraints: report,
    })
}

/// An output on its way to a sample.
pub(crate) enum Point<'a> {
    /// The first-order state `y` at time `t` (s), which the sample is made from.
    State { t: f64, y: &'a [f64] },
    /// The sample itself, with its accelerations and inputs, as the method computed it (exact
    /// stepping of a model without constraints or massless coordinates, from its modal
    /// solution: the model is not evaluated and nothing is copied).
    Sample {
        state: &'a crate::analysis::DynState,
        qdd: &'a [f64],
    },
}

/// Chooses and runs the method on the internal state `y0`.
fn run_method(
    sys: &FirstOrder<'_>,
    y0: &[f64],
    times: &OutputTimes,
    options: &Options,
    limit: u64,
    progress: &mut dyn FnMut(f64),
    sink: &mut dyn FnMut(&Point<'_>) -> std::io::Result<()>,
) -> Result<(Method, Statistics), SimulationError> {
    let model = sys.model();
    if model.constraint_count() == model.dof() {
        let steps = kinematic(sys, y0, times, progress, &mut |t, y| {
            sink(&Point::State { t, y })
        })?;
        let mut statistics = sys.counts();
        statistics.steps = steps;
        return Ok((Method::Kinematic, statistics));
    }
    // Exact stepping needs no spectrum: it decomposes the state matrix itself, and the
    // spectrum's eigenvalues (as costly as a thousand outputs of the 8-DOF model) would only
    // choose a method that is already chosen.
    let linear = model.structure().linear;
    if options.method == Method::Exact || (options.method == Method::Auto && linear) {
        if !linear {
            return Err(SimulationError::NotExact(
                "the model is not linear with constant coefficients",
            ));
        }
        match exact::integrate(sys, y0, times, progress, sink) {
            Ok(result) => return Ok((Method::Exact, result?)),
            Err(exact::NotExact::Model(e)) => return Err(e.into()),
            // No trustworthy eigenbasis (a rigid-body mode, say): `auto` integrates instead.
            Err(exact::NotExact::Defective) if options.method == Method::Auto => {}
            Err(exact::NotExact::Defective) => {
                return Err(SimulationError::NotExact(
                    "the state matrix has no well-conditioned eigenbasis",
                ));
            }
        }
    }
    let spec = spectrum(sys, y0, options.t_end)?;
    let method = match options.method {
        Method::Auto if spec.is_stiff(options.t_end) => Method::TrBdf2,
        Method::Auto => Method::Tsit45,
        m => m,
    };
    // The integrators pass the state alone.
    let mut state_sink = |t: f64, y: &[f64]| sink(&Point::State { t, y });
    let signal_hz = sys.inputs().iter().map(signal_rate_hz).fold(0.0, f64::max);
    let (estimated, rate_hz) = match method {
        Method::Rk4 => {
            let h = options.rk4_step.unwrap_or(options.dt_out / 10.0);
            (options.t_end / h, 1.0 / h)
        }
        m => estimated_steps(&spec, signal_hz, options.t_end, m),
    };
    if estimated.is_nan() || estimated > limit as f64 {
        return Err(SimulationError::TooMuchWork {
            estimated,
            rate_hz,
            t_end: options.t_end,
            limit,
        });
    }
    let steps = match method {
        Method::Rk4 => {
            let h = options.rk4_step.unwrap_or(options.dt_out / 10.0);
            rk4(sys, y0, times, h, progress, &mut state_sink)?
        }
        Method::Tsit45 | Method::Bdf | Method::TrBdf2 | Method::Esdirk34 => {
            // A budget well above the estimate: enough for any run the spectrum describes,
            // small enough that a hopeless one stops within a second or so.
            let budget = (1000.0 * estimated).clamp(1e5, limit as f64) as u64;
            // The tolerances bound each step's local error; over a run the errors add up.
            // `auto` promises the global error, so it steps ten times tighter — a thousand
            // times for a piecewise forcing, whose jumping derivatives cost the methods their
            // order at every switch (measured on the knees' ligaments, rtol 1e-8: 540 × rtol
            // of global error at ten times tighter, up to 170 × at a hundred — the seed's
            // literal law, whose stiffness jumps —, at most 6 × at a thousand, 7.2 × since the
            // KKT system is solved by LDLᵀ, whose rounding alone moves the errors this much).
            let factor = if model.structure().piecewise {
                AUTO_TIGHTENING.powi(3)
            } else {
                AUTO_TIGHTENING
            };
            let tightened = Options {
                rtol: (options.rtol / factor).max(RTOL_RANGE.0),
                atol: (options.atol / factor).max(ATOL_RANGE.0),
                ..*options
            };
            let stepping = if options.method == Method::Auto {
                &tightened
            } else {
                options
            };
            adaptive::integrate(
                sys,
                y0,
                times,
                method,
                stepping,
                budget,
                spec.fastest / TAU,
                progress,
                &mut state_sink,
            )?
        }
        Method::Auto | Method::Exact | Method::Kinematic => unreachable!("resolved above"),
    };
    let mut statistics = sys.counts();
    statistics.steps = steps;
    Ok((method, statistics))
}

/// A model with as many constraints as coordinates: at each output time the positions are
/// solved from the constraints (Newton from a Taylor step of the previous sample), the
/// velocities from `Φ_q q̇ = ν`.
fn kinematic(
    sys: &FirstOrder<'_>,
    y0: &[f64],
    times: &OutputTimes,
    progress: &mut dyn FnMut(f64),
    sink: &mut dyn FnMut(f64, &[f64]) -> std::io::Result<()>,
) -> Result<usize, SimulationError> {
    let n = sys.dof();
    let model = sys.model();
    let mut y = y0.to_vec();
    let mut s = crate::analysis::DynState::zeros(n, model.input_count());
    let mut qdd = vec![0.0; n];
    let mut previous = times.get(0);
    for i in 0..times.len() {
        let t = times.get(i);
        // A second-order Taylor step is the starting guess.
        let h = t - previous;
        for j in 0..n {
            y[j] += h * y[n + j] + 0.5 * h * h * qdd[j];
            y[n + j] += h * qdd[j];
        }
        sys.project(t, &mut y).map_err(model_error)?;
        sys.fill(t, &y, &mut s).map_err(model_error)?;
        model.accelerations(&s, &mut qdd).map_err(model_error)?;
        if y.iter().chain(&qdd).any(|v| !v.is_finite()) {
            return Err(SimulationError::Diverged { t });
        }
        sink(t, &y).map_err(output_error)?;
        progress(t);
        previous = t;
    }
    Ok(times.len())
}

/// [`simulate_into`], collecting the samples.
pub fn simulate_dyn(
    model: &dyn DynModel,
    inputs: &[Signal],
    q0: &[f64],
    qd0: &[f64],
    options: &Options,
) -> Result<Trajectory, SimulationError> {
    // One entry per output time, allocated once up to a million of them (a longer run grows
    // as it goes, and fails as it goes if memory runs out); bad settings are `simulate_into`'s
    // to report.
    let samples = OutputTimes::new(options.t_end, options.dt_out)
        .map_or(0, |times| times.len())
        .min(1 << 20);
    let (n, nc) = (model.dof(), model.constraint_count());
    let mut t = Vec::with_capacity(samples);
    // The rows of a quantity likewise, up to 2²⁴ values (128 MiB) each.
    let rows = |width: usize| Rows::with_capacity(width, samples.min((1 << 24) / width.max(1)));
    let (mut q, mut qd, mut qdd) = (rows(n), rows(n), rows(n));
    let mut multipliers = rows(nc);
    let summary = simulate_into(
        model,
        inputs,
        q0,
        qd0,
        options,
        &mut |_| {},
        &mut |sample| {
            t.push(sample.t());
            q.push(sample.q());
            qd.push(sample.qd());
            qdd.push(sample.qdd);
            multipliers.push(sample.multipliers);
            Ok(())
        },
    )?;
    Ok(Trajectory {
        t,
        q,
        qd,
        qdd,
        multipliers,
        method: summary.method,
        statistics: summary.statistics,
        constraints: summary.constraints,
    })
}

/// Simulates a compiled model from `(q0, qd0)` at t = 0 under `inputs`.
pub fn simulate<M, const N: usize, const NU: usize>(
    model: &M,
    inputs: &[Signal; NU],
    q0: [f64; N],
    qd0: [f64; N],
    options: &Options,
) -> Result<Trajectory, SimulationError>
where
    M: Lagrangian<N, NU> + Clone + Send + Sync + 'static,
{
    simulate_dyn(&Erased(model.clone()), inputs, &q0, &qd0, options)
}

/// A model error during integration: a forcing that stops being finite along the way is the
/// solution diverging.
fn model_error(e: ModelError) -> SimulationError {
    match e {
        ModelError::NonFiniteForcing { t, .. } => SimulationError::Diverged { t },
        other => SimulationError::Model(other),
    }
}

fn output_error(e: std::io::Error) -> SimulationError {
    SimulationError::Output {
        message: e.to_string(),
    }
}

/// Classical RK4 with step `h` (shortened to land on each output time).
fn rk4(
    sys: &FirstOrder<'_>,
    y0: &[f64],
    times: &OutputTimes,
    h: f64,
    progress: &mut dyn FnMut(f64),
    sink: &mut dyn FnMut(f64, &[f64]) -> std::io::Result<()>,
) -> Result<usize, SimulationError> {
    let n2 = sys.len();
    let mut y = y0.to_vec();
    let (mut k1, mut k2, mut k3, mut k4, mut tmp) = (
        vec![0.0; n2],
        vec![0.0; n2],
        vec![0.0; n2],
        vec![0.0; n2],
        vec![0.0; n2],
    );
    sink(times.get(0), &y).map_err(output_error)?;
    let mut t = times.get(0);
    let mut steps = 0;
    for i in 1..times.len() {
        let target = times.get(i);
        while t < target {
            let dt = h.min(target - t);
            // A stage whose state is no longer finite means the run diverged.
            let step = |y: &[f64], k: &[f64], c: f64, tmp: &mut [f64]| {
                for i in 0..n2 {
                    tmp[i] = y[i] + c * dt * k[i];
                }
                if tmp.iter().all(|v| v.is_finite()) {
                    Ok(())
                } else {
                    Err(SimulationError::Diverged { t })
                }
            };
            sys.rhs(t, &y, &mut k1).map_err(model_error)?;
            step(&y, &k1, 0.5, &mut tmp)?;
            sys.rhs(t + 0.5 * dt, &tmp, &mut k2).map_err(model_error)?;
            step(&y, &k2, 0.5, &mut tmp)?;
            sys.rhs(t + 0.5 * dt, &tmp, &mut k3).map_err(model_error)?;
            step(&y, &k3, 1.0, &mut tmp)?;
            sys.rhs(t + dt, &tmp, &mut k4).map_err(model_error)?;
            for i in 0..n2 {
                y[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
            t = if target - t <= h { target } else { t + dt };
            steps += 1;
            if y.iter().any(|v| !v.is_finite()) {
                return Err(SimulationError::Diverged { t });
            }
            sys.project(t, &mut y).map_err(model_error)?;
        }
        sink(target, &y).map_err(output_error)?;
        progress(target);
    }
    Ok(steps)
}
