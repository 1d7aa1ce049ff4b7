/* volume_trace.h — the walk a ray takes through a volume's macrocell
 * hierarchy, shared by the isosurface code (volume_trace.c) and MIP
 * (volume_mip.c): the per-ray state, the register-held 3D-DDA, the block
 * ranges, and the walk itself. Internal to src/volume/. The DDA and the
 * range lookups are inline here because both files run them in their
 * innermost loops. */
#ifndef RTRT_VOLUME_TRACE_H
#define RTRT_VOLUME_TRACE_H

#include "volume.h"
#include "volume_cellmask.h"

enum { TRACE_FIRST_HIT, TRACE_OCCLUSION, TRACE_MIP };

#define LEVELS (MACRO_LEVELS + 1) /* level 0: cells; level l+1: macrocell level l */

/* The voxels as the 8-wide sampled MIP reads them (volume_mip8.c): the
 * element offset of coordinate i along axis a is (i >> 2) * stride[a] +
 * (i & 3) * 4^a in bricks, i * stride[a] without (volume_alloc's tables,
 * as strides: a gather needs no table load); safe: the largest element
 * offset a 4-byte gather may start at. */
typedef struct mip_layout {
    const void *data;
    rtrt_voxel_type type;
    int bricked;
    int stride[3];
    int safe;
    /* the lowest macrocells (vtrace.sblocks): bmax, the max of block 0 in
     * MIP's units, 2 floats a block (negated under vtrace.neg) */
    const float *bmax;
    int bdims[2], bshift;
} mip_layout;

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
    /* the frame's cell masks for exactly these isovalues, or NULL: test
     * each cell's corners (volume_cellmask.h) */
    const volume_cellmask *cm;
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
    /* sampled MIP (rtrt_scene_set_volume_mip_step > 0): samples at t_base + k * sdt, k >= 0,
     * t <= t_end; sblocks: a sample whose lowest macrocell's max is not
     * above the running max is passed over without its corners */
    double t_base, sdt, t_end;
    int sblocks;
    mip_layout ly;
} vtrace;

/* A cell's corners in the units MIP compares (see vtrace.neg). */
__attribute__((always_inline)) static inline void mip_corners(const vtrace *vt, const int c[3], float v[8])
{
    volume_cell_corners(vt->v, c[0], c[1], c[2], v);
    if (vt->neg)
        for (int k = 0; k < 8; k++) v[k] = -v[k];
}

static inline const float *block_minmax(const vtrace *vt, int level, const int i[3])
{
    const macro_level *L = &vt->v->macro[level - 1];
    return L->minmax + 2 * ((size_t)i[0] + (size_t)L->dims[0] * ((size_t)i[1] + (size_t)L->dims[1] * i[2]));
}

/* A block's range in MIP's units (see vtrace.neg). */
static inline void mip_block_range(const vtrace *vt, int level, const int i[3], float mm[2])
{
    const float *r = block_minmax(vt, level, i);
    mm[0] = vt->neg ? -r[1] : r[0];
    mm[1] = vt->neg ? -r[0] : r[1];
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
        /* (int)floorf(q) clamped to [lo, hi], without floorf (a libm-free
         * but 10-instruction emulation on baseline x86-64, 3 per start and
         * a start per block entered): lo >= 0, so on [lo, hi + 1) floor is
         * truncation; below lo (and NaN) it is lo; above, hi, except from
         * 2^31 on, where the old conversion gave INT_MIN and so lo */
        float q = p * inv_bs;
        int k;
        if (!(q >= (float)lo[a])) k = lo[a];
        else if (q < (float)(hi[a] + 1)) k = (int)q;
        else k = q < 2147483648.0f ? hi[a] : lo[a];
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
static inline void child_range(const vtrace *vt, int level, const int i[3], int clo[3], int chi[3])
{
    int ratio = 1 << (vt->shift[level] - vt->shift[level - 1]);
    for (int a = 0; a < 3; a++) {
        clo[a] = i[a] * ratio;
        chi[a] = clo[a] + ratio - 1;
        if (clo[a] < vt->lo[level - 1][a]) clo[a] = vt->lo[level - 1][a];
        if (chi[a] > vt->hi[level - 1][a]) chi[a] = vt->hi[level - 1][a];
    }
}


/* The sampled MIP's samples k0..k1 of vt in order: the first that beats
 * the running max raises it; a sample whose corners' max is not above the
 * running max does not count (so a block below it needs no look). Returns
 * 1 to stop (vt->stop reached). march8: 8 samples at a time with AVX2
 * (volume_mip8.c), bit for bit march1's result (volume_mip.c), which it
 * falls back on. */
int volume_mip_march1(vtrace *vt, long k0, long k1);
int volume_mip_march8(vtrace *vt, long k0, long k1);

/* The exact MIP's cells in pass-2 order (volume_mip.c, mip_run), queued so
 * that their bounds are taken 8 at a time: cell c[0..2][i] between ray
 * parameters t0[i] and t1[i]. Room past MIP_CELLQ pads a last, partial
 * batch; mip_flush compacts the queue while it holds more than
 * MIP_CELLQ - 32, leaving room for the next blocks' cells (at most 10 a
 * block). */
enum { MIP_CELLQ = 128 };
typedef struct mip_cellq {
    int k, n; /* the cells k..n-1 wait */
    int c[3][MIP_CELLQ + 8];
    float t0[MIP_CELLQ + 8], t1[MIP_CELLQ + 8];
    /* the mask's float thresholds (at most the doubles), and the running
     * max they were taken at */
    double fbest_of;
    float fbest, fprune;
} mip_cellq;
/* Cells k..k+7 of q (volume_mip8.c, with AVX2): their corners' max and
 * segment bound (mx, ub: mip_cells' bits) and the lanes where both pass
 * best and prune; -1 to take the scalar cells (past the voxels' end, or
 * a build without AVX2). */
int volume_mip_bound8(const vtrace *vt, const mip_cellq *q, int k, float best, float prune, float mx[8], float ub[8]);
/* The largest trilinear value at 8 ray parameters t inside the clip range
 * into *out (MIP's first pass, volume_mip8.c); -1 to take the scalar
 * samples. */
int volume_mip_sample8(const vtrace *vt, const float t[8], float *out);
/* cell_cubic's coefficients, bit for bit, with AVX2 (volume_mip8.c): the
 * exact MIP's cells, and the AVX2 isosurface walk's (volume_iso_avx2.c). */
void volume_mip_cubic(const float c[8], const double a[3], const double b[3], double coef[4]);

/* Sets up the voxel-space ray and clip ranges for mode; returns 0 if the
 * ray misses (volume_trace.c). */
int vtrace_begin(vtrace *vt, const volume_instance *vi, const rtrt_volume_style *st, const ray *r, int mode, float *t0,
                 float *t1);
/* The isosurface walk from the top (volume_iso_walk.h): the first hit of
 * vt's isovalues between t0 and t1 into vt->t, vt->which, vt->cell and
 * vt->local; 0 if none. Built for any CPU (volume_iso.c) and with AVX2
 * (volume_iso_avx2.c, called only where the CPU has it); same hits. */
int volume_iso_run_base(vtrace *vt, int no_macrocells, float t0, float t1);
int volume_iso_run_avx2(vtrace *vt, int no_macrocells, float t0, float t1);
/* Tests: off, every isosurface ray takes the baseline build of the walk;
 * returns whether the AVX2 one exists here (volume_trace.c). */
int volume_iso_set_simd(int on);
/* MIP along r (volume_mip.c): the value and where it is first reached. */
int volume_mip_intersect(const volume_instance *vi, const rtrt_volume_style *st, ray *r, hit *h, uint32_t ref);

#endif
