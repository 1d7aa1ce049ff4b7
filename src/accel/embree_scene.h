/* embree_scene.h — rtrt's Embree 3 backend, in rtrt's own terms: a device
 * and a scene holding one triangle mesh and any number of user geometries
 * whose bounds and hit tests are the caller's functions. Single rays
 * (rtcIntersect1 / rtcOccluded1) from the caller's threads; the ray keeps
 * rtrt's layout, and a query payload of the caller's reaches every user
 * test through an extended RTCIntersectContext. Knows nothing of scenes:
 * the glue that fills one from an rtrt_scene is src/scene/scene_embree.c.
 * Built only with Embree (RTRT_HAVE_EMBREE). */
#ifndef RTRT_EMBREE_SCENE_H
#define RTRT_EMBREE_SCENE_H

#include <stddef.h>
#include <stdint.h>

#include "../core/vec.h"
#include "../geom/ray.h"
#include "../par/context.h"

typedef struct embree_scene embree_scene;

/* A user geometry's primitive, in rtrt's terms. user is the pointer given
 * to embree_scene_add_user, query the one given to embree_intersect /
 * embree_occluded. intersect tests primitive prim against r (r->tmax the
 * closest hit so far); on a closer hit it records what it needs in the
 * query, sets r->tmax to the hit's distance and returns 1. */
typedef aabb (*embree_bounds_fn)(const void *user, uint32_t prim);
typedef int (*embree_intersect_fn)(void *query, const void *user, uint32_t prim, ray *r);
typedef int (*embree_occluded_fn)(void *query, const void *user, uint32_t prim, const ray *r);

/* A new device and an empty scene; errors (and every later Embree error)
 * become ctx's last error. NULL on failure (the message is in ctx). */
embree_scene *embree_scene_create(rtrt_context *ctx);
void embree_scene_destroy(embree_scene *es);

/* n triangles, each 3 vertices of 3 floats at xyz + i * stride_bytes: copied
 * into Embree's buffers. geom_id gets the geometry's id. 0, or -1 (ctx says why). */
int embree_scene_add_triangles(embree_scene *es, const float *xyz, size_t stride_bytes, uint32_t n, uint32_t *geom_id);
/* n primitives of one kind as user geometry. */
int embree_scene_add_user(embree_scene *es, uint32_t n, const void *user, embree_bounds_fn bounds,
                          embree_intersect_fn intersect, embree_occluded_fn occluded, uint32_t *geom_id);
/* Builds the BVH. 0, or -1 (ctx says why). */
int embree_scene_commit(embree_scene *es);
/* Bytes Embree holds for the scene (BVH, buffers), by its memory monitor. */
size_t embree_scene_bytes(const embree_scene *es);

typedef struct embree_hit {
    uint32_t geom, prim;
    float t, u, v; /* u, v: barycentrics of vertices 1 and 2 (triangles; 0 for user geometry) */
} embree_hit;

/* Closest hit in (r->tmin, r->tmax): 1 and h filled (r->tmax shrunk), or 0. */
int embree_intersect(const embree_scene *es, void *query, ray *r, embree_hit *h);
/* Any hit in (r->tmin, r->tmax). */
int embree_occluded(const embree_scene *es, void *query, const ray *r);

#endif
