//! Lagrange's equations of the second kind, derived symbolically.
//!
//! With coordinates q, prescribed inputs u(t), kinetic energy T, potential energy V and
//! Rayleigh dissipation D, the equations of motion
//! `d/dt(∂T/∂q̇) − ∂T/∂q + ∂V/∂q + ∂D/∂q̇ = 0` are put in the form `M q̈ = f` with
//!
//! - `M = ∂²T/∂q̇∂q̇` (T must be at most quadratic in q̇, so M does not depend on q̇),
//! - `f = ∂T/∂q − ∂V/∂q − ∂D/∂q̇ − (d/dt ∂T/∂q̇)|_{q̈=0}`, which expands to DESIGN's
//!   `∂T/∂q − (∂²T/∂q̇∂q) q̇ − (∂²T/∂q̇∂u) u̇ − (∂²T/∂q̇∂u̇) ü − ∂²T/∂q̇∂t − ∂V/∂q − ∂D/∂q̇`.
//!
//! The force that drives input k is `F_k = d/dt(∂T/∂u̇_k) − ∂T/∂u_k + ∂V/∂u_k + ∂D/∂u̇_k`; it
//! depends on q̈ and ü as well.
//!
//! Linearisation uses the residual `r(q, q̇, q̈, u, u̇, ü, t) = M q̈ − f`: about any state,
//! `M δq̈ + C δq̇ + K δq = B_u δu + B_u̇ δu̇ + B_ü δü` with `K = ∂r/∂q`, `C = ∂r/∂q̇`,
//! `B_• = −∂r/∂•`. At an equilibrium (q̇ = q̈ = 0) these are the classical stiffness and damping
//! matrices; away from one, `K` keeps the `(∂M/∂q) q̈` term, so `−M⁻¹K` and `−M⁻¹C` are exactly
//! the Jacobians `∂q̈/∂q` and `∂q̈/∂q̇` of the first-order system.
//!
//! M is never inverted symbolically.
//!
//! **Constraints.** Holonomic constraints `φ(q, u, t) = 0` (K of them) add the generalised
//! constraint forces `Φ_qᵀ λ`: `M q̈ = f + Φ_qᵀ λ` with `Φ_q q̈ = γ`, where `γ = −φ̈|_{q̈=0}`
//! collects every term of `φ̈` but `Φ_q q̈` (velocity products, u̇, ü, explicit t), and
//! `Φ_q q̇ = ν` with `ν = −(Φ_u u̇ + ∂φ/∂t)` at velocity level. The inputs feel `−Φ_uᵀ λ` on
//! top of their Lagrangian force. Linearising needs the derivatives of the constraint forces,
//! `∂(Φ_qᵀλ)/∂q`, `∂(Φ_qᵀλ)/∂u` and those of `Φ_uᵀλ`, over multiplier symbols `λ_k`.
//!
//! **Massless coordinates.** A coordinate whose row of M is zero has no inertia; it is legal
//! when its own equation `f_i = 0` involves it (through a spring or a damper), which makes the
//! system a differential-algebraic one of index 1 (a Maxwell element's internal node).

mod differentiated;
mod lowered;

use crate::symbolic::{Arena, Id, NameClash, Sym, SymbolKind};

pub use differentiated::{
    Differentiated, LinearizationMethod, SYMBOLIC_LINEARIZATION_LIMIT, SymbolValues,
};
pub use lowered::{LINEARIZATION_BLOCKS, Lowered, upper_index};

/// The symbols of a mechanical system and its energies, in one arena.
#[derive(Clone, Debug)]
pub struct System {
    /// Arena holding every expression of the system.
    pub arena: Arena,
    /// Parameter symbols, by flattened index.
    pub params: Vec<Sym>,
    /// q, by index.
    pub coords: Vec<Sym>,
    /// q̇.
    pub velocities: Vec<Sym>,
    /// q̈.
    pub accelerations: Vec<Sym>,
    /// u.
    pub inputs: Vec<Sym>,
    /// u̇.
    pub input_rates: Vec<Sym>,
    /// ü.
    pub input_accelerations: Vec<Sym>,
    /// t.
    pub time: Sym,
    /// Kinetic energy T, J.
    pub kinetic: Id,
    /// Potential energy V, J.
    pub potential: Id,
    /// Rayleigh dissipation function D, W (half the dissipated power).
    pub dissipation: Id,
    /// Constraint residuals φ_k(q, u, t) (m or rad), empty when there are none.
    pub constraints: Vec<Id>,
    /// The multiplier symbol λ_k of each constraint (declared by [`System::set_constraints`]).
    pub multipliers: Vec<Sym>,
    /// Named outputs y(q, u, t) (points, lengths, strains), empty when there are none.
    pub outputs: Vec<Id>,
}

impl System {
    /// Declares the symbols of a system with these (flattened) names; the energies start at 0.
    ///
    /// Velocities are named `NAME_dot`, accelerations `NAME_ddot`, time `t`.
    pub fn new(
        params: &[String],
        coords: &[String],
        inputs: &[String],
    ) -> Result<System, NameClash> {
        let mut arena = Arena::new();
        let time = arena.declare("t", SymbolKind::Time)?;
        let mut declare_all = |names: &[String], kind: &dyn Fn(usize) -> SymbolKind| {
            names
                .iter()
                .enumerate()
                .map(|(i, n)| arena.declare(n, kind(i)))
                .collect::<Result<Vec<Sym>, NameClash>>()
        };
        let params = declare_all(params, &SymbolKind::Param)?;
        let coord = |order| move |index| SymbolKind::Coord { index, order };
        let input = |order| move |index| SymbolKind::Input { index, order };
        let dotted = |names: &[String], s: &str| -> Vec<String> {
            names.iter().map(|n| format!("{n}{s}")).collect()
        };
        let c = declare_all(coords, &coord(0))?;
        let cd = declare_all(&dotted(coords, "_dot"), &coord(1))?;
        let cdd = declare_all(&dotted(coords, "_ddot"), &coord(2))?;
        let u = declare_all(inputs, &input(0))?;
        let ud = declare_all(&dotted(inputs, "_dot"), &input(1))?;
        let udd = declare_all(&dotted(inputs, "_ddot"), &input(2))?;
        let zero = arena.zero();
        Ok(System {
            arena,
            params,
            coords: c,
            velocities: cd,
            accelerations: cdd,
            inputs: u,
            input_rates: ud,
            input_accelerations: udd,
            time,
            kinetic: zero,
            potential: zero,
            dissipation: zero,
            constraints: Vec::new(),
            multipliers: Vec::new(),
            outputs: Vec::new(),
        })
    }

    /// Sets the constraint residuals φ and declares a multiplier symbol for each. Their names,
    /// `λ[k]`, are not identifiers, so they clash with nothing a model declares.
    pub fn set_constraints(&mut self, phi: Vec<Id>) {
        for k in self.multipliers.len()..phi.len() {
            let sym = self
                .arena
                .declare(&format!("λ[{k}]"), SymbolKind::Multiplier(k))
                .expect("multiplier names are not identifiers");
            self.multipliers.push(sym);
        }
        self.multipliers.truncate(phi.len());
        self.constraints = phi;
    }

    /// The symbol with meaning `kind` (`None`: the system has none such).
    pub fn symbol(&self, kind: SymbolKind) -> Option<Sym> {
        self.arena.symbol_of_kind(kind)
    }

    /// The meaning of a symbol of this system.
    pub fn kind_of(&self, s: Sym) -> SymbolKind {
        self.arena.symbol(s).kind
    }

    /// Number of coordinates.
    pub fn dof(&self) -> usize {
        self.coords.len()
    }

    /// Derives the equations of motion, the input forces and the linearisation.
    // Index loops mirror the formulas (M_ij, f_i) over several parallel arrays.
    #[allow(clippy::needless_range_loop)]
    pub fn derive(&mut self) -> Result<Equations, DeriveError> {
        self.derive_within(crate::symbolic::MAX_NODES)
    }

    /// [`System::derive`], stopping with [`DeriveError::TooLarge`] past `max_nodes` nodes.
    #[allow(clippy::needless_range_loop)]
    pub fn derive_within(&mut self, max_nodes: usize) -> Result<Equations, DeriveError> {
        let n = self.dof();
        let a = &mut self.arena;
        let is_velocity = |k: &SymbolKind| matches!(k, SymbolKind::Coord { order: 1, .. });
        let momenta: Vec<Id> = self
            .velocities
            .iter()
            .map(|&v| a.diff(self.kinetic, v))
            .collect();

        let mut mass = vec![vec![a.zero(); n]; n];
        for i in 0..n {
            for j in i..n {
                let m = a.diff(momenta[i], self.velocities[j]);
                let m = a.expand(m);
                if let Some(s) = a
                    .free_symbols(&[m])
                    .into_iter()
                    .find(|&s| matches!(a.symbol(s).kind, SymbolKind::Coord { order: 1.., .. }))
                {
                    return Err(DeriveError::NotQuadratic {
                        row: a.symbol(self.velocities[i]).name.clone(),
                        column: a.symbol(self.velocities[j]).name.clone(),
                        depends_on: a.symbol(s).name.clone(),
                    });
                }
                mass[i][j] = m;
                mass[j][i] = m;
            }
        }

        if a.len() > max_nodes {
            return Err(DeriveError::TooLarge {
                nodes: a.len(),
                stage: "the mass matrix",
            });
        }
        let massless: Vec<usize> = (0..n)
            .filter(|&i| (0..n).all(|j| a.is_num(mass[i][j], 0.0)))
            .collect();
        if let Some(&i) = massless.first()
            && !self.constraints.is_empty()
        {
            return Err(DeriveError::MasslessWithConstraints {
                coordinate: a.symbol(self.coords[i]).name.clone(),
            });
        }
        let mut forcing = Vec::with_capacity(n);
        for i in 0..n {
            let dt_q = a.diff(self.kinetic, self.coords[i]);
            let dv_q = a.diff(self.potential, self.coords[i]);
            let dd_v = a.diff(self.dissipation, self.velocities[i]);
            let dp_dt = a.time_derivative_skipping(momenta[i], is_velocity);
            let terms = [dv_q, dd_v, dp_dt].map(|t| a.neg(t));
            forcing.push(a.add([dt_q, terms[0], terms[1], terms[2]]));
        }
        // A massless coordinate is determined by its own equation f_i = 0 only if f_i involves
        // it, through its velocity (a damper) or its position (a spring).
        for &i in &massless {
            let involves = |a: &mut Arena, s: Sym| {
                let d = a.diff(forcing[i], s);
                let d = a.expand(d);
                !a.is_num(d, 0.0)
            };
            if !involves(a, self.velocities[i]) && !involves(a, self.coords[i]) {
                return Err(DeriveError::NoInertia {
                    coordinate: a.symbol(self.coords[i]).name.clone(),
                });
            }
        }
        let constraint = self.derive_constraints(max_nodes)?;
        let output = self.derive_outputs(max_nodes)?;
        let a = &mut self.arena;

        let mut input_forces = Vec::with_capacity(self.inputs.len());
        for k in 0..self.inputs.len() {
            let (u, ud) = (self.inputs[k], self.input_rates[k]);
            let p = a.diff(self.kinetic, ud);
            let dp_dt = a.time_derivative(p);
            let dt_u = a.diff(self.kinetic, u);
            let ndt_u = a.neg(dt_u);
            let dv_u = a.diff(self.potential, u);
            let dd_ud = a.diff(self.dissipation, ud);
            input_forces.push(a.add([dp_dt, ndt_u, dv_u, dd_ud]));
        }
        if let Some(s) = a
            .free_symbols(&input_forces)
            .into_iter()
            .find(|&s| matches!(a.symbol(s).kind, SymbolKind::Input { order: 3.., .. }))
        {
            return Err(DeriveError::InputTooRough {
                name: a.symbol(s).name.clone(),
            });
        }

        if a.len() > max_nodes {
            return Err(DeriveError::TooLarge {
                nodes: a.len(),
                stage: "the forcing and input forces",
            });
        }
        let residual: Vec<Id> = (0..n)
            .map(|i| {
                let mut terms: Vec<Id> = (0..n)
                    .map(|j| {
                        let qdd = a.sym(self.accelerations[j]);
                        a.mul([mass[i][j], qdd])
                    })
                    .collect();
                terms.push(a.neg(forcing[i]));
                a.add(terms)
            })
            .collect();
        let jac = |a: &mut Arena, syms: &[Sym], negate: bool| -> Vec<Vec<Id>> {
            residual
                .iter()
                .map(|&r| {
                    syms.iter()
                        .map(|&s| {
                            let d = a.diff(r, s);
                            if negate { a.neg(d) } else { d }
                        })
                        .collect()
                })
                .collect()
        };
        let stiffness = jac(a, &self.coords, false);
        let damping = jac(a, &self.velocities, false);
        let input_u = jac(a, &self.inputs, true);
        let input_ud = jac(a, &self.input_rates, true);
        let input_udd = jac(a, &self.input_accelerations, true);
        // Linearised input forces: F_u ≈ F₀ + G_q δq + G_q̇ δq̇ + G_q̈ δq̈ + H_u δu + H_u̇ δu̇ + H_ü δü.
        let force_jac = |a: &mut Arena, syms: &[Sym]| -> Vec<Vec<Id>> {
            input_forces
                .iter()
                .map(|&f| syms.iter().map(|&s| a.diff(f, s)).collect())
                .collect()
        };
        if a.len() > max_nodes {
            return Err(DeriveError::TooLarge {
                nodes: a.len(),
                stage: "the linearisation",
            });
        }
        let force_q = force_jac(a, &self.coords);
        let force_qd = force_jac(a, &self.velocities);
        let force_qdd = force_jac(a, &self.accelerations);
        let force_u = force_jac(a, &self.inputs);
        let force_ud = force_jac(a, &self.input_rates);
        let force_udd = force_jac(a, &self.input_accelerations);

        // The derivatives stay as the chain and product rules give them: evaluated, they are
        // as accurate as the energies as written (an expanded `k·x − k·l0` loses the digits
        // of a small `x − l0`). M alone is expanded, which collapses `sin² + cos²` and is
        // exact. [`Equations::presented`] gives the forms that read like hand work.
        Ok(Equations {
            massless,
            constraint,
            output,
            mass,
            forcing,
            input_forces,
            stiffness,
            damping,
            input_u,
            input_ud,
            input_udd,
            force_q,
            force_qd,
            force_qdd,
            force_u,
            force_ud,
            force_udd,
        })
    }
}

impl System {
    /// The constraint blocks of [`ConstraintEquations`] (all empty without constraints).
    fn derive_constraints(&mut self, max_nodes: usize) -> Result<ConstraintEquations, DeriveError> {
        let (n, k) = (self.dof(), self.constraints.len());
        if k > n {
            return Err(DeriveError::TooManyConstraints { count: k, dof: n });
        }
        let a = &mut self.arena;
        let phi = self.constraints.clone();
        let jacobian = |a: &mut Arena, of: &[Id], by: &[Sym]| -> Vec<Vec<Id>> {
            of.iter()
                .map(|&e| by.iter().map(|&s| a.diff(e, s)).collect())
                .collect()
        };
        let jac_q = jacobian(a, &phi, &self.coords);
        if let Some(index) = (0..k).find(|&i| {
            jac_q[i].iter().all(|&d| {
                let d = a.expand(d);
                a.is_num(d, 0.0)
            })
        }) {
            return Err(DeriveError::ConstraintWithoutCoordinates { index });
        }
        let jac_u = jacobian(a, &phi, &self.inputs);
        let is_position = |s: &SymbolKind| matches!(s, SymbolKind::Coord { order: 0, .. });
        let is_velocity = |s: &SymbolKind| matches!(s, SymbolKind::Coord { order: 1, .. });
        let mut rate = Vec::with_capacity(k);
        let mut gamma = Vec::with_capacity(k);
        for &e in &phi {
            // ν = −(φ̇ without Φ_q q̇); γ = −(φ̈ without Φ_q q̈).
            let partial = a.time_derivative_skipping(e, is_position);
            rate.push(a.neg(partial));
            let full = a.time_derivative(e);
            let second = a.time_derivative_skipping(full, is_velocity);
            gamma.push(a.neg(second));
        }
        if a.len() > max_nodes {
            return Err(DeriveError::TooLarge {
                nodes: a.len(),
                stage: "the constraints",
            });
        }
        // The constraint forces Φ_qᵀλ on the coordinates and Φ_uᵀλ on the inputs, and their
        // derivatives.
        let lambda: Vec<Id> = self.multipliers.iter().map(|&l| a.sym(l)).collect();
        let weighted = |a: &mut Arena, jac: &[Vec<Id>], columns: usize| -> Vec<Id> {
            (0..columns)
                .map(|j| {
                    let terms: Vec<Id> = (0..k).map(|i| a.mul([jac[i][j], lambda[i]])).collect();
                    a.add(terms)
                })
                .collect()
        };
        let on_coords = weighted(a, &jac_q, n);
        let on_inputs = weighted(a, &jac_u, self.inputs.len());
        let force_q = jacobian(a, &on_coords, &self.coords);
        let force_u = jacobian(a, &on_coords, &self.inputs);
        let input_q = jacobian(a, &on_inputs, &self.coords);
        let input_u = jacobian(a, &on_inputs, &self.inputs);
        Ok(ConstraintEquations {
            phi,
            jac_q,
            jac_u,
            rate,
            gamma,
            force_q,
            force_u,
            input_q,
            input_u,
        })
    }
}

impl System {
    /// The outputs' rates and linearisation (all empty without outputs).
    fn derive_outputs(&mut self, max_nodes: usize) -> Result<OutputEquations, DeriveError> {
        let a = &mut self.arena;
        let y = self.outputs.clone();
        // Total time derivatives: ẏ reads q̇, u̇ and t; ÿ reads q̈ and ü as well.
        let yd: Vec<Id> = y.iter().map(|&e| a.time_derivative(e)).collect();
        let ydd: Vec<Id> = yd.iter().map(|&e| a.time_derivative(e)).collect();
        if let Some(s) = a
            .free_symbols(&ydd)
            .into_iter()
            .find(|&s| matches!(a.symbol(s).kind, SymbolKind::Input { order: 3.., .. }))
        {
            return Err(DeriveError::InputTooRough {
                name: a.symbol(s).name.clone(),
            });
        }
        let jac = |a: &mut Arena, by: &[Sym]| -> Vec<Vec<Id>> {
            y.iter()
                .map(|&e| by.iter().map(|&s| a.diff(e, s)).collect())
                .collect()
        };
        let jac_q = jac(a, &self.coords);
        let jac_u = jac(a, &self.inputs);
        if a.len() > max_nodes {
            return Err(DeriveError::TooLarge {
                nodes: a.len(),
                stage: "the outputs",
            });
        }
        Ok(OutputEquations {
            y,
            yd,
            ydd,
            jac_q,
            jac_u,
        })
    }
}

/// The derived outputs: y, ẏ, ÿ (total time derivatives) and the Jacobians `∂y/∂q`, `∂y/∂u`,
/// which linearise them about a rest state (where `δy = Y_q δq + Y_u δu` and
/// `δÿ = Y_q δq̈ + Y_u δü`).
#[derive(Clone, PartialEq, Eq, Debug, Default)]
pub struct OutputEquations {
    /// y.
    pub y: Vec<Id>,
    /// ẏ.
    pub yd: Vec<Id>,
    /// ÿ.
    pub ydd: Vec<Id>,
    /// ∂y/∂q, n_y × N.
    pub jac_q: Vec<Vec<Id>>,
    /// ∂y/∂u, n_y × m.
    pub jac_u: Vec<Vec<Id>>,
}

impl OutputEquations {
    /// Number of outputs.
    pub fn count(&self) -> usize {
        self.y.len()
    }
}

/// The derived constraint equations: `M q̈ = f + Φ_qᵀλ`, `Φ_q q̈ = γ`, `Φ_q q̇ = ν` (see the
/// module documentation). Every block is empty for a model without constraints.
#[derive(Clone, PartialEq, Eq, Debug, Default)]
pub struct ConstraintEquations {
    /// φ, K.
    pub phi: Vec<Id>,
    /// Φ_q = ∂φ/∂q, K × N.
    pub jac_q: Vec<Vec<Id>>,
    /// Φ_u = ∂φ/∂u, K × m.
    pub jac_u: Vec<Vec<Id>>,
    /// ν = −(Φ_u u̇ + ∂φ/∂t), K.
    pub rate: Vec<Id>,
    /// γ = −φ̈|_{q̈=0}, K.
    pub gamma: Vec<Id>,
    /// ∂(Φ_qᵀλ)/∂q, N × N (reads the multipliers).
    pub force_q: Vec<Vec<Id>>,
    /// ∂(Φ_qᵀλ)/∂u, N × m.
    pub force_u: Vec<Vec<Id>>,
    /// ∂(Φ_uᵀλ)/∂q, m × N.
    pub input_q: Vec<Vec<Id>>,
    /// ∂(Φ_uᵀλ)/∂u, m × m.
    pub input_u: Vec<Vec<Id>>,
}

impl ConstraintEquations {
    /// Number of constraints.
    pub fn count(&self) -> usize {
        self.phi.len()
    }
}

/// The smallest subexpression of the kinetic energy `t` that is more than quadratic in the
/// velocities (a power above 2, a product of three, a function of a velocity), if any: what
/// an error about a non-quadratic T points at.
pub fn beyond_quadratic(a: &Arena, t: Id) -> Option<Id> {
    use crate::symbolic::Node;
    const INF: u32 = u32::MAX;
    let mut degree: rustc_hash::FxHashMap<Id, u32> = Default::default();
    for id in a.topological(&[t]) {
        let d = |x: &Id| degree[x];
        let deg = match a.node(id) {
            Node::Num(_) => 0,
            Node::Sym(s) => u32::from(matches!(
                a.symbol(*s).kind,
                SymbolKind::Coord { order: 1, .. }
            )),
            Node::Add(ops) => ops.iter().map(d).max().unwrap_or(0),
            Node::Mul(ops) => ops.iter().map(d).fold(0u32, u32::saturating_add),
            Node::Pow(b, e) => match (d(b), a.as_num(*e)) {
                (0, _) => 0,
                (db, Some(n)) if n >= 0.0 && n.fract() == 0.0 && n <= 64.0 => {
                    db.saturating_mul(n as u32)
                }
                _ => INF,
            },
            other => {
                let children = a.children(id);
                if children.iter().any(|c| degree[c] > 0) {
                    match other {
                        Node::If(c, x, y) if degree[c] == 0 => d(x).max(d(y)),
                        Node::Max(x, y) | Node::Min(x, y) if d(x) == 0 && d(y) == 0 => 0,
                        _ => INF,
                    }
                } else {
                    0
                }
            }
        };
        if deg > 2 {
            return Some(id);
        }
        degree.insert(id, deg);
    }
    None
}

/// The derived equations of a [`System`], as expressions in its arena.
#[derive(Clone, PartialEq, Eq, Debug)]
pub struct Equations {
    /// The coordinates without inertia (zero rows of M), ascending.
    pub massless: Vec<usize>,
    /// The constraint blocks (empty without constraints).
    pub constraint: ConstraintEquations,
    /// The outputs and their rates (empty without outputs).
    pub output: OutputEquations,
    /// Mass matrix M (symmetric), n × n, expanded.
    pub mass: Vec<Vec<Id>>,
    /// Forcing f with M q̈ = f, n.
    pub forcing: Vec<Id>,
    /// Force driving each input, F_u; depends on q̈ and ü.
    pub input_forces: Vec<Id>,
    /// K = ∂(M q̈ − f)/∂q, n × n; depends on q̈.
    pub stiffness: Vec<Vec<Id>>,
    /// C = ∂(M q̈ − f)/∂q̇, n × n.
    pub damping: Vec<Vec<Id>>,
    /// B_u = −∂(M q̈ − f)/∂u, n × m.
    pub input_u: Vec<Vec<Id>>,
    /// B_u̇ = −∂(M q̈ − f)/∂u̇, n × m.
    pub input_ud: Vec<Vec<Id>>,
    /// B_ü = −∂(M q̈ − f)/∂ü, n × m.
    pub input_udd: Vec<Vec<Id>>,
    /// ∂F_u/∂q, m × n.
    pub force_q: Vec<Vec<Id>>,
    /// ∂F_u/∂q̇, m × n.
    pub force_qd: Vec<Vec<Id>>,
    /// ∂F_u/∂q̈, m × n.
    pub force_qdd: Vec<Vec<Id>>,
    /// ∂F_u/∂u, m × m.
    pub force_u: Vec<Vec<Id>>,
    /// ∂F_u/∂u̇, m × m.
    pub force_ud: Vec<Vec<Id>>,
    /// ∂F_u/∂ü, m × m.
    pub force_udd: Vec<Vec<Id>>,
}

/// The printed forms of the equations of motion (see [`Equations::presented`]).
#[derive(Clone, PartialEq, Eq, Debug)]
pub struct Presented {
    /// M, n × n.
    pub mass: Vec<Vec<Id>>,
    /// f, n.
    pub forcing: Vec<Id>,
    /// F_u, m.
    pub input_forces: Vec<Id>,
}

impl Equations {
    /// The forms to print of M, f and F_u: each expression expanded and rewritten as a person
    /// writes it (angle sums contracted, common factors collected; see [`Arena::present`]), or
    /// as derived when its expansion is more than twice as large (deeply nested models, whose
    /// expansion grows much faster than the model).
    pub fn presented(&self, a: &mut Arena) -> Presented {
        let mut show = |e: Id| {
            let x = a.present(e);
            if a.dag_weight(&[x]) <= 2 * a.dag_weight(&[e]) + 64 {
                x
            } else {
                e
            }
        };
        Presented {
            mass: self
                .mass
                .iter()
                .map(|row| row.iter().map(|&e| show(e)).collect())
                .collect(),
            forcing: self.forcing.iter().map(|&e| show(e)).collect(),
            input_forces: self.input_forces.iter().map(|&e| show(e)).collect(),
        }
    }

    /// The linearisation's blocks after M, in the order of [`LINEARIZATION_BLOCKS`].
    pub fn linearization_blocks(&self) -> [&Vec<Vec<Id>>; 11] {
        [
            &self.damping,
            &self.stiffness,
            &self.input_u,
            &self.input_ud,
            &self.input_udd,
            &self.force_q,
            &self.force_qd,
            &self.force_qdd,
            &self.force_u,
            &self.force_ud,
            &self.force_udd,
        ]
    }
}

/// Why a system's equations cannot be derived.
#[derive(Clone, PartialEq, Eq, Debug, thiserror::Error)]
pub enum DeriveError {
    /// ∂²T/∂q̇ᵢ∂q̇ⱼ depends on a velocity: T is not at most quadratic in the velocities.
    #[error(
        "the kinetic energy must be at most quadratic in the velocities, but \
         ∂²T/∂{row}∂{column} still depends on {depends_on}"
    )]
    NotQuadratic {
        /// Velocity of the row.
        row: String,
        /// Velocity of the column.
        column: String,
        /// The velocity the second derivative still depends on.
        depends_on: String,
    },
    /// The input force needs a third time derivative of an input, which is not supplied.
    #[error(
        "the force driving an input needs {name}, a time derivative of an input beyond \
         the second; the kinetic energy may depend on inputs and their first derivatives only"
    )]
    InputTooRough {
        /// The derivative's name.
        name: String,
    },
    /// A coordinate has no inertia (its row of M is zero) and nothing else determines it:
    /// its own equation involves neither its position nor its velocity.
    #[error(
        "the coordinate `{coordinate}` has no inertia and nothing determines it: its velocity \
         appears nowhere in the kinetic energy, and no spring or damper acts on it (give it a \
         mass, or connect it through the potential energy or the dissipation)"
    )]
    NoInertia {
        /// The coordinate.
        coordinate: String,
    },
    /// A model with constraints has a massless coordinate (not supported together).
    #[error(
        "the coordinate `{coordinate}` has no inertia; massless coordinates are not supported \
         in a model with constraints (give it a mass, or eliminate it)"
    )]
    MasslessWithConstraints {
        /// The coordinate.
        coordinate: String,
    },
    /// More constraints than coordinates.
    #[error("{count} constraints on {dof} coordinates: at most one constraint per coordinate")]
    TooManyConstraints {
        /// Constraints.
        count: usize,
        /// Coordinates.
        dof: usize,
    },
    /// A constraint does not involve the coordinates (it would constrain the inputs or time).
    #[error(
        "constraint {index} does not involve the coordinates: its residual depends only on the \
         parameters, inputs or time"
    )]
    ConstraintWithoutCoordinates {
        /// The constraint's index (0-based).
        index: usize,
    },
    /// The derivation grew beyond its node limit.
    #[error(
        "deriving {stage} grew the model's expressions to {nodes} nodes, more than biovib \
         handles; simplify the model"
    )]
    TooLarge {
        /// Nodes reached.
        nodes: usize,
        /// Where the derivation was.
        stage: &'static str,
    },
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::symbolic::parse;

    fn names(v: &[&str]) -> Vec<String> {
        v.iter().map(|s| s.to_string()).collect()
    }

    /// Base-excited oscillator in absolute coordinates: m ẍ = −k (x − u) − c (ẋ − u̇).
    #[test]
    fn base_excited_oscillator() {
        let mut s = System::new(&names(&["m", "k", "c"]), &names(&["x"]), &names(&["u"])).unwrap();
        s.kinetic = parse(&mut s.arena, "0.5*m*x_dot^2").unwrap();
        s.potential = parse(&mut s.arena, "0.5*k*(x - u)^2").unwrap();
        s.dissipation = parse(&mut s.arena, "0.5*c*(x_dot - u_dot)^2").unwrap();
        let eq = s.derive().unwrap();
        let a = &mut s.arena;
        let m = parse(a, "m").unwrap();
        assert_eq!(eq.mass[0][0], m);
        let f = parse(a, "-k*(x - u) - c*(x_dot - u_dot)").unwrap();
        let vals = |sym: Sym| 0.1 + sym.index() as f64 * 0.37;
        assert!((a.eval(eq.forcing[0], &vals) - a.eval(f, &vals)).abs() < 1e-14);
        let k = parse(a, "k").unwrap();
        assert_eq!(eq.stiffness[0][0], k);
        let c = parse(a, "c").unwrap();
        assert_eq!(eq.damping[0][0], c);
        assert_eq!(eq.input_u[0][0], k);
        assert_eq!(eq.input_ud[0][0], c);
        // Force on the base: k (u − x) + c (u̇ − ẋ).
        let fu = parse(a, "k*(u - x) + c*(u_dot - x_dot)").unwrap();
        assert!((a.eval(eq.input_forces[0], &vals) - a.eval(fu, &vals)).abs() < 1e-14);
    }

    /// Relative coordinates put ü into the forcing: m (ẍ + ü) = −k x.
    #[test]
    fn inputs_in_the_kinetic_energy() {
        let mut s = System::new(&names(&["m", "k"]), &names(&["x"]), &names(&["u"])).unwrap();
        s.kinetic = parse(&mut s.arena, "0.5*m*(x_dot + u_dot)^2").unwrap();
        s.potential = parse(&mut s.arena, "0.5*k*x^2").unwrap();
        let eq = s.derive().unwrap();
        let a = &mut s.arena;
        let f = parse(a, "-k*x - m*u_ddot").unwrap();
        let vals = |sym: Sym| 0.3 + sym.index() as f64 * 0.11;
        assert!((a.eval(eq.forcing[0], &vals) - a.eval(f, &vals)).abs() < 1e-14);
        let m = parse(a, "m").unwrap();
        assert_eq!(eq.input_udd[0][0], a.neg(m));
        // The base feels m (ẍ + ü).
        let fu = parse(a, "m*(x_ddot + u_ddot)").unwrap();
        assert!((a.eval(eq.input_forces[0], &vals) - a.eval(fu, &vals)).abs() < 1e-14);
    }

    #[test]
    fn cubic_kinetic_energy_is_refused() {
        let mut s = System::new(&names(&["m"]), &names(&["x"]), &[]).unwrap();
        s.kinetic = parse(&mut s.arena, "m*x_dot^3").unwrap();
        let e = s.derive().unwrap_err();
        assert!(matches!(e, DeriveError::NotQuadratic { .. }));
        assert!(e.to_string().contains("x_dot"));
    }

    /// Pendulum: K about the hanging equilibrium is m g l; about a moving state it keeps the
    /// ∂M/∂q q̈ and centripetal terms.
    #[test]
    fn pendulum_linearisation() {
        let mut s = System::new(&names(&["m", "l", "g"]), &names(&["th"]), &[]).unwrap();
        s.kinetic = parse(&mut s.arena, "0.5*m*l^2*th_dot^2").unwrap();
        s.potential = parse(&mut s.arena, "-m*g*l*cos(th)").unwrap();
        let eq = s.derive().unwrap();
        let a = &mut s.arena;
        let k = parse(a, "m*g*l*cos(th)").unwrap();
        assert_eq!(eq.stiffness[0][0], k);
    }

    #[test]
    fn names_must_be_distinct() {
        assert!(System::new(&names(&["x"]), &names(&["x"]), &[]).is_err());
        assert!(System::new(&names(&["x_dot"]), &names(&["x"]), &[]).is_err());
        assert!(System::new(&names(&["t"]), &names(&["x"]), &[]).is_err());
    }
}
