//! Checks of a published report folder shared by the report tests: every link of
//! `index.html` and `report.md` resolves to a real figure, the page is small, and (when a
//! headless Chromium is on PATH) it renders to a non-blank screenshot.

#![allow(dead_code)]

use std::fs;
use std::path::{Component, Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Most a published `index.html` may weigh.
pub const MAX_INDEX_BYTES: u64 = 5 * 1024 * 1024;

fn decode_percent(s: &str) -> String {
    let b = s.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' && i + 2 < b.len() {
            if let Ok(v) = u8::from_str_radix(&s[i + 1..i + 3], 16) {
                out.push(v);
                i += 3;
                continue;
            }
        }
        out.push(b[i]);
        i += 1;
    }
    String::from_utf8(out).expect("link is UTF-8")
}

fn unescape_html(s: &str) -> String {
    s.replace("&quot;", "\"").replace("&lt;", "<").replace("&gt;", ">").replace("&amp;", "&")
}

/// The values of every `attr="..."` in `html`.
pub fn attr_values(html: &str, attr: &str) -> Vec<String> {
    let pat = format!(" {attr}=\"");
    let mut v = Vec::new();
    let mut rest = html;
    while let Some(i) = rest.find(&pat) {
        rest = &rest[i + pat.len()..];
        let end = rest.find('"').expect("unterminated attribute");
        v.push(unescape_html(&rest[..end]));
        rest = &rest[end..];
    }
    v
}

/// Image targets of markdown `![..](target)`.
pub fn md_images(md: &str) -> Vec<String> {
    let mut v = Vec::new();
    let mut rest = md;
    while let Some(i) = rest.find("](") {
        let before = &rest[..i];
        rest = &rest[i + 2..];
        if before.rfind("![").is_none() {
            continue;
        }
        let end = rest.find(')').expect("unterminated link");
        v.push(rest[..end].to_string());
    }
    v
}

/// What a linked file is by its first bytes.
pub fn kind(bytes: &[u8]) -> Option<&'static str> {
    if bytes.starts_with(b"\x89PNG\r\n\x1a\n") {
        return Some("png");
    }
    let head = String::from_utf8_lossy(&bytes[..bytes.len().min(1024)]).to_string();
    let t = head.trim_start();
    if (t.starts_with("<svg") || t.starts_with("<?xml")) && head.contains("<svg") {
        return Some("svg");
    }
    None
}

/// Resolve a relative link inside `dir`, refusing absolute paths and `..`.
fn resolve(dir: &Path, link: &str) -> PathBuf {
    let rel = PathBuf::from(decode_percent(link));
    assert!(
        rel.components().all(|c| matches!(c, Component::Normal(_))),
        "link {link} leaves the report folder"
    );
    dir.join(rel)
}

fn check_file(dir: &Path, link: &str, from: &str) -> PathBuf {
    let p = resolve(dir, link);
    let bytes = fs::read(&p).unwrap_or_else(|e| panic!("{from} links {link}: {} unreadable ({e})", p.display()));
    assert!(!bytes.is_empty(), "{from} links {link}: empty file");
    let ext = p.extension().map(|e| e.to_string_lossy().to_lowercase()).unwrap_or_default();
    let k = kind(&bytes).unwrap_or_else(|| panic!("{from} links {link}: neither PNG nor SVG by its first bytes"));
    assert_eq!(k, ext, "{from} links {link}: a {k} file named .{ext}");
    p
}

/// Check every `<img src>`, every `href` and every markdown image of the report in
/// `dir`; returns the distinct image files linked (report-relative).
pub fn check_report(dir: &Path) -> Vec<String> {
    let index = dir.join("index.html");
    let size = fs::metadata(&index).expect("index.html").len();
    assert!(size < MAX_INDEX_BYTES, "index.html is {size} bytes (limit {MAX_INDEX_BYTES})");
    let html = fs::read_to_string(&index).unwrap();
    assert!(!html.contains("data:image"), "figures must be linked, not embedded");
    let ids: Vec<String> = attr_values(&html, "id");
    let mut linked = Vec::new();
    for src in attr_values(&html, "src") {
        check_file(dir, &src, "index.html <img src>");
        linked.push(src);
    }
    for href in attr_values(&html, "href") {
        if let Some(anchor) = href.strip_prefix('#') {
            assert!(ids.iter().any(|i| i == anchor), "index.html links #{anchor}, which no element has as id");
            continue;
        }
        assert!(!href.contains("://"), "index.html links outside the report: {href}");
        check_file(dir, &href, "index.html <a href>");
        linked.push(href);
    }
    let md = fs::read_to_string(dir.join("report.md")).unwrap();
    for img in md_images(&md) {
        check_file(dir, &img, "report.md");
        linked.push(img);
    }
    linked.sort();
    linked.dedup();
    linked
}

/// A headless Chromium on PATH, if any.
pub fn browser() -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    for name in ["chromium", "chromium-browser"] {
        for d in std::env::split_paths(&path) {
            let p = d.join(name);
            if p.is_file() {
                return Some(p);
            }
        }
    }
    None
}

/// Render `index` with a headless Chromium into `shot` and check that the screenshot
/// is a PNG that is not blank. Returns `false` (and says so) when no browser is on PATH.
pub fn browser_check(index: &Path, shot: &Path) -> bool {
    let Some(chrome) = browser() else {
        println!("browser check skipped: neither `chromium` nor `chromium-browser` is on PATH (links checked by file instead)");
        return false;
    };
    let index = index.canonicalize().unwrap();
    let profile = shot.with_extension("profile");
    let mut child = Command::new(&chrome)
        .args(["--headless", "--disable-gpu", "--no-sandbox", "--disable-dev-shm-usage", "--hide-scrollbars"])
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg(format!("--screenshot={}", shot.display()))
        .arg("--window-size=1280,2000")
        .arg(format!("file://{}", index.display()))
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start chromium");
    let t0 = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if t0.elapsed() > Duration::from_secs(90) {
            let _ = child.kill();
            panic!("{} did not finish rendering {} in 90 s", chrome.display(), index.display());
        }
        std::thread::sleep(Duration::from_millis(100));
    };
    let mut err = String::new();
    if let Some(mut e) = child.stderr.take() {
        use std::io::Read;
        let _ = e.read_to_string(&mut err);
    }
    assert!(status.success() || shot.exists(), "{} failed ({status}): {err}", chrome.display());
    let bytes = fs::read(shot).unwrap_or_else(|e| panic!("no screenshot {} ({e}); chromium said: {err}", shot.display()));
    let dec = png::Decoder::new(std::io::Cursor::new(bytes));
    let mut reader = dec.read_info().expect("screenshot is a PNG");
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).expect("screenshot decodes");
    let px = info.color_type.samples();
    let data = &buf[..info.buffer_size()];
    assert!(info.width >= 1000 && info.height >= 1000, "screenshot {}×{}", info.width, info.height);
    // Not blank: a real share of the pixels differs from the page background (the first pixel).
    let bg = &data[..px];
    let differing = data.chunks(px).filter(|p| p[..3.min(px)] != bg[..3.min(px)]).count();
    let share = differing as f64 / (info.width as f64 * info.height as f64);
    assert!(share > 0.005, "screenshot is blank: {:.3} % of the pixels differ from the background", 100.0 * share);
    println!("browser check: {} rendered {} ({}×{}, {:.1} % non-background)", chrome.display(), index.display(), info.width, info.height, 100.0 * share);
    true
}
