//! Equations as a person writes them: expanded sums rewritten for reading.
//!
//! - products of sines and cosines of two angles contract into the sine or cosine of their sum
//!   or difference (`sin a sin b + cos a cos b → cos(a − b)`, and the other three forms);
//! - terms with the same state-dependent part are collected, their parameter parts summed and
//!   common parameter factors taken out (`−m1 a1 g sin θ1 − m2 l1 g sin θ1 →
//!   −g (m1 a1 + m2 l1) sin θ1`).
//!
//! The printers order a sum's terms as a person would — inertia, damping, stiffness and
//! gravity, inputs (see [`term_rank`]). This is presentation only: the result is equal in
//! value to its input (a property test checks it), and the tapes that evaluate a model are
//! built from the derived forms, not from these.

use rustc_hash::FxHashMap as HashMap;

use super::arena::{Arena, Fun, Id, Node, SymbolKind};

/// Where a sum's term goes when printed: terms with accelerations first, then velocities,
/// then coordinates, then inputs (of any order), then the rest (parameters, time).
pub fn term_rank(a: &Arena, term: Id) -> u8 {
    let mut rank = 4u8;
    let mut input = false;
    for s in a.free_symbols(&[term]) {
        match a.symbol(s).kind {
            SymbolKind::Coord { order, .. } => {
                rank = rank.min(match order {
                    0 => 2,
                    1 => 1,
                    _ => 0,
                })
            }
            SymbolKind::Input { .. } => input = true,
            _ => {}
        }
    }
    if input && rank > 0 { 3 } else { rank }
}

/// A term with two trigonometric factors: its index in the sum, which product of sines and
/// cosines it is (0: sin sin, 1: cos cos, 2: sin cos, 3: cos sin) and its coefficient.
type TrigTerm = (usize, u8, f64);

/// A term's numeric coefficient and parameter factors.
type ParameterPart = (f64, Vec<Id>);

/// The factors of a term: its numeric coefficient and the rest.
fn factors(a: &Arena, t: Id) -> (f64, Vec<Id>) {
    match a.node(t) {
        Node::Mul(ops) => match a.as_num(ops[0]) {
            Some(k) => (k, ops[1..].to_vec()),
            None => (1.0, ops.to_vec()),
        },
        Node::Num(n) => (n.value(), Vec::new()),
        _ => (1.0, vec![t]),
    }
}

/// True when `e` depends on parameters and numbers only.
fn is_parameter(a: &Arena, e: Id) -> bool {
    a.free_symbols(&[e])
        .into_iter()
        .all(|s| matches!(a.symbol(s).kind, SymbolKind::Param(_)))
}

impl Arena {
    /// `e` expanded and rewritten for reading (see the module documentation); equal in value.
    pub fn present(&mut self, e: Id) -> Id {
        let x = self.expand(e);
        let mut memo: HashMap<Id, Id> = HashMap::default();
        for id in self.topological(&[x]) {
            let rebuilt = self.rebuild_with(id, |_, c| memo[&c]);
            let presented = match self.node(rebuilt) {
                Node::Add(_) => {
                    let contracted = self.contract_trig(rebuilt);
                    self.collect_by_state(contracted)
                }
                _ => rebuilt,
            };
            memo.insert(id, presented);
        }
        memo[&x]
    }

    /// Contracts pairs of terms `k·R·f(a)·g(b)` into `k·R·h(a ± b)`, repeatedly.
    fn contract_trig(&mut self, sum: Id) -> Id {
        let mut current = sum;
        for _ in 0..64 {
            let Node::Add(ops) = self.node(current).clone() else {
                return current;
            };
            // Each term with exactly two trigonometric factors of two different arguments:
            // (rest, first argument, second argument) → (term index, kind, coefficient).
            let mut found: HashMap<(Id, Id, Id), Vec<TrigTerm>> = HashMap::default();
            for (i, &t) in ops.iter().enumerate() {
                let (k, fs) = factors(self, t);
                let trig: Vec<(usize, Fun, Id)> = fs
                    .iter()
                    .enumerate()
                    .filter_map(|(j, &f)| match self.node(f) {
                        Node::Fun(g @ (Fun::Sin | Fun::Cos), x) => Some((j, *g, *x)),
                        _ => None,
                    })
                    .collect();
                if trig.len() != 2 || trig[0].2 == trig[1].2 {
                    continue;
                }
                // Order the two arguments as they print (symbols by declaration).
                let (mut p, mut q) = (trig[0], trig[1]);
                if self.print_order(p.2) > self.print_order(q.2) {
                    std::mem::swap(&mut p, &mut q);
                }
                let rest: Vec<Id> = fs
                    .iter()
                    .enumerate()
                    .filter(|(j, _)| *j != p.0 && *j != q.0)
                    .map(|(_, &f)| f)
                    .collect();
                let rest = self.mul(rest);
                // 0: sin a sin b, 1: cos a cos b, 2: sin a cos b, 3: cos a sin b.
                let kind = match (p.1, q.1) {
                    (Fun::Sin, Fun::Sin) => 0,
                    (Fun::Cos, Fun::Cos) => 1,
                    (Fun::Sin, Fun::Cos) => 2,
                    _ => 3,
                };
                found
                    .entry((rest, p.2, q.2))
                    .or_default()
                    .push((i, kind, k));
            }
            let mut keys: Vec<&(Id, Id, Id)> = found.keys().collect();
            keys.sort();
            // Every pair the identities take, in key order, each term in one pair at most (one
            // pair per pass, rebuilding the sum each time, made a long sum quadratic).
            let mut used = vec![false; ops.len()];
            let mut contracted: Vec<Id> = Vec::new();
            for key in keys {
                let terms = &found[key];
                for x in terms {
                    for y in terms {
                        let (&(i, ki, ci), &(j, kj, cj)) = (x, y);
                        if i >= j || used[i] || used[j] {
                            continue;
                        }
                        let (rest, a, b) = *key;
                        // The identity that takes the pair, and the coefficient it keeps.
                        let pair = match (ki.min(kj), ki.max(kj)) {
                            (0, 1) if ci == cj => Some((Fun::Cos, false, ci)),
                            (0, 1) if ci == -cj => {
                                let c = if ki == 1 { ci } else { cj };
                                Some((Fun::Cos, true, c))
                            }
                            (2, 3) if ci == cj => Some((Fun::Sin, true, ci)),
                            (2, 3) if ci == -cj => {
                                let c = if ki == 2 { ci } else { cj };
                                Some((Fun::Sin, false, c))
                            }
                            _ => None,
                        };
                        if let Some((f, sum_of_angles, c)) = pair {
                            let angle = if sum_of_angles {
                                self.add2(a, b)
                            } else {
                                self.sub(a, b)
                            };
                            let h = self.fun(f, angle);
                            let k = self.num(c);
                            contracted.push(self.mul([k, rest, h]));
                            used[i] = true;
                            used[j] = true;
                        }
                    }
                }
            }
            if contracted.is_empty() {
                return current;
            }
            let mut next: Vec<Id> = ops
                .iter()
                .zip(&used)
                .filter(|(_, used)| !**used)
                .map(|(&t, _)| t)
                .collect();
            next.extend(contracted);
            current = self.add(next);
        }
        current
    }

    /// Where a node goes in a printed product: symbols by declaration, then the rest by id.
    fn print_order(&self, e: Id) -> (u8, usize) {
        match self.node(e) {
            Node::Sym(s) => (0, s.index()),
            _ => (1, e.index()),
        }
    }

    /// Collects the terms that share their state-dependent part, with their parameter parts
    /// summed and common parameter factors (and a common minus sign) taken out.
    fn collect_by_state(&mut self, sum: Id) -> Id {
        let Node::Add(ops) = self.node(sum).clone() else {
            return sum;
        };
        // state part → (parameter part with coefficient) of each term, in order.
        let mut groups: Vec<(Id, Vec<ParameterPart>)> = Vec::new();
        let mut position: HashMap<Id, usize> = HashMap::default();
        for &t in ops.iter() {
            let (k, fs) = factors(self, t);
            let (param, state): (Vec<Id>, Vec<Id>) =
                fs.into_iter().partition(|&f| is_parameter(self, f));
            let state = self.mul(state);
            match position.get(&state) {
                Some(&g) => groups[g].1.push((k, param)),
                None => {
                    position.insert(state, groups.len());
                    groups.push((state, vec![(k, param)]));
                }
            }
        }
        if groups.len() == ops.len() {
            return sum;
        }
        let mut terms = Vec::with_capacity(groups.len());
        for (state, parts) in groups {
            if parts.len() == 1 {
                let (k, param) = &parts[0];
                let kn = self.num(*k);
                let mut f = vec![kn, state];
                f.extend(param);
                terms.push(self.mul(f));
                continue;
            }
            // Common parameter factors: those in every part (each once, as the canonical
            // products hold powers as single factors).
            let mut common: Vec<Id> = parts[0].1.clone();
            for (_, p) in &parts[1..] {
                common.retain(|f| p.contains(f));
            }
            let negative = parts.iter().all(|(k, _)| *k < 0.0);
            let sign = if negative { -1.0 } else { 1.0 };
            let inner: Vec<Id> = parts
                .iter()
                .map(|(k, p)| {
                    let rest: Vec<Id> = p.iter().copied().filter(|f| !common.contains(f)).collect();
                    let kn = self.num(k * sign);
                    let mut f = vec![kn];
                    f.extend(rest);
                    self.mul(f)
                })
                .collect();
            let inner = self.add(inner);
            let sn = self.num(sign);
            let mut f = vec![sn, inner, state];
            f.extend(common);
            terms.push(self.mul(f));
        }
        self.add(terms)
    }
}

#[cfg(test)]
mod tests {
    use super::super::parse::parse;
    use super::super::print::infix;
    use super::*;

    fn arena() -> Arena {
        let mut a = Arena::new();
        for (i, n) in ["m1", "m2", "l1", "a1", "a2", "g"].iter().enumerate() {
            a.declare(n, SymbolKind::Param(i)).unwrap();
        }
        for (i, n) in ["theta1", "theta2"].iter().enumerate() {
            a.declare(n, SymbolKind::Coord { index: i, order: 0 })
                .unwrap();
        }
        a.declare("theta2_dot", SymbolKind::Coord { index: 1, order: 1 })
            .unwrap();
        a.declare("u", SymbolKind::Input { index: 0, order: 0 })
            .unwrap();
        a
    }

    #[test]
    fn angle_differences_contract() {
        let mut a = arena();
        let e = parse(
            &mut a,
            "m2*l1*a2*sin(theta1)*sin(theta2) + m2*l1*a2*cos(theta1)*cos(theta2)",
        )
        .unwrap();
        let p = a.present(e);
        assert_eq!(infix(&a, p), "m2*l1*a2*cos(theta1 - theta2)");
        let e = parse(
            &mut a,
            "m2*l1*a2*theta2_dot^2*sin(theta1)*cos(theta2) - m2*l1*a2*theta2_dot^2*cos(theta1)*sin(theta2)",
        )
        .unwrap();
        let p = a.present(e);
        assert_eq!(infix(&a, p), "m2*l1*a2*theta2_dot^2*sin(theta1 - theta2)");
        let e = parse(&mut a, "cos(theta1)*cos(theta2) - sin(theta1)*sin(theta2)").unwrap();
        let p = a.present(e);
        assert_eq!(infix(&a, p), "cos(theta1 + theta2)");
    }

    #[test]
    fn gravity_terms_are_collected() {
        let mut a = arena();
        let e = parse(&mut a, "-m1*a1*g*sin(theta1) - m2*l1*g*sin(theta1) + u").unwrap();
        let p = a.present(e);
        assert_eq!(infix(&a, p), "u - g*(m1*a1 + m2*l1)*sin(theta1)");
    }
}
