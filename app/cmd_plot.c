/* cmd_plot.c — `rtrt plot`: the seed's pictures from rtrt's own data. A job
 * trace becomes a Gantt chart (one row per worker, one box per job coloured
 * by its size, barrier waits hatched); a scaling file becomes speedup curves
 * with the ideal line. Written as SVG (-o -: on standard output); PNG
 * through rsvg-convert (librsvg). */
#include <limits.h>
#include <math.h>
#include <stdint.h>
#include <spawn.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "cli.h"
#include "interrupt.h"
#include "json_file.h"

extern char **environ;

/* A colour ramp from dark blue (small) to yellow (large), t in [0,1]. */
static void ramp(double t, char *out)
{
    static const double c[5][3] = {{68, 1, 84}, {59, 82, 139}, {33, 145, 140}, {94, 201, 98}, {253, 231, 37}};
    t = t < 0 ? 0 : t > 1 ? 1 : t;
    double x = t * 4;
    int i = x >= 4 ? 3 : (int)x;
    double f = x - i;
    snprintf(out, 16, "#%02x%02x%02x", (int)(c[i][0] + (c[i + 1][0] - c[i][0]) * f),
             (int)(c[i][1] + (c[i + 1][1] - c[i][1]) * f), (int)(c[i][2] + (c[i + 1][2] - c[i][2]) * f));
}

/* A round tick step giving about `ticks` ticks over range (> 0, finite).
 * The loops are bounded: a double spans 10^-308 .. 10^308. */
static double nice_step(double range, int ticks)
{
    double raw = range / ticks, p = 1;
    for (int i = 0; i < 700 && p * 10 <= raw; i++) p *= 10;
    for (int i = 0; i < 700 && p > raw; i++) p /= 10;
    return raw / p < 2 ? 2 * p : raw / p < 5 ? 5 * p : 10 * p;
}

/* Text from the file (scene, schedule) inside the SVG: XML-escaped, control
 * characters replaced, so a scene path with '<' or '&' cannot break it. */
static void put_xml_text(FILE *f, const char *s)
{
    for (; *s; s++) {
        unsigned char c = (unsigned char)*s;
        if (c == '<') fputs("&lt;", f);
        else if (c == '>') fputs("&gt;", f);
        else if (c == '&') fputs("&amp;", f);
        else if (c == '\'') fputs("&apos;", f);
        else if (c == '"') fputs("&quot;", f);
        else if (c < 0x20 || c == 0x7f) fputc('?', f);
        else fputc(c, f);
    }
}

static void put_string_field(FILE *f, const cJSON *j, const char *key)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(j, key);
    put_xml_text(f, cJSON_IsString(v) ? v->valuestring : "?");
}

/* What a trace may claim. A 32768x32768 image (the largest rtrt renders)
 * has 8.4 million 32x4 tiles; job times are nanoseconds on a 64-bit clock. */
#define PLOT_MAX_TILES ((size_t)1 << 24)
#define PLOT_MAX_NS 9223372036854775807.0

typedef struct plot_job {
    int worker;
    int rank; /* under mpirun (the trace's seventh field), else -1 */
    uint32_t first, count, stride;
    double t0, t1;
} plot_job;

static int cmp_job(const void *a, const void *b)
{
    const plot_job *x = a, *y = b;
    if (x->worker != y->worker) return x->worker < y->worker ? -1 : 1;
    if (x->t0 != y->t0) return x->t0 < y->t0 ? -1 : 1;
    return x->t1 < y->t1 ? -1 : x->t1 > y->t1;
}

/* The trace's "ranks" (a trace written under mpirun: its jobs have a
 * seventh field), else 0. */
static int plot_ranks;

/* One job entry: [worker, first_tile, tile_count, stride, start_ns, end_ns],
 * and under mpirun a seventh, the rank (worker then counts every rank's
 * threads, rank-major). */
static int read_job(const cJSON *jb, const char *what, int threads, size_t ntiles, plot_job *out, char *err, int esz)
{
    static const char *const field[6] = {"worker", "first_tile", "tile_count", "stride", "start_ns", "end_ns"};
    const double hi[6] = {threads - 1, (double)ntiles - 1, (double)ntiles, (double)ntiles, PLOT_MAX_NS, PLOT_MAX_NS};
    const double lo[6] = {0, 0, 1, 1, 0, 0};
    int n = cJSON_IsArray(jb) ? cJSON_GetArraySize(jb) : 0;
    if (n != (plot_ranks ? 7 : 6)) {
        snprintf(err, (size_t)esz, "%s must be an array of %s numbers (worker, first_tile, tile_count, stride, start_ns, end_ns%s)",
                 what, plot_ranks ? "7" : "6", plot_ranks ? ", rank" : "");
        return -1;
    }
    double v[6];
    const cJSON *e = jb->child;
    for (int m = 0; m < 6; m++, e = e->next) {
        char name[160];
        snprintf(name, sizeof name, "%s[%d] (%s)", what, m, field[m]);
        if (json_number_in(e, name, lo[m], hi[m], 1, &v[m], err, esz)) return -1;
    }
    if (v[5] < v[4]) {
        snprintf(err, (size_t)esz, "%s: end_ns %.17g is before start_ns %.17g", what, v[5], v[4]);
        return -1;
    }
    /* the last tile, in 64 bits: (2^24 - 1) * 2^24 cannot overflow */
    uint64_t last = (uint64_t)v[1] + ((uint64_t)v[2] - 1) * (uint64_t)v[3];
    if (last >= ntiles) {
        snprintf(err, (size_t)esz, "%s covers tile %llu of a %zu-tile grid", what, (unsigned long long)last, ntiles);
        return -1;
    }
    double rank = -1;
    if (n == 7) {
        char name[160];
        snprintf(name, sizeof name, "%s[6] (rank)", what);
        if (json_number_in(e, name, 0, plot_ranks - 1, 1, &rank, err, esz)) return -1;
    }
    *out = (plot_job){(int)v[0], (int)rank, (uint32_t)v[1], (uint32_t)v[2], (uint32_t)v[3], v[4], v[5]};
    return 0;
}

/* Checks one frame: each tile exactly once, no worker running two jobs at
 * once, times measured. On success *jobs_out holds its nj jobs sorted by
 * worker and start (free it). seen: ntiles bytes of scratch. */
static int check_frame(const cJSON *fr, int fi, int threads, size_t ntiles, unsigned char *seen, plot_job **jobs_out,
                       size_t *nj_out, char *err, int esz)
{
    const cJSON *jobs = cJSON_GetObjectItemCaseSensitive(fr, "jobs");
    if (!cJSON_IsObject(fr) || !cJSON_IsArray(jobs)) {
        snprintf(err, (size_t)esz, "frames[%d]%s", fi,
                 !cJSON_IsObject(fr) ? " must be an object" : jobs ? ".jobs must be an array" : ".jobs is missing");
        return -1;
    }
    size_t nj = 0;
    for (const cJSON *jb = jobs->child; jb; jb = jb->next) nj++;
    /* every job renders at least one tile of its own */
    if (nj < 1 || nj > ntiles) {
        snprintf(err, (size_t)esz, "frames[%d].jobs has %zu jobs for %zu tiles", fi, nj, ntiles);
        return -1;
    }
    plot_job *pj = malloc(sizeof *pj * nj);
    if (!pj) {
        snprintf(err, (size_t)esz, "frames[%d]: out of memory", fi);
        return -1;
    }
    memset(seen, 0, ntiles);
    size_t k = 0, covered = 0;
    int timed = 0;
    for (const cJSON *jb = jobs->child; jb; jb = jb->next, k++) {
        char what[96];
        snprintf(what, sizeof what, "frames[%d].jobs[%zu]", fi, k);
        if (read_job(jb, what, threads, ntiles, &pj[k], err, esz)) goto bad;
        /* the tiles checked are bounded by the grid, whatever the counts claim */
        covered += pj[k].count;
        if (covered > ntiles) {
            snprintf(err, (size_t)esz, "frames[%d]: the jobs cover more than the %zu tiles (each tile must be covered exactly once)",
                     fi, ntiles);
            goto bad;
        }
        for (uint32_t t = 0; t < pj[k].count; t++) {
            size_t tile = pj[k].first + (size_t)t * pj[k].stride;
            if (seen[tile]++) {
                snprintf(err, (size_t)esz, "frames[%d]: tile %zu is rendered twice (each tile must be covered exactly once)",
                         fi, tile);
                goto bad;
            }
        }
        timed |= pj[k].t0 != 0 || pj[k].t1 != 0;
    }
    for (size_t t = 0; t < ntiles; t++)
        if (!seen[t]) {
            snprintf(err, (size_t)esz, "frames[%d]: tile %zu is never rendered (each tile must be covered exactly once)", fi, t);
            goto bad;
        }
    if (!timed) {
        snprintf(err, (size_t)esz, "frames[%d]: every job time is zero (a trace written without job timing)", fi);
        goto bad;
    }
    /* sorted by worker and start, a job overlaps an earlier one of its worker
     * exactly when it starts before the latest end so far */
    qsort(pj, nj, sizeof *pj, cmp_job);
    double end = 0;
    for (size_t a = 0; a < nj; a++) {
        if (a && pj[a].worker == pj[a - 1].worker && pj[a].t0 < end) {
            snprintf(err, (size_t)esz, "frames[%d]: worker %d runs two jobs at once", fi, pj[a].worker);
            goto bad;
        }
        end = a && pj[a].worker == pj[a - 1].worker && end > pj[a].t1 ? end : pj[a].t1;
    }
    *jobs_out = pj;
    *nj_out = nj;
    return 0;
bad:
    free(pj);
    return -1;
}

/* The trace's grid: threads and tiles, each checked. */
static int trace_grid(const cJSON *j, int *threads, size_t *ntiles, char *err, int esz)
{
    double th, tx, ty;
    plot_ranks = 0;
    if (cJSON_GetObjectItemCaseSensitive(j, "ranks")) {
        double rk;
        if (json_member_in(j, "ranks", 2, 1024, 1, &rk, err, esz)) return -1;
        plot_ranks = (int)rk;
    }
    if (json_member_in(j, "threads", 1, 1024, 1, &th, err, esz) ||
        json_member_in(j, "tiles_x", 1, (double)PLOT_MAX_TILES, 1, &tx, err, esz) ||
        json_member_in(j, "tiles_y", 1, (double)PLOT_MAX_TILES, 1, &ty, err, esz))
        return -1;
    *threads = (int)th;
    *ntiles = (size_t)tx * (size_t)ty; /* each at most 2^24: no overflow */
    if (*ntiles > PLOT_MAX_TILES) {
        snprintf(err, (size_t)esz, "tiles_x x tiles_y is %zu tiles, more than %zu", *ntiles, PLOT_MAX_TILES);
        return -1;
    }
    return 0;
}

/* Every frame is checked, the one drawn is kept: frame_arg, or the last
 * when it is negative. On success *show holds its jobs (free it). */
static int pick_frame(const cJSON *frames, int frame_arg, int threads, size_t ntiles, plot_job **show, size_t *nshow,
                      int *shown, char *err, int esz)
{
    unsigned char *seen = malloc(ntiles);
    if (!seen) {
        snprintf(err, (size_t)esz, "out of memory");
        return -1;
    }
    *show = NULL;
    int fi = 0;
    for (const cJSON *fr = frames->child; fr; fr = fr->next, fi++) {
        plot_job *pj;
        size_t nj;
        /* a long trace takes seconds to check: Ctrl-C is answered between frames */
        int stop = fi == INT_MAX || interrupt_signal();
        if (stop || check_frame(fr, fi, threads, ntiles, seen, &pj, &nj, err, esz)) {
            if (stop) snprintf(err, (size_t)esz, fi == INT_MAX ? "too many frames" : "interrupted");
            free(*show);
            free(seen);
            return -1;
        }
        if (fi == frame_arg || (frame_arg < 0 && !fr->next)) {
            *show = pj;
            *nshow = nj;
            *shown = fi;
        } else {
            free(pj);
        }
    }
    free(seen);
    if (!*show) {
        snprintf(err, (size_t)esz, "trace has %d frames; --frame %d does not exist", fi, frame_arg);
        return -1;
    }
    return 0;
}

/* The Gantt chart's geometry: where time t (ns) and worker w land. */
typedef struct gantt {
    int left, right, top, row, W, H, threads;
    double t0, t1, span_ms, sx, maxsize;
} gantt;

static void gantt_boxes(FILE *f, const gantt *g, const plot_job *show, size_t nshow, double *last)
{
    /* under mpirun a row is a thread of a rank: the rank its jobs name */
    int *row_rank = calloc((size_t)g->threads, sizeof *row_rank);
    for (int w = 0; w < g->threads; w++) last[w] = g->t0;
    for (int w = 0; row_rank && w < g->threads; w++) row_rank[w] = -1;
    for (size_t k = 0; row_rank && k < nshow; k++) row_rank[show[k].worker] = show[k].rank;
    for (size_t k = 0; k < nshow; k++) {
        const plot_job *p = &show[k];
        char col[16];
        ramp(g->maxsize > 1 ? log(p->count) / log(g->maxsize) : 1.0, col);
        double x = g->left + (p->t0 - g->t0) / 1e6 * g->sx, wd = (p->t1 - p->t0) / 1e6 * g->sx;
        fprintf(f, "<rect x='%.2f' y='%d' width='%.2f' height='%d' fill='%s' stroke='white' stroke-width='0.3'/>\n", x,
                g->top + g->row * p->worker + 3, wd < 0.3 ? 0.3 : wd, g->row - 6, col);
        if (p->t1 > last[p->worker]) last[p->worker] = p->t1;
    }
    for (int w = 0, first = 0; w < g->threads; w++) {
        int rk = row_rank ? row_rank[w] : -1;
        if (w && row_rank && rk != row_rank[w - 1]) first = w;
        if (rk >= 0)
            fprintf(f, "<text x='%d' y='%d' text-anchor='end'>rank %d thread %d</text>\n", g->left - 8,
                    g->top + g->row * w + g->row / 2 + 4, rk, w - first);
        else
            fprintf(f, "<text x='%d' y='%d' text-anchor='end'>worker %d</text>\n", g->left - 8,
                    g->top + g->row * w + g->row / 2 + 4, w);
        double x = g->left + (last[w] - g->t0) / 1e6 * g->sx, wd = (g->t1 - last[w]) / 1e6 * g->sx;
        if (wd > 0.2)
            fprintf(f, "<rect x='%.2f' y='%d' width='%.2f' height='%d' fill='url(#hatch)'/>\n", x,
                    g->top + g->row * w + 3, wd, g->row - 6);
    }    free(row_rank);
}

/* The time axis and the legend: job size ramp and barrier wait. */
static void gantt_axis(FILE *f, const gantt *g)
{
    int left = g->left, W = g->W, right = g->right;
    int axis_y = g->top + g->row * g->threads + 6;
    fprintf(f, "<line x1='%d' y1='%d' x2='%d' y2='%d' stroke='black'/>\n", left, axis_y, W - right, axis_y);
    double step = nice_step(g->span_ms, 8);
    /* about 8 ticks; the bound is for a step that rounding made tiny */
    for (int k = 0; k <= 100 && k * step <= g->span_ms + 1e-9; k++) {
        double t = k * step, x = left + t * g->sx;
        fprintf(f, "<line x1='%.1f' y1='%d' x2='%.1f' y2='%d' stroke='black'/><text x='%.1f' y='%d' text-anchor='middle'>%g</text>\n",
                x, axis_y, x, axis_y + 5, x, axis_y + 18, t);
    }
    fprintf(f, "<text x='%d' y='%d' text-anchor='middle'>time since the frame's first job (ms)</text>\n", (left + W - right) / 2, axis_y + 36);
    int ly = axis_y + 52;
    for (int k = 0; k <= 10; k++) {
        char col[16];
        ramp(k / 10.0, col);
        fprintf(f, "<rect x='%d' y='%d' width='14' height='12' fill='%s'/>\n", left + 14 * k, ly, col);
    }
    fprintf(f, "<text x='%d' y='%d'>job size: 1 .. %g tiles (log)</text>\n", left + 160, ly + 10, g->maxsize);
    fprintf(f, "<rect x='%d' y='%d' width='28' height='12' fill='url(#hatch)'/><text x='%d' y='%d'>barrier wait</text>\n",
            left + 420, ly, left + 454, ly + 10);
}

static int draw_gantt(FILE *f, const cJSON *j, int threads, const plot_job *show, size_t nshow, int shown, char *err,
                      int esz)
{
    gantt g = {.left = 130, .right = 30, .top = 60, .row = 26, .W = 1000, .threads = threads, .t0 = INFINITY, .maxsize = 1};
    for (size_t k = 0; k < nshow; k++) {
        g.t0 = show[k].t0 < g.t0 ? show[k].t0 : g.t0;
        g.t1 = show[k].t1 > g.t1 ? show[k].t1 : g.t1;
        g.maxsize = show[k].count > g.maxsize ? show[k].count : g.maxsize;
    }
    /* times are whole nanoseconds below 2^63: the span is finite, and at
     * least 1 ns unless every job is empty */
    g.span_ms = (g.t1 - g.t0) / 1e6;
    if (!(g.span_ms > 0)) g.span_ms = 1e-3;
    g.H = g.top + g.row * threads + 90;
    g.sx = (g.W - g.left - g.right) / g.span_ms;
    double *last = calloc((size_t)threads, sizeof *last);
    if (!last) {
        snprintf(err, (size_t)esz, "out of memory");
        return -1;
    }
    fprintf(f, "<svg xmlns='http://www.w3.org/2000/svg' width='%d' height='%d' font-family='sans-serif' font-size='12'>\n", g.W, g.H);
    fprintf(f, "<defs><pattern id='hatch' width='6' height='6' patternUnits='userSpaceOnUse' patternTransform='rotate(45)'>"
               "<rect width='6' height='6' fill='#eee'/><line x1='0' y1='0' x2='0' y2='6' stroke='#999' stroke-width='2'/></pattern></defs>\n");
    fprintf(f, "<rect width='%d' height='%d' fill='white'/>\n", g.W, g.H);
    fprintf(f, "<text x='%d' y='24' font-size='15'>", g.left);
    put_string_field(f, j, "scene");
    fprintf(f, ": %d threads, schedule ", threads);
    put_string_field(f, j, "schedule");
    fprintf(f, ", frame %d, %.3f ms</text>\n", shown, g.span_ms);
    gantt_boxes(f, &g, show, nshow, last);
    free(last);
    gantt_axis(f, &g);
    fprintf(f, "</svg>\n");
    return 0;
}

static int plot_trace(FILE *f, const cJSON *j, int frame_arg, char *err, int esz)
{
    if (json_check_job_timing(j, err, esz)) return -1;
    const cJSON *frames = cJSON_GetObjectItemCaseSensitive(j, "frames");
    if (!cJSON_IsArray(frames) || !frames->child) {
        snprintf(err, (size_t)esz, "frames %s", frames ? "must be a non-empty array" : "is missing");
        return -1;
    }
    int threads, shown = -1;
    size_t ntiles, nshow = 0;
    plot_job *show;
    if (trace_grid(j, &threads, &ntiles, err, esz) ||
        pick_frame(frames, frame_arg, threads, ntiles, &show, &nshow, &shown, err, esz))
        return -1;
    int rc = draw_gantt(f, j, threads, show, nshow, shown, err, esz);
    free(show);
    return rc;
}

/* What a scaling file may claim: simulate takes up to 64 processor counts
 * of at most 4096, and 17 series. */
#define PLOT_MAX_PROCS 4096
#define PLOT_MAX_POINTS 64
#define PLOT_MAX_SERIES 64

static int plot_scaling(FILE *f, const cJSON *j, char *err, int esz)
{
    double *procs = NULL;
    size_t np = 0;
    const cJSON *series = cJSON_GetObjectItemCaseSensitive(j, "series");
    if (json_numbers_in(cJSON_GetObjectItemCaseSensitive(j, "procs"), "procs", 1, PLOT_MAX_PROCS, 1, PLOT_MAX_POINTS,
                        &procs, &np, err, esz))
        return -1;
    size_t ns = 0;
    for (const cJSON *s = cJSON_IsArray(series) ? series->child : NULL; s; s = s->next) ns++;
    if (!cJSON_IsArray(series) || ns < 1 || ns > PLOT_MAX_SERIES) {
        snprintf(err, (size_t)esz, "series must be an array of 1 to %d objects", PLOT_MAX_SERIES);
        free(procs);
        return -1;
    }
    double pmax = 1;
    for (size_t i = 0; i < np; i++) pmax = procs[i] > pmax ? procs[i] : pmax;
    const int left = 70, right = 190, top = 50, bottom = 60, W = 900, H = 620;
    double sx = (W - left - right) / pmax, sy = (H - top - bottom) / pmax;
    fprintf(f, "<svg xmlns='http://www.w3.org/2000/svg' width='%d' height='%d' font-family='sans-serif' font-size='12'>\n", W, H);
    fprintf(f, "<rect width='%d' height='%d' fill='white'/>\n", W, H);
    fprintf(f, "<text x='%d' y='28' font-size='15'>predicted speedup, ", left);
    put_string_field(f, j, "scene");
    fprintf(f, " (simulated from measured tile costs)</text>\n");
    double step = nice_step(pmax, 8);
    for (int k = 0; k <= 100 && k * step <= pmax + 1e-9; k++) {
        double v = k * step;
        fprintf(f, "<line x1='%.1f' y1='%d' x2='%.1f' y2='%d' stroke='#ddd'/><text x='%.1f' y='%d' text-anchor='middle'>%g</text>\n",
                left + v * sx, top, left + v * sx, H - bottom, left + v * sx, H - bottom + 16, v);
        fprintf(f, "<line x1='%d' y1='%.1f' x2='%d' y2='%.1f' stroke='#ddd'/><text x='%d' y='%.1f' text-anchor='end'>%g</text>\n",
                left, H - bottom - v * sy, W - right, H - bottom - v * sy, left - 6, H - bottom - v * sy + 4, v);
    }
    fprintf(f, "<text x='%d' y='%d' text-anchor='middle'>processors</text>\n", (left + W - right) / 2, H - 20);
    fprintf(f, "<text x='18' y='%d' transform='rotate(-90 18 %d)' text-anchor='middle'>speedup</text>\n", (top + H - bottom) / 2,
            (top + H - bottom) / 2);
    fprintf(f, "<line x1='%d' y1='%d' x2='%.1f' y2='%.1f' stroke='black' stroke-dasharray='6,4'/>\n", left, H - bottom,
            left + pmax * sx, H - bottom - pmax * sy);
    fprintf(f, "<text x='%d' y='%d'>- - ideal</text>\n", W - right + 14, top + 10);
    static const char *colours[] = {"#d62728", "#1f77b4", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf"};
    int si = 0;
    for (const cJSON *s = series->child; s; s = s->next, si++) {
        double *sp = NULL;
        size_t n = 0;
        char what[64];
        snprintf(what, sizeof what, "series[%d].speedup", si);
        /* a speedup beyond the processors is drawn off the chart, not refused;
         * one beyond a million is not a speedup */
        if (json_numbers_in(cJSON_GetObjectItemCaseSensitive(s, "speedup"), what, 0, 1e6, 0, PLOT_MAX_POINTS, &sp, &n,
                            err, esz) ||
            n != np) {
            if (sp) snprintf(err, (size_t)esz, "%s has %zu numbers, procs has %zu", what, n, np);
            free(sp);
            free(procs);
            return -1;
        }
        const char *col = colours[si % 8];
        fprintf(f, "<polyline fill='none' stroke='%s' stroke-width='2' points='", col);
        for (size_t i = 0; i < np; i++) fprintf(f, "%.1f,%.1f ", left + procs[i] * sx, H - bottom - sp[i] * sy);
        fprintf(f, "'/>\n");
        for (size_t i = 0; i < np; i++)
            fprintf(f, "<circle cx='%.1f' cy='%.1f' r='3' fill='%s'/>\n", left + procs[i] * sx, H - bottom - sp[i] * sy, col);
        fprintf(f, "<rect x='%d' y='%d' width='10' height='10' fill='%s'/><text x='%d' y='%d'>", W - right + 14,
                top + 24 + 18 * si, col, W - right + 30, top + 33 + 18 * si);
        put_string_field(f, s, "schedule");
        fprintf(f, "</text>\n");
        free(sp);
    }
    fprintf(f, "</svg>\n");
    free(procs);
    return 0;
}

/* The chart for file j into f; the kind decides which. */
static int plot_file(FILE *f, const cJSON *j, int frame, char *err, int esz)
{
    const cJSON *kind = cJSON_GetObjectItemCaseSensitive(j, "kind");
    if (cJSON_IsString(kind) && !strcmp(kind->valuestring, "rtrt-trace")) return plot_trace(f, j, frame, err, esz);
    if (cJSON_IsString(kind) && !strcmp(kind->valuestring, "rtrt-scaling")) return plot_scaling(f, j, err, esz);
    snprintf(err, (size_t)esz, "unknown file kind (expected an rtrt trace or scaling file)");
    return -1;
}

/* Rasterising is librsvg's job, not ours: svg into out, through a
 * temporary beside it. */
static int svg_to_png(const char *svg, const char *out, char *err, int esz)
{
    char tmp_out[4096];
    snprintf(tmp_out, sizeof tmp_out, "%s.tmp-%d", out, (int)getpid());
    char *args[] = {"rsvg-convert", "-f", "png", "-o", tmp_out, (char *)svg, NULL};
    pid_t pid;
    int status = 0;
    if (posix_spawnp(&pid, "rsvg-convert", NULL, NULL, args, environ) != 0 || waitpid(pid, &status, 0) < 0 ||
        !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
        snprintf(err, (size_t)esz, "rsvg-convert failed (install librsvg2-bin)");
        remove(tmp_out);
        return -1;
    }
    if (rename(tmp_out, out)) {
        snprintf(err, (size_t)esz, "cannot write");
        return -1;
    }
    return 0;
}

/* The chart as a file: an SVG written to a temporary and renamed (or
 * rasterised from it), so no partial output is ever left. */
static int plot_to_file(const cli_options *o, const cJSON *j, const char **about, char *err, int esz)
{
    char svg[4096];
    snprintf(svg, sizeof svg, "%s.tmp-%d.svg", o->output, (int)getpid());
    FILE *f = fopen(svg, "w");
    if (!f) {
        *about = o->output;
        snprintf(err, (size_t)esz, "cannot create");
        return -1;
    }
    int rc = plot_file(f, j, o->frame, err, esz);
    if (rc == 0) *about = o->output;
    if (fclose(f) && rc == 0) {
        snprintf(err, (size_t)esz, "cannot write");
        rc = -1;
    }
    if (rc == 0 && cli_has_suffix(o->output, ".png")) {
        rc = svg_to_png(svg, o->output, err, esz);
        remove(svg);
    } else if (rc == 0) {
        if (rename(svg, o->output)) {
            snprintf(err, (size_t)esz, "cannot write");
            rc = -1;
        }
    } else {
        remove(svg);
    }
    return rc;
}

int cmd_plot(int argc, char **argv)
{
    cli_options o;
    int rc = cli_parse(argc, argv, 2, CMD_PLOT, "plot", &o);
    if (rc) return rc < 0 ? EXIT_OK : rc;
    if (!o.input || !o.output) {
        cli_error(&o, "needs FILE and -o OUT.png|OUT.svg (or -o - for the SVG on standard output)");
        return EXIT_USAGE;
    }
    int to_stdout = cli_is_stdio(o.output);
    if (!to_stdout && !cli_has_suffix(o.output, ".png") && !cli_has_suffix(o.output, ".svg")) {
        cli_error(&o, "output '%s' must end in .png or .svg (or be - for the SVG on standard output)", o.output);
        return EXIT_USAGE;
    }
    char err[512];
    cJSON *j = json_file_load(o.input, err, sizeof err);
    if (!j) {
        cli_error(&o, "%s", err);
        return EXIT_RUNTIME;
    }
    const char *about = o.input; /* the file an error concerns: the input until the writing starts */
    err[0] = '\0';
    if (to_stdout) {
        /* the SVG straight out: a reader sees a failure by the status (and
         * a chart cut short by its missing </svg>) */
        rc = plot_file(stdout, j, o.frame, err, sizeof err);
        if (rc == 0) about = "standard output";
        if (rc == 0 && (fflush(stdout) || ferror(stdout))) {
            snprintf(err, sizeof err, "cannot write");
            rc = -1;
        }
    } else {
        rc = plot_to_file(&o, j, &about, err, sizeof err);
    }
    cJSON_Delete(j);
    if (rc) {
        cli_error(&o, "%s: %s", about, err);
        return EXIT_RUNTIME;
    }
    return EXIT_OK;
}
