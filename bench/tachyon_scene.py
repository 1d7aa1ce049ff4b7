#!/usr/bin/env python3
"""tachyon_scene.py — a Tachyon scene of triangles (Debian tachyon-doc's
examples/scenes/tetra.dat: 4,096 triangles, one texture, one light) as an OBJ
and an rtrt scene file with the same triangles, camera and light, so the two
renderers can be timed on the same picture (bench/tachyon_compare.sh).

    python3 bench/tachyon_scene.py tetra.dat OUTDIR   # writes OUTDIR/tetra.obj, OUTDIR/tetra.json

Tachyon's camera: CENTER (the eye), VIEWDIR, UPDIR, ZOOM z: the image plane
at distance 1 spans 1/z across (Tachyon's default frustum of -0.5..0.5), so
the vertical field of view of a square image is 2 atan(0.5 / z). Tachyon's
image is the mirror of a right-handed camera's, so x is negated throughout
(triangles, eye, directions, light): the same triangles, seen as Tachyon
shows them.
"""
import json
import math
import os
import sys


def parse(path):
    words = open(path).read().split()
    cam, tris, light, res, color = {}, [], None, (512, 512), (1, 1, 1)
    i = 0
    while i < len(words):
        w = words[i]
        if w == "RESOLUTION":
            res = (int(words[i + 1]), int(words[i + 2]))
            i += 3
        elif w in ("CENTER", "VIEWDIR", "UPDIR") and "light_pending" not in cam:
            cam[w] = [float(x) for x in words[i + 1:i + 4]]
            i += 4
        elif w == "ZOOM":
            cam["ZOOM"] = float(words[i + 1])
            i += 2
        elif w == "LIGHT":
            # LIGHT CENTER x y z RAD r COLOR r g b
            light = [float(x) for x in words[i + 2:i + 5]]
            i += 5
        elif w == "COLOR" and len(tris) == 0:
            color = tuple(float(x) for x in words[i + 1:i + 4])
            i += 4
        elif w == "TRI":
            v = [[float(x) for x in words[i + 2 + 4 * k:i + 5 + 4 * k]] for k in range(3)]
            tris.append(v)
            i += 14  # TRI V0 x y z V1 x y z V2 x y z texname
        else:
            i += 1
    return cam, tris, light, res, color


def main():
    src, out = sys.argv[1], sys.argv[2]
    cam, tris, light, res, color = parse(src)
    mirror = lambda v: [-v[0], v[1], v[2]]
    tris = [[mirror(v) for v in t] for t in tris]
    light = mirror(light)
    for k in ("CENTER", "VIEWDIR", "UPDIR"):
        cam[k] = mirror(cam[k])
    os.makedirs(out, exist_ok=True)
    name = os.path.splitext(os.path.basename(src))[0]
    with open(os.path.join(out, name + ".obj"), "w") as f:
        f.write("# %d triangles of %s\n" % (len(tris), os.path.basename(src)))
        for t in tris:
            for v in t:
                f.write("v %r %r %r\n" % tuple(v))
        for k in range(len(tris)):
            f.write("f %d %d %d\n" % (3 * k + 1, 3 * k + 2, 3 * k + 3))
    eye, d = cam["CENTER"], cam["VIEWDIR"]
    fov = math.degrees(2 * math.atan(0.5 / cam.get("ZOOM", 1.0)))
    scene = {
        "camera": {"eye": eye, "look": [eye[k] + d[k] for k in range(3)], "up": cam["UPDIR"], "fov": fov},
        "render": {"size": list(res), "spp": 1, "background": [0, 0, 0]},
        "materials": {"tex": {"type": "diffuse", "color": list(color)}},
        "lights": [{"type": "point", "position": light, "color": [0.5, 0.5, 0.5]}],
        "objects": [{"type": "mesh", "file": name + ".obj", "material": "tex"}],
    }
    with open(os.path.join(out, name + ".json"), "w") as f:
        json.dump(scene, f, indent=1)
    print("%s: %d triangles, %dx%d, fov %.2f" % (name, len(tris), res[0], res[1], fov))


if __name__ == "__main__":
    main()
