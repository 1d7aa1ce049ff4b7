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

#define BVH4_EMPTY UINT32_MAX /* an unused child slot */
/* Traversal stack entries: a node pops one entry and pushes at most four,
 * and the 4-wide tree is no deeper than the binary one (< BVH_STACK). */
#define BVH4_STACK (3 * BVH_STACK + 8)

typedef struct bvh4_node {
    /* bounds of the four children, SoA: lo x of child 0..3, hi x, ... */
    float lo_x[4], hi_x[4], lo_y[4], hi_y[4], lo_z[4], hi_z[4];
    uint32_t child[4]; /* inner: node index; leaf: first primitive; BVH4_EMPTY: unused */
    uint8_t count[4];  /* 0: inner node; else the leaf's primitive count */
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
 * what the binary one would. */
int bvh4_hit_children(const bvh4_node *n, const ray *r, float near[4]);

#endif
