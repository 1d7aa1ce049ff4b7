/* bvh.h — bounding volume hierarchy over primitive boxes: binned SAH build
 * (the top levels and the subtrees on every worker, the same tree for any
 * thread count), flattened depth-first into 32-byte nodes.
 * The node array is the only thing traversal touches besides the
 * primitives; a later 4/8-wide layout can be collapsed from it. */
#ifndef RTRT_BVH_H
#define RTRT_BVH_H

#include <stdint.h>

#include "../core/vec.h"

struct pool;

/* Interior: count == 0, left child is the next node, right child at offset,
 * axis the split axis (traverse the near side first). Leaf: count primitives
 * from prims[offset]. */
typedef struct bvh_node {
    float lo[3];
    uint32_t offset;
    float hi[3];
    uint16_t count;
    uint16_t axis;
} bvh_node;

typedef struct bvh {
    bvh_node *nodes;
    uint32_t node_count;
    uint32_t *prims; /* primitive indices in leaf order */
    uint32_t prim_count;
    int depth;
} bvh;

/* SAH splits stop at this depth; median halving below it keeps any tree
 * under BVH_STACK levels (64 + log2(2^32 / 8) < 96). */
#define BVH_MAX_DEPTH 64
#define BVH_STACK 128
#define BVH_MAX_LEAF 8

/* The box of primitive i; called once per primitive, from any worker. */
typedef aabb (*bvh_box_fn)(void *arg, uint32_t i);
/* Builds over the boxes of primitives 0..n-1 (read straight into the
 * builder's records: no array of boxes between the caller and it). The
 * root's box is their union. pool may be NULL. 0 on success, -1 out of
 * memory. */
int bvh_build(bvh *b, uint32_t n, bvh_box_fn box, void *arg, struct pool *p);
/* The same build where a leaf costs its blocks of 2^block_log primitives
 * (each one SIMD test of packed triangles) instead of its count: leaves
 * fill the packs (block_log 0 is bvh_build). */
int bvh_build_blocked(bvh *b, uint32_t n, bvh_box_fn box, void *arg, struct pool *p, int block_log);
void bvh_free(bvh *b);
/* The children a wide node gets for binary inner node `at`: its two, then
 * the largest (by surface area) inner one of the set opened in its place
 * until there are `width` or only leaves (bvh4.c, used by bvh4 and bvh8).
 * kids gets binary node indices; returns how many (2..width). */
int bvh_open_children(const bvh *b, uint32_t at, uint32_t *kids, int width);
/* SAH cost of the tree (traversal 1, intersection 1), for tests and info. */
double bvh_sah_cost(const bvh *b);

#endif
