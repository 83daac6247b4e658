//! The nodes of the expression DAG: handles, symbols and their meanings, the functions and
//! comparisons of the model language, and [`Node`] itself. [`super::Arena`] interns them.

/// Handle of an expression node in an [`Arena`](super::Arena).
#[derive(Copy, Clone, PartialEq, Eq, Hash, PartialOrd, Ord, Debug)]
pub struct Id(pub(crate) u32);

impl Id {
    /// Position of the node in its arena (creation order).
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// Handle of a symbol (a named variable) in an [`Arena`](super::Arena).
#[derive(Copy, Clone, PartialEq, Eq, Hash, PartialOrd, Ord, Debug)]
pub struct Sym(pub(crate) u32);

impl Sym {
    /// The symbol at `index` of a symbol table (generated code's tapes refer to their
    /// model's symbols so).
    pub const fn from_index(index: u32) -> Sym {
        Sym(index)
    }

    /// Position of the symbol in its arena's symbol table.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// What a symbol stands for in a mechanical model.
#[derive(Copy, Clone, PartialEq, Eq, Hash, Debug)]
pub enum SymbolKind {
    /// Model parameter number `index` (constant in time).
    Param(usize),
    /// The `order`-th time derivative of generalised coordinate `index` (0: q, 1: q̇, 2: q̈).
    Coord {
        /// Coordinate number.
        index: usize,
        /// Derivative order.
        order: u8,
    },
    /// The `order`-th time derivative of prescribed input `index` (0: u, 1: u̇, 2: ü, …).
    Input {
        /// Input number.
        index: usize,
        /// Derivative order.
        order: u8,
    },
    /// Time t, s.
    Time,
    /// The Lagrange multiplier of constraint `index` (appears only in the constraint forces'
    /// derivatives; constant as far as differentiation goes).
    Multiplier(usize),
    /// A free variable with no mechanical meaning (tests, ad-hoc expressions); constant in time.
    Free,
}

/// A symbol's name and meaning.
#[derive(Clone, PartialEq, Eq, Debug)]
pub struct Symbol {
    /// Name used by the printers and the parser, e.g. `theta1_dot`.
    pub name: String,
    /// Mechanical meaning.
    pub kind: SymbolKind,
}

/// Unary functions of the model language.
#[derive(Copy, Clone, PartialEq, Eq, Hash, PartialOrd, Ord, Debug)]
pub enum Fun {
    /// Sine.
    Sin,
    /// Cosine.
    Cos,
    /// Tangent.
    Tan,
    /// Exponential.
    Exp,
    /// Natural logarithm.
    Ln,
    /// Absolute value.
    Abs,
    /// Hyperbolic tangent.
    Tanh,
    /// −1, 0 or 1; the derivative of `abs`.
    Sign,
}

impl Fun {
    /// Name in the infix language.
    pub fn name(self) -> &'static str {
        match self {
            Fun::Sin => "sin",
            Fun::Cos => "cos",
            Fun::Tan => "tan",
            Fun::Exp => "exp",
            Fun::Ln => "ln",
            Fun::Abs => "abs",
            Fun::Tanh => "tanh",
            Fun::Sign => "sign",
        }
    }

    /// The function with this infix name, if any (`sqrt` is a power, not a `Fun`).
    pub fn from_name(name: &str) -> Option<Fun> {
        Some(match name {
            "sin" => Fun::Sin,
            "cos" => Fun::Cos,
            "tan" => Fun::Tan,
            "exp" => Fun::Exp,
            "ln" => Fun::Ln,
            "abs" => Fun::Abs,
            "tanh" => Fun::Tanh,
            "sign" => Fun::Sign,
            _ => return None,
        })
    }

    /// Numerical value, with Rust's `f64` semantics.
    pub fn apply(self, x: f64) -> f64 {
        match self {
            Fun::Sin => x.sin(),
            Fun::Cos => x.cos(),
            Fun::Tan => x.tan(),
            Fun::Exp => x.exp(),
            Fun::Ln => x.ln(),
            Fun::Abs => x.abs(),
            Fun::Tanh => x.tanh(),
            Fun::Sign => sign(x),
        }
    }
}

/// −1, 0 or 1 (NaN stays NaN). Unlike `f64::signum`, zero maps to zero.
pub fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        x * 0.0
    }
}

/// Comparison operators of conditions.
#[derive(Copy, Clone, PartialEq, Eq, Hash, PartialOrd, Ord, Debug)]
pub enum CmpOp {
    /// `<`
    Lt,
    /// `<=`
    Le,
    /// `>`
    Gt,
    /// `>=`
    Ge,
    /// `==`
    Eq,
    /// `!=`
    Ne,
}

impl CmpOp {
    /// Operator text, as in Rust and in the infix language.
    pub fn symbol(self) -> &'static str {
        match self {
            CmpOp::Lt => "<",
            CmpOp::Le => "<=",
            CmpOp::Gt => ">",
            CmpOp::Ge => ">=",
            CmpOp::Eq => "==",
            CmpOp::Ne => "!=",
        }
    }

    /// Evaluates the comparison.
    pub fn apply(self, a: f64, b: f64) -> bool {
        match self {
            CmpOp::Lt => a < b,
            CmpOp::Le => a <= b,
            CmpOp::Gt => a > b,
            CmpOp::Ge => a >= b,
            CmpOp::Eq => a == b,
            CmpOp::Ne => a != b,
        }
    }
}

/// A number stored by its bits so that nodes can be hashed; `-0.0` is normalised to `0.0`.
#[derive(Copy, Clone, PartialEq, Eq, Hash, Debug)]
pub struct Num(u64);

impl Num {
    pub(crate) fn new(v: f64) -> Num {
        Num(if v == 0.0 { 0.0f64 } else { v }.to_bits())
    }

    /// The value.
    pub fn value(self) -> f64 {
        f64::from_bits(self.0)
    }
}

/// One node of the DAG. Operands are [`Id`]s of nodes created earlier.
#[derive(Clone, PartialEq, Eq, Hash, Debug)]
pub enum Node {
    /// A number.
    Num(Num),
    /// A symbol.
    Sym(Sym),
    /// Sum of ≥ 2 operands; a numeric operand, if any, comes first.
    Add(Box<[Id]>),
    /// Product of ≥ 2 operands; a numeric coefficient, if any, comes first.
    Mul(Box<[Id]>),
    /// `base ^ exponent`.
    Pow(Id, Id),
    /// A unary function.
    Fun(Fun, Id),
    /// Larger of two values.
    Max(Id, Id),
    /// Smaller of two values.
    Min(Id, Id),
    /// A comparison (boolean: 1 or 0).
    Cmp(CmpOp, Id, Id),
    /// Both conditions hold.
    And(Id, Id),
    /// Either condition holds.
    Or(Id, Id),
    /// The condition does not hold.
    Not(Id),
    /// `if cond { then } else { otherwise }`.
    If(Id, Id, Id),
}
