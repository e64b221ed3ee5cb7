//! `#[derive(ParamTable)]`: the parameter table and the scenario deserialisation of `Params`
//! from its fields' `#[param]` attributes.

use proc_macro2::TokenStream;
use quote::{format_ident, quote};
use syn::{DeriveInput, Expr, LitStr};

use crate::attrs::{first_doc_line, ident, named_fields};

/// Where a row's default comes from, with the default.
enum Default {
    Paper(Expr),
    Fre(Expr),
    Open,
}

pub fn expand(input: &DeriveInput) -> syn::Result<TokenStream> {
    let params = &input.ident;
    let raw = format_ident!("Raw{params}");
    let fields = named_fields(input)?;
    let mut raw_fields = Vec::new();
    let mut from_raw = Vec::new();
    let mut rows = Vec::new();
    for field in fields {
        let name = ident(field);
        let ty = &field.ty;
        let key = name.to_string();
        let meaning = first_doc_line(field).ok_or_else(|| {
            syn::Error::new_spanned(name, "a parameter's first doc line is its meaning")
        })?;
        let attr = field
            .attrs
            .iter()
            .find(|a| a.path().is_ident("param"))
            .ok_or_else(|| syn::Error::new_spanned(name, "a parameter needs #[param(...)]"))?;
        let (mut unit, mut bound, mut default, mut rule, mut effective) =
            (None, None, None, None, None);
        // `open` (no default) implies it; `left_open` marks one with a default of fre's.
        let mut left_open = false;
        attr.parse_nested_meta(|meta| {
            let p = &meta.path;
            if p.is_ident("unit") {
                unit = Some(meta.value()?.parse::<LitStr>()?);
            } else if p.is_ident("bound") {
                bound = Some(meta.value()?.parse::<Expr>()?);
            } else if p.is_ident("paper") {
                default = Some(Default::Paper(meta.value()?.parse()?));
            } else if p.is_ident("fre") {
                default = Some(Default::Fre(meta.value()?.parse()?));
            } else if p.is_ident("open") {
                default = Some(Default::Open);
                left_open = true;
            } else if p.is_ident("left_open") {
                left_open = true;
            } else if p.is_ident("rule") {
                rule = Some(meta.value()?.parse::<LitStr>()?);
            } else if p.is_ident("effective") {
                effective = Some(meta.value()?.parse::<Expr>()?);
            } else {
                return Err(meta.error(
                    "expected unit, bound, paper = …, fre = …, open, left_open, rule or effective",
                ));
            }
            Ok(())
        })?;
        let missing = |what: &str| syn::Error::new_spanned(attr, format!("{key}: no {what}"));
        let unit = unit.ok_or_else(|| missing("unit"))?;
        let bound = bound.ok_or_else(|| missing("bound"))?;
        let default = default.ok_or_else(|| missing("provenance (paper = …, fre = … or open)"))?;
        let (provenance, default_value) = match &default {
            Default::Paper(e) => (quote!(Paper), quote!(Some::<#ty>(#e))),
            Default::Fre(e) => (quote!(Fre), quote!(Some::<#ty>(#e))),
            Default::Open => (quote!(Open), quote!(None::<#ty>)),
        };
        let shown = match (&default, &rule) {
            (Default::Open, _) => quote!(String::from("required")),
            (_, Some(rule)) => quote!(String::from(#rule)),
            (_, None) => quote!(ParamValue::shown(&#default_value.unwrap())),
        };
        let effective = match effective {
            Some(e) => quote!(#e),
            None => quote!(|p: &#params| ParamValue::number(&p.#name)),
        };
        raw_fields.push(quote!(#[serde(default)] #name: Option<#ty>));
        from_raw.push(quote! {
            #name: match raw.#name {
                Some(v) => v,
                None => #default_value
                    .ok_or_else(|| ::serde::de::Error::missing_field(#key))?,
            }
        });
        rows.push(quote! {
            ::fre_model::params::ParamSpec {
                name: #key,
                unit: #unit,
                bound: #bound,
                provenance: ::fre_model::params::DefaultSource::#provenance,
                left_open: #left_open,
                default: || { use ::fre_model::params::ParamValue; #shown },
                reset: |p: &mut #params| #default_value.map(|v| p.#name = v).is_some(),
                meaning: #meaning,
                get: |p: &#params| ::fre_model::params::ParamValue::number(&p.#name),
                effective: { use ::fre_model::params::ParamValue; #effective },
                set: |p: &mut #params, v: f64| {
                    ::fre_model::params::ParamValue::set_number(&mut p.#name, #key, v)
                },
            }
        });
    }
    Ok(quote! {
        /// What a scenario's `base` may hold: every field optional, so that a missing one
        /// takes the table's default or, where the paper leaves it open, is an error naming it.
        #[derive(::serde::Deserialize)]
        #[serde(deny_unknown_fields)]
        struct #raw {
            #(#raw_fields,)*
        }

        impl<'de> ::serde::Deserialize<'de> for #params {
            fn deserialize<D: ::serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                let raw = <#raw as ::serde::Deserialize>::deserialize(d)?;
                Ok(#params { #(#from_raw,)* })
            }
        }

        impl #params {
            /// The parameter table, one row per field in field order (generated by
            /// `#[derive(ParamTable)]` from the fields' `#[param]` attributes and doc lines).
            pub const TABLE: &'static [::fre_model::params::ParamSpec] = &[#(#rows),*];
        }
    })
}
