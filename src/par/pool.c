/* pool.c — worker threads looping on the frame barrier. */
#include "pool.h"

#include <signal.h>
#include <stdlib.h>

#include "../core/memory.h"

typedef struct worker_start {
    pool *p;
    int index;
} worker_start;

static void *worker_main(void *arg)
{
    worker_start ws = *(worker_start *)arg;
    mem_free(arg);
    pool *p = ws.p;
    for (unsigned k = 0;; k++) {
        barrier_wait(&p->bar);
        const pool_slot *s = &p->slot[k & 1];
        if (s->quit) break;
        if (s->fn) s->fn(s->arg, ws.index);
    }
    return NULL;
}

pool *pool_create(int threads, int barrier_spin)
{
    if (threads < 1 || threads > RTRT_MAX_THREADS) return NULL;
    /* the barrier inside keeps its counters on their own cache lines */
    pool *p = mem_alloc_aligned(1, sizeof *p, _Alignof(pool));
    if (!p) return NULL;
    p->tids = mem_calloc((size_t)threads, sizeof *p->tids);
    if (!p->tids) {
        mem_free_aligned(p);
        return NULL;
    }
    /* the workers and the master; only the workers spin (the master passes
     * spin 0: it never holds a core that a worker needs) */
    barrier_init(&p->bar, (unsigned)threads + 1, (unsigned)threads, barrier_spin);
    /* workers take no asynchronous signals: a handler (SIGINT -> cancel)
     * runs on the application's own threads, never on one the pool joins
     * and frees under it */
    sigset_t all, old;
    sigfillset(&all);
    pthread_sigmask(SIG_BLOCK, &all, &old);
    pthread_attr_t attr;
    pthread_attr_init(&attr);
    pthread_attr_setstacksize(&attr, 1u << 20);
    for (int i = 0; i < threads; i++) {
        worker_start *ws = mem_malloc(sizeof *ws);
        if (ws) *ws = (worker_start){p, i};
        if (!ws || pthread_create(&p->tids[i], &attr, worker_main, ws) != 0) {
            mem_free(ws);
            /* arrive in place of the workers that never started, so the
             * quit episode in pool_destroy can complete */
            for (int k = i; k < threads; k++) barrier_arrive(&p->bar);
            p->threads = i;
            pthread_sigmask(SIG_SETMASK, &old, NULL);
            pool_destroy(p);
            pthread_attr_destroy(&attr);
            return NULL;
        }
        p->threads = i + 1;
    }
    pthread_attr_destroy(&attr);
    pthread_sigmask(SIG_SETMASK, &old, NULL);
    return p;
}

void pool_submit(pool *p, pool_task_fn fn, void *arg)
{
    pool_slot *s = &p->slot[p->submitted & 1];
    s->fn = fn;
    s->arg = arg;
    s->quit = 0;
    p->submitted++;
    p->busy = fn != NULL;
    /* the workers own the cores; the master sleeps rather than spins */
    barrier_wait_spin(&p->bar, 0);
}

void pool_sync(pool *p)
{
    if (p->busy) pool_submit(p, NULL, NULL);
}

void pool_run(pool *p, pool_task_fn fn, void *arg)
{
    pool_submit(p, fn, arg);
    pool_sync(p);
}

void pool_destroy(pool *p)
{
    if (!p) return;
    if (p->threads > 0) {
        pool_slot *s = &p->slot[p->submitted & 1];
        s->fn = NULL;
        s->quit = 1;
        p->submitted++;
        barrier_wait(&p->bar);
        for (int i = 0; i < p->threads; i++) pthread_join(p->tids[i], NULL);
    }
    mem_free(p->tids);
    mem_free_aligned(p);
}
