#!/usr/bin/env python3
"""make_series.py OUT STEPS X0 DX: a 4-D NIfTI-1 of STEPS steps of a 24^3
u8 ball (200 at the centre, falling by 25 a voxel) whose centre moves along
x: at X0 + DX * step, 12, 12. Every step is its own picture; the viewer and
animation tests step through it."""
import math
import struct
import sys

out, T, x0, dx = sys.argv[1], int(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4])
N = 24
h = bytearray(348)
struct.pack_into("<i", h, 0, 348)
struct.pack_into("<8h", h, 40, 4, N, N, N, T, 1, 1, 1)
struct.pack_into("<hh", h, 70, 2, 8)
struct.pack_into("<8f", h, 76, 1, 1, 1, 1, 1, 1, 1, 1)
struct.pack_into("<f", h, 108, 352)
h[344:348] = b"n+1\0"
vox = bytes(max(0, min(255, int(200 - 25 * math.dist((x, y, z), (x0 + dx * k, 12, 12)))))
            for k in range(T) for z in range(N) for y in range(N) for x in range(N))
open(out, "wb").write(bytes(h) + b"\0" * 4 + vox)
