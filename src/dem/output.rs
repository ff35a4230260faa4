//! Outputs: time series (CSV + Parquet), VTK `.vtu` snapshots for ParaView, LAMMPS
//! dump files for OVITO and LAMMPS data files with the bond list (so that the same
//! assembly can be run with LAMMPS `bond_style bpm/rotational`).
//!
//! Every file is written atomically ([`crate::io::atomic_write`]). Units are SI
//! (m, m/s, N, Pa, J), stated in column and array names.

use std::fmt::Write as _;
use std::path::Path;

use nalgebra::{Matrix3, Vector3};

use super::sim::Simulation;
use crate::error::Result;
use crate::io::{atomic_write, write_table, Table};

/// A time series of a run: one row per record.
#[derive(Debug, Clone, Default)]
pub struct Series {
    /// Time, s.
    pub time_s: Vec<f64>,
    /// Strain (6 Voigt components xx, yy, zz, yz, xz, xy), per row.
    pub strain: Vec<[f64; 6]>,
    /// Stress (Voigt), Pa.
    pub stress_pa: Vec<[f64; 6]>,
    /// Kinetic energy, J.
    pub kinetic_j: Vec<f64>,
    /// Bond elastic energy, J.
    pub bond_energy_j: Vec<f64>,
    /// Active bonds.
    pub bonds_active: Vec<i64>,
    /// Broken bonds (since the start).
    pub bonds_broken: Vec<i64>,
}

/// Voigt components (xx, yy, zz, yz, xz, xy) of a symmetric tensor.
pub fn voigt(m: &Matrix3<f64>) -> [f64; 6] {
    [m[(0, 0)], m[(1, 1)], m[(2, 2)], m[(1, 2)], m[(0, 2)], m[(0, 1)]]
}

impl Series {
    /// Record the state of `sim` with the given strain and stress tensors.
    pub fn record(&mut self, sim: &Simulation, strain: &Matrix3<f64>, stress: &Matrix3<f64>, broken: usize) {
        self.time_s.push(sim.time());
        self.strain.push(voigt(strain));
        self.stress_pa.push(voigt(stress));
        self.kinetic_j.push(sim.kinetic_energy());
        self.bond_energy_j.push(sim.bond_energy());
        self.bonds_active.push(sim.bonds.len() as i64);
        self.bonds_broken.push(broken as i64);
    }

    /// As a table (columns with units).
    pub fn table(&self) -> Table {
        let names = ["xx", "yy", "zz", "yz", "xz", "xy"];
        let mut t = Table::new().f64("time_s", self.time_s.clone());
        for (c, n) in names.iter().enumerate() {
            t = t.f64(&format!("strain_{n}"), self.strain.iter().map(|r| r[c]).collect());
        }
        for (c, n) in names.iter().enumerate() {
            t = t.f64(&format!("stress_{n}_Pa"), self.stress_pa.iter().map(|r| r[c]).collect());
        }
        t.f64("kinetic_J", self.kinetic_j.clone())
            .f64("bond_energy_J", self.bond_energy_j.clone())
            .i64("bonds_active", self.bonds_active.clone())
            .i64("bonds_broken", self.bonds_broken.clone())
    }

    /// Write `<stem>.csv` and `<stem>.parquet`.
    pub fn write(&self, stem: &Path) -> Result<()> {
        write_table(stem, &self.table())
    }
}

/// VTK XML unstructured grid (ASCII): one vertex cell per element (point data: radius,
/// velocity, id) and one line cell per bond (cell data: normal force, σ̄, τ̄).
pub fn write_vtu(path: &Path, sim: &Simulation) -> Result<()> {
    write_vtu_with(path, sim, &[], &[])
}

/// [`write_vtu`] with extra per-element fields `(name, components, values)` (values
/// element-major) and per-bond fields `(name, values)` (elements get 0 there).
pub fn write_vtu_with(path: &Path, sim: &Simulation, point: &[(String, usize, Vec<f64>)], bond: &[(String, Vec<f64>)]) -> Result<()> {
    let e = &sim.elements;
    for (name, c, v) in point {
        if v.len() != c * e.len() {
            return Err(crate::error::Error::invalid("VTU field", format!("{name}: {} values for {} elements × {c}", v.len(), e.len())));
        }
    }
    for (name, v) in bond {
        if v.len() != sim.bonds.len() {
            return Err(crate::error::Error::invalid("VTU field", format!("{name}: {} values for {} bonds", v.len(), sim.bonds.len())));
        }
    }
    let b = &sim.bonds;
    let (n, nb) = (e.len(), b.len());
    let mut s = String::with_capacity(200 * (n + nb));
    s.push_str("<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"0.1\" byte_order=\"LittleEndian\">\n<UnstructuredGrid>\n");
    let _ = writeln!(s, "<Piece NumberOfPoints=\"{n}\" NumberOfCells=\"{}\">", n + nb);
    s.push_str("<Points>\n<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n");
    for x in &e.x {
        let _ = writeln!(s, "{:e} {:e} {:e}", x.x, x.y, x.z);
    }
    s.push_str("</DataArray>\n</Points>\n<PointData Scalars=\"radius_m\">\n");
    s.push_str("<DataArray type=\"Float64\" Name=\"radius_m\" format=\"ascii\">\n");
    for r in &e.radius {
        let _ = writeln!(s, "{r:e}");
    }
    s.push_str("</DataArray>\n<DataArray type=\"Float64\" Name=\"velocity_m_s\" NumberOfComponents=\"3\" format=\"ascii\">\n");
    for v in &e.v {
        let _ = writeln!(s, "{:e} {:e} {:e}", v.x, v.y, v.z);
    }
    s.push_str("</DataArray>\n<DataArray type=\"Int64\" Name=\"id\" format=\"ascii\">\n");
    for id in &e.id {
        let _ = writeln!(s, "{id}");
    }
    s.push_str("</DataArray>\n");
    for (name, c, v) in point {
        let _ = writeln!(s, "<DataArray type=\"Float64\" Name=\"{name}\" NumberOfComponents=\"{c}\" format=\"ascii\">");
        for row in v.chunks(*c) {
            let _ = writeln!(s, "{}", row.iter().map(|x| format!("{x:e}")).collect::<Vec<_>>().join(" "));
        }
        s.push_str("</DataArray>\n");
    }
    s.push_str("</PointData>\n<CellData>\n");
    let mut fnn = Vec::with_capacity(nb);
    let mut sig = Vec::with_capacity(nb);
    let mut tau = Vec::with_capacity(nb);
    for k in 0..nb {
        let (f, _, _, _) = b.components(e, k);
        let (sg, ta) = b.stresses(e, k);
        fnn.push(f);
        sig.push(sg);
        tau.push(ta);
    }
    for (name, v) in [("bond_normal_force_N", &fnn), ("bond_sigma_Pa", &sig), ("bond_tau_Pa", &tau)] {
        let _ = writeln!(s, "<DataArray type=\"Float64\" Name=\"{name}\" format=\"ascii\">");
        for _ in 0..n {
            s.push_str("0\n");
        }
        for x in v.iter() {
            let _ = writeln!(s, "{x:e}");
        }
        s.push_str("</DataArray>\n");
    }
    // Per-bond state for ParaView: 0 intact, 1 re-formed after a tension failure,
    // 2 re-formed after a shear failure (both: the last bits win), 3 formed in the run,
    // 4 broken for good (dead); and the raw history bits (`bonds::history`).
    s.push_str("<DataArray type=\"Int32\" Name=\"bond_state\" format=\"ascii\">\n");
    for _ in 0..n {
        s.push_str("-1\n");
    }
    for k in 0..nb {
        let _ = writeln!(s, "{}", bond_state_code(b, k));
    }
    s.push_str("</DataArray>\n<DataArray type=\"Int32\" Name=\"bond_history\" format=\"ascii\">\n");
    for _ in 0..n {
        s.push_str("0\n");
    }
    for k in 0..nb {
        let _ = writeln!(s, "{}", b.history[k]);
    }
    s.push_str("</DataArray>\n");
    for (name, v) in bond {
        let _ = writeln!(s, "<DataArray type=\"Float64\" Name=\"{name}\" format=\"ascii\">");
        for _ in 0..n {
            s.push_str("0\n");
        }
        for x in v {
            let _ = writeln!(s, "{x:e}");
        }
        s.push_str("</DataArray>\n");
    }
    s.push_str("</CellData>\n<Cells>\n<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n");
    for k in 0..n {
        let _ = writeln!(s, "{k}");
    }
    for k in 0..nb {
        let _ = writeln!(s, "{} {}", b.i[k], b.j[k]);
    }
    s.push_str("</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n");
    for k in 0..n {
        let _ = writeln!(s, "{}", k + 1);
    }
    for k in 0..nb {
        let _ = writeln!(s, "{}", n + 2 * (k + 1));
    }
    s.push_str("</DataArray>\n<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n");
    for _ in 0..n {
        s.push_str("1\n");
    }
    for _ in 0..nb {
        s.push_str("3\n");
    }
    s.push_str("</DataArray>\n</Cells>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n");
    atomic_write(path, s.as_bytes())
}

/// The `bond_state` code of bond `k` in [`write_vtu`].
pub fn bond_state_code(b: &crate::dem::Bonds, k: usize) -> i32 {
    use crate::dem::bonds::history as h;
    let hist = b.history[k];
    if !b.is_alive(k) {
        4
    } else if hist & h::SHEAR != 0 {
        2
    } else if hist & h::TENSION != 0 {
        1
    } else if hist & h::FORMED != 0 {
        3
    } else {
        0
    }
}

/// LAMMPS text dump (`id type x y z radius vx vy vz`, SI), readable by OVITO.
pub fn write_lammps_dump(path: &Path, sim: &Simulation, lo: Vector3<f64>, hi: Vector3<f64>) -> Result<()> {
    let e = &sim.elements;
    let mut s = String::with_capacity(120 * e.len());
    let _ = writeln!(s, "ITEM: TIMESTEP\n{}\nITEM: NUMBER OF ATOMS\n{}\nITEM: BOX BOUNDS ff ff ff", sim.steps(), e.len());
    for a in 0..3 {
        let _ = writeln!(s, "{:e} {:e}", lo[a], hi[a]);
    }
    s.push_str("ITEM: ATOMS id type x y z radius vx vy vz\n");
    for k in 0..e.len() {
        let (x, v) = (e.x[k], e.v[k]);
        let _ = writeln!(s, "{} 1 {:e} {:e} {:e} {:e} {:e} {:e} {:e}", e.id[k] + 1, x.x, x.y, x.z, e.radius[k], v.x, v.y, v.z);
    }
    atomic_write(path, s.as_bytes())
}

/// LAMMPS data file, `atom_style bpm/sphere` (columns `atom-ID molecule-ID atom-type
/// diameter density x y z`, SI units: `units si`), with the bond list (one bond type);
/// atom ids are the elements' original ids + 1 ([`crate::dem::Elements::id`]).
pub fn write_lammps_data(path: &Path, sim: &Simulation, lo: Vector3<f64>, hi: Vector3<f64>) -> Result<()> {
    write_lammps_data_typed(path, sim, lo, hi, 1, |_| 1)
}

/// [`write_lammps_data`] with `types` bond types, bond `k` of type `bond_type(k)`
/// (1-based); values written to full precision.
pub fn write_lammps_data_typed(
    path: &Path,
    sim: &Simulation,
    lo: Vector3<f64>,
    hi: Vector3<f64>,
    types: usize,
    bond_type: impl Fn(usize) -> usize,
) -> Result<()> {
    let e = &sim.elements;
    let b = &sim.bonds;
    let mut s = String::with_capacity(100 * (e.len() + b.len()));
    let mut deg = vec![0u32; e.len()];
    for k in 0..b.len() {
        deg[b.i[k] as usize] += 1;
        deg[b.j[k] as usize] += 1;
    }
    let maxdeg = deg.iter().cloned().max().unwrap_or(0);
    let pad = 0.01 * (hi - lo).max();
    let _ = writeln!(s, "matpipe bonded assembly (atom_style bpm/sphere, units si)\n");
    let _ = writeln!(s, "{} atoms\n{} bonds\n1 atom types\n{} bond types\n{} extra bond per atom\n", e.len(), b.len(), types.max(1), maxdeg);
    for (a, n) in ["x", "y", "z"].iter().enumerate() {
        let _ = writeln!(s, "{:e} {:e} {n}lo {n}hi", lo[a] - pad, hi[a] + pad);
    }
    s.push_str("\nAtoms # bpm/sphere\n\n");
    let dens = e.density * e.mass_scale;
    for k in 0..e.len() {
        let x = e.x[k];
        let _ = writeln!(s, "{} 1 1 {:.17e} {:.17e} {:.17e} {:.17e} {:.17e}", e.id[k] + 1, 2.0 * e.radius[k], dens, x.x, x.y, x.z);
    }
    s.push_str("\nBonds\n\n");
    for k in 0..b.len() {
        let _ = writeln!(s, "{} {} {} {}", k + 1, bond_type(k), e.id[b.i[k] as usize] + 1, e.id[b.j[k] as usize] + 1);
    }
    atomic_write(path, s.as_bytes())
}
