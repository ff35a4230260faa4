//! Which instruction set the DEM kernels run with.
//!
//! The bond kernel and the element pass are compiled three times — portable, AVX2
//! (+ FMA) and AVX-512 — and every variant performs the same IEEE operations, so all
//! three give bitwise the same result (tests compare them). The best level the CPU
//! supports is detected once per process. The environment variable `MATPIPE_SIMD`
//! (`portable`, `avx2` or `avx512`) caps it, to time or cross-check a variant on one
//! machine; a level the CPU lacks, or an unknown value, is refused with a warning and
//! the detected level used.

use std::sync::OnceLock;

/// An instruction-set level of the kernels, lowest first.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Level {
    /// Plain Rust (any CPU).
    Portable,
    /// AVX2 with FMA.
    Avx2,
    /// AVX-512F.
    Avx512,
}

impl Level {
    /// The best level this CPU supports.
    pub fn detected() -> Level {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f") {
                return Level::Avx512;
            }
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
            "avx512" => Some(Level::Avx512),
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
                        "MATPIPE_SIMD={v} is not one of portable, avx2, avx512; using {best:?}"
                    );
                    best
                }
            },
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn levels_parse_and_order() {
        assert_eq!(Level::parse(" AVX2 "), Some(Level::Avx2));
        assert_eq!(Level::parse("avx512"), Some(Level::Avx512));
        assert_eq!(Level::parse("portable"), Some(Level::Portable));
        assert_eq!(Level::parse("sse"), None);
        assert!(Level::Portable < Level::Avx2 && Level::Avx2 < Level::Avx512);
        assert!(level() <= Level::detected());
    }
}
