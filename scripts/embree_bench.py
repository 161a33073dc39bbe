#!/usr/bin/env python3
"""Trace glint's benchmark rays with Intel Embree 4 (PyPI `embreex`) and compare the answers.

Two modes:

  embree_bench.py embree MESH.raw RAYS.bin [--hits HITS.bin] [--threads N] [--repeat R]
      Builds an Embree scene from a mesh written by `glint::bench::write_mesh` (or
      `scripts/npm_mesh_to_raw.py`), traces the rays of `glint bench --dump-rays` with
      rtcIntersect1 (closest hit) and rtcOccluded1 (any hit), prints one JSON object, and, given
      the closest hits of `glint bench --dump-hits`, the agreement between the two tracers.

  embree_bench.py table SUMMARY.json...
      Prints a markdown table of the summaries that `compare` printed (see
      scripts/bvh_vs_embree.sh).

  embree_bench.py compare --raw MESH.raw --glint "CMD ..." [--kind K] [--rounds N] [--threads T]
      Interleaves glint and Embree: each round runs the glint command (which must accept
      `--kind K --threads T --dump-rays F --dump-hits F` and print a BenchReport JSON line, e.g.
      `glint bench MESH` or `cargo bench --bench trace -- MESH.raw`) and then Embree on the same
      rays, alternating for N rounds; prints per-round figures, medians and glint/Embree ratios.

What is timed for Embree, and how (kept comparable with glint's `bench` module):
  * build: the first `EmbreeScene.run` call commits the scene (rtcCommitScene, Embree's default
    build quality); that call on a single ray is timed, minus the median time of one more single-ray
    call. With `--threads 1` the process should be pinned to one CPU (`taskset -c 0`), which TBB
    honours, so the build is single-threaded; `compare` does that itself.
  * tracing: `EmbreeScene.run(origins, directions, query=...)` over numpy arrays: one C loop that
    fills an RTCRayHit per ray and calls rtcIntersect1 (or rtcOccluded1) with tnear = 0 and
    tfar = 1e37, writing one int32 per ray. No Python code runs per ray. Each figure is the median
    of `--repeat` passes over all rays. With `--threads N > 1` the rays are cut into N contiguous
    slices traced by N Python threads at once. embreex releases the GIL while it traces (checked: a
    pure Python thread keeps counting while `run` traces on another), so the threads run in
    parallel; the process CPU time reported alongside shows how much CPU they actually got.
  * Both wall-clock and CPU-time throughputs are reported (`*_cpu_*` = rays per CPU-second of the
    process, times the thread count): on a shared machine the CPU-time figures are the steadier
    ones.
  * The embreex loop itself costs ~40 ns per ray (measured with rays that miss everything;
    reported as `overhead_mrays_per_second`), included in Embree's figures just as glint's figures
    include its per-ray loop.
"""

import argparse
import json
import os
import shlex
import statistics
import subprocess
import sys
import tempfile
import threading
import time

import embreex.mesh_construction as mesh_construction
import embreex.rtcore_scene as rtcore_scene
import numpy as np


def load_mesh(path):
    raw = np.fromfile(path, dtype="<u4")
    vertices, triangles = int(raw[0]), int(raw[1])
    positions = raw[2 : 2 + 3 * vertices].view("<f4").reshape(-1, 3).astype(np.float32)
    indices = (
        raw[2 + 3 * vertices : 2 + 3 * vertices + 3 * triangles].reshape(-1, 3).astype(np.int32)
    )
    return positions, indices


def load_rays(path):
    rays = np.fromfile(path, dtype="<f4").reshape(-1, 6)
    return np.ascontiguousarray(rays[:, :3]), np.ascontiguousarray(rays[:, 3:])


def load_hits(path):
    records = np.fromfile(path, dtype=np.dtype([("t", "<f4"), ("triangle", "<i4")]))
    return records["t"], records["triangle"]


def mesh_scene(positions, indices):
    """An Embree scene holding one triangle mesh; its first `run` commits it (the build)."""
    scene = rtcore_scene.EmbreeScene()
    mesh_construction.TriangleMesh(scene, positions, indices)
    return scene


def timed(call):
    wall, cpu = time.perf_counter(), time.process_time()
    result = call()
    return time.perf_counter() - wall, time.process_time() - cpu, result


def trace(scene, origins, directions, query, threads):
    """Runs one query over all rays, on `threads` Python threads; returns (wall, cpu) seconds."""
    if threads == 1:
        wall, cpu, _ = timed(lambda: scene.run(origins, directions, query=query))
        return wall, cpu
    bounds = np.linspace(0, len(origins), threads + 1).astype(int)
    slices = [slice(a, b) for a, b in zip(bounds[:-1], bounds[1:], strict=True)]

    def all_threads():
        workers = [
            threading.Thread(
                target=scene.run, args=(origins[s], directions[s]), kwargs={"query": query}
            )
            for s in slices
        ]
        for w in workers:
            w.start()
        for w in workers:
            w.join()

    wall, cpu, _ = timed(all_threads)
    return wall, cpu


def embree(mesh_path, rays_path, hits_path=None, threads=1, repeat=3):
    positions, indices = load_mesh(mesh_path)
    origins, directions = load_rays(rays_path)
    scene = mesh_scene(positions, indices)
    one_o, one_d = origins[:1], directions[:1]
    build_wall, build_cpu, _ = timed(lambda: scene.run(one_o, one_d))
    single = statistics.median(timed(lambda: scene.run(one_o, one_d))[0] for _ in range(5))
    n = len(origins)
    report = {
        "tracer": "embree",
        "triangles": len(indices),
        "rays": n,
        "threads": threads,
        "build_seconds": build_wall - single,
        "build_cpu_seconds": build_cpu,
    }
    for query, key in (("INTERSECT", "closest_hit"), ("OCCLUDED", "any_hit")):
        samples = [trace(scene, origins, directions, query, threads) for _ in range(repeat)]
        wall = statistics.median(s[0] for s in samples)
        cpu = statistics.median(s[1] for s in samples)
        report[f"{key}_mrays_per_second"] = n / wall * 1e-6
        report[f"{key}_cpu_mrays_per_second"] = n / cpu * threads * 1e-6
    # The per-ray cost of embreex's loop alone: rays that miss the scene's box at once.
    far = np.tile(
        positions.max(axis=0) + 10.0 * (positions.max(axis=0) - positions.min(axis=0) + 1.0), (n, 1)
    ).astype(np.float32)
    away = np.tile(np.array([[1.0, 0.0, 0.0]], dtype=np.float32), (n, 1))
    wall, _, _ = timed(lambda: scene.run(far, away))
    report["overhead_mrays_per_second"] = n / wall * 1e-6
    result = scene.run(origins, directions, output=True)
    prim, tfar = result["primID"], result["tfar"]
    report["hit_fraction"] = float(np.mean(prim >= 0))
    if hits_path:
        t_glint, tri_glint = load_hits(hits_path)
        same = tri_glint == prim
        both = same & (prim >= 0)
        rel = np.abs(t_glint[both] - tfar[both]) / np.maximum(np.abs(tfar[both]), 1e-30)
        report["agreement"] = {
            "same_triangle_fraction": float(np.mean(same)),
            "t_within_1e-4_fraction": float(np.mean(rel <= 1e-4)) if rel.size else 1.0,
            "max_relative_t_error": float(rel.max()) if rel.size else 0.0,
            "glint_only_hits": int(np.sum((tri_glint >= 0) & (prim < 0))),
            "embree_only_hits": int(np.sum((tri_glint < 0) & (prim >= 0))),
        }
    return report


def compare(args):
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        rays, hits = os.path.join(tmp, "rays.bin"), os.path.join(tmp, "hits.bin")
        pin = ["taskset", "-c", "0"] if args.threads == 1 else []
        for round_index in range(args.rounds):
            command = (
                pin
                + shlex.split(args.glint)
                + [
                    "--kind",
                    args.kind,
                    "--threads",
                    str(args.threads),
                    "--dump-rays",
                    rays,
                    "--dump-hits",
                    hits,
                ]
            )
            output = subprocess.run(command, check=True, capture_output=True, text=True).stdout
            glint = json.loads(output.strip().splitlines()[-1])
            embree_command = pin + [
                sys.executable,
                __file__,
                "embree",
                args.raw,
                rays,
                "--hits",
                hits,
                "--threads",
                str(args.threads),
                "--repeat",
                str(args.repeat),
            ]
            em = json.loads(
                subprocess.run(embree_command, check=True, capture_output=True, text=True).stdout
            )
            rows.append({"glint": glint, "embree": em})
            print(json.dumps({"round": round_index, "glint": glint, "embree": em}), file=sys.stderr)

    def median(tracer, key):
        values = [r[tracer][key] for r in rows if key in r[tracer]]
        return statistics.median(values) if values else None

    summary = {"kind": args.kind, "threads": args.threads, "rounds": args.rounds}
    for key in (
        "closest_hit_mrays_per_second",
        "any_hit_mrays_per_second",
        "build_seconds",
        "closest_hit_cpu_mrays_per_second",
        "any_hit_cpu_mrays_per_second",
    ):
        g, e = median("glint", key), median("embree", key)
        summary[key] = {"glint": g, "embree": e, "ratio": (g / e) if g and e else None}
    # glint's stream figures (interleaved walks of a chunk's rays) against Embree's single rays
    for key in (
        "closest_hit_mrays_per_second",
        "any_hit_mrays_per_second",
        "closest_hit_cpu_mrays_per_second",
        "any_hit_cpu_mrays_per_second",
    ):
        g, e = median("glint", "stream_" + key), median("embree", key)
        summary["stream_" + key] = {"glint": g, "embree": e, "ratio": (g / e) if g and e else None}
    summary["agreement"] = rows[-1]["embree"].get("agreement")
    summary["triangles"] = rows[-1]["glint"]["triangles"]
    print(json.dumps(summary, indent=1))


def table(paths):
    """Prints a markdown table of `compare` summaries."""
    print(
        "| mesh | rays | threads | closest-hit Mrays/s glint / Embree (ratio) "
        "| any-hit glint / Embree (ratio) "
        "| closest-hit per CPU-second ratio | stream closest-hit / any-hit ratio "
        "| build s glint / Embree (ratio) | same triangle |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for path in paths:
        with open(path) as f:
            d = json.load(f)
        mesh = os.path.basename(path).split("-")[0]
        c, a, b, cc = (
            d[k]
            for k in (
                "closest_hit_mrays_per_second",
                "any_hit_mrays_per_second",
                "build_seconds",
                "closest_hit_cpu_mrays_per_second",
            )
        )
        sc, sa = (
            d.get(k, {}).get("ratio")
            for k in ("stream_closest_hit_mrays_per_second", "stream_any_hit_mrays_per_second")
        )
        stream = f"{sc:.2f} / {sa:.2f}" if sc and sa else "—"
        print(
            f"| {mesh} ({d['triangles']:,} tris) | {d['kind']} | {d['threads']} "
            f"| {c['glint']:.2f} / {c['embree']:.2f} ({c['ratio']:.2f}) "
            f"| {a['glint']:.2f} / {a['embree']:.2f} ({a['ratio']:.2f}) "
            f"| {cc['ratio']:.2f} | {stream} "
            f"| {b['glint']:.3f} / {b['embree']:.3f} ({b['ratio']:.2f}) "
            f"| {100 * d['agreement']['same_triangle_fraction']:.4f} % |"
        )


def main():
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    sub = parser.add_subparsers(dest="mode", required=True)
    e = sub.add_parser("embree")
    e.add_argument("mesh")
    e.add_argument("rays")
    e.add_argument("--hits")
    e.add_argument("--threads", type=int, default=os.cpu_count())
    e.add_argument("--repeat", type=int, default=3)
    c = sub.add_parser("compare")
    c.add_argument("--raw", required=True, help="the mesh in raw format, for Embree")
    c.add_argument("--glint", required=True, help="glint command up to (excluding) the options")
    c.add_argument("--kind", default="coherent", choices=["coherent", "incoherent"])
    c.add_argument("--threads", type=int, default=os.cpu_count())
    c.add_argument("--rounds", type=int, default=3)
    c.add_argument("--repeat", type=int, default=3)
    t = sub.add_parser("table")
    t.add_argument("summaries", nargs="+")
    args = parser.parse_args()
    if args.mode == "table":
        table(args.summaries)
    elif args.mode == "embree":
        print(json.dumps(embree(args.mesh, args.rays, args.hits, args.threads, args.repeat)))
    else:
        compare(args)


if __name__ == "__main__":
    main()
