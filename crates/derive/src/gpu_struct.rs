//! `#[derive(GpuStruct)]`: the WGSL description of a `#[repr(C)]` struct shared with the
//! shader, its members named as the fields (or, for a field marked `#[wgsl(names = NAMES)]`,
//! one f32 member per name).

use proc_macro2::TokenStream;
use quote::quote;
use syn::{DeriveInput, Expr, LitStr};

use crate::attrs::{ident, named_fields};

pub fn expand(input: &DeriveInput) -> syn::Result<TokenStream> {
    let rust = &input.ident;
    let mut wgsl_name = None;
    for attr in input.attrs.iter().filter(|a| a.path().is_ident("wgsl")) {
        attr.parse_nested_meta(|meta| {
            if meta.path.is_ident("name") {
                wgsl_name = Some(meta.value()?.parse::<LitStr>()?);
                Ok(())
            } else {
                Err(meta.error("expected name = \"…\""))
            }
        })?;
    }
    let wgsl_name = wgsl_name.ok_or_else(|| {
        syn::Error::new_spanned(
            rust,
            "a GPU struct needs its WGSL name: #[wgsl(name = \"…\")]",
        )
    })?;
    let (impl_generics, ty_generics, where_clause) = input.generics.split_for_impl();
    let mut members = Vec::new();
    for field in named_fields(input)? {
        let name = ident(field);
        let ty = &field.ty;
        let mut names: Option<Expr> = None;
        for attr in field.attrs.iter().filter(|a| a.path().is_ident("wgsl")) {
            attr.parse_nested_meta(|meta| {
                if meta.path.is_ident("names") {
                    names = Some(meta.value()?.parse()?);
                    Ok(())
                } else {
                    Err(meta.error("expected names = …"))
                }
            })?;
        }
        let offset = quote!(::std::mem::offset_of!(Self, #name));
        members.push(match names {
            None => quote! {
                fields.push(::fre_gpu::layout::GpuField {
                    name: stringify!(#name).into(),
                    wgsl_type: <#ty as ::fre_gpu::layout::WgslType>::wgsl(),
                    offset: #offset,
                });
            },
            Some(names) => quote! {
                for (i, name) in #names.iter().enumerate() {
                    fields.push(::fre_gpu::layout::GpuField {
                        name: name.to_string(),
                        wgsl_type: <f32 as ::fre_gpu::layout::WgslType>::wgsl(),
                        offset: #offset + 4 * i,
                    });
                }
            },
        });
    }
    Ok(quote! {
        impl #impl_generics ::fre_gpu::layout::WgslType for #rust #ty_generics #where_clause {
            fn wgsl() -> String {
                #wgsl_name.into()
            }
        }

        impl #impl_generics ::fre_gpu::layout::GpuStruct for #rust #ty_generics #where_clause {
            const WGSL_NAME: &'static str = #wgsl_name;
            fn fields() -> Vec<::fre_gpu::layout::GpuField> {
                let mut fields = Vec::new();
                #(#members)*
                fields
            }
        }
    })
}
