/* test_texture.c — images through stb_image with bilinear filtering and
 * both wrap modes, solid procedural textures, bump maps, the environment
 * map as background, and missing files named in errors. */
#include <sys/stat.h>

#include "../src/render/shade.h"
#include "check.h"

static float lin(int byte)
{
    float c = byte / 255.0f;
    return c <= 0.04045f ? c / 12.92f : powf((c + 0.055f) / 1.055f, 2.4f);
}

/* Linear values of the sRGB bytes used below, from the sRGB standard's
 * decoding curve (IEC 61966-2-1) worked out to 9 digits by hand, not by
 * rtrt: 10 -> 0.00303527 (on the linear toe), 128 -> 0.2158605, ... */
static float srgb_ref(int byte)
{
    switch (byte) {
    case 0: return 0.0f;
    case 10: return 0.003035270f;
    case 30: return 0.012983032f;
    case 64: return 0.051269458f;
    case 128: return 0.215860500f;
    case 188: return 0.502886458f;
    case 200: return 0.577580440f;
    case 255: return 1.0f;
    }
    return -1.0f;
}

/* 3 x 2 texels, top row first; the RGB bytes of texel (x, y) */
static const uint8_t tex_bytes[2][3][3] = {{{128, 64, 0}, {255, 0, 188}, {10, 200, 30}},
                                           {{0, 255, 128}, {64, 128, 255}, {188, 10, 200}}};

/* The expected colour: sum of weight * texel over the listed texels. */
typedef struct tap {
    int x, y;
    float w;
} tap;

static int sample_is(const texture *t, float u, float v, const tap *taps, int n, const char *what)
{
    vec3 got = texture_sample(t, u, v, v3s(0));
    float want[3] = {0, 0, 0};
    for (int k = 0; k < n; k++)
        for (int c = 0; c < 3; c++) want[c] += taps[k].w * srgb_ref(tex_bytes[taps[k].y][taps[k].x][c]);
    int ok = fabsf(got.x - want[0]) < 1e-5f && fabsf(got.y - want[1]) < 1e-5f && fabsf(got.z - want[2]) < 1e-5f;
    CHECK(ok, "%s: (u, v) = (%g, %g) gave %.6f %.6f %.6f, expected %.6f %.6f %.6f", what, u, v, got.x, got.y, got.z, want[0],
          want[1], want[2]);
    return ok;
}

static void test_image_sampling(void)
{
    rtrt_context *ctx;
    rtrt_context_create(&(rtrt_context_desc){1, 0}, &ctx);
    uint8_t px[2 * 3 * 4];
    for (int y = 0; y < 2; y++)
        for (int x = 0; x < 3; x++) {
            uint8_t *p = px + 4 * (y * 3 + x);
            p[0] = tex_bytes[y][x][0], p[1] = tex_bytes[y][x][1], p[2] = tex_bytes[y][x][2], p[3] = 255;
        }
    CHECK(rtrt_image_write(ctx, "tex_case.png", px, 3, 2) == RTRT_OK, "write");
    texture t;
    const char *why = "";
    int rc = texture_load_image(&t, "tex_case.png", &why);
    CHECK(rc == 0 && t.width == 3 && t.height == 2, "load: %s", why);
    remove("tex_case.png");
    if (rc != 0) {
        rtrt_context_destroy(ctx);
        return;
    }
    /* UV convention: texel (x, y) covers u in [x/3, (x+1)/3] and, as v = 0 is
     * the bottom, v in [1 - (y+1)/2, 1 - y/2]; its centre is its exact value */
    for (int y = 0; y < 2; y++)
        for (int x = 0; x < 3; x++)
            sample_is(&t, (x + 0.5f) / 3, 1 - (y + 0.5f) / 2, (tap[]){{x, y, 1}}, 1, "texel centre");
    /* between centres: u = 0.25 is a quarter of the way from column 0's
     * centre (u = 1/6) to column 1's (u = 1/2); v = 0.5 halfway between rows */
    sample_is(&t, 0.25f, 0.5f, (tap[]){{0, 0, 0.375f}, {1, 0, 0.125f}, {0, 1, 0.375f}, {1, 1, 0.125f}}, 4, "bilinear");
    /* u = 0.75: 3/4 of the way from column 1 to 2; v = 0.625: 1/4 of the way from the top row to the bottom one */
    sample_is(&t, 0.75f, 0.625f, (tap[]){{1, 0, 0.1875f}, {2, 0, 0.5625f}, {1, 1, 0.0625f}, {2, 1, 0.1875f}}, 4,
              "bilinear");
    /* repeat: across the left edge column 2 wraps in beside column 0; across
     * the top the bottom row wraps in; whole periods change nothing */
    sample_is(&t, 0.0f, 0.75f, (tap[]){{2, 0, 0.5f}, {0, 0, 0.5f}}, 2, "repeat across u = 0");
    sample_is(&t, 0.5f, 1.0f, (tap[]){{1, 1, 0.5f}, {1, 0, 0.5f}}, 2, "repeat across v = 1");
    sample_is(&t, 2.25f, -2.5f, (tap[]){{0, 0, 0.375f}, {1, 0, 0.125f}, {0, 1, 0.375f}, {1, 1, 0.125f}}, 4,
              "repeat, whole periods away");
    sample_is(&t, -0.75f, 0.5f, (tap[]){{0, 0, 0.375f}, {1, 0, 0.125f}, {0, 1, 0.375f}, {1, 1, 0.125f}}, 4,
              "repeat, negative u");
    /* clamp: beyond an edge is that edge's texel, no wrapping */
    t.clamp = 1;
    sample_is(&t, 0.0f, 0.75f, (tap[]){{0, 0, 1}}, 1, "clamp at u = 0");
    sample_is(&t, 0.5f, 1.0f, (tap[]){{1, 0, 1}}, 1, "clamp at v = 1");
    sample_is(&t, 1.6f, -0.3f, (tap[]){{2, 1, 1}}, 1, "clamp far outside");
    sample_is(&t, 0.75f, 0.625f, (tap[]){{1, 0, 0.1875f}, {2, 0, 0.5625f}, {1, 1, 0.0625f}, {2, 1, 0.1875f}}, 4,
              "clamp leaves the inside alone");
    /* the table above is the sRGB curve (the test's own formula agrees with it) */
    int table_ok = 1;
    const int bytes[] = {0, 10, 30, 64, 128, 188, 200, 255};
    for (int k = 0; k < 8; k++) table_ok &= fabsf(lin(bytes[k]) - srgb_ref(bytes[k])) < 2e-6f;
    CHECK(table_ok, "sRGB reference table");
    texture_free(&t);
    rtrt_context_destroy(ctx);
}

static void test_procedural(void)
{
    texture c = {RTRT_TEXTURE_CHECKER, 0, 0, NULL, 0, v3(1, 1, 1), v3(0, 0, 0), 2.0f};
    CHECK(texture_sample(&c, 0, 0, v3(0.1f, 0.1f, 0.1f)).x == 1 && texture_sample(&c, 0, 0, v3(0.6f, 0.1f, 0.1f)).x == 0,
          "checker cells of 1/scale");
    float lo = 1, hi = 0, jump = 0;
    for (int i = 0; i < 2000; i++) {
        vec3 p = v3(i * 0.013f, i * 0.007f, i * 0.011f);
        float n = texture_noise(p), n2 = texture_noise(v3_add(p, v3s(1e-3f)));
        lo = n < lo ? n : lo;
        hi = n > hi ? n : hi;
        jump = fabsf(n - n2) > jump ? fabsf(n - n2) : jump;
    }
    CHECK(lo >= 0 && hi <= 1 && hi - lo > 0.5f, "noise range %g..%g", lo, hi);
    CHECK(jump < 0.02f, "noise is continuous (largest step %g)", jump);
    texture m = {RTRT_TEXTURE_MARBLE, 0, 0, NULL, 0, v3(1, 1, 1), v3(0.2f, 0.2f, 0.3f), 3.0f};
    float mlo = 9, mhi = -9;
    for (int i = 0; i < 500; i++) {
        float v = texture_sample(&m, 0, 0, v3(i * 0.01f, 0.3f, 0.2f)).z;
        mlo = v < mlo ? v : mlo;
        mhi = v > mhi ? v : mhi;
    }
    CHECK(mlo >= 0.3f - 1e-5f && mhi <= 1.0f && mhi - mlo > 0.4f, "marble between its colours %g..%g", mlo, mhi);
}

static void test_scene_textures(void)
{
    /* a checker sphere under white ambient shows both colours; a bumped one
     * has tilted normals; the environment is the background */
    mkdir("tex_case", 0755);
    uint8_t env[8 * 4 * 4];
    for (int y = 0; y < 4; y++)
        for (int x = 0; x < 8; x++) {
            uint8_t *p = env + 4 * (y * 8 + x);
            p[0] = (uint8_t)(y * 80), p[1] = (uint8_t)(x * 30), p[2] = 100, p[3] = 255;
        }
    rtrt_context *ctx;
    rtrt_context_create(&(rtrt_context_desc){2, 0}, &ctx);
    rtrt_image_write(ctx, "tex_case/env.png", env, 8, 4);
    FILE *f = fopen("tex_case/s.json", "w");
    fputs("{\"render\": {\"environment\": \"env.png\"},\n"
          " \"ambient\": {\"sky\": [1, 1, 1], \"ground\": [1, 1, 1]},\n"
          " \"textures\": {\"check\": {\"type\": \"checker\", \"scale\": 3, \"colors\": [[1, 0, 0], [0, 0, 1]]},\n"
          "              \"bumps\": {\"type\": \"noise\", \"scale\": 4}},\n"
          " \"materials\": {\"c\": {\"color\": [1, 1, 1], \"texture\": \"check\"},\n"
          "               \"b\": {\"color\": [1, 1, 1], \"bump\": \"bumps\", \"bump_scale\": 2}},\n"
          " \"objects\": [{\"type\": \"sphere\", \"center\": [0, 0, 0], \"radius\": 1, \"material\": \"c\"},\n"
          "             {\"type\": \"sphere\", \"center\": [5, 0, 0], \"radius\": 1, \"material\": \"b\"}]}\n",
          f);
    fclose(f);
    rtrt_scene *s;
    rtrt_status st = rtrt_scene_load(ctx, "tex_case/s.json", &s, NULL);
    CHECK(st == RTRT_OK, "load: %s", rtrt_context_last_error(ctx));
    if (st == RTRT_OK) {
        trace_ctx tc = {s, NULL, 0, 0};
        int red = 0, blue = 0;
        for (int i = 0; i < 400; i++) {
            float a = i * 0.05f;
            ray r = ray_make(v3(3 * cosf(a), 0.3f * sinf(a * 3), 3 * sinf(a)), v3s(0), 0, INFINITY);
            r = ray_make(r.o, v3_norm(v3_neg(r.o)), 0, INFINITY);
            hit h;
            if (!scene_intersect(&tc, &r, &h)) continue;
            surface sf;
            scene_surface(&tc, &r, &h, &sf);
            red += sf.m.color.x == 1 && sf.m.color.z == 0;
            blue += sf.m.color.z == 1 && sf.m.color.x == 0;
        }
        CHECK(red > 50 && blue > 50, "checker sphere: %d red, %d blue samples", red, blue);
        int tilted = 0;
        for (int i = 0; i < 100; i++) {
            float a = i * 0.06f;
            vec3 o = v3(5 + 3 * cosf(a), 0.2f, 3 * sinf(a));
            ray r = ray_make(o, v3_norm(v3_sub(v3(5, 0, 0), o)), 0, INFINITY);
            hit h;
            if (!scene_intersect(&tc, &r, &h)) continue;
            surface sf;
            scene_surface(&tc, &r, &h, &sf);
            vec3 geo = v3_norm(v3_sub(ray_at(&r, h.t), v3(5, 0, 0)));
            tilted += v3_dot(sf.n, geo) < 0.999f;
        }
        CHECK(tilted > 50, "bump map tilted %d of 100 normals", tilted);
        /* a ray that misses everything sees the environment */
        shade_settings ss = shade_settings_for(s, 4, 1);
        ray up = ray_make(v3(0, 10, 0), v3(0, 1, 0), 0, INFINITY);
        vec3 c = shade_trace(&tc, &ss, &up, 0, 1, 0, NULL);
        CHECK(fabsf(c.x - texture_env(&s->env, v3(0, 1, 0)).x) < 1e-6f && c.x < lin(10) && c.z > 0.1f,
              "environment as background: %g %g %g", c.x, c.y, c.z);
        rtrt_scene_destroy(s);
    }
    /* a missing image is an error naming it, with the scene's file:line */
    f = fopen("tex_case/bad.json", "w");
    fputs("{\"textures\": {\"wood\": {\"type\": \"image\",\n \"file\": \"wood.png\"}}, \"objects\": []}\n", f);
    fclose(f);
    st = rtrt_scene_load(ctx, "tex_case/bad.json", &s, NULL);
    const char *msg = rtrt_context_last_error(ctx);
    CHECK(st != RTRT_OK && strstr(msg, "tex_case/bad.json:2:") && strstr(msg, "wood.png"), "missing texture: %s", msg);
    rtrt_texture_desc d = {RTRT_TEXTURE_IMAGE, "tex_case/none.jpg", 0, {0, 0, 0}, {0, 0, 0}, 0};
    uint32_t id;
    rtrt_scene_create(ctx, &s);
    CHECK(rtrt_scene_add_texture(s, &d, &id) == RTRT_ERR_IO && strstr(rtrt_context_last_error(ctx), "none.jpg"), "API");
    rtrt_scene_destroy(s);
    remove("tex_case/env.png");
    rtrt_context_destroy(ctx);
}

TEST_MAIN({"image_sampling", test_image_sampling}, {"procedural", test_procedural}, {"scene", test_scene_textures})
