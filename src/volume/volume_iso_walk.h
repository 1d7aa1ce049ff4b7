/* volume_iso_walk.h — the isosurface walk (first hit and occlusion), as
 * static functions included by two files: volume_iso.c builds it for any
 * x86-64 (or other) CPU, volume_iso_avx2.c with AVX2 (-mavx2, no FMA, no
 * contraction: each float and double operation rounds as in the baseline
 * build, so both give the same hits bit for bit; the AVX2 build gains from
 * VEX three-operand code, SSE4.1 rounding and more registers, not from
 * other arithmetic). volume_trace.c picks one at run time. ISO_NAME(x)
 * names this copy's entry point. Internal to src/volume/. */
#ifndef ISO_NAME
#error "define ISO_NAME(x) before including volume_iso_walk.h"
#endif

#include <float.h>

/* The cubic's coefficients: cell_cubic, or in the AVX2 build its AVX2
 * twin (volume_mip8.c), which gives the same bits (4 terms a corner in one
 * vector, added in cell_cubic's order). */
#ifndef ISO_CUBIC
#define ISO_CUBIC cell_cubic
#endif

#include "cell.h"
#include "volume_trace.h"

static int iso_in_range(const vtrace *vt, float mn, float mx)
{
    for (int k = 0; k < vt->iso_n; k++)
        if (vt->iso[k] >= mn && vt->iso[k] <= mx) return 1;
    return 0;
}

/* ---- isosurfaces (first hit and occlusion) ----
 * The nested DDA (volume_trace.h) specialised: one function per level (the
 * level, its block edge and its range table are constants, the range test
 * is inline), blocks skipped whose [min, max] holds no isovalue, and a cell
 * test that rejects, before the cubic, the cells whose corners bracket an
 * isovalue but whose segment cannot reach it (two thirds of the cells the
 * corner test lets through on the MRI). Until 0.8.0 one generic walk served
 * isosurfaces and MIP; these functions keep its blocks, its order and its
 * float and double operations, so the same hits bit for bit. */
_Static_assert(MACRO_LEVELS == 2, "iso_walk has one function per level");
_Static_assert(MACRO_RATIO == 4, "a cell's bit in its level-0 block's mask is its coordinates' low 2 bits");

__attribute__((always_inline)) static inline int iso_hit_range(const vtrace *vt, float mn, float mx)
{
    if (vt->iso_n == 1) return vt->iso[0] >= mn && vt->iso[0] <= mx;
    return iso_in_range(vt, mn, mx);
}

/* One cell for the isosurface modes, with the segment's box bound:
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
    ISO_CUBIC(v, a, b, coef);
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

static int iso_cells(vtrace *vt, const int lo[3], const int hi[3], float t0, float t1, uint64_t mask);
static int iso_blocks1(vtrace *vt, const int lo[3], const int hi[3], float t0, float t1);

/* The walk at a constant level (0: cells, those of mask only: bit
 * x + 4 y + 16 z for cell (x, y, z) of the block, volume_cellmask.h). */
__attribute__((always_inline)) static inline int iso_walk(vtrace *vt, int level, const int lo[3], const int hi[3],
                                                          float t0, float t1, uint64_t mask)
{
    dda g;
    dda_start(vt, level, lo, hi, t0, t1, &g);
    /* the block's range, followed from step to step (an add of the
     * stepped axis's stride, not the index's two multiplies a block) */
    const macro_level *L = level > 0 ? &vt->v->macro[level - 1] : NULL;
    const float *mm = NULL;
    ptrdiff_t st[3] = {0, 0, 0}; /* written once, read by the axis: no branch on it */
    if (level > 0) {
        mm = L->minmax + 2 * ((size_t)g.i[0] + (size_t)L->dims[0] * ((size_t)g.i[1] + (size_t)L->dims[1] * g.i[2]));
        st[0] = g.s0 * (ptrdiff_t)2, st[1] = g.s1 * (ptrdiff_t)2 * L->dims[0];
        st[2] = g.s2 * (ptrdiff_t)2 * L->dims[0] * L->dims[1];
    }
    for (;;) {
        dda_exit(&g, t1);
        if (g.texit >= g.tm) {
            const int c[3] = {g.i[0], g.i[1], g.i[2]}; /* a copy to point at: g stays in registers */
            if (level == 0) {
                unsigned bit = (unsigned)(c[0] & 3) | (unsigned)(c[1] & 3) << 2 | (unsigned)(c[2] & 3) << 4;
                if ((mask >> bit & 1u) && iso_visit_cell(vt, c, g.tm, g.texit)) return 1;
            } else if (iso_hit_range(vt, mm[0], mm[1])) {
                /* a level-0 block's cells that hold an isovalue (all of them without masks) */
                uint64_t cells = level == 1 && vt->cm ? volume_cellmask_bits(vt->cm, (size_t)(mm - L->minmax) / 2) : ~0ull;
                int clo[3], chi[3];
                child_range(vt, level, c, clo, chi);
                if (cells && (level == 1 ? iso_cells(vt, clo, chi, g.tm, g.texit, cells)
                                         : iso_blocks1(vt, clo, chi, g.tm, g.texit)))
                    return 1;
            }
        }
        int axis = g.axis;
        if (!dda_step(vt, &g, lo, hi, t1)) return 0;
        if (level > 0) mm += st[axis];
    }
}

static int iso_cells(vtrace *vt, const int lo[3], const int hi[3], float t0, float t1, uint64_t mask)
{
    return iso_walk(vt, 0, lo, hi, t0, t1, mask);
}
static int iso_blocks1(vtrace *vt, const int lo[3], const int hi[3], float t0, float t1)
{
    return iso_walk(vt, 1, lo, hi, t0, t1, 0);
}
static int iso_blocks2(vtrace *vt, const int lo[3], const int hi[3], float t0, float t1)
{
    return iso_walk(vt, 2, lo, hi, t0, t1, 0);
}


/* The isosurface walk from the top (or over every cell: no_macrocells). */
int ISO_NAME(run)(vtrace *vt, int no_macrocells, float t0, float t1)
{
    if (no_macrocells) return iso_cells(vt, vt->lo[0], vt->hi[0], t0, t1, ~0ull);
    return iso_blocks2(vt, vt->lo[LEVELS - 1], vt->hi[LEVELS - 1], t0, t1);
}
