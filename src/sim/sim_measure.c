/* sim_measure.c — rtrt_sim_cost_measure: the costs the schedule model
 * charges, measured on this machine, so `rtrt simulate` never runs on a
 * made-up cost. */
#include <math.h>
#include <pthread.h>
#include <stdatomic.h>

#include "../core/clock.h"
#include "rtrt.h"

/* Fetch-and-adds a measurement makes: enough for a stable figure, about
 * 20 ms uncontended. */
#define SIM_MEASURE_OPS 4000000

typedef struct hammer {
    atomic_uint *counter;
    int ops;
} hammer;

static void *hammer_thread(void *arg)
{
    hammer *h = arg;
    for (int i = 0; i < h->ops; i++) atomic_fetch_add_explicit(h->counter, 1, memory_order_relaxed);
    return NULL;
}

/* Two threads fighting over one line: the interval between claims it serves. */
static rtrt_status measure_serial(atomic_uint *counter, double *ns)
{
    hammer h = {counter, SIM_MEASURE_OPS};
    pthread_t a, b;
    uint64_t t0 = clock_now_ns();
    if (pthread_create(&a, NULL, hammer_thread, &h)) return RTRT_ERR_OUT_OF_MEMORY;
    int second = pthread_create(&b, NULL, hammer_thread, &h);
    pthread_join(a, NULL);
    if (second) return RTRT_ERR_OUT_OF_MEMORY;
    pthread_join(b, NULL);
    *ns = (double)(clock_now_ns() - t0) / (2.0 * SIM_MEASURE_OPS);
    return RTRT_OK;
}

rtrt_status rtrt_sim_cost_measure(rtrt_sim_cost which, double *ns)
{
    _Alignas(64) static atomic_uint counter;
    double x = NAN;
    rtrt_status st = RTRT_OK;
    switch (which) {
    case RTRT_SIM_COST_CLAIM: {
        hammer h = {&counter, SIM_MEASURE_OPS};
        uint64_t t0 = clock_now_ns();
        hammer_thread(&h);
        x = (double)(clock_now_ns() - t0) / SIM_MEASURE_OPS;
        break;
    }
    case RTRT_SIM_COST_SERIAL: st = measure_serial(&counter, &x); break;
    case RTRT_SIM_COST_BARRIER: {
        /* the same measurement as `rtrt bench barrier`, 2 threads: half of it per arrival */
        rtrt_barrier_bench_desc d = {RTRT_BARRIER_BENCH_RTRT, 2, 20000};
        rtrt_barrier_bench_result r;
        st = rtrt_barrier_benchmark(&d, &r);
        x = r.median_ns / 2.0;
        break;
    }
    default: return RTRT_ERR_INVALID_ARGUMENT;
    }
    if (st) return st;
    *ns = x;
    return RTRT_OK;
}
