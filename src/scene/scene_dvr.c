/* scene_dvr.c — what the scene keeps for direct volume rendering and
 * slices: the transfer functions it owns, the checks of a style's DVR,
 * slice and colour-map fields, and a volume's world box. */
#include <math.h>

#include "../core/memory.h"
#include "scene.h"

void scene_free_tfs(rtrt_scene *s)
{
    for (uint32_t i = 0; i < s->owned_tfs_count; i++) rtrt_transfer_function_destroy(s->owned_tfs[i]);
    mem_free(s->owned_tfs);
    s->owned_tfs = NULL;
    s->owned_tfs_count = s->owned_tfs_cap = 0;
}

rtrt_status rtrt_scene_adopt_transfer_function(rtrt_scene *s, rtrt_transfer_function *tf)
{
    if (!tf) return ctx_fail(s->ctx, RTRT_ERR_INVALID_ARGUMENT, "no transfer function");
    if (s->owned_tfs_count == s->owned_tfs_cap) {
        uint32_t cap = s->owned_tfs_cap ? 2 * s->owned_tfs_cap : 4;
        void *p = mem_realloc(s->owned_tfs, cap * sizeof *s->owned_tfs);
        if (!p) return ctx_fail(s->ctx, RTRT_ERR_OUT_OF_MEMORY, "out of memory");
        s->owned_tfs = p;
        s->owned_tfs_cap = cap;
    }
    s->owned_tfs[s->owned_tfs_count++] = tf;
    return RTRT_OK;
}

rtrt_status scene_dvr_style_check(rtrt_scene *s, rtrt_volume_style *st)
{
    if ((unsigned)st->colormap >= RTRT_COLORMAP_COUNT)
        return ctx_fail(s->ctx, RTRT_ERR_INVALID_ARGUMENT, "unknown colour map %d", (int)st->colormap);
    if (!isfinite(st->tf_shift)) return ctx_fail(s->ctx, RTRT_ERR_INVALID_ARGUMENT, "tf_shift is not finite");
    if (!(st->step >= 0.0f) || !isfinite(st->step))
        return ctx_fail(s->ctx, RTRT_ERR_INVALID_ARGUMENT, "DVR step must be finite and >= 0 (0 = half a voxel)");
    if (!(st->early_stop >= 0.0f && st->early_stop <= 1.0f))
        return ctx_fail(s->ctx, RTRT_ERR_INVALID_ARGUMENT, "early_stop must be in [0, 1] (0 = the one-level rule)");
    if (st->mode == RTRT_VOLUME_DVR && !st->tf)
        return ctx_fail(s->ctx, RTRT_ERR_INVALID_ARGUMENT, "DVR needs a transfer function (style.tf)");
    if (st->mode == RTRT_VOLUME_SLICE) {
        rtrt_vec3 n = st->slice_normal;
        float l = sqrtf(n.x * n.x + n.y * n.y + n.z * n.z);
        if (!(l > 0.0f) || !isfinite(l) || !isfinite(st->slice_offset))
            return ctx_fail(s->ctx, RTRT_ERR_INVALID_ARGUMENT, "slice plane needs a finite, non-zero normal");
        if (!(st->window_hi > st->window_lo))
            return ctx_fail(s->ctx, RTRT_ERR_INVALID_ARGUMENT, "slice window needs lo < hi");
    }
    return RTRT_OK;
}

rtrt_status rtrt_scene_volume_bounds(const rtrt_scene *s, uint32_t id, rtrt_vec3 *lo, rtrt_vec3 *hi)
{
    if (id >= s->volumes_count) return ctx_fail(s->ctx, RTRT_ERR_INVALID_ARGUMENT, "volume %u does not exist", id);
    aabb b = s->volumes[id].box;
    *lo = (rtrt_vec3){b.lo.x, b.lo.y, b.lo.z};
    *hi = (rtrt_vec3){b.hi.x, b.hi.y, b.hi.z};
    return RTRT_OK;
}
