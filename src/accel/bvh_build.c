/* bvh_build.c — binned SAH BVH construction. The top of the tree is split
 * level by level (a level of one range binned on every worker, a level of
 * several ranges split side by side) until there are enough subtrees to
 * keep every worker busy; the subtrees are then built in parallel into
 * slices of one node array, compacted in place into one depth-first tree.
 * Each split bins all three axes in one SSE pass over 32-byte primitive
 * records and hands its children their bounds out of the bins. Every split
 * is the serial build's, so the tree is the same for any thread count. */
#include <emmintrin.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "../core/memory.h"
#include "../par/parallel_for.h"
#include "../par/pool.h"
#include "bvh.h"

#define BINS 16

/* A primitive as the builder moves it: its box and its index in 32 bytes,
 * so binning and partitioning stream through one array instead of reaching
 * through an index into the caller's boxes (a cache miss per primitive per
 * pass on a large mesh). The permutation is the one an index array would
 * take, so the tree is the same. */
typedef struct primref {
    float lo[3];
    uint32_t id;
    float hi[3];
    uint32_t pad;
} primref;

typedef struct builder {
    primref *refs;
    struct pool *pool;
    int workers;
    int block_log; /* 0: a leaf costs its primitive count; L: its blocks of 2^L (one packed SIMD test each) */
} builder;

/* The SAH count of c primitives: c, or its packed blocks. */
static inline float sah_count(const builder *bd, uint32_t c)
{
    return (float)((c + (1u << bd->block_log) - 1u) >> bd->block_log);
}

/* Per-axis bins of one range: the union of the primitives' boxes and their
 * count. The three axes are binned in one pass (one read of each
 * primitive), the three lanes of a box at once. */
typedef struct bin_set {
    __m128 lo[3][BINS], hi[3][BINS];
    uint32_t n[3][BINS];
} bin_set;

/* The centroid-to-bin map of one range: bin = (c - lo) * scale, clamped;
 * scale 0 on an axis with no extent (nothing to split there). */
typedef struct bin_map {
    __m128 lo, scale;
    float los[3], scales[3];
    int usable[3];
} bin_map;

typedef struct node_vec {
    bvh_node *v;
    uint32_t n, cap;
    int depth;
    int borrowed; /* v is a slice of another array: never grown */
} node_vec;

static int node_vec_push(node_vec *nv, uint32_t *at)
{
    if (nv->n == nv->cap) {
        if (nv->borrowed) return -1; /* the slice was sized for the most nodes a range can have */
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

static vec3 v3_of(__m128 v)
{
    float f[4];
    _mm_storeu_ps(f, v);
    return v3(f[0], f[1], f[2]);
}

static aabb aabb_of(__m128 lo, __m128 hi)
{
    aabb b = {v3_of(lo), v3_of(hi)};
    return b;
}

/* aabb_area of the box (lo, hi), the same operations in the same order. */
static float area_of(__m128 lo, __m128 hi)
{
    const __m128 xyz = _mm_castsi128_ps(_mm_setr_epi32(-1, -1, -1, 0)); /* the fourth lanes may be denormal */
    __m128 e = _mm_sub_ps(_mm_and_ps(hi, xyz), _mm_and_ps(lo, xyz));
    float x = _mm_cvtss_f32(e), y = _mm_cvtss_f32(_mm_shuffle_ps(e, e, 1)), z = _mm_cvtss_f32(_mm_shuffle_ps(e, e, 2));
    if (x < 0.0f || y < 0.0f || z < 0.0f) return 0.0f;
    return 2.0f * (x * y + y * z + z * x);
}

/* The fourth lanes (the record's id and pad, whose bits are denormal
 * floats) are zeroed first: arithmetic on denormals takes the slow path. */
static __m128 centroid_of(__m128 lo, __m128 hi)
{
    const __m128 xyz = _mm_castsi128_ps(_mm_setr_epi32(-1, -1, -1, 0));
    return _mm_mul_ps(_mm_add_ps(_mm_and_ps(lo, xyz), _mm_and_ps(hi, xyz)), _mm_set1_ps(0.5f));
}

static aabb range_bounds(const builder *bd, uint32_t begin, uint32_t end, aabb *cbounds)
{
    __m128 lo = _mm_set1_ps(INFINITY), hi = _mm_set1_ps(-INFINITY), clo = lo, chi = hi;
    for (uint32_t i = begin; i < end; i++) {
        __m128 a = _mm_loadu_ps(bd->refs[i].lo), b = _mm_loadu_ps(bd->refs[i].hi), c = centroid_of(a, b);
        lo = _mm_min_ps(lo, a);
        hi = _mm_max_ps(hi, b);
        clo = _mm_min_ps(clo, c);
        chi = _mm_max_ps(chi, c);
    }
    *cbounds = aabb_of(clo, chi);
    return aabb_of(lo, hi);
}

static bin_map bin_map_of(aabb cb)
{
    bin_map m;
    for (int axis = 0; axis < 3; axis++) {
        float lo = v3_get(cb.lo, axis), ext = v3_get(cb.hi, axis) - lo;
        m.usable[axis] = ext > 0.0f;
        m.los[axis] = lo;
        m.scales[axis] = m.usable[axis] ? BINS / ext : 0.0f;
    }
    m.lo = _mm_setr_ps(m.los[0], m.los[1], m.los[2], 0.0f);
    m.scale = _mm_setr_ps(m.scales[0], m.scales[1], m.scales[2], 0.0f);
    return m;
}

/* The bin of each axis for a centroid. The clamp is done before the
 * truncation (the same bins as truncating then clamping; a NaN goes to 0). */
static __m128i bin_of(const bin_map *m, __m128 c)
{
    __m128 x = _mm_mul_ps(_mm_sub_ps(c, m->lo), m->scale);
    x = _mm_min_ps(_mm_max_ps(x, _mm_setzero_ps()), _mm_set1_ps((float)(BINS - 1)));
    return _mm_cvttps_epi32(x);
}

static void bin_set_clear(bin_set *bs)
{
    for (int a = 0; a < 3; a++)
        for (int k = 0; k < BINS; k++) {
            bs->lo[a][k] = _mm_set1_ps(INFINITY);
            bs->hi[a][k] = _mm_set1_ps(-INFINITY);
            bs->n[a][k] = 0;
        }
}

static void bin_set_merge(bin_set *into, const bin_set *from)
{
    for (int a = 0; a < 3; a++)
        for (int k = 0; k < BINS; k++) {
            into->lo[a][k] = _mm_min_ps(into->lo[a][k], from->lo[a][k]);
            into->hi[a][k] = _mm_max_ps(into->hi[a][k], from->hi[a][k]);
            into->n[a][k] += from->n[a][k];
        }
}

static inline void bin_add(bin_set *bs, const bin_map *m, const primref *r)
{
    __m128 lo = _mm_loadu_ps(r->lo), hi = _mm_loadu_ps(r->hi);
    int32_t k[4];
    _mm_storeu_si128((__m128i *)k, bin_of(m, centroid_of(lo, hi)));
    for (int a = 0; a < 3; a++) {
        int b = k[a];
        bs->lo[a][b] = _mm_min_ps(bs->lo[a][b], lo);
        bs->hi[a][b] = _mm_max_ps(bs->hi[a][b], hi);
        bs->n[a][b]++;
    }
}

/* Neighbouring primitives of a mesh mostly fall in the same bin, so one bin
 * set would make each update wait for the last one's store; two sets, even
 * and odd primitives, keep two chains in flight. */
static void bin_range(const builder *bd, const bin_map *m, uint32_t begin, uint32_t end, bin_set *bs)
{
    bin_set_clear(bs);
    uint32_t i = begin;
    if (end - begin >= 256) { /* below that, clearing and merging a second set costs more than it saves */
        bin_set odd;
        bin_set_clear(&odd);
        for (; i + 1 < end; i += 2) {
            bin_add(bs, m, &bd->refs[i]);
            bin_add(&odd, m, &bd->refs[i + 1]);
        }
        bin_set_merge(bs, &odd);
    }
    for (; i < end; i++) bin_add(bs, m, &bd->refs[i]);
}

/* ---- binning a large range on every worker (the serial top levels) ---- */

#define PARALLEL_BIN_MIN (1u << 17) /* smaller ranges bin faster alone */
#define PARALLEL_BIN_CHUNK (1u << 15)

typedef struct bin_job {
    const builder *bd;
    const bin_map *map;
    uint32_t begin, end;
    bin_set *chunks;
} bin_job;

static void bin_chunk_task(void *arg, uint32_t i, int worker)
{
    (void)worker;
    const bin_job *j = arg;
    uint32_t b = j->begin + i * PARALLEL_BIN_CHUNK, e = b + PARALLEL_BIN_CHUNK;
    bin_range(j->bd, j->map, b, e < j->end ? e : j->end, &j->chunks[i]);
}

/* 0, or -1 out of memory. Chunks merge in order; counts are exact and the
 * boxes are minima and maxima, so the bins equal the serial ones. */
static int bin_range_any(const builder *bd, const bin_map *m, uint32_t begin, uint32_t end, bin_set *bs)
{
    uint32_t n = end - begin;
    if (bd->workers < 2 || n < PARALLEL_BIN_MIN) {
        bin_range(bd, m, begin, end, bs);
        return 0;
    }
    uint32_t chunks = (n + PARALLEL_BIN_CHUNK - 1) / PARALLEL_BIN_CHUNK;
    bin_set *c = mem_malloc((size_t)chunks * sizeof *c);
    if (!c) return -1;
    bin_job job = {bd, m, begin, end, c};
    if (parallel_for(bd->pool, chunks, bin_chunk_task, &job)) {
        mem_free(c);
        return -1;
    }
    *bs = c[0];
    for (uint32_t i = 1; i < chunks; i++) bin_set_merge(bs, &c[i]);
    mem_free(c);
    return 0;
}

/* A chosen split: the children's boxes and centroid bounds come out of the
 * bins (the unions of the bins on each side), so no pass over the children
 * is needed to find them. */
typedef struct split {
    uint32_t mid; /* 0: make a leaf */
    int axis;
    int have_bounds;
    aabb lb, lcb, rb, rcb;
} split;

/* Chooses a split of [begin, end) and partitions refs there; split.mid 0
 * when a leaf is cheaper (or nothing can be separated). -1 out of memory. */
static int split_range(builder *bd, uint32_t begin, uint32_t end, aabb nb, aabb cb, split *out)
{
    uint32_t n = end - begin;
    memset(out, 0, sizeof *out);
    if (n <= 1) return 0;
    bin_map m = bin_map_of(cb);
    bin_set bs;
    if (bin_range_any(bd, &m, begin, end, &bs)) return -1;
    float best_cost = INFINITY;
    int best_axis = -1, best_bin = 0;
    for (int axis = 0; axis < 3; axis++) {
        if (!m.usable[axis]) continue;
        float right_area[BINS];
        uint32_t right_n[BINS];
        __m128 lo = _mm_set1_ps(INFINITY), hi = _mm_set1_ps(-INFINITY);
        uint32_t cnt = 0;
        for (int k = BINS - 1; k > 0; k--) {
            lo = _mm_min_ps(lo, bs.lo[axis][k]);
            hi = _mm_max_ps(hi, bs.hi[axis][k]);
            cnt += bs.n[axis][k];
            right_area[k] = area_of(lo, hi);
            right_n[k] = cnt;
        }
        lo = _mm_set1_ps(INFINITY);
        hi = _mm_set1_ps(-INFINITY);
        cnt = 0;
        for (int k = 0; k < BINS - 1; k++) {
            lo = _mm_min_ps(lo, bs.lo[axis][k]);
            hi = _mm_max_ps(hi, bs.hi[axis][k]);
            cnt += bs.n[axis][k];
            if (cnt == 0 || right_n[k + 1] == 0) continue;
            float cost = area_of(lo, hi) * sah_count(bd, cnt) + right_area[k + 1] * sah_count(bd, right_n[k + 1]);
            if (cost < best_cost) {
                best_cost = cost;
                best_axis = axis;
                best_bin = k;
            }
        }
    }
    float area = aabb_area(nb);
    /* a node visit costs 1, a primitive (or a block of packed ones) 1 */
    float leaf_cost = sah_count(bd, n);
    float split_cost = area > 0.0f ? 1.0f + best_cost / area : INFINITY;
    if (best_axis < 0 || (split_cost >= leaf_cost && n <= BVH_MAX_LEAF)) {
        if (n <= BVH_MAX_LEAF) return 0;
        /* all centroids coincide: split the list in half */
        out->mid = begin + n / 2;
        return 0;
    }
    /* The partition sees every primitive once and gathers the children's
     * centroid bounds on the way (their boxes come from the bins). It has
     * no branch on the side: [begin, nl) is the left side so far, [nl, i)
     * the right, and every record is swapped with the one at nl, nl moving
     * on when it went left (a right one swaps with a right one). A branch
     * there, on a side as good as a coin flip, was mispredicted half the
     * time. */
    primref *r = bd->refs;
    uint32_t i = begin, nl = begin;
    /* the sides' centroid bounds stay in registers, each updated every
     * step with the centroid or a neutral value: indexing them by side put
     * them in memory, a store-to-load chain through the whole loop */
    const __m128 pinf = _mm_set1_ps(INFINITY), ninf = _mm_set1_ps(-INFINITY);
    __m128 cl0 = pinf, cl1 = pinf, ch0 = ninf, ch1 = ninf;
    const __m128 axis_mask = _mm_castsi128_ps(_mm_setr_epi32(best_axis == 0 ? -1 : 0, best_axis == 1 ? -1 : 0,
                                                             best_axis == 2 ? -1 : 0, 0));
    const __m128 bin_limit = _mm_set1_ps((float)best_bin + 1.0f);
    for (; i < end; i++) {
        __m128 lo = _mm_loadu_ps(r[i].lo), hi = _mm_loadu_ps(r[i].hi);
        __m128 c = centroid_of(lo, hi);
        /* the bin on best_axis: (c - lo) * scale, clamped; right from best_bin + 1 on */
        __m128 x = _mm_mul_ps(_mm_sub_ps(c, m.lo), m.scale);
        x = _mm_min_ps(_mm_max_ps(x, _mm_setzero_ps()), _mm_set1_ps((float)(BINS - 1)));
        x = _mm_and_ps(x, axis_mask);
        __m128 goes_right = _mm_cmpge_ps(_mm_cvtepi32_ps(_mm_cvttps_epi32(x)), bin_limit);
        uint32_t right = (_mm_movemask_ps(goes_right) & 7) != 0;
        __m128 llo = _mm_loadu_ps(r[nl].lo), lhi = _mm_loadu_ps(r[nl].hi);
        _mm_storeu_ps(r[i].lo, llo);
        _mm_storeu_ps(r[i].hi, lhi);
        _mm_storeu_ps(r[nl].lo, lo);
        _mm_storeu_ps(r[nl].hi, hi);
        nl += right ^ 1u;
        /* every lane of rmask: the primitive goes right */
        __m128 rmask = _mm_castsi128_ps(_mm_cmpeq_epi32(_mm_set1_epi32((int)right), _mm_set1_epi32(1)));
        __m128 cr_lo = _mm_or_ps(_mm_and_ps(rmask, c), _mm_andnot_ps(rmask, pinf));
        __m128 cr_hi = _mm_or_ps(_mm_and_ps(rmask, c), _mm_andnot_ps(rmask, ninf));
        __m128 cL_lo = _mm_or_ps(_mm_andnot_ps(rmask, c), _mm_and_ps(rmask, pinf));
        __m128 cL_hi = _mm_or_ps(_mm_andnot_ps(rmask, c), _mm_and_ps(rmask, ninf));
        cl0 = _mm_min_ps(cl0, cL_lo), ch0 = _mm_max_ps(ch0, cL_hi);
        cl1 = _mm_min_ps(cl1, cr_lo), ch1 = _mm_max_ps(ch1, cr_hi);
    }
    i = nl;
    out->axis = best_axis;
    if (i == begin || i == end) {
        out->mid = begin + n / 2;
        return 0;
    }
    out->mid = i;
    out->have_bounds = 1;
    __m128 l[2] = {_mm_set1_ps(INFINITY), _mm_set1_ps(INFINITY)};
    __m128 h[2] = {_mm_set1_ps(-INFINITY), _mm_set1_ps(-INFINITY)};
    for (int k = 0; k < BINS; k++) {
        int side = k > best_bin;
        l[side] = _mm_min_ps(l[side], bs.lo[best_axis][k]);
        h[side] = _mm_max_ps(h[side], bs.hi[best_axis][k]);
    }
    out->lb = aabb_of(l[0], h[0]);
    out->rb = aabb_of(l[1], h[1]);
    out->lcb = aabb_of(cl0, ch0);
    out->rcb = aabb_of(cl1, ch1);
    return 0;
}

/* The children's bounds: from the bins, or a pass when the split did not bin. */
static void child_bounds(const builder *bd, const split *sp, uint32_t begin, uint32_t end, aabb *lb, aabb *lcb,
                         aabb *rb, aabb *rcb)
{
    if (sp->have_bounds) {
        *lb = sp->lb, *lcb = sp->lcb, *rb = sp->rb, *rcb = sp->rcb;
        return;
    }
    *lb = range_bounds(bd, begin, sp->mid, lcb);
    *rb = range_bounds(bd, sp->mid, end, rcb);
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

/* Depth-first build of [begin, end), whose box is nb and centroid bounds
 * cb, into nv; returns the node index or -1. */
static int64_t build_rec(builder *bd, node_vec *nv, uint32_t begin, uint32_t end, aabb nb, aabb cb, int depth)
{
    uint32_t at;
    if (node_vec_push(nv, &at)) return -1;
    if (depth + 1 > nv->depth) nv->depth = depth + 1;
    set_bounds(&nv->v[at], nb);
    split sp = {0};
    if (depth < BVH_MAX_DEPTH) {
        if (split_range(bd, begin, end, nb, cb, &sp)) return -1;
    } else if (end - begin > BVH_MAX_LEAF) {
        sp.mid = begin + (end - begin) / 2; /* past the SAH depth: halve, keeping leaves small */
    }
    if (sp.mid == 0) {
        nv->v[at].offset = begin;
        nv->v[at].count = (uint16_t)(end - begin);
        return at;
    }
    aabb lb, lcb, rb, rcb;
    child_bounds(bd, &sp, begin, end, &lb, &lcb, &rb, &rcb);
    if (build_rec(bd, nv, begin, sp.mid, lb, lcb, depth + 1) < 0) return -1;
    int64_t right = build_rec(bd, nv, sp.mid, end, rb, rcb, depth + 1);
    if (right < 0) return -1;
    nv->v[at].offset = (uint32_t)right;
    nv->v[at].axis = (uint16_t)sp.axis;
    return at;
}

/* ---- parallel top levels ---- */

typedef struct top_node {
    uint32_t begin, end;
    int32_t left, right; /* children in the top tree, -1 for a frontier subtree */
    int32_t task;        /* subtree index when a frontier node */
    uint16_t axis;
    int depth;
    aabb box, cbox;      /* the range's box and its centroids' bounds */
} top_node;

/* The split of one open top node, with its children's bounds. */
typedef struct top_split {
    split sp;
    aabb lb, lcb, rb, rcb;
} top_split;

typedef struct top_build {
    builder *bd;
    top_node *nodes;
    uint32_t n, cap;
    uint32_t *open, *next; /* the nodes this level splits, and those the next one will */
    uint32_t open_n, next_n;
    top_split *splits;     /* one per open node */
    uint32_t *tasks;       /* top node index per subtree task */
    uint32_t task_count;
    node_vec *sub;         /* one slice of out per task */
    uint32_t grain;        /* ranges at most this big become tasks */
    bvh_node *out;         /* the tree: slices while the tasks build, compacted after */
    uint32_t *base;        /* where each task's slice starts in out */
    int failed;
} top_build;

#define TOP_MAX_DEPTH 24

/* A new top node over [begin, end): opened for the next level when it is
 * large, else a subtree task. Its index, or -1 out of memory. */
static int32_t top_add(top_build *tb, uint32_t begin, uint32_t end, aabb box, aabb cbox, int depth)
{
    if (tb->n == tb->cap) {
        uint32_t cap = tb->cap ? tb->cap * 2 : 64;
        top_node *v = mem_realloc(tb->nodes, (size_t)cap * sizeof *v);
        if (v) tb->nodes = v;
        uint32_t *t = mem_realloc(tb->tasks, (size_t)cap * sizeof *t);
        if (t) tb->tasks = t;
        uint32_t *o = v && t ? mem_realloc(tb->open, (size_t)cap * sizeof *o) : NULL;
        if (o) tb->open = o;
        uint32_t *x = o ? mem_realloc(tb->next, (size_t)cap * sizeof *x) : NULL;
        if (x) tb->next = x;
        if (!x) return -1;
        tb->cap = cap;
    }
    int32_t at = (int32_t)tb->n++;
    tb->nodes[at] = (top_node){begin, end, -1, -1, -1, 0, depth, box, cbox};
    if (end - begin > tb->grain && depth < TOP_MAX_DEPTH) {
        tb->next[tb->next_n++] = (uint32_t)at;
    } else {
        tb->nodes[at].task = (int32_t)tb->task_count;
        tb->tasks[tb->task_count++] = (uint32_t)at;
    }
    return at;
}

static int top_split_one(builder *bd, const top_node *nd, top_split *ts)
{
    if (split_range(bd, nd->begin, nd->end, nd->box, nd->cbox, &ts->sp)) return -1;
    if (ts->sp.mid) child_bounds(bd, &ts->sp, nd->begin, nd->end, &ts->lb, &ts->lcb, &ts->rb, &ts->rcb);
    return 0;
}

/* One open node of a level with several: the ranges are disjoint, so each
 * worker splits its own alone (binning serially: no nested parallel_for). */
static void top_split_task(void *arg, uint32_t i, int worker)
{
    (void)worker;
    top_build *tb = arg;
    builder alone = *tb->bd;
    alone.pool = NULL, alone.workers = 1;
    if (top_split_one(&alone, &tb->nodes[tb->open[i]], &tb->splits[i])) tb->failed = 1;
}

/* The top of the tree, level by level: a level of one range bins it on
 * every worker, a level of several splits them side by side. Every split
 * is the one build_rec makes for that range (the same function on the same
 * records), so the tree does not depend on the thread count. */
static int top_levels(top_build *tb, uint32_t n, aabb nb, aabb cb)
{
    if (top_add(tb, 0, n, nb, cb, 0) < 0) return -1;
    while (tb->next_n) {
        uint32_t *t = tb->open;
        tb->open = tb->next;
        tb->next = t;
        tb->open_n = tb->next_n;
        tb->next_n = 0;
        mem_free(tb->splits);
        tb->splits = mem_malloc((size_t)tb->open_n * sizeof *tb->splits);
        if (!tb->splits) return -1;
        if (tb->open_n == 1) {
            if (top_split_one(tb->bd, &tb->nodes[tb->open[0]], &tb->splits[0])) return -1;
        } else if (parallel_for(tb->bd->pool, tb->open_n, top_split_task, tb) || tb->failed) {
            return -1;
        }
        /* children in the order of the open list: the same numbering for any thread count */
        for (uint32_t k = 0; k < tb->open_n; k++) {
            uint32_t at = tb->open[k];
            const top_split *ts = &tb->splits[k];
            top_node nd = tb->nodes[at];
            if (ts->sp.mid == 0) {
                tb->nodes[at].task = (int32_t)tb->task_count;
                tb->tasks[tb->task_count++] = at;
                continue;
            }
            int32_t l = top_add(tb, nd.begin, ts->sp.mid, ts->lb, ts->lcb, nd.depth + 1);
            int32_t r = l < 0 ? -1 : top_add(tb, ts->sp.mid, nd.end, ts->rb, ts->rcb, nd.depth + 1);
            if (r < 0) return -1;
            tb->nodes[at].left = l;
            tb->nodes[at].right = r;
            tb->nodes[at].axis = (uint16_t)ts->sp.axis;
        }
    }
    return 0;
}

static void top_task(void *arg, uint32_t i, int worker)
{
    (void)worker;
    top_build *tb = arg;
    const top_node *nd = &tb->nodes[tb->tasks[i]];
    node_vec *nv = &tb->sub[i];
    nv->v = tb->out + tb->base[i];
    nv->cap = 2 * (nd->end - nd->begin) - 1;
    nv->borrowed = 1;
    builder alone = *tb->bd;
    alone.pool = NULL, alone.workers = 1; /* bins serially: no parallel_for inside one */
    if (build_rec(&alone, nv, nd->begin, nd->end, nd->box, nd->cbox, nd->depth) < 0) tb->failed = 1;
}

/* The tree is built in one array of 2n - 1 nodes, the most a binary tree
 * over n primitives (none in an empty leaf) can have: depth first, each
 * top node takes one slot and each subtree task a slice of 2m - 1 for its
 * m primitives, so the tasks write their nodes where they will stay but
 * for a shift. Returns the slots taken from *next on. */
static void reserve(top_build *tb, int32_t t, uint32_t *next)
{
    const top_node *nd = &tb->nodes[t];
    if (nd->task >= 0) {
        tb->base[nd->task] = *next;
        *next += 2 * (nd->end - nd->begin) - 1;
        return;
    }
    *next += 1;
    reserve(tb, nd->left, next);
    reserve(tb, nd->right, next);
}

/* Closes the gaps the slices left, depth first: every node only moves
 * down, to a place below any slice not yet moved, so one pass in order
 * never overwrites what it has still to move. Returns the node's index. */
static uint32_t compact(top_build *tb, int32_t t, uint32_t *next)
{
    const top_node *nd = &tb->nodes[t];
    uint32_t at = *next;
    if (nd->task >= 0) {
        const node_vec *sv = &tb->sub[nd->task];
        bvh_node *o = tb->out + at;
        memmove(o, sv->v, (size_t)sv->n * sizeof *o);
        for (uint32_t k = 0; k < sv->n; k++)
            if (o[k].count == 0) o[k].offset += at; /* right children: slice-relative until now */
        *next += sv->n;
        return at;
    }
    *next += 1;
    bvh_node node;
    memset(&node, 0, sizeof node);
    set_bounds(&node, nd->box);
    node.axis = nd->axis;
    (void)compact(tb, nd->left, next);
    node.offset = compact(tb, nd->right, next);
    tb->out[at] = node;
    return at;
}

/* ---- per-primitive passes, in chunks on every worker ---- */

#define PRIM_CHUNK (1u << 16)

typedef struct prim_job {
    primref *refs;
    bvh_box_fn box;
    void *arg;
    uint32_t *prims;
    uint32_t n;
} prim_job;

static void refs_task(void *arg, uint32_t c, int worker)
{
    (void)worker;
    const prim_job *j = arg;
    uint32_t e = (c + 1) * PRIM_CHUNK < j->n ? (c + 1) * PRIM_CHUNK : j->n;
    for (uint32_t i = c * PRIM_CHUNK; i < e; i++) {
        aabb b = j->box(j->arg, i);
        j->refs[i] = (primref){{b.lo.x, b.lo.y, b.lo.z}, i, {b.hi.x, b.hi.y, b.hi.z}, 0};
    }
}

static void prims_task(void *arg, uint32_t c, int worker)
{
    (void)worker;
    const prim_job *j = arg;
    uint32_t e = (c + 1) * PRIM_CHUNK < j->n ? (c + 1) * PRIM_CHUNK : j->n;
    for (uint32_t i = c * PRIM_CHUNK; i < e; i++) j->prims[i] = j->refs[i].id;
}

int bvh_build(bvh *b, uint32_t n, bvh_box_fn box, void *arg, struct pool *p)
{
    return bvh_build_blocked(b, n, box, arg, p, 0);
}

int bvh_build_blocked(bvh *b, uint32_t n, bvh_box_fn box, void *arg, struct pool *p, int block_log)
{
    memset(b, 0, sizeof *b);
    builder bd = {mem_malloc((size_t)n * sizeof(primref) + 1), p, p ? p->threads : 1, block_log};
    int rc = -1;
    node_vec out = {0};
    top_build tb = {0};
    uint32_t *prims = mem_malloc((size_t)n * sizeof *prims + 1);
    prim_job pj = {bd.refs, box, arg, prims, n};
    uint32_t chunks = (n + PRIM_CHUNK - 1) / PRIM_CHUNK;
    if (!bd.refs || !prims || parallel_for(p, chunks, refs_task, &pj)) goto done;
    if (n == 0) {
        uint32_t at;
        if (node_vec_push(&out, &at)) goto done;
        set_bounds(&out.v[at], aabb_empty());
        out.depth = 1;
    } else {
        tb.bd = &bd;
        /* about 4 subtrees per worker, none smaller than 4096 primitives */
        tb.grain = bd.workers > 1 ? n / (uint32_t)(4 * bd.workers) : n;
        if (tb.grain < 4096) tb.grain = 4096;
        aabb cb, nb = range_bounds(&bd, 0, n, &cb);
        if (top_levels(&tb, n, nb, cb) < 0) goto done;
        tb.sub = mem_calloc(tb.task_count, sizeof *tb.sub);
        tb.base = mem_malloc((size_t)tb.task_count * sizeof *tb.base);
        /* only the pages the nodes are written to get backed: about half */
        tb.out = out.v = mem_malloc(((size_t)2 * n - 1) * sizeof *out.v);
        if (!tb.sub || !tb.base || !out.v) goto done;
        uint32_t next = 0;
        reserve(&tb, 0, &next);
        if (parallel_for(p, tb.task_count, top_task, &tb) || tb.failed) goto done;
        for (uint32_t i = 0; i < tb.task_count; i++)
            if (tb.sub[i].depth > out.depth) out.depth = tb.sub[i].depth;
        for (uint32_t i = 0; i < tb.n; i++)
            if (tb.nodes[i].depth + 1 > out.depth) out.depth = tb.nodes[i].depth + 1;
        next = 0;
        (void)compact(&tb, 0, &next);
        out.n = next;
        bvh_node *v = mem_realloc(out.v, (size_t)out.n * sizeof *v); /* trimmed: the tail was never touched */
        if (v) out.v = v;
    }
    if (parallel_for(p, chunks, prims_task, &pj)) goto done;
    b->nodes = out.v;
    b->node_count = out.n;
    b->depth = out.depth;
    b->prims = prims;
    b->prim_count = n;
    prims = NULL;
    out.v = NULL;
    rc = 0;
done:
    mem_free(tb.sub);
    mem_free(tb.base);
    mem_free(tb.nodes);
    mem_free(tb.tasks);
    mem_free(tb.open);
    mem_free(tb.next);
    mem_free(tb.splits);
    mem_free(out.v);
    mem_free(bd.refs);
    mem_free(prims);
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
