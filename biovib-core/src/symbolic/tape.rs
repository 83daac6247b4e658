//! Common-subexpression elimination into a straight-line tape, and its interpreter.
//!
//! A [`Tape`] is the lowered form of a set of outputs: one instruction per distinct
//! subexpression (the DAG is hash-consed, so sharing across all outputs is already maximal),
//! in dependency order, with the n-ary canonical sums and products turned into binary
//! operations, negative coefficients into subtractions and negative powers into divisions.
//! The macro's code emitter, the interpreter below and the operation counts all read the same
//! tape, so what is tested is what is emitted.

use rustc_hash::FxHashMap as HashMap;

use super::arena::{Arena, CmpOp, Fun, Id, Node, Sym};

/// Index of an instruction's result in a tape.
pub type Slot = usize;

/// One tape instruction; operands are earlier slots.
#[derive(Clone, Copy, PartialEq, Debug)]
pub enum Op {
    /// A constant.
    Const(f64),
    /// The value of a symbol.
    Load(Sym),
    /// `a + b`.
    Add(Slot, Slot),
    /// `a − b`.
    Sub(Slot, Slot),
    /// `a · b`.
    Mul(Slot, Slot),
    /// `a / b`.
    Div(Slot, Slot),
    /// `−a`.
    Neg(Slot),
    /// Integer power, `|n| ≥ 3` (squares are `Mul`, reciprocals `Div`).
    Powi(Slot, i32),
    /// Real power.
    Powf(Slot, Slot),
    /// Square root.
    Sqrt(Slot),
    /// A unary function (emitted code pairs `Sin` and `Cos` of one operand into `sin_cos`).
    Fun(Fun, Slot),
    /// Larger of two.
    Max(Slot, Slot),
    /// Smaller of two.
    Min(Slot, Slot),
    /// 1 when the comparison holds, else 0.
    Cmp(CmpOp, Slot, Slot),
    /// Both hold.
    And(Slot, Slot),
    /// Either holds.
    Or(Slot, Slot),
    /// Negation.
    Not(Slot),
    /// `if c != 0 { a } else { b }`; both operands are computed (branch-free).
    Select(Slot, Slot, Slot),
}

impl Op {
    /// True for arithmetic work (everything except constants and loads).
    pub fn is_work(&self) -> bool {
        !matches!(self, Op::Const(_) | Op::Load(_))
    }

    /// Operand slots.
    pub fn operands(&self) -> Vec<Slot> {
        match *self {
            Op::Const(_) | Op::Load(_) => vec![],
            Op::Neg(a) | Op::Powi(a, _) | Op::Sqrt(a) | Op::Fun(_, a) | Op::Not(a) => vec![a],
            Op::Add(a, b)
            | Op::Sub(a, b)
            | Op::Mul(a, b)
            | Op::Div(a, b)
            | Op::Powf(a, b)
            | Op::Max(a, b)
            | Op::Min(a, b)
            | Op::Cmp(_, a, b)
            | Op::And(a, b)
            | Op::Or(a, b) => vec![a, b],
            Op::Select(c, a, b) => vec![c, a, b],
        }
    }
}

impl Op {
    /// The instruction's value, its operands read by `r` and its load by `value`. Sines and
    /// cosines are the generated code's (`lanes::sin_cos`), so that a tape run here gives what
    /// the emitted Rust gives.
    #[inline(always)]
    pub fn value(&self, r: &impl Fn(Slot) -> f64, value: &dyn Fn(Sym) -> f64) -> f64 {
        let truth = |b: bool| if b { 1.0 } else { 0.0 };
        match *self {
            Op::Const(c) => c,
            Op::Load(s) => value(s),
            Op::Add(a, b) => r(a) + r(b),
            Op::Sub(a, b) => r(a) - r(b),
            Op::Mul(a, b) => r(a) * r(b),
            Op::Div(a, b) => r(a) / r(b),
            Op::Neg(a) => -r(a),
            Op::Powi(a, n) => r(a).powi(n),
            Op::Powf(a, b) => r(a).powf(r(b)),
            Op::Sqrt(a) => r(a).sqrt(),
            Op::Fun(Fun::Sin, a) => crate::lanes::sin_cos(r(a)).0,
            Op::Fun(Fun::Cos, a) => crate::lanes::sin_cos(r(a)).1,
            Op::Fun(f, a) => f.apply(r(a)),
            Op::Max(a, b) => r(a).max(r(b)),
            Op::Min(a, b) => r(a).min(r(b)),
            Op::Cmp(c, a, b) => truth(c.apply(r(a), r(b))),
            Op::And(a, b) => truth(r(a) != 0.0 && r(b) != 0.0),
            Op::Or(a, b) => truth(r(a) != 0.0 || r(b) != 0.0),
            Op::Not(a) => truth(r(a) == 0.0),
            Op::Select(c, a, b) => {
                if r(c) != 0.0 {
                    r(a)
                } else {
                    r(b)
                }
            }
        }
    }
}

impl Op {
    /// The instruction with each operand `a` replaced by `f(a)`, `f` called once per operand
    /// in order (it may add instructions to a tape being built).
    pub fn with_operands(&self, mut f: impl FnMut(Slot) -> Slot) -> Op {
        let mapped: Vec<(Slot, Slot)> = self.operands().into_iter().map(|a| (a, f(a))).collect();
        self.map_slots(|a| {
            mapped
                .iter()
                .find(|(old, _)| *old == a)
                .map(|(_, n)| *n)
                .expect("every operand mapped")
        })
    }

    /// The same instruction with each operand slot mapped by `f`.
    pub fn map_slots(self, f: impl Fn(Slot) -> Slot) -> Op {
        match self {
            Op::Const(_) | Op::Load(_) => self,
            Op::Add(a, b) => Op::Add(f(a), f(b)),
            Op::Sub(a, b) => Op::Sub(f(a), f(b)),
            Op::Mul(a, b) => Op::Mul(f(a), f(b)),
            Op::Div(a, b) => Op::Div(f(a), f(b)),
            Op::Neg(a) => Op::Neg(f(a)),
            Op::Powi(a, n) => Op::Powi(f(a), n),
            Op::Powf(a, b) => Op::Powf(f(a), f(b)),
            Op::Sqrt(a) => Op::Sqrt(f(a)),
            Op::Fun(g, a) => Op::Fun(g, f(a)),
            Op::Max(a, b) => Op::Max(f(a), f(b)),
            Op::Min(a, b) => Op::Min(f(a), f(b)),
            Op::Cmp(c, a, b) => Op::Cmp(c, f(a), f(b)),
            Op::And(a, b) => Op::And(f(a), f(b)),
            Op::Or(a, b) => Op::Or(f(a), f(b)),
            Op::Not(a) => Op::Not(f(a)),
            Op::Select(c, a, b) => Op::Select(f(c), f(a), f(b)),
        }
    }
}

/// A tape's instructions and outputs, borrowed: a [`Tape`]'s ([`Tape::view`]), or static data
/// in generated code (a model's tapes for its linearisation at run time).
#[derive(Clone, Copy, PartialEq, Debug)]
pub struct TapeRef<'a> {
    /// Instructions in execution order; instruction `i` writes slot `i`.
    pub ops: &'a [Op],
    /// Slot of each output.
    pub outputs: &'a [Slot],
}

/// Straight-line program computing a set of outputs.
#[derive(Clone, PartialEq, Debug, Default)]
pub struct Tape {
    /// Instructions in execution order; instruction `i` writes slot `i`.
    pub ops: Vec<Op>,
    /// Slot of each output, in the order the outputs were given.
    pub outputs: Vec<Slot>,
}

/// Operation counts of a tape.
#[derive(Clone, Copy, PartialEq, Eq, Debug, Default)]
pub struct OpCounts {
    /// Additions, subtractions and negations.
    pub add: usize,
    /// Multiplications.
    pub mul: usize,
    /// Divisions.
    pub div: usize,
    /// Distinct sine/cosine arguments (one `sin_cos` each in emitted code) plus other
    /// transcendental functions and powers.
    pub transcendental: usize,
    /// Comparisons, logic and selects.
    pub branch: usize,
    /// All instructions that do work.
    pub total: usize,
}

impl Tape {
    /// Lowers `outputs` into a tape, their sums factored first (see [`Arena::horner`]). New
    /// helper nodes (e.g. `|k|·x` for a term `k·x` with `k < 0`) are created in `arena`.
    pub fn build(arena: &mut Arena, outputs: &[Id]) -> Tape {
        let factored: Vec<Id> = outputs.iter().map(|&o| arena.horner(o)).collect();
        Tape::build_unfactored(arena, &factored)
    }

    /// Lowers `outputs` as they are.
    pub fn build_unfactored(arena: &mut Arena, outputs: &[Id]) -> Tape {
        let mut lowering = Lowering::default();
        let slots: Vec<Slot> = outputs.iter().map(|&o| lowering.lower(arena, o)).collect();
        lowering.tape.outputs = slots;
        lowering.tape.with_scalings_folded().compact()
    }

    /// The tape with its multiplications by positive powers of two carried along as a scale of
    /// each slot instead of computed, and applied only where a value must be whole: at a
    /// function, a comparison or an output, or where two terms of different scales meet.
    /// Lagrange's equations are full of them — `½ m (2 a − 2 b)` from the derivative of a
    /// square inside `½ m v²` — and the folded tape computes `m (a − b)`.
    ///
    /// The values are the same to the bit, zeros' signs included: scaling by a positive power
    /// of two is exact and commutes with the rounding of sums, differences, products and
    /// quotients — except where an intermediate value overflows or falls below the normal range
    /// in one form and not in the other, far from any physical quantity. Scales are kept
    /// within 2^±64.
    fn with_scalings_folded(self) -> Tape {
        /// The constant, if it is a positive power of two (normal).
        fn power_of_two(c: f64) -> Option<f64> {
            (c.is_normal() && c > 0.0 && c.to_bits() & ((1u64 << 52) - 1) == 0).then_some(c)
        }
        const LIMIT: f64 = 18446744073709551616.0; // 2^64
        let mut l = Lowering::default();
        // Each old slot's value as `scale · value(new slot)`.
        let mut scaled: Vec<(Slot, f64)> = Vec::with_capacity(self.ops.len());
        let whole = |l: &mut Lowering, (slot, scale): (Slot, f64)| -> Slot {
            if scale == 1.0 {
                slot
            } else {
                let c = l.constant(scale);
                l.push(Op::Mul(slot, c))
            }
        };
        let constant_of = |l: &Lowering, slot: Slot| match l.tape.ops[slot] {
            Op::Const(c) => power_of_two(c),
            _ => None,
        };
        let in_range = |scale: f64| (1.0 / LIMIT..=LIMIT).contains(&scale.abs());
        for op in &self.ops {
            // The same binary operation on other operands.
            let same = |p: Slot, q: Slot| match op {
                Op::Mul(..) => Op::Mul(p, q),
                Op::Div(..) => Op::Div(p, q),
                Op::Add(..) => Op::Add(p, q),
                _ => Op::Sub(p, q),
            };
            let next = match *op {
                Op::Const(c) => (l.constant(c), 1.0),
                Op::Load(s) => (l.push(Op::Load(s)), 1.0),
                Op::Neg(a) => (l.push(Op::Neg(scaled[a].0)), scaled[a].1),
                Op::Mul(a, b) | Op::Div(a, b) => {
                    let (x, y) = (scaled[a], scaled[b]);
                    let divide = matches!(op, Op::Div(..));
                    let combine = |p: f64, q: f64| if divide { p / q } else { p * q };
                    let as_scale = |slot: Slot, scale: f64| {
                        constant_of(&l, slot)
                            .map(|c| c * scale)
                            .filter(|&c| in_range(c))
                    };
                    match (as_scale(x.0, x.1), as_scale(y.0, y.1)) {
                        (_, Some(c)) if in_range(combine(x.1, c)) => (x.0, combine(x.1, c)),
                        (Some(c), _) if !divide && in_range(c * y.1) => (y.0, c * y.1),
                        _ if in_range(combine(x.1, y.1)) => {
                            (l.push(same(x.0, y.0)), combine(x.1, y.1))
                        }
                        _ => {
                            let (xs, ys) = (whole(&mut l, x), whole(&mut l, y));
                            (l.push(same(xs, ys)), 1.0)
                        }
                    }
                }
                Op::Add(a, b) | Op::Sub(a, b) => {
                    // The term with the larger scale is brought to the other's: when the other
                    // is whole (scale 1) that is the multiplication the tape had, shared by
                    // every sum the scaled term enters.
                    let (x, y) = (scaled[a], scaled[b]);
                    let scale = x.1.min(y.1);
                    let xs = whole(&mut l, (x.0, x.1 / scale));
                    let ys = whole(&mut l, (y.0, y.1 / scale));
                    (l.push(same(xs, ys)), scale)
                }
                _ => {
                    let new = op.with_operands(|a| whole(&mut l, scaled[a]));
                    (l.push(new), 1.0)
                }
            };
            scaled.push(next);
        }
        let outputs = self
            .outputs
            .iter()
            .map(|&o| whole(&mut l, scaled[o]))
            .collect();
        l.tape.outputs = outputs;
        l.tape
    }

    /// Removes instructions no output needs (lowering can leave a few behind).
    fn compact(self) -> Tape {
        let mut live = vec![false; self.ops.len()];
        for &o in &self.outputs {
            live[o] = true;
        }
        for i in (0..self.ops.len()).rev() {
            if live[i] {
                for a in self.ops[i].operands() {
                    live[a] = true;
                }
            }
        }
        let mut new_index = vec![usize::MAX; self.ops.len()];
        let mut ops = Vec::with_capacity(self.ops.len());
        for (i, op) in self.ops.iter().enumerate() {
            if !live[i] {
                continue;
            }
            new_index[i] = ops.len();
            ops.push(op.map_slots(|s| new_index[s]));
        }
        let outputs = self.outputs.iter().map(|&o| new_index[o]).collect();
        Tape { ops, outputs }
    }

    /// Symbols the tape reads, sorted.
    pub fn inputs(&self) -> Vec<Sym> {
        let mut s: Vec<Sym> = self
            .ops
            .iter()
            .filter_map(|op| match op {
                Op::Load(s) => Some(*s),
                _ => None,
            })
            .collect();
        s.sort_unstable();
        s.dedup();
        s
    }

    /// Counts the work the tape does, counting a `sin`/`cos` pair of one argument once.
    pub fn counts(&self) -> OpCounts {
        let mut c = OpCounts::default();
        let pairs = self.sin_cos_pairs();
        for (i, op) in self.ops.iter().enumerate() {
            match op {
                Op::Const(_) | Op::Load(_) => continue,
                Op::Add(..) | Op::Sub(..) | Op::Neg(_) => c.add += 1,
                Op::Mul(..) => c.mul += 1,
                Op::Div(..) => c.div += 1,
                Op::Fun(Fun::Cos, _) if pairs.contains_key(&i) => continue,
                Op::Powi(..) | Op::Powf(..) | Op::Sqrt(_) | Op::Fun(..) => c.transcendental += 1,
                Op::Max(..) | Op::Min(..) => c.branch += 1,
                Op::Cmp(..) | Op::And(..) | Op::Or(..) | Op::Not(_) | Op::Select(..) => {
                    c.branch += 1
                }
            }
            c.total += 1;
        }
        c
    }

    /// For each `Cos(x)` whose `Sin(x)` is also on the tape: cos slot → sin slot.
    pub fn sin_cos_pairs(&self) -> HashMap<Slot, Slot> {
        let mut sin_of: HashMap<Slot, Slot> = HashMap::default();
        for (i, op) in self.ops.iter().enumerate() {
            if let Op::Fun(Fun::Sin, x) = op {
                sin_of.insert(*x, i);
            }
        }
        let mut pairs = HashMap::default();
        for (i, op) in self.ops.iter().enumerate() {
            if let Op::Fun(Fun::Cos, x) = op
                && let Some(&s) = sin_of.get(x)
            {
                pairs.insert(i, s);
            }
        }
        pairs
    }

    /// The tape borrowed.
    pub fn view(&self) -> TapeRef<'_> {
        TapeRef {
            ops: &self.ops,
            outputs: &self.outputs,
        }
    }

    /// Runs the tape. `value` gives each loaded symbol's value; `scratch` is reused between
    /// calls (resized as needed) and `out` receives the outputs.
    pub fn eval_into(&self, value: &dyn Fn(Sym) -> f64, scratch: &mut Vec<f64>, out: &mut [f64]) {
        scratch.clear();
        scratch.reserve(self.ops.len());
        for op in &self.ops {
            let v = op.value(&|i: Slot| scratch[i], value);
            scratch.push(v);
        }
        for (o, &s) in out.iter_mut().zip(&self.outputs) {
            *o = scratch[s];
        }
    }

    /// The tape with the symbols `fixed` holds folded in at the values `value` gives them
    /// (a model's parameters, for an interpreter): every instruction that depends on fixed
    /// symbols only becomes a constant, a select on a fixed condition its chosen operand, and
    /// what only those needed disappears. The result computes the same outputs, to the bit,
    /// for any values of the other symbols.
    pub fn specialized(&self, fixed: &dyn Fn(Sym) -> bool, value: &dyn Fn(Sym) -> f64) -> Tape {
        let mut vals = Vec::new();
        self.eval_into(value, &mut vals, &mut vec![0.0; self.outputs.len()]);
        let mut is_fixed = vec![false; self.ops.len()];
        for (i, op) in self.ops.iter().enumerate() {
            is_fixed[i] = match *op {
                Op::Const(_) => true,
                Op::Load(s) => fixed(s),
                _ => op.operands().iter().all(|&a| is_fixed[a]),
            };
        }
        let mut ops: Vec<Op> = Vec::new();
        // New slot of each old varying slot; constants emitted once per value, on demand.
        let mut slot: Vec<Option<Slot>> = vec![None; self.ops.len()];
        let mut consts: HashMap<u64, Slot> = HashMap::default();
        let mut constant = |ops: &mut Vec<Op>, v: f64| -> Slot {
            *consts.entry(v.to_bits()).or_insert_with(|| {
                ops.push(Op::Const(v));
                ops.len() - 1
            })
        };
        for (i, op) in self.ops.iter().enumerate() {
            if is_fixed[i] {
                continue;
            }
            let mut operand = |a: Slot, ops: &mut Vec<Op>| match slot[a] {
                Some(s) => s,
                None => constant(ops, vals[a]),
            };
            if let Op::Select(c, a, b) = *op
                && is_fixed[c]
            {
                let chosen = if vals[c] != 0.0 { a } else { b };
                slot[i] = Some(operand(chosen, &mut ops));
                continue;
            }
            let new = op.with_operands(|a| operand(a, &mut ops));
            ops.push(new);
            slot[i] = Some(ops.len() - 1);
        }
        let outputs = self
            .outputs
            .iter()
            .map(|&o| match slot[o] {
                Some(s) => s,
                None => constant(&mut ops, vals[o]),
            })
            .collect();
        Tape { ops, outputs }
    }

    /// The magnitude each output is computed from: every sum replaced by the sum of its
    /// terms' magnitudes, every product by the product of its factors' (functions and
    /// conditions take their value's). Rounding errors of the tape are at most a few machine
    /// epsilons times this, so it is the scale at which two ways of computing an output that
    /// cancel differently should be compared.
    pub fn magnitudes(&self, value: &dyn Fn(Sym) -> f64) -> Vec<f64> {
        let mut v: Vec<f64> = Vec::with_capacity(self.ops.len());
        let mut m: Vec<f64> = Vec::with_capacity(self.ops.len());
        self.eval_into(value, &mut v, &mut vec![0.0; self.outputs.len()]);
        for (i, op) in self.ops.iter().enumerate() {
            let mag = match *op {
                Op::Const(c) => c.abs(),
                Op::Load(_) => v[i].abs(),
                Op::Add(a, b) | Op::Sub(a, b) => m[a] + m[b],
                Op::Mul(a, b) => m[a] * m[b],
                Op::Div(a, b) => m[a] / v[b].abs(),
                Op::Neg(a) => m[a],
                Op::Powi(a, n) => m[a].powi(n),
                Op::Sqrt(a) => m[a].sqrt(),
                Op::Select(_, a, b) => {
                    if v[i] == v[a] {
                        m[a]
                    } else {
                        m[b]
                    }
                }
                _ => v[i].abs(),
            };
            m.push(mag);
        }
        self.outputs.iter().map(|&o| m[o]).collect()
    }

    /// Runs the tape and returns the outputs.
    pub fn eval(&self, value: &dyn Fn(Sym) -> f64) -> Vec<f64> {
        let mut out = vec![0.0; self.outputs.len()];
        self.eval_into(value, &mut Vec::new(), &mut out);
        out
    }
}

#[derive(Default)]
struct Lowering {
    tape: Tape,
    slot_of: HashMap<Id, Slot>,
    consts: HashMap<u64, Slot>,
    /// Value numbering of instructions: the binary chains of different sums and products
    /// often share a prefix.
    known: HashMap<OpKey, Slot>,
}

/// Hashable identity of an instruction (commutative operands ordered).
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
struct OpKey(u8, usize, usize, usize, i64);

fn op_key(op: &Op) -> OpKey {
    let ordered = |a: Slot, b: Slot| if a <= b { (a, b) } else { (b, a) };
    match *op {
        Op::Const(c) => OpKey(0, 0, 0, 0, c.to_bits() as i64),
        Op::Load(s) => OpKey(1, s.index(), 0, 0, 0),
        Op::Add(a, b) => {
            let (a, b) = ordered(a, b);
            OpKey(2, a, b, 0, 0)
        }
        Op::Sub(a, b) => OpKey(3, a, b, 0, 0),
        Op::Mul(a, b) => {
            let (a, b) = ordered(a, b);
            OpKey(4, a, b, 0, 0)
        }
        Op::Div(a, b) => OpKey(5, a, b, 0, 0),
        Op::Neg(a) => OpKey(6, a, 0, 0, 0),
        Op::Powi(a, n) => OpKey(7, a, 0, 0, i64::from(n)),
        Op::Powf(a, b) => OpKey(8, a, b, 0, 0),
        Op::Sqrt(a) => OpKey(9, a, 0, 0, 0),
        Op::Fun(f, a) => OpKey(10, a, 0, 0, f as i64),
        Op::Max(a, b) => OpKey(11, a, b, 0, 0),
        Op::Min(a, b) => OpKey(12, a, b, 0, 0),
        Op::Cmp(c, a, b) => OpKey(13, a, b, 0, c as i64),
        Op::And(a, b) => OpKey(14, a, b, 0, 0),
        Op::Or(a, b) => OpKey(15, a, b, 0, 0),
        Op::Not(a) => OpKey(16, a, 0, 0, 0),
        Op::Select(c, a, b) => OpKey(17, c, a, b, 0),
    }
}

impl Lowering {
    fn push(&mut self, op: Op) -> Slot {
        let key = op_key(&op);
        if let Some(&s) = self.known.get(&key) {
            return s;
        }
        self.tape.ops.push(op);
        let s = self.tape.ops.len() - 1;
        self.known.insert(key, s);
        s
    }

    fn constant(&mut self, v: f64) -> Slot {
        if let Some(&s) = self.consts.get(&v.to_bits()) {
            return s;
        }
        let s = self.push(Op::Const(v));
        self.consts.insert(v.to_bits(), s);
        s
    }

    /// Lowers `root` and everything under it, iteratively (chains can be deep).
    fn lower(&mut self, arena: &mut Arena, root: Id) -> Slot {
        let mut stack = vec![(root, false)];
        while let Some((id, ready)) = stack.pop() {
            if self.slot_of.contains_key(&id) {
                continue;
            }
            let deps = lowering_dependencies(arena, id);
            if !ready {
                stack.push((id, true));
                for d in deps.into_iter().rev() {
                    if !self.slot_of.contains_key(&d) {
                        stack.push((d, false));
                    }
                }
                continue;
            }
            let slot = self.emit(arena, id);
            self.slot_of.insert(id, slot);
        }
        self.slot_of[&root]
    }

    fn emit(&mut self, arena: &mut Arena, id: Id) -> Slot {
        let s = |l: &Self, i: Id| l.slot_of[&i];
        match arena.node(id).clone() {
            Node::Num(n) => self.constant(n.value()),
            Node::Sym(sym) => self.push(Op::Load(sym)),
            Node::Add(_) => {
                let (pos, neg) = split_sum(arena, id);
                let mut acc: Option<Slot> = None;
                for t in pos {
                    let ts = s(self, t);
                    acc = Some(match acc {
                        None => ts,
                        Some(a) => self.push(Op::Add(a, ts)),
                    });
                }
                for t in neg {
                    let ts = s(self, t);
                    acc = Some(match acc {
                        None => self.push(Op::Neg(ts)),
                        Some(a) => self.push(Op::Sub(a, ts)),
                    });
                }
                acc.expect("a sum has terms")
            }
            Node::Mul(_) => {
                let (sign_negative, num, den) = split_product(arena, id);
                let mut acc: Option<Slot> = None;
                for f in num {
                    let fs = s(self, f);
                    acc = Some(match acc {
                        None => fs,
                        Some(a) => self.push(Op::Mul(a, fs)),
                    });
                }
                let mut den_acc: Option<Slot> = None;
                for f in den {
                    let fs = s(self, f);
                    den_acc = Some(match den_acc {
                        None => fs,
                        Some(a) => self.push(Op::Mul(a, fs)),
                    });
                }
                let mut r = match (acc, den_acc) {
                    (Some(a), None) => a,
                    (Some(a), Some(d)) => self.push(Op::Div(a, d)),
                    (None, Some(d)) => {
                        let one = self.constant(1.0);
                        self.push(Op::Div(one, d))
                    }
                    (None, None) => self.constant(1.0),
                };
                if sign_negative {
                    r = self.push(Op::Neg(r));
                }
                r
            }
            Node::Pow(b, e) => {
                let bs = s(self, b);
                match arena.as_num(e) {
                    Some(2.0) => self.push(Op::Mul(bs, bs)),
                    Some(0.5) => self.push(Op::Sqrt(bs)),
                    Some(v) if v.fract() == 0.0 && v.abs() <= f64::from(i32::MAX) => {
                        let n = v as i32;
                        if n < 0 {
                            // A power standing alone; inside products it is a divisor.
                            let one = self.constant(1.0);
                            let p = arena.powi(b, -n);
                            let ps = s(self, p);
                            self.push(Op::Div(one, ps))
                        } else {
                            self.push(Op::Powi(bs, n))
                        }
                    }
                    _ => {
                        let es = s(self, e);
                        self.push(Op::Powf(bs, es))
                    }
                }
            }
            Node::Fun(f, x) => {
                let xs = s(self, x);
                self.push(Op::Fun(f, xs))
            }
            Node::Max(a, b) => {
                let (a, b) = (s(self, a), s(self, b));
                self.push(Op::Max(a, b))
            }
            Node::Min(a, b) => {
                let (a, b) = (s(self, a), s(self, b));
                self.push(Op::Min(a, b))
            }
            Node::Cmp(op, a, b) => {
                let (a, b) = (s(self, a), s(self, b));
                self.push(Op::Cmp(op, a, b))
            }
            Node::And(a, b) => {
                let (a, b) = (s(self, a), s(self, b));
                self.push(Op::And(a, b))
            }
            Node::Or(a, b) => {
                let (a, b) = (s(self, a), s(self, b));
                self.push(Op::Or(a, b))
            }
            Node::Not(a) => {
                let a = s(self, a);
                self.push(Op::Not(a))
            }
            Node::If(c, a, b) => {
                let (c, a, b) = (s(self, c), s(self, a), s(self, b));
                self.push(Op::Select(c, a, b))
            }
        }
    }
}

/// What a node's lowering reads: for sums the terms with their signs taken out, for products
/// the numerator and denominator factors, otherwise the operands.
fn lowering_dependencies(arena: &mut Arena, id: Id) -> Vec<Id> {
    match arena.node(id).clone() {
        Node::Add(_) => {
            let (mut p, n) = split_sum(arena, id);
            p.extend(n);
            p
        }
        Node::Mul(_) => {
            let (_, mut num, den) = split_product(arena, id);
            num.extend(den);
            num
        }
        Node::Pow(b, e) => match arena.as_num(e) {
            Some(v) if v < 0.0 && v.fract() == 0.0 && v.abs() <= f64::from(i32::MAX) => {
                vec![arena.powi(b, -(v as i32))]
            }
            _ => vec![b, e],
        },
        _ => arena.children(id),
    }
}

/// Terms of a sum split into those added and those subtracted (by their absolute value).
fn split_sum(arena: &mut Arena, id: Id) -> (Vec<Id>, Vec<Id>) {
    let Node::Add(ops) = arena.node(id).clone() else {
        unreachable!("split_sum of a non-sum")
    };
    let mut pos = Vec::new();
    let mut neg = Vec::new();
    for t in ops.iter().copied() {
        if let Some(v) = arena.as_num(t) {
            if v < 0.0 {
                neg.push(arena.num(-v));
            } else {
                pos.push(t);
            }
            continue;
        }
        if let Node::Mul(f) = arena.node(t).clone()
            && let Some(k) = arena.as_num(f[0])
            && k < 0.0
        {
            let nk = arena.num(-k);
            let mut factors = f.to_vec();
            factors[0] = nk;
            neg.push(arena.mul(factors));
            continue;
        }
        pos.push(t);
    }
    (pos, neg)
}

/// A product split into its sign, numerator factors (coefficient first, if not ±1) and
/// denominator factors (powers with negative exponents, taken positive).
/// Numerator factors come in id order with the coefficient last.
fn split_product(arena: &mut Arena, id: Id) -> (bool, Vec<Id>, Vec<Id>) {
    let Node::Mul(ops) = arena.node(id).clone() else {
        unreachable!("split_product of a non-product")
    };
    let mut negative = false;
    let mut num = Vec::new();
    let mut den = Vec::new();
    let mut coefficient = None;
    for f in ops.iter().copied() {
        if let Some(k) = arena.as_num(f) {
            negative = k < 0.0;
            if k.abs() != 1.0 {
                coefficient = Some(arena.num(k.abs()));
            }
            continue;
        }
        if let Node::Pow(b, e) = arena.node(f).clone()
            && let Some(v) = arena.as_num(e)
            && v < 0.0
        {
            let pe = arena.num(-v);
            den.push(arena.pow(b, pe));
            continue;
        }
        num.push(f);
    }
    // The coefficient goes last so that products differing only in it share their prefix.
    num.extend(coefficient);
    (negative, num, den)
}

#[cfg(test)]
mod tests {
    use super::super::arena::SymbolKind;
    use super::*;

    #[test]
    fn shared_subexpressions_are_computed_once() {
        let mut a = Arena::new();
        let xs = a.declare("x", SymbolKind::Free).unwrap();
        let ys = a.declare("y", SymbolKind::Free).unwrap();
        let (x, y) = (a.sym(xs), a.sym(ys));
        let s = a.add([x, y]);
        let sin = a.sin(s);
        let cos = a.cos(s);
        let o1 = a.mul([sin, x]);
        let o2 = a.mul([cos, y]);
        let o3 = a.sub(x, y);
        let tape = Tape::build(&mut a, &[o1, o2, o3]);
        let c = tape.counts();
        assert_eq!(c.transcendental, 1, "sin and cos of x+y count once");
        assert_eq!(c.add, 2);
        assert_eq!(c.mul, 2);
        let out = tape.eval(&|s| if s == xs { 0.3 } else { -1.2 });
        let v = 0.3f64 + -1.2;
        let (sin, cos) = crate::lanes::sin_cos(v);
        assert_eq!(out, vec![sin * 0.3, cos * -1.2, 0.3 - -1.2]);
    }

    #[test]
    fn negative_powers_become_divisions() {
        let mut a = Arena::new();
        let xs = a.declare("x", SymbolKind::Free).unwrap();
        let ys = a.declare("y", SymbolKind::Free).unwrap();
        let (x, y) = (a.sym(xs), a.sym(ys));
        let y3 = a.powi(y, 3);
        let q = a.div(x, y3);
        let r = a.powi(y, -2);
        let tape = Tape::build(&mut a, &[q, r]);
        assert!(tape.ops.iter().any(|o| matches!(o, Op::Div(..))));
        let out = tape.eval(&|s| if s == xs { 2.0 } else { 4.0 });
        assert_eq!(out, vec![2.0 / 4f64.powi(3), 1.0 / 16.0]);
    }

    /// `½ m (2 a − 2 b)`, as the derivative of `½ m v²` leaves it: the powers of two fold away.
    #[test]
    fn powers_of_two_fold_into_scales() {
        let mut a = Arena::new();
        let names = ["m", "a", "b"];
        let syms: Vec<Sym> = names
            .iter()
            .map(|n| a.declare(n, SymbolKind::Free).unwrap())
            .collect();
        let (m, x, y) = (a.sym(syms[0]), a.sym(syms[1]), a.sym(syms[2]));
        let (half, two, minus_two) = (a.num(0.5), a.num(2.0), a.num(-2.0));
        let ta = a.mul([two, x]);
        let tb = a.mul([minus_two, y]);
        let sum = a.add([ta, tb]);
        let out = a.mul([half, m, sum]);
        let tape = Tape::build_unfactored(&mut a, &[out]);
        assert!(
            tape.ops.iter().all(|op| !matches!(op, Op::Const(_))),
            "{:?}",
            tape.ops
        );
        assert_eq!(tape.counts().total, 2, "m (a − b): {:?}", tape.ops);
        let value = |s: Sym| [1.3, 0.7, -0.2][syms.iter().position(|&t| t == s).unwrap()];
        assert_eq!(
            tape.eval(&value),
            vec![0.5 * 1.3 * (2.0 * 0.7 - 2.0 * -0.2)]
        );
    }

    /// The same bits, or both NaN.
    fn same(a: f64, b: f64) -> bool {
        a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
    }

    proptest::proptest! {
        /// Random tapes of sums, products, quotients, negations and functions over constants
        /// that are often powers of two: folding their scalings changes no value.
        #[test]
        fn folding_scalings_keeps_every_value(
            code in proptest::collection::vec((0u8..9, 0usize..1000, 0usize..1000), 1..60),
            x in proptest::array::uniform3(-4.0..4.0f64),
        ) {
            const CONSTANTS: [f64; 8] = [2.0, 0.5, -2.0, 4.0, 0.25, 3.0, 0.3, -1.0];
            let mut ops: Vec<Op> = (0..3).map(|i| Op::Load(Sym(i))).collect();
            for (kind, p, q) in code {
                let (a, b) = (p % ops.len(), q % ops.len());
                ops.push(match kind {
                    0 => Op::Const(CONSTANTS[p % CONSTANTS.len()]),
                    1 => Op::Add(a, b),
                    2 => Op::Sub(a, b),
                    3 | 4 => Op::Mul(a, b),
                    5 => Op::Div(a, b),
                    6 => Op::Neg(a),
                    7 => Op::Fun(Fun::Sin, a),
                    _ => Op::Max(a, b),
                });
            }
            let outputs = (0..ops.len()).collect();
            let tape = Tape { ops, outputs };
            let folded = tape.clone().with_scalings_folded();
            let value = |s: Sym| x[s.index()];
            let (before, after) = (tape.eval(&value), folded.eval(&value));
            for (i, (u, v)) in before.iter().zip(&after).enumerate() {
                proptest::prop_assert!(same(*u, *v), "slot {i}: {u} against {v}");
            }
        }
    }
}
