#!/usr/bin/env python3
"""Writes the hand-made broken glTF files of tests/bad-input/gltf/ (one problem each, modelled
on the deliberately broken files of assimp's test set). Run from anywhere: python3 make.py"""
import base64, json, os, struct

here = os.path.dirname(os.path.abspath(__file__))

def triangle(positions=((0, 0, 0), (1, 0, 0), (0, 1, 0)), indices=(0, 1, 2)):
    pos = b"".join(struct.pack("<3f", *p) for p in positions)
    idx = struct.pack("<%dH" % len(indices), *indices)
    idx += b"\0" * (-len(idx) % 4)
    data = pos + idx
    return {
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        "buffers": [{"byteLength": len(data),
                     "uri": "data:application/octet-stream;base64," + base64.b64encode(data).decode()}],
        "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": len(pos)},
                        {"buffer": 0, "byteOffset": len(pos), "byteLength": len(idx)}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": len(positions), "type": "VEC3",
                       "min": [0, 0, 0], "max": [1, 1, 0]},
                      {"bufferView": 1, "componentType": 5123, "count": len(indices), "type": "SCALAR"}],
    }

def write(name, doc):
    with open(os.path.join(here, name), "w") as f:
        json.dump(doc, f, indent=1)

d = triangle(); d["extensionsUsed"] = d["extensionsRequired"] = ["KHR_draco_mesh_compression"]
write("required-draco.gltf", d)
d = triangle(); d["extensionsUsed"] = d["extensionsRequired"] = ["EXT_meshopt_compression"]
write("required-meshopt.gltf", d)
write("index-out-of-range.gltf", triangle(indices=(0, 1, 7)))
d = triangle(); d["nodes"] = [{"mesh": 0, "children": [0]}]
write("recursive-nodes.gltf", d)
d = triangle(); d["buffers"][0]["uri"] = "missing.bin"
write("missing-bin.gltf", d)
d = triangle(); d["scene"] = "hello"
write("scene-wrong-type.gltf", d)
write("nan-position.gltf", triangle(positions=((0, 0, 0), (float("nan"), 0, 0), (0, 1, 0))))
d = triangle(); d["accessors"][0]["count"] = 30
write("accessor-past-its-view.gltf", d)
d = triangle(); d["accessors"][0]["componentType"] = 5121
write("position-of-bytes.gltf", d)
d = triangle(); d["bufferViews"][1]["byteLength"] = 4000
write("view-past-its-buffer.gltf", d)
d = triangle(); d["buffers"][0]["uri"] = "data:application/octet-stream;base64,@@@@"
write("bad-base64.gltf", d)
d = triangle(); d["nodes"][0]["matrix"] = [1e39] * 16
write("huge-matrix.gltf", d)
with open(os.path.join(here, "truncated.glb"), "wb") as f:
    f.write(b"glTF" + struct.pack("<II", 2, 1000) + b"\x10\0\0\0JSON{")
# each of these made the gltf crate panic before glint checked it first
d = triangle(); d["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = 9
write("position-accessor-missing.gltf", d)
d = triangle(); d["images"] = [{"bufferView": 0}]
write("image-view-without-mime-type.gltf", d)
d = triangle(); d["cameras"] = [{"type": "orthographic", "perspective": {"yfov": 1, "znear": 0.1}}]
write("camera-type-mismatch.gltf", d)
