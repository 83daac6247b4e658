//! Equilibria along a parameter: static equilibrium, constraint forces, outputs and modes at
//! each value of one parameter (a knee's flexion, a stance load, a stiffness), each
//! equilibrium searched from the one before.

use super::constraints::balancing_multipliers;
use super::dynamic::{DynModel, DynState};
use super::equilibrium::{EquilibriumError, static_equilibrium};
use super::{ModalAnalysis, ModalError, modes_of};
use crate::model::{ConstraintValues, ModelError, OutputValues};

/// Why a sweep stopped.
#[derive(Clone, PartialEq, Debug, thiserror::Error)]
pub enum SweepError {
    /// The parameter is not one of the model's (flattened names: `k_0` for an array element).
    #[error("unknown parameter '{name}' (parameters: {known})")]
    UnknownParameter {
        /// The name asked for.
        name: String,
        /// The model's parameters, comma-separated.
        known: String,
    },
    /// No equilibrium at one of the values.
    #[error("at {name} = {value}: {source}")]
    Equilibrium {
        /// The parameter.
        name: String,
        /// Its value.
        value: f64,
        /// Why.
        #[source]
        source: EquilibriumError,
    },
    /// The modes at one of the values could not be computed.
    #[error("at {name} = {value}: {source}")]
    Modes {
        /// The parameter.
        name: String,
        /// Its value.
        value: f64,
        /// Why.
        #[source]
        source: ModalError,
    },
    /// The values asked for are not a range.
    #[error(
        "a sweep needs finite, different first and last values and at least 2 points (from {from} to {to}, {points} points)"
    )]
    Range {
        /// First value.
        from: f64,
        /// Last value.
        to: f64,
        /// Number of values.
        points: usize,
    },
    /// The model could not be evaluated.
    #[error(transparent)]
    Model(#[from] ModelError),
}

/// `points` evenly spaced values from `from` to `to` (either way round), the last exactly `to`.
pub fn parameter_values(from: f64, to: f64, points: usize) -> Result<Vec<f64>, SweepError> {
    if !(from.is_finite() && to.is_finite() && from != to && points >= 2) {
        return Err(SweepError::Range { from, to, points });
    }
    let step = (to - from) / (points - 1) as f64;
    Ok((0..points)
        .map(|i| {
            if i + 1 == points {
                to
            } else {
                from + step * i as f64
            }
        })
        .collect())
}

/// The equilibrium at one value of the swept parameter.
#[derive(Clone, PartialEq, Debug)]
pub struct EquilibriumPoint {
    /// The parameter's value.
    pub value: f64,
    /// The equilibrium (at rest, inputs zero).
    pub state: DynState,
    /// The multipliers that hold it (constraint forces, in the constraints' conjugate units).
    pub multipliers: Vec<f64>,
    /// The model's outputs there.
    pub outputs: Vec<f64>,
    /// Modes about it.
    pub modes: ModalAnalysis,
}

/// The equilibria of `model` with its parameter `name` at each of `values`, in order.
///
/// The first is searched from the model's rest guess; each next one from the previous
/// equilibrium moved as the rest guess moves with the parameter (a predictor that follows a
/// prescribed posture), so a sweep follows one branch of equilibria; where Newton's method
/// fails from there, the rest guess is tried. The model's parameters
/// are restored before returning.
pub fn equilibrium_path(
    model: &mut dyn DynModel,
    name: &str,
    values: &[f64],
) -> Result<Vec<EquilibriumPoint>, SweepError> {
    let index = model
        .parameters()
        .iter()
        .position(|p| *p == name)
        .ok_or_else(|| SweepError::UnknownParameter {
            name: name.to_string(),
            known: model.parameters().join(", "),
        })?;
    let original = model.parameter_values();
    let result = sweep(model, index, name, values);
    model.set_parameter_values(&original)?;
    result
}

fn sweep(
    model: &mut dyn DynModel,
    index: usize,
    name: &str,
    values: &[f64],
) -> Result<Vec<EquilibriumPoint>, SweepError> {
    let (n, nu, k) = (model.dof(), model.input_count(), model.constraint_count());
    let mut parameters = model.parameter_values();
    let mut points: Vec<EquilibriumPoint> = Vec::with_capacity(values.len());
    let mut previous: Option<(Vec<f64>, Vec<f64>)> = None; // (equilibrium, rest guess)
    for &value in values {
        parameters[index] = value;
        model.set_parameter_values(&parameters)?;
        let rest = model.rest_guess();
        let guess = match &previous {
            Some((q, old_rest)) => q
                .iter()
                .zip(rest.iter().zip(old_rest))
                .map(|(q, (r, r0))| q + r - r0)
                .collect(),
            None => rest.clone(),
        };
        let at = |source| SweepError::Equilibrium {
            name: name.to_string(),
            value,
            source,
        };
        // Newton's basin can be narrow where ligaments go slack; the rest guess is the
        // fallback when the predicted one fails.
        let state = static_equilibrium(model, &DynState::at_rest(&guess, nu))
            .or_else(|first| {
                if previous.is_some() {
                    static_equilibrium(model, &DynState::at_rest(&rest, nu)).map_err(|_| first)
                } else {
                    Err(first)
                }
            })
            .map_err(at)?;
        let zero = vec![0.0; n];
        let multipliers = if k > 0 {
            let mut values = ConstraintValues::zeros(k, n, nu);
            model.constraints(&state, &mut values)?;
            balancing_multipliers(model, &state, &zero, &values)?
                .iter()
                .copied()
                .collect()
        } else {
            Vec::new()
        };
        let mut outputs = OutputValues::zeros(model.outputs().len());
        model.output_values(&state, &zero, &mut outputs)?;
        let lin = model.linearize(&state, &zero)?;
        let modes = modes_of(&lin, state.q.clone()).map_err(|source| SweepError::Modes {
            name: name.to_string(),
            value,
            source,
        })?;
        previous = Some((state.q.clone(), rest));
        points.push(EquilibriumPoint {
            value,
            state,
            multipliers,
            outputs: outputs.y,
            modes,
        });
    }
    Ok(points)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_run_either_way_and_end_exactly() {
        assert_eq!(parameter_values(0.0, 1.0, 3).unwrap(), vec![0.0, 0.5, 1.0]);
        let down = parameter_values(0.3, -0.1, 5).unwrap();
        assert_eq!(down.len(), 5);
        assert_eq!(*down.last().unwrap(), -0.1);
        assert!(down.windows(2).all(|w| w[1] < w[0]));
        for (from, to, points) in [(1.0, 1.0, 3), (0.0, f64::NAN, 3), (0.0, 1.0, 1)] {
            assert!(matches!(
                parameter_values(from, to, points),
                Err(SweepError::Range { .. })
            ));
        }
    }
}
