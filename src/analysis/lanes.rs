//! A pair of f64 lanes for the hot loops (band sweeps, mass–damping product).
//!
//! On x86-64 it is an SSE2 register (SSE2 is part of the x86-64 baseline, so no CPU
//! detection is needed); elsewhere two plain f64. Every operation is lane by lane and
//! IEEE-exact, and no fused multiply-add is ever formed, so both forms give the same
//! numbers bit for bit: the results do not depend on the machine.

#[cfg(target_arch = "x86_64")]
mod imp {
    use core::arch::x86_64::*;

    #[derive(Clone, Copy)]
    pub struct F2(__m128d);

    impl F2 {
        #[inline(always)]
        pub fn load(s: &[f64; 2]) -> F2 {
            // SAFETY: `s` is two readable f64; the load has no alignment requirement.
            F2(unsafe { _mm_loadu_pd(s.as_ptr()) })
        }
        #[inline(always)]
        pub fn new(lo: f64, hi: f64) -> F2 {
            // SAFETY: SSE2 is part of the x86-64 baseline.
            F2(unsafe { _mm_set_pd(hi, lo) })
        }
        #[inline(always)]
        pub fn splat(x: f64) -> F2 {
            // SAFETY: SSE2 is part of the x86-64 baseline.
            F2(unsafe { _mm_set1_pd(x) })
        }
        #[inline(always)]
        pub fn add(self, o: F2) -> F2 {
            // SAFETY: SSE2 is part of the x86-64 baseline.
            F2(unsafe { _mm_add_pd(self.0, o.0) })
        }
        #[inline(always)]
        pub fn sub(self, o: F2) -> F2 {
            // SAFETY: SSE2 is part of the x86-64 baseline.
            F2(unsafe { _mm_sub_pd(self.0, o.0) })
        }
        #[inline(always)]
        pub fn mul(self, o: F2) -> F2 {
            // SAFETY: SSE2 is part of the x86-64 baseline.
            F2(unsafe { _mm_mul_pd(self.0, o.0) })
        }
        /// (lo, lo)
        #[inline(always)]
        pub fn dup_lo(self) -> F2 {
            // SAFETY: SSE2 is part of the x86-64 baseline.
            F2(unsafe { _mm_unpacklo_pd(self.0, self.0) })
        }
        /// (hi, hi)
        #[inline(always)]
        pub fn dup_hi(self) -> F2 {
            // SAFETY: SSE2 is part of the x86-64 baseline.
            F2(unsafe { _mm_unpackhi_pd(self.0, self.0) })
        }
        /// (hi, lo)
        #[inline(always)]
        pub fn swap(self) -> F2 {
            // SAFETY: SSE2 is part of the x86-64 baseline.
            F2(unsafe { _mm_shuffle_pd::<1>(self.0, self.0) })
        }
        #[inline(always)]
        pub fn lo(self) -> f64 {
            // SAFETY: SSE2 is part of the x86-64 baseline.
            unsafe { _mm_cvtsd_f64(self.0) }
        }
        #[inline(always)]
        pub fn hi(self) -> f64 {
            // SAFETY: SSE2 is part of the x86-64 baseline.
            unsafe { _mm_cvtsd_f64(_mm_unpackhi_pd(self.0, self.0)) }
        }
        #[inline(always)]
        pub fn store(self, s: &mut [f64; 2]) {
            // SAFETY: `s` is two writable f64; the store has no alignment requirement.
            unsafe { _mm_storeu_pd(s.as_mut_ptr(), self.0) }
        }
        #[inline(always)]
        pub(in crate::analysis::lanes) fn raw(self) -> __m128d {
            self.0
        }
        #[inline(always)]
        pub(in crate::analysis::lanes) fn from_raw(x: __m128d) -> F2 {
            F2(x)
        }
    }
}

#[cfg(not(target_arch = "x86_64"))]
mod imp {
    #[derive(Clone, Copy)]
    pub struct F2([f64; 2]);

    impl F2 {
        #[inline(always)]
        pub fn load(s: &[f64; 2]) -> F2 {
            F2(*s)
        }
        #[inline(always)]
        pub fn new(lo: f64, hi: f64) -> F2 {
            F2([lo, hi])
        }
        #[inline(always)]
        pub fn splat(x: f64) -> F2 {
            F2([x, x])
        }
        #[inline(always)]
        pub fn add(self, o: F2) -> F2 {
            F2([self.0[0] + o.0[0], self.0[1] + o.0[1]])
        }
        #[inline(always)]
        pub fn sub(self, o: F2) -> F2 {
            F2([self.0[0] - o.0[0], self.0[1] - o.0[1]])
        }
        #[inline(always)]
        pub fn mul(self, o: F2) -> F2 {
            F2([self.0[0] * o.0[0], self.0[1] * o.0[1]])
        }
        /// (lo, lo)
        #[inline(always)]
        pub fn dup_lo(self) -> F2 {
            F2([self.0[0], self.0[0]])
        }
        /// (hi, hi)
        #[inline(always)]
        pub fn dup_hi(self) -> F2 {
            F2([self.0[1], self.0[1]])
        }
        /// (hi, lo)
        #[inline(always)]
        pub fn swap(self) -> F2 {
            F2([self.0[1], self.0[0]])
        }
        #[inline(always)]
        pub fn lo(self) -> f64 {
            self.0[0]
        }
        #[inline(always)]
        pub fn hi(self) -> f64 {
            self.0[1]
        }
        #[inline(always)]
        pub fn store(self, s: &mut [f64; 2]) {
            *s = self.0;
        }
    }
}

pub use imp::F2;

/// The lane-by-lane operations that kernels written once for `F2` and for
/// `quad::F4` use (`analysis::mass_damping::stream_nodes`).
pub trait Lanes: Copy {
    fn add(self, o: Self) -> Self;
    fn sub(self, o: Self) -> Self;
    fn mul(self, o: Self) -> Self;
    /// Each pair's lo in both its lanes.
    fn dup_lo(self) -> Self;
    /// Each pair's hi in both its lanes.
    fn dup_hi(self) -> Self;
    /// The `m`-th group of lanes of `s` (values `2m, 2m + 1` for `F2`, `4m .. 4m + 4`
    /// for `F4`): coefficients stored in the lanes' layout.
    fn group(s: &[f64], m: usize) -> Self;
}

impl Lanes for F2 {
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        F2::add(self, o)
    }
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        F2::sub(self, o)
    }
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        F2::mul(self, o)
    }
    #[inline(always)]
    fn dup_lo(self) -> Self {
        F2::dup_lo(self)
    }
    #[inline(always)]
    fn dup_hi(self) -> Self {
        F2::dup_hi(self)
    }
    #[inline(always)]
    fn group(s: &[f64], m: usize) -> Self {
        at(s, 2 * m)
    }
}

/// Two values of a slice starting at `k`, as a pair.
#[inline(always)]
pub fn at(s: &[f64], k: usize) -> F2 {
    F2::load(s[k..k + 2].try_into().unwrap())
}

/// Two pairs side by side in one AVX register: the lanes (lo, hi) of a first pair and
/// (lo, hi) of a second, for running two independent sweeps in one instruction stream
/// (`band::Dual`). Every operation works pair by pair,
/// and lane by lane the same IEEE operation as `F2`'s, so a pair computed here equals,
/// bit for bit, the same pair computed with `F2`. Only callable from code compiled with
/// AVX, which the callers check at run time.
#[cfg(target_arch = "x86_64")]
pub mod quad {
    use super::F2;
    use core::arch::x86_64::*;

    #[derive(Clone, Copy)]
    pub struct F4(__m256d);

    impl F4 {
        #[inline]
        #[target_feature(enable = "avx")]
        pub fn zero() -> F4 {
            F4(_mm256_setzero_pd())
        }
        /// (a.lo, a.hi, b.lo, b.hi) from two slices of two.
        #[inline]
        #[target_feature(enable = "avx")]
        pub fn load2(a: &[f64; 2], b: &[f64; 2]) -> F4 {
            // SAFETY: `a` and `b` are two readable f64 each; no alignment is required.
            F4(unsafe { _mm256_loadu2_m128d(b.as_ptr(), a.as_ptr()) })
        }
        #[inline]
        #[target_feature(enable = "avx")]
        pub fn pairs(a: F2, b: F2) -> F4 {
            F4(_mm256_set_m128d(b.raw(), a.raw()))
        }
        #[inline]
        #[target_feature(enable = "avx")]
        pub fn store2(self, a: &mut [f64; 2], b: &mut [f64; 2]) {
            // SAFETY: `a` and `b` are two writable f64 each; no alignment is required.
            unsafe { _mm256_storeu2_m128d(b.as_mut_ptr(), a.as_mut_ptr(), self.0) }
        }
        /// The second pair's lanes swapped, the first's as they are.
        #[inline]
        #[target_feature(enable = "avx")]
        pub fn swap_second(self) -> F4 {
            F4(_mm256_permute_pd::<0b0110>(self.0))
        }
        /// The first pair.
        #[inline]
        #[target_feature(enable = "avx")]
        pub fn first(self) -> F2 {
            F2::from_raw(_mm256_castpd256_pd128(self.0))
        }
        /// The second pair.
        #[inline]
        #[target_feature(enable = "avx")]
        pub fn second(self) -> F2 {
            F2::from_raw(_mm256_extractf128_pd::<1>(self.0))
        }
    }

    // The arithmetic. Trait methods cannot carry `target_feature`; these call the AVX
    // intrinsics directly and are inlined into the AVX functions that use them.
    // SAFETY (every block below): an `F4` only comes from the constructors above, which
    // are AVX functions, so wherever one exists the machine has AVX.
    impl super::Lanes for F4 {
        #[inline(always)]
        fn add(self, o: Self) -> Self {
            F4(unsafe { _mm256_add_pd(self.0, o.0) })
        }
        #[inline(always)]
        fn sub(self, o: Self) -> Self {
            F4(unsafe { _mm256_sub_pd(self.0, o.0) })
        }
        #[inline(always)]
        fn mul(self, o: Self) -> Self {
            F4(unsafe { _mm256_mul_pd(self.0, o.0) })
        }
        #[inline(always)]
        fn dup_lo(self) -> Self {
            F4(unsafe { _mm256_unpacklo_pd(self.0, self.0) })
        }
        #[inline(always)]
        fn dup_hi(self) -> Self {
            F4(unsafe { _mm256_unpackhi_pd(self.0, self.0) })
        }
        #[inline(always)]
        fn group(s: &[f64], m: usize) -> Self {
            let v: &[f64; 4] = s[4 * m..4 * m + 4].try_into().unwrap();
            // SAFETY: `v` is four readable f64; no alignment is required.
            F4(unsafe { _mm256_loadu_pd(v.as_ptr()) })
        }
    }
}
