#!/usr/bin/env python3
"""The fixed cost of a farm part (BENCHMARKS.md, "Farm: fixed cost of a part"): medians of
repeated runs of target/release/glint. Needs `cargo build --release` and
`bash scripts/fetch-assets.sh`. Prints (median, min, max) seconds per measurement."""

import os
import statistics
import subprocess
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
G = os.path.join(ROOT, "target/release/glint")
os.chdir(tempfile.mkdtemp())


def med(args, n=7):
    ts = []
    for _ in range(n):
        t = time.perf_counter()
        subprocess.run(args, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        ts.append(time.perf_counter() - t)
    return statistics.median(ts), min(ts), max(ts)


C = os.path.join(ROOT, "examples/cornell.toml")
D = os.path.join(ROOT, "benches/scenes/dragon.toml")
res = {}
res["version"] = med([G, "--version"], 15)
for name, S in [("cornell", C), ("dragon", D)]:
    n = 9 if name == "cornell" else 5
    res[name + "_check"] = med([G, "check", S], n)
    res[name + "_part_1px"] = med(
        [G, "render", S, "--quiet", "--threads", "1", "--piece", "0,0,1,1:0..1:p.glpart"], n
    )
    res[name + "_part_full_1spp"] = med(
        [G, "render", S, "--quiet", "--threads", "1", "--piece", "*:0..1:p.glpart"], n
    )
    res[name + "_plan"] = med([G, "plan", S, "--parts", "8"], n)
# merge cost: 8 full-image 1-spp parts of cornell 512x512 vs 1
for i in range(8):
    subprocess.run(
        [G, "render", C, "--quiet", "--piece", f"*:{i}..{i + 1}:s{i}.glpart"], check=True
    )
res["merge_8_full"] = med(
    [G, "merge", "--quiet", "--allow-incomplete"]
    + [f"s{i}.glpart" for i in range(8)]
    + ["-o", "m.exr"],
    7,
)
res["merge_1_full"] = med(
    [G, "merge", "--quiet", "--allow-incomplete", "s0.glpart", "-o", "m.exr"], 7
)
res["part_size_512_1spp"] = os.path.getsize("s0.glpart")
for k, v in res.items():
    print(k, v)
