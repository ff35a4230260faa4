//! Crystal orientations: Bunge Euler angles, the cubic rotation group, disorientation,
//! grain mean orientation and the inverse-pole-figure reduction.
//!
//! ## Convention
//! An orientation is the passive rotation `g` that takes sample coordinates to crystal
//! coordinates, `v_c = g v_s` (Bunge 1982). With Bunge angles (φ1, Φ, φ2),
//!
//! ```text
//! g = Z(φ2) X(Φ) Z(φ1),   Z(φ) = [ cos φ  sin φ 0 ; −sin φ cos φ 0 ; 0 0 1 ]
//! ```
//!
//! (passive elementary rotations). As a quaternion, `g` is stored as the *active*
//! rotation with the same matrix: `v_c = q v_s q*`, `q = a_z(−φ2) ⊗ a_x(−Φ) ⊗ a_z(−φ1)`,
//! where `a_n(θ) = (cos θ/2, n sin θ/2)`.
//!
//! Crystal symmetry acts on the crystal side: `g` and `S g` (S in the point group) are
//! the same orientation, i.e. `q ~ s ⊗ q`. The misorientation of two orientations is
//! `Δg = g2 g1⁻¹` (crystal frame of grain 1 to grain 2), equivalent to `S_i Δg S_j⁻¹`;
//! its *disorientation angle* is the smallest angle among these 24² variants, which
//! equals `min_k angle(S_k Δg)` because conjugation preserves the angle. For the cubic
//! group (Grimmer 1974; Morawiec 2004, eq. 5.4), with `a ≥ b ≥ c ≥ d` the sorted absolute
//! components of `Δq`,
//!
//! ```text
//! cos(ω/2) = max( a, (a+b)/√2, (a+b+c+d)/2 ).
//! ```
//!
//! The disorientation axis is given in the standard stereographic triangle
//! `0 ≤ h ≤ k ≤ l` (both grain orders and all symmetry variants identified, Laue group m-3m).

use std::f64::consts::FRAC_1_SQRT_2 as R2;

use super::quat::Quat;

/// The 24 proper rotations of the cubic point group 432, as quaternions.
pub const CUBIC: [Quat; 24] = [
    Quat::new(1.0, 0.0, 0.0, 0.0),
    Quat::new(0.0, 1.0, 0.0, 0.0),
    Quat::new(0.0, 0.0, 1.0, 0.0),
    Quat::new(0.0, 0.0, 0.0, 1.0),
    Quat::new(R2, R2, 0.0, 0.0),
    Quat::new(R2, -R2, 0.0, 0.0),
    Quat::new(R2, 0.0, R2, 0.0),
    Quat::new(R2, 0.0, -R2, 0.0),
    Quat::new(R2, 0.0, 0.0, R2),
    Quat::new(R2, 0.0, 0.0, -R2),
    Quat::new(0.0, R2, R2, 0.0),
    Quat::new(0.0, R2, -R2, 0.0),
    Quat::new(0.0, R2, 0.0, R2),
    Quat::new(0.0, R2, 0.0, -R2),
    Quat::new(0.0, 0.0, R2, R2),
    Quat::new(0.0, 0.0, R2, -R2),
    Quat::new(0.5, 0.5, 0.5, 0.5),
    Quat::new(0.5, 0.5, 0.5, -0.5),
    Quat::new(0.5, 0.5, -0.5, 0.5),
    Quat::new(0.5, 0.5, -0.5, -0.5),
    Quat::new(0.5, -0.5, 0.5, 0.5),
    Quat::new(0.5, -0.5, 0.5, -0.5),
    Quat::new(0.5, -0.5, -0.5, 0.5),
    Quat::new(0.5, -0.5, -0.5, -0.5),
];

/// Orientation from Bunge Euler angles (rad); see the module docs.
pub fn from_bunge(phi1: f64, big_phi: f64, phi2: f64) -> Quat {
    let z2 = Quat::from_axis_angle([0.0, 0.0, 1.0], -phi2);
    let x = Quat::from_axis_angle([1.0, 0.0, 0.0], -big_phi);
    let z1 = Quat::from_axis_angle([0.0, 0.0, 1.0], -phi1);
    z2.mul(&x).mul(&z1).positive()
}

/// Bunge Euler angles (rad) of an orientation, φ1, φ2 ∈ [0, 2π), Φ ∈ [0, π].
pub fn to_bunge(q: &Quat) -> [f64; 3] {
    let g = q.matrix();
    let big_phi = g[2][2].clamp(-1.0, 1.0).acos();
    let wrap = |a: f64| a.rem_euclid(std::f64::consts::TAU);
    if big_phi.sin().abs() > 1e-9 {
        [wrap(g[2][0].atan2(-g[2][1])), big_phi, wrap(g[0][2].atan2(g[1][2]))]
    } else {
        // Φ = 0 or π: only φ1 ± φ2 is defined; put it all in φ1.
        [wrap(g[0][1].atan2(g[0][0])), big_phi, 0.0]
    }
}

/// cos(ω/2) of the disorientation of the misorientation quaternion `dq` (cubic).
#[inline]
pub fn cubic_max_w(dq: &Quat) -> f64 {
    let mut v = [dq.w.abs(), dq.x.abs(), dq.y.abs(), dq.z.abs()];
    // sort descending (4 elements, small network)
    if v[0] < v[1] {
        v.swap(0, 1);
    }
    if v[2] < v[3] {
        v.swap(2, 3);
    }
    if v[0] < v[2] {
        v.swap(0, 2);
    }
    if v[1] < v[3] {
        v.swap(1, 3);
    }
    if v[1] < v[2] {
        v.swap(1, 2);
    }
    let a = v[0];
    let ab = (v[0] + v[1]) * R2;
    let all = 0.5 * (v[0] + v[1] + v[2] + v[3]);
    a.max(ab).max(all).min(1.0)
}

/// Misorientation `Δq = q2 ⊗ q1*` (crystal frame of 1 → crystal frame of 2).
#[inline]
pub fn misorientation(q1: &Quat, q2: &Quat) -> Quat {
    q2.mul(&q1.conj())
}

/// Disorientation angle (rad) between two cubic orientations.
#[inline]
pub fn disorientation_angle(q1: &Quat, q2: &Quat) -> f64 {
    2.0 * cubic_max_w(&misorientation(q1, q2)).acos()
}

/// Disorientation angle (rad) and axis (crystal frame, in the standard triangle
/// `0 ≤ h ≤ k ≤ l`, unit length) between two cubic orientations.
pub fn disorientation(q1: &Quat, q2: &Quat) -> (f64, [f64; 3]) {
    let dq = misorientation(q1, q2);
    let mut best = CUBIC[0].mul(&dq);
    let mut bw = best.w.abs();
    for s in &CUBIC[1..] {
        let c = s.mul(&dq);
        if c.w.abs() > bw {
            bw = c.w.abs();
            best = c;
        }
    }
    let ax = best.axis();
    (best.angle(), reduce_to_triangle(ax))
}

/// A direction reduced to the cubic standard triangle (abs values sorted ascending,
/// so that `0 ≤ h ≤ k ≤ l`: corners [001], [101], [111]).
pub fn reduce_to_triangle(d: [f64; 3]) -> [f64; 3] {
    let mut v = [d[0].abs(), d[1].abs(), d[2].abs()];
    v.sort_by(|a, b| a.total_cmp(b));
    let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    if n == 0.0 {
        [0.0, 0.0, 1.0]
    } else {
        [v[0] / n, v[1] / n, v[2] / n]
    }
}

/// The symmetry-equivalent of `q` closest to `reference` (largest |q·ref|), with the
/// sign chosen so that `q·ref ≥ 0`.
pub fn closest_equivalent(q: &Quat, reference: &Quat) -> Quat {
    let mut best = *q;
    let mut bd = f64::NEG_INFINITY;
    for s in &CUBIC {
        let c = s.mul(q);
        let d = c.dot(reference);
        if d.abs() > bd {
            bd = d.abs();
            best = if d < 0.0 { Quat::new(-c.w, -c.x, -c.y, -c.z) } else { c };
        }
    }
    best
}

/// Mean orientation of a set of weighted cubic orientations: each is brought to the
/// symmetry variant closest to the running mean and the quaternions are averaged and
/// normalised (the chordal L2 mean; two passes so that the reference does not bias it).
pub fn mean_orientation(qs: &[Quat], weights: Option<&[f64]>) -> Option<Quat> {
    if qs.is_empty() {
        return None;
    }
    let mut refq = qs[0];
    for _ in 0..2 {
        let mut acc = Quat::new(0.0, 0.0, 0.0, 0.0);
        for (i, q) in qs.iter().enumerate() {
            let w = weights.map(|w| w[i]).unwrap_or(1.0);
            let c = closest_equivalent(q, &refq);
            acc = Quat::new(acc.w + w * c.w, acc.x + w * c.x, acc.y + w * c.y, acc.z + w * c.z);
        }
        if acc.norm() == 0.0 {
            return None;
        }
        refq = acc.normalize();
    }
    Some(refq.positive())
}

/// The crystal direction parallel to sample direction `d_s`: `g d_s`.
pub fn crystal_direction(q: &Quat, d_s: [f64; 3]) -> [f64; 3] {
    q.rotate(d_s)
}

/// The sample direction of crystal direction `d_c`: `gᵀ d_c`.
pub fn sample_direction(q: &Quat, d_c: [f64; 3]) -> [f64; 3] {
    q.conj().rotate(d_c)
}

/// Inverse-pole-figure colour (RGB, 0–255) of sample direction `d_s`: the crystal
/// direction in the standard triangle, red at [001], green at [101], blue at [111].
pub fn ipf_colour(q: &Quat, d_s: [f64; 3]) -> [u8; 3] {
    let [h, k, l] = reduce_to_triangle(crystal_direction(q, d_s));
    let r = l - k;
    let g = k - h;
    let b = h * 3f64.sqrt();
    let m = r.max(g).max(b).max(1e-12);
    let f = |v: f64| ((v / m).max(0.0).sqrt() * 255.0).round().min(255.0) as u8;
    [f(r), f(g), f(b)]
}

/// Stereographic projection (from the south pole) of a unit direction onto the
/// equatorial plane; directions of the lower hemisphere are first inverted (antipodal
/// symmetry of poles).
pub fn stereographic(d: [f64; 3]) -> [f64; 2] {
    let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt().max(1e-300);
    let (mut x, mut y, mut z) = (d[0] / n, d[1] / n, d[2] / n);
    if z < 0.0 {
        x = -x;
        y = -y;
        z = -z;
    }
    [x / (1.0 + z), y / (1.0 + z)]
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn bunge_quaternion_matches_bunge_matrix() {
        let (p1, pp, p2) = (0.3f64, 1.1f64, 2.2f64);
        let g = from_bunge(p1, pp, p2).matrix();
        let (c1, s1, c2, s2, c, s) = (p1.cos(), p1.sin(), p2.cos(), p2.sin(), pp.cos(), pp.sin());
        let expect = [
            [c1 * c2 - s1 * s2 * c, s1 * c2 + c1 * s2 * c, s2 * s],
            [-c1 * s2 - s1 * c2 * c, -s1 * s2 + c1 * c2 * c, c2 * s],
            [s1 * s, -c1 * s, c],
        ];
        for i in 0..3 {
            for j in 0..3 {
                assert!((g[i][j] - expect[i][j]).abs() < 1e-12, "g[{i}][{j}]");
            }
        }
        let e = to_bunge(&from_bunge(p1, pp, p2));
        assert!((e[0] - p1).abs() < 1e-10 && (e[1] - pp).abs() < 1e-10 && (e[2] - p2).abs() < 1e-10);
    }

    #[test]
    fn cubic_group_is_closed_and_has_24_elements() {
        for a in &CUBIC {
            for b in &CUBIC {
                let c = a.mul(b);
                assert!(CUBIC.iter().any(|s| (s.dot(&c).abs() - 1.0).abs() < 1e-12));
            }
        }
    }

    #[test]
    fn symmetry_equivalent_orientations_have_zero_disorientation() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        for _ in 0..200 {
            let q = Quat::random(&mut rng);
            for s in &CUBIC {
                let e = s.mul(&q);
                assert!(disorientation_angle(&q, &e) < 1e-6);
                assert!(disorientation(&q, &e).0 < 1e-6);
            }
        }
    }

    #[test]
    fn closed_form_disorientation_equals_brute_force() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
        for _ in 0..500 {
            let a = Quat::random(&mut rng);
            let b = Quat::random(&mut rng);
            let fast = disorientation_angle(&a, &b);
            let mut brute = f64::INFINITY;
            for si in &CUBIC {
                for sj in &CUBIC {
                    let m = si.mul(&b).mul(&sj.mul(&a).conj());
                    brute = brute.min(m.angle());
                }
            }
            assert!((fast - brute).abs() < 1e-9);
            assert!(fast <= 62.81f64.to_radians());
        }
    }

    #[test]
    fn mean_orientation_of_symmetry_scattered_set_is_the_centre() {
        let c = from_bunge(0.4, 0.5, 0.6);
        let mut qs = Vec::new();
        for (i, s) in CUBIC.iter().enumerate() {
            let small = Quat::from_axis_angle([1.0, (i % 3) as f64, 0.5], 0.01 * if i % 2 == 0 { 1.0 } else { -1.0 });
            qs.push(s.mul(&small.mul(&c)));
        }
        let m = mean_orientation(&qs, None).unwrap();
        assert!(disorientation_angle(&m, &c) < 0.005);
    }
}
