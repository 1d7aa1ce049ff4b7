"""rtrt from Python: ray trace numpy volumes, scenes and meshes with librtrt.

    import numpy as np, rtrt
    vox = np.fromfile("brain.256x256x109", np.uint8).reshape(109, 256, 256)  # [z, y, x]
    img = rtrt.render(rtrt.Volume(vox), iso=50.5, size=(256, 256))          # (256, 256, 4) uint8

`render` of a Volume gives the image `rtrt render FILE --iso ...` gives for
the same voxels (same framing, background, ambient and key light), bit for
bit. Errors of the library raise rtrt.Error with its message.
"""
import ctypes
import threading

import numpy as np

from . import _lib
from ._lib import Vec3

__all__ = ["Error", "Context", "Volume", "Scene", "Camera", "render", "write_image", "version"]
__version__ = _lib.version().decode()


def version():
    """The library's version (e.g. "0.8.0")."""
    return _lib.version().decode()


class Error(RuntimeError):
    """A failed librtrt call: .status is its rtrt_status name, str() the library's message."""

    def __init__(self, status, message):
        self.status = _lib.STATUS_NAMES[status] if 0 <= status < len(_lib.STATUS_NAMES) else str(status)
        super().__init__(message or self.status)


def _v3(v):
    x, y, z = (float(c) for c in v)
    return Vec3(x, y, z)


def _t3(v):
    return (v.x, v.y, v.z)


class Context:
    """Worker threads and the last error (rtrt_context). One is shared by
    default (all cores); render(threads=N) resizes it."""

    def __init__(self, threads=0):
        self._ptr = ctypes.c_void_p()
        desc = _lib.ContextDesc(threads=int(threads))
        status = _lib.context_create_versioned(_lib.HEADER_VERSION, desc, ctypes.byref(self._ptr))
        if status:
            raise Error(status, "cannot create a context with %d threads: %s" %
                        (threads, _lib.status_string(status).decode()))
        self.lock = threading.RLock()  # one frame at a time on its workers

    def check(self, status, what=None):
        if status:
            msg = _lib.context_last_error(self._ptr).decode(errors="replace")
            raise Error(status, ("%s: %s" % (what, msg)) if what and msg else (msg or what))

    @property
    def threads(self):
        return _lib.context_threads(self._ptr)

    @threads.setter
    def threads(self, n):
        if n != self.threads:
            self.check(_lib.context_set_threads(self._ptr, int(n)), "threads")

    def __del__(self):
        if getattr(self, "_ptr", None):
            _lib.context_destroy(self._ptr)
            self._ptr = None


_default = None
_default_lock = threading.Lock()


def _context():
    global _default
    with _default_lock:
        if _default is None:
            _default = Context()
        return _default


class Camera:
    """A pinhole camera: eye, look (the point looked at), up, vertical fov in degrees."""

    def __init__(self, eye, look, up=(0, 1, 0), fov=_lib.DEFAULT_FOV_DEG):
        self.eye, self.look, self.up, self.fov = tuple(eye), tuple(look), tuple(up), float(fov)

    @classmethod
    def _from_c(cls, c):
        return cls(_t3(c.eye), _t3(c.look), _t3(c.up), c.fov_deg)

    def _c(self):
        return _lib.Camera(_v3(self.eye), _v3(self.look), _v3(self.up), self.fov)

    def __repr__(self):
        return "Camera(eye=%r, look=%r, up=%r, fov=%r)" % (self.eye, self.look, self.up, self.fov)


def _camera(default, camera):
    """camera: None (the default), a Camera, or a dict overriding some of eye/look/up/fov."""
    if camera is None:
        return default
    if isinstance(camera, Camera):
        return camera
    if isinstance(camera, dict):
        d = dict(eye=default.eye, look=default.look, up=default.up, fov=default.fov)
        unknown = set(camera) - set(d)
        if unknown:
            raise TypeError("camera: unknown keys %s (eye, look, up, fov)" % sorted(unknown))
        d.update(camera)
        return Camera(**d)
    raise TypeError("camera must be a rtrt.Camera or a dict of eye, look, up, fov")


_DTYPES = {np.dtype(k): v for k, v in _lib.VOXEL_TYPES.items()}


class Volume:
    """Voxels for rtrt (rtrt_volume).

    Volume(array, spacing=(sx, sy, sz), axes="zyx"): a 3-D numpy array of
    uint8, int8, uint16, int16, int32, uint32, float32 or float64 (the last
    three sampled as float32), indexed array[z, y, x] (axes="zyx",
    numpy's usual order: a C-ordered array has x fastest) or array[x, y, z]
    (axes="xyz", as nibabel gives NIfTI data, Fortran-ordered). Any memory
    order and any strides are accepted: where the array already has x fastest
    and contiguous (C order for "zyx", Fortran order for "xyz") its memory is
    handed to the library as it is; otherwise numpy makes one contiguous copy
    first. The library then bricks the voxels into its own storage, so the
    array may be changed or dropped afterwards. spacing is the world size of
    one voxel step along x, y, z.

    Volume.load(path, ...) reads NRRD, NIfTI, or raw voxels with dims=.
    """

    def __init__(self, array, spacing=(1.0, 1.0, 1.0), axes="zyx", context=None):
        self._ctx = context or _context()
        self._ptr = ctypes.c_void_p()
        self._kind = _lib.FILE_RAW  # framed as the tool frames a raw stack (y down, slices along z)
        a = np.asarray(array)
        if a.ndim != 3:
            raise ValueError("a volume needs a 3-D array, not %d-D" % a.ndim)
        if axes not in ("zyx", "xyz"):
            raise ValueError("axes must be 'zyx' or 'xyz'")
        if axes == "xyz":
            a = a.transpose(2, 1, 0)  # a view: a Fortran-ordered [x, y, z] becomes C-ordered [z, y, x]
        dt = a.dtype.newbyteorder("=") if a.dtype.byteorder not in ("=", "|") else a.dtype
        if dt not in _DTYPES:
            raise TypeError("voxel dtype %s is not one rtrt stores (uint8, int8, uint16, int16, int32, uint32, float32, float64)" % a.dtype)
        if dt != a.dtype:
            a = a.astype(dt)  # byte-swapped data: to native order
        contiguous = a.flags.c_contiguous
        buf = a if contiguous else np.ascontiguousarray(a)
        self.copied = not contiguous  # whether numpy had to copy (strided or the other memory order)
        desc = _lib.VolumeDesc()
        desc.dims[:] = (a.shape[2], a.shape[1], a.shape[0])
        desc.type = _DTYPES[dt]
        desc.spacing[:] = [float(s) for s in spacing]
        self._ctx.check(_lib.volume_create(self._ctx._ptr, desc, buf.ctypes.data, ctypes.byref(self._ptr)),
                        "volume")

    @classmethod
    def load(cls, path, dims=None, dtype="uint8", spacing=(1.0, 1.0, 1.0), big_endian=False, header=0,
             context=None):
        """A volume file: NRRD (.nrrd, .nhdr), NIfTI-1 (.nii, .nii.gz), or raw voxels with dims=(x, y, z)."""
        v = cls.__new__(cls)
        v._ctx = context or _context()
        v._ptr = ctypes.c_void_p()
        v.copied = False
        p = str(path).encode()
        if dims is not None:
            desc = _lib.VolumeDesc()
            desc.dims[:] = [int(d) for d in dims]
            dt = np.dtype(dtype)
            if dt not in _DTYPES:
                raise TypeError("dtype %s is not one rtrt stores (uint8, int8, uint16, int16, int32, uint32, float32, float64)" % dt)
            desc.type = _DTYPES[dt]
            desc.spacing[:] = [float(s) for s in spacing]
            desc.big_endian = int(bool(big_endian))
            desc.header_bytes = int(header)
            v._kind = _lib.FILE_RAW
            v._ctx.check(_lib.volume_load_raw(v._ctx._ptr, p, desc, ctypes.byref(v._ptr)))
        else:
            v._kind = _lib.file_kind_of(p)
            v._ctx.check(_lib.volume_load(v._ctx._ptr, p, 0, ctypes.byref(v._ptr)))
        return v

    def _info(self):
        desc, lo, hi = _lib.VolumeDesc(), ctypes.c_float(), ctypes.c_float()
        _lib.volume_info(self._ptr, desc, ctypes.byref(lo), ctypes.byref(hi), None)
        return desc, lo.value, hi.value

    @property
    def dims(self):
        """Voxels along x, y, z."""
        return tuple(self._info()[0].dims)

    @property
    def spacing(self):
        return tuple(self._info()[0].spacing)

    @property
    def range(self):
        """The smallest and largest voxel value."""
        _, lo, hi = self._info()
        return lo, hi

    def __repr__(self):
        return "rtrt.Volume(dims=%r, spacing=%r, range=%r)" % (self.dims, self.spacing, self.range)

    def __del__(self):
        if getattr(self, "_ptr", None):
            _lib.volume_destroy(self._ptr)
            self._ptr = None


def _style(volume, iso=None, iso_color=None, iso_opacity=None, mip=False, window=None, clip=None, base=None):
    """A volume style: the library's default for the volume (or base), with the overrides the tool's options give."""
    s = base if base is not None else _lib.volume_style_default(volume._ptr)
    if mip:
        s.mode = 1
    if iso is not None:
        vals = [float(iso)] if np.isscalar(iso) else [float(x) for x in iso]
        if not 1 <= len(vals) <= _lib.MAX_ISOVALUES:
            raise ValueError("1 to %d isovalues" % _lib.MAX_ISOVALUES)
        s.mode = 0
        s.iso_count = len(vals)
        for i, x in enumerate(vals):
            s.iso[i] = x
    if iso_color is not None:
        for i, c in enumerate(np.atleast_2d(np.asarray(iso_color, dtype=float))):
            s.iso_color[i] = _v3(c)
    if iso_opacity is not None:
        for i, x in enumerate(np.atleast_1d(iso_opacity)):
            s.iso_opacity[i] = float(x)
    if window is not None:
        s.window_lo, s.window_hi = (float(w) for w in window)
    if clip is not None:
        c = [float(x) for x in clip]
        s.clip_enabled = 1
        s.clip_lo, s.clip_hi = _v3(c[:3]), _v3(c[3:])
    return s


class Scene:
    """A scene (rtrt_scene) built from Python objects, or loaded with Scene.load.

        s = rtrt.Scene()
        red = s.material("phong", color=(0.8, 0.1, 0.1))
        s.sphere((0, 1, 0), 1.0, red)
        s.plane((0, 0, 0), (0, 1, 0))
        s.light("point", position=(4, 6, 4), color=(1, 1, 1))
        img = rtrt.render(s, size=(320, 240), camera=rtrt.Camera((0, 2, 6), (0, 1, 0)))

    Geometry (shapes, meshes, volumes) only before the first render (which
    commits the scene); materials, lights, the ambient light and the
    background also after it.
    """

    def __init__(self, context=None, _ptr=None):
        self._ctx = context or _context()
        self._ptr = ctypes.c_void_p()
        self._volumes = []  # volumes the scene shows but does not own: kept alive with it
        self._committed = False
        self.settings = None  # a loaded file's camera, size, spp, depth, shadows
        self._camera = None
        if _ptr is None:
            self._ctx.check(_lib.scene_create(self._ctx._ptr, ctypes.byref(self._ptr)), "scene")
            self.material()  # id 0: the library's default grey, for geometry that names no material

    @classmethod
    def load(cls, path, strict=False, context=None):
        """A scene file (JSON or YAML), a mesh file (OBJ, PLY, glTF, STL, ...), or "default" for the built-in room."""
        s = cls(context, _ptr=True)
        p = str(path)
        if p == "default":
            s._ctx.check(_lib.scene_create_default(s._ctx._ptr, ctypes.byref(s._ptr)))
            s._committed = True
            s._camera = Camera((2.9, 2.3, 3.3), (-0.1, 1.0, -0.2), (0, 1, 0), 55.0)  # the tool's (app/setup.c)
            return s
        kind = _lib.file_kind_of(p.encode())
        if kind == 2:  # a mesh alone, lit and framed as the tool shows it (app/setup.c)
            s._ctx.check(_lib.scene_create(s._ctx._ptr, ctypes.byref(s._ptr)))
            s.mesh_file(p, strict=strict)
            s.commit()
            s.background(_PLAIN_BACKGROUND)
            s.ambient(*_PLAIN_AMBIENT)
            s._camera = s.default_camera()
            # the tool's key light, for this (the default) camera
            s.light("directional", direction=_key_light_dir(s._camera), color=_KEY_COLOR)
            return s
        desc = _lib.SceneLoadDesc(strict=int(bool(strict)))
        settings = _lib.SceneSettings()
        s._ctx.check(_lib.scene_load_with(s._ctx._ptr, p.encode(), desc, ctypes.byref(s._ptr), settings))
        s._committed = True
        s.settings = {"width": settings.width, "height": settings.height, "spp": settings.spp,
                      "max_depth": settings.max_depth, "shadows": settings.shadows}
        if settings.have_camera:
            s._camera = Camera._from_c(settings.camera)
        return s

    def _add(self, status, what):
        self._ctx.check(status, what)

    def material(self, kind="diffuse", color=(0.7, 0.7, 0.7), specular=(0, 0, 0), shininess=0.0, ior=0.0,
                 absorb=(0, 0, 0), roughness=0.0):
        """Adds a material; returns its id (0 is the default grey)."""
        if kind not in _lib.MATERIAL_KINDS:
            raise ValueError("material kind %r: one of %s" % (kind, ", ".join(_lib.MATERIAL_KINDS)))
        m = _lib.Material(kind=_lib.MATERIAL_KINDS[kind], color=_v3(color), specular=_v3(specular),
                          shininess=shininess, ior=ior, absorb=_v3(absorb), roughness=roughness)
        mid = ctypes.c_uint32()
        self._add(_lib.scene_add_material(self._ptr, m, ctypes.byref(mid)), "material")
        return mid.value

    def light(self, kind="point", position=(0, 0, 0), direction=(0, -1, 0), color=(1, 1, 1), spot_angle=0.0,
              spot_soft=0.0, radius=0.0, edge1=(0, 0, 0), edge2=(0, 0, 0), samples=0):
        if kind not in _lib.LIGHT_KINDS:
            raise ValueError("light kind %r: one of %s" % (kind, ", ".join(_lib.LIGHT_KINDS)))
        li = _lib.Light(kind=_lib.LIGHT_KINDS[kind], position=_v3(position), direction=_v3(direction),
                        color=_v3(color), spot_angle=spot_angle, spot_soft=spot_soft, radius=radius,
                        edge1=_v3(edge1), edge2=_v3(edge2), samples=samples)
        self._add(_lib.scene_add_light(self._ptr, li), "light")

    def ambient(self, sky, ground, up=(0, 1, 0)):
        _lib.scene_set_ambient(self._ptr, _lib.Ambient(sky=_v3(sky), ground=_v3(ground), up=_v3(up)))

    def background(self, color):
        _lib.scene_set_background(self._ptr, _v3(color))

    def sphere(self, center, radius, material=0):
        self._add(_lib.scene_add_sphere(self._ptr, _v3(center), float(radius), material), "sphere")

    def triangle(self, v0, v1, v2, material=0):
        self._add(_lib.scene_add_triangle(self._ptr, _v3(v0), _v3(v1), _v3(v2), material), "triangle")

    def plane(self, point, normal, material=0):
        self._add(_lib.scene_add_plane(self._ptr, _v3(point), _v3(normal), material), "plane")

    def quad(self, corner, edge1, edge2, material=0):
        self._add(_lib.scene_add_quad(self._ptr, _v3(corner), _v3(edge1), _v3(edge2), material), "quad")

    def box(self, lo, hi, material=0):
        self._add(_lib.scene_add_box(self._ptr, _v3(lo), _v3(hi), material), "box")

    def disc(self, center, normal, radius, material=0):
        self._add(_lib.scene_add_disc(self._ptr, _v3(center), _v3(normal), float(radius), material), "disc")

    def cylinder(self, base, top, radius, material=0):
        self._add(_lib.scene_add_cylinder(self._ptr, _v3(base), _v3(top), float(radius), material), "cylinder")

    def mesh(self, positions, indices, normals=None, uvs=None, material=0):
        """A triangle mesh from numpy: positions (N, 3), indices (M, 3), optional normals (N, 3) and uvs (N, 2). Copied."""
        pos = np.ascontiguousarray(positions, dtype=np.float32).reshape(-1, 3)
        idx = np.ascontiguousarray(indices, dtype=np.uint32).reshape(-1, 3)
        nrm = None if normals is None else np.ascontiguousarray(normals, dtype=np.float32).reshape(-1, 3)
        uv = None if uvs is None else np.ascontiguousarray(uvs, dtype=np.float32).reshape(-1, 2)
        for name, a in (("normals", nrm), ("uvs", uv)):
            if a is not None and len(a) != len(pos):
                raise ValueError("mesh: %d %s for %d vertices" % (len(a), name, len(pos)))
        if idx.size and (idx.max() >= len(pos)):
            raise ValueError("mesh: index %d past the %d vertices" % (idx.max(), len(pos)))
        self._add(_lib.scene_add_mesh(self._ptr, pos.ctypes.data, None if nrm is None else nrm.ctypes.data,
                                      None if uv is None else uv.ctypes.data, len(pos), idx.ctypes.data, len(idx),
                                      material), "mesh")

    def mesh_file(self, path, strict=False, material=None):
        d = _lib.MeshLoadDesc(strict=int(bool(strict)))
        if material is not None:
            d.override_material, d.material = 1, material
        self._add(_lib.scene_load_mesh(self._ptr, str(path).encode(), d), None)

    def volume(self, volume, origin=(0, 0, 0), mip_step=None, **style):
        """Places a Volume (first voxel centre at origin) with the library's default style and
        the overrides iso=, iso_color=, iso_opacity=, mip=, window=, clip=; returns its id.
        mip_step=S: MIP samples every S voxels instead of the exact maximum (the tool's --mip-step)."""
        vid = ctypes.c_uint32()
        self._add(_lib.scene_add_volume(self._ptr, volume._ptr, _v3(origin), _style(volume, **style),
                                        ctypes.byref(vid)), "volume")
        self._volumes.append(volume)
        if mip_step is not None:
            self._add(_lib.scene_set_volume_mip_step(self._ptr, vid.value, float(mip_step)), "mip_step")
        return vid.value

    def mip_step(self, vid):
        """The MIP sampling step of volume vid (0: the exact MIP)."""
        f = ctypes.c_float()
        self._add(_lib.scene_get_volume_mip_step(self._ptr, vid, ctypes.byref(f)), "mip_step")
        return f.value

    def commit(self):
        """Builds the acceleration structure (render does it when needed)."""
        if not self._committed:
            self._add(_lib.scene_commit(self._ptr), "commit")
            self._committed = True

    def bounds(self):
        lo, hi = Vec3(), Vec3()
        _lib.scene_bounds(self._ptr, ctypes.byref(lo), ctypes.byref(hi))
        return _t3(lo), _t3(hi)

    def restyle(self, mip_step=None, **style):
        """Applies volume options (iso=, mip=, window=, mip_step=, ...) to every volume of the scene."""
        for vid in range(_lib.scene_volume_count(self._ptr)):
            if mip_step is not None:
                self._add(_lib.scene_set_volume_mip_step(self._ptr, vid, float(mip_step)), "mip_step")
            v = ctypes.c_void_p()
            cur = _lib.VolumeStyle()
            self._add(_lib.scene_get_volume(self._ptr, vid, ctypes.byref(v), cur), "volume")
            holder = Volume.__new__(Volume)
            holder._ptr = v  # borrowed: not destroyed (no __del__ effect: reset below)
            try:
                s = _style(holder, base=cur, **style)
            finally:
                holder._ptr = None
            self._add(_lib.scene_set_volume_style(self._ptr, vid, s), "volume style")

    def default_camera(self):
        """The camera render uses when given none: the file's, else one framing the bounds (as the tool)."""
        if self._camera is not None:
            return self._camera
        self.commit()
        lo, hi = self.bounds()
        return Camera._from_c(_lib.camera_frame_bounds(_v3(lo), _v3(hi), _lib.DEFAULT_FOV_DEG))

    def __del__(self):
        if getattr(self, "_ptr", None):
            _lib.scene_destroy(self._ptr)
            self._ptr = None


# The look the tool gives a volume alone (app/setup.c): background, ambient
# and a key light from above and to the left of the viewer.
_PLAIN_BACKGROUND = (0.06, 0.07, 0.09)
_PLAIN_AMBIENT = ((0.30, 0.30, 0.33), (0.10, 0.09, 0.08), (0, 1, 0))
_KEY_COLOR = (0.85, 0.83, 0.8)


def _f(x):
    return np.float32(x)


def _norm(a):
    """app/vmath.h's vm_norm in float32, the same operations in the same order."""
    d = a[0] * a[0] + a[1] * a[1] + a[2] * a[2]
    n = np.sqrt(d, dtype=np.float32)
    if not n > 0:
        return a
    s = _f(1.0) / n
    return [a[0] * s, a[1] * s, a[2] * s]


def _key_light_dir(cam):
    """app/setup.c's key_light_for: bit for bit the tool's direction."""
    eye, look, up = ([_f(c) for c in v] for v in (cam.eye, cam.look, cam.up))
    fwd = _norm([look[i] - eye[i] for i in range(3)])
    upn = _norm(up)
    right = _norm([fwd[1] * upn[2] - fwd[2] * upn[1], fwd[2] * upn[0] - fwd[0] * upn[2],
                   fwd[0] * upn[1] - fwd[1] * upn[0]])
    k1, k2 = _f(0.45), _f(-0.6)
    inner = [right[i] * k1 + upn[i] * k2 for i in range(3)]
    return _norm([fwd[i] + inner[i] for i in range(3)])


def _volume_scene(vol, ctx, style):
    s = Scene(ctx)
    s.volume(vol, **style)
    mip = bool(style.get("mip")) and style.get("iso") is None
    s.background((0, 0, 0) if mip else _PLAIN_BACKGROUND)
    s.ambient(*_PLAIN_AMBIENT)
    s.commit()
    lo, hi = s.bounds()
    if vol._kind == _lib.FILE_NIFTI:  # RAS: z up
        frm, up = (0.55, 0.8, 0.25), (0, 0, 1)
    else:  # a slice stack: rows run down, slices along z
        frm, up = (-0.55, -0.25, 0.8), (0, -1, 0)
    s._camera = Camera._from_c(_lib.camera_frame_bounds_from(_v3(lo), _v3(hi), _lib.DEFAULT_FOV_DEG, _v3(frm),
                                                             _v3(up)))
    return s, mip


_AOVS = {"depth": (_lib.AOV_DEPTH, 1), "normal": (_lib.AOV_NORMAL, 3)}


def render(obj, iso=None, size=None, camera=None, threads=None, spp=None, depth=None, shadows=True, mip=False,
           window=None, clip=None, iso_color=None, iso_opacity=None, schedule=None, aovs=(), dtype=np.uint8,
           mip_step=None):
    """Ray traces obj, a Volume or a Scene, and returns an (h, w, 4) array.

    size=(w, h) (default: a scene file's, else 512x512); camera: a Camera or a
    dict overriding eye/look/up/fov of the default one (the tool's framing);
    threads (default: all cores); spp samples per pixel, depth the reflection
    depth, shadows; the volume options iso (one value or up to 4), iso_color,
    iso_opacity, mip, window=(lo, hi), clip=(x0, y0, z0, x1, y1, z1) and
    mip_step act as the tool's --iso, ... on a Volume and on every volume of a Scene.
    dtype=np.uint8 gives sRGB bytes; np.float32 linear light (not sRGB): the
    mean of each pixel's samples, the values the bytes are encoded from (what
    `rtrt render -o x.exr --exr-float` stores), alpha 1.
    aovs=("depth", "normal") returns (image, {"depth": (h, w), "normal": (h, w, 3)})
    float32 arrays of the first sample: distance along the ray (inf on a miss)
    and the world-space unit normal.
    """
    style = {k: v for k, v in dict(iso=iso, iso_color=iso_color, iso_opacity=iso_opacity, mip=mip, window=window,
                                   clip=clip, mip_step=mip_step).items() if v is not None and v is not False}
    if iso is not None and mip:
        raise ValueError("iso and mip exclude each other")
    ctx = obj._ctx if isinstance(obj, (Volume, Scene)) else None
    if ctx is None:
        raise TypeError("render takes a rtrt.Volume or a rtrt.Scene, not %s" % type(obj).__name__)
    with ctx.lock:
        if threads is not None:
            ctx.threads = threads
        settings = {}
        if isinstance(obj, Volume):
            scene, no_key = _volume_scene(obj, ctx, style)
            if not no_key:
                cam0 = _camera(scene.default_camera(), camera)
                scene.light("directional", direction=_key_light_dir(cam0), color=_KEY_COLOR)
        else:
            scene = obj
            scene.commit()
            if style:
                scene.restyle(**style)
            settings = scene.settings or {}
        cam = _camera(scene.default_camera(), camera)
        if size is None:
            size = (settings["width"], settings["height"]) if settings.get("width") else (512, 512)
        w, h = (int(x) for x in size)
        spp = int(spp or settings.get("spp") or 1)
        f = _lib.FrameDesc(camera=cam._c(), max_depth=int(depth or settings.get("max_depth") or 0),
                           no_shadows=int(not shadows or settings.get("shadows") == 0))
        if schedule is not None:
            sch = _lib.Schedule()
            if _lib.schedule_parse(str(schedule).encode(), ctypes.byref(sch)):
                raise ValueError("schedule %r: linear[:ROUNDS], fixed:K or static" % schedule)
            f.schedule = sch
        bits = 0
        for a in aovs:
            if a not in _AOVS:
                raise ValueError("aov %r: depth or normal" % a)
            bits |= _AOVS[a][0]
        r = ctypes.c_void_p()
        ctx.check(_lib.renderer_create(ctx._ptr, scene._ptr, w, h, ctypes.byref(r)))
        try:
            out_aovs = {}
            # as the tool renders: one sample a pass, accumulated (the same image)
            for p in range(spp):
                f.spp, f.accumulate, f.aovs = 1, int(p > 0), bits if p == 0 else 0
                ctx.check(_lib.render_frame(r, f))
                if p == 0:
                    for a in aovs:
                        bit, ch = _AOVS[a]
                        arr = np.empty((h, w, ch) if ch > 1 else (h, w), dtype=np.float32)
                        ctx.check(_lib.renderer_read_aov(r, bit, arr.ctypes.data))
                        out_aovs[a] = arr
            if np.dtype(dtype) == np.float32:
                img = np.empty((h, w, 4), dtype=np.float32)
                ctx.check(_lib.renderer_read_linear(r, img.ctypes.data))
            elif np.dtype(dtype) == np.uint8:
                img = np.empty((h, w, 4), dtype=np.uint8)
                _lib.renderer_read_rgba(r, img.ctypes.data)
            else:
                raise TypeError("dtype: np.uint8 or np.float32")
        finally:
            _lib.renderer_destroy(r)
    return (img, out_aovs) if aovs else img


def write_image(path, image):
    """Writes an (h, w, 4) uint8 array as PNG or PPM (by the extension), as the tool writes its images."""
    a = np.ascontiguousarray(image, dtype=np.uint8)
    if a.ndim != 3 or a.shape[2] != 4:
        raise ValueError("an (h, w, 4) uint8 image")
    ctx = _context()
    with ctx.lock:
        ctx.check(_lib.image_write(ctx._ptr, str(path).encode(), a.ctypes.data, a.shape[1], a.shape[0]))
