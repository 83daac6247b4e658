//! Layer 2: generated code = tape interpreter = automatic differentiation, on the elbow and on
//! a test model that uses the whole model language; and the generic twin of the energies
//! equals the plain-Rust energy functions. The 16-link chain is beyond
//! `SYMBOLIC_LINEARIZATION_LIMIT`: its linearisation is differentiated from the tapes at run
//! time, and checked the same way.

#[macro_use]
mod common;

use biovib::testing::oracle::{self, LinVar, Point, relative_error, relative_error_at_scale};
use biovib_core::lagrange::System;
use biovib_core::symbolic::{Sym, Tape};
use biovib_core::{Energies, Lagrangian, State};
use biovib_macros::lagrangian;
use common::test_models::{test_chain, test_chain_params};
use models::elbow_2dof;
use nalgebra::SVector;
use proptest::prelude::*;

pendulum_chain!(chain16, 16);

/// A double pendulum on a support moving horizontally (u) and vertically (w), whose inertia u
/// modulates and whose dampers couple the two inputs' rates: linearised by forward-mode
/// differentiation whatever its size, so that the generated run-time path is checked with
/// several inputs too (B's columns, F_u and an M that depends on u).
#[lagrangian(linearize = forward)]
#[allow(dead_code)] // the plain-Rust energies are read by the macro only
mod forward_pendulum {
    pub struct Params {
        pub m: [f64; 2],
        pub l: [f64; 2],
        pub k: f64,
        pub c: f64,
        pub eps: f64,
        pub g: f64,
    }

    pub struct Coords {
        pub th: [f64; 2],
    }

    /// The support's horizontal and vertical motion, m.
    pub struct Inputs {
        pub u: f64,
        pub w: f64,
    }

    pub fn kinetic(p: &Params, q: &Coords, v: &Coords, u: &Inputs, du: &Inputs) -> f64 {
        let mut vx = du.u;
        let mut vy = du.w;
        let mut t = 0.0;
        for i in 0..2 {
            vx += p.l[i] * q.th[i].cos() * v.th[i];
            vy += p.l[i] * q.th[i].sin() * v.th[i];
            t += 0.5 * p.m[i] * (1.0 + p.eps * u.u * u.u) * (vx * vx + vy * vy);
        }
        t
    }

    pub fn potential(p: &Params, q: &Coords, u: &Inputs) -> f64 {
        let h = u.w - p.l[0] * q.th[0].cos();
        p.m[0] * p.g * h
            + p.m[1] * p.g * (h - p.l[1] * q.th[1].cos())
            + 0.5 * p.k * (q.th[1] - q.th[0]).powi(2)
    }

    pub fn dissipation(p: &Params, v: &Coords, du: &Inputs) -> f64 {
        0.5 * p.c * (v.th[0] - du.u).powi(2) + 0.25 * p.c * (v.th[1] - du.w * du.u).powi(2)
    }
}

/// Values of the equations' symbols at a state (with q̈).
fn symbol_values<const N: usize, const NU: usize>(
    system: &System,
    params: &[f64],
    s: &State<N, NU>,
    qdd: &SVector<f64, N>,
) -> impl Fn(Sym) -> f64 + use<N, NU> {
    use biovib_core::symbolic::SymbolKind;
    let kinds: Vec<SymbolKind> = system.arena.symbols().map(|(_, s)| s.kind).collect();
    let params = params.to_vec();
    let (s, qdd) = (*s, *qdd);
    move |sym: Sym| match kinds[sym.index()] {
        SymbolKind::Param(i) => params[i],
        SymbolKind::Coord { index, order: 0 } => s.q[index],
        SymbolKind::Coord { index, order: 1 } => s.qd[index],
        SymbolKind::Coord { index, order: 2 } => qdd[index],
        SymbolKind::Input { index, order: 0 } => s.u[index],
        SymbolKind::Input { index, order: 1 } => s.ud[index],
        SymbolKind::Input { index, order: 2 } => s.udd[index],
        SymbolKind::Time => s.t,
        _ => f64::NAN,
    }
}

fn names(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| s.to_string()).collect()
}

/// All three ways agree at one state.
fn check<M, const N: usize, const NU: usize>(model: &M, s: &State<N, NU>)
where
    M: Lagrangian<N, NU> + Energies<N, NU>,
{
    let (m, f) = model.mass_and_forcing(s);
    let qdd = model.accelerations(s).expect("M is positive definite");
    let fu = model.input_forces(s, &qdd);
    let lin = model.linearize(s, &qdd);

    // Oracle.
    let z = Point::of(s, &qdd);
    let o = oracle::equations(model, &z);
    // The magnitude of the terms each of f and F_u sums, from the derivation redone at run
    // time from the embedded energies: both ways round at this scale (an input force is often
    // the small difference of large inertial terms).
    let (f_scale, fu_scale) = {
        let text = model.equations();
        let mut system = System::new(
            &names(M::PARAMETERS),
            &names(&M::COORDINATES),
            &names(&M::INPUTS),
        )
        .unwrap();
        text.parse_into(&mut system).unwrap();
        let eq = system.derive().unwrap();
        let values = symbol_values(&system, &model.parameter_values(), s, &qdd);
        let f_tape = Tape::build(&mut system.arena, &eq.forcing);
        let fu_tape = Tape::build(&mut system.arena, &eq.input_forces);
        let max = |v: Vec<f64>| v.into_iter().fold(0.0f64, f64::max);
        (
            max(f_tape.magnitudes(&values)),
            max(fu_tape.magnitudes(&values)),
        )
    };
    let flat = |mm: &[[f64; N]; N]| -> Vec<f64> {
        (0..N).flat_map(|j| (0..N).map(move |i| mm[i][j])).collect()
    };
    let tol = 1e-12;
    assert!(
        relative_error(m.as_slice(), &flat(&o.mass)) <= tol,
        "M {m} vs oracle {:?}",
        o.mass
    );
    assert!(
        relative_error(lin.m.as_slice(), &flat(&o.mass)) <= tol,
        "the linearisation's M {} vs oracle {:?}",
        lin.m,
        o.mass
    );
    assert!(
        relative_error_at_scale(f.as_slice(), &o.forcing, f_scale) <= tol,
        "f {f} vs oracle {:?}",
        o.forcing
    );
    assert!(
        relative_error_at_scale(fu.as_slice(), &o.input_forces, fu_scale) <= tol,
        "F_u {fu} vs oracle {:?} (terms of magnitude {fu_scale})",
        o.input_forces
    );
    let column = |x: LinVar| oracle::residual_derivative(model, &z, x);
    for j in 0..N {
        let kj = column(LinVar::Q(j));
        let cj = column(LinVar::V(j));
        let k_col: Vec<f64> = (0..N).map(|i| lin.k[(i, j)]).collect();
        let c_col: Vec<f64> = (0..N).map(|i| lin.c[(i, j)]).collect();
        // Each column relative to itself, or to its matrix where the column is exactly zero
        // (the oracle's dual numbers give the round-off of cancelling Coriolis terms there).
        assert!(
            relative_error_at_scale(&k_col, &kj, 1e-3 * lin.k.amax()) <= tol,
            "K column {j}: {k_col:?} vs {kj:?}"
        );
        assert!(
            relative_error_at_scale(&c_col, &cj, 1e-3 * lin.c.amax()) <= tol,
            "C column {j}: {c_col:?} vs {cj:?}"
        );
    }
    // Input matrices and input-force derivatives are compared at the scale of the dynamic
    // matrices: exact zeros come out of the oracle as round-off of cancelling terms.
    let dyn_scale = lin.m.amax().max(lin.c.amax()).max(lin.k.amax());
    for k in 0..NU {
        for (b, x) in [
            (&lin.b_u, LinVar::U(k)),
            (&lin.b_ud, LinVar::Du(k)),
            (&lin.b_udd, LinVar::Ddu(k)),
        ] {
            let col: Vec<f64> = (0..N).map(|i| b[(i, k)]).collect();
            let expected: Vec<f64> = column(x).iter().map(|v| -v).collect();
            assert!(
                relative_error_at_scale(&col, &expected, dyn_scale) <= tol,
                "B column {k} ({x:?}): {col:?} vs {expected:?}"
            );
        }
    }

    // The linearised input forces.
    for (block, make, cols) in [
        (
            &lin.f_q.as_slice().to_vec(),
            LinVar::Q as fn(usize) -> LinVar,
            N,
        ),
        (
            &lin.f_qd.as_slice().to_vec(),
            LinVar::V as fn(usize) -> LinVar,
            N,
        ),
        (
            &lin.f_qdd.as_slice().to_vec(),
            LinVar::A as fn(usize) -> LinVar,
            N,
        ),
        (
            &lin.f_u.as_slice().to_vec(),
            LinVar::U as fn(usize) -> LinVar,
            NU,
        ),
        (
            &lin.f_ud.as_slice().to_vec(),
            LinVar::Du as fn(usize) -> LinVar,
            NU,
        ),
        (
            &lin.f_udd.as_slice().to_vec(),
            LinVar::Ddu as fn(usize) -> LinVar,
            NU,
        ),
    ] {
        for j in 0..cols {
            let (_, expected) = oracle::derivatives(model, &z, make(j));
            // Column j of an NU × cols column-major block.
            let got = &block[j * NU..(j + 1) * NU];
            assert!(
                relative_error_at_scale(got, &expected, dyn_scale) <= tol,
                "∂F_u/∂{:?}: {got:?} vs {expected:?}",
                make(j)
            );
        }
    }

    // Interpreter: the embedded equation text read back and run on a tape, and the whole
    // derivation redone at run time from the embedded energies.
    let text = model.equations();
    let mut system = System::new(
        &names(M::PARAMETERS),
        &names(&M::COORDINATES),
        &names(&M::INPUTS),
    )
    .unwrap();
    let parsed = text.parse_into(&mut system).unwrap();
    let values = symbol_values(&system, &model.parameter_values(), s, &qdd);
    let mut outputs: Vec<_> = parsed.mass_matrix.iter().flatten().copied().collect();
    outputs.extend(&parsed.forcing);
    outputs.extend(&parsed.input_forces);
    let tape = Tape::build(&mut system.arena, &outputs);
    let out = tape.eval(&values);
    let m_rows: Vec<f64> = (0..N)
        .flat_map(|i| (0..N).map(move |j| (i, j)))
        .map(|(i, j)| m[(i, j)])
        .collect();
    // The text holds the presented forms, the generated code the derived ones; either may
    // cancel like terms numerically (cos(θ1 − θ2) near a quarter turn is a small difference of
    // sin·sin and cos·cos products in the derived form): compared at the scale of the larger of
    // the two forms' terms (measured on their tapes with every value made positive), at the
    // same 1e-12.
    let derived = system.derive().unwrap();
    let mut derived_outputs: Vec<_> = derived.mass.iter().flatten().copied().collect();
    derived_outputs.extend(&derived.forcing);
    derived_outputs.extend(&derived.input_forces);
    let derived_scale = Tape::build(&mut system.arena, &derived_outputs).magnitudes(&values);
    let scale: Vec<f64> = tape
        .magnitudes(&values)
        .iter()
        .zip(&derived_scale)
        .map(|(a, b)| a.max(*b))
        .collect();
    let near = |got: &[f64], expected: &[f64], scale: &[f64]| {
        got.iter()
            .zip(expected)
            .zip(scale)
            .all(|((g, e), s)| (g - e).abs() <= tol * s.max(e.abs()).max(f64::MIN_POSITIVE))
    };
    assert!(near(&out[..N * N], &m_rows, &scale[..N * N]));
    assert!(
        near(
            &out[N * N..N * N + N],
            f.as_slice(),
            &scale[N * N..N * N + N]
        ),
        "text f {:?} vs {f}",
        &out[N * N..N * N + N]
    );
    assert!(
        near(&out[N * N + N..], fu.as_slice(), &scale[N * N + N..]),
        "text F_u {:?} vs {fu}",
        &out[N * N + N..]
    );

    let eq = derived;
    let values = symbol_values(&system, &model.parameter_values(), s, &qdd);
    let mut lin_outputs: Vec<_> = eq.stiffness.iter().flatten().copied().collect();
    lin_outputs.extend(eq.damping.iter().flatten());
    let tape = Tape::build(&mut system.arena, &lin_outputs);
    let out = tape.eval(&values);
    let k_rows: Vec<f64> = (0..N)
        .flat_map(|i| (0..N).map(move |j| lin.k[(i, j)]))
        .collect();
    let c_rows: Vec<f64> = (0..N)
        .flat_map(|i| (0..N).map(move |j| lin.c[(i, j)]))
        .collect();
    assert!(relative_error(&out[..N * N], &k_rows) <= tol);
    assert!(relative_error(&out[N * N..], &c_rows) <= tol);
}

fn state<const N: usize, const NU: usize>(
    q: &[f64],
    qd: &[f64],
    u: [f64; 3],
    t: f64,
) -> State<N, NU> {
    State {
        t,
        q: SVector::from_column_slice(&q[..N]),
        qd: SVector::from_column_slice(&qd[..N]),
        u: SVector::from_element(u[0]),
        ud: SVector::from_element(u[1]),
        udd: SVector::from_element(u[2]),
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn elbow_three_ways(
        q in prop::collection::vec(-3.2f64..3.2, 2),
        qd in prop::collection::vec(-20.0f64..20.0, 2),
        u in prop::array::uniform3(-1.0f64..1.0),
    ) {
        let model = elbow_2dof::Model::new(elbow_2dof::reference());
        check(&model, &state::<2, 1>(&q, &qd, [u[0] * 0.02, u[1] * 2.0, u[2] * 200.0], 0.0));
    }

    #[test]
    fn support_excited_triple_pendulum_three_ways(
        q in prop::collection::vec(-3.2f64..3.2, 3),
        qd in prop::collection::vec(-10.0f64..10.0, 3),
        u in prop::array::uniform3(-1.0f64..1.0),
    ) {
        // Its kinetic energy holds the input rate: the ∂²T/∂q̇∂u̇ ü terms of f.
        let model = models::hand_arm_3dof_pendulum::Model::new(models::hand_arm_3dof_pendulum::reference());
        check(&model, &state::<3, 1>(&q, &qd, [u[0] * 0.01, u[1], u[2] * 50.0], 0.0));
    }

    #[test]
    fn test_chain_three_ways(
        q in prop::collection::vec(-0.5f64..0.5, 4),
        qd in prop::collection::vec(-5.0f64..5.0, 4),
        u in prop::array::uniform3(-1.0f64..1.0),
        t in 0.0f64..10.0,
    ) {
        let model = test_chain::Model::new(test_chain_params());
        check(&model, &state::<4, 1>(&q, &qd, u, t));
    }

    #[test]
    fn forward_linearized_pendulum_three_ways(
        q in prop::collection::vec(-3.2f64..3.2, 2),
        qd in prop::collection::vec(-10.0f64..10.0, 2),
        u in prop::array::uniform3(-1.0f64..1.0),
    ) {
        let model = forward_pendulum::Model::new(forward_pendulum::Params {
            m: [1.2, 0.7],
            l: [0.4, 0.3],
            k: 3.0,
            c: 0.8,
            eps: 0.5,
            g: 9.81,
        });
        // Two inputs with values of their own, so that each symbol's column and value are
        // told apart in the emitted static tapes.
        let mut s = state::<2, 2>(&q, &qd, [u[0] * 0.5, u[1] * 2.0, u[2] * 30.0], 0.0);
        (s.u[1], s.ud[1], s.udd[1]) = (-0.3 * u[1], 1.5 * u[2], -20.0 * u[0]);
        check(&model, &s);
    }

    #[test]
    fn generic_twin_equals_the_plain_rust_energies(
        q in prop::array::uniform2(-3.2f64..3.2),
        qd in prop::array::uniform2(-20.0f64..20.0),
        u in -0.1f64..0.1,
        ud in -2.0f64..2.0,
    ) {
        let p = elbow_2dof::reference();
        let model = elbow_2dof::Model::new(p);
        let (cq, cv) = (elbow_2dof::Coords::from_array(&q), elbow_2dof::Coords::from_array(&qd));
        let (iu, idu) = (elbow_2dof::Inputs { u }, elbow_2dof::Inputs { u: ud });
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-13 * b.abs().max(1.0);
        prop_assert!(close(model.kinetic_energy(&q, &qd, &[u], &[ud], 0.0), elbow_2dof::kinetic(&p, &cq, &cv)));
        prop_assert!(close(model.potential_energy(&q, &qd, &[u], &[ud], 0.0), elbow_2dof::potential(&p, &cq, &iu)));
        prop_assert!(close(model.dissipation_function(&q, &qd, &[u], &[ud], 0.0), elbow_2dof::dissipation(&p, &cq, &cv, &idu)));
    }

    #[test]
    fn generic_twin_of_the_test_chain_equals_its_plain_rust(
        q in prop::array::uniform4(-0.5f64..0.5),
        qd in prop::array::uniform4(-5.0f64..5.0),
        u in -1.0f64..1.0,
        ud in -2.0f64..2.0,
        t in 0.0f64..10.0,
    ) {
        let p = test_chain_params();
        let model = test_chain::Model::new(p);
        let (cq, cv) = (test_chain::Coords::from_array(&q), test_chain::Coords::from_array(&qd));
        let (iu, idu) = (test_chain::Inputs { u }, test_chain::Inputs { u: ud });
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-13 * b.abs().max(1.0);
        prop_assert!(close(model.kinetic_energy(&q, &qd, &[u], &[ud], t), test_chain::kinetic(&p, &cq, &cv, &iu, &idu)));
        prop_assert!(close(model.potential_energy(&q, &qd, &[u], &[ud], t), test_chain::potential(&p, &cq, &iu, t)));
        prop_assert!(close(model.dissipation_function(&q, &qd, &[u], &[ud], t), test_chain::dissipation(&p, &cq, &cv, &idu)));
    }
}

// The knees: each case re-derives the whole model from its embedded text (the 3-D knee's
// derivation takes most of a second in a debug build), so fewer cases.
proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    #[test]
    fn sagittal_knee_three_ways(
        q in prop::array::uniform3(-1.0f64..1.0),
        qd in prop::collection::vec(-1.0f64..1.0, 3),
        u in prop::array::uniform3(-1.0f64..1.0),
    ) {
        // Poses over the flexion range, with the tibia glided by up to 5 mm and lifted by 2 mm,
        // and the published law or the seed's: the ligaments cross their slack and toe limits.
        let mut p = models::knee_sagittal::standing();
        p.law = if u[2] > 0.0 { 1.0 } else { 0.0 };
        let model = models::knee_sagittal::Model::new(p);
        let q = [5e-3 * q[0], 2e-3 * q[1], 0.85 + 0.9 * q[2]];
        let qd = [0.3 * qd[0], 0.3 * qd[1], 5.0 * qd[2]];
        let mut s = state::<3, 3>(&q, &qd, [0.0; 3], 0.0);
        s.u = [4e-3 * u[0], 0.1 * u[1], 200.0 * u[2]].into();
        s.ud = [0.2 * u[1], 2.0 * u[2], 1e3 * u[0]].into();
        s.udd = [50.0 * u[2], 30.0 * u[0], 0.0].into();
        check(&model, &s);
    }

    #[test]
    fn three_dimensional_knee_three_ways(
        q in prop::collection::vec(-1.0f64..1.0, 6),
        qd in prop::collection::vec(-1.0f64..1.0, 6),
        u in prop::array::uniform3(-1.0f64..1.0),
    ) {
        let mut p = models::knee_3d::standing();
        p.law = if u[2] > 0.0 { 1.0 } else { 0.0 };
        p.quadriceps = 300.0 * (1.0 + u[1]);
        let model = models::knee_3d::Model::new(p);
        let q = [5e-3 * q[0], 2e-3 * q[1], 3e-3 * q[2], 0.85 + 0.9 * q[3], 0.05 * q[4], 0.25 * q[5]];
        let qd: Vec<f64> = qd.iter().enumerate().map(|(i, v)| if i < 3 { 0.3 * v } else { 3.0 * v }).collect();
        let mut s = state::<6, 3>(&q, &qd, [0.0; 3], 0.0);
        s.u = [4e-3 * u[0], 0.1 * u[1], 200.0 * u[2]].into();
        s.ud = [0.2 * u[1], 2.0 * u[2], 1e3 * u[0]].into();
        s.udd = [50.0 * u[2], 30.0 * u[0], 0.0].into();
        check(&model, &s);
    }
}

#[test]
fn the_ligament_is_tension_only() {
    // Below the slack the ligament does nothing: K differs across the switching point.
    let model = test_chain::Model::new(test_chain_params());
    let slack = test_chain_params().slack;
    let at = |stretch: f64| {
        let s = State::<4, 1>::at_rest([0.0, 0.0, stretch, 0.0]);
        model.linearize(&s, &SVector::zeros()).k
    };
    let kl = test_chain_params().kl;
    let jump = at(slack + 1e-3)[(2, 2)] - at(slack - 1e-3)[(2, 2)];
    assert!((jump - kl).abs() < 1e-6 * kl, "jump {jump}");
}

/// The oracle as a model's author calls it (`biovib::testing::check_with_oracle`): the elbow,
/// the knees and the triple pendulum at a few states.
#[test]
fn the_testing_oracle_agrees_on_the_seed_models() {
    use biovib::testing::check_with_oracle;
    let elbow = elbow_2dof::Model::new(elbow_2dof::reference());
    let knee = models::knee_3d::Model::with_preset("standing").unwrap();
    for k in 0..3 {
        let x = k as f64;
        let s = state::<2, 1>(&[0.2 * x, 1.4], &[0.3, -x], [1e-3, 0.1, 3.0], 0.1 * x);
        check_with_oracle(&elbow, &s).unwrap().assert_within(1e-12);
        let q = [2e-3, -1e-3, 1e-3 * x, 0.4 * x, -0.02, 0.1];
        let s = state::<6, 3>(
            &q,
            &[0.1, 0.0, -0.1, 1.0, 0.2, -0.5],
            [1e-3, 0.05, 20.0],
            0.0,
        );
        let worst = check_with_oracle(&knee, &s).unwrap();
        worst.assert_within(1e-12);
    }
}

proptest! {
    // Each case takes seconds of the oracle's dual numbers in 16 coordinates.
    #![proptest_config(ProptestConfig::with_cases(4))]

    #[test]
    fn sixteen_link_chain_three_ways(
        q in prop::collection::vec(-0.6f64..0.6, 16),
        qd in prop::collection::vec(-3.0f64..3.0, 16),
    ) {
        let model = chain16::Model::new(chain16::Params {
            m: std::array::from_fn(|i| 1.0 + 0.1 * i as f64),
            l: std::array::from_fn(|i| 0.3 - 0.01 * i as f64),
            k: [10.0; 16],
            c: [0.5; 16],
            g: 9.81,
        });
        check(&model, &state::<16, 0>(&q, &qd, [0.0; 3], 0.0));
    }
}
