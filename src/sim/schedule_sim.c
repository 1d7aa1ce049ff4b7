/* schedule_sim.c — rtrt_schedule_simulate: discrete-event replay of one
 * frame's job queue. The job list is the engine's own (jobq_build), so the
 * model replays exactly what the renderer would claim. */
#include <math.h>
#include <stdlib.h>

#include "../par/jobqueue.h"
#include "rtrt.h"

/* A min-heap of processors keyed by the time they next ask for work
 * (ties: lower index first, as a deterministic stand-in for the race). */
typedef struct proc_heap {
    double *t;
    int *idx;
    int n;
} proc_heap;

static int heap_less(const proc_heap *h, int a, int b)
{
    return h->t[a] < h->t[b] || (h->t[a] == h->t[b] && h->idx[a] < h->idx[b]);
}

static void heap_swap(proc_heap *h, int a, int b)
{
    double t = h->t[a];
    h->t[a] = h->t[b];
    h->t[b] = t;
    int i = h->idx[a];
    h->idx[a] = h->idx[b];
    h->idx[b] = i;
}

static void heap_down(proc_heap *h, int i)
{
    for (;;) {
        int l = 2 * i + 1, r = l + 1, m = i;
        if (l < h->n && heap_less(h, l, m)) m = l;
        if (r < h->n && heap_less(h, r, m)) m = r;
        if (m == i) return;
        heap_swap(h, i, m);
        i = m;
    }
}

rtrt_status rtrt_schedule_simulate(const double *tile_ns, uint32_t tiles, int procs, rtrt_schedule s,
                                   const rtrt_sim_costs *p, rtrt_sim_result *out)
{
    /* a cost that is not a measured time (inf, NaN, negative) would make
     * every figure derived from it meaningless: refused, not replayed */
    if (!(isfinite(p->claim_ns) && p->claim_ns >= 0 && isfinite(p->serial_ns) && p->serial_ns >= 0 &&
          isfinite(p->barrier_per_proc_ns) && p->barrier_per_proc_ns >= 0))
        return RTRT_ERR_INVALID_ARGUMENT;
    for (uint32_t i = 0; i < tiles; i++)
        if (!(isfinite(tile_ns[i]) && tile_ns[i] >= 0)) return RTRT_ERR_INVALID_ARGUMENT;
    jobq q;
    jobq_init(&q);
    if (procs < 1 || jobq_build(&q, tiles, procs, s)) {
        /* jobq_build fails on a bad schedule or on memory; a good schedule
         * that parses cannot fail for the first reason */
        jobq_free(&q);
        int bad = procs < 1 || (unsigned)s.kind > RTRT_SCHEDULE_STATIC || (s.kind == RTRT_SCHEDULE_FIXED && s.param < 1);
        return bad ? RTRT_ERR_INVALID_ARGUMENT : RTRT_ERR_OUT_OF_MEMORY;
    }
    double *finish = calloc((size_t)procs, sizeof *finish);
    double *overhead = calloc((size_t)procs, sizeof *overhead);
    proc_heap h = {calloc((size_t)procs, sizeof(double)), calloc((size_t)procs, sizeof(int)), procs};
    if (!finish || !overhead || !h.t || !h.idx) {
        free(finish);
        free(overhead);
        free(h.t);
        free(h.idx);
        jobq_free(&q);
        return RTRT_ERR_OUT_OF_MEMORY;
    }
    double work = 0;
    for (uint32_t i = 0; i < tiles; i++) work += tile_ns[i];
    if (s.kind == RTRT_SCHEDULE_STATIC) {
        /* each processor walks its own tiles: no counter at all */
        for (uint32_t j = 0; j < q.job_count; j++) {
            const jobq_job *jb = &q.jobs[j];
            for (uint32_t k = 0; k < jb->count; k++) finish[j] += tile_ns[jb->first + k * jb->stride];
        }
    } else {
        for (int i = 0; i < procs; i++) h.idx[i] = i;
        double counter_free = 0;
        /* every claim, the failing last one of each processor included */
        for (uint32_t j = 0; j < q.job_count + (uint32_t)procs; j++) {
            int who = h.idx[0];
            double start = h.t[0] > counter_free ? h.t[0] : counter_free;
            counter_free = start + p->serial_ns;
            double t = start + p->claim_ns;
            overhead[who] += t - h.t[0];
            if (j < q.job_count) {
                const jobq_job *jb = &q.jobs[j];
                for (uint32_t k = 0; k < jb->count; k++) t += tile_ns[jb->first + k];
                h.t[0] = t;
            } else {
                finish[who] = t;
                h.t[0] = INFINITY; /* done: never chosen again */
            }
            heap_down(&h, 0);
        }
    }
    double last = 0;
    int crit = 0;
    for (int i = 0; i < procs; i++)
        if (finish[i] > last) {
            last = finish[i];
            crit = i;
        }
    double barrier = p->barrier_per_proc_ns * procs;
    double idle = 0;
    for (int i = 0; i < procs; i++) idle += last - finish[i];
    out->makespan_ns = last + barrier;
    out->work_ns = work;
    out->overhead_ns = overhead[crit] + barrier;
    out->idle_ns = idle;
    out->jobs = q.job_count;
    free(finish);
    free(overhead);
    free(h.t);
    free(h.idx);
    jobq_free(&q);
    return RTRT_OK;
}
