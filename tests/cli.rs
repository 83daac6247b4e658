//! The `biovib` command: JSON shapes of the contract and clear usage errors.

use std::process::{Command, Output};

use serde_json::Value;

fn biovib(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_biovib"))
        .args(args)
        .output()
        .expect("the binary runs")
}

fn json(args: &[&str]) -> Value {
    let out = biovib(args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("valid JSON")
}

/// A usage error: exit code 2, one line on stderr, nothing on stdout, no panic.
fn usage_error(args: &[&str]) -> String {
    let out = biovib(args);
    assert_eq!(out.status.code(), Some(2), "{args:?}");
    assert!(out.stdout.is_empty());
    let err = String::from_utf8(out.stderr).unwrap();
    assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
    assert!(!err.contains("panicked") && !err.contains("RUST_BACKTRACE"));
    err
}

/// A usage error whose line mentions `needle`.
fn expect_usage(args: &[&str], needle: &str) {
    let err = usage_error(args);
    assert!(
        err.contains(needle),
        "{args:?}: expected '{needle}' in: {err}"
    );
}

#[test]
fn list_json() {
    let v = json(&["list", "--format", "json"]);
    let models = v.as_array().unwrap();
    let elbow = models.iter().find(|m| m["id"] == "elbow-2dof").unwrap();
    assert_eq!(elbow["dof"], 2);
    assert_eq!(elbow["default_preset"], "reference");
    assert_eq!(
        elbow["coordinates"],
        serde_json::json!(["theta1", "theta2"])
    );
    assert!(elbow["title"].is_string() && elbow["source"].is_string());
}

#[test]
fn equations_json() {
    let v = json(&["equations", "elbow-2dof", "--format", "json"]);
    assert_eq!(v["id"], "elbow-2dof");
    assert_eq!(v["preset"], "reference");
    assert_eq!(v["coordinates"], serde_json::json!(["theta1", "theta2"]));
    assert_eq!(v["inputs"], serde_json::json!(["u"]));
    assert!((v["params"]["g"].as_f64().unwrap() - 9.81).abs() < 1e-15);
    for key in ["kinetic", "potential", "dissipation"] {
        assert!(v[key].as_str().unwrap().contains("theta1"), "{key}");
    }
    let m = v["mass_matrix"].as_array().unwrap();
    assert_eq!(m.len(), 2);
    assert_eq!(m[0].as_array().unwrap().len(), 2);
    assert_eq!(m[0][0], "j1 + m2*l1^2");
    assert_eq!(v["forcing"].as_array().unwrap().len(), 2);
    assert!(v["kinetic"].as_str().unwrap().contains("theta1_dot"));
    assert!(v["dissipation"].as_str().unwrap().contains("u_dot"));
}

#[test]
fn equations_text_and_latex() {
    let out = biovib(&["equations", "elbow-2dof"]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("M[theta1,theta1] = j1 + m2*l1^2"));
    let out = biovib(&["equations", "elbow-2dof", "--format", "latex"]);
    assert!(out.status.success());
    let tex = String::from_utf8(out.stdout).unwrap();
    assert!(tex.contains("\\begin{align}") && tex.contains("\\end{align}"));
    assert!(tex.contains("\\dot{\\theta}_{1}"));
}

#[test]
fn eval_json() {
    let v = json(&[
        "eval",
        "elbow-2dof",
        "--q",
        "-0.1,1.5",
        "--qd",
        "0.5,-2",
        "--t",
        "0.25",
        "--input",
        "u=0.001",
        "--input",
        "u_dot=-0.2",
        "--input",
        "u_ddot=3",
        "--format",
        "json",
    ]);
    let m = v["mass_matrix"].as_array().unwrap();
    assert_eq!(m.len(), 2);
    let m00 = m[0][0].as_f64().unwrap();
    let p = models::elbow_2dof::reference();
    assert!((m00 - (p.j1 + p.m2 * p.l1 * p.l1)).abs() < 1e-12);
    assert_eq!(v["forcing"].as_array().unwrap().len(), 2);
    assert_eq!(v["accelerations"].as_array().unwrap().len(), 2);
    assert_eq!(v["q"], serde_json::json!([-0.1, 1.5]));
    assert_eq!(v["inputs"]["u_dot"], -0.2);
    // The accelerations solve M q'' = f.
    let f: Vec<f64> = v["forcing"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    let a: Vec<f64> = v["accelerations"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    for i in 0..2 {
        let mi: Vec<f64> = m[i]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        let r = mi[0] * a[0] + mi[1] * a[1] - f[i];
        assert!(r.abs() < 1e-9 * f[i].abs().max(1.0));
    }
}

#[test]
fn bad_input_is_a_one_line_usage_error() {
    expect_usage(
        &["eval", "no-such-model", "--q", "0", "--qd", "0"],
        "unknown model 'no-such-model'",
    );
    expect_usage(
        &["eval", "elbow-2dof", "--q", "0.1", "--qd", "0,0"],
        "--q needs 2 values",
    );
    expect_usage(
        &["eval", "elbow-2dof", "--q", "0.1,abc", "--qd", "0,0"],
        "'abc' is not a number",
    );
    expect_usage(
        &[
            "eval",
            "elbow-2dof",
            "--q",
            "0,0",
            "--qd",
            "0,0",
            "--input",
            "w=1",
        ],
        "unknown input 'w'",
    );
    expect_usage(
        &[
            "eval",
            "elbow-2dof",
            "--q",
            "0,0",
            "--qd",
            "0,0",
            "--input",
            "u",
        ],
        "NAME=VALUE",
    );
    expect_usage(
        &["equations", "elbow-2dof", "--preset", "nope"],
        "no preset 'nope'",
    );
    expect_usage(&["equations", "elbow-2dof", "--format", "yaml"], "yaml");
    expect_usage(
        &[
            "eval",
            "elbow-2dof",
            "--q",
            "0,0",
            "--qd",
            "0,0",
            "--input",
            "u=1",
            "--input",
            "u=2",
        ],
        "twice",
    );
    usage_error(&["frobnicate"]);
    usage_error(&[]);
    usage_error(&["eval", "elbow-2dof"]);
}

#[test]
fn help_is_not_an_error() {
    let out = biovib(&["--help"]);
    assert!(out.status.success());
    assert!(String::from_utf8(out.stdout).unwrap().contains("equations"));
}

#[test]
fn modes_json_reproduces_the_published_table() {
    let v = json(&["modes", "hand-arm-8dof", "--format", "json"]);
    assert_eq!(v["id"], "hand-arm-8dof");
    assert_eq!(v["preset"], "published");
    assert_eq!(v["dof"], 8);
    let table: Value =
        serde_json::from_str(include_str!("../models/data/seed-tables.json")).unwrap();
    let expected = &table["models"]["hand-arm-8dof"];
    for key in ["omega_rad_s", "freq_hz"] {
        let got = v[key].as_array().unwrap();
        let want = expected[key].as_array().unwrap();
        assert_eq!(got.len(), want.len());
        for (g, w) in got.iter().zip(want) {
            let (g, w) = (g.as_f64().unwrap(), w.as_f64().unwrap());
            assert_eq!((g * 1e4).round() / 1e4, w, "{key}");
        }
    }
    let shapes = v["mode_shapes"].as_array().unwrap();
    assert_eq!(shapes.len(), 8);
    assert_eq!(shapes[0].as_array().unwrap().len(), 8);
    assert!(v.get("damping_ratios").is_none(), "undamped model");
    let elbow = json(&["modes", "elbow-2dof", "--format", "json"]);
    let zeta = elbow["damping_ratios"].as_array().unwrap();
    assert_eq!(zeta.len(), 2);
    assert!(zeta.iter().all(|z| z.as_f64().unwrap() > 0.0));
}

#[test]
fn frf_json_and_csv() {
    let v = json(&[
        "frf",
        "hand-arm-3dof-suggs-mishoe",
        "--output",
        "apparent-mass",
        "--from",
        "0.1",
        "--to",
        "200",
        "--points",
        "50",
        "--log",
        "--format",
        "json",
    ]);
    for key in ["freq_hz", "re", "im", "magnitude", "phase_deg"] {
        assert_eq!(v[key].as_array().unwrap().len(), 50, "{key}");
    }
    assert_eq!(v["input"], "u");
    assert_eq!(v["output"], "apparent-mass");
    // At low frequency the apparent mass of a base-excited chain is its total mass.
    let m0 = v["magnitude"][0].as_f64().unwrap();
    assert!((m0 - (1.58 + 1.0 + 0.419)).abs() < 1e-3, "{m0}");
    let out = biovib(&[
        "frf",
        "elbow-2dof",
        "--output",
        "transmissibility:theta2",
        "--from",
        "1",
        "--to",
        "10",
        "--points",
        "3",
        "--format",
        "csv",
    ]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert_eq!(
        text.lines().next().unwrap(),
        "freq_hz,re,im,magnitude,phase_deg"
    );
    assert_eq!(text.lines().count(), 4);
    expect_usage(
        &[
            "frf",
            "elbow-2dof",
            "--output",
            "transmissibility:nope",
            "--from",
            "1",
            "--to",
            "10",
        ],
        "unknown coordinate",
    );
    expect_usage(
        &[
            "frf",
            "elbow-2dof",
            "--output",
            "speed",
            "--from",
            "1",
            "--to",
            "10",
        ],
        "apparent-mass",
    );
    expect_usage(
        &[
            "frf",
            "elbow-2dof",
            "--output",
            "impedance",
            "--from",
            "0",
            "--to",
            "10",
            "--log",
        ],
        "logarithmic",
    );
    expect_usage(
        &[
            "frf",
            "elbow-2dof",
            "--output",
            "impedance",
            "--from",
            "1",
            "--to",
            "10",
            "--points",
            "x",
        ],
        "--points",
    );
}

#[test]
fn simulate_csv_json_and_out() {
    let out = biovib(&[
        "simulate",
        "elbow-2dof",
        "--excitation",
        "u=sine:amplitude=1e-3,frequency=10",
        "--t-end",
        "0.1",
        "--dt-out",
        "0.01",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    // Every column by default: q, q̇, q̈, the input force, the outputs with their rates.
    assert_eq!(
        text.lines().next().unwrap(),
        "t,theta1,theta2,theta1_dot,theta2_dot,theta1_ddot,theta2_ddot,force_u,\
         hand_z,hand_z_dot,hand_z_ddot,hand_y,hand_y_dot,hand_y_ddot,hand_along,hand_along_dot,\
         hand_along_ddot,shoulder_rotation,shoulder_rotation_dot,shoulder_rotation_ddot,\
         elbow_rotation,elbow_rotation_dot,elbow_rotation_ddot"
    );
    assert_eq!(text.lines().count(), 12);
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("run.json");
    let out = biovib(&[
        "simulate",
        "elbow-2dof",
        "--excitation",
        "u=multisine:1e-3@5+5e-4@20@90",
        "--t-end",
        "0.05",
        "--dt-out",
        "0.01",
        "--format",
        "json",
        "--out",
        file.to_str().unwrap(),
        "--method",
        "rk4",
    ]);
    assert!(out.status.success());
    let v: Value = serde_json::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
    assert_eq!(v["t"].as_array().unwrap().len(), 6);
    assert_eq!(v["columns"]["theta1_dot"].as_array().unwrap().len(), 6);
    assert_eq!(v["method"], "rk4");
    // Nothing but the file is left in the directory.
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    expect_usage(
        &[
            "simulate",
            "elbow-2dof",
            "--excitation",
            "u=square:1",
            "--t-end",
            "1",
            "--dt-out",
            "0.1",
        ],
        "unknown signal",
    );
    expect_usage(
        &["simulate", "elbow-2dof", "--t-end", "1", "--dt-out", "2"],
        "--dt-out",
    );
    expect_usage(
        &[
            "simulate",
            "elbow-2dof",
            "--t-end",
            "1",
            "--dt-out",
            "0.1",
            "--q0",
            "1",
        ],
        "--q0 needs 2",
    );
    expect_usage(
        &[
            "simulate",
            "elbow-2dof",
            "--excitation",
            "u=csv:/no/such/file.csv",
            "--t-end",
            "1",
            "--dt-out",
            "0.1",
        ],
        "cannot read",
    );
}

#[test]
fn a_failed_simulation_exits_1_with_one_line() {
    // An RK4 step far beyond stability diverges: a typed failure, not a panic.
    let out = biovib(&[
        "simulate",
        "hand-arm-8dof",
        "--q0",
        "0.01,0,0,0,0,0,0,0",
        "--t-end",
        "10",
        "--dt-out",
        "0.1",
        "--method",
        "rk4",
        "--rk4-step",
        "0.01",
    ]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8(out.stderr).unwrap();
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("diverged") && err.contains("at t ="), "{err}");
}

#[test]
fn every_command_works_for_every_model() {
    let list = json(&["list", "--format", "json"]);
    let models = list.as_array().unwrap();
    assert_eq!(models.len(), 12);
    for m in models {
        let id = m["id"].as_str().unwrap();
        let n = m["coordinates"].as_array().unwrap().len();
        let k = m["constraints"].as_u64().unwrap() as usize;
        let dof = m["dof"].as_u64().unwrap() as usize;
        assert_eq!(dof, n - k, "{id}");
        for preset in m["presets"].as_array().unwrap() {
            let preset = preset.as_str().unwrap();
            let eq = json(&["equations", id, "--preset", preset, "--format", "json"]);
            assert_eq!(eq["mass_matrix"].as_array().unwrap().len(), n, "{id}");
            assert_eq!(eq["constraints"].as_array().unwrap().len(), k, "{id}");
            let modes = json(&["modes", id, "--preset", preset, "--format", "json"]);
            assert_eq!(modes["dof"], dof, "{id}");
            let condensed = modes["condensed"].as_array().unwrap().len();
            assert_eq!(
                modes["freq_hz"].as_array().unwrap().len(),
                dof - condensed,
                "{id}"
            );
            // At the equilibrium (where the constraints hold).
            let q: Vec<String> = modes["equilibrium"]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| format!("{:?}", v.as_f64().unwrap()))
                .collect();
            let zeros = vec!["0"; n].join(",");
            let ev = json(&[
                "eval",
                id,
                "--preset",
                preset,
                "--q",
                &q.join(","),
                "--qd",
                &zeros,
                "--format",
                "json",
            ]);
            assert_eq!(ev["accelerations"].as_array().unwrap().len(), n, "{id}");
            assert_eq!(ev["multipliers"].as_array().unwrap().len(), k, "{id}");
            for r in ev["constraint_residual"].as_array().unwrap() {
                assert!(r.as_f64().unwrap().abs() < 1e-12, "{id}: {r}");
            }
            let out = biovib(&["equations", id, "--preset", preset, "--format", "latex"]);
            assert!(out.status.success(), "{id} latex");
        }
    }
}

#[test]
fn out_of_range_requests_are_usage_errors() {
    expect_usage(
        &[
            "simulate",
            "elbow-2dof",
            "--method",
            "rk4",
            "--rk4-step",
            "1e-300",
            "--t-end",
            "1",
            "--dt-out",
            "0.1",
        ],
        "--rk4-step",
    );
    expect_usage(
        &["simulate", "elbow-2dof", "--t-end", "1", "--dt-out", "1e-9"],
        "output samples",
    );
    expect_usage(
        &[
            "frf",
            "elbow-2dof",
            "--output",
            "impedance",
            "--from",
            "1",
            "--to",
            "10",
            "--points",
            "18446744073709551615",
        ],
        "at most",
    );
    expect_usage(
        &[
            "frf",
            "elbow-2dof",
            "--output",
            "apparent-mass",
            "--from",
            "0",
            "--to",
            "10",
            "--points",
            "3",
        ],
        "undefined at 0 Hz",
    );
    let dir = std::env::temp_dir();
    expect_usage(
        &[
            "simulate",
            "elbow-2dof",
            "--t-end",
            "0.1",
            "--dt-out",
            "0.05",
            "--out",
            dir.to_str().unwrap(),
        ],
        "not a regular file",
    );
}

/// A file `name` holding `contents` in a directory of its own, removed with the returned
/// guard (also when the test fails).
fn temp_file(name: &str, contents: &str) -> (tempfile::TempDir, std::path::PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join(name);
    std::fs::write(&path, contents).unwrap();
    (dir, path)
}

#[test]
fn params_round_trip_through_modes() {
    // The template reproduces the preset exactly.
    let out = biovib(&["params", "hand-arm-8dof"]);
    assert!(out.status.success());
    let template = String::from_utf8(out.stdout).unwrap();
    assert!(template.contains("# Element masses, kg."));
    let (_dir, file) = temp_file("same.toml", &template);
    let a = json(&["modes", "hand-arm-8dof", "--format", "json"]);
    let b = json(&[
        "modes",
        "hand-arm-8dof",
        "--format",
        "json",
        "--params",
        file.to_str().unwrap(),
    ]);
    assert_eq!(a["omega_rad_s"], b["omega_rad_s"]);
    // Edited: stiffer upper-arm spring, higher frequencies; JSON works as well.
    let edited = template.replace("41220.0]", "82440.0]");
    assert_ne!(edited, template);
    let (_dir, file) = temp_file("stiff.toml", &edited);
    let c = json(&[
        "modes",
        "hand-arm-8dof",
        "--format",
        "json",
        "--params",
        file.to_str().unwrap(),
    ]);
    assert!(c["omega_rad_s"][0].as_f64().unwrap() > a["omega_rad_s"][0].as_f64().unwrap());
    let (_dir, file) = temp_file("g.json", "{\n  \"g\": 0.0\n}\n");
    let e = json(&[
        "equations",
        "elbow-2dof",
        "--format",
        "json",
        "--params",
        file.to_str().unwrap(),
    ]);
    assert_eq!(e["params"]["g"], 0.0);
}

#[test]
fn bad_parameter_files_name_the_field_and_line() {
    let cases = [
        (
            "unknown.toml",
            "j1 = 0.1\nmass = 2.0\n",
            "unknown.toml:2: mass: unknown parameter",
        ),
        (
            "negative.toml",
            "# comment\nm2 = -1.0\n",
            "negative.toml:2: m2: must be positive",
        ),
        (
            "zero.toml",
            "l1 = 0.0\n",
            "zero.toml:1: l1: must be positive",
        ),
        (
            "stiff.toml",
            "\n\nk1 = -5\n",
            "stiff.toml:3: k1: must not be negative",
        ),
        (
            "text.toml",
            "g = \"nine\"\n",
            "text.toml:1: g: must be a number",
        ),
        ("syntax.toml", "g = = 1\n", "syntax.toml:1:"),
        (
            "bad.json",
            "{\n  \"kg\": [1, 2]\n}\n",
            "bad.json:2: kg: must be a single number",
        ),
        ("params.yaml", "g: 1\n", "must end in .toml or .json"),
        // Lines come from the parsers' own positions.
        (
            "twice.toml",
            "m1 = 2.0\nm2 = 1.0\nm1 = 3\n",
            "twice.toml:3:",
        ),
        (
            "quoted.toml",
            "j1 = 0.1\ng = 9.81\n\"k1\" = -3.0\n",
            "quoted.toml:3: k1: must not be negative",
        ),
        (
            "later.json",
            "{\n  \"g\": 9.81, \"k2\": 1,\n  \"k1\": -3\n}\n",
            "later.json:3: k1: must not be negative",
        ),
        (
            "dup.json",
            "{\n  \"m2\": -2.0,\n  \"m2\": 2.0\n}\n",
            "dup.json:2: m2: must be positive",
        ),
        (
            "dup2.json",
            "{\n  \"m2\": 2.0,\n  \"m2\": 3.0\n}\n",
            "dup2.json:3: m2: is given twice",
        ),
        (
            "scalar.json",
            "{\"m2\": [2.0]}",
            "scalar.json:1: m2: must be a single number",
        ),
    ];
    for (name, text, expected) in cases {
        let (_dir, file) = temp_file(name, text);
        let err = usage_error(&["modes", "elbow-2dof", "--params", file.to_str().unwrap()]);
        assert!(err.contains(expected), "{name}: {err}");
    }
    // A byte-order mark is accepted in JSON as in TOML.
    for (name, text) in [
        ("bom.json", "\u{feff}{\"g\": 9.0}"),
        ("bom.toml", "\u{feff}g = 9.0\n"),
    ] {
        let (_dir, file) = temp_file(name, text);
        let v = json(&[
            "equations",
            "elbow-2dof",
            "--format",
            "json",
            "--params",
            file.to_str().unwrap(),
        ]);
        assert_eq!(v["params"]["g"], 9.0, "{name}");
    }
}

#[test]
fn params_apply_where_they_mean_something() {
    let (_dir, file) = temp_file("elbow.toml", "g = 0.0\n");
    let f = file.to_str().unwrap();
    // `list` has no model: --params is not one of its arguments.
    expect_usage(&["list", "--params", f], "--params");
    // `report` applies it to every model it shows, which must accept it.
    expect_usage(
        &["report", "--params", f, "--models", "hand-arm-8dof"],
        "g: unknown parameter",
    );
    let dir = tempfile::tempdir().unwrap();
    let out = biovib(&[
        "report",
        "--params",
        f,
        "--models",
        "elbow-2dof",
        "--out",
        dir.path().join("report").to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The command line's own checks: every one a one-line usage error that names the flag.
#[test]
fn bad_options_are_named() {
    let sim = |extra: &[&str]| {
        let mut v = vec!["simulate", "elbow-2dof", "--t-end", "1", "--dt-out", "0.1"];
        v.extend_from_slice(extra);
        v.into_iter().map(String::from).collect::<Vec<_>>()
    };
    let check = |args: Vec<String>, needle: &str| {
        let a: Vec<&str> = args.iter().map(String::as_str).collect();
        expect_usage(&a, needle);
    };
    check(sim(&["--rtol", "10"]), "--rtol");
    check(sim(&["--rtol", "1e-300"]), "--rtol");
    check(sim(&["--atol", "0"]), "--atol");
    check(
        sim(&["--rk4-step", "0.001"]),
        "--rk4-step applies to --method rk4",
    );
    check(
        sim(&["--excitation", "u=sine:amplitude=1,amplitude=2,frequency=3"]),
        "given twice",
    );
    check(
        sim(&["--excitation", "u=zero:amplitude=5"]),
        "zero takes no parameters",
    );
    check(sim(&["--excitation", "u=csv:"]), "needs a file name");
    check(
        sim(&["--excitation", "u=sine:amplitude=1e-3,frequency=1e300"]),
        "not a finite number",
    );
    check(sim(&["--out", "/proc/version"]), "/proc");
    check(sim(&["--points", "3"]), "--points");
    expect_usage(
        &["simulate", "elbow-2dof", "--dt-out", "0.1"],
        "--t-end <T_END>",
    );
    expect_usage(&["eval", "elbow-2dof"], "--q <Q>");
    expect_usage(
        &[
            "frf",
            "elbow-2dof",
            "--output",
            "impedance",
            "--from",
            "1",
            "--to",
            "10",
            "--points",
            "-5",
        ],
        "--points",
    );
    let err = usage_error(&[
        "frf",
        "elbow-2dof",
        "--output",
        "impedance",
        "--from",
        "1",
        "--to",
        "1e308",
    ]);
    assert!(err.len() < 300 && err.contains("1e308"), "{err}");
    expect_usage(
        &["report", "--models", "elbow-2dof,elbow-2dof"],
        "given twice",
    );
    // Numbers in every form Rust reads.
    let out = biovib(
        &sim(&["--excitation", "u=multisine:1e+0@5+2.5E-1@7"])
            .iter()
            .map(String::as_str)
            .collect::<Vec<_>>(),
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Hopeless runs are refused before they start, or stopped by their step budget, with a
/// message that says why (and never run for a minute).
#[test]
fn hopeless_runs_fail_fast() {
    for (extra, needle) in [
        (
            &["--excitation", "u=sine:amplitude=1e300,frequency=5"][..],
            "steps",
        ),
        (
            &["--excitation", "u=sine:amplitude=1e-3,frequency=1e150"][..],
            "steps",
        ),
        (&["--qd0", "1e8,1e8"][..], "steps"),
    ] {
        let mut args = vec!["simulate", "elbow-2dof", "--t-end", "1", "--dt-out", "0.1"];
        args.extend_from_slice(extra);
        let out = biovib(&args);
        assert!(!out.status.success(), "{extra:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(err.contains(needle), "{extra:?}: {err}");
    }
    let out = biovib(&[
        "simulate",
        "elbow-2dof",
        "--t-end",
        "1e308",
        "--dt-out",
        "1e302",
    ]);
    assert_eq!(out.status.code(), Some(2));
    let (_dir, params) = temp_file("tiny.toml", "m = [1e-300, 1e-300, 1e-300, 1e-300]\n");
    let out = biovib(&[
        "modes",
        "body-4dof-iso",
        "--params",
        params.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("overflows"));
}

#[test]
fn plots_are_written_as_svg() {
    let dir = tempfile::tempdir().unwrap();
    let p = |name: &str| dir.path().join(name).to_str().unwrap().to_string();
    let runs: [Vec<String>; 3] = [
        ["modes", "hand-arm-8dof", "--plot"]
            .iter()
            .map(|s| s.to_string())
            .chain([p("modes.svg")])
            .collect(),
        [
            "frf",
            "body-4dof-iso",
            "--output",
            "transmissibility:z_3",
            "--from",
            "0.5",
            "--to",
            "50",
            "--log",
            "--plot",
        ]
        .iter()
        .map(|s| s.to_string())
        .chain([p("frf.svg")])
        .collect(),
        [
            "simulate",
            "elbow-2dof",
            "--excitation",
            "u=sine:amplitude=1e-3,frequency=10",
            "--t-end",
            "0.2",
            "--dt-out",
            "0.01",
            "--plot",
        ]
        .iter()
        .map(|s| s.to_string())
        .chain([p("sim.svg")])
        .collect(),
    ];
    for (args, (file, title)) in runs.iter().zip([
        ("modes.svg", "hand-arm-8dof (published): mode shapes"),
        ("frf.svg", "body-4dof-iso (published): transmissibility:z_3"),
        ("sim.svg", "elbow-2dof (reference): coordinates"),
    ]) {
        let args: Vec<&str> = args.iter().map(|s| s.as_str()).collect();
        let out = biovib(&args);
        assert!(
            out.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let svg = std::fs::read_to_string(dir.path().join(file)).unwrap();
        assert!(
            svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"),
            "{file}"
        );
        assert!(svg.contains(title), "{file}");
    }
    expect_usage(
        &["modes", "elbow-2dof", "--plot", "modes.gif"],
        ".svg or .png",
    );
    // PNG as well.
    let png = dir.path().join("modes.png");
    let out = biovib(&["modes", "elbow-2dof", "--plot", png.to_str().unwrap()]);
    assert!(out.status.success());
    let bytes = std::fs::read(&png).unwrap();
    assert!(bytes.starts_with(b"\x89PNG\r\n\x1a\n") && bytes.len() > 10_000);
}

/// The rigid elbow through the command line: no modes, the constraints in the equations, the
/// multipliers in eval and in the simulation's columns, and the residual statistics.
#[test]
fn constrained_model_commands() {
    let modes = json(&["modes", "elbow-2dof-rigid", "--format", "json"]);
    assert_eq!(modes["dof"], 0);
    assert_eq!(modes["constraints"], 2);
    assert!(modes["freq_hz"].as_array().unwrap().is_empty());
    let text = biovib(&["modes", "elbow-2dof-rigid"]);
    assert!(String::from_utf8_lossy(&text.stdout).contains("no vibration modes"));
    let eq = json(&["equations", "elbow-2dof-rigid", "--format", "json"]);
    assert!(
        eq["constraints"][0]
            .as_str()
            .unwrap()
            .contains("cos(theta1)")
    );
    let ev = json(&[
        "eval",
        "elbow-2dof-rigid",
        "--q",
        "0,1.5707963267948966",
        "--qd",
        "0,0",
        "--format",
        "json",
    ]);
    // The handle carries part of the forearm's weight: m2 g a2 / l2 upward (−z).
    let lambda = ev["multipliers"][0].as_f64().unwrap();
    assert!((lambda + 8.0586).abs() < 1e-3, "{lambda}");
    let run = json(&[
        "simulate",
        "elbow-2dof-rigid",
        "--excitation",
        "u=sine:amplitude=2e-3,frequency=5",
        "--t-end",
        "0.4",
        "--dt-out",
        "0.01",
        "--format",
        "json",
    ]);
    assert_eq!(run["method"], "kinematic");
    assert_eq!(run["columns"]["lambda_1"].as_array().unwrap().len(), 41);
    assert!(
        run["statistics"]["constraint_residual_max"]
            .as_f64()
            .unwrap()
            < 1e-12
    );
    let csv = biovib(&[
        "simulate",
        "elbow-2dof-rigid",
        "--t-end",
        "0.1",
        "--dt-out",
        "0.05",
        "--columns",
        "theta1,theta2,theta1_dot,theta2_dot,lambda_0,lambda_1",
    ]);
    let header = String::from_utf8_lossy(&csv.stdout)
        .lines()
        .next()
        .unwrap()
        .to_string();
    assert_eq!(
        header,
        "t,theta1,theta2,theta1_dot,theta2_dot,lambda_0,lambda_1"
    );
    expect_usage(
        &[
            "simulate",
            "elbow-2dof-rigid",
            "--t-end",
            "0.1",
            "--dt-out",
            "0.05",
            "--method",
            "tsit45",
        ],
        "no degrees of freedom",
    );
    expect_usage(
        &[
            "simulate",
            "elbow-2dof",
            "--t-end",
            "0.1",
            "--dt-out",
            "0.05",
            "--method",
            "kinematic",
        ],
        "as many constraints as coordinates",
    );
}

/// `weighting`: the standard's factors at the one-third-octave centres, with its parameters.
#[test]
fn weighting_command() {
    let v = json(&["weighting", "Wk", "--third-octaves", "--format", "json"]);
    let f = v["freq_hz"].as_array().unwrap();
    let i = f.iter().position(|x| x.as_f64() == Some(6.3)).unwrap();
    let m = v["magnitude"][i].as_f64().unwrap();
    // ISO 2631-1 Table 3: 1.054 at 6.3 Hz.
    assert!((m - 1.054).abs() < 0.001, "{m}");
    assert_eq!(v["parameters"]["f5"], 2.37);
    assert!(
        v["parameters"]["f5"].is_number()
            && json(&["weighting", "wd", "--format", "json"])["parameters"]["f5"].is_null()
    );
    expect_usage(&["weighting", "Wx"], "unknown weighting 'Wx'");
    let csv = biovib(&[
        "weighting",
        "Wh",
        "--from",
        "8",
        "--to",
        "1000",
        "--points",
        "3",
        "--log",
        "--format",
        "csv",
    ]);
    assert!(String::from_utf8_lossy(&csv.stdout).starts_with("freq_hz,magnitude,phase_deg\n8.0,"));
}

/// `exposure` of a measured sine against the closed forms: a_w = |W(f)| A/√2,
/// VDV = |W(f)| A (3T/8)^¼, A(8) = a_w √(T/8 h); the weighting filter starts from rest, so
/// the 60 s history is within 0.2 % of them.
#[test]
fn exposure_of_a_measured_sine() {
    let (amp, f, rate, seconds) = (2.0, 4.0, 2048.0, 60.0);
    let mut text = String::from("t,az\n");
    for i in 0..(rate * seconds) as usize {
        let t = i as f64 / rate;
        text.push_str(&format!(
            "{t:?},{:?}\n",
            amp * (std::f64::consts::TAU * f * t).sin()
        ));
    }
    let (_dir, path) = temp_file("sine.csv", &text);
    let p = path.to_str().unwrap();
    let v = json(&[
        "exposure",
        "--signal",
        p,
        "--weighting",
        "Wk",
        "--axis",
        "z",
        "--duration",
        "2",
        "--format",
        "json",
    ]);
    let w = biovib_core::analysis::Weighting::Wk.magnitude(f);
    let a_w = w * amp / 2f64.sqrt();
    let close = |key: &str, want: f64, tol: f64| {
        let got = v[key].as_f64().unwrap();
        assert!((got - want).abs() < tol * want, "{key}: {got} vs {want}");
    };
    close("a_w", a_w, 2e-3);
    close("vdv", w * amp * (3.0 * seconds / 8.0).powf(0.25), 2e-3);
    close("a8", a_w * (2.0f64 / 8.0).sqrt(), 2e-3);
    close("crest_factor", 2f64.sqrt(), 0.05);
    assert_eq!(v["exposure"], "whole-body");
    let directive = v["directive"].as_array().unwrap();
    assert_eq!(directive.len(), 4);
    // 1.368 m/s² for 2 h: A(8) = 0.684, over the action value only.
    assert_eq!(directive[0]["reached"], true);
    assert_eq!(directive[1]["reached"], false);
    // Bad requests.
    expect_usage(&["exposure", "--signal", p, "--weighting", "Wh"], "2518 Hz");
    expect_usage(
        &[
            "exposure",
            "--signal",
            p,
            "--weighting",
            "Wk",
            "--column",
            "ax",
        ],
        "no column 'ax'",
    );
    expect_usage(&["exposure", "--weighting", "Wk"], "give a model");
}

/// `exposure` of a model's response, and the quantities `simulate` and `frf` report with
/// their units.
#[test]
fn outputs_accelerations_and_units() {
    let v = json(&[
        "exposure",
        "body-4dof-iso",
        "--excitation",
        "u=sine:amplitude=1e-3,frequency=5",
        "--output",
        "z_3",
        "--t-end",
        "3",
        "--weighting",
        "Wk",
        "--format",
        "json",
    ]);
    assert_eq!(v["axes"][0]["column"], "z_3_ddot");
    assert!(v["a_w"].as_f64().unwrap() > 0.5);
    let run = json(&[
        "simulate",
        "elbow-2dof",
        "--t-end",
        "0.02",
        "--dt-out",
        "0.01",
        "--columns",
        "theta1_ddot,hand_along,hand_along_ddot,force_u",
        "--format",
        "json",
    ]);
    assert_eq!(run["units"]["theta1_ddot"], "rad/s²");
    assert_eq!(run["units"]["hand_along_ddot"], "m/s²");
    assert_eq!(run["units"]["force_u"], "N");
    assert_eq!(run["columns"]["hand_along"].as_array().unwrap().len(), 3);
    expect_usage(
        &[
            "simulate",
            "elbow-2dof",
            "--t-end",
            "0.1",
            "--dt-out",
            "0.05",
            "--columns",
            "nope",
        ],
        "unknown column 'nope'",
    );
    for (output, unit) in [
        ("transmissibility:theta1", "rad/m"),
        ("transmissibility:hand_along", "1"),
        ("acceleration:hand_along", "1"),
        ("apparent-mass", "kg"),
        ("impedance", "N·s/m"),
    ] {
        let h = json(&[
            "frf",
            "elbow-2dof",
            "--output",
            output,
            "--from",
            "1",
            "--to",
            "10",
            "--points",
            "2",
            "--format",
            "json",
        ]);
        assert_eq!(h["unit"], unit, "{output}");
    }
    let w = json(&[
        "frf",
        "body-4dof-iso",
        "--output",
        "acceleration:z_3",
        "--weighting",
        "Wk",
        "--from",
        "5",
        "--to",
        "6",
        "--points",
        "2",
        "--format",
        "json",
    ]);
    let plain = json(&[
        "frf",
        "body-4dof-iso",
        "--output",
        "acceleration:z_3",
        "--from",
        "5",
        "--to",
        "6",
        "--points",
        "2",
        "--format",
        "json",
    ]);
    let ratio = w["magnitude"][0].as_f64().unwrap() / plain["magnitude"][0].as_f64().unwrap();
    assert!((ratio - biovib_core::analysis::Weighting::Wk.magnitude(5.0)).abs() < 1e-12);
}

#[test]
fn population_command() {
    let args = [
        "population",
        "hand-arm-8dof",
        "--vary",
        "k_16=normal(41220,4000)",
        "--vary",
        "m_16 = lognormal(1.58, 0.1)",
        "--samples",
        "300",
        "--seed",
        "9",
    ];
    let v = json(&[&args[..], &["--format", "json"]].concat());
    assert_eq!(v["subjects"], 300);
    assert_eq!(v["failed"], 0);
    assert_eq!(v["varied"][0]["unit"], "N/m");
    let modes = v["modes"].as_array().unwrap();
    assert_eq!(modes.len(), 8);
    // The nominal first frequency lies within the population's 5–95 % range, and the
    // percentiles ascend.
    let f1 = &modes[0]["frequency_hz"]["percentiles"];
    let (p5, p50, p95) = (
        f1["5"].as_f64().unwrap(),
        f1["50"].as_f64().unwrap(),
        f1["95"].as_f64().unwrap(),
    );
    let nominal = modes[0]["nominal_hz"].as_f64().unwrap();
    assert!(p5 < p50 && p50 < p95 && p5 < nominal && nominal < p95);
    let drawn = &v["varied"][0]["drawn"];
    assert!((drawn["mean"].as_f64().unwrap() - 41220.0).abs() < 4.0 * 4000.0 / 300f64.sqrt());
    // CSV: one row per subject, the same on one thread and on two.
    let csv = |threads: &str| {
        let out = biovib(&[&args[..], &["--format", "csv", "--threads", threads]].concat());
        assert!(out.status.success());
        String::from_utf8(out.stdout).unwrap()
    };
    let one = csv("1");
    assert_eq!(one.lines().count(), 301);
    assert!(one.starts_with("subject,k_16,m_16,f1_hz,"));
    assert_eq!(one, csv("2"));
    // Histograms.
    let dir = tempfile::tempdir().unwrap();
    let svg = dir.path().join("pop.svg");
    let out = biovib(&[&args[..], &["--plot", svg.to_str().unwrap()]].concat());
    assert!(out.status.success());
    assert!(std::fs::read_to_string(&svg).unwrap().contains("<svg"));
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("300 subjects, seed 9") && text.contains("p95"));
    // Bad requests.
    let base = ["population", "hand-arm-8dof"];
    for (extra, needle) in [
        (&["--vary", "k_16=normal(1)"][..], "not a distribution"),
        (&["--vary", "k_16"][..], "NAME=DISTRIBUTION"),
        (&["--vary", "k_16=normal(1,-1)"][..], "standard deviation"),
        (&["--vary", "kk=uniform(1,2)"][..], "unknown parameter 'kk'"),
        (
            &["--vary", "k_1=uniform(1,2)", "--vary", "k_1=uniform(1,2)"][..],
            "varied twice",
        ),
        (
            &["--vary", "k_1=uniform(1,2)", "--samples", "0"][..],
            "--samples",
        ),
        (
            &["--vary", "k_1=uniform(1,2)", "--percentiles", "5,120"][..],
            "percentage",
        ),
        (
            &["--vary", "k_1=uniform(1,2)", "--threads", "0"][..],
            "--threads",
        ),
        (&[][..], "--vary"),
    ] {
        expect_usage(&[&base[..], extra].concat(), needle);
    }
    // Response peaks: the ISO body's head transmissibility, about 5 Hz.
    let peaks = [
        "population",
        "body-4dof-iso",
        "--vary",
        "k_1=normal(201300,20000)",
        "--samples",
        "50",
        "--peak",
        "transmissibility:z_3",
        "--from",
        "0.5",
        "--to",
        "30",
    ];
    let v = json(&[&peaks[..], &["--format", "json"]].concat());
    assert_eq!(v["peak"]["response"], "transmissibility:z_3");
    let p50 = v["peak"]["frequency_hz"]["percentiles"]["50"]
        .as_f64()
        .unwrap();
    assert!((4.5..5.5).contains(&p50), "{p50}");
    assert!(v["peak"]["magnitude"]["mean"].as_f64().unwrap() > 1.5);
    let out = biovib(&[&peaks[..], &["--format", "csv"]].concat());
    let csv = String::from_utf8(out.stdout).unwrap();
    assert!(
        csv.lines()
            .next()
            .unwrap()
            .ends_with(",peak_hz,peak_magnitude")
    );
    for (extra, needle) in [
        (
            &[
                "--peak",
                "transmissibility:nope",
                "--from",
                "1",
                "--to",
                "2",
            ][..],
            "--peak: unknown",
        ),
        (&["--peak", "impedance"][..], "--from"),
        (&["--from", "1", "--to", "2"][..], "--peak"),
        (
            &[
                "--peak",
                "impedance",
                "--from",
                "1",
                "--to",
                "2",
                "--points",
                "2",
            ][..],
            "--points",
        ),
        (
            &["--peak", "impedance", "--from", "5", "--to", "2"][..],
            "--from/--to",
        ),
        (
            &[
                "--peak",
                "impedance",
                "--from",
                "1",
                "--to",
                "2",
                "--input",
                "w",
            ][..],
            "--input",
        ),
    ] {
        let args = [
            &[
                "population",
                "body-4dof-iso",
                "--vary",
                "k_1=uniform(1e5,2e5)",
            ][..],
            extra,
        ]
        .concat();
        expect_usage(&args, needle);
    }
    // Peaks of an undamped model are its natural frequencies: said on stderr.
    let out = biovib(&[
        "population",
        "hand-arm-8dof",
        "--vary",
        "k_16=normal(41220,4000)",
        "--samples",
        "5",
        "--peak",
        "transmissibility:x_5",
        "--from",
        "5",
        "--to",
        "50",
    ]);
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("has no damping"));
    // A model without freedom fails with one line.
    let out = biovib(&[
        "population",
        "elbow-2dof-rigid",
        "--vary",
        "m2=uniform(1,2)",
    ]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no vibration modes"));
}
