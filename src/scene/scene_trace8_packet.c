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
#include <stddef.h>

#include "../core/avx8.h"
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

/* Eight rays axis by axis, and their bounds for the interval culling below. */
typedef struct rays_soa {
    __m256 ox, oy, oz, ix, iy, iz, tmin, tmax;               /* lane l: ray l */
    __m256 dx, dy, dz;
    __m256 olo[3], ohi[3], ilo[3], ihi[3], tmin_lo, tmax_hi; /* the packet's bounds, broadcast */
    int interval;                                            /* the bounds may be used (see above) */
} rays_soa;

/* The lanes' broadcast terms (set once: rays_setup, straight into q) and their current tmax. */
typedef struct packet {
    rays_soa q; /* lane l: ray l; the directions (quads8); the live rays' bounds for the interval test */
    float tmax[SCENE_PACKET_W] __attribute__((aligned(32)));
    ray *r;
    hit *h;
    unsigned found, tie;
} packet;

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

/* lane_offer for the lanes of `in` (candidates at t <= tmax): nearer than
 * the lane's tmax a hit with t, u, v and part 0, exactly at it a tie. */
static inline void offer8(packet *p, unsigned in, __m256 tt, __m256 u, __m256 v, uint32_t ref)
{
    if (!in) return;
    __m256 tmax = _mm256_load_ps(p->tmax);
    unsigned near = in & (unsigned)_mm256_movemask_ps(_mm256_cmp_ps(tt, tmax, _CMP_LT_OQ));
    p->tie |= in & ~near; /* the rest are at exactly tmax */
    if (!near) return;
    _mm256_store_ps(p->tmax, _mm256_blendv_ps(tmax, tt, avx8_lanes(near)));
    float ts[8], us[8], vs[8];
    _mm256_storeu_ps(ts, tt), _mm256_storeu_ps(us, u), _mm256_storeu_ps(vs, v);
    p->found |= near;
    for (; near; near &= near - 1) { /* record_hit's fields */
        int l = __builtin_ctz(near);
        hit *h = &p->h[l];
        h->t = ts[l], h->u = us[l], h->v = vs[l], h->prim = ref, h->sub = 0;
    }
}

/* t <= tmax for a finite tmax, t < tmax for an infinite one: t <
 * nextafterf(tmax, inf), the interval lane_ray_to gives. */
static inline __m256 below8(__m256 t, __m256 tmax)
{
    return _mm256_or_ps(_mm256_cmp_ps(t, tmax, _CMP_LT_OQ), _mm256_and_ps(_mm256_cmp_ps(t, tmax, _CMP_EQ_OQ),
                                                                          _mm256_cmp_ps(tmax, _mm256_set1_ps(INFINITY), _CMP_NEQ_OQ)));
}

/* The entry, else the exit, of the lanes of ok against each lane's
 * interval (tmin < t, t < nextafterf(tmax, inf)), offered as primitive
 * ref's hit (u = v = 0): box_intersect's and sphere_intersect's last steps. */
static inline void offer_first8(packet *p, __m256 ok, __m256 t0, __m256 t1, uint32_t ref)
{
    __m256 tmax = _mm256_load_ps(p->tmax);
    __m256 in0 = _mm256_and_ps(ok, _mm256_and_ps(_mm256_cmp_ps(t0, p->q.tmin, _CMP_GT_OQ), below8(t0, tmax)));
    __m256 in1 = _mm256_andnot_ps(in0, _mm256_and_ps(ok, _mm256_and_ps(_mm256_cmp_ps(t1, p->q.tmin, _CMP_GT_OQ), below8(t1, tmax))));
    const __m256 z = _mm256_setzero_ps();
    offer8(p, (unsigned)_mm256_movemask_ps(_mm256_or_ps(in0, in1)), _mm256_blendv_ps(t1, t0, in0), z, z, ref);
}

/* Sphere `ref` for the lanes in `lanes` at once: sphere_intersect's
 * operations lane by lane in its order (the square root and divisions
 * correctly rounded, nothing fused), then lane_offer. */
static inline void sphere8(const rtrt_scene *s, packet *p, unsigned lanes, uint32_t ref)
{
    const sphere *sp = &s->spheres[PRIM_INDEX(ref)];
#define B_(x) _mm256_set1_ps(x)
#define DOT_(ax, ay, az, bx, by, bz) \
    _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(ax, bx), _mm256_mul_ps(ay, by)), _mm256_mul_ps(az, bz))
    const __m256 sign = B_(-0.0f), rr = B_(sp->r * sp->r);
    __m256 fx = _mm256_sub_ps(p->q.ox, B_(sp->c.x)), fy = _mm256_sub_ps(p->q.oy, B_(sp->c.y)),
           fz = _mm256_sub_ps(p->q.oz, B_(sp->c.z));
    __m256 a = DOT_(p->q.dx, p->q.dy, p->q.dz, p->q.dx, p->q.dy, p->q.dz);
    __m256 b = _mm256_xor_ps(DOT_(fx, fy, fz, p->q.dx, p->q.dy, p->q.dz), sign);
    __m256 ba = _mm256_div_ps(b, a);
    __m256 lx = _mm256_add_ps(fx, _mm256_mul_ps(p->q.dx, ba)), ly = _mm256_add_ps(fy, _mm256_mul_ps(p->q.dy, ba)),
           lz = _mm256_add_ps(fz, _mm256_mul_ps(p->q.dz, ba));
    __m256 disc = _mm256_sub_ps(rr, DOT_(lx, ly, lz, lx, ly, lz));
    /* on unless disc < 0 (a NaN goes on, as there) */
    __m256 ok = _mm256_andnot_ps(_mm256_cmp_ps(disc, _mm256_setzero_ps(), _CMP_LT_OQ), avx8_lanes(lanes));
    if (!_mm256_movemask_ps(ok)) return;
    __m256 c = _mm256_sub_ps(DOT_(fx, fy, fz, fx, fy, fz), rr);
    __m256 sq = _mm256_sqrt_ps(_mm256_mul_ps(a, disc));
    __m256 q = _mm256_add_ps(b, _mm256_or_ps(_mm256_andnot_ps(sign, sq), _mm256_and_ps(sign, b))); /* copysignf */
    __m256 t0 = _mm256_div_ps(c, q), t1 = _mm256_div_ps(q, a);
    __m256 sw = _mm256_cmp_ps(t0, t1, _CMP_GT_OQ);
    __m256 lo = _mm256_blendv_ps(t0, t1, sw), hi = _mm256_blendv_ps(t1, t0, sw);
#undef DOT_
#undef B_
    offer_first8(p, ok, lo, hi, ref);
}

/* Box `ref` for the lanes in `lanes` at once: box_intersect's operations
 * lane by lane (ray_box of the unbounded probe, the widening undone, the
 * entry then the exit against the lane's interval), then lane_offer. */
static inline void box8(const rtrt_scene *s, packet *p, unsigned lanes, uint32_t ref)
{
    const box *b = &s->boxes[PRIM_INDEX(ref)];
#define B_(x) _mm256_set1_ps(x)
    __m256 tx0 = _mm256_mul_ps(_mm256_sub_ps(B_(b->lo[0]), p->q.ox), p->q.ix), tx1 = _mm256_mul_ps(_mm256_sub_ps(B_(b->hi[0]), p->q.ox), p->q.ix);
    __m256 ty0 = _mm256_mul_ps(_mm256_sub_ps(B_(b->lo[1]), p->q.oy), p->q.iy), ty1 = _mm256_mul_ps(_mm256_sub_ps(B_(b->hi[1]), p->q.oy), p->q.iy);
    __m256 tz0 = _mm256_mul_ps(_mm256_sub_ps(B_(b->lo[2]), p->q.oz), p->q.iz), tz1 = _mm256_mul_ps(_mm256_sub_ps(B_(b->hi[2]), p->q.oz), p->q.iz);
    __m256 nr, fr;
    __m256 ok = _mm256_and_ps(bvh8_slab_span(tx0, tx1, ty0, ty1, tz0, tz1, B_(-INFINITY), B_(INFINITY), &nr, &fr),
                              avx8_lanes(lanes));
    if (!_mm256_movemask_ps(ok)) return;
    fr = _mm256_div_ps(fr, B_(1.0000004f));
#undef B_
    offer_first8(p, ok, nr, fr, ref);
}

/* Quad q for the lanes in `lanes` at once: quad_intersect's operations
 * lane by lane in its order (nothing fused, divisions correctly rounded),
 * against the interval lane_ray_to gives (t < nextafterf(tmax, inf) is
 * t <= tmax for a finite tmax, t < tmax for an infinite one), then
 * lane_offer's choice of hit or tie. A lane sees the leaf's primitives in
 * the leaf's order either way, so its answer is lane_prim's. */
static inline void quad8(const rtrt_scene *s, packet *p, unsigned lanes, uint32_t ref)
{
    const quad *q = &s->quads[PRIM_INDEX(ref)];
#define B_(x) _mm256_set1_ps(x)
    __m256 den = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(B_(q->n.x), p->q.dx), _mm256_mul_ps(B_(q->n.y), p->q.dy)),
                               _mm256_mul_ps(B_(q->n.z), p->q.dz));
    __m256 ax = _mm256_sub_ps(B_(q->p.x), p->q.ox), ay = _mm256_sub_ps(B_(q->p.y), p->q.oy),
           az = _mm256_sub_ps(B_(q->p.z), p->q.oz);
    __m256 num = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(B_(q->n.x), ax), _mm256_mul_ps(B_(q->n.y), ay)),
                               _mm256_mul_ps(B_(q->n.z), az));
    __m256 tt = _mm256_div_ps(num, den);
    __m256 tmax = _mm256_load_ps(p->tmax);
    __m256 in = _mm256_and_ps(_mm256_cmp_ps(den, _mm256_setzero_ps(), _CMP_NEQ_UQ), _mm256_cmp_ps(tt, p->q.tmin, _CMP_GT_OQ));
    in = _mm256_and_ps(in, _mm256_and_ps(below8(tt, tmax), avx8_lanes(lanes)));
    if (!_mm256_movemask_ps(in)) return;
    /* h = ray_at(tt) - p: o + d tt, then - p */
    __m256 hx = _mm256_sub_ps(_mm256_add_ps(p->q.ox, _mm256_mul_ps(p->q.dx, tt)), B_(q->p.x));
    __m256 hy = _mm256_sub_ps(_mm256_add_ps(p->q.oy, _mm256_mul_ps(p->q.dy, tt)), B_(q->p.y));
    __m256 hz = _mm256_sub_ps(_mm256_add_ps(p->q.oz, _mm256_mul_ps(p->q.dz, tt)), B_(q->p.z));
    /* alpha = w . (h x e2), beta = w . (e1 x h) */
    __m256 c0 = _mm256_sub_ps(_mm256_mul_ps(hy, B_(q->e2.z)), _mm256_mul_ps(hz, B_(q->e2.y)));
    __m256 c1 = _mm256_sub_ps(_mm256_mul_ps(hz, B_(q->e2.x)), _mm256_mul_ps(hx, B_(q->e2.z)));
    __m256 c2 = _mm256_sub_ps(_mm256_mul_ps(hx, B_(q->e2.y)), _mm256_mul_ps(hy, B_(q->e2.x)));
    __m256 al = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(B_(q->w.x), c0), _mm256_mul_ps(B_(q->w.y), c1)),
                              _mm256_mul_ps(B_(q->w.z), c2));
    c0 = _mm256_sub_ps(_mm256_mul_ps(B_(q->e1.y), hz), _mm256_mul_ps(B_(q->e1.z), hy));
    c1 = _mm256_sub_ps(_mm256_mul_ps(B_(q->e1.z), hx), _mm256_mul_ps(B_(q->e1.x), hz));
    c2 = _mm256_sub_ps(_mm256_mul_ps(B_(q->e1.x), hy), _mm256_mul_ps(B_(q->e1.y), hx));
    __m256 be = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(B_(q->w.x), c0), _mm256_mul_ps(B_(q->w.y), c1)),
                              _mm256_mul_ps(B_(q->w.z), c2));
    /* out where alpha < 0 || alpha > 1 || beta < 0 || beta > 1 (a NaN stays in, as there) */
    const __m256 z = _mm256_setzero_ps(), one = B_(1.0f);
    __m256 out = _mm256_or_ps(_mm256_or_ps(_mm256_cmp_ps(al, z, _CMP_LT_OQ), _mm256_cmp_ps(al, one, _CMP_GT_OQ)),
                              _mm256_or_ps(_mm256_cmp_ps(be, z, _CMP_LT_OQ), _mm256_cmp_ps(be, one, _CMP_GT_OQ)));
#undef B_
    offer8(p, (unsigned)_mm256_movemask_ps(_mm256_andnot_ps(out, in)), tt, al, be, ref);
}

static inline void leaf(const rtrt_scene *s, packet *p, const packet_entry *e, unsigned lanes)
{
    const uint32_t *refs = s->leaf_refs;
    if (!(e->count & BVH8_PACKED) && lanes & (lanes - 1)) { /* two lanes or more: quads, boxes, spheres side by side */
        for (uint32_t k = 0; k < e->count; k++) {
            uint32_t ref = refs[e->child + k];
            if (PRIM_TYPE(ref) == PRIM_QUAD)
                quad8(s, p, lanes, ref);
            else if (PRIM_TYPE(ref) == PRIM_BOX)
                box8(s, p, lanes, ref);
            else if (PRIM_TYPE(ref) == PRIM_SPHERE)
                sphere8(s, p, lanes, ref);
            else
                for (unsigned m = lanes; m; m &= m - 1) lane_prim(s, p, __builtin_ctz(m), ref);
        }
        return;
    }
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

/* Interval culling. The eight rays of a primary packet leave one eye
 * through neighbouring pixels, those of a shadow packet go toward one point
 * light from eight neighbouring hits: close together, so every node
 * is first tested once for all of them by interval arithmetic: where on
 * each axis every ray's direction has one sign and a finite reciprocal,
 * the slab distances of all eight lie between the extreme products of
 * [lo - o_max, lo - o_min] and [1/d_min, 1/d_max], so a child none of them
 * can reach is dropped with one test of the node's eight boxes. Each
 * surviving child is then tested for the lanes in one instruction, each
 * lane with ray_box's own arithmetic, so a lane walks exactly the boxes
 * its single ray's slab test passes (the interval test is conservative
 * operation by operation: float rounding is monotonic, so each rounded
 * bound is at or beyond the lane's rounded value, and a child it drops no
 * lane's own test would pass). */

/* The lanes whose ray passes ray_box of child i of nd, as a lane mask, and
 * their entry distances (bvh8_hit_children's operations, a lane a ray
 * instead of a lane a box, so each lane's bits are that test's). */
static inline __m256 lanes_hit_box(const bvh8_node *nd, int i, __m256 ox, __m256 oy, __m256 oz, __m256 ix, __m256 iy,
                                   __m256 iz, __m256 tmin, __m256 tmax, __m256 *near)
{
    __m256 tx0 = _mm256_mul_ps(_mm256_sub_ps(_mm256_broadcast_ss(&nd->lo_x[i]), ox), ix);
    __m256 tx1 = _mm256_mul_ps(_mm256_sub_ps(_mm256_broadcast_ss(&nd->hi_x[i]), ox), ix);
    __m256 ty0 = _mm256_mul_ps(_mm256_sub_ps(_mm256_broadcast_ss(&nd->lo_y[i]), oy), iy);
    __m256 ty1 = _mm256_mul_ps(_mm256_sub_ps(_mm256_broadcast_ss(&nd->hi_y[i]), oy), iy);
    __m256 tz0 = _mm256_mul_ps(_mm256_sub_ps(_mm256_broadcast_ss(&nd->lo_z[i]), oz), iz);
    __m256 tz1 = _mm256_mul_ps(_mm256_sub_ps(_mm256_broadcast_ss(&nd->hi_z[i]), oz), iz);
    return bvh8_slabs(tx0, tx1, ty0, ty1, tz0, tz1, tmin, tmax, near);
}

/* The lower and upper bound of (b - o) * inv over o in [olo, ohi] and inv
 * in [ilo, ihi] (one sign, finite): the least and greatest corner product. */
static inline void interval_slab(__m256 b, __m256 olo, __m256 ohi, __m256 ilo, __m256 ihi, __m256 *lo, __m256 *hi)
{
    __m256 xl = _mm256_sub_ps(b, ohi), xh = _mm256_sub_ps(b, olo);
    __m256 p0 = _mm256_mul_ps(xl, ilo), p1 = _mm256_mul_ps(xl, ihi), p2 = _mm256_mul_ps(xh, ilo),
           p3 = _mm256_mul_ps(xh, ihi);
    *lo = _mm256_min_ps(_mm256_min_ps(p0, p1), _mm256_min_ps(p2, p3));
    *hi = _mm256_max_ps(_mm256_max_ps(p0, p1), _mm256_max_ps(p2, p3));
}

/* The children of nd that some ray may reach, for rays whose origins and
 * reciprocal directions lie in [olo, ohi] and [ilo, ihi] axis by axis
 * (each of one sign, finite) and intervals in [tmin_lo, tmax_hi]. */
static inline int interval_children(const bvh8_node *nd, const __m256 olo[3], const __m256 ohi[3], const __m256 ilo[3],
                                    const __m256 ihi[3], __m256 tmin_lo, __m256 tmax_hi)
{
    const float *lo[3] = {nd->lo_x, nd->lo_y, nd->lo_z}, *hi[3] = {nd->hi_x, nd->hi_y, nd->hi_z};
    __m256 nr = tmin_lo, fr = tmax_hi;
    for (int a = 0; a < 3; a++) {
        __m256 l0, h0, l1, h1;
        interval_slab(_mm256_loadu_ps(lo[a]), olo[a], ohi[a], ilo[a], ihi[a], &l0, &h0);
        interval_slab(_mm256_loadu_ps(hi[a]), olo[a], ohi[a], ilo[a], ihi[a], &l1, &h1);
        nr = _mm256_max_ps(nr, _mm256_min_ps(l0, l1)); /* a lane's entry on this axis is at least this */
        fr = _mm256_min_ps(fr, _mm256_max_ps(h0, h1)); /* and its exit at most this */
    }
    fr = _mm256_mul_ps(fr, _mm256_set1_ps(1.0000004f));
    return _mm256_movemask_ps(_mm256_cmp_ps(nr, fr, _CMP_LE_OQ)) & nd->valid;
}

/* Lists longer than this are culled eight leaves at a time by the packet's
 * interval test before the lanes' own box tests; for shorter ones (most of
 * the room's) the lanes' tests alone cost less. */
#define LIST_INTERVAL_MIN 4
#define SHADOW_INTERVAL_MIN 4

/* Of the listed leaves g .. g + 7 (g a multiple of 8), those some ray may
 * reach: interval_children's test of their boxes (list->box), as a mask
 * (bit j: leaf g + j). */
static inline unsigned interval_listed(const scene_leaf_list *list, int g, const __m256 olo[3], const __m256 ohi[3],
                                       const __m256 ilo[3], const __m256 ihi[3], __m256 tmin_lo, __m256 tmax_hi)
{
    __m256 nr = tmin_lo, fr = tmax_hi;
    for (int a = 0; a < 3; a++) {
        __m256 l0, h0, l1, h1;
        interval_slab(_mm256_load_ps(&list->box[a][g]), olo[a], ohi[a], ilo[a], ihi[a], &l0, &h0);
        interval_slab(_mm256_load_ps(&list->box[3 + a][g]), olo[a], ohi[a], ilo[a], ihi[a], &l1, &h1);
        nr = _mm256_max_ps(nr, _mm256_min_ps(l0, l1));
        fr = _mm256_min_ps(fr, _mm256_max_ps(h0, h1));
    }
    fr = _mm256_mul_ps(fr, _mm256_set1_ps(1.0000004f));
    int left = list->n - g;
    return (unsigned)_mm256_movemask_ps(_mm256_cmp_ps(nr, fr, _CMP_LE_OQ)) & (left >= 8 ? 0xffu : (1u << left) - 1u);
}

/* lanes_hit_box of listed leaf k (the same box, so the same bits). */
static inline __m256 lanes_hit_listed(const scene_leaf_list *list, int k, __m256 ox, __m256 oy, __m256 oz, __m256 ix,
                                      __m256 iy, __m256 iz, __m256 tmin, __m256 tmax, __m256 *near)
{
    __m256 tx0 = _mm256_mul_ps(_mm256_sub_ps(_mm256_broadcast_ss(&list->box[0][k]), ox), ix);
    __m256 tx1 = _mm256_mul_ps(_mm256_sub_ps(_mm256_broadcast_ss(&list->box[3][k]), ox), ix);
    __m256 ty0 = _mm256_mul_ps(_mm256_sub_ps(_mm256_broadcast_ss(&list->box[1][k]), oy), iy);
    __m256 ty1 = _mm256_mul_ps(_mm256_sub_ps(_mm256_broadcast_ss(&list->box[4][k]), oy), iy);
    __m256 tz0 = _mm256_mul_ps(_mm256_sub_ps(_mm256_broadcast_ss(&list->box[2][k]), oz), iz);
    __m256 tz1 = _mm256_mul_ps(_mm256_sub_ps(_mm256_broadcast_ss(&list->box[5][k]), oz), iz);
    return bvh8_slabs(tx0, tx1, ty0, ty1, tz0, tz1, tmin, tmax, near);
}

/* The packet's terms from the rays of lanes `live`; the others copy a live
 * one (their results are masked off). From soa where the rays' maker
 * gave it, else gathered from r. */
static void rays_setup(rays_soa *q, const ray r[SCENE_PACKET_W], const ray8_soa *soa, unsigned live)
{
    int first = __builtin_ctz(live), idx[8];
    if (soa && live == 0xffu) { /* every lane live (a whole packet): the vectors as they are */
        q->ox = _mm256_loadu_ps(soa->ox), q->oy = _mm256_loadu_ps(soa->oy), q->oz = _mm256_loadu_ps(soa->oz);
        q->ix = _mm256_loadu_ps(soa->ix), q->iy = _mm256_loadu_ps(soa->iy), q->iz = _mm256_loadu_ps(soa->iz);
        q->tmin = _mm256_loadu_ps(soa->tmin), q->tmax = _mm256_loadu_ps(soa->tmax);
        q->dx = _mm256_loadu_ps(soa->dx), q->dy = _mm256_loadu_ps(soa->dy), q->dz = _mm256_loadu_ps(soa->dz);
    } else if (soa) {
        for (int l = 0; l < 8; l++) idx[l] = (live >> l) & 1u ? l : first;
        __m256i vi = _mm256_loadu_si256((const __m256i *)idx);
#define RAY_FIELD_(f) _mm256_permutevar8x32_ps(_mm256_loadu_ps(soa->f), vi)
        q->ox = RAY_FIELD_(ox), q->oy = RAY_FIELD_(oy), q->oz = RAY_FIELD_(oz);
        q->ix = RAY_FIELD_(ix), q->iy = RAY_FIELD_(iy), q->iz = RAY_FIELD_(iz);
        q->tmin = RAY_FIELD_(tmin), q->tmax = RAY_FIELD_(tmax);
        q->dx = RAY_FIELD_(dx), q->dy = RAY_FIELD_(dy), q->dz = RAY_FIELD_(dz);
#undef RAY_FIELD_
    } else {
        _Static_assert(sizeof(ray) % sizeof(float) == 0, "rays gather as floats");
        for (int l = 0; l < 8; l++) idx[l] = ((live >> l) & 1u ? l : first) * (int)(sizeof(ray) / sizeof(float));
        __m256i vi = _mm256_loadu_si256((const __m256i *)idx);
        const float *b = (const float *)r;
#define RAY_FIELD_(f) _mm256_i32gather_ps(b + offsetof(ray, f) / sizeof(float), vi, 4)
        q->ox = RAY_FIELD_(o.x), q->oy = RAY_FIELD_(o.y), q->oz = RAY_FIELD_(o.z);
        q->ix = RAY_FIELD_(inv_d.x), q->iy = RAY_FIELD_(inv_d.y), q->iz = RAY_FIELD_(inv_d.z);
        q->tmin = RAY_FIELD_(tmin), q->tmax = RAY_FIELD_(tmax);
        q->dx = RAY_FIELD_(d.x), q->dy = RAY_FIELD_(d.y), q->dz = RAY_FIELD_(d.z);
#undef RAY_FIELD_
    }
    /* every lane finite (x - x is 0 exactly for finite x, NaN for an
     * infinity or a NaN), and per axis one sign of the reciprocals: else the
     * corner products do not bound the lanes */
    const __m256 o[3] = {q->ox, q->oy, q->oz}, iv[3] = {q->ix, q->iy, q->iz}, z = _mm256_setzero_ps();
    __m256 fin = _mm256_cmp_ps(_mm256_sub_ps(q->tmin, q->tmin), z, _CMP_EQ_OQ);
    fin = _mm256_and_ps(fin, _mm256_cmp_ps(q->tmax, q->tmax, _CMP_ORD_Q)); /* tmax may be infinite */
    for (int a = 0; a < 3; a++) {
        fin = _mm256_and_ps(fin, _mm256_cmp_ps(_mm256_sub_ps(o[a], o[a]), z, _CMP_EQ_OQ));
        fin = _mm256_and_ps(fin, _mm256_cmp_ps(_mm256_sub_ps(iv[a], iv[a]), z, _CMP_EQ_OQ));
    }
    q->interval = _mm256_movemask_ps(fin) == 0xff;
    for (int a = 0; a < 3; a++) {
        float ilo = avx8_hmin(iv[a]), ihi = avx8_hmax(iv[a]);
        if (!(ilo > 0.0f || ihi < 0.0f)) q->interval = 0;
        q->olo[a] = _mm256_set1_ps(avx8_hmin(o[a])), q->ohi[a] = _mm256_set1_ps(avx8_hmax(o[a]));
        q->ilo[a] = _mm256_set1_ps(ilo), q->ihi[a] = _mm256_set1_ps(ihi);
    }
    q->tmin_lo = _mm256_set1_ps(avx8_hmin(q->tmin)), q->tmax_hi = _mm256_set1_ps(avx8_hmax(q->tmax));
}

/* plane_intersect for eight rays at once (lane l: ray l, interval
 * (tmin, tmax)): its operations lane by lane, so the same hits and t. */
static inline __m256 planes8_hit(const plane *pl, const ray8_soa *q, __m256 tmin, __m256 tmax, __m256 *t)
{
    __m256 nx = _mm256_set1_ps(pl->n.x), ny = _mm256_set1_ps(pl->n.y), nz = _mm256_set1_ps(pl->n.z);
    __m256 den = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(nx, _mm256_loadu_ps(q->dx)), _mm256_mul_ps(ny, _mm256_loadu_ps(q->dy))),
                               _mm256_mul_ps(nz, _mm256_loadu_ps(q->dz)));
    __m256 no = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(nx, _mm256_loadu_ps(q->ox)), _mm256_mul_ps(ny, _mm256_loadu_ps(q->oy))),
                              _mm256_mul_ps(nz, _mm256_loadu_ps(q->oz)));
    __m256 tt = _mm256_div_ps(_mm256_sub_ps(_mm256_set1_ps(pl->d), no), den);
    *t = tt;
    /* den == 0 misses; then tmin < tt < tmax (a NaN fails both) */
    return _mm256_and_ps(_mm256_cmp_ps(den, _mm256_setzero_ps(), _CMP_NEQ_UQ),
                         _mm256_and_ps(_mm256_cmp_ps(tt, tmin, _CMP_GT_OQ), _mm256_cmp_ps(tt, tmax, _CMP_LT_OQ)));
}

/* Pushes the children in cmask with their lanes (byte i of lanes8) and
 * least entry distances near[i], the nearest last (popped first). */
static inline int push_sorted(const bvh8_node *nd, int cmask, uint64_t lanes8, const float near[8], packet_entry *stack,
                              int sp)
{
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
        __m256 tmax = _mm256_load_ps(p->tmax);
        /* the children some lane may reach (interval test with the lanes' greatest tmax), then each of
         * those for the lanes at once, each lane with its own ray and tmax: bvh8_hit_children's bits */
        int cand = nd->valid;
        if (p->q.interval) cand = interval_children(nd, p->q.olo, p->q.ohi, p->q.ilo, p->q.ihi, p->q.tmin_lo,
                                                  _mm256_set1_ps(avx8_hmax(_mm256_blendv_ps(_mm256_set1_ps(-INFINITY), tmax,
                                                                                        avx8_lanes(lanes)))));
        __m256 lv = avx8_lanes(lanes);
        uint64_t c8 = 0; /* byte i: the lanes that hit child i */
        int cmask = 0;
        float nmin[8];
        while (cand) {
            int i = __builtin_ctz((unsigned)cand);
            cand &= cand - 1;
            __m256 near;
            __m256 hv = _mm256_and_ps(lanes_hit_box(nd, i, p->q.ox, p->q.oy, p->q.oz, p->q.ix, p->q.iy, p->q.iz, p->q.tmin, tmax, &near), lv);
            unsigned m = (unsigned)_mm256_movemask_ps(hv);
            if (!m) continue;
            c8 |= (uint64_t)m << (8 * i);
            cmask |= 1 << i;
            nmin[i] = avx8_hmin(_mm256_blendv_ps(inf, near, hv));
        }
        if (cmask && !(cmask & (cmask - 1))) {
            int i = __builtin_ctz((unsigned)cmask);
            unsigned ln = (unsigned)(c8 >> (8 * i)) & 0xffu;
            if (nd->count[i] == 0) { /* one inner child: walked into at once */
                node = nd->child[i];
                lanes = ln;
                continue;
            }
            stack[sp++] = (packet_entry){nd->child[i], nd->count[i], (uint8_t)ln, nmin[i]};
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

/* The listed leaves for the packet's live lanes, each lane where its own
 * slab test of the leaf's box passes at its current tmax. */
static void list_leaves(const rtrt_scene *s, packet *p, const scene_leaf_list *list, unsigned live)
{
    const bvh8_node *nodes = s->tree8.nodes;
    const __m256 ninf = _mm256_set1_ps(-INFINITY);
    for (int g = 0; g < list->n; g += 8) {
        /* the eight leaves' interval test at the lanes' greatest tmax now (tmax only falls) */
        unsigned cand = p->q.interval && list->n > LIST_INTERVAL_MIN ? interval_listed(list, g, p->q.olo, p->q.ohi, p->q.ilo, p->q.ihi, p->q.tmin_lo,
                                                      _mm256_set1_ps(avx8_hmax(_mm256_blendv_ps(ninf, _mm256_load_ps(p->tmax),
                                                                                                avx8_lanes(live)))))
                                    : (list->n - g >= 8 ? 0xffu : (1u << (list->n - g)) - 1u);
        for (; cand; cand &= cand - 1) {
            int k = g + __builtin_ctz(cand);
            __m256 near;
            unsigned m = (unsigned)_mm256_movemask_ps(lanes_hit_listed(list, k, p->q.ox, p->q.oy, p->q.oz, p->q.ix, p->q.iy, p->q.iz,
                                                                       p->q.tmin, _mm256_load_ps(p->tmax), &near)) &
                         live;
            if (!m) continue;
            const bvh8_node *nd = &nodes[list->node[k]];
            int i = list->slot[k];
            packet_entry e = {nd->child[i], nd->count[i], (uint8_t)m, 0.0f};
            leaf(s, p, &e, m);
        }
    }
}

static unsigned intersect_packet(trace_ctx *tc, ray r[SCENE_PACKET_W], const ray8_soa *soa, hit h[SCENE_PACKET_W],
                                 unsigned active, const scene_leaf_list *list)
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
    /* soa's tmax is the rays' (its maker's vectors), so the lanes' first intervals come as one vector */
    __m256 tmax_soa = soa ? _mm256_loadu_ps(soa->tmax) : _mm256_setzero_ps();
    if (soa)
        _mm256_storeu_ps(tmax0, tmax_soa);
    else
        for (unsigned todo = active; todo; todo &= todo - 1) tmax0[__builtin_ctz(todo)] = r[__builtin_ctz(todo)].tmax;
    if (soa && s->planes_count) {
        /* the planes for the eight at once, in order, each against the interval the ones before left */
        __m256 tmin = _mm256_loadu_ps(soa->tmin), tmax = tmax_soa, tt;
        float ts[8];
        for (uint32_t i = 0; i < s->planes_count; i++) {
            __m256 hv = planes8_hit(&s->planes[i], soa, tmin, tmax, &tt);
            unsigned m = (unsigned)_mm256_movemask_ps(hv) & active;
            if (!m) continue;
            tmax = _mm256_blendv_ps(tmax, tt, hv);
            tmax_soa = _mm256_blendv_ps(tmax_soa, tt, avx8_lanes(m)); /* r[l].tmax below, as a vector */
            _mm256_storeu_ps(ts, tt);
            for (; m; m &= m - 1) { /* record_hit of plane_hit's prim_hit: t, and u, v, part 0 */
                int l = __builtin_ctz(m);
                h[l].t = ts[l], h[l].u = 0.0f, h[l].v = 0.0f, h[l].prim = PRIM_REF(PRIM_PLANE, i), h[l].sub = 0;
                r[l].tmax = ts[l];
                p.found |= 1u << l;
            }
        }
    }
    if (soa) { /* ray_box of the root for the eight at once (its operations lane by lane), at the tmax the planes left */
        __m256 m = avx8_lanes(active);
        __m256 tmax = _mm256_blendv_ps(_mm256_set1_ps(-INFINITY), tmax_soa, m); /* the active lanes' r[l].tmax */
        _mm256_store_ps(p.tmax, tmax);
        __m256 tx0 = _mm256_mul_ps(_mm256_sub_ps(_mm256_set1_ps(t->lo[0]), _mm256_loadu_ps(soa->ox)), _mm256_loadu_ps(soa->ix));
        __m256 tx1 = _mm256_mul_ps(_mm256_sub_ps(_mm256_set1_ps(t->hi[0]), _mm256_loadu_ps(soa->ox)), _mm256_loadu_ps(soa->ix));
        __m256 ty0 = _mm256_mul_ps(_mm256_sub_ps(_mm256_set1_ps(t->lo[1]), _mm256_loadu_ps(soa->oy)), _mm256_loadu_ps(soa->iy));
        __m256 ty1 = _mm256_mul_ps(_mm256_sub_ps(_mm256_set1_ps(t->hi[1]), _mm256_loadu_ps(soa->oy)), _mm256_loadu_ps(soa->iy));
        __m256 tz0 = _mm256_mul_ps(_mm256_sub_ps(_mm256_set1_ps(t->lo[2]), _mm256_loadu_ps(soa->oz)), _mm256_loadu_ps(soa->iz));
        __m256 tz1 = _mm256_mul_ps(_mm256_sub_ps(_mm256_set1_ps(t->hi[2]), _mm256_loadu_ps(soa->oz)), _mm256_loadu_ps(soa->iz));
        __m256 nr = _mm256_max_ps(_mm256_max_ps(_mm256_min_ps(tx0, tx1), _mm256_min_ps(ty0, ty1)),
                                  _mm256_max_ps(_mm256_min_ps(tz0, tz1), _mm256_loadu_ps(soa->tmin)));
        __m256 fr = _mm256_min_ps(_mm256_min_ps(_mm256_max_ps(tx0, tx1), _mm256_max_ps(ty0, ty1)),
                                  _mm256_min_ps(_mm256_max_ps(tz0, tz1), tmax));
        fr = _mm256_mul_ps(fr, _mm256_set1_ps(PACKET_WIDEN));
        live = (unsigned)_mm256_movemask_ps(_mm256_and_ps(_mm256_cmp_ps(nr, fr, _CMP_LE_OQ), m));
    } else {
        for (int l = 0; l < SCENE_PACKET_W; l++) {
            p.tmax[l] = -INFINITY;
            if (!(active & (1u << l))) continue;
            if (unbounded_closest(s, &r[l], &h[l])) p.found |= 1u << l;
            p.tmax[l] = r[l].tmax;
            float t0, t1;
            if (!ray_box(&r[l], t->lo, t->hi, &t0, &t1)) continue;
            live |= 1u << l;
        }
    }
    if (live) {
        rays_setup(&p.q, r, soa, live);
        if (list)
            list_leaves(s, &p, list, live);
        else
            walk(s, &p, live);
    }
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

unsigned scene_intersect_packet(trace_ctx *tc, ray r[SCENE_PACKET_W], const ray8_soa *soa, hit h[SCENE_PACKET_W],
                                unsigned active)
{
    return intersect_packet(tc, r, soa, h, active, NULL);
}

unsigned scene_intersect_list(trace_ctx *tc, const scene_leaf_list *list, ray r[SCENE_PACKET_W], const ray8_soa *soa,
                              hit h[SCENE_PACKET_W], unsigned active)
{
    return intersect_packet(tc, r, soa, h, active, list);
}

void scene_bounds_of(const ray8_soa *soa, const unsigned *lanes, int n, scene_ray_bounds *b)
{
    const __m256 pinf = _mm256_set1_ps(INFINITY), ninf = _mm256_set1_ps(-INFINITY), z = _mm256_setzero_ps();
    __m256 lo[7], hi[7];
    for (int k = 0; k < 7; k++) lo[k] = pinf, hi[k] = ninf;
    int ok = 1, any = 0;
    for (int p = 0; p < n; p++) {
        if (!lanes[p]) continue;
        const ray8_soa *q = &soa[p];
        __m256 m = avx8_lanes(lanes[p]);
        const float *f[7] = {q->ox, q->oy, q->oz, q->ix, q->iy, q->iz, q->tmax};
        __m256 fin = m;
        for (int k = 0; k < 7; k++) {
            __m256 v = _mm256_loadu_ps(f[k]);
            /* tmax may be infinite (primary rays), not NaN */
            fin = _mm256_and_ps(fin, k < 6 ? avx8_finite(v) : _mm256_cmp_ps(v, v, _CMP_ORD_Q));
            lo[k] = _mm256_min_ps(lo[k], _mm256_blendv_ps(pinf, v, m));
            hi[k] = _mm256_max_ps(hi[k], _mm256_blendv_ps(ninf, v, m));
        }
        fin = _mm256_and_ps(fin, _mm256_cmp_ps(_mm256_loadu_ps(q->tmin), z, _CMP_EQ_OQ)); /* tmin_lo 0 bounds it */
        if (((unsigned)_mm256_movemask_ps(fin) & lanes[p]) != lanes[p]) ok = 0;
        any = 1;
    }
    b->ok = ok && any;
    for (int k = 0; k < 3; k++) {
        b->olo[k] = avx8_hmin(lo[k]), b->ohi[k] = avx8_hmax(hi[k]);
        b->ilo[k] = avx8_hmin(lo[3 + k]), b->ihi[k] = avx8_hmax(hi[3 + k]);
        if (!(b->ilo[k] > 0.0f || b->ihi[k] < 0.0f)) b->ok = 0; /* one sign an axis */
    }
    b->tmin_lo = 0.0f, b->tmax_hi = avx8_hmax(hi[6]);
}

/* Whether the leaf in slot i of nd blocks r; the blocker's ref + 1 into *by. */
static inline int shadow_leaf(trace_ctx *tc, const bvh8_node *nd, int i, const ray *r, uint32_t *by)
{
    const rtrt_scene *s = tc->scene;
    uint32_t count = nd->count[i];
    if (count & BVH8_PACKED) return pack8_occluded(s, nd->child[i], count & ~BVH8_PACKED, r, by);
    for (uint32_t k = 0; k < count; k++) {
        uint32_t ref = s->leaf_refs[nd->child[i] + k];
        if (prim_occludes(tc, ref, r)) {
            *by = ref + 1; /* no volumes here (scene_packet_ok) */
            return 1;
        }
    }
    return 0;
}

/* The steps of scene_occluded before its walk, lane by lane: the planes,
 * the memo (where memo is not 0), the root box (where root_box). Returns
 * the lanes still to walk; the blocked into *blocked. The memo is tried on
 * the lanes in order until it fails one: where it blocks a packet's rays
 * it blocks them all (the room's walls), and where it misses the first it
 * mostly misses the rest (the Tachyon tetrahedron: 4 % of its tests
 * blocked, each a scalar triangle test), which the walk then decides. */
static inline unsigned shadow_start(trace_ctx *tc, const ray r[SCENE_PACKET_W], const ray8_soa *soa, unsigned active,
                                    uint32_t memo, int root_box, unsigned *blocked)
{
    const rtrt_scene *s = tc->scene;
    const bvh8 *t = &s->tree8;
    unsigned live = 0;
    tc->rays += (uint64_t)__builtin_popcount(active);
    if (soa) { /* the planes for the eight at once */
        __m256 tmin = _mm256_loadu_ps(soa->tmin), tmax = _mm256_loadu_ps(soa->tmax), tt;
        for (uint32_t i = 0; i < s->planes_count; i++)
            *blocked |= (unsigned)_mm256_movemask_ps(planes8_hit(&s->planes[i], soa, tmin, tmax, &tt)) & active;
        active &= ~*blocked;
    }
    for (unsigned todo = active; todo; todo &= todo - 1) {
        int l = __builtin_ctz(todo);
        float t0, t1;
        if (!soa && unbounded_occluded(s, &r[l])) {
            *blocked |= 1u << l;
            continue;
        }
        if (memo && prim_occludes(tc, memo - 1, &r[l])) {
            *blocked |= 1u << l;
            continue;
        }
        memo = 0;
        if (!root_box || ray_box(&r[l], t->lo, t->hi, &t0, &t1))
            live |= 1u << l;
    }
    return live;
}

/* The lanes of m (live ones) tested against the leaf in slot i of nd; a
 * blocked lane leaves *live, its blocker is tried on the other live lanes
 * in order until it fails one (neighbours are likely behind the same one;
 * as with the memo, the first miss predicts the rest) and becomes *memo. */
static inline void shadow_leaf_lanes(trace_ctx *tc, const bvh8_node *nd, int i, const ray r[SCENE_PACKET_W], unsigned m,
                                     unsigned *live, unsigned *blocked, uint32_t *memo)
{
    for (; m; m &= m - 1) {
        int l = __builtin_ctz(m);
        uint32_t by = 0;
        if (!((*live >> l) & 1u) || !shadow_leaf(tc, nd, i, &r[l], &by)) continue;
        *blocked |= 1u << l;
        *live &= ~(1u << l);
        *memo = by;
        for (unsigned o = *live; o; o &= o - 1) {
            int k = __builtin_ctz(o);
            if (!prim_occludes(tc, by - 1, &r[k])) break;
            *blocked |= 1u << k, *live &= ~(1u << k);
        }
    }
}

/* Orders the list's leaves by the distance of their boxes from o, the
 * nearest first. Rays from one point (a pinhole's) then meet the leaf of
 * their nearest hit early, and the slab test at the tmax it leaves drops
 * the leaves behind it. Any order gives the same hits (scene_packet.h). */
static void leaf_list_sort(const bvh8 *t, const float o[3], scene_leaf_list *l)
{
    float key[SCENE_LIST_LEAVES];
    for (int k = 0; k < l->n; k++) {
        const bvh8_node *nd = &t->nodes[l->node[k]];
        int i = l->slot[k];
        const float lo[3] = {nd->lo_x[i], nd->lo_y[i], nd->lo_z[i]}, hi[3] = {nd->hi_x[i], nd->hi_y[i], nd->hi_z[i]};
        float d2 = 0.0f;
        for (int a = 0; a < 3; a++) {
            float d = o[a] < lo[a] ? lo[a] - o[a] : o[a] > hi[a] ? o[a] - hi[a] : 0.0f;
            d2 += d * d;
        }
        uint32_t node = l->node[k];
        uint8_t slot = l->slot[k];
        int j = k;
        for (; j > 0 && key[j - 1] > d2; j--) key[j] = key[j - 1], l->node[j] = l->node[j - 1], l->slot[j] = l->slot[j - 1];
        key[j] = d2, l->node[j] = node, l->slot[j] = slot;
    }
}

void scene_leaf_list_build(const trace_ctx *tc, const scene_ray_bounds *b, scene_leaf_list *out)
{
    const bvh8 *t = &tc->scene->tree8;
    out->n = -1;
    if (!b->ok) return;
    __m256 olo[3], ohi[3], ilo[3], ihi[3];
    for (int a = 0; a < 3; a++) {
        olo[a] = _mm256_set1_ps(b->olo[a]), ohi[a] = _mm256_set1_ps(b->ohi[a]);
        ilo[a] = _mm256_set1_ps(b->ilo[a]), ihi[a] = _mm256_set1_ps(b->ihi[a]);
    }
    __m256 tlo = _mm256_set1_ps(b->tmin_lo), thi = _mm256_set1_ps(b->tmax_hi);
    uint32_t stack[BVH8_STACK];
    int sp = 0, n = 0;
    stack[sp++] = 0;
    while (sp) {
        const bvh8_node *nd = &t->nodes[stack[--sp]];
        for (int cand = interval_children(nd, olo, ohi, ilo, ihi, tlo, thi); cand; cand &= cand - 1) {
            int i = __builtin_ctz((unsigned)cand);
            if (nd->count[i] == 0) {
                stack[sp++] = nd->child[i];
            } else {
                if (n == SCENE_LIST_LEAVES) return;
                out->node[n] = (uint32_t)(nd - t->nodes), out->slot[n++] = (uint8_t)i;
            }
        }
    }
    out->n = n;
    if (b->olo[0] == b->ohi[0] && b->olo[1] == b->ohi[1] && b->olo[2] == b->ohi[2]) leaf_list_sort(t, b->olo, out);
    for (int k = 0; k < n; k++) {
        const bvh8_node *nd = &t->nodes[out->node[k]];
        int i = out->slot[k];
        out->box[0][k] = nd->lo_x[i], out->box[1][k] = nd->lo_y[i], out->box[2][k] = nd->lo_z[i];
        out->box[3][k] = nd->hi_x[i], out->box[4][k] = nd->hi_y[i], out->box[5][k] = nd->hi_z[i];
    }
}

unsigned scene_occluded_list(trace_ctx *tc, const scene_leaf_list *list, const ray r[SCENE_PACKET_W],
                             const ray8_soa *soa, unsigned active, uint32_t *blocker)
{
    uint32_t memo = blocker ? *blocker : 0;
    /* most tiles' lists are empty or short (the room: 61 % empty, 25 % of 1-4
     * leaves): there the memo's test and the root box cost more than the
     * leaves' own box tests, which decide alone (any blocking primitive lies
     * in a listed leaf whose box the lane's test passes) */
    if (!list->n) {
        tc->rays += (uint64_t)__builtin_popcount(active);
        unsigned blocked = 0;
        __m256 tmin = _mm256_loadu_ps(soa->tmin), tmax = _mm256_loadu_ps(soa->tmax), tt;
        for (uint32_t i = 0; i < tc->scene->planes_count; i++)
            blocked |= (unsigned)_mm256_movemask_ps(planes8_hit(&tc->scene->planes[i], soa, tmin, tmax, &tt));
        return blocked & active;
    }
    unsigned blocked = 0, live = shadow_start(tc, r, soa, active, list->n > 4 ? memo : 0, 0, &blocked);
    if (!live) return blocked;
    const bvh8_node *nodes = tc->scene->tree8.nodes;
    __m256 ox = _mm256_loadu_ps(soa->ox), oy = _mm256_loadu_ps(soa->oy), oz = _mm256_loadu_ps(soa->oz);
    __m256 ix = _mm256_loadu_ps(soa->ix), iy = _mm256_loadu_ps(soa->iy), iz = _mm256_loadu_ps(soa->iz);
    __m256 tmin = _mm256_loadu_ps(soa->tmin), tmax = _mm256_loadu_ps(soa->tmax);
    /* the live rays' bounds: within the tile's, which the list's build found finite, of one sign an
     * axis and starting at 0 (scene_bounds_of), so the interval test holds for them */
    __m256 olo[3], ohi[3], ilo[3], ihi[3];
    {
        const __m256 lv = avx8_lanes(live), pinf = _mm256_set1_ps(INFINITY), ninf = _mm256_set1_ps(-INFINITY);
        const __m256 v[6] = {ox, oy, oz, ix, iy, iz};
        for (int a = 0; a < 3; a++) {
            olo[a] = _mm256_set1_ps(avx8_hmin(_mm256_blendv_ps(pinf, v[a], lv)));
            ohi[a] = _mm256_set1_ps(avx8_hmax(_mm256_blendv_ps(ninf, v[a], lv)));
            ilo[a] = _mm256_set1_ps(avx8_hmin(_mm256_blendv_ps(pinf, v[3 + a], lv)));
            ihi[a] = _mm256_set1_ps(avx8_hmax(_mm256_blendv_ps(ninf, v[3 + a], lv)));
        }
    }
    const __m256 tmin_lo = _mm256_setzero_ps(),
                 tmax_hi = _mm256_set1_ps(avx8_hmax(_mm256_blendv_ps(_mm256_set1_ps(-INFINITY), tmax, avx8_lanes(live))));
    for (int g = 0; g < list->n && live; g += 8) {
        unsigned cand = list->n > SHADOW_INTERVAL_MIN ? interval_listed(list, g, olo, ohi, ilo, ihi, tmin_lo, tmax_hi)
                                                    : (1u << list->n) - 1u;
        for (; cand && live; cand &= cand - 1) {
            int k = g + __builtin_ctz(cand);
            __m256 near;
            unsigned m = (unsigned)_mm256_movemask_ps(lanes_hit_listed(list, k, ox, oy, oz, ix, iy, iz, tmin, tmax, &near)) &
                         live;
            if (m) shadow_leaf_lanes(tc, &nodes[list->node[k]], list->slot[k], r, m, &live, &blocked, &memo);
        }
    }
    if (blocker && memo) *blocker = memo;
    return blocked;
}

/* Shadow packets: an any-hit answer is whether some primitive blocks the
 * ray, whatever the order the walk tests them in, so each lane's answer is
 * scene_occluded's. */
unsigned scene_occluded_packet(trace_ctx *tc, const ray r[SCENE_PACKET_W], const ray8_soa *soa, unsigned active,
                               uint32_t *blocker)
{
    const bvh8 *t = &tc->scene->tree8;
    uint32_t memo = blocker ? *blocker : 0;
    unsigned blocked = 0, live = shadow_start(tc, r, soa, active, memo, 1, &blocked);
    if (!live) return blocked;
    rays_soa q;
    rays_setup(&q, r, soa, live);
    uint32_t stack[BVH8_STACK];
    uint8_t stack_lanes[BVH8_STACK];
    int sp = 0;
    stack[sp] = 0, stack_lanes[sp++] = (uint8_t)live;
    while (sp && live) {
        --sp;
        unsigned ln = stack_lanes[sp] & live;
        if (!ln) continue;
        const bvh8_node *nd = &t->nodes[stack[sp]];
        int cand = q.interval ? interval_children(nd, q.olo, q.ohi, q.ilo, q.ihi, q.tmin_lo, q.tmax_hi) : nd->valid;
        /* the leaves first, then the inner children (a blocker found sooner ends more walks) */
        int inner = 0;
        unsigned inner_lanes[8];
        while (cand && ln) {
            int i = __builtin_ctz((unsigned)cand);
            cand &= cand - 1;
            __m256 near;
            unsigned m = (unsigned)_mm256_movemask_ps(
                             lanes_hit_box(nd, i, q.ox, q.oy, q.oz, q.ix, q.iy, q.iz, q.tmin, q.tmax, &near)) &
                         ln;
            if (!m) continue;
            if (nd->count[i] == 0) {
                inner |= 1 << i;
                inner_lanes[i] = m;
                continue;
            }
            shadow_leaf_lanes(tc, nd, i, r, m, &live, &blocked, &memo);
            ln &= live;
        }
        for (; inner; inner &= inner - 1) {
            int i = __builtin_ctz((unsigned)inner);
            unsigned m = inner_lanes[i] & live;
            if (m) stack[sp] = nd->child[i], stack_lanes[sp++] = (uint8_t)m;
        }
    }
    if (blocker && memo) *blocker = memo;
    return blocked;
}

#else /* no AVX2 compiler: scene_packet_ok never holds (wide8 is never set) */

unsigned scene_intersect_packet(trace_ctx *tc, ray r[SCENE_PACKET_W], const ray8_soa *soa, hit h[SCENE_PACKET_W],
                                unsigned active)
{
    (void)soa;
    unsigned found = 0;
    for (int l = 0; l < SCENE_PACKET_W; l++)
        if ((active & (1u << l)) && scene_intersect(tc, &r[l], &h[l])) found |= 1u << l;
    return found;
}

unsigned scene_occluded_packet(trace_ctx *tc, const ray r[SCENE_PACKET_W], const ray8_soa *soa, unsigned active,
                               uint32_t *blocker)
{
    (void)soa;
    unsigned blocked = 0;
    for (int l = 0; l < SCENE_PACKET_W; l++)
        if ((active & (1u << l)) && scene_occluded(tc, &r[l], blocker)) blocked |= 1u << l;
    return blocked;
}

void scene_leaf_list_build(const trace_ctx *tc, const scene_ray_bounds *b, scene_leaf_list *out)
{
    (void)tc, (void)b;
    out->n = -1;
}

unsigned scene_intersect_list(trace_ctx *tc, const scene_leaf_list *list, ray r[SCENE_PACKET_W], const ray8_soa *soa,
                              hit h[SCENE_PACKET_W], unsigned active)
{
    (void)list;
    return scene_intersect_packet(tc, r, soa, h, active);
}

void scene_bounds_of(const ray8_soa *soa, const unsigned *lanes, int n, scene_ray_bounds *b)
{
    (void)soa, (void)lanes, (void)n;
    b->ok = 0;
}

unsigned scene_occluded_list(trace_ctx *tc, const scene_leaf_list *list, const ray r[SCENE_PACKET_W],
                             const ray8_soa *soa, unsigned active, uint32_t *blocker)
{
    (void)list;
    return scene_occluded_packet(tc, r, soa, active, blocker);
}

#endif
