//! `matpipe tensile ...`: direct commands of the tensile stage.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Args, Subcommand};

use matpipe::tensile::analysis::{analyse_curve_tolerant, unreliable_modulus_note, AnalysisOptions};
use matpipe::tensile::creep::CreepCurve;
use matpipe::tensile::curve::Curve;
use matpipe::names;
use matpipe::tensile::reader::{load_curve, ColumnSpec, RawTable, STRAIN_UNITS, TIME_UNITS};

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Analyse one stress–strain curve: E and proportional limit by the R² procedure,
    /// 0.2 % offset yield, UTS, uniform elongation, fracture, plateau, hardening, serrations.
    ///
    /// Units are never guessed: give --stress-unit/--strain-unit for stress/strain columns,
    /// or --load-col/--load-unit with --area-mm2 or --diameter-mm (or --diameter-col) and
    /// --extension-col/--extension-unit with --gauge-length-mm (or --gauge-length-col).
    /// Columns are names (case-insensitive) or 1-based indices. Metadata lines before
    /// the header are skipped; unloading segments and duplicate strains are removed.
    Analyze(AnalyzeArgs),
    /// Summarise a creep curve: minimum and steady-state creep rate, rate at given times,
    /// time to given strains (extrapolated beyond the data, flagged).
    Creep(CreepArgs),
}

#[derive(Args, Debug)]
pub struct AnalyzeArgs {
    /// Curve file (CSV, TSV or ;-separated; optional metadata lines and header).
    #[arg(long)]
    pub input: PathBuf,
    /// Strain column (name or 1-based index).
    #[arg(long)]
    pub strain_col: Option<String>,
    /// Strain unit: fraction | percent.
    #[arg(long)]
    pub strain_unit: Option<String>,
    /// Stress column (name or 1-based index).
    #[arg(long)]
    pub stress_col: Option<String>,
    /// Stress unit: Pa | kPa | MPa | GPa | ksi | psi.
    #[arg(long)]
    pub stress_unit: Option<String>,
    /// Load column, when there is no stress column.
    #[arg(long)]
    pub load_col: Option<String>,
    /// Load unit: N | kN | lbf | kip.
    #[arg(long)]
    pub load_unit: Option<String>,
    /// Extension/displacement column, when there is no strain column.
    #[arg(long)]
    pub extension_col: Option<String>,
    /// Extension unit: m | mm | um | in.
    #[arg(long)]
    pub extension_unit: Option<String>,
    /// Gauge length, mm.
    #[arg(long)]
    pub gauge_length_mm: Option<f64>,
    /// Column holding the gauge length (first value), in --geometry-unit.
    #[arg(long)]
    pub gauge_length_col: Option<String>,
    /// Cross-section area, mm².
    #[arg(long)]
    pub area_mm2: Option<f64>,
    /// Round-specimen diameter, mm.
    #[arg(long)]
    pub diameter_mm: Option<f64>,
    /// Column holding the diameter (first value), in --geometry-unit.
    #[arg(long)]
    pub diameter_col: Option<String>,
    /// Unit of geometry columns: m | mm | um | in.
    #[arg(long)]
    pub geometry_unit: Option<String>,
    /// Time column (gives the measured strain rate).
    #[arg(long)]
    pub time_col: Option<String>,
    /// Time unit: s | min | h.
    #[arg(long)]
    pub time_unit: Option<String>,
    /// Separator: , | ; | tab (default: detected).
    #[arg(long)]
    pub separator: Option<String>,
    /// Offset strain for the proof stress (0.002 = 0.2 %).
    #[arg(long, default_value_t = 0.002)]
    pub offset: f64,
    /// Toe handling in the R² procedure: auto | none.
    #[arg(long, default_value = "auto")]
    pub toe: String,
    /// R² a fitting section must reach for E to count as reliable (0–1). Below it the
    /// best section's E is used and flagged (`E_reliable: false`, a warning).
    #[arg(long, default_value_t = 0.99)]
    pub r2_min: f64,
    /// Serration threshold in units of the elastic-fit noise RMS.
    #[arg(long, default_value_t = 5.0)]
    pub serration_sigma: f64,
    /// Print machine-readable JSON.
    #[arg(long)]
    pub json: bool,
}

#[derive(Args, Debug)]
pub struct CreepArgs {
    /// Creep curve file.
    #[arg(long)]
    pub input: PathBuf,
    /// Time column (name or 1-based index).
    #[arg(long)]
    pub time_col: String,
    /// Time unit: s | min | h.
    #[arg(long)]
    pub time_unit: String,
    /// Creep-strain column.
    #[arg(long)]
    pub strain_col: String,
    /// Strain unit: fraction | percent.
    #[arg(long)]
    pub strain_unit: String,
    /// Times (h) at which to report the creep rate.
    #[arg(long, value_delimiter = ',')]
    pub rate_at_h: Vec<f64>,
    /// Creep strains (fraction) to report the time to.
    #[arg(long, value_delimiter = ',')]
    pub time_to_strain: Vec<f64>,
    /// Print machine-readable JSON.
    #[arg(long)]
    pub json: bool,
}

pub fn run(cmd: &Command) -> anyhow::Result<ExitCode> {
    match cmd {
        Command::Analyze(a) => analyze(a),
        Command::Creep(c) => creep(c),
    }
}

fn analyze(a: &AnalyzeArgs) -> anyhow::Result<ExitCode> {
    let spec = ColumnSpec {
        strain_col: a.strain_col.clone(),
        strain_unit: a.strain_unit.clone(),
        stress_col: a.stress_col.clone(),
        stress_unit: a.stress_unit.clone(),
        load_col: a.load_col.clone(),
        load_unit: a.load_unit.clone(),
        extension_col: a.extension_col.clone(),
        extension_unit: a.extension_unit.clone(),
        gauge_length_mm: a.gauge_length_mm,
        gauge_length_col: a.gauge_length_col.clone(),
        area_mm2: a.area_mm2,
        diameter_mm: a.diameter_mm,
        diameter_col: a.diameter_col.clone(),
        geometry_unit: a.geometry_unit.clone(),
        time_col: a.time_col.clone(),
        time_unit: a.time_unit.clone(),
        separator: a.separator.clone(),
    };
    let loaded = load_curve(&a.input, &spec)?;
    let curve = Curve::loading_envelope(&loaded.strain, &loaded.stress_pa, loaded.time_s.as_deref())
        .map_err(|e| anyhow::anyhow!("{}: {e}", a.input.display()))?;
    let mut opts = AnalysisOptions { offset_strain: a.offset, ..Default::default() };
    if !(0.0..=1.0).contains(&a.r2_min) {
        anyhow::bail!("--r2-min {}: expected a coefficient of determination, 0 ≤ R² ≤ 1", a.r2_min);
    }
    opts.modulus.toe = a.toe.clone();
    opts.modulus.r2_min = a.r2_min;
    opts.serrations.threshold_sigma = a.serration_sigma;
    let an = analyse_curve_tolerant(&curve, &opts).map_err(|e| anyhow::anyhow!("{}: {e}", a.input.display()))?;
    let s = an.summary();
    let note = unreliable_modulus_note(&an.modulus, a.r2_min, "--r2-min");
    if let Some(n) = &note {
        eprintln!("warning: {}: {n}", a.input.display());
    }
    if a.json {
        super::print_json(&serde_json::json!({
            "file": a.input,
            "provenance": loaded.provenance,
            "dropped_rows": loaded.dropped_rows,
            "E_GPa": s.E_GPa,
            "E_reliable": s.E_reliable,
            "r2_min": a.r2_min,
            "warnings": note.iter().collect::<Vec<_>>(),
            "proportional_limit_MPa": s.proportional_limit_MPa,
            "r2_max": s.r2_max,
            "strain_shift": s.strain_shift,
            "yield_0p2_MPa": s.yield_0p2_MPa,
            "uts_MPa": s.uts_MPa,
            "uniform_elongation": s.uniform_elongation,
            "fracture_stress_MPa": s.fracture_stress_MPa,
            "fracture_strain": s.fracture_strain,
            "plateau_stress_MPa": s.plateau_stress_MPa,
            "plateau_strain_range_percent": s.plateau_strain_range_percent,
            "kocks_mecking": {"theta0_MPa": s.km_theta0_MPa, "saturation_MPa": s.km_saturation_MPa, "r2": s.km_r2},
            "ramberg_osgood": {"n": s.ro_n, "sigma0_MPa": s.ro_sigma0_MPa},
            "measured_rate_per_s": s.measured_rate_per_s,
            "serrations": {
                "count": s.serrations.count,
                "onset_strain": s.serrations.onset_strain,
                "median_drop_MPa": s.serrations.median_drop_MPa,
                "type": s.serrations.kind,
            },
        }))?;
    } else {
        let o = |x: Option<f64>| x.map_or("—".to_string(), |v| format!("{v:.4}"));
        println!("{}  ({})", a.input.display(), loaded.provenance);
        println!(
            "  E                      {:.2} GPa   (R² max {:.5}, toe shift {:.2e}){}",
            s.E_GPa,
            s.r2_max,
            s.strain_shift,
            if s.E_reliable { "" } else { "   UNRELIABLE: no section reaches --r2-min" }
        );
        println!("  proportional limit     {:.2} MPa", s.proportional_limit_MPa);
        println!("  0.2 % offset yield     {} MPa", o(s.yield_0p2_MPa));
        println!("  UTS                    {:.2} MPa at e = {:.4}", s.uts_MPa, s.uniform_elongation);
        println!("  fracture               {} MPa at e = {}", o(s.fracture_stress_MPa), o(s.fracture_strain));
        println!(
            "  plateau                {} MPa over {} %",
            o(s.plateau_stress_MPa),
            o(s.plateau_strain_range_percent)
        );
        println!("  Kocks–Mecking          θ0 = {} MPa, σs = {} MPa", o(s.km_theta0_MPa), o(s.km_saturation_MPa));
        println!("  Ramberg–Osgood         n = {}, σ0 = {} MPa", o(s.ro_n), o(s.ro_sigma0_MPa));
        println!(
            "  serrations             {} drops, type {}, onset {}, median drop {} MPa",
            s.serrations.count,
            s.serrations.kind,
            o(s.serrations.onset_strain),
            o(s.serrations.median_drop_MPa)
        );
    }
    Ok(ExitCode::SUCCESS)
}

fn creep(c: &CreepArgs) -> anyhow::Result<ExitCode> {
    let t = RawTable::read(&c.input, None)?;
    let tf = names::pick("--time-unit", &c.time_unit, TIME_UNITS)?;
    let ef = names::pick("--strain-unit", &c.strain_unit, STRAIN_UNITS)?;
    let (tv, ev) = (t.values(t.column_index(&c.time_col)?)?, t.values(t.column_index(&c.strain_col)?)?);
    let (mut ts, mut es) = (Vec::new(), Vec::new());
    for (a, b) in tv.iter().zip(&ev) {
        if let (Some(a), Some(b)) = (a, b) {
            ts.push(a * tf);
            es.push(b * ef);
        }
    }
    let cc = CreepCurve::new(ts, es).map_err(|e| anyhow::anyhow!("{}: {e}", c.input.display()))?;
    let s = cc.summary().map_err(|e| anyhow::anyhow!("{}: {e}", c.input.display()))?;
    let h = 3600.0;
    let rates: Vec<_> = c.rate_at_h.iter().map(|&x| cc.rate_at(x * h, &s)).collect();
    let mut times = Vec::new();
    for &e in &c.time_to_strain {
        times.push(cc.time_to(e, &s)?);
    }
    if c.json {
        super::print_json(&serde_json::json!({
            "min_rate_per_h": s.min_rate_per_s * h,
            "steady_rate_per_h": s.steady_rate_per_s * h,
            "rate_at": rates.iter().map(|r| serde_json::json!({"time_h": r.time_s / h, "rate_per_h": r.rate_per_s * h, "extrapolated": r.extrapolated})).collect::<Vec<_>>(),
            "time_to_strain": times.iter().map(|r| serde_json::json!({"strain": r.strain, "time_h": r.time_s / h, "extrapolated": r.extrapolated})).collect::<Vec<_>>(),
        }))?;
    } else {
        println!("minimum creep rate {:.4e} /h, steady-state {:.4e} /h", s.min_rate_per_s * h, s.steady_rate_per_s * h);
        for r in &rates {
            println!(
                "  rate at {:.1} h: {:.4e} /h{}",
                r.time_s / h,
                r.rate_per_s * h,
                if r.extrapolated { " (extrapolated)" } else { "" }
            );
        }
        for r in &times {
            println!(
                "  time to {:.4}: {:.1} h{}",
                r.strain,
                r.time_s / h,
                if r.extrapolated { " (extrapolated)" } else { "" }
            );
        }
    }
    Ok(ExitCode::SUCCESS)
}
