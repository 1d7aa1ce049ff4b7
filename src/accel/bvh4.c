/* bvh4.c — collapsing the binary tree into 4-wide nodes, and the 4-lane
 * slab test traversal calls at every node. */
#include "bvh4.h"

#include <string.h>

#include "../core/memory.h"


typedef struct collapse {
    const bvh *b;
    bvh4_node *v;
    uint32_t n, cap;
} collapse;

static double node_area(const bvh_node *nd)
{
    double dx = nd->hi[0] - nd->lo[0], dy = nd->hi[1] - nd->lo[1], dz = nd->hi[2] - nd->lo[2];
    return dx * dy + dy * dz + dz * dx;
}

int bvh_open_children(const bvh *b, uint32_t at, uint32_t *kids, int width)
{
    const bvh_node *nd = &b->nodes[at];
    int k = 2;
    kids[0] = at + 1;
    kids[1] = nd->offset;
    while (k < width) {
        int best = -1;
        double area = -1.0;
        for (int i = 0; i < k; i++) {
            const bvh_node *c = &b->nodes[kids[i]];
            double a = c->count == 0 ? node_area(c) : -1.0;
            if (a > area) area = a, best = i;
        }
        if (best < 0) break;
        uint32_t open = kids[best];
        kids[best] = open + 1;
        kids[k++] = b->nodes[open].offset;
    }
    return k;
}

/* Emits the 4-wide node for binary inner node `at`; its index in *out. */
static int emit(collapse *c, uint32_t at, uint32_t *out)
{
    if (c->n == c->cap) {
        uint32_t cap = c->cap ? 2 * c->cap : 64;
        bvh4_node *v = mem_realloc(c->v, (size_t)cap * sizeof *v);
        if (!v) return -1;
        c->v = v;
        c->cap = cap;
    }
    uint32_t me = c->n++;
    *out = me;
    uint32_t kids[4];
    int k = bvh_open_children(c->b, at, kids, 4);
    bvh4_node nd;
    memset(&nd, 0, sizeof nd);
    for (int i = 0; i < 4; i++) nd.child[i] = BVH4_EMPTY; /* an empty slot's box is zero, masked out by valid */
    nd.valid = (uint8_t)((1u << k) - 1u);
    for (int i = 0; i < k; i++) {
        const bvh_node *ch = &c->b->nodes[kids[i]];
        nd.lo_x[i] = ch->lo[0], nd.lo_y[i] = ch->lo[1], nd.lo_z[i] = ch->lo[2];
        nd.hi_x[i] = ch->hi[0], nd.hi_y[i] = ch->hi[1], nd.hi_z[i] = ch->hi[2];
        if (ch->count) {
            nd.child[i] = ch->offset;
            nd.count[i] = (uint8_t)ch->count;
        } else if (emit(c, kids[i], &nd.child[i])) {
            return -1;
        }
    }
    c->v[me] = nd; /* after the children: the array may have moved */
    return 0;
}

int bvh4_collapse(const bvh *b, bvh4 *out)
{
    memset(out, 0, sizeof *out);
    const bvh_node *root = &b->nodes[0];
    memcpy(out->lo, root->lo, sizeof out->lo);
    memcpy(out->hi, root->hi, sizeof out->hi);
    if (root->count) {
        out->root_first = root->offset;
        out->root_count = (uint8_t)root->count;
        return 0;
    }
    collapse c = {b, NULL, 0, 0};
    /* every wide node stands for a binary inner node of its own: reserved
     * at once (only the pages written are backed), the array never grows
     * by copying, and is trimmed to its size at the end */
    uint32_t inner = 0;
    for (uint32_t i = 0; i < b->node_count; i++) inner += b->nodes[i].count == 0;
    c.cap = inner;
    c.v = mem_malloc((size_t)c.cap * sizeof *c.v);
    uint32_t at;
    if (!c.v || emit(&c, 0, &at)) {
        mem_free(c.v);
        return -1;
    }
    bvh4_node *v = mem_realloc(c.v, (size_t)c.n * sizeof *v);
    out->nodes = v ? v : c.v;
    out->node_count = c.n;
    return 0;
}

void bvh4_free(bvh4 *t)
{
    mem_free(t->nodes);
    memset(t, 0, sizeof *t);
}
