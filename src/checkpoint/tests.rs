//! Tests of the checkpoint format: round trips, damage and truncation, mismatched renders.

use super::decode::FieldReader;
use super::*;
use crate::aov::AovSet;
use crate::color::Color;
use crate::encoding::{push_varint, zigzag};
use crate::integrator::RayCounters;
use crate::render::{Crop, RenderState};
use crate::scene::Scene;
use crate::scene_file::parse_scene;

/// The checkpoint tests' scene: the shared sphere lit by one point light.
fn scene_text() -> String {
    crate::test_support::sphere_scene(20, 17, 3)
        + r#"
[[lights]]
type = "point"
position = [0, 4, 4]
intensity = 20
"#
}

fn scene(text: &str) -> Scene {
    parse_scene(text, Path::new("test.toml")).unwrap()
}

/// A state whose pixels hold the samples their tiles claim, with awkward values.
fn partial_state(scene: &Scene) -> RenderState {
    let mut state = RenderState::new(scene, None, 0);
    for (i, tile) in state.tiles.clone().iter().enumerate() {
        let samples = (i % 4) as u32; // 0 to 3 of the scene's 3 spp
        state.tile_samples[i] = samples;
        for y in tile.y0..tile.y0 + tile.height {
            for x in tile.x0..tile.x0 + tile.width {
                let p = state.film.pixel_mut(x, y);
                for s in 0..samples {
                    p.add_sample(Color::new(x as f32 * 0.1, -(y as f32), 1e9), 0.5 + s as f32);
                }
            }
        }
    }
    state.counters = RayCounters {
        camera: 1,
        shadow: u64::MAX,
        reflection: 3,
        refraction: 4,
        environment: 5,
        emitter: 6,
    };
    state
}

#[test]
fn aov_sums_round_trip_and_the_old_version_is_refused_by_number() {
    let scene = scene(&scene_text());
    let identity = RenderIdentity::of(&scene, None, Some((0, 2)));
    let options = crate::render::RenderOptions {
        sample_range: Some((0, 2)),
        aovs: AovSet::all(),
        ..Default::default()
    };
    let state = crate::render::render(&scene, &options, None).unwrap().state;
    let aov = state.aov.as_ref().unwrap();
    assert!(aov.fixed_sums().iter().any(|&v| v != 0) && aov.cost().iter().all(|&c| c > 0));
    let mut bytes = to_bytes(&identity, &state);
    assert_eq!(decode(&bytes, &identity).unwrap(), state);
    // the same bytes claiming version 3 (no AOV section) are refused by their version
    bytes[8..12].copy_from_slice(&3u32.to_le_bytes());
    let e = decode(&bytes, &identity).unwrap_err().to_string();
    assert!(e.contains("version 3 cannot be read"), "{e}");
}

#[test]
fn a_checkpoint_round_trips_exactly() {
    let scene = scene(&scene_text());
    let identity = RenderIdentity::of(&scene, None, None);
    let state = partial_state(&scene);
    let bytes = to_bytes(&identity, &state);
    assert_eq!(&bytes[..8], b"GLINTCKP");
    assert_eq!(decode(&bytes, &identity).unwrap(), state);
    // and through a file
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("a.png.ckpt");
    save(&path, &identity, &state).unwrap();
    assert_eq!(std::fs::read(&path).unwrap(), bytes);
    assert_eq!(load(&path, &identity).unwrap(), state);
    assert_eq!(read_identity(&path).unwrap(), identity);
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        1,
        "no temporary left"
    );
}

#[test]
fn the_field_reader_reads_varints_and_refuses_over_long_ones() {
    // the encoding itself is tested in `crate::encoding`; here, the reader's use of it
    let mut bytes = Vec::new();
    for v in [i128::MIN, -1, 300] {
        push_varint(&mut bytes, zigzag(v));
    }
    let mut reader = FieldReader::new(bytes.as_slice());
    assert_eq!(reader.i128().unwrap(), i128::MIN);
    assert_eq!(reader.i128().unwrap(), -1);
    assert_eq!(reader.i128().unwrap(), 300);
    assert!(matches!(reader.i128(), Err(CheckpointProblem::Corrupt(m)) if m == "truncated"));
    // 19 bytes of continuation are over-long
    let mut reader = FieldReader::new([0xffu8; 20].as_slice());
    assert!(matches!(
        reader.varint(),
        Err(CheckpointProblem::Corrupt(m)) if m.contains("over-long")
    ));
}

#[test]
fn every_truncation_and_every_bit_flip_is_refused() {
    let scene = scene(&scene_text());
    let identity = RenderIdentity::of(&scene, None, None);
    let bytes = to_bytes(&identity, &partial_state(&scene));
    for length in (0..bytes.len()).step_by(7).chain([bytes.len() - 1]) {
        assert!(
            decode(&bytes[..length], &identity).is_err(),
            "truncated to {length} bytes"
        );
    }
    for position in (0..bytes.len()).step_by(5) {
        let mut damaged = bytes.clone();
        damaged[position] ^= 0x10;
        assert!(decode(&damaged, &identity).is_err(), "flip at {position}");
    }
    let mut damaged = bytes.clone();
    damaged[0] = b'X';
    assert!(matches!(
        decode(&damaged, &identity),
        Err(CheckpointProblem::NotACheckpoint)
    ));
    let mut other_version = bytes.clone();
    other_version[8] = 9;
    assert!(matches!(
        decode(&other_version, &identity),
        Err(CheckpointProblem::UnsupportedVersion(9))
    ));
    assert!(matches!(
        decode(b"", &identity),
        Err(CheckpointProblem::NotACheckpoint)
    ));
}

#[test]
fn another_scene_or_other_settings_are_a_mismatch_that_names_the_difference() {
    let scene_a = scene(&scene_text());
    let identity = RenderIdentity::of(&scene_a, None, None);
    let bytes = to_bytes(&identity, &partial_state(&scene_a));
    let refused = |other: &RenderIdentity| match decode(&bytes, other) {
        Err(CheckpointProblem::Mismatch(m)) => m,
        other => panic!("expected a mismatch, got {other:?}"),
    };
    let moved = scene(&scene_text().replace("radius = 1", "radius = 1.0001"));
    assert!(refused(&RenderIdentity::of(&moved, None, None)).contains("scene's content"));
    let more_samples = scene(&scene_text().replace("spp = 3", "spp = 4"));
    assert!(refused(&RenderIdentity::of(&more_samples, None, None))
        .contains("spp: checkpoint 3, this render 4"));
    assert_eq!(
        identity.compare(&RenderIdentity::of(&more_samples, None, None)),
        vec![Difference {
            field: IdentityField::Setting("spp".into()),
            this: "3".into(),
            other: "4".into(),
        }]
    );
    let other_sampler =
        scene(&scene_text().replace("spp = 3", "spp = 3\nsampler = \"independent\""));
    assert!(refused(&RenderIdentity::of(&other_sampler, None, None))
        .contains("sampler: checkpoint sobol, this render independent"));
    let cropped = Crop {
        x0: 0,
        y0: 0,
        x1: 5,
        y1: 5,
    };
    assert!(refused(&RenderIdentity::of(&scene_a, Some(cropped), None)).contains("crop"));
    // formatting and comments do not change the identity
    let reformatted = scene(&format!(
        "# a comment\n{}",
        scene_text().replace("= ", "=  ")
    ));
    assert_eq!(RenderIdentity::of(&reformatted, None, None), identity);
}

#[test]
fn a_state_inconsistent_with_its_tiles_is_refused_even_with_a_good_checksum() {
    let scene = scene(&scene_text());
    let identity = RenderIdentity::of(&scene, None, None);
    let mut state = partial_state(&scene);
    state.film.pixel_mut(0, 0).count += 1;
    let bytes = to_bytes(&identity, &state);
    match decode(&bytes, &identity) {
        Err(CheckpointProblem::Corrupt(m)) => assert!(m.contains("pixel (0, 0)"), "{m}"),
        other => panic!("{other:?}"),
    }
    let mut beyond = partial_state(&scene);
    beyond.tile_samples[0] = 4;
    assert!(matches!(
        decode(&to_bytes(&identity, &beyond), &identity),
        Err(CheckpointProblem::Corrupt(_))
    ));
}

#[test]
fn the_checkpoint_path_appends_the_extension() {
    assert_eq!(
        checkpoint_path_for(Path::new("out/a.png")),
        PathBuf::from("out/a.png.ckpt")
    );
}
