//! `#[derive(CoefficientTable)]`: the names, count and element-wise maps of
//! `Coefficients<T>`, whose every field is one `T`.

use proc_macro2::TokenStream;
use quote::quote;
use syn::DeriveInput;

use crate::attrs::{ident, named_fields};

pub fn expand(input: &DeriveInput) -> syn::Result<TokenStream> {
    let table = &input.ident;
    let fields: Vec<_> = named_fields(input)?.into_iter().map(ident).collect();
    let keys = fields.iter().map(|f| f.to_string());
    let count = fields.len();
    Ok(quote! {
        impl<T> #table<T> {
            /// The coefficients' names in declaration order: the order of the GPU's `Params`.
            pub const NAMES: &'static [&'static str] = &[#(#keys),*];
            /// How many coefficients there are.
            pub const COUNT: usize = #count;
        }

        impl<T: Copy> #table<T> {
            /// Every coefficient mapped through `f` (a cast to f32, a splat to a lane type).
            pub fn map<U>(&self, f: impl Fn(T) -> U) -> #table<U> {
                #table { #(#fields: f(self.#fields),)* }
            }

            /// One coefficient set whose every field is `f` of that field across `sets` (one
            /// set per lane, packed into a vector).
            pub fn gather<U>(sets: &[Self], f: impl Fn(&[T]) -> U) -> #table<U> {
                #table {
                    #(#fields: f(&sets.iter().map(|s| s.#fields).collect::<Vec<T>>()),)*
                }
            }

            /// The fields in declaration order (the layout of the GPU's `Params`).
            pub fn values(&self) -> [T; #count] {
                [#(self.#fields),*]
            }
        }
    })
}
