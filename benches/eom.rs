//! M and f of N-link pendulum chains (N = 2, 4, 8, 16), the generated `mass_and_forcing` at 16
//! states: the figures the peer comparison (`benches/peers/peers.py`) sets beside SymPy → CSE →
//! C of the same chains at the same parameters and states. Beside each, the same 16 states
//! through `mass_and_forcing_batch` (SIMD lanes), and the ratio of the two timed interleaved.
//!
//! With `BIOVIB_PEER_EOM` naming a directory that holds the peer script's compiled C
//! (`libeomN.so`, each exporting `eom(p, q, qd, m, f)`), the C of each chain is loaded and timed
//! interleaved with the scalar call on the same states: the comparison the machine's drift
//! cannot tilt, since both sides run in turn in one process (the script sets it).
//!
//! Last, `linearize` of the 16-link chain both ways: differentiated from the tape at run time
//! (its default, being beyond `SYMBOLIC_LINEARIZATION_LIMIT`) and from the symbolic Jacobians.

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
// The same chain with its linearisation compiled from the symbolic Jacobians: the baseline of
// the run-time (forward-mode) linearisation it gets by default.
pendulum_chain!(chain16_symbolic, 16, linearize = symbolic);

/// SymPy → CSE → C of the chains, loaded from the peer script's shared libraries.
#[cfg(target_os = "linux")]
mod peer {
    use std::ffi::{CString, c_char, c_int, c_void};

    unsafe extern "C" {
        fn dlopen(filename: *const c_char, flag: c_int) -> *mut c_void;
        fn dlsym(handle: *mut c_void, symbol: *const c_char) -> *mut c_void;
    }

    /// `eom(p, q, qd, m, f)`: M's upper triangle row by row into `m`, f into `f`.
    pub type Eom = unsafe extern "C" fn(*const f64, *const f64, *const f64, *mut f64, *mut f64);

    /// The chain of `links` links from `$BIOVIB_PEER_EOM/libeom{links}.so`, if there is one.
    pub fn load(links: usize) -> Option<Eom> {
        let dir = std::env::var_os("BIOVIB_PEER_EOM")?;
        let path = std::path::Path::new(&dir).join(format!("libeom{links}.so"));
        let path = CString::new(path.to_str()?).ok()?;
        const RTLD_NOW: c_int = 2;
        // SAFETY: a path and a symbol name as C strings; the library is the script's own build
        // of the function whose signature `Eom` declares, and it stays loaded.
        unsafe {
            let handle = dlopen(path.as_ptr(), RTLD_NOW);
            if handle.is_null() {
                return None;
            }
            let symbol = dlsym(handle, c"eom".as_ptr());
            (!symbol.is_null()).then(|| std::mem::transmute::<*mut c_void, Eom>(symbol))
        }
    }
}

/// The chains' parameters in the C code's order: `[m…, l…, k…, c…, g]`.
#[cfg(target_os = "linux")]
fn peer_parameters(n: usize) -> Vec<f64> {
    [1.0, 0.3, 10.0, 0.5]
        .iter()
        .flat_map(|&v| std::iter::repeat_n(v, n))
        .chain([9.81])
        .collect()
}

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
        #[cfg(target_os = "linux")]
        if let Some(eom) = peer::load($n) {
            let p = peer_parameters($n);
            let m = std::cell::RefCell::new(vec![0.0; $n * ($n + 1) / 2]);
            let f = std::cell::RefCell::new(vec![0.0; $n]);
            let call = |s: &State<$n, 0>, m: &mut [f64], f: &mut [f64]| {
                // SAFETY: `eom` reads 4N + 1 parameters, N angles and N rates, and writes
                // N(N + 1)/2 and N values: the lengths given.
                unsafe {
                    eom(
                        p.as_ptr(),
                        s.q.as_ptr(),
                        s.qd.as_ptr(),
                        m.as_mut_ptr(),
                        f.as_mut_ptr(),
                    )
                }
            };
            let c = || {
                let (mut m, mut f) = (m.borrow_mut(), f.borrow_mut());
                let mut sum = 0.0;
                for s in &states {
                    call(s, &mut m, &mut f);
                    black_box((&mut *m, &mut *f));
                    sum += m[0] + f[0];
                }
                sum
            };
            // The same state gives the same M and f (the C's CSE rounds differently).
            let (mb, fb) = model.mass_and_forcing(&states[3]);
            call(&states[3], &mut m.borrow_mut(), &mut f.borrow_mut());
            let worst = (0..$n)
                .flat_map(|i| (i..$n).map(move |j| (i, j)))
                .zip(m.borrow().iter())
                .map(|((i, j), v)| (v - mb[(i, j)]).abs())
                .chain(f.borrow().iter().zip(fb.iter()).map(|(a, b)| (a - b).abs()))
                .fold(0.0f64, f64::max);
            eprintln!(
                "{}-link chain, C against biovib: largest difference {worst:.1e}",
                $n
            );
            interleaved(
                concat!(stringify!($n), "-link chain, scalar / SymPy-C"),
                2000,
                101,
                &|| {
                    black_box(c());
                },
                &|| {
                    black_box(scalar());
                },
            );
        }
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
    bench_linearization(c);
}

/// `linearize` of the 16-link chain at a state away from equilibrium: differentiated from the
/// tape at run time (the default beyond `SYMBOLIC_LINEARIZATION_LIMIT`) against the symbolic
/// Jacobians compiled with the model.
fn bench_linearization(c: &mut Criterion) {
    let params = || chain16::Params {
        m: [1.0; 16],
        l: [0.3; 16],
        k: [10.0; 16],
        c: [0.5; 16],
        g: 9.81,
    };
    let forward = chain16::Model::new(params());
    let p = params();
    let symbolic = chain16_symbolic::Model::new(chain16_symbolic::Params {
        m: p.m,
        l: p.l,
        k: p.k,
        c: p.c,
        g: p.g,
    });
    let s = &states::<16>()[3];
    let qdd = forward.accelerations(s).expect("M is positive definite");
    let (a, b) = (forward.linearize(s, &qdd), symbolic.linearize(s, &qdd));
    let worst = (a.k - b.k).amax().max((a.c - b.c).amax()) / b.k.amax();
    eprintln!(
        "16-link chain, forward against symbolic linearisation: largest difference {worst:.1e} of K's largest entry"
    );
    interleaved(
        "16-link chain, linearize forward / symbolic",
        20,
        101,
        &|| {
            black_box(black_box(&symbolic).linearize(black_box(s), &qdd));
        },
        &|| {
            black_box(black_box(&forward).linearize(black_box(s), &qdd));
        },
    );
    let mut g = c.benchmark_group("linearisation");
    g.bench_function("16-link chain, forward mode at run time", |b| {
        b.iter(|| black_box(&forward).linearize(black_box(s), &qdd))
    });
    g.bench_function("16-link chain, symbolic", |b| {
        b.iter(|| black_box(&symbolic).linearize(black_box(s), &qdd))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
