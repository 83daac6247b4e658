//! The hash-consed expression DAG and its canonical constructors.
//!
//! Every expression lives in an [`Arena`] and is named by an [`Id`]. Nodes are interned: building
//! the same canonical node twice returns the same `Id`, so structural equality is `Id` equality and
//! common subexpressions are shared by construction.
//!
//! The constructors keep every node in canonical form:
//! - sums and products are flattened and their operands sorted (by `Id`, which is deterministic
//!   because construction order is), with at most one numeric operand, stored first;
//! - like terms are collected (`2·x·y + 3·y·x → 5·x·y`) and so are powers (`x·x² → x³`);
//! - numeric subexpressions are folded when the result is finite;
//! - `x⁰ → 1`, `x¹ → x`, `(x^a)^n → x^(a·n)` for integer `n`, `(k·x·y)^n → kⁿ·xⁿ·yⁿ` for integer `n`.
//!
//! There is no subtraction or division node: `a − b` is `a + (−1)·b` and `a / b` is `a·b⁻¹`.
//! Square roots are powers with exponent ½. Boolean conditions (comparisons and their
//! combinations) are nodes too; a folded condition is the number 1 (true) or 0 (false).

use std::fmt;

use rustc_hash::FxHashMap as HashMap;

pub use super::node::{CmpOp, Fun, Id, Node, Num, Sym, Symbol, SymbolKind, sign};

/// Most expression nodes a model may grow to (beyond, evaluation and derivation stop with an
/// error naming the size, instead of exhausting memory).
pub const MAX_NODES: usize = 5_000_000;

/// The expression arena: interned nodes, the symbol table and the derivative memo.
#[derive(Default, Clone)]
pub struct Arena {
    nodes: Vec<Node>,
    /// The symbols each node depends on (see [`Dependencies`]), parallel to `nodes`.
    dependencies: Vec<Dependencies>,
    /// The nodes by content: ids, hashed and compared through `nodes` (no second copy).
    interned: hashbrown::HashTable<Id>,
    symbols: Vec<Symbol>,
    symbol_by_name: HashMap<String, Sym>,
    symbol_by_kind: HashMap<SymbolKind, Sym>,
    pub(crate) derivatives: HashMap<(Id, Sym), Id>,
    pub(crate) expanded: HashMap<Id, Id>,
    pub(crate) factored: HashMap<Id, Id>,
    /// Visit marks of [`Arena::topological`]: node i is seen in the current traversal when its
    /// mark equals the traversal's number. Kept between calls, so that a traversal of a small
    /// expression in a large arena costs its size, not the arena's (a flag per node, cleared
    /// each call, dominated the emission of large models).
    visits: std::cell::RefCell<Visits>,
}

/// See [`Arena::topological`].
#[derive(Default, Clone)]
struct Visits {
    traversal: u32,
    marks: Vec<u32>,
}

impl fmt::Debug for Arena {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Arena")
            .field("nodes", &self.nodes.len())
            .field("symbols", &self.symbols.len())
            .finish()
    }
}

/// The symbols an expression node depends on: one bit per symbol for the first
/// [`Dependencies::EXACT`] symbols of the arena, one bit for "some later symbol" (so a model
/// with more symbols stays correct, only less pruned).
#[derive(Clone, Copy, Default, PartialEq, Eq, Debug)]
pub(crate) struct Dependencies([u64; 5]);

impl Dependencies {
    /// Symbols tracked one by one.
    pub(crate) const EXACT: usize = 256;

    fn of(s: Sym) -> Dependencies {
        let mut d = Dependencies::default();
        let i = s.index().min(Self::EXACT);
        d.0[i / 64] |= 1 << (i % 64);
        d
    }

    fn union(self, other: Dependencies) -> Dependencies {
        let mut d = self;
        for (a, b) in d.0.iter_mut().zip(other.0) {
            *a |= b;
        }
        d
    }

    fn contains(&self, s: Sym) -> bool {
        let i = s.index().min(Self::EXACT);
        self.0[i / 64] & (1 << (i % 64)) != 0
    }
}

/// Error when a symbol name is declared twice with different meanings.
#[derive(Clone, PartialEq, Eq, Debug, thiserror::Error)]
#[error("the name `{name}` is used for two different quantities")]
pub struct NameClash {
    /// The clashing name.
    pub name: String,
}

impl Arena {
    /// An empty arena.
    pub fn new() -> Arena {
        Arena::default()
    }

    /// Number of nodes created so far.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// True when no node was created yet.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// The node behind an id.
    pub fn node(&self, id: Id) -> &Node {
        &self.nodes[id.index()]
    }

    /// The number behind an id, if it is a number node.
    pub fn as_num(&self, id: Id) -> Option<f64> {
        match self.node(id) {
            Node::Num(n) => Some(n.value()),
            _ => None,
        }
    }

    /// The symbol behind an id, if it is a symbol node.
    pub fn as_sym(&self, id: Id) -> Option<Sym> {
        match self.node(id) {
            Node::Sym(s) => Some(*s),
            _ => None,
        }
    }

    pub(crate) fn intern(&mut self, node: Node) -> Id {
        use std::hash::BuildHasher;
        let hasher = rustc_hash::FxBuildHasher;
        let hash = hasher.hash_one(&node);
        let nodes = &self.nodes;
        if let Some(&id) = self.interned.find(hash, |id| nodes[id.index()] == node) {
            return id;
        }
        let id = Id(u32::try_from(self.nodes.len()).expect("more than 2^32 expression nodes"));
        let deps = self.dependencies_of(&node);
        self.dependencies.push(deps);
        self.nodes.push(node);
        let nodes = &self.nodes;
        self.interned
            .insert_unique(hash, id, |id| hasher.hash_one(&nodes[id.index()]));
        id
    }

    /// The union of a new node's operands' dependencies (its symbol for a symbol node).
    fn dependencies_of(&self, node: &Node) -> Dependencies {
        let of = |id: &Id| self.dependencies[id.index()];
        match node {
            Node::Num(_) => Dependencies::default(),
            Node::Sym(s) => Dependencies::of(*s),
            Node::Add(ops) | Node::Mul(ops) => ops
                .iter()
                .fold(Dependencies::default(), |d, o| d.union(of(o))),
            Node::Pow(a, b)
            | Node::Max(a, b)
            | Node::Min(a, b)
            | Node::Cmp(_, a, b)
            | Node::And(a, b)
            | Node::Or(a, b) => of(a).union(of(b)),
            Node::Fun(_, a) | Node::Not(a) => of(a),
            Node::If(c, a, b) => of(c).union(of(a)).union(of(b)),
        }
    }

    /// Whether `id` may depend on `s` (exact for the first [`Dependencies::EXACT`] symbols,
    /// conservative beyond): the derivatives skip the subexpressions that do not.
    pub(crate) fn depends(&self, id: Id, s: Sym) -> bool {
        self.dependencies[id.index()].contains(s)
    }

    // ----- symbols -------------------------------------------------------------------------

    /// Declares (or finds) the symbol `name` with meaning `kind`.
    ///
    /// Declaring the same name with the same kind again returns the same symbol; a name or a
    /// kind already bound to something else is a [`NameClash`].
    pub fn declare(&mut self, name: &str, kind: SymbolKind) -> Result<Sym, NameClash> {
        let by_name = self.symbol_by_name.get(name).copied();
        let by_kind = (kind != SymbolKind::Free)
            .then(|| self.symbol_by_kind.get(&kind).copied())
            .flatten();
        match (by_name, by_kind) {
            (Some(a), Some(b)) if a == b => return Ok(a),
            (Some(a), None) if self.symbols[a.index()].kind == kind => return Ok(a),
            (None, None) => {}
            _ => {
                return Err(NameClash {
                    name: name.to_string(),
                });
            }
        }
        let sym = Sym(self.symbols.len() as u32);
        self.symbols.push(Symbol {
            name: name.to_string(),
            kind,
        });
        self.symbol_by_name.insert(name.to_string(), sym);
        if kind != SymbolKind::Free {
            self.symbol_by_kind.insert(kind, sym);
        }
        Ok(sym)
    }

    /// The symbol's name and meaning.
    pub fn symbol(&self, s: Sym) -> &Symbol {
        &self.symbols[s.index()]
    }

    /// All declared symbols, in declaration order.
    pub fn symbols(&self) -> impl Iterator<Item = (Sym, &Symbol)> {
        self.symbols
            .iter()
            .enumerate()
            .map(|(i, s)| (Sym(i as u32), s))
    }

    /// The symbol called `name`, if declared.
    pub fn symbol_named(&self, name: &str) -> Option<Sym> {
        self.symbol_by_name.get(name).copied()
    }

    /// The symbol with meaning `kind`, if declared.
    pub fn symbol_of_kind(&self, kind: SymbolKind) -> Option<Sym> {
        self.symbol_by_kind.get(&kind).copied()
    }

    /// The time derivative of a symbol, declared on demand (`x → x_dot → x_ddot → x_dddot`).
    /// Parameters and free symbols are constant: `None`.
    pub fn derivative_symbol(&mut self, s: Sym) -> Option<Sym> {
        let sym = self.symbol(s).clone();
        let next = match sym.kind {
            SymbolKind::Coord { index, order } => SymbolKind::Coord {
                index,
                order: order + 1,
            },
            SymbolKind::Input { index, order } => SymbolKind::Input {
                index,
                order: order + 1,
            },
            SymbolKind::Param(_)
            | SymbolKind::Time
            | SymbolKind::Multiplier(_)
            | SymbolKind::Free => return None,
        };
        if let Some(found) = self.symbol_of_kind(next) {
            return Some(found);
        }
        let name = derivative_name(&sym.name);
        Some(self.declare(&name, next).unwrap_or_else(|_| {
            // The derived name is taken by another quantity: disambiguate deterministically.
            let alt = format!("{name}_{}", self.symbols.len());
            self.declare(&alt, next).expect("fresh name")
        }))
    }

    /// Node of a symbol.
    pub fn sym(&mut self, s: Sym) -> Id {
        self.intern(Node::Sym(s))
    }

    // ----- numbers -------------------------------------------------------------------------

    /// A number node.
    pub fn num(&mut self, v: f64) -> Id {
        self.intern(Node::Num(Num::new(v)))
    }

    /// The number 0.
    pub fn zero(&mut self) -> Id {
        self.num(0.0)
    }

    /// The number 1.
    pub fn one(&mut self) -> Id {
        self.num(1.0)
    }

    /// True when `id` is the number `v`.
    pub fn is_num(&self, id: Id, v: f64) -> bool {
        self.as_num(id) == Some(v)
    }

    // ----- arithmetic ----------------------------------------------------------------------

    /// `a + b`.
    pub fn add2(&mut self, a: Id, b: Id) -> Id {
        self.add([a, b])
    }

    /// `a − b`.
    pub fn sub(&mut self, a: Id, b: Id) -> Id {
        let nb = self.neg(b);
        self.add([a, nb])
    }

    /// `a · b`.
    pub fn mul2(&mut self, a: Id, b: Id) -> Id {
        self.mul([a, b])
    }

    /// `a / b`.
    pub fn div(&mut self, a: Id, b: Id) -> Id {
        let m1 = self.num(-1.0);
        let rb = self.pow(b, m1);
        self.mul([a, rb])
    }

    /// `−a`.
    pub fn neg(&mut self, a: Id) -> Id {
        let m1 = self.num(-1.0);
        self.mul([m1, a])
    }

    /// `√a`.
    pub fn sqrt(&mut self, a: Id) -> Id {
        let half = self.num(0.5);
        self.pow(a, half)
    }

    /// `a` raised to the integer `n`.
    pub fn powi(&mut self, a: Id, n: i32) -> Id {
        let e = self.num(f64::from(n));
        self.pow(a, e)
    }

    /// Splits a term into its numeric coefficient and the rest (`3·x·y → (3, x·y)`).
    fn split_coefficient(&mut self, term: Id) -> (f64, Id) {
        if let Node::Mul(ops) = self.node(term)
            && let Some(k) = self.as_num(ops[0])
        {
            let rest: Vec<Id> = ops[1..].to_vec();
            let rest = if rest.len() == 1 {
                rest[0]
            } else {
                self.intern(Node::Mul(rest.into_boxed_slice()))
            };
            return (k, rest);
        }
        (1.0, term)
    }

    /// Canonical sum of `terms`.
    pub fn add(&mut self, terms: impl IntoIterator<Item = Id>) -> Id {
        let mut flat = Vec::new();
        for t in terms {
            match self.node(t) {
                Node::Add(ops) => flat.extend_from_slice(ops),
                _ => flat.push(t),
            }
        }
        let mut constant = 0.0;
        // (rest, coefficient) of each term, then merged by rest: a stable sort keeps the terms
        // of one rest in their order, so their coefficients add up as written (no map per
        // call; most sums are short).
        let mut terms: Vec<(Id, f64)> = Vec::with_capacity(flat.len());
        for t in flat {
            if let Some(v) = self.as_num(t) {
                constant += v;
                continue;
            }
            let (k, rest) = self.split_coefficient(t);
            terms.push((rest, k));
        }
        terms.sort_by_key(|&(rest, _)| rest);
        let mut collected: Vec<(Id, f64)> = Vec::with_capacity(terms.len());
        for (rest, k) in terms {
            match collected.last_mut() {
                Some((last, sum)) if *last == rest => *sum += k,
                _ => collected.push((rest, k)),
            }
        }
        let mut ops: Vec<Id> = Vec::with_capacity(collected.len() + 1);
        for (rest, k) in collected {
            if k == 0.0 {
                continue;
            }
            ops.push(if k == 1.0 {
                rest
            } else {
                let kn = self.num(k);
                self.mul([kn, rest])
            });
        }
        ops.sort_unstable();
        if ops.is_empty() {
            return self.num(constant);
        }
        if constant != 0.0 {
            let c = self.num(constant);
            ops.insert(0, c);
        }
        if ops.len() == 1 {
            return ops[0];
        }
        self.intern(Node::Add(ops.into_boxed_slice()))
    }

    /// Canonical product of `factors`.
    pub fn mul(&mut self, factors: impl IntoIterator<Item = Id>) -> Id {
        let mut flat = Vec::new();
        for f in factors {
            match self.node(f) {
                Node::Mul(ops) => flat.extend_from_slice(ops),
                _ => flat.push(f),
            }
        }
        let mut coefficient = 1.0;
        // (base, exponent) of each factor, then merged by base (a stable sort, as in `add`).
        let mut powers: Vec<(Id, Id)> = Vec::with_capacity(flat.len());
        for f in flat {
            if let Some(v) = self.as_num(f) {
                coefficient *= v;
                continue;
            }
            let (base, exponent) = match self.node(f) {
                Node::Pow(b, e) => (*b, *e),
                _ => (f, self.one()),
            };
            powers.push((base, exponent));
        }
        if coefficient == 0.0 {
            return self.zero();
        }
        powers.sort_by_key(|&(base, _)| base);
        let mut ops: Vec<Id> = Vec::with_capacity(powers.len() + 1);
        let mut reflatten = false;
        for run in powers.chunk_by(|a, b| a.0 == b.0) {
            let base = run[0].0;
            let e = match run {
                [(_, e)] => *e,
                _ => self.add(run.iter().map(|&(_, e)| e).collect::<Vec<Id>>()),
            };
            let f = self.pow(base, e);
            match self.node(f) {
                Node::Num(n) => coefficient *= n.value(),
                Node::Mul(_) => {
                    reflatten = true;
                    ops.push(f);
                }
                _ => ops.push(f),
            }
        }
        if reflatten {
            let k = self.num(coefficient);
            ops.push(k);
            return self.mul(ops);
        }
        if coefficient == 0.0 {
            return self.zero();
        }
        ops.sort_unstable();
        if ops.is_empty() {
            return self.num(coefficient);
        }
        if coefficient != 1.0 {
            let k = self.num(coefficient);
            ops.insert(0, k);
        }
        if ops.len() == 1 {
            return ops[0];
        }
        self.intern(Node::Mul(ops.into_boxed_slice()))
    }

    /// Canonical power `base ^ exponent`.
    pub fn pow(&mut self, base: Id, exponent: Id) -> Id {
        let e = self.as_num(exponent);
        if e == Some(0.0) {
            return self.one();
        }
        if e == Some(1.0) {
            return base;
        }
        let integer_e = e.filter(|v| v.fract() == 0.0 && v.abs() <= f64::from(i32::MAX));
        if let (Some(b), Some(e)) = (self.as_num(base), e) {
            let v = if let Some(n) = integer_e {
                b.powi(n as i32)
            } else {
                b.powf(e)
            };
            if v.is_finite() {
                return self.num(v);
            }
        }
        if self.is_num(base, 1.0) {
            return self.one();
        }
        if let Some(n) = integer_e {
            match self.node(base).clone() {
                Node::Pow(b, inner) => {
                    let ne = self.num(n);
                    let product = self.mul([inner, ne]);
                    return self.pow(b, product);
                }
                Node::Mul(ops) => {
                    let powered: Vec<Id> = ops.iter().map(|&f| self.pow(f, exponent)).collect();
                    return self.mul(powered);
                }
                _ => {}
            }
        }
        self.intern(Node::Pow(base, exponent))
    }

    // ----- functions -----------------------------------------------------------------------

    /// `f(x)`, folded when `x` is a number and the result finite.
    pub fn fun(&mut self, f: Fun, x: Id) -> Id {
        if let Some(v) = self.as_num(x) {
            let r = f.apply(v);
            if r.is_finite() {
                return self.num(r);
            }
        }
        match (f, self.node(x).clone()) {
            // |x| and sign(x) of |y| simplify; abs(abs(y)) = abs(y).
            (Fun::Abs, Node::Fun(Fun::Abs, _)) => x,
            _ => self.intern(Node::Fun(f, x)),
        }
    }

    /// `sin x`.
    pub fn sin(&mut self, x: Id) -> Id {
        self.fun(Fun::Sin, x)
    }

    /// `cos x`.
    pub fn cos(&mut self, x: Id) -> Id {
        self.fun(Fun::Cos, x)
    }

    /// `max(a, b)`.
    pub fn max(&mut self, a: Id, b: Id) -> Id {
        if a == b {
            return a;
        }
        if let (Some(x), Some(y)) = (self.as_num(a), self.as_num(b)) {
            return self.num(x.max(y));
        }
        let (a, b) = if a < b { (a, b) } else { (b, a) };
        self.intern(Node::Max(a, b))
    }

    /// `min(a, b)`.
    pub fn min(&mut self, a: Id, b: Id) -> Id {
        if a == b {
            return a;
        }
        if let (Some(x), Some(y)) = (self.as_num(a), self.as_num(b)) {
            return self.num(x.min(y));
        }
        let (a, b) = if a < b { (a, b) } else { (b, a) };
        self.intern(Node::Min(a, b))
    }

    // ----- conditions ----------------------------------------------------------------------

    /// The condition `a op b`, folded to 1 or 0 when both sides are numbers.
    pub fn cmp(&mut self, op: CmpOp, a: Id, b: Id) -> Id {
        if let (Some(x), Some(y)) = (self.as_num(a), self.as_num(b)) {
            return self.boolean(op.apply(x, y));
        }
        if a == b {
            match op {
                CmpOp::Le | CmpOp::Ge | CmpOp::Eq => return self.boolean(true),
                CmpOp::Lt | CmpOp::Gt | CmpOp::Ne => return self.boolean(false),
            }
        }
        self.intern(Node::Cmp(op, a, b))
    }

    /// The folded condition: 1 for true, 0 for false.
    pub fn boolean(&mut self, b: bool) -> Id {
        self.num(if b { 1.0 } else { 0.0 })
    }

    /// `a && b`.
    pub fn and(&mut self, a: Id, b: Id) -> Id {
        match (self.as_num(a), self.as_num(b)) {
            (Some(0.0), _) => self.boolean(false),
            (_, Some(0.0)) => self.boolean(false),
            (Some(_), _) => b,
            (_, Some(_)) => a,
            _ if a == b => a,
            _ => self.intern(Node::And(a, b)),
        }
    }

    /// `a || b`.
    pub fn or(&mut self, a: Id, b: Id) -> Id {
        match (self.as_num(a), self.as_num(b)) {
            (Some(x), _) if x != 0.0 => self.boolean(true),
            (_, Some(y)) if y != 0.0 => self.boolean(true),
            (Some(_), _) => b,
            (_, Some(_)) => a,
            _ if a == b => a,
            _ => self.intern(Node::Or(a, b)),
        }
    }

    /// `!a`.
    pub fn not(&mut self, a: Id) -> Id {
        if let Some(x) = self.as_num(a) {
            return self.boolean(x == 0.0);
        }
        if let Node::Not(inner) = self.node(a) {
            return *inner;
        }
        self.intern(Node::Not(a))
    }

    /// `if cond { then } else { otherwise }`, folded when the condition is known or both
    /// branches are the same.
    pub fn if_then_else(&mut self, cond: Id, then: Id, otherwise: Id) -> Id {
        if let Some(c) = self.as_num(cond) {
            return if c != 0.0 { then } else { otherwise };
        }
        if then == otherwise {
            return then;
        }
        self.intern(Node::If(cond, then, otherwise))
    }

    // ----- inspection ----------------------------------------------------------------------

    /// Ids of all nodes reachable from `roots`, operands before users, each once.
    pub fn topological(&self, roots: &[Id]) -> Vec<Id> {
        let mut visits = self.visits.borrow_mut();
        let Visits { traversal, marks } = &mut *visits;
        *traversal = traversal.wrapping_add(1);
        if *traversal == 0 {
            marks.fill(0);
            *traversal = 1;
        }
        let now = *traversal;
        marks.resize(self.nodes.len(), 0);
        let mut order = Vec::new();
        let mut stack: Vec<(Id, bool)> = roots.iter().rev().map(|&r| (r, false)).collect();
        while let Some((id, expanded)) = stack.pop() {
            if expanded {
                order.push(id);
                continue;
            }
            if marks[id.index()] == now {
                continue;
            }
            marks[id.index()] = now;
            stack.push((id, true));
            let children = self.children(id);
            for &c in children.iter().rev() {
                if marks[c.index()] != now {
                    stack.push((c, false));
                }
            }
        }
        order
    }

    /// Operands of a node, in order.
    pub fn children(&self, id: Id) -> Vec<Id> {
        match self.node(id) {
            Node::Num(_) | Node::Sym(_) => Vec::new(),
            Node::Add(ops) | Node::Mul(ops) => ops.to_vec(),
            Node::Pow(a, b)
            | Node::Max(a, b)
            | Node::Min(a, b)
            | Node::Cmp(_, a, b)
            | Node::And(a, b)
            | Node::Or(a, b) => vec![*a, *b],
            Node::Fun(_, a) | Node::Not(a) => vec![*a],
            Node::If(c, a, b) => vec![*c, *a, *b],
        }
    }

    /// Symbols that occur in `roots`, sorted.
    pub fn free_symbols(&self, roots: &[Id]) -> Vec<Sym> {
        let mut syms: Vec<Sym> = self
            .topological(roots)
            .into_iter()
            .filter_map(|id| self.as_sym(id))
            .collect();
        syms.sort_unstable();
        syms
    }

    /// True when `root` contains a symbol for which `pred` holds.
    pub fn depends_on(&self, root: Id, pred: impl Fn(&Symbol) -> bool) -> bool {
        self.free_symbols(&[root])
            .into_iter()
            .any(|s| pred(self.symbol(s)))
    }

    /// Number of distinct nodes reachable from `roots`.
    pub fn dag_size(&self, roots: &[Id]) -> usize {
        self.topological(roots).len()
    }

    /// Distinct nodes reachable from `roots` plus their operands: the size of the DAG's
    /// text when every node is written once (an n-ary sum counts its n operands).
    pub fn dag_weight(&self, roots: &[Id]) -> usize {
        self.topological(roots)
            .into_iter()
            .map(|id| 1 + self.children(id).len())
            .sum()
    }

    /// Direct evaluation of `root`, with `value` giving each symbol's value.
    ///
    /// Conditions evaluate to 1 or 0. Shared nodes are evaluated once.
    pub fn eval(&self, root: Id, value: &dyn Fn(Sym) -> f64) -> f64 {
        let order = self.topological(&[root]);
        let mut memo: HashMap<Id, f64> =
            HashMap::with_capacity_and_hasher(order.len(), Default::default());
        for id in order {
            let v = self.eval_node(id, &memo, value);
            memo.insert(id, v);
        }
        memo[&root]
    }

    fn eval_node(&self, id: Id, memo: &HashMap<Id, f64>, value: &dyn Fn(Sym) -> f64) -> f64 {
        let get = |i: &Id| memo[i];
        let truth = |b: bool| if b { 1.0 } else { 0.0 };
        match self.node(id) {
            Node::Num(n) => n.value(),
            Node::Sym(s) => value(*s),
            Node::Add(ops) => ops.iter().map(get).sum(),
            Node::Mul(ops) => ops.iter().map(get).product(),
            Node::Pow(b, e) => pow_value(get(b), get(e)),
            Node::Fun(f, x) => f.apply(get(x)),
            Node::Max(a, b) => get(a).max(get(b)),
            Node::Min(a, b) => get(a).min(get(b)),
            Node::Cmp(op, a, b) => truth(op.apply(get(a), get(b))),
            Node::And(a, b) => truth(get(a) != 0.0 && get(b) != 0.0),
            Node::Or(a, b) => truth(get(a) != 0.0 || get(b) != 0.0),
            Node::Not(a) => truth(get(a) == 0.0),
            Node::If(c, a, b) => {
                if get(c) != 0.0 {
                    get(a)
                } else {
                    get(b)
                }
            }
        }
    }
}

/// `b^e` with the same special cases as generated code: integer exponents use `powi`,
/// ½ uses `sqrt`.
pub fn pow_value(b: f64, e: f64) -> f64 {
    if e == 0.5 {
        b.sqrt()
    } else if e.fract() == 0.0 && e.abs() <= f64::from(i32::MAX) {
        b.powi(e as i32)
    } else {
        b.powf(e)
    }
}

/// `x → x_dot`, `x_dot → x_ddot`, `x_ddot → x_dddot`.
fn derivative_name(name: &str) -> String {
    for (suffix, next) in [
        ("_dddot", "_ddddot"),
        ("_ddot", "_dddot"),
        ("_dot", "_ddot"),
    ] {
        if let Some(stem) = name.strip_suffix(suffix) {
            return format!("{stem}{next}");
        }
    }
    format!("{name}_dot")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn xy(a: &mut Arena) -> (Id, Id) {
        let x = a.declare("x", SymbolKind::Free).unwrap();
        let y = a.declare("y", SymbolKind::Free).unwrap();
        (a.sym(x), a.sym(y))
    }

    #[test]
    fn like_terms_and_powers_collect() {
        let mut a = Arena::new();
        let (x, y) = xy(&mut a);
        let two = a.num(2.0);
        let three = a.num(3.0);
        let t1 = a.mul([two, x, y]);
        let t2 = a.mul([three, y, x]);
        let sum = a.add([t1, t2]);
        let five = a.num(5.0);
        assert_eq!(sum, a.mul([five, x, y]));
        let x2 = a.powi(x, 2);
        let x3 = a.mul([x, x2]);
        assert_eq!(x3, a.powi(x, 3));
        let d = a.sub(x, x);
        assert!(a.is_num(d, 0.0));
        let q = a.div(x, x);
        assert!(a.is_num(q, 1.0));
    }

    #[test]
    fn order_does_not_matter() {
        let mut a = Arena::new();
        let (x, y) = xy(&mut a);
        let s1 = a.add([x, y]);
        let s2 = a.add([y, x]);
        assert_eq!(s1, s2);
        let p1 = a.mul([s1, x]);
        let p2 = a.mul([x, s2]);
        assert_eq!(p1, p2);
    }

    #[test]
    fn powers_of_products_distribute_for_integer_exponents() {
        let mut a = Arena::new();
        let (x, y) = xy(&mut a);
        let two = a.num(2.0);
        let p = a.mul([two, x, y]);
        let sq = a.powi(p, 2);
        let four = a.num(4.0);
        let x2 = a.powi(x, 2);
        let y2 = a.powi(y, 2);
        assert_eq!(sq, a.mul([four, x2, y2]));
        let r = a.sqrt(x2);
        assert!(
            matches!(a.node(r), Node::Pow(..)),
            "sqrt(x^2) is |x|, not x"
        );
    }

    #[test]
    fn folding_keeps_non_finite_results_symbolic() {
        let mut a = Arena::new();
        let zero = a.zero();
        let inv = a.pow(zero, zero);
        assert!(a.is_num(inv, 1.0), "0^0 is 1 as in powi");
        let m1 = a.num(-1.0);
        let r = a.pow(zero, m1);
        assert!(matches!(a.node(r), Node::Pow(..)));
        let ln = a.fun(Fun::Ln, m1);
        assert!(matches!(a.node(ln), Node::Fun(..)));
    }

    #[test]
    fn conditions_fold() {
        let mut a = Arena::new();
        let (x, y) = xy(&mut a);
        let one = a.one();
        let two = a.num(2.0);
        let c = a.cmp(CmpOp::Lt, one, two);
        assert_eq!(a.if_then_else(c, x, y), x);
        let c = a.cmp(CmpOp::Lt, x, y);
        let n = a.not(c);
        assert_eq!(a.not(n), c);
        assert_eq!(a.if_then_else(c, x, x), x);
    }

    #[test]
    fn names_clash() {
        let mut a = Arena::new();
        a.declare("m", SymbolKind::Param(0)).unwrap();
        assert!(a.declare("m", SymbolKind::Param(1)).is_err());
        assert!(a.declare("k", SymbolKind::Param(0)).is_err());
        assert!(a.declare("m", SymbolKind::Param(0)).is_ok());
    }

    #[test]
    fn derivative_symbols_are_named() {
        let mut a = Arena::new();
        let q = a
            .declare("theta", SymbolKind::Coord { index: 0, order: 0 })
            .unwrap();
        let qd = a.derivative_symbol(q).unwrap();
        let qdd = a.derivative_symbol(qd).unwrap();
        assert_eq!(a.symbol(qd).name, "theta_dot");
        assert_eq!(a.symbol(qdd).name, "theta_ddot");
        let m = a.declare("m", SymbolKind::Param(0)).unwrap();
        assert_eq!(a.derivative_symbol(m), None);
    }
}
