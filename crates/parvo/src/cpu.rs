//! Run-time CPU feature choice for the renderer's AVX2 paths (row
//! encoders, interpolation, depth spans).

#[cfg(target_arch = "x86_64")]
use std::sync::OnceLock;

/// Whether the AVX2 paths may run: the CPU has AVX2 and the environment
/// variable `PARVO_SIMD` is not `0` (for A/B measurements, as for the
/// sampler's path). Decided once per process.
/// Always false on other architectures (the AVX2 code is compiled only for
/// x86-64).
#[cfg(target_arch = "x86_64")]
pub(crate) fn avx2() -> bool {
    static ON: OnceLock<bool> = OnceLock::new();
    *ON.get_or_init(|| {
        std::env::var("PARVO_SIMD").map_or(true, |v| v != "0") && is_x86_feature_detected!("avx2")
    })
}

#[cfg(not(target_arch = "x86_64"))]
pub(crate) fn avx2() -> bool {
    false
}
