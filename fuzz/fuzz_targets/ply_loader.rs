//! libFuzzer entry point for [`glint_fuzz::mesh_loader`] on PLY files.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| glint_fuzz::mesh_loader(
    data,
    glint::mesh_io::MeshFormat::Ply
));
