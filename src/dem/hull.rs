//! Envelope volumes of point clouds (seed §2.2.6.5): the gauge-section volume of a
//! tensile specimen, "the volume of a tight envelope built around the cylinder from
//! positions of element centers".
//!
//! Two envelopes of the centres `x_1 … x_n` are offered:
//!
//! * **convex hull** — [`convex_hull_volume`]: the volume of `conv{x_i}`, the smallest
//!   convex set holding every centre. With the hull's boundary triangulated into facets
//!   `(a, b, c)` ordered counter-clockwise seen from outside and any point `o` inside,
//!   `V = (1/6)·Σ (a − o)·[(b − o) × (c − o)]`.
//!
//!   The hull is built by quickhull. A tetrahedron on four extreme points starts it;
//!   every other point is kept in the *outside set* of one facet whose plane it lies
//!   strictly above, or dropped when it is above none. Then, while an outside set is not
//!   empty, its point `p` farthest from the facet's plane joins the hull: the facets `p`
//!   sees (lies strictly above) form a disc, which is removed; its boundary, the
//!   *horizon*, a closed loop of edges, is joined to `p` by new facets; and the outside
//!   points of the removed facets are handed to the first new facet they lie above, or
//!   dropped (they are inside). The points are first sorted along a Morton (Z-order)
//!   curve, so that neighbours in space are neighbours in memory. Expected
//!   `O(n log n)` time for clouds filling or covering a body (`O(n·h)` at worst, `h`
//!   hull vertices), memory `O(n)`.
//!
//!   Which side of a plane a point lies on is the sign of the orientation determinant
//!   `det[b − a, c − a, p − a]`. Each facet keeps its rounded plane and a bound on the
//!   rounding error of the plane test for any of the points; where the test falls
//!   within the bound, the determinant is evaluated in floating point with Shewchuk's
//!   `orient3d` error bound and, where that does not settle the sign either, exactly in
//!   floating-point expansion arithmetic. The combinatorial hull is therefore always
//!   consistent: duplicated points, points on a facet's plane or edge, and nearly flat
//!   configurations need no tolerance. The one tolerance is relative and only
//!   rejects degenerate input: an error is returned for fewer than 4 points, a
//!   non-finite coordinate, or points that all lie within `1e-12·D` of one line or one
//!   plane (`D` the diagonal of their bounding box), whose hull has no volume.
//!
//! * **layered envelope** — [`layered_envelope_volume`]: the extent `[lo, hi]` of the
//!   cloud along an axis is cut into `L` equal slabs of thickness `h = (hi − lo)/L`
//!   (slab `k` holds the points with `⌊L·(x − lo)/(hi − lo)⌋ = k`, the top face into the
//!   last slab), and `V ≈ Σ_k A_k·h`, `A_k` the area of the 2-D convex hull
//!   ([`convex_hull_area_2d`], Andrew's monotone chain, `O(m log m)`, shoelace area) of
//!   slab `k`'s points projected on the other two axes. `O(n log n)` in all.
//!
//!   It follows a concave profile along the axis — the neck of a specimen pulled past
//!   its maximum load — which the 3-D hull bridges over (the hull of a necked bar holds
//!   the straight envelope between its shoulders). Where the section changes along the
//!   axis, a slab's hull spans the widest section in it, a relative excess of about
//!   `h·|r′|/r` (section radius `r(z)`): choose `h` small compared with `r/|r′|`, and
//!   large enough that each slab holds enough points for its hull to approach the
//!   section. For a straight cylinder both envelopes underestimate
//!   slightly, because the point cloud does not reach the surface (element centres lie
//!   about one element radius inside it) and the hulls are polygons and polyhedra
//!   inscribed in the body.
//!
//! Both volumes are deterministic: no randomness, a fixed order of floating-point
//! operations, so the same input gives the same bits.

use nalgebra::Vector3;

use crate::error::{Error, Result};

/// Relative tolerance below which a point set counts as collinear or coplanar
/// (times the bounding-box diagonal).
const DEGENERATE_REL: f64 = 1e-12;

/// Volume of the 3-D convex hull of `points` (quickhull with exact orientation tests;
/// see the module documentation).
///
/// Duplicated points, points inside the hull and points on its facets are allowed.
/// Errors when there are fewer than 4 points, a coordinate is not finite, or all points
/// lie on one line or plane within `1e-12` times their bounding-box diagonal.
pub fn convex_hull_volume(points: &[Vector3<f64>]) -> Result<f64> {
    let n = points.len();
    if n < 4 {
        return Err(Error::invalid("convex hull", format!("{n} points given, at least 4 needed")));
    }
    if n >= u32::MAX as usize {
        return Err(Error::invalid("convex hull", format!("{n} points, at most {} allowed", u32::MAX - 1)));
    }
    if let Some(i) = points.iter().position(|p| !p.iter().all(|c| c.is_finite())) {
        return Err(Error::invalid("convex hull", format!("point {i} has a non-finite coordinate")));
    }
    let mut hull = Hull::start(points)?;
    hull.build()?;
    Ok(hull.volume())
}

/// Area of the 2-D convex hull of `points` (Andrew's monotone chain, shoelace area);
/// 0 for fewer than 3 points or collinear points. Coordinates should be finite.
pub fn convex_hull_area_2d(points: &[[f64; 2]]) -> f64 {
    if points.len() < 3 {
        return 0.0;
    }
    let mut p = points.to_vec();
    p.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    p.dedup();
    if p.len() < 3 {
        return 0.0;
    }
    let cross = |o: &[f64; 2], a: &[f64; 2], b: &[f64; 2]| {
        (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    };
    let mut h: Vec<[f64; 2]> = Vec::with_capacity(2 * p.len());
    for q in &p {
        while h.len() >= 2 && cross(&h[h.len() - 2], &h[h.len() - 1], q) <= 0.0 {
            h.pop();
        }
        h.push(*q);
    }
    let lower = h.len() + 1;
    for q in p.iter().rev().skip(1) {
        while h.len() >= lower && cross(&h[h.len() - 2], &h[h.len() - 1], q) <= 0.0 {
            h.pop();
        }
        h.push(*q);
    }
    h.pop(); // the first point, closing the loop
    if h.len() < 3 {
        return 0.0;
    }
    let area: f64 = (1..h.len() - 1).map(|i| cross(&h[0], &h[i], &h[i + 1])).sum();
    (0.5 * area).max(0.0)
}

/// Layered envelope volume of `points` along `axis` (0, 1, 2 = x, y, z) with `layers`
/// equal slabs between the smallest and largest coordinate: `Σ_k A_k·h`, `A_k` the
/// area of the 2-D convex hull of slab `k`'s points projected on the other two axes,
/// `h` the slab thickness (see the module documentation).
///
/// Errors when `axis > 2`, `layers == 0`, a coordinate is not finite, the cloud has no
/// extent along `axis`, or a slab holds fewer than 3 points (the slab is named).
pub fn layered_envelope_volume(points: &[Vector3<f64>], axis: usize, layers: usize) -> Result<f64> {
    const WHAT: &str = "layered envelope";
    if axis > 2 {
        return Err(Error::invalid(WHAT, format!("axis {axis}, must be 0, 1 or 2")));
    }
    if layers == 0 {
        return Err(Error::invalid(WHAT, "0 layers, at least 1 needed"));
    }
    let n = points.len();
    if layers.saturating_mul(3) > n {
        return Err(Error::invalid(
            WHAT,
            format!("{layers} slabs need at least 3 points each, {n} points given"),
        ));
    }
    if let Some(i) = points.iter().position(|p| !p.iter().all(|c| c.is_finite())) {
        return Err(Error::invalid(WHAT, format!("point {i} has a non-finite coordinate")));
    }
    let lo = points.iter().map(|p| p[axis]).fold(f64::INFINITY, f64::min);
    let hi = points.iter().map(|p| p[axis]).fold(f64::NEG_INFINITY, f64::max);
    let extent = hi - lo;
    if extent <= 0.0 {
        return Err(Error::invalid(WHAT, format!("the points have no extent along axis {axis}")));
    }
    let (u, w) = match axis {
        0 => (1, 2),
        1 => (0, 2),
        _ => (0, 1),
    };
    let scale = layers as f64 / extent;
    let mut slabs: Vec<Vec<[f64; 2]>> = vec![Vec::new(); layers];
    for p in points {
        let k = (((p[axis] - lo) * scale).floor() as usize).min(layers - 1);
        slabs[k].push([p[u], p[w]]);
    }
    let h = extent / layers as f64;
    let mut volume = 0.0;
    for (k, s) in slabs.iter().enumerate() {
        if s.len() < 3 {
            return Err(Error::invalid(
                WHAT,
                format!(
                    "slab {k} of {layers} ([{:.6e}, {:.6e}] along axis {axis}) holds {} points, \
                     at least 3 needed",
                    lo + k as f64 * h,
                    lo + (k + 1) as f64 * h,
                    s.len()
                ),
            ));
        }
        volume += convex_hull_area_2d(s) * h;
    }
    Ok(volume)
}

/// Marker for "no index".
const NONE: u32 = u32::MAX;

/// A triangular facet, counter-clockwise seen from outside.
#[derive(Debug, Clone)]
struct Facet {
    /// Vertex indices into the point array.
    v: [u32; 3],
    /// `adj[e]`: the facet across edge `v[e] → v[(e + 1) % 3]`.
    adj: [u32; 3],
    /// Plane `n·(x − c) = off` (`n = (b − a) × (c − a)` rounded, `c` the hull's centre)
    /// and the bound on the error of `n·(x − c) − off` against the exact orientation
    /// determinant, for any of the points.
    n: Vector3<f64>,
    off: f64,
    err: f64,
    /// Points strictly above this facet's plane, not yet on the hull.
    outside: Vec<u32>,
    /// The outside point farthest from the plane, and its orientation determinant
    /// (proportional to the distance).
    far: u32,
    far_det: f64,
    alive: bool,
}

impl Facet {
    /// Put `q` in the outside set, keeping track of the farthest point.
    fn push_outside(&mut self, q: u32, det: f64) {
        if self.outside.is_empty() || det > self.far_det {
            self.far = q;
            self.far_det = det;
        }
        self.outside.push(q);
    }
}

/// Quickhull state.
struct Hull {
    /// The points, sorted along a Morton (Z-order) curve for locality.
    x: Vec<Vector3<f64>>,
    /// The centre `c` of the bounding box, and `x − c` rounded.
    centre: Vector3<f64>,
    xc: Vec<Vector3<f64>>,
    /// `max |(x − c)_i|` over all points and axes.
    radius: f64,
    facets: Vec<Facet>,
    /// Per facet: `2·round` when found visible in that round, `2·round + 1` when found
    /// not visible.
    mark: Vec<u64>,
    /// Per point: the round in which it started a horizon edge, and that edge's index.
    slot_round: Vec<u64>,
    slot: Vec<u32>,
    /// A point inside the hull (centroid of the starting tetrahedron).
    inside: Vector3<f64>,
}

impl Hull {
    /// The starting tetrahedron and the outside sets of its facets.
    fn start(points: &[Vector3<f64>]) -> Result<Self> {
        let n = points.len();
        let (mut lo, mut hi) = (points[0], points[0]);
        for p in points {
            lo = lo.inf(p);
            hi = hi.sup(p);
        }
        let diag = (hi - lo).norm();
        if diag <= 0.0 {
            return Err(Error::invalid("convex hull", format!("all {n} points coincide")));
        }
        let x = morton_sorted(points, &lo, &hi);
        let mut ext = [0usize; 6];
        for (i, p) in x.iter().enumerate() {
            for a in 0..3 {
                if p[a] < x[ext[2 * a]][a] {
                    ext[2 * a] = i;
                }
                if p[a] > x[ext[2 * a + 1]][a] {
                    ext[2 * a + 1] = i;
                }
            }
        }
        let tol = DEGENERATE_REL * diag;
        // The two extreme points farthest apart.
        let (mut i0, mut i1, mut best) = (ext[0], ext[1], -1.0);
        for a in 0..6 {
            for b in a + 1..6 {
                let d = (x[ext[b]] - x[ext[a]]).norm_squared();
                if d > best {
                    (i0, i1, best) = (ext[a], ext[b], d);
                }
            }
        }
        let dir = (x[i1] - x[i0]) / best.sqrt();
        let (mut i2, mut best) = (0, -1.0);
        for (i, p) in x.iter().enumerate() {
            let d = (p - x[i0]).cross(&dir).norm();
            if d > best {
                (i2, best) = (i, d);
            }
        }
        if best <= tol {
            return Err(Error::invalid(
                "convex hull",
                format!("all {n} points lie on one line (within {tol:.3e}); the hull has no volume"),
            ));
        }
        let normal = (x[i1] - x[i0]).cross(&(x[i2] - x[i0])).normalize();
        let (mut i3, mut best) = (0, -1.0);
        for (i, p) in x.iter().enumerate() {
            let d = normal.dot(&(p - x[i0])).abs();
            if d > best {
                (i3, best) = (i, d);
            }
        }
        let s = orient(&x[i0], &x[i1], &x[i2], &x[i3]);
        if best <= tol || s == 0.0 {
            return Err(Error::invalid(
                "convex hull",
                format!("all {n} points lie in one plane (within {tol:.3e}); the hull has no volume"),
            ));
        }
        if s > 0.0 {
            std::mem::swap(&mut i1, &mut i2);
        }
        // Now the fourth point lies below the plane of the first three.
        let (a, b, c, d) = (i0 as u32, i1 as u32, i2 as u32, i3 as u32);
        let tri = [[a, b, c], [a, c, d], [a, d, b], [b, d, c]];
        let centre = (lo + hi) / 2.0;
        let xc: Vec<Vector3<f64>> = x.iter().map(|p| p - centre).collect();
        let radius = xc.iter().map(|p| p.amax()).fold(0.0, f64::max);
        let inside = (x[i0] + x[i1] + x[i2] + x[i3]) / 4.0;
        let mut hull = Hull {
            x,
            centre,
            xc,
            radius,
            facets: Vec::new(),
            mark: vec![0; 4],
            slot_round: vec![0; n],
            slot: vec![NONE; n],
            inside,
        };
        for v in tri {
            let f = hull.facet(v, [NONE; 3]);
            hull.facets.push(f);
        }
        for f in 0..4 {
            for e in 0..3 {
                let fs = &hull.facets;
                let (p, q) = (fs[f].v[e], fs[f].v[(e + 1) % 3]);
                let g = (0..4).find(|&g| g != f && fs[g].v.contains(&p) && fs[g].v.contains(&q));
                hull.facets[f].adj[e] = g.expect("tetrahedron facets share edges") as u32;
            }
        }
        for q in 0..n as u32 {
            if [a, b, c, d].contains(&q) {
                continue;
            }
            for f in 0..4 {
                let det = hull.above(f, q);
                if det > 0.0 {
                    hull.facets[f].push_outside(q, det);
                    break;
                }
            }
        }
        Ok(hull)
    }

    /// A facet on vertices `v` with its plane and error bound.
    ///
    /// With `u = b − a`, `w = c − a` rounded, `P_i` the sum of the absolute values of
    /// the two products in `n_i = (u × w)_i`, `ε = 2⁻⁵³` and `R = max |(x − c)_i|`:
    /// the rounded `n` is within `4ε·P_i` of the exact normal in each component, and
    /// `n·(x − c) − off` is within `ε·R·(8·ΣP_i + 10·Σ|n_i|)` of the exact determinant
    /// `det[b − a, c − a, x − a]` (first order in ε, barring underflow); the bound kept,
    /// `128ε·R·(ΣP_i + Σ|n_i|)`, is over 12 times that.
    fn facet(&self, v: [u32; 3], adj: [u32; 3]) -> Facet {
        let (a, b, c) = (&self.x[v[0] as usize], &self.x[v[1] as usize], &self.x[v[2] as usize]);
        let (u, w) = (b - a, c - a);
        let n = u.cross(&w);
        let p = (u.y * w.z).abs() + (u.z * w.y).abs() + (u.z * w.x).abs() + (u.x * w.z).abs()
            + (u.x * w.y).abs() + (u.y * w.x).abs();
        let err = 64.0 * f64::EPSILON * self.radius * (p + n.abs().sum());
        let off = n.dot(&(a - self.centre));
        Facet { v, adj, n, off, err, outside: Vec::new(), far: NONE, far_det: 0.0, alive: true }
    }

    /// Orientation determinant of point `q` against facet `f`, with an exact sign:
    /// positive when `q` is strictly above the facet's plane. The plane test decides
    /// when it is farther from 0 than its error bound, else [`orient`].
    #[inline]
    fn above(&self, f: usize, q: u32) -> f64 {
        let fa = &self.facets[f];
        let d = fa.n.dot(&self.xc[q as usize]) - fa.off;
        if d > fa.err || d < -fa.err {
            return d;
        }
        let v = &fa.v;
        orient(&self.x[v[0] as usize], &self.x[v[1] as usize], &self.x[v[2] as usize], &self.x[q as usize])
    }

    /// Add outside points until every outside set is empty.
    fn build(&mut self) -> Result<()> {
        let mut stack: Vec<u32> = (0..4).rev().filter(|&f| !self.facets[f as usize].outside.is_empty()).collect();
        let mut visible: Vec<u32> = Vec::new();
        let mut horizon: Vec<(u32, u8)> = Vec::new();
        let mut order: Vec<usize> = Vec::new();
        let mut orphans: Vec<u32> = Vec::new();
        let mut round: u64 = 0;
        while let Some(f) = stack.pop() {
            let f = f as usize;
            if !self.facets[f].alive || self.facets[f].outside.is_empty() {
                continue;
            }
            round += 1;
            let (vis, inv) = (2 * round, 2 * round + 1);
            let p = self.facets[f].far;

            // The facets p sees: a connected disc around f.
            visible.clear();
            horizon.clear();
            visible.push(f as u32);
            self.mark[f] = vis;
            let mut k = 0;
            while k < visible.len() {
                let g = visible[k] as usize;
                k += 1;
                for e in 0..3 {
                    let h = self.facets[g].adj[e] as usize;
                    if self.mark[h] == vis {
                        continue;
                    }
                    if self.mark[h] != inv {
                        if self.above(h, p) > 0.0 {
                            self.mark[h] = vis;
                            visible.push(h as u32);
                            continue;
                        }
                        self.mark[h] = inv;
                    }
                    horizon.push((g as u32, e as u8));
                }
            }

            // The horizon as one closed loop of edges a → b.
            let edge = |facets: &[Facet], (g, e): (u32, u8)| {
                let v = &facets[g as usize].v;
                (v[e as usize], v[(e as usize + 1) % 3])
            };
            for (j, &he) in horizon.iter().enumerate() {
                let (a, _) = edge(&self.facets, he);
                if self.slot_round[a as usize] == round {
                    return Err(inconsistent(p));
                }
                self.slot_round[a as usize] = round;
                self.slot[a as usize] = j as u32;
            }
            order.clear();
            let mut cur = 0usize;
            for step in 0..horizon.len() {
                if step > 0 && cur == 0 {
                    return Err(inconsistent(p));
                }
                order.push(cur);
                let (_, b) = edge(&self.facets, horizon[cur]);
                if self.slot_round[b as usize] != round {
                    return Err(inconsistent(p));
                }
                cur = self.slot[b as usize] as usize;
            }
            if cur != 0 || order.len() < 3 {
                return Err(inconsistent(p));
            }

            // Remove the visible facets, keep their outside points.
            orphans.clear();
            for &g in &visible {
                let g = g as usize;
                self.facets[g].alive = false;
                let out = std::mem::take(&mut self.facets[g].outside);
                orphans.extend(out.into_iter().filter(|&q| q != p));
            }

            // Cone the horizon to p.
            let base = self.facets.len();
            let m = order.len();
            for (j, &hi) in order.iter().enumerate() {
                let (g, e) = horizon[hi];
                let (a, b) = edge(&self.facets, (g, e));
                let opp = self.facets[g as usize].adj[e as usize] as usize;
                let id = (base + j) as u32;
                let next = (base + (j + 1) % m) as u32;
                let prev = (base + (j + m - 1) % m) as u32;
                let nf = self.facet([a, b, p], [opp as u32, next, prev]);
                self.facets.push(nf);
                let ov = self.facets[opp].v;
                let back = (0..3).find(|&t| ov[t] == b && ov[(t + 1) % 3] == a);
                match back {
                    Some(t) => self.facets[opp].adj[t] = id,
                    None => return Err(inconsistent(p)),
                }
            }
            self.mark.resize(self.facets.len(), 0);

            // Hand the orphans to the new facets; drop those inside.
            // Neighbouring orphans tend to fall on the same new facet: start each search
            // where the previous one succeeded.
            let mut start = 0;
            for &q in &orphans {
                for t in 0..m {
                    let j = base + (start + t) % m;
                    let det = self.above(j, q);
                    if det > 0.0 {
                        self.facets[j].push_outside(q, det);
                        start = j - base;
                        break;
                    }
                }
            }
            for j in (base..base + m).rev() {
                if !self.facets[j].outside.is_empty() {
                    stack.push(j as u32);
                }
            }
        }
        Ok(())
    }

    /// `(1/6)·Σ (a − o)·[(b − o) × (c − o)]` over the live facets, `o` inside.
    fn volume(&self) -> f64 {
        let o = self.inside;
        let mut six_v = 0.0;
        for f in self.facets.iter().filter(|f| f.alive) {
            let a = self.x[f.v[0] as usize] - o;
            let b = self.x[f.v[1] as usize] - o;
            let c = self.x[f.v[2] as usize] - o;
            six_v += a.dot(&b.cross(&c));
        }
        six_v / 6.0
    }
}

/// The points sorted by the Morton code of their cell in a 2²¹-cell grid over the
/// bounding box `[lo, hi]` (ties in input order): points close in space become close in
/// memory.
fn morton_sorted(x: &[Vector3<f64>], lo: &Vector3<f64>, hi: &Vector3<f64>) -> Vec<Vector3<f64>> {
    let cells = ((1u64 << 21) - 1) as f64;
    let scale = (hi - lo).map(|e| if e > 0.0 { cells / e } else { 0.0 });
    let mut key: Vec<(u64, u32)> = x
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let c = (p - lo).component_mul(&scale).map(|t| t.clamp(0.0, cells) as u64);
            (super::neighbor::morton3(c.x, c.y, c.z), i as u32)
        })
        .collect();
    key.sort_unstable();
    key.iter().map(|&(_, i)| x[i as usize]).collect()
}

/// The horizon of a new vertex is not one simple loop (cannot happen with exact
/// orientation tests; reported rather than trusted).
fn inconsistent(p: u32) -> Error {
    Error::numerical("convex hull", format!("the horizon of hull vertex {p} (Morton order) is not a simple loop"))
}

/// Shewchuk's static error bound of the orientation determinant: `(7 + 56ε)·ε`,
/// `ε = 2⁻⁵³`, times the permanent of the difference matrix.
const ORIENT_BOUND: f64 = (7.0 + 56.0 * (f64::EPSILON / 2.0)) * (f64::EPSILON / 2.0);

/// `det[b − a, c − a, p − a]` = `(b − a) × (c − a) · (p − a)`, with an exact sign:
/// positive when `p` lies above the plane of `a, b, c` (counter-clockwise seen from
/// above). The floating-point value is returned when its error bound settles the sign,
/// otherwise `±f64::MIN_POSITIVE` or 0 from exact arithmetic.
#[inline]
fn orient(a: &Vector3<f64>, b: &Vector3<f64>, c: &Vector3<f64>, p: &Vector3<f64>) -> f64 {
    let (ux, uy, uz) = (b.x - a.x, b.y - a.y, b.z - a.z);
    let (vx, vy, vz) = (c.x - a.x, c.y - a.y, c.z - a.z);
    let (wx, wy, wz) = (p.x - a.x, p.y - a.y, p.z - a.z);
    let (m1a, m1b) = (vy * wz, vz * wy);
    let (m2a, m2b) = (vz * wx, vx * wz);
    let (m3a, m3b) = (vx * wy, vy * wx);
    let det = ux * (m1a - m1b) + uy * (m2a - m2b) + uz * (m3a - m3b);
    let perm = ux.abs() * (m1a.abs() + m1b.abs())
        + uy.abs() * (m2a.abs() + m2b.abs())
        + uz.abs() * (m3a.abs() + m3b.abs());
    let bound = ORIENT_BOUND * perm;
    if det > bound || -det > bound {
        return det;
    }
    exact::orient_sign(a, b, c, p) as f64 * f64::MIN_POSITIVE
}

/// Exact arithmetic on floating-point expansions (Shewchuk 1997): a number is a sum of
/// non-overlapping `f64` components in increasing magnitude, zero components removed;
/// its sign is the sign of the last component.
mod exact {
    use nalgebra::Vector3;

    #[inline]
    fn two_sum(a: f64, b: f64) -> (f64, f64) {
        let x = a + b;
        let bv = x - a;
        let av = x - bv;
        (x, (a - av) + (b - bv))
    }

    #[inline]
    fn two_prod(a: f64, b: f64) -> (f64, f64) {
        let x = a * b;
        (x, a.mul_add(b, -x))
    }

    /// `a − b` exactly.
    fn diff(a: f64, b: f64) -> Vec<f64> {
        let (x, y) = two_sum(a, -b);
        [y, x].into_iter().filter(|&c| c != 0.0).collect()
    }

    /// `e + b` (Grow-Expansion).
    fn grow(e: &[f64], b: f64) -> Vec<f64> {
        let mut out = Vec::with_capacity(e.len() + 1);
        let mut q = b;
        for &c in e {
            let (s, h) = two_sum(q, c);
            if h != 0.0 {
                out.push(h);
            }
            q = s;
        }
        if q != 0.0 {
            out.push(q);
        }
        out
    }

    /// `e + f` (Expansion-Sum).
    fn sum(e: &[f64], f: &[f64]) -> Vec<f64> {
        let mut h = e.to_vec();
        for &c in f {
            h = grow(&h, c);
        }
        h
    }

    /// `e·b` (Scale-Expansion).
    fn scale(e: &[f64], b: f64) -> Vec<f64> {
        let mut out = Vec::with_capacity(2 * e.len());
        let Some((&e0, rest)) = e.split_first() else { return out };
        let (mut q, h) = two_prod(e0, b);
        if h != 0.0 {
            out.push(h);
        }
        for &c in rest {
            let (t1, t0) = two_prod(c, b);
            let (s, h) = two_sum(q, t0);
            if h != 0.0 {
                out.push(h);
            }
            let (s2, h2) = two_sum(t1, s);
            if h2 != 0.0 {
                out.push(h2);
            }
            q = s2;
        }
        if q != 0.0 {
            out.push(q);
        }
        out
    }

    /// `e·f`.
    fn mul(e: &[f64], f: &[f64]) -> Vec<f64> {
        let mut acc = Vec::new();
        for &c in f {
            acc = sum(&acc, &scale(e, c));
        }
        acc
    }

    fn neg(e: &[f64]) -> Vec<f64> {
        e.iter().map(|c| -c).collect()
    }

    /// `e·f − g·h`.
    fn cross_term(e: &[f64], f: &[f64], g: &[f64], h: &[f64]) -> Vec<f64> {
        sum(&mul(e, f), &neg(&mul(g, h)))
    }

    /// Exact sign of `det[b − a, c − a, p − a]`: −1, 0 or 1.
    pub(super) fn orient_sign(a: &Vector3<f64>, b: &Vector3<f64>, c: &Vector3<f64>, p: &Vector3<f64>) -> i8 {
        let u: Vec<Vec<f64>> = (0..3).map(|i| diff(b[i], a[i])).collect();
        let v: Vec<Vec<f64>> = (0..3).map(|i| diff(c[i], a[i])).collect();
        let w: Vec<Vec<f64>> = (0..3).map(|i| diff(p[i], a[i])).collect();
        let m1 = cross_term(&v[1], &w[2], &v[2], &w[1]);
        let m2 = cross_term(&v[2], &w[0], &v[0], &w[2]);
        let m3 = cross_term(&v[0], &w[1], &v[1], &w[0]);
        let det = sum(&sum(&mul(&u[0], &m1), &mul(&u[1], &m2)), &mul(&u[2], &m3));
        match det.last() {
            Some(&c) if c > 0.0 => 1,
            Some(&c) if c < 0.0 => -1,
            _ => 0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation3;
    use rand::{Rng, SeedableRng};
    use std::f64::consts::PI;

    fn rng(seed: u64) -> rand_chacha::ChaCha8Rng {
        rand_chacha::ChaCha8Rng::seed_from_u64(seed)
    }

    fn rel(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs()
    }

    /// Uniform points inside the ball of radius `r` (rejection from the cube).
    fn ball(n: usize, r: f64, seed: u64) -> Vec<Vector3<f64>> {
        let mut g = rng(seed);
        let mut x = Vec::with_capacity(n);
        while x.len() < n {
            let p = Vector3::new(g.gen_range(-1.0..1.0), g.gen_range(-1.0..1.0), g.gen_range(-1.0..1.0));
            if p.norm_squared() <= 1.0 {
                x.push(p * r);
            }
        }
        x
    }

    /// Uniform points on the surface (side and end discs) of the cylinder of radius `r`,
    /// `0 ≤ z ≤ len`.
    fn cylinder_surface(n: usize, r: f64, len: f64, seed: u64) -> Vec<Vector3<f64>> {
        let mut g = rng(seed);
        let side = 2.0 * PI * r * len;
        let ends = 2.0 * PI * r * r;
        (0..n)
            .map(|_| {
                let t = g.gen_range(0.0..2.0 * PI);
                if g.gen_range(0.0..side + ends) < side {
                    Vector3::new(r * t.cos(), r * t.sin(), g.gen_range(0.0..=len))
                } else {
                    let s = r * g.gen_range(0.0f64..1.0).sqrt();
                    let z = if g.gen_bool(0.5) { 0.0 } else { len };
                    Vector3::new(s * t.cos(), s * t.sin(), z)
                }
            })
            .collect()
    }

    #[test]
    fn exact_orientation_matches_integer_arithmetic() {
        // Coordinates up to 2³⁸: products exceed 2⁵³, the determinant fits in i128.
        let mut g = rng(11);
        let big = 1i64 << 38;
        for trial in 0..3000 {
            let pts: Vec<[i64; 3]> = (0..3)
                .map(|_| [g.gen_range(-big..big), g.gen_range(-big..big), g.gen_range(-big..big)])
                .collect();
            let mut p = [g.gen_range(-big..big), g.gen_range(-big..big), g.gen_range(-big..big)];
            if trial % 3 != 0 {
                // p exactly on the plane (an integer combination), or nudged off it by 1.
                let (s, t) = (g.gen_range(-3i64..4), g.gen_range(-3i64..4));
                for i in 0..3 {
                    p[i] = pts[0][i] + s * (pts[1][i] - pts[0][i]) + t * (pts[2][i] - pts[0][i]);
                }
                if trial % 3 == 2 {
                    p[g.gen_range(0..3)] += if g.gen_bool(0.5) { 1 } else { -1 };
                }
            }
            let d = |q: [i64; 3]| [(q[0] - pts[0][0]) as i128, (q[1] - pts[0][1]) as i128, (q[2] - pts[0][2]) as i128];
            let (u, v, w) = (d(pts[1]), d(pts[2]), d(p));
            let det = u[0] * (v[1] * w[2] - v[2] * w[1]) + u[1] * (v[2] * w[0] - v[0] * w[2])
                + u[2] * (v[0] * w[1] - v[1] * w[0]);
            let f = |q: [i64; 3]| Vector3::new(q[0] as f64, q[1] as f64, q[2] as f64);
            let s = exact::orient_sign(&f(pts[0]), &f(pts[1]), &f(pts[2]), &f(p));
            assert_eq!(s as i128, det.signum(), "trial {trial}");
            let o = orient(&f(pts[0]), &f(pts[1]), &f(pts[2]), &f(p));
            assert_eq!(o.partial_cmp(&0.0).unwrap() as i8 as i128, det.signum(), "trial {trial}");
        }
    }

    #[test]
    fn exact_orientation_of_nearly_coplanar_points() {
        // A point on the plane z = 0.5·x far from the origin, and the same point moved
        // off it by one ulp of z, up and down.
        let a = Vector3::new(1e8, 0.0, 0.5e8);
        let b = Vector3::new(1e8 + 1.0, 1.0, 0.5e8 + 0.5);
        let c = Vector3::new(1e8 + 2.0, -3.0, 0.5e8 + 1.0);
        let on = Vector3::new(1e8 + 0.25, 7.0, 0.5e8 + 0.125);
        assert_eq!(orient(&a, &b, &c, &on), 0.0);
        let up = Vector3::new(on.x, on.y, f64::from_bits(on.z.to_bits() + 1));
        let down = Vector3::new(on.x, on.y, f64::from_bits(on.z.to_bits() - 1));
        let s_up = orient(&a, &b, &c, &up);
        let s_down = orient(&a, &b, &c, &down);
        assert!(s_up != 0.0 && s_down != 0.0 && s_up.signum() == -s_down.signum());
        // (b − a) × (c − a) has z component 1·(−3) − 1·2 = −5 < 0: raising p lowers det.
        assert!(s_up < 0.0);

        // Determinant ±1 among terms of order 2¹¹⁶, beyond the floating-point filter:
        // u = (F₅₅, F₅₄, e), v = (F₅₆, F₅₅, g) (Fibonacci numbers, F₅₅² − F₅₄F₅₆ = 1),
        // p = a + 3u − 2v ± (0, 0, 1), so det[u, v, p − a] = ±1.
        let (f54, f55, f56) = (86_267_571_272i64, 139_583_862_445i64, 225_851_433_717i64);
        assert_eq!(f55 as i128 * f55 as i128 - f54 as i128 * f56 as i128, 1);
        let a = [123_456_789_012i64, -98_765_432_109, 55_555_555_555];
        let u = [f55, f54, 137_438_953_471];
        let v = [f56, f55, -201_326_592_013];
        let f = |q: [i64; 3]| Vector3::new(q[0] as f64, q[1] as f64, q[2] as f64);
        let b = [a[0] + u[0], a[1] + u[1], a[2] + u[2]];
        let c = [a[0] + v[0], a[1] + v[1], a[2] + v[2]];
        for dz in [-1i64, 0, 1] {
            let p = [a[0] + 3 * u[0] - 2 * v[0], a[1] + 3 * u[1] - 2 * v[1], a[2] + 3 * u[2] - 2 * v[2] + dz];
            let o = orient(&f(a), &f(b), &f(c), &f(p));
            assert_eq!(o.partial_cmp(&0.0).unwrap() as i64, dz, "dz = {dz}: {o}");
        }
    }

    #[test]
    fn plane_test_agrees_with_exact_orientation() {
        // A cloud far from the origin; for each facet, points on its plane rounded to
        // floating point, the same moved by one ulp, and the other points.
        let x: Vec<_> = ball(400, 1.0, 31).iter().map(|p| p + Vector3::new(1e3, -2e3, 5e2)).collect();
        let mut hull = Hull::start(&x).unwrap();
        hull.build().unwrap();
        let mut g = rng(32);
        let mut undecided = 0;
        for f in (0..hull.facets.len()).filter(|&f| hull.facets[f].alive).take(200) {
            let [a, b, c] = hull.facets[f].v.map(|i| hull.x[i as usize]);
            for k in 0..40 {
                let (s, t): (f64, f64) = (g.gen_range(-1.0..2.0), g.gen_range(-1.0..2.0));
                let mut p = a + (b - a) * s + (c - a) * t;
                if k % 2 == 1 {
                    let i = g.gen_range(0..3);
                    p[i] = f64::from_bits(p[i].to_bits() + 1);
                }
                // Append p to the hull's points so that `above` can see it.
                hull.x.push(p);
                hull.xc.push(p - hull.centre);
                let q = (hull.x.len() - 1) as u32;
                let fa = &hull.facets[f];
                let d = fa.n.dot(&hull.xc[q as usize]) - fa.off;
                if d.abs() <= fa.err {
                    undecided += 1;
                }
                let got = hull.above(f, q).partial_cmp(&0.0).unwrap() as i8;
                assert_eq!(got, exact::orient_sign(&a, &b, &c, &p), "facet {f}, point {p:?}");
                hull.x.pop();
                hull.xc.pop();
            }
            for p in x.iter().step_by(7) {
                let q = hull.x.iter().position(|y| y == p).unwrap() as u32;
                let got = hull.above(f, q).partial_cmp(&0.0).unwrap() as i8;
                assert_eq!(got, exact::orient_sign(&a, &b, &c, p));
            }
        }
        // Most near-plane points are beyond the plane test and go to the exact path.
        assert!(undecided > 1000, "{undecided}");
    }

    #[test]
    fn unit_cube_with_interior_face_and_duplicate_points() {
        let mut x = Vec::new();
        for i in 0..8 {
            x.push(Vector3::new((i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64));
        }
        let mut g = rng(1);
        for _ in 0..500 {
            x.push(Vector3::new(g.gen(), g.gen(), g.gen()));
        }
        // Points on the faces and edges (exactly coplanar with hull facets), duplicates.
        for _ in 0..300 {
            let mut p = Vector3::new(g.gen(), g.gen(), g.gen());
            p[g.gen_range(0..3)] = if g.gen_bool(0.5) { 0.0 } else { 1.0 };
            if g.gen_bool(0.3) {
                p[g.gen_range(0..3)] = 1.0;
            }
            x.push(p);
        }
        let copy = x.clone();
        x.extend(copy);
        let v = convex_hull_volume(&x).unwrap();
        assert!((v - 1.0).abs() < 1e-12, "cube volume {v}");
    }

    #[test]
    fn lattice_cube_exact_and_rotated() {
        // 11³ lattice: many exactly coplanar and collinear points on the hull.
        let mut x = Vec::new();
        for i in 0..11 {
            for j in 0..11 {
                for k in 0..11 {
                    x.push(Vector3::new(i as f64 * 0.2, j as f64 * 0.2, k as f64 * 0.2));
                }
            }
        }
        let v = convex_hull_volume(&x).unwrap();
        assert!((v - 8.0).abs() < 8.0 * 1e-12, "lattice volume {v}");
        // Rotated, the coplanar points are coplanar only up to rounding.
        let r = Rotation3::from_euler_angles(0.3, -1.1, 2.4);
        let y: Vec<_> = x.iter().map(|p| r * p).collect();
        let v = convex_hull_volume(&y).unwrap();
        assert!((v - 8.0).abs() < 8.0 * 1e-12, "rotated lattice volume {v}");
    }

    #[test]
    fn regular_tetrahedron() {
        // Edge 2√2: V = a³/(6√2) = 8/3.
        let mut x = vec![
            Vector3::new(1.0, 1.0, 1.0),
            Vector3::new(1.0, -1.0, -1.0),
            Vector3::new(-1.0, 1.0, -1.0),
            Vector3::new(-1.0, -1.0, 1.0),
        ];
        let v = convex_hull_volume(&x).unwrap();
        assert!(rel(v, 8.0 / 3.0) < 1e-12, "{v}");
        // Interior points (convex combinations) and edge midpoints change nothing.
        let mut g = rng(2);
        for _ in 0..200 {
            let w: [f64; 4] = [g.gen(), g.gen(), g.gen(), g.gen()];
            let s: f64 = w.iter().sum();
            let p = (0..4).fold(Vector3::zeros(), |acc, i| acc + x[i] * (w[i] / s));
            x.push(p);
        }
        for i in 0..4 {
            for j in i + 1..4 {
                x.push((x[i] + x[j]) / 2.0);
            }
        }
        let v = convex_hull_volume(&x).unwrap();
        assert!(rel(v, 8.0 / 3.0) < 1e-12, "{v}");
    }

    /// The number of vertices of the hull of `x`.
    fn hull_vertices(x: &[Vector3<f64>]) -> usize {
        let mut hull = Hull::start(x).unwrap();
        hull.build().unwrap();
        let live = hull.facets.iter().filter(|f| f.alive);
        live.flat_map(|f| f.v).collect::<std::collections::BTreeSet<u32>>().len()
    }

    /// Build the hull of `x`, check it (closed, consistently oriented, every point on
    /// or below every facet) and return its number of vertices.
    fn checked_hull(x: &[Vector3<f64>]) -> usize {
        let mut hull = Hull::start(x).unwrap();
        hull.build().unwrap();
        let live: Vec<usize> = (0..hull.facets.len()).filter(|&f| hull.facets[f].alive).collect();
        let mut verts = std::collections::BTreeSet::new();
        for &f in &live {
            let fa = &hull.facets[f];
            assert!(fa.outside.is_empty());
            for e in 0..3 {
                verts.insert(fa.v[e]);
                let g = &hull.facets[fa.adj[e] as usize];
                assert!(g.alive, "facet {f} borders a removed facet");
                let (a, b) = (fa.v[e], fa.v[(e + 1) % 3]);
                assert!((0..3).any(|t| g.v[t] == b && g.v[(t + 1) % 3] == a), "edge {a}-{b} unmatched");
            }
            let [a, b, c] = fa.v.map(|i| hull.x[i as usize]);
            for (q, p) in x.iter().enumerate() {
                assert!(orient(&a, &b, &c, p) <= 0.0, "point {q} above facet {f}");
            }
        }
        // Euler: a closed triangulated sphere has F = 2V − 4.
        assert_eq!(live.len(), 2 * verts.len() - 4);
        verts.len()
    }

    #[test]
    fn hull_is_closed_convex_and_holds_every_point() {
        checked_hull(&ball(1500, 1.0, 21));
        checked_hull(&cylinder_surface(1500, 1.0, 4.0, 22));
        let mut g = rng(23);
        // Rounded grid points: many duplicates and near-coplanar sets.
        let x: Vec<_> = (0..1500)
            .map(|_| Vector3::new(g.gen_range(0..6) as f64, g.gen_range(0..6) as f64, g.gen_range(0..6) as f64) * 0.1)
            .collect();
        checked_hull(&x);
        // Grid points on the surface of a cube: large exactly coplanar sets.
        let x: Vec<_> = (0..1200)
            .map(|_| {
                let mut p = Vector3::new(g.gen_range(0..9) as f64, g.gen_range(0..9) as f64, g.gen_range(0..9) as f64);
                p[g.gen_range(0..3)] = if g.gen_bool(0.5) { 0.0 } else { 8.0 };
                p
            })
            .collect();
        checked_hull(&x);
        assert!((convex_hull_volume(&x).unwrap() - 512.0).abs() < 1e-9);
        // A circle and two apexes: one long horizon; cocircular points.
        let mut x: Vec<_> = (0..800)
            .map(|k| {
                let t = k as f64 * 2.0 * PI / 800.0;
                Vector3::new(t.cos(), t.sin(), 0.0)
            })
            .collect();
        x.push(Vector3::new(0.0, 0.0, 1.0));
        x.push(Vector3::new(0.1, 0.0, -1.0));
        checked_hull(&x);
        // Far from the origin and thin: 1 × 1 × 10⁻⁹ at 10⁶.
        let x: Vec<_> = (0..1000)
            .map(|_| Vector3::new(1e6 + g.gen::<f64>(), 1e6 + g.gen::<f64>(), 1e6 + 1e-9 * g.gen::<f64>()))
            .collect();
        checked_hull(&x);
    }

    #[test]
    fn random_ball_hull_below_sphere_volume_by_efron() {
        // n uniform points in a ball: the hull misses a fraction δ ∝ n^(−1/2) of the
        // ball, and by Efron's identity E[δ] = E[N_(n+1)]/(n+1), N the number of hull
        // vertices (the chance that a new point falls outside the hull). For n = 5000,
        // δ ≈ 6 %. Mean over 8 seeds of δ against the mean of N/n.
        let ball_v = 4.0 / 3.0 * PI;
        let n = 5000;
        let (mut delta, mut frac) = (0.0, 0.0);
        for seed in 0..8 {
            let x = ball(n, 1.0, 100 + seed);
            let v = convex_hull_volume(&x).unwrap();
            assert!(v < ball_v, "{v} ≥ {ball_v}");
            assert!(rel(v, ball_v) < 0.08, "{v} vs {ball_v}");
            delta += (1.0 - v / ball_v) / 8.0;
            frac += hull_vertices(&x) as f64 / n as f64 / 8.0;
        }
        assert!((delta - frac).abs() < 0.1 * frac, "missed fraction {delta}, N/n {frac}");
    }

    #[test]
    fn points_on_a_sphere_all_on_the_hull() {
        let mut g = rng(5);
        let x: Vec<_> = (0..3000)
            .map(|_| {
                let z: f64 = g.gen_range(-1.0..1.0);
                let t: f64 = g.gen_range(0.0..2.0 * PI);
                let s = (1.0 - z * z).sqrt();
                Vector3::new(s * t.cos(), s * t.sin(), z)
            })
            .collect();
        let v = convex_hull_volume(&x).unwrap();
        let exact = 4.0 / 3.0 * PI;
        assert!(v < exact && rel(v, exact) < 0.01, "{v} vs {exact}");
    }

    #[test]
    fn cylinder_surface_hull_and_layers() {
        let x = cylinder_surface(4000, 1.0, 4.0, 3);
        let exact = 4.0 * PI;
        let v = convex_hull_volume(&x).unwrap();
        assert!(v < exact && rel(v, exact) < 0.02, "hull {v} vs {exact}");
        let l = layered_envelope_volume(&x, 2, 10).unwrap();
        assert!(l < exact && rel(l, exact) < 0.03, "layers {l} vs {exact}");
        // The same cylinder along x.
        let y: Vec<_> = x.iter().map(|p| Vector3::new(p.z, p.x, p.y)).collect();
        let ly = layered_envelope_volume(&y, 0, 10).unwrap();
        assert!(rel(ly, l) < 1e-12, "{ly} vs {l}");
    }

    #[test]
    fn hourglass_layers_follow_the_waist() {
        // Lateral surface of r(z) = 1 + 0.25·|z − 2|, 0 ≤ z ≤ 4 (waist radius 1 at
        // z = 2, radius 1.5 at the ends), area-weighted: 8000 points.
        let r = |z: f64| 1.0 + 0.25 * (z - 2.0).abs();
        let mut g = rng(12);
        let mut x = Vec::new();
        while x.len() < 8000 {
            let z: f64 = g.gen_range(0.0..=4.0);
            if g.gen_range(0.0..1.5) > r(z) {
                continue;
            }
            let t: f64 = g.gen_range(0.0..2.0 * PI);
            x.push(Vector3::new(r(z) * t.cos(), r(z) * t.sin(), z));
        }
        // V = 2π∫₀² (1 + t/4)² dt = 2π(2 + 1 + 1/6) = 19π/3; its hull is the cylinder
        // of the end radius, 9π.
        let exact = 19.0 * PI / 3.0;
        let hull_exact = 9.0 * PI;
        let h = convex_hull_volume(&x).unwrap();
        assert!(h < hull_exact && rel(h, hull_exact) < 0.03, "hull {h} vs {hull_exact}");
        let l = layered_envelope_volume(&x, 2, 40).unwrap();
        assert!(l < 0.9 * h, "layers {l}, hull {h}");
        assert!(rel(l, exact) < 0.03, "layers {l} vs {exact}");
        // Each slab's hull lies inside the disc of the slab's widest section:
        // Σ π·r_max²·h is an upper bound (+2.0 % above the exact volume here).
        let (lo, hi) = x.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p.z), b.max(p.z)));
        let dz = (hi - lo) / 40.0;
        let bound: f64 = (0..40)
            .map(|k| {
                let (z0, z1) = (lo + k as f64 * dz, lo + (k + 1) as f64 * dz);
                PI * r(z0).max(r(z1)).powi(2) * dz
            })
            .sum();
        assert!(l <= bound * (1.0 + 1e-12), "layers {l} above {bound}");
    }

    #[test]
    fn invariant_under_rotation_and_translation() {
        let x = ball(3000, 1.0, 9);
        let v = convex_hull_volume(&x).unwrap();
        let r = Rotation3::from_euler_angles(0.7, -0.2, 1.9);
        let t = Vector3::new(3.0, -7.0, 11.0);
        let y: Vec<_> = x.iter().map(|p| r * p + t).collect();
        let w = convex_hull_volume(&y).unwrap();
        assert!(rel(w, v) < 1e-9, "{w} vs {v}");
        // Scaled by 10⁻³ (metres → millimetre-sized specimen): volume × 10⁻⁹.
        let z: Vec<_> = x.iter().map(|p| p * 1e-3).collect();
        let s = convex_hull_volume(&z).unwrap();
        assert!(rel(s, v * 1e-9) < 1e-9, "{s} vs {}", v * 1e-9);
    }

    #[test]
    fn deterministic() {
        let x = ball(2000, 1.0, 4);
        let a = convex_hull_volume(&x).unwrap();
        let b = convex_hull_volume(&x).unwrap();
        assert_eq!(a.to_bits(), b.to_bits());
    }

    #[test]
    fn degenerate_input_is_an_error() {
        let p = Vector3::new(0.3, -1.0, 2.0);
        // Too few points.
        assert!(convex_hull_volume(&[p, p * 2.0, p * 3.0]).is_err());
        // All duplicates of one point.
        assert!(convex_hull_volume(&vec![p; 50]).is_err());
        // Duplicates of three points (a triangle).
        let tri = [Vector3::new(0.0, 0.0, 0.0), Vector3::new(1.0, 0.0, 0.0), Vector3::new(0.0, 1.0, 0.0)];
        let x: Vec<_> = (0..30).map(|i| tri[i % 3]).collect();
        assert!(convex_hull_volume(&x).is_err());
        // Collinear.
        let x: Vec<_> = (0..30).map(|i| p * i as f64).collect();
        assert!(convex_hull_volume(&x).is_err());
        // Coplanar: all z = 0.
        let mut g = rng(8);
        let x: Vec<_> = (0..1000).map(|_| Vector3::new(g.gen(), g.gen(), 0.0)).collect();
        assert!(convex_hull_volume(&x).is_err());
        // Non-finite.
        let mut x = ball(10, 1.0, 1);
        x[4].y = f64::NAN;
        assert!(convex_hull_volume(&x).is_err());
    }

    #[test]
    fn area_2d() {
        let mut g = rng(6);
        let mut sq: Vec<[f64; 2]> = vec![[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [0.0, 1.0]];
        for _ in 0..200 {
            sq.push([g.gen_range(0.0..2.0), g.gen_range(0.0..1.0)]);
            sq.push([g.gen_range(0.0..2.0), 1.0]); // on an edge
        }
        sq.extend(sq.clone());
        assert!((convex_hull_area_2d(&sq) - 2.0).abs() < 1e-14);
        // Regular 12-gon of circumradius 1: (n/2)·sin(2π/n) = 3.
        let poly: Vec<[f64; 2]> =
            (0..12).map(|k| [(k as f64 * PI / 6.0).cos(), (k as f64 * PI / 6.0).sin()]).collect();
        assert!((convex_hull_area_2d(&poly) - 3.0).abs() < 1e-13);
        assert_eq!(convex_hull_area_2d(&[[0.0, 0.0], [1.0, 1.0]]), 0.0);
        assert_eq!(convex_hull_area_2d(&[[0.0, 0.0], [1.0, 1.0], [2.0, 2.0], [3.0, 3.0]]), 0.0);
        assert_eq!(convex_hull_area_2d(&[]), 0.0);
    }

    #[test]
    fn layered_errors() {
        let x = cylinder_surface(100, 1.0, 4.0, 2);
        assert!(layered_envelope_volume(&x, 2, 0).is_err());
        assert!(layered_envelope_volume(&x, 3, 4).is_err());
        assert!(layered_envelope_volume(&x, 2, 40).is_err()); // 40 slabs × 3 > 100 points
        // A gap: no points with 1 < z < 3, so middle slabs are empty; the message names one.
        let y: Vec<_> = x.iter().filter(|p| p.z <= 1.0 || p.z >= 3.0).copied().collect();
        let e = layered_envelope_volume(&y, 2, 4).unwrap_err().to_string();
        assert!(e.contains("slab 1"), "{e}");
        // No extent along the axis.
        let flat: Vec<_> = x.iter().map(|p| Vector3::new(p.x, p.y, 0.0)).collect();
        assert!(layered_envelope_volume(&flat, 2, 1).is_err());
    }
}
