/* box.h — solid axis-aligned boxes. */
#ifndef RTRT_BOX_H
#define RTRT_BOX_H

#include "ray.h"

typedef struct box {
    float lo[3], hi[3];
    uint32_t mat;
} box;

static inline aabb box_bounds(const box *b)
{
    aabb r = {v3(b->lo[0], b->lo[1], b->lo[2]), v3(b->hi[0], b->hi[1], b->hi[2])};
    return r;
}

static inline int box_intersect(const box *b, const ray *r, float *t)
{
    float t0, t1;
    ray probe = *r;
    probe.tmin = -INFINITY;
    probe.tmax = INFINITY;
    if (!ray_box(&probe, b->lo, b->hi, &t0, &t1)) return 0;
    t1 /= 1.0000004f; /* undo ray_box's conservative widening: this is the real surface */
    if (t0 > r->tmin && t0 < r->tmax) {
        *t = t0;
        return 1;
    }
    if (t1 > r->tmin && t1 < r->tmax) {
        *t = t1;
        return 1;
    }
    return 0;
}

/* The normal of the face nearest to p. */
static inline vec3 box_normal(const box *b, vec3 p)
{
    float best = INFINITY;
    vec3 n = v3(0, 1, 0);
    for (int a = 0; a < 3; a++) {
        float pa = v3_get(p, a);
        float dl = fabsf(pa - b->lo[a]), dh = fabsf(pa - b->hi[a]);
        if (dl < best) {
            best = dl;
            n = v3(a == 0 ? -1.0f : 0.0f, a == 1 ? -1.0f : 0.0f, a == 2 ? -1.0f : 0.0f);
        }
        if (dh < best) {
            best = dh;
            n = v3(a == 0 ? 1.0f : 0.0f, a == 1 ? 1.0f : 0.0f, a == 2 ? 1.0f : 0.0f);
        }
    }
    return n;
}

/* The uniform face (see RTRT_SHAPE_LIST): in the BVH or beside it, hit, normal. */
#define BOX_IN_BVH 1
static inline int box_hit(const box *b, const ray *r, prim_hit *h) { return box_intersect(b, r, &h->t); }
static inline vec3 box_surface_normal(const box *b, vec3 p, const hit *h)
{
    (void)h;
    return box_normal(b, p);
}

#endif
