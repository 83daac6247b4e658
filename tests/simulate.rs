//! Layer 4, time domain: closed forms, steady state against the frequency response, energy
//! conservation and balance, stiff against non-stiff, and typed failures.

mod common;

use std::f64::consts::TAU;

use biovib_core::analysis::{
    Method, Options, Response, Signal, SimulationError, Sine, frequency_response, simulate,
};
use biovib_core::{Energies, Lagrangian, LinearSystem, ModelError, State};
use common::test_models::oscillator;
use models::{body_4dof_iso, elbow_2dof, hand_arm_8dof};
use nalgebra::SVector;

fn sine(amplitude: f64, f: f64) -> Signal {
    Signal::Sines(vec![Sine {
        amplitude,
        frequency_hz: f,
        phase_rad: 0.0,
    }])
}

fn dyn_lin<M: Lagrangian<N, NU>, const N: usize, const NU: usize>(m: &M) -> LinearSystem {
    m.linearize(&State::default(), &SVector::zeros())
        .to_dynamic()
}

/// Amplitude and phase (rad) of the fundamental at `f` over the samples with t ≥ t0, by
/// projection on sin and cos over whole periods.
fn harmonic(t: &[f64], x: &[f64], f: f64, t0: f64) -> (f64, f64) {
    let w = TAU * f;
    let (mut s, mut c, mut n) = (0.0, 0.0, 0);
    let t_end = t[t.len() - 1];
    // The half-open window [t0, t_end) of whole periods: counting both ends would bias it.
    let eps = 1e-9 * t_end;
    for (ti, xi) in t.iter().zip(x) {
        if *ti >= t0 - eps && *ti < t_end - eps {
            s += xi * (w * ti).sin();
            c += xi * (w * ti).cos();
            n += 1;
        }
    }
    let (a, b) = (2.0 * s / n as f64, 2.0 * c / n as f64);
    ((a * a + b * b).sqrt(), b.atan2(a))
}

#[test]
fn oscillator_step_free_response_matches_the_closed_form() {
    let (m, k, c) = (2.0, 8.0e3, 8.0);
    let model = oscillator::Model::new(oscillator::Params { m, k, c });
    let opts = Options {
        t_end: 1.0,
        dt_out: 1e-3,
        rtol: 1e-10,
        atol: 1e-12,
        method: Method::Tsit45,
        rk4_step: None,
        max_steps: None,
    };
    let r = simulate(&model, &[Signal::Zero], [0.01], [0.0], &opts).unwrap();
    let wn = (k / m).sqrt();
    let zeta = c / (2.0 * (k * m).sqrt());
    let wd = wn * (1.0 - zeta * zeta).sqrt();
    for (t, q) in r.t.iter().zip(&r.q) {
        let exact =
            0.01 * (-zeta * wn * t).exp() * ((wd * t).cos() + zeta * wn / wd * (wd * t).sin());
        assert!((q[0] - exact).abs() < 1e-8, "t = {t}: {} vs {exact}", q[0]);
    }
}

/// A lightly damped oscillator swinging freely for 200 000 exact steps (20 s every 0.1 ms),
/// against its closed form: the state is re-evaluated from the start every few hundred steps,
/// so that the rounding of `e^{λh}`, the same in every step, does not accumulate. Measured:
/// 2.8e-13 of the amplitude, against 1.7e-12 without the re-evaluation; the closed form in f64
/// is itself off by up to ≈ ωt·ε ≈ 3e-13.
#[test]
fn exact_stepping_does_not_drift_over_many_steps() {
    let (m, k, c) = (2.0, 8.0e3, 0.08);
    let model = oscillator::Model::new(oscillator::Params { m, k, c });
    let opts = Options {
        t_end: 20.0,
        dt_out: 1e-4,
        method: Method::Exact,
        ..Options::default()
    };
    let r = simulate(&model, &[Signal::Zero], [0.01], [0.0], &opts).unwrap();
    let wn = (k / m).sqrt();
    let zeta = c / (2.0 * (k * m).sqrt());
    let wd = wn * (1.0 - zeta * zeta).sqrt();
    let mut worst: f64 = 0.0;
    for (t, q) in r.t.iter().zip(&r.q) {
        let exact =
            0.01 * (-zeta * wn * t).exp() * ((wd * t).cos() + zeta * wn / wd * (wd * t).sin());
        worst = worst.max((q[0] - exact).abs() / 0.01);
    }
    assert!(worst <= 1e-12, "{worst:.1e} of the amplitude");
}

/// The ISO body under a 5 Hz sine from a displaced start, 10 s at 10 kHz: its output times
/// 0.0001·k make steps whose lengths differ by ulps of t, against the same run every 2⁻¹³ s,
/// whose steps are all alike. Its modes' contributions to q̇ cancel, so that any inconsistency
/// between the steps and the forcing shows in q̇: at every half second the two runs' q̇ agree
/// to 1e-12 of its largest value at those times. Measured 3.7e-13; 1.3e-11 without the first-order
/// correction of each step for its length (`LATE` in `analysis/simulate/exact.rs`).
#[test]
fn exact_steps_of_unequal_length_stay_consistent() {
    let model = body_4dof_iso::Model::new(body_4dof_iso::published());
    let run = |dt_out: f64| {
        let opts = Options {
            t_end: 10.0,
            dt_out,
            method: Method::Exact,
            ..Options::default()
        };
        let q0 = [1e-3, 0.0, 0.0, -1e-3];
        simulate(&model, &[sine(1e-3, 5.0)], q0, [0.0; 4], &opts).unwrap()
    };
    let (decimal, binary) = (run(1e-4), run(2f64.powi(-13)));
    // At the half seconds, past the start's transient, relative to the largest q̇ there.
    let at = |k: usize| (&decimal.qd[5000 * k], &binary.qd[4096 * k]);
    let largest = (1..=20)
        .flat_map(|k| at(k).1.iter().copied())
        .fold(0.0f64, |m, v| m.max(v.abs()));
    let mut worst: f64 = 0.0;
    for k in 1..=20 {
        assert_eq!(decimal.t[5000 * k], binary.t[4096 * k]);
        let (a, b) = at(k);
        for (x, y) in a.iter().zip(b.iter()) {
            worst = worst.max((x - y).abs() / largest);
        }
    }
    assert!(worst <= 1e-12, "q̇ {worst:.1e} of its largest value apart");
}

/// The steady state of a long sine run, amplitude and phase, equals the frequency response to
/// 1e-4 (the transient has decayed by then: e^{−ζωt} < 1e-9).
fn check_steady_state<M: Lagrangian<N, 1>, const N: usize>(
    model: &M,
    coord: usize,
    f: f64,
    t_end: f64,
) {
    let opts = Options {
        t_end,
        dt_out: 1.0 / (f * 64.0),
        rtol: 1e-10,
        atol: 1e-14,
        method: Method::Tsit45,
        rk4_step: None,
        max_steps: None,
    };
    let r = simulate(model, &[sine(1e-3, f)], [0.0; N], [0.0; N], &opts).unwrap();
    let x: Vec<f64> = r.q.iter().map(|q| q[coord]).collect();
    // Whole periods at the end of the run.
    let (amp, phase) = harmonic(&r.t, &x, f, t_end - (2.0 * f).floor() / f);
    let h = frequency_response(&dyn_lin(model), 0, &Response::Transmissibility(coord), &[f])
        .unwrap()
        .values[0]
        * 1e-3;
    assert!(
        (amp - h.norm()).abs() <= 1e-4 * h.norm(),
        "amplitude {amp} vs {}",
        h.norm()
    );
    let dp = (phase - h.arg() + std::f64::consts::PI).rem_euclid(TAU) - std::f64::consts::PI;
    assert!(dp.abs() <= 1e-4, "phase {phase} vs {}", h.arg());
}

#[test]
fn sine_steady_state_matches_the_frequency_response() {
    let osc = oscillator::Model::new(oscillator::Params {
        m: 2.0,
        k: 8.0e3,
        c: 20.0,
    });
    check_steady_state(&osc, 0, 12.0, 6.0);
    // The Patil body with dampers added, head response to the seat at 3 Hz.
    let mut p = models::body_7dof_patil::published();
    p.c_chain = [400.0, 60.0, 60.0, 60.0, 60.0];
    (p.c56, p.c6, p.c7) = (500.0, 500.0, 500.0);
    check_steady_state(&models::body_7dof_patil::Model::new(p), 6, 3.0, 12.0);
}

#[test]
fn the_undamped_elbow_conserves_energy() {
    let mut p = elbow_2dof::reference();
    p.c1 = 0.0;
    p.c2 = 0.0;
    p.cg = 0.0;
    let model = elbow_2dof::Model::new(p);
    let q0 = [p.theta10 + 0.05, p.theta20 - 0.08];
    // About 100 periods of the slowest mode (15 Hz).
    let opts = Options {
        t_end: 7.0,
        dt_out: 1e-3,
        rtol: 1e-12,
        atol: 1e-14,
        method: Method::Tsit45,
        rk4_step: None,
        max_steps: None,
    };
    let r = simulate(&model, &[Signal::Zero], q0, [0.0, 0.0], &opts).unwrap();
    let energy = |q: &[f64], qd: &[f64]| {
        let (q, v) = ([q[0], q[1]], [qd[0], qd[1]]);
        model.kinetic_energy(&q, &v, &[0.0], &[0.0], 0.0)
            + model.potential_energy(&q, &v, &[0.0], &[0.0], 0.0)
    };
    let e0 = energy(&r.q[0], &r.qd[0]);
    // Relative to the energy that is exchanged (the vibration energy), not the gravity offset.
    let scale = r
        .q
        .iter()
        .zip(&r.qd)
        .map(|(q, qd)| model.kinetic_energy(&[q[0], q[1]], &[qd[0], qd[1]], &[0.0], &[0.0], 0.0))
        .fold(0.0, f64::max);
    let drift =
        r.q.iter()
            .zip(&r.qd)
            .map(|(q, qd)| (energy(q, qd) - e0).abs())
            .fold(0.0, f64::max);
    assert!(
        drift <= 1e-9 * scale,
        "energy drift {drift:e} of {scale:e} J ({} steps)",
        r.statistics.steps
    );
}

#[test]
fn stiff_and_non_stiff_methods_agree() {
    let model = hand_arm_8dof::Model::new(hand_arm_8dof::published());
    let input = [sine(1e-3, 100.0)];
    let base = Options {
        t_end: 0.2,
        dt_out: 1e-3,
        rtol: 1e-9,
        atol: 1e-12,
        method: Method::Tsit45,
        rk4_step: None,
        max_steps: None,
    };
    let a = simulate(&model, &input, [0.0; 8], [0.0; 8], &base).unwrap();
    let b = simulate(
        &model,
        &input,
        [0.0; 8],
        [0.0; 8],
        &Options {
            method: Method::Bdf,
            ..base
        },
    )
    .unwrap();
    let c = simulate(
        &model,
        &input,
        [0.0; 8],
        [0.0; 8],
        &Options {
            method: Method::TrBdf2,
            ..base
        },
    )
    .unwrap();
    let d = simulate(
        &model,
        &input,
        [0.0; 8],
        [0.0; 8],
        &Options {
            method: Method::Rk4,
            rk4_step: Some(1e-5),
            ..base
        },
    )
    .unwrap();
    let scale = a.q.iter().flatten().fold(0.0f64, |s, v| s.max(v.abs()));
    for other in [&b, &c, &d] {
        let diff =
            a.q.iter()
                .flatten()
                .zip(other.q.iter().flatten())
                .fold(0.0f64, |s, (x, y)| s.max((x - y).abs()));
        assert!(
            diff <= 1e-5 * scale,
            "{:?}: {diff:e} of {scale:e}",
            other.method
        );
    }
}

#[test]
fn auto_steps_the_linear_iso_model_exactly() {
    let model = body_4dof_iso::Model::new(body_4dof_iso::published());
    let opts = Options {
        t_end: 10.0,
        dt_out: 1e-3,
        rtol: 1e-6,
        atol: 1e-9,
        method: Method::Auto,
        rk4_step: None,
        max_steps: None,
    };
    let r = simulate(&model, &[sine(1e-3, 5.0)], [0.0; 4], [0.0; 4], &opts).unwrap();
    assert_eq!(r.method, Method::Exact);
    assert_eq!(r.t.len(), 10_001);
    // The head moves about |T(5 Hz)| ≈ 2.3 times the support.
    let head: Vec<f64> = r.q.iter().map(|q| q[3]).collect();
    let (amp, _) = harmonic(&r.t, &head, 5.0, 5.0);
    assert!((amp / 1e-3 - 2.33).abs() < 0.05, "{amp}");
}

/// Stiffness is fast *decay*, not fast oscillation: the ISO model's lightly damped 2.6 kHz mode
/// must be followed, so its spectrum is not stiff; with heavy dampers it is.
#[test]
fn stiffness_is_decay_not_oscillation() {
    use biovib_core::Erased;
    use biovib_core::analysis::choose_method;
    let stiff = |p: body_4dof_iso::Params, t_end: f64| {
        let m = Erased::new(body_4dof_iso::Model::new(p));
        let (_, spec) = choose_method(&m, &[Signal::Zero], &[0.0; 8], t_end).unwrap();
        spec.is_stiff(t_end)
    };
    let mut p = body_4dof_iso::published();
    assert!(!stiff(p, 10.0), "light damping");
    p.c = [0.0; 4];
    assert!(!stiff(p, 10.0), "no damping");
    p.c = [1.0e6, 578.0, 2964.0, 901.8];
    assert!(stiff(p, 10.0), "an overdamped fast level");
    assert!(!stiff(p, 1e-3), "a short run is not stiff");
}

#[test]
fn failures_are_typed_errors_with_a_time() {
    // The oscillator with m, k, c, from q = 0.1 m at rest: its error.
    let failure = |m: f64, k: f64, c: f64, options: Options| {
        let model = oscillator::Model::new(oscillator::Params { m, k, c });
        simulate(&model, &[Signal::Zero], [0.1], [0.0], &options).unwrap_err()
    };
    // A mass matrix that is not positive definite.
    let e = failure(
        0.0,
        1.0,
        0.0,
        Options {
            method: Method::Tsit45,
            ..Options::default()
        },
    );
    assert!(
        matches!(e, SimulationError::Model(ModelError::MassNotPositiveDefinite { t }) if t == 0.0),
        "{e}"
    );
    // A fixed step far beyond stability diverges.
    let e = failure(
        1.0,
        1.0e8,
        0.0,
        Options {
            method: Method::Rk4,
            rk4_step: Some(1e-2),
            t_end: 100.0,
            dt_out: 0.1,
            ..Options::default()
        },
    );
    assert!(
        matches!(e, SimulationError::Diverged { t } if t > 0.0),
        "{e}"
    );
    // Exact stepping of a linear model that grows without bound (negative damping: the
    // amplitude e^{25 t}) reports where it overflows, about t = 28 s.
    let e = failure(
        1.0,
        1.0e4,
        -50.0,
        Options {
            method: Method::Exact,
            t_end: 100.0,
            dt_out: 0.1,
            ..Options::default()
        },
    );
    assert!(
        matches!(e, SimulationError::Diverged { t } if (25.0..30.0).contains(&t)),
        "{e}"
    );
    // Bad settings.
    let model = oscillator::Model::new(oscillator::Params {
        m: 1.0,
        k: 1.0,
        c: 0.0,
    });
    assert!(
        simulate(
            &model,
            &[Signal::Zero],
            [0.1],
            [0.0],
            &Options {
                t_end: -1.0,
                ..Options::default()
            }
        )
        .is_err()
    );
}

/// With damping and a driven handle, along a run `E(t) − E(0) = ∫ (−2D + F_u u̇) dt`, where
/// E = T + V and F_u u̇ is the power the handle puts in (the elbow's T holds no input).
#[test]
fn the_damped_driven_elbow_balances_its_energy() {
    let p = elbow_2dof::reference();
    let model = elbow_2dof::Model::new(p);
    let signal = Signal::parse("multisine:2e-3@3+1e-3@17@40").unwrap();
    let dt = 1e-4;
    let opts = Options {
        t_end: 1.0,
        dt_out: dt,
        rtol: 1e-11,
        atol: 1e-13,
        method: Method::Tsit45,
        rk4_step: None,
        max_steps: None,
    };
    let q0 = [p.theta10 + 0.02, p.theta20 - 0.03];
    let r = simulate(
        &model,
        std::slice::from_ref(&signal).try_into().unwrap(),
        q0,
        [0.0; 2],
        &opts,
    )
    .unwrap();
    let mut energy = Vec::new();
    let mut rate = Vec::new();
    for (i, &t) in r.t.iter().enumerate() {
        let [u, ud, udd] = signal.eval(t);
        let (q, v) = ([r.q[i][0], r.q[i][1]], [r.qd[i][0], r.qd[i][1]]);
        let e = model.kinetic_energy(&q, &v, &[u], &[ud], t)
            + model.potential_energy(&q, &v, &[u], &[ud], t);
        let d = model.dissipation_function(&q, &v, &[u], &[ud], t);
        let s = State::<2, 1> {
            t,
            q: SVector::from(q),
            qd: SVector::from(v),
            u: SVector::from([u]),
            ud: SVector::from([ud]),
            udd: SVector::from([udd]),
        };
        let fu = model.input_forces(&s, &model.accelerations(&s).unwrap())[0];
        energy.push(e);
        rate.push(-2.0 * d + fu * ud);
    }
    // Simpson's rule over pairs of intervals, checked every 0.1 s.
    let mut integral = 0.0;
    let mut largest = 0.0f64;
    let mut worst = 0.0f64;
    for k in (2..r.t.len()).step_by(2) {
        integral += dt / 3.0 * (rate[k - 2] + 4.0 * rate[k - 1] + rate[k]);
        largest = largest
            .max(integral.abs())
            .max((energy[k] - energy[0]).abs());
        if k % 1000 == 0 {
            worst = worst.max((energy[k] - energy[0] - integral).abs());
        }
    }
    assert!(largest > 1e-3, "the run exchanges energy ({largest} J)");
    assert!(
        worst <= 1e-6 * largest,
        "balance off by {worst:e} J of {largest:e} J"
    );
}

#[test]
fn a_mass_matrix_that_fails_mid_run_stops_with_its_time() {
    use common::test_models::draining_mass;
    let model = draining_mass::Model::new(draining_mass::Params { m: 1.0, k: 100.0 });
    // u = 2 sin(2π t) reaches 1 at t = 1/12 s.
    let signal = [sine(2.0, 1.0)];
    for method in [Method::Tsit45, Method::TrBdf2, Method::Rk4] {
        let opts = Options {
            t_end: 0.5,
            dt_out: 1e-3,
            method,
            ..Options::default()
        };
        let e = simulate(&model, &signal, [0.01], [0.0], &opts).unwrap_err();
        // Either M is caught non-positive, or, as M → 0⁺ makes q̈ blow up, the step size
        // collapses just before: both are typed errors that say when.
        let t = match e {
            SimulationError::Model(ModelError::MassNotPositiveDefinite { t })
            | SimulationError::Solver { t, .. } => t,
            other => panic!("{method:?}: {other}"),
        };
        assert!((t - 1.0 / 12.0).abs() < 2e-3, "{method:?}: at {t} s");
    }
}

/// A linear model with a constant, non-diagonal M (a cart with a pendulum-like coupled mass in
/// translation): the adaptive methods factor M once (the structure says it is constant) and
/// must agree with exact stepping, as must the diagonal-M model driven the same way.
#[biovib_macros::lagrangian]
#[allow(dead_code)]
mod coupled_carts {
    pub struct Params {
        /// Masses, kg.
        pub m: [f64; 2],
        /// Stiffnesses, N/m.
        pub k: [f64; 2],
        /// Dampers, N·s/m.
        pub c: [f64; 2],
    }
    pub struct Coords {
        /// The first cart and the second cart relative to it, m.
        pub x: [f64; 2],
    }
    pub struct Inputs {
        /// Base displacement, m.
        pub u: f64,
    }
    pub fn kinetic(p: &Params, _q: &Coords, v: &Coords) -> f64 {
        // Relative coordinates: M = [[m0 + m1, m1], [m1, m1]].
        0.5 * p.m[0] * v.x[0] * v.x[0] + 0.5 * p.m[1] * (v.x[0] + v.x[1]).powi(2)
    }
    pub fn potential(p: &Params, q: &Coords, u: &Inputs) -> f64 {
        0.5 * p.k[0] * (q.x[0] - u.u).powi(2) + 0.5 * p.k[1] * q.x[1] * q.x[1]
    }
    pub fn dissipation(p: &Params, v: &Coords) -> f64 {
        0.5 * p.c[0] * v.x[0] * v.x[0] + 0.5 * p.c[1] * v.x[1] * v.x[1]
    }
}

#[test]
fn a_constant_mass_factored_once_agrees_with_exact_stepping() {
    use coupled_carts::{Model, Params};
    let model = Model::new(Params {
        m: [2.0, 0.7],
        k: [4.0e3, 1.5e3],
        c: [3.0, 1.0],
    });
    const { assert!(Model::STRUCTURE.constant_mass && !Model::STRUCTURE.diagonal_mass) };
    let hand = hand_arm_8dof::Model::new(hand_arm_8dof::published());
    const { assert!(hand_arm_8dof::Model::STRUCTURE.diagonal_mass) };
    let run = |method| Options {
        t_end: 0.5,
        dt_out: 1e-3,
        rtol: 1e-10,
        atol: 1e-13,
        method,
        rk4_step: None,
        max_steps: None,
    };
    let input = [sine(1e-3, 9.0)];
    let exact = simulate(&model, &input, [0.0; 2], [0.0; 2], &run(Method::Exact)).unwrap();
    let hand_exact = simulate(&hand, &input, [0.0; 8], [0.0; 8], &run(Method::Exact)).unwrap();
    for method in [Method::Tsit45, Method::Bdf] {
        let r = simulate(&model, &input, [0.0; 2], [0.0; 2], &run(method)).unwrap();
        let h = simulate(&hand, &input, [0.0; 8], [0.0; 8], &run(method)).unwrap();
        for (a, b) in [(&r, &exact), (&h, &hand_exact)] {
            let amp = b.q.iter().flatten().fold(0.0f64, |s, v| s.max(v.abs()));
            let worst =
                a.q.iter()
                    .flatten()
                    .zip(b.q.iter().flatten())
                    .fold(0.0f64, |s, (x, y)| s.max((x - y).abs()));
            // Tolerance 1e-10 local: a global error well below 1e-6 of the amplitude.
            assert!(worst <= 1e-6 * amp, "{method:?}: {worst:.2e} of {amp:.2e}");
        }
        // The accelerations sampled with the kept factor are M⁻¹f of the sampled state.
        let last = r.q.len() - 1;
        let t = r.t[last];
        let [u, ud, udd] = input[0].eval(t);
        let s = State {
            t,
            q: SVector::from_column_slice(&r.q[last]),
            qd: SVector::from_column_slice(&r.qd[last]),
            u: SVector::from_element(u),
            ud: SVector::from_element(ud),
            udd: SVector::from_element(udd),
        };
        let expect = model.accelerations(&s).unwrap();
        for (a, b) in r.qdd[last].iter().zip(expect.iter()) {
            assert!((a - b).abs() <= 1e-12 * expect.amax(), "{a} vs {b}");
        }
    }
}
