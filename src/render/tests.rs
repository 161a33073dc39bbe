//! Unit tests of the render loop: tiles, resume checks, the tile-pass queue, thread-count
//! determinism and the pass schedule.

use super::*;

#[test]
fn tiles_cover_the_image_exactly_once() {
    let ts = tiles(37, 20, None);
    let mut covered = vec![0u8; 37 * 20];
    for t in &ts {
        for y in t.y0..t.y0 + t.height {
            for x in t.x0..t.x0 + t.width {
                covered[(y * 37 + x) as usize] += 1;
            }
        }
    }
    assert!(covered.iter().all(|&c| c == 1));
    let cropped = tiles(
        37,
        20,
        Some(Crop {
            x0: 5,
            y0: 3,
            x1: 30,
            y1: 4,
        }),
    );
    assert_eq!(cropped.iter().map(|t| t.width * t.height).sum::<u32>(), 25);
}

#[test]
fn the_memory_estimate_counts_the_film_and_the_output() {
    assert_eq!(
        memory_estimate(100, 10),
        1000 * (std::mem::size_of::<PixelSum>() as u64 + 19)
    );
    // the largest resolution does not overflow
    assert!(memory_estimate(u32::MAX, u32::MAX) > 1 << 60);
}

fn small_scene(width: u32, height: u32) -> Scene {
    let mut b = crate::scene::SceneBuilder::default();
    b.settings.width = width;
    b.settings.height = height;
    b.settings.spp = 4;
    b.build().unwrap()
}

#[test]
fn a_crop_rendered_into_its_own_film_has_the_sums_of_the_whole_images_film() {
    let scene = small_scene(40, 20);
    let crop = Crop {
        x0: 5,
        y0: 3,
        x1: 30,
        y1: 17,
    };
    let options = RenderOptions {
        crop: Some(crop),
        sample_range: Some((1, 3)),
        ..RenderOptions::default()
    };
    let whole = render(&scene, &options, None).unwrap().state.film;
    let state = RenderState::for_crop(&scene, crop, 1);
    assert_eq!((state.film.width(), state.film.height()), (25, 14));
    let window = render(&scene, &options, Some(state)).unwrap().state.film;
    assert_eq!(window.origin(), (5, 3));
    for y in crop.y0..crop.y1 {
        for x in crop.x0..crop.x1 {
            assert_eq!(window.pixel(x, y), whole.pixel(x, y), "({x}, {y})");
            assert_eq!(window.pixel(x, y).count, 2);
        }
    }
    // a window film is only good for its own crop
    let other = RenderOptions {
        crop: Some(Crop { x0: 6, ..crop }),
        ..RenderOptions::default()
    };
    let state = RenderState::for_crop(&scene, crop, 0);
    assert!(matches!(
        render(&scene, &other, Some(state)),
        Err(RenderError::ResumeFilm { .. })
    ));
}

#[test]
fn a_resume_state_that_does_not_fit_is_an_error_not_a_panic() {
    let scene = small_scene(40, 20);
    let options = RenderOptions::default();
    // a state of another image size
    let other = RenderState::new(&small_scene(20, 20), None, 0);
    assert!(matches!(
        render(&scene, &options, Some(other)),
        Err(RenderError::ResumeFilm {
            film_width: 20,
            width: 40,
            ..
        })
    ));
    // a state of a crop window resumed without it
    let crop = Crop {
        x0: 0,
        y0: 0,
        x1: 16,
        y1: 16,
    };
    let cropped = RenderState::new(&scene, Some(crop), 0);
    assert!(matches!(
        render(&scene, &options, Some(cropped)),
        Err(RenderError::ResumeTiles {
            state: 1,
            expected: 6
        })
    ));
    // a tile past the end of the sample range
    let mut beyond = RenderState::new(&scene, None, 0);
    beyond.tile_samples[2] = 5;
    assert_eq!(
        render(&scene, &options, Some(beyond)).err(),
        Some(RenderError::ResumeSamples {
            tile: 2,
            next: 5,
            first: 0,
            end: 4
        })
    );
    // a tile count that disagrees with the tile list
    let mut short = RenderState::new(&scene, None, 0);
    short.tile_samples.pop();
    assert!(matches!(
        render(&scene, &options, Some(short)),
        Err(RenderError::ResumeTiles { .. })
    ));
    // the options themselves
    let outside = RenderOptions {
        crop: Some(Crop { x1: 41, ..crop }),
        ..RenderOptions::default()
    };
    assert!(matches!(
        render(&scene, &outside, None),
        Err(RenderError::Crop { .. })
    ));
    let backwards = RenderOptions {
        sample_range: Some((3, 2)),
        ..RenderOptions::default()
    };
    assert!(matches!(
        render(&scene, &backwards, None),
        Err(RenderError::SampleRange { first: 3, end: 2 })
    ));
    // and a state that fits is resumed to the end
    let mut half = RenderState::new(&scene, None, 0);
    half.tile_samples.fill(0);
    let done = render(&scene, &options, Some(half)).unwrap();
    assert_eq!(done.outcome, Outcome::Complete);
}

#[test]
fn the_queue_hands_out_the_least_sampled_tile_first_and_counts_unsampled_tiles() {
    // a resumed state: tile 2 is done, tile 1 at sample 3, tiles 0 and 3 not started (range 0..4)
    let mut q = TileQueue::new(&[0, 3, 4, 0], 0, 4);
    assert!(!q.every_pixel_sampled());
    assert_eq!(q.pop(), Some((0, 0)));
    assert_eq!(q.pop(), Some((3, 0)));
    // tile 0's first pass ends while tile 3's is in flight: the time limit stays disarmed
    q.finished(0, 0, 1);
    assert!(!q.every_pixel_sampled());
    assert_eq!(
        q.pop(),
        Some((0, 1)),
        "sample 1 of tile 0 comes before sample 3 of tile 1"
    );
    q.finished(3, 0, 1);
    assert!(q.every_pixel_sampled());
    assert_eq!(q.pop(), Some((3, 1)));
    assert_eq!(q.pop(), Some((1, 3)));
    q.finished(1, 3, 4); // tile 1 is done and does not come back
    assert_eq!(q.pop(), None);
    q.finished(0, 1, 2);
    assert_eq!(q.pop(), Some((0, 2)));
    // a sample range that starts later: tiles at its first sample are the unsampled ones
    let later = TileQueue::new(&[5, 6], 5, 8);
    assert!(!later.every_pixel_sampled());
    assert!(TileQueue::new(&[6, 6], 5, 8).every_pixel_sampled());
}

#[test]
fn any_thread_count_renders_the_same_film_and_counters() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/cornell.toml");
    let mut scene = crate::scene_file::load_scene(&path).unwrap();
    scene.set_resolution(53, 37); // partial tiles on two edges
    let run = |threads| {
        let options = RenderOptions {
            threads: Some(threads),
            sample_range: Some((2, 9)), // passes of 2, 4 and 1 samples
            ..RenderOptions::default()
        };
        let out = render(&scene, &options, None).unwrap();
        assert_eq!(out.outcome, Outcome::Complete);
        out.state
    };
    let one = run(1);
    assert!(one.tile_samples.iter().all(|&s| s == 9));
    assert!(one.counters.shadow > 0 && one.counters.refraction > 0);
    for threads in [2, 3, 8] {
        assert_eq!(run(threads), one, "{threads} threads");
    }
}

#[test]
fn pass_schedule_reaches_the_end() {
    let mut done = 0;
    let mut passes = 0;
    while done < 100 {
        done = pass_end(done, 100);
        passes += 1;
    }
    assert_eq!(done, 100);
    assert!(passes < 12);
}
