/* triangle4.h — four triangles tested against one ray at once (SSE), for
 * BVH leaves made only of triangles. The arithmetic is triangle_intersect's
 * lane by lane, in the same order and without fused multiply-adds, so a
 * lane's t, u and v are the scalar test's bit for bit; a lane that lands on
 * an edge in float (the scalar test's double-precision case) is left to the
 * scalar test. */
#ifndef RTRT_TRIANGLE4_H
#define RTRT_TRIANGLE4_H

#include "triangle.h"
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

typedef struct triangle4 {
    float v[3][3][4];   /* vertex k, axis a, lane i: v[k][a][i] */
    uint32_t index[4];  /* each lane's triangle in the scene's array */
    uint32_t count;     /* lanes in use, 1..4 (the others repeat lane 0, never reported) */
    uint32_t pad_[3];
} triangle4;

static inline void triangle4_set(triangle4 *q, int lane, const triangle *t, uint32_t index)
{
    const vec3 *p[3] = {&t->v0, &t->v1, &t->v2};
    for (int k = 0; k < 3; k++) {
        q->v[k][0][lane] = p[k]->x;
        q->v[k][1][lane] = p[k]->y;
        q->v[k][2][lane] = p[k]->z;
    }
    q->index[lane] = index;
}

/* Lanes whose triangle r hits inside (r->tmin, r->tmax) (bit i), with t, u,
 * v; *edge gets the lanes the scalar test must decide instead. */
static inline int triangle4_intersect(const triangle4 *q, const ray *r, float t[4], float u[4], float v[4], int *edge)
{
    int live = (1 << q->count) - 1;
#if defined(__SSE2__)
    const float o[3] = {r->o.x, r->o.y, r->o.z};
    __m128 okx = _mm_set1_ps(o[r->kx]), oky = _mm_set1_ps(o[r->ky]), okz = _mm_set1_ps(o[r->kz]);
    __m128 sx = _mm_set1_ps(r->sx), sy = _mm_set1_ps(r->sy);
    __m128 az = _mm_sub_ps(_mm_load_ps(q->v[0][r->kz]), okz);
    __m128 bz = _mm_sub_ps(_mm_load_ps(q->v[1][r->kz]), okz);
    __m128 cz = _mm_sub_ps(_mm_load_ps(q->v[2][r->kz]), okz);
    __m128 ax = _mm_sub_ps(_mm_sub_ps(_mm_load_ps(q->v[0][r->kx]), okx), _mm_mul_ps(sx, az));
    __m128 ay = _mm_sub_ps(_mm_sub_ps(_mm_load_ps(q->v[0][r->ky]), oky), _mm_mul_ps(sy, az));
    __m128 bx = _mm_sub_ps(_mm_sub_ps(_mm_load_ps(q->v[1][r->kx]), okx), _mm_mul_ps(sx, bz));
    __m128 by = _mm_sub_ps(_mm_sub_ps(_mm_load_ps(q->v[1][r->ky]), oky), _mm_mul_ps(sy, bz));
    __m128 cx = _mm_sub_ps(_mm_sub_ps(_mm_load_ps(q->v[2][r->kx]), okx), _mm_mul_ps(sx, cz));
    __m128 cy = _mm_sub_ps(_mm_sub_ps(_mm_load_ps(q->v[2][r->ky]), oky), _mm_mul_ps(sy, cz));
    __m128 U = _mm_sub_ps(_mm_mul_ps(cx, by), _mm_mul_ps(cy, bx));
    __m128 V = _mm_sub_ps(_mm_mul_ps(ax, cy), _mm_mul_ps(ay, cx));
    __m128 W = _mm_sub_ps(_mm_mul_ps(bx, ay), _mm_mul_ps(by, ax));
    __m128 zero = _mm_setzero_ps();
    *edge = _mm_movemask_ps(_mm_or_ps(_mm_or_ps(_mm_cmpeq_ps(U, zero), _mm_cmpeq_ps(V, zero)), _mm_cmpeq_ps(W, zero))) & live;
    __m128 neg = _mm_or_ps(_mm_or_ps(_mm_cmplt_ps(U, zero), _mm_cmplt_ps(V, zero)), _mm_cmplt_ps(W, zero));
    __m128 pos = _mm_or_ps(_mm_or_ps(_mm_cmpgt_ps(U, zero), _mm_cmpgt_ps(V, zero)), _mm_cmpgt_ps(W, zero));
    __m128 det = _mm_add_ps(_mm_add_ps(U, V), W);
    __m128 T = _mm_mul_ps(_mm_add_ps(_mm_add_ps(_mm_mul_ps(U, az), _mm_mul_ps(V, bz)), _mm_mul_ps(W, cz)),
                          _mm_set1_ps(r->sz));
    __m128 rcp = _mm_div_ps(_mm_set1_ps(1.0f), det);
    __m128 tt = _mm_mul_ps(T, rcp);
    __m128 ok = _mm_andnot_ps(_mm_and_ps(neg, pos), _mm_cmpneq_ps(det, zero));
    ok = _mm_and_ps(ok, _mm_and_ps(_mm_cmpgt_ps(tt, _mm_set1_ps(r->tmin)), _mm_cmplt_ps(tt, _mm_set1_ps(r->tmax))));
    _mm_storeu_ps(t, tt);
    _mm_storeu_ps(u, _mm_mul_ps(V, rcp));
    _mm_storeu_ps(v, _mm_mul_ps(W, rcp));
    return _mm_movemask_ps(ok) & live & ~*edge;
#else
    int hits = 0;
    *edge = 0;
    for (int i = 0; i < (int)q->count; i++) {
        triangle tr = {v3(q->v[0][0][i], q->v[0][1][i], q->v[0][2][i]), v3(q->v[1][0][i], q->v[1][1][i], q->v[1][2][i]),
                       v3(q->v[2][0][i], q->v[2][1][i], q->v[2][2][i])};
        hits |= triangle_intersect(&tr, r, &t[i], &u[i], &v[i]) << i;
    }
    return hits;
#endif
}

#endif
