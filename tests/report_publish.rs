//! The published report: figures copied into `reports/<scene>/img/` and linked (every
//! link resolves to a real PNG or SVG), `index.html` small whatever the figures weigh,
//! stale figures removed on republishing, the summary of verdicts at the top, the
//! upstream line under each stage heading, and (with a headless Chromium on PATH) a page
//! that renders.

#[path = "common/report_check.rs"]
mod report_check;

use std::fs;
use std::path::Path;

use matpipe::pipeline::{normalise, Configured, Dep, Engine, ReportContext, RunContext, RunOptions, Scene, Stage};
use matpipe::plot::{write_rgb_png, Plot, Series};
use matpipe::report::{Block, Comparison};
use matpipe::Result;
use serde::{Deserialize, Serialize};

/// `figs`: `plots` line plots (PNG + SVG each), a raster map of `map_px` × `map_px`
/// pixels of noise (PNG only), and two compared values: one within its tolerance, one not.
struct Figs;
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
struct FigsP {
    plots: usize,
    map_px: u32,
}
impl Default for FigsP {
    fn default() -> Self {
        FigsP { plots: 2, map_px: 64 }
    }
}
impl Stage for Figs {
    fn name(&self) -> &'static str {
        "figs"
    }
    fn summary(&self) -> &'static str {
        "figures"
    }
    fn deps(&self) -> &'static [Dep] {
        &[]
    }
    fn configure(&self, scene: &Scene) -> Result<Configured> {
        let p: FigsP = scene.section("figs")?;
        Ok(Configured { params: normalise(&p), inputs: vec![] })
    }
    fn run(&self, cfg: &Configured, ctx: &mut RunContext<'_>) -> Result<()> {
        let p: FigsP = serde_json::from_value(cfg.params.clone()).unwrap();
        for i in 0..p.plots {
            let x: Vec<f64> = (0..200).map(|k| k as f64 / 20.0).collect();
            let y: Vec<f64> = x.iter().map(|x| (x * (1.0 + i as f64)).sin()).collect();
            Plot::new(&format!("plot {i}"), "x", "y").with(Series::line("sine", x, y)).save(&ctx.out_dir.join(format!("plot_{i}")))?;
        }
        // Noise: incompressible, so the PNG weighs about 3·px² bytes.
        let n = (p.map_px * p.map_px * 3) as usize;
        let mut s: u64 = 0x9e37_79b9_7f4a_7c15;
        let rgb: Vec<u8> = (0..n)
            .map(|_| {
                s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                (s >> 56) as u8
            })
            .collect();
        fs::create_dir_all(ctx.out_dir.join("maps")).unwrap();
        write_rgb_png(&ctx.out_dir.join("maps/noise map.png"), p.map_px, p.map_px, &rgb)?;
        fs::write(ctx.out_dir.join("results.json"), format!("{{\"plots\": {}}}", p.plots)).unwrap();
        Ok(())
    }
    fn report(&self, ctx: &ReportContext<'_>) -> Result<Vec<Block>> {
        let v: serde_json::Value = serde_json::from_str(&fs::read_to_string(ctx.out_dir.join("results.json")).unwrap()).unwrap();
        let mut b = vec![Block::Comparisons {
            caption: "moduli".into(),
            rows: vec![
                Comparison::new("E", "GPa", 203.0, Some(200.0), "handbook; within 5 %").within(0.05),
                Comparison::new("G", "GPa", 90.0, Some(78.0), "handbook; within 5 %").within(0.05),
                Comparison::new("ν", "", 0.29, Some(0.3), "handbook (no tolerance)"),
            ],
        }];
        for i in 0..v["plots"].as_u64().unwrap() {
            b.push(Block::Image { path: format!("plot_{i}.png").into(), caption: format!("plot {i}") });
        }
        b.push(Block::Image { path: "maps/noise map.png".into(), caption: "a raster map".into() });
        Ok(b)
    }
}

/// `user`: takes `figs` (optional) and `absent` (optional, never in the scene).
struct User;
impl Stage for User {
    fn name(&self) -> &'static str {
        "user"
    }
    fn summary(&self) -> &'static str {
        "downstream"
    }
    fn deps(&self) -> &'static [Dep] {
        &[Dep { stage: "figs", required: false }, Dep { stage: "absent", required: false }]
    }
    fn configure(&self, _scene: &Scene) -> Result<Configured> {
        Ok(Configured { params: serde_json::json!({}), inputs: vec![] })
    }
    fn run(&self, _cfg: &Configured, ctx: &mut RunContext<'_>) -> Result<()> {
        fs::write(ctx.out_dir.join("seen.txt"), format!("{:?}", ctx.upstream.keys().collect::<Vec<_>>())).unwrap();
        Ok(())
    }
    fn report(&self, _ctx: &ReportContext<'_>) -> Result<Vec<Block>> {
        Ok(vec![Block::Text("user ran".into())])
    }
}

/// `absent`: registered, never listed.
struct Absent;
impl Stage for Absent {
    fn name(&self) -> &'static str {
        "absent"
    }
    fn summary(&self) -> &'static str {
        "not in the scene"
    }
    fn deps(&self) -> &'static [Dep] {
        &[]
    }
    fn configure(&self, _scene: &Scene) -> Result<Configured> {
        Ok(Configured { params: serde_json::json!({}), inputs: vec![] })
    }
    fn run(&self, _cfg: &Configured, _ctx: &mut RunContext<'_>) -> Result<()> {
        Ok(())
    }
    fn report(&self, _ctx: &ReportContext<'_>) -> Result<Vec<Block>> {
        Ok(vec![])
    }
}

fn registry() -> Vec<Box<dyn Stage>> {
    vec![Box::new(Figs), Box::new(Absent), Box::new(User), Box::new(matpipe::report::ReportStage)]
}

fn run(root: &Path, figs: &str) {
    fs::create_dir_all(root.join("pipeline")).unwrap();
    fs::write(root.join("pipeline/t.toml"), format!("[scene]\nname = \"t\"\nstages = [\"figs\", \"user\", \"report\"]\n\n[figs]\n{figs}\n")).unwrap();
    let reg = registry();
    let names: Vec<&str> = reg.iter().map(|s| s.name()).collect();
    let scene = Scene::load(&root.join("pipeline/t.toml"), root, &names).unwrap();
    let mut e = Engine::new(scene, &reg).unwrap();
    e.quiet = true;
    let s = e.run(&RunOptions::default()).unwrap();
    assert!(!s.failed(), "{:?}", s.stages);
}

fn files_under(dir: &Path) -> Vec<String> {
    matpipe::io::list_files(dir).unwrap().into_iter().map(|p| p.to_string_lossy().replace('\\', "/")).collect()
}

#[test]
fn every_link_of_the_published_report_is_a_real_figure_and_the_page_renders() {
    let d = tempfile::tempdir().unwrap();
    run(d.path(), "plots = 2");
    let rep = d.path().join("reports/t");
    let linked = report_check::check_report(&rep);
    // Each plot shown as the smaller of its SVG and PNG, the PNG always there in full.
    for i in 0..2 {
        let (png, svg) = (d.path().join(format!("runs/t/figs/plot_{i}.png")), d.path().join(format!("runs/t/figs/plot_{i}.svg")));
        let shown = if fs::metadata(&svg).unwrap().len() < fs::metadata(&png).unwrap().len() { "svg" } else { "png" };
        assert!(linked.contains(&format!("img/figs/plot_{i}.{shown}")), "{linked:?}");
        assert_eq!(fs::read(rep.join(format!("img/figs/plot_{i}.png"))).unwrap(), fs::read(&png).unwrap(), "full-resolution PNG");
    }
    assert!(linked.contains(&"img/figs/maps/noise%20map.png".to_string()), "{linked:?}");
    // img/ holds exactly what the documents link.
    let mut on_disk: Vec<String> = files_under(&rep.join("img")).into_iter().map(|f| format!("img/{}", f.replace(' ', "%20"))).collect();
    on_disk.sort();
    assert_eq!(on_disk, linked);
    // The run's own copy (runs/t/report) is what was published.
    assert_eq!(fs::read(rep.join("index.html")).unwrap(), fs::read(d.path().join("runs/t/report/index.html")).unwrap());
    report_check::browser_check(&rep.join("index.html"), &d.path().join("shot.png"));
}

#[test]
fn index_stays_small_when_the_figures_are_large() {
    let d = tempfile::tempdir().unwrap();
    // A 1400 × 1400 noise map: a 5.9 MB PNG, 7.8 MB as base64.
    run(d.path(), "plots = 1\nmap_px = 1400");
    let rep = d.path().join("reports/t");
    let png = fs::metadata(rep.join("img/figs/maps/noise map.png")).unwrap().len();
    assert!(png > 5_000_000, "{png}");
    report_check::check_report(&rep);
    let html = fs::metadata(rep.join("index.html")).unwrap().len();
    assert!(html < 100_000, "index.html {html} bytes");
}

#[test]
fn republishing_removes_the_figures_the_new_report_no_longer_links() {
    let d = tempfile::tempdir().unwrap();
    run(d.path(), "plots = 3");
    let rep = d.path().join("reports/t");
    assert!(rep.join("img/figs/plot_2.png").exists());
    // An earlier layout's figure (one file per block index).
    fs::write(rep.join("img/figs_4_plot_2.png"), b"\x89PNG old").unwrap();
    run(d.path(), "plots = 1");
    let linked = report_check::check_report(&rep);
    assert!(!rep.join("img/figs/plot_1.png").exists() && !rep.join("img/figs/plot_2.svg").exists());
    assert!(!rep.join("img/figs_4_plot_2.png").exists());
    let html = fs::read_to_string(rep.join("index.html")).unwrap();
    assert!(!html.contains("plot_1") && !html.contains("plot 2"), "{html}");
    assert_eq!(files_under(&rep.join("img")).len(), linked.len(), "{linked:?}");
}

#[test]
fn summary_at_the_top_gives_each_row_with_a_tolerance_its_verdict() {
    let d = tempfile::tempdir().unwrap();
    run(d.path(), "plots = 1");
    let html = fs::read_to_string(d.path().join("reports/t/index.html")).unwrap();
    let top = html.find("id=\"summary\"").expect("summary");
    assert!(top < html.find("Run time per stage").unwrap() && top < html.find("id=\"figs\"").unwrap());
    assert!(html.contains("1 of 2 results with a tolerance match their reference, 1 differ, 0 have no reference value."), "{html}");
    let row = |q: &str| {
        let i = html.find(&format!("<tr><td><a href=\"#figs\">figs</a></td><td>{q}</td>")).unwrap_or_else(|| panic!("no summary row {q}: {html}"));
        html[i..i + html[i..].find("</tr>").unwrap()].to_string()
    };
    let e = row("E");
    assert!(e.contains("<td>203.0 GPa</td><td>200.0 GPa</td><td>+1.50 %</td><td class=\"ok\">matches (≤ 5 %)</td>"), "{e}");
    let g = row("G");
    assert!(g.contains("<td>+15.38 %</td><td class=\"bad\">differs (&gt; 5 %)</td>"), "{g}");
    assert!(!html.contains("<td>ν</td><td>0.2900"), "a row without a tolerance stays out of the summary");
    let md = fs::read_to_string(d.path().join("reports/t/report.md")).unwrap();
    assert!(md.contains("| figs | E | 203.0 GPa | 200.0 GPa | +1.50 % | ✅ matches (≤ 5 %) | handbook; within 5 % |"), "{md}");
    assert!(md.contains("| figs | G | 90.00 GPa | 78.00 GPa | +15.38 % | ❌ **differs (> 5 %)** | handbook; within 5 % |"), "{md}");
    assert!(md.find("## Summary").unwrap() < md.find("## Run time per stage").unwrap());
    assert!(md.find("## Run time per stage").unwrap() < md.find("## figs").unwrap());
}

#[test]
fn each_section_names_its_upstream_stages_and_whether_the_scene_has_them() {
    let d = tempfile::tempdir().unwrap();
    run(d.path(), "plots = 1");
    let md = fs::read_to_string(d.path().join("reports/t/report.md")).unwrap();
    let user = &md[md.find("## user").unwrap()..];
    assert!(user.contains("Upstream: figs (optional, used), absent (optional, not in this scene)."), "{user}");
    let figs = &md[md.find("## figs").unwrap()..md.find("## user").unwrap()];
    assert!(figs.contains("Upstream: none"), "{figs}");
    assert!(!md.contains("## absent"));
    // What the line says is what the stage was given.
    assert_eq!(fs::read_to_string(d.path().join("runs/t/user/seen.txt")).unwrap(), "[\"figs\"]");
}
