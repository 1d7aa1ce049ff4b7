/* bvh_build.c — binned SAH BVH construction. The top of the tree is split
 * serially until there are enough subtrees to keep every worker busy; the
 * subtrees are then built in parallel into their own node arrays and
 * spliced into one depth-first array. */
#include <stdlib.h>
#include <string.h>

#include "../core/memory.h"
#include "../par/parallel_for.h"
#include "../par/pool.h"
#include "bvh.h"

#define BINS 16

typedef struct builder {
    const aabb *bounds;
    vec3 *centroids;
    uint32_t *index;
} builder;

typedef struct node_vec {
    bvh_node *v;
    uint32_t n, cap;
    int depth;
} node_vec;

static int node_vec_push(node_vec *nv, uint32_t *at)
{
    if (nv->n == nv->cap) {
        uint32_t cap = nv->cap ? nv->cap * 2 : 64;
        bvh_node *v = mem_realloc(nv->v, (size_t)cap * sizeof *v);
        if (!v) return -1;
        nv->v = v;
        nv->cap = cap;
    }
    memset(&nv->v[nv->n], 0, sizeof nv->v[0]);
    *at = nv->n++;
    return 0;
}

static aabb range_bounds(const builder *bd, uint32_t begin, uint32_t end, aabb *cbounds)
{
    aabb b = aabb_empty(), c = aabb_empty();
    for (uint32_t i = begin; i < end; i++) {
        uint32_t p = bd->index[i];
        b = aabb_union(b, bd->bounds[p]);
        c = aabb_grow(c, bd->centroids[p]);
    }
    *cbounds = c;
    return b;
}

/* Chooses a split of [begin, end) and partitions index there. Returns the
 * middle, or 0 when a leaf is cheaper (or nothing can be separated). */
static uint32_t split_range(builder *bd, uint32_t begin, uint32_t end, aabb nb, aabb cb, int *axis_out)
{
    uint32_t n = end - begin;
    if (n <= 1) return 0;
    float best_cost = INFINITY;
    int best_axis = -1, best_bin = 0;
    for (int axis = 0; axis < 3; axis++) {
        float lo = v3_get(cb.lo, axis), ext = v3_get(cb.hi, axis) - lo;
        if (!(ext > 0.0f)) continue;
        float scale = BINS / ext;
        aabb bin_box[BINS];
        uint32_t bin_n[BINS] = {0};
        for (int k = 0; k < BINS; k++) bin_box[k] = aabb_empty();
        for (uint32_t i = begin; i < end; i++) {
            uint32_t p = bd->index[i];
            int k = (int)((v3_get(bd->centroids[p], axis) - lo) * scale);
            k = k < 0 ? 0 : k >= BINS ? BINS - 1 : k;
            bin_n[k]++;
            bin_box[k] = aabb_union(bin_box[k], bd->bounds[p]);
        }
        float right_area[BINS];
        uint32_t right_n[BINS];
        aabb acc = aabb_empty();
        uint32_t cnt = 0;
        for (int k = BINS - 1; k > 0; k--) {
            acc = aabb_union(acc, bin_box[k]);
            cnt += bin_n[k];
            right_area[k] = aabb_area(acc);
            right_n[k] = cnt;
        }
        acc = aabb_empty();
        cnt = 0;
        for (int k = 0; k < BINS - 1; k++) {
            acc = aabb_union(acc, bin_box[k]);
            cnt += bin_n[k];
            if (cnt == 0 || right_n[k + 1] == 0) continue;
            float cost = aabb_area(acc) * cnt + right_area[k + 1] * right_n[k + 1];
            if (cost < best_cost) {
                best_cost = cost;
                best_axis = axis;
                best_bin = k;
            }
        }
    }
    float area = aabb_area(nb);
    float leaf_cost = (float)n;
    float split_cost = area > 0.0f ? 1.0f + best_cost / area : INFINITY;
    if (best_axis < 0 || (split_cost >= leaf_cost && n <= BVH_MAX_LEAF)) {
        if (n <= BVH_MAX_LEAF) return 0;
        /* all centroids coincide: split the list in half */
        *axis_out = 0;
        return begin + n / 2;
    }
    float lo = v3_get(cb.lo, best_axis), scale = BINS / (v3_get(cb.hi, best_axis) - lo);
    uint32_t i = begin, j = end;
    while (i < j) {
        int k = (int)((v3_get(bd->centroids[bd->index[i]], best_axis) - lo) * scale);
        k = k < 0 ? 0 : k >= BINS ? BINS - 1 : k;
        if (k <= best_bin) {
            i++;
        } else {
            uint32_t t = bd->index[i];
            bd->index[i] = bd->index[--j];
            bd->index[j] = t;
        }
    }
    if (i == begin || i == end) i = begin + n / 2;
    *axis_out = best_axis;
    return i;
}

static void set_bounds(bvh_node *node, aabb b)
{
    node->lo[0] = b.lo.x;
    node->lo[1] = b.lo.y;
    node->lo[2] = b.lo.z;
    node->hi[0] = b.hi.x;
    node->hi[1] = b.hi.y;
    node->hi[2] = b.hi.z;
}

/* Depth-first build of [begin, end) into nv; returns the node index or -1. */
static int64_t build_rec(builder *bd, node_vec *nv, uint32_t begin, uint32_t end, int depth)
{
    uint32_t at;
    if (node_vec_push(nv, &at)) return -1;
    if (depth + 1 > nv->depth) nv->depth = depth + 1;
    aabb cb;
    aabb nb = range_bounds(bd, begin, end, &cb);
    set_bounds(&nv->v[at], nb);
    int axis = 0;
    uint32_t mid = 0;
    if (depth < BVH_MAX_DEPTH)
        mid = split_range(bd, begin, end, nb, cb, &axis);
    else if (end - begin > BVH_MAX_LEAF)
        mid = begin + (end - begin) / 2; /* past the SAH depth: halve, keeping leaves small */
    if (mid == 0) {
        nv->v[at].offset = begin;
        nv->v[at].count = (uint16_t)(end - begin);
        return at;
    }
    if (build_rec(bd, nv, begin, mid, depth + 1) < 0) return -1;
    int64_t right = build_rec(bd, nv, mid, end, depth + 1);
    if (right < 0) return -1;
    nv->v[at].offset = (uint32_t)right;
    nv->v[at].axis = (uint16_t)axis;
    return at;
}

/* ---- parallel top levels ---- */

typedef struct top_node {
    uint32_t begin, end;
    int32_t left, right; /* children in the top tree, -1 for a frontier subtree */
    int32_t task;        /* subtree index when a frontier node */
    uint16_t axis;
    aabb box;
} top_node;

typedef struct top_build {
    builder *bd;
    top_node *nodes;
    uint32_t n, cap;
    uint32_t *tasks; /* top node index per subtree task */
    uint32_t task_count;
    node_vec *sub;   /* one node array per task */
    uint32_t grain;  /* ranges at most this big become tasks */
    int failed;
} top_build;

static int32_t top_rec(top_build *tb, uint32_t begin, uint32_t end, int depth)
{
    if (tb->n == tb->cap) {
        uint32_t cap = tb->cap ? tb->cap * 2 : 64;
        top_node *v = mem_realloc(tb->nodes, (size_t)cap * sizeof *v);
        uint32_t *t = mem_realloc(tb->tasks, (size_t)cap * sizeof *t);
        if (v) tb->nodes = v;
        if (t) tb->tasks = t;
        if (!v || !t) return -1;
        tb->cap = cap;
    }
    int32_t at = (int32_t)tb->n++;
    top_node *nd = &tb->nodes[at];
    *nd = (top_node){begin, end, -1, -1, -1, 0, aabb_empty()};
    aabb cb;
    nd->box = range_bounds(tb->bd, begin, end, &cb);
    int axis = 0;
    uint32_t mid = 0;
    if (end - begin > tb->grain && depth < 24) mid = split_range(tb->bd, begin, end, nd->box, cb, &axis);
    if (mid == 0) {
        tb->nodes[at].task = (int32_t)tb->task_count;
        tb->tasks[tb->task_count++] = (uint32_t)at;
        return at;
    }
    int32_t l = top_rec(tb, begin, mid, depth + 1);
    if (l < 0) return -1;
    int32_t r = top_rec(tb, mid, end, depth + 1);
    if (r < 0) return -1;
    tb->nodes[at].left = l;
    tb->nodes[at].right = r;
    tb->nodes[at].axis = (uint16_t)axis;
    return at;
}

static void top_task(void *arg, uint32_t i, int worker)
{
    (void)worker;
    top_build *tb = arg;
    const top_node *nd = &tb->nodes[tb->tasks[i]];
    if (build_rec(tb->bd, &tb->sub[i], nd->begin, nd->end, 0) < 0) tb->failed = 1;
}

/* Copies the top tree and the subtrees into one depth-first array. */
static int64_t splice(top_build *tb, node_vec *out, int32_t t, int depth)
{
    const top_node *nd = &tb->nodes[t];
    if (nd->task >= 0) {
        node_vec *sv = &tb->sub[nd->task];
        uint32_t base = out->n;
        for (uint32_t k = 0; k < sv->n; k++) {
            uint32_t at;
            if (node_vec_push(out, &at)) return -1;
            out->v[at] = sv->v[k];
            if (sv->v[k].count == 0) out->v[at].offset += base;
        }
        if (depth + sv->depth > out->depth) out->depth = depth + sv->depth;
        return base;
    }
    uint32_t at;
    if (node_vec_push(out, &at)) return -1;
    set_bounds(&out->v[at], nd->box);
    out->v[at].axis = nd->axis;
    if (splice(tb, out, nd->left, depth + 1) < 0) return -1;
    int64_t r = splice(tb, out, nd->right, depth + 1);
    if (r < 0) return -1;
    out->v[at].offset = (uint32_t)r;
    return at;
}

int bvh_build(bvh *b, const aabb *bounds, uint32_t n, struct pool *p)
{
    memset(b, 0, sizeof *b);
    builder bd = {bounds, mem_malloc((size_t)n * sizeof(vec3) + 1), mem_malloc((size_t)n * sizeof(uint32_t) + 1)};
    int rc = -1;
    node_vec out = {0};
    top_build tb = {0};
    if (!bd.centroids || !bd.index) goto done;
    for (uint32_t i = 0; i < n; i++) {
        bd.centroids[i] = aabb_center(bounds[i]);
        bd.index[i] = i;
    }
    if (n == 0) {
        uint32_t at;
        if (node_vec_push(&out, &at)) goto done;
        set_bounds(&out.v[at], aabb_empty());
        out.depth = 1;
    } else {
        int workers = p ? p->threads : 1;
        tb.bd = &bd;
        /* about 4 subtrees per worker, none smaller than 4096 primitives */
        tb.grain = workers > 1 ? n / (uint32_t)(4 * workers) : n;
        if (tb.grain < 4096) tb.grain = 4096;
        if (top_rec(&tb, 0, n, 0) < 0) goto done;
        tb.sub = mem_calloc(tb.task_count, sizeof *tb.sub);
        if (!tb.sub) goto done;
        if (parallel_for(p, tb.task_count, top_task, &tb) || tb.failed) goto done;
        if (splice(&tb, &out, 0, 0) < 0) goto done;
    }
    b->nodes = out.v;
    b->node_count = out.n;
    b->depth = out.depth;
    b->prims = bd.index;
    b->prim_count = n;
    bd.index = NULL;
    out.v = NULL;
    rc = 0;
done:
    if (tb.sub)
        for (uint32_t i = 0; i < tb.task_count; i++) mem_free(tb.sub[i].v);
    mem_free(tb.sub);
    mem_free(tb.nodes);
    mem_free(tb.tasks);
    mem_free(out.v);
    mem_free(bd.centroids);
    mem_free(bd.index);
    return rc;
}

void bvh_free(bvh *b)
{
    mem_free(b->nodes);
    mem_free(b->prims);
    memset(b, 0, sizeof *b);
}

static double node_area(const bvh_node *nd)
{
    aabb a = {v3(nd->lo[0], nd->lo[1], nd->lo[2]), v3(nd->hi[0], nd->hi[1], nd->hi[2])};
    return aabb_area(a);
}

double bvh_sah_cost(const bvh *b)
{
    if (b->node_count == 0) return 0.0;
    double root = node_area(&b->nodes[0]);
    if (root <= 0.0) return 0.0;
    double cost = 0.0;
    for (uint32_t i = 0; i < b->node_count; i++) {
        const bvh_node *nd = &b->nodes[i];
        cost += node_area(nd) / root * (nd->count ? nd->count : 1.0);
    }
    return cost;
}
