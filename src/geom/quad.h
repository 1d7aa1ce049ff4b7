/* quad.h — parallelograms (rectangles when the edges are orthogonal). */
#ifndef RTRT_QUAD_H
#define RTRT_QUAD_H

#include "ray.h"

typedef struct quad {
    vec3 p, e1, e2; /* corner and edges */
    vec3 n;         /* unit normal, e1 x e2 */
    vec3 w;         /* n' / (n' . n') with n' = e1 x e2: solves the plane coordinates */
    uint32_t mat;
} quad;

static inline quad quad_make(vec3 p, vec3 e1, vec3 e2, uint32_t mat)
{
    quad q;
    q.p = p;
    q.e1 = e1;
    q.e2 = e2;
    vec3 nn = v3_cross(e1, e2);
    q.n = v3_norm(nn);
    q.w = v3_scale(nn, 1.0f / v3_dot(nn, nn));
    q.mat = mat;
    return q;
}

static inline aabb quad_bounds(const quad *q)
{
    aabb b = aabb_empty();
    b = aabb_grow(b, q->p);
    b = aabb_grow(b, v3_add(q->p, q->e1));
    b = aabb_grow(b, v3_add(q->p, q->e2));
    b = aabb_grow(b, v3_add(v3_add(q->p, q->e1), q->e2));
    return b;
}

/* On a hit sets *t and the plane coordinates (a, b) in [0,1]^2. */
static inline int quad_intersect(const quad *q, const ray *r, float *t, float *a, float *b)
{
    float den = v3_dot(q->n, r->d);
    if (den == 0.0f) return 0;
    float tt = v3_dot(q->n, v3_sub(q->p, r->o)) / den;
    if (!(tt > r->tmin && tt < r->tmax)) return 0;
    vec3 h = v3_sub(ray_at(r, tt), q->p);
    float alpha = v3_dot(q->w, v3_cross(h, q->e2));
    float beta = v3_dot(q->w, v3_cross(q->e1, h));
    if (alpha < 0.0f || alpha > 1.0f || beta < 0.0f || beta > 1.0f) return 0;
    *t = tt;
    *a = alpha;
    *b = beta;
    return 1;
}

/* The uniform face (see RTRT_SHAPE_LIST): in the BVH or beside it, hit, normal. */
#define QUAD_IN_BVH 1
static inline int quad_hit(const quad *q, const ray *r, prim_hit *h) { return quad_intersect(q, r, &h->t, &h->u, &h->v); }
static inline vec3 quad_surface_normal(const quad *q, vec3 p, const hit *h)
{
    (void)p, (void)h;
    return q->n;
}

#endif
