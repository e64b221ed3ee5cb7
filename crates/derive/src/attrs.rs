//! What every derive reads from its input: the named fields, a field's doc.

use syn::{Data, DeriveInput, Field, Fields};

/// The named fields of a struct; an error on an enum, a union or a tuple struct.
pub fn named_fields(input: &DeriveInput) -> syn::Result<Vec<&Field>> {
    match &input.data {
        Data::Struct(s) => match &s.fields {
            Fields::Named(named) => Ok(named.named.iter().collect()),
            _ => Err(syn::Error::new_spanned(
                &input.ident,
                "a table is a struct with named fields",
            )),
        },
        _ => Err(syn::Error::new_spanned(
            &input.ident,
            "a table is a struct with named fields",
        )),
    }
}

/// The first line of a field's doc comment, trimmed: a parameter's one-line meaning.
pub fn first_doc_line(field: &Field) -> Option<String> {
    field.attrs.iter().find_map(|a| {
        let syn::Meta::NameValue(nv) = &a.meta else {
            return None;
        };
        if !nv.path.is_ident("doc") {
            return None;
        }
        match &nv.value {
            syn::Expr::Lit(syn::ExprLit {
                lit: syn::Lit::Str(s),
                ..
            }) => Some(s.value().trim().to_string()),
            _ => None,
        }
    })
}

/// The field's name (named fields only reach here).
pub fn ident(field: &Field) -> &syn::Ident {
    field.ident.as_ref().expect("named field")
}

/// Whether `ty` is written as the single identifier `name` (`f64`, `u32`).
pub fn is_type(ty: &syn::Type, name: &str) -> bool {
    matches!(ty, syn::Type::Path(p) if p.qself.is_none() && p.path.is_ident(name))
}
