//! The `micro` pipeline stage.
//!
//! Scene table `[micro]` (all keys optional):
//!
//! | key | default | meaning |
//! |---|---|---|
//! | `map` | `data/micro/defdap_ni_superalloy/testDataEBSD.cpr` | EBSD map (.ang, .ctf, .cpr/.crc, column text .txt/.csv/.tsv/.dat) |
//! | `columns` | from the header line | column text: the file's columns, e.g. `"phi1,Phi,phi2,x,y,phase"` ([`super::ebsd::columns`]) |
//! | `angles` | from the header names | column text: Euler-angle unit, `"rad"` or `"deg"` |
//! | `decimal` | `"point"` | column text: `"comma"` for a decimal comma |
//! | `euler_frame` | `"map"` | column text: `"tsl"` for OIM's Euler frame (rotated 90° as in .ang) |
//! | `phase` | all | phase name to analyse |
//! | `threshold_deg` | 15 | segmentation threshold, ° |
//! | `min_grain_px` | 5 | smallest grain, points |
//! | `min_ci` | none | minimum CI (.ang) |
//! | `max_mad_deg` | none | maximum MAD, ° (Oxford) |
//! | `fill_passes` | 3 | passes of filling unindexed gaps before segmentation (0 = none) |
//! | `exclude_border_grains` | false | leave border grains out of size/shape statistics |
//! | `loading_axis` | `[1, 0, 0]` | tensile axis in the map frame (x right, y down) |
//! | `tess_grains` | 200 | grains of the 3-D polycrystal (0: no tessellation) |
//! | `tess_periodic` | true | periodic box |
//! | `tess_iterations` | 24 | fit iterations |
//! | `tess_voxels_per_grain` | 400 | fit resolution |
//! | `tess_swaps_per_grain` | 100 | orientation swaps tried per grain |
//!
//! Outputs: `results.json` (with the top-level `taylor_factor` the tensile stage
//! reads), `grains.csv|parquet` (2-D grains), `misorientation.csv`, `fit_history.csv`,
//! `sections.csv`, `grains3d.csv|parquet` and `polycrystal.json` (the 3-D grains and
//! the lookup, see [`super::tessellation`]), and the PNG/SVG figures.

use std::path::Path;
use std::time::Instant;

use rand::SeedableRng;
use serde::{Deserialize, Serialize};

use super::analysis::{analyse, misorientation_edges, Analysis, AnalysisParams};
use super::ebsd;
use super::grains::SegmentParams;
use super::orientation::to_bunge;
use super::plots::{grain_map, ipf_map, step_series};
use super::quat::Quat;
use super::stats::{self, ellipse};
use super::taylor::{mean_taylor_factor, taylor_factor_crystal};
use super::tessellation::{assign, fit, Polycrystal};
use super::texture::{inverse_pole_figure, pole_figure, triangle_outline};
use crate::error::{Error, Result};
use crate::io::{read_json, write_json, write_table, Table};
use crate::pipeline::{normalise, Configured, Dep, ReportContext, RunContext, Scene, Stage};
use crate::plot::{Plot, Series};
use crate::report::{fmt_sig, Block, Comparison};

fn d_map() -> String {
    "data/micro/defdap_ni_superalloy/testDataEBSD.cpr".into()
}
fn d_thr() -> f64 {
    15.0
}
fn d_min_px() -> usize {
    5
}
fn d_fill() -> usize {
    3
}
fn d_axis() -> [f64; 3] {
    [1.0, 0.0, 0.0]
}
fn d_grains() -> usize {
    200
}
fn d_true() -> bool {
    true
}
fn d_iter() -> usize {
    24
}
fn d_vpg() -> usize {
    400
}
fn d_swaps() -> usize {
    100
}

/// `[micro]` parameters.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Params {
    #[serde(default = "d_map")]
    pub map: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub columns: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub angles: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub decimal: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub euler_frame: Option<String>,
    #[serde(default)]
    pub phase: Option<String>,
    #[serde(default = "d_thr")]
    pub threshold_deg: f64,
    #[serde(default = "d_min_px")]
    pub min_grain_px: usize,
    #[serde(default)]
    pub min_ci: Option<f64>,
    #[serde(default)]
    pub max_mad_deg: Option<f64>,
    #[serde(default = "d_fill")]
    pub fill_passes: usize,
    #[serde(default)]
    pub exclude_border_grains: bool,
    #[serde(default = "d_axis")]
    pub loading_axis: [f64; 3],
    #[serde(default = "d_grains")]
    pub tess_grains: usize,
    #[serde(default = "d_true")]
    pub tess_periodic: bool,
    #[serde(default = "d_iter")]
    pub tess_iterations: usize,
    #[serde(default = "d_vpg")]
    pub tess_voxels_per_grain: usize,
    #[serde(default = "d_swaps")]
    pub tess_swaps_per_grain: usize,
}

/// The `micro` stage.
pub struct MicroStage;

/// The column-text options of `p`; `Err((key, message))` names the scene key.
fn text_options(p: &Params) -> std::result::Result<ebsd::TextOptions, (&'static str, String)> {
    Ok(ebsd::TextOptions {
        columns: p.columns.as_deref().map(ebsd::columns::parse_columns).transpose().map_err(|m| ("micro.columns", m))?,
        angles: p.angles.as_deref().map(ebsd::AngleUnit::parse).transpose().map_err(|m| ("micro.angles", m))?,
        decimal_comma: p.decimal.as_deref().map(ebsd::columns::parse_decimal).transpose().map_err(|m| ("micro.decimal", m))?.unwrap_or(false),
        frame: p.euler_frame.as_deref().map(ebsd::EulerFrame::parse).transpose().map_err(|m| ("micro.euler_frame", m))?,
    })
}

/// Resolve a phase name to its id on `map` (error naming the file and the phases).
pub fn phase_id(map: &ebsd::EbsdMap, name: &str) -> Result<u32> {
    map.phase_by_name(name).map(|p| p.id).ok_or_else(|| {
        let names: Vec<&str> = map.phases.iter().map(|p| p.name.as_str()).collect();
        Error::input(&map.source, None, Some("phase"), format!("unknown phase `{name}`; the map has: {}", names.join(", ")))
    })
}

impl Stage for MicroStage {
    fn name(&self) -> &'static str {
        "micro"
    }
    fn summary(&self) -> &'static str {
        "EBSD map → grains, twins, statistics, Taylor factor, fitted 3-D Laguerre polycrystal"
    }
    fn deps(&self) -> &'static [Dep] {
        &[]
    }
    fn configure(&self, scene: &Scene) -> Result<Configured> {
        let p: Params = scene.section("micro")?;
        let map = scene.input_path("micro.map", &p.map)?;
        let mut inputs = vec![map.clone()];
        let ext = map.extension().map(|e| e.to_string_lossy().to_ascii_lowercase()).unwrap_or_default();
        if ext == "cpr" || ext == "crc" {
            let other = map.with_extension(if ext == "cpr" { "crc" } else { "cpr" });
            if !other.exists() {
                return Err(scene.error("micro.map", format!("{} needs its companion {}", map.display(), other.display())));
            }
            inputs.push(other);
        }
        let topt = text_options(&p).map_err(|(k, m)| scene.error(k, m))?;
        let text_ext = ebsd::TEXT_EXTENSIONS.contains(&ext.as_str());
        if topt.declares_text_options() && topt.columns.is_none() && !text_ext {
            return Err(scene.error(
                "micro.map",
                format!("{}: `angles`, `decimal` and `euler_frame` apply to column text (.txt, .csv, .tsv, .dat, or declared `columns`)", map.display()),
            ));
        }
        scene.check_range("micro.threshold_deg", p.threshold_deg, 0.5, 62.0, "°")?;
        scene.check_range("micro.min_grain_px", p.min_grain_px as f64, 1.0, 1e6, "points")?;
        scene.check_range("micro.fill_passes", p.fill_passes as f64, 0.0, 100.0, "passes")?;
        if p.tess_grains != 0 {
            scene.check_range("micro.tess_grains", p.tess_grains as f64, 2.0, 200_000.0, "grains")?;
            scene.check_range("micro.tess_iterations", p.tess_iterations as f64, 1.0, 1000.0, "")?;
            scene.check_range("micro.tess_voxels_per_grain", p.tess_voxels_per_grain as f64, 27.0, 1e5, "voxels")?;
        }
        let n = p.loading_axis.iter().map(|v| v * v).sum::<f64>().sqrt();
        if !(n > 0.0 && n.is_finite()) {
            return Err(scene.error("micro.loading_axis", "expected a non-zero direction [x, y, z]"));
        }
        Ok(Configured { params: normalise(&p), inputs })
    }

    fn run(&self, cfg: &Configured, ctx: &mut RunContext<'_>) -> Result<()> {
        let p: Params = serde_json::from_value(cfg.params.clone()).map_err(|e| Error::stage("micro", e.to_string()))?;
        let out = ctx.out_dir.clone();
        let t0 = Instant::now();
        let topt = text_options(&p).map_err(|(k, m)| Error::stage("micro", format!("{k}: {m}")))?;
        let map = ebsd::read_with(&cfg.inputs[0], &topt)?;
        let t_read = t0.elapsed().as_secs_f64();
        let phase = p.phase.as_deref().map(|n| phase_id(&map, n)).transpose()?;
        let aprm = AnalysisParams {
            segment: SegmentParams { threshold_deg: p.threshold_deg, min_grain_px: p.min_grain_px, phase, min_ci: p.min_ci, max_mad: p.max_mad_deg, fill_passes: p.fill_passes },
            exclude_border: p.exclude_border_grains,
            loading_axis: p.loading_axis,
        };
        let a = analyse(&map, &aprm)?;
        ctx.note(&format!("{} points, {} grains ({} after merging twins), M = {:.3}", map.len(), a.with_twins.grains, a.twins_merged.grains, a.taylor_factor));
        write_grain_outputs(&out, &map, &a)?;
        // known-answer Taylor factors
        let tk = Instant::now();
        let m100 = taylor_factor_crystal([0.0, 0.0, 1.0])?;
        let m110 = taylor_factor_crystal([1.0, 1.0, 0.0])?;
        let m111 = taylor_factor_crystal([1.0, 1.0, 1.0])?;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(ctx.seed ^ 0x7a11_0e);
        let rq: Vec<Quat> = (0..2000).map(|_| Quat::random(&mut rng)).collect();
        let m_random = mean_taylor_factor(&rq, None, [0.0, 0.0, 1.0])?;
        let t_taylor = tk.elapsed().as_secs_f64();
        // tessellation
        let mut tess_json = serde_json::Value::Null;
        if p.tess_grains > 0 {
            tess_json = run_tessellation(&p, &a, &out, ctx)?;
        }
        let s = |x: &super::analysis::SetStats| {
            serde_json::json!({
                "grains": x.grains, "mean_ecd_um": x.mean_ecd_um, "median_ecd_um": x.median_ecd_um,
                "ecd_lognormal": {"mu": x.ecd_lognormal.mu, "sigma": x.ecd_lognormal.sigma},
                "mean_area_um2": x.mean_area_um2, "mean_aspect_ratio": x.mean_aspect_ratio,
            })
        };
        let res = serde_json::json!({
            "taylor_factor": a.taylor_factor,
            "loading_axis": p.loading_axis,
            "map": {
                "file": p.map, "points": map.len(), "rows": map.rows(), "step_x_um": map.step_x_um, "step_y_um": map.step_y_um,
                "grid": format!("{:?}", map.grid), "phases": map.phases.iter().map(|ph| ph.name.clone()).collect::<Vec<_>>(),
                "frame": map.frame_note, "indexed_fraction": a.indexed_fraction, "analysed_points": a.seg.valid_points,
            },
            "with_twins": s(&a.with_twins),
            "twins_merged": s(&a.twins_merged),
            "boundaries": a.boundaries,
            "fibre_mrd": {"111": a.fibre_mrd.0, "100": a.fibre_mrd.1, "111_100": a.fibre_mrd.2},
            "mackenzie_l2_twins_excluded": a.mackenzie_l2,
            "taylor_known": {"M_100": m100, "M_110": m110, "M_111": m111, "M_random_2000": m_random},
            "tessellation": tess_json,
            "wall_s": {"read": t_read, "analysis": a.wall_s, "taylor_checks": t_taylor, "total": t0.elapsed().as_secs_f64()},
        });
        write_json(&out.join("results.json"), &res)
    }

    fn report(&self, ctx: &ReportContext<'_>) -> Result<Vec<Block>> {
        let r: serde_json::Value = read_json(&ctx.out_dir.join("results.json"))?;
        let f = |v: &serde_json::Value| v.as_f64().unwrap_or(f64::NAN);
        let mut b = Vec::new();
        b.push(Block::Text(format!(
            "Map {} ({} points, {} grid, step {} µm; {}); indexed fraction {:.3}. Grains by a {}° disorientation threshold; Σ3/Σ9 by the Brandon criterion.",
            r["map"]["file"].as_str().unwrap_or("?"),
            r["map"]["points"],
            r["map"]["grid"].as_str().unwrap_or("?"),
            f(&r["map"]["step_x_um"]),
            r["map"]["frame"].as_str().unwrap_or(""),
            f(&r["map"]["indexed_fraction"]),
            ctx.scene.section::<Params>("micro").map(|p| p.threshold_deg).unwrap_or(15.0)
        )));
        let row = |k: &str, set: &str| -> Vec<String> {
            let s = &r[set];
            vec![
                k.to_owned(),
                s["grains"].to_string(),
                fmt_sig(f(&s["mean_ecd_um"]), 4),
                fmt_sig(f(&s["median_ecd_um"]), 4),
                fmt_sig(f(&s["ecd_lognormal"]["mu"]), 4),
                fmt_sig(f(&s["ecd_lognormal"]["sigma"]), 4),
                fmt_sig(f(&s["mean_aspect_ratio"]), 4),
            ]
        };
        b.push(Block::Table {
            caption: "Grain statistics with twins as grains and with Σ3/Σ9 twins merged into their parents (seed Fig. 6, 26)".into(),
            header: ["set", "grains", "mean ECD (µm)", "median ECD (µm)", "log-normal μ", "log-normal σ", "mean aspect ratio"].map(String::from).to_vec(),
            rows: vec![row("with twins", "with_twins"), row("twins merged", "twins_merged")],
        });
        let bd = &r["boundaries"];
        b.push(Block::Table {
            caption: "Boundary character (fractions of grain-boundary length and number)".into(),
            header: ["Σ3 length", "Σ9 length", "Σ3 number", "Σ9 number", "fibre ⟨111⟩ (m.r.d.)", "fibre ⟨100⟩ (m.r.d.)", "fibre ⟨111⟩+⟨100⟩ (m.r.d.)"].map(String::from).to_vec(),
            rows: vec![vec![
                fmt_sig(f(&bd["sigma3_length_fraction"]), 3),
                fmt_sig(f(&bd["sigma9_length_fraction"]), 3),
                fmt_sig(f(&bd["sigma3_number_fraction"]), 3),
                fmt_sig(f(&bd["sigma9_number_fraction"]), 3),
                fmt_sig(f(&r["fibre_mrd"]["111"]), 3),
                fmt_sig(f(&r["fibre_mrd"]["100"]), 3),
                fmt_sig(f(&r["fibre_mrd"]["111_100"]), 3),
            ]],
        });
        let tk = &r["taylor_known"];
        b.push(Block::Comparisons {
            caption: "Taylor factor (full constraints, {111}⟨110⟩, uniaxial tension)".into(),
            rows: vec![
                // The map's M against the random-texture value: within 5 % the texture is weak
                // and the seed's M = 3.06 in Eq. 4 holds (M spans √6 = 2.45 to 3.67 over the
                // single-crystal orientations). The single-crystal values are exact (Bishop–Hill
                // vertex stresses; the linear programme meets them to 1e-9): 0.1 %. The mean of
                // 2000 random orientations has a standard error of about 0.2 %: 2 %.
                Comparison::new("M of the map (area-weighted over grains)", "", f(&r["taylor_factor"]), Some(3.06), "random FCC texture, seed eq. 4; within 5 % (weak texture)").within(0.05),
                Comparison::new("M single crystal ⟨100⟩", "", f(&tk["M_100"]), Some(6f64.sqrt()), "Bishop–Hill, √6; within 0.1 % (exact value)").within(0.001),
                Comparison::new("M single crystal ⟨110⟩", "", f(&tk["M_110"]), Some(1.5 * 6f64.sqrt()), "Bishop–Hill, 3√6/2; within 0.1 % (exact value)").within(0.001),
                Comparison::new("M single crystal ⟨111⟩", "", f(&tk["M_111"]), Some(1.5 * 6f64.sqrt()), "Bishop–Hill, 3√6/2; within 0.1 % (exact value)").within(0.001),
                Comparison::new("M random texture (2000 orientations)", "", f(&tk["M_random_2000"]), Some(3.06), "Taylor 1938; Bishop–Hill 1951; within 2 % (sampling of 2000 orientations, s.e. ≈ 0.2 %)").within(0.02),
            ],
        });
        for (img, cap) in [
            ("ipf_map_x.png", "Orientation map coloured by the inverse pole figure of the map x axis (loading direction default), grain boundaries black (seed Fig. 5, 25)"),
            ("grain_map.png", "Parent grains (twins merged), general boundaries black, Σ3 red, Σ9 blue (seed Fig. 25)"),
            ("ecd_distribution.png", "Equivalent-circle diameter distributions with log-normal fits (seed Fig. 6a, 26a)"),
            ("area_distribution.png", "Grain area distributions (seed Fig. 26a)"),
            ("shape_distribution.png", "Best-fit ellipse aspect ratio (seed Fig. 26b)"),
            ("major_axis_distribution.png", "Best-fit ellipse major-axis angle (seed Fig. 26b)"),
            ("pole_figure_100.png", "{100} pole figure (grain mean orientations; seed Fig. 7, 27)"),
            ("pole_figure_110.png", "{110} pole figure"),
            ("pole_figure_111.png", "{111} pole figure"),
            ("ipf_loading.png", "Inverse pole figure of the loading direction (seed Fig. 7, 27)"),
            ("misorientation.png", "Boundary misorientation angles (number fraction) against the Mackenzie distribution (seed Fig. 8, 28a)"),
            ("misorientation_axes.png", "Misorientation axes of high-angle boundaries in the standard triangle (seed Fig. 28b–d)"),
        ] {
            if ctx.out_dir.join(img).exists() {
                b.push(Block::Image { path: img.into(), caption: cap.into() });
            }
        }
        let t = &r["tessellation"];
        if !t.is_null() {
            b.push(Block::Heading("3-D Laguerre polycrystal".into()));
            b.push(Block::Comparisons {
                caption: "Sections of the 3-D tessellation against the measured (twins merged) map".into(),
                rows: vec![
                    // The tessellation is fitted to this sample, so its sections should give the
                    // sample's mean and median to 10 % (a shift the stage's own KS threshold of 0.1
                    // allows) and its log-normal σ to 15 %.
                    Comparison::new("section mean ECD", "µm", f(&t["section_mean_ecd_um"]), Some(f(&r["twins_merged"]["mean_ecd_um"])), "measured map, twins merged (the fit's target); within 10 %").within(0.10),
                    Comparison::new("section median ECD", "µm", f(&t["section_median_ecd_um"]), Some(f(&r["twins_merged"]["median_ecd_um"])), "measured map, twins merged (the fit's target); within 10 %").within(0.10),
                    Comparison::new("section log-normal σ", "", f(&t["section_lognormal_sigma"]), Some(f(&r["twins_merged"]["ecd_lognormal"]["sigma"])), "measured map, twins merged (the fit's target); within 15 %").within(0.15),
                ],
            });
            b.push(Block::Table {
                caption: "Fit quality and cost".into(),
                header: ["grains", "box edge (µm)", "KS distance", "L2 distance", "iterations", "fit wall time (s)", "MDF L2 before → after", "ODF L2 before → after", "assignment wall time (s)"].map(String::from).to_vec(),
                rows: vec![vec![
                    t["grains"].to_string(),
                    fmt_sig(f(&t["box_um"]), 4),
                    fmt_sig(f(&t["ks_distance"]), 3),
                    fmt_sig(f(&t["l2_distance"]), 3),
                    t["iterations"].to_string(),
                    fmt_sig(f(&t["fit_wall_s"]), 3),
                    format!("{} → {}", fmt_sig(f(&t["mdf_l2_before"]), 3), fmt_sig(f(&t["mdf_l2_after"]), 3)),
                    format!("{} → {}", fmt_sig(f(&t["odf_l2_before"]), 3), fmt_sig(f(&t["odf_l2_after"]), 3)),
                    fmt_sig(f(&t["assign_wall_s"]), 3),
                ]],
            });
            if f(&t["ks_distance"]) > 0.1 {
                b.push(Block::Warning(format!("the 3-D sections differ from the measured distribution by KS = {:.3}; raise tess_iterations or tess_grains", f(&t["ks_distance"]))));
            }
            for (img, cap) in [
                ("sections_vs_measured.png", "Cumulative distribution of section ECDs: 3-D tessellation against the measured map"),
                ("fit_convergence.png", "Fit convergence: KS and L2 distances against iteration (wall time in fit_history.csv)"),
                ("mdf_matching.png", "Misorientation distribution of the 3-D grains before and after orientation swapping, against the map (twins excluded)"),
            ] {
                if ctx.out_dir.join(img).exists() {
                    b.push(Block::Image { path: img.into(), caption: cap.into() });
                }
            }
        }
        let w = &r["wall_s"];
        b.push(Block::Text(format!(
            "Time spent: reading {} s, segmentation and statistics {} s, Taylor checks {} s, total {} s.",
            fmt_sig(f(&w["read"]), 3),
            fmt_sig(f(&w["analysis"]), 3),
            fmt_sig(f(&w["taylor_checks"]), 3),
            fmt_sig(f(&w["total"]), 3)
        )));
        Ok(b)
    }
}

fn write_grain_outputs(out: &Path, map: &ebsd::EbsdMap, a: &Analysis) -> Result<()> {
    let g = &a.seg.grains;
    let el: Vec<(f64, f64, f64, f64)> = g.iter().map(|g| ellipse(g.pixels, &g.sums, a.seg.step_um)).collect();
    let eu: Vec<[f64; 3]> = g.iter().map(|g| to_bunge(&g.orientation).map(f64::to_degrees)).collect();
    let t = Table::new()
        .i64("id", g.iter().map(|g| g.id as i64).collect())
        .i64("parent", a.merged.parent_of.iter().map(|&p| p as i64).collect())
        .i64("phase", g.iter().map(|g| g.phase as i64).collect())
        .i64("points", g.iter().map(|g| g.pixels as i64).collect())
        .f64("area_um2", g.iter().map(|g| g.area_um2).collect())
        .f64("ecd_um", g.iter().map(|g| g.ecd_um()).collect())
        .f64("aspect_ratio", el.iter().map(|e| e.0).collect())
        .f64("major_axis_deg", el.iter().map(|e| e.1).collect())
        .f64("centroid_x_um", g.iter().map(|g| g.centroid()[0]).collect())
        .f64("centroid_y_um", g.iter().map(|g| g.centroid()[1]).collect())
        .i64("border", g.iter().map(|g| g.border as i64).collect())
        .f64("phi1_deg", eu.iter().map(|e| e[0]).collect())
        .f64("Phi_deg", eu.iter().map(|e| e[1]).collect())
        .f64("phi2_deg", eu.iter().map(|e| e[2]).collect());
    write_table(&out.join("grains"), &t)?;
    let e = misorientation_edges();
    let mid: Vec<f64> = e.windows(2).map(|w| 0.5 * (w[0] + w[1])).collect();
    write_table(
        &out.join("misorientation"),
        &Table::new()
            .f64("angle_mid_deg", mid.clone())
            .f64("fraction_all", a.mis_hist.clone())
            .f64("fraction_twins_excluded", a.mis_hist_twins_excluded.clone())
            .f64("mackenzie", a.mackenzie.clone()),
    )?;
    ipf_map(&out.join("ipf_map_x.png"), map, &a.seg, [1.0, 0.0, 0.0])?;
    grain_map(&out.join("grain_map.png"), map, &a.seg, &a.merged)?;
    // distributions
    let (wt, tm) = (&a.with_twins, &a.twins_merged);
    let dmax = wt.ecd_um.iter().chain(&tm.ecd_um).copied().fold(0.0, f64::max);
    let edges = stats::edges(0.0, dmax * 1.02, 25);
    let fine: Vec<f64> = (1..200).map(|i| dmax * 1.02 * i as f64 / 200.0).collect();
    Plot::new("Grain size (equivalent-circle diameter)", "ECD (µm)", "probability density (1/µm)")
        .with(step_series("with twins", &edges, &stats::histogram(&wt.ecd_um, None, &edges), true))
        .with(step_series("twins merged", &edges, &stats::histogram(&tm.ecd_um, None, &edges), true))
        .with(Series::thin(&format!("log-normal μ={:.2} σ={:.2}", wt.ecd_lognormal.mu, wt.ecd_lognormal.sigma), fine.clone(), fine.iter().map(|d| wt.ecd_lognormal.pdf(*d)).collect()))
        .with(Series::thin(&format!("log-normal μ={:.2} σ={:.2}", tm.ecd_lognormal.mu, tm.ecd_lognormal.sigma), fine.clone(), fine.iter().map(|d| tm.ecd_lognormal.pdf(*d)).collect()))
        .save(&out.join("ecd_distribution"))?;
    let lg = |v: &[f64]| v.iter().map(|x| x.log10()).collect::<Vec<_>>();
    let (la, lb) = (lg(&wt.area_um2), lg(&tm.area_um2));
    let lo = la.iter().chain(&lb).copied().fold(f64::INFINITY, f64::min);
    let hi = la.iter().chain(&lb).copied().fold(f64::NEG_INFINITY, f64::max);
    let ea = stats::edges(lo, hi + 1e-9, 20);
    Plot::new("Grain area", "log10 area (µm²)", "fraction per bin")
        .with(step_series("with twins", &ea, &stats::histogram(&la, None, &ea), false))
        .with(step_series("twins merged", &ea, &stats::histogram(&lb, None, &ea), false))
        .save(&out.join("area_distribution"))?;
    let amax = wt.aspect.iter().chain(&tm.aspect).copied().fold(1.0, f64::max).min(10.0);
    let er = stats::edges(1.0, amax, 20);
    Plot::new("Grain shape", "aspect ratio of the best-fit ellipse", "fraction per bin")
        .with(step_series("with twins", &er, &stats::histogram(&wt.aspect, None, &er), false))
        .with(step_series("twins merged", &er, &stats::histogram(&tm.aspect, None, &er), false))
        .save(&out.join("shape_distribution"))?;
    let eg = stats::edges(-90.0, 90.0, 18);
    Plot::new("Grain orientation (ellipse major axis)", "major-axis angle from map x (°)", "fraction per bin")
        .with(step_series("with twins", &eg, &stats::histogram(&wt.major_axis_deg, None, &eg), false))
        .with(step_series("twins merged", &eg, &stats::histogram(&tm.major_axis_deg, None, &eg), false))
        .save(&out.join("major_axis_distribution"))?;
    let qs: Vec<Quat> = g.iter().map(|g| g.orientation).collect();
    let circle: (Vec<f64>, Vec<f64>) = (0..=90).map(|i| (i as f64 * 4f64.to_radians()).sin_cos()).map(|(s, c)| (c, s)).unzip();
    for (hkl, name) in [([1, 0, 0], "100"), ([1, 1, 0], "110"), ([1, 1, 1], "111")] {
        let (x, y) = pole_figure(&qs, hkl);
        Plot {
            x_range: Some((-1.05, 1.05)),
            y_range: Some((-1.05, 1.05)),
            ..Plot::new(&format!("{{{name}}} pole figure (x right, y up, z out of the map)"), "x", "y")
        }
        .with(Series::thin("", circle.0.clone(), circle.1.clone()))
        .with(Series::points("", x, y))
        .save(&out.join(format!("pole_figure_{name}")))?;
    }
    let (tx, ty) = triangle_outline();
    let (ix, iy) = inverse_pole_figure(&qs, [1.0, 0.0, 0.0]);
    Plot { x_range: Some((-0.02, 0.45)), y_range: Some((-0.02, 0.4)), ..Plot::new("Inverse pole figure of the loading direction", "[001] → [101]", "→ [111]") }
        .with(Series::thin("", tx.clone(), ty.clone()))
        .with(Series::points("grains", ix, iy))
        .save(&out.join("ipf_loading"))?;
    Plot::new("Boundary misorientation", "disorientation angle (°)", "number fraction per 2.5° bin")
        .with(step_series("all boundaries", &e, &a.mis_hist, false))
        .with(step_series("twins excluded", &e, &a.mis_hist_twins_excluded, false))
        .with(Series::thin("Mackenzie (random)", mid, a.mackenzie.clone()))
        .save(&out.join("misorientation"))?;
    let (mut ax, mut ay) = (Vec::new(), Vec::new());
    for b in a.seg.boundaries.iter().filter(|b| b.angle_deg >= 15.0) {
        let [x, y] = super::orientation::stereographic([b.axis[1], b.axis[0], b.axis[2]]);
        ax.push(x);
        ay.push(y);
    }
    Plot { x_range: Some((-0.02, 0.45)), y_range: Some((-0.02, 0.4)), ..Plot::new("Misorientation axes (boundaries ≥ 15°)", "[001] → [101]", "→ [111]") }
        .with(Series::thin("", tx, ty))
        .with(Series::points("axes", ax, ay))
        .save(&out.join("misorientation_axes"))?;
    Ok(())
}

fn run_tessellation(p: &Params, a: &Analysis, out: &Path, ctx: &RunContext<'_>) -> Result<serde_json::Value> {
    let fp = fit::FitParams {
        grains: p.tess_grains,
        periodic: p.tess_periodic,
        voxels_per_grain: p.tess_voxels_per_grain,
        iterations: p.tess_iterations,
        min_section_px: p.min_grain_px,
        seed: ctx.seed,
    };
    let pb = ctx.progress(p.tess_iterations as u64, "fitting tessellation");
    let target = fit::Target::Sample(a.twins_merged.ecd_um.clone());
    let f = fit::fit(&fp, &target, |i| pb.set_position(i as u64))?;
    pb.finish_and_clear();
    let ta = Instant::now();
    let nbm = f.voxels.neighbours(f.tess.len());
    // measured MDF: parent-grain boundaries, length weighted (twins excluded)
    let bs = &a.merged.boundaries;
    let ang: Vec<f64> = bs.iter().map(|b| b.angle_deg).collect();
    let len: Vec<f64> = bs.iter().map(|b| b.length_um).collect();
    let mdf_t = stats::histogram(&ang, Some(&len), &assign::mdf_edges());
    let pq: Vec<Quat> = a.merged.parents.iter().map(|g| g.orientation).collect();
    let pa: Vec<f64> = a.merged.parents.iter().map(|g| g.area_um2).collect();
    let asg = assign::assign(&pq, &pa, &mdf_t, &f.volumes_um3, &nbm, p.tess_swaps_per_grain * p.tess_grains, ctx.seed)?;
    let assign_wall = ta.elapsed().as_secs_f64();
    let nb: Vec<Vec<u32>> = nbm.iter().map(|m| m.keys().copied().collect()).collect();
    let pc = Polycrystal::new(f.tess.clone(), asg.orientations.clone(), f.volumes_um3.clone(), nb)?;
    pc.save(&out.join("polycrystal.json"))?;
    write_table(&out.join("grains3d"), &pc.table())?;
    let h = &f.history;
    write_table(
        &out.join("fit_history"),
        &Table::new()
            .i64("iteration", h.iter().map(|s| s.iteration as i64).collect())
            .f64("wall_s", h.iter().map(|s| s.wall_s).collect())
            .f64("ks_distance", h.iter().map(|s| s.ks_distance).collect())
            .f64("l2_distance", h.iter().map(|s| s.l2_distance).collect())
            .f64("volume_error", h.iter().map(|s| s.volume_error).collect())
            .f64("sigma3", h.iter().map(|s| s.sigma3).collect()),
    )?;
    let mut ss = f.section_ecd_um.clone();
    ss.sort_by(|x, y| x.total_cmp(y));
    let mut tt = f.target_ecd_um.clone();
    tt.sort_by(|x, y| x.total_cmp(y));
    let cdf = |v: &[f64]| (0..v.len()).map(|i| (i + 1) as f64 / v.len() as f64).collect::<Vec<_>>();
    write_table(&out.join("sections"), &Table::new().f64("section_ecd_um", ss.clone()).f64("cdf", cdf(&ss)))?;
    Plot::new("Section diameters: 3-D tessellation vs measured", "ECD (µm)", "cumulative fraction")
        .with(Series::line("measured map (twins merged)", tt.clone(), cdf(&tt)))
        .with(Series::line(&format!("3-D sections (KS = {:.3})", f.ks_distance), ss.clone(), cdf(&ss)))
        .save(&out.join("sections_vs_measured"))?;
    Plot::new("Tessellation fit convergence", "iteration", "distance")
        .with(Series::line("KS", h.iter().map(|s| s.iteration as f64).collect(), h.iter().map(|s| s.ks_distance).collect()))
        .with(Series::line("L2 (histogram)", h.iter().map(|s| s.iteration as f64).collect(), h.iter().map(|s| s.l2_distance).collect()))
        .with(Series::line("volume error", h.iter().map(|s| s.iteration as f64).collect(), h.iter().map(|s| s.volume_error).collect()))
        .save(&out.join("fit_convergence"))?;
    let e = assign::mdf_edges();
    Plot::new("Misorientation distribution (area/length fractions, twins excluded)", "disorientation angle (°)", "fraction per 2.5° bin")
        .with(step_series("map", &e, &asg.mdf_target, false))
        .with(step_series("3-D, sampled", &e, &asg.mdf_before, false))
        .with(step_series("3-D, after swaps", &e, &asg.mdf_after, false))
        .save(&out.join("mdf_matching"))?;
    let ln = stats::LogNormal::fit(&f.section_ecd_um)?;
    Ok(serde_json::json!({
        "grains": p.tess_grains,
        "periodic": p.tess_periodic,
        "box_um": f.tess.box_um[0],
        "ks_distance": f.ks_distance,
        "l2_distance": f.l2_distance,
        "iterations": h.len(),
        "fit_wall_s": f.wall_s,
        "sections": f.section_ecd_um.len(),
        "section_mean_ecd_um": stats::mean(&f.section_ecd_um),
        "section_median_ecd_um": stats::median(&f.section_ecd_um),
        "section_lognormal_sigma": ln.sigma,
        "mean_esd_um": stats::mean(&f.volumes_um3.iter().map(|v| (6.0 * v / std::f64::consts::PI).cbrt()).collect::<Vec<_>>()),
        "mdf_l2_before": asg.mdf_l2_before,
        "mdf_l2_after": asg.mdf_l2_after,
        "odf_l2_before": asg.odf_l2_before,
        "odf_l2_after": asg.odf_l2_after,
        "swaps_accepted": asg.swaps_accepted,
        "swaps_tried": asg.swaps_tried,
        "assign_wall_s": assign_wall,
    }))
}
