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
//! A large study is drawn from a sample ([`ExplorerSample`]): every `stride`-th record in the
//! order the records come (a grid's index order), at most [`MAX_DRAWN`], and every record on
//! the front; the page states both counts (of the records that ran: a refined map runs only a
//! part of its finest grid), and links the full records file beside it. The regime map is
//! drawn whole (one regime code per grid cell) up to [`MAX_MAP_CELLS`] cells; a larger map
//! (a refined map's finest grid) is drawn at a coarser level, every 2ᵏ-th value of its map
//! axes (the refinement's coarser levels are those very points), and the page says so.

use crate::products::registry::Product;
use fre_explore::analysis::pareto::Effort;
use fre_explore::instances::Instances;
use fre_explore::run::Chunk;
use fre_model::columns::Column;
use fre_model::record::COLUMNS;
use fre_model::{Predicates, Regime, SummaryRecord};

use crate::figures::sweep_plots::regime_color;

/// A colour as the page writes it: "#rrggbb".
fn hex(c: plotters::style::RGBColor) -> String {
    format!("#{:02x}{:02x}{:02x}", c.0, c.1, c.2)
}
use serde::Serialize;

/// The most records drawn in the scatter and the table.
pub const MAX_DRAWN: usize = 4000;

/// The most cells of the regime map the page draws (one slice of the map axes); a larger map
/// is drawn at a coarser level (module docs). 40 000 canvas cells render in about a second.
pub const MAX_MAP_CELLS: usize = 40_000;

/// The record columns the page shows beside the parameters (by the record's column names):
/// the front's two objectives first (the effort's column, [`Effort::record_column`], stands
/// first), then what a designer reads next about a run.
pub const SHOWN: &[&str] = &[
    EFFORT_SLOT,
    "eps_omega",
    "omega_mean",
    "late_speed_dev_max",
    "f_em",
    "eta_load",
    "t_wall_final_mean",
    "t_core_final",
];

static VEGA: &str = include_str!("../../../../assets/explorer/vega.min.js");
static VEGA_LITE: &str = include_str!("../../../../assets/explorer/vega-lite.min.js");
static VEGA_EMBED: &str = include_str!("../../../../assets/explorer/vega-embed.min.js");
static PAGE: &str = include_str!("page.html");
static SCRIPT: &str = include_str!("explorer.js");

/// The first of [`SHOWN`]: the study's effort column.
const EFFORT_SLOT: &str = "effort";

/// The record columns of [`SHOWN`] for a study ranked by `effort`.
fn shown_columns(effort: Effort) -> Vec<&'static Column<SummaryRecord>> {
    SHOWN
        .iter()
        .map(|&name| {
            if name == EFFORT_SLOT {
                effort.record_column()
            } else {
                name
            }
        })
        .map(|name| {
            COLUMNS
                .iter()
                .find(|c| c.name == name)
                .expect("every shown column is a record column")
        })
        .collect()
}

/// One drawn record: its index, its varied parameters' values, the shown columns, its regime.
#[derive(Clone, Debug, Serialize)]
struct Row {
    /// Its place in the order the records came, which the stride samples.
    #[serde(skip)]
    ordinal: usize,
    index: usize,
    values: Vec<f64>,
    shown: Vec<f64>,
    regime: &'static str,
}

/// The records a page draws, kept as they stream by (module docs): every `stride`-th in the
/// order they come. The stride starts from the count expected, and doubles (dropping every
/// other row kept) whenever more than [`MAX_DRAWN`] would be kept, so that a study whose count
/// is not known in advance (a refined map's) is sampled evenly too.
#[derive(Clone, Debug)]
pub struct ExplorerSample {
    /// What the front's effort is, and so the first shown column.
    effort: Effort,
    stride: usize,
    seen: usize,
    params: Vec<(String, &'static str)>,
    rows: Vec<Row>,
}

impl ExplorerSample {
    /// An empty sample of the records of `instances`, all of which are expected.
    pub fn new(instances: &(impl Instances + ?Sized)) -> Self {
        Self::expecting(instances, instances.len())
    }

    /// An empty sample of `expected` of the records of `instances` (a refined map's: the runs
    /// of its finest grid, fewer than its points; 0 when unknown).
    pub fn expecting(instances: &(impl Instances + ?Sized), expected: usize) -> Self {
        ExplorerSample {
            effort: instances.effort(),
            stride: expected.div_ceil(MAX_DRAWN).max(1),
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
        let shown = shown_columns(self.effort);
        for k in 0..chunk.records.len() {
            let ordinal = self.seen + k;
            if ordinal.is_multiple_of(self.stride) {
                let index = chunk.index(k);
                self.rows.push(row(
                    (ordinal, index),
                    instances.values(index),
                    &chunk.records[k],
                    &chunk.predicates[k],
                    &shown,
                ));
                if self.rows.len() > MAX_DRAWN {
                    self.stride *= 2;
                    let stride = self.stride;
                    self.rows.retain(|r| r.ordinal.is_multiple_of(stride));
                }
            }
        }
        self.seen += chunk.records.len();
    }

    /// How many records went by.
    pub fn seen(&self) -> usize {
        self.seen
    }

    /// How many are drawn (before the front's are added).
    pub fn drawn(&self) -> usize {
        self.rows.len()
    }
}

fn row(
    (ordinal, index): (usize, usize),
    values: Vec<f64>,
    r: &SummaryRecord,
    p: &Predicates,
    shown: &[&Column<SummaryRecord>],
) -> Row {
    Row {
        ordinal,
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
    /// The study's effort (E_ctrl or P_ctrl: the page's first shown column).
    pub effort: f64,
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
    pub records_file: Option<Product>,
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
    /// Each regime's colour ("#rrggbb"), the figures' (`sweep_plots::regime_color`): the page
    /// keeps no table of its own.
    regime_colours: Vec<String>,
    grid: Option<GridData<'a>>,
    records_file: Option<String>,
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
    /// One character a drawn grid point: its regime's position in `regimes`.
    codes: String,
    slice: Vec<usize>,
    /// The map axes' values drawn every `every`-th (1: all of them).
    every: usize,
    /// The cells of one slice of the whole map, and of the map drawn.
    map_cells: usize,
    drawn_cells: usize,
}

#[derive(Serialize)]
struct GridAxis<'a> {
    param: &'a str,
    unit: &'a str,
    values: Vec<f64>,
}

/// The map's grid as the page draws it: each map axis's values every `every`-th, `every` the
/// least power of two that brings one slice of the map within [`MAX_MAP_CELLS`].
fn drawn_grid<'a>(g: &GridMap<'a>) -> GridData<'a> {
    let (x, y) = g.map;
    let count = |k: usize, every: usize| g.axes[k].2.len().div_ceil(every);
    let mut every = 1;
    // Ends: at `every` past both axes' lengths one cell is left, within any limit of one or more.
    while count(x, every) * count(y, every) > MAX_MAP_CELLS {
        every *= 2;
    }
    let kept = |k: usize, i: usize| k != x && k != y || i.is_multiple_of(every);
    let n: Vec<usize> = g.axes.iter().map(|a| a.2.len()).collect();
    let mut codes = String::new();
    for (i, r) in g.regimes.iter().enumerate() {
        // Grid order, the last axis fastest.
        let mut rest = i;
        let mut keep = true;
        for k in (0..n.len()).rev() {
            keep &= kept(k, rest % n[k]);
            rest /= n[k];
        }
        if keep {
            let code = Regime::ALL.iter().position(|x| x == r).expect("listed");
            codes.push(char::from(b'0' + code as u8));
        }
    }
    GridData {
        axes: g
            .axes
            .iter()
            .enumerate()
            .map(|(k, &(param, unit, values))| GridAxis {
                param,
                unit,
                values: values
                    .iter()
                    .enumerate()
                    .filter(|&(i, _)| kept(k, i))
                    .map(|(_, &v)| v)
                    .collect(),
            })
            .collect(),
        map: [x, y],
        codes,
        slice: g
            .slice
            .iter()
            .enumerate()
            .map(|(k, &i)| if k == x || k == y { i / every } else { i })
            .collect(),
        every,
        map_cells: n[x] * n[y],
        drawn_cells: count(x, every) * count(y, every),
    }
}

/// The page, whole (module docs).
pub fn explorer_html(page: &ExplorerPage<'_>) -> String {
    let s = page.sample;
    let shown = shown_columns(s.effort);
    let mut rows = s.rows.clone();
    let sampled: std::collections::HashSet<usize> = rows.iter().map(|r| r.index).collect();
    // Every front point is drawn, sampled or not; one the sample lacks has its objectives and
    // its parameters, the other shown columns left empty.
    for f in page.front {
        if !sampled.contains(&f.index) {
            let mut shown_values = vec![f64::NAN; shown.len()];
            shown_values[0] = f.effort;
            shown_values[1] = f.eps_omega;
            rows.push(Row {
                ordinal: usize::MAX,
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
        // The records that ran (a refined map's runs, not its finest grid's points).
        total: s.seen,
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
        regime_colours: Regime::ALL.iter().map(|&r| hex(regime_color(r))).collect(),
        grid: page.grid.as_ref().map(drawn_grid),
        records_file: page.records_file.map(Product::file),
    };
    let json = script_json(&serde_json::to_string(&data).expect("plain data serialises"));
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

/// `text` for HTML text or a quoted attribute.
fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
        .replace('\'', "&#39;")
}

/// JSON text made inert inside a `<script>` element, whatever its strings hold: `<`, `>` and
/// `&` as `\u` escapes (no `</script`, `<!--` or `<script` can reach the HTML parser, whose
/// "double-escaped" state a `<!--<script` would otherwise enter and swallow the page's own
/// script), and U+2028 and U+2029 too (line ends to older JavaScript). These characters can
/// only stand inside JSON strings, where the escapes mean the same characters.
fn script_json(json: &str) -> String {
    let mut out = String::with_capacity(json.len());
    for c in json.chars() {
        match c {
            '<' => out.push_str("\\u003c"),
            '>' => out.push_str("\\u003e"),
            '&' => out.push_str("\\u0026"),
            '\u{2028}' => out.push_str("\\u2028"),
            '\u{2029}' => out.push_str("\\u2029"),
            c => out.push(c),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shown_columns_are_record_columns_and_the_objectives_first() {
        for (effort, first) in [(Effort::Energy, "e_em_J"), (Effort::Power, "p_em_w2_W")] {
            let cols = shown_columns(effort);
            assert_eq!(cols[0].header(), first);
            assert_eq!(cols[1].header(), "eps_omega_rad_s");
        }
    }

    /// `n` records streamed in chunks of 4096 into `sample` (their values and records are
    /// defaults: only the counts matter here).
    fn stream(sample: &mut ExplorerSample, sweep: &fre_explore::sweep::Sweep, n: usize) {
        let chunk = 4096;
        let params = vec![sweep.base.clone(); chunk];
        let records = vec![SummaryRecord::default(); chunk];
        let predicates = vec![Predicates::default(); chunk];
        let mut start = 0;
        while start < n {
            let len = chunk.min(n - start);
            sample.push(
                sweep,
                &Chunk {
                    start,
                    indices: None,
                    params: &params[..len],
                    records: &records[..len],
                    predicates: &predicates[..len],
                    horizons: None,
                    cost: Default::default(),
                    continued: None,
                },
            );
            start += len;
        }
    }

    #[test]
    fn the_sample_draws_within_its_limit_and_evenly_whatever_the_count() {
        let sweep = fre_explore::sweep::Sweep::new(
            fre_model::Scenario::builtin_baseline(&[]).unwrap().params,
            Vec::new(),
        );
        for n in [
            0, 1, 7, 3999, 4000, 4001, 8000, 8001, 12_345, 65_536, 76_732, 1_000_003,
        ] {
            // The count known in advance (a grid), unknown (a refined map's runs), and
            // overestimated (a refined map's finest grid, of which only some points run).
            for expected in [n, 0, 20 * n + 1] {
                let mut sample = ExplorerSample::expecting(&sweep, expected);
                stream(&mut sample, &sweep, n);
                let drawn = sample.drawn();
                assert_eq!(sample.seen(), n);
                assert!(
                    drawn <= MAX_DRAWN,
                    "n {n}, expected {expected}: {drawn} drawn"
                );
                if expected <= n {
                    // Never fewer than half the limit (or all) where the count is not
                    // overestimated: the stride doubles only past the limit.
                    assert!(
                        drawn >= n.min(MAX_DRAWN / 2),
                        "n {n}, expected {expected}: {drawn}"
                    );
                    // Up to the limit itself, every record is drawn.
                    if n <= MAX_DRAWN {
                        assert_eq!(drawn, n, "n {n}, expected {expected}: all drawn");
                    }
                }
                // Evenly: every stride-th record in the order they came.
                assert!(sample
                    .rows
                    .iter()
                    .all(|r| r.ordinal.is_multiple_of(sample.stride)));
                assert_eq!(
                    drawn,
                    n.div_ceil(sample.stride),
                    "n {n}, expected {expected}"
                );
            }
        }
    }

    #[test]
    fn a_map_too_large_to_draw_is_drawn_at_a_coarser_level_of_the_same_points() {
        let (nx, ny, nz) = (1025usize, 513usize, 3usize);
        let xs: Vec<f64> = (0..nx).map(|i| i as f64).collect();
        let ys: Vec<f64> = (0..ny).map(|i| 10.0 * i as f64).collect();
        let zs = vec![0.5, 1.5, 2.5];
        // A regime that tells every point apart enough: from its axis indices.
        let regime_at = |i: usize, j: usize, k: usize| Regime::ALL[(i * 7 + j * 3 + k) % 8];
        let mut regimes = Vec::new();
        for i in 0..nx {
            for j in 0..ny {
                for k in 0..nz {
                    regimes.push(regime_at(i, j, k));
                }
            }
        }
        let slice = [9, 6, 2];
        let g = GridMap {
            axes: vec![("x", "", &xs[..]), ("y", "", &ys[..]), ("z", "", &zs[..])],
            map: (0, 1),
            regimes: &regimes,
            slice: &slice,
        };
        let d = drawn_grid(&g);
        // 1025 × 513 = 525 825 cells; every 2nd: 513 × 257 = 131 841, too many; every 4th:
        // 257 × 129 = 33 153.
        assert_eq!(d.every, 4);
        // The slice the map starts at, on the coarser level: the map axes' indices / 4.
        assert_eq!(d.slice, vec![2, 1, 2]);
        assert_eq!((d.map_cells, d.drawn_cells), (nx * ny, 257 * 129));
        assert!(d.drawn_cells <= MAX_MAP_CELLS);
        const { assert!(513 * 257 > MAX_MAP_CELLS, "every 2nd would not fit") };
        assert_eq!(d.axes[2].values, zs, "an axis off the map is kept whole");
        assert_eq!(d.axes[0].values.len(), 257);
        assert_eq!(
            *d.axes[0].values.last().unwrap(),
            1024.0,
            "the last value kept"
        );
        assert_eq!(d.codes.len(), 257 * 129 * nz);
        for (n, c) in d.codes.chars().enumerate() {
            let (i, j, k) = (n / (129 * nz), n / nz % 129, n % nz);
            let want = Regime::ALL
                .iter()
                .position(|r| *r == regime_at(4 * i, 4 * j, k));
            assert_eq!(Some((c as u8 - b'0') as usize), want, "cell {n}");
        }
        // A small map is drawn whole.
        let small = GridMap {
            axes: vec![("x", "", &xs[..9]), ("y", "", &ys[..9])],
            map: (0, 1),
            regimes: &regimes[..81],
            slice: &[0, 0],
        };
        let d = drawn_grid(&small);
        assert_eq!((d.every, d.codes.len()), (1, 81));
        // A map of exactly the limit is drawn whole.
        let side: Vec<f64> = (0..200).map(|i| i as f64).collect();
        let at_limit = GridMap {
            axes: vec![("x", "", &side[..]), ("y", "", &side[..])],
            map: (0, 1),
            regimes: &regimes[..200 * 200],
            slice: &[3, 5],
        };
        const { assert!(200 * 200 == MAX_MAP_CELLS) };
        let d = drawn_grid(&at_limit);
        assert_eq!(
            (d.every, d.drawn_cells, d.slice.clone()),
            (1, MAX_MAP_CELLS, vec![3, 5])
        );
    }

    #[test]
    fn embedded_json_holds_no_markup_and_means_the_same_strings() {
        let hostile = "Compare <!--<script> tags </script> & \u{2028}\u{2029} \"q\" ' \0 \\";
        let json = script_json(&serde_json::to_string(&hostile).unwrap());
        for c in ['<', '>', '&', '\u{2028}', '\u{2029}'] {
            assert!(!json.contains(c), "{c:?} left in {json}");
        }
        assert_eq!(serde_json::from_str::<String>(&json).unwrap(), hostile);
    }

    /// The page of a study of one design (no axes), named `name`, with nothing drawn.
    fn one_design_page(name: &str) -> String {
        let sweep = fre_explore::sweep::Sweep::new(
            fre_model::Scenario::builtin_baseline(&[]).unwrap().params,
            Vec::new(),
        );
        let sample = ExplorerSample::new(&sweep);
        explorer_html(&ExplorerPage {
            name,
            description: "",
            sample: &sample,
            front: &[],
            grid: None,
            records_file: None,
        })
    }

    #[test]
    fn the_page_embeds_its_scripts_once_and_no_placeholder_is_left() {
        let html = one_design_page("a <b>");
        assert!(!html.contains("{{"), "every placeholder filled");
        assert!(html.contains("<title>fre explorer: a &lt;b&gt;</title>"));
        assert!(!html.contains("src=\"http"), "nothing fetched");
        assert_eq!(html.matches("vegaEmbed=").count(), 1);
    }

    #[test]
    fn the_page_colours_each_regime_as_the_figures_do() {
        // Issue 38: regimes.png and explorer.html disagreed on 4 of 8 regimes' colours, each
        // from its own table. The page now takes the figures' with its data.
        let html = one_design_page("colours");
        let start = html.find("id=\"fre-data\">").expect("the data") + "id=\"fre-data\">".len();
        let end = start + html[start..].find("</script>").unwrap();
        let data: serde_json::Value = serde_json::from_str(&html[start..end]).unwrap();
        for (k, r) in Regime::ALL.iter().enumerate() {
            assert_eq!(data["regimes"][k], r.name());
            let c = regime_color(*r);
            assert_eq!(
                data["regime_colours"][k],
                format!("#{:02x}{:02x}{:02x}", c.0, c.1, c.2)
            );
        }
        assert!(SCRIPT.contains("range: data.regime_colours"));
    }
}
