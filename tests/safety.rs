//! Nothing is lost: what `report --out`, `simulate --out` and `--plot` may replace, how they
//! follow links and keep permissions, and that an interrupted or killed run leaves nothing
//! behind (or has it removed by the next run).

use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

fn biovib(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_biovib"))
        .args(args)
        .output()
        .expect("the binary runs")
}

/// A fresh directory for one test, removed with the returned guard (also when the test fails).
fn scratch(name: &str) -> (tempfile::TempDir, PathBuf) {
    let guard = tempfile::Builder::new()
        .prefix(&format!("biovib-safety-{name}-"))
        .tempdir()
        .unwrap();
    let dir = guard.path().to_path_buf();
    (guard, dir)
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// A one-line usage error mentioning `needle`.
fn refused(out: &Output, needle: &str) {
    assert_eq!(
        out.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains(needle), "expected '{needle}' in: {err}");
}

fn entries(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

const SMALL: [&str; 2] = ["--models", "hand-arm-3dof-suggs-mishoe"];

#[test]
fn report_replaces_only_reports_and_empty_directories() {
    let (_guard, dir) = scratch("report");
    // An unrelated directory with a file in it: refused, named, untouched.
    let thesis = dir.join("thesis");
    std::fs::create_dir(&thesis).unwrap();
    std::fs::write(thesis.join("thesis.tex"), "\\chapter{}").unwrap();
    let out = biovib(&["report", "--out", s(&thesis), SMALL[0], SMALL[1]]);
    refused(&out, "thesis");
    assert_eq!(entries(&thesis), ["thesis.tex"]);
    // A regular file and a socket (a non-regular file): refused, untouched.
    let file = dir.join("notes.txt");
    std::fs::write(&file, "mine").unwrap();
    refused(
        &biovib(&["report", "--out", s(&file), SMALL[0], SMALL[1]]),
        "not a directory",
    );
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "mine");
    let socket = dir.join("sock");
    let _listener = std::os::unix::net::UnixListener::bind(&socket).unwrap();
    refused(
        &biovib(&["report", "--out", s(&socket), SMALL[0], SMALL[1]]),
        "not a directory",
    );
    assert!(socket.exists());
    // An empty directory becomes a report; missing parents are created.
    let empty = dir.join("empty");
    std::fs::create_dir(&empty).unwrap();
    assert!(
        biovib(&["report", "--out", s(&empty), SMALL[0], SMALL[1]])
            .status
            .success()
    );
    assert!(empty.join("biovib-report.json").is_file());
    let deep = dir.join("a/b/c");
    assert!(
        biovib(&["report", "--out", s(&deep), SMALL[0], SMALL[1]])
            .status
            .success()
    );
    assert!(deep.join("index.html").is_file());
    // A link to a report: the target is replaced, the link stays.
    let link = dir.join("link");
    std::os::unix::fs::symlink(&deep, &link).unwrap();
    std::fs::write(deep.join("index.html"), "old").unwrap();
    assert!(
        biovib(&["report", "--out", s(&link), SMALL[0], SMALL[1]])
            .status
            .success()
    );
    assert!(
        std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink()
    );
    assert_ne!(
        std::fs::read_to_string(deep.join("index.html")).unwrap(),
        "old"
    );
    // A link to an unrelated directory: refused like the directory.
    let other = dir.join("other");
    std::os::unix::fs::symlink(&thesis, &other).unwrap();
    refused(
        &biovib(&["report", "--out", s(&other), SMALL[0], SMALL[1]]),
        "not a biovib report",
    );
    assert_eq!(entries(&thesis), ["thesis.tex"]);
    // Nothing temporary is left anywhere.
    assert!(
        entries(&dir).iter().all(|e| !e.contains(".biovib-")),
        "{:?}",
        entries(&dir)
    );
}

#[test]
fn report_help_says_parents_are_created() {
    let out = biovib(&["report", "--help"]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("missing parent directories"), "{text}");
}

const RUN: [&str; 6] = [
    "simulate",
    "hand-arm-3dof-suggs-mishoe",
    "--t-end",
    "0.01",
    "--dt-out",
    "0.001",
];

#[test]
fn out_keeps_permissions_follows_links_and_replaces_the_file() {
    let (_guard, dir) = scratch("out");
    let file = dir.join("run.csv");
    std::fs::write(&file, "old").unwrap();
    std::fs::set_permissions(&file, std::fs::Permissions::from_mode(0o600)).unwrap();
    // A hard link keeps the old contents: the file is replaced, not rewritten in place.
    let hard = dir.join("hard.csv");
    std::fs::hard_link(&file, &hard).unwrap();
    let mut args = RUN.to_vec();
    args.extend(["--out", s(&file)]);
    assert!(biovib(&args).status.success());
    let mode = std::fs::metadata(&file).unwrap().permissions().mode() & 0o777;
    assert_eq!(mode, 0o600);
    assert!(std::fs::read_to_string(&file).unwrap().starts_with("t,"));
    assert_eq!(std::fs::read_to_string(&hard).unwrap(), "old");
    // Through a symbolic link: the target is written, the link stays.
    let link = dir.join("link.csv");
    std::os::unix::fs::symlink(&hard, &link).unwrap();
    let mut args = RUN.to_vec();
    args.extend(["--out", s(&link)]);
    assert!(biovib(&args).status.success());
    assert!(
        std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink()
    );
    assert!(std::fs::read_to_string(&hard).unwrap().starts_with("t,"));
    // Never onto a directory or anything that is not a regular file; --plot says --plot.
    let mut args = RUN.to_vec();
    args.extend(["--out", s(&dir)]);
    refused(&biovib(&args), "--out");
    let sub = dir.join("plot.svg");
    std::fs::create_dir(&sub).unwrap();
    let mut args = RUN.to_vec();
    args.extend(["--plot", s(&sub)]);
    refused(&biovib(&args), "--plot");
    assert!(
        entries(&dir).iter().all(|e| !e.contains(".biovib-")),
        "{:?}",
        entries(&dir)
    );
}

/// A run long enough to be interrupted: the elbow (adaptive) for many output samples.
fn long_run(out: &Path) -> std::process::Child {
    Command::new(env!("CARGO_BIN_EXE_biovib"))
        .args([
            "simulate",
            "elbow-2dof",
            "--excitation",
            "u=sine:amplitude=1e-3,frequency=5",
            "--t-end",
            "200",
            "--dt-out",
            "1e-5",
            "--out",
            s(out),
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap()
}

/// Waits until the run has started writing its temporary file.
fn wait_for_temporary(dir: &Path) {
    for _ in 0..400 {
        if entries(dir).iter().any(|e| e.contains(".biovib-")) {
            return;
        }
        std::thread::sleep(std::time::Duration::from_millis(25));
    }
    panic!("no temporary file appeared: {:?}", entries(dir));
}

#[test]
fn interrupted_and_killed_runs_leave_nothing_behind() {
    let (_guard, dir) = scratch("signals");
    let out = dir.join("old.csv");
    std::fs::write(&out, "keep me").unwrap();
    for signal in ["INT", "TERM"] {
        let mut child = long_run(&out);
        wait_for_temporary(&dir);
        let status = Command::new("kill")
            .args([&format!("-{signal}"), &child.id().to_string()])
            .status()
            .unwrap();
        assert!(status.success());
        let code = child.wait().unwrap();
        assert!(!code.success(), "{signal}");
        assert_eq!(entries(&dir), ["old.csv"], "after SIG{signal}");
        assert_eq!(std::fs::read_to_string(&out).unwrap(), "keep me");
    }
    // SIGKILL cannot be caught: the temporary stays, and the next write to the same target
    // removes it.
    let mut child = long_run(&out);
    wait_for_temporary(&dir);
    child.kill().unwrap();
    child.wait().unwrap();
    assert_eq!(entries(&dir).len(), 2, "{:?}", entries(&dir));
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "keep me");
    let mut args = RUN.to_vec();
    args.extend(["--out", s(&out)]);
    assert!(biovib(&args).status.success());
    assert_eq!(entries(&dir), ["old.csv"]);
}

/// CSV is written as it is computed: its first lines arrive while the run goes on, so memory
/// does not grow with the run's length.
#[test]
fn csv_is_streamed() {
    use std::io::{BufRead, BufReader};
    let mut child = Command::new(env!("CARGO_BIN_EXE_biovib"))
        .args([
            "simulate",
            "elbow-2dof",
            "--t-end",
            "500",
            "--dt-out",
            "1e-5",
            "--columns",
            "theta1,theta2,theta1_dot,theta2_dot",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut lines = BufReader::new(child.stdout.take().unwrap()).lines();
    assert_eq!(
        lines.next().unwrap().unwrap(),
        "t,theta1,theta2,theta1_dot,theta2_dot"
    );
    for _ in 0..1000 {
        lines.next().unwrap().unwrap();
    }
    assert!(
        child.try_wait().unwrap().is_none(),
        "the run is still going"
    );
    child.kill().unwrap();
    child.wait().unwrap();
}
