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

/* ---- the same replay over MPI ranks (rtrt_dist_simulate) ----
 * P = ranks x threads processors, the job list of P workers. A claim goes
 * first to the processor's rank, under the rank's one mutex (the driver's
 * MPI_THREAD_SERIALIZED lock): a job of the rank's batch costs a local
 * claim; an empty batch costs one remote fetch-and-op (net->claim_ns), and
 * rank 0's counter serves one such claim per serial_ns. A rank above 0
 * then puts the job's tiles (512 bytes each) at net->bytes_per_ns, also
 * under the mutex. The frame ends with each rank's flush (a round trip),
 * its pool barrier, and a barrier across ranks of ceil(log2 ranks) round
 * trips (a dissemination barrier). */
rtrt_status rtrt_dist_simulate(const double *tile_ns, uint32_t tiles, int ranks, int threads, rtrt_schedule s,
                               const rtrt_sim_costs *p, const rtrt_net_costs *net, rtrt_sim_result *out)
{
    if (ranks < 1 || threads < 1 || !(isfinite(net->claim_ns) && net->claim_ns >= 0) ||
        !(isfinite(net->bytes_per_ns) && net->bytes_per_ns > 0) || net->batch < 0)
        return RTRT_ERR_INVALID_ARGUMENT;
    if (ranks > (1 << 20) / threads) return RTRT_ERR_INVALID_ARGUMENT;
    int procs = ranks * threads;
    /* the costs and tiles are checked there; its result is the 1-rank figure's work */
    rtrt_status st = rtrt_schedule_simulate(tile_ns, tiles, 1, s, p, out);
    if (st) return st;
    jobq q;
    jobq_init(&q);
    if (jobq_build(&q, tiles, procs, s)) {
        jobq_free(&q);
        return RTRT_ERR_OUT_OF_MEMORY;
    }
    uint32_t batch = net->batch ? (uint32_t)net->batch : (uint32_t)threads;
    double *finish = calloc((size_t)procs, sizeof *finish), *overhead = calloc((size_t)procs, sizeof *overhead);
    double *lock_free = calloc((size_t)ranks, sizeof *lock_free);
    uint32_t *next = calloc((size_t)ranks, sizeof *next), *end = calloc((size_t)ranks, sizeof *end);
    char *exhausted = calloc((size_t)ranks, 1);
    /* a rank above 0 puts a job's tiles when the job ends: a second event
     * for that processor, so the mutex is held then, not reserved ahead */
    double *put_ns = calloc((size_t)procs, sizeof *put_ns);
    proc_heap h = {calloc((size_t)procs, sizeof(double)), calloc((size_t)procs, sizeof(int)), procs};
    int ok = finish && overhead && lock_free && next && end && exhausted && put_ns && h.t && h.idx;
    const double tile_bytes = 512.0;
    if (ok && s.kind == RTRT_SCHEDULE_STATIC) {
        for (uint32_t j = 0; j < q.job_count; j++) {
            const jobq_job *jb = &q.jobs[j];
            for (uint32_t k = 0; k < jb->count; k++) finish[j] += tile_ns[jb->first + k * jb->stride];
            if ((int)j / threads > 0) {
                overhead[j] += jb->count * tile_bytes / net->bytes_per_ns;
                finish[j] += jb->count * tile_bytes / net->bytes_per_ns;
            }
        }
    } else if (ok) {
        for (int i = 0; i < procs; i++) h.idx[i] = i;
        double counter_free = 0;
        uint32_t counter = 0;
        for (int done = 0; done < procs;) {
            int who = h.idx[0], r = who / threads;
            double asked = h.t[0], t = asked > lock_free[r] ? asked : lock_free[r];
            if (put_ns[who] > 0) {
                t += put_ns[who]; /* then the next claim, the mutex still held */
                put_ns[who] = 0;
            }
            int job = -1;
            if (next[r] < end[r]) {
                job = (int)next[r]++;
                t += p->claim_ns;
            } else if (exhausted[r]) {
                t += p->claim_ns;
            } else {
                double start = t > counter_free ? t : counter_free;
                counter_free = start + p->serial_ns;
                t = start + net->claim_ns;
                uint32_t first = counter;
                counter += batch;
                if (first >= q.job_count) {
                    exhausted[r] = 1;
                } else {
                    job = (int)first;
                    next[r] = first + 1;
                    end[r] = first + batch < q.job_count ? first + batch : q.job_count;
                }
            }
            lock_free[r] = t;
            overhead[who] += t - asked;
            if (job >= 0) {
                const jobq_job *jb = &q.jobs[job];
                double work = 0;
                for (uint32_t k = 0; k < jb->count; k++) work += tile_ns[jb->first + k];
                if (r > 0) put_ns[who] = jb->count * tile_bytes / net->bytes_per_ns;
                h.t[0] = t + work;
            } else {
                finish[who] = t;
                h.t[0] = INFINITY;
                done++;
            }
            heap_down(&h, 0);
        }
    }
    if (!ok) {
        st = RTRT_ERR_OUT_OF_MEMORY;
    } else {
        int rounds = 0;
        while ((1 << rounds) < ranks) rounds++;
        double last = 0, idle = 0;
        int crit = 0;
        for (int i = 0; i < procs; i++) {
            /* a rank's threads meet at its pool barrier, then it flushes its puts */
            double fin = finish[i] + (i / threads > 0 ? net->claim_ns : 0);
            if (fin > last) {
                last = fin;
                crit = i;
            }
        }
        for (int i = 0; i < procs; i++) idle += last - finish[i];
        double barrier = p->barrier_per_proc_ns * threads + rounds * net->claim_ns;
        out->makespan_ns = last + barrier;
        out->overhead_ns = overhead[crit] + barrier;
        out->idle_ns = idle;
        out->jobs = q.job_count;
    }
    free(finish);
    free(overhead);
    free(lock_free);
    free(next);
    free(end);
    free(exhausted);
    free(put_ns);
    free(h.t);
    free(h.idx);
    jobq_free(&q);
    return st;
}
