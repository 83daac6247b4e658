//! biovib-core: the symbolic engine, the Lagrangian derivation and the numerical analysis
//! behind biovib.
//!
//! - [`symbolic`]: expression DAG, simplification, derivatives, CSE tape, interpreter, printers.
//! - [`lagrange`]: from T, V, D to the mass matrix, forcing, input forces and linearisation,
//!   and [`lagrange::Lowered`], the tapes both the macro and the interpreter run.
//! - `model` (feature `numerics`): the [`Lagrangian`] trait every compiled model implements,
//!   its [`State`] and its [`LinearSystem`].
//! - `analysis` (feature `numerics`): equilibrium, modes, frequency responses, signals and
//!   (feature `ode`) simulation, all on the object-safe [`DynModel`].
//! - `catalog` (feature `numerics`): models by id, with their presets.
//! - `codegen` (feature `codegen`): the model-language front end and the Rust emitter used by
//!   the `#[lagrangian]` macro.
//!
//! The derivation needs no macro: a pendulum's equation of motion from its energies,
//!
//! ```
//! use biovib_core::lagrange::System;
//! use biovib_core::symbolic::{infix, parse};
//!
//! let names = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
//! let mut s = System::new(&names(&["m", "l", "g"]), &names(&["th"]), &[]).unwrap();
//! s.kinetic = parse(&mut s.arena, "0.5*m*l^2*th_dot^2").unwrap();
//! s.potential = parse(&mut s.arena, "-m*g*l*cos(th)").unwrap();
//! let eq = s.derive().unwrap();
//! let shown = eq.presented(&mut s.arena);
//! assert_eq!(infix(&s.arena, shown.mass[0][0]), "m*l^2");
//! assert_eq!(infix(&s.arena, shown.forcing[0]), "-m*l*g*sin(th)");
//! ```

#![warn(missing_docs)]

pub mod equations;
pub mod lagrange;
pub mod lanes;
pub mod scalar;
pub mod symbolic;
pub mod units;

#[cfg(feature = "numerics")]
pub mod analysis;
#[cfg(feature = "numerics")]
pub mod catalog;

#[cfg(feature = "numerics")]
pub mod model;
#[cfg(feature = "numerics")]
mod spd;

#[cfg(feature = "codegen")]
pub mod codegen;
#[cfg(all(feature = "codegen", feature = "numerics"))]
pub mod interpreted;

pub use equations::EquationText;
pub use scalar::{Energies, Scalar};

#[cfg(feature = "numerics")]
pub use analysis::{DynModel, DynState, Erased};
#[cfg(feature = "numerics")]
pub use model::Lagrangian;
#[cfg(feature = "numerics")]
pub use model::{
    ConstraintForceJacobians, ConstraintValues, LinearAlloc, LinearSystem, Linearization,
    ModelError, OutputValues, ParamField, State, Structure, flat_unit, flat_units,
};

/// The linear-algebra crate of the generated code and of the analysis.
#[cfg(feature = "numerics")]
pub use nalgebra;
