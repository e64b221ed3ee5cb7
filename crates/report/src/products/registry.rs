//! The products of a results folder, one table: each product's file (or, for a figure, its
//! PNG and SVG) and what it holds. A writer names a product, never a file name
//! ([`Products::write`], [`Products::figure`]), and `summary.json`'s `files` is the list of the
//! products written, so no file is written without being listed or listed under another name.
//! A sweep, a refined map and `fre eval` write through it; the test beside each command checks
//! that every file in its folder is a product and in `files`.

use crate::figures::style::{save, Figure};
use crate::ReportError;
use fre_store::output_dir::StagedDir;

/// One product of a results folder (its file: [`Product::form`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, fre_model::Variants)]
pub enum Product {
    RecordsCsv,
    RecordsParquet,
    Summary,
    ParetoCsv,
    ParetoFigure,
    RegimesFigure,
    BoundariesCsv,
    BoundariesJson,
    BoundariesFigure,
    CurvesFigure,
    KneesByCondition,
    RobustFront,
    KneeMapFigure,
    EnvelopeFigure,
    RobustParetoFigure,
    DecisionCsv,
    DecisionCells,
    DecisionFigure,
    StructuresFigure,
    MarginsCsv,
    MarginsFigure,
    Explorer,
    MapCsv,
    MapBoundaries,
}

/// How a product lies in the folder.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Form {
    /// One file of this name.
    File(&'static str),
    /// A figure: `STEM.png` and `STEM.svg`.
    Figure(&'static str),
}

impl Product {
    /// Every product, in the order `files` lists them.
    pub const ALL: [Product; Product::VARIANTS.len()] = Product::VARIANTS;

    /// The product's file and what it holds (the table itself).
    pub fn row(self) -> (Form, &'static str) {
        use Form::{Figure as G, File as F};
        match self {
            Product::RecordsCsv => (F("records.csv"), "every run's parameters and record, one row each"),
            Product::RecordsParquet => (F("records.parquet"), "the same rows as typed Parquet columns, the provenance and units in its metadata"),
            Product::Summary => (F("summary.json"), "the study's answers, costs, provenance and this list of files"),
            Product::ParetoCsv => (F("pareto.csv"), "the feasible Pareto front of effort against ε_ω, and its knee"),
            Product::ParetoFigure => (G("pareto"), "every run's effort against ε_ω, the fronts and the knee"),
            Product::RegimesFigure => (G("regimes"), "the regime map over the map's two axes, the boundaries on it"),
            Product::BoundariesCsv => (F("boundaries.csv"), "each stall, underspeed and collapse crossing, bisected, beside the analytic condition"),
            Product::BoundariesJson => (F("boundaries.json"), "the same crossings as JSON"),
            Product::BoundariesFigure => (G("boundaries"), "the simulated boundaries against the analytic ones"),
            Product::CurvesFigure => (G("curves"), "a one-axis sweep's EM fraction, efficiencies and speed error"),
            Product::KneesByCondition => (F("knees_by_condition.csv"), "the knee of the feasible designs at each condition"),
            Product::RobustFront => (F("robust_front.csv"), "the designs on the robust front: share of conditions held, worst ε_ω, mean effort"),
            Product::KneeMapFigure => (G("knee_map"), "each condition's knee design over the condition axes"),
            Product::EnvelopeFigure => (G("envelope"), "the feasible designs per condition, the envelope outlined"),
            Product::RobustParetoFigure => (G("robust_pareto"), "the robust front and its knee"),
            Product::DecisionCsv => (F("decision.csv"), "every design's scores over the envelope, the answer named"),
            Product::DecisionCells => (F("decision_cells.csv"), "each design at each condition as the decision read it, with its horizon"),
            Product::DecisionFigure => (G("decision"), "each design's score over the envelope, the answer framed"),
            Product::StructuresFigure => (G("structures"), "where each governor structure holds the requirements"),
            Product::MarginsCsv => (F("margins.csv"), "how far each condition axis can move before the recommendation fails"),
            Product::MarginsFigure => (G("margins"), "where the recommendation and its near-equivalents fail"),
            Product::Explorer => (F("explorer.html"), "the interactive page: front, regime map and records, offline"),
            Product::MapCsv => (F("map.csv"), "a refined map's regime at every point of its finest grid"),
            Product::MapBoundaries => (F("map_boundaries.csv"), "a refined map's cells that straddle a boundary"),
        }
    }

    pub fn form(self) -> Form {
        self.row().0
    }

    pub fn meaning(self) -> &'static str {
        self.row().1
    }

    /// The file's name (a figure: its PNG).
    pub fn file(self) -> String {
        self.files().swap_remove(0)
    }

    /// The files in the folder: one, or a figure's PNG and SVG.
    pub fn files(self) -> Vec<String> {
        match self.form() {
            Form::File(name) => vec![name.to_string()],
            Form::Figure(stem) => vec![format!("{stem}.png"), format!("{stem}.svg")],
        }
    }

    /// The product whose files include `name`.
    pub fn of_file(name: &str) -> Option<Product> {
        Product::ALL
            .into_iter()
            .find(|p| p.files().iter().any(|f| f == name))
    }
}

/// A figure a writer saves, behind one `&dyn` (the figures are different types).
pub trait DrawFigure {
    fn save_to(&self, png: &std::path::Path) -> Result<(), ReportError>;
}

impl<F: Figure> DrawFigure for F {
    fn save_to(&self, png: &std::path::Path) -> Result<(), ReportError> {
        save(self, png)
    }
}

/// The products written into one staged folder, in order, and the warnings of those that
/// could not be.
pub struct Products<'a> {
    staged: &'a StagedDir,
    written: Vec<Product>,
    pub warnings: Vec<String>,
}

impl<'a> Products<'a> {
    /// The products of `staged`, `already` written (the records, streamed), then
    /// `summary.json` (written last, by [`Products::finish`], and listed in itself).
    pub fn new(staged: &'a StagedDir, already: &[Product]) -> Self {
        let mut written = already.to_vec();
        written.push(Product::Summary);
        Products {
            staged,
            written,
            warnings: Vec::new(),
        }
    }

    /// Writes `product`, a file, with `contents`.
    pub fn write(&mut self, product: Product, contents: &[u8]) -> Result<(), ReportError> {
        let Form::File(name) = product.form() else {
            panic!("{product:?} is a figure: draw it with Products::figure");
        };
        self.staged.write(name, contents)?;
        if !self.written.contains(&product) {
            self.written.push(product);
        }
        Ok(())
    }

    /// Draws `product`, a figure, as its PNG and SVG; a figure whose axes cannot be drawn (an
    /// axis over 0.8..1e308) is left out with a warning (so in `summary.json`), and the rest
    /// is written.
    pub fn figure(&mut self, product: Product, fig: &dyn DrawFigure) -> Result<(), ReportError> {
        let Form::Figure(stem) = product.form() else {
            panic!("{product:?} is a file: write it with Products::write");
        };
        match fig.save_to(&self.staged.file(&format!("{stem}.png"))) {
            Ok(()) => {
                self.written.push(product);
                Ok(())
            }
            Err(ReportError::Undrawable { message, .. }) => {
                let w = format!("{stem}.png and {stem}.svg not drawn: {message}");
                eprintln!("fre: warning: {w}");
                self.warnings.push(w);
                Ok(())
            }
            Err(e) => Err(e),
        }
    }

    /// Every file written so far, `summary.json` among them: its `files`.
    pub fn files(&self) -> Vec<String> {
        self.written.iter().flat_map(|p| p.files()).collect()
    }

    /// Writes `summary.json` (`contents`, which lists [`Products::files`]); the files.
    pub fn finish(self, summary: &[u8]) -> Result<Vec<String>, ReportError> {
        self.staged
            .write(Product::Summary.file().as_str(), summary)?;
        Ok(self.files())
    }
}
