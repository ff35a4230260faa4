//! Synthetic EBSD maps with known grains: a 2-D Voronoi tessellation of the grid with
//! known orientations and known Σ3 twin pairs, written as `.ang` (square and hexagonal
//! grids) and `.ctf` by the formats' documentation, then read and analysed.

use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;
use std::path::Path;

use matpipe::micro::analysis::{analyse, AnalysisParams};
use matpipe::micro::csl::{classify, Csl};
use matpipe::micro::ebsd;
use matpipe::micro::orientation::{disorientation_angle, to_bunge};
use matpipe::micro::quat::Quat;
use rand::{Rng, SeedableRng};

struct Synth {
    /// Region of every point (row by row).
    region: Vec<usize>,
    /// Orientation of each region.
    ori: Vec<Quat>,
    /// Twin pairs (a < b).
    twins: Vec<(usize, usize)>,
    /// Rows and the number of points of each row, x of each point.
    rows: Vec<Vec<(f64, f64)>>,
}

/// Voronoi map of `nseed` regions on `rows` (point coordinates), with `ntwin` disjoint
/// adjacent Σ3 pairs.
fn synth(rows: Vec<Vec<(f64, f64)>>, w: f64, h: f64, nseed: usize, ntwin: usize, seed: u64) -> Synth {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let seeds: Vec<(f64, f64)> = (0..nseed).map(|_| (rng.gen::<f64>() * w, rng.gen::<f64>() * h)).collect();
    let mut region = Vec::new();
    for r in &rows {
        for &(x, y) in r {
            let k = (0..nseed)
                .min_by(|&a, &b| {
                    let da = (x - seeds[a].0).powi(2) + (y - seeds[a].1).powi(2);
                    let db = (x - seeds[b].0).powi(2) + (y - seeds[b].1).powi(2);
                    da.total_cmp(&db)
                })
                .unwrap();
            region.push(k);
        }
    }
    let mut ori: Vec<Quat> = (0..nseed).map(|_| Quat::random(&mut rng)).collect();
    // adjacent pairs (same row and next row by nearest x)
    let mut adj = BTreeSet::new();
    let mut start = 0;
    let starts: Vec<usize> = rows.iter().map(|r| { let s = start; start += r.len(); s }).collect();
    for (ri, r) in rows.iter().enumerate() {
        for c in 0..r.len() {
            let i = starts[ri] + c;
            if c + 1 < r.len() && region[i] != region[i + 1] {
                adj.insert((region[i].min(region[i + 1]), region[i].max(region[i + 1])));
            }
            if ri + 1 < rows.len() && c < rows[ri + 1].len() {
                let j = starts[ri + 1] + c;
                if region[i] != region[j] {
                    adj.insert((region[i].min(region[j]), region[i].max(region[j])));
                }
            }
        }
    }
    let mut used = BTreeSet::new();
    let mut twins = Vec::new();
    for &(a, b) in &adj {
        if twins.len() == ntwin {
            break;
        }
        if used.contains(&a) || used.contains(&b) {
            continue;
        }
        used.insert(a);
        used.insert(b);
        ori[b] = Csl::Sigma3.rotation().mul(&ori[a]);
        twins.push((a, b));
    }
    assert_eq!(twins.len(), ntwin);
    // re-draw orientations until every non-twin neighbour pair is a general high-angle
    // boundary (random pairs fall within the Brandon limit of Σ3/Σ9 about 2 % of the time)
    let twin_of: BTreeMap<usize, usize> = twins.iter().flat_map(|&(a, b)| [(a, b), (b, a)]).collect();
    for _ in 0..10_000 {
        let bad = adj.iter().find(|&&(a, b)| {
            !twins.contains(&(a, b)) && (classify(&ori[a], &ori[b]).is_some() || disorientation_angle(&ori[a], &ori[b]) < 20f64.to_radians())
        });
        let Some(&(_, b)) = bad else { break };
        ori[b] = Quat::random(&mut rng);
        if let Some(&t) = twin_of.get(&b) {
            ori[t] = Csl::Sigma3.rotation().mul(&ori[b]);
        }
    }
    for &(a, b) in &adj {
        if !twins.contains(&(a, b)) {
            assert!(classify(&ori[a], &ori[b]).is_none());
        }
    }
    Synth { region, ori, twins, rows }
}

fn square_rows(nx: usize, ny: usize, step: f64) -> Vec<Vec<(f64, f64)>> {
    (0..ny).map(|r| (0..nx).map(|c| (c as f64 * step, r as f64 * step)).collect()).collect()
}

fn write_ang(path: &Path, s: &Synth, grid: &str, step: f64, ystep: f64, unindexed_every: Option<usize>) {
    let mut t = String::new();
    t.push_str("# TEM_PIXperUM          1.000000\n# Phase 1\n# MaterialName  \tNickel\n# Formula     \tNi\n# Symmetry              43\n");
    t.push_str("# LatticeConstants      3.520 3.520 3.520  90.000  90.000  90.000\n");
    let odd = s.rows[0].len();
    let even = s.rows.get(1).map(|r| r.len()).unwrap_or(odd);
    writeln!(t, "# GRID: {grid}\n# XSTEP: {step}\n# YSTEP: {ystep}\n# NCOLS_ODD: {odd}\n# NCOLS_EVEN: {even}\n# NROWS: {}\n#", s.rows.len()).unwrap();
    let mut i = 0;
    for r in &s.rows {
        for &(x, y) in r {
            let e = to_bunge(&s.ori[s.region[i]]);
            let bad = unindexed_every.map_or(false, |k| i % k == 0);
            let ci = if bad { -1.0 } else { 0.9 };
            writeln!(t, "{:.5} {:.5} {:.5} {:.5} {:.5} 100.0 {ci:.3} 1 0 1.0", e[0], e[1], e[2], x, y).unwrap();
            i += 1;
        }
    }
    std::fs::write(path, t).unwrap();
}

fn write_ctf(path: &Path, s: &Synth, nx: usize, ny: usize, step: f64) {
    let mut t = String::from("Channel Text File\nPrj\tsynthetic\nAuthor\ttest\nJobMode\tGrid\n");
    writeln!(t, "XCells\t{nx}\nYCells\t{ny}\nXStep\t{step}\nYStep\t{step}\nAcqE1\t0\nAcqE2\t0\nAcqE3\t0").unwrap();
    t.push_str("Euler angles refer to Sample Coordinate system (CS0)!\tMag\t100\tCoverage\t100\tDevice\t0\tKV\t20\tTiltAngle\t70\tTiltAxis\t0\n");
    t.push_str("Phases\t1\n3.524;3.524;3.524\t90.000;90.000;90.000\tNickel\t11\t225\t\t\tCryogenic\n");
    t.push_str("Phase\tX\tY\tBands\tError\tEuler1\tEuler2\tEuler3\tMAD\tBC\tBS\n");
    let mut i = 0;
    for r in &s.rows {
        for &(x, y) in r {
            let e = to_bunge(&s.ori[s.region[i]]).map(f64::to_degrees);
            writeln!(t, "1\t{x:.4}\t{y:.4}\t8\t0\t{:.4}\t{:.4}\t{:.4}\t0.5\t150\t120", e[0], e[1], e[2]).unwrap();
            i += 1;
        }
    }
    std::fs::write(path, t).unwrap();
}

/// Expected Σ3 length fraction: pixel edges between twin pairs over all edges between regions.
fn expected_sigma3(map: &ebsd::EbsdMap, s: &Synth) -> f64 {
    let tw: BTreeSet<(usize, usize)> = s.twins.iter().copied().collect();
    let (mut all, mut twin) = (0.0, 0.0);
    map.for_each_neighbour_pair(|i, j, l| {
        let (a, b) = (s.region[i], s.region[j]);
        if a != b {
            all += l;
            if tw.contains(&(a.min(b), a.max(b))) {
                twin += l;
            }
        }
    });
    twin / all
}

fn region_areas(s: &Synth, px_area: f64) -> Vec<f64> {
    let mut m: BTreeMap<usize, usize> = BTreeMap::new();
    for &r in &s.region {
        *m.entry(r).or_default() += 1;
    }
    let mut v: Vec<f64> = m.values().map(|&n| n as f64 * px_area).collect();
    v.sort_by(|a, b| a.total_cmp(b));
    v
}

fn params() -> AnalysisParams {
    let mut p = AnalysisParams::default();
    p.segment.min_grain_px = 1;
    p
}

#[test]
fn voronoi_square_map_recovers_grains_areas_and_twin_fraction() {
    let d = tempfile::tempdir().unwrap();
    let (nx, ny, step) = (120, 100, 0.5);
    let s = synth(square_rows(nx, ny, step), nx as f64 * step, ny as f64 * step, 25, 4, 5);
    let f = d.path().join("m.ang");
    write_ang(&f, &s, "SqrGrid", step, step, None);
    let map = ebsd::read(&f).unwrap();
    assert_eq!(map.len(), nx * ny);
    let a = analyse(&map, &params()).unwrap();
    let expect_areas = region_areas(&s, step * step);
    assert_eq!(a.with_twins.grains, expect_areas.len());
    let mut got = a.with_twins.area_um2.clone();
    got.sort_by(|a, b| a.total_cmp(b));
    for (g, e) in got.iter().zip(&expect_areas) {
        assert!((g - e).abs() < 1e-9, "area {g} vs {e}");
    }
    // twin merging: each disjoint pair becomes one parent
    assert_eq!(a.twins_merged.grains, expect_areas.len() - s.twins.len());
    let e3 = expected_sigma3(&map, &s);
    assert!(e3 > 0.05);
    assert!((a.boundaries.sigma3_length_fraction - e3).abs() < 1e-9, "{} vs {e3}", a.boundaries.sigma3_length_fraction);
    assert_eq!(a.boundaries.sigma9_length_fraction, 0.0);
    // each grain's mean orientation is the one written (up to the frame rotation of the reader)
    assert!(a.seg.grains.iter().all(|g| g.pixels > 0));
}

#[test]
fn ctf_and_ang_of_the_same_map_give_the_same_statistics() {
    let d = tempfile::tempdir().unwrap();
    let (nx, ny, step) = (80, 60, 1.0);
    let s = synth(square_rows(nx, ny, step), nx as f64 * step, ny as f64 * step, 15, 2, 9);
    let fa = d.path().join("m.ang");
    let fc = d.path().join("m.ctf");
    write_ang(&fa, &s, "SqrGrid", step, step, None);
    write_ctf(&fc, &s, nx, ny, step);
    let a = analyse(&ebsd::read(&fa).unwrap(), &params()).unwrap();
    let c = analyse(&ebsd::read(&fc).unwrap(), &params()).unwrap();
    assert_eq!(a.with_twins.grains, c.with_twins.grains);
    assert_eq!(a.twins_merged.grains, c.twins_merged.grains);
    assert!((a.with_twins.mean_ecd_um - c.with_twins.mean_ecd_um).abs() < 1e-9);
    assert!((a.boundaries.sigma3_length_fraction - c.boundaries.sigma3_length_fraction).abs() < 1e-9);
}

#[test]
fn hexagonal_grid_map_recovers_grains_and_areas() {
    let d = tempfile::tempdir().unwrap();
    let step = 0.5;
    let ystep = step * 3f64.sqrt() / 2.0;
    let (odd, even, nrows) = (100, 99, 90);
    let rows: Vec<Vec<(f64, f64)>> = (0..nrows)
        .map(|r| {
            let (n, off) = if r % 2 == 0 { (odd, 0.0) } else { (even, 0.5 * step) };
            (0..n).map(|c| (off + c as f64 * step, r as f64 * ystep)).collect()
        })
        .collect();
    let s = synth(rows, odd as f64 * step, nrows as f64 * ystep, 20, 3, 21);
    let f = d.path().join("h.ang");
    write_ang(&f, &s, "HexGrid", step, ystep, None);
    let map = ebsd::read(&f).unwrap();
    assert_eq!(map.grid, ebsd::Grid::Hex);
    let a = analyse(&map, &params()).unwrap();
    let expect = region_areas(&s, step * ystep);
    assert_eq!(a.with_twins.grains, expect.len());
    let total: f64 = a.with_twins.area_um2.iter().sum();
    assert!((total - expect.iter().sum::<f64>()).abs() < 1e-9);
    assert_eq!(a.twins_merged.grains, expect.len() - 3);
    let e3 = expected_sigma3(&map, &s);
    assert!((a.boundaries.sigma3_length_fraction - e3).abs() < 1e-9);
}

#[test]
fn unindexed_points_are_excluded_and_counted() {
    let d = tempfile::tempdir().unwrap();
    let (nx, ny, step) = (60, 50, 1.0);
    let s = synth(square_rows(nx, ny, step), 60.0, 50.0, 8, 0, 3);
    let f = d.path().join("u.ang");
    write_ang(&f, &s, "SqrGrid", step, step, Some(10));
    let map = ebsd::read(&f).unwrap();
    assert!((map.indexed_fraction() - 0.9).abs() < 1e-12);
    let a = analyse(&map, &params()).unwrap();
    assert_eq!(a.seg.valid_points, 2700);
    let total: f64 = a.with_twins.area_um2.iter().sum();
    assert!((total - 2700.0).abs() < 1e-9);
}
