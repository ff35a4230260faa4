//! Stage `tensile`: stress–strain and creep curve analysis (seed sections 2.1.6–2.1.9).
//!
//! | file | concept |
//! |---|---|
//! | [`reader`] | polars-based loading of lab files, declared units, load/extension + geometry |
//! | [`curve`] | loading envelope, engineering → true stress/strain (Eq. 1–2) |
//! | [`modulus`] | Young's modulus and proportional limit by the R² procedure (Eq. 3, Figure 12) |
//! | [`properties`] | 0.2 % offset yield, UTS, uniform elongation, fracture, Stage-I plateau (Table 3) |
//! | [`hardening`] | Kocks–Mecking (linear Voce) and Ramberg–Osgood fits of Stage II (Figure 15) |
//! | [`crss`] | single-crystal CRSS via the Taylor factor, Eq. 4 (Table 2, Figure 14) |
//! | [`serrations`] | PLC stress drops, Types A/B/C and mixed, serration map (Figures 17–18) |
//! | [`creep`] | minimum/steady creep rate, rate at a time, time to a strain, Norton exponent (Tables 5–6, Figure 21) |
//! | [`analysis`] | one curve end to end |
//! | [`seed_tables`] | the seed's Tables 2–6 and 14 shipped in `data/tensile/`, the DEM targets derived from them and the calibration targets |
//! | [`stage`] | the pipeline stage: scene keys and checks, `run` as its steps, results tables, plots, creep curves, report |

pub mod analysis;
pub mod creep;
pub mod crss;
pub mod curve;
pub mod hardening;
pub mod modulus;
pub mod properties;
pub mod reader;
pub mod seed_tables;
pub mod serrations;
pub mod stage;

pub use stage::TensileStage;
