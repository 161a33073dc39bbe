//! The farm's engine-free core end to end: `glint render … -o NAME.glpart` and `--piece`,
//! `glint merge` and `glint plan`, through the binary. Parts split by tiles, by samples (at
//! boundaries that are not the progressive passes') and both, rendered with different thread
//! counts, merge to exactly the bytes of a one-machine render; bad sets of parts are refused.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::cli::{files, glint, ok, refused, strings, GLINT};
use common::render::{crop, film};
use common::scenes::example;

/// The Cornell box (area light, mirror, glass, rough metal) made small.
const SIZE: [&str; 6] = ["--width", "40", "--height", "36", "--spp", "7"];

fn cornell() -> PathBuf {
    example("cornell.toml")
}

/// `glint render` of the small Cornell box with `extra` arguments.
fn render(dir: &Path, extra: &[&str]) {
    let scene = cornell();
    let mut args = vec!["render", scene.to_str().unwrap(), "--quiet"];
    args.extend(SIZE);
    args.extend(extra);
    ok(glint(dir, &args));
}

/// The one-machine images (PNG and EXR) to compare merges with.
fn reference(dir: &Path) -> (Vec<u8>, Vec<u8>) {
    render(dir, &["-o", "reference.png", "--threads", "2"]);
    render(dir, &["-o", "reference.exr", "--threads", "2"]);
    (
        std::fs::read(dir.join("reference.png")).unwrap(),
        std::fs::read(dir.join("reference.exr")).unwrap(),
    )
}

/// Merges `parts` to PNG and EXR and checks both against the reference bytes.
#[track_caller]
fn assert_merges_exactly(dir: &Path, parts: &[&str], reference: &(Vec<u8>, Vec<u8>)) {
    for (out, expected) in [("merged.png", &reference.0), ("merged.exr", &reference.1)] {
        let mut args = vec!["merge"];
        args.extend(parts);
        args.extend(["-o", out, "--quiet"]);
        ok(glint(dir, &args));
        assert!(
            std::fs::read(dir.join(out)).unwrap() == *expected,
            "{out} of {parts:?} differs from the one-machine render"
        );
        std::fs::remove_file(dir.join(out)).unwrap();
    }
}

#[test]
fn parts_split_by_tiles_samples_or_both_merge_to_the_one_machine_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let dir = dir.path();
    let expected = reference(dir);

    // by tiles: crops off the tile grid, one thread, two, three
    render(
        dir,
        &["--crop", "0,0,40,13", "-o", "t0.glpart", "--threads", "1"],
    );
    render(
        dir,
        &["--crop", "0,13,17,36", "-o", "t1.glpart", "--threads", "2"],
    );
    render(
        dir,
        &["--crop", "17,13,40,36", "-o", "t2.glpart", "--threads", "3"],
    );
    assert_merges_exactly(dir, &["t2.glpart", "t0.glpart", "t1.glpart"], &expected);

    // by samples, at 3 and 5: not boundaries of the progressive passes (1, 2, 4, 8, …)
    render(
        dir,
        &[
            "--sample-range",
            "0..3",
            "-o",
            "s0.glpart",
            "--threads",
            "1",
        ],
    );
    render(
        dir,
        &[
            "--sample-range",
            "3..=4",
            "-o",
            "s1.glpart",
            "--threads",
            "2",
        ],
    );
    render(dir, &["--sample-range", "5..7", "-o", "s2.glpart"]);
    assert_merges_exactly(dir, &["s1.glpart", "s2.glpart", "s0.glpart"], &expected);

    // mixed, and several pieces in one process
    render(
        dir,
        &[
            "--piece",
            "0,0,40,20:0..2:m0.glpart",
            "--piece",
            "0,0,40,20:2..7:m1.glpart",
            "--piece",
            "0,20,40,36:*:m2.glpart",
            "--threads",
            "2",
        ],
    );
    assert_merges_exactly(dir, &["m0.glpart", "m1.glpart", "m2.glpart"], &expected);
    render(dir, &["--piece", "*:*:whole.glpart", "--threads", "1"]);
    assert_merges_exactly(dir, &["whole.glpart"], &expected);
}

/// Every job of `glint plan` run as its arguments say, in one folder, then its merge.
fn run_plan(dir: &Path, by: &str, parts: &str) -> serde_json::Value {
    let scene = cornell();
    let mut args = vec![
        "plan",
        scene.to_str().unwrap(),
        "--parts",
        parts,
        "--by",
        by,
    ];
    args.extend(SIZE);
    let plan: serde_json::Value = serde_json::from_slice(&ok(glint(dir, &args)).stdout).unwrap();
    for job in plan["jobs"].as_array().unwrap() {
        let mut with = strings(&job["args"]);
        with.extend(["--quiet", "--threads", "1"]);
        ok(glint(dir, &with));
        for output in job["outputs"].as_array().unwrap() {
            assert!(dir.join(output.as_str().unwrap()).exists());
        }
    }
    plan
}

#[test]
fn plans_by_tiles_and_by_samples_merge_exactly_and_list_their_inputs() {
    let dir = tempfile::tempdir().unwrap();
    let dir = dir.path();
    let expected = reference(dir);
    for (by, parts) in [("tiles", "3"), ("samples", "4"), ("auto", "2")] {
        let plan = run_plan(dir, by, parts);
        assert_eq!(plan["glint_version"], env!("CARGO_PKG_VERSION"));
        assert_eq!(
            (&plan["width"], &plan["height"], &plan["spp"]),
            (&40.into(), &36.into(), &7.into())
        );
        assert_eq!(plan["inputs"], serde_json::json!(["cornell.toml"]));
        assert_eq!(plan["frames"], serde_json::Value::Null);
        assert!(by == "auto" || plan["by"] == by);
        let jobs = plan["jobs"].as_array().unwrap();
        assert_eq!(jobs.len(), parts.parse::<usize>().unwrap());
        let merges = plan["merges"].as_array().unwrap();
        assert_eq!(merges.len(), 1);
        let inputs = strings(&merges[0]["inputs"]);
        assert_merges_exactly(dir, &inputs, &expected);
        for input in inputs {
            std::fs::remove_file(dir.join(input)).unwrap();
        }
    }
}

#[test]
fn auto_gives_processes_several_pieces_when_parts_are_too_small_and_they_merge_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let dir = dir.path();
    let scene = cornell();
    let scene = scene.to_str().unwrap();
    // 64² at 1 spp: 16 one-tile parts would be mostly fixed cost (about 2 ms each against well
    // under 1 ms of samples)
    let size = ["--width", "64", "--height", "64", "--spp", "1"];
    let mut args = vec!["plan", scene, "--parts", "16"];
    args.extend(size);
    let plan: serde_json::Value = serde_json::from_slice(&ok(glint(dir, &args)).stdout).unwrap();
    assert_eq!(plan["by"], "tiles");
    assert_eq!(
        (&plan["parts"], &plan["requested_parts"]),
        (&16.into(), &16.into())
    );
    let jobs = plan["jobs"].as_array().unwrap();
    assert!(jobs.len() > 1 && jobs.len() < 16, "{plan}");
    let reason = plan["reason"].as_str().unwrap();
    assert!(reason.starts_with("16 parts would spend"), "{reason}");
    assert!(
        reason.contains("tile pieces taken across the image, keep it at"),
        "{reason}"
    );
    assert!(plan["estimated_fixed_seconds"].as_f64().unwrap() > 0.0);
    let mut outputs = Vec::new();
    for job in jobs {
        let job_args = strings(&job["args"]);
        assert!(
            job_args.contains(&"--piece") && !job_args.contains(&"-o"),
            "{job}"
        );
        let mut with = job_args.clone();
        with.extend(["--quiet", "--threads", "1"]);
        ok(glint(dir, &with));
        for output in job["outputs"].as_array().unwrap() {
            outputs.push(output.as_str().unwrap().to_string());
        }
    }
    // piece j of job k is every jobs-th piece: job 0 renders pieces 0, jobs, 2·jobs, …
    assert_eq!(
        jobs[0]["outputs"][1],
        format!("part-f0000-j{:04}.glpart", jobs.len())
    );
    let merge_inputs = strings(&plan["merges"][0]["inputs"]);
    outputs.sort();
    assert_eq!(outputs, merge_inputs);
    let mut reference = vec!["render", scene, "-o", "reference.png", "--quiet"];
    reference.extend(size);
    ok(glint(dir, &reference));
    let mut merge = vec!["merge"];
    merge.extend(&merge_inputs);
    merge.extend(["-o", "merged.png", "--quiet"]);
    ok(glint(dir, &merge));
    assert!(
        std::fs::read(dir.join("merged.png")).unwrap()
            == std::fs::read(dir.join("reference.png")).unwrap(),
        "the merged pieces differ from the one-machine render"
    );
    // asked for explicitly, tiles stay one process per part, with a note on stderr
    let mut args = vec!["plan", scene, "--parts", "16", "--by", "tiles"];
    args.extend(size);
    let out = ok(glint(dir, &args));
    let plan: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(plan["jobs"].as_array().unwrap().len(), 16);
    assert_eq!(plan["reason"], "tiles as asked, one process per part");
    assert!(String::from_utf8_lossy(&out.stderr).contains("`--by auto` plans that"));
}

#[test]
fn plan_size_flags_use_the_render_commands_ranges() {
    let dir = tempfile::tempdir().unwrap();
    let scene = cornell();
    let scene = scene.to_str().unwrap();
    for (flag, value, range) in [
        ("--width", "0", "from 1 to 32768"),
        ("--height", "-5", "from 1 to 32768"),
        ("--spp", "99999999", "from 1 to 1048576"),
    ] {
        refused(
            glint(dir.path(), &["plan", scene, "--parts", "2", flag, value]),
            &[flag, range, &format!("got `{value}`")],
        );
    }
}

#[test]
fn a_plan_lists_mesh_files_and_frames() {
    let dir = tempfile::tempdir().unwrap();
    let dir = dir.path();
    std::fs::create_dir(dir.join("meshes")).unwrap();
    std::fs::write(
        dir.join("meshes/tri.obj"),
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
    )
    .unwrap();
    std::fs::write(
        dir.join("scene.toml"),
        "[render]\nwidth = 64\nheight = 32\nspp = 4\n[camera]\nposition = [0, 0, 5]\nlook_at = [0, 0, 0]\n\
         [[objects]]\ntype = \"mesh\"\nfile = \"./meshes/tri.obj\"\n\
         [[objects]]\ntype = \"group\"\nobjects = [{ type = \"mesh\", file = \"meshes/tri.obj\" }]\n",
    )
    .unwrap();
    let out = ok(glint(
        dir,
        &[
            "plan",
            "scene.toml",
            "--parts",
            "2",
            "--by",
            "samples",
            "--frames",
            "3..=5",
        ],
    ));
    let plan: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(plan["scene"], "scene.toml");
    assert_eq!(
        plan["inputs"],
        serde_json::json!(["scene.toml", "meshes/tri.obj"])
    );
    assert_eq!(plan["frames"], serde_json::json!([3, 6]));
    let jobs = plan["jobs"].as_array().unwrap();
    assert_eq!(jobs.len(), 6);
    assert_eq!(jobs[5]["id"], 5);
    assert_eq!(jobs[5]["frame"], 5);
    assert_eq!(
        jobs[5]["args"],
        serde_json::json!([
            "render",
            "scene.toml",
            "--crop",
            "0,0,64,32",
            "--sample-range",
            "2..4",
            "--frame",
            "5",
            "-o",
            "part-f0005-j0001.glpart"
        ])
    );
    let merges = plan["merges"].as_array().unwrap();
    assert_eq!(merges.len(), 3);
    assert_eq!(
        merges[0],
        serde_json::json!({"frame": 3, "inputs": ["part-f0003-j0000.glpart", "part-f0003-j0001.glpart"]})
    );
    refused(
        glint(
            dir,
            &["plan", "scene.toml", "--parts", "5", "--by", "samples"],
        ),
        &["--parts 5", "1 to 4 parts by samples"],
    );
    refused(
        glint(
            dir,
            &["plan", "scene.toml", "--parts", "2", "--frames", "4..4"],
        ),
        &["--frames", "empty"],
    );
}

#[test]
fn merge_refuses_mixed_overlapping_incomplete_and_damaged_parts_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let dir = dir.path();
    render(dir, &["--crop", "0,0,40,20", "-o", "top.glpart"]);
    render(
        dir,
        &[
            "--crop",
            "0,20,40,36",
            "--sample-range",
            "0..4",
            "-o",
            "low.glpart",
        ],
    );
    render(
        dir,
        &[
            "--crop",
            "0,10,40,36",
            "--sample-range",
            "3..7",
            "-o",
            "wide.glpart",
        ],
    );
    render(
        dir,
        &[
            "--crop",
            "0,20,40,36",
            "--sample-range",
            "4..7",
            "-o",
            "rest.glpart",
        ],
    );
    render(
        dir,
        &[
            "--crop",
            "0,20,40,36",
            "--sample-range",
            "4..7",
            "--seed",
            "9",
            "-o",
            "seed.glpart",
        ],
    );
    let merge = |parts: &[&str], extra: &[&str]| {
        let mut args = vec!["merge"];
        args.extend(parts);
        args.extend(["-o", "out.exr"]);
        args.extend(extra);
        glint(dir, &args)
    };
    refused(
        merge(&["top.glpart", "low.glpart", "seed.glpart"], &[]),
        &[
            "seed.glpart: belongs to a different render than top.glpart",
            "seed",
        ],
    );
    refused(
        merge(&["top.glpart", "low.glpart", "wide.glpart"], &[]),
        &["wide.glpart: overlaps top.glpart", "0,10,40,20:3..7"],
    );
    let missing = refused(
        merge(&["top.glpart", "low.glpart"], &[]),
        &[
            "out.exr: the parts leave",
            "0,20,40,36:4..7",
            "--allow-incomplete",
        ],
    );
    assert!(!missing.contains("0,0,"), "{missing}");

    // damaged and truncated copies of a good part
    let good = std::fs::read(dir.join("rest.glpart")).unwrap();
    let mut damaged = good.clone();
    let middle = good.len() / 2;
    damaged[middle] ^= 0x04;
    std::fs::write(dir.join("damaged.glpart"), &damaged).unwrap();
    std::fs::write(dir.join("short.glpart"), &good[..good.len() - 9]).unwrap();
    std::fs::write(dir.join("text.glpart"), "hello").unwrap();
    refused(
        merge(&["top.glpart", "low.glpart", "damaged.glpart"], &[]),
        &["damaged.glpart: the part is damaged"],
    );
    refused(
        merge(&["top.glpart", "low.glpart", "short.glpart"], &[]),
        &["short.glpart: the part is truncated"],
    );
    refused(
        merge(&["text.glpart"], &[]),
        &["text.glpart: not a glint part"],
    );
    refused(
        merge(&["top.glpart", "nowhere.glpart"], &[]),
        &["nowhere.glpart: cannot read the part"],
    );
    assert!(!dir.join("out.exr").exists(), "nothing written");
    ok(merge(
        &["top.glpart", "low.glpart", "rest.glpart"],
        &["--quiet"],
    ));
    assert!(dir.join("out.exr").exists());
}

#[test]
fn allow_incomplete_normalises_each_pixel_by_its_own_samples() {
    let dir = tempfile::tempdir().unwrap();
    let dir = dir.path();
    render(dir, &["--crop", "0,0,40,20", "-o", "top.glpart"]);
    render(
        dir,
        &[
            "--crop",
            "8,20,24,36",
            "--sample-range",
            "1..3",
            "-o",
            "few.glpart",
        ],
    );
    let out = ok(glint(
        dir,
        &[
            "merge",
            "top.glpart",
            "few.glpart",
            "-o",
            "partial.exr",
            "--allow-incomplete",
        ],
    ));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("warning: the parts leave"), "{stderr}");
    let (_, _, merged) = glint::image_io::read_exr(&dir.join("partial.exr")).unwrap();
    // the expected pixels, from the parts' own sums: Σw·L / Σw of what each pixel has
    let mut film = glint::film::Film::new(40, 36);
    for name in ["top.glpart", "few.glpart"] {
        let bytes = std::fs::read(dir.join(name)).unwrap();
        let (_, part, _) = glint::farm::part::decode(&bytes).unwrap();
        film.merge(&part);
    }
    assert_eq!(merged, film.to_rgb());
    for y in 20..36 {
        for x in (0..8).chain(24..40) {
            assert_eq!(merged[y * 40 + x], glint::color::Color::ZERO, "({x}, {y})");
        }
    }
    assert!(
        merged[25 * 40 + 10].max_element() > 0.0,
        "lit pixels in the few-sample part"
    );
}

#[test]
fn part_flags_are_checked_before_rendering() {
    let dir = tempfile::tempdir().unwrap();
    let dir = dir.path();
    let scene = cornell();
    let scene = scene.to_str().unwrap();
    let run = |extra: &[&str]| {
        let mut args = vec!["render", scene, "--quiet"];
        args.extend(SIZE);
        args.extend(extra);
        glint(dir, &args)
    };
    refused(
        run(&["--crop", "0,0,41,36", "-o", "p.glpart"]),
        &["p.glpart", "outside the 40x36 image"],
    );
    refused(
        run(&["--crop", "5,0,5,36", "-o", "p.glpart"]),
        &["is empty"],
    );
    refused(
        run(&["--crop", "1,2,3", "-o", "p.glpart"]),
        &["--crop", "four whole numbers"],
    );
    refused(
        run(&["--sample-range", "3..3", "-o", "p.glpart"]),
        &["empty"],
    );
    refused(
        run(&["--sample-range", "0..8", "-o", "p.glpart"]),
        &["beyond the render's 7 samples"],
    );
    refused(
        run(&["--sample-range", "0..2", "-o", "p.png"]),
        &["-o NAME.glpart"],
    );
    refused(
        run(&["--piece", "0,0,4,4:0..2"]),
        &["--piece", "X0,Y0,X1,Y1:A..B:NAME.glpart"],
    );
    refused(run(&["--piece", "*:*:a.png"]), &["must end in .glpart"]);
    refused(
        run(&["--piece", "*:0..2:a.glpart", "--piece", "*:2..4:a.glpart"]),
        &["another piece"],
    );
    refused(
        run(&["--piece", "*:*:a.glpart", "-o", "b.glpart"]),
        &["leave out -o"],
    );
    refused(
        run(&["--piece", "*:*:no/such/a.glpart"]),
        &["does not exist"],
    );
    refused(
        run(&["--time-limit", "5", "-o", "p.glpart"]),
        &["--time-limit is not available"],
    );
    assert_eq!(
        std::fs::read_dir(dir).unwrap().count(),
        0,
        "nothing written"
    );
}

/// Through the library: every split point of the samples, and every crop edge along both axes,
/// gives the one-piece film exactly (the progressive passes' boundaries play no part).
#[test]
fn any_sample_split_and_any_crop_edge_sums_to_the_same_film() {
    use glint::render::{Crop, RenderOptions};
    let text = std::fs::read_to_string(cornell()).unwrap();
    let mut builder = glint::scene_file::parse_scene_builder(&text, &cornell()).unwrap();
    builder.settings.width = 12;
    builder.settings.height = 10;
    builder.settings.spp = 9;
    let scene = builder.build().unwrap();
    let piece = |crop: Option<Crop>, samples: (u32, u32), threads: usize| {
        let options = RenderOptions {
            threads: Some(threads),
            crop,
            sample_range: Some(samples),
            ..RenderOptions::default()
        };
        film(&scene, &options)
    };
    let whole = piece(None, (0, 9), 2);
    for k in 1..9 {
        let mut film = piece(None, (k, 9), 1);
        film.merge(&piece(None, (0, k), 2));
        assert!(film == whole, "samples split at {k}");
    }
    for x in 1..12 {
        let mut film = piece(Some(crop(0, 0, x, 10)), (0, 9), 1);
        film.merge(&piece(Some(crop(x, 0, 12, 10)), (0, 9), 2));
        assert!(film == whole, "crop edge at x = {x}");
    }
    for y in 1..10 {
        let mut film = piece(Some(crop(0, y, 12, 10)), (0, 9), 2);
        film.merge(&piece(Some(crop(0, 0, 12, y)), (0, 9), 1));
        assert!(film == whole, "crop edge at y = {y}");
    }
}

#[test]
fn an_interrupted_part_render_keeps_finished_pieces_and_writes_no_unfinished_one() {
    let dir = tempfile::tempdir().unwrap();
    let dir = dir.path();
    let scene = cornell();
    let mut args = vec![
        "render",
        scene.to_str().unwrap(),
        "--quiet",
        "--threads",
        "1",
    ];
    args.extend(SIZE);
    // the first piece takes 3 tiles x 1 pass; the hook fires during the second
    args.extend([
        "--piece",
        "0,0,40,16:0..1:first.glpart",
        "--piece",
        "*:*:second.glpart",
        "--test-cancel-after",
        "5",
    ]);
    let output = glint(dir, &args);
    let message = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(130), "{message}");
    assert!(
        message.contains("second.glpart was not written"),
        "{message}"
    );
    assert_eq!(files(dir), vec!["first.glpart".to_string()]);
}

/// Parts rendered with the portable kernels forced (`GLINT_KERNELS=portable`, the library issue's
/// switch) and with the default (AVX2 where the CPU has it) merge to the one-machine bytes. On a
/// build without that switch the variable is ignored and this checks only the default kernels.
#[test]
fn parts_rendered_with_portable_and_default_kernels_merge_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let dir = dir.path();
    let expected = reference(dir);
    let scene = cornell();
    for (crop, file, kernels) in [
        ("0,0,40,20", "k0.glpart", "portable"),
        ("0,20,40,36", "k1.glpart", "auto"),
    ] {
        let mut args = vec!["render", scene.to_str().unwrap(), "--quiet"];
        args.extend(SIZE);
        args.extend(["--crop", crop, "-o", file]);
        ok(Command::new(GLINT)
            .args(&args)
            .env("GLINT_KERNELS", kernels)
            .current_dir(dir)
            .output()
            .unwrap());
    }
    assert_merges_exactly(dir, &["k0.glpart", "k1.glpart"], &expected);
}
