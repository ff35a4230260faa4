//! Calibration and analysis of the DEM's cubic bond-stiffness model (seed section
//! 2.2.5, Appendices A–D).
//!
//! The stiffness functions themselves are the engine's ([`crate::dem::anisotropy`]:
//! spheroid envelopes, families, the imposed 3×3 bond stiffness, the cubic constants).
//! This module measures and inverts them. One concept per file:
//!
//! - [`voigt`]: Voigt notation, tensor rotation, uncertainty metrics (Eq. 50);
//! - [`tensor`]: six strain paths, slope fits, the 21-constant least squares
//!   (Eq. 37–47) and the combined deformation (Eq. 48);
//! - [`analytic`]: the mean-field model with its sphere quadrature (Appendix A, D);
//! - [`invariance`]: rotational invariance of the stiffness tensor (Eq. 51–54);
//! - [`dem_run`]: DEM runs of the model: stiffness assignment (spheroid or imposed
//!   3×3 bonds), strain paths, measurement spheres, stability guard;
//! - [`mrv`]: minimum representative volume and reproducibility over seeds
//!   (Figure 48a, Table 9);
//! - [`slices`]: slices of the DEM surrogate over the parameter space (Figures 52–53);
//! - [`surrogate`]: Gaussian-process surrogate with its own uncertainty;
//! - [`calibration`]: target constants → model parameters;
//! - [`domain`]: the accessible domain, literature crystals, maps;
//! - [`term`]: calibration with the volumetric many-body term (any stable cubic
//!   crystal; an isotropic network at a requested Poisson's ratio);
//! - [`polycrystal`]: the micro stage's grains in the DEM, the calibrated crystal in
//!   each, the polycrystal's E and ν against the DEM crystal's Voigt/Reuss bounds.
//!
//! # Findings against the seed
//!
//! - The mean-field model reproduces the analytic columns of Table 10 to ≤ 0.004
//!   (with the deviations read as model − DEM; the table's header says the opposite).
//! - The DEM reproduces the Table 10 contour (set i: C12/C11 ≈ 0.19–0.20,
//!   C44/C11 ≈ 0.36 against the seed's 0.20, 0.35) and the seed's Zener ratio for the
//!   MRV parameters (Z ≈ 1.28 against 1.26), with C12/C11 lower than the seed's 0.40
//!   (our assemblies have coordination ≈ 6.9 against 7.7).
//! - The ⟨110⟩ extension as written (w = 0.5) makes the shear stiffness negative in
//!   some directions unless a_s ∈ ~(0.29, 2.65); within that range it does not widen
//!   the Zener range in the mean field, and it stays bounded by C12 = C44.

pub mod analytic;
pub mod calibration;
pub mod dem_run;
pub mod domain;
pub mod invariance;
pub mod mrv;
pub mod polycrystal;
pub mod slices;
pub mod surrogate;
pub mod tensor;
pub mod term;
pub mod voigt;

pub use voigt::Uncertainty;
