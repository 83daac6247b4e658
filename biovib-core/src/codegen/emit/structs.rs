//! The model's structs as emitted: missing derives added, flattening helpers, the parameter
//! fields' documentation.

use proc_macro2::{Literal, TokenStream};
use quote::{format_ident, quote};
use syn::{ItemStruct, Path};

use crate::codegen::frontend::FieldGroup;
use crate::codegen::tokens::usize_lit;

/// Adds `Clone, Copy, Debug, PartialEq` derives a model struct does not have yet.
pub fn with_derives(mut item: ItemStruct) -> ItemStruct {
    let mut present: Vec<String> = Vec::new();
    for attr in &item.attrs {
        if attr.path().is_ident("derive") {
            let _ = attr.parse_nested_meta(|m| {
                if let Some(id) = m.path.segments.last() {
                    present.push(id.ident.to_string());
                }
                Ok(())
            });
        }
    }
    let missing: Vec<syn::Ident> = ["Clone", "Copy", "Debug", "PartialEq"]
        .iter()
        .filter(|d| !present.iter().any(|p| p == *d))
        .map(|d| format_ident!("{}", d))
        .collect();
    if !missing.is_empty() {
        item.attrs.push(syn::parse_quote!(#[derive(#(#missing),*)]));
    }
    item
}

/// `NAMES`, `to_array` and `from_array` for a model struct.
pub fn helpers(name: &str, group: &FieldGroup) -> TokenStream {
    let ident = format_ident!("{}", name);
    let count = group.count();
    let names = group.flat_names();
    let mut flat = Vec::new();
    let mut inits = Vec::new();
    for f in &group.fields {
        let id = &f.ident;
        match f.len {
            None => {
                flat.push(quote!(self.#id));
                let o = usize_lit(f.offset);
                inits.push(quote!(#id: v[#o]));
            }
            Some(n) => {
                let elems: Vec<TokenStream> = (0..n)
                    .map(|e| {
                        let e = usize_lit(e);
                        quote!(self.#id[#e])
                    })
                    .collect();
                flat.extend(elems);
                let src: Vec<Literal> = (0..n).map(|e| usize_lit(f.offset + e)).collect();
                inits.push(quote!(#id: [#(v[#src]),*]));
            }
        }
    }
    let doc = format!("Flattened names of the values, as in the equations (`{name}`).");
    quote! {
        impl #ident {
            #[doc = #doc]
            pub const NAMES: [&'static str; #count] = [#(#names),*];
            /// The values in the order of [`Self::NAMES`].
            pub fn to_array(&self) -> [f64; #count] {
                [#(#flat),*]
            }
            /// Builds the struct from values in the order of [`Self::NAMES`].
            pub fn from_array(v: &[f64; #count]) -> Self {
                #ident { #(#inits),* }
            }
        }
    }
}

/// The `ParamField` list of a model struct. With `inherit`, a field whose documentation names
/// no unit gets the struct's (`/// Vertical displacements, m.` on `Coords`).
pub fn param_fields(krate: &Path, params: &FieldGroup, inherit: bool) -> Vec<TokenStream> {
    params
        .documented(inherit)
        .into_iter()
        .map(|(name, len, doc)| {
            let len = match len {
                Some(n) => {
                    let n = usize_lit(n);
                    quote!(Some(#n))
                }
                None => quote!(None),
            };
            quote!(#krate::ParamField {
                name: ::std::borrow::Cow::Borrowed(#name),
                len: #len,
                doc: ::std::borrow::Cow::Borrowed(#doc),
            })
        })
        .collect()
}
