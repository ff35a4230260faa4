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

/// Rows `a..f` (lane l = bond l) → eight stride-6 records `[a_l b_l c_l d_l e_l f_l]`,
/// stored at `out[0..48]`: 6 unpacks, 6 two-source permutes, 6 lane shuffles.
#[inline(always)]
unsafe fn store_records(out: *mut f64, r: [V; 6]) {
    let (abl, abh) = (
        _mm512_unpacklo_pd(r[0], r[1]),
        _mm512_unpackhi_pd(r[0], r[1]),
    );
    let (cdl, cdh) = (
        _mm512_unpacklo_pd(r[2], r[3]),
        _mm512_unpackhi_pd(r[2], r[3]),
    );
    let (efl, efh) = (
        _mm512_unpacklo_pd(r[4], r[5]),
        _mm512_unpackhi_pd(r[4], r[5]),
    );
    // 128-bit units 0 and 2 (even) or 1 and 3 (odd) of the first source, then of the second.
    let even = _mm512_setr_epi64(0, 1, 8, 9, 4, 5, 12, 13);
    let odd = _mm512_setr_epi64(2, 3, 10, 11, 6, 7, 14, 15);
    let pairs = [
        (
            _mm512_permutex2var_pd(abl, even, cdl),
            _mm512_permutex2var_pd(efl, even, abh),
        ),
        (
            _mm512_permutex2var_pd(cdh, even, efh),
            _mm512_permutex2var_pd(abl, odd, cdl),
        ),
        (
            _mm512_permutex2var_pd(efl, odd, abh),
            _mm512_permutex2var_pd(cdh, odd, efh),
        ),
    ];
    for (o, (t, u)) in pairs.into_iter().enumerate() {
        _mm512_storeu_pd(out.add(8 * o), _mm512_shuffle_f64x2::<0x44>(t, u));
        _mm512_storeu_pd(out.add(24 + 8 * o), _mm512_shuffle_f64x2::<0xEE>(t, u));
    }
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
    ti: &mut [f64],
    tj: &mut [f64],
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
