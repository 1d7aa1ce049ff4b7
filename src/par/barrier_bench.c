/* barrier_bench.c — rtrt_barrier_benchmark: the latency of rtrt's frame
 * barrier against pthread_barrier_wait, measured in the same run; and the
 * barrier as frames use it: P workers and a master that sleeps, where the
 * cost that matters is from the last worker's arrival to every worker
 * running again. (`rtrt bench barrier` prints these; `rtrt simulate`
 * charges the barrier from them.) */
#include <pthread.h>
#include <stdlib.h>

#include "../core/clock.h"
#include "barrier.h"
#include "rtrt.h"

static int cmp_u64(const void *a, const void *b)
{
    uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
    return x < y ? -1 : x > y;
}

/* Mean and median of n per-episode costs (sorts them). */
static void summarise(uint64_t *cost, int n, rtrt_barrier_bench_result *out)
{
    double sum = 0;
    for (int e = 0; e < n; e++) sum += (double)cost[e];
    qsort(cost, (size_t)n, sizeof *cost, cmp_u64);
    out->mean_ns = sum / n;
    out->median_ns = (double)cost[n / 2];
}

/* ---- the tight loop: every party waits, nothing else ---- */

typedef struct bar_run {
    int use_pthread;
    barrier *rb;
    pthread_barrier_t *pb;
    int episodes;
    uint64_t *lat; /* per episode, measured by thread 0 */
} bar_run;

typedef struct bar_arg {
    bar_run *run;
    int index;
} bar_arg;

static void *bar_thread(void *arg)
{
    bar_arg *a = arg;
    bar_run *r = a->run;
    for (int e = 0; e < r->episodes; e++) {
        uint64_t t0 = a->index == 0 ? clock_now_ns() : 0;
        if (r->use_pthread)
            pthread_barrier_wait(r->pb);
        else
            barrier_wait(r->rb);
        if (a->index == 0) r->lat[e] = clock_now_ns() - t0;
    }
    return NULL;
}

static rtrt_status loop_time(int threads, int episodes, int use_pthread, rtrt_barrier_bench_result *out)
{
    barrier rb;
    pthread_barrier_t pb;
    barrier_init(&rb, (unsigned)threads, (unsigned)threads, 0);
    pthread_barrier_init(&pb, NULL, (unsigned)threads);
    bar_run run = {use_pthread, &rb, &pb, episodes, malloc(sizeof(uint64_t) * (size_t)episodes)};
    pthread_t *tid = malloc(sizeof *tid * (size_t)threads);
    bar_arg *args = malloc(sizeof *args * (size_t)threads);
    int started = 0, ok = run.lat && tid && args;
    uint64_t t0 = clock_now_ns();
    for (int i = 1; ok && i < threads; i++) {
        args[i] = (bar_arg){&run, i};
        if (pthread_create(&tid[i], NULL, bar_thread, &args[i]) != 0) break;
        started++;
    }
    ok = ok && started == threads - 1;
    if (ok) {
        args[0] = (bar_arg){&run, 0};
        bar_thread(&args[0]);
    } else {
        /* cannot happen short of resource exhaustion; let the started ones go */
        run.episodes = 0;
    }
    for (int i = 1; i <= started; i++) pthread_join(tid[i], NULL);
    out->total_s = (clock_now_ns() - t0) / 1e9;
    if (ok) summarise(run.lat, episodes, out);
    pthread_barrier_destroy(&pb);
    free(run.lat);
    free(tid);
    free(args);
    return ok ? RTRT_OK : RTRT_ERR_OUT_OF_MEMORY;
}

/* ---- the frame configuration ---- */

typedef struct frame_run {
    barrier b;
    int workers, episodes;
    uint64_t work_ns;       /* each worker's "frame" between two barriers */
    uint64_t *arrive, *out; /* [episode * workers + worker] */
} frame_run;

typedef struct frame_arg {
    frame_run *run;
    int index;
} frame_arg;

static void *frame_worker(void *arg)
{
    frame_arg *a = arg;
    frame_run *r = a->run;
    for (int e = 0; e < r->episodes; e++) {
        uint64_t t = clock_now_ns();
        while (clock_now_ns() - t < r->work_ns) {
        }
        r->arrive[(size_t)e * r->workers + a->index] = clock_now_ns();
        barrier_wait(&r->b);
        r->out[(size_t)e * r->workers + a->index] = clock_now_ns();
    }
    return NULL;
}

/* Per frame: the latest release minus the latest arrival. */
static void frame_costs(const frame_run *run, uint64_t *cost)
{
    for (int e = 0; e < run->episodes; e++) {
        uint64_t last_in = 0, last_out = 0;
        for (int w = 0; w < run->workers; w++) {
            uint64_t a = run->arrive[(size_t)e * run->workers + w], b = run->out[(size_t)e * run->workers + w];
            last_in = a > last_in ? a : last_in;
            last_out = b > last_out ? b : last_out;
        }
        cost[e] = last_out - last_in;
    }
}

/* The master arrives first (it submits the next frame while the workers
 * render this one) and waits without spinning, as pool_submit does.
 * master_spins counts it as a spinner, as the pool did before (P + 1
 * parties on P cores looked oversubscribed, so the workers slept too). */
static rtrt_status frame_time(int workers, int episodes, int master_spins, rtrt_barrier_bench_result *out)
{
    frame_run run = {.workers = workers, .episodes = episodes, .work_ns = 50000};
    barrier_init(&run.b, (unsigned)workers + 1, (unsigned)workers + (master_spins ? 1u : 0u), 0);
    size_t n = (size_t)episodes * (size_t)workers;
    run.arrive = malloc(n * sizeof(uint64_t));
    run.out = malloc(n * sizeof(uint64_t));
    pthread_t *tid = malloc(sizeof *tid * (size_t)workers);
    frame_arg *args = malloc(sizeof *args * (size_t)workers);
    uint64_t *cost = malloc(sizeof *cost * (size_t)episodes);
    int started = 0, ok = run.arrive && run.out && tid && args && cost;
    uint64_t t0 = clock_now_ns();
    for (int i = 0; ok && i < workers; i++) {
        args[i] = (frame_arg){&run, i};
        if (pthread_create(&tid[i], NULL, frame_worker, &args[i]) != 0) break;
        started++;
    }
    ok = ok && started == workers;
    if (ok) {
        for (int e = 0; e < episodes; e++) barrier_wait_spin(&run.b, 0);
    } else {
        /* stand in for the workers that never started, then let the rest go */
        for (int e = 0; e < episodes && started > 0; e++) {
            for (int k = started; k < workers; k++) barrier_arrive(&run.b);
            barrier_wait_spin(&run.b, 0);
        }
    }
    for (int i = 0; i < started; i++) pthread_join(tid[i], NULL);
    out->total_s = (clock_now_ns() - t0) / 1e9;
    if (ok) {
        frame_costs(&run, cost);
        summarise(cost, episodes, out);
    }
    free(run.arrive);
    free(run.out);
    free(tid);
    free(args);
    free(cost);
    return ok ? RTRT_OK : RTRT_ERR_OUT_OF_MEMORY;
}

rtrt_status rtrt_barrier_benchmark(const rtrt_barrier_bench_desc *desc, rtrt_barrier_bench_result *out)
{
    if (!desc || !out) return RTRT_ERR_INVALID_ARGUMENT;
    int threads = desc->threads ? desc->threads : 2;
    int episodes = desc->episodes ? desc->episodes : 20000;
    if (threads < 2 || threads > RTRT_MAX_THREADS || episodes < 1) return RTRT_ERR_INVALID_ARGUMENT;
    *out = (rtrt_barrier_bench_result){0, 0, 0};
    switch (desc->kind) {
    case RTRT_BARRIER_BENCH_RTRT: return loop_time(threads, episodes, 0, out);
    case RTRT_BARRIER_BENCH_PTHREAD: return loop_time(threads, episodes, 1, out);
    case RTRT_BARRIER_BENCH_FRAME: return frame_time(threads, episodes, 0, out);
    case RTRT_BARRIER_BENCH_FRAME_MASTER_SPINS: return frame_time(threads, episodes, 1, out);
    }
    return RTRT_ERR_INVALID_ARGUMENT;
}
