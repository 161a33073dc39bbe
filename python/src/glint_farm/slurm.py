"""The Slurm adapter, for clusters with a shared file system.

`submit` runs `glint plan` on the submitting machine (a bad scene fails before anything is
queued), writes a job folder on the shared file system and submits two batch jobs:

- an array job, one task per plan job (or per `jobs_per_task` consecutive jobs, for example a group
  of frames); each task reads its glint arguments from `plan.json` and writes its parts to
  `parts/`;
- a merge job with `--dependency=afterok:ARRAY` (and `--kill-on-invalid-dep=yes`, so a failed part
  cancels it) that runs `glint merge` for each frame and writes the images atomically.

Job folder layout: `plan.json`, `farm.json` (glint path and version, outputs), `render.sbatch`,
`merge.sbatch`, `parts/`, `logs/`, `status/`. The scripts call this package's
`python -m glint_farm.slurm_task`, with the interpreter that submitted them.
"""

from __future__ import annotations

import json
import os
import shlex
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from . import glint as g

TERMINAL = {
    "COMPLETED",
    "FAILED",
    "CANCELLED",
    "TIMEOUT",
    "NODE_FAIL",
    "OUT_OF_MEMORY",
    "PREEMPTED",
    "BOOT_FAIL",
    "DEADLINE",
}


@dataclass
class Submission:
    """The two submitted jobs and where their files are."""

    array_job: str
    merge_job: str
    workdir: Path
    outputs: list[str]
    tasks: int


def _sbatch_header(lines: list[str], options: dict[str, str | None], extra: list[str]) -> str:
    head = ["#!/bin/bash"]
    for key, value in options.items():
        if value is not None:
            head.append(f"#SBATCH --{key}={value}")
    head += [f"#SBATCH {arg}" for arg in extra]
    return "\n".join(head + ["set -euo pipefail", *lines, ""])


def write_job(
    scene: str | os.PathLike[str],
    output: str | os.PathLike[str],
    workdir: str | os.PathLike[str],
    *,
    parts: int = 1,
    by: str | None = None,
    frames: str | None = None,
    jobs_per_task: int = 1,
    partition: str | None = None,
    time_limit: str | None = None,
    cpus_per_task: int | None = None,
    max_running: int | None = None,
    sbatch_args: list[str] | None = None,
    glint_bin: str | None = None,
    python: str | None = None,
    overrides: dict[str, int] | None = None,
) -> tuple[Path, Path, int, list[str]]:
    """Plan the render and write the job folder and both sbatch scripts (nothing is submitted).

    Returns (render script, merge script, number of array tasks, output files).
    """
    glint = g.find_glint(glint_bin)
    glint_version = g.version(glint)
    plan = g.plan(glint, scene, parts, by=by, frames=frames, absolute=True, overrides=overrides)
    merges = plan["merges"]
    outputs = [
        str(Path(g.frame_output(str(output), m.get("frame"), len(merges))).resolve())
        for m in merges
    ]
    if jobs_per_task < 1:
        raise g.SceneError("glint-farm: error: --jobs-per-task must be at least 1")
    work = Path(workdir).resolve()
    for sub in ("parts", "logs", "status"):
        (work / sub).mkdir(parents=True, exist_ok=True)
    (work / "plan.json").write_text(json.dumps(plan, indent=1))
    tasks = (len(plan["jobs"]) + jobs_per_task - 1) // jobs_per_task
    farm = {
        "glint": glint,
        "glint_version": glint_version,
        "jobs_per_task": jobs_per_task,
        "outputs": outputs,
        "tasks": tasks,
    }
    (work / "farm.json").write_text(json.dumps(farm, indent=1))
    py = shlex.quote(python or sys.executable)
    wd = shlex.quote(str(work))
    extra = list(sbatch_args or [])
    array = f"0-{tasks - 1}" + (f"%{max_running}" if max_running else "")
    common = {"partition": partition, "time": time_limit, "chdir": str(work)}
    render = _sbatch_header(
        [f'exec {py} -m glint_farm.slurm_task run {wd} "$SLURM_ARRAY_TASK_ID"'],
        {
            "job-name": "glint-parts",
            "array": array,
            "output": str(work / "logs" / "part-%a.out"),
            "error": str(work / "logs" / "part-%a.err"),
            "cpus-per-task": str(cpus_per_task) if cpus_per_task else None,
            **common,
        },
        extra,
    )
    merge = _sbatch_header(
        [f"exec {py} -m glint_farm.slurm_task merge {wd}"],
        {
            "job-name": "glint-merge",
            "output": str(work / "logs" / "merge.out"),
            "error": str(work / "logs" / "merge.err"),
            **common,
        },
        extra,
    )
    render_path, merge_path = work / "render.sbatch", work / "merge.sbatch"
    render_path.write_text(render)
    merge_path.write_text(merge)
    return render_path, merge_path, tasks, outputs


def _sbatch(args: list[str]) -> str:
    try:
        proc = subprocess.run(["sbatch", "--parsable", *args], capture_output=True, text=True)
    except OSError as err:
        raise g.FarmError(f"glint-farm: cannot run sbatch: {err}") from err
    if proc.returncode != 0:
        raise g.FarmError(f"glint-farm: sbatch failed: {proc.stderr.strip()}")
    return proc.stdout.strip().split(";")[0]


def submit(scene, output, workdir, **options) -> Submission:
    """Write the job folder (see `write_job`) and submit the array job and the merge job."""
    return submit_written(*write_job(scene, output, workdir, **options))


def submit_written(render_path: Path, merge_path: Path, tasks: int, outputs: list[str]):
    """Submit a job folder written by `write_job`: the array job, then the merge after it."""
    array_job = _sbatch([str(render_path)])
    merge_job = _sbatch(
        [f"--dependency=afterok:{array_job}", "--kill-on-invalid-dep=yes", str(merge_path)]
    )
    return Submission(array_job, merge_job, render_path.parent, outputs, tasks)


def job_states(job_id: str) -> list[str] | None:
    """The states of a job's tasks from `scontrol show job`; None once Slurm has forgotten it."""
    proc = subprocess.run(["scontrol", "-o", "show", "job", job_id], capture_output=True, text=True)
    if proc.returncode != 0:
        return None
    states = []
    for line in proc.stdout.splitlines():
        for field in line.split():
            if field.startswith("JobState="):
                states.append(field.split("=", 1)[1])
    return states


def wait(sub: Submission, poll: float = 0.5, timeout: float | None = None) -> None:
    """Wait for both jobs to end; raise with glint's message if a part or the merge failed."""
    deadline = None if timeout is None else time.monotonic() + timeout
    while True:
        states = [job_states(sub.array_job), job_states(sub.merge_job)]
        if all(s is None or all(x in TERMINAL for x in s) for s in states):
            break
        if deadline is not None and time.monotonic() > deadline:
            raise g.FarmError(
                f"glint-farm: Slurm jobs {sub.array_job} and {sub.merge_job} still running "
                f"after {timeout:g} s"
            )
        time.sleep(poll)
    if (sub.workdir / "status" / "merge.done").is_file():
        return
    status, messages = 1, []
    for rc_file in sorted((sub.workdir / "status").glob("task-*.rc")):
        rc = int(rc_file.read_text().strip() or 1)
        if rc != 0:
            err = sub.workdir / "logs" / f"part-{rc_file.stem.split('-')[1]}.err"
            text = err.read_text(errors="replace") if err.is_file() else ""
            messages.append(g.glint_error_text(text, rc))
            if rc == g.EXIT_BAD_INPUT:
                status = 2
    merge_err = sub.workdir / "logs" / "merge.err"
    if not messages and merge_err.is_file() and merge_err.read_text().strip():
        messages.append(g.glint_error_text(merge_err.read_text(errors="replace"), 1))
    if not messages:
        messages.append(
            f"glint-farm: Slurm jobs {sub.array_job} (parts: {states[0]}) and {sub.merge_job} "
            f"(merge: {states[1]}) ended without writing the image; see {sub.workdir}/logs"
        )
    err = g.SceneError if status == 2 else g.GlintFailed
    raise err("\n".join(dict.fromkeys(messages)))
