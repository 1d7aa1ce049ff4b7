/* progress.h — the one progress bar of the rtrt commands: on stderr, only
 * when stderr is a terminal (never with --json or --quiet, never into a pipe
 * or a file), shown once a job has run for a second, with the fraction done
 * and an ETA, and erased when the job ends (the line is left empty). */
#ifndef RTRT_APP_PROGRESS_H
#define RTRT_APP_PROGRESS_H

#include <stdint.h>

#include "options.h"

typedef struct cli_progress {
    int on;            /* stderr is a terminal and the command line allows a bar */
    int drawn;         /* a bar is on the line now */
    uint64_t t0, last; /* start, last draw (rtrt_now_ns) */
    uint64_t delay;    /* nothing is drawn before this long (1 s; RTRT_PROGRESS_DELAY_MS) */
    char label[96];    /* "rtrt render" / "rtrt render: loading brain.raw" */
} cli_progress;

/* Whether this command line may draw a bar at all (stderr a terminal, no
 * --json, no --quiet). */
int progress_allowed(const cli_options *o);
/* Starts a job's bar (nothing is drawn before a second has passed). */
void progress_start(cli_progress *p, const cli_options *o, const char *label);
/* done in [0, 1]; detail (may be NULL) follows the percentage: "frame 3/10". */
void progress_update(cli_progress *p, double done, const char *detail);
/* Erases the bar's line, if one was drawn. */
void progress_end(cli_progress *p);
/* Fills desc's progress callback so the library's volume loads draw a bar
 * (when progress_allowed); leaves desc alone otherwise. */
void progress_for_loads(const cli_options *o, rtrt_context_desc *desc);

#endif
