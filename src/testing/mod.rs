//! Test helpers for a model's author: compare the generated equations with a hand derivation
//! at random states and parameter sets, and say where they differ most ([`compare_with_hand`]);
//! check them against automatic differentiation of the energies ([`check_with_oracle`],
//! [`oracle`]).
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

pub mod oracle;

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

/// How far the generated equations are from the oracle's at a state: the worst entry.
#[derive(Clone, Debug, PartialEq)]
pub struct OracleCheck {
    /// `"M"`, `"f"`, `"F_u"`, `"K"`, `"C"`, `"B_u"`, `"B_ud"` or `"B_udd"`.
    pub quantity: &'static str,
    /// Row and column (column 0 for a vector).
    pub entry: (usize, usize),
    /// The generated value.
    pub generated: f64,
    /// The oracle's value.
    pub oracle: f64,
    /// Their difference relative to the quantity's scale (see [`check_with_oracle`]).
    pub relative: f64,
}

impl OracleCheck {
    /// Panics, naming the entry, when the relative difference exceeds `tolerance`.
    pub fn assert_within(&self, tolerance: f64) {
        if self.relative > tolerance || self.relative.is_nan() {
            panic!(
                "{}[{}, {}]: generated {} vs oracle {} (relative {:.2e} > {tolerance:e})",
                self.quantity,
                self.entry.0,
                self.entry.1,
                self.generated,
                self.oracle,
                self.relative
            );
        }
    }
}

/// `model`'s generated M, f, input forces and linearisation (K, C, B_u, B_u̇, B_ü) at `s`
/// against the equations assembled from exact derivatives of its energies (hyper-dual
/// numbers on the generic twin the macro emits, independent of the symbolic engine; see
/// [`oracle`]). M is compared relative to its largest entry; f and F_u relative to the larger
/// of their own and of M q̈ (their terms' size); K, C and the B's relative to the largest entry
/// of M, C and K.
pub fn check_with_oracle<M, const N: usize, const NU: usize>(
    model: &M,
    s: &crate::State<N, NU>,
) -> Result<OracleCheck, ModelError>
where
    M: crate::Lagrangian<N, NU> + crate::biovib_core::Energies<N, NU>,
{
    use oracle::{LinVar, Point};
    let (m, f) = model.mass_and_forcing(s);
    let qdd = model.accelerations(s)?;
    let fu = model.input_forces(s, &qdd);
    let lin = model.linearize(s, &qdd);
    let z = Point::of(s, &qdd);
    let o = oracle::equations(model, &z);
    let mut worst = OracleCheck {
        quantity: "M",
        entry: (0, 0),
        generated: 0.0,
        oracle: 0.0,
        relative: 0.0,
    };
    let mut consider = |quantity, entry, generated: f64, want: f64, scale: f64| {
        let relative = (generated - want).abs() / scale.max(f64::MIN_POSITIVE);
        let relative = if relative.is_nan() {
            f64::INFINITY
        } else {
            relative
        };
        if relative > worst.relative {
            worst = OracleCheck {
                quantity,
                entry,
                generated,
                oracle: want,
                relative,
            };
        }
    };
    let m_scale = m.amax();
    let inertial = m_scale * qdd.amax();
    for i in 0..N {
        for j in 0..N {
            consider("M", (i, j), m[(i, j)], o.mass[i][j], m_scale);
        }
    }
    let f_scale = o.forcing.iter().fold(inertial, |a, v| a.max(v.abs()));
    for i in 0..N {
        consider("f", (i, 0), f[i], o.forcing[i], f_scale);
    }
    let fu_scale = o.input_forces.iter().fold(inertial, |a, v| a.max(v.abs()));
    for k in 0..NU {
        consider("F_u", (k, 0), fu[k], o.input_forces[k], fu_scale);
    }
    let dyn_scale = lin.m.amax().max(lin.c.amax()).max(lin.k.amax());
    for j in 0..N {
        let kj = oracle::residual_derivative(model, &z, LinVar::Q(j));
        let cj = oracle::residual_derivative(model, &z, LinVar::V(j));
        for i in 0..N {
            consider("K", (i, j), lin.k[(i, j)], kj[i], dyn_scale);
            consider("C", (i, j), lin.c[(i, j)], cj[i], dyn_scale);
        }
    }
    for k in 0..NU {
        for (name, b, x) in [
            ("B_u", &lin.b_u, LinVar::U(k)),
            ("B_ud", &lin.b_ud, LinVar::Du(k)),
            ("B_udd", &lin.b_udd, LinVar::Ddu(k)),
        ] {
            let col = oracle::residual_derivative(model, &z, x);
            for i in 0..N {
                consider(name, (i, k), b[(i, k)], -col[i], dyn_scale);
            }
        }
    }
    Ok(worst)
}
