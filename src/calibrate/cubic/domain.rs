//! The accessible domain of cubic elasticity (seed Figures 51–53, 56, C.1).
//!
//! Random uniform sampling of the log-normalised α-space, with the analytic model
//! ([`sample_analytic`]) or with DEM runs on a small assembly ([`sample_dem`]), gives clouds in the (C12/C11, C44/C11) plane. The plane carries
//! reference lines: constant Zener ratio Z, C44/C11 = Z (1 − C12/C11)/2 (radial from
//! (1, 0)); constant ⟨100⟩ Poisson ratio ν = C12/(C11 + C12), i.e. vertical lines
//! C12/C11 = ν/(1 − ν); and the Cauchy line C12 = C44. Literature crystals come from
//! `data/calibrate/cubic_crystals.csv`.

use std::path::Path;

use rand::{Rng, SeedableRng};

use super::analytic::{ratios_fast, OctantQuadrature};
use super::calibration::Space;
use super::dem_run::{measure, BondModel, RunConfig};
use super::tensor::Path as StrainPath;
use crate::dem::assembly::Assembly;
use crate::error::{Error, Result};
use crate::plot::{Plot, Series};

/// One literature crystal.
#[derive(Debug, Clone)]
pub struct Crystal {
    /// Name.
    pub name: String,
    /// Class (metal, covalent, ionic, oxide).
    pub class: String,
    /// C11, C12, C44 in GPa.
    pub c: [f64; 3],
    /// Source.
    pub source: String,
}

impl Crystal {
    /// (C12/C11, C44/C11).
    pub fn ratios(&self) -> [f64; 2] {
        [self.c[1] / self.c[0], self.c[2] / self.c[0]]
    }
}

/// Read `cubic_crystals.csv` (header `material,class,C11_GPa,C12_GPa,C44_GPa,T_K,source`).
pub fn read_crystals(path: &Path) -> Result<Vec<Crystal>> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let mut lines = text.lines().enumerate();
    let header = lines.next().map(|l| l.1).unwrap_or("");
    let cols: Vec<&str> = header.split(',').map(str::trim).collect();
    let want = ["material", "class", "C11_GPa", "C12_GPa", "C44_GPa", "T_K", "source"];
    if cols.len() < 7 || cols[..7] != want {
        return Err(Error::input(path, Some(1), None, format!("header must be `{}`", want.join(","))));
    }
    let mut out = Vec::new();
    for (i, line) in lines {
        if line.trim().is_empty() {
            continue;
        }
        let f: Vec<&str> = line.splitn(7, ',').map(str::trim).collect();
        if f.len() < 7 {
            return Err(Error::input(path, Some(i + 1), None, format!("expected 7 fields, found {}", f.len())));
        }
        let mut c = [0.0; 3];
        for k in 0..3 {
            c[k] = f[2 + k].parse::<f64>().map_err(|_| Error::input(path, Some(i + 1), Some(want[2 + k]), format!("`{}` is not a number", f[2 + k])))?;
            if !(c[k].is_finite() && (k == 1 || c[k] > 0.0)) {
                return Err(Error::input(path, Some(i + 1), Some(want[2 + k]), format!("{} is not a valid modulus", c[k])));
            }
        }
        if c[0] <= c[1].abs() {
            return Err(Error::input(path, Some(i + 1), Some("C12_GPa"), "need C11 > |C12| (mechanical stability)"));
        }
        out.push(Crystal { name: f[0].into(), class: f[1].into(), c, source: f[6].into() });
    }
    if out.is_empty() {
        return Err(Error::input(path, None, None, "no crystals"));
    }
    Ok(out)
}

/// A sample: α and the resulting (C12/C11, C44/C11).
pub type Sample = ([f64; 3], [f64; 2]);

/// Uniform random α samples evaluated with the analytic model (Figure C.1a).
/// With `realisable` false, ⟨110⟩ models whose shear stiffness turns negative in some
/// directions are kept (the mean-field integral exists; a DEM could not run them).
pub fn sample_analytic(space: &Space, n: usize, seed: u64, q: &OctantQuadrature, realisable: bool) -> Vec<Sample> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let alphas: Vec<[f64; 3]> = (0..n).map(|_| [rng.gen(), rng.gen(), rng.gen()]).collect();
    use rayon::prelude::*;
    alphas
        .par_iter()
        .filter_map(|&al| {
            let m = if realisable { space.model(al, 1.0).ok()? } else { space.model_unchecked(al, 1.0).ok()? };
            Some((al, ratios_fast(&m, q)))
        })
        .collect()
}

/// One DEM sample of the domain (Figure 51).
#[derive(Debug, Clone)]
pub struct DemSample {
    /// α.
    pub alpha: [f64; 3],
    /// (C12/C11, C44/C11) of the DEM run.
    pub ratios: [f64; 2],
    /// Block standard errors of the two ratios.
    pub ratio_se: [f64; 2],
    /// Whether the run raised a warning (e.g. too few stiff bonds, section 2.2.5.3.14).
    pub flagged: bool,
    /// Loading wall time, s.
    pub wall_s: f64,
}

/// Uniform random α samples of `space` measured with the DEM (Figure 51): the
/// combined path (Eq. 48) on a copy of `asm` per sample, samples run in parallel.
/// Returns the samples that ran and the reasons of those refused (stiffness contrast
/// beyond the step budget, unstable constants); each sample depends only on its α and
/// the assembly, so the result does not depend on the thread count.
pub fn sample_dem(space: &Space, n: usize, seed: u64, asm: &Assembly, cfg: &RunConfig, k0: f64) -> (Vec<DemSample>, Vec<String>) {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let alphas: Vec<[f64; 3]> = (0..n).map(|_| [rng.gen(), rng.gen(), rng.gen()]).collect();
    use rayon::prelude::*;
    let res: Vec<std::result::Result<DemSample, String>> = alphas
        .par_iter()
        .map(|&al| {
            let m = space.model(al, k0).map_err(|e| e.to_string())?;
            let mut a = asm.clone();
            let r = measure(&mut a, &BondModel::Spheroid(m), &[StrainPath::Combined], cfg).map_err(|e| format!("α = {al:.3?}: {e}"))?;
            Ok(DemSample {
                alpha: al,
                ratios: [r.cubic.c12 / r.cubic.c11, r.cubic.c44 / r.cubic.c11],
                ratio_se: [r.ratio_se[0], r.ratio_se[1]],
                flagged: !r.flags.is_empty(),
                wall_s: r.wall_s,
            })
        })
        .collect();
    let mut ok = Vec::new();
    let mut refused = Vec::new();
    for r in res {
        match r {
            Ok(s) => ok.push(s),
            Err(e) => refused.push(e),
        }
    }
    (ok, refused)
}

/// Reference lines of the (C12/C11, C44/C11) plane.
pub fn reference_lines() -> Vec<Series> {
    let mut s = Vec::new();
    for (i, z) in [0.5, 0.75, 1.0, 1.5, 2.0, 3.0].iter().enumerate() {
        let x = vec![0.0, 1.0];
        let y = vec![z * 0.5, 0.0];
        let label = if i == 0 { "constant Zener Z = 0.5, 0.75, 1, 1.5, 2, 3".to_string() } else { String::new() };
        s.push(Series::thin(&label, x, y));
    }
    for (i, nu) in [0.1, 0.2, 0.3, 0.4].iter().enumerate() {
        let x0 = nu / (1.0 - nu);
        let label = if i == 0 { "constant ν⟨100⟩ = 0.1 … 0.4".to_string() } else { String::new() };
        s.push(Series::thin(&label, vec![x0, x0], vec![0.0, 1.1]));
    }
    s.push(Series::line("Cauchy C12 = C44", vec![0.0, 1.0], vec![0.0, 1.0]));
    s
}

/// The domain plot: clouds, crystals, an optional target.
pub fn domain_plot(stem: &Path, title: &str, clouds: &[(String, Vec<[f64; 2]>)], crystals: &[Crystal], target: Option<(String, [f64; 2])>) -> Result<()> {
    let mut p = Plot::new(title, "C12/C11", "C44/C11");
    // the legend sits at the middle right: widen x so that it covers no data (all
    // stable cubic crystals of the table have C12/C11 < 0.9; points reach C12/C11 = 1)
    p.x_range = Some((0.0, 2.0));
    p.y_range = Some((0.0, 1.1));
    for (label, pts) in clouds {
        p = p.with(Series::points(label, pts.iter().map(|r| r[0]).collect(), pts.iter().map(|r| r[1]).collect()));
    }
    let cr: Vec<[f64; 2]> = crystals.iter().map(Crystal::ratios).collect();
    p = p.with(Series::points("literature crystals", cr.iter().map(|r| r[0]).collect(), cr.iter().map(|r| r[1]).collect()));
    if let Some((label, t)) = target {
        // a small cross
        let d = 0.015;
        p = p.with(Series::line(&label, vec![t[0] - d, t[0] + d, t[0], t[0], t[0]], vec![t[1], t[1], t[1], t[1] - d, t[1] + d]));
    }
    for s in reference_lines() {
        p = p.with(s);
    }
    p.save(stem)
}

/// Points where `f` crosses `level` on the edges of a grid over [0,1]² (marching
/// squares without segment assembly: enough to draw a contour as dense points).
pub fn contour_points(f: &dyn Fn(f64, f64) -> f64, level: f64, n: usize) -> (Vec<f64>, Vec<f64>) {
    let h = 1.0 / n as f64;
    let mut vals = vec![0.0; (n + 1) * (n + 1)];
    for i in 0..=n {
        for j in 0..=n {
            vals[i * (n + 1) + j] = f(i as f64 * h, j as f64 * h);
        }
    }
    let (mut xs, mut ys) = (Vec::new(), Vec::new());
    for i in 0..=n {
        for j in 0..=n {
            let v = vals[i * (n + 1) + j] - level;
            if i < n {
                let w = vals[(i + 1) * (n + 1) + j] - level;
                if v * w < 0.0 {
                    xs.push((i as f64 + v / (v - w)) * h);
                    ys.push(j as f64 * h);
                }
            }
            if j < n {
                let w = vals[i * (n + 1) + j + 1] - level;
                if v * w < 0.0 {
                    xs.push(i as f64 * h);
                    ys.push((j as f64 + v / (v - w)) * h);
                }
            }
        }
    }
    (xs, ys)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::calibrate::cubic::analytic::OCTANT_N;
    use crate::dem::anisotropy::stiffness::{AlphaBox, Family};

    #[test]
    fn analytic_domain_has_the_seeds_limits() {
        // Appendix C / section 2.2.5.3.14: Zener ratios between ~0.6 and ~1.5 and never
        // C12 > C44 in the mean field; the ⟨110⟩ extension is wider in Z.
        let q = OctantQuadrature::new(24);
        let bx = AlphaBox::seed();
        let mut zmin = f64::INFINITY;
        let mut zmax: f64 = 0.0;
        for fam in [Family::ZGt1, Family::ZLt1] {
            let s = sample_analytic(&Space { family: fam, w110: 0.0, bx }, 300, 5, &q, true);
            for (_, r) in &s {
                assert!(r[0] <= r[1] + 1e-3, "C12 > C44: {r:?}");
                let z = 2.0 * r[1] / (1.0 - r[0]);
                zmin = zmin.min(z);
                zmax = zmax.max(z);
            }
        }
        assert!(zmin > 0.5 && zmin < 0.8 && zmax > 1.3 && zmax < 1.8, "Z in [{zmin}, {zmax}]");
        // The ⟨110⟩ extension (Appendix D) is still bounded by the Cauchy line. (With
        // the weights as written, w = 0.5, we do not find the seed's wider Z range:
        // the Z > 1 extension samples reach about the same Z as the basic model, and
        // requiring positive shear stiffness, a_s ∈ ~(0.29, 2.65), narrows it further.)
        let q = OctantQuadrature::new(OCTANT_N);
        for fam in [Family::ZGt1, Family::ZLt1] {
            let ext = Space { family: fam, w110: 0.5, bx };
            for (_, r) in sample_analytic(&ext, 200, 5, &q, false) {
                assert!(r[0] <= r[1] + 1e-3, "C12 > C44 with ⟨110⟩ terms: {r:?}");
            }
        }
        let ext = Space { family: Family::ZGt1, w110: 0.5, bx };
        let real = sample_analytic(&ext, 300, 5, &q, true);
        assert!(real.len() < 300 && !real.is_empty());
    }

    #[test]
    fn crystals_table_reads_and_bad_rows_are_named() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let c = read_crystals(&root.join("data/calibrate/cubic_crystals.csv")).unwrap();
        let ni = c.iter().find(|c| c.name == "Ni").unwrap();
        assert!((2.0 * ni.c[2] / (ni.c[0] - ni.c[1]) - 2.51).abs() < 0.05);
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("x.csv");
        std::fs::write(&p, "material,class,C11_GPa,C12_GPa,C44_GPa,T_K,source\nA,m,1,x,1,300,s\n").unwrap();
        let e = read_crystals(&p).unwrap_err().to_string();
        assert!(e.contains("line 2") && e.contains("C12_GPa"), "{e}");
    }

    #[test]
    fn contour_points_of_a_plane_lie_on_the_line() {
        let (xs, ys) = contour_points(&|x, y| x + y, 0.95, 20);
        assert!(!xs.is_empty());
        for (x, y) in xs.iter().zip(&ys) {
            assert!((x + y - 0.95).abs() < 1e-12);
        }
    }
}
