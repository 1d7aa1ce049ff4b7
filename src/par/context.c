/* context.c — the context: the worker pool it owns, the cancel flag, the
 * last error, and the status strings. It sits in par/ because it starts
 * the pool; everything above reports errors through it. */
#include "context.h"

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "pool.h"
#include "../core/cpu.h"
#include "../core/memory.h"

const char *rtrt_status_string(rtrt_status status)
{
    static const char *const names[] = {
#define RTRT_STATUS_TEXT_(name, text) text,
        RTRT_STATUS_LIST(RTRT_STATUS_TEXT_)
#undef RTRT_STATUS_TEXT_
    };
    if ((int)status < 0 || status >= RTRT_STATUS_COUNT) return "unknown status";
    return names[status];
}

rtrt_status ctx_fail(rtrt_context *ctx, rtrt_status code, const char *fmt, ...)
{
    if (ctx) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(ctx->error, sizeof ctx->error, fmt, ap);
        va_end(ap);
        /* one line, whatever a file name or a key from a file held: control
         * characters (a newline in a scene's material name) become '?' */
        for (char *c = ctx->error; *c; c++)
            if ((unsigned char)*c < 0x20 || *c == 0x7f) *c = '?';
    }
    return code;
}

static rtrt_status ctx_start_pool(rtrt_context *ctx, int threads)
{
    if (threads == 0) threads = cpu_online_cores();
    if (threads < 1 || threads > RTRT_MAX_THREADS)
        return ctx_fail(ctx, RTRT_ERR_INVALID_ARGUMENT, "thread count %d is outside 1..%d", threads,
                        RTRT_MAX_THREADS);
    struct pool *p = pool_create(threads, ctx->barrier_spin);
    if (!p) return ctx_fail(ctx, RTRT_ERR_OUT_OF_MEMORY, "cannot start %d worker threads", threads);
    ctx->pool = p;
    ctx->threads = threads;
    return RTRT_OK;
}

/* What each descriptor measured in the releases before one that lengthened
 * it: a caller whose header is older than `until` reads only `size[kind]`
 * bytes of that descriptor (0: unchanged then). When a release appends
 * fields to a descriptor, it appends a row {its RTRT_VERSION_NUMBER, the
 * old sizeof} here. 0.6.0 is the first versioned header; the first row is
 * a placeholder that applies to no caller. 0.7.0 appended
 * rtrt_dist_desc.accumulation (0.6.0's rtrt_dist_desc: four ints). */
static const struct {
    int until;
    size_t size[CTX_DESC_KIND_COUNT];
    size_t context_desc; /* rtrt_context_desc, read before a context exists */
} desc_history[] = {
    {0, {0}, 0},
    {700, {[CTX_DESC_DIST] = 4 * sizeof(int)}, 0},
};

static size_t desc_size(int header_version, int kind, size_t size)
{
    for (size_t i = 0; i < sizeof desc_history / sizeof desc_history[0]; i++) {
        size_t s = kind < 0 ? desc_history[i].context_desc : desc_history[i].size[kind];
        if (header_version < desc_history[i].until && s && s < size) size = s;
    }
    return size;
}

static void *desc_copy(int header_version, int kind, const void *desc, void *local, size_t size)
{
    size_t n = desc ? desc_size(header_version, kind, size) : 0;
    if (n) memcpy(local, desc, n);
    memset((char *)local + n, 0, size - n);
    return local;
}

void *ctx_desc_read(const rtrt_context *ctx, ctx_desc_kind kind, const void *desc, void *local, size_t size)
{
    return desc_copy(ctx ? ctx->header_version : RTRT_VERSION_NUMBER, (int)kind, desc, local, size);
}

const char *rtrt_version(void) { return RTRT_VERSION_STRING; }

int rtrt_version_number(void) { return RTRT_VERSION_NUMBER; }

int rtrt_context_header_version(const rtrt_context *ctx) { return ctx->header_version; }

/* The function behind the macro of the same name (the parentheses keep the
 * macro from expanding): for callers that link by name, as this library. */
rtrt_status(rtrt_context_create)(const rtrt_context_desc *desc, rtrt_context **out)
{
    return rtrt_context_create_versioned(RTRT_VERSION_NUMBER, desc, out);
}

rtrt_status rtrt_context_create_versioned(int header_version, const rtrt_context_desc *desc, rtrt_context **out)
{
    *out = NULL;
    /* a newer header may have fields this library would not read: refuse
     * rather than silently ignore what the caller asked for */
    if (header_version < 600 || header_version > RTRT_VERSION_NUMBER) return RTRT_ERR_UNSUPPORTED;
    rtrt_context_desc d;
    desc_copy(header_version, -1, desc, &d, sizeof d);
    rtrt_context *ctx = mem_calloc(1, sizeof *ctx);
    if (!ctx) return RTRT_ERR_OUT_OF_MEMORY;
    ctx->header_version = header_version;
    ctx->barrier_spin = d.barrier_spin;
    ctx->progress = d.progress;
    ctx->progress_user = d.progress_user;
    rtrt_status st = ctx_start_pool(ctx, d.threads);
    if (st != RTRT_OK) {
        /* no context survives to carry the message: print nothing, return code */
        mem_free(ctx);
        return st;
    }
    *out = ctx;
    return RTRT_OK;
}

void rtrt_context_destroy(rtrt_context *ctx)
{
    if (!ctx) return;
    pool_destroy(ctx->pool);
    mem_free(ctx);
}

const char *rtrt_context_last_error(const rtrt_context *ctx) { return ctx ? ctx->error : ""; }

int rtrt_context_threads(const rtrt_context *ctx) { return ctx->threads; }

rtrt_status rtrt_context_set_threads(rtrt_context *ctx, int threads)
{
    if (threads == ctx->threads) return RTRT_OK;
    struct pool *old = ctx->pool;
    int old_threads = ctx->threads;
    rtrt_status st = ctx_start_pool(ctx, threads);
    if (st != RTRT_OK) {
        ctx->pool = old;
        ctx->threads = old_threads;
        return st;
    }
    pool_destroy(old);
    return RTRT_OK;
}

_Static_assert(ATOMIC_INT_LOCK_FREE == 2, "rtrt_context_cancel must be async-signal-safe");

void rtrt_context_cancel(rtrt_context *ctx) { atomic_store_explicit(&ctx->cancel, 1, memory_order_relaxed); }

void rtrt_context_resume(rtrt_context *ctx) { atomic_store_explicit(&ctx->cancel, 0, memory_order_relaxed); }

int rtrt_context_cancelled(const rtrt_context *ctx) { return ctx_cancel_requested(ctx); }
