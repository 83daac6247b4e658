//! Running the `biovib` binary from a test.

use std::process::{Command, Output};

/// The `biovib` binary of this build, as a command.
pub fn biovib() -> Command {
    Command::new(env!("CARGO_BIN_EXE_biovib"))
}

/// `biovib` with `args`, asserted to succeed (its standard error shown if it does not).
pub fn biovib_ok(args: &[&str]) -> Output {
    let out = biovib()
        .args(args)
        .output()
        .expect("the biovib binary runs");
    assert!(
        out.status.success(),
        "biovib {}:\n{}",
        args.join(" "),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}
