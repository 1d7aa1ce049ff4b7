"""The rtrt Python module (python/rtrt) against the tool, run by ctest (python.*).

Environment (tests/tests.cmake sets it): RTRT_LIBRARY, the build's librtrt.so;
RTRT_TOOL, the build's rtrt; RTRT_MRI_FILE, the MRI of Debian's tachyon-doc.
"""
import os
import re
import subprocess
import time

import numpy as np
import pytest

import rtrt

TOOL = os.environ["RTRT_TOOL"]
MRI = os.environ["RTRT_MRI_FILE"]
SRC = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")


@pytest.fixture(scope="module")
def mri():
    if not os.path.exists(MRI):
        pytest.skip("no MRI (Debian tachyon-doc): " + MRI)
    return np.fromfile(MRI, dtype=np.uint8).reshape(109, 256, 256)  # [z, y, x], x fastest


def tool_png(tmp_path, name, *args):
    out = str(tmp_path / (name + ".png"))
    subprocess.run([TOOL, "render", *args, "--threads", "2", "--quiet", "-o", out], check=True)
    return open(out, "rb").read()


def py_png(tmp_path, name, img):
    out = str(tmp_path / (name + ".png"))
    rtrt.write_image(out, img)
    return open(out, "rb").read()


def colours(img):
    return len(np.unique(img.reshape(-1, 4), axis=0))


def test_version():
    assert re.fullmatch(r"\d+\.\d+\.\d+", rtrt.version())
    out = subprocess.run([TOOL, "--version"], check=True, capture_output=True, text=True).stdout
    assert "librtrt %s" % rtrt.version() in out


@pytest.mark.parametrize("mode", ["iso", "mip", "mip_step", "two_iso_spp"])
def test_mri_from_numpy_is_the_tools_image(mri, tmp_path, mode):
    """The MRI as a numpy array renders bit for bit the tool's image of the file."""
    vol = rtrt.Volume(mri)
    assert not vol.copied  # C order, x fastest: handed over as it is
    assert vol.dims == (256, 256, 109) and vol.range == (0.0, 255.0)
    if mode == "iso":
        img = rtrt.render(vol, iso=50.5, size=(96, 80), threads=2)
        cli = tool_png(tmp_path, "cli", MRI, "--dims", "256x256x109", "--iso", "50.5", "--size", "96x80")
    elif mode == "mip":
        img = rtrt.render(vol, mip=True, window=(12, 200), size=(64, 64), threads=2)
        cli = tool_png(tmp_path, "cli", MRI, "--dims", "256x256x109", "--mip", "--window", "12,200", "--size", "64x64")
    elif mode == "mip_step":
        img = rtrt.render(vol, mip=True, window=(12, 200), size=(64, 64), threads=2, mip_step=0.75)
        cli = tool_png(tmp_path, "cli", MRI, "--dims", "256x256x109", "--mip", "--window", "12,200", "--size", "64x64",
                       "--mip-step", "0.75")
        assert cli != tool_png(tmp_path, "exact", MRI, "--dims", "256x256x109", "--mip", "--window", "12,200", "--size",
                               "64x64")
        with pytest.raises(rtrt.Error, match="mip_step"):
            rtrt.render(vol, mip=True, size=(8, 8), threads=1, mip_step=0.001)
    else:
        img = rtrt.render(vol, iso=(40.5, 90.5), iso_opacity=(0.4, 1), size=(48, 48), threads=2, spp=3,
                          camera={"fov": 30})
        cli = tool_png(tmp_path, "cli", MRI, "--dims", "256x256x109", "--iso", "40.5,90.5", "--iso-opacity", "0.4,1",
                       "--size", "48x48", "--spp", "3", "--fov", "30")
    assert img.shape[2] == 4 and img.dtype == np.uint8
    assert colours(img) > 50  # a picture, not a flat fill
    assert py_png(tmp_path, "py", img) == cli


def test_memory_orders_and_strides_give_the_same_image(mri):
    vol = rtrt.Volume(mri)
    ref = rtrt.render(vol, iso=50.5, size=(64, 64), threads=2)
    f = np.asfortranarray(mri)  # z fastest: numpy copies it to x fastest
    vf = rtrt.Volume(f)
    assert vf.copied
    wide = np.zeros((109, 256, 512), dtype=np.uint8)
    wide[:, :, ::2] = mri
    strided = wide[:, :, ::2]  # every other byte along x
    assert not strided.flags.c_contiguous
    vs = rtrt.Volume(strided)
    # [x, y, z] as nibabel gives it, Fortran-ordered: x fastest, no copy
    xyz = np.asfortranarray(mri.transpose(2, 1, 0))
    vx = rtrt.Volume(xyz, axes="xyz")
    assert not vx.copied
    for v in (vf, vs, vx):
        assert v.dims == (256, 256, 109)
        assert np.array_equal(rtrt.render(v, iso=50.5, size=(64, 64), threads=2), ref)
    # thread counts do not change a pixel
    assert np.array_equal(rtrt.render(vol, iso=50.5, size=(64, 64), threads=1), ref)


def test_voxel_types(mri):
    ref = rtrt.render(rtrt.Volume(mri), iso=50.5, size=(48, 48), threads=2)
    for dt in (np.uint16, np.int16, np.int32, np.uint32, np.float32, np.float64, np.dtype(">u2")):
        v = rtrt.Volume(mri.astype(dt))
        assert v.range == (0.0, 255.0)
        assert np.array_equal(rtrt.render(v, iso=50.5, size=(48, 48), threads=2), ref), dt
    small = (mri[::4, ::4, ::4].astype(np.int16) - 128).astype(np.int8)
    assert rtrt.Volume(small).range == (float(small.min()), float(small.max())) == (-128.0, 45.0)
    with pytest.raises(TypeError, match="float64"):
        rtrt.Volume(mri.astype(np.complex64))
    with pytest.raises(ValueError, match="3-D"):
        rtrt.Volume(mri[0])


def test_errors_carry_the_librarys_message(tmp_path):
    with pytest.raises(rtrt.Error, match="dimensions 4x4x1") as e:
        rtrt.Volume(np.zeros((1, 4, 4), dtype=np.uint8))
    assert e.value.status == "invalid argument"
    missing = str(tmp_path / "missing.json")
    with pytest.raises(rtrt.Error, match=re.escape(missing) + ": cannot open") as e:
        rtrt.Scene.load(missing)
    assert e.value.status == "input/output error"
    with pytest.raises(rtrt.Error, match="missing.nrrd"):
        rtrt.Volume.load(str(tmp_path / "missing.nrrd"))
    bad = tmp_path / "bad.json"
    bad.write_text('{"objects": [{"type": "sphere", "center": [0, 0, 0]}]}\n')
    with pytest.raises(rtrt.Error, match="bad.json:1"):
        rtrt.Scene.load(str(bad))
    s = rtrt.Scene()
    with pytest.raises(rtrt.Error, match="material 7 does not exist"):
        s.sphere((0, 0, 0), 1, material=7)
    with pytest.raises(rtrt.Error, match="radius"):
        s.sphere((0, 0, 0), -1)
    with pytest.raises(TypeError):
        rtrt.render("not a scene")


def test_scene_from_python_objects():
    """A red sphere seen head on: the centre pixel is red, its depth and normal analytic."""
    s = rtrt.Scene()
    red = s.material("phong", color=(0.8, 0.1, 0.1), specular=(0.2, 0.2, 0.2))
    s.sphere((0, 1, 0), 1.0, red)
    s.plane((0, 0, 0), (0, 1, 0))
    # a triangle mesh from numpy: a quad of two triangles behind the sphere
    pos = np.array([[-3, 0, -3], [3, 0, -3], [3, 4, -3], [-3, 4, -3]], dtype=np.float32)
    s.mesh(pos, np.array([[0, 1, 2], [0, 2, 3]], dtype=np.uint32), material=s.material(color=(0.2, 0.3, 0.8)))
    s.light("point", position=(2, 5, 6), color=(1, 1, 1))
    s.background((0, 0, 0))
    cam = rtrt.Camera(eye=(0, 1, 5), look=(0, 1, 0), up=(0, 1, 0), fov=40)
    img, aov = rtrt.render(s, size=(33, 33), camera=cam, threads=2, aovs=("depth", "normal"))
    assert img.shape == (33, 33, 4) and aov["depth"].shape == (33, 33) and aov["normal"].shape == (33, 33, 3)
    r, g, b, a = (int(c) for c in img[16, 16])
    assert r > 2 * g and r > 2 * b and a == 255
    # the centre ray runs down the axis: it meets the sphere 4 units out, normal +z
    assert abs(aov["depth"][16, 16] - 4.0) < 1e-4
    assert np.allclose(aov["normal"][16, 16], (0, 0, 1), atol=1e-4)
    # the top-left corner sees the blue wall: farther than the sphere
    assert aov["depth"][0, 0] > 7.0 and img[0, 0, 2] > img[0, 0, 0]
    # float32: linear light, the values the bytes were encoded from: through
    # the sRGB curve they give the bytes (within the 8-bit table's rounding)
    f = rtrt.render(s, size=(33, 33), camera=cam, threads=2, dtype=np.float32)
    assert f.dtype == np.float32 and f.shape == (33, 33, 4) and np.all(f[..., 3] == 1)
    c = np.clip(f[..., :3], 0, 1)
    srgb = np.where(c <= 0.0031308, 12.92 * c, 1.055 * c ** (1 / 2.4) - 0.055) * 255
    assert np.abs(srgb - img[..., :3].astype(np.float32)).max() <= 1.0
    # not the bytes scaled: a mid-grey byte is a linear value far below it
    mid = (img[..., 0] > 100) & (img[..., 0] < 150)
    assert mid.any() and np.all(f[..., 0][mid] < img[..., 0][mid] / 255.0 - 0.1)


@pytest.mark.parametrize("name", ["default", "room.json", "still-life.json", "meshes/trefoil.obj"])
def test_scene_files_are_the_tools_image(tmp_path, name):
    path = "default" if name == "default" else os.path.join(SRC, "scenes", name)
    img = rtrt.render(rtrt.Scene.load(path), size=(64, 48), threads=2)
    cli = tool_png(tmp_path, "cli", *([] if name == "default" else [path]), "--size", "64x48")
    assert colours(img) > 20
    assert py_png(tmp_path, "py", img) == cli


def test_readme_example_runs(tmp_path, monkeypatch):
    """The README's "Use it from Python" example, as written there."""
    text = open(os.path.join(SRC, "README.md")).read()
    section = text.split("## Use it from Python", 1)[1].split("\n## ", 1)[0]
    code = "\n".join(re.findall(r"```python\n(.*?)```", section, re.S))
    assert "rtrt.render" in code
    monkeypatch.chdir(tmp_path)
    scope = {}
    exec(compile(code, "README.md", "exec"), scope)
    assert os.path.exists(tmp_path / "mri.png")


def test_mri_render_time(mri):
    """A 512x512 MRI isosurface from Python in well under a second (printed; the bound is loose for loaded machines)."""
    vol = rtrt.Volume(mri)
    rtrt.render(vol, iso=50.5, size=(512, 512))
    t = time.perf_counter()
    rtrt.render(vol, iso=50.5, size=(512, 512))
    dt = time.perf_counter() - t
    print("rtrt.render(MRI, 512x512, %d threads): %.1f ms" % (rtrt.Context.threads.fget(vol._ctx), dt * 1e3))
    assert dt < 5.0
