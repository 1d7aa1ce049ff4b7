/* default_scene.c — the built-in room, needing no files: floor, walls, a
 * table, a mirror sphere, coloured spheres, a triangle-mesh trefoil knot, a
 * metal column, two point lights and the two-hemisphere ambient. */
#include <stdlib.h>

#include "../core/memory.h"
#include "scene.h"

/* A tube around the trefoil knot, smooth-shaded. */
static rtrt_status add_knot(rtrt_scene *s, vec3 center, float scale, uint32_t mat)
{
    enum { SEGS = 192, SIDES = 16 };
    const float tube = 0.42f;
    size_t nv = (size_t)SEGS * SIDES, nt = 2 * nv;
    float *pos = mem_malloc(nv * 3 * sizeof(float)), *nrm = mem_malloc(nv * 3 * sizeof(float));
    uint32_t *idx = mem_malloc(nt * 3 * sizeof(uint32_t));
    rtrt_status st = RTRT_OK;
    if (!pos || !nrm || !idx) {
        st = ctx_fail(s->ctx, RTRT_ERR_OUT_OF_MEMORY, "out of memory for the knot mesh");
        goto done;
    }
    for (int i = 0; i < SEGS; i++) {
        float t = 2.0f * 3.14159265f * (float)i / SEGS, h = 1e-3f;
#define KNOT(u) v3(sinf(u) + 2.0f * sinf(2.0f * (u)), cosf(u) - 2.0f * cosf(2.0f * (u)), -sinf(3.0f * (u)))
        vec3 p = KNOT(t), pa = KNOT(t - h), pb = KNOT(t + h);
#undef KNOT
        vec3 T = v3_norm(v3_sub(pb, pa));
        vec3 A = v3_add(v3_sub(pb, v3_scale(p, 2.0f)), pa);
        vec3 N = v3_norm(v3_madd(A, T, -v3_dot(A, T))); /* principal normal: the knot never straightens */
        vec3 B = v3_cross(T, N);
        for (int k = 0; k < SIDES; k++) {
            float phi = 2.0f * 3.14159265f * (float)k / SIDES;
            vec3 n = v3_add(v3_scale(N, cosf(phi)), v3_scale(B, sinf(phi)));
            vec3 q = v3_add(center, v3_scale(v3_madd(p, n, tube), scale));
            size_t v = (size_t)i * SIDES + k;
            pos[3 * v] = q.x, pos[3 * v + 1] = q.y, pos[3 * v + 2] = q.z;
            nrm[3 * v] = n.x, nrm[3 * v + 1] = n.y, nrm[3 * v + 2] = n.z;
        }
    }
    for (int i = 0; i < SEGS; i++)
        for (int k = 0; k < SIDES; k++) {
            uint32_t a = (uint32_t)(i * SIDES + k), b = (uint32_t)(i * SIDES + (k + 1) % SIDES);
            uint32_t c = (uint32_t)(((i + 1) % SEGS) * SIDES + k), d = (uint32_t)(((i + 1) % SEGS) * SIDES + (k + 1) % SIDES);
            uint32_t *o = idx + 6 * ((size_t)i * SIDES + k);
            o[0] = a, o[1] = c, o[2] = b, o[3] = b, o[4] = c, o[5] = d;
        }
    st = rtrt_scene_add_mesh(s, pos, nrm, NULL, nv, idx, nt, mat);
done:
    mem_free(pos);
    mem_free(nrm);
    mem_free(idx);
    return st;
}

#define V(x, y, z) ((rtrt_vec3){(x), (y), (z)})

rtrt_status rtrt_scene_create_default(rtrt_context *ctx, rtrt_scene **out)
{
    rtrt_scene *s;
    rtrt_status st = rtrt_scene_create(ctx, &s);
    if (st) return st;
    static const rtrt_material mats[] = {
        {RTRT_MATERIAL_PHONG, {0.50f, 0.46f, 0.42f}, {0.12f, 0.12f, 0.12f}, 30},   /* 0 floor */
        {RTRT_MATERIAL_DIFFUSE, {0.78f, 0.75f, 0.70f}, {0, 0, 0}, 0},            /* 1 walls */
        {RTRT_MATERIAL_DIFFUSE, {0.42f, 0.52f, 0.68f}, {0, 0, 0}, 0},            /* 2 back wall */
        {RTRT_MATERIAL_PHONG, {0.45f, 0.27f, 0.14f}, {0.30f, 0.30f, 0.30f}, 40},   /* 3 table */
        {RTRT_MATERIAL_METAL, {0, 0, 0}, {0.92f, 0.92f, 0.95f}, 200},            /* 4 mirror */
        {RTRT_MATERIAL_PHONG, {0.80f, 0.10f, 0.08f}, {0.50f, 0.50f, 0.50f}, 60},   /* 5 red */
        {RTRT_MATERIAL_PHONG, {0.10f, 0.25f, 0.80f}, {0.50f, 0.50f, 0.50f}, 60},   /* 6 blue */
        {RTRT_MATERIAL_METAL, {0.03f, 0.02f, 0.0f}, {1.0f, 0.78f, 0.34f}, 80},    /* 7 gold */
        {RTRT_MATERIAL_PHONG, {0.10f, 0.58f, 0.25f}, {0.60f, 0.60f, 0.60f}, 80},   /* 8 knot */
        {RTRT_MATERIAL_DIFFUSE, {0.90f, 0.50f, 0.15f}, {0, 0, 0}, 0},            /* 9 box */
        {RTRT_MATERIAL_PHONG, {0.90f, 0.90f, 0.88f}, {0.40f, 0.40f, 0.40f}, 50},   /* 10 plate */
    };
    uint32_t m[sizeof mats / sizeof mats[0]];
    for (size_t i = 0; i < sizeof mats / sizeof mats[0]; i++)
        if ((st = rtrt_scene_add_material(s, &mats[i], &m[i]))) goto fail;
    rtrt_light lights[] = {
        {RTRT_LIGHT_POINT, V(1.8f, 3.7f, 1.6f), V(0, 0, 0), V(0.75f, 0.72f, 0.65f)},
        {RTRT_LIGHT_POINT, V(-3.0f, 3.2f, 3.0f), V(0, 0, 0), V(0.28f, 0.30f, 0.36f)},
    };
    for (size_t i = 0; i < 2; i++)
        if ((st = rtrt_scene_add_light(s, &lights[i]))) goto fail;
    rtrt_ambient amb = {V(0.20f, 0.21f, 0.24f), V(0.07f, 0.06f, 0.05f), V(0, 1, 0)};
    rtrt_scene_set_ambient(s, &amb);
    rtrt_scene_set_background(s, V(0.02f, 0.02f, 0.03f));

    /* room 10 x 4 x 10 */
    if ((st = rtrt_scene_add_plane(s, V(0, 0, 0), V(0, 1, 0), m[0])) ||
        (st = rtrt_scene_add_quad(s, V(-5, 0, -5), V(10, 0, 0), V(0, 4, 0), m[2])) ||  /* back */
        (st = rtrt_scene_add_quad(s, V(-5, 0, 5), V(0, 4, 0), V(10, 0, 0), m[1])) ||   /* front */
        (st = rtrt_scene_add_quad(s, V(-5, 0, -5), V(0, 4, 0), V(0, 0, 10), m[1])) ||  /* left */
        (st = rtrt_scene_add_quad(s, V(5, 0, -5), V(0, 0, 10), V(0, 4, 0), m[1])) ||   /* right */
        (st = rtrt_scene_add_quad(s, V(-5, 4, -5), V(0, 0, 10), V(10, 0, 0), m[1])))   /* ceiling */
        goto fail;
    /* table */
    if ((st = rtrt_scene_add_box(s, V(-1.6f, 0.9f, -1.0f), V(1.6f, 1.0f, 1.0f), m[3]))) goto fail;
    for (int i = 0; i < 4; i++) {
        float x = i & 1 ? 1.42f : -1.42f, z = i & 2 ? 0.82f : -0.82f;
        if ((st = rtrt_scene_add_cylinder(s, V(x, 0, z), V(x, 0.9f, z), 0.07f, m[3]))) goto fail;
    }
    /* on the table */
    if ((st = rtrt_scene_add_sphere(s, V(0.25f, 1.45f, -0.25f), 0.45f, m[4])) ||
        (st = rtrt_scene_add_disc(s, V(-0.95f, 1.002f, 0.4f), V(0, 1, 0), 0.34f, m[10])) ||
        (st = rtrt_scene_add_sphere(s, V(-0.95f, 1.23f, 0.4f), 0.22f, m[5])) ||
        (st = rtrt_scene_add_sphere(s, V(1.05f, 1.2f, 0.45f), 0.2f, m[6])))
        goto fail;
    /* on the floor */
    if ((st = add_knot(s, v3(-1.7f, 0.9f, 1.8f), 0.26f, m[8])) ||
        (st = rtrt_scene_add_box(s, V(2.0f, 0.0f, -2.9f), V(3.1f, 1.1f, -1.8f), m[9])) ||
        (st = rtrt_scene_add_cylinder(s, V(3.2f, 0, 1.2f), V(3.2f, 1.8f, 1.2f), 0.28f, m[7])) ||
        (st = rtrt_scene_add_sphere(s, V(1.25f, 0.35f, 1.45f), 0.35f, m[7])))
        goto fail;
    if ((st = rtrt_scene_commit(s))) goto fail;
    *out = s;
    return RTRT_OK;
fail:
    rtrt_scene_destroy(s);
    *out = NULL;
    return st;
}
