//! A malformed model is a compile error that points at the offending tokens.

#[test]
fn malformed_models_are_compile_errors() {
    // trybuild builds the cases in a project of its own, with the workspace's profiles, which
    // optimise the macro's engine (`build-override`) for deriving real models fast. The cases
    // are a few lines each: built unoptimised, the test takes a fifth of the time (12.9 s
    // against 64 s from a cold build directory) with the same errors. Cargo lets the
    // environment override a manifest's profiles, and the cargo processes trybuild starts
    // inherit this process's environment.
    for profile in ["DEV", "TEST"] {
        // SAFETY: this binary holds this one test, so the only other thread is the test
        // harness's main thread, which waits for the test's result without touching the
        // environment; trybuild starts its threads after this loop. Keep it a one-test file.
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
