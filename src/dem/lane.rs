//! The arithmetic the bond law is written in: one lane (`f64`) or four (`F64x4`, AVX2).
//!
//! [`super::bond_law`] is written once, generic over [`Lane`]; each fast path is an
//! instance of it. Every operation is one IEEE-754 operation with one rounding —
//! `fma(a, b, c) = a·b + c`, `fnma(a, b, c) = c − a·b` and `fms(a, b, c) = a·b − c`
//! are *fused* (one rounding), in hardware on CPUs with FMA and through the C
//! library's `fma` elsewhere — so every instance gives, lane by lane, exactly the
//! bits of the `f64` instance, which serves as the reference.

/// A vector of `f64` lanes with the operations of the bond law.
pub trait Lane: Copy {
    /// Number of lanes.
    const LANES: usize;
    /// Every lane `x`.
    fn splat(x: f64) -> Self;
    /// `a + b`.
    fn add(self, b: Self) -> Self;
    /// `a − b`.
    fn sub(self, b: Self) -> Self;
    /// `a·b`.
    fn mul(self, b: Self) -> Self;
    /// `a / b`.
    fn div(self, b: Self) -> Self;
    /// `√a`.
    fn sqrt(self) -> Self;
    /// `−a` (sign flip, exact).
    fn neg(self) -> Self;
    /// `a·b + c`, one rounding.
    fn fma(a: Self, b: Self, c: Self) -> Self;
    /// `c − a·b`, one rounding.
    fn fnma(a: Self, b: Self, c: Self) -> Self;
    /// `a·b − c`, one rounding.
    fn fms(a: Self, b: Self, c: Self) -> Self;
}

impl Lane for f64 {
    const LANES: usize = 1;
    #[inline(always)]
    fn splat(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn add(self, b: Self) -> Self {
        self + b
    }
    #[inline(always)]
    fn sub(self, b: Self) -> Self {
        self - b
    }
    #[inline(always)]
    fn mul(self, b: Self) -> Self {
        self * b
    }
    #[inline(always)]
    fn div(self, b: Self) -> Self {
        self / b
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn neg(self) -> Self {
        -self
    }
    #[inline(always)]
    fn fma(a: Self, b: Self, c: Self) -> Self {
        a.mul_add(b, c)
    }
    #[inline(always)]
    fn fnma(a: Self, b: Self, c: Self) -> Self {
        (-a).mul_add(b, c)
    }
    #[inline(always)]
    fn fms(a: Self, b: Self, c: Self) -> Self {
        a.mul_add(b, -c)
    }
}

/// Four `f64` lanes in one AVX register. Its operations are only executed inside
/// functions compiled with `avx2,fma` enabled (the AVX2 bond kernel), into which they
/// are inlined.
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy)]
#[repr(transparent)]
pub struct F64x4(pub std::arch::x86_64::__m256d);

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::{F64x4, Lane};
    use std::arch::x86_64::*;

    // SAFETY (every method): `F64x4` values exist only inside the AVX2 kernel, which
    // runs only on CPUs with AVX2 and FMA (`simd::level`) and has them enabled; the
    // methods are inlined there.
    impl Lane for F64x4 {
        const LANES: usize = 4;
        #[inline(always)]
        fn splat(x: f64) -> Self {
            F64x4(unsafe { _mm256_set1_pd(x) })
        }
        #[inline(always)]
        fn add(self, b: Self) -> Self {
            F64x4(unsafe { _mm256_add_pd(self.0, b.0) })
        }
        #[inline(always)]
        fn sub(self, b: Self) -> Self {
            F64x4(unsafe { _mm256_sub_pd(self.0, b.0) })
        }
        #[inline(always)]
        fn mul(self, b: Self) -> Self {
            F64x4(unsafe { _mm256_mul_pd(self.0, b.0) })
        }
        #[inline(always)]
        fn div(self, b: Self) -> Self {
            F64x4(unsafe { _mm256_div_pd(self.0, b.0) })
        }
        #[inline(always)]
        fn sqrt(self) -> Self {
            F64x4(unsafe { _mm256_sqrt_pd(self.0) })
        }
        #[inline(always)]
        fn neg(self) -> Self {
            F64x4(unsafe { _mm256_xor_pd(self.0, _mm256_set1_pd(-0.0)) })
        }
        #[inline(always)]
        fn fma(a: Self, b: Self, c: Self) -> Self {
            F64x4(unsafe { _mm256_fmadd_pd(a.0, b.0, c.0) })
        }
        #[inline(always)]
        fn fnma(a: Self, b: Self, c: Self) -> Self {
            F64x4(unsafe { _mm256_fnmadd_pd(a.0, b.0, c.0) })
        }
        #[inline(always)]
        fn fms(a: Self, b: Self, c: Self) -> Self {
            F64x4(unsafe { _mm256_fmsub_pd(a.0, b.0, c.0) })
        }
    }
}
