//! The flash-steam pulse shape, eq. (16): f(φ) = 4φ(1−φ)e^(−2φ) on the arc φ ∈ [0, 1].

use super::exp::exp;
use super::lanes::Lanes;

/// Phase of the pulse maximum, φ* = 1 − 1/√2 (Proposition 5.3's own proof; the text's 0.22 is
/// an erratum, see MODEL.md).
pub const PULSE_PEAK_PHI: f64 = 1.0 - std::f64::consts::FRAC_1_SQRT_2;

/// ∫₀¹ f(φ) dφ in closed form: integrating φe^(−2φ) and φ²e^(−2φ) by parts gives 2e^(−2)
/// ≈ 0.2707. It turns the pulse's peak pressure into the cycle-averaged thermal torque.
pub fn pulse_arc_mean() -> f64 {
    2.0 * (-2.0f64).exp()
}

/// f(φ), eq. (16), in every lane. Meaningful for 0 ≤ φ < 1 (in the arc); the step masks the
/// lanes outside it.
#[inline(always)]
pub fn pulse<V: Lanes>(phi: V) -> V {
    V::lit(4.0) * phi * (V::lit(1.0) - phi) * exp(V::lit(-2.0) * phi)
}

/// f(φ) for one f64 value: the closed-form results and tests.
pub fn pulse_f64(phi: f64) -> f64 {
    4.0 * phi * (1.0 - phi) * (-2.0 * phi).exp()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closed_form_mean_matches_quadrature() {
        let n = 200_000;
        let h = 1.0 / n as f64;
        let mid: f64 = (0..n).map(|i| pulse_f64((i as f64 + 0.5) * h)).sum::<f64>() * h;
        assert!((mid - pulse_arc_mean()).abs() < 1e-9, "{mid}");
    }
}
