#!/usr/bin/env python3
"""trefoil_mesh.py — writes a tube around the trefoil knot (the mesh of the
built-in room) as OBJ or binary PLY, at any resolution.

    python3 scripts/trefoil_mesh.py OUT.obj [SEGMENTS SIDES]
    python3 scripts/trefoil_mesh.py OUT.ply 4096 128     # 1,048,576 triangles
"""
import math
import struct
import sys


def knot(t):
    return (math.sin(t) + 2 * math.sin(2 * t), math.cos(t) - 2 * math.cos(2 * t), -math.sin(3 * t))


def build(segs, sides, tube=0.42):
    verts, norms = [], []
    for i in range(segs):
        t, h = 2 * math.pi * i / segs, 1e-3
        p, pa, pb = knot(t), knot(t - h), knot(t + h)
        T = [b - a for a, b in zip(pa, pb)]
        lt = math.sqrt(sum(x * x for x in T))
        T = [x / lt for x in T]
        A = [b - 2 * c + a for a, b, c in zip(pa, pb, p)]
        d = sum(x * y for x, y in zip(A, T))
        N = [a - d * t_ for a, t_ in zip(A, T)]
        ln = math.sqrt(sum(x * x for x in N))
        N = [x / ln for x in N]
        B = (T[1] * N[2] - T[2] * N[1], T[2] * N[0] - T[0] * N[2], T[0] * N[1] - T[1] * N[0])
        for k in range(sides):
            phi = 2 * math.pi * k / sides
            n = [math.cos(phi) * a + math.sin(phi) * b for a, b in zip(N, B)]
            verts.append([c + tube * x for c, x in zip(p, n)])
            norms.append(n)
    faces = []
    for i in range(segs):
        for k in range(sides):
            a, b = i * sides + k, i * sides + (k + 1) % sides
            c, d = ((i + 1) % segs) * sides + k, ((i + 1) % segs) * sides + (k + 1) % sides
            faces.append((a, c, b))
            faces.append((b, c, d))
    return verts, norms, faces


def main():
    out = sys.argv[1]
    segs = int(sys.argv[2]) if len(sys.argv) > 2 else 192
    sides = int(sys.argv[3]) if len(sys.argv) > 3 else 16
    verts, norms, faces = build(segs, sides)
    if out.endswith(".obj"):
        with open(out, "w") as f:
            f.write("# trefoil knot tube, %d x %d\n" % (segs, sides))
            for v in verts:
                f.write("v %.6f %.6f %.6f\n" % tuple(v))
            for n in norms:
                f.write("vn %.6f %.6f %.6f\n" % tuple(n))
            for a, b, c in faces:
                f.write("f %d//%d %d//%d %d//%d\n" % (a + 1, a + 1, b + 1, b + 1, c + 1, c + 1))
    else:
        with open(out, "wb") as f:
            f.write(("ply\nformat binary_little_endian 1.0\nelement vertex %d\nproperty float x\nproperty float y\n"
                     "property float z\nproperty float nx\nproperty float ny\nproperty float nz\nelement face %d\n"
                     "property list uchar int vertex_indices\nend_header\n" % (len(verts), len(faces))).encode())
            f.write(b"".join(struct.pack("<6f", *v, *n) for v, n in zip(verts, norms)))
            f.write(b"".join(struct.pack("<B3i", 3, *fc) for fc in faces))


if __name__ == "__main__":
    main()
