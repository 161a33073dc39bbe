//! Tests of the part format: round trips, the documented layout, truncation and damage, AOVs.

use super::*;
use crate::color::Color;
use crate::scene_file::parse_scene;

/// The part tests' scene: the shared unlit sphere.
fn scene_text() -> String {
    crate::test_support::sphere_scene(21, 13, 6)
}

fn identity(text: &str) -> RenderIdentity {
    RenderIdentity::of(
        &parse_scene(text, Path::new("part-test.toml")).unwrap(),
        None,
        None,
    )
}

fn coverage(x0: u32, y0: u32, x1: u32, y1: u32, a: u32, b: u32) -> Coverage {
    Coverage {
        crop: Crop { x0, y0, x1, y1 },
        samples: (a, b),
    }
}

/// A film holding `b − a` awkward samples (huge, tiny, negative) in every covered pixel.
fn film_for(header: &PartHeader) -> Film {
    let mut film = Film::new(header.width, header.height);
    let c = header.coverage.crop;
    for y in c.y0..c.y1 {
        for x in c.x0..c.x1 {
            for s in header.coverage.samples.0..header.coverage.samples.1 {
                let value = Color::new(x as f32 * 1e19, -(y as f32) * 1e-9, s as f32);
                film.pixel_mut(x, y).add_sample(value, 0.25 + s as f32);
            }
        }
    }
    film
}

#[test]
fn a_part_round_trips_its_header_and_exactly_its_sums() {
    let header = PartHeader::new(&identity(&scene_text()), coverage(3, 2, 20, 9, 1, 5));
    let film = film_for(&header);
    let bytes = to_bytes(&header, &film, None).unwrap();
    assert_eq!(&bytes[..8], b"GLINTPRT");
    assert_eq!(u32::from_le_bytes(bytes[8..12].try_into().unwrap()), 2);
    // a film of the crop alone writes the same bytes; one that misses a corner is refused
    let c = header.coverage.crop;
    let mut window = Film::window(c.x0, c.y0, c.x1 - c.x0, c.y1 - c.y0);
    for y in c.y0..c.y1 {
        for x in c.x0..c.x1 {
            *window.pixel_mut(x, y) = *film.pixel(x, y);
        }
    }
    assert_eq!(to_bytes(&header, &window, None).unwrap(), bytes);
    let short = Film::window(c.x0, c.y0, c.x1 - c.x0 - 1, c.y1 - c.y0);
    assert!(matches!(
        to_bytes(&header, &short, None),
        Err(PartProblem::Incomplete(m)) if m.contains("holds 3,2,19,9, not the part's crop 3,2,20,9")
    ));
    let (back, decoded, no_aovs) = decode(&bytes).unwrap();
    assert!(no_aovs.is_none());
    assert_eq!(back, header);
    assert_eq!(decoded, film, "covered pixels exact, all others empty");
    assert_eq!(back.render_identity(), Some(identity(&scene_text())));
    // through a file, atomically
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("p.glpart");
    write(&path, &header, &film, None).unwrap();
    assert_eq!(std::fs::read(&path).unwrap(), bytes);
    let reader = PartReader::open(&path).unwrap();
    assert_eq!(reader.header(), &header);
    let mut merged = Film::new(21, 13);
    reader.add_to(&mut merged, None).unwrap();
    assert_eq!(merged, film);
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
}

/// AOV sums of `set` for the part `header` over the crop window alone, with awkward values.
fn aov_window_for(header: &PartHeader, set: AovSet) -> AovFilm {
    use crate::aov::AovSample;
    use crate::math::Vec3;
    let c = header.coverage.crop;
    let mut aov = AovFilm::window(set, c.x0, c.y0, c.x1 - c.x0, c.y1 - c.y0);
    for y in c.y0..c.y1 {
        for x in c.x0..c.x1 {
            let i = aov.index_of(x, y);
            for s in header.coverage.samples.0..header.coverage.samples.1 {
                let traced = AovSample {
                    albedo: Color::new(x as f32 * 0.1, y as f32 * 1e-7, s as f32),
                    normal: Vec3::new(-1.0, 0.5, s as f32),
                    first_hit: (x % 3 != 0).then(|| (1e6 * y as f32, Vec3::splat(x as f32))),
                };
                let radiance = Color::new(x as f32, 2.0, -(s as f32));
                aov.add_sample(i, Some(&traced), radiance, 0.5, 7 + x as u64);
            }
            aov.set_ids(i, (y % 2 == 0).then_some((x, 2 * y)));
        }
    }
    aov
}

#[test]
fn a_part_with_aovs_carries_their_exact_sums_for_its_crop() {
    let set = AovSet::all();
    let header =
        PartHeader::new(&identity(&scene_text()), coverage(3, 2, 20, 9, 1, 5)).with_aovs(set);
    let film = film_for(&header);
    let window = aov_window_for(&header, set);
    let bytes = to_bytes(&header, &film, Some(&window)).unwrap();
    // the set is in the header, after the nine numbers
    let at = header_length(&bytes) - 6;
    assert_eq!(u16::from_le_bytes([bytes[at], bytes[at + 1]]), set.bits());
    let (back, decoded, aov) = decode(&bytes).unwrap();
    assert_eq!((back, decoded), (header.clone(), film.clone()));
    // the whole image's AOV film, holding exactly the window's sums at the crop
    let mut expected = AovFilm::new(set, 21, 13);
    expected.merge_block(3, 2, &window);
    assert_eq!(aov.as_ref(), Some(&expected));
    // the writer refuses AOVs the header does not name, and a header naming absent ones
    assert!(matches!(
        to_bytes(&header, &film, None),
        Err(PartProblem::Incomplete(m)) if m.contains("AOVs none, the part names albedo")
    ));
    let plain = PartHeader::new(&identity(&scene_text()), header.coverage);
    assert!(to_bytes(&plain, &film, Some(&window)).is_err());
    // merging it into films without (or with other) AOVs is refused
    let mut whole = Film::new(21, 13);
    let reader = PartReader::new(bytes.as_slice()).unwrap();
    assert!(matches!(
        reader.add_to(&mut whole, None),
        Err(PartProblem::Corrupt(m)) if m.contains("merged as one with none")
    ));
    // every cut is a truncation, every flipped bit is caught
    for length in 1..bytes.len() {
        assert!(
            matches!(decode(&bytes[..length]), Err(PartProblem::Truncated(_))),
            "{length} bytes"
        );
    }
    for position in (0..bytes.len()).step_by(7) {
        let mut damaged = bytes.clone();
        damaged[position] ^= 0x10;
        assert!(decode(&damaged).is_err(), "flip at {position}");
    }
    // parts with other AOV sets belong to other renders
    let depth = header.clone().with_aovs(AovSet::parse("depth").unwrap());
    assert!(!header.same_render(&depth));
    assert_eq!(
        header.differences(&depth),
        vec![format!(
            "AOVs (--aov): the first part {set}, this part depth"
        )]
    );
}

/// Bytes up to and including the header checksum.
fn header_length(bytes: &[u8]) -> usize {
    let version = u16::from_le_bytes([bytes[12], bytes[13]]) as usize;
    let at = 14 + version;
    let identity = u32::from_le_bytes(bytes[at..at + 4].try_into().unwrap()) as usize;
    at + 4 + identity + 9 * 4 + 2 + 4
}

#[test]
fn the_layout_is_little_endian_as_documented() {
    let id = identity(&scene_text());
    let header = PartHeader::new(&id, coverage(0, 0, 1, 1, 0, 1));
    let mut film = Film::new(21, 13);
    film.pixel_mut(0, 0)
        .add_sample(Color::new(1.0, -1.0, 0.0), 1.0);
    let bytes = to_bytes(&header, &film, None).unwrap();
    let version = env!("CARGO_PKG_VERSION").as_bytes();
    let mut expected = b"GLINTPRT".to_vec();
    expected.extend(2u32.to_le_bytes());
    expected.extend((version.len() as u16).to_le_bytes());
    expected.extend(version);
    expected.extend((id.to_bytes().len() as u32).to_le_bytes());
    expected.extend(id.to_bytes());
    for v in [21u32, 13, 6, 0, 0, 1, 1, 0, 1] {
        expected.extend(v.to_le_bytes());
    }
    expected.extend(0u16.to_le_bytes()); // no AOVs
    expected.extend(crc32fast::hash(&expected).to_le_bytes());
    // 1.0 is 2^40 in fixed point: zig-zag 2^41, in LEB128 (7 bits a byte, low first) five
    // bytes of zeros then bit 6 of the sixth; -1.0 zig-zags to 2^41 - 1: 41 ones; 0 is 0;
    // the weight is 2^41 again
    let two_41 = [0x80, 0x80, 0x80, 0x80, 0x80, 0x40];
    let two_41_minus_1 = [0xff, 0xff, 0xff, 0xff, 0xff, 0x3f];
    expected.extend(two_41);
    expected.extend(two_41_minus_1);
    expected.push(0);
    expected.extend(two_41);
    expected.extend(crc32fast::hash(&expected).to_le_bytes());
    assert_eq!(bytes, expected);
}

#[test]
fn every_truncation_and_every_damaged_byte_is_refused() {
    let header = PartHeader::new(&identity(&scene_text()), coverage(0, 0, 21, 13, 0, 6));
    let bytes = to_bytes(&header, &film_for(&header), None).unwrap();
    // every length: inside the magic, the header, the sums, the checksum
    for length in 0..bytes.len() {
        let problem = decode(&bytes[..length]).expect_err(&format!("{length} bytes"));
        // the reader knows how many numbers follow the header, so every cut is a truncation
        match (length, &problem) {
            (0, PartProblem::NotAPart) | (1.., PartProblem::Truncated(_)) => {}
            other => panic!("{other:?}"),
        }
    }
    for position in 0..bytes.len() {
        for flip in [0x01u8, 0x80] {
            let mut damaged = bytes.clone();
            damaged[position] ^= flip;
            assert!(decode(&damaged).is_err(), "flip {flip:#x} at {position}");
        }
    }
    let mut longer = bytes.clone();
    longer.push(0);
    assert!(matches!(decode(&longer), Err(PartProblem::Corrupt(m)) if m.contains("after")));
    let mut future = bytes.clone();
    future[8] = 3;
    assert!(matches!(
        decode(&future),
        Err(PartProblem::UnsupportedVersion(3))
    ));
    let mut old = bytes.clone();
    old[8] = 1;
    assert!(matches!(
        decode(&old),
        Err(PartProblem::UnsupportedVersion(1))
    ));
    assert!(matches!(
        decode(b"P6 not a part at all"),
        Err(PartProblem::NotAPart)
    ));
}

#[test]
fn a_header_with_a_good_checksum_but_impossible_fields_is_refused() {
    let id = identity(&scene_text());
    for (cov, what) in [
        (coverage(0, 0, 22, 13, 0, 6), "outside"),
        (coverage(5, 0, 5, 13, 0, 6), "empty"),
        (coverage(0, 0, 21, 13, 3, 3), "sample range"),
        (coverage(0, 0, 21, 13, 0, 7), "beyond 6 spp"),
    ] {
        let header = PartHeader::new(&id, cov);
        // the header alone, without the writer's own checks
        let mut out = HashingWriter::new(Vec::new());
        encode_header(&header, &mut out).unwrap();
        match PartReader::new(out.into_inner().as_slice()) {
            Err(PartProblem::Corrupt(m)) => assert!(m.contains(what), "{m}"),
            Err(other) => panic!("{other:?}"),
            Ok(_) => panic!("accepted {cov:?}"),
        }
    }
}

#[test]
fn a_film_that_does_not_hold_the_coverage_is_not_written() {
    let header = PartHeader::new(&identity(&scene_text()), coverage(0, 0, 4, 4, 0, 6));
    let mut film = film_for(&header);
    film.pixel_mut(3, 3).count -= 1;
    assert!(matches!(
        to_bytes(&header, &film, None),
        Err(PartProblem::Incomplete(m)) if m.contains("pixel (3, 3)")
    ));
    let dir = tempfile::tempdir().unwrap();
    assert!(write(&dir.path().join("p.glpart"), &header, &film, None).is_err());
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

#[test]
fn parts_of_other_scenes_or_settings_are_told_apart() {
    let a = PartHeader::new(&identity(&scene_text()), coverage(0, 0, 21, 13, 0, 6));
    let moved = PartHeader::new(
        &identity(&scene_text().replace("radius = 1", "radius = 2")),
        a.coverage,
    );
    assert!(!a.same_render(&moved));
    assert!(a.differences(&moved).iter().any(|d| d.contains("scene")));
    let more = PartHeader::new(
        &identity(&scene_text().replace("spp = 6", "spp = 8")),
        a.coverage,
    );
    assert!(a
        .differences(&more)
        .contains(&"spp: the first part 6, this part 8".to_string()));
    let spp = Difference {
        field: IdentityField::Setting("spp".into()),
        this: "6".into(),
        other: "8".into(),
    };
    assert!(a.compare(&more).contains(&spp));
    let mut newer = a.clone();
    newer.glint_version = "9.9.9".into();
    assert_eq!(
        a.differences(&newer),
        vec![format!(
            "glint version: the first part {}, this part 9.9.9",
            env!("CARGO_PKG_VERSION")
        )]
    );
    let other_crop = PartHeader::new(&identity(&scene_text()), coverage(0, 0, 1, 1, 0, 1));
    assert!(a.same_render(&other_crop), "coverage is not identity");
    assert!(is_part_path(Path::new("x/p.GLPART")) && !is_part_path(Path::new("p.png")));
}
