# SPDX-License-Identifier: BSD-3-Clause
"""A PNG reader in NumPy and zlib alone, enough for depth images: 8- or 16-bit, grey, grey with
alpha, RGB or RGBA, not interlaced. handpose itself reads no files (it takes arrays); this is
what the examples, the tests and the benchmarks load the real frames with."""
import struct
import zlib
from pathlib import Path

import numpy as np

CHANNELS = {0: 1, 2: 3, 4: 2, 6: 4}  # PNG colour type -> samples per pixel


def _unfilter(raw, h, stride, bpp):
    rows, prev = [], bytearray(stride)
    for y in range(h):
        f = raw[y * (stride + 1)]
        line = bytearray(raw[y * (stride + 1) + 1 : (y + 1) * (stride + 1)])
        if f == 2:
            line = bytearray(((np.frombuffer(line, np.uint8).astype(np.uint16) + np.frombuffer(prev, np.uint8)) & 255).astype(np.uint8))
        elif f != 0:
            for i in range(stride):
                a = line[i - bpp] if i >= bpp else 0
                b, c = prev[i], prev[i - bpp] if i >= bpp else 0
                if f == 1:
                    line[i] = (line[i] + a) & 255
                elif f == 3:
                    line[i] = (line[i] + (a + b) // 2) & 255
                elif f == 4:
                    p = a + b - c
                    pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                    line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
                else:
                    raise ValueError(f"unknown PNG row filter {f}")
        rows.append(bytes(line))
        prev = line
    return b"".join(rows)


def read_png(path):
    """The image as an (H, W) array (grey) or (H, W, C): uint8 or uint16 (big-endian samples
    made native)."""
    data = Path(path).read_bytes()
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        raise ValueError(f"{path}: not a PNG file")
    pos, idat, header = 8, [], None
    while pos + 8 <= len(data):
        n, kind = struct.unpack(">I4s", data[pos : pos + 8])
        body = data[pos + 8 : pos + 8 + n]
        if kind == b"IHDR":
            header = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat.append(body)
        pos += 12 + n
    if header is None:
        raise ValueError(f"{path}: no IHDR chunk")
    w, h, depth, colour, _, _, interlace = header
    if depth not in (8, 16) or colour not in CHANNELS or interlace != 0:
        raise ValueError(f"{path}: {depth}-bit colour type {colour} (interlace {interlace}) is not read")
    channels, size = CHANNELS[colour], depth // 8
    raw = zlib.decompress(b"".join(idat))
    pixels = _unfilter(raw, h, w * channels * size, channels * size)
    image = np.frombuffer(pixels, dtype=">u2" if size == 2 else np.uint8).reshape(h, w, channels)
    image = image.astype(np.uint16 if size == 2 else np.uint8)
    return image[:, :, 0] if channels == 1 else image


def read_depth_mm(path, encoding="u16"):
    """A depth image in millimetres as uint16: 'u16' (16-bit grey) or 'nyu' (the NYU hand
    dataset's 8-bit RGB, depth = G * 256 + B)."""
    image = read_png(path)
    if encoding == "nyu":
        return (image[:, :, 1].astype(np.uint16) << 8) | image[:, :, 2]
    if image.ndim != 2 or image.dtype != np.uint16:
        raise ValueError(f"{path}: not a 16-bit grey depth image")
    return image
