#!/usr/bin/env python3
"""How well a small render uses the second core, against what the machine gives two processes.

  python3 scripts/second_core.py GLINT_BINARY [SPP] [ROUNDS]

Each round renders examples/cornell.toml at 128x128 (`render_seconds` of `--stats`) three ways,
in turn: one single-thread render alone, two single-thread renders as separate processes at once,
and one two-thread render. Two processes at once do `2 * alone / slower of the two` times the
work per second of one: that is what the machine's cores give right then, which on a shared
virtual machine moves from minute to minute. glint's speed-up, `alone / two threads`, is read
against it. Prints the medians and every round's figures.
"""

import json
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path


def render(binary, threads, spp, folder, name):
    """Starts one render; returns the process and the path of its stats JSON."""
    stats = Path(folder) / f"{name}.json"
    command = [binary, "render", "examples/cornell.toml", "-o", str(Path(folder) / f"{name}.png")]
    command += ["--quiet", "--width", "128", "--height", "128", "--spp", str(spp)]
    command += ["--threads", str(threads), "--stats", str(stats)]
    return subprocess.Popen(command), stats


def seconds(stats):
    return json.loads(stats.read_text())["render_seconds"]


def main():
    binary = sys.argv[1]
    spp = int(sys.argv[2]) if len(sys.argv) > 2 else 4
    rounds = int(sys.argv[3]) if len(sys.argv) > 3 else 15
    alone, pair, two = [], [], []
    with tempfile.TemporaryDirectory() as folder:
        for _ in range(rounds):
            process, stats = render(binary, 1, spp, folder, "alone")
            process.wait()
            alone.append(seconds(stats))
            both = [render(binary, 1, spp, folder, f"pair{k}") for k in range(2)]
            for process, _ in both:
                process.wait()
            pair.append(max(seconds(stats) for _, stats in both))
            process, stats = render(binary, 2, spp, folder, "two")
            process.wait()
            two.append(seconds(stats))
    median = statistics.median
    print(
        f"{binary}, {spp} spp, {rounds} rounds: alone {median(alone) * 1e3:.1f} ms, two processes"
        f" at once {median(pair) * 1e3:.1f} ms, one 2-thread render {median(two) * 1e3:.1f} ms"
    )
    print(
        f"  machine (two processes): {2 * median(alone) / median(pair):.2f}x;"
        f" glint (two threads): {median(alone) / median(two):.2f}x"
    )
    print(
        "  per round, machine:",
        " ".join(f"{2 * a / p:.2f}" for a, p in zip(alone, pair, strict=True)),
    )
    print(
        "  per round, glint:  ", " ".join(f"{a / t:.2f}" for a, t in zip(alone, two, strict=True))
    )


if __name__ == "__main__":
    main()
