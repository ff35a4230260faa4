//! Periodic DFT energy–strain check with PySCF on a one-atom FCC cell.
//!
//! `scripts/xcheck/pyscf_strain.py` computes PBE energies (GTH pseudopotentials and
//! basis sets that ship with PySCF, Fermi smearing, spin polarisation for Ni) of the
//! primitive FCC cell under deformation gradients F. From the seed's volume-conserving
//! strains, C′ = (1/2V) dΔE/d(ε²) (Eq. 13–15) and C44 = (1/2V) dΔE/d(ε²) (Eq. 16–18),
//! each as the slope of a least-squares line of ΔE against ε². A convergence study
//! (seed Figure 33) repeats this over k-meshes and basis sets and reports, per setting,
//! the constants, their difference from the most converged setting and the wall time.
//!
//! With `bulk_strain` = δ the cell is also scaled by (1 ± δ); the quadratic
//! E(V) = E0 − P (V − V0) + (B / 2V0)(V − V0)² through the three points gives the bulk
//! modulus B and the residual pressure P of the chosen lattice parameter, and with C′
//! the full cubic set C11 = B + 4C′/3, C12 = B − 2C′/3 (seed Eq. 10–12), comparable with
//! the seed's Table 7.
//!
//! Reuse: a finished setting is kept as a cache entry `<key>.json` whose key is the
//! blake3 hash of the job file the script reads (element, cell, k-mesh, basis,
//! pseudopotential, cutoff, smearing, spin, every deformation gradient) followed by the
//! script's own text. A later run with the same key reads the SCF energies back instead
//! of recomputing them, so extending a study (one more k-mesh, another basis) costs only
//! the new settings. The OpenMP thread count is not part of the key: it changes the
//! wall time, not the energies; an entry keeps the wall time and threads it was
//! measured with.
//!
//! Cubic consistency: the tetragonal strain along x and the same strain along y
//! (a cyclic permutation) are related by a cube symmetry, so their energies must agree;
//! the check reports the difference.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};

use super::elastic_md::deformation;
use super::fits::es::StrainMode;
use super::fits::line;
use crate::error::{Error, Result};

/// Hartree → J.
pub const HARTREE: f64 = 4.359_744_722_2071e-18;
/// Bohr → m.
pub const BOHR: f64 = 0.529_177_210_903e-10;

/// The one line shown when PySCF is missing.
pub const MISSING: &str = "PySCF not found in .venv (python -c 'import pyscf' failed); run scripts/setup.sh to enable";

/// The Python that has PySCF: `<root>/.venv/bin/python`, else `python3` on PATH.
pub fn find_python(root: &Path) -> Option<PathBuf> {
    let mut c = vec![root.join(".venv/bin/python")];
    c.push(PathBuf::from("python3"));
    c.into_iter().find(|p| {
        Command::new(p)
            .args(["-c", "import pyscf.pbc.dft"])
            .env("OMP_NUM_THREADS", "1")
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status()
            .map(|s| s.success())
            .unwrap_or(false)
    })
}

/// One DFT setting.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Setting {
    /// Element symbol ("Ni", "Al").
    pub element: String,
    /// Lattice parameter, Å.
    pub a_angstrom: f64,
    /// Monkhorst–Pack mesh (Γ-centred), per direction.
    pub kmesh: usize,
    /// Basis set name (PySCF), e.g. "gth-szv-molopt-sr".
    pub basis: String,
    /// Pseudopotential (PySCF), e.g. "gth-pbe".
    #[serde(default = "default_pseudo")]
    pub pseudo: String,
    /// Plane-wave cutoff of the density, Hartree (None: PySCF's default for the basis).
    #[serde(default)]
    pub ke_cutoff_hartree: Option<f64>,
    /// Fermi smearing width, Hartree.
    #[serde(default = "default_sigma")]
    pub smearing_hartree: f64,
    /// Spin-polarised (ferromagnetic Ni).
    #[serde(default)]
    pub spin_polarised: bool,
    /// Strain magnitudes ε (each used as +ε; axis-1 copy of the first for the symmetry check).
    #[serde(default = "default_strains")]
    pub strains: Vec<f64>,
    /// Linear hydrostatic strain δ of the two E(V) states (1 ± δ)·cell; None: no bulk modulus.
    #[serde(default)]
    pub bulk_strain: Option<f64>,
    /// OpenMP threads of the PySCF process (0: all cores).
    #[serde(default)]
    pub threads: usize,
}

fn default_pseudo() -> String {
    "gth-pbe".into()
}
fn default_sigma() -> f64 {
    0.005
}
fn default_strains() -> Vec<f64> {
    vec![0.01, 0.02]
}

/// Result of one setting.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct DftResult {
    /// The setting.
    pub setting: Setting,
    /// C′, Pa, and its standard error.
    pub cprime: (f64, f64),
    /// C44, Pa, and its standard error.
    pub c44: (f64, f64),
    /// Bulk modulus B, Pa, from the E(V) quadratic (when `bulk_strain` is set).
    pub bulk: Option<f64>,
    /// Residual pressure of the unstrained cell, Pa (when `bulk_strain` is set).
    pub pressure: Option<f64>,
    /// |E(tetragonal along x) − E(same along y)|, J (cubic consistency).
    pub symmetry_gap_j: f64,
    /// Magnetic moment per atom at zero strain, μ_B.
    pub moment_bohr_magneton: f64,
    /// SCF runs.
    pub scf_runs: usize,
    /// Wall time, s.
    pub wall_s: f64,
    /// Every SCF converged.
    pub converged: bool,
    /// Read back from a cache entry (its wall time is the one measured when it ran).
    #[serde(default)]
    pub reused: bool,
}

/// One finished setting, as kept for reuse.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CacheEntry {
    /// blake3 key of job text + script text ([`cache_key`]).
    pub key: String,
    /// Wall time of the setting when it ran, s.
    pub wall_s: f64,
    /// OpenMP threads it ran with.
    pub threads: usize,
    /// When it finished, seconds since the Unix epoch.
    pub finished_unix_s: u64,
    /// The script's standard output (one JSON line per SCF state).
    pub output: String,
}

/// The job file the script reads for setting `s` (pretty JSON; this exact text is hashed).
pub fn job_text(s: &Setting) -> Result<String> {
    let st = states(s);
    let job = serde_json::json!({
        "element": s.element, "a_angstrom": s.a_angstrom, "kmesh": [s.kmesh, s.kmesh, s.kmesh],
        "basis": s.basis, "pseudo": s.pseudo, "xc": "pbe", "ke_cutoff_hartree": s.ke_cutoff_hartree,
        "smearing_hartree": s.smearing_hartree, "spin_polarised": s.spin_polarised, "initial_moment": 0.6,
        "states": st.iter().enumerate().map(|(i, (m, ax, e))| {
            let f = state_gradient(*m, *e, *ax);
            serde_json::json!({"id": i, "F": [[f[(0,0)], f[(0,1)], f[(0,2)]], [f[(1,0)], f[(1,1)], f[(1,2)]], [f[(2,0)], f[(2,1)], f[(2,2)]]]})
        }).collect::<Vec<_>>(),
    });
    serde_json::to_string_pretty(&job).map_err(|e| Error::invalid("pyscf job", e.to_string()))
}

/// Cache key of a job: blake3(job text ‖ script text), hex.
pub fn cache_key(job: &str, script: &[u8]) -> String {
    let mut h = blake3::Hasher::new();
    h.update(job.as_bytes());
    h.update(script);
    h.finalize().to_hex().to_string()
}

/// The entry of `key` in `dir`, if present, readable and complete for `n_states`
/// states; anything else (absent, unreadable, another key, too few lines) is a miss and
/// the setting is recomputed, its entry rewritten.
pub fn cached(dir: &Path, key: &str, n_states: usize) -> Option<CacheEntry> {
    let f = dir.join(format!("{key}.json"));
    let e: CacheEntry = serde_json::from_str(&std::fs::read_to_string(f).ok()?).ok()?;
    let n = e.output.lines().filter(|l| serde_json::from_str::<Line_>(l).is_ok()).count();
    (e.key == key && n == n_states && e.wall_s.is_finite()).then_some(e)
}

/// Copy every cache entry of `from` (the previous run's) into `to` (this run's), so a
/// setting removed from a scene and added back later is still reused. Returns the count.
pub fn carry_cache(from: &Path, to: &Path) -> Result<usize> {
    let Ok(rd) = std::fs::read_dir(from) else { return Ok(0) };
    std::fs::create_dir_all(to).map_err(|e| Error::io(to, e))?;
    let mut n = 0;
    for e in rd {
        let p = e.map_err(|e| Error::io(from, e))?.path();
        let is_entry = p.extension().is_some_and(|x| x == "json") && p.file_stem().is_some_and(|s| s.len() == 64 && s.to_string_lossy().bytes().all(|b| b.is_ascii_hexdigit()));
        if is_entry {
            let dst = to.join(p.file_name().unwrap_or_default());
            if !dst.exists() {
                std::fs::copy(&p, &dst).map_err(|e| Error::io(&dst, e))?;
                n += 1;
            }
        }
    }
    Ok(n)
}

#[derive(Deserialize)]
struct Line_ {
    id: usize,
    energy_hartree: f64,
    volume_bohr3: f64,
    converged: bool,
    moment_bohr_magneton: f64,
}

/// States of a setting: 0; (tetragonal, +ε) and (orthorhombic, +ε) for each ε; the
/// first tetragonal strain along axis 1; and, with `bulk_strain` = δ, the hydrostatic
/// states +δ and −δ (mode `Volume`, axis 0 for +δ and 1 for −δ).
pub fn states(s: &Setting) -> Vec<(Option<StrainMode>, usize, f64)> {
    let mut v = vec![(None, 0, 0.0)];
    for &e in &s.strains {
        v.push((Some(StrainMode::Tetragonal), 0, e));
        v.push((Some(StrainMode::Orthorhombic), 0, e));
    }
    if let Some(&e) = s.strains.first() {
        v.push((Some(StrainMode::Tetragonal), 1, e));
    }
    if let Some(d) = s.bulk_strain {
        v.push((Some(StrainMode::Volume), 0, d));
        v.push((Some(StrainMode::Volume), 1, -d));
    }
    v
}

/// Deformation gradient of a state (`Volume` is (1 + δ)·I).
fn state_gradient(m: Option<StrainMode>, e: f64, axis: usize) -> nalgebra::Matrix3<f64> {
    match m {
        None => nalgebra::Matrix3::identity(),
        Some(m) => deformation(m, e, axis),
    }
}

/// The OpenMP thread count of a setting (0 → all cores of this machine).
pub fn omp_threads(s: &Setting) -> usize {
    if s.threads > 0 {
        s.threads
    } else {
        std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1)
    }
}

/// Run one setting with `python` in folder `dir`; `progress(i, n)` after each SCF.
/// With `cache` = Some(folder), a matching entry there is read back instead (no
/// process is started) and a fresh result is stored there.
#[allow(clippy::too_many_arguments)]
pub fn run_setting(
    python: &Path,
    script: &Path,
    dir: &Path,
    name: &str,
    s: &Setting,
    timeout: Duration,
    cache: Option<&Path>,
    mut progress: impl FnMut(usize, usize),
) -> Result<DftResult> {
    if s.strains.is_empty() || s.strains.iter().any(|e| !(e.is_finite() && *e > 0.0 && *e < 0.1)) {
        return Err(Error::invalid("strains", format!("{:?}: expected strains 0 < ε < 0.1", s.strains)));
    }
    if let Some(d) = s.bulk_strain {
        if !(d.is_finite() && d > 0.0 && d < 0.05) {
            return Err(Error::invalid("bulk_strain", format!("{d}: expected 0 < δ < 0.05")));
        }
    }
    if s.kmesh == 0 || s.kmesh > 12 {
        return Err(Error::invalid("kmesh", format!("{}: expected 1 ≤ k ≤ 12", s.kmesh)));
    }
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let st = states(s);
    let job = job_text(s)?;
    let jf = dir.join(format!("{name}.json"));
    crate::io::atomic_write(&jf, job.as_bytes())?;
    let out_f = dir.join(format!("{name}.out"));
    let key = match cache {
        Some(_) => Some(cache_key(&job, &std::fs::read(script).map_err(|e| Error::io(script, e))?)),
        None => None,
    };
    if let (Some(c), Some(k)) = (cache, &key) {
        if let Some(e) = cached(c, k, st.len()) {
            crate::io::atomic_write(&out_f, e.output.as_bytes())?;
            let mut lines = parse_lines(&e.output);
            lines.sort_by_key(|l| l.id);
            progress(st.len(), st.len());
            let mut s2 = s.clone();
            s2.threads = e.threads;
            let mut r = analyse(&s2, &st, &lines, e.wall_s, &c.join(format!("{k}.json")))?;
            r.reused = true;
            return Ok(r);
        }
    }
    let err_f = dir.join(format!("{name}.err"));
    let errfile = std::fs::File::create(&err_f).map_err(|e| Error::io(&err_f, e))?;
    let t0 = Instant::now();
    let mut child = Command::new(python)
        .arg(script)
        .arg(&jf)
        .env("OMP_NUM_THREADS", omp_threads(s).to_string())
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::from(errfile))
        .spawn()
        .map_err(|e| Error::external("pyscf", format!("{}: cannot start: {e}", python.display())))?;
    let stdout = child.stdout.take().ok_or_else(|| Error::external("pyscf", "no stdout"))?;
    // Timeout: a watchdog kills the process; reading ends when it dies.
    let pid = child.id();
    let done = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let d2 = done.clone();
    let watchdog = std::thread::spawn(move || {
        let t = Instant::now();
        while !d2.load(std::sync::atomic::Ordering::Relaxed) {
            if t.elapsed() > timeout {
                let _ = Command::new("kill").arg(pid.to_string()).status();
                return true;
            }
            std::thread::sleep(Duration::from_millis(100));
        }
        false
    });
    let mut lines = vec![];
    let mut raw = String::new();
    for l in BufReader::new(stdout).lines() {
        let l = l.map_err(|e| Error::io(&out_f, e))?;
        raw.push_str(&l);
        raw.push('\n');
        if let Ok(p) = serde_json::from_str::<Line_>(&l) {
            lines.push(p);
            progress(lines.len(), st.len());
        }
    }
    let status = child.wait().map_err(|e| Error::external("pyscf", e.to_string()))?;
    done.store(true, std::sync::atomic::Ordering::Relaxed);
    let killed = watchdog.join().unwrap_or(false);
    crate::io::atomic_write(&out_f, raw.as_bytes())?;
    let wall_s = t0.elapsed().as_secs_f64();
    if killed {
        return Err(Error::external("pyscf", format!("{}: timeout after {:.0} s ({} of {} SCF runs done)", jf.display(), wall_s, lines.len(), st.len())));
    }
    if !status.success() || lines.len() != st.len() {
        let err = std::fs::read_to_string(&err_f).unwrap_or_default();
        let tail: Vec<&str> = err.lines().rev().take(6).collect();
        return Err(Error::external(
            "pyscf",
            format!("{} failed ({status}, {} of {} states); last stderr lines:\n{}", jf.display(), lines.len(), st.len(), tail.into_iter().rev().collect::<Vec<_>>().join("\n")),
        ));
    }
    lines.sort_by_key(|l| l.id);
    let r = analyse(s, &st, &lines, wall_s, &out_f)?;
    if let (Some(c), Some(k)) = (cache, key) {
        std::fs::create_dir_all(c).map_err(|e| Error::io(c, e))?;
        let finished_unix_s = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_secs()).unwrap_or(0);
        let entry = CacheEntry { key: k.clone(), wall_s, threads: omp_threads(s), finished_unix_s, output: raw };
        crate::io::write_json(&c.join(format!("{k}.json")), &entry)?;
    }
    Ok(r)
}

fn parse_lines(raw: &str) -> Vec<Line_> {
    raw.lines().filter_map(|l| serde_json::from_str::<Line_>(l).ok()).collect()
}

fn analyse(s: &Setting, st: &[(Option<StrainMode>, usize, f64)], lines: &[Line_], wall_s: f64, file: &Path) -> Result<DftResult> {
    for l in lines {
        if !l.energy_hartree.is_finite() {
            return Err(Error::input(file, Some(l.id + 1), Some("energy_hartree"), "not finite"));
        }
    }
    let e0 = lines[0].energy_hartree * HARTREE;
    let v0 = lines[0].volume_bohr3 * BOHR.powi(3);
    let fit = |mode: StrainMode| -> Result<(f64, f64)> {
        let mut x = vec![0.0];
        let mut y = vec![0.0];
        for (k, (m, ax, e)) in st.iter().enumerate() {
            if *m == Some(mode) && *ax == 0 {
                x.push(e * e);
                y.push(lines[k].energy_hartree * HARTREE - e0);
            }
        }
        let l = line(&x, &y, "PySCF energy–strain")?;
        Ok((l.b / (2.0 * v0), l.se_b / (2.0 * v0)))
    };
    let cprime = fit(StrainMode::Tetragonal)?;
    let c44 = fit(StrainMode::Orthorhombic)?;
    let e_first = s.strains[0];
    let i_x = st.iter().position(|(m, ax, e)| *m == Some(StrainMode::Tetragonal) && *ax == 0 && *e == e_first).unwrap_or(1);
    let i_y = st.iter().position(|(m, ax, _)| *m == Some(StrainMode::Tetragonal) && *ax == 1).unwrap_or(st.len() - 1);
    // E(V) through (V−, E−), (V0, E0), (V+, E+): E = E0 + b (V − V0) + c (V − V0)².
    let (mut bulk, mut pressure) = (None, None);
    let hyd: Vec<usize> = (0..st.len()).filter(|&k| st[k].0 == Some(StrainMode::Volume)).collect();
    if hyd.len() == 2 {
        let (kp, km) = (hyd[0], hyd[1]);
        let dvp = lines[kp].volume_bohr3 * BOHR.powi(3) - v0;
        let dvm = lines[km].volume_bohr3 * BOHR.powi(3) - v0;
        let ep = lines[kp].energy_hartree * HARTREE - e0;
        let em = lines[km].energy_hartree * HARTREE - e0;
        // Solve [dvp dvp²; dvm dvm²] [b c]ᵀ = [ep em]ᵀ.
        let det = dvp * dvm * dvm - dvm * dvp * dvp;
        if det.abs() < f64::MIN_POSITIVE || !(dvp > 0.0 && dvm < 0.0) {
            return Err(Error::numerical("PySCF E(V)", format!("{}: hydrostatic states do not bracket V0 (ΔV = {dvp:e}, {dvm:e} m³)", file.display())));
        }
        let b = (ep * dvm * dvm - em * dvp * dvp) / det;
        let c = (dvp * em - dvm * ep) / det;
        bulk = Some(2.0 * c * v0);
        pressure = Some(-b);
    }
    let symmetry_gap_j = (lines[i_x].energy_hartree - lines[i_y].energy_hartree).abs() * HARTREE;
    Ok(DftResult {
        setting: s.clone(),
        cprime,
        c44,
        bulk,
        pressure,
        symmetry_gap_j,
        moment_bohr_magneton: lines[0].moment_bohr_magneton,
        scf_runs: lines.len(),
        wall_s,
        converged: lines.iter().all(|l| l.converged),
        reused: false,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn setting() -> Setting {
        Setting {
            element: "Ni".into(),
            a_angstrom: 3.52,
            kmesh: 2,
            basis: "gth-szv-molopt-sr".into(),
            pseudo: "gth-pbe".into(),
            ke_cutoff_hartree: None,
            smearing_hartree: 0.005,
            spin_polarised: true,
            strains: vec![0.01, 0.02],
            bulk_strain: Some(0.01),
            threads: 1,
        }
    }

    #[test]
    fn quadratic_energies_give_back_the_moduli() {
        // ΔE = 2 V C′ ε² (Eq. 14) and 2 V C44 ε² (Eq. 17) with C′ = 55.7, C44 = 128.8 GPa;
        // E(V) = E0 − P ΔV + B ΔV²/(2V0) with B = 200.1 GPa and P = 3 GPa.
        let s = setting();
        let st = states(&s);
        let (b_pa, p_pa) = (200.1e9, 3.0e9);
        let lines: Vec<Line_> = synthetic(&s, p_pa)
            .into_iter()
            .map(|(id, energy_hartree, volume_bohr3)| Line_ { id, energy_hartree, volume_bohr3, converged: true, moment_bohr_magneton: 0.6 })
            .collect();
        let r = analyse(&s, &st, &lines, 1.0, Path::new("x")).unwrap();
        assert!((r.cprime.0 / 55.7e9 - 1.0).abs() < 1e-9, "{:?}", r.cprime);
        assert!((r.c44.0 / 128.8e9 - 1.0).abs() < 1e-9);
        assert!((r.bulk.unwrap() / b_pa - 1.0).abs() < 1e-6, "{:?}", r.bulk);
        assert!((r.pressure.unwrap() / p_pa - 1.0).abs() < 1e-6, "{:?}", r.pressure);
        assert!(r.symmetry_gap_j < 1e-30);
        assert_eq!(st.len(), 8);
    }

    #[test]
    fn hydrostatic_states_scale_the_volume_by_one_plus_delta_cubed() {
        let s = setting();
        let st = states(&s);
        let h: Vec<_> = st.iter().filter(|x| x.0 == Some(StrainMode::Volume)).collect();
        assert_eq!(h.len(), 2);
        for (m, ax, e) in h {
            let f = state_gradient(*m, *e, *ax);
            assert!((f.determinant() - (1.0 + e).powi(3)).abs() < 1e-12);
        }
        // The tetragonal strain (Eq. 13) keeps det F = 1 exactly; the orthorhombic one as
        // the seed prints it (Eq. 16, ε²/(1 + ε²)) to O(ε⁴): det F = 1 − 2ε⁴/(1 + ε²),
        // a volume change of 3·10⁻⁷ at ε = 0.02, far below the fit's resolution.
        for (m, ax, e) in st.iter().filter(|x| matches!(x.0, Some(StrainMode::Tetragonal | StrainMode::Orthorhombic))) {
            let d = state_gradient(*m, *e, *ax).determinant();
            let expect = if *m == Some(StrainMode::Tetragonal) { 1.0 } else { 1.0 - 2.0 * e.powi(4) / (1.0 + e * e) };
            assert!((d - expect).abs() < 1e-12, "{m:?} ε = {e}: det F = {d}");
        }
    }

    /// (id, E in Ha, V in bohr³) of each state of `s` for a cubic crystal with C′ = 55.7,
    /// C44 = 128.8, B = 200.1 GPa and residual pressure `p_pa`: ΔE = 2V·C·ε² (Eq. 14, 17)
    /// for the shear states, E0 − P·ΔV + B·ΔV²/(2V) for the hydrostatic ones.
    fn synthetic(s: &Setting, p_pa: f64) -> Vec<(usize, f64, f64)> {
        let v_b3 = 73.0;
        let v = v_b3 * BOHR.powi(3);
        states(s)
            .iter()
            .enumerate()
            .map(|(i, (m, _, e))| {
                let (c, vol) = match m {
                    Some(StrainMode::Tetragonal) => (55.7e9, v_b3),
                    Some(StrainMode::Orthorhombic) => (128.8e9, v_b3),
                    Some(StrainMode::Volume) => (0.0, v_b3 * (1.0 + e).powi(3)),
                    None => (0.0, v_b3),
                };
                let dv = (vol - v_b3) * BOHR.powi(3);
                let de = 2.0 * v * c * e * e - p_pa * dv + 200.1e9 * dv * dv / (2.0 * v);
                (i, -170.0 + de / HARTREE, vol)
            })
            .collect()
    }

    /// The script's output for [`synthetic`] energies with zero residual pressure.
    fn fake_output(s: &Setting) -> String {
        synthetic(s, 0.0)
            .into_iter()
            .map(|(id, e, vol)| format!("{}\n", serde_json::json!({"id": id, "energy_hartree": e, "volume_bohr3": vol, "converged": true, "moment_bohr_magneton": 0.6})))
            .collect()
    }

    #[test]
    fn a_cached_setting_is_read_back_and_any_change_of_job_or_script_misses() {
        let d = tempfile::tempdir().unwrap();
        let script = d.path().join("script.py");
        std::fs::write(&script, "print('v1')\n").unwrap();
        let cache = d.path().join("cache");
        std::fs::create_dir_all(&cache).unwrap();
        let s = setting();
        let key = cache_key(&job_text(&s).unwrap(), &std::fs::read(&script).unwrap());
        let entry = CacheEntry { key: key.clone(), wall_s: 608.0, threads: 2, finished_unix_s: 1, output: fake_output(&s) };
        crate::io::write_json(&cache.join(format!("{key}.json")), &entry).unwrap();
        // A hit starts no process: the python path does not exist.
        let py = Path::new("/nonexistent/python");
        let run = |s: &Setting| run_setting(py, &script, &d.path().join("work"), "t", s, Duration::from_secs(1), Some(&cache), |_, _| {});
        let r = run(&s).unwrap();
        assert!(r.reused);
        assert_eq!((r.wall_s, r.setting.threads), (608.0, 2));
        assert!((r.cprime.0 / 55.7e9 - 1.0).abs() < 1e-9 && (r.c44.0 / 128.8e9 - 1.0).abs() < 1e-9);
        assert!((r.bulk.unwrap() / 200.1e9 - 1.0).abs() < 1e-6);
        // The job file and the output are written as for a fresh run.
        assert_eq!(std::fs::read_to_string(d.path().join("work/t.out")).unwrap(), entry.output);
        // Another k-mesh, cutoff or smearing is another key: a miss, so the (missing) python is started.
        for change in [|s: &mut Setting| s.kmesh = 4, |s: &mut Setting| s.ke_cutoff_hartree = Some(120.0), |s: &mut Setting| s.smearing_hartree = 0.01] {
            let mut s2 = s.clone();
            change(&mut s2);
            assert!(run(&s2).unwrap_err().to_string().contains("cannot start"));
        }
        // The thread count is not part of the key.
        let mut s3 = s.clone();
        s3.threads = 7;
        assert!(run(&s3).unwrap().reused);
        // A changed script misses.
        std::fs::write(&script, "print('v2')\n").unwrap();
        assert!(run(&s).unwrap_err().to_string().contains("cannot start"));
        // An entry with fewer SCF lines than states (a truncated file) misses.
        assert!(cached(&cache, &key, states(&s).len() + 1).is_none());
    }

    #[test]
    fn carry_cache_copies_entries_only_and_keeps_newer_ones() {
        let d = tempfile::tempdir().unwrap();
        let (from, to) = (d.path().join("a"), d.path().join("b"));
        std::fs::create_dir_all(&from).unwrap();
        std::fs::create_dir_all(&to).unwrap();
        let k1 = "a".repeat(64);
        let k2 = "b".repeat(64);
        std::fs::write(from.join(format!("{k1}.json")), "old1").unwrap();
        std::fs::write(from.join(format!("{k2}.json")), "old2").unwrap();
        std::fs::write(from.join("notes.json"), "x").unwrap();
        std::fs::write(to.join(format!("{k2}.json")), "new2").unwrap();
        assert_eq!(carry_cache(&from, &to).unwrap(), 1);
        assert_eq!(std::fs::read_to_string(to.join(format!("{k1}.json"))).unwrap(), "old1");
        assert_eq!(std::fs::read_to_string(to.join(format!("{k2}.json"))).unwrap(), "new2");
        assert!(!to.join("notes.json").exists());
        // No previous cache: nothing to carry.
        assert_eq!(carry_cache(&d.path().join("none"), &to).unwrap(), 0);
    }

    #[test]
    fn bad_settings_are_refused_before_any_run() {
        let mut s = setting();
        s.strains = vec![0.5];
        let e = run_setting(Path::new("/nonexistent"), Path::new("x"), Path::new("/tmp"), "t", &s, Duration::from_secs(1), None, |_, _| {}).unwrap_err();
        assert!(e.to_string().contains("strains"), "{e}");
    }
}
