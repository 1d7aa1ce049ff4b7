/* macrocell.c — the min/max hierarchy over the cells, built once at load
 * (in parallel over slabs of blocks). It holds value ranges only, so it
 * serves every isovalue and every MIP window without a rebuild. */
#include <stdlib.h>

#include "../core/memory.h"
#include "../par/parallel_for.h"
#include "volume.h"

typedef struct level0_task {
    rtrt_volume *v;
} level0_task;

/* One z-slab of level-0 blocks: each block's range over the voxels that its
 * cells touch (the block's cells plus the shared far faces). */
static void level0_slab(void *arg, uint32_t bz, int worker)
{
    (void)worker;
    rtrt_volume *v = ((level0_task *)arg)->v;
    macro_level *L = &v->macro[0];
    int bs = L->cells_per_block, nan = 0;
    for (int by = 0; by < L->dims[1]; by++)
        for (int bx = 0; bx < L->dims[0]; bx++) {
            float mn = INFINITY, mx = -INFINITY;
            int z1 = (int)bz * bs + bs, y1 = by * bs + bs, x1 = bx * bs + bs;
            if (z1 > v->dims[2] - 1) z1 = v->dims[2] - 1;
            if (y1 > v->dims[1] - 1) y1 = v->dims[1] - 1;
            if (x1 > v->dims[0] - 1) x1 = v->dims[0] - 1;
            for (int z = (int)bz * bs; z <= z1; z++)
                for (int y = by * bs; y <= y1; y++)
                    for (int x = bx * bs; x <= x1; x++) {
                        float f = volume_voxel(v, x, y, z);
                        if (f != f) nan = 1;
                        mn = f < mn ? f : mn;
                        mx = f > mx ? f : mx;
                    }
            size_t i = 2 * ((size_t)bx + (size_t)L->dims[0] * ((size_t)by + (size_t)L->dims[1] * bz));
            L->minmax[i] = mn;
            L->minmax[i + 1] = mx;
        }
    if (nan) __atomic_store_n(&v->has_nan, 1, __ATOMIC_RELAXED);
}

rtrt_status volume_finish(rtrt_context *ctx, rtrt_volume *v)
{
    int cells = MACRO_RATIO;
    for (int l = 0; l < MACRO_LEVELS; l++) {
        macro_level *L = &v->macro[l];
        L->cells_per_block = cells;
        L->shift = __builtin_ctz((unsigned)cells);
        for (int a = 0; a < 3; a++) L->dims[a] = (v->dims[a] - 1 + cells - 1) / cells;
        L->minmax = mem_malloc(2 * sizeof(float) * (size_t)L->dims[0] * L->dims[1] * L->dims[2]);
        if (!L->minmax) return ctx_fail(ctx, RTRT_ERR_OUT_OF_MEMORY, "out of memory for macrocells");
        cells *= MACRO_RATIO_UP;
    }
    level0_task t = {v};
    if (parallel_for(ctx->pool, (uint32_t)v->macro[0].dims[2], level0_slab, &t))
        return ctx_fail(ctx, RTRT_ERR_OUT_OF_MEMORY, "out of memory");
    for (int l = 1; l < MACRO_LEVELS; l++) {
        macro_level *L = &v->macro[l], *C = &v->macro[l - 1];
        for (int bz = 0; bz < L->dims[2]; bz++)
            for (int by = 0; by < L->dims[1]; by++)
                for (int bx = 0; bx < L->dims[0]; bx++) {
                    float mn = INFINITY, mx = -INFINITY;
                    for (int z = bz * MACRO_RATIO_UP; z < (bz + 1) * MACRO_RATIO_UP && z < C->dims[2]; z++)
                        for (int y = by * MACRO_RATIO_UP; y < (by + 1) * MACRO_RATIO_UP && y < C->dims[1]; y++)
                            for (int x = bx * MACRO_RATIO_UP; x < (bx + 1) * MACRO_RATIO_UP && x < C->dims[0]; x++) {
                                size_t i = 2 * ((size_t)x + (size_t)C->dims[0] * ((size_t)y + (size_t)C->dims[1] * z));
                                mn = C->minmax[i] < mn ? C->minmax[i] : mn;
                                mx = C->minmax[i + 1] > mx ? C->minmax[i + 1] : mx;
                            }
                    size_t i = 2 * ((size_t)bx + (size_t)L->dims[0] * ((size_t)by + (size_t)L->dims[1] * bz));
                    L->minmax[i] = mn;
                    L->minmax[i + 1] = mx;
                }
    }
    macro_level *top = &v->macro[MACRO_LEVELS - 1];
    v->vmin = INFINITY;
    v->vmax = -INFINITY;
    for (size_t i = 0; i < (size_t)top->dims[0] * top->dims[1] * top->dims[2]; i++) {
        v->vmin = top->minmax[2 * i] < v->vmin ? top->minmax[2 * i] : v->vmin;
        v->vmax = top->minmax[2 * i + 1] > v->vmax ? top->minmax[2 * i + 1] : v->vmax;
    }
    return RTRT_OK;
}
