/* scene_trace8.c — the 8-wide BVH traversal with AVX2: all eight child
 * boxes in one slab test, children visited nearest first, each leaf's
 * triangles (up to eight) in one triangle8 test, and an any-hit walk that
 * stops at the first blocker. Built with its own flags (-mavx2, no -mfma:
 * see CMakeLists.txt) and called only when the scene committed with wide8
 * set, which it does only when the CPU reports AVX2, so the same binary
 * runs on a CPU without it (on the 4-wide SSE path of scene_trace.c). The
 * box and triangle arithmetic is the 4-wide path's lane by lane, so the
 * nearest hit is the same distance on either path. Allocates nothing. */
#if defined(RTRT_TRY_AVX512) && defined(__AVX2__)
/* an experiment's build only (CMAKE_C_FLAGS=-DRTRT_TRY_AVX512): this file
 * with AVX-512 on, to measure against the AVX2 build (README, issue 11) */
#pragma GCC target("avx512f,avx512vl,avx512bw,avx512dq")
#endif
#include "scene_trace.h"

#if defined(__AVX2__)

/* A child waiting on the stack: node, first primitive or pack; count
 * (0: inner node, with BVH8_PACKED: a triangle8); where the ray enters it. */
typedef struct bvh8_entry {
    uint32_t child;
    uint32_t count;
    float near;
} bvh8_entry;

/* ray_box's far-side widening (ray.h): an entry is still reachable while it
 * starts before the widened end of the shrunken interval. */
#define BVH8_WIDEN 1.0000004f

/* The ray's broadcast terms, set once per ray. */
typedef struct ray8 {
    __m256 ox, oy, oz, ix, iy, iz, tmin;
} ray8;

static inline ray8 ray8_of(const ray *r)
{
    return (ray8){_mm256_set1_ps(r->o.x),     _mm256_set1_ps(r->o.y),     _mm256_set1_ps(r->o.z),
                  _mm256_set1_ps(r->inv_d.x), _mm256_set1_ps(r->inv_d.y), _mm256_set1_ps(r->inv_d.z),
                  _mm256_set1_ps(r->tmin)};
}

static inline int node_hits(const bvh8_node *nd, const ray8 *q, float tmax, __m256 *near)
{
    return bvh8_hit_children(nd, q->ox, q->oy, q->oz, q->ix, q->iy, q->iz, q->tmin, _mm256_set1_ps(tmax), near);
}

/* A packed leaf, closest hit: the lanes taken in leaf order against the
 * shrinking interval, as the 4-wide packs and the one-by-one loop take them. */
static inline int pack_closest(const rtrt_scene *s, uint32_t pack, uint32_t count, ray *r, hit *h)
{
    const triangle8 *q = &s->tri8[pack];
    float t[8], u[8], v[8];
    int edge, mask = triangle8_intersect(q, (1 << count) - 1, r, t, u, v, &edge);
    int todo = mask | edge, found = 0;
    while (todo) {
        int lane = __builtin_ctz((unsigned)todo);
        todo &= todo - 1;
        prim_hit ph = {0};
        uint32_t i = q->index[lane];
        if (edge & (1 << lane)) {
            if (!triangle_hit(&s->triangles[i], r, &ph)) continue;
        } else if (t[lane] < r->tmax) {
            ph.t = t[lane], ph.u = u[lane], ph.v = v[lane];
        } else {
            continue;
        }
        record_hit(&ph, PRIM_REF(PRIM_TRIANGLE, i), r, h);
        found = 1;
    }
    return found;
}

/* Pushes the children in mask, the nearest last (popped first). */
static inline int push_sorted(const bvh8_node *nd, int mask, __m256 near8, bvh8_entry *stack, int sp)
{
    float near[8];
    _mm256_storeu_ps(near, near8);
    bvh8_entry *e = stack + sp;
    int k = 0;
    while (mask) {
        int i = __builtin_ctz((unsigned)mask);
        mask &= mask - 1;
        bvh8_entry x = {nd->child[i], nd->count[i], near[i]};
        /* insertion, farthest first: at most eight */
        int j = k++;
        for (; j > 0 && e[j - 1].near < x.near; j--) e[j] = e[j - 1];
        e[j] = x;
    }
    return sp + k;
}

int scene_intersect8(trace_ctx *tc, ray *r, hit *h)
{
    const rtrt_scene *s = tc->scene;
    const bvh8 *t = &s->tree8;
    const uint32_t *refs = s->leaf_refs;
    int found = 0;
    float t0, t1;
    if (!ray_box(r, t->lo, t->hi, &t0, &t1)) return 0;
    if (t->root_count) {
        for (uint32_t k = 0; k < t->root_count; k++) found |= prim_closest(tc, refs[t->root_first + k], r, h);
        return found;
    }
    ray8 q = ray8_of(r);
    bvh8_entry stack[BVH8_STACK];
    int sp = 0;
    uint32_t node = 0;
    for (;;) {
        __m256 near;
        const bvh8_node *nd = &t->nodes[node];
        int mask = node_hits(nd, &q, r->tmax, &near);
        if (mask && !(mask & (mask - 1))) {
            /* one child: no sorting, and an inner one is walked into at once */
            int i = __builtin_ctz((unsigned)mask);
            if (nd->count[i] == 0) {
                node = nd->child[i];
                continue;
            }
            float n8[8];
            _mm256_storeu_ps(n8, near);
            stack[sp++] = (bvh8_entry){nd->child[i], nd->count[i], n8[i]};
        } else if (mask) {
            sp = push_sorted(nd, mask, near, stack, sp);
        }
        /* pop until an inner node is due, testing the leaves on the way */
        for (;;) {
            if (sp == 0) return found;
            bvh8_entry e = stack[--sp];
            if (e.near > r->tmax * BVH8_WIDEN) continue; /* a closer hit was found since it was pushed */
            if (e.count == 0) {
                node = e.child;
                break;
            }
            if (e.count & BVH8_PACKED) {
                found |= pack_closest(s, e.child, e.count & ~BVH8_PACKED, r, h);
            } else {
                for (uint32_t k = 0; k < e.count; k++) found |= prim_closest(tc, refs[e.child + k], r, h);
            }
        }
    }
}

int scene_occluded8(trace_ctx *tc, const ray *r, uint32_t *blocker)
{
    const rtrt_scene *s = tc->scene;
    uint32_t by = 0; /* the blocker found, for the memo: ref + 1 */
    const bvh8 *t = &s->tree8;
    const uint32_t *refs = s->leaf_refs;
    float t0, t1;
    if (!ray_box(r, t->lo, t->hi, &t0, &t1)) return 0;
    if (t->root_count) {
        for (uint32_t k = 0; k < t->root_count; k++)
            if (prim_occludes(tc, refs[t->root_first + k], r)) return 1;
        return 0;
    }
    /* any hit ends it: no ordering; a node's leaves are tested before its
     * inner children are walked (a blocker found sooner ends more walks) */
    ray8 q = ray8_of(r);
    uint32_t stack[BVH8_STACK];
    int sp = 0;
    stack[sp++] = 0;
    while (sp) {
        const bvh8_node *nd = &t->nodes[stack[--sp]];
        __m256 near;
        int mask = node_hits(nd, &q, r->tmax, &near);
        while (mask) {
            int i = __builtin_ctz((unsigned)mask);
            mask &= mask - 1;
            uint32_t count = nd->count[i];
            if (count == 0) {
                stack[sp++] = nd->child[i];
            } else if (count & BVH8_PACKED) {
                if (pack8_occluded(s, nd->child[i], count & ~BVH8_PACKED, r, &by)) goto blocked;
            } else {
                for (uint32_t k = 0; k < count; k++) {
                    uint32_t ref = refs[nd->child[i] + k];
                    if (prim_occludes(tc, ref, r)) {
                        /* a volume is no memo: testing it first is a whole march */
                        by = PRIM_TYPE(ref) == PRIM_VOLUME ? 0 : ref + 1;
                        goto blocked;
                    }
                }
            }
        }
    }
    return 0;
blocked:
    if (blocker && by) *blocker = by;
    return 1;
}

#else /* a compiler without AVX2: commit never sets wide8 (scene.c) */

int scene_intersect8(trace_ctx *tc, ray *r, hit *h)
{
    (void)tc, (void)r, (void)h;
    return 0;
}

int scene_occluded8(trace_ctx *tc, const ray *r, uint32_t *blocker)
{
    (void)tc, (void)r, (void)blocker;
    return 0;
}

#endif
