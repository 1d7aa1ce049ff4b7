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

/* Whether a block's range mm meets one of the n intervals. */
static int range_live(const float *lo, const float *hi, int n, const float *mm)
{
    return volume_range_meets(lo, hi, n, mm[0], mm[1]);
}

/* The first-hit walk's isovalues in stored units, as intervals: widen > 0,
 * each isovalue's [iso - widen, iso + widen] (true units) in stored units,
 * in order; 0, [iso, iso] as vtrace_begin converts iso. Their count, or -1
 * where the walk is not an isosurface through the macrocells. */
static int live_isos(const volume_instance *vi, const rtrt_volume_style *st, float widen, float lo[RTRT_MAX_ISOVALUES],
                     float hi[RTRT_MAX_ISOVALUES])
{
    if (st->mode != RTRT_VOLUME_ISOSURFACE || st->no_macrocells) return -1;
    const rtrt_volume *base = vi->vol;
    int n = 0;
    for (int k = 0; k < st->iso_count && k < RTRT_MAX_ISOVALUES; k++, n++) {
        if (!(widen > 0.0f)) {
            lo[n] = hi[n] = volume_to_stored(base, st->iso[k]);
            continue;
        }
        float a = volume_to_stored(base, st->iso[k] - widen), b = volume_to_stored(base, st->iso[k] + widen);
        lo[n] = a < b ? a : b;
        hi[n] = a < b ? b : a;
    }
    return n;
}

int volume_live_top_count(const volume_instance *vi, const rtrt_volume_style *st)
{
    float lo[RTRT_MAX_ISOVALUES], hi[RTRT_MAX_ISOVALUES];
    if (live_isos(vi, st, 0.0f, lo, hi) < 0) return -1;
    const macro_level *T = &volume_step(vi->vol, st->time)->macro[MACRO_LEVELS - 1];
    return T->dims[0] * T->dims[1] * T->dims[2];
}

int volume_live_blocks_top(const volume_instance *vi, const rtrt_volume_style *st, float widen, uint32_t top,
                           volume_block_fn fn, void *arg)
{
    float lo[RTRT_MAX_ISOVALUES], hi[RTRT_MAX_ISOVALUES];
    int iso_n = live_isos(vi, st, widen, lo, hi);
    if (iso_n < 0) return -1;
    if (iso_n == 0) return 0; /* vtrace_begin: no isovalue, no hit */
    const rtrt_volume *v = volume_step(vi->vol, st->time);
    _Static_assert(MACRO_LEVELS == 2, "volume_live_blocks walks two levels");
    const macro_level *T = &v->macro[1], *L = &v->macro[0];
    int ratio = T->cells_per_block / L->cells_per_block, bs = L->cells_per_block;
    int tx = (int)(top % (uint32_t)T->dims[0]), ty = (int)(top / (uint32_t)T->dims[0] % (uint32_t)T->dims[1]),
        tz = (int)(top / ((uint32_t)T->dims[0] * (uint32_t)T->dims[1]));
    const float *tm = T->minmax + 2 * (size_t)top;
    if (!range_live(lo, hi, iso_n, tm)) return 0;
    /* the top block's own box first: fn may find it adds nothing */
    int tlo[3] = {tx * T->cells_per_block, ty * T->cells_per_block, tz * T->cells_per_block};
    int thi[3] = {tlo[0] + T->cells_per_block < v->dims[0] - 1 ? tlo[0] + T->cells_per_block : v->dims[0] - 1,
                  tlo[1] + T->cells_per_block < v->dims[1] - 1 ? tlo[1] + T->cells_per_block : v->dims[1] - 1,
                  tlo[2] + T->cells_per_block < v->dims[2] - 1 ? tlo[2] + T->cells_per_block : v->dims[2] - 1};
    int k = fn(arg, 2, tlo, thi);
    if (k == 1) return -1;
    if (k == 2) return 0;
    int z1 = (tz + 1) * ratio < L->dims[2] ? (tz + 1) * ratio : L->dims[2];
    int y1 = (ty + 1) * ratio < L->dims[1] ? (ty + 1) * ratio : L->dims[1];
    int x1 = (tx + 1) * ratio < L->dims[0] ? (tx + 1) * ratio : L->dims[0];
    for (int z = tz * ratio; z < z1; z++)
        for (int y = ty * ratio; y < y1; y++)
            for (int x = tx * ratio; x < x1; x++) {
                const float *mm = L->minmax + 2 * ((size_t)x + (size_t)L->dims[0] * ((size_t)y + (size_t)L->dims[1] * z));
                if (!range_live(lo, hi, iso_n, mm)) continue;
                /* the block's cells x*bs .. x*bs + bs - 1, the last cell at dims - 2 */
                int blo[3] = {x * bs, y * bs, z * bs};
                int bhi[3] = {blo[0] + bs < v->dims[0] - 1 ? blo[0] + bs : v->dims[0] - 1,
                              blo[1] + bs < v->dims[1] - 1 ? blo[1] + bs : v->dims[1] - 1,
                              blo[2] + bs < v->dims[2] - 1 ? blo[2] + bs : v->dims[2] - 1};
                if (fn(arg, 1, blo, bhi) == 1) return -1;
            }
    return 0;
}

int volume_live_blocks(const volume_instance *vi, const rtrt_volume_style *st, volume_block_fn fn, void *arg)
{
    int n = volume_live_top_count(vi, st);
    if (n < 0) return -1;
    for (int t = 0; t < n; t++)
        if (volume_live_blocks_top(vi, st, 0.0f, (uint32_t)t, fn, arg)) return -1;
    return 0;
}
