/* scene.h — the rtrt_scene internals: primitive arrays, the BVH over the
 * bounded ones, and the closest-hit / any-hit queries the shader uses. */
#ifndef RTRT_SCENE_H
#define RTRT_SCENE_H

#include "../accel/bvh.h"
#include "../accel/bvh4.h"
#include "../accel/bvh8.h"
#include "../par/context.h"
#include "../geom/box.h"
#include "../geom/cylinder.h"
#include "../geom/disc.h"
#include "../geom/plane.h"
#include "../geom/quad.h"
#include "../geom/sphere.h"
#include "../geom/surface.h"
#include "../geom/triangle.h"
#include "../geom/triangle4.h"
#include "../geom/triangle8.h"
#include "../volume/volume.h"
#include "texture.h"
#include "rtrt.h"

/* A primitive reference: the kind in the top 4 bits, the index below. The
 * kinds are the shapes of RTRT_SHAPE_LIST, then volumes. */
enum prim_type {
#define PRIM_ENUM_(KIND, name, plural, shading, params) PRIM_##KIND,
    RTRT_SHAPE_LIST(PRIM_ENUM_, RTRT_SHAPE_NO_PARAMS_)
#undef PRIM_ENUM_
    PRIM_VOLUME,
    PRIM_KIND_COUNT
};
_Static_assert(PRIM_KIND_COUNT <= 16, "a primitive reference holds the kind in 4 bits");
#define VOLUME_IN_BVH 1

#define PRIM_REF(type, index) (((uint32_t)(type) << 28) | (uint32_t)(index))
#define PRIM_TYPE(ref) ((ref) >> 28)
#define PRIM_INDEX(ref) ((ref) & 0x0fffffffu)
#define PRIM_MAX_INDEX 0x0fffffffu

/* Per-triangle shading data beside the compact intersection data. */
typedef struct triangle_shading {
    uint32_t mat;
    uint32_t normals; /* index of the first of 3 vertex normals, or UINT32_MAX */
    uint32_t uvs;     /* index of the first of 3 vertex UVs, or UINT32_MAX */
} triangle_shading;

typedef struct uv2 {
    float u, v;
} uv2;

#define SCENE_ARRAY(type, name) \
    type *name;                 \
    uint32_t name##_count, name##_cap

struct rtrt_scene {
    rtrt_context *ctx;
    SCENE_ARRAY(rtrt_material, materials);
    SCENE_ARRAY(rtrt_light, lights);
    rtrt_ambient ambient;
    vec3 background;
    /* one array per shape kind: spheres, triangles, quads, ... */
#define SCENE_SHAPE_ARRAY_(KIND, name, plural, shading, params) SCENE_ARRAY(name, plural);
    RTRT_SHAPE_LIST(SCENE_SHAPE_ARRAY_, RTRT_SHAPE_NO_PARAMS_)
#undef SCENE_SHAPE_ARRAY_
    SCENE_ARRAY(triangle_shading, tri_shading); /* beside triangles: material, normals, UVs */
    SCENE_ARRAY(vec3, normals);
    SCENE_ARRAY(uv2, uvs);
    SCENE_ARRAY(volume_instance, volumes);
    SCENE_ARRAY(rtrt_volume *, owned_volumes); /* loaded by rtrt_scene_load */
    SCENE_ARRAY(texture, textures);            /* id k is textures[k - 1] */
    texture env, env_ambient;                  /* environment map and its blurred copy; rgb NULL if none */
    uint32_t *leaf_refs; /* primitive references in BVH leaf order */
    bvh tree;   /* the binary SAH tree as built (kept for its figures and tests) */
    /* What traversal walks, collapsed from tree: the 8-wide tree when the
     * CPU has AVX2 (checked at commit; RTRT_BVH_WIDTH=4 forces the other),
     * else the 4-wide one. Only the chosen one is built. */
    int wide8;  /* nonzero: tree8 and tri8 (scene_trace8.c), else tree4 and tri4 */
    bvh4 tree4;
    /* leaves of triangles only, four to a pack (BVH4_PACKED leaves point here) */
    SCENE_ARRAY(triangle4, tri4);
    bvh8 tree8;
    /* leaves of triangles only, one pack of eight each (BVH8_PACKED leaves point here) */
    SCENE_ARRAY(triangle8, tri8);
    int use_embree;            /* trace through `embree` (the accel is RTRT_ACCEL_EMBREE and it is built) */
    rtrt_accel_kind accel;     /* the backend chosen (rtrt_scene_set_accel) */
    int bvh_built;             /* tree and leaf_refs hold the scene (committed with, or switched to, the BVH) */
    double build_seconds, build_cpu_seconds; /* the last accelerator build (rtrt_scene_build_seconds) */
    struct embree_scene *embree; /* the Embree backend's scene once built (scene_embree.c), else NULL */
    uint32_t embree_triangles; /* Embree's geometry id of the triangle mesh */
    aabb bounds;
    float epsilon; /* secondary-ray offset, scaled to the scene */
    int committed;
    SCENE_ARRAY(rtrt_transfer_function *, owned_tfs); /* rtrt_scene_adopt_transfer_function (scene_dvr.c) */
};

/* What a frame's rays see: the scene and the volume styles frozen for it. */
#define SCENE_BLOCKER_LIGHTS 8

typedef struct trace_ctx {
    const rtrt_scene *scene;
    const rtrt_volume_style *styles; /* one per volume */
    uint64_t rays;
    uint32_t rng;                    /* seeded per pixel and sample: jitter never depends on the thread */
    /* rng's seed, hashed on the first draw (render/shade.c) rather than for
     * every pixel: emissive hits (slices, MIP) and misses never draw, and
     * the hash was 4 % of a slice frame's instructions. 0: rng is seeded. */
    int rng_pending;
    uint32_t rng_seed[3];
    uint64_t hidden_volumes;         /* bit i: volume i is not hit (the DVR shader marches it itself) */
    /* per light (the first SCENE_BLOCKER_LIGHTS): the primitive that last
     * blocked a shadow ray to it, as scene_occluded's memo (ref + 1; 0: none) */
    uint32_t blocker[SCENE_BLOCKER_LIGHTS];
    /* the march of the DVR hit the next shade_dvr call shades, done ahead with
     * the pixel's neighbours (render/shade_dvr.c: shade_dvr_prepare); NULL: none */
    const struct dvr_result *dvr_pre;
    /* the frame's isosurface cell masks, one per volume (entries may be
     * NULL), or NULL: render/frame_state.h */
    volume_cellmask *const *cellmasks;
} trace_ctx;

/* Volume i's cell masks for tc's frame, or NULL. */
static inline const volume_cellmask *scene_cellmask(const trace_ctx *tc, uint32_t i)
{
    return tc->cellmasks ? tc->cellmasks[i] : NULL;
}

/* Whether volume i is hidden from tc's rays (render/shade_dvr.c). */
static inline int scene_volume_hidden(const trace_ctx *tc, uint32_t i)
{
    return i < 64 && ((tc->hidden_volumes >> i) & 1u);
}

/* Frees what rtrt_scene_adopt_transfer_function gave the scene (scene_dvr.c). */
void scene_free_tfs(rtrt_scene *s);
/* Checks the DVR, slice and colour-map fields of a style (scene_dvr.c). */
rtrt_status scene_dvr_style_check(rtrt_scene *s, rtrt_volume_style *st);

/* Room for one more owned volume; 0 on success. */
int scene_reserve_owned(rtrt_scene *s);

/* Closest hit in (r->tmin, r->tmax); shrinks r->tmax. */
int scene_intersect(trace_ctx *tc, ray *r, hit *h);
/* Any opaque hit in (r->tmin, r->tmax). blocker, where not NULL, is a memo
 * kept between calls: a primitive of the BVH (ref + 1; 0: none) tested
 * before the walk, and set to the primitive that blocked this ray when the
 * 8-wide walk finds one. Neighbouring shadow rays to one light mostly meet
 * the same blocker, and the answer is a yes or no that does not depend on
 * which blocker says it, so the image is the same with or without. */
int scene_occluded(trace_ctx *tc, const ray *r, uint32_t *blocker);
void scene_surface(const trace_ctx *tc, const ray *r, const hit *h, surface *sf);
/* Applies the material's texture and bump map to a surface. */
void surface_texture(const rtrt_scene *s, const hit *h, surface *sf);

#endif
