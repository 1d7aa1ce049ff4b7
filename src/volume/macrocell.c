/* macrocell.c — the min/max hierarchy over the cells, built once at load
 * (in parallel over slabs of blocks). It holds value ranges only, so it
 * serves every isovalue and every MIP window without a rebuild. */
#include <stdatomic.h>
#include <stdlib.h>

#include <string.h>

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
    static _Atomic uint64_t serials;
    v->serial = atomic_fetch_add(&serials, 1) + 1;
    macro_level *top = &v->macro[MACRO_LEVELS - 1];
    v->vmin = INFINITY;
    v->vmax = -INFINITY;
    for (size_t i = 0; i < (size_t)top->dims[0] * top->dims[1] * top->dims[2]; i++) {
        v->vmin = top->minmax[2 * i] < v->vmin ? top->minmax[2 * i] : v->vmin;
        v->vmax = top->minmax[2 * i + 1] > v->vmax ? top->minmax[2 * i + 1] : v->vmax;
    }
    return RTRT_OK;
}

/* The distance map of level 0 (dist, one byte a block) from a bit a block
 * (bits, x fastest; set: the block holds something): for an empty block
 * the Chebyshev distance, in blocks, to the nearest set block (for the DVR
 * one the transfer function shows, for isosurfaces one that can hold an
 * isovalue), at most MACRO_DIST_CAP (0 for a shown block). A block at
 * distance D is the centre of a cube of 2D - 1 blocks a side, all empty, so
 * a ray in it may jump to where it leaves that cube (dvr_skip_to): on the
 * MRI's air around the head most jumps were one 4-cell block, the level-1
 * blocks (32 cells) being rarely all empty there. The L-infinity distance is
 * separable: the 1-D distance along x, then along y and z the least of
 * max(|j|, the previous pass at j) over the offsets j below the cap. */
void macro_distances(const rtrt_volume *v, const uint32_t *bits, uint8_t *dist)
{
    const int *n = v->macro[0].dims;
    const int cap = MACRO_DIST_CAP;
    for (int z = 0; z < n[2]; z++)
        for (int y = 0; y < n[1]; y++) {
            size_t row = (size_t)n[0] * ((size_t)y + (size_t)n[1] * z);
            int run = cap;
            for (int x = 0; x < n[0]; x++) {
                size_t id = row + (size_t)x;
                run = bits[id >> 5] >> (id & 31) & 1 ? 0 : run < cap ? run + 1 : cap;
                dist[id] = (uint8_t)run;
            }
            run = cap;
            for (int x = n[0] - 1; x >= 0; x--) {
                size_t id = row + (size_t)x;
                run = dist[id] == 0 ? 0 : run < cap ? run + 1 : cap;
                if (run < dist[id]) dist[id] = (uint8_t)run;
            }
        }
    /* along y, then z: a line at a time through a copy of it */
    uint8_t *line = mem_malloc((size_t)(n[1] > n[2] ? n[1] : n[2]));
    if (!line) {
        size_t nb = (size_t)n[0] * (size_t)n[1] * (size_t)n[2];
        memset(dist, 1, nb); /* distance 1 for every empty block: one block a jump, still right */
        for (size_t id = 0; id < nb; id++)
            if (bits[id >> 5] >> (id & 31) & 1) dist[id] = 0;
        return;
    }
    for (int a = 1; a < 3; a++) {
        int len = n[a], other = n[a == 1 ? 2 : 1];
        size_t st = a == 1 ? (size_t)n[0] : (size_t)n[0] * (size_t)n[1], ost = a == 1 ? (size_t)n[0] * (size_t)n[1] : (size_t)n[0];
        for (int j = 0; j < other; j++)
            for (int x = 0; x < n[0]; x++) {
                uint8_t *p = dist + (size_t)x + ost * (size_t)j;
                for (int i = 0; i < len; i++) line[i] = p[st * (size_t)i];
                for (int i = 0; i < len; i++) {
                    int best = line[i];
                    for (int k = 1; k < best; k++) { /* offsets at or past best cannot improve it */
                        int lo = i - k >= 0 ? line[i - k] : cap, hi = i + k < len ? line[i + k] : cap;
                        int m = lo < hi ? lo : hi;
                        m = m > k ? m : k;
                        best = m < best ? m : best;
                    }
                    p[st * (size_t)i] = (uint8_t)best;
                }
            }
    }
    mem_free(line);
}
