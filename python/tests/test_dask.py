"""The Dask adapter against the real glint: exact bytes, caching, faults, version refusal."""

from __future__ import annotations

import contextlib
import os
import re
import signal
import subprocess
import sys
import threading
from pathlib import Path

import psutil
import pytest
from conftest import CORNELL, need_frames, reference, wait_until, write_scene

import glint_farm
from glint_farm import bundle as bundle_mod
from glint_farm import dask_farm
from glint_farm import glint as g


def processing_counts(client) -> dict[str, int]:
    """How many times the scheduler sent each part task to a worker (attempts, from its log)."""

    def count(dask_scheduler):
        counts: dict[str, int] = {}
        for entry in dask_scheduler.transition_log:
            key, finish = str(entry[0]), entry[2]
            if key.startswith("glint-part-") and finish == "processing":
                counts[key] = counts.get(key, 0) + 1
        return counts

    return client.run_on_scheduler(count)


@pytest.mark.parametrize("by", ["tiles", "samples"])
def test_local_cluster_matches_one_machine_render(local_client, glint_bin, tmp_path, by):
    scene = write_scene(tmp_path, width=64, height=48, spp=8, mesh=True)
    expected = reference(glint_bin, scene, tmp_path / "ref.png")
    out = tmp_path / "out" / "farm.png"
    out.parent.mkdir()
    report = glint_farm.render(scene, out, client=local_client, parts=4, by=by, quiet=True)
    assert report.parts == 4
    assert report.outputs == [str(out)]
    assert out.read_bytes() == expected
    assert sum(w.parts for w in report.workers.values()) == 4


def test_exr_output_matches_too(local_client, glint_bin, tmp_path):
    scene = write_scene(tmp_path, width=40, height=32, spp=4)
    expected = reference(glint_bin, scene, tmp_path / "ref.exr")
    out = tmp_path / "farm.exr"
    glint_farm.render(scene, out, client=local_client, parts=3, quiet=True)
    assert out.read_bytes() == expected


def test_size_and_spp_overrides_on_the_example_in_place(local_client, glint_bin, tmp_path):
    scene = CORNELL  # examples/cornell.toml, as a user would give it
    sizes = ["--width", "40", "--height", "24", "--spp", "3"]
    expected = reference(glint_bin, scene, tmp_path / "ref.png", *sizes)
    out = tmp_path / "farm.png"
    glint_farm.render(
        scene, out, client=local_client, parts=2, width=40, height=24, spp=3, quiet=True
    )
    assert out.read_bytes() == expected


def test_dask_processes_cli_matches_and_caches_inputs_by_hash(dask_processes, glint_bin, tmp_path):
    cluster = dask_processes(2)
    with cluster.client():
        pass  # both workers have joined
    scene = write_scene(tmp_path, width=64, height=48, spp=8, mesh=True)
    expected = reference(glint_bin, scene, tmp_path / "ref.png")
    out = tmp_path / "farm.png"
    cli = Path(sys.executable).with_name("glint-farm")
    run = subprocess.run(
        [cli, "render", scene, "-o", out, "--scheduler", cluster.address, "--parts", "6"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert run.returncode == 0, run.stderr
    assert out.read_bytes() == expected
    # progress: parts done of the total, and a per-worker summary naming both workers
    assert "6/6" in run.stderr
    summary = re.findall(r"(?m)^  tcp://127\.0\.0\.1:\d+: (\d+) parts, .* Msamples/s$", run.stderr)
    assert len(summary) == 2 and sum(map(int, summary)) == 6, run.stderr  # both workers rendered
    # each worker cached what it received under the sha256 of the content, nothing else
    wanted = {
        bundle_mod.sha256(scene.read_bytes()),
        bundle_mod.sha256((tmp_path / "meshes" / "cube.obj").read_bytes()),
    }
    for cache in cluster.caches:
        names = {p.name for p in cache.iterdir()} if cache.exists() else set()
        assert names <= wanted
        for name in names:
            assert bundle_mod.sha256((cache / name).read_bytes()) == name
    assert set().union(*({p.name for p in c.iterdir()} for c in cluster.caches)) == wanted


def glint_children(pid: int) -> list[psutil.Process]:
    try:
        kids = psutil.Process(pid).children(recursive=True)
    except psutil.NoSuchProcess:
        return []
    found = []
    for kid in kids:
        with contextlib.suppress(psutil.Error):
            if kid.name() == "glint" and "render" in kid.cmdline():
                found.append(kid)  # a part, not the version check
    return found


def test_worker_killed_mid_part_is_rerun_and_bytes_identical(dask_processes, glint_bin, tmp_path):
    cluster = dask_processes(2)
    client = cluster.client()
    # slow parts: about a second each on one core
    scene = write_scene(tmp_path, width=64, height=64, spp=1024)
    expected = reference(glint_bin, scene, tmp_path / "ref.png")
    out = tmp_path / "farm.png"
    outcome: dict = {}

    def go():
        try:
            outcome["report"] = glint_farm.render(
                scene, out, client=client, parts=4, by="tiles", quiet=True
            )
        except BaseException as err:  # reported by the assertion below
            outcome["error"] = err

    thread = threading.Thread(target=go)
    thread.start()
    pids = [w.pid for w in cluster.workers]
    busy = wait_until(
        lambda: next((p for p in pids if glint_children(p)), None), 60, "a worker running glint"
    )
    victims = glint_children(busy)
    os.kill(busy, signal.SIGKILL)
    thread.join(timeout=180)
    client.close()
    assert not thread.is_alive()
    assert "error" not in outcome, outcome.get("error")
    assert out.read_bytes() == expected
    assert outcome["report"].parts == 4
    assert cluster.workers[pids.index(busy)].wait(timeout=10) == -signal.SIGKILL
    # the killed worker's glint died with it (PR_SET_PDEATHSIG) instead of running on
    gone = psutil.wait_procs(victims, timeout=10)[0]
    assert len(gone) == len(victims)
    # its cut-short part left its folder, inside the dead worker's Dask directory (the live
    # worker removed its own part folders) ...
    left = list(cluster.scratch.glob("**/glint-part-*"))
    assert len(left) == 1, left
    # ... which the next worker started on the host purges with that directory
    cluster.start_worker()
    wait_until(lambda: not left[0].exists() or None, 60, "the dead worker's folder purged")


def test_bad_scene_fails_at_once_with_glints_message_and_no_task(local_client, tmp_path):
    scene = tmp_path / "bad.toml"
    scene.write_text("[render]\nwidth = 64\nheight = [\n")
    before = processing_counts(local_client)
    with pytest.raises(g.SceneError) as err:
        glint_farm.render(scene, tmp_path / "x.png", client=local_client, parts=4, retries=5)
    assert str(err.value).startswith("glint: error:")
    assert "bad.toml" in str(err.value)
    assert processing_counts(local_client) == before  # no part was ever sent to a worker
    assert not (tmp_path / "x.png").exists()


def test_bad_scene_cli_exit_status_2_before_contacting_the_cluster(tmp_path):
    scene = tmp_path / "bad.toml"
    scene.write_text('[camera]\nfov = "wide"\n')
    cli = Path(sys.executable).with_name("glint-farm")
    # nothing listens on this address: the command must fail on the scene, not on the network
    run = subprocess.run(
        [cli, "render", scene, "-o", tmp_path / "x.png", "--scheduler", "tcp://127.0.0.1:9"]
        + ["--parts", "2"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert run.returncode == 2
    assert run.stderr.startswith("glint: error:"), run.stderr
    assert "bad.toml" in run.stderr


def test_scene_error_on_a_worker_is_not_retried(local_client, glint_bin, tmp_path):
    # Plan a good scene, then ship the workers a broken copy: glint fails there with status 2,
    # which must end the job with glint's message after a single attempt despite retries=3.
    good = write_scene(tmp_path / "good", width=32, height=32, spp=2)
    job = dask_farm.prepare(glint_bin, good, tmp_path / "x.png", 2)
    broken = b"[render]\nwidth = 32\nspp = -1\n"
    digest = bundle_mod.sha256(broken)
    files = {rel: digest for rel in job.bundle.files}
    job.bundle = bundle_mod.Bundle(files=files, blobs={digest: broken}, workdir=job.bundle.workdir)
    version = g.version(glint_bin)
    keys = {dask_farm.part_key(version, p, job.bundle.manifest()) for p in job.plan["jobs"]}
    with pytest.raises(g.SceneError) as err:
        dask_farm.run(local_client, glint_bin, job, version, retries=3, quiet=True)
    assert str(err.value).startswith("glint: error:")
    attempts = {k: v for k, v in processing_counts(local_client).items() if k in keys}
    assert attempts and all(n == 1 for n in attempts.values()), attempts


def test_part_timeout_is_retried_a_bounded_number_of_times(local_client, glint_bin, tmp_path):
    scene = write_scene(tmp_path, width=64, height=64, spp=4096)  # ~15 s on one core
    with pytest.raises(g.PartTimeout) as err:
        glint_farm.render(
            scene, tmp_path / "x.png", client=local_client, parts=1, timeout=0.5, retries=2
        )
    assert "timed out after 0.5 s" in str(err.value)
    assert "3 attempts" in str(err.value)
    job = dask_farm.prepare(glint_bin, scene, tmp_path / "x.png", 1)
    key = dask_farm.part_key(g.version(glint_bin), job.plan["jobs"][0], job.bundle.manifest())
    assert processing_counts(local_client)[key] == 3  # the first attempt and 2 retries
    assert not (tmp_path / "x.png").exists()


def test_worker_with_another_glint_version_is_refused(local_client, tmp_path):
    scene = write_scene(tmp_path, width=16, height=16, spp=1)
    with pytest.raises(g.VersionMismatch) as err:
        glint_farm.render(
            scene, tmp_path / "x.png", client=local_client, parts=1, expected_version="glint 9.9.9"
        )
    message = str(err.value)
    workers = list(local_client.scheduler_info()["workers"])
    assert len(workers) == 2
    for address in workers:
        assert f"worker {address} refused" in message
    mine = local_client.run(lambda: __import__("glint_farm.worker").worker.glint_version())
    assert f"it runs {next(iter(mine.values()))}" in message
    assert "the client runs glint 9.9.9" in message


def test_frames_are_merged_each_to_its_numbered_file(local_client, glint_bin, tmp_path):
    need_frames(glint_bin)
    scene = write_scene(tmp_path, width=32, height=32, spp=4)
    report = glint_farm.render(
        scene,
        tmp_path / "out" / "shot_####.png",
        client=local_client,
        parts=2,
        frames="3..5",
        quiet=True,
    )
    assert sorted(report.outputs) == [str(tmp_path / "out" / f"shot_000{n}.png") for n in (3, 4)]
    for n in (3, 4):
        expected = reference(glint_bin, scene, tmp_path / f"ref{n}.png", "--frame", str(n))
        assert (tmp_path / "out" / f"shot_000{n}.png").read_bytes() == expected


def test_cli_local_workers_quiet(glint_bin, tmp_path):
    scene = write_scene(tmp_path, width=48, height=32, spp=4, mesh=True)
    expected = reference(glint_bin, scene, tmp_path / "ref.png")
    out = tmp_path / "farm.png"
    cli = Path(sys.executable).with_name("glint-farm")
    run = subprocess.run(
        [cli, "render", scene, "-o", out, "--local", "2", "--parts", "3", "--quiet"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert run.returncode == 0, run.stderr
    assert out.read_bytes() == expected
    assert "part/s" not in run.stderr and "glint-farm" not in run.stderr  # --quiet: no progress
