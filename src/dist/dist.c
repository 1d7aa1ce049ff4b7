/* dist.c — the MPI driver: ranks of one job render one frame together.
 * Built as the module rtrt_mpi.so, opened by dist_lazy.c only in a rank of
 * an mpirun job (dist_module.h: the library's internals come in a table).
 *
 * Every rank holds the same scene and its own renderer of the same size.
 * For a frame each builds the same frame state and the same job list (the
 * seed's, for all ranks' threads together: jobq_build), then its pool's
 * workers claim jobs from one counter in a window on rank 0 by
 * MPI_Fetch_and_op (passive target: the window is locked once, with
 * MPI_Win_lock_all, for its whole life) and render them with the tile
 * kernel. A rank above 0 puts each finished job — its tiles are one
 * contiguous run of 512-byte blocks — into a window over rank 0's frame
 * slot, the buffer rank 0 itself renders into and rtrt_renderer_read_rgba
 * reads (no copy). One barrier across ranks ends the frame, then rank 0
 * gathers the figures.
 *
 * Threads: MPI_THREAD_SERIALIZED, every MPI call under one mutex. The
 * workers make their own claims and puts (a claim is a few hundred ns of
 * shared memory or one network round trip; a job is tens of microseconds
 * at least), which keeps the pool as it is; MPI_THREAD_MULTIPLE would let
 * them overlap but is slow and fragile in Open MPI, and a dedicated
 * communication thread would take a core from the renderer on the small
 * machines this also runs on.
 *
 * Two queues: flat (every claim remote) and two-level (a rank claims a
 * batch of consecutive jobs in one fetch-and-op, its threads take them one
 * by one under the mutex). The jobs shrink towards the frame's end, so a
 * batch of small late jobs is still small work.
 *
 * Counters: two claim counters used in alternate frames (rank 0 resets
 * the one the previous frame used before it enters this frame's barrier,
 * so nobody can still be claiming from it and nobody claims from it before
 * the next barrier), and an arrival counter for the RMA barrier that only
 * grows (frame f ends when it reaches ranks x (f + 1)). */
#include <fcntl.h>
#include <mpi.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "../core/clock.h"
#include "../par/pool.h"
#include "dist_module.h"

/* the library's internals, as librtrt handed them over (dist_module.h) */
static dist_host H;

/* ---- the process: MPI or not, rank, where ranks above 0 write ---- */

static int g_mpi;          /* MPI_Init_thread was called */
static int g_size = 1, g_rank;
static int g_stderr_fd = 2; /* rank 0's, or a copy of the rank's real stderr */
static FILE *g_errlog;      /* ranks above 0: what they wrote on stderr */
static int g_failure_told;  /* an agreed failure has been reported once */
static int g_agreed_failure;
static pthread_mutex_t g_lock = PTHREAD_MUTEX_INITIALIZER; /* every MPI call (SERIALIZED) */

static int mpi_rank(void) { return g_rank; }
static int mpi_size(void) { return g_size; }

static int mpi_init(int *argc, char ***argv)
{
    if (g_mpi || dist_launched_size() <= 1) return g_size; /* one process: exactly as without MPI */
    int provided = 0;
    if (MPI_Init_thread(argc, argv, MPI_THREAD_SERIALIZED, &provided) != MPI_SUCCESS) {
        fprintf(stderr, "rtrt: MPI_Init_thread failed\n");
        exit(3);
    }
    g_mpi = 1;
    MPI_Comm_size(MPI_COMM_WORLD, &g_size);
    MPI_Comm_rank(MPI_COMM_WORLD, &g_rank);
    if (provided < MPI_THREAD_SERIALIZED) {
        if (g_rank == 0) fprintf(stderr, "rtrt: this MPI does not provide MPI_THREAD_SERIALIZED\n");
        MPI_Abort(MPI_COMM_WORLD, 3);
    }
    if (g_rank > 0) {
        /* only rank 0 prints: the others' output would be the same lines
         * again; their stderr is kept for rtrt_dist_agree to pass on */
        fflush(stdout);
        fflush(stderr);
        int devnull = open("/dev/null", O_WRONLY);
        if (devnull >= 0) {
            dup2(devnull, 1);
            close(devnull);
        }
        g_stderr_fd = dup(2);
        g_errlog = tmpfile();
        if (g_errlog) dup2(fileno(g_errlog), 2);
        if (g_stderr_fd < 0) g_stderr_fd = 2;
    }
    return g_size;
}

/* The last non-empty line this rank wrote on stderr. */
static void last_error_line(char *buf, size_t size)
{
    buf[0] = 0;
    if (!g_errlog) return;
    fflush(stderr);
    long end = ftell(g_errlog);
    if (end <= 0) return;
    long from = end > (long)size - 1 ? end - (long)size + 1 : 0;
    if (fseek(g_errlog, from, SEEK_SET)) return;
    size_t n = fread(buf, 1, size - 1, g_errlog);
    buf[n] = 0;
    fseek(g_errlog, 0, SEEK_END);
    while (n && (buf[n - 1] == '\n' || buf[n - 1] == '\r')) buf[--n] = 0;
    char *nl = strrchr(buf, '\n');
    if (nl) memmove(buf, nl + 1, strlen(nl + 1) + 1);
}

static int mpi_agree(int ok)
{
    if (!g_mpi) return ok;
    int mine[2] = {ok ? 1 : 0, ok ? g_size : g_rank}, all[2];
    pthread_mutex_lock(&g_lock);
    MPI_Allreduce(mine, all, 2, MPI_INT, MPI_MIN, MPI_COMM_WORLD); /* all ok, first failed rank */
    int all_ok = all[0] == 1;
    int first = all[1];
    if (!all_ok && first != 0 && !g_failure_told) {
        /* rank 0 did not fail: the first rank that did says why, through it */
        char msg[512] = "";
        if (g_rank == first) {
            last_error_line(msg, sizeof msg);
            MPI_Send(msg, (int)sizeof msg, MPI_CHAR, 0, 7, MPI_COMM_WORLD);
        } else if (g_rank == 0) {
            MPI_Recv(msg, (int)sizeof msg, MPI_CHAR, first, 7, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
            msg[sizeof msg - 1] = 0;
            if (ok) fprintf(stderr, "%s (rank %d)\n", msg[0] ? msg : "rtrt: a rank failed", first);
        }
    }
    pthread_mutex_unlock(&g_lock);
    if (!all_ok) g_failure_told = g_agreed_failure = 1;
    return all_ok;
}

static void mpi_abort(const char *message, int exit_code)
{
    if (message) {
        char line[600];
        int n = snprintf(line, sizeof line, "%s\n", message);
        if (n > 0 && write(g_stderr_fd, line, (size_t)n) < 0) n = 0;
    }
    if (g_mpi) MPI_Abort(MPI_COMM_WORLD, exit_code ? exit_code : 1);
    _exit(exit_code ? exit_code : 1);
}

static void mpi_finalize(int exit_code)
{
    if (!g_mpi) return;
    /* a failure the ranks did not agree on leaves some of them waiting in
     * a collective: only an abort ends those */
    if (exit_code && !g_agreed_failure && g_size > 1) MPI_Abort(MPI_COMM_WORLD, exit_code);
    MPI_Finalize();
    g_mpi = 0;
}

static rtrt_status mpi_broadcast(void *buf, size_t bytes)
{
    if (!g_mpi || g_size < 2) return RTRT_OK;
    /* nonblocking, polled with a sleep that grows to 1 ms: the viewer's
     * ranks wait here while the window is idle, and Open MPI's blocking
     * collectives spin a core the whole time */
    MPI_Request req;
    pthread_mutex_lock(&g_lock);
    int rc = MPI_Ibcast(buf, (int)bytes, MPI_BYTE, 0, MPI_COMM_WORLD, &req);
    pthread_mutex_unlock(&g_lock);
    uint64_t t0 = clock_now_ns();
    for (long sleep_ns = 0; rc == MPI_SUCCESS;) {
        int done = 0;
        pthread_mutex_lock(&g_lock);
        rc = MPI_Test(&req, &done, MPI_STATUS_IGNORE);
        pthread_mutex_unlock(&g_lock);
        if (done) break;
        if (sleep_ns) {
            struct timespec ts = {0, sleep_ns};
            nanosleep(&ts, NULL);
        }
        sleep_ns = sleep_ns ? (sleep_ns < 1000000 ? sleep_ns * 2 : 1000000) : (clock_now_ns() - t0 > 50000 ? 1000 : 0);
    }
    return rc == MPI_SUCCESS ? RTRT_OK : RTRT_ERR_IO;
}

/* ---- the distributed frame ---- */

enum { CTL_CLAIM0 = 0, CTL_CLAIM1 = 1, CTL_ARRIVE = 2, CTL_WORDS = 4 };
/* rank 0's framebuffer buffers besides the slots' RGBA8: bytes a tile */
enum { BUF_ACCUM, BUF_DEPTH, BUF_NORMAL, BUF_COUNT };
static const size_t buf_tile_bytes[BUF_COUNT] = {TILE_PIXELS * 4 * sizeof(float), TILE_PIXELS * sizeof(float),
                                                 TILE_PIXELS * 3 * sizeof(float)};
/* per rank, gathered to rank 0 after each frame: these, then busy[T], wait[T] */
/* rank 0's per-rank figures, a column of `ranks` each */
enum { PR_BUSY, PR_CLAIMS, PR_CLAIM_NS, PR_PUT_BYTES, PR_PUTS, PR_BARRIER_NS, PR_COUNT };
enum { G_BUSY, G_CLAIMS, G_CLAIM_NS, G_PUT_BYTES, G_PUTS, G_BARRIER_NS, G_RAYS, G_BAD, G_JOBS, G_FIXED };

typedef struct dist_worker {
    _Alignas(64) uint64_t busy_ns, rays, start_ns, finish_ns;
    uint32_t claimed; /* static schedule: its one job taken */
    uint32_t jobs;
    int cancelled;
} dist_worker;

struct rtrt_dist {
    rtrt_renderer *r;
    rtrt_context *ctx;
    rtrt_dist_desc desc;
    int threads;     /* this rank's */
    int max_threads; /* over ranks: the stride of the gathered figures */
    int workers;     /* all ranks' threads */
    int offset;      /* this rank's first global worker index */
    int *rank_threads, *rank_offset;
    MPI_Win ctl, fb; /* fb: this frame's of fbw */
    int have_ctl; /* the control window exists (its base is NULL on ranks above 0) */
    uint64_t *ctl_base;
    /* rank 0's two frame slots' RGBA8, each exposed as a window (created
     * the first time a slot is seen, again after a resize): the others put
     * their tiles straight into the renderer's image, with no copy */
    MPI_Win fbw[2];
    uint8_t *fbw_base[2]; /* the slot buffer it exposes (each rank's own, for the key) */
    uint32_t fbw_tiles[2];
    /* rank 0's shared buffers, as windows made when first needed: the
     * accumulation sum (desc.accumulation: frames that accumulate, and
     * linear reads) and the AOVs (a frame that asks for them) */
    MPI_Win bw[BUF_COUNT];
    uint8_t *bw_base[BUF_COUNT];
    uint32_t bw_tiles[BUF_COUNT];
    int put_buf[BUF_COUNT]; /* this frame puts buffer k's tiles */
    int get_accum;          /* this frame adds to earlier samples: a rank above 0 fetches a tile's sum first */
    uint64_t frame; /* frames rendered */
    /* the frame in flight */
    renderer_ext_frame ext;
    tile_target target;
    int parity;
    uint64_t local_next, local_end; /* two-level: the batch this rank holds (under g_lock) */
    int exhausted;
    uint64_t claims, claim_ns, put_bytes, puts;
    dist_worker *ws;
    rtrt_job_record *mine; /* this rank's records, packed */
    uint32_t mine_count, mine_cap;
    /* rank 0: the gathered figures */
    uint64_t *gathered; /* ranks x (G_FIXED + 2 x max_threads) */
    uint64_t *busy, *wait, *per_rank;
    rtrt_job_record *all_jobs;
    uint32_t *job_rank;
    uint32_t all_cap;
    rtrt_dist_stats stats;
};

static void win_free(MPI_Win *w, uint8_t **base, uint32_t *tiles)
{
    if (!*tiles) return;
    MPI_Win_unlock_all(*w);
    MPI_Win_free(w);
    *tiles = 0;
    *base = NULL;
}

/* Collective: a window over rank 0's buffer `buf` of `tiles` tiles of
 * `tile_bytes` each (the others expose nothing), locked for its life. */
static int win_create(MPI_Win *w, uint8_t **base, uint32_t *tiles, void *buf, uint32_t count, size_t tile_bytes)
{
    win_free(w, base, tiles);
    MPI_Aint bytes = g_rank == 0 ? (MPI_Aint)count * (MPI_Aint)tile_bytes : 0;
    if (MPI_Win_create(g_rank == 0 ? buf : NULL, bytes, 1, MPI_INFO_NULL, MPI_COMM_WORLD, w) != MPI_SUCCESS) return -1;
    MPI_Win_lock_all(MPI_MODE_NOCHECK, *w);
    *tiles = count;
    *base = buf;
    return 0;
}

static void win_fb_free(rtrt_dist *d, int k) { win_free(&d->fbw[k], &d->fbw_base[k], &d->fbw_tiles[k]); }
static void win_buf_free(rtrt_dist *d, int k) { win_free(&d->bw[k], &d->bw_base[k], &d->bw_tiles[k]); }

static void mpi_destroy(rtrt_dist *d);

static rtrt_status mpi_create(rtrt_renderer *r, const rtrt_dist_desc *desc, rtrt_dist **out)
{
    *out = NULL;
    rtrt_context *ctx = H.renderer_ext_context(r);
    if (!g_mpi || g_size < 2) return H.ctx_fail(ctx, RTRT_ERR_INVALID_ARGUMENT, "not started by mpirun with 2 or more ranks");
    rtrt_dist *d = H.mem_calloc(1, sizeof *d);
    int ok = d != NULL;
    if (d) {
        d->r = r;
        d->ctx = ctx;
        H.ctx_desc_read(ctx, CTX_DESC_DIST, desc, &d->desc, sizeof d->desc); /* the fields the caller's header has */
        if (!d->desc.queue) d->desc.queue = RTRT_DIST_QUEUE_TWO_LEVEL;
        if (!d->desc.barrier) d->desc.barrier = RTRT_DIST_BARRIER_MPI;
        d->threads = ctx->pool->threads;
        if (d->desc.batch <= 0) d->desc.batch = d->threads;
        d->rank_threads = H.mem_calloc((size_t)g_size, sizeof(int));
        d->rank_offset = H.mem_calloc((size_t)g_size, sizeof(int));
        d->ws = H.mem_alloc_aligned((size_t)d->threads, sizeof(dist_worker), 64);
        ok = d->rank_threads && d->rank_offset && d->ws;
    }
    if (!mpi_agree(ok)) {
        mpi_destroy(d);
        return H.ctx_fail(ctx, RTRT_ERR_OUT_OF_MEMORY, "out of memory (on some rank)");
    }
    pthread_mutex_lock(&g_lock);
    MPI_Allgather(&d->threads, 1, MPI_INT, d->rank_threads, 1, MPI_INT, MPI_COMM_WORLD);
    for (int k = 0; k < g_size; k++) {
        d->rank_offset[k] = d->workers;
        d->workers += d->rank_threads[k];
        if (d->rank_threads[k] > d->max_threads) d->max_threads = d->rank_threads[k];
    }
    d->offset = d->rank_offset[g_rank];
    MPI_Aint ctl_bytes = g_rank == 0 ? CTL_WORDS * (MPI_Aint)sizeof(uint64_t) : 0;
    int bad = MPI_Win_allocate(ctl_bytes, (int)sizeof(uint64_t), MPI_INFO_NULL, MPI_COMM_WORLD, &d->ctl_base, &d->ctl) !=
              MPI_SUCCESS;
    if (!bad && g_rank == 0) memset(d->ctl_base, 0, CTL_WORDS * sizeof(uint64_t));
    MPI_Barrier(MPI_COMM_WORLD); /* the counters are zero before anyone locks them */
    if (!bad) {
        MPI_Win_lock_all(MPI_MODE_NOCHECK, d->ctl);
        d->have_ctl = 1;
    }
    pthread_mutex_unlock(&g_lock);
    if (d->workers > RTRT_MAX_THREADS) bad = 1; /* the renderer's figures hold at most that many */
    if (bad) {
        mpi_destroy(d);
        return H.ctx_fail(ctx, RTRT_ERR_INVALID_ARGUMENT, "cannot set up the MPI windows (or more than %d threads in all)",
                        RTRT_MAX_THREADS);
    }
    if (g_rank == 0) {
        size_t row = G_FIXED + 2 * (size_t)d->max_threads;
        d->gathered = H.mem_calloc((size_t)g_size * row, sizeof(uint64_t));
        d->busy = H.mem_calloc((size_t)d->workers * 2, sizeof(uint64_t));
        d->per_rank = H.mem_calloc((size_t)g_size * PR_COUNT, sizeof(uint64_t));
        if (!d->gathered || !d->busy || !d->per_rank) ok = 0;
        d->wait = d->busy ? d->busy + d->workers : NULL;
    }
    if (!mpi_agree(ok)) {
        mpi_destroy(d);
        return H.ctx_fail(ctx, RTRT_ERR_OUT_OF_MEMORY, "out of memory (on some rank)");
    }
    d->stats = (rtrt_dist_stats){.ranks = g_size, .threads = d->rank_threads, .queue = d->desc.queue,
                                 .barrier = d->desc.barrier};
    *out = d;
    return RTRT_OK;
}

static void mpi_destroy(rtrt_dist *d)
{
    if (!d) return;
    if (d->have_ctl || d->fbw_tiles[0] || d->fbw_tiles[1] || d->bw_tiles[BUF_ACCUM] || d->bw_tiles[BUF_DEPTH] ||
        d->bw_tiles[BUF_NORMAL]) {
        pthread_mutex_lock(&g_lock);
        if (d->have_ctl) {
            MPI_Win_unlock_all(d->ctl);
            MPI_Win_free(&d->ctl);
        }
        win_fb_free(d, 0);
        win_fb_free(d, 1);
        for (int k = 0; k < BUF_COUNT; k++) win_buf_free(d, k);
        pthread_mutex_unlock(&g_lock);
    }
    H.mem_free(d->rank_threads);
    H.mem_free(d->rank_offset);
    H.mem_free_aligned(d->ws);
    H.mem_free(d->mine);
    H.mem_free(d->gathered);
    H.mem_free(d->busy);
    H.mem_free(d->per_rank);
    H.mem_free(d->all_jobs);
    H.mem_free(d->job_rank);
    H.mem_free(d);
}

/* One remote fetch-and-op on rank 0's counter `word`: its old value. */
static uint64_t remote_fetch_add(rtrt_dist *d, int word, uint64_t add)
{
    uint64_t old = 0;
    uint64_t t0 = clock_now_ns();
    MPI_Fetch_and_op(&add, &old, MPI_UINT64_T, 0, word, MPI_SUM, d->ctl);
    MPI_Win_flush(0, d->ctl);
    d->claim_ns += clock_now_ns() - t0;
    d->claims++;
    return old;
}

/* The next job for global worker g, or -1 when the frame has none left. */
static int dist_claim(rtrt_dist *d, dist_worker *w, int g)
{
    const jobq *q = d->ext.queue;
    if (q->kind == RTRT_SCHEDULE_STATIC) {
        /* one job per worker of the whole job: no counter at all */
        if (w->claimed || (uint32_t)g >= q->job_count) return -1;
        w->claimed = 1;
        return g;
    }
    int word = d->parity ? CTL_CLAIM1 : CTL_CLAIM0;
    int job = -1;
    pthread_mutex_lock(&g_lock);
    if (d->desc.queue == RTRT_DIST_QUEUE_FLAT) {
        uint64_t i = remote_fetch_add(d, word, 1);
        job = i < q->job_count ? (int)i : -1;
    } else if (d->local_next < d->local_end) {
        job = (int)d->local_next++;
    } else if (!d->exhausted) {
        uint64_t first = remote_fetch_add(d, word, (uint64_t)d->desc.batch);
        if (first >= q->job_count) {
            d->exhausted = 1;
        } else {
            uint64_t end = first + (uint64_t)d->desc.batch;
            d->local_next = first + 1;
            d->local_end = end < q->job_count ? end : q->job_count;
            job = (int)first;
        }
    }
    pthread_mutex_unlock(&g_lock);
    return job;
}

/* Rank above 0, under g_lock: the job's tiles of one buffer (`base`, `tb`
 * bytes a tile) into rank 0's window w, or (get) from it into this rank's
 * buffer. One transfer for a run of consecutive tiles, one a tile for the
 * static schedule's strides. */
static void xfer_job(rtrt_dist *d, const jobq_job *job, MPI_Win w, uint8_t *base, size_t tb, int get)
{
    for (uint32_t k = 0; k < (job->stride == 1 ? 1u : job->count); k++) {
        size_t off = (size_t)(job->first + k * job->stride) * tb;
        size_t bytes = job->stride == 1 ? (size_t)job->count * tb : tb;
        while (bytes) { /* MPI counts are ints: a huge run goes in pieces of 2^30 bytes */
            size_t n = bytes < ((size_t)1 << 30) ? bytes : ((size_t)1 << 30);
            if (get) {
                MPI_Get(base + off, (int)n, MPI_BYTE, 0, (MPI_Aint)off, (int)n, MPI_BYTE, w);
            } else {
                MPI_Put(base + off, (int)n, MPI_BYTE, 0, (MPI_Aint)off, (int)n, MPI_BYTE, w);
                d->puts++;
                d->put_bytes += n;
            }
            off += n;
            bytes -= n;
        }
    }
}

/* Rank above 0: the job's finished tiles into rank 0's windows: the RGBA8,
 * and the accumulation sum and AOVs where the frame keeps them there. */
static void put_job(rtrt_dist *d, const jobq_job *job)
{
    pthread_mutex_lock(&g_lock);
    xfer_job(d, job, d->fb, d->target.rgba, TILE_PIXELS * 4, 0);
    uint8_t *const bases[BUF_COUNT] = {(uint8_t *)d->target.accum, (uint8_t *)d->target.depth,
                                       (uint8_t *)d->target.normal};
    for (int b = 0; b < BUF_COUNT; b++)
        if (d->put_buf[b]) xfer_job(d, job, d->bw[b], bases[b], buf_tile_bytes[b], 0);
    pthread_mutex_unlock(&g_lock);
}

/* Rank above 0, a frame that adds to earlier samples: the job's tiles'
 * sums from rank 0 (which holds every tile's, whoever rendered it) into
 * this rank's accumulation buffer, before it renders onto them. */
static void get_job_accum(rtrt_dist *d, const jobq_job *job)
{
    pthread_mutex_lock(&g_lock);
    xfer_job(d, job, d->bw[BUF_ACCUM], (uint8_t *)d->target.accum, buf_tile_bytes[BUF_ACCUM], 1);
    MPI_Win_flush(0, d->bw[BUF_ACCUM]); /* the sums are here before the kernel reads them */
    pthread_mutex_unlock(&g_lock);
}

static void dist_task(void *arg, int worker)
{
    rtrt_dist *d = arg;
    dist_worker *w = &d->ws[worker];
    uint64_t start = clock_now_ns(), busy = 0;
    trace_ctx tc = {H.renderer_ext_scene(d->r), d->ext.state->styles, 0};
    tc.cellmasks = d->ext.state->cellmasks; /* prepared by renderer_ext_begin */
    const jobq *q = d->ext.queue;
    int g = d->offset + worker;
    w->claimed = 0;
    w->jobs = 0;
    w->cancelled = 0;
    for (int j; (j = dist_claim(d, w, g)) >= 0;) {
        const jobq_job *job = &q->jobs[j];
        uint64_t t0 = clock_now_ns();
        if (d->get_accum) get_job_accum(d, job);
        for (uint32_t k = 0; k < job->count; k++) {
            H.tile_kernel_render(d->ext.state, &tc, &d->target, job->first + k * job->stride);
            if (ctx_cancel_requested(d->ctx)) break;
        }
        uint64_t t1 = clock_now_ns();
        if (g_rank != 0) put_job(d, job);
        busy += t1 - t0;
        d->ext.records[j] = (rtrt_job_record){(uint32_t)g, job->first, job->count, job->stride, t0, t1};
        w->jobs++;
        if (ctx_cancel_requested(d->ctx)) {
            w->cancelled = 1;
            break;
        }
    }
    w->busy_ns = busy;
    w->rays = tc.rays;
    w->start_ns = start;
    w->finish_ns = clock_now_ns();
}

/* The frame barrier across ranks; the time spent in it. */
static uint64_t frame_barrier(rtrt_dist *d)
{
    uint64_t t0 = clock_now_ns();
    if (d->desc.barrier == RTRT_DIST_BARRIER_MPI) {
        pthread_mutex_lock(&g_lock);
        MPI_Barrier(MPI_COMM_WORLD);
        pthread_mutex_unlock(&g_lock);
        return clock_now_ns() - t0;
    }
    /* RMA: one fetch-and-op arrival, then poll the count until every rank
     * is in. The poll backs off to 50 us sleeps: a rank that waits long is
     * waiting for work, not for the network. A rank that dies makes
     * mpirun end the job; a signal (mpirun's SIGTERM among them) makes
     * this loop give up after two seconds rather than spin. */
    uint64_t target = (d->frame + 1) * (uint64_t)g_size, seen, zero = 0;
    pthread_mutex_lock(&g_lock);
    remote_fetch_add(d, CTL_ARRIVE, 1);
    d->claims--; /* an arrival, not a claim */
    pthread_mutex_unlock(&g_lock);
    long sleep_ns = 0;
    uint64_t cancel_at = 0;
    for (;;) {
        pthread_mutex_lock(&g_lock);
        MPI_Fetch_and_op(&zero, &seen, MPI_UINT64_T, 0, CTL_ARRIVE, MPI_NO_OP, d->ctl);
        MPI_Win_flush(0, d->ctl);
        pthread_mutex_unlock(&g_lock);
        if (seen >= target) break;
        if (ctx_cancel_requested(d->ctx)) {
            uint64_t now = clock_now_ns();
            if (!cancel_at) cancel_at = now;
            if (now - cancel_at > 2000000000ull) mpi_abort("rtrt: interrupted while waiting for the other ranks", 130);
        }
        if (sleep_ns) {
            struct timespec ts = {0, sleep_ns};
            nanosleep(&ts, NULL);
        }
        sleep_ns = sleep_ns ? (sleep_ns < 50000 ? sleep_ns * 2 : 50000) : (clock_now_ns() - t0 > 20000 ? 1000 : 0);
    }
    return clock_now_ns() - t0;
}

/* Rank 0: every rank's records into one list with the rank of each. */
static int gather_jobs(rtrt_dist *d, int *count)
{
    int n = (int)d->mine_count, *counts = NULL, *displs = NULL, total = 0, ok = 1;
    if (g_rank == 0) {
        counts = H.mem_calloc((size_t)g_size * 2, sizeof(int));
        ok = counts != NULL;
    }
    /* a failed allocation on rank 0 still takes part, with nothing to keep */
    pthread_mutex_lock(&g_lock);
    MPI_Gather(&n, 1, MPI_INT, counts, 1, MPI_INT, 0, MPI_COMM_WORLD);
    if (g_rank == 0 && ok) {
        displs = counts + g_size;
        for (int k = 0; k < g_size; k++) {
            displs[k] = total * (int)sizeof(rtrt_job_record);
            total += counts[k];
        }
        if ((uint32_t)total > d->all_cap) {
            rtrt_job_record *a = H.mem_realloc(d->all_jobs, (size_t)total * sizeof *a);
            uint32_t *rk = a ? H.mem_realloc(d->job_rank, (size_t)total * sizeof *rk) : NULL;
            if (a) d->all_jobs = a;
            if (rk) d->job_rank = rk;
            if (a && rk) d->all_cap = (uint32_t)total;
            else ok = 0;
        }
        for (int k = 0; k < g_size; k++) counts[k] = ok ? counts[k] * (int)sizeof(rtrt_job_record) : 0;
    }
    MPI_Gatherv(d->mine, n * (int)sizeof(rtrt_job_record), MPI_BYTE, ok && g_rank == 0 ? (void *)d->all_jobs : NULL,
                counts, displs, MPI_BYTE, 0, MPI_COMM_WORLD);
    pthread_mutex_unlock(&g_lock);
    if (g_rank == 0 && ok) {
        for (int k = 0, at = 0; k < g_size; k++)
            for (int i = 0; i < counts[k] / (int)sizeof(rtrt_job_record); i++) d->job_rank[at++] = (uint32_t)k;
    }
    H.mem_free(counts);
    *count = ok ? total : 0;
    return ok ? 0 : -1;
}

static rtrt_status mpi_render_frame(rtrt_dist *d, const rtrt_frame_desc *frame)
{
    if (frame->accumulate && !d->desc.accumulation)
        return H.ctx_fail(d->ctx, RTRT_ERR_UNSUPPORTED,
                        "a distributed frame accumulates onto earlier ones only with the driver's accumulation on "
                        "(rtrt_dist_desc.accumulation: rank 0 keeps every tile's sum)");
    uint64_t t_start = clock_now_ns();
    rtrt_status st = H.renderer_ext_begin(d->r, frame, d->workers, &d->ext);
    /* what leaves a rank above 0 with its tiles: the accumulation sum where
     * rank 0 keeps it whole (frames may add to it, linear reads see it), the
     * AOVs where this frame writes them (its first sample is sample 0); and
     * a frame on earlier samples first fetches the sums it adds to */
    uint32_t base = st ? 0 : d->ext.state->sample_base;
    d->put_buf[BUF_ACCUM] = !st && d->desc.accumulation;
    d->put_buf[BUF_DEPTH] = d->put_buf[BUF_NORMAL] = !st && frame->aovs && base == 0;
    d->get_accum = !st && base > 0;
    /* every rank has the same inputs, so they fail alike; if one did not,
     * the others must not wait for it in the barrier. The same reduction
     * says which windows must be (re)made: the slot's on its first frame or
     * a new size, a buffer's the first time a frame needs it or a new size */
    d->parity = (int)(d->frame & 1);
    uint32_t tiles = st ? 0 : d->ext.queue->tile_count;
    int k = d->parity;
    void *const bufs[BUF_COUNT] = {d->ext.target.accum, d->ext.target.depth, d->ext.target.normal};
    int want[2 + BUF_COUNT] = {st != RTRT_OK, !st && (d->fbw_base[k] != d->ext.target.rgba || d->fbw_tiles[k] != tiles)},
        any[2 + BUF_COUNT];
    for (int b = 0; b < BUF_COUNT; b++)
        want[2 + b] = (d->put_buf[b] || (b == BUF_ACCUM && d->get_accum)) &&
                      (d->bw_base[b] != (uint8_t *)bufs[b] || d->bw_tiles[b] != tiles);
    pthread_mutex_lock(&g_lock);
    MPI_Allreduce(want, any, 2 + BUF_COUNT, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
    int start_bad = any[0] || (any[1] && win_create(&d->fbw[k], &d->fbw_base[k], &d->fbw_tiles[k], d->ext.target.rgba,
                                                   tiles, TILE_PIXELS * 4));
    for (int b = 0; b < BUF_COUNT && !start_bad; b++)
        if (any[2 + b]) start_bad = win_create(&d->bw[b], &d->bw_base[b], &d->bw_tiles[b], bufs[b], tiles, buf_tile_bytes[b]);
    pthread_mutex_unlock(&g_lock);
    if (start_bad) return st ? st : H.ctx_fail(d->ctx, RTRT_ERR_INVALID_ARGUMENT, "another rank could not start the frame");
    d->fb = d->fbw[k];
    d->target = d->ext.target; /* rank 0 renders into its slot, the window the others put into */
    d->local_next = d->local_end = 0;
    d->exhausted = 0;
    d->claims = d->claim_ns = d->put_bytes = d->puts = 0;
    memset(d->ext.records, 0, d->ext.queue->job_count * sizeof *d->ext.records);

    pool *p = d->ctx->pool;
    H.pool_run(p, dist_task, d);

    pthread_mutex_lock(&g_lock);
    if (g_rank != 0) {
        MPI_Win_flush(0, d->fb); /* this rank's tiles are in rank 0's memory */
        for (int b = 0; b < BUF_COUNT; b++)
            if (d->put_buf[b]) MPI_Win_flush(0, d->bw[b]);
    }
    if (g_rank == 0) {
        /* the counter the previous frame used is free again (everybody
         * passed that frame's barrier); the next frame uses it */
        uint64_t zero = 0, old;
        MPI_Fetch_and_op(&zero, &old, MPI_UINT64_T, 0, d->parity ? CTL_CLAIM0 : CTL_CLAIM1, MPI_REPLACE, d->ctl);
        MPI_Win_flush(0, d->ctl);
    }
    pthread_mutex_unlock(&g_lock);
    uint64_t barrier_ns = frame_barrier(d);
    uint64_t t_release = clock_now_ns();
    d->frame++;

    /* this rank's figures, then rank 0 gathers them all */
    int T = d->threads, MT = d->max_threads;
    size_t row = G_FIXED + 2 * (size_t)MT;
    uint64_t *mine = H.mem_calloc(row, sizeof(uint64_t));
    if (!mine) mpi_abort("rtrt: out of memory", 3); /* the others wait in the gather: nothing else ends them */
    uint64_t *m = mine;
    d->mine_count = 0;
    for (int w = 0; w < T; w++) {
        m[G_BUSY] += d->ws[w].busy_ns;
        m[G_RAYS] += d->ws[w].rays;
        m[G_BAD] |= (uint64_t)d->ws[w].cancelled;
        m[G_JOBS] += d->ws[w].jobs;
        mine[G_FIXED + w] = d->ws[w].busy_ns;
        mine[G_FIXED + MT + w] = t_release - d->ws[w].finish_ns;
    }
    m[G_CLAIMS] = d->claims;
    m[G_CLAIM_NS] = d->claim_ns;
    m[G_PUT_BYTES] = d->put_bytes;
    m[G_PUTS] = d->puts;
    m[G_BARRIER_NS] = barrier_ns;
    if (d->desc.gather_jobs) {
        /* the records this rank filled, packed */
        const jobq *q = d->ext.queue;
        if (q->job_count > d->mine_cap) {
            rtrt_job_record *a = H.mem_realloc(d->mine, q->job_count * sizeof *a);
            if (a) {
                d->mine = a;
                d->mine_cap = q->job_count;
            } else {
                m[G_BAD] = 1;
            }
        }
        for (uint32_t j = 0; j < q->job_count && d->mine_cap >= q->job_count; j++)
            if (d->ext.records[j].tile_count && (int)d->ext.records[j].worker >= d->offset &&
                (int)d->ext.records[j].worker < d->offset + T)
                d->mine[d->mine_count++] = d->ext.records[j];
    }
    pthread_mutex_lock(&g_lock);
    MPI_Gather(mine, (int)row, MPI_UINT64_T, d->gathered, (int)row, MPI_UINT64_T, 0, MPI_COMM_WORLD);
    pthread_mutex_unlock(&g_lock);
    H.mem_free(mine);
    int njobs = 0;
    int jobs_bad = d->desc.gather_jobs && gather_jobs(d, &njobs);

    /* rank 0 tells every rank whether the frame is whole */
    int bad = 0;
    uint64_t rays = 0;
    if (g_rank == 0) {
        for (int k = 0; k < g_size; k++) {
            const uint64_t *gk = d->gathered + (size_t)k * row;
            bad |= gk[G_BAD] != 0;
            rays += gk[G_RAYS];
            for (int w = 0; w < d->rank_threads[k]; w++) {
                d->busy[d->rank_offset[k] + w] = gk[G_FIXED + w];
                d->wait[d->rank_offset[k] + w] = gk[G_FIXED + MT + w];
            }
            static const int fig[PR_COUNT] = {G_BUSY, G_CLAIMS, G_CLAIM_NS, G_PUT_BYTES, G_PUTS, G_BARRIER_NS};
            for (int c = 0; c < PR_COUNT; c++) d->per_rank[(size_t)c * g_size + k] = gk[fig[c]];
        }
    }
    pthread_mutex_lock(&g_lock);
    MPI_Bcast(&bad, 1, MPI_INT, 0, MPI_COMM_WORLD);
    pthread_mutex_unlock(&g_lock);

    uint64_t sync_ns = 0;
    if (g_rank == 0) {
        uint64_t c0 = clock_now_ns();
        pthread_mutex_lock(&g_lock);
        MPI_Win_sync(d->fb); /* the others' puts, seen by this rank's loads */
        /* and its own stores to the sums, seen by the next frame's gets
         * (which come after the next frame's first collective) */
        for (int b = 0; b < BUF_COUNT; b++)
            if (d->put_buf[b] || (b == BUF_ACCUM && d->get_accum)) MPI_Win_sync(d->bw[b]);
        pthread_mutex_unlock(&g_lock);
        sync_ns = clock_now_ns() - c0;
    }
    const rtrt_job_record *jobs = d->desc.gather_jobs && !jobs_bad && g_rank == 0 ? d->all_jobs : d->ext.records;
    int job_count = d->desc.gather_jobs && !jobs_bad && g_rank == 0 ? njobs : (int)d->ext.queue->job_count;
    if (g_rank == 0)
        st = H.renderer_ext_end(d->r, !bad, d->workers, d->busy, d->wait, t_release - t_start, rays, jobs, job_count);
    else
        st = H.renderer_ext_end(d->r, !bad, T, (uint64_t[RTRT_MAX_THREADS]){0}, (uint64_t[RTRT_MAX_THREADS]){0},
                              t_release - t_start, 0, d->ext.records, 0);
    d->stats = (rtrt_dist_stats){.ranks = g_size, .threads = d->rank_threads, .frame_ns = t_release - t_start,
                                 .sync_ns = sync_ns, .queue = d->desc.queue, .barrier = d->desc.barrier,
                                 .batch = d->desc.queue == RTRT_DIST_QUEUE_FLAT ? 1 : d->desc.batch};
    if (st) return st;
    if (bad) {
        if (ctx_cancel_requested(d->ctx)) return H.ctx_fail(d->ctx, RTRT_ERR_CANCELLED, "rendering was cancelled");
        return H.ctx_fail(d->ctx, RTRT_ERR_OUT_OF_MEMORY, "a rank could not finish the frame");
    }
    return RTRT_OK;
}

static void mpi_get_stats(const rtrt_dist *d, rtrt_dist_stats *out)
{
    *out = d->stats;
    if (g_rank != 0 || !d->per_rank) return;
    const uint64_t *col = d->per_rank;
    size_t n = (size_t)g_size;
    out->busy_ns = col + PR_BUSY * n;
    out->claims = col + PR_CLAIMS * n;
    out->claim_ns = col + PR_CLAIM_NS * n;
    out->put_bytes = col + PR_PUT_BYTES * n;
    out->puts = col + PR_PUTS * n;
    out->barrier_ns = col + PR_BARRIER_NS * n;
    out->job_rank = d->desc.gather_jobs ? d->job_rank : NULL;
}

/* ---- network costs for `rtrt simulate` ---- */

static rtrt_status mpi_measure(double *claim_ns, double *put_bytes_per_ns)
{
    *claim_ns = *put_bytes_per_ns = 0;
    if (!g_mpi || g_size < 2) return RTRT_ERR_UNSUPPORTED;
    enum { CLAIMS = 2000, PUT_BYTES = 1 << 20, PUTS = 64 };
    MPI_Win w;
    uint8_t *base = NULL;
    double res[2] = {0, 0};
    uint8_t *src = g_rank == 1 ? H.mem_calloc(PUT_BYTES, 1) : NULL;
    pthread_mutex_lock(&g_lock);
    MPI_Win_allocate(g_rank == 0 ? PUT_BYTES : 0, 1, MPI_INFO_NULL, MPI_COMM_WORLD, &base, &w);
    if (g_rank == 0) memset(base, 0, PUT_BYTES);
    MPI_Barrier(MPI_COMM_WORLD);
    MPI_Win_lock_all(MPI_MODE_NOCHECK, w);
    if (g_rank == 1 && src) {
        /* rank 1 alone, rank 0 idle in the barrier: the cost one claim sees */
        uint64_t one = 1, old;
        for (int i = 0; i < 100; i++) {
            MPI_Fetch_and_op(&one, &old, MPI_UINT64_T, 0, 0, MPI_SUM, w);
            MPI_Win_flush(0, w);
        }
        uint64_t t0 = clock_now_ns();
        for (int i = 0; i < CLAIMS; i++) {
            MPI_Fetch_and_op(&one, &old, MPI_UINT64_T, 0, 0, MPI_SUM, w);
            MPI_Win_flush(0, w);
        }
        res[0] = (double)(clock_now_ns() - t0) / CLAIMS;
        t0 = clock_now_ns();
        for (int i = 0; i < PUTS; i++) {
            MPI_Put(src, PUT_BYTES, MPI_BYTE, 0, 0, PUT_BYTES, MPI_BYTE, w);
            MPI_Win_flush(0, w);
        }
        uint64_t dt = clock_now_ns() - t0;
        res[1] = dt ? (double)PUTS * PUT_BYTES / (double)dt : 0;
    }
    MPI_Win_unlock_all(w);
    MPI_Barrier(MPI_COMM_WORLD);
    MPI_Bcast(res, 2, MPI_DOUBLE, 1, MPI_COMM_WORLD);
    MPI_Win_free(&w);
    pthread_mutex_unlock(&g_lock);
    H.mem_free(src);
    *claim_ns = res[0];
    *put_bytes_per_ns = res[1];
    return res[0] > 0 && res[1] > 0 ? RTRT_OK : RTRT_ERR_OUT_OF_MEMORY;
}

/* ---- the module's one entry (dist_module.h) ---- */

__attribute__((visibility("default"))) const dist_ops *dist_mpi_module(const dist_host *host)
{
    static const dist_ops ops = {DIST_MODULE_ABI, mpi_init,   mpi_finalize,     mpi_rank,      mpi_size,
                                 mpi_agree,       mpi_abort,  mpi_create,       mpi_destroy,   mpi_render_frame,
                                 mpi_get_stats,   mpi_broadcast, mpi_measure};
    if (!host || host->abi != DIST_MODULE_ABI) return NULL;
    H = *host;
    return &ops;
}
