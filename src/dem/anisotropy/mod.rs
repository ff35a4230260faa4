//! Cubic elastic anisotropy of bonded-particle assemblies (seed section 2.2.5,
//! Appendices A–D).
//!
//! Bond stiffnesses are assigned from each bond's *initial* direction relative to
//! imagined crystal axes so that a random, on-average isotropic packing responds as a
//! cubic crystal (the seed's "emergent approach"). One concept per file:
//!
//! - [`stiffness`]: spheroid envelopes on ⟨100⟩, ⟨111⟩, ⟨110⟩ (Eq. 26–35), the two
//!   model families, the log-normalised α (Eq. 36), crystal orientation;
//! - [`imposed`]: the imposed approach's full 3×3 bond stiffness K(θ, φ) (Eq. 22–25);
//! - [`voigt`]: Voigt notation, cubic tensors, rotation, uncertainty metrics (Eq. 50);
//! - [`tensor`]: six strain paths, slope fits, the 21-constant least squares
//!   (Eq. 37–47) and the combined deformation (Eq. 48);
//! - [`analytic`]: the mean-field model with its sphere quadrature (Appendix A, D);
//! - [`invariance`]: rotational invariance of the stiffness tensor (Eq. 51–54);
//! - [`surrogate`]: Gaussian-process surrogate with its own uncertainty;
//! - [`calibration`]: target constants → model parameters;
//! - [`domain`]: the accessible domain, literature crystals, maps.

pub mod analytic;
pub mod calibration;
pub mod dem_run;
pub mod domain;
pub mod imposed;
pub mod invariance;
pub mod stiffness;
pub mod surrogate;
pub mod tensor;
pub mod voigt;

pub use stiffness::{AlphaBox, Axes, Family, StiffnessModel};
pub use voigt::{Cubic, Uncertainty};
