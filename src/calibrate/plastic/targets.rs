//! The plastic targets: the tensile stage's `results.json → calibration` (SI inside).
//!
//! For Nimonic 75 they are the means of the seed's Table 14 experiments (Exp 1–3); the
//! tensile stage's own Tables 2–4 analysis is the second, independent comparison.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::io::read_json;

/// One set of tensile properties (SI: Pa; strains as fractions).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[allow(non_snake_case)]
pub struct Properties {
    /// Young's modulus, Pa.
    pub E_Pa: f64,
    /// 0.2 % offset yield, Pa.
    pub yield_Pa: f64,
    /// Ultimate tensile strength, Pa.
    pub uts_Pa: f64,
    /// Engineering strain to failure.
    pub failure_strain: f64,
}

impl Properties {
    /// The calibrated responses in their order: E, yield, UTS, failure strain.
    pub const NAMES: [&'static str; 4] = ["E", "0.2 % yield", "UTS", "strain to failure"];
    /// Report units of [`Properties::report`].
    pub const UNITS: [&'static str; 4] = ["GPa", "MPa", "MPa", "%"];

    /// As a vector in SI.
    pub fn to_array(&self) -> [f64; 4] {
        [self.E_Pa, self.yield_Pa, self.uts_Pa, self.failure_strain]
    }
    /// From a vector in SI.
    pub fn from_array(v: [f64; 4]) -> Self {
        Properties { E_Pa: v[0], yield_Pa: v[1], uts_Pa: v[2], failure_strain: v[3] }
    }
    /// In report units (GPa, MPa, MPa, %).
    pub fn report(&self) -> [f64; 4] {
        [self.E_Pa * 1e-9, self.yield_Pa * 1e-6, self.uts_Pa * 1e-6, 100.0 * self.failure_strain]
    }
}

/// The calibration targets and where they come from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[allow(non_snake_case)]
pub struct Targets {
    /// The targets.
    pub properties: Properties,
    /// The proportional limit, Pa, when the source has one (compared, not calibrated).
    pub proportional_limit_Pa: Option<f64>,
    /// Smallest and largest experiment of each property (SI), when there are several.
    pub spread: Option<[[f64; 2]; 4]>,
    /// The seed's own numerical model, when the source has it (SI).
    pub numerical: Option<Properties>,
    /// Source text, e.g. "seed Table 14, Exp 1–3".
    pub source: String,
}

/// Read `results.json → calibration` of the tensile stage.
pub fn read(path: &Path) -> Result<Targets> {
    let v: serde_json::Value = read_json(path)?;
    let c = v.get("calibration").filter(|c| c.is_object()).ok_or_else(|| {
        Error::input(path, None, Some("calibration"), "no calibration targets (the tensile stage writes them; rerun it)")
    })?;
    let num = |obj: &serde_json::Value, key: &str, field: &str| -> Result<f64> {
        obj.get(key).and_then(|x| x.as_f64()).filter(|x| x.is_finite() && *x > 0.0).ok_or_else(|| Error::input(path, None, Some(field), "expected a positive number"))
    };
    let props = |obj: &serde_json::Value, prefix: &str| -> Result<Properties> {
        Ok(Properties {
            E_Pa: num(obj, "E_GPa", &format!("{prefix}E_GPa"))? * 1e9,
            yield_Pa: num(obj, "yield_0p2_MPa", &format!("{prefix}yield_0p2_MPa"))? * 1e6,
            uts_Pa: num(obj, "uts_MPa", &format!("{prefix}uts_MPa"))? * 1e6,
            failure_strain: num(obj, "failure_strain", &format!("{prefix}failure_strain"))?,
        })
    };
    let properties = props(c, "calibration.")?;
    if properties.failure_strain >= 2.0 {
        return Err(Error::input(path, None, Some("calibration.failure_strain"), format!("{}: a fraction is expected, not percent", properties.failure_strain)));
    }
    let spread = c.get("spread").filter(|s| s.is_object()).and_then(|s| {
        let pair = |k: &str, f: f64| -> Option<[f64; 2]> {
            let a = s.get(k)?.as_array()?;
            Some([a.first()?.as_f64()? * f, a.get(1)?.as_f64()? * f])
        };
        Some([pair("E_GPa", 1e9)?, pair("yield_0p2_MPa", 1e6)?, pair("uts_MPa", 1e6)?, pair("failure_strain", 1.0)?])
    });
    let numerical = match c.get("numerical").filter(|n| n.is_object()) {
        Some(n) => Some(props(n, "calibration.numerical.")?),
        None => None,
    };
    Ok(Targets {
        properties,
        proportional_limit_Pa: c.get("proportional_limit_MPa").and_then(|x| x.as_f64()).map(|x| x * 1e6),
        spread,
        numerical,
        source: c.get("source").and_then(|x| x.as_str()).unwrap_or("tensile stage").to_owned(),
    })
}
