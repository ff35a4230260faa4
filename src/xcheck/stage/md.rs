//! The finite-temperature LAMMPS series: relaxed cells per potential and size, NPT then
//! NVE deformation per temperature and replica (in parallel), the per-temperature means,
//! the cost table and the Wachtman fits anchored at the 0 K constants.

use std::collections::BTreeMap;
use std::path::Path;
use std::time::Duration;

use rayon::prelude::*;
use serde_json::{json, Value};

use super::params::Params;
use super::gpa;
use crate::elastic::wachtman::fit_wachtman;
use crate::error::Result;
use crate::pipeline::RunContext;
use crate::xcheck::cells::Cell;
use crate::xcheck::elastic_md::{replica, zero_k, Job, MdOptions, Replica, ZeroKOptions};
use crate::xcheck::fits::mean_se;
use crate::xcheck::lammps::Lammps;
use crate::xcheck::potentials;

/// One MD job of the temperature series.
struct MdJob {
    group: String,
    pot: &'static potentials::Potential,
    cell: Cell,
    t_k: f64,
    index: usize,
}

/// A group of the series: label, potential and relaxed cell.
type Group = (String, &'static potentials::Potential, Cell);

/// What every step of the series needs.
struct Md<'a> {
    p: &'a Params,
    l: &'a Lammps,
    root: &'a Path,
    out: &'a Path,
    ctx: &'a RunContext<'a>,
    timeout: Duration,
    opts: MdOptions,
}

/// The finite-temperature series (`results.json → md`) on the relaxed Ni cells of every
/// MD potential and size (and the alloy cells with `md_alloy`), anchored at the 0 K
/// constants `c0_known` of the same potential where the 0 K routes ran.
#[allow(clippy::too_many_arguments)]
pub(super) fn run_md(
    p: &Params,
    l: &Lammps,
    root: &Path,
    out: &Path,
    alloy: &[(String, Cell)],
    c0_known: &BTreeMap<String, [f64; 3]>,
    ctx: &RunContext<'_>,
    timeout: Duration,
) -> Result<Value> {
    let opts = MdOptions {
        dt_ps: p.md_timestep_ps,
        equil_steps: p.md_equil_steps,
        deform_steps: p.md_deform_steps,
        max_strain: p.md_max_strain,
        sample_every: 10,
    };
    let md = Md { p, l, root, out, ctx, timeout, opts };
    let (groups, a0, anchor) = md.groups(alloy, c0_known)?;
    let (jobs, reps) = md.replicas(&groups)?;
    let reps: Vec<(&MdJob, Replica)> = jobs.iter().zip(reps).collect();
    // Aggregate per group and temperature.
    let mut series = vec![];
    let mut cost = vec![];
    let mut wacht = serde_json::Map::new();
    for (g, _, cell) in &groups {
        let (ts, cs, ses_all, wall_g) = md.series(g, cell, &reps, &a0, &mut series);
        cost.extend(md.cost(g, cell, &ses_all, wall_g));
        wacht.insert(g.clone(), wachtman(g, &ts, &cs, &anchor));
    }
    let rep_rows: Vec<Value> = reps
        .iter()
        .map(|(j, r)| json!({"group": j.group, "atoms": j.cell.len(), "T_K": r.t_k, "replica": r.index, "axis": r.index % 3, "T_mean_K": r.t_mean_k, "a_npt_angstrom": r.a_npt_angstrom, "wall_s": r.wall_s, "c": gpa(&r.c)}))
        .collect();
    let pots: Vec<&str> = p.md_potentials.iter().map(|n| potentials::by_name(n).map(|x| x.source)).collect::<Result<_>>()?;
    let anchors: serde_json::Map<String, Value> = anchor.iter().map(|(g, c)| (g.clone(), json!([c[0] / 1e9, c[1] / 1e9, c[2] / 1e9]))).collect();
    Ok(json!({"potential": p.md_potentials.join(", "), "source": pots.join("; "), "zero_k_GPa": anchors, "options": md.opts, "rate_per_s": md.opts.rate_per_s(), "series": series, "replicas": rep_rows, "cost": cost, "wachtman": wacht}))
}

impl Md<'_> {
    /// The relaxed cells of the series, their 0 K lattice parameters and the 0 K
    /// constants anchoring each group's Wachtman fit.
    #[allow(clippy::type_complexity)]
    fn groups(&self, alloy: &[(String, Cell)], c0_known: &BTreeMap<String, [f64; 3]>) -> Result<(Vec<Group>, serde_json::Map<String, Value>, BTreeMap<String, [f64; 3]>)> {
        let (p, l, root, out, timeout) = (self.p, self.l, self.root, self.out, self.timeout);
        let mut groups: Vec<Group> = vec![];
        let rel_dir = out.join("lammps").join("md_relax");
        let mut a0 = serde_json::Map::new();
        // T = 0 anchors of the Wachtman fits, per group: the 0 K energy route of the same potential.
        let mut anchor: BTreeMap<String, [f64; 3]> = Default::default();
        for name in &p.md_potentials {
            let mdpot = potentials::by_name(name)?;
            for &n in &p.md_cells {
                let files = mdpot.resolve(root, l.potentials_dir.as_deref())?;
                let job = Job { lmp: l, pot: mdpot, files, dir: rel_dir.clone(), timeout };
                let (cell, _) = job.relax(&Cell::fcc(n, mdpot.a0_ni)?, &format!("ni{n}_{name}"))?;
                let g = format!("Ni {} atoms ({})", cell.len(), mdpot.name);
                a0.insert(g.clone(), json!((cell.volume() / (cell.len() as f64 / 4.0)).cbrt()));
                let c = match c0_known.get(name) {
                    Some(c) => *c,
                    None => {
                        let job = Job { lmp: l, pot: mdpot, files: mdpot.resolve(root, l.potentials_dir.as_deref())?, dir: out.join("lammps").join(format!("md_zero_k_{name}")), timeout };
                        zero_k(&job, &Cell::fcc(p.ni_cell, mdpot.a0_ni)?, "ni", &ZeroKOptions::default())?.energy.values()
                    }
                };
                anchor.insert(g.clone(), c);
                groups.push((g, mdpot, cell));
            }
        }
        if p.md_alloy {
            let apot = potentials::by_name(&p.alloy_potential)?;
            let files = apot.resolve(root, l.potentials_dir.as_deref())?;
            for (i, (label, c)) in alloy.iter().enumerate() {
                let job = Job { lmp: l, pot: apot, files: files.clone(), dir: rel_dir.clone(), timeout };
                let (cell, _) = job.relax(c, &format!("alloy{i}"))?;
                groups.push((format!("Ni-20Cr {label} ({})", apot.name), apot, cell));
            }
        }
        Ok((groups, a0, anchor))
    }

    /// Every replica of every group and temperature, run in parallel.
    fn replicas(&self, groups: &[Group]) -> Result<(Vec<MdJob>, Vec<Replica>)> {
        let (p, l, root, out, ctx, timeout, opts) = (self.p, self.l, self.root, self.out, self.ctx, self.timeout, &self.opts);
        let mut jobs = vec![];
        for (g, pot, cell) in groups {
            for &t in &p.md_temperatures_K {
                for r in 0..p.md_replicas {
                    jobs.push(MdJob { group: g.clone(), pot, cell: cell.clone(), t_k: t, index: r });
                }
            }
        }
        let total_steps = opts.steps() as f64 * jobs.iter().map(|j| j.cell.len() as f64).sum::<f64>();
        if !jobs.is_empty() {
            ctx.note(&format!("MD: {} runs, {:.2e} atom-steps", jobs.len(), total_steps));
        }
        let pb = ctx.progress(jobs.len() as u64, "finite-T MD");
        let results: Vec<Result<Replica>> = jobs
            .par_iter()
            .enumerate()
            .map(|(i, j)| {
                let files = j.pot.resolve(root, l.potentials_dir.as_deref())?;
                let job = Job { lmp: l, pot: j.pot, files, dir: out.join("lammps").join(format!("md_{i:03}")), timeout };
                let seed = ctx.seed ^ (0x4d44_0000 + i as u64 * 7919);
                let r = replica(&job, &j.cell, j.t_k, j.index, seed, opts, "md");
                pb.inc(1);
                r
            })
            .collect();
        pb.finish_and_clear();
        let reps = results.into_iter().collect::<Result<Vec<Replica>>>()?;
        Ok((jobs, reps))
    }

    /// One group's rows of the series (means and standard errors over the replicas per
    /// temperature) pushed to `series`; returns the temperatures, the mean constants and
    /// standard errors per temperature (C11, C12, C44, Pa) and the group's wall time.
    #[allow(clippy::type_complexity)]
    fn series(&self, g: &str, cell: &Cell, reps: &[(&MdJob, Replica)], a0: &serde_json::Map<String, Value>, series: &mut Vec<Value>) -> (Vec<f64>, [Vec<f64>; 3], [Vec<f64>; 3], f64) {
        let p = self.p;
        let mut ts = vec![];
        let mut cs: [Vec<f64>; 3] = [vec![], vec![], vec![]];
        let mut ses_all: [Vec<f64>; 3] = [vec![], vec![], vec![]];
        let mut wall_g = 0.0;
        for &t in &p.md_temperatures_K {
            let these: Vec<&Replica> = reps.iter().filter(|(j, _)| j.group == g && j.t_k == t).map(|(_, r)| r).collect();
            let mut row = json!({"group": g, "atoms": cell.len(), "T_K": t, "replicas": these.len()});
            for (k, name) in ["C11", "C12", "C44"].iter().enumerate() {
                let v: Vec<f64> = these.iter().map(|r| r.c.values()[k]).collect();
                let (m, se) = mean_se(&v);
                let se = if these.len() > 1 { se } else { these[0].c.errors()[k] };
                row[format!("{name}_GPa")] = json!(m / 1e9);
                row[format!("{name}_se_GPa")] = json!(se / 1e9);
                cs[k].push(m);
                ses_all[k].push(se);
            }
            let w: f64 = these.iter().map(|r| r.wall_s).sum();
            wall_g += w;
            row["T_mean_K"] = json!(mean_se(&these.iter().map(|r| r.t_mean_k).collect::<Vec<_>>()).0);
            let (am, ase) = mean_se(&these.iter().map(|r| r.a_npt_angstrom).collect::<Vec<_>>());
            row["a_npt_angstrom"] = json!(am);
            row["a_npt_se_angstrom"] = json!(ase);
            row["a0_angstrom"] = a0.get(g).cloned().unwrap_or(Value::Null);
            row["wall_s"] = json!(w);
            ts.push(t);
            series.push(row);
        }
        (ts, cs, ses_all, wall_g)
    }

    /// Cost of the group: standard error against replicas (sd/√k from the replica
    /// spread) and wall time.
    fn cost(&self, g: &str, cell: &Cell, ses_all: &[Vec<f64>; 3], wall_g: f64) -> Vec<Value> {
        let (p, opts) = (self.p, &self.opts);
        let mut cost = vec![];
        let nrep = p.md_replicas;
        let wall_per = wall_g / (nrep * p.md_temperatures_K.len()) as f64;
        for k in 1..=nrep.max(1) {
            let mut row = json!({"group": g, "atoms": cell.len(), "replicas": k, "steps_per_replica": opts.steps(),
                                 "atom_steps": (cell.len() as u64 * opts.steps() * k as u64), "wall_s_per_T": wall_per * k as f64});
            for (c, name) in ["C11", "C12", "C44"].iter().enumerate() {
                let mean_se_all = mean_se(&ses_all[c]).0 * (nrep as f64 / k as f64).sqrt();
                row[format!("{name}_se_GPa")] = json!(mean_se_all / 1e9);
            }
            cost.push(row);
        }
        cost
    }
}

/// Wachtman fits (elastic stage) of one group's series, anchored at its 0 K constants.
fn wachtman(g: &str, ts: &[f64], cs: &[Vec<f64>; 3], anchor: &BTreeMap<String, [f64; 3]>) -> Value {
    let mut wg = serde_json::Map::new();
    for (c, name) in ["C11", "C12", "C44"].iter().enumerate() {
        // The 0 K point of the same potential anchors C⁰ (the MD series alone, above the
        // Debye temperature, hardly separates C⁰, B and T_M).
        let (tf, cf): (Vec<f64>, Vec<f64>) = match anchor.get(g) {
            Some(a) => (std::iter::once(0.0).chain(ts.iter().cloned()).collect(), std::iter::once(a[c]).chain(cs[c].iter().cloned()).collect()),
            None => (ts.to_vec(), cs[c].clone()),
        };
        match fit_wachtman(&tf, &cf) {
            Ok(w) => {
                wg.insert(name.to_string(), json!({"C0_GPa": w.c0 / 1e9, "B_GPa_per_K": w.b / 1e9, "TM_K": w.tm, "rms_GPa": w.rms / 1e9, "tm_determined": w.tm_determined, "anchored_at_0K": anchor.contains_key(g)}));
            }
            Err(e) => {
                wg.insert(name.to_string(), json!({"error": e.to_string()}));
            }
        }
    }
    Value::Object(wg)
}
