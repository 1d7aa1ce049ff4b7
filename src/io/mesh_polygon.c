/* mesh_polygon.c — polygons into triangles, and smooth normals for meshes
 * that have none. Done here rather than by assimp's Triangulate and GenSmoothNormals steps:
 * both are quadratic on inputs a small file can hold. Ear clipping one
 * 32000-corner star polygon (900 KB of OBJ) took assimp 50 s, and smoothing
 * with an angle limit compares every vertex with every other at the same
 * position (60000 triangles on two points: minutes). Here both are bounded:
 * ears are clipped from polygons of up to EAR_MAX corners (larger ones are
 * fans), and smoothing looks across at most SMOOTH_MAX_GROUP corners at one
 * position (a larger pile is shaded flat). */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "../core/memory.h"
#include "mesh_polygon.h"

enum { EAR_MAX = 32, SMOOTH_MAX_GROUP = 64 };

size_t mesh_triangulate(const float *pos, const unsigned *c, unsigned n, uint32_t *out)
{
    size_t k = 0;
    unsigned rem[EAR_MAX];
    unsigned m = 0;
    double px[EAR_MAX], py[EAR_MAX], sign = 0;
    if (n > 3 && n <= EAR_MAX) {
        /* Newell's normal: its largest axis is the plane to project on, and
         * its sign there the polygon's orientation in that plane */
        double N[3] = {0, 0, 0};
        for (unsigned i = 0; i < n; i++) {
            const float *a = pos + 3 * (size_t)c[i], *b = pos + 3 * (size_t)c[(i + 1) % n];
            N[0] += ((double)a[1] - b[1]) * ((double)a[2] + b[2]);
            N[1] += ((double)a[2] - b[2]) * ((double)a[0] + b[0]);
            N[2] += ((double)a[0] - b[0]) * ((double)a[1] + b[1]);
        }
        int ax = fabs(N[0]) >= fabs(N[1]) && fabs(N[0]) >= fabs(N[2]) ? 0 : fabs(N[1]) >= fabs(N[2]) ? 1 : 2;
        int u = (ax + 1) % 3, v = (ax + 2) % 3;
        sign = N[ax] > 0 ? 1 : N[ax] < 0 ? -1 : 0;
        for (unsigned i = 0; i < n; i++) {
            px[i] = pos[3 * (size_t)c[i] + u];
            py[i] = pos[3 * (size_t)c[i] + v];
            rem[i] = i;
        }
        m = sign != 0 ? n : 0;
    }
    /* clip ears: a convex corner whose triangle holds no other corner */
    while (m > 3) {
        unsigned j = 0;
        for (; j < m; j++) {
            unsigned ia = rem[(j + m - 1) % m], ib = rem[j], ic = rem[(j + 1) % m];
            double cr = (px[ib] - px[ia]) * (py[ic] - py[ia]) - (py[ib] - py[ia]) * (px[ic] - px[ia]);
            if (cr * sign <= 0) continue;
            int inside = 0;
            for (unsigned q = 0; q < m && !inside; q++) {
                unsigned iq = rem[q];
                if (iq == ia || iq == ib || iq == ic) continue;
                double d1 = (px[ib] - px[ia]) * (py[iq] - py[ia]) - (py[ib] - py[ia]) * (px[iq] - px[ia]);
                double d2 = (px[ic] - px[ib]) * (py[iq] - py[ib]) - (py[ic] - py[ib]) * (px[iq] - px[ib]);
                double d3 = (px[ia] - px[ic]) * (py[iq] - py[ic]) - (py[ia] - py[ic]) * (px[iq] - px[ic]);
                inside = d1 * sign >= 0 && d2 * sign >= 0 && d3 * sign >= 0;
            }
            if (inside) continue;
            out[k++] = c[ia], out[k++] = c[ib], out[k++] = c[ic];
            memmove(rem + j, rem + j + 1, (m - j - 1) * sizeof *rem);
            m--;
            break;
        }
        if (j == m) break; /* no ear (a self-crossing polygon): the rest as a fan */
    }
    if (m == 0) {
        for (unsigned i = 2; i < n; i++) out[k++] = c[0], out[k++] = c[i - 1], out[k++] = c[i];
    } else {
        for (unsigned i = 2; i < m; i++) out[k++] = c[rem[0]], out[k++] = c[rem[i - 1]], out[k++] = c[rem[i]];
    }
    return k;
}

typedef struct corner_key {
    float p[3];
    uint32_t corner;
} corner_key;

static int corner_cmp(const void *a, const void *b)
{
    const corner_key *x = a, *y = b;
    for (int i = 0; i < 3; i++)
        if (x->p[i] != y->p[i]) return x->p[i] < y->p[i] ? -1 : 1;
    return x->corner < y->corner ? -1 : x->corner > y->corner;
}

/* The normal of corner c, from the face normals fn of the corners at its
 * position, members[0..n) in increasing corner order (the sum's order). */
static void smooth_corner(const float *fn, uint32_t c, const uint32_t *members, size_t n, float *cnrm)
{
    const float cos_limit = 0.17364818f; /* cos 80 degrees */
    const float *f = fn + 3 * (c / 3);
    double sum[3] = {f[0], f[1], f[2]};
    if (n <= SMOOTH_MAX_GROUP) {
        sum[0] = sum[1] = sum[2] = 0;
        for (size_t j = 0; j < n; j++) {
            const float *h = fn + 3 * (members[j] / 3);
            if (f[0] * h[0] + f[1] * h[1] + f[2] * h[2] >= cos_limit) sum[0] += h[0], sum[1] += h[1], sum[2] += h[2];
        }
    }
    double len = sqrt(sum[0] * sum[0] + sum[1] * sum[1] + sum[2] * sum[2]);
    /* a degenerate triangle (never hit) gets any unit normal */
    for (int k = 0; k < 3; k++) cnrm[3 * c + k] = len > 0 ? (float)(sum[k] / len) : (k == 2 ? 1.0f : 0.0f);
}

/* The corners at one position, found by sorting (corner_key, corner_cmp):
 * runs of bit-equal positions in float order, each run by corner. */
static int smooth_sorted(const float *cpos, size_t nc, const float *fn, float *cnrm)
{
    corner_key *keys = mem_malloc(nc * sizeof *keys + 1);
    uint32_t *members = mem_malloc(nc * sizeof *members + 1);
    if (!keys || !members) {
        mem_free(keys);
        mem_free(members);
        return -1;
    }
    for (size_t c = 0; c < nc; c++) {
        memcpy(keys[c].p, cpos + 3 * c, sizeof keys[c].p);
        keys[c].corner = (uint32_t)c;
    }
    qsort(keys, nc, sizeof *keys, corner_cmp);
    for (size_t g0 = 0, g1; g0 < nc; g0 = g1) {
        for (g1 = g0 + 1; g1 < nc && memcmp(keys[g1].p, keys[g0].p, sizeof keys[g0].p) == 0; g1++) {
        }
        for (size_t i = g0; i < g1; i++) members[i - g0] = keys[i].corner;
        for (size_t i = g0; i < g1; i++) smooth_corner(fn, keys[i].corner, members, g1 - g0, cnrm);
    }
    mem_free(keys);
    mem_free(members);
    return 0;
}

/* The same groups by hashing the positions' bits, in linear time: the sort
 * (n log n compares through a function pointer) was 3-4 ms of loading a
 * 4,096-triangle OBJ. Where no coordinate is -0 or NaN, float-equal is
 * bit-equal, so the sort's runs are exactly the bit-equal sets, and each
 * set listed in corner order gives its sums in the sort's order: the same
 * normals bit for bit. With a -0 or a NaN (runs could split or interleave
 * in the sort) the sort decides: 1 to ask for it, -1 out of memory. */
static uint32_t pos_hash(const uint32_t b[3])
{
    uint64_t h = (uint64_t)b[0] * 0x9E3779B97F4A7C15ull ^ (uint64_t)b[1] * 0xC2B2AE3D27D4EB4Full ^
                 (uint64_t)b[2] * 0x165667B19E3779F9ull;
    return (uint32_t)(h ^ (h >> 29));
}

static int smooth_hashed(const float *cpos, size_t nc, const float *fn, float *cnrm)
{
    if (nc >= (size_t)1 << 30) return 1;
    for (size_t i = 0; i < 3 * nc; i++) {
        uint32_t b;
        memcpy(&b, cpos + i, sizeof b);
        if (b == 0x80000000u || (b & 0x7fffffffu) > 0x7f800000u) return 1;
    }
    size_t cap = 16;
    while (cap < 2 * nc) cap *= 2;
    uint32_t *slot = mem_malloc(cap * sizeof *slot);     /* a group's first corner + 1, 0 empty */
    uint32_t *group = mem_malloc(nc * sizeof *group + 1); /* corner -> group */
    uint32_t *start = mem_malloc((nc + 1) * sizeof *start);
    uint32_t *members = mem_malloc(nc * sizeof *members + 1);
    int rc = -1;
    if (slot && group && start && members) {
        memset(slot, 0, cap * sizeof *slot);
        uint32_t groups = 0;
        /* slot holds the group's first corner; start[] first counts members */
        for (size_t c = 0; c < nc; c++) {
            uint32_t b[3];
            memcpy(b, cpos + 3 * c, sizeof b);
            size_t i = pos_hash(b) & (cap - 1);
            for (;; i = (i + 1) & (cap - 1)) {
                if (!slot[i]) {
                    slot[i] = (uint32_t)c + 1;
                    group[c] = groups;
                    start[groups++] = 0;
                    break;
                }
                if (memcmp(cpos + 3 * (slot[i] - 1), b, sizeof b) == 0) {
                    group[c] = group[slot[i] - 1];
                    break;
                }
            }
            start[group[c]]++;
        }
        uint32_t at = 0;
        for (uint32_t g = 0; g < groups; g++) {
            uint32_t n = start[g];
            start[g] = at;
            at += n;
        }
        start[groups] = at;
        /* corners in increasing order: each group's list comes out sorted */
        uint32_t *fill = slot; /* reused: a group's next free place */
        memcpy(fill, start, groups * sizeof *fill);
        for (size_t c = 0; c < nc; c++) members[fill[group[c]]++] = (uint32_t)c;
        for (size_t c = 0; c < nc; c++) {
            uint32_t g = group[c];
            smooth_corner(fn, (uint32_t)c, members + start[g], start[g + 1] - start[g], cnrm);
        }
        rc = 0;
    }
    mem_free(slot);
    mem_free(group);
    mem_free(start);
    mem_free(members);
    return rc;
}

/* Each triangle's unit normal (0 for a degenerate one), 3 floats a triangle. */
static float *face_normals(const float *cpos, size_t nt)
{
    float *fn = mem_malloc(nt * 3 * sizeof(float) + 1);
    if (!fn) return NULL;
    for (size_t t = 0; t < nt; t++) {
        const float *a = cpos + 9 * t, *b = a + 3, *c = a + 6;
        double e1[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, e2[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
        double n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
        double len = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        for (int i = 0; i < 3; i++) fn[3 * t + i] = len > 0 && isfinite(len) ? (float)(n[i] / len) : 0.0f;
    }
    return fn;
}

/* Within 80 degrees: a cube keeps its faces and a sphere stays round. */
int mesh_smooth_normals(const float *cpos, size_t nt, float *cnrm)
{
    float *fn = face_normals(cpos, nt);
    if (!fn) return -1;
    int rc = smooth_hashed(cpos, 3 * nt, fn, cnrm);
    if (rc > 0) rc = smooth_sorted(cpos, 3 * nt, fn, cnrm);
    mem_free(fn);
    return rc;
}

int mesh_smooth_normals_sorted(const float *cpos, size_t nt, float *cnrm)
{
    float *fn = face_normals(cpos, nt);
    int rc = fn ? smooth_sorted(cpos, 3 * nt, fn, cnrm) : -1;
    mem_free(fn);
    return rc;
}
