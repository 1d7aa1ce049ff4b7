/* cli_dist.c — what the commands do differently under mpirun: one
 * distributed driver beside the renderer, frames through it, and the
 * network figures for bench. With one rank every call here is a
 * pass-through, so the commands read the same either way. */
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "json_out.h"

static rtrt_dist *g_dist;
/* bench: per rank, summed over the timed frames */
static uint64_t *g_sum;
static int g_ranks, g_frames;
enum { S_BUSY, S_CLAIMS, S_CLAIM_NS, S_PUT_BYTES, S_PUTS, S_BARRIER_NS, S_COUNT };

int cli_dist_ranks(void) { return rtrt_dist_size(); }

int cli_dist_begin(const cli_options *o, cli_setup *s, rtrt_renderer *r, int gather_jobs, int accumulation)
{
    if (rtrt_dist_size() < 2) return 0;
    rtrt_dist_desc d = o->dist;
    d.gather_jobs = gather_jobs;
    d.accumulation = accumulation;
    if (rtrt_dist_create(r, &d, &g_dist)) {
        cli_error(o, "%s", rtrt_context_last_error(s->ctx));
        return EXIT_RUNTIME;
    }
    g_ranks = rtrt_dist_size();
    g_sum = calloc((size_t)g_ranks * S_COUNT, sizeof *g_sum);
    return rtrt_dist_agree(g_sum != NULL) ? 0 : EXIT_RUNTIME;
}

void cli_dist_end(void)
{
    rtrt_dist_destroy(g_dist);
    g_dist = NULL;
    free(g_sum);
    g_sum = NULL;
    g_frames = 0;
}

int cli_dist_threads(const cli_setup *s)
{
    if (!g_dist) return rtrt_context_threads(s->ctx);
    rtrt_dist_stats st;
    rtrt_dist_get_stats(g_dist, &st);
    int n = 0;
    for (int k = 0; k < st.ranks && st.threads; k++) n += st.threads[k];
    return n ? n : rtrt_context_threads(s->ctx);
}

rtrt_status cli_render_frame(rtrt_renderer *r, const rtrt_frame_desc *f)
{
    return g_dist ? rtrt_dist_render_frame(g_dist, f) : rtrt_render_frame(r, f);
}

void cli_dist_record_frame(void)
{
    if (!g_dist || rtrt_dist_rank() != 0) return;
    rtrt_dist_stats st;
    rtrt_dist_get_stats(g_dist, &st);
    if (!st.busy_ns) return;
    const uint64_t *col[S_COUNT] = {st.busy_ns, st.claims, st.claim_ns, st.put_bytes, st.puts, st.barrier_ns};
    for (int c = 0; c < S_COUNT; c++)
        for (int k = 0; k < g_ranks; k++) g_sum[(size_t)c * g_ranks + k] += col[c][k];
    g_frames++;
}

/* The rank of global worker w (rank-major), and its thread in that rank. */
int cli_dist_worker_rank(int w, int *thread)
{
    *thread = w;
    if (!g_dist) return 0;
    rtrt_dist_stats st;
    rtrt_dist_get_stats(g_dist, &st);
    for (int k = 0; k < st.ranks; k++) {
        if (*thread < st.threads[k]) return k;
        *thread -= st.threads[k];
    }
    return st.ranks - 1;
}

int cli_dist_rank_threads(int rank)
{
    if (!g_dist) return 0;
    rtrt_dist_stats st;
    rtrt_dist_get_stats(g_dist, &st);
    return rank >= 0 && rank < st.ranks ? st.threads[rank] : 0;
}

int cli_dist_json(cJSON *j)
{
    int ranks = rtrt_dist_size();
    int bad = json_put(j, "ranks", cJSON_CreateNumber(ranks));
    if (!g_dist || !g_frames) return bad;
    rtrt_dist_stats st;
    rtrt_dist_get_stats(g_dist, &st);
    cJSON *d = cJSON_CreateObject(), *rt = cJSON_CreateArray();
    bad |= json_put(j, "dist", d);
    if (bad) {
        cJSON_Delete(rt);
        return -1;
    }
    bad |= json_put(d, "queue", cJSON_CreateString(rtrt_dist_queue_name(st.queue)));
    bad |= json_put(d, "batch", cJSON_CreateNumber(st.batch));
    bad |= json_put(d, "barrier", cJSON_CreateString(rtrt_dist_barrier_name(st.barrier)));
    for (int k = 0; k < ranks; k++) bad |= json_push(rt, cJSON_CreateNumber(st.threads[k]));
    bad |= json_put(d, "rank_threads", rt);
    static const char *const names[S_COUNT] = {"busy_ms_mean", "claims_mean", "claim_ns_mean", "put_bytes_mean",
                                               "puts_mean", "barrier_ms_mean"};
    for (int c = 0; c < S_COUNT; c++) {
        cJSON *a = cJSON_CreateArray();
        for (int k = 0; k < ranks && a; k++) {
            double v = (double)g_sum[(size_t)c * ranks + k] / g_frames;
            if (c == S_CLAIM_NS) {
                /* per claim, not per frame: the latency one claim sees */
                uint64_t n = g_sum[(size_t)S_CLAIMS * ranks + k];
                v = n ? (double)g_sum[(size_t)c * ranks + k] / (double)n : 0.0;
            }
            if (c == S_BUSY || c == S_BARRIER_NS) v /= 1e6;
            bad |= json_push(a, json_fixed(v, c == S_BUSY || c == S_BARRIER_NS ? 4 : 1));
        }
        bad |= json_put(d, names[c], a);
    }
    bad |= json_put(d, "claim_ns_per_rank_is", cJSON_CreateString("mean latency of one remote claim"));
    return bad ? -1 : 0;
}

void cli_dist_text(void)
{
    if (!g_dist || !g_frames) return;
    rtrt_dist_stats st;
    rtrt_dist_get_stats(g_dist, &st);
    printf("  ranks       %d  (queue %s, batch %d, barrier %s)\n", g_ranks, rtrt_dist_queue_name(st.queue), st.batch,
           rtrt_dist_barrier_name(st.barrier));
    for (int k = 0; k < g_ranks; k++) {
        uint64_t claims = g_sum[(size_t)S_CLAIMS * g_ranks + k];
        printf("  rank %-3d    busy %.3f ms, %.1f claims at %.0f ns, %.0f bytes put, barrier %.3f ms (per frame)\n", k,
               g_sum[(size_t)S_BUSY * g_ranks + k] / 1e6 / g_frames, (double)claims / g_frames,
               claims ? (double)g_sum[(size_t)S_CLAIM_NS * g_ranks + k] / (double)claims : 0.0,
               (double)g_sum[(size_t)S_PUT_BYTES * g_ranks + k] / g_frames,
               g_sum[(size_t)S_BARRIER_NS * g_ranks + k] / 1e6 / g_frames);
    }
}
