/* sphere.h — ray/sphere intersection (numerically careful quadratic). */
#ifndef RTRT_SPHERE_H
#define RTRT_SPHERE_H

#include "ray.h"

typedef struct sphere {
    vec3 c;
    float r;
    uint32_t mat;
} sphere;

static inline aabb sphere_bounds(const sphere *s)
{
    aabb b = {v3_sub(s->c, v3s(s->r)), v3_add(s->c, v3s(s->r))};
    return b;
}

/* Nearest t in (tmin, tmax), or 0 if none. Uses the form of Haines et al.
 * (Ray Tracing Gems ch. 7): the discriminant from the distance of the
 * centre to the ray avoids cancellation for small, distant spheres. */
static inline int sphere_intersect(const sphere *s, const ray *r, float *t)
{
    vec3 f = v3_sub(r->o, s->c);
    float a = v3_dot(r->d, r->d);
    float b = -v3_dot(f, r->d);
    vec3 l = v3_madd(f, r->d, b / a);
    float disc = s->r * s->r - v3_dot(l, l);
    if (disc < 0.0f) return 0;
    float c = v3_dot(f, f) - s->r * s->r;
    float q = b + copysignf(sqrtf(a * disc), b);
    float t0 = c / q, t1 = q / a;
    if (t0 > t1) {
        float tmp = t0;
        t0 = t1;
        t1 = tmp;
    }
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

static inline vec3 sphere_normal(const sphere *s, vec3 p) { return v3_scale(v3_sub(p, s->c), 1.0f / s->r); }

/* The uniform face (see RTRT_SHAPE_LIST): in the BVH or beside it, hit, normal. */
#define SPHERE_IN_BVH 1
static inline int sphere_hit(const sphere *s, const ray *r, prim_hit *h) { return sphere_intersect(s, r, &h->t); }
static inline vec3 sphere_surface_normal(const sphere *s, vec3 p, const hit *h)
{
    (void)h;
    return sphere_normal(s, p);
}

#endif
