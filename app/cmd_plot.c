/* cmd_plot.c — `rtrt plot`: the seed's pictures from rtrt's own data. A job
 * trace becomes a Gantt chart (one row per worker, one box per job coloured
 * by its size, barrier waits hatched); a scaling file becomes speedup curves
 * with the ideal line. Written as SVG; PNG through rsvg-convert (librsvg). */
#include <math.h>
#include <spawn.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "cli.h"
#include "json_file.h"
#include "../src/core/text.h"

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

static double nice_step(double range, int ticks)
{
    double raw = range / ticks, p = 1;
    while (p * 10 <= raw) p *= 10;
    while (p > raw) p /= 10;
    return raw / p < 2 ? 2 * p : raw / p < 5 ? 5 * p : 10 * p;
}

typedef struct plot_job {
    int worker, first, count, stride;
    double t0, t1;
} plot_job;

static int plot_trace(FILE *f, const cJSON *j, int frame_arg, char *err, int esz)
{
    const cJSON *frames = cJSON_GetObjectItemCaseSensitive(j, "frames");
    int nf = cJSON_GetArraySize(frames);
    if (!cJSON_IsArray(frames) || nf < 1) {
        snprintf(err, (size_t)esz, "trace has no frames");
        return -1;
    }
    int threads = cJSON_GetObjectItemCaseSensitive(j, "threads") ? cJSON_GetObjectItemCaseSensitive(j, "threads")->valueint : 0;
    int tx = cJSON_GetObjectItemCaseSensitive(j, "tiles_x") ? cJSON_GetObjectItemCaseSensitive(j, "tiles_x")->valueint : 0;
    int ty = cJSON_GetObjectItemCaseSensitive(j, "tiles_y") ? cJSON_GetObjectItemCaseSensitive(j, "tiles_y")->valueint : 0;
    if (threads < 1 || threads > 1024 || tx < 1 || ty < 1) {
        snprintf(err, (size_t)esz, "trace lacks threads, tiles_x or tiles_y");
        return -1;
    }
    int ntiles = tx * ty;
    /* every frame: each tile exactly once, no worker running two jobs at once */
    const cJSON *show = NULL;
    int fi = 0;
    for (const cJSON *fr = frames->child; fr; fr = fr->next, fi++) {
        const cJSON *jobs = cJSON_GetObjectItemCaseSensitive(fr, "jobs");
        int nj = cJSON_GetArraySize(jobs);
        int *seen = calloc((size_t)ntiles, sizeof *seen);
        plot_job *pj = calloc((size_t)(nj > 0 ? nj : 1), sizeof *pj);
        int k = 0, bad = !seen || !pj || !cJSON_IsArray(jobs);
        for (const cJSON *jb = jobs ? jobs->child : NULL; jb && !bad; jb = jb->next, k++) {
            double v[6];
            int m = 0;
            for (const cJSON *e = jb->child; e && m < 6; e = e->next) v[m++] = e->valuedouble;
            if (m != 6 || v[0] < 0 || v[0] >= threads || v[2] < 1 || v[4] > v[5]) {
                bad = 1;
                break;
            }
            pj[k] = (plot_job){(int)v[0], (int)v[1], (int)v[2], (int)v[3], v[4], v[5]};
            for (int t = 0; t < pj[k].count; t++) {
                long tile = (long)pj[k].first + (long)t * pj[k].stride;
                if (tile < 0 || tile >= ntiles || seen[tile]++) bad = 1;
            }
        }
        for (int t = 0; t < ntiles && !bad; t++) bad = seen[t] != 1;
        if (bad) {
            snprintf(err, (size_t)esz, "frame %d: tiles not covered exactly once (or a malformed job)", fi);
        } else {
            for (int a = 0; a < nj && !bad; a++)
                for (int b = a + 1; b < nj; b++)
                    if (pj[a].worker == pj[b].worker && pj[a].t0 < pj[b].t1 && pj[b].t0 < pj[a].t1) {
                        snprintf(err, (size_t)esz, "frame %d: worker %d runs two jobs at once", fi, pj[a].worker);
                        bad = 1;
                        break;
                    }
        }
        free(seen);
        free(pj);
        if (bad) return -1;
        if (fi == (frame_arg < 0 ? nf - 1 : frame_arg)) show = fr;
    }
    if (!show) {
        snprintf(err, (size_t)esz, "trace has %d frames; --frame %d does not exist", nf, frame_arg);
        return -1;
    }
    const cJSON *jobs = cJSON_GetObjectItemCaseSensitive(show, "jobs");
    double t0 = INFINITY, t1 = 0, maxsize = 1;
    for (const cJSON *jb = jobs->child; jb; jb = jb->next) {
        double s = cJSON_GetArrayItem(jb, 4)->valuedouble, e = cJSON_GetArrayItem(jb, 5)->valuedouble;
        double c = cJSON_GetArrayItem(jb, 2)->valuedouble;
        t0 = s < t0 ? s : t0;
        t1 = e > t1 ? e : t1;
        maxsize = c > maxsize ? c : maxsize;
    }
    double span = (t1 - t0) / 1e6;
    if (!(span > 0)) span = 1e-3;
    const int left = 90, right = 30, top = 60, row = 26, W = 1000;
    int H = top + row * threads + 90;
    double sx = (W - left - right) / span;
    const cJSON *sc = cJSON_GetObjectItemCaseSensitive(j, "schedule"), *scn = cJSON_GetObjectItemCaseSensitive(j, "scene");
    fprintf(f, "<svg xmlns='http://www.w3.org/2000/svg' width='%d' height='%d' font-family='sans-serif' font-size='12'>\n", W, H);
    fprintf(f, "<defs><pattern id='hatch' width='6' height='6' patternUnits='userSpaceOnUse' patternTransform='rotate(45)'>"
               "<rect width='6' height='6' fill='#eee'/><line x1='0' y1='0' x2='0' y2='6' stroke='#999' stroke-width='2'/></pattern></defs>\n");
    fprintf(f, "<rect width='%d' height='%d' fill='white'/>\n", W, H);
    fprintf(f, "<text x='%d' y='24' font-size='15'>%s: %d threads, schedule %s, frame %d, %.3f ms</text>\n", left,
            cJSON_IsString(scn) ? scn->valuestring : "?", threads, cJSON_IsString(sc) ? sc->valuestring : "?",
            frame_arg < 0 ? nf - 1 : frame_arg, span);
    double *last = calloc((size_t)threads, sizeof *last);
    for (int w = 0; w < threads; w++) last[w] = t0;
    for (const cJSON *jb = jobs->child; jb; jb = jb->next) {
        int w = cJSON_GetArrayItem(jb, 0)->valueint;
        double c = cJSON_GetArrayItem(jb, 2)->valuedouble;
        double s = cJSON_GetArrayItem(jb, 4)->valuedouble, e = cJSON_GetArrayItem(jb, 5)->valuedouble;
        char col[16];
        ramp(maxsize > 1 ? log(c) / log(maxsize) : 1.0, col);
        double x = left + (s - t0) / 1e6 * sx, wd = (e - s) / 1e6 * sx;
        fprintf(f, "<rect x='%.2f' y='%d' width='%.2f' height='%d' fill='%s' stroke='white' stroke-width='0.3'/>\n", x,
                top + row * w + 3, wd < 0.3 ? 0.3 : wd, row - 6, col);
        if (e > last[w]) last[w] = e;
    }
    for (int w = 0; w < threads; w++) {
        fprintf(f, "<text x='%d' y='%d' text-anchor='end'>worker %d</text>\n", left - 8, top + row * w + row / 2 + 4, w);
        double x = left + (last[w] - t0) / 1e6 * sx, wd = (t1 - last[w]) / 1e6 * sx;
        if (wd > 0.2)
            fprintf(f, "<rect x='%.2f' y='%d' width='%.2f' height='%d' fill='url(#hatch)'/>\n", x, top + row * w + 3, wd, row - 6);
    }
    free(last);
    int axis_y = top + row * threads + 6;
    fprintf(f, "<line x1='%d' y1='%d' x2='%d' y2='%d' stroke='black'/>\n", left, axis_y, W - right, axis_y);
    double step = nice_step(span, 8);
    for (double t = 0; t <= span + 1e-9; t += step) {
        double x = left + t * sx;
        fprintf(f, "<line x1='%.1f' y1='%d' x2='%.1f' y2='%d' stroke='black'/><text x='%.1f' y='%d' text-anchor='middle'>%g</text>\n",
                x, axis_y, x, axis_y + 5, x, axis_y + 18, t);
    }
    fprintf(f, "<text x='%d' y='%d' text-anchor='middle'>time since the frame's first job (ms)</text>\n", (left + W - right) / 2, axis_y + 36);
    /* legend: job size ramp and barrier wait */
    int ly = axis_y + 52;
    for (int k = 0; k <= 10; k++) {
        char col[16];
        ramp(k / 10.0, col);
        fprintf(f, "<rect x='%d' y='%d' width='14' height='12' fill='%s'/>\n", left + 14 * k, ly, col);
    }
    fprintf(f, "<text x='%d' y='%d'>job size: 1 .. %g tiles (log)</text>\n", left + 160, ly + 10, maxsize);
    fprintf(f, "<rect x='%d' y='%d' width='28' height='12' fill='url(#hatch)'/><text x='%d' y='%d'>barrier wait</text>\n",
            left + 420, ly, left + 454, ly + 10);
    fprintf(f, "</svg>\n");
    return 0;
}

static int plot_scaling(FILE *f, const cJSON *j, char *err, int esz)
{
    double *procs = NULL;
    int np = 0;
    const cJSON *series = cJSON_GetObjectItemCaseSensitive(j, "series");
    if (json_numbers(cJSON_GetObjectItemCaseSensitive(j, "procs"), &procs, &np) || np < 1 || !cJSON_IsArray(series)) {
        snprintf(err, (size_t)esz, "scaling file lacks procs or series");
        free(procs);
        return -1;
    }
    double pmax = 1;
    for (int i = 0; i < np; i++) pmax = procs[i] > pmax ? procs[i] : pmax;
    const int left = 70, right = 190, top = 50, bottom = 60, W = 900, H = 620;
    double sx = (W - left - right) / pmax, sy = (H - top - bottom) / pmax;
    const cJSON *scn = cJSON_GetObjectItemCaseSensitive(j, "scene");
    fprintf(f, "<svg xmlns='http://www.w3.org/2000/svg' width='%d' height='%d' font-family='sans-serif' font-size='12'>\n", W, H);
    fprintf(f, "<rect width='%d' height='%d' fill='white'/>\n", W, H);
    fprintf(f, "<text x='%d' y='28' font-size='15'>predicted speedup, %s (simulated from measured tile costs)</text>\n", left,
            cJSON_IsString(scn) ? scn->valuestring : "?");
    double step = nice_step(pmax, 8);
    for (double v = 0; v <= pmax + 1e-9; v += step) {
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
        int n = 0;
        const cJSON *name = cJSON_GetObjectItemCaseSensitive(s, "schedule");
        if (json_numbers(cJSON_GetObjectItemCaseSensitive(s, "speedup"), &sp, &n) || n != np) {
            snprintf(err, (size_t)esz, "series %d has no speedup array of %d numbers", si, np);
            free(sp);
            free(procs);
            return -1;
        }
        const char *col = colours[si % 8];
        fprintf(f, "<polyline fill='none' stroke='%s' stroke-width='2' points='", col);
        for (int i = 0; i < np; i++) fprintf(f, "%.1f,%.1f ", left + procs[i] * sx, H - bottom - sp[i] * sy);
        fprintf(f, "'/>\n");
        for (int i = 0; i < np; i++)
            fprintf(f, "<circle cx='%.1f' cy='%.1f' r='3' fill='%s'/>\n", left + procs[i] * sx, H - bottom - sp[i] * sy, col);
        fprintf(f, "<rect x='%d' y='%d' width='10' height='10' fill='%s'/><text x='%d' y='%d'>%s</text>\n", W - right + 14,
                top + 24 + 18 * si, col, W - right + 30, top + 33 + 18 * si, cJSON_IsString(name) ? name->valuestring : "?");
        free(sp);
    }
    fprintf(f, "</svg>\n");
    free(procs);
    return 0;
}

int cmd_plot(int argc, char **argv)
{
    const char *in = NULL, *out = NULL;
    int frame = -1;
    for (int i = 2; i < argc; i++) {
        if (!strcmp(argv[i], "--help")) {
            printf("usage: rtrt plot FILE -o OUT.png|OUT.svg [--frame N]\n"
                   "  A trace (rtrt bench --trace) becomes a Gantt chart of one frame's jobs per worker\n"
                   "  (default: the last frame); a scaling file (rtrt simulate -o) becomes speedup curves.\n"
                   "  The trace is checked first: every tile exactly once per frame, no overlapping jobs.\n");
            return EXIT_OK;
        } else if (!strcmp(argv[i], "-o") && i + 1 < argc) {
            out = argv[++i];
        } else if (!strcmp(argv[i], "--frame") && i + 1 < argc) {
            char *end;
            long v = strtol(argv[++i], &end, 10);
            if (*end || v < 0 || v > 1000000) {
                fprintf(stderr, "rtrt plot: invalid value '%s' for --frame\n", argv[i]);
                return EXIT_USAGE;
            }
            frame = (int)v;
        } else if (argv[i][0] == '-') {
            fprintf(stderr, "rtrt plot: unknown option '%s' (see rtrt plot --help)\n", argv[i]);
            return EXIT_USAGE;
        } else if (!in) {
            in = argv[i];
        } else {
            fprintf(stderr, "rtrt plot: unexpected argument '%s'\n", argv[i]);
            return EXIT_USAGE;
        }
    }
    if (!in || !out) {
        fprintf(stderr, "rtrt plot: needs FILE and -o OUT.png|OUT.svg\n");
        return EXIT_USAGE;
    }
    int png = text_has_suffix(out, ".png");
    if (!png && !text_has_suffix(out, ".svg")) {
        fprintf(stderr, "rtrt plot: output '%s' must end in .png or .svg\n", out);
        return EXIT_USAGE;
    }
    char err[512];
    cJSON *j = json_file_load(in, err, sizeof err);
    if (!j) {
        fprintf(stderr, "rtrt plot: %s\n", err);
        return EXIT_RUNTIME;
    }
    const cJSON *kind = cJSON_GetObjectItemCaseSensitive(j, "kind");
    char svg[4096], tmp_out[4096];
    snprintf(svg, sizeof svg, "%s.tmp-%d.svg", out, (int)getpid());
    snprintf(tmp_out, sizeof tmp_out, "%s.tmp-%d", out, (int)getpid());
    FILE *f = fopen(svg, "w");
    if (!f) {
        fprintf(stderr, "rtrt plot: %s: cannot create\n", out);
        cJSON_Delete(j);
        return EXIT_RUNTIME;
    }
    int rc = -1;
    const char *about = in; /* the file an error concerns: the input until the writing starts */
    err[0] = '\0';
    if (cJSON_IsString(kind) && !strcmp(kind->valuestring, "rtrt-trace"))
        rc = plot_trace(f, j, frame, err, sizeof err);
    else if (cJSON_IsString(kind) && !strcmp(kind->valuestring, "rtrt-scaling"))
        rc = plot_scaling(f, j, err, sizeof err);
    else
        snprintf(err, sizeof err, "unknown file kind (expected an rtrt trace or scaling file)");
    cJSON_Delete(j);
    if (rc == 0) about = out;
    if (fclose(f) && rc == 0) {
        snprintf(err, sizeof err, "cannot write");
        rc = -1;
    }
    if (rc == 0 && png) {
        /* rasterising is librsvg's job, not ours */
        char *args[] = {"rsvg-convert", "-f", "png", "-o", tmp_out, svg, NULL};
        pid_t pid;
        int status = 0;
        if (posix_spawnp(&pid, "rsvg-convert", NULL, NULL, args, environ) != 0 || waitpid(pid, &status, 0) < 0 ||
            !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
            snprintf(err, sizeof err, "rsvg-convert failed (install librsvg2-bin)");
            rc = -1;
            remove(tmp_out);
        } else if (rename(tmp_out, out)) {
            snprintf(err, sizeof err, "cannot write");
            rc = -1;
        }
        remove(svg);
    } else if (rc == 0) {
        if (rename(svg, out)) {
            snprintf(err, sizeof err, "cannot write");
            rc = -1;
        }
    } else {
        remove(svg);
    }
    if (rc) {
        fprintf(stderr, "rtrt plot: %s: %s\n", about, err);
        return EXIT_RUNTIME;
    }
    return EXIT_OK;
}
