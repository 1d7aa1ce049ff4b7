/* test_sim.c — the schedule simulator on cost sets whose makespan is known
 * exactly: uniform costs, one expensive tile, a cost ramp, claim costs, a
 * saturated counter, the barrier. */
#include <math.h>

#include "rtrt.h"
#include "check.h"

static double run(const double *c, uint32_t n, int p, rtrt_schedule s, rtrt_sim_costs prm)
{
    rtrt_sim_result r;
    if (rtrt_schedule_simulate(c, n, p, s, &prm, &r)) return -1;
    return r.makespan_ns;
}

#define FIXED(k) ((rtrt_schedule){RTRT_SCHEDULE_FIXED, (k)})
#define STATIC ((rtrt_schedule){RTRT_SCHEDULE_STATIC, 0})
#define LINEAR(g) ((rtrt_schedule){RTRT_SCHEDULE_LINEAR, (g)})

static void test_uniform(void)
{
    double c[100];
    for (int i = 0; i < 100; i++) c[i] = 1000;
    rtrt_sim_costs zero = {0, 0, 0};
    CHECK(run(c, 100, 4, FIXED(1), zero) == 25000, "fixed:1");
    CHECK(run(c, 100, 4, FIXED(10), zero) == 30000, "fixed:10: jobs 3,3,2,2 -> 30000, got %g", run(c, 100, 4, FIXED(10), zero));
    CHECK(run(c, 100, 4, STATIC, zero) == 25000, "static");
    /* 5 rounds of 4 jobs: sizes 9,7,5,3,1 cover 100 tiles exactly */
    CHECK(run(c, 100, 4, LINEAR(5), zero) == 25000, "linear:5 got %g", run(c, 100, 4, LINEAR(5), zero));
    CHECK(run(c, 100, 1, LINEAR(5), zero) == 100000, "one processor does all the work");
    rtrt_sim_result r;
    rtrt_schedule_simulate(c, 100, 4, LINEAR(5), &zero, &r);
    CHECK(r.jobs == 20 && r.work_ns == 100000 && r.idle_ns == 0, "jobs %u work %g idle %g", r.jobs, r.work_ns, r.idle_ns);
}

static void test_one_expensive(void)
{
    double c[64];
    for (int i = 0; i < 64; i++) c[i] = 1;
    c[0] = 100;
    rtrt_sim_costs zero = {0, 0, 0};
    CHECK(run(c, 64, 8, FIXED(1), zero) == 100, "fixed:1: the expensive tile alone bounds the frame");
    CHECK(run(c, 64, 8, STATIC, zero) == 107, "static: processor 0 gets tiles 0, 8, ..., 56");
}

static void test_ramp(void)
{
    double c[10];
    for (int i = 0; i < 10; i++) c[i] = 10 - i; /* 10, 9, ..., 1 */
    rtrt_sim_costs zero = {0, 0, 0};
    /* greedy list scheduling, worked by hand in the comment of the test */
    CHECK(run(c, 10, 2, FIXED(1), zero) == 28, "descending ramp fixed:1 got %g", run(c, 10, 2, FIXED(1), zero));
    CHECK(run(c, 10, 2, STATIC, zero) == 30, "static: 10+8+6+4+2");
}

static void test_overheads(void)
{
    double c[100];
    for (int i = 0; i < 100; i++) c[i] = 1000;
    /* 25 claims that get work and one that finds the queue empty, 10 ns each */
    CHECK(run(c, 100, 4, FIXED(1), (rtrt_sim_costs){10, 0, 0}) == 25260, "claim cost");
    CHECK(run(c, 100, 4, FIXED(1), (rtrt_sim_costs){10, 0, 5}) == 25280, "barrier 5 ns x 4");
    CHECK(run(c, 100, 4, STATIC, (rtrt_sim_costs){10, 0, 5}) == 25020, "static pays no claims");
    /* a counter that serves one claim per 100 ns: 8 jobs of 50 ns on 4
     * processors, then 4 failing claims, the last served at 1100 */
    double d[8];
    for (int i = 0; i < 8; i++) d[i] = 50;
    CHECK(run(d, 8, 4, FIXED(1), (rtrt_sim_costs){0, 100, 0}) == 1100, "saturated counter got %g",
          run(d, 8, 4, FIXED(1), (rtrt_sim_costs){0, 100, 0}));
    /* so with an expensive counter, bigger jobs win */
    double e[4096];
    for (int i = 0; i < 4096; i++) e[i] = 100;
    rtrt_sim_costs slow = {0, 200, 0};
    double f1 = run(e, 4096, 64, FIXED(1), slow), lin = run(e, 4096, 64, LINEAR(4), slow);
    CHECK(lin < f1, "linear %g should beat fixed:1 %g when claims are dear", lin, f1);
}

/* costs that are not measured times are refused, never replayed */
static void test_refuses(void)
{
    double c[8];
    for (int i = 0; i < 8; i++) c[i] = 10;
    rtrt_sim_costs zero = {0, 0, 0};
    rtrt_sim_result r = {0};
    CHECK(rtrt_schedule_simulate(c, 8, 2, FIXED(1), &zero, &r) == RTRT_OK && r.makespan_ns == 40, "finite costs replay: %g", r.makespan_ns);
    const double badv[] = {INFINITY, -INFINITY, NAN, -1};
    for (int k = 0; k < 4; k++) {
        c[5] = badv[k];
        r.makespan_ns = -7;
        CHECK(rtrt_schedule_simulate(c, 8, 2, FIXED(1), &zero, &r) == RTRT_ERR_INVALID_ARGUMENT, "tile cost %g accepted", badv[k]);
        CHECK(rtrt_schedule_simulate(c, 8, 2, STATIC, &zero, &r) == RTRT_ERR_INVALID_ARGUMENT, "static: tile cost %g accepted", badv[k]);
        CHECK(r.makespan_ns == -7, "a refused run wrote a result");
    }
    c[5] = 10;
    for (int k = 0; k < 4; k++) {
        rtrt_sim_costs p1 = {badv[k], 0, 0}, p2 = {0, badv[k], 0}, p3 = {0, 0, badv[k]};
        CHECK(rtrt_schedule_simulate(c, 8, 2, FIXED(1), &p1, &r) == RTRT_ERR_INVALID_ARGUMENT, "claim_ns %g accepted", badv[k]);
        CHECK(rtrt_schedule_simulate(c, 8, 2, FIXED(1), &p2, &r) == RTRT_ERR_INVALID_ARGUMENT, "serial_ns %g accepted", badv[k]);
        CHECK(rtrt_schedule_simulate(c, 8, 2, FIXED(1), &p3, &r) == RTRT_ERR_INVALID_ARGUMENT, "barrier_per_proc_ns %g accepted", badv[k]);
    }
    CHECK(rtrt_schedule_simulate(c, 8, 0, FIXED(1), &zero, &r) == RTRT_ERR_INVALID_ARGUMENT, "0 processors accepted");
}

/* The distributed replay (rtrt_dist_simulate): free network = the same P
 * processors; known claim, put and barrier costs add up exactly. */
static void test_dist(void)
{
    double c[100];
    for (int i = 0; i < 100; i++) c[i] = 1000;
    rtrt_sim_costs zero = {0, 0, 0};
    rtrt_sim_result r;
    rtrt_net_costs free_net = {0, 1e9, 1};
    CHECK(rtrt_dist_simulate(c, 100, 2, 2, FIXED(1), &zero, &free_net, &r) == RTRT_OK && fabs(r.makespan_ns - 25000) < 1e-3,
          "2 ranks x 2 threads on a free network: %g", r.makespan_ns);
    CHECK(r.work_ns == 100000, "work %g", r.work_ns);
    /* flat, 2 ranks x 1 thread, claims of 500 ns, puts of 1 ns a tile:
     * 50 jobs each + the failing claim; rank 1 also puts 50 tiles and
     * flushes (500); one barrier round (500) */
    rtrt_net_costs flat = {500, 512, 1};
    CHECK(rtrt_dist_simulate(c, 100, 2, 1, FIXED(1), &zero, &flat, &r) == RTRT_OK && fabs(r.makespan_ns - 76550) < 1e-6,
          "flat: %g, expected 76550", r.makespan_ns);
    /* two-level, batches of 2: 25 remote claims + the failing one a rank */
    rtrt_net_costs two = {500, 512, 2};
    CHECK(rtrt_dist_simulate(c, 100, 2, 1, FIXED(1), &zero, &two, &r) == RTRT_OK && fabs(r.makespan_ns - 64050) < 1e-6,
          "two-level: %g, expected 64050", r.makespan_ns);
    rtrt_net_costs bad_bw = {500, 0, 1}, bad_claim = {NAN, 1, 1};
    CHECK(rtrt_dist_simulate(c, 100, 2, 1, FIXED(1), &zero, &bad_bw, &r) == RTRT_ERR_INVALID_ARGUMENT, "zero bandwidth accepted");
    CHECK(rtrt_dist_simulate(c, 100, 2, 1, FIXED(1), &zero, &bad_claim, &r) == RTRT_ERR_INVALID_ARGUMENT, "NaN claim accepted");
    CHECK(rtrt_dist_simulate(c, 100, 0, 1, FIXED(1), &zero, &flat, &r) == RTRT_ERR_INVALID_ARGUMENT, "0 ranks accepted");
}

TEST_MAIN({"uniform", test_uniform}, {"dist", test_dist}, {"one_expensive", test_one_expensive}, {"ramp", test_ramp},
          {"overheads", test_overheads}, {"refuses", test_refuses})
