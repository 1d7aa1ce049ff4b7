/* test_bvh.c — BVH closest and any hit equal brute force over every
 * primitive, on random rays against random triangles and spheres; the
 * parallel build equals the serial one; the 8-wide AVX2 and the 4-wide SSE
 * traversals give the same hits; packets of eight rays give each ray's
 * single-ray hit bit for bit; a shadow ray's blocker memo changes no answer. */
#include <stdlib.h>
#include <string.h>

#include "../src/core/cpu.h"
#include "../src/render/camera_rays8.h"
#include "../src/scene/scene.h"
#include "../src/scene/scene_packet.h"
#include "../src/scene/scene_trace.h"
#include "../src/scene/scene_warm.h"
#include "check.h"

static rtrt_vec3 rv(unsigned *s, float lo, float hi)
{
    return (rtrt_vec3){lo + (hi - lo) * (float)test_rand(s), lo + (hi - lo) * (float)test_rand(s),
                       lo + (hi - lo) * (float)test_rand(s)};
}

static rtrt_scene *random_scene(rtrt_context *ctx, int tris, int spheres, unsigned seed, int degenerate)
{
    rtrt_scene *s;
    rtrt_scene_create(ctx, &s);
    uint32_t m;
    rtrt_material mat = {RTRT_MATERIAL_DIFFUSE, {0.5f, 0.5f, 0.5f}, {0, 0, 0}, 0};
    rtrt_scene_add_material(s, &mat, &m);
    float *pos = malloc(sizeof(float) * 9 * (size_t)tris);
    uint32_t *idx = malloc(sizeof(uint32_t) * 3 * (size_t)tris);
    for (int t = 0; t < tris; t++) {
        rtrt_vec3 c = degenerate ? (rtrt_vec3){0.1f, 0.2f, 0.3f} : rv(&seed, -10, 10);
        for (int k = 0; k < 3; k++) {
            rtrt_vec3 o = rv(&seed, -0.8f, 0.8f);
            pos[9 * t + 3 * k] = c.x + o.x;
            pos[9 * t + 3 * k + 1] = c.y + o.y;
            pos[9 * t + 3 * k + 2] = c.z + o.z;
            idx[3 * t + k] = (uint32_t)(3 * t + k);
        }
    }
    if (tris) rtrt_scene_add_mesh(s, pos, NULL, NULL, 3 * (size_t)tris, idx, (size_t)tris, m);
    for (int i = 0; i < spheres; i++)
        rtrt_scene_add_sphere(s, rv(&seed, -10, 10), 0.1f + (float)test_rand(&seed), m);
    free(pos);
    free(idx);
    return s;
}

/* Brute force over the scene's primitive arrays with the same tests. */
static int brute_closest(const rtrt_scene *s, ray *r, hit *h)
{
    int found = 0;
    for (uint32_t i = 0; i < s->triangles_count; i++) {
        float t, u, v;
        if (triangle_intersect(&s->triangles[i], r, &t, &u, &v)) {
            r->tmax = t;
            h->t = t;
            h->prim = PRIM_REF(PRIM_TRIANGLE, i);
            found = 1;
        }
    }
    for (uint32_t i = 0; i < s->spheres_count; i++) {
        float t;
        if (sphere_intersect(&s->spheres[i], r, &t)) {
            r->tmax = t;
            h->t = t;
            h->prim = PRIM_REF(PRIM_SPHERE, i);
            found = 1;
        }
    }
    /* the other shapes in the tree (quads, boxes, discs, cylinders: the room's) through their own tests */
#define BRUTE_OTHER_(KIND, name, plural, shading, params)                                         \
    for (uint32_t i = 0; PRIM_##KIND != PRIM_TRIANGLE && PRIM_##KIND != PRIM_SPHERE && KIND##_IN_BVH && \
                         i < s->plural##_count;                                                     \
         i++) {                                                                                     \
        prim_hit ph = {0};                                                                          \
        if (name##_hit(&s->plural[i], r, &ph)) {                                                    \
            r->tmax = ph.t;                                                                         \
            h->t = ph.t;                                                                            \
            h->prim = PRIM_REF(PRIM_##KIND, i);                                                     \
            found = 1;                                                                              \
        }                                                                                           \
    }
    RTRT_SHAPE_LIST(BRUTE_OTHER_, RTRT_SHAPE_NO_PARAMS_)
#undef BRUTE_OTHER_
    for (uint32_t i = 0; i < s->planes_count; i++) { /* beside the tree: the test of packets with a plane */
        float t;
        if (plane_intersect(&s->planes[i], r, &t)) {
            r->tmax = t;
            h->t = t;
            h->prim = PRIM_REF(PRIM_PLANE, i);
            found = 1;
        }
    }
    return found;
}

static void compare(rtrt_scene *s, int rays, unsigned seed, const char *what)
{
    trace_ctx tc = {s, NULL, 0};
    int mismatches = 0, any_mismatch = 0, hits = 0;
    for (int i = 0; i < rays; i++) {
        rtrt_vec3 o = rv(&seed, -14, 14), target = rv(&seed, -8, 8);
        vec3 d = v3_norm(v3(target.x - o.x, target.y - o.y, target.z - o.z));
        float tmax = i % 4 == 0 ? 5.0f + 20.0f * (float)test_rand(&seed) : INFINITY;
        ray a = ray_make(v3(o.x, o.y, o.z), d, 0.0f, tmax), b = a, c = a;
        hit ha, hb;
        int fa = scene_intersect(&tc, &a, &ha), fb = brute_closest(s, &b, &hb);
        hits += fb;
        if (fa != fb || (fa && (ha.t != hb.t || ha.prim != hb.prim))) mismatches++;
        if (scene_occluded(&tc, &c, NULL) != fb) any_mismatch++;
    }
    CHECK(mismatches == 0, "%s: %d of %d closest hits differ from brute force", what, mismatches, rays);
    CHECK(any_mismatch == 0, "%s: %d of %d any-hit answers differ", what, any_mismatch, rays);
    CHECK(hits > rays / 10, "%s: only %d of %d rays hit anything: the test would prove little", what, hits, rays);
}

static void test_random(void)
{
    rtrt_context *ctx;
    rtrt_context_create(&(rtrt_context_desc){2, 0}, &ctx);
    rtrt_scene *s = random_scene(ctx, 3000, 400, 7u, 0);
    CHECK(rtrt_scene_commit(s) == RTRT_OK, "commit");
    CHECK(s->tree.depth < BVH_STACK, "depth %d", s->tree.depth);
    compare(s, 12000, 99u, "3000 triangles + 400 spheres");
    rtrt_scene_destroy(s);
    rtrt_context_destroy(ctx);
}

/* 500 triangles whose bounding boxes are all centred exactly on the origin
 * (each spans [-a, a] on every axis through three corners of that box):
 * every centroid coincides, so no SAH split can separate them and the
 * builder must fall back to halving. */
static rtrt_scene *coincident_scene(rtrt_context *ctx, int tris, unsigned seed)
{
    rtrt_scene *s;
    rtrt_scene_create(ctx, &s);
    uint32_t m;
    rtrt_material mat = {RTRT_MATERIAL_DIFFUSE, {0.5f, 0.5f, 0.5f}, {0, 0, 0}, 0};
    rtrt_scene_add_material(s, &mat, &m);
    float *pos = malloc(sizeof(float) * 9 * (size_t)tris);
    uint32_t *idx = malloc(sizeof(uint32_t) * 3 * (size_t)tris);
    /* corner signs: each triple has a -1 and a +1 on every axis */
    static const int corners[4][3][3] = {{{-1, -1, -1}, {1, 1, -1}, {1, -1, 1}},
                                         {{-1, -1, 1}, {1, 1, 1}, {-1, 1, -1}},
                                         {{1, -1, -1}, {-1, 1, 1}, {-1, -1, 1}},
                                         {{-1, 1, -1}, {1, -1, 1}, {1, 1, -1}}};
    for (int t = 0; t < tris; t++) {
        rtrt_vec3 a = rv(&seed, 0.2f, 1.5f);
        const int(*c)[3] = corners[t % 4];
        for (int k = 0; k < 3; k++) {
            pos[9 * t + 3 * k] = (float)c[k][0] * a.x;
            pos[9 * t + 3 * k + 1] = (float)c[k][1] * a.y;
            pos[9 * t + 3 * k + 2] = (float)c[k][2] * a.z;
            idx[3 * t + k] = (uint32_t)(3 * t + k);
        }
    }
    rtrt_scene_add_mesh(s, pos, NULL, NULL, 3 * (size_t)tris, idx, (size_t)tris, m);
    free(pos);
    free(idx);
    return s;
}

static void test_degenerate(void)
{
    enum { N = 500, RAYS = 4000 };
    rtrt_context *ctx;
    rtrt_context_create(&(rtrt_context_desc){2, 0}, &ctx);
    rtrt_scene *s = coincident_scene(ctx, N, 3u);
    CHECK(rtrt_scene_commit(s) == RTRT_OK, "commit");
    CHECK(s->triangles_count == N && s->tree.prim_count == N, "%u triangles, %u in the tree", s->triangles_count,
          s->tree.prim_count);
    /* the tree itself: every triangle in exactly one small leaf whose box holds it */
    int seen[N] = {0}, big_leaves = 0, outside = 0;
    for (uint32_t i = 0; i < s->tree.node_count; i++) {
        const bvh_node *nd = &s->tree.nodes[i];
        if (nd->count == 0) continue;
        big_leaves += nd->count > BVH_MAX_LEAF;
        for (uint32_t k = 0; k < nd->count && nd->offset + k < s->tree.prim_count; k++) {
            uint32_t ref = s->leaf_refs[nd->offset + k];
            if (PRIM_TYPE(ref) != PRIM_TRIANGLE || PRIM_INDEX(ref) >= N) continue;
            seen[PRIM_INDEX(ref)]++;
            aabb b = triangle_bounds(&s->triangles[PRIM_INDEX(ref)]);
            outside += b.lo.x < nd->lo[0] || b.lo.y < nd->lo[1] || b.lo.z < nd->lo[2] || b.hi.x > nd->hi[0] ||
                       b.hi.y > nd->hi[1] || b.hi.z > nd->hi[2];
        }
    }
    int not_once = 0;
    for (int i = 0; i < N; i++) not_once += seen[i] != 1;
    CHECK(not_once == 0, "%d of %d triangles not in exactly one leaf", not_once, N);
    CHECK(big_leaves == 0, "%d leaves hold more than %d triangles: halving did not happen", big_leaves, BVH_MAX_LEAF);
    CHECK(outside == 0, "%d triangles stick out of their leaf's box", outside);
    CHECK(s->tree.depth < BVH_STACK, "depth %d", s->tree.depth);
    /* every answer against brute force: rays aimed into the cluster from all
     * around (most hit), and rays passing it by (most miss) */
    trace_ctx tc = {s, NULL, 0};
    unsigned seed = 5;
    int wrong_t = 0, wrong_prim = 0, wrong_any = 0, hits = 0, misses = 0;
    for (int i = 0; i < RAYS; i++) {
        rtrt_vec3 o = rv(&seed, -5, 5), aim = rv(&seed, i % 2 ? -1.2f : -4.0f, i % 2 ? 1.2f : 4.0f);
        vec3 d = v3_norm(v3(aim.x - o.x, aim.y - o.y, aim.z - o.z));
        float tmax = i % 5 == 0 ? 2.0f + 6.0f * (float)test_rand(&seed) : INFINITY;
        ray a = ray_make(v3(o.x, o.y, o.z), d, 0.0f, tmax), b = a, c = a;
        hit ha, hb;
        int fa = scene_intersect(&tc, &a, &ha), fb = brute_closest(s, &b, &hb);
        hits += fb;
        misses += !fb;
        if (fa != fb || (fa && ha.t != hb.t)) {
            wrong_t++;
            continue;
        }
        if (fa && ha.prim != hb.prim) {
            /* coincident triangles may tie: the BVH's triangle must then be
             * hit at exactly the same distance */
            float t2, u, v;
            ray r2 = ray_make(v3(o.x, o.y, o.z), d, 0.0f, tmax);
            if (PRIM_TYPE(ha.prim) != PRIM_TRIANGLE || !triangle_intersect(&s->triangles[PRIM_INDEX(ha.prim)], &r2, &t2, &u, &v) ||
                t2 != hb.t)
                wrong_prim++;
        }
        if (scene_occluded(&tc, &c, NULL) != fb) wrong_any++;
    }
    CHECK(wrong_t == 0, "degenerate: %d of %d closest-hit distances differ from brute force", wrong_t, RAYS);
    CHECK(wrong_prim == 0, "degenerate: %d of %d rays name a triangle that is not hit there", wrong_prim, RAYS);
    CHECK(wrong_any == 0, "degenerate: %d of %d any-hit answers differ", wrong_any, RAYS);
    CHECK(hits > RAYS / 3 && misses > RAYS / 10, "only %d hits and %d misses of %d rays: the test would prove little",
          hits, misses, RAYS);
    rtrt_scene_destroy(s);
    rtrt_context_destroy(ctx);
}

static void test_parallel_build(void)
{
    /* big enough for several parallel subtrees (4096 primitives each at least) */
    rtrt_context *c1, *c4;
    rtrt_context_create(&(rtrt_context_desc){1, 0}, &c1);
    rtrt_context_create(&(rtrt_context_desc){4, 0}, &c4);
    rtrt_scene *a = random_scene(c1, 60000, 0, 11u, 0), *b = random_scene(c4, 60000, 0, 11u, 0);
    CHECK(rtrt_scene_commit(a) == RTRT_OK && rtrt_scene_commit(b) == RTRT_OK, "commit");
    double ca = bvh_sah_cost(&a->tree), cb = bvh_sah_cost(&b->tree);
    CHECK(fabs(ca - cb) < 0.05 * ca, "parallel SAH cost %.2f vs serial %.2f", cb, ca);
    compare(b, 1500, 21u, "parallel-built 60000 triangles"); /* brute force: 1500 x 60000 tests (minutes under TSan at 4000) */
    rtrt_scene_destroy(a);
    rtrt_scene_destroy(b);
    rtrt_context_destroy(c1);
    rtrt_context_destroy(c4);
}

static uint64_t fnv(uint64_t h, const void *p, size_t n)
{
    const unsigned char *b = p;
    for (size_t i = 0; i < n; i++) h = (h ^ b[i]) * 1099511628211ull;
    return h;
}

/* The build is deterministic: 1, 2 and 3 workers give the very same binary
 * tree, leaf order, wide tree and triangle packs, byte for byte, on a scene
 * large enough that the top level bins on every worker (2^17 primitives),
 * several top levels split side by side and many subtrees build in
 * parallel; the 3-worker tree's hits equal brute force. */
static void build_threads_case(int spheres)
{
    enum { TRIS = 140000 };
    rtrt_context *ctx[3];
    rtrt_scene *s[3];
    for (int k = 0; k < 3; k++) {
        rtrt_context_create(&(rtrt_context_desc){k + 1, 0}, &ctx[k]);
        s[k] = random_scene(ctx[k], TRIS, spheres, 17u, 0);
        CHECK(rtrt_scene_commit(s[k]) == RTRT_OK, "commit with %d threads", k + 1);
    }
    const rtrt_scene *a = s[0];
    CHECK(a->tree.prim_count == (uint32_t)(TRIS + spheres) && a->tree.node_count > TRIS / 8, "%u primitives, %u nodes",
          a->tree.prim_count, a->tree.node_count);
    for (int k = 1; k < 3; k++) {
        const rtrt_scene *b = s[k];
        CHECK(b->tree.node_count == a->tree.node_count && b->tree.depth == a->tree.depth,
              "%d threads: %u nodes, depth %d; 1 thread: %u, %d", k + 1, b->tree.node_count, b->tree.depth,
              a->tree.node_count, a->tree.depth);
        if (b->tree.node_count != a->tree.node_count) continue;
        CHECK(!memcmp(b->tree.nodes, a->tree.nodes, a->tree.node_count * sizeof *a->tree.nodes), "%d threads: binary nodes differ", k + 1);
        CHECK(!memcmp(b->tree.prims, a->tree.prims, a->tree.prim_count * sizeof *a->tree.prims), "%d threads: leaf order differs", k + 1);
        CHECK(!memcmp(b->leaf_refs, a->leaf_refs, a->tree.prim_count * sizeof *a->leaf_refs), "%d threads: leaf refs differ", k + 1);
        CHECK(b->wide8 == a->wide8 && b->tree8.node_count == a->tree8.node_count &&
                  b->tree4.node_count == a->tree4.node_count && b->tri8_count == a->tri8_count &&
                  b->tri4_count == a->tri4_count,
              "%d threads: wide tree sizes differ", k + 1);
        if (b->tree8.node_count == a->tree8.node_count && a->tree8.node_count)
            CHECK(!memcmp(b->tree8.nodes, a->tree8.nodes, a->tree8.node_count * sizeof *a->tree8.nodes), "%d threads: 8-wide nodes differ", k + 1);
        if (b->tree4.node_count == a->tree4.node_count && a->tree4.node_count)
            CHECK(!memcmp(b->tree4.nodes, a->tree4.nodes, a->tree4.node_count * sizeof *a->tree4.nodes), "%d threads: 4-wide nodes differ", k + 1);
        if (b->tri8_count == a->tri8_count && a->tri8_count)
            CHECK(!memcmp(b->tri8, a->tri8, a->tri8_count * sizeof *a->tri8), "%d threads: triangle8 packs differ", k + 1);
        if (b->tri4_count == a->tri4_count && a->tri4_count)
            CHECK(!memcmp(b->tri4, a->tri4, a->tri4_count * sizeof *a->tri4), "%d threads: triangle4 packs differ", k + 1);
    }
    /* the tree's fingerprint, to compare builds of different versions by hand */
    uint64_t h = fnv(1469598103934665603ull, a->tree.nodes, a->tree.node_count * sizeof *a->tree.nodes);
    h = fnv(h, a->tree.prims, a->tree.prim_count * sizeof *a->tree.prims);
    printf("build_threads: %d spheres: %u nodes, depth %d, fingerprint %016llx\n", spheres, a->tree.node_count,
           a->tree.depth, (unsigned long long)h);
    compare(s[2], 120, 23u, spheres ? "3-thread build of 140000 triangles + 300 spheres"
                                    : "3-thread build of 140000 triangles (leaves costed in blocks of 8)");
    for (int k = 0; k < 3; k++) {
        rtrt_scene_destroy(s[k]);
        rtrt_context_destroy(ctx[k]);
    }
}

/* With spheres the SAH counts primitives; triangles alone, blocks of
 * eight (bvh_build_blocked): both paths must be deterministic. */
static void test_build_threads(void)
{
    build_threads_case(300);
    build_threads_case(0);
}

static void test_empty(void)
{
    rtrt_context *ctx;
    rtrt_context_create(&(rtrt_context_desc){2, 0}, &ctx);
    rtrt_scene *s;
    rtrt_scene_create(ctx, &s);
    CHECK(rtrt_scene_commit(s) == RTRT_OK, "empty scene commits");
    trace_ctx tc = {s, NULL, 0};
    ray r = ray_make(v3(0, 0, 0), v3(0, 0, 1), 0, INFINITY);
    hit h;
    CHECK(!scene_intersect(&tc, &r, &h) && !scene_occluded(&tc, &r, NULL), "nothing to hit");
    rtrt_scene_destroy(s);
    rtrt_context_destroy(ctx);
}

/* Commits s with the 4-wide path forced (RTRT_BVH_WIDTH=4) or with the
 * path the CPU picks, and checks which one it got. */
static void commit_width(rtrt_scene *s, int force4)
{
    if (force4) setenv("RTRT_BVH_WIDTH", "4", 1);
    CHECK(rtrt_scene_commit(s) == RTRT_OK, "commit");
    unsetenv("RTRT_BVH_WIDTH");
    int want = force4 ? 4 : cpu_has_avx2() ? 8 : 4;
#ifndef RTRT_HAVE_AVX2
    want = 4;
#endif
    CHECK(rtrt_scene_bvh_width(s) == want, "bvh width %d, expected %d", rtrt_scene_bvh_width(s), want);
}

/* The same rays through both paths: closest hits with the same distance,
 * barycentrics and primitive (or, where coincident triangles tie, one hit
 * at exactly that distance: which of a tie wins depends on the visiting
 * order, and the two trees visit in different orders), the same any-hit
 * answers; each against brute force too. */
static void compare_widths(rtrt_scene *s4, rtrt_scene *s8, int rays, unsigned seed, float spread, const char *what)
{
    trace_ctx t4 = {s4, NULL, 0}, t8 = {s8, NULL, 0};
    int wrong_t = 0, wrong_uv = 0, wrong_prim = 0, ties = 0, wrong_any = 0, wrong_brute = 0, hits = 0;
    for (int i = 0; i < rays; i++) {
        rtrt_vec3 o = rv(&seed, -1.4f * spread, 1.4f * spread), aim = rv(&seed, -spread, spread);
        vec3 d = v3_norm(v3(aim.x - o.x, aim.y - o.y, aim.z - o.z));
        float tmax = i % 4 == 0 ? spread * (0.3f + 2.0f * (float)test_rand(&seed)) : INFINITY;
        ray a = ray_make(v3(o.x, o.y, o.z), d, 0.0f, tmax), b = a, c = a, oa = a, ob = a;
        hit ha, hb, hc;
        int fa = scene_intersect(&t4, &a, &ha), fb = scene_intersect(&t8, &b, &hb), fc = brute_closest(s4, &c, &hc);
        hits += fb;
        wrong_brute += fb != fc || (fb && hb.t != hc.t);
        if (scene_occluded(&t4, &oa, NULL) != fa || scene_occluded(&t8, &ob, NULL) != fb) wrong_any++;
        if (fa != fb || (fa && ha.t != hb.t)) {
            wrong_t++;
            continue;
        }
        if (!fa) continue;
        if (ha.prim == hb.prim) {
            wrong_uv += ha.u != hb.u || ha.v != hb.v;
            continue;
        }
        /* a tie: the 8-wide path's triangle must be hit at exactly that distance */
        float t2, u, v;
        ray r2 = ray_make(v3(o.x, o.y, o.z), d, 0.0f, tmax);
        if (PRIM_TYPE(hb.prim) != PRIM_TRIANGLE || !triangle_intersect(&s8->triangles[PRIM_INDEX(hb.prim)], &r2, &t2, &u, &v) ||
            t2 != ha.t)
            wrong_prim++;
        else
            ties++;
    }
    CHECK(wrong_t == 0, "%s: %d of %d rays: 8-wide and 4-wide closest distances differ", what, wrong_t, rays);
    CHECK(wrong_uv == 0, "%s: %d of %d rays: same triangle, different barycentrics", what, wrong_uv, rays);
    CHECK(wrong_prim == 0, "%s: %d of %d rays name a primitive not hit at that distance", what, wrong_prim, rays);
    CHECK(wrong_any == 0, "%s: %d of %d any-hit answers differ from the closest-hit ones", what, wrong_any, rays);
    CHECK(wrong_brute == 0, "%s: %d of %d 8-wide answers differ from brute force", what, wrong_brute, rays);
    CHECK(hits > rays / 10 && hits < rays, "%s: %d of %d rays hit: the test would prove little", what, hits, rays);
    printf("%s: %d rays, %d hits, %d ties between coincident triangles\n", what, rays, hits, ties);
}

static void test_wide(void)
{
    rtrt_context *ctx;
    rtrt_context_create(&(rtrt_context_desc){2, 0}, &ctx);
    /* triangles and spheres: leaves of packed triangles and mixed ones */
    rtrt_scene *a = random_scene(ctx, 3000, 400, 7u, 0), *b = random_scene(ctx, 3000, 400, 7u, 0);
    commit_width(a, 1);
    commit_width(b, 0);
    compare_widths(a, b, 8000, 41u, 10.0f, "3000 triangles + 400 spheres");
    rtrt_scene_destroy(a);
    rtrt_scene_destroy(b);
    /* every centroid on the origin: halved leaves, coincident triangles that tie */
    a = coincident_scene(ctx, 500, 3u), b = coincident_scene(ctx, 500, 3u);
    commit_width(a, 1);
    commit_width(b, 0);
    compare_widths(a, b, 3000, 43u, 1.5f, "500 coincident-centroid triangles");
    rtrt_scene_destroy(a);
    rtrt_scene_destroy(b);
    /* a tree that is one leaf (no inner node): coincident centroids cannot split */
    a = coincident_scene(ctx, 5, 9u), b = coincident_scene(ctx, 5, 9u);
    commit_width(a, 1);
    commit_width(b, 0);
    CHECK(b->tree.node_count == 1, "5 triangles: %u binary nodes, expected one leaf", b->tree.node_count);
    compare_widths(a, b, 4000, 45u, 1.5f, "5 triangles in one leaf");
    rtrt_scene_destroy(a);
    rtrt_scene_destroy(b);
    rtrt_context_destroy(ctx);
}

/* One packet of lanes `active` against the same rays one by one: every
 * lane's found flag, distance, barycentrics, primitive, part and final
 * tmax must be scene_intersect's exactly (ties included: a tied lane is
 * retraced alone), and the distance brute force's. Returns the hits. */
static int packet_vs_single(trace_ctx *tc, const ray base[8], unsigned active, int *wrong, int *wrong_brute,
                            int *listed)
{
    ray rp[8], rs[8];
    hit hp[8], hs[8];
    for (int l = 0; l < 8; l++) rp[l] = rs[l] = base[l];
    uint64_t before = tc->rays;
    /* the rays axis by axis as well (as the tile kernel passes them) every other packet, else gathered */
    ray8_soa soa;
    ray8_soa_fill(&soa, rp);
    int odd = (int)(tc->rays & 1);
    unsigned found = scene_intersect_packet(tc, rp, odd ? &soa : NULL, hp, active);
    CHECK(tc->rays - before == (uint64_t)__builtin_popcount(active), "a packet counts one ray a lane");
    CHECK((found & ~active) == 0, "only active lanes hit");
    /* and through the leaves listed for the packet's bounds (as a tile's primary rays go), where they are usable */
    ray rl[8];
    hit hl[8];
    for (int l = 0; l < 8; l++) rl[l] = base[l];
    scene_ray_bounds b;
    scene_bounds_of(&soa, &active, 1, &b);
    scene_leaf_list list;
    scene_leaf_list_build(tc, &b, &list);
    unsigned found_list = found;
    if (list.n >= 0) {
        (*listed)++;
        found_list = scene_intersect_list(tc, &list, rl, &soa, hl, active);
    }
    int hits = 0;
    for (int l = 0; l < 8; l++) {
        if (!(active & (1u << l))) continue;
        int fs = scene_intersect(tc, &rs[l], &hs[l]), fp = (found >> l) & 1;
        ray rb = base[l];
        hit hb;
        int fb = brute_closest(tc->scene, &rb, &hb);
        hits += fs;
        *wrong_brute += fs != fb || (fs && (hs[l].t != hb.t));
        if (fs != fp || rs[l].tmax != rp[l].tmax) {
            (*wrong)++;
            continue;
        }
        if (fs && (hs[l].t != hp[l].t || hs[l].u != hp[l].u || hs[l].v != hp[l].v || hs[l].prim != hp[l].prim ||
                   hs[l].sub != hp[l].sub))
            (*wrong)++;
        if (list.n >= 0 && ((int)((found_list >> l) & 1u) != fs || rs[l].tmax != rl[l].tmax ||
                            (fs && (hs[l].t != hl[l].t || hs[l].u != hl[l].u || hs[l].v != hl[l].v ||
                                    hs[l].prim != hl[l].prim || hs[l].sub != hl[l].sub))))
            (*wrong)++;
    }
    return hits;
}

/* Packets of every kind through scene s: coherent (one origin, directions
 * within a small cone, as a 4x2 pixel block's), incoherent (eight random
 * rays), lanes masked off, origins inside the scene (inside boxes),
 * axis-parallel and nearly axis-parallel directions (infinite and huge
 * inverse components), short intervals. */
static void packets_on(rtrt_scene *s, int packets, unsigned seed, float spread, const char *what)
{
    trace_ctx tc = {s, NULL, 0};
    int wrong = 0, wrong_brute = 0, hits = 0, lanes = 0, listed = 0;
    for (int i = 0; i < packets; i++) {
        ray r[8];
        int kind = i % 4;
        rtrt_vec3 o = rv(&seed, -1.4f * spread, 1.4f * spread);
        if (kind == 2) o = rv(&seed, -0.5f * spread, 0.5f * spread); /* inside the scene's boxes */
        rtrt_vec3 aim = rv(&seed, -spread, spread);
        vec3 c = v3_norm(v3(aim.x - o.x, aim.y - o.y, aim.z - o.z));
        for (int l = 0; l < 8; l++) {
            vec3 d;
            vec3 ol = v3(o.x, o.y, o.z);
            if (kind == 1) { /* incoherent */
                rtrt_vec3 a = rv(&seed, -spread, spread), b = rv(&seed, -1.4f * spread, 1.4f * spread);
                ol = v3(b.x, b.y, b.z);
                d = v3_norm(v3(a.x - b.x, a.y - b.y, a.z - b.z));
            } else if (kind == 3 && l < 6) { /* axis-parallel (l < 3: +x, +y, +z; else -x, ...), or nearly */
                float e = l & 1 ? 1e-7f : 0.0f;
                d = l % 3 == 0 ? v3(l < 3 ? 1.0f : -1.0f, e, 0) : l % 3 == 1 ? v3(0, l < 3 ? 1.0f : -1.0f, e) : v3(e, 0, l < 3 ? 1.0f : -1.0f);
                d = v3_norm(d);
            } else { /* coherent: a small cone around c */
                rtrt_vec3 j = rv(&seed, -0.02f, 0.02f);
                d = v3_norm(v3(c.x + j.x, c.y + j.y, c.z + j.z));
            }
            float tmax = (i + l) % 5 == 0 ? spread * (0.2f + 2.0f * (float)test_rand(&seed)) : INFINITY;
            r[l] = ray_make(ol, d, 0.0f, tmax);
        }
        /* every eighth packet with lanes masked off */
        unsigned active = i % 8 == 7 ? (unsigned)(test_rand(&seed) * 255.0) + 1u : 0xffu;
        lanes += __builtin_popcount(active);
        hits += packet_vs_single(&tc, r, active, &wrong, &wrong_brute, &listed);
    }
    CHECK(wrong == 0, "%s: %d of %d lanes: the packet's hit differs from the single ray's", what, wrong, lanes);
    CHECK(wrong_brute == 0, "%s: %d of %d single-ray answers differ from brute force", what, wrong_brute, lanes);
    CHECK(hits > lanes / 10 && hits < lanes, "%s: %d of %d lanes hit: the test would prove little", what, hits, lanes);
    CHECK(listed > 0, "%s: no packet had a leaf list: the list path would be untested", what);
    printf("%s: %d packets, %d lanes, %d hits, %d packets listed\n", what, packets, lanes, hits, listed);
}

/* Eight pinhole-camera rays at once are ray_make's bit for bit. */
static void camera_rays_exact(void)
{
    rtrt_camera cam = {{0.3f, -0.47f, 12}, {0, -0.47f, 0}, {0, 1, 0}, 40, 0};
    camera_basis cb;
    CHECK(camera_setup(&cam, 333, 127, &cb) == 0, "camera");
    unsigned seed = 5u;
    int wrong = 0;
    for (int i = 0; i < 4000; i++) {
        float px[8], py[8];
        for (int k = 0; k < 8; k++) {
            px[k] = (float)(i % 333) + (float)test_rand(&seed) * (k == 0 ? 0.0f : 1.0f);
            py[k] = (float)(i % 127) + (float)test_rand(&seed);
        }
        ray r[8];
        ray8_soa soa, want;
        camera_rays8(&cb, px, py, r, &soa);
        ray8_soa_fill(&want, r);
        wrong += memcmp(&soa, &want, sizeof soa) != 0; /* the vectors the packet walk reads: the rays' own fields */
        for (int k = 0; k < 8; k++) {
            ray q = ray_make(cb.eye, camera_dir(&cb, px[k], py[k]), 0.0f, INFINITY);
            wrong += memcmp(&q.o, &r[k].o, sizeof q.o) || memcmp(&q.d, &r[k].d, sizeof q.d) ||
                     memcmp(&q.inv_d, &r[k].inv_d, sizeof q.inv_d) || q.kx != r[k].kx || q.ky != r[k].ky ||
                     q.kz != r[k].kz || q.sx != r[k].sx || q.sy != r[k].sy || q.sz != r[k].sz || q.tmin != r[k].tmin ||
                     q.tmax != r[k].tmax;
        }
    }
    CHECK(wrong == 0, "%d of 32000 camera_rays8 rays differ from ray_make's", wrong);
}

/* Every triangle twice, at the same coordinates: each hit on one is an
 * exact tie with its twin (same t, u, v), whichever the walk meets first. */
static rtrt_scene *twin_scene(rtrt_context *ctx, int tris, unsigned seed)
{
    rtrt_scene *s;
    rtrt_scene_create(ctx, &s);
    uint32_t m;
    rtrt_material mat = {RTRT_MATERIAL_DIFFUSE, {0.5f, 0.5f, 0.5f}, {0, 0, 0}, 0};
    rtrt_scene_add_material(s, &mat, &m);
    float *pos = malloc(sizeof(float) * 18 * (size_t)tris);
    uint32_t *idx = malloc(sizeof(uint32_t) * 6 * (size_t)tris);
    for (int t = 0; t < tris; t++) {
        rtrt_vec3 c = rv(&seed, -10, 10);
        for (int k = 0; k < 3; k++) {
            rtrt_vec3 o = rv(&seed, -1.5f, 1.5f);
            float *a = pos + 9 * t + 3 * k, *b = pos + 9 * (tris + t) + 3 * k;
            a[0] = b[0] = c.x + o.x;
            a[1] = b[1] = c.y + o.y;
            a[2] = b[2] = c.z + o.z;
        }
    }
    for (int i = 0; i < 6 * tris; i++) idx[i] = (uint32_t)i;
    rtrt_scene_add_mesh(s, pos, NULL, NULL, 6 * (size_t)tris, idx, 2 * (size_t)tris, m);
    free(pos);
    free(idx);
    return s;
}

/* Quads and boxes (the packet walk tests a leaf's quads and boxes for all
 * its lanes at once), each twice (exact ties, which the single ray decides), some axis-aligned
 * as a room's walls, among triangles and spheres in the same leaves. */
static rtrt_scene *quad_scene(rtrt_context *ctx, int quads, unsigned seed)
{
    rtrt_scene *s = random_scene(ctx, 200, 60, seed, 0);
    for (int i = 0; i < quads; i++) {
        rtrt_vec3 p = rv(&seed, -10, 10), e1 = rv(&seed, -2, 2), e2 = rv(&seed, -2, 2);
        if (i % 4 == 0) e1 = (rtrt_vec3){e1.x, 0, 0}, e2 = (rtrt_vec3){0, e2.y, 0};
        for (int k = 0; k < 2; k++) rtrt_scene_add_quad(s, p, e1, e2, 0);
    }
    for (int i = 0; i < quads / 4; i++) { /* boxes likewise (tested for the lanes together too) */
        rtrt_vec3 lo = rv(&seed, -10, 10), e = rv(&seed, 0.05f, 1.5f);
        for (int k = 0; k < 2; k++) rtrt_scene_add_box(s, lo, (rtrt_vec3){lo.x + e.x, lo.y + e.y, lo.z + e.z}, 0);
    }
    return s;
}

static void test_packet(void)
{
    rtrt_context *ctx;
    rtrt_context_create(&(rtrt_context_desc){2, 0}, &ctx);
    rtrt_scene *s = random_scene(ctx, 3000, 400, 11u, 0);
    CHECK(rtrt_scene_commit(s) == RTRT_OK, "commit");
    trace_ctx tc = {s, NULL, 0};
    int want = 0;
#ifdef RTRT_HAVE_AVX2
    want = cpu_has_avx2() != 0;
#endif
    /* without AVX2 the packet call is the single-ray loop: still checked, proving less */
    CHECK(scene_packet_ok(&tc) == want, "packets %s on this CPU (wide8 %d embree %d volumes %u prims %u root %u)",
          want ? "expected" : "not expected", s->wide8, s->use_embree, s->volumes_count, s->tree.prim_count,
          s->tree8.root_count);
    packets_on(s, 3000, 51u, 10.0f, "3000 triangles + 400 spheres");
    rtrt_scene_destroy(s);
    /* a plane beside the tree: every lane tests it first, as the single ray does */
    s = random_scene(ctx, 3000, 400, 11u, 0);
    CHECK(rtrt_scene_add_plane(s, (rtrt_vec3){0, -2, 0}, (rtrt_vec3){0.1f, 1, 0}, 0) == RTRT_OK, "plane");
    CHECK(rtrt_scene_commit(s) == RTRT_OK, "commit");
    packets_on(s, 1000, 52u, 10.0f, "the same with a plane");
    rtrt_scene_destroy(s);
    /* coincident triangles: exact ties, decided as the single ray decides them */
    s = coincident_scene(ctx, 500, 3u);
    CHECK(rtrt_scene_commit(s) == RTRT_OK, "commit");
    packets_on(s, 1500, 53u, 1.5f, "500 coincident-centroid triangles");
    rtrt_scene_destroy(s);
    s = twin_scene(ctx, 1500, 17u);
    CHECK(rtrt_scene_commit(s) == RTRT_OK, "commit");
    packets_on(s, 1500, 55u, 10.0f, "1500 triangles, each twice");
    rtrt_scene_destroy(s);
    s = quad_scene(ctx, 600, 19u);
    CHECK(rtrt_scene_commit(s) == RTRT_OK, "commit");
    CHECK(s->quads_count == 1200 && s->boxes_count == 300, "the quads and boxes are in the scene");
    packets_on(s, 1500, 56u, 10.0f, "600 quads and 150 boxes, each twice, among triangles and spheres");
    rtrt_scene_destroy(s);
    /* the built-in room: its walls, table, spheres, cylinders, disc and knot in mixed leaves */
    CHECK(rtrt_scene_create_default(ctx, &s) == RTRT_OK && rtrt_scene_commit(s) == RTRT_OK, "the room");
    packets_on(s, 1500, 57u, 4.0f, "the built-in room");
    rtrt_scene_destroy(s);
    camera_rays_exact();
    rtrt_context_destroy(ctx);
}

/* Shadow rays from a grid of points to one light, in scan order with one
 * memo (as shade_local keeps one per light): every answer equals brute
 * force and the walk without the memo, and on the 8-wide tree the memo
 * itself answers a share of the blocked rays (else it would be untested).
 * Then every ray again with a memo that never blocks: still the same. */
static void test_blocker(void)
{
    rtrt_context *ctx;
    rtrt_context_create(&(rtrt_context_desc){2, 0}, &ctx);
    rtrt_scene *s = random_scene(ctx, 600, 60, 11u, 0);
    /* a sphere far from every ray: as a memo, tested first and never blocking */
    CHECK(rtrt_scene_add_sphere(s, (rtrt_vec3){90, 90, 90}, 0.5f, 0) == RTRT_OK, "add");
    CHECK(rtrt_scene_commit(s) == RTRT_OK, "commit");
    const uint32_t never = PRIM_REF(PRIM_SPHERE, s->spheres_count - 1) + 1;
    trace_ctx tc = {s, NULL, 0};
    vec3 light = v3(0.5f, 14.0f, 0.3f);
    uint32_t memo = 0;
    int wrong = 0, wrong_never = 0, blocked = 0, by_memo = 0, n = 0;
    for (int pass = 0; pass < 2; pass++) {
        for (int gz = 0; gz < 96; gz++) {
            for (int gx = 0; gx < 96; gx++, n++) {
                vec3 o = v3(-12.0f + 0.25f * (float)gx, -12.0f, -12.0f + 0.25f * (float)gz), l = v3_sub(light, o);
                float dist = v3_len(l);
                ray r = ray_make(o, v3_scale(l, 1.0f / dist), 0.0f, dist), b = r;
                hit hb;
                int fb = brute_closest(s, &b, &hb);
                blocked += fb;
                if (pass == 0) {
                    by_memo += memo && prim_occludes(&tc, memo - 1, &r);
                    if (scene_occluded(&tc, &r, &memo) != fb || scene_occluded(&tc, &r, NULL) != fb) wrong++;
                } else {
                    uint32_t m = never;
                    if (scene_occluded(&tc, &r, &m) != fb) wrong_never++;
                }
            }
        }
    }
    CHECK(wrong == 0, "%d of %d shadow rays answered differently with the memo", wrong, n / 2);
    CHECK(wrong_never == 0, "%d of %d shadow rays answered differently with a memo that never blocks", wrong_never, n / 2);
    CHECK(blocked > n / 10 && blocked < n * 9 / 10, "%d of %d rays blocked: the test would prove little", blocked, n);
    if (s->wide8) CHECK(by_memo > blocked / 8, "the memo answered only %d of %d blocked rays", by_memo, blocked / 2);
    rtrt_scene_destroy(s);
    rtrt_context_destroy(ctx);
}

/* Shadow packets (scene_occluded_packet) against the rays one by one: eight
 * rays from a 4x2 block of nearby points to one light (the shader's case),
 * from scattered points (the interval test passes nearly everything), with
 * one lane straight below the light (a zero direction component: an
 * infinite reciprocal, so no interval test) and with lanes masked off,
 * with and without the memo; every lane's answer must be scene_occluded's
 * and brute force's. */
static void shadow_packets_on(rtrt_scene *s, int packets, unsigned seed, float spread, const char *what, int need_lists)
{
    trace_ctx tc = {s, NULL, 0};
    int wrong = 0, wrong_brute = 0, wrong_list = 0, listed = 0, blocked = 0, lanes = 0;
    uint32_t memo = 0;
    for (int i = 0; i < packets; i++) {
        int kind = i % 4;
        rtrt_vec3 lp = rv(&seed, -1.2f * spread, 1.2f * spread), c = rv(&seed, -spread, spread);
        ray r[8];
        for (int l = 0; l < 8; l++) {
            vec3 o = v3(c.x + 0.01f * spread * (float)(l % 4), c.y, c.z + 0.01f * spread * (float)(l / 4));
            if (kind == 1) {
                rtrt_vec3 b = rv(&seed, -spread, spread);
                o = v3(b.x, b.y, b.z);
            } else if (kind == 2 && l == 0) {
                o.x = lp.x; /* straight below (or above) the light in x */
            } else if (kind == 3) {
                o = v3(c.x + 0.2f * spread * (float)(l % 4), c.y - 0.1f * spread * (float)(l / 4), c.z);
            }
            vec3 d = v3_sub(v3(lp.x, lp.y, lp.z), o);
            float dist = v3_len(d);
            r[l] = ray_make(o, v3_scale(d, 1.0f / dist), 0.0f, dist - 1e-3f * spread);
        }
        unsigned active = i % 8 == 7 ? (unsigned)(test_rand(&seed) * 255.0) + 1u : 0xffu;
        lanes += __builtin_popcount(active);
        uint64_t before = tc.rays;
        ray8_soa soa;
        ray8_soa_fill(&soa, r);
        unsigned got = scene_occluded_packet(&tc, r, i & 2 ? &soa : NULL, active, i & 1 ? &memo : NULL);
        CHECK(tc.rays - before == (uint64_t)__builtin_popcount(active), "a shadow packet counts one ray a lane");
        CHECK((got & ~active) == 0, "only active lanes are blocked");
        /* the leaves listed for bounds around this packet (the shader bounds a tile's packets together) */
        scene_ray_bounds b = {{0}, {0}, {0}, {0}, 0.0f, 0.0f, 1};
        for (int a = 0; a < 3; a++) b.olo[a] = b.ilo[a] = INFINITY, b.ohi[a] = b.ihi[a] = -INFINITY;
        for (int k = 0; k < 8; k++) {
            const ray *q = &r[k];
            if (!(active & (1u << k))) continue;
            const float o[3] = {q->o.x, q->o.y, q->o.z}, iv[3] = {q->inv_d.x, q->inv_d.y, q->inv_d.z};
            for (int a = 0; a < 3; a++) {
                b.olo[a] = fminf(b.olo[a], o[a]), b.ohi[a] = fmaxf(b.ohi[a], o[a]);
                b.ilo[a] = fminf(b.ilo[a], iv[a]), b.ihi[a] = fmaxf(b.ihi[a], iv[a]);
                if (!isfinite(o[a]) || !isfinite(iv[a])) b.ok = 0;
            }
            b.tmax_hi = fmaxf(b.tmax_hi, q->tmax);
        }
        for (int a = 0; a < 3; a++)
            if (!(b.ilo[a] > 0.0f || b.ihi[a] < 0.0f)) b.ok = 0;
        if (i & 4) scene_bounds_of(&soa, &active, 1, &b); /* the shader's own bounds */
        scene_leaf_list list;
        scene_leaf_list_build(&tc, &b, &list);
        unsigned got_list = got;
        if (list.n >= 0) {
            listed++;
            uint64_t before_list = tc.rays;
            got_list = scene_occluded_list(&tc, &list, r, &soa, active, i & 1 ? &memo : NULL);
            CHECK(tc.rays - before_list == (uint64_t)__builtin_popcount(active), "a listed packet counts one ray a lane");
        }
        for (int l = 0; l < 8; l++) {
            if (!(active & (1u << l))) continue;
            int want = scene_occluded(&tc, &r[l], NULL), g = (got >> l) & 1;
            wrong_list += (int)((got_list >> l) & 1u) != want;
            ray rb = r[l];
            hit hb;
            int fb = brute_closest(s, &rb, &hb);
            blocked += want;
            wrong += g != want;
            wrong_brute += want != fb;
        }
    }
    CHECK(wrong == 0, "%s: %d of %d shadow lanes: the packet's answer differs from the single ray's", what, wrong, lanes);
    CHECK(wrong_brute == 0, "%s: %d of %d single shadow rays differ from brute force", what, wrong_brute, lanes);
    CHECK(wrong_list == 0, "%s: %d of %d shadow lanes: the listed leaves' answer differs from the single ray's", what,
          wrong_list, lanes);
    if (need_lists) CHECK(listed > packets / 8, "%s: only %d of %d packets had a leaf list: the list would be untested", what, listed,
          packets);
    CHECK(blocked > lanes / 20 && blocked < lanes * 9 / 10, "%s: %d of %d lanes blocked: the test would prove little",
          what, blocked, lanes);
    printf("%s: %d shadow lanes, %d blocked, %d packets listed\n", what, lanes, blocked, listed);
}

static void test_shadow_packet(void)
{
    rtrt_context *ctx;
    rtrt_context_create(&(rtrt_context_desc){2, 0}, &ctx);
    rtrt_scene *s = random_scene(ctx, 3000, 400, 13u, 0);
    CHECK(rtrt_scene_add_plane(s, (rtrt_vec3){0, -9, 0}, (rtrt_vec3){0.1f, 1, 0}, 0) == RTRT_OK, "plane");
    CHECK(rtrt_scene_commit(s) == RTRT_OK, "commit");
    shadow_packets_on(s, 3000, 61u, 10.0f, "3000 triangles + 400 spheres + a plane", 0);
    rtrt_scene_destroy(s);
    s = twin_scene(ctx, 1500, 19u);
    CHECK(rtrt_scene_commit(s) == RTRT_OK, "commit");
    shadow_packets_on(s, 1500, 62u, 10.0f, "1500 triangles, each twice", 0);
    rtrt_scene_destroy(s);
    /* sparse: most packets' bounds reach few enough leaves for a list */
    s = random_scene(ctx, 120, 20, 14u, 0);
    CHECK(rtrt_scene_commit(s) == RTRT_OK, "commit");
    shadow_packets_on(s, 2000, 63u, 10.0f, "120 triangles + 20 spheres", 1);
    rtrt_scene_destroy(s);
    rtrt_context_destroy(ctx);
}

/* scene_warm covers every traversal array whole within a big enough
 * budget, exactly the budget below it, nothing of an empty scene; under
 * ASan, each read stays inside its array. Both tree widths. */
static size_t warm_expected(const rtrt_scene *s)
{
    size_t b = s->wide8 ? (size_t)s->tree8.node_count * sizeof(bvh8_node) + (size_t)s->tri8_count * sizeof(triangle8)
                        : (size_t)s->tree4.node_count * sizeof(bvh4_node) + (size_t)s->tri4_count * sizeof(triangle4);
    b += (size_t)s->materials_count * sizeof *s->materials + (size_t)s->lights_count * sizeof *s->lights;
    b += (size_t)s->tri_shading_count * sizeof *s->tri_shading + (size_t)s->normals_count * sizeof *s->normals;
    b += (size_t)s->uvs_count * sizeof *s->uvs + (size_t)s->tree.prim_count * sizeof *s->leaf_refs;
#define SHAPE_B_(KIND, name, plural, shading, params) b += (size_t)s->plural##_count * sizeof *s->plural;
    RTRT_SHAPE_LIST(SHAPE_B_, RTRT_SHAPE_NO_PARAMS_)
#undef SHAPE_B_
    return b;
}

static void test_warm(void)
{
    rtrt_context *ctx;
    rtrt_context_create(&(rtrt_context_desc){2, 0}, &ctx);
    for (int force4 = 0; force4 < 2; force4++) {
        rtrt_scene *s = random_scene(ctx, 900, 40, 71u + (unsigned)force4, 0);
        commit_width(s, force4);
        size_t want = warm_expected(s), nodes = s->wide8 ? s->tree8.node_count : s->tree4.node_count;
        CHECK(nodes > 1 && want > 900 * 36, "a tree to warm (%zu nodes, %zu bytes)", (size_t)nodes, want);
        CHECK(scene_warm(s, SIZE_MAX) == want, "whole: %zu of %zu bytes", scene_warm(s, SIZE_MAX), want);
        CHECK(scene_warm(s, want) == want && scene_warm(s, want - 1) == want - 1, "a budget of the whole, one less");
        CHECK(scene_warm(s, 4096) == 4096 && scene_warm(s, 0) == 0, "a small budget, none");
        rtrt_scene_destroy(s);
    }
    rtrt_scene *e;
    rtrt_scene_create(ctx, &e);
    CHECK(rtrt_scene_commit(e) == RTRT_OK, "empty scene commits");
    CHECK(scene_warm(e, SIZE_MAX) == warm_expected(e), "empty scene: %zu bytes", scene_warm(e, SIZE_MAX));
    rtrt_scene_destroy(e);
    rtrt_context_destroy(ctx);
}

TEST_MAIN({"random", test_random}, {"degenerate", test_degenerate}, {"parallel_build", test_parallel_build},
          {"build_threads", test_build_threads},
          {"empty", test_empty}, {"wide", test_wide}, {"packet", test_packet}, {"blocker", test_blocker},
          {"shadow_packet", test_shadow_packet}, {"warm", test_warm})
