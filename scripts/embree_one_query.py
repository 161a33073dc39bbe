#!/usr/bin/env python3
"""Builds an Embree scene and traces every ray once with one query, for instruction counts.

  valgrind --tool=callgrind --branch-sim=yes \
      python3 scripts/embree_one_query.py MESH.raw RAYS.bin INTERSECT

Run at two ray counts (`glint bench MESH --rays N --dump-rays RAYS.bin`): the difference of the
two totals over the difference in rays is Embree's cost per ray, without the start-up, numpy and
the build. The query is INTERSECT (rtcIntersect1) or OCCLUDED (rtcOccluded1).
"""

import sys

from embree_bench import load_mesh, load_rays, mesh_scene


def main():
    positions, indices = load_mesh(sys.argv[1])
    origins, directions = load_rays(sys.argv[2])
    scene = mesh_scene(positions, indices)
    scene.run(origins[:1], directions[:1])  # the build
    scene.run(origins, directions, query=sys.argv[3])


if __name__ == "__main__":
    main()
