#!/usr/bin/env python3
"""Instructions per camera sample by phase, from a callgrind profile of `glint render`.

Runs (or reads) a callgrind profile of one single-threaded render and sorts every function's
self cost (instructions executed in it, with the code inlined into it) into the phases issue 11
names: closest-hit traversal, shadow rays, shading, sampling, camera and film, and the rest.
The phase of a cost is decided by the function that callgrind attributes it to (inlined code
counts towards the function it was inlined into), by the first pattern of PHASES that matches
its name. Instructions are load-independent, so two builds can be compared on a busy machine.

  python3 scripts/callgrind_phases.py target/release/glint                     # profile, then sort
  python3 scripts/callgrind_phases.py target/release/glint --baseline /tmp/glint-base
  python3 scripts/callgrind_phases.py --profile callgrind.out                  # sort a profile

The render is examples/cornell.toml at 128x128, 4 spp, 1 thread by default (`--scene`,
`--width`, `--height`, `--spp`); a camera sample is one of width x height x spp.
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys
import tempfile
from pathlib import Path

# (phase, regular expression on the function name); first match wins.
PHASES: list[tuple[str, str]] = [
    # camera-ray packets are closest-hit work, though their names say "packet"
    ("closest hit", r"closest_hit_packet|intersect_packet|first_hits|packet_closest|_closest"),
    # the camera hits of a packet are shaded in camera_radiance_packet (its lockstep bounces in
    # bounces_packet, a function of its own in each compiled copy); its direct_light_lanes
    # draws light samples and traces their shadow rays, as shadowed_samples does for one point
    ("shading", r"camera_radiance_packet|bounces_packet"),
    ("shadow rays", r"any_hit|occluded|occlusion|shadow|packet"),
    (
        "closest hit",
        (
            r"closest_hit|Scene::intersect|Object::intersect|ObjectSet::intersect"
            r"|Shape::intersect|watertight|Mesh.*intersect|intersect_sheared|memcpy|memmove"
        ),
    ),
    ("sampling", r"sampler::|sobol|Sobol|SampleStream|SampleSet|owen|hash::"),
    ("camera and film", r"camera::|Camera::|film::|Film::|filter::|Filter::|render_tile|render::"),
    (
        "shading",
        (
            r"integrator::|shading::|material::|Material::|light::|Light::|optics::"
            r"|surface_with|Hit::|offset_ray_origin|math::|emitters::|environment::"
        ),
    ),
]


OTHER = "other (start-up, image writing, threads)"


def profile(binary: str, args: argparse.Namespace, out: Path) -> None:
    """Run callgrind on one render into `out`."""
    command = [
        "valgrind", "--tool=callgrind", f"--callgrind-out-file={out}",
        binary, "render", args.scene, "-o", str(out.with_suffix(".exr")),
        "--quiet", "--spp", str(args.spp), "--width", str(args.width),
        "--height", str(args.height), "--threads", "1",
    ]  # fmt: skip
    subprocess.run(command, check=True, capture_output=True)


def read_profile(path: Path) -> tuple[dict[str, int], dict[str, dict[str, int]]]:
    """Self cost per function, and the inclusive cost of the calls into each function by caller.

    Reads callgrind's own file format (`fn=`, `cfn=`, `calls=` lines; compressed names), so it
    needs no callgrind_annotate and sees every call edge.
    """
    names: dict[str, str] = {}

    def name_of(spec: str) -> str:
        spec = spec.strip()
        if spec.startswith("("):
            close = spec.index(")")
            key, rest = spec[1:close], spec[close + 1 :].strip()
            if rest:
                names[key] = rest
            return names.get(key, key)
        return spec

    own: dict[str, int] = {}
    calls: dict[str, dict[str, int]] = {}
    function = "?"
    callee: str | None = None
    after_calls = False
    with open(path) as handle:
        for line in handle:
            if line.startswith("fn="):
                function = name_of(line[3:])
            elif line.startswith("cfn="):
                callee = name_of(line[4:])
            elif line.startswith("calls="):
                after_calls = True
            elif line[:1] in "0123456789+-*":
                fields = line.split()
                if len(fields) < 2:
                    continue
                cost = int(fields[1])
                if after_calls and callee is not None:
                    by_caller = calls.setdefault(callee, {})
                    by_caller[function] = by_caller.get(function, 0) + cost
                    after_calls = False
                else:
                    own[function] = own.get(function, 0) + cost
    return own, calls


# Functions that both closest-hit and shadow queries call: their cost goes to the phase of the
# caller, in proportion to what each caller spent in them.
SHARED = (
    r"geometry::[a-z_]+::[A-Za-z]+::intersect|Shape::intersect|watertight|intersect_sheared"
    r"|TriangleHit|Mesh.*::intersect"
)


def phase_of(function: str) -> str:
    """The phase a function's own cost belongs to."""
    for name, pattern in PHASES:
        if re.search(pattern, function):
            return name
    return OTHER


def phases(profile: tuple[dict[str, int], dict[str, dict[str, int]]]) -> dict[str, int]:
    """Self costs summed by phase; shared functions split by their callers' phases."""
    own, calls = profile
    out = {name: 0 for name, _ in PHASES}
    out[OTHER] = 0
    for function, cost in own.items():
        callers = calls.get(function, {})
        total = sum(callers.values())
        if re.search(SHARED, function):
            if total == 0:  # no call edge recorded (tail calls): count it with closest hit
                out["closest hit"] += cost
            for caller, spent in callers.items():
                out[phase_of(caller)] += cost * spent / max(total, 1)
        else:
            out[phase_of(function)] += cost
    return out


def table(columns: dict[str, dict[str, int]], samples: int) -> str:
    """A Markdown table: instructions per camera sample by phase, one column per build."""
    names = list(columns)
    rows = ["| phase | " + " | ".join(names) + " |", "|---" * (len(names) + 1) + "|"]
    phase_names = list(next(iter(columns.values())))
    for phase in phase_names + ["total"]:
        cells = []
        for name in names:
            value = (
                sum(columns[name].values()) if phase == "total" else columns[name][phase]
            ) / samples
            cells.append(f"{value:,.0f}")
        rows.append(f"| {phase} | " + " | ".join(cells) + " |")
    return "\n".join(rows)


def main(argv: list[str] | None = None) -> int:
    """Profile one or two binaries (or read profiles) and print the phase table and JSON."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("binary", nargs="?", help="glint binary to profile")
    parser.add_argument("--baseline", help="a second glint binary, profiled the same way")
    parser.add_argument("--profile", type=Path, action="append", default=[], help="callgrind.out")
    parser.add_argument("--scene", default="examples/cornell.toml")
    parser.add_argument("--width", type=int, default=128)
    parser.add_argument("--height", type=int, default=128)
    parser.add_argument("--spp", type=int, default=4)
    args = parser.parse_args(argv)
    samples = args.width * args.height * args.spp
    columns: dict[str, dict[str, int]] = {}
    with tempfile.TemporaryDirectory(prefix="glint-phases-") as folder:
        for label, binary in (("baseline", args.baseline), ("glint", args.binary)):
            if binary:
                out = Path(folder) / f"{label}.callgrind"
                profile(binary, args, out)
                columns[label] = phases(read_profile(out))
        for path in args.profile:
            columns[path.name] = phases(read_profile(path))
    if not columns:
        parser.error("give a binary or --profile")
    print(table(columns, samples))
    print(json.dumps({"camera_samples": samples, "instructions": columns}, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
