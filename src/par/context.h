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

/* Records a formatted message as the context's last error and returns code. */
rtrt_status ctx_fail(rtrt_context *ctx, rtrt_status code, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));

#endif
