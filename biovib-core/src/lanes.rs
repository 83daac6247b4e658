//! Several evaluations at once: the number type of a model's batched equations.
//!
//! `#[lagrangian]` emits, beside `mass_and_forcing`, the same tape on [`Lanes`]: each temporary
//! holds the values of [`LANES`] states, so that additions, products, quotients and square roots
//! run as SIMD instructions, and sines and cosines as one vectorised polynomial instead of a
//! library call per state (the dominant cost of a pendulum chain's equations). See
//! [`Lagrangian::mass_and_forcing_batch`](crate::Lagrangian::mass_and_forcing_batch).
//!
//! The arithmetic is written in the instruction set the kernel is given ([`Isa`]): AVX2's
//! vector instructions, one per operation on four lanes, when [`run_widest`] finds the
//! processor has them, else arrays. Arrays alone were left to the compiler to vectorise, and
//! on a long tape it did so only near the stores of the results (its vectoriser follows
//! operands a dozen levels deep from a store): the 2-link chain's tape ran one lane at a time.
//!
//! Every operation other than `sin`, `cos` and `sin_cos` gives exactly the scalar result,
//! lane by lane (the functions without a SIMD form call the scalar ones). The vectorised sine
//! and cosine are within one unit in the last place of the library's; lanes whose argument
//! exceeds [`POLYNOMIAL_RANGE`] take the library's path.
//!
//! The scalar equations use the same polynomial: `mass_and_forcing` and the other generated
//! tapes gather the angles whose sines and cosines they need (those that need no library call
//! themselves) into lanes, four at a time, instead of calling the library once per angle, and
//! take any other sine and cosine from the scalar [`sin_cos`]; so does the evaluation of a tape
//! at run time (the interpreted model files). So a batch gives the scalar call's results bit
//! for bit, and a model file its compiled model's M and f.

/// How many states one batched evaluation computes together.
pub const LANES: usize = 4;

#[cfg(feature = "numerics")]
pub use simd::{Lanes, store_forcing, store_mass};

/// The instruction set a [`LaneKernel`] runs on, as a token passed to it: [`Portable`]
/// arithmetic on arrays, which any target compiles, or, on x86-64, [`Avx2`]'s vector
/// instructions, whose token exists only once the processor is known to have them. Every
/// operation is the same IEEE operation in both, so the two give the same results bit for bit.
pub trait Isa: Copy {
    /// [`LANES`] `f64` values as this instruction set holds them.
    type Vector: Copy;
    /// Every lane `v`.
    fn splat(self, v: f64) -> Self::Vector;
    /// The lanes of an array.
    fn load(self, a: [f64; LANES]) -> Self::Vector;
    /// The lanes as an array.
    fn store(self, v: Self::Vector) -> [f64; LANES];
    /// `a + b`, lane by lane.
    fn add(self, a: Self::Vector, b: Self::Vector) -> Self::Vector;
    /// `a − b`, lane by lane.
    fn sub(self, a: Self::Vector, b: Self::Vector) -> Self::Vector;
    /// `a · b`, lane by lane.
    fn mul(self, a: Self::Vector, b: Self::Vector) -> Self::Vector;
    /// `a / b`, lane by lane.
    fn div(self, a: Self::Vector, b: Self::Vector) -> Self::Vector;
    /// `−a` (the sign flipped, zeros' included), lane by lane.
    fn neg(self, a: Self::Vector) -> Self::Vector;
    /// Square root (correctly rounded), lane by lane.
    fn sqrt(self, a: Self::Vector) -> Self::Vector;
}

/// Arithmetic on arrays, lane by lane: any target, in the build's instruction set (which the
/// compiler may vectorise).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Portable;

impl Isa for Portable {
    type Vector = [f64; LANES];
    #[inline(always)]
    fn splat(self, v: f64) -> [f64; LANES] {
        [v; LANES]
    }
    #[inline(always)]
    fn load(self, a: [f64; LANES]) -> [f64; LANES] {
        a
    }
    #[inline(always)]
    fn store(self, v: [f64; LANES]) -> [f64; LANES] {
        v
    }
    #[inline(always)]
    fn add(self, a: [f64; LANES], b: [f64; LANES]) -> [f64; LANES] {
        std::array::from_fn(|l| a[l] + b[l])
    }
    #[inline(always)]
    fn sub(self, a: [f64; LANES], b: [f64; LANES]) -> [f64; LANES] {
        std::array::from_fn(|l| a[l] - b[l])
    }
    #[inline(always)]
    fn mul(self, a: [f64; LANES], b: [f64; LANES]) -> [f64; LANES] {
        std::array::from_fn(|l| a[l] * b[l])
    }
    #[inline(always)]
    fn div(self, a: [f64; LANES], b: [f64; LANES]) -> [f64; LANES] {
        std::array::from_fn(|l| a[l] / b[l])
    }
    #[inline(always)]
    fn neg(self, a: [f64; LANES]) -> [f64; LANES] {
        a.map(|x| -x)
    }
    #[inline(always)]
    fn sqrt(self, a: [f64; LANES]) -> [f64; LANES] {
        a.map(f64::sqrt)
    }
}

/// AVX2's 256-bit vector instructions, one per operation on all four lanes. The token can only
/// be made by [`run_widest`], after it has found that the processor has AVX2, and the
/// operations are only compiled into the code that [`run_widest`] runs with AVX2 enabled.
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy, Debug)]
pub struct Avx2(());

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use std::arch::x86_64::{
        __m256d, _mm256_add_pd, _mm256_div_pd, _mm256_loadu_pd, _mm256_mul_pd, _mm256_set1_pd,
        _mm256_sqrt_pd, _mm256_storeu_pd, _mm256_sub_pd, _mm256_xor_pd,
    };

    use super::{Avx2, Isa, LANES};

    // SAFETY (every `unsafe` block below): an `Avx2` exists only once `run_widest` has found
    // that the processor has AVX2 (its field is private to this crate's `lanes`), and the
    // intrinsics need AVX; the pointers are to arrays of `LANES` = 4 values.
    impl Isa for Avx2 {
        type Vector = __m256d;
        #[inline(always)]
        fn splat(self, v: f64) -> __m256d {
            unsafe { _mm256_set1_pd(v) }
        }
        #[inline(always)]
        fn load(self, a: [f64; LANES]) -> __m256d {
            unsafe { _mm256_loadu_pd(a.as_ptr()) }
        }
        #[inline(always)]
        fn store(self, v: __m256d) -> [f64; LANES] {
            let mut a = [0.0; LANES];
            unsafe { _mm256_storeu_pd(a.as_mut_ptr(), v) };
            a
        }
        #[inline(always)]
        fn add(self, a: __m256d, b: __m256d) -> __m256d {
            unsafe { _mm256_add_pd(a, b) }
        }
        #[inline(always)]
        fn sub(self, a: __m256d, b: __m256d) -> __m256d {
            unsafe { _mm256_sub_pd(a, b) }
        }
        #[inline(always)]
        fn mul(self, a: __m256d, b: __m256d) -> __m256d {
            unsafe { _mm256_mul_pd(a, b) }
        }
        #[inline(always)]
        fn div(self, a: __m256d, b: __m256d) -> __m256d {
            unsafe { _mm256_div_pd(a, b) }
        }
        #[inline(always)]
        fn neg(self, a: __m256d) -> __m256d {
            // The sign bit flipped, as `-x` does (`0 − x` would turn −0 into +0).
            unsafe { _mm256_xor_pd(a, _mm256_set1_pd(-0.0)) }
        }
        #[inline(always)]
        fn sqrt(self, a: __m256d) -> __m256d {
            unsafe { _mm256_sqrt_pd(a) }
        }
    }
}

/// A computation that [`run_widest`] compiles for the widest vector unit the processor has: on
/// [`Lanes`] or other vectors of the instruction set it is given (the generated batched
/// equations, exact stepping's steps and outputs), or loops over arrays the compiler vectorises
/// (the frequency responses' real-mode sums, exact stepping's projection of a state with
/// massless coordinates). `run` must be `#[inline(always)]`, so that its body is compiled
/// inside the wide context.
pub trait LaneKernel {
    /// What the computation returns.
    type Output;
    /// Runs the computation on the instruction set `isa`.
    fn run<I: Isa>(self, isa: I) -> Self::Output;
}

/// Runs `kernel`, on x86-64 compiled for AVX2 when the processor has it (four `f64` lanes per
/// register instead of SSE2's two, and three-operand instructions) and given the [`Avx2`]
/// token, else for the build's target with [`Portable`]. The two give the same results bit
/// for bit: the arithmetic is the same IEEE operations (no contraction into fused
/// multiply-adds), only wider.
#[inline(always)]
pub fn run_widest<K: LaneKernel>(kernel: K) -> K::Output {
    #[cfg(target_arch = "x86_64")]
    {
        #[target_feature(enable = "avx2")]
        fn avx2<K: LaneKernel>(kernel: K) -> K::Output {
            kernel.run(Avx2(()))
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor has AVX2, as checked just above.
            return unsafe { avx2(kernel) };
        }
    }
    kernel.run(Portable)
}

/// Largest |x| (rad) whose sine and cosine come from the vectorised polynomial: the reduction
/// by π/2 in three parts of 33 bits is exact in its products while the quotient has at most
/// 20 bits (|x| < 2²⁰·π/2 ≈ 1.6·10⁶). Beyond it the library's functions take over.
pub const POLYNOMIAL_RANGE: f64 = 1.0e6;

// The reduction and the kernels of fdlibm (Sun Microsystems, 1993; `e_rem_pio2.c`,
// `k_sin.c`, `k_cos.c`, as kept in FreeBSD's msun and in musl): π/2 in parts of 33 bits, and
// the minimax polynomials of sin and cos on [−π/4, π/4], written as the sources print them.
#[allow(clippy::excessive_precision)]
mod fdlibm {
    pub const INV_PIO2: f64 = std::f64::consts::FRAC_2_PI;
    pub const PIO2_1: f64 = f64::from_bits(0x3FF9_21FB_5440_0000);
    pub const PIO2_2: f64 = f64::from_bits(0x3DD0_B461_1A60_0000);
    pub const PIO2_3: f64 = f64::from_bits(0x3BA3_198A_2E00_0000);
    pub const S1: f64 = -1.66666666666666324348e-01;
    pub const S2: f64 = 8.33333333332248946124e-03;
    pub const S3: f64 = -1.98412698298579493134e-04;
    pub const S4: f64 = 2.75573137070700676789e-06;
    pub const S5: f64 = -2.50507602534068634195e-08;
    pub const S6: f64 = 1.58969099521155010221e-10;
    pub const C1: f64 = 4.16666666666666019037e-02;
    pub const C2: f64 = -1.38888888888741095749e-03;
    pub const C3: f64 = 2.48015872894767294178e-05;
    pub const C4: f64 = -2.75573143513906633035e-07;
    pub const C5: f64 = 2.08757232129817482790e-09;
    pub const C6: f64 = -1.13596475577881948265e-11;
}
use fdlibm::*;

/// 1.5·2⁵²: adding it rounds a number below 2⁵¹ to an integer, held in the low bits.
const SHIFTER: f64 = 6755399441055744.0;

/// sin x and cos x for |x| ≤ [`POLYNOMIAL_RANGE`], branch-free (so that lanes vectorise):
/// x = nπ/2 + r with |r| ≤ π/4, the kernels at r, and the quadrant n mod 4 picks and signs
/// them.
#[inline(always)]
pub(crate) fn sin_cos_reduced(x: f64) -> (f64, f64) {
    let shifted = x * INV_PIO2 + SHIFTER;
    let n = shifted - SHIFTER;
    let quadrant = shifted.to_bits();
    let r = ((x - n * PIO2_1) - n * PIO2_2) - n * PIO2_3;
    let z = r * r;
    let w = z * z;
    let sr = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
    let sin = r + z * r * (S1 + z * sr);
    let cr = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
    let hz = 0.5 * z;
    let one_minus = 1.0 - hz;
    let cos = one_minus + (((1.0 - one_minus) - hz) + z * cr);
    // n odd: sin x = ±cos r, cos x = ∓sin r; n ≡ 2, 3: sin x negative of the pick; n ≡ 1, 2:
    // cos x negative of the pick.
    let swap = 0u64.wrapping_sub(quadrant & 1);
    let (s, c) = (sin.to_bits(), cos.to_bits());
    let pick_sin = (c & swap) | (s & !swap);
    let pick_cos = (s & swap) | (c & !swap);
    let sign_sin = (quadrant & 2) << 62;
    let sign_cos = (quadrant.wrapping_add(1) & 2) << 62;
    (
        f64::from_bits(pick_sin ^ sign_sin),
        f64::from_bits(pick_cos ^ sign_cos),
    )
}

/// sin x and cos x (rad) as every lane of [`Lanes::sin_cos`] computes them: fdlibm's
/// polynomials for |x| ≤ [`POLYNOMIAL_RANGE`], the library's functions beyond it and for values
/// that are not finite. Generated code and the tapes' evaluation take every sine and cosine
/// from here or from the lanes, so that compiled, batched and interpreted equations agree bit
/// for bit; within one unit in the last place of the library's.
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    if x.abs() <= POLYNOMIAL_RANGE {
        sin_cos_reduced(x)
    } else {
        (x.sin(), x.cos())
    }
}

#[cfg(feature = "numerics")]
mod simd {
    use std::ops::{Add, Div, Mul, Neg, Sub};

    use nalgebra::{SMatrix, SVector};

    use super::{Isa, LANES, POLYNOMIAL_RANGE, Portable, sin_cos_reduced};

    /// [`LANES`] `f64` values, one per state of a batch, held as the instruction set `I` holds
    /// them (see [`Isa`]): [`Portable`] arrays by default, or [`Avx2`](super::Avx2) vectors
    /// inside [`run_widest`](super::run_widest). Arithmetic and square roots are the
    /// instruction set's; other functions go lane by lane through the scalar ones.
    #[derive(Clone, Copy, Debug)]
    pub struct Lanes<I: Isa = Portable> {
        v: I::Vector,
        isa: I,
    }

    impl Lanes {
        /// The lanes `a[0]`, …, `a[LANES − 1]`, as arrays.
        #[inline(always)]
        pub const fn new(a: [f64; LANES]) -> Self {
            Lanes {
                v: a,
                isa: Portable,
            }
        }

        /// Every lane `v`, as arrays.
        #[inline(always)]
        pub const fn splat(v: f64) -> Self {
            Lanes::new([v; LANES])
        }
    }

    impl<I: Isa> Lanes<I> {
        /// The lanes `a[0]`, …, `a[LANES − 1]` in the instruction set `isa`.
        #[inline(always)]
        pub fn load(isa: I, a: [f64; LANES]) -> Self {
            Lanes {
                v: isa.load(a),
                isa,
            }
        }

        /// Every lane `v` in the instruction set `isa`.
        #[inline(always)]
        pub fn splat_in(isa: I, v: f64) -> Self {
            Lanes {
                v: isa.splat(v),
                isa,
            }
        }

        /// The lanes as an array.
        #[inline(always)]
        pub fn to_array(self) -> [f64; LANES] {
            self.isa.store(self.v)
        }

        #[inline(always)]
        fn with(self, v: I::Vector) -> Self {
            Lanes { v, isa: self.isa }
        }

        /// Applies a scalar function lane by lane (the exact scalar result).
        #[inline(always)]
        fn map(self, f: impl Fn(f64) -> f64) -> Self {
            Lanes::load(self.isa, self.to_array().map(f))
        }

        #[inline(always)]
        fn zip(self, other: Self, f: impl Fn(f64, f64) -> f64) -> Self {
            let (a, b) = (self.to_array(), other.to_array());
            Lanes::load(self.isa, std::array::from_fn(|l| f(a[l], b[l])))
        }

        /// Sine and cosine (arguments in rad): fdlibm's polynomials after a reduction by π/2,
        /// every lane at once, or the library's functions when a lane is beyond
        /// [`POLYNOMIAL_RANGE`] or not finite.
        #[inline(always)]
        pub fn sin_cos(self) -> (Self, Self) {
            let x = self.to_array();
            let mut in_range = true;
            for x in x {
                in_range &= x.abs() <= POLYNOMIAL_RANGE;
            }
            if in_range {
                let mut s = [0.0; LANES];
                let mut c = [0.0; LANES];
                for l in 0..LANES {
                    (s[l], c[l]) = sin_cos_reduced(x[l]);
                }
                (Lanes::load(self.isa, s), Lanes::load(self.isa, c))
            } else {
                (self.map(f64::sin), self.map(f64::cos))
            }
        }

        /// Sine (rad).
        #[inline(always)]
        pub fn sin(self) -> Self {
            self.sin_cos().0
        }

        /// Cosine (rad).
        #[inline(always)]
        pub fn cos(self) -> Self {
            self.sin_cos().1
        }

        /// Square root (correctly rounded, as the scalar one).
        #[inline(always)]
        pub fn sqrt(self) -> Self {
            self.with(self.isa.sqrt(self.v))
        }

        /// |x|.
        #[inline(always)]
        pub fn abs(self) -> Self {
            self.map(f64::abs)
        }

        /// Tangent, lane by lane.
        #[inline(always)]
        pub fn tan(self) -> Self {
            self.map(f64::tan)
        }

        /// Exponential, lane by lane.
        #[inline(always)]
        pub fn exp(self) -> Self {
            self.map(f64::exp)
        }

        /// Natural logarithm, lane by lane.
        #[inline(always)]
        pub fn ln(self) -> Self {
            self.map(f64::ln)
        }

        /// Hyperbolic tangent, lane by lane.
        #[inline(always)]
        pub fn tanh(self) -> Self {
            self.map(f64::tanh)
        }

        /// Integer power, lane by lane.
        #[inline(always)]
        pub fn powi(self, n: i32) -> Self {
            self.map(|x| x.powi(n))
        }

        /// Real power, lane by lane.
        #[inline(always)]
        pub fn powf(self, e: Self) -> Self {
            self.zip(e, f64::powf)
        }

        /// Larger of two, lane by lane (`f64::max`, so a NaN lane yields the other operand).
        #[inline(always)]
        pub fn max(self, other: Self) -> Self {
            self.zip(other, f64::max)
        }

        /// Smaller of two, lane by lane (`f64::min`).
        #[inline(always)]
        pub fn min(self, other: Self) -> Self {
            self.zip(other, f64::min)
        }
    }

    /// A batch's results, one `(M, f)` per state (lane).
    pub type BatchResults<const N: usize> = [(SMatrix<f64, N, N>, SVector<f64, N>); LANES];

    /// Stores the lanes of `v` as `M[i][j]` and `M[j][i]` of each lane's state in `out`: how the
    /// generated batched equations write an entry of M as soon as they have it. One call per
    /// entry instead of a statement per lane and triangle keeps the generated code quick to
    /// compile (indexing a matrix is a costly expression to type-check); inlined, it is the
    /// same stores.
    #[inline(always)]
    pub fn store_mass<I: Isa, const N: usize>(
        out: &mut BatchResults<N>,
        i: usize,
        j: usize,
        v: Lanes<I>,
    ) {
        for (out, v) in out.iter_mut().zip(v.to_array()) {
            out.0[(i, j)] = v;
            out.0[(j, i)] = v;
        }
    }

    /// Stores the lanes of `v` as `f[i]` of each lane's state in `out` (see [`store_mass`]).
    #[inline(always)]
    pub fn store_forcing<I: Isa, const N: usize>(out: &mut BatchResults<N>, i: usize, v: Lanes<I>) {
        for (out, v) in out.iter_mut().zip(v.to_array()) {
            out.1[i] = v;
        }
    }

    impl<I: Isa> PartialEq for Lanes<I> {
        fn eq(&self, other: &Self) -> bool {
            self.to_array() == other.to_array()
        }
    }

    macro_rules! binary {
        ($trait:ident, $method:ident) => {
            impl<I: Isa> $trait for Lanes<I> {
                type Output = Self;
                #[inline(always)]
                fn $method(self, other: Self) -> Self {
                    self.with(self.isa.$method(self.v, other.v))
                }
            }
        };
    }
    binary!(Add, add);
    binary!(Sub, sub);
    binary!(Mul, mul);
    binary!(Div, div);

    impl<I: Isa> Neg for Lanes<I> {
        type Output = Self;
        #[inline(always)]
        fn neg(self) -> Self {
            self.with(self.isa.neg(self.v))
        }
    }

    #[cfg(test)]
    mod tests {
        use super::*;
        use proptest::prelude::*;

        /// Error of the vectorised sine and cosine against the library's, in units of 2⁻⁵² (the
        /// values are at most 1, so an absolute error is what a model's sums see).
        fn worst_error(x: [f64; LANES]) -> f64 {
            let (s, c) = Lanes::new(x).sin_cos();
            let (s, c) = (s.to_array(), c.to_array());
            (0..LANES)
                .map(|l| {
                    let es = (s[l] - x[l].sin()).abs();
                    let ec = (c[l] - x[l].cos()).abs();
                    es.max(ec) / f64::EPSILON
                })
                .fold(0.0, f64::max)
        }

        proptest! {
            #[test]
            fn sin_cos_agree_with_the_library_on_angles(x in prop::array::uniform4(-10.0..10.0f64)) {
                prop_assert!(worst_error(x) <= 1.0, "{x:?}: {}", worst_error(x));
            }

            #[test]
            fn sin_cos_agree_with_the_library_over_the_polynomial_range(
                x in prop::array::uniform4(-POLYNOMIAL_RANGE..POLYNOMIAL_RANGE)
            ) {
                prop_assert!(worst_error(x) <= 1.0, "{x:?}: {}", worst_error(x));
            }

            #[test]
            fn beyond_the_range_the_library_answers(x in 1.0e6..1.0e300f64, small in -3.0..3.0f64) {
                let (s, c) = Lanes::new([small, x, -x, 0.5]).sin_cos();
                prop_assert_eq!(s.to_array()[1], x.sin());
                prop_assert_eq!(c.to_array()[2], (-x).cos());
                prop_assert_eq!(s.to_array()[0], small.sin());
            }

            #[test]
            fn arithmetic_is_exact_lane_by_lane(
                a in prop::array::uniform4(-1e3..1e3f64),
                b in prop::array::uniform4(0.1..1e3f64),
            ) {
                let (x, y) = (Lanes::new(a), Lanes::new(b));
                for l in 0..LANES {
                    prop_assert_eq!((x + y).to_array()[l], a[l] + b[l]);
                    prop_assert_eq!((x - y).to_array()[l], a[l] - b[l]);
                    prop_assert_eq!((x * y).to_array()[l], a[l] * b[l]);
                    prop_assert_eq!((x / y).to_array()[l], a[l] / b[l]);
                    prop_assert_eq!((-x).to_array()[l], -a[l]);
                    prop_assert_eq!(y.sqrt().to_array()[l], b[l].sqrt());
                    prop_assert_eq!(x.abs().to_array()[l], a[l].abs());
                    prop_assert_eq!(x.powi(3).to_array()[l], a[l].powi(3));
                    prop_assert_eq!(y.powf(x / y).to_array()[l], b[l].powf(a[l] / b[l]));
                    prop_assert_eq!(x.max(y).to_array()[l], a[l].max(b[l]));
                }
            }
        }

        /// Every operation the instruction sets implement, on the widest one there is.
        struct Ops([f64; LANES], [f64; LANES]);
        impl super::super::LaneKernel for Ops {
            type Output = [[f64; LANES]; 6];
            #[inline(always)]
            fn run<I: Isa>(self, isa: I) -> [[f64; LANES]; 6] {
                let (x, y) = (Lanes::load(isa, self.0), Lanes::load(isa, self.1));
                [x + y, x - y, x * y, x / y, -x, y.sqrt()].map(Lanes::to_array)
            }
        }

        /// The widest unit's operations against the scalar ones, bit by bit.
        fn wide_ops_are_scalar(a: [f64; LANES], b: [f64; LANES]) -> Result<(), TestCaseError> {
            let [add, sub, mul, div, neg, sqrt] = super::super::run_widest(Ops(a, b));
            for l in 0..LANES {
                prop_assert_eq!(add[l].to_bits(), (a[l] + b[l]).to_bits());
                prop_assert_eq!(sub[l].to_bits(), (a[l] - b[l]).to_bits());
                prop_assert_eq!(mul[l].to_bits(), (a[l] * b[l]).to_bits());
                prop_assert_eq!(div[l].to_bits(), (a[l] / b[l]).to_bits());
                prop_assert_eq!(neg[l].to_bits(), (-a[l]).to_bits());
                prop_assert_eq!(sqrt[l].to_bits(), b[l].sqrt().to_bits());
            }
            Ok(())
        }

        proptest! {
            #[test]
            fn the_widest_units_arithmetic_is_exact_lane_by_lane(
                a in prop::array::uniform4(-1e3..1e3f64),
                b in prop::array::uniform4(-1e3..1e3f64),
            ) {
                wide_ops_are_scalar(a, b)?;
            }
        }

        #[test]
        fn the_widest_unit_keeps_the_signs_of_zeros_and_the_specials() {
            let a = [0.0, -0.0, f64::INFINITY, f64::NAN];
            let b = [-0.0, 0.0, -1.0, 4.0];
            wide_ops_are_scalar(a, b).unwrap();
            wide_ops_are_scalar(b, a).unwrap();
        }

        /// A little of everything a tape does, on lanes.
        struct Mixed([f64; LANES]);
        impl super::super::LaneKernel for Mixed {
            type Output = [f64; LANES];
            #[inline(always)]
            fn run<I: Isa>(self, isa: I) -> [f64; LANES] {
                let x = Lanes::load(isa, self.0);
                let (s, c) = (x * Lanes::splat_in(isa, 3.0)).sin_cos();
                let y = s * c + x.sqrt() / (c - Lanes::splat_in(isa, 2.5)) - x.powi(3);
                (-y + x.abs() * Lanes::splat_in(isa, -0.0)).to_array()
            }
        }

        #[test]
        fn the_widest_unit_gives_the_portable_results_bit_for_bit() {
            for k in 0..1000 {
                let x: [f64; LANES] = std::array::from_fn(|l| (k * LANES + l) as f64 * 0.0137);
                let wide = super::super::run_widest(Mixed(x));
                let portable = super::super::LaneKernel::run(Mixed(x), Portable);
                assert_eq!(wide.map(f64::to_bits), portable.map(f64::to_bits));
            }
        }

        #[test]
        fn non_finite_arguments_give_nan_as_the_library_does() {
            let (s, c) = Lanes::new([f64::NAN, f64::INFINITY, 0.0, 1.0]).sin_cos();
            assert!(s.to_array()[0].is_nan() && c.to_array()[1].is_nan());
            assert_eq!(s.to_array()[2], 0.0);
            assert_eq!(c.to_array()[3], 1.0f64.cos());
        }
    }
}
