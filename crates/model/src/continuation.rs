//! What continuing a run to a longer horizon needs, on any backend: the step counts of a
//! schedule of horizons, whether a schedule can be continued without a step rerun, and the
//! sums of a run at a horizon it passes made the sums of its next horizon.
//!
//! A record's rows are of the whole run, of its first two energy windows ([0, T/4) and
//! [T/4, 5T/8)), or of windows that begin at or after 5T/8. Continued from horizon T_h to
//! T_{h+1} ≥ 1.6·T_h, every window of T_{h+1} that begins at or after 5·T_{h+1}/8 begins at or
//! after T_h, so its rows restart there; the first two energy windows of T_{h+1} are summed
//! from step 0 beside the running horizon's, with the same terms in the same order (each
//! backend's `later` sums). The record at T_{h+1} is then bit for bit a direct run's.

use super::accumulators::{Accumulators, Holding};
use super::coefficients::Windows;
use super::params::Params;

/// The step counts of `p` at each of `horizons` (s): what instances continued together must
/// share.
pub fn schedule_steps(p: &Params, horizons: &[f64]) -> Vec<u32> {
    horizons
        .iter()
        .map(|&t_end| Params { t_end, ..p.clone() }.n_steps())
        .collect()
}

/// Whether a run to `steps[h]` can go on to `steps[h + 1]` without a step rerun, for every `h`
/// before the last: each later horizon's report windows that began before the earlier one
/// ended are only its first two energy windows (module docs). That holds when each horizon's
/// [5T/8, T] window (and so its final quarter) starts at or after the previous horizon: always
/// on the doubling schedule, not where a maximum caps a doubling below 1.6×.
pub fn continuable(steps: &[u32]) -> bool {
    steps
        .windows(2)
        .all(|w| w[0] < w[1] && Windows::of(w[1]).window2_start >= w[0])
}

/// The sums of a run at the horizon it passes, made the sums of its next horizon there: the
/// whole-run rows kept, the first two energy windows taken from `next` (summed with the next
/// horizon's windows from step 0), and every row of a window that starts later reset to
/// `start` (the rows' start values: ±∞, 0, none of them read from the state). The struct is
/// taken apart whole, so a new row does not compile until it is classified here.
pub fn restart_windows<R: Holding>(
    acc: &mut Accumulators<R>,
    start: &Accumulators<R>,
    next: &Accumulators<R>,
) where
    R::Sum: Copy,
    R::Windows: Copy,
    R::Value: Copy,
    R::Count: Copy,
    R::Steps: Copy,
{
    let Accumulators {
        // Whole run.
        e_th: _,
        e_em: _,
        e_fr: _,
        e_load: _,
        e_coil: _,
        heat_input: _,
        heat_cool: _,
        heat_inj: _,
        omega_peak: _,
        t_core_min: _,
        omega_clamp_steps: _,
        integrator_held: _,
        // The energy windows: the next horizon's, summed from the start.
        e_th_window,
        e_em_window,
        // [5T/8, T] and the final quarter [3T/4, T]: not begun at the previous horizon.
        late_speed_dev_max,
        fq_steps,
        fq_speed_err_sq,
        fq_omega_sum,
        fq_omega_moment,
        fq_omega_min,
        fq_omega_max,
        fq_wall_sum,
        fq_wall_min,
        fq_in_arc,
        fq_dark,
        fq_em_saturated,
        fq_tau_th_sum,
        fq_tau_th_min,
        fq_tau_th_max,
        fq_e_load,
        fq_e_input,
        fq_omega_start,
    } = acc;
    *e_th_window = next.e_th_window;
    *e_em_window = next.e_em_window;
    *late_speed_dev_max = start.late_speed_dev_max;
    *fq_steps = start.fq_steps;
    *fq_speed_err_sq = start.fq_speed_err_sq;
    *fq_omega_sum = start.fq_omega_sum;
    *fq_omega_moment = start.fq_omega_moment;
    *fq_omega_min = start.fq_omega_min;
    *fq_omega_max = start.fq_omega_max;
    *fq_wall_sum = start.fq_wall_sum;
    *fq_wall_min = start.fq_wall_min;
    *fq_in_arc = start.fq_in_arc;
    *fq_dark = start.fq_dark;
    *fq_em_saturated = start.fq_em_saturated;
    *fq_tau_th_sum = start.fq_tau_th_sum;
    *fq_tau_th_min = start.fq_tau_th_min;
    *fq_tau_th_max = start.fq_tau_th_max;
    *fq_e_load = start.fq_e_load;
    *fq_e_input = start.fq_e_input;
    *fq_omega_start = start.fq_omega_start;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_doubling_schedule_continues_and_a_cap_below_1_6x_does_not() {
        assert!(continuable(&[1000, 2000, 4000, 7000]));
        assert!(continuable(&[1000, 2000, 4000, 8000]));
        assert!(!continuable(&[1000, 2000, 4000, 5000]));
        assert!(!continuable(&[1000, 1000]));
    }
}
