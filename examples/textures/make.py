#!/usr/bin/env python3
"""Writes the small images of examples/environment.toml and examples/textured.toml, so that no
large binary is committed and each can be re-made exactly (standard library only):

    python3 examples/textures/make.py

- sky.hdr (128 × 64 Radiance RGBE, 32 KB): an equirectangular clear sky with glint's conventions
  (top row the zenith, the centre column facing −Z): a blue gradient, a bright haze at the
  horizon, a dark ground and a sun 35° high towards +X −Z with radiance ~400 in one or two texels.
- crate.png (64 × 64 sRGB): a wooden crate face (frame, a diagonal brace, grain), the map_Kd of
  meshes/crate.mtl.
- tiles.png (32 × 32 sRGB): terracotta floor tiles with pale grout, a TOML image texture.
"""

import math
import os
import random
import struct
import zlib

HERE = os.path.dirname(os.path.abspath(__file__))


def write_atomic(name, data):
    path = os.path.join(HERE, name)
    with open(path + ".tmp", "wb") as f:
        f.write(data)
    os.replace(path + ".tmp", path)


def png(width, height, rows):
    """8-bit RGB PNG from rows of (r, g, b) tuples."""
    raw = b"".join(b"\x00" + bytes(c for px in row for c in px) for row in rows)

    def chunk(kind, body):
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))

    header = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    return (
        b"\x89PNG\r\n\x1a\n"
        + chunk(b"IHDR", header)
        + chunk(b"IDAT", zlib.compress(raw, 9))
        + chunk(b"IEND", b"")
    )


def rgbe(r, g, b):
    m = max(r, g, b)
    if m < 1e-32:
        return bytes((0, 0, 0, 0))
    mantissa, exponent = math.frexp(m)
    scale = mantissa * 256.0 / m
    return bytes((int(r * scale), int(g * scale), int(b * scale), exponent + 128))


def sky():
    width, height = 128, 64
    sun_elevation, sun_azimuth = math.radians(35), math.radians(50)  # azimuth from −Z towards +X
    sun = (
        math.cos(sun_elevation) * math.sin(sun_azimuth),
        math.sin(sun_elevation),
        -math.cos(sun_elevation) * math.cos(sun_azimuth),
    )
    out = bytearray(b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n")
    out += f"-Y {height} +X {width}\n".encode()
    for j in range(height):
        theta = (j + 0.5) / height * math.pi
        for i in range(width):
            phi = ((i + 0.5) / width - 0.5) * 2 * math.pi
            d = (math.sin(theta) * math.sin(phi), math.cos(theta), -math.sin(theta) * math.cos(phi))
            up = d[1]
            if up >= 0:
                t = 1 - up
                colour = [0.25 + 0.75 * t**4, 0.45 + 0.5 * t**4, 1.0 - 0.1 * t**4]
                colour = [c * 0.9 for c in colour]
            else:
                colour = [0.18, 0.16, 0.14]
            cos_sun = sum(a * b for a, b in zip(d, sun))
            # a sun of about 5° across: one or two texels of this map
            if cos_sun > math.cos(math.radians(2.6)):
                colour = [400.0, 380.0, 340.0]
            else:
                glow = max(cos_sun, 0) ** 64
                colour = [c + g for c, g in zip(colour, (1.5 * glow, 1.3 * glow, 1.0 * glow))]
            out += rgbe(*colour)
    write_atomic("sky.hdr", bytes(out))


def crate():
    size = 64
    rng = random.Random(7)
    grain = [rng.uniform(-1, 1) for _ in range(size)]
    rows = []
    for y in range(size):
        row = []
        for x in range(size):
            frame = x < 7 or x >= size - 7 or y < 7 or y >= size - 7
            brace = abs(x - y) < 5
            plank = (y // 11) % 2
            base = (150, 100, 55) if frame or brace else ((175, 125, 70) if plank else (165, 115, 62))
            g = grain[(x if frame and (y < 7 or y >= size - 7) else y) % size]
            shade = 1 + 0.08 * g + 0.05 * math.sin((x + 2 * y) * 0.7)
            if frame or brace:
                edge = x in (6, size - 7) or y in (6, size - 7) or abs(x - y) == 4
                shade *= 0.7 if edge else 0.85
            row.append(tuple(max(0, min(255, int(c * shade))) for c in base))
        rows.append(row)
    write_atomic("crate.png", png(size, size, rows))


def tiles():
    size = 32
    rng = random.Random(3)
    tone = [[rng.uniform(0.85, 1.1) for _ in range(2)] for _ in range(2)]
    rows = []
    for y in range(size):
        row = []
        for x in range(size):
            if x % 16 in (0, 15) or y % 16 in (0, 15):
                row.append((215, 205, 190))
            else:
                t = tone[y // 16][x // 16]
                row.append(tuple(int(min(255, c * t)) for c in (190, 95, 60)))
        rows.append(row)
    write_atomic("tiles.png", png(size, size, rows))


if __name__ == "__main__":
    sky()
    crate()
    tiles()
