/* cmd_bench.c — `rtrt bench`: timed frames with per-thread figures, job
 * traces and per-tile costs for the scaling study. */
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cli.h"
#include "json_out.h"

static int cmp_u64(const void *a, const void *b)
{
    uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
    return x < y ? -1 : x > y;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* What a trace may hold in memory while the frames run. */
#define TRACE_MAX_BYTES 4e9

typedef struct frame_record {
    uint64_t frame_ns, span_ns, rays;
    double imbalance, efficiency;
    int job_count;
    rtrt_job_record *jobs;
    uint64_t *wait;
    uint64_t start_ns;
} frame_record;

/* --iso-sweep: the first isovalue of every volume */
static void set_first_iso(rtrt_volume_style *st, const rtrt_volume *v, void *user)
{
    (void)v;
    st->iso[0] = *(const float *)user;
}

/* --time-sweep: every volume shows step *user (clamped to its own series) */
static void set_time_step(rtrt_volume_style *st, const rtrt_volume *v, void *user)
{
    int t = *(const int *)user, n = rtrt_volume_steps(v);
    st->time = t < n ? t : n - 1;
}

/* The longest series among the scene's volumes (1: none is a series). */
static int scene_steps(const cli_setup *s)
{
    int n = 1;
    for (uint32_t id = 0; id < rtrt_scene_volume_count(s->scene); id++) {
        const rtrt_volume *v;
        if (rtrt_scene_get_volume(s->scene, id, &v, NULL) == RTRT_OK && rtrt_volume_steps(v) > n) n = rtrt_volume_steps(v);
    }
    return n;
}

/* A file written whole or not at all: into NAME.tmp-PID, renamed at the end
 * (the same naming as render's images, so a run killed with SIGKILL leaves
 * only a file that no later run reads). */
typedef struct out_file {
    FILE *f;
    char tmp[4096];
} out_file;

static int out_open(out_file *o, const char *path)
{
    snprintf(o->tmp, sizeof o->tmp, "%s.tmp-%d", path, (int)getpid());
    o->f = fopen(o->tmp, "w");
    return o->f ? 0 : -1;
}

/* ok: everything was written; otherwise the temporary file goes. */
static int out_close(out_file *o, const char *path, int ok)
{
    if (!o->f) return -1;
    int bad = ferror(o->f);
    if (fclose(o->f) || bad || !ok || rename(o->tmp, path)) {
        remove(o->tmp);
        return -1;
    }
    return 0;
}

/* The fields a trace and a tile-cost file share. job_timing: false marks a
 * file whose times were not measured (plot and simulate refuse it). */
static cJSON *file_header(const cli_options *o, cli_setup *s, const char *kind, int tx, int ty)
{
    cJSON *h = cJSON_CreateObject();
    int bad = !h;
    bad |= json_put(h, "kind", cJSON_CreateString(kind));
    bad |= json_put(h, "scene", cJSON_CreateString(o->input ? o->input : "default"));
    bad |= json_put(h, "width", cJSON_CreateNumber(o->width));
    bad |= json_put(h, "height", cJSON_CreateNumber(o->height));
    bad |= json_put(h, "tiles_x", cJSON_CreateNumber(tx));
    bad |= json_put(h, "tiles_y", cJSON_CreateNumber(ty));
    bad |= json_put(h, "job_timing", cJSON_CreateBool(!s->frame.no_job_timing));
    if (bad) {
        cJSON_Delete(h);
        return NULL;
    }
    return h;
}

/* Prints one value built by the caller and frees it: long arrays (a tile
 * per entry) are written an entry at a time, never held as a whole tree. */
static int put_item(FILE *f, cJSON *item)
{
    int rc = item ? json_out_value(f, item, JSON_OUT_TIGHT) : -1;
    cJSON_Delete(item);
    return rc;
}

/* Renders with fixed:1 jobs so each job times exactly one tile; keeps the
 * least of three frames per tile against noise. Every tile must have been
 * measured: a missing or impossible time is an error, never a made-up cost.
 * Under mpirun every rank renders the frames (collective) and rank 0, which
 * gathers every rank's job records, writes the file. */
static int write_tile_costs(const cli_options *o, cli_setup *s, rtrt_renderer *r, const char *path, char *err,
                            size_t esz)
{
    int tx, ty;
    rtrt_renderer_tile_grid(r, &tx, &ty);
    size_t n = (size_t)tx * ty;
    uint64_t *cost = malloc(n * sizeof *cost);
    if (!cost) {
        snprintf(err, esz, "out of memory");
        return -1;
    }
    for (size_t i = 0; i < n; i++) cost[i] = UINT64_MAX;
    rtrt_frame_desc f = s->frame;
    f.schedule = (rtrt_schedule){RTRT_SCHEDULE_FIXED, 1};
    for (int rep = 0; rep < 3; rep++) {
        if (cli_render_frame(r, &f)) {
            snprintf(err, esz, "%s", rtrt_context_last_error(s->ctx));
            free(cost);
            return -1;
        }
        rtrt_frame_stats st;
        rtrt_renderer_stats(r, &st);
        for (int j = 0; j < st.job_count; j++) {
            const rtrt_job_record *jr = &st.jobs[j];
            if (jr->first_tile >= n || jr->tile_count != 1 || jr->end_ns < jr->start_ns) {
                snprintf(err, esz, "tile %u: no valid time measured", jr->first_tile);
                free(cost);
                return -1;
            }
            uint64_t c = jr->end_ns - jr->start_ns;
            if (c < cost[jr->first_tile]) cost[jr->first_tile] = c;
        }
        /* each tile once a frame (under mpirun: in one rank's records only) */
        if (rtrt_dist_rank() == 0 && (size_t)st.job_count != n) {
            snprintf(err, esz, "a frame has %d one-tile jobs for %zu tiles", st.job_count, n);
            free(cost);
            return -1;
        }
        uint8_t *seen = calloc(n, 1);
        int oom = !seen, twice = 0;
        for (int j = 0; j < st.job_count && seen; j++) twice |= seen[st.jobs[j].first_tile]++ != 0;
        free(seen);
        if (oom || twice) {
            snprintf(err, esz, oom ? "out of memory" : "a tile was rendered twice in one frame");
            free(cost);
            return -1;
        }
    }
    if (rtrt_dist_rank() != 0) { /* rank 0 has every rank's records */
        free(cost);
        return 0;
    }
    uint64_t total = 0;
    for (size_t i = 0; i < n; i++) {
        if (cost[i] == UINT64_MAX) {
            snprintf(err, esz, "tile %zu was never measured", i);
            free(cost);
            return -1;
        }
        total += cost[i];
    }
    cJSON *h = file_header(o, s, "rtrt-tile-costs", tx, ty);
    int bad = !h;
    bad |= json_put(h, "tile_w", cJSON_CreateNumber(32));
    bad |= json_put(h, "tile_h", cJSON_CreateNumber(4));
    bad |= json_put(h, "measured_threads", cJSON_CreateNumber(cli_dist_threads(s))); /* every rank's */
    bad |= json_put(h, "measured_ranks", cJSON_CreateNumber(cli_dist_ranks()));
    bad |= json_put(h, "total_ns", json_u64(total));
    out_file of;
    if (bad || out_open(&of, path)) {
        snprintf(err, esz, bad ? "out of memory" : "cannot create");
        cJSON_Delete(h);
        free(cost);
        return -1;
    }
    bad = fputc('{', of.f) == EOF || json_out_members(of.f, h, JSON_OUT_TIGHT | JSON_OUT_DOCUMENT) ||
          fputs(",\n\"costs_ns\": [", of.f) < 0;
    for (size_t i = 0; i < n && !bad; i++) bad = (i && fputc(',', of.f) == EOF) || put_item(of.f, json_u64(cost[i]));
    bad = bad || fputs("]}\n", of.f) < 0;
    cJSON_Delete(h);
    free(cost);
    if (out_close(&of, path, !bad)) {
        snprintf(err, esz, "cannot write");
        return -1;
    }
    return 0;
}

static cJSON *job_item(const rtrt_job_record *jr)
{
    cJSON *a = cJSON_CreateArray();
    int bad = !a;
    bad |= json_push(a, cJSON_CreateNumber(jr->worker));
    bad |= json_push(a, json_u64(jr->first_tile));
    bad |= json_push(a, json_u64(jr->tile_count));
    bad |= json_push(a, json_u64(jr->stride));
    bad |= json_push(a, json_u64(jr->start_ns));
    bad |= json_push(a, json_u64(jr->end_ns));
    if (cli_dist_ranks() > 1) {
        /* under mpirun: worker counts every rank's threads (rank-major); the rank is the seventh field */
        int thread;
        bad |= json_push(a, cJSON_CreateNumber(cli_dist_worker_rank((int)jr->worker, &thread)));
    }
    if (bad) {
        cJSON_Delete(a);
        return NULL;
    }
    return a;
}

/* One frame, its jobs an entry at a time (a fixed:1 frame of a large image
 * has millions). */
static int write_trace_frame(FILE *f, const frame_record *fr, int index, int threads)
{
    cJSON *h = cJSON_CreateObject(), *wait = cJSON_CreateArray();
    int bad = !h;
    bad |= json_put(h, "frame", cJSON_CreateNumber(index));
    bad |= json_put(h, "start_ns", json_u64(fr->start_ns));
    bad |= json_put(h, "frame_ns", json_u64(fr->frame_ns));
    for (int w = 0; w < threads && !bad; w++) bad = json_push(wait, json_u64(fr->wait[w]));
    bad |= json_put(h, "barrier_wait_ns", wait);
    bad = bad || fputs(" {", f) < 0 || json_out_members(f, h, JSON_OUT_TIGHT) || fputs(",\n  \"jobs\": [", f) < 0;
    cJSON_Delete(h);
    for (int j = 0; j < fr->job_count && !bad; j++)
        bad = (j && fputc(',', f) == EOF) || put_item(f, job_item(&fr->jobs[j]));
    return bad || fputs("]}", f) < 0 ? -1 : 0;
}

static int write_trace(const cli_options *o, cli_setup *s, const frame_record *fr, int frames, int tx, int ty,
                       const char *path, char *err, size_t esz)
{
    char sched[64];
    int threads = cli_dist_threads(s);
    rtrt_schedule_name(o->schedule, sched, sizeof sched);
    cJSON *h = file_header(o, s, "rtrt-trace", tx, ty), *tail = cJSON_CreateObject(), *fields = cJSON_CreateArray();
    int bad = !h;
    bad |= json_put(h, "threads", cJSON_CreateNumber(threads));
    bad |= json_put(h, "schedule", cJSON_CreateString(sched));
    static const char *const names[] = {"worker", "first_tile", "tile_count", "stride", "start_ns", "end_ns", "rank"};
    int ranks = cli_dist_ranks();
    for (int k = 0; k < (ranks > 1 ? 7 : 6); k++) bad |= json_push(fields, cJSON_CreateString(names[k]));
    if (ranks > 1) {
        cJSON *rt = cJSON_CreateArray();
        for (int k = 0; k < ranks && rt; k++) bad |= json_push(rt, cJSON_CreateNumber(cli_dist_rank_threads(k)));
        bad |= json_put(h, "ranks", cJSON_CreateNumber(ranks));
        bad |= json_put(h, "rank_threads", rt);
    }
    bad |= json_put(tail, "job_fields", fields);
    out_file of;
    if (bad || out_open(&of, path)) {
        snprintf(err, esz, bad ? "out of memory" : "cannot create");
        cJSON_Delete(h);
        cJSON_Delete(tail);
        return -1;
    }
    bad = fputc('{', of.f) == EOF || json_out_members(of.f, h, JSON_OUT_TIGHT | JSON_OUT_DOCUMENT) || fputs(",\n\"frames\": [\n", of.f) < 0;
    for (int i = 0; i < frames && !bad; i++)
        bad = write_trace_frame(of.f, &fr[i], i, threads) || fputs(i + 1 < frames ? ",\n" : "\n", of.f) < 0;
    bad = bad || fputs("],\n", of.f) < 0 || json_out_members(of.f, tail, JSON_OUT_TIGHT) || fputs("}\n", of.f) < 0;
    cJSON_Delete(h);
    cJSON_Delete(tail);
    if (out_close(&of, path, !bad)) {
        snprintf(err, esz, "cannot write");
        return -1;
    }
    return 0;
}

/* What the timed frames come to (medians over frames, ms). */
typedef struct bench_summary {
    int threads;
    char sched[64];
    double mn, med, mxv, mrays, rays_per_frame, imb, eff;
    const uint64_t *busy_sum;
    int have_style;
    rtrt_volume_style style; /* the first volume's, as the frames began */
    int steps;               /* --time-sweep: the series' steps, and each one's mean frame ms */
    double *step_ms;
} bench_summary;

/* --time-sweep: timed frame i showed step i % steps; the mean per step. */
static int time_sweep_figures(const cli_options *o, const frame_record *fr, bench_summary *b)
{
    b->step_ms = calloc((size_t)b->steps, sizeof *b->step_ms);
    int *n = calloc((size_t)b->steps, sizeof *n);
    if (!b->step_ms || !n) {
        free(n);
        return -1;
    }
    for (int i = 0; i < o->frames; i++) {
        b->step_ms[i % b->steps] += fr[i].frame_ns / 1e6;
        n[i % b->steps]++;
    }
    for (int k = 0; k < b->steps; k++) b->step_ms[k] = n[k] ? b->step_ms[k] / n[k] : 0.0;
    free(n);
    return 0;
}

/* `rtrt bench --json`: one line, the keys the bench scripts read. */
static int print_bench_json(const cli_options *o, cli_setup *s, const bench_summary *b)
{
    cJSON *j = cJSON_CreateObject(), *ms = cJSON_CreateObject(), *busy = cJSON_CreateArray();
    int bad = !j;
    bad |= json_put(j, "scene", cJSON_CreateString(o->input ? o->input : "default room"));
    bad |= json_put(j, "width", cJSON_CreateNumber(o->width));
    bad |= json_put(j, "height", cJSON_CreateNumber(o->height));
    bad |= json_put(j, "threads", cJSON_CreateNumber(b->threads));
    bad |= json_put(j, "schedule", cJSON_CreateString(b->sched));
    bad |= json_put(j, "frames", cJSON_CreateNumber(o->frames));
    bad |= json_put(j, "accel", cJSON_CreateString(rtrt_accel_name(rtrt_scene_accel(s->scene))));
    bad |= json_put(j, "shade", cJSON_CreateString(rtrt_shade_mode_name(o->shade)));
    bad |= json_put(ms, "min", json_fixed(b->mn, 4));
    bad |= json_put(ms, "median", json_fixed(b->med, 4));
    bad |= json_put(ms, "max", json_fixed(b->mxv, 4));
    bad |= json_put(j, "frame_ms", ms);
    bad |= json_put(j, "fps", json_fixed(1000.0 / b->med, 3)); /* null if no time passed */
    bad |= json_put(j, "mrays_per_s", json_fixed(b->mrays, 3));
    bad |= json_put(j, "rays_per_frame", json_fixed(b->rays_per_frame, 0));
    bad |= json_put(j, "imbalance_median", json_fixed(b->imb, 5));
    bad |= json_put(j, "efficiency_median", json_fixed(b->eff, 5));
    for (int w = 0; w < b->threads; w++) bad |= json_push(busy, json_fixed(b->busy_sum[w] / 1e6 / o->frames, 4));
    bad |= json_put(j, "busy_ms_mean", busy);
    bad |= json_put(j, "scene_bytes", json_u64(rtrt_scene_bytes(s->scene)));
    bad |= cli_dist_json(j); /* "ranks", and under mpirun the network figures */
    if (b->have_style) {
        /* a volume alone or a scene file's volumes: the first one's style */
        bad |= json_put(j, "volume_mode", cJSON_CreateString(b->style.mode == RTRT_VOLUME_MIP ? "mip" : "isosurface"));
        bad |= json_put(j, "iso", json_fixed(b->style.iso[0], 4));
        float mip_step = 0.0f;
        rtrt_scene_get_volume_mip_step(s->scene, 0, &mip_step);
        if (b->style.mode == RTRT_VOLUME_MIP) bad |= json_put(j, "mip_step", json_sig(mip_step, 6));
        bad |= json_put(j, "iso_sweep", cJSON_CreateBool(o->sweep));
    }
    if (o->time_sweep && b->step_ms) {
        /* frame i showed step i % steps: each step's mean frame time */
        cJSON *ts = cJSON_CreateObject(), *per = cJSON_CreateArray();
        bad |= !ts || !per;
        for (int k = 0; k < b->steps && !bad; k++) bad |= json_push(per, json_fixed(b->step_ms[k], 4));
        bad |= json_put(ts, "steps", json_u64((uint64_t)b->steps));
        bad |= json_put(ts, "step_ms", per);
        bad |= json_put(j, "time_sweep", ts);
    }
    bad = bad || json_out_print(stdout, j, 0);
    cJSON_Delete(j);
    return bad ? -1 : 0;
}

static void print_bench_text(const cli_options *o, cli_setup *s, const bench_summary *b)
{
    printf("rtrt bench: %s, %dx%d, %d threads, schedule %s, %d frames (%d warm-up), accel %s, shade %s\n",
           o->input ? o->input : "default room", o->width, o->height, b->threads, b->sched, o->frames, o->warmup,
           rtrt_accel_name(rtrt_scene_accel(s->scene)), rtrt_shade_mode_name(o->shade));
    if (o->sweep) printf("  iso sweep   %.2f -> %.2f\n", o->sweep_from, o->sweep_to);
    if (o->time_sweep && b->step_ms) {
        printf("  time sweep  %d steps, mean frame ms per step:", b->steps);
        for (int k = 0; k < b->steps && k < 32; k++) printf(" %.3f", b->step_ms[k]);
        printf("%s\n", b->steps > 32 ? " ..." : "");
    }
    printf("  frame ms    min %.3f  median %.3f  max %.3f\n", b->mn, b->med, b->mxv);
    printf("  fps         %.2f\n", 1000.0 / b->med);
    printf("  Mrays/s     %.2f  (%.0f rays a frame)\n", b->mrays, b->rays_per_frame);
    printf("  busy ms     ");
    for (int w = 0; w < b->threads && w < 16; w++) printf("%s%.3f", w ? " " : "", b->busy_sum[w] / 1e6 / o->frames);
    if (b->threads > 16) printf(" ...");
    printf("  (mean per thread)\n");
    printf("  imbalance   %.2f %%  (max busy / mean busy - 1, median frame)\n", 100.0 * b->imb);
    printf("  efficiency  %.2f %%  (busy / (threads x frame time), median frame)\n", 100.0 * b->eff);
    printf("  working set %.2f MB  (primitives, BVH, volumes)\n", rtrt_scene_bytes(s->scene) / 1e6);
    cli_dist_text();
}

/* Sorts the per-frame figures for min, median and max. */
static int summarise(const cli_options *o, const frame_record *fr, bench_summary *b)
{
    uint64_t *ft = malloc(sizeof *ft * (size_t)o->frames);
    double *imb = malloc(sizeof *imb * (size_t)o->frames), *eff = malloc(sizeof *eff * (size_t)o->frames);
    int ok = ft && imb && eff;
    uint64_t rays_total = 0, ns_total = 0;
    for (int i = 0; ok && i < o->frames; i++) {
        ft[i] = fr[i].frame_ns;
        imb[i] = fr[i].imbalance;
        eff[i] = fr[i].efficiency;
        rays_total += fr[i].rays;
        ns_total += fr[i].frame_ns;
    }
    if (ok) {
        qsort(ft, (size_t)o->frames, sizeof *ft, cmp_u64);
        qsort(imb, (size_t)o->frames, sizeof *imb, cmp_double);
        qsort(eff, (size_t)o->frames, sizeof *eff, cmp_double);
        b->med = ft[o->frames / 2] / 1e6, b->mn = ft[0] / 1e6, b->mxv = ft[o->frames - 1] / 1e6;
        b->mrays = ns_total ? rays_total / (ns_total / 1e9) / 1e6 : 0.0;
        b->rays_per_frame = (double)rays_total / o->frames;
        b->imb = imb[o->frames / 2];
        b->eff = eff[o->frames / 2];
    }
    free(ft);
    free(imb);
    free(eff);
    return ok ? 0 : -1;
}

/* One timed frame's figures, and with --trace a copy of its jobs. */
static int record_frame(const cli_options *o, const rtrt_frame_stats *st, uint64_t wall, int threads,
                        uint64_t *busy_sum, frame_record *f)
{
    /* what a caller waits for: submit to finish, barriers and wake-ups included */
    f->frame_ns = wall;
    f->span_ns = st->frame_ns;
    f->rays = st->rays;
    uint64_t mx = 0, sum = 0;
    for (int w = 0; w < threads; w++) {
        mx = st->busy_ns[w] > mx ? st->busy_ns[w] : mx;
        sum += st->busy_ns[w];
        busy_sum[w] += st->busy_ns[w];
    }
    double mean = (double)sum / threads;
    f->imbalance = mean > 0 ? mx / mean - 1.0 : 0.0;
    f->efficiency = wall ? (double)sum / ((double)threads * wall) : 0.0;
    if (!o->trace) return 0;
    f->job_count = st->job_count;
    f->jobs = malloc(sizeof *f->jobs * (size_t)st->job_count + 1);
    f->wait = malloc(sizeof *f->wait * (size_t)threads);
    if (!f->jobs || !f->wait) return -1;
    memcpy(f->jobs, st->jobs, sizeof *f->jobs * (size_t)st->job_count);
    memcpy(f->wait, st->barrier_wait_ns, sizeof *f->wait * (size_t)threads);
    uint64_t first = UINT64_MAX;
    for (int j = 0; j < st->job_count; j++) first = st->jobs[j].start_ns < first ? st->jobs[j].start_ns : first;
    f->start_ns = first;
    return 0;
}

/* The warm-up and timed frames, the iso sweep moving with them. */
static int run_frames(const cli_options *o, cli_setup *s, rtrt_renderer *r, frame_record *fr, uint64_t *busy_sum,
                      int threads)
{
    int steps = o->time_sweep ? scene_steps(s) : 1;
    for (int i = -o->warmup; i < o->frames; i++) {
        if (o->time_sweep) {
            /* warm-up frames walk the steps too, so every step is touched once before timing */
            int t = ((i % steps) + steps) % steps;
            if (cli_setup_restyle(o, s, set_time_step, &t)) return EXIT_RUNTIME;
        }
        if (o->sweep) {
            int k = i < 0 ? 0 : i;
            float iso = o->frames > 1 ? o->sweep_from + (o->sweep_to - o->sweep_from) * (float)k / (float)(o->frames - 1)
                                      : o->sweep_from;
            if (cli_setup_restyle(o, s, set_first_iso, &iso)) return EXIT_RUNTIME;
        }
        uint64_t t0 = rtrt_now_ns();
        rtrt_status fst = cli_render_frame(r, &s->frame);
        uint64_t wall = rtrt_now_ns() - t0;
        if (fst) {
            cli_error(o, "%s", rtrt_context_last_error(s->ctx));
            return EXIT_RUNTIME;
        }
        if (i < 0) continue;
        rtrt_frame_stats st;
        rtrt_renderer_stats(r, &st);
        cli_dist_record_frame();
        if (record_frame(o, &st, wall, threads, busy_sum, &fr[i])) {
            cli_error(o, "out of memory");
            return EXIT_RUNTIME;
        }
    }
    return 0;
}

/* A trace keeps every timed frame's jobs until the end: at most one a tile,
 * so the worst case is known before the first frame. */
static int check_trace_size(const cli_options *o, rtrt_renderer *r, int threads)
{
    int gx, gy;
    rtrt_renderer_tile_grid(r, &gx, &gy);
    double bytes = (double)o->frames * ((double)gx * gy * sizeof(rtrt_job_record) + threads * sizeof(uint64_t));
    if (bytes > TRACE_MAX_BYTES) {
        cli_error(o, "--trace of %d frames of %d tiles could take %.1f GB (at most %.0f GB): use fewer --frames",
                  o->frames, gx * gy, bytes / 1e9, TRACE_MAX_BYTES / 1e9);
        return EXIT_USAGE;
    }
    return 0;
}

/* The figures, then the trace and tile-cost files asked for. */
static int report(const cli_options *o, cli_setup *s, rtrt_renderer *r, const frame_record *fr, bench_summary *b)
{
    if (summarise(o, fr, b)) {
        cli_error(o, "out of memory");
        return EXIT_RUNTIME;
    }
    rtrt_schedule_name(o->schedule, b->sched, sizeof b->sched);
    char err[512];
    /* the tile costs are frames of their own: every rank renders them */
    if (o->tile_costs && write_tile_costs(o, s, r, o->tile_costs, err, sizeof err)) {
        cli_error(o, "%s: cannot write the tile costs: %s", o->tile_costs, err);
        return EXIT_RUNTIME;
    }
    if (rtrt_dist_rank() != 0) return 0; /* under mpirun rank 0 has the figures and writes the files */
    if (!o->json)
        print_bench_text(o, s, b);
    else if (print_bench_json(o, s, b)) {
        cli_error(o, "cannot print the figures (out of memory or a write error)");
        return EXIT_RUNTIME;
    }
    int tx, ty;
    rtrt_renderer_tile_grid(r, &tx, &ty);
    if (o->trace && write_trace(o, s, fr, o->frames, tx, ty, o->trace, err, sizeof err)) {
        cli_error(o, "%s: cannot write the trace: %s", o->trace, err);
        return EXIT_RUNTIME;
    }
    return 0;
}

/* The timed frames on a renderer of the set-up's scene. */
static int bench_scene(cli_options *o, cli_setup *s)
{
    rtrt_renderer *r;
    if (rtrt_renderer_create(s->ctx, s->scene, o->width, o->height, &r)) {
        cli_error(o, "%s", rtrt_context_last_error(s->ctx));
        return EXIT_RUNTIME;
    }
    int rc = cli_dist_begin(o, s, r, o->trace != NULL || o->tile_costs != NULL, 0);
    int threads = cli_dist_threads(s); /* under mpirun: every rank's threads */
    bench_summary b = {.threads = threads};
    b.have_style = cli_setup_first_style(s, &b.style) == 0;
    if (rc == 0 && o->trace) rc = check_trace_size(o, r, threads);
    frame_record *fr = calloc((size_t)o->frames, sizeof *fr);
    uint64_t *busy_sum = calloc((size_t)threads, sizeof *busy_sum);
    b.busy_sum = busy_sum;
    if (rc == 0 && (!fr || !busy_sum)) {
        cli_error(o, "out of memory");
        rc = EXIT_RUNTIME;
    }
    b.steps = scene_steps(s);
    if (rc == 0) rc = run_frames(o, s, r, fr, busy_sum, threads);
    if (rc == 0 && o->time_sweep && time_sweep_figures(o, fr, &b)) {
        cli_error(o, "out of memory");
        rc = EXIT_RUNTIME;
    }
    if (rc == 0) rc = report(o, s, r, fr, &b);
    free(b.step_ms);
    for (int i = 0; fr && i < o->frames; i++) {
        free(fr[i].jobs);
        free(fr[i].wait);
    }
    free(fr);
    free(busy_sum);
    cli_dist_end();
    rtrt_renderer_destroy(r);
    return rc;
}

int cmd_bench(int argc, char **argv)
{
    cli_options o;
    if (argc > 2 && strcmp(argv[2], "barrier") == 0) {
        int rc = cli_parse(argc, argv, 3, CMD_BARRIER, "bench barrier", &o);
        if (rc) return rc < 0 ? EXIT_OK : rc;
        if (o.input) {
            cli_error(&o, "unexpected argument '%s'", o.input);
            return EXIT_USAGE;
        }
        return cmd_bench_barrier(&o);
    }
    int rc = cli_parse(argc, argv, 2, CMD_BENCH, "bench", &o);
    if (rc) return rc < 0 ? EXIT_OK : rc;
    if (o.no_job_timing && (o.trace || o.tile_costs)) {
        /* without the clock reads every job time is zero: a trace or tile
         * costs from them would be made-up data */
        cli_error(&o, "--no-job-timing cannot be combined with %s (its job times would all be zero)",
                  o.trace ? "--trace" : "--tile-costs");
        return EXIT_USAGE;
    }
    cli_setup s;
    rc = cli_setup_create(&o, &s);
    if (!rtrt_dist_agree(rc == 0)) { /* under mpirun: a rank that cannot load the input stops them all */
        if (rc == 0) cli_setup_destroy(&s);
        return rc ? rc : EXIT_RUNTIME;
    }
    o.width = s.width; /* a scene file may set the size */
    o.height = s.height;
    if (o.sweep && rtrt_scene_volume_count(s.scene) == 0) {
        cli_error(&o, "--iso-sweep needs a volume");
        rc = EXIT_USAGE;
    }
    if (rc == 0 && o.time_sweep && scene_steps(&s) < 2) {
        cli_error(&o, "--time-sweep needs a volume with time steps (a 4-D NIfTI or NRRD)");
        rc = EXIT_USAGE;
    }
    if (rc == 0) rc = bench_scene(&o, &s);
    cli_setup_destroy(&s);
    return rc;
}
