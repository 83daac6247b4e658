//! The accelerations (and multipliers) of the 8-link chain in Cartesian coordinates, from the
//! KKT system of its 16 coordinates and 8 rods, against the same chain in its 8 angles
//! (LDLᵀ of the 8 × 8 mass matrix); and 1 s of the Cartesian chain swinging with Tsit45, whose
//! right-hand sides solve the KKT system in storage kept through the run.

#[path = "../tests/common/chain8.rs"]
mod chain8;
#[path = "../tests/common/chain8_cartesian.rs"]
mod chain8_cartesian;

use std::hint::black_box;

use biovib_core::analysis::{DynModel, DynState, Erased, Method, Options, simulate_into};
use biovib_core::{Lagrangian, State};
use chain8::chain8 as angles;
use chain8_cartesian::chain8_cartesian as cartesian;
use criterion::{Criterion, criterion_group, criterion_main};

const M: [f64; 8] = [1.0, 0.8, 1.2, 0.5, 0.9, 1.1, 0.7, 0.6];
const L: [f64; 8] = [0.3, 0.25, 0.2, 0.35, 0.15, 0.3, 0.2, 0.25];

/// 16 chain states: angles and rates, and the same states as points.
fn states() -> Vec<(State<8, 0>, DynState)> {
    (0..16)
        .map(|k| {
            let theta: [f64; 8] = std::array::from_fn(|i| 0.3 * (i as f64 + k as f64).sin());
            let omega: [f64; 8] = std::array::from_fn(|i| 0.8 * (2.0 * i as f64 + k as f64).cos());
            let mut s = DynState::zeros(16, 0);
            let (mut x, mut y, mut vx, mut vy) = (0.0, 0.0, 0.0, 0.0);
            for i in 0..8 {
                let (sn, cs) = theta[i].sin_cos();
                x += L[i] * sn;
                y += L[i] * cs;
                vx += L[i] * cs * omega[i];
                vy -= L[i] * sn * omega[i];
                s.q[i] = x;
                s.q[8 + i] = y;
                s.qd[i] = vx;
                s.qd[8 + i] = vy;
            }
            (State::new(theta, omega), s)
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let minimal = angles::Model::new(angles::Params {
        m: M,
        l: L,
        k: [0.0; 8],
        c: [0.0; 8],
        g: 9.81,
    });
    let constrained = Erased::new(cartesian::Model::new(cartesian::Params {
        m: M,
        l: L,
        g: 9.81,
    }));
    let states = states();
    let mut g = c.benchmark_group("8-link chain accelerations, 16 states");
    g.bench_function("minimal coordinates (8 angles)", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for (s, _) in black_box(&states) {
                acc += black_box(&minimal).accelerations(s).unwrap()[7];
            }
            acc
        })
    });
    g.bench_function("constrained (16 coordinates, 8 rods, KKT with λ)", |b| {
        let mut qdd = vec![0.0; 16];
        b.iter(|| {
            let mut acc = 0.0;
            for (_, s) in black_box(&states) {
                black_box(&constrained).accelerations(s, &mut qdd).unwrap();
                acc += qdd[15];
            }
            acc
        })
    });
    g.finish();
    let mut g = c.benchmark_group("8-link chain in Cartesian coordinates");
    g.sample_size(10);
    let start = &states[0].1;
    let options = Options {
        method: Method::Tsit45,
        t_end: 1.0,
        dt_out: 0.01,
        ..Options::default()
    };
    g.bench_function("1 s swinging, Tsit45", |b| {
        b.iter(|| {
            let mut last = 0.0;
            simulate_into(
                black_box(&constrained),
                &[],
                &start.q,
                &start.qd,
                &options,
                &mut |_| {},
                &mut |sample| {
                    last = sample.q()[15];
                    Ok(())
                },
            )
            .unwrap();
            last
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
