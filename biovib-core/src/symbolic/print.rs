//! Printers: readable infix text (which [`super::parse`](fn@super::parse) reads back to the same node) and LaTeX.
//!
//! The infix language: numbers, symbol names, `+ - * / ^` (`^` binds tightest and is right
//! associative; unary minus binds weaker than `^`), the functions `sin cos tan exp ln sqrt abs
//! tanh sign max min`, and `if(cond, a, b)` with conditions made of `< <= > >= == !=`, `&&`,
//! `||` and `!`.

use rustc_hash::FxHashMap as HashMap;

use super::arena::{Arena, CmpOp, Fun, Id, Node};

/// Binding strength of a printed fragment; a fragment is parenthesised where a stronger one
/// is needed.
#[derive(Copy, Clone, PartialEq, Eq, PartialOrd, Ord, Debug)]
enum Prec {
    Or,
    And,
    Cmp,
    Sum,
    Product,
    Unary,
    Power,
    Atom,
}

/// Formats a number so that it reads back exactly: integers without a fraction, others in
/// Rust's shortest round-trip form (`0.1`, `1e-7`).
pub fn format_number(v: f64) -> String {
    if v.fract() == 0.0 && v.abs() < 1e15 {
        format!("{}", v as i64)
    } else {
        format!("{v:?}")
    }
}

/// The parts of a product: sign, coefficient magnitude (if not 1), numerator and denominator
/// factors (denominator powers taken positive). Shared by both printers.
struct ProductParts {
    negative: bool,
    coefficient: Option<f64>,
    num: Vec<Id>,
    den: Vec<(Id, f64)>,
}

fn product_parts(a: &Arena, ops: &[Id]) -> ProductParts {
    let mut p = ProductParts {
        negative: false,
        coefficient: None,
        num: Vec::new(),
        den: Vec::new(),
    };
    for &f in ops {
        if let Some(k) = a.as_num(f) {
            p.negative = k < 0.0;
            if k.abs() != 1.0 {
                p.coefficient = Some(k.abs());
            }
            continue;
        }
        if let Node::Pow(b, e) = a.node(f)
            && let Some(v) = a.as_num(*e)
            && v < 0.0
            && a.as_num(*b).is_none()
        {
            p.den.push((*b, -v));
            continue;
        }
        p.num.push(f);
    }
    p.num.sort_by_key(|&f| display_key(a, f));
    p.den.sort_by_key(|&(b, _)| display_key(a, b));
    p
}

/// Display order of factors, as people write them: parameters (in declaration order), then
/// other symbols, then everything else; powers go with their base.
fn display_key(a: &Arena, f: Id) -> (u8, usize) {
    let base = match a.node(f) {
        Node::Pow(b, _) => *b,
        _ => f,
    };
    match a.node(base) {
        Node::Sym(s) => match a.symbol(*s).kind {
            super::arena::SymbolKind::Param(_) => (0, s.index()),
            _ => (2, s.index()),
        },
        // Factors of parameters only (a sum of them, say) go with the parameters.
        _ if a
            .free_symbols(&[base])
            .iter()
            .all(|s| matches!(a.symbol(*s).kind, super::arena::SymbolKind::Param(_))) =>
        {
            (1, base.index())
        }
        _ => (3, base.index()),
    }
}

/// Sum terms in print order (the constant last) with their sign: (negative, magnitude term).
enum Term {
    Expr(Id),
    /// A term whose coefficient is negative; printed after a minus sign, without it.
    Negated(Id),
    Number(f64),
}

fn sum_terms(a: &Arena, ops: &[Id]) -> Vec<Term> {
    let mut terms = Vec::new();
    let mut constant = None;
    for &t in ops {
        if let Some(v) = a.as_num(t) {
            constant = Some(v);
            continue;
        }
        let negative = match a.node(t) {
            Node::Mul(f) => a.as_num(f[0]).is_some_and(|k| k < 0.0),
            _ => false,
        };
        terms.push(if negative {
            Term::Negated(t)
        } else {
            Term::Expr(t)
        });
    }
    // Inertia, damping, stiffness and gravity, inputs; within each, by the first declared
    // symbol a term holds.
    terms.sort_by_key(|t| match t {
        Term::Expr(id) | Term::Negated(id) => (
            super::present::term_rank(a, *id),
            a.free_symbols(&[*id])
                .first()
                .map_or(usize::MAX, |s| s.index()),
        ),
        Term::Number(_) => (u8::MAX, 0),
    });
    // A difference reads better with its positive term first (`b - a`, not `-a + b`).
    if let [Term::Negated(_), Term::Expr(_)] = terms[..] {
        terms.swap(0, 1);
    }
    if let Some(c) = constant {
        terms.push(Term::Number(c));
    }
    terms
}

/// Infix text of `id`, written as one tree (a shared subexpression is printed at every use;
/// see [`listing`] for text whose size is linear in the expression's DAG).
pub fn infix(a: &Arena, id: Id) -> String {
    Printer::new(a, &Infix).expr(id).0
}

/// LaTeX of `id` (math mode, without delimiters).
pub fn latex(a: &Arena, id: Id) -> String {
    Printer::new(a, &Latex).expr(id).0
}

/// MathML of `id`: the content of a `<math>` element (presentation markup, no scripts).
pub fn mathml(a: &Arena, id: Id) -> String {
    Printer::new(a, &MathMl).expr(id).0
}

/// MathML for a symbol name: `theta1_dot` → θ₁ with a dot above, `m_3` → m₃.
pub fn mathml_name(name: &str) -> String {
    MathMl.symbol(name)
}

/// Printed expressions that name their large shared subexpressions once, as a person writes
/// "where w1 = …": `shared` are the definitions in dependency order (each may use the names
/// before it), `items` the expressions, which may use every name.
#[derive(Clone, PartialEq, Eq, Debug, Default)]
pub struct Listing {
    /// `(name, definition)` of each named subexpression.
    pub shared: Vec<(String, String)>,
    /// The printed roots, in the order given.
    pub items: Vec<String>,
}

/// A subexpression used more than once is named when its printed tree has at least this many
/// nodes: small repeats (`sin(theta1)`) read better inline.
pub const SHARED_SIZE: usize = 48;

/// Along any chain of unnamed nodes at most this many levels are printed before a name is
/// introduced, so that printing and reading back never nest deeply.
pub const SHARED_DEPTH: usize = 24;

/// Which nodes of `roots` a [`Listing`] names: every node reached through more than
/// [`SHARED_DEPTH`] unnamed levels, and every node used more than once whose printed tree has
/// at least [`SHARED_SIZE`] nodes. Returns them in dependency order. The printed size is then
/// linear in the DAG's size.
fn shared_nodes(a: &Arena, roots: &[Id]) -> Vec<Id> {
    let order = a.topological(roots);
    let position: HashMap<Id, usize> = order.iter().enumerate().map(|(i, &id)| (id, i)).collect();
    let mut uses = vec![0usize; order.len()];
    for &r in roots {
        uses[position[&r]] += 1;
    }
    for &id in &order {
        for c in a.children(id) {
            uses[position[&c]] += 1;
        }
    }
    let leaf = |id: Id| matches!(a.node(id), Node::Num(_) | Node::Sym(_));
    let mut named = vec![false; order.len()];
    // Top down (users before operands): the longest unnamed chain above each node.
    let mut depth = vec![0usize; order.len()];
    for (i, &id) in order.iter().enumerate().rev() {
        if !leaf(id) && depth[i] >= SHARED_DEPTH {
            named[i] = true;
        }
        let below = if named[i] { 1 } else { depth[i] + 1 };
        for c in a.children(id) {
            let j = position[&c];
            depth[j] = depth[j].max(below);
        }
    }
    // Bottom up: printed sizes, counting a named operand as one.
    let mut size = vec![1usize; order.len()];
    for (i, &id) in order.iter().enumerate() {
        let s: usize = 1 + a
            .children(id)
            .into_iter()
            .map(|c| {
                let j = position[&c];
                if named[j] { 1 } else { size[j] }
            })
            .sum::<usize>();
        size[i] = s;
        if !leaf(id) && uses[i] >= 2 && s >= SHARED_SIZE {
            named[i] = true;
        }
    }
    order
        .into_iter()
        .enumerate()
        .filter(|&(i, _)| named[i])
        .map(|(_, id)| id)
        .collect()
}

/// Infix text of `roots` with their large shared subexpressions named once (see [`Listing`]).
/// Names are `w1`, `w2`, … skipping any that is a symbol of the arena.
pub fn listing(a: &Arena, roots: &[Id]) -> Listing {
    listing_in(a, roots, &Infix)
}

/// [`listing`] in LaTeX.
pub fn latex_listing(a: &Arena, roots: &[Id]) -> Listing {
    listing_in(a, roots, &Latex)
}

/// [`listing`] in MathML (each item the content of a `<math>` element).
pub fn mathml_listing(a: &Arena, roots: &[Id]) -> Listing {
    listing_in(a, roots, &MathMl)
}

fn listing_in(a: &Arena, roots: &[Id], style: &dyn Style) -> Listing {
    let shared = shared_nodes(a, roots);
    let mut names: HashMap<Id, String> =
        HashMap::with_capacity_and_hasher(shared.len(), Default::default());
    let mut next = 1;
    for &id in &shared {
        let name = loop {
            let candidate = format!("w{next}");
            next += 1;
            if a.symbol_named(&candidate).is_none() {
                break candidate;
            }
        };
        names.insert(id, name);
    }
    let mut printer = Printer::new(a, style);
    printer.names = names;
    let mut definitions = Vec::with_capacity(shared.len());
    for &id in &shared {
        // A definition prints its node itself, with the names of the nodes below it.
        printer.defining = Some(id);
        let text = printer.expr(id).0;
        definitions.push((style.symbol(&printer.names[&id]), text));
    }
    printer.defining = None;
    let items = roots.iter().map(|&r| printer.expr(r).0).collect();
    Listing {
        shared: definitions,
        items,
    }
}

/// LaTeX for a symbol name: `theta1_dot → \dot{\theta}_{1}`, `m_3 → m_{3}`, `kg → \mathit{kg}`.
pub fn latex_name(name: &str) -> String {
    let mut stem = name;
    let mut accent = None;
    for (suffix, acc) in [
        ("_dddot", "\\dddot"),
        ("_ddot", "\\ddot"),
        ("_dot", "\\dot"),
    ] {
        if let Some(s) = name.strip_suffix(suffix) {
            stem = s;
            accent = Some(acc);
            break;
        }
    }
    let (base, sub) = match stem.split_once('_') {
        Some((b, s)) => (b, s.replace('_', ",")),
        None => {
            let cut = stem.trim_end_matches(|c: char| c.is_ascii_digit()).len();
            (&stem[..cut], stem[cut..].to_string())
        }
    };
    let base = if base.is_empty() { stem } else { base };
    const GREEK: [&str; 24] = [
        "alpha", "beta", "gamma", "delta", "epsilon", "zeta", "eta", "theta", "iota", "kappa",
        "lambda", "mu", "nu", "xi", "pi", "rho", "sigma", "tau", "upsilon", "phi", "chi", "psi",
        "omega", "varphi",
    ];
    // LaTeX has commands for lower-case Greek and for the capitals that differ from Latin.
    const CAPITALS: [&str; 11] = [
        "Gamma", "Delta", "Theta", "Lambda", "Xi", "Pi", "Sigma", "Upsilon", "Phi", "Psi", "Omega",
    ];
    let mut b = if GREEK.contains(&base) || CAPITALS.contains(&base) {
        format!("\\{base}")
    } else if base.chars().count() == 1 {
        base.to_string()
    } else {
        format!("\\mathit{{{base}}}")
    };
    if let Some(acc) = accent {
        b = format!("{acc}{{{b}}}");
    }
    if sub.is_empty() {
        b
    } else {
        format!("{b}_{{{sub}}}")
    }
}

/// What differs between the printers; the walk over the expression is shared.
trait Style {
    fn number(&self, v: f64) -> String;
    fn symbol(&self, name: &str) -> String;
    fn paren(&self, s: &str) -> String;
    /// Factors of a product (coefficient first), already wrapped.
    fn product(&self, factors: &[String]) -> String;
    /// A numerator over denominator factors.
    fn fraction(&self, num: &str, den: &[String]) -> String;
    fn sqrt(&self, s: &str) -> String;
    /// `base^exp`; `exp` is parenthesised unless a number or an atom when
    /// [`Style::exponent_prec`] is `Some` (delimited styles return `None`).
    fn power(&self, base: &str, exp: &str) -> String;
    fn exponent_prec(&self) -> Option<Prec>;
    fn call(&self, f: Fun, arg: &str) -> String;
    fn call2(&self, name: &str, a: &str, b: &str) -> String;
    fn cmp(&self, op: CmpOp) -> &'static str;
    fn and(&self) -> &'static str;
    fn or(&self) -> &'static str;
    fn not(&self, s: &str) -> String;
    /// The operator between added terms.
    fn plus(&self) -> &'static str {
        " + "
    }
    /// The operator between a term and one subtracted.
    fn minus(&self) -> &'static str {
        " - "
    }
    /// A leading minus sign.
    fn negative(&self) -> &'static str {
        "-"
    }
    /// A whole sum, from its terms and operators as written (MathML groups it).
    fn sum(&self, s: String) -> String {
        s
    }
    fn select(&self, c: &str, a: &str, b: &str) -> String;
}

struct Infix;

impl Style for Infix {
    fn number(&self, v: f64) -> String {
        format_number(v)
    }
    fn symbol(&self, name: &str) -> String {
        name.to_string()
    }
    fn paren(&self, s: &str) -> String {
        format!("({s})")
    }
    fn product(&self, factors: &[String]) -> String {
        factors.join("*")
    }
    fn fraction(&self, num: &str, den: &[String]) -> String {
        if den.len() == 1 {
            format!("{num}/{}", den[0])
        } else {
            format!("{num}/({})", den.join("*"))
        }
    }
    fn sqrt(&self, s: &str) -> String {
        format!("sqrt({s})")
    }
    fn power(&self, base: &str, exp: &str) -> String {
        format!("{base}^{exp}")
    }
    fn exponent_prec(&self) -> Option<Prec> {
        Some(Prec::Unary)
    }
    fn call(&self, f: Fun, arg: &str) -> String {
        format!("{}({arg})", f.name())
    }
    fn call2(&self, name: &str, a: &str, b: &str) -> String {
        format!("{name}({a}, {b})")
    }
    fn cmp(&self, op: CmpOp) -> &'static str {
        op.symbol()
    }
    fn and(&self) -> &'static str {
        "&&"
    }
    fn or(&self) -> &'static str {
        "||"
    }
    fn not(&self, s: &str) -> String {
        format!("!({s})")
    }
    fn select(&self, c: &str, a: &str, b: &str) -> String {
        format!("if({c}, {a}, {b})")
    }
}

struct Latex;

impl Style for Latex {
    fn number(&self, v: f64) -> String {
        let s = format_number(v);
        match s.split_once('e') {
            Some((m, e)) => format!("{m} \\cdot 10^{{{e}}}"),
            None => s,
        }
    }
    fn symbol(&self, name: &str) -> String {
        latex_name(name)
    }
    fn paren(&self, s: &str) -> String {
        format!("\\left({s}\\right)")
    }
    fn product(&self, factors: &[String]) -> String {
        factors.join(" \\, ")
    }
    fn fraction(&self, num: &str, den: &[String]) -> String {
        format!("\\frac{{{num}}}{{{}}}", den.join(" \\, "))
    }
    fn sqrt(&self, s: &str) -> String {
        format!("\\sqrt{{{s}}}")
    }
    fn power(&self, base: &str, exp: &str) -> String {
        format!("{base}^{{{exp}}}")
    }
    fn exponent_prec(&self) -> Option<Prec> {
        None
    }
    fn call(&self, f: Fun, arg: &str) -> String {
        match f {
            Fun::Abs => format!("\\left|{arg}\\right|"),
            Fun::Sign => format!("\\operatorname{{sign}}\\left({arg}\\right)"),
            _ => format!("\\{}\\left({arg}\\right)", f.name()),
        }
    }
    fn call2(&self, name: &str, a: &str, b: &str) -> String {
        format!("\\{name}\\left({a}, {b}\\right)")
    }
    fn cmp(&self, op: CmpOp) -> &'static str {
        match op {
            CmpOp::Lt => "<",
            CmpOp::Le => "\\le",
            CmpOp::Gt => ">",
            CmpOp::Ge => "\\ge",
            CmpOp::Eq => "=",
            CmpOp::Ne => "\\ne",
        }
    }
    fn and(&self) -> &'static str {
        "\\land"
    }
    fn or(&self) -> &'static str {
        "\\lor"
    }
    fn not(&self, s: &str) -> String {
        format!("\\lnot \\left({s}\\right)")
    }
    fn select(&self, c: &str, a: &str, b: &str) -> String {
        format!(
            "\\begin{{cases}} {a} & \\text{{if }} {c} \\\\ {b} & \\text{{otherwise}} \\end{{cases}}"
        )
    }
}

/// MathML presentation markup (MathML Core, as browsers render it).
struct MathMl;

/// Greek letters by name, for symbol names.
fn greek(name: &str) -> Option<char> {
    const LETTERS: [(&str, char); 34] = [
        ("alpha", 'α'),
        ("beta", 'β'),
        ("gamma", 'γ'),
        ("delta", 'δ'),
        ("epsilon", 'ε'),
        ("zeta", 'ζ'),
        ("eta", 'η'),
        ("theta", 'θ'),
        ("iota", 'ι'),
        ("kappa", 'κ'),
        ("lambda", 'λ'),
        ("mu", 'μ'),
        ("nu", 'ν'),
        ("xi", 'ξ'),
        ("pi", 'π'),
        ("rho", 'ρ'),
        ("sigma", 'σ'),
        ("tau", 'τ'),
        ("upsilon", 'υ'),
        ("phi", 'φ'),
        ("chi", 'χ'),
        ("psi", 'ψ'),
        ("omega", 'ω'),
        ("varphi", 'φ'),
        ("Gamma", 'Γ'),
        ("Delta", 'Δ'),
        ("Theta", 'Θ'),
        ("Lambda", 'Λ'),
        ("Xi", 'Ξ'),
        ("Pi", 'Π'),
        ("Sigma", 'Σ'),
        ("Phi", 'Φ'),
        ("Psi", 'Ψ'),
        ("Omega", 'Ω'),
    ];
    LETTERS.iter().find(|(n, _)| *n == name).map(|(_, c)| *c)
}

/// Text escaped for XML.
fn xml(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

impl Style for MathMl {
    fn number(&self, v: f64) -> String {
        let s = format_number(v);
        match s.split_once('e') {
            Some((m, e)) => {
                format!("<mrow><mn>{m}</mn><mo>·</mo><msup><mn>10</mn><mn>{e}</mn></msup></mrow>")
            }
            None => format!("<mn>{s}</mn>"),
        }
    }
    fn symbol(&self, name: &str) -> String {
        let mut stem = name;
        let mut accent = None;
        for (suffix, acc) in [("_dddot", "⃛"), ("_ddot", "¨"), ("_dot", "˙")] {
            if let Some(s) = name.strip_suffix(suffix) {
                stem = s;
                accent = Some(acc);
                break;
            }
        }
        let (base, sub) = match stem.split_once('_') {
            Some((b, s)) => (b, s.replace('_', ",")),
            None => {
                let cut = stem.trim_end_matches(|c: char| c.is_ascii_digit()).len();
                (&stem[..cut], stem[cut..].to_string())
            }
        };
        let base = if base.is_empty() { stem } else { base };
        let shown = match greek(base) {
            Some(c) => c.to_string(),
            None => xml(base),
        };
        let mut b = format!("<mi>{shown}</mi>");
        if let Some(acc) = accent {
            b = format!("<mover accent=\"true\">{b}<mo>{acc}</mo></mover>");
        }
        if sub.is_empty() {
            b
        } else {
            format!("<msub>{b}<mn>{}</mn></msub>", xml(&sub))
        }
    }
    fn paren(&self, s: &str) -> String {
        format!("<mrow><mo>(</mo>{s}<mo>)</mo></mrow>")
    }
    fn product(&self, factors: &[String]) -> String {
        format!("<mrow>{}</mrow>", factors.join("<mo>⋅</mo>"))
    }
    fn fraction(&self, num: &str, den: &[String]) -> String {
        format!(
            "<mfrac><mrow>{num}</mrow><mrow>{}</mrow></mfrac>",
            den.join("<mo>⋅</mo>")
        )
    }
    fn sqrt(&self, s: &str) -> String {
        format!("<msqrt>{s}</msqrt>")
    }
    fn power(&self, base: &str, exp: &str) -> String {
        format!("<msup><mrow>{base}</mrow><mrow>{exp}</mrow></msup>")
    }
    fn exponent_prec(&self) -> Option<Prec> {
        None
    }
    fn call(&self, f: Fun, arg: &str) -> String {
        match f {
            Fun::Abs => format!("<mrow><mo>|</mo>{arg}<mo>|</mo></mrow>"),
            _ => format!(
                "<mrow><mi>{}</mi><mo>&#x2061;</mo><mrow><mo>(</mo>{arg}<mo>)</mo></mrow></mrow>",
                f.name()
            ),
        }
    }
    fn call2(&self, name: &str, a: &str, b: &str) -> String {
        format!(
            "<mrow><mi>{name}</mi><mo>&#x2061;</mo><mrow><mo>(</mo>{a}<mo>,</mo>{b}<mo>)</mo></mrow></mrow>"
        )
    }
    fn cmp(&self, op: CmpOp) -> &'static str {
        match op {
            CmpOp::Lt => "<mo>&lt;</mo>",
            CmpOp::Le => "<mo>≤</mo>",
            CmpOp::Gt => "<mo>&gt;</mo>",
            CmpOp::Ge => "<mo>≥</mo>",
            CmpOp::Eq => "<mo>=</mo>",
            CmpOp::Ne => "<mo>≠</mo>",
        }
    }
    fn and(&self) -> &'static str {
        "<mo>∧</mo>"
    }
    fn or(&self) -> &'static str {
        "<mo>∨</mo>"
    }
    fn not(&self, s: &str) -> String {
        format!("<mrow><mo>¬</mo><mrow><mo>(</mo>{s}<mo>)</mo></mrow></mrow>")
    }
    fn select(&self, c: &str, a: &str, b: &str) -> String {
        format!(
            "<mrow><mo>{{</mo><mtable><mtr><mtd>{a}</mtd><mtd><mtext>if </mtext>{c}</mtd></mtr><mtr><mtd>{b}</mtd><mtd><mtext>otherwise</mtext></mtd></mtr></mtable></mrow>"
        )
    }
    fn plus(&self) -> &'static str {
        "<mo>+</mo>"
    }
    fn minus(&self) -> &'static str {
        "<mo>−</mo>"
    }
    fn negative(&self) -> &'static str {
        "<mo>−</mo>"
    }
    fn sum(&self, s: String) -> String {
        format!("<mrow>{s}</mrow>")
    }
}

struct Printer<'a> {
    a: &'a Arena,
    style: &'a dyn Style,
    /// Named subexpressions, printed as their names.
    names: HashMap<Id, String>,
    /// The named node whose definition is being printed (printed itself, not by name).
    defining: Option<Id>,
}

impl<'a> Printer<'a> {
    fn new(a: &'a Arena, style: &'a dyn Style) -> Self {
        Printer {
            a,
            style,
            names: HashMap::default(),
            defining: None,
        }
    }

    fn wrap(&self, id: Id, need: Prec) -> String {
        let (s, p) = self.expr(id);
        if p < need { self.style.paren(&s) } else { s }
    }

    /// Operand of `&&`/`||`: comparisons bare, nested logic in parentheses.
    fn cond(&self, id: Id) -> String {
        let (s, p) = self.expr(id);
        if p == Prec::Cmp || p == Prec::Atom {
            s
        } else {
            self.style.paren(&s)
        }
    }

    fn expr(&self, id: Id) -> (String, Prec) {
        let (a, st) = (self.a, self.style);
        if self.defining != Some(id)
            && let Some(name) = self.names.get(&id)
        {
            return (st.symbol(name), Prec::Atom);
        }
        match a.node(id) {
            Node::Num(n) => {
                let v = n.value();
                (st.number(v), if v < 0.0 { Prec::Unary } else { Prec::Atom })
            }
            Node::Sym(s) => (st.symbol(&a.symbol(*s).name), Prec::Atom),
            Node::Add(ops) => {
                let mut out = String::new();
                for (i, term) in sum_terms(a, ops).into_iter().enumerate() {
                    let (negative, text) = match term {
                        Term::Expr(t) => (false, self.wrap(t, Prec::Sum)),
                        Term::Negated(t) => {
                            let Node::Mul(f) = a.node(t) else {
                                unreachable!()
                            };
                            (true, self.product(product_parts(a, f), true).0)
                        }
                        Term::Number(v) => (v < 0.0, st.number(v.abs())),
                    };
                    match (i, negative) {
                        (0, false) => {}
                        (0, true) => out.push_str(st.negative()),
                        (_, false) => out.push_str(st.plus()),
                        (_, true) => out.push_str(st.minus()),
                    }
                    out.push_str(&text);
                }
                (st.sum(out), Prec::Sum)
            }
            Node::Mul(ops) => self.product(product_parts(a, ops), false),
            Node::Pow(b, e) => {
                let v = a.as_num(*e);
                if v == Some(0.5) {
                    return (st.sqrt(&self.expr(*b).0), Prec::Atom);
                }
                // A numeric base stays a power: `1/0^2` would fold differently when read.
                if let Some(v) = v
                    && v < 0.0
                    && a.as_num(*b).is_none()
                {
                    let parts = ProductParts {
                        negative: false,
                        coefficient: None,
                        num: Vec::new(),
                        den: vec![(*b, -v)],
                    };
                    return self.product(parts, false);
                }
                // A number exponent may carry its sign (`x^-2`); anything else that is not an
                // atom is parenthesised (`x^(-0.5*a)`, `x^(a + b)`).
                let exp = match st.exponent_prec() {
                    Some(_) if a.as_num(*e).is_some() => self.expr(*e).0,
                    Some(_) => self.wrap(*e, Prec::Atom),
                    None => self.expr(*e).0,
                };
                (st.power(&self.wrap(*b, Prec::Atom), &exp), Prec::Power)
            }
            Node::Fun(f, x) => (st.call(*f, &self.expr(*x).0), Prec::Atom),
            Node::Max(x, y) => (
                st.call2("max", &self.expr(*x).0, &self.expr(*y).0),
                Prec::Atom,
            ),
            Node::Min(x, y) => (
                st.call2("min", &self.expr(*x).0, &self.expr(*y).0),
                Prec::Atom,
            ),
            Node::Cmp(op, x, y) => (
                format!(
                    "{} {} {}",
                    self.wrap(*x, Prec::Sum),
                    st.cmp(*op),
                    self.wrap(*y, Prec::Sum)
                ),
                Prec::Cmp,
            ),
            Node::And(x, y) => (
                format!("{} {} {}", self.cond(*x), st.and(), self.cond(*y)),
                Prec::And,
            ),
            Node::Or(x, y) => (
                format!("{} {} {}", self.cond(*x), st.or(), self.cond(*y)),
                Prec::Or,
            ),
            Node::Not(x) => (st.not(&self.expr(*x).0), Prec::Atom),
            Node::If(c, x, y) => (
                st.select(&self.expr(*c).0, &self.expr(*x).0, &self.expr(*y).0),
                Prec::Atom,
            ),
        }
    }

    /// One denominator factor `base^e` (e > 0).
    fn den_factor(&self, b: Id, e: f64) -> String {
        if e == 1.0 {
            self.wrap(b, Prec::Power)
        } else if e == 0.5 {
            self.style.sqrt(&self.expr(b).0)
        } else {
            self.style
                .power(&self.wrap(b, Prec::Atom), &self.style.number(e))
        }
    }

    /// A product; with `magnitude` the sign is left out (the caller prints a minus).
    fn product(&self, p: ProductParts, magnitude: bool) -> (String, Prec) {
        let mut parts: Vec<String> = Vec::new();
        if let Some(k) = p.coefficient {
            parts.push(self.style.number(k));
        }
        for &f in &p.num {
            parts.push(self.wrap(f, Prec::Power));
        }
        let num = if parts.is_empty() {
            "1".to_string()
        } else {
            self.style.product(&parts)
        };
        let s = if p.den.is_empty() {
            num
        } else {
            let den: Vec<String> = p.den.iter().map(|&(b, e)| self.den_factor(b, e)).collect();
            self.style.fraction(&num, &den)
        };
        if p.negative && !magnitude {
            (format!("{}{s}", self.style.negative()), Prec::Unary)
        } else {
            (s, Prec::Product)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::arena::SymbolKind;
    use super::*;

    #[test]
    fn readable_infix() {
        let mut a = Arena::new();
        let x = a.declare("x", SymbolKind::Free).unwrap();
        let y = a.declare("y", SymbolKind::Free).unwrap();
        let (x, y) = (a.sym(x), a.sym(y));
        let two = a.num(2.0);
        let t = a.mul([two, x]);
        let e = a.sub(y, t);
        let s = infix(&a, e);
        assert!(s == "y - 2*x" || s == "-2*x + y", "{s}");
        let q = a.div(x, y);
        assert_eq!(infix(&a, q), "x/y");
        let sq = a.sqrt(x);
        assert_eq!(infix(&a, sq), "sqrt(x)");
    }

    #[test]
    fn latex_names() {
        assert_eq!(latex_name("theta1_dot"), "\\dot{\\theta}_{1}");
        assert_eq!(latex_name("m_3"), "m_{3}");
        assert_eq!(latex_name("x_0_ddot"), "\\ddot{x}_{0}");
        assert_eq!(latex_name("kg"), "\\mathit{kg}");
        assert_eq!(latex_name("alpha"), "\\alpha");
    }
}
