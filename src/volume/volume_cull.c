/* volume_cull.c — the level-0 macrocells that can hold an isosurface hit
 * (issue 12): the boxes a frame's culling (render/tile_cull.c) projects to
 * find the pixels no primary ray of which can hit.
 *
 * Why that is exact: the isosurface walk (volume_iso_walk.h) solves the
 * cubic only in cells of level-0 blocks whose [min, max] holds one of the
 * walk's isovalues, and it enters a block only where its DDA puts the ray,
 * within float rounding (~1e-4 voxel) of the ray's true path. So a ray that
 * passes no such "live" block, grown by a margin far above that rounding,
 * finds no hit. Top-level blocks whose range holds no isovalue hold no live
 * block (a block's range is the union of its children's) and are passed
 * over whole. */
#include "volume.h"

#include <math.h>

static int range_live(const float *iso, int n, const float *mm)
{
    for (int k = 0; k < n; k++)
        if (iso[k] >= mm[0] && iso[k] <= mm[1]) return 1;
    return 0;
}

int volume_live_blocks(const volume_instance *vi, const rtrt_volume_style *st, volume_block_fn fn, void *arg)
{
    if (st->mode != RTRT_VOLUME_ISOSURFACE || st->no_macrocells) return -1;
    const rtrt_volume *v = volume_step(vi->vol, st->time);
    const rtrt_volume *base = vi->vol;
    /* the first-hit walk's isovalues in stored units, as vtrace_begin converts them */
    float iso[RTRT_MAX_ISOVALUES];
    int iso_n = 0;
    for (int k = 0; k < st->iso_count && k < RTRT_MAX_ISOVALUES; k++) {
        float val = st->iso[k];
        iso[iso_n++] = base->vscale == 1.0f && base->voffset == 0.0f ? val : (val - base->voffset) / base->vscale;
    }
    if (iso_n == 0) return 0; /* vtrace_begin: no isovalue, no hit */
    _Static_assert(MACRO_LEVELS == 2, "volume_live_blocks walks two levels");
    const macro_level *T = &v->macro[1], *L = &v->macro[0];
    int ratio = T->cells_per_block / L->cells_per_block, bs = L->cells_per_block;
    for (int tz = 0; tz < T->dims[2]; tz++)
        for (int ty = 0; ty < T->dims[1]; ty++)
            for (int tx = 0; tx < T->dims[0]; tx++) {
                const float *tm = T->minmax + 2 * ((size_t)tx + (size_t)T->dims[0] * ((size_t)ty + (size_t)T->dims[1] * tz));
                if (!range_live(iso, iso_n, tm)) continue;
                /* the top block's own box first: fn may find it adds nothing */
                int tlo[3] = {tx * T->cells_per_block, ty * T->cells_per_block, tz * T->cells_per_block};
                int thi[3] = {tlo[0] + T->cells_per_block < v->dims[0] - 1 ? tlo[0] + T->cells_per_block : v->dims[0] - 1,
                              tlo[1] + T->cells_per_block < v->dims[1] - 1 ? tlo[1] + T->cells_per_block : v->dims[1] - 1,
                              tlo[2] + T->cells_per_block < v->dims[2] - 1 ? tlo[2] + T->cells_per_block : v->dims[2] - 1};
                int top = fn(arg, 2, tlo, thi);
                if (top == 1) return -1;
                if (top == 2) continue;
                int z1 = (tz + 1) * ratio < L->dims[2] ? (tz + 1) * ratio : L->dims[2];
                int y1 = (ty + 1) * ratio < L->dims[1] ? (ty + 1) * ratio : L->dims[1];
                int x1 = (tx + 1) * ratio < L->dims[0] ? (tx + 1) * ratio : L->dims[0];
                for (int z = tz * ratio; z < z1; z++)
                    for (int y = ty * ratio; y < y1; y++)
                        for (int x = tx * ratio; x < x1; x++) {
                            const float *mm = L->minmax + 2 * ((size_t)x + (size_t)L->dims[0] * ((size_t)y + (size_t)L->dims[1] * z));
                            if (!range_live(iso, iso_n, mm)) continue;
                            /* the block's cells x*bs .. x*bs + bs - 1, the last cell at dims - 2 */
                            int lo[3] = {x * bs, y * bs, z * bs};
                            int hi[3] = {lo[0] + bs < v->dims[0] - 1 ? lo[0] + bs : v->dims[0] - 1,
                                         lo[1] + bs < v->dims[1] - 1 ? lo[1] + bs : v->dims[1] - 1,
                                         lo[2] + bs < v->dims[2] - 1 ? lo[2] + bs : v->dims[2] - 1};
                            if (fn(arg, 1, lo, hi) == 1) return -1;
                        }
            }
    return 0;
}
