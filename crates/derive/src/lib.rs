//! The derive macros of fre's core tables. Each table is a plain `pub struct` (grep finds
//! `struct Params`, go-to-definition lands on the field); its rows' metadata are attributes on
//! the fields, and the derive generates what used to be written beside the struct by hand: the
//! parameter table and its deserialisation, the record's columns, the coefficients' names and
//! maps, the accumulators' rows and conversions, the WGSL description of a GPU mirror.
//!
//! The generated code names the crates it uses by absolute path (`::fre_model`, `::fre_gpu`),
//! which is why those crates declare `extern crate self as …`.

use proc_macro::TokenStream;
use syn::{parse_macro_input, DeriveInput};

mod accumulators;
mod attrs;
mod coefficients;
mod columns;
mod gpu_struct;
mod params;
mod variants;

/// The parameter table of `Params`: `#[param(unit = "m", bound = Bound::Positive, paper = 0.15)]`
/// on each field (`paper = v`, `fre = v` or `open`; a default that is a rule of other
/// parameters adds `rule = "text"` and, where its value in effect differs from the field,
/// `effective = |p: &Params| …`). The first line of the field's doc is its meaning. Generates
/// `Params::TABLE` (one `ParamSpec` per field) and `Deserialize` with the table's defaults.
#[proc_macro_derive(ParamTable, attributes(param))]
pub fn param_table(input: TokenStream) -> TokenStream {
    expand(parse_macro_input!(input as DeriveInput), params::expand)
}

/// The columns of a record: `#[column(Smooth, unit = "J")]` on each field (several for an
/// array field, each with its `name`, `value = |r| …` and `set = |r, v| …`),
/// `#[derived_column(…)]` on the struct for a function of other fields. Generates
/// `Self::COLUMNS`, in field order and then the derived ones, each column with its getter and,
/// for a stored (not derived) column, its setter.
#[proc_macro_derive(Columns, attributes(column, derived_column))]
pub fn columns(input: TokenStream) -> TokenStream {
    expand(parse_macro_input!(input as DeriveInput), columns::expand)
}

/// The names, count and element-wise maps of a struct of coefficients `Coefficients<T>` whose
/// every field is a `T`.
#[proc_macro_derive(CoefficientTable)]
pub fn coefficient_table(input: TokenStream) -> TokenStream {
    expand(
        parse_macro_input!(input as DeriveInput),
        coefficients::expand,
    )
}

/// The accumulator table `Accumulators<R: Rows>`: `#[acc(sum)]`, `#[acc(windows)]`,
/// `#[acc(per_chamber)]`, `#[acc(count)]`, `#[acc(steps)]` or `#[acc(min|max|first, init =
/// Infinity|NegInfinity|Zero|Omega|TCore)]` on each field, whose type is the holding `R` gives
/// that kind (`R::Sum`, `R::Value`, …). Generates the rows, the initial value and the
/// conversion from one holding to another.
#[proc_macro_derive(AccumulatorTable, attributes(acc))]
pub fn accumulator_table(input: TokenStream) -> TokenStream {
    expand(
        parse_macro_input!(input as DeriveInput),
        accumulators::expand,
    )
}

/// A `#[repr(C)]` struct shared with the shader: `#[wgsl(name = "Params")]` on the struct,
/// `#[wgsl(names = NAMES)]` on an `[f32; N]` field that stands for one WGSL member per name.
/// Generates `WgslType` and `GpuStruct` (its WGSL members and their Rust offsets).
#[proc_macro_derive(GpuStruct, attributes(wgsl))]
pub fn gpu_struct(input: TokenStream) -> TokenStream {
    expand(parse_macro_input!(input as DeriveInput), gpu_struct::expand)
}

/// Every variant of a unit-only enum, in declaration order: `Self::VARIANTS`. An ordered list
/// of them (`Regime::ALL`) is this, or is held to it by a test.
#[proc_macro_derive(Variants)]
pub fn variants(input: TokenStream) -> TokenStream {
    expand(parse_macro_input!(input as DeriveInput), variants::expand)
}

fn expand(
    input: DeriveInput,
    f: fn(&DeriveInput) -> syn::Result<proc_macro2::TokenStream>,
) -> TokenStream {
    f(&input)
        .unwrap_or_else(syn::Error::into_compile_error)
        .into()
}
