"""The Slurm adapter on a single-node Slurm that the fixture starts on loopback."""

from __future__ import annotations

from conftest import wait_until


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
