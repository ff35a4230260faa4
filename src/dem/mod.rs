//! Stage `dem` and the bonded-particle DEM engine.
//!
//! Spherical elements joined by Potyondy–Cundall parallel bonds (seed §2.2.1, Eq. 5–8,
//! 56–57), integrated with PFC's centred differences and local damping, in parallel
//! and bitwise deterministic for any thread count.
//!
//! | module | concept |
//! |---|---|
//! | [`elements`] | spheres as a structure of arrays (x, v, ω, R, m, I = 2/5 mR²) |
//! | [`lane`] | the arithmetic the bond law is written in: `f64` and four AVX2 lanes |
//! | [`bond_law`] | the parallel-bond law, written once (generic over [`lane::Lane`]) |
//! | [`bonds`] | the bond table, the kernel over all bonds, bond stresses (Eq. 56–57) |
//! | [`laws`] | stored stiffness and strength laws of bond materials |
//! | [`topology`] | breaking, re-forming and forming bonds; compaction; generations |
//! | [`contacts`] | linear frictional element contacts and planar walls (packing) |
//! | [`pairs`] | pair forces: Verlet list and the Lennard-Jones-like law (Eq. 71–74) |
//! | [`manybody`] | the interface of per-element many-body terms |
//! | [`volumetric`] | the volumetric term: deviatoric and volumetric stiffness of each element's bond star |
//! | [`neighbor`] | cell lists, Morton ordering |
//! | [`timestep`] | critical time step of every interaction list |
//! | [`sim`] | the simulation: stepping, damping, grips, stability guard, Love–Weber stress |
//! | [`hooks`] | the phases of a step and the drivers called at them |
//! | [`loading`] | grip sets and velocity fields (uniaxial, shear) |
//! | [`measure`] | measurement spheres: local stress, velocity gradient, strain |
//! | [`assembly`] | assembly generation (placement, radius expansion, bonding, grips) |
//! | [`output`] | CSV/Parquet series, VTK `.vtu`, LAMMPS dump and data files |
//! | [`bench`] | the `matpipe dem bench` workload |
//!
//! # Using the engine (stable API)
//!
//! ```no_run
//! use matpipe::dem::assembly::{Assembly, AssemblyParams};
//! use matpipe::dem::loading;
//! use matpipe::dem::measure::{tensor_stats, MeasurementSpheres};
//! use nalgebra::Matrix3;
//!
//! # fn main() -> matpipe::Result<()> {
//! // 1. Generate: elements, bonds (with their initial unit direction `bonds.n0`), faces.
//! let p = AssemblyParams { elements: 3000, ..AssemblyParams::default() };
//! let mut asm = Assembly::generate(&p, 42, |_| {})?;
//!
//! // 2. Bond stiffness as a stored law of the direction: kₙ, kₛ per unit area (Pa/m) …
//! asm.sim.bonds.set_material(matpipe::dem::BondMaterial::isotropic(1e12, 3e11, 1.0))?;
//! // … or a full 3×3 translational stiffness (global frame at the bond's initial
//! // orientation; stored in the bond frame and rotating with it) plus (kₙ, kₛ) for the
//! // bending and twisting moments:
//! asm.sim.bonds.set_matrix_with(|n0| {
//!     let k = Matrix3::from_diagonal_element(3e11) + n0 * n0.transpose() * 7e11;
//!     (k, (1e12, 3e11))
//! })?;
//!
//! // 3. Drive grips with v = L·(x − centre), laterally free or fixed per axis.
//! let l = loading::uniaxial(2, 1e-2); // ε̇_zz = 0.01 /s
//! let grips = asm.axial_grips(2, true); // z faces, x and y free
//! asm.sim.set_loading(l, asm.centre(), grips)?; // or asm.all_face_grips() for any L
//! asm.sim.params.local_damping = 0.7; // default
//! let mut spheres = MeasurementSpheres::random(&asm.sim, 50, 4.0e-3, asm.lo, asm.hi, 7)?;
//! asm.sim.run_with(2000, 10, |_| Ok(()))?; // safe Δt chosen automatically
//! # let every_dt = 10.0 * asm.sim.dt();
//! # spheres.integrate(&asm.sim, every_dt);
//!
//! // 4. Stress and strain as nalgebra Matrix3<f64>.
//! let sigma: Matrix3<f64> = asm.sim.stress();           // Love–Weber, whole assembly, Pa
//! let eps: Matrix3<f64> = asm.sim.grip_strain();        // least-squares fit of the grips
//! let (sig_mean, sig_sd) = tensor_stats(&spheres.stress(&asm.sim)?); // per sphere
//! let (eps_mean, _) = tensor_stats(&spheres.strain);   // ∫ sym(L) dt per sphere
//! # let _ = (sigma, eps, sig_mean, sig_sd, eps_mean);
//! # Ok(()) }
//! ```
//!
//! Loops of [`sim::Simulation::run_with`] call back every `n` steps: integrate the
//! measurement spheres there ([`measure::MeasurementSpheres::integrate`] with `n·Δt`).
//! A [`Driver`] given to [`sim::Simulation::run_driven`] gets `&mut` access at the
//! phases of each step ([`hooks`]): after the forces (bond failure) and every `K`
//! steps (rescans, re-formation).
//!
//! # Extension points
//!
//! * A bond law: a [`laws::StiffnessLaw`] or [`laws::StrengthLaw`] variant (data: a
//!   bond formed mid-run evaluates it at its direction).
//! * Changing networks: one [`TopologyEdit`] per phase ([`topology`]); bond indices
//!   change only at compaction and formation, which bump the topology generation that
//!   index holders check.
//! * A pair force: a [`PairLaw`] variant. A volumetric or other many-body term: a
//!   [`ManyBody`] in [`sim::Simulation::many_body`].

pub mod anisotropy;
pub mod assembly;
pub mod bench;
pub mod bond_law;
pub mod bond_state;
pub mod bonds;
mod bonds_avx2;
pub mod contacts;
pub mod elements;
pub mod grains;
pub mod hull;
pub mod hooks;
pub mod isotropic;
pub mod lane;
pub mod laws;
pub mod loading;
pub mod manybody;
pub mod volumetric;
pub mod measure;
pub mod neighbor;
pub mod output;
pub mod pairs;
pub mod plasticity;
pub mod par;
pub mod sim;
pub mod simd;
pub mod tensile;
pub mod stage;
pub mod timestep;
pub mod topology;

pub use bond_state::BondStates;
pub use bonds::{BondLaw, BondMatrices, BondState, Bonds};
pub use contacts::{ContactModel, Contacts, Wall};
pub use hooks::Driver;
pub use laws::{BondMaterial, BoundaryRule, StiffnessLaw, StrengthLaw};
pub use manybody::ManyBody;
pub use volumetric::{Volumetric, VolumetricParams};
pub use pairs::{PairForces, PairLaw};
pub use topology::{Rest, TopologyEdit};
pub use elements::Elements;
pub use loading::Grip;
pub use sim::{SimParams, Simulation};
pub use stage::DemStage;
