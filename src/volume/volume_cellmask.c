/* volume_cellmask.c — the per-isovalue cell masks of the level-0
 * macrocells (volume_cellmask.h). */
#include "volume_cellmask.h"

#include <math.h>
#include <string.h>

#include "../core/memory.h"

static _Atomic int cellmask_off;

void volume_cellmask_enable(int on) { atomic_store(&cellmask_off, !on); }

void volume_cellmask_prepare(volume_cellmask **cmp, const volume_instance *vi, const rtrt_volume_style *st)
{
    if (atomic_load_explicit(&cellmask_off, memory_order_relaxed)) {
        volume_cellmask_free(*cmp);
        *cmp = NULL;
        return;
    }
    if (st->mode != RTRT_VOLUME_ISOSURFACE || st->no_macrocells || st->iso_count <= 0) return;
    const rtrt_volume *v = volume_step(vi->vol, st->time);
    const macro_level *L = &v->macro[0];
    size_t blocks = (size_t)L->dims[0] * L->dims[1] * L->dims[2];
    volume_cellmask *cm = *cmp;
    if (cm && cm->blocks != blocks) {
        volume_cellmask_free(cm);
        cm = *cmp = NULL;
    }
    if (!cm) {
        cm = mem_calloc(1, sizeof *cm);
        /* calloc: the pages of blocks no ray reaches are never touched */
        if (cm) cm->e = mem_calloc(blocks, sizeof *cm->e);
        if (!cm || !cm->e) {
            volume_cellmask_free(cm);
            return;
        }
        cm->blocks = blocks;
        *cmp = cm;
    }
    /* the isovalues in stored units, in vtrace_begin's order and rounding */
    float iso[RTRT_MAX_ISOVALUES];
    int n = 0;
    const rtrt_volume *base = vi->vol;
    for (int k = 0; k < st->iso_count && k < RTRT_MAX_ISOVALUES; k++)
        iso[n++] = volume_to_stored(base, st->iso[k]);
    /* moved: the isovalues are not the last prepare's; valid: masks exist
     * for this volume step and as many isovalues; inside: each within its
     * interval (so the masks hold its cells) */
    int moved = cm->last_n != n, valid = cm->gen != 0 && cm->v == v && cm->iso_n == n, inside = valid;
    for (int k = 0; !moved && k < n; k++) moved = memcmp(&cm->last[k], &iso[k], sizeof iso[k]) != 0;
    for (int k = 0; inside && k < n; k++) inside = iso[k] >= cm->lo[k] && iso[k] <= cm->hi[k];
    float delta = (v->vmax - v->vmin) / VOLUME_ISO_REACH, step = INFINITY;
    if (!(delta >= 0.0f && delta < INFINITY)) delta = 0.0f;
    if (cm->last_n == n) {
        step = 0.0f;
        for (int k = 0; k < n; k++) step = fmaxf(step, fabsf(iso[k] - cm->last[k]));
    }
    memcpy(cm->last, iso, sizeof iso);
    cm->last_n = n;
    if (moved ? inside : inside && !cm->wide) return; /* the masks hold these isovalues' cells */
    if (moved && !(step < delta)) {
        /* a jump (a sweep's big steps, a new volume): masks made now would
         * serve this frame only and cost more than they save (on the 1 GiB
         * phantom 10 ms a frame); none until the isovalues stay or move
         * slowly */
        cm->iso_n = 0;
        return;
    }
    /* staying (after wide masks or none): exact masks; moving slowly: wide
     * ones round the new isovalues */
    if (!moved) delta = 0.0f;
    cm->v = v;
    cm->iso_n = n;
    cm->wide = delta > 0.0f;
    for (int k = 0; k < n; k++) {
        cm->lo[k] = iso[k] - delta;
        cm->hi[k] = iso[k] + delta;
    }
    if (++cm->gen == 0) { /* 2^32 changes: no entry may look current */
        for (size_t b = 0; b < blocks; b++) atomic_store_explicit(&cm->e[b].gen, 0, memory_order_relaxed);
        cm->gen = 1;
    }
}

void volume_cellmask_free(volume_cellmask *cm)
{
    if (!cm) return;
    mem_free(cm->e);
    mem_free(cm);
}

/* The block's voxels (5 along each axis: its cells' corners) as floats,
 * indices past the volume's last voxel clamped to it (their cells are
 * never walked, their bits stay 0). */
#define CELLMASK_LOAD_(T)                                                                    \
    do {                                                                                     \
        const T *d = (const T *)v->data;                                                     \
        for (int z = 0; z < 5; z++)                                                          \
            for (int y = 0; y < 5; y++)                                                      \
                for (int x = 0; x < 5; x++) f[z][y][x] = (float)d[ox[x] + oy[y] + oz[z]];   \
    } while (0)

/* A cell's bit: its corners' range meets an isovalue's interval (for an
 * interval [iso, iso], iso_visit_cell's first test on the same floats). */
static inline int cell_live(const volume_cellmask *cm, float mn, float mx)
{
    return volume_range_meets(cm->lo, cm->hi, cm->iso_n, mn, mx);
}

uint64_t volume_cellmask_fill(const volume_cellmask *cm, size_t b)
{
    const rtrt_volume *v = cm->v;
    const macro_level *L = &v->macro[0];
    _Static_assert(MACRO_RATIO == 4, "a level-0 block's 4x4x4 cells are one 64-bit mask");
    int bx = (int)(b % (size_t)L->dims[0]), by = (int)(b / (size_t)L->dims[0] % (size_t)L->dims[1]),
        bz = (int)(b / ((size_t)L->dims[0] * L->dims[1]));
    int x0 = 4 * bx, y0 = 4 * by, z0 = 4 * bz;
    uint64_t bits = 0;
    if (v->has_nan) {
        /* iso_visit_cell's min and max keep a NaN in corner 0 and pass over
         * the others: only its own order gives its answer */
        for (int z = 0; z < 4; z++)
            for (int y = 0; y < 4; y++)
                for (int x = 0; x < 4; x++) {
                    int cx = x0 + x, cy = y0 + y, cz = z0 + z;
                    if (cx > v->dims[0] - 2 || cy > v->dims[1] - 2 || cz > v->dims[2] - 2) continue;
                    float c[8];
                    volume_cell_corners(v, cx, cy, cz, c);
                    float mn = c[0], mx = c[0];
                    for (int k = 1; k < 8; k++) {
                        mn = c[k] < mn ? c[k] : mn;
                        mx = c[k] > mx ? c[k] : mx;
                    }
                    if (cell_live(cm, mn, mx)) bits |= 1ull << (x + 4 * y + 16 * z);
                }
    } else {
        /* without NaN, min and max are exact in any order: the 8 corners'
         * as the min over x pairs, then y pairs, then z pairs (125 loads
         * and 488 compares for the block, not 512 loads and 896) */
        size_t ox[5], oy[5], oz[5];
        for (int k = 0; k < 5; k++) {
            ox[k] = v->offset[0][x0 + k < v->dims[0] ? x0 + k : v->dims[0] - 1];
            oy[k] = v->offset[1][y0 + k < v->dims[1] ? y0 + k : v->dims[1] - 1];
            oz[k] = v->offset[2][z0 + k < v->dims[2] ? z0 + k : v->dims[2] - 1];
        }
        float f[5][5][5];
        switch (v->type) {
#define CELLMASK_CASE_(E, T) \
    case E: CELLMASK_LOAD_(T); break;
            VOLUME_VOXEL_TYPES(CELLMASK_CASE_)
#undef CELLMASK_CASE_
        default: return 0; /* volume_alloc admits no other type */
        }
        float ax[5][5][4], bx_[5][5][4], ay[5][4][4], by_[5][4][4];
        for (int z = 0; z < 5; z++)
            for (int y = 0; y < 5; y++)
                for (int x = 0; x < 4; x++) {
                    float p = f[z][y][x], q = f[z][y][x + 1];
                    ax[z][y][x] = p < q ? p : q;
                    bx_[z][y][x] = p > q ? p : q;
                }
        for (int z = 0; z < 5; z++)
            for (int y = 0; y < 4; y++)
                for (int x = 0; x < 4; x++) {
                    float p = ax[z][y][x], q = ax[z][y + 1][x], r = bx_[z][y][x], t = bx_[z][y + 1][x];
                    ay[z][y][x] = p < q ? p : q;
                    by_[z][y][x] = r > t ? r : t;
                }
        int nx = v->dims[0] - 1 - x0, ny = v->dims[1] - 1 - y0, nz = v->dims[2] - 1 - z0; /* cells in the volume */
        for (int z = 0; z < 4 && z < nz; z++)
            for (int y = 0; y < 4 && y < ny; y++)
                for (int x = 0; x < 4 && x < nx; x++) {
                    float p = ay[z][y][x], q = ay[z + 1][y][x], r = by_[z][y][x], t = by_[z + 1][y][x];
                    if (cell_live(cm, p < q ? p : q, r > t ? r : t)) bits |= 1ull << (x + 4 * y + 16 * z);
                }
    }
    cellmask_entry *e = &cm->e[b];
    atomic_store_explicit(&e->bits, bits, memory_order_relaxed);
    atomic_store_explicit(&e->gen, cm->gen, memory_order_release);
    return bits;
}
