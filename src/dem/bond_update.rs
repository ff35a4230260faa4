//! Phase 2 of the hand-written bond kernels, written once for both vector widths.
//!
//! [`super::bonds_avx512`] (eight lanes) and [`super::bonds_avx2`] (four) differ in
//! how they load a group's element data and store its end records; the update in
//! between is the same sequence of IEEE operations — those of the portable kernel's
//! phase 2 ([`super::bonds`]), in the same order, with the same fused multiply-adds —
//! so it is written here once, as a macro over the vector type and its intrinsics.
//! Each kernel module invokes it and supplies `Group` (the loaded data), `Inputs`
//! (the chunk's columns), `neg` (sign flip) and `store_records` (six rows → stride-6
//! records, rounded to single precision: [`super::bonds::EndLoad`]).

/// Defines `V`, `dot3`, `cross3`, `cayley3` and `update_group` for the vector type
/// `$v` with the given intrinsics (`set1`, `loadu`, `storeu`, `add`, `sub`, `mul`,
/// `div`, `sqrt`, `fmadd` = a·b + c, `fnmadd` = −a·b + c, `fmsub` = a·b − c).
macro_rules! bond_update {
    (
        $v:ty,
        set1: $set1:ident,
        loadu: $loadu:ident,
        storeu: $storeu:ident,
        add: $add:ident,
        sub: $sub:ident,
        mul: $mul:ident,
        div: $div:ident,
        sqrt: $sqrt:ident,
        fmadd: $fmadd:ident,
        fnmadd: $fnmadd:ident,
        fmsub: $fmsub:ident $(,)?
    ) => {
        type V = $v;

        #[inline(always)]
        unsafe fn dot3(a: [V; 3], b: [V; 3]) -> V {
            $fmadd(
                a[0],
                b[0],
                $fmadd(a[1], b[1], $mul(a[2], b[2])),
            )
        }

        #[inline(always)]
        unsafe fn cross3(a: [V; 3], b: [V; 3]) -> [V; 3] {
            [
                $fmsub(a[1], b[2], $mul(a[2], b[1])),
                $fmsub(a[2], b[0], $mul(a[0], b[2])),
                $fmsub(a[0], b[1], $mul(a[1], b[0])),
            ]
        }

        #[inline(always)]
        unsafe fn cayley3(x: [V; 3], t: [V; 3], sc: V) -> [V; 3] {
            let a = cross3(t, x);
            let b = cross3(t, a);
            std::array::from_fn(|c| $fmadd($add(a[c], b[c]), sc, x[c]))
        }

        /// Phase 2 for the group of bonds `k..k + LANES`: rotate and update the state, write
        /// the end loads.
        ///
        /// # Safety
        /// The CPU supports the invoking kernel's instruction set; `k + LANES ≤` every
        /// column's length and `≤ CHUNK`; `sf` holds `6·CHUNK` values, `ti`, `tj`
        /// `6·(k + LANES)`.
        #[inline(always)]
        #[allow(clippy::too_many_arguments)]
        unsafe fn update_group(
            p: &Inputs<'_>,
            k: usize,
            g: &Group,
            sf: *mut f64,
            ti: *mut f32,
            tj: *mut f32,
            h: f64,
            dt: f64,
        ) {
            const C: usize = par::CHUNK;
            let s = |x: f64| $set1(x);
            let ld = |a: &[f64]| $loadu(a.as_ptr().add(k));
            let d = [g.v[0], g.v[1], g.v[2]];
            let u = [g.v[3], g.v[4], g.v[5]];
            let pi = [g.v[6], g.v[7], g.v[8]];
            let pj = [g.v[9], g.v[10], g.v[11]];
            let (ri, rj) = (g.v[12], g.v[13]);
            let sv = |c: usize| $loadu(sf.add(c * C + k));
            let hv = s(h);
            let len2 = dot3(d, d);
            let len = $sqrt(len2);
            let r: [V; 3] = std::array::from_fn(|c| $fnmadd(u[c], hv, d[c]));
            let spin = $mul(
                s(0.5),
                dot3(std::array::from_fn(|c| $add(pi[c], pj[c])), r),
            );
            let e = cross3(d, u);
            let t: [V; 3] = std::array::from_fn(|c| $fmadd(r[c], spin, e[c]));
            let l4 = $mul(len2, len2);
            let pp = $fmadd(s(h * h), dot3(t, t), l4);
            let q = $div(s(1.0), $mul(len, pp));
            let inv = $mul(q, pp);
            let ht = $mul(hv, $mul(inv, inv));
            let t: [V; 3] = std::array::from_fn(|c| $mul(t[c], ht));
            let sc = $mul($mul(s(2.0), l4), $mul(len, q));
            let n: [V; 3] = std::array::from_fn(|c| $mul(d[c], inv));
            let m: [V; 3] = std::array::from_fn(|c| $mul(r[c], inv));
            let gap = $sub($sub(len, ri), rj);
            let ai = $fmadd(s(0.5), gap, ri);
            let aj = $fmadd(s(0.5), gap, rj);
            let a: [V; 3] = std::array::from_fn(|c| $mul(m[c], ai));
            let b: [V; 3] = std::array::from_fn(|c| $mul(m[c], aj));
            let wb = cross3(pj, b);
            let wa = cross3(pi, a);
            let dtv = s(dt);
            let du: [V; 3] = std::array::from_fn(|c| {
                $mul($sub($sub(u[c], wb[c]), wa[c]), dtv)
            });
            let hh: [V; 3] = std::array::from_fn(|c| $mul($sub(pj[c], pi[c]), dtv));
            // The state is loaded only here, where it is rotated (fewer values live at once).
            let f = cayley3([sv(0), sv(1), sv(2)], t, sc);
            let qv = cayley3([sv(3), sv(4), sv(5)], t, sc);
            let rb = ld(p.rad);
            let area = $mul($mul(s(std::f64::consts::PI), rb), rb);
            let ib = $mul($mul($mul(s(0.25), area), rb), rb);
            let jb = $mul(s(2.0), ib);
            let (kn, ks) = (ld(p.kn), ld(p.ks));
            let dl = $sub(len, ld(p.l0));
            let dun = dot3(du, n);
            let fnn = dot3(n, f);
            let ksa = $mul(ks, area);
            let kna = $mul($mul(kn, area), dl);
            // F − n(n·F) − (Δu − n(n·Δu))·kₛA − n·kₙA·Δℓ
            let f: [V; 3] = std::array::from_fn(|c| {
                let inner = $fnmadd(
                    $fnmadd(n[c], dun, du[c]),
                    ksa,
                    $fnmadd(n[c], fnn, f[c]),
                );
                $fnmadd(n[c], kna, inner)
            });
            let htn = dot3(hh, n);
            let ksj = $mul($mul(ks, jb), htn);
            let kni = $mul(kn, ib);
            // M − n·kₛJ(n·Δθ) − (Δθ − n(n·Δθ))·kₙI
            let qv: [V; 3] = std::array::from_fn(|c| {
                $sub(
                    qv[c],
                    $fmadd(
                        n[c],
                        ksj,
                        $mul($fnmadd(n[c], htn, hh[c]), kni),
                    ),
                )
            });
            for c in 0..3 {
                $storeu(sf.add(c * C + k), f[c]);
                $storeu(sf.add((3 + c) * C + k), qv[c]);
            }
            let cc = cross3(n, f);
            let li = [
                neg(f[0]),
                neg(f[1]),
                neg(f[2]),
                neg($fmadd(cc[0], ai, qv[0])),
                neg($fmadd(cc[1], ai, qv[1])),
                neg($fmadd(cc[2], ai, qv[2])),
            ];
            let lj = [
                f[0],
                f[1],
                f[2],
                $fnmadd(cc[0], aj, qv[0]),
                $fnmadd(cc[1], aj, qv[1]),
                $fnmadd(cc[2], aj, qv[2]),
            ];
            store_records(ti.add(6 * k), li);
            store_records(tj.add(6 * k), lj);
        }
    };
}
