"""librtrt through ctypes: finding the library, the C structs, the prototypes.

The structs mirror include/rtrt.h (0.6). Each carries zero padding at its
end: the library may be newer than this module, and rtrt's descriptors grow
at their end only with zero meaning "default" (rtrt.h, "how the API grows"),
so a newer library reading a longer struct finds zeros there. The context is
created with rtrt_context_create_versioned(HEADER_VERSION, ...), which tells
the library which layout this module speaks.
"""
import ctypes
import ctypes.util
import os

HEADER_VERSION = 600  # the rtrt.h these structs mirror: 0.6.0
_PAD = 512  # bytes of zeros after each struct: room for fields a later library adds


def _candidates():
    env = os.environ.get("RTRT_LIBRARY")
    if env:
        yield env  # an explicit path wins (the tests point it at the build's library)
        return
    here = os.path.dirname(os.path.abspath(__file__))
    try:  # written at install time: the library's folder relative to this package
        from . import _libdir

        yield os.path.normpath(os.path.join(here, _libdir.LIBDIR, _libdir.SONAME))
    except ImportError:
        pass
    # the source tree: python/rtrt/ beside build/ (make, cmake -B build)
    yield os.path.normpath(os.path.join(here, "..", "..", "build", "librtrt.so"))
    found = ctypes.util.find_library("rtrt")
    if found:
        yield found


def _load():
    tried = []
    for path in _candidates():
        if os.path.sep in path and not os.path.exists(path):
            tried.append(path + " (missing)")
            continue
        try:
            return ctypes.CDLL(path)
        except OSError as e:
            tried.append("%s (%s)" % (path, e))
    raise ImportError("rtrt: cannot find librtrt.so; set RTRT_LIBRARY to its path. Tried: " + "; ".join(tried))


lib = _load()

c_float3 = ctypes.c_float * 3


class Vec3(ctypes.Structure):
    _fields_ = [("x", ctypes.c_float), ("y", ctypes.c_float), ("z", ctypes.c_float)]


class Camera(ctypes.Structure):
    _fields_ = [("eye", Vec3), ("look", Vec3), ("up", Vec3), ("fov_deg", ctypes.c_float),
                ("ortho", ctypes.c_int), ("ortho_height", ctypes.c_float)]


def _padded(name, fields):
    return type(name, (ctypes.Structure,), {"_fields_": fields + [("_reserved", ctypes.c_uint8 * _PAD)]})


ContextDesc = _padded("ContextDesc", [("threads", ctypes.c_int), ("barrier_spin", ctypes.c_int)])
Material = _padded("Material", [
    ("kind", ctypes.c_int), ("color", Vec3), ("specular", Vec3), ("shininess", ctypes.c_float),
    ("ior", ctypes.c_float), ("absorb", Vec3), ("roughness", ctypes.c_float), ("texture", ctypes.c_uint32),
    ("bump", ctypes.c_uint32), ("bump_scale", ctypes.c_float)])
Light = _padded("Light", [
    ("kind", ctypes.c_int), ("position", Vec3), ("direction", Vec3), ("color", Vec3),
    ("spot_angle", ctypes.c_float), ("spot_soft", ctypes.c_float), ("radius", ctypes.c_float),
    ("edge1", Vec3), ("edge2", Vec3), ("samples", ctypes.c_int)])
Ambient = _padded("Ambient", [("sky", Vec3), ("ground", Vec3), ("up", Vec3)])
VolumeDesc = _padded("VolumeDesc", [
    ("dims", ctypes.c_int * 3), ("type", ctypes.c_int), ("spacing", c_float3), ("big_endian", ctypes.c_int),
    ("no_bricking", ctypes.c_int), ("header_bytes", ctypes.c_size_t)])
MAX_ISOVALUES = 4
VolumeStyle = _padded("VolumeStyle", [
    ("mode", ctypes.c_int), ("iso_count", ctypes.c_int), ("iso", ctypes.c_float * MAX_ISOVALUES),
    ("iso_color", Vec3 * MAX_ISOVALUES), ("iso_opacity", ctypes.c_float * MAX_ISOVALUES),
    ("window_lo", ctypes.c_float), ("window_hi", ctypes.c_float), ("clip_enabled", ctypes.c_int),
    ("clip_lo", Vec3), ("clip_hi", Vec3), ("no_macrocells", ctypes.c_int)])
Schedule = type("Schedule", (ctypes.Structure,), {"_fields_": [("kind", ctypes.c_int), ("param", ctypes.c_int)]})
FrameDesc = _padded("FrameDesc", [
    ("camera", Camera), ("schedule", Schedule), ("max_depth", ctypes.c_int), ("no_shadows", ctypes.c_int),
    ("spp", ctypes.c_int), ("accumulate", ctypes.c_int), ("aovs", ctypes.c_int), ("no_job_timing", ctypes.c_int),
    ("shade", ctypes.c_int)])
SceneSettings = _padded("SceneSettings", [
    ("have_camera", ctypes.c_int), ("camera", Camera), ("width", ctypes.c_int), ("height", ctypes.c_int),
    ("spp", ctypes.c_int), ("max_depth", ctypes.c_int), ("shadows", ctypes.c_int), ("accel", ctypes.c_int)])
WarnFn = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_char_p)
MeshLoadDesc = _padded("MeshLoadDesc", [
    ("transform", ctypes.POINTER(ctypes.c_float)), ("override_material", ctypes.c_int),
    ("material", ctypes.c_uint32), ("strict", ctypes.c_int), ("warn", WarnFn), ("warn_user", ctypes.c_void_p)])
SceneLoadDesc = _padded("SceneLoadDesc", [
    ("strict", ctypes.c_int), ("warn", WarnFn), ("warn_user", ctypes.c_void_p), ("override_accel", ctypes.c_int),
    ("accel", ctypes.c_int)])

P = ctypes.POINTER
vp = ctypes.c_void_p
st = ctypes.c_int  # rtrt_status
u32 = ctypes.c_uint32
f32 = ctypes.c_float


def _proto(name, restype, *argtypes):
    fn = getattr(lib, name)
    fn.restype = restype
    fn.argtypes = list(argtypes)
    return fn


_protos = {
    "rtrt_version": (ctypes.c_char_p,),
    "rtrt_version_number": (ctypes.c_int,),
    "rtrt_status_string": (ctypes.c_char_p, st),
    "rtrt_context_create_versioned": (st, ctypes.c_int, P(ContextDesc), P(vp)),
    "rtrt_context_destroy": (None, vp),
    "rtrt_context_last_error": (ctypes.c_char_p, vp),
    "rtrt_context_threads": (ctypes.c_int, vp),
    "rtrt_context_set_threads": (st, vp, ctypes.c_int),
    "rtrt_scene_create": (st, vp, P(vp)),
    "rtrt_scene_create_default": (st, vp, P(vp)),
    "rtrt_scene_destroy": (None, vp),
    "rtrt_scene_load_with": (st, vp, ctypes.c_char_p, P(SceneLoadDesc), P(vp), P(SceneSettings)),
    "rtrt_scene_load_mesh": (st, vp, ctypes.c_char_p, P(MeshLoadDesc)),
    "rtrt_scene_add_material": (st, vp, P(Material), P(u32)),
    "rtrt_scene_add_light": (st, vp, P(Light)),
    "rtrt_scene_set_ambient": (None, vp, P(Ambient)),
    "rtrt_scene_set_background": (None, vp, Vec3),
    "rtrt_scene_add_sphere": (st, vp, Vec3, f32, u32),
    "rtrt_scene_add_triangle": (st, vp, Vec3, Vec3, Vec3, u32),
    "rtrt_scene_add_plane": (st, vp, Vec3, Vec3, u32),
    "rtrt_scene_add_quad": (st, vp, Vec3, Vec3, Vec3, u32),
    "rtrt_scene_add_box": (st, vp, Vec3, Vec3, u32),
    "rtrt_scene_add_disc": (st, vp, Vec3, Vec3, f32, u32),
    "rtrt_scene_add_cylinder": (st, vp, Vec3, Vec3, f32, u32),
    "rtrt_scene_add_mesh": (st, vp, vp, vp, vp, ctypes.c_size_t, vp, ctypes.c_size_t, u32),
    "rtrt_scene_add_volume": (st, vp, vp, Vec3, P(VolumeStyle), P(u32)),
    "rtrt_scene_set_volume_style": (st, vp, u32, P(VolumeStyle)),
    "rtrt_scene_volume_count": (u32, vp),
    "rtrt_scene_get_volume": (st, vp, u32, P(vp), P(VolumeStyle)),
    "rtrt_scene_set_volume_mip_step": (st, vp, u32, f32),
    "rtrt_scene_get_volume_mip_step": (st, vp, u32, P(f32)),
    "rtrt_scene_commit": (st, vp),
    "rtrt_scene_bounds": (None, vp, P(Vec3), P(Vec3)),
    "rtrt_volume_create": (st, vp, P(VolumeDesc), vp, P(vp)),
    "rtrt_volume_load": (st, vp, ctypes.c_char_p, ctypes.c_int, P(vp)),
    "rtrt_volume_load_raw": (st, vp, ctypes.c_char_p, P(VolumeDesc), P(vp)),
    "rtrt_volume_destroy": (None, vp),
    "rtrt_volume_info": (None, vp, P(VolumeDesc), P(f32), P(f32), P(ctypes.c_size_t)),
    "rtrt_volume_style_default": (VolumeStyle, vp),
    "rtrt_file_kind_of": (ctypes.c_int, ctypes.c_char_p),
    "rtrt_renderer_create": (st, vp, vp, ctypes.c_int, ctypes.c_int, P(vp)),
    "rtrt_renderer_destroy": (None, vp),
    "rtrt_render_frame": (st, vp, P(FrameDesc)),
    "rtrt_renderer_read_rgba": (None, vp, vp),
    "rtrt_renderer_read_linear": (st, vp, vp),
    "rtrt_renderer_read_aov": (st, vp, ctypes.c_int, vp),
    "rtrt_camera_frame_bounds": (Camera, Vec3, Vec3, f32),
    "rtrt_camera_frame_bounds_from": (Camera, Vec3, Vec3, f32, Vec3, Vec3),
    "rtrt_image_write": (st, vp, ctypes.c_char_p, vp, ctypes.c_int, ctypes.c_int),
    "rtrt_schedule_parse": (st, ctypes.c_char_p, P(Schedule)),
}
for _name, (_res, *_args) in _protos.items():
    globals()[_name[5:]] = _proto(_name, _res, *_args)

# enums of rtrt.h
STATUS_NAMES = ["ok", "invalid argument", "out of memory", "input/output error", "unsupported", "parse error",
                "cancelled"]
VOXEL_TYPES = {"uint8": 0, "int8": 1, "uint16": 2, "int16": 3, "float32": 4, "float64": 5, "int32": 6, "uint32": 7}
MATERIAL_KINDS = {"diffuse": 0, "phong": 1, "metal": 2, "dielectric": 3, "polished": 4, "emissive": 5}
LIGHT_KINDS = {"point": 0, "directional": 1, "spot": 2, "sphere": 3, "rect": 4}
FILE_NIFTI, FILE_NRRD, FILE_RAW, FILE_DICOM = 3, 4, 5, 6
AOV_DEPTH, AOV_NORMAL = 1, 2
DEFAULT_FOV_DEG = 40.0
