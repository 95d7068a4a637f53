//! Run-time CPU feature choice for the AVX2 paths (sampler, row encoders,
//! interpolation, depth spans, span lighting): the one detector of the crate.
//!
//! The library never reads the environment. Callers that want the portable
//! path (for A/B measurements; the CLI and the Python bindings honour
//! `PARVO_SIMD=0`) switch SIMD off with [`set_simd`]. Both paths give
//! bit-identical results, so the switch changes speed only.

use std::sync::atomic::{AtomicBool, Ordering};

/// Whether the caller allows the SIMD paths (default: yes).
static ALLOWED: AtomicBool = AtomicBool::new(true);

/// Allows (`true`, the default) or forbids the SIMD fast paths for the whole
/// process. Results are bit-identical either way; only speed changes.
pub fn set_simd(enabled: bool) {
    ALLOWED.store(enabled, Ordering::Relaxed);
}

/// Whether the AVX2 paths run: allowed by [`set_simd`] and the CPU has AVX2
/// (detected once per process). Always false on other architectures (the
/// AVX2 code is compiled only for x86-64).
#[cfg(target_arch = "x86_64")]
pub(crate) fn avx2() -> bool {
    static DETECTED: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    ALLOWED.load(Ordering::Relaxed) && *DETECTED.get_or_init(|| is_x86_feature_detected!("avx2"))
}

#[cfg(not(target_arch = "x86_64"))]
pub(crate) fn avx2() -> bool {
    false
}

/// Whether [`avx2`] holds and the CPU converts halves (F16C; every AVX2 CPU
/// made has it, but it is a feature of its own).
#[cfg(target_arch = "x86_64")]
pub(crate) fn avx2_f16c() -> bool {
    static DETECTED: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    avx2() && *DETECTED.get_or_init(|| is_x86_feature_detected!("f16c"))
}
