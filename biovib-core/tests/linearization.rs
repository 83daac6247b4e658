//! The linearisation differentiated at run time from the tapes of M, f and F_u (forward mode,
//! what models beyond `SYMBOLIC_LINEARIZATION_LIMIT` get) against the symbolic linearisation
//! (what the smaller ones get), on every model of the catalogue and on pendulum chains, at
//! states away from equilibrium (q̈ ≠ 0, so K holds ∂M/∂q · q̈) with inputs moving.
#![cfg(feature = "codegen")]

use biovib_core::codegen::compile;
use biovib_core::lagrange::{
    Differentiated, LINEARIZATION_BLOCKS, LinearizationMethod, Lowered,
    SYMBOLIC_LINEARIZATION_LIMIT, SymbolValues,
};
use biovib_core::symbolic::SymbolKind;

#[path = "../../tests/common/model_text.rs"]
mod model_text;
use model_text::{chain, module};

/// Every model of the catalogue.
fn catalogue() -> Vec<(&'static str, syn::ItemMod)> {
    [
        ("elbow-2dof", include_str!("../../models/src/elbow_2dof.rs")),
        (
            "elbow-2dof-rigid",
            include_str!("../../models/src/elbow_2dof_rigid.rs"),
        ),
        (
            "hand-arm-3dof-pendulum",
            include_str!("../../models/src/hand_arm_3dof_pendulum.rs"),
        ),
        (
            "hand-arm-3dof-suggs-mishoe",
            include_str!("../../models/src/hand_arm_3dof_suggs_mishoe.rs"),
        ),
        (
            "hand-arm-8dof",
            include_str!("../../models/src/hand_arm_8dof.rs"),
        ),
        (
            "body-4dof-iso",
            include_str!("../../models/src/body_4dof_iso.rs"),
        ),
        (
            "body-4dof-iso-maxwell",
            include_str!("../../models/src/body_4dof_iso_maxwell.rs"),
        ),
        (
            "body-7dof-goel",
            include_str!("../../models/src/body_7dof_goel.rs"),
        ),
        (
            "body-7dof-patil",
            include_str!("../../models/src/body_7dof_patil.rs"),
        ),
        (
            "knee-sagittal",
            include_str!("../../models/src/knee_sagittal.rs"),
        ),
        ("knee-3d", include_str!("../../models/src/knee_3d.rs")),
    ]
    .into_iter()
    .map(|(name, text)| (name, module(text)))
    .collect()
}

/// A reproducible value in [−1, 1) for case `k`, component `i`.
fn wobble(k: usize, i: usize) -> f64 {
    let x = ((k * 7919 + i * 104_729 + 13) as f64 * 0.618_033_988_749_895).fract();
    2.0 * x - 1.0
}

/// Both linearisations of `m` at a few states, each value within 1e-12 of the magnitude of the
/// terms the symbolic tape sums for it (both round at that scale).
fn agree(name: &str, m: &syn::ItemMod) {
    let mut c = compile(m).unwrap_or_else(|e| panic!("{name}: {e}"));
    let lowered = Lowered::build(
        &mut c.system,
        &c.equations,
        &c.rest,
        LinearizationMethod::Auto,
    );
    let symbolic = lowered
        .linearization
        .as_ref()
        .unwrap_or_else(|| panic!("{name}: a symbolic linearisation"));
    let kinds: Vec<SymbolKind> = c.system.arena.symbols().map(|(_, s)| s.kind).collect();
    let params = match c.presets.first() {
        Some((_, values)) => values.clone(),
        None => vec![1.0; c.source.params.count()],
    };
    let (n, nu) = (lowered.n, lowered.nu);
    let differentiated = Differentiated {
        n,
        nu,
        mass_and_forcing: lowered.mass_and_forcing.view(),
        input_forces: lowered.input_forces.view(),
        kinds: &kinds,
    };
    for case in 0..4 {
        let v = |len: usize, base: usize, scale: f64| -> Vec<f64> {
            (0..len).map(|i| scale * wobble(case, base + i)).collect()
        };
        let (q, qd, qdd) = (v(n, 0, 0.3), v(n, 100, 2.0), v(n, 200, 5.0));
        let (u, ud, udd) = (v(nu, 300, 0.01), v(nu, 400, 0.5), v(nu, 500, 20.0));
        let at = SymbolValues {
            params: &params,
            t: 0.7,
            q: &q,
            qd: &qd,
            qdd: &qdd,
            u: &u,
            ud: &ud,
            udd: &udd,
            lambda: &[],
        };
        let value = |s: biovib_core::symbolic::Sym| at.of(kinds[s.index()]);
        let want = symbolic.eval(&value);
        let scale = symbolic.magnitudes(&value);
        let got = differentiated.linearization(&at);
        assert_eq!(got.len(), want.len(), "{name}: layout");
        for (k, ((g, w), s)) in got.iter().zip(&want).zip(&scale).enumerate() {
            assert!(
                (g - w).abs() <= 1e-12 * s.max(f64::MIN_POSITIVE),
                "{name}, case {case}: value {k} ({}) is {g}, symbolically {w} (terms of {s})",
                block_of(&lowered, k)
            );
        }
    }
}

/// The block value `k` of the layout belongs to.
fn block_of(l: &Lowered, k: usize) -> &'static str {
    let mut end = l.upper_len();
    if k < end {
        return "m";
    }
    for (name, rows, cols) in LINEARIZATION_BLOCKS {
        let (r, c) = l.shape(rows, cols);
        end += r * c;
        if k < end {
            return name;
        }
    }
    "beyond the layout"
}

#[test]
fn differentiated_linearization_agrees_with_the_symbolic_one_on_the_catalogue() {
    for (name, m) in catalogue() {
        agree(name, &m);
    }
}

#[test]
fn differentiated_linearization_agrees_with_the_symbolic_one_on_chains() {
    for links in [1, 2, 4, 8] {
        agree(&format!("{links}-link chain"), &chain(links));
    }
}

/// The catalogue and the chains up to 8 links keep their symbolic linearisation; the 16-link
/// chain, beyond the limit, is differentiated at run time, unless told otherwise.
#[test]
fn large_models_are_linearised_at_run_time() {
    let symbolic = |m: &syn::ItemMod| {
        let mut c = compile(m).expect("the model compiles");
        let l = Lowered::build(
            &mut c.system,
            &c.equations,
            &c.rest,
            LinearizationMethod::Auto,
        );
        assert_eq!(
            l.linearization.is_some(),
            l.mass_and_forcing.ops.len() <= SYMBOLIC_LINEARIZATION_LIMIT
        );
        l.linearization.is_some()
    };
    for (name, m) in catalogue() {
        assert!(symbolic(&m), "{name}");
    }
    assert!(symbolic(&chain(8)));
    assert!(!symbolic(&chain(16)));
    // The attribute's choice overrides the size.
    let built = |m: &syn::ItemMod, method| {
        let mut c = compile(m).expect("the model compiles");
        Lowered::build(&mut c.system, &c.equations, &c.rest, method)
            .linearization
            .is_some()
    };
    assert!(built(&chain(16), LinearizationMethod::Symbolic));
    assert!(!built(&chain(2), LinearizationMethod::Forward));
}
