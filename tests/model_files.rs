//! Model files run without compiling: every seed model's source file, read at run time, gives
//! what the compiled model gives; the command line takes a file for a model id; a malformed
//! file gets the macro's errors with file, line, column and a caret.

use std::path::Path;

use biovib_core::analysis::{DynModel, DynState};
use biovib_core::interpreted::ModelFile;
use biovib_core::{ConstraintForceJacobians, ConstraintValues, OutputValues};
use nalgebra::{DMatrix, DVector};

#[path = "common/cli.rs"]
mod cli;
use cli::{biovib, biovib_ok};

/// Largest difference relative to the largest magnitude (at least `floor`); NaN when any pair
/// differs by NaN, so that no tolerance accepts it (`f64::max` would drop it).
fn relative(a: &[f64], b: &[f64], floor: f64) -> f64 {
    assert_eq!(a.len(), b.len());
    let scale = b.iter().fold(floor, |m, v| m.max(v.abs()));
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs() / scale)
        .fold(0.0, |e, d| if d > e || d.is_nan() { d } else { e })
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
        // The same tape, the parameters folded in by the same operations, the same sines:
        // M and f to the bit.
        assert_eq!(m1, m2, "{what} M");
        assert_eq!(f1, f2, "{what} f");
        let mut qdd = vec![0.0; n];
        compiled.accelerations(&s, &mut qdd).unwrap();
        let mut qdd1 = vec![0.0; n];
        file.accelerations(&s, &mut qdd1).unwrap();
        // The same solve of the same M and f (the diagonal's, LDLᵀ, or the constrained
        // system's): q̈ to the bit too.
        assert_eq!(qdd1, qdd, "{what} q̈");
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
        let out = biovib_ok(&["modes", model, "--format", "json"]);
        serde_json::from_slice::<serde_json::Value>(&out.stdout).unwrap()
    };
    let (a, b) = (run(file), run("body-4dof-iso"));
    let fa: Vec<f64> = serde_json::from_value(a["freq_hz"].clone()).unwrap();
    let fb: Vec<f64> = serde_json::from_value(b["freq_hz"].clone()).unwrap();
    assert!(relative(&fa, &fb, 0.0) < 1e-13, "{fa:?} vs {fb:?}");
    assert_eq!(a["id"], file);
    biovib_ok(&["equations", file, "--format", "json"]);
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

/// `biovib linearize`: the matrices of the model (also from a model file), and A, B of the
/// first-order form recomputed here from M, C, K, B; CSV and MATLAB carry the same numbers.
#[test]
fn linearize_writes_the_matrices_and_the_state_space() {
    let json = |args: &[&str]| {
        let out = biovib_ok(args);
        serde_json::from_slice::<serde_json::Value>(&out.stdout).unwrap()
    };
    let matrix = |v: &serde_json::Value| -> DMatrix<f64> {
        let rows: Vec<Vec<f64>> = serde_json::from_value(v.clone()).unwrap();
        let (r, c) = (rows.len(), rows.first().map_or(0, Vec::len));
        DMatrix::from_fn(r, c, |i, j| rows[i][j])
    };
    let file = concat!(env!("CARGO_MANIFEST_DIR"), "/models/src/body_4dof_iso.rs");
    for model in ["body-4dof-iso", file] {
        let v = json(&["linearize", model]);
        let m = &v["matrices"];
        let (mm, c, k, bu, bud) = (
            matrix(&m["M"]),
            matrix(&m["C"]),
            matrix(&m["K"]),
            matrix(&m["B_u"]),
            matrix(&m["B_ud"]),
        );
        let (a, b) = (matrix(&m["A"]), matrix(&m["B"]));
        let n = mm.nrows();
        let minv = mm.clone().try_inverse().unwrap();
        let mut want = DMatrix::zeros(2 * n, 2 * n);
        want.view_mut((0, n), (n, n)).fill_with_identity();
        want.view_mut((n, 0), (n, n)).copy_from(&(-&minv * &k));
        want.view_mut((n, n), (n, n)).copy_from(&(-&minv * &c));
        assert!((&a - &want).amax() <= 1e-12 * want.amax(), "{model}: A");
        let bu_state = &minv * &bu;
        let bud_state = &minv * &bud;
        for i in 0..n {
            assert!((b[(n + i, 0)] - bu_state[(i, 0)]).abs() <= 1e-12 * bu_state.amax());
            assert!((b[(n + i, 1)] - bud_state[(i, 0)]).abs() <= 1e-12 * bud_state.amax());
        }
        assert_eq!(
            v["state_space"]["inputs"],
            serde_json::json!(["u", "u_dot", "u_ddot"])
        );
    }
    let csv = biovib()
        .args(["linearize", "body-4dof-iso", "--format", "csv"])
        .output()
        .unwrap();
    let text = String::from_utf8(csv.stdout).unwrap();
    // M, C, K 16 each, three B's 4 each, A 64, B 24, the header.
    assert_eq!(text.lines().count(), 3 * 16 + 3 * 4 + 64 + 24 + 1);
    assert!(text.contains("K,0,0,2200201300.0"), "{text}");
    let script = biovib()
        .args(["linearize", "body-4dof-iso", "--format", "matlab"])
        .output()
        .unwrap();
    let script = String::from_utf8(script.stdout).unwrap();
    assert!(
        script.contains("\nM = [8.24, 0.0, 0.0, 0.0; 0.0, 8.05,"),
        "{script}"
    );
    assert!(script.contains("sqrt(eig(K, M))"));
    // A constrained model: Φ_q and Φ_u, and why there is no A, B.
    let v = json(&["linearize", "knee-sagittal"]);
    assert_eq!(matrix(&v["matrices"]["Phi_q"]).shape(), (2, 3));
    assert!(
        v["state_space"]["missing"]
            .as_str()
            .unwrap()
            .contains("constraints")
    );
}

/// A model file in the report: its images inside the report's directory under a plain name
/// made from its path, nothing written beside the file.
#[test]
fn report_takes_a_model_file_and_writes_only_inside_its_directory() {
    let dir = tempfile::tempdir().unwrap();
    let models = dir.path().join("models");
    std::fs::create_dir(&models).unwrap();
    let file = models.join("iso.rs");
    std::fs::copy(
        concat!(env!("CARGO_MANIFEST_DIR"), "/models/src/body_4dof_iso.rs"),
        &file,
    )
    .unwrap();
    let out = dir.path().join("report");
    biovib_ok(&[
        "report",
        "--models",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let beside: Vec<_> = std::fs::read_dir(&models).unwrap().collect();
    assert_eq!(beside.len(), 1, "only the model file beside it");
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    let images: Vec<&str> = html
        .split("<img src=\"")
        .skip(1)
        .map(|s| s.split('"').next().unwrap())
        .collect();
    assert!(images.len() >= 4);
    for img in images {
        assert!(!img.contains('/'), "{img}");
        assert!(out.join(img).is_file(), "{img}");
    }
}

/// A model file's `#[lagrangian(linearize = …)]` is honoured: the elbow's file read with
/// `linearize = forward` linearises by forward mode, every block within rounding of the
/// symbolic form's; a bad value is an error at its token.
#[test]
fn a_model_files_attribute_chooses_the_linearisation() {
    let text = include_str!("../models/src/elbow_2dof.rs");
    assert!(text.contains("#[lagrangian]\n"));
    let forward_text = text.replacen("#[lagrangian]\n", "#[lagrangian(linearize = forward)]\n", 1);
    let (symbolic, forward) = (
        ModelFile::parse("elbow.rs", text).unwrap(),
        ModelFile::parse("elbow.rs", &forward_text).unwrap(),
    );
    assert!(symbolic.symbolic_linearization());
    assert!(!forward.symbolic_linearization());
    let (symbolic, forward) = (
        symbolic.build("reference").unwrap(),
        forward.build("reference").unwrap(),
    );
    for k in 0..3 {
        let s = state(&symbolic, k);
        let qdd = vec![0.7, -1.3];
        let (a, b) = (
            symbolic.linearize(&s, &qdd).unwrap(),
            forward.linearize(&s, &qdd).unwrap(),
        );
        for (what, x, y) in [
            ("M", &a.m, &b.m),
            ("C", &a.c, &b.c),
            ("K", &a.k, &b.k),
            ("B_u", &a.b_u, &b.b_u),
            ("B_u̇", &a.b_ud, &b.b_ud),
            ("B_ü", &a.b_udd, &b.b_udd),
            ("F_q", &a.f_q, &b.f_q),
            ("F_q̇", &a.f_qd, &b.f_qd),
            ("F_q̈", &a.f_qdd, &b.f_qdd),
            ("F_u", &a.f_u, &b.f_u),
            ("F_u̇", &a.f_ud, &b.f_ud),
            ("F_ü", &a.f_udd, &b.f_udd),
        ] {
            assert!(
                relative(x.as_slice(), y.as_slice(), 1e-9) < 1e-12,
                "{what}: {x} against {y}"
            );
        }
    }
    let bad = text.replacen("#[lagrangian]\n", "#[lagrangian(linearize = fast)]\n", 1);
    let Err(errors) = ModelFile::parse("elbow.rs", &bad) else {
        panic!("a bad option is refused")
    };
    assert_eq!((errors[0].line, errors[0].column), (49, 26), "{errors:?}");
    assert!(errors[0].message.contains("`symbolic`"), "{errors:?}");
}
