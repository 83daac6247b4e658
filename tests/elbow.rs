//! Layer 1: the elbow's generated M and f against the hand derivation, at random states and
//! random parameters, to 1e-12 (norm-wise relative).

mod common;

use biovib::testing::oracle::{relative_error, relative_error_at_scale};
use biovib_core::{Lagrangian, State};
use common::elbow_hand;
use models::elbow_2dof::{self, Model, Params};
use nalgebra::SVector;
use proptest::prelude::*;

fn scaled(base: &Params, factors: &[f64]) -> Params {
    let mut v = base.to_array();
    for (x, f) in v.iter_mut().zip(factors) {
        *x *= f;
    }
    Params::from_array(&v)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1000))]

    #[test]
    fn generated_equations_match_the_hand_derivation(
        q in prop::array::uniform2(-3.2f64..3.2),
        qd in prop::array::uniform2(-20.0f64..20.0),
        u in -0.02f64..0.02,
        ud in -2.0f64..2.0,
        udd in -200.0f64..200.0,
        factors in prop::collection::vec(0.5f64..2.0, 18),
    ) {
        let params = scaled(&elbow_2dof::reference(), &factors);
        let model = Model::new(params);
        let s = State::<2, 1> {
            t: 0.0,
            q: SVector::from(q),
            qd: SVector::from(qd),
            u: SVector::from([u]),
            ud: SVector::from([ud]),
            udd: SVector::from([udd]),
        };
        let hand = elbow_hand::P::from_array(&params.to_array());
        let (m_hand, f_hand) = elbow_hand::mass_and_forcing(&hand, q, qd, u, ud);
        let (m, f) = model.mass_and_forcing(&s);
        let m_flat: Vec<f64> = (0..2).flat_map(|i| (0..2).map(move |j| (i, j))).map(|(i, j)| m[(i, j)]).collect();
        let m_hand_flat: Vec<f64> = m_hand.iter().flatten().copied().collect();
        prop_assert!(relative_error(&m_flat, &m_hand_flat) <= 1e-12, "M {m_flat:?} vs {m_hand_flat:?}");
        prop_assert!(relative_error(f.as_slice(), &f_hand) <= 1e-12, "f {f:?} vs {f_hand:?}");
        // The separate entry points agree with the joint one exactly in value.
        prop_assert!(relative_error(model.mass_matrix(&s).as_slice(), m.as_slice()) <= 1e-15);
        prop_assert!(relative_error(model.forcing(&s).as_slice(), f.as_slice()) <= 1e-15);
        let qdd = model.accelerations(&s).unwrap();
        let fu = model.input_forces(&s, &qdd);
        let fu_hand = elbow_hand::input_force(&hand, q, qd, u, ud);
        // The grip force is a difference of terms of size kg·(l1 + l2) (plus damping): near the
        // reference posture it nearly cancels, so it is compared at the scale of those terms.
        let grip_scale = params.kg * (params.l1 + params.l2)
            + params.cg * (params.l1 * qd[0].abs() + params.l2 * qd[1].abs() + ud.abs());
        prop_assert!(
            relative_error_at_scale(fu.as_slice(), &[fu_hand], grip_scale) <= 1e-12,
            "F_u {fu:?} vs {fu_hand}"
        );
    }
}

#[test]
fn the_reference_posture_is_nearly_balanced_by_the_grip() {
    // Sanity of the preset: at the reference posture only gravity acts on the arm.
    let p = elbow_2dof::reference();
    let model = Model::new(p);
    let s = State::<2, 1>::at_rest([p.theta10, p.theta20]);
    let f = model.forcing(&s);
    let gravity_moment_forearm = -p.m2 * p.g * p.a2 * p.theta20.sin();
    assert!((f[1] - gravity_moment_forearm).abs() < 1e-12 * p.m2 * p.g * p.a2);
}

#[test]
fn a_singular_mass_matrix_is_a_typed_error() {
    let mut p = elbow_2dof::reference();
    p.j1 = 0.0;
    p.j2 = 0.0;
    p.m2 = 0.0;
    let model = Model::new(p);
    let e = model
        .accelerations(&State::at_rest([0.1, 0.2]))
        .unwrap_err();
    assert!(
        matches!(e, biovib_core::ModelError::MassNotPositiveDefinite { .. }),
        "{e}"
    );
}

/// The same comparison through `biovib::testing`, as a model's author would write it; and a
/// wrong hand derivation is caught, naming the entry.
#[test]
fn the_testing_helpers_compare_with_the_hand_derivation() {
    use biovib::testing::{HandDerivation, Sampling, compare_with_hand};
    use nalgebra::{DMatrix, DVector};
    let model = biovib_core::Erased::new(Model::new(elbow_2dof::reference()));
    let hand_of = |p: &[f64]| elbow_hand::P::from_array(&p.try_into().unwrap());
    let at = |s: &biovib_core::DynState| ([s.q[0], s.q[1]], [s.qd[0], s.qd[1]], s.u[0], s.ud[0]);
    let hand = HandDerivation::new()
        .mass(move |p, s| {
            let (q, qd, u, ud) = at(s);
            let (m, _) = elbow_hand::mass_and_forcing(&hand_of(p), q, qd, u, ud);
            DMatrix::from_fn(2, 2, |i, j| m[i][j])
        })
        .forcing(move |p, s| {
            let (q, qd, u, ud) = at(s);
            let (_, f) = elbow_hand::mass_and_forcing(&hand_of(p), q, qd, u, ud);
            DVector::from_column_slice(&f)
        });
    let sampling = Sampling {
        cases: 500,
        ..Sampling::default()
    };
    let agreement = compare_with_hand(&model, &hand, &sampling).unwrap();
    assert_eq!(agreement.cases, 500);
    agreement.assert_within(1e-12);
    // A sign slip in M[0][1] is found there.
    let wrong = HandDerivation::new().mass(move |p, s| {
        let (q, qd, u, ud) = at(s);
        let (m, _) = elbow_hand::mass_and_forcing(&hand_of(p), q, qd, u, ud);
        DMatrix::from_fn(
            2,
            2,
            |i, j| if (i, j) == (0, 1) { -m[i][j] } else { m[i][j] },
        )
    });
    let found = compare_with_hand(&model, &wrong, &sampling).unwrap();
    assert!(std::panic::catch_unwind(|| found.assert_within(1e-12)).is_err());
    let worst = found.worst.unwrap();
    assert_eq!((worst.quantity, worst.entry), ("M", (0, 1)));
    assert!(worst.relative > 0.1);
}
