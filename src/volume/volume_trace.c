/* volume_trace.c — rays through a volume: nested 3D-DDA over the macrocell
 * levels, skipping blocks whose [min, max] excludes every isovalue (or, for
 * MIP, whose max cannot beat the best value so far), down to the cells,
 * where the cubic is solved exactly. Nothing here depends on data built for
 * a particular isovalue, so the isovalue may change every frame. */
#include <float.h>

#include "cell.h"
#include "volume.h"
#include "volume_dvr.h"

enum { TRACE_FIRST_HIT, TRACE_OCCLUSION, TRACE_MIP };

#define LEVELS (MACRO_LEVELS + 1) /* level 0: cells; level l+1: macrocell level l */

typedef struct vtrace {
    const rtrt_volume *v;
    float o[3], d[3];          /* ray in voxel coordinates (voxel i at i) */
    float inv_d[3];
    int cells_per_block[LEVELS];
    int shift[LEVELS];          /* log2 of cells_per_block */
    /* per level, once a ray rather than once a walk (two divisions):
     * 1 / cells_per_block, and dda_start's nudge 1e-3 * cells_per_block / max |d| */
    float inv_bs[LEVELS], nudge[LEVELS];
    int lo[LEVELS][3], hi[LEVELS][3]; /* blocks inside the clip box, per level */
    int mode;
    int iso_n;
    float iso[RTRT_MAX_ISOVALUES];
    int iso_id[RTRT_MAX_ISOVALUES];
    /* first-hit result */
    float t;
    int which;
    int cell[3];
    float local[3];
    /* MIP state */
    double best, best_t, stop;
    double prune;               /* MIP: a cell or block whose max is below this cannot hold the maximum */
    /* MIP under a negative value scale: the largest true value is the
     * smallest stored one, so MIP runs on negated stored values (neg = 1:
     * corners and block ranges are negated as they are read) */
    int neg;
} vtrace;

/* A cell's corners in the units MIP compares (see vtrace.neg). */
__attribute__((always_inline)) static inline void mip_corners(const vtrace *vt, const int c[3], float v[8])
{
    volume_cell_corners(vt->v, c[0], c[1], c[2], v);
    if (vt->neg)
        for (int k = 0; k < 8; k++) v[k] = -v[k];
}

static int iso_in_range(const vtrace *vt, float mn, float mx)
{
    for (int k = 0; k < vt->iso_n; k++)
        if (vt->iso[k] >= mn && vt->iso[k] <= mx) return 1;
    return 0;
}

static int visit_cell(vtrace *vt, const int c[3], float t0, float t1)
{
    float v[8];
    mip_corners(vt, c, v);
    float mn = v[0], mx = v[0];
    for (int k = 1; k < 8; k++) {
        mn = v[k] < mn ? v[k] : mn;
        mx = v[k] > mx ? v[k] : mx;
    }
    if (vt->mode == TRACE_MIP) {
        if (mx <= vt->best || mx < vt->prune) return 0;
    } else if (!iso_in_range(vt, mn, mx)) {
        return 0;
    }
    double a[3], b[3], coef[4];
    for (int k = 0; k < 3; k++) {
        a[k] = (double)vt->o[k] + (double)vt->d[k] * t0 - c[k];
        b[k] = vt->d[k];
    }
    cell_cubic(v, a, b, coef);
    double span = (double)t1 - t0;
    if (vt->mode == TRACE_MIP) {
        double at, m = cell_max(coef, 0.0, span, &at);
        if (m > vt->best) {
            vt->best = m;
            vt->best_t = t0 + at;
        }
        return vt->best >= vt->stop;
    }
    double best_s = DBL_MAX;
    int which = -1;
    for (int k = 0; k < vt->iso_n; k++) {
        if (!(vt->iso[k] >= mn && vt->iso[k] <= mx)) continue;
        double s = cell_first_root(coef, vt->iso[k], 0.0, span < best_s ? span : best_s);
        if (s >= 0.0 && s < best_s) {
            best_s = s;
            which = k;
        }
    }
    if (which < 0) return 0;
    vt->t = (float)(t0 + best_s);
    vt->which = vt->iso_id[which];
    for (int k = 0; k < 3; k++) {
        vt->cell[k] = c[k];
        double l = a[k] + b[k] * best_s;
        vt->local[k] = (float)(l < 0.0 ? 0.0 : l > 1.0 ? 1.0 : l);
    }
    return 1;
}

static const float *block_minmax(const vtrace *vt, int level, const int i[3]);

/* A block's range in MIP's units (see vtrace.neg). */
static inline void mip_block_range(const vtrace *vt, int level, const int i[3], float mm[2])
{
    const float *r = block_minmax(vt, level, i);
    mm[0] = vt->neg ? -r[1] : r[0];
    mm[1] = vt->neg ? -r[0] : r[1];
}

static int block_wanted(const vtrace *vt, int level, const int i[3])
{
    if (vt->mode == TRACE_MIP) {
        float r[2];
        mip_block_range(vt, level, i, r);
        return r[1] > vt->best && r[1] >= vt->prune;
    }
    const float *mm = block_minmax(vt, level, i);
    return iso_in_range(vt, mm[0], mm[1]);
}

/* One level's 3D-DDA over the blocks [lo, hi] between t0 and t1: the block
 * i, and the piece [tm, texit] of the ray in it (texit >= tm, else empty).
 * Per-axis state is in scalars, not arrays: indexed by the axis just
 * chosen, arrays stay in memory and each step waits on a store (the walks
 * ran 1.2-1.3x faster with the same float operations, so the same blocks). */
typedef struct dda {
    int i[3];                  /* indexed by constants only */
    int s0, s1, s2;            /* step along x, y, z: -1, 0, 1 */
    float n0, n1, n2;          /* ray parameter of the next plane along x, y, z */
    float bs, tm, texit, tx;   /* tx: the nearest next plane, texit = min(tx, t1) */
    int axis;
} dda;

__attribute__((always_inline)) static inline void dda_start(const vtrace *vt, int level, const int lo[3],
                                                            const int hi[3], float t0, float t1, dda *g)
{
    float bs = (float)vt->cells_per_block[level], inv_bs = vt->inv_bs[level];
    g->bs = bs;
    /* locate the start a little way along the ray (never past the middle of
     * the interval), so a start exactly on a face picks the block ahead */
    float ts = t0 + minf(vt->nudge[level], 0.5f * (t1 - t0));
    int step[3];
    float next[3];
    for (int a = 0; a < 3; a++) {
        float p = vt->o[a] + vt->d[a] * ts;
        int k = (int)floorf(p * inv_bs);
        k = k < lo[a] ? lo[a] : k > hi[a] ? hi[a] : k;
        g->i[a] = k;
        if (vt->d[a] > 0.0f) {
            step[a] = 1;
            next[a] = ((float)(k + 1) * bs - vt->o[a]) * vt->inv_d[a];
        } else if (vt->d[a] < 0.0f) {
            step[a] = -1;
            next[a] = ((float)k * bs - vt->o[a]) * vt->inv_d[a];
        } else {
            step[a] = 0;
            next[a] = INFINITY;
        }
    }
    g->s0 = step[0], g->s1 = step[1], g->s2 = step[2];
    g->n0 = next[0], g->n1 = next[1], g->n2 = next[2];
    g->tm = t0;
}

/* The exit of the current block: sets axis, tx and texit. */
__attribute__((always_inline)) static inline void dda_exit(dda *g, float t1)
{
    /* branch-free choice of the nearest plane: the compares are data
     * dependent and mispredict often as nested branches */
    int a01 = g->n1 < g->n0;
    float na = a01 ? g->n1 : g->n0;
    g->axis = g->n2 < na ? 2 : a01;
    g->tx = g->axis == 2 ? g->n2 : na;
    g->texit = g->tx < t1 ? g->tx : t1;
}

/* Steps to the next block; 0 when the walk is over. The next plane is
 * computed from the plane itself, not by adding tdelta: no drift on long
 * walks. */
__attribute__((always_inline)) static inline int dda_step(const vtrace *vt, dda *g, const int lo[3], const int hi[3],
                                                          float t1)
{
    if (g->tx >= t1) return 0;
    g->tm = g->tx;
    if (g->axis == 0) {
        g->i[0] += g->s0;
        if (g->i[0] < lo[0] || g->i[0] > hi[0]) return 0;
        g->n0 = ((float)(g->i[0] + (g->s0 > 0)) * g->bs - vt->o[0]) * vt->inv_d[0];
    } else if (g->axis == 1) {
        g->i[1] += g->s1;
        if (g->i[1] < lo[1] || g->i[1] > hi[1]) return 0;
        g->n1 = ((float)(g->i[1] + (g->s1 > 0)) * g->bs - vt->o[1]) * vt->inv_d[1];
    } else {
        g->i[2] += g->s2;
        if (g->i[2] < lo[2] || g->i[2] > hi[2]) return 0;
        g->n2 = ((float)(g->i[2] + (g->s2 > 0)) * g->bs - vt->o[2]) * vt->inv_d[2];
    }
    return 1;
}

/* The blocks of level - 1 inside block i of level, clipped. */
static void child_range(const vtrace *vt, int level, const int i[3], int clo[3], int chi[3])
{
    int ratio = 1 << (vt->shift[level] - vt->shift[level - 1]);
    for (int a = 0; a < 3; a++) {
        clo[a] = i[a] * ratio;
        chi[a] = clo[a] + ratio - 1;
        if (clo[a] < vt->lo[level - 1][a]) clo[a] = vt->lo[level - 1][a];
        if (chi[a] > vt->hi[level - 1][a]) chi[a] = vt->hi[level - 1][a];
    }
}

static const float *block_minmax(const vtrace *vt, int level, const int i[3])
{
    const macro_level *L = &vt->v->macro[level - 1];
    return L->minmax + 2 * ((size_t)i[0] + (size_t)L->dims[0] * ((size_t)i[1] + (size_t)L->dims[1] * i[2]));
}

/* 3D-DDA over the blocks [lo, hi] of one level between t0 and t1. Returns 1
 * to stop (a hit, or MIP can do no better). */
static int walk(vtrace *vt, int level, const int lo[3], const int hi[3], float t0, float t1)
{
    dda g;
    dda_start(vt, level, lo, hi, t0, t1, &g);
    for (;;) {
        dda_exit(&g, t1);
        if (g.texit >= g.tm) {
            const int c[3] = {g.i[0], g.i[1], g.i[2]}; /* a copy to point at: g stays in registers */
            if (level == 0) {
                if (visit_cell(vt, c, g.tm, g.texit)) return 1;
            } else if (block_wanted(vt, level, c)) {
                int clo[3], chi[3];
                child_range(vt, level, c, clo, chi);
                if (walk(vt, level - 1, clo, chi, g.tm, g.texit)) return 1;
            }
        }
        if (!dda_step(vt, &g, lo, hi, t1)) return 0;
    }
}

/* ---- isosurfaces (first hit and occlusion): walk() specialised ----
 * The same DDA, the same blocks in the same order and the same float and
 * double operations as walk() and visit_cell() in their isosurface modes,
 * so the same hits bit for bit; but one function per level (the level, its
 * block edge and its range table are constants, the range test is inline)
 * and a cell test that rejects, before the cubic, the cells whose corners
 * bracket an isovalue but whose segment cannot reach it (two thirds of the
 * cells the corner test lets through on the MRI). */
_Static_assert(MACRO_LEVELS == 2, "iso_walk has one function per level");

__attribute__((always_inline)) static inline int iso_hit_range(const vtrace *vt, float mn, float mx)
{
    if (vt->iso_n == 1) return vt->iso[0] >= mn && vt->iso[0] <= mx;
    return iso_in_range(vt, mn, mx);
}

/* visit_cell() for the isosurface modes, with the segment's box bound:
 * along s in [0, span] the cubic is the interpolant at a + b s, which lies
 * in the box of a and a + b span (grown by 1e-4 cell for converting them
 * to float), where cell_box_range bounds it. An isovalue that
 * cell_iso_excluded puts outside that range has no root and no tangent
 * touch there: cell_first_root would return -1 for it, so skipping it
 * changes no hit (test_cell's box_range case holds the two together). */
__attribute__((always_inline)) static inline int iso_visit_cell(vtrace *vt, const int c[3], float t0, float t1)
{
    float v[8];
    volume_cell_corners(vt->v, c[0], c[1], c[2], v);
    float mn = v[0], mx = v[0];
    for (int k = 1; k < 8; k++) {
        mn = v[k] < mn ? v[k] : mn;
        mx = v[k] > mx ? v[k] : mx;
    }
    if (!iso_hit_range(vt, mn, mx)) return 0;
    double a[3], b[3], coef[4];
    for (int k = 0; k < 3; k++) {
        a[k] = (double)vt->o[k] + (double)vt->d[k] * t0 - c[k];
        b[k] = vt->d[k];
    }
    double span = (double)t1 - t0;
    float p0[3], p1[3], blo, bhi;
    for (int k = 0; k < 3; k++) {
        p0[k] = (float)a[k];
        p1[k] = (float)(a[k] + b[k] * span);
    }
    cell_box_range(v, p0, p1, 1e-4f, &blo, &bhi);
    unsigned live = 0;
    for (int k = 0; k < vt->iso_n; k++) {
        float iso = vt->iso[k];
        if (iso >= mn && iso <= mx && !cell_iso_excluded(blo, bhi, mn, mx, iso)) live |= 1u << k;
    }
    if (!live) return 0;
    cell_cubic(v, a, b, coef);
    double best_s = DBL_MAX;
    int which = -1;
    for (int k = 0; k < vt->iso_n; k++) {
        if (!(live >> k & 1u)) continue;
        double s = cell_first_root(coef, vt->iso[k], 0.0, span < best_s ? span : best_s);
        if (s >= 0.0 && s < best_s) {
            best_s = s;
            which = k;
        }
    }
    if (which < 0) return 0;
    vt->t = (float)(t0 + best_s);
    vt->which = vt->iso_id[which];
    for (int k = 0; k < 3; k++) {
        vt->cell[k] = c[k];
        double l = a[k] + b[k] * best_s;
        vt->local[k] = (float)(l < 0.0 ? 0.0 : l > 1.0 ? 1.0 : l);
    }
    return 1;
}

static int iso_cells(vtrace *vt, const int lo[3], const int hi[3], float t0, float t1);
static int iso_blocks1(vtrace *vt, const int lo[3], const int hi[3], float t0, float t1);

/* walk() at a constant level (0: cells). */
__attribute__((always_inline)) static inline int iso_walk(vtrace *vt, int level, const int lo[3], const int hi[3],
                                                          float t0, float t1)
{
    dda g;
    dda_start(vt, level, lo, hi, t0, t1, &g);
    const macro_level *L = level > 0 ? &vt->v->macro[level - 1] : NULL;
    for (;;) {
        dda_exit(&g, t1);
        if (g.texit >= g.tm) {
            const int c[3] = {g.i[0], g.i[1], g.i[2]}; /* a copy to point at: g stays in registers */
            if (level == 0) {
                if (iso_visit_cell(vt, c, g.tm, g.texit)) return 1;
            } else {
                const float *mm =
                    L->minmax + 2 * ((size_t)c[0] + (size_t)L->dims[0] * ((size_t)c[1] + (size_t)L->dims[1] * c[2]));
                if (iso_hit_range(vt, mm[0], mm[1])) {
                    int clo[3], chi[3];
                    child_range(vt, level, c, clo, chi);
                    if (level == 1 ? iso_cells(vt, clo, chi, g.tm, g.texit) : iso_blocks1(vt, clo, chi, g.tm, g.texit))
                        return 1;
                }
            }
        }
        if (!dda_step(vt, &g, lo, hi, t1)) return 0;
    }
}

static int iso_cells(vtrace *vt, const int lo[3], const int hi[3], float t0, float t1)
{
    return iso_walk(vt, 0, lo, hi, t0, t1);
}
static int iso_blocks1(vtrace *vt, const int lo[3], const int hi[3], float t0, float t1)
{
    return iso_walk(vt, 1, lo, hi, t0, t1);
}
static int iso_blocks2(vtrace *vt, const int lo[3], const int hi[3], float t0, float t1)
{
    return iso_walk(vt, 2, lo, hi, t0, t1);
}

/* The isosurface walk from the top (or over every cell: no_macrocells). */
static int iso_run(vtrace *vt, const rtrt_volume_style *st, float t0, float t1)
{
    if (st->no_macrocells) return iso_cells(vt, vt->lo[0], vt->hi[0], t0, t1);
    return iso_blocks2(vt, vt->lo[LEVELS - 1], vt->hi[LEVELS - 1], t0, t1);
}

/* MIP's first pass: the lowest macrocell blocks the ray crosses, in the
 * order the walk would visit them, and a lower bound of the ray's maximum.
 * Every point of a block's cells is a convex combination of the block's
 * voxels, so the largest block minimum along the ray is a value the ray
 * certainly reaches (no NaN voxels: then a cell's value can be NaN). */
typedef struct mip_block {
    int i[3];
    float t0, t1, mx;
} mip_block;
enum { MIP_BLOCKS = 1024 };
typedef struct mip_list {
    int n, full;
    int use_lower;  /* the volume has no NaN: lower bounds the ray's max */
    float lower;
    double margin;  /* rounding slack below lower */
    mip_block b[MIP_BLOCKS];
} mip_list;

/* Raises ml->lower to the value at ray parameter t, where t lies in the
 * clip range (it is skipped if rounding puts it off by more than 1e-3 cell). */
static void mip_sample(const vtrace *vt, float t, mip_list *ml)
{
    int c[3];
    float l[3];
    for (int a = 0; a < 3; a++) {
        float p = vt->o[a] + vt->d[a] * t;
        int k = (int)floorf(p);
        k = k < vt->lo[0][a] ? vt->lo[0][a] : k > vt->hi[0][a] ? vt->hi[0][a] : k;
        c[a] = k;
        l[a] = p - (float)k;
        if (!(l[a] >= -1e-3f && l[a] <= 1.001f)) return;
    }
    float cv[8];
    mip_corners(vt, c, cv);
    float f = cell_trilinear(cv, l[0], l[1], l[2]);
    if (f > ml->lower) ml->lower = f;
}

static void mip_collect(vtrace *vt, int level, const int lo[3], const int hi[3], float t0, float t1, mip_list *ml)
{
    dda g;
    dda_start(vt, level, lo, hi, t0, t1, &g);
    for (;;) {
        dda_exit(&g, t1);
        if (g.texit >= g.tm) {
            const int c[3] = {g.i[0], g.i[1], g.i[2]}; /* a copy to point at: g stays in registers */
            float mm[2];
            mip_block_range(vt, level, c, mm);
            if (g.texit > g.tm && mm[0] > ml->lower) ml->lower = mm[0];
            if (level == 1 && g.texit > g.tm && mm[1] > ml->lower) mip_sample(vt, 0.5f * (g.tm + g.texit), ml);
            /* a block below what the ray already reaches is culled by pass 2
             * (its bound only rises): neither list nor enter it */
            double below = -INFINITY;
            if (ml->use_lower) below = (ml->lower < vt->stop ? ml->lower : vt->stop) - ml->margin;
            if (mm[1] > vt->best && mm[1] >= below) {
                if (level > 1) {
                    int clo[3], chi[3];
                    child_range(vt, level, c, clo, chi);
                    mip_collect(vt, level - 1, clo, chi, g.tm, g.texit, ml);
                } else if (ml->n < MIP_BLOCKS) {
                    mip_block *b = &ml->b[ml->n++];
                    b->i[0] = g.i[0], b->i[1] = g.i[1], b->i[2] = g.i[2];
                    b->t0 = g.tm, b->t1 = g.texit, b->mx = mm[1];
                } else {
                    ml->full = 1;
                }
            }
        }
        if (!dda_step(vt, &g, lo, hi, t1)) return;
    }
}

/* The cells [lo, hi] between t0 and t1 for MIP: visit_cell's work, with a
 * bound tighter than the corners' max before the cubic (the segment's box
 * in the cell: a multilinear function peaks at a corner of any box; the
 * slack covers float rounding). Returns 1 to stop. */
static int mip_cells(vtrace *vt, const int lo[3], const int hi[3], float t0, float t1)
{
    dda g;
    dda_start(vt, 0, lo, hi, t0, t1, &g);
    for (;;) {
        dda_exit(&g, t1);
        if (g.texit >= g.tm) {
            const int c[3] = {g.i[0], g.i[1], g.i[2]}; /* a copy to point at: g stays in registers */
            float v[8];
            mip_corners(vt, c, v);
            float mn = v[0], mx = v[0];
            for (int k = 1; k < 8; k++) {
                mn = v[k] < mn ? v[k] : mn;
                mx = v[k] > mx ? v[k] : mx;
            }
            if (mx > vt->best && mx >= vt->prune) {
                float p0[3], p1[3];
                for (int k = 0; k < 3; k++) {
                    p0[k] = vt->o[k] + vt->d[k] * g.tm - (float)c[k];
                    p1[k] = vt->o[k] + vt->d[k] * g.texit - (float)c[k];
                }
                float ub = cell_box_max(v, p0, p1) + 1e-4f * ((mx - mn) + fabsf(mx) + 1.0f);
                if (ub > vt->best && ub >= vt->prune && visit_cell(vt, c, g.tm, g.texit)) return 1;
            }
        }
        if (!dda_step(vt, &g, lo, hi, t1)) return 0;
    }
}

/* Exact MIP with max-bound culling. Pass 1 (mip_collect) finds the blocks
 * and a value L the ray reaches; pass 2 visits the blocks front to back,
 * skipping every block and cell whose max is below min(L, stop) less a
 * margin for rounding (they cannot hold the maximum, nor the first value
 * at or above stop), as well as those that cannot beat the running max.
 * Every cell that can hold the result is visited in the same order as a
 * plain walk, so the value and its place are those of the plain walk. */
static void mip_run(vtrace *vt, float t0, float t1)
{
    const rtrt_volume *v = vt->v;
    mip_list ml;
    ml.n = ml.full = 0;
    ml.lower = -INFINITY;
    ml.use_lower = !v->has_nan;
    /* sample values and block minima lie in [vmin, vmax] */
    ml.margin = 1e-3 * ((double)v->vmax - v->vmin) + 1e-5 * fmax(fabs(v->vmin), fabs(v->vmax));
    int top = LEVELS - 1;
    mip_collect(vt, top, vt->lo[top], vt->hi[top], t0, t1, &ml);
    if (ml.use_lower && ml.lower > -INFINITY) vt->prune = (ml.lower < vt->stop ? ml.lower : vt->stop) - ml.margin;
    if (ml.full) {
        walk(vt, top, vt->lo[top], vt->hi[top], t0, t1);
        return;
    }
    for (int k = 0; k < ml.n; k++) {
        const mip_block *b = &ml.b[k];
        if (!(b->mx > vt->best && b->mx >= vt->prune)) continue;
        int clo[3], chi[3];
        child_range(vt, 1, b->i, clo, chi);
        if (mip_cells(vt, clo, chi, b->t0, b->t1)) return;
    }
}

/* The one place a world ray meets a volume: the ray in voxel coordinates
 * (voxel (i,j,k) at integer i,j,k) with the same parameter t, so every hit
 * distance stays in world units; and the part [*tn, *tf] of it inside the
 * volume and the clip box, with the voxel-space box clo..chi the walk is
 * limited to. Every mode (isosurface, MIP, and any later one) enters the
 * volume through here. Axis-aligned volumes (vi->oblique = 0) divide by
 * the spacing per axis as rtrt always has; oblique, flipped or permuted
 * ones apply the inverse matrix, and the world clip box is cut in world
 * space. Returns 0 if the ray misses. */
/* The body, inline: vtrace_begin takes 1 / d from it (inv_out) rather
 * than dividing again (per-ray divisions were most of the set-up's cost). */
__attribute__((always_inline)) static inline int ray_to_voxel(const volume_instance *vi, const rtrt_volume_style *st,
                                                              const ray *r, float o[3], float d[3], float clo[3],
                                                              float chi[3], float *tn_out, float *tf_out,
                                                              float *inv_out)
{
    const rtrt_volume *v = vi->vol;
    float org[3] = {vi->origin.x, vi->origin.y, vi->origin.z};
    float ro[3] = {r->o.x, r->o.y, r->o.z}, rd[3] = {r->d.x, r->d.y, r->d.z};
    float lo_w[3] = {st->clip_lo.x, st->clip_lo.y, st->clip_lo.z}, hi_w[3] = {st->clip_hi.x, st->clip_hi.y, st->clip_hi.z};
    float tn = r->tmin, tf = r->tmax;
    if (vi->oblique) {
        float rel[3] = {ro[0] - org[0], ro[1] - org[1], ro[2] - org[2]};
        for (int a = 0; a < 3; a++) {
            o[a] = vi->inv[a][0] * rel[0] + vi->inv[a][1] * rel[1] + vi->inv[a][2] * rel[2];
            d[a] = vi->inv[a][0] * rd[0] + vi->inv[a][1] * rd[1] + vi->inv[a][2] * rd[2];
            clo[a] = 0.0f;
            chi[a] = (float)(v->dims[a] - 1);
        }
        if (st->clip_enabled) {
            /* the world clip box: cut the ray in world space (exact), and
             * bound the walk by the box's corners in voxel space */
            float bl[3] = {INFINITY, INFINITY, INFINITY}, bh[3] = {-INFINITY, -INFINITY, -INFINITY};
            for (int k = 0; k < 8; k++) {
                float w[3] = {((k & 1) ? hi_w[0] : lo_w[0]) - org[0], ((k & 2) ? hi_w[1] : lo_w[1]) - org[1],
                              ((k & 4) ? hi_w[2] : lo_w[2]) - org[2]};
                for (int a = 0; a < 3; a++) {
                    float p = vi->inv[a][0] * w[0] + vi->inv[a][1] * w[1] + vi->inv[a][2] * w[2];
                    bl[a] = p < bl[a] ? p : bl[a];
                    bh[a] = p > bh[a] ? p : bh[a];
                }
            }
            for (int a = 0; a < 3; a++) {
                clo[a] = bl[a] > clo[a] ? bl[a] : clo[a];
                chi[a] = bh[a] < chi[a] ? bh[a] : chi[a];
                if (!(clo[a] < chi[a])) return 0;
                if (!(lo_w[a] < hi_w[a])) return 0;
                if (rd[a] == 0.0f) {
                    if (ro[a] < lo_w[a] || ro[a] > hi_w[a]) return 0;
                    continue;
                }
                float inv = 1.0f / rd[a];
                float ta = (lo_w[a] - ro[a]) * inv, tb = (hi_w[a] - ro[a]) * inv;
                if (ta > tb) {
                    float t = ta;
                    ta = tb;
                    tb = t;
                }
                tn = ta > tn ? ta : tn;
                tf = tb < tf ? tb : tf;
            }
        }
    } else {
        float sp[3] = {v->spacing.x, v->spacing.y, v->spacing.z};
        for (int a = 0; a < 3; a++) {
            o[a] = (ro[a] - org[a]) / sp[a];
            d[a] = rd[a] / sp[a];
            clo[a] = 0.0f;
            chi[a] = (float)(v->dims[a] - 1);
            if (st->clip_enabled) {
                float l = (lo_w[a] - org[a]) / sp[a], h = (hi_w[a] - org[a]) / sp[a];
                clo[a] = l > clo[a] ? l : clo[a];
                chi[a] = h < chi[a] ? h : chi[a];
                if (!(clo[a] < chi[a])) return 0;
            }
        }
    }
    for (int a = 0; a < 3; a++) {
        float inv = 1.0f / d[a];
        if (inv_out) inv_out[a] = inv;
        float ta = (clo[a] - o[a]) * inv, tb = (chi[a] - o[a]) * inv;
        if (ta > tb) {
            float t = ta;
            ta = tb;
            tb = t;
        }
        if (d[a] == 0.0f) {
            if (o[a] < clo[a] || o[a] > chi[a]) return 0;
            continue;
        }
        tn = ta > tn ? ta : tn;
        tf = tb < tf ? tb : tf;
    }
    if (!(tn <= tf)) return 0;
    *tn_out = tn;
    *tf_out = tf;
    return 1;
}

int volume_ray_to_voxel(const volume_instance *vi, const rtrt_volume_style *st, const ray *r, float o[3], float d[3],
                        float clo[3], float chi[3], float *tn_out, float *tf_out)
{
    return ray_to_voxel(vi, st, r, o, d, clo, chi, tn_out, tf_out, NULL);
}

/* A true value (isovalue, window) in the stored units the voxels and the
 * macrocells hold: one conversion per ray instead of one per voxel. */
static inline float to_stored(const rtrt_volume *v, float value)
{
    return v->vscale == 1.0f && v->voffset == 0.0f ? value : (value - v->voffset) / v->vscale;
}

/* Sets up the voxel-space ray and clip ranges; returns 0 if the ray misses. */
static int vtrace_begin(vtrace *vt, const volume_instance *vi, const rtrt_volume_style *st, const ray *r, int mode,
                        float *t0, float *t1)
{
    const rtrt_volume *v = volume_step(vi->vol, st->time);
    vt->v = v;
    vt->mode = mode;
    vt->iso_n = 0;
    vt->neg = 0;
    if (mode != TRACE_MIP)
        for (int k = 0; k < st->iso_count; k++) {
            if (mode == TRACE_OCCLUSION && st->iso_opacity[k] < 1.0f) continue;
            vt->iso[vt->iso_n] = to_stored(vi->vol, st->iso[k]);
            vt->iso_id[vt->iso_n++] = k;
        }
    if (mode != TRACE_MIP && vt->iso_n == 0) return 0;
    float clo[3], chi[3], tn, tf;
    if (!ray_to_voxel(vi, st, r, vt->o, vt->d, clo, chi, &tn, &tf, vt->inv_d)) return 0;
    vt->cells_per_block[0] = 1;
    vt->shift[0] = 0;
    for (int l = 0; l < MACRO_LEVELS; l++) {
        vt->cells_per_block[l + 1] = v->macro[l].cells_per_block;
        vt->shift[l + 1] = v->macro[l].shift;
    }
    float dmax = maxf(fabsf(vt->d[0]), maxf(fabsf(vt->d[1]), fabsf(vt->d[2])));
    /* one division a ray: block edges are powers of two, so 1 / bs is exact
     * and (1e-3 bs) / dmax = bs (1e-3 / dmax) bit for bit (scaling by a
     * power of two commutes with rounding; a nudge below 1e-38 would not) */
    float q = 1e-3f / dmax;
    for (int l = 0; l < LEVELS; l++) {
        float bs = (float)vt->cells_per_block[l];
        union { uint32_t u; float f; } inv = {(uint32_t)(127 - vt->shift[l]) << 23};
        vt->inv_bs[l] = inv.f;
        vt->nudge[l] = bs * q;
    }
    for (int a = 0; a < 3; a++) {
        int cl = (int)floorf(clo[a]), ch = (int)ceilf(chi[a]) - 1;
        if (cl < 0) cl = 0;
        if (ch > v->dims[a] - 2) ch = v->dims[a] - 2;
        if (ch < cl) ch = cl;
        for (int l = 0; l < LEVELS; l++) {
            /* block edges are powers of two: shifts, not divisions, per ray */
            vt->lo[l][a] = cl >> vt->shift[l];
            vt->hi[l][a] = ch >> vt->shift[l];
        }
    }
    *t0 = tn;
    *t1 = tf;
    return 1;
}

int volume_ray_voxel_span(const volume_instance *vi, const rtrt_volume_style *st, const ray *r, float o[3], float d[3],
                          float *t0, float *t1)
{
    /* what vtrace_begin finds for MIP, without the walk's set-up (slices
     * ask this once a pixel: the set-up was an eighth of a slice frame) */
    float clo[3], chi[3];
    return volume_ray_to_voxel(vi, st, r, o, d, clo, chi, t0, t1);
}

static int vtrace_run(vtrace *vt, const rtrt_volume_style *st, float t0, float t1)
{
    int top = st->no_macrocells ? 0 : LEVELS - 1;
    return walk(vt, top, vt->lo[top], vt->hi[top], t0, t1);
}

/* MIP along r: the value and where it is first reached. cull = 0 walks
 * the hierarchy without MIP's first pass (volume_mip_reference). */
static int mip_trace(const volume_instance *vi, const rtrt_volume_style *st, ray *r, hit *h, uint32_t ref, int cull)
{
    vtrace vt;
    float t0, t1;
    if (!vtrace_begin(&vt, vi, st, r, TRACE_MIP, &t0, &t1)) return 0;
    const rtrt_volume *v = vt.v;
    /* MIP compares w = sign(scale) * stored, which grows with the true
     * value: true = |scale| * w + offset. Unscaled, w is the stored value
     * and every conversion below is exact. */
    float sc = vi->vol->vscale, off = vi->vol->voffset;
    vt.neg = sc < 0.0f;
    float asc = fabsf(sc);
    int unscaled = sc == 1.0f && off == 0.0f;
    float wlo = unscaled ? st->window_lo : (st->window_lo - off) / asc;
    float whi = unscaled ? st->window_hi : (st->window_hi - off) / asc;
    float wmax = vt.neg ? -v->vmin : v->vmax;
    /* Only the windowed value is shown: anything at or below window_lo is
     * black and anything at or above window_hi is white. Starting the
     * bound at window_lo and stopping at window_hi changes no pixel, and
     * lets branch-and-bound skip every block that would show black. */
    vt.best = wlo;
    vt.best_t = t0;
    vt.stop = wmax < whi ? wmax : whi;
    vt.prune = -INFINITY;
    if (st->no_macrocells || !cull)
        vtrace_run(&vt, st, t0, t1);
    else
        mip_run(&vt, t0, t1);
    float t = (float)vt.best_t;
    if (!(t > r->tmin && t < r->tmax)) t = t0 > r->tmin ? t0 : r->tmin;
    h->t = t;
    h->u = unscaled ? (float)vt.best : (float)(asc * vt.best + off); /* true value: volume_surface windows it */
    h->v = 0.0f;
    h->prim = ref;
    h->sub = -1;
    h->n = v3_neg(r->d);
    r->tmax = t;
    return 1;
}

int volume_mip_reference(const volume_instance *vi, const rtrt_volume_style *st, ray *r, hit *h)
{
    return mip_trace(vi, st, r, h, 0, 0);
}

int volume_intersect(const volume_instance *vi, const rtrt_volume_style *st, ray *r, hit *h, uint32_t ref)
{
    if (st->mode == RTRT_VOLUME_MIP) return mip_trace(vi, st, r, h, ref, 1);
    if (st->mode == RTRT_VOLUME_DVR) return volume_dvr_intersect(vi, st, r, h, ref);
    if (st->mode == RTRT_VOLUME_SLICE) return volume_slice_intersect(vi, st, r, h, ref);
    vtrace vt;
    float t0, t1;
    if (!vtrace_begin(&vt, vi, st, r, TRACE_FIRST_HIT, &t0, &t1)) return 0;
    const rtrt_volume *v = vt.v;
    if (!iso_run(&vt, st, t0, t1)) return 0;
    if (!(vt.t > r->tmin && vt.t < r->tmax)) return 0;
    float c[8], g[3];
    volume_cell_corners(v, vt.cell[0], vt.cell[1], vt.cell[2], c);
    cell_gradient(c, vt.local[0], vt.local[1], vt.local[2], g);
    /* a negative value scale turns the true value's gradient around */
    if (vi->vol->vscale < 0.0f) g[0] = -g[0], g[1] = -g[1], g[2] = -g[2];
    vec3 n;
    if (vi->oblique) {
        /* chain rule to world space: voxel = inv * (world - origin), so the
         * world gradient is inv^T times the voxel one */
        float w[3];
        for (int j = 0; j < 3; j++) w[j] = vi->inv[0][j] * g[0] + vi->inv[1][j] * g[1] + vi->inv[2][j] * g[2];
        n = v3_norm(v3(w[0], w[1], w[2]));
    } else {
        /* chain rule to world space: voxel coordinate = world / spacing */
        const rtrt_volume *p = vi->vol;
        n = v3_norm(v3(g[0] / p->spacing.x, g[1] / p->spacing.y, g[2] / p->spacing.z));
    }
    if (!(v3_dot(n, n) > 0.5f)) n = v3_neg(r->d);
    h->t = vt.t;
    h->u = h->v = 0.0f;
    h->prim = ref;
    h->sub = vt.which;
    h->n = n;
    r->tmax = vt.t;
    return 1;
}

int volume_occluded(const volume_instance *vi, const rtrt_volume_style *st, const ray *r)
{
    /* a projection casts no shadow; nor, here, do DVR and slices */
    if (st->mode != RTRT_VOLUME_ISOSURFACE) return 0;
    vtrace vt;
    float t0, t1;
    if (!vtrace_begin(&vt, vi, st, r, TRACE_OCCLUSION, &t0, &t1)) return 0;
    return iso_run(&vt, st, t0, t1) && vt.t > r->tmin && vt.t < r->tmax;
}

void volume_surface(const volume_instance *vi, const rtrt_volume_style *st, const hit *h, surface *sf)
{
    (void)vi;
    sf->n = h->n;
    if (h->sub < 0) { /* MIP, slice (DVR is composited by the shader) */
        volume_value_surface(st, h, sf);
        return;
    }
    rtrt_vec3 col = st->iso_color[h->sub];
    if (col.x == 0.0f && col.y == 0.0f && col.z == 0.0f) col = (rtrt_vec3){0.85f, 0.8f, 0.72f};
    sf->m = (rtrt_material){RTRT_MATERIAL_PHONG, col, {0.25f, 0.25f, 0.25f}, 24.0f};
    sf->emissive = 0;
    sf->opacity = st->iso_opacity[h->sub];
}
