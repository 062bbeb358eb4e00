//! Runtime CPU dispatch for the batched kernels.
//!
//! The kernels are written once, on [`crate::train::lanes::Lanes`], and monomorphised twice: for
//! the build's target (the portable path: SSE2 on any x86-64) and, on x86-64, inside a function
//! compiled for AVX-512 (F, BW, DQ, VL), which runs only where the CPU reports those features.
//! The probe runs once per process and is cached; it is the only global state of the core.
//!
//! Neither path uses fused multiply-adds unless the whole build targets FMA (Rust does not
//! contract `a * b + c`, and [`crate::train::lanes::Lanes::mul_add`] decides by the build's
//! target, not the function's), and both paths run the same lane operations in the same order
//! (the arm's trigonometry included), so the AVX-512 and the portable path give bit-identical
//! fitness: a training is deterministic for a given seed whatever CPU runs it. (A build with
//! `-C target-cpu=native` fuses multiply-adds, and its results differ in the last bits.)

use std::sync::OnceLock;

/// The instruction set a kernel block is compiled for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SimdPath {
    /// The build's target features (with a default build, SSE2 on x86-64): runs on every CPU.
    Portable,
    /// AVX-512 F, BW, DQ and VL (x86-64 only), for CPUs that report them.
    Avx512,
}

impl SimdPath {
    /// The fastest path this CPU supports (probed on the first call, then cached).
    pub fn detect() -> Self {
        static PROBE: OnceLock<SimdPath> = OnceLock::new();
        *PROBE.get_or_init(probe)
    }

    /// `self` if this CPU supports it, else [`SimdPath::Portable`].
    pub fn supported(self) -> Self {
        match (self, Self::detect()) {
            (Self::Avx512, Self::Avx512) => Self::Avx512,
            _ => Self::Portable,
        }
    }

    /// A short name: `"avx512"` or `"portable"`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Portable => "portable",
            Self::Avx512 => "avx512",
        }
    }
}

#[cfg(target_arch = "x86_64")]
fn probe() -> SimdPath {
    if std::arch::is_x86_feature_detected!("avx512f")
        && std::arch::is_x86_feature_detected!("avx512bw")
        && std::arch::is_x86_feature_detected!("avx512dq")
        && std::arch::is_x86_feature_detected!("avx512vl")
    {
        SimdPath::Avx512
    } else {
        SimdPath::Portable
    }
}

#[cfg(not(target_arch = "x86_64"))]
fn probe() -> SimdPath {
    SimdPath::Portable
}

/// A kernel block to run on a chosen path. `run` must be `#[inline(always)]` and everything it
/// calls in the hot loop too, so that its body is compiled with the dispatching function's
/// target features.
pub(crate) trait Job {
    /// What the block returns.
    type Out;
    /// Runs the block.
    fn run(self) -> Self::Out;
}

/// Runs `job` on `path`, which must come from [`SimdPath::supported`] or
/// [`SimdPath::detect`] (else the portable path runs).
#[inline(always)]
#[allow(unsafe_code)] // the one call of the AVX-512 function, after the probe
pub(crate) fn dispatch<J: Job>(path: SimdPath, job: J) -> J::Out {
    #[cfg(target_arch = "x86_64")]
    if path == SimdPath::Avx512 && SimdPath::detect() == SimdPath::Avx512 {
        // SAFETY: `run_avx512` only requires the CPU features it enables, and the probe (of
        // the running CPU, cached) has just reported every one of them.
        return unsafe { run_avx512(job) };
    }
    let _ = path;
    job.run()
}

/// `job.run()` compiled for AVX-512 (with the 512-bit registers, as LLVM's generic tuning
/// prefers them once the feature is enabled).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl")]
#[allow(unsafe_code)]
unsafe fn run_avx512<J: Job>(job: J) -> J::Out {
    job.run()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_probe_is_stable_and_supported_never_widens() {
        let p = SimdPath::detect();
        assert_eq!(SimdPath::detect(), p);
        assert_eq!(p.supported(), p);
        assert_eq!(SimdPath::Portable.supported(), SimdPath::Portable);
        assert!(matches!(
            (p, SimdPath::Avx512.supported()),
            (SimdPath::Avx512, SimdPath::Avx512) | (SimdPath::Portable, SimdPath::Portable)
        ));
        #[cfg(target_arch = "x86_64")]
        assert_eq!(
            p == SimdPath::Avx512,
            std::arch::is_x86_feature_detected!("avx512f")
                && std::arch::is_x86_feature_detected!("avx512bw")
                && std::arch::is_x86_feature_detected!("avx512dq")
                && std::arch::is_x86_feature_detected!("avx512vl")
        );
    }
}
