/* plane.h — infinite planes (floors); unbounded, so they live beside the BVH. */
#ifndef RTRT_PLANE_H
#define RTRT_PLANE_H

#include "ray.h"

typedef struct plane {
    vec3 n; /* unit normal */
    float d; /* n . p = d on the plane */
    uint32_t mat;
} plane;

static inline int plane_intersect(const plane *pl, const ray *r, float *t)
{
    float den = v3_dot(pl->n, r->d);
    if (den == 0.0f) return 0;
    float tt = (pl->d - v3_dot(pl->n, r->o)) / den;
    if (!(tt > r->tmin && tt < r->tmax)) return 0;
    *t = tt;
    return 1;
}

/* The uniform face (see RTRT_SHAPE_LIST): in the BVH or beside it, hit, normal. */
/* unbounded: tested before the BVH, by every ray */
#define PLANE_IN_BVH 0
static inline aabb plane_bounds(const plane *pl)
{
    (void)pl;
    return aabb_empty();
}
static inline int plane_hit(const plane *pl, const ray *r, prim_hit *h) { return plane_intersect(pl, r, &h->t); }
static inline vec3 plane_surface_normal(const plane *pl, vec3 p, const hit *h)
{
    (void)p, (void)h;
    return pl->n;
}

#endif
