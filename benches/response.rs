//! Frequency responses and time integration: FRF of 1000 frequencies for the 8-DOF hand–arm
//! model; 10 s of the 8-DOF model under a 100 Hz sine and of the ISO 4-DOF body under a 5 Hz
//! sine, exact stepping beside the integrators, with the right-hand-side and Jacobian
//! evaluations each run needs.

use std::hint::black_box;

use biovib_core::analysis::{
    Method, Options, Response, Signal, Sine, frequency_response, frequency_response_direct,
    simulate, sweep,
};
use biovib_core::{DynModel, DynState, Erased};
use criterion::{Criterion, criterion_group, criterion_main};
use models::{body_4dof_iso, hand_arm_8dof};

fn sine(amplitude: f64, f: f64) -> [Signal; 1] {
    [Signal::Sines(vec![Sine {
        amplitude,
        frequency_hz: f,
        phase_rad: 0.0,
    }])]
}

fn bench(c: &mut Criterion) {
    let hand = Erased::<_, 8, 1>(hand_arm_8dof::Model::new(hand_arm_8dof::published()));
    let lin = hand
        .linearize(&DynState::at_rest(&[0.0; 8], 1), &[0.0; 8])
        .unwrap();
    let freqs = sweep(1.0, 1000.0, 1000, true).unwrap();
    let mut g = c.benchmark_group("response");
    // The modal superposition (the default for an undamped or proportionally damped model)
    // beside the direct solve at every frequency.
    g.bench_function("hand-arm-8dof FRF, 1000 frequencies (modal)", |b| {
        b.iter(|| {
            frequency_response(
                black_box(&lin),
                0,
                &Response::Transmissibility(5),
                black_box(&freqs),
            )
            .unwrap()
        })
    });
    g.bench_function("hand-arm-8dof FRF, 1000 frequencies (direct)", |b| {
        b.iter(|| {
            frequency_response_direct(
                black_box(&lin),
                0,
                &Response::Transmissibility(5),
                black_box(&freqs),
            )
            .unwrap()
        })
    });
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
    for method in [Method::Exact, Method::Tsit45, Method::Bdf] {
        let o = Options { method, ..opts };
        let r = simulate(&hand_model, &sine(1e-3, 100.0), [0.0; 8], [0.0; 8], &o).unwrap();
        eprintln!("hand-arm-8dof 10 s, 100 Hz, {method:?}: {:?}", r.statistics);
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

criterion_group!(benches, bench);
criterion_main!(benches);
