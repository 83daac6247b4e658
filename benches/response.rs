//! Frequency responses and time integration: FRF of 1000 frequencies for the 8-DOF hand–arm
//! model; 10 s of the 8-DOF model under a 100 Hz sine and of the ISO 4-DOF body under a 5 Hz
//! sine, exact stepping beside the integrators, with the right-hand-side and Jacobian
//! evaluations each run needs; the cost of one right-hand side (M q̈ = f) by the general path
//! (M and f, Cholesky) beside the paths the models' structure allows; 10 s of a nonlinear
//! pendulum (the 8-link chain, M depends on the angles) with Tsit45.

#[path = "../tests/common/chain8.rs"]
mod chain8;

use std::hint::black_box;

use biovib_core::analysis::{
    Method, Options, Response, Signal, Sine, frequency_response, frequency_response_direct,
    simulate, simulate_into, sweep,
};
use biovib_core::model::solve_spd;
use biovib_core::{DynModel, DynState, Erased, Lagrangian, State};
use criterion::{Criterion, criterion_group, criterion_main};
use models::{body_4dof_iso, hand_arm_8dof};
use nalgebra::SVector;

#[path = "common/interleaved.rs"]
mod interleaved;
use interleaved::interleaved;

type Frf = fn(
    &biovib_core::LinearSystem,
    usize,
    &Response,
    &[f64],
) -> Result<biovib_core::analysis::FrequencyResponse, biovib_core::analysis::FrfError>;

/// The 8-DOF model under a 100 Hz, 1 mm sine from rest, every sample passed to a sink that
/// keeps one number (the collecting `simulate` allocates four vectors per sample on top).
fn streamed(model: &dyn DynModel, o: &Options) -> f64 {
    let mut last = 0.0;
    simulate_into(
        model,
        &sine(1e-3, 100.0),
        &[0.0; 8],
        &[0.0; 8],
        o,
        &mut |_| {},
        &mut |sample| {
            last = sample.q()[7];
            Ok(())
        },
    )
    .unwrap();
    last
}

fn sine(amplitude: f64, f: f64) -> [Signal; 1] {
    [Signal::Sines(vec![Sine {
        amplitude,
        frequency_hz: f,
        phase_rad: 0.0,
    }])]
}

/// One right-hand side of the 8-DOF model (constant, diagonal M) and of the 8-link chain
/// (M depends on q, solved by LDLᵀ), each beside the general path.
fn right_hand_side(c: &mut Criterion) {
    let mut g = c.benchmark_group("right-hand side");
    let hand = hand_arm_8dof::Model::new(hand_arm_8dof::published());
    let s = State::<8, 1> {
        q: SVector::from_fn(|i, _| 1e-4 * (i as f64 + 1.0).sin()),
        qd: SVector::from_fn(|i, _| 1e-2 * (i as f64 + 1.0).cos()),
        u: SVector::from_element(1e-4),
        ..Default::default()
    };
    g.bench_function("hand-arm-8dof, general (M, f, LDLᵀ)", |b| {
        b.iter(|| {
            let (m, f) = black_box(&hand).mass_and_forcing(black_box(&s));
            solve_spd(m, f, s.t).unwrap()
        })
    });
    g.bench_function("hand-arm-8dof, accelerations (diagonal M)", |b| {
        b.iter(|| black_box(&hand).accelerations(black_box(&s)).unwrap())
    });
    // What the integrators do for a constant M: the factor kept, the forcing alone per call.
    let inverse = hand.mass_matrix(&s).map_diagonal(|v| 1.0 / v);
    g.bench_function("hand-arm-8dof, forcing and the kept factor", |b| {
        b.iter(|| {
            black_box(&hand)
                .forcing(black_box(&s))
                .component_mul(&inverse)
        })
    });
    let chain = chain8::chain8::Model::new(chain_params());
    let theta: [f64; 8] = std::array::from_fn(|i| 0.3 * (i as f64).sin());
    let omega: [f64; 8] = std::array::from_fn(|i| 0.8 * (2.0 * i as f64).cos());
    let sc = State::<8, 0>::new(theta, omega);
    g.bench_function("8-link chain, accelerations (M(q), LDLᵀ)", |b| {
        b.iter(|| black_box(&chain).accelerations(black_box(&sc)).unwrap())
    });
    // The baseline: the same M and f solved by nalgebra's Cholesky of static size.
    let cholesky = |chain: &chain8::chain8::Model, s: &State<8, 0>| {
        let (m, f) = chain.mass_and_forcing(s);
        m.cholesky().expect("positive definite").solve(&f)
    };
    g.bench_function("8-link chain, M and f, nalgebra's Cholesky", |b| {
        b.iter(|| cholesky(black_box(&chain), black_box(&sc)))
    });
    g.finish();
    interleaved(
        "8-link chain right-hand side, LDLᵀ / nalgebra's Cholesky",
        1000,
        101,
        &|| {
            black_box(cholesky(black_box(&chain), black_box(&sc)));
        },
        &|| {
            black_box(black_box(&chain).accelerations(black_box(&sc)).unwrap());
        },
    );
}

fn chain_params() -> chain8::chain8::Params {
    chain8::chain8::Params {
        m: [1.0, 0.8, 1.2, 0.5, 0.9, 1.1, 0.7, 0.6],
        l: [0.3, 0.25, 0.2, 0.35, 0.15, 0.3, 0.2, 0.25],
        k: [10.0; 8],
        c: [0.5; 8],
        g: 9.81,
    }
}

fn bench(c: &mut Criterion) {
    let hand = Erased::<_, 8, 1>(hand_arm_8dof::Model::new(hand_arm_8dof::published()));
    let lin = hand
        .linearize(&DynState::at_rest(&[0.0; 8], 1), &[0.0; 8])
        .unwrap();
    let freqs = sweep(1.0, 1000.0, 1000, true).unwrap();
    let fr = |f: Frf, lin: &biovib_core::LinearSystem, j: usize| {
        black_box(f(lin, 0, &Response::Transmissibility(j), &freqs).unwrap());
    };
    interleaved(
        "hand-arm-8dof FRF, modal / direct",
        10,
        51,
        &|| fr(frequency_response_direct, &lin, 5),
        &|| fr(frequency_response, &lin, 5),
    );
    // A non-proportionally damped model: complex modes beside the direct solve.
    let iso = Erased::<_, 4, 1>(body_4dof_iso::Model::new(body_4dof_iso::published()));
    let iso_lin = iso
        .linearize(&DynState::at_rest(&[0.0; 4], 1), &[0.0; 4])
        .unwrap();
    interleaved(
        "body-4dof-iso FRF, complex modes / direct",
        10,
        51,
        &|| fr(frequency_response_direct, &iso_lin, 3),
        &|| fr(frequency_response, &iso_lin, 3),
    );
    let mut g = c.benchmark_group("response");
    // The modal superposition (the default for an undamped or proportionally damped model;
    // complex modes for the ISO body, whose damping couples its modes) beside the direct
    // solve at every frequency.
    for (model, lin, output, paths) in [
        (
            "hand-arm-8dof",
            &lin,
            5,
            [
                ("modal", frequency_response as Frf),
                ("direct", frequency_response_direct as Frf),
            ],
        ),
        (
            "body-4dof-iso",
            &iso_lin,
            3,
            [
                ("complex modes", frequency_response as Frf),
                ("direct", frequency_response_direct as Frf),
            ],
        ),
    ] {
        for (name, f) in paths {
            g.bench_function(format!("{model} FRF, 1000 frequencies ({name})"), |b| {
                b.iter(|| {
                    f(
                        black_box(lin),
                        0,
                        &Response::Transmissibility(output),
                        black_box(&freqs),
                    )
                    .unwrap()
                })
            });
        }
    }
    g.sample_size(10);
    let hand_model = hand_arm_8dof::Model::new(hand_arm_8dof::published());
    let iso_model = body_4dof_iso::Model::new(body_4dof_iso::published());
    let opts = Options {
        t_end: 10.0,
        dt_out: 1e-3,
        rtol: 1e-6,
        atol: 1e-9,
        method: Method::Auto,
        rk4_step: None,
        max_steps: None,
    };
    // The 8-DOF runs at the default tolerances (what `simulate` uses unless told otherwise).
    for method in [Method::Exact, Method::Tsit45, Method::Bdf] {
        let o = Options {
            method,
            t_end: 10.0,
            ..Options::default()
        };
        let r = simulate(&hand_model, &sine(1e-3, 100.0), [0.0; 8], [0.0; 8], &o).unwrap();
        eprintln!("hand-arm-8dof 10 s, 100 Hz, {method:?}: {:?}", r.statistics);
        // The integration alone (`streamed`). Exact stepping costs per output, an adaptive method per step: both at 10 000 and
        // at 1 000 outputs.
        let dynamic = Erased::<_, 8, 1>(hand_model);
        for dt_out in [1e-3, 1e-2] {
            let o = Options { dt_out, ..o };
            g.bench_function(
                format!("hand-arm-8dof 10 s at 100 Hz, {method:?}, streamed every {dt_out} s"),
                |b| b.iter(|| streamed(black_box(&dynamic), &o)),
            );
        }
        g.bench_function(format!("hand-arm-8dof 10 s at 100 Hz, {method:?}"), |b| {
            b.iter(|| {
                simulate(
                    black_box(&hand_model),
                    &sine(1e-3, 100.0),
                    [0.0; 8],
                    [0.0; 8],
                    &o,
                )
                .unwrap()
            })
        });
    }
    let dynamic = Erased::<_, 8, 1>(hand_model);
    for dt_out in [1e-3, 1e-2] {
        let run = |method| {
            let o = Options {
                method,
                t_end: 10.0,
                dt_out,
                ..Options::default()
            };
            black_box(streamed(&dynamic, &o));
        };
        interleaved(
            &format!("hand-arm-8dof 10 s every {dt_out} s, exact / Tsit45"),
            1,
            11,
            &|| run(Method::Tsit45),
            &|| run(Method::Exact),
        );
    }
    for method in [
        Method::Exact,
        Method::Tsit45,
        Method::TrBdf2,
        Method::Esdirk34,
        Method::Bdf,
    ] {
        let o = Options { method, ..opts };
        let r = simulate(&iso_model, &sine(1e-3, 5.0), [0.0; 4], [0.0; 4], &o).unwrap();
        eprintln!("body-4dof-iso 10 s, 5 Hz, {method:?}: {:?}", r.statistics);
        g.bench_function(format!("body-4dof-iso 10 s at 5 Hz, {method:?}"), |b| {
            b.iter(|| {
                simulate(
                    black_box(&iso_model),
                    &sine(1e-3, 5.0),
                    [0.0; 4],
                    [0.0; 4],
                    &o,
                )
                .unwrap()
            })
        });
    }
    g.finish();
}

/// 10 s of the 8-link chain swinging from a displaced posture, Tsit45 at the default
/// tolerances: a nonlinear model whose M must be factored at every right-hand side.
fn pendulum(c: &mut Criterion) {
    let chain = chain8::chain8::Model::new(chain_params());
    let q0 = [0.4, 0.3, 0.2, 0.1, 0.0, -0.1, -0.2, -0.3];
    let o = Options {
        method: Method::Tsit45,
        t_end: 10.0,
        dt_out: 1e-2,
        ..Options::default()
    };
    let r = simulate(&chain, &[], q0, [0.0; 8], &o).unwrap();
    eprintln!("8-link chain 10 s, Tsit45: {:?}", r.statistics);
    let mut g = c.benchmark_group("response");
    g.sample_size(10);
    g.bench_function("8-link chain 10 s, Tsit45", |b| {
        b.iter(|| simulate(black_box(&chain), &[], q0, [0.0; 8], &o).unwrap())
    });
    g.finish();
}

criterion_group!(benches, right_hand_side, bench, pendulum);
criterion_main!(benches);
