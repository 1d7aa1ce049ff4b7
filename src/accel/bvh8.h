/* bvh8.h — the 8-wide BVH the AVX2 traversal walks (scene_trace8.c):
 * collapsed from the binary binned-SAH tree (bvh.h) like the 4-wide one
 * (bvh4.h), eight children's boxes axis by axis so one 8-lane AVX slab
 * test decides all eight. A child is an inner node or a leaf of at most
 * BVH_MAX_LEAF primitives of the binary tree's leaf order (bvh.prims). The
 * layout and the collapse need no AVX; only the node test does, and it is
 * compiled only where __AVX2__ is on (the per-file flags of scene_trace8.c). */
#ifndef RTRT_BVH8_H
#define RTRT_BVH8_H

#include <stdint.h>

#include "../geom/ray.h"
#include "bvh.h"
#if defined(__AVX2__)
#include <immintrin.h>
#endif

#define BVH8_EMPTY UINT32_MAX /* an unused child slot */
#define BVH8_PACKED 0x80u     /* count flag: the leaf's triangles live in one triangle8 of the owner's */
/* Traversal stack entries: a node pops one entry and pushes at most eight,
 * and the 8-wide tree is no deeper than the binary one (< BVH_STACK). */
#define BVH8_STACK (7 * BVH_STACK + 8)

typedef struct bvh8_node {
    /* bounds of the eight children, SoA: lo x of child 0..7, hi x, ... */
    float lo_x[8], hi_x[8], lo_y[8], hi_y[8], lo_z[8], hi_z[8];
    uint32_t child[8]; /* inner: node index; leaf: first primitive (or pack); BVH8_EMPTY: unused */
    uint8_t count[8];  /* 0: inner node; else the leaf's primitive count, | BVH8_PACKED when packed */
    uint8_t valid;     /* bit i: slot i holds a child */
    uint8_t pad_[23];
} bvh8_node;
_Static_assert(sizeof(bvh8_node) == 256, "an 8-wide node is four cache lines");
_Static_assert(BVH_MAX_LEAF <= 8, "a leaf of triangles is one triangle8, a leaf spreads over at most 8 slots");

typedef struct bvh8 {
    bvh8_node *nodes; /* root first */
    uint32_t node_count;
    float lo[3], hi[3]; /* the root's own box */
    uint32_t root_first; /* when the whole tree is one leaf: its primitives */
    uint8_t root_count;
} bvh8;

/* Whether primitive k (of the leaf order) may take a child slot of its own,
 * and its box (the one the builder used) in *box. */
typedef int (*bvh8_spread_fn)(void *arg, uint32_t k, aabb *box);
/* Collapses b (built, with b->node_count > 0) into out. Where a node has
 * slots to spare, a leaf whose primitives spread allows is spread over them,
 * one primitive a slot with its own box: a leaf of a few large shapes (the
 * room's walls, which the SAH keeps in one leaf as big as the room: any
 * binary split of them costs it more than it saves) is then culled shape
 * by shape by the node test, instead of every ray testing every wall. The
 * leaf is opened when it is the largest of the node's candidates, as an
 * inner node would be. spread may be NULL (no spreading). 0, or -1 out of
 * memory. */
int bvh8_collapse(const bvh *b, bvh8_spread_fn spread, void *arg, bvh8 *out);
void bvh8_free(bvh8 *t);

#if defined(__AVX2__)
/* Hit mask of the eight children's boxes against r over [r->tmin, r->tmax]
 * (bit i: child i), each one's entry distance in *near. ray_box's
 * arithmetic lane by lane (no fused multiply-add: the file is built
 * without -mfma), so the 8-wide tree rejects only what the binary and the
 * 4-wide trees would: the same nearest hits. */
static inline __m256 bvh8_hit_children_v(const bvh8_node *n, __m256 ox, __m256 oy, __m256 oz, __m256 ix, __m256 iy,
                                         __m256 iz, __m256 tmin, __m256 tmax, __m256 *near);
static inline int bvh8_hit_children(const bvh8_node *n, __m256 ox, __m256 oy, __m256 oz, __m256 ix, __m256 iy,
                                    __m256 iz, __m256 tmin, __m256 tmax, __m256 *near)
{
    return _mm256_movemask_ps(bvh8_hit_children_v(n, ox, oy, oz, ix, iy, iz, tmin, tmax, near)) & n->valid;
}

/* ray_box's end from the six plane distances, lane by lane: the entry
 * (into *near), the exit widened by ray_box's factor (into *far), and the
 * lanes where entry <= exit as a mask. Shared by the node test (a lane a
 * child), the packet walk's (scene_trace8_packet.c, a lane a ray) and its
 * boxes (box8). _mm256_min_ps(a, b) is a < b ? a : b (minf), max likewise:
 * NaNs go as in ray_box. */
__attribute__((always_inline)) static inline __m256 bvh8_slab_span(__m256 tx0, __m256 tx1, __m256 ty0, __m256 ty1,
                                                                   __m256 tz0, __m256 tz1, __m256 tmin, __m256 tmax,
                                                                   __m256 *near, __m256 *far)
{
    __m256 nr = _mm256_max_ps(_mm256_max_ps(_mm256_min_ps(tx0, tx1), _mm256_min_ps(ty0, ty1)),
                              _mm256_max_ps(_mm256_min_ps(tz0, tz1), tmin));
    __m256 fr = _mm256_min_ps(_mm256_min_ps(_mm256_max_ps(tx0, tx1), _mm256_max_ps(ty0, ty1)),
                              _mm256_min_ps(_mm256_max_ps(tz0, tz1), tmax));
    fr = _mm256_mul_ps(fr, _mm256_set1_ps(1.0000004f));
    *near = nr;
    *far = fr;
    return _mm256_cmp_ps(nr, fr, _CMP_LE_OQ);
}

/* The same without the exit. */
__attribute__((always_inline)) static inline __m256 bvh8_slabs(__m256 tx0, __m256 tx1, __m256 ty0, __m256 ty1,
                                                               __m256 tz0, __m256 tz1, __m256 tmin, __m256 tmax,
                                                               __m256 *near)
{
    __m256 far;
    return bvh8_slab_span(tx0, tx1, ty0, ty1, tz0, tz1, tmin, tmax, near, &far);
}

/* The same test with the hits as a lane mask (all ones: hit), valid slots
 * not yet applied: the packet walk (scene_trace8_packet.c) blends with it. */
static inline __m256 bvh8_hit_children_v(const bvh8_node *n, __m256 ox, __m256 oy, __m256 oz, __m256 ix, __m256 iy,
                                         __m256 iz, __m256 tmin, __m256 tmax, __m256 *near)
{
    __m256 tx0 = _mm256_mul_ps(_mm256_sub_ps(_mm256_loadu_ps(n->lo_x), ox), ix);
    __m256 tx1 = _mm256_mul_ps(_mm256_sub_ps(_mm256_loadu_ps(n->hi_x), ox), ix);
    __m256 ty0 = _mm256_mul_ps(_mm256_sub_ps(_mm256_loadu_ps(n->lo_y), oy), iy);
    __m256 ty1 = _mm256_mul_ps(_mm256_sub_ps(_mm256_loadu_ps(n->hi_y), oy), iy);
    __m256 tz0 = _mm256_mul_ps(_mm256_sub_ps(_mm256_loadu_ps(n->lo_z), oz), iz);
    __m256 tz1 = _mm256_mul_ps(_mm256_sub_ps(_mm256_loadu_ps(n->hi_z), oz), iz);
    return bvh8_slabs(tx0, tx1, ty0, ty1, tz0, tz1, tmin, tmax, near);
}
#endif

#endif
