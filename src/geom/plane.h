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

#endif
