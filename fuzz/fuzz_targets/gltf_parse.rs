//! Fuzz target `gltf_parse` (parse only, no render): see `fuzz/harness.rs` and docs/robustness.md.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    parvo_fuzz::gltf_parse(data);
});
