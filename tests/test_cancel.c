/* test_cancel.c — rtrt_context_cancel through the library: a frame cancelled
 * mid-flight returns RTRT_ERR_CANCELLED for every schedule, the previous
 * whole image stays readable unchanged, progress moves for every schedule
 * (the static schedule once hung `rtrt render`), and after resume the next
 * frame is the same image as an uninterrupted one. */
#include <pthread.h>
#include <time.h>

#include "check.h"
#include "rtrt.h"

#define W 512
#define H 384

static const rtrt_camera cam = {{3.9f, 2.2f, 4.5f}, {-0.5f, 1.1f, -1.0f}, {0, 1, 0}, 50.0f};
static const rtrt_schedule schedules[] = {
    {RTRT_SCHEDULE_LINEAR, 0}, {RTRT_SCHEDULE_FIXED, 8}, {RTRT_SCHEDULE_STATIC, 0}};

static void sleep_ms(int ms)
{
    struct timespec ts = {ms / 1000, (long)(ms % 1000) * 1000000L};
    nanosleep(&ts, NULL);
}

/* The default room on `threads` workers, rendered at w x h. */
typedef struct room {
    rtrt_context *ctx;
    rtrt_scene *s;
    rtrt_renderer *r;
} room;

static room room_open(int threads, int w, int h)
{
    room m = {0};
    CHECK(rtrt_context_create(&(rtrt_context_desc){threads, 0}, &m.ctx) == RTRT_OK, "context");
    CHECK(rtrt_scene_create_default(m.ctx, &m.s) == RTRT_OK, "scene");
    CHECK(rtrt_renderer_create(m.ctx, m.s, w, h, &m.r) == RTRT_OK, "renderer");
    return m;
}

static void room_close(room *m)
{
    rtrt_renderer_destroy(m->r);
    rtrt_scene_destroy(m->s);
    rtrt_context_destroy(m->ctx);
}

static void cancel_mid_frame(void)
{
    room m = room_open(2, W, H);
    rtrt_context *ctx = m.ctx;
    rtrt_renderer *r = m.r;
    uint8_t *first = malloc(4 * W * H), *after = malloc(4 * W * H), *again = malloc(4 * W * H);
    for (size_t k = 0; k < sizeof schedules / sizeof schedules[0]; k++) {
        rtrt_frame_desc quick = {cam, schedules[k], 0, 0, 1, 0, 0, 0};
        CHECK(rtrt_render_frame(r, &quick) == RTRT_OK, "first frame: %s", rtrt_context_last_error(ctx));
        rtrt_renderer_read_rgba(r, first);

        /* a long frame (64 samples a pixel), cancelled once it has begun */
        rtrt_frame_desc slow = quick;
        slow.spp = 64;
        slow.camera.eye.x += 0.5f; /* a different image, so a leak of it would show */
        CHECK(rtrt_renderer_submit(r, &slow) == RTRT_OK, "submit");
        float p = 0.0f;
        for (int i = 0; i < 4000 && p <= 0.0f; i++) {
            sleep_ms(1);
            p = rtrt_renderer_progress(r);
        }
        CHECK(p > 0.0f && p < 1.0f, "schedule %zu: progress %.3f never moved off 0 or ended before the cancel", k, p);
        rtrt_context_cancel(ctx);
        CHECK(rtrt_context_cancelled(ctx), "cancel flag");
        CHECK(rtrt_renderer_finish(r) == RTRT_ERR_CANCELLED, "finish after cancel: schedule %zu", k);
        CHECK(rtrt_render_frame(r, &quick) == RTRT_ERR_CANCELLED, "frames stay cancelled until resume");
        rtrt_renderer_read_rgba(r, after);
        CHECK(memcmp(first, after, 4 * W * H) == 0, "schedule %zu: the cancelled frame replaced the last image", k);

        rtrt_context_resume(ctx);
        CHECK(!rtrt_context_cancelled(ctx), "resume");
        CHECK(rtrt_render_frame(r, &quick) == RTRT_OK, "frame after resume: %s", rtrt_context_last_error(ctx));
        rtrt_renderer_read_rgba(r, again);
        CHECK(memcmp(first, again, 4 * W * H) == 0, "schedule %zu: the frame after resume differs", k);
    }
    free(first);
    free(after);
    free(again);
    room_close(&m);
}

/* Progress reaches 1 for every schedule, and only when the frame is done. */
static void progress_every_schedule(void)
{
    room m = room_open(3, 200, 100);
    rtrt_renderer *r = m.r;
    for (size_t k = 0; k < sizeof schedules / sizeof schedules[0]; k++) {
        rtrt_frame_desc f = {cam, schedules[k], 0, 0, 4, 0, 0, 0};
        CHECK(rtrt_renderer_submit(r, &f) == RTRT_OK, "submit");
        int polls = 0;
        while (rtrt_renderer_progress(r) < 1.0f && polls < 20000) {
            sleep_ms(1);
            polls++;
        }
        CHECK(polls < 20000, "schedule %zu: progress never reached 1", k);
        CHECK(rtrt_renderer_finish(r) == RTRT_OK, "finish");
        rtrt_frame_stats st;
        rtrt_renderer_stats(r, &st);
        CHECK(st.rays >= 200u * 100u * 4u, "schedule %zu: %llu rays for a finished frame", k, (unsigned long long)st.rays);
        CHECK(rtrt_renderer_progress(r) == 1.0f, "nothing in flight is progress 1");
    }
    room_close(&m);
}

TEST_MAIN({"mid_frame", cancel_mid_frame}, {"progress", progress_every_schedule})
