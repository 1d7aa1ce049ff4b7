/* volume_create.c — a volume from voxels in memory: the same three steps a
 * file loader takes (allocate, store the slices, finish: value range and
 * macrocells), kept apart so storage (volume.c) and the macrocell build
 * (macrocell.c) need not know each other. A series (desc->steps > 1) is
 * that once per step, from consecutive blocks of voxels. */
#include <stdlib.h>

#include "../core/memory.h"
#include "volume.h"

rtrt_status rtrt_volume_create(rtrt_context *ctx, const rtrt_volume_desc *desc, const void *voxels, rtrt_volume **out)
{
    *out = NULL;
    rtrt_volume_desc d; /* the fields the caller's header has (rtrt.h: how the API grows) */
    desc = CTX_DESC(ctx, CTX_DESC_VOLUME, desc, d);
    int steps = desc->steps > 1 ? desc->steps : 1;
    if (desc->steps < 0) return ctx_fail(ctx, RTRT_ERR_INVALID_ARGUMENT, "a volume needs at least one time step");
    rtrt_volume **vs = mem_calloc((size_t)steps, sizeof *vs);
    if (!vs) return ctx_fail(ctx, RTRT_ERR_OUT_OF_MEMORY, "out of memory");
    rtrt_status st = RTRT_OK;
    size_t step_bytes = 0;
    for (int k = 0; k < steps && !st; k++) {
        if ((st = volume_alloc(ctx, desc, &vs[k]))) break;
        if (!step_bytes) step_bytes = (size_t)desc->dims[0] * desc->dims[1] * desc->dims[2] * rtrt_voxel_type_size(desc->type);
        if (!(st = volume_store_all(ctx, vs[k], (const uint8_t *)voxels + step_bytes * k, 0))) st = volume_finish(ctx, vs[k]);
    }
    if (!st) st = volume_attach_steps(ctx, vs[0], vs + 1, steps);
    if (st) {
        for (int k = 0; k < steps; k++) rtrt_volume_destroy(vs[k]);
        mem_free(vs);
        return st;
    }
    *out = vs[0];
    mem_free(vs);
    return RTRT_OK;
}
