//! `biovib new` writes a model crate whose tests and benchmarks build and pass as written.

use std::path::Path;
use std::process::Command;

#[path = "common/cli.rs"]
mod cli;

/// Runs cargo in `dir` with this build's target directory (the dependencies are already built
/// there: the directory two levels above the `biovib` binary) and without the network.
fn cargo(dir: &Path, args: &[&str]) -> std::process::Output {
    let target = Path::new(env!("CARGO_BIN_EXE_biovib"))
        .ancestors()
        .nth(2)
        .expect("the binary lies in <target>/<profile>/");
    Command::new(env!("CARGO"))
        .arg(args[0])
        .arg("--offline")
        .args(&args[1..])
        .current_dir(dir)
        .env("CARGO_TARGET_DIR", target)
        .output()
        .unwrap()
}

#[test]
fn the_new_crate_builds_and_its_tests_pass() {
    let dir = tempfile::tempdir().unwrap();
    let krate = dir.path().join("my_model");
    cli::biovib_ok(&["new", "my_model", "--dir", krate.to_str().unwrap()]);
    // The same dependency versions as this workspace (its lock file), so that nothing is
    // fetched and the built dependencies are reused.
    std::fs::copy(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("Cargo.lock"),
        krate.join("Cargo.lock"),
    )
    .unwrap();
    let test = cargo(&krate, &["test"]);
    let log = String::from_utf8_lossy(&test.stderr);
    assert!(test.status.success(), "cargo test in the new crate:\n{log}");
    let stdout = String::from_utf8_lossy(&test.stdout);
    assert!(stdout.contains("test result: ok. 3 passed"), "{stdout}");
    // The benchmark compiles (in the test profile, whose dependencies are built; `cargo bench
    // --no-run` builds the same code optimised).
    let bench = cargo(&krate, &["test", "--benches", "--no-run"]);
    assert!(
        bench.status.success(),
        "{}",
        String::from_utf8_lossy(&bench.stderr)
    );
    // Its main.rs gives the model every command (the binary `cargo test` built for the
    // crate's integration tests).
    let target = Path::new(env!("CARGO_BIN_EXE_biovib"))
        .ancestors()
        .nth(2)
        .expect("the binary lies in <target>/<profile>/")
        .to_path_buf();
    let run = Command::new(target.join("debug").join("my_model"))
        .args(["modes", "my-model", "--format", "json"])
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
    assert_eq!(v["freq_hz"].as_array().unwrap().len(), 2);
    // An existing, non-empty directory is never written into.
    let again = cli::biovib()
        .args(["new", "my_model", "--dir", krate.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(again.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&again.stderr).contains("nothing was written"));
}
