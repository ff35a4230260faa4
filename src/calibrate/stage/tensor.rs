//! Step 4 of the stage: the full tensor from six strain paths at the seed's MRV
//! parameter set (Z > 1, a_n = 4.31, a_s = 10, a_k = 0.355; Eq. 49–50), its uncertainty,
//! and the rotational-invariance test with the seed's rotation (Eq. 51–54): the
//! stiffness functions rotated by R⁻¹, the measured rotated tensor against the rotated
//! unrotated one (`tensor.csv`).

use nalgebra::Matrix6;
use serde_json::{json, Value};

use crate::calibrate::cubic::analytic::{analytic, SphereQuadrature, ACCURATE_N};
use crate::calibrate::cubic::dem_run::{generate, measure, six_paths, BondModel, DemResult};
use crate::calibrate::cubic::invariance::{compare, Invariance};
use crate::calibrate::cubic::voigt::to_nested;
use crate::dem::anisotropy::stiffness::seed_rotation_eq51;
use crate::dem::anisotropy::{Family, StiffnessModel};
use crate::dem::assembly::GenerationReport;
use crate::error::Result;
use crate::io::{write_table, Table};
use crate::pipeline::RunContext;

use super::params::run_cfg;
use super::Setup;

/// Step 4 (`tensor_elements > 0`, else null): `results.json → tensor`.
pub(super) fn tensor(s: &Setup, ctx: &RunContext<'_>) -> Result<Value> {
    let p = &s.p;
    if p.tensor_elements == 0 {
        return Ok(Value::Null);
    }
    let pb = ctx.progress(2, "six-path tensor + invariance");
    let mut asm_t = generate(p.tensor_elements, s.seed ^ 0x7e)?;
    let m0 = StiffnessModel::new(Family::ZGt1, 4.31, 10.0, 0.355, p.k0_Pa_per_m)?;
    let r0 = measure(&mut asm_t, &BondModel::Spheroid(m0.clone()), &six_paths(), &run_cfg(p, s.seed))?;
    pb.inc(1);
    let q = seed_rotation_eq51().transpose();
    let r1 = measure(&mut asm_t, &BondModel::Spheroid(m0.clone().with_orientation(q)?), &six_paths(), &run_cfg(p, s.seed))?;
    pb.finish_and_clear();
    let inv = compare(&r0.c, &r1.c, &q);
    let mf = analytic(&m0, &SphereQuadrature::new(ACCURATE_N))?;
    write_tensor_table(s, &r0, &inv)?;
    let m0 = r0.standard_error.c11.max(r0.standard_error.c12).max(r0.standard_error.c44);
    let m1 = r1.standard_error.c11.max(r1.standard_error.c12).max(r1.standard_error.c44);
    let within_se = inv.summary.delta().iter().all(|d| *d <= 5.0 * (m0 * m0 + m1 * m1).sqrt());
    Ok(tensor_json(s, &asm_t.report, &r0, [mf.c12_c11, mf.c44_c11], &inv, within_se))
}

/// `tensor.csv`: the tensor (Eq. 49), the rotated one predicted (Eq. 52) and measured
/// (Eq. 53), row by row in GPa.
fn write_tensor_table(s: &Setup, r0: &DemResult, inv: &Invariance) -> Result<()> {
    let tab = |c: &Matrix6<f64>| (0..6).map(|i| (0..6).map(|j| c[(i, j)] * 1e-9).collect::<Vec<_>>()).collect::<Vec<_>>();
    let mut t = Table::new();
    for (name, c) in [("C_Eq49", &r0.c), ("C_rotated_predicted_Eq52", &inv.predicted), ("C_rotated_measured_Eq53", &inv.measured)] {
        let rows = tab(c);
        for i in 0..6 {
            t = t.f64(&format!("{name}_row{}_GPa", i + 1), rows[i].clone());
        }
    }
    write_table(&s.out.join("tensor"), &t)
}

/// `results.json → tensor`: the assembly, the tensor with its uncertainty and block
/// standard errors, the mean-field ratios, and the invariance test (within the
/// uncertainty metrics, and within 5 combined block standard errors of the two runs).
fn tensor_json(s: &Setup, asm: &GenerationReport, r0: &DemResult, mf_ratios: [f64; 2], inv: &Invariance, within_se: bool) -> Value {
    let sm = &inv.summary;
    json!({
        "params": {"family": "z-gt-1", "a_n": 4.31, "a_s": 10.0, "a_k": 0.355, "k0_Pa_per_m": s.p.k0_Pa_per_m},
        "elements": asm.elements, "bonds": asm.bonds, "coordination": asm.coordination,
        "C_GPa": to_nested(&r0.c, 1e-9),
        "cubic_GPa": {"C11": r0.cubic.c11 * 1e-9, "C12": r0.cubic.c12 * 1e-9, "C44": r0.cubic.c44 * 1e-9},
        "ratios": [r0.cubic.c12 / r0.cubic.c11, r0.cubic.c44 / r0.cubic.c11], "zener": r0.cubic.zener(),
        "uncertainty_GPa": {"C11": r0.uncertainty.c11 * 1e-9, "C12": r0.uncertainty.c12 * 1e-9, "C44": r0.uncertainty.c44 * 1e-9, "zero_terms_mean": r0.uncertainty.zero_terms * 1e-9, "zero_terms_max": r0.uncertainty.zero_terms_max * 1e-9},
        "standard_error_GPa": {"C11": r0.standard_error.c11 * 1e-9, "C12": r0.standard_error.c12 * 1e-9, "C44": r0.standard_error.c44 * 1e-9},
        "standard_error_ratios": r0.ratio_se,
        "residual_rel": r0.residual_rel,
        "mean_field_ratios": mf_ratios,
        "strain_noise": r0.strain_noise,
        "wall_s": r0.wall_s,
        "invariance": {
            "rotation": "seed Eq. 51 (stiffness functions rotated by R⁻¹)",
            "C_rotated_predicted_GPa": to_nested(&inv.predicted, 1e-9),
            "C_rotated_measured_GPa": to_nested(&inv.measured, 1e-9),
            "max_abs_diff_GPa": sm.max_abs_diff * 1e-9, "mean_abs_diff_GPa": sm.mean_abs_diff * 1e-9,
            "back_rotated_GPa": {"C11": sm.back_rotated.c11 * 1e-9, "C12": sm.back_rotated.c12 * 1e-9, "C44": sm.back_rotated.c44 * 1e-9},
            "back_uncertainty_GPa": {"C11": sm.back_uncertainty.c11 * 1e-9, "C12": sm.back_uncertainty.c12 * 1e-9, "C44": sm.back_uncertainty.c44 * 1e-9, "zero_terms_mean": sm.back_uncertainty.zero_terms * 1e-9},
            "delta_GPa": sm.delta().iter().map(|d| d * 1e-9).collect::<Vec<_>>(),
            "within_uncertainty": sm.within(1.0, 0.0),
            "k_se": 5.0,
            "within_standard_error": within_se,
        },
    })
}
