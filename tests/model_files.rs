//! Model files run without compiling: every seed model's source file, read at run time, gives
//! what the compiled model gives; the command line takes a file for a model id; a malformed
//! file gets the macro's errors with file, line, column and a caret.

use std::path::Path;
use std::process::Command;

use biovib_core::analysis::{DynModel, DynState};
use biovib_core::interpreted::ModelFile;
use biovib_core::{ConstraintForceJacobians, ConstraintValues, OutputValues};
use nalgebra::{DMatrix, DVector};

fn biovib() -> Command {
    Command::new(env!("CARGO_BIN_EXE_biovib"))
}

/// Largest difference relative to the largest magnitude (at least `floor`).
fn relative(a: &[f64], b: &[f64], floor: f64) -> f64 {
    assert_eq!(a.len(), b.len());
    let scale = b.iter().fold(floor, |m, v| m.max(v.abs()));
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs() / scale)
        .fold(0.0, f64::max)
}

/// A state near the rest guess, with velocities and input derivatives.
fn state(model: &dyn DynModel, k: usize) -> DynState {
    let (n, nu) = (model.dof(), model.input_count());
    let x = 0.37 * (k as f64 + 1.0);
    let rest = model.rest_guess();
    DynState {
        t: 0.1 * x,
        q: (0..n)
            .map(|i| rest[i] + 1e-3 * (x + i as f64).sin())
            .collect(),
        qd: (0..n).map(|i| 0.2 * (2.0 * x - i as f64).cos()).collect(),
        u: (0..nu).map(|i| 1e-3 * (x + i as f64).cos()).collect(),
        ud: (0..nu).map(|i| 0.05 * (x * i as f64).sin()).collect(),
        udd: (0..nu).map(|i| 3.0 * (x + 2.0 * i as f64).cos()).collect(),
    }
}

fn compare(what: &str, file: &dyn DynModel, compiled: &dyn DynModel) {
    let (n, nu, k, ny) = (
        compiled.dof(),
        compiled.input_count(),
        compiled.constraint_count(),
        compiled.outputs().len(),
    );
    assert_eq!(file.coordinates(), compiled.coordinates(), "{what}");
    assert_eq!(file.parameters(), compiled.parameters(), "{what}");
    assert_eq!(
        file.parameter_values(),
        compiled.parameter_values(),
        "{what}"
    );
    assert_eq!(
        file.parameter_fields(),
        compiled.parameter_fields(),
        "{what}"
    );
    assert_eq!(file.output_fields(), compiled.output_fields(), "{what}");
    assert_eq!(file.structure(), compiled.structure(), "{what}");
    assert_eq!(file.equations(), compiled.equations(), "{what}");
    let tol = 1e-13;
    let close = |a: &[f64], b: &[f64], part: &str| {
        let e = relative(a, b, 1e-300);
        assert!(e <= tol, "{what} {part}: {e:.1e}\n{a:?}\n{b:?}");
    };
    close(&file.rest_guess(), &compiled.rest_guess(), "rest guess");
    for i in 0..4 {
        let s = state(compiled, i);
        let (mut m1, mut f1) = (DMatrix::zeros(n, n), DVector::zeros(n));
        let (mut m2, mut f2) = (DMatrix::zeros(n, n), DVector::zeros(n));
        file.mass_and_forcing(&s, &mut m1, &mut f1).unwrap();
        compiled.mass_and_forcing(&s, &mut m2, &mut f2).unwrap();
        close(m1.as_slice(), m2.as_slice(), "M");
        close(f1.as_slice(), f2.as_slice(), "f");
        let mut qdd = vec![0.0; n];
        compiled.accelerations(&s, &mut qdd).unwrap();
        let mut qdd1 = vec![0.0; n];
        file.accelerations(&s, &mut qdd1).unwrap();
        close(&qdd1, &qdd, "q̈");
        let (l1, l2) = (
            file.linearize(&s, &qdd).unwrap(),
            compiled.linearize(&s, &qdd).unwrap(),
        );
        for (a, b, part) in [
            (&l1.m, &l2.m, "lin M"),
            (&l1.c, &l2.c, "C"),
            (&l1.k, &l2.k, "K"),
            (&l1.b_u, &l2.b_u, "B_u"),
            (&l1.b_ud, &l2.b_ud, "B_u̇"),
            (&l1.b_udd, &l2.b_udd, "B_ü"),
            (&l1.f_q, &l2.f_q, "F_q"),
            (&l1.f_u, &l2.f_u, "F_u"),
            (&l1.phi_q, &l2.phi_q, "Φ_q"),
        ] {
            if !b.is_empty() {
                close(a.as_slice(), b.as_slice(), part);
            }
        }
        if nu > 0 {
            let (mut a, mut b) = (vec![0.0; nu], vec![0.0; nu]);
            file.input_forces(&s, &qdd, &mut a).unwrap();
            compiled.input_forces(&s, &qdd, &mut b).unwrap();
            close(&a, &b, "input forces");
        }
        if k > 0 {
            let (mut a, mut b) = (
                ConstraintValues::zeros(k, n, nu),
                ConstraintValues::zeros(k, n, nu),
            );
            file.constraints(&s, &mut a).unwrap();
            compiled.constraints(&s, &mut b).unwrap();
            close(a.phi.as_slice(), b.phi.as_slice(), "φ");
            close(a.jac_q.as_slice(), b.jac_q.as_slice(), "Φ_q");
            close(a.gamma.as_slice(), b.gamma.as_slice(), "γ");
            let lambda: Vec<f64> = (0..k).map(|j| 10.0 * (j as f64 + 1.0)).collect();
            let (mut a, mut b) = (
                ConstraintForceJacobians::zeros(n, nu),
                ConstraintForceJacobians::zeros(n, nu),
            );
            file.constraint_force_jacobians(&s, &lambda, &mut a)
                .unwrap();
            compiled
                .constraint_force_jacobians(&s, &lambda, &mut b)
                .unwrap();
            close(a.force_q.as_slice(), b.force_q.as_slice(), "∂(Φ_qᵀλ)/∂q");
        }
        if ny > 0 {
            let (mut a, mut b) = (OutputValues::zeros(ny), OutputValues::zeros(ny));
            file.output_values(&s, &qdd, &mut a).unwrap();
            compiled.output_values(&s, &qdd, &mut b).unwrap();
            close(&a.y, &b.y, "y");
            close(&a.ydd, &b.ydd, "ÿ");
        }
    }
}

/// Every model file of the seed's library, read at run time, against its compiled model, for
/// every preset.
#[test]
fn every_seed_model_file_equals_its_compiled_model() {
    let catalog = models::catalog();
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("models/src");
    let mut checked = 0;
    for info in catalog.iter() {
        let file = dir.join(format!("{}.rs", info.id.replace('-', "_")));
        if !file.exists() {
            // The finger is a preset of the triple pendulum's file.
            continue;
        }
        let read = ModelFile::read(&file).unwrap_or_else(|e| panic!("{}: {e:?}", info.id));
        assert_eq!(read.title(), info.title.clone() + ".", "{}", info.id);
        for preset in &info.presets {
            let interpreted = read.build(preset).unwrap();
            let compiled = info.build(preset).unwrap();
            compare(
                &format!("{} {preset}", info.id),
                &interpreted,
                compiled.as_ref(),
            );
            checked += 1;
        }
    }
    assert!(checked >= 15, "{checked} model presets checked");
}

/// The command line takes a model file wherever it takes an id.
#[test]
fn commands_take_a_model_file() {
    let file = concat!(env!("CARGO_MANIFEST_DIR"), "/models/src/body_4dof_iso.rs");
    let run = |model: &str| {
        let out = biovib()
            .args(["modes", model, "--format", "json"])
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        serde_json::from_slice::<serde_json::Value>(&out.stdout).unwrap()
    };
    let (a, b) = (run(file), run("body-4dof-iso"));
    let fa: Vec<f64> = serde_json::from_value(a["freq_hz"].clone()).unwrap();
    let fb: Vec<f64> = serde_json::from_value(b["freq_hz"].clone()).unwrap();
    assert!(relative(&fa, &fb, 0.0) < 1e-13, "{fa:?} vs {fb:?}");
    assert_eq!(a["id"], file);
    let list = biovib()
        .args(["equations", file, "--format", "json"])
        .output()
        .unwrap();
    assert!(list.status.success());
}

/// A malformed model file: every error, each as FILE:LINE:COL with its line and a caret;
/// exit code 2.
#[test]
fn model_file_errors_point_at_the_tokens() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.rs");
    std::fs::write(
        &path,
        "/// A broken oscillator.\n\
         pub mod osc {\n\
         \x20   pub struct Params {\n\
         \x20       /// Mass, kg.\n\
         \x20       pub m: f64,\n\
         \x20   }\n\
         \x20   pub struct Coords {\n\
         \x20       /// Position, m.\n\
         \x20       pub x: f64,\n\
         \x20   }\n\
         \x20   pub fn kinetic(p: &Params, v: &Coords) -> f64 {\n\
         \x20       0.5 * p.m * v.x.cosh()\n\
         \x20   }\n\
         \x20   pub fn potential(p: &Params, q: &Coords) -> f64 {\n\
         \x20       q.y * p.m\n\
         \x20   }\n\
         }\n",
    )
    .unwrap();
    let out = biovib()
        .args(["modes", path.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    let shown = path.display().to_string();
    assert!(
        err.contains(&format!("{shown}:12:25: unsupported method `cosh`")),
        "{err}"
    );
    assert!(
        err.contains(&format!("{shown}:15:11: no field `y` in `q`")),
        "{err}"
    );
    assert!(
        err.contains("        0.5 * p.m * v.x.cosh()\n                        ^"),
        "{err}"
    );
    let missing = biovib().args(["modes", "nowhere.rs"]).output().unwrap();
    assert_eq!(missing.status.code(), Some(2));
    let err = String::from_utf8_lossy(&missing.stderr);
    assert!(
        err.contains("nowhere.rs: cannot read the model file"),
        "{err}"
    );
}
