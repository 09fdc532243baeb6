#!/usr/bin/env python3
"""Writes tests/scenes/smoke.vol: a puff of smoke as a 48^3 density grid in
Mitsuba's .vol format (docs/media.md), for tests/scenes/smoke.toml and the
Mitsuba comparison (tests/reference/compare_mitsuba.py --fog-grid).

A few soft blobs rising in a column, their edges broken up by three octaves
of a smooth periodic noise (sums of sines, so the file is the same on every
machine and the script needs nothing beyond the standard library); values
in [0, 1]. Run from anywhere:

    python3 tests/scenes/make_smoke_vol.py
"""
import math
import os
import struct

N = 48
# Blobs: centre (x, y, z) in the unit cube, radius.
BLOBS = [
    ((0.50, 0.22, 0.50), 0.20),
    ((0.43, 0.42, 0.55), 0.17),
    ((0.58, 0.57, 0.45), 0.15),
    ((0.47, 0.72, 0.52), 0.13),
    ((0.62, 0.33, 0.60), 0.12),
]


def noise(x, y, z):
    s = 0.0
    amp = 0.5
    f = 5.0
    for k in range(3):
        s += amp * math.sin(f * x + 1.7 * k + 2.0 * math.sin(f * 0.7 * z + k)) * math.sin(
            f * y + 0.9 * k + 1.5 * math.cos(f * 0.8 * x)) * math.cos(f * z + 2.3 * k)
        amp *= 0.5
        f *= 2.03
    return s


def density(x, y, z):
    d = -1.0
    for (cx, cy, cz), r in BLOBS:
        q = math.sqrt((x - cx) ** 2 + (y - cy) ** 2 + (z - cz) ** 2) / r
        d = max(d, 1.0 - q)
    d += 0.35 * noise(x, y, z)
    return min(max(d * 2.5, 0.0), 1.0)


def main():
    out = os.path.join(os.path.dirname(os.path.abspath(__file__)), "smoke.vol")
    values = []
    for k in range(N):
        for j in range(N):
            for i in range(N):
                values.append(density((i + 0.5) / N, (j + 0.5) / N, (k + 0.5) / N))
    with open(out, "wb") as f:
        f.write(b"VOL\x03")
        f.write(struct.pack("<5i", 1, N, N, N, 1))
        f.write(struct.pack("<6f", 0.0, 0.0, 0.0, 1.0, 1.0, 1.0))
        f.write(struct.pack(f"<{len(values)}f", *values))
    filled = sum(v > 0 for v in values) / len(values)
    print(f"{out}: {N}^3, max {max(values):.3f}, mean {sum(values) / len(values):.4f}, {filled:.1%} of cells non-zero")


if __name__ == "__main__":
    main()
