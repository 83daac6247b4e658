//! Reads a `#[lagrangian]` module: its `Params`, `Coords` and `Inputs` structs, its model
//! functions (energies, rest posture, presets), its constants and its documentation.
//! Everything it does not accept is a `syn::Error` spanning the offending tokens.

use std::collections::HashMap;

use quote::ToTokens;
use syn::{
    Error, Expr, FnArg, Item, ItemConst, ItemFn, ItemMod, ItemStruct, Lit, Pat, ReturnType, Type,
};

use crate::symbolic::SymbolKind;

/// Largest length of an array field.
pub const MAX_ARRAY_LEN: i64 = 100_000;

/// Names the macro generates inside the module; the module must not define them.
pub const RESERVED: [&str; 6] = [
    "Model",
    "EQUATIONS",
    "generic",
    "DOF",
    "INPUT_COUNT",
    "PARAM_COUNT",
];

/// The attribute that marks a parameter preset: `#[preset] pub fn name() -> Params { … }`.
pub const PRESET_ATTRIBUTE: &str = "preset";

/// One field of `Params`, `Coords` or `Inputs`: a scalar or an array of `len` values.
#[derive(Clone, Debug)]
pub struct Field {
    /// Field name.
    pub ident: syn::Ident,
    /// Array length, or `None` for a scalar.
    pub len: Option<usize>,
    /// Index of the field's first value in the flattened list.
    pub offset: usize,
    /// The first paragraph of the field's documentation, on one line.
    pub doc: String,
}

/// The fields of one of the model's structs, flattened in declaration order.
#[derive(Clone, Default)]
pub struct FieldGroup {
    /// The struct, if the module defines it.
    pub item: Option<ItemStruct>,
    /// Its fields.
    pub fields: Vec<Field>,
}

impl FieldGroup {
    /// Number of flattened values.
    pub fn count(&self) -> usize {
        self.fields.iter().map(|f| f.len.unwrap_or(1)).sum()
    }

    /// Flattened names: `x` for a scalar, `x_0`, `x_1`, … for an array.
    pub fn flat_names(&self) -> Vec<String> {
        let mut v = Vec::new();
        for f in &self.fields {
            match f.len {
                None => v.push(f.ident.to_string()),
                Some(n) => v.extend((0..n).map(|i| format!("{}_{i}", f.ident))),
            }
        }
        v
    }

    /// Each field's name, array length and documentation, the struct's unit appended to a
    /// field's documentation that names none when `inherit` (coordinates, inputs, outputs).
    pub fn documented(&self, inherit: bool) -> Vec<(String, Option<usize>, String)> {
        let struct_doc = self
            .item
            .as_ref()
            .filter(|_| inherit)
            .map(|i| first_paragraph(&doc_text(&i.attrs)))
            .unwrap_or_default();
        let struct_unit = crate::units::unit_of(&struct_doc).to_string();
        self.fields
            .iter()
            .map(|f| {
                let name = f.ident.to_string();
                let doc = if crate::units::unit_of(&f.doc).is_empty() && !struct_unit.is_empty() {
                    let text = f.doc.trim().trim_end_matches('.');
                    if text.is_empty() {
                        format!("{name}, {struct_unit}.")
                    } else {
                        format!("{text}, {struct_unit}.")
                    }
                } else {
                    f.doc.clone()
                };
                (name, f.len, doc)
            })
            .collect()
    }

    /// The field called `name`.
    pub fn field(&self, name: &str) -> Option<&Field> {
        self.fields.iter().find(|f| f.ident == name)
    }

    /// Field and element of flattened value `index`.
    pub fn locate(&self, index: usize) -> (&Field, Option<usize>) {
        for f in &self.fields {
            let n = f.len.unwrap_or(1);
            if index < f.offset + n {
                return (f, f.len.map(|_| index - f.offset));
            }
        }
        panic!("flattened index {index} out of range")
    }

    /// The struct's name, for messages.
    pub fn name(&self) -> String {
        self.item
            .as_ref()
            .map_or_else(String::new, |s| s.ident.to_string())
    }
}

/// What an argument of a model function stands for.
#[derive(Copy, Clone, PartialEq, Eq, Debug)]
pub enum ArgRole {
    /// `&Params`.
    Params,
    /// `&Coords` holding positions q.
    Coords,
    /// `&Coords` holding velocities q̇.
    Velocities,
    /// `&Inputs` holding u.
    Inputs,
    /// `&Inputs` holding u̇.
    InputRates,
    /// `f64` time t.
    Time,
}

impl ArgRole {
    /// What value `index` (flattened) of this argument is.
    pub fn kind(self, index: usize) -> SymbolKind {
        match self {
            ArgRole::Params => SymbolKind::Param(index),
            ArgRole::Coords => SymbolKind::Coord { index, order: 0 },
            ArgRole::Velocities => SymbolKind::Coord { index, order: 1 },
            ArgRole::Inputs => SymbolKind::Input { index, order: 0 },
            ArgRole::InputRates => SymbolKind::Input { index, order: 1 },
            ArgRole::Time => SymbolKind::Time,
        }
    }
}

/// Which model function a function is.
#[derive(Copy, Clone, PartialEq, Eq, Debug)]
pub enum FnKind {
    /// `kinetic`, T.
    Kinetic,
    /// `potential`, V.
    Potential,
    /// `dissipation`, D.
    Dissipation,
    /// `rest`: where the static-equilibrium search starts.
    Rest,
    /// `constraints`: the residuals φ(q, u, t) of the holonomic constraints.
    Constraints,
    /// `outputs`: named quantities y(q, u, t) (points, lengths, strains).
    Outputs,
    /// A `#[preset]` parameter set.
    Preset,
}

impl FnKind {
    /// The function's name in the module (presets have their own names).
    pub fn name(self) -> &'static str {
        match self {
            FnKind::Kinetic => "kinetic",
            FnKind::Potential => "potential",
            FnKind::Dissipation => "dissipation",
            FnKind::Rest => "rest",
            FnKind::Constraints => "constraints",
            FnKind::Outputs => "outputs",
            FnKind::Preset => "preset",
        }
    }

    /// The kind of the function with this name (presets are found by their attribute).
    fn of_name(name: &str) -> Option<FnKind> {
        Some(match name {
            "kinetic" => FnKind::Kinetic,
            "potential" => FnKind::Potential,
            "dissipation" => FnKind::Dissipation,
            "rest" => FnKind::Rest,
            "constraints" => FnKind::Constraints,
            "outputs" => FnKind::Outputs,
            _ => return None,
        })
    }

    /// The signature, for messages.
    fn signature(self) -> &'static str {
        match self {
            FnKind::Kinetic | FnKind::Dissipation => {
                "(p: &Params, [q: &Coords,] v: &Coords[, [u: &Inputs,] du: &Inputs][, t: f64]) -> f64"
            }
            FnKind::Potential => "(p: &Params, q: &Coords[, u: &Inputs][, t: f64]) -> f64",
            FnKind::Rest => "(p: &Params) -> Coords",
            FnKind::Constraints => "(p: &Params, q: &Coords[, u: &Inputs][, t: f64]) -> [f64; K]",
            FnKind::Outputs => "(p: &Params, q: &Coords[, u: &Inputs][, t: f64]) -> Outputs",
            FnKind::Preset => "() -> Params",
        }
    }

    /// Whether a single `&Coords` (or `&Inputs`) argument holds velocities (rates).
    fn velocity_like(self) -> bool {
        matches!(self, FnKind::Kinetic | FnKind::Dissipation)
    }
}

/// What a model function returns.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Returns {
    /// One number (an energy).
    Real,
    /// A `Params` value.
    Params,
    /// A `Coords` value.
    Coords,
    /// An array of this many numbers (the constraint residuals).
    Array(usize),
    /// An `Outputs` value.
    Outputs,
}

/// A model function with its arguments' roles.
#[derive(Clone)]
pub struct ModelFn {
    /// The function as written.
    pub item: ItemFn,
    /// Which function it is.
    pub kind: FnKind,
    /// Argument names and roles.
    pub args: Vec<(String, ArgRole)>,
    /// What it returns.
    pub returns: Returns,
}

impl ModelFn {
    /// The function's name.
    pub fn name(&self) -> String {
        self.item.sig.ident.to_string()
    }
}

/// Everything the macro reads from the module.
#[derive(Clone)]
pub struct ModelSource {
    /// The module as written.
    pub module: ItemMod,
    /// The module's documentation (its doc comments joined, Markdown).
    pub doc: String,
    /// `Params`.
    pub params: FieldGroup,
    /// `Coords`.
    pub coords: FieldGroup,
    /// `Inputs` (empty when the module has none).
    pub inputs: FieldGroup,
    /// `Outputs` (empty when the module has none).
    pub outputs: FieldGroup,
    /// Integer `const` items with literal values, usable as array lengths of fields.
    pub consts: HashMap<String, i64>,
    /// Every `const` item of the module, evaluated on demand (numbers, arrays, integers).
    pub const_items: HashMap<String, ItemConst>,
    /// `kinetic` (required).
    pub kinetic: ModelFn,
    /// `potential` (optional: zero).
    pub potential: Option<ModelFn>,
    /// `dissipation` (optional: zero).
    pub dissipation: Option<ModelFn>,
    /// `rest` (optional: the origin).
    pub rest: Option<ModelFn>,
    /// `constraints` (optional: none).
    pub constraints: Option<ModelFn>,
    /// `outputs` (with `Outputs`; optional: none).
    pub output_fn: Option<ModelFn>,
    /// The `#[preset]` functions, in the order written (the first is the default).
    pub presets: Vec<ModelFn>,
}

impl ModelSource {
    /// The fields an argument role reads.
    pub fn group(&self, role: ArgRole) -> Option<&FieldGroup> {
        match role {
            ArgRole::Params => Some(&self.params),
            ArgRole::Coords | ArgRole::Velocities => Some(&self.coords),
            ArgRole::Inputs | ArgRole::InputRates => Some(&self.inputs),
            ArgRole::Time => None,
        }
    }

    /// The fields of a returned struct.
    pub fn returned(&self, r: Returns) -> Option<&FieldGroup> {
        match r {
            Returns::Real | Returns::Array(_) => None,
            Returns::Params => Some(&self.params),
            Returns::Coords => Some(&self.coords),
            Returns::Outputs => Some(&self.outputs),
        }
    }

    /// The preset called `name`.
    pub fn preset(&self, name: &str) -> Option<&ModelFn> {
        self.presets.iter().find(|p| p.item.sig.ident == name)
    }

    /// The first line of the documentation, without a final full stop: the model's title.
    pub fn title(&self) -> String {
        let first = self.doc.split("\n\n").next().unwrap_or("");
        first
            .replace('\n', " ")
            .trim()
            .trim_end_matches('.')
            .to_string()
    }
}

/// The documentation of an item: its `#[doc]` attributes, one line each, with the one space
/// after `///` removed.
pub fn doc_text(attrs: &[syn::Attribute]) -> String {
    let mut lines = Vec::new();
    for attr in attrs {
        if attr.path().is_ident("doc")
            && let syn::Meta::NameValue(nv) = &attr.meta
            && let Expr::Lit(l) = &nv.value
            && let Lit::Str(s) = &l.lit
        {
            let text = s.value();
            if text.trim().is_empty() {
                lines.push(String::new());
            }
            for line in text.lines() {
                lines.push(
                    line.strip_prefix(' ')
                        .unwrap_or(line)
                        .trim_end()
                        .to_string(),
                );
            }
        }
    }
    lines.join("\n").trim().to_string()
}

/// The first paragraph of a doc text, on one line.
pub fn first_paragraph(doc: &str) -> String {
    doc.split("\n\n")
        .next()
        .unwrap_or("")
        .split_whitespace()
        .collect::<Vec<_>>()
        .join(" ")
}

/// True when `item` carries `#[preset]`.
pub fn is_preset(item: &ItemFn) -> bool {
    item.attrs
        .iter()
        .any(|a| a.path().is_ident(PRESET_ATTRIBUTE))
}

/// Reads the module.
pub fn read(module: &ItemMod) -> syn::Result<ModelSource> {
    let Some((_, items)) = &module.content else {
        return Err(Error::new_spanned(
            module,
            "#[lagrangian] needs an inline module: `mod name { … }`",
        ));
    };
    let mut consts = HashMap::new();
    let mut const_items = HashMap::new();
    for item in items {
        if let Item::Const(c) = item {
            const_items.insert(c.ident.to_string(), c.clone());
            if let Expr::Lit(l) = ungrouped(&c.expr)
                && let Lit::Int(i) = &l.lit
                // Constants that do not fit an i64 cannot be lengths: ignore them here.
                && let Ok(v) = i.base10_parse::<i64>()
            {
                consts.insert(c.ident.to_string(), v);
            }
        }
    }
    let mut structs: HashMap<String, ItemStruct> = HashMap::new();
    let mut fns: HashMap<String, ItemFn> = HashMap::new();
    let mut preset_items: Vec<ItemFn> = Vec::new();
    for item in items {
        let ident = match item {
            Item::Struct(s) => Some(&s.ident),
            Item::Fn(f) => Some(&f.sig.ident),
            Item::Const(c) => Some(&c.ident),
            Item::Mod(m) => Some(&m.ident),
            Item::Static(s) => Some(&s.ident),
            Item::Enum(e) => Some(&e.ident),
            Item::Type(t) => Some(&t.ident),
            _ => None,
        };
        if let Some(id) = ident
            && RESERVED.contains(&id.to_string().as_str())
        {
            return Err(Error::new_spanned(
                id,
                format!("`{id}` is generated by #[lagrangian]; choose another name"),
            ));
        }
        match item {
            Item::Struct(s)
                if ["Params", "Coords", "Inputs", "Outputs"]
                    .contains(&s.ident.to_string().as_str()) =>
            {
                structs.insert(s.ident.to_string(), s.clone());
            }
            Item::Fn(f) if is_preset(f) => preset_items.push(f.clone()),
            Item::Fn(f) if FnKind::of_name(&f.sig.ident.to_string()).is_some() => {
                fns.insert(f.sig.ident.to_string(), f.clone());
            }
            _ => {}
        }
    }
    let span = module.ident.span();
    // The structs' errors are reported together.
    let mut errors: Vec<Error> = Vec::new();
    let mut group = |name: &str, errors: &mut Vec<Error>| match structs.remove(name) {
        Some(s) => match fields_of(s, &consts) {
            Ok(g) => Some(g),
            Err(e) => {
                errors.push(e);
                Some(FieldGroup::default())
            }
        },
        None => None,
    };
    let params = group("Params", &mut errors).unwrap_or_default();
    let coords = group("Coords", &mut errors);
    let inputs = group("Inputs", &mut errors).unwrap_or_default();
    let outputs = group("Outputs", &mut errors).unwrap_or_default();
    if let Some(mut first) = errors.first().cloned() {
        for e in errors.into_iter().skip(1) {
            first.combine(e);
        }
        return Err(first);
    }
    let coords = match coords {
        Some(c) => c,
        None => {
            return Err(Error::new(
                span,
                "a model needs `pub struct Coords { … }` with its generalised coordinates",
            ));
        }
    };
    if coords.count() == 0 {
        return Err(Error::new_spanned(
            coords.item.as_ref().map(|s| &s.ident),
            "`Coords` needs at least one coordinate",
        ));
    }
    let Some(kinetic) = fns.remove("kinetic") else {
        return Err(Error::new(
            span,
            "a model needs `fn kinetic(p: &Params, q: &Coords, v: &Coords) -> f64`, its kinetic energy",
        ));
    };
    let has_inputs = !inputs.fields.is_empty();
    let model_fn = |item: ItemFn, kind: FnKind| read_fn(item, kind, has_inputs, &consts);
    let mut presets = Vec::with_capacity(preset_items.len());
    for item in preset_items {
        let f = model_fn(item, FnKind::Preset)?;
        if presets
            .iter()
            .any(|p: &ModelFn| p.item.sig.ident == f.item.sig.ident)
        {
            return Err(Error::new_spanned(
                &f.item.sig.ident,
                "a preset of this name exists already",
            ));
        }
        presets.push(f);
    }
    Ok(ModelSource {
        module: module.clone(),
        doc: doc_text(&module.attrs),
        kinetic: model_fn(kinetic, FnKind::Kinetic)?,
        potential: fns
            .remove("potential")
            .map(|f| model_fn(f, FnKind::Potential))
            .transpose()?,
        dissipation: fns
            .remove("dissipation")
            .map(|f| model_fn(f, FnKind::Dissipation))
            .transpose()?,
        rest: fns
            .remove("rest")
            .map(|f| model_fn(f, FnKind::Rest))
            .transpose()?,
        constraints: fns
            .remove("constraints")
            .map(|f| model_fn(f, FnKind::Constraints))
            .transpose()?,
        output_fn: match (fns.remove("outputs"), &outputs.item) {
            (Some(f), Some(_)) => Some(model_fn(f, FnKind::Outputs)?),
            (Some(f), None) => {
                return Err(Error::new_spanned(
                    &f.sig.ident,
                    "`outputs` returns `Outputs`: the module needs `pub struct Outputs { … }` with \
                     the outputs' fields (f64 or arrays, documented with their units)",
                ));
            }
            (None, Some(item)) => {
                return Err(Error::new_spanned(
                    &item.ident,
                    "`Outputs` needs `fn outputs(p: &Params, q: &Coords[, u: &Inputs][, t: f64]) \
                     -> Outputs`, which computes them",
                ));
            }
            (None, None) => None,
        },
        presets,
        params,
        coords,
        inputs,
        outputs,
        consts,
        const_items,
    })
}

fn fields_of(item: ItemStruct, consts: &HashMap<String, i64>) -> syn::Result<FieldGroup> {
    if !item.generics.params.is_empty() {
        return Err(Error::new_spanned(
            &item.generics,
            "model structs cannot be generic",
        ));
    }
    let syn::Fields::Named(named) = &item.fields else {
        return Err(Error::new_spanned(
            &item.ident,
            "model structs need named fields: `pub struct Params { pub m: f64 }`",
        ));
    };
    let mut fields = Vec::new();
    let mut offset = 0;
    let mut errors: Option<Error> = None;
    for f in &named.named {
        let ident = f.ident.clone().expect("named field");
        let len = match &f.ty {
            t if is_f64(t) => Ok(None),
            Type::Array(a) if is_f64(&a.elem) => array_len(&a.len, consts).map(Some),
            other => Err(Error::new_spanned(
                other,
                "model fields are `f64` or `[f64; N]` (values in SI units)",
            )),
        };
        // Every field's error is reported, not only the first.
        let len = match len {
            Ok(l) => l,
            Err(e) => {
                match &mut errors {
                    Some(all) => all.combine(e),
                    None => errors = Some(e),
                }
                continue;
            }
        };
        let doc = first_paragraph(&doc_text(&f.attrs));
        fields.push(Field {
            ident,
            len,
            offset,
            doc,
        });
        offset += len.unwrap_or(1);
    }
    if let Some(e) = errors {
        return Err(e);
    }
    Ok(FieldGroup {
        item: Some(item),
        fields,
    })
}

/// `e` without the invisible groups a `macro_rules!` expansion wraps its fragments in (and
/// without parentheses): a model stamped out by a declarative macro reads like a written one.
fn ungrouped(mut e: &Expr) -> &Expr {
    loop {
        match e {
            Expr::Group(g) => e = &g.expr,
            Expr::Paren(p) => e = &p.expr,
            _ => return e,
        }
    }
}

fn array_len(e: &Expr, consts: &HashMap<String, i64>) -> syn::Result<usize> {
    let v = match ungrouped(e) {
        Expr::Lit(l) => match &l.lit {
            Lit::Int(i) => Some(i.base10_parse::<i64>()?),
            _ => None,
        },
        Expr::Path(p) => p
            .path
            .get_ident()
            .and_then(|i| consts.get(&i.to_string()).copied()),
        _ => None,
    };
    match v {
        Some(n) if n > 0 && n <= MAX_ARRAY_LEN => Ok(n as usize),
        Some(n) if n > MAX_ARRAY_LEN => Err(Error::new_spanned(
            e,
            format!("array fields hold at most {MAX_ARRAY_LEN} values"),
        )),
        _ => Err(Error::new_spanned(
            e,
            "array lengths must be positive integer literals or `const` items of the module",
        )),
    }
}

/// True for the type `f64`.
pub fn is_f64(t: &Type) -> bool {
    matches!(t, Type::Path(p) if p.qself.is_none() && p.path.is_ident("f64"))
}

/// The name of a plain type path (`Params`), if `t` is one.
fn type_name(t: &Type) -> Option<String> {
    match t {
        Type::Path(p) if p.qself.is_none() => p.path.get_ident().map(|i| i.to_string()),
        _ => None,
    }
}

fn ref_to(t: &Type) -> Option<String> {
    if let Type::Reference(r) = t
        && r.mutability.is_none()
    {
        return type_name(&r.elem);
    }
    None
}

fn read_fn(
    item: ItemFn,
    kind: FnKind,
    has_inputs: bool,
    consts: &HashMap<String, i64>,
) -> syn::Result<ModelFn> {
    let sig = &item.sig;
    let name = if kind == FnKind::Preset {
        sig.ident.to_string()
    } else {
        kind.name().to_string()
    };
    let wrong = |at: &dyn quote::ToTokens, what: &str| {
        Error::new_spanned(
            at.to_token_stream(),
            format!(
                "{what}; the signature of `{name}` is `fn {name}{}`",
                kind.signature()
            ),
        )
    };
    if !sig.generics.params.is_empty() {
        return Err(wrong(&sig.generics, "model functions cannot be generic"));
    }
    if sig.asyncness.is_some() || sig.constness.is_some() || sig.variadic.is_some() {
        return Err(wrong(&sig.ident, "model functions are plain `fn`s"));
    }
    let (expected, mut returns) = match kind {
        FnKind::Kinetic | FnKind::Potential | FnKind::Dissipation => ("f64", Returns::Real),
        FnKind::Rest => ("Coords", Returns::Coords),
        FnKind::Preset => ("Params", Returns::Params),
        FnKind::Constraints => ("[f64; K]", Returns::Array(0)),
        FnKind::Outputs => ("Outputs", Returns::Outputs),
    };
    match &sig.output {
        ReturnType::Type(_, t) if kind == FnKind::Constraints => match &**t {
            Type::Array(a) if is_f64(&a.elem) => {
                let k = array_len(&a.len, consts).map_err(|_| {
                    wrong(
                        &a.len,
                        "the number of constraints must be a positive integer literal or a \
                         `const` item of the module",
                    )
                })?;
                returns = Returns::Array(k);
            }
            other => {
                return Err(wrong(
                    other,
                    "`constraints` returns its residuals as an array `[f64; K]`",
                ));
            }
        },
        ReturnType::Type(_, t) if is_f64(t) && expected == "f64" => {}
        ReturnType::Type(_, t) if type_name(t).as_deref() == Some(expected) => {}
        ReturnType::Type(_, t) => return Err(wrong(t, &format!("`{name}` returns `{expected}`"))),
        ReturnType::Default => {
            return Err(wrong(&sig.ident, &format!("`{name}` returns `{expected}`")));
        }
    }
    if kind == FnKind::Preset {
        if let Some(arg) = sig.inputs.first() {
            return Err(wrong(arg, "a preset takes no arguments"));
        }
        return Ok(ModelFn {
            item,
            kind,
            args: Vec::new(),
            returns,
        });
    }
    let mut coords = Vec::new();
    let mut inputs = Vec::new();
    let mut out = Vec::new();
    let mut seen_params = false;
    let mut seen_time = false;
    let takes_state = kind != FnKind::Rest;
    for arg in &sig.inputs {
        let FnArg::Typed(pt) = arg else {
            return Err(wrong(arg, "model functions take no `self`"));
        };
        let arg_name = match &*pt.pat {
            Pat::Ident(pi) if pi.by_ref.is_none() && pi.subpat.is_none() => pi.ident.to_string(),
            other => return Err(wrong(other, "arguments must be plain names")),
        };
        let ty = &*pt.ty;
        let type_of = if is_f64(ty) {
            "f64".to_string()
        } else {
            ref_to(ty).unwrap_or_default()
        };
        match type_of.as_str() {
            "Params" if !seen_params => {
                seen_params = true;
                out.push((arg_name, ArgRole::Params));
            }
            "Coords" if takes_state => {
                coords.push((arg_name, out.len(), pt.ty.to_token_stream()));
                // Placeholder to keep argument order; assigned below.
                out.push((String::new(), ArgRole::Time));
            }
            "Inputs" if has_inputs && takes_state => {
                inputs.push((arg_name, out.len(), pt.ty.to_token_stream()));
                out.push((String::new(), ArgRole::Time));
            }
            "f64" if !seen_time && takes_state => {
                seen_time = true;
                out.push((arg_name, ArgRole::Time));
            }
            _ => return Err(wrong(ty, "unexpected argument type")),
        }
    }
    if matches!(kind, FnKind::Constraints | FnKind::Outputs)
        && (coords.len() > 1 || inputs.len() > 1)
    {
        let extra = if coords.len() > 1 {
            &coords[1]
        } else {
            &inputs[1]
        };
        return Err(wrong(
            &extra.2,
            "constraints and outputs depend on positions, inputs and time only, not on \
             velocities (the outputs' rates are derived)",
        ));
    }
    let velocity_like = kind.velocity_like();
    let assign = |list: &[(String, usize, proc_macro2::TokenStream)],
                  one: ArgRole,
                  first: ArgRole,
                  second: ArgRole,
                  out: &mut Vec<(String, ArgRole)>|
     -> syn::Result<()> {
        match list.len() {
            0 => {}
            1 => out[list[0].1] = (list[0].0.clone(), one),
            2 if velocity_like => {
                out[list[0].1] = (list[0].0.clone(), first);
                out[list[1].1] = (list[1].0.clone(), second);
            }
            _ => {
                return Err(wrong(
                    &list[list.len() - 1].2,
                    "too many arguments of this type",
                ));
            }
        }
        Ok(())
    };
    if velocity_like {
        if coords.is_empty() {
            return Err(wrong(&sig.ident, "missing the velocities `v: &Coords`"));
        }
        assign(
            &coords,
            ArgRole::Velocities,
            ArgRole::Coords,
            ArgRole::Velocities,
            &mut out,
        )?;
        assign(
            &inputs,
            ArgRole::InputRates,
            ArgRole::Inputs,
            ArgRole::InputRates,
            &mut out,
        )?;
    } else {
        let c = ArgRole::Coords;
        assign(&coords, c, c, c, &mut out)?;
        let i = ArgRole::Inputs;
        assign(&inputs, i, i, i, &mut out)?;
    }
    Ok(ModelFn {
        item,
        kind,
        args: out,
        returns,
    })
}
