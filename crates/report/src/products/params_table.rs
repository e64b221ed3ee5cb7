//! The parameter table as `fre params` prints it: aligned text for a terminal, Markdown for the
//! README's reference, JSON for machines. Every row comes from `model::params::PARAMS`.

use serde::Serialize;

use fre_model::params::{DefaultSource, ParamSpec, PARAMS};

/// "paper: 0.8", "required (open)", "fre: 0: the paper's raw difference".
fn default_text(s: &ParamSpec) -> String {
    match s.provenance {
        DefaultSource::Open => "required (open)".into(),
        DefaultSource::Paper => format!("paper: {}", (s.default)()),
        DefaultSource::Fre => format!("fre: {}", (s.default)()),
    }
}

fn unit_text(s: &ParamSpec) -> &'static str {
    if s.unit.is_empty() {
        "choice"
    } else {
        s.unit
    }
}

/// One line a parameter, columns aligned: name, unit, default, range, meaning.
pub fn params_text() -> String {
    let rows: Vec<[String; 5]> = PARAMS
        .iter()
        .map(|s| {
            [
                s.name.to_string(),
                unit_text(s).to_string(),
                default_text(s),
                s.bound.describe(),
                s.meaning.to_string(),
            ]
        })
        .collect();
    let header = ["name", "unit", "default", "range", "meaning"].map(String::from);
    let mut widths = [0usize; 4];
    for r in std::iter::once(&header).chain(&rows) {
        for (w, cell) in widths.iter_mut().zip(r) {
            *w = (*w).max(cell.chars().count());
        }
    }
    let mut out = String::new();
    for r in std::iter::once(&header).chain(&rows) {
        for (w, cell) in widths.iter().zip(r) {
            out.push_str(cell);
            out.push_str(&" ".repeat(w - cell.chars().count() + 2));
        }
        out.push_str(&r[4]);
        out.push('\n');
    }
    out
}

/// The README's parameter reference: a Markdown table.
pub fn params_markdown() -> String {
    let mut out =
        String::from("| name | unit | default | range | meaning |\n|---|---|---|---|---|\n");
    for s in PARAMS {
        out.push_str(&format!(
            "| `{}` | {} | {} | {} | {} |\n",
            s.name,
            unit_text(s),
            default_text(s),
            s.bound.describe(),
            s.meaning.replace('|', "\\|")
        ));
    }
    out
}

#[derive(Serialize)]
struct Row {
    name: &'static str,
    unit: &'static str,
    provenance: DefaultSource,
    default: String,
    range: String,
    /// The range's ends as numbers (`Bound::limits`), null where unbounded or a choice.
    min: Option<f64>,
    max: Option<f64>,
    /// Whether its values are whole numbers (a count: `n_chambers`).
    whole: bool,
    meaning: &'static str,
}

/// The table as a JSON array, one object a parameter.
pub fn params_json() -> String {
    let rows: Vec<Row> = PARAMS
        .iter()
        .map(|s| Row {
            name: s.name,
            unit: s.unit,
            provenance: s.provenance,
            default: (s.default)(),
            range: s.bound.describe(),
            min: s.bound.limits().map(|l| l.0).filter(|v| v.is_finite()),
            max: s.bound.limits().map(|l| l.1).filter(|v| v.is_finite()),
            whole: s.bound.is_whole(),
            meaning: s.meaning,
        })
        .collect();
    serde_json::to_string_pretty(&rows).expect("plain data serialises")
}
