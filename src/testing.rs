//! Test helpers for a model's author: compare the generated equations with a hand derivation
//! at random states and parameter sets, and say where they differ most.
//!
//! ```
//! use biovib::testing::{HandDerivation, Sampling, compare_with_hand};
//! use biovib::{DynModel, DynState, Erased};
//! use biovib::nalgebra::{DMatrix, DVector};
//!
//! // The ISO 4-DOF body model's first mass, written by hand: M[0][0] = m_0.
//! let model = biovib::models::catalog().find("body-4dof-iso").unwrap().build("published").unwrap();
//! let m0 = model.parameters().iter().position(|p| *p == "m_0").unwrap();
//! let hand = HandDerivation::new().mass(move |p: &[f64], _s: &DynState| {
//!     let mut m = DMatrix::zeros(4, 4);
//!     m[(0, 0)] = p[m0];
//!     m[(1, 1)] = p[m0 + 1];
//!     m[(2, 2)] = p[m0 + 2];
//!     m[(3, 3)] = p[m0 + 3];
//!     m
//! });
//! let agreement = compare_with_hand(model.as_ref(), &hand, &Sampling::default()).unwrap();
//! agreement.assert_within(1e-14);
//! ```

use nalgebra::{DMatrix, DVector};

use crate::{DynModel, DynState, ModelError};

/// A hand-written function of the parameters (flattened, in the model's order) and a state.
pub type HandFn<'a, T> = Box<dyn Fn(&[f64], &DynState) -> T + 'a>;
/// The same with the accelerations (for the input forces).
pub type HandFnQdd<'a, T> = Box<dyn Fn(&[f64], &DynState, &[f64]) -> T + 'a>;

/// The hand derivation to compare with: any of M, f, the input forces and K.
#[derive(Default)]
pub struct HandDerivation<'a> {
    mass: Option<HandFn<'a, DMatrix<f64>>>,
    forcing: Option<HandFn<'a, DVector<f64>>>,
    input_forces: Option<HandFnQdd<'a, DVector<f64>>>,
    stiffness: Option<HandFnQdd<'a, DMatrix<f64>>>,
}

impl<'a> HandDerivation<'a> {
    /// Nothing to compare yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// The mass matrix M (N × N).
    pub fn mass(mut self, f: impl Fn(&[f64], &DynState) -> DMatrix<f64> + 'a) -> Self {
        self.mass = Some(Box::new(f));
        self
    }

    /// The forcing f with M q̈ = f (N).
    pub fn forcing(mut self, f: impl Fn(&[f64], &DynState) -> DVector<f64> + 'a) -> Self {
        self.forcing = Some(Box::new(f));
        self
    }

    /// The forces driving the inputs at accelerations q̈ (NU).
    pub fn input_forces(
        mut self,
        f: impl Fn(&[f64], &DynState, &[f64]) -> DVector<f64> + 'a,
    ) -> Self {
        self.input_forces = Some(Box::new(f));
        self
    }

    /// The stiffness K = ∂(M q̈ − f)/∂q at accelerations q̈ (N × N).
    pub fn stiffness(mut self, f: impl Fn(&[f64], &DynState, &[f64]) -> DMatrix<f64> + 'a) -> Self {
        self.stiffness = Some(Box::new(f));
        self
    }
}

/// Where the random states and parameters come from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sampling {
    /// Number of (state, parameter set) pairs.
    pub cases: usize,
    /// Seed of the generator: the same seed, the same cases.
    pub seed: u64,
    /// Each parameter is its preset value times a factor in [1 − spread, 1 + spread].
    pub spread: f64,
    /// Coordinates: the rest guess plus up to this much (m or rad).
    pub q: f64,
    /// Velocities up to this much (m/s or rad/s).
    pub qd: f64,
    /// Inputs up to this much, their rates up to 10× and accelerations up to 100× that.
    pub u: f64,
}

impl Default for Sampling {
    fn default() -> Self {
        Sampling {
            cases: 200,
            seed: 1,
            spread: 0.2,
            q: 0.5,
            qd: 2.0,
            u: 1e-2,
        }
    }
}

/// The largest difference found.
#[derive(Clone, Debug, PartialEq)]
pub struct Mismatch {
    /// `"M"`, `"f"`, `"F_u"` or `"K"`.
    pub quantity: &'static str,
    /// Row and column of the entry (column 0 for a vector).
    pub entry: (usize, usize),
    /// The generated value.
    pub generated: f64,
    /// The hand-derived value.
    pub hand: f64,
    /// Their difference relative to the largest entry of the hand-derived quantity.
    pub relative: f64,
    /// The state.
    pub state: DynState,
    /// The parameters (flattened).
    pub parameters: Vec<f64>,
}

/// What [`compare_with_hand`] found.
#[derive(Clone, Debug, PartialEq)]
pub struct Agreement {
    /// Cases compared.
    pub cases: usize,
    /// The worst entry over all cases and quantities (`None` when nothing was compared).
    pub worst: Option<Mismatch>,
}

impl Agreement {
    /// Panics, naming the entry, state and parameters, when the worst relative difference
    /// exceeds `tolerance`.
    pub fn assert_within(&self, tolerance: f64) {
        if let Some(w) = &self.worst
            && (w.relative > tolerance || w.relative.is_nan())
        {
            panic!(
                "{}[{}, {}]: generated {} vs hand {} (relative {:.2e} > {tolerance:e}) at q = {:?}, \
                 q̇ = {:?}, u = {:?}, u̇ = {:?}, ü = {:?}, t = {}, parameters {:?}",
                w.quantity,
                w.entry.0,
                w.entry.1,
                w.generated,
                w.hand,
                w.relative,
                w.state.q,
                w.state.qd,
                w.state.u,
                w.state.ud,
                w.state.udd,
                w.state.t,
                w.parameters
            );
        }
    }
}

/// A small deterministic generator (splitmix64): reproducible cases without a dependency.
struct Cases(u64);

impl Cases {
    /// Uniform in [−1, 1).
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        2.0 * ((z >> 11) as f64 / (1u64 << 53) as f64) - 1.0
    }
}

/// Compares `model`'s generated M, f, input forces and K with `hand` at `sampling.cases`
/// random states and parameter sets around the model's current parameters. The model is left
/// as it was.
pub fn compare_with_hand(
    model: &dyn DynModel,
    hand: &HandDerivation<'_>,
    sampling: &Sampling,
) -> Result<Agreement, ModelError> {
    let mut model = model.boxed_clone();
    let (n, nu) = (model.dof(), model.input_count());
    let base = model.parameter_values();
    let mut rng = Cases(sampling.seed);
    let mut worst: Option<Mismatch> = None;
    let mut consider = |quantity: &'static str,
                        generated: &DMatrix<f64>,
                        hand: &DMatrix<f64>,
                        s: &DynState,
                        p: &[f64]|
     -> Result<(), ModelError> {
        if generated.shape() != hand.shape() {
            return Err(ModelError::WrongLength {
                what: "a hand-derived quantity (entries)",
                expected: generated.len(),
                got: hand.len(),
            });
        }
        let scale = hand.amax().max(f64::MIN_POSITIVE);
        for i in 0..hand.nrows() {
            for j in 0..hand.ncols() {
                let relative = (generated[(i, j)] - hand[(i, j)]).abs() / scale;
                let relative = if relative.is_nan() {
                    f64::INFINITY
                } else {
                    relative
                };
                if worst.as_ref().is_none_or(|w| relative > w.relative) {
                    worst = Some(Mismatch {
                        quantity,
                        entry: (i, j),
                        generated: generated[(i, j)],
                        hand: hand[(i, j)],
                        relative,
                        state: s.clone(),
                        parameters: p.to_vec(),
                    });
                }
            }
        }
        Ok(())
    };
    let column = |v: DVector<f64>| DMatrix::from_column_slice(v.len(), 1, v.as_slice());
    for _ in 0..sampling.cases {
        let p: Vec<f64> = base
            .iter()
            .map(|v| v * (1.0 + sampling.spread * rng.next()))
            .collect();
        model.set_parameter_values(&p)?;
        let rest = model.rest_guess();
        let mut s = DynState::zeros(n, nu);
        for ((q, qd), r) in s.q.iter_mut().zip(s.qd.iter_mut()).zip(&rest) {
            *q = r + sampling.q * rng.next();
            *qd = sampling.qd * rng.next();
        }
        for k in 0..nu {
            s.u[k] = sampling.u * rng.next();
            s.ud[k] = 10.0 * sampling.u * rng.next();
            s.udd[k] = 100.0 * sampling.u * rng.next();
        }
        let (mut m, mut f) = (DMatrix::zeros(n, n), DVector::zeros(n));
        model.mass_and_forcing(&s, &mut m, &mut f)?;
        if let Some(h) = &hand.mass {
            consider("M", &m, &h(&p, &s), &s, &p)?;
        }
        if let Some(h) = &hand.forcing {
            consider("f", &column(f.clone()), &column(h(&p, &s)), &s, &p)?;
        }
        if hand.input_forces.is_some() || hand.stiffness.is_some() {
            let mut qdd = vec![0.0; n];
            model.accelerations(&s, &mut qdd)?;
            if let Some(h) = &hand.input_forces {
                let mut fu = vec![0.0; nu];
                model.input_forces(&s, &qdd, &mut fu)?;
                consider(
                    "F_u",
                    &column(DVector::from_vec(fu)),
                    &column(h(&p, &s, &qdd)),
                    &s,
                    &p,
                )?;
            }
            if let Some(h) = &hand.stiffness {
                let lin = model.linearize(&s, &qdd)?;
                consider("K", &lin.k, &h(&p, &s, &qdd), &s, &p)?;
            }
        }
    }
    Ok(Agreement {
        cases: sampling.cases,
        worst,
    })
}
