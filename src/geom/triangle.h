/* triangle.h — watertight ray/triangle intersection (Woop, Benthin, Wald,
 * JCGT 2013): no ray slips through the shared edge of two triangles. */
#ifndef RTRT_TRIANGLE_H
#define RTRT_TRIANGLE_H

#include "ray.h"

typedef struct triangle {
    vec3 v0, v1, v2;
} triangle;

static inline aabb triangle_bounds(const triangle *tr)
{
    aabb b = aabb_grow(aabb_grow(aabb_grow(aabb_empty(), tr->v0), tr->v1), tr->v2);
    return b;
}

/* On a hit sets *t and the barycentrics (u, v) of v1 and v2. */
static inline int triangle_intersect(const triangle *tr, const ray *r, float *t, float *bu, float *bv)
{
    vec3 A = v3_sub(tr->v0, r->o), B = v3_sub(tr->v1, r->o), C = v3_sub(tr->v2, r->o);
    float az = v3_get(A, r->kz), bz = v3_get(B, r->kz), cz = v3_get(C, r->kz);
    float ax = v3_get(A, r->kx) - r->sx * az, ay = v3_get(A, r->ky) - r->sy * az;
    float bx = v3_get(B, r->kx) - r->sx * bz, by = v3_get(B, r->ky) - r->sy * bz;
    float cx = v3_get(C, r->kx) - r->sx * cz, cy = v3_get(C, r->ky) - r->sy * cz;
    float U = cx * by - cy * bx;
    float V = ax * cy - ay * cx;
    float W = bx * ay - by * ax;
    if (U == 0.0f || V == 0.0f || W == 0.0f) {
        /* on an edge in float: decide in double so neighbours agree */
        U = (float)((double)cx * by - (double)cy * bx);
        V = (float)((double)ax * cy - (double)ay * cx);
        W = (float)((double)bx * ay - (double)by * ax);
    }
    if ((U < 0.0f || V < 0.0f || W < 0.0f) && (U > 0.0f || V > 0.0f || W > 0.0f)) return 0;
    float det = U + V + W;
    if (det == 0.0f) return 0;
    float T = (U * az + V * bz + W * cz) * r->sz;
    float rcp = 1.0f / det;
    float tt = T * rcp;
    if (!(tt > r->tmin && tt < r->tmax)) return 0;
    *t = tt;
    *bu = V * rcp;
    *bv = W * rcp;
    return 1;
}

static inline vec3 triangle_normal(const triangle *tr)
{
    return v3_norm(v3_cross(v3_sub(tr->v1, tr->v0), v3_sub(tr->v2, tr->v0)));
}

/* The uniform face (see RTRT_SHAPE_LIST): in the BVH or beside it, hit, normal. */
#define TRIANGLE_IN_BVH 1
static inline int triangle_hit(const triangle *t, const ray *r, prim_hit *h)
{
    return triangle_intersect(t, r, &h->t, &h->u, &h->v);
}

#endif
