//! The short table `fre run` prints.

use std::fmt::Write as _;

use crate::products::run_files::RunMetrics;

/// Formats the headline metrics as an aligned two-column table.
pub fn run_table(name: &str, precision: &str, m: &RunMetrics) -> String {
    let (wall_lo, wall_hi) = (m.t_wall_final_min, m.t_wall_final_max);
    let rows: Vec<(&str, String)> = vec![
        ("final ω", format!("{:.3} rad/s", m.omega_final)),
        (
            "ε_ω (final quarter RMS)",
            format!("{:.3} rad/s", m.eps_omega),
        ),
        ("f_EM 0–T/4", format!("{:.3}", m.f_em_windows[0])),
        ("f_EM T/4–5T/8", format!("{:.3}", m.f_em_windows[1])),
        ("f_EM 5T/8–T", format!("{:.3}", m.f_em_windows[2])),
        ("f_EM overall", format!("{:.3}", m.f_em)),
        ("η_load", format!("{:.3}", m.eta_load)),
        ("η_KE", format!("{:.3}", m.eta_ke)),
        (
            "η_settled (final quarter, net of ΔKE)",
            format!("{:.3}", m.eta_settled),
        ),
        (
            "max |ω − ω_target| over 5T/8–T",
            format!("{:.3} rad/s", m.late_speed_dev_max),
        ),
        (
            "final wall temperatures",
            format!("{wall_lo:.1} – {wall_hi:.1} °C"),
        ),
        (
            "final core temperature",
            format!("{:.1} °C", m.t_core_final),
        ),
        (
            "torque ripple ρ (final quarter)",
            format!("{:.3}", m.ripple),
        ),
        (
            "energy-balance residual",
            format!("{:.2e}", m.energy_residual),
        ),
        ("heat-ledger residual", format!("{:.2e}", m.heat_residual)),
        ("regime", m.regime.to_string()),
    ];
    let width = rows
        .iter()
        .map(|(k, _)| k.chars().count())
        .max()
        .unwrap_or(0);
    let mut out = format!("{name} ({precision}, horizon {} s)\n", m.horizon);
    for (k, v) in rows {
        let pad = width - k.chars().count();
        let _ = writeln!(out, "  {k}{}  {v}", " ".repeat(pad));
    }
    out
}
