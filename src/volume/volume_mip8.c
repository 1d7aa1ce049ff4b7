/* volume_mip8.c — 8 samples of the sampled MIP at once with AVX2.
 *
 * The scalar sample (volume_mip.c, mip_eval1) is one long chain: the ray
 * parameter in double, the position, floor and clamp per axis, 8 corner
 * loads through the offset tables, the trilinear value and the corners'
 * max. Here 8 samples take each step together: the positions lane by
 * lane, the corner offsets from the brick layout's strides (no table
 * loads), 8 gathers of 8 voxels, the trilinear value and the max. Every
 * lane does the scalar code's operations in its order (IEEE single
 * precision, the parameter in double as the scalar code forms it, no FMA:
 * this file is built with -mno-fma -ffp-contract=off), so each sample's
 * value and bound, and so the image, are the same bits (tests/test_volume.c
 * mip_simd compares the two paths). The order-dependent part, the running
 * max and where it is first reached, stays with the caller, which walks
 * the lanes in order. */
#include "cell.h"
#include "volume_trace.h"

#ifdef __AVX2__
#include <immintrin.h>

/* Element offsets along axis a of the coordinates i (see mip_layout). */
static inline __m256i axis_offsets(const mip_layout *ly, int a, __m256i i)
{
    __m256i s = _mm256_set1_epi32(ly->stride[a]);
    if (!ly->bricked) return _mm256_mullo_epi32(i, s);
    __m256i in = _mm256_slli_epi32(_mm256_and_si256(i, _mm256_set1_epi32(3)), 2 * a);
    return _mm256_add_epi32(_mm256_mullo_epi32(_mm256_srli_epi32(i, 2), s), in);
}

/* The voxels at element offsets off, as floats in MIP's units. */
static inline __m256 corner8(const mip_layout *ly, __m256i off)
{
    __m256i w;
    switch (ly->type) {
    case RTRT_VOXEL_U8:
        w = _mm256_i32gather_epi32((const int *)ly->data, off, 1);
        w = _mm256_and_si256(w, _mm256_set1_epi32(0xff));
        break;
    case RTRT_VOXEL_I8:
        w = _mm256_i32gather_epi32((const int *)ly->data, off, 1);
        w = _mm256_srai_epi32(_mm256_slli_epi32(w, 24), 24);
        break;
    case RTRT_VOXEL_U16:
        w = _mm256_i32gather_epi32((const int *)ly->data, off, 2);
        w = _mm256_and_si256(w, _mm256_set1_epi32(0xffff));
        break;
    case RTRT_VOXEL_I16:
        w = _mm256_i32gather_epi32((const int *)ly->data, off, 2);
        w = _mm256_srai_epi32(_mm256_slli_epi32(w, 16), 16);
        break;
    default: /* RTRT_VOXEL_F32: mip_layout_init admits no other type */
        return _mm256_i32gather_ps((const float *)ly->data, off, 4);
    }
    return _mm256_cvtepi32_ps(w);
}

/* The samples k0..k0+7: each lane's trilinear value f and corners' max
 * mx; returns the lanes whose f and mx are both above best (bit j: k0 + j),
 * or -1 where the batch would gather past the voxels. */
static inline int eval8(const vtrace *vt, int k0, float best, float f[8], float mx[8])
{
    const mip_layout *ly = &vt->ly;
    __m256i kk = _mm256_add_epi32(_mm256_set1_epi32(k0), _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7));
    /* t = t_base + (double)k * sdt, then (float)t: as mip_eval1 */
    const __m256d tb = _mm256_set1_pd(vt->t_base), sd = _mm256_set1_pd(vt->sdt);
    __m256d tl = _mm256_add_pd(tb, _mm256_mul_pd(_mm256_cvtepi32_pd(_mm256_castsi256_si128(kk)), sd));
    __m256d th = _mm256_add_pd(tb, _mm256_mul_pd(_mm256_cvtepi32_pd(_mm256_extracti128_si256(kk, 1)), sd));
    __m256 t = _mm256_set_m128(_mm256_cvtpd_ps(th), _mm256_cvtpd_ps(tl));
    const __m256 zero = _mm256_setzero_ps(), one = _mm256_set1_ps(1.0f);
    __m256i o3[3][2], cc[3];
    __m256 l[3];
    for (int a = 0; a < 3; a++) {
        __m256 p = _mm256_add_ps(_mm256_set1_ps(vt->o[a]), _mm256_mul_ps(_mm256_set1_ps(vt->d[a]), t));
        __m256i c = _mm256_cvttps_epi32(_mm256_floor_ps(p));
        c = _mm256_min_epi32(_mm256_max_epi32(c, _mm256_set1_epi32(vt->lo[0][a])), _mm256_set1_epi32(vt->hi[0][a]));
        __m256 fr = _mm256_sub_ps(p, _mm256_cvtepi32_ps(c));
        /* f < 0 ? 0 : f > 1 ? 1 : f, NaN kept as the scalar code keeps it */
        fr = _mm256_blendv_ps(fr, zero, _mm256_cmp_ps(fr, zero, _CMP_LT_OQ));
        l[a] = _mm256_blendv_ps(fr, one, _mm256_cmp_ps(fr, one, _CMP_GT_OQ));
        cc[a] = c;
        o3[a][0] = axis_offsets(ly, a, c);
        o3[a][1] = axis_offsets(ly, a, _mm256_add_epi32(c, _mm256_set1_epi32(1)));
    }
    /* the samples' lowest macrocells: a lane whose block max is not above
     * best cannot count (its corners' max is at most the block's), and a
     * batch without a live lane needs no corners */
    const __m256 b = _mm256_set1_ps(best);
    if (vt->sblocks) {
        const __m128i bsh = _mm_cvtsi32_si128(ly->bshift);
        __m256i bid = _mm256_srl_epi32(cc[2], bsh);
        bid = _mm256_add_epi32(_mm256_srl_epi32(cc[1], bsh), _mm256_mullo_epi32(_mm256_set1_epi32(ly->bdims[1]), bid));
        bid = _mm256_add_epi32(_mm256_srl_epi32(cc[0], bsh), _mm256_mullo_epi32(_mm256_set1_epi32(ly->bdims[0]), bid));
        __m256 bm = _mm256_i32gather_ps(ly->bmax, _mm256_slli_epi32(bid, 1), 4);
        if (vt->neg) bm = _mm256_xor_ps(bm, _mm256_set1_ps(-0.0f));
        if (!_mm256_movemask_ps(_mm256_cmp_ps(bm, b, _CMP_GT_OQ))) return 0;
    }
    /* the far corner has the largest offset: a 4-byte gather of a narrower
     * type past it must stay inside the voxels (the scalar lanes otherwise) */
    __m256i far = _mm256_add_epi32(_mm256_add_epi32(o3[0][1], o3[1][1]), o3[2][1]);
    if (_mm256_movemask_ps(_mm256_castsi256_ps(_mm256_cmpgt_epi32(far, _mm256_set1_epi32(ly->safe))))) return -1;
    __m256 cv[8];
    for (int q = 0; q < 8; q++) {
        __m256i off = _mm256_add_epi32(_mm256_add_epi32(o3[0][q & 1], o3[1][(q >> 1) & 1]), o3[2][q >> 2]);
        cv[q] = corner8(ly, off);
        if (vt->neg) cv[q] = _mm256_xor_ps(cv[q], _mm256_set1_ps(-0.0f));
    }
    /* the corners' max as the scalar loop takes it: m = v > m ? v : m */
    __m256 m = cv[0];
    for (int q = 1; q < 8; q++) m = _mm256_max_ps(cv[q], m);
    /* cell_trilinear, lane by lane */
    __m256 u = l[0], v = l[1], w = l[2];
    __m256 x00 = _mm256_add_ps(cv[0], _mm256_mul_ps(_mm256_sub_ps(cv[1], cv[0]), u));
    __m256 x10 = _mm256_add_ps(cv[2], _mm256_mul_ps(_mm256_sub_ps(cv[3], cv[2]), u));
    __m256 x01 = _mm256_add_ps(cv[4], _mm256_mul_ps(_mm256_sub_ps(cv[5], cv[4]), u));
    __m256 x11 = _mm256_add_ps(cv[6], _mm256_mul_ps(_mm256_sub_ps(cv[7], cv[6]), u));
    __m256 y0 = _mm256_add_ps(x00, _mm256_mul_ps(_mm256_sub_ps(x10, x00), v));
    __m256 y1 = _mm256_add_ps(x01, _mm256_mul_ps(_mm256_sub_ps(x11, x01), v));
    __m256 val = _mm256_add_ps(y0, _mm256_mul_ps(_mm256_sub_ps(y1, y0), w));
    _mm256_storeu_ps(f, val);
    _mm256_storeu_ps(mx, m);
    __m256 cand = _mm256_and_ps(_mm256_cmp_ps(m, b, _CMP_GT_OQ), _mm256_cmp_ps(val, b, _CMP_GT_OQ));
    return _mm256_movemask_ps(cand);
}
int volume_mip_march8(vtrace *vt, long k0, long k1)
{
    float f[8], mx[8];
    for (long k = k0; k <= k1; k += 8) {
        int lanes = k1 - k + 1 < 8 ? (int)(k1 - k + 1) : 8;
        int m = eval8(vt, (int)k, (float)vt->best, f, mx);
        if (m < 0) { /* near the end of the voxels: the scalar lanes */
            if (volume_mip_march1(vt, k, k + lanes - 1)) return 1;
            continue;
        }
        /* lanes that beat the max at the batch's start, in order; one
         * beaten by an earlier lane's value no longer counts */
        for (unsigned c = (unsigned)m & ((1u << lanes) - 1); c; c &= c - 1) {
            int j = __builtin_ctz(c);
            if (mx[j] > vt->best && f[j] > vt->best) {
                vt->best = f[j];
                vt->best_t = vt->t_base + (double)(k + j) * vt->sdt;
                if (vt->best >= vt->stop) return 1;
            }
        }
    }
    return 0;
}

/* The exact MIP's cell bounds for 8 cells (volume_mip.c, mip_cells): per
 * lane the corners' max mx and the segment box's bound ub, with the scalar
 * code's operations in its order (min/max as its ?: picks, cell_box_max's
 * edges, the same slack), so mx and ub are the scalar bits. Returns the
 * lanes where both are above best and at least prune (float thresholds at
 * or below the caller's doubles: a superset, which the caller narrows in
 * order), or -1 where the gathers would read past the voxels. */
int volume_mip_bound8(const vtrace *vt, const mip_cellq *q, int k, float best, float prune, float mx[8], float ub[8])
{
    const mip_layout *ly = &vt->ly;
    __m256i o3[3][2];
    __m256 p0[3], p1[3];
    const __m256 t0 = _mm256_loadu_ps(q->t0 + k), t1 = _mm256_loadu_ps(q->t1 + k);
    for (int a = 0; a < 3; a++) {
        __m256i c = _mm256_loadu_si256((const __m256i *)(q->c[a] + k));
        o3[a][0] = axis_offsets(ly, a, c);
        o3[a][1] = axis_offsets(ly, a, _mm256_add_epi32(c, _mm256_set1_epi32(1)));
        /* p = o + d * t - c, as (o + d * t) - c */
        const __m256 o = _mm256_set1_ps(vt->o[a]), d = _mm256_set1_ps(vt->d[a]), cf = _mm256_cvtepi32_ps(c);
        p0[a] = _mm256_sub_ps(_mm256_add_ps(o, _mm256_mul_ps(d, t0)), cf);
        p1[a] = _mm256_sub_ps(_mm256_add_ps(o, _mm256_mul_ps(d, t1)), cf);
    }
    __m256i far = _mm256_add_epi32(_mm256_add_epi32(o3[0][1], o3[1][1]), o3[2][1]);
    if (_mm256_movemask_ps(_mm256_castsi256_ps(_mm256_cmpgt_epi32(far, _mm256_set1_epi32(ly->safe))))) return -1;
    __m256 cv[8];
    for (int j = 0; j < 8; j++) {
        __m256i off = _mm256_add_epi32(_mm256_add_epi32(o3[0][j & 1], o3[1][(j >> 1) & 1]), o3[2][j >> 2]);
        cv[j] = corner8(ly, off);
        if (vt->neg) cv[j] = _mm256_xor_ps(cv[j], _mm256_set1_ps(-0.0f));
    }
    /* mn = v < mn ? v : mn, mx = v > mx ? v : mx, corners 1..7 in order */
    __m256 mn = cv[0], m = cv[0];
    for (int j = 1; j < 8; j++) {
        mn = _mm256_min_ps(cv[j], mn);
        m = _mm256_max_ps(cv[j], m);
    }
    /* cell_box_max: lo = p0 < p1 ? p0 : p1, hi = p0 < p1 ? p1 : p0 */
    __m256 lo[3], hi[3];
    for (int a = 0; a < 3; a++) {
        lo[a] = _mm256_min_ps(p0[a], p1[a]);
        hi[a] = _mm256_max_ps(p1[a], p0[a]);
    }
    __m256 x[2][4], y[4][2];
    for (int j = 0; j < 4; j++) {
        __m256 d = _mm256_sub_ps(cv[2 * j + 1], cv[2 * j]);
        x[0][j] = _mm256_add_ps(cv[2 * j], _mm256_mul_ps(d, lo[0]));
        x[1][j] = _mm256_add_ps(cv[2 * j], _mm256_mul_ps(d, hi[0]));
    }
    for (int p = 0; p < 2; p++)
        for (int z = 0; z < 2; z++) {
            __m256 d = _mm256_sub_ps(x[p][2 * z + 1], x[p][2 * z]);
            y[2 * p + 0][z] = _mm256_add_ps(x[p][2 * z], _mm256_mul_ps(d, lo[1]));
            y[2 * p + 1][z] = _mm256_add_ps(x[p][2 * z], _mm256_mul_ps(d, hi[1]));
        }
    __m256 bm = _mm256_set1_ps(-INFINITY);
    for (int j = 0; j < 4; j++) {
        __m256 d = _mm256_sub_ps(y[j][1], y[j][0]);
        __m256 f0 = _mm256_add_ps(y[j][0], _mm256_mul_ps(d, lo[2]));
        __m256 f1 = _mm256_add_ps(y[j][0], _mm256_mul_ps(d, hi[2]));
        f0 = _mm256_max_ps(f0, f1);
        bm = _mm256_max_ps(f0, bm);
    }
    /* + 1e-4f * ((mx - mn) + fabsf(mx) + 1.0f) */
    __m256 am = _mm256_andnot_ps(_mm256_set1_ps(-0.0f), m);
    __m256 slack = _mm256_add_ps(_mm256_add_ps(_mm256_sub_ps(m, mn), am), _mm256_set1_ps(1.0f));
    __m256 u = _mm256_add_ps(bm, _mm256_mul_ps(_mm256_set1_ps(1e-4f), slack));
    _mm256_storeu_ps(mx, m);
    _mm256_storeu_ps(ub, u);
    const __m256 b = _mm256_set1_ps(best), pr = _mm256_set1_ps(prune);
    __m256 ok = _mm256_and_ps(_mm256_cmp_ps(m, b, _CMP_GT_OQ), _mm256_cmp_ps(m, pr, _CMP_GE_OQ));
    ok = _mm256_and_ps(ok, _mm256_and_ps(_mm256_cmp_ps(u, b, _CMP_GT_OQ), _mm256_cmp_ps(u, pr, _CMP_GE_OQ)));
    return _mm256_movemask_ps(ok);
}

/* The largest trilinear value at the 8 ray parameters t (MIP's first pass:
 * a value the ray reaches), into *out; lanes off their cell by more than
 * 1e-3 (rounding at the clip box's faces) count for nothing, as in
 * mip_sample. Returns -1 where the gathers would read past the voxels. */
int volume_mip_sample8(const vtrace *vt, const float t[8], float *out)
{
    const mip_layout *ly = &vt->ly;
    const __m256 tt = _mm256_loadu_ps(t);
    __m256i o3[3][2];
    __m256 l[3], ok = _mm256_castsi256_ps(_mm256_set1_epi32(-1));
    for (int a = 0; a < 3; a++) {
        __m256 p = _mm256_add_ps(_mm256_set1_ps(vt->o[a]), _mm256_mul_ps(_mm256_set1_ps(vt->d[a]), tt));
        __m256i c = _mm256_cvttps_epi32(_mm256_floor_ps(p));
        c = _mm256_min_epi32(_mm256_max_epi32(c, _mm256_set1_epi32(vt->lo[0][a])), _mm256_set1_epi32(vt->hi[0][a]));
        l[a] = _mm256_sub_ps(p, _mm256_cvtepi32_ps(c));
        ok = _mm256_and_ps(ok, _mm256_cmp_ps(l[a], _mm256_set1_ps(-1e-3f), _CMP_GE_OQ));
        ok = _mm256_and_ps(ok, _mm256_cmp_ps(l[a], _mm256_set1_ps(1.001f), _CMP_LE_OQ));
        o3[a][0] = axis_offsets(ly, a, c);
        o3[a][1] = axis_offsets(ly, a, _mm256_add_epi32(c, _mm256_set1_epi32(1)));
    }
    __m256i far = _mm256_add_epi32(_mm256_add_epi32(o3[0][1], o3[1][1]), o3[2][1]);
    if (_mm256_movemask_ps(_mm256_castsi256_ps(_mm256_cmpgt_epi32(far, _mm256_set1_epi32(ly->safe))))) return -1;
    __m256 cv[8];
    for (int q = 0; q < 8; q++) {
        __m256i off = _mm256_add_epi32(_mm256_add_epi32(o3[0][q & 1], o3[1][(q >> 1) & 1]), o3[2][q >> 2]);
        cv[q] = corner8(ly, off);
        if (vt->neg) cv[q] = _mm256_xor_ps(cv[q], _mm256_set1_ps(-0.0f));
    }
    __m256 u = l[0], v = l[1], w = l[2];
    __m256 x00 = _mm256_add_ps(cv[0], _mm256_mul_ps(_mm256_sub_ps(cv[1], cv[0]), u));
    __m256 x10 = _mm256_add_ps(cv[2], _mm256_mul_ps(_mm256_sub_ps(cv[3], cv[2]), u));
    __m256 x01 = _mm256_add_ps(cv[4], _mm256_mul_ps(_mm256_sub_ps(cv[5], cv[4]), u));
    __m256 x11 = _mm256_add_ps(cv[6], _mm256_mul_ps(_mm256_sub_ps(cv[7], cv[6]), u));
    __m256 y0 = _mm256_add_ps(x00, _mm256_mul_ps(_mm256_sub_ps(x10, x00), v));
    __m256 y1 = _mm256_add_ps(x01, _mm256_mul_ps(_mm256_sub_ps(x11, x01), v));
    __m256 val = _mm256_add_ps(y0, _mm256_mul_ps(_mm256_sub_ps(y1, y0), w));
    /* NaN values and dropped lanes: -inf */
    val = _mm256_blendv_ps(_mm256_set1_ps(-INFINITY), val, _mm256_and_ps(ok, _mm256_cmp_ps(val, val, _CMP_ORD_Q)));
    __m128 h = _mm_max_ps(_mm256_castps256_ps128(val), _mm256_extractf128_ps(val, 1));
    h = _mm_max_ps(h, _mm_movehl_ps(h, h));
    h = _mm_max_ss(h, _mm_shuffle_ps(h, h, 1));
    *out = _mm_cvtss_f32(h);
    return 0;
}

/* cell_cubic (cell.c) with AVX2 doubles: the 4 corners of a z layer per
 * vector, each corner's 4 terms with cell_cubic's operations in its order,
 * then one corner at a time (a 4x4 transpose) added to the coefficients in
 * the corners' order 0..7, as its loop adds them: the same bits. */
void volume_mip_cubic(const float c[8], const double a[3], const double b[3], double coef[4])
{
    const __m256d one = _mm256_set1_pd(1.0);
    const __m256d ia0 = _mm256_set1_pd(1.0 - a[0]), ia1 = _mm256_set1_pd(1.0 - a[1]);
    const __m256d P = _mm256_blend_pd(ia0, _mm256_set1_pd(a[0]), 0xA);
    const __m256d Q = _mm256_blend_pd(_mm256_set1_pd(-b[0]), _mm256_set1_pd(b[0]), 0xA);
    const __m256d R = _mm256_blend_pd(ia1, _mm256_set1_pd(a[1]), 0xC);
    const __m256d T = _mm256_blend_pd(_mm256_set1_pd(-b[1]), _mm256_set1_pd(b[1]), 0xC);
    (void)one;
    const __m256d qr = _mm256_mul_pd(Q, R), pt = _mm256_mul_pd(P, T), pr = _mm256_mul_pd(P, R), qt = _mm256_mul_pd(Q, T);
    __m256d acc = _mm256_setzero_pd(); /* k0, k1, k2, k3 */
    for (int h = 0; h < 2; h++) {
        const __m256d M = _mm256_set1_pd(h ? a[2] : 1.0 - a[2]), N = _mm256_set1_pd(h ? b[2] : -b[2]);
        const __m256d ci = _mm256_cvtps_pd(_mm_loadu_ps(c + 4 * h));
        /* k3 += ci * p * r * m */
        __m256d A = _mm256_mul_pd(_mm256_mul_pd(_mm256_mul_pd(ci, P), R), M);
        /* k2 += ci * (q * r * m + p * t * m + p * r * n) */
        __m256d B = _mm256_mul_pd(
            ci, _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(qr, M), _mm256_mul_pd(pt, M)), _mm256_mul_pd(pr, N)));
        /* k1 += ci * (q * t * m + q * r * n + p * t * n) */
        __m256d C = _mm256_mul_pd(
            ci, _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(qt, M), _mm256_mul_pd(qr, N)), _mm256_mul_pd(pt, N)));
        /* k0 += ci * q * t * n */
        __m256d D = _mm256_mul_pd(_mm256_mul_pd(_mm256_mul_pd(ci, Q), T), N);
        /* rows [D, C, B, A] of each corner */
        __m256d t0 = _mm256_unpacklo_pd(D, C), t1 = _mm256_unpackhi_pd(D, C);
        __m256d t2 = _mm256_unpacklo_pd(B, A), t3 = _mm256_unpackhi_pd(B, A);
        acc = _mm256_add_pd(acc, _mm256_permute2f128_pd(t0, t2, 0x20));
        acc = _mm256_add_pd(acc, _mm256_permute2f128_pd(t1, t3, 0x20));
        acc = _mm256_add_pd(acc, _mm256_permute2f128_pd(t0, t2, 0x31));
        acc = _mm256_add_pd(acc, _mm256_permute2f128_pd(t1, t3, 0x31));
    }
    _mm256_storeu_pd(coef, acc);
}
#else
int volume_mip_march8(vtrace *vt, long k0, long k1)
{
    return volume_mip_march1(vt, k0, k1); /* no AVX2 in this build */
}
int volume_mip_bound8(const vtrace *vt, const mip_cellq *q, int k, float best, float prune, float mx[8], float ub[8])
{
    (void)vt, (void)q, (void)k, (void)best, (void)prune, (void)mx, (void)ub;
    return -1; /* no AVX2 in this build: the scalar cells */
}
int volume_mip_sample8(const vtrace *vt, const float t[8], float *out)
{
    (void)vt, (void)t, (void)out;
    return -1;
}
void volume_mip_cubic(const float c[8], const double a[3], const double b[3], double coef[4])
{
    cell_cubic(c, a, b, coef);
}
#endif
