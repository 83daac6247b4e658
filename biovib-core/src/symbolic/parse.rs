//! Parser of the infix language written by [`super::print::infix`].
//!
//! Names resolve against the arena's symbol table; an unknown name is an error (declare the
//! symbols first). Grammar, loosest first:
//!
//! ```text
//! sum     := product (('+' | '-') product)*
//! product := unary (('*' | '/') unary)*
//! unary   := '-' unary | power
//! power   := atom ('^' unary)?
//! atom    := number | name | name '(' args ')' | '(' sum ')'
//! cond    := and ('||' and)* ;  and := not ('&&' not)* ;  not := '!' not | '(' cond ')' | sum cmp sum
//! ```

use std::collections::HashMap;

use super::arena::{Arena, CmpOp, Fun, Id, Node};

/// A parse failure with the byte offset where it happened.
#[derive(Clone, PartialEq, Eq, Debug, thiserror::Error)]
#[error("at byte {offset}: {message}")]
pub struct ParseError {
    /// Byte offset in the input.
    pub offset: usize,
    /// What was wrong.
    pub message: String,
}

#[derive(Clone, PartialEq, Debug)]
enum Tok {
    Num(f64),
    Name(String),
    Op(&'static str),
}

fn lex(src: &str) -> Result<Vec<(usize, Tok)>, ParseError> {
    let b = src.as_bytes();
    let mut i = 0;
    let mut out = Vec::new();
    const OPS: [&str; 16] = [
        "<=", ">=", "==", "!=", "&&", "||", "+", "-", "*", "/", "^", "(", ")", ",", "<", ">",
    ];
    while i < b.len() {
        let c = src[i..].chars().next().expect("in bounds");
        if c.is_whitespace() {
            i += c.len_utf8();
            continue;
        }
        if c.is_ascii_digit() || (c == '.' && b.get(i + 1).is_some_and(|d| d.is_ascii_digit())) {
            let start = i;
            while i < b.len() && (b[i].is_ascii_digit() || b[i] == b'.') {
                i += 1;
            }
            if i < b.len() && (b[i] == b'e' || b[i] == b'E') {
                let mut j = i + 1;
                if j < b.len() && (b[j] == b'+' || b[j] == b'-') {
                    j += 1;
                }
                if j < b.len() && b[j].is_ascii_digit() {
                    i = j;
                    while i < b.len() && b[i].is_ascii_digit() {
                        i += 1;
                    }
                }
            }
            let text = &src[start..i];
            let v: f64 = text.parse().map_err(|_| ParseError {
                offset: start,
                message: format!("bad number `{text}`"),
            })?;
            out.push((start, Tok::Num(v)));
            continue;
        }
        // Names are identifiers as in Rust: letters of any script, digits and `_`.
        if c.is_alphabetic() || c == '_' {
            let start = i;
            for ch in src[start..].chars() {
                if ch.is_alphanumeric() || ch == '_' {
                    i += ch.len_utf8();
                } else {
                    break;
                }
            }
            out.push((start, Tok::Name(src[start..i].to_string())));
            continue;
        }
        if c == '!' && b.get(i + 1) != Some(&b'=') {
            out.push((i, Tok::Op("!")));
            i += 1;
            continue;
        }
        match OPS.iter().find(|op| src[i..].starts_with(**op)) {
            Some(op) => {
                out.push((i, Tok::Op(op)));
                i += op.len();
            }
            None => {
                return Err(ParseError {
                    offset: i,
                    message: format!("unexpected character `{c}`"),
                });
            }
        }
    }
    Ok(out)
}

/// Deepest nesting of parentheses, calls, powers and unary minus the parser accepts (deeper
/// text is an error, never a stack overflow).
pub const MAX_NESTING: usize = 256;

/// Parses `src` into `arena`, resolving names against its declared symbols.
pub fn parse(arena: &mut Arena, src: &str) -> Result<Id, ParseError> {
    parse_with(arena, src, &HashMap::new())
}

/// Parses `src`, resolving names first against `names` (named subexpressions, as in a
/// [`Listing`](super::Listing)), then against the arena's symbols.
pub fn parse_with(
    arena: &mut Arena,
    src: &str,
    names: &HashMap<String, Id>,
) -> Result<Id, ParseError> {
    let toks = lex(src)?;
    let mut p = Parser {
        arena,
        names,
        toks,
        pos: 0,
        len: src.len(),
        depth: 0,
    };
    // An expression, or a condition (a named subexpression of a listing can be one: the
    // shared test of a piecewise law).
    let first = match p.sum() {
        Ok(e) if p.pos == p.toks.len() => return Ok(e),
        Ok(_) => p.error("unexpected trailing input"),
        Err(e) => e,
    };
    p.pos = 0;
    p.depth = 0;
    match p.cond() {
        Ok(c) if p.pos == p.toks.len() => Ok(c),
        _ => Err(first),
    }
}

struct Parser<'a> {
    arena: &'a mut Arena,
    names: &'a HashMap<String, Id>,
    toks: Vec<(usize, Tok)>,
    pos: usize,
    len: usize,
    depth: usize,
}

impl Parser<'_> {
    /// Enters one level of nesting.
    fn nest(&mut self) -> Result<(), ParseError> {
        self.depth += 1;
        if self.depth > MAX_NESTING {
            return Err(self.error(&format!(
                "the expression is nested more than {MAX_NESTING} levels deep"
            )));
        }
        Ok(())
    }

    fn peek(&self) -> Option<&Tok> {
        self.toks.get(self.pos).map(|(_, t)| t)
    }

    fn error(&self, message: &str) -> ParseError {
        ParseError {
            offset: self.toks.get(self.pos).map_or(self.len, |(o, _)| *o),
            message: message.to_string(),
        }
    }

    fn eat(&mut self, op: &str) -> bool {
        if matches!(self.peek(), Some(Tok::Op(o)) if *o == op) {
            self.pos += 1;
            true
        } else {
            false
        }
    }

    fn expect(&mut self, op: &str) -> Result<(), ParseError> {
        if self.eat(op) {
            Ok(())
        } else {
            Err(self.error(&format!("expected `{op}`")))
        }
    }

    fn sum(&mut self) -> Result<Id, ParseError> {
        let mut acc = self.product()?;
        loop {
            if self.eat("+") {
                let r = self.product()?;
                acc = self.arena.add2(acc, r);
            } else if self.eat("-") {
                let r = self.product()?;
                acc = self.arena.sub(acc, r);
            } else {
                return Ok(acc);
            }
        }
    }

    fn product(&mut self) -> Result<Id, ParseError> {
        let mut acc = self.unary()?;
        loop {
            if self.eat("*") {
                let r = self.unary()?;
                acc = self.arena.mul2(acc, r);
            } else if self.eat("/") {
                let r = self.unary()?;
                acc = self.arena.div(acc, r);
            } else {
                return Ok(acc);
            }
        }
    }

    fn unary(&mut self) -> Result<Id, ParseError> {
        if self.eat("-") {
            self.nest()?;
            let e = self.unary()?;
            self.depth -= 1;
            return Ok(self.arena.neg(e));
        }
        self.power()
    }

    fn power(&mut self) -> Result<Id, ParseError> {
        let base = self.atom()?;
        if self.eat("^") {
            self.nest()?;
            let e = self.unary()?;
            self.depth -= 1;
            return Ok(self.arena.pow(base, e));
        }
        Ok(base)
    }

    fn args(&mut self, n: usize) -> Result<Vec<Id>, ParseError> {
        self.expect("(")?;
        let mut v = Vec::new();
        for i in 0..n {
            if i > 0 {
                self.expect(",")?;
            }
            v.push(self.sum()?);
        }
        self.expect(")")?;
        Ok(v)
    }

    fn atom(&mut self) -> Result<Id, ParseError> {
        self.nest()?;
        let r = self.atom_inner();
        self.depth -= 1;
        r
    }

    fn atom_inner(&mut self) -> Result<Id, ParseError> {
        match self.peek().cloned() {
            Some(Tok::Num(v)) => {
                self.pos += 1;
                Ok(self.arena.num(v))
            }
            Some(Tok::Op("(")) => {
                self.pos += 1;
                let e = self.sum()?;
                self.expect(")")?;
                Ok(e)
            }
            Some(Tok::Name(name)) => {
                let at = self.pos;
                self.pos += 1;
                let is_call = matches!(self.peek(), Some(Tok::Op("(")));
                if is_call {
                    if let Some(f) = Fun::from_name(&name) {
                        let a = self.args(1)?;
                        return Ok(self.arena.fun(f, a[0]));
                    }
                    match name.as_str() {
                        "sqrt" => {
                            let a = self.args(1)?;
                            return Ok(self.arena.sqrt(a[0]));
                        }
                        "max" | "min" => {
                            let a = self.args(2)?;
                            return Ok(if name == "max" {
                                self.arena.max(a[0], a[1])
                            } else {
                                self.arena.min(a[0], a[1])
                            });
                        }
                        "if" => {
                            self.expect("(")?;
                            let c = self.cond()?;
                            self.expect(",")?;
                            let a = self.sum()?;
                            self.expect(",")?;
                            let b = self.sum()?;
                            self.expect(")")?;
                            return Ok(self.arena.if_then_else(c, a, b));
                        }
                        _ => {}
                    }
                }
                if let Some(&id) = self.names.get(&name) {
                    return Ok(id);
                }
                match self.arena.symbol_named(&name) {
                    Some(s) => Ok(self.arena.sym(s)),
                    None => {
                        self.pos = at;
                        Err(self.error(&format!("unknown name `{name}`")))
                    }
                }
            }
            _ => Err(self.error("expected a number, a name or `(`")),
        }
    }

    fn cond(&mut self) -> Result<Id, ParseError> {
        let mut acc = self.cond_and()?;
        while self.eat("||") {
            let r = self.cond_and()?;
            acc = self.arena.or(acc, r);
        }
        Ok(acc)
    }

    fn cond_and(&mut self) -> Result<Id, ParseError> {
        let mut acc = self.cond_not()?;
        while self.eat("&&") {
            let r = self.cond_not()?;
            acc = self.arena.and(acc, r);
        }
        Ok(acc)
    }

    fn cond_not(&mut self) -> Result<Id, ParseError> {
        if self.eat("!") {
            self.nest()?;
            let c = self.cond_not()?;
            self.depth -= 1;
            return Ok(self.arena.not(c));
        }
        if matches!(self.peek(), Some(Tok::Op("("))) {
            // Either a parenthesised condition or a comparison whose left side starts with `(`.
            let save = self.pos;
            self.pos += 1;
            self.nest()?;
            let inner = self.cond();
            self.depth -= 1;
            if let Ok(c) = inner
                && self.eat(")")
                && !matches!(self.peek(), Some(Tok::Op(o)) if !matches!(*o, "&&" | "||" | "," | ")"))
            {
                return Ok(c);
            }
            self.pos = save;
        }
        let a = self.sum()?;
        let op = match self.peek() {
            Some(Tok::Op("<")) => CmpOp::Lt,
            Some(Tok::Op("<=")) => CmpOp::Le,
            Some(Tok::Op(">")) => CmpOp::Gt,
            Some(Tok::Op(">=")) => CmpOp::Ge,
            Some(Tok::Op("==")) => CmpOp::Eq,
            Some(Tok::Op("!=")) => CmpOp::Ne,
            // A named condition (a listing's shared test) stands for itself.
            _ if matches!(
                self.arena.node(a),
                Node::Cmp(..) | Node::And(..) | Node::Or(..) | Node::Not(..)
            ) =>
            {
                return Ok(a);
            }
            _ => return Err(self.error("expected a comparison")),
        };
        self.pos += 1;
        let b = self.sum()?;
        Ok(self.arena.cmp(op, a, b))
    }
}

#[cfg(test)]
mod tests {
    use super::super::arena::SymbolKind;
    use super::super::print::infix;
    use super::*;

    #[test]
    fn parses_and_prints_back() {
        let mut a = Arena::new();
        for n in ["x", "y", "theta1_dot"] {
            a.declare(n, SymbolKind::Free).unwrap();
        }
        for src in [
            "x + 2*y",
            "-x^2",
            "x/(2*y)",
            "sin(x)^2 + cos(theta1_dot)",
            "if(x < y && !(y >= 2), max(x, y), sqrt(x))",
            "if((x + 1) < 2, 1e-7*x, -3.5)",
            "(-2)^x",
            "1/x^3",
            "x^-y",
            "theta1_dot*x^(-0.5*y)",
            "1/x^(x*y)",
        ] {
            let e = parse(&mut a, src).unwrap();
            let printed = infix(&a, e);
            let again = parse(&mut a, &printed).unwrap();
            assert_eq!(e, again, "{src} -> {printed}");
        }
    }

    /// Deep nesting is an error, never a stack overflow.
    #[test]
    fn a_condition_reads_back() {
        let mut a = Arena::new();
        a.declare("x", SymbolKind::Free).unwrap();
        for src in ["x <= 2", "x/3 - 1 > 0 && !(x == 1)"] {
            let c = parse(&mut a, src).unwrap();
            let text = infix(&a, c);
            assert_eq!(parse(&mut a, &text).unwrap(), c, "{src}");
        }
        // A named condition inside `if`, as a listing's shared test is used.
        let w = parse(&mut a, "x <= 2").unwrap();
        let names = HashMap::from([("w".to_string(), w)]);
        let e = parse_with(&mut a, "if(w, 1, x)", &names).unwrap();
        assert_eq!(e, parse(&mut a, "if(x <= 2, 1, x)").unwrap());
        let err = parse(&mut a, "x <= 2 +").unwrap_err();
        assert!(err.message.contains("expected"), "{err:?}");
    }

    #[test]
    fn deep_nesting_is_refused() {
        let mut a = Arena::new();
        a.declare("x", SymbolKind::Free).unwrap();
        for src in [
            format!("{}x{}", "(".repeat(20_000), ")".repeat(20_000)),
            format!("{}x{}", "sin(".repeat(100_000), ")".repeat(100_000)),
            format!("{}x", "-".repeat(50_000)),
            format!("x{}", "^x".repeat(50_000)),
            format!(
                "if({}x < 1{}, 1, 2)",
                "!(".repeat(50_000),
                ")".repeat(50_000)
            ),
        ] {
            let e = parse(&mut a, &src).unwrap_err();
            assert!(e.message.contains("nested"), "{}", e.message);
        }
        let ok = format!("{}x{}", "(".repeat(200), ")".repeat(200));
        assert!(parse(&mut a, &ok).is_ok());
    }

    #[test]
    fn errors_say_where() {
        let mut a = Arena::new();
        a.declare("x", SymbolKind::Free).unwrap();
        let e = parse(&mut a, "x + zz").unwrap_err();
        assert_eq!(e.offset, 4);
        assert!(e.message.contains("zz"));
        assert!(parse(&mut a, "x +").is_err());
        assert!(parse(&mut a, "x $ 2").is_err());
        assert!(parse(&mut a, "if(x, 1, 2)").is_err());
    }
}
