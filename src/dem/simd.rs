//! Which instruction set the DEM kernels run with.
//!
//! The bond kernel and the element pass are compiled twice — portable and AVX2
//! (+ FMA) — and both variants perform the same IEEE operations, so they give bitwise
//! the same result (tests compare them). The best level the CPU supports is detected
//! once per process. (No AVX-512 path is kept: none of the machines the project builds
//! and tests on executes it.) The environment variable `MATPIPE_SIMD` (`portable` or
//! `avx2`) caps it, to time or cross-check a variant on one
//! machine; a level the CPU lacks, or an unknown value, is refused with a warning and
//! the detected level used.
//!
//! [`prefetch_records`] says whether the element pass prefetches the bonds' end-load
//! records ahead of use, and the AVX2 kernel the elements' state: on AMD CPUs by
//! default, where it pays, and not elsewhere;
//! `MATPIPE_PREFETCH=1|0` overrides. A prefetch is a hint: the results are the same.

use std::sync::OnceLock;

/// An instruction-set level of the kernels, lowest first.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Level {
    /// Plain Rust (any CPU).
    Portable,
    /// AVX2 with FMA.
    Avx2,
}

impl Level {
    /// The best level this CPU supports.
    pub fn detected() -> Level {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx2")
                && std::arch::is_x86_feature_detected!("fma")
            {
                return Level::Avx2;
            }
        }
        Level::Portable
    }

    fn parse(s: &str) -> Option<Level> {
        match s.trim().to_ascii_lowercase().as_str() {
            "portable" => Some(Level::Portable),
            "avx2" => Some(Level::Avx2),
            _ => None,
        }
    }
}

/// The level in use: [`Level::detected`], capped by `MATPIPE_SIMD` when set.
pub fn level() -> Level {
    static LEVEL: OnceLock<Level> = OnceLock::new();
    *LEVEL.get_or_init(|| {
        let best = Level::detected();
        match std::env::var("MATPIPE_SIMD") {
            Err(_) => best,
            Ok(v) => match Level::parse(&v) {
                Some(l) if l <= best => l,
                Some(l) => {
                    tracing::warn!(
                        "MATPIPE_SIMD={v}: this CPU does not support {l:?}; using {best:?}"
                    );
                    best
                }
                None => {
                    tracing::warn!(
                        "MATPIPE_SIMD={v} is not one of portable, avx2; using {best:?}"
                    );
                    best
                }
            },
        }
    })
}

/// Whether the element pass prefetches the end-load records of the elements a few
/// places on, and the AVX2 bond kernel the `j` ends' element state. It pays on AMD
/// EPYC (Zen 3) and an earlier form of it cost time on an Intel Xeon
/// (docs/performance.md, items (g), (g′), (w)), so it is on for AMD CPUs only, unless
/// `MATPIPE_PREFETCH` is `1` (on) or `0` (off).
pub fn prefetch_records() -> bool {
    static ON: OnceLock<bool> = OnceLock::new();
    *ON.get_or_init(|| match std::env::var("MATPIPE_PREFETCH").as_deref().map(str::trim) {
        Ok("1") => true,
        Ok("0") => false,
        Ok(v) => {
            let d = amd();
            tracing::warn!("MATPIPE_PREFETCH={v} is neither 1 nor 0; prefetching {}", if d { "on (AMD CPU)" } else { "off" });
            d
        }
        Err(_) => amd(),
    })
}

/// `true` on an AMD CPU (CPUID vendor `AuthenticAMD`).
fn amd() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        // SAFETY: CPUID leaf 0 exists on every x86-64 CPU.
        #[allow(unused_unsafe)]
        let r = unsafe { std::arch::x86_64::__cpuid(0) };
        let mut v = [0u8; 12];
        v[..4].copy_from_slice(&r.ebx.to_le_bytes());
        v[4..8].copy_from_slice(&r.edx.to_le_bytes());
        v[8..].copy_from_slice(&r.ecx.to_le_bytes());
        &v == b"AuthenticAMD"
    }
    #[cfg(not(target_arch = "x86_64"))]
    false
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn levels_parse_and_order() {
        assert_eq!(Level::parse(" AVX2 "), Some(Level::Avx2));
        assert_eq!(Level::parse("avx512"), None);
        assert_eq!(Level::parse("portable"), Some(Level::Portable));
        assert_eq!(Level::parse("sse"), None);
        assert!(Level::Portable < Level::Avx2);
        // the level in use against the CPU and MATPIPE_SIMD: tests/dem_simd.rs (one
        // process per setting, since the level is fixed once per process)
    }
}
