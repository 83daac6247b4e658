//! The batched equations (`mass_and_forcing_batch`, SIMD lanes) equal the scalar call on every
//! seed model and on the pendulum chains, state by state and bit for bit: both evaluate the same
//! tape with the same IEEE operations, and both take the sines and cosines of angles from the
//! same vectorised polynomial.

#[macro_use]
#[path = "common/chain8.rs"]
mod chain8;

use biovib::models;
use biovib_core::lanes::LANES;
use biovib_core::{Lagrangian, ModelError, State};
use biovib_macros::lagrangian;
use nalgebra::{SMatrix, SVector};
use proptest::prelude::*;

pendulum_chain!(chain3, 3);

/// The 8-link test chain with the EoM benchmark's parameters (uniform links).
fn eight_links() -> chain8::chain8::Model {
    chain8::chain8::Model::new(chain8::chain8::Params {
        m: [1.0; 8],
        l: [0.3; 8],
        k: [10.0; 8],
        c: [0.5; 8],
        g: 9.81,
    })
}

/// Seven states (one group of [`LANES`] and a remainder) from the drawn numbers.
fn states<const N: usize, const NU: usize>(draw: &[f64]) -> Vec<State<N, NU>> {
    (0..7)
        .map(|k| {
            let at = |i: usize| draw[(k * 13 + i * 7) % draw.len()];
            State {
                t: at(0).abs(),
                q: SVector::from_fn(|i, _| 0.5 * at(i + 1)),
                qd: SVector::from_fn(|i, _| 2.0 * at(i + 2)),
                u: SVector::from_fn(|i, _| 0.01 * at(i + 3)),
                ud: SVector::from_fn(|i, _| 0.1 * at(i + 4)),
                udd: SVector::from_fn(|i, _| at(i + 5)),
            }
        })
        .collect()
}

/// Largest error of the batch against the scalar call: M relative to its largest entry, f to
/// its own (both over the states).
fn worst_error<M, const N: usize, const NU: usize>(model: &M, states: &[State<N, NU>]) -> f64
where
    M: Lagrangian<N, NU>,
{
    let mut batch = vec![(SMatrix::<f64, N, N>::zeros(), SVector::<f64, N>::zeros()); states.len()];
    model.mass_and_forcing_batch(states, &mut batch).unwrap();
    // One group through the single-group call gives what the batch gives it.
    if let Some(group) = states.first_chunk::<{ biovib_core::lanes::LANES }>() {
        let mut out = [(SMatrix::zeros(), SVector::zeros()); biovib_core::lanes::LANES];
        model.mass_and_forcing_lanes(group, &mut out);
        assert_eq!(out[..], batch[..biovib_core::lanes::LANES]);
    }
    let scalar: Vec<_> = states.iter().map(|s| model.mass_and_forcing(s)).collect();
    let scale_m = scalar
        .iter()
        .map(|(m, _)| m.amax())
        .fold(f64::MIN_POSITIVE, f64::max);
    let scale_f = scalar
        .iter()
        .map(|(_, f)| f.amax())
        .fold(f64::MIN_POSITIVE, f64::max);
    scalar
        .iter()
        .zip(&batch)
        .map(|((m, f), (bm, bf))| {
            let em = (m - bm).amax() / scale_m;
            let ef = (f - bf).amax() / scale_f;
            let e = em.max(ef);
            if e.is_nan() { f64::INFINITY } else { e }
        })
        .fold(0.0, f64::max)
}

/// Relative agreement of the batch with the scalar call: none, they are equal.
const TOLERANCE: f64 = 0.0;

macro_rules! check_models {
    ($draw:expr; $($module:ident / $params:ident),* $(,)?) => {{
        let mut worst: Vec<(&str, f64)> = Vec::new();
        $(
            let model = models::$module::Model::new(models::$module::$params());
            let e = worst_error(&model, &states(&$draw));
            worst.push((stringify!($module), e));
        )*
        worst
    }};
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn the_batch_equals_the_scalar_call_on_every_seed_model(
        draw in prop::collection::vec(-1.0..1.0f64, 97)
    ) {
        let worst = check_models!(draw;
            elbow_2dof / reference,
            elbow_2dof_rigid / reference,
            hand_arm_3dof_pendulum / reference,
            hand_arm_3dof_suggs_mishoe / published,
            hand_arm_8dof / published,
            body_4dof_iso / published,
            body_4dof_iso_maxwell / published,
            body_7dof_goel / published,
            body_7dof_patil / published,
            knee_sagittal / standing,
            knee_3d / standing,
        );
        for (model, e) in worst {
            prop_assert!(e <= TOLERANCE, "{model}: {e:.2e}");
        }
    }

    #[test]
    fn the_batch_equals_the_scalar_call_on_pendulum_chains(
        draw in prop::collection::vec(-3.0..3.0f64, 97)
    ) {
        let three = chain3::Model::new(chain3::Params {
            m: [1.0, 0.7, 0.4],
            l: [0.3, 0.25, 0.2],
            k: [10.0, 8.0, 5.0],
            c: [0.5, 0.3, 0.1],
            g: 9.81,
        });
        prop_assert!(worst_error(&three, &states(&draw)) <= TOLERANCE);
        let eight = eight_links();
        prop_assert!(worst_error(&eight, &states(&draw)) <= TOLERANCE);
    }
}

#[test]
fn a_batch_of_any_length_is_evaluated_whole() {
    let model = models::elbow_2dof::Model::new(models::elbow_2dof::reference());
    let draw: Vec<f64> = (0..97).map(|i| (i as f64 * 0.37).sin()).collect();
    let all = states::<2, 1>(&draw);
    for len in 0..all.len() {
        let mut out = vec![(SMatrix::zeros(), SVector::zeros()); len];
        model.mass_and_forcing_batch(&all[..len], &mut out).unwrap();
        for (s, (m, f)) in all[..len].iter().zip(&out) {
            let (sm, sf) = model.mass_and_forcing(s);
            assert_eq!((&sm, &sf), (m, f));
        }
    }
    assert!(LANES < all.len());
}

#[test]
fn outputs_of_another_length_are_refused() {
    let model = models::elbow_2dof::Model::new(models::elbow_2dof::reference());
    let all = states::<2, 1>(&[0.1, 0.2, 0.3]);
    let mut out = vec![(SMatrix::zeros(), SVector::zeros()); all.len() - 1];
    assert!(matches!(
        model.mass_and_forcing_batch(&all, &mut out),
        Err(ModelError::WrongLength {
            expected: 7,
            got: 6,
            ..
        })
    ));
}

/// The scalar chain's sines and cosines are the vectorised polynomial's, not the library's: at
/// some of many states the two differ in the last bit, and so do M and f computed from them.
#[test]
fn the_scalar_chain_takes_its_sines_from_the_polynomial() {
    use biovib_core::lanes::Lanes;
    // Masses and lengths that are powers of two make every product exact, whatever the
    // order the tape multiplies in: M₀₁ is one rounding of the cosine times a constant.
    let model = chain3::Model::new(chain3::Params {
        m: [1.0, 0.5, 0.25],
        l: [0.5, 0.25, 0.125],
        k: [0.0; 3],
        c: [0.0; 3],
        g: 0.0,
    });
    let mut differs = 0;
    for k in 0..200 {
        let theta = [0.0137 * k as f64, 0.0, 0.0];
        let s = State::<3, 0>::new(theta, [0.0; 3]);
        let (m, _) = model.mass_and_forcing(&s);
        // M₀₁ = (m₁ + m₂) l₀ l₁ cos(θ₀ − θ₁) with θ₁ = 0: the cosine of θ₀ scaled.
        let (_, cos) = Lanes::splat(theta[0]).sin_cos();
        let scale = (0.5 + 0.25) * 0.5 * 0.25;
        assert_eq!(m[(0, 1)], scale * cos.to_array()[0], "θ₀ = {}", theta[0]);
        differs += usize::from(m[(0, 1)] != scale * theta[0].cos());
    }
    assert!(differs > 0);
}
