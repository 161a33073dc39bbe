"""Scaling model for N machines from bench_farm.py's measurements.

    python python/bench/model.py bench.json film.json

A "machine" here is one core of the benchmark machine (divide the times by a real machine's core
count). For a job of total work W pixel-samples split into P parts on N machines (P = N):

    tiles:    T(N) = F + W*c/N + M_image          (the parts of a frame add up to one image)
    samples:  T(N) = F + W*c/N + N*m_full         (every part is a whole image to merge)

F is the fixed cost of a part (glint start, parse, BVH build, part write, Dask dispatch and
transfer), c the CPU cost of one pixel-sample, M_image the merge cost of one image's worth of
tiles, m_full the merge cost of one whole-image part. Speed-up S(N) = T(1)/T(N). Fixed costs cap
it: with tiles, S tends to (F + W*c + M)/(F + M), and efficiency S/N falls to 1/2 at
N_half = W*c/(F + M); with samples, T is least at N* = sqrt(W*c/m_full).
An animation of K frames with one part per frame runs ceil(K/N) frames per machine while the
client merges all K frames one after another: past N = K the frames are split by tiles, and the
client's merges (K*M_image) bound the run from below.
"""

from __future__ import annotations

import json
import math
import sys


def main() -> None:
    runs, cpu = {}, {}
    for name in sys.argv[1:]:
        with open(name) as f:
            d = json.load(f)
        runs.update(d.get("runs", {}))
        cpu.update(d.get("cpu", {}))
    c = cpu["glint_render_2threads 512x512@64"]["median_s"] / (512 * 512 * 64)
    f_glint = cpu["part_fixed_cost_glint"]["median_s"]
    # film: a part allocates and writes the whole image's sums, even for a crop
    small, big = cpu["part_1px_512x512"]["median_s"], cpu["part_1px_1920x1080"]["median_s"]
    f_px = (big - small) / (1920 * 1080 - 512 * 512)
    # 16 tiny parts on 2 workers: wall per part per worker, an upper bound of Dask's per-part cost
    f_dask = runs["dask_2x1 16 tiny parts"]["median_s"] * 2 / 16
    m_full_512 = cpu["merge 8 parts by samples 512x512"]["median_s"] / 8
    m_image_512 = cpu["merge 8 parts by tiles 512x512"]["median_s"]
    out = {
        "c_cpu_s_per_pixel_sample": c,
        "F_glint_part_s": f_glint,
        "F_dask_part_s": f_dask,
        "film_cpu_s_per_pixel": f_px,
        "m_full_512_s": m_full_512,
        "M_image_512_s": m_image_512,
    }
    px4k = 3840 * 2160
    scale4k = px4k / (512 * 512)
    work4k = px4k * 1024 * c
    f4k = f_dask + f_px * px4k
    m_image_4k, m_full_4k = m_image_512 * scale4k, m_full_512 * scale4k
    out["4k_1024spp"] = {
        "work_cpu_s": work4k,
        "F_part_s": f4k,
        "M_image_s": m_image_4k,
        "m_full_s": m_full_4k,
        "tiles_N_half": work4k / (f4k + m_image_4k),
        "tiles_speedup_cap": (f4k + work4k + m_image_4k) / (f4k + m_image_4k),
        "samples_N_best": math.sqrt(work4k / m_full_4k),
        "samples_speedup_at_N_best": (f4k + work4k + m_full_4k)
        / (f4k + 2 * math.sqrt(work4k * m_full_4k)),
    }
    px1080 = 1920 * 1080
    frame = px1080 * 64 * c
    m_image_1080 = m_image_512 * px1080 / (512 * 512)
    k = 240
    f1080 = f_dask + f_px * px1080
    total = k * (f1080 + frame)
    merges = k * m_image_1080
    out["anim_240x1080p_64spp"] = {
        "frame_cpu_s": frame,
        "total_cpu_s": total,
        "client_merge_s": merges,
        "F_part_s": f1080,
        "M_image_s": m_image_1080,
        "speedup_at_N_240": total / max(f1080 + frame + m_image_1080, merges),
        "N_where_client_merges_bound": total / merges,
    }
    json.dump(out, sys.stdout, indent=1)
    print()


if __name__ == "__main__":
    main()
