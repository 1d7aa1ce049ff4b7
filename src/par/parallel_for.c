/* parallel_for.c — a build-time parallel loop over the frame job queue. */
#include "parallel_for.h"

#include "jobqueue.h"
#include "pool.h"

typedef struct parallel_task {
    jobq queue;
    parallel_item_fn fn;
    void *arg;
} parallel_task;

static void parallel_worker(void *arg, int worker)
{
    parallel_task *t = arg;
    uint32_t claimed = 0;
    for (int j; (j = jobq_claim(&t->queue, worker, &claimed)) >= 0;) {
        const jobq_job *job = &t->queue.jobs[j];
        for (uint32_t k = 0; k < job->count; k++) t->fn(t->arg, job->first + k * job->stride, worker);
    }
}

int parallel_for(struct pool *p, uint32_t count, parallel_item_fn fn, void *arg)
{
    if (count == 0) return 0;
    if (!p || p->threads == 1 || count == 1) {
        for (uint32_t i = 0; i < count; i++) fn(arg, i, 0);
        return 0;
    }
    parallel_task t;
    jobq_init(&t.queue);
    if (jobq_build(&t.queue, count, p->threads, (rtrt_schedule){RTRT_SCHEDULE_FIXED, 1})) {
        jobq_free(&t.queue);
        return -1;
    }
    t.fn = fn;
    t.arg = arg;
    pool_run(p, parallel_worker, &t);
    jobq_free(&t.queue);
    return 0;
}
