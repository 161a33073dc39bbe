import struct
import subprocess
import sys
import zlib


def ppm(path):
    d = subprocess.run(["convert", path, "ppm:-"], capture_output=True, check=True).stdout
    parts = d.split(maxsplit=4)
    assert parts[0] == b"P6"
    w, h = int(parts[1]), int(parts[2])
    return w, h, parts[4][: w * h * 3]


def write_png(path, w, h, rgb):
    raw = b"".join(b"\0" + rgb[y * w * 3 : (y + 1) * w * 3] for y in range(h))

    def chunk(t, data):
        c = t + data
        return struct.pack(">I", len(data)) + c + struct.pack(">I", zlib.crc32(c))

    png = (
        b"\x89PNG\r\n\x1a\n"
        + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
        + chunk(b"IDAT", zlib.compress(raw, 9))
        + chunk(b"IEND", b"")
    )
    with open(path, "wb") as f:
        f.write(png)


out, cols, files = sys.argv[1], int(sys.argv[2]), sys.argv[3:]
imgs = [ppm(f) for f in files]
w, h = imgs[0][0], imgs[0][1]
rows = (len(imgs) + cols - 1) // cols
W, H = cols * w, rows * h
buf = bytearray(W * H * 3)
for k, (iw, ih, data) in enumerate(imgs):
    assert (iw, ih) == (w, h), files[k]
    ox, oy = (k % cols) * w, (k // cols) * h
    for y in range(h):
        buf[((oy + y) * W + ox) * 3 : ((oy + y) * W + ox + w) * 3] = data[
            y * w * 3 : (y + 1) * w * 3
        ]
write_png(out, W, H, bytes(buf))
