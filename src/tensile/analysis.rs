//! One curve, end to end: loading envelope → R² modulus and proportional limit → toe
//! compensation → offset yield, UTS, elongations, fracture → true curve (Eq. 1–2) →
//! hardening rate, Stage-I plateau, Kocks–Mecking and Ramberg–Osgood → serrations.
//!
//! Stage II starts at the end of the plateau when there is one, else at the offset
//! strain (0.2 % plastic), and ends at the UTS (the true curve is valid up to uniform
//! elongation only). The measured strain rate, when the file has a time column, is the
//! slope of engineering strain against time from the proportional limit to the UTS.
//!
//! **A curve without a linear region** (best R² below `r2_min`, e.g. a noisy elastic
//! part): [`analyse_curve`] refuses it; [`analyse_curve_tolerant`] analyses it with the
//! best section's modulus and flags it (`modulus.reliable = false`, `E_reliable` in the
//! summary). What does not depend on E (UTS, uniform elongation, fracture) is then as
//! good as on any curve. The offset yield, the crossing of `S = E (e − offset)` with the
//! curve, moves by `Δσ_y/σ_y ≈ −θ/(E − θ) · ΔE/E` with the hardening rate θ = dS/de at
//! the crossing, so an error of a few per cent in E shifts it far less where θ ≪ E. E,
//! the proportional limit and the CRSS taken from it are not reliable.

use serde::{Deserialize, Serialize};

use super::curve::{to_true, Curve};
use super::hardening::{
    fit_kocks_mecking, fit_ramberg_osgood, hardening_rate, KocksMecking, RambergOsgood, ThetaSample,
};
use super::modulus::{best_modulus, fit_modulus, ModulusFit, ModulusOptions};
use super::properties::{fracture, offset_yield, plateau, uts_index, Fracture, Plateau};
use super::serrations::{analyse, SerrationOptions, Serrations};
use crate::error::{Error, Result};

/// Options of the whole analysis.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
pub struct AnalysisOptions {
    /// The R² procedure.
    #[serde(default)]
    pub modulus: ModulusOptions,
    /// Offset for the proof stress (0.002 = 0.2 %).
    #[serde(default = "d_offset")]
    pub offset_strain: f64,
    /// Single-step drop after the UTS that marks fracture, as a fraction of the UTS.
    #[serde(default = "d_fracture_drop")]
    pub fracture_drop: f64,
    /// Hardening rate below which plastic flow counts as the Stage-I plateau, MPa.
    #[serde(default = "d_plateau")]
    pub plateau_theta_MPa: f64,
    /// Half-width of the local line for dσ/dε, true strain.
    #[serde(default = "d_window")]
    pub theta_half_window: f64,
    /// Serration detection.
    #[serde(default)]
    pub serrations: SerrationOptions,
    /// Noise RMS for serration detection, MPa (default: the elastic fit's residual).
    #[serde(default)]
    pub noise_MPa: Option<f64>,
}

fn d_offset() -> f64 {
    0.002
}
fn d_fracture_drop() -> f64 {
    0.2
}
fn d_plateau() -> f64 {
    2000.0
}
fn d_window() -> f64 {
    5e-4
}

impl Default for AnalysisOptions {
    fn default() -> Self {
        Self {
            modulus: ModulusOptions::default(),
            offset_strain: d_offset(),
            fracture_drop: d_fracture_drop(),
            plateau_theta_MPa: d_plateau(),
            theta_half_window: d_window(),
            serrations: SerrationOptions::default(),
            noise_MPa: None,
        }
    }
}

/// Everything found on one curve (SI; strains as fractions).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct CurveAnalysis {
    /// Points in the loading envelope.
    pub points: usize,
    /// Points removed (unloading/reloading, duplicate strain).
    pub removed_points: usize,
    /// Unloading segments in the file.
    pub unloading_segments: usize,
    /// The R² procedure's result (strains in the file's origin).
    pub modulus: ModulusFit,
    /// 0.2 % offset yield, Pa.
    pub yield_pa: Option<f64>,
    /// Strain at the offset yield (compensated origin).
    pub yield_strain: Option<f64>,
    /// UTS (maximum engineering stress), Pa.
    pub uts_pa: f64,
    /// Uniform elongation: total engineering strain at the UTS (compensated origin).
    pub uniform_elongation: f64,
    /// Its plastic part, e_u − UTS/E.
    pub uniform_plastic_elongation: f64,
    /// Fracture point, if the curve shows one.
    pub fracture: Option<Fracture>,
    /// Stage-I plateau, if any.
    pub plateau: Option<Plateau>,
    /// Kocks–Mecking fit of Stage II.
    pub kocks_mecking: Option<KocksMecking>,
    /// Why there is no Kocks–Mecking fit.
    pub kocks_mecking_error: Option<String>,
    /// Ramberg–Osgood fit of Stage II.
    pub ramberg_osgood: Option<RambergOsgood>,
    /// Why there is no Ramberg–Osgood fit.
    pub ramberg_osgood_error: Option<String>,
    /// Stage-II range of true plastic strain used by both fits.
    pub stage2_plastic_strain: Option<(f64, f64)>,
    /// Hardening-rate samples (plastic region up to UTS).
    pub theta: Vec<ThetaSample>,
    /// Serrated flow.
    pub serrations: Serrations,
    /// Measured strain rate (from the time column), 1/s.
    pub measured_rate_per_s: Option<f64>,
}

fn slope(x: &[f64], y: &[f64]) -> Option<f64> {
    if x.len() < 2 {
        return None;
    }
    let n = x.len() as f64;
    let mx = x.iter().sum::<f64>() / n;
    let my = y.iter().sum::<f64>() / n;
    let sxx: f64 = x.iter().map(|v| (v - mx).powi(2)).sum();
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

fn check_options(opts: &AnalysisOptions) -> Result<()> {
    if !(opts.offset_strain > 0.0 && opts.offset_strain < 0.1) {
        return Err(Error::invalid("offset_strain", format!("{}: expected 0 < offset < 0.1", opts.offset_strain)));
    }
    Ok(())
}

/// Analyse a monotonic curve (see module docs); a curve without a linear region (best
/// R² below `opts.modulus.r2_min`) is an error.
pub fn analyse_curve(c: &Curve, opts: &AnalysisOptions) -> Result<CurveAnalysis> {
    check_options(opts)?;
    let m = fit_modulus(&c.strain, &c.stress, &opts.modulus)?;
    analyse_with(c, opts, m)
}

/// Analyse a monotonic curve; a curve without a linear region is analysed with the best
/// section's modulus and flagged (`modulus.reliable = false`) instead of refused.
pub fn analyse_curve_tolerant(c: &Curve, opts: &AnalysisOptions) -> Result<CurveAnalysis> {
    check_options(opts)?;
    let m = best_modulus(&c.strain, &c.stress, &opts.modulus)?;
    analyse_with(c, opts, m)
}

/// The note for a curve whose modulus is not reliable (`None` when it is); `setting`
/// names where the criterion `r2_min` was set (a scene key or a CLI option).
pub fn unreliable_modulus_note(m: &ModulusFit, r2_min: f64, setting: &str) -> Option<String> {
    (!m.reliable).then(|| {
        format!(
            "no elastic section reaches R² ≥ {r2_min} (best R² {:.4}, from {:.1} to {:.1} MPa): E = {:.1} GPa is the best section's slope and is not reliable, nor are the proportional limit and CRSS taken from it; UTS, elongations and fracture are unaffected, the 0.2 % offset yield uses this E ({setting} = {r2_min}; a value at or below the best R² accepts the section)",
            m.r2_max,
            m.start_stress_pa / 1e6,
            m.proportional_limit_pa / 1e6,
            m.e_pa / 1e9
        )
    })
}

/// Everything after the R² procedure, on its fit `m`.
fn analyse_with(c: &Curve, opts: &AnalysisOptions, m: ModulusFit) -> Result<CurveAnalysis> {
    let e = m.e_pa;
    let sc = c.shifted(m.strain_shift);
    let (yield_pa, yield_strain) = match offset_yield(&sc.strain, &sc.stress, e, opts.offset_strain) {
        Some((s, x)) => (Some(s), Some(x)),
        None => (None, None),
    };
    let iu = uts_index(&sc.stress);
    let uts = sc.stress[iu];
    let eu = sc.strain[iu];
    let frac = fracture(&sc.strain, &sc.stress, e, opts.fracture_drop);
    // True curve up to the UTS; only points with e > −1 (always, after compensation).
    let (eps, sig) = to_true(&sc, iu + 1);
    let theta = hardening_rate(&eps, &sig, e, m.end, iu + 1, opts.theta_half_window);
    let samples: Vec<(f64, f64, f64)> = theta.iter().map(|t| (t.plastic_strain, t.stress_pa, t.theta_pa)).collect();
    let pl = plateau(&samples, opts.plateau_theta_MPa * 1e6);
    let ep_start = pl.map_or(opts.offset_strain, |p| p.end_plastic_strain);
    let stage2: Vec<ThetaSample> = theta.iter().copied().filter(|t| t.plastic_strain >= ep_start).collect();
    let (km, km_err) = if stage2.len() >= 3 {
        match fit_kocks_mecking(&stage2) {
            Ok(k) => (Some(k), None),
            Err(err) => (None, Some(err.to_string())),
        }
    } else {
        (None, Some(format!("{} Stage-II points beyond plastic strain {ep_start:.4}; need ≥ 3", stage2.len())))
    };
    let plastic: Vec<f64> = eps.iter().zip(&sig).map(|(a, b)| a - b / e).collect();
    let (ps2, sg2): (Vec<f64>, Vec<f64>) =
        plastic.iter().zip(&sig).skip(m.end).filter(|(p, _)| **p >= ep_start).map(|(p, s)| (*p, *s)).unzip();
    let (ro, ro_err) = match fit_ramberg_osgood(&ps2, &sg2, ep_start.max(1e-5)) {
        Ok(r) => (Some(r), None),
        Err(err) => (None, Some(err.to_string())),
    };
    let stage2_range = stage2.first().zip(stage2.last()).map(|(a, b)| (a.plastic_strain, b.plastic_strain));
    let noise = opts.noise_MPa.map_or(m.residual_rms_pa, |n| n * 1e6);
    let ser_end = frac.as_ref().map_or(sc.len(), |f| f.index + 1);
    let serrations = analyse(&sc.strain, &sc.stress, m.end, ser_end, noise, &opts.serrations);
    let measured_rate = c.time.as_ref().and_then(|t| {
        let (a, b) = (m.end, iu + 1);
        if b > a + 2 {
            slope(&t[a..b], &c.strain[a..b]).filter(|r| *r > 0.0 && r.is_finite())
        } else {
            None
        }
    });
    Ok(CurveAnalysis {
        points: c.len(),
        removed_points: c.removed,
        unloading_segments: c.unloading_segments,
        modulus: m,
        yield_pa,
        yield_strain,
        uts_pa: uts,
        uniform_elongation: eu,
        uniform_plastic_elongation: eu - uts / e,
        fracture: frac,
        plateau: pl,
        kocks_mecking: km,
        kocks_mecking_error: km_err,
        ramberg_osgood: ro,
        ramberg_osgood_error: ro_err,
        stage2_plastic_strain: stage2_range,
        theta,
        serrations,
        measured_rate_per_s: measured_rate,
    })
}

/// Serration figures of one curve, in report units.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[allow(non_snake_case)]
pub struct SerrationSummary {
    /// Number of stress drops.
    pub count: usize,
    /// Primary drops.
    pub primary: usize,
    /// Secondary drops.
    pub secondary: usize,
    /// Strain at the first drop.
    pub onset_strain: Option<f64>,
    /// Median drop, MPa.
    pub median_drop_MPa: Option<f64>,
    /// Median primary drop, MPa.
    pub median_primary_MPa: Option<f64>,
    /// Median secondary drop, MPa.
    pub median_secondary_MPa: Option<f64>,
    /// Detection threshold, MPa.
    pub threshold_MPa: f64,
    /// Type sequence (`none`, `B`, `A+B`, `B → C+B`, ...).
    #[serde(rename = "type")]
    pub kind: String,
    /// Segments (from strain, to strain, type).
    pub segments: Vec<(f64, f64, String)>,
}

/// The properties of one curve in report units (the keys of `results.json` and of
/// `matpipe tensile analyze --json`).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[allow(non_snake_case)]
pub struct CurveSummary {
    /// Young's modulus, GPa.
    pub E_GPa: f64,
    /// E passed the R² criterion (`false`: the best section's slope, best R² < r2_min).
    #[serde(default = "yes")]
    pub E_reliable: bool,
    /// Proportional limit, MPa.
    pub proportional_limit_MPa: f64,
    /// Maximum R² of the R² procedure.
    pub r2_max: f64,
    /// Lower bound of the elastic fitting section, MPa.
    pub fit_start_MPa: f64,
    /// Toe/preload strain-origin shift.
    pub strain_shift: f64,
    /// Elastic-fit residual RMS, MPa.
    pub noise_MPa: f64,
    /// 0.2 % offset yield, MPa.
    pub yield_0p2_MPa: Option<f64>,
    /// UTS, MPa.
    pub uts_MPa: f64,
    /// Uniform elongation (total engineering strain at the UTS).
    pub uniform_elongation: f64,
    /// Plastic part of the uniform elongation.
    pub uniform_plastic_elongation: f64,
    /// Engineering fracture stress, MPa.
    pub fracture_stress_MPa: Option<f64>,
    /// Total engineering strain at fracture.
    pub fracture_strain: Option<f64>,
    /// Plastic strain at fracture.
    pub fracture_plastic_strain: Option<f64>,
    /// Stage-I plateau stress (true), MPa.
    pub plateau_stress_MPa: Option<f64>,
    /// Plateau strain range, % plastic strain.
    pub plateau_strain_range_percent: Option<f64>,
    /// Kocks–Mecking θ0, MPa.
    pub km_theta0_MPa: Option<f64>,
    /// Kocks–Mecking saturation stress, MPa.
    pub km_saturation_MPa: Option<f64>,
    /// R² of θ(σ).
    pub km_r2: Option<f64>,
    /// RMS stress error of the Voce curve, MPa.
    pub km_rms_MPa: Option<f64>,
    /// Ramberg–Osgood exponent.
    pub ro_n: Option<f64>,
    /// Ramberg–Osgood σ0, MPa.
    pub ro_sigma0_MPa: Option<f64>,
    /// RMS stress error of Ramberg–Osgood, MPa.
    pub ro_rms_MPa: Option<f64>,
    /// Why a hardening fit is missing.
    pub hardening_notes: Vec<String>,
    /// Serrations.
    pub serrations: SerrationSummary,
    /// Points in the loading envelope.
    pub points: usize,
    /// Points removed from the envelope.
    pub removed_points: usize,
    /// Unloading segments seen.
    pub unloading_segments: usize,
    /// Measured strain rate, 1/s.
    pub measured_rate_per_s: Option<f64>,
}

fn yes() -> bool {
    true
}

impl CurveAnalysis {
    /// The summary in report units.
    pub fn summary(&self) -> CurveSummary {
        let mpa = |x: f64| x / 1e6;
        let s = &self.serrations;
        let mut notes = Vec::new();
        if let Some(e) = &self.kocks_mecking_error {
            notes.push(format!("Kocks–Mecking: {e}"));
        }
        if let Some(e) = &self.ramberg_osgood_error {
            notes.push(format!("Ramberg–Osgood: {e}"));
        }
        CurveSummary {
            E_GPa: self.modulus.e_pa / 1e9,
            E_reliable: self.modulus.reliable,
            proportional_limit_MPa: mpa(self.modulus.proportional_limit_pa),
            r2_max: self.modulus.r2_max,
            fit_start_MPa: mpa(self.modulus.start_stress_pa),
            strain_shift: self.modulus.strain_shift,
            noise_MPa: mpa(self.modulus.residual_rms_pa),
            yield_0p2_MPa: self.yield_pa.map(mpa),
            uts_MPa: mpa(self.uts_pa),
            uniform_elongation: self.uniform_elongation,
            uniform_plastic_elongation: self.uniform_plastic_elongation,
            fracture_stress_MPa: self.fracture.as_ref().map(|f| mpa(f.stress_pa)),
            fracture_strain: self.fracture.as_ref().map(|f| f.strain),
            fracture_plastic_strain: self.fracture.as_ref().map(|f| f.plastic_strain),
            plateau_stress_MPa: self.plateau.map(|p| mpa(p.stress_pa)),
            plateau_strain_range_percent: self.plateau.map(|p| 100.0 * p.range()),
            km_theta0_MPa: self.kocks_mecking.as_ref().map(|k| mpa(k.theta0_pa)),
            km_saturation_MPa: self.kocks_mecking.as_ref().map(|k| mpa(k.saturation_pa)),
            km_r2: self.kocks_mecking.as_ref().map(|k| k.r2),
            km_rms_MPa: self.kocks_mecking.as_ref().map(|k| mpa(k.rms_pa)),
            ro_n: self.ramberg_osgood.as_ref().map(|r| r.n),
            ro_sigma0_MPa: self.ramberg_osgood.as_ref().map(|r| mpa(r.sigma0_pa)),
            ro_rms_MPa: self.ramberg_osgood.as_ref().map(|r| mpa(r.rms_pa)),
            hardening_notes: notes,
            serrations: SerrationSummary {
                count: s.drops.len(),
                primary: s.drops.iter().filter(|d| d.primary).count(),
                secondary: s.drops.iter().filter(|d| !d.primary).count(),
                onset_strain: s.onset_strain,
                median_drop_MPa: s.median_drop_pa.map(mpa),
                median_primary_MPa: s.median_primary_pa.map(mpa),
                median_secondary_MPa: s.median_secondary_pa.map(mpa),
                threshold_MPa: mpa(s.threshold_pa),
                kind: s.kind.clone(),
                segments: s.segments.iter().map(|g| (g.from_strain, g.to_strain, g.kind.clone())).collect(),
            },
            points: self.points,
            removed_points: self.removed_points,
            unloading_segments: self.unloading_segments,
            measured_rate_per_s: self.measured_rate_per_s,
        }
    }
}
