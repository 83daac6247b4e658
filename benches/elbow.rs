//! Generated `mass_and_forcing` (and `mass_matrix` + `forcing`) of the elbow against a
//! hand-written implementation of the same equations, side by side.

#[path = "../tests/common/elbow_hand.rs"]
mod elbow_hand;

use std::hint::black_box;

use biovib_core::{Lagrangian, State};
use criterion::{Criterion, criterion_group, criterion_main};
use models::elbow_2dof::{self, Model};
use nalgebra::SVector;

/// 64 varied states, so that nothing is constant-folded or branch-predicted away.
fn states() -> Vec<State<2, 1>> {
    (0..64)
        .map(|i| {
            let x = i as f64 * 0.37;
            State {
                t: 0.0,
                q: SVector::from([x.sin(), 1.5 + 0.3 * x.cos()]),
                qd: SVector::from([2.0 * (1.3 * x).sin(), -3.0 * (0.7 * x).cos()]),
                u: SVector::from([1e-3 * (2.1 * x).sin()]),
                ud: SVector::from([0.2 * (1.7 * x).cos()]),
                udd: SVector::from([0.0]),
            }
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let params = elbow_2dof::reference();
    let model = Model::new(params);
    let hand = elbow_hand::P::from_array(&params.to_array());
    let states = states();
    let mut g = c.benchmark_group("elbow M and f, 64 states");
    g.bench_function("hand-written", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for s in black_box(&states) {
                let (m, f) = black_box(elbow_hand::mass_and_forcing(
                    black_box(&hand),
                    s.q.into(),
                    s.qd.into(),
                    s.u[0],
                    s.ud[0],
                ));
                acc += m[0][1] + f[0] + f[1];
            }
            acc
        })
    });
    g.bench_function("generated mass_and_forcing", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for s in black_box(&states) {
                let (m, f) = black_box(black_box(&model).mass_and_forcing(s));
                acc += m[(0, 1)] + f[0] + f[1];
            }
            acc
        })
    });
    g.bench_function("generated mass_matrix + forcing", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for s in black_box(&states) {
                let m = black_box(black_box(&model).mass_matrix(s));
                let f = black_box(black_box(&model).forcing(s));
                acc += m[(0, 1)] + f[0] + f[1];
            }
            acc
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
