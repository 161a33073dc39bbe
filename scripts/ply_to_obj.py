#!/usr/bin/env python3
"""Converts an ASCII PLY mesh (vertex x y z, optionally more properties; faces as a vertex-index
list), optionally gzipped, to Wavefront OBJ, for the OBJ load benchmark in BENCHMARKS.md:

    python3 scripts/ply_to_obj.py assets/dragon.ply.gz assets/dragon.obj

The coordinates are copied as text, so the OBJ holds exactly the PLY's values. Only what the
benchmark needs is supported (ASCII, x y z as the first three vertex properties).
"""

import gzip
import os
import sys


def main() -> int:
    if len(sys.argv) != 3:
        print(__doc__, file=sys.stderr)
        return 2
    source, target = sys.argv[1], sys.argv[2]
    opener = gzip.open if source.endswith(".gz") else open
    with opener(source, "rt") as ply, open(target + ".tmp", "w") as obj:
        if ply.readline().strip() != "ply":
            sys.exit(f"{source}: not a PLY file")
        counts = {}
        element = None
        vertex_properties = []
        for line in ply:
            words = line.split()
            if words[:1] == ["format"] and words[1] != "ascii":
                sys.exit(f"{source}: only ASCII PLY is supported, not {words[1]}")
            if words[:1] == ["element"]:
                element = words[1]
                counts[element] = int(words[2])
            if words[:1] == ["property"] and element == "vertex":
                vertex_properties.append(words[-1])
            if words[:1] == ["end_header"]:
                break
        if vertex_properties[:3] != ["x", "y", "z"]:
            sys.exit(f"{source}: vertex properties must start with x y z")
        obj.write(f"# converted from {source} by scripts/ply_to_obj.py\n")
        for _ in range(counts["vertex"]):
            x, y, z = ply.readline().split()[:3]
            obj.write(f"v {x} {y} {z}\n")
        for _ in range(counts.get("face", 0)):
            words = ply.readline().split()
            n = int(words[0])
            obj.write("f " + " ".join(str(int(i) + 1) for i in words[1 : n + 1]) + "\n")
    os.replace(target + ".tmp", target)
    return 0


if __name__ == "__main__":
    sys.exit(main())
