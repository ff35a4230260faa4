//! Rendering sections to `index.html` and `report.md`.

use std::fmt::Write as _;
use std::path::Path;

use base64::Engine as _;

use super::{fmt_sig, Block, Comparison, Section, StageTiming};
use crate::error::{Error, Result};
use crate::io::atomic_write;
use crate::pipeline::{Configured, Scene};

fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

fn md_cell(s: &str) -> String {
    s.replace('|', "\\|").replace('\n', " ")
}

fn comparison_cells(c: &Comparison) -> Vec<String> {
    let val = match c.uncertainty {
        Some(u) => format!("{} ± {}", fmt_sig(c.value, 4), fmt_sig(u, 2)),
        None => fmt_sig(c.value, 4),
    };
    let r = c.reference.map(|r| fmt_sig(r, 4)).unwrap_or_else(|| "—".into());
    let e = c.rel_err().map(|e| format!("{:+.2} %", 100.0 * e)).unwrap_or_else(|| "—".into());
    vec![c.quantity.clone(), c.unit.clone(), val, r, e, c.source.clone()]
}

const COMP_HEADER: [&str; 6] = ["quantity", "unit", "matpipe", "reference", "rel. error", "reference source"];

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
img{{max-width:100%;border:1px solid #ddd}}figcaption{{font-size:90%;color:#555}}\
</style></head><body>\n<h1>{t}</h1>\n",
        t = esc(&title)
    );
    let _ = writeln!(md, "# {title}\n");
    let meta = format!(
        "Scene `{}` ({}), material: {}, target temperature {} K, seed {}, matpipe {}.",
        scene.name,
        scene.file.display(),
        if scene.meta.material.is_empty() { "—" } else { &scene.meta.material },
        fmt_sig(scene.meta.temperature_K, 5),
        scene.meta.seed,
        crate::pipeline::VERSION
    );
    let _ = writeln!(html, "<p>{}</p>", esc(&meta));
    let _ = writeln!(md, "{meta}\n");
    if !scene.meta.description.is_empty() {
        let _ = writeln!(html, "<p>{}</p>", esc(&scene.meta.description));
        let _ = writeln!(md, "{}\n", scene.meta.description);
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

    for sec in sections {
        let _ = writeln!(html, "<h2 id=\"{}\">{} — {}</h2>", esc(&sec.stage), esc(&sec.stage), esc(&sec.title));
        let _ = writeln!(md, "## {} — {}\n", sec.stage, sec.title);
        for (bi, b) in sec.blocks.iter().enumerate() {
            match b {
                Block::Heading(h) => {
                    let _ = writeln!(html, "<h3>{}</h3>", esc(h));
                    let _ = writeln!(md, "### {h}\n");
                }
                Block::Text(t) => {
                    let _ = writeln!(html, "<p>{}</p>", esc(t));
                    let _ = writeln!(md, "{t}\n");
                }
                Block::Warning(t) => {
                    let _ = writeln!(html, "<p class=\"warn\">⚠ {}</p>", esc(t));
                    let _ = writeln!(md, "> **Warning:** {t}\n");
                }
                Block::Table { caption, header, rows } => {
                    table(&mut html, &mut md, caption, header, rows);
                }
                Block::Comparisons { caption, rows } => {
                    let header: Vec<String> = COMP_HEADER.iter().map(|s| s.to_string()).collect();
                    let rows: Vec<Vec<String>> = rows.iter().map(comparison_cells).collect();
                    table(&mut html, &mut md, caption, &header, &rows);
                }
                Block::Image { path, caption } => {
                    let full = if path.is_absolute() { path.clone() } else { sec.dir.join(path) };
                    let bytes = std::fs::read(&full).map_err(|e| Error::io(&full, e))?;
                    let b64 = base64::engine::general_purpose::STANDARD.encode(&bytes);
                    let _ = writeln!(
                        html,
                        "<figure><img src=\"data:image/png;base64,{b64}\" alt=\"{c}\"><figcaption>{c}</figcaption></figure>",
                        c = esc(caption)
                    );
                    let fname = format!(
                        "{}_{bi}_{}",
                        sec.stage,
                        full.file_name().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default()
                    );
                    atomic_write(&out_dir.join("img").join(&fname), &bytes)?;
                    let _ = writeln!(md, "![{}](img/{fname})\n\n*{}*\n", md_cell(caption), caption);
                }
            }
        }
    }
    let _ = writeln!(html, "</body></html>");
    atomic_write(&out_dir.join("report.md"), md.as_bytes())?;
    atomic_write(&out_dir.join("index.html"), html.as_bytes())
}

fn table(html: &mut String, md: &mut String, caption: &str, header: &[String], rows: &[Vec<String>]) {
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
    for r in rows {
        let _ = write!(html, "<tr>");
        for c in r {
            let _ = write!(html, "<td>{}</td>", esc(c));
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
    fn html_is_self_contained_and_md_has_errors_and_images() {
        let d = tempfile::tempdir().unwrap();
        let stage_dir = d.path().join("stage");
        std::fs::create_dir_all(&stage_dir).unwrap();
        Plot::new("p", "x", "y").with(Series::line("l", vec![0.0, 1.0], vec![0.0, 1.0])).save(&stage_dir.join("fig")).unwrap();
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
                    rows: vec![Comparison::new("C11", "GPa", 210.0, Some(200.0), "seed Table 7").pm(1.5)],
                },
                Block::Image { path: "fig.png".into(), caption: "a <fit>".into() },
                Block::Warning("extrapolated".into()),
            ],
        };
        let timings = vec![StageTiming { stage: "elastic".into(), wall_s: 1.25, threads: 2 }];
        let cfg = Configured { params: serde_json::json!({}), inputs: vec![] };
        let out = d.path().join("out");
        render(&scene, &[sec], &timings, &cfg, &out).unwrap();
        let html = std::fs::read_to_string(out.join("index.html")).unwrap();
        assert!(html.contains("data:image/png;base64,iVBOR"), "PNG must be embedded");
        assert!(html.contains("+5.00 %") && html.contains("210.0 ± 1.5"));
        assert!(html.contains("a &lt;fit&gt;"), "captions are escaped");
        let md = std::fs::read_to_string(out.join("report.md")).unwrap();
        assert!(md.contains("| C11 | GPa | 210.0 ± 1.5 | 200.0 | +5.00 % | seed Table 7 |"), "{md}");
        assert!(md.contains("| elastic | 1.25 | 2 |"));
        let img = md.split("](img/").nth(1).unwrap().split(')').next().unwrap();
        assert!(out.join("img").join(img).exists());
    }
}
