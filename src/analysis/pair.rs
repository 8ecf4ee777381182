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

/// Two values of a slice starting at `k`, as a pair.
#[inline(always)]
pub fn at(s: &[f64], k: usize) -> F2 {
    F2::load(s[k..k + 2].try_into().unwrap())
}
