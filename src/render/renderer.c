/* renderer.c — the frame: camera and settings frozen into one of two slots,
 * a job queue of whole tiles per slot, workers claiming jobs by one atomic
 * fetch-and-add, one barrier per frame. The master prepares frame k+1 while
 * the workers render frame k, and shows frame k while they render k+1. */
#include <stdlib.h>
#include <string.h>

#include "../core/clock.h"
#include "../core/cpu.h"
#include "../core/memory.h"
#include "../core/rng.h"
#include "../par/jobqueue.h"
#include "../par/pool.h"
#include "camera.h"
#include "framebuffer.h"
#include "renderer.h"
#include "shade.h"

/* sRGB transfer of a linear value in [0,1], through a table. */
uint8_t srgb_lut[4097];

void srgb_init(void)
{
    if (srgb_lut[4096]) return;
    for (int i = 0; i <= 4096; i++) {
        float c = (float)i / 4096.0f;
        float s = c <= 0.0031308f ? 12.92f * c : 1.055f * powf(c, 1.0f / 2.4f) - 0.055f;
        srgb_lut[i] = (uint8_t)(s * 255.0f + 0.5f);
    }
}

vec3 render_pixel(const camera_basis *cam, const shade_settings *ss, trace_ctx *tc, int x, int y, uint32_t sample,
                  shade_aov *aov)
{
    float jx = 0.5f, jy = 0.5f;
    if (sample > 0) {
        /* jitter depends on pixel and sample only: any thread, any schedule, same image */
        uint32_t h = rng_hash3((uint32_t)x, (uint32_t)y, sample);
        jx = rng_float(h);
        jy = rng_float(rng_hash(h));
    }
    vec3 d = camera_dir(cam, (float)x + jx, (float)y + jy);
    ray ray = ray_make(cam->eye, d, 0.0f, INFINITY);
    tc->rng = rng_hash3((uint32_t)x ^ 0x9e3779b9u, (uint32_t)y, sample * 0x85ebca6bu + 1u);
    return shade_trace(tc, ss, &ray, 0, 1.0f, 0, aov);
}

void render_tile(frame_slot *fs, trace_ctx *tc, uint32_t tile)
{
    struct rtrt_renderer *r = fs->r;
    framebuffer *fb = &r->fb;
    int tx = (int)(tile % (uint32_t)fb->tiles_x), ty = (int)(tile / (uint32_t)fb->tiles_x);
    int spp = fs->desc.spp;
    uint32_t base = fs->sample_base;
    float inv_total = 1.0f / (float)(base + (uint32_t)spp);
    int want_aov = fs->desc.aovs != 0;
    for (int py = 0; py < TILE_H; py++) {
        int y = ty * TILE_H + py;
        if (y >= fb->height) break;
        for (int px = 0; px < TILE_W; px++) {
            int x = tx * TILE_W + px;
            if (x >= fb->width) break;
            uint32_t idx = tile * TILE_PIXELS + (uint32_t)(py * TILE_W + px);
            vec3 sum = v3s(0.0f);
            for (int s = 0; s < spp; s++) {
                uint32_t sample = base + (uint32_t)s;
                shade_aov aov;
                vec3 c = render_pixel(&fs->cam, &fs->shade, tc, x, y, sample, want_aov && sample == 0 ? &aov : NULL);
                if (want_aov && sample == 0) {
                    fb->depth[idx] = aov.depth;
                    fb->normal[3 * idx] = aov.normal.x;
                    fb->normal[3 * idx + 1] = aov.normal.y;
                    fb->normal[3 * idx + 2] = aov.normal.z;
                }
                sum = v3_add(sum, c);
            }
            float *acc = fb->accum + 4 * (size_t)idx;
            if (base == 0) {
                acc[0] = sum.x;
                acc[1] = sum.y;
                acc[2] = sum.z;
            } else {
                acc[0] += sum.x;
                acc[1] += sum.y;
                acc[2] += sum.z;
            }
            uint8_t *out = fs->rgba + 4 * (size_t)idx;
            out[0] = to_srgb(acc[0] * inv_total);
            out[1] = to_srgb(acc[1] * inv_total);
            out[2] = to_srgb(acc[2] * inv_total);
            out[3] = 255;
        }
    }
}

static void render_task(void *arg, int worker)
{
    frame_slot *fs = arg;
    uint64_t start = clock_now_ns();
    trace_ctx tc = {fs->r->scene, fs->styles, 0};
    uint64_t busy = 0;
    uint32_t claimed = 0;
    int timed = !fs->desc.no_job_timing;
    const rtrt_context *ctx = fs->r->ctx;
    for (int j; (j = jobq_claim(&fs->queue, worker, &claimed)) >= 0;) {
        const jobq_job *job = &fs->queue.jobs[j];
        uint64_t t0 = timed ? clock_now_ns() : 0;
        /* progress is added every 16 tiles (a static job is a whole share of
         * the frame); a cancel is honoured after any tile: a relaxed load of
         * a line nobody writes until then costs nothing next to a tile */
        uint32_t pending = 0;
        for (uint32_t k = 0; k < job->count; k++) {
            render_tile(fs, &tc, job->first + k * job->stride);
            if (++pending == 16) {
                atomic_fetch_add_explicit(&fs->tiles_done, pending, memory_order_relaxed);
                pending = 0;
            }
            if (ctx_cancel_requested(ctx)) break;
        }
        if (pending) atomic_fetch_add_explicit(&fs->tiles_done, pending, memory_order_relaxed);
        uint64_t t1 = timed ? clock_now_ns() : 0;
        fs->records[j] = (rtrt_job_record){(uint32_t)worker, job->first, job->count, job->stride, t0, t1};
        busy += t1 - t0;
        if (ctx_cancel_requested(ctx)) {
            fs->ws[worker].cancelled = 1;
            break;
        }
    }
    if (!timed) busy = clock_now_ns() - start; /* claims included: an upper bound */
    worker_stats *w = &fs->ws[worker];
    w->busy_ns = busy;
    w->rays = tc.rays;
    w->start_ns = start;
    w->finish_ns = clock_now_ns();
}

rtrt_status rtrt_renderer_create(rtrt_context *ctx, const rtrt_scene *scene, int width, int height,
                                 rtrt_renderer **out)
{
    *out = NULL;
    if (!scene->committed) return ctx_fail(ctx, RTRT_ERR_INVALID_ARGUMENT, "scene is not committed");
    srgb_init();
    /* the job queues and progress counters inside sit on their own cache lines */
    rtrt_renderer *r = mem_alloc_aligned(1, sizeof *r, _Alignof(rtrt_renderer));
    if (!r) return ctx_fail(ctx, RTRT_ERR_OUT_OF_MEMORY, "out of memory");
    r->ctx = ctx;
    r->scene = scene;
    r->in_flight = r->done = -1;
    for (int i = 0; i < 2; i++) {
        frame_slot *fs = &r->slot[i];
        fs->r = r;
        jobq_init(&fs->queue);
        fs->ws = mem_alloc_aligned(RTRT_MAX_THREADS, sizeof(worker_stats), 64);
        fs->styles = mem_calloc(scene->volumes_count + 1, sizeof *fs->styles);
        if (!fs->ws || !fs->styles) {
            rtrt_renderer_destroy(r);
            return ctx_fail(ctx, RTRT_ERR_OUT_OF_MEMORY, "out of memory");
        }
    }
    rtrt_status st = rtrt_renderer_resize(r, width, height);
    if (st) {
        rtrt_renderer_destroy(r);
        return st;
    }
    *out = r;
    return RTRT_OK;
}

void rtrt_renderer_destroy(rtrt_renderer *r)
{
    if (!r) return;
    rtrt_frameless_stop(r);
    rtrt_renderer_finish(r);
    for (int i = 0; i < 2; i++) {
        jobq_free(&r->slot[i].queue);
        mem_free_aligned(r->slot[i].ws);
        mem_free(r->slot[i].styles);
        mem_free(r->slot[i].records);
        mem_free_aligned(r->slot_rgba[i]);
    }
    fb_free(&r->fb);
    mem_free_aligned(r);
}

rtrt_status rtrt_renderer_resize(rtrt_renderer *r, int width, int height)
{
    if (width < 1 || height < 1 || width > RTRT_MAX_IMAGE_SIDE || height > RTRT_MAX_IMAGE_SIDE)
        return ctx_fail(r->ctx, RTRT_ERR_INVALID_ARGUMENT, "image size %dx%d is outside 1x1..%dx%d", width,
                        height, RTRT_MAX_IMAGE_SIDE, RTRT_MAX_IMAGE_SIDE);
    if (r->fl) return ctx_fail(r->ctx, RTRT_ERR_INVALID_ARGUMENT, "frameless rendering is running; stop it first");
    rtrt_renderer_finish(r);
    /* accumulation (16 B), the framebuffer's and the two slots' RGBA8 (12 B)
     * a pixel: refuse what the machine cannot hold, rather than be killed
     * for it while the buffers are zeroed */
    unsigned long long need = 28ull * (unsigned long long)width * (unsigned long long)height;
    unsigned long long have = cpu_physical_memory();
    if (have && need > have / 4 * 3)
        return ctx_fail(r->ctx, RTRT_ERR_OUT_OF_MEMORY,
                        "image size %dx%d needs %.1f GB of frame buffers; this machine has %.1f GB of memory", width,
                        height, (double)need / 1e9, (double)have / 1e9);
    framebuffer fb;
    if (fb_init(&fb, width, height))
        return ctx_fail(r->ctx, RTRT_ERR_OUT_OF_MEMORY, "cannot allocate a %dx%d framebuffer", width, height);
    uint8_t *rgba[2];
    for (int i = 0; i < 2; i++) rgba[i] = mem_alloc_aligned((size_t)fb.tile_count * TILE_PIXELS, 4, 128);
    if (!rgba[0] || !rgba[1]) {
        mem_free_aligned(rgba[0]);
        mem_free_aligned(rgba[1]);
        fb_free(&fb);
        return ctx_fail(r->ctx, RTRT_ERR_OUT_OF_MEMORY, "cannot allocate a %dx%d framebuffer", width, height);
    }
    fb_free(&r->fb);
    r->fb = fb;
    for (int i = 0; i < 2; i++) {
        mem_free_aligned(r->slot_rgba[i]);
        r->slot_rgba[i] = rgba[i];
        r->slot[i].rgba = rgba[i];
    }
    r->samples = 0;
    r->done = -1;
    return RTRT_OK;
}

/* Closes the books on the frame that the barrier just ended; 1 when that
 * frame was cancelled. */
static int frame_completed(rtrt_renderer *r)
{
    if (r->in_flight < 0) return 0;
    frame_slot *fs = &r->slot[r->in_flight];
    fs->rays = 0;
    /* the frame as the workers saw it: first start to last finish. The
     * master's own clock would be late whenever the workers fill every core. */
    uint64_t last = 0, first = UINT64_MAX;
    for (int w = 0; w < fs->threads; w++) {
        last = fs->ws[w].finish_ns > last ? fs->ws[w].finish_ns : last;
        first = fs->ws[w].start_ns < first ? fs->ws[w].start_ns : first;
    }
    fs->frame_ns = last - first;
    fs->cancelled = 0;
    for (int w = 0; w < fs->threads; w++) {
        fs->busy[w] = fs->ws[w].busy_ns;
        fs->wait[w] = last - fs->ws[w].finish_ns;
        fs->rays += fs->ws[w].rays;
        fs->cancelled |= fs->ws[w].cancelled;
    }
    /* a frame cut short is not an image: the last whole one stays readable
     * (its AOVs do not: the buffers are shared and were partly overwritten) */
    int bad = fs->cancelled || fs->tainted;
    if (!bad)
        r->done = r->in_flight;
    else if (fs->desc.aovs && r->done >= 0)
        r->slot[r->done].desc.aovs = 0;
    r->in_flight = -1;
    return bad;
}

rtrt_status rtrt_renderer_submit(rtrt_renderer *r, const rtrt_frame_desc *desc)
{
    struct pool *p = r->ctx->pool;
    if (r->fl) return ctx_fail(r->ctx, RTRT_ERR_INVALID_ARGUMENT, "frameless rendering is running; stop it first");
    if (ctx_cancel_requested(r->ctx)) {
        if (rtrt_renderer_finish(r) == RTRT_OK) r->samples = 0;
        return ctx_fail(r->ctx, RTRT_ERR_CANCELLED, "rendering was cancelled");
    }
    /* the slot the workers are not using: theirs is the other one */
    int si = (int)(r->submitted & 1u);
    frame_slot *fs = &r->slot[si];
    fs->desc = *desc;
    if (fs->desc.max_depth <= 0) fs->desc.max_depth = 4;
    if (fs->desc.spp <= 0) fs->desc.spp = 1;
    if (fs->desc.spp > RTRT_MAX_SPP) return ctx_fail(r->ctx, RTRT_ERR_INVALID_ARGUMENT, "spp %d is too large", desc->spp);
    if (camera_setup(&desc->camera, r->fb.width, r->fb.height, &fs->cam))
        return ctx_fail(r->ctx, RTRT_ERR_INVALID_ARGUMENT,
                        "degenerate camera: eye equals look, up is parallel to the view, or fov is outside (0,180)");
    if ((desc->aovs & ~(RTRT_AOV_DEPTH | RTRT_AOV_NORMAL)) != 0)
        return ctx_fail(r->ctx, RTRT_ERR_INVALID_ARGUMENT, "unknown AOV bits 0x%x", desc->aovs);
    if (desc->aovs && fb_ensure_aovs(&r->fb)) return ctx_fail(r->ctx, RTRT_ERR_OUT_OF_MEMORY, "out of memory for AOVs");
    fs->shade = (shade_settings){fs->desc.max_depth, !desc->no_shadows, r->scene->background};
    fs->threads = p->threads;
    if (jobq_build(&fs->queue, r->fb.tile_count, p->threads, desc->schedule))
        return ctx_fail(r->ctx, RTRT_ERR_INVALID_ARGUMENT, "invalid schedule");
    if (fs->queue.job_count > fs->records_cap) {
        rtrt_job_record *rec = mem_realloc(fs->records, fs->queue.job_count * sizeof *rec);
        if (!rec) return ctx_fail(r->ctx, RTRT_ERR_OUT_OF_MEMORY, "out of memory");
        fs->records = rec;
        fs->records_cap = fs->queue.job_count;
    }
    for (uint32_t v = 0; v < r->scene->volumes_count; v++) fs->styles[v] = r->scene->volumes[v].style;
    /* accumulation is sequential across frames (the barrier orders them), so
     * one float buffer serves both slots */
    fs->sample_base = desc->accumulate ? r->samples : 0;
    r->samples = fs->sample_base + (uint32_t)fs->desc.spp;
    for (int w = 0; w < fs->threads; w++) fs->ws[w].cancelled = 0;
    fs->tainted = 0;
    atomic_store_explicit(&fs->tiles_done, 0, memory_order_relaxed);
    r->submitted++;
    pool_submit(p, render_task, fs);
    int was_cancelled = frame_completed(r);
    if (was_cancelled) {
        /* the frame just launched follows a cancelled one: its accumulation
         * base counts samples some tiles never got, and its slot may be the
         * one `done` named: it can never be the last whole image */
        if (r->done == si) r->done = -1;
        fs->tainted = 1;
        r->samples = 0;
    }
    r->in_flight = si;
    return was_cancelled ? ctx_fail(r->ctx, RTRT_ERR_CANCELLED, "rendering was cancelled") : RTRT_OK;
}

rtrt_status rtrt_renderer_finish(rtrt_renderer *r)
{
    if (r->in_flight < 0) return RTRT_OK;
    pool_sync(r->ctx->pool);
    if (!frame_completed(r)) return RTRT_OK;
    r->samples = 0; /* the accumulation buffer holds part of a pass: start again */
    return ctx_fail(r->ctx, RTRT_ERR_CANCELLED, "rendering was cancelled");
}

float rtrt_renderer_progress(const rtrt_renderer *r)
{
    if (r->in_flight < 0) return 1.0f;
    const frame_slot *fs = &r->slot[r->in_flight];
    if (fs->queue.tile_count == 0) return 1.0f;
    uint32_t done = atomic_load_explicit(&((frame_slot *)fs)->tiles_done, memory_order_relaxed);
    return done >= fs->queue.tile_count ? 1.0f : (float)done / (float)fs->queue.tile_count;
}

rtrt_status rtrt_render_frame(rtrt_renderer *r, const rtrt_frame_desc *frame)
{
    rtrt_status st = rtrt_renderer_submit(r, frame);
    return st == RTRT_OK ? rtrt_renderer_finish(r) : st;
}

void rtrt_renderer_stats(const rtrt_renderer *r, rtrt_frame_stats *stats)
{
    memset(stats, 0, sizeof *stats);
    if (r->done < 0) return;
    const frame_slot *fs = &r->slot[r->done];
    stats->frame_ns = fs->frame_ns;
    stats->rays = fs->rays;
    stats->threads = fs->threads;
    stats->job_count = (int)fs->queue.job_count;
    stats->tile_count = (int)fs->queue.tile_count;
    stats->busy_ns = fs->busy;
    stats->barrier_wait_ns = fs->wait;
    stats->jobs = fs->records;
}

void rtrt_renderer_read_rgba(const rtrt_renderer *r, uint8_t *rgba)
{
    if (r->done < 0) {
        memset(rgba, 0, 4 * (size_t)r->fb.width * r->fb.height);
        return;
    }
    fb_read_rgba(&r->fb, r->slot[r->done].rgba, rgba);
}

rtrt_status rtrt_renderer_read_aov(const rtrt_renderer *r, int aov, float *out)
{
    if (!r->fb.depth || r->done < 0 || !(r->slot[r->done].desc.aovs & aov))
        return ctx_fail(r->ctx, RTRT_ERR_INVALID_ARGUMENT, "AOV %d was not rendered in the last frame", aov);
    if (aov == RTRT_AOV_DEPTH)
        fb_read_float(&r->fb, r->fb.depth, 1, out);
    else if (aov == RTRT_AOV_NORMAL)
        fb_read_float(&r->fb, r->fb.normal, 3, out);
    else
        return ctx_fail(r->ctx, RTRT_ERR_INVALID_ARGUMENT, "unknown AOV %d", aov);
    return RTRT_OK;
}

void rtrt_renderer_tile_grid(const rtrt_renderer *r, int *tiles_x, int *tiles_y)
{
    *tiles_x = r->fb.tiles_x;
    *tiles_y = r->fb.tiles_y;
}
