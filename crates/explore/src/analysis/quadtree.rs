//! Adaptive refinement of maps over two axes: a quadtree over each map's grid cells, split
//! only where the map changes.
//!
//! A map is a coarse grid of `nx × ny` points. With `levels = L` its finest grid has
//! `(nx − 1)·2^L + 1 × (ny − 1)·2^L + 1` points: `2^L − 1` new points between each pair of
//! neighbouring coarse values. The points are named by their indices on the finest grid.
//!
//! 1. Round 0 runs the coarse grid; each coarse cell (a square of four neighbouring points) is
//!    a leaf of side `2^L` fine steps.
//! 2. Each round, a leaf is split in four when its level is below `min_level`, or when the
//!    points known on its perimeter do not all have one class (its corners, and any point a
//!    finer neighbour's split put on its edges). Splitting runs the five new points of its
//!    3 × 3 lattice; all splits of a round are run as one batch (`classify`). Leaves of side 1
//!    are final.
//! 3. The rounds end when no leaf splits. A leaf left whole has one class on every known
//!    point of its perimeter, and every point inside it takes that class.
//!
//! Checking the whole perimeter, not only the corners, is what makes the map consistent: a
//! leaf beside a split neighbour whose new edge point disagrees is split too, so two leaves
//! sharing an edge never give its points different classes. `min_level` exists because a
//! region smaller than a coarse cell whose corners all lie outside it is invisible to the
//! corners: forcing every cell down to `min_level` samples it at `2^min_level` times the
//! coarse resolution before the corners are trusted (the module's tests show an island found
//! with it and missed without it).

/// The shape of a refinement: `maps` maps (one per combination of the other axes), each over a
/// coarse `nx × ny` grid.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MapGrid {
    pub nx: usize,
    pub ny: usize,
    /// Levels below the coarse grid (the finest cell is 2^-levels of a coarse one per axis).
    pub levels: u32,
    /// Every cell is split down to this level whatever its corners say.
    pub min_level: u32,
    pub maps: usize,
}

impl MapGrid {
    /// Fine steps per coarse step: 2^levels.
    pub fn step(&self) -> usize {
        1 << self.levels
    }

    /// Points along x on the finest grid.
    pub fn fine_nx(&self) -> usize {
        (self.nx - 1) * self.step() + 1
    }

    /// Points along y on the finest grid.
    pub fn fine_ny(&self) -> usize {
        (self.ny - 1) * self.step() + 1
    }

    /// Points of one map on the finest grid.
    pub fn fine_len(&self) -> usize {
        self.fine_nx() * self.fine_ny()
    }

    /// The position of a point among all maps' fine points (map slowest, then x, then y).
    pub fn flat(&self, p: FinePoint) -> usize {
        (p.map * self.fine_nx() + p.i) * self.fine_ny() + p.j
    }

    /// The level of a leaf of `size` fine steps (0 for a coarse cell).
    fn level(&self, size: usize) -> u32 {
        self.levels - size.trailing_zeros()
    }
}

/// A point of a map on the finest grid.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct FinePoint {
    pub map: usize,
    pub i: usize,
    pub j: usize,
}

/// A square cell of the quadtree: its low corner and its side, in fine steps.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Leaf {
    pub map: usize,
    pub i: usize,
    pub j: usize,
    pub size: usize,
}

impl Leaf {
    /// The points of its perimeter, corners included (each once).
    fn perimeter(&self) -> impl Iterator<Item = FinePoint> + '_ {
        let (map, s) = (self.map, self.size);
        (0..s).flat_map(move |t| {
            [
                (self.i + t, self.j),
                (self.i + s, self.j + t),
                (self.i + s - t, self.j + s),
                (self.i, self.j + s - t),
            ]
            .into_iter()
            .map(move |(i, j)| FinePoint { map, i, j })
        })
    }

    /// Its four children.
    fn children(&self) -> [Leaf; 4] {
        let h = self.size / 2;
        [(0, 0), (h, 0), (0, h), (h, h)].map(|(di, dj)| Leaf {
            map: self.map,
            i: self.i + di,
            j: self.j + dj,
            size: h,
        })
    }

    /// The five points a split adds: the midpoints of its edges and its centre.
    fn split_points(&self) -> [FinePoint; 5] {
        let (h, s) = (self.size / 2, self.size);
        [(h, 0), (0, h), (h, h), (s, h), (h, s)].map(|(di, dj)| FinePoint {
            map: self.map,
            i: self.i + di,
            j: self.j + dj,
        })
    }
}

/// What a refinement ran and concluded.
#[derive(Clone, Debug)]
pub struct Refinement {
    pub grid: MapGrid,
    /// Every point run, in the order run (round by round).
    pub runs: Vec<FinePoint>,
    /// Points run in each round (round 0: the coarse grid).
    pub per_round: Vec<usize>,
    /// The quadtree's final leaves.
    pub leaves: Vec<Leaf>,
    /// The class of every fine point of every map ([`MapGrid::flat`] order): a point run has
    /// its own, every other the class of the leaf it lies in.
    pub classes: Vec<u16>,
    /// Whether each fine point was run (same order).
    pub ran: Vec<bool>,
}

const UNKNOWN: u16 = u16::MAX;

/// Refines every map of `grid`; `classify` runs a batch of points and gives each one's class
/// (any value but `u16::MAX`), and is called once per round.
pub fn refine<E>(
    grid: MapGrid,
    mut classify: impl FnMut(&[FinePoint]) -> Result<Vec<u16>, E>,
) -> Result<Refinement, E> {
    assert!(
        grid.nx >= 2 && grid.ny >= 2,
        "a map needs two values per axis"
    );
    assert!(grid.min_level <= grid.levels);
    let step = grid.step();
    let mut known = vec![UNKNOWN; grid.maps * grid.fine_len()];
    let mut runs = Vec::new();
    let mut per_round = Vec::new();
    let mut run = |points: Vec<FinePoint>,
                   known: &mut Vec<u16>,
                   runs: &mut Vec<FinePoint>|
     -> Result<(), E> {
        let classes = classify(&points)?;
        assert_eq!(classes.len(), points.len(), "one class per point");
        for (&p, &c) in points.iter().zip(&classes) {
            assert_ne!(c, UNKNOWN, "u16::MAX is not a class");
            known[grid.flat(p)] = c;
        }
        per_round.push(points.len());
        runs.extend(points);
        Ok(())
    };
    let coarse: Vec<FinePoint> = (0..grid.maps)
        .flat_map(|map| {
            (0..grid.nx).flat_map(move |ci| {
                (0..grid.ny).map(move |cj| FinePoint {
                    map,
                    i: ci * step,
                    j: cj * step,
                })
            })
        })
        .collect();
    run(coarse, &mut known, &mut runs)?;
    let mut active: Vec<Leaf> = (0..grid.maps)
        .flat_map(|map| {
            (0..grid.nx - 1).flat_map(move |ci| {
                (0..grid.ny - 1).map(move |cj| Leaf {
                    map,
                    i: ci * step,
                    j: cj * step,
                    size: step,
                })
            })
        })
        .collect();
    let mut leaves = Vec::new();
    loop {
        let mut split = Vec::new();
        let mut kept = Vec::new();
        for leaf in active {
            if leaf.size == 1 {
                leaves.push(leaf);
            } else if grid.level(leaf.size) < grid.min_level || !uniform(&grid, &known, &leaf) {
                split.push(leaf);
            } else {
                kept.push(leaf);
            }
        }
        if split.is_empty() {
            leaves.extend(kept);
            break;
        }
        let mut new = Vec::new();
        for leaf in &split {
            for p in leaf.split_points() {
                let k = grid.flat(p);
                if known[k] == UNKNOWN {
                    // Claimed until the batch runs, so a shared edge point runs once.
                    known[k] = UNKNOWN - 1;
                    new.push(p);
                }
            }
        }
        run(new, &mut known, &mut runs)?;
        active = kept;
        active.extend(split.iter().flat_map(Leaf::children));
    }
    // Paint: every leaf's closed square with its class (a whole leaf has one class on its
    // perimeter, and two leaves never disagree on the points they share), then every point
    // run with its own.
    let mut classes = vec![UNKNOWN; known.len()];
    let mut ran = vec![false; known.len()];
    let ny = grid.fine_ny();
    for leaf in &leaves {
        let c = known[grid.flat(FinePoint {
            map: leaf.map,
            i: leaf.i,
            j: leaf.j,
        })];
        for i in leaf.i..=leaf.i + leaf.size {
            let row = grid.flat(FinePoint {
                map: leaf.map,
                i,
                j: 0,
            });
            classes[row + leaf.j..=row + leaf.j + leaf.size].fill(c);
        }
    }
    for p in &runs {
        let k = grid.flat(*p);
        classes[k] = known[k];
        ran[k] = true;
    }
    debug_assert!(classes.iter().all(|&c| c != UNKNOWN));
    debug_assert_eq!(ny, grid.fine_ny());
    Ok(Refinement {
        grid,
        runs,
        per_round,
        leaves,
        classes,
        ran,
    })
}

/// Whether every point known on `leaf`'s perimeter has one class.
fn uniform(grid: &MapGrid, known: &[u16], leaf: &Leaf) -> bool {
    let first = known[grid.flat(FinePoint {
        map: leaf.map,
        i: leaf.i,
        j: leaf.j,
    })];
    leaf.perimeter().all(|p| {
        let c = known[grid.flat(p)];
        c == UNKNOWN || c == first
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Refines a map whose class at fine point (i, j) is `f(x, y)` with x = i/step, y = j/step
    /// in coarse units; also returns the full grid's classes, for comparison.
    fn refine_fn(
        nx: usize,
        ny: usize,
        levels: u32,
        min_level: u32,
        f: impl Fn(f64, f64) -> u16,
    ) -> (Refinement, Vec<u16>) {
        let grid = MapGrid {
            nx,
            ny,
            levels,
            min_level,
            maps: 1,
        };
        let s = grid.step() as f64;
        let class = |p: &FinePoint| f(p.i as f64 / s, p.j as f64 / s);
        let r = refine(grid, |points| {
            Ok::<_, ()>(points.iter().map(class).collect())
        })
        .unwrap();
        let full = (0..grid.fine_nx())
            .flat_map(|i| (0..grid.fine_ny()).map(move |j| FinePoint { map: 0, i, j }))
            .map(|p| class(&p))
            .collect();
        (r, full)
    }

    #[test]
    fn a_straight_boundary_is_located_within_the_finest_cell_and_only_its_cells_split() {
        // Two regions split by the line x + 0.37·y = 4.3 (coarse units) on a 9 × 7 grid.
        let line = |x: f64, y: f64| x + 0.37 * y - 4.3;
        let (r, full) = refine_fn(9, 7, 3, 0, |x, y| (line(x, y) > 0.0) as u16);
        // The refined map is the full grid's everywhere: the boundary is a line, so no cell
        // whose corners agree holds any of it.
        assert_eq!(r.classes, full);
        let g = r.grid;
        // Every finest cell the line crosses is a leaf of side 1 (located within it)...
        let h = 1.0 / g.step() as f64;
        let mut crossed = 0;
        for i in 0..g.fine_nx() - 1 {
            for j in 0..g.fine_ny() - 1 {
                let corners = [(0, 0), (1, 0), (0, 1), (1, 1)]
                    .map(|(a, b)| line((i + a) as f64 * h, (j + b) as f64 * h) > 0.0);
                if corners.iter().any(|&c| c != corners[0]) {
                    crossed += 1;
                    assert!(
                        r.leaves.contains(&Leaf {
                            map: 0,
                            i,
                            j,
                            size: 1
                        }),
                        "cell ({i}, {j}) crosses the line but is not a finest leaf"
                    );
                }
            }
        }
        assert!(crossed > 50);
        // ... and every leaf left whole has one class at its corners (never split needlessly
        // at min_level 0: every split leaf had differing points on its perimeter).
        for leaf in r.leaves.iter().filter(|l| l.size > 1) {
            let c = |di: usize, dj: usize| full[(leaf.i + di) * g.fine_ny() + leaf.j + dj];
            let s = leaf.size;
            assert!(c(0, 0) == c(s, 0) && c(0, 0) == c(0, s) && c(0, 0) == c(s, s));
        }
        // It cost a fraction of the full grid.
        assert!(
            r.runs.len() * 3 < g.fine_len(),
            "{} of {}",
            r.runs.len(),
            g.fine_len()
        );
        // Each point ran once.
        let mut seen = r.runs.clone();
        seen.sort();
        seen.dedup();
        assert_eq!(seen.len(), r.runs.len());
        assert_eq!(r.per_round.iter().sum::<usize>(), r.runs.len());
        assert_eq!(r.per_round[0], 9 * 7);
    }

    #[test]
    fn an_island_smaller_than_a_coarse_cell_is_found_with_min_level_and_missed_without() {
        // A disc of radius 0.3 coarse steps centred inside the coarse cell (2, 1): none of the
        // coarse points lies in it.
        let island = |x: f64, y: f64| (((x - 2.5).powi(2) + (y - 1.5).powi(2)) < 0.09) as u16;
        let (without, full) = refine_fn(6, 5, 3, 0, island);
        assert!(full.contains(&1));
        assert!(
            !without.classes.contains(&1),
            "the coarse corners cannot see the island"
        );
        assert_eq!(without.runs.len(), 6 * 5, "nothing to split");
        // min_level 1 samples the cell's centre, inside the disc: the island is found and
        // refined to the finest level, where it agrees with the full grid.
        let (with, _) = refine_fn(6, 5, 3, 1, island);
        assert_eq!(with.classes, full);
    }

    #[test]
    fn min_level_equal_to_levels_is_the_full_grid() {
        let f = |x: f64, y: f64| ((x * 3.1).sin() + (y * 2.3).cos() > 0.4) as u16;
        let (r, full) = refine_fn(4, 3, 2, 2, f);
        assert_eq!(r.runs.len(), r.grid.fine_len());
        assert_eq!(r.classes, full);
        assert!(r.ran.iter().all(|&x| x));
    }

    #[test]
    fn a_uniform_map_is_split_down_to_min_level_and_no_further() {
        // One class everywhere: only min_level splits. Levels 3, min_level 1 over 5 × 4 coarse
        // points runs the lattice of half a coarse step, 9 × 7 points, in two rounds.
        let (r, full) = refine_fn(5, 4, 3, 1, |_, _| 7);
        assert_eq!(r.per_round, vec![20, 9 * 7 - 20]);
        assert_eq!(r.classes, full);
        assert!(r.leaves.iter().all(|l| l.size == r.grid.step() / 2));
        assert_eq!(r.leaves.len(), 4 * 4 * 3);
    }

    #[test]
    fn a_leaf_beside_a_disagreeing_edge_point_is_split_and_the_maps_are_separate() {
        // Map 0: class 1 right of x = 1.9 and on a disc of radius 0.3 centred on (1, 0.5), the
        // midpoint of the edge that coarse cells (0, 0) and (1, 0) share. Cell (1, 0) splits
        // for its corners (x = 2 is class 1), and its split finds the disc at that midpoint;
        // cell (0, 0) has four class-0 corners, and only the disagreeing point on its edge
        // makes it split and find the disc's left half. Map 1 is class 0 throughout.
        let grid = MapGrid {
            nx: 4,
            ny: 2,
            levels: 3,
            min_level: 0,
            maps: 2,
        };
        let s = grid.step() as f64;
        let class = |p: &FinePoint| {
            let (x, y) = (p.i as f64 / s, p.j as f64 / s);
            let disc = (x - 1.0).powi(2) + (y - 0.5).powi(2) < 0.09;
            (p.map == 0 && (x >= 1.9 || disc)) as u16
        };
        let r = refine(grid, |pts| Ok::<_, ()>(pts.iter().map(class).collect())).unwrap();
        assert!(!r.leaves.contains(&Leaf {
            map: 0,
            i: 0,
            j: 0,
            size: grid.step()
        }));
        for map in 0..2 {
            for i in 0..grid.fine_nx() {
                for j in 0..grid.fine_ny() {
                    let p = FinePoint { map, i, j };
                    assert_eq!(r.classes[grid.flat(p)], class(&p), "{p:?}");
                }
            }
        }
        assert!(r.classes.contains(&1));
        // Map 1 ran its coarse grid only.
        assert_eq!(r.runs.iter().filter(|p| p.map == 1).count(), 8);
    }

    #[test]
    fn a_disagreeing_point_is_seen_on_every_edge_of_a_leaf() {
        // The layout above, turned so that the point the splitting cell puts on the shared
        // edge lies on the waiting cell's right, left, top and bottom edge in turn; each turn
        // maps the grid's (u, v) to the layout's (x, y). The whole map is found each time, the
        // disc's far half included.
        type Turn = fn(f64, f64) -> (f64, f64);
        let turns: [(usize, usize, Turn); 4] = [
            (4, 2, |u, v| (u, v)),
            (4, 2, |u, v| (3.0 - u, v)),
            (2, 4, |u, v| (v, u)),
            (2, 4, |u, v| (3.0 - v, u)),
        ];
        for (k, (nx, ny, turn)) in turns.into_iter().enumerate() {
            let class = |u: f64, v: f64| {
                let (x, y) = turn(u, v);
                let disc = (x - 1.0).powi(2) + (y - 0.5).powi(2) < 0.09;
                (x >= 1.9 || disc) as u16
            };
            let (r, full) = refine_fn(nx, ny, 3, 0, class);
            assert!(full.contains(&0) && full.contains(&1));
            assert_eq!(r.classes, full, "turn {k}");
        }
    }
}
