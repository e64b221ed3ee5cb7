//! The constants of e^x ([`exp`](super::exp::exp)) in each precision, apart from the function
//! so that the lanes, which build 2^n from them, and `exp`, which is built on the lanes, do
//! not import each other.

use super::real::Real;

/// The constants of [`exp`](super::exp::exp) in one precision.
pub trait ExpConstants: Real {
    /// m, the mantissa bits: shifting a number's low m bits left by m makes them its exponent.
    const MANTISSA_BITS: u32;
    /// 2^m + bias: adding it to a whole number n puts n + bias in the low mantissa bits, which
    /// [`Lanes::pow2n`](super::lanes::Lanes::pow2n) shifts into the exponent of 2^n.
    const POW2N_MAGIC: Self;
    /// ln 2 = LN2_HI + LN2_LO, LN2_HI with enough trailing zero bits that r·LN2_HI is exact
    /// for every r that [`R_RANGE`](Self::R_RANGE) allows.
    const LN2_HI: f64;
    const LN2_LO: f64;
    /// The r for which 2^r is a normal number: [`Lanes::pow2n`](super::lanes::Lanes::pow2n)'s domain.
    const R_RANGE: (f64, f64);
    /// Degree of the Taylor polynomial: its truncation error on |y| ≤ ln 2/2 is below a
    /// tenth of an ulp (|y|^(d+1)/(d+1)! ≤ 5e-9 in f32, 4e-18 in f64).
    const DEGREE: usize;
}

impl ExpConstants for f32 {
    const MANTISSA_BITS: u32 = f32::MANTISSA_DIGITS - 1;
    const POW2N_MAGIC: f32 = 8_388_608.0 + 127.0;
    const LN2_HI: f64 = 0.693_359_375;
    const LN2_LO: f64 = -2.121_944_400_546_906e-4;
    const R_RANGE: (f64, f64) = (-126.0, 127.0);
    const DEGREE: usize = 7;
}

impl ExpConstants for f64 {
    const MANTISSA_BITS: u32 = f64::MANTISSA_DIGITS - 1;
    const POW2N_MAGIC: f64 = 4_503_599_627_370_496.0 + 1023.0;
    const LN2_HI: f64 = 0.693_145_751_953_125;
    const LN2_LO: f64 = 1.428_606_820_309_417_3e-6;
    const R_RANGE: (f64, f64) = (-1022.0, 1023.0);
    const DEGREE: usize = 13;
}
