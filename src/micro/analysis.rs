//! A map's complete statistics: segmentation, twin merging, size and shape
//! distributions with and without twins, boundary character, texture and the Taylor
//! factor. This is what `matpipe micro ebsd` prints and what the stage reports.
//!
//! Choices: size and shape statistics use all grains (border grains included unless
//! `exclude_border`); Σ3/Σ9 fractions are boundary-length fractions of all grain
//! boundaries of the segmentation (before merging); the misorientation histogram is a
//! number fraction of grain boundaries (seed Fig. 28a); the Taylor factor is the
//! area-weighted mean over the grains of the segmentation (each twin with its own
//! orientation), for uniaxial tension along `loading_axis` (map frame).

use std::time::Instant;

use super::csl::Csl;
use super::ebsd::EbsdMap;
use super::grains::{merge_twins, segment, Boundary, Grain, Merged, SegmentParams, Segmentation};
use super::mackenzie;
use super::stats::{self, ellipse, LogNormal};
use super::taylor::mean_taylor_factor;
use super::texture::fibre_strength;
use crate::error::{Error, Result};

/// Analysis settings.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct AnalysisParams {
    /// Segmentation.
    pub segment: SegmentParams,
    /// Leave border grains out of the size/shape statistics.
    pub exclude_border: bool,
    /// Tensile axis in the map frame.
    pub loading_axis: [f64; 3],
}

impl Default for AnalysisParams {
    fn default() -> Self {
        Self { segment: SegmentParams::default(), exclude_border: false, loading_axis: [1.0, 0.0, 0.0] }
    }
}

/// Size and shape statistics of one set of grains.
#[derive(Debug, Clone, serde::Serialize)]
pub struct SetStats {
    pub grains: usize,
    pub mean_ecd_um: f64,
    pub median_ecd_um: f64,
    pub ecd_lognormal: LogNormal,
    pub mean_area_um2: f64,
    pub mean_aspect_ratio: f64,
    #[serde(skip)]
    pub ecd_um: Vec<f64>,
    #[serde(skip)]
    pub area_um2: Vec<f64>,
    #[serde(skip)]
    pub aspect: Vec<f64>,
    #[serde(skip)]
    pub major_axis_deg: Vec<f64>,
}

fn set_stats(grains: &[Grain], step: [f64; 2], exclude_border: bool, file: &std::path::Path, what: &str) -> Result<SetStats> {
    let used: Vec<&Grain> = grains.iter().filter(|g| !(exclude_border && g.border)).collect();
    if used.len() < 2 {
        return Err(Error::input(
            file,
            None,
            None,
            format!("only {} grain(s) {what}; size statistics need at least 2 (lower the threshold or min_grain_px, or use a larger map)", used.len()),
        ));
    }
    let ecd: Vec<f64> = used.iter().map(|g| g.ecd_um()).collect();
    let area: Vec<f64> = used.iter().map(|g| g.area_um2).collect();
    let el: Vec<(f64, f64, f64, f64)> = used.iter().map(|g| ellipse(g.pixels, &g.sums, step)).collect();
    let aspect: Vec<f64> = el.iter().map(|e| e.0).collect();
    let ang: Vec<f64> = el.iter().map(|e| e.1).collect();
    let ln = LogNormal::fit(&ecd).map_err(|e| Error::input(file, None, None, format!("grain sizes {what}: {e}")))?;
    Ok(SetStats {
        grains: used.len(),
        mean_ecd_um: stats::mean(&ecd),
        median_ecd_um: stats::median(&ecd),
        ecd_lognormal: ln,
        mean_area_um2: stats::mean(&area),
        mean_aspect_ratio: stats::mean(&aspect),
        ecd_um: ecd,
        area_um2: area,
        aspect,
        major_axis_deg: ang,
    })
}

/// Boundary character.
#[derive(Debug, Clone, serde::Serialize)]
pub struct BoundaryStats {
    pub total_length_um: f64,
    pub sigma3_length_fraction: f64,
    pub sigma9_length_fraction: f64,
    pub sigma3_number_fraction: f64,
    pub sigma9_number_fraction: f64,
}

fn boundary_stats(b: &[Boundary]) -> BoundaryStats {
    let tot: f64 = b.iter().map(|b| b.length_um).sum();
    let len = |c: Csl| b.iter().filter(|b| b.csl == Some(c)).map(|b| b.length_um).sum::<f64>();
    let num = |c: Csl| b.iter().filter(|b| b.csl == Some(c)).count() as f64;
    let n = b.len().max(1) as f64;
    let t = if tot > 0.0 { tot } else { 1.0 };
    BoundaryStats {
        total_length_um: tot,
        sigma3_length_fraction: len(Csl::Sigma3) / t,
        sigma9_length_fraction: len(Csl::Sigma9) / t,
        sigma3_number_fraction: num(Csl::Sigma3) / n,
        sigma9_number_fraction: num(Csl::Sigma9) / n,
    }
}

/// Misorientation-angle histogram bin edges, degrees (2.5° bins to 65°).
pub fn misorientation_edges() -> Vec<f64> {
    stats::edges(0.0, 65.0, 26)
}

/// Everything measured on a map.
#[derive(Debug, Clone)]
pub struct Analysis {
    pub seg: Segmentation,
    pub merged: Merged,
    /// Statistics of the segmented grains (twins are grains of their own).
    pub with_twins: SetStats,
    /// Statistics of the parent grains (twin boundaries removed).
    pub twins_merged: SetStats,
    pub boundaries: BoundaryStats,
    pub indexed_fraction: f64,
    pub taylor_factor: f64,
    /// Fibre strengths along the loading axis (m.r.d.): ⟨111⟩, ⟨100⟩, ⟨111⟩+⟨100⟩.
    pub fibre_mrd: (f64, f64, f64),
    /// Number fraction per bin of [`misorientation_edges`], all boundaries.
    pub mis_hist: Vec<f64>,
    /// The same with twin boundaries removed (parent grains).
    pub mis_hist_twins_excluded: Vec<f64>,
    /// Mackenzie probabilities on the same bins.
    pub mackenzie: Vec<f64>,
    /// L2 distance of `mis_hist_twins_excluded` from Mackenzie.
    pub mackenzie_l2: f64,
    pub wall_s: f64,
}

/// Analyse a map.
pub fn analyse(map: &EbsdMap, prm: &AnalysisParams) -> Result<Analysis> {
    let t0 = Instant::now();
    let seg = segment(map, &prm.segment)?;
    let merged = merge_twins(&seg);
    let with_twins = set_stats(&seg.grains, seg.step_um, prm.exclude_border, &map.source, "after segmentation")?;
    let twins_merged = set_stats(&merged.parents, seg.step_um, prm.exclude_border, &map.source, "after merging twins")?;
    let boundaries = boundary_stats(&seg.boundaries);
    let qs: Vec<_> = seg.grains.iter().map(|g| g.orientation).collect();
    let w: Vec<f64> = seg.grains.iter().map(|g| g.area_um2).collect();
    let taylor_factor = mean_taylor_factor(&qs, Some(&w), prm.loading_axis)?;
    let fibre_mrd = fibre_strength(&qs, &w, prm.loading_axis);
    let e = misorientation_edges();
    let angles: Vec<f64> = seg.boundaries.iter().map(|b| b.angle_deg).collect();
    let mis_hist = stats::histogram(&angles, None, &e);
    let angles_m: Vec<f64> = merged.boundaries.iter().map(|b| b.angle_deg).collect();
    let mis_hist_twins_excluded = stats::histogram(&angles_m, None, &e);
    let mk = mackenzie::bin_probabilities(&e);
    let mackenzie_l2 = stats::l2(&mis_hist_twins_excluded, &mk);
    Ok(Analysis {
        indexed_fraction: map.indexed_fraction(),
        seg,
        merged,
        with_twins,
        twins_merged,
        boundaries,
        taylor_factor,
        fibre_mrd,
        mis_hist,
        mis_hist_twins_excluded,
        mackenzie: mk,
        mackenzie_l2,
        wall_s: t0.elapsed().as_secs_f64(),
    })
}

impl Analysis {
    /// The summary printed by `matpipe micro ebsd --json` (keys of the issue).
    pub fn summary_json(&self, exclude_twins: bool) -> serde_json::Value {
        let s = if exclude_twins { &self.twins_merged } else { &self.with_twins };
        serde_json::json!({
            "grains": s.grains,
            "mean_ecd_um": s.mean_ecd_um,
            "median_ecd_um": s.median_ecd_um,
            "ecd_lognormal": { "mu": s.ecd_lognormal.mu, "sigma": s.ecd_lognormal.sigma },
            "mean_aspect_ratio": s.mean_aspect_ratio,
            "sigma3_length_fraction": self.boundaries.sigma3_length_fraction,
            "sigma9_length_fraction": self.boundaries.sigma9_length_fraction,
            "indexed_fraction": self.indexed_fraction,
            "taylor_factor": self.taylor_factor,
            "twins_excluded": exclude_twins,
            "wall_s": self.wall_s,
        })
    }
}
