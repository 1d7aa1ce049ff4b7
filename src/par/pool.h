/* pool.h — the persistent worker pool. Workers are created once and meet
 * the master at one barrier per task (a frame, or a parallel build step).
 * Two task slots alternate, so the master can prepare task k+1 while the
 * workers still run task k. */
#ifndef RTRT_POOL_H
#define RTRT_POOL_H

#include <pthread.h>
#include <stdatomic.h>

#include "barrier.h"
#include "rtrt.h" /* RTRT_MAX_THREADS */

typedef void (*pool_task_fn)(void *arg, int worker);

typedef struct pool_slot {
    pool_task_fn fn; /* NULL: nothing to do this round */
    void *arg;
    int quit;
    unsigned linger_us; /* after fn, wait this long for the next task awake (pool_submit_linger) */
} pool_slot;

typedef struct pool {
    int threads;
    pthread_t *tids;
    void **stacks; /* each worker's own 2 MiB stack (pool.c), or NULL: glibc's */
    barrier bar;
    pool_slot slot[2];
    unsigned submitted; /* tasks submitted so far (master only) */
    int busy;           /* a task other than an empty one may be in flight */
    int oversubscribed; /* more workers than cores: none lingers */
    /* `submitted` as the workers see it: a lingering worker watches it */
    _Alignas(64) atomic_uint posted;
} pool;

pool *pool_create(int threads, int barrier_spin);
void pool_destroy(pool *p);
/* Queues fn(arg, worker) on every worker; returns when the task before it
 * has finished on all workers (that task's results are then visible). */
void pool_submit(pool *p, pool_task_fn fn, void *arg);
/* pool_submit, and each worker, after fn, waits up to linger_us awake
 * for the next task (spinning, and yielding its core to any thread that
 * wants it) before the barrier's own wait: a task that comes right after
 * starts without a sleeping worker's wake-up. The renderer's scene warm-up
 * before a first frame; none where the workers outnumber the cores. */
void pool_submit_linger(pool *p, pool_task_fn fn, void *arg, unsigned linger_us);
/* Waits for the task in flight. */
void pool_sync(pool *p);
/* submit + sync. */
void pool_run(pool *p, pool_task_fn fn, void *arg);

#endif
