#!/usr/bin/python3
"""vtk_dvr.py — direct volume rendering of the MRI: VTK's CPU ray caster
against rtrt, same data, transfer function, sample distance, shading,
camera and image size, alternating run by run.

    xvfb-run -a /usr/bin/python3 bench/vtk_dvr.py build/rtrt [ROUNDS] [FRAMES]

VTK (Debian python3-vtk9): vtkFixedPointVolumeRayCastMapper, 2 threads,
sample distance 0.5 (rtrt's default step: half the 1-unit voxel), no
automatic sample-distance adjustment, trilinear interpolation, shading on
(ambient 0.3, diffuse 0.7, specular 0.2, power 32: rtrt's DVR headlight),
ScalarOpacityUnitDistance 1 (rtrt's unit distance), the transfer function
of rtrt's `mr-default` preset (3D Slicer's MR-Default). The volume is the
raw MRI of Debian's tachyon-doc (u8, 256x256x109), read with numpy and
handed to vtkImageData. The camera is the one rtrt frames a raw volume
with (RTRT_DEFAULT_FOV_DEG 40 from direction (-0.55, -0.25, 0.8), up -y),
given to both. Each round times FRAMES frames of VTK (after 2 untimed ones)
and then `rtrt bench` with the same frames; the least and median frame
times of each side and their ratio are printed. VTK needs an OpenGL
context to show its image, hence xvfb-run; the time is the mapper's CPU
ray casting plus one textured quad.

The same work, and where it differs: both sides take the same samples
(distance 0.5 from the entry, 512x512 rays, trilinear values, the same
transfer-function points, opacity corrected to the unit distance 1) and both
skip blocks the transfer function leaves empty. The shading differs: VTK's
fixed-point caster keeps a per-voxel gradient direction quantised to a
16-bit code and shades from per-frame tables indexed by it (interpolating the
8 corners' table values), composites in 15-bit fixed point in the transfer
function's colour space and stops at remaining opacity 255/32767; rtrt
interpolates the float central-difference gradient per sample, normalises
and shades it, composites in linear light, and by default stops only when no
later sample can move the 8-bit pixel by more than one level (the second rtrt
line uses VTK's stop instead).
"""
import math
import os
import subprocess
import sys
import time

import numpy as np
import vtk

HERE = os.path.dirname(os.path.abspath(__file__))
RTRT = sys.argv[1] if len(sys.argv) > 1 else os.path.join(HERE, "..", "build", "rtrt")
ROUNDS = int(sys.argv[2]) if len(sys.argv) > 2 else 3
FRAMES = int(sys.argv[3]) if len(sys.argv) > 3 else 5
SIZE = 512
THREADS = 2
STEP = 0.5


def data_path():
    d = os.environ.get("RTRT_DATA")
    return os.path.join(d, "brain.256x256x109") if d else "/usr/share/doc/tachyon/examples/scenes/vol/brain.256x256x109"


DIMS = (256, 256, 109)
# rtrt's mr-default preset (src/volume/transfer_function.c)
RGB = [(0, 0, 0, 0), (20, 0.168627, 0, 0), (40, 0.403922, 0.145098, 0.0784314), (120, 0.780392, 0.607843, 0.380392),
       (220, 0.847059, 0.835294, 0.788235), (1024, 1, 1, 1)]
OPACITY = [(0, 0), (20, 0), (40, 0.15), (120, 0.3), (220, 0.375), (1024, 0.5)]


def norm(v):
    l = math.sqrt(sum(x * x for x in v))
    return [x / l for x in v]


def cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def frame_camera(lo, hi, fov, frm, up):
    """rtrt_camera_frame_bounds_from (src/render/camera.c), in Python."""
    c = [(l + h) / 2 for l, h in zip(lo, hi)]
    d = norm(frm)
    u = norm(up)
    right = norm(cross([-x for x in d], u))
    vup = cross(right, [-x for x in d])
    t = math.tan(math.radians(fov) / 2) * 0.92
    dist = 0.0
    for k in range(8):
        p = [(hi[i] if k >> i & 1 else lo[i]) - c[i] for i in range(3)]
        depth = sum(p[i] * d[i] for i in range(3))
        lat = max(abs(sum(p[i] * right[i] for i in range(3))), abs(sum(p[i] * vup[i] for i in range(3))))
        dist = max(dist, depth + lat / t)
    eye = [c[i] + d[i] * dist for i in range(3)]
    return eye, c, vup


def vtk_setup(eye, look, up, fov):
    vox = np.fromfile(data_path(), dtype=np.uint8)
    assert vox.size == DIMS[0] * DIMS[1] * DIMS[2], "unexpected MRI size"
    img = vtk.vtkImageData()
    img.SetDimensions(*DIMS)
    img.SetSpacing(1, 1, 1)
    img.SetOrigin(0, 0, 0)
    from vtk.util import numpy_support
    arr = numpy_support.numpy_to_vtk(vox, deep=True, array_type=vtk.VTK_UNSIGNED_CHAR)
    img.GetPointData().SetScalars(arr)

    ctf = vtk.vtkColorTransferFunction()
    for x, r, g, b in RGB:
        ctf.AddRGBPoint(x, r, g, b)
    otf = vtk.vtkPiecewiseFunction()
    for x, a in OPACITY:
        otf.AddPoint(x, a)
    prop = vtk.vtkVolumeProperty()
    prop.SetColor(ctf)
    prop.SetScalarOpacity(otf)
    prop.SetScalarOpacityUnitDistance(1.0)
    prop.SetInterpolationTypeToLinear()
    prop.ShadeOn()
    prop.SetAmbient(0.3)
    prop.SetDiffuse(0.7)
    prop.SetSpecular(0.2)
    prop.SetSpecularPower(32)

    vtk.vtkMultiThreader.SetGlobalMaximumNumberOfThreads(THREADS)
    mapper = vtk.vtkFixedPointVolumeRayCastMapper()
    mapper.SetInputData(img)
    mapper.SetNumberOfThreads(THREADS)
    mapper.AutoAdjustSampleDistancesOff()
    mapper.SetSampleDistance(STEP)
    mapper.SetImageSampleDistance(1.0)

    volume = vtk.vtkVolume()
    volume.SetMapper(mapper)
    volume.SetProperty(prop)
    ren = vtk.vtkRenderer()
    ren.SetBackground(0, 0, 0)
    ren.AddVolume(volume)
    win = vtk.vtkRenderWindow()
    win.SetOffScreenRendering(1)
    win.SetSize(SIZE, SIZE)
    win.AddRenderer(ren)
    cam = ren.GetActiveCamera()
    cam.SetPosition(*eye)
    cam.SetFocalPoint(*look)
    cam.SetViewUp(*up)
    cam.SetViewAngle(fov)
    ren.ResetCameraClippingRange()
    return win, cam, ren


def vtk_frames(win, cam, ren, n):
    times = []
    for k in range(n):
        cam.Modified()  # a new frame each time, as rtrt bench renders one
        t = time.perf_counter()
        win.Render()
        times.append((time.perf_counter() - t) * 1e3)
    return times


def rtrt_frames(eye, look, up, fov, n, extra=()):
    cmd = [RTRT, "bench", data_path(), "--dims", "%dx%dx%d" % DIMS, "--dvr", "--tf", "mr-default", "--step",
           str(STEP), "--size", "%dx%d" % (SIZE, SIZE), "--threads", str(THREADS), "--frames", str(n), "--warmup",
           "2", "--eye", ",".join("%.6f" % x for x in eye), "--look", ",".join("%.6f" % x for x in look), "--up",
           ",".join("%.6f" % x for x in up), "--fov", str(fov), "--json"] + list(extra)
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    import json
    j = json.loads(out)
    return j


def main():
    lo = [0, 0, 0]
    hi = [DIMS[0] - 1, DIMS[1] - 1, DIMS[2] - 1]
    fov = 40.0
    eye, look, up = frame_camera(lo, hi, fov, [-0.55, -0.25, 0.8], [0, -1, 0])
    win, cam, ren = vtk_setup(eye, look, up, fov)
    vtk_frames(win, cam, ren, 2)  # gradients, tables, first frame
    if os.environ.get("VTK_DVR_PNG"):
        w2i = vtk.vtkWindowToImageFilter()
        w2i.SetInput(win)
        w2i.Update()
        wr = vtk.vtkPNGWriter()
        wr.SetFileName(os.environ["VTK_DVR_PNG"])
        wr.SetInputConnection(w2i.GetOutputPort())
        wr.Write()
    print("camera: --eye %s --look %s --up %s --fov %g" % (",".join("%.3f" % x for x in eye),
                                                           ",".join("%.3f" % x for x in look),
                                                           ",".join("%.3f" % x for x in up), fov))
    # rtrt twice a round: its own early termination (no pixel changes by more
    # than one level) and VTK's (stop at opacity 1 - 255/32767, the fixed-point
    # caster's REMAININGOPACITY < 0xff)
    sides = [("rtrt", ()), ("rtrt --early-stop 0.99222", ("--early-stop", "0.99222"))]
    v_all, r_all = [], {name: [] for name, _ in sides}
    for rnd in range(ROUNDS):
        v = vtk_frames(win, cam, ren, FRAMES)
        v_all += v
        line = "round %d: VTK min %.1f ms median %.1f ms" % (rnd + 1, min(v), sorted(v)[len(v) // 2])
        for name, extra in sides:
            j = rtrt_frames(eye, look, up, fov, FRAMES, extra)
            r_min, r_med = j["frame_ms"]["min"], j["frame_ms"]["median"]
            r_all[name].append(r_min)
            line += " | %s min %.1f median %.1f (VTK/rtrt %.2f)" % (name, r_min, r_med, min(v) / r_min)
        print(line)
    for name, _ in sides:
        print("overall: VTK least %.1f ms, %s least %.1f ms: VTK / rtrt = %.2f (%d threads, %dx%d)" %
              (min(v_all), name, min(r_all[name]), min(v_all) / min(r_all[name]), THREADS, SIZE, SIZE))


if __name__ == "__main__":
    main()
