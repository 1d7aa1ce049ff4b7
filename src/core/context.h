/* context.h — the rtrt_context internals: worker pool and last error. */
#ifndef RTRT_CONTEXT_H
#define RTRT_CONTEXT_H

#include "rtrt.h"

struct pool;

struct rtrt_context {
    struct pool *pool;
    int threads;
    int barrier_spin;
    char error[1024];
};

/* Records a formatted message as the context's last error and returns code. */
rtrt_status ctx_fail(rtrt_context *ctx, rtrt_status code, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));

/* Number of online processors (at least 1). */
int ctx_online_cores(void);

#endif
