//! A model file evaluated through its tapes against the same model compiled: M and f of the
//! elbow (trigonometric, nonlinear) and of the 8-DOF hand-arm model, at 64 states, through the
//! same `DynModel` interface (and the compiled model's static call as the floor).

use std::hint::black_box;
use std::path::Path;

use biovib_core::analysis::{DynModel, DynState, Erased};
use biovib_core::interpreted::ModelFile;
use biovib_core::{Lagrangian, State};
use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{DMatrix, DVector};

fn states(n: usize, nu: usize) -> Vec<DynState> {
    (0..64)
        .map(|k| {
            let x = 0.1 * k as f64;
            DynState {
                t: x,
                q: (0..n).map(|i| 0.3 * (x + i as f64).sin()).collect(),
                qd: (0..n).map(|i| (2.0 * x - i as f64).cos()).collect(),
                u: vec![1e-3 * x.cos(); nu],
                ud: vec![0.1 * x.sin(); nu],
                udd: vec![2.0 * x; nu],
            }
        })
        .collect()
}

fn dynamic(c: &mut Criterion, name: &str, file: &str, compiled: &dyn DynModel) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("models/src")
        .join(file);
    let read = ModelFile::read(&path).expect("the model file reads");
    let preset = &read.presets[0].0;
    let interpreted = read.build(preset).expect("its first preset");
    let (n, nu) = (compiled.dof(), compiled.input_count());
    let states = states(n, nu);
    let (mut m, mut f) = (DMatrix::zeros(n, n), DVector::zeros(n));
    for (label, model) in [
        ("compiled", compiled),
        ("interpreted", &interpreted as &dyn DynModel),
    ] {
        c.bench_function(&format!("{name} M+f 64 states, {label} (DynModel)"), |b| {
            b.iter(|| {
                for s in &states {
                    model
                        .mass_and_forcing(black_box(s), &mut m, &mut f)
                        .unwrap();
                    black_box((&m, &f));
                }
            })
        });
    }
}

fn bench(c: &mut Criterion) {
    let elbow = models::elbow_2dof::Model::new(models::elbow_2dof::reference());
    let static_states: Vec<State<2, 1>> = states(2, 1)
        .iter()
        .map(|s| State {
            t: s.t,
            q: nalgebra::SVector::from_column_slice(&s.q),
            qd: nalgebra::SVector::from_column_slice(&s.qd),
            u: nalgebra::SVector::from_column_slice(&s.u),
            ud: nalgebra::SVector::from_column_slice(&s.ud),
            udd: nalgebra::SVector::from_column_slice(&s.udd),
        })
        .collect();
    c.bench_function("elbow M+f 64 states, compiled (static call)", |b| {
        b.iter(|| {
            for s in &static_states {
                black_box(elbow.mass_and_forcing(black_box(s)));
            }
        })
    });
    dynamic(c, "elbow", "elbow_2dof.rs", &Erased::new(elbow));
    let arm = models::hand_arm_8dof::Model::with_preset("published").unwrap();
    dynamic(c, "hand-arm-8dof", "hand_arm_8dof.rs", &Erased::new(arm));
}

criterion_group!(benches, bench);
criterion_main!(benches);
