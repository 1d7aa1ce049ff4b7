/* cmd_bench_barrier.c — `rtrt bench barrier`: prints what
 * rtrt_barrier_benchmark measures: rtrt's frame barrier against
 * pthread_barrier_wait in the same run, and the barrier as frames use it
 * (P workers and a sleeping master), where the cost that matters is from
 * the last worker's arrival to every worker running again. */
#include <string.h>

#include "cli.h"
#include "json_out.h"

int cmd_bench_barrier(cli_options *o)
{
    int threads = o->threads ? o->threads : CLI_DEFAULT_BARRIER_THREADS;
    if (threads < 2) {
        cli_error(o, "a barrier needs at least 2 threads");
        return EXIT_USAGE;
    }
    /* frames have `threads` workers plus the master; a tenth of the
     * episodes, each a 50 us frame, keeps the run short */
    int frame_episodes = o->episodes / 10 > 100 ? o->episodes / 10 : 100;
    static const rtrt_barrier_bench_kind kinds[4] = {RTRT_BARRIER_BENCH_RTRT, RTRT_BARRIER_BENCH_PTHREAD,
                                                     RTRT_BARRIER_BENCH_FRAME, RTRT_BARRIER_BENCH_FRAME_MASTER_SPINS};
    rtrt_barrier_bench_result res[4];
    for (int k = 0; k < 4; k++) {
        rtrt_barrier_bench_desc d = {kinds[k], threads, k < 2 ? o->episodes : frame_episodes};
        if (rtrt_barrier_benchmark(&d, &res[k])) {
            cli_error(o, "cannot start %d threads", threads);
            return EXIT_RUNTIME;
        }
    }
    double rm = res[0].mean_ns, rmed = res[0].median_ns, pm = res[1].mean_ns, pmed = res[1].median_ns;
    double fm = res[2].mean_ns, fmed = res[2].median_ns, om = res[3].mean_ns, omed = res[3].median_ns;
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
