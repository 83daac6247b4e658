//! Outputs in the model language: their rates and linearisation against automatic
//! differentiation of the generic twin, and what the command line makes of them.

use biovib_core::{Energies, Lagrangian, OutputValues, State};
use models::{elbow_2dof, hand_arm_3dof_pendulum};
use nalgebra::{DMatrix, SVector};
use num_dual::{Dual64, HyperDual64};

/// y, ẏ, ÿ along the path q + q̇τ + ½q̈τ², u + u̇τ + ½üτ², t + τ (hyper-dual numbers), and
/// ∂y/∂q, ∂y/∂u (dual numbers), against the generated code.
#[allow(clippy::needless_range_loop)]
fn check<M, const N: usize, const NU: usize>(model: &M, s: &State<N, NU>, qdd: &SVector<f64, N>)
where
    M: Lagrangian<N, NU> + Energies<N, NU>,
{
    let ny = M::OUTPUTS.len();
    assert!(ny > 0);
    let mut out = OutputValues::zeros(ny);
    model.outputs(s, qdd, &mut out).unwrap();
    let (mut jq, mut ju) = (DMatrix::zeros(ny, N), DMatrix::zeros(ny, NU));
    model.output_jacobians(s, &mut jq, &mut ju).unwrap();
    let close = |a: f64, b: f64, what: &str| {
        assert!(
            (a - b).abs() <= 1e-12 * (1.0 + b.abs()),
            "{what}: {a} vs {b}"
        );
    };
    let path_q: [HyperDual64; N] =
        std::array::from_fn(|i| HyperDual64::new(s.q[i], s.qd[i], s.qd[i], qdd[i]));
    let path_u: [HyperDual64; NU] =
        std::array::from_fn(|i| HyperDual64::new(s.u[i], s.ud[i], s.ud[i], s.udd[i]));
    let d = model.output_values(&path_q, &path_u, HyperDual64::new(s.t, 1.0, 1.0, 0.0));
    for i in 0..ny {
        close(out.y[i], d[i].re, "y");
        close(out.yd[i], d[i].eps1, "ẏ");
        close(out.ydd[i], d[i].eps1eps2, "ÿ");
    }
    for j in 0..N + NU {
        let q: [Dual64; N] =
            std::array::from_fn(|i| Dual64::new(s.q[i], if i == j { 1.0 } else { 0.0 }));
        let u: [Dual64; NU] =
            std::array::from_fn(|i| Dual64::new(s.u[i], if N + i == j { 1.0 } else { 0.0 }));
        let d = model.output_values(&q, &u, Dual64::from(s.t));
        for i in 0..ny {
            let got = if j < N { jq[(i, j)] } else { ju[(i, j - N)] };
            close(got, d[i].eps, "∂y/∂(q, u)");
        }
    }
}

#[test]
fn output_rates_match_automatic_differentiation() {
    let elbow = elbow_2dof::Model::with_preset("reference").unwrap();
    let pendulum = hand_arm_3dof_pendulum::Model::with_preset("reference").unwrap();
    for k in 0..5 {
        let x = k as f64 * 0.7;
        let s = State::<2, 1> {
            t: 0.1 * x,
            q: [0.2 * x.sin(), 1.4 + 0.3 * x.cos()].into(),
            qd: [1.1 * x.cos(), -0.6].into(),
            u: [1e-3 * x].into(),
            ud: [0.05].into(),
            udd: [2.0 * x].into(),
        };
        check(&elbow, &s, &SVector::from([3.0 - x, 0.5 * x]));
        let s = State::<3, 1> {
            t: 0.0,
            q: [0.1 * x, -0.2, 0.3 * x.sin()].into(),
            qd: [0.4, x.cos(), -0.3].into(),
            u: [2e-3 * x].into(),
            ud: [0.1 * x].into(),
            udd: [-4.0 + x].into(),
        };
        check(&pendulum, &s, &SVector::from([1.0, -2.0 * x, 0.5]));
        // The knees' ligament strains and tensions across slack, toe and linear regions.
        let knee = models::knee_sagittal::Model::with_preset("standing").unwrap();
        let s = State::<3, 3> {
            t: 0.0,
            q: [2e-3 * x.cos(), -1e-3 * x, 0.3 * x].into(),
            qd: [0.1, -0.05 * x, 2.0 - x].into(),
            u: [1e-3, 0.05, 30.0].into(),
            ud: [0.02, 0.3, 100.0].into(),
            udd: [4.0, -2.0, 0.0].into(),
        };
        check(&knee, &s, &SVector::from([3.0 - x, 0.5 * x, 20.0]));
        let knee = models::knee_3d::Model::with_preset("seed_law").unwrap();
        let s = State::<6, 3> {
            t: 0.0,
            q: [2e-3, -1e-3 * x, 1.5e-3, 0.3 * x, -0.03, 0.05 * x].into(),
            qd: [0.1, -0.05, 0.08 * x, 2.0, -0.4, 1.1].into(),
            u: [1e-3, 0.05, 30.0].into(),
            ud: [0.02, 0.3, 100.0].into(),
            udd: [4.0, -2.0, 0.0].into(),
        };
        check(
            &knee,
            &s,
            &SVector::from([1.0, -2.0 * x, 0.5, 10.0, -3.0, 7.0]),
        );
    }
}

/// Units are read from the documentation, a struct's unit inherited by fields that name none.
#[test]
fn units_are_documented() {
    use biovib_core::flat_units;
    assert_eq!(
        flat_units(elbow_2dof::Model::COORDINATE_FIELDS),
        vec!["rad", "rad"]
    );
    assert_eq!(flat_units(elbow_2dof::Model::INPUT_FIELDS), vec!["m"]);
    assert_eq!(
        flat_units(elbow_2dof::Model::OUTPUT_FIELDS),
        vec!["m", "m", "m", "rad", "rad"]
    );
    // One flattened value's unit, by name.
    use biovib_core::flat_unit;
    let knee = models::knee_sagittal::Model::PARAMETER_FIELDS;
    assert_eq!(flat_unit(knee, "lig_k_3"), "N");
    assert_eq!(flat_unit(knee, "lig_l0_9"), "m");
    assert_eq!(flat_unit(knee, "posture"), "rad");
    assert_eq!(flat_unit(knee, "lig_k_10"), "", "out of the array");
    assert_eq!(flat_unit(knee, "lig_k"), "", "an array field's name alone");
    assert_eq!(flat_unit(knee, "nope"), "");
    for info in models::catalog().iter() {
        let m = info.build(info.default_preset().unwrap()).unwrap();
        for u in flat_units(m.coordinate_fields())
            .into_iter()
            .chain(flat_units(m.input_fields()))
            .chain(flat_units(m.output_fields()))
        {
            assert!(
                ["m", "rad", "N", "1"].contains(&u),
                "{}: unit {u:?}",
                info.id
            );
        }
    }
}
