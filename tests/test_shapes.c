/* test_shapes.c — the shape list (RTRT_SHAPE_LIST) and what is generated
 * from it: rtrt_scene_add_shape builds the same scene as the per-kind calls
 * (same counts, bit-identical image), every kind is counted and hit, names
 * are distinct, and a kind outside the enum is refused. */
#include <math.h>

#include "check.h"
#include "rtrt.h"

#define W 96
#define H 72

/* One of each shape, placed apart in front of the camera. */
static const rtrt_shape shapes[] = {
    {.kind = RTRT_SHAPE_SPHERE, .sphere = {{-2.0f, 0.5f, 0}, 0.5f}},
    {.kind = RTRT_SHAPE_TRIANGLE, .triangle = {{-1.2f, 0, 0}, {-0.4f, 0, 0}, {-0.8f, 1.0f, 0}}},
    {.kind = RTRT_SHAPE_QUAD, .quad = {{-0.2f, 0, 0}, {0.6f, 0, 0}, {0, 0.8f, 0.1f}}},
    {.kind = RTRT_SHAPE_BOX, .box = {{0.6f, 0, -0.3f}, {1.1f, 0.6f, 0.2f}}},
    {.kind = RTRT_SHAPE_DISC, .disc = {{1.6f, 0.5f, 0}, {0, 0, 1}, 0.35f}},
    {.kind = RTRT_SHAPE_CYLINDER, .cylinder = {{2.3f, 0, 0}, {2.3f, 1.0f, 0}, 0.25f}},
    {.kind = RTRT_SHAPE_PLANE, .plane = {{0, -0.01f, 0}, {0, 1, 0}}},
};
#define SHAPES (sizeof shapes / sizeof shapes[0])

static rtrt_status add_by_kind(rtrt_scene *s, const rtrt_shape *sh, uint32_t mat)
{
    switch (sh->kind) {
    case RTRT_SHAPE_SPHERE: return rtrt_scene_add_sphere(s, sh->sphere.center, sh->sphere.radius, mat);
    case RTRT_SHAPE_TRIANGLE: return rtrt_scene_add_triangle(s, sh->triangle.v0, sh->triangle.v1, sh->triangle.v2, mat);
    case RTRT_SHAPE_QUAD: return rtrt_scene_add_quad(s, sh->quad.corner, sh->quad.edge1, sh->quad.edge2, mat);
    case RTRT_SHAPE_BOX: return rtrt_scene_add_box(s, sh->box.min, sh->box.max, mat);
    case RTRT_SHAPE_DISC: return rtrt_scene_add_disc(s, sh->disc.center, sh->disc.normal, sh->disc.radius, mat);
    case RTRT_SHAPE_CYLINDER:
        return rtrt_scene_add_cylinder(s, sh->cylinder.base, sh->cylinder.top, sh->cylinder.radius, mat);
    case RTRT_SHAPE_PLANE: return rtrt_scene_add_plane(s, sh->plane.point, sh->plane.normal, mat);
    default: return RTRT_ERR_INVALID_ARGUMENT;
    }
}

/* Renders the shapes, added one way or the other, with one material per shape. */
static int render(rtrt_context *ctx, int generic, uint8_t *img, rtrt_scene_counts *counts)
{
    rtrt_scene *s;
    if (rtrt_scene_create(ctx, &s)) return -1;
    int bad = 0;
    for (size_t i = 0; i < SHAPES; i++) {
        /* emissive: each shape shows exactly its own colour, unlit */
        rtrt_material m = {RTRT_MATERIAL_EMISSIVE, {0.1f + 0.12f * (float)i, 0.3f, 0.6f}};
        uint32_t mat;
        bad |= rtrt_scene_add_material(s, &m, &mat) != RTRT_OK;
        bad |= (generic ? rtrt_scene_add_shape(s, &shapes[i], mat) : add_by_kind(s, &shapes[i], mat)) != RTRT_OK;
    }
    rtrt_light l = {RTRT_LIGHT_POINT, {0, 4, 4}, {0, 0, 0}, {20, 20, 20}};
    bad |= rtrt_scene_add_light(s, &l) != RTRT_OK;
    bad |= rtrt_scene_commit(s) != RTRT_OK;
    rtrt_scene_count(s, counts);
    rtrt_renderer *r = NULL;
    if (!bad && rtrt_renderer_create(ctx, s, W, H, &r) == RTRT_OK) {
        rtrt_frame_desc f = {.camera = {{0, 1.2f, 5}, {0, 0.4f, 0}, {0, 1, 0}, 45}};
        bad |= rtrt_render_frame(r, &f) != RTRT_OK;
        rtrt_renderer_read_rgba(r, img);
    } else {
        bad = 1;
    }
    rtrt_renderer_destroy(r);
    rtrt_scene_destroy(s);
    return bad ? -1 : 0;
}

static void test_generic_equals_specific(void)
{
    rtrt_context *ctx;
    rtrt_context_desc cd = {2};
    CHECK(rtrt_context_create(&cd, &ctx) == RTRT_OK, "context");
    static uint8_t a[W * H * 4], b[W * H * 4];
    rtrt_scene_counts ca, cb;
    CHECK(render(ctx, 0, a, &ca) == 0, "per-kind calls: %s", rtrt_context_last_error(ctx));
    CHECK(render(ctx, 1, b, &cb) == 0, "rtrt_scene_add_shape: %s", rtrt_context_last_error(ctx));
    CHECK(memcmp(a, b, sizeof a) == 0, "the two scenes render differently");
    /* every kind counted once, through the fields the list generates */
    size_t want[] = {1, 1, 1, 1, 1, 1, 1};
    size_t got[] = {cb.spheres, cb.triangles, cb.quads, cb.boxes, cb.discs, cb.cylinders, cb.planes};
    for (int k = 0; k < RTRT_SHAPE_COUNT; k++) CHECK(got[k] == want[k], "%s: %zu counted", rtrt_shape_name(k), got[k]);
    CHECK(memcmp(&ca, &cb, sizeof ca) == 0, "counts differ between the two ways");
    /* every shape is seen: its colour (sRGB of the emitted value, within
     * one step) covers pixels of the image */
    int seen[SHAPES] = {0};
    for (size_t i = 0; i < SHAPES; i++) {
        float c = 0.1f + 0.12f * (float)i;
        int want = (int)lroundf(255.0f * (1.055f * powf(c, 1.0f / 2.4f) - 0.055f));
        for (int p = 0; p < W * H; p++) seen[i] += abs(b[4 * p] - want) <= 1 && abs(b[4 * p + 2] - 203) <= 1;
        CHECK(seen[i] > 10, "%s: only %d pixels of its colour", rtrt_shape_name(shapes[i].kind), seen[i]);
    }
    rtrt_context_destroy(ctx);
}

static void test_names_and_errors(void)
{
    for (int k = 0; k < RTRT_SHAPE_COUNT; k++) {
        CHECK(rtrt_shape_name(k) && *rtrt_shape_name(k), "kind %d has no name", k);
        for (int j = 0; j < k; j++) CHECK(strcmp(rtrt_shape_name(j), rtrt_shape_name(k)) != 0, "names %d and %d agree", j, k);
    }
    CHECK(rtrt_shape_name(RTRT_SHAPE_COUNT) == NULL && rtrt_shape_name((rtrt_shape_kind)-1) == NULL, "names outside the enum");
    CHECK(strcmp(rtrt_shape_name(RTRT_SHAPE_CYLINDER), "cylinder") == 0, "cylinder's name");
    rtrt_context *ctx;
    CHECK(rtrt_context_create(NULL, &ctx) == RTRT_OK, "context");
    rtrt_scene *s;
    CHECK(rtrt_scene_create(ctx, &s) == RTRT_OK, "scene");
    rtrt_shape bad = {.kind = RTRT_SHAPE_COUNT};
    CHECK(rtrt_scene_add_shape(s, &bad, 0) == RTRT_ERR_INVALID_ARGUMENT, "kind outside the enum accepted");
    CHECK(strstr(rtrt_context_last_error(ctx), "unknown shape kind") != NULL, "message: %s", rtrt_context_last_error(ctx));
    /* the generic call validates as the per-kind one does */
    rtrt_shape flat = {.kind = RTRT_SHAPE_SPHERE, .sphere = {{0, 0, 0}, -1.0f}};
    CHECK(rtrt_scene_add_shape(s, &flat, 0) == RTRT_ERR_INVALID_ARGUMENT, "negative radius accepted");
    rtrt_shape line = {.kind = RTRT_SHAPE_TRIANGLE, .triangle = {{0, 0, 0}, {1, 0, 0}, {NAN, 0, 0}}};
    CHECK(rtrt_scene_add_shape(s, &line, 0) == RTRT_ERR_INVALID_ARGUMENT, "non-finite triangle accepted");
    rtrt_scene_counts c;
    rtrt_scene_count(s, &c);
    CHECK(c.spheres == 0 && c.triangles == 0, "refused shapes were added");
    rtrt_scene_destroy(s);
    rtrt_context_destroy(ctx);
}

TEST_MAIN({"generic", test_generic_equals_specific}, {"names_errors", test_names_and_errors})
