//! The triple pendulum's derived equations take the seed's matrix form (§3.1):
//! `[J][cos Δθ] θ̈ + C θ̇ + K θ = −S g sin θ − [J][sin Δθ] θ̇² + Ex ü` (element-wise products).

mod common;

use biovib::testing::oracle::relative_error;
use biovib_core::{Lagrangian, State};
use models::hand_arm_3dof_pendulum as arm;
use nalgebra::SVector;
use proptest::prelude::*;

/// The seed's matrices for a chain with masses m, lengths l, centres a, inertias ic.
fn seed_form(m: [f64; 3], l: [f64; 3], a: [f64; 3], ic: [f64; 3]) -> ([[f64; 3]; 3], [f64; 3]) {
    let lever = |i: usize, k: usize| {
        if k > i {
            l[i]
        } else if k == i {
            a[i]
        } else {
            0.0
        }
    };
    let mut j = [[0.0; 3]; 3];
    for (r, row) in j.iter_mut().enumerate() {
        for (c, entry) in row.iter_mut().enumerate() {
            *entry = (0..3)
                .map(|k| m[k] * lever(r, k) * lever(c, k))
                .sum::<f64>()
                + if r == c { ic[r] } else { 0.0 };
        }
    }
    let s: [f64; 3] =
        std::array::from_fn(|i| m[i] * a[i] + l[i] * (i + 1..3).map(|k| m[k]).sum::<f64>());
    (j, s)
}

/// M and f of the seed's form at a state.
#[allow(clippy::too_many_arguments)]
fn seed_equations(
    j: &[[f64; 3]; 3],
    s: &[f64; 3],
    k: [f64; 3],
    c: [f64; 3],
    alpha: f64,
    g: f64,
    th: [f64; 3],
    om: [f64; 3],
    udd: f64,
) -> ([[f64; 3]; 3], [f64; 3]) {
    let tri = |x: [f64; 3]| {
        [
            [x[0] + x[1], -x[1], 0.0],
            [-x[1], x[1] + x[2], -x[2]],
            [0.0, -x[2], x[2]],
        ]
    };
    let (kk, cc) = (tri(k), tri(c));
    let mass: [[f64; 3]; 3] =
        std::array::from_fn(|r| std::array::from_fn(|q| j[r][q] * (th[r] - th[q]).cos()));
    let f: [f64; 3] = std::array::from_fn(|r| {
        let mut v = -s[r] * g * th[r].sin() + s[r] * (th[r] - alpha).sin() * udd;
        for q in 0..3 {
            v -= j[r][q] * (th[r] - th[q]).sin() * om[q] * om[q]
                + cc[r][q] * om[q]
                + kk[r][q] * th[q];
        }
        v
    });
    (mass, f)
}

fn state(th: [f64; 3], om: [f64; 3], u: [f64; 3]) -> State<3, 1> {
    State {
        t: 0.0,
        q: SVector::from(th),
        qd: SVector::from(om),
        u: SVector::from([u[0]]),
        ud: SVector::from([u[1]]),
        udd: SVector::from([u[2]]),
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(500))]

    #[test]
    fn the_arm_takes_the_seeds_matrix_form(
        th in prop::array::uniform3(-3.2f64..3.2),
        om in prop::array::uniform3(-10.0f64..10.0),
        u in prop::array::uniform3(-1.0f64..1.0),
        alpha in 0.0f64..3.2,
    ) {
        let mut p = arm::reference();
        p.alpha = alpha;
        let (j, s) = seed_form(p.m, p.l, p.a, p.ic);
        let (m_seed, f_seed) = seed_equations(&j, &s, p.k, p.c, p.alpha, p.g, th, om, u[2] * 50.0);
        let model = arm::Model::new(p);
        let (m, f) = model.mass_and_forcing(&state(th, om, [u[0] * 0.01, u[1], u[2] * 50.0]));
        let m_rows: Vec<f64> = (0..3).flat_map(|r| (0..3).map(move |c| (r, c))).map(|(r, c)| m[(r, c)]).collect();
        prop_assert!(relative_error(&m_rows, &m_seed.concat()) <= 1e-12);
        prop_assert!(relative_error(f.as_slice(), &f_seed) <= 1e-12, "{f} vs {f_seed:?}");
    }

    #[test]
    fn the_finger_is_the_same_chain_of_uniform_bars(
        th in prop::array::uniform3(-3.2f64..3.2),
        om in prop::array::uniform3(-10.0f64..10.0),
        u in prop::array::uniform3(-1.0f64..1.0),
    ) {
        // The finger preset: uniform bars, centre of mass at the middle, m l²/12 about it.
        let p = arm::finger();
        let a = p.l.map(|x| 0.5 * x);
        let ic: [f64; 3] = std::array::from_fn(|i| p.m[i] * p.l[i] * p.l[i] / 12.0);
        for i in 0..3 {
            prop_assert!((p.a[i] - a[i]).abs() <= 1e-15 && (p.ic[i] - ic[i]).abs() <= 1e-18);
        }
        let (j, s) = seed_form(p.m, p.l, a, ic);
        let (m_seed, f_seed) = seed_equations(&j, &s, p.k, p.c, p.alpha, p.g, th, om, u[2] * 50.0);
        let model = arm::Model::new(p);
        let (m, f) = model.mass_and_forcing(&state(th, om, [u[0] * 0.01, u[1], u[2] * 50.0]));
        let m_rows: Vec<f64> = (0..3).flat_map(|r| (0..3).map(move |c| (r, c))).map(|(r, c)| m[(r, c)]).collect();
        prop_assert!(relative_error(&m_rows, &m_seed.concat()) <= 1e-12);
        prop_assert!(relative_error(f.as_slice(), &f_seed) <= 1e-12);
    }
}

/// The reference arm's J and S as tabulated from Dempster's data (kg·m², kg·m).
#[test]
fn reference_arm_inertia_matrix() {
    let p = arm::reference();
    let (j, s) = seed_form(p.m, p.l, p.a, p.ic);
    let model = arm::Model::new(p);
    let m = model.mass_matrix(&State::default());
    for r in 0..3 {
        for c in 0..3 {
            assert!((m[(r, c)] - j[r][c]).abs() < 1e-15);
        }
    }
    assert!((j[0][0] - 0.24018).abs() < 5e-5 && (j[0][1] - 0.08034).abs() < 5e-5);
    assert!((s[0] - 0.8351).abs() < 5e-4 && (s[1] - 0.24681).abs() < 5e-4);
}
