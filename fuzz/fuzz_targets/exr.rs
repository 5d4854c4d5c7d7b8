#![no_main]
//! Fuzzes the exr reader through the harness the corpus test shares.

#[allow(dead_code)]
#[path = "../harness.rs"]
mod harness;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let dir = std::env::temp_dir().join(format!("stoneweather-fuzz-exr-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&dir);
    let _ = harness::read("exr", data, &dir);
});
