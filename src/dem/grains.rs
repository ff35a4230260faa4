//! Grains in a bonded assembly: each element belongs to one grain of a polycrystal,
//! each grain has its crystal axes, and every bond takes the stiffness and strength
//! its two grains call for.
//!
//! # Bonds of a polycrystal
//!
//! Grain g has crystal axes Q_g (columns, assembly frame). A bond whose two elements
//! lie in g gets the grain's law, the crystal's law seen in the rotated frame: for the
//! imposed approach K_g(n) = Q_g·K(Q_gᵀn)·Q_gᵀ ([`super::laws::StiffnessLaw::Imposed`]
//! with `axes = Q_g`). A bond joining grains g ≠ h is a **grain-boundary bond**: its law
//! is [`StiffnessLaw::Boundary`], the two grains' stiffnesses along the bond combined by
//! a [`BoundaryRule`] (series halves or the mean), so a bond formed or re-formed at a
//! boundary mid-run gets the boundary's stiffness at its new direction.
//!
//! The bond table holds one material per grain and one per grain pair that meets; a
//! pair's strength is the caller's (for example weaker random high-angle boundaries
//! and twin boundaries as strong as the interior). [`GrainMaterials`] keeps the
//! element → grain map and the pair → material table so that bonds formed during a
//! run ([`super::plasticity::Plasticity::with_grains`]) get their pair's material,
//! adding the material of a pair that meets for the first time.
//!
//! The many-body volumetric term reads only bond lengths and areas
//! ([`super::volumetric`]): it is the same in every grain frame and needs no rotation.

use std::collections::BTreeMap;

use nalgebra::Matrix3;

use super::bonds::Bonds;
use super::laws::{BondMaterial, BoundaryRule, StiffnessLaw, StrengthLaw};
use crate::error::{Error, Result};

/// The grain of every element and the crystal axes of every grain.
#[derive(Debug, Clone, PartialEq)]
pub struct GrainField {
    /// Grain of element e (index into `axes`).
    pub grain: Vec<u32>,
    /// Crystal axes of each grain: columns are the crystal's [100], [010], [001] in the
    /// assembly frame (a proper rotation).
    pub axes: Vec<Matrix3<f64>>,
}

impl GrainField {
    /// Check ids and rotations for `elements` elements.
    pub fn validate(&self, elements: usize) -> Result<()> {
        if self.grain.len() != elements {
            return Err(Error::invalid("grain field", format!("{} grain ids for {elements} elements", self.grain.len())));
        }
        if let Some(e) = self.grain.iter().position(|&g| g as usize >= self.axes.len()) {
            return Err(Error::invalid("grain field", format!("element {e}: grain {} of {}", self.grain[e], self.axes.len())));
        }
        for (g, q) in self.axes.iter().enumerate() {
            let orth = (q.transpose() * q - Matrix3::identity()).abs().max();
            if !(orth < 1e-9 && (q.determinant() - 1.0).abs() < 1e-9) {
                return Err(Error::invalid("grain field", format!("grain {g}: the axes are not a proper rotation (|QᵀQ − I| = {orth:.2e})")));
            }
        }
        Ok(())
    }

    /// Number of grains.
    pub fn len(&self) -> usize {
        self.axes.len()
    }

    /// Whether there are no grains.
    pub fn is_empty(&self) -> bool {
        self.axes.is_empty()
    }

    /// Whether bond `b` of `bonds` joins two grains.
    pub fn is_boundary(&self, bonds: &Bonds, b: usize) -> bool {
        self.grain[bonds.i[b] as usize] != self.grain[bonds.j[b] as usize]
    }

    /// Fraction of the live bonds that join two grains.
    pub fn boundary_fraction(&self, bonds: &Bonds) -> f64 {
        let (mut n, mut gb) = (0usize, 0usize);
        for b in 0..bonds.len() {
            if bonds.kn[b] == 0.0 && bonds.ks[b] == 0.0 {
                continue;
            }
            n += 1;
            gb += self.is_boundary(bonds, b) as usize;
        }
        gb as f64 / n.max(1) as f64
    }

    /// Volume fraction of every grain (element volumes 4/3·πR³).
    pub fn volume_fractions(&self, radius: &[f64]) -> Vec<f64> {
        let mut f = vec![0.0; self.len()];
        for (e, &g) in self.grain.iter().enumerate() {
            f[g as usize] += radius[e].powi(3);
        }
        let s: f64 = f.iter().sum();
        f.iter_mut().for_each(|x| *x /= s);
        f
    }
}

/// The element → grain map and the material of every grain and grain pair.
#[derive(Debug, Clone)]
pub struct GrainMaterials {
    /// Grain of each element.
    pub grain: Vec<u32>,
    /// How boundary bonds combine their grains' stiffness.
    pub rule: BoundaryRule,
    /// Material of each grain's interior.
    pub interior: Vec<u16>,
    /// Material of each grain pair (g < h) met so far.
    pub pairs: BTreeMap<(u32, u32), u16>,
    /// Strength of each listed pair (g < h); others take `boundary_strength`.
    pub pair_strength: BTreeMap<(u32, u32), StrengthLaw>,
    /// Strength of a pair not listed.
    pub boundary_strength: StrengthLaw,
    /// Bond radius multiplier λ.
    pub lambda: f64,
}

impl GrainMaterials {
    /// The material of a bond between elements `i` and `j`, adding the pair's material to
    /// `bonds` when the two grains meet for the first time.
    pub fn material(&mut self, bonds: &mut Bonds, i: u32, j: u32) -> Result<u16> {
        let (g, h) = (self.grain[i as usize], self.grain[j as usize]);
        if g == h {
            return Ok(self.interior[g as usize]);
        }
        let key = (g.min(h), g.max(h));
        if let Some(&m) = self.pairs.get(&key) {
            return Ok(m);
        }
        let m = boundary_material(&bonds.materials, &self.interior, key, self.rule, self.strength(key), self.lambda);
        let k = bonds.add_material(m)?;
        self.pairs.insert(key, k);
        Ok(k)
    }

    /// Give every bond of a rebuilt bond table (the same elements, new pairs) its grain's
    /// or its boundary's material from `materials`, the table [`assign`] made (pairs met
    /// for the first time are added).
    pub fn reassign(&mut self, bonds: &mut Bonds, materials: Vec<BondMaterial>) -> Result<()> {
        let mut mats = materials;
        let mut index = Vec::with_capacity(bonds.len());
        for b in 0..bonds.len() {
            let (g, h) = (self.grain[bonds.i[b] as usize], self.grain[bonds.j[b] as usize]);
            if g == h {
                index.push(self.interior[g as usize]);
                continue;
            }
            let key = (g.min(h), g.max(h));
            let m = match self.pairs.get(&key) {
                Some(&m) => m,
                None => {
                    mats.push(boundary_material(&mats, &self.interior, key, self.rule, self.strength(key), self.lambda));
                    let m = u16::try_from(mats.len() - 1).map_err(|_| Error::invalid("grain materials", "more than 65,535 bond materials"))?;
                    self.pairs.insert(key, m);
                    m
                }
            };
            index.push(m);
        }
        bonds.set_materials(mats, index)
    }

    fn strength(&self, key: (u32, u32)) -> StrengthLaw {
        self.pair_strength.get(&key).copied().unwrap_or(self.boundary_strength)
    }
}

fn boundary_material(materials: &[BondMaterial], interior: &[u16], (g, h): (u32, u32), rule: BoundaryRule, strength: StrengthLaw, lambda: f64) -> BondMaterial {
    let side = |x: u32| materials[interior[x as usize] as usize].stiffness.clone();
    BondMaterial { stiffness: StiffnessLaw::Boundary { sides: Box::new([side(g), side(h)]), rule }, strength, lambda }
}

/// What [`assign`] gives every grain and grain pair.
pub struct GrainLaws<'a> {
    /// The stiffness law of grain g's interior.
    pub stiffness: &'a dyn Fn(usize) -> StiffnessLaw,
    /// The strength of a bond between grains (g, h), g ≤ h (g = h: the interior).
    pub strength: &'a dyn Fn(u32, u32) -> StrengthLaw,
    /// Bond radius multiplier λ.
    pub lambda: f64,
    /// The boundary rule.
    pub rule: BoundaryRule,
    /// Grain pairs (g < h) whose material is made even when no bond joins them yet
    /// (the tessellation's neighbours, for bonds formed later).
    pub neighbours: &'a [(u32, u32)],
}

/// Give every bond of `bonds` its grain's or its boundary's material ([`Bonds::set_materials`]):
/// materials 0..G are the grains' interiors, then one per grain pair in (g, h) order.
pub fn assign(bonds: &mut Bonds, field: &GrainField, laws: &GrainLaws) -> Result<GrainMaterials> {
    let ng = field.len();
    let mut materials: Vec<BondMaterial> = (0..ng)
        .map(|g| BondMaterial { stiffness: (laws.stiffness)(g), strength: (laws.strength)(g as u32, g as u32), lambda: laws.lambda })
        .collect();
    let interior: Vec<u16> = (0..ng as u16).collect();
    let mut keys: Vec<(u32, u32)> = laws.neighbours.iter().map(|&(g, h)| (g.min(h), g.max(h))).filter(|k| k.0 != k.1).collect();
    for b in 0..bonds.len() {
        let (g, h) = (field.grain[bonds.i[b] as usize], field.grain[bonds.j[b] as usize]);
        if g != h {
            keys.push((g.min(h), g.max(h)));
        }
    }
    keys.sort_unstable();
    keys.dedup();
    if ng + keys.len() > u16::MAX as usize {
        return Err(Error::invalid("grain materials", format!("{ng} grains and {} boundaries exceed {} bond materials", keys.len(), u16::MAX)));
    }
    let mut pairs = BTreeMap::new();
    let mut pair_strength = BTreeMap::new();
    for &key in &keys {
        let s = (laws.strength)(key.0, key.1);
        materials.push(boundary_material(&materials, &interior, key, laws.rule, s, laws.lambda));
        pairs.insert(key, (materials.len() - 1) as u16);
        pair_strength.insert(key, s);
    }
    let index: Vec<u16> = (0..bonds.len())
        .map(|b| {
            let (g, h) = (field.grain[bonds.i[b] as usize], field.grain[bonds.j[b] as usize]);
            if g == h {
                interior[g as usize]
            } else {
                pairs[&(g.min(h), g.max(h))]
            }
        })
        .collect();
    bonds.set_materials(materials, index)?;
    // the strength of a pair first met in a run: the weakest of the listed boundaries
    // (a conservative default; every tessellation neighbour is listed)
    let boundary_strength = pair_strength.values().copied().min_by(|a, b| weakest(a, b)).unwrap_or((laws.strength)(0, 0));
    Ok(GrainMaterials { grain: field.grain.clone(), rule: laws.rule, interior, pairs, pair_strength, boundary_strength, lambda: laws.lambda })
}

fn weakest(a: &StrengthLaw, b: &StrengthLaw) -> std::cmp::Ordering {
    let key = |s: &StrengthLaw| match *s {
        StrengthLaw::Unbreakable => f64::INFINITY,
        StrengthLaw::Stress { sigma_c, tau_c } => sigma_c.min(tau_c),
        StrengthLaw::Gap { beta_n, beta_s, .. } => beta_n.min(beta_s),
    };
    key(a).total_cmp(&key(b))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dem::anisotropy::Cubic;
    use crate::dem::laws::Stiffness;
    use nalgebra::Vector3;

    fn rot(axis: Vector3<f64>, ang: f64) -> Matrix3<f64> {
        *nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), ang).matrix()
    }

    /// Series never exceeds the mean, both reduce to K for equal sides and are symmetric.
    #[test]
    fn boundary_rules_order_and_reduce() {
        let c = Cubic { c11: 1.0e14, c12: 0.6e14, c44: 0.5e14 };
        let la = StiffnessLaw::Imposed { constants: c, axes: Matrix3::identity(), rc: 1e-3 };
        let lb = StiffnessLaw::Imposed { constants: c, axes: rot(Vector3::new(1.0, 2.0, 3.0), 0.7), rc: 1e-3 };
        for n in [Vector3::new(1.0, 0.2, -0.3).normalize(), Vector3::new(0.1, 0.9, 0.4).normalize()] {
            let (a, b) = (la.evaluate(&n).unwrap(), lb.evaluate(&n).unwrap());
            let s = BoundaryRule::Series.combine(&a, &b, &n).unwrap();
            let s2 = BoundaryRule::Series.combine(&b, &a, &n).unwrap();
            let m = BoundaryRule::Mean.combine(&a, &b, &n).unwrap();
            let (ks, km) = (s.translational(&n), m.translational(&n));
            assert!((ks - s2.translational(&n)).abs().max() <= 1e-12 * ks.norm());
            assert!((km - ks).symmetric_eigenvalues().min() >= -1e-9 * km.norm(), "series ≤ mean");
            let same = BoundaryRule::Series.combine(&a, &a, &n).unwrap().translational(&n);
            assert!((same - a.translational(&n)).abs().max() <= 1e-9 * same.norm());
        }
        let sc = BoundaryRule::Series.combine(&Stiffness::Scalar { kn: 2.0, ks: 1.0 }, &Stiffness::Scalar { kn: 6.0, ks: 1.0 }, &Vector3::x()).unwrap();
        assert_eq!(sc, Stiffness::Scalar { kn: 3.0, ks: 1.0 });
    }

    /// Bonds get interior or boundary materials; a pair met later gets a new one.
    #[test]
    fn materials_follow_the_grains() {
        let (sim, _) = crate::dem::bench::lattice(300, 2).unwrap();
        let mut bonds = sim.bonds.clone();
        let n = sim.elements.len();
        let grain: Vec<u32> = (0..n).map(|e| (sim.elements.x[e].x > sim.elements.x.iter().map(|x| x.x).sum::<f64>() / n as f64) as u32).collect();
        let field = GrainField { grain, axes: vec![Matrix3::identity(), rot(Vector3::z(), 0.3), rot(Vector3::x(), 1.0)] };
        field.validate(n).unwrap();
        let c = Cubic { c11: 1.0e14, c12: 0.6e14, c44: 0.5e14 };
        let stiff = |g: usize| StiffnessLaw::Imposed { constants: c, axes: field.axes[g], rc: 1e-3 };
        let strength = |g: u32, h: u32| if g == h { StrengthLaw::Stress { sigma_c: 2.0, tau_c: 2.0 } } else { StrengthLaw::Stress { sigma_c: 1.0, tau_c: 1.0 } };
        let laws = GrainLaws { stiffness: &stiff, strength: &strength, lambda: 1.0, rule: BoundaryRule::Series, neighbours: &[] };
        let mut gm = assign(&mut bonds, &field, &laws).unwrap();
        assert_eq!(bonds.materials.len(), 4, "three interiors and the one boundary met");
        for b in 0..bonds.len() {
            let m = bonds.material[b] as usize;
            assert_eq!(field.is_boundary(&bonds, b), m == 3, "bond {b}");
            assert_eq!(bonds.strengths(b).0, if m == 3 { 1.0 } else { 2.0 });
        }
        let f = field.boundary_fraction(&bonds);
        assert!(f > 0.02 && f < 0.5, "{f}");
        // a table rebuilt from scratch (as the tensile preprocessing does) gets them back
        let (k0, mats) = (bonds.clone(), bonds.materials.clone());
        let mut rebuilt = Bonds::from_pairs(&sim.elements, &(0..k0.len()).map(|b| (k0.i[b], k0.j[b])).collect::<Vec<_>>(), 1.0, 1.0, 1.0).unwrap();
        gm.reassign(&mut rebuilt, mats).unwrap();
        assert_eq!(rebuilt.material, k0.material);
        assert_eq!(rebuilt.matrices.as_ref().unwrap().k, k0.matrices.as_ref().unwrap().k);
        gm.grain[0] = 2;
        let k = gm.material(&mut bonds, 0, 1).unwrap();
        assert_eq!(bonds.materials.len(), 5);
        assert!(matches!(bonds.materials[k as usize].stiffness, StiffnessLaw::Boundary { .. }));
        let bad = GrainField { grain: vec![0; n], axes: vec![Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -1.0))] };
        assert!(bad.validate(n).is_err());
    }
}
