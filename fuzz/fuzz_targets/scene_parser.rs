//! libFuzzer entry point for [`glint_fuzz::scene_parser`].
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| glint_fuzz::scene_parser(data));
