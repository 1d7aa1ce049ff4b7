/* volume_create.c — a volume from voxels in memory: the same three steps a
 * file loader takes (allocate, store the slices, finish: value range and
 * macrocells), kept apart so storage (volume.c) and the macrocell build
 * (macrocell.c) need not know each other. */
#include "volume.h"

rtrt_status rtrt_volume_create(rtrt_context *ctx, const rtrt_volume_desc *desc, const void *voxels, rtrt_volume **out)
{
    rtrt_volume *v;
    rtrt_volume_desc d; /* the fields the caller's header has (rtrt.h: how the API grows) */
    rtrt_status st = volume_alloc(ctx, CTX_DESC(ctx, CTX_DESC_VOLUME, desc, d), &v);
    if (st) return st;
    if ((st = volume_store_all(ctx, v, voxels, 0)) || (st = volume_finish(ctx, v))) {
        rtrt_volume_destroy(v);
        return st;
    }
    *out = v;
    return RTRT_OK;
}
