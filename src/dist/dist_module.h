/* dist_module.h — the seam between librtrt and its MPI module, rtrt_mpi.so.
 *
 * The MPI driver (dist.c) is built as a module of its own, like the GDCM
 * shim, so that a process that is not one rank of an mpirun job never maps
 * libmpi and the dozen libraries under it (their start-up was ~6 ms of CPU
 * in every `rtrt` run, --version included). dist_lazy.c implements the
 * public rtrt_dist_* calls: one process needs nothing more, and under
 * mpirun with two or more ranks it opens the module and calls through it.
 *
 * The module links no copy of the renderer: the library's internals it
 * needs come in one explicit table (dist_host), filled by dist_lazy.c, and
 * the module's answer is a table of its calls (dist_ops). The module is
 * linked with -z defs, so a call to an internal that is not in the table
 * fails the build rather than the first mpirun. Both tables are this
 * build's: DIST_MODULE_ABI refuses a module from another build. */
#ifndef RTRT_DIST_MODULE_H
#define RTRT_DIST_MODULE_H

#include <stdlib.h>

#include "../par/context.h"
#include "../par/pool.h"
#include "../render/renderer_ext.h"

/* bump when either table or a type they pass changes */
#define DIST_MODULE_ABI 1
#define DIST_MODULE_ENTRY "dist_mpi_module"

typedef struct dist_host {
    int abi;
    void *(*mem_calloc)(size_t count, size_t size);
    void *(*mem_realloc)(void *p, size_t size);
    void (*mem_free)(void *p);
    void *(*mem_alloc_aligned)(size_t count, size_t size, size_t align);
    void (*mem_free_aligned)(void *p);
    rtrt_status (*ctx_fail)(rtrt_context *ctx, rtrt_status code, const char *fmt, ...)
        __attribute__((format(printf, 3, 4)));
    void *(*ctx_desc_read)(const rtrt_context *ctx, ctx_desc_kind kind, const void *desc, void *local, size_t size);
    void (*pool_run)(pool *p, pool_task_fn fn, void *arg);
    rtrt_context *(*renderer_ext_context)(rtrt_renderer *r);
    const rtrt_scene *(*renderer_ext_scene)(const rtrt_renderer *r);
    rtrt_status (*renderer_ext_begin)(rtrt_renderer *r, const rtrt_frame_desc *desc, int workers,
                                      renderer_ext_frame *out);
    rtrt_status (*renderer_ext_end)(rtrt_renderer *r, int ok, int threads, const uint64_t *busy, const uint64_t *wait,
                                    uint64_t frame_ns, uint64_t rays, const rtrt_job_record *jobs, int job_count);
    void (*tile_kernel_render)(const frame_state *fs, trace_ctx *tc, const tile_target *t, uint32_t tile);
} dist_host;

/* The module's calls: the public rtrt_dist_* of include/rtrt.h that need
 * MPI, with their meaning there. */
typedef struct dist_ops {
    int abi;
    int (*init)(int *argc, char ***argv);
    void (*finalize)(int exit_code);
    int (*rank)(void);
    int (*size)(void);
    int (*agree)(int ok);
    void (*abort)(const char *message, int exit_code);
    rtrt_status (*create)(rtrt_renderer *r, const rtrt_dist_desc *desc, rtrt_dist **out);
    void (*destroy)(rtrt_dist *d);
    rtrt_status (*render_frame)(rtrt_dist *d, const rtrt_frame_desc *frame);
    void (*get_stats)(const rtrt_dist *d, rtrt_dist_stats *out);
    rtrt_status (*broadcast)(void *buf, size_t bytes);
    rtrt_status (*measure)(double *claim_ns, double *put_bytes_per_ns);
} dist_ops;

/* The module's one exported symbol: keeps *host (a copy) and returns its
 * calls, or NULL when host->abi is not its own. */
typedef const dist_ops *(*dist_module_entry)(const dist_host *host);

/* Open MPI (mpirun), or a PMI/PMIx launcher (srun, hydra), started this
 * process as one of this many ranks (1: not launched so). Shared by both
 * sides: it is what decides whether the module is opened at all. */
static inline int dist_launched_size(void)
{
    static const char *const vars[] = {"OMPI_COMM_WORLD_SIZE", "PMIX_SIZE", "PMI_SIZE"};
    for (int k = 0; k < 3; k++) {
        const char *v = getenv(vars[k]);
        if (v && *v) return atoi(v);
    }
    return getenv("PMIX_RANK") ? 2 : 1; /* PMIx without a size: let MPI say */
}

#endif
