/* dist_lazy.c — the distributed calls in a build with MPI, without linking
 * it (dist_module.h says why): a process that mpirun did not start as one
 * of two or more ranks is one rank, exactly as in a build without MPI, and
 * never opens rtrt_mpi.so; one that it did opens the module in
 * rtrt_dist_init and every call goes through the module's table. */
#include <dlfcn.h>
#include <stdio.h>
#include <unistd.h>

#include "../core/memory.h"
#include "../io/module_load.h"
#include "dist_module.h"

static const dist_ops *g_ops; /* the module's calls, once rtrt_dist_init opened it */

int rtrt_dist_available(void) { return 1; }

/* The module, opened and handed the internals it needs; exits (as a failed
 * MPI_Init would) when it cannot be: the other ranks are waiting for this one. */
static const dist_ops *open_module(void)
{
    static const dist_host host = {
        .abi = DIST_MODULE_ABI,
        .mem_calloc = mem_calloc,
        .mem_realloc = mem_realloc,
        .mem_free = mem_free,
        .mem_alloc_aligned = mem_alloc_aligned,
        .mem_free_aligned = mem_free_aligned,
        .ctx_fail = ctx_fail,
        .ctx_desc_read = ctx_desc_read,
        .pool_run = pool_run,
        .renderer_ext_context = renderer_ext_context,
        .renderer_ext_scene = renderer_ext_scene,
        .renderer_ext_begin = renderer_ext_begin,
        .renderer_ext_end = renderer_ext_end,
        .tile_kernel_render = tile_kernel_render,
    };
    char why[512];
    void *mod = io_module_open("rtrt_mpi.so", why, sizeof why);
    dist_module_entry entry = mod ? (dist_module_entry)dlsym(mod, DIST_MODULE_ENTRY) : NULL;
    const dist_ops *ops = entry ? entry(&host) : NULL;
    if (!ops || ops->abi != DIST_MODULE_ABI) {
        fprintf(stderr, "rtrt: the MPI module rtrt_mpi.so cannot be loaded: %s\n",
                !mod     ? why
                : !entry ? "it has no " DIST_MODULE_ENTRY
                         : "it is from another build of rtrt");
        exit(3);
    }
    return ops;
}

int rtrt_dist_init(int *argc, char ***argv)
{
    if (!g_ops) {
        if (dist_launched_size() <= 1) return 1; /* one process: no module, no libmpi */
        g_ops = open_module();
    }
    return g_ops->init(argc, argv);
}

void rtrt_dist_finalize(int exit_code)
{
    if (g_ops) g_ops->finalize(exit_code);
}
int rtrt_dist_rank(void) { return g_ops ? g_ops->rank() : 0; }
int rtrt_dist_size(void) { return g_ops ? g_ops->size() : 1; }
int rtrt_dist_agree(int ok) { return g_ops ? g_ops->agree(ok) : ok; }

void rtrt_dist_abort(const char *message, int exit_code)
{
    if (g_ops) g_ops->abort(message, exit_code); /* does not return */
    if (message) { /* as the module does for a process without MPI: unbuffered, then out */
        char line[600];
        int n = snprintf(line, sizeof line, "%s\n", message);
        if (n > 0 && write(2, line, (size_t)n) < 0) n = 0;
    }
    _exit(exit_code ? exit_code : 1);
}

rtrt_status rtrt_dist_create(rtrt_renderer *r, const rtrt_dist_desc *desc, rtrt_dist **out)
{
    if (g_ops) return g_ops->create(r, desc, out);
    *out = NULL;
    return ctx_fail(renderer_ext_context(r), RTRT_ERR_INVALID_ARGUMENT, "not started by mpirun with 2 or more ranks");
}
void rtrt_dist_destroy(rtrt_dist *d)
{
    if (d && g_ops) g_ops->destroy(d); /* a driver exists only through the module */
}
rtrt_status rtrt_dist_render_frame(rtrt_dist *d, const rtrt_frame_desc *frame)
{
    return g_ops ? g_ops->render_frame(d, frame) : RTRT_ERR_INVALID_ARGUMENT;
}
void rtrt_dist_get_stats(const rtrt_dist *d, rtrt_dist_stats *out)
{
    if (g_ops) g_ops->get_stats(d, out);
    else *out = (rtrt_dist_stats){.ranks = 1};
}
rtrt_status rtrt_dist_broadcast(void *buf, size_t bytes)
{
    return g_ops ? g_ops->broadcast(buf, bytes) : RTRT_OK;
}
rtrt_status rtrt_dist_measure(double *claim_ns, double *put_bytes_per_ns)
{
    if (g_ops) return g_ops->measure(claim_ns, put_bytes_per_ns);
    *claim_ns = *put_bytes_per_ns = 0;
    return RTRT_ERR_UNSUPPORTED;
}
