/* test_embree.c — the acceleration-structure choice and the eyelight mode.
 *
 * With Embree built (registered only then): each backend gives the same
 * image, byte for byte, for 1, 2 and 3 threads under the linear, static and
 * fixed:3 schedules; and the two backends agree with each other within the
 * tolerance below, on the default room from two views and on a scene file
 * with every shape kind and a volume. Always: eyelight is |cos| of normal and
 * ray (a sphere seen head-on, against the analytic cosine), a scene file's
 * "render": {"accel"} is honoured or refused with file:line, and the build
 * says truthfully which backends it has. */
#include <math.h>
#include <sys/stat.h>

#include "check.h"
#include "rtrt.h"

/* The backends agree when, over the W x H image of each case:
 *   at least AGREE_PIXELS of the pixels are within AGREE_LEVELS/255 in every channel, and
 *   the primary ray's hit distance (the depth AOV) is within AGREE_DEPTH_REL relative where
 *   both hit, for at least AGREE_PIXELS of those pixels; hit and miss disagree on at most
 *   1 - AGREE_PIXELS of the pixels (silhouette edges may go either way). */
#define AGREE_PIXELS 0.995
#define AGREE_LEVELS 2
#define AGREE_DEPTH_REL 1e-4

#define W 100 /* not a multiple of the 32x4 tile: partial tiles on both edges */
#define H 70

static const rtrt_camera room_view = {{2.9f, 2.3f, 3.3f}, {-0.1f, 1.0f, -0.2f}, {0, 1, 0}, 55.0f};
static const rtrt_camera room_view2 = {{-3.0f, 3.0f, 3.0f}, {0.5f, 1.0f, -0.5f}, {0, 1, 0}, 60.0f};

static void write_text(const char *path, const char *text)
{
    FILE *f = fopen(path, "w");
    if (!f) return;
    fputs(text, f);
    fclose(f);
}

/* A scene file with every shape kind (sphere, triangle, mesh, quad, box,
 * disc, cylinder, plane), an area light and a semi-transparent two-surface
 * volume, so shadow rays, reflection and layers all go through the backend.
 * Written into a folder of the case's own (dir): ctest runs the cases side
 * by side in one working directory, and one case rewriting the files
 * another is reading made it read an empty mesh. */
static const char *all_kinds_file(const char *dir)
{
    static char path[3][64];
    const char *names[3] = {"quad.obj", "vol.raw", "all.json"};
    for (int k = 0; k < 3; k++) snprintf(path[k], sizeof path[k], "%s/%s", dir, names[k]);
    mkdir(dir, 0755);
    write_text(path[0], "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n");
    FILE *f = fopen(path[1], "wb");
    /* a ball of rising values: isosurfaces are nested spheres */
    for (int z = 0; z < 12; z++)
        for (int y = 0; y < 12; y++)
            for (int x = 0; x < 12; x++) {
                double d = sqrt((x - 5.5) * (x - 5.5) + (y - 5.5) * (y - 5.5) + (z - 5.5) * (z - 5.5));
                fputc(d > 6 ? 0 : (int)(255 - 40 * d), f);
            }
    fclose(f);
    write_text(path[2],
               "{\n"
               "  \"camera\": {\"eye\": [1, 3, 11], \"look\": [0.5, 0.8, 0], \"up\": [0, 1, 0], \"fov\": 55},\n"
               "  \"render\": {\"spp\": 2, \"max_depth\": 3, \"background\": [0.1, 0.2, 0.3]},\n"
               "  \"materials\": {\"m\": {\"type\": \"metal\", \"specular\": [0.9, 0.9, 0.9]},\n"
               "                 \"p\": {\"type\": \"phong\", \"color\": [1, 0.3, 0.1], \"shininess\": 80},\n"
               "                 \"g\": {\"type\": \"dielectric\", \"ior\": 1.4}},\n"
               "  \"lights\": [{\"type\": \"point\", \"position\": [0, 6, 2]},\n"
               "             {\"type\": \"sphere\", \"position\": [-3, 5, 4], \"radius\": 0.5, \"samples\": 2}],\n"
               "  \"objects\": [\n"
               "    {\"type\": \"sphere\", \"center\": [0, 1, 0], \"radius\": 1, \"material\": \"m\"},\n"
               "    {\"type\": \"sphere\", \"center\": [2.2, 0.8, 1.5], \"radius\": 0.7, \"material\": \"g\"},\n"
               "    {\"type\": \"plane\", \"point\": [0, 0, 0], \"normal\": [0, 1, 0]},\n"
               "    {\"type\": \"quad\", \"corner\": [-4, 0, -2], \"edge1\": [3, 0, 0], \"edge2\": [0, 3, 0], \"material\": \"p\"},\n"
               "    {\"type\": \"box\", \"min\": [1, 0, -1], \"max\": [2, 1.5, 0]},\n"
               "    {\"type\": \"disc\", \"center\": [-1.5, 0.05, 2], \"normal\": [0, 1, 0.3], \"radius\": 0.8, \"material\": \"p\"},\n"
               "    {\"type\": \"cylinder\", \"base\": [3, 0, -1], \"top\": [3, 2, -1], \"radius\": 0.3},\n"
               "    {\"type\": \"triangle\", \"v0\": [-3, 0, 1], \"v1\": [-2, 0, 1], \"v2\": [-3, 1.5, 1], \"material\": \"p\"},\n"
               "    {\"type\": \"mesh\", \"file\": \"quad.obj\", \"material\": \"p\",\n"
               "     \"transform\": {\"translate\": [4, 0, 1], \"scale\": 1.5}},\n"
               "    {\"type\": \"volume\", \"file\": \"vol.raw\", \"dims\": [12, 12, 12], \"voxel_type\": \"u8\",\n"
               "     \"origin\": [-2.5, 0.2, 2.5], \"spacing\": [0.15, 0.15, 0.15], \"iso\": [60.5, 160.5],\n"
               "     \"iso_opacity\": [0.5, 1], \"iso_color\": [[1, 0.8, 0.6], [0.2, 0.9, 0.3]]}\n"
               "  ]\n"
               "}\n");
    return path[2];
}

typedef struct image {
    uint8_t rgba[4 * W * H];
    float depth[W * H];
} image;

/* Renders `scene_file` (NULL: the default room) through `accel`. */
static int render(const char *scene_file, rtrt_accel_kind accel, int threads, rtrt_schedule sched,
                  rtrt_shade_mode shade, const rtrt_camera *cam, image *out)
{
    rtrt_context *ctx;
    rtrt_scene *s = NULL;
    rtrt_renderer *r = NULL;
    if (rtrt_context_create(&(rtrt_context_desc){threads, 0}, &ctx)) return -1;
    rtrt_scene_settings set;
    rtrt_status st;
    rtrt_camera c = cam ? *cam : room_view;
    int spp = 2;
    if (scene_file) {
        rtrt_scene_load_desc d = {.override_accel = 1, .accel = accel};
        st = rtrt_scene_load_with(ctx, scene_file, &d, &s, &set);
        if (!st && !cam) c = set.camera;
        if (!st) spp = set.spp;
    } else {
        st = rtrt_scene_create_default(ctx, &s);
        if (!st) st = rtrt_scene_set_accel(s, accel);
    }
    if (!st) CHECK(rtrt_scene_accel(s) == accel, "the scene traces through %s", rtrt_accel_name(rtrt_scene_accel(s)));
    if (!st) st = rtrt_renderer_create(ctx, s, W, H, &r);
    rtrt_frame_desc f = {c, sched, 0, 0, spp, 0, RTRT_AOV_DEPTH, 0, shade};
    if (!st) st = rtrt_render_frame(r, &f);
    if (!st) {
        rtrt_renderer_read_rgba(r, out->rgba);
        st = rtrt_renderer_read_aov(r, RTRT_AOV_DEPTH, out->depth);
    }
    if (st) fprintf(stderr, "render %s (%s): %s\n", scene_file ? scene_file : "room", rtrt_accel_name(accel),
                    rtrt_context_last_error(ctx));
    rtrt_renderer_destroy(r);
    rtrt_scene_destroy(s);
    rtrt_context_destroy(ctx);
    return st ? -1 : 0;
}

/* Threads 1, 2, 3 under linear, static and fixed:3: one image each backend. */
static void same_for_threads_and_schedules(const char *file, rtrt_accel_kind accel, rtrt_shade_mode shade)
{
    static image ref, img;
    const char *what = file ? file : "room";
    CHECK(render(file, accel, 1, (rtrt_schedule){RTRT_SCHEDULE_LINEAR, 0}, shade, NULL, &ref) == 0, "%s renders", what);
    static const rtrt_schedule scheds[] = {{RTRT_SCHEDULE_LINEAR, 0}, {RTRT_SCHEDULE_STATIC, 0}, {RTRT_SCHEDULE_FIXED, 3}};
    for (int t = 1; t <= 3; t++)
        for (int k = 0; k < 3; k++) {
            if (t == 1 && k == 0) continue;
            char name[32];
            rtrt_schedule_name(scheds[k], name, sizeof name);
            int rc = render(file, accel, t, scheds[k], shade, NULL, &img);
            CHECK(rc == 0 && memcmp(ref.rgba, img.rgba, sizeof ref.rgba) == 0 &&
                      memcmp(ref.depth, img.depth, sizeof ref.depth) == 0,
                  "%s, %s, %s shading: %d threads, schedule %s differ from 1 thread, linear", what,
                  rtrt_accel_name(accel), rtrt_shade_mode_name(shade), t, name);
        }
}

static void test_determinism(void)
{
    const char *file = all_kinds_file("embree_case_determinism");
    for (int a = 0; a < RTRT_ACCEL_COUNT; a++) {
        same_for_threads_and_schedules(NULL, (rtrt_accel_kind)a, RTRT_SHADE_FULL);
        same_for_threads_and_schedules(file, (rtrt_accel_kind)a, RTRT_SHADE_FULL);
    }
    same_for_threads_and_schedules(file, RTRT_ACCEL_EMBREE, RTRT_SHADE_EYELIGHT);
}

/* The tolerance at the top of the file, on one case. */
static void agree(const char *file, const rtrt_camera *cam, rtrt_shade_mode shade, const char *what)
{
    static image a, b;
    rtrt_schedule lin = {RTRT_SCHEDULE_LINEAR, 0};
    if (render(file, RTRT_ACCEL_BVH, 2, lin, shade, cam, &a) || render(file, RTRT_ACCEL_EMBREE, 2, lin, shade, cam, &b)) {
        CHECK(0, "%s: renders", what);
        return;
    }
    int close = 0, hit_miss = 0, both = 0, depth_close = 0, maxd = 0;
    double worst_rel = 0;
    for (int i = 0; i < W * H; i++) {
        int d = 0;
        for (int c = 0; c < 3; c++) {
            int e = abs((int)a.rgba[4 * i + c] - (int)b.rgba[4 * i + c]);
            d = e > d ? e : d;
        }
        maxd = d > maxd ? d : maxd;
        close += d <= AGREE_LEVELS;
        int ha = isfinite(a.depth[i]), hb = isfinite(b.depth[i]);
        if (ha != hb) {
            hit_miss++;
            continue;
        }
        if (!ha) continue;
        both++;
        double rel = fabs((double)a.depth[i] - b.depth[i]) / fmax(fabs((double)a.depth[i]), 1e-30);
        depth_close += rel <= AGREE_DEPTH_REL;
        if (rel <= AGREE_DEPTH_REL && rel > worst_rel) worst_rel = rel;
    }
    printf("  %s: %.2f %% of pixels within %d/255 (max difference %d), hit/miss differ on %d, "
           "%.2f %% of %d hits within %g relative depth\n",
           what, 100.0 * close / (W * H), AGREE_LEVELS, maxd, hit_miss, both ? 100.0 * depth_close / both : 100.0, both,
           AGREE_DEPTH_REL);
    CHECK(close >= AGREE_PIXELS * W * H, "%s: only %d of %d pixels within %d/255", what, close, W * H, AGREE_LEVELS);
    CHECK(hit_miss <= (1 - AGREE_PIXELS) * W * H, "%s: hit and miss differ on %d pixels", what, hit_miss);
    CHECK(both > 0 && depth_close >= AGREE_PIXELS * both, "%s: only %d of %d hit distances within %g", what, depth_close,
          both, AGREE_DEPTH_REL);
}

static void test_backends_agree(void)
{
    const char *file = all_kinds_file("embree_case_agree");
    agree(NULL, &room_view, RTRT_SHADE_FULL, "room");
    agree(NULL, &room_view2, RTRT_SHADE_FULL, "room, second view");
    agree(file, NULL, RTRT_SHADE_FULL, "every kind and a volume");
    static const rtrt_camera other = {{-6, 2, -5}, {0.5f, 0.8f, 0.5f}, {0, 1, 0}, 50};
    agree(file, &other, RTRT_SHADE_FULL, "every kind, second view");
    agree(file, NULL, RTRT_SHADE_EYELIGHT, "every kind, eyelight");
}

/* sRGB byte of a linear value, as the library writes one. */
static int srgb8(double c)
{
    c = c < 0 ? 0 : c > 1 ? 1 : c;
    double s = c <= 0.0031308 ? 12.92 * c : 1.055 * pow(c, 1.0 / 2.4) - 0.055;
    return (int)(s * 255.0 + 0.5);
}

/* A unit sphere at the origin seen head-on from z = 4: white in the centre,
 * |cos| of normal and ray everywhere (the analytic hit of each pixel's
 * ray), black where the rays miss; the same through either backend. */
static void eyelight_sphere(rtrt_accel_kind accel)
{
    enum { N = 65 };
    rtrt_context *ctx;
    rtrt_scene *s;
    rtrt_renderer *r;
    rtrt_context_create(&(rtrt_context_desc){2, 0}, &ctx);
    rtrt_scene_create(ctx, &s);
    rtrt_scene_set_accel(s, accel);
    uint32_t mat;
    rtrt_material m = RTRT_DEFAULT_MATERIAL;
    rtrt_scene_add_material(s, &m, &mat);
    CHECK(rtrt_scene_add_sphere(s, (rtrt_vec3){0, 0, 0}, 1.0f, mat) == RTRT_OK, "sphere: %s", rtrt_context_last_error(ctx));
    rtrt_scene_set_background(s, (rtrt_vec3){0.5f, 0.5f, 0.5f}); /* eyelight shows black regardless */
    CHECK(rtrt_scene_commit(s) == RTRT_OK, "commit: %s", rtrt_context_last_error(ctx));
    rtrt_renderer_create(ctx, s, N, N, &r);
    const float fov = 40.0f;
    rtrt_frame_desc f = {{{0, 0, 4}, {0, 0, 0}, {0, 1, 0}, fov}, {RTRT_SCHEDULE_LINEAR, 0}};
    f.shade = RTRT_SHADE_EYELIGHT;
    CHECK(rtrt_render_frame(r, &f) == RTRT_OK, "render: %s", rtrt_context_last_error(ctx));
    static uint8_t img[4 * N * N];
    rtrt_renderer_read_rgba(r, img);
    rtrt_frame_stats fs;
    rtrt_renderer_stats(r, &fs);
    CHECK(fs.rays == (uint64_t)N * N, "eyelight traces primary rays only: %llu rays for %d pixels",
          (unsigned long long)fs.rays, N * N);
    const uint8_t *centre = img + 4 * (N / 2 * N + N / 2);
    CHECK(centre[0] >= 254 && centre[1] == centre[0] && centre[2] == centre[0], "centre is %d,%d,%d, not white",
          centre[0], centre[1], centre[2]);
    double th = tan(fov * 0.5 * M_PI / 180.0);
    int bad = 0, hits = 0, worst = 0;
    for (int y = 0; y < N; y++)
        for (int x = 0; x < N; x++) {
            double sx = (2.0 * (x + 0.5) / N - 1.0) * th, sy = (1.0 - 2.0 * (y + 0.5) / N) * th;
            double d[3] = {sx, sy, -1.0}, len = sqrt(sx * sx + sy * sy + 1.0);
            for (int k = 0; k < 3; k++) d[k] /= len;
            /* |o + t d| = 1 with o = (0, 0, 4) */
            double b = 4.0 * d[2], c = 16.0 - 1.0, disc = b * b - c;
            const uint8_t *p = img + 4 * (y * N + x);
            int want;
            if (disc < 0) {
                want = 0;
            } else {
                double t = -b - sqrt(disc);
                double n[3] = {t * d[0], t * d[1], 4.0 + t * d[2]};
                want = srgb8(fabs(n[0] * d[0] + n[1] * d[1] + n[2] * d[2]));
                hits++;
            }
            /* the silhouette's pixels may fall either way; elsewhere the table's rounding */
            if (disc >= 0 && disc < 0.02) continue;
            int e = abs((int)p[0] - want);
            worst = e > worst ? e : worst;
            bad += e > 1 || p[1] != p[0] || p[2] != p[0];
        }
    CHECK(hits > N * N / 4, "the sphere covers %d pixels", hits);
    CHECK(bad == 0, "%s: %d pixels differ from the analytic |cos| by more than 1/255 (worst %d)", rtrt_accel_name(accel),
          bad, worst);
    rtrt_renderer_destroy(r);
    rtrt_scene_destroy(s);
    rtrt_context_destroy(ctx);
}

static void test_eyelight(void)
{
    for (int a = 0; a < RTRT_ACCEL_COUNT; a++)
        if (rtrt_accel_available((rtrt_accel_kind)a)) eyelight_sphere((rtrt_accel_kind)a);
    CHECK(rtrt_shade_mode_name(RTRT_SHADE_COUNT) == NULL, "no name outside the enum");
    rtrt_shade_mode m;
    CHECK(rtrt_shade_mode_parse("eyelight", &m) == RTRT_OK && m == RTRT_SHADE_EYELIGHT, "eyelight parses");
    CHECK(rtrt_shade_mode_parse("eye", &m) != RTRT_OK, "eye is refused");
}

/* A scene file's "render": {"accel"}: honoured, overridden by the loader's
 * caller, refused with file:line when unknown (or not in this build). */
static void test_scene_accel(void)
{
    mkdir("embree_case", 0755);
    write_text("embree_case/accel.json", "{\n  \"render\": {\"accel\": \"embree\"},\n"
                                         "  \"objects\": [{\"type\": \"sphere\", \"center\": [0, 0, 0], \"radius\": 1}]\n}\n");
    write_text("embree_case/bad.json", "{\n  \"render\": {\"size\": [8, 8],\n             \"accel\": \"kdtree\"},\n"
                                       "  \"objects\": [{\"type\": \"sphere\", \"center\": [0, 0, 0], \"radius\": 1}]\n}\n");
    rtrt_context *ctx;
    rtrt_context_create(&(rtrt_context_desc){1, 0}, &ctx);
    rtrt_scene *s = NULL;
    rtrt_scene_settings set;
    rtrt_status st = rtrt_scene_load(ctx, "embree_case/accel.json", &s, &set);
    if (rtrt_accel_available(RTRT_ACCEL_EMBREE)) {
        CHECK(st == RTRT_OK, "accel.json loads: %s", rtrt_context_last_error(ctx));
        CHECK(s && rtrt_scene_accel(s) == RTRT_ACCEL_EMBREE, "the file's accel is honoured");
        CHECK(set.accel == RTRT_ACCEL_EMBREE, "settings say embree (%d)", set.accel);
    } else {
        CHECK(st != RTRT_OK && strstr(rtrt_context_last_error(ctx), "accel.json:2:") &&
                  strstr(rtrt_context_last_error(ctx), "not available"),
              "without Embree the file's embree is refused with file:line: %s", rtrt_context_last_error(ctx));
    }
    rtrt_scene_destroy(s);
    s = NULL;
    rtrt_scene_load_desc d = {.override_accel = 1, .accel = RTRT_ACCEL_BVH};
    st = rtrt_scene_load_with(ctx, "embree_case/accel.json", &d, &s, &set);
    CHECK(st == RTRT_OK && rtrt_scene_accel(s) == RTRT_ACCEL_BVH, "the caller's bvh stands over the file's: %s",
          rtrt_context_last_error(ctx));
    rtrt_scene_destroy(s);
    s = NULL;
    st = rtrt_scene_load(ctx, "embree_case/bad.json", &s, &set);
    const char *e = rtrt_context_last_error(ctx);
    CHECK(st == RTRT_ERR_PARSE && s == NULL, "an unknown accel is a parse error (%d)", st);
    CHECK(strstr(e, "embree_case/bad.json:3:") && strstr(e, "kdtree") && strstr(e, "bvh"),
          "the error names file:line, the value and the choices: %s", e);
    /* the room keeps a backend the build lacks out */
    rtrt_scene_create_default(ctx, &s);
    st = rtrt_scene_set_accel(s, RTRT_ACCEL_EMBREE);
    CHECK((st == RTRT_OK) == rtrt_accel_available(RTRT_ACCEL_EMBREE), "set_accel(embree) %d", st);
    CHECK(rtrt_scene_set_accel(s, RTRT_ACCEL_COUNT) == RTRT_ERR_INVALID_ARGUMENT, "an accel outside the enum");
    CHECK(rtrt_scene_set_accel(s, RTRT_ACCEL_BVH) == RTRT_OK && rtrt_scene_accel(s) == RTRT_ACCEL_BVH, "back to bvh");
    rtrt_scene_destroy(s);
    rtrt_context_destroy(ctx);
    rtrt_accel_kind k;
    CHECK(rtrt_accel_parse("embree", &k) == RTRT_OK && k == RTRT_ACCEL_EMBREE, "embree parses");
    CHECK(rtrt_accel_parse("EMBREE", &k) != RTRT_OK && rtrt_accel_name(RTRT_ACCEL_COUNT) == NULL, "names are exact");
    CHECK(rtrt_accel_available(RTRT_ACCEL_BVH), "the BVH is always there");
#ifdef RTRT_TEST_HAVE_EMBREE
    CHECK(rtrt_accel_available(RTRT_ACCEL_EMBREE), "built with Embree: the backend is available");
#else
    CHECK(!rtrt_accel_available(RTRT_ACCEL_EMBREE), "built without Embree: the backend says so");
#endif
}

TEST_MAIN({"determinism", test_determinism}, {"agree", test_backends_agree}, {"eyelight", test_eyelight},
          {"scene_accel", test_scene_accel})
