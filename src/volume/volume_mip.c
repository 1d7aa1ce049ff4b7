/* volume_mip.c — maximum-intensity projection: the largest value of the
 * trilinear interpolant along the ray, exactly (the cubic's maximum per
 * cell), found by branch-and-bound over the macrocell hierarchy: blocks
 * whose max cannot beat the best value so far, or lies below a value the
 * ray is known to reach, are skipped. */
#include <limits.h>
#include <math.h>
#include <stdatomic.h>
#include <stdlib.h>


#include "cell.h"
#include "volume_trace.h"

/* MIP's first pass: the lowest macrocell blocks the ray crosses, in the
 * order the walk would visit them, and a lower bound of the ray's maximum.
 * Every point of a block's cells is a convex combination of the block's
 * voxels, so the largest block minimum along the ray is a value the ray
 * certainly reaches (no NaN voxels: then a cell's value can be NaN). */
typedef struct mip_block {
    int i[3];
    float t0, t1, mx;
} mip_block;
enum { MIP_BLOCKS = 1024, MIP_SAMPLES = 256 };
typedef struct mip_list {
    int n, full;
    int use_lower;  /* the volume has no NaN: lower bounds the ray's max */
    float lower;
    double margin;  /* rounding slack below lower */
    /* with the 8-wide samples: the ray parameters still to sample (the
     * middles of blocks met above lower), taken after the walk */
    int defer, ns;
    float st[MIP_SAMPLES + 8];
    mip_block b[MIP_BLOCKS];
} mip_list;

/* An empty list for a ray through v: no L yet (none at all where v holds
 * NaN, whose comparisons would hide a maximum), and the rounding margin
 * below L (sample values and block minima lie in [vmin, vmax]). */
static void mip_list_init(mip_list *ml, const rtrt_volume *v)
{
    ml->n = ml->full = 0;
    ml->defer = ml->ns = 0;
    ml->lower = -INFINITY;
    ml->use_lower = !v->has_nan;
    ml->margin = 1e-3 * ((double)v->vmax - v->vmin) + 1e-5 * fmax(fabs(v->vmin), fabs(v->vmax));
}

/* Raises ml->lower to the value at ray parameter t, where t lies in the
 * clip range (it is skipped if rounding puts it off by more than 1e-3 cell). */
static void mip_sample(const vtrace *vt, float t, mip_list *ml)
{
    int c[3];
    float l[3];
    for (int a = 0; a < 3; a++) {
        float p = vt->o[a] + vt->d[a] * t;
        /* (int)floorf(p) clamped to [lo, hi] without floorf (a libm call on
         * baseline x86-64), as dda_start: lo >= 0, so on [lo, hi + 1) floor
         * is truncation; below lo (and NaN) it is lo; above, hi (NaN then
         * fails the test on l below either way) */
        int lo = vt->lo[0][a], hi = vt->hi[0][a], k;
        if (!(p >= (float)lo)) k = lo;
        else if (p < (float)(hi + 1)) k = (int)p;
        else k = hi;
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
            if (level == 1 && g.texit > g.tm && mm[1] > ml->lower) {
                float t = 0.5f * (g.tm + g.texit);
                if (!ml->defer) mip_sample(vt, t, ml);
                else if (ml->ns < MIP_SAMPLES) ml->st[ml->ns++] = t;
            }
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

/* The exact maximum of the trilinear interpolant of cell c (corners v)
 * along the ray between t0 and t1, and where (in ray parameter past t0):
 * the same operations for mip_visit_cell and mip_cells, so
 * the culled passes and the plain walk agree bit for bit (C11
 * without extensions: no contraction into FMA). */
__attribute__((always_inline)) static inline double mip_cell_value(const vtrace *vt, const int c[3], const float v[8],
                                                                   float t0, float t1, double *at, int wide)
{
    double a[3], b[3], coef[4];
    for (int k = 0; k < 3; k++) {
        a[k] = (double)vt->o[k] + (double)vt->d[k] * t0 - c[k];
        b[k] = vt->d[k];
    }
    if (wide) /* the 8-wide passes: the same coefficients with AVX2 */
        volume_mip_cubic(v, a, b, coef);
    else
        cell_cubic(v, a, b, coef);
    return cell_max(coef, 0.0, (double)t1 - t0, at);
}

/* One cell between t0 and t1: the exact maximum of its cubic along the
 * ray, kept if it beats the best so far. Returns 1 to stop (stop reached). */
static int mip_visit_cell(vtrace *vt, const int c[3], float t0, float t1)
{
    float v[8];
    mip_corners(vt, c, v);
    float mx = v[0];
    for (int k = 1; k < 8; k++) mx = v[k] > mx ? v[k] : mx;
    if (mx <= vt->best || mx < vt->prune) return 0;
    double at, m = mip_cell_value(vt, c, v, t0, t1, &at, 0);
    if (m > vt->best) {
        vt->best = m;
        vt->best_t = t0 + at;
    }
    return vt->best >= vt->stop;
}

/* The plain walk: 3D-DDA over the blocks [lo, hi] of one level between t0
 * and t1 front to back, into every block whose max can beat the best so
 * far, down to the cells (the reference the culled passes must equal).
 * Returns 1 to stop. */
static int mip_walk(vtrace *vt, int level, const int lo[3], const int hi[3], float t0, float t1)
{
    dda g;
    dda_start(vt, level, lo, hi, t0, t1, &g);
    for (;;) {
        dda_exit(&g, t1);
        if (g.texit >= g.tm) {
            const int c[3] = {g.i[0], g.i[1], g.i[2]}; /* a copy to point at: g stays in registers */
            if (level == 0) {
                if (mip_visit_cell(vt, c, g.tm, g.texit)) return 1;
            } else {
                float r[2];
                mip_block_range(vt, level, c, r);
                if (r[1] > vt->best && r[1] >= vt->prune) {
                    int clo[3], chi[3];
                    child_range(vt, level, c, clo, chi);
                    if (mip_walk(vt, level - 1, clo, chi, g.tm, g.texit)) return 1;
                }
            }
        }
        if (!dda_step(vt, &g, lo, hi, t1)) return 0;
    }
}

/* One cell c between t0 and t1 for MIP: visit_cell's work, with a bound
 * tighter than the corners' max before the cubic (the segment's box in
 * the cell: a multilinear function peaks at a corner of any box; the
 * slack covers float rounding). volume_mip_bound8 takes mx and ub with
 * these operations. Returns 1 to stop. */
static inline int mip_cell(vtrace *vt, const int c[3], float t0, float t1)
{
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
            p0[k] = vt->o[k] + vt->d[k] * t0 - (float)c[k];
            p1[k] = vt->o[k] + vt->d[k] * t1 - (float)c[k];
        }
        float ub = cell_box_max(v, p0, p1) + 1e-4f * ((mx - mn) + fabsf(mx) + 1.0f);
        if (ub > vt->best && ub >= vt->prune) {
            /* mip_visit_cell's work on the corners in hand */
            double at, m = mip_cell_value(vt, c, v, t0, t1, &at, 0);
            if (m > vt->best) {
                vt->best = m;
                vt->best_t = t0 + at;
            }
            if (vt->best >= vt->stop) return 1;
        }
    }
    return 0;
}

/* The cells [lo, hi] between t0 and t1 for MIP, one at a time (mip_cell).
 * q = NULL; else they are appended to q for the 8-wide bounds (mip_flush).
 * Returns 1 to stop. */
static int mip_cells(vtrace *vt, const int lo[3], const int hi[3], float t0, float t1, mip_cellq *q)
{
    dda g;
    dda_start(vt, 0, lo, hi, t0, t1, &g);
    for (;;) {
        dda_exit(&g, t1);
        if (g.texit >= g.tm) {
            if (q) {
                int n = q->n++;
                q->c[0][n] = g.i[0], q->c[1][n] = g.i[1], q->c[2][n] = g.i[2];
                q->t0[n] = g.tm, q->t1[n] = g.texit;
            } else {
                const int c[3] = {g.i[0], g.i[1], g.i[2]}; /* a copy to point at: g stays in registers */
                if (mip_cell(vt, c, g.tm, g.texit)) return 1;
            }
        }
        if (!dda_step(vt, &g, lo, hi, t1)) return 0;
    }
}

/* The largest float at most x: a float compares above (or at least) it
 * whenever it compares so with x, so the 8-wide mask lets through every
 * cell the double comparisons would. */
static float float_at_most(double x)
{
    float f = (float)x;
    return (double)f > x ? nextafterf(f, -INFINITY) : f;
}

/* The queued cells of q in order, 8 bounds at a time (all = 0: whole
 * batches only, the rest stays queued). A lane the mask drops fails
 * mip_cell's tests at the batch's starting max, and so at any later one
 * (the max only rises); the lanes it keeps take mip_cell's tests again
 * with the running max, in order, on the same bits. Returns 1 to stop. */
static int mip_flush(vtrace *vt, mip_cellq *q, int all)
{
    int k = q->k;
    for (; k + 8 <= q->n || (all && k < q->n); k += 8) {
        int n = q->n - k < 8 ? q->n - k : 8;
        for (int j = n; j < 8; j++) { /* pad with the batch's first cell */
            q->c[0][k + j] = q->c[0][k], q->c[1][k + j] = q->c[1][k], q->c[2][k + j] = q->c[2][k];
            q->t0[k + j] = q->t0[k], q->t1[k + j] = q->t1[k];
        }
        if (q->fbest_of != vt->best) q->fbest = float_at_most(q->fbest_of = vt->best);
        float mx[8], ub[8];
        int m = volume_mip_bound8(vt, q, k, q->fbest, q->fprune, mx, ub);
        if (m < 0) {
            for (int j = 0; j < n; j++) {
                const int c[3] = {q->c[0][k + j], q->c[1][k + j], q->c[2][k + j]};
                if (mip_cell(vt, c, q->t0[k + j], q->t1[k + j])) return 1;
            }
            continue;
        }
        for (unsigned b = (unsigned)m & ((1u << n) - 1); b; b &= b - 1) {
            int j = __builtin_ctz(b), i = k + j;
            if (!(mx[j] > vt->best && mx[j] >= vt->prune && ub[j] > vt->best && ub[j] >= vt->prune)) continue;
            const int c[3] = {q->c[0][i], q->c[1][i], q->c[2][i]};
            float v[8];
            mip_corners(vt, c, v);
            double at, mv = mip_cell_value(vt, c, v, q->t0[i], q->t1[i], &at, 1);
            if (mv > vt->best) {
                vt->best = mv;
                vt->best_t = q->t0[i] + at;
            }
            if (vt->best >= vt->stop) return 1;
        }
    }
    if (k >= q->n) {
        q->k = q->n = 0;
    } else if (q->n > MIP_CELLQ - 32) {
        /* room for what may come before the next flush: under 8 cells
         * left waiting, then a block's (at most 10 in a 4^3 block), twice */
        int rest = q->n - k;
        for (int j = 0; j < rest; j++) {
            q->c[0][j] = q->c[0][k + j], q->c[1][j] = q->c[1][k + j], q->c[2][j] = q->c[2][k + j];
            q->t0[j] = q->t0[k + j], q->t1[j] = q->t1[k + j];
        }
        q->k = 0, q->n = rest;
    } else {
        q->k = k;
    }
    return 0;
}

static _Atomic int mip_simd_off;
static int mip_layout_init(const rtrt_volume *v, int neg, mip_layout *ly);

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
    mip_list_init(&ml, v);
    int wide = volume_avx2() && !atomic_load_explicit(&mip_simd_off, memory_order_relaxed) &&
               mip_layout_init(v, vt->neg, &vt->ly);
    ml.defer = wide;
    int top = LEVELS - 1;
    mip_collect(vt, top, vt->lo[top], vt->hi[top], t0, t1, &ml);
    for (int k = 0; k < ml.ns; k += 8) {
        float *t = ml.st + k, m;
        for (int j = ml.ns - k; j < 8; j++) t[j] = t[0]; /* pad with the batch's first */
        if (volume_mip_sample8(vt, t, &m) == 0) {
            if (m > ml.lower) ml.lower = m;
        } else {
            for (int j = 0; j < 8 && k + j < ml.ns; j++) mip_sample(vt, t[j], &ml);
        }
    }
    if (ml.use_lower && ml.lower > -INFINITY) vt->prune = (ml.lower < vt->stop ? ml.lower : vt->stop) - ml.margin;
    if (ml.full) {
        mip_walk(vt, top, vt->lo[top], vt->hi[top], t0, t1);
        return;
    }
    mip_cellq q, *qp = wide ? &q : NULL;
    q.k = q.n = 0;
    q.fbest_of = vt->best;
    q.fbest = float_at_most(vt->best);
    q.fprune = float_at_most(vt->prune);
    for (int k = 0; k < ml.n; k++) {
        const mip_block *b = &ml.b[k];
        if (!(b->mx > vt->best && b->mx >= vt->prune)) continue;
        int clo[3], chi[3];
        child_range(vt, 1, b->i, clo, chi);
        if (mip_cells(vt, clo, chi, b->t0, b->t1, qp)) return;
        if (qp && qp->n - qp->k >= 8 && mip_flush(vt, qp, 0)) return;
    }
    if (qp) mip_flush(vt, qp, 1);
}

/* Sampled MIP (rtrt_scene_set_volume_mip_step > 0): the maximum of the
 * trilinear values at t_k = t_base + k * sdt, one fixed global spacing from
 * where the ray enters, so the value at t_k depends on k alone. Every
 * sample is a point of the ray, so the result never exceeds the exact MIP
 * (beyond float rounding in the sample's position). The samples are
 * marched in order, 8 at a time where the CPU has AVX2 (volume_mip8.c);
 * the macrocells cull per sample (a sample whose lowest block's max is not
 * above the running max needs no corners), not by a walk over the blocks:
 * at a step of a voxel a 4^3 block holds 4-7 samples, and the 3D-DDA and
 * its per-block set-up cost more than the batches they skip (measured:
 * 172 ms CPU a frame with the walk over the 32^3 blocks, 235 with the
 * walk down to the 4^3 ones, 141-151 with none). */

/* Off: every sampled MIP takes the scalar march (tests hold the 8-wide
 * one to it). */
int volume_mip_set_simd(int on)
{
    atomic_store(&mip_simd_off, !on);
    return volume_avx2();
}

/* Whether v's voxels suit the 8-wide march (a type the gathers read, 32-bit
 * offsets), and their layout: volume_alloc's offset tables as strides, and
 * the lowest macrocells' maxima in MIP's units. */
static int mip_layout_init(const rtrt_volume *v, int neg, mip_layout *ly)
{
    size_t es;
    switch (v->type) {
    case RTRT_VOXEL_U8:
    case RTRT_VOXEL_I8: es = 1; break;
    case RTRT_VOXEL_U16:
    case RTRT_VOXEL_I16: es = 2; break;
    case RTRT_VOXEL_F32: es = 4; break;
    default: return 0;
    }
    if (v->data_bytes < 4 || v->data_bytes / es > (size_t)INT_MAX) return 0;
    ly->data = v->data;
    ly->type = v->type;
    ly->bricked = v->bricked;
    for (int a = 0; a < 3; a++)
        ly->stride[a] = v->bricked ? (v->dims[a] > BRICK ? (int)v->offset[a][BRICK] : 0) : (int)v->offset[a][1];
    ly->safe = (int)((v->data_bytes - 4) / es);
    const macro_level *L0 = &v->macro[0];
    if ((size_t)L0->dims[0] * L0->dims[1] * L0->dims[2] > (size_t)INT_MAX / 2) return 0;
    ly->bmax = L0->minmax + (neg ? 0 : 1);
    ly->bdims[0] = L0->dims[0], ly->bdims[1] = L0->dims[1];
    ly->bshift = L0->shift;
    return 1;
}

/* One sample k: its trilinear value *f and an upper bound *mx of it, the
 * corners' max (*f left alone, and *mx the lowest block's max, where the
 * block's max is not above below: the sample cannot count), with the
 * 8-wide march's operations. */
static void mip_eval1(const vtrace *vt, long k, float below, float *f, float *mx)
{
    double t = vt->t_base + (double)k * vt->sdt;
    int c[3];
    float l[3];
    for (int a = 0; a < 3; a++) {
        float p = vt->o[a] + vt->d[a] * (float)t;
        int i = (int)floorf(p);
        i = i < vt->lo[0][a] ? vt->lo[0][a] : i > vt->hi[0][a] ? vt->hi[0][a] : i;
        c[a] = i;
        float fr = p - (float)i;
        l[a] = fr < 0.0f ? 0.0f : fr > 1.0f ? 1.0f : fr;
    }
    if (vt->sblocks) {
        const int s = vt->shift[1], b[3] = {c[0] >> s, c[1] >> s, c[2] >> s};
        float r[2];
        mip_block_range(vt, 1, b, r);
        if (!(r[1] > below)) {
            *mx = r[1];
            return;
        }
    }
    float cv[8];
    mip_corners(vt, c, cv);
    float m = cv[0];
    for (int j = 1; j < 8; j++) m = cv[j] > m ? cv[j] : m;
    *mx = m;
    /* trilinear weights are convex: the value is at most the corners' max */
    if (m > below) *f = cell_trilinear(cv, l[0], l[1], l[2]);
}

int volume_mip_march1(vtrace *vt, long k0, long k1)
{
    for (long k = k0; k <= k1; k++) {
        float f = 0.0f, mx, b = (float)vt->best;
        mip_eval1(vt, k, b, &f, &mx);
        if (mx > b && f > b) {
            vt->best = f;
            vt->best_t = vt->t_base + (double)k * vt->sdt;
            if (vt->best >= vt->stop) return 1;
        }
    }
    return 0;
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
    vt.sdt = 0.0;
    if (vi->mip_step > 0.0f) {
        /* the step is in voxels: in ray parameter, step / |d| (d in voxels per unit t) */
        float dl = sqrtf(vt.d[0] * vt.d[0] + vt.d[1] * vt.d[1] + vt.d[2] * vt.d[2]);
        vt.t_base = t0;
        vt.t_end = t1;
        vt.sdt = (double)vi->mip_step / dl;
        /* the last sample (t_k <= t_end) */
        long klast = (long)floor((vt.t_end - vt.t_base) / vt.sdt);
        vt.sblocks = !st->no_macrocells && cull;
        if (volume_avx2() && !atomic_load_explicit(&mip_simd_off, memory_order_relaxed) && klast < INT_MAX - 16 &&
            mip_layout_init(v, vt.neg, &vt.ly))
            volume_mip_march8(&vt, 0, klast);
        else
            volume_mip_march1(&vt, 0, klast);
    } else if (st->no_macrocells || !cull) {
        int top = st->no_macrocells ? 0 : LEVELS - 1;
        mip_walk(&vt, top, vt.lo[top], vt.hi[top], t0, t1);
    } else {
        mip_run(&vt, t0, t1);
    }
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

int volume_mip_intersect(const volume_instance *vi, const rtrt_volume_style *st, ray *r, hit *h, uint32_t ref)
{
    return mip_trace(vi, st, r, h, ref, 1);
}
