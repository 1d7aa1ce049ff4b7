/* cmd_simulate.c — `rtrt simulate`: predicted frame time, speedup and
 * efficiency from 1 to many processors, replaying measured tile costs
 * through each schedule with queue and barrier costs measured here. */
#include <errno.h>
#include <math.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "../src/core/clock.h"
#include "../src/par/jobqueue.h"
#include "../src/sim/schedule_sim.h"
#include "cli.h"
#include "interrupt.h"
#include "json_file.h"
#include "json_out.h"

#define MAX_PROCS 64
#define MAX_SCHEDS 16
/* What a tile-cost file may hold: the tiles of a 32768x32768 image (8.4
 * million) fit, and a day a tile keeps every sum finite. */
#define SIM_MAX_TILES ((size_t)1 << 24)
#define SIM_MAX_TILE_NS 8.64e13

static const int tune_rounds[] = {1, 2, 3, 4, 6, 8, 12, 16, 24, 32, 48, 64};

/* ---- measuring the costs the model needs, on this machine ---- */

typedef struct hammer {
    atomic_uint *counter;
    int ops;
} hammer;

static void *hammer_thread(void *arg)
{
    hammer *h = arg;
    for (int i = 0; i < h->ops; i++) atomic_fetch_add_explicit(h->counter, 1, memory_order_relaxed);
    return NULL;
}

/* Measures what the options did not give. A measurement that cannot be
 * made is an error: the model never runs on a made-up cost. */
static int measure_costs(sim_params *p, int have_claim, int have_serial, int have_barrier, char *err, size_t esz)
{
    _Alignas(64) static atomic_uint counter;
    enum { OPS = 4000000 };
    if (!have_claim) {
        hammer h = {&counter, OPS};
        uint64_t t0 = clock_now_ns();
        hammer_thread(&h);
        p->claim_ns = (double)(clock_now_ns() - t0) / OPS;
    }
    if (!have_serial) {
        /* two threads fighting over one line: the interval between claims it serves */
        hammer h = {&counter, OPS};
        pthread_t a, b;
        uint64_t t0 = clock_now_ns();
        if (pthread_create(&a, NULL, hammer_thread, &h)) {
            snprintf(err, esz, "cannot start a thread to measure the counter (give --serial-ns)");
            return -1;
        }
        int second = pthread_create(&b, NULL, hammer_thread, &h);
        pthread_join(a, NULL);
        if (second) {
            snprintf(err, esz, "cannot start a thread to measure the counter (give --serial-ns)");
            return -1;
        }
        pthread_join(b, NULL);
        p->serial_ns = (double)(clock_now_ns() - t0) / (2.0 * OPS);
    }
    if (!have_barrier) {
        /* the same measurement as `rtrt bench barrier`, 2 threads: half of it per arrival */
        double mean, median, total;
        if (bench_barrier_time(2, 20000, 0, &mean, &median, &total)) {
            snprintf(err, esz, "cannot measure the barrier (give --barrier-ns)");
            return -1;
        }
        p->barrier_per_proc_ns = median / 2.0;
    }
    if (!(isfinite(p->claim_ns) && isfinite(p->serial_ns) && isfinite(p->barrier_per_proc_ns))) {
        snprintf(err, esz, "a measured cost is not a finite number");
        return -1;
    }
    return 0;
}

/* ---- options ---- */

typedef struct sim_options {
    const char *input, *output;
    int procs[MAX_PROCS], nprocs;
    rtrt_schedule scheds[MAX_SCHEDS];
    int nscheds;
    int tune, json;
    int have_claim, have_serial, have_barrier;
    sim_params params;
    int measured_p[8];
    double measured_ms[8];
    int nmeasured;
} sim_options;

static const char *help_text =
    "usage: rtrt simulate COSTS.json [options]\n"
    "  Replays per-tile costs (from rtrt bench --tile-costs) through each schedule on P\n"
    "  virtual processors and prints predicted frame time, speedup and efficiency.\n\n"
    "options:\n"
    "  --procs P[,P...]            processor counts (default 1,2,4,8,16,32,48,64,96,128)\n"
    "  --schedule S[,S...]         schedules (default linear,static,fixed:1,fixed:4,fixed:16,fixed:64)\n"
    "  --tune                      also choose the linear schedule's rounds per P\n"
    "  --claim-ns X                cost of one job claim (default: measured here)\n"
    "  --serial-ns X               interval between claims the shared counter can serve (default: measured)\n"
    "  --barrier-ns X              barrier cost per processor (default: measured, 2 threads)\n"
    "  --measured P:MS[,P:MS...]   measured frame times to compare the prediction with\n"
    "  -o FILE                     write the curves as JSON for rtrt plot\n"
    "  --json                      print the figures as one JSON object\n"
    "  --help                      show this help\n";

static int bad(const char *opt, const char *v)
{
    fprintf(stderr, "rtrt simulate: invalid value '%s' for %s (see rtrt simulate --help)\n", v, opt);
    return EXIT_USAGE;
}

static int parse_sim(int argc, char **argv, sim_options *o)
{
    memset(o, 0, sizeof *o);
    const int dp[] = {1, 2, 4, 8, 16, 32, 48, 64, 96, 128};
    memcpy(o->procs, dp, sizeof dp);
    o->nprocs = 10;
    const char *ds[] = {"linear", "static", "fixed:1", "fixed:4", "fixed:16", "fixed:64"};
    for (int i = 0; i < 6; i++) rtrt_schedule_parse(ds[i], &o->scheds[i]);
    o->nscheds = 6;
    for (int i = 2; i < argc; i++) {
        const char *a = argv[i];
        if (strcmp(a, "--help") == 0) {
            fputs(help_text, stdout);
            return -1;
        }
        if (a[0] != '-') {
            if (o->input) {
                fprintf(stderr, "rtrt simulate: unexpected argument '%s'\n", a);
                return EXIT_USAGE;
            }
            o->input = a;
            continue;
        }
        if (strcmp(a, "--tune") == 0) {
            o->tune = 1;
            continue;
        }
        if (strcmp(a, "--json") == 0) {
            o->json = 1;
            continue;
        }
        int known = !strcmp(a, "--procs") || !strcmp(a, "--schedule") || !strcmp(a, "--claim-ns") ||
                    !strcmp(a, "--serial-ns") || !strcmp(a, "--barrier-ns") || !strcmp(a, "--measured") ||
                    !strcmp(a, "-o");
        if (!known) {
            fprintf(stderr, "rtrt simulate: unknown option '%s' (see rtrt simulate --help)\n", a);
            return EXIT_USAGE;
        }
        if (i + 1 >= argc) {
            fprintf(stderr, "rtrt simulate: option %s needs a value\n", a);
            return EXIT_USAGE;
        }
        const char *v = argv[++i];
        char buf[512];
        if (strlen(v) >= sizeof buf) return bad(a, v); /* never cut a list short */
        snprintf(buf, sizeof buf, "%s", v);
        if (!strcmp(a, "-o")) {
            o->output = v;
        } else if (!strcmp(a, "--procs")) {
            o->nprocs = 0;
            for (char *s = NULL, *t = strtok_r(buf, ",", &s); t; t = strtok_r(NULL, ",", &s)) {
                char *end;
                long p = strtol(t, &end, 10);
                if (*end || p < 1 || p > 4096 || o->nprocs == MAX_PROCS) return bad(a, v);
                o->procs[o->nprocs++] = (int)p;
            }
            if (!o->nprocs) return bad(a, v);
        } else if (!strcmp(a, "--schedule")) {
            o->nscheds = 0;
            for (char *s = NULL, *t = strtok_r(buf, ",", &s); t; t = strtok_r(NULL, ",", &s))
                if (o->nscheds == MAX_SCHEDS || rtrt_schedule_parse(t, &o->scheds[o->nscheds++])) return bad(a, v);
            if (!o->nscheds) return bad(a, v);
        } else if (!strcmp(a, "--measured")) {
            for (char *s = NULL, *t = strtok_r(buf, ",", &s); t; t = strtok_r(NULL, ",", &s)) {
                int p, used = 0;
                double ms;
                if (o->nmeasured == 8 || sscanf(t, "%d:%lf%n", &p, &ms, &used) != 2 || t[used] || p < 1 || p > 4096 ||
                    !isfinite(ms) || !(ms > 0))
                    return bad(a, v);
                o->measured_p[o->nmeasured] = p;
                o->measured_ms[o->nmeasured++] = ms;
            }
        } else {
            char *end;
            errno = 0;
            double x = strtod(v, &end);
            if (end == v || *end || errno || !(x >= 0) || x > 1e9) return bad(a, v);
            if (!strcmp(a, "--claim-ns")) o->params.claim_ns = x, o->have_claim = 1;
            if (!strcmp(a, "--serial-ns")) o->params.serial_ns = x, o->have_serial = 1;
            if (!strcmp(a, "--barrier-ns")) o->params.barrier_per_proc_ns = x, o->have_barrier = 1;
        }
    }
    if (!o->input) {
        fprintf(stderr, "rtrt simulate: needs a tile-cost file (rtrt bench --tile-costs FILE)\n");
        return EXIT_USAGE;
    }
    return 0;
}

int cmd_simulate(int argc, char **argv)
{
    sim_options o;
    int rc = parse_sim(argc, argv, &o);
    if (rc) return rc < 0 ? EXIT_OK : rc;
    char err[512];
    cJSON *j = json_file_load(o.input, err, sizeof err);
    if (!j) {
        fprintf(stderr, "rtrt simulate: %s\n", err);
        return EXIT_RUNTIME;
    }
    double *costs = NULL;
    size_t count = 0;
    int n = 0;
    const cJSON *kind = cJSON_GetObjectItemCaseSensitive(j, "kind");
    if (!cJSON_IsString(kind) || strcmp(kind->valuestring, "rtrt-tile-costs") != 0) {
        fprintf(stderr, "rtrt simulate: %s: not a tile-cost file (needs \"kind\": \"rtrt-tile-costs\" and a "
                        "\"costs_ns\" array of numbers)\n", o.input);
        cJSON_Delete(j);
        return EXIT_RUNTIME;
    }
    /* each cost a measured time: finite, not negative, at most a day a tile
     * (so the sum of the largest grid stays finite) */
    if (json_check_job_timing(j, err, sizeof err) ||
        json_numbers_in(cJSON_GetObjectItemCaseSensitive(j, "costs_ns"), "costs_ns", 0, SIM_MAX_TILE_NS, 0,
                        SIM_MAX_TILES, &costs, &count, err, sizeof err)) {
        fprintf(stderr, "rtrt simulate: %s: %s\n", o.input, err);
        cJSON_Delete(j);
        return EXIT_RUNTIME;
    }
    n = (int)count;
    double total = 0;
    for (int i = 0; i < n; i++) total += costs[i];
    if (!(total > 0)) {
        fprintf(stderr, "rtrt simulate: %s: every tile cost is zero (not measured)\n", o.input);
        cJSON_Delete(j);
        free(costs);
        return EXIT_RUNTIME;
    }
    /* the scene's name whole (a cut could split a UTF-8 sequence) */
    const cJSON *scene = cJSON_GetObjectItemCaseSensitive(j, "scene");
    char *scene_name = strdup(cJSON_IsString(scene) ? scene->valuestring : "?");
    cJSON_Delete(j);
    if (!scene_name) {
        fprintf(stderr, "rtrt simulate: out of memory\n");
        free(costs);
        return EXIT_RUNTIME;
    }
    if (measure_costs(&o.params, o.have_claim, o.have_serial, o.have_barrier, err, sizeof err)) {
        fprintf(stderr, "rtrt simulate: %s\n", err);
        free(costs);
        free(scene_name);
        return EXIT_RUNTIME;
    }
    int ns = o.nscheds + (o.tune ? 1 : 0);
    sim_result *res = calloc((size_t)(ns * o.nprocs), sizeof *res), checks[8];
    int *best_rounds = calloc((size_t)o.nprocs, sizeof *best_rounds);
    if (!res || !best_rounds) {
        fprintf(stderr, "rtrt simulate: out of memory\n");
        free(res);
        free(best_rounds);
        free(costs);
        free(scene_name);
        return EXIT_RUNTIME;
    }
    /* every replay must succeed: a failed one is an error, never a zero row */
    int failed_p = 0, stopped = 0;
    /* a large grid replays for a second each: Ctrl-C is answered between
     * replays (main turns the failure into exit 130/143) */
#define SIM_GO() (!failed_p && !(stopped = interrupt_signal() != 0))
    for (int pi = 0; pi < o.nprocs && SIM_GO(); pi++) {
        for (int si = 0; si < o.nscheds && SIM_GO(); si++)
            if (sim_run(costs, (uint32_t)n, o.procs[pi], o.scheds[si], &o.params, &res[si * o.nprocs + pi]))
                failed_p = o.procs[pi];
        if (o.tune) {
            sim_result best = {0};
            for (size_t k = 0; k < sizeof tune_rounds / sizeof tune_rounds[0] && SIM_GO(); k++) {
                sim_result r;
                if (sim_run(costs, (uint32_t)n, o.procs[pi], (rtrt_schedule){RTRT_SCHEDULE_LINEAR, tune_rounds[k]},
                            &o.params, &r))
                    failed_p = o.procs[pi];
                else if (k == 0 || r.makespan_ns < best.makespan_ns) {
                    best = r;
                    best_rounds[pi] = tune_rounds[k];
                }
            }
            res[o.nscheds * o.nprocs + pi] = best;
        }
    }
    for (int k = 0; k < o.nmeasured && SIM_GO(); k++)
        if (sim_run(costs, (uint32_t)n, o.measured_p[k], o.scheds[0], &o.params, &checks[k])) failed_p = o.measured_p[k];
#undef SIM_GO
    if (failed_p || stopped) {
        if (stopped)
            fprintf(stderr, "rtrt simulate: interrupted\n");
        else
            fprintf(stderr, "rtrt simulate: cannot replay %d tiles on %d processors (out of memory)\n", n, failed_p);
        free(res);
        free(best_rounds);
        free(costs);
        free(scene_name);
        return EXIT_RUNTIME;
    }
    double work = res[0].work_ns;
    char names[MAX_SCHEDS + 1][32];
    for (int si = 0; si < o.nscheds; si++) rtrt_schedule_name(o.scheds[si], names[si], sizeof names[si]);
    if (o.tune) snprintf(names[o.nscheds], sizeof names[0], "linear:tuned");
    /* the JSON document: printed with --json, written with -o */
    cJSON *out = cJSON_CreateObject(), *params = cJSON_CreateObject(), *series = cJSON_CreateArray();
    int bad = !out;
    bad |= json_put(out, "kind", cJSON_CreateString("rtrt-scaling"));
    bad |= json_put(out, "scene", json_str(scene_name));
    bad |= json_put(out, "tiles", cJSON_CreateNumber(n));
    bad |= json_put(out, "work_ms", cJSON_CreateNumber(work / 1e6));
    bad |= json_put(params, "claim_ns", cJSON_CreateNumber(o.params.claim_ns));
    bad |= json_put(params, "serial_ns", cJSON_CreateNumber(o.params.serial_ns));
    bad |= json_put(params, "barrier_per_proc_ns", cJSON_CreateNumber(o.params.barrier_per_proc_ns));
    bad |= json_put(out, "model", params);
    bad |= json_put(out, "procs", cJSON_CreateIntArray(o.procs, o.nprocs));
    for (int si = 0; si < ns && !bad; si++) {
        cJSON *s = cJSON_CreateObject(), *fm = cJSON_CreateArray(), *sp = cJSON_CreateArray(),
              *ef = cJSON_CreateArray(), *ov = cJSON_CreateArray(), *jb = cJSON_CreateArray();
        for (int pi = 0; pi < o.nprocs; pi++) {
            /* makespans are positive: the costs sum to more than zero */
            const sim_result *r = &res[si * o.nprocs + pi];
            bad |= json_push(fm, cJSON_CreateNumber(r->makespan_ns / 1e6));
            bad |= json_push(sp, cJSON_CreateNumber(work / r->makespan_ns));
            bad |= json_push(ef, cJSON_CreateNumber(work / r->makespan_ns / o.procs[pi]));
            bad |= json_push(ov, cJSON_CreateNumber(r->overhead_ns / r->makespan_ns));
            bad |= json_push(jb, cJSON_CreateNumber(r->jobs));
        }
        bad |= json_put(s, "schedule", cJSON_CreateString(names[si]));
        bad |= json_put(s, "frame_ms", fm);
        bad |= json_put(s, "speedup", sp);
        bad |= json_put(s, "efficiency", ef);
        bad |= json_put(s, "overhead_fraction", ov);
        bad |= json_put(s, "jobs", jb);
        if (si == o.nscheds) bad |= json_put(s, "rounds", cJSON_CreateIntArray(best_rounds, o.nprocs));
        bad |= json_push(series, s);
    }
    bad |= json_put(out, "series", series);
    /* where queue + barrier overhead would reach 5 % of the frame, per P (linear) */
    cJSON *five = cJSON_CreateArray();
    for (int pi = 0; pi < o.nprocs; pi++) bad |= json_push(five, cJSON_CreateNumber(res[pi].overhead_ns / 0.05 / 1e6));
    bad |= json_put(out, "frame_ms_at_5pct_overhead", five);
    if (o.nmeasured) {
        cJSON *val = cJSON_CreateArray();
        for (int k = 0; k < o.nmeasured; k++) {
            const sim_result *r = &checks[k];
            cJSON *v = cJSON_CreateObject();
            bad |= json_put(v, "procs", cJSON_CreateNumber(o.measured_p[k]));
            bad |= json_put(v, "measured_ms", cJSON_CreateNumber(o.measured_ms[k]));
            bad |= json_put(v, "predicted_ms", cJSON_CreateNumber(r->makespan_ns / 1e6));
            bad |= json_put(v, "error", cJSON_CreateNumber(r->makespan_ns / 1e6 / o.measured_ms[k] - 1.0));
            bad |= json_push(val, v);
        }
        bad |= json_put(out, "validation", val);
    }
    if (bad) {
        fprintf(stderr, "rtrt simulate: out of memory\n");
        cJSON_Delete(out);
        free(res);
        free(best_rounds);
        free(costs);
        free(scene_name);
        return EXIT_RUNTIME;
    }
    rc = EXIT_OK;
    if (o.json) {
        if (json_out_print(stdout, out, 0)) {
            fprintf(stderr, "rtrt simulate: cannot print the figures (out of memory or a write error)\n");
            rc = EXIT_RUNTIME;
        }
    } else {
        printf("rtrt simulate: %s, %d tiles, %.3f ms of work; claim %.1f ns, counter %.1f ns/claim, barrier %.1f ns x P\n",
               scene_name, n, work / 1e6, o.params.claim_ns, o.params.serial_ns, o.params.barrier_per_proc_ns);
        printf("  %6s", "P");
        for (int si = 0; si < ns; si++) printf("  %18s", names[si]);
        printf("\n  %6s", "");
        for (int si = 0; si < ns; si++) printf("  %18s", "ms  speedup  eff");
        printf("\n");
        for (int pi = 0; pi < o.nprocs; pi++) {
            printf("  %6d", o.procs[pi]);
            for (int si = 0; si < ns; si++) {
                const sim_result *r = &res[si * o.nprocs + pi];
                printf("  %7.3f %5.1f %3.0f%%", r->makespan_ns / 1e6, work / r->makespan_ns,
                       100.0 * work / r->makespan_ns / o.procs[pi]);
            }
            if (o.tune) printf("   (rounds %d)", best_rounds[pi]);
            printf("\n");
        }
        for (int k = 0; k < o.nmeasured; k++) {
            const sim_result *r = &checks[k];
            printf("  validation P=%d: measured %.3f ms, predicted %.3f ms, error %+.1f %%\n", o.measured_p[k],
                   o.measured_ms[k], r->makespan_ns / 1e6, 100.0 * (r->makespan_ns / 1e6 / o.measured_ms[k] - 1.0));
        }
    }
    if (rc == EXIT_OK && o.output) {
        char tmp[4096];
        snprintf(tmp, sizeof tmp, "%s.tmp-%d", o.output, (int)getpid());
        char *txt = cJSON_Print(out);
        FILE *f = fopen(tmp, "w");
        int ok = f && txt && fputs(txt, f) >= 0;
        if (f && fclose(f)) ok = 0;
        if (!ok || rename(tmp, o.output)) {
            remove(tmp);
            fprintf(stderr, "rtrt simulate: %s: cannot write\n", o.output);
            rc = EXIT_RUNTIME;
        }
        free(txt);
    }
    cJSON_Delete(out);
    free(res);
    free(best_rounds);
    free(costs);
    free(scene_name);
    return rc;
}
