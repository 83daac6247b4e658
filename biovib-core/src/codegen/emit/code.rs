//! A tape written as straight-line Rust.

use std::collections::HashMap;

use proc_macro2::TokenStream;
use quote::{format_ident, quote};

use crate::codegen::tokens::float_literal;
use crate::symbolic::{CmpOp, Fun, Op, Sym, Tape};

/// How many instructions' temporaries one `let` declares (see [`tape_code`]).
pub const DECLARATION_GROUP: usize = 128;

/// Straight-line statements for a tape, and the expression of each output.
///
/// Constants and loads are written in place; every other instruction becomes one assignment
/// to a temporary. A `sin` and `cos` of the same argument become one `sin_cos` call.
///
/// The temporaries are declared [`DECLARATION_GROUP`] at a time (`let (t0, t1, …);`, then
/// `t0 = …;`) rather than one `let` each: every `let` opens a lexical scope nested in the
/// previous one, and with debug info LLVM's DWARF writer recurses through that nesting — a
/// tape of some ten thousand instructions (the three-dimensional knee) overflows rustc's
/// stack. Grouped declarations keep the depth at a hundredth; the optimised code is the same.
pub fn tape_code(
    tape: &Tape,
    load: &dyn Fn(Sym) -> TokenStream,
) -> (Vec<TokenStream>, Vec<TokenStream>) {
    tape_code_with(tape, load, &float_literal)
}

/// True when every instruction of `tape` has a form on `biovib_core::lanes::Lanes`: no
/// comparison, logic, selection or sign (their results are not numbers of a lane).
pub fn lane_safe(tape: &Tape) -> bool {
    tape.ops.iter().all(|op| {
        !matches!(
            op,
            Op::Cmp(..)
                | Op::And(..)
                | Op::Or(..)
                | Op::Not(..)
                | Op::Select(..)
                | Op::Fun(Fun::Sign, _)
        )
    })
}

/// [`tape_code`] with the constants written by `constant` (`Lanes::splat(c)` for the batched
/// evaluation).
pub fn tape_code_with(
    tape: &Tape,
    load: &dyn Fn(Sym) -> TokenStream,
    constant: &dyn Fn(f64) -> TokenStream,
) -> (Vec<TokenStream>, Vec<TokenStream>) {
    let cos_to_sin = tape.sin_cos_pairs();
    let sin_to_cos: HashMap<usize, usize> = cos_to_sin.iter().map(|(&c, &s)| (s, c)).collect();
    let mut operand: Vec<TokenStream> = Vec::with_capacity(tape.ops.len());
    // Each instruction's temporaries and its assignment, with the instruction's position.
    let mut assignments: Vec<(usize, Vec<proc_macro2::Ident>, TokenStream)> = Vec::new();
    for (i, op) in tape.ops.iter().enumerate() {
        let t = format_ident!("t{}", i);
        let o = |s: usize| operand[s].clone();
        let rhs = match *op {
            Op::Const(c) => {
                operand.push(constant(c));
                continue;
            }
            Op::Load(s) => {
                operand.push(load(s));
                continue;
            }
            Op::Fun(Fun::Sin | Fun::Cos, x)
                if sin_to_cos.contains_key(&i) || cos_to_sin.contains_key(&i) =>
            {
                let (sin, cos) = match sin_to_cos.get(&i) {
                    Some(&c) => (i, c),
                    None => (cos_to_sin[&i], i),
                };
                if i == sin.min(cos) {
                    let (ts, tc) = (format_ident!("t{}", sin), format_ident!("t{}", cos));
                    let x = o(x);
                    assignments.push((
                        i,
                        vec![ts.clone(), tc.clone()],
                        quote!((#ts, #tc) = #x.sin_cos();),
                    ));
                }
                operand.push(quote!(#t));
                continue;
            }
            Op::Add(a, b) => {
                let (a, b) = (o(a), o(b));
                quote!(#a + #b)
            }
            Op::Sub(a, b) => {
                let (a, b) = (o(a), o(b));
                quote!(#a - #b)
            }
            Op::Mul(a, b) => {
                let (a, b) = (o(a), o(b));
                quote!(#a * #b)
            }
            Op::Div(a, b) => {
                let (a, b) = (o(a), o(b));
                quote!(#a / #b)
            }
            Op::Neg(a) => {
                let a = o(a);
                quote!(-#a)
            }
            Op::Powi(a, n) => {
                let a = o(a);
                quote!(#a.powi(#n))
            }
            Op::Powf(a, b) => {
                let (a, b) = (o(a), o(b));
                quote!(#a.powf(#b))
            }
            Op::Sqrt(a) => {
                let a = o(a);
                quote!(#a.sqrt())
            }
            Op::Fun(f, a) => {
                let a = o(a);
                match f {
                    Fun::Sin => quote!(#a.sin()),
                    Fun::Cos => quote!(#a.cos()),
                    Fun::Tan => quote!(#a.tan()),
                    Fun::Exp => quote!(#a.exp()),
                    Fun::Ln => quote!(#a.ln()),
                    Fun::Abs => quote!(#a.abs()),
                    Fun::Tanh => quote!(#a.tanh()),
                    Fun::Sign => {
                        quote!(if #a > 0.0 { 1.0 } else if #a < 0.0 { -1.0 } else { 0.0 * #a })
                    }
                }
            }
            Op::Max(a, b) => {
                let (a, b) = (o(a), o(b));
                quote!(#a.max(#b))
            }
            Op::Min(a, b) => {
                let (a, b) = (o(a), o(b));
                quote!(#a.min(#b))
            }
            Op::Cmp(c, a, b) => {
                let (a, b) = (o(a), o(b));
                match c {
                    CmpOp::Lt => quote!(#a < #b),
                    CmpOp::Le => quote!(#a <= #b),
                    CmpOp::Gt => quote!(#a > #b),
                    CmpOp::Ge => quote!(#a >= #b),
                    CmpOp::Eq => quote!(#a == #b),
                    CmpOp::Ne => quote!(#a != #b),
                }
            }
            Op::And(a, b) => {
                let (a, b) = (o(a), o(b));
                quote!(#a && #b)
            }
            Op::Or(a, b) => {
                let (a, b) = (o(a), o(b));
                quote!(#a || #b)
            }
            Op::Not(a) => {
                let a = o(a);
                quote!(!#a)
            }
            Op::Select(c, a, b) => {
                let (c, a, b) = (o(c), o(a), o(b));
                quote!(if #c { #a } else { #b })
            }
        };
        assignments.push((i, vec![t.clone()], quote!(#t = #rhs;)));
        operand.push(quote!(#t));
    }
    let early = library_calls_and_their_operands(tape);
    // A stable partition keeps each group in tape order, so every operand still comes first.
    let (mut ordered, rest): (Vec<_>, Vec<_>) = assignments.into_iter().partition(|a| early[a.0]);
    ordered.extend(rest);
    let mut stmts = Vec::with_capacity(ordered.len() + ordered.len() / 64 + 1);
    for group in ordered.chunks(DECLARATION_GROUP) {
        let names = group.iter().flat_map(|(_, names, _)| names);
        stmts.push(quote!(let (#(#names,)*);));
        stmts.extend(group.iter().map(|(_, _, assignment)| assignment.clone()));
    }
    let outputs = tape.outputs.iter().map(|&s| operand[s].clone()).collect();
    (stmts, outputs)
}

/// Marks the instructions that call the math library (`sin_cos`, `tan`, `exp`, `ln`, `tanh`,
/// `powf`, `powi`) and everything their arguments need. The emitted code computes these first:
/// a call clobbers every floating-point register, so each temporary alive across it is spilled
/// to the stack and reloaded, and calls scattered through a tape make most temporaries cross
/// one. Their arguments are mostly coordinates and parameters, so little else moves up.
fn library_calls_and_their_operands(tape: &Tape) -> Vec<bool> {
    let mut early: Vec<bool> = tape
        .ops
        .iter()
        .map(|op| {
            matches!(
                op,
                Op::Fun(
                    Fun::Sin | Fun::Cos | Fun::Tan | Fun::Exp | Fun::Ln | Fun::Tanh,
                    _
                ) | Op::Powf(..)
                    | Op::Powi(..)
            )
        })
        .collect();
    for i in (0..tape.ops.len()).rev() {
        if early[i] {
            for s in tape.ops[i].operands() {
                early[s] = true;
            }
        }
    }
    early
}
