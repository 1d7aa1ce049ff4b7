/* progress.c — the progress bar: `rtrt render: [#######.........]  43.1 %
 * frame 3/10  ETA 0:12`, redrawn in place with \r at most ten times a
 * second and erased with ESC[K when the job ends. It draws only on a
 * terminal: a pipe or a file gets nothing, so logs and scripts never see it. */
#include "progress.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#define PROGRESS_DELAY_NS 1000000000ull /* jobs shorter than this show nothing ... */
#define PROGRESS_EVERY_NS 100000000ull
#define PROGRESS_WIDTH 24               /* cells of the bar */

int progress_allowed(const cli_options *o) { return !o->json && !o->quiet && isatty(STDERR_FILENO); }

/* ... unless RTRT_PROGRESS_DELAY_MS says otherwise: the tests' way to see a
 * bar on a short job (0 draws at once). */
static uint64_t delay_ns(void)
{
    const char *e = getenv("RTRT_PROGRESS_DELAY_MS");
    char *end;
    long ms = e ? strtol(e, &end, 10) : -1;
    return e && *e && !*end && ms >= 0 && ms < 3600000 ? (uint64_t)ms * 1000000u : PROGRESS_DELAY_NS;
}

void progress_start(cli_progress *p, const cli_options *o, const char *label)
{
    memset(p, 0, sizeof *p);
    p->on = progress_allowed(o);
    p->t0 = rtrt_now_ns();
    p->delay = delay_ns();
    snprintf(p->label, sizeof p->label, "%s", label);
}

static void eta_text(double seconds, char *buf, size_t size)
{
    if (!(seconds >= 0) || seconds > 99 * 3600.0) {
        snprintf(buf, size, "--:--");
        return;
    }
    long s = (long)(seconds + 0.5);
    if (s >= 3600)
        snprintf(buf, size, "%ld:%02ld:%02ld", s / 3600, s / 60 % 60, s % 60);
    else
        snprintf(buf, size, "%ld:%02ld", s / 60, s % 60);
}

void progress_update(cli_progress *p, double done, const char *detail)
{
    if (!p->on) return;
    uint64_t now = rtrt_now_ns();
    if (now - p->t0 < p->delay || (p->drawn && now - p->last < PROGRESS_EVERY_NS)) return;
    done = done > 0 ? (done < 1 ? done : 1) : 0;
    char bar[PROGRESS_WIDTH + 1], eta[32];
    int full = (int)(done * PROGRESS_WIDTH);
    for (int i = 0; i < PROGRESS_WIDTH; i++) bar[i] = i < full ? '#' : '.';
    bar[PROGRESS_WIDTH] = '\0';
    /* the rate so far gives the rest: elapsed * (1 - done) / done */
    double elapsed = (double)(now - p->t0) / 1e9;
    eta_text(done > 0.001 ? elapsed * (1 - done) / done : -1, eta, sizeof eta);
    /* ESC[K erases what a longer previous line left to the right */
    fprintf(stderr, "\r%s: [%s] %5.1f %%%s%s  ETA %s\033[K", p->label, bar, 100 * done, detail ? "  " : "",
            detail ? detail : "", eta);
    fflush(stderr);
    p->drawn = 1;
    p->last = now;
}

void progress_end(cli_progress *p)
{
    if (p->drawn) {
        fputs("\r\033[K", stderr);
        fflush(stderr);
    }
    p->drawn = 0;
}

/* A volume load is one job at a time on one thread: one bar serves it. */
static struct {
    cli_progress bar;
    const cli_options *o;
} load_bar;

static void load_progress(void *user, const char *what, double done)
{
    (void)user;
    if (done <= 0 && !load_bar.bar.drawn) {
        const char *base = strrchr(what, '/');
        char label[96];
        snprintf(label, sizeof label, "rtrt %s: loading %s", load_bar.o->command_name, base ? base + 1 : what);
        progress_start(&load_bar.bar, load_bar.o, label);
    } else if (done >= 1) {
        progress_end(&load_bar.bar);
    } else {
        progress_update(&load_bar.bar, done, NULL);
    }
}

void progress_for_loads(const cli_options *o, rtrt_context_desc *desc)
{
    if (!progress_allowed(o)) return;
    load_bar.o = o;
    desc->progress = load_progress;
    desc->progress_user = NULL;
}
