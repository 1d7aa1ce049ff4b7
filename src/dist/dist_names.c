/* dist_names.c — the names of the distributed queue and barrier kinds,
 * from their X-macro lists: built with or without MPI, so the options
 * parse the same everywhere. */
#include <string.h>

#include "rtrt.h"

static const char *const queue_names[] = {
    "two-level",
#define RTRT_DIST_QUEUE_NAME_(name, text) text,
    RTRT_DIST_QUEUE_LIST(RTRT_DIST_QUEUE_NAME_)
#undef RTRT_DIST_QUEUE_NAME_
};
static const char *const barrier_names[] = {
    "mpi",
#define RTRT_DIST_BARRIER_NAME_(name, text) text,
    RTRT_DIST_BARRIER_LIST(RTRT_DIST_BARRIER_NAME_)
#undef RTRT_DIST_BARRIER_NAME_
};

int rtrt_dist_queue_parse(const char *text, rtrt_dist_queue *out)
{
    for (int i = 1; i < (int)(sizeof queue_names / sizeof *queue_names); i++)
        if (strcmp(text, queue_names[i]) == 0) {
            *out = (rtrt_dist_queue)i;
            return 0;
        }
    return -1;
}

/* index 0 (default) names what the default is */
const char *rtrt_dist_queue_name(rtrt_dist_queue q)
{
    return (unsigned)q < sizeof queue_names / sizeof *queue_names ? queue_names[q] : "?";
}

int rtrt_dist_barrier_parse(const char *text, rtrt_dist_barrier *out)
{
    for (int i = 1; i < (int)(sizeof barrier_names / sizeof *barrier_names); i++)
        if (strcmp(text, barrier_names[i]) == 0) {
            *out = (rtrt_dist_barrier)i;
            return 0;
        }
    return -1;
}

const char *rtrt_dist_barrier_name(rtrt_dist_barrier b)
{
    return (unsigned)b < sizeof barrier_names / sizeof *barrier_names ? barrier_names[b] : "?";
}
