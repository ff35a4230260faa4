//! Cubic elastic anisotropy of bonded-particle assemblies: the bond-stiffness
//! functions (seed section 2.2.5, Eq. 22–36, Appendix D).
//!
//! Bond stiffnesses are assigned from each bond's *initial* direction relative to
//! imagined crystal axes so that a random, on-average isotropic packing responds as a
//! cubic crystal (the seed's "emergent approach"). One concept per file:
//!
//! - [`stiffness`]: spheroid envelopes on ⟨100⟩, ⟨111⟩, ⟨110⟩ (Eq. 26–35), the two
//!   model families, the log-normalised α (Eq. 36), crystal orientation;
//! - [`imposed`]: the imposed approach's full 3×3 bond stiffness K(θ, φ) (Eq. 22–25);
//! - [`cubic`]: the three cubic constants and their Voigt matrix (Eq. 21).
//!
//! Calibrating these functions against target constants — the mean-field model, the
//! DEM strain-path runs, the 21-constant fit, the surrogate and the studies built on
//! them — lives beside the `calibrate` stage (`matpipe::calibrate::cubic`), which
//! depends on the engine and not the other way round.

pub mod cubic;
pub mod imposed;
pub mod stiffness;

pub use cubic::Cubic;
pub use stiffness::{AlphaBox, Axes, Family, StiffnessModel};
