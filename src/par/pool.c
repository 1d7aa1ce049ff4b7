/* pool.c — worker threads looping on the frame barrier. */
#include "pool.h"

#include <signal.h>
#include <stdint.h>
#include <stdlib.h>
#include <sys/mman.h>

#include "../core/code_pages.h"
#include "../core/memory.h"

typedef struct worker_start {
    pool *p;
    int index, count;
} worker_start;

static void *worker_main(void *arg)
{
    worker_start ws = *(worker_start *)arg;
    mem_free(arg);
    pool *p = ws.p;
    /* idle until its first task (the set-up before a frame runs on the
     * master): meanwhile the library's code is mapped into the process, a
     * share a worker, so a first frame does not stall on it (core/code_pages.c) */
    code_pages_touch(ws.index, ws.count);
    for (unsigned k = 0;; k++) {
        barrier_wait(&p->bar);
        const pool_slot *s = &p->slot[k & 1];
        if (s->quit) break;
        if (s->fn) s->fn(s->arg, ws.index);
    }
    return NULL;
}

/* A worker's stack: one 2 MiB page of its own (mapped 2 MiB-aligned,
 * advised huge) with a PROT_NONE guard page below it. glibc's 1 MiB stacks
 * are fresh 4 KiB pages, and on this project's VMs each costs ~12 us at its
 * first touch: a tetra render's workers took ~27 of them each inside the
 * frame (the tile kernel's and the shading's stack frames), where one huge
 * page is one fault and its zeroing. Past STACK_HUGE_THREADS workers the
 * 2 MiB a worker would add up, and glibc's stacks are used. NULL: mapping
 * refused (glibc's stack then). */
#define STACK_SIZE ((size_t)2 << 20)
#define STACK_GUARD ((size_t)4096)
#define STACK_HUGE_THREADS 64

static void *stack_map(void)
{
#ifdef MADV_HUGEPAGE
    size_t span = STACK_GUARD + 2 * STACK_SIZE;
    char *m = mmap(NULL, span, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (m == MAP_FAILED) return NULL;
    uintptr_t a = ((uintptr_t)m + STACK_GUARD + STACK_SIZE - 1) & ~(uintptr_t)(STACK_SIZE - 1), g = a - STACK_GUARD;
    /* keep exactly [a - guard, a + size) */
    if (g > (uintptr_t)m) munmap(m, g - (uintptr_t)m);
    if ((uintptr_t)m + span > a + STACK_SIZE) munmap((void *)(a + STACK_SIZE), (uintptr_t)m + span - (a + STACK_SIZE));
    if (mprotect((void *)g, STACK_GUARD, PROT_NONE) != 0) {
        munmap((void *)g, STACK_GUARD + STACK_SIZE);
        return NULL;
    }
    (void)madvise((void *)a, STACK_SIZE, MADV_HUGEPAGE); /* advice: refused is fine */
    return (void *)a;
#else
    return NULL;
#endif
}

static void stack_unmap(void *stack)
{
    if (stack) munmap((char *)stack - STACK_GUARD, STACK_GUARD + STACK_SIZE);
}

pool *pool_create(int threads, int barrier_spin)
{
    if (threads < 1 || threads > RTRT_MAX_THREADS) return NULL;
    /* the barrier inside keeps its counters on their own cache lines */
    pool *p = mem_alloc_aligned(1, sizeof *p, _Alignof(pool));
    if (!p) return NULL;
    p->tids = mem_calloc((size_t)threads, sizeof *p->tids);
    p->stacks = mem_calloc((size_t)threads, sizeof *p->stacks);
    if (!p->tids || !p->stacks) {
        mem_free(p->tids);
        mem_free(p->stacks);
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
    pthread_attr_t attr, own;
    pthread_attr_init(&attr);
    pthread_attr_setstacksize(&attr, 1u << 20);
    for (int i = 0; i < threads; i++) {
        worker_start *ws = mem_malloc(sizeof *ws);
        if (ws) *ws = (worker_start){p, i, threads};
        const pthread_attr_t *use = &attr;
        if (threads <= STACK_HUGE_THREADS && (p->stacks[i] = stack_map()) != NULL) {
            pthread_attr_init(&own);
            pthread_attr_setstack(&own, p->stacks[i], STACK_SIZE);
            use = &own;
        }
        int bad = !ws || pthread_create(&p->tids[i], use, worker_main, ws) != 0;
        if (use == &own) pthread_attr_destroy(&own);
        if (bad) {
            stack_unmap(p->stacks[i]);
            p->stacks[i] = NULL;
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
    /* a stack of our own is the caller's to free, after the join */
    for (int i = 0; p->stacks && i < p->threads; i++) stack_unmap(p->stacks[i]);
    mem_free(p->stacks);
    mem_free(p->tids);
    mem_free_aligned(p);
}
