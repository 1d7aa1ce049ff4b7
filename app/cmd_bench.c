/* cmd_bench.c — `rtrt bench`: timed frames with per-thread figures, job
 * traces and per-tile costs for the scaling study. */
#include <stdlib.h>
#include <string.h>

#include "../src/core/clock.h"
#include "../src/par/jobqueue.h"
#include "cli.h"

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

typedef struct frame_record {
    uint64_t frame_ns, span_ns, rays;
    double imbalance, efficiency;
    int job_count;
    rtrt_job_record *jobs;
    uint64_t *wait;
    uint64_t start_ns;
} frame_record;

static void set_iso(cli_setup *s, float iso)
{
    rtrt_volume_style st = s->style;
    st.iso[0] = iso;
    rtrt_scene_set_volume_style(s->scene, s->volume_id, &st);
}

/* Renders with fixed:1 jobs so each job times exactly one tile; keeps the
 * least of three frames per tile against noise. */
static int write_tile_costs(const cli_options *o, cli_setup *s, rtrt_renderer *r, const char *path)
{
    int tx, ty;
    rtrt_renderer_tile_grid(r, &tx, &ty);
    size_t n = (size_t)tx * ty;
    uint64_t *cost = malloc(n * sizeof *cost);
    if (!cost) return -1;
    for (size_t i = 0; i < n; i++) cost[i] = UINT64_MAX;
    rtrt_frame_desc f = s->frame;
    f.schedule = (rtrt_schedule){RTRT_SCHEDULE_FIXED, 1};
    for (int rep = 0; rep < 3; rep++) {
        if (rtrt_render_frame(r, &f)) {
            free(cost);
            return -1;
        }
        rtrt_frame_stats st;
        rtrt_renderer_stats(r, &st);
        for (int j = 0; j < st.job_count; j++) {
            uint64_t c = st.jobs[j].end_ns - st.jobs[j].start_ns;
            if (c < cost[st.jobs[j].first_tile]) cost[st.jobs[j].first_tile] = c;
        }
    }
    char tmp[4096];
    snprintf(tmp, sizeof tmp, "%s.tmp", path);
    FILE *fp = fopen(tmp, "w");
    if (!fp) {
        free(cost);
        return -1;
    }
    uint64_t total = 0;
    for (size_t i = 0; i < n; i++) total += cost[i];
    fprintf(fp, "{\"kind\": \"rtrt-tile-costs\", \"scene\": \"%s\", \"width\": %d, \"height\": %d, \"tiles_x\": %d, "
                "\"tiles_y\": %d, \"tile_w\": 32, \"tile_h\": 4, \"measured_threads\": %d, \"total_ns\": %llu,\n"
                "\"costs_ns\": [",
            o->input ? o->input : "default", o->width, o->height, tx, ty, rtrt_context_threads(s->ctx),
            (unsigned long long)total);
    for (size_t i = 0; i < n; i++) fprintf(fp, "%s%llu", i ? "," : "", (unsigned long long)cost[i]);
    fprintf(fp, "]}\n");
    free(cost);
    int bad = ferror(fp);
    if (fclose(fp) || bad || rename(tmp, path)) {
        remove(tmp);
        return -1;
    }
    return 0;
}

static int write_trace(const cli_options *o, cli_setup *s, const frame_record *fr, int frames, int tx, int ty,
                       const char *path)
{
    char tmp[4096], sched[64];
    snprintf(tmp, sizeof tmp, "%s.tmp", path);
    FILE *fp = fopen(tmp, "w");
    if (!fp) return -1;
    int threads = rtrt_context_threads(s->ctx);
    jobq_schedule_name(o->schedule, sched, sizeof sched);
    fprintf(fp, "{\"kind\": \"rtrt-trace\", \"scene\": \"%s\", \"width\": %d, \"height\": %d, \"tiles_x\": %d, "
                "\"tiles_y\": %d, \"threads\": %d, \"schedule\": \"%s\",\n\"frames\": [\n",
            o->input ? o->input : "default", o->width, o->height, tx, ty, threads, sched);
    for (int i = 0; i < frames; i++) {
        fprintf(fp, " {\"frame\": %d, \"start_ns\": %llu, \"frame_ns\": %llu, \"barrier_wait_ns\": [", i,
                (unsigned long long)fr[i].start_ns, (unsigned long long)fr[i].frame_ns);
        for (int w = 0; w < threads; w++) fprintf(fp, "%s%llu", w ? "," : "", (unsigned long long)fr[i].wait[w]);
        fprintf(fp, "],\n  \"jobs\": [");
        for (int j = 0; j < fr[i].job_count; j++) {
            const rtrt_job_record *jr = &fr[i].jobs[j];
            fprintf(fp, "%s[%u,%u,%u,%u,%llu,%llu]", j ? "," : "", jr->worker, jr->first_tile, jr->tile_count,
                    jr->stride, (unsigned long long)jr->start_ns, (unsigned long long)jr->end_ns);
        }
        fprintf(fp, "]}%s\n", i + 1 < frames ? "," : "");
    }
    fprintf(fp, "],\n\"job_fields\": [\"worker\", \"first_tile\", \"tile_count\", \"stride\", \"start_ns\", \"end_ns\"]}\n");
    int bad = ferror(fp);
    if (fclose(fp) || bad || rename(tmp, path)) {
        remove(tmp);
        return -1;
    }
    return 0;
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
    cli_setup s;
    if ((rc = cli_setup_create(&o, &s))) return rc;
    o.width = s.width; /* a scene file may set the size */
    o.height = s.height;
    if (o.sweep && !s.volume) {
        cli_error(&o, "--iso-sweep needs a volume");
        cli_setup_destroy(&s);
        return EXIT_USAGE;
    }
    rtrt_renderer *r;
    if (rtrt_renderer_create(s.ctx, s.scene, o.width, o.height, &r)) {
        cli_error(&o, "%s", rtrt_context_last_error(s.ctx));
        cli_setup_destroy(&s);
        return EXIT_RUNTIME;
    }
    int threads = rtrt_context_threads(s.ctx);
    frame_record *fr = calloc((size_t)o.frames, sizeof *fr);
    uint64_t *busy_sum = calloc((size_t)threads, sizeof *busy_sum);
    if (!fr || !busy_sum) {
        cli_error(&o, "out of memory");
        rc = EXIT_RUNTIME;
        goto done;
    }
    for (int i = -o.warmup; i < o.frames; i++) {
        if (o.sweep) {
            int k = i < 0 ? 0 : i;
            set_iso(&s, o.frames > 1 ? o.sweep_from + (o.sweep_to - o.sweep_from) * (float)k / (float)(o.frames - 1)
                                     : o.sweep_from);
        }
        uint64_t t0 = clock_now_ns();
        rtrt_status fst = rtrt_render_frame(r, &s.frame);
        uint64_t wall = clock_now_ns() - t0;
        if (fst) {
            cli_error(&o, "%s", rtrt_context_last_error(s.ctx));
            rc = EXIT_RUNTIME;
            goto done;
        }
        if (i < 0) continue;
        rtrt_frame_stats st;
        rtrt_renderer_stats(r, &st);
        frame_record *f = &fr[i];
        /* what a caller waits for: submit to finish, barriers and wake-ups included */
        f->frame_ns = wall;
        f->span_ns = st.frame_ns;
        f->rays = st.rays;
        uint64_t mx = 0, sum = 0;
        for (int w = 0; w < threads; w++) {
            mx = st.busy_ns[w] > mx ? st.busy_ns[w] : mx;
            sum += st.busy_ns[w];
            busy_sum[w] += st.busy_ns[w];
        }
        double mean = (double)sum / threads;
        f->imbalance = mean > 0 ? mx / mean - 1.0 : 0.0;
        f->efficiency = wall ? (double)sum / ((double)threads * wall) : 0.0;
        if (o.trace) {
            f->job_count = st.job_count;
            f->jobs = malloc(sizeof *f->jobs * (size_t)st.job_count + 1);
            f->wait = malloc(sizeof *f->wait * (size_t)threads);
            if (!f->jobs || !f->wait) {
                cli_error(&o, "out of memory");
                rc = EXIT_RUNTIME;
                goto done;
            }
            memcpy(f->jobs, st.jobs, sizeof *f->jobs * (size_t)st.job_count);
            memcpy(f->wait, st.barrier_wait_ns, sizeof *f->wait * (size_t)threads);
            uint64_t first = UINT64_MAX;
            for (int j = 0; j < st.job_count; j++) first = st.jobs[j].start_ns < first ? st.jobs[j].start_ns : first;
            f->start_ns = first;
        }
    }
    uint64_t *ft = malloc(sizeof *ft * (size_t)o.frames);
    double *imb = malloc(sizeof *imb * (size_t)o.frames), *eff = malloc(sizeof *eff * (size_t)o.frames);
    if (!ft || !imb || !eff) {
        free(ft);
        free(imb);
        free(eff);
        cli_error(&o, "out of memory");
        rc = EXIT_RUNTIME;
        goto done;
    }
    uint64_t rays_total = 0, ns_total = 0;
    for (int i = 0; i < o.frames; i++) {
        ft[i] = fr[i].frame_ns;
        imb[i] = fr[i].imbalance;
        eff[i] = fr[i].efficiency;
        rays_total += fr[i].rays;
        ns_total += fr[i].frame_ns;
    }
    qsort(ft, (size_t)o.frames, sizeof *ft, cmp_u64);
    qsort(imb, (size_t)o.frames, sizeof *imb, cmp_double);
    qsort(eff, (size_t)o.frames, sizeof *eff, cmp_double);
    double med = ft[o.frames / 2] / 1e6, mn = ft[0] / 1e6, mxv = ft[o.frames - 1] / 1e6;
    double mrays = ns_total ? rays_total / (ns_total / 1e9) / 1e6 : 0.0;
    char sched[64];
    jobq_schedule_name(o.schedule, sched, sizeof sched);
    const char *scene = o.input ? o.input : "default room";
    if (o.json) {
        printf("{\"scene\": \"%s\", \"width\": %d, \"height\": %d, \"threads\": %d, \"schedule\": \"%s\", "
               "\"frames\": %d, \"frame_ms\": {\"min\": %.4f, \"median\": %.4f, \"max\": %.4f}, \"fps\": %.3f, "
               "\"mrays_per_s\": %.3f, \"rays_per_frame\": %.0f, \"imbalance_median\": %.5f, "
               "\"efficiency_median\": %.5f, \"busy_ms_mean\": [",
               scene, o.width, o.height, threads, sched, o.frames, mn, med, mxv, 1000.0 / med, mrays,
               (double)rays_total / o.frames, imb[o.frames / 2], eff[o.frames / 2]);
        for (int w = 0; w < threads; w++) printf("%s%.4f", w ? ", " : "", busy_sum[w] / 1e6 / o.frames);
        printf("], \"scene_bytes\": %zu", rtrt_scene_bytes(s.scene));
        if (s.volume) {
            printf(", \"volume_mode\": \"%s\", \"iso\": %.4f, \"iso_sweep\": %s", o.mip ? "mip" : "isosurface",
                   s.style.iso[0], o.sweep ? "true" : "false");
        }
        printf("}\n");
    } else {
        printf("rtrt bench: %s, %dx%d, %d threads, schedule %s, %d frames (%d warm-up)\n", scene, o.width, o.height,
               threads, sched, o.frames, o.warmup);
        if (s.volume && o.sweep) printf("  iso sweep   %.2f -> %.2f\n", o.sweep_from, o.sweep_to);
        printf("  frame ms    min %.3f  median %.3f  max %.3f\n", mn, med, mxv);
        printf("  fps         %.2f\n", 1000.0 / med);
        printf("  Mrays/s     %.2f  (%.0f rays a frame)\n", mrays, (double)rays_total / o.frames);
        printf("  busy ms     ");
        for (int w = 0; w < threads && w < 16; w++) printf("%s%.3f", w ? " " : "", busy_sum[w] / 1e6 / o.frames);
        if (threads > 16) printf(" ...");
        printf("  (mean per thread)\n");
        printf("  imbalance   %.2f %%  (max busy / mean busy - 1, median frame)\n", 100.0 * imb[o.frames / 2]);
        printf("  efficiency  %.2f %%  (busy / (threads x frame time), median frame)\n", 100.0 * eff[o.frames / 2]);
        printf("  working set %.2f MB  (primitives, BVH, volumes)\n", rtrt_scene_bytes(s.scene) / 1e6);
    }
    free(ft);
    free(imb);
    free(eff);
    int tx, ty;
    rtrt_renderer_tile_grid(r, &tx, &ty);
    if (o.trace && write_trace(&o, &s, fr, o.frames, tx, ty, o.trace)) {
        cli_error(&o, "%s: cannot write the trace", o.trace);
        rc = EXIT_RUNTIME;
    }
    if (rc == 0 && o.tile_costs && write_tile_costs(&o, &s, r, o.tile_costs)) {
        cli_error(&o, "%s: cannot write the tile costs", o.tile_costs);
        rc = EXIT_RUNTIME;
    }
done:
    if (fr)
        for (int i = 0; i < o.frames; i++) {
            free(fr[i].jobs);
            free(fr[i].wait);
        }
    free(fr);
    free(busy_sum);
    rtrt_renderer_destroy(r);
    cli_setup_destroy(&s);
    return rc;
}
