/* frameless.c — rendering with no frame barrier (RTRT.md §4). Each worker
 * loops over its own scattered pixels until told to stop; the display reads
 * whatever is there. The frame state is handed over under a mutex once per
 * chunk (a few microseconds of work), never per pixel. */
#include "frameless.h"

#include <pthread.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>

#include "../core/clock.h"
#include "../core/memory.h"
#include "../core/rng.h"
#include "../par/pool.h"
#include "srgb.h"
#include "tile_kernel.h"

#define CHUNK 64 /* pixels between frame-state checks */

typedef struct fl_worker {
    _Alignas(64) atomic_uint_least64_t seen_version; /* newest camera this worker has finished pixels with */
    atomic_uint_least64_t seen_ns;
    atomic_uint_least64_t pixels;
    atomic_uint_least64_t passes; /* complete passes over this worker's pixels */
    uint32_t *chunks;
    uint32_t chunk_count;
} fl_worker;

struct frameless {
    rtrt_context *ctx;
    const rtrt_scene *scene;
    int width, height, threads;
    float blend;
    pthread_mutex_t lock; /* guards state and version */
    frame_state state;    /* the newest published camera, settings and styles */
    uint64_t version;
    atomic_int stop;
    _Atomic uint32_t *pixels; /* row-major packed RGBA8 */
    uint32_t *order;          /* pixel indices along the Hilbert curve */
    uint32_t order_count;
    fl_worker *w;
};

/* Hilbert index d to (x, y) on an n x n grid (n a power of two). */
static void hilbert_d2xy(uint32_t n, uint32_t d, uint32_t *x, uint32_t *y)
{
    uint32_t rx, ry, t = d;
    *x = *y = 0;
    for (uint32_t s = 1; s < n; s *= 2) {
        rx = 1 & (t / 2);
        ry = 1 & (t ^ rx);
        if (ry == 0) {
            if (rx == 1) {
                *x = s - 1 - *x;
                *y = s - 1 - *y;
            }
            uint32_t tmp = *x;
            *x = *y;
            *y = tmp;
        }
        *x += s * rx;
        *y += s * ry;
        t /= 4;
    }
}

/* A new pixel, blended over the old one in display space: cheap, and the
 * decay is what is seen. */
static uint32_t blend_pixel(uint32_t old, vec3 col, float blend)
{
    if (blend <= 0.0f)
        return (uint32_t)to_srgb(col.x) | (uint32_t)to_srgb(col.y) << 8 | (uint32_t)to_srgb(col.z) << 16 | 0xffu << 24;
    float a = 1.0f - blend;
    float o0 = (float)(old & 255) / 255.0f, o1 = (float)((old >> 8) & 255) / 255.0f,
          o2 = (float)((old >> 16) & 255) / 255.0f;
    uint32_t n0 = to_srgb(col.x), n1 = to_srgb(col.y), n2 = to_srgb(col.z);
    n0 = (uint32_t)(o0 * 255.0f * blend + (float)n0 * a + 0.5f);
    n1 = (uint32_t)(o1 * 255.0f * blend + (float)n1 * a + 0.5f);
    n2 = (uint32_t)(o2 * 255.0f * blend + (float)n2 * a + 0.5f);
    return n0 | n1 << 8 | n2 << 16 | 0xffu << 24;
}

/* The pixels of one chunk along the curve, with the worker's copy of the
 * state; returns how many (the last chunk may be short). */
static uint32_t fl_chunk(struct frameless *fl, const frame_state *fs, trace_ctx *tc, uint32_t chunk, uint32_t pass)
{
    uint32_t first = chunk * CHUNK, last = first + CHUNK;
    if (last > fl->order_count) last = fl->order_count;
    for (uint32_t k = first; k < last; k++) {
        uint32_t idx = fl->order[k];
        int x = (int)(idx % (uint32_t)fl->width), y = (int)(idx / (uint32_t)fl->width);
        vec3 col = tile_kernel_pixel(fs, tc, x, y, pass, NULL);
        uint32_t old = fl->blend > 0.0f ? atomic_load_explicit(&fl->pixels[idx], memory_order_relaxed) : 0;
        atomic_store_explicit(&fl->pixels[idx], blend_pixel(old, col, fl->blend), memory_order_relaxed);
    }
    return last - first;
}

/* 1 when the worker should stop: told to, or a cancel was requested (then
 * it stops as frameless_stop would; the pool still joins it there). */
static int fl_should_stop(struct frameless *fl)
{
    if (atomic_load_explicit(&fl->stop, memory_order_relaxed)) return 1;
    if (!ctx_cancel_requested(fl->ctx)) return 0;
    atomic_store_explicit(&fl->stop, 1, memory_order_relaxed);
    return 1;
}

static void fl_task(void *arg, int worker)
{
    struct frameless *fl = arg;
    fl_worker *me = &fl->w[worker];
    frame_state fs;
    if (frame_state_init(&fs, fl->state.volume_count)) return;
    uint64_t version = UINT64_MAX;
    trace_ctx tc = {fl->scene, fs.styles, 0};
    uint32_t pass = 0;
    while (!atomic_load_explicit(&fl->stop, memory_order_relaxed)) {
        for (uint32_t c = 0; c < me->chunk_count; c++) {
            if (fl_should_stop(fl)) break;
            pthread_mutex_lock(&fl->lock);
            if (fl->version != version) {
                frame_state_copy(&fs, &fl->state);
                version = fl->version;
            }
            pthread_mutex_unlock(&fl->lock);
            uint32_t done = fl_chunk(fl, &fs, &tc, me->chunks[c], pass);
            atomic_fetch_add_explicit(&me->pixels, done, memory_order_relaxed);
            if (atomic_load_explicit(&me->seen_version, memory_order_relaxed) != version) {
                atomic_store_explicit(&me->seen_ns, clock_now_ns(), memory_order_relaxed);
                atomic_store_explicit(&me->seen_version, version, memory_order_release);
            }
        }
        pass++; /* later passes jitter: the image refines while still */
        if (!atomic_load_explicit(&fl->stop, memory_order_relaxed))
            atomic_fetch_add_explicit(&me->passes, 1, memory_order_relaxed);
    }
    frame_state_free(&fs);
}

static void fl_free(struct frameless *fl)
{
    if (!fl) return;
    if (fl->w)
        for (int i = 0; i < fl->threads; i++) mem_free(fl->w[i].chunks);
    mem_free_aligned(fl->w);
    mem_free(fl->order);
    mem_free((void *)fl->pixels);
    frame_state_free(&fl->state);
    pthread_mutex_destroy(&fl->lock);
    mem_free(fl);
}

/* Every pixel once, in Hilbert-curve order over the enclosing power-of-two square. */
static void fl_order_pixels(struct frameless *fl)
{
    uint32_t n = 1;
    while (n < (uint32_t)fl->width || n < (uint32_t)fl->height) n *= 2;
    for (uint64_t d = 0; d < (uint64_t)n * n; d++) {
        uint32_t x, y;
        hilbert_d2xy(n, (uint32_t)d, &x, &y);
        if (x < (uint32_t)fl->width && y < (uint32_t)fl->height) fl->order[fl->order_count++] = y * (uint32_t)fl->width + x;
    }
}

/* Chunks dealt round-robin to worker w, then shuffled: neighbouring chunks
 * of one worker land far apart in time. 0, or -1 out of memory. */
static int fl_deal_chunks(struct frameless *fl, int w, uint32_t chunks)
{
    fl_worker *wk = &fl->w[w];
    atomic_init(&wk->seen_version, UINT64_MAX);
    atomic_init(&wk->seen_ns, 0);
    atomic_init(&wk->pixels, 0);
    atomic_init(&wk->passes, 0);
    wk->chunk_count = 0;
    wk->chunks = mem_malloc(sizeof(uint32_t) * (chunks / (uint32_t)fl->threads + 1));
    if (!wk->chunks) return -1;
    for (uint32_t c = (uint32_t)w; c < chunks; c += (uint32_t)fl->threads) wk->chunks[wk->chunk_count++] = c;
    rng g = {rng_hash((uint32_t)w + 1)};
    for (uint32_t i = wk->chunk_count; i > 1; i--) {
        uint32_t j = (uint32_t)(rng_next(&g) * (float)i);
        if (j >= i) j = i - 1;
        uint32_t t = wk->chunks[i - 1];
        wk->chunks[i - 1] = wk->chunks[j];
        wk->chunks[j] = t;
    }
    return 0;
}

rtrt_status frameless_start(rtrt_context *ctx, const rtrt_scene *scene, const frame_state *first, float blend,
                            frameless **out)
{
    *out = NULL;
    if (!(blend >= 0.0f && blend < 1.0f)) return ctx_fail(ctx, RTRT_ERR_INVALID_ARGUMENT, "blend must be in [0, 1)");
    struct frameless *fl = mem_calloc(1, sizeof *fl);
    if (!fl) return ctx_fail(ctx, RTRT_ERR_OUT_OF_MEMORY, "out of memory");
    pthread_mutex_init(&fl->lock, NULL);
    fl->ctx = ctx;
    fl->scene = scene;
    fl->width = first->width;
    fl->height = first->height;
    fl->threads = ctx->pool->threads;
    fl->blend = blend;
    atomic_init(&fl->stop, 0);
    size_t npx = (size_t)fl->width * fl->height;
    fl->pixels = mem_calloc(npx, sizeof *fl->pixels);
    fl->order = mem_malloc(npx * sizeof *fl->order);
    fl->w = mem_alloc_aligned((size_t)fl->threads, sizeof *fl->w, 64);
    int bad = !fl->pixels || !fl->order || !fl->w || frame_state_init(&fl->state, first->volume_count);
    if (!bad) {
        frame_state_copy(&fl->state, first);
        fl_order_pixels(fl);
        uint32_t chunks = (fl->order_count + CHUNK - 1) / CHUNK;
        for (int w = 0; w < fl->threads && !bad; w++) bad = fl_deal_chunks(fl, w, chunks);
    }
    if (bad) {
        fl_free(fl);
        return ctx_fail(ctx, RTRT_ERR_OUT_OF_MEMORY, "out of memory");
    }
    pool_submit(ctx->pool, fl_task, fl);
    *out = fl;
    return RTRT_OK;
}

uint64_t frameless_update(frameless *fl, const rtrt_camera *camera)
{
    pthread_mutex_lock(&fl->lock);
    /* a degenerate camera changes nothing: the old version stands */
    uint64_t v = fl->version;
    if (frame_state_set_camera(&fl->state, camera) == 0) {
        frame_state_snapshot_scene(&fl->state, fl->scene);
        v = ++fl->version;
    }
    pthread_mutex_unlock(&fl->lock);
    return v;
}

uint64_t frameless_seen_ns(const frameless *fl, uint64_t version)
{
    uint64_t best = 0;
    for (int w = 0; w < fl->threads; w++) {
        uint64_t v = atomic_load_explicit(&fl->w[w].seen_version, memory_order_acquire);
        if (v == UINT64_MAX || v < version) continue;
        uint64_t t = atomic_load_explicit(&fl->w[w].seen_ns, memory_order_relaxed);
        if (best == 0 || t < best) best = t;
    }
    return best;
}

uint64_t frameless_pixels(const frameless *fl)
{
    uint64_t n = 0;
    for (int w = 0; w < fl->threads; w++) n += atomic_load_explicit(&fl->w[w].pixels, memory_order_relaxed);
    return n;
}

void frameless_passes(const frameless *fl, uint64_t *least, uint64_t *most)
{
    *least = UINT64_MAX;
    *most = 0;
    for (int w = 0; w < fl->threads; w++) {
        uint64_t p = atomic_load_explicit(&fl->w[w].passes, memory_order_relaxed);
        *least = p < *least ? p : *least;
        *most = p > *most ? p : *most;
    }
}

void frameless_read_rgba(const frameless *fl, uint8_t *rgba)
{
    size_t n = (size_t)fl->width * fl->height;
    for (size_t i = 0; i < n; i++) {
        uint32_t v = atomic_load_explicit(&fl->pixels[i], memory_order_relaxed);
        memcpy(rgba + 4 * i, &v, 4); /* packed little-endian: R first */
    }
}

void frameless_stop(frameless *fl)
{
    atomic_store_explicit(&fl->stop, 1, memory_order_relaxed);
    pool_sync(fl->ctx->pool); /* every worker has left fl_task */
    fl_free(fl);
}
