//! The simulated tensile test of a bonded dog-bone to failure (seed §2.2.6–2.2.7,
//! Tables 11–17, Figure 79).
//!
//! One run ([`run`]):
//!
//! 1. **Specimen** ([`specimen`]): a bonded box carved to the dog-bone of Eq. 63–64,
//!    bonds of a stored isotropic law `kₙ = E_b/d̄`, `kₛ = kₙ/(kₙ/kₛ)` (the bond modulus
//!    E_b over the mean centre distance; PFC's per-bond `E_b/(Rᵢ + Rⱼ)` differs from it
//!    by at most ±8 % for the seed's radii) and the gap strength law
//!    `σ_c = βₙkₙg_max`, `τ_c = βₛkₛg_max` (Eq. 62).
//! 2. **Preprocessing** with the pair potential (§2.2.7.2.2): bond stiffness off; damped
//!    relaxation; then the grips extend or compress the specimen until the mean axial
//!    stress of the measurement spheres lies in `[0, 0.1]` MPa; bonds restored
//!    stress-free at the relaxed positions.
//! 3. **Loading**: the grip elements move axially with the field `v_z = ε̇·(z − z_c)`
//!    (lateral motion free), at the strain rate `ε̇ = I·√(P_ref/ρ)/d̄` of a target
//!    inertial number `I = ε̇d̄/√(P/ρ)` (§2.2.6.3, seed ≈ 10⁻⁴); the measured inertial
//!    number (P the spheres' mean pressure) is reported and a warning given above 10⁻³.
//!    The [`Plasticity`](super::plasticity::Plasticity) driver breaks, re-forms,
//!    hardens and rescans (§2.2.6.1, §2.2.7.1); the pair potential of Eq. 71–74 acts
//!    on top of the bonds (`F_c = F_b + F_ij`, bonded pairs included).
//! 4. **Records** every `record_every` steps ([`Record`]): the engineering stress
//!    `F/A₀` (F the mean reaction of the two grips through bonds and pair forces, A₀
//!    the initial gauge section πa²); the engineering strain of an extensometer on the
//!    gauge length (the mean axial positions of the two element layers at `z = ±L_g/2`);
//!    the grips' engineering strain; the measurement spheres' mean strain (∫sym(L)dt)
//!    and stress (Love–Weber over the bonds and pair forces whose contact points lie in
//!    the sphere, the sphere moving with its elements); the break counters; the gauge
//!    section's volume ([`super::hull`]) every `volume_every` records.
//! 5. **Stop**: after the stress has fallen below `stop_fraction·UTS` past its maximum,
//!    or at `max_strain`.
//!
//! The curve is analysed by the tensile stage's own code ([`analysis`]).

pub mod analysis;
pub mod specimen;

use std::path::Path;
use std::time::Instant;

use nalgebra::{Matrix3, Vector3};
use rand::{Rng, SeedableRng};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::hooks::Driver;
use super::laws::{BondMaterial, StiffnessLaw, StrengthLaw};
use super::loading::{uniaxial, Grip};
use super::measure::MeasurementSpheres;
use super::neighbor::CellGrid;
use super::pairs::{PairForces, PairLaw};
use super::plasticity::{BreakCounts, Hardening, Plasticity, PlasticityParams};
use super::sim::Simulation;
use crate::error::{Error, Result};
pub use specimen::{DogBoneShape, Specimen, SpecimenParams};

/// The pair potential of Eq. 72 in the specimen's units.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
pub struct PairSpec {
    /// Magnitude ε, J.
    pub epsilon_J: f64,
    /// Repulsion distance σ, in d̄.
    pub sigma_rel: f64,
    /// Cut-off R_c, in d̄.
    pub r_cut_rel: f64,
}

/// Hardening in the specimen's units (the non-local length is the specimen height).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum HardeningSpec {
    /// None.
    None,
    /// Eq. 69 on the re-formed bond.
    Local { c2: f64 },
    /// Eq. 69 on the re-formed bond and its neighbours.
    Neighbour { c2: f64 },
    /// Eq. 70 with d measured in specimen heights.
    NonLocal { c1: f64, c2: f64, alpha: f64 },
}

/// Every parameter of a tensile run (SI unless the name says otherwise).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
#[allow(non_snake_case)]
pub struct TensileParams {
    /// Name of the preset these values came from.
    pub preset: String,
    /// Elements in the specimen (about).
    pub elements: usize,
    /// Mean element diameter d̄, m (mass-scaled elements; see [`TensileParams::table13`]).
    pub mean_diameter_m: f64,
    /// Element density, kg/m³.
    pub density_kg_m3: f64,
    /// Void fraction 1 − Φ.
    pub void_fraction: f64,
    /// Bonding gap of the assembly and of rescans, in d̄ (Eq. 8; sets the coordination).
    pub bond_gap_rel: f64,
    /// Bond modulus E_b, Pa (kₙ = E_b/d̄).
    pub bond_modulus_Pa: f64,
    /// kₙ/kₛ.
    pub kn_over_ks: f64,
    /// Bond radius multiplier λ.
    pub bond_radius_factor: f64,
    /// βₙ of Eq. 62.
    pub beta_n: f64,
    /// βₛ of Eq. 62.
    pub beta_s: f64,
    /// g_max of Eq. 60–62 and of permanent removal, in d̄.
    pub g_max_rel: f64,
    /// Re-form failed bonds below g_max (non-hardening plasticity).
    pub reform: bool,
    /// Rescan for new bonds after every failure.
    pub rescan: bool,
    /// Fraction of the normal force restored on a shear re-formation.
    pub restore: f64,
    /// Hardening.
    pub hardening: HardeningSpec,
    /// The pair potential, if any (`pair = "none"` in a scene or `--set` removes it).
    #[serde(default)]
    pub pair: Option<PairSpec>,
    /// Target inertial number of the loading.
    pub inertial_number: f64,
    /// Reference pressure of the rate, Pa (`ε̇ = I·√(P_ref/ρ)/d̄`).
    pub reference_pressure_Pa: f64,
    /// Local damping coefficient.
    pub local_damping: f64,
    /// Largest engineering strain before the run stops.
    pub max_strain: f64,
    /// The run stops once the stress has fallen below this fraction of its maximum.
    pub stop_fraction: f64,
    /// Failure: the strain where the stress first falls below this fraction of the UTS.
    pub failure_fraction: f64,
    /// Measurement spheres (seed: 500).
    pub spheres: usize,
    /// Elements per measurement sphere (seed: about 130).
    pub sphere_elements: f64,
    /// Records over the run (about).
    pub records: usize,
    /// Records between two volume evaluations (0: none).
    pub volume_every: usize,
    /// Gauge strains at which an unloading branch is run (Figure 80).
    pub unload_at: Vec<f64>,
    /// Fraction trimmed at each end of an unloading branch before its linear fit.
    pub unload_trim: f64,
    /// Gauge strains at which `.vtu` and LAMMPS-dump snapshots are written (with an
    /// output folder; the final state is always written there).
    pub snapshots_at: Vec<f64>,
    /// Random seed of the packing and the sphere placement.
    pub seed: u64,
    /// Constants (a, b) of the volumetric many-body term ([`crate::dem::volumetric`];
    /// k̄ = the bonds' mean kₙ; `[0, 0]`: none). a < 0 raises Poisson's ratio.
    #[serde(default)]
    pub volumetric: [f64; 2],
}

impl Default for TensileParams {
    fn default() -> Self {
        Self::table13()
    }
}

impl TensileParams {
    /// The seed's Table 13 model (the Nimonic 75 validation run of Table 14).
    ///
    /// σ: Table 13 prints 12/13 d̄ (0.923 d̄); the text says twice the smallest radius,
    /// d_min = 0.9167 d̄ (Table 13's d_min/d̄). The two differ by 0.7 %; we keep the
    /// table's value.
    ///
    /// The seed gives every length in d̄ but not d̄ itself ("element sizes are increased
    /// by several orders of magnitude", §2.2.4.2); d̄ enters the physics only through
    /// the ratio of the pair potential's ε (J) to the bonds' E_b·d̄³. We take d̄ = 0.1 m:
    /// the pair force at the potential's range is then of the bond forces' order at
    /// yield (Table 15's "most viable" F_p/F_b between 0.1 and 10); at d̄ = 1 mm the pair
    /// forces would exceed the bonds' by ~10⁴, at 1 m they would vanish. The bonding gap
    /// 0.13 d̄ gives 9.55 after preprocessing on the seed's 15,512-element specimen (9.1 at
    /// 2,000 elements, which have more surface) against the table's 9.6; g_max = d̄ (Table 13)
    /// is the permanent-removal gap and the strength gap of Eq. 62, so
    /// τ_c = βₛ·kₛ·d̄ = βₛ·E_b/5 = 142.6 MPa.
    ///
    /// The seed gives no bond radius multiplier λ either. With λ = 1 our Table 11
    /// network has E ≈ 730 GPa — the affine estimate of a bonded packing,
    /// `E ≈ (N_b ℓ²/V)(kₙA/5 + 2kₛA/15)·(1 + ν)(1 − 2ν)/(1 − ν) ≈ 0.69·E_b`, agrees —
    /// 4.3 times the seed's 169 GPa; λ = 0.5 (a quarter of the bond area, a common PFC
    /// choice) gives 183 and 129 GPa for the bonds of Tables 11 and 13, against the
    /// seed's 169 and 136 GPa. Both presets take λ = 0.5.
    pub fn table13() -> Self {
        TensileParams {
            preset: "table13".into(),
            elements: specimen::SEED_ELEMENTS,
            mean_diameter_m: 0.1,
            density_kg_m3: 8908.0,
            void_fraction: 0.40,
            bond_gap_rel: 0.13,
            bond_modulus_Pa: 5.926e11,
            kn_over_ks: 5.0,
            bond_radius_factor: 0.5,
            beta_n: 1e25,
            beta_s: 1.2032e-3,
            g_max_rel: 1.0,
            reform: true,
            rescan: true,
            restore: 0.0,
            hardening: HardeningSpec::None,
            pair: Some(PairSpec { epsilon_J: 9.3176e4, sigma_rel: 12.0 / 13.0, r_cut_rel: 1.48 }),
            inertial_number: 1e-4,
            reference_pressure_Pa: 1e8,
            local_damping: 0.7,
            max_strain: 0.6,
            stop_fraction: 0.3,
            failure_fraction: 0.5,
            spheres: 500,
            sphere_elements: 130.0,
            records: 2000,
            volume_every: 10,
            unload_at: vec![],
            unload_trim: 0.2,
            snapshots_at: vec![],
            seed: 1,
            volumetric: [0.0; 2],
        }
    }

    /// The seed's Table 11 model (non-hardening plasticity, §2.2.6): bond modulus
    /// 1.0595×10¹² Pa, kₙ/kₛ = 5, g = 0.08 d̄ for bonding and failure, βₙ = 0.04 and
    /// βₛ = 0.019 (the middles of the table's ranges), no pair potential.
    pub fn table11() -> Self {
        TensileParams {
            preset: "table11".into(),
            bond_gap_rel: 0.08,
            bond_modulus_Pa: 1.0595e12,
            beta_n: 0.04,
            beta_s: 0.019,
            g_max_rel: 0.08,
            pair: None,
            density_kg_m3: 8908.0,
            ..Self::table13()
        }
    }

    /// A preset by name (`table13`, `table11`; case-insensitive).
    pub fn preset(name: &str) -> Result<Self> {
        match name.to_ascii_lowercase().as_str() {
            "table13" => Ok(Self::table13()),
            "table11" => Ok(Self::table11()),
            _ => Err(Error::invalid("tensile preset", format!("unknown preset '{name}'; expected table13 or table11"))),
        }
    }

    /// `self` with the keys of `t` set (TOML values of the fields; `preset` is ignored,
    /// `pair = "none"` removes the pair potential). An unknown key is an error that
    /// lists the known ones.
    pub fn overlay(&self, t: &toml::Table) -> Result<Self> {
        let mut v = toml::Value::try_from(self).map_err(|e| Error::invalid("dem.tensile", e.to_string()))?;
        let base = v.as_table_mut().expect("a struct serialises to a table");
        let known: Vec<String> = base.keys().cloned().chain(["pair".to_owned()]).collect();
        for (k, val) in t {
            if k == "preset" {
                continue;
            }
            if !known.contains(k) {
                return Err(Error::invalid(format!("dem.tensile.{k}"), format!("unknown parameter; expected one of: {}", known.join(", "))));
            }
            if k == "pair" && val.as_str().is_some_and(|s| s.eq_ignore_ascii_case("none")) {
                base.remove("pair");
            } else {
                base.insert(k.clone(), val.clone());
            }
        }
        let p: TensileParams = v.try_into().map_err(|e: toml::de::Error| Error::invalid("dem.tensile", e.message().to_owned()))?;
        p.validate()?;
        Ok(p)
    }

    /// The parameters of a `[dem.tensile]` table: its `preset` (default `table13`) with
    /// the table's other keys set ([`TensileParams::overlay`]).
    pub fn from_table(t: &toml::Table) -> Result<Self> {
        let name = match t.get("preset") {
            None => "table13",
            Some(v) => v.as_str().ok_or_else(|| Error::invalid("dem.tensile.preset", format!("{v}: expected a string")))?,
        };
        Self::preset(name)?.overlay(t)
    }

    /// Check ranges.
    pub fn validate(&self) -> Result<()> {
        let pos = |k: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(Error::invalid(format!("dem.tensile.{k}"), format!("{v}: must be positive")))
            }
        };
        pos("mean_diameter_m", self.mean_diameter_m)?;
        pos("density_kg_m3", self.density_kg_m3)?;
        pos("bond_modulus_Pa", self.bond_modulus_Pa)?;
        pos("kn_over_ks", self.kn_over_ks)?;
        pos("beta_n", self.beta_n)?;
        pos("beta_s", self.beta_s)?;
        pos("g_max_rel", self.g_max_rel)?;
        pos("inertial_number", self.inertial_number)?;
        pos("reference_pressure_Pa", self.reference_pressure_Pa)?;
        pos("max_strain", self.max_strain)?;
        let lim = crate::dem::volumetric::VolumetricParams::MAX_ABS;
        if !self.volumetric.iter().all(|v| v.is_finite() && v.abs() <= lim) {
            return Err(Error::invalid(
                "dem.tensile.volumetric",
                format!("{:?}: expected [a, b], each finite and within ±{lim} (deviatoric a, volumetric b)", self.volumetric),
            ));
        }
        pos("sphere_elements", self.sphere_elements)?;
        if !(self.void_fraction > 0.2 && self.void_fraction < 0.6) {
            return Err(Error::invalid("dem.tensile.void_fraction", format!("{}: expected 0.2–0.6", self.void_fraction)));
        }
        if !(self.bond_gap_rel >= 0.0 && self.bond_gap_rel <= self.g_max_rel) {
            return Err(Error::invalid(
                "dem.tensile.bond_gap_rel",
                format!("{}: need 0 ≤ bonding gap ≤ g_max_rel = {}", self.bond_gap_rel, self.g_max_rel),
            ));
        }
        for (k, v) in [("stop_fraction", self.stop_fraction), ("failure_fraction", self.failure_fraction), ("unload_trim", self.unload_trim)] {
            if !(v > 0.0 && v < 1.0) && !(k == "unload_trim" && v == 0.0) {
                return Err(Error::invalid(format!("dem.tensile.{k}"), format!("{v}: expected a fraction in (0, 1)")));
            }
        }
        if self.unload_trim >= 0.5 {
            return Err(Error::invalid("dem.tensile.unload_trim", format!("{}: must be below 0.5", self.unload_trim)));
        }
        if self.records < 20 {
            return Err(Error::invalid("dem.tensile.records", format!("{}: need at least 20", self.records)));
        }
        if let Some(p) = &self.pair {
            if !(p.epsilon_J.is_finite() && p.epsilon_J >= 0.0 && p.sigma_rel > 0.0 && p.r_cut_rel > p.sigma_rel) {
                return Err(Error::invalid("dem.tensile.pair", format!("{p:?}: need ε ≥ 0, σ > 0, R_c > σ")));
            }
        }
        self.plasticity(1.0).validate()
    }

    /// The bond material.
    pub fn material(&self) -> BondMaterial {
        let kn = self.bond_modulus_Pa / self.mean_diameter_m;
        BondMaterial {
            stiffness: StiffnessLaw::Isotropic { kn, ks: kn / self.kn_over_ks },
            strength: StrengthLaw::Gap { beta_n: self.beta_n, beta_s: self.beta_s, g_max: self.g_max_rel * self.mean_diameter_m },
            lambda: self.bond_radius_factor,
        }
    }

    /// The plasticity driver's parameters for a specimen of height `height_m`.
    pub fn plasticity(&self, height_m: f64) -> PlasticityParams {
        let d = self.mean_diameter_m;
        PlasticityParams {
            g_max: self.g_max_rel * d,
            bond_gap: self.bond_gap_rel * d,
            reform: self.reform,
            rescan: self.rescan,
            restore: self.restore,
            hardening: match self.hardening {
                HardeningSpec::None => Hardening::None,
                HardeningSpec::Local { c2 } => Hardening::Local { c2 },
                HardeningSpec::Neighbour { c2 } => Hardening::Neighbour { c2 },
                HardeningSpec::NonLocal { c1, c2, alpha } => Hardening::NonLocal { c1, c2, alpha, length: height_m },
            },
        }
    }

    /// The specimen's parameters.
    pub fn specimen(&self) -> SpecimenParams {
        SpecimenParams {
            elements: self.elements,
            mean_radius_m: 0.5 * self.mean_diameter_m,
            density_kg_m3: self.density_kg_m3,
            void_fraction: self.void_fraction,
            bond_gap_rel: 2.0 * self.bond_gap_rel,
            material: self.material(),
            local_damping: self.local_damping,
            grip_thickness: 1.0,
        }
    }

    /// The loading strain rate ε̇ = I·√(P_ref/ρ)/d̄, 1/s.
    pub fn strain_rate(&self) -> f64 {
        self.inertial_number * (self.reference_pressure_Pa / self.density_kg_m3).sqrt() / self.mean_diameter_m
    }
}

/// One record of a run (SI; strains engineering unless named otherwise; tension positive).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[allow(non_snake_case)]
pub struct Record {
    /// Step.
    pub step: u64,
    /// Time, s.
    pub time_s: f64,
    /// Extensometer strain over the gauge length.
    pub gauge_strain: f64,
    /// Strain of the grip separation.
    pub grip_strain: f64,
    /// Engineering stress F/A₀, Pa.
    pub stress_Pa: f64,
    /// Spheres' mean strain xx, yy, zz (∫sym(L)dt).
    pub sphere_strain: [f64; 3],
    /// Spheres' mean stress xx, yy, zz, Pa.
    pub sphere_stress_Pa: [f64; 3],
    /// Live bonds.
    pub bonds: u64,
    /// Failures in tension so far.
    pub breaks_tension: u64,
    /// Failures in shear so far.
    pub breaks_shear: u64,
    /// Bonds removed for good so far.
    pub removed: u64,
    /// Re-formations so far.
    pub reformed: u64,
    /// Bonds formed by rescans so far.
    pub formed: u64,
    /// Gauge volume, tight (layered) envelope, m³ (0 when not evaluated).
    pub volume_envelope_m3: f64,
    /// Gauge volume, convex hull, m³ (0 when not evaluated).
    pub volume_hull_m3: f64,
    /// Current height of the gauge elements, m (with the volumes).
    pub gauge_height_m: f64,
    /// Measured inertial number ε̇d̄/√(|P|/ρ).
    pub inertial_number: f64,
    /// Mean |pair force| over mean |bond force| (F_p/F_b of Table 15).
    pub pair_to_bond_force: f64,
    /// Time step at the record, s (the critical step follows bonds and pairs).
    pub dt_s: f64,
}

/// An unloading branch (Figure 80).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[allow(non_snake_case)]
pub struct Unloading {
    /// Gauge strain where unloading started.
    pub from_strain: f64,
    /// (gauge strain, stress Pa) along the branch.
    pub curve: Vec<(f64, f64)>,
    /// Unloading modulus (linear fit after symmetric trimming), Pa.
    pub modulus_Pa: Option<f64>,
}

/// Preprocessing with the pair potential (§2.2.7.2.2).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[allow(non_snake_case)]
pub struct Preprocessing {
    /// Steps of damped relaxation (part I).
    pub relax_steps: u64,
    /// Steps of grip motion (part II).
    pub grip_steps: u64,
    /// Mean axial stress at the end, Pa.
    pub final_stress_Pa: f64,
    /// (step, mean axial stress Pa) along the way (Figure 78).
    pub history: Vec<(u64, f64)>,
}

/// Everything a run produced.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[allow(non_snake_case)]
pub struct TensileRun {
    /// The parameters.
    pub params: TensileParams,
    /// Elements of the specimen.
    pub elements: usize,
    /// Initial bonds (after preprocessing).
    pub bonds_initial: usize,
    /// Live bonds at the end.
    pub bonds_final: usize,
    /// Initial coordination 2·bonds/elements.
    pub coordination: f64,
    /// The shape (d̄ units).
    pub shape: DogBoneShape,
    /// Initial gauge section, m².
    pub gauge_area_m2: f64,
    /// Initial gauge length, m.
    pub gauge_length_m: f64,
    /// Loading strain rate, 1/s.
    pub strain_rate_per_s: f64,
    /// Time step, s.
    pub dt_s: f64,
    /// Preprocessing, when a pair potential is on.
    pub preprocessing: Option<Preprocessing>,
    /// The records.
    pub records: Vec<Record>,
    /// Break counters at the end.
    pub counts: BreakCounts,
    /// Unloading branches.
    pub unloading: Vec<Unloading>,
    /// Steps of the loading.
    pub steps: u64,
    /// Why the run stopped.
    pub stop: String,
    /// The loading ended at an element's ejection ([`EJECTION_SPEED`]): past the UTS the
    /// analysis takes the last record's strain as the strain to failure (the fracture's
    /// onset); before it the run has none.
    #[serde(default)]
    pub ejected: bool,
    /// Wall time of the box generation, s.
    pub generation_s: f64,
    /// Wall time of the loading, s.
    pub loading_s: f64,
    /// Total wall time, s.
    pub wall_s: f64,
    /// Threads.
    pub threads: usize,
    /// The fracture plane at the end, from the centre, in specimen heights
    /// ([`fracture_plane`]).
    pub fracture_z_rel: Option<f64>,
    /// Where bonds failed, for a polycrystal specimen.
    pub sites: Option<crate::dem::plasticity::BreakSites>,
}

/// Measurement state of a run: extensometer layers, spheres, gauge points.
#[derive(Debug, Clone)]
struct Gauges {
    lower: Vec<u32>,
    upper: Vec<u32>,
    l0: f64,
    grip_l0: f64,
    top: Vec<bool>,
    bottom: Vec<bool>,
    top_list: Vec<u32>,
    bottom_list: Vec<u32>,
    area0: f64,
    spheres: MeasurementSpheres,
    centre0: Vec<Vector3<f64>>,
    x0: Vec<Vector3<f64>>,
    gauge: Vec<u32>,
    layers: usize,
}

fn mean_z(sim: &Simulation, set: &[u32]) -> f64 {
    set.iter().map(|&k| sim.elements.x[k as usize].z).sum::<f64>() / set.len().max(1) as f64
}

impl Gauges {
    fn new(spec: &Specimen, p: &TensileParams) -> Result<Self> {
        let sim = &spec.sim;
        let d = spec.dbar;
        let zc = spec.centre.z;
        let half = 0.5 * spec.shape.gauge_length * d;
        let layer = |z0: f64| -> Vec<u32> {
            (0..sim.elements.len() as u32).filter(|&k| (sim.elements.x[k as usize].z - z0).abs() <= 0.5 * d).collect()
        };
        let (lower, upper) = (layer(zc - half), layer(zc + half));
        if lower.is_empty() || upper.is_empty() {
            return Err(Error::invalid("tensile extensometer", "no element at an end of the gauge length"));
        }
        let n = sim.elements.len();
        let mut top = vec![false; n];
        let mut bottom = vec![false; n];
        spec.top.iter().for_each(|&k| top[k as usize] = true);
        spec.bottom.iter().for_each(|&k| bottom[k as usize] = true);
        // Spheres of about `sphere_elements` elements, fully inside the gauge cylinder.
        let v_el = std::f64::consts::PI / 6.0 * (1.0 + 1.0 / 144.0);
        let rs = (p.sphere_elements * v_el / (1.0 - p.void_fraction) * 3.0 / (4.0 * std::f64::consts::PI)).cbrt() * d;
        let a = spec.shape.gauge_radius * d;
        if !(rs < 0.9 * a && rs < 0.9 * half) {
            return Err(Error::invalid(
                "measurement spheres",
                format!("a sphere of {} elements (radius {:.2} d̄) does not fit in the gauge section (radius {:.2} d̄)", p.sphere_elements, rs / d, a / d),
            ));
        }
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(p.seed ^ 0x5eed_5e7e);
        let mut centre = Vec::with_capacity(p.spheres);
        while centre.len() < p.spheres {
            let (x, y) = (rng.gen_range(-1.0..1.0) * (a - rs), rng.gen_range(-1.0..1.0) * (a - rs));
            let z = rng.gen_range(-1.0..1.0) * (half - rs);
            if x * x + y * y <= (a - rs) * (a - rs) {
                centre.push(spec.centre + Vector3::new(x, y, z));
            }
        }
        let spheres = MeasurementSpheres::at(sim, centre.clone(), rs);
        let l0 = mean_z(sim, &upper) - mean_z(sim, &lower);
        Ok(Gauges {
            lower,
            upper,
            l0,
            grip_l0: spec.grip_separation(sim),
            top,
            bottom,
            top_list: spec.top.clone(),
            bottom_list: spec.bottom.clone(),
            area0: spec.gauge_area(),
            spheres,
            centre0: centre,
            x0: sim.elements.x.clone(),
            gauge: spec.gauge.clone(),
            layers: (spec.shape.gauge_length / 2.0).round().max(4.0) as usize,
        })
    }

    fn gauge_strain(&self, sim: &Simulation) -> f64 {
        (mean_z(sim, &self.upper) - mean_z(sim, &self.lower)) / self.l0 - 1.0
    }

    /// Mean axial reaction of the two grips, N (tension positive): bonds and pairs with
    /// one end in a grip.
    fn grip_force(&self, sim: &Simulation) -> f64 {
        let mut f_top = 0.0;
        let mut f_bot = 0.0;
        let mut add = |i: usize, j: usize, fz_on_j: f64| {
            for (mask, acc) in [(&self.top, &mut f_top), (&self.bottom, &mut f_bot)] {
                if mask[i] != mask[j] {
                    *acc += if mask[j] { fz_on_j } else { -fz_on_j };
                }
            }
        };
        let b = &sim.bonds;
        for k in 0..b.len() {
            if b.is_alive(k) {
                add(b.i[k] as usize, b.j[k] as usize, b.state.force(k).z);
            }
        }
        if let Some(p) = &sim.pairs {
            for k in 0..p.len() {
                add(p.i[k] as usize, p.j[k] as usize, p.force[k].z);
            }
        }
        // The specimen pulls the top grip down and the bottom grip up in tension.
        0.5 * (-f_top + f_bot)
    }

    /// The spheres' mean stress (xx, yy, zz), Pa, each sphere moved with its elements.
    fn sphere_stress(&self, sim: &Simulation) -> [f64; 3] {
        let sp = &self.spheres;
        if sp.is_empty() {
            return [0.0; 3];
        }
        let e = &sim.elements;
        let centres: Vec<Vector3<f64>> = sp
            .elements
            .iter()
            .zip(&self.centre0)
            .map(|(list, c)| {
                if list.is_empty() {
                    return *c;
                }
                let u = list.iter().fold(Vector3::zeros(), |a, &k| a + (e.x[k as usize] - self.x0[k as usize]));
                c + u / list.len() as f64
            })
            .collect();
        let mut lists: Vec<(Vector3<f64>, usize, usize)> = vec![];
        let b = &sim.bonds;
        lists.extend((0..b.len()).filter(|&k| b.is_alive(k)).map(|k| (b.state.force(k), b.i[k] as usize, b.j[k] as usize)));
        if let Some(p) = &sim.pairs {
            lists.extend((0..p.len()).map(|k| (p.force[k], p.i[k] as usize, p.j[k] as usize)));
        }
        let cps: Vec<Vector3<f64>> = lists.iter().map(|&(_, i, j)| (e.x[i] + e.x[j]) * 0.5).collect();
        if cps.is_empty() {
            return [0.0; 3];
        }
        let grid = CellGrid::build(&cps, sp.radius.max(2.0 * e.mean_radius()));
        let vol = 4.0 / 3.0 * std::f64::consts::PI * sp.radius.powi(3);
        let per: Vec<[f64; 3]> = centres
            .par_iter()
            .map(|c| {
                let mut s = [0.0; 3];
                grid.for_each_within(&cps, c, sp.radius, |q| {
                    let (f, i, j) = lists[q as usize];
                    let d = e.x[j] - e.x[i];
                    for a in 0..3 {
                        s[a] -= f[a] * d[a];
                    }
                });
                s
            })
            .collect();
        let mut s = [0.0; 3];
        for p in &per {
            for a in 0..3 {
                s[a] += p[a] / vol;
            }
        }
        s.map(|v| v / centres.len() as f64)
    }

    fn sphere_strain(&self) -> [f64; 3] {
        let n = self.spheres.len().max(1) as f64;
        let m = self.spheres.strain.iter().fold(Matrix3::zeros(), |a, s| a + s) / n;
        [m[(0, 0)], m[(1, 1)], m[(2, 2)]]
    }

    /// (layered envelope, convex hull, current gauge height) of the gauge elements.
    fn volume(&self, sim: &Simulation) -> Result<(f64, f64, f64)> {
        let pts: Vec<Vector3<f64>> = self.gauge.iter().map(|&k| sim.elements.x[k as usize]).collect();
        let env = super::hull::layered_envelope_volume(&pts, 2, self.layers)?;
        let hull = super::hull::convex_hull_volume(&pts)?;
        let (lo, hi) = pts.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| (a.min(x.z), b.max(x.z)));
        Ok((env, hull, hi - lo))
    }
}

/// The driver of the loading: plasticity every step, records every `every` steps.
struct Loading<'a> {
    plast: Option<Plasticity>,
    gauges: &'a mut Gauges,
    every: u64,
    records: Vec<Record>,
    rate: f64,
    dbar: f64,
    rho: f64,
    volume_every: usize,
    peak: f64,
    stop_fraction: f64,
    max_strain: f64,
    /// Bond-chain wave speed, m/s (the [`EJECTION_SPEED`] guard).
    wave_speed: f64,
    /// [`Loading::done`] by an ejection.
    ejected: bool,
    done: Option<String>,
    error: Option<Error>,
}

impl Loading<'_> {
    fn record(&mut self, sim: &Simulation) -> Result<Record> {
        let g = &mut *self.gauges;
        let c = self.plast.as_ref().map(|p| p.counts).unwrap_or_default();
        let ss = g.sphere_stress(sim);
        let pressure = (ss[0] + ss[1] + ss[2]).abs() / 3.0;
        let mut r = Record {
            step: sim.steps(),
            time_s: sim.time(),
            gauge_strain: g.gauge_strain(sim),
            grip_strain: (mean_z(sim, &g.top_list) - mean_z(sim, &g.bottom_list)) / g.grip_l0 - 1.0,
            stress_Pa: g.grip_force(sim) / g.area0,
            sphere_strain: g.sphere_strain(),
            sphere_stress_Pa: ss,
            bonds: sim.bonds.live() as u64,
            breaks_tension: c.tension,
            breaks_shear: c.shear,
            removed: c.removed,
            reformed: c.reformed,
            formed: c.formed,
            inertial_number: if pressure > 0.0 { self.rate * self.dbar / (pressure / self.rho).sqrt() } else { 0.0 },
            pair_to_bond_force: pair_to_bond(sim),
            dt_s: sim.dt(),
            ..Record::default()
        };
        if self.volume_every > 0 && self.records.len() % self.volume_every == 0 {
            // once the gauge section has come apart (a slab of the envelope with fewer
            // than three elements) there is no volume to measure: the record keeps 0,
            // "not evaluated", which the volume analysis leaves out
            match g.volume(sim) {
                Ok((env, hull, h)) => (r.volume_envelope_m3, r.volume_hull_m3, r.gauge_height_m) = (env, hull, h),
                Err(e) => tracing::debug!("gauge volume not evaluated at step {}: {e}", sim.steps()),
            }
        }
        Ok(r)
    }
}

fn pair_to_bond(sim: &Simulation) -> f64 {
    let Some(p) = &sim.pairs else { return 0.0 };
    let b = &sim.bonds;
    let (mut fb, mut nb) = (0.0, 0usize);
    for k in 0..b.len() {
        if b.is_alive(k) {
            fb += b.state.force(k).norm();
            nb += 1;
        }
    }
    let fp: f64 = p.force.iter().map(|f| f.norm()).sum();
    if nb == 0 || p.is_empty() || fb == 0.0 {
        return 0.0;
    }
    (fp / p.len() as f64) / (fb / nb as f64)
}

impl Driver for Loading<'_> {
    fn period(&self) -> u64 {
        self.every
    }

    fn after_forces(&mut self, sim: &mut Simulation) -> Result<()> {
        match &mut self.plast {
            Some(p) => p.after_forces(sim),
            None => Ok(()),
        }
    }

    fn periodic(&mut self, sim: &mut Simulation) -> Result<()> {
        if self.done.is_some() {
            return Ok(());
        }
        self.gauges.spheres.integrate(sim, self.every as f64 * sim.dt());
        if let Some(why) = ejection(sim, self.wave_speed, self.records.last()) {
            // the state is already an artefact: no record of it
            self.done = Some(why);
            self.ejected = true;
            return Ok(());
        }
        match self.record(sim) {
            Ok(r) => {
                self.peak = self.peak.max(r.stress_Pa);
                if r.gauge_strain >= self.max_strain || r.grip_strain >= self.max_strain {
                    self.done = Some(format!("maximum strain {} reached", self.max_strain));
                } else if self.peak > 0.0 && r.stress_Pa < self.stop_fraction * self.peak && r.grip_strain > 0.0 {
                    self.done = Some(format!("stress fell below {} of its maximum (failure)", self.stop_fraction));
                }
                self.records.push(r);
                Ok(())
            }
            Err(e) => {
                self.error = Some(e);
                Ok(())
            }
        }
    }
}

/// Preprocessing (§2.2.7.2.2): bonds off, damped relaxation, then grips until the mean
/// axial stress lies in `[0, 0.1]` MPa; bonds back on, stress-free.
fn preprocess(spec: &mut Specimen, g: &Gauges, p: &TensileParams) -> Result<Preprocessing> {
    const WINDOW: (f64, f64) = (0.0, 0.1e6);
    let sim = &mut spec.sim;
    for b in 0..sim.bonds.len() {
        sim.bonds.kn[b] = 0.0;
        sim.bonds.ks[b] = 0.0;
    }
    sim.stiffness_changed();
    let block = 50u64;
    let mut hist = vec![];
    let mut relax = 0u64;
    let axial = |sim: &Simulation| g.sphere_stress(sim)[2];
    let mut s = axial(sim);
    hist.push((0, s));
    // Part I: relax until the kinetic energy settles (or the window is met).
    let mut ke_prev = f64::INFINITY;
    while relax < 20_000 {
        sim.run(block)?;
        relax += block;
        s = axial(sim);
        hist.push((relax, s));
        if (WINDOW.0..=WINDOW.1).contains(&s) {
            break;
        }
        let ke = sim.kinetic_energy();
        if relax >= 1000 && ke < 1e-3 * ke_prev.max(1e-300) || relax >= 2000 && ke <= ke_prev {
            break;
        }
        if relax % 500 == 0 {
            ke_prev = ke;
        }
    }
    // Part II: extend (σ < 0) or compress (σ > 0.1 MPa) with the grips.
    let mut grip_steps = 0u64;
    if !(WINDOW.0..=WINDOW.1).contains(&s) {
        let grips = vec![Grip::axial(spec.top.clone(), 2), Grip::axial(spec.bottom.clone(), 2)];
        let rate = 0.2 * p.strain_rate();
        while !(WINDOW.0..=WINDOW.1).contains(&s) {
            let l = uniaxial(2, if s < WINDOW.0 { rate } else { -rate });
            sim.set_loading(l, spec.centre, grips.clone())?;
            sim.run(10)?;
            grip_steps += 10;
            s = axial(sim);
            if grip_steps % 100 == 0 {
                hist.push((relax + grip_steps, s));
            }
            if grip_steps > 400_000 {
                return Err(Error::numerical(
                    "tensile preprocessing",
                    format!("the mean axial stress is {:.3} MPa after {grip_steps} steps of grip motion; the window is 0–0.1 MPa", s * 1e-6),
                ));
            }
        }
        sim.set_loading(Matrix3::zeros(), spec.centre, vec![])?;
        hist.push((relax + grip_steps, s));
    }
    // Bonds back, stress-free at the relaxed positions: the potential has drawn the
    // elements together, so the bonding gap rule (Eq. 8) is applied anew (the seed's
    // initial bond count, Table 13, is that of the preprocessed specimen).
    let e = &sim.elements;
    let gap = p.bond_gap_rel * p.mean_diameter_m;
    let rmax = e.radius.iter().copied().fold(0.0, f64::max);
    let pairs = CellGrid::build(&e.x, 2.0 * rmax + gap).pairs_within_gap(&e.x, &e.radius, gap);
    sim.bonds = super::Bonds::with_material(e, &pairs, p.material())?;
    sim.bonds_changed();
    for e in sim.elements.v.iter_mut().chain(sim.elements.w.iter_mut()) {
        *e = Vector3::zeros();
    }
    Ok(Preprocessing { relax_steps: relax, grip_steps, final_stress_Pa: s, history: hist })
}

/// Run a tensile test with `params` on `threads` threads (0: all). `progress(fraction)`
/// is called now and then.
pub fn run(params: &TensileParams, out: Option<&Path>, mut progress: impl FnMut(f64, &str)) -> Result<TensileRun> {
    params.validate()?;
    let t0 = Instant::now();
    progress(0.0, "generating the specimen");
    let spec = Specimen::generate(&params.specimen(), params.seed, |f| progress(0.2 * f, "generating the specimen"))?;
    let generation_s = t0.elapsed().as_secs_f64();
    run_on(spec, params, out, generation_s, t0, progress)
}

/// Height bins of a polycrystal's break sites.
pub const SITE_BINS: usize = 40;

/// [`run`] on a given specimen (generated with `params.specimen()`).
pub fn run_on(
    mut spec: Specimen,
    params: &TensileParams,
    out: Option<&Path>,
    generation_s: f64,
    t0: Instant,
    mut progress: impl FnMut(f64, &str),
) -> Result<TensileRun> {
    params.validate()?;
    let d = spec.dbar;
    if let Some(ps) = &params.pair {
        let law = PairLaw::LennardJones { epsilon: ps.epsilon_J, sigma: ps.sigma_rel * d, r_cut: ps.r_cut_rel * d };
        spec.sim.set_pairs(Some(PairForces::new(law, 0.15 * d, true)?));
    }
    let mut gauges = Gauges::new(&spec, params)?;
    let pre = if params.pair.is_some() {
        progress(0.2, "preprocessing");
        let grain_materials = spec.grains.as_ref().map(|_| spec.sim.bonds.materials.clone());
        let pre = preprocess(&mut spec, &gauges, params)?;
        // the preprocessing bonds the relaxed specimen anew: a polycrystal's bonds get
        // their grains' materials back
        if let (Some(g), Some(m)) = (spec.grains.as_mut(), grain_materials) {
            g.reassign(&mut spec.sim.bonds, m)?;
            spec.sim.stiffness_changed();
        }
        Some(pre)
    } else {
        None
    };
    // The loading starts from the preprocessed state.
    gauges = Gauges { spheres: MeasurementSpheres::at(&spec.sim, gauges.centre0.clone(), gauges.spheres.radius), ..gauges };
    gauges.x0 = spec.sim.elements.x.clone();
    gauges.l0 = mean_z(&spec.sim, &gauges.upper) - mean_z(&spec.sim, &gauges.lower);
    gauges.grip_l0 = spec.grip_separation(&spec.sim);
    if params.volumetric != [0.0; 2] {
        let t = crate::dem::volumetric::Volumetric::for_bonds(&spec.sim.bonds, params.volumetric[0], params.volumetric[1])?;
        t.check(&spec.sim.elements, &spec.sim.bonds)?;
        spec.sim.many_body.push(Box::new(t));
        spec.sim.stiffness_changed();
    }
    let bonds_initial = spec.sim.bonds.live();
    let coordination = 2.0 * bonds_initial as f64 / spec.sim.elements.len() as f64;
    let rate = params.strain_rate();
    let grips = vec![Grip::axial(spec.top.clone(), 2), Grip::axial(spec.bottom.clone(), 2)];
    let sim = &mut spec.sim;
    sim.set_loading(uniaxial(2, rate), spec.centre, grips)?;
    let dt = sim.update_dt()?;
    // Steps to the largest strain the records are spread over (a third of max_strain,
    // capped at 0.4: a metal fails well before).
    let span = (params.max_strain).min(0.4);
    let est = (span / (rate * dt)).ceil() as u64;
    let every = (est / params.records as u64).max(1);
    // Dense records over the first 1 % (the elastic section needs points): a fifth of the
    // records there.
    const DENSE_UNTIL: f64 = 0.01;
    let dense = ((DENSE_UNTIL / (rate * dt)).ceil() as u64 / (params.records as u64 / 5).max(1)).clamp(1, every);
    let mut plast = Plasticity::new(params.plasticity(spec.shape.height * d), 0.3 * d)?;
    if let Some(g) = spec.grains.take() {
        let (lo, hi) = sim.elements.bounds();
        plast = plast.with_grains(g, lo.z, hi.z, SITE_BINS);
    }
    // The bond-chain wave speed c = d̄·√(kₙA/m) (the ramp, the ejection guard).
    let kbar = params.material().stiffness.evaluate(&Vector3::z()).map(|k| k.moment_stiffness().0)?
        * std::f64::consts::PI
        * (0.5 * params.bond_radius_factor * d).powi(2);
    let mbar = params.density_kg_m3 * std::f64::consts::PI / 6.0 * d.powi(3);
    let c = d * (kbar / mbar).sqrt();
    let profile0 = element_profile(sim, &spec.bottom, &spec.top);
    let mut drv = Loading {
        plast: Some(plast),
        gauges: &mut gauges,
        every: dense,
        records: vec![],
        rate,
        dbar: d,
        rho: params.density_kg_m3,
        volume_every: params.volume_every,
        peak: 0.0,
        stop_fraction: params.stop_fraction,
        max_strain: params.max_strain,
        wave_speed: c,
        ejected: false,
        done: None,
        error: None,
    };
    let first = drv.record(sim)?;
    drv.records.push(first);
    let t_load = Instant::now();
    let mut unloading = vec![];
    let mut pending: Vec<f64> = params.unload_at.clone();
    pending.sort_by(|a, b| a.total_cmp(b));
    let mut shots: Vec<f64> = params.snapshots_at.clone();
    shots.sort_by(|a, b| a.total_cmp(b));
    let max_steps = (params.max_strain / (rate * dt)).ceil() as u64 * 3 + 20 * every;
    let mut steps = 0u64;
    // Ramp the grip speed up over ten transit times of a bond-chain wave along the
    // specimen: a sudden start sends a stress wave ρcv through it.
    let ramp = ((10.0 * spec.shape.height * d / (c * dt)).ceil() as u64).max(200);
    let rchunk = dense * (50 / dense).max(1);
    let nr = ramp.div_ceil(rchunk);
    for k in 0..nr {
        sim.set_velocity_gradient(uniaxial(2, rate * (k + 1) as f64 / nr as f64));
        sim.run_driven(rchunk, &mut drv)?;
        steps += rchunk;
        if let Some(e) = drv.error.take() {
            return Err(e);
        }
    }
    while drv.done.is_none() && steps < max_steps {
        let chunk = drv.every * 20;
        sim.run_driven(chunk, &mut drv)?;
        steps += chunk;
        if let Some(e) = drv.error.take() {
            return Err(e);
        }
        let last = *drv.records.last().expect("the first record is taken before the loop");
        if last.gauge_strain.max(last.grip_strain) >= DENSE_UNTIL {
            drv.every = every;
        }
        while let Some(&u) = pending.first() {
            if last.gauge_strain < u {
                break;
            }
            pending.remove(0);
            unloading.push(unload(sim, &drv, params, u)?);
        }
        if let Some(dir) = out {
            while let Some(&u) = shots.first() {
                if last.gauge_strain < u {
                    break;
                }
                shots.remove(0);
                snapshot(dir, &format!("strain_{:.4}", last.gauge_strain), sim, &spec.centre, &spec.shape, d)?;
            }
        }
        let f = (last.gauge_strain.max(last.grip_strain) / span).clamp(0.0, 1.0);
        progress(0.25 + 0.75 * f, "loading");
        if drv.done.is_none() && sim.dt() < DT_COLLAPSE * dt {
            drv.done = Some(collapse_reason(sim, dt, &last));
        }
    }
    let stop = drv.done.clone().unwrap_or_else(|| format!("step limit {max_steps} reached"));
    let ejected = drv.ejected;
    let counts = drv.plast.as_ref().map(|p| p.counts).unwrap_or_default();
    let sites = drv.plast.as_ref().and_then(|p| p.sites.clone());
    let records = std::mem::take(&mut drv.records);
    let inertial_max = loaded_inertial_max(&records);
    if inertial_max > 1e-3 {
        tracing::warn!(
            "tensile run: the measured inertial number reached {inertial_max:.2e} (> 1e-3): not quasi-static (seed §2.2.6.3); lower dem.tensile.inertial_number"
        );
    }
    if let Some(dir) = out {
        snapshot(dir, "final", sim, &spec.centre, &spec.shape, d)?;
    }
    let fracture_z_rel = fracture_plane(&profile0, &element_profile(sim, &spec.bottom, &spec.top));
    Ok(TensileRun {
        fracture_z_rel,
        sites,
        params: params.clone(),
        elements: sim.elements.len(),
        bonds_initial,
        bonds_final: sim.bonds.live(),
        coordination,
        shape: spec.shape,
        gauge_area_m2: spec.gauge_area(),
        gauge_length_m: gauges.l0,
        strain_rate_per_s: rate,
        dt_s: dt,
        preprocessing: pre,
        records,
        counts,
        unloading,
        steps,
        stop,
        ejected,
        generation_s,
        loading_s: t_load.elapsed().as_secs_f64(),
        wall_s: t0.elapsed().as_secs_f64(),
        threads: rayon::current_num_threads(),
    })
}

/// The loading stops when the time step has fallen below this fraction of its value at
/// the start of the loading. The step follows the stiffest element (bonds and the pair
/// potential's curvature at the current separations, [`crate::dem::timestep`]); a
/// fourfold fall means elements pressed deep into the pair potential's core or a
/// stiffness that runs away — numerical trouble, not a material's response — and the
/// run would otherwise spend its step limit (sized on the initial step) crawling.
pub const DT_COLLAPSE: f64 = 0.25;

/// The stop reason of a loading whose time step collapsed: the step, its element and
/// where the curve stood.
fn collapse_reason(sim: &Simulation, dt0: f64, last: &Record) -> String {
    let who = crate::dem::timestep::critical_of(sim)
        .map(|(_, el)| {
            let e = &sim.elements;
            let near = (0..e.len())
                .filter(|&k| k != el)
                .map(|k| (e.x[k] - e.x[el]).norm() / (e.radius[k] + e.radius[el]))
                .fold(f64::INFINITY, f64::min);
            format!(" (set by element {el}, its nearest neighbour at {near:.3} of the radii's sum)")
        })
        .unwrap_or_default();
    let reason = format!(
        "time step collapsed to {:.3e} s, {:.0} % of the loading's initial {dt0:.3e} s{who}, at gauge strain {:.4} \
         (stress {:.1} MPa): numerically unstable; soften the pair potential or lower the inertial number",
        sim.dt(),
        100.0 * sim.dt() / dt0,
        last.gauge_strain,
        last.stress_Pa * 1e-6
    );
    tracing::warn!("tensile run: {reason}");
    reason
}

/// The loading stops when an element moves faster than this fraction of the bond-chain
/// wave speed c = d̄·√(k̄/m̄). A quasi-static test moves its elements at about the grip
/// speed, and even a fracture's debris at about σ/(ρc) — some 0.2 % of c at the UTS of a
/// nickel alloy; an element shot off at a tenth of c has taken energy the integration
/// created (a fracture avalanche whose approaches the step does not resolve), and
/// everything measured after it (an extensometer whose marker flies off, a stress that
/// seems to recover) is an artefact.
pub const EJECTION_SPEED: f64 = 0.05;

/// The stop reason when an element (grips aside) moves faster than
/// [`EJECTION_SPEED`]·`c`, else `None`.
fn ejection(sim: &Simulation, c: f64, last: Option<&Record>) -> Option<String> {
    let e = &sim.elements;
    let (mut vmax, mut who) = (0.0f64, 0usize);
    for (k, v) in e.v.iter().enumerate() {
        let n = v.norm_squared();
        if n > vmax {
            (vmax, who) = (n, k);
        }
    }
    let vmax = vmax.sqrt();
    if vmax.is_finite() && vmax <= EJECTION_SPEED * c {
        return None;
    }
    let at = last.map(|r| format!(" after gauge strain {:.4} (stress {:.1} MPa)", r.gauge_strain, r.stress_Pa * 1e-6)).unwrap_or_default();
    let reason = format!(
        "element {who} moves at {vmax:.3e} m/s, {:.1} % of the bond wave speed {c:.3e} m/s{at}: numerically unstable \
         (a fracture avalanche the time step does not resolve); the curve ends at the last record before it",
        100.0 * vmax / c,
    );
    tracing::warn!("tensile run: {reason}");
    Some(reason)
}

/// Unload a copy of the run from gauge strain `from` until the stress reaches zero.
fn unload(sim: &Simulation, drv: &Loading<'_>, p: &TensileParams, from: f64) -> Result<Unloading> {
    let mut s = sim.clone();
    let g = drv.gauges.clone();
    let mut plast = drv.plast.clone();
    s.set_velocity_gradient(uniaxial(2, -drv.rate));
    let mut curve = vec![];
    let every = drv.every.max(1);
    let limit = (from / (drv.rate * s.dt())).ceil() as u64 * 2;
    let mut steps = 0u64;
    struct Plain<'b>(&'b mut Option<Plasticity>);
    impl Driver for Plain<'_> {
        fn after_forces(&mut self, sim: &mut Simulation) -> Result<()> {
            match &mut self.0 {
                Some(p) => p.after_forces(sim),
                None => Ok(()),
            }
        }
    }
    loop {
        s.run_driven(every, &mut Plain(&mut plast))?;
        steps += every;
        let st = g.grip_force(&s) / g.area0;
        let e = g.gauge_strain(&s);
        curve.push((e, st));
        if st <= 0.0 || steps > limit {
            break;
        }
    }
    let modulus = analysis::trimmed_slope(&curve, p.unload_trim);
    Ok(Unloading { from_strain: from, curve, modulus_Pa: modulus })
}

/// Bins of the element profile along the specimen.
const PROFILE_BINS: usize = 50;

/// How many elements lie in each of [`PROFILE_BINS`] slabs between the grips (heights
/// relative to the current grip positions, so that two profiles of a run compare).
pub fn element_profile(sim: &Simulation, bottom: &[u32], top: &[u32]) -> Vec<u64> {
    let (zb, zt) = (mean_z(sim, bottom), mean_z(sim, top));
    let mut h = vec![0u64; PROFILE_BINS];
    for x in &sim.elements.x {
        let t = (x.z - zb) / (zt - zb);
        if (0.0..1.0).contains(&t) {
            h[(t * PROFILE_BINS as f64) as usize] += 1;
        }
    }
    h
}

/// The fracture plane: the slab (grip slabs excluded) that lost the largest fraction
/// of its elements between two profiles — a crack opens a gap there, a neck thins it —
/// as a height from the centre in specimen heights; `None` when no slab lost any.
pub fn fracture_plane(before: &[u64], after: &[u64]) -> Option<f64> {
    let n = before.len();
    let (mut best, mut at) = (0.0, None);
    for k in 2..n.saturating_sub(2) {
        if before[k] == 0 {
            continue;
        }
        let lost = 1.0 - after[k] as f64 / before[k] as f64;
        if lost > best {
            (best, at) = (lost, Some((k as f64 + 0.5) / n as f64 - 0.5));
        }
    }
    at
}

/// Write `<dir>/<name>.vtu` (elements and bonds with their state, for ParaView) and
/// `<dir>/<name>.dump` (LAMMPS text dump, for OVITO).
fn snapshot(dir: &Path, name: &str, sim: &Simulation, centre: &Vector3<f64>, shape: &DogBoneShape, d: f64) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    super::output::write_vtu(&dir.join(format!("{name}.vtu")), sim)?;
    let half = Vector3::new(0.5 * shape.width * d, 0.5 * shape.width * d, 0.75 * shape.height * d);
    super::output::write_lammps_dump(&dir.join(format!("{name}.dump")), sim, centre - half, centre + half)
}

/// The records as a table (SI columns, units in the names).
pub fn curve_table(run: &TensileRun) -> crate::io::Table {
    let r = &run.records;
    let f = |g: &dyn Fn(&Record) -> f64| r.iter().map(g).collect::<Vec<f64>>();
    let i = |g: &dyn Fn(&Record) -> u64| r.iter().map(|x| g(x) as i64).collect::<Vec<i64>>();
    let true_strain = f(&|x| (1.0 + x.gauge_strain).ln());
    let true_stress = f(&|x| x.stress_Pa * (1.0 + x.gauge_strain));
    crate::io::Table::new()
        .i64("step", i(&|x| x.step))
        .f64("time_s", f(&|x| x.time_s))
        .f64("strain", f(&|x| x.gauge_strain))
        .f64("stress_Pa", f(&|x| x.stress_Pa))
        .f64("true_strain", true_strain)
        .f64("true_stress_Pa", true_stress)
        .f64("grip_strain", f(&|x| x.grip_strain))
        .f64("sphere_strain_xx", f(&|x| x.sphere_strain[0]))
        .f64("sphere_strain_yy", f(&|x| x.sphere_strain[1]))
        .f64("sphere_strain_zz", f(&|x| x.sphere_strain[2]))
        .f64("sphere_stress_xx_Pa", f(&|x| x.sphere_stress_Pa[0]))
        .f64("sphere_stress_yy_Pa", f(&|x| x.sphere_stress_Pa[1]))
        .f64("sphere_stress_zz_Pa", f(&|x| x.sphere_stress_Pa[2]))
        .i64("bonds", i(&|x| x.bonds))
        .i64("breaks_tension", i(&|x| x.breaks_tension))
        .i64("breaks_shear", i(&|x| x.breaks_shear))
        .i64("removed", i(&|x| x.removed))
        .i64("reformed", i(&|x| x.reformed))
        .i64("formed", i(&|x| x.formed))
        .f64("volume_envelope_m3", f(&|x| x.volume_envelope_m3))
        .f64("volume_hull_m3", f(&|x| x.volume_hull_m3))
        .f64("gauge_height_m", f(&|x| x.gauge_height_m))
        .f64("inertial_number", f(&|x| x.inertial_number))
        .f64("pair_to_bond_force", f(&|x| x.pair_to_bond_force))
        .f64("dt_s", f(&|x| x.dt_s))
}

/// The largest inertial number of the records whose stress is at least a tenth of the
/// largest (under a vanishing pressure I = ε̇d̄/√(P/ρ) means nothing).
pub fn loaded_inertial_max(r: &[Record]) -> f64 {
    let peak = r.iter().map(|x| x.stress_Pa).fold(0.0, f64::max);
    r.iter().filter(|x| x.stress_Pa >= 0.1 * peak).map(|x| x.inertial_number).fold(0.0, f64::max)
}
