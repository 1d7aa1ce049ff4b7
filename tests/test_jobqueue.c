/* test_jobqueue.c — every schedule covers every tile exactly once; linear
 * job sizes never increase; concurrent claims hand out each job once. */
#include <math.h>
#include <stdatomic.h>

#include "../src/par/jobqueue.h"
#include "../src/par/pool.h"
#include "check.h"

static const int sizes[][2] = {{1, 1}, {31, 3}, {32, 4}, {33, 5}, {512, 512}, {1024, 768}, {1920, 1080}, {4000, 3}, {100, 400}};
static const int workers[] = {1, 2, 7, 64};

static uint32_t tiles_of(const int *wh) { return (uint32_t)((wh[0] + 31) / 32) * (uint32_t)((wh[1] + 3) / 4); }

/* Each tile claimed once by the job list itself. */
static void check_cover(const jobq *q, uint32_t tiles, const char *what)
{
    unsigned char *seen = calloc(tiles, 1);
    uint32_t total = 0;
    int ok = 1;
    for (uint32_t j = 0; j < q->job_count; j++) {
        const jobq_job *jb = &q->jobs[j];
        ok &= jb->count >= 1;
        for (uint32_t k = 0; k < jb->count; k++) {
            uint32_t t = jb->first + k * jb->stride;
            if (t >= tiles || seen[t]) ok = 0;
            else seen[t] = 1;
            total++;
        }
    }
    CHECK(ok && total == tiles, "%s: %u tiles, %u covered, jobs valid %d", what, tiles, total, ok);
    free(seen);
}

static void test_linear(void)
{
    const int rounds[] = {0, 1, 3, 16};
    for (size_t s = 0; s < sizeof sizes / sizeof sizes[0]; s++)
        for (size_t w = 0; w < 4; w++)
            for (size_t g = 0; g < 4; g++) {
                jobq q;
                jobq_init(&q);
                uint32_t n = tiles_of(sizes[s]);
                int rc = jobq_build(&q, n, workers[w], (rtrt_schedule){RTRT_SCHEDULE_LINEAR, rounds[g]});
                CHECK(rc == 0, "build");
                char what[64];
                snprintf(what, sizeof what, "linear %dx%d P=%d g=%d", sizes[s][0], sizes[s][1], workers[w], rounds[g]);
                check_cover(&q, n, what);
                int mono = 1, contiguous = 1;
                for (uint32_t j = 1; j < q.job_count; j++) {
                    mono &= q.jobs[j].count <= q.jobs[j - 1].count;
                    contiguous &= q.jobs[j].first == q.jobs[j - 1].first + q.jobs[j - 1].count;
                }
                CHECK(mono, "%s: job sizes increase", what);
                CHECK(contiguous && q.jobs[0].first == 0, "%s: jobs are not one ordered run", what);
                /* first size from the formula, last job one tile */
                int G = rounds[g] ? rounds[g] : JOBQ_DEFAULT_ROUNDS;
                double s0 = 2.0 * n / ((double)workers[w] * G) - 1.0;
                uint32_t expect = s0 < 1.0 ? 1u : (uint32_t)floor(s0 + 1e-9);
                if (expect > n) expect = n;
                CHECK(q.jobs[0].count == expect, "%s: first job %u tiles, expected %u", what, q.jobs[0].count, expect);
                CHECK(q.jobs[q.job_count - 1].count == 1 || (G == 1 && q.job_count <= (uint32_t)workers[w]),
                      "%s: last job has %u tiles", what, q.jobs[q.job_count - 1].count);
                jobq_free(&q);
            }
}

static void test_fixed(void)
{
    const int ks[] = {1, 3, 8, 1000};
    for (size_t s = 0; s < sizeof sizes / sizeof sizes[0]; s++)
        for (size_t k = 0; k < 4; k++) {
            jobq q;
            jobq_init(&q);
            uint32_t n = tiles_of(sizes[s]);
            CHECK(jobq_build(&q, n, 2, (rtrt_schedule){RTRT_SCHEDULE_FIXED, ks[k]}) == 0, "build");
            check_cover(&q, n, "fixed");
            for (uint32_t j = 0; j + 1 < q.job_count; j++)
                CHECK(q.jobs[j].count == (uint32_t)ks[k], "fixed:%d job %u has %u tiles", ks[k], j, q.jobs[j].count);
            CHECK(q.job_count == (n + (uint32_t)ks[k] - 1) / (uint32_t)ks[k], "fixed job count");
            jobq_free(&q);
        }
    jobq q;
    jobq_init(&q);
    CHECK(jobq_build(&q, 10, 2, (rtrt_schedule){RTRT_SCHEDULE_FIXED, 0}) != 0, "fixed:0 must be refused");
    jobq_free(&q);
}

static void test_static(void)
{
    for (size_t s = 0; s < sizeof sizes / sizeof sizes[0]; s++)
        for (size_t w = 0; w < 4; w++) {
            jobq q;
            jobq_init(&q);
            uint32_t n = tiles_of(sizes[s]);
            CHECK(jobq_build(&q, n, workers[w], (rtrt_schedule){RTRT_SCHEDULE_STATIC, 0}) == 0, "build");
            check_cover(&q, n, "static");
            CHECK(q.job_count == (n < (uint32_t)workers[w] ? n : (uint32_t)workers[w]), "one job per worker");
            for (uint32_t j = 0; j < q.job_count; j++)
                CHECK(q.jobs[j].first == j && q.jobs[j].stride == (uint32_t)workers[w], "round-robin deal");
            jobq_free(&q);
        }
}

static void test_parse(void)
{
    rtrt_schedule s;
    CHECK(rtrt_schedule_parse("linear", &s) == 0 && s.kind == RTRT_SCHEDULE_LINEAR, "linear");
    CHECK(rtrt_schedule_parse("linear:5", &s) == 0 && s.param == 5, "linear:5");
    CHECK(rtrt_schedule_parse("fixed:7", &s) == 0 && s.kind == RTRT_SCHEDULE_FIXED && s.param == 7, "fixed:7");
    CHECK(rtrt_schedule_parse("static", &s) == 0 && s.kind == RTRT_SCHEDULE_STATIC, "static");
    const char *bad[] = {"", "fixed", "fixed:", "fixed:0", "fixed:-3", "fixed:2x", "dynamic", "linear:0", "static:2"};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++)
        CHECK(rtrt_schedule_parse(bad[i], &s) != 0, "'%s' must be refused", bad[i]);
}

/* ---- concurrent claims through the real pool ---- */

typedef struct claim_task {
    jobq q;
    atomic_uint *hits;
} claim_task;

static void claim_worker(void *arg, int worker)
{
    claim_task *t = arg;
    uint32_t claimed = 0;
    for (int j; (j = jobq_claim(&t->q, worker, &claimed)) >= 0;) {
        const jobq_job *jb = &t->q.jobs[j];
        for (uint32_t k = 0; k < jb->count; k++)
            atomic_fetch_add_explicit(&t->hits[jb->first + k * jb->stride], 1, memory_order_relaxed);
    }
}

static void test_claims(void)
{
    const rtrt_schedule scheds[] = {{RTRT_SCHEDULE_LINEAR, 0}, {RTRT_SCHEDULE_FIXED, 3}, {RTRT_SCHEDULE_STATIC, 0}};
    for (size_t w = 0; w < 4; w++) {
        pool *p = pool_create(workers[w], 0);
        CHECK(p != NULL, "pool");
        if (!p) continue;
        uint32_t n = tiles_of((int[]){512, 256});
        claim_task t;
        jobq_init(&t.q);
        t.hits = calloc(n, sizeof *t.hits);
        int frames = workers[w] > 8 ? 10 : 40;
        for (size_t s = 0; s < 3; s++) {
            CHECK(jobq_build(&t.q, n, workers[w], scheds[s]) == 0, "build");
            for (int f = 0; f < frames; f++) {
                for (uint32_t i = 0; i < n; i++) atomic_store_explicit(&t.hits[i], 0, memory_order_relaxed);
                jobq_reset(&t.q);
                pool_run(p, claim_worker, &t);
                uint32_t bad = 0;
                for (uint32_t i = 0; i < n; i++) bad += atomic_load_explicit(&t.hits[i], memory_order_relaxed) != 1;
                CHECK(bad == 0, "P=%d schedule %zu frame %d: %u tiles not rendered exactly once", workers[w], s, f, bad);
            }
        }
        free(t.hits);
        jobq_free(&t.q);
        pool_destroy(p);
    }
}

TEST_MAIN({"linear", test_linear}, {"fixed", test_fixed}, {"static", test_static}, {"parse", test_parse},
          {"claims", test_claims})
