//! Texture: pole figures, inverse pole figures, and fibre strength.
//!
//! * Pole figure {hkl}: the sample directions `gᵀ h` of all symmetry-equivalent crystal
//!   directions `h`, stereographically projected (upper hemisphere; the sample normal z
//!   at the centre, x to the right, y up on the plot).
//! * Inverse pole figure of a sample direction `a`: the crystal direction `g a` reduced
//!   to the standard triangle [001]–[101]–[111], projected stereographically.
//! * Fibre strength along the loading direction: the (area-weighted) fraction of the
//!   map whose crystal direction `g a` lies within 15° of ⟨111⟩ (or ⟨100⟩), divided by
//!   the fraction for random texture, `4(1 − cos 15°)` for the 8 ⟨111⟩ caps and
//!   `3(1 − cos 15°)` for the 6 ⟨100⟩ caps (multiples of random, m.r.d.).

use super::orientation::{crystal_direction, reduce_to_triangle, sample_direction, stereographic};
use super::quat::Quat;

/// Families of cubic directions for pole figures.
pub fn family(hkl: [i32; 3]) -> Vec<[f64; 3]> {
    let mut out: Vec<[f64; 3]> = Vec::new();
    let perms = [[0, 1, 2], [0, 2, 1], [1, 0, 2], [1, 2, 0], [2, 0, 1], [2, 1, 0]];
    for p in perms {
        for sx in [-1.0, 1.0] {
            for sy in [-1.0, 1.0] {
                for sz in [-1.0, 1.0] {
                    let v = [sx * hkl[p[0]] as f64, sy * hkl[p[1]] as f64, sz * hkl[p[2]] as f64];
                    let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
                    let u = [v[0] / n, v[1] / n, v[2] / n];
                    // poles: identify ±v
                    if !out.iter().any(|w| (w[0] * u[0] + w[1] * u[1] + w[2] * u[2]).abs() > 1.0 - 1e-9) {
                        out.push(u);
                    }
                }
            }
        }
    }
    out
}

/// Pole-figure points (x, y in the unit disc) of family `hkl` for each orientation.
pub fn pole_figure(qs: &[Quat], hkl: [i32; 3]) -> (Vec<f64>, Vec<f64>) {
    let fam = family(hkl);
    let (mut xs, mut ys) = (Vec::new(), Vec::new());
    for q in qs {
        for h in &fam {
            let [x, y] = stereographic(sample_direction(q, *h));
            xs.push(x);
            // map y points down; show sample y up
            ys.push(-y);
        }
    }
    (xs, ys)
}

/// Inverse-pole-figure points of sample direction `a`.
pub fn inverse_pole_figure(qs: &[Quat], a: [f64; 3]) -> (Vec<f64>, Vec<f64>) {
    qs.iter()
        .map(|q| {
            let d = reduce_to_triangle(crystal_direction(q, a));
            // put [001] at the origin, [101] on the x axis: (h, k, l) → project (k, h, l)
            let [x, y] = stereographic([d[1], d[0], d[2]]);
            (x, y)
        })
        .unzip()
}

/// Fibre strengths (m.r.d.) along `a`: (⟨111⟩, ⟨100⟩, combined ⟨111⟩+⟨100⟩).
pub fn fibre_strength(qs: &[Quat], weights: &[f64], a: [f64; 3]) -> (f64, f64, f64) {
    let c15 = 15f64.to_radians().cos();
    let (mut f111, mut f100, mut tot) = (0.0, 0.0, 0.0);
    for (q, &w) in qs.iter().zip(weights) {
        let d = reduce_to_triangle(crystal_direction(q, a));
        tot += w;
        if (d[0] + d[1] + d[2]) / 3f64.sqrt() >= c15 {
            f111 += w;
        }
        if d[2] >= c15 {
            f100 += w;
        }
    }
    if tot <= 0.0 {
        return (f64::NAN, f64::NAN, f64::NAN);
    }
    let (r111, r100) = (4.0 * (1.0 - c15), 3.0 * (1.0 - c15));
    (f111 / tot / r111, f100 / tot / r100, (f111 + f100) / tot / (r111 + r100))
}

/// Boundary of the standard triangle in IPF coordinates (for plots).
pub fn triangle_outline() -> (Vec<f64>, Vec<f64>) {
    let mut pts = vec![[0.0, 0.0, 1.0]];
    for i in 0..=20 {
        let t = i as f64 / 20.0;
        pts.push([t, 0.0, 1.0]); // [001] → [101]
    }
    for i in 0..=20 {
        let t = i as f64 / 20.0;
        pts.push([1.0, t, 1.0]); // [101] → [111]
    }
    for i in 0..=20 {
        let t = 1.0 - i as f64 / 20.0;
        pts.push([t, t, 1.0]); // [111] → [001]
    }
    pts.iter().map(|p| {
        let [x, y] = stereographic(*p);
        (x, y)
    }).unzip()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn families_have_the_right_multiplicity() {
        assert_eq!(family([1, 0, 0]).len(), 3);
        assert_eq!(family([1, 1, 0]).len(), 6);
        assert_eq!(family([1, 1, 1]).len(), 4);
    }

    #[test]
    fn random_texture_has_unit_fibre_strength_and_fibre_texture_is_strong() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let qs: Vec<Quat> = (0..20000).map(|_| Quat::random(&mut rng)).collect();
        let w = vec![1.0; qs.len()];
        let (a, b, c) = fibre_strength(&qs, &w, [0.0, 0.0, 1.0]);
        assert!((a - 1.0).abs() < 0.06 && (b - 1.0).abs() < 0.07 && (c - 1.0).abs() < 0.05, "{a} {b} {c}");
        // ⟨111⟩ ∥ z fibre
        let base = Quat::from_axis_angle([-1.0, 1.0, 0.0], (1.0f64 / 3f64.sqrt()).acos());
        let fib: Vec<Quat> = (0..100).map(|i| base.mul(&Quat::from_axis_angle([0.0, 0.0, 1.0], i as f64 * 0.06))).collect();
        let (a, _, _) = fibre_strength(&fib, &vec![1.0; 100], [0.0, 0.0, 1.0]);
        assert!((a - 1.0 / (4.0 * (1.0 - 15f64.to_radians().cos()))).abs() < 1e-9, "{a}");
    }
}
