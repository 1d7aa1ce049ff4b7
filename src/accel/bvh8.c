/* bvh8.c — collapsing the binary tree into 8-wide nodes (bvh8.h). */
#include "bvh8.h"

#include <string.h>

#include "../core/memory.h"

typedef struct collapse8 {
    const bvh *b;
    bvh8_spread_fn spread;
    void *arg;
    bvh8_node *v;
    uint32_t n, cap;
} collapse8;

/* A child slot being gathered: a binary node, or one primitive of a
 * spread leaf (leaf order index) with its own box. */
typedef struct slot8 {
    uint32_t node; /* binary node index, or UINT32_MAX for a single primitive */
    uint32_t prim;
    aabb box;
} slot8;

static double box_area(const float lo[3], const float hi[3])
{
    double dx = hi[0] - lo[0], dy = hi[1] - lo[1], dz = hi[2] - lo[2];
    return dx * dy + dy * dz + dz * dx;
}

/* Whether binary leaf nd can be spread (every primitive gets its own slot). */
static int spreadable(const collapse8 *c, const bvh_node *nd)
{
    if (!c->spread || nd->count < 2) return 0;
    aabb box;
    for (uint32_t k = 0; k < nd->count; k++)
        if (!c->spread(c->arg, nd->offset + k, &box)) return 0;
    return 1;
}

/* The children of binary inner node `at`: its two, then the largest
 * (surface area) of the set opened in its place until there are eight: an
 * inner node into its two children, a spreadable leaf into its primitives
 * where they fit. Returns how many (2..8). */
static int gather8(const collapse8 *c, uint32_t at, slot8 kids[8])
{
    const bvh_node *nd = &c->b->nodes[at];
    int k = 2;
    kids[0] = (slot8){at + 1, 0, {{0, 0, 0}, {0, 0, 0}}};
    kids[1] = (slot8){nd->offset, 0, {{0, 0, 0}, {0, 0, 0}}};
    for (;;) {
        int best = -1;
        double area = -1.0;
        for (int i = 0; i < k; i++) {
            if (kids[i].node == UINT32_MAX) continue;
            const bvh_node *ch = &c->b->nodes[kids[i].node];
            int opens = ch->count == 0 ? k < 8 : (k - 1 + ch->count <= 8 && spreadable(c, ch));
            double a = opens ? box_area(ch->lo, ch->hi) : -1.0;
            if (a > area) area = a, best = i;
        }
        if (best < 0) return k;
        uint32_t open = kids[best].node;
        const bvh_node *ch = &c->b->nodes[open];
        if (ch->count == 0) {
            kids[best].node = open + 1;
            kids[k++].node = ch->offset;
            continue;
        }
        for (uint32_t p = 0; p < ch->count; p++) {
            slot8 *sl = p ? &kids[k++] : &kids[best];
            sl->node = UINT32_MAX;
            sl->prim = ch->offset + p;
            c->spread(c->arg, sl->prim, &sl->box);
        }
    }
}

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
    slot8 kids[8];
    int k = gather8(c, at, kids);
    bvh8_node nd;
    memset(&nd, 0, sizeof nd);
    for (int i = 0; i < 8; i++) nd.child[i] = BVH8_EMPTY; /* an empty slot's box is zero, masked out by valid */
    nd.valid = (uint8_t)((1u << k) - 1u);
    for (int i = 0; i < k; i++) {
        if (kids[i].node == UINT32_MAX) {
            const aabb *b = &kids[i].box;
            nd.lo_x[i] = b->lo.x, nd.lo_y[i] = b->lo.y, nd.lo_z[i] = b->lo.z;
            nd.hi_x[i] = b->hi.x, nd.hi_y[i] = b->hi.y, nd.hi_z[i] = b->hi.z;
            nd.child[i] = kids[i].prim;
            nd.count[i] = 1;
            continue;
        }
        const bvh_node *ch = &c->b->nodes[kids[i].node];
        nd.lo_x[i] = ch->lo[0], nd.lo_y[i] = ch->lo[1], nd.lo_z[i] = ch->lo[2];
        nd.hi_x[i] = ch->hi[0], nd.hi_y[i] = ch->hi[1], nd.hi_z[i] = ch->hi[2];
        if (ch->count) {
            nd.child[i] = ch->offset;
            nd.count[i] = (uint8_t)ch->count;
        } else if (emit8(c, kids[i].node, &nd.child[i])) {
            return -1;
        }
    }
    c->v[me] = nd; /* after the children: the array may have moved */
    return 0;
}

int bvh8_collapse(const bvh *b, bvh8_spread_fn spread, void *arg, bvh8 *out)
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
    collapse8 c = {b, spread, arg, NULL, 0, 0};
    /* every wide node stands for a binary inner node of its own: reserved
     * at once (only the pages written are backed), the array never grows
     * by copying, and is trimmed to its size at the end */
    uint32_t inner = 0;
    for (uint32_t i = 0; i < b->node_count; i++) inner += b->nodes[i].count == 0;
    c.cap = inner;
    c.v = mem_malloc((size_t)c.cap * sizeof *c.v);
    uint32_t at;
    if (!c.v || emit8(&c, 0, &at)) {
        mem_free(c.v);
        return -1;
    }
    bvh8_node *v = mem_realloc(c.v, (size_t)c.n * sizeof *v);
    out->nodes = v ? v : c.v;
    out->node_count = c.n;
    return 0;
}

void bvh8_free(bvh8 *t)
{
    mem_free(t->nodes);
    memset(t, 0, sizeof *t);
}
