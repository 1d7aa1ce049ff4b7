/* bvh4.h — the 4-wide BVH that traversal walks: collapsed from the binary
 * binned-SAH tree (bvh.h), four children's boxes stored axis by axis so one
 * SSE slab test (4 lanes) decides all four at once. A child is an inner
 * node or a leaf of at most BVH_MAX_LEAF primitives of the binary tree's
 * leaf order (bvh.prims). */
#ifndef RTRT_BVH4_H
#define RTRT_BVH4_H

#include <stdint.h>

#include "../geom/ray.h"
#include "bvh.h"
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#define BVH4_EMPTY UINT32_MAX /* an unused child slot */
#define BVH4_PACKED 0x80u     /* count flag: the leaf's primitives live in packs of the owner's */
/* Traversal stack entries: a node pops one entry and pushes at most four,
 * and the 4-wide tree is no deeper than the binary one (< BVH_STACK). */
#define BVH4_STACK (3 * BVH_STACK + 8)

typedef struct bvh4_node {
    /* bounds of the four children, SoA: lo x of child 0..3, hi x, ... */
    float lo_x[4], hi_x[4], lo_y[4], hi_y[4], lo_z[4], hi_z[4];
    uint32_t child[4]; /* inner: node index; leaf: first primitive; BVH4_EMPTY: unused */
    uint8_t count[4];  /* 0: inner node; else the leaf's primitive count, with BVH4_PACKED
                        * when its owner repacked the leaf (child then names the first pack) */
    uint8_t valid;     /* bit i: slot i holds a child (a box test alone cannot rule an empty slot out) */
    uint8_t pad_[11];
} bvh4_node;
_Static_assert(sizeof(bvh4_node) == 128, "a 4-wide node is two cache lines");

typedef struct bvh4 {
    bvh4_node *nodes; /* root first */
    uint32_t node_count;
    /* the root's own box, and whether the tree is one leaf (no inner node) */
    float lo[3], hi[3];
    uint32_t root_first;
    uint8_t root_count;
} bvh4;

/* Collapses b (built, with b->node_count > 0) into out. 0, or -1 out of memory. */
int bvh4_collapse(const bvh *b, bvh4 *out);
void bvh4_free(bvh4 *t);

/* Hit mask of the four children's boxes against r over [r->tmin, r->tmax]
 * (bit i: child i), and each one's entry distance in near[]. The same test
 * as ray_box, lane by lane (and as conservative), so the 4-wide tree visits
 * what the binary one would. Inline: traversal calls it at every node. */
#if defined(__SSE2__)
static inline int bvh4_hit_children(const bvh4_node *n, const ray *r, float near[4])
{
    /* lane by lane what ray_box computes; _mm_min_ps/_mm_max_ps return their
     * second operand when either is NaN, as minf/maxf do, so the decisions
     * are ray_box's exactly */
    __m128 ox = _mm_set1_ps(r->o.x), oy = _mm_set1_ps(r->o.y), oz = _mm_set1_ps(r->o.z);
    __m128 ix = _mm_set1_ps(r->inv_d.x), iy = _mm_set1_ps(r->inv_d.y), iz = _mm_set1_ps(r->inv_d.z);
    __m128 tx0 = _mm_mul_ps(_mm_sub_ps(_mm_load_ps(n->lo_x), ox), ix);
    __m128 tx1 = _mm_mul_ps(_mm_sub_ps(_mm_load_ps(n->hi_x), ox), ix);
    __m128 ty0 = _mm_mul_ps(_mm_sub_ps(_mm_load_ps(n->lo_y), oy), iy);
    __m128 ty1 = _mm_mul_ps(_mm_sub_ps(_mm_load_ps(n->hi_y), oy), iy);
    __m128 tz0 = _mm_mul_ps(_mm_sub_ps(_mm_load_ps(n->lo_z), oz), iz);
    __m128 tz1 = _mm_mul_ps(_mm_sub_ps(_mm_load_ps(n->hi_z), oz), iz);
    /* minf(a, b) = a < b ? a : b is _mm_min_ps(a, b); maxf(a, b) = a > b ? a : b is _mm_max_ps(a, b) */
    __m128 nr = _mm_max_ps(_mm_max_ps(_mm_min_ps(tx0, tx1), _mm_min_ps(ty0, ty1)),
                           _mm_max_ps(_mm_min_ps(tz0, tz1), _mm_set1_ps(r->tmin)));
    __m128 fr = _mm_min_ps(_mm_min_ps(_mm_max_ps(tx0, tx1), _mm_max_ps(ty0, ty1)),
                           _mm_min_ps(_mm_max_ps(tz0, tz1), _mm_set1_ps(r->tmax)));
    fr = _mm_mul_ps(fr, _mm_set1_ps(1.0000004f));
    _mm_storeu_ps(near, nr);
    return _mm_movemask_ps(_mm_cmple_ps(nr, fr)) & n->valid;
}
#else
static inline int bvh4_hit_children(const bvh4_node *n, const ray *r, float near[4])
{
    int mask = 0;
    for (int i = 0; i < 4; i++) {
        float lo[3] = {n->lo_x[i], n->lo_y[i], n->lo_z[i]}, hi[3] = {n->hi_x[i], n->hi_y[i], n->hi_z[i]}, far;
        mask |= ray_box(r, lo, hi, &near[i], &far) << i;
    }
    return mask & n->valid;
}
#endif

#endif
