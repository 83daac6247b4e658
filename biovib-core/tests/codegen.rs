//! The macro engine run outside a proc-macro context: determinism and error spans.
#![cfg(feature = "codegen")]

use biovib_core::codegen::expand;

#[path = "../../tests/common/model_text.rs"]
mod model_text;

/// The models expanded: the elbow, the test models, and the 8-link test chain (the module
/// inside `pendulum_chain!`'s rule, its fragments filled in, as the derivation benchmark
/// reads it).
fn sources() -> [String; 3] {
    [
        include_str!("../../models/src/elbow_2dof.rs").to_string(),
        include_str!("../../tests/common/test_models.rs").to_string(),
        model_text::chain_source("chain8", 8),
    ]
}

fn module_source(source: &str) -> proc_macro2::TokenStream {
    let module = model_text::module(source);
    quote::quote!(#module)
}

/// The same model always gives the same code (each expansion uses fresh hash maps, whose
/// iteration order differs from one to the next).
#[test]
fn expansion_is_deterministic() {
    for source in &sources() {
        let a = expand(Default::default(), module_source(source))
            .unwrap()
            .to_string();
        for _ in 0..3 {
            let b = expand(Default::default(), module_source(source))
                .unwrap()
                .to_string();
            assert_eq!(a, b);
        }
        if std::env::var_os("BIOVIB_SHOW_EXPANSION").is_some() {
            println!("{a}");
        }
    }
}

fn compile_src(src: &str) -> Result<biovib_core::codegen::Compiled, String> {
    let module: syn::ItemMod = syn::parse_str(src).map_err(|e| e.to_string())?;
    biovib_core::codegen::compile(&module).map_err(|e| e.to_string())
}

fn compile_error(src: &str) -> String {
    match compile_src(src) {
        Ok(_) => panic!("expected a compile error"),
        Err(e) => e,
    }
}

fn potential_text(src: &str) -> String {
    let c = compile_src(src).unwrap();
    biovib_core::symbolic::infix(&c.system.arena, c.system.potential)
}

const HEAD: &str = "mod m { pub struct Params { pub k: f64 } pub struct Coords { pub x: [f64; 2] } \
     pub fn kinetic(v: &Coords) -> f64 { 0.5 * v.x[0] * v.x[0] + 0.5 * v.x[1] * v.x[1] } \
     pub fn potential(p: &Params, q: &Coords) -> f64 {";

#[test]
fn known_operands_of_logical_operators_decide_like_rust() {
    let and = format!(
        "{HEAD} let mut s = 0.0; for i in 0..2 {{ if q.x[i] > 0.0 && i == 1 {{ s += p.k * q.x[i]; }} }} s }} }}"
    );
    assert_eq!(potential_text(&and), "if(x_1 > 0, k*x_1, 0)");
    let or = format!(
        "{HEAD} let mut s = 0.0; for i in 0..2 {{ if q.x[i] > 0.0 || i == 1 {{ s += p.k * q.x[i]; }} }} s }} }}"
    );
    assert_eq!(potential_text(&or), "if(x_0 > 0, k*x_0, 0) + k*x_1");
}

#[test]
fn integers_keep_integer_semantics() {
    // Integer division and integer max, as Rust computes them: (0.max(1)/2) = 0, (1.max(1)/2) = 0.
    let src = format!(
        "{HEAD} let mut s = 0.0; for i in 0..2 {{ s += p.k * q.x[i] * ((i.max(1) / 2) as f64); }} s }} }}"
    );
    assert_eq!(potential_text(&src), "0");
    let merge = format!(
        "{HEAD} let mut n = 1; if q.x[0] > 0.0 {{ n = 3; }} p.k * q.x[0] * ((n / 2) as f64) }} }}"
    );
    assert!(compile_error(&merge).contains("integer binding"));
    for overflow in [
        "(-9223372036854775807 - 1) / -1",
        "9223372036854775807 * 2",
        "9223372036854775807 + 1",
    ] {
        let src = format!("{HEAD} let i = {overflow}; p.k * q.x[0] * (i as f64) }} }}");
        assert!(compile_error(&src).contains("overflow"), "{overflow}");
    }
    let huge = format!(
        "{HEAD} let mut s = 0.0; for i in 0..=9223372036854775807 {{ s += p.k * q.x[0]; }} s }} }}"
    );
    assert!(compile_src(&huge).is_err());
}

/// Conditions on compile-time numbers are decided at compile time, as in Rust: the branch not
/// taken is not evaluated (here it would index out of bounds).
#[test]
fn compile_time_float_conditions_pick_one_branch() {
    let src = format!(
        "{HEAD} let mut s = 0.0; for i in 0..2 {{ s += if (i as f64) > 0.5 {{ p.k * (q.x[i] - q.x[i - 1]) }} else {{ p.k * q.x[i] * (2.0f64).sqrt().powi(2) }}; }} s }} }}"
    );
    // √2² is 2.0000000000000004 in f64, as Rust computes it.
    assert_eq!(
        potential_text(&src),
        "2.0000000000000004*k*x_0 + k*(x_1 - x_0)"
    );
}

fn equation_text(src: &str) -> biovib_core::EquationText {
    let mut c = compile_src(src).unwrap();
    let shown = c.equations.presented(&mut c.system.arena);
    biovib_core::EquationText::write(
        &c.system.arena,
        &biovib_core::equations::EquationRoots {
            energies: [c.system.kinetic, c.system.potential, c.system.dissipation],
            constraints: &c.system.constraints,
            outputs: &c.system.outputs,
            mass_matrix: &shown.mass,
            forcing: &shown.forcing,
            input_forces: &shown.input_forces,
        },
    )
}

fn text_size(t: &biovib_core::EquationText) -> usize {
    let list = |v: &[biovib_core::equations::Text]| v.iter().map(|s| s.len()).sum::<usize>();
    t.shared
        .iter()
        .map(|(a, b)| a.len() + b.len())
        .sum::<usize>()
        + t.kinetic.len()
        + t.potential.len()
        + t.dissipation.len()
        + list(&t.mass_matrix)
        + list(&t.forcing)
        + list(&t.input_forces)
}

const ONE: &str = "mod m { pub struct Params { pub k: f64 } pub struct Coords { pub x: f64 } \
     pub fn kinetic(v: &Coords) -> f64 { 0.5 * v.x * v.x } \
     pub fn potential(p: &Params, q: &Coords) -> f64 {";

/// Self-referential energies share their subexpressions: the text names each once, so it grows
/// with the model, not with the tree the DAG would print as (tens of MB before).
#[test]
fn equation_text_is_linear_in_the_model() {
    for (body, limit) in [
        (
            "let mut e = q.x; for i in 0..8 { e = (e*e).sin() + e*q.x; } p.k * e",
            4_000,
        ),
        (
            "let mut e = q.x; for i in 0..12 { e = e.sin() + e.cos(); } p.k * e",
            4_000,
        ),
        (
            "let mut e = q.x; for i in 0..100 { e = (e + q.x).sin(); } p.k * e",
            12_000,
        ),
    ] {
        let text = equation_text(&format!("{ONE} {body} }} }}"));
        let size = text_size(&text);
        assert!(size < limit, "{body}: {size} bytes");
        // The text reads back to the same expressions (shared names resolved).
        let mut system =
            biovib_core::lagrange::System::new(&["k".to_string()], &["x".to_string()], &[])
                .unwrap();
        text.parse_into(&mut system).unwrap();
    }
}

/// Accumulating many distinct terms costs one sum, not one re-canonicalised sum per `+=`, and a
/// model that grows beyond the node limit is a compile error naming the statement.
#[test]
fn long_loops_accumulate_and_huge_models_are_refused() {
    let src = format!(
        "{ONE} let mut e = 0.0; for i in 1..3000 {{ e += p.k * (q.x - (i as f64)).powi(2); }} e }} }}"
    );
    let c = compile_src(&src).unwrap();
    assert!(
        c.system.arena.len() < 60_000,
        "{} nodes",
        c.system.arena.len()
    );
    let module: syn::ItemMod = syn::parse_str(&src).unwrap();
    let e = biovib_core::codegen::compile_within(&module, 5_000)
        .err()
        .expect("over the limit")
        .to_string();
    assert!(e.contains("grew to") && e.contains("nodes"), "{e}");
}

#[test]
fn constants_that_are_not_finite_are_refused() {
    let e = compile_error(&format!("{ONE} p.k * q.x * (0.0 / 0.0) }} }}"));
    assert!(e.contains("NaN") && e.contains("finite"), "{e}");
    let e = compile_error(&format!("{ONE} p.k * q.x * (1.0 / 0.0) }} }}"));
    assert!(e.contains("inf"), "{e}");
}

#[test]
fn a_coordinate_without_inertia_is_refused() {
    // Nothing acts on y at all.
    let src = "mod m { pub struct Params { pub k: f64 } pub struct Coords { pub x: f64, pub y: f64 } \
         pub fn kinetic(v: &Coords) -> f64 { 0.5 * v.x * v.x } \
         pub fn potential(p: &Params, q: &Coords) -> f64 { p.k * q.x * q.x } }";
    let e = compile_error(src);
    assert!(
        e.contains("`y` has no inertia and nothing determines it"),
        "{e}"
    );
    // A constant force on y does not determine it either.
    let src = "mod m { pub struct Params { pub k: f64 } pub struct Coords { pub x: f64, pub y: f64 } \
         pub fn kinetic(v: &Coords) -> f64 { 0.5 * v.x * v.x } \
         pub fn potential(p: &Params, q: &Coords) -> f64 { p.k * q.x * q.x + p.k * q.y } }";
    assert!(compile_error(src).contains("`y` has no inertia"));
}

/// A massless node held by a spring, or by a damper, is legal: its equation involves it.
#[test]
fn massless_coordinates_held_by_a_spring_or_a_damper() {
    for (v, d) in [
        ("p.k * (q.x - q.y).powi(2) + p.k * q.y * q.y", "0.0"),
        ("p.k * (q.x - q.y).powi(2)", "p.k * v.y * v.y"),
    ] {
        let src = format!(
            "mod m {{ pub struct Params {{ pub k: f64 }} pub struct Coords {{ pub x: f64, pub y: f64 }} \
             pub fn kinetic(v: &Coords) -> f64 {{ 0.5 * v.x * v.x }} \
             pub fn potential(p: &Params, q: &Coords) -> f64 {{ {v} }} \
             pub fn dissipation(p: &Params, v: &Coords) -> f64 {{ {d} }} }}"
        );
        let c = compile_src(&src).unwrap();
        assert_eq!(c.equations.massless, vec![1], "{src}");
    }
}

/// Names in any script compute and read back.
#[test]
fn non_ascii_names_round_trip() {
    let src = "mod m { pub struct Params { pub κ: f64 } pub struct Coords { pub θ: f64 } \
         pub fn kinetic(v: &Coords) -> f64 { 0.5 * v.θ * v.θ } \
         pub fn potential(p: &Params, q: &Coords) -> f64 { -p.κ * q.θ.cos() } }";
    let mut c = compile_src(src).unwrap();
    let text = equation_text(src);
    assert!(text.potential.contains("κ") && text.forcing[0].contains("θ"));
    let f = c.equations.forcing[0];
    let expanded = c.system.arena.expand(f);
    let again = biovib_core::symbolic::parse(&mut c.system.arena, &text.forcing[0]).unwrap();
    assert_eq!(c.system.arena.expand(again), expanded);
}

/// Presets evaluated at compile time equal what Rust computes for them, bit for bit.
#[test]
fn presets_are_computed_as_rust_computes_them() {
    let file: syn::File = syn::parse_str(include_str!("../../models/src/elbow_2dof.rs")).unwrap();
    let module = file
        .items
        .into_iter()
        .find_map(|i| match i {
            syn::Item::Mod(m) => Some(m),
            _ => None,
        })
        .unwrap();
    let c = biovib_core::codegen::compile(&module).unwrap();
    assert_eq!(c.presets.len(), 1);
    assert_eq!(c.presets[0].0, "reference");
    // The same arithmetic in Rust (Winter 2009 Table 4.1, 75 kg, 1.75 m).
    let (mass, stature) = (75.0f64, 1.75f64);
    let upper_arm = 0.186 * stature;
    let forearm = 0.146 * stature;
    let m1 = 0.028 * mass;
    let m2 = 0.022 * mass;
    assert_eq!(c.presets[0].1[0], m1 * (0.542 * upper_arm).powi(2));
    assert_eq!(c.presets[0].1[1], m2 * (0.468 * forearm).powi(2));
    assert_eq!(c.presets[0].1[15], std::f64::consts::FRAC_PI_2);
}

/// The chain's M and f get a batched (SIMD-lane) evaluation; a model whose forcing selects by
/// a comparison keeps the trait's state-by-state default.
#[test]
fn batched_equations_are_emitted_when_the_tape_has_a_lane_form() {
    let chain = &sources()[2];
    let code = expand(Default::default(), module_source(chain))
        .unwrap()
        .to_string();
    assert!(code.contains("fn mass_and_forcing_lanes"));
    assert!(code.contains("Lanes :: splat"));
    let selecting = "mod m { pub struct Params { pub k: f64 } pub struct Coords { pub x: f64 } \
         pub fn kinetic(v: &Coords) -> f64 { 0.5 * v.x * v.x } \
         pub fn potential(p: &Params, q: &Coords) -> f64 { \
             if q.x > 0.0 { p.k * q.x * q.x } else { 0.5 * p.k * q.x * q.x } } }";
    let code = expand(Default::default(), module_source(selecting))
        .unwrap()
        .to_string();
    assert!(code.contains("fn mass_and_forcing ("), "{code}");
    assert!(!code.contains("fn mass_and_forcing_lanes"));
}

/// `linearize = forward` emits the tapes of M, f and F_u as data for the run-time
/// differentiation, `linearize = symbolic` the linearisation's code; without the option, the
/// 8-link chain (below the limit) gets the symbolic form. A bad value or option is an error
/// that names the choices.
#[test]
fn the_linearisation_method_follows_the_attribute() {
    let chain = &sources()[2];
    let with =
        |attr: &str| expand(attr.parse().unwrap(), module_source(chain)).map(|c| c.to_string());
    let forward = with("linearize = forward").unwrap();
    assert!(forward.contains("static MASS_AND_FORCING"));
    assert!(forward.contains("Differentiated"));
    for attr in [
        "",
        "linearize = symbolic",
        "crate = ::biovib_core, linearize = symbolic",
    ] {
        let symbolic = with(attr).unwrap();
        assert!(!symbolic.contains("static MASS_AND_FORCING"), "{attr}");
        assert!(!symbolic.contains("Differentiated"), "{attr}");
    }
    let bad = with("linearize = numeric").unwrap_err().to_string();
    assert!(
        bad.contains("`symbolic`") && bad.contains("`forward`"),
        "{bad}"
    );
    let twice = with("linearize = forward, linearize = symbolic")
        .unwrap_err()
        .to_string();
    assert!(twice.contains("given twice"), "{twice}");
    let unknown = with("linearise = forward").unwrap_err().to_string();
    assert!(unknown.contains("unknown option"), "{unknown}");
}
