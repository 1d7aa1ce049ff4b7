/* test_geom.c — each primitive's hits and normals against analytic values;
 * the triangle test is watertight along shared edges. */
#include "../src/geom/box.h"
#include "../src/geom/cylinder.h"
#include "../src/geom/plane.h"
#include "../src/geom/quad.h"
#include "../src/geom/sphere.h"
#include "../src/geom/triangle.h"
#include "../src/geom/triangle4.h"
#include "check.h"

#define NEAR(a, b, tol) (fabs((double)(a) - (double)(b)) <= (tol))

static void test_sphere(void)
{
    sphere s = {v3(1, 2, 3), 2.0f, 0};
    float t;
    ray r = ray_make(v3(1, 2, -7), v3(0, 0, 1), 0, INFINITY);
    CHECK(sphere_intersect(&s, &r, &t) && NEAR(t, 8.0, 1e-5), "front hit t=%g", t);
    vec3 n = sphere_normal(&s, ray_at(&r, t));
    CHECK(NEAR(n.z, -1.0, 1e-5) && NEAR(n.x, 0, 1e-5), "normal");
    r = ray_make(v3(1, 2, 3), v3(0, 1, 0), 0, INFINITY);
    CHECK(sphere_intersect(&s, &r, &t) && NEAR(t, 2.0, 1e-5), "from inside t=%g", t);
    r = ray_make(v3(1, 4.01f, -7), v3(0, 0, 1), 0, INFINITY);
    CHECK(!sphere_intersect(&s, &r, &t), "miss just above");
    /* grazing: distance 1.999 from the centre: t = 10 - sqrt(4 - d^2) */
    r = ray_make(v3(1, 2 + 1.999f, -7), v3(0, 0, 1), 0, INFINITY);
    CHECK(sphere_intersect(&s, &r, &t) && NEAR(t, 10.0 - sqrt(4.0 - 1.999 * 1.999), 2e-3), "graze t=%g", t);
    /* small sphere far away keeps precision */
    sphere far = {v3(0, 0, 1e4f), 0.01f, 0};
    r = ray_make(v3(0, 0, 0), v3(0, 0, 1), 0, INFINITY);
    CHECK(sphere_intersect(&far, &r, &t) && NEAR(t, 1e4 - 0.01, 2e-3), "far t=%g", t);
}

static void test_triangle(void)
{
    triangle tr = {v3(0, 0, 0), v3(1, 0, 0), v3(0, 1, 0)};
    float t, u, v;
    ray r = ray_make(v3(0.25f, 0.5f, 2), v3(0, 0, -1), 0, INFINITY);
    CHECK(triangle_intersect(&tr, &r, &t, &u, &v) && NEAR(t, 2, 1e-6) && NEAR(u, 0.25, 1e-6) && NEAR(v, 0.5, 1e-6),
          "hit t=%g u=%g v=%g", t, u, v);
    vec3 n = triangle_normal(&tr);
    CHECK(NEAR(n.z, 1, 1e-6), "normal");
    r = ray_make(v3(0.6f, 0.6f, 2), v3(0, 0, -1), 0, INFINITY);
    CHECK(!triangle_intersect(&tr, &r, &t, &u, &v), "outside the hypotenuse");
    r = ray_make(v3(0.25f, 0.5f, -2), v3(0, 0, -1), 0, INFINITY);
    CHECK(!triangle_intersect(&tr, &r, &t, &u, &v), "behind the origin");
    /* watertight: two triangles sharing the diagonal of a quad; rays through
     * points on the diagonal must hit at least one */
    triangle a = {v3(0, 0, 0), v3(1, 0, 0), v3(1, 1, 0)}, b = {v3(0, 0, 0), v3(1, 1, 0), v3(0, 1, 0)};
    int leaks = 0;
    unsigned seed = 1;
    for (int i = 0; i < 20000; i++) {
        float s = (float)test_rand(&seed);
        vec3 p = v3(s, s, 0);
        vec3 o = v3((float)test_rand(&seed) * 4 - 2, (float)test_rand(&seed) * 4 - 2, 3);
        ray q = ray_make(o, v3_norm(v3_sub(p, o)), 0, INFINITY);
        if (!triangle_intersect(&a, &q, &t, &u, &v) && !triangle_intersect(&b, &q, &t, &u, &v)) leaks++;
    }
    CHECK(leaks == 0, "%d of 20000 rays slipped through the shared edge", leaks);
}

static void test_quad_disc_plane(void)
{
    quad q = quad_make(v3(0, 0, 0), v3(2, 0, 0), v3(0, 0, 3), 0);
    float t, a, b;
    ray r = ray_make(v3(1, 5, 1.5f), v3(0, -1, 0), 0, INFINITY);
    CHECK(quad_intersect(&q, &r, &t, &a, &b) && NEAR(t, 5, 1e-5) && NEAR(a, 0.5, 1e-5) && NEAR(b, 0.5, 1e-5),
          "quad t=%g a=%g b=%g", t, a, b);
    CHECK(NEAR(fabs(q.n.y), 1, 1e-6), "quad normal");
    r = ray_make(v3(2.1f, 5, 1.5f), v3(0, -1, 0), 0, INFINITY);
    CHECK(!quad_intersect(&q, &r, &t, &a, &b), "quad miss");
    disc d = {v3(0, 1, 0), v3(0, 1, 0), 0.5f, 0};
    r = ray_make(v3(0.3f, 3, 0.3f), v3(0, -1, 0), 0, INFINITY);
    CHECK(disc_intersect(&d, &r, &t) && NEAR(t, 2, 1e-6), "disc hit");
    r = ray_make(v3(0.4f, 3, 0.4f), v3(0, -1, 0), 0, INFINITY);
    CHECK(!disc_intersect(&d, &r, &t), "disc miss at r=0.566");
    aabb db = disc_bounds(&d);
    CHECK(NEAR(db.hi.x, 0.5, 1e-6) && NEAR(db.hi.y, 1, 1e-6), "disc bounds");
    plane p = {v3(0, 1, 0), 2.0f, 0};
    r = ray_make(v3(0, 5, 0), v3_norm(v3(1, -1, 0)), 0, INFINITY);
    CHECK(plane_intersect(&p, &r, &t) && NEAR(t, 3 * sqrt(2.0), 1e-5), "plane t=%g", t);
}

static void test_box(void)
{
    box bx = {{-1, -2, -3}, {1, 2, 3}, 0};
    float t = 0.0f;
    ray r = ray_make(v3(-5, 0, 0), v3(1, 0, 0), 0, INFINITY);
    CHECK(box_intersect(&bx, &r, &t) && NEAR(t, 4, 1e-6), "box entry t=%g", t);
    vec3 n = box_normal(&bx, ray_at(&r, t));
    CHECK(NEAR(n.x, -1, 0), "box normal -x");
    r = ray_make(v3(0, 0, 0), v3(0, 0, 1), 0, INFINITY);
    CHECK(box_intersect(&bx, &r, &t) && NEAR(t, 3, 1e-5), "box exit from inside t=%g", t);
    CHECK(NEAR(box_normal(&bx, ray_at(&r, t)).z, 1, 0), "box normal +z");
    r = ray_make(v3(-5, 2.1f, 0), v3(1, 0, 0), 0, INFINITY);
    CHECK(!box_intersect(&bx, &r, &t), "box miss");
}

static void test_cylinder(void)
{
    cylinder c = {v3(0, 0, 0), v3(0, 1, 0), 2.0f, 0.5f, 0};
    float t = 0.0f;
    int part;
    ray r = ray_make(v3(-3, 1, 0), v3(1, 0, 0), 0, INFINITY);
    CHECK(cylinder_intersect(&c, &r, &t, &part) && NEAR(t, 2.5, 1e-5) && part == 0, "side t=%g part %d", t, part);
    vec3 n = cylinder_normal(&c, ray_at(&r, t), part);
    CHECK(NEAR(n.x, -1, 1e-5) && NEAR(n.y, 0, 1e-6), "side normal");
    r = ray_make(v3(0.2f, 5, 0.1f), v3(0, -1, 0), 0, INFINITY);
    CHECK(cylinder_intersect(&c, &r, &t, &part) && NEAR(t, 3, 1e-5) && part == 2, "top cap t=%g part %d", t, part);
    CHECK(NEAR(cylinder_normal(&c, ray_at(&r, t), part).y, 1, 0), "cap normal");
    r = ray_make(v3(0.2f, -5, 0.1f), v3(0, 1, 0), 0, INFINITY);
    CHECK(cylinder_intersect(&c, &r, &t, &part) && NEAR(t, 5, 1e-5) && part == 1, "base cap");
    r = ray_make(v3(-3, 2.5f, 0), v3(1, 0, 0), 0, INFINITY);
    CHECK(!cylinder_intersect(&c, &r, &t, &part), "above the top");
    /* a slanted cylinder: distance from axis at the hit equals the radius */
    cylinder s = {v3(0, 0, 0), v3_norm(v3(1, 1, 0)), 3.0f, 0.4f, 0};
    unsigned seed = 3;
    int bad = 0, hits = 0;
    for (int i = 0; i < 2000; i++) {
        vec3 o = v3((float)test_rand(&seed) * 6 - 3, (float)test_rand(&seed) * 6 - 3, 4);
        vec3 target = v3((float)test_rand(&seed) * 2, (float)test_rand(&seed) * 2, 0);
        ray q = ray_make(o, v3_norm(v3_sub(target, o)), 0, INFINITY);
        if (!cylinder_intersect(&s, &q, &t, &part)) continue;
        hits++;
        vec3 p = v3_sub(ray_at(&q, t), s.base);
        float along = v3_dot(p, s.axis), radial = v3_len(v3_madd(p, s.axis, -along));
        if (part == 0 && !NEAR(radial, 0.4, 1e-4)) bad++;
        if (part != 0 && !(radial <= 0.4001f && (NEAR(along, 0, 1e-4) || NEAR(along, 3, 1e-4)))) bad++;
    }
    CHECK(bad == 0 && hits > 100, "slanted cylinder: %d of %d hits off the surface", bad, hits);
}

static float rnd(uint32_t *s)
{
    *s = *s * 1664525u + 1013904223u;
    return (float)(*s >> 8) / 16777216.0f;
}

/* Four triangles at once give the scalar test's answer bit for bit: the same
 * lanes hit, the same t, u, v; lanes on an edge in float are handed back to
 * the scalar test. Random triangles and rays, a fan of triangles meeting at a
 * vertex shot exactly through shared edges, and short packs. */
static void test_triangle4(void)
{
    uint32_t seed = 7;
    int lanes = 0, hits = 0, wrong = 0, edges = 0;
    for (int round = 0; round < 20000; round++) {
        triangle tr[4];
        triangle4 q;
        memset(&q, 0, sizeof q);
        int fan = round % 5 == 0;
        q.count = round % 7 == 0 ? 1 + (uint32_t)(round % 3) : 4;
        for (int i = 0; i < 4; i++) {
            if (fan) {
                /* four triangles around the origin sharing edges along the axes */
                float a0 = (float)i * 1.5707964f, a1 = a0 + 1.5707964f;
                tr[i] = (triangle){v3(0, 0, 0), v3(cosf(a0), sinf(a0), 0), v3(cosf(a1), sinf(a1), 0)};
            } else {
                vec3 c = v3(rnd(&seed) * 4 - 2, rnd(&seed) * 4 - 2, rnd(&seed) * 4 - 2);
                tr[i] = (triangle){c, v3_add(c, v3(rnd(&seed) - 0.5f, rnd(&seed) - 0.5f, rnd(&seed) - 0.5f)),
                                   v3_add(c, v3(rnd(&seed) - 0.5f, rnd(&seed) - 0.5f, rnd(&seed) - 0.5f))};
            }
            triangle4_set(&q, i, &tr[i < (int)q.count ? i : 0], (uint32_t)i);
        }
        vec3 o = fan ? v3(round % 3 == 0 ? 0.0f : rnd(&seed) - 0.5f, round % 2 ? 0.0f : rnd(&seed) - 0.5f, -3)
                     : v3(rnd(&seed) * 8 - 4, rnd(&seed) * 8 - 4, rnd(&seed) * 8 - 4);
        vec3 d = fan ? v3(0, 0, 1) : v3_norm(v3_sub(v3(rnd(&seed) * 2 - 1, rnd(&seed) * 2 - 1, rnd(&seed) * 2 - 1), o));
        ray r = ray_make(o, d, 0.0f, round % 4 == 0 ? 5.0f : INFINITY);
        float t[4], u[4], v[4];
        int edge, mask = triangle4_intersect(&q, &r, t, u, v, &edge);
        for (int i = 0; i < (int)q.count; i++) {
            float ts = 0, us = 0, vs = 0;
            int hs = triangle_intersect(&tr[i], &r, &ts, &us, &vs);
            lanes++;
            hits += hs;
            if (edge & (1 << i)) {
                edges++;
                continue; /* the scalar test decides this lane: nothing to compare */
            }
            int h4 = (mask >> i) & 1;
            if (h4 != hs || (hs && (memcmp(&t[i], &ts, 4) || memcmp(&u[i], &us, 4) || memcmp(&v[i], &vs, 4)))) wrong++;
        }
        CHECK(!(mask >> q.count) && !(edge >> q.count), "lanes past the pack's count were reported");
    }
    CHECK(wrong == 0, "%d of %d lanes differ from the scalar test", wrong, lanes);
    CHECK(hits > 2000 && edges > 100, "too easy: %d hits, %d edge lanes of %d", hits, edges, lanes);
}

TEST_MAIN({"sphere", test_sphere}, {"triangle", test_triangle}, {"triangle4", test_triangle4}, {"quad_disc_plane", test_quad_disc_plane},
          {"box", test_box}, {"cylinder", test_cylinder})
