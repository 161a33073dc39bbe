"""Inside a Slurm allocation: run one array task's plan jobs, or the merge.

    python -m glint_farm.slurm_task run WORKDIR INDEX
    python -m glint_farm.slurm_task merge WORKDIR

`run` reads the glint arguments of its jobs from `WORKDIR/plan.json` and runs glint in
`WORKDIR/parts`; it checks first that this node's glint has the version recorded at submission.
Its exit status is glint's (2: bad input, never worth requeueing) and is also written to
`WORKDIR/status/task-INDEX.rc` for `glint-farm slurm --wait`.
"""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
from pathlib import Path

from . import glint as g


def _load(workdir: Path) -> tuple[dict, dict]:
    plan = json.loads((workdir / "plan.json").read_text())
    farm = json.loads((workdir / "farm.json").read_text())
    return plan, farm


def run(workdir: Path, index: int) -> int:
    """Run array task `index`; returns its exit status."""
    plan, farm = _load(workdir)
    glint = os.environ.get("GLINT_BIN") or farm["glint"]
    node = os.environ.get("SLURMD_NODENAME") or socket.gethostname()
    mine = g.version(glint)
    if mine != farm["glint_version"]:
        print(
            f"glint: error: node {node} refused: it runs {mine}, "
            f"the job was planned with {farm['glint_version']}",
            file=sys.stderr,
        )
        return g.EXIT_BAD_INPUT
    per = farm["jobs_per_task"]
    jobs = plan["jobs"][index * per : (index + 1) * per]
    threads = os.environ.get("SLURM_CPUS_PER_TASK")
    for job in jobs:
        args = list(job["args"])
        if threads and "--threads" not in args:
            args += ["--threads", threads]
        proc = subprocess.run([glint, *args], cwd=workdir / "parts", stdin=subprocess.DEVNULL)
        if proc.returncode != 0:
            return proc.returncode if proc.returncode > 0 else 1
    return 0


def merge(workdir: Path) -> int:
    """Merge every frame's parts into its output; returns the exit status."""
    plan, farm = _load(workdir)
    glint = os.environ.get("GLINT_BIN") or farm["glint"]
    for entry, output in zip(plan["merges"], farm["outputs"], strict=True):
        Path(output).parent.mkdir(parents=True, exist_ok=True)
        parts = [str(workdir / "parts" / name) for name in entry["inputs"]]
        proc = subprocess.run([glint, "merge", *parts, "-o", output], stdin=subprocess.DEVNULL)
        if proc.returncode != 0:
            return proc.returncode if proc.returncode > 0 else 1
    (workdir / "status" / "merge.done").write_text("\n".join(farm["outputs"]) + "\n")
    return 0


def main(argv: list[str] | None = None) -> int:
    """Entry point of `python -m glint_farm.slurm_task`."""
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) == 3 and argv[0] == "run":
        workdir, index = Path(argv[1]), int(argv[2])
        try:
            status = run(workdir, index)
        except g.FarmError as err:
            print(err, file=sys.stderr)
            status = err.exit_status
        (workdir / "status" / f"task-{index}.rc").write_text(f"{status}\n")
        return status
    if len(argv) == 2 and argv[0] == "merge":
        return merge(Path(argv[1]))
    print(
        "usage: python -m glint_farm.slurm_task run WORKDIR INDEX | merge WORKDIR", file=sys.stderr
    )
    return 2


if __name__ == "__main__":
    sys.exit(main())
