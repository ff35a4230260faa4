//! The dog-bone tensile specimen (seed §2.2.6.2, Eq. 63–64, Figure 59).
//!
//! A bonded box assembly ([`Assembly::generate`], §2.2.4.2) of side `W × W × H` is
//! carved: an element is kept when its centre, relative to the box centre and in units
//! of the mean diameter d̄, lies in the gauge cylinder or in one of the two
//! hyperboloid shoulders,
//!
//! ```text
//!     gauge      |z| ≤ L_g/2:   x² + y² ≤ a²                                  (Eq. 64)
//!     shoulders  |z| > L_g/2:   x² + y² ≤ a²·(1 + (z′/c)²),  z′ = |z| − L_g/2   (Eq. 63)
//! ```
//!
//! so the section widens from the gauge radius `a` to the grip-face radius `R_e` at the
//! ends, `c = s/√((R_e/a)² − 1)` with `s = (H − L_g)/2` the shoulder length. The
//! grips are the elements within one diameter of the two end faces, their axial
//! velocity prescribed and their lateral motion free (§2.2.6.3); elements left without
//! a bond by the carving are removed.
//!
//! **Reading of the seed.** Table 11 gives H = 50 d̄, R_cyl = 12.5 d̄ and 15,512
//! elements at Φ = 0.60; Eq. 64 writes the gauge radius as R_cyl/2 and Eq. 63's
//! constant as c = 2 (in units of that radius). Those cannot all hold: at Φ = 0.60 a
//! body 50 d̄ high whose gauge radius is 6.25 d̄ and whose end faces fit the
//! 2R_cyl-wide box holds at most ≈ 14,000 elements even with no gauge length at all.
//! We keep what the figure and the table fix — the height, circular grip faces of
//! radius R_cyl = W/2 (the box's half-width), hyperboloid shoulders, the element
//! count — and take a 20 d̄ gauge length with 15 d̄ shoulders (Figure 59's
//! proportions); the gauge radius then follows from the volume the element count
//! needs: a = 8.33 d̄ (0.67 R_cyl) for 15,512 elements. A specimen of another size
//! ([`DogBoneShape::for_elements`]) is this shape scaled by `(N/15,512)^{1/3}`, as the
//! seed's Table 16 assemblies are.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::dem::assembly::{Assembly, AssemblyParams, GenerationReport};
use crate::dem::laws::BondMaterial;
use crate::dem::{Bonds, SimParams, Simulation};
use crate::error::{Error, Result};

/// Element count of the seed's specimen (Tables 11 and 13).
pub const SEED_ELEMENTS: usize = 15_512;

/// The dog-bone's shape, lengths in units of the mean element diameter d̄.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DogBoneShape {
    /// Height H.
    pub height: f64,
    /// Side W of the box it is carved from.
    pub width: f64,
    /// Radius R_e of the grip faces.
    pub end_radius: f64,
    /// Gauge length L_g.
    pub gauge_length: f64,
    /// Gauge radius a.
    pub gauge_radius: f64,
}

impl DogBoneShape {
    /// The seed's shape (module docs) scaled to hold about `n` elements of mean volume
    /// `v̄ = (π/6)·(1 + w²/4)·d̄³` (radii uniform over `R̄(1 ± w/2)`) at void fraction φ.
    pub fn for_elements(n: usize, void_fraction: f64, radius_width_rel: f64) -> Result<Self> {
        if n < 50 {
            return Err(Error::invalid("dog-bone elements", format!("{n}: need at least 50 elements")));
        }
        let v_el = std::f64::consts::PI / 6.0 * (1.0 + radius_width_rel * radius_width_rel / 4.0);
        let (h, re, lg) = (50.0, 12.5, 20.0);
        let s = 0.5 * (h - lg);
        // V/π = a²·L_g + 2s(2a² + R_e²)/3 (gauge + two hyperboloid frusta).
        let v = SEED_ELEMENTS as f64 * v_el / (1.0 - void_fraction) / std::f64::consts::PI;
        let a2 = (v - 2.0 * s * re * re / 3.0) / (lg + 4.0 * s / 3.0);
        if !(a2 > 0.0 && a2 < re * re) {
            return Err(Error::invalid("dog-bone shape", format!("void fraction {void_fraction} leaves no gauge radius below the grip radius")));
        }
        let k = (n as f64 / SEED_ELEMENTS as f64).cbrt();
        Ok(DogBoneShape { height: k * h, width: k * 2.0 * re, end_radius: k * re, gauge_length: k * lg, gauge_radius: k * a2.sqrt() })
    }

    /// Shoulder length s = (H − L_g)/2.
    pub fn shoulder(&self) -> f64 {
        0.5 * (self.height - self.gauge_length)
    }

    /// The hyperboloid constant c (Eq. 63).
    pub fn c(&self) -> f64 {
        self.shoulder() / ((self.end_radius / self.gauge_radius).powi(2) - 1.0).sqrt()
    }

    /// Squared radius of the section at height `z` from the centre.
    pub fn radius2_at(&self, z: f64) -> f64 {
        let zp = z.abs() - 0.5 * self.gauge_length;
        let a2 = self.gauge_radius * self.gauge_radius;
        if zp <= 0.0 {
            a2
        } else {
            a2 * (1.0 + (zp / self.c()).powi(2))
        }
    }

    /// Whether the point `(x, y, z)` (from the centre, in d̄) is inside.
    pub fn contains(&self, p: &Vector3<f64>) -> bool {
        p.z.abs() <= 0.5 * self.height && p.x * p.x + p.y * p.y <= self.radius2_at(p.z)
    }

    /// Volume, d̄³.
    pub fn volume(&self) -> f64 {
        let (a, re, s) = (self.gauge_radius, self.end_radius, self.shoulder());
        std::f64::consts::PI * (a * a * self.gauge_length + 2.0 * s * (2.0 * a * a + re * re) / 3.0)
    }

    fn check(&self) -> Result<()> {
        let ok = self.height > 0.0
            && self.gauge_length > 0.0
            && self.gauge_length < self.height
            && self.gauge_radius > 0.0
            && self.end_radius > self.gauge_radius
            && 2.0 * self.end_radius <= self.width * (1.0 + 1e-12);
        if ok {
            Ok(())
        } else {
            Err(Error::invalid("dog-bone shape", format!("{self:?}: need 0 < L_g < H, 0 < a < R_e ≤ W/2")))
        }
    }
}

/// What the specimen is made of and how it is carved.
#[derive(Debug, Clone, PartialEq)]
pub struct SpecimenParams {
    /// Elements wanted in the carved specimen (about; the packing is random).
    pub elements: usize,
    /// Mean element radius R̄, m.
    pub mean_radius_m: f64,
    /// Element density, kg/m³.
    pub density_kg_m3: f64,
    /// Void fraction of the packing (1 − Φ).
    pub void_fraction: f64,
    /// Bonding gap of the assembly, in R̄ (Eq. 8; sets the coordination).
    pub bond_gap_rel: f64,
    /// The bond material.
    pub material: BondMaterial,
    /// Local damping of the run.
    pub local_damping: f64,
    /// Thickness of the grip layers, in d̄.
    pub grip_thickness: f64,
}

/// A carved, bonded dog-bone.
#[derive(Debug, Clone)]
pub struct Specimen {
    /// The simulation (elements renumbered 0..n, ids too).
    pub sim: Simulation,
    /// Shape, d̄ units.
    pub shape: DogBoneShape,
    /// Mean element diameter d̄, m.
    pub dbar: f64,
    /// Box centre (the specimen's centre), m.
    pub centre: Vector3<f64>,
    /// Bottom grip elements.
    pub bottom: Vec<u32>,
    /// Top grip elements.
    pub top: Vec<u32>,
    /// Elements whose centres were in the gauge section at the start.
    pub gauge: Vec<u32>,
    /// Elements of the box assembly before carving.
    pub box_elements: usize,
    /// The box's generation report.
    pub box_report: GenerationReport,
    /// Grains of a polycrystal, when its bonds were given grain materials
    /// ([`crate::dem::grains::assign`]): bonds formed in the run get their grains' material
    /// and failures are counted by site.
    pub grains: Option<crate::dem::grains::GrainMaterials>,
    /// Coordination 2·bonds/elements of the carved specimen.
    pub coordination: f64,
}

impl Specimen {
    /// Generate the box, bond it, carve the dog-bone (module docs).
    pub fn generate(p: &SpecimenParams, seed: u64, progress: impl FnMut(f64)) -> Result<Specimen> {
        let shape = DogBoneShape::for_elements(p.elements, p.void_fraction, 1.0 / 6.0)?;
        shape.check()?;
        let v_el = std::f64::consts::PI / 6.0 * (1.0 + 1.0 / 144.0);
        let n_box = (shape.width * shape.width * shape.height * (1.0 - p.void_fraction) / v_el).round() as usize;
        let ap = AssemblyParams {
            elements: n_box,
            mean_radius_m: p.mean_radius_m,
            void_fraction: p.void_fraction,
            aspect: [shape.width, shape.width, shape.height],
            density_kg_m3: p.density_kg_m3,
            gap_max_rel: p.bond_gap_rel,
            ..AssemblyParams::default()
        };
        let asm = Assembly::generate(&ap, seed, progress)?;
        Self::carve(asm, shape, p)
    }

    /// Carve `asm` (a bonded box) to `shape` and give its bonds `p.material`.
    pub fn carve(asm: Assembly, shape: DogBoneShape, p: &SpecimenParams) -> Result<Specimen> {
        shape.check()?;
        let dbar = 2.0 * p.mean_radius_m;
        let centre = asm.centre();
        let src = &asm.sim;
        let inside: Vec<bool> = src.elements.x.iter().map(|x| shape.contains(&((x - centre) / dbar))).collect();
        // Drop elements whose bonds all left with the carving (two passes: degree in the kept set).
        let mut deg = vec![0u32; inside.len()];
        for k in 0..src.bonds.len() {
            let (i, j) = (src.bonds.i[k] as usize, src.bonds.j[k] as usize);
            if inside[i] && inside[j] {
                deg[i] += 1;
                deg[j] += 1;
            }
        }
        let keep: Vec<u32> = (0..inside.len() as u32).filter(|&k| inside[k as usize] && deg[k as usize] > 0).collect();
        if keep.len() < 50 {
            return Err(Error::invalid("dog-bone", format!("only {} elements left after carving", keep.len())));
        }
        let mut idx = vec![u32::MAX; inside.len()];
        for (n, &o) in keep.iter().enumerate() {
            idx[o as usize] = n as u32;
        }
        let mut el = src.elements.clone();
        el.permute(&keep);
        el.id = (0..el.len() as u32).collect();
        el.v.iter_mut().for_each(|v| *v = Vector3::zeros());
        el.w.iter_mut().for_each(|w| *w = Vector3::zeros());
        let pairs: Vec<(u32, u32)> = (0..src.bonds.len())
            .filter_map(|k| {
                let (a, b) = (idx[src.bonds.i[k] as usize], idx[src.bonds.j[k] as usize]);
                (a != u32::MAX && b != u32::MAX).then_some((a, b))
            })
            .collect();
        let bonds = Bonds::with_material(&el, &pairs, p.material.clone())?;
        let zs: Vec<f64> = el.x.iter().map(|x| x.z).collect();
        let (zlo, zhi) = zs.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &z| (a.min(z), b.max(z)));
        let t = p.grip_thickness * dbar;
        let bottom: Vec<u32> = (0..el.len() as u32).filter(|&k| zs[k as usize] <= zlo + t).collect();
        let top: Vec<u32> = (0..el.len() as u32).filter(|&k| zs[k as usize] >= zhi - t).collect();
        let gauge: Vec<u32> =
            (0..el.len() as u32).filter(|&k| ((zs[k as usize] - centre.z) / dbar).abs() <= 0.5 * shape.gauge_length).collect();
        let coordination = 2.0 * bonds.len() as f64 / el.len() as f64;
        let mut sim = Simulation::new(el, bonds, SimParams { local_damping: p.local_damping, ..SimParams::default() });
        sim.centre = centre;
        sim.reference_volume = shape.volume() * dbar.powi(3);
        Ok(Specimen {
            sim,
            shape,
            dbar,
            centre,
            bottom,
            top,
            gauge,
            box_elements: asm.report.elements,
            box_report: asm.report,
            coordination,
            grains: None,
        })
    }

    /// Initial gauge cross-section π a², m².
    pub fn gauge_area(&self) -> f64 {
        std::f64::consts::PI * (self.shape.gauge_radius * self.dbar).powi(2)
    }

    /// Mean z of the top grip minus that of the bottom grip, m.
    pub fn grip_separation(&self, sim: &Simulation) -> f64 {
        let mz = |g: &[u32]| g.iter().map(|&k| sim.elements.x[k as usize].z).sum::<f64>() / g.len() as f64;
        mz(&self.top) - mz(&self.bottom)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The seed's size gives the seed's element count by the shape's volume, and the
    /// shape meets Eq. 63–64: gauge radius on the gauge, R_e at the faces.
    #[test]
    fn table11_shape_volume_and_faces() {
        let s = DogBoneShape::for_elements(SEED_ELEMENTS, 0.4, 1.0 / 6.0).unwrap();
        assert!((s.gauge_radius - 8.33).abs() < 0.01, "a = {}", s.gauge_radius);
        let v_el = std::f64::consts::PI / 6.0 * (1.0 + 1.0 / 144.0);
        let n = s.volume() * 0.6 / v_el;
        assert!((n - SEED_ELEMENTS as f64).abs() < 1.0, "{n}");
        assert!((s.radius2_at(0.5 * s.height).sqrt() - 12.5).abs() < 1e-12);
        assert!((s.radius2_at(0.3 * s.gauge_length) - s.gauge_radius.powi(2)).abs() < 1e-12);
        // Volume by slices against the closed form.
        let m = 20000;
        let dz = s.height / m as f64;
        let v: f64 = (0..m).map(|k| std::f64::consts::PI * s.radius2_at(-0.5 * s.height + (k as f64 + 0.5) * dz) * dz).sum();
        assert!((v - s.volume()).abs() < 1e-6 * s.volume());
        let half = DogBoneShape::for_elements(SEED_ELEMENTS / 8, 0.4, 1.0 / 6.0).unwrap();
        assert!((half.height - 25.0).abs() < 1e-3);
    }
}
