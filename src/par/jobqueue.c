/* jobqueue.c — building the frame's job array for each schedule. */
#include "jobqueue.h"

#include "../core/memory.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

void jobq_init(jobq *q)
{
    memset(q, 0, sizeof *q);
    atomic_init(&q->next, 0);
}

void jobq_free(jobq *q)
{
    mem_free(q->jobs);
    q->jobs = NULL;
    q->job_count = q->capacity = 0;
}

static int jobq_push(jobq *q, uint32_t first, uint32_t count, uint32_t stride)
{
    if (q->job_count == q->capacity) {
        uint32_t cap = q->capacity ? q->capacity * 2 : 256;
        jobq_job *j = mem_realloc(q->jobs, (size_t)cap * sizeof *j);
        if (!j) return -1;
        q->jobs = j;
        q->capacity = cap;
    }
    q->jobs[q->job_count++] = (jobq_job){first, count, stride};
    return 0;
}

/* Linear decrease: `rounds` rounds of P jobs whose size falls linearly from
 * s0 to one tile, s0 chosen so the rounds cover the frame:
 *   P * rounds * (s0 + 1) / 2 = N.
 * Sizes are rounded down and the leftovers become one-tile jobs at the end,
 * so sizes never increase and the last job is a single tile. */
static int jobq_build_linear(jobq *q, uint32_t tiles, int workers, int rounds)
{
    if (rounds <= 0) rounds = JOBQ_DEFAULT_ROUNDS;
    double s0 = 2.0 * tiles / ((double)workers * rounds) - 1.0;
    if (s0 < 1.0) s0 = 1.0;
    uint32_t next = 0;
    for (int r = 0; r < rounds && next < tiles; r++) {
        double size = rounds == 1 ? s0 : s0 - r * (s0 - 1.0) / (rounds - 1);
        /* rounding down undershoots, so the frame ends in one-tile jobs */
        uint32_t n = (uint32_t)floor(size + 1e-9);
        if (n < 1) n = 1;
        for (int p = 0; p < workers && next < tiles; p++) {
            uint32_t take = n < tiles - next ? n : tiles - next;
            if (jobq_push(q, next, take, 1)) return -1;
            next += take;
        }
    }
    for (; next < tiles; next++)
        if (jobq_push(q, next, 1, 1)) return -1;
    return 0;
}

int jobq_build(jobq *q, uint32_t tiles, int workers, rtrt_schedule schedule)
{
    q->job_count = 0;
    q->tile_count = tiles;
    q->kind = schedule.kind;
    jobq_reset(q);
    if (workers < 1) return -1;
    switch (schedule.kind) {
    case RTRT_SCHEDULE_LINEAR:
        return jobq_build_linear(q, tiles, workers, schedule.param);
    case RTRT_SCHEDULE_FIXED: {
        if (schedule.param < 1) return -1;
        uint32_t k = (uint32_t)schedule.param;
        for (uint32_t t = 0; t < tiles; t += k)
            if (jobq_push(q, t, k < tiles - t ? k : tiles - t, 1)) return -1;
        return 0;
    }
    case RTRT_SCHEDULE_STATIC:
        for (uint32_t w = 0; w < (uint32_t)workers && w < tiles; w++)
            if (jobq_push(q, w, (tiles - w + (uint32_t)workers - 1) / (uint32_t)workers,
                          (uint32_t)workers))
                return -1;
        return 0;
    }
    return -1;
}

static int parse_positive(const char *s, int *out)
{
    char *end;
    long v = strtol(s, &end, 10);
    if (end == s || *end || v < 1 || v > 1000000) return -1;
    *out = (int)v;
    return 0;
}

rtrt_status rtrt_schedule_parse(const char *text, rtrt_schedule *out)
{
    rtrt_schedule s = {RTRT_SCHEDULE_LINEAR, 0};
    if (strcmp(text, "linear") == 0) {
    } else if (strncmp(text, "linear:", 7) == 0) {
        if (parse_positive(text + 7, &s.param)) return RTRT_ERR_INVALID_ARGUMENT;
    } else if (strncmp(text, "fixed:", 6) == 0) {
        s.kind = RTRT_SCHEDULE_FIXED;
        if (parse_positive(text + 6, &s.param)) return RTRT_ERR_INVALID_ARGUMENT;
    } else if (strcmp(text, "static") == 0) {
        s.kind = RTRT_SCHEDULE_STATIC;
    } else {
        return RTRT_ERR_INVALID_ARGUMENT;
    }
    *out = s;
    return RTRT_OK;
}

const char *rtrt_schedule_name(rtrt_schedule s, char *buf, size_t size)
{
    switch (s.kind) {
    case RTRT_SCHEDULE_LINEAR:
        snprintf(buf, size, "linear:%d", s.param > 0 ? s.param : JOBQ_DEFAULT_ROUNDS);
        break;
    case RTRT_SCHEDULE_FIXED: snprintf(buf, size, "fixed:%d", s.param); break;
    case RTRT_SCHEDULE_STATIC: snprintf(buf, size, "static"); break;
    default: snprintf(buf, size, "?"); break;
    }
    return buf;
}
