//! How long deriving a model takes (what the macro does at compile time), for the elbow and
//! for pendulum chains of 2 to 32 links (the 8-link test chain with its length changed), and
//! how large the generated tapes are.

use std::hint::black_box;

use biovib_core::codegen::compile;
use biovib_core::symbolic::Tape;
use criterion::{Criterion, criterion_group, criterion_main};

#[path = "../tests/common/model_text.rs"]
mod model_text;
use model_text::{chain, module};

/// Derivation plus lowering of M and f into one tape, as the macro does.
fn derive_and_lower(m: &syn::ItemMod) -> Tape {
    let mut c = compile(m).expect("the model compiles");
    let eq = &c.equations;
    let n = eq.forcing.len();
    let mut outputs: Vec<_> = (0..n)
        .flat_map(|i| (i..n).map(move |j| (i, j)))
        .map(|(i, j)| eq.mass[i][j])
        .collect();
    outputs.extend(&eq.forcing);
    Tape::build(&mut c.system.arena, &outputs)
}

fn bench(c: &mut Criterion) {
    let mut cases = vec![(
        "elbow-2dof".to_string(),
        module(include_str!("../models/src/elbow_2dof.rs")),
    )];
    for links in [2, 4, 8, 16, 32] {
        cases.push((format!("{links}-link chain"), chain(links)));
    }
    for (name, m) in &cases {
        let start = std::time::Instant::now();
        let tape = derive_and_lower(m);
        let k = tape.counts();
        eprintln!(
            "{name}: M+f tape of {} instructions ({} add/sub, {} mul, {} div, {} transcendental), first derivation {:.3} s",
            k.total,
            k.add,
            k.mul,
            k.div,
            k.transcendental,
            start.elapsed().as_secs_f64()
        );
    }
    let mut g = c.benchmark_group("derivation");
    g.sample_size(10);
    for (name, m) in &cases {
        g.bench_function(name.as_str(), |b| b.iter(|| derive_and_lower(black_box(m))));
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
