/* frameless.c — rendering with no frame barrier (RTRT.md §4). Each worker
 * loops over its own scattered pixels until told to stop; the display reads
 * whatever is there. The camera is handed over under a mutex once per chunk
 * (a few microseconds of work), never per pixel. */
#include <stdlib.h>
#include <string.h>

#include "../core/clock.h"
#include "../core/memory.h"
#include "../core/rng.h"
#include "renderer.h"

#define CHUNK 64 /* pixels between camera checks */

typedef struct fl_worker {
    _Alignas(64) atomic_uint_least64_t seen_version; /* newest camera this worker has finished pixels with */
    atomic_uint_least64_t seen_ns;
    atomic_uint_least64_t pixels;
    atomic_uint_least64_t passes; /* complete passes over this worker's pixels */
    uint32_t *chunks;
    uint32_t chunk_count;
} fl_worker;

struct frameless {
    rtrt_renderer *r;
    int width, height, threads;
    float blend;
    shade_settings shade;
    pthread_mutex_t lock; /* guards cam, shade, styles, version */
    camera_basis cam;
    rtrt_volume_style *styles;
    uint64_t version;
    atomic_int stop;
    _Atomic uint32_t *pixels; /* row-major packed RGBA8 */
    uint32_t *order;          /* pixel indices along the Hilbert curve */
    uint32_t order_count;
    fl_worker *w;
};

uint64_t rtrt_now_ns(void) { return clock_now_ns(); }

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

static void fl_task(void *arg, int worker)
{
    struct frameless *fl = arg;
    fl_worker *me = &fl->w[worker];
    const rtrt_scene *scene = fl->r->scene;
    uint32_t nvol = scene->volumes_count;
    rtrt_volume_style *styles = mem_calloc(nvol + 1, sizeof *styles);
    if (!styles) return;
    camera_basis cam;
    shade_settings shade = {0};
    uint64_t version = UINT64_MAX;
    trace_ctx tc = {scene, styles, 0};
    uint32_t pass = 0;
    while (!atomic_load_explicit(&fl->stop, memory_order_relaxed)) {
        for (uint32_t c = 0; c < me->chunk_count; c++) {
            if (atomic_load_explicit(&fl->stop, memory_order_relaxed)) break;
            if (ctx_cancel_requested(fl->r->ctx)) {
                /* stop as rtrt_frameless_stop would; the pool still joins us there */
                atomic_store_explicit(&fl->stop, 1, memory_order_relaxed);
                break;
            }
            pthread_mutex_lock(&fl->lock);
            if (fl->version != version) {
                cam = fl->cam;
                shade = fl->shade;
                memcpy(styles, fl->styles, nvol * sizeof *styles);
                version = fl->version;
            }
            pthread_mutex_unlock(&fl->lock);
            uint32_t first = me->chunks[c] * CHUNK, last = first + CHUNK;
            if (last > fl->order_count) last = fl->order_count;
            for (uint32_t k = first; k < last; k++) {
                uint32_t idx = fl->order[k];
                int x = (int)(idx % (uint32_t)fl->width), y = (int)(idx / (uint32_t)fl->width);
                vec3 col = render_pixel(&cam, &shade, &tc, x, y, pass, NULL);
                if (fl->blend > 0.0f) {
                    uint32_t old = atomic_load_explicit(&fl->pixels[idx], memory_order_relaxed);
                    float a = 1.0f - fl->blend;
                    /* blend in display space: cheap, and the decay is what is seen */
                    float o0 = (float)(old & 255) / 255.0f, o1 = (float)((old >> 8) & 255) / 255.0f,
                          o2 = (float)((old >> 16) & 255) / 255.0f;
                    uint32_t n0 = to_srgb(col.x), n1 = to_srgb(col.y), n2 = to_srgb(col.z);
                    n0 = (uint32_t)(o0 * 255.0f * fl->blend + (float)n0 * a + 0.5f);
                    n1 = (uint32_t)(o1 * 255.0f * fl->blend + (float)n1 * a + 0.5f);
                    n2 = (uint32_t)(o2 * 255.0f * fl->blend + (float)n2 * a + 0.5f);
                    atomic_store_explicit(&fl->pixels[idx], n0 | n1 << 8 | n2 << 16 | 0xffu << 24, memory_order_relaxed);
                } else {
                    uint32_t v = (uint32_t)to_srgb(col.x) | (uint32_t)to_srgb(col.y) << 8 |
                                 (uint32_t)to_srgb(col.z) << 16 | 0xffu << 24;
                    atomic_store_explicit(&fl->pixels[idx], v, memory_order_relaxed);
                }
            }
            atomic_fetch_add_explicit(&me->pixels, last - first, memory_order_relaxed);
            if (atomic_load_explicit(&me->seen_version, memory_order_relaxed) != version) {
                atomic_store_explicit(&me->seen_ns, clock_now_ns(), memory_order_relaxed);
                atomic_store_explicit(&me->seen_version, version, memory_order_release);
            }
        }
        pass++; /* later passes jitter: the image refines while still */
        if (!atomic_load_explicit(&fl->stop, memory_order_relaxed))
            atomic_fetch_add_explicit(&me->passes, 1, memory_order_relaxed);
    }
    mem_free(styles);
}

static void fl_free(struct frameless *fl)
{
    if (!fl) return;
    if (fl->w)
        for (int i = 0; i < fl->threads; i++) mem_free(fl->w[i].chunks);
    mem_free_aligned(fl->w);
    mem_free(fl->order);
    mem_free((void *)fl->pixels);
    mem_free(fl->styles);
    pthread_mutex_destroy(&fl->lock);
    mem_free(fl);
}

rtrt_status rtrt_frameless_start(rtrt_renderer *r, const rtrt_frame_desc *f, float blend)
{
    if (r->fl) return ctx_fail(r->ctx, RTRT_ERR_INVALID_ARGUMENT, "frameless rendering is already running");
    if (!(blend >= 0.0f && blend < 1.0f)) return ctx_fail(r->ctx, RTRT_ERR_INVALID_ARGUMENT, "blend must be in [0, 1)");
    rtrt_renderer_finish(r);
    struct frameless *fl = mem_calloc(1, sizeof *fl);
    if (!fl) return ctx_fail(r->ctx, RTRT_ERR_OUT_OF_MEMORY, "out of memory");
    pthread_mutex_init(&fl->lock, NULL);
    fl->r = r;
    fl->width = r->fb.width;
    fl->height = r->fb.height;
    fl->threads = r->ctx->pool->threads;
    fl->blend = blend;
    fl->shade = (shade_settings){f->max_depth > 0 ? f->max_depth : 4, !f->no_shadows, r->scene->background};
    atomic_init(&fl->stop, 0);
    if (camera_setup(&f->camera, fl->width, fl->height, &fl->cam)) {
        fl_free(fl);
        return ctx_fail(r->ctx, RTRT_ERR_INVALID_ARGUMENT, "degenerate camera");
    }
    size_t npx = (size_t)fl->width * fl->height;
    fl->pixels = mem_calloc(npx, sizeof *fl->pixels);
    fl->order = mem_malloc(npx * sizeof *fl->order);
    fl->styles = mem_calloc(r->scene->volumes_count + 1, sizeof *fl->styles);
    fl->w = mem_alloc_aligned((size_t)fl->threads, sizeof *fl->w, 64);
    if (!fl->pixels || !fl->order || !fl->styles || !fl->w) {
        fl_free(fl);
        return ctx_fail(r->ctx, RTRT_ERR_OUT_OF_MEMORY, "out of memory");
    }
    for (uint32_t v = 0; v < r->scene->volumes_count; v++) fl->styles[v] = r->scene->volumes[v].style;
    uint32_t n = 1;
    while (n < (uint32_t)fl->width || n < (uint32_t)fl->height) n *= 2;
    for (uint64_t d = 0; d < (uint64_t)n * n; d++) {
        uint32_t x, y;
        hilbert_d2xy(n, (uint32_t)d, &x, &y);
        if (x < (uint32_t)fl->width && y < (uint32_t)fl->height) fl->order[fl->order_count++] = y * (uint32_t)fl->width + x;
    }
    uint32_t chunks = (fl->order_count + CHUNK - 1) / CHUNK;
    for (int w = 0; w < fl->threads; w++) {
        fl_worker *wk = &fl->w[w];
        atomic_init(&wk->seen_version, UINT64_MAX);
        atomic_init(&wk->seen_ns, 0);
        atomic_init(&wk->pixels, 0);
        atomic_init(&wk->passes, 0);
        wk->chunks = mem_malloc(sizeof(uint32_t) * (chunks / (uint32_t)fl->threads + 1));
        if (!wk->chunks) {
            fl_free(fl);
            return ctx_fail(r->ctx, RTRT_ERR_OUT_OF_MEMORY, "out of memory");
        }
        for (uint32_t c = (uint32_t)w; c < chunks; c += (uint32_t)fl->threads) wk->chunks[wk->chunk_count++] = c;
        /* shuffle: neighbouring chunks of one worker land far apart in time */
        rng g = {rng_hash((uint32_t)w + 1)};
        for (uint32_t i = wk->chunk_count; i > 1; i--) {
            uint32_t j = (uint32_t)(rng_next(&g) * (float)i);
            if (j >= i) j = i - 1;
            uint32_t t = wk->chunks[i - 1];
            wk->chunks[i - 1] = wk->chunks[j];
            wk->chunks[j] = t;
        }
    }
    r->fl = fl;
    pool_submit(r->ctx->pool, fl_task, fl);
    return RTRT_OK;
}

uint64_t rtrt_frameless_update(rtrt_renderer *r, const rtrt_camera *camera)
{
    struct frameless *fl = r->fl;
    if (!fl) return 0;
    camera_basis cb;
    if (camera_setup(camera, fl->width, fl->height, &cb)) return fl->version;
    pthread_mutex_lock(&fl->lock);
    fl->cam = cb;
    fl->shade.background = r->scene->background;
    for (uint32_t v = 0; v < r->scene->volumes_count; v++) fl->styles[v] = r->scene->volumes[v].style;
    uint64_t v = ++fl->version;
    pthread_mutex_unlock(&fl->lock);
    return v;
}

uint64_t rtrt_frameless_seen_ns(const rtrt_renderer *r, uint64_t version)
{
    const struct frameless *fl = r->fl;
    if (!fl) return 0;
    uint64_t best = 0;
    for (int w = 0; w < fl->threads; w++) {
        uint64_t v = atomic_load_explicit(&fl->w[w].seen_version, memory_order_acquire);
        if (v == UINT64_MAX || v < version) continue;
        uint64_t t = atomic_load_explicit(&fl->w[w].seen_ns, memory_order_relaxed);
        if (best == 0 || t < best) best = t;
    }
    return best;
}

uint64_t rtrt_frameless_pixels(const rtrt_renderer *r)
{
    const struct frameless *fl = r->fl;
    uint64_t n = 0;
    if (fl)
        for (int w = 0; w < fl->threads; w++) n += atomic_load_explicit(&fl->w[w].pixels, memory_order_relaxed);
    return n;
}

void rtrt_frameless_passes(const rtrt_renderer *r, uint64_t *least, uint64_t *most)
{
    const struct frameless *fl = r->fl;
    *least = fl ? UINT64_MAX : 0;
    *most = 0;
    if (!fl) return;
    for (int w = 0; w < fl->threads; w++) {
        uint64_t p = atomic_load_explicit(&fl->w[w].passes, memory_order_relaxed);
        *least = p < *least ? p : *least;
        *most = p > *most ? p : *most;
    }
}

void rtrt_frameless_read_rgba(const rtrt_renderer *r, uint8_t *rgba)
{
    const struct frameless *fl = r->fl;
    if (!fl) return;
    size_t n = (size_t)fl->width * fl->height;
    for (size_t i = 0; i < n; i++) {
        uint32_t v = atomic_load_explicit(&fl->pixels[i], memory_order_relaxed);
        memcpy(rgba + 4 * i, &v, 4); /* packed little-endian: R first */
    }
}

void rtrt_frameless_stop(rtrt_renderer *r)
{
    struct frameless *fl = r->fl;
    if (!fl) return;
    atomic_store_explicit(&fl->stop, 1, memory_order_relaxed);
    pool_sync(r->ctx->pool); /* every worker has left fl_task */
    r->fl = NULL;
    fl_free(fl);
}
