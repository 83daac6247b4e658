//! Forward-mode differentiation of a tape: every instruction's value and its derivatives along
//! a set of directions in one pass, each load of a seeded symbol starting as a unit vector.
//!
//! This is how a model too large for a symbolic linearisation is linearised at run time (see
//! [`Differentiated`](crate::lagrange::Differentiated)): one pass over the tape of M and f
//! costs about as many operations as there are directions per instruction, where the symbolic
//! Jacobians make a tape several times the size of M and f's, to derive, emit and compile.
//!
//! The rules are those of [`Arena::diff`](super::Arena::diff), so the two agree to rounding:
//! `max` and `min` follow the operand they choose (the first on a tie), a selection its chosen
//! branch, `abs` the sign of its argument (zero at zero), and conditions have no derivative.

use super::arena::{Fun, Sym};
use super::tape::{Op, Slot, TapeRef};
use std::cell::RefCell;

use crate::lanes::{Isa, LaneKernel, run_widest};

/// A tape's outputs and their derivatives along `directions` directions.
#[derive(Clone, PartialEq, Debug, Default)]
pub struct Derivatives {
    /// Number of directions.
    pub directions: usize,
    /// The outputs' values.
    pub values: Vec<f64>,
    /// ∂(output i)/∂(direction d) at `i · directions + d`.
    pub gradients: Vec<f64>,
}

impl Derivatives {
    /// The derivatives of output `i` along every direction.
    pub fn gradient(&self, i: usize) -> &[f64] {
        &self.gradients[i * self.directions..][..self.directions]
    }
}

impl TapeRef<'_> {
    /// Runs the tape with derivatives: `load` gives each loaded symbol's value and the
    /// direction it is seeded along (`None` for a symbol held fixed, such as a parameter).
    /// Values are computed as [`Tape::eval_into`](super::Tape::eval_into) computes them.
    ///
    /// The gradients' arithmetic runs in the widest vector unit the processor has (see
    /// [`run_widest`]): it is most of the work, a multiply-add per direction per instruction.
    pub fn derivatives(
        &self,
        load: &dyn Fn(Sym) -> (f64, Option<usize>),
        directions: usize,
    ) -> Derivatives {
        thread_local! {
            static GRADIENTS: RefCell<Vec<f64>> = const { RefCell::new(Vec::new()) };
        }
        let run = |grads: &mut Vec<f64>| {
            run_widest(Forward {
                tape: *self,
                load,
                directions,
                grads,
            })
        };
        GRADIENTS.with(|cell| match cell.try_borrow_mut() {
            Ok(mut grads) => run(&mut grads),
            // Called from inside `load` (no tape does): a buffer of its own.
            Err(_) => run(&mut Vec::new()),
        })
    }
}

/// [`TapeRef::derivatives`] as a kernel for [`run_widest`], with the thread's buffer of
/// gradients: instruction i's gradient, when it has one, is `grads[i · dirs ..][.. dirs]`. A
/// tape of M and f takes some hundreds of kilobytes; zeroing a fresh buffer at each call was
/// 14 % of a profile.
struct Forward<'a> {
    tape: TapeRef<'a>,
    load: &'a dyn Fn(Sym) -> (f64, Option<usize>),
    directions: usize,
    grads: &'a mut Vec<f64>,
}

impl LaneKernel for Forward<'_> {
    type Output = Derivatives;

    #[inline(always)]
    fn run<I: Isa>(self, _: I) -> Derivatives {
        forward_in(self.tape, self.load, self.directions, self.grads)
    }
}

/// A coefficient and the operand whose gradient it scales.
type Term = (f64, Slot);

/// The pass itself (see [`Forward`]).
#[inline(always)]
fn forward_in(
    tape: TapeRef<'_>,
    load: &dyn Fn(Sym) -> (f64, Option<usize>),
    dirs: usize,
    grads: &mut Vec<f64>,
) -> Derivatives {
    let len = tape.ops.len();
    if grads.len() < len * dirs {
        grads.resize(len * dirs, 0.0);
    }
    let mut values: Vec<f64> = Vec::with_capacity(len);
    // Whether each instruction has a gradient (depends on a seeded symbol).
    let mut active: Vec<bool> = Vec::with_capacity(len);
    for (i, op) in tape.ops.iter().enumerate() {
        let r = |i: Slot| values[i];
        let (v, seed) = match *op {
            Op::Load(s) => load(s),
            _ => (op.value(&r, &|s| load(s).0), None),
        };
        // The gradient as the sum of up to two operands' gradients, each scaled.
        let linear = |ca: f64, a: Slot, cb: f64, b: Slot| [Some((ca, a)), Some((cb, b))];
        let scaled = |ca: f64, a: Slot| [Some((ca, a)), None];
        let rule: [Option<Term>; 2] = match *op {
            Op::Const(_) | Op::Load(_) => [None, None],
            Op::Add(a, b) => linear(1.0, a, 1.0, b),
            Op::Sub(a, b) => linear(1.0, a, -1.0, b),
            Op::Mul(a, b) => linear(r(b), a, r(a), b),
            // q = a/b: ∇q = (∇a − q ∇b)/b.
            Op::Div(a, b) => linear(1.0 / r(b), a, -v / r(b), b),
            Op::Neg(a) => scaled(-1.0, a),
            Op::Powi(a, n) => scaled(f64::from(n) * r(a).powi(n - 1), a),
            // Only the terms of operands with a gradient: ln a of a negative base would be NaN
            // where its exponent is constant.
            Op::Powf(a, b) => {
                let (base, exp) = (r(a), r(b));
                match (active[a], active[b]) {
                    (_, false) => scaled(exp * base.powf(exp - 1.0), a),
                    (false, true) => scaled(v * base.ln(), b),
                    (true, true) => linear(exp * base.powf(exp - 1.0), a, v * base.ln(), b),
                }
            }
            Op::Sqrt(a) => scaled(0.5 / v, a),
            Op::Fun(f, a) => {
                let x = r(a);
                let outer = match f {
                    Fun::Sin => Some(crate::lanes::sin_cos(x).1),
                    Fun::Cos => Some(-crate::lanes::sin_cos(x).0),
                    Fun::Tan => Some(1.0 + v * v),
                    Fun::Exp => Some(v),
                    Fun::Ln => Some(1.0 / x),
                    Fun::Abs => Some(super::sign(x)),
                    Fun::Tanh => Some(1.0 - v * v),
                    // Piecewise constant, like the conditions: no gradient at all, rather than
                    // zero times its argument's (which an infinite one would turn into NaN).
                    Fun::Sign => None,
                };
                outer.map_or([None, None], |c| scaled(c, a))
            }
            Op::Max(a, b) => scaled(1.0, if r(a) >= r(b) { a } else { b }),
            Op::Min(a, b) => scaled(1.0, if r(a) <= r(b) { a } else { b }),
            Op::Select(c, a, b) => scaled(1.0, if r(c) != 0.0 { a } else { b }),
            Op::Cmp(..) | Op::And(..) | Op::Or(..) | Op::Not(..) => [None, None],
        };
        values.push(v);
        let (done, new) = grads.split_at_mut(i * dirs);
        let new = &mut new[..dirs];
        let of = |a: Slot| &done[a * dirs..][..dirs];
        let has_gradient = if let Some(d) = seed {
            assert!(d < dirs, "direction {d} of {dirs}");
            new.fill(0.0);
            new[d] = 1.0;
            true
        } else {
            // Operands without a gradient contribute nothing.
            match rule.map(|term| term.filter(|&(_, a)| active[a])) {
                [None, None] => false,
                [Some((c, a)), None] | [None, Some((c, a))] => {
                    for (n, x) in new.iter_mut().zip(of(a)) {
                        *n = c * x;
                    }
                    true
                }
                [Some((ca, a)), Some((cb, b))] => {
                    for ((n, x), y) in new.iter_mut().zip(of(a)).zip(of(b)) {
                        *n = ca * x + cb * y;
                    }
                    true
                }
            }
        };
        active.push(has_gradient);
    }
    let mut gradients = vec![0.0; tape.outputs.len() * dirs];
    for (g, &o) in gradients.chunks_exact_mut(dirs.max(1)).zip(tape.outputs) {
        if active[o] {
            g.copy_from_slice(&grads[o * dirs..][..dirs]);
        }
    }
    Derivatives {
        directions: dirs,
        values: tape.outputs.iter().map(|&o| values[o]).collect(),
        gradients,
    }
}

#[cfg(test)]
mod tests {
    use super::super::{Arena, SymbolKind, Tape, parse};
    use proptest::prelude::*;

    /// Expressions over x and y exercising every rule, with `p` held fixed.
    const CASES: &[&str] = &[
        "x*y + 3*x^2 - y/x",
        "sin(x)*cos(y) + tan(x*y)",
        "exp(x - y) + ln(x*x + 1) + tanh(y)",
        "sqrt(x*x + y*y + 1) + (x*x + 2)^1.5",
        "abs(x - y) + max(x, y) - min(x*y, 1)",
        "(x + 2)^y + x^p + p^x",
        "if(x > y, x*x, y*p)",
        "x^-3 + 1/(y*y + 1) + (x*p)^4",
        "p*p + 3",
        "(x - 3)^sign(y) + sign(x*y)*y",
    ];

    fn setup(text: &str) -> (Arena, super::super::Id, [super::super::Sym; 3]) {
        let mut a = Arena::new();
        for name in ["x", "y", "p"] {
            a.declare(name, SymbolKind::Free).unwrap();
        }
        let e = parse(&mut a, text).unwrap();
        let s = ["x", "y", "p"].map(|n| a.symbol_named(n).unwrap());
        (a, e, s)
    }

    proptest! {
        /// Against the symbolic derivatives, each tape run by the interpreter: the values bit
        /// for bit, the derivatives to rounding.
        #[test]
        fn forward_mode_agrees_with_symbolic_differentiation(
            x in 0.2..2.0f64, y in -2.0..2.0f64, p in 0.5..1.5f64, case in 0..CASES.len(),
        ) {
            let (mut a, e, [sx, sy, sp]) = setup(CASES[case]);
            let (dx, dy) = (a.diff(e, sx), a.diff(e, sy));
            let symbolic = Tape::build(&mut a, &[e, dx, dy]);
            let tape = Tape::build(&mut a, &[e]);
            let value = |s| if s == sx { x } else if s == sy { y } else if s == sp { p } else { f64::NAN };
            let seed = |s| if s == sx { Some(0) } else if s == sy { Some(1) } else { None };
            let d = tape.view().derivatives(&|s| (value(s), seed(s)), 2);
            let want = symbolic.eval(&value);
            let scale = symbolic.magnitudes(&value);
            prop_assert_eq!(d.values[0].to_bits(), want[0].to_bits());
            for k in 0..2 {
                let err = (d.gradient(0)[k] - want[1 + k]).abs();
                prop_assert!(err <= 1e-14 * scale[1 + k].max(1.0), "{} ∂{k}: {} against {}", CASES[case], d.gradient(0)[k], want[1 + k]);
            }
        }
    }

    #[test]
    fn fixed_symbols_and_constants_have_no_gradient() {
        let (mut a, e, [_, _, sp]) = setup("p*p + 3");
        let tape = Tape::build(&mut a, &[e]);
        let d = tape
            .view()
            .derivatives(&|s| (if s == sp { 2.0 } else { 1.0 }, None), 3);
        assert_eq!(d.values, vec![7.0]);
        assert_eq!(d.gradients, vec![0.0; 3]);
    }

    #[test]
    fn no_directions_gives_the_values_alone() {
        let (mut a, e, _) = setup("x*y + 1");
        let tape = Tape::build(&mut a, &[e, e]);
        let d = tape.view().derivatives(&|_| (2.0, None), 0);
        assert_eq!(d.values, vec![5.0, 5.0]);
        assert!(d.gradients.is_empty());
    }
}
