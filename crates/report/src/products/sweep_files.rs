//! The files of `fre sweep`: `records.csv` (streamed chunk by chunk), `pareto.csv`,
//! `boundaries.csv`, and with condition axes `knees_by_condition.csv` and `robust_front.csv`.

use std::fmt::Write as _;
use std::io::Write;

use fre_explore::analysis::pareto::FrontPoint;
use fre_explore::analysis::robust::Robust;
use fre_explore::boundaries::Boundaries;
use fre_explore::instances::Instances;
use fre_explore::run::Chunk;
use fre_explore::sweep::Sweep;
use fre_model::Regime;
use fre_store::records_layout::{records_columns, FieldValue};

/// The header line of `records.csv`: the names of `records_layout`'s columns.
pub fn records_header(instances: &(impl Instances + ?Sized)) -> String {
    let names: Vec<String> = records_columns(instances)
        .into_iter()
        .map(|c| c.name)
        .collect();
    names.join(",") + "\n"
}

/// Appends one chunk's rows to `out`, in `records_layout`'s columns.
pub fn write_record_rows(
    out: &mut impl Write,
    instances: &(impl Instances + ?Sized),
    chunk: &Chunk<'_>,
) -> std::io::Result<()> {
    let columns = records_columns(instances);
    let mut line = String::with_capacity(1024);
    for k in 0..chunk.records.len() {
        line.clear();
        let values = instances.values(chunk.index(k));
        for (n, c) in columns.iter().enumerate() {
            if n > 0 {
                line.push(',');
            }
            let _ = match c.cell(chunk, k, &values) {
                FieldValue::Index(i) => write!(line, "{i}"),
                FieldValue::Number(v) => write!(line, "{v}"),
                FieldValue::Flag(b) => write!(line, "{}", b as u8),
                FieldValue::Text(t) => write!(line, "{t}"),
            };
        }
        line.push('\n');
        out.write_all(line.as_bytes())?;
    }
    Ok(())
}

/// `pareto.csv`: the front in order of increasing effort, with each point's axis values and
/// regime.
pub fn pareto_csv(
    sweep: &Sweep,
    front: &[FrontPoint],
    knee: Option<FrontPoint>,
    regimes: &[Regime],
) -> String {
    let mut out = String::from("index");
    for a in &sweep.axes {
        let _ = write!(out, ",{}", a.param);
    }
    let _ = writeln!(
        out,
        ",{},eps_omega_rad_s,regime,knee",
        sweep.effort().column()
    );
    for p in front {
        let _ = write!(out, "{}", p.index);
        for v in sweep.values(p.index) {
            let _ = write!(out, ",{v}");
        }
        let is_knee = knee.is_some_and(|k| k.index == p.index);
        let _ = writeln!(
            out,
            ",{},{},{},{}",
            p.effort, p.eps_omega, regimes[p.index], is_knee as u8
        );
    }
    out
}

/// `boundaries.csv`: one row per crossing of every boundary.
pub fn boundaries_csv(b: &Boundaries) -> String {
    let mut out = String::from(
        "boundary,across,crossing,crossings,entering,grid_lo,grid_hi,refined_lo,refined_hi,refined,analytic\n",
    );
    for (name, boundary) in b.each() {
        for p in &boundary.points {
            let across = p.across.map_or(String::new(), |v| v.to_string());
            let _ = writeln!(
                out,
                "{name},{across},{},{},{},{},{},{},{},{},{}",
                p.crossing,
                p.crossings,
                p.entering as u8,
                p.grid_lo,
                p.grid_hi,
                p.refined_lo,
                p.refined_hi,
                p.refined,
                p.analytic
            );
        }
    }
    out
}

/// `knees_by_condition.csv`: per condition point, its values, how many designs are feasible
/// there, and the knee of their front (its design values and objectives; empty when none).
pub fn knees_by_condition_csv(sweep: &Sweep, r: &Robust) -> String {
    let design = sweep.design_axes();
    let mut out = String::from("condition");
    for &k in &sweep.conditions {
        let _ = write!(out, ",{}", sweep.axes[k].param);
    }
    out.push_str(",feasible_designs,front_size");
    for &k in &design {
        let _ = write!(out, ",knee_{}", sweep.axes[k].param);
    }
    let _ = writeln!(
        out,
        ",knee_index,knee_{},knee_eps_omega_rad_s,knee_distance,distinct_knee,knee_ties",
        sweep.effort().column()
    );
    for c in &r.per_condition {
        let values = sweep.values(sweep.cell_index(0, c.condition));
        let _ = write!(out, "{}", c.condition);
        for &k in &sweep.conditions {
            let _ = write!(out, ",{}", values[k]);
        }
        let _ = write!(out, ",{},{}", c.feasible_designs, c.front_size);
        match c.knee {
            Some(p) => {
                let kv = sweep.values(p.index);
                for &k in &design {
                    let _ = write!(out, ",{}", kv[k]);
                }
                let _ = writeln!(
                    out,
                    ",{},{},{},{},{},{}",
                    p.index, p.effort, p.eps_omega, c.distance, c.distinct as u8, c.ties
                );
            }
            None => {
                out.push_str(&",".repeat(design.len() + 6));
                out.push('\n');
            }
        }
    }
    out
}

/// `robust_front.csv`: the designs of the robust front with their three scores, by decreasing
/// share; `knee` marks the robust knee.
pub fn robust_front_csv(sweep: &Sweep, r: &Robust) -> String {
    let design = sweep.design_axes();
    let mut out = String::from("design");
    for &k in &design {
        let _ = write!(out, ",{}", sweep.axes[k].param);
    }
    let _ = writeln!(
        out,
        ",feasible_conditions,share,worst_eps_omega_rad_s,mean_{},knee",
        sweep.effort().column()
    );
    for &f in &r.front {
        let s = &r.scores[f];
        let values = sweep.values(sweep.cell_index(s.design, 0));
        let _ = write!(out, "{}", s.design);
        for &k in &design {
            let _ = write!(out, ",{}", values[k]);
        }
        let _ = writeln!(
            out,
            ",{},{},{},{},{}",
            s.feasible_conditions,
            s.share,
            s.worst_eps_omega,
            s.mean_effort,
            (r.knee == Some(f)) as u8
        );
    }
    out
}
