//! A malformed model is a compile error that points at the offending tokens.

#[test]
fn malformed_models_are_compile_errors() {
    // trybuild builds the cases in a project of its own, with the workspace's profiles, which
    // optimise the macro's engine (`build-override`) for deriving real models fast. The cases
    // are a few lines each: building the engine unoptimised takes a third of the time, and the
    // errors are the same. Cargo lets the environment override a manifest's profiles, and
    // this test's process is the only one that reads the variables (set before trybuild
    // starts, on this test's only thread).
    for profile in ["DEV", "TEST"] {
        // SAFETY: no other thread of this process reads or writes the environment.
        unsafe {
            std::env::set_var(
                format!("CARGO_PROFILE_{profile}_BUILD_OVERRIDE_OPT_LEVEL"),
                "0",
            )
        };
    }
    let t = trybuild::TestCases::new();
    t.compile_fail("tests/ui/*.rs");
}
