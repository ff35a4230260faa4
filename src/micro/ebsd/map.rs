//! The in-memory EBSD map shared by every reader.
//!
//! Points are stored row by row (x fastest). A square grid has `cols` points in every
//! row; a hexagonal grid (TSL `HexGrid`) alternates rows of `cols_odd` and `cols_even`
//! points, the even rows (2nd, 4th, ...) shifted by half a step in x. Each point
//! represents the area `step_x · step_y` (for a hexagonal grid `step_y = step_x √3/2`,
//! the hexagonal cell area).
//!
//! Orientations follow [`crate::micro::orientation`] (passive sample → crystal,
//! Bunge). Coordinates are in µm with x to the right and y down the map, as the
//! instruments write them.

use std::collections::BTreeMap;
use std::path::PathBuf;

use crate::micro::quat::Quat;

/// Grid type.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Grid {
    /// Square grid.
    Square,
    /// Hexagonal grid (TSL), rows alternating `cols_odd` and `cols_even` points.
    Hex,
}

/// Crystal symmetry of a phase as far as this module needs it: its Laue class (see
/// [`super::symmetry`] for the codes each format writes).
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Symmetry {
    /// Laue class m-3m (proper rotations 432).
    Cubic,
    /// Any other Laue class, by its symbol (`6/mmm`, `m-3`, `-3m`, ...); the
    /// orientation analysis refuses it.
    Other(String),
}

impl Symmetry {
    /// The Laue-class symbol.
    pub fn laue(&self) -> &str {
        match self {
            Symmetry::Cubic => "m-3m",
            Symmetry::Other(s) => s,
        }
    }
    /// `Laue class 6/mmm (hexagonal)`, for messages.
    pub fn describe(&self) -> String {
        match super::symmetry::laue_by_symbol(self.laue()) {
            Some(l) => format!("Laue class {} ({})", l.symbol, l.system),
            None => format!("symmetry `{}`", self.laue()),
        }
    }
}

/// A phase of the map.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Phase {
    /// Phase id of the map's `phase` column (≥ 1; 0 means not indexed). Readers whose
    /// files number phases from 0 renumber them 1, 2, ... in header order.
    pub id: u32,
    /// Name.
    pub name: String,
    /// Symmetry.
    pub symmetry: Symmetry,
    /// Lattice a, b, c (Å) and α, β, γ (°), when given.
    pub lattice: Option<[f64; 6]>,
}

/// An EBSD map.
#[derive(Debug, Clone)]
pub struct EbsdMap {
    /// The file it was read from (for messages).
    pub source: PathBuf,
    /// Grid type.
    pub grid: Grid,
    /// Step in x, µm.
    pub step_x_um: f64,
    /// Row spacing, µm.
    pub step_y_um: f64,
    /// Index of the first point of each row, plus the total at the end.
    pub row_start: Vec<usize>,
    /// x of every point, µm.
    pub x_um: Vec<f64>,
    /// y of every point, µm.
    pub y_um: Vec<f64>,
    /// Orientation of every point (meaningless where `phase == 0`).
    pub q: Vec<Quat>,
    /// Phase id of every point; 0 = not indexed.
    pub phase: Vec<u32>,
    /// Quality columns by name (`CI`, `IQ`, `MAD`, `BC`, `BS`, `Bands`, `Error`, `Fit`).
    pub fields: BTreeMap<String, Vec<f32>>,
    /// The phases listed in the header.
    pub phases: Vec<Phase>,
    /// How the file's Euler angles were brought to the map frame.
    pub frame_note: String,
}

impl EbsdMap {
    /// Number of points.
    pub fn len(&self) -> usize {
        self.q.len()
    }
    /// No points?
    pub fn is_empty(&self) -> bool {
        self.q.is_empty()
    }
    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.row_start.len().saturating_sub(1)
    }
    /// Area represented by one point, µm².
    pub fn pixel_area_um2(&self) -> f64 {
        self.step_x_um * self.step_y_um
    }
    /// Fraction of points that are indexed.
    pub fn indexed_fraction(&self) -> f64 {
        if self.is_empty() {
            0.0
        } else {
            self.phase.iter().filter(|&&p| p != 0).count() as f64 / self.len() as f64
        }
    }
    /// Phase with the given name (case-insensitive, also matching the part before a `/`).
    pub fn phase_by_name(&self, name: &str) -> Option<&Phase> {
        let n = name.to_ascii_lowercase();
        self.phases.iter().find(|p| {
            let pn = p.name.to_ascii_lowercase();
            pn == n || pn.split('/').next() == Some(n.as_str())
        })
    }

    /// Forward neighbour pairs `(i, j, boundary_segment_length_um)`: each adjacent pair
    /// once. Square grid: right neighbour (segment `step_y`) and the one below
    /// (segment `step_x`). Hexagonal grid: right neighbour and the two below, each
    /// sharing a hexagon edge of length `step_x/√3`.
    pub fn for_each_neighbour_pair(&self, mut f: impl FnMut(usize, usize, f64)) {
        let rows = self.rows();
        match self.grid {
            Grid::Square => {
                for r in 0..rows {
                    let (s, e) = (self.row_start[r], self.row_start[r + 1]);
                    let n = e - s;
                    for c in 0..n {
                        let i = s + c;
                        if c + 1 < n {
                            f(i, i + 1, self.step_y_um);
                        }
                        if r + 1 < rows {
                            let (s2, e2) = (self.row_start[r + 1], self.row_start[r + 2]);
                            if c < e2 - s2 {
                                f(i, s2 + c, self.step_x_um);
                            }
                        }
                    }
                }
            }
            Grid::Hex => {
                let edge = self.step_x_um / 3f64.sqrt();
                for r in 0..rows {
                    let (s, e) = (self.row_start[r], self.row_start[r + 1]);
                    let n = e - s;
                    let shifted = r % 2 == 1;
                    for c in 0..n {
                        let i = s + c;
                        if c + 1 < n {
                            f(i, i + 1, edge);
                        }
                        if r + 1 < rows {
                            let (s2, e2) = (self.row_start[r + 1], self.row_start[r + 2]);
                            let n2 = e2 - s2;
                            // unshifted row r: below are (c−1, c) of the shifted row;
                            // shifted row r: below are (c, c+1) of the unshifted row.
                            let (a, b) = if shifted { (c as i64, c as i64 + 1) } else { (c as i64 - 1, c as i64) };
                            for cc in [a, b] {
                                if cc >= 0 && (cc as usize) < n2 {
                                    f(i, s2 + cc as usize, edge);
                                }
                            }
                        }
                    }
                }
            }
        }
    }

    /// Is point `i` on the outer edge of the map?
    pub fn on_edge(&self, i: usize) -> bool {
        let rows = self.rows();
        let r = match self.row_start.binary_search(&i) {
            Ok(r) => r,
            Err(r) => r - 1,
        };
        let (s, e) = (self.row_start[r], self.row_start[r + 1]);
        r == 0 || r + 1 == rows || i == s || i + 1 == e
    }

    /// Row and column of point `i`.
    pub fn row_col(&self, i: usize) -> (usize, usize) {
        let r = match self.row_start.binary_search(&i) {
            Ok(r) => r,
            Err(r) => r - 1,
        };
        (r, i - self.row_start[r])
    }
}

/// Build `row_start` for a square grid of `rows × cols`.
pub fn square_rows(rows: usize, cols: usize) -> Vec<usize> {
    (0..=rows).map(|r| r * cols).collect()
}

/// Build `row_start` for a hexagonal grid.
pub fn hex_rows(rows: usize, cols_odd: usize, cols_even: usize) -> Vec<usize> {
    let mut v = Vec::with_capacity(rows + 1);
    let mut s = 0;
    v.push(0);
    for r in 0..rows {
        s += if r % 2 == 0 { cols_odd } else { cols_even };
        v.push(s);
    }
    v
}
