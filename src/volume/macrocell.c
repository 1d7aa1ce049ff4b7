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

/* Isovalue occupancy. The hierarchy's ranges serve every isovalue but
 * let through most cells of a block that holds one: a ray then fetches
 * eight corners of each cell only to find the isovalue outside them. The
 * masks record, per level-0 block, which cells hold the isovalue; they
 * depend on it, so instead of a rebuild when it changes (a full pass
 * over the volume, most of it never reached by a ray) each block's mask
 * is made by the first ray that enters the block under a new isovalue,
 * on whichever worker runs that ray: the work is spread over the frame's
 * jobs and limited to the blocks rays reach. */
_Static_assert(MACRO_RATIO == 4, "the occupancy mask holds a 4^3 block in 64 bits");

uint64_t *volume_iso_table(const rtrt_volume *cv, int slot)
{
    rtrt_volume *v = (rtrt_volume *)cv; /* a cache: filling it changes no result */
    uint64_t *t = __atomic_load_n(&v->isomask[slot], __ATOMIC_ACQUIRE);
    if (t) return t;
    const macro_level *L = &v->macro[0];
    t = mem_calloc(2 * (size_t)L->dims[0] * L->dims[1] * L->dims[2], sizeof *t);
    if (!t) return NULL;
    uint64_t *seen = NULL;
    if (!__atomic_compare_exchange_n(&v->isomask[slot], &seen, t, 0, __ATOMIC_ACQ_REL, __ATOMIC_ACQUIRE)) {
        mem_free(t); /* another worker's table won */
        t = seen;
    }
    return t;
}

/* Cell by cell, the walk's own fold: the order NaN corners need. */
static uint64_t cell_mask_nan(const rtrt_volume *v, const int b[3], float iso)
{
    uint64_t m = 0;
    int x0 = b[0] * MACRO_RATIO, y0 = b[1] * MACRO_RATIO, z0 = b[2] * MACRO_RATIO;
    for (int z = 0; z < MACRO_RATIO && z0 + z < v->dims[2] - 1; z++)
        for (int y = 0; y < MACRO_RATIO && y0 + y < v->dims[1] - 1; y++)
            for (int x = 0; x < MACRO_RATIO && x0 + x < v->dims[0] - 1; x++) {
                float c[8];
                volume_cell_corners(v, x0 + x, y0 + y, z0 + z, c);
                /* the same fold as the walk's cell test, so the same cells pass */
                float mn = c[0], mx = c[0];
                for (int k = 1; k < 8; k++) {
                    mn = c[k] < mn ? c[k] : mn;
                    mx = c[k] > mx ? c[k] : mx;
                }
                if (iso >= mn && iso <= mx) m |= (uint64_t)1 << (x + 4 * y + 16 * z);
            }
    return m;
}

uint64_t volume_cell_mask(const rtrt_volume *v, const int b[3], float iso)
{
    if (v->has_nan) return cell_mask_nan(v, b, iso);
    /* Without NaN a minimum is the same in any order, so the cells' ranges
     * come from the block's 5^3 voxels by separable min/max along x, y, z:
     * each voxel read once instead of once for each of its up to 8 cells
     * (a new isovalue makes every mask a ray reaches again) */
    enum { N = MACRO_RATIO + 1 };
    int o[3], n[3];
    for (int a = 0; a < 3; a++) {
        o[a] = b[a] * MACRO_RATIO;
        n[a] = v->dims[a] - o[a] < N ? v->dims[a] - o[a] : N; /* voxels; >= 2 in a block */
    }
    float f[N][N][N], lx[N][N][N - 1], hx[N][N][N - 1], ly[N][N - 1][N - 1], hy[N][N - 1][N - 1];
    for (int z = 0; z < n[2]; z++)
        for (int y = 0; y < n[1]; y++)
            for (int x = 0; x < n[0]; x++) f[z][y][x] = volume_voxel(v, o[0] + x, o[1] + y, o[2] + z);
    for (int z = 0; z < n[2]; z++)
        for (int y = 0; y < n[1]; y++)
            for (int x = 0; x < n[0] - 1; x++) {
                float p = f[z][y][x], q = f[z][y][x + 1];
                lx[z][y][x] = q < p ? q : p;
                hx[z][y][x] = q > p ? q : p;
            }
    for (int z = 0; z < n[2]; z++)
        for (int y = 0; y < n[1] - 1; y++)
            for (int x = 0; x < n[0] - 1; x++) {
                ly[z][y][x] = minf(lx[z][y][x], lx[z][y + 1][x]);
                hy[z][y][x] = maxf(hx[z][y][x], hx[z][y + 1][x]);
            }
    uint64_t m = 0;
    for (int z = 0; z < n[2] - 1; z++)
        for (int y = 0; y < n[1] - 1; y++)
            for (int x = 0; x < n[0] - 1; x++) {
                float mn = minf(ly[z][y][x], ly[z + 1][y][x]), mx = maxf(hy[z][y][x], hy[z + 1][y][x]);
                if (iso >= mn && iso <= mx) m |= (uint64_t)1 << (x + 4 * y + 16 * z);
            }
    return m;
}
