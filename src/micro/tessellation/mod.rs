//! The 3-D polycrystal: a Laguerre tessellation fitted to the measured section
//! statistics, with orientations matched to the measured texture and misorientation
//! distribution (twin boundaries excluded, seed §2.2.2).
//!
//! * [`laguerre`]: the power diagram and its exact point → cell lookup;
//! * [`voxels`]: volumes, centroids, neighbours and planar sections on a voxel image;
//! * [`fit`]: seeds and weights fitted so that sections reproduce the 2-D distribution;
//! * [`assign`]: orientations sampled from the map and swapped to match the MDF.
//!
//! ## For the DEM: point → grain
//! The micro stage writes `polycrystal.json` (a serialised [`Polycrystal`]) and the
//! grain table `grains3d.csv` / `.parquet` (columns `id, seed_x_um, seed_y_um,
//! seed_z_um, weight_um2, q_w, q_x, q_y, q_z, phi1_deg, Phi_deg, phi2_deg, volume_um3,
//! esd_um, neighbours` — neighbour ids separated by `;`). To give each DEM element its
//! grain:
//!
//! ```no_run
//! use matpipe::micro::tessellation::Polycrystal;
//! let pc = Polycrystal::load(std::path::Path::new("runs/nimonic75/micro/polycrystal.json")).unwrap();
//! let g = pc.grain_at([1.0, 2.0, 3.0]);        // position in µm
//! let q = pc.orientations[g];                   // sample → crystal quaternion
//! # let _ = q;
//! ```
//!
//! [`Polycrystal::grain_at`] is exact (the power diagram itself, not the voxel image),
//! wraps points into a periodic box and clamps them to a closed one; it costs well
//! under a microsecond per query (see [`laguerre`]). Orientation convention:
//! [`crate::micro::orientation`].

pub mod assign;
pub mod fit;
pub mod laguerre;
pub mod voxels;

use std::path::Path;

pub use laguerre::Laguerre;

use crate::error::{Error, Result};
use crate::io::Table;
use crate::micro::orientation::to_bunge;
use crate::micro::quat::Quat;

/// A 3-D polycrystal: tessellation, orientations, volumes and neighbours.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Polycrystal {
    /// The tessellation (µm).
    pub tess: Laguerre,
    /// Orientation of every grain (passive sample → crystal quaternion).
    pub orientations: Vec<Quat>,
    /// Grain volumes, µm³ (voxel estimate).
    pub volumes_um3: Vec<f64>,
    /// Face-sharing neighbours of every grain.
    pub neighbours: Vec<Vec<u32>>,
}

impl Polycrystal {
    /// Check that the parts agree.
    pub fn new(tess: Laguerre, orientations: Vec<Quat>, volumes_um3: Vec<f64>, neighbours: Vec<Vec<u32>>) -> Result<Self> {
        let n = tess.len();
        if orientations.len() != n || volumes_um3.len() != n || neighbours.len() != n {
            return Err(Error::invalid("polycrystal", format!("{n} seeds but {} orientations, {} volumes, {} neighbour lists", orientations.len(), volumes_um3.len(), neighbours.len())));
        }
        Ok(Polycrystal { tess, orientations, volumes_um3, neighbours })
    }

    /// Grain containing the point `p` (µm).
    pub fn grain_at(&self, p: [f64; 3]) -> usize {
        self.tess.grain_at(p)
    }

    /// Orientation at the point `p` (µm).
    pub fn orientation_at(&self, p: [f64; 3]) -> Quat {
        self.orientations[self.grain_at(p)]
    }

    /// Save as JSON (atomically).
    pub fn save(&self, path: &Path) -> Result<()> {
        crate::io::write_json(path, self)
    }

    /// Load from JSON written by [`Polycrystal::save`].
    pub fn load(path: &Path) -> Result<Self> {
        let mut pc: Polycrystal = crate::io::read_json(path)?;
        let t = Laguerre::new(pc.tess.box_um, pc.tess.periodic, pc.tess.seeds.clone(), pc.tess.weights.clone())
            .map_err(|e| Error::input(path, None, Some("tess"), e.to_string()))?;
        pc.tess = t;
        Polycrystal::new(pc.tess, pc.orientations, pc.volumes_um3, pc.neighbours).map_err(|e| Error::input(path, None, None, e.to_string()))
    }

    /// The grain table.
    pub fn table(&self) -> Table {
        let n = self.tess.len();
        let col = |f: &dyn Fn(usize) -> f64| (0..n).map(f).collect::<Vec<f64>>();
        let e: Vec<[f64; 3]> = self.orientations.iter().map(|q| to_bunge(q).map(f64::to_degrees)).collect();
        Table::new()
            .i64("id", (0..n as i64).collect())
            .f64("seed_x_um", col(&|i| self.tess.seeds[i][0]))
            .f64("seed_y_um", col(&|i| self.tess.seeds[i][1]))
            .f64("seed_z_um", col(&|i| self.tess.seeds[i][2]))
            .f64("weight_um2", col(&|i| self.tess.weights[i]))
            .f64("q_w", col(&|i| self.orientations[i].w))
            .f64("q_x", col(&|i| self.orientations[i].x))
            .f64("q_y", col(&|i| self.orientations[i].y))
            .f64("q_z", col(&|i| self.orientations[i].z))
            .f64("phi1_deg", col(&|i| e[i][0]))
            .f64("Phi_deg", col(&|i| e[i][1]))
            .f64("phi2_deg", col(&|i| e[i][2]))
            .f64("volume_um3", col(&|i| self.volumes_um3[i]))
            .f64("esd_um", col(&|i| (6.0 * self.volumes_um3[i] / std::f64::consts::PI).cbrt()))
            .str(
                "neighbours",
                self.neighbours.iter().map(|v| v.iter().map(|j| j.to_string()).collect::<Vec<_>>().join(";")).collect(),
            )
    }
}
