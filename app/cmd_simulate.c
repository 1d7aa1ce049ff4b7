/* cmd_simulate.c — `rtrt simulate`: predicted frame time, speedup and
 * efficiency from 1 to many processors, replaying measured tile costs
 * through each schedule (rtrt_schedule_simulate) with queue and barrier
 * costs measured here (rtrt_sim_cost_measure). */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cli.h"
#include "interrupt.h"
#include "json_file.h"
#include "json_out.h"

/* What a tile-cost file may hold: the tiles of a 32768x32768 image (8.4
 * million) fit, and a day a tile keeps every sum finite. */
#define SIM_MAX_TILES ((size_t)1 << 24)
#define SIM_MAX_TILE_NS 8.64e13

static const int tune_rounds[] = {1, 2, 3, 4, 6, 8, 12, 16, 24, 32, 48, 64};

/* Measures what the options did not give. A measurement that cannot be
 * made is an error: the model never runs on a made-up cost. */
static int measure_costs(const cli_options *o, rtrt_sim_costs *c)
{
    static const struct {
        rtrt_sim_cost which;
        const char *option, *what;
    } costs[] = {{RTRT_SIM_COST_CLAIM, "--claim-ns", "a job claim"},
                 {RTRT_SIM_COST_SERIAL, "--serial-ns", "the counter"},
                 {RTRT_SIM_COST_BARRIER, "--barrier-ns", "the barrier"}};
    double *field[] = {&c->claim_ns, &c->serial_ns, &c->barrier_per_proc_ns};
    const int given[] = {o->have_claim, o->have_serial, o->have_barrier};
    for (int k = 0; k < 3; k++) {
        if (given[k]) continue;
        if (rtrt_sim_cost_measure(costs[k].which, field[k])) {
            cli_error(o, "cannot start a thread to measure %s (give %s)", costs[k].what, costs[k].option);
            return -1;
        }
    }
    if (!(isfinite(c->claim_ns) && isfinite(c->serial_ns) && isfinite(c->barrier_per_proc_ns))) {
        cli_error(o, "a measured cost is not a finite number");
        return -1;
    }
    return 0;
}

/* The tile-cost file's costs and scene name (both to free), or EXIT_RUNTIME
 * with the message printed. */
static int load_costs(const cli_options *o, double **costs, size_t *count, char **scene_name)
{
    char err[512];
    cJSON *j = json_file_load(o->input, err, sizeof err);
    if (!j) {
        cli_error(o, "%s", err);
        return EXIT_RUNTIME;
    }
    const cJSON *kind = cJSON_GetObjectItemCaseSensitive(j, "kind");
    if (!cJSON_IsString(kind) || strcmp(kind->valuestring, "rtrt-tile-costs") != 0) {
        cli_error(o, "%s: not a tile-cost file (needs \"kind\": \"rtrt-tile-costs\" and a \"costs_ns\" array of numbers)",
                  o->input);
        cJSON_Delete(j);
        return EXIT_RUNTIME;
    }
    /* each cost a measured time: finite, not negative, at most a day a tile
     * (so the sum of the largest grid stays finite) */
    if (json_check_job_timing(j, err, sizeof err) ||
        json_numbers_in(cJSON_GetObjectItemCaseSensitive(j, "costs_ns"), "costs_ns", 0, SIM_MAX_TILE_NS, 0,
                        SIM_MAX_TILES, costs, count, err, sizeof err)) {
        cli_error(o, "%s: %s", o->input, err);
        cJSON_Delete(j);
        return EXIT_RUNTIME;
    }
    double total = 0;
    for (size_t i = 0; i < *count; i++) total += (*costs)[i];
    /* the scene's name whole (a cut could split a UTF-8 sequence) */
    const cJSON *scene = cJSON_GetObjectItemCaseSensitive(j, "scene");
    *scene_name = total > 0 ? strdup(cJSON_IsString(scene) ? scene->valuestring : "?") : NULL;
    cJSON_Delete(j);
    if (!*scene_name) {
        if (total > 0)
            cli_error(o, "out of memory");
        else
            cli_error(o, "%s: every tile cost is zero (not measured)", o->input);
        free(*costs);
        *costs = NULL;
        return EXIT_RUNTIME;
    }
    return 0;
}

/* What the replays give: ns series of procs results each (the given
 * schedules, then linear:tuned with --tune), and the --measured checks. */
typedef struct sim_run {
    const double *costs;
    uint32_t tiles;
    int ns;
    rtrt_sim_result *res; /* [series * nprocs + proc] */
    int *best_rounds;     /* per proc, --tune */
    rtrt_sim_result checks[CLI_SIM_MAX_MEASURED];
    int failed_p, stopped;
} sim_run;

/* Whether to go on: no replay failed, no signal came (a large grid replays
 * for a second each: Ctrl-C is answered between replays, and main turns
 * the failure into exit 130/143). */
static int sim_go(sim_run *r)
{
    return !r->failed_p && !(r->stopped = interrupt_signal() != 0);
}

static void replay(sim_run *r, const cli_options *o, int procs, rtrt_schedule sch, rtrt_sim_result *out)
{
    rtrt_status st = o->sim_ranks > 1
                         ? rtrt_dist_simulate(r->costs, r->tiles, o->sim_ranks, procs / o->sim_ranks, sch, &o->costs, &o->net, out)
                         : rtrt_schedule_simulate(r->costs, r->tiles, procs, sch, &o->costs, out);
    if (st) r->failed_p = procs;
}

/* --ranks: every P a whole number of threads a rank, and the network
 * costs given or measured here (under mpirun, on ranks 0 and 1) */
static int net_costs(cli_options *o)
{
    if (o->sim_ranks <= 1) return 0;
    for (int k = 0; k < o->nprocs; k++)
        if (o->procs[k] % o->sim_ranks) {
            cli_error(o, "--procs %d is not a multiple of --ranks %d (each P is ranks x threads)", o->procs[k], o->sim_ranks);
            return EXIT_USAGE;
        }
    for (int k = 0; k < o->nmeasured; k++)
        if (o->measured_p[k] % o->sim_ranks) {
            cli_error(o, "--measured %d is not a multiple of --ranks %d", o->measured_p[k], o->sim_ranks);
            return EXIT_USAGE;
        }
    if (o->have_net_claim && o->have_net_bw) return 0;
    double claim, bw;
    if (rtrt_dist_size() < 2 || rtrt_dist_measure(&claim, &bw)) {
        cli_error(o, "--ranks needs the network costs: give --net-claim-ns and --net-bytes-per-ns, or run under "
                     "mpirun -np 2 to measure them");
        return EXIT_USAGE;
    }
    if (!o->have_net_claim) o->net.claim_ns = claim;
    if (!o->have_net_bw) o->net.bytes_per_ns = bw;
    return 0;
}

/* The linear schedule's best rounds on pi's processor count. */
static void tune(sim_run *r, const cli_options *o, int pi)
{
    rtrt_sim_result best = {0};
    for (size_t k = 0; k < sizeof tune_rounds / sizeof tune_rounds[0] && sim_go(r); k++) {
        rtrt_sim_result x;
        replay(r, o, o->procs[pi], (rtrt_schedule){RTRT_SCHEDULE_LINEAR, tune_rounds[k]}, &x);
        if (!r->failed_p && (k == 0 || x.makespan_ns < best.makespan_ns)) {
            best = x;
            r->best_rounds[pi] = tune_rounds[k];
        }
    }
    r->res[o->nscheds * o->nprocs + pi] = best;
}

/* Every replay must succeed: a failed one is an error, never a zero row. */
static int replay_all(sim_run *r, const cli_options *o)
{
    for (int pi = 0; pi < o->nprocs && sim_go(r); pi++) {
        for (int si = 0; si < o->nscheds && sim_go(r); si++)
            replay(r, o, o->procs[pi], o->scheds[si], &r->res[si * o->nprocs + pi]);
        if (o->tune) tune(r, o, pi);
    }
    for (int k = 0; k < o->nmeasured && sim_go(r); k++) replay(r, o, o->measured_p[k], o->scheds[0], &r->checks[k]);
    if (r->stopped) {
        cli_error(o, "interrupted");
        return EXIT_RUNTIME;
    }
    if (r->failed_p) {
        cli_error(o, "cannot replay %u tiles on %d processors (out of memory)", r->tiles, r->failed_p);
        return EXIT_RUNTIME;
    }
    return 0;
}

/* One series of the JSON document. */
static cJSON *series_json(const sim_run *r, const cli_options *o, int si, const char *name, double work)
{
    cJSON *s = cJSON_CreateObject(), *fm = cJSON_CreateArray(), *sp = cJSON_CreateArray(), *ef = cJSON_CreateArray(),
          *ov = cJSON_CreateArray(), *jb = cJSON_CreateArray();
    int bad = !s;
    for (int pi = 0; pi < o->nprocs; pi++) {
        /* makespans are positive: the costs sum to more than zero */
        const rtrt_sim_result *x = &r->res[si * o->nprocs + pi];
        bad |= json_push(fm, cJSON_CreateNumber(x->makespan_ns / 1e6));
        bad |= json_push(sp, cJSON_CreateNumber(work / x->makespan_ns));
        bad |= json_push(ef, cJSON_CreateNumber(work / x->makespan_ns / o->procs[pi]));
        bad |= json_push(ov, cJSON_CreateNumber(x->overhead_ns / x->makespan_ns));
        bad |= json_push(jb, cJSON_CreateNumber(x->jobs));
    }
    bad |= json_put(s, "schedule", cJSON_CreateString(name));
    bad |= json_put(s, "frame_ms", fm);
    bad |= json_put(s, "speedup", sp);
    bad |= json_put(s, "efficiency", ef);
    bad |= json_put(s, "overhead_fraction", ov);
    bad |= json_put(s, "jobs", jb);
    if (si == o->nscheds) bad |= json_put(s, "rounds", cJSON_CreateIntArray(r->best_rounds, o->nprocs));
    if (bad) {
        cJSON_Delete(s);
        return NULL;
    }
    return s;
}

static int validation_json(cJSON *out, const sim_run *r, const cli_options *o)
{
    cJSON *val = cJSON_CreateArray();
    int bad = !val;
    for (int k = 0; k < o->nmeasured; k++) {
        const rtrt_sim_result *x = &r->checks[k];
        cJSON *v = cJSON_CreateObject();
        bad |= json_put(v, "procs", cJSON_CreateNumber(o->measured_p[k]));
        bad |= json_put(v, "measured_ms", cJSON_CreateNumber(o->measured_ms[k]));
        bad |= json_put(v, "predicted_ms", cJSON_CreateNumber(x->makespan_ns / 1e6));
        bad |= json_put(v, "error", cJSON_CreateNumber(x->makespan_ns / 1e6 / o->measured_ms[k] - 1.0));
        bad |= json_push(val, v);
    }
    return json_put(out, "validation", val) | bad;
}

/* The JSON document: printed with --json, written with -o. NULL: no memory. */
static cJSON *scaling_json(const sim_run *r, const cli_options *o, const char *scene_name, char names[][32])
{
    double work = r->res[0].work_ns;
    cJSON *out = cJSON_CreateObject(), *params = cJSON_CreateObject(), *series = cJSON_CreateArray();
    int bad = !out;
    bad |= json_put(out, "kind", cJSON_CreateString("rtrt-scaling"));
    bad |= json_put(out, "scene", json_str(scene_name));
    bad |= json_put(out, "tiles", cJSON_CreateNumber(r->tiles));
    bad |= json_put(out, "work_ms", cJSON_CreateNumber(work / 1e6));
    bad |= json_put(params, "claim_ns", cJSON_CreateNumber(o->costs.claim_ns));
    bad |= json_put(params, "serial_ns", cJSON_CreateNumber(o->costs.serial_ns));
    bad |= json_put(params, "barrier_per_proc_ns", cJSON_CreateNumber(o->costs.barrier_per_proc_ns));
    if (o->sim_ranks > 1) {
        bad |= json_put(params, "ranks", cJSON_CreateNumber(o->sim_ranks));
        bad |= json_put(params, "net_claim_ns", cJSON_CreateNumber(o->net.claim_ns));
        bad |= json_put(params, "net_bytes_per_ns", cJSON_CreateNumber(o->net.bytes_per_ns));
        bad |= json_put(params, "batch", cJSON_CreateNumber(o->net.batch));
    }
    bad |= json_put(out, "model", params);
    bad |= json_put(out, "procs", cJSON_CreateIntArray(o->procs, o->nprocs));
    for (int si = 0; si < r->ns && !bad; si++) bad |= json_push(series, series_json(r, o, si, names[si], work));
    bad |= json_put(out, "series", series);
    /* where queue + barrier overhead would reach 5 % of the frame, per P (linear) */
    cJSON *five = cJSON_CreateArray();
    for (int pi = 0; pi < o->nprocs; pi++) bad |= json_push(five, cJSON_CreateNumber(r->res[pi].overhead_ns / 0.05 / 1e6));
    bad |= json_put(out, "frame_ms_at_5pct_overhead", five);
    if (o->nmeasured) bad |= validation_json(out, r, o);
    if (bad) {
        cJSON_Delete(out);
        return NULL;
    }
    return out;
}

/* The table for people: on stdout, or beside the curves on stderr with -o -. */
static void print_table(FILE *f, const sim_run *r, const cli_options *o, const char *scene_name, char names[][32])
{
    double work = r->res[0].work_ns;
    fprintf(f, "rtrt simulate: %s, %u tiles, %.3f ms of work; claim %.1f ns, counter %.1f ns/claim, barrier %.1f ns x P\n",
           scene_name, r->tiles, work / 1e6, o->costs.claim_ns, o->costs.serial_ns, o->costs.barrier_per_proc_ns);
    if (o->sim_ranks > 1)
        fprintf(f, "  %d ranks (P = %d x P/%d threads): remote claim %.1f ns, puts %.3f bytes/ns, %s\n", o->sim_ranks,
                o->sim_ranks, o->sim_ranks, o->net.claim_ns, o->net.bytes_per_ns,
                o->net.batch == 1 ? "flat queue" : o->net.batch ? "two-level, fixed batch" : "two-level, batch = threads");
    fprintf(f, "  %6s", "P");
    for (int si = 0; si < r->ns; si++) fprintf(f, "  %18s", names[si]);
    fprintf(f, "\n  %6s", "");
    for (int si = 0; si < r->ns; si++) fprintf(f, "  %18s", "ms  speedup  eff");
    fprintf(f, "\n");
    for (int pi = 0; pi < o->nprocs; pi++) {
        fprintf(f, "  %6d", o->procs[pi]);
        for (int si = 0; si < r->ns; si++) {
            const rtrt_sim_result *x = &r->res[si * o->nprocs + pi];
            fprintf(f, "  %7.3f %5.1f %3.0f%%", x->makespan_ns / 1e6, work / x->makespan_ns,
                   100.0 * work / x->makespan_ns / o->procs[pi]);
        }
        if (o->tune) fprintf(f, "   (rounds %d)", r->best_rounds[pi]);
        fprintf(f, "\n");
    }
    for (int k = 0; k < o->nmeasured; k++) {
        const rtrt_sim_result *x = &r->checks[k];
        fprintf(f, "  validation P=%d: measured %.3f ms, predicted %.3f ms, error %+.1f %%\n", o->measured_p[k],
               o->measured_ms[k], x->makespan_ns / 1e6, 100.0 * (x->makespan_ns / 1e6 / o->measured_ms[k] - 1.0));
    }
}

/* -o FILE: the document written whole or not at all; -o -: on stdout. */
static int write_output(const cli_options *o, const cJSON *out)
{
    /* the layout (and "version") of every rtrt document: json_out.h */
    if (cli_is_stdio(o->output)) {
        int ok = json_out_print(stdout, out, 0) == 0 && fflush(stdout) == 0;
        if (!ok) cli_error(o, "cannot write the curves to standard output");
        return ok ? 0 : EXIT_RUNTIME;
    }
    char tmp[4096];
    snprintf(tmp, sizeof tmp, "%s.tmp-%d", o->output, (int)getpid());
    FILE *f = fopen(tmp, "w");
    int ok = f && json_out_print(f, out, 0) == 0;
    if (f && fclose(f)) ok = 0;
    if (!ok || rename(tmp, o->output)) {
        remove(tmp);
        cli_error(o, "%s: cannot write", o->output);
        return EXIT_RUNTIME;
    }
    return 0;
}

/* Replays, then prints and writes what they give. */
static int simulate(cli_options *o, const double *costs, size_t n, const char *scene_name)
{
    if (measure_costs(o, &o->costs)) return EXIT_RUNTIME;
    int nrc = net_costs(o);
    if (nrc) return nrc;
    if (o->dist.queue == RTRT_DIST_QUEUE_FLAT) o->net.batch = 1;
    else o->net.batch = o->dist.batch; /* 0: the threads of a rank */
    sim_run r = {costs, (uint32_t)n, o->nscheds + (o->tune ? 1 : 0)};
    r.res = calloc((size_t)(r.ns * o->nprocs), sizeof *r.res);
    r.best_rounds = calloc((size_t)o->nprocs, sizeof *r.best_rounds);
    int rc = r.res && r.best_rounds ? replay_all(&r, o) : (cli_error(o, "out of memory"), EXIT_RUNTIME);
    char names[CLI_SIM_MAX_SCHEDULES + 1][32];
    for (int si = 0; si < o->nscheds; si++) rtrt_schedule_name(o->scheds[si], names[si], sizeof names[si]);
    if (o->tune) snprintf(names[o->nscheds], sizeof names[0], "linear:tuned");
    cJSON *out = rc ? NULL : scaling_json(&r, o, scene_name, names);
    if (!rc && !out) {
        cli_error(o, "out of memory");
        rc = EXIT_RUNTIME;
    }
    if (!rc && o->json && json_out_print(stdout, out, 0)) {
        cli_error(o, "cannot print the figures (out of memory or a write error)");
        rc = EXIT_RUNTIME;
    }
    if (!rc && !o->json) print_table(cli_is_stdio(o->output) ? stderr : stdout, &r, o, scene_name, names);
    if (!rc && o->output && rtrt_dist_rank() == 0) rc = write_output(o, out); /* under mpirun: rank 0 writes */
    cJSON_Delete(out);
    free(r.res);
    free(r.best_rounds);
    return rc;
}

int cmd_simulate(int argc, char **argv)
{
    cli_options o;
    int rc = cli_parse(argc, argv, 2, CMD_SIMULATE, "simulate", &o);
    if (rc) return rc < 0 ? EXIT_OK : rc;
    if (!o.input) {
        cli_error(&o, "needs a tile-cost file (rtrt bench --tile-costs FILE)");
        return EXIT_USAGE;
    }
    if (o.json && cli_is_stdio(o.output)) {
        cli_error(&o, "--json and -o - would both print on standard output: give one of them");
        return EXIT_USAGE;
    }
    double *costs = NULL;
    size_t count = 0;
    char *scene_name = NULL;
    if ((rc = load_costs(&o, &costs, &count, &scene_name))) return rc;
    rc = simulate(&o, costs, count, scene_name);
    free(costs);
    free(scene_name);
    return rc;
}
