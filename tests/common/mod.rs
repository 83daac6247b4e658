//! Shared test support.
#![allow(dead_code)]

#[macro_use]
pub mod chain8;
pub mod chain8_cartesian;
pub mod constrained;
pub mod elbow_hand;
pub mod test_models;
