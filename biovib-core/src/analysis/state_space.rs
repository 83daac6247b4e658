//! The first-order form of a linearisation: `ẋ = A x + G w`, the basis of damped modes, of
//! the integrators' Jacobian and of exact stepping.
//!
//! With every coordinate massive, `x = [q; q̇]` and `A = [[0, I], [−M⁻¹K, −M⁻¹C]]`. Massless
//! coordinates z (zero rows of M; the others r) have no velocity state of their own: their
//! equations `C_zz q̇_z = −K_z q − C_zr q̇_r + B_z w` give `q̇_z = G_q q + G_v q̇_r + G_w w`, so
//! `x = [q; q̇_r]` has `2N − N_z` components, and
//! `M_rr q̈_r = −(K_r + C_rz G_q) q − (C_rr + C_rz G_v) q̇_r + (B_r − C_rz G_w) w`. Its
//! eigenvalues are exactly the finite eigenvalues of the singular pencil.

use nalgebra::{Cholesky, DMatrix};

use super::constraints::{block, split};
use crate::model::LinearSystem;

/// Why a linearisation has no first-order form.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub(crate) enum FormError {
    /// M (of the massive coordinates) is not positive definite.
    MassNotPositiveDefinite,
    /// `C_zz` is singular: some massless coordinate has no damper to fix its velocity.
    MasslessUndamped,
}

/// `ẋ = A x + G w`, and how the velocities of the massless coordinates follow from x and w.
#[derive(Clone, PartialEq, Debug)]
pub(crate) struct FirstOrderForm {
    /// The massive coordinates, ascending.
    pub massive: Vec<usize>,
    /// The massless coordinates, ascending.
    pub massless: Vec<usize>,
    /// State matrix, (N + N_r) square.
    pub a: DMatrix<f64>,
    /// Input matrix: one column per column of the `inputs` given.
    pub g: DMatrix<f64>,
}

/// The first-order form `ẋ = A x + B w` of an unconstrained linearisation, with the inputs
/// `w = [u; u̇; ü]` (a prescribed motion enters through its derivatives too) and the state
/// `x = [q; q̇_r]` (the velocities of the massive coordinates; a massless coordinate's velocity
/// follows from x and w).
#[derive(Clone, PartialEq, Debug)]
pub struct StateSpace {
    /// State matrix A.
    pub a: DMatrix<f64>,
    /// Input matrix B, columns for u, then u̇, then ü.
    pub b: DMatrix<f64>,
    /// The coordinates whose velocities are states, ascending.
    pub massive: Vec<usize>,
}

/// Why a linearisation has no first-order form.
#[derive(Clone, Copy, PartialEq, Eq, Debug, thiserror::Error)]
pub enum StateSpaceError {
    /// M (of the massive coordinates) is not positive definite.
    #[error("the mass matrix is not positive definite")]
    MassNotPositiveDefinite,
    /// Some massless coordinate has no damper to fix its velocity.
    #[error("a massless coordinate has no damper to determine its velocity")]
    MasslessUndamped,
    /// The model has constraints: its state space lives on their tangent space.
    #[error(
        "the model has constraints: its first-order form lives on their tangent space (not written)"
    )]
    Constrained,
}

/// The first-order form of `lin` (see [`StateSpace`]).
pub fn state_space(lin: &LinearSystem) -> Result<StateSpace, StateSpaceError> {
    if lin.constraint_count() > 0 {
        return Err(StateSpaceError::Constrained);
    }
    let form = first_order_form(lin, &input_columns(lin)).map_err(|e| match e {
        FormError::MassNotPositiveDefinite => StateSpaceError::MassNotPositiveDefinite,
        FormError::MasslessUndamped => StateSpaceError::MasslessUndamped,
    })?;
    Ok(StateSpace {
        a: form.a,
        b: form.g,
        massive: form.massive,
    })
}

/// The coordinates whose rows of M are exactly zero (massless by the model's derivation).
pub fn massless_rows(m: &DMatrix<f64>) -> Vec<usize> {
    (0..m.nrows())
        .filter(|&i| m.row(i).iter().all(|&v| v == 0.0))
        .collect()
}

/// The first-order form of `lin` for input columns `inputs` (N rows: generalised forces per
/// unit of each input quantity, e.g. `[B_u B_u̇ B_ü]`).
pub(crate) fn first_order_form(
    lin: &LinearSystem,
    inputs: &DMatrix<f64>,
) -> Result<FirstOrderForm, FormError> {
    let n = lin.m.nrows();
    let (r, z) = split(n, &massless_rows(&lin.m));
    let (nr, nw) = (r.len(), inputs.ncols());
    let dim = n + nr;
    let chol = Cholesky::new(block(&lin.m, &r, &r)).ok_or(FormError::MassNotPositiveDefinite)?;
    let all: Vec<usize> = (0..n).collect();
    // q̇_z = G_q q + G_v q̇_r + G_w w.
    let (gq, gv, gw) = if z.is_empty() {
        (
            DMatrix::zeros(0, n),
            DMatrix::zeros(0, nr),
            DMatrix::zeros(0, nw),
        )
    } else {
        let lu = block(&lin.c, &z, &z).lu();
        let solve = |m: DMatrix<f64>| {
            lu.solve(&m)
                .filter(|x| x.iter().all(|v| v.is_finite()))
                .ok_or(FormError::MasslessUndamped)
        };
        (
            -solve(block(&lin.k, &z, &all))?,
            -solve(block(&lin.c, &z, &r))?,
            solve(block(inputs, &z, &(0..nw).collect::<Vec<_>>()))?,
        )
    };
    let c_rz = block(&lin.c, &r, &z);
    let mut a = DMatrix::zeros(dim, dim);
    let mut g = DMatrix::zeros(dim, nw);
    for (idx, &i) in r.iter().enumerate() {
        a[(i, n + idx)] = 1.0;
    }
    for (idx, &i) in z.iter().enumerate() {
        a.view_mut((i, 0), (1, n)).copy_from(&gq.row(idx));
        a.view_mut((i, n), (1, nr)).copy_from(&gv.row(idx));
        g.row_mut(i).copy_from(&gw.row(idx));
    }
    let kq = -(block(&lin.k, &r, &all) + &c_rz * &gq);
    let cv = -(block(&lin.c, &r, &r) + &c_rz * &gv);
    let bw = block(inputs, &r, &(0..nw).collect::<Vec<_>>()) - &c_rz * &gw;
    a.view_mut((n, 0), (nr, n)).copy_from(&chol.solve(&kq));
    a.view_mut((n, n), (nr, nr)).copy_from(&chol.solve(&cv));
    g.view_mut((n, 0), (nr, nw)).copy_from(&chol.solve(&bw));
    Ok(FirstOrderForm {
        massive: r,
        massless: z,
        a,
        g,
    })
}

/// The input columns `[B_u B_u̇ B_ü]` of a linearisation.
pub(crate) fn input_columns(lin: &LinearSystem) -> DMatrix<f64> {
    let (n, nu) = (lin.m.nrows(), lin.b_u.ncols());
    let mut b = DMatrix::zeros(n, 3 * nu);
    b.columns_mut(0, nu).copy_from(&lin.b_u);
    b.columns_mut(nu, nu).copy_from(&lin.b_ud);
    b.columns_mut(2 * nu, nu).copy_from(&lin.b_udd);
    b
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A Maxwell element: mass m on a spring k to ground, and a damper c in series with a
    /// spring k* (node z massless) also to ground. The eigenvalues of the 3-state form are the
    /// roots of the characteristic polynomial of the standard linear solid.
    #[test]
    fn maxwell_element_eigenvalues() {
        let (m, k, ks, c) = (2.0, 800.0, 500.0, 10.0);
        // Coordinates [x, z]: V = ½k x² + ½k*(x − z)², D = ½c ż².
        let lin = LinearSystem {
            m: DMatrix::from_row_slice(2, 2, &[m, 0.0, 0.0, 0.0]),
            c: DMatrix::from_row_slice(2, 2, &[0.0, 0.0, 0.0, c]),
            k: DMatrix::from_row_slice(2, 2, &[k + ks, -ks, -ks, ks]),
            ..LinearSystem::zeros_generic(nalgebra::Dyn(2), nalgebra::Dyn(0))
        };
        let form = first_order_form(&lin, &DMatrix::zeros(2, 0)).unwrap();
        assert_eq!(form.massless, vec![1]);
        assert_eq!(form.a.shape(), (3, 3));
        // det(sI − A) = s³ + (k*/c) s² + ((k + k*)/m) s + k k*/(m c).
        let e = form.a.complex_eigenvalues();
        for s in e.iter() {
            let p = s * s * s + s * s * (ks / c) + s * ((k + ks) / m) + k * ks / (m * c);
            assert!(p.norm() < 1e-9 * (k * ks / (m * c)), "{s}: {p}");
        }
    }
}
