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
    /// Wall time of one topology edit on a copy of the final state: breaking every
    /// 100th bond (1 %), compacting and recomputing the critical step, ms.
    pub break_compact_ms: f64,
    /// Wall time of one rescan for new bonds (gap rule, Eq. 8, gap 0.08 d̄), ms.
    pub rescan_ms: f64,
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
        let line = line.map_err(|e| Error::input(path, Some(ln + 1), None, format!("cannot read the line: {e}")))?;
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
        if !((x[a as usize] - x[b as usize]).norm() > 0.0) {
            return Err(Error::input(&bp, None, Some(&format!("bond {k}")), format!("elements {a} and {b} are at the same place in {}", sp.display())));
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
    let at_least = |k: &str, x: f64, zero: bool| -> Result<f64> {
        if x > 0.0 || (zero && x == 0.0) {
            Ok(x)
        } else {
            Err(Error::input(&pp, None, Some(k), format!("{x}: expected a {} number", if zero { "non-negative" } else { "positive" })))
        }
    };
    let case = BenchCase {
        dt: Some(at_least("dt", num("dt")?, false)?),
        v_top: num("v_top")?,
        bottom: ids("bottom")?,
        top: ids("top")?,
        e_pa: at_least("E", num("E")?, false)?,
        ks_over_kn: at_least("kskn", num("kskn")?, true)?,
        lambda: at_least("alpha", v.get("alpha").and_then(|x| x.as_f64()).unwrap_or(1.0), false)?,
        density: at_least("rho", num("rho")?, false)?,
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
    let (break_compact_ms, rescan_ms) = topology_costs(sim)?;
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
        break_compact_ms,
        rescan_ms,
    })
}

/// The cost of the topology changes of a plastic run on a copy of `sim`: break 1 % of
/// the bonds, compact and recompute the critical step; then one rescan for new bonds.
fn topology_costs(sim: &Simulation) -> Result<(f64, f64)> {
    let mut s = sim.clone();
    let breaks: Vec<u32> = (0..s.bonds.len() as u32).step_by(100).collect();
    let t0 = Instant::now();
    s.edit_topology(&crate::dem::TopologyEdit { breaks, ..Default::default() })?;
    s.compact_bonds();
    s.update_dt()?;
    let brk = t0.elapsed().as_secs_f64() * 1e3;
    let gap = 0.16 * s.elements.mean_radius();
    let t1 = Instant::now();
    let found = s.bond_candidates(gap);
    let scan = t1.elapsed().as_secs_f64() * 1e3;
    std::hint::black_box(found);
    Ok((brk, scan))
}

/// One record of a physics run: the step whose positions the bond forces were computed
/// from, its time, and the reaction force on the top grip.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GripRecord {
    /// Step of the positions (0 = the initial, stress-free state).
    pub step: u64,
    /// `step·Δt`, s.
    pub time_s: f64,
    /// Reaction force on the top grip (the net force of the bonds on its elements), N.
    pub force: [f64; 3],
}

/// Result of a physics run ([`run_physics`]).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PhysicsRun {
    /// Time step used, s.
    pub dt_s: f64,
    /// The critical step estimate of the assembly, s.
    pub dt_critical_s: f64,
    /// Steps of positions advanced (the last record is at this step).
    pub steps: u64,
    /// Steps between two records.
    pub every: u64,
    /// The records, from step 0 every `every` steps to `steps`.
    pub records: Vec<GripRecord>,
    /// Wall time of the run, s.
    pub wall_s: f64,
}

/// Switch damping off (local and viscous), for a run that conserves energy.
pub fn no_damping(sim: &mut Simulation) {
    sim.params.local_damping = 0.0;
    sim.params.viscous_per_s = 0.0;
}

/// The time step of a like-for-like run with another engine: the smaller of the case's
/// own step and `safety·Δt_crit` (automatic when the case has none). Sets it as the
/// simulation's requested step and returns it.
pub fn comparison_dt(sim: &mut Simulation, case: &BenchCase) -> Result<f64> {
    // The critical step first, with no request (so none is refused or reduced here).
    sim.params.dt = None;
    sim.update_dt()?;
    let auto = sim.params.dt_safety * sim.dt_critical();
    let dt = match case.dt {
        Some(d) => d.min(auto),
        None => auto,
    };
    if !(dt > 0.0 && dt.is_finite()) {
        return Err(Error::numerical("time step", format!("no usable step: case {:?}, safety·Δt_crit = {auto:e} s", case.dt)));
    }
    sim.params.dt = Some(dt);
    sim.update_dt()
}

/// Which elements (current order) have an original id in `ids`.
pub fn member_mask(sim: &Simulation, ids: &[u32]) -> Vec<bool> {
    let mut by_id = vec![false; sim.elements.len()];
    for &k in ids {
        if let Some(m) = by_id.get_mut(k as usize) {
            *m = true;
        }
    }
    sim.elements.id.iter().map(|&id| by_id[id as usize]).collect()
}

/// Reaction force on a grip, N: the net force the bonds apply to the elements marked in
/// `in_grip` (current order) — the sum, over the bonds with exactly one end in the grip,
/// of the force on that end (on `j` the bond's force, on `i` its negative; bonds inside
/// the grip cancel). Negative along +z for a top grip pulled in tension, as LAMMPS's
/// `fix setforce` reports the force it removes from the group.
pub fn grip_force(sim: &Simulation, in_grip: &[bool]) -> Vector3<f64> {
    let b = &sim.bonds;
    let mut f = Vector3::zeros();
    for k in 0..b.len() {
        let (gi, gj) = (in_grip[b.i[k] as usize], in_grip[b.j[k] as usize]);
        if gi != gj {
            let fk = b.state.force(k);
            if gj {
                f += fk;
            } else {
                f -= fk;
            }
        }
    }
    f
}

/// Run the load case for `steps` steps from rest, recording the reaction force on the top
/// grip every `every` steps (and at step 0). The time step is the one in force
/// ([`Simulation::update_dt`]; see [`comparison_dt`]).
///
/// The bond forces of a step are computed from the positions at its start, so the forces
/// standing after step `s` belong to the positions of step `s − 1`: the run takes one step
/// more and labels each record with the step of its positions, as an engine that records
/// the force computed at the end of a step (LAMMPS) does.
pub fn run_physics(sim: &mut Simulation, case: &BenchCase, steps: u64, every: u64) -> Result<PhysicsRun> {
    if every == 0 {
        return Err(Error::invalid("record every", "must be at least 1 step"));
    }
    let dt = sim.update_dt()?;
    let top = member_mask(sim, &case.top);
    let s0 = sim.steps();
    let mut records = Vec::with_capacity((steps / every + 2) as usize);
    let t0 = Instant::now();
    sim.run_with(steps + 1, 1, |s| {
        let pos = s.steps() - s0 - 1;
        if pos % every == 0 || pos == steps {
            let f = grip_force(s, &top);
            records.push(GripRecord { step: pos, time_s: pos as f64 * dt, force: [f.x, f.y, f.z] });
        }
        Ok(())
    })?;
    Ok(PhysicsRun { dt_s: dt, dt_critical_s: sim.dt_critical(), steps, every, records, wall_s: t0.elapsed().as_secs_f64() })
}

/// Write a physics run's records as CSV: `step,time_s,grip_force_z_N`.
pub fn write_grip_csv(path: &Path, run: &PhysicsRun) -> Result<()> {
    let mut s = String::from("step,time_s,grip_force_z_N\n");
    for r in &run.records {
        s.push_str(&format!("{},{:.17e},{:.17e}\n", r.step, r.time_s, r.force[2]));
    }
    crate::io::atomic_write(path, s.as_bytes())
}

/// LAMMPS `bpm/rotational` coefficients of bond `b` (`Kr Ks Kt Kb`, SI): the same
/// stiffnesses as matpipe's law, `kₙA, kₛA, kₛJ, kₙI` with the bond's own kₙ, kₛ and disc
/// (A, I, J of R̄ = λ·min(Rᵢ, Rⱼ)).
pub fn lammps_bond_coeffs(sim: &Simulation, b: usize) -> [f64; 4] {
    let (a, i, j) = super::bonds::disc(sim.bonds.radius[b]);
    let (kn, ks) = (sim.bonds.kn[b], sim.bonds.ks[b]);
    [kn * a, ks * a, ks * j, kn * i]
}

/// LAMMPS data file (`atom_style bpm/sphere`, `units si`) with one bond type per bond, and
/// beside it `<path>.coeffs`, one `bond_coeff` command per type giving each bond its own
/// `bpm/rotational` stiffnesses ([`lammps_bond_coeffs`]), unbreakable (critical loads 1e30)
/// and undamped (γ = 0), to `include` after `bond_style bpm/rotational` (which LAMMPS
/// accepts only once the box exists, so not as a `Bond Coeffs` section of the data file).
/// Atom ids are the elements' original ids + 1, as [`crate::dem::output::write_lammps_data`]
/// writes them.
pub fn write_lammps_physics_data(path: &Path, sim: &Simulation) -> Result<()> {
    use std::fmt::Write as _;
    let b = &sim.bonds;
    let (lo, hi) = sim.elements.bounds();
    crate::dem::output::write_lammps_data_typed(path, sim, lo, hi, b.len(), |k| k + 1)?;
    let mut coeffs = String::with_capacity(140 * b.len());
    for k in 0..b.len() {
        let c = lammps_bond_coeffs(sim, k);
        let _ = writeln!(coeffs, "bond_coeff {} {:.17e} {:.17e} {:.17e} {:.17e} 1e30 1e30 1e30 1e30 0 0 0 0", k + 1, c[0], c[1], c[2], c[3]);
    }
    let mut cpath = path.as_os_str().to_owned();
    cpath.push(".coeffs");
    crate::io::atomic_write(Path::new(&cpath), coeffs.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn undamped(n: usize) -> (Simulation, BenchCase) {
        let (mut sim, case) = lattice(n, 3).unwrap();
        no_damping(&mut sim);
        comparison_dt(&mut sim, &case).unwrap();
        (sim, case)
    }

    /// The records start at rest, come every `every` steps (and at the last), carry the
    /// step of their positions, and the top grip is pulled back (negative z) in tension.
    #[test]
    fn physics_records_are_labelled_by_the_step_of_their_positions() {
        let (mut sim, case) = undamped(2000);
        let mut twin = sim.clone();
        let dt = sim.dt();
        assert!(dt <= sim.params.dt_safety * sim.dt_critical() * (1.0 + 1e-12));
        assert_eq!((sim.params.local_damping, sim.params.viscous_per_s), (0.0, 0.0));
        let run = run_physics(&mut sim, &case, 50, 20).unwrap();
        let steps: Vec<u64> = run.records.iter().map(|r| r.step).collect();
        assert_eq!(steps, vec![0, 20, 40, 50]);
        for r in &run.records {
            assert_eq!(r.time_s, r.step as f64 * dt);
        }
        let fz = run.records[3].force[2];
        assert!(fz < 0.0, "tension pulls the top grip back: {fz}");
        // Stress-free at rest (up to the rounding of ℓ − ℓ₀).
        assert!(Vector3::from(run.records[0].force).norm() < 1e-9 * fz.abs(), "{:?}", run.records[0].force);
        // The record of step 40 is the force computed from the positions of step 40,
        // i.e. the one standing after 41 steps.
        twin.run(41).unwrap();
        let f = grip_force(&twin, &member_mask(&twin, &case.top));
        assert_eq!(f.z.to_bits(), run.records[2].force[2].to_bits());
        // Bonds with both ends in the set do not count: over all elements nothing is left.
        assert_eq!(grip_force(&twin, &vec![true; twin.elements.len()]), Vector3::zeros());
    }

    /// The LAMMPS coefficients are matpipe's law bond by bond, and the data file gives each
    /// bond its own type.
    #[test]
    fn lammps_physics_data_has_one_type_per_bond_with_its_own_stiffness() {
        let (sim, _) = undamped(500);
        let b = 7;
        let r = sim.bonds.radius[b];
        let (a, i) = (std::f64::consts::PI * r * r, std::f64::consts::PI * r.powi(4) / 4.0);
        let (kn, ks) = (sim.bonds.kn[b], sim.bonds.ks[b]);
        let c = lammps_bond_coeffs(&sim, b);
        let want = [kn * a, ks * a, ks * 2.0 * i, kn * i];
        for k in 0..4 {
            assert!((c[k] - want[k]).abs() <= 1e-15 * want[k], "coefficient {k}: {} vs {}", c[k], want[k]);
        }
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("a.data");
        write_lammps_physics_data(&p, &sim).unwrap();
        let data = std::fs::read_to_string(&p).unwrap();
        let nb = sim.bonds.len();
        assert!(data.contains(&format!("\n{nb} bond types\n")), "one type per bond");
        let coeffs = std::fs::read_to_string(d.path().join("a.data.coeffs")).unwrap();
        assert_eq!(coeffs.lines().count(), nb);
        let line = coeffs.lines().nth(b).unwrap();
        let v: Vec<f64> = line.split_whitespace().skip(2).map(|x| x.parse().unwrap()).collect();
        assert!(line.starts_with(&format!("bond_coeff {} ", b + 1)));
        assert_eq!(v.len(), 12);
        assert_eq!(&v[..4], &c[..]);
        assert_eq!(&v[8..], &[0.0; 4], "undamped");
    }
}
