//! Automatic-differentiation oracle: the equations of motion assembled from exact derivatives
//! of a model's energies (num-dual hyper-dual numbers on the generic twin of the plain-Rust
//! energy functions), independently of the symbolic engine.
//!
//! With z = (q, q̇, u, u̇, t):
//! - M_ij = ∂²T/∂q̇_i∂q̇_j
//! - f_i = ∂T/∂q_i − Σ_j ∂²T/∂q̇_i∂q_j q̇_j − Σ_k ∂²T/∂q̇_i∂u_k u̇_k − Σ_k ∂²T/∂q̇_i∂u̇_k ü_k
//!   − ∂²T/∂q̇_i∂t − ∂V/∂q_i − ∂D/∂q̇_i
//! - F_k = d/dt(∂T/∂u̇_k) − ∂T/∂u_k + ∂V/∂u_k + ∂D/∂u̇_k
//! - K, C, B: derivatives of r = M q̈ − f, by evaluating all of the above on dual numbers.

// Index loops mirror the formulas' sums.
#![allow(clippy::needless_range_loop)]

use crate::biovib_core::{Energies, Scalar};
use num_dual::{Dual64, DualNum, HyperDual};

/// A point of evaluation over the number type D.
#[derive(Clone, Copy, Debug)]
pub struct Point<D, const N: usize, const NU: usize> {
    /// Coordinates q.
    pub q: [D; N],
    /// Velocities q̇.
    pub v: [D; N],
    /// Accelerations q̈ (for the input forces and the residual).
    pub a: [D; N],
    /// Inputs u.
    pub u: [D; NU],
    /// Input rates u̇.
    pub du: [D; NU],
    /// Input accelerations ü.
    pub ddu: [D; NU],
    /// Time.
    pub t: D,
}

impl<const N: usize, const NU: usize> Point<f64, N, NU> {
    /// The point of state `s` with accelerations `qdd` (rad/s² or m/s² per coordinate).
    pub fn of(s: &crate::State<N, NU>, qdd: &nalgebra::SVector<f64, N>) -> Self {
        Point {
            q: s.q.into(),
            v: s.qd.into(),
            a: (*qdd).into(),
            u: s.u.into(),
            du: s.ud.into(),
            ddu: s.udd.into(),
            t: s.t,
        }
    }
}

/// A variable of z.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Var {
    /// A coordinate.
    Q(usize),
    /// A velocity.
    V(usize),
    /// An input.
    U(usize),
    /// An input rate.
    Du(usize),
    /// Time.
    T,
}

/// Which energy.
#[derive(Clone, Copy, Debug)]
pub enum Which {
    /// T.
    Kinetic,
    /// V.
    Potential,
    /// D.
    Dissipation,
}

fn energy<M, S, const N: usize, const NU: usize>(
    m: &M,
    w: Which,
    q: &[S; N],
    v: &[S; N],
    u: &[S; NU],
    du: &[S; NU],
    t: S,
) -> S
where
    M: Energies<N, NU>,
    S: Scalar,
{
    match w {
        Which::Kinetic => m.kinetic_energy(q, v, u, du, t),
        Which::Potential => m.potential_energy(q, v, u, du, t),
        Which::Dissipation => m.dissipation_function(q, v, u, du, t),
    }
}

/// `∂E/∂a` (b = None) or `∂²E/∂a∂b`, as a D.
fn partial<M, D, const N: usize, const NU: usize>(
    m: &M,
    w: Which,
    z: &Point<D, N, NU>,
    a: Var,
    b: Option<Var>,
) -> D
where
    M: Energies<N, NU>,
    D: DualNum<Primitive = f64> + Copy,
{
    let seed = |x: D, var: Var| {
        let one = D::one();
        let zero = D::zero();
        HyperDual::new(
            x,
            if var == a { one } else { zero },
            if Some(var) == b { one } else { zero },
            zero,
        )
    };
    let q: [HyperDual<D>; N] = std::array::from_fn(|i| seed(z.q[i], Var::Q(i)));
    let v: [HyperDual<D>; N] = std::array::from_fn(|i| seed(z.v[i], Var::V(i)));
    let u: [HyperDual<D>; NU] = std::array::from_fn(|k| seed(z.u[k], Var::U(k)));
    let du: [HyperDual<D>; NU] = std::array::from_fn(|k| seed(z.du[k], Var::Du(k)));
    let t = seed(z.t, Var::T);
    let e = energy(m, w, &q, &v, &u, &du, t);
    if b.is_some() { e.eps1eps2 } else { e.eps1 }
}

/// Equations of motion assembled by the oracle.
pub struct Equations<D, const N: usize, const NU: usize> {
    /// M.
    pub mass: [[D; N]; N],
    /// f.
    pub forcing: [D; N],
    /// The input forces F_u (at the point's accelerations).
    pub input_forces: [D; NU],
    /// r = M q̈ − f.
    pub residual: [D; N],
}

/// M, f, F_u and the residual at `z`, from exact derivatives of `m`'s energies.
pub fn equations<M, D, const N: usize, const NU: usize>(
    m: &M,
    z: &Point<D, N, NU>,
) -> Equations<D, N, NU>
where
    M: Energies<N, NU>,
    D: DualNum<Primitive = f64> + Copy,
{
    use Var::*;
    use Which::*;
    let d1 = |w, a| partial(m, w, z, a, None);
    let d2 = |w, a, b| partial(m, w, z, a, Some(b));
    let mass: [[D; N]; N] =
        std::array::from_fn(|i| std::array::from_fn(|j| d2(Kinetic, V(i), V(j))));
    let forcing: [D; N] = std::array::from_fn(|i| {
        let mut f =
            d1(Kinetic, Q(i)) - d1(Potential, Q(i)) - d1(Dissipation, V(i)) - d2(Kinetic, V(i), T);
        for j in 0..N {
            f -= d2(Kinetic, V(i), Q(j)) * z.v[j];
        }
        for k in 0..NU {
            f -= d2(Kinetic, V(i), U(k)) * z.du[k] + d2(Kinetic, V(i), Du(k)) * z.ddu[k];
        }
        f
    });
    let input_forces: [D; NU] = std::array::from_fn(|k| {
        let mut f = d2(Kinetic, Du(k), T) - d1(Kinetic, U(k))
            + d1(Potential, U(k))
            + d1(Dissipation, Du(k));
        for j in 0..N {
            f += d2(Kinetic, Du(k), Q(j)) * z.v[j] + d2(Kinetic, Du(k), V(j)) * z.a[j];
        }
        for l in 0..NU {
            f += d2(Kinetic, Du(k), U(l)) * z.du[l] + d2(Kinetic, Du(k), Du(l)) * z.ddu[l];
        }
        f
    });
    let residual: [D; N] = std::array::from_fn(|i| {
        let mut r = -forcing[i];
        for j in 0..N {
            r += mass[i][j] * z.a[j];
        }
        r
    });
    Equations {
        mass,
        forcing,
        input_forces,
        residual,
    }
}

/// A variable of the linearisation: the coordinates of z plus ü.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum LinVar {
    /// An acceleration.
    A(usize),
    /// A coordinate.
    Q(usize),
    /// A velocity.
    V(usize),
    /// An input.
    U(usize),
    /// An input rate.
    Du(usize),
    /// An input acceleration.
    Ddu(usize),
}

/// `∂r/∂x` for the residual r = M q̈ − f: one column of K, C or −B.
pub fn residual_derivative<M, const N: usize, const NU: usize>(
    m: &M,
    z: &Point<f64, N, NU>,
    x: LinVar,
) -> [f64; N]
where
    M: Energies<N, NU>,
{
    derivatives(m, z, x).0
}

/// `∂r/∂x` and `∂F_u/∂x` at `z`, by dual numbers over the oracle's equations.
pub fn derivatives<M, const N: usize, const NU: usize>(
    m: &M,
    z: &Point<f64, N, NU>,
    x: LinVar,
) -> ([f64; N], [f64; NU])
where
    M: Energies<N, NU>,
{
    let lift = |v: f64, here: bool| {
        if here {
            Dual64::from(v).derivative()
        } else {
            Dual64::from(v)
        }
    };
    let zd = Point::<Dual64, N, NU> {
        q: std::array::from_fn(|i| lift(z.q[i], x == LinVar::Q(i))),
        v: std::array::from_fn(|i| lift(z.v[i], x == LinVar::V(i))),
        a: std::array::from_fn(|i| lift(z.a[i], x == LinVar::A(i))),
        u: std::array::from_fn(|k| lift(z.u[k], x == LinVar::U(k))),
        du: std::array::from_fn(|k| lift(z.du[k], x == LinVar::Du(k))),
        ddu: std::array::from_fn(|k| lift(z.ddu[k], x == LinVar::Ddu(k))),
        t: lift(z.t, false),
    };
    let e = equations(m, &zd);
    (
        std::array::from_fn(|i| e.residual[i].eps),
        std::array::from_fn(|k| e.input_forces[k].eps),
    )
}

/// The largest |a − b| relative to the largest |b| (norm-wise relative error).
pub fn relative_error(a: &[f64], b: &[f64]) -> f64 {
    relative_error_at_scale(a, b, 0.0)
}

/// As [`relative_error`], relative to at least `scale`: for quantities that are exactly zero
/// symbolically but come out of dual-number arithmetic as the round-off of cancelling terms of
/// size `scale`. NaN when any pair differs by NaN (a NaN on either side), so that no
/// tolerance accepts it.
pub fn relative_error_at_scale(a: &[f64], b: &[f64], scale: f64) -> f64 {
    assert_eq!(a.len(), b.len());
    let diff = a.iter().zip(b).fold(0.0f64, |e, (x, y)| {
        let d = (x - y).abs();
        // `f64::max` would drop a NaN.
        if d > e || d.is_nan() { d } else { e }
    });
    let scale = b.iter().fold(scale, |s, v| s.max(v.abs()));
    if scale > 0.0 { diff / scale } else { diff }
}
