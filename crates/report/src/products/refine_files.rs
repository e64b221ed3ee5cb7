//! The files of a refined map (`explore::refine`) beside its records: `map.csv`, the regime of
//! every point of the finest grid and whether it ran; `map_boundaries.csv`, the finest cells
//! each boundary crosses.

use std::fmt::Write as _;

use fre_explore::refine::RefinedStudy;

/// `map.csv`: one row per point of the finest grid (its index, its axis values, its regime,
/// `ran` 1 where the point was run and 0 where it took its cell's regime).
pub fn map_csv(s: &RefinedStudy) -> String {
    let fine = &s.fine;
    let mut out = String::from("index");
    for a in &fine.axes {
        let _ = write!(out, ",{}", a.param);
    }
    out.push_str(",regime,ran\n");
    for i in 0..fine.len() {
        let _ = write!(out, "{i}");
        for v in fine.values(i) {
            let _ = write!(out, ",{v}");
        }
        let _ = writeln!(out, ",{},{}", s.regimes[i], u8::from(s.ran[i]));
    }
    out
}

/// `map_boundaries.csv`: one row per finest cell a boundary crosses: the boundary, the values
/// of the axes other than the map's, and the cell's span along the map's two axes.
pub fn map_boundaries_csv(s: &RefinedStudy) -> String {
    let (x, y) = s.axes;
    let (xs, ys) = (&s.fine.axes[x], &s.fine.axes[y]);
    let mut out = String::from("boundary");
    let others = s.map_values(0);
    for (name, _) in &others {
        let _ = write!(out, ",{name}");
    }
    let _ = writeln!(
        out,
        ",{x}_lo,{x}_hi,{y}_lo,{y}_hi",
        x = xs.param,
        y = ys.param
    );
    for c in &s.boundary_cells {
        out.push_str(c.boundary);
        for (_, v) in s.map_values(c.map) {
            let _ = write!(out, ",{v}");
        }
        let _ = writeln!(
            out,
            ",{},{},{},{}",
            xs.values[c.i],
            xs.values[c.i + 1],
            ys.values[c.j],
            ys.values[c.j + 1]
        );
    }
    out
}
