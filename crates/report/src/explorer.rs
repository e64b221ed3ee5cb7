//! `explorer.html`: one self-contained page to explore a study's records in a browser, written
//! beside the records of every sweep, merge and `fre eval`. It opens from `file://` with no
//! network: the data are embedded as JSON, and the JavaScript is Vega, Vega-Lite and
//! vega-embed (vendored in `assets/explorer/`, compiled into the binary) and the page's own
//! `explorer/explorer.js`, beside this file.
//!
//! The views are linked: the Pareto scatter of (E_ctrl, ε_ω) with a brush, the regime map over
//! the sweep's two map axes with a control per other axis for the slice it cuts, and a table of
//! the records. Brushing the scatter filters the table; clicking a map cell filters the scatter
//! and the table to that cell's records; hovering any mark shows its parameters and record.
//!
//! A large study is drawn from a sample ([`ExplorerSample`]): every `stride`-th record in index
//! order, at most [`MAX_DRAWN`], and every record on the front; the page states both counts,
//! and links the full records file beside it. The regime map is drawn whole (one regime code
//! per grid cell).

use fre_explore::instances::Instances;
use fre_explore::run::Chunk;
use fre_model::columns::Column;
use fre_model::record::COLUMNS;
use fre_model::{Predicates, Regime, SummaryRecord};
use serde::Serialize;

/// The most records drawn in the scatter and the table.
pub const MAX_DRAWN: usize = 4000;

/// The record columns the page shows beside the parameters (by the record's column names):
/// the front's two objectives first, then what a designer reads next about a run.
pub const SHOWN: &[&str] = &[
    "e_em",
    "eps_omega",
    "omega_mean",
    "late_speed_dev_max",
    "f_em",
    "eta_load",
    "t_wall_final_mean",
    "t_core_final",
];

static VEGA: &str = include_str!("../../../assets/explorer/vega.min.js");
static VEGA_LITE: &str = include_str!("../../../assets/explorer/vega-lite.min.js");
static VEGA_EMBED: &str = include_str!("../../../assets/explorer/vega-embed.min.js");
static PAGE: &str = include_str!("explorer/page.html");
static SCRIPT: &str = include_str!("explorer/explorer.js");

/// The record columns of [`SHOWN`].
fn shown_columns() -> Vec<&'static Column<SummaryRecord>> {
    SHOWN
        .iter()
        .map(|name| {
            COLUMNS
                .iter()
                .find(|c| c.name == *name)
                .expect("every shown column is a record column")
        })
        .collect()
}

/// One drawn record: its index, its varied parameters' values, the shown columns, its regime.
#[derive(Clone, Debug, Serialize)]
struct Row {
    index: usize,
    values: Vec<f64>,
    shown: Vec<f64>,
    regime: &'static str,
}

/// The records a page draws, kept as they stream by (module docs).
#[derive(Clone, Debug)]
pub struct ExplorerSample {
    total: usize,
    stride: usize,
    seen: usize,
    params: Vec<(String, &'static str)>,
    rows: Vec<Row>,
}

impl ExplorerSample {
    /// An empty sample of the records of `instances`.
    pub fn new(instances: &(impl Instances + ?Sized)) -> Self {
        let total = instances.len();
        ExplorerSample {
            total,
            stride: total.div_ceil(MAX_DRAWN).max(1),
            seen: 0,
            params: instances
                .varied()
                .into_iter()
                .map(|(n, u)| (n.to_string(), u))
                .collect(),
            rows: Vec::new(),
        }
    }

    /// Keeps the sampled rows of one chunk.
    pub fn push(&mut self, instances: &(impl Instances + ?Sized), chunk: &Chunk<'_>) {
        let shown = shown_columns();
        for k in 0..chunk.records.len() {
            let index = chunk.index(k);
            if index.is_multiple_of(self.stride) {
                self.rows.push(row(
                    index,
                    instances.values(index),
                    &chunk.records[k],
                    &chunk.predicates[k],
                    &shown,
                ));
            }
        }
        self.seen += chunk.records.len();
    }
}

fn row(
    index: usize,
    values: Vec<f64>,
    r: &SummaryRecord,
    p: &Predicates,
    shown: &[&Column<SummaryRecord>],
) -> Row {
    Row {
        index,
        values,
        shown: shown.iter().map(|c| (c.value)(r)).collect(),
        regime: p.regime().name(),
    }
}

/// A front point as the page marks it: its index, its parameters' values, its objectives.
pub struct FrontMark {
    pub index: usize,
    pub values: Vec<f64>,
    pub e_ctrl: f64,
    pub eps_omega: f64,
    pub regime: Regime,
}

/// The grid a sweep's regime map is drawn over.
pub struct GridMap<'a> {
    /// Each axis: its parameter, unit and values.
    pub axes: Vec<(&'a str, &'static str, &'a [f64])>,
    /// The map's two axes (x, y), as positions in `axes`.
    pub map: (usize, usize),
    /// Every grid point's regime, in grid order (the last axis fastest).
    pub regimes: &'a [Regime],
    /// The slice the map starts at: an index into each axis's values.
    pub slice: &'a [usize],
}

/// What the page says about its study.
pub struct ExplorerPage<'a> {
    pub name: &'a str,
    pub description: &'a str,
    pub sample: &'a ExplorerSample,
    pub front: &'a [FrontMark],
    pub grid: Option<GridMap<'a>>,
    /// The records file beside the page, for the full records (`records.csv`, else
    /// `records.parquet`).
    pub records_file: Option<&'a str>,
}

#[derive(Serialize)]
struct Data<'a> {
    name: &'a str,
    description: &'a str,
    total: usize,
    seen: usize,
    stride: usize,
    params: Vec<Named<'a>>,
    shown: Vec<Named<'a>>,
    rows: Vec<Row>,
    front: Vec<usize>,
    regimes: Vec<&'static str>,
    grid: Option<GridData<'a>>,
    records_file: Option<&'a str>,
}

#[derive(Serialize)]
struct Named<'a> {
    name: String,
    unit: &'a str,
}

#[derive(Serialize)]
struct GridData<'a> {
    axes: Vec<GridAxis<'a>>,
    map: [usize; 2],
    /// One character a grid point: its regime's position in `regimes`.
    codes: String,
    slice: &'a [usize],
}

#[derive(Serialize)]
struct GridAxis<'a> {
    param: &'a str,
    unit: &'a str,
    values: &'a [f64],
}

/// The page, whole (module docs).
pub fn explorer_html(page: &ExplorerPage<'_>) -> String {
    let s = page.sample;
    let shown = shown_columns();
    let mut rows = s.rows.clone();
    // Every front point is drawn, sampled or not; one the sample lacks has its objectives and
    // its parameters, the other shown columns left empty.
    for f in page.front {
        if !f.index.is_multiple_of(s.stride) {
            let mut shown_values = vec![f64::NAN; shown.len()];
            shown_values[0] = f.e_ctrl;
            shown_values[1] = f.eps_omega;
            rows.push(Row {
                index: f.index,
                values: f.values.clone(),
                shown: shown_values,
                regime: f.regime.name(),
            });
        }
    }
    rows.sort_by_key(|r| r.index);
    let data = Data {
        name: page.name,
        description: page.description,
        total: s.total,
        seen: s.seen,
        stride: s.stride,
        params: s
            .params
            .iter()
            .map(|(n, u)| Named {
                name: n.clone(),
                unit: u,
            })
            .collect(),
        shown: shown
            .iter()
            .map(|c| Named {
                name: c.header(),
                unit: c.unit,
            })
            .collect(),
        rows,
        front: page.front.iter().map(|f| f.index).collect(),
        regimes: Regime::ALL.iter().map(|r| r.name()).collect(),
        grid: page.grid.as_ref().map(|g| GridData {
            axes: g
                .axes
                .iter()
                .map(|&(param, unit, values)| GridAxis {
                    param,
                    unit,
                    values,
                })
                .collect(),
            map: [g.map.0, g.map.1],
            codes: g
                .regimes
                .iter()
                .map(|r| {
                    let k = Regime::ALL.iter().position(|x| x == r).expect("listed");
                    char::from(b'0' + k as u8)
                })
                .collect(),
            slice: g.slice,
        }),
        records_file: page.records_file,
    };
    // `</` cannot end the script element the JSON sits in.
    let json = serde_json::to_string(&data)
        .expect("plain data serialises")
        .replace("</", "<\\/");
    fill(
        PAGE,
        &[
            ("title", &escape(page.name)),
            ("vega", VEGA),
            ("vega_lite", VEGA_LITE),
            ("vega_embed", VEGA_EMBED),
            ("data", &json),
            ("script", SCRIPT),
        ],
    )
}

/// `template` with each `{{key}}` replaced by its value; only the template is searched, never a
/// value put in.
fn fill(template: &str, values: &[(&str, &str)]) -> String {
    let mut out =
        String::with_capacity(template.len() + values.iter().map(|v| v.1.len()).sum::<usize>());
    let mut rest = template;
    while let Some(open) = rest.find("{{") {
        out.push_str(&rest[..open]);
        let close = rest[open..].find("}}").expect("a placeholder is closed") + open;
        let key = &rest[open + 2..close];
        let value = values
            .iter()
            .find(|(k, _)| *k == key)
            .unwrap_or_else(|| panic!("the page has no value for {{{{{key}}}}}"));
        out.push_str(value.1);
        rest = &rest[close + 2..];
    }
    out.push_str(rest);
    out
}

/// `text` for HTML.
fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shown_columns_are_record_columns_and_the_objectives_first() {
        let cols = shown_columns();
        assert_eq!(cols[0].header(), "e_em_J");
        assert_eq!(cols[1].header(), "eps_omega_rad_s");
    }

    #[test]
    fn the_page_embeds_its_scripts_once_and_no_placeholder_is_left() {
        let sweep = fre_explore::sweep::Sweep::new(
            fre_model::Scenario::builtin_baseline(&[]).unwrap().params,
            Vec::new(),
        );
        let sample = ExplorerSample::new(&sweep);
        let html = explorer_html(&ExplorerPage {
            name: "a <b>",
            description: "",
            sample: &sample,
            front: &[],
            grid: None,
            records_file: None,
        });
        assert!(!html.contains("{{"), "every placeholder filled");
        assert!(html.contains("<title>fre explorer: a &lt;b&gt;</title>"));
        assert!(!html.contains("src=\"http"), "nothing fetched");
        assert_eq!(html.matches("vegaEmbed=").count(), 1);
    }
}
