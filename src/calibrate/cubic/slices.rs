//! Slices of the elastic maps over the parameter space (seed Figures 52–53).
//!
//! The seed drew iso-surfaces of C12/C11 and C44/C11 (Figure 52) and of the Zener
//! ratio and the ⟨100⟩ Poisson ratio (Figure 53) over the log-normalised parameters
//! (α_n, α_s, α_k) from a neural-network fit of DEM runs. We draw planar slices at
//! fixed α_k of the DEM surrogate of each family,
//!
//! ```text
//! f(α) = f_MF(α) + δ(α),
//! ```
//!
//! the mean-field ratios ([`super::analytic::ratios_fast`]) plus the Gaussian-process
//! discrepancy δ fitted to DEM runs of that family ([`super::surrogate::Gp`]). The
//! posterior standard deviation of δ is kept with every grid value: far from the DEM
//! samples the slice is the mean field with the prior uncertainty. The Zener ratio
//! follows as Z = 2 (C44/C11) / (1 − C12/C11).

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;
use rayon::prelude::*;

use super::analytic::{ratios_fast, OctantQuadrature};
use super::calibration::Space;
use super::domain::contour_points;
use super::surrogate::Gp;
use crate::error::{Error, Result};

/// The DEM surrogate of one family.
pub struct Surrogate {
    /// The family.
    pub space: Space,
    /// Discrepancy GPs of C12/C11 and C44/C11 (`None`: no DEM data, mean field only).
    pub gp: Option<[Gp; 2]>,
    /// DEM samples used.
    pub samples: usize,
    q: OctantQuadrature,
}

impl Surrogate {
    /// Fit to DEM samples `(α, (C12/C11, C44/C11))` of `space` with noise standard
    /// deviation `noise_sd` (the DEM's statistical error of the ratios).
    pub fn fit(space: Space, samples: &[([f64; 3], [f64; 2])], noise_sd: f64, q: OctantQuadrature) -> Result<Surrogate> {
        let mut xs = Vec::new();
        let mut d = [Vec::new(), Vec::new()];
        for (al, r) in samples {
            let Ok(m) = space.model(*al, 1.0) else { continue };
            let mf = ratios_fast(&m, &q);
            xs.push(*al);
            d[0].push(r[0] - mf[0]);
            d[1].push(r[1] - mf[1]);
        }
        let gp = if xs.is_empty() {
            None
        } else {
            let noise = if noise_sd.is_finite() && noise_sd > 0.0 { noise_sd } else { 5e-3 };
            Some([Gp::fit(&xs, &d[0], noise, 0.01)?, Gp::fit(&xs, &d[1], noise, 0.01)?])
        };
        Ok(Surrogate { space, gp, samples: xs.len(), q })
    }

    /// Ratios and their standard deviations at α (`None` where the model is not
    /// realisable, e.g. negative ⟨110⟩ shear stiffness).
    pub fn predict(&self, al: [f64; 3]) -> Option<([f64; 2], [f64; 2])> {
        let m = self.space.model(al, 1.0).ok()?;
        let r = ratios_fast(&m, &self.q);
        Some(match &self.gp {
            Some(g) => {
                let (a, sa) = g[0].predict(&al);
                let (b, sb) = g[1].predict(&al);
                ([r[0] + a, r[1] + b], [sa, sb])
            }
            None => (r, [f64::NAN; 2]),
        })
    }
}

/// One slice at fixed α_k: values on an (n+1) × (n+1) grid over (α_n, α_s) ∈ [0,1]².
#[derive(Debug, Clone)]
pub struct Slice {
    /// α_k of the slice.
    pub alpha_k: f64,
    /// Intervals per axis.
    pub n: usize,
    /// (C12/C11, C44/C11, Z, sd C12/C11, sd C44/C11) at grid point (i, j) = index i·(n+1) + j,
    /// α_n = i/n, α_s = j/n (NaN where the model is not realisable).
    pub values: Vec<[f64; 5]>,
}

impl Slice {
    /// Value `k` at grid point (i, j).
    pub fn at(&self, i: usize, j: usize, k: usize) -> f64 {
        self.values[i * (self.n + 1) + j][k]
    }
}

/// Slices of `sur` at the given α_k with `n` intervals per axis.
pub fn slices(sur: &Surrogate, alpha_k: &[f64], n: usize) -> Vec<Slice> {
    alpha_k
        .iter()
        .map(|&ak| {
            let values = (0..(n + 1) * (n + 1))
                .into_par_iter()
                .map(|idx| {
                    let (i, j) = (idx / (n + 1), idx % (n + 1));
                    match sur.predict([i as f64 / n as f64, j as f64 / n as f64, ak]) {
                        Some((r, sd)) => [r[0], r[1], 2.0 * r[1] / (1.0 - r[0]), sd[0], sd[1]],
                        None => [f64::NAN; 5],
                    }
                })
                .collect();
            Slice { alpha_k: ak, n, values }
        })
        .collect()
}

/// A perceptually ordered colour map (dark blue → teal → yellow) for t ∈ [0, 1].
fn colour(t: f64) -> RGBColor {
    const STOPS: [(f64, [f64; 3]); 5] = [
        (0.0, [68.0, 1.0, 84.0]),
        (0.25, [59.0, 82.0, 139.0]),
        (0.5, [33.0, 145.0, 140.0]),
        (0.75, [94.0, 201.0, 98.0]),
        (1.0, [253.0, 231.0, 37.0]),
    ];
    let t = if t.is_finite() { t.clamp(0.0, 1.0) } else { return RGBColor(220, 220, 220) };
    let k = STOPS.iter().rposition(|s| s.0 <= t).unwrap_or(0).min(STOPS.len() - 2);
    let (t0, c0) = STOPS[k];
    let (t1, c1) = STOPS[k + 1];
    let u = (t - t0) / (t1 - t0);
    let m = |a: f64, b: f64| (a + u * (b - a)).round() as u8;
    RGBColor(m(c0[0], c1[0]), m(c0[1], c1[1]), m(c0[2], c1[2]))
}

/// The quantities drawn, one per row: (value index, name, contour step).
const ROWS: [(usize, &str, f64); 3] = [(0, "C12/C11", 0.05), (1, "C44/C11", 0.05), (2, "Zener ratio", 0.1)];

fn draw<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, title: &str, sl: &[Slice]) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let err = |e: &dyn std::fmt::Display| Error::invalid("slice plot", format!("{title}: {e}"));
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let root = root.titled(title, ("sans-serif", 20)).map_err(|e| err(&e))?;
    let cols = sl.len().max(1);
    let panels = root.split_evenly((ROWS.len(), cols));
    for (r, &(k, name, step)) in ROWS.iter().enumerate() {
        // one colour scale per row
        let vals: Vec<f64> = sl.iter().flat_map(|s| s.values.iter().map(move |v| v[k])).filter(|v| v.is_finite()).collect();
        let lo = vals.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = vals.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let span = if hi > lo { hi - lo } else { 1.0 };
        for (c, s) in sl.iter().enumerate() {
            let area = &panels[r * cols + c];
            let cap = format!("{name}, α_k = {:.2}  [{:.3} dark … {:.3} light; contours every {step}]", s.alpha_k, lo, hi);
            let mut chart = ChartBuilder::on(area)
                .caption(cap, ("sans-serif", 12))
                .margin(6)
                .x_label_area_size(28)
                .y_label_area_size(34)
                .build_cartesian_2d(0.0..1.0, 0.0..1.0)
                .map_err(|e| err(&e))?;
            chart
                .configure_mesh()
                .disable_mesh()
                .x_desc("α_n")
                .y_desc("α_s")
                .x_labels(3)
                .y_labels(3)
                .label_style(("sans-serif", 11))
                .draw()
                .map_err(|e| err(&e))?;
            let n = s.n;
            let h = 1.0 / n as f64;
            chart
                .draw_series((0..=n).flat_map(|i| (0..=n).map(move |j| (i, j))).map(|(i, j)| {
                    let (x, y) = (i as f64 * h, j as f64 * h);
                    let v = s.at(i, j, k);
                    Rectangle::new(
                        [((x - 0.5 * h).max(0.0), (y - 0.5 * h).max(0.0)), ((x + 0.5 * h).min(1.0), (y + 0.5 * h).min(1.0))],
                        colour((v - lo) / span).filled(),
                    )
                }))
                .map_err(|e| err(&e))?;
            let grid = |x: f64, y: f64| s.at(((x * n as f64).round() as usize).min(n), ((y * n as f64).round() as usize).min(n), k);
            let first = (lo / step).ceil() as i64;
            let last = (hi / step).floor() as i64;
            for lv in first..=last.min(first + 40) {
                let (xs, ys) = contour_points(&grid, lv as f64 * step, n);
                chart
                    .draw_series(xs.into_iter().zip(ys).map(|p| Circle::new(p, 1, BLACK.filled())))
                    .map_err(|e| err(&e))?;
            }
        }
    }
    root.present().map_err(|e| err(&e))?;
    Ok(())
}

/// Draw the slices as heat maps with contours (rows C12/C11, C44/C11, Z; one column
/// per α_k) to `<stem>.png` (1200 × 900 px).
pub fn save_png(stem: &Path, title: &str, sl: &[Slice]) -> Result<()> {
    crate::plot::ensure_font()?;
    let (w, h) = (1200u32, 900u32);
    let mut rgb = vec![0u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        draw(root, title, sl)?;
    }
    crate::plot::write_rgb_png(&stem.with_extension("png"), w, h, &rgb)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dem::anisotropy::stiffness::{AlphaBox, Family};

    #[test]
    fn surrogate_without_dem_data_is_the_mean_field_and_a_discrepancy_is_learned() {
        let q = OctantQuadrature::new(16);
        let space = Space { family: Family::ZGt1, w110: 0.0, bx: AlphaBox::seed() };
        let s0 = Surrogate::fit(space, &[], 1e-3, q.clone()).unwrap();
        let al = [0.3, 0.6, 0.5];
        let mf = ratios_fast(&space.model(al, 1.0).unwrap(), &q);
        assert_eq!(s0.predict(al).unwrap().0, mf);
        // DEM data with a constant offset (+0.03, −0.02): the surrogate carries it
        let data: Vec<([f64; 3], [f64; 2])> = [[0.2, 0.2, 0.3], [0.8, 0.4, 0.6], [0.5, 0.9, 0.2], [0.4, 0.5, 0.8]]
            .iter()
            .map(|a| {
                let r = ratios_fast(&space.model(*a, 1.0).unwrap(), &q);
                (*a, [r[0] + 0.03, r[1] - 0.02])
            })
            .collect();
        let s1 = Surrogate::fit(space, &data, 1e-3, q.clone()).unwrap();
        let (r, sd) = s1.predict(data[1].0).unwrap();
        assert!((r[0] - data[1].1[0]).abs() < 2e-3 && (r[1] - data[1].1[1]).abs() < 2e-3, "{r:?}");
        assert!(sd[0] < 0.005);
        // isotropic bonds (a_n = a_s = 1, α ≈ 0.703) give Z = 1 in the mean-field slice
        let a1 = AlphaBox::seed().to_alpha([1.0, 1.0, 0.3]);
        let sl = slices(&s0, &[a1[2]], 4);
        assert_eq!(sl[0].values.len(), 25);
        let z = s0.predict(a1).map(|(r, _)| 2.0 * r[1] / (1.0 - r[0])).unwrap();
        assert!((z - 1.0).abs() < 1e-6, "{z}");
        let d = tempfile::tempdir().unwrap();
        save_png(&d.path().join("s"), "test", &sl).unwrap();
        assert_eq!(&std::fs::read(d.path().join("s.png")).unwrap()[1..4], b"PNG");
    }

    #[test]
    fn colour_map_is_ordered_and_clamped() {
        let l = |c: RGBColor| 0.3 * c.0 as f64 + 0.59 * c.1 as f64 + 0.11 * c.2 as f64;
        let mut prev = -1.0;
        for i in 0..=20 {
            let v = l(colour(i as f64 / 20.0));
            assert!(v > prev, "luminance not increasing at {i}");
            prev = v;
        }
        assert_eq!(colour(-1.0), colour(0.0));
        assert_eq!(colour(f64::NAN), RGBColor(220, 220, 220));
    }
}
