/* renderer.c — the framed driver: each frame's state frozen into one of two
 * slots, a job queue of whole tiles per slot, workers claiming jobs by one
 * atomic fetch-and-add and rendering them with the tile kernel, one barrier
 * per frame. The master prepares frame k+1 while the workers render frame
 * k, and shows frame k while they render k+1. Frameless rendering is the
 * other driver (frameless.c); the renderer holds one while it runs. */
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>

#include "../core/clock.h"
#include "../core/cpu.h"
#include "../core/memory.h"
#include "../par/jobqueue.h"
#include "../par/pool.h"
#include "frame_state.h"
#include "frameless.h"
#include "tile_cull.h"
#include "renderer_ext.h"
#include "framebuffer.h"
#include "srgb.h"
#include "tile_kernel.h"
#include "../scene/scene_warm.h"

typedef struct worker_stats {
    _Alignas(64) uint64_t busy_ns;
    uint64_t rays;
    uint64_t start_ns, finish_ns;
    int cancelled; /* this worker stopped claiming on a cancel request */
} worker_stats;

typedef struct frame_slot {
    struct rtrt_renderer *r;
    rtrt_frame_desc desc;  /* as submitted, defaults filled */
    frame_state state;     /* what the workers read */
    tile_target target;    /* where they write: this slot's RGBA8, the shared accumulation and AOVs */
    jobq queue;
    worker_stats *ws;
    rtrt_job_record *records;
    uint32_t records_cap;
    uint64_t busy[RTRT_MAX_THREADS];
    uint64_t wait[RTRT_MAX_THREADS];
    uint64_t frame_ns, rays;
    int threads;
    int cancelled; /* some worker saw a cancel request and stopped claiming */
    int tainted;   /* launched on top of a cancelled frame: never a whole image (master only) */
    /* tiles rendered so far, for progress: workers add every 16 tiles and
     * at a job's end, so the counter costs about one atomic per job */
    _Alignas(64) atomic_uint tiles_done;
    char pad_[64 - sizeof(atomic_uint)];
} frame_slot;

struct rtrt_renderer {
    rtrt_context *ctx;
    const rtrt_scene *scene;
    framebuffer fb; /* accum and AOVs; RGBA8 lives per slot */
    uint8_t *slot_rgba[2];
    frame_slot slot[2];
    unsigned submitted;
    int in_flight;    /* slot being rendered, or -1 */
    int done;         /* slot of the last completed frame, or -1 */
    uint32_t samples; /* samples in the accumulation buffer */
    frameless *fl;    /* frameless rendering in progress, or NULL */
};

static rtrt_status renderer_create(rtrt_context *ctx, const rtrt_scene *scene, int width, int height,
                                   rtrt_renderer **out);

static void render_task(void *arg, int worker)
{
    frame_slot *fs = arg;
    uint64_t start = clock_now_ns();
    trace_ctx tc = {fs->r->scene, fs->state.styles, 0};
    tc.cellmasks = fs->state.cellmasks;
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
            tile_kernel_render(&fs->state, &tc, &fs->target, job->first + k * job->stride);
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

/* Each worker reads the scene's traversal data into its core's caches
 * (scene/scene_warm.c): a budget of about a core's L2. */
#define WARM_BYTES ((size_t)1 << 20)

static void warm_task(void *arg, int worker)
{
    (void)worker;
    scene_warm(arg, WARM_BYTES);
}

rtrt_status rtrt_renderer_create(rtrt_context *ctx, const rtrt_scene *scene, int width, int height,
                                 rtrt_renderer **out)
{
    *out = NULL;
    if (!scene->committed) return ctx_fail(ctx, RTRT_ERR_INVALID_ARGUMENT, "scene is not committed");
    /* the workers warm their caches with the scene while this thread maps
     * and zeroes the frame buffers (a 512x512 render's first frame is
     * often the only one); only on an idle pool: never queued behind
     * another renderer's frame or frameless run */
    struct pool *p = ctx->pool;
    int warming = !p->busy;
    if (warming) pool_submit(p, warm_task, (void *)scene);
    rtrt_status st = renderer_create(ctx, scene, width, height, out);
    if (warming) pool_sync(p); /* the scene is the caller's again */
    return st;
}

static rtrt_status renderer_create(rtrt_context *ctx, const rtrt_scene *scene, int width, int height,
                                   rtrt_renderer **out)
{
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
        if (!fs->ws || frame_state_init(&fs->state, scene->volumes_count)) {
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
        frame_state_free(&r->slot[i].state);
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
    /* accumulation (16 B) and the two slots' RGBA8 (8 B) a pixel: refuse
     * what the machine cannot hold, rather than be killed for it while the
     * buffers are zeroed */
    unsigned long long need = 24ull * (unsigned long long)width * (unsigned long long)height;
    unsigned long long have = cpu_physical_memory();
    if (have && need > have / 4 * 3)
        return ctx_fail(r->ctx, RTRT_ERR_OUT_OF_MEMORY,
                        "image size %dx%d needs %.1f GB of frame buffers; this machine has %.1f GB of memory", width,
                        height, (double)need / 1e9, (double)have / 1e9);
    framebuffer fb;
    if (fb_init(&fb, width, height))
        return ctx_fail(r->ctx, RTRT_ERR_OUT_OF_MEMORY, "cannot allocate a %dx%d framebuffer", width, height);
    /* slot 0's RGBA8 now; slot 1's when a second frame is first submitted
     * (slot_prepare): a single render (`rtrt render`) never touches it, and
     * zeroing and mapping a buffer it never writes cost its whole process */
    uint8_t *rgba0 = mem_alloc_aligned((size_t)fb.tile_count * TILE_PIXELS, 4, 128);
    if (!rgba0) {
        fb_free(&fb);
        return ctx_fail(r->ctx, RTRT_ERR_OUT_OF_MEMORY, "cannot allocate a %dx%d framebuffer", width, height);
    }
    fb_free(&r->fb);
    r->fb = fb;
    for (int i = 0; i < 2; i++) {
        mem_free_aligned(r->slot_rgba[i]);
        r->slot_rgba[i] = i == 0 ? rgba0 : NULL;
        r->slot[i].target = tile_target_of(&r->fb, r->slot_rgba[i]);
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

/* Freezes frame `desc` into slot fs (one the workers are not reading):
 * the frame state, the job list for `workers` claimants (this pool's, or an
 * outside driver's), room for the job records. */
static rtrt_status slot_prepare(rtrt_renderer *r, frame_slot *fs, const rtrt_frame_desc *desc, int workers,
                                int pool_free)
{
    struct pool *p = r->ctx->pool;
    rtrt_status st = frame_state_build(&fs->state, r->ctx, r->scene, desc, r->fb.width, r->fb.height);
    if (st) return st;
    if (desc->aovs && fb_ensure_aovs(&r->fb)) return ctx_fail(r->ctx, RTRT_ERR_OUT_OF_MEMORY, "out of memory for AOVs");
    uint8_t **rgba = &r->slot_rgba[fs - r->slot];
    if (!*rgba && !(*rgba = mem_alloc_aligned((size_t)r->fb.tile_count * TILE_PIXELS, 4, 128)))
        return ctx_fail(r->ctx, RTRT_ERR_OUT_OF_MEMORY, "cannot allocate a %dx%d framebuffer", r->fb.width,
                        r->fb.height);
    fs->target = tile_target_of(&r->fb, r->slot_rgba[fs - r->slot]);
    fs->desc = *desc; /* its aovs and no_job_timing; the rest lives in fs->state */
    fs->threads = p->threads;
    if (jobq_build(&fs->queue, r->fb.tile_count, workers, desc->schedule))
        return ctx_fail(r->ctx, RTRT_ERR_INVALID_ARGUMENT, "invalid schedule");
    if (fs->queue.job_count > fs->records_cap) {
        rtrt_job_record *rec = mem_realloc(fs->records, fs->queue.job_count * sizeof *rec);
        if (!rec) return ctx_fail(r->ctx, RTRT_ERR_OUT_OF_MEMORY, "out of memory");
        fs->records = rec;
        fs->records_cap = fs->queue.job_count;
    }
    /* accumulation is sequential across frames (the barrier orders them), so
     * one float buffer serves both slots */
    fs->state.sample_base = desc->accumulate ? r->samples : 0;
    /* the pixels no primary ray of which can hit, where it can tell: with
     * the workers where none renders a frame now (rtrt_renderer_submit
     * after a finish; not an outside driver, whose pool is its own) */
    tile_cull_build(&fs->state, r->scene, pool_free ? p : NULL);
    frame_state_prepare_cellmasks(&fs->state, r->scene); /* this slot's workers are idle */
    for (int w = 0; w < fs->threads; w++) fs->ws[w].cancelled = 0;
    fs->tainted = 0;
    atomic_store_explicit(&fs->tiles_done, 0, memory_order_relaxed);
    return RTRT_OK;
}

rtrt_status rtrt_renderer_submit(rtrt_renderer *r, const rtrt_frame_desc *desc)
{
    if (r->fl) return ctx_fail(r->ctx, RTRT_ERR_INVALID_ARGUMENT, "frameless rendering is running; stop it first");
    if (ctx_cancel_requested(r->ctx)) {
        if (rtrt_renderer_finish(r) == RTRT_OK) r->samples = 0;
        return ctx_fail(r->ctx, RTRT_ERR_CANCELLED, "rendering was cancelled");
    }
    /* the slot the workers are not using: theirs is the other one */
    int si = (int)(r->submitted & 1u);
    frame_slot *fs = &r->slot[si];
    rtrt_frame_desc d; /* the fields the caller's header has (rtrt.h: how the API grows) */
    rtrt_status st = slot_prepare(r, fs, CTX_DESC(r->ctx, CTX_DESC_FRAME, desc, d), r->ctx->pool->threads, r->in_flight < 0);
    if (st) return st;
    r->samples = fs->state.sample_base + (uint32_t)fs->state.spp;
    r->submitted++;
    pool_submit(r->ctx->pool, render_task, fs);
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
    fb_read_rgba(&r->fb, r->slot[r->done].target.rgba, rgba);
}

/* The accumulation buffer is shared by both slots and summed frame after
 * frame, so it holds the last frame's samples only when that frame is
 * complete and nothing runs on top of it (a cancel sets samples to 0). */
rtrt_status rtrt_renderer_read_linear(const rtrt_renderer *r, float *rgba)
{
    if (r->fl || r->in_flight >= 0 || r->done < 0 || r->samples == 0)
        return ctx_fail(r->ctx, RTRT_ERR_INVALID_ARGUMENT,
                        "no finished frame to read as linear light (a frame is in flight, frameless rendering runs, "
                        "or none was completed)");
    fb_read_float(&r->fb, r->fb.accum, 4, rgba);
    /* the tile kernel's own division, so these are the exact values it encoded */
    float inv_total = 1.0f / (float)r->samples;
    size_t n = (size_t)r->fb.width * r->fb.height;
    for (size_t i = 0; i < n; i++) {
        rgba[4 * i + 0] *= inv_total;
        rgba[4 * i + 1] *= inv_total;
        rgba[4 * i + 2] *= inv_total;
        rgba[4 * i + 3] = 1.0f;
    }
    return RTRT_OK;
}

rtrt_status rtrt_renderer_read_rgba16(const rtrt_renderer *r, uint16_t *rgba)
{
    size_t n = (size_t)r->fb.width * r->fb.height;
    float *lin = mem_malloc(4 * sizeof(float) * n);
    if (!lin) return ctx_fail(r->ctx, RTRT_ERR_OUT_OF_MEMORY, "out of memory for a %dx%d float image", r->fb.width, r->fb.height);
    rtrt_status st = rtrt_renderer_read_linear(r, lin);
    if (!st)
        for (size_t i = 0; i < n; i++) {
            for (int c = 0; c < 3; c++) rgba[4 * i + c] = to_srgb16(lin[4 * i + c]);
            rgba[4 * i + 3] = 65535;
        }
    mem_free(lin);
    return st;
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

/* ---- frameless rendering: the public calls, over frameless.c ---- */

uint64_t rtrt_now_ns(void) { return clock_now_ns(); }

rtrt_status rtrt_frameless_start(rtrt_renderer *r, const rtrt_frame_desc *f, float blend)
{
    if (r->fl) return ctx_fail(r->ctx, RTRT_ERR_INVALID_ARGUMENT, "frameless rendering is already running");
    if (!(blend >= 0.0f && blend < 1.0f)) return ctx_fail(r->ctx, RTRT_ERR_INVALID_ARGUMENT, "blend must be in [0, 1)");
    rtrt_renderer_finish(r);
    frame_state first;
    if (frame_state_init(&first, r->scene->volumes_count)) return ctx_fail(r->ctx, RTRT_ERR_OUT_OF_MEMORY, "out of memory");
    rtrt_frame_desc d;
    rtrt_status st = frame_state_build(&first, r->ctx, r->scene, CTX_DESC(r->ctx, CTX_DESC_FRAME, f, d), r->fb.width, r->fb.height);
    if (!st) st = frameless_start(r->ctx, r->scene, &first, blend, &r->fl);
    frame_state_free(&first);
    return st;
}

uint64_t rtrt_frameless_update(rtrt_renderer *r, const rtrt_camera *camera)
{
    return r->fl ? frameless_update(r->fl, camera) : 0;
}

uint64_t rtrt_frameless_seen_ns(const rtrt_renderer *r, uint64_t version)
{
    return r->fl ? frameless_seen_ns(r->fl, version) : 0;
}

uint64_t rtrt_frameless_pixels(const rtrt_renderer *r) { return r->fl ? frameless_pixels(r->fl) : 0; }

void rtrt_frameless_passes(const rtrt_renderer *r, uint64_t *least, uint64_t *most)
{
    *least = *most = 0;
    if (r->fl) frameless_passes(r->fl, least, most);
}

void rtrt_frameless_read_rgba(const rtrt_renderer *r, uint8_t *rgba)
{
    if (r->fl) frameless_read_rgba(r->fl, rgba);
}

void rtrt_frameless_stop(rtrt_renderer *r)
{
    if (!r->fl) return;
    frameless_stop(r->fl);
    r->fl = NULL;
}

/* ---- the seam for outside drivers (renderer_ext.h) ---- */

rtrt_context *renderer_ext_context(rtrt_renderer *r) { return r->ctx; }
const rtrt_scene *renderer_ext_scene(const rtrt_renderer *r) { return r->scene; }

rtrt_status renderer_ext_begin(rtrt_renderer *r, const rtrt_frame_desc *desc, int workers, renderer_ext_frame *out)
{
    if (r->fl) return ctx_fail(r->ctx, RTRT_ERR_INVALID_ARGUMENT, "frameless rendering is running; stop it first");
    rtrt_status st = rtrt_renderer_finish(r);
    if (st) return st;
    frame_slot *fs = &r->slot[r->submitted & 1u];
    /* the driver's workers, not this pool's, claim the jobs */
    st = slot_prepare(r, fs, desc, workers, 0);
    if (st) return st;
    r->samples = fs->state.sample_base + (uint32_t)fs->state.spp;
    r->submitted++;
    *out = (renderer_ext_frame){&fs->state, fs->target, &fs->queue, fs->records};
    return RTRT_OK;
}

rtrt_status renderer_ext_end(rtrt_renderer *r, int ok, int threads, const uint64_t *busy, const uint64_t *wait,
                             uint64_t frame_ns, uint64_t rays, const rtrt_job_record *jobs, int job_count)
{
    frame_slot *fs = &r->slot[(r->submitted - 1u) & 1u];
    if (threads > RTRT_MAX_THREADS) threads = RTRT_MAX_THREADS;
    if ((uint32_t)job_count > fs->records_cap) {
        rtrt_job_record *rec = mem_realloc(fs->records, (size_t)job_count * sizeof *rec);
        if (!rec) return ctx_fail(r->ctx, RTRT_ERR_OUT_OF_MEMORY, "out of memory");
        fs->records = rec;
        fs->records_cap = (uint32_t)job_count;
    }
    if (jobs != fs->records) memcpy(fs->records, jobs, (size_t)job_count * sizeof *jobs);
    fs->queue.job_count = (uint32_t)job_count; /* the records the stats show; the next build refills it */
    fs->threads = threads;
    for (int w = 0; w < threads; w++) {
        fs->busy[w] = busy[w];
        fs->wait[w] = wait[w];
    }
    fs->frame_ns = frame_ns;
    fs->rays = rays;
    atomic_store_explicit(&fs->tiles_done, fs->queue.tile_count, memory_order_relaxed);
    if (ok) {
        r->done = (int)(fs - r->slot);
    } else {
        if (r->done == (int)(fs - r->slot)) r->done = -1;
        r->samples = 0;
    }
    return RTRT_OK;
}
