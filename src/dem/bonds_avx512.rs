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

type V = __m512d;

#[inline(always)]
unsafe fn dot3(a: [V; 3], b: [V; 3]) -> V {
    _mm512_fmadd_pd(
        a[0],
        b[0],
        _mm512_fmadd_pd(a[1], b[1], _mm512_mul_pd(a[2], b[2])),
    )
}

#[inline(always)]
unsafe fn cross3(a: [V; 3], b: [V; 3]) -> [V; 3] {
    [
        _mm512_fmsub_pd(a[1], b[2], _mm512_mul_pd(a[2], b[1])),
        _mm512_fmsub_pd(a[2], b[0], _mm512_mul_pd(a[0], b[2])),
        _mm512_fmsub_pd(a[0], b[1], _mm512_mul_pd(a[1], b[0])),
    ]
}

#[inline(always)]
unsafe fn cayley3(x: [V; 3], t: [V; 3], sc: V) -> [V; 3] {
    let a = cross3(t, x);
    let b = cross3(t, a);
    std::array::from_fn(|c| _mm512_fmadd_pd(_mm512_add_pd(a[c], b[c]), sc, x[c]))
}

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

/// Phase 2 for the group of bonds `k..k + 8`: rotate and update the state, write the
/// end loads.
///
/// # Safety
/// The CPU supports AVX-512F; `k + 8 ≤` every column's length and `≤ CHUNK`; `sf`
/// holds `6·CHUNK` values, `ti`, `tj` `6·(k + 8)`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
unsafe fn update_group(
    p: &Inputs<'_>,
    k: usize,
    g: &Group,
    sf: *mut f64,
    ti: *mut f64,
    tj: *mut f64,
    h: f64,
    dt: f64,
) {
    const C: usize = par::CHUNK;
    let s = |x: f64| _mm512_set1_pd(x);
    let ld = |a: &[f64]| _mm512_loadu_pd(a.as_ptr().add(k));
    let d = [g.v[0], g.v[1], g.v[2]];
    let u = [g.v[3], g.v[4], g.v[5]];
    let pi = [g.v[6], g.v[7], g.v[8]];
    let pj = [g.v[9], g.v[10], g.v[11]];
    let (ri, rj) = (g.v[12], g.v[13]);
    let sv = |c: usize| _mm512_loadu_pd(sf.add(c * C + k));
    let hv = s(h);
    let len2 = dot3(d, d);
    let len = _mm512_sqrt_pd(len2);
    let r: [V; 3] = std::array::from_fn(|c| _mm512_fnmadd_pd(u[c], hv, d[c]));
    let spin = _mm512_mul_pd(
        s(0.5),
        dot3(std::array::from_fn(|c| _mm512_add_pd(pi[c], pj[c])), r),
    );
    let e = cross3(d, u);
    let t: [V; 3] = std::array::from_fn(|c| _mm512_fmadd_pd(r[c], spin, e[c]));
    let l4 = _mm512_mul_pd(len2, len2);
    let pp = _mm512_fmadd_pd(s(h * h), dot3(t, t), l4);
    let q = _mm512_div_pd(s(1.0), _mm512_mul_pd(len, pp));
    let inv = _mm512_mul_pd(q, pp);
    let ht = _mm512_mul_pd(hv, _mm512_mul_pd(inv, inv));
    let t: [V; 3] = std::array::from_fn(|c| _mm512_mul_pd(t[c], ht));
    let sc = _mm512_mul_pd(_mm512_mul_pd(s(2.0), l4), _mm512_mul_pd(len, q));
    let n: [V; 3] = std::array::from_fn(|c| _mm512_mul_pd(d[c], inv));
    let m: [V; 3] = std::array::from_fn(|c| _mm512_mul_pd(r[c], inv));
    let gap = _mm512_sub_pd(_mm512_sub_pd(len, ri), rj);
    let ai = _mm512_fmadd_pd(s(0.5), gap, ri);
    let aj = _mm512_fmadd_pd(s(0.5), gap, rj);
    let a: [V; 3] = std::array::from_fn(|c| _mm512_mul_pd(m[c], ai));
    let b: [V; 3] = std::array::from_fn(|c| _mm512_mul_pd(m[c], aj));
    let wb = cross3(pj, b);
    let wa = cross3(pi, a);
    let dtv = s(dt);
    let du: [V; 3] = std::array::from_fn(|c| {
        _mm512_mul_pd(_mm512_sub_pd(_mm512_sub_pd(u[c], wb[c]), wa[c]), dtv)
    });
    let hh: [V; 3] = std::array::from_fn(|c| _mm512_mul_pd(_mm512_sub_pd(pj[c], pi[c]), dtv));
    // The state is loaded only here, where it is rotated (fewer values live at once).
    let f = cayley3([sv(0), sv(1), sv(2)], t, sc);
    let qv = cayley3([sv(3), sv(4), sv(5)], t, sc);
    let rb = ld(p.rad);
    let area = _mm512_mul_pd(_mm512_mul_pd(s(std::f64::consts::PI), rb), rb);
    let ib = _mm512_mul_pd(_mm512_mul_pd(_mm512_mul_pd(s(0.25), area), rb), rb);
    let jb = _mm512_mul_pd(s(2.0), ib);
    let (kn, ks) = (ld(p.kn), ld(p.ks));
    let dl = _mm512_sub_pd(len, ld(p.l0));
    let dun = dot3(du, n);
    let fnn = dot3(n, f);
    let ksa = _mm512_mul_pd(ks, area);
    let kna = _mm512_mul_pd(_mm512_mul_pd(kn, area), dl);
    // F − n(n·F) − (Δu − n(n·Δu))·kₛA − n·kₙA·Δℓ
    let f: [V; 3] = std::array::from_fn(|c| {
        let inner = _mm512_fnmadd_pd(
            _mm512_fnmadd_pd(n[c], dun, du[c]),
            ksa,
            _mm512_fnmadd_pd(n[c], fnn, f[c]),
        );
        _mm512_fnmadd_pd(n[c], kna, inner)
    });
    let htn = dot3(hh, n);
    let ksj = _mm512_mul_pd(_mm512_mul_pd(ks, jb), htn);
    let kni = _mm512_mul_pd(kn, ib);
    // M − n·kₛJ(n·Δθ) − (Δθ − n(n·Δθ))·kₙI
    let qv: [V; 3] = std::array::from_fn(|c| {
        _mm512_sub_pd(
            qv[c],
            _mm512_fmadd_pd(
                n[c],
                ksj,
                _mm512_mul_pd(_mm512_fnmadd_pd(n[c], htn, hh[c]), kni),
            ),
        )
    });
    for c in 0..3 {
        _mm512_storeu_pd(sf.add(c * C + k), f[c]);
        _mm512_storeu_pd(sf.add((3 + c) * C + k), qv[c]);
    }
    let cc = cross3(n, f);
    let li = [
        neg(f[0]),
        neg(f[1]),
        neg(f[2]),
        neg(_mm512_fmadd_pd(cc[0], ai, qv[0])),
        neg(_mm512_fmadd_pd(cc[1], ai, qv[1])),
        neg(_mm512_fmadd_pd(cc[2], ai, qv[2])),
    ];
    let lj = [
        f[0],
        f[1],
        f[2],
        _mm512_fnmadd_pd(cc[0], aj, qv[0]),
        _mm512_fnmadd_pd(cc[1], aj, qv[1]),
        _mm512_fnmadd_pd(cc[2], aj, qv[2]),
    ];
    store_records(ti.add(6 * k), li);
    store_records(tj.add(6 * k), lj);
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
