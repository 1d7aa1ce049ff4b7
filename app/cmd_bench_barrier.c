/* cmd_bench_barrier.c — `rtrt bench barrier`: the latency of rtrt's frame
 * barrier against pthread_barrier_wait, measured in the same run; and the
 * barrier as frames use it: P workers and a master that sleeps, where the
 * cost that matters is from the last worker's arrival to every worker
 * running again. */
#include <pthread.h>
#include <stdlib.h>
#include <string.h>

#include "../src/core/clock.h"
#include "../src/par/barrier.h"
#include "cli.h"
#include "json_out.h"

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

static int cmp_u64(const void *a, const void *b)
{
    uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
    return x < y ? -1 : x > y;
}

int bench_barrier_time(int threads, int episodes, int use_pthread, double *mean, double *median, double *total_s)
{
    barrier rb;
    pthread_barrier_t pb;
    barrier_init(&rb, (unsigned)threads, (unsigned)threads, 0);
    pthread_barrier_init(&pb, NULL, (unsigned)threads);
    bar_run run = {use_pthread, &rb, &pb, episodes, malloc(sizeof(uint64_t) * (size_t)episodes)};
    pthread_t *tid = malloc(sizeof *tid * (size_t)threads);
    bar_arg *args = malloc(sizeof *args * (size_t)threads);
    if (!run.lat || !tid || !args) {
        free(run.lat);
        free(tid);
        free(args);
        return -1;
    }
    uint64_t t0 = clock_now_ns();
    int started = 0;
    for (int i = 1; i < threads; i++) {
        args[i] = (bar_arg){&run, i};
        if (pthread_create(&tid[i], NULL, bar_thread, &args[i]) != 0) break;
        started++;
    }
    int ok = started == threads - 1;
    if (ok) {
        args[0] = (bar_arg){&run, 0};
        bar_thread(&args[0]);
    } else {
        /* cannot happen short of resource exhaustion; let the started ones go */
        run.episodes = 0;
    }
    for (int i = 1; i <= started; i++) pthread_join(tid[i], NULL);
    *total_s = (clock_now_ns() - t0) / 1e9;
    if (ok) {
        double sum = 0;
        for (int e = 0; e < episodes; e++) sum += (double)run.lat[e];
        qsort(run.lat, (size_t)episodes, sizeof *run.lat, cmp_u64);
        *mean = sum / episodes;
        *median = (double)run.lat[episodes / 2];
    }
    pthread_barrier_destroy(&pb);
    free(run.lat);
    free(tid);
    free(args);
    return ok ? 0 : -1;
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

/* Per frame: the latest release minus the latest arrival, in ns. The master
 * arrives first (it submits the next frame while the workers render this
 * one) and waits without spinning, as pool_submit does. master_spins counts
 * it as a spinner, as the pool did before (P + 1 parties on P cores looked
 * oversubscribed, so the workers slept too). */
static int bench_frame_barrier_time(int workers, int episodes, int master_spins, double *mean, double *median)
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
    if (ok) {
        double sum = 0;
        for (int e = 0; e < episodes; e++) {
            uint64_t last_in = 0, last_out = 0;
            for (int w = 0; w < workers; w++) {
                uint64_t a = run.arrive[(size_t)e * workers + w], b = run.out[(size_t)e * workers + w];
                last_in = a > last_in ? a : last_in;
                last_out = b > last_out ? b : last_out;
            }
            cost[e] = last_out - last_in;
            sum += (double)cost[e];
        }
        qsort(cost, (size_t)episodes, sizeof *cost, cmp_u64);
        *mean = sum / episodes;
        *median = (double)cost[episodes / 2];
    }
    free(run.arrive);
    free(run.out);
    free(tid);
    free(args);
    free(cost);
    return ok ? 0 : -1;
}

int cmd_bench_barrier(cli_options *o)
{
    int threads = o->threads ? o->threads : 2;
    if (threads < 2) {
        cli_error(o, "a barrier needs at least 2 threads");
        return EXIT_USAGE;
    }
    double rm, rmed, rt, pm, pmed, pt, fm, fmed, om, omed;
    /* frames have `threads` workers plus the master; a tenth of the
     * episodes, each a 50 us frame, keeps the run short */
    int frame_episodes = o->episodes / 10 > 100 ? o->episodes / 10 : 100;
    if (bench_barrier_time(threads, o->episodes, 0, &rm, &rmed, &rt) ||
        bench_barrier_time(threads, o->episodes, 1, &pm, &pmed, &pt) ||
        bench_frame_barrier_time(threads, frame_episodes, 0, &fm, &fmed) ||
        bench_frame_barrier_time(threads, frame_episodes, 1, &om, &omed)) {
        cli_error(o, "cannot start %d threads", threads);
        return EXIT_RUNTIME;
    }
    if (o->json) {
        /* through cJSON (json_out.h): a zero median gives null, not inf */
        cJSON *j = cJSON_CreateObject(), *r = cJSON_CreateObject(), *p = cJSON_CreateObject();
        int bad = !j;
        bad |= json_put(j, "threads", cJSON_CreateNumber(threads));
        bad |= json_put(j, "episodes", cJSON_CreateNumber(o->episodes));
        bad |= json_put(r, "mean_ns", json_fixed(rm, 1));
        bad |= json_put(r, "median_ns", json_fixed(rmed, 1));
        bad |= json_put(j, "rtrt", r);
        bad |= json_put(p, "mean_ns", json_fixed(pm, 1));
        bad |= json_put(p, "median_ns", json_fixed(pmed, 1));
        bad |= json_put(j, "pthread", p);
        bad |= json_put(j, "speedup_median", json_fixed(pmed / rmed, 2));
        bad |= json_put(j, "speedup_mean", json_fixed(pm / rm, 2));
        cJSON *f = cJSON_CreateObject(), *fo = cJSON_CreateObject();
        bad |= json_put(f, "workers", cJSON_CreateNumber(threads));
        bad |= json_put(f, "episodes", cJSON_CreateNumber(frame_episodes));
        bad |= json_put(f, "mean_ns", json_fixed(fm, 1));
        bad |= json_put(f, "median_ns", json_fixed(fmed, 1));
        bad |= json_put(fo, "mean_ns", json_fixed(om, 1));
        bad |= json_put(fo, "median_ns", json_fixed(omed, 1));
        bad |= json_put(f, "master_as_spinner", fo);
        bad |= json_put(j, "frame", f);
        bad = bad || json_out_print(stdout, j, 0);
        cJSON_Delete(j);
        if (bad) {
            cli_error(o, "cannot print the figures (out of memory or a write error)");
            return EXIT_RUNTIME;
        }
    } else {
        printf("rtrt bench barrier: %d threads, %d episodes\n", threads, o->episodes);
        printf("  rtrt barrier          mean %10.1f ns  median %10.1f ns\n", rm, rmed);
        printf("  pthread_barrier_wait  mean %10.1f ns  median %10.1f ns\n", pm, pmed);
        printf("  rtrt is %.1fx faster (median), %.1fx (mean)\n", pmed / rmed, pm / rm);
        printf("as frames use it: %d workers + a sleeping master, %d frames of 50 us;\n"
               "last arrival to every worker running again:\n", threads, frame_episodes);
        printf("  workers spin (today)              mean %10.1f ns  median %10.1f ns\n", fm, fmed);
        printf("  master counted as a spinner       mean %10.1f ns  median %10.1f ns\n", om, omed);
    }
    return EXIT_OK;
}
