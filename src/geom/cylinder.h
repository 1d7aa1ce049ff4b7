/* cylinder.h — capped cylinders between two points. */
#ifndef RTRT_CYLINDER_H
#define RTRT_CYLINDER_H

#include "disc.h"

typedef struct cylinder {
    vec3 base, axis; /* unit axis from base to top */
    float height, r;
    uint32_t mat;
} cylinder;

static inline aabb cylinder_bounds(const cylinder *c)
{
    disc a = {c->base, c->axis, c->r, 0};
    disc b = {v3_madd(c->base, c->axis, c->height), c->axis, c->r, 0};
    return aabb_union(disc_bounds(&a), disc_bounds(&b));
}

/* part: 0 side, 1 base cap, 2 top cap. */
static inline int cylinder_intersect(const cylinder *c, const ray *r, float *t, int *part)
{
    vec3 oc = v3_sub(r->o, c->base);
    float dz = v3_dot(r->d, c->axis), oz = v3_dot(oc, c->axis);
    vec3 dp = v3_madd(r->d, c->axis, -dz), op = v3_madd(oc, c->axis, -oz);
    float best = r->tmax;
    int found = 0;
    float a = v3_dot(dp, dp);
    if (a > 0.0f) {
        float b = v3_dot(op, dp), cc = v3_dot(op, op) - c->r * c->r;
        float disc = b * b - a * cc;
        if (disc >= 0.0f) {
            float sq = sqrtf(disc);
            float q = -b - copysignf(sq, b);
            float roots[2] = {cc / q, q / a};
            if (q == 0.0f) roots[0] = roots[1] = -b / a;
            for (int i = 0; i < 2; i++) {
                float tt = roots[i];
                if (tt > r->tmin && tt < best) {
                    float z = oz + tt * dz;
                    if (z >= 0.0f && z <= c->height) {
                        best = tt;
                        *part = 0;
                        found = 1;
                    }
                }
            }
        }
    }
    float tt;
    ray sub = *r;
    sub.tmax = best;
    if (disc_hit_at(c->base, c->axis, c->r, &sub, &tt)) {
        best = tt;
        sub.tmax = tt;
        *part = 1;
        found = 1;
    }
    if (disc_hit_at(v3_madd(c->base, c->axis, c->height), c->axis, c->r, &sub, &tt)) {
        best = tt;
        *part = 2;
        found = 1;
    }
    if (found) *t = best;
    return found;
}

static inline vec3 cylinder_normal(const cylinder *c, vec3 p, int part)
{
    if (part == 1) return v3_neg(c->axis);
    if (part == 2) return c->axis;
    vec3 q = v3_sub(p, c->base);
    return v3_norm(v3_madd(q, c->axis, -v3_dot(q, c->axis)));
}

/* The uniform face (see RTRT_SHAPE_LIST): in the BVH or beside it, hit, normal. */
#define CYLINDER_IN_BVH 1
static inline int cylinder_hit(const cylinder *c, const ray *r, prim_hit *h)
{
    return cylinder_intersect(c, r, &h->t, &h->part);
}
static inline vec3 cylinder_surface_normal(const cylinder *c, vec3 p, const hit *h) { return cylinder_normal(c, p, h->sub); }

#endif
