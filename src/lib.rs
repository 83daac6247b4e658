//! biovib: a symbolic-to-numeric model compiler for the biomechanics of vibration.
//!
//! Write a model as its kinetic energy T, potential energy V and Rayleigh dissipation D in
//! plain Rust inside a [`lagrangian`] module; the macro derives the equations of motion at
//! compile time (Lagrange's equations of the second kind) and generates allocation-free code
//! for the mass matrix, the forcing, the input forces and the linearisation. This crate
//! re-exports the engine ([`biovib_core`]), the macro and the seed report's model library
//! ([`models`]), and provides the `biovib` command.

#![warn(missing_docs)]
#![doc = include_str!("../README.md")]

pub use biovib_core;
pub use biovib_core::{
    DynModel, DynState, EquationText, Erased, Lagrangian, LinearSystem, Linearization, ModelError,
    ParamField, Scalar, State, Structure, analysis, catalog, lagrange, nalgebra, symbolic,
};
pub use biovib_macros::lagrangian;
pub use models;

pub mod cli;
pub mod plot;
pub mod report;
pub mod testing;
