#!/usr/bin/env python3
r"""Equal-time noise of glint's samplers on a scene (default: examples/cornell.toml).

Renders a high-spp reference with the Sobol sampler, then each sampler at a few sample counts,
interleaved, and reports for each: CPU seconds, RMS error against the reference (linear EXR
values over all pixels and channels), and the equal-time RMS error (RMS scaled to the reference
sampler's CPU time at the same spp, assuming error ∝ 1/sqrt(time)).

    python3 scripts/sampler_noise.py [--scene examples/cornell.toml] [--size 128] \
        [--reference-spp 4096]
"""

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


def rms_between(glint, a, b):
    out = subprocess.run(
        [glint, "compare", a, b], check=True, capture_output=True, text=True
    ).stdout
    return json.loads(out)["rms"]


def render(glint, scene_text, sampler, spp, size, out, workdir):
    text = re.sub(r"(?m)^sampler\s*=.*$", "", scene_text)
    text = text.replace("[render]", f'[render]\nsampler = "{sampler}"', 1)
    path = os.path.join(workdir, f"scene-{sampler}.toml")
    with open(path, "w") as fh:
        fh.write(text)
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    wall = time.perf_counter()
    subprocess.run(
        [
            glint,
            "render",
            path,
            "-o",
            out,
            "--quiet",
            "--spp",
            str(spp),
            "--width",
            str(size),
            "--height",
            str(size),
        ],
        check=True,
    )
    wall = time.perf_counter() - wall
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return cpu, wall


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--scene", default="examples/cornell.toml")
    ap.add_argument("--glint", default="target/release/glint")
    ap.add_argument("--size", type=int, default=128)
    ap.add_argument("--reference-spp", type=int, default=4096)
    ap.add_argument("--spp", type=int, nargs="+", default=[16, 64])
    ap.add_argument("--samplers", nargs="+", default=["independent", "stratified", "sobol"])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--json")
    a = ap.parse_args()
    with open(a.scene) as fh:
        scene_text = fh.read()
    scene_dir = os.path.dirname(os.path.abspath(a.scene))
    with tempfile.TemporaryDirectory(dir=scene_dir) as work:
        ref = os.path.join(work, "reference.exr")
        cpu, wall = render(a.glint, scene_text, "sobol", a.reference_spp, a.size, ref, work)
        print(f"reference: {a.reference_spp} spp sobol, {cpu:.1f} CPU s", file=sys.stderr)
        results = []
        for spp in a.spp:
            times = {s: [] for s in a.samplers}
            errors = {}
            for r in range(a.repeat):
                for sampler in a.samplers if r % 2 == 0 else list(reversed(a.samplers)):
                    out = os.path.join(work, f"{sampler}-{spp}.exr")
                    cpu, wall = render(a.glint, scene_text, sampler, spp, a.size, out, work)
                    times[sampler].append(cpu)
                    errors[sampler] = rms_between(a.glint, out, ref)
            base = statistics.median(times["sobol"]) if "sobol" in times else None
            for sampler in a.samplers:
                t = statistics.median(times[sampler])
                equal_time = errors[sampler] * (t / base) ** 0.5 if base else None
                results.append(
                    {
                        "sampler": sampler,
                        "spp": spp,
                        "cpu_seconds_median": t,
                        "rms_error": errors[sampler],
                        "rms_error_at_sobol_time": equal_time,
                    }
                )
                print(
                    f"{sampler:12s} {spp:5d} spp  CPU {t:7.2f} s  RMS {errors[sampler]:.5f}  "
                    f"equal-time RMS {equal_time:.5f}",
                    file=sys.stderr,
                )
    out = {"scene": a.scene, "size": a.size, "reference_spp": a.reference_spp, "results": results}
    print(json.dumps(out, indent=2))
    if a.json:
        with open(a.json, "w") as fh:
            json.dump(out, fh, indent=2)


if __name__ == "__main__":
    main()
