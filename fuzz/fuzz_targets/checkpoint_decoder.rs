//! libFuzzer entry point for [`glint_fuzz::checkpoint_decoder`].
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| glint_fuzz::checkpoint_decoder(data));
