//! The `Model` type and its `Lagrangian` and `Energies` implementations, from the tapes.

use proc_macro2::TokenStream;
use quote::{ToTokens, format_ident, quote};
use syn::Path;

use super::code::{Trig, lane_safe, tape_code, tape_code_with};
use crate::codegen::Compiled;
use crate::codegen::tokens::{float_literal, matrix, usize_lit};
use crate::lagrange::{LINEARIZATION_BLOCKS, Lowered, System};
use crate::symbolic::{Op, Sym, SymbolKind, Tape};

/// How a tape's loads read the model: `p.field` for parameters, the state's vectors for the
/// rest (`qdd` for accelerations).
fn loader<'a>(c: &'a Compiled) -> impl Fn(Sym) -> TokenStream + 'a {
    let sys: &System = &c.system;
    move |s: Sym| {
        let l = |i: usize| usize_lit(i);
        match sys.kind_of(s) {
            SymbolKind::Param(i) => {
                let (field, element) = c.source.params.locate(i);
                let id = &field.ident;
                match element {
                    None => quote!(p.#id),
                    Some(e) => {
                        let e = l(e);
                        quote!(p.#id[#e])
                    }
                }
            }
            SymbolKind::Coord { index, order } => {
                let i = l(index);
                match order {
                    0 => quote!(s.q[#i]),
                    1 => quote!(s.qd[#i]),
                    _ => quote!(qdd[#i]),
                }
            }
            SymbolKind::Input { index, order } => {
                let i = l(index);
                match order {
                    0 => quote!(s.u[#i]),
                    1 => quote!(s.ud[#i]),
                    _ => quote!(s.udd[#i]),
                }
            }
            SymbolKind::Time => quote!(s.t),
            SymbolKind::Multiplier(k) => {
                let k = l(k);
                quote!(lambda[#k])
            }
            SymbolKind::Free => {
                let msg = format!(
                    "internal error: unexpected symbol `{}`",
                    sys.arena.symbol(s).name
                );
                quote!(compile_error!(#msg))
            }
        }
    }
}

/// The `Lagrangian` implementation's methods that evaluate tapes.
pub fn evaluation(c: &Compiled, lowered: &Lowered, krate: &Path) -> TokenStream {
    let load = loader(c);
    let (n, nu) = (lowered.n, lowered.nu);
    let lanes = quote!(#krate::lanes);
    let code = |t: &Tape| tape_code(t, &load, &lanes);
    let m_of =
        |out: &[TokenStream]| matrix(krate, n, n, &|i, j| out[lowered.upper_index(i, j)].clone());

    // With a constant M the integrators keep its factor and evaluate f alone at every step:
    // M and f get tapes of their own. Otherwise they are needed together, and M or f alone
    // is the joint call's half (the same instructions, so the same values to the bit),
    // instead of two more copies of most of the tape to compile.
    let (mass_body, forcing_body) = if lowered.constant_mass {
        let (mass_stmts, mass_out) = code(&lowered.mass);
        let mass = m_of(&mass_out);
        let (forcing_stmts, forcing_out) = code(&lowered.forcing);
        let forcing = matrix(krate, n, 1, &|i, _| forcing_out[i].clone());
        (
            quote!(let p = &self.params; #(#mass_stmts)* #mass),
            quote!(let p = &self.params; #(#forcing_stmts)* #forcing),
        )
    } else {
        (
            quote!(self.mass_and_forcing(s).0),
            quote!(self.mass_and_forcing(s).1),
        )
    };
    let (joint_stmts, joint_out) = code(&lowered.mass_and_forcing);
    let joint_m = m_of(&joint_out);
    let upper = lowered.upper_len();
    let joint_f = matrix(krate, n, 1, &|i, _| joint_out[upper + i].clone());
    let (input_stmts, input_out) = code(&lowered.input_forces);
    let inputs = matrix(krate, nu, 1, &|i, _| input_out[i].clone());
    let (rest_stmts, rest_out) = code(&lowered.rest);
    let rest = matrix(krate, n, 1, &|i, _| rest_out[i].clone());

    let k = lowered.k;
    let kl = usize_lit(k);
    let (nl_, nul_) = (usize_lit(n), usize_lit(nu));
    let state_ty = quote!(#krate::State<#nl_, #nul_>);
    let (con_stmts, con_out) = code(&lowered.constraints);
    let mut con_writes = Vec::new();
    let mut at = 0;
    // Vectors have no column count.
    for (field, rows, cols) in [
        ("phi", k, None),
        ("jac_q", k, Some(n)),
        ("jac_u", k, Some(nu)),
        ("rate", k, None),
        ("gamma", k, None),
    ] {
        let f = format_ident!("{}", field);
        for i in 0..rows {
            if let Some(cols) = cols {
                for j in 0..cols {
                    let (il, jl, v) = (usize_lit(i), usize_lit(j), &con_out[at]);
                    con_writes.push(quote!(out.#f[(#il, #jl)] = #v;));
                    at += 1;
                }
            } else {
                let (il, v) = (usize_lit(i), &con_out[at]);
                con_writes.push(quote!(out.#f[#il] = #v;));
                at += 1;
            }
        }
    }
    let (force_stmts, force_out) = code(&lowered.constraint_forces);
    let mut force_writes = Vec::new();
    let mut at = 0;
    for (field, rows, cols) in [
        ("force_q", n, n),
        ("force_u", n, nu),
        ("input_q", nu, n),
        ("input_u", nu, nu),
    ] {
        let f = format_ident!("{}", field);
        for i in 0..rows {
            for j in 0..cols {
                let (il, jl, v) = (usize_lit(i), usize_lit(j), &force_out[at]);
                force_writes.push(quote!(out.#f[(#il, #jl)] = #v;));
                at += 1;
            }
        }
    }
    let ny = lowered.ny;
    let nyl = usize_lit(ny);
    let (out_stmts, out_vals) = code(&lowered.outputs);
    let mut out_writes = Vec::new();
    for (block, field) in ["y", "yd", "ydd"].iter().enumerate() {
        let f = format_ident!("{}", field);
        for i in 0..ny {
            let (il, v) = (usize_lit(i), &out_vals[block * ny + i]);
            out_writes.push(quote!(out.#f[#il] = #v;));
        }
    }
    let (jac_stmts, jac_vals) = code(&lowered.output_jacobians);
    let mut jac_writes = Vec::new();
    for i in 0..ny {
        for j in 0..n {
            let (il, jl, v) = (usize_lit(i), usize_lit(j), &jac_vals[i * n + j]);
            jac_writes.push(quote!(jac_q[(#il, #jl)] = #v;));
        }
        for j in 0..nu {
            let (il, jl, v) = (usize_lit(i), usize_lit(j), &jac_vals[ny * n + i * nu + j]);
            jac_writes.push(quote!(jac_u[(#il, #jl)] = #v;));
        }
    }
    let output_methods = if ny == 0 {
        TokenStream::new()
    } else {
        quote! {
            fn outputs(
                &self,
                s: &#state_ty,
                qdd: &#krate::nalgebra::SVector<f64, #nl_>,
                out: &mut #krate::OutputValues,
            ) -> ::std::result::Result<(), #krate::ModelError> {
                out.check(#nyl)?;
                let p = &self.params;
                #(#out_stmts)*
                #(#out_writes)*
                Ok(())
            }

            fn output_jacobians(
                &self,
                s: &#state_ty,
                jac_q: &mut #krate::nalgebra::DMatrix<f64>,
                jac_u: &mut #krate::nalgebra::DMatrix<f64>,
            ) -> ::std::result::Result<(), #krate::ModelError> {
                if jac_q.shape() != (#nyl, #nl_) || jac_u.shape() != (#nyl, #nul_) {
                    return Err(#krate::ModelError::WrongLength {
                        what: "the output Jacobians (rows)",
                        expected: #nyl,
                        got: jac_q.nrows(),
                    });
                }
                let p = &self.params;
                #(#jac_stmts)*
                #(#jac_writes)*
                Ok(())
            }
        }
    };
    let massless: Vec<_> = lowered.massless.iter().map(|&i| usize_lit(i)).collect();
    let constraint_methods = if k == 0 {
        quote!(const MASSLESS: &'static [usize] = &[#(#massless),*];)
    } else {
        quote! {
            const CONSTRAINT_COUNT: usize = #kl;

            fn constraints(&self, s: &#state_ty, out: &mut #krate::ConstraintValues) -> ::std::result::Result<(), #krate::ModelError> {
                out.check(#kl, #nl_, #nul_)?;
                let p = &self.params;
                #(#con_stmts)*
                #(#con_writes)*
                Ok(())
            }

            fn constraint_force_jacobians(
                &self,
                s: &#state_ty,
                lambda: &[f64],
                out: &mut #krate::ConstraintForceJacobians,
            ) -> ::std::result::Result<(), #krate::ModelError> {
                out.check(#nl_, #nul_)?;
                let lambda: &[f64; #kl] = lambda.try_into().map_err(|_| #krate::ModelError::WrongLength {
                    what: "the multipliers",
                    expected: #kl,
                    got: lambda.len(),
                })?;
                let p = &self.params;
                #(#force_stmts)*
                #(#force_writes)*
                Ok(())
            }
        }
    };
    let nl = usize_lit(n);
    let nul = usize_lit(nu);
    let state = quote!(#krate::State<#nl, #nul>);
    let vec_n = quote!(#krate::nalgebra::SVector<f64, #nl>);
    let vec_nu = quote!(#krate::nalgebra::SVector<f64, #nul>);
    let mat_nn = quote!(#krate::nalgebra::SMatrix<f64, #nl, #nl>);
    let lanes = lanes_method(c, lowered, krate);
    let linearize = linearize_method(c, lowered, krate);
    quote! {
        #constraint_methods
        #output_methods

        fn rest_guess(&self) -> #vec_n {
            let p = &self.params;
            #(#rest_stmts)*
            #rest
        }

        #[inline]
        fn mass_matrix(&self, s: &#state) -> #mat_nn {
            #mass_body
        }

        #[inline]
        fn forcing(&self, s: &#state) -> #vec_n {
            #forcing_body
        }

        #[inline]
        fn mass_and_forcing(&self, s: &#state) -> (#mat_nn, #vec_n) {
            let p = &self.params;
            #(#joint_stmts)*
            (#joint_m, #joint_f)
        }

        #lanes

        #[inline]
        fn input_forces(&self, s: &#state, qdd: &#vec_n) -> #vec_nu {
            let p = &self.params;
            #(#input_stmts)*
            #inputs
        }

        #linearize
    }
}

/// `linearize`: the symbolic linearisation's tape as code, or for a model without one (see
/// [`Lowered::linearization`]) the joint tape of M and f and the tape of F_u as static data,
/// differentiated at each call ([`Differentiated`](crate::lagrange::Differentiated)).
fn linearize_method(c: &Compiled, lowered: &Lowered, krate: &Path) -> TokenStream {
    let (n, nu) = (lowered.n, lowered.nu);
    let (nl, nul) = (usize_lit(n), usize_lit(nu));
    let state = quote!(#krate::State<#nl, #nul>);
    let vec_n = quote!(#krate::nalgebra::SVector<f64, #nl>);
    let signature =
        quote!(fn linearize(&self, s: &#state, qdd: &#vec_n) -> #krate::Linearization<#nl, #nul>);
    let Some(tape) = &lowered.linearization else {
        let sym = quote!(#krate::symbolic);
        let static_tape = |name: &str, t: &Tape| {
            let (ops, outs) = (format_ident!("{name}"), format_ident!("{name}_OUTPUTS"));
            let (len, out_len) = (usize_lit(t.ops.len()), usize_lit(t.outputs.len()));
            let code = t.ops.iter().map(op_tokens);
            let outputs = t.outputs.iter().map(|&o| usize_lit(o));
            let data = quote! {
                static #ops: [O; #len] = [#(#code),*];
                static #outs: [usize; #out_len] = [#(#outputs),*];
            };
            (data, quote!(#sym::TapeRef { ops: &#ops, outputs: &#outs }))
        };
        let (mf_data, mf) = static_tape("MASS_AND_FORCING", &lowered.mass_and_forcing);
        let (fu_data, fu) = static_tape("INPUT_FORCES", &lowered.input_forces);
        let kinds: Vec<TokenStream> = c
            .system
            .arena
            .symbols()
            .map(|(_, s)| kind_tokens(s.kind))
            .collect();
        let nk = usize_lit(kinds.len());
        return quote! {
            #signature {
                use #sym::{CmpOp as C, Fun as F, Op as O, Sym, SymbolKind as K};
                #mf_data
                #fu_data
                static KINDS: [K; #nk] = [#(#kinds),*];
                let p = self.params.to_array();
                let values = #krate::lagrange::Differentiated {
                    n: #nl,
                    nu: #nul,
                    mass_and_forcing: #mf,
                    input_forces: #fu,
                    kinds: &KINDS,
                }
                .linearization(&#krate::lagrange::SymbolValues {
                    params: &p,
                    t: s.t,
                    q: s.q.as_slice(),
                    qd: s.qd.as_slice(),
                    qdd: qdd.as_slice(),
                    u: s.u.as_slice(),
                    ud: s.ud.as_slice(),
                    udd: s.udd.as_slice(),
                    lambda: &[],
                });
                #krate::Linearization::from_layout(
                    #krate::nalgebra::Const::<#nl>,
                    #krate::nalgebra::Const::<#nul>,
                    &values,
                )
            }
        };
    };
    let load = loader(c);
    let (stmts, out) = tape_code(tape, &load, &quote!(#krate::lanes));
    let m = matrix(krate, n, n, &|i, j| out[lowered.upper_index(i, j)].clone());
    let mut offset = lowered.upper_len();
    let mut blocks = Vec::with_capacity(LINEARIZATION_BLOCKS.len());
    for (name, rows, cols) in LINEARIZATION_BLOCKS {
        let (r, cc) = lowered.shape(rows, cols);
        let o = offset;
        let value = matrix(krate, r, cc, &|i, j| out[o + i * cc + j].clone());
        let field = format_ident!("{}", name);
        blocks.push(quote!(#field: #value));
        offset += r * cc;
    }
    quote! {
        #signature {
            let p = &self.params;
            #(#stmts)*
            #krate::Linearization {
                m: #m,
                #(#blocks,)*
                phi_q: #krate::nalgebra::DMatrix::zeros(0, #nl),
                phi_u: #krate::nalgebra::DMatrix::zeros(0, #nul),
            }
        }
    }
}

/// A tape instruction as an expression of `Op` (imported as `O`, with `Sym`, `F` for `Fun` and
/// `C` for `CmpOp`).
fn op_tokens(op: &Op) -> TokenStream {
    let slots = op.operands().into_iter().map(usize_lit);
    let name = match *op {
        Op::Const(v) => {
            let v = float_literal(v);
            return quote!(O::Const(#v));
        }
        Op::Load(s) => {
            let i = proc_macro2::Literal::u32_unsuffixed(s.index() as u32);
            return quote!(O::Load(Sym::from_index(#i)));
        }
        Op::Powi(a, n) => {
            let (a, n) = (usize_lit(a), proc_macro2::Literal::i32_unsuffixed(n));
            return quote!(O::Powi(#a, #n));
        }
        Op::Fun(f, a) => {
            let (f, a) = (format_ident!("{f:?}"), usize_lit(a));
            return quote!(O::Fun(F::#f, #a));
        }
        Op::Cmp(c, ..) => {
            let c = format_ident!("{c:?}");
            return quote!(O::Cmp(C::#c, #(#slots),*));
        }
        Op::Add(..) => "Add",
        Op::Sub(..) => "Sub",
        Op::Mul(..) => "Mul",
        Op::Div(..) => "Div",
        Op::Neg(..) => "Neg",
        Op::Powf(..) => "Powf",
        Op::Sqrt(..) => "Sqrt",
        Op::Max(..) => "Max",
        Op::Min(..) => "Min",
        Op::And(..) => "And",
        Op::Or(..) => "Or",
        Op::Not(..) => "Not",
        Op::Select(..) => "Select",
    };
    let name = format_ident!("{name}");
    quote!(O::#name(#(#slots),*))
}

/// A symbol's kind as an expression of `SymbolKind` (imported as `K`).
fn kind_tokens(kind: SymbolKind) -> TokenStream {
    match kind {
        SymbolKind::Param(i) => {
            let i = usize_lit(i);
            quote!(K::Param(#i))
        }
        SymbolKind::Coord { index, order } => {
            let (i, o) = (usize_lit(index), proc_macro2::Literal::u8_unsuffixed(order));
            quote!(K::Coord { index: #i, order: #o })
        }
        SymbolKind::Input { index, order } => {
            let (i, o) = (usize_lit(index), proc_macro2::Literal::u8_unsuffixed(order));
            quote!(K::Input { index: #i, order: #o })
        }
        SymbolKind::Time => quote!(K::Time),
        SymbolKind::Multiplier(k) => {
            let k = usize_lit(k);
            quote!(K::Multiplier(#k))
        }
        SymbolKind::Free => quote!(K::Free),
    }
}

/// `mass_and_forcing_lanes_on`: the joint tape of M and f on `Lanes` of the instruction set
/// it is given (AVX2's vectors inside `run_widest` where the processor has them), one state per
/// lane. Each load is gathered (or, for a parameter, splat) once before the tape; a tape that
/// is not [`lane_safe`] keeps the trait's state-by-state default.
fn lanes_method(c: &Compiled, lowered: &Lowered, krate: &Path) -> TokenStream {
    let tape = &lowered.mass_and_forcing;
    if !lane_safe(tape) {
        return TokenStream::new();
    }
    let scalar_load = loader(c);
    let lanes = quote!(#krate::lanes::Lanes);
    let loaded = tape.inputs();
    let name = |s: Sym| format_ident!("ld{}", s.index());
    let gathers = loaded.iter().map(|&s| {
        let (id, value) = (name(s), scalar_load(s));
        match c.system.kind_of(s) {
            SymbolKind::Param(_) => quote!(let #id = #lanes::splat_in(isa, #value);),
            _ => {
                let per_lane = (0..crate::lanes::LANES).map(|l| {
                    let l = usize_lit(l);
                    quote!({ let s = &s[#l]; #value })
                });
                quote!(let #id = #lanes::load(isa, [#(#per_lane),*]);)
            }
        }
    });
    let splat = |v: f64| {
        let v = float_literal(v);
        quote!(#lanes::splat_in(isa, #v))
    };
    let n = lowered.n;
    let upper = lowered.upper_len();
    // Each output is written to the states' results as soon as it is computed: held to the end
    // of the tape instead, every output of a long tape would be spilled and reloaded. Entry k
    // of M's upper triangle is (i, j) for the k-th pair i ≤ j, row by row.
    let entries: Vec<(usize, usize)> = (0..n).flat_map(|i| (i..n).map(move |j| (i, j))).collect();
    let store = quote!(#krate::lanes);
    let write = |k: usize, value: &TokenStream| match entries.get(k) {
        Some(&(i, j)) => {
            let (i, j) = (usize_lit(i), usize_lit(j));
            quote!(#store::store_mass(out, #i, #j, #value);)
        }
        None => {
            let i = usize_lit(k - upper);
            quote!(#store::store_forcing(out, #i, #value);)
        }
    };
    let (stmts, _) = tape_code_with(
        tape,
        &|s| name(s).into_token_stream(),
        &splat,
        Trig::PerArgument,
        Some(&write),
    );
    let (nl, nul) = (usize_lit(n), usize_lit(lowered.nu));
    let state = quote!(#krate::State<#nl, #nul>);
    let pair = quote!((
        #krate::nalgebra::SMatrix<f64, #nl, #nl>,
        #krate::nalgebra::SVector<f64, #nl>,
    ));
    quote! {
        #[inline(always)]
        fn mass_and_forcing_lanes_on<I: #krate::lanes::Isa>(
            &self,
            isa: I,
            s: &[#state; #krate::lanes::LANES],
            out: &mut [#pair; #krate::lanes::LANES],
        ) {
            let p = &self.params;
            #(#gathers)*
            #(#stmts)*
        }
    }
}
