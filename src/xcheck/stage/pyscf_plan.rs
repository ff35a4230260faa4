//! The PySCF settings: the smoke case, the Ni convergence study's one-factor sweeps
//! around a base setting, and the cost model of one SCF run.

use super::params::Params;
use crate::xcheck::pyscf::{self, Setting};

/// The PySCF smoke setting: one-atom FCC Al, 2×2×2 k-mesh, minimal basis, coarse grid.
pub fn smoke_setting() -> Setting {
    Setting {
        element: "Al".into(),
        a_angstrom: 4.04,
        kmesh: 2,
        basis: "gth-szv".into(),
        pseudo: "gth-pbe".into(),
        ke_cutoff_hartree: Some(15.0),
        smearing_hartree: 0.02,
        spin_polarised: false,
        strains: vec![0.03],
        bulk_strain: Some(0.02),
        threads: 0,
    }
}

/// One sweep of the PySCF convergence study: the parameter varied and the settings
/// (indices into the study's settings), least to most converged.
#[derive(Debug, Clone, PartialEq)]
pub struct Sweep {
    /// "k-mesh", "cutoff" or "basis".
    pub varied: &'static str,
    /// Indices into the settings list.
    pub settings: Vec<usize>,
}

/// Per-SCF wall time model of one-atom Ni on 2 cores, s, with c = E_cut/40 Ha and
/// N_k = k³ k-points:
///
/// ```text
///     t = 6.8·c^1.71 + 0.31·N_k·c^0.54·(1 + N_k·c^1.5/716)
/// ```
///
/// a k-independent part that grows with the FFT mesh, a part per k-point, and a
/// penalty once the k-point orbitals on the FFT grid (∝ N_k·c^1.5) outgrow memory and
/// PySCF works in blocks; ×3.4 for a DZVP basis, ×2/threads. Fitted (log least
/// squares) to the minimal-basis timings: 6, 10.5, 30 and 85 s at k = 1, 2, 4, 6
/// (40 Ha); 29, 53 and 76 s at k = 2 with 80, 120 and 160 Ha; 124 and 597 s at k = 4
/// and 6 with 160 Ha (the k = 6 runs shared the machine with a compiler part of the
/// time). Every point is within 18 %. DZVP: 3.4× SZV at k = 2, 80 Ha.
pub fn scf_seconds_estimate(s: &Setting) -> f64 {
    let nk = (s.kmesh.pow(3)) as f64;
    let c = s.ke_cutoff_hartree.unwrap_or(1000.0) / 40.0;
    let basis = if s.basis.contains("dzvp") { 3.4 } else if s.basis.contains("tzv") { 8.0 } else { 1.0 };
    let t = 6.8 * c.powf(1.71) + 0.31 * nk * c.powf(0.54) * (1.0 + nk * c.powf(1.5) / 716.0);
    t * basis * 2.0 / pyscf::omp_threads(s).max(1) as f64
}

/// The Ni convergence study (seed Figure 33), one factor at a time around a base
/// setting (first basis, `pyscf_base_ke_cutoff_hartree`, `pyscf_base_kmesh`): a k-point
/// sweep over `pyscf_kmeshes`, a cutoff sweep over `pyscf_ke_cutoffs_hartree` and a
/// basis sweep over `pyscf_bases`. Settings shared by sweeps run once.
pub fn study_plan(p: &Params) -> (Vec<Setting>, Vec<Sweep>) {
    let make = |k: usize, basis: &str, cut: f64| Setting {
        element: "Ni".into(),
        a_angstrom: 3.52,
        kmesh: k,
        basis: basis.into(),
        pseudo: "gth-pbe".into(),
        ke_cutoff_hartree: Some(cut),
        smearing_hartree: p.pyscf_smearing_hartree,
        spin_polarised: true,
        strains: p.pyscf_strains.clone(),
        bulk_strain: Some(p.pyscf_bulk_strain),
        threads: p.pyscf_threads,
    };
    let (b0, c0, k0) = (p.pyscf_bases[0].as_str(), p.pyscf_base_ke_cutoff_hartree, p.pyscf_base_kmesh);
    let mut settings: Vec<Setting> = vec![];
    let mut index = |s: Setting| -> usize {
        match settings.iter().position(|x| *x == s) {
            Some(i) => i,
            None => {
                settings.push(s);
                settings.len() - 1
            }
        }
    };
    let mut sweeps = vec![];
    let ks: Vec<usize> = p.pyscf_kmeshes.iter().map(|&k| index(make(k, b0, c0))).collect();
    sweeps.push(Sweep { varied: "k-mesh", settings: ks });
    let cs: Vec<usize> = p.pyscf_ke_cutoffs_hartree.iter().map(|&c| index(make(k0, b0, c))).collect();
    sweeps.push(Sweep { varied: "cutoff", settings: cs });
    let bs: Vec<usize> = p.pyscf_bases.iter().map(|b| index(make(k0, b, c0))).collect();
    sweeps.push(Sweep { varied: "basis", settings: bs });
    sweeps.retain(|s| s.settings.len() > 1);
    (settings, sweeps)
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use super::*;
    use crate::pipeline::{Scene, Stage};
    use crate::xcheck::XcheckStage;

    #[test]
    fn figure33_study_varies_one_factor_at_a_time_around_the_base_setting() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let s = Scene::parse("[scene]\nstages=[\"xcheck\"]\n[xcheck]\npyscf=\"study\"\n", Path::new("t.toml"), root, &["xcheck"]).unwrap();
        let p: Params = s.section("xcheck").unwrap();
        let (set, sweeps) = study_plan(&p);
        // k sweep 2,4,6,8 at (SZV, 160 Ha); cutoff sweep 80,120,160 Ha at k = 2; basis sweep
        // SZV, DZVP at (k = 2, 160 Ha). The base (k = 2, SZV, 160 Ha) is shared: 4 + 2 + 1 settings.
        assert_eq!(set.len(), 7);
        assert_eq!(sweeps.iter().map(|s| s.varied).collect::<Vec<_>>(), ["k-mesh", "cutoff", "basis"]);
        let base = sweeps[0].settings[0];
        assert_eq!(*sweeps[1].settings.last().unwrap(), base);
        assert_eq!(sweeps[2].settings[0], base);
        for sw in &sweeps {
            // exactly one parameter changes along a sweep
            for w in sw.settings.windows(2) {
                let (a, b) = (&set[w[0]], &set[w[1]]);
                let changed = [a.kmesh != b.kmesh, a.ke_cutoff_hartree != b.ke_cutoff_hartree, a.basis != b.basis];
                assert_eq!(changed.iter().filter(|c| **c).count(), 1, "{}", sw.varied);
            }
        }
        // The cost model reproduces the measured 2-core timings it was built from (±20 %).
        let mut t = set[base].clone();
        t.threads = 2;
        for (k, cut, secs) in [(1, 40.0, 6.0), (2, 40.0, 10.5), (4, 40.0, 30.0), (6, 40.0, 84.6), (2, 80.0, 29.1), (2, 120.0, 52.8), (2, 160.0, 76.0), (4, 160.0, 124.1), (6, 160.0, 597.0)] {
            t.kmesh = k;
            t.ke_cutoff_hartree = Some(cut);
            let e = scf_seconds_estimate(&t);
            assert!((e / secs - 1.0).abs() < 0.2, "k = {k}, {cut} Ha: {e} s against {secs} s");
        }
        // A base cutoff outside the sweep is refused by name.
        let s = Scene::parse("[scene]\nstages=[\"xcheck\"]\n[xcheck]\npyscf=\"study\"\npyscf_base_ke_cutoff_hartree=100.0\n", Path::new("t.toml"), root, &["xcheck"]).unwrap();
        assert!(XcheckStage.configure(&s).unwrap_err().to_string().contains("xcheck.pyscf_base_ke_cutoff_hartree"));
    }
}
