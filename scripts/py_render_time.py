"""py_render_time.py — how long rtrt.render of the MRI takes from Python,
beside the frame time `rtrt render` reports for the same image (alternating,
5 of each, medians). Run from the source tree after `make`:
    PYTHONPATH=python python3 scripts/py_render_time.py [SIZE]
"""
import os
import subprocess
import sys
import time

import numpy as np

import rtrt

MRI = os.path.join(os.environ["RTRT_DATA"], "brain.256x256x109") if os.environ.get("RTRT_DATA") else \
    "/usr/share/doc/tachyon/examples/scenes/vol/brain.256x256x109"
side = int(sys.argv[1]) if len(sys.argv) > 1 else 512
mri = np.fromfile(MRI, np.uint8).reshape(109, 256, 256)
t = time.perf_counter()
vol = rtrt.Volume(mri)
tv = time.perf_counter() - t
rtrt.render(vol, iso=50.5, size=(side, side))
py, cli = [], []
for i in range(5):
    t = time.perf_counter()
    rtrt.render(vol, iso=50.5, size=(side, side))
    py.append(time.perf_counter() - t)
    out = subprocess.run(["build/rtrt", "render", MRI, "--dims", "256x256x109", "--iso", "50.5", "--size",
                          "%dx%d" % (side, side), "-o", "/tmp/py_render_time.png"],
                         capture_output=True, text=True, check=True).stdout
    cli.append(float(out.split("frame ")[1].split(" ms")[0]) / 1e3)
py.sort()
cli.sort()
print("rtrt.Volume(mri): %.0f ms; rtrt.render %dx%d: median %.0f ms (min %.0f); rtrt render's frame: median %.0f ms; "
      "%d threads" % (tv * 1e3, side, side, py[2] * 1e3, py[0] * 1e3, cli[2] * 1e3, rtrt._context().threads))
