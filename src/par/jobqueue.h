/* jobqueue.h — the per-frame job queue of the seed: a fixed array of jobs
 * (runs of whole tiles) claimed by one atomic fetch-and-add. */
#ifndef RTRT_JOBQUEUE_H
#define RTRT_JOBQUEUE_H

#include <stdatomic.h>
#include <stdint.h>

#include "rtrt.h"

/* Tiles first, first+stride, ..., count of them. stride is 1 except for the
 * static schedule, which deals tiles round-robin. */
typedef struct jobq_job {
    uint32_t first, count, stride;
} jobq_job;

typedef struct jobq {
    jobq_job *jobs;
    uint32_t job_count, capacity;
    uint32_t tile_count;
    rtrt_schedule_kind kind;
    _Alignas(64) atomic_uint next; /* the one shared counter, on its own line */
    char pad_[64 - sizeof(atomic_uint)];
} jobq;

/* Default rounds of the linear schedule (chosen with `rtrt simulate`). */
#define JOBQ_DEFAULT_ROUNDS 32

void jobq_init(jobq *q);
void jobq_free(jobq *q);
/* Fills q with the jobs of one frame; 0 on success, -1 on bad schedule or no memory. */
int jobq_build(jobq *q, uint32_t tiles, int workers, rtrt_schedule schedule);
/* Makes the job array claimable again (between frames, workers idle). */
static inline void jobq_reset(jobq *q) { atomic_store_explicit(&q->next, 0, memory_order_relaxed); }

/* Index of the next job for this worker, or -1 when the frame is done.
 * claimed is the worker's own state for this frame, zero at its start. */
static inline int jobq_claim(jobq *q, int worker, uint32_t *claimed)
{
    if (q->kind == RTRT_SCHEDULE_STATIC) {
        /* one job per worker, its own: no shared counter at all */
        if (*claimed || (uint32_t)worker >= q->job_count) return -1;
        *claimed = 1;
        return worker;
    }
    uint32_t i = atomic_fetch_add_explicit(&q->next, 1, memory_order_relaxed);
    return i < q->job_count ? (int)i : -1;
}


#endif
