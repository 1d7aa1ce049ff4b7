/* tile_frustum.c — the tile kernel's frustum cull (tile_frustum.h). Built with
 * scene_trace8.c's flags (-mavx2) and called only where the scene traces
 * packets, so only on CPUs with AVX2; without an AVX2 compiler, the same
 * test box by box. */
#include "tile_frustum.h"

#include <math.h>

#if defined(__AVX2__)
#include <immintrin.h>
#endif

/* Whether every primary ray of the pixels [x0, x1) x [y0, y1), any jitter,
 * misses every box of the tree that scene_intersect_packet could open, so
 * that it would find no hit for any of them: then the tile is its miss
 * colour, with no ray made. A pinhole ray from the eye is t (fwd + sx right
 * + sy up), t >= 0; in the coordinates (a, b, c) of that basis its points
 * have b = sx a and c = sy a, so a box that lies wholly beyond one of the
 * tile's four side planes (b < sx_lo a, ...) or behind the eye (a < 0)
 * holds no point of any of its rays: the largest value of each plane's
 * linear function over the box (at the corner its signs pick) decides. The
 * root box, then the tree's children from the root down: a tile whose rays
 * reach no leaf box reaches no primitive. Conservative on both sides: the
 * tile grown by a pixel each way (the float rays deviate by ~1e-7 of a
 * pixel's 2/width) and every box by 1e-4 of the scene's size, so rounding
 * in the rays or in the slab tests can never turn a skipped ray into a
 * hit; and a tile that needs more than TILE_CULL_NODES nodes opened is
 * traced. On the Tachyon tetrahedron 512x512 a frame of misses alone cost
 * 5.6 ms on one thread (camera rays, the root test, the miss shading). */
#define TILE_CULL_NODES 24

typedef struct tile_frustum {
    double n[5][3]; /* the five planes' functions of (p - eye): a box is out where one is < 0 all over it */
    double eye[3], grow;
} tile_frustum;

static int frustum_init(tile_frustum *fr, const camera_basis *cb, const bvh8 *t, int x0, int y0, int x1, int y1)
{
    /* (a, b, c) of a point q: q . (r x u), q . (u x f), q . (f x r), over det */
    double rows[3][3], det;
    if (camera_basis_rows(cb, rows, &det)) return -1;
    const double *ru = rows[0], *uf = rows[1], *fr_ = rows[2];
    double id = 1.0 / det, iw = cb->inv_w, ih = cb->inv_h;
    double sx_lo = 2.0 * (x0 - 1) * iw - 1.0, sx_hi = 2.0 * (x1 + 1) * iw - 1.0;
    double sy_lo = 1.0 - 2.0 * (y1 + 1) * ih, sy_hi = 1.0 - 2.0 * (y0 - 1) * ih;
    for (int k = 0; k < 3; k++) {
        fr->n[0][k] = (uf[k] - sx_lo * ru[k]) * id;   /* left of the tile: b - sx_lo a < 0 */
        fr->n[1][k] = -(uf[k] - sx_hi * ru[k]) * id;  /* right: b - sx_hi a > 0 */
        fr->n[2][k] = (fr_[k] - sy_lo * ru[k]) * id;  /* below: c - sy_lo a < 0 */
        fr->n[3][k] = -(fr_[k] - sy_hi * ru[k]) * id; /* above: c - sy_hi a > 0 */
        fr->n[4][k] = ru[k] * id;                     /* behind the eye: a < 0 */
    }
    fr->eye[0] = cb->eye.x, fr->eye[1] = cb->eye.y, fr->eye[2] = cb->eye.z;
    const float *lo = t->lo, *hi = t->hi;
    double size = 0, mag = 0;
    for (int k = 0; k < 3; k++) {
        if (!(lo[k] <= hi[k]) || !isfinite(lo[k]) || !isfinite(hi[k])) return -1;
        double d = (double)hi[k] - lo[k], m = fabs((double)lo[k]) > fabs((double)hi[k]) ? fabs((double)lo[k]) : fabs((double)hi[k]);
        size = d > size ? d : size; /* finite here: fmax's NaN rule is not needed (and a call a tile was) */
        mag = m > mag ? m : mag;
    }
    fr->grow = 1e-4 * size + 1e-5 * mag + 1e-30;
    return 0;
}

static int frustum_misses(const tile_frustum *fr, double lx, double ly, double lz, double hx, double hy, double hz)
{
    if (!(lx <= hx && ly <= hy && lz <= hz)) return 0; /* an empty or NaN box: not ours to judge */
    const double g = fr->grow;
    const double lo[3] = {lx - g - fr->eye[0], ly - g - fr->eye[1], lz - g - fr->eye[2]};
    const double hi[3] = {hx + g - fr->eye[0], hy + g - fr->eye[1], hz + g - fr->eye[2]};
    for (int p = 0; p < 5; p++) {
        const double *n = fr->n[p];
        double most = (n[0] > 0 ? n[0] * hi[0] : n[0] * lo[0]) + (n[1] > 0 ? n[1] * hi[1] : n[1] * lo[1]) +
                      (n[2] > 0 ? n[2] * hi[2] : n[2] * lo[2]);
        if (most < 0) return 1;
    }
    return 0;
}

#if defined(__AVX2__)

/* frustum_misses for four children at once: the same grown corners, and
 * each plane's largest value as max(n lo, n hi) an axis (the corner the
 * sign of n picks; both 0 where n is); the frustum's values broadcast once
 * a tile. */
typedef struct frustum_lanes {
    __m256d n[5][3], g, ex, ey, ez;
} frustum_lanes;

static void lanes_init(frustum_lanes *l, const tile_frustum *fr)
{
    for (int p = 0; p < 5; p++)
        for (int k = 0; k < 3; k++) l->n[p][k] = _mm256_set1_pd(fr->n[p][k]);
    l->g = _mm256_set1_pd(fr->grow);
    l->ex = _mm256_set1_pd(fr->eye[0]), l->ey = _mm256_set1_pd(fr->eye[1]), l->ez = _mm256_set1_pd(fr->eye[2]);
}

/* Bit i: node nd's child i lies wholly outside one plane. */
static unsigned children_outside(const tile_frustum *fr, const frustum_lanes *l, const bvh8_node *nd)
{
    (void)fr;
    const __m256d zero = _mm256_setzero_pd();
    unsigned out = 0;
    for (int h = 0; h < 8; h += 4) {
        __m256d lx = _mm256_cvtps_pd(_mm_loadu_ps(nd->lo_x + h)), hx = _mm256_cvtps_pd(_mm_loadu_ps(nd->hi_x + h));
        __m256d ly = _mm256_cvtps_pd(_mm_loadu_ps(nd->lo_y + h)), hy = _mm256_cvtps_pd(_mm_loadu_ps(nd->hi_y + h));
        __m256d lz = _mm256_cvtps_pd(_mm_loadu_ps(nd->lo_z + h)), hz = _mm256_cvtps_pd(_mm_loadu_ps(nd->hi_z + h));
        /* an empty or NaN box is not ours to judge */
        __m256d ok = _mm256_and_pd(_mm256_and_pd(_mm256_cmp_pd(lx, hx, _CMP_LE_OQ), _mm256_cmp_pd(ly, hy, _CMP_LE_OQ)),
                                   _mm256_cmp_pd(lz, hz, _CMP_LE_OQ));
        __m256d lo[3] = {_mm256_sub_pd(_mm256_sub_pd(lx, l->g), l->ex), _mm256_sub_pd(_mm256_sub_pd(ly, l->g), l->ey),
                         _mm256_sub_pd(_mm256_sub_pd(lz, l->g), l->ez)};
        __m256d hi[3] = {_mm256_sub_pd(_mm256_add_pd(hx, l->g), l->ex), _mm256_sub_pd(_mm256_add_pd(hy, l->g), l->ey),
                         _mm256_sub_pd(_mm256_add_pd(hz, l->g), l->ez)};
        __m256d any = _mm256_setzero_pd();
        for (int p = 0; p < 5; p++) {
            const __m256d *n = l->n[p];
            __m256d most = _mm256_add_pd(_mm256_add_pd(_mm256_max_pd(_mm256_mul_pd(n[0], hi[0]), _mm256_mul_pd(n[0], lo[0])),
                                                       _mm256_max_pd(_mm256_mul_pd(n[1], hi[1]), _mm256_mul_pd(n[1], lo[1]))),
                                         _mm256_max_pd(_mm256_mul_pd(n[2], hi[2]), _mm256_mul_pd(n[2], lo[2])));
            any = _mm256_or_pd(any, _mm256_cmp_pd(most, zero, _CMP_LT_OQ));
        }
        out |= (unsigned)_mm256_movemask_pd(_mm256_and_pd(ok, any)) << h;
    }
    return out;
}

#else /* no AVX2 compiler: box by box */

typedef struct frustum_lanes {
    int unused;
} frustum_lanes;

static void lanes_init(frustum_lanes *l, const tile_frustum *fr)
{
    (void)fr;
    l->unused = 0;
}

static unsigned children_outside(const tile_frustum *fr, const frustum_lanes *l, const bvh8_node *nd)
{
    (void)l;
    unsigned out = 0;
    for (int i = 0; i < 8; i++)
        if (((nd->valid >> i) & 1) &&
            frustum_misses(fr, nd->lo_x[i], nd->lo_y[i], nd->lo_z[i], nd->hi_x[i], nd->hi_y[i], nd->hi_z[i]))
            out |= 1u << i;
    return out;
}

#endif

int tile_frustum_misses(const camera_basis *cb, const bvh8 *t, int x0, int y0, int x1, int y1)
{
    tile_frustum fr;
    if (frustum_init(&fr, cb, t, x0, y0, x1, y1)) return 0;
    if (frustum_misses(&fr, t->lo[0], t->lo[1], t->lo[2], t->hi[0], t->hi[1], t->hi[2])) return 1;
    frustum_lanes lanes;
    lanes_init(&lanes, &fr);
    uint32_t stack[TILE_CULL_NODES];
    int sp = 0, opened = 0;
    stack[sp++] = 0;
    while (sp) {
        if (++opened > TILE_CULL_NODES) return 0;
        const bvh8_node *nd = &t->nodes[stack[--sp]];
        for (unsigned in = nd->valid & ~children_outside(&fr, &lanes, nd) & 0xffu; in; in &= in - 1) {
            int i = __builtin_ctz(in);
            if (nd->count[i] != 0 || sp == TILE_CULL_NODES) return 0; /* a leaf the rays may reach */
            stack[sp++] = nd->child[i];
        }
    }
    return 1;
}
