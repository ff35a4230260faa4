//! `matpipe micro ...`: direct commands of the micro stage.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{bail, Context};
use clap::{Args, Subcommand, ValueEnum};
use rand::SeedableRng;

use matpipe::micro::analysis::{analyse, AnalysisParams};
use matpipe::micro::grains::SegmentParams;
use matpipe::micro::quat::Quat;
use matpipe::micro::stats::LogNormal;
use matpipe::micro::taylor::mean_taylor_factor;
use matpipe::micro::tessellation::fit::{fit, FitParams, Target};
use matpipe::micro::{ebsd, inputs, phase_id};

/// Euler-angle unit of a column text map.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum Angles {
    Rad,
    Deg,
}

/// Decimal mark of a column text map.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum Decimal {
    Point,
    Comma,
}

/// Euler frame of a column text map.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum Frame {
    /// The map frame (x right, y down): no rotation.
    Map,
    /// OIM's frame: rotated by 90° about the normal, as for .ang.
    Tsl,
}

/// How to read a column text map (any text file with one point per line).
#[derive(Args, Debug, Clone)]
pub struct MapText {
    /// Columns of a column text map, in order, e.g. phi1,Phi,phi2,x,y,phase (`_` skips one; ci, iq, mad, bc, bs, bands, error, fit, sem are kept). Default: the file's header line.
    #[arg(long)]
    columns: Option<String>,
    /// Euler-angle unit of a column text map (x, y are µm).
    #[arg(long, value_enum)]
    angles: Option<Angles>,
    /// Decimal mark of a column text map.
    #[arg(long, value_enum)]
    decimal: Option<Decimal>,
    /// Euler frame of a column text map (default: map).
    #[arg(long, value_enum)]
    euler_frame: Option<Frame>,
}

impl MapText {
    fn options(&self) -> anyhow::Result<ebsd::TextOptions> {
        let columns = self.columns.as_deref().map(ebsd::columns::parse_columns).transpose().map_err(|m| anyhow::anyhow!("--columns {m}"))?;
        Ok(ebsd::TextOptions {
            columns,
            angles: self.angles.map(|a| match a {
                Angles::Rad => ebsd::AngleUnit::Rad,
                Angles::Deg => ebsd::AngleUnit::Deg,
            }),
            decimal_comma: matches!(self.decimal, Some(Decimal::Comma)),
            frame: self.euler_frame.map(|f| match f {
                Frame::Map => ebsd::EulerFrame::Map,
                Frame::Tsl => ebsd::EulerFrame::Tsl,
            }),
        })
    }
    fn declared(&self) -> bool {
        self.columns.is_some()
    }
    /// Refuse text options for a file that is read as a plain list, not a map.
    fn refuse_for_list(&self, f: &std::path::Path) -> anyhow::Result<()> {
        if self.angles.is_some() || self.decimal.is_some() || self.euler_frame.is_some() {
            bail!("{}: --angles, --decimal and --euler-frame read a column text EBSD map; declare its columns with --columns (without them the file is a plain list)", f.display());
        }
        Ok(())
    }
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Analyse an EBSD map: grains, twins, size/shape statistics, Σ3/Σ9 fractions, Taylor factor.
    Ebsd {
        /// Map file: .ang (EDAX/TSL), .ctf (Oxford), .cpr or .crc (Oxford binary; both files beside each other), or column text (.txt, .csv, .tsv, .dat with a header line, or any file with --columns).
        #[arg(long)]
        input: PathBuf,
        #[command(flatten)]
        text: MapText,
        /// Grain-boundary disorientation threshold, degrees.
        #[arg(long, default_value_t = 15.0)]
        threshold_deg: f64,
        /// Smallest grain kept, map points.
        #[arg(long, default_value_t = 5)]
        min_grain_px: usize,
        /// Phase to analyse, by name (default: all phases).
        #[arg(long)]
        phase: Option<String>,
        /// Passes of filling unindexed gaps before segmentation (0 = none).
        #[arg(long, default_value_t = 3)]
        fill_passes: usize,
        /// Report statistics of parent grains, Σ3/Σ9 twins merged into them.
        #[arg(long)]
        exclude_twins: bool,
        /// Minimum confidence index (.ang files).
        #[arg(long)]
        min_ci: Option<f64>,
        /// Maximum mean angular deviation, degrees (Oxford files).
        #[arg(long)]
        max_mad_deg: Option<f64>,
        /// Tensile axis for the Taylor factor, map frame (x right, y down), e.g. 1,0,0.
        #[arg(long, default_value = "1,0,0")]
        axis: String,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Full-constraints Taylor factor (FCC {111}<110>) for uniaxial tension.
    Taylor {
        /// Orientation list (CSV/text: q_w,q_x,q_y,q_z or phi1_deg,Phi_deg,phi2_deg, optional weight), or an EBSD map (area-weighted grains).
        #[arg(long, conflicts_with = "random")]
        orientations: Option<PathBuf>,
        /// Read --orientations as a column text EBSD map (with --columns).
        #[command(flatten)]
        text: MapText,
        /// Number of uniformly random orientations instead.
        #[arg(long)]
        random: Option<usize>,
        /// Seed of the random orientations.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Tensile axis in the sample frame, e.g. 0,0,1.
        #[arg(long, default_value = "0,0,1")]
        axis: String,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Fit a 3-D Laguerre tessellation whose planar sections reproduce a 2-D grain-size distribution.
    Tessellate {
        /// Number of grains.
        #[arg(long)]
        grains: usize,
        /// Target: an EBSD map (twins merged) or a list of section diameters (column ecd_um, µm).
        #[arg(long, conflicts_with = "ecd_lognormal")]
        target: Option<PathBuf>,
        /// Read --target as a column text EBSD map (with --columns).
        #[command(flatten)]
        text: MapText,
        /// Target: log-normal section diameters MU,SIGMA (ln µm).
        #[arg(long)]
        ecd_lognormal: Option<String>,
        /// Random seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Closed (non-periodic) box.
        #[arg(long)]
        closed: bool,
        /// Fit iterations.
        #[arg(long, default_value_t = 24)]
        iterations: usize,
        /// Voxels per mean grain.
        #[arg(long, default_value_t = 400)]
        voxels_per_grain: usize,
        /// Write polycrystal.json and grains3d.csv|parquet into this folder.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
}

fn parse_vec3(s: &str) -> anyhow::Result<[f64; 3]> {
    let v: Vec<f64> = s.split(',').map(|t| t.trim().parse::<f64>()).collect::<Result<_, _>>().with_context(|| format!("--axis `{s}`: expected x,y,z"))?;
    if v.len() != 3 || v.iter().map(|x| x * x).sum::<f64>() == 0.0 {
        bail!("--axis `{s}`: expected three numbers x,y,z, not all zero");
    }
    Ok([v[0], v[1], v[2]])
}

/// The analysis defaults of the stage (gap filling on) for maps given to `taylor` and `tessellate`.
fn map_defaults() -> AnalysisParams {
    let mut p = AnalysisParams::default();
    p.segment.fill_passes = 3;
    p
}

fn is_map(p: &std::path::Path) -> bool {
    matches!(p.extension().map(|e| e.to_string_lossy().to_ascii_lowercase()).as_deref(), Some("ang" | "ctf" | "cpr" | "crc"))
}

pub fn run(cmd: &Command) -> anyhow::Result<ExitCode> {
    match cmd {
        Command::Ebsd { input, text, threshold_deg, min_grain_px, phase, fill_passes, exclude_twins, min_ci, max_mad_deg, axis, json } => {
            let axis = parse_vec3(axis)?;
            let map = ebsd::read_with(input, &text.options()?)?;
            let phase = phase.as_deref().map(|n| phase_id(&map, n)).transpose()?;
            let prm = AnalysisParams {
                segment: SegmentParams { threshold_deg: *threshold_deg, min_grain_px: *min_grain_px, phase, min_ci: *min_ci, max_mad: *max_mad_deg, fill_passes: *fill_passes },
                exclude_border: false,
                loading_axis: axis,
            };
            let a = analyse(&map, &prm)?;
            let mut v = a.summary_json(*exclude_twins);
            v["points"] = serde_json::json!(map.len());
            if *json {
                super::print_json(&v)?;
            } else {
                let s = if *exclude_twins { &a.twins_merged } else { &a.with_twins };
                println!("{}: {} points, indexed fraction {:.3}", input.display(), map.len(), a.indexed_fraction);
                println!("grains {} (twins {}), mean ECD {:.3} µm, median {:.3} µm, log-normal μ {:.3} σ {:.3}", s.grains, if *exclude_twins { "merged" } else { "separate" }, s.mean_ecd_um, s.median_ecd_um, s.ecd_lognormal.mu, s.ecd_lognormal.sigma);
                println!("mean aspect ratio {:.3}; Σ3 length fraction {:.3}, Σ9 {:.3}; Taylor factor {:.3}", s.mean_aspect_ratio, a.boundaries.sigma3_length_fraction, a.boundaries.sigma9_length_fraction, a.taylor_factor);
                println!("analysis wall time {:.3} s", a.wall_s);
            }
        }
        Command::Taylor { orientations, text, random, seed, axis, json } => {
            let axis = parse_vec3(axis)?;
            let t0 = std::time::Instant::now();
            let (qs, w) = match (orientations, random) {
                (Some(f), _) if is_map(f) || text.declared() => {
                    let map = ebsd::read_with(f, &text.options()?)?;
                    let a = analyse(&map, &map_defaults())?;
                    (a.seg.grains.iter().map(|g| g.orientation).collect::<Vec<Quat>>(), Some(a.seg.grains.iter().map(|g| g.area_um2).collect::<Vec<f64>>()))
                }
                (Some(f), _) => {
                    text.refuse_for_list(f)?;
                    inputs::read_orientations(f)?
                }
                (None, Some(n)) => {
                    if *n == 0 {
                        bail!("--random: needs at least 1 orientation");
                    }
                    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(*seed);
                    ((0..*n).map(|_| Quat::random(&mut rng)).collect(), None)
                }
                (None, None) => bail!("give --orientations FILE or --random N"),
            };
            let m = mean_taylor_factor(&qs, w.as_deref(), axis)?;
            if *json {
                super::print_json(&serde_json::json!({"M": m, "orientations": qs.len(), "axis": axis, "wall_s": t0.elapsed().as_secs_f64()}))?;
            } else {
                println!("Taylor factor M = {m:.4} ({} orientations, axis {axis:?})", qs.len());
            }
        }
        Command::Tessellate { grains, target, text, ecd_lognormal, seed, closed, iterations, voxels_per_grain, out, json } => {
            let tgt = match (target, ecd_lognormal) {
                (Some(f), _) if is_map(f) || text.declared() => {
                    let map = ebsd::read_with(f, &text.options()?)?;
                    Target::Sample(analyse(&map, &map_defaults())?.twins_merged.ecd_um)
                }
                (Some(f), _) => {
                    text.refuse_for_list(f)?;
                    Target::Sample(inputs::read_diameters(f)?)
                }
                (None, Some(s)) => {
                    let v: Vec<f64> = s.split(',').map(|t| t.trim().parse::<f64>()).collect::<Result<_, _>>().with_context(|| format!("--ecd-lognormal `{s}`: expected MU,SIGMA"))?;
                    if v.len() != 2 {
                        bail!("--ecd-lognormal `{s}`: expected MU,SIGMA");
                    }
                    Target::LogNormal(LogNormal { mu: v[0], sigma: v[1] })
                }
                (None, None) => bail!("give --target FILE or --ecd-lognormal MU,SIGMA"),
            };
            let p = FitParams { grains: *grains, periodic: !*closed, voxels_per_grain: *voxels_per_grain, iterations: *iterations, min_section_px: 5, seed: *seed };
            let f = fit(&p, &tgt, |_| {})?;
            if let Some(dir) = out {
                let nbm = f.voxels.neighbours(f.tess.len());
                let nb = nbm.iter().map(|m| m.keys().copied().collect()).collect();
                let pc = matpipe::micro::tessellation::Polycrystal::new(f.tess.clone(), vec![Quat::IDENTITY; f.tess.len()], f.volumes_um3.clone(), nb)?;
                pc.save(&dir.join("polycrystal.json"))?;
                matpipe::io::write_table(&dir.join("grains3d"), &pc.table())?;
            }
            if *json {
                super::print_json(&serde_json::json!({
                    "grains": grains, "ks_distance": f.ks_distance, "l2_distance": f.l2_distance, "wall_s": f.wall_s,
                    "box_um": f.tess.box_um[0], "sections": f.section_ecd_um.len(), "iterations": f.history.len(),
                }))?;
            } else {
                println!("{grains} grains in a {:.3} µm box: KS {:.4}, L2 {:.4}, {} sections, {:.2} s", f.tess.box_um[0], f.ks_distance, f.l2_distance, f.section_ecd_um.len(), f.wall_s);
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}
