//! The symbolic core: a hash-consed expression DAG with canonical simplification,
//! differentiation, common-subexpression elimination into a tape, an interpreter and printers.
//!
//! ```
//! use biovib_core::symbolic::{Arena, SymbolKind, Tape, infix, parse};
//!
//! let mut a = Arena::new();
//! a.declare("x", SymbolKind::Free).unwrap();
//! let e = parse(&mut a, "x*x*sin(x) + x^2*sin(x)").unwrap();
//! assert_eq!(infix(&a, e), "2*x^2*sin(x)"); // like terms and powers collected
//! let x = a.symbol_named("x").unwrap();
//! let d = a.diff(e, x);
//! let tape = Tape::build(&mut a, &[e, d]);
//! let v = tape.eval(&|_| 0.5);
//! assert!((v[1] - (2.0 * 2.0 * 0.5 * 0.5f64.sin() + 2.0 * 0.25 * 0.5f64.cos())).abs() < 1e-15);
//! ```

mod arena;
mod diff;
mod expand;
mod forward;
mod horner;
mod node;
mod parse;
mod present;
mod print;
mod tape;

pub use arena::{
    Arena, CmpOp, Fun, Id, MAX_NODES, NameClash, Node, Num, Sym, Symbol, SymbolKind, pow_value,
    sign,
};
pub use expand::EXPANSION_LIMIT;
pub use forward::Derivatives;
pub use parse::{MAX_NESTING, ParseError, parse, parse_with};
pub use present::term_rank;
pub use print::{
    Listing, SHARED_DEPTH, SHARED_SIZE, format_number, infix, latex, latex_listing, latex_name,
    listing, mathml, mathml_listing, mathml_name,
};
pub use tape::{Op, OpCounts, Slot, Tape, TapeRef};
