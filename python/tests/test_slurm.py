"""The Slurm adapter on a single-node Slurm that the fixture starts on loopback."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import need_frames, reference, wait_until, write_scene


def job_state(slurm, job: str) -> str:
    out = slurm.run(["scontrol", "-o", "show", "job", job]).stdout
    return next(f.split("=", 1)[1] for f in out.split() if f.startswith("JobState="))


def test_single_node_slurm_runs_a_batch_job(slurm, tmp_path):
    out = tmp_path / "hostname.out"
    job = slurm.run(
        ["sbatch", "--parsable", f"--output={out}", "--wrap", "echo ran-on-$SLURMD_NODENAME"]
    ).stdout.strip()
    wait_until(lambda: job_state(slurm, job) == "COMPLETED", 30, f"job {job} to complete")
    assert out.read_text().strip() == "ran-on-localhost"


def glint_farm_slurm(slurm, *args, timeout=180):
    cli = Path(sys.executable).with_name("glint-farm")
    return subprocess.run(
        [cli, "slurm", *map(str, args)],
        capture_output=True,
        text=True,
        timeout=timeout,
        env=dict(os.environ),  # SLURM_CONF from the fixture, GLINT_BIN from glint_bin
    )


@pytest.mark.parametrize("jobs_per_task", [1, 2])
def test_array_job_and_dependent_merge_match_one_machine_render(
    slurm, glint_bin, tmp_path, jobs_per_task
):
    scene = write_scene(tmp_path, width=64, height=48, spp=8, mesh=True)
    expected = reference(glint_bin, scene, tmp_path / "ref.png")
    out, work = tmp_path / "farm.png", tmp_path / "job"
    run = glint_farm_slurm(
        slurm,
        scene,
        "-o",
        out,
        "--parts",
        4,
        "--jobs-per-task",
        jobs_per_task,
        "--workdir",
        work,
        "--wait",
    )
    assert run.returncode == 0, run.stderr + "\n".join(
        p.read_text() for p in (work / "logs").glob("*")
    )
    assert out.read_bytes() == expected
    tasks = 4 // jobs_per_task
    assert f"#SBATCH --array=0-{tasks - 1}" in (work / "render.sbatch").read_text()
    assert sorted(p.name for p in (work / "status").glob("task-*.rc")) == [
        f"task-{i}.rc" for i in range(tasks)
    ]
    # the merge job waited for the array job: it was submitted with afterok on the array's id
    array_id, merge_id = re.findall(r"job (\d+)", run.stderr)[:2]
    info = slurm.run(["scontrol", "-o", "show", "job", merge_id]).stdout
    assert "JobState=COMPLETED" in info
    array_end = max(
        re.search(r"EndTime=(\S+)", line).group(1)
        for line in slurm.run(["scontrol", "-o", "show", "job", array_id]).stdout.splitlines()
    )
    assert re.search(r"StartTime=(\S+)", info).group(1) >= array_end


def test_bad_scene_fails_before_anything_is_queued(slurm, glint_bin, tmp_path):
    scene = tmp_path / "bad.toml"
    scene.write_text("[render]\nspp = 'many'\n")
    before = slurm.run(["squeue", "-h", "-o", "%i"]).stdout
    run = glint_farm_slurm(slurm, scene, "-o", tmp_path / "x.png", "--workdir", tmp_path / "j")
    assert run.returncode == 2
    assert run.stderr.startswith("glint: error:"), run.stderr
    assert slurm.run(["squeue", "-h", "-o", "%i"]).stdout == before
    assert not (tmp_path / "j" / "render.sbatch").exists()


def test_groups_of_frames_per_array_task(slurm, glint_bin, tmp_path):
    need_frames(glint_bin)
    scene = write_scene(tmp_path, width=32, height=32, spp=4)
    work = tmp_path / "job"
    run = glint_farm_slurm(
        slurm,
        scene,
        "-o",
        tmp_path / "f_##.png",
        "--frames",
        "0..=3",
        "--jobs-per-task",
        2,
        "--workdir",
        work,
        "--wait",
    )
    assert run.returncode == 0, run.stderr
    assert "#SBATCH --array=0-1" in (work / "render.sbatch").read_text()  # 4 frames, 2 per task
    for n in range(4):
        expected = reference(glint_bin, scene, tmp_path / f"ref{n}.png", "--frame", str(n))
        assert (tmp_path / f"f_0{n}.png").read_bytes() == expected


def test_failed_part_cancels_the_merge_and_wait_reports_glints_message(slurm, glint_bin, tmp_path):
    from glint_farm import glint as g
    from glint_farm import slurm as farm_slurm

    scene = write_scene(tmp_path, width=32, height=32, spp=2)
    out, work = tmp_path / "farm.png", tmp_path / "job"
    # by tiles: `auto` would plan this tiny render as one process (its parts are mostly fixed cost)
    written = farm_slurm.write_job(scene, out, work, parts=2, by="tiles")
    # the second part's arguments go bad after planning (as if the plan were edited by hand)
    plan = json.loads((work / "plan.json").read_text())
    plan["jobs"][1]["args"][plan["jobs"][1]["args"].index("--crop") + 1] = "0,0,999,999"
    (work / "plan.json").write_text(json.dumps(plan))
    sub = farm_slurm.submit_written(*written)
    with pytest.raises(g.SceneError) as err:
        farm_slurm.wait(sub, timeout=120)
    assert str(err.value).startswith("glint: error:"), str(err.value)
    assert "999" in str(err.value)  # glint's own words about the bad crop
    assert farm_slurm.job_states(sub.merge_job) in (None, ["CANCELLED"])
    assert (work / "status" / "task-1.rc").read_text().strip() == "2"
    assert not out.exists()
