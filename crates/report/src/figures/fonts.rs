//! The plots' font, shipped in the repository and compiled in: plotters' pure-Rust `ab_glyph`
//! renderer needs no fontconfig or system fonts at run time.

use std::sync::Once;

use plotters::style::FontStyle;

/// DejaVu Sans (Bitstream Vera licence, `assets/fonts/DejaVu-LICENSE.txt`): covers the Greek
/// letters the axis labels use (ω, τ, ε).
static DEJAVU_SANS: &[u8] = include_bytes!("../../../../assets/fonts/DejaVuSans.ttf");

/// The family name every plot asks for.
pub const FAMILY: &str = "sans-serif";

/// Registers the font once per process; every plotting function calls this first.
pub fn ensure_registered() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        if plotters::style::register_font(FAMILY, FontStyle::Normal, DEJAVU_SANS).is_err() {
            // The bytes are compiled in and tested (report::figures::fonts tests); failure is a build bug.
            panic!("the shipped font assets/fonts/DejaVuSans.ttf is not a valid font");
        }
    });
}

#[cfg(test)]
mod tests {
    #[test]
    fn shipped_font_registers() {
        super::ensure_registered();
    }
}
