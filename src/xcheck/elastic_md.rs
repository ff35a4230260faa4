//! Elastic constants from LAMMPS: the 0 K energy–strain and stress–strain routes, and
//! finite-temperature constants from NPT equilibration followed by slow NVE deformation
//! (seed section 2.2.3.2).
//!
//! **0 K energy route** (seed Eq. 11–18): the relaxed cell is deformed by
//! F = I + ε with the hydrostatic strain ε·I (Eq. 11), the volume-conserving tetragonal
//! strain diag(ε, −ε, ε²/(1−ε²)) (Eq. 13) and the volume-conserving orthorhombic strain
//! ε(e_x e_y + e_y e_x) + ε²/(1+ε²) e_z e_z (Eq. 16, as the seed and the elastic stage write it), along each of the three ⟨100⟩ axes
//! (cyclic permutations) so that non-cubic cells (SQS) are averaged. Energies go to the
//! elastic stage's fitter: B = V₀ d²E/dV² (Eq. 12), C′ = (1/2V) dΔE/d(ε²) (Eq. 15),
//! C44 = (1/2V) dΔE/d(ε²) (Eq. 18).
//!
//! **0 K stress route**: uniaxial strains ε e_k e_k give σ_kk = C11 ε and
//! σ_ll = C12 ε (l ≠ k); shear strains ε(e_k e_l + e_l e_k) give σ_kl = 2 C44 ε. Stresses
//! come from LAMMPS's pressure tensor (σ = −P, bar → Pa), rotated back from LAMMPS's
//! restricted triclinic frame (σ = Rᵀ σ_L R).
//!
//! **Finite temperature**: per replica, NPT at (T, P = 0) then the average box; NVE from
//! a pre-strain −ε_max to +ε_max at a constant engineering rate, stress averaged by
//! the thermo output, σ against ε fitted by a line; uniaxial along axis k gives C11
//! (σ_kk) and C12 (mean of the other two), shear in the (k, l) tilt gives C44. Replica r
//! uses axis k = r mod 3, so the replicas also average over the ⟨100⟩ directions. These
//! are adiabatic constants (NVE), as in the seed.

use std::path::{Path, PathBuf};
use std::time::Duration;

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use super::cells::Cell;
use super::fits::{line, mean_se};
use super::lammps::{field, Lammps, Log};
use super::potentials::Potential;
use super::fits::es::{fit_cubic, EnergyPoint, FitOptions, StrainMode};
use crate::error::{Error, Result};

/// eV → J.
pub const EV: f64 = 1.602_176_634e-19;
/// Å³ → m³.
pub const A3: f64 = 1e-30;
/// bar → Pa.
pub const BAR: f64 = 1e5;

/// Cubic constants with standard errors, Pa.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
pub struct Cij {
    /// C11, Pa.
    pub c11: f64,
    /// C12, Pa.
    pub c12: f64,
    /// C44, Pa.
    pub c44: f64,
    /// Standard error of C11, Pa.
    pub se11: f64,
    /// Standard error of C12, Pa.
    pub se12: f64,
    /// Standard error of C44, Pa.
    pub se44: f64,
}

impl Cij {
    /// Values as an array [C11, C12, C44].
    pub fn values(&self) -> [f64; 3] {
        [self.c11, self.c12, self.c44]
    }
    /// Errors as an array.
    pub fn errors(&self) -> [f64; 3] {
        [self.se11, self.se12, self.se44]
    }
}

/// What a LAMMPS job needs: the executable, the potential and its files, a folder.
pub struct Job<'a> {
    /// LAMMPS.
    pub lmp: &'a Lammps,
    /// Potential.
    pub pot: &'static Potential,
    /// Its files.
    pub files: Vec<PathBuf>,
    /// Folder for decks, data files and logs.
    pub dir: PathBuf,
    /// Timeout per LAMMPS run.
    pub timeout: Duration,
}

fn header(data: &str, pair: &str) -> String {
    format!("units metal\natom_style atomic\nboundary p p p\nread_data {data}\n{pair}neighbor 1.0 bin\nneigh_modify every 1 delay 0 check yes\n")
}

impl Job<'_> {
    fn pair(&self, cell: &Cell) -> Result<String> {
        self.pot.pair_lines(&self.files, &cell.types())
    }

    /// Relax the cell at zero pressure (box and atoms); returns the relaxed cell
    /// (orthogonal box kept) and its energy per atom, eV.
    pub fn relax(&self, cell: &Cell, name: &str) -> Result<(Cell, f64)> {
        let (data, _) = cell.lammps_data(&cell.types())?;
        let df = self.dir.join(format!("{name}.data"));
        std::fs::create_dir_all(&self.dir).map_err(|e| Error::io(&self.dir, e))?;
        crate::io::atomic_write(&df, data.as_bytes())?;
        let alloy = cell.types().len() > 1;
        let mut deck = header(&df.display().to_string(), &self.pair(cell)?);
        deck.push_str("thermo_style custom step pe vol lx ly lz pxx pyy pzz\nthermo 100\n");
        deck.push_str("fix r all box/relax aniso 0.0 vmax 0.001\nminimize 1e-15 1e-12 5000 50000\nunfix r\n");
        if alloy {
            deck.push_str("minimize 1e-15 1e-12 5000 50000\nfix r all box/relax aniso 0.0 vmax 0.001\nminimize 1e-15 1e-12 5000 50000\nunfix r\n");
        }
        deck.push_str(&format!(
            "print \"MATPIPE kind=relax pe=$(pe:%.15g) n=$(atoms) lx=$(lx:%.15g) ly=$(ly:%.15g) lz=$(lz:%.15g) pxx=$(pxx:%.6g) pyy=$(pyy:%.6g) pzz=$(pzz:%.6g)\"\nwrite_data {name}.relaxed.data\n"
        ));
        let log = self.lmp.run(&self.dir, name, &deck, self.timeout)?;
        let lf = self.dir.join(format!("log.{name}"));
        let r = log.records_of("relax").last().ok_or_else(|| Error::external("lammps", format!("{}: no relax record", lf.display())))?;
        let (lx, ly, lz) = (field(r, "lx", &lf)?, field(r, "ly", &lf)?, field(r, "lz", &lf)?);
        let pe = field(r, "pe", &lf)?;
        let n = field(r, "n", &lf)?;
        let mut out = cell.clone();
        out.h = Matrix3::from_diagonal(&Vector3::new(lx, ly, lz));
        // Relaxed internal positions are small for alloys; keep the ideal sites (energy and
        // stress routes relax atoms again at each strain).
        Ok((out, pe / n))
    }

    /// Energies and stresses of `cell` under each deformation gradient in `fs`
    /// (atoms relaxed at fixed box when the cell is an alloy). Returns, per state,
    /// (energy J, volume m³, stress tensor Pa in the cell's frame).
    pub fn strain_states(&self, cell: &Cell, fs: &[Matrix3<f64>], name: &str) -> Result<(Vec<(f64, f64, Matrix3<f64>)>, Log)> {
        std::fs::create_dir_all(&self.dir).map_err(|e| Error::io(&self.dir, e))?;
        let types = cell.types();
        let pair = self.pair(cell)?;
        let alloy = types.len() > 1;
        let mut deck = String::new();
        let mut rots = Vec::with_capacity(fs.len());
        for (i, f) in fs.iter().enumerate() {
            let (data, r) = cell.deformed(f).lammps_data(&types)?;
            let df = format!("{name}.{i:03}.data");
            crate::io::atomic_write(&self.dir.join(&df), data.as_bytes())?;
            rots.push(r);
            if i > 0 {
                deck.push_str("clear\n");
            }
            deck.push_str(&header(&df, &pair));
            deck.push_str("thermo_style custom step pe vol pxx pyy pzz pxy pxz pyz\nthermo 1000\n");
            if alloy {
                deck.push_str("minimize 0 1e-10 5000 50000\n");
            } else {
                deck.push_str("run 0\n");
            }
            deck.push_str(&format!(
                "print \"MATPIPE kind=state id={i} pe=$(pe:%.15g) vol=$(vol:%.15g) pxx=$(pxx:%.10g) pyy=$(pyy:%.10g) pzz=$(pzz:%.10g) pxy=$(pxy:%.10g) pxz=$(pxz:%.10g) pyz=$(pyz:%.10g)\"\n"
            ));
        }
        let log = self.lmp.run(&self.dir, name, &deck, self.timeout)?;
        let lf = self.dir.join(format!("log.{name}"));
        let recs: Vec<_> = log.records_of("state").collect();
        if recs.len() != fs.len() {
            return Err(Error::external("lammps", format!("{}: {} of {} strain states reported", lf.display(), recs.len(), fs.len())));
        }
        let mut out = Vec::with_capacity(fs.len());
        for (rec, r) in recs.iter().zip(&rots) {
            let g = |k: &str| field(rec, k, &lf);
            let p = Matrix3::new(g("pxx")?, g("pxy")?, g("pxz")?, g("pxy")?, g("pyy")?, g("pyz")?, g("pxz")?, g("pyz")?, g("pzz")?);
            let sigma_l = -p * BAR;
            let sigma = r.transpose() * sigma_l * r;
            out.push((g("pe")? * EV, g("vol")? * A3, sigma));
        }
        Ok((out, log))
    }
}

/// Deformation gradient of the seed's strain `mode` with magnitude `e` along ⟨100⟩
/// axis `axis` (0: as written in Eq. 11/13/16; 1, 2: cyclic permutations x→y→z).
pub fn deformation(mode: StrainMode, e: f64, axis: usize) -> Matrix3<f64> {
    let m = match mode {
        StrainMode::Volume => Matrix3::identity() * e,
        StrainMode::Tetragonal => Matrix3::from_diagonal(&Vector3::new(e, -e, e * e / (1.0 - e * e))),
        StrainMode::Orthorhombic => Matrix3::new(0.0, e, 0.0, e, 0.0, 0.0, 0.0, 0.0, e * e / (1.0 + e * e)),
    };
    Matrix3::identity() + permute(&m, axis)
}

/// Cyclic permutation x→y→z applied `k` times to a tensor.
fn permute(m: &Matrix3<f64>, k: usize) -> Matrix3<f64> {
    let mut p = Matrix3::zeros();
    for i in 0..3 {
        p[((i + k) % 3, i)] = 1.0;
    }
    p * m * p.transpose()
}

/// Options of the 0 K runs.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ZeroKOptions {
    /// Largest strain magnitude of the energy route.
    pub max_strain_energy: f64,
    /// Strain points per mode (symmetric about 0, 0 included).
    pub points: usize,
    /// Strain magnitude of the stress route.
    pub strain_stress: f64,
    /// Average over the three ⟨100⟩ axes (else axis 0 only).
    pub all_axes: bool,
}

impl Default for ZeroKOptions {
    fn default() -> Self {
        Self { max_strain_energy: 0.003, points: 9, strain_stress: 0.001, all_axes: true }
    }
}

/// Results of the 0 K runs on one cell.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ZeroK {
    /// Relaxed lattice parameter, Å (cube root of the volume per conventional cell).
    pub a0_angstrom: f64,
    /// Cohesive energy per atom, eV.
    pub e_atom_ev: f64,
    /// Energy route.
    pub energy: Cij,
    /// Bulk modulus from the energy route, Pa.
    pub bulk: f64,
    /// C′ from the energy route, Pa.
    pub cprime: f64,
    /// Stress route.
    pub stress: Cij,
    /// Energy–strain points: (mode, axis, strain, volume m³, energy J).
    pub points: Vec<(String, usize, f64, f64, f64)>,
    /// Wall time of the LAMMPS runs, s.
    pub wall_s: f64,
}

/// Both 0 K routes on `cell` (relaxed first).
pub fn zero_k(job: &Job<'_>, cell: &Cell, name: &str, o: &ZeroKOptions) -> Result<ZeroK> {
    let t0 = std::time::Instant::now();
    let (rel, e_atom) = job.relax(cell, &format!("{name}.relax"))?;
    let a0 = (rel.volume()).cbrt() / rel.n as f64;
    let axes: Vec<usize> = if o.all_axes { vec![0, 1, 2] } else { vec![0] };
    // Energy route.
    let np = o.points.max(3);
    let strains: Vec<f64> = (0..np).map(|i| o.max_strain_energy * (2.0 * i as f64 / (np - 1) as f64 - 1.0)).collect();
    let mut labels = vec![];
    let mut fs = vec![];
    for mode in [StrainMode::Volume, StrainMode::Tetragonal, StrainMode::Orthorhombic] {
        let ax: &[usize] = if mode == StrainMode::Volume { &[0] } else { &axes };
        for &a in ax {
            for &e in &strains {
                labels.push((mode, a, e));
                fs.push(deformation(mode, e, a));
            }
        }
    }
    let (states, _) = job.strain_states(&rel, &fs, &format!("{name}.energy"))?;
    let points: Vec<EnergyPoint> = labels
        .iter()
        .zip(&states)
        .map(|(&(mode, axis, strain), &(e, v, _))| EnergyPoint { mode, axis, strain, volume_m3: v, energy_j: e })
        .collect();
    let fit = fit_cubic(&points, &FitOptions { convergence: false, ..FitOptions::default() })?;
    let energy = Cij {
        c11: fit.c11.value,
        c12: fit.c12.value,
        c44: fit.c44.value,
        se11: fit.c11.stderr,
        se12: fit.c12.stderr,
        se44: fit.c44.stderr,
    };
    // Stress route.
    let s = o.strain_stress;
    let mut sfs = vec![];
    let mut slab = vec![];
    for &k in &axes {
        for e in [-s, -s / 2.0, s / 2.0, s] {
            let mut m = Matrix3::zeros();
            m[(k, k)] = e;
            sfs.push(Matrix3::identity() + m);
            slab.push((0usize, k, e));
            let l = (k + 1) % 3;
            let mut m = Matrix3::zeros();
            m[(k, l)] = e;
            m[(l, k)] = e;
            sfs.push(Matrix3::identity() + m);
            slab.push((1usize, k, e));
        }
    }
    let (sst, _) = job.strain_states(&rel, &sfs, &format!("{name}.stress"))?;
    let (mut c11s, mut c12s, mut c44s) = (vec![], vec![], vec![]);
    let mut ses = [0.0f64; 3];
    for &k in &axes {
        let l = (k + 1) % 3;
        let m = (k + 2) % 3;
        let pick = |kind: usize| -> Vec<(f64, Matrix3<f64>)> {
            slab.iter().zip(&sst).filter(|((kd, kk, _), _)| *kd == kind && *kk == k).map(|((_, _, e), st)| (*e, st.2)).collect()
        };
        let uni = pick(0);
        let x: Vec<f64> = uni.iter().map(|p| p.0).collect();
        let f11 = line(&x, &uni.iter().map(|p| p.1[(k, k)]).collect::<Vec<_>>(), "stress route C11")?;
        let f12 = line(&x, &uni.iter().map(|p| 0.5 * (p.1[(l, l)] + p.1[(m, m)])).collect::<Vec<_>>(), "stress route C12")?;
        let sh = pick(1);
        let x: Vec<f64> = sh.iter().map(|p| p.0).collect();
        let f44 = line(&x, &sh.iter().map(|p| p.1[(k, l)]).collect::<Vec<_>>(), "stress route C44")?;
        c11s.push(f11.b);
        c12s.push(f12.b);
        c44s.push(0.5 * f44.b);
        ses[0] = ses[0].max(f11.se_b);
        ses[1] = ses[1].max(f12.se_b);
        ses[2] = ses[2].max(0.5 * f44.se_b);
    }
    let comb = |v: &[f64], s: f64| {
        let (m, se) = mean_se(v);
        (m, (se * se + s * s).sqrt())
    };
    let (c11, se11) = comb(&c11s, ses[0]);
    let (c12, se12) = comb(&c12s, ses[1]);
    let (c44, se44) = comb(&c44s, ses[2]);
    let stress = Cij { c11, c12, c44, se11, se12, se44 };
    for (n, v) in [("C11", c11), ("C12", c12), ("C44", c44)] {
        crate::error::ensure_finite("0 K stress route", n, v)?;
    }
    let pts = points
        .iter()
        .map(|p| (format!("{:?}", p.mode), p.axis, p.strain, p.volume_m3, p.energy_j))
        .collect();
    Ok(ZeroK {
        a0_angstrom: a0,
        e_atom_ev: e_atom,
        energy,
        bulk: fit.b.value,
        cprime: fit.cprime.value,
        stress,
        points: pts,
        wall_s: t0.elapsed().as_secs_f64(),
    })
}

/// Options of the finite-temperature runs.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct MdOptions {
    /// Time step, ps.
    pub dt_ps: f64,
    /// NPT equilibration steps.
    pub equil_steps: u64,
    /// Steps of each deformation (from −ε_max to +ε_max).
    pub deform_steps: u64,
    /// Largest strain ε_max.
    pub max_strain: f64,
    /// Thermo output interval (stress samples), steps.
    pub sample_every: u64,
}

impl Default for MdOptions {
    fn default() -> Self {
        Self { dt_ps: 0.002, equil_steps: 2000, deform_steps: 4000, max_strain: 0.015, sample_every: 10 }
    }
}

impl MdOptions {
    /// Engineering strain rate, 1/s.
    pub fn rate_per_s(&self) -> f64 {
        2.0 * self.max_strain / (self.deform_steps as f64 * self.dt_ps * 1e-12)
    }
    /// MD steps per replica.
    pub fn steps(&self) -> u64 {
        self.equil_steps + 2 * (self.deform_steps + 200)
    }
}

/// One finite-temperature replica.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Replica {
    /// Temperature, K.
    pub t_k: f64,
    /// Replica index (its ⟨100⟩ axis is index mod 3).
    pub index: usize,
    /// Constants (errors: line-fit standard errors), Pa.
    pub c: Cij,
    /// Mean temperature during the deformation, K.
    pub t_mean_k: f64,
    /// Lattice parameter of the NPT-averaged box, Å: (V / n_cells)^(1/3), n_cells = atoms / 4.
    pub a_npt_angstrom: f64,
    /// Wall time, s.
    pub wall_s: f64,
}

const AX: [&str; 3] = ["x", "y", "z"];

/// The tilt (LAMMPS name, strain denominator, pressure component) for axis k:
/// xy: γ = xy/ly; yz: γ = yz/lz; xz: γ = xz/lz.
fn tilt(k: usize) -> (&'static str, &'static str, &'static str) {
    match k {
        0 => ("xy", "ly", "pxy"),
        1 => ("yz", "lz", "pyz"),
        _ => ("xz", "lz", "pxz"),
    }
}

/// One replica at temperature `t_k` on the relaxed cell `cell`.
pub fn replica(job: &Job<'_>, cell: &Cell, t_k: f64, index: usize, seed: u64, o: &MdOptions, name: &str) -> Result<Replica> {
    if !(t_k > 0.0 && t_k < 5000.0) {
        return Err(Error::invalid("temperature", format!("{t_k} K: expected 0 < T < 5000 K")));
    }
    let t0 = std::time::Instant::now();
    std::fs::create_dir_all(&job.dir).map_err(|e| Error::io(&job.dir, e))?;
    let types = cell.types();
    let pair = job.pair(cell)?;
    let (data, _) = cell.lammps_data(&types)?;
    let df = format!("{name}.data");
    crate::io::atomic_write(&job.dir.join(&df), data.as_bytes())?;
    let k = index % 3;
    let ax = AX[k];
    let (tl, den, pt) = tilt(k);
    let rate_ps = o.rate_per_s() * 1e-12;
    let vseed = (seed % 900_000_000) + 1;
    let em = o.max_strain;
    let mut d = header(&df, &pair);
    d.push_str(&format!(
        "timestep {dt}\nvelocity all create {t2} {vseed} mom yes rot yes dist gaussian\n\
         fix npt all npt temp {t} {t} $(100*dt) aniso 0.0 0.0 $(1000*dt)\n\
         thermo_style custom step temp pe press lx ly lz\nthermo 100\nrun {half}\n\
         variable vlx equal lx\nvariable vly equal ly\nvariable vlz equal lz\n\
         fix av all ave/time 1 {half} {half} v_vlx v_vly v_vlz\nrun {half}\n\
         variable L0x equal f_av[1]\nvariable L0y equal f_av[2]\nvariable L0z equal f_av[3]\n\
         print \"MATPIPE kind=box lx=$(v_L0x:%.12g) ly=$(v_L0y:%.12g) lz=$(v_L0z:%.12g)\"\n\
         change_box all x final 0 ${{L0x}} y final 0 ${{L0y}} z final 0 ${{L0z}} remap units box\n\
         unfix av\nunfix npt\nfix e all nve\nrun 200\nwrite_restart {name}.eq.restart\n",
        dt = o.dt_ps,
        t = t_k,
        t2 = 2.0 * t_k,
        half = (o.equil_steps / 2).max(1),
    ));
    // Uniaxial along `ax`, from −ε_max to +ε_max.
    d.push_str(&format!(
        "clear\nread_restart {name}.eq.restart\n{pair}timestep {dt}\nneighbor 1.0 bin\n\
         change_box all {ax} scale {s0} remap units box\nfix e all nve\nrun 200\nreset_timestep 0\n\
         fix d all deform 1 {ax} erate {rate} remap x units box\n\
         thermo_style custom step temp l{ax} pxx pyy pzz\nthermo {every}\nrun {n}\n",
        dt = o.dt_ps,
        s0 = 1.0 - em,
        rate = rate_ps / (1.0 - em),
        every = o.sample_every,
        n = o.deform_steps,
    ));
    // Shear in the (k, k+1) tilt from −γ_max/… : γ engineering = 2ε; range ±2ε_max/2 = ±ε_max.
    d.push_str(&format!(
        "clear\nread_restart {name}.eq.restart\n{pair}timestep {dt}\nneighbor 1.0 bin\n\
         change_box all triclinic\nchange_box all {tl} final $(-{em}*{den}) remap units box\nfix e all nve\nrun 200\nreset_timestep 0\n\
         fix d all deform 1 {tl} erate {rate} remap x units box\n\
         thermo_style custom step temp {tl} {den} {pt}\nthermo {every}\nrun {n}\n",
        dt = o.dt_ps,
        rate = rate_ps,
        every = o.sample_every,
        n = o.deform_steps,
    ));
    let log = job.lmp.run(&job.dir, name, &d, job.timeout)?;
    let lf = job.dir.join(format!("log.{name}"));
    let c = parse_replica(&log, k, &lf)?;
    let tm = log.thermo.iter().rev().take(2).filter_map(|b| b.column("Temp")).flatten().collect::<Vec<_>>();
    let t_mean_k = mean_se(&tm).0;
    let a_npt_angstrom = npt_lattice_parameter(&log, cell.len(), &lf)?;
    Ok(Replica { t_k, index, c, t_mean_k, a_npt_angstrom, wall_s: t0.elapsed().as_secs_f64() })
}

/// Lattice parameter of the NPT-averaged box (the `MATPIPE kind=box` record), Å:
/// a_T = (L_x L_y L_z / (N/4))^(1/3) for N atoms on FCC sites.
pub fn npt_lattice_parameter(log: &Log, atoms: usize, file: &Path) -> Result<f64> {
    let r = log
        .records_of("box")
        .next()
        .ok_or_else(|| Error::input(file, None, Some(super::lammps::MARKER), "no `kind=box` record of the NPT-averaged box".to_string()))?;
    let v = field(r, "lx", file)? * field(r, "ly", file)? * field(r, "lz", file)?;
    if atoms == 0 || !(v > 0.0) {
        return Err(Error::numerical("NPT box", format!("{}: volume {v} Å³ for {atoms} atoms", file.display())));
    }
    Ok((v / (atoms as f64 / 4.0)).cbrt())
}

/// Constants of one replica from its log: the last thermo block with the axis length
/// and pressures (uniaxial run) and the last with the tilt (shear run).
pub fn parse_replica(log: &Log, k: usize, file: &Path) -> Result<Cij> {
    let ax = AX[k];
    let (tl, den, pt) = tilt(k);
    let cap = |s: &str| {
        let mut c = s.chars();
        c.next().map(|f| f.to_uppercase().collect::<String>() + c.as_str()).unwrap_or_default()
    };
    let lname = format!("L{ax}");
    let find = |need: &[&str]| {
        log.thermo
            .iter()
            .rev()
            .find(|b| need.iter().all(|c| b.columns.iter().any(|x| x == c)) && b.rows.len() >= 3)
            .ok_or_else(|| Error::input(file, None, Some(need[0]), format!("no deformation run with thermo columns {need:?} ({} blocks)", log.thermo.len())))
    };
    let uni = find(&[lname.as_str(), "Pxx", "Pyy", "Pzz"])?;
    let (ct, cd, cp) = (cap(tl), cap(den), cap(pt));
    let sh = find(&[ct.as_str(), cd.as_str(), cp.as_str()])?;
    let (l, m) = ((k + 1) % 3, (k + 2) % 3);
    let col = |b: &super::lammps::ThermoBlock, c: &str| {
        b.column(c).ok_or_else(|| Error::input(file, None, Some(c), format!("thermo column `{c}` missing")))
    };
    let lx = col(uni, &lname)?;
    let l0 = 0.5 * (lx[0] + lx[lx.len() - 1]);
    let eps: Vec<f64> = lx.iter().map(|v| v / l0 - 1.0).collect();
    let p = |i: usize| ["Pxx", "Pyy", "Pzz"][i];
    let skk: Vec<f64> = col(uni, p(k))?.iter().map(|v| -v * BAR).collect();
    let sll = col(uni, p(l))?;
    let smm = col(uni, p(m))?;
    let strans: Vec<f64> = sll.iter().zip(&smm).map(|(a, b)| -0.5 * (a + b) * BAR).collect();
    let f11 = line(&eps, &skk, "MD C11")?;
    let f12 = line(&eps, &strans, "MD C12")?;
    let tilt_v = col(sh, &ct)?;
    let den_v = col(sh, &cd)?;
    let gam: Vec<f64> = tilt_v.iter().zip(&den_v).map(|(t, l)| t / l).collect();
    let sxy: Vec<f64> = col(sh, &cp)?.iter().map(|v| -v * BAR).collect();
    let f44 = line(&gam, &sxy, "MD C44")?;
    Ok(Cij { c11: f11.b, c12: f12.b, c44: f44.b, se11: f11.se_b, se12: f12.se_b, se44: f44.se_b })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seed_strains_conserve_volume_to_second_order() {
        for mode in [StrainMode::Tetragonal, StrainMode::Orthorhombic] {
            for axis in 0..3 {
                let f = deformation(mode, 0.02, axis);
                assert!((f.determinant() - 1.0).abs() < 1e-6, "{mode:?} {axis}: {}", f.determinant());
                assert!((f - f.transpose()).norm() < 1e-15);
            }
        }
        let f = deformation(StrainMode::Orthorhombic, 0.01, 1);
        assert_eq!(f[(1, 2)], 0.01);
        assert!((deformation(StrainMode::Volume, 0.01, 0).determinant() - 1.01f64.powi(3)).abs() < 1e-12);
    }
}
