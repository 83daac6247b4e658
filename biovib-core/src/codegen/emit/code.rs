//! A tape written as straight-line Rust.

use std::collections::HashMap;

use proc_macro2::TokenStream;
use quote::{format_ident, quote};

use crate::codegen::tokens::float_literal;
use crate::symbolic::{CmpOp, Fun, Op, Sym, Tape};

/// How many instructions' temporaries one `let` declares (see [`tape_code`]).
pub const DECLARATION_GROUP: usize = 128;

/// How emitted code computes the sines and cosines of a tape.
#[derive(Clone, Copy)]
pub enum Trig<'a> {
    /// One `sin_cos` per argument: the batched tape, whose values are lanes of states already.
    PerArgument,
    /// The scalar tape: every sine and cosine whose argument needs no library call, [`LANES`]
    /// arguments at a time on `Lanes` of the given `lanes` module (one vectorised polynomial
    /// for up to four angles instead of a library call each; see [`tape_code`]), the others
    /// from its scalar `sin_cos`.
    ///
    /// [`LANES`]: crate::lanes::LANES
    InLanes(&'a TokenStream),
}

/// Straight-line statements for a tape, and the expression of each output.
///
/// Constants and loads are written in place; every other instruction becomes one assignment
/// to a temporary. The sines and cosines whose arguments need no library call (a chain's
/// angles, their sums and differences) are computed first, four arguments at a time on
/// `Lanes` of the module `lanes` (`biovib_core::lanes`): the chains' equations are bound by
/// their trigonometry, and one vectorised polynomial for four angles costs less than one
/// library call, besides leaving the registers alone (a call clobbers them all). Any other
/// `sin` and `cos` of one argument become one call of the module's scalar `sin_cos`, the same
/// polynomial. The values are within one unit in the last place of the library's.
///
/// The temporaries are declared `DECLARATION_GROUP` (128) at a time (`let (t0, t1, …);`, then
/// `t0 = …;`) rather than one `let` each: every `let` opens a lexical scope nested in the
/// previous one, and with debug info LLVM's DWARF writer recurses through that nesting — a
/// tape of some ten thousand instructions (the three-dimensional knee) overflows rustc's
/// stack. Grouped declarations keep the depth at a hundredth; the optimised code is the same.
pub fn tape_code(
    tape: &Tape,
    load: &dyn Fn(Sym) -> TokenStream,
    lanes: &TokenStream,
) -> (Vec<TokenStream>, Vec<TokenStream>) {
    tape_code_with(tape, load, &float_literal, Trig::InLanes(lanes), None)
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

/// The statement that stores output `k` of a tape, given the expression of its value.
pub type OutputWriter<'a> = &'a dyn Fn(usize, &TokenStream) -> TokenStream;

/// [`tape_code`] with the constants written by `constant` (`Lanes::splat_in(isa, c)` for the
/// batched evaluation) and the sines and cosines as `trig` says. With `at_output`, the
/// statement `at_output(k, value)` follows the one that computes output `k` (outputs that are
/// constants or loads come first), so that each output can be stored as soon as it is known.
pub fn tape_code_with(
    tape: &Tape,
    load: &dyn Fn(Sym) -> TokenStream,
    constant: &dyn Fn(f64) -> TokenStream,
    trig: Trig,
    at_output: Option<OutputWriter>,
) -> (Vec<TokenStream>, Vec<TokenStream>) {
    let in_lanes = match trig {
        Trig::InLanes(_) => arguments_without_calls(tape),
        Trig::PerArgument => vec![false; tape.ops.len()],
    };
    // The sines and cosines computed in lanes: each argument with its (temporary, is sine).
    let mut lane_arguments: Vec<(usize, Vec<(usize, bool)>)> = Vec::new();
    let mut lane_member: HashMap<usize, usize> = HashMap::new();
    let cos_to_sin = tape.sin_cos_pairs();
    let sin_to_cos: HashMap<usize, usize> = cos_to_sin.iter().map(|(&c, &s)| (s, c)).collect();
    let mut operand: Vec<TokenStream> = Vec::with_capacity(tape.ops.len());
    // Each instruction's temporaries and its assignment, with the instruction's position.
    let mut assignments: Vec<(usize, Vec<usize>, TokenStream)> = Vec::new();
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
            Op::Fun(f @ (Fun::Sin | Fun::Cos), x) if in_lanes[x] => {
                let member = *lane_member.entry(x).or_insert_with(|| {
                    lane_arguments.push((x, Vec::new()));
                    lane_arguments.len() - 1
                });
                lane_arguments[member].1.push((i, f == Fun::Sin));
                operand.push(quote!(#t));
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
                    let call = match trig {
                        Trig::InLanes(lanes) => quote!(#lanes::sin_cos(#x)),
                        Trig::PerArgument => quote!(#x.sin_cos()),
                    };
                    assignments.push((i, vec![sin, cos], quote!((#ts, #tc) = #call;)));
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
                match (f, trig) {
                    (Fun::Sin, Trig::InLanes(lanes)) => quote!(#lanes::sin_cos(#a).0),
                    (Fun::Cos, Trig::InLanes(lanes)) => quote!(#lanes::sin_cos(#a).1),
                    (Fun::Sin, _) => quote!(#a.sin()),
                    (Fun::Cos, _) => quote!(#a.cos()),
                    (Fun::Tan, _) => quote!(#a.tan()),
                    (Fun::Exp, _) => quote!(#a.exp()),
                    (Fun::Ln, _) => quote!(#a.ln()),
                    (Fun::Abs, _) => quote!(#a.abs()),
                    (Fun::Tanh, _) => quote!(#a.tanh()),
                    (Fun::Sign, _) => {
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
        assignments.push((i, vec![i], quote!(#t = #rhs;)));
        operand.push(quote!(#t));
    }
    // What the lanes' arguments need comes first, then the lanes, then the other library calls
    // and what they need, then the rest; a stable partition keeps each part in tape order, so
    // every operand still comes before its use.
    let mut arguments = vec![false; tape.ops.len()];
    for (x, _) in &lane_arguments {
        arguments[*x] = true;
    }
    let feeds_lanes = and_what_they_need(tape, arguments);
    let early = and_what_they_need(tape, tape.ops.iter().map(calls_library).collect());
    let (mut ordered, rest): (Vec<_>, Vec<_>) =
        assignments.into_iter().partition(|a| feeds_lanes[a.0]);
    if let Trig::InLanes(lanes) = trig {
        for chunk in lane_arguments.chunks(crate::lanes::LANES) {
            ordered.push(lanes_statement(lanes, chunk, &operand));
        }
    }
    let (calls, rest): (Vec<_>, Vec<_>) = rest.into_iter().partition(|a| early[a.0]);
    ordered.extend(calls);
    ordered.extend(rest);
    let mut stmts = Vec::with_capacity(ordered.len() + ordered.len() / 64 + 1);
    // With `at_output`, each output's statement follows the one that computes it; outputs that
    // no statement computes (constants and loads) come first.
    let mut outputs_of: HashMap<usize, Vec<usize>> = HashMap::new();
    if let Some(at_output) = at_output {
        for (k, &slot) in tape.outputs.iter().enumerate() {
            if tape.ops[slot].is_work() {
                outputs_of.entry(slot).or_default().push(k);
            } else {
                stmts.push(at_output(k, &operand[slot]));
            }
        }
    }
    for group in ordered.chunks(DECLARATION_GROUP) {
        let names = group
            .iter()
            .flat_map(|(_, slots, _)| slots.iter().map(|s| format_ident!("t{}", s)));
        stmts.push(quote!(let (#(#names,)*);));
        for (_, slots, assignment) in group {
            stmts.push(assignment.clone());
            if let Some(at_output) = at_output {
                for slot in slots {
                    for &k in outputs_of.get(slot).into_iter().flatten() {
                        stmts.push(at_output(k, &operand[*slot]));
                    }
                }
            }
        }
    }
    let outputs = tape.outputs.iter().map(|&s| operand[s].clone()).collect();
    (stmts, outputs)
}

/// One `Lanes::sin_cos` for up to [`LANES`](crate::lanes::LANES) arguments (the last lanes of
/// a short chunk at 0), assigning each lane's sine and cosine to the temporaries that use them.
fn lanes_statement(
    lanes: &TokenStream,
    chunk: &[(usize, Vec<(usize, bool)>)],
    operand: &[TokenStream],
) -> (usize, Vec<usize>, TokenStream) {
    let padding = crate::lanes::LANES - chunk.len();
    let arguments = chunk
        .iter()
        .map(|(x, _)| operand[*x].clone())
        .chain(std::iter::repeat_n(quote!(0.0), padding));
    let mut slots = Vec::new();
    let mut writes = Vec::new();
    for (lane, (_, uses)) in chunk.iter().enumerate() {
        let lane = crate::codegen::tokens::usize_lit(lane);
        for &(i, is_sine) in uses {
            let t = format_ident!("t{}", i);
            let values = if is_sine { quote!(s) } else { quote!(c) };
            writes.push(quote!(#t = #values[#lane];));
            slots.push(i);
        }
    }
    let statement = quote!({
        let (s, c) = #lanes::Lanes::new([#(#arguments),*]).sin_cos();
        let (s, c) = (s.to_array(), c.to_array());
        #(#writes)*
    });
    // The position only sorts the assignments, which are already in order here.
    (0, slots, statement)
}

/// Marks the slots whose value needs no library call: the arguments of sines and cosines that
/// [`Trig::InLanes`] computes in lanes.
fn arguments_without_calls(tape: &Tape) -> Vec<bool> {
    let mut needs_call = vec![false; tape.ops.len()];
    for (i, op) in tape.ops.iter().enumerate() {
        needs_call[i] = calls_library(op) || op.operands().iter().any(|&s| needs_call[s]);
    }
    needs_call.into_iter().map(|c| !c).collect()
}

/// Whether an instruction calls the math library (`tan`, `exp`, `ln`, `tanh`, `powf`, `powi`)
/// or, in scalar code, takes a sine or cosine from the polynomial in its place. The emitted
/// code computes these and what they need first: a call clobbers every floating-point
/// register, so each temporary alive across it is spilled to the stack and reloaded, and calls
/// scattered through a tape make most temporaries cross one. Their arguments are mostly
/// coordinates and parameters, so little else moves up.
fn calls_library(op: &Op) -> bool {
    matches!(
        op,
        Op::Fun(
            Fun::Sin | Fun::Cos | Fun::Tan | Fun::Exp | Fun::Ln | Fun::Tanh,
            _
        ) | Op::Powf(..)
            | Op::Powi(..)
    )
}

/// The marked instructions and, transitively, every instruction their operands need.
fn and_what_they_need(tape: &Tape, mut marked: Vec<bool>) -> Vec<bool> {
    for i in (0..tape.ops.len()).rev() {
        if marked[i] {
            for s in tape.ops[i].operands() {
                marked[s] = true;
            }
        }
    }
    marked
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::symbolic::{Arena, SymbolKind};

    /// The emitted statements of `tape` as one text, the loads written `x<index>`.
    fn emitted(tape: &Tape) -> String {
        let lanes = quote!(lanes);
        let (stmts, outs) = tape_code(
            tape,
            &|s| {
                let x = format_ident!("x{}", s.index());
                quote!(#x)
            },
            &lanes,
        );
        quote!(#(#stmts)* #(#outs)*).to_string()
    }

    #[test]
    fn call_free_angles_share_one_vectorised_sin_cos_per_four() {
        let mut a = Arena::new();
        let x: Vec<_> = (0..5)
            .map(|i| {
                let s = a.declare(&format!("x{i}"), SymbolKind::Free).unwrap();
                a.sym(s)
            })
            .collect();
        let mut outputs = Vec::new();
        for &xi in &x {
            let (s, c) = (a.sin(xi), a.cos(xi));
            outputs.push(a.mul([s, c]));
        }
        let sum = a.add([x[0], x[1]]);
        outputs.push(a.sin(sum));
        let code = emitted(&Tape::build(&mut a, &outputs));
        // Six arguments: one statement of four lanes and one of two (and two lanes of padding).
        assert_eq!(code.matches("Lanes :: new").count(), 2, "{code}");
        assert_eq!(code.matches("sin_cos").count(), 2, "{code}");
        assert!(
            !code.contains(". sin ()") && !code.contains(". cos ()"),
            "{code}"
        );
        assert_eq!(code.matches("0.0").count(), 2, "{code}");
    }

    #[test]
    fn each_output_is_written_right_after_it_is_computed() {
        let mut a = Arena::new();
        let s = a.declare("x", SymbolKind::Free).unwrap();
        let x = a.sym(s);
        let square = a.mul([x, x]);
        let sum = a.add([square, x]);
        let two = a.num(2.0);
        let tape = Tape::build_unfactored(&mut a, &[sum, two, square]);
        let (stmts, _) = tape_code_with(
            &tape,
            &|_| quote!(x),
            &float_literal,
            Trig::PerArgument,
            Some(&|k, value| {
                let k = format_ident!("out{}", k);
                quote!(#k = #value;)
            }),
        );
        let code: Vec<String> = stmts.iter().map(|s| s.to_string()).collect();
        // The constant first; each computed output right after its statement, the square
        // (which the sum needs) before the sum.
        let at = |text: &str| {
            code.iter()
                .position(|s| s.starts_with(text))
                .unwrap_or_else(|| panic!("{text} in {code:?}"))
        };
        assert_eq!(at("out1 = 2f64"), 0, "{code:?}");
        for k in [0, 2] {
            let slot = tape.outputs[k];
            assert_eq!(
                at(&format!("out{k} = t{slot} ;")),
                at(&format!("t{slot} =")) + 1
            );
        }
        assert!(at("out0 =") > at("out2 ="), "{code:?}");
        assert_eq!(code.iter().filter(|s| s.contains("out")).count(), 3);
    }

    #[test]
    fn a_sine_of_a_library_result_takes_the_scalar_polynomial() {
        let mut a = Arena::new();
        let s = a.declare("x", SymbolKind::Free).unwrap();
        let x = a.sym(s);
        let e = a.fun(Fun::Exp, x);
        let sin_e = a.sin(e);
        let cos_x = a.cos(x);
        let out = a.mul([sin_e, cos_x]);
        let code = emitted(&Tape::build(&mut a, &[out]));
        assert_eq!(code.matches("Lanes :: new").count(), 1, "{code}");
        assert_eq!(code.matches("lanes :: sin_cos (").count(), 1, "{code}");
        assert!(!code.contains(". sin ()"), "{code}");
        assert_eq!(code.matches(". exp ()").count(), 1, "{code}");
    }
}
