//! The `Model` type and its `Lagrangian` and `Energies` implementations, from the tapes.

use proc_macro2::TokenStream;
use quote::{ToTokens, format_ident, quote};
use syn::Path;

use super::code::{Trig, lane_safe, tape_code, tape_code_with};
use crate::codegen::Compiled;
use crate::codegen::tokens::{float_literal, matrix, usize_lit};
use crate::lagrange::{LINEARIZATION_BLOCKS, Lowered, System};
use crate::symbolic::{Sym, SymbolKind, Tape};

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

    let (mass_stmts, mass_out) = code(&lowered.mass);
    let mass = m_of(&mass_out);
    let (forcing_stmts, forcing_out) = code(&lowered.forcing);
    let forcing = matrix(krate, n, 1, &|i, _| forcing_out[i].clone());
    let (joint_stmts, joint_out) = code(&lowered.mass_and_forcing);
    let joint_m = m_of(&joint_out);
    let upper = lowered.upper_len();
    let joint_f = matrix(krate, n, 1, &|i, _| joint_out[upper + i].clone());
    let (input_stmts, input_out) = code(&lowered.input_forces);
    let inputs = matrix(krate, nu, 1, &|i, _| input_out[i].clone());
    let (rest_stmts, rest_out) = code(&lowered.rest);
    let rest = matrix(krate, n, 1, &|i, _| rest_out[i].clone());

    let (lin_stmts, lin_out) = code(&lowered.linearization);
    let lm = m_of(&lin_out);
    let mut offset = upper;
    let mut blocks = Vec::with_capacity(LINEARIZATION_BLOCKS.len());
    for (name, rows, cols) in LINEARIZATION_BLOCKS {
        let (r, cc) = lowered.shape(rows, cols);
        let o = offset;
        let value = matrix(krate, r, cc, &|i, j| lin_out[o + i * cc + j].clone());
        let field = format_ident!("{}", name);
        blocks.push(quote!(#field: #value));
        offset += r * cc;
    }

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
            let p = &self.params;
            #(#mass_stmts)*
            #mass
        }

        #[inline]
        fn forcing(&self, s: &#state) -> #vec_n {
            let p = &self.params;
            #(#forcing_stmts)*
            #forcing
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

        fn linearize(&self, s: &#state, qdd: &#vec_n) -> #krate::Linearization<#nl, #nul> {
            let p = &self.params;
            #(#lin_stmts)*
            #krate::Linearization {
                m: #lm,
                #(#blocks,)*
                phi_q: #krate::nalgebra::DMatrix::zeros(0, #nl),
                phi_u: #krate::nalgebra::DMatrix::zeros(0, #nul),
            }
        }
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
    // Where each output goes in a state's (M, f): the upper triangle's entries to both halves.
    let mut places: Vec<Vec<TokenStream>> = vec![Vec::new(); upper + n];
    for i in 0..n {
        for j in 0..n {
            let (il, jl) = (usize_lit(i), usize_lit(j));
            places[lowered.upper_index(i, j)].push(quote!(.0[(#il, #jl)]));
        }
        let il = usize_lit(i);
        places[upper + i].push(quote!(.1[#il]));
    }
    // Each output is written to the states' results as soon as it is computed: held to the end
    // of the tape instead, every output of a long tape would be spilled and reloaded.
    let write = |k: usize, value: &TokenStream| {
        let lanes = (0..crate::lanes::LANES).map(|l| {
            let (ll, places) = (usize_lit(l), &places[k]);
            quote!(#(out[#ll]#places = v[#ll];)*)
        });
        quote!({
            let v = #value.to_array();
            #(#lanes)*
        })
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
