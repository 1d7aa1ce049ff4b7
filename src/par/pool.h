/* pool.h — the persistent worker pool. Workers are created once and meet
 * the master at one barrier per task (a frame, or a parallel build step).
 * Two task slots alternate, so the master can prepare task k+1 while the
 * workers still run task k. */
#ifndef RTRT_POOL_H
#define RTRT_POOL_H

#include <pthread.h>

#include "barrier.h"
#include "rtrt.h" /* RTRT_MAX_THREADS */

typedef void (*pool_task_fn)(void *arg, int worker);

typedef struct pool_slot {
    pool_task_fn fn; /* NULL: nothing to do this round */
    void *arg;
    int quit;
} pool_slot;

typedef struct pool {
    int threads;
    pthread_t *tids;
    void **stacks; /* each worker's own 2 MiB stack (pool.c), or NULL: glibc's */
    barrier bar;
    pool_slot slot[2];
    unsigned submitted; /* tasks submitted so far (master only) */
    int busy;           /* a task other than an empty one may be in flight */
} pool;

pool *pool_create(int threads, int barrier_spin);
void pool_destroy(pool *p);
/* Queues fn(arg, worker) on every worker; returns when the task before it
 * has finished on all workers (that task's results are then visible). */
void pool_submit(pool *p, pool_task_fn fn, void *arg);
/* Waits for the task in flight. */
void pool_sync(pool *p);
/* submit + sync. */
void pool_run(pool *p, pool_task_fn fn, void *arg);

#endif
