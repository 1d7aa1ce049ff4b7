/* triangle8.h — eight triangles tested against one ray at once (AVX2), a
 * whole 8-wide BVH leaf in one pass. The arithmetic is triangle_intersect's
 * (and triangle4_intersect's) lane by lane, in the same order and without
 * fused multiply-adds, so a lane's t, u and v are the scalar test's bit for
 * bit; a lane that lands on an edge in float (the scalar test's
 * double-precision case) is left to the scalar test. The layout needs no
 * AVX; the test is compiled only where __AVX2__ is on. */
#ifndef RTRT_TRIANGLE8_H
#define RTRT_TRIANGLE8_H

#include "triangle.h"
#if defined(__AVX2__)
#include <immintrin.h>
#endif

typedef struct triangle8 {
    float v[3][3][8];  /* vertex k, axis a, lane i: v[k][a][i] */
    uint32_t index[8]; /* each lane's triangle in the scene's array (unused lanes repeat lane 0) */
} triangle8;

static inline void triangle8_set(triangle8 *q, int lane, const triangle *t, uint32_t index)
{
    const vec3 *p[3] = {&t->v0, &t->v1, &t->v2};
    for (int k = 0; k < 3; k++) {
        q->v[k][0][lane] = p[k]->x;
        q->v[k][1][lane] = p[k]->y;
        q->v[k][2][lane] = p[k]->z;
    }
    q->index[lane] = index;
}

#if defined(__AVX2__)
/* Lanes among `live` whose triangle r hits inside (r->tmin, tmax), or
 * (r->tmin, tmax] where `inclusive` (the packet walk's test for exact ties,
 * scene_trace8_packet.c), with t, u, v; *edge gets the live lanes the
 * scalar test must decide. Only the accepting compare differs: t, u and v
 * are the same either way. */
static inline int triangle8_intersect_to(const triangle8 *q, int live, const ray *r, float tmax, int inclusive,
                                         float t[8], float u[8], float v[8], int *edge)
{
    const float o[3] = {r->o.x, r->o.y, r->o.z};
    __m256 okx = _mm256_set1_ps(o[r->kx]), oky = _mm256_set1_ps(o[r->ky]), okz = _mm256_set1_ps(o[r->kz]);
    __m256 sx = _mm256_set1_ps(r->sx), sy = _mm256_set1_ps(r->sy);
    __m256 az = _mm256_sub_ps(_mm256_loadu_ps(q->v[0][r->kz]), okz);
    __m256 bz = _mm256_sub_ps(_mm256_loadu_ps(q->v[1][r->kz]), okz);
    __m256 cz = _mm256_sub_ps(_mm256_loadu_ps(q->v[2][r->kz]), okz);
    __m256 ax = _mm256_sub_ps(_mm256_sub_ps(_mm256_loadu_ps(q->v[0][r->kx]), okx), _mm256_mul_ps(sx, az));
    __m256 ay = _mm256_sub_ps(_mm256_sub_ps(_mm256_loadu_ps(q->v[0][r->ky]), oky), _mm256_mul_ps(sy, az));
    __m256 bx = _mm256_sub_ps(_mm256_sub_ps(_mm256_loadu_ps(q->v[1][r->kx]), okx), _mm256_mul_ps(sx, bz));
    __m256 by = _mm256_sub_ps(_mm256_sub_ps(_mm256_loadu_ps(q->v[1][r->ky]), oky), _mm256_mul_ps(sy, bz));
    __m256 cx = _mm256_sub_ps(_mm256_sub_ps(_mm256_loadu_ps(q->v[2][r->kx]), okx), _mm256_mul_ps(sx, cz));
    __m256 cy = _mm256_sub_ps(_mm256_sub_ps(_mm256_loadu_ps(q->v[2][r->ky]), oky), _mm256_mul_ps(sy, cz));
    __m256 U = _mm256_sub_ps(_mm256_mul_ps(cx, by), _mm256_mul_ps(cy, bx));
    __m256 V = _mm256_sub_ps(_mm256_mul_ps(ax, cy), _mm256_mul_ps(ay, cx));
    __m256 W = _mm256_sub_ps(_mm256_mul_ps(bx, ay), _mm256_mul_ps(by, ax));
    __m256 zero = _mm256_setzero_ps();
    *edge = _mm256_movemask_ps(_mm256_or_ps(_mm256_or_ps(_mm256_cmp_ps(U, zero, _CMP_EQ_OQ), _mm256_cmp_ps(V, zero, _CMP_EQ_OQ)),
                                            _mm256_cmp_ps(W, zero, _CMP_EQ_OQ))) &
            live;
    __m256 neg = _mm256_or_ps(_mm256_or_ps(_mm256_cmp_ps(U, zero, _CMP_LT_OQ), _mm256_cmp_ps(V, zero, _CMP_LT_OQ)),
                              _mm256_cmp_ps(W, zero, _CMP_LT_OQ));
    __m256 pos = _mm256_or_ps(_mm256_or_ps(_mm256_cmp_ps(U, zero, _CMP_GT_OQ), _mm256_cmp_ps(V, zero, _CMP_GT_OQ)),
                              _mm256_cmp_ps(W, zero, _CMP_GT_OQ));
    __m256 det = _mm256_add_ps(_mm256_add_ps(U, V), W);
    __m256 T = _mm256_mul_ps(_mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(U, az), _mm256_mul_ps(V, bz)), _mm256_mul_ps(W, cz)),
                             _mm256_set1_ps(r->sz));
    __m256 rcp = _mm256_div_ps(_mm256_set1_ps(1.0f), det);
    __m256 tt = _mm256_mul_ps(T, rcp);
    /* cmpneq as SSE's: true on NaN (unordered) */
    __m256 ok = _mm256_andnot_ps(_mm256_and_ps(neg, pos), _mm256_cmp_ps(det, zero, _CMP_NEQ_UQ));
    __m256 far = _mm256_set1_ps(tmax);
    ok = _mm256_and_ps(ok, _mm256_and_ps(_mm256_cmp_ps(tt, _mm256_set1_ps(r->tmin), _CMP_GT_OQ),
                                         inclusive ? _mm256_cmp_ps(tt, far, _CMP_LE_OQ) : _mm256_cmp_ps(tt, far, _CMP_LT_OQ)));
    int mask = _mm256_movemask_ps(ok) & live & ~*edge;
    if (mask) {
        _mm256_storeu_ps(t, tt);
        _mm256_storeu_ps(u, _mm256_mul_ps(V, rcp));
        _mm256_storeu_ps(v, _mm256_mul_ps(W, rcp));
    }
    return mask;
}

/* Lanes among `live` whose triangle r hits inside (r->tmin, r->tmax) (bit
 * i), with t, u, v; *edge gets the live lanes the scalar test must decide. */
static inline int triangle8_intersect(const triangle8 *q, int live, const ray *r, float t[8], float u[8], float v[8],
                                      int *edge)
{
    return triangle8_intersect_to(q, live, r, r->tmax, 0, t, u, v, edge);
}
#endif

#endif
