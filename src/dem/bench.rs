//! `matpipe dem bench`: timed steps of a bonded assembly under uniaxial strain.
//!
//! Two sources of assemblies:
//! * [`load_dir`] reads a benchmark folder (`spheres.txt[.gz]`: `x y z r` per line, m;
//!   `bonds.txt[.gz]`: `id1 id2` per line, 0-based; `bench_params.json`: the load case)
//!   such as `shared/data/dem/bench30k`, for like-for-like comparisons with LAMMPS and Yade;
//! * [`lattice`] builds a jittered FCC packing (void fraction ≈ 0.40 after jitter,
//!   ΔR = R̄/6) bonded to coordination 7.7, the seed's MRV value, for any `N` in
//!   seconds (so that the scaling from 5·10³ to 10⁶ elements can be measured).
//!
//! The load case: the bottom layer (z < z_min + R̄) held fixed, the top layer
//! (z > z_max − R̄) pulled along +z at constant speed, full parallel bonds (forces and
//! moments), local damping 0.7. The timed steps exclude set-up; `ns_per_bond_step` is
//! the wall time of the timed steps divided by bonds × steps.

use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};
use std::time::Instant;

use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};

use super::bonds::Bonds;
use super::elements::Elements;
use super::loading::Grip;
use super::neighbor::CellGrid;
use super::sim::{SimParams, Simulation};
use crate::error::{Error, Result};

/// A benchmark load case.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct BenchCase {
    /// Time step, s (`None`: automatic).
    pub dt: Option<f64>,
    /// Pull speed of the top layer, m/s.
    pub v_top: f64,
    /// Bottom-layer element ids (0-based, original order).
    pub bottom: Vec<u32>,
    /// Top-layer element ids.
    pub top: Vec<u32>,
    /// Bond modulus E, Pa (kₙ = E/(Rᵢ + Rⱼ)).
    pub e_pa: f64,
    /// kₛ/kₙ.
    pub ks_over_kn: f64,
    /// Bond radius multiplier λ.
    pub lambda: f64,
    /// Density, kg/m³.
    pub density: f64,
    /// Steps of the reference run.
    pub steps: u64,
}

/// Result of a benchmark run.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct BenchResult {
    /// Elements.
    pub elements: usize,
    /// Bonds.
    pub bonds: usize,
    /// Threads of the pool.
    pub threads: usize,
    /// Timed steps.
    pub steps: u64,
    /// Wall time of the timed steps divided by bonds × steps, ns.
    pub ns_per_bond_step: f64,
    /// Steps per second.
    pub steps_per_s: f64,
    /// Wall time of the timed steps, s.
    pub wall_s: f64,
    /// Time step used, s.
    pub dt_s: f64,
    /// zz stress at the end, Pa.
    pub stress_zz_pa: f64,
}

fn open_text(path: &Path) -> Result<Box<dyn BufRead>> {
    let f = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let r: Box<dyn Read> = if path.extension().is_some_and(|e| e == "gz") {
        Box::new(flate2::read::MultiGzDecoder::new(f))
    } else {
        Box::new(f)
    };
    Ok(Box::new(BufReader::new(r)))
}

fn find(dir: &Path, stem: &str) -> Result<PathBuf> {
    for cand in [format!("{stem}.gz"), stem.to_string()] {
        let p = dir.join(&cand);
        if p.is_file() {
            return Ok(p);
        }
    }
    Err(Error::input(dir.join(stem), None, None, "not found (looked for .gz and plain text)"))
}

fn parse_rows(path: &Path, cols: usize) -> Result<Vec<Vec<f64>>> {
    let r = open_text(path)?;
    let mut out = vec![];
    for (ln, line) in r.lines().enumerate() {
        let line = line.map_err(|e| Error::io(path, e))?;
        let t = line.trim();
        if t.is_empty() || t.starts_with('#') {
            continue;
        }
        let v: Vec<&str> = t.split_whitespace().collect();
        if v.len() < cols {
            return Err(Error::input(path, Some(ln + 1), None, format!("expected {cols} columns, found {}", v.len())));
        }
        let mut row = Vec::with_capacity(cols);
        for (c, s) in v.iter().take(cols).enumerate() {
            let x: f64 = s
                .parse()
                .map_err(|_| Error::input(path, Some(ln + 1), Some(&format!("column {}", c + 1)), format!("`{s}` is not a number")))?;
            if !x.is_finite() {
                return Err(Error::input(path, Some(ln + 1), Some(&format!("column {}", c + 1)), "not finite"));
            }
            row.push(x);
        }
        out.push(row);
    }
    Ok(out)
}

/// Read a benchmark folder: the bonded simulation (elements Morton-sorted, grips set)
/// and its load case.
pub fn load_dir(dir: &Path) -> Result<(Simulation, BenchCase)> {
    let sp = find(dir, "spheres.txt")?;
    let bp = find(dir, "bonds.txt")?;
    let pp = dir.join("bench_params.json");
    let rows = parse_rows(&sp, 4)?;
    let x: Vec<Vector3<f64>> = rows.iter().map(|r| Vector3::new(r[0], r[1], r[2])).collect();
    let radius: Vec<f64> = rows.iter().map(|r| r[3]).collect();
    if let Some(k) = radius.iter().position(|r| !(*r > 0.0)) {
        return Err(Error::input(&sp, None, Some("r"), format!("element {k} has a non-positive radius")));
    }
    let n = x.len();
    let brows = parse_rows(&bp, 2)?;
    let mut pairs = Vec::with_capacity(brows.len());
    for (k, r) in brows.iter().enumerate() {
        let (a, b) = (r[0], r[1]);
        if a < 0.0 || b < 0.0 || a.fract() != 0.0 || b.fract() != 0.0 || a as usize >= n || b as usize >= n || a == b {
            return Err(Error::input(&bp, None, Some(&format!("bond {k}")), format!("({a}, {b}) are not two element ids in 0..{n}")));
        }
        pairs.push((a as u32, b as u32));
    }
    let v: serde_json::Value = crate::io::read_json(&pp)?;
    let num = |k: &str| -> Result<f64> {
        v.get(k).and_then(|x| x.as_f64()).ok_or_else(|| Error::input(&pp, None, Some(k), "missing or not a number"))
    };
    let ids = |k: &str| -> Result<Vec<u32>> {
        let a = v.get(k).and_then(|x| x.as_array()).ok_or_else(|| Error::input(&pp, None, Some(k), "missing list of ids"))?;
        a.iter()
            .map(|x| x.as_u64().filter(|&i| (i as usize) < n).map(|i| i as u32))
            .collect::<Option<Vec<u32>>>()
            .ok_or_else(|| Error::input(&pp, None, Some(k), format!("ids must be integers in 0..{n}")))
    };
    let case = BenchCase {
        dt: Some(num("dt")?),
        v_top: num("v_top")?,
        bottom: ids("bottom")?,
        top: ids("top")?,
        e_pa: num("E")?,
        ks_over_kn: num("kskn")?,
        lambda: v.get("alpha").and_then(|x| x.as_f64()).unwrap_or(1.0),
        density: num("rho")?,
        steps: v.get("nsteps").and_then(|x| x.as_u64()).unwrap_or(1000),
    };
    let e = Elements::new(x, radius, case.density, 1.0);
    let sim = build(e, &pairs, &case)?;
    Ok((sim, case))
}

fn build(e: Elements, pairs: &[(u32, u32)], case: &BenchCase) -> Result<Simulation> {
    let mut bonds = Bonds::from_pairs(&e, pairs, case.lambda, 1.0, 1.0)?;
    // kₙ = E/(Rᵢ + Rⱼ): a value per bond (not a law of the direction).
    let (bi, bj) = (bonds.i.clone(), bonds.j.clone());
    bonds.set_stiffness_per_bond(|b| {
        let kn = case.e_pa / (e.radius[bi[b] as usize] + e.radius[bj[b] as usize]);
        (kn, case.ks_over_kn * kn)
    })?;
    let (lo, hi) = e.bounds();
    let mut sim = Simulation::new(e, bonds, SimParams { dt: case.dt, reduce_dt: true, ..SimParams::default() });
    sim.reference_volume = (hi - lo).product();
    let grips = vec![
        Grip::moving(case.bottom.clone(), Vector3::zeros()),
        Grip::moving(case.top.clone(), Vector3::new(0.0, 0.0, case.v_top)),
    ];
    sim.set_loading(nalgebra::Matrix3::zeros(), (lo + hi) * 0.5, grips)?;
    sim.sort_morton();
    Ok(sim)
}

/// A jittered FCC packing of about `n` elements (R̄ = 1 mm, ΔR = R̄/6) bonded to
/// coordination 7.7 (the shortest gaps first), with the bench30k load case scaled to it.
pub fn lattice(n: usize, seed: u64) -> Result<(Simulation, BenchCase)> {
    if n < 32 {
        return Err(Error::invalid("elements", format!("need at least 32 elements, got {n}")));
    }
    let rbar = 1e-3;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    // FCC with lattice constant a holds 4 sites per a³; touching spheres have a = 2√2 R.
    // A 6 % larger spacing plus jitter gives void fraction ≈ 0.40.
    let a = 2.0 * 2f64.sqrt() * rbar * 1.06;
    let cells = ((n as f64 / 4.0).cbrt().ceil() as usize).max(2);
    let basis = [[0.0, 0.0, 0.0], [0.5, 0.5, 0.0], [0.5, 0.0, 0.5], [0.0, 0.5, 0.5]];
    let mut x = vec![];
    'outer: for k in 0..cells {
        for j in 0..cells {
            for i in 0..cells {
                for b in &basis {
                    if x.len() == n {
                        break 'outer;
                    }
                    let jit = Vector3::from_fn(|_, _| (rng.gen::<f64>() - 0.5) * 0.12 * rbar);
                    x.push(Vector3::new((i as f64 + b[0]) * a, (j as f64 + b[1]) * a, (k as f64 + b[2]) * a) + jit);
                }
            }
        }
    }
    let w = rbar / 6.0;
    let radius: Vec<f64> = (0..x.len()).map(|_| rbar - 0.5 * w + w * rng.gen::<f64>()).collect();
    let rmax = rbar + 0.5 * w;
    let grid = CellGrid::build(&x, 2.0 * rmax + 0.6 * rbar);
    let cand = grid.pairs_within_gap(&x, &radius, 0.6 * rbar);
    let mut g: Vec<(f64, (u32, u32))> = cand
        .iter()
        .map(|&(i, j)| ((x[j as usize] - x[i as usize]).norm() - radius[i as usize] - radius[j as usize], (i, j)))
        .collect();
    g.sort_by(|p, q| p.0.total_cmp(&q.0).then(p.1.cmp(&q.1)));
    let nb = ((7.7 * x.len() as f64 / 2.0).round() as usize).min(g.len());
    let pairs: Vec<(u32, u32)> = g[..nb].iter().map(|p| p.1).collect();
    let zmin = x.iter().map(|p| p.z).fold(f64::INFINITY, f64::min);
    let zmax = x.iter().map(|p| p.z).fold(f64::NEG_INFINITY, f64::max);
    let bottom = (0..x.len() as u32).filter(|&k| x[k as usize].z < zmin + rbar).collect();
    let top = (0..x.len() as u32).filter(|&k| x[k as usize].z > zmax - rbar).collect();
    // bench30k: 1e-3 strain in 1000 steps of 2.337 µs.
    let height = zmax - zmin;
    let case = BenchCase {
        dt: None,
        v_top: 1e-3 * height / (1000.0 * 2.337e-6),
        bottom,
        top,
        e_pa: 1e8,
        ks_over_kn: 0.3,
        lambda: 1.0,
        density: 2600.0,
        steps: 1000,
    };
    let e = Elements::new(x, radius, case.density, 1.0);
    let sim = build(e, &pairs, &case)?;
    Ok((sim, case))
}

/// Time `steps` steps of `sim` (after `warmup` untimed steps) on the current rayon pool.
pub fn run(sim: &mut Simulation, steps: u64, warmup: u64) -> Result<BenchResult> {
    sim.update_dt()?;
    if warmup > 0 {
        sim.run(warmup)?;
    }
    let t0 = Instant::now();
    sim.run(steps)?;
    let wall = t0.elapsed().as_secs_f64();
    let nb = sim.bonds.len();
    Ok(BenchResult {
        elements: sim.elements.len(),
        bonds: nb,
        threads: rayon::current_num_threads(),
        steps,
        ns_per_bond_step: wall * 1e9 / (nb.max(1) as f64 * steps.max(1) as f64),
        steps_per_s: steps as f64 / wall,
        wall_s: wall,
        dt_s: sim.dt(),
        stress_zz_pa: sim.stress()[(2, 2)],
    })
}
