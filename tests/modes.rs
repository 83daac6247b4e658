//! Modal analysis of every catalog model: mass-orthonormal shapes, ascending frequencies,
//! damped modes that tend to the undamped ones, and typed errors for unstable equilibria.

use biovib_core::analysis::{
    AnalysisError, ModalError, damped_modes, modal_analysis, modal_analysis_from,
};
use biovib_core::{DynModel, DynState};
use nalgebra::DMatrix;

fn rest(model: &dyn DynModel, q: &[f64]) -> DynState {
    let m = model.inputs().len();
    DynState {
        t: 0.0,
        q: q.to_vec(),
        qd: vec![0.0; q.len()],
        u: vec![0.0; m],
        ud: vec![0.0; m],
        udd: vec![0.0; m],
    }
}

#[test]
fn every_model_has_mass_orthonormal_modes() {
    for info in models::catalog().iter() {
        for preset in &info.presets {
            let model = info.build(preset).unwrap();
            let a = modal_analysis(model.as_ref())
                .unwrap_or_else(|e| panic!("{} {preset}: {e}", info.id));
            let n = model.dof();
            let lin = model
                .linearize(&rest(model.as_ref(), &a.equilibrium), &vec![0.0; n])
                .unwrap();
            // One mode per degree of freedom (coordinates less constraints) less the massless
            // coordinates condensed; the shapes live in all N coordinates (on the constraints'
            // tangent space, massless components following the others).
            let modes = a.undamped.omega.len();
            assert_eq!(modes, n - model.constraint_count() - a.condensed.len());
            let phi = &a.undamped.shapes;
            assert_eq!(phi.shape(), (n, modes));
            let w2 = DMatrix::from_diagonal(&nalgebra::DVector::from_iterator(
                modes,
                a.undamped.omega.iter().map(|w| w * w),
            ));
            let mm = phi.transpose() * &lin.m * phi;
            let kk = phi.transpose() * &lin.k * phi;
            let what = format!("{} {preset}", info.id);
            assert!(
                (mm - DMatrix::identity(modes, modes)).amax() < 1e-10,
                "{what}: ΦᵀMΦ ≠ I"
            );
            assert!(
                (&kk - &w2).amax() <= 1e-10 * w2.amax(),
                "{what}: ΦᵀKΦ ≠ diag ω²"
            );
            if lin.constraint_count() > 0 {
                assert!((&lin.phi_q * phi).amax() < 1e-12, "{what}: Φ_q Φ ≠ 0");
            }
            assert!(
                a.undamped.omega.windows(2).all(|p| p[0] <= p[1]),
                "{what}: not ascending"
            );
            for (w, f) in a.undamped.omega.iter().zip(&a.undamped.freq_hz) {
                assert!((w / std::f64::consts::TAU - f).abs() <= 1e-12 * w);
            }
            // The equilibrium is one: no force left (with constraints, none but theirs).
            let e = model
                .evaluate(&rest(model.as_ref(), &a.equilibrium))
                .unwrap();
            let scale =
                lin.k.amax() * (1.0 + a.equilibrium.iter().fold(0.0f64, |s, q| s.max(q.abs())));
            let unbalanced = if model.constraint_count() > 0 {
                assert!(e.constraint_residual.amax() < 1e-14, "{what}");
                (&e.mass_matrix * &e.accelerations).amax()
            } else {
                e.forcing.amax()
            };
            assert!(unbalanced <= 1e-10 * scale, "{what}: residual {unbalanced}");
            // As damping goes to zero, damped modes tend to the undamped ones (the constrained
            // and massless models' damped modes are checked in tests/constraints.rs).
            if lin.c.amax() > 0.0 && model.constraint_count() == 0 && a.condensed.is_empty() {
                let d = damped_modes(&lin.m, &(&lin.c * 1e-9), &lin.k).unwrap();
                assert_eq!(d.modes.len(), n, "{what}");
                for (dm, w) in d.modes.iter().zip(&a.undamped.omega) {
                    assert!(
                        (dm.omega_n - w).abs() < 1e-8 * w,
                        "{what}: {} vs {w}",
                        dm.omega_n
                    );
                    assert!(dm.zeta.abs() < 1e-4, "{what}: ζ = {}", dm.zeta);
                }
            }
        }
    }
}

#[test]
fn an_inverted_pendulum_is_reported_unstable() {
    let catalog = models::catalog();
    let info = catalog.find("elbow-2dof").unwrap();
    let mut model = info.build("reference").unwrap();
    // No springs, no grip: gravity alone; start near the arm pointing straight up.
    let mut p = model.parameter_values();
    for name in ["k1", "k2", "kg"] {
        let i = model.parameters().iter().position(|n| *n == name).unwrap();
        p[i] = 0.0;
    }
    model.set_parameter_values(&p).unwrap();
    let e = modal_analysis_from(model.as_ref(), &[3.1, 3.1]).unwrap_err();
    assert!(
        matches!(e, AnalysisError::Modal(ModalError::Unstable { .. })),
        "{e}"
    );
    assert!(e.to_string().contains("unstable"));
    // Hanging down it is stable.
    assert!(modal_analysis_from(model.as_ref(), &[0.1, 0.1]).is_ok());
}

/// Lightly damped, every model's transmissibility peaks at its natural frequencies, and the
/// apparent mass of the base-excited lumped chains tends to their total mass at low frequency.
#[test]
fn frequency_responses_peak_at_the_modes() {
    use biovib_core::analysis::{Response, frequency_response};
    for info in models::catalog().iter() {
        let model = info.build(info.default_preset().unwrap()).unwrap();
        let a = modal_analysis(model.as_ref()).unwrap();
        let n = model.dof();
        let Some((&first, &last)) = a.undamped.omega.first().zip(a.undamped.omega.last()) else {
            // No freedom, no modes.
            continue;
        };
        let mut lin = model
            .linearize(&rest(model.as_ref(), &a.equilibrium), &vec![0.0; n])
            .unwrap();
        // Light proportional damping (ζ ≈ 1e-4 on every mode), replacing the model's own.
        lin.c = &lin.k * (2.0 * 1e-4 / last.max(1.0)) + &lin.m * (2.0 * 1e-4 * first);
        lin.b_ud = lin.b_ud.map(|_| 0.0);
        for (mode, w) in a.undamped.omega.iter().enumerate() {
            let f = w / std::f64::consts::TAU;
            // The coordinate that moves most in this mode.
            let shape = a.undamped.shapes.column(mode);
            let j = (0..n)
                .max_by(|&x, &y| shape[x].abs().total_cmp(&shape[y].abs()))
                .unwrap();
            let grid: Vec<f64> = (0..201).map(|i| f * (0.99 + 0.0001 * i as f64)).collect();
            let h = frequency_response(&lin, 0, &Response::Transmissibility(j), &grid).unwrap();
            let peak = h
                .magnitude()
                .iter()
                .enumerate()
                .max_by(|x, y| x.1.total_cmp(y.1))
                .unwrap()
                .0;
            // Some modes are not excited by the input (zero participation): skip those.
            let excited = h.magnitude()[peak] > 1e3 * h.magnitude()[0].min(h.magnitude()[200]);
            if excited {
                assert!(
                    (grid[peak] - f).abs() <= 2e-4 * f,
                    "{} mode {}: peak at {} Hz, mode at {f} Hz",
                    info.id,
                    mode + 1,
                    grid[peak]
                );
            }
        }
    }
    for id in [
        "hand-arm-8dof",
        "hand-arm-3dof-suggs-mishoe",
        "body-7dof-patil",
        "body-4dof-iso",
        "body-7dof-goel",
    ] {
        let catalog = models::catalog();
        let info = catalog.find(id).unwrap();
        let model = info.build(info.default_preset().unwrap()).unwrap();
        let n = model.dof();
        let lin = model
            .linearize(&rest(model.as_ref(), &vec![0.0; n]), &vec![0.0; n])
            .unwrap();
        // The static influence vector r = K⁻¹ B_u: all ones for a plain chain, so that the
        // apparent mass is the total mass; the 8-DOF model's levers make it rᵀ M r.
        let r = lin
            .k
            .clone()
            .lu()
            .solve(&lin.b_u.column(0).into_owned())
            .unwrap();
        let total = (r.transpose() * &lin.m * &r)[(0, 0)];
        if id != "hand-arm-8dof" {
            let plain: f64 = (0..n).map(|i| lin.m[(i, i)]).sum();
            assert!(
                (total - plain).abs() < 1e-9 * plain,
                "{id}: a chain moves as one at 0 Hz"
            );
        }
        // At a thousandth of the first natural frequency: low enough for the limit (the
        // deviation goes as (f/f₁)²), high enough that the force k1·(u − x1) of the ISO model's
        // 2.2e9 N/m spring keeps its digits (it is the difference of two nearly equal terms).
        let f1 = modal_analysis_from(model.as_ref(), &vec![0.0; n])
            .unwrap()
            .undamped
            .freq_hz[0];
        let am = frequency_response(&lin, 0, &Response::ApparentMass, &[1e-3 * f1])
            .unwrap()
            .values[0];
        assert!(
            (am.re - total).abs() < 1e-5 * total && am.im.abs() < 1e-2 * total,
            "{id}: {am} vs {total}"
        );
    }
}

/// The modal superposition (real modes for C zero or proportional, complex modes of the
/// first-order system for the other damped models) against the direct solve of the dynamic
/// stiffness, for every response of every unconstrained seed model, over a wide sweep and at
/// 0.01 % on either side of each resonance: ≤ 1e-10 relative at every frequency. (Closer to an
/// undamped resonance neither method is that accurate: the response's condition grows as
/// 1 / distance, and with the 8-DOF model's stiffness spread, 10⁹ N/m beside 10⁵ N/m, the two
/// differ by 6e-10 at 1e-5 from its first resonance.) A proportionally damped variant of the
/// 8-DOF model takes the modal path too.
#[test]
fn modal_superposition_equals_the_direct_solve() {
    use biovib_core::analysis::{
        Response, frequency_response, frequency_response_direct, linearize_at_equilibrium,
    };
    let mut compared = 0;
    let mut check = |what: &str, lin: &biovib_core::LinearSystem, freqs: &[f64]| {
        let n = lin.m.nrows();
        let mut responses: Vec<Response> = (0..n).map(Response::Transmissibility).collect();
        responses.push(Response::ApparentMass);
        responses.push(Response::Impedance);
        responses.push(Response::Combination {
            coefficients: (0..n).map(|j| 1.0 + j as f64).collect(),
            direct: 0.5,
        });
        for input in 0..lin.b_u.ncols() {
            for r in &responses {
                let fast = frequency_response(lin, input, r, freqs).unwrap();
                let slow = frequency_response_direct(lin, input, r, freqs).unwrap();
                for ((a, b), f) in fast.values.iter().zip(&slow.values).zip(freqs) {
                    let rel = (a - b).norm() / b.norm().max(1e-300);
                    assert!(
                        rel <= 1e-10,
                        "{what} {r:?} at {f} Hz: {a} vs {b} ({rel:.1e})"
                    );
                }
                compared += 1;
            }
        }
    };
    let catalog = models::catalog();
    for info in catalog.iter() {
        for preset in &info.presets {
            let model = info.build(preset).unwrap();
            if model.constraint_count() > 0 || !model.massless().is_empty() {
                continue;
            }
            let (_, lin) = linearize_at_equilibrium(model.as_ref()).unwrap();
            let modes = biovib_core::analysis::modal_analysis(model.as_ref()).unwrap();
            let mut freqs = biovib_core::analysis::sweep(0.1, 2000.0, 400, true).unwrap();
            for f in &modes.undamped.freq_hz {
                freqs.extend([f * (1.0 - 1e-4), f * (1.0 + 1e-4)]);
            }
            check(&format!("{} {preset}", info.id), &lin, &freqs);
        }
    }
    // Rayleigh damping C = αM + βK on the undamped 8-DOF model.
    let model = catalog
        .find("hand-arm-8dof")
        .unwrap()
        .build("published")
        .unwrap();
    let (_, mut lin) = linearize_at_equilibrium(model.as_ref()).unwrap();
    assert_eq!(lin.c.amax(), 0.0, "the 8-DOF model is undamped");
    lin.c = &lin.m * 2.0 + &lin.k * 1e-4;
    let freqs = biovib_core::analysis::sweep(0.5, 1000.0, 300, true).unwrap();
    check("hand-arm-8dof, Rayleigh damping", &lin, &freqs);
    assert!(compared >= 90, "{compared}");
}

/// A model stamped out by a declarative macro: the array length arrives as a `macro_rules!`
/// fragment (an invisible group around the literal), which the front end reads like the
/// literal itself.
macro_rules! independent_springs {
    ($name:ident, $n:literal) => {
        #[biovib_macros::lagrangian]
        #[allow(dead_code)]
        mod $name {
            pub const COUNT: usize = $n;
            pub struct Params {
                /// Masses, kg.
                pub m: [f64; COUNT],
                /// Stiffnesses, N/m.
                pub k: [f64; COUNT],
            }
            pub struct Coords {
                /// Displacements, m.
                pub x: [f64; COUNT],
            }
            pub fn kinetic(p: &Params, _q: &Coords, v: &Coords) -> f64 {
                let mut t = 0.0;
                for i in 0..COUNT {
                    t += 0.5 * p.m[i] * v.x[i] * v.x[i];
                }
                t
            }
            pub fn potential(p: &Params, q: &Coords) -> f64 {
                let mut e = 0.0;
                for i in 0..COUNT {
                    e += 0.5 * p.k[i] * q.x[i] * q.x[i];
                }
                e
            }
        }
    };
}

independent_springs!(three_springs, 3);

#[test]
fn a_model_stamped_by_a_declarative_macro() {
    use biovib_core::Lagrangian;
    use biovib_core::analysis::undamped_modes_of;
    let model = three_springs::Model::new(three_springs::Params {
        m: [1.0, 2.0, 4.0],
        k: [100.0, 800.0, 6400.0],
    });
    let lin = model.linearize(&biovib_core::State::default(), &nalgebra::SVector::zeros());
    let modes = undamped_modes_of(&lin.m, &lin.k).unwrap();
    for (w, expect) in modes.omega.iter().zip([10.0, 20.0, 40.0]) {
        assert!((w - expect).abs() < 1e-12 * expect, "{w}");
    }
}
