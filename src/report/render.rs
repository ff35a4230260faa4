//! Rendering sections to `index.html` and `report.md`.
//!
//! Layout of the report folder:
//!
//! ```text
//! index.html, report.md     text and tables only (a few hundred kB at most)
//! img/<stage>/<path>        each figure a stage's report links, copied from
//!                           runs/<scene>/<stage>/<path>; the SVG beside a PNG when
//!                           it is the smaller file (the PNG copied too and linked
//!                           from the figure), else the full-resolution PNG
//! ```
//!
//! Both documents open with the summary (every comparison with a tolerance, its
//! verdict) and the wall time per stage. Every figure is copied before the documents
//! that link it are written (all files atomically), and a figure a stage no longer has
//! is shown as a warning, so no link points at a missing file.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Component, Path, PathBuf};

use super::{fmt_sig, Block, Comparison, Section, StageTiming, Verdict};
use crate::error::{Error, Result};
use crate::io::atomic_write;
use crate::pipeline::{Configured, Scene};

fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

fn md_cell(s: &str) -> String {
    s.replace('|', "\\|").replace('\n', " ")
}

/// A relative link: every byte outside `A-Z a-z 0-9 - . _ ~ /` percent-encoded.
fn url(rel: &str) -> String {
    let mut s = String::new();
    for b in rel.bytes() {
        if b.is_ascii_alphanumeric() || b"-._~/".contains(&b) {
            s.push(b as char);
        } else {
            let _ = write!(s, "%{b:02X}");
        }
    }
    s
}

fn value_cell(c: &Comparison) -> String {
    match c.uncertainty {
        Some(u) => format!("{} ± {}", fmt_sig(c.value, 4), fmt_sig(u, 2)),
        None => fmt_sig(c.value, 4),
    }
}

fn comparison_cells(c: &Comparison) -> Vec<String> {
    let r = c.reference.map(|r| fmt_sig(r, 4)).unwrap_or_else(|| "—".into());
    let e = c.rel_err().map(|e| format!("{:+.2} %", 100.0 * e)).unwrap_or_else(|| "—".into());
    vec![c.quantity.clone(), c.unit.clone(), value_cell(c), r, e, c.source.clone()]
}

const COMP_HEADER: [&str; 6] = ["quantity", "unit", "matpipe", "reference", "rel. error", "reference source"];

/// A tolerance as a percentage without trailing zeros: 0.05 → "5 %", 0.005 → "0.5 %".
fn pct(tol: f64) -> String {
    let s = fmt_sig(100.0 * tol, 3);
    let s = if s.contains('.') && !s.contains('e') { s.trim_end_matches('0').trim_end_matches('.').to_string() } else { s };
    format!("{s} %")
}

/// The verdict with its tolerance, as shown ("matches (≤ 5 %)").
fn verdict_text(v: Verdict, tol: f64) -> String {
    match v {
        Verdict::Matches => format!("matches (≤ {})", pct(tol)),
        Verdict::Differs => format!("differs (> {})", pct(tol)),
        Verdict::NoReference => format!("no reference (tolerance {})", pct(tol)),
    }
}

fn verdict_class(v: Verdict) -> &'static str {
    match v {
        Verdict::Matches => "ok",
        Verdict::Differs => "bad",
        Verdict::NoReference => "na",
    }
}

/// One row of the summary: a comparison with a tolerance, and its stage.
#[derive(Debug, Clone, PartialEq)]
pub struct SummaryRow {
    /// Stage name.
    pub stage: String,
    /// The comparison (its `tolerance` is set).
    pub comparison: Comparison,
    /// Its verdict.
    pub verdict: Verdict,
}

/// Every comparison of `sections` that carries a tolerance, in report order.
pub fn summary_rows(sections: &[Section]) -> Vec<SummaryRow> {
    let mut v = Vec::new();
    for sec in sections {
        for b in &sec.blocks {
            if let Block::Comparisons { rows, .. } = b {
                for c in rows {
                    if let Some(verdict) = c.verdict() {
                        v.push(SummaryRow { stage: sec.stage.clone(), comparison: c.clone(), verdict });
                    }
                }
            }
        }
    }
    v
}

/// Where a figure goes in the report: `img/<stage>/<path inside the stage folder>`, or
/// for a file outside the stage folder `img/<stage>/ext-<hash>-<file name>`.
fn figure_dest(sec: &Section, path: &Path, full: &Path) -> String {
    let inside = if path.is_absolute() { full.strip_prefix(&sec.dir).ok().map(Path::to_path_buf) } else { Some(path.to_path_buf()) };
    let rel = inside.filter(|p| p.components().all(|c| matches!(c, Component::Normal(_))));
    match rel {
        Some(r) => format!("img/{}/{}", sec.stage, r.to_string_lossy().replace('\\', "/")),
        None => format!(
            "img/{}/ext-{}-{}",
            sec.stage,
            &crate::io::hash_bytes(full.to_string_lossy().as_bytes())[..12],
            full.file_name().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default()
        ),
    }
}

/// A figure as linked from the documents.
struct Figure {
    /// Shown file, relative to the report folder.
    shown: String,
    /// The full-resolution PNG when an SVG is shown.
    png: Option<String>,
}

/// Copy one figure into `out_dir/img/` (the smaller of PNG and SVG shown); `None` when
/// the stage folder lacks it.
fn place_figure(sec: &Section, path: &Path, out_dir: &Path, copied: &mut BTreeMap<String, PathBuf>) -> Result<Option<Figure>> {
    let full = if path.is_absolute() { path.to_path_buf() } else { sec.dir.join(path) };
    let Ok(meta) = std::fs::metadata(&full) else { return Ok(None) };
    let is_png = full.extension().is_some_and(|e| e.eq_ignore_ascii_case("png"));
    let svg = full.with_extension("svg");
    let svg_len = if is_png { std::fs::metadata(&svg).ok().filter(|m| m.is_file()).map(|m| m.len()) } else { None };
    let mut copy = |from: &Path, dest: String| -> Result<String> {
        if !copied.contains_key(&dest) {
            let bytes = std::fs::read(from).map_err(|e| Error::io(from, e))?;
            atomic_write(&out_dir.join(&dest), &bytes)?;
            copied.insert(dest.clone(), from.to_path_buf());
        }
        Ok(dest)
    };
    let dest = figure_dest(sec, path, &full);
    Ok(Some(match svg_len {
        Some(n) if n > 0 && n < meta.len() => {
            let png = copy(&full, dest.clone())?;
            let shown = copy(&svg, Path::new(&dest).with_extension("svg").to_string_lossy().into_owned())?;
            Figure { shown, png: Some(png) }
        }
        _ => Figure { shown: copy(&full, dest)?, png: None },
    }))
}

/// Render the report into `out_dir` (`index.html`, `report.md`, `img/`).
pub fn render(
    scene: &Scene,
    sections: &[Section],
    timings: &[StageTiming],
    _cfg: &Configured,
    out_dir: &Path,
) -> Result<()> {
    let title = format!("matpipe validation report — {}", scene.name);
    let mut html = String::new();
    let mut md = String::new();
    let _ = write!(
        html,
        "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>{t}</title>\n<style>\
body{{font-family:sans-serif;max-width:1100px;margin:2em auto;color:#222}}\
table{{border-collapse:collapse;margin:0.8em 0}}td,th{{border:1px solid #bbb;padding:3px 8px;text-align:right}}\
th{{background:#eee}}td:first-child{{text-align:left}}.warn{{background:#fff3cd;border-left:4px solid #e0a800;padding:6px 10px}}\
td.ok{{background:#d4edda;color:#155724;font-weight:bold}}td.bad{{background:#f8d7da;color:#721c24;font-weight:bold}}td.na{{color:#666;font-style:italic}}\
.upstream{{color:#555;font-size:95%}}table.summary td{{text-align:left}}table.summary td:nth-child(n+3):nth-child(-n+6){{white-space:nowrap;text-align:right}}\
img{{max-width:100%;border:1px solid #ddd;background:#fff}}figcaption{{font-size:90%;color:#555}}\
</style></head><body>\n<h1>{t}</h1>\n",
        t = esc(&title)
    );
    let _ = writeln!(md, "# {title}\n");
    let meta = format!(
        "Scene `{}` ({}), material: {}, target temperature {} K, seed {}, {}.",
        scene.name,
        scene.file.display(),
        if scene.meta.material.is_empty() { "—" } else { &scene.meta.material },
        fmt_sig(scene.meta.temperature_K, 5),
        scene.meta.seed,
        crate::pipeline::build_id()
    );
    let _ = writeln!(html, "<p>{}</p>", esc(&meta));
    let _ = writeln!(md, "{meta}\n");
    if !scene.meta.description.is_empty() {
        let _ = writeln!(html, "<p>{}</p>", esc(&scene.meta.description));
        let _ = writeln!(md, "{}\n", scene.meta.description);
    }

    // Summary: every comparison with a tolerance.
    let rows = summary_rows(sections);
    let count = |v: Verdict| rows.iter().filter(|r| r.verdict == v).count();
    let _ = writeln!(html, "<h2 id=\"summary\">Summary</h2>");
    let _ = writeln!(md, "## Summary\n");
    let line = if rows.is_empty() {
        "No result of this report carries a tolerance.".to_string()
    } else {
        format!(
            "{} of {} results with a tolerance match their reference, {} differ, {} have no reference value.",
            count(Verdict::Matches),
            rows.len(),
            count(Verdict::Differs),
            count(Verdict::NoReference)
        )
    };
    let _ = writeln!(html, "<p>{}</p>", esc(&line));
    let _ = writeln!(md, "{line}\n");
    if !rows.is_empty() {
        const H: [&str; 7] = ["stage", "quantity", "value", "reference", "rel. error", "verdict", "reference source"];
        let _ = write!(html, "<table class=\"summary\"><tr>");
        for h in H {
            let _ = write!(html, "<th>{h}</th>");
        }
        let _ = writeln!(html, "</tr>");
        let _ = writeln!(md, "| {} |\n|{}", H.join(" | "), "---|".repeat(H.len()));
        for r in &rows {
            let c = &r.comparison;
            let tol = c.tolerance.unwrap_or(0.0);
            let unit = if c.unit.is_empty() { String::new() } else { format!(" {}", c.unit) };
            let value = format!("{}{unit}", value_cell(c));
            let reference = c.reference.map(|x| format!("{}{unit}", fmt_sig(x, 4))).unwrap_or_else(|| "—".into());
            let err = c.rel_err().map(|e| format!("{:+.2} %", 100.0 * e)).unwrap_or_else(|| "—".into());
            let verdict = verdict_text(r.verdict, tol);
            let _ = writeln!(
                html,
                "<tr><td><a href=\"#{s}\">{s}</a></td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td class=\"{}\">{}</td><td>{}</td></tr>",
                esc(&c.quantity),
                esc(&value),
                esc(&reference),
                esc(&err),
                verdict_class(r.verdict),
                esc(&verdict),
                esc(&c.source),
                s = esc(&r.stage)
            );
            let verdict_md = match r.verdict {
                Verdict::Matches => format!("✅ {verdict}"),
                Verdict::Differs => format!("❌ **{verdict}**"),
                Verdict::NoReference => format!("— {verdict}"),
            };
            let _ = writeln!(
                md,
                "| {} | {} | {} | {} | {} | {} | {} |",
                r.stage,
                md_cell(&c.quantity),
                md_cell(&value),
                md_cell(&reference),
                err,
                verdict_md,
                md_cell(&c.source)
            );
        }
        let _ = writeln!(html, "</table>");
        let _ = writeln!(md);
    }

    // Run-time table.
    let total: f64 = timings.iter().map(|t| t.wall_s).sum();
    let _ = writeln!(html, "<h2>Run time per stage</h2>\n<table><tr><th>stage</th><th>wall time (s)</th><th>threads</th><th>share</th></tr>");
    let _ = writeln!(md, "## Run time per stage\n\n| stage | wall time (s) | threads | share |\n|---|---|---|---|");
    for t in timings {
        let share = if total > 0.0 { format!("{:.1} %", 100.0 * t.wall_s / total) } else { "—".into() };
        let _ = writeln!(
            html,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            esc(&t.stage),
            fmt_sig(t.wall_s, 3),
            t.threads,
            share
        );
        let _ = writeln!(md, "| {} | {} | {} | {} |", t.stage, fmt_sig(t.wall_s, 3), t.threads, share);
    }
    let _ = writeln!(html, "<tr><th>total</th><th>{}</th><th></th><th></th></tr></table>", fmt_sig(total, 3));
    let _ = writeln!(md, "| **total** | {} | | |\n", fmt_sig(total, 3));

    let mut copied: BTreeMap<String, PathBuf> = BTreeMap::new();
    for sec in sections {
        let _ = writeln!(html, "<h2 id=\"{}\">{} — {}</h2>", esc(&sec.stage), esc(&sec.stage), esc(&sec.title));
        let _ = writeln!(md, "## {} — {}\n", sec.stage, sec.title);
        for b in &sec.blocks {
            match b {
                Block::Heading(h) => {
                    let _ = writeln!(html, "<h3>{}</h3>", esc(h));
                    let _ = writeln!(md, "### {h}\n");
                }
                Block::Text(t) => {
                    let class = if t.starts_with(super::UPSTREAM_PREFIX) { " class=\"upstream\"" } else { "" };
                    let _ = writeln!(html, "<p{class}>{}</p>", esc(t));
                    let _ = writeln!(md, "{t}\n");
                }
                Block::Warning(t) => {
                    let _ = writeln!(html, "<p class=\"warn\">⚠ {}</p>", esc(t));
                    let _ = writeln!(md, "> **Warning:** {t}\n");
                }
                Block::Table { caption, header, rows } => {
                    table(&mut html, &mut md, caption, header, rows, &[]);
                }
                Block::Comparisons { caption, rows } => {
                    let header: Vec<String> = COMP_HEADER.iter().map(|s| s.to_string()).collect();
                    // The error cell (column 4) of a row with a tolerance shows its verdict's colour.
                    let classes: Vec<Option<(&str, String)>> =
                        rows.iter().map(|c| c.verdict().map(|v| (verdict_class(v), verdict_text(v, c.tolerance.unwrap_or(0.0))))).collect();
                    let rows: Vec<Vec<String>> = rows.iter().map(comparison_cells).collect();
                    table(&mut html, &mut md, caption, &header, &rows, &classes);
                }
                Block::Image { path, caption } => match place_figure(sec, path, out_dir, &mut copied)? {
                    Some(fig) => {
                        let img = format!("<img src=\"{}\" alt=\"{c}\" loading=\"lazy\">", esc(&url(&fig.shown)), c = esc(caption));
                        match &fig.png {
                            Some(png) => {
                                let _ = writeln!(
                                    html,
                                    "<figure><a href=\"{}\">{img}</a><figcaption>{c} (<a href=\"{}\">PNG</a>)</figcaption></figure>",
                                    esc(&url(png)),
                                    esc(&url(png)),
                                    c = esc(caption)
                                );
                            }
                            None => {
                                let _ = writeln!(html, "<figure>{img}<figcaption>{c}</figcaption></figure>", c = esc(caption));
                            }
                        }
                        let _ = writeln!(md, "![{}]({})\n\n*{}*\n", md_cell(caption), url(&fig.shown), caption);
                    }
                    None => {
                        let msg = format!("figure missing: {} (\u{201c}{caption}\u{201d})", path.display());
                        let _ = writeln!(html, "<p class=\"warn\">⚠ {}</p>", esc(&msg));
                        let _ = writeln!(md, "> **Warning:** {msg}\n");
                    }
                },
            }
        }
    }
    let _ = writeln!(html, "</body></html>");
    atomic_write(&out_dir.join("report.md"), md.as_bytes())?;
    atomic_write(&out_dir.join("index.html"), html.as_bytes())
}

/// A table in both documents; `classes[i]`, when given, colours row i's error cell
/// (column 4) in the HTML with its verdict (class, tooltip).
fn table(html: &mut String, md: &mut String, caption: &str, header: &[String], rows: &[Vec<String>], classes: &[Option<(&str, String)>]) {
    if !caption.is_empty() {
        let _ = writeln!(html, "<p><b>{}</b></p>", esc(caption));
        let _ = writeln!(md, "**{caption}**\n");
    }
    let _ = write!(html, "<table><tr>");
    for h in header {
        let _ = write!(html, "<th>{}</th>", esc(h));
    }
    let _ = writeln!(html, "</tr>");
    let _ = writeln!(md, "| {} |", header.iter().map(|h| md_cell(h)).collect::<Vec<_>>().join(" | "));
    let _ = writeln!(md, "|{}", "---|".repeat(header.len().max(1)));
    for (i, r) in rows.iter().enumerate() {
        let _ = write!(html, "<tr>");
        for (j, c) in r.iter().enumerate() {
            match classes.get(i).and_then(|x| x.as_ref()) {
                Some((class, title)) if j == 4 => {
                    let _ = write!(html, "<td class=\"{class}\" title=\"{}\">{}</td>", esc(title), esc(c));
                }
                _ => {
                    let _ = write!(html, "<td>{}</td>", esc(c));
                }
            }
        }
        let _ = writeln!(html, "</tr>");
        let _ = writeln!(md, "| {} |", r.iter().map(|c| md_cell(c)).collect::<Vec<_>>().join(" | "));
    }
    let _ = writeln!(html, "</table>");
    let _ = writeln!(md);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::{Plot, Series};
    use crate::report::Comparison;

    #[test]
    fn html_and_md_link_copied_figures_and_open_with_the_summary() {
        let d = tempfile::tempdir().unwrap();
        let stage_dir = d.path().join("stage");
        std::fs::create_dir_all(stage_dir.join("sub")).unwrap();
        Plot::new("p", "x", "y").with(Series::line("l", vec![0.0, 1.0], vec![0.0, 1.0])).save(&stage_dir.join("fig")).unwrap();
        // A raster with no SVG beside it (maps, pole figures).
        crate::plot::write_rgb_png(&stage_dir.join("sub/map.png"), 4, 3, &[200u8; 36]).unwrap();
        let scene = Scene::parse(
            "[scene]\nname = \"r\"\nstages = [\"report\"]\n",
            Path::new("pipeline/r.toml"),
            d.path(),
            &["report"],
        )
        .unwrap();
        let sec = Section {
            stage: "elastic".into(),
            title: "elastic constants".into(),
            dir: stage_dir.clone(),
            blocks: vec![
                Block::Comparisons {
                    caption: "constants".into(),
                    rows: vec![
                        Comparison::new("C11", "GPa", 210.0, Some(200.0), "seed Table 7").pm(1.5),
                        Comparison::new("C12", "GPa", 151.0, Some(150.0), "seed Table 7; within 5 %").within(0.05),
                        Comparison::new("C44", "GPa", 120.0, Some(100.0), "seed Table 7; within 5 %").within(0.05),
                        Comparison::new("ν", "", 0.3, None, "no measurement").within(0.1),
                    ],
                },
                Block::Image { path: "fig.png".into(), caption: "a <fit>".into() },
                Block::Image { path: "sub/map.png".into(), caption: "map".into() },
                Block::Image { path: "gone.png".into(), caption: "lost".into() },
                Block::Warning("extrapolated".into()),
            ],
        };
        let timings = vec![StageTiming { stage: "elastic".into(), wall_s: 1.25, threads: 2 }];
        let cfg = Configured { params: serde_json::json!({}), inputs: vec![] };
        let out = d.path().join("out");
        render(&scene, &[sec], &timings, &cfg, &out).unwrap();
        let html = std::fs::read_to_string(out.join("index.html")).unwrap();
        assert!(!html.contains("base64"), "figures are linked, not embedded");
        let svg_smaller = std::fs::metadata(stage_dir.join("fig.svg")).unwrap().len() < std::fs::metadata(stage_dir.join("fig.png")).unwrap().len();
        let shown = if svg_smaller { "img/elastic/fig.svg" } else { "img/elastic/fig.png" };
        assert!(html.contains(&format!("<img src=\"{shown}\"")), "{html}");
        assert_eq!(std::fs::read(out.join(shown)).unwrap(), std::fs::read(stage_dir.join(shown.trim_start_matches("img/elastic/"))).unwrap());
        assert!(out.join("img/elastic/fig.png").exists(), "the full-resolution PNG is kept");
        assert!(html.contains("<img src=\"img/elastic/sub/map.png\""), "{html}");
        assert!(html.contains("figure missing: gone.png"), "a missing figure is a warning, not a broken link");
        assert!(html.contains("+5.00 %") && html.contains("210.0 ± 1.5"));
        assert!(html.contains("a &lt;fit&gt;"), "captions are escaped");
        // The summary comes first and holds only the rows with a tolerance.
        let sum = html.find("id=\"summary\"").unwrap();
        assert!(sum < html.find("Run time per stage").unwrap() && sum < html.find("id=\"elastic\"").unwrap());
        assert!(html.contains("1 of 3 results with a tolerance match their reference, 1 differ, 1 have no reference value."), "{html}");
        assert!(html.contains("<td class=\"ok\">matches (≤ 5 %)</td>"), "{html}");
        assert!(html.contains("<td class=\"bad\">differs (&gt; 5 %)</td>"), "{html}");
        assert!(html.contains("<td class=\"na\">no reference (tolerance 10 %)</td>"), "{html}");
        let md = std::fs::read_to_string(out.join("report.md")).unwrap();
        assert!(md.contains("| C11 | GPa | 210.0 ± 1.5 | 200.0 | +5.00 % | seed Table 7 |"), "{md}");
        assert!(md.contains("| elastic | C12 | 151.0 GPa | 150.0 GPa | +0.67 % | ✅ matches (≤ 5 %) | seed Table 7; within 5 % |"), "{md}");
        assert!(md.contains("| elastic | C44 | 120.0 GPa | 100.0 GPa | +20.00 % | ❌ **differs (> 5 %)** |"), "{md}");
        assert!(!md.contains("| elastic | C11 |"), "a row without a tolerance stays out of the summary");
        assert!(md.find("## Summary").unwrap() < md.find("## elastic").unwrap());
        assert!(md.contains("| elastic | 1.25 | 2 |"));
        let img = md.split("](img/").nth(1).unwrap().split(')').next().unwrap();
        assert!(out.join("img").join(img).exists());
    }

    #[test]
    fn tolerances_print_without_trailing_zeros() {
        assert_eq!(pct(0.05), "5 %");
        assert_eq!(pct(0.005), "0.5 %");
        assert_eq!(pct(0.125), "12.5 %");
        assert_eq!(url("img/a b/ν.png"), "img/a%20b/%CE%BD.png");
    }
}
