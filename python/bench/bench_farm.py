"""Farm benchmark: the Dask path against one `glint render`, and the inputs of a scaling model.

    GLINT_BIN=target/release/glint python python/bench/bench_farm.py [--repeats 3] [--big]

Prints one JSON object (medians, seconds). Runs interleaved: each repeat runs every configuration
once, so a slow spell on the shared machine hits all of them alike. The LocalCluster is started
once per worker count outside the timings (its start-up is reported separately).
"""

from __future__ import annotations

import argparse
import json
import os
import re
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from distributed import Client, LocalCluster

import glint_farm

REPO = Path(__file__).resolve().parents[2]


def scene(folder: Path, width: int, height: int, spp: int) -> Path:
    text = (REPO / "examples" / "cornell.toml").read_text()
    text = re.sub(r"(?m)^width = \d+", f"width = {width}", text)
    text = re.sub(r"(?m)^height = \d+", f"height = {height}", text)
    text = re.sub(r"(?m)^spp = \d+", f"spp = {spp}", text)
    path = folder / f"cornell-{width}x{height}-{spp}.toml"
    path.write_text(text)
    return path


CPU: dict[str, list[float]] = {}


def timed(fn, cpu_key: str | None = None) -> float:
    """Wall seconds of `fn`; with `cpu_key`, also records the CPU seconds of its child processes."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    fn()
    wall = time.perf_counter() - start
    if cpu_key:
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
        CPU.setdefault(cpu_key, []).append(cpu)
    return wall


def _usage() -> float:
    import resource as r

    own, kids = r.getrusage(r.RUSAGE_SELF), r.getrusage(r.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def dask_cpu(client, fn) -> float:
    """CPU seconds of the whole Dask path: every worker (and its glint children) and this client."""
    before = sum(client.run(_usage).values()) + _usage()
    fn()
    return sum(client.run(_usage).values()) + _usage() - before


def glint(*args: str, cwd: Path | None = None) -> None:
    subprocess.run([os.environ["GLINT_BIN"], *args], check=True, capture_output=True, cwd=cwd)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--big", action="store_true", help="also 1920x1080 at 16 spp")
    ap.add_argument(
        "--film", action="store_true", help="only the film part of a part's fixed cost (9 runs)"
    )
    opts = ap.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="glint-farm-bench-"))
    if opts.film:
        # a 1-pixel, 1-sample part of a 512x512 and of a 1920x1080 image: every part allocates
        # and writes the whole image's film, so its fixed cost grows with the image
        for w, h in ((512, 512), (1920, 1080)):
            path = scene(tmp, w, h, 1)
            for _ in range(9):
                timed(
                    lambda p=path: glint(
                        "render",
                        str(p),
                        "--threads",
                        "1",
                        "--piece",
                        "0,0,1,1:0..1:p.glpart",
                        cwd=tmp,
                    ),
                    cpu_key=f"part_1px_{w}x{h}",
                )
        json.dump(
            {"cpu": {k: {"median_s": statistics.median(v), "all_s": v} for k, v in CPU.items()}},
            sys.stdout,
            indent=1,
        )
        print()
        return
    sizes = [(512, 512, 64)] + ([(1920, 1080, 16)] if opts.big else [])
    scenes = {s: scene(tmp, *s) for s in sizes}
    tiny = scene(tmp, 64, 64, 1)
    results: dict = {"machine": os.uname().nodename, "cpus": os.cpu_count(), "runs": {}}

    clusters, clients = {}, {}
    for n in (1, 2):
        start = time.perf_counter()
        clusters[n] = LocalCluster(
            n_workers=n,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
        )
        clients[n] = Client(clusters[n])
        results[f"cluster_start_{n}_workers_s"] = time.perf_counter() - start

    # merge inputs, rendered once: 8 whole-image parts (by samples) and 8 tiles of 512x512
    # (merge cost does not depend on spp, so 8 spp)
    merge_scene = scene(tmp, 512, 512, 8)
    merge_parts = {}
    for by in ("samples", "tiles"):
        plan = json.loads(
            subprocess.run(
                [os.environ["GLINT_BIN"], "plan", merge_scene.name, "--parts", "8", "--by", by],
                check=True,
                capture_output=True,
                cwd=tmp,
            ).stdout
        )
        for job in plan["jobs"]:
            out = job["outputs"][0]
            args = [a if a != out else f"{by}-{out}" for a in job["args"]]
            glint(*args, "--threads", "2", cwd=tmp)
        merge_parts[by] = [str(tmp / f"{by}-{n}") for n in plan["merges"][0]["inputs"]]
        results[f"part_bytes_8_by_{by}_512x512"] = sum(os.path.getsize(p) for p in merge_parts[by])

    runs: dict[str, list[float]] = {}

    def record(name: str, seconds: float) -> None:
        runs.setdefault(name, []).append(seconds)

    for _ in range(opts.repeats):
        for (w, h, spp), path in scenes.items():
            tag = f"{w}x{h}@{spp}"
            record(
                f"glint_render_2threads {tag}",
                timed(
                    lambda p=path: glint(
                        "render", str(p), "--threads", "2", "-o", str(tmp / "ref.png"), "--quiet"
                    ),
                    cpu_key=f"glint_render_2threads {tag}",
                ),
            )
            for n in (2, 1):
                wall: list[float] = []
                cpu = dask_cpu(
                    clients[n],
                    lambda p=path, n=n, wall=wall: wall.append(
                        timed(
                            lambda: glint_farm.render(
                                p, tmp / f"farm{n}.png", client=clients[n], parts=4, quiet=True
                            )
                        )
                    ),
                )
                record(f"dask_{n}x1 parts=4 {tag}", wall[0])
                CPU.setdefault(f"dask_{n}x1 parts=4 {tag}", []).append(cpu)
        # fixed cost of one part: a 16x16 crop at 1 sample (process start, parse, BVH, write)
        record(
            "part_fixed_cost_glint",
            timed(
                lambda: glint(
                    "render",
                    str(tiny),
                    "--crop",
                    "0,0,16,16",
                    "--sample-range",
                    "0..1",
                    "--threads",
                    "1",
                    "-o",
                    str(tmp / "tiny.glpart"),
                ),
                cpu_key="part_fixed_cost_glint",
            ),
        )
        # the same through Dask: 16 tiny parts on 2 workers
        record(
            "dask_2x1 16 tiny parts",
            timed(
                lambda: glint_farm.render(
                    tiny, tmp / "tiny.png", client=clients[2], parts=16, by="tiles", quiet=True
                )
            ),
        )
        for by, parts in merge_parts.items():
            record(
                f"merge 8 parts by {by} 512x512",
                timed(
                    lambda parts=parts: glint("merge", *parts, "-o", str(tmp / "m.png")),
                    cpu_key=f"merge 8 parts by {by} 512x512",
                ),
            )
    results["runs"] = {k: {"median_s": statistics.median(v), "all_s": v} for k, v in runs.items()}
    results["cpu"] = {k: {"median_s": statistics.median(v), "all_s": v} for k, v in CPU.items()}
    results["load_average_end"] = os.getloadavg()
    for n in (1, 2):
        clients[n].close()
        clusters[n].close()
    json.dump(results, sys.stdout, indent=1)
    print()


if __name__ == "__main__":
    main()
