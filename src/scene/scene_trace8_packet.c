/* scene_trace8_packet.c — eight rays through the 8-wide BVH together
 * (scene_packet.h). Built with scene_trace8.c's flags (-mavx2, no FMA) and
 * called only where scene_packet_ok, so only on CPUs with AVX2.
 *
 * Why the answers are the single ray's: a lane's slab test of a node is
 * bvh8_hit_children with that lane's ray and its own current tmax, and its
 * triangle tests are triangle8's and triangle_hit's on its own ray, so t,
 * u and v of every candidate are the single ray's bits. A lane's tmax only
 * shrinks to distances it hit, so it never falls below the lane's nearest
 * hit t*; a box that holds the t* hit passes the conservative slab test at
 * any tmax >= t*, so the lane reaches it whatever order the packet walks
 * in, and the minimum is the same. What the order can change is which of
 * two primitives hit at exactly the same distance wins: every lane test
 * accepts up to and including its tmax, and a candidate at exactly tmax
 * marks the lane tied; tied lanes are traced again alone by
 * scene_intersect, so the tie goes as it goes there. Allocates nothing. */
#include <math.h>

#include "scene_packet.h"
#include "scene_trace.h"

#if defined(__AVX2__)

#define PACKET_WIDEN 1.0000004f /* ray_box's far-side widening, as BVH8_WIDEN */

/* A child waiting on the stack with the lanes that reached it and the
 * least of their entry distances (the order key, and the bound that culls
 * a lane whose tmax has since fallen below it). */
typedef struct packet_entry {
    uint32_t child;
    uint8_t count;
    uint8_t lanes;
    float near;
} packet_entry;

/* The lanes' broadcast terms (set once) and their current tmax. */
typedef struct packet {
    __m256 o[SCENE_PACKET_W][3], inv[SCENE_PACKET_W][3], tmin[SCENE_PACKET_W];
    float tmax[SCENE_PACKET_W] __attribute__((aligned(32)));
    ray *r;
    hit *h;
    unsigned found, tie;
} packet;

/* An 8x8 bit matrix transposed (byte i bit j → byte j bit i): the lanes'
 * child masks turned into each child's lane mask (Hacker's Delight 7-3). */
static inline uint64_t transpose8(uint64_t x)
{
    uint64_t t;
    t = (x ^ (x >> 7)) & 0x00AA00AA00AA00AAull;
    x ^= t ^ (t << 7);
    t = (x ^ (x >> 14)) & 0x0000CCCC0000CCCCull;
    x ^= t ^ (t << 14);
    t = (x ^ (x >> 28)) & 0x00000000F0F0F0F0ull;
    x ^= t ^ (t << 28);
    return x;
}

/* A candidate of lane l at distance ph->t: nearer than its tmax is a hit
 * (record_hit's fields), exactly at it a tie. */
static inline void lane_offer(packet *p, int l, const prim_hit *ph, uint32_t ref)
{
    if (ph->t < p->tmax[l]) {
        hit *h = &p->h[l];
        h->t = ph->t;
        h->u = ph->u;
        h->v = ph->v;
        h->prim = ref;
        h->sub = ph->part;
        p->tmax[l] = ph->t;
        p->found |= 1u << l;
    } else if (ph->t == p->tmax[l]) {
        p->tie |= 1u << l;
    }
}

/* Lane l's ray with its interval closed at tmax: the scalar tests accept
 * t < tmax, so one float further accepts t == tmax too (the tie). */
static inline ray lane_ray_to(const packet *p, int l)
{
    ray rr = p->r[l];
    rr.tmax = nextafterf(p->tmax[l], INFINITY);
    return rr;
}

static inline void lane_pack(const rtrt_scene *s, packet *p, int l, uint32_t pack, uint32_t count)
{
    const triangle8 *q = &s->tri8[pack];
    float t[8], u[8], v[8];
    int edge, mask = triangle8_intersect_to(q, (1 << count) - 1, &p->r[l], p->tmax[l], 1, t, u, v, &edge);
    int todo = mask | edge;
    while (todo) {
        int k = __builtin_ctz((unsigned)todo);
        todo &= todo - 1;
        prim_hit ph = {0};
        uint32_t i = q->index[k];
        if (edge & (1 << k)) {
            ray rr = lane_ray_to(p, l);
            if (!triangle_hit(&s->triangles[i], &rr, &ph)) continue;
        } else {
            ph.t = t[k], ph.u = u[k], ph.v = v[k];
        }
        lane_offer(p, l, &ph, PRIM_REF(PRIM_TRIANGLE, i));
    }
}

/* One primitive of a leaf that is not a pack, for lane l (prim_closest's
 * dispatch; no volumes reach here: scene_packet_ok). */
static inline void lane_prim(const rtrt_scene *s, packet *p, int l, uint32_t ref)
{
    uint32_t i = PRIM_INDEX(ref);
    ray rr = lane_ray_to(p, l);
    prim_hit ph = {0};
    switch (PRIM_TYPE(ref)) {
#define PACKET_CASE_(KIND, name, plural, shading, params)                     \
    case PRIM_##KIND:                                                        \
        if (!KIND##_IN_BVH || !name##_hit(&s->plural[i], &rr, &ph)) return; \
        break;
        RTRT_SHAPE_LIST(PACKET_CASE_, RTRT_SHAPE_NO_PARAMS_)
#undef PACKET_CASE_
    default: return;
    }
    lane_offer(p, l, &ph, ref);
}

static inline void leaf(const rtrt_scene *s, packet *p, const packet_entry *e, unsigned lanes)
{
    const uint32_t *refs = s->leaf_refs;
    while (lanes) {
        int l = __builtin_ctz(lanes);
        lanes &= lanes - 1;
        if (e->count & BVH8_PACKED) {
            lane_pack(s, p, l, e->child, e->count & ~BVH8_PACKED);
        } else {
            for (uint32_t k = 0; k < e->count; k++) lane_prim(s, p, l, refs[e->child + k]);
        }
    }
}

/* Pushes the children in cmask with their lanes (byte i of lanes8), the
 * nearest last (popped first). */
static inline int push_sorted(const bvh8_node *nd, int cmask, uint64_t lanes8, __m256 near8, packet_entry *stack, int sp)
{
    float near[8];
    _mm256_storeu_ps(near, near8);
    packet_entry *e = stack + sp;
    int k = 0;
    while (cmask) {
        int i = __builtin_ctz((unsigned)cmask);
        cmask &= cmask - 1;
        packet_entry x = {nd->child[i], nd->count[i], (uint8_t)(lanes8 >> (8 * i)), near[i]};
        int j = k++;
        for (; j > 0 && e[j - 1].near < x.near; j--) e[j] = e[j - 1];
        e[j] = x;
    }
    return sp + k;
}

static void walk(const rtrt_scene *s, packet *p, unsigned live)
{
    const bvh8 *t = &s->tree8;
    const __m256 inf = _mm256_set1_ps(INFINITY);
    packet_entry stack[BVH8_STACK];
    int sp = 0;
    uint32_t node = 0;
    unsigned lanes = live;
    for (;;) {
        const bvh8_node *nd = &t->nodes[node];
        uint64_t m8 = 0;
        __m256 nmin = inf;
        for (unsigned todo = lanes; todo; todo &= todo - 1) {
            int l = __builtin_ctz(todo);
            __m256 near;
            __m256 hv = bvh8_hit_children_v(nd, p->o[l][0], p->o[l][1], p->o[l][2], p->inv[l][0], p->inv[l][1],
                                            p->inv[l][2], p->tmin[l], _mm256_set1_ps(p->tmax[l]), &near);
            m8 |= (uint64_t)(unsigned)(_mm256_movemask_ps(hv) & nd->valid) << (8 * l);
            nmin = _mm256_min_ps(nmin, _mm256_blendv_ps(inf, near, hv));
        }
        uint64_t c8 = transpose8(m8); /* byte i: the lanes that hit child i */
        /* bit i: byte i of c8 is not zero (some lane hit child i); one
         * multiply gathers the bytes' low bits, where a loop over every set
         * bit was 2 % of the tetrahedron's whole process */
        uint64_t any = c8 | c8 >> 4;
        any |= any >> 2;
        any |= any >> 1;
        int cmask = (int)(((any & 0x0101010101010101ull) * 0x0102040810204080ull) >> 56);
        if (cmask && !(cmask & (cmask - 1))) {
            int i = __builtin_ctz((unsigned)cmask);
            unsigned ln = (unsigned)(c8 >> (8 * i)) & 0xffu;
            if (nd->count[i] == 0) { /* one inner child: walked into at once */
                node = nd->child[i];
                lanes = ln;
                continue;
            }
            float n8[8];
            _mm256_storeu_ps(n8, nmin);
            stack[sp++] = (packet_entry){nd->child[i], nd->count[i], (uint8_t)ln, n8[i]};
        } else if (cmask) {
            sp = push_sorted(nd, cmask, c8, nmin, stack, sp);
        }
        for (;;) {
            if (sp == 0) return;
            packet_entry e = stack[--sp];
            /* a lane whose tmax fell below the least entry distance since the push: the single ray would skip it too */
            __m256 far = _mm256_mul_ps(_mm256_load_ps(p->tmax), _mm256_set1_ps(PACKET_WIDEN));
            unsigned ln = e.lanes & ~(unsigned)_mm256_movemask_ps(_mm256_cmp_ps(_mm256_set1_ps(e.near), far, _CMP_GT_OQ));
            if (!ln) continue;
            if (e.count == 0) {
                node = e.child;
                lanes = ln;
                break;
            }
            leaf(s, p, &e, ln);
        }
    }
}

unsigned scene_intersect_packet(trace_ctx *tc, ray r[SCENE_PACKET_W], hit h[SCENE_PACKET_W], unsigned active)
{
    const rtrt_scene *s = tc->scene;
    const bvh8 *t = &s->tree8;
    packet p;
    p.r = r;
    p.h = h;
    p.found = p.tie = 0;
    float tmax0[SCENE_PACKET_W];
    unsigned live = 0;
    tc->rays += (uint64_t)__builtin_popcount(active);
    for (int l = 0; l < SCENE_PACKET_W; l++) {
        p.tmax[l] = -INFINITY;
        if (!(active & (1u << l))) continue;
        tmax0[l] = r[l].tmax;
        if (unbounded_closest(s, &r[l], &h[l])) p.found |= 1u << l;
        p.tmax[l] = r[l].tmax;
        float t0, t1;
        if (!ray_box(&r[l], t->lo, t->hi, &t0, &t1)) continue;
        live |= 1u << l;
        p.o[l][0] = _mm256_set1_ps(r[l].o.x), p.o[l][1] = _mm256_set1_ps(r[l].o.y), p.o[l][2] = _mm256_set1_ps(r[l].o.z);
        p.inv[l][0] = _mm256_set1_ps(r[l].inv_d.x), p.inv[l][1] = _mm256_set1_ps(r[l].inv_d.y);
        p.inv[l][2] = _mm256_set1_ps(r[l].inv_d.z);
        p.tmin[l] = _mm256_set1_ps(r[l].tmin);
    }
    if (live) walk(s, &p, live);
    for (unsigned todo = live; todo; todo &= todo - 1) r[__builtin_ctz(todo)].tmax = p.tmax[__builtin_ctz(todo)];
    /* exact ties: the single ray decides, from the lane's first interval */
    for (unsigned todo = p.tie; todo; todo &= todo - 1) {
        int l = __builtin_ctz(todo);
        r[l].tmax = tmax0[l];
        p.found &= ~(1u << l);
        if (scene_intersect(tc, &r[l], &h[l])) p.found |= 1u << l;
        tc->rays--; /* counted once above */
    }
    return p.found;
}

#else /* no AVX2 compiler: scene_packet_ok never holds (wide8 is never set) */

unsigned scene_intersect_packet(trace_ctx *tc, ray r[SCENE_PACKET_W], hit h[SCENE_PACKET_W], unsigned active)
{
    unsigned found = 0;
    for (int l = 0; l < SCENE_PACKET_W; l++)
        if ((active & (1u << l)) && scene_intersect(tc, &r[l], &h[l])) found |= 1u << l;
    return found;
}

#endif
