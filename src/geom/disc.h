/* disc.h — flat discs (also the caps of cylinders). */
#ifndef RTRT_DISC_H
#define RTRT_DISC_H

#include "ray.h"

typedef struct disc {
    vec3 c, n;
    float r;
    uint32_t mat;
} disc;

static inline aabb disc_bounds(const disc *d)
{
    /* extent along each axis is r * sqrt(1 - n_axis^2) */
    vec3 e = v3(d->r * sqrtf(fmaxf(0.0f, 1.0f - d->n.x * d->n.x)),
                d->r * sqrtf(fmaxf(0.0f, 1.0f - d->n.y * d->n.y)),
                d->r * sqrtf(fmaxf(0.0f, 1.0f - d->n.z * d->n.z)));
    aabb b = {v3_sub(d->c, e), v3_add(d->c, e)};
    return b;
}

static inline int disc_hit_at(vec3 c, vec3 n, float radius, const ray *r, float *t)
{
    float den = v3_dot(n, r->d);
    if (den == 0.0f) return 0;
    float tt = v3_dot(n, v3_sub(c, r->o)) / den;
    if (!(tt > r->tmin && tt < r->tmax)) return 0;
    vec3 q = v3_sub(ray_at(r, tt), c);
    if (v3_dot(q, q) > radius * radius) return 0;
    *t = tt;
    return 1;
}

static inline int disc_intersect(const disc *d, const ray *r, float *t) { return disc_hit_at(d->c, d->n, d->r, r, t); }

/* The uniform face (see RTRT_SHAPE_LIST): in the BVH or beside it, hit, normal. */
#define DISC_IN_BVH 1
static inline int disc_hit(const disc *d, const ray *r, prim_hit *h) { return disc_intersect(d, r, &h->t); }
static inline vec3 disc_surface_normal(const disc *d, vec3 p, const hit *h)
{
    (void)p, (void)h;
    return d->n;
}

#endif
