//! The scalar-law bond kernel written for AVX2 + FMA, four bonds per group: load the
//! group's element data straight into registers (phase 1), then rotate and update its
//! bonds and write their end loads (phase 2), as the AVX-512 kernel
//! ([`super::bonds_avx512`]) does eight at a time. Against the portable code's two
//! phases through a buffer in L1, compiled for AVX2, it saves the buffer's 14 scalar
//! stores per bond and their reloads; with 16 vector registers it still spills (about
//! 140 stack accesses per group), and it is about 7 % faster (AMD EPYC, Zen 3).
//!
//! Every operation is the one the portable kernel performs ([`super::bonds`], phase 2),
//! in the same order, with the same fused multiply-adds: the result is bitwise the
//! same (tested).
//!
//! Phase 1 reads each element's `x`, `v`, `ω` as one 256-bit row `[a b c ·]` (the
//! fourth value belongs to the next element and is dropped) and transposes the four
//! rows of a group to components with four unpacks and three lane permutes. A group
//! that touches the last element, whose row would read past the array, loads its
//! values one by one.

#![cfg(target_arch = "x86_64")]

use std::arch::x86_64::*;

use super::bonds::KernelInputs as Inputs;
use super::par;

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

type V = __m256d;

#[inline(always)]
unsafe fn dot3(a: [V; 3], b: [V; 3]) -> V {
    _mm256_fmadd_pd(
        a[0],
        b[0],
        _mm256_fmadd_pd(a[1], b[1], _mm256_mul_pd(a[2], b[2])),
    )
}

#[inline(always)]
unsafe fn cross3(a: [V; 3], b: [V; 3]) -> [V; 3] {
    [
        _mm256_fmsub_pd(a[1], b[2], _mm256_mul_pd(a[2], b[1])),
        _mm256_fmsub_pd(a[2], b[0], _mm256_mul_pd(a[0], b[2])),
        _mm256_fmsub_pd(a[0], b[1], _mm256_mul_pd(a[1], b[0])),
    ]
}

#[inline(always)]
unsafe fn cayley3(x: [V; 3], t: [V; 3], sc: V) -> [V; 3] {
    let a = cross3(t, x);
    let b = cross3(t, a);
    std::array::from_fn(|c| _mm256_fmadd_pd(_mm256_add_pd(a[c], b[c]), sc, x[c]))
}

#[inline(always)]
unsafe fn neg(x: V) -> V {
    _mm256_xor_pd(x, _mm256_set1_pd(-0.0))
}

/// Rows `a..f` (lane l = bond l) → four stride-6 records `[a_l b_l c_l d_l e_l f_l]`,
/// stored at `out[0..24]`: 6 unpacks and 6 lane permutes.
#[inline(always)]
unsafe fn store_records(out: *mut f64, r: [V; 6]) {
    // [a0 b0 a2 b2], [a1 b1 a3 b3], and alike for (c, d) and (e, f).
    let (abl, abh) = (_mm256_unpacklo_pd(r[0], r[1]), _mm256_unpackhi_pd(r[0], r[1]));
    let (cdl, cdh) = (_mm256_unpacklo_pd(r[2], r[3]), _mm256_unpackhi_pd(r[2], r[3]));
    let (efl, efh) = (_mm256_unpacklo_pd(r[4], r[5]), _mm256_unpackhi_pd(r[4], r[5]));
    _mm256_storeu_pd(out, _mm256_permute2f128_pd::<0x20>(abl, cdl));
    _mm256_storeu_pd(out.add(4), _mm256_permute2f128_pd::<0x20>(efl, abh));
    _mm256_storeu_pd(out.add(8), _mm256_permute2f128_pd::<0x20>(cdh, efh));
    _mm256_storeu_pd(out.add(12), _mm256_permute2f128_pd::<0x31>(abl, cdl));
    _mm256_storeu_pd(out.add(16), _mm256_permute2f128_pd::<0x31>(efl, abh));
    _mm256_storeu_pd(out.add(20), _mm256_permute2f128_pd::<0x31>(cdh, efh));
}

/// Phase 2 for the group of bonds `k..k + 4`: rotate and update the state, write the
/// end loads (the operations of [`super::bonds_avx512`]'s, four lanes wide).
///
/// # Safety
/// The CPU supports AVX2 and FMA; `k + 4 ≤` every column's length and `≤ CHUNK`; `sf`
/// holds `6·CHUNK` values, `ti`, `tj` `6·(k + 4)`.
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
    let s = |x: f64| _mm256_set1_pd(x);
    let ld = |a: &[f64]| _mm256_loadu_pd(a.as_ptr().add(k));
    let d = [g.v[0], g.v[1], g.v[2]];
    let u = [g.v[3], g.v[4], g.v[5]];
    let pi = [g.v[6], g.v[7], g.v[8]];
    let pj = [g.v[9], g.v[10], g.v[11]];
    let (ri, rj) = (g.v[12], g.v[13]);
    let sv = |c: usize| _mm256_loadu_pd(sf.add(c * C + k));
    let hv = s(h);
    let len2 = dot3(d, d);
    let len = _mm256_sqrt_pd(len2);
    let r: [V; 3] = std::array::from_fn(|c| _mm256_fnmadd_pd(u[c], hv, d[c]));
    let spin = _mm256_mul_pd(
        s(0.5),
        dot3(std::array::from_fn(|c| _mm256_add_pd(pi[c], pj[c])), r),
    );
    let e = cross3(d, u);
    let t: [V; 3] = std::array::from_fn(|c| _mm256_fmadd_pd(r[c], spin, e[c]));
    let l4 = _mm256_mul_pd(len2, len2);
    let pp = _mm256_fmadd_pd(s(h * h), dot3(t, t), l4);
    let q = _mm256_div_pd(s(1.0), _mm256_mul_pd(len, pp));
    let inv = _mm256_mul_pd(q, pp);
    let ht = _mm256_mul_pd(hv, _mm256_mul_pd(inv, inv));
    let t: [V; 3] = std::array::from_fn(|c| _mm256_mul_pd(t[c], ht));
    let sc = _mm256_mul_pd(_mm256_mul_pd(s(2.0), l4), _mm256_mul_pd(len, q));
    let n: [V; 3] = std::array::from_fn(|c| _mm256_mul_pd(d[c], inv));
    let m: [V; 3] = std::array::from_fn(|c| _mm256_mul_pd(r[c], inv));
    let gap = _mm256_sub_pd(_mm256_sub_pd(len, ri), rj);
    let ai = _mm256_fmadd_pd(s(0.5), gap, ri);
    let aj = _mm256_fmadd_pd(s(0.5), gap, rj);
    let a: [V; 3] = std::array::from_fn(|c| _mm256_mul_pd(m[c], ai));
    let b: [V; 3] = std::array::from_fn(|c| _mm256_mul_pd(m[c], aj));
    let wb = cross3(pj, b);
    let wa = cross3(pi, a);
    let dtv = s(dt);
    let du: [V; 3] = std::array::from_fn(|c| {
        _mm256_mul_pd(_mm256_sub_pd(_mm256_sub_pd(u[c], wb[c]), wa[c]), dtv)
    });
    let hh: [V; 3] = std::array::from_fn(|c| _mm256_mul_pd(_mm256_sub_pd(pj[c], pi[c]), dtv));
    // The state is loaded only here, where it is rotated (fewer values live at once).
    let f = cayley3([sv(0), sv(1), sv(2)], t, sc);
    let qv = cayley3([sv(3), sv(4), sv(5)], t, sc);
    let rb = ld(p.rad);
    let area = _mm256_mul_pd(_mm256_mul_pd(s(std::f64::consts::PI), rb), rb);
    let ib = _mm256_mul_pd(_mm256_mul_pd(_mm256_mul_pd(s(0.25), area), rb), rb);
    let jb = _mm256_mul_pd(s(2.0), ib);
    let (kn, ks) = (ld(p.kn), ld(p.ks));
    let dl = _mm256_sub_pd(len, ld(p.l0));
    let dun = dot3(du, n);
    let fnn = dot3(n, f);
    let ksa = _mm256_mul_pd(ks, area);
    let kna = _mm256_mul_pd(_mm256_mul_pd(kn, area), dl);
    // F − n(n·F) − (Δu − n(n·Δu))·kₛA − n·kₙA·Δℓ
    let f: [V; 3] = std::array::from_fn(|c| {
        let inner = _mm256_fnmadd_pd(
            _mm256_fnmadd_pd(n[c], dun, du[c]),
            ksa,
            _mm256_fnmadd_pd(n[c], fnn, f[c]),
        );
        _mm256_fnmadd_pd(n[c], kna, inner)
    });
    let htn = dot3(hh, n);
    let ksj = _mm256_mul_pd(_mm256_mul_pd(ks, jb), htn);
    let kni = _mm256_mul_pd(kn, ib);
    // M − n·kₛJ(n·Δθ) − (Δθ − n(n·Δθ))·kₙI
    let qv: [V; 3] = std::array::from_fn(|c| {
        _mm256_sub_pd(
            qv[c],
            _mm256_fmadd_pd(
                n[c],
                ksj,
                _mm256_mul_pd(_mm256_fnmadd_pd(n[c], htn, hh[c]), kni),
            ),
        )
    });
    for c in 0..3 {
        _mm256_storeu_pd(sf.add(c * C + k), f[c]);
        _mm256_storeu_pd(sf.add((3 + c) * C + k), qv[c]);
    }
    let cc = cross3(n, f);
    let li = [
        neg(f[0]),
        neg(f[1]),
        neg(f[2]),
        neg(_mm256_fmadd_pd(cc[0], ai, qv[0])),
        neg(_mm256_fmadd_pd(cc[1], ai, qv[1])),
        neg(_mm256_fmadd_pd(cc[2], ai, qv[2])),
    ];
    let lj = [
        f[0],
        f[1],
        f[2],
        _mm256_fnmadd_pd(cc[0], aj, qv[0]),
        _mm256_fnmadd_pd(cc[1], aj, qv[1]),
        _mm256_fnmadd_pd(cc[2], aj, qv[2]),
    ];
    store_records(ti.add(6 * k), li);
    store_records(tj.add(6 * k), lj);
}

/// The whole groups of four bonds of a chunk; returns how many bonds it did (the rest
/// is left to the portable code).
///
/// # Safety
/// The CPU supports AVX2 and FMA; every index in `p.ci`, `p.cj` is below `p.r.len()`;
/// `x`, `v`, `w` hold three values per element; the columns hold at least `ci.len()`
/// values, `ci.len() ≤ CHUNK`; `sf` holds `6·CHUNK` values, `ti`, `tj` `6·ci.len()`.
#[target_feature(enable = "avx2,fma")]
pub(super) unsafe fn groups(p: &Inputs<'_>, sf: &mut [f64], ti: &mut [f64], tj: &mut [f64], h: f64, dt: f64) -> usize {
    let n = p.ci.len();
    assert!(
        n <= par::CHUNK && sf.len() >= 6 * par::CHUNK && ti.len() >= 6 * n && tj.len() >= 6 * n,
        "a chunk's state block and end-load records"
    );
    let full = n / 4;
    let (sfp, tip, tjp) = (sf.as_mut_ptr(), ti.as_mut_ptr(), tj.as_mut_ptr());
    for g in 0..full {
        let cur = load_group(p, 4 * g);
        update_group(p, 4 * g, &cur, sfp, tip, tjp, h, dt);
    }
    4 * full
}
