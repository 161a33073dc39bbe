"""What runs on a Dask worker: the glint version check and one part job.

A part task is pure: its result depends only on its arguments (the job's glint arguments, the input
layout and the input bytes), so Dask may run it again anywhere after a worker dies and the merged
image stays the same. Dask retries any exception, so a failure that retrying cannot fix (glint's
exit status 2: bad scene, bad arguments, refused input; or a glint version mismatch) is *returned*
as a result the client turns into an error, while runtime failures and timeouts are raised and so
retried a bounded number of times.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import shutil
import signal
import socket
import subprocess
import tempfile
import time
from pathlib import Path

from . import bundle
from .glint import EXIT_BAD_INPUT, GlintFailed, PartTimeout, find_glint, glint_error_text, version

_VERSIONS: dict[str, str] = {}


def worker_name() -> str:
    """This worker's Dask address, or host:pid outside Dask."""
    try:
        from distributed import get_worker

        return get_worker().address
    except (ImportError, ValueError):
        return f"{socket.gethostname()}:{os.getpid()}"


def worker_threads() -> int | None:
    """This Dask worker's thread count (None outside Dask): how many cores a part may use."""
    try:
        from distributed import get_worker

        return get_worker().state.nthreads
    except (ImportError, ValueError, AttributeError):
        return None


def scratch_dir() -> str | None:
    """Where a part's working folder goes: inside this Dask worker's own directory, or the system's
    temporary folder outside Dask (None).

    Dask removes a worker's directory when the worker stops, and the next worker started on the
    host purges the directory of one that was killed, so a part cut short by a dead worker leaves
    nothing behind for long.
    """
    try:
        from distributed import get_worker

        return get_worker().local_directory
    except (ImportError, ValueError, AttributeError):
        return None


def glint_version() -> str:
    """The version of the glint this worker runs (`GLINT_BIN` or PATH), cached per process."""
    glint = find_glint()
    if glint not in _VERSIONS:
        _VERSIONS[glint] = version(glint)
    return _VERSIONS[glint]


def describe() -> dict:
    """This worker's glint and host, for the client's version check (run with `Client.run`)."""
    try:
        return {"version": glint_version(), "host": socket.gethostname(), "error": None}
    except Exception as err:
        return {"version": None, "host": socket.gethostname(), "error": str(err)}


def mismatch_message(worker: str, worker_version: str | None, client_version: str) -> str:
    """The refusal message for a worker whose glint differs from the client's."""
    return (
        f"glint-farm: worker {worker} refused: it runs {worker_version or 'no glint'}, "
        f"the client runs {client_version}; parts from different glint versions cannot merge"
    )


def _die_with_parent() -> None:
    # A worker killed with SIGKILL must not leave its glint running: it would hold a CPU while the
    # part is re-run elsewhere. PR_SET_PDEATHSIG = 1.
    with contextlib.suppress(OSError, AttributeError):
        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)


def run_part(
    args: list[str],
    outputs: list[str],
    manifest: tuple[tuple[str, str], ...],
    workdir: str,
    client_version: str,
    timeout: float | None,
    blobs: dict[str, bytes],
) -> dict:
    """Run `glint ARGS` in a fresh folder laid out from `manifest` and return the part bytes.

    Returns `{"status": "ok", "outputs": {name: bytes}, "worker", "host", "seconds"}`, or
    `{"status": "refused", "message", "worker"}` for a version mismatch or glint exit status 2.
    Raises `PartTimeout` after `timeout` seconds and `GlintFailed` for other glint failures, so
    that Dask retries those.
    """
    name = worker_name()
    mine = glint_version()
    if mine != client_version:
        return {
            "status": "refused",
            "message": mismatch_message(name, mine, client_version),
            "worker": name,
        }
    cache = bundle.cache_dir()
    paths = {digest: bundle.store(digest, data, cache) for digest, data in blobs.items()}
    task_dir = Path(tempfile.mkdtemp(prefix="glint-part-", dir=scratch_dir()))
    try:
        bundle.lay_out(manifest, paths, task_dir)
        cwd = task_dir / workdir if workdir not in ("", ".") else task_dir
        threads = worker_threads()
        if threads and args[:1] == ["render"] and "--threads" not in args:
            # A worker with N threads stands for N cores: glint would otherwise use every core
            # of the machine in each of its parts.
            args = [*args, "--threads", str(threads)]
        start = time.monotonic()
        # Own session, so a timeout kills glint and anything it started; PDEATHSIG covers the
        # worker itself being killed.
        proc = subprocess.Popen(
            [find_glint(), *args],
            cwd=cwd,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            start_new_session=True,
            preexec_fn=_die_with_parent,
        )
        try:
            _, stderr = proc.communicate(timeout=timeout)
        except subprocess.TimeoutExpired as err:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGKILL)
            proc.communicate()
            raise PartTimeout(
                f"glint-farm: part {outputs} timed out after {timeout:g} s on {name}"
            ) from err
        seconds = time.monotonic() - start
        if proc.returncode == EXIT_BAD_INPUT:
            return {
                "status": "refused",
                "message": glint_error_text(stderr, proc.returncode),
                "worker": name,
            }
        if proc.returncode != 0:
            raise GlintFailed(
                f"glint-farm: part {outputs} failed on {name}: "
                f"{glint_error_text(stderr, proc.returncode)}"
            )
        result = {}
        for out in outputs:
            path = cwd / out
            if not path.is_file():
                raise GlintFailed(f"glint-farm: part job on {name} did not write {out}")
            result[out] = path.read_bytes()
        return {
            "status": "ok",
            "outputs": result,
            "worker": name,
            "host": socket.gethostname(),
            "seconds": seconds,
        }
    finally:
        shutil.rmtree(task_dir, ignore_errors=True)
