/* test_shade.c — the materials against physics: dielectric weights sum to
 * one, Schlick against exact Fresnel, a white furnace, a clear glass sphere
 * passing its background through, a spot light's cone. */
#include "../src/render/shade.h"
#include "check.h"

/* The exact unpolarised Fresnel reflectance in double precision, written
 * out here from the textbook formulas (s and p polarisation) rather than
 * taken from shade.c. */
static double fresnel_reference(double cos_i, double eta)
{
    double sin2_t = eta * eta * (1.0 - cos_i * cos_i);
    if (sin2_t >= 1.0) return 1.0;
    double cos_t = sqrt(1.0 - sin2_t);
    double rs = (eta * cos_i - cos_t) / (eta * cos_i + cos_t), rp = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    return 0.5 * (rs * rs + rp * rp);
}

/* A dielectric plane y = 0 (glass, n = ior) between two lit worlds: above
 * it the background is pure red, below it an emissive floor y = -10 of pure
 * green. Shading a ray that meets the plane gives red = the energy that
 * went up and green = the energy that went down, each measured along its
 * own traced ray, so reflected and transmitted energy are observed
 * separately (nothing in the scene adds light: no lights, no ambient). */
static void test_dielectric_energy(void)
{
    rtrt_context *ctx;
    rtrt_context_create(&(rtrt_context_desc){1, 0}, &ctx);
    rtrt_scene *s;
    rtrt_scene_create(ctx, &s);
    uint32_t glass, green;
    rtrt_material g = {RTRT_MATERIAL_DIELECTRIC, {1, 1, 1}, {0, 0, 0}, 0, 1.5f, {0, 0, 0}};
    rtrt_material e = {RTRT_MATERIAL_EMISSIVE, {0, 1, 0}, {0, 0, 0}, 0};
    rtrt_scene_add_material(s, &g, &glass);
    rtrt_scene_add_material(s, &e, &green);
    rtrt_scene_add_plane(s, (rtrt_vec3){0, 0, 0}, (rtrt_vec3){0, 1, 0}, glass);
    rtrt_scene_add_plane(s, (rtrt_vec3){0, -10, 0}, (rtrt_vec3){0, 1, 0}, green);
    rtrt_ambient none = {{0, 0, 0}, {0, 0, 0}, {0, 1, 0}};
    rtrt_scene_set_ambient(s, &none);
    rtrt_scene_set_background(s, (rtrt_vec3){1, 0, 0});
    CHECK(rtrt_scene_commit(s) == RTRT_OK, "commit");
    trace_ctx tc = {s, NULL, 0};
    shade_settings ss = shade_settings_for(s, 2, 1); /* the frame's snapshot of it */
    int tir = 0, cases = 0;
    double worst_sum = 0, worst_fresnel = 0;
    for (int side = 0; side < 2; side++) /* 0: from the air above, 1: from inside the glass below */
        for (int k = 1; k <= 100; k++) {
            double cos_i = k / 100.0, sin_i = sqrt(1 - cos_i * cos_i);
            double eta = side ? 1.5 : 1 / 1.5;
            /* downward from y = 1, or upward from y = -1 (inside the glass) */
            vec3 o = v3(0, side ? -1.0f : 1.0f, 0), d = v3((float)sin_i, (float)(side ? cos_i : -cos_i), 0);
            ray r = ray_make(o, v3_norm(d), 0, INFINITY);
            vec3 c = shade_trace(&tc, &ss, &r, 0, 1, 0, NULL);
            double R = side ? c.y : c.x, T = side ? c.x : c.y; /* reflected stays on the ray's side */
            double sin2_t = eta * eta * sin_i * sin_i;
            cases++;
            if (sin2_t >= 1) {
                tir++;
                CHECK(R == 1.0 && T == 0.0, "total internal reflection at cos %g: R %g T %g", cos_i, R, T);
                continue;
            }
            /* energy: what went up plus what went down is what came in,
             * less at most the branch the renderer prunes (weight below
             * SHADE_MIN_WEIGHT) */
            double sum = R + T;
            worst_sum = fabs(sum - 1) > worst_sum ? fabs(sum - 1) : worst_sum;
            CHECK(sum <= 1 + 1e-5 && sum >= 1 - SHADE_MIN_WEIGHT - 1e-5 && c.z == 0,
                  "eta %g cos %g: reflected %g + transmitted %g = %g", eta, cos_i, R, T, sum);
            /* each part against exact Fresnel (Schlick is within 0.04 of it,
             * see schlick_vs_exact) */
            double F = fresnel_reference(cos_i, eta);
            double dr = fabs(R - F), dt = T > 0 ? fabs(T - (1 - F)) : 0;
            worst_fresnel = dr > worst_fresnel ? dr : worst_fresnel;
            worst_fresnel = dt > worst_fresnel ? dt : worst_fresnel;
            CHECK(dr < 0.04 && (T == 0 ? 1 - F < SHADE_MIN_WEIGHT + 0.04 : dt < 0.04),
                  "eta %g cos %g: reflected %g transmitted %g, exact Fresnel R %g T %g", eta, cos_i, R, T, F, 1 - F);
            /* Snell, through the refraction cosine the shader reports */
            float cos_t;
            shade_dielectric_reflectance((float)cos_i, (float)eta, &cos_t);
            CHECK(fabs(sqrt(1.0 - (double)cos_t * cos_t) - eta * sin_i) < 1e-5, "Snell's law at eta %g cos %g", eta, cos_i);
        }
    /* leaving glass of n = 1.5: total reflection below cos = sqrt(1 - 1/2.25) = 0.745, so 74 of 100 angles */
    CHECK(tir == 74, "total internal reflection at %d of %d angles, expected 74", tir, cases);
    printf("  worst |R + T - 1| %.4f, worst distance from exact Fresnel %.4f\n", worst_sum, worst_fresnel);
    rtrt_scene_destroy(s);
    rtrt_context_destroy(ctx);
}

static void test_schlick_vs_exact(void)
{
    /* Schlick's approximation stays within 0.04 of the exact unpolarised
     * Fresnel reflectance for glass (n = 1.5) at every angle, either way */
    double worst = 0;
    const float etas[] = {1.0f / 1.5f, 1.5f};
    for (int e = 0; e < 2; e++)
        for (int k = 0; k <= 1000; k++) {
            float cos_i = k / 1000.0f, cos_t;
            float s = shade_dielectric_reflectance(cos_i, etas[e], &cos_t), x = shade_fresnel_exact(cos_i, etas[e]);
            double d = fabs((double)s - x);
            worst = d > worst ? d : worst;
        }
    CHECK(worst < 0.04, "Schlick differs from exact Fresnel by %.4f (measured 0.0357)", worst);
    float ct;
    CHECK(fabsf(shade_dielectric_reflectance(1.0f, 1.0f / 1.5f, &ct) - 0.04f) < 1e-6f, "R0 of glass is 0.04");
    printf("  worst |Schlick - Fresnel| for n = 1.5: %.4f\n", worst);
}

/* Renders one scene and returns the image. */
static uint8_t *render_scene(rtrt_scene *s, rtrt_context *ctx, int w, int h, rtrt_camera cam, int depth)
{
    rtrt_scene_commit(s);
    rtrt_renderer *r;
    rtrt_renderer_create(ctx, s, w, h, &r);
    rtrt_frame_desc f = {cam, {RTRT_SCHEDULE_LINEAR, 0}, depth, 0, 1, 0, 0, 0};
    rtrt_render_frame(r, &f);
    uint8_t *img = malloc(4 * (size_t)w * h);
    rtrt_renderer_read_rgba(r, img);
    rtrt_renderer_destroy(r);
    return img;
}

static uint8_t srgb(float c)
{
    float s = c <= 0.0031308f ? 12.92f * c : 1.055f * powf(c, 1.0f / 2.4f) - 0.055f;
    return (uint8_t)(s * 255.0f + 0.5f);
}

static void test_furnace(void)
{
    /* a diffuse sphere of albedo 0.5 under uniform white ambient and no
     * lights shows exactly 0.5 wherever it is seen */
    rtrt_context *ctx;
    rtrt_context_create(&(rtrt_context_desc){2, 0}, &ctx);
    rtrt_scene *s;
    rtrt_scene_create(ctx, &s);
    uint32_t m;
    rtrt_material mat = {RTRT_MATERIAL_DIFFUSE, {0.5f, 0.5f, 0.5f}, {0, 0, 0}, 0};
    rtrt_scene_add_material(s, &mat, &m);
    rtrt_scene_add_sphere(s, (rtrt_vec3){0, 0, 0}, 1, m);
    rtrt_ambient white = {{1, 1, 1}, {1, 1, 1}, {0, 1, 0}};
    rtrt_scene_set_ambient(s, &white);
    rtrt_scene_set_background(s, (rtrt_vec3){0, 0, 0});
    uint8_t *img = render_scene(s, ctx, 64, 64, (rtrt_camera){{0, 0, 4}, {0, 0, 0}, {0, 1, 0}, 40}, 4);
    int sphere = 0, off = 0;
    for (int i = 0; i < 64 * 64; i++) {
        if (img[4 * i] == 0) continue; /* background */
        sphere++;
        off += abs(img[4 * i] - srgb(0.5f)) > 0 || img[4 * i + 1] != img[4 * i] || img[4 * i + 2] != img[4 * i];
    }
    CHECK(sphere > 1000 && off == 0, "furnace: %d of %d sphere pixels not %d", off, sphere, srgb(0.5f));
    free(img);
    /* the AOVs of the same view: distance along the ray to the unit sphere
     * from z = 4, the normal facing the eye, +inf and 0 where nothing is hit */
    rtrt_renderer *r;
    rtrt_renderer_create(ctx, s, 64, 64, &r);
    rtrt_frame_desc f = {{{0, 0, 4}, {0, 0, 0}, {0, 1, 0}, 40}, {RTRT_SCHEDULE_LINEAR, 0}, 4, 0, 1, 0,
                         RTRT_AOV_DEPTH | RTRT_AOV_NORMAL, 0};
    CHECK(rtrt_render_frame(r, &f) == RTRT_OK, "AOV frame");
    float depth[64 * 64], normal[3 * 64 * 64];
    CHECK(rtrt_renderer_read_aov(r, RTRT_AOV_DEPTH, depth) == RTRT_OK &&
              rtrt_renderer_read_aov(r, RTRT_AOV_NORMAL, normal) == RTRT_OK,
          "read AOVs");
    int c = 32 * 64 + 32;
    /* the centre pixel's ray is 0.5 pixel off the axis: t = 3 to within 1e-3 */
    CHECK(fabsf(depth[c] - 3.0f) < 1e-3f && normal[3 * c + 2] > 0.999f, "centre depth %g normal z %g", depth[c],
          normal[3 * c + 2]);
    CHECK(isinf(depth[0]) && normal[0] == 0 && normal[1] == 0 && normal[2] == 0, "corner misses");
    int bad = 0;
    for (int i = 0; i < 64 * 64; i++) {
        if (isinf(depth[i])) continue;
        /* every hit lies on the unit sphere: |eye + t d| = 1 with |d| = 1 is checked through t >= 3 */
        bad += !(depth[i] >= 3.0f - 1e-4f && depth[i] < 4.0f);
    }
    CHECK(bad == 0, "%d hit depths outside [3, 4)", bad);
    rtrt_renderer_destroy(r);
    rtrt_scene_destroy(s);
    rtrt_context_destroy(ctx);
}

static void test_glass(void)
{
    /* a clear glass sphere in a uniform world: every path through it ends in
     * the same background, so what is seen through it is that background,
     * less only what the depth limit cuts off; with absorption, darker */
    rtrt_context *ctx;
    rtrt_context_create(&(rtrt_context_desc){2, 0}, &ctx);
    uint8_t *img[2];
    for (int k = 0; k < 2; k++) {
        rtrt_scene *s;
        rtrt_scene_create(ctx, &s);
        uint32_t m;
        rtrt_material glass = {RTRT_MATERIAL_DIELECTRIC, {1, 1, 1}, {0, 0, 0}, 0, 1.5f, {k ? 0.8f : 0, 0, 0}};
        rtrt_scene_add_material(s, &glass, &m);
        rtrt_scene_add_sphere(s, (rtrt_vec3){0, 0, 0}, 1, m);
        rtrt_ambient none = {{0, 0, 0}, {0, 0, 0}, {0, 1, 0}};
        rtrt_scene_set_ambient(s, &none);
        rtrt_scene_set_background(s, (rtrt_vec3){0.5f, 0.5f, 0.5f});
        img[k] = render_scene(s, ctx, 64, 64, (rtrt_camera){{0, 0, 4}, {0, 0, 0}, {0, 1, 0}, 40}, 12);
        rtrt_scene_destroy(s);
    }
    /* the centre pixels: almost all light goes straight through */
    int worst = 0;
    for (int y = 28; y < 36; y++)
        for (int x = 28; x < 36; x++) {
            int d = abs(img[0][4 * (y * 64 + x)] - srgb(0.5f));
            worst = d > worst ? d : worst;
        }
    CHECK(worst <= 2, "clear glass changed the background by %d / 255 at the centre", worst);
    int c = 4 * (32 * 64 + 32);
    CHECK(img[1][c] + 20 < img[0][c] && abs(img[1][c + 1] - img[0][c + 1]) <= 3, "Beer absorption in red only: %d,%d vs %d,%d",
          img[1][c], img[1][c + 1], img[0][c], img[0][c + 1]);
    free(img[0]);
    free(img[1]);
    rtrt_context_destroy(ctx);
}

static void test_spot_and_polished(void)
{
    rtrt_context *ctx;
    rtrt_context_create(&(rtrt_context_desc){2, 0}, &ctx);
    rtrt_scene *s;
    rtrt_scene_create(ctx, &s);
    uint32_t m, p, e;
    rtrt_material floor = {RTRT_MATERIAL_DIFFUSE, {0.8f, 0.8f, 0.8f}, {0, 0, 0}, 0};
    rtrt_material pol = {RTRT_MATERIAL_POLISHED, {0.2f, 0.2f, 0.8f}, {0, 0, 0}, 0, 1.5f, {0, 0, 0}};
    rtrt_material em = {RTRT_MATERIAL_EMISSIVE, {1.0f, 0.5f, 0.25f}, {0, 0, 0}, 0};
    rtrt_scene_add_material(s, &floor, &m);
    rtrt_scene_add_material(s, &pol, &p);
    rtrt_scene_add_material(s, &em, &e);
    rtrt_scene_add_plane(s, (rtrt_vec3){0, 0, 0}, (rtrt_vec3){0, 1, 0}, m);
    rtrt_scene_add_sphere(s, (rtrt_vec3){2.5f, 0.5f, 0}, 0.5f, e);
    /* a spot straight down with a 20 degree cone from height 3: lit disc of radius 3 tan 20 = 1.09 */
    rtrt_light spot = {RTRT_LIGHT_SPOT, {0, 3, 0}, {0, -1, 0}, {1, 1, 1}, 20, 2};
    rtrt_scene_add_light(s, &spot);
    rtrt_ambient none = {{0, 0, 0}, {0, 0, 0}, {0, 1, 0}};
    rtrt_scene_set_ambient(s, &none);
    rtrt_scene_commit(s);
    trace_ctx tc = {s, NULL, 0};
    shade_settings ss = shade_settings_for(s, 4, 1);
    /* straight down onto the floor at distance d from the spot's axis */
    float inside = 0, outside = 0;
    for (int k = 0; k < 2; k++) {
        ray r = ray_make(v3(k ? 1.3f : 0.5f, 1, 0), v3(0, -1, 0), 0, INFINITY);
        vec3 c = shade_trace(&tc, &ss, &r, 0, 1, 0, NULL);
        *(k ? &outside : &inside) = c.x;
    }
    CHECK(inside > 0.7f && outside == 0.0f, "spot: %g inside the cone, %g outside", inside, outside);
    ray re = ray_make(v3(2.5f, 3, 0), v3(0, -1, 0), 0, INFINITY);
    vec3 ce = shade_trace(&tc, &ss, &re, 0, 1, 0, NULL);
    CHECK(ce.x == 1.0f && ce.y == 0.5f && ce.z == 0.25f, "emissive shows its colour unlit");
    rtrt_scene_destroy(s);
    /* polished: at grazing angles the coat mirrors the white background */
    rtrt_scene_create(ctx, &s);
    rtrt_scene_add_material(s, &pol, &p);
    rtrt_scene_add_plane(s, (rtrt_vec3){0, 0, 0}, (rtrt_vec3){0, 1, 0}, p);
    rtrt_scene_set_ambient(s, &none);
    rtrt_scene_set_background(s, (rtrt_vec3){1, 1, 1});
    rtrt_scene_commit(s);
    tc.scene = s;
    ss.background = s->background;
    ray steep = ray_make(v3(0, 1, 0), v3(0, -1, 0), 0, INFINITY);
    ray graze = ray_make(v3(0, 0.05f, 0), v3_norm(v3(1, -0.02f, 0)), 0, INFINITY);
    vec3 a = shade_trace(&tc, &ss, &steep, 0, 1, 0, NULL), b = shade_trace(&tc, &ss, &graze, 0, 1, 0, NULL);
    CHECK(fabsf(a.x - 0.04f) < 1e-3f && b.x > 0.5f, "clear coat: %g head-on (R0 0.04), %g grazing", a.x, b.x);
    rtrt_scene_destroy(s);
    rtrt_context_destroy(ctx);
}

static uint8_t *shadow_scene(int threads, rtrt_light_kind kind, int occluder)
{
    rtrt_context *ctx;
    rtrt_context_create(&(rtrt_context_desc){threads, 0}, &ctx);
    rtrt_scene *s;
    rtrt_scene_create(ctx, &s);
    uint32_t m;
    rtrt_material d = {RTRT_MATERIAL_DIFFUSE, {0.8f, 0.8f, 0.8f}, {0, 0, 0}, 0};
    rtrt_scene_add_material(s, &d, &m);
    rtrt_scene_add_plane(s, (rtrt_vec3){0, 0, 0}, (rtrt_vec3){0, 1, 0}, m);
    if (occluder) rtrt_scene_add_sphere(s, (rtrt_vec3){0, 1, 0}, 0.5f, m);
    rtrt_light l = {kind, {1.5f, 3, 0}, {0, 0, 0}, {1, 1, 1}, 0, 0, 0.8f, {0, 0, 0}, {0, 0, 0}, 16};
    rtrt_scene_add_light(s, &l);
    rtrt_ambient none = {{0, 0, 0}, {0, 0, 0}, {0, 1, 0}};
    rtrt_scene_set_ambient(s, &none);
    uint8_t *img = render_scene(s, ctx, 96, 96, (rtrt_camera){{0.01f, 6, 0}, {0, 0, 0}, {0, 0, -1}, 50}, 4);
    rtrt_scene_destroy(s);
    rtrt_context_destroy(ctx);
    return img;
}

static void test_soft_shadows(void)
{
    /* floor pixels that the sphere neither fully shadows nor leaves lit: a
     * ball light gives a penumbra, a point light none */
    uint8_t *area = shadow_scene(1, RTRT_LIGHT_SPHERE, 1), *area3 = shadow_scene(3, RTRT_LIGHT_SPHERE, 1);
    uint8_t *open_area = shadow_scene(1, RTRT_LIGHT_SPHERE, 0);
    uint8_t *point = shadow_scene(1, RTRT_LIGHT_POINT, 1), *open_point = shadow_scene(1, RTRT_LIGHT_POINT, 0);
    CHECK(memcmp(area, area3, 96 * 96 * 4) == 0, "area-light image differs between 1 and 3 threads");
    int pen_area = 0, pen_point = 0, umbra = 0;
    for (int y = 0; y < 96; y++)
        for (int x = 0; x < 96; x++) {
            int i = 4 * (y * 96 + x), dx = x - 48, dy = y - 48;
            if (dx * dx + dy * dy < 11 * 11) continue; /* the sphere itself is seen there */
            pen_area += area[i] > 2 && area[i] + 3 < open_area[i];
            pen_point += point[i] > 2 && point[i] + 3 < open_point[i];
            umbra += point[i] <= 2 && open_point[i] > 20;
        }
    CHECK(umbra > 50, "the point light casts no shadow (%d pixels): the scene is wrong", umbra);
    CHECK(pen_area > 100 && pen_point == 0, "penumbra pixels: %d with the ball light, %d with the point light",
          pen_area, pen_point);
    free(area);
    free(area3);
    free(open_area);
    free(point);
    free(open_point);
}

TEST_MAIN({"dielectric_energy", test_dielectric_energy}, {"schlick_vs_exact", test_schlick_vs_exact},
          {"furnace", test_furnace}, {"glass", test_glass}, {"spot_polished", test_spot_and_polished},
          {"soft_shadows", test_soft_shadows})
