//! The scalar-law bond kernel for AVX2 + FMA, four bonds per group: load the group's
//! element data straight into registers (phase 1), then run the four-lane instance of
//! the law ([`super::bond_law::parallel_bond`] over [`super::lane::F64x4`]) and store
//! its state and end loads (phase 2). Only the loads and stores are written here; the
//! law is the one every path runs, so the result is bitwise that of the portable
//! `f64` instance (tested). Against the portable code's two phases through a buffer in
//! L1 it saves the buffer's stores and reloads (docs/performance.md, item (v)).
//!
//! Phase 1 reads each element's `x`, `v`, `ω` as one 256-bit row `[a b c ·]` (the
//! fourth value belongs to the next element and is dropped) and transposes the four
//! rows of a group to components with four unpacks and three lane permutes. A group
//! that touches the last element, whose row would read past the array, loads its
//! values one by one. On AMD CPUs the `j` ends' rows are prefetched 32 bonds ahead.

#![cfg(target_arch = "x86_64")]

use std::arch::x86_64::*;

use super::bond_law;
use super::bonds::KernelInputs as Inputs;
use super::lane::F64x4;
use super::par;
use super::simd;

/// How many bonds ahead the kernel prefetches the `j` ends' x, v, ω (when
/// [`simd::prefetch_records`], i.e. on AMD CPUs, where the element state does not fit
/// in L2: docs/performance.md, item (w)).
const PREFETCH: usize = 32;

/// What phase 1 hands to phase 2 for one group: `d = xⱼ − xᵢ` (3), `Δv = vⱼ − vᵢ` (3),
/// `ωᵢ` (3), `ωⱼ` (3), `Rᵢ`, `Rⱼ`.
#[derive(Clone, Copy)]
struct Group {
    v: [__m256d; 14],
}

/// Components of the triples at `p + o[l]` (lane l): rows `[a b c ·]` transposed.
///
/// # Safety
/// The CPU supports AVX; `p + o[l] .. p + o[l] + 4` is readable for every lane.
#[inline(always)]
unsafe fn rows3(p: *const f64, o: [usize; 4]) -> [__m256d; 3] {
    let r0 = _mm256_loadu_pd(p.add(o[0]));
    let r1 = _mm256_loadu_pd(p.add(o[1]));
    let r2 = _mm256_loadu_pd(p.add(o[2]));
    let r3 = _mm256_loadu_pd(p.add(o[3]));
    // [a0 a1 c0 c1], [b0 b1 · ·], [a2 a3 c2 c3], [b2 b3 · ·].
    let t0 = _mm256_unpacklo_pd(r0, r1);
    let t1 = _mm256_unpackhi_pd(r0, r1);
    let t2 = _mm256_unpacklo_pd(r2, r3);
    let t3 = _mm256_unpackhi_pd(r2, r3);
    [
        _mm256_permute2f128_pd::<0x20>(t0, t2),
        _mm256_permute2f128_pd::<0x20>(t1, t3),
        _mm256_permute2f128_pd::<0x31>(t0, t2),
    ]
}

/// Components of the triples at `p + o[l]`, value by value.
///
/// # Safety
/// The CPU supports AVX; `p + o[l] .. p + o[l] + 3` is readable for every lane.
#[inline(always)]
unsafe fn scalars3(p: *const f64, o: [usize; 4]) -> [__m256d; 3] {
    std::array::from_fn(|c| _mm256_setr_pd(*p.add(o[0] + c), *p.add(o[1] + c), *p.add(o[2] + c), *p.add(o[3] + c)))
}

/// Phase 1 for the group of bonds `k..k + 4`.
///
/// # Safety
/// The CPU supports AVX2; `k + 4 ≤ ci.len()`; every index in `ci`, `cj` is below the
/// element count `r.len()`; `x`, `v`, `w` hold three values per element.
#[inline(always)]
unsafe fn load_group(p: &Inputs<'_>, k: usize) -> Group {
    let ne = p.r.len();
    let (xp, vp, wp, rp) = (p.x.as_ptr(), p.v.as_ptr(), p.w.as_ptr(), p.r.as_ptr());
    let ie: [usize; 4] = std::array::from_fn(|l| *p.ci.get_unchecked(k + l) as usize);
    let je: [usize; 4] = std::array::from_fn(|l| *p.cj.get_unchecked(k + l) as usize);
    let (i3, j3) = (ie.map(|i| 3 * i), je.map(|j| 3 * j));
    let top = ie.iter().chain(&je).fold(0, |m, &a| m.max(a));
    // A row reads one value past its element: not for the last element.
    let ((xi, vi, wi), (xj, vj, wj)) = if top + 1 < ne {
        ((rows3(xp, i3), rows3(vp, i3), rows3(wp, i3)), (rows3(xp, j3), rows3(vp, j3), rows3(wp, j3)))
    } else {
        ((scalars3(xp, i3), scalars3(vp, i3), scalars3(wp, i3)), (scalars3(xp, j3), scalars3(vp, j3), scalars3(wp, j3)))
    };
    let mut g = Group { v: [_mm256_setzero_pd(); 14] };
    for c in 0..3 {
        g.v[c] = _mm256_sub_pd(xj[c], xi[c]);
        g.v[3 + c] = _mm256_sub_pd(vj[c], vi[c]);
        g.v[6 + c] = wi[c];
        g.v[9 + c] = wj[c];
    }
    g.v[12] = _mm256_setr_pd(*rp.add(ie[0]), *rp.add(ie[1]), *rp.add(ie[2]), *rp.add(ie[3]));
    g.v[13] = _mm256_setr_pd(*rp.add(je[0]), *rp.add(je[1]), *rp.add(je[2]), *rp.add(je[3]));
    g
}

/// Phase 2 for the group of bonds `k..k + 4`: the AVX2 instance of the law
/// ([`bond_law::parallel_bond`] over [`F64x4`]), its state stored by component and its
/// end loads as records.
///
/// # Safety
/// The CPU supports AVX2 and FMA; `k + 4 ≤` every column's length and `≤ CHUNK`; `sf`
/// holds `6·CHUNK` values, `ti`, `tj` `6·(k + 4)`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
unsafe fn update_group(p: &Inputs<'_>, k: usize, g: &Group, sf: *mut f64, ti: *mut f32, tj: *mut f32, h: f64, dt: f64) {
    const C: usize = par::CHUNK;
    let v = |c: usize| F64x4(g.v[c]);
    let geo = bond_law::Geometry {
        d: [v(0), v(1), v(2)],
        u: [v(3), v(4), v(5)],
        wi: [v(6), v(7), v(8)],
        wj: [v(9), v(10), v(11)],
        ri: v(12),
        rj: v(13),
    };
    let ld = |a: &[f64]| F64x4(_mm256_loadu_pd(a.as_ptr().add(k)));
    let sv = |c: usize| F64x4(_mm256_loadu_pd(sf.add(c * C + k)));
    let params = || bond_law::Params { radius: ld(p.rad), len0: ld(p.l0), kn: ld(p.kn), ks: ld(p.ks) };
    let state = || ([sv(0), sv(1), sv(2)], [sv(3), sv(4), sv(5)]);
    let u = bond_law::parallel_bond(&geo, params, state, h, dt);
    for c in 0..3 {
        _mm256_storeu_pd(sf.add(c * C + k), u.force[c].0);
        _mm256_storeu_pd(sf.add((3 + c) * C + k), u.moment[c].0);
    }
    store_records(ti.add(6 * k), u.li.map(|x| x.0));
    store_records(tj.add(6 * k), u.lj.map(|x| x.0));
}

/// Rows `a..f` (lane l = bond l) → four stride-6 records `[a_l b_l c_l d_l e_l f_l]`
/// rounded to single precision ([`super::bonds::EndLoad`]), stored at `out[0..24]`:
/// 6 conversions, 6 unpacks, 8 shuffles and 3 inserts, three 256-bit stores.
#[inline(always)]
unsafe fn store_records(out: *mut f32, r: [__m256d; 6]) {
    let q: [__m128; 6] = std::array::from_fn(|c| _mm256_cvtpd_ps(r[c]));
    // [a0 b0 a1 b1], [a2 b2 a3 b3], and alike for (c, d) and (e, f).
    let (ab01, ab23) = (_mm_unpacklo_ps(q[0], q[1]), _mm_unpackhi_ps(q[0], q[1]));
    let (cd01, cd23) = (_mm_unpacklo_ps(q[2], q[3]), _mm_unpackhi_ps(q[2], q[3]));
    let (ef01, ef23) = (_mm_unpacklo_ps(q[4], q[5]), _mm_unpackhi_ps(q[4], q[5]));
    // The first four values of each record: [a_l b_l c_l d_l].
    let h0 = _mm_movelh_ps(ab01, cd01);
    let h1 = _mm_movehl_ps(cd01, ab01);
    let h2 = _mm_movelh_ps(ab23, cd23);
    let h3 = _mm_movehl_ps(cd23, ab23);
    // [e0 f0 a1 b1], [c1 d1 e1 f1], and alike for bonds 2, 3.
    let m1 = _mm_shuffle_ps::<0x44>(ef01, h1);
    let m2 = _mm_shuffle_ps::<0xEE>(h1, ef01);
    let m4 = _mm_shuffle_ps::<0x44>(ef23, h3);
    let m5 = _mm_shuffle_ps::<0xEE>(h3, ef23);
    _mm256_storeu_ps(out, _mm256_set_m128(m1, h0));
    _mm256_storeu_ps(out.add(8), _mm256_set_m128(h2, m2));
    _mm256_storeu_ps(out.add(16), _mm256_set_m128(m5, m4));
}

/// The whole groups of four bonds of a chunk; returns how many bonds it did (the rest
/// is left to the portable code).
///
/// # Safety
/// The CPU supports AVX2 and FMA; every index in `p.ci`, `p.cj` is below `p.r.len()`;
/// `x`, `v`, `w` hold three values per element; the columns hold at least `ci.len()`
/// values, `ci.len() ≤ CHUNK`; `sf` holds `6·CHUNK` values, `ti`, `tj` `6·ci.len()`.
#[target_feature(enable = "avx2,fma")]
pub(super) unsafe fn groups(p: &Inputs<'_>, sf: &mut [f64], ti: &mut [f32], tj: &mut [f32], h: f64, dt: f64) -> usize {
    let n = p.ci.len();
    assert!(
        n <= par::CHUNK && sf.len() >= 6 * par::CHUNK && ti.len() >= 6 * n && tj.len() >= 6 * n,
        "a chunk's state block and end-load records"
    );
    let full = n / 4;
    let (sfp, tip, tjp) = (sf.as_mut_ptr(), ti.as_mut_ptr(), tj.as_mut_ptr());
    let pf = simd::prefetch_records();
    for g in 0..full {
        if pf {
            // The `j` ends' rows PREFETCH bonds on (the `i` ends are read in sequence).
            for l in 0..4 {
                let b = (4 * g + PREFETCH + l).min(n - 1);
                let j3 = 3 * *p.cj.get_unchecked(b) as usize;
                for a in [p.x.as_ptr(), p.v.as_ptr(), p.w.as_ptr()] {
                    // A prefetch reads nothing and cannot fault.
                    _mm_prefetch::<_MM_HINT_T0>(a.wrapping_add(j3) as *const i8);
                }
            }
        }
        let cur = load_group(p, 4 * g);
        update_group(p, 4 * g, &cur, sfp, tip, tjp, h, dt);
    }
    4 * full
}

#[cfg(test)]
mod tests {
    use super::*;

    #[target_feature(enable = "avx")]
    unsafe fn records_of(rows: &[[f64; 4]; 6]) -> [f32; 24] {
        let mut out = [0.0f32; 24];
        store_records(out.as_mut_ptr(), rows.map(|r| _mm256_loadu_pd(r.as_ptr())));
        out
    }

    /// The AVX2 kernel's record transpose: value `c` of record `l` is lane `l` of row `c`,
    /// rounded to the nearest single-precision value.
    #[test]
    fn four_rows_become_four_rounded_stride_six_records() {
        if !std::arch::is_x86_feature_detected!("avx") {
            return;
        }
        let rows: [[f64; 4]; 6] = std::array::from_fn(|c| std::array::from_fn(|l| (10 * c + l) as f64 + 0.1));
        // SAFETY: the CPU supports AVX (checked above).
        let out = unsafe { records_of(&rows) };
        for l in 0..4 {
            for c in 0..6 {
                assert_eq!(out[6 * l + c], rows[c][l] as f32, "record {l}, value {c}");
            }
        }
    }
}
