//! Model modules as the macro receives them, read from their source text: for the derivation
//! benchmark and the engine's tests, which run the macro's engine outside a compiler.
#![allow(dead_code)]

/// The first module of `source`, its `#[lagrangian]` attribute removed.
pub fn module(source: &str) -> syn::ItemMod {
    let file: syn::File = syn::parse_str(source).expect("valid Rust");
    let mut m = file
        .items
        .into_iter()
        .find_map(|i| match i {
            syn::Item::Mod(m) => Some(m),
            _ => None,
        })
        .expect("a module");
    m.attrs.retain(|a| !a.path().is_ident("lagrangian"));
    m
}

/// The source of the test chain with `links` links as module `name`: the module inside
/// `pendulum_chain!`'s rule, its fragments filled in.
pub fn chain_source(name: &str, links: usize) -> String {
    let text = include_str!("chain8.rs");
    let start = text.find("#[lagrangian(").expect("the chain's module");
    let end = text.find("// end of the chain module").expect("its end");
    text[start..end]
        .replace("$name", name)
        .replace("$links", &links.to_string())
}

/// The test chain with `links` links.
pub fn chain(links: usize) -> syn::ItemMod {
    module(&chain_source("chain", links))
}
