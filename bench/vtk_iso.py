#!/usr/bin/python3
"""vtk_iso.py — how soon VTK shows a new isovalue: the same volume, size and
isovalue sweep as `rtrt bench --iso-sweep`, done the way a VTK/ParaView user
gets an isosurface: Flying Edges (vtkFlyingEdges3D, VTK's fastest contouring
filter, multi-threaded) extracts the mesh, then OpenGL draws it.

Each step sets a new isovalue and renders; the time of a step is from the
change to the rendered frame (Render() returns after the buffer swap; the
frame's depth at one pixel is read back once per step, as a screenshot tool would, so the figure
includes the GPU/software rasteriser finishing the frame).

Usage (under an X server; bench/iso_change.sh starts Xvfb):
  /usr/bin/python3 bench/vtk_iso.py RAW NX NY NZ TYPE A B STEPS [SIZE]
TYPE: u8 or u16 (little-endian). Prints one JSON line:
  {"tool": "vtk", "vtk": "9.1.0", "contour_ms": {...}, "render_ms": {...},
   "step_ms": {...}, "triangles_median": N}
"""
import json
import statistics
import sys
import time

import numpy as np
import vtk
from vtk.util import numpy_support


def stats(xs):
    return {"min": round(min(xs), 3), "median": round(statistics.median(xs), 3), "max": round(max(xs), 3)}


def main(argv):
    if len(argv) not in (9, 10):
        sys.stderr.write(__doc__)
        return 2
    path, nx, ny, nz, kind, a, b, steps = argv[1], int(argv[2]), int(argv[3]), int(argv[4]), argv[5], float(argv[6]), float(argv[7]), int(argv[8])
    size = int(argv[9]) if len(argv) == 10 else 512
    dtype = {"u8": np.uint8, "u16": np.dtype("<u2")}[kind]
    voxels = np.fromfile(path, dtype=dtype)
    if voxels.size != nx * ny * nz:
        sys.stderr.write("vtk_iso.py: %s holds %d voxels, not %dx%dx%d\n" % (path, voxels.size, nx, ny, nz))
        return 1
    image = vtk.vtkImageData()
    image.SetDimensions(nx, ny, nz)
    image.SetSpacing(1.0, 1.0, 1.0)
    image.GetPointData().SetScalars(numpy_support.numpy_to_vtk(voxels, deep=False))

    contour = vtk.vtkFlyingEdges3D()
    contour.SetInputData(image)
    contour.ComputeNormalsOn()  # rtrt shades with the gradient too
    contour.SetValue(0, a)
    mapper = vtk.vtkPolyDataMapper()
    mapper.SetInputConnection(contour.GetOutputPort())
    mapper.ScalarVisibilityOff()
    actor = vtk.vtkActor()
    actor.SetMapper(mapper)
    renderer = vtk.vtkRenderer()
    renderer.AddActor(actor)
    window = vtk.vtkRenderWindow()
    window.SetOffScreenRendering(1)
    window.SetSize(size, size)
    window.AddRenderer(renderer)
    window.Render()
    renderer.ResetCamera()
    window.Render()

    contour_ms, render_ms, step_ms, tris = [], [], [], []
    for i in range(steps):
        iso = a + (b - a) * i / max(steps - 1, 1)
        t0 = time.perf_counter()
        contour.SetValue(0, iso)
        contour.Update()
        t1 = time.perf_counter()
        window.Render()
        window.GetZbufferDataAtPoint(size // 2, size // 2)  # one value back: the frame is finished
        t2 = time.perf_counter()
        contour_ms.append((t1 - t0) * 1e3)
        render_ms.append((t2 - t1) * 1e3)
        step_ms.append((t2 - t0) * 1e3)
        tris.append(contour.GetOutput().GetNumberOfCells())
    print(json.dumps({"tool": "vtk", "vtk": vtk.vtkVersion.GetVTKVersion(), "size": size, "steps": steps,
                      "contour_ms": stats(contour_ms), "render_ms": stats(render_ms), "step_ms": stats(step_ms),
                      "triangles_median": int(statistics.median(tris))}))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
