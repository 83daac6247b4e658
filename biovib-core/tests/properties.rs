//! Property tests of the symbolic engine against plain evaluation and dual numbers.

use biovib_core::symbolic::{
    Arena, Id, SymbolKind, Tape, infix, latex, listing, parse, parse_with,
};
use num_dual::{Dual64, DualNum};
use proptest::prelude::*;

/// An expression tree evaluated directly, never simplified.
#[derive(Clone, Debug)]
enum Raw {
    Var(usize),
    Num(f64),
    Add(Box<Raw>, Box<Raw>),
    Sub(Box<Raw>, Box<Raw>),
    Mul(Box<Raw>, Box<Raw>),
    Div(Box<Raw>, Box<Raw>),
    Neg(Box<Raw>),
    Powi(Box<Raw>, i32),
    Sin(Box<Raw>),
    Cos(Box<Raw>),
    Tanh(Box<Raw>),
    /// exp of a bounded argument.
    ExpSin(Box<Raw>),
    /// ln(1 + x²): defined everywhere.
    Ln1p2(Box<Raw>),
    /// sqrt(1 + x²).
    Sqrt1p2(Box<Raw>),
    Abs(Box<Raw>),
    Max(Box<Raw>, Box<Raw>),
    If(Box<Raw>, Box<Raw>, Box<Raw>, Box<Raw>),
}

fn raw() -> impl Strategy<Value = Raw> {
    let leaf = prop_oneof![
        (0usize..3).prop_map(Raw::Var),
        prop_oneof![(-3.0f64..3.0), Just(0.0), Just(1.0), Just(2.0), Just(-1.0)].prop_map(Raw::Num),
    ];
    leaf.prop_recursive(5, 40, 3, |inner| {
        let b = |r: Raw| Box::new(r);
        prop_oneof![
            (inner.clone(), inner.clone()).prop_map(move |(x, y)| Raw::Add(b(x), b(y))),
            (inner.clone(), inner.clone()).prop_map(move |(x, y)| Raw::Sub(b(x), b(y))),
            (inner.clone(), inner.clone()).prop_map(move |(x, y)| Raw::Mul(b(x), b(y))),
            (inner.clone(), inner.clone())
                .prop_map(move |(x, y)| Raw::Div(b(x), Box::new(Raw::Sqrt1p2(b(y))))),
            inner.clone().prop_map(move |x| Raw::Neg(b(x))),
            (inner.clone(), 0i32..4).prop_map(move |(x, n)| Raw::Powi(b(x), n)),
            (inner.clone(), -3i32..0)
                .prop_map(move |(x, n)| Raw::Powi(Box::new(Raw::Sqrt1p2(b(x))), n)),
            inner.clone().prop_map(move |x| Raw::Sin(b(x))),
            inner.clone().prop_map(move |x| Raw::Cos(b(x))),
            inner.clone().prop_map(move |x| Raw::Tanh(b(x))),
            inner.clone().prop_map(move |x| Raw::ExpSin(b(x))),
            inner.clone().prop_map(move |x| Raw::Ln1p2(b(x))),
            inner.clone().prop_map(move |x| Raw::Abs(b(x))),
            (inner.clone(), inner.clone()).prop_map(move |(x, y)| Raw::Max(b(x), b(y))),
            (inner.clone(), inner.clone(), inner.clone(), inner.clone())
                .prop_map(move |(c1, c2, x, y)| Raw::If(b(c1), b(c2), b(x), b(y))),
        ]
    })
}

fn eval<D: DualNum<Primitive = f64> + Copy>(e: &Raw, x: &[D; 3]) -> D {
    match e {
        Raw::Var(i) => x[*i],
        Raw::Num(v) => D::from(*v),
        Raw::Add(a, b) => eval(a, x) + eval(b, x),
        Raw::Sub(a, b) => eval(a, x) - eval(b, x),
        Raw::Mul(a, b) => eval(a, x) * eval(b, x),
        Raw::Div(a, b) => eval(a, x) / eval(b, x),
        Raw::Neg(a) => -eval(a, x),
        Raw::Powi(a, n) => eval(a, x).powi(*n),
        Raw::Sin(a) => eval(a, x).sin(),
        Raw::Cos(a) => eval(a, x).cos(),
        Raw::Tanh(a) => eval(a, x).tanh(),
        Raw::ExpSin(a) => eval(a, x).sin().exp(),
        Raw::Ln1p2(a) => {
            let v = eval(a, x);
            (D::one() + v * v).ln()
        }
        Raw::Sqrt1p2(a) => {
            let v = eval(a, x);
            (D::one() + v * v).sqrt()
        }
        Raw::Abs(a) => {
            let v = eval(a, x);
            if v.re() < 0.0 { -v } else { v }
        }
        Raw::Max(a, b) => {
            let (u, v) = (eval(a, x), eval(b, x));
            if u.re() >= v.re() { u } else { v }
        }
        Raw::If(c1, c2, a, b) => {
            if eval(c1, x).re() < eval(c2, x).re() {
                eval(a, x)
            } else {
                eval(b, x)
            }
        }
    }
}

/// True when an `if` or `max` of `e` compares nearly equal values at `x`: there the branch
/// taken depends on rounding, and two correct evaluations may legitimately differ.
fn near_tie(e: &Raw, x: &[f64; 3]) -> bool {
    let tie = |a: &Raw, b: &Raw| {
        let (u, v): (f64, f64) = (eval(a, x), eval(b, x));
        (u - v).abs() <= 1e-9 * (1.0 + u.abs().max(v.abs()))
    };
    match e {
        Raw::Var(_) | Raw::Num(_) => false,
        Raw::Add(a, b) | Raw::Sub(a, b) | Raw::Mul(a, b) | Raw::Div(a, b) => {
            near_tie(a, x) || near_tie(b, x)
        }
        Raw::Max(a, b) => tie(a, b) || near_tie(a, x) || near_tie(b, x),
        Raw::If(c1, c2, a, b) => tie(c1, c2) || [c1, c2, a, b].iter().any(|r| near_tie(r, x)),
        Raw::Neg(a)
        | Raw::Powi(a, _)
        | Raw::Sin(a)
        | Raw::Cos(a)
        | Raw::Tanh(a)
        | Raw::ExpSin(a)
        | Raw::Ln1p2(a)
        | Raw::Sqrt1p2(a) => near_tie(a, x),
        Raw::Abs(a) => {
            let v: f64 = eval(a, x);
            v.abs() <= 1e-9 || near_tie(a, x)
        }
    }
}

fn build(a: &mut Arena, e: &Raw, vars: &[Id; 3]) -> Id {
    use biovib_core::symbolic::{CmpOp, Fun};
    match e {
        Raw::Var(i) => vars[*i],
        Raw::Num(v) => a.num(*v),
        Raw::Add(x, y) => {
            let (x, y) = (build(a, x, vars), build(a, y, vars));
            a.add2(x, y)
        }
        Raw::Sub(x, y) => {
            let (x, y) = (build(a, x, vars), build(a, y, vars));
            a.sub(x, y)
        }
        Raw::Mul(x, y) => {
            let (x, y) = (build(a, x, vars), build(a, y, vars));
            a.mul2(x, y)
        }
        Raw::Div(x, y) => {
            let (x, y) = (build(a, x, vars), build(a, y, vars));
            a.div(x, y)
        }
        Raw::Neg(x) => {
            let x = build(a, x, vars);
            a.neg(x)
        }
        Raw::Powi(x, n) => {
            let x = build(a, x, vars);
            a.powi(x, *n)
        }
        Raw::Sin(x) => {
            let x = build(a, x, vars);
            a.sin(x)
        }
        Raw::Cos(x) => {
            let x = build(a, x, vars);
            a.cos(x)
        }
        Raw::Tanh(x) => {
            let x = build(a, x, vars);
            a.fun(Fun::Tanh, x)
        }
        Raw::ExpSin(x) => {
            let x = build(a, x, vars);
            let s = a.sin(x);
            a.fun(Fun::Exp, s)
        }
        Raw::Ln1p2(x) => {
            let x = build(a, x, vars);
            let one = a.one();
            let x2 = a.powi(x, 2);
            let s = a.add2(one, x2);
            a.fun(Fun::Ln, s)
        }
        Raw::Sqrt1p2(x) => {
            let x = build(a, x, vars);
            let one = a.one();
            let x2 = a.powi(x, 2);
            let s = a.add2(one, x2);
            a.sqrt(s)
        }
        Raw::Abs(x) => {
            let x = build(a, x, vars);
            a.fun(Fun::Abs, x)
        }
        Raw::Max(x, y) => {
            let (x, y) = (build(a, x, vars), build(a, y, vars));
            a.max(x, y)
        }
        Raw::If(c1, c2, x, y) => {
            let (c1, c2) = (build(a, c1, vars), build(a, c2, vars));
            let c = a.cmp(CmpOp::Lt, c1, c2);
            let (x, y) = (build(a, x, vars), build(a, y, vars));
            a.if_then_else(c, x, y)
        }
    }
}

fn arena() -> (Arena, [Id; 3]) {
    let mut a = Arena::new();
    let vars = ["x", "y", "z"].map(|n| {
        let s = a.declare(n, SymbolKind::Free).unwrap();
        a.sym(s)
    });
    (a, vars)
}

/// |a − b| small relative to the magnitudes involved; huge or non-finite values are skipped
/// (random trees can be arbitrarily ill-conditioned).
fn close(a: f64, b: f64, tol: f64) -> bool {
    if !b.is_finite() || b.abs() > 1e8 {
        return true;
    }
    (a - b).abs() <= tol * (1.0 + b.abs())
}

/// An arena whose variables have mechanical meanings: a parameter and two coordinates, so that
/// the presentation's collection by state has something to collect.
fn mechanical_arena() -> (Arena, [Id; 3]) {
    let mut a = Arena::new();
    let kinds = [
        ("k", SymbolKind::Param(0)),
        ("q", SymbolKind::Coord { index: 0, order: 0 }),
        ("q_dot", SymbolKind::Coord { index: 0, order: 1 }),
    ];
    let vars = kinds.map(|(n, k)| {
        let s = a.declare(n, k).unwrap();
        a.sym(s)
    });
    (a, vars)
}

fn point() -> impl Strategy<Value = [f64; 3]> {
    prop::array::uniform3(-2.0f64..2.0)
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 10_000,
        // Ties of `if`/`max` are skipped (see `near_tie`); they are common in random trees.
        max_global_rejects: 1_000_000,
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    #[test]
    fn derivative_matches_dual_numbers(e in raw(), p in point(), wrt in 0usize..3) {
        prop_assume!(!near_tie(&e, &p));
        let (mut a, vars) = arena();
        let id = build(&mut a, &e, &vars);
        let s = a.as_sym(vars[wrt]).unwrap();
        let d = a.diff(id, s);
        let symbolic = a.eval(d, &|sym| p[sym.index()]);
        let x: [Dual64; 3] = std::array::from_fn(|i| {
            let v = Dual64::from(p[i]);
            if i == wrt { v.derivative() } else { v }
        });
        let dual = eval(&e, &x).eps;
        prop_assert!(close(symbolic, dual, 1e-9), "d/d{wrt} of {e:?}: {symbolic} vs {dual}");
    }

    #[test]
    fn simplification_and_the_tape_preserve_values(e in raw(), p in point()) {
        prop_assume!(!near_tie(&e, &p));
        let (mut a, vars) = arena();
        let id = build(&mut a, &e, &vars);
        let direct: f64 = eval::<f64>(&e, &p);
        let simplified = a.eval(id, &|sym| p[sym.index()]);
        prop_assert!(close(simplified, direct, 1e-9), "{e:?}: {simplified} vs {direct}");
        let expanded = a.expand(id);
        let ex = a.eval(expanded, &|sym| p[sym.index()]);
        prop_assert!(close(ex, direct, 1e-8), "expanded {e:?}: {ex} vs {direct}");
        let tape = Tape::build(&mut a, &[id, expanded]);
        let t = tape.eval(&|sym| p[sym.index()]);
        // The tape subtracts negative terms after adding the positive ones, so sums are
        // rounded in another order than in `Arena::eval`: equal up to cancellation error.
        prop_assert!(close(t[0], simplified, 1e-10), "tape {e:?}: {} vs {simplified}", t[0]);
        prop_assert!(close(t[1], ex, 1e-10), "tape of expanded {e:?}: {} vs {ex}", t[1]);
        // Folding the first variable in (as a parameter) changes no bit of the outputs and
        // adds no work.
        let fixed = |sym: biovib_core::symbolic::Sym| sym.index() == 0;
        let folded = tape.specialized(&fixed, &|sym| p[sym.index()]);
        let f = folded.eval(&|sym| if sym.index() == 0 { f64::NAN } else { p[sym.index()] });
        prop_assert!(
            t.iter().zip(&f).all(|(a, b)| a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())),
            "folded {e:?}: {f:?} vs {t:?}"
        );
        prop_assert!(folded.counts().total <= tape.counts().total);
    }

    #[test]
    fn printed_text_parses_back_to_the_same_node(e in raw()) {
        let (mut a, vars) = arena();
        let id = build(&mut a, &e, &vars);
        let text = infix(&a, id);
        let again = parse(&mut a, &text).map_err(|err| TestCaseError::fail(format!("{text}: {err}")))?;
        prop_assert_eq!(again, id, "{} -> {}", text, infix(&a, again));
        prop_assert!(!latex(&a, id).is_empty());
    }

    /// The presentation (contracted angle sums, collected factors, reordered terms) is equal
    /// in value, and its text — with shared subexpressions named — reads back to an
    /// expression equal in value.
    #[test]
    fn presentation_preserves_values(e in raw(), p in point()) {
        prop_assume!(!near_tie(&e, &p));
        let (mut a, vars) = mechanical_arena();
        let id = build(&mut a, &e, &vars);
        let value = |sym: biovib_core::symbolic::Sym| p[sym.index()];
        let expanded = a.expand(id);
        let ex = a.eval(expanded, &value);
        let shown = a.present(id);
        let sh = a.eval(shown, &value);
        prop_assert!(close(sh, ex, 1e-8), "presented {e:?}: {sh} vs {ex}");
        let l = listing(&a, &[shown]);
        let mut names = std::collections::HashMap::new();
        for (name, def) in &l.shared {
            let d = parse_with(&mut a, def, &names).map_err(|err| TestCaseError::fail(format!("{def}: {err}")))?;
            names.insert(name.clone(), d);
        }
        let again = parse_with(&mut a, &l.items[0], &names).map_err(|err| TestCaseError::fail(format!("{}: {err}", l.items[0])))?;
        let back = a.eval(again, &value);
        prop_assert!(close(back, sh, 1e-9), "text {}: {back} vs {sh}", l.items[0]);
    }
}
