//! Every reader under a seeded mutation harness: scenes, tensile curve files, `.ang`,
//! `.ctf`, `.cpr/.crc`, `vasprun.xml`, `OUTCAR`, LAMMPS logs and the DEM assembly
//! folders.
//!
//! Each reader starts from valid seed inputs (from `data/` or written here) and reads,
//! through its real path entry point, files mutated by a fixed-seed generator: byte
//! flips and random bytes, truncation, line duplication, deletion and swaps, numbers
//! replaced by huge, negative, NaN, infinite or subnormal values, header counts set to
//! 10¹², a byte-order mark, CRLF line ends, NUL bytes and invalid UTF-8. Every case must
//!
//! * not panic (`catch_unwind`),
//! * finish within [`CASE_LIMIT`] (a watchdog fails a case that hangs),
//! * allocate no single block above [`ALLOC_CAP`] (a counting global allocator; a
//!   header claiming 10¹² points must be refused before anything is allocated for it),
//! * and, when it fails, fail with a message naming the file read and a place in it
//!   (a line, a field or a key).
//!
//! The case counts are fixed (deterministic); `MATPIPE_FUZZ_SCALE=10` runs ten times as
//! many. A failing input is written to `target/fuzz-failures/` for replay.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::fs;
use std::io::Write;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use matpipe::elastic::vasp;
use matpipe::micro::ebsd;
use matpipe::pipeline::{registry, Scene, Stage};
use matpipe::tensile::reader::{load_curve, ColumnSpec};
use matpipe::xcheck::lammps::Log;

/// Longest a single case may take.
const CASE_LIMIT: Duration = Duration::from_secs(1);
/// Largest single allocation a case may make (the seeds are a few kB; a reader that
/// trusts a header's count asks for terabytes).
const ALLOC_CAP: usize = 256 << 20;
/// A case that has not returned after this long is reported as hanging.
const HANG: Duration = Duration::from_secs(20);

// ---------------------------------------------------------------------------------
// The counting allocator.

struct Counting;

thread_local! {
    static PEAK: Cell<usize> = const { Cell::new(0) };
    static CASE: Cell<u64> = const { Cell::new(u64::MAX) };
}
/// Largest request seen on any thread (polars reads on its own pool).
static MAX_ANY: AtomicUsize = AtomicUsize::new(0);

fn note(size: usize) {
    let _ = PEAK.try_with(|p| {
        if size > p.get() {
            p.set(size)
        }
    });
    MAX_ANY.fetch_max(size, Ordering::Relaxed);
    if size > ALLOC_CAP {
        // No allocation here: the message is assembled on the stack. The allocation
        // itself goes ahead (it may abort the process, which this line then explains).
        let mut buf = [0u8; 96];
        let head = b"fuzz_readers: allocation of ";
        buf[..head.len()].copy_from_slice(head);
        let mut n = head.len();
        n += write_u64(&mut buf[n..], size as u64);
        let mid = b" B in case ";
        buf[n..n + mid.len()].copy_from_slice(mid);
        n += mid.len();
        n += write_u64(&mut buf[n..], CASE.try_with(|c| c.get()).unwrap_or(u64::MAX));
        buf[n] = b'\n';
        let _ = std::io::stderr().write_all(&buf[..n + 1]);
    }
}

fn write_u64(out: &mut [u8], mut v: u64) -> usize {
    let mut d = [0u8; 20];
    let mut k = 0;
    loop {
        d[k] = b'0' + (v % 10) as u8;
        k += 1;
        v /= 10;
        if v == 0 {
            break;
        }
    }
    for i in 0..k {
        out[i] = d[k - 1 - i];
    }
    k
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        note(l.size());
        System.alloc(l)
    }
    unsafe fn alloc_zeroed(&self, l: Layout) -> *mut u8 {
        note(l.size());
        System.alloc_zeroed(l)
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, new: usize) -> *mut u8 {
        note(new);
        System.realloc(p, l, new)
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        System.dealloc(p, l)
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

// ---------------------------------------------------------------------------------
// Mutations.

/// Values a number is replaced by.
const SPECIAL: &[&str] = &[
    "1e12",
    "1000000000000",
    "-1",
    "-1e300",
    "NaN",
    "nan",
    "inf",
    "-inf",
    "1e309",
    "0",
    "-0",
    "4294967296",
    "18446744073709551616",
    "9223372036854775807",
    "2.5e-320",
    "99999999999999999999999999",
];

/// Byte sequences that are not UTF-8.
const INVALID_UTF8: &[&[u8]] = &[b"\xff", b"\xfe", b"\x80", b"\xc0\xaf", b"\xed\xa0\x80", b"\xf4\x90\x80\x80", b"\xe2\x82"];

/// Spans of number tokens (`[+-]?d+(.d*)?([eE][+-]?d+)?`, not inside a word).
fn numbers(b: &[u8]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let word_before = i > 0 && (b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_' || b[i - 1] == b'.');
        let start = i;
        let mut j = i;
        if j < b.len() && (b[j] == b'-' || b[j] == b'+') {
            j += 1;
        }
        let d0 = j;
        while j < b.len() && b[j].is_ascii_digit() {
            j += 1;
        }
        if j > d0 && !word_before {
            if j < b.len() && b[j] == b'.' {
                j += 1;
                while j < b.len() && b[j].is_ascii_digit() {
                    j += 1;
                }
            }
            if j + 1 < b.len() && (b[j] == b'e' || b[j] == b'E') && (b[j + 1].is_ascii_digit() || b[j + 1] == b'-' || b[j + 1] == b'+') {
                j += 2;
                while j < b.len() && b[j].is_ascii_digit() {
                    j += 1;
                }
            }
            out.push((start, j));
            i = j;
        } else {
            i = start + 1;
        }
    }
    out
}

/// Line spans, each with its terminator.
fn lines(b: &[u8]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut s = 0;
    for (i, &c) in b.iter().enumerate() {
        if c == b'\n' {
            out.push((s, i + 1));
            s = i + 1;
        }
    }
    if s < b.len() {
        out.push((s, b.len()));
    }
    out
}

fn find(hay: &[u8], needle: &[u8]) -> Vec<usize> {
    if needle.is_empty() || hay.len() < needle.len() {
        return vec![];
    }
    (0..=hay.len() - needle.len()).filter(|&i| &hay[i..i + needle.len()] == needle).collect()
}

/// Apply one to three mutations; `counts` are the reader's header-count keys.
fn mutate(rng: &mut ChaCha8Rng, input: &[u8], counts: &[&str]) -> (Vec<u8>, Vec<String>) {
    let mut b = input.to_vec();
    let mut ops = Vec::new();
    for _ in 0..rng.gen_range(1..=3) {
        let len = b.len();
        let pos = if len == 0 { 0 } else { rng.gen_range(0..len) };
        match rng.gen_range(0..13) {
            0 if len > 0 => {
                b[pos] ^= 1 << rng.gen_range(0..8);
                ops.push(format!("flip bit of byte {pos}"));
            }
            1 if len > 0 => {
                b[pos] = rng.gen();
                ops.push(format!("random byte {pos}"));
            }
            2 => {
                b.truncate(pos);
                ops.push(format!("truncate at {pos}"));
            }
            3 => {
                let ls = lines(&b);
                if !ls.is_empty() {
                    let (s, e) = ls[rng.gen_range(0..ls.len())];
                    let copy = b[s..e].to_vec();
                    let k = rng.gen_range(1..=3);
                    for _ in 0..k {
                        b.splice(e..e, copy.iter().copied());
                    }
                    ops.push(format!("duplicate line at byte {s} ×{k}"));
                }
            }
            4 => {
                let ls = lines(&b);
                if !ls.is_empty() {
                    let (s, e) = ls[rng.gen_range(0..ls.len())];
                    b.drain(s..e);
                    ops.push(format!("delete line at byte {s}"));
                }
            }
            5 | 6 => {
                let ns = numbers(&b);
                if !ns.is_empty() {
                    let (s, e) = ns[rng.gen_range(0..ns.len())];
                    let v = SPECIAL[rng.gen_range(0..SPECIAL.len())];
                    b.splice(s..e, v.bytes());
                    ops.push(format!("number at byte {s} → {v}"));
                }
            }
            7 => {
                let hits: Vec<(usize, &str)> =
                    counts.iter().flat_map(|k| find(&b, k.as_bytes()).into_iter().map(move |i| (i + k.len(), *k))).collect();
                if !hits.is_empty() {
                    let (at, key) = hits[rng.gen_range(0..hits.len())];
                    if let Some(&(s, e)) = numbers(&b[at..]).first() {
                        b.splice(at + s..at + e, b"1000000000000".iter().copied());
                        ops.push(format!("{key} → 10^12"));
                    }
                }
            }
            8 => {
                b.splice(0..0, b"\xef\xbb\xbf".iter().copied());
                ops.push("byte-order mark".into());
            }
            9 => {
                let mut out = Vec::with_capacity(b.len() + b.len() / 8);
                for &c in &b {
                    if c == b'\n' {
                        out.push(b'\r');
                    }
                    out.push(c);
                }
                b = out;
                ops.push("CRLF".into());
            }
            10 => {
                b.insert(pos.min(b.len()), 0);
                ops.push(format!("NUL at {pos}"));
            }
            11 => {
                let bad = INVALID_UTF8[rng.gen_range(0..INVALID_UTF8.len())];
                b.splice(pos.min(b.len())..pos.min(b.len()), bad.iter().copied());
                ops.push(format!("invalid UTF-8 at {pos}"));
            }
            _ => {
                let ls = lines(&b);
                if ls.len() > 1 {
                    let (i, j) = (rng.gen_range(0..ls.len()), rng.gen_range(0..ls.len()));
                    let (i, j) = (i.min(j), i.max(j));
                    if i != j {
                        let (a, c) = (ls[i], ls[j]);
                        let mut out = b[..a.0].to_vec();
                        out.extend_from_slice(&b[c.0..c.1]);
                        out.extend_from_slice(&b[a.1..c.0]);
                        out.extend_from_slice(&b[a.0..a.1]);
                        out.extend_from_slice(&b[c.1..]);
                        b = out;
                        ops.push(format!("swap lines at bytes {} and {}", a.0, c.0));
                    }
                }
            }
        }
    }
    (b, ops)
}

// ---------------------------------------------------------------------------------
// The harness.

/// One seed: the files of one input (name in the case folder, content).
type Seed = Vec<(String, Vec<u8>)>;

/// A reader under test: its seeds, header-count keys, and how to read a case folder
/// (returning the error message, if any).
struct Target {
    name: &'static str,
    seeds: Vec<Seed>,
    counts: &'static [&'static str],
    cases: usize,
    read: fn(&Path, &Seed) -> Result<(), String>,
}

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn scale() -> f64 {
    std::env::var("MATPIPE_FUZZ_SCALE").ok().and_then(|s| s.parse().ok()).unwrap_or(1.0)
}

/// The message names one of the case's files and a place in it.
fn names_file_and_place(msg: &str, files: &[PathBuf]) -> bool {
    let file = files.iter().any(|f| msg.contains(&f.display().to_string()));
    let place = msg.contains(", line ") || msg.contains(", field `") || msg.contains(": key `");
    file && place
}

struct Outcome {
    ok: usize,
    refused: usize,
    failures: Vec<String>,
    slowest: Duration,
}

fn run(t: Target) -> Outcome {
    let cases = ((t.cases as f64) * scale()).round() as usize;
    let (tx, rx) = mpsc::channel::<Option<(usize, String)>>();
    let name = t.name;
    let worker = std::thread::spawn(move || {
        let dir = tempfile::tempdir().unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(0x6d61_7470_6970_65 ^ name.len() as u64);
        let mut out = Outcome { ok: 0, refused: 0, failures: Vec::new(), slowest: Duration::ZERO };
        for case in 0..cases {
            let seed = &t.seeds[case % t.seeds.len()];
            // Mutate one of the seed's files (the first for single-file inputs).
            let which = rng.gen_range(0..seed.len());
            let (bytes, ops) = mutate(&mut rng, &seed[which].1, t.counts);
            let mut files = seed.clone();
            files[which].1 = bytes;
            for (f, b) in &files {
                fs::write(dir.path().join(f), b).unwrap();
            }
            let _ = tx.send(Some((case, format!("{} of seed {}: {}", files[which].0, case % t.seeds.len(), ops.join("; ")))));
            CASE.with(|c| c.set(case as u64));
            PEAK.with(|p| p.set(0));
            let t0 = Instant::now();
            let r = catch_unwind(AssertUnwindSafe(|| (t.read)(dir.path(), &files)));
            let dt = t0.elapsed();
            let peak = PEAK.with(|p| p.get());
            out.slowest = out.slowest.max(dt);
            let paths: Vec<PathBuf> = files.iter().map(|(f, _)| dir.path().join(f)).collect();
            let mut fail = |why: String| {
                if out.failures.len() < 25 {
                    let keep = root().join("target/fuzz-failures");
                    let _ = fs::create_dir_all(&keep);
                    let saved = keep.join(format!("{}-{case}-{}", t.name, files[which].0));
                    let _ = fs::write(&saved, &files[which].1);
                    out.failures.push(format!("case {case} ({}): {why} [input: {}]", ops.join("; "), saved.display()));
                }
            };
            match r {
                Err(p) => {
                    let m = p.downcast_ref::<String>().cloned().or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()));
                    fail(format!("panic: {}", m.unwrap_or_default()));
                }
                Ok(Err(msg)) => {
                    out.refused += 1;
                    if !names_file_and_place(&msg, &paths) {
                        fail(format!("error without file or place: {msg}"));
                    }
                }
                Ok(Ok(())) => out.ok += 1,
            }
            if dt > CASE_LIMIT {
                fail(format!("took {:.2} s", dt.as_secs_f64()));
            }
            if peak > ALLOC_CAP {
                fail(format!("allocated a block of {peak} B"));
            }
        }
        let _ = tx.send(None);
        out
    });
    let mut current = String::new();
    loop {
        match rx.recv_timeout(HANG) {
            Ok(Some((_, what))) => current = what,
            Ok(None) => break,
            Err(mpsc::RecvTimeoutError::Timeout) => panic!("{name}: a case hangs (over {} s): {current}", HANG.as_secs()),
            Err(mpsc::RecvTimeoutError::Disconnected) => break,
        }
    }
    let out = worker.join().expect("the harness itself panicked");
    eprintln!(
        "{name}: {cases} cases: {} read, {} refused, {} failures; slowest {:.1} ms",
        out.ok,
        out.refused,
        out.failures.len(),
        out.slowest.as_secs_f64() * 1e3
    );
    out
}

fn check(t: Target) {
    let name = t.name;
    let cases = t.cases;
    let out = run(t);
    assert!(out.failures.is_empty(), "{name}: {} failures:\n{}", out.failures.len(), out.failures.join("\n"));
    // The mutations must exercise both outcomes.
    assert!(out.refused > 0 && out.ok > 0, "{name}: {} read, {} refused of {cases}", out.ok, out.refused);
    let any = MAX_ANY.load(Ordering::Relaxed);
    assert!(any <= ALLOC_CAP, "{name}: a block of {any} B was allocated on some thread");
}

fn file(name: &str, bytes: impl Into<Vec<u8>>) -> (String, Vec<u8>) {
    (name.to_owned(), bytes.into())
}

fn err<T>(r: matpipe::Result<T>) -> Result<(), String> {
    r.map(|_| ()).map_err(|e| e.to_string())
}

// ---------------------------------------------------------------------------------
// Scenes.

fn read_scene(dir: &Path, files: &Seed) -> Result<(), String> {
    let reg = registry();
    let names: Vec<&str> = reg.iter().map(|s| s.name()).collect();
    let s = Scene::load(&dir.join(&files[0].0), root(), &names).map_err(|e| e.to_string())?;
    for st in &reg {
        if s.has_stage(st.name()) {
            st.configure(&s).map_err(|e| e.to_string())?;
        }
    }
    Ok(())
}

#[test]
fn fuzz_scene_toml() {
    let seeds = ["nimonic75.toml", "nimonic75-paper.toml", "ni-dft-study.toml"]
        .iter()
        .map(|f| vec![file(&format!("scene-{f}"), fs::read(root().join("pipeline").join(f)).unwrap())])
        .collect();
    check(Target { name: "scene", seeds, counts: &["threads", "seed", "grains", "elements", "steps"], cases: 2000, read: read_scene });
}

// ---------------------------------------------------------------------------------
// Tensile curve files.

fn spec(strain: &str, strain_unit: &str, stress: &str, stress_unit: &str) -> ColumnSpec {
    ColumnSpec {
        strain_col: Some(strain.into()),
        strain_unit: Some(strain_unit.into()),
        stress_col: Some(stress.into()),
        stress_unit: Some(stress_unit.into()),
        ..Default::default()
    }
}

fn read_tensile(dir: &Path, files: &Seed) -> Result<(), String> {
    let (name, _) = &files[0];
    let s = if name.starts_with("steel") {
        ColumnSpec {
            strain_col: Some("Strain (mm/mm)".into()),
            strain_unit: Some("fraction".into()),
            load_col: Some("Load (kN)".into()),
            load_unit: Some("kN".into()),
            diameter_col: Some("Original Diameter (mm)".into()),
            geometry_unit: Some("mm".into()),
            ..Default::default()
        }
    } else if name.starts_with("al6061") {
        spec("engineering_strain", "fraction", "engineering_stress", "ksi")
    } else {
        ColumnSpec { time_col: Some("time_s".into()), time_unit: Some("s".into()), ..spec("strain_pct", "percent", "stress_MPa", "MPa") }
    };
    err(load_curve(&dir.join(name), &s))
}

/// The first `n` lines of a file.
fn head(path: &Path, n: usize) -> Vec<u8> {
    let t = fs::read_to_string(path).unwrap();
    t.lines().take(n).map(|l| format!("{l}\n")).collect::<String>().into_bytes()
}

#[test]
fn fuzz_tensile_curves() {
    let mut tsv = String::from("# specimen K1\n# operator: lab\nstrain_pct\tstress_MPa\ttime_s\n");
    for i in 0..120 {
        let e = i as f64 * 0.02;
        let s = if e < 0.15 { 1500.0 * e } else { 225.0 + 50.0 * (e - 0.15) };
        tsv.push_str(&format!("{e:.4}\t{s:.3}\t{:.2}\n", i as f64 * 0.5));
    }
    let semi = tsv.replace('\t', ";");
    let seeds = vec![
        vec![file("steel.csv", head(&root().join("data/tensile/steel1045/Steel_1045_Normalized_1_Formatted.csv"), 120))],
        vec![file("al6061.csv", head(&root().join("data/tensile/al6061_sandia/cleaned_CA-RD-01.csv"), 150))],
        vec![file("k1.tsv", tsv)],
        vec![file("k1.csv", semi)],
    ];
    check(Target { name: "tensile curve", seeds, counts: &[], cases: 3000, read: read_tensile });
}

// ---------------------------------------------------------------------------------
// EBSD maps.

/// The `.ang` of the orix sample with its header's grid cut to `cols × rows` and as
/// many of its data lines.
fn ang_seed(cols: usize, rows: usize) -> Vec<u8> {
    let t = fs::read_to_string(root().join("data/micro/orix_sdss/sdss_ferrite_austenite.ang")).unwrap();
    let mut out = String::new();
    let mut data = 0;
    for l in t.lines() {
        if l.starts_with('#') {
            let l = if l.starts_with("# NCOLS_ODD") {
                format!("# NCOLS_ODD:   {cols}")
            } else if l.starts_with("# NCOLS_EVEN") {
                format!("# NCOLS_EVEN:   {cols}")
            } else if l.starts_with("# NROWS") {
                format!("# NROWS:   {rows}")
            } else {
                l.to_owned()
            };
            out.push_str(&l);
            out.push('\n');
        } else if data < cols * rows {
            out.push_str(l);
            out.push('\n');
            data += 1;
        }
    }
    out.into_bytes()
}

/// A hexagonal-grid `.ang`: rows of 3 and 2 points.
fn ang_hex() -> Vec<u8> {
    let mut s = String::from("# Phase 1\n# MaterialName  Nickel\n# Symmetry 43\n# LatticeConstants 3.52 3.52 3.52 90 90 90\n# GRID: HexGrid\n# XSTEP: 1.0\n# YSTEP: 0.866\n# NCOLS_ODD: 3\n# NCOLS_EVEN: 2\n# NROWS: 3\n");
    for (r, n) in [3, 2, 3].iter().enumerate() {
        for c in 0..*n {
            s.push_str(&format!("{:.4} 0.5 {:.4} {:.3} {:.3} 50.0 0.9 1 0 1.2\n", 0.1 * c as f64, 0.2 * r as f64, c as f64, 0.866 * r as f64));
        }
    }
    s.into_bytes()
}

fn read_ebsd(dir: &Path, files: &Seed) -> Result<(), String> {
    err(ebsd::read(&dir.join(&files[0].0)))
}

#[test]
fn fuzz_ang() {
    let seeds = vec![vec![file("map.ang", ang_seed(6, 4))], vec![file("hex.ang", ang_hex())]];
    check(Target { name: ".ang", seeds, counts: &["NROWS", "NCOLS_ODD", "NCOLS_EVEN", "Phase"], cases: 8000, read: read_ebsd });
}

fn ctf_seed(nx: usize, ny: usize, phases: usize) -> Vec<u8> {
    let mut s = format!("Channel Text File\nPrj\tfuzz\nJobMode\tGrid\nXCells\t{nx}\nYCells\t{ny}\nXStep\t0.5\nYStep\t0.5\nPhases\t{phases}\n");
    for k in 0..phases {
        s.push_str(&format!("3.52;3.52;3.52\t90;90;90\tPhase{k}\t11\t225\n"));
    }
    s.push_str("Phase\tX\tY\tBands\tError\tEuler1\tEuler2\tEuler3\tMAD\tBC\tBS\n");
    for j in 0..ny {
        for i in 0..nx {
            let p = 1 + (i + j) % phases;
            s.push_str(&format!("{p}\t{}\t{}\t8\t0\t{}\t{}\t{}\t0.5\t120\t140\n", i as f64 * 0.5, j as f64 * 0.5, 10 * i, 20 + j, 30));
        }
    }
    s.into_bytes()
}

#[test]
fn fuzz_ctf() {
    let seeds = vec![vec![file("map.ctf", ctf_seed(4, 3, 1))], vec![file("two.ctf", ctf_seed(3, 3, 2))]];
    check(Target { name: ".ctf", seeds, counts: &["XCells", "YCells", "Phases"], cases: 8000, read: read_ebsd });
}

/// The DefDAP `.cpr` with its grid cut to `nx × ny` and the first records of its `.crc`.
fn cpr_seed(nx: usize, ny: usize) -> Seed {
    let cpr = fs::read_to_string(root().join("data/micro/defdap_ni_superalloy/testDataEBSD.cpr")).unwrap();
    let cpr = cpr.replace("xCells=359", &format!("xCells={nx}")).replace("yCells=243", &format!("yCells={ny}"));
    let crc = fs::read(root().join("data/micro/defdap_ni_superalloy/testDataEBSD.crc")).unwrap();
    vec![file("map.cpr", cpr), file("map.crc", crc[..nx * ny * 25].to_vec())]
}

#[test]
fn fuzz_cpr_crc() {
    let seeds = vec![cpr_seed(6, 4), cpr_seed(3, 2)];
    check(Target { name: ".cpr/.crc", seeds, counts: &["xCells", "yCells", "Count", "Field"], cases: 8000, read: read_ebsd });
}

// ---------------------------------------------------------------------------------
// VASP output.

const VASPRUN: &str = r#"<?xml version="1.0" encoding="ISO-8859-1"?>
<modeling>
 <generator>
  <i name="program" type="string">vasp </i>
 </generator>
 <atominfo>
  <atoms>       4 </atoms>
  <types>       1 </types>
 </atominfo>
 <structure name="initialpos" >
  <crystal>
   <i name="volume">     43.53980583 </i>
  </crystal>
 </structure>
 <calculation>
  <scstep>
   <energy>
    <i name="e_fr_energy">    -21.70112233 </i>
   </energy>
  </scstep>
  <structure>
   <crystal>
    <i name="volume">     43.53980583 </i>
   </crystal>
  </structure>
  <energy>
   <i name="e_fr_energy">    -21.80000000 </i>
  </energy>
 </calculation>
 <calculation>
  <energy>
   <i name="e_fr_energy">    -21.83456789 </i>
  </energy>
 </calculation>
 <structure name="finalpos" >
  <crystal>
   <i name="volume">     43.61420800 </i>
  </crystal>
 </structure>
</modeling>
"#;

const OUTCAR: &str = " vasp.5.4.4.18Apr17-6-g9f103f2a35 (build Jun 19 2019) complex
   number of dos      NEDOS =    301   number of ions     NIONS =      4
  VOLUME and BASIS-vectors are now :
  energy-cutoff  :      440.00
  volume of cell :       43.54
  FREE ENERGIE OF THE ION-ELECTRON SYSTEM (eV)
  free  energy   TOTEN  =       -21.80000000 eV
  VOLUME and BASIS-vectors are now :
  volume of cell :       43.61
  FREE ENERGIE OF THE ION-ELECTRON SYSTEM (eV)
  free  energy   TOTEN  =       -21.83456789 eV
";

fn read_vasp(dir: &Path, files: &Seed) -> Result<(), String> {
    err(vasp::read_run(&dir.join(&files[0].0)))
}

#[test]
fn fuzz_vasprun_xml() {
    check(Target { name: "vasprun.xml", seeds: vec![vec![file("vasprun.xml", VASPRUN)]], counts: &["<atoms>"], cases: 8000, read: read_vasp });
}

#[test]
fn fuzz_outcar() {
    check(Target { name: "OUTCAR", seeds: vec![vec![file("OUTCAR", OUTCAR)]], counts: &["NIONS ="], cases: 8000, read: read_vasp });
}

// ---------------------------------------------------------------------------------
// LAMMPS logs.

fn read_log(dir: &Path, files: &Seed) -> Result<(), String> {
    err(Log::read(&dir.join(&files[0].0)))
}

#[test]
fn fuzz_lammps_logs() {
    let logs = root().join("data/xcheck/logs");
    let seeds = vec![
        vec![file("log.zero_k_relax", fs::read(logs.join("log.zero_k_relax_ni99")).unwrap())],
        vec![file("log.zero_k_stress", head(&logs.join("log.zero_k_stress_ni99"), 400))],
        vec![file("log.md_replica", head(&logs.join("log.md_replica_ni99_32atoms_300K"), 400))],
        vec![file("log.error", fs::read(logs.join("log.error_missing_potential")).unwrap())],
    ];
    check(Target { name: "LAMMPS log", seeds, counts: &["Loop time of", "Step"], cases: 5000, read: read_log });
}

// ---------------------------------------------------------------------------------
// DEM assembly folders (`matpipe dem bench --dir`).

/// A 3×3×3 cube of 0.5 mm spheres 1 mm apart, bonded to its nearest neighbours, pulled
/// at its top layer.
fn dem_seed() -> Seed {
    let mut spheres = String::from("# x y z r (m)\n");
    let id = |i: usize, j: usize, k: usize| i + 3 * j + 9 * k;
    for k in 0..3 {
        for j in 0..3 {
            for i in 0..3 {
                spheres.push_str(&format!("{:e} {:e} {:e} 5e-4\n", i as f64 * 1e-3, j as f64 * 1e-3, k as f64 * 1e-3));
            }
        }
    }
    let mut bonds = String::from("# id1 id2\n");
    for k in 0..3 {
        for j in 0..3 {
            for i in 0..3 {
                if i < 2 {
                    bonds.push_str(&format!("{} {}\n", id(i, j, k), id(i + 1, j, k)));
                }
                if j < 2 {
                    bonds.push_str(&format!("{} {}\n", id(i, j, k), id(i, j + 1, k)));
                }
                if k < 2 {
                    bonds.push_str(&format!("{} {}\n", id(i, j, k), id(i, j, k + 1)));
                }
            }
        }
    }
    let bottom: Vec<usize> = (0..9).collect();
    let top: Vec<usize> = (18..27).collect();
    let params = serde_json::json!({"dt": 1e-8, "v_top": 0.01, "bottom": bottom, "top": top, "E": 2e11, "kskn": 0.4, "alpha": 1.0, "rho": 8000.0, "nsteps": 10});
    vec![file("spheres.txt", spheres), file("bonds.txt", bonds), file("bench_params.json", params.to_string())]
}

fn read_dem(dir: &Path, _files: &Seed) -> Result<(), String> {
    err(matpipe::dem::bench::load_dir(dir))
}

#[test]
fn fuzz_dem_assembly() {
    check(Target { name: "DEM assembly", seeds: vec![dem_seed()], counts: &["nsteps"], cases: 3000, read: read_dem });
}

// ---------------------------------------------------------------------------------
// Header counts: refused before anything is allocated for them, with the limit stated.

#[test]
fn header_claiming_1e12_points_is_refused_with_the_limit() {
    let d = tempfile::tempdir().unwrap();
    let ang = String::from_utf8(ang_seed(6, 4)).unwrap().replace("# NROWS:   4", "# NROWS:   1000000000000");
    let ctf = String::from_utf8(ctf_seed(4, 3, 1)).unwrap().replace("XCells\t4", "XCells\t1000000000000");
    let mut cpr = cpr_seed(6, 4);
    cpr[0].1 = String::from_utf8(cpr[0].1.clone()).unwrap().replace("yCells=4", "yCells=1000000000000").into_bytes();
    for (name, bytes) in [("big.ang", ang.into_bytes()), ("big.ctf", ctf.into_bytes()), ("big.cpr", cpr[0].1.clone())] {
        fs::write(d.path().join(name), bytes).unwrap();
    }
    fs::write(d.path().join("big.crc"), &cpr[1].1).unwrap();
    for name in ["big.ang", "big.ctf", "big.cpr"] {
        PEAK.with(|p| p.set(0));
        let e = ebsd::read(&d.path().join(name)).unwrap_err().to_string();
        let limit = ebsd::MAX_POINTS.to_string();
        assert!(e.contains(name) && e.contains("limit") && e.contains(&limit), "{name}: {e}");
        assert!(PEAK.with(|p| p.get()) < 1 << 20, "{name}: allocated before refusing");
    }
}

// ---------------------------------------------------------------------------------
// The harness itself: it must see a panic, a slow case and an error without a place.

#[test]
fn harness_reports_panics_slow_cases_and_errors_without_a_place() {
    let seeds = vec![vec![file("x.txt", "a 1\nb 2\n")]];
    let panics = run(Target { name: "self: panic", seeds: seeds.clone(), counts: &[], cases: 4, read: |_, _| panic!("boom") });
    assert_eq!(panics.failures.len(), 4);
    assert!(panics.failures[0].contains("panic: boom"), "{}", panics.failures[0]);
    let vague = run(Target { name: "self: vague", seeds: seeds.clone(), counts: &[], cases: 3, read: |_, _| Err("something is wrong".into()) });
    assert_eq!(vague.failures.len(), 3);
    let no_place = run(Target {
        name: "self: no place",
        seeds: seeds.clone(),
        counts: &[],
        cases: 2,
        read: |d, f| Err(format!("{}: something is wrong", d.join(&f[0].0).display())),
    });
    assert_eq!(no_place.failures.len(), 2);
    let placed = run(Target {
        name: "self: placed",
        seeds: seeds.clone(),
        counts: &[],
        cases: 2,
        read: |d, f| Err(format!("{}, line 2: something is wrong", d.join(&f[0].0).display())),
    });
    assert!(placed.failures.is_empty() && placed.refused == 2);
    let slow = run(Target {
        name: "self: slow",
        seeds: seeds.clone(),
        counts: &[],
        cases: 1,
        read: |_, _| {
            std::thread::sleep(CASE_LIMIT + Duration::from_millis(100));
            Ok(())
        },
    });
    assert!(slow.failures.len() == 1 && slow.failures[0].contains("took"), "{:?}", slow.failures);
    // the allocation counter sees a block
    PEAK.with(|p| p.set(0));
    let v = vec![0u8; 3 << 20];
    assert!(PEAK.with(|p| p.get()) >= 3 << 20 && v.len() == 3 << 20);
}

#[test]
fn mutations_are_deterministic_and_cover_every_kind() {
    let seed = b"XCells\t4\nYCells\t3\nvalue 1.5e3 and -2\n";
    let (mut a, mut b) = (ChaCha8Rng::seed_from_u64(7), ChaCha8Rng::seed_from_u64(7));
    let mut kinds = std::collections::BTreeSet::new();
    for _ in 0..400 {
        let (x, ox) = mutate(&mut a, seed, &["XCells"]);
        let (y, oy) = mutate(&mut b, seed, &["XCells"]);
        assert_eq!((x, &ox), (y, &oy));
        for o in ox {
            kinds.insert(o.split_whitespace().take(2).collect::<Vec<_>>().join(" "));
        }
    }
    for k in ["flip bit", "random byte", "truncate at", "duplicate line", "delete line", "XCells →", "byte-order mark", "CRLF", "NUL at", "invalid UTF-8", "swap lines"] {
        assert!(kinds.iter().any(|x| x.starts_with(k)), "{k} never applied: {kinds:?}");
    }
    assert!(kinds.iter().any(|x| x.starts_with("number at")));
    assert_eq!(numbers(b"a1 2.5e-3 x_9 -7 +0.1"), vec![(3, 9), (14, 16), (17, 21)]);
}

// ---------------------------------------------------------------------------------
// What the harness found, kept as known answers.

#[test]
fn errors_found_by_the_harness_name_the_file_and_the_place() {
    let d = tempfile::tempdir().unwrap();
    let p = |n: &str| d.path().join(n);
    // a scene that is not UTF-8: the line and byte
    fs::write(p("bad.toml"), b"[scene]\nstages = [\"report\"]\nname = \"\xff\"\n").unwrap();
    let e = Scene::load(&p("bad.toml"), root(), &["report"]).unwrap_err().to_string();
    assert!(e.contains("bad.toml, line 3, field `byte 36`") && e.contains("UTF-8"), "{e}");
    // a byte-order mark is dropped
    fs::write(p("bom.toml"), b"\xef\xbb\xbf[scene]\nstages = [\"report\"]\n").unwrap();
    assert!(Scene::load(&p("bom.toml"), root(), &["report"]).is_ok());
    // an unknown [dem.tensile] key names the scene file
    let s = Scene::parse("[scene]\nstages = [\"dem\"]\n[dem.tensile]\nmaterial = 1\n", &p("t.toml"), root(), &["dem"]).unwrap();
    let e = matpipe::dem::DemStage.configure(&s).unwrap_err().to_string();
    assert!(e.contains("t.toml: key `dem.tensile`") && e.contains("dem.tensile.material"), "{e}");
    // a .crc with bytes after its last record, or one record short: where it goes wrong
    let cpr = cpr_seed(3, 2);
    fs::write(p("m.cpr"), &cpr[0].1).unwrap();
    fs::write(p("m.crc"), [&cpr[1].1[..], &[0u8; 10]].concat()).unwrap();
    let e = ebsd::read(&p("m.cpr")).unwrap_err().to_string();
    assert!(e.contains("m.crc, field `record 6 (byte 150)`"), "{e}");
    fs::write(p("m.crc"), &cpr[1].1[..125]).unwrap();
    let e = ebsd::read(&p("m.cpr")).unwrap_err().to_string();
    assert!(e.contains("m.crc, field `record 5 (byte 125)`") && e.contains("does not match the header"), "{e}");
    // a quote opening a field that runs over lines: its line
    fs::write(p("q.csv"), "strain,stress\n0,0\n0.001,\"200\n0.002,300\n0.003,310\n0.004,320\n").unwrap();
    let e = load_curve(&p("q.csv"), &spec("strain", "fraction", "stress", "MPa")).unwrap_err().to_string();
    assert!(e.contains("q.csv, line 3"), "{e}");
    // a zero diameter read from a column
    fs::write(p("z.csv"), "strain,load,d\n0,0,0\n0.001,1,0\n0.002,2,0\n0.003,3,0\n").unwrap();
    let s = ColumnSpec {
        strain_col: Some("strain".into()),
        strain_unit: Some("fraction".into()),
        load_col: Some("load".into()),
        load_unit: Some("kN".into()),
        diameter_col: Some("d".into()),
        geometry_unit: Some("mm".into()),
        ..Default::default()
    };
    let e = load_curve(&p("z.csv"), &s).unwrap_err().to_string();
    assert!(e.contains("z.csv, field `d`") && e.contains("positive length"), "{e}");
    // two spheres at one place, bonded (a subnormal offset is no distance)
    let mut dem = dem_seed();
    dem[0].1 = String::from_utf8(dem[0].1.clone()).unwrap().replacen("1e-3 0e0 0e0", "2.5e-320 0e0 0e0", 1).into_bytes();
    let dir = d.path().join("dem");
    fs::create_dir_all(&dir).unwrap();
    for (f, b) in &dem {
        fs::write(dir.join(f), b).unwrap();
    }
    let e = matpipe::dem::bench::load_dir(&dir).unwrap_err().to_string();
    assert!(e.contains("bonds.txt, field `bond 0`") && e.contains("same place"), "{e}");
}
