//! The state of a vector of engine instances between steps (one per SIMD lane), and how the
//! lanes are packed from their parameters: apart from the step (`engine`) so that the
//! accumulators, which start from the initial state, and the step, which adds to them, do not
//! import each other.

use super::lanes::{gather_lanes, Lanes};
use super::params::{Params, MAX_CHAMBERS};
use super::real::Real;

/// The parameters of lane `i` of a vector packed from `params`: lanes beyond the last
/// instance repeat it (their results are discarded).
pub(crate) fn lane_params(params: &[Params], i: usize) -> &Params {
    &params[i.min(params.len() - 1)]
}

/// `f` of every lane's parameters, rounded to the lane precision.
fn per_lane<V: Lanes>(params: &[Params], f: &dyn Fn(&Params) -> f64) -> V {
    let values: Vec<V::Scalar> = (0..V::WIDTH)
        .map(|i| V::Scalar::lit(f(lane_params(params, i))))
        .collect();
    V::from_lanes(&values)
}

/// The state of the instances between steps.
#[derive(Clone, Debug)]
pub struct State<V> {
    /// Index k of the next step; step k covers [k·dt, (k+1)·dt). Shared by all lanes.
    pub step: u32,
    /// Rotor angle θ, wrapped into [0, 2π).
    pub theta: V,
    /// Whole revolutions completed (a float count, exact to 2^24 turns in f32), so that θ keeps
    /// its precision.
    pub revolutions: V,
    pub omega: V,
    pub t_wall: [V; MAX_CHAMBERS],
    pub t_core: V,
    /// τ_base at the previous sample step (every step without `t_s`): the backward
    /// difference's memory.
    pub tau_base_prev: V,
    /// The derivative d of step 5 from the previous sample step (the filter's memory).
    pub deriv_prev: V,
    /// The governor's command u of step 5 at the last sample step, held until the next one
    /// (MODEL.md "The governor as a sampled controller"; the clamp is applied on each step).
    pub command_held: V,
    /// The governor's integral I of the speed error, rad (MODEL.md step 12; 0 with ki = 0).
    pub integral: V,
    pub tau_th_prev: [V; MAX_CHAMBERS],
}

impl<V: Lanes> State<V> {
    /// The initial state of the lanes of `params` (missing lanes repeat the last).
    pub fn initial(params: &[Params]) -> Self {
        let vec = |f: &dyn Fn(&Params) -> f64| per_lane::<V>(params, f);
        let t_wall0 = vec(&|p| p.t_wall_initial());
        State {
            step: 0,
            theta: V::lit(0.0),
            revolutions: V::lit(0.0),
            omega: vec(&|p| p.omega0),
            t_wall: [t_wall0; MAX_CHAMBERS],
            t_core: vec(&|p| p.t_core_initial()),
            tau_base_prev: V::lit(0.0),
            deriv_prev: V::lit(0.0),
            command_held: V::lit(0.0),
            integral: V::lit(0.0),
            tau_th_prev: [V::lit(0.0); MAX_CHAMBERS],
        }
    }

    /// The state whose lane `j` is lane `lanes[j]` of `parts[j]` (instances moved between
    /// vectors, exactly), all at the same step. The literal names every variable, so that a
    /// new one does not compile until it moves too.
    pub fn gather(parts: &[&Self], lanes: &[usize]) -> Self {
        let each = |get: &dyn Fn(&Self) -> V| {
            let xs: Vec<V> = parts.iter().map(|p| get(p)).collect();
            gather_lanes(&xs.iter().collect::<Vec<_>>(), lanes)
        };
        assert!(
            parts.iter().all(|p| p.step == parts[0].step),
            "lanes moved at one step"
        );
        State {
            step: parts[0].step,
            theta: each(&|p| p.theta),
            revolutions: each(&|p| p.revolutions),
            omega: each(&|p| p.omega),
            t_wall: std::array::from_fn(|i| each(&|p| p.t_wall[i])),
            t_core: each(&|p| p.t_core),
            tau_base_prev: each(&|p| p.tau_base_prev),
            deriv_prev: each(&|p| p.deriv_prev),
            command_held: each(&|p| p.command_held),
            integral: each(&|p| p.integral),
            tau_th_prev: std::array::from_fn(|i| each(&|p| p.tau_th_prev[i])),
        }
    }

    /// Mask of the lanes whose every state variable that feeds the next step is finite.
    ///
    /// x − x is +0 for a finite x and NaN for ±∞ and NaN, and a sum of +0s is +0 while a NaN
    /// term makes it NaN: one comparison at the end, instead of a comparison and a mask
    /// operation per variable (this runs on every step).
    #[inline(always)]
    #[allow(clippy::eq_op)] // x − x is the test, not a slip.
    pub fn finite(&self, n_chambers: usize) -> V {
        let zero = |x: V| x - x;
        let mut z = zero(self.omega)
            + zero(self.theta)
            + zero(self.t_core)
            + zero(self.tau_base_prev)
            + zero(self.deriv_prev)
            + zero(self.integral);
        for &t in &self.t_wall[..n_chambers] {
            z = z + zero(t);
        }
        z.finite()
    }
}
