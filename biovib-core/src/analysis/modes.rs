//! Natural frequencies and mode shapes of a linearised model.
//!
//! Undamped: the generalised symmetric eigenproblem `K φ = ω² M φ`, solved through the Cholesky
//! factor `M = L Lᵀ` as the standard problem `L⁻¹ K L⁻ᵀ v = ω² v`, `φ = L⁻ᵀ v`, so that the
//! shapes come out mass-normalised (`Φᵀ M Φ = I`, `Φᵀ K Φ = diag ω²`). Damped: the eigenvalues of
//! the first-order system `[q̇; q̈] = [[0, I], [−M⁻¹K, −M⁻¹C]] [q; q̇]`.
//!
//! Massless coordinates z make M singular. Undamped modes then come after static condensation
//! of z (`K_c = K_rr − K_rz K_zz⁻¹ K_zr`, the massless coordinates following the others
//! quasi-statically: the limit of vanishing damping); damped modes are the eigenvalues of the
//! first-order form with z's velocities eliminated (see `state_space`), i.e. the finite
//! eigenvalues of the singular problem.

use super::symmetric_eigen::symmetric_eigen;
use nalgebra::allocator::Allocator;
use nalgebra::{
    Cholesky, DMatrix, DefaultAllocator, Dim, DimDiff, DimSub, OMatrix, OVector, SymmetricEigen, U1,
};

/// Why a modal analysis failed.
#[derive(Clone, PartialEq, Debug, thiserror::Error)]
pub enum ModalError {
    /// M is singular or indefinite (or not finite).
    #[error("the mass matrix is not positive definite, so there are no vibration modes")]
    MassNotPositiveDefinite,
    /// K has a negative direction: the state is not a stable equilibrium.
    #[error(
        "the equilibrium is unstable: mode {mode} has ω² = {omega_squared:.6e} rad²/s² < 0 \
         (a negative stiffness direction)"
    )]
    Unstable {
        /// Mode number, 1-based, in ascending order of ω².
        mode: usize,
        /// Its eigenvalue, rad²/s².
        omega_squared: f64,
    },
    /// K or C has non-finite entries.
    #[error("the stiffness or damping matrix has non-finite entries")]
    NotFinite,
    /// M⁻¹K or M⁻¹C overflows (masses vanishingly small against the stiffnesses).
    #[error(
        "the stiffness or damping over the masses overflows the floating-point range (masses too small?)"
    )]
    Overflow,
    /// Matrices of different sizes.
    #[error("the matrices have inconsistent sizes")]
    Shape,
    /// The stiffness block on the massless coordinates is singular: they cannot be condensed
    /// statically (a massless coordinate held by dampers alone).
    #[error(
        "the massless coordinates have no stiffness of their own (singular K_zz), so they cannot \
         be condensed for undamped modes"
    )]
    MasslessWithoutStiffness,
    /// The damping block on the massless coordinates is singular: their velocities are not
    /// determined, and the damped modes are not defined.
    #[error(
        "a massless coordinate has no damper (singular C_zz): the damped modes of this model are not defined"
    )]
    MasslessUndamped,
    /// The constraints' Jacobian has lost rank at the equilibrium.
    #[error(
        "the constraints are dependent at the equilibrium: their Jacobian has rank {rank}, not {count}"
    )]
    DependentConstraints {
        /// Numerical rank of Φ_q.
        rank: usize,
        /// Number of constraints.
        count: usize,
    },
    /// M or K is not symmetric (a linearisation away from equilibrium, or non-conservative
    /// forces): the undamped modes of a symmetric problem do not apply.
    #[error(
        "the {0} matrix is not symmetric (relative asymmetry {1:.1e}); undamped modes need symmetric M and K"
    )]
    NotSymmetric(&'static str, f64),
}

/// Undamped modes, in ascending order of frequency.
#[derive(Clone, PartialEq, Debug)]
pub struct Modes {
    /// Natural angular frequencies ω, rad/s.
    pub omega: Vec<f64>,
    /// Natural frequencies f = ω / 2π, Hz.
    pub freq_hz: Vec<f64>,
    /// Mass-normalised mode shapes, one column per mode; the largest component of each is
    /// positive.
    pub shapes: DMatrix<f64>,
}

/// One complex mode of a damped system.
#[derive(Clone, Copy, PartialEq, Debug)]
pub struct DampedMode {
    /// Undamped natural angular frequency |λ|, rad/s.
    pub omega_n: f64,
    /// Damping ratio ζ = −Re λ / |λ|.
    pub zeta: f64,
    /// Damped angular frequency |Im λ|, rad/s.
    pub omega_d: f64,
}

/// Eigenvalues of a damped system.
#[derive(Clone, PartialEq, Debug)]
pub struct DampedModes {
    /// Oscillating modes (complex pairs, one entry each), ascending ω_n.
    pub modes: Vec<DampedMode>,
    /// Real eigenvalues (overdamped motions), 1/s, ascending magnitude.
    pub real_roots: Vec<f64>,
}

/// Relative size below which a negative eigenvalue counts as zero (a rigid-body mode).
const ZERO_EIGENVALUE: f64 = 1e-10;

/// Undamped modes of `K φ = ω² M φ`.
pub fn undamped_modes(m: &DMatrix<f64>, k: &DMatrix<f64>) -> Result<Modes, ModalError> {
    undamped_modes_of(m, k)
}

/// Undamped modes of `K φ = ω² M φ` for matrices of any dimension type: static sizes
/// (`SMatrix<f64, N, N>`, what a compiled model's linearisation gives) keep the whole
/// eigenproblem on the stack. A diagonal M (every off-diagonal entry zero) is scaled by
/// `M^{-1/2}` instead of factored.
pub fn undamped_modes_of<D>(
    m: &OMatrix<f64, D, D>,
    k: &OMatrix<f64, D, D>,
) -> Result<Modes, ModalError>
where
    D: DimSub<U1>,
    DefaultAllocator: Allocator<D, D> + Allocator<D> + Allocator<DimDiff<D, U1>>,
{
    let n = m.nrows();
    // Dynamic sizes may disagree (static ones cannot).
    if m.ncols() != n || k.shape() != m.shape() {
        return Err(ModalError::Shape);
    }
    if n == 0 {
        return Ok(Modes {
            omega: Vec::new(),
            freq_hz: Vec::new(),
            shapes: DMatrix::zeros(0, 0),
        });
    }
    let (whitening, a) = standard_form(m, k)?;
    let (values, vectors) = eigen(a, true);
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&i, &j| values[i].total_cmp(&values[j]));
    let (rows, cols) = m.shape_generic();
    let mut shapes = OMatrix::<f64, D, D>::zeros_generic(rows, cols);
    let mut omega = Vec::with_capacity(n);
    for (col, &i) in order.iter().enumerate() {
        omega.push(values[i]);
        shapes.set_column(col, &vectors.column(i));
    }
    stable_frequencies(&mut omega)?;
    whitening.restore(&mut shapes)?;
    for mut phi in shapes.column_iter_mut() {
        let largest = phi
            .iter()
            .copied()
            .fold(0.0f64, |b, x| if x.abs() > b.abs() { x } else { b });
        if largest < 0.0 {
            phi.neg_mut();
        }
    }
    let freq_hz = omega.iter().map(|w| w / std::f64::consts::TAU).collect();
    Ok(Modes {
        omega,
        freq_hz,
        shapes: DMatrix::from_column_slice(n, n, shapes.as_slice()),
    })
}

/// The natural angular frequencies ω (rad/s, ascending) of `K φ = ω² M φ` without the mode
/// shapes: the eigenvalues alone, which cost about a third of the full decomposition (what a
/// population study needs). Same checks and errors as [`undamped_modes_of`].
pub fn natural_frequencies_of<D>(
    m: &OMatrix<f64, D, D>,
    k: &OMatrix<f64, D, D>,
) -> Result<Vec<f64>, ModalError>
where
    D: DimSub<U1>,
    DefaultAllocator: Allocator<D, D> + Allocator<D> + Allocator<DimDiff<D, U1>>,
{
    if m.ncols() != m.nrows() || k.shape() != m.shape() {
        return Err(ModalError::Shape);
    }
    if m.nrows() == 0 {
        return Ok(Vec::new());
    }
    let (_, a) = standard_form(m, k)?;
    let mut omega: Vec<f64> = eigen(a, false).0.iter().copied().collect();
    omega.sort_by(f64::total_cmp);
    stable_frequencies(&mut omega)?;
    Ok(omega)
}

/// The eigenvalues (unordered) of the symmetric `a` and, with `vectors`, its unit
/// eigenvectors as columns (otherwise scratch): the small-matrix solver of
/// [`symmetric_eigen`], nalgebra's should that one not converge.
fn eigen<D>(mut a: OMatrix<f64, D, D>, vectors: bool) -> (OVector<f64, D>, OMatrix<f64, D, D>)
where
    D: DimSub<U1>,
    DefaultAllocator: Allocator<D, D> + Allocator<D> + Allocator<DimDiff<D, U1>>,
{
    let (rows, _) = a.shape_generic();
    let mut values = OVector::<f64, D>::zeros_generic(rows, U1);
    let mut off = OVector::<f64, D>::zeros_generic(rows, U1);
    let lower = a.clone();
    if symmetric_eigen(
        a.as_mut_slice(),
        values.as_mut_slice(),
        off.as_mut_slice(),
        vectors,
    ) {
        return (values, a);
    }
    let eig = SymmetricEigen::new(lower);
    (eig.eigenvalues, eig.eigenvectors)
}

/// The change of coordinates and the standard problem's matrix.
type StandardForm<D> = (Whitening<D>, OMatrix<f64, D, D>);

/// The checks of an undamped eigenproblem and its standard form `W⁻¹ K W⁻ᵀ` (symmetric).
fn standard_form<D>(
    m: &OMatrix<f64, D, D>,
    k: &OMatrix<f64, D, D>,
) -> Result<StandardForm<D>, ModalError>
where
    D: Dim,
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    // Folds without an early exit: these vectorise, and the matrices are small.
    if !m.as_slice().iter().fold(true, |ok, v| ok & v.is_finite()) {
        return Err(ModalError::MassNotPositiveDefinite);
    }
    if !k.as_slice().iter().fold(true, |ok, v| ok & v.is_finite()) {
        return Err(ModalError::NotFinite);
    }
    for (name, x) in [("mass", m), ("stiffness", k)] {
        let asym = asymmetry(x);
        if asym > 1e-9 {
            return Err(ModalError::NotSymmetric(name, asym));
        }
    }
    let whitening = Whitening::of(m)?;
    // Only the lower triangle is exact, and only it is read by the eigen-solvers.
    let a = whitening.apply(k)?;
    // An eigen-solver fed a non-finite matrix never converges: stop here instead.
    if !a.as_slice().iter().fold(true, |ok, v| ok & v.is_finite()) {
        return Err(ModalError::Overflow);
    }
    Ok((whitening, a))
}

/// Ascending eigenvalues ω² turned into ω in place; a negative one beyond rounding (relative
/// to the largest) is an unstable direction.
fn stable_frequencies(omega_squared: &mut [f64]) -> Result<(), ModalError> {
    let scale = omega_squared.iter().fold(0.0f64, |s, v| s.max(v.abs()));
    for (i, w) in omega_squared.iter_mut().enumerate() {
        if *w < -ZERO_EIGENVALUE * scale.max(1.0) {
            return Err(ModalError::Unstable {
                mode: i + 1,
                omega_squared: *w,
            });
        }
        *w = w.max(0.0).sqrt();
    }
    Ok(())
}

/// Largest `|xᵢⱼ − xⱼᵢ|` relative to the largest entry.
fn asymmetry<D: Dim>(x: &OMatrix<f64, D, D>) -> f64
where
    DefaultAllocator: Allocator<D, D>,
{
    let n = x.nrows();
    let v = x.as_slice();
    let mut worst = 0.0f64;
    for j in 0..n {
        for i in j + 1..n {
            worst = worst.max((v[i + j * n] - v[j + i * n]).abs());
        }
    }
    worst / v.iter().fold(f64::MIN_POSITIVE, |b, x| b.max(x.abs()))
}

/// Whether the `n × n` matrix stored column-major in `entries` has every off-diagonal entry
/// zero.
pub(super) fn is_diagonal(entries: &[f64], n: usize) -> bool {
    (0..n).all(|j| {
        let column = &entries[j * n..(j + 1) * n];
        column[..j]
            .iter()
            .chain(&column[j + 1..])
            .all(|&v| v == 0.0)
    })
}

/// The change of coordinates `v = Wᵀ φ` with `M = W Wᵀ` that turns `K φ = ω² M φ` into the
/// standard problem `W⁻¹ K W⁻ᵀ v = ω² v`.
enum Whitening<D: Dim>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    /// `W = diag(√mᵢ)`: stored as `1/√mᵢ`.
    Diagonal(OVector<f64, D>),
    /// `W = L`, the Cholesky factor.
    Cholesky(OMatrix<f64, D, D>),
}

impl<D: Dim> Whitening<D>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    fn of(m: &OMatrix<f64, D, D>) -> Result<Self, ModalError> {
        let n = m.nrows();
        if is_diagonal(m.as_slice(), n) {
            let d = m.map_diagonal(|v| v);
            if d.iter().any(|&v| v <= 0.0 || !v.is_finite()) {
                return Err(ModalError::MassNotPositiveDefinite);
            }
            Ok(Whitening::Diagonal(d.map(|v| 1.0 / v.sqrt())))
        } else {
            let chol = Cholesky::new(m.clone()).ok_or(ModalError::MassNotPositiveDefinite)?;
            Ok(Whitening::Cholesky(chol.unpack()))
        }
    }

    /// `W⁻¹ K W⁻ᵀ` (its lower triangle exact; the upper one to rounding).
    fn apply(&self, k: &OMatrix<f64, D, D>) -> Result<OMatrix<f64, D, D>, ModalError> {
        match self {
            Whitening::Diagonal(s) => {
                let (rows, cols) = k.shape_generic();
                Ok(OMatrix::from_fn_generic(rows, cols, |i, j| {
                    s[i] * k[(i, j)] * s[j]
                }))
            }
            Whitening::Cholesky(l) => {
                let x = l
                    .solve_lower_triangular(k)
                    .ok_or(ModalError::MassNotPositiveDefinite)?;
                l.solve_lower_triangular(&x.transpose())
                    .ok_or(ModalError::MassNotPositiveDefinite)
            }
        }
    }

    /// `φ = W⁻ᵀ v`, column by column of `shapes`, in place.
    fn restore(&self, shapes: &mut OMatrix<f64, D, D>) -> Result<(), ModalError> {
        match self {
            Whitening::Diagonal(s) => {
                for mut col in shapes.column_iter_mut() {
                    col.component_mul_assign(s);
                }
                Ok(())
            }
            Whitening::Cholesky(l) => {
                if l.tr_solve_lower_triangular_mut(shapes) {
                    Ok(())
                } else {
                    Err(ModalError::MassNotPositiveDefinite)
                }
            }
        }
    }
}

/// Undamped modes with the coordinates `massless` condensed statically: the modes of
/// `(M_rr, K_rr − K_rz K_zz⁻¹ K_zr)`, their shapes extended by `φ_z = −K_zz⁻¹ K_zr φ_r` (still
/// mass-normalised: z carries no mass).
pub fn condensed_undamped_modes(
    m: &DMatrix<f64>,
    k: &DMatrix<f64>,
    massless: &[usize],
) -> Result<Modes, ModalError> {
    use super::constraints::{block, split};
    let n = m.nrows();
    if m.ncols() != n || k.shape() != (n, n) || massless.iter().any(|&i| i >= n) {
        return Err(ModalError::Shape);
    }
    if k.iter().any(|v| !v.is_finite()) {
        return Err(ModalError::NotFinite);
    }
    let (r, z) = split(n, massless);
    let lu = block(k, &z, &z).lu();
    let follow = lu
        .solve(&block(k, &z, &r))
        .filter(|x| x.iter().all(|v| v.is_finite()))
        .ok_or(ModalError::MasslessWithoutStiffness)?;
    let condensed = block(k, &r, &r) - block(k, &r, &z) * &follow;
    let modes = undamped_modes(&block(m, &r, &r), &condensed)?;
    let mut shapes = DMatrix::zeros(n, modes.omega.len());
    let tail = -&follow * &modes.shapes;
    for (idx, &i) in r.iter().enumerate() {
        shapes.row_mut(i).copy_from(&modes.shapes.row(idx));
    }
    for (idx, &i) in z.iter().enumerate() {
        shapes.row_mut(i).copy_from(&tail.row(idx));
    }
    Ok(Modes { shapes, ..modes })
}

/// Complex modes of `M q̈ + C q̇ + K q = 0`.
pub fn damped_modes(
    m: &DMatrix<f64>,
    c: &DMatrix<f64>,
    k: &DMatrix<f64>,
) -> Result<DampedModes, ModalError> {
    let n = m.nrows();
    if m.ncols() != n || k.shape() != (n, n) || c.shape() != (n, n) {
        return Err(ModalError::Shape);
    }
    if c.iter().chain(k.iter()).any(|v| !v.is_finite()) {
        return Err(ModalError::NotFinite);
    }
    if n == 0 {
        return Ok(DampedModes {
            modes: Vec::new(),
            real_roots: Vec::new(),
        });
    }
    use super::state_space::{FormError, first_order_form};
    let lin = crate::model::LinearSystem {
        m: m.clone(),
        c: c.clone(),
        k: k.clone(),
        ..crate::model::LinearSystem::zeros_generic(nalgebra::Dyn(n), nalgebra::Dyn(0))
    };
    let a = match first_order_form(&lin, &DMatrix::zeros(n, 0)) {
        Ok(form) => form.a,
        Err(FormError::MassNotPositiveDefinite) => return Err(ModalError::MassNotPositiveDefinite),
        Err(FormError::MasslessUndamped) => return Err(ModalError::MasslessUndamped),
    };
    if a.iter().any(|v| !v.is_finite()) {
        return Err(ModalError::Overflow);
    }
    let eigenvalues = a.complex_eigenvalues();
    let scale = eigenvalues
        .iter()
        .fold(0.0f64, |s, z| s.max(z.norm()))
        .max(1e-300);
    let mut modes = Vec::new();
    let mut real_roots = Vec::new();
    for z in eigenvalues.iter() {
        if z.im.abs() <= 1e-12 * scale {
            real_roots.push(z.re);
        } else if z.im > 0.0 {
            let omega_n = z.norm();
            modes.push(DampedMode {
                omega_n,
                zeta: -z.re / omega_n,
                omega_d: z.im,
            });
        }
    }
    modes.sort_by(|a, b| a.omega_n.total_cmp(&b.omega_n));
    real_roots.sort_by(|a, b| a.abs().total_cmp(&b.abs()));
    Ok(DampedModes { modes, real_roots })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_masses_three_springs() {
        // m = 1, k = 1 between walls: ω² = 1 and 3.
        let m = DMatrix::identity(2, 2);
        let k = DMatrix::from_row_slice(2, 2, &[2.0, -1.0, -1.0, 2.0]);
        let modes = undamped_modes(&m, &k).unwrap();
        assert!((modes.omega[0] - 1.0).abs() < 1e-14);
        assert!((modes.omega[1] - 3f64.sqrt()).abs() < 1e-14);
        let phi = &modes.shapes;
        let mm = phi.transpose() * &m * phi;
        assert!((mm - DMatrix::identity(2, 2)).norm() < 1e-14);
        // The in-phase mode first, both components positive.
        assert!(phi[(0, 0)] > 0.0 && phi[(1, 0)] > 0.0);
    }

    #[test]
    fn diagonal_and_factored_paths_agree() {
        // A diagonal M takes the scaling path; the same M with a vanishing coupling (1e-300)
        // takes the Cholesky path: the modes must agree to rounding, in static and dynamic
        // sizes, and the frequencies alone must equal the full decomposition's.
        let m =
            nalgebra::SMatrix::<f64, 3, 3>::from_diagonal(&nalgebra::Vector3::new(0.5, 2.0, 7.0));
        let k = nalgebra::SMatrix::<f64, 3, 3>::new(
            3.0e4, -1.0e4, 0.0, -1.0e4, 2.5e4, -1.5e4, 0.0, -1.5e4, 1.5e4,
        );
        let fast = undamped_modes_of(&m, &k).unwrap();
        let mut coupled = DMatrix::from_column_slice(3, 3, m.as_slice());
        coupled[(0, 1)] = 1e-300;
        coupled[(1, 0)] = 1e-300;
        let general =
            undamped_modes(&coupled, &DMatrix::from_column_slice(3, 3, k.as_slice())).unwrap();
        for (a, b) in fast.omega.iter().zip(&general.omega) {
            assert!((a - b).abs() <= 1e-12 * b, "{a} vs {b}");
        }
        assert!((&fast.shapes - &general.shapes).amax() <= 1e-12 * general.shapes.amax());
        let phi = &fast.shapes;
        let md = DMatrix::from_column_slice(3, 3, m.as_slice());
        assert!((phi.transpose() * &md * phi - DMatrix::identity(3, 3)).amax() < 1e-13);
        let only = natural_frequencies_of(&m, &k).unwrap();
        for (a, b) in only.iter().zip(&fast.omega) {
            assert!((a - b).abs() <= 1e-12 * b, "{a} vs {b}");
        }
        // Dynamic sizes that disagree are an error, not a panic.
        let (m3, k2) = (
            DMatrix::<f64>::identity(3, 3),
            DMatrix::<f64>::identity(2, 2),
        );
        assert_eq!(undamped_modes_of(&m3, &k2).unwrap_err(), ModalError::Shape);
        assert_eq!(
            natural_frequencies_of(&m3, &k2).unwrap_err(),
            ModalError::Shape
        );
        let negative =
            nalgebra::SMatrix::<f64, 3, 3>::from_diagonal(&nalgebra::Vector3::new(0.5, -2.0, 7.0));
        assert_eq!(
            undamped_modes_of(&negative, &k).unwrap_err(),
            ModalError::MassNotPositiveDefinite
        );
    }

    #[test]
    fn unstable_and_singular() {
        let m = DMatrix::identity(2, 2);
        let k = DMatrix::from_row_slice(2, 2, &[-1.0, 0.0, 0.0, 4.0]);
        assert_eq!(
            undamped_modes(&m, &k).unwrap_err(),
            ModalError::Unstable {
                mode: 1,
                omega_squared: -1.0
            }
        );
        let m = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 0.0]);
        assert_eq!(
            undamped_modes(&m, &k).unwrap_err(),
            ModalError::MassNotPositiveDefinite
        );
    }

    #[test]
    fn single_damped_oscillator() {
        let (m, c, k) = (
            DMatrix::from_element(1, 1, 2.0),
            DMatrix::from_element(1, 1, 0.4),
            DMatrix::from_element(1, 1, 50.0),
        );
        let d = damped_modes(&m, &c, &k).unwrap();
        let wn = 5.0;
        let zeta = 0.4 / (2.0 * (50.0f64 * 2.0).sqrt());
        assert!((d.modes[0].omega_n - wn).abs() < 1e-12);
        assert!((d.modes[0].zeta - zeta).abs() < 1e-12);
        assert!((d.modes[0].omega_d - wn * (1.0 - zeta * zeta).sqrt()).abs() < 1e-12);
        // Overdamped: two real roots.
        let c = DMatrix::from_element(1, 1, 100.0);
        let d = damped_modes(&m, &c, &k).unwrap();
        assert!(d.modes.is_empty());
        assert_eq!(d.real_roots.len(), 2);
    }
}
