//! Plots as PNG and SVG (plotters), with an embedded font so output is identical on
//! every machine.
//!
//! A [`Plot`] is data only (series, labels, ranges); [`Plot::save`] renders it to
//! `<stem>.png` and `<stem>.svg`, each written atomically. Axes are linear; for a
//! logarithmic quantity plot its `log10` and say so in the label.

use std::path::Path;
use std::sync::OnceLock;

use plotters::prelude::*;
use plotters::style::FontStyle;

use crate::error::{Error, Result};
use crate::io::atomic_write;

static FONT: &[u8] = include_bytes!("../data/fonts/DejaVuSans.ttf");
static FONT_OK: OnceLock<bool> = OnceLock::new();

/// Register the embedded font with plotters (idempotent; for renderers outside [`Plot`]).
pub fn ensure_font() -> Result<()> {
    let ok = *FONT_OK.get_or_init(|| {
        plotters::style::register_font("sans-serif", FontStyle::Normal, FONT).is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err(Error::invalid("font", "embedded DejaVuSans.ttf could not be registered"))
    }
}

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Style {
    /// Connected line.
    Line,
    /// Markers only.
    Points,
    /// Dashed-looking thin line (drawn thinner, for fits and references).
    Thin,
}

/// One data series.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend text.
    pub label: String,
    /// Abscissae.
    pub x: Vec<f64>,
    /// Ordinates.
    pub y: Vec<f64>,
    /// Drawing style.
    pub style: Style,
}

impl Series {
    /// A line series.
    pub fn line(label: &str, x: Vec<f64>, y: Vec<f64>) -> Self {
        Self { label: label.into(), x, y, style: Style::Line }
    }
    /// A marker series.
    pub fn points(label: &str, x: Vec<f64>, y: Vec<f64>) -> Self {
        Self { label: label.into(), x, y, style: Style::Points }
    }
    /// A thin line (fits, references).
    pub fn thin(label: &str, x: Vec<f64>, y: Vec<f64>) -> Self {
        Self { label: label.into(), x, y, style: Style::Thin }
    }
}

/// A 2-D plot.
#[derive(Debug, Clone, Default)]
pub struct Plot {
    /// Title above the plot.
    pub title: String,
    /// x-axis label with unit.
    pub x_label: String,
    /// y-axis label with unit.
    pub y_label: String,
    /// Data.
    pub series: Vec<Series>,
    /// Fixed x range; automatic when `None`.
    pub x_range: Option<(f64, f64)>,
    /// Fixed y range; automatic when `None`.
    pub y_range: Option<(f64, f64)>,
}

/// Sixteen distinguishable colours (the first eight are matplotlib's tab10 order), so
/// plots with up to sixteen series never reuse one.
const PALETTE: [RGBColor; 16] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
    RGBColor(188, 189, 34),
    RGBColor(127, 127, 127),
    RGBColor(0, 0, 128),
    RGBColor(0, 100, 0),
    RGBColor(128, 0, 0),
    RGBColor(200, 150, 0),
    RGBColor(0, 128, 128),
    RGBColor(0, 0, 0),
];

impl Plot {
    /// New plot with title and axis labels.
    pub fn new(title: &str, x_label: &str, y_label: &str) -> Self {
        Self { title: title.into(), x_label: x_label.into(), y_label: y_label.into(), ..Default::default() }
    }
    /// Add a series.
    pub fn with(mut self, s: Series) -> Self {
        self.series.push(s);
        self
    }

    fn ranges(&self) -> ((f64, f64), (f64, f64)) {
        let pad = |lo: f64, hi: f64| {
            if !lo.is_finite() || !hi.is_finite() {
                (0.0, 1.0)
            } else if hi - lo <= f64::EPSILON * hi.abs().max(1.0) {
                (lo - 0.5 * lo.abs().max(1.0), hi + 0.5 * hi.abs().max(1.0))
            } else {
                let d = 0.05 * (hi - lo);
                (lo - d, hi + d)
            }
        };
        let fin = |v: &[f64]| v.iter().copied().filter(|x| x.is_finite()).collect::<Vec<_>>();
        let mut xs = Vec::new();
        let mut ys = Vec::new();
        for s in &self.series {
            xs.extend(fin(&s.x));
            ys.extend(fin(&s.y));
        }
        let mm = |v: &[f64]| {
            v.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)))
        };
        let xr = self.x_range.unwrap_or_else(|| {
            let (a, b) = mm(&xs);
            pad(a, b)
        });
        let yr = self.y_range.unwrap_or_else(|| {
            let (a, b) = mm(&ys);
            pad(a, b)
        });
        (xr, yr)
    }

    fn draw<DB: DrawingBackend>(&self, root: DrawingArea<DB, plotters::coord::Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let err = |e: &dyn std::fmt::Display| Error::invalid("plot", format!("{}: {e}", self.title));
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let ((x0, x1), (y0, y1)) = self.ranges();
        let mut chart = ChartBuilder::on(&root)
            .caption(&self.title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|e| err(&e))?;
        chart
            .configure_mesh()
            .x_desc(&self.x_label)
            .y_desc(&self.y_label)
            .label_style(("sans-serif", 13))
            .draw()
            .map_err(|e| err(&e))?;
        for (i, s) in self.series.iter().enumerate() {
            let c = PALETTE[i % PALETTE.len()];
            let pts: Vec<(f64, f64)> = s
                .x
                .iter()
                .zip(&s.y)
                .filter(|(x, y)| x.is_finite() && y.is_finite())
                .map(|(&x, &y)| (x, y))
                .collect();
            let anno = match s.style {
                Style::Line => chart
                    .draw_series(LineSeries::new(pts, c.stroke_width(2)))
                    .map_err(|e| err(&e))?,
                Style::Thin => chart
                    .draw_series(LineSeries::new(pts, c.stroke_width(1)))
                    .map_err(|e| err(&e))?,
                Style::Points => chart
                    .draw_series(pts.into_iter().map(|p| Circle::new(p, 3, c.filled())))
                    .map_err(|e| err(&e))?,
            };
            if !s.label.is_empty() {
                anno.label(s.label.clone()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2))
                });
            }
        }
        if self.series.iter().any(|s| !s.label.is_empty()) {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font(("sans-serif", 13))
                .draw()
                .map_err(|e| err(&e))?;
        }
        root.present().map_err(|e| err(&e))?;
        Ok(())
    }

    /// Render to `<stem>.svg` and `<stem>.png` (800×560 px).
    pub fn save(&self, stem: &Path) -> Result<()> {
        ensure_font()?;
        let (w, h) = (800u32, 560u32);
        let mut svg = String::new();
        {
            let root = SVGBackend::with_string(&mut svg, (w, h)).into_drawing_area();
            self.draw(root)?;
        }
        atomic_write(&stem.with_extension("svg"), svg.as_bytes())?;
        let mut rgb = vec![0u8; (w * h * 3) as usize];
        {
            let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
            self.draw(root)?;
        }
        write_rgb_png(&stem.with_extension("png"), w, h, &rgb)
    }
}

/// Encode an 8-bit RGB buffer (row-major, `w*h*3` bytes) as PNG and write it atomically.
pub fn write_rgb_png(path: &Path, w: u32, h: u32, rgb: &[u8]) -> Result<()> {
    if rgb.len() != (w as usize) * (h as usize) * 3 {
        return Err(Error::invalid("png", format!("{}: buffer size does not match {w}×{h}", path.display())));
    }
    let mut buf = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut buf, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut wr = enc.write_header().map_err(|e| Error::invalid("png", e.to_string()))?;
        wr.write_image_data(rgb).map_err(|e| Error::invalid("png", e.to_string()))?;
    }
    atomic_write(path, &buf)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plot_writes_valid_png_and_svg() {
        let d = tempfile::tempdir().unwrap();
        let x: Vec<f64> = (0..50).map(|i| i as f64 * 0.1).collect();
        let y: Vec<f64> = x.iter().map(|v| v.sin()).collect();
        Plot::new("sine", "x (rad)", "sin x")
            .with(Series::line("sin", x.clone(), y))
            .with(Series::points("pts", vec![1.0], vec![0.5]))
            .save(&d.path().join("p"))
            .unwrap();
        let png = std::fs::read(d.path().join("p.png")).unwrap();
        assert_eq!(&png[1..4], b"PNG");
        let svg = std::fs::read_to_string(d.path().join("p.svg")).unwrap();
        assert!(svg.contains("<svg") && svg.contains("sine"));
    }

    #[test]
    fn sixteen_series_get_sixteen_distinct_colours() {
        // Colours that differ by less than this (sum of channel differences) read as one.
        for (a, ca) in PALETTE.iter().enumerate() {
            for cb in &PALETTE[a + 1..] {
                let d = (ca.0 as i32 - cb.0 as i32).abs() + (ca.1 as i32 - cb.1 as i32).abs() + (ca.2 as i32 - cb.2 as i32).abs();
                assert!(d >= 60, "{ca:?} and {cb:?} are too close");
            }
        }
    }
}
