"""The Dask adapter: split with `glint plan`, render the parts on Dask workers, merge locally.

Flow of `render`:
1. `glint plan` on the client (a bad scene fails here, before any task, with glint's message);
2. every input file is read once and named by its sha256 (`bundle`);
3. each worker's `glint --version` is compared with the client's; a differing worker is refused;
4. one Dask task per input blob (so a lost copy can be recomputed from the graph) and one pure task
   per plan job, with `retries`; a worker runs glint in a fresh folder and returns the part bytes;
5. the client writes the parts to a temporary folder and runs `glint merge` per frame as soon as the
   frame's parts are in; glint writes each image atomically.
"""

from __future__ import annotations

import contextlib
import json
import os
import tempfile
import warnings
from dataclasses import dataclass, field
from pathlib import Path

from . import bundle as bundle_mod
from . import glint as g
from .progress import Progress, job_work
from .worker import describe, mismatch_message, run_part


@dataclass
class RenderReport:
    """What `render` did: the images written, the parts, and per-worker statistics."""

    outputs: list[str]
    parts: int
    plan: dict = field(repr=False)
    workers: dict = field(default_factory=dict)
    refused: dict = field(default_factory=dict)


def _blob(data: bytes) -> bytes:
    return data


def part_key(version: str, job: dict, manifest) -> str:
    """The Dask key of a part task: a hash of everything its result depends on."""
    text = json.dumps([version, job["args"], job.get("outputs"), manifest])
    return "glint-part-" + bundle_mod.sha256(text.encode())[:40]


def check_workers(client, want: str) -> tuple[list, dict]:
    """Ask every worker for its glint version and compare it with `want` (the client's).

    Returns (accepted worker addresses, {refused address: message naming both versions}).
    """
    accepted, refused = [], {}
    # on_error="return": a worker lost during the check is left out instead of failing the job.
    for address, info in sorted(client.run(describe, on_error="return").items()):
        if isinstance(info, BaseException):
            continue
        if info["error"] is None and info["version"] == want:
            accepted.append(address)
        elif info["error"] is not None:
            refused[address] = f"glint-farm: worker {address} refused: {info['error']}"
        else:
            refused[address] = mismatch_message(address, info["version"], want)
    return accepted, refused


def default_parts(client) -> int:
    """Two parts per worker thread: enough to balance uneven parts, few enough to stay cheap."""
    threads = sum(w.get("nthreads", 1) for w in client.scheduler_info()["workers"].values())
    return max(1, 2 * threads)


def render(
    scene: str | os.PathLike[str],
    output: str | os.PathLike[str],
    *,
    client=None,
    scheduler: str | None = None,
    local: int | None = None,
    parts: int | None = None,
    by: str | None = None,
    frames: str | None = None,
    timeout: float | None = None,
    retries: int = 2,
    quiet: bool = False,
    glint_bin: str | None = None,
    expected_version: str | None = None,
    width: int | None = None,
    height: int | None = None,
    spp: int | None = None,
) -> RenderReport:
    """Render `scene` on a Dask cluster and write `output` (PNG or EXR; `####` for frames).

    Give exactly one of `client` (a `distributed.Client`), `scheduler` (an address such as
    `tcp://10.0.0.1:8786`) or `local` (start a LocalCluster of that many 1-thread worker
    processes on 127.0.0.1). `parts` is the number of parts per frame (default: two per worker
    thread), `by` is `tiles`, `samples` or `auto` (glint's default), `frames` is `A..B`
    (half-open) or `A..=B`; `width`, `height` and `spp` override the scene's. A part running
    longer than `timeout` seconds is killed and, like any runtime failure, retried up to
    `retries` times; a bad scene (glint exit status 2) raises
    `SceneError` at once and is never retried. A worker whose `glint --version` differs from the
    client's (or from `expected_version`, when given) is refused; with no worker left the job
    fails with `VersionMismatch`. The merged bytes equal a one-machine `glint render` of the
    same scene.
    """
    if sum(x is not None for x in (client, scheduler, local)) != 1:
        raise g.FarmError("glint-farm: give exactly one of client, scheduler or local")
    glint = g.find_glint(glint_bin)
    client_version = g.version(glint)
    # With the part count known, plan before touching the cluster: a bad scene fails at once.
    sizes = {"width": width, "height": height, "spp": spp}
    job = (
        prepare(glint, scene, output, parts, by=by, frames=frames, overrides=sizes)
        if parts
        else None
    )
    with contextlib.ExitStack() as stack:
        if client is None:
            from distributed import Client, LocalCluster

            if local is not None:
                cluster = stack.enter_context(
                    LocalCluster(
                        n_workers=local,
                        threads_per_worker=1,
                        processes=True,
                        host="127.0.0.1",
                        dashboard_address=None,
                        env={"GLINT_BIN": glint},
                    )
                )
                client = stack.enter_context(Client(cluster))
                client.wait_for_workers(local, timeout=120)
            else:
                client = stack.enter_context(Client(scheduler, timeout="30s"))
        if job is None:
            parts = default_parts(client)
            job = prepare(glint, scene, output, parts, by=by, frames=frames, overrides=sizes)
        return run(
            client,
            glint,
            job,
            expected_version or client_version,
            timeout=timeout,
            retries=retries,
            quiet=quiet,
        )


@dataclass
class Job:
    """A planned render: glint's plan, the inputs as blobs, and the image file of each merge."""

    plan: dict
    bundle: bundle_mod.Bundle
    targets: list[str]


def prepare(glint: str, scene, output, parts: int, *, by=None, frames=None, overrides=None) -> Job:
    """Run `glint plan` and read the inputs it lists (raises `SceneError` for a bad scene)."""
    plan = g.plan(glint, scene, parts, by=by, frames=frames, overrides=overrides)
    merges = plan["merges"]
    targets = [g.frame_output(str(output), m.get("frame"), len(merges)) for m in merges]
    return Job(plan=plan, bundle=bundle_mod.collect(scene, plan["inputs"]), targets=targets)


def run(
    client,
    glint: str,
    job: Job,
    version: str,
    *,
    timeout: float | None = None,
    retries: int = 2,
    quiet: bool = False,
) -> RenderReport:
    """Render a prepared job's parts on `client`'s workers (which must run glint `version`)."""
    plan, bundle, targets = job.plan, job.bundle, job.targets
    merges = plan["merges"]
    manifest = bundle.manifest()
    accepted, refused = check_workers(client, version)
    if not accepted:
        if not refused:
            raise g.FarmError("glint-farm: the cluster has no workers")
        raise g.VersionMismatch("\n".join(refused.values()))

    progress = Progress(total=len(plan["jobs"]), quiet=quiet)
    for message in refused.values():
        progress.note(message)
    restrict = {"workers": accepted, "allow_other_workers": False} if refused else {}

    from distributed import as_completed

    with warnings.catch_warnings():
        # Large meshes travel inside the graph on purpose: that way Dask can recompute a blob
        # whose only copy was on a worker that died.
        warnings.simplefilter("ignore", UserWarning)
        blobs = {
            digest: client.submit(_blob, data, key=f"glint-blob-{digest}", pure=True, **restrict)
            for digest, data in bundle.blobs.items()
        }
    # Copy the inputs to every worker before the parts start: otherwise Dask's data locality
    # piles the first parts onto the one worker that holds them.
    # Only an optimisation: a worker lost meanwhile is no reason to fail (CommClosedError is an
    # OSError).
    with contextlib.suppress(OSError):
        client.replicate(list(blobs.values()), workers=accepted)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        futures = {}
        for part in plan["jobs"]:
            fut = client.submit(
                run_part,
                part["args"],
                part["outputs"],
                manifest,
                bundle.workdir,
                version,
                timeout,
                blobs,
                key=part_key(version, part, manifest),
                pure=True,
                retries=retries,
                **restrict,
            )
            futures[fut] = part

    written: list[str] = []
    try:
        with tempfile.TemporaryDirectory(prefix="glint-farm-") as tmp:
            waiting = [set(m["inputs"]) for m in merges]
            for fut in as_completed(list(futures)):
                part = futures[fut]
                result = _result(fut, part, retries)
                for name, data in result["outputs"].items():
                    Path(tmp, name).write_bytes(data)
                progress.done(result["worker"], job_work(part, plan), result["seconds"])
                for i, pending in enumerate(waiting):
                    pending.difference_update(result["outputs"])
                    if not pending and targets[i] not in written:
                        g.merge(glint, [Path(tmp, n) for n in merges[i]["inputs"]], targets[i])
                        written.append(targets[i])
    except BaseException:
        client.cancel(list(futures))
        raise
    finally:
        progress.close()
        client.cancel(list(blobs.values()))
    return RenderReport(
        outputs=written,
        parts=len(plan["jobs"]),
        plan=plan,
        workers=dict(progress.workers),
        refused=refused,
    )


def _result(fut, job: dict, retries: int) -> dict:
    """The result of a finished part future, or the error the whole job fails with."""
    from distributed import KilledWorker

    if fut.status == "error":
        err = fut.exception()
        if isinstance(err, g.PartTimeout):
            raise g.PartTimeout(f"{err} ({retries + 1} attempts, giving up)") from err
        if isinstance(err, KilledWorker):
            raise g.GlintFailed(
                f"glint-farm: part {job['outputs']} failed: the workers running it died: {err}"
            ) from err
        if isinstance(err, g.FarmError):
            raise type(err)(str(err)) from err
        raise g.GlintFailed(f"glint-farm: part {job['outputs']} failed: {err!r}") from err
    if fut.status == "cancelled":
        raise g.GlintFailed(f"glint-farm: part {job['outputs']} was cancelled")
    result = fut.result()
    if result["status"] == "refused":
        message = result["message"]
        if message.startswith("glint-farm: worker "):
            raise g.VersionMismatch(message)
        raise g.SceneError(message)
    return result
