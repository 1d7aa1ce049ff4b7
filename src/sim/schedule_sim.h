/* schedule_sim.h — replays measured per-tile costs through a schedule on P
 * virtual processors: the same job list the engine builds (jobq_build), one
 * shared counter that serves one claim at a time, and a barrier per frame.
 * This is how rtrt predicts scaling past the cores it can measure. */
#ifndef RTRT_SCHEDULE_SIM_H
#define RTRT_SCHEDULE_SIM_H

#include <stdint.h>

#include "rtrt.h"

typedef struct sim_params {
    double claim_ns;          /* a processor's cost of one fetch-and-add */
    double serial_ns;         /* the counter's cache line serves one claim per this */
    double barrier_per_proc_ns; /* barrier cost = this x P (one atomic arrival each) */
} sim_params;

typedef struct sim_result {
    double makespan_ns;   /* predicted frame time: last processor out of the barrier */
    double work_ns;       /* sum of tile costs */
    double overhead_ns;   /* claims + barrier on the critical path's processor */
    double idle_ns;       /* summed waiting of all processors at the barrier */
    uint32_t jobs;
} sim_result;

/* 0 on success; -1 on a bad schedule, a cost that is not finite and
 * non-negative (tile or parameter), or no memory. */
int sim_run(const double *tile_ns, uint32_t tiles, int procs, rtrt_schedule s, const sim_params *p, sim_result *out);

#endif
