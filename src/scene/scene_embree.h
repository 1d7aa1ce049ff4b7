/* scene_embree.h — the glue between an rtrt_scene and the Embree backend
 * (src/accel/embree_scene.c): the scene's triangles become one Embree
 * triangle mesh, every other bounded shape kind and the volumes one user
 * geometry each, whose callbacks are rtrt's own per-kind tests; a hit comes
 * back as rtrt's `hit`, so shading does not know which backend found it.
 * Only built with Embree (RTRT_HAVE_EMBREE). */
#ifndef RTRT_SCENE_EMBREE_H
#define RTRT_SCENE_EMBREE_H

#include "scene.h"

/* Builds s->embree from the scene's arrays. RTRT_OK, or an error on s->ctx. */
rtrt_status scene_embree_build(rtrt_scene *s);
void scene_embree_free(rtrt_scene *s);
/* What Embree holds for the scene (its BVH and buffers), in bytes. */
size_t scene_embree_bytes(const rtrt_scene *s);
/* scene_intersect / scene_occluded over s->embree, without the planes. */
int scene_embree_intersect(trace_ctx *tc, ray *r, hit *h);
int scene_embree_occluded(trace_ctx *tc, const ray *r);

#endif
