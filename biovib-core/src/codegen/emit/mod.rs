//! Rust emitted for a compiled model. [`model`] puts together the pieces, each from its own
//! emitter: the structs ([`structs`]), the tapes as straight-line code ([`code`],
//! [`model_impl`]), the equation text ([`text`]) and the generic twin of the energies.

mod code;
mod model_impl;
mod structs;
mod text;

use proc_macro2::TokenStream;
use quote::{format_ident, quote};
use syn::{Item, Path};

use super::Compiled;
use super::eval::{evaluate, evaluate_real};
use super::frontend::{FnKind, ModelFn, is_preset};
use super::tokens::usize_lit;
use super::twin::TwinBackend;
use crate::equations::{EquationRoots, EquationText};
use crate::lagrange::{LinearizationMethod, Lowered};

pub use code::tape_code;

/// Emits the whole expansion of a compiled module.
pub fn model(c: &mut Compiled, krate: &Path, linearization: LinearizationMethod) -> TokenStream {
    let lowered = Lowered::build(&mut c.system, &c.equations, &c.rest, linearization);
    let shown = c.equations.presented(&mut c.system.arena);
    let text = EquationText::write(
        &c.system.arena,
        &EquationRoots {
            energies: [c.system.kinetic, c.system.potential, c.system.dissipation],
            constraints: &c.system.constraints,
            outputs: &c.system.outputs,
            mass_matrix: &shown.mass,
            forcing: &shown.forcing,
            input_forces: &shown.input_forces,
        },
    );
    let evaluation = model_impl::evaluation(c, &lowered, krate);
    let src = &c.source;
    let (n, nu, np) = (lowered.n, lowered.nu, src.params.count());
    let (nl, nul, npl) = (usize_lit(n), usize_lit(nu), usize_lit(np));

    let mut items: Vec<TokenStream> = Vec::new();
    let (_, module_items) = src.module.content.as_ref().expect("inline module");
    let mut has_params = false;
    for item in module_items {
        match item {
            Item::Struct(s)
                if ["Params", "Coords", "Inputs", "Outputs"]
                    .contains(&s.ident.to_string().as_str()) =>
            {
                has_params |= s.ident == "Params";
                let s = structs::with_derives(s.clone());
                items.push(quote!(#s));
            }
            Item::Fn(f) if is_preset(f) => {
                let mut f = f.clone();
                f.attrs.retain(|a| !a.path().is_ident("preset"));
                items.push(quote!(#[allow(clippy::needless_range_loop)] #f));
            }
            // The model language loops over index ranges by design (no iterators).
            Item::Fn(f) => items.push(quote!(#[allow(clippy::needless_range_loop)] #f)),
            other => items.push(quote!(#other)),
        }
    }
    if !has_params {
        items.push(quote! {
            /// The model's parameters (it has none).
            #[derive(Clone, Copy, Debug, PartialEq)]
            pub struct Params {}
        });
    }
    items.push(structs::helpers("Params", &src.params));
    items.push(structs::helpers("Coords", &src.coords));
    if src.inputs.item.is_some() {
        items.push(structs::helpers("Inputs", &src.inputs));
    }
    if src.outputs.item.is_some() {
        items.push(structs::helpers("Outputs", &src.outputs));
    }
    items.push(text::equations_static(krate, &text));

    let param_fields = structs::param_fields(krate, &src.params, false);
    let coordinate_fields = structs::param_fields(krate, &src.coords, true);
    let input_fields = structs::param_fields(krate, &src.inputs, true);
    let output_fields = structs::param_fields(krate, &src.outputs, true);
    let output_names = src.outputs.flat_names();
    let coord_names = src.coords.flat_names();
    let input_names = src.inputs.flat_names();
    let param_names = src.params.flat_names();
    let description = &src.doc;
    let preset_names: Vec<String> = src.presets.iter().map(ModelFn::name).collect();
    let preset_docs: Vec<String> = src
        .presets
        .iter()
        .map(|p| super::frontend::doc_text(&p.item.attrs))
        .collect();
    let preset_fns: Vec<syn::Ident> = src
        .presets
        .iter()
        .map(|p| p.item.sig.ident.clone())
        .collect();
    let model_doc = text::model_doc(&coord_names, &text);
    let (twin_kinetic, twin_potential, twin_dissipation) = (
        twin(c, Some(&src.kinetic), "kinetic", krate),
        twin(c, src.potential.as_ref(), "potential", krate),
        twin(c, src.dissipation.as_ref(), "dissipation", krate),
    );
    let (twin_outputs, output_values) = match &src.output_fn {
        Some(f) => (
            twin_values(c, f, "outputs", src.outputs.count(), krate),
            quote! {
                fn output_values<S: #krate::Scalar>(&self, q: &[S; #nl], u: &[S; #nul], t: S) -> ::std::vec::Vec<S> {
                    generic::outputs(&self.params.to_array(), q, u, t).to_vec()
                }
            },
        ),
        None => (TokenStream::new(), TokenStream::new()),
    };
    let (twin_constraints, constraint_residuals) = match &src.constraints {
        Some(f) => (
            twin_constraints(c, f, krate),
            quote! {
                fn constraint_residuals<S: #krate::Scalar>(&self, q: &[S; #nl], u: &[S; #nul], t: S) -> ::std::vec::Vec<S> {
                    generic::constraints(&self.params.to_array(), q, u, t).to_vec()
                }
            },
        ),
        None => (TokenStream::new(), TokenStream::new()),
    };
    let scalar = quote!(#krate::Scalar);
    let (constant_mass, diagonal_mass, linear, piecewise) = (
        lowered.constant_mass,
        lowered.diagonal_mass,
        lowered.linear,
        lowered.piecewise,
    );
    items.push(quote! {
        /// Number of generalised coordinates.
        pub const DOF: usize = #nl;
        /// Number of prescribed inputs.
        pub const INPUT_COUNT: usize = #nul;
        /// Number of (flattened) parameters.
        pub const PARAM_COUNT: usize = #npl;

        #[doc = #model_doc]
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct Model {
            /// Parameter values.
            pub params: Params,
        }

        impl Model {
            /// The model with these parameters.
            pub const fn new(params: Params) -> Self {
                Model { params }
            }
        }

        #[allow(unused_variables, clippy::all)]
        impl #krate::Lagrangian<#nl, #nul> for Model {
            const COORDINATES: [&'static str; #nl] = [#(#coord_names),*];
            const INPUTS: [&'static str; #nul] = [#(#input_names),*];
            const PARAMETERS: &'static [&'static str] = &[#(#param_names),*];
            const PARAMETER_FIELDS: &'static [#krate::ParamField] = &[#(#param_fields),*];
            const COORDINATE_FIELDS: &'static [#krate::ParamField] = &[#(#coordinate_fields),*];
            const INPUT_FIELDS: &'static [#krate::ParamField] = &[#(#input_fields),*];
            const OUTPUTS: &'static [&'static str] = &[#(#output_names),*];
            const OUTPUT_FIELDS: &'static [#krate::ParamField] = &[#(#output_fields),*];
            const DESCRIPTION: &'static str = #description;
            const PRESETS: &'static [&'static str] = &[#(#preset_names),*];
            const PRESET_DOCS: &'static [&'static str] = &[#(#preset_docs),*];
            const STRUCTURE: #krate::Structure = #krate::Structure {
                constant_mass: #constant_mass,
                diagonal_mass: #diagonal_mass,
                piecewise: #piecewise,
                linear: #linear,
            };

            fn with_preset(name: &str) -> ::std::option::Option<Self> {
                match name {
                    #(#preset_names => ::std::option::Option::Some(Model::new(#preset_fns())),)*
                    _ => ::std::option::Option::None,
                }
            }

            fn parameter_values(&self) -> ::std::vec::Vec<f64> {
                self.params.to_array().to_vec()
            }

            fn set_parameter_values(&mut self, values: &[f64]) -> ::std::result::Result<(), #krate::ModelError> {
                let v: [f64; #npl] = values.try_into().map_err(|_| #krate::ModelError::WrongLength {
                    what: "the parameters",
                    expected: #npl,
                    got: values.len(),
                })?;
                self.params = Params::from_array(&v);
                Ok(())
            }

            fn equations(&self) -> &'static #krate::EquationText {
                &EQUATIONS
            }

            #evaluation
        }

        impl #krate::Energies<#nl, #nul> for Model {
            fn kinetic_energy<S: #scalar>(&self, q: &[S; #nl], v: &[S; #nl], u: &[S; #nul], du: &[S; #nul], t: S) -> S {
                generic::kinetic(&self.params.to_array(), q, v, u, du, t)
            }
            fn potential_energy<S: #scalar>(&self, q: &[S; #nl], v: &[S; #nl], u: &[S; #nul], du: &[S; #nul], t: S) -> S {
                generic::potential(&self.params.to_array(), q, v, u, du, t)
            }
            fn dissipation_function<S: #scalar>(&self, q: &[S; #nl], v: &[S; #nl], u: &[S; #nul], du: &[S; #nul], t: S) -> S {
                generic::dissipation(&self.params.to_array(), q, v, u, du, t)
            }
            #constraint_residuals
            #output_values
        }

        /// The energies generic over the number type, for automatic-differentiation checks.
        pub mod generic {
            #twin_kinetic
            #twin_potential
            #twin_dissipation
            #twin_constraints
            #twin_outputs
        }
    });
    let module = &src.module;
    let attrs = &module.attrs;
    let vis = &module.vis;
    let ident = &module.ident;
    quote! {
        #(#attrs)*
        #vis mod #ident {
            #(#items)*
        }
    }
}

/// The energy function `f` generic over any `Scalar`, with its arguments as flattened arrays.
fn twin(c: &Compiled, f: Option<&ModelFn>, name: &str, krate: &Path) -> TokenStream {
    let src = &c.source;
    let (n, nu, np) = (src.coords.count(), src.inputs.count(), src.params.count());
    let (nl, nul, npl) = (usize_lit(n), usize_lit(nu), usize_lit(np));
    let scalar = quote!(#krate::Scalar);
    let ident = format_ident!("{}", name);
    let doc = format!(
        "The `{name}` energy generic over any [`Scalar`]({krate}::Scalar), with its arguments as flattened arrays; for automatic differentiation.",
        krate = quote!(#krate).to_string().replace(' ', "")
    );
    let body = match f {
        Some(f) => {
            debug_assert!(matches!(
                f.kind,
                FnKind::Kinetic | FnKind::Potential | FnKind::Dissipation
            ));
            let mut tb = TwinBackend::new(scalar.clone());
            match evaluate_real(&mut tb, src, f) {
                Ok(v) => {
                    let stmts = &tb.stmts;
                    let r = TwinBackend::ident(v);
                    quote!(#(#stmts)* #r)
                }
                Err(e) => e.to_compile_error(),
            }
        }
        None => quote!(<S as #scalar>::from_f64(0.0)),
    };
    quote! {
        #[doc = #doc]
        #[allow(unused_variables, clippy::all)]
        pub fn #ident<S: #scalar>(p: &[f64; #npl], q: &[S; #nl], v: &[S; #nl], u: &[S; #nul], du: &[S; #nul], t: S) -> S {
            #body
        }
    }
}

/// The constraint residuals generic over any `Scalar`.
fn twin_constraints(c: &Compiled, f: &ModelFn, krate: &Path) -> TokenStream {
    let k = match f.returns {
        super::frontend::Returns::Array(k) => k,
        _ => 0,
    };
    twin_values(c, f, "constraints", k, krate)
}

/// A function of (q, u, t) returning `count` values (the constraints' residuals, the
/// outputs), generic over any `Scalar`, named `name`.
fn twin_values(c: &Compiled, f: &ModelFn, name: &str, count: usize, krate: &Path) -> TokenStream {
    let src = &c.source;
    let (n, nu, np) = (src.coords.count(), src.inputs.count(), src.params.count());
    let (nl, nul, npl) = (usize_lit(n), usize_lit(nu), usize_lit(np));
    let scalar = quote!(#krate::Scalar);
    let kl = usize_lit(count);
    let ident = format_ident!("{}", name);
    let doc = format!(
        "The model's `{name}` generic over any scalar, with flattened arguments; for automatic differentiation."
    );
    let mut tb = TwinBackend::new(scalar.clone());
    let body = match evaluate(&mut tb, src, f) {
        Ok(values) => {
            let stmts = &tb.stmts;
            let r = values.iter().map(|&v| TwinBackend::ident(v));
            quote!(#(#stmts)* [#(#r),*])
        }
        Err(e) => e.to_compile_error(),
    };
    quote! {
        #[doc = #doc]
        #[allow(unused_variables, clippy::all)]
        pub fn #ident<S: #scalar>(p: &[f64; #npl], q: &[S; #nl], u: &[S; #nul], t: S) -> [S; #kl] {
            #body
        }
    }
}
