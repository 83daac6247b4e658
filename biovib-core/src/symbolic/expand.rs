//! Expansion into a sum of monomials, with the Pythagorean identity.
//!
//! Derived equations come out of the product and chain rules as nested products of sums;
//! expanding them lets like terms meet and cancel (the centripetal terms of `∂T/∂q` against
//! those of `d/dt ∂T/∂q̇`, for instance) and `k·R·sin²x + k·R·cos²x` collapse to `k·R`. The
//! result is what a person would write by hand. Expansion is bounded: a product or power whose
//! expansion would exceed [`EXPANSION_LIMIT`] terms is left factored.

use rustc_hash::FxHashMap as HashMap;

use super::arena::{Arena, Fun, Id, Node};

/// Largest number of terms an expanded product may have.
pub const EXPANSION_LIMIT: usize = 4096;

/// An expansion may create at most this many nodes per node of the expression it expands…
pub const EXPANSION_GROWTH: usize = 10;
/// … or this many, whichever is larger.
pub const EXPANSION_FLOOR: usize = 20_000;

impl Arena {
    /// The expanded form of `e` (memoised). Expansion that would grow the arena by more than
    /// `EXPANSION_GROWTH` times the expression's size (deeply nested products of sums, whose
    /// expansion is exponential) is abandoned, and `e` is its own expanded form.
    pub fn expand(&mut self, e: Id) -> Id {
        if let Some(&x) = self.expanded.get(&e) {
            return x;
        }
        let order = self.topological(&[e]);
        let budget = self.len() + (EXPANSION_GROWTH * order.len()).max(EXPANSION_FLOOR);
        for id in order {
            if !self.expanded.contains_key(&id) {
                let x = self.expand_node(id);
                self.expanded.insert(id, x);
                // An expanded node is its own expansion.
                self.expanded.entry(x).or_insert(x);
            }
            if self.len() > budget {
                self.expanded.insert(e, e);
                return e;
            }
        }
        self.expanded[&e]
    }

    fn ex(&self, id: Id) -> Id {
        self.expanded[&id]
    }

    fn terms_of(&self, id: Id) -> Vec<Id> {
        match self.node(id) {
            Node::Add(ops) => ops.to_vec(),
            _ => vec![id],
        }
    }

    /// Distributes a product of (expanded) factors; `None` past the limit.
    fn distribute(&mut self, factors: &[Id]) -> Option<Id> {
        let mut size = 1usize;
        for &f in factors {
            size = size.checked_mul(self.terms_of(f).len())?;
            if size > EXPANSION_LIMIT {
                return None;
            }
        }
        let mut terms: Vec<Id> = vec![self.one()];
        for &f in factors {
            let fs = self.terms_of(f);
            if fs.len() == 1 {
                for t in &mut terms {
                    *t = self.mul([*t, f]);
                }
                continue;
            }
            let mut next = Vec::with_capacity(terms.len() * fs.len());
            for &t in &terms {
                for &g in &fs {
                    next.push(self.mul([t, g]));
                }
            }
            terms = next;
        }
        let sum = self.add(terms);
        Some(self.pythagoras(sum))
    }

    fn expand_node(&mut self, id: Id) -> Id {
        match self.node(id).clone() {
            Node::Add(ops) => {
                let ops: Vec<Id> = ops.iter().map(|&o| self.ex(o)).collect();
                let sum = self.add(ops);
                self.pythagoras(sum)
            }
            Node::Mul(ops) => {
                let ops: Vec<Id> = ops.iter().map(|&o| self.ex(o)).collect();
                match self.distribute(&ops) {
                    Some(x) => x,
                    None => self.mul(ops),
                }
            }
            Node::Pow(b, e) => {
                let (b, e) = (self.ex(b), self.ex(e));
                if let Some(n) = self.as_num(e)
                    && n.fract() == 0.0
                    && (2.0..=16.0).contains(&n)
                    && matches!(self.node(b), Node::Add(_))
                {
                    let factors = vec![b; n as usize];
                    if let Some(x) = self.distribute(&factors) {
                        return x;
                    }
                }
                self.pow(b, e)
            }
            _ => self.rebuild_with(id, |a, c| a.expanded[&c]),
        }
    }

    /// `k·R·sin²x + k·R·cos²x → k·R` within a sum, repeatedly.
    fn pythagoras(&mut self, sum: Id) -> Id {
        let Node::Add(ops) = self.node(sum).clone() else {
            return sum;
        };
        // Each term with a cos²x factor, keyed by (term / cos²x, x).
        let mut cos_terms: HashMap<(Id, Id), usize> = HashMap::default();
        for (i, &t) in ops.iter().enumerate() {
            for x in self.squared_trig_arguments(t, Fun::Cos) {
                let q = self.divide_by_square(t, Fun::Cos, x);
                cos_terms.entry((q, x)).or_insert(i);
            }
        }
        if cos_terms.is_empty() {
            return sum;
        }
        // Pair each sin² term with an unpaired cos² partner; a pair becomes their quotient.
        let mut replacement: Vec<Option<Id>> = vec![None; ops.len()];
        let mut paired = vec![false; ops.len()];
        for (i, &t) in ops.iter().enumerate() {
            for x in self.squared_trig_arguments(t, Fun::Sin) {
                let q = self.divide_by_square(t, Fun::Sin, x);
                if let Some(&j) = cos_terms.get(&(q, x))
                    && !paired[j]
                    && !paired[i]
                    && j != i
                {
                    paired[i] = true;
                    paired[j] = true;
                    replacement[i] = Some(q);
                    break;
                }
            }
        }
        let out: Vec<Id> = ops
            .iter()
            .enumerate()
            .filter_map(|(i, &t)| match (paired[i], replacement[i]) {
                (true, Some(q)) => Some(q),
                (true, None) => None,
                (false, _) => Some(t),
            })
            .collect();
        let result = self.add(out);
        if result == sum {
            result
        } else {
            self.pythagoras(result)
        }
    }

    fn divide_by_square(&mut self, term: Id, f: Fun, x: Id) -> Id {
        let g = self.fun(f, x);
        let m2 = self.num(-2.0);
        let inv = self.pow(g, m2);
        self.mul([term, inv])
    }

    fn squared_trig_arguments(&self, term: Id, f: Fun) -> Vec<Id> {
        let factors = match self.node(term) {
            Node::Mul(ops) => ops.to_vec(),
            _ => vec![term],
        };
        factors
            .into_iter()
            .filter_map(|g| match self.node(g) {
                Node::Pow(b, e) if self.as_num(*e) == Some(2.0) => match self.node(*b) {
                    Node::Fun(h, x) if *h == f => Some(*x),
                    _ => None,
                },
                _ => None,
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::super::arena::SymbolKind;
    use super::super::parse::parse;
    use super::*;

    fn arena() -> Arena {
        let mut a = Arena::new();
        for n in ["x", "y", "c"] {
            a.declare(n, SymbolKind::Free).unwrap();
        }
        a
    }

    #[test]
    fn products_of_sums_expand_and_cancel() {
        let mut a = arena();
        let e = parse(&mut a, "(x + y)^2 - (x - y)^2").unwrap();
        let x = a.expand(e);
        assert_eq!(x, parse(&mut a, "4*x*y").unwrap());
    }

    #[test]
    fn pythagoras_collapses_in_any_order() {
        let mut a = arena();
        for src in [
            "-c*x^2*cos(y)^2 - c*x^2*sin(y)^2 + y",
            "c*sin(y)^2 + c*cos(y)^2",
            "0.5*c*(2*x*sin(y)^2 + 2*x*cos(y)^2)",
        ] {
            let e = parse(&mut a, src).unwrap();
            let x = a.expand(e);
            let printed = super::super::print::infix(&a, x);
            assert!(
                !printed.contains("sin") && !printed.contains("cos"),
                "{src} -> {printed}"
            );
        }
    }

    #[test]
    fn expansion_is_bounded() {
        let mut a = arena();
        let e = parse(&mut a, "(x + y + c + 1)^16").unwrap();
        let x = a.expand(e);
        // 4^16 terms would exceed the limit: left as a power.
        assert!(matches!(a.node(x), Node::Pow(..)));
    }
}
