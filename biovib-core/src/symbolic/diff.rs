//! Differentiation: partial derivatives with memoisation, and the total time derivative.

use super::arena::{Arena, CmpOp, Fun, Id, Node, Sym, SymbolKind};

impl Arena {
    /// ∂e/∂s, canonical, memoised per `(e, s)`.
    ///
    /// Conditions are piecewise constant: `if c { a } else { b }` differentiates to
    /// `if c { a' } else { b' }`, `max(a, b)` to `if a >= b { a' } else { b' }`, `|x|` to
    /// `sign(x)·x'`. At the switching points these are one-sided derivatives, as any
    /// numerical code would compute them.
    pub fn diff(&mut self, e: Id, s: Sym) -> Id {
        let zero = self.zero();
        if !self.depends(e, s) {
            return zero;
        }
        if let Some(&d) = self.derivatives.get(&(e, s)) {
            return d;
        }
        // Differentiate operands first, bottom up, so deep expressions do not recurse deeply;
        // only the subexpressions that depend on `s` and are not differentiated yet are
        // visited (the others' derivatives are zero or known).
        for id in self.needing_derivative(e, s) {
            let d = self.diff_node(id, s, zero);
            self.derivatives.insert((id, s), d);
        }
        self.derivatives[&(e, s)]
    }

    /// The subexpressions of `e` that depend on `s` and have no derivative by `s` yet, operands
    /// before the nodes that use them.
    fn needing_derivative(&self, e: Id, s: Sym) -> Vec<Id> {
        let wanted = |id: Id| self.depends(id, s) && !self.derivatives.contains_key(&(id, s));
        let mut seen = rustc_hash::FxHashSet::default();
        let mut order = Vec::new();
        let mut stack = vec![(e, false)];
        while let Some((id, expanded)) = stack.pop() {
            if expanded {
                order.push(id);
                continue;
            }
            if !seen.insert(id) {
                continue;
            }
            stack.push((id, true));
            for c in self.children(id).into_iter().rev() {
                if wanted(c) && !seen.contains(&c) {
                    stack.push((c, false));
                }
            }
        }
        order
    }

    /// The derivative of operand `id` by `s`: zero when it does not depend on `s`, else the
    /// one computed before it.
    fn d(&self, id: Id, s: Sym, zero: Id) -> Id {
        if self.depends(id, s) {
            self.derivatives[&(id, s)]
        } else {
            zero
        }
    }

    fn diff_node(&mut self, id: Id, s: Sym, zero: Id) -> Id {
        match self.node(id).clone() {
            Node::Num(_) => self.zero(),
            Node::Sym(t) => self.boolean(t == s),
            Node::Add(ops) => {
                let ds: Vec<Id> = ops.iter().map(|&o| self.d(o, s, zero)).collect();
                self.add(ds)
            }
            Node::Mul(ops) => {
                let mut terms = Vec::new();
                for (i, &o) in ops.iter().enumerate() {
                    let d = self.d(o, s, zero);
                    if self.is_num(d, 0.0) {
                        continue;
                    }
                    let mut factors = ops.to_vec();
                    factors[i] = d;
                    terms.push(self.mul(factors));
                }
                self.add(terms)
            }
            Node::Pow(b, e) => {
                let db = self.d(b, s, zero);
                let de = self.d(e, s, zero);
                let mut terms = Vec::new();
                if !self.is_num(db, 0.0) {
                    // e · b^(e−1) · b'
                    let m1 = self.num(-1.0);
                    let em1 = self.add([e, m1]);
                    let p = self.pow(b, em1);
                    terms.push(self.mul([e, p, db]));
                }
                if !self.is_num(de, 0.0) {
                    // b^e · ln b · e'
                    let ln = self.fun(Fun::Ln, b);
                    terms.push(self.mul([id, ln, de]));
                }
                self.add(terms)
            }
            Node::Fun(f, x) => {
                let dx = self.d(x, s, zero);
                if self.is_num(dx, 0.0) {
                    return self.zero();
                }
                let outer = match f {
                    Fun::Sin => self.cos(x),
                    Fun::Cos => {
                        let sin = self.sin(x);
                        self.neg(sin)
                    }
                    Fun::Tan => {
                        let one = self.one();
                        let t2 = self.powi(id, 2);
                        self.add([one, t2])
                    }
                    Fun::Exp => id,
                    Fun::Ln => self.powi(x, -1),
                    Fun::Abs => self.fun(Fun::Sign, x),
                    Fun::Tanh => {
                        let one = self.one();
                        let t2 = self.powi(id, 2);
                        let nt2 = self.neg(t2);
                        self.add([one, nt2])
                    }
                    Fun::Sign => return self.zero(),
                };
                self.mul([outer, dx])
            }
            Node::Max(a, b) => {
                let (da, db) = (self.d(a, s, zero), self.d(b, s, zero));
                let c = self.cmp(CmpOp::Ge, a, b);
                self.if_then_else(c, da, db)
            }
            Node::Min(a, b) => {
                let (da, db) = (self.d(a, s, zero), self.d(b, s, zero));
                let c = self.cmp(CmpOp::Le, a, b);
                self.if_then_else(c, da, db)
            }
            Node::If(c, a, b) => {
                let (da, db) = (self.d(a, s, zero), self.d(b, s, zero));
                self.if_then_else(c, da, db)
            }
            // Conditions are piecewise constant.
            Node::Cmp(..) | Node::And(..) | Node::Or(..) | Node::Not(..) => self.zero(),
        }
    }

    /// Total time derivative `d e/dt = ∂e/∂t + Σ ∂e/∂s · ṡ` over the time-dependent symbols
    /// `s` of `e` (coordinates and inputs with their derivatives, and `t`), declaring the
    /// derivative symbols it needs (`x_dot → x_ddot`, …).
    pub fn time_derivative(&mut self, e: Id) -> Id {
        self.time_derivative_skipping(e, |_| false)
    }

    /// Total time derivative leaving out the terms `∂e/∂s · ṡ` of the symbols `s` for which
    /// `skip` holds; this is `de/dt` with those `ṡ` set to zero.
    pub fn time_derivative_skipping(&mut self, e: Id, skip: impl Fn(&SymbolKind) -> bool) -> Id {
        let mut terms = Vec::new();
        for s in self.free_symbols(&[e]) {
            let kind = self.symbol(s).kind;
            if skip(&kind) {
                continue;
            }
            let rate = match kind {
                SymbolKind::Time => self.one(),
                SymbolKind::Param(_) | SymbolKind::Multiplier(_) | SymbolKind::Free => continue,
                SymbolKind::Coord { .. } | SymbolKind::Input { .. } => {
                    let ds = self
                        .derivative_symbol(s)
                        .expect("coordinates and inputs have derivatives");
                    self.sym(ds)
                }
            };
            let partial = self.diff(e, s);
            terms.push(self.mul([partial, rate]));
        }
        self.add(terms)
    }

    /// Replaces symbols by expressions (`map[s]`), rebuilding canonically.
    pub fn substitute(&mut self, e: Id, map: &dyn Fn(Sym) -> Option<Id>) -> Id {
        let mut memo: rustc_hash::FxHashMap<Id, Id> = Default::default();
        for id in self.topological(&[e]) {
            let new = match self.node(id) {
                Node::Sym(s) => map(*s).unwrap_or(id),
                _ => self.rebuild_with(id, |_, c| memo[&c]),
            };
            memo.insert(id, new);
        }
        memo[&e]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn product_and_chain_rules() {
        let mut a = Arena::new();
        let xs = a.declare("x", SymbolKind::Free).unwrap();
        let x = a.sym(xs);
        let sx = a.sin(x);
        let x2 = a.powi(x, 2);
        let e = a.mul([x2, sx]); // x² sin x
        let d = a.diff(e, xs);
        let two = a.num(2.0);
        let cx = a.cos(x);
        let t1 = a.mul([two, x, sx]);
        let t2 = a.mul([x2, cx]);
        assert_eq!(d, a.add([t1, t2]));
    }

    #[test]
    fn time_derivative_of_a_pendulum_position() {
        let mut a = Arena::new();
        let q = a
            .declare("q", SymbolKind::Coord { index: 0, order: 0 })
            .unwrap();
        let qn = a.sym(q);
        let s = a.sin(qn);
        let d = a.time_derivative(s);
        let qd = a.symbol_named("q_dot").unwrap();
        let qdn = a.sym(qd);
        let c = a.cos(qn);
        assert_eq!(d, a.mul([c, qdn]));
        // d/dt(q̇ sin q) without the q̈ term is q̇² cos q.
        let e = a.mul([qdn, s]);
        let partial =
            a.time_derivative_skipping(e, |k| matches!(k, SymbolKind::Coord { order: 1, .. }));
        let qd2 = a.powi(qdn, 2);
        assert_eq!(partial, a.mul([c, qd2]));
    }

    #[test]
    fn substitution_rebuilds_canonically() {
        let mut a = Arena::new();
        let xs = a.declare("x", SymbolKind::Free).unwrap();
        let ys = a.declare("y", SymbolKind::Free).unwrap();
        let (x, y) = (a.sym(xs), a.sym(ys));
        let e = a.sub(x, y);
        let r = a.substitute(e, &|s| (s == ys).then_some(x));
        assert!(a.is_num(r, 0.0));
    }
}
