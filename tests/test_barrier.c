/* test_barrier.c — no thread leaves an episode before all have arrived,
 * thousands of episodes, 2 to 64 threads (64 on 2 cores exercises the
 * futex sleep), and the pool's task slots. */
#include <pthread.h>
#include <stdatomic.h>

#include "../src/core/code_pages.h"
#include "../src/par/barrier.h"
#include "../src/par/pool.h"
#include "check.h"
#include "rtrt.h"

typedef struct episode_run {
    barrier b;
    int threads, episodes;
    atomic_uint *arrived; /* per episode */
    atomic_uint early;    /* threads that left before everyone arrived */
} episode_run;

static void *episode_thread(void *arg)
{
    episode_run *r = arg;
    for (int e = 0; e < r->episodes; e++) {
        atomic_fetch_add_explicit(&r->arrived[e], 1, memory_order_relaxed);
        barrier_wait(&r->b);
        if (atomic_load_explicit(&r->arrived[e], memory_order_relaxed) != (unsigned)r->threads)
            atomic_fetch_add_explicit(&r->early, 1, memory_order_relaxed);
    }
    return NULL;
}

static void run_episodes(int threads, int episodes, int spin)
{
    episode_run r;
    barrier_init(&r.b, (unsigned)threads, (unsigned)threads, spin);
    r.threads = threads;
    r.episodes = episodes;
    r.arrived = calloc((size_t)episodes, sizeof *r.arrived);
    atomic_init(&r.early, 0);
    pthread_t tid[64];
    for (int i = 0; i < threads; i++) pthread_create(&tid[i], NULL, episode_thread, &r);
    for (int i = 0; i < threads; i++) pthread_join(tid[i], NULL);
    unsigned total = 0;
    for (int e = 0; e < episodes; e++) total += atomic_load(&r.arrived[e]);
    CHECK(atomic_load(&r.early) == 0, "%d threads: %u early departures", threads, atomic_load(&r.early));
    CHECK(total == (unsigned)(threads * episodes), "%d threads: %u arrivals, expected %d", threads, total,
          threads * episodes);
    free(r.arrived);
}

static void test_episodes(void)
{
    run_episodes(2, 5000, 0);
    run_episodes(3, 3000, 0);
    run_episodes(8, 2000, 0);
}

static void test_oversubscribed(void)
{
    run_episodes(64, 300, 0);
    run_episodes(16, 1000, 1); /* almost no spinning: every wait sleeps */
}

typedef struct count_task {
    atomic_uint calls;
    atomic_uint workers_seen[64];
} count_task;

static void count_worker(void *arg, int worker)
{
    count_task *t = arg;
    atomic_fetch_add(&t->calls, 1);
    atomic_fetch_add(&t->workers_seen[worker], 1);
}

static void test_pool(void)
{
    const int sizes[] = {1, 2, 5, 64};
    for (int s = 0; s < 4; s++) {
        pool *p = pool_create(sizes[s], 0);
        CHECK(p && p->threads == sizes[s], "pool of %d", sizes[s]);
        count_task t;
        memset(&t, 0, sizeof t);
        int rounds = sizes[s] > 8 ? 50 : 500;
        /* pipelined: submit k+1 before k is known finished, then sync */
        for (int i = 0; i < rounds; i++) pool_submit(p, count_worker, &t);
        pool_sync(p);
        CHECK(atomic_load(&t.calls) == (unsigned)(rounds * sizes[s]), "%d workers: %u task calls, expected %d",
              sizes[s], atomic_load(&t.calls), rounds * sizes[s]);
        for (int w = 0; w < sizes[s]; w++)
            CHECK(atomic_load(&t.workers_seen[w]) == (unsigned)rounds, "worker %d ran %u times", w,
                  atomic_load(&t.workers_seen[w]));
        pool_destroy(p);
    }
    CHECK(pool_create(0, 0) == NULL && pool_create(RTRT_MAX_THREADS + 1, 0) == NULL, "bad sizes refused");
}

/* The public benchmark (rtrt bench barrier): every kind gives positive,
 * ordered figures; a bad descriptor is refused, not run. */
static void test_benchmark(void)
{
    static const rtrt_barrier_bench_kind kinds[] = {RTRT_BARRIER_BENCH_RTRT, RTRT_BARRIER_BENCH_PTHREAD,
                                                    RTRT_BARRIER_BENCH_FRAME, RTRT_BARRIER_BENCH_FRAME_MASTER_SPINS};
    for (int k = 0; k < 4; k++) {
        rtrt_barrier_bench_desc d = {kinds[k], 3, 200};
        rtrt_barrier_bench_result r = {-1, -1, -1};
        CHECK(rtrt_barrier_benchmark(&d, &r) == RTRT_OK, "kind %d failed", k);
        CHECK(r.mean_ns > 0 && r.median_ns > 0 && r.total_s > 0, "kind %d: mean %g median %g total %g", k, r.mean_ns,
              r.median_ns, r.total_s);
        /* 200 episodes of at least the median half of them each: the run took that long */
        CHECK(r.total_s * 1e9 >= r.median_ns * 100, "kind %d: total %g s shorter than its episodes", k, r.total_s);
    }
    rtrt_barrier_bench_result r;
    rtrt_barrier_bench_desc one = {RTRT_BARRIER_BENCH_RTRT, 1, 10}, neg = {RTRT_BARRIER_BENCH_RTRT, 2, -5},
                            kind = {(rtrt_barrier_bench_kind)9, 2, 10};
    CHECK(rtrt_barrier_benchmark(&one, &r) == RTRT_ERR_INVALID_ARGUMENT, "1 thread accepted");
    CHECK(rtrt_barrier_benchmark(&neg, &r) == RTRT_ERR_INVALID_ARGUMENT, "negative episodes accepted");
    CHECK(rtrt_barrier_benchmark(&kind, &r) == RTRT_ERR_INVALID_ARGUMENT, "unknown kind accepted");
    double ns = -1;
    CHECK(rtrt_sim_cost_measure(RTRT_SIM_COST_BARRIER, &ns) == RTRT_OK && ns > 0, "measured barrier cost %g", ns);
}

/* The workers' code-page shares (core/code_pages.c): the object holding
 * the pool is found, its read-only pages are split without gap or overlap
 * for any number of workers (more workers than pages too), and bad shares
 * read nothing. */
static void test_code_pages(void)
{
    int whole = code_pages_touch(0, 1);
    CHECK(whole > 2, "the read-only segments of this object: %d pages", whole);
    for (int parts = 2; parts <= 9; parts++) {
        int sum = 0, most = 0;
        for (int i = 0; i < parts; i++) {
            int n = code_pages_touch(i, parts);
            sum += n;
            most = n > most ? n : most;
        }
        CHECK(sum == whole, "%d shares: %d pages, whole %d", parts, sum, whole);
        CHECK(most <= whole / parts + 2 * 4, "%d shares: the largest %d of %d pages", parts, most, whole);
    }
    int sum = 0;
    for (int i = 0; i < 4 * whole; i++) sum += code_pages_touch(i, 4 * whole);
    CHECK(sum == whole, "more shares than pages: %d, whole %d", sum, whole);
    CHECK(code_pages_touch(0, 0) == 0 && code_pages_touch(-1, 2) == 0 && code_pages_touch(2, 2) == 0, "bad shares");
}

TEST_MAIN({"episodes", test_episodes}, {"oversubscribed", test_oversubscribed}, {"pool", test_pool}, {"code_pages", test_code_pages},
          {"benchmark", test_benchmark})
