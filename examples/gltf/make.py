#!/usr/bin/env python3
"""Writes examples/gltf/tiles.gltf: a checker-textured floor (an embedded 8x8 PNG, nearest
filtering, repeated 4x by KHR_texture_transform), a gold metal cube and a glass cube sharing one
mesh, a spot light and a camera. Run: python3 make.py"""
import base64, json, os, struct, zlib

def png(w, h, rows):
    raw = b"".join(b"\0" + bytes(r) for r in rows)
    def chunk(t, d):
        return struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d) & 0xffffffff)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))

rows = [sum(([200, 190, 170] if (x + y) % 2 == 0 else [60, 70, 90] for x in range(8)), [])
        for y in range(8)]
image = png(8, 8, rows)

# floor: a 6x6 quad in y = 0 (normal +Y), uv 0..1
floor_p = [(-3, 0, -3), (3, 0, -3), (3, 0, 3), (-3, 0, 3)]
floor_uv = [(0, 0), (1, 0), (1, 1), (0, 1)]
floor_i = [0, 2, 1, 0, 3, 2]
# cube: 24 vertices, flat faces, side 1, centred at the origin
cube_p, cube_i = [], []
for axis in range(3):
    for sign in (-1, 1):
        base = len(cube_p)
        u, v = [(a) for a in range(3) if a != axis]
        for du, dv in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
            p = [0.0, 0.0, 0.0]
            p[axis] = 0.5 * sign
            p[u] = 0.5 * du
            p[v] = 0.5 * dv
            cube_p.append(tuple(p))
        quad = [0, 1, 2, 0, 2, 3] if (sign > 0) == (axis != 1) else [0, 2, 1, 0, 3, 2]
        cube_i += [base + k for k in quad]

def f32s(vals): return b"".join(struct.pack("<f", x) for v in vals for x in v)
def u16s(vals):
    b = struct.pack("<%dH" % len(vals), *vals)
    return b + b"\0" * (-len(b) % 4)

parts = [f32s(floor_p), f32s(floor_uv), u16s(floor_i), f32s(cube_p), u16s(cube_i)]
views, offset = [], 0
for p in parts:
    views.append({"buffer": 0, "byteOffset": offset, "byteLength": len(p)})
    offset += len(p)
data = b"".join(parts)
def bounds(ps): return [min(p[k] for p in ps) for k in range(3)], [max(p[k] for p in ps) for k in range(3)]
(fmin, fmax), (cmin, cmax) = bounds(floor_p), bounds(cube_p)
doc = {
    "asset": {"version": "2.0", "generator": "glint examples/gltf/make.py"},
    "extensionsUsed": ["KHR_lights_punctual", "KHR_texture_transform", "KHR_materials_transmission",
                       "KHR_materials_ior"],
    "extensions": {"KHR_lights_punctual": {"lights": [
        {"type": "spot", "intensity": 60, "spot": {"innerConeAngle": 0.45, "outerConeAngle": 0.7}},
        {"type": "directional", "intensity": 0.6, "color": [0.8, 0.85, 1.0]}]}},
    "scene": 0,
    "scenes": [{"nodes": [0, 1, 2, 3, 4, 5]}],
    "nodes": [
        {"name": "floor", "mesh": 0},
        {"name": "gold cube", "mesh": 1, "translation": [-0.9, 0.5, 0], "rotation": [0, 0.3826834, 0, 0.9238795]},
        {"name": "glass cube", "mesh": 2, "translation": [0.9, 0.6, 0.3], "scale": [1.2, 1.2, 1.2]},
        {"name": "camera", "camera": 0, "translation": [0, 2.2, 5.5], "rotation": [-0.1830127, 0, 0, 0.9831055]},
        {"name": "spot", "translation": [0, 4, 1], "rotation": [-0.7071068, 0, 0, 0.7071068],
         "extensions": {"KHR_lights_punctual": {"light": 0}}},
        {"name": "sky", "rotation": [-0.3535534, 0.3535534, 0.1464466, 0.8535534],
         "extensions": {"KHR_lights_punctual": {"light": 1}}},
    ],
    "cameras": [{"type": "perspective", "perspective": {"yfov": 0.7, "aspectRatio": 1.5, "znear": 0.1}}],
    "materials": [
        {"name": "tiles", "pbrMetallicRoughness": {"metallicFactor": 0, "roughnessFactor": 0.9,
          "baseColorTexture": {"index": 0, "extensions": {"KHR_texture_transform": {"scale": [4, 4]}}}}},
        {"name": "gold", "pbrMetallicRoughness": {"baseColorFactor": [1.0, 0.78, 0.34, 1], "metallicFactor": 1, "roughnessFactor": 0.3}},
        {"name": "glass", "pbrMetallicRoughness": {"baseColorFactor": [0.9, 1.0, 0.95, 1], "metallicFactor": 0, "roughnessFactor": 0},
         "extensions": {"KHR_materials_transmission": {"transmissionFactor": 1}, "KHR_materials_ior": {"ior": 1.5}}},
    ],
    "meshes": [
        {"name": "floor", "primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "indices": 2, "material": 0}]},
        {"name": "gold cube", "primitives": [{"attributes": {"POSITION": 3}, "indices": 4, "material": 1}]},
        {"name": "glass cube", "primitives": [{"attributes": {"POSITION": 3}, "indices": 4, "material": 2}]},
    ],
    "textures": [{"sampler": 0, "source": 0}],
    "samplers": [{"magFilter": 9728, "wrapS": 10497, "wrapT": 10497}],
    "images": [{"uri": "data:image/png;base64," + base64.b64encode(image).decode()}],
    "buffers": [{"byteLength": len(data), "uri": "data:application/octet-stream;base64," + base64.b64encode(data).decode()}],
    "bufferViews": views,
    "accessors": [
        {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": fmin, "max": fmax},
        {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC2"},
        {"bufferView": 2, "componentType": 5123, "count": 6, "type": "SCALAR"},
        {"bufferView": 3, "componentType": 5126, "count": 24, "type": "VEC3", "min": cmin, "max": cmax},
        {"bufferView": 4, "componentType": 5123, "count": 36, "type": "SCALAR"},
    ],
}
with open(os.path.join(os.path.dirname(os.path.abspath(__file__)), "tiles.gltf"), "w") as f:
    json.dump(doc, f, indent=1)
