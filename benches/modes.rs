//! Modal analysis of the 8-DOF hand–arm model: linearisation (generated code) plus the
//! generalised symmetric eigenproblem, and the parts alone. The baseline is the general path
//! this crate used before (Cholesky of M in dynamic sizes, a vector per mode), kept here so
//! that every run measures the ratio.

use std::hint::black_box;

use biovib_core::analysis::{modes_of, natural_frequencies_of, undamped_modes, undamped_modes_of};
use biovib_core::{Lagrangian, State};
use criterion::{Criterion, criterion_group, criterion_main};
use models::hand_arm_8dof::{Model, published};
use nalgebra::{Cholesky, DMatrix, DVector, SVector};

#[path = "common/interleaved.rs"]
mod interleaved;
use interleaved::interleaved;

/// The general path as this crate had it: the same checks (finite, symmetric), `M = L Lᵀ`,
/// `A = L⁻¹ K L⁻ᵀ`, one triangular solve and one vector per mode.
fn baseline(m: &DMatrix<f64>, k: &DMatrix<f64>) -> (Vec<f64>, DMatrix<f64>) {
    let n = m.nrows();
    assert!(m.iter().chain(k.iter()).all(|v| v.is_finite()));
    for x in [m, k] {
        let asym = (x - x.transpose()).amax() / x.amax().max(f64::MIN_POSITIVE);
        assert!(asym <= 1e-9);
    }
    let l = Cholesky::new(m.clone()).expect("positive definite").l();
    let x = l.solve_lower_triangular(k).expect("regular");
    let a = l.solve_lower_triangular(&x.transpose()).expect("regular");
    let a = (&a + a.transpose()) * 0.5;
    let eig = a.symmetric_eigen();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&i, &j| eig.eigenvalues[i].total_cmp(&eig.eigenvalues[j]));
    let lt = l.transpose();
    let mut shapes = DMatrix::zeros(n, n);
    let mut omega = Vec::with_capacity(n);
    let scale = eig.eigenvalues.iter().fold(0.0f64, |s, v| s.max(v.abs()));
    for (col, &i) in order.iter().enumerate() {
        assert!(eig.eigenvalues[i] >= -1e-10 * scale.max(1.0));
        omega.push(eig.eigenvalues[i].max(0.0).sqrt());
        let v = eig.eigenvectors.column(i).into_owned();
        let mut phi: DVector<f64> = lt.solve_upper_triangular(&v).expect("regular");
        let largest = phi
            .iter()
            .copied()
            .fold(0.0f64, |b, x| if x.abs() > b.abs() { x } else { b });
        if largest < 0.0 {
            phi = -phi;
        }
        shapes.set_column(col, &phi);
    }
    (omega, shapes)
}

fn bench(c: &mut Criterion) {
    let model = Model::new(published());
    let s = State::<8, 1>::default();
    let mut g = c.benchmark_group("hand-arm-8dof modes");
    g.bench_function("linearize", |b| {
        b.iter(|| black_box(&model).linearize(black_box(&s), &SVector::zeros()))
    });
    let lin = model.linearize(&s, &SVector::zeros());
    let d = lin.to_dynamic();
    let (m, k) = (d.m.clone(), d.k.clone());
    interleaved(
        "static-size modes / baseline",
        1000,
        101,
        &|| {
            black_box(baseline(black_box(&m), black_box(&k)));
        },
        &|| {
            black_box(undamped_modes_of(black_box(&lin.m), black_box(&lin.k)).unwrap());
        },
    );
    g.bench_function("eigen, baseline (Cholesky, dynamic sizes)", |b| {
        b.iter(|| baseline(black_box(&m), black_box(&k)))
    });
    g.bench_function("eigen (dynamic sizes)", |b| {
        b.iter(|| undamped_modes(black_box(&m), black_box(&k)).unwrap())
    });
    g.bench_function("eigen (static sizes)", |b| {
        b.iter(|| undamped_modes_of(black_box(&lin.m), black_box(&lin.k)).unwrap())
    });
    g.bench_function("frequencies only (static sizes)", |b| {
        b.iter(|| natural_frequencies_of(black_box(&lin.m), black_box(&lin.k)).unwrap())
    });
    g.bench_function("linearize + eigen, static sizes", |b| {
        b.iter(|| {
            let lin = black_box(&model).linearize(black_box(&s), &SVector::zeros());
            undamped_modes_of(&lin.m, &lin.k).unwrap()
        })
    });
    g.bench_function("linearize + modes_of (dynamic, any model)", |b| {
        b.iter(|| {
            let lin = black_box(&model).linearize(black_box(&s), &SVector::zeros());
            modes_of(&lin.to_dynamic(), Vec::new()).unwrap()
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
