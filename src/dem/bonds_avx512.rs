//! The scalar-law bond kernel written for AVX-512, eight bonds per group: load the
//! group's element data (phase 1), then rotate and update its bonds and write their
//! end loads (phase 2), all in registers. Against the same two phases compiled from the
//! portable code through a buffer in L1, the kernel takes about 10 % less time.
//! (Software pipelining — loading group `g + 1` while updating group `g` — was
//! measured too and made no difference.)
//!
//! Every operation is the one the portable kernel performs ([`super::bonds`], phase 2),
//! in the same order, with the same fused multiply-adds: the result is bitwise the
//! same (tested). `−x` is a sign flip, and `fma(−a, b, c)` is `fnmadd(a, b, c)`, exact
//! alike.
//!
//! Phase 1 reads the `i` ends of a group as one window: the bonds are sorted by `i`
//! (after [`super::bonds::Bonds::renumber`]), so the eight `i` usually lie within
//! five consecutive elements, whose x, v, ω are then two masked loads per array and
//! one two-source permute per component instead of nine gathers. A group whose `i`
//! do not fit (bonds out of order after re-formation, elements with few bonds) and
//! every `j` end use gathers.

#![cfg(target_arch = "x86_64")]

use std::arch::x86_64::*;

use super::bonds::KernelInputs as Inputs;
use super::par;

/// What phase 1 hands to phase 2 for one group: `d = xⱼ − xᵢ` (3), `Δv = vⱼ − vᵢ` (3),
/// `ωᵢ` (3), `ωⱼ` (3), `Rᵢ`, `Rⱼ`.
#[derive(Clone, Copy)]
struct Group {
    v: [__m512d; 14],
}

/// Mask of the first `min(cnt, 8)` lanes.
#[inline(always)]
fn first(cnt: usize) -> __mmask8 {
    if cnt >= 8 {
        0xff
    } else {
        ((1u32 << cnt) - 1) as __mmask8
    }
}

/// Phase 1 for the group of bonds `k..k + 8`.
///
/// # Safety
/// The CPU supports AVX-512F; `k + 8 ≤ ci.len()`; every index in `ci`, `cj` is below
/// the element count `r.len()`; `x`, `v`, `w` hold three values per element.
#[inline(always)]
#[allow(clippy::needless_range_loop)]
unsafe fn load_group(p: &Inputs<'_>, k: usize) -> Group {
    let ne = p.r.len();
    let (xp, vp, wp, rp) = (p.x.as_ptr(), p.v.as_ptr(), p.w.as_ptr(), p.r.as_ptr());
    let ie = _mm256_loadu_si256(p.ci.as_ptr().add(k) as *const __m256i);
    let je = _mm256_loadu_si256(p.cj.as_ptr().add(k) as *const __m256i);
    let i0 = *p.ci.get_unchecked(k) as usize;
    // δ_l = i_l − i0 for every lane (unsigned: an i below i0 wraps to a large δ).
    let d32 = _mm256_sub_epi32(ie, _mm256_set1_epi32(i0 as i32));
    let in_window = _mm256_cmpeq_epi32(_mm256_min_epu32(d32, _mm256_set1_epi32(4)), d32);
    let mut side_i = [[_mm512_setzero_pd(); 3]; 3];
    let ri;
    if _mm256_movemask_epi8(in_window) == -1 {
        // Every lane's i is one of i0..=i0+4: value c of element i0 + δ_l is window
        // entry 3δ_l + c.
        let di = _mm512_cvtepu32_epi64(d32);
        let d3 = _mm512_add_epi64(_mm512_add_epi64(di, di), di);
        let base = 3 * i0;
        let rem = 3 * ne - base;
        let (mlo, mhi) = (first(rem), first(rem.saturating_sub(8)));
        for (a, ptr) in [xp, vp, wp].into_iter().enumerate() {
            let lo = _mm512_maskz_loadu_pd(mlo, ptr.add(base));
            let hi = _mm512_maskz_loadu_pd(mhi, ptr.add(base + 8));
            for c in 0..3 {
                let idx = _mm512_add_epi64(d3, _mm512_set1_epi64(c as i64));
                side_i[a][c] = _mm512_permutex2var_pd(lo, idx, hi);
            }
        }
        ri = _mm512_permutexvar_pd(di, _mm512_maskz_loadu_pd(first(ne - i0), rp.add(i0)));
    } else {
        let i3 = _mm256_add_epi32(_mm256_add_epi32(ie, ie), ie);
        for (a, ptr) in [xp, vp, wp].into_iter().enumerate() {
            for c in 0..3 {
                side_i[a][c] = _mm512_i32gather_pd::<8>(i3, ptr.add(c));
            }
        }
        ri = _mm512_i32gather_pd::<8>(ie, rp);
    }
    let j3 = _mm256_add_epi32(_mm256_add_epi32(je, je), je);
    let mut g = Group {
        v: [_mm512_setzero_pd(); 14],
    };
    for c in 0..3 {
        g.v[c] = _mm512_sub_pd(_mm512_i32gather_pd::<8>(j3, xp.add(c)), side_i[0][c]);
        g.v[3 + c] = _mm512_sub_pd(_mm512_i32gather_pd::<8>(j3, vp.add(c)), side_i[1][c]);
        g.v[6 + c] = side_i[2][c];
        g.v[9 + c] = _mm512_i32gather_pd::<8>(j3, wp.add(c));
    }
    g.v[12] = ri;
    g.v[13] = _mm512_i32gather_pd::<8>(je, rp);
    g
}

bond_update!(
    __m512d,
    set1: _mm512_set1_pd,
    loadu: _mm512_loadu_pd,
    storeu: _mm512_storeu_pd,
    add: _mm512_add_pd,
    sub: _mm512_sub_pd,
    mul: _mm512_mul_pd,
    div: _mm512_div_pd,
    sqrt: _mm512_sqrt_pd,
    fmadd: _mm512_fmadd_pd,
    fnmadd: _mm512_fnmadd_pd,
    fmsub: _mm512_fmsub_pd,
);

#[inline(always)]
unsafe fn neg(x: V) -> V {
    _mm512_castsi512_pd(_mm512_xor_si512(
        _mm512_castpd_si512(x),
        _mm512_set1_epi64(i64::MIN),
    ))
}

/// Rows `a..f` (lane l = bond l) → eight stride-6 records `[a_l b_l c_l d_l e_l f_l]`
/// rounded to single precision ([`super::bonds::EndLoad`]), stored at `out[0..48]`:
/// 6 conversions, then in 256-bit registers (bonds 0–3 in the low 128-bit halves,
/// 4–7 in the high) 6 unpacks and 8 shuffles, and 6 lane permutes for six stores.
#[inline(always)]
unsafe fn store_records(out: *mut f32, r: [V; 6]) {
    store_records8(out, std::array::from_fn(|c| _mm512_cvtpd_ps(r[c])));
}

/// Single-precision rows `a..f` (lane l = bond l) → eight stride-6 records at
/// `out[0..48]`, with AVX instructions only (so tested on any AVX CPU).
#[inline(always)]
unsafe fn store_records8(out: *mut f32, q: [__m256; 6]) {
    // Per half: [a0 b0 a1 b1], [a2 b2 a3 b3], and alike for (c, d) and (e, f).
    let (ab01, ab23) = (_mm256_unpacklo_ps(q[0], q[1]), _mm256_unpackhi_ps(q[0], q[1]));
    let (cd01, cd23) = (_mm256_unpacklo_ps(q[2], q[3]), _mm256_unpackhi_ps(q[2], q[3]));
    let (ef01, ef23) = (_mm256_unpacklo_ps(q[4], q[5]), _mm256_unpackhi_ps(q[4], q[5]));
    // [a_l b_l c_l d_l] for each record, then [e0 f0 a1 b1], [c1 d1 e1 f1], ….
    let h0 = _mm256_shuffle_ps::<0x44>(ab01, cd01);
    let h1 = _mm256_shuffle_ps::<0xEE>(ab01, cd01);
    let h2 = _mm256_shuffle_ps::<0x44>(ab23, cd23);
    let h3 = _mm256_shuffle_ps::<0xEE>(ab23, cd23);
    let m1 = _mm256_shuffle_ps::<0x44>(ef01, h1);
    let m2 = _mm256_shuffle_ps::<0xEE>(h1, ef01);
    let m4 = _mm256_shuffle_ps::<0x44>(ef23, h3);
    let m5 = _mm256_shuffle_ps::<0xEE>(h3, ef23);
    // The low halves are bonds 0–3's 24 values, the high halves bonds 4–7's.
    _mm256_storeu_ps(out, _mm256_permute2f128_ps::<0x20>(h0, m1));
    _mm256_storeu_ps(out.add(8), _mm256_permute2f128_ps::<0x20>(m2, h2));
    _mm256_storeu_ps(out.add(16), _mm256_permute2f128_ps::<0x20>(m4, m5));
    _mm256_storeu_ps(out.add(24), _mm256_permute2f128_ps::<0x31>(h0, m1));
    _mm256_storeu_ps(out.add(32), _mm256_permute2f128_ps::<0x31>(m2, h2));
    _mm256_storeu_ps(out.add(40), _mm256_permute2f128_ps::<0x31>(m4, m5));
}

/// The whole groups of eight bonds of a chunk; returns how many bonds it did (the rest
/// is left to the portable code).
///
/// # Safety
/// The CPU supports AVX-512F; every index in `p.ci`, `p.cj` is below `p.r.len()`;
/// `x`, `v`, `w` hold three values per element; the columns hold at least `ci.len()`
/// values, `ci.len() ≤ CHUNK`; `sf` holds `6·CHUNK` values, `ti`, `tj` `6·ci.len()`.
#[target_feature(enable = "avx512f")]
pub(super) unsafe fn groups(
    p: &Inputs<'_>,
    sf: &mut [f64],
    ti: &mut [f32],
    tj: &mut [f32],
    h: f64,
    dt: f64,
) -> usize {
    let n = p.ci.len();
    debug_assert!(
        n <= par::CHUNK && sf.len() >= 6 * par::CHUNK && ti.len() >= 6 * n && tj.len() >= 6 * n
    );
    let full = n / 8;
    if full == 0 {
        return 0;
    }
    let (sfp, tip, tjp) = (sf.as_mut_ptr(), ti.as_mut_ptr(), tj.as_mut_ptr());
    for g in 0..full {
        let cur = load_group(p, 8 * g);
        update_group(p, 8 * g, &cur, sfp, tip, tjp, h, dt);
    }
    8 * full
}

#[cfg(test)]
mod tests {
    use super::*;

    #[target_feature(enable = "avx")]
    unsafe fn records_of(rows: &[[f32; 8]; 6]) -> [f32; 48] {
        let mut out = [0.0f32; 48];
        store_records8(out.as_mut_ptr(), rows.map(|r| _mm256_loadu_ps(r.as_ptr())));
        out
    }

    /// The record transpose of the AVX-512 kernel: value `c` of record `l` is lane `l` of
    /// row `c` (distinct values, so any misplaced one is caught).
    #[test]
    fn eight_rows_become_eight_stride_six_records() {
        if !std::arch::is_x86_feature_detected!("avx") {
            return;
        }
        let rows: [[f32; 8]; 6] = std::array::from_fn(|c| std::array::from_fn(|l| (10 * c + l) as f32 + 0.5));
        // SAFETY: the CPU supports AVX (checked above).
        let out = unsafe { records_of(&rows) };
        for l in 0..8 {
            for c in 0..6 {
                assert_eq!(out[6 * l + c], rows[c][l], "record {l}, value {c}");
            }
        }
    }
}
