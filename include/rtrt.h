/* rtrt.h — the one public header of rtrt, an interactive CPU ray tracer.
 *
 * Life cycle: create a context (it owns the worker threads), build a scene
 * (materials, lights, primitives, volumes), commit it (the BVH is built
 * there), then create a renderer for an image size and submit frames.
 *
 * Every fallible call returns an rtrt_status; results go through
 * out-pointers; the last error message lives in the context
 * (rtrt_context_last_error), so several contexts can be used from several
 * threads. Descriptor structs treat zero as "default".
 */
#ifndef RTRT_H
#define RTRT_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* ---- version ----
 * The header's version; rtrt_version() is the library's (they differ when a
 * program runs on a librtrt.so other than the one it was built with).
 * librtrt.so.MAJOR is the SONAME: it changes when the ABI breaks. */
#define RTRT_VERSION_MAJOR 0
#define RTRT_VERSION_MINOR 8
#define RTRT_VERSION_PATCH 0
#define RTRT_VERSION_STRING "0.8.0"
/* One number that orders releases: 0.6.0 is 600 (MAJOR*10000 + MINOR*100 + PATCH). */
#define RTRT_VERSION_NUMBER (RTRT_VERSION_MAJOR * 10000 + RTRT_VERSION_MINOR * 100 + RTRT_VERSION_PATCH)
/* "0.8.0": the library's version. */
const char *rtrt_version(void);
/* RTRT_VERSION_NUMBER of the library. */
int rtrt_version_number(void);

/* ---- how the API grows without breaking callers ----
 * Descriptors (rtrt_context_desc, rtrt_frame_desc, rtrt_volume_desc,
 * rtrt_texture_desc, rtrt_mesh_load_desc, rtrt_scene_load_desc, rtrt_exr_desc,
 * rtrt_dist_desc) gain fields
 * at their end only, and a new field's zero means what the library did
 * before the field existed (zero means default, as for every field). A
 * caller tells the library once which header it was compiled with:
 * rtrt_context_create is a macro that passes RTRT_VERSION_NUMBER to
 * rtrt_context_create_versioned. From then on the library reads, from each
 * descriptor handed to a call on that context, only the fields that
 * header version declared and takes the rest as zero. So a program built
 * against 0.6 keeps working, unchanged and without recompiling, on a later
 * librtrt.so.0 whose descriptors are longer; a program built against a
 * newer header than the library is refused at rtrt_context_create
 * (RTRT_ERR_UNSUPPORTED) instead of having its fields misread. Existing
 * initialisers (positional ones included) stay valid: no field moves.
 * Value structs (rtrt_vec3, rtrt_camera, rtrt_material, rtrt_light, the
 * shapes, rtrt_volume_style) are not descriptors: changing one is an ABI
 * break and bumps the SONAME. Bindings that cannot use the macro (Python's
 * ctypes) call rtrt_context_create_versioned with the version they were
 * written for. */

/* ---- status codes: one list, used for the enum and for the strings ---- */
#define RTRT_STATUS_LIST(X)                                   \
    X(RTRT_OK, "ok")                                          \
    X(RTRT_ERR_INVALID_ARGUMENT, "invalid argument")          \
    X(RTRT_ERR_OUT_OF_MEMORY, "out of memory")                \
    X(RTRT_ERR_IO, "input/output error")                      \
    X(RTRT_ERR_UNSUPPORTED, "unsupported")                    \
    X(RTRT_ERR_PARSE, "parse error")                          \
    X(RTRT_ERR_CANCELLED, "cancelled")

typedef enum rtrt_status {
#define RTRT_STATUS_ENUM_(name, text) name,
    RTRT_STATUS_LIST(RTRT_STATUS_ENUM_)
#undef RTRT_STATUS_ENUM_
    RTRT_STATUS_COUNT
} rtrt_status;

const char *rtrt_status_string(rtrt_status status);

/* ---- limits: every check, error message and help text uses these ---- */
#define RTRT_MAX_THREADS 1024        /* worker threads of one context */
#define RTRT_MAX_IMAGE_SIDE 32768    /* image width and height, pixels */
#define RTRT_MAX_SPP 65536           /* samples per pixel in one frame */
#define RTRT_MAX_DEPTH 64            /* reflection / refraction depth */
#define RTRT_MIN_VOLUME_SIDE 2       /* voxels along each axis of a volume */
#define RTRT_MAX_VOLUME_SIDE 65536
#define RTRT_MAX_LIGHT_SAMPLES 1024  /* shadow rays per area light and shading point */
#define RTRT_MAX_TEXTURE_SIDE 32768  /* texture image width and height, pixels */
#define RTRT_MAX_TIME_STEPS 65536    /* time steps of one volume series */

/* ---- defaults: what a zero field of a descriptor means ---- */
#define RTRT_DEFAULT_MAX_DEPTH 4
#define RTRT_DEFAULT_SPP 1
#define RTRT_DEFAULT_FOV_DEG 40.0f   /* the framing camera's vertical field of view */
#define RTRT_DEFAULT_IMAGE_SIDE 512  /* the tool's image size when neither command line nor scene names one */
#define RTRT_DEFAULT_SHININESS 32.0f /* rtrt_material.shininess */
#define RTRT_DEFAULT_IOR 1.5f        /* rtrt_material.ior */
#define RTRT_DEFAULT_SPOT_ANGLE 30.0f /* rtrt_light.spot_angle, degrees */
#define RTRT_DEFAULT_SPOT_SOFT 5.0f  /* rtrt_light.spot_soft, degrees */
#define RTRT_DEFAULT_LIGHT_SAMPLES 4 /* rtrt_light.samples */
/* The ambient light of a new scene: a cool sky over a warm ground, y up. */
#define RTRT_DEFAULT_AMBIENT {{0.16f, 0.18f, 0.22f}, {0.06f, 0.05f, 0.04f}, {0, 1, 0}}
/* The material of geometry that names none: grey Lambert. */
#define RTRT_DEFAULT_MATERIAL_COLOR {0.7f, 0.7f, 0.7f}
#define RTRT_DEFAULT_MATERIAL {RTRT_MATERIAL_DIFFUSE, RTRT_DEFAULT_MATERIAL_COLOR, {0, 0, 0}, 0}

typedef struct rtrt_vec3 {
    float x, y, z;
} rtrt_vec3;

/* Right-handed; looks from eye toward look; up is projected to the image's
 * vertical; pixel (0,0) is the top-left corner. */
typedef struct rtrt_camera {
    rtrt_vec3 eye, look, up;
    float fov_deg; /* vertical field of view in degrees */
    /* Orthographic projection: every ray runs parallel to look - eye, from
     * the plane through eye; ortho_height is the world height the image
     * shows (0 = what the perspective camera sees at the look point,
     * 2 |look - eye| tan(fov/2), so switching keeps the framing there). */
    int ortho;
    float ortho_height;
} rtrt_camera;

/* ---- context: worker threads and error reporting ---- */
typedef struct rtrt_context rtrt_context;

/* Progress of a long library job on a context (today: volume loads, brick by
 * brick): `what` names it (the file), done runs from 0 to 1 and ends with one
 * call at exactly 1. Called on the thread that made the call, a few hundred
 * times at most per job; it must not call back into the context. */
typedef void (*rtrt_progress_fn)(void *user, const char *what, double done);

typedef struct rtrt_context_desc {
    int threads;      /* worker threads, 1..1024; 0 = all online cores */
    int barrier_spin; /* spin iterations before yielding; 0 = automatic */
    rtrt_progress_fn progress; /* NULL = none */
    void *progress_user;
} rtrt_context_desc;

/* header_version: the RTRT_VERSION_NUMBER the caller was compiled with
 * (see "how the API grows" above); RTRT_ERR_UNSUPPORTED when it is newer
 * than the library's or older than 0.6.0 (600), the first versioned header. */
rtrt_status rtrt_context_create_versioned(int header_version, const rtrt_context_desc *desc, rtrt_context **out);
/* The same with this header's version (a function of that name also exists,
 * for callers that cannot expand macros; it assumes the library's own version). */
rtrt_status rtrt_context_create(const rtrt_context_desc *desc, rtrt_context **out);
/* (variadic: a compound-literal descriptor's commas stay one argument) */
#define rtrt_context_create(...) rtrt_context_create_versioned(RTRT_VERSION_NUMBER, __VA_ARGS__)
/* The header version the context's caller declared. */
int rtrt_context_header_version(const rtrt_context *ctx);
void rtrt_context_destroy(rtrt_context *ctx);
/* Message of the last failed call on this context ("" if none). */
const char *rtrt_context_last_error(const rtrt_context *ctx);
int rtrt_context_threads(const rtrt_context *ctx);
/* Replace the worker pool by one of a new size (no renderer may be mid-frame). */
rtrt_status rtrt_context_set_threads(rtrt_context *ctx, int threads);
/* Asks everything running on this context to stop soon: the frame in flight
 * ends early (workers claim no further job), volume loads stop between
 * bricks, and each such call returns RTRT_ERR_CANCELLED, as does every later
 * one until rtrt_context_resume. Safe to call from a signal handler or from
 * any thread (one lock-free atomic store). */
void rtrt_context_cancel(rtrt_context *ctx);
void rtrt_context_resume(rtrt_context *ctx);
int rtrt_context_cancelled(const rtrt_context *ctx);

/* ---- scene ---- */
typedef struct rtrt_scene rtrt_scene;

typedef enum rtrt_material_kind {
    RTRT_MATERIAL_DIFFUSE = 0, /* Lambert */
    RTRT_MATERIAL_PHONG,       /* Lambert + Phong highlight */
    RTRT_MATERIAL_METAL,       /* Schlick-Fresnel mirror with coloured R0 = specular */
    RTRT_MATERIAL_DIELECTRIC,  /* glass: refraction, Schlick Fresnel, total internal reflection, Beer absorption */
    RTRT_MATERIAL_POLISHED,    /* diffuse under a clear coat (Schlick reflection with R0 from ior) */
    RTRT_MATERIAL_EMISSIVE     /* shows color, unlit */
} rtrt_material_kind;

typedef struct rtrt_material {
    rtrt_material_kind kind;
    rtrt_vec3 color;    /* diffuse albedo; emissive: the emitted colour */
    rtrt_vec3 specular; /* highlight colour; for metal the reflectance at normal incidence (R0) */
    float shininess;    /* Phong exponent; 0 = 32 */
    float ior;          /* dielectric and polished coat: index of refraction; 0 = 1.5 */
    rtrt_vec3 absorb;   /* dielectric: Beer-law absorption per world unit travelled inside */
    float roughness;    /* metal: 0 mirror .. 1 very blurred (jittered, converges over samples) */
    uint32_t texture;   /* a texture id from rtrt_scene_add_texture multiplying color; 0 = none */
    uint32_t bump;      /* a texture id used as a height field that tilts the normal; 0 = none */
    float bump_scale;   /* how far the bump texture tilts it; 0 = 1 */
} rtrt_material;

typedef enum rtrt_texture_kind {
    RTRT_TEXTURE_IMAGE = 0, /* PNG, JPEG, TGA, BMP, HDR through stb_image; bilinear, by UV */
    RTRT_TEXTURE_CHECKER,   /* solid 3D checker of colors a and b, `scale` cells per world unit */
    RTRT_TEXTURE_NOISE,     /* solid value noise (turbulence) blending a and b */
    RTRT_TEXTURE_MARBLE     /* solid marble veins: a sine distorted by turbulence */
} rtrt_texture_kind;

typedef struct rtrt_texture_desc {
    rtrt_texture_kind kind;
    const char *path;       /* image */
    int clamp;              /* image: clamp UVs to the edge instead of repeating */
    rtrt_vec3 a, b;         /* procedural colours */
    float scale;            /* procedural: frequency per world unit; 0 = 1 */
} rtrt_texture_desc;

/* Adds a texture; ids start at 1. An image that cannot be read is an error naming it. */
rtrt_status rtrt_scene_add_texture(rtrt_scene *s, const rtrt_texture_desc *desc, uint32_t *id);
/* An equirectangular environment image (HDR or LDR): the background of rays
 * that miss, and the ambient light (a blurred copy, by the normal). */
rtrt_status rtrt_scene_set_environment(rtrt_scene *s, const char *path);

typedef enum rtrt_light_kind {
    RTRT_LIGHT_POINT = 0,
    RTRT_LIGHT_DIRECTIONAL,
    RTRT_LIGHT_SPOT,
    RTRT_LIGHT_SPHERE, /* area light: a ball of radius `radius` at position */
    RTRT_LIGHT_RECT    /* area light: position + a*edge1 + b*edge2, a, b in [0,1] */
} rtrt_light_kind;

typedef struct rtrt_light {
    rtrt_light_kind kind;
    rtrt_vec3 position;  /* point and spot light */
    rtrt_vec3 direction; /* directional and spot light: direction the light travels */
    rtrt_vec3 color;     /* radiant intensity, RGB */
    float spot_angle;    /* spot: half-angle of the cone in degrees; 0 = 30 */
    float spot_soft;     /* spot: degrees over which the edge fades; 0 = 5 */
    float radius;        /* sphere light */
    rtrt_vec3 edge1, edge2; /* rect light */
    int samples;         /* area lights: jittered shadow rays per shading point and sample; 0 = 4 */
} rtrt_light;

/* Two-hemisphere ambient: sky colour for normals along up, ground colour
 * for normals against it, blended by the angle. */
typedef struct rtrt_ambient {
    rtrt_vec3 sky, ground, up;
} rtrt_ambient;

rtrt_status rtrt_scene_create(rtrt_context *ctx, rtrt_scene **out);
void rtrt_scene_destroy(rtrt_scene *scene);
/* The built-in room: floor, walls, table, mirror sphere, coloured spheres,
 * a triangle-mesh object, two lights. Already committed. */
rtrt_status rtrt_scene_create_default(rtrt_context *ctx, rtrt_scene **out);

/* What may change when: geometry (shapes, meshes, volumes) only before
 * rtrt_scene_commit; materials, lights, textures and the environment also
 * after it, but not while a frame of this scene is in flight; the
 * background, the ambient light and volume styles at any time: each frame
 * takes a snapshot of them when it is submitted. */
rtrt_status rtrt_scene_add_material(rtrt_scene *s, const rtrt_material *m, uint32_t *id);
rtrt_status rtrt_scene_add_light(rtrt_scene *s, const rtrt_light *light);
/* Replaces light `index` (0.. in the order added): a light that follows a
 * moving camera, frame by frame. */
rtrt_status rtrt_scene_set_light(rtrt_scene *s, uint32_t index, const rtrt_light *light);
void rtrt_scene_set_ambient(rtrt_scene *s, const rtrt_ambient *ambient);
/* The ambient light in effect: the library's default until set (a scene
 * file's ambient section starts from it for the keys it leaves out). */
void rtrt_scene_get_ambient(const rtrt_scene *s, rtrt_ambient *out);
/* The context the scene was created on, where its calls record their errors. */
rtrt_context *rtrt_scene_context(const rtrt_scene *s);
void rtrt_scene_set_background(rtrt_scene *s, rtrt_vec3 color);

/* ---- shapes: one list ----
 * Every analytic primitive once: X(KIND, name, plural, SHADING, PARAMS).
 * PARAMS are its parameters in the order rtrt_scene_add_<name> takes them,
 * each P(VEC, key) (a point or vector) or P(NUM, key) (a positive number);
 * the keys are the scene file's. SHADING says where a hit's material and
 * normal come from: OWN (the shape carries them) or MESH (beside the
 * triangles: material, vertex normals and UVs of the mesh). From this list
 * come rtrt_shape_kind and rtrt_shape, rtrt_scene_add_shape, the scene
 * file's object types and keys, the scene's arrays, the BVH's references,
 * bounds and intersection dispatch, and the counts below. A new shape is a
 * header in src/geom/ (its struct, bounds, hit and normal), one line here,
 * and its rtrt_scene_add_<name>. The order is the BVH's reference order
 * (it fixes the tree): append. */
#define RTRT_SHAPE_LIST(X, P)                                                        \
    X(SPHERE, sphere, spheres, OWN, P(VEC, center) P(NUM, radius))                   \
    X(TRIANGLE, triangle, triangles, MESH, P(VEC, v0) P(VEC, v1) P(VEC, v2))         \
    X(QUAD, quad, quads, OWN, P(VEC, corner) P(VEC, edge1) P(VEC, edge2))            \
    X(BOX, box, boxes, OWN, P(VEC, min) P(VEC, max))                                 \
    X(DISC, disc, discs, OWN, P(VEC, center) P(VEC, normal) P(NUM, radius))          \
    X(CYLINDER, cylinder, cylinders, OWN, P(VEC, base) P(VEC, top) P(NUM, radius))   \
    X(PLANE, plane, planes, OWN, P(VEC, point) P(VEC, normal))

#define RTRT_SHAPE_NO_PARAMS_(type, key)
#define RTRT_SHAPE_TYPE_VEC rtrt_vec3
#define RTRT_SHAPE_TYPE_NUM float
#define RTRT_SHAPE_FIELD_(type, key) RTRT_SHAPE_TYPE_##type key;

typedef enum rtrt_shape_kind {
#define RTRT_SHAPE_ENUM_(KIND, name, plural, shading, params) RTRT_SHAPE_##KIND,
    RTRT_SHAPE_LIST(RTRT_SHAPE_ENUM_, RTRT_SHAPE_NO_PARAMS_)
#undef RTRT_SHAPE_ENUM_
    RTRT_SHAPE_COUNT
} rtrt_shape_kind;

/* The parameters of each kind: rtrt_shape_sphere {center, radius}, ... */
#define RTRT_SHAPE_STRUCT_(KIND, name, plural, shading, params) typedef struct rtrt_shape_##name { params } rtrt_shape_##name;
RTRT_SHAPE_LIST(RTRT_SHAPE_STRUCT_, RTRT_SHAPE_FIELD_)
#undef RTRT_SHAPE_STRUCT_

/* One shape of any kind: set kind and the member of that name, e.g.
 * {.kind = RTRT_SHAPE_SPHERE, .sphere = {{0, 1, 0}, 0.5f}}. */
typedef struct rtrt_shape {
    rtrt_shape_kind kind;
    union {
#define RTRT_SHAPE_MEMBER_(KIND, name, plural, shading, params) rtrt_shape_##name name;
        RTRT_SHAPE_LIST(RTRT_SHAPE_MEMBER_, RTRT_SHAPE_NO_PARAMS_)
#undef RTRT_SHAPE_MEMBER_
    };
} rtrt_shape;

/* Adds a shape of any kind (what the rtrt_scene_add_<name> of its kind does). */
rtrt_status rtrt_scene_add_shape(rtrt_scene *s, const rtrt_shape *shape, uint32_t mat);
/* "sphere", "triangle", ...: the scene file's object type; NULL outside the enum. */
const char *rtrt_shape_name(rtrt_shape_kind kind);

rtrt_status rtrt_scene_add_sphere(rtrt_scene *s, rtrt_vec3 center, float radius, uint32_t mat);
/* One triangle (a mesh of one, with the face normal). */
rtrt_status rtrt_scene_add_triangle(rtrt_scene *s, rtrt_vec3 v0, rtrt_vec3 v1, rtrt_vec3 v2, uint32_t mat);
/* An infinite plane through point with the given normal (kept outside the BVH). */
rtrt_status rtrt_scene_add_plane(rtrt_scene *s, rtrt_vec3 point, rtrt_vec3 normal, uint32_t mat);
/* A parallelogram: corner, corner+edge1, corner+edge1+edge2, corner+edge2. */
rtrt_status rtrt_scene_add_quad(rtrt_scene *s, rtrt_vec3 corner, rtrt_vec3 edge1, rtrt_vec3 edge2,
                                uint32_t mat);
rtrt_status rtrt_scene_add_box(rtrt_scene *s, rtrt_vec3 lo, rtrt_vec3 hi, uint32_t mat);
rtrt_status rtrt_scene_add_disc(rtrt_scene *s, rtrt_vec3 center, rtrt_vec3 normal, float radius,
                                uint32_t mat);
/* A cylinder from base to top with flat caps. */
rtrt_status rtrt_scene_add_cylinder(rtrt_scene *s, rtrt_vec3 base, rtrt_vec3 top, float radius,
                                    uint32_t mat);
/* A triangle mesh: vertex positions (3 floats each) and index triples.
 * Copied. normals (3 floats a vertex) and uvs (2 floats a vertex) may be
 * NULL (face normals are used then). */
rtrt_status rtrt_scene_add_mesh(rtrt_scene *s, const float *positions, const float *normals, const float *uvs,
                                size_t vertex_count, const uint32_t *indices, size_t triangle_count,
                                uint32_t mat);

/* Counts of what a scene holds (for `rtrt info` and tests). */
typedef struct rtrt_scene_counts {
#define RTRT_SHAPE_COUNT_FIELD_(KIND, name, plural, shading, params) size_t plural;
    RTRT_SHAPE_LIST(RTRT_SHAPE_COUNT_FIELD_, RTRT_SHAPE_NO_PARAMS_)
#undef RTRT_SHAPE_COUNT_FIELD_
    size_t volumes;
    size_t materials, lights;
    size_t with_normals, with_uvs; /* triangles carrying vertex normals / UVs */
} rtrt_scene_counts;
void rtrt_scene_count(const rtrt_scene *s, rtrt_scene_counts *out);

/* ---- acceleration structures: one list ----
 * X(KIND, name): the backends a scene can trace through, by the name the
 * command line (--accel) and scene files ("render": {"accel": ...}) use.
 * BVH: rtrt's own binned-SAH BVH. EMBREE: Intel Embree 3 (when rtrt was
 * built with it): triangles as one Embree triangle mesh, every other bounded
 * shape and the volumes as Embree user geometry calling rtrt's own tests, so
 * shading, volumes and the scheduler stay rtrt's. Planes stay beside either. */
#define RTRT_ACCEL_LIST(X)  \
    X(RTRT_ACCEL_BVH, "bvh") \
    X(RTRT_ACCEL_EMBREE, "embree")

typedef enum rtrt_accel_kind {
#define RTRT_ACCEL_ENUM_(kind, name) kind,
    RTRT_ACCEL_LIST(RTRT_ACCEL_ENUM_)
#undef RTRT_ACCEL_ENUM_
    RTRT_ACCEL_COUNT
} rtrt_accel_kind;

/* Whether this build of rtrt has the backend (Embree only when built with it). */
int rtrt_accel_available(rtrt_accel_kind kind);
/* "bvh", "embree"; NULL outside the enum. */
const char *rtrt_accel_name(rtrt_accel_kind kind);
/* By name; RTRT_ERR_INVALID_ARGUMENT for an unknown one (an unavailable one parses). */
rtrt_status rtrt_accel_parse(const char *name, rtrt_accel_kind *out);
/* Chooses the backend the scene traces through (default RTRT_ACCEL_BVH).
 * Before rtrt_scene_commit it says what the commit builds; after it, the
 * backend's structure is built now if it was not yet (not while a frame of
 * this scene is in flight). RTRT_ERR_UNSUPPORTED when the backend is not
 * available in this build (the scene keeps its backend). */
rtrt_status rtrt_scene_set_accel(rtrt_scene *s, rtrt_accel_kind kind);
rtrt_accel_kind rtrt_scene_accel(const rtrt_scene *s);
/* Width of the built-in BVH the committed scene traverses: 8 (AVX2, picked
 * at commit when the CPU has it) or 4 (SSE; also when the environment has
 * RTRT_BVH_WIDTH=4); 0 while it traces through Embree or has nothing in a
 * BVH. */
int rtrt_scene_bvh_width(const rtrt_scene *s);
/* Seconds the acceleration structure took to build (the last built: at
 * commit, or at a later rtrt_scene_set_accel), wall clock; cpu_seconds
 * (may be NULL) gets the CPU time the process spent meanwhile, all its
 * threads (on a loaded machine the fairer figure). 0 before any build.
 * Loading and parsing files are not in it. Since 0.8.0. */
double rtrt_scene_build_seconds(const rtrt_scene *s, double *cpu_seconds);

/* Meshes from files through assimp (OBJ with MTL, PLY, glTF 2.0, STL, and
 * the other formats assimp reads). Materials in the file become rtrt
 * materials (diffuse/Phong), unless mat_override is not UINT32_MAX. The
 * 4x4 row-major transform (NULL: identity) is applied to the vertices, after
 * the file's own node transforms. A texture the file names that cannot be
 * read is left out with a warning on stderr (rtrt_scene_load_mesh: strict). */
rtrt_status rtrt_scene_add_mesh_file(rtrt_scene *s, const char *path, const float *transform, uint32_t mat_override);

/* The most triangles one mesh file may bring (after triangulation, over all
 * node instances); a file claiming more is refused before rtrt allocates. */
#define RTRT_MESH_MAX_TRIANGLES (1u << 25)

/* How rtrt_scene_load_mesh reads a file; zero = defaults. */
typedef struct rtrt_mesh_load_desc {
    const float *transform;  /* 4x4 row-major applied after the file's node transforms; NULL = identity */
    int override_material;   /* nonzero: every triangle gets `material` instead of the file's materials */
    uint32_t material;
    int strict;              /* nonzero: a texture the model names but rtrt cannot use (missing, unreadable,
                              * embedded), or a file assimp's validation refuses, is an error; 0 = render
                              * without the texture / read the file with rtrt's own checks, and warn */
    void (*warn)(void *user, const char *message); /* one line, no newline; NULL = printed on stderr */
    void *warn_user;
} rtrt_mesh_load_desc;

/* A mesh file as rtrt_scene_add_mesh_file reads it (which is this with the
 * defaults and mat_override), with the descriptor's choices. */
rtrt_status rtrt_scene_load_mesh(rtrt_scene *s, const char *path, const rtrt_mesh_load_desc *desc);
/* Whether the file name's extension is a mesh format rtrt can read. */
int rtrt_mesh_format_supported(const char *path);

/* What a scene file says about rendering it; zero / -1 where it says nothing. */
typedef struct rtrt_scene_settings {
    int have_camera;
    rtrt_camera camera;
    int width, height;
    int spp, max_depth;
    int shadows; /* -1: not given */
    int accel;   /* the rtrt_accel_kind of "render": {"accel"}; -1: not given */
} rtrt_scene_settings;

/* A scene description file (JSON; YAML also reads): camera, render settings,
 * ambient, materials, lights, objects (primitives, meshes by file, volumes by
 * file). Paths are relative to the file. Errors name file:line and the key.
 * The scene comes back committed and owns the volumes it loaded. */
rtrt_status rtrt_scene_load(rtrt_context *ctx, const char *path, rtrt_scene **out, rtrt_scene_settings *settings);
/* The same with options for the meshes the file names (zero = defaults):
 * strict and warn as in rtrt_mesh_load_desc. */
typedef struct rtrt_scene_load_desc {
    int strict;
    void (*warn)(void *user, const char *message);
    void *warn_user;
    int override_accel;     /* nonzero: build `accel` instead of what the file's "render": {"accel"} says */
    rtrt_accel_kind accel;
} rtrt_scene_load_desc;
rtrt_status rtrt_scene_load_with(rtrt_context *ctx, const char *path, const rtrt_scene_load_desc *desc,
                                 rtrt_scene **out, rtrt_scene_settings *settings);

/* What a file is, from its name (extension, any case; a directory is a
 * DICOM series): the one place the
 * tool, scene files and the volume loader decide which reader to use. */
typedef enum rtrt_file_kind {
    RTRT_FILE_UNKNOWN = 0,
    RTRT_FILE_SCENE,      /* .json, .yaml, .yml: rtrt_scene_load */
    RTRT_FILE_MESH,       /* a format assimp reads: rtrt_scene_load_mesh */
    RTRT_FILE_NIFTI,      /* .nii, .nii.gz, .hdr: rtrt_volume_load */
    RTRT_FILE_NRRD,       /* .nrrd, .nhdr: rtrt_volume_load */
    RTRT_FILE_RAW_VOLUME, /* .raw: rtrt_volume_load_raw (needs dims and type) */
    RTRT_FILE_DICOM       /* a directory (of DICOM slices) or .dcm: rtrt_volume_load */
} rtrt_file_kind;
rtrt_file_kind rtrt_file_kind_of(const char *path);

/* Builds the acceleration structure of the scene's backend (the BVH in
 * parallel on the context's workers; Embree on its own build threads).
 * Must be called after the last add and before rendering. */
rtrt_status rtrt_scene_commit(rtrt_scene *s);
/* Bytes the renderer reads: primitives, BVH (or what Embree holds, through
 * Embree), volumes (the working set). */
size_t rtrt_scene_bytes(const rtrt_scene *s);
/* Bounds of all bounded geometry (planes excluded). */
void rtrt_scene_bounds(const rtrt_scene *s, rtrt_vec3 *lo, rtrt_vec3 *hi);

/* ---- volumes ---- */
typedef struct rtrt_volume rtrt_volume;

typedef enum rtrt_voxel_type {
    RTRT_VOXEL_U8 = 0,
    RTRT_VOXEL_I8,
    RTRT_VOXEL_U16,
    RTRT_VOXEL_I16,
    RTRT_VOXEL_F32,
    RTRT_VOXEL_F64,         /* sampled as float: values keep 24 bits of precision */
    RTRT_VOXEL_I32,
    RTRT_VOXEL_U32
} rtrt_voxel_type;

typedef struct rtrt_volume_desc {
    int dims[3];            /* voxels along x, y, z (x fastest in memory) */
    rtrt_voxel_type type;
    float spacing[3];       /* world size of one voxel step; 0 = 1 */
    int big_endian;         /* raw data byte order */
    int no_bricking;        /* store x-fastest instead of 4x4x4 bricks (for measuring) */
    size_t header_bytes;    /* raw: bytes to skip before the voxels */
    int steps;              /* time steps stored one after the other (a 4-D series); 0 = 1 */
} rtrt_volume_desc;

/* Raw voxels from a file (memory-mapped, then bricked). */
rtrt_status rtrt_volume_load_raw(rtrt_context *ctx, const char *path, const rtrt_volume_desc *desc,
                                 rtrt_volume **out);
/* NRRD (.nrrd, .nhdr), NIfTI-1 or -2 (.nii, .nii.gz, .hdr) or DICOM (a
 * directory of slices, or a .dcm file; when built with GDCM), chosen by
 * rtrt_file_kind_of. The file's value scale (NIfTI scl_slope/scl_inter,
 * DICOM Rescale Slope/Intercept), voxel-to-world matrix and time steps come
 * with the volume (rtrt_volume_value_scale, rtrt_volume_get_transform,
 * rtrt_volume_steps). */
rtrt_status rtrt_volume_load(rtrt_context *ctx, const char *path, int no_bricking,
                             rtrt_volume **out);
/* Voxels from memory in desc->type, x fastest, native byte order. Copied. */
/* Voxel types by name: "u8", "i8", "u16", "i16", "f32" (also "float"),
 * "f64" (also "double"), "i32", "u32";
 * name gives NULL and size 0 for a value outside the enum. */
rtrt_status rtrt_voxel_type_parse(const char *name, rtrt_voxel_type *out);
const char *rtrt_voxel_type_name(rtrt_voxel_type type);
size_t rtrt_voxel_type_size(rtrt_voxel_type type);

rtrt_status rtrt_volume_create(rtrt_context *ctx, const rtrt_volume_desc *desc, const void *voxels,
                               rtrt_volume **out);
void rtrt_volume_destroy(rtrt_volume *v);
/* Sets the world size of one voxel step (each > 0), e.g. from a scene file;
 * before the volume is placed in a scene. */
rtrt_status rtrt_volume_set_spacing(rtrt_context *ctx, rtrt_volume *v, const float spacing[3]);
void rtrt_volume_info(const rtrt_volume *v, rtrt_volume_desc *desc, float *min_value,
                      float *max_value, size_t *bytes);
/* min_value/max_value above are true values (the value scale applied) over
 * every time step; desc->spacing is the length of each voxel axis in world
 * units, desc->steps the number of time steps. */

/* ---- true values, true orientation, time series ----
 * A volume's stored voxels are never rewritten: it carries a value scale
 * (true value = slope * stored + intercept), a voxel-to-world affine and its
 * time steps. Everything the user states about values (isovalues, MIP
 * windows, style defaults, `info`) is in true values. */
/* slope != 0 and both finite; before the volume is placed in a scene. */
rtrt_status rtrt_volume_set_value_scale(rtrt_context *ctx, rtrt_volume *v, float slope, float intercept);
void rtrt_volume_value_scale(const rtrt_volume *v, float *slope, float *intercept);
/* The world space a volume's matrix maps to, for naming its anatomical axes. */
typedef enum rtrt_world_space {
    RTRT_WORLD_UNKNOWN = 0, /* raw data, or a file that says nothing: treated as RAS for the axis code */
    RTRT_WORLD_RAS,         /* NIfTI: +x right, +y anterior, +z superior */
    RTRT_WORLD_LPS          /* DICOM, most NRRD: +x left, +y posterior, +z superior */
} rtrt_world_space;
/* Voxel-to-world, 4x4 row-major (last row 0 0 0 1): world = M * (i, j, k, 1)
 * with voxel centres at integer (i, j, k). The linear part must be
 * invertible and finite. It replaces the spacing (which becomes the length
 * of each column). rtrt_scene_add_volume's origin takes the place of the
 * translation (the tool passes the file's translation, so the volume sits
 * where its file says). Before the volume is placed in a scene. */
rtrt_status rtrt_volume_set_transform(rtrt_context *ctx, rtrt_volume *v, const double m[16], rtrt_world_space space);
rtrt_world_space rtrt_volume_get_transform(const rtrt_volume *v, double m[16]);
/* The anatomical direction each voxel axis points to ("RAS", "LPS", "LPI",
 * ...: R/L, A/P, S/I for +x/-x, +y/-y, +z/-z of a RAS world, after turning
 * an LPS world into RAS); the nearest axis of an oblique column. Returns buf
 * (at least 4 bytes). */
const char *rtrt_volume_axes_code(const rtrt_volume *v, char *buf);
/* Time steps (1 for a 3-D volume). rtrt_volume_style.time picks the one shown. */
int rtrt_volume_steps(const rtrt_volume *v);

#define RTRT_MAX_ISOVALUES 4

typedef enum rtrt_volume_mode {
    RTRT_VOLUME_ISOSURFACE = 0,
    RTRT_VOLUME_MIP,
    RTRT_VOLUME_DVR,  /* direct volume rendering: emission-absorption through style.tf */
    RTRT_VOLUME_SLICE /* one plane through the volume, its values through style.colormap */
} rtrt_volume_mode;

/* ---- colour maps (MIP and slices): X(KIND, name) ---- */
#define RTRT_COLORMAP_LIST(X)          \
    X(RTRT_COLORMAP_GREY, "grey")       \
    X(RTRT_COLORMAP_VIRIDIS, "viridis") \
    X(RTRT_COLORMAP_INFERNO, "inferno") \
    X(RTRT_COLORMAP_COOLWARM, "coolwarm")

typedef enum rtrt_colormap {
#define RTRT_COLORMAP_ENUM_(kind, name) kind,
    RTRT_COLORMAP_LIST(RTRT_COLORMAP_ENUM_)
#undef RTRT_COLORMAP_ENUM_
    RTRT_COLORMAP_COUNT
} rtrt_colormap;
/* grey: the window maps linearly to linear-light intensity (as MIP always
 * showed); the others are perceptual maps whose published sRGB colours are
 * what the image shows. NULL outside the enum. */
const char *rtrt_colormap_name(rtrt_colormap map);
rtrt_status rtrt_colormap_parse(const char *name, rtrt_colormap *out);
/* The colour (sRGB, 0..1) map gives at t in [0, 1] (clamped). */
void rtrt_colormap_eval(rtrt_colormap map, float t, float rgb[3]);

/* ---- transfer functions (direct volume rendering) ----
 * A 1-D map from voxel value to colour and opacity: piecewise linear
 * between control points, pre-sampled into a table over the points' range
 * (values outside take the end points'). Opacity is per unit length: a
 * slab `unit_distance` thick of opacity a lets 1 - a through, whatever the
 * step, so the ray marcher corrects each sample of length s to
 * 1 - (1 - a)^(s / unit_distance) (as VTK's ScalarOpacityUnitDistance).
 * Immutable once made: styles point at one, frames read it concurrently. */
typedef struct rtrt_transfer_function rtrt_transfer_function;

typedef struct rtrt_tf_desc {
    const float *rgb_points;     /* rgb_count x (value, r, g, b): sRGB in [0,1], values non-decreasing (ParaView's RGBPoints) */
    int rgb_count;
    const float *opacity_points; /* opacity_count x (value, opacity in [0,1]); NULL: 0 to 1 over the colour points' range */
    int opacity_count;
    float unit_distance;         /* world length the opacities refer to; 0 = one voxel step (the smallest
                                  * spacing of the volume rendered), so a preset works at any world scale */
} rtrt_tf_desc;

#define RTRT_MAX_TF_POINTS 4096
rtrt_status rtrt_transfer_function_create(rtrt_context *ctx, const rtrt_tf_desc *desc, rtrt_transfer_function **out);
/* A ParaView colour-map JSON file (File > Save preset, or ParaView's own
 * presets): one preset object or an array of them (the first is used);
 * "RGBPoints" (x, r, g, b, ...) for colour, "Points" (x, opacity, midpoint,
 * sharpness, ...) for opacity if present. Errors name the file and the key. */
rtrt_status rtrt_transfer_function_load(rtrt_context *ctx, const char *path, rtrt_transfer_function **out);
/* A built-in preset by name (rtrt_transfer_function_presets lists them);
 * value_lo/value_hi place the presets given in fractions of the range
 * (ramp); the CT and MR presets are in absolute units (Hounsfield for CT). */
rtrt_status rtrt_transfer_function_preset(rtrt_context *ctx, const char *name, float value_lo, float value_hi,
                                          rtrt_transfer_function **out);
/* "ct-bone, ct-muscle, mr-default, ramp": for messages and help. */
const char *rtrt_transfer_function_presets(void);
void rtrt_transfer_function_destroy(rtrt_transfer_function *tf);
/* The table's sRGB colour and opacity (per unit_distance) at value v. */
void rtrt_transfer_function_eval(const rtrt_transfer_function *tf, float v, float rgba[4]);
/* The value range the control points span. */
void rtrt_transfer_function_range(const rtrt_transfer_function *tf, float *lo, float *hi);
/* The scene owns tf from then on (destroyed with the scene), so styles of
 * its volumes may point at it; on failure tf stays the caller's. */
rtrt_status rtrt_scene_adopt_transfer_function(rtrt_scene *s, rtrt_transfer_function *tf);

/* How a volume is shown. Read at the start of every frame: changing it
 * rebuilds nothing. */
typedef struct rtrt_volume_style {
    rtrt_volume_mode mode;
    int iso_count;                         /* isosurfaces shown, 1..RTRT_MAX_ISOVALUES */
    float iso[RTRT_MAX_ISOVALUES];
    rtrt_vec3 iso_color[RTRT_MAX_ISOVALUES];
    float iso_opacity[RTRT_MAX_ISOVALUES]; /* 0 = 1 (opaque) */
    float window_lo, window_hi;            /* MIP: value mapped to black and to white */
    int clip_enabled;
    rtrt_vec3 clip_lo, clip_hi;            /* world-space axis-aligned keep box */
    int no_macrocells;                     /* brute-force every cell (for measuring); DVR: no empty-space skipping */
    /* DVR (mode RTRT_VOLUME_DVR). Samples are taken every `step` world units
     * (0 = half the smallest voxel spacing) at the middle of each step from
     * where the ray enters the volume; each is shaded by the central-
     * difference gradient (a headlight: ambient 0.3, diffuse 0.7, specular
     * 0.2 with exponent 32) and composited front to back; the march stops
     * once no later sample can change the 8-bit pixel by more than one
     * level (see volume_dvr.c), and skips macrocells where the transfer
     * function is fully transparent over the cell's [min, max]. */
    const rtrt_transfer_function *tf;      /* needed for DVR; not owned (rtrt_scene_adopt_transfer_function) */
    float step;
    float tf_shift;                        /* the transfer function is read at value - tf_shift (moves the ramp) */
    int dvr_flat;                          /* no gradient shading: the transfer function's colour as is */
    int no_early_termination;              /* march to the end whatever the opacity (for measuring and tests) */
    float early_stop;                      /* stop at this accumulated opacity instead (e.g. VTK's 1 - 255/32767); 0 = the one-level rule */
    /* SLICE: the world-space plane {p : dot(slice_normal, p) = slice_offset},
     * inside the volume (and the clip box), trilinear values shown through
     * the colour map with the window. */
    rtrt_vec3 slice_normal;
    float slice_offset;
    rtrt_colormap colormap;                /* MIP and SLICE: window_lo..window_hi through this map (0 = grey) */
    int time;                              /* time step shown, 0..steps-1 (clamped) */
} rtrt_volume_style;

/* The trilinear value of v at a point in voxel coordinates (voxel (i,j,k) at
 * (i,j,k)), clamped to the volume: what slices show and DVR samples. */
float rtrt_volume_sample(const rtrt_volume *v, rtrt_vec3 voxel_point);
/* The world box of volume id of scene s (its voxel centres). */
rtrt_status rtrt_scene_volume_bounds(const rtrt_scene *s, uint32_t id, rtrt_vec3 *lo, rtrt_vec3 *hi);

/* Place a volume with its first voxel centre at origin (its axes as its
 * voxel-to-world matrix turns them, see rtrt_volume_set_transform; the
 * file's own translation is the matrix's last column). Not owned by the scene. */
rtrt_status rtrt_scene_add_volume(rtrt_scene *s, const rtrt_volume *v, rtrt_vec3 origin,
                                  const rtrt_volume_style *style, uint32_t *id);
/* The same, and the scene owns v from then on (destroyed with the scene);
 * on failure v stays the caller's. */
rtrt_status rtrt_scene_adopt_volume(rtrt_scene *s, rtrt_volume *v, rtrt_vec3 origin,
                                    const rtrt_volume_style *style, uint32_t *id);
rtrt_status rtrt_scene_set_volume_style(rtrt_scene *s, uint32_t id, const rtrt_volume_style *style);
/* MIP's sampling step of volume id, in voxels (since 0.8.0; kept beside the
 * style, not in it, so rtrt_volume_style keeps its layout): 0 (the
 * default) = the exact maximum of the trilinear interpolant along the ray
 * (the cubic solved per cell); > 0 = the largest trilinear sample taken
 * every `step` voxels from where the ray enters the volume (or clip box):
 * faster, never above the exact value; 0.01..1e6. Read while rendering:
 * set it between frames (a frame started before may show either). */
rtrt_status rtrt_scene_set_volume_mip_step(rtrt_scene *s, uint32_t id, float step);
rtrt_status rtrt_scene_get_volume_mip_step(const rtrt_scene *s, uint32_t id, float *step);
#define RTRT_MIN_MIP_STEP 0.01f
#define RTRT_MAX_MIP_STEP 1e6f
/* Volumes placed in the scene (ids 0..count-1, in the order added) and each one's style. */
uint32_t rtrt_scene_volume_count(const rtrt_scene *s);
rtrt_status rtrt_scene_get_volume(const rtrt_scene *s, uint32_t id, const rtrt_volume **volume,
                                  rtrt_volume_style *style);
/* The style rtrt shows a volume with when told nothing else: one isosurface
 * a fifth of the way up the value range (on a half-integer, between the
 * integer values of stored data), the default palette, and a MIP window
 * whose bottom 5 % of the range (air and noise) shows black. */
#define RTRT_DEFAULT_ISO_COLORS {{0.90f, 0.70f, 0.58f}, {0.95f, 0.93f, 0.86f}, {0.85f, 0.35f, 0.30f}, {0.35f, 0.55f, 0.90f}}
rtrt_volume_style rtrt_volume_style_default(const rtrt_volume *v);

/* ---- rendering ---- */
typedef enum rtrt_schedule_kind {
    RTRT_SCHEDULE_LINEAR = 0, /* job sizes decreasing linearly to one tile */
    RTRT_SCHEDULE_FIXED,      /* jobs of param tiles each */
    RTRT_SCHEDULE_STATIC      /* tiles dealt round-robin over workers, no queue */
} rtrt_schedule_kind;

typedef struct rtrt_schedule {
    rtrt_schedule_kind kind;
    int param; /* linear: rounds (granularity), 0 = default; fixed: tiles per job */
} rtrt_schedule;

/* Schedules by name: "linear", "linear:ROUNDS", "fixed:K", "static". */
rtrt_status rtrt_schedule_parse(const char *text, rtrt_schedule *out);
/* The name rtrt_schedule_parse reads back ("linear:32" for the default
 * linear schedule); returns buf. */
const char *rtrt_schedule_name(rtrt_schedule schedule, char *buf, size_t size);

enum {
    RTRT_AOV_DEPTH = 1,  /* distance along the ray from the eye, world units; +inf on a miss */
    RTRT_AOV_NORMAL = 2  /* world-space unit normal of the first hit; 0 on a miss */
};

/* How a frame shades its pixels: X(KIND, name), name as --shade says it. */
#define RTRT_SHADE_LIST(X)      \
    X(RTRT_SHADE_FULL, "full") \
    X(RTRT_SHADE_EYELIGHT, "eyelight")

typedef enum rtrt_shade_mode {
#define RTRT_SHADE_ENUM_(kind, name) kind,
    RTRT_SHADE_LIST(RTRT_SHADE_ENUM_)
#undef RTRT_SHADE_ENUM_
    RTRT_SHADE_COUNT
} rtrt_shade_mode;
/* FULL: Whitted shading (lights, shadows, reflection, refraction, layers).
 * EYELIGHT: primary rays only, grey |cos| of the angle between the hit's
 * shading normal and the ray, black where the ray misses (what Embree's
 * viewer shows): for comparing ray rates. */
const char *rtrt_shade_mode_name(rtrt_shade_mode mode);
rtrt_status rtrt_shade_mode_parse(const char *name, rtrt_shade_mode *out);

typedef struct rtrt_frame_desc {
    rtrt_camera camera;
    rtrt_schedule schedule;
    int max_depth;      /* reflection depth; 0 = 4 */
    int no_shadows;
    int spp;            /* samples per pixel in this frame; 0 = 1 */
    int accumulate;     /* add to the previous frame's samples (progressive) */
    int aovs;           /* RTRT_AOV_* bits */
    int no_job_timing;  /* skip the two clock reads per job (to measure what tracing costs) */
    rtrt_shade_mode shade; /* 0 = full shading */
} rtrt_frame_desc;

typedef struct rtrt_job_record {
    uint32_t worker, first_tile, tile_count, stride;
    uint64_t start_ns, end_ns; /* monotonic clock */
} rtrt_job_record;

typedef struct rtrt_frame_stats {
    uint64_t frame_ns;       /* first worker start to last worker finish */
    uint64_t rays;           /* primary + secondary + shadow */
    int threads;
    int job_count;
    int tile_count;
    const uint64_t *busy_ns;            /* per worker: time inside jobs */
    const uint64_t *barrier_wait_ns;    /* per worker: from arrival to release */
    const rtrt_job_record *jobs;        /* job_count records, valid until the next frame */
} rtrt_frame_stats;

typedef struct rtrt_renderer rtrt_renderer;

rtrt_status rtrt_renderer_create(rtrt_context *ctx, const rtrt_scene *scene, int width, int height,
                                 rtrt_renderer **out);
void rtrt_renderer_destroy(rtrt_renderer *r);
/* Changes the image size; waits for frames in flight first. */
rtrt_status rtrt_renderer_resize(rtrt_renderer *r, int width, int height);

/* Double-buffered frame loop. submit() queues a frame and returns once the
 * previous one is complete (one barrier per frame); the previous frame's
 * image can then be read while the workers render the new one. finish()
 * waits for the frame in flight. A frame cut short by rtrt_context_cancel
 * never becomes the "last completed frame": submit and finish then return
 * RTRT_ERR_CANCELLED and the previous image stays readable. */
rtrt_status rtrt_renderer_submit(rtrt_renderer *r, const rtrt_frame_desc *frame);
rtrt_status rtrt_renderer_finish(rtrt_renderer *r);
/* Fraction of the in-flight frame's tiles already rendered (0..1, any
 * schedule), for progress lines; 1 when nothing is in flight. */
float rtrt_renderer_progress(const rtrt_renderer *r);
/* Renders one frame synchronously (submit + finish). */
rtrt_status rtrt_render_frame(rtrt_renderer *r, const rtrt_frame_desc *frame);
/* Figures and pixels of the last completed frame. */
void rtrt_renderer_stats(const rtrt_renderer *r, rtrt_frame_stats *stats);
/* Row-major RGBA8, width*height*4 bytes, sRGB. */
void rtrt_renderer_read_rgba(const rtrt_renderer *r, uint8_t *rgba);
/* Row-major float AOV (depth: 1 float, normal: 3 floats a pixel). */
rtrt_status rtrt_renderer_read_aov(const rtrt_renderer *r, int aov, float *out);
/* The 32x4-pixel tile grid of the current image size. */
void rtrt_renderer_tile_grid(const rtrt_renderer *r, int *tiles_x, int *tiles_y);

/* Frameless rendering (no frame barrier): each worker owns a fixed,
 * scattered set of pixels (chunks of a Hilbert curve dealt round-robin, then
 * shuffled per worker), re-reads the camera before every chunk and writes
 * straight into the displayed image, blended with the old value by `blend`
 * (0 = replace). Framed submits are refused until rtrt_frameless_stop. */
rtrt_status rtrt_frameless_start(rtrt_renderer *r, const rtrt_frame_desc *frame, float blend);
/* Publishes a camera (and the scene's current volume styles); returns its version. */
uint64_t rtrt_frameless_update(rtrt_renderer *r, const rtrt_camera *camera);
/* When a worker first finished pixels with camera version >= v (rtrt_now_ns clock); 0 if none yet. */
uint64_t rtrt_frameless_seen_ns(const rtrt_renderer *r, uint64_t version);
/* Pixels written since the start (all workers). */
uint64_t rtrt_frameless_pixels(const rtrt_renderer *r);
/* Complete passes of each worker over its own pixels: the slowest worker's
 * count (every pixel has been written at least that often) and the fastest's. */
void rtrt_frameless_passes(const rtrt_renderer *r, uint64_t *least, uint64_t *most);
/* Row-major RGBA8 of the live image. */
void rtrt_frameless_read_rgba(const rtrt_renderer *r, uint8_t *rgba);
void rtrt_frameless_stop(rtrt_renderer *r);

/* The monotonic clock rtrt's figures use, in nanoseconds. */
uint64_t rtrt_now_ns(void);

/* Image files: PNG or PPM chosen by extension; written to a temporary
 * file and renamed, so no partial output is ever left. */
rtrt_status rtrt_image_write(rtrt_context *ctx, const char *path, const uint8_t *rgba, int width,
                             int height);
/* The same image as a stream on an open file descriptor (a pipe, standard
 * output), format "png" or "ppm"; the descriptor stays open. */
rtrt_status rtrt_image_write_fd(rtrt_context *ctx, int fd, const char *format, const uint8_t *rgba, int width,
                                int height);
/* Portable float map (.pfm), channels 1 or 3. */
rtrt_status rtrt_image_write_pfm(rtrt_context *ctx, const char *path, const float *pixels,
                                 int width, int height, int channels);

/* ---- output beyond 8-bit sRGB: linear float, 16-bit PNG, OpenEXR ----
 * The renderer keeps every pixel's samples summed in float; the 8-bit image
 * is their mean through the sRGB table. These read that mean unrounded. */
/* Row-major RGBA float of the last completed frame, linear light (not sRGB):
 * the mean of its accumulated samples, exactly the values the 8-bit image
 * was encoded from; alpha 1. RTRT_ERR_INVALID_ARGUMENT while a frame is in
 * flight (finish it first), in frameless mode, or when no whole frame is. */
rtrt_status rtrt_renderer_read_linear(const rtrt_renderer *r, float *rgba);
/* The same through the exact sRGB curve at 16 bits (0..65535; alpha 65535). */
rtrt_status rtrt_renderer_read_rgba16(const rtrt_renderer *r, uint16_t *rgba);
/* A 16-bit RGBA PNG (sRGB) at path, or (path NULL) as a stream on the open
 * descriptor fd; through a temporary file + rename like rtrt_image_write. */
rtrt_status rtrt_image_write_png16(rtrt_context *ctx, const char *path, int fd, const uint16_t *rgba, int width,
                                   int height);

/* What an OpenEXR file holds. Channels: R, G, B, A (the default layer),
 * depth.Z (the depth AOV, always 32-bit float: half's 11-bit mantissa would
 * step distances by 1/1024 of their size) and normal.X, .Y, .Z. */
typedef struct rtrt_exr_desc {
    int width, height;
    const float *rgba;   /* linear RGBA, 4 floats a pixel, row-major (rtrt_renderer_read_linear) */
    const float *depth;  /* 1 float a pixel, rtrt_renderer_read_aov(RTRT_AOV_DEPTH); NULL = no depth layer */
    const float *normal; /* 3 floats a pixel; NULL = no normal layer */
    int float32;         /* RGBA and normals as 32-bit float; 0 = half */
} rtrt_exr_desc;
/* Whether this build writes OpenEXR (it needs OpenEXRCore, Debian libopenexr-dev). */
int rtrt_exr_available(void);
/* A scanline, ZIP-compressed OpenEXR file, through a temporary file + rename;
 * RTRT_ERR_UNSUPPORTED without OpenEXR. */
rtrt_status rtrt_image_write_exr(rtrt_context *ctx, const char *path, const rtrt_exr_desc *desc);

/* A camera that frames the box [lo, hi] from a pleasant direction. */
rtrt_camera rtrt_camera_frame_bounds(rtrt_vec3 lo, rtrt_vec3 hi, float fov_deg);
/* The same, looking from direction `from` (centre to eye) with `up` kept vertical. */
rtrt_camera rtrt_camera_frame_bounds_from(rtrt_vec3 lo, rtrt_vec3 hi, float fov_deg, rtrt_vec3 from, rtrt_vec3 up);
/* Medical view presets. AXIAL looks along -z (eye on the +z side, image up
 * +y), CORONAL along -y (eye on +y, up +z), SAGITTAL along -x (eye on +x,
 * up +z): in RAS data (NIfTI) that is from above with the face up, from the
 * front, from the right. rows_down: the data's image rows run down y (raw,
 * NRRD slice stacks), so an axial view puts -y up (the first row on top). */
typedef enum rtrt_view_preset { RTRT_VIEW_AXIAL = 0, RTRT_VIEW_CORONAL, RTRT_VIEW_SAGITTAL } rtrt_view_preset;
rtrt_status rtrt_view_preset_parse(const char *name, rtrt_view_preset *out);
/* A camera framing the box [lo, hi] from the preset's side (fov_deg as
 * rtrt_camera_frame_bounds); ortho: orthographic, its height fitting the box. */
rtrt_camera rtrt_camera_view(rtrt_vec3 lo, rtrt_vec3 hi, float fov_deg, rtrt_view_preset view, int rows_down, int ortho);

/* ---- measurement: barrier benchmark and schedule simulation ----
 * What `rtrt bench barrier` and `rtrt simulate` measure and model, kept in
 * the library because they measure the library's own barrier and replay its
 * own job lists. Neither needs a context: they run threads of their own and
 * touch no scene. */

/* What rtrt_barrier_benchmark times. */
typedef enum rtrt_barrier_bench_kind {
    RTRT_BARRIER_BENCH_RTRT = 0,  /* `threads` parties in a tight loop through rtrt's frame barrier */
    RTRT_BARRIER_BENCH_PTHREAD,   /* the same through pthread_barrier_wait, for comparison */
    RTRT_BARRIER_BENCH_FRAME,     /* as frames use it: `threads` workers rendering 50 us "frames" and a
                                   * master that arrives first and sleeps, as the pool's does */
    RTRT_BARRIER_BENCH_FRAME_MASTER_SPINS /* the same with the master counted as a spinner */
} rtrt_barrier_bench_kind;

typedef struct rtrt_barrier_bench_desc {
    rtrt_barrier_bench_kind kind;
    int threads;  /* parties (workers for the FRAME kinds), 2..RTRT_MAX_THREADS; 0 = 2 */
    int episodes; /* barrier episodes timed, >= 1; 0 = 20000 */
} rtrt_barrier_bench_desc;

typedef struct rtrt_barrier_bench_result {
    /* per episode, ns: thread 0's wait (RTRT, PTHREAD), or from the last
     * worker's arrival to the last worker running again (FRAME kinds) */
    double mean_ns, median_ns;
    double total_s; /* the whole run, threads started and joined */
} rtrt_barrier_bench_result;

/* RTRT_ERR_INVALID_ARGUMENT for a bad descriptor, RTRT_ERR_OUT_OF_MEMORY
 * when the threads or the per-episode records cannot be had. */
rtrt_status rtrt_barrier_benchmark(const rtrt_barrier_bench_desc *desc, rtrt_barrier_bench_result *out);

/* The costs the schedule model charges, in ns. */
typedef struct rtrt_sim_costs {
    double claim_ns;            /* a processor's cost of one fetch-and-add on the job counter */
    double serial_ns;           /* the counter's cache line serves one claim per this */
    double barrier_per_proc_ns; /* the frame barrier costs this x P (one atomic arrival each) */
} rtrt_sim_costs;

/* What one replayed frame gives. */
typedef struct rtrt_sim_result {
    double makespan_ns; /* predicted frame time: the last processor out of the barrier */
    double work_ns;     /* sum of the tile costs */
    double overhead_ns; /* claims + barrier on the critical path's processor */
    double idle_ns;     /* summed waiting of all processors at the barrier */
    uint32_t jobs;
} rtrt_sim_result;

/* Replays measured per-tile costs (ns, `tiles` of them) through schedule s
 * on `procs` virtual processors: the job list the renderer builds for that
 * schedule, one shared counter that serves one claim at a time, and a
 * barrier at the end. How rtrt predicts scaling past the cores it can
 * measure. RTRT_ERR_INVALID_ARGUMENT for a bad schedule, procs < 1, or a
 * cost that is not finite and non-negative (a tile's or one in c);
 * RTRT_ERR_OUT_OF_MEMORY. */
rtrt_status rtrt_schedule_simulate(const double *tile_ns, uint32_t tiles, int procs, rtrt_schedule s,
                                   const rtrt_sim_costs *c, rtrt_sim_result *out);

/* Measures one of the model's costs on this machine (a few tens of ms):
 * claim: one uncontended fetch-and-add; serial: two threads fighting over
 * one counter, the interval between claims it serves; barrier: half of the
 * median 2-thread episode of rtrt's barrier. RTRT_ERR_OUT_OF_MEMORY when the
 * threads it needs cannot be started. */
typedef enum rtrt_sim_cost {
    RTRT_SIM_COST_CLAIM = 0,
    RTRT_SIM_COST_SERIAL,
    RTRT_SIM_COST_BARRIER
} rtrt_sim_cost;
rtrt_status rtrt_sim_cost_measure(rtrt_sim_cost which, double *ns);

/* The network costs of rtrt_dist_simulate: what `rtrt simulate --ranks`
 * charges (measured by rtrt_dist_measure under mpirun, or given). */
typedef struct rtrt_net_costs {
    double claim_ns;     /* one remote fetch-and-op round trip to rank 0 */
    double bytes_per_ns; /* put bandwidth into rank 0's framebuffer (GB/s) */
    int batch;           /* jobs one remote claim takes: 1 = the flat queue; 0 = threads (two-level) */
} rtrt_net_costs;

/* rtrt_schedule_simulate for `ranks` MPI ranks of `threads` threads each,
 * as src/dist/ runs them: the job list of ranks x threads workers, claims
 * through the rank's batch or remotely on rank 0's counter, tiles put to
 * rank 0, a barrier across ranks. Errors as rtrt_schedule_simulate's, and
 * RTRT_ERR_INVALID_ARGUMENT for a network cost that is not a finite time
 * (a bandwidth must be positive). */
rtrt_status rtrt_dist_simulate(const double *tile_ns, uint32_t tiles, int ranks, int threads, rtrt_schedule s,
                               const rtrt_sim_costs *c, const rtrt_net_costs *net, rtrt_sim_result *out);


/* ---- distributed rendering: MPI ranks (src/dist/) ----
 * Under mpirun every rank runs the same command: it loads the same scene,
 * builds the same job list for all ranks' threads together and claims
 * jobs from one counter on rank 0 (MPI_Fetch_and_op, passive target);
 * finished tiles go to rank 0's framebuffer by one-sided puts; one barrier
 * across ranks ends a frame. The kernel depends only on pixel and sample,
 * so the image is the single-process one, bit for bit. Built when CMake
 * finds MPI; without it, or without mpirun, there is one rank and every
 * call below is a no-op that says so. */

/* 1 when rtrt was built with MPI. */
int rtrt_dist_available(void);
/* Starts MPI when this process was started by mpirun (its environment
 * says so) with more than one rank; returns the number of ranks (1: no
 * MPI, the tool behaves as a single process). Ranks above 0 send standard
 * output to /dev/null and keep their standard error for rtrt_dist_agree:
 * only rank 0 prints. Call once, first thing in main. */
int rtrt_dist_init(int *argc, char ***argv);
/* Ends MPI (a no-op with one rank). exit_code non-zero on some ranks only
 * would leave the others waiting: then the job is aborted instead. */
void rtrt_dist_finalize(int exit_code);
int rtrt_dist_rank(void);
int rtrt_dist_size(void);
/* Every rank says whether it got this far (collective); 1 when all did.
 * When a rank failed and rank 0 did not, rank 0 prints the first failed
 * rank's last message line on its standard error, so the user sees one
 * message whichever rank could not go on. */
int rtrt_dist_agree(int ok);
/* The same message once (rank 0's standard error) and the job's end, from
 * one rank alone, when the others cannot be told otherwise. */
void rtrt_dist_abort(const char *message, int exit_code);

#define RTRT_DIST_QUEUE_LIST(X)                                                                  \
    X(RTRT_DIST_QUEUE_TWO_LEVEL, "two-level") /* a rank claims a batch remotely, its threads share it */ \
    X(RTRT_DIST_QUEUE_FLAT, "flat")           /* every claim is a remote fetch-and-op */

typedef enum rtrt_dist_queue {
    RTRT_DIST_QUEUE_DEFAULT = 0,
#define RTRT_DIST_QUEUE_ENUM_(name, text) name,
    RTRT_DIST_QUEUE_LIST(RTRT_DIST_QUEUE_ENUM_)
#undef RTRT_DIST_QUEUE_ENUM_
} rtrt_dist_queue;

#define RTRT_DIST_BARRIER_LIST(X)                                                   \
    X(RTRT_DIST_BARRIER_MPI, "mpi") /* MPI_Barrier */                               \
    X(RTRT_DIST_BARRIER_RMA, "rma") /* a fetch-and-op arrival counter on rank 0, polled */

typedef enum rtrt_dist_barrier {
    RTRT_DIST_BARRIER_DEFAULT = 0,
#define RTRT_DIST_BARRIER_ENUM_(name, text) name,
    RTRT_DIST_BARRIER_LIST(RTRT_DIST_BARRIER_ENUM_)
#undef RTRT_DIST_BARRIER_ENUM_
} rtrt_dist_barrier;

/* "two-level"/"flat", "mpi"/"rma"; -1 for an unknown name. */
int rtrt_dist_queue_parse(const char *text, rtrt_dist_queue *out);
const char *rtrt_dist_queue_name(rtrt_dist_queue q);
int rtrt_dist_barrier_parse(const char *text, rtrt_dist_barrier *out);
const char *rtrt_dist_barrier_name(rtrt_dist_barrier b);

typedef struct rtrt_dist_desc {
    rtrt_dist_queue queue;
    int batch;                 /* jobs a two-level claim takes; 0 = the rank's threads */
    rtrt_dist_barrier barrier;
    int gather_jobs;           /* rank 0 collects every rank's job records (traces) */
    int accumulation;          /* rank 0 keeps every tile's accumulation sum (2 KB more put a tile): frames
                                  may accumulate onto earlier ones, rtrt_renderer_read_linear reads the whole image */
} rtrt_dist_desc;

typedef struct rtrt_dist rtrt_dist;

/* Collective: every rank with its own renderer of the same size. */
rtrt_status rtrt_dist_create(rtrt_renderer *r, const rtrt_dist_desc *desc, rtrt_dist **out);
void rtrt_dist_destroy(rtrt_dist *d);
/* Collective: one frame over all ranks into rank 0's renderer (read it with
 * rtrt_renderer_read_rgba there, and _read_aov when the frame asked for
 * AOVs; rtrt_renderer_stats shows every rank's threads, rank-major). A frame
 * that accumulates onto earlier ones needs the driver's `accumulation`: a
 * rank above 0 fetches a tile's sum from rank 0 before it adds to it, so
 * the pixels are the single process's whoever rendered the tile before. */
rtrt_status rtrt_dist_render_frame(rtrt_dist *d, const rtrt_frame_desc *frame);

/* The last frame's network figures, on rank 0 for every rank. */
typedef struct rtrt_dist_stats {
    int ranks;
    const int *threads;         /* per rank */
    const uint64_t *busy_ns;    /* per rank: its threads' time inside jobs, summed */
    const uint64_t *claims;     /* per rank: remote claims (fetch-and-op round trips) */
    const uint64_t *claim_ns;   /* per rank: time in them, summed */
    const uint64_t *put_bytes;  /* per rank: bytes put into rank 0's framebuffer */
    const uint64_t *puts;       /* per rank: MPI_Put calls */
    const uint64_t *barrier_ns; /* per rank: time in the frame barrier */
    const uint32_t *job_rank;   /* with gather_jobs: the rank of each of rtrt_renderer_stats' jobs */
    uint64_t frame_ns;          /* rank 0: frame start to barrier release */
    uint64_t sync_ns;           /* rank 0: MPI_Win_sync that makes the puts visible to its loads */
    rtrt_dist_queue queue;
    rtrt_dist_barrier barrier;
    int batch;
} rtrt_dist_stats;
void rtrt_dist_get_stats(const rtrt_dist *d, rtrt_dist_stats *out);

/* Rank 0 sends `bytes` at buf to every rank (collective; a no-op with one
 * rank): how the viewer hands out each frame's camera and settings. */
rtrt_status rtrt_dist_broadcast(void *buf, size_t bytes);

/* Measures the network costs `rtrt simulate` charges, on this job's ranks
 * (collective; needs 2 ranks): a remote fetch-and-op round trip to rank 0,
 * ns, and put bandwidth to rank 0, bytes/ns. */
rtrt_status rtrt_dist_measure(double *claim_ns, double *put_bytes_per_ns);

#ifdef __cplusplus
}
#endif
#endif
