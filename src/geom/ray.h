/* ray.h — rays and hit records, with the per-ray constants that the
 * watertight triangle test and the BVH slab test precompute once. */
#ifndef RTRT_RAY_H
#define RTRT_RAY_H

#include <stdint.h>

#include "../core/vec.h"

typedef struct ray {
    vec3 o, d;
    float tmin, tmax;
    /* derived by ray_prepare */
    vec3 inv_d;
    int kx, ky, kz;         /* watertight triangle test: axis permutation */
    float sx, sy, sz;       /* and shear constants */
} ray;

typedef struct hit {
    float t;
    float u, v;      /* triangle/quad parameters; MIP value for a volume */
    uint32_t prim;   /* primitive reference (type << 28 | index) */
    int sub;         /* volume: which isosurface */
    vec3 n;          /* geometric normal when the primitive computed it (volumes) */
} hit;

/* What a shape's hit test reports, the same for every kind (the uniform
 * face the scene's generated dispatch calls): the distance, two surface
 * parameters (barycentrics, plane coordinates) and which part was hit. */
typedef struct prim_hit {
    float t, u, v;
    int part;
} prim_hit;

static inline void ray_prepare(ray *r)
{
    r->inv_d = v3(1.0f / r->d.x, 1.0f / r->d.y, 1.0f / r->d.z);
    float ax = fabsf(r->d.x), ay = fabsf(r->d.y), az = fabsf(r->d.z);
    int kz = ax > ay ? (ax > az ? 0 : 2) : (ay > az ? 1 : 2);
    int kx = kz == 2 ? 0 : kz + 1;
    int ky = kx == 2 ? 0 : kx + 1;
    if (v3_get(r->d, kz) < 0.0f) {
        int t = kx;
        kx = ky;
        ky = t;
    }
    r->kx = kx;
    r->ky = ky;
    r->kz = kz;
    float dz = v3_get(r->d, kz);
    r->sx = v3_get(r->d, kx) / dz;
    r->sy = v3_get(r->d, ky) / dz;
    r->sz = 1.0f / dz;
}

static inline ray ray_make(vec3 o, vec3 d, float tmin, float tmax)
{
    ray r;
    r.o = o;
    r.d = d;
    r.tmin = tmin;
    r.tmax = tmax;
    ray_prepare(&r);
    return r;
}

/* Eight rays' origins, reciprocal directions and intervals axis by axis
 * (lane l: ray l), as the AVX2 code that makes a packet's rays has them in
 * registers: what the packet walks' box tests read, stored as vectors and
 * loaded as vectors (gathered from eight rays, or assembled from scalar
 * stores, they would wait on store forwarding). */
typedef struct ray8_soa {
    float ox[8], oy[8], oz[8], ix[8], iy[8], iz[8], tmin[8], tmax[8];
    float dx[8], dy[8], dz[8]; /* the directions (the planes' test) */
} ray8_soa;

/* The same from eight prepared rays, one by one (tests). */
static inline void ray8_soa_fill(ray8_soa *q, const ray r[8])
{
    for (int l = 0; l < 8; l++) {
        q->ox[l] = r[l].o.x, q->oy[l] = r[l].o.y, q->oz[l] = r[l].o.z;
        q->ix[l] = r[l].inv_d.x, q->iy[l] = r[l].inv_d.y, q->iz[l] = r[l].inv_d.z;
        q->tmin[l] = r[l].tmin, q->tmax[l] = r[l].tmax;
        q->dx[l] = r[l].d.x, q->dy[l] = r[l].d.y, q->dz[l] = r[l].d.z;
    }
}

static inline vec3 ray_at(const ray *r, float t) { return v3_madd(r->o, r->d, t); }

/* Slab test of an axis-aligned box; [t0, t1] is the overlap with the ray's
 * interval. tmax is widened by 1 + 2*gamma(3) (Ize 2013) so traversal stays
 * conservative for the watertight triangle test. */
static inline int ray_box(const ray *r, const float lo[3], const float hi[3], float *t0, float *t1)
{
    float tx0 = (lo[0] - r->o.x) * r->inv_d.x, tx1 = (hi[0] - r->o.x) * r->inv_d.x;
    float ty0 = (lo[1] - r->o.y) * r->inv_d.y, ty1 = (hi[1] - r->o.y) * r->inv_d.y;
    float tz0 = (lo[2] - r->o.z) * r->inv_d.z, tz1 = (hi[2] - r->o.z) * r->inv_d.z;
    float near = maxf(maxf(minf(tx0, tx1), minf(ty0, ty1)), maxf(minf(tz0, tz1), r->tmin));
    float far = minf(minf(maxf(tx0, tx1), maxf(ty0, ty1)), minf(maxf(tz0, tz1), r->tmax));
    far *= 1.0000004f;
    *t0 = near;
    *t1 = far;
    return near <= far;
}

#endif
