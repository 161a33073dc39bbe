//! libFuzzer entry point for [`glint_fuzz::render_tiny`].
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| glint_fuzz::render_tiny(data));
