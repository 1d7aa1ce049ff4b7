/* bvh8.c — collapsing the binary tree into 8-wide nodes (bvh8.h). */
#include "bvh8.h"

#include <string.h>

#include "../core/memory.h"

typedef struct collapse8 {
    const bvh *b;
    bvh8_node *v;
    uint32_t n, cap;
} collapse8;

/* Emits the 8-wide node for binary inner node `at`; its index in *out.
 * Depth first, a node before its children, as the 4-wide collapse. */
static int emit8(collapse8 *c, uint32_t at, uint32_t *out)
{
    if (c->n == c->cap) {
        uint32_t cap = c->cap ? 2 * c->cap : 64;
        bvh8_node *v = mem_realloc(c->v, (size_t)cap * sizeof *v);
        if (!v) return -1;
        c->v = v;
        c->cap = cap;
    }
    uint32_t me = c->n++;
    *out = me;
    uint32_t kids[8];
    int k = bvh_open_children(c->b, at, kids, 8);
    bvh8_node nd;
    memset(&nd, 0, sizeof nd);
    for (int i = 0; i < 8; i++) nd.child[i] = BVH8_EMPTY; /* an empty slot's box is zero, masked out by valid */
    nd.valid = (uint8_t)((1u << k) - 1u);
    for (int i = 0; i < k; i++) {
        const bvh_node *ch = &c->b->nodes[kids[i]];
        nd.lo_x[i] = ch->lo[0], nd.lo_y[i] = ch->lo[1], nd.lo_z[i] = ch->lo[2];
        nd.hi_x[i] = ch->hi[0], nd.hi_y[i] = ch->hi[1], nd.hi_z[i] = ch->hi[2];
        if (ch->count) {
            nd.child[i] = ch->offset;
            nd.count[i] = (uint8_t)ch->count;
        } else if (emit8(c, kids[i], &nd.child[i])) {
            return -1;
        }
    }
    c->v[me] = nd; /* after the children: the array may have moved */
    return 0;
}

int bvh8_collapse(const bvh *b, bvh8 *out)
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
    collapse8 c = {b, NULL, 0, 0};
    uint32_t at;
    if (emit8(&c, 0, &at)) {
        mem_free(c.v);
        return -1;
    }
    out->nodes = c.v;
    out->node_count = c.n;
    return 0;
}

void bvh8_free(bvh8 *t)
{
    mem_free(t->nodes);
    memset(t, 0, sizeof *t);
}
