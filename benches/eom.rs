//! M and f of N-link pendulum chains (N = 2, 4, 8, 16), the generated `mass_and_forcing` at 16
//! states: the figures the peer comparison (`benches/peers/peers.py`) sets beside SymPy → CSE →
//! C of the same chains at the same parameters and states. Beside each, the same 16 states
//! through `mass_and_forcing_batch` (SIMD lanes), and the ratio of the two timed interleaved.

use std::hint::black_box;

use biovib_core::{Lagrangian, State};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use nalgebra::{SMatrix, SVector};

#[path = "common/interleaved.rs"]
mod interleaved;
use interleaved::interleaved;

#[macro_use]
#[path = "../tests/common/chain8.rs"]
mod chain8;

use biovib_macros::lagrangian;
use chain8::chain8 as eight;

pendulum_chain!(chain2, 2);
pendulum_chain!(chain4, 4);
pendulum_chain!(chain16, 16);

/// The peer comparison's 16 states: θ_i = 0.3 sin(i + s), θ̇_i = 0.8 cos(2i + s).
fn states<const N: usize>() -> Vec<State<N, 0>> {
    (0..16)
        .map(|s| {
            let theta = std::array::from_fn(|i| 0.3 * (i as f64 + s as f64).sin());
            let omega = std::array::from_fn(|i| 0.8 * (2.0 * i as f64 + s as f64).cos());
            State::new(theta, omega)
        })
        .collect()
}

macro_rules! bench_chain {
    ($g:expr, $module:ident, $n:literal) => {{
        let model = $module::Model::new($module::Params {
            m: [1.0; $n],
            l: [0.3; $n],
            k: [10.0; $n],
            c: [0.5; $n],
            g: 9.81,
        });
        let states = states::<$n>();
        let scalar = || {
            let mut sum = 0.0;
            for s in &states {
                let (m, f) = black_box(black_box(&model).mass_and_forcing(black_box(s)));
                sum += m[(0, 0)] + f[0];
            }
            sum
        };
        let out = std::cell::RefCell::new(vec![(SMatrix::zeros(), SVector::zeros()); states.len()]);
        let batched = || {
            let mut out = out.borrow_mut();
            black_box(&model)
                .mass_and_forcing_batch(black_box(&states), &mut out)
                .unwrap();
            black_box(&mut *out);
            out.iter().map(|(m, f)| m[(0, 0)] + f[0]).sum::<f64>()
        };
        interleaved(
            concat!(stringify!($n), "-link chain, batched / scalar"),
            2000,
            101,
            &|| {
                black_box(scalar());
            },
            &|| {
                black_box(batched());
            },
        );
        $g.bench_function(concat!(stringify!($n), "-link chain, M and f"), |b| {
            b.iter(scalar)
        });
        $g.bench_function(
            concat!(stringify!($n), "-link chain, M and f, batched"),
            |b| b.iter(batched),
        );
    }};
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("equations of motion, per state");
    g.throughput(Throughput::Elements(16));
    bench_chain!(g, chain2, 2);
    bench_chain!(g, chain4, 4);
    bench_chain!(g, eight, 8);
    bench_chain!(g, chain16, 16);
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
