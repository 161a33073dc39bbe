"""Pieces of glint-farm that need no cluster: output names, work, progress, the blob cache."""

from __future__ import annotations

import pytest

from glint_farm import bundle
from glint_farm import glint as g
from glint_farm.progress import Progress, job_work

PLAN = {"width": 100, "height": 50, "spp": 16}


def test_frame_output_pads_to_the_number_of_hashes():
    assert g.frame_output("out/shot_####.png", 7, 240) == "out/shot_0007.png"
    assert g.frame_output("f#.exr", 12, 20) == "f12.exr"
    assert g.frame_output("still.png", None, 1) == "still.png"
    with pytest.raises(g.SceneError, match="####"):
        g.frame_output("still.png", 3, 2)


def test_job_work_counts_pixel_samples_of_crops_ranges_and_pieces():
    crop = {"args": ["render", "s.toml", "--crop", "0,0,10,5", "-o", "p.glpart"]}
    assert job_work(crop, PLAN) == 10 * 5 * 16
    samples = {"args": ["render", "s.toml", "--sample-range", "4..12", "-o", "p.glpart"]}
    assert job_work(samples, PLAN) == 100 * 50 * 8
    pieces = {"args": ["render", "s.toml", "--piece", "*:0..2:a.glpart", "--piece", "0,0,1,1:*:b"]}
    assert job_work(pieces, PLAN) == 100 * 50 * 2 + 16


def test_collect_keeps_inputs_outside_the_scene_folder_in_place(tmp_path):
    (tmp_path / "scenes").mkdir()
    (tmp_path / "assets").mkdir()
    scene = tmp_path / "scenes" / "a.toml"
    scene.write_text("scene")
    (tmp_path / "assets" / "m.obj").write_text("mesh")
    (tmp_path / "assets" / "same.obj").write_text("mesh")
    b = bundle.collect(scene, ["a.toml", "../assets/m.obj", "../assets/same.obj"])
    assert b.workdir == "scenes"
    assert set(b.files) == {"scenes/a.toml", "assets/m.obj", "assets/same.obj"}
    assert len(b.blobs) == 2  # equal content is one blob
    root = tmp_path / "laid"
    paths = {d: bundle.store(d, data, tmp_path / "cache") for d, data in b.blobs.items()}
    bundle.lay_out(b.manifest(), paths, root)
    assert (root / "scenes" / "a.toml").read_text() == "scene"
    assert (root / "assets" / "same.obj").read_text() == "mesh"


def test_missing_input_is_a_scene_error_naming_it(tmp_path):
    scene = tmp_path / "a.toml"
    scene.write_text("scene")
    with pytest.raises(g.SceneError, match="meshes/gone.obj"):
        bundle.collect(scene, ["a.toml", "meshes/gone.obj"])


def test_cache_refuses_bytes_that_do_not_match_their_hash(tmp_path):
    data = b"hello"
    digest = bundle.sha256(data)
    with pytest.raises(ValueError):
        bundle.store(digest, b"hellO", tmp_path)
    path = bundle.store(digest, data, tmp_path)
    assert path.name == digest and path.read_bytes() == data
    assert bundle.cached(digest, tmp_path) == path
    path.write_bytes(b"HELLO")  # damaged on disk: dropped, not served
    assert bundle.cached(digest, tmp_path) is None
    assert not path.exists()


def test_lay_out_refuses_paths_escaping_the_task_folder(tmp_path):
    digest = bundle.sha256(b"x")
    path = bundle.store(digest, b"x", tmp_path / "cache")
    with pytest.raises(ValueError, match="escapes"):
        bundle.lay_out((("../evil", digest),), {digest: path}, tmp_path / "task")


def test_glint_error_text_keeps_glints_own_lines():
    stderr = b"warning: something\nglint: error: a.toml:3:1: bad key\n"
    assert g.glint_error_text(stderr, 2) == "glint: error: a.toml:3:1: bad key"
    assert "signal 9" in g.glint_error_text(b"", -9)


def test_absolute_inputs_are_refused_without_a_shared_file_system(tmp_path):
    scene = tmp_path / "a.toml"
    scene.write_text("scene")
    mesh = tmp_path / "m.obj"
    mesh.write_text("mesh")
    with pytest.raises(g.SceneError, match="absolute path"):
        bundle.collect(scene, ["a.toml", str(mesh)])


def test_progress_shows_parts_done_an_eta_and_per_worker_throughput(capsys):
    progress = Progress(total=4)
    # two parts of 1 Msample each in 0.5 s of glint on one worker, one of 3 Msamples in 1 s
    progress.done("tcp://127.0.0.1:4001", 1_000_000, 0.5)
    progress.done("tcp://127.0.0.1:4001", 1_000_000, 0.5)
    progress.done("tcp://127.0.0.1:4002", 3_000_000, 1.0)
    assert progress.throughput() == "127.0.0.1:4001 2p 2.00M/s, 127.0.0.1:4002 1p 3.00M/s"
    progress.close()
    err = capsys.readouterr().err
    assert "3/4" in err  # parts done of the total
    assert "<" in err  # tqdm's remaining time: elapsed<eta
    assert "glint-farm: 4 parts in" in err
    assert "  tcp://127.0.0.1:4001: 2 parts, 1.0 s of glint, 2.00 Msamples/s" in err
    assert "  tcp://127.0.0.1:4002: 1 parts, 1.0 s of glint, 3.00 Msamples/s" in err


def test_quiet_progress_keeps_the_statistics_and_prints_only_notes(capsys):
    progress = Progress(total=2, quiet=True)
    progress.done("w", 500, 0.25)
    progress.done("w", 500, 0.25)
    progress.close()
    assert capsys.readouterr().err == ""
    assert (progress.workers["w"].parts, progress.workers["w"].rate()) == (2, 2000.0)
    progress.note("glint-farm: warning: retried a part")
    assert capsys.readouterr().err == "glint-farm: warning: retried a part\n"
