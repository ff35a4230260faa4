//! The simulated curve, analysed as a measured one: the tensile stage's own code
//! ([`crate::tensile::analysis::analyse_curve`]: the R² procedure for E and the
//! proportional limit, toe compensation, the 0.2 % offset yield, the UTS) on the
//! extensometer strain and the grip stress F/A₀; plus what only a simulation gives.
//!
//! * **Poisson's ratios** — `ν_xx = −dε_xx/dε_zz` and `ν_yy` by least squares on the
//!   measurement spheres' mean strains over the elastic section the R² procedure
//!   chose (Tables 16–17 report both); `ν` their mean.
//! * **Strain to failure** — the extensometer strain at which the stress, past the UTS,
//!   first falls below `failure_fraction·UTS` (default ½), linearly interpolated; or,
//!   when the loading ended past the UTS at an element's ejection (a fracture avalanche,
//!   [`super::EJECTION_SPEED`]), the last record's strain: the fracture's onset.
//! * **Volume** (§2.2.6.5, Eq. 66–68) of the gauge section from the centres of the
//!   elements first in it: `ΔV/V₀`, the plastic part `ΔV/V₀ − σ(1 − 2ν)/E`,
//!   `α = (ΔV/V₀ − σ(1 − 2ν)/E)/(ε − σ/E)` averaged from the 0.2 % yield to the UTS,
//!   and the ideal section `A_ID = (1 + σ(1 − 2ν)/E)·V₀/H` against the current one
//!   `V/H` (H the gauge elements' current height). The layered envelope is kept (it
//!   follows a neck; the convex hull, reported beside it, bridges over one).
//! * **Unloading modulus** (Figure 80) — the slope of each unloading branch after
//!   trimming the same fraction of points at both ends.

use serde::{Deserialize, Serialize};

use super::TensileRun;
use crate::error::{Error, Result};
use crate::tensile::analysis::{analyse_curve, AnalysisOptions};
use crate::tensile::curve::Curve;

/// The R² criterion the analysis falls back to when no section of the curve reaches the
/// tensile stage's (then `E_reliable` is false).
pub const LOOSE_R2: f64 = 0.9;

/// One point of the volume analysis.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[allow(non_snake_case)]
pub struct VolumePoint {
    /// Extensometer strain.
    pub strain: f64,
    /// Stress, Pa.
    pub stress_Pa: f64,
    /// ΔV/V₀ (layered envelope).
    pub dv_over_v0: f64,
    /// ΔV/V₀ (convex hull).
    pub dv_over_v0_hull: f64,
    /// Plastic part ΔV/V₀ − σ(1 − 2ν)/E (Eq. 66).
    pub plastic_dv_over_v0: f64,
    /// Ideal (volume-conserving) section, m² (Eq. 68).
    pub area_ideal_m2: f64,
    /// Current section V/H, m².
    pub area_current_m2: f64,
}

/// The figures of one run, in report units (the JSON of `matpipe dem tensile`).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[allow(non_snake_case)]
pub struct TensileSummary {
    /// Preset the parameters came from.
    pub preset: String,
    /// Elements.
    pub elements: usize,
    /// Young's modulus by the R² procedure, GPa.
    pub E_GPa: f64,
    /// Its maximum R².
    pub E_r2: f64,
    /// Whether the elastic section met the tensile stage's R² criterion (else the best
    /// section above [`LOOSE_R2`] was used).
    pub E_reliable: bool,
    /// Proportional limit, MPa.
    pub proportional_limit_MPa: f64,
    /// Mean Poisson's ratio.
    pub nu: Option<f64>,
    /// ν from the xx strain.
    pub nu_xx: Option<f64>,
    /// ν from the yy strain.
    pub nu_yy: Option<f64>,
    /// 0.2 % offset yield, MPa.
    pub yield_0p2_MPa: Option<f64>,
    /// UTS, MPa.
    pub uts_MPa: f64,
    /// Extensometer strain at the UTS.
    pub uniform_elongation: f64,
    /// Strain to failure (module docs).
    pub failure_strain: Option<f64>,
    /// Stress fraction of the UTS that defines failure.
    pub failure_fraction: f64,
    /// Failures in tension.
    pub breaks_tension: u64,
    /// Failures in shear.
    pub breaks_shear: u64,
    /// Re-formations.
    pub reformed: u64,
    /// Bonds removed for good.
    pub removed: u64,
    /// Bonds formed by rescans.
    pub formed: u64,
    /// Bonds after preprocessing.
    pub bonds_initial: usize,
    /// Live bonds at the end.
    pub bonds_final: usize,
    /// Initial coordination.
    pub coordination: f64,
    /// Mean α (Eq. 67) from yield to UTS.
    pub alpha: Option<f64>,
    /// Mean α from the convex hull.
    pub alpha_hull: Option<f64>,
    /// Volume analysis.
    pub volume: Vec<VolumePoint>,
    /// Unloading moduli (from strain, GPa).
    pub unloading_GPa: Vec<(f64, Option<f64>)>,
    /// Largest measured inertial number while loaded ([`super::loaded_inertial_max`]).
    pub inertial_number_max: f64,
    /// F_p/F_b at the 0.2 % yield (Table 15's ratio).
    pub pair_to_bond_force: Option<f64>,
    /// Where the specimen failed: the height, from the centre in specimen heights, of
    /// the slab that lost most of its elements (a crack or a neck).
    pub fracture_z_rel: Option<f64>,
    /// Whether that section lies in the reduced section: the gauge length and the start
    /// of the shoulders where the section is at most 5 % wider than the gauge's.
    pub fracture_in_gauge: Option<bool>,
    /// Loading strain rate, 1/s.
    pub strain_rate_per_s: f64,
    /// Strain applied while a longitudinal wave crosses the specimen once,
    /// `ε̇·H/c` with `c = √(E/(ρ(1 − φ)))`: the specimen-scale measure of quasi-static
    /// loading (the inertial number is the element-scale one). The elastic section
    /// spans about 10⁻³; well below 10⁻⁴ the curve is quasi-static through yield.
    pub strain_per_transit: f64,
    /// Time step, s.
    pub dt_s: f64,
    /// Steps of the loading.
    pub steps: u64,
    /// Why the run stopped.
    pub stop: String,
    /// Wall time of the loading, s.
    pub loading_s: f64,
    /// Wall time per loading step (records, unloading branches and snapshots
    /// included), ms.
    pub ms_per_step: f64,
    /// Total wall time, s.
    pub wall_s: f64,
    /// Threads.
    pub threads: usize,
}

/// Least-squares slope of `y` on `x`.
fn slope(x: &[f64], y: &[f64]) -> Option<f64> {
    let n = x.len();
    if n < 3 {
        return None;
    }
    let mx = x.iter().sum::<f64>() / n as f64;
    let my = y.iter().sum::<f64>() / n as f64;
    let sxx: f64 = x.iter().map(|a| (a - mx).powi(2)).sum();
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

/// Slope of a branch `(x, y)` after dropping the fraction `trim` of its points at each
/// end (Figure 80's symmetric trimming); `None` with fewer than 3 points left.
pub fn trimmed_slope(curve: &[(f64, f64)], trim: f64) -> Option<f64> {
    let n = curve.len();
    let k = (trim * n as f64).floor() as usize;
    if n < 2 * k + 3 {
        return None;
    }
    let (x, y): (Vec<f64>, Vec<f64>) = curve[k..n - k].iter().copied().unzip();
    slope(&x, &y)
}

/// The strain at which `stress`, after its maximum, first falls below `fraction` of it.
pub fn failure_strain(strain: &[f64], stress: &[f64], fraction: f64) -> Option<f64> {
    let iu = crate::tensile::properties::uts_index(stress);
    let limit = fraction * stress[iu];
    (iu + 1..stress.len()).find(|&i| stress[i] < limit).map(|i| {
        let (s0, s1) = (stress[i - 1], stress[i]);
        let t = if s0 > s1 { (s0 - limit) / (s0 - s1) } else { 1.0 };
        strain[i - 1] + t * (strain[i] - strain[i - 1])
    })
}

/// Analyse a run (module docs).
pub fn analyse(run: &TensileRun) -> Result<TensileSummary> {
    let r = &run.records;
    if r.len() < 10 {
        return Err(Error::numerical("tensile analysis", format!("only {} records: the run ended too early", r.len())));
    }
    let strain: Vec<f64> = r.iter().map(|x| x.gauge_strain).collect();
    let stress: Vec<f64> = r.iter().map(|x| x.stress_Pa).collect();
    let time: Vec<f64> = r.iter().map(|x| x.time_s).collect();
    let iu = crate::tensile::properties::uts_index(&stress);
    // The curve up to failure (the analysis of a measured test sees no post-fracture tail).
    // A loading that ended at an ejection past the UTS has failed there.
    let fail = failure_strain(&strain, &stress, run.params.failure_fraction)
        .or_else(|| (run.ejected && iu + 1 < strain.len()).then(|| strain[strain.len() - 1]));
    let end = match fail {
        Some(f) => strain.iter().position(|&e| e >= f).unwrap_or(strain.len()).max(iu + 1),
        None => strain.len(),
    };
    let c = Curve::loading_envelope(&strain[..end], &stress[..end], Some(&time[..end]))?;
    // A brittle or noisy simulated curve may have no section above the stage's R²
    // criterion: the analysis then goes on with the best section above a looser one,
    // and says the modulus is not reliable.
    let (a, e_reliable) = match analyse_curve(&c, &AnalysisOptions::default()) {
        Ok(a) => (a, true),
        Err(Error::Numerical { msg, .. }) if msg.contains("no linear region") => {
            let mut o = AnalysisOptions::default();
            o.modulus.r2_min = LOOSE_R2;
            (analyse_curve(&c, &o)?, false)
        }
        Err(e) => return Err(e),
    };
    let e = a.modulus.e_pa;
    // Poisson's ratios over the elastic section (records with stress up to the proportional limit).
    let lim = a.modulus.proportional_limit_pa;
    let el: Vec<usize> = (0..=iu).filter(|&k| r[k].stress_Pa <= lim && r[k].sphere_strain[2] != 0.0).collect();
    let zz: Vec<f64> = el.iter().map(|&k| r[k].sphere_strain[2]).collect();
    let nu_of = |a: usize| {
        let v: Vec<f64> = el.iter().map(|&k| r[k].sphere_strain[a]).collect();
        slope(&zz, &v).map(|s| -s)
    };
    let (nu_xx, nu_yy) = (nu_of(0), nu_of(1));
    let nu = nu_xx.zip(nu_yy).map(|(a, b)| 0.5 * (a + b));
    // Volume (Eq. 66–68).
    let vols: Vec<&super::Record> = r.iter().filter(|x| x.volume_envelope_m3 > 0.0).collect();
    let mut volume = vec![];
    let (mut alpha, mut alpha_hull) = (None, None);
    if let Some(v0) = vols.first() {
        let nuv = nu.unwrap_or(0.0);
        let el_vol = |s: f64| s * (1.0 - 2.0 * nuv) / e;
        for v in &vols {
            let dv = v.volume_envelope_m3 / v0.volume_envelope_m3 - 1.0;
            let dvh = v.volume_hull_m3 / v0.volume_hull_m3 - 1.0;
            volume.push(VolumePoint {
                strain: v.gauge_strain,
                stress_Pa: v.stress_Pa,
                dv_over_v0: dv,
                dv_over_v0_hull: dvh,
                plastic_dv_over_v0: dv - el_vol(v.stress_Pa),
                area_ideal_m2: (1.0 + el_vol(v.stress_Pa)) * v0.volume_envelope_m3 / v.gauge_height_m,
                area_current_m2: v.volume_envelope_m3 / v.gauge_height_m,
            });
        }
        let (ey, eu) = (a.yield_strain.map(|y| y + a.modulus.strain_shift), strain[iu]);
        if let Some(ey) = ey {
            let sel: Vec<&VolumePoint> = volume.iter().filter(|p| p.strain > ey && p.strain <= eu).collect();
            let mean_alpha = |f: &dyn Fn(&VolumePoint) -> f64| {
                let v: Vec<f64> = sel
                    .iter()
                    .filter_map(|p| {
                        let den = p.strain - p.stress_Pa / e;
                        (den > 1e-4).then(|| (f(p) - el_vol(p.stress_Pa)) / den)
                    })
                    .collect();
                (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
            };
            alpha = mean_alpha(&|p| p.dv_over_v0);
            alpha_hull = mean_alpha(&|p| p.dv_over_v0_hull);
        }
    }
    let pair_to_bond_force = a.yield_strain.and_then(|ys| {
        let y = ys + a.modulus.strain_shift;
        r.iter().find(|x| x.gauge_strain >= y).map(|x| x.pair_to_bond_force).filter(|&v| v > 0.0)
    });
    let c = run.counts;
    Ok(TensileSummary {
        preset: run.params.preset.clone(),
        elements: run.elements,
        E_GPa: e * 1e-9,
        E_r2: a.modulus.r2_max,
        E_reliable: e_reliable,
        proportional_limit_MPa: lim * 1e-6,
        nu,
        nu_xx,
        nu_yy,
        yield_0p2_MPa: a.yield_pa.map(|y| y * 1e-6),
        uts_MPa: stress[iu] * 1e-6,
        uniform_elongation: strain[iu],
        failure_strain: fail,
        failure_fraction: run.params.failure_fraction,
        breaks_tension: c.tension,
        breaks_shear: c.shear,
        reformed: c.reformed,
        removed: c.removed,
        formed: c.formed,
        bonds_initial: run.bonds_initial,
        bonds_final: run.bonds_final,
        coordination: run.coordination,
        alpha,
        alpha_hull,
        volume,
        unloading_GPa: run.unloading.iter().map(|u| (u.from_strain, u.modulus_Pa.map(|m| m * 1e-9))).collect(),
        inertial_number_max: super::loaded_inertial_max(r),
        pair_to_bond_force,
        fracture_z_rel: run.fracture_z_rel,
        fracture_in_gauge: run.fracture_z_rel.map(|z| run.shape.radius2_at(z * run.shape.height).sqrt() <= 1.05 * run.shape.gauge_radius),
        strain_rate_per_s: run.strain_rate_per_s,
        strain_per_transit: {
            let rho = run.params.density_kg_m3 * (1.0 - run.params.void_fraction);
            run.strain_rate_per_s * run.shape.height * run.params.mean_diameter_m / (e / rho).sqrt()
        },
        dt_s: run.dt_s,
        steps: run.steps,
        stop: run.stop.clone(),
        loading_s: run.loading_s,
        ms_per_step: 1e3 * run.loading_s / run.steps.max(1) as f64,
        wall_s: run.wall_s,
        threads: run.threads,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn failure_strain_interpolates_the_crossing() {
        let e = [0.0, 0.1, 0.2, 0.3, 0.4];
        let s = [0.0, 100.0, 200.0, 150.0, 50.0];
        // Below 100 between 0.3 (150) and 0.4 (50): halfway.
        assert!((failure_strain(&e, &s, 0.5).unwrap() - 0.35).abs() < 1e-12);
        assert_eq!(failure_strain(&e, &s, 0.2), None);
    }

    #[test]
    fn trimmed_slope_drops_both_ends() {
        // A line of slope 2 with spoiled ends.
        let mut c: Vec<(f64, f64)> = (0..10).map(|k| (k as f64, 2.0 * k as f64)).collect();
        c[0].1 = 100.0;
        c[9].1 = -100.0;
        assert!((trimmed_slope(&c, 0.1).unwrap() - 2.0).abs() < 1e-12);
        assert!((trimmed_slope(&c, 0.0).unwrap() - 2.0).abs() > 1.0);
    }
}
