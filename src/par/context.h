/* context.h — the rtrt_context internals: worker pool, cancel flag, last error. */
#ifndef RTRT_CONTEXT_H
#define RTRT_CONTEXT_H

#include <stdatomic.h>

#include "rtrt.h"

struct pool;

struct rtrt_context {
    struct pool *pool;
    int threads;
    int barrier_spin;
    atomic_int cancel; /* set by rtrt_context_cancel, maybe from a signal handler */
    int header_version; /* the RTRT_VERSION_NUMBER the caller was compiled with */
    rtrt_progress_fn progress; /* rtrt_context_desc.progress: NULL = none */
    void *progress_user;
    char error[1024];
};

/* Reports done (0..1) of the job `what` to the context's progress callback, if any. */
static inline void ctx_progress(const rtrt_context *ctx, const char *what, double done)
{
    if (ctx && ctx->progress) ctx->progress(ctx->progress_user, what, done);
}

/* 1 when a cancel was requested: long loops poll this between units of work. */
static inline int ctx_cancel_requested(const rtrt_context *ctx)
{
    return ctx && atomic_load_explicit(&((rtrt_context *)ctx)->cancel, memory_order_relaxed);
}

/* The descriptors whose size the caller's header version decides (rtrt.h:
 * "how the API grows"). */
typedef enum ctx_desc_kind {
    CTX_DESC_FRAME = 0,
    CTX_DESC_VOLUME,
    CTX_DESC_TEXTURE,
    CTX_DESC_MESH_LOAD,
    CTX_DESC_SCENE_LOAD,
    CTX_DESC_EXR,
    CTX_DESC_DIST,
    CTX_DESC_KIND_COUNT
} ctx_desc_kind;

/* Copies into *local (size bytes, this library's layout) the part of the
 * caller's descriptor its header version declared, zeroing the rest (zero
 * means default); a NULL desc gives all zero. Returns local. */
void *ctx_desc_read(const rtrt_context *ctx, ctx_desc_kind kind, const void *desc, void *local, size_t size);
/* CTX_DESC(ctx, CTX_DESC_FRAME, frame, f): f, a local of the descriptor's
 * type, filled from frame (the comparison makes the compiler check the types). */
#define CTX_DESC(ctx, kind, desc, local) \
    ((void)sizeof((desc) == &(local)), ctx_desc_read((ctx), (kind), (desc), &(local), sizeof(local)))

/* Records a formatted message as the context's last error and returns code. */
rtrt_status ctx_fail(rtrt_context *ctx, rtrt_status code, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));

#endif
