//! The engine of `#[lagrangian]`: read the module, evaluate its energies symbolically, derive
//! the equations and emit Rust. The proc-macro crate only calls [`expand`].

mod emit;
mod eval;
mod frontend;
mod tokens;
mod twin;

use proc_macro2::TokenStream;
use syn::{Error, ItemMod};

pub use emit::tape_code;
pub use eval::{Arith, Backend, evaluate, evaluate_real, preset_values};
pub use frontend::{
    ArgRole, Field, FieldGroup, FnKind, ModelFn, ModelSource, RESERVED, Returns, doc_text,
    first_paragraph, read,
};
pub use tokens::float_literal;

use crate::lagrange::{Equations, LinearizationMethod, System};
use crate::symbolic::{CmpOp, Fun, Id, SymbolKind};

/// Builds the model language's values as expressions in a [`System`]'s arena.
pub struct SymbolicBackend<'a> {
    /// The system whose arena and symbols are used.
    pub system: &'a mut System,
    /// Most expression nodes the model may grow to.
    pub max_nodes: usize,
    /// When recording, the expression that first computed each value (for errors that point
    /// at the model's tokens; recorded only on the error path).
    pub sources: Option<rustc_hash::FxHashMap<Id, syn::Expr>>,
}

impl Backend for SymbolicBackend<'_> {
    type V = Id;

    fn num(&mut self, v: f64) -> Id {
        self.system.arena.num(v)
    }
    fn var(&mut self, kind: SymbolKind) -> Id {
        let s = self
            .system
            .symbol(kind)
            .expect("the front end reads only declared fields");
        self.system.arena.sym(s)
    }
    fn arith(&mut self, op: Arith, a: Id, b: Id) -> Id {
        let ar = &mut self.system.arena;
        match op {
            Arith::Add => ar.add2(a, b),
            Arith::Sub => ar.sub(a, b),
            Arith::Mul => ar.mul2(a, b),
            Arith::Div => ar.div(a, b),
        }
    }
    fn neg(&mut self, a: Id) -> Id {
        self.system.arena.neg(a)
    }
    fn powi(&mut self, a: Id, n: i32) -> Id {
        self.system.arena.powi(a, n)
    }
    fn powf(&mut self, a: Id, b: Id) -> Id {
        self.system.arena.pow(a, b)
    }
    fn sqrt(&mut self, a: Id) -> Id {
        self.system.arena.sqrt(a)
    }
    fn fun(&mut self, f: Fun, a: Id) -> Id {
        self.system.arena.fun(f, a)
    }
    fn max(&mut self, a: Id, b: Id) -> Id {
        self.system.arena.max(a, b)
    }
    fn min(&mut self, a: Id, b: Id) -> Id {
        self.system.arena.min(a, b)
    }
    fn cmp(&mut self, op: CmpOp, a: Id, b: Id) -> Id {
        self.system.arena.cmp(op, a, b)
    }
    fn and(&mut self, a: Id, b: Id) -> Id {
        self.system.arena.and(a, b)
    }
    fn or(&mut self, a: Id, b: Id) -> Id {
        self.system.arena.or(a, b)
    }
    fn not(&mut self, a: Id) -> Id {
        self.system.arena.not(a)
    }
    fn select(&mut self, c: Id, a: Id, b: Id) -> Id {
        self.system.arena.if_then_else(c, a, b)
    }
    fn sum(&mut self, terms: Vec<Id>) -> Id {
        self.system.arena.add(terms)
    }
    fn size(&self) -> usize {
        self.system.arena.len()
    }
    fn limit(&self) -> usize {
        self.max_nodes
    }
    fn note(&mut self, v: &Id, at: &syn::Expr) {
        if let Some(map) = &mut self.sources {
            map.entry(*v).or_insert_with(|| at.clone());
        }
    }
}

/// A module read and derived.
pub struct Compiled {
    /// What the module says.
    pub source: ModelSource,
    /// Its symbols and energies.
    pub system: System,
    /// The derived equations.
    pub equations: Equations,
    /// Where the static-equilibrium search starts, per coordinate, over the parameters (the
    /// origin when the module has no `rest`).
    pub rest: Vec<Id>,
    /// The `#[preset]` parameter sets: name and flattened values, in the order written.
    pub presets: Vec<(String, Vec<f64>)>,
}

/// Reads, evaluates and derives a model module.
pub fn compile(module: &ItemMod) -> syn::Result<Compiled> {
    compile_within(module, crate::symbolic::MAX_NODES)
}

/// [`compile`], with an error when the model grows beyond `max_nodes` expression nodes.
pub fn compile_within(module: &ItemMod, max_nodes: usize) -> syn::Result<Compiled> {
    let source = read(module)?;
    let mut system = System::new(
        &source.params.flat_names(),
        &source.coords.flat_names(),
        &source.inputs.flat_names(),
    )
    .map_err(|clash| {
        let field = [&source.params, &source.coords, &source.inputs]
            .iter()
            .flat_map(|g| g.fields.iter())
            .find(|f| clash.name.starts_with(&f.ident.to_string()))
            .map(|f| f.ident.span())
            .unwrap_or(module.ident.span());
        Error::new(
            field,
            format!(
                "the name `{}` is used twice among parameters, coordinates, inputs, their \
                 derivatives (`_dot`, `_ddot`) and time `t`",
                clash.name
            ),
        )
    })?;
    // Output names become columns beside the coordinates' and inputs' (`NAME`, `NAME_dot`,
    // `NAME_ddot`): they must not clash with any name of the model.
    for (i, name) in source.outputs.flat_names().iter().enumerate() {
        for n in [name.clone(), format!("{name}_dot"), format!("{name}_ddot")] {
            if system.arena.symbol_named(&n).is_some() {
                return Err(Error::new(
                    source.outputs.locate(i).0.ident.span(),
                    format!(
                        "the output `{n}` has the name of a parameter, coordinate or input (or \
                         of a derivative of one); outputs need names of their own"
                    ),
                ));
            }
        }
    }
    let mut backend = SymbolicBackend {
        system: &mut system,
        max_nodes,
        sources: None,
    };
    // Every function is evaluated, and all their errors are reported together.
    let mut errors: Vec<Error> = Vec::new();
    let keep = |r: syn::Result<Id>, errors: &mut Vec<Error>| match r {
        Ok(v) => Some(v),
        Err(e) => {
            errors.push(e);
            None
        }
    };
    let kinetic = keep(
        evaluate_real(&mut backend, &source, &source.kinetic),
        &mut errors,
    );
    let optional = |b: &mut SymbolicBackend, f: &Option<ModelFn>, errors: &mut Vec<Error>| {
        f.as_ref()
            .and_then(|f| keep(evaluate_real(b, &source, f), errors))
    };
    let potential = optional(&mut backend, &source.potential, &mut errors);
    let dissipation = optional(&mut backend, &source.dissipation, &mut errors);
    let outputs = match &source.output_fn {
        Some(f) => match evaluate(&mut backend, &source, f) {
            Ok(v) => v,
            Err(e) => {
                errors.push(e);
                Vec::new()
            }
        },
        None => Vec::new(),
    };
    let constraints = match &source.constraints {
        Some(f) => match evaluate(&mut backend, &source, f) {
            Ok(v) => v,
            Err(e) => {
                errors.push(e);
                Vec::new()
            }
        },
        None => Vec::new(),
    };
    let rest = match &source.rest {
        Some(f) => match evaluate(&mut backend, &source, f) {
            Ok(v) => v,
            Err(e) => {
                errors.push(e);
                Vec::new()
            }
        },
        None => vec![backend.system.arena.zero(); source.coords.count()],
    };
    let mut presets = Vec::with_capacity(source.presets.len());
    for f in &source.presets {
        match preset_values(&source, f) {
            Ok(v) => presets.push((f.name(), v)),
            Err(e) => errors.push(e),
        }
    }
    if let Some(mut first) = errors.first().cloned() {
        for e in errors.into_iter().skip(1) {
            first.combine(e);
        }
        return Err(first);
    }
    let kinetic = kinetic.expect("no errors");
    system.kinetic = kinetic;
    if let Some(v) = potential {
        system.potential = v;
    }
    if let Some(d) = dissipation {
        system.dissipation = d;
    }
    system.set_constraints(constraints);
    system.outputs = outputs;
    let equations = system.derive_within(max_nodes).map_err(|e| {
        use crate::lagrange::DeriveError;
        let msg = e.to_string();
        match &e {
            // Point at the term that makes T more than quadratic in the velocities.
            DeriveError::NotQuadratic { .. } => match offending_term(&source) {
                Some(expr) => Error::new_spanned(expr, msg),
                None => Error::new_spanned(&source.kinetic.item.sig, msg),
            },
            // Point at the coordinate's field.
            DeriveError::NoInertia { coordinate } => {
                let flat = source.coords.flat_names();
                match flat.iter().position(|n| n == coordinate) {
                    Some(i) => Error::new(source.coords.locate(i).0.ident.span(), msg),
                    None => Error::new_spanned(&source.kinetic.item.sig, msg),
                }
            }
            // Point at the constraints.
            DeriveError::TooManyConstraints { .. }
            | DeriveError::ConstraintWithoutCoordinates { .. } => match &source.constraints {
                Some(f) => Error::new_spanned(&f.item.sig, msg),
                None => Error::new_spanned(&source.kinetic.item.sig, msg),
            },
            DeriveError::MasslessWithConstraints { coordinate } => {
                let flat = source.coords.flat_names();
                match flat.iter().position(|n| n == coordinate) {
                    Some(i) => Error::new(source.coords.locate(i).0.ident.span(), msg),
                    None => Error::new_spanned(&source.kinetic.item.sig, msg),
                }
            }
            _ => Error::new_spanned(&source.kinetic.item.sig, msg),
        }
    })?;
    Ok(Compiled {
        source,
        system,
        equations,
        rest,
        presets,
    })
}

/// The expression of the kinetic energy that makes it more than quadratic in the velocities:
/// T is evaluated again, recording which expression built each value.
fn offending_term(source: &ModelSource) -> Option<syn::Expr> {
    let mut system = System::new(
        &source.params.flat_names(),
        &source.coords.flat_names(),
        &source.inputs.flat_names(),
    )
    .ok()?;
    let mut backend = SymbolicBackend {
        system: &mut system,
        max_nodes: crate::symbolic::MAX_NODES,
        sources: Some(Default::default()),
    };
    let t = evaluate_real(&mut backend, source, &source.kinetic).ok()?;
    let mut sources = backend.sources.take()?;
    let id = crate::lagrange::beyond_quadratic(&system.arena, t)?;
    sources.remove(&id)
}

/// The whole expansion of `#[lagrangian(attr)] item`.
pub fn expand(attr: TokenStream, item: TokenStream) -> syn::Result<TokenStream> {
    let options = Options::parse(attr)?;
    let module: ItemMod = syn::parse2(item)?;
    let mut compiled = compile(&module)?;
    Ok(emit::model(
        &mut compiled,
        &options.krate,
        options.linearization,
    ))
}

/// The linearisation method a module's own `#[lagrangian(…)]` attribute asks for
/// ([`LinearizationMethod::Auto`] without one): how a model file read at run time honours its
/// attribute, whose other option, `crate = …`, has no meaning there.
pub fn linearization_of(module: &ItemMod) -> syn::Result<LinearizationMethod> {
    match module
        .attrs
        .iter()
        .find(|a| a.path().is_ident("lagrangian"))
    {
        Some(syn::Attribute {
            meta: syn::Meta::List(list),
            ..
        }) => Ok(Options::parse(list.tokens.clone())?.linearization),
        Some(syn::Attribute {
            meta: syn::Meta::NameValue(nv),
            ..
        }) => Err(Error::new_spanned(
            nv,
            "the attribute's options are written `#[lagrangian(option = value, …)]`",
        )),
        _ => Ok(LinearizationMethod::Auto),
    }
}

/// The attribute's options: `#[lagrangian]`, `#[lagrangian(crate = path::to::biovib_core)]`,
/// `#[lagrangian(linearize = symbolic)]` or `linearize = forward` (see [`LinearizationMethod`]),
/// separated by commas.
struct Options {
    krate: syn::Path,
    linearization: LinearizationMethod,
}

impl Options {
    fn parse(attr: TokenStream) -> syn::Result<Options> {
        let mut options = Options {
            krate: syn::parse_quote!(::biovib_core),
            linearization: LinearizationMethod::Auto,
        };
        if attr.is_empty() {
            return Ok(options);
        }
        let mut seen: Vec<String> = Vec::new();
        let parser = syn::meta::parser(|meta| {
            if let Some(name) = meta.path.get_ident().map(|i| i.to_string()) {
                if seen.contains(&name) {
                    return Err(meta.error(format!("the option `{name}` is given twice")));
                }
                seen.push(name);
            }
            if meta.path.is_ident("crate") {
                options.krate = meta.value()?.parse()?;
                Ok(())
            } else if meta.path.is_ident("linearize") {
                let how: syn::Ident = meta.value()?.parse()?;
                options.linearization = match how.to_string().as_str() {
                    "symbolic" => LinearizationMethod::Symbolic,
                    "forward" => LinearizationMethod::Forward,
                    _ => {
                        return Err(syn::Error::new(
                            how.span(),
                            "`linearize` is `symbolic` (derived and compiled with the model) or \
                             `forward` (differentiated from the equations' tape at run time)",
                        ));
                    }
                };
                Ok(())
            } else {
                Err(meta.error(
                    "unknown option; the options are `crate = path::to::biovib_core` and \
                     `linearize = symbolic` or `linearize = forward`",
                ))
            }
        });
        syn::parse::Parser::parse2(parser, attr)?;
        Ok(options)
    }
}
