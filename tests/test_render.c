/* test_render.c — the frame engine end to end: identical images for any
 * thread count and schedule (in a scene that draws random numbers), every
 * tile rendered exactly once, the double buffer returns each frame's own
 * image, accumulation equals spp. */
#include <time.h>

#include "check.h"
#include "rtrt.h"

#define W 100 /* not a multiple of 32 or 4: partial tiles on both edges */
#define H 70

static const rtrt_camera cam0 = {{3.9f, 2.2f, 4.5f}, {-0.5f, 1.1f, -1.0f}, {0, 1, 0}, 50.0f};
static const rtrt_camera cam1 = {{-3.0f, 3.0f, 3.0f}, {0.5f, 1.0f, -0.5f}, {0, 1, 0}, 60.0f};

/* The default room with a renderer of W x H on `threads` workers. */
typedef struct room {
    rtrt_context *ctx;
    rtrt_scene *s;
    rtrt_renderer *r;
} room;

static room room_open(int threads)
{
    room m;
    rtrt_context_create(&(rtrt_context_desc){threads, 0}, &m.ctx);
    rtrt_scene_create_default(m.ctx, &m.s);
    rtrt_renderer_create(m.ctx, m.s, W, H, &m.r);
    return m;
}

static void room_close(room *m)
{
    rtrt_renderer_destroy(m->r);
    rtrt_scene_destroy(m->s);
    rtrt_context_destroy(m->ctx);
}

static uint8_t *render(int threads, rtrt_schedule sched, rtrt_camera cam, int spp)
{
    room m = room_open(threads);
    rtrt_frame_desc f = {cam, sched, 0, 0, spp, 0, 0, 0};
    uint8_t *img = malloc(4 * W * H);
    if (rtrt_render_frame(m.r, &f) == RTRT_OK)
        rtrt_renderer_read_rgba(m.r, img);
    else {
        free(img);
        img = NULL;
    }
    room_close(&m);
    return img;
}

/* An image with real content: many distinct colours, no pixel left unset. */
static void check_content(const uint8_t *img, const char *what)
{
    int colours = 0, unset = 0;
    static unsigned char seen[1 << 15];
    memset(seen, 0, sizeof seen);
    for (int i = 0; i < W * H; i++) {
        const uint8_t *p = img + 4 * i;
        unsigned key = (unsigned)(p[0] >> 3) << 10 | (unsigned)(p[1] >> 3) << 5 | (unsigned)(p[2] >> 3);
        colours += !seen[key];
        seen[key] = 1;
        unset += p[3] != 255;
    }
    CHECK(unset == 0, "%s: %d pixels never written", what, unset);
    CHECK(colours > 60, "%s: only %d distinct colours: an empty or flat image", what, colours);
}

/* A scene that draws per-pixel random numbers everywhere: a ball light
 * and a rectangle light (jittered shadow rays), rough metal (a jittered
 * reflection lobe) and 4 jittered samples a pixel. */
static rtrt_renderer *noisy_open(rtrt_context **ctx, rtrt_scene **s, int threads, float roughness)
{
    rtrt_context_create(&(rtrt_context_desc){threads, 0}, ctx);
    rtrt_scene_create(*ctx, s);
    uint32_t floor, metal, red;
    rtrt_material mf = {RTRT_MATERIAL_DIFFUSE, {0.7f, 0.7f, 0.6f}, {0, 0, 0}, 0};
    rtrt_material mm = {RTRT_MATERIAL_METAL, {0, 0, 0}, {0.9f, 0.8f, 0.6f}, 0, 0, {0, 0, 0}, roughness};
    rtrt_material mr = {RTRT_MATERIAL_PHONG, {0.8f, 0.2f, 0.1f}, {0.5f, 0.5f, 0.5f}, 40};
    rtrt_scene_add_material(*s, &mf, &floor);
    rtrt_scene_add_material(*s, &mm, &metal);
    rtrt_scene_add_material(*s, &mr, &red);
    rtrt_scene_add_plane(*s, (rtrt_vec3){0, 0, 0}, (rtrt_vec3){0, 1, 0}, floor);
    rtrt_scene_add_sphere(*s, (rtrt_vec3){0, 1, 0}, 1, metal);
    rtrt_scene_add_sphere(*s, (rtrt_vec3){-1.8f, 0.6f, 0.8f}, 0.6f, red);
    rtrt_scene_add_box(*s, (rtrt_vec3){1.2f, 0, -1.2f}, (rtrt_vec3){2.2f, 1.4f, -0.2f}, red);
    rtrt_light ball = {RTRT_LIGHT_SPHERE, {2, 4, 2}, {0, 0, 0}, {0.8f, 0.8f, 0.7f}, 0, 0, 0.7f, {0, 0, 0}, {0, 0, 0}, 3};
    rtrt_light rect = {RTRT_LIGHT_RECT,  {-3, 3.5f, -2}, {0, 0, 0}, {0.5f, 0.6f, 0.8f}, 0, 0, 0,
                       {1.5f, 0, 0},     {0, 0, 1.5f},   2};
    rtrt_scene_add_light(*s, &ball);
    rtrt_scene_add_light(*s, &rect);
    rtrt_ambient amb = {{0.15f, 0.15f, 0.2f}, {0.05f, 0.05f, 0.05f}, {0, 1, 0}};
    rtrt_scene_set_ambient(*s, &amb);
    rtrt_scene_set_background(*s, (rtrt_vec3){0.3f, 0.4f, 0.6f});
    rtrt_scene_commit(*s);
    rtrt_renderer *r = NULL;
    rtrt_renderer_create(*ctx, *s, W, H, &r);
    return r;
}

static uint8_t *render_noisy(int threads, rtrt_schedule sched, int spp, float roughness)
{
    rtrt_context *ctx;
    rtrt_scene *s;
    rtrt_renderer *r = noisy_open(&ctx, &s, threads, roughness);
    static const rtrt_camera cam = {{0.4f, 2.0f, 4.2f}, {0, 0.8f, 0}, {0, 1, 0}, 50.0f};
    rtrt_frame_desc f = {cam, sched, 0, 0, spp, 0, 0, 0};
    uint8_t *img = malloc(4 * W * H);
    if (!r || rtrt_render_frame(r, &f) != RTRT_OK) {
        free(img);
        img = NULL;
    } else {
        rtrt_renderer_read_rgba(r, img);
    }
    rtrt_renderer_destroy(r);
    rtrt_scene_destroy(s);
    rtrt_context_destroy(ctx);
    return img;
}

static int distinct_rgb(const uint8_t *img)
{
    /* exact 24-bit colours: noise gives many */
    static unsigned char seen[1 << 21];
    memset(seen, 0, sizeof seen);
    int n = 0;
    for (int i = 0; i < W * H; i++) {
        unsigned key = (unsigned)img[4 * i] << 16 | (unsigned)img[4 * i + 1] << 8 | img[4 * i + 2];
        n += !(seen[key >> 3] & (1u << (key & 7)));
        seen[key >> 3] |= (unsigned char)(1u << (key & 7));
    }
    return n;
}

static void test_determinism(void)
{
    const rtrt_schedule linear = {RTRT_SCHEDULE_LINEAR, 0};
    uint8_t *ref = render_noisy(1, linear, 4, 0.35f);
    CHECK(ref != NULL, "render");
    if (!ref) return;
    check_content(ref, "1 thread");
    int distinct = distinct_rgb(ref);
    CHECK(distinct > 1500, "only %d distinct colours in %d pixels: the noisy scene is not noisy", distinct, W * H);
    /* the scene really consumes random numbers: fewer samples, or a smooth
     * mirror, change many pixels */
    uint8_t *one = render_noisy(1, linear, 1, 0.35f), *mirror = render_noisy(1, linear, 4, 0.0f);
    int d_spp = 0, d_rough = 0;
    for (int i = 0; i < W * H; i++) {
        d_spp += memcmp(one + 4 * i, ref + 4 * i, 3) != 0;
        d_rough += memcmp(mirror + 4 * i, ref + 4 * i, 3) != 0;
    }
    CHECK(d_spp > W * H / 4, "spp 1 and spp 4 differ in only %d pixels", d_spp);
    CHECK(d_rough > W * H / 20, "rough and mirror metal differ in only %d pixels", d_rough);
    printf("  %d distinct colours; spp 1 changes %d pixels, a mirror %d\n", distinct, d_spp, d_rough);
    free(one);
    free(mirror);
    /* every thread count with every schedule: bit-identical */
    const int threads[] = {1, 2, 5};
    const rtrt_schedule scheds[] = {{RTRT_SCHEDULE_LINEAR, 0}, {RTRT_SCHEDULE_LINEAR, 2}, {RTRT_SCHEDULE_FIXED, 1},
                                    {RTRT_SCHEDULE_FIXED, 3},  {RTRT_SCHEDULE_FIXED, 8},  {RTRT_SCHEDULE_STATIC, 0}};
    const char *names[] = {"linear", "linear:2", "fixed:1", "fixed:3", "fixed:8", "static"};
    int nsched = (int)(sizeof scheds / sizeof scheds[0]);
    for (int t = 0; t < 3; t++)
        for (int k = 0; k < nsched; k++) {
            if (t == 0 && k == 0) continue; /* the reference itself */
            uint8_t *img = render_noisy(threads[t], scheds[k], 4, 0.35f);
            int differ = 0;
            if (img)
                for (int i = 0; i < 4 * W * H; i++) differ += img[i] != ref[i];
            CHECK(img && differ == 0, "%d threads, schedule %s: %d bytes differ from 1 thread, linear", threads[t],
                  names[k], img ? differ : -1);
            free(img);
        }
    /* a different camera must give a different image: the comparison above can fail */
    uint8_t *other = render(2, scheds[0], cam1, 1);
    CHECK(other && memcmp(other, ref, 4 * W * H) != 0, "another camera gave the same image");
    free(other);
    free(ref);
}

static void test_tiles_once(void)
{
    room m = room_open(3);
    rtrt_context *ctx = m.ctx;
    (void)ctx;
    rtrt_renderer *r = m.r;
    int tx, ty;
    rtrt_renderer_tile_grid(r, &tx, &ty);
    CHECK(tx == 4 && ty == 18, "tile grid %dx%d", tx, ty);
    const rtrt_schedule scheds[] = {{RTRT_SCHEDULE_LINEAR, 0}, {RTRT_SCHEDULE_FIXED, 5}, {RTRT_SCHEDULE_STATIC, 0}};
    for (int k = 0; k < 3; k++) {
        rtrt_frame_desc f = {cam0, scheds[k], 0, 0, 1, 0, 0, 0};
        CHECK(rtrt_render_frame(r, &f) == RTRT_OK, "frame");
        rtrt_frame_stats st;
        rtrt_renderer_stats(r, &st);
        int *count = calloc((size_t)(tx * ty), sizeof *count);
        for (int j = 0; j < st.job_count; j++)
            for (uint32_t i = 0; i < st.jobs[j].tile_count; i++) count[st.jobs[j].first_tile + i * st.jobs[j].stride]++;
        int bad = 0;
        for (int i = 0; i < tx * ty; i++) bad += count[i] != 1;
        CHECK(bad == 0, "schedule %d: %d tiles not rendered exactly once", k, bad);
        /* one worker's jobs never overlap in time */
        int overlap = 0;
        for (int a = 0; a < st.job_count; a++)
            for (int b = a + 1; b < st.job_count; b++)
                if (st.jobs[a].worker == st.jobs[b].worker && st.jobs[a].start_ns < st.jobs[b].end_ns &&
                    st.jobs[b].start_ns < st.jobs[a].end_ns)
                    overlap++;
        CHECK(overlap == 0, "schedule %d: %d overlapping job pairs", k, overlap);
        uint64_t busy = 0;
        for (int w = 0; w < st.threads; w++) busy += st.busy_ns[w];
        CHECK(st.rays >= (uint64_t)(W * H) && busy > 0 && st.frame_ns > 0, "figures: rays %llu",
              (unsigned long long)st.rays);
        free(count);
    }
    room_close(&m);
}

static void test_double_buffer(void)
{
    uint8_t *a = render(2, (rtrt_schedule){RTRT_SCHEDULE_LINEAR, 0}, cam0, 1);
    uint8_t *b = render(2, (rtrt_schedule){RTRT_SCHEDULE_LINEAR, 0}, cam1, 1);
    room m = room_open(2);
    rtrt_context *ctx = m.ctx;
    (void)ctx;
    rtrt_renderer *r = m.r;
    uint8_t *img = malloc(4 * W * H);
    rtrt_frame_desc f = {cam0, {RTRT_SCHEDULE_LINEAR, 0}, 0, 0, 1, 0, 0, 0};
    /* pipelined: frame k is read while frame k+1 renders */
    for (int k = 0; k < 6; k++) {
        f.camera = k % 2 ? cam1 : cam0;
        rtrt_renderer_submit(r, &f);
        if (k > 0) {
            rtrt_renderer_read_rgba(r, img);
            CHECK(memcmp(img, (k - 1) % 2 ? b : a, 4 * W * H) == 0, "frame %d read while %d renders differs", k - 1, k);
        }
    }
    rtrt_renderer_finish(r);
    rtrt_renderer_read_rgba(r, img);
    CHECK(memcmp(img, b, 4 * W * H) == 0, "last frame differs");
    /* resizing keeps going */
    CHECK(rtrt_renderer_resize(r, 37, 9) == RTRT_OK && rtrt_render_frame(r, &f) == RTRT_OK, "resize");
    free(img);
    free(a);
    free(b);
    room_close(&m);
}

static void test_accumulate(void)
{
    uint8_t *one = render(2, (rtrt_schedule){RTRT_SCHEDULE_LINEAR, 0}, cam0, 4);
    room m = room_open(2);
    rtrt_context *ctx = m.ctx;
    (void)ctx;
    rtrt_renderer *r = m.r;
    rtrt_frame_desc f = {cam0, {RTRT_SCHEDULE_FIXED, 2}, 0, 0, 1, 0, 0, 0};
    for (int k = 0; k < 4; k++) {
        f.accumulate = k > 0;
        rtrt_render_frame(r, &f);
    }
    uint8_t *img = malloc(4 * W * H);
    rtrt_renderer_read_rgba(r, img);
    CHECK(one && memcmp(img, one, 4 * W * H) == 0, "4 accumulated frames differ from --spp 4");
    uint8_t *single = render(2, (rtrt_schedule){RTRT_SCHEDULE_LINEAR, 0}, cam0, 1);
    int differ = 0;
    for (int i = 0; i < 4 * W * H; i++) differ += img[i] != single[i];
    CHECK(differ > 100, "jittered samples changed only %d bytes: anti-aliasing did nothing", differ);
    free(single);
    free(img);
    free(one);
    room_close(&m);
}

static void test_errors(void)
{
    rtrt_context *ctx;
    CHECK(rtrt_context_create(&(rtrt_context_desc){2000, 0}, &ctx) == RTRT_ERR_INVALID_ARGUMENT, "2000 threads");
    rtrt_context_create(&(rtrt_context_desc){2, 0}, &ctx);
    rtrt_scene *s;
    rtrt_scene_create(ctx, &s);
    rtrt_renderer *r;
    CHECK(rtrt_renderer_create(ctx, s, 10, 10, &r) == RTRT_ERR_INVALID_ARGUMENT, "uncommitted scene");
    CHECK(rtrt_scene_add_sphere(s, (rtrt_vec3){0, 0, 0}, 1, 7) == RTRT_ERR_INVALID_ARGUMENT &&
              strstr(rtrt_context_last_error(ctx), "material 7"),
          "bad material: '%s'", rtrt_context_last_error(ctx));
    rtrt_scene_commit(s);
    CHECK(rtrt_renderer_create(ctx, s, 0, 10, &r) == RTRT_ERR_INVALID_ARGUMENT, "zero width");
    CHECK(rtrt_renderer_create(ctx, s, 10, 10, &r) == RTRT_OK, "create");
    rtrt_frame_desc f = {{{0, 0, 0}, {0, 0, 0}, {0, 1, 0}, 50}, {RTRT_SCHEDULE_LINEAR, 0}, 0, 0, 1, 0, 0, 0};
    CHECK(rtrt_render_frame(r, &f) == RTRT_ERR_INVALID_ARGUMENT && strstr(rtrt_context_last_error(ctx), "camera"),
          "degenerate camera");
    CHECK(rtrt_context_set_threads(ctx, 3) == RTRT_OK && rtrt_context_threads(ctx) == 3, "set threads");
    f.camera = cam0;
    CHECK(rtrt_render_frame(r, &f) == RTRT_OK, "render after changing threads");
    rtrt_renderer_destroy(r);
    rtrt_scene_destroy(s);
    rtrt_context_destroy(ctx);
}

static void test_frameless(void)
{
    room m = room_open(3);
    rtrt_context *ctx = m.ctx;
    (void)ctx;
    rtrt_renderer *r = m.r;
    rtrt_frame_desc f = {cam0, {RTRT_SCHEDULE_LINEAR, 0}, 0, 0, 1, 0, 0, 0};
    CHECK(rtrt_frameless_start(r, &f, 0.0f) == RTRT_OK, "start");
    CHECK(rtrt_render_frame(r, &f) == RTRT_ERR_INVALID_ARGUMENT, "framed submit refused while frameless runs");
    uint64_t t_in = rtrt_now_ns();
    uint64_t v = rtrt_frameless_update(r, &cam1);
    uint64_t seen = 0;
    for (int i = 0; i < 20000 && (seen = rtrt_frameless_seen_ns(r, v)) == 0; i++) {
        struct timespec ts = {0, 100000};
        nanosleep(&ts, NULL);
    }
    CHECK(seen >= t_in, "new camera never reached the pixels");
    /* wait until every worker has begun and finished a whole pass after the
     * update: the slowest must pass the fastest's count at the update by 2
     * (a starved worker leaves its pixels stale: that is frameless) */
    uint64_t least, start;
    rtrt_frameless_passes(r, &least, &start);
    for (int i = 0; i < 200000; i++) {
        uint64_t most;
        rtrt_frameless_passes(r, &least, &most);
        if (least >= start + 2) break;
        struct timespec ts = {0, 100000};
        nanosleep(&ts, NULL);
    }
    CHECK(least >= start + 2 && rtrt_frameless_pixels(r) >= 2 * (uint64_t)(W * H), "frameless workers stalled");
    uint8_t *img = malloc(4 * W * H);
    rtrt_frameless_read_rgba(r, img);
    check_content(img, "frameless");
    rtrt_frameless_stop(r);
    uint8_t *ref = render(1, (rtrt_schedule){RTRT_SCHEDULE_LINEAR, 0}, cam1, 1);
    int close = 0;
    for (int i = 0; i < 4 * W * H; i++) close += abs(img[i] - ref[i]) <= 40;
    /* later passes are jittered: most pixels near the framed image, not all equal */
    CHECK(close > 4 * W * H * 8 / 10, "frameless image far from the framed one (%d of %d bytes close)", close, 4 * W * H);
    CHECK(rtrt_render_frame(r, &f) == RTRT_OK, "framed rendering after stop");
    free(img);
    free(ref);
    room_close(&m);
}

TEST_MAIN({"determinism", test_determinism}, {"tiles_once", test_tiles_once}, {"double_buffer", test_double_buffer},
          {"accumulate", test_accumulate}, {"errors", test_errors},
          {"frameless", test_frameless})
