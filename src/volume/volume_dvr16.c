/* volume_dvr16.c — the DVR march of 16 rays side by side with AVX-512.
 *
 * volume_dvr_march_rays8 (volume_dvr8.c) with a ray a lane in 16 lanes:
 * a 4x4 pixel block instead of 4x2. On a CPU with full-width 512-bit units
 * (Zen 5) a 16-lane operation costs what an 8-lane one does, and the march
 * is a long chain of them a sample; the lane masks replace the blends and
 * the movemasks. Every lane does exactly the scalar march's operations in
 * its order (IEEE single precision, no FMA: -mno-fma -ffp-contract=off, as
 * volume_dvr8.c), so each ray's result is the same bits as the scalar and
 * the 8-wide marches give it (tests/test_dvr.c wide16 compares them).
 *
 * What differs from the 8-wide form is only how the data reaches the
 * lanes: a cell's two corners along x are one 16-byte load a lane (the
 * cache keeps them neighbours, dvr_voxels), 4 lanes put in a register and
 * split by permutes, and the transfer function's neighbouring entries are
 * 16 loads of 32 bytes put in lane order by a transpose. Built where the compiler takes
 * -mavx512f; picked at run time where the CPU reports AVX-512F and DQ
 * (volume_avx512). */
#include "volume_dvr_march.h"

#if defined(__AVX512F__) && defined(__AVX512DQ__)
#include <immintrin.h>
#include <string.h>

typedef __mmask16 m16;

/* dvr_exp_neg (volume_dvr.c), lane by lane: the same operations in the same order. */
static inline __m512 exp_neg16(__m512 x)
{
    __m512 y = _mm512_mul_ps(x, _mm512_set1_ps(1.44269504f));
    m16 ok = _mm512_cmp_ps_mask(y, _mm512_set1_ps(-125.0f), _CMP_GT_OQ);
    __m512i n = _mm512_cvttps_epi32(_mm512_sub_ps(y, _mm512_set1_ps(0.5f)));
    __m512 f = _mm512_mul_ps(_mm512_sub_ps(y, _mm512_cvtepi32_ps(n)), _mm512_set1_ps(0.69314718f));
    __m512 t = _mm512_add_ps(_mm512_set1_ps(1.0f / 120), _mm512_mul_ps(f, _mm512_set1_ps(1.0f / 720)));
    t = _mm512_add_ps(_mm512_set1_ps(1.0f / 24), _mm512_mul_ps(f, t));
    t = _mm512_add_ps(_mm512_set1_ps(1.0f / 6), _mm512_mul_ps(f, t));
    t = _mm512_add_ps(_mm512_set1_ps(0.5f), _mm512_mul_ps(f, t));
    t = _mm512_add_ps(_mm512_set1_ps(1.0f), _mm512_mul_ps(f, t));
    __m512 p = _mm512_add_ps(_mm512_set1_ps(1.0f), _mm512_mul_ps(f, t));
    __m512 two = _mm512_castsi512_ps(_mm512_slli_epi32(_mm512_add_epi32(n, _mm512_set1_epi32(127)), 23));
    return _mm512_maskz_mul_ps(ok, p, two); /* +0 where y <= -125, as the scalar loop's 0.0f */
}

/* The middles and lengths of samples kk of the lanes (t0, t_stop per lane). */
static inline void steps16(__m512 t0, __m512 ts, float dt, __m512i kk, __m512 *mid, __m512 *len)
{
    const __m512 vdt = _mm512_set1_ps(dt);
    __m512 ta = _mm512_add_ps(t0, _mm512_mul_ps(_mm512_cvtepi32_ps(kk), vdt));
    __m512 tb = _mm512_add_ps(t0, _mm512_mul_ps(_mm512_cvtepi32_ps(_mm512_add_epi32(kk, _mm512_set1_epi32(1))), vdt));
    tb = _mm512_min_ps(tb, ts);
    *mid = _mm512_mul_ps(_mm512_set1_ps(0.5f), _mm512_add_ps(ta, tb));
    *len = _mm512_sub_ps(tb, ta);
}

/* The cells of the samples at mid and the positions in them (sample_at). */
static inline void cells16(const dvr_march *m, const __m512 o[3], const __m512 d[3], __m512 mid, __m512i c[3], __m512 l[3])
{
    for (int a = 0; a < 3; a++) {
        __m512 p = _mm512_add_ps(o[a], _mm512_mul_ps(d[a], mid));
        /* p > 0 ? p : 0 (NaN: 0), then x < x_hi ? x : x_hi */
        __m512 x = _mm512_min_ps(_mm512_max_ps(p, _mm512_setzero_ps()), _mm512_set1_ps(m->x_hi[a]));
        c[a] = _mm512_min_epi32(_mm512_cvttps_epi32(x), _mm512_set1_epi32(m->c_hi[a]));
        l[a] = _mm512_sub_ps(x, _mm512_cvtepi32_ps(c[a]));
    }
}

/* Level-l block indices of cells c (and the block coordinates b). */
static inline __m512i block_ids16(const macro_level *L, const __m512i c[3], __m512i b[3])
{
    const __m128i sh = _mm_cvtsi32_si128(L->shift);
    for (int a = 0; a < 3; a++) b[a] = _mm512_srl_epi32(c[a], sh);
    __m512i id = _mm512_add_epi32(b[1], _mm512_mullo_epi32(_mm512_set1_epi32(L->dims[1]), b[2]));
    return _mm512_add_epi32(b[0], _mm512_mullo_epi32(_mm512_set1_epi32(L->dims[0]), id));
}

/* The 32-bit words at byte offsets scale * idx from base, 16 lanes: 16
 * scalar loads put together, which on this Zen 5 beats vpgatherdd (as the
 * corners' loads beat two 64-bit gathers: 1.27x the frame). */
static inline __m512i gather16(const void *base, __m512i idx, int scale)
{
    struct { int o[16]; } k; /* through memory, as corner_pairs16 */
    _mm512_storeu_si512((void *)k.o, idx);
    __asm__("" : "+m"(k));
    const int *o = k.o;
    const char *b = (const char *)base;
    __m128i q[4];
    for (int j = 0; j < 4; j++) {
        int w[4];
        for (int i = 0; i < 4; i++) memcpy(&w[i], b + (ptrdiff_t)o[4 * j + i] * scale, sizeof(int));
        q[j] = _mm_setr_epi32(w[0], w[1], w[2], w[3]);
    }
    __m256i lo = _mm256_inserti128_si256(_mm256_castsi128_si256(q[0]), q[1], 1);
    __m256i hi = _mm256_inserti128_si256(_mm256_castsi128_si256(q[2]), q[3], 1);
    return _mm512_inserti64x4(_mm512_castsi256_si512(lo), hi, 1);
}

/* Bit id of the bitmap `bits`, 16 lanes, as a lane mask. */
static inline m16 bits16(const uint32_t *bits, __m512i id)
{
    __m512i word = gather16(bits, _mm512_srli_epi32(id, 5), 4);
    __m512i bit = _mm512_srlv_epi32(word, _mm512_and_si512(id, _mm512_set1_epi32(31)));
    return _mm512_test_epi32_mask(bit, _mm512_set1_epi32(1));
}

/* Which lanes' cells c lie in a visible level-0 block (the vis bitmap). */
static inline m16 shown16(const dvr_march *m, const __m512i c[3])
{
    __m512i b[3];
    return bits16(m->vis, block_ids16(&m->v->macro[0], c, b));
}

/* Where the lanes' rays leave the boxes [lo, hi) (cells); fin: the axes the ray moves along. */
static inline __m512 box_exit16(const __m512 o[3], const __m512 inv[3], const m16 fin[3], const __m512i lo[3],
                                const __m512i hi[3])
{
    __m512 t = _mm512_set1_ps(INFINITY);
    for (int a = 0; a < 3; a++) {
        m16 pos = _mm512_cmp_ps_mask(inv[a], _mm512_setzero_ps(), _CMP_GT_OQ);
        __m512 plane = _mm512_mask_blend_ps(pos, _mm512_cvtepi32_ps(lo[a]), _mm512_cvtepi32_ps(hi[a]));
        __m512 ta = _mm512_mul_ps(_mm512_sub_ps(plane, o[a]), inv[a]);
        ta = _mm512_mask_blend_ps(fin[a], _mm512_set1_ps(INFINITY), ta);
        t = _mm512_min_ps(ta, t);
    }
    return t;
}

/* Lanes whose cells c lie in the boxes [lo, hi). */
static inline m16 in_box16(const __m512i c[3], const __m512i lo[3], const __m512i hi[3])
{
    m16 in = 0xffff;
    for (int a = 0; a < 3; a++)
        in &= _mm512_cmpge_epi32_mask(c[a], lo[a]) & _mm512_cmplt_epi32_mask(c[a], hi[a]);
    return in;
}

/* jump8 (volume_dvr8.c) in 16 lanes: the lanes in `empty`, whose samples kk
 * lie in cells c of empty level-0 blocks, leave the larger of the block's
 * empty cube (the distance map) and its level-1 block where that is empty,
 * landing on the first sample past the box, checked by the cells. */
static inline void jump16(const dvr_march *m, const __m512 o[3], const __m512 d[3], const __m512 inv[3], const m16 fin[3],
                          __m512 t0, __m512 ts, __m512i nn, const __m512i c[3], m16 empty, __m512i *kk)
{
    const rtrt_volume *v = m->v;
    const macro_level *L0 = &v->macro[0], *L1 = &v->macro[1];
    const __m512i one = _mm512_set1_epi32(1);
    __m512i b[3], b1[3], lo[3], hi[3], lo1[3], hi1[3];
    __m512i id0 = block_ids16(L0, c, b), id1 = block_ids16(L1, c, b1);
    /* a block's byte as the low byte of a 32-bit gather (the map keeps 4 bytes past its end) */
    __m512i dist = _mm512_and_si512(gather16(m->dist, id0, 1), _mm512_set1_epi32(0xff));
    __m512i half = _mm512_sub_epi32(dist, one);
    const __m512i e0 = _mm512_set1_epi32(L0->cells_per_block), e1 = _mm512_set1_epi32(L1->cells_per_block);
    for (int a = 0; a < 3; a++) {
        lo[a] = _mm512_mullo_epi32(_mm512_sub_epi32(b[a], half), e0);
        hi[a] = _mm512_mullo_epi32(_mm512_add_epi32(_mm512_add_epi32(b[a], half), one), e0);
        lo1[a] = _mm512_mullo_epi32(b1[a], e1);
        hi1[a] = _mm512_add_epi32(lo1[a], e1);
    }
    size_t w0 = (size_t)L0->dims[0] * (size_t)L0->dims[1] * (size_t)L0->dims[2] / 32 + 1; /* level 1's bits */
    m16 empty1 = (m16)~bits16(m->vis + w0, id1);
    __m512 te = box_exit16(o, inv, fin, lo, hi), te1 = box_exit16(o, inv, fin, lo1, hi1);
    /* the level-1 block where it is empty and reaches further */
    m16 lvl1 = _mm512_cmp_ps_mask(te1, te, _CMP_GT_OQ) & empty1;
    for (int a = 0; a < 3; a++)
        lo[a] = _mm512_mask_blend_epi32(lvl1, lo[a], lo1[a]), hi[a] = _mm512_mask_blend_epi32(lvl1, hi[a], hi1[a]);
    te = _mm512_mask_blend_ps(lvl1, te, te1);
    /* a guess at the first sample whose middle is past te (at most n) */
    __m512 g = _mm512_roundscale_ps(_mm512_sub_ps(_mm512_mul_ps(_mm512_sub_ps(te, t0), _mm512_set1_ps(m->inv_dt)), _mm512_set1_ps(0.5f)),
                                    _MM_FROUND_TO_POS_INF | _MM_FROUND_NO_EXC);
    g = _mm512_min_ps(_mm512_max_ps(g, _mm512_setzero_ps()), _mm512_cvtepi32_ps(nn)); /* NaN: 0 */
    __m512i k1 = _mm512_add_epi32(*kk, one);
    __m512i kn = _mm512_max_epi32(_mm512_cvttps_epi32(g), k1);
    /* then the cells decide: the sample before the landing one must be in the box */
    for (int tries = 0; tries < 3; tries++) {
        __m512i prev = _mm512_sub_epi32(kn, one);
        __m512 mid, len, l[3];
        __m512i cp[3];
        steps16(t0, ts, m->dt, prev, &mid, &len);
        cells16(m, o, d, mid, cp, l);
        m16 bad = (m16)(~in_box16(cp, lo, hi) & empty & _mm512_cmpgt_epi32_mask(prev, *kk));
        if (!bad) break;
        kn = _mm512_mask_blend_epi32(bad, kn, tries < 2 ? prev : k1); /* the third time: just past sample kk */
    }
    *kk = _mm512_mask_blend_epi32(empty, *kk, kn);
}

/* The cells' corner records: o3[axis][0 or 1], corner q = x (q & 1), y (q >> 1 & 1), z (q >> 2):
 * (i >> 2) * stride + (i & 3) * unit (dvr_voxels). Along x only the low
 * corner (o3[0][1] is not set): the high one is the record after it. */
static inline void corner_offsets16(const dvr_voxels *vx, const __m512i c[3], __m512i o3[3][2])
{
    const __m512i three = _mm512_set1_epi32(3);
    const int unit[3] = {1, DVR_G_ROW, DVR_G_ROW * DVR_G_BRICK};
    for (int a = 0; a < 3; a++)
        for (int i = 0; i < (a ? 2 : 1); i++) {
            __m512i ci = i ? _mm512_add_epi32(c[a], _mm512_set1_epi32(1)) : c[a];
            __m512i in = _mm512_mullo_epi32(_mm512_and_si512(ci, three), _mm512_set1_epi32(unit[a]));
            o3[a][i] = _mm512_add_epi32(_mm512_mullo_epi32(_mm512_srli_epi32(ci, 2), _mm512_set1_epi32(vx->stride[a])), in);
        }
}

/* Voxel records of 16 lanes, lanes 0-7 in a and 8-15 in b (a qword a
 * lane), as floats: the value and the doubled gradient (corner8 in
 * volume_dvr8.c). The dwords of the 16 records split by two permutes. */
static inline void records16(__m512i a, __m512i b, __m512 *val, __m512 *gx, __m512 *gy, __m512 *gz)
{
    /* dword 0 of each record = gx | gy << 16, dword 1 = gz | value << 16 */
    const __m512i even = _mm512_setr_epi32(0, 2, 4, 6, 8, 10, 12, 14, 16, 18, 20, 22, 24, 26, 28, 30);
    const __m512i odd = _mm512_setr_epi32(1, 3, 5, 7, 9, 11, 13, 15, 17, 19, 21, 23, 25, 27, 29, 31);
    __m512i xy = _mm512_permutex2var_epi32(a, even, b), zv = _mm512_permutex2var_epi32(a, odd, b);
    *gx = _mm512_cvtepi32_ps(_mm512_srai_epi32(_mm512_slli_epi32(xy, 16), 16));
    *gy = _mm512_cvtepi32_ps(_mm512_srai_epi32(xy, 16));
    *gz = _mm512_cvtepi32_ps(_mm512_srai_epi32(_mm512_slli_epi32(zv, 16), 16));
    *val = _mm512_cvtepi32_ps(_mm512_srai_epi32(zv, 16));
}

/* The two corners along x of the 16 lanes' cells at records rec (x0) and
 * rec + 1 (x1, the cache's rows keep them neighbours): one 16-byte load a
 * lane, 4 lanes a register, then the even and odd qwords of each pair of
 * registers are the x0 and x1 records of 8 lanes. Half the loads and
 * shuffles of fetching the 16 corners one by one. The offsets go through
 * memory: extracting them from the vector costs a shuffle each. */
static inline void corner_pairs16(const long long *G, __m512i rec, __m512i x0[2], __m512i x1[2])
{
    struct { int o[16]; } k;
    _mm512_storeu_si512((void *)k.o, rec);
    __asm__("" : "+m"(k));
    __m512i p[4];
    for (int j = 0; j < 4; j++) {
        const int *o = k.o + 4 * j;
        __m512i z = _mm512_castsi128_si512(_mm_loadu_si128((const __m128i *)(const void *)(G + o[0])));
        z = _mm512_inserti32x4(z, _mm_loadu_si128((const __m128i *)(const void *)(G + o[1])), 1);
        z = _mm512_inserti32x4(z, _mm_loadu_si128((const __m128i *)(const void *)(G + o[2])), 2);
        p[j] = _mm512_inserti32x4(z, _mm_loadu_si128((const __m128i *)(const void *)(G + o[3])), 3);
    }
    const __m512i even = _mm512_setr_epi64(0, 2, 4, 6, 8, 10, 12, 14), odd = _mm512_setr_epi64(1, 3, 5, 7, 9, 11, 13, 15);
    x0[0] = _mm512_permutex2var_epi64(p[0], even, p[1]), x0[1] = _mm512_permutex2var_epi64(p[2], even, p[3]);
    x1[0] = _mm512_permutex2var_epi64(p[0], odd, p[1]), x1[1] = _mm512_permutex2var_epi64(p[2], odd, p[3]);
}

/* sample8 (volume_dvr8.c) in 16 lanes: trilinear value and gradient, the
 * scalar loop's weights and sum order, the doubled gradients halved once. */
static inline __attribute__((always_inline)) void sample16(const dvr_voxels *vx, const long long *G, const __m512i c[3],
                                                           const __m512 l[3], int shade, __m512 *val_out, __m512 *gx_out,
                                                           __m512 *gy_out, __m512 *gz_out)
{
    const __m512 one = _mm512_set1_ps(1.0f), zero = _mm512_setzero_ps();
    __m512 w[8];
    {
        __m512 x0 = _mm512_sub_ps(one, l[0]), y0 = _mm512_sub_ps(one, l[1]), z0 = _mm512_sub_ps(one, l[2]);
        __m512 a00 = _mm512_mul_ps(x0, y0), a10 = _mm512_mul_ps(l[0], y0);
        __m512 a01 = _mm512_mul_ps(x0, l[1]), a11 = _mm512_mul_ps(l[0], l[1]);
        w[0] = _mm512_mul_ps(a00, z0), w[1] = _mm512_mul_ps(a10, z0);
        w[2] = _mm512_mul_ps(a01, z0), w[3] = _mm512_mul_ps(a11, z0);
        w[4] = _mm512_mul_ps(a00, l[2]), w[5] = _mm512_mul_ps(a10, l[2]);
        w[6] = _mm512_mul_ps(a01, l[2]), w[7] = _mm512_mul_ps(a11, l[2]);
    }
    __m512i o3[3][2];
    corner_offsets16(vx, c, o3);
    __m512 val = zero, gx = zero, gy = zero, gz = zero;
#pragma GCC unroll 4
    for (int yz = 0; yz < 4; yz++) { /* corners 2 yz (x0) and 2 yz + 1 (x1), in the scalar loop's order */
        __m512i r0[2], r1[2];
        corner_pairs16(G, _mm512_add_epi32(_mm512_add_epi32(o3[0][0], o3[1][yz & 1]), o3[2][yz >> 1]), r0, r1);
        for (int x = 0; x < 2; x++) {
            const __m512i *r = x ? r1 : r0;
            __m512 cv, cgx, cgy, cgz;
            records16(r[0], r[1], &cv, &cgx, &cgy, &cgz);
            __m512 wq = w[2 * yz + x];
            val = _mm512_add_ps(val, _mm512_mul_ps(wq, cv));
            if (shade) {
                gx = _mm512_add_ps(gx, _mm512_mul_ps(wq, cgx));
                gy = _mm512_add_ps(gy, _mm512_mul_ps(wq, cgy));
                gz = _mm512_add_ps(gz, _mm512_mul_ps(wq, cgz));
            }
        }
    }
    if (shade) {
        const __m512 half = _mm512_set1_ps(0.5f);
        gx = _mm512_mul_ps(gx, half), gy = _mm512_mul_ps(gy, half), gz = _mm512_mul_ps(gz, half);
    }
    *val_out = val, *gx_out = gx, *gy_out = gy, *gz_out = gz;
}

/* The transfer function at the values val: tf_pos, then the table's mu and
 * colour (e[0], e[1..3]) between bins bin and bin + 1. A lane's two
 * neighbouring 16-byte entries are one 32-byte load; rows are paired into
 * zmm registers as lanes (j, j + 4) and (j + 8, j + 12), so that a 4x4
 * transpose in each 128-bit block and one block shuffle leave every channel
 * in lane order. */
static inline void tf_sample16(const dvr_march *m, const rtrt_transfer_function *tf, __m512 val, __m512 e[4])
{
    const __m512 zero = _mm512_setzero_ps();
    __m512 x = _mm512_sub_ps(_mm512_add_ps(_mm512_mul_ps(_mm512_set1_ps(m->vs), val), _mm512_set1_ps(m->vo)),
                             _mm512_set1_ps(m->shift));
    x = _mm512_mul_ps(_mm512_sub_ps(x, _mm512_set1_ps(tf->lo)), _mm512_set1_ps(tf->scale));
    x = _mm512_min_ps(_mm512_max_ps(x, zero), _mm512_set1_ps((float)(TF_BINS - 1)));
    __m512i bin = _mm512_min_epi32(_mm512_cvttps_epi32(x), _mm512_set1_epi32(TF_BINS - 2));
    __m512 fr = _mm512_sub_ps(x, _mm512_cvtepi32_ps(bin));
    struct { int o[16]; } k; /* through memory, as corner_pairs16 */
    _mm512_storeu_si512((void *)k.o, bin);
    __asm__("" : "+m"(k));
    const int *bins = k.o;
    __m512 z[8];
    for (int j = 0; j < 4; j++) {
        z[j] = _mm512_insertf32x8(_mm512_castps256_ps512(_mm256_loadu_ps(tf->mrgb[bins[j]])), _mm256_loadu_ps(tf->mrgb[bins[j + 4]]), 1);
        z[j + 4] = _mm512_insertf32x8(_mm512_castps256_ps512(_mm256_loadu_ps(tf->mrgb[bins[j + 8]])),
                                      _mm256_loadu_ps(tf->mrgb[bins[j + 12]]), 1);
    }
    /* in each 128-bit block: rows z[0..3] (z[4..7]) of (mu, r, g, b) to channels */
    __m512 u[4], w[4];
    for (int h = 0; h < 2; h++) {
        const __m512 *q = z + 4 * h;
        __m512 t0 = _mm512_unpacklo_ps(q[0], q[1]), t1 = _mm512_unpacklo_ps(q[2], q[3]);
        __m512 t2 = _mm512_unpackhi_ps(q[0], q[1]), t3 = _mm512_unpackhi_ps(q[2], q[3]);
        __m512 *p = h ? w : u;
        p[0] = _mm512_shuffle_ps(t0, t1, 0x44), p[1] = _mm512_shuffle_ps(t0, t1, 0xee);
        p[2] = _mm512_shuffle_ps(t2, t3, 0x44), p[3] = _mm512_shuffle_ps(t2, t3, 0xee);
    }
    /* blocks of u: entry bin of lanes 0-3, bin + 1 of 0-3, bin of 4-7, bin + 1 of 4-7; w: lanes 8-15 likewise */
    for (int ch = 0; ch < 4; ch++) {
        __m512 e0 = _mm512_shuffle_f32x4(u[ch], w[ch], _MM_SHUFFLE(2, 0, 2, 0));
        __m512 e1 = _mm512_shuffle_f32x4(u[ch], w[ch], _MM_SHUFFLE(3, 1, 3, 1));
        e[ch] = _mm512_add_ps(e0, _mm512_mul_ps(_mm512_sub_ps(e1, e0), fr));
    }
}

/* A step's opacity, 1 - exp(-mu mu_scale len). */
static inline __m512 alpha16(const dvr_march *m, __m512 mu, __m512 len)
{
    __m512 neg_mu = _mm512_xor_ps(mu, _mm512_set1_ps(-0.0f));
    return _mm512_sub_ps(_mm512_set1_ps(1.0f), exp_neg16(_mm512_mul_ps(_mm512_mul_ps(neg_mu, _mm512_set1_ps(m->mu_scale)), len)));
}

/* The headlight (lt, per lane) through the voxel-space gradient g: the colours e[1..3] lit (shade8). */
static inline void shade16(const dvr_march *m, const volume_instance *vi, __m512 gx, __m512 gy, __m512 gz,
                           const __m512 lt[3], __m512 e[4])
{
    const __m512 one = _mm512_set1_ps(1.0f);
    __m512 wx, wy, wz;
    if (vi->oblique) {
        __m512 *wo[3] = {&wx, &wy, &wz};
        for (int a = 0; a < 3; a++)
            *wo[a] = _mm512_add_ps(_mm512_add_ps(_mm512_mul_ps(_mm512_set1_ps(vi->inv[0][a]), gx),
                                                 _mm512_mul_ps(_mm512_set1_ps(vi->inv[1][a]), gy)),
                                   _mm512_mul_ps(_mm512_set1_ps(vi->inv[2][a]), gz));
    } else {
        wx = _mm512_mul_ps(gx, _mm512_set1_ps(m->inv_sp[0]));
        wy = _mm512_mul_ps(gy, _mm512_set1_ps(m->inv_sp[1]));
        wz = _mm512_mul_ps(gz, _mm512_set1_ps(m->inv_sp[2]));
    }
    __m512 g2 = _mm512_add_ps(_mm512_add_ps(_mm512_mul_ps(wx, wx), _mm512_mul_ps(wy, wy)), _mm512_mul_ps(wz, wz));
    __m512 dl = _mm512_add_ps(_mm512_add_ps(_mm512_mul_ps(wx, lt[0]), _mm512_mul_ps(wy, lt[1])), _mm512_mul_ps(wz, lt[2]));
    dl = _mm512_abs_ps(dl);
    __m512 ndl = _mm512_maskz_div_ps(_mm512_cmp_ps_mask(g2, _mm512_set1_ps(1e-20f), _CMP_GT_OQ), dl, _mm512_sqrt_ps(g2));
    __m512 s = _mm512_mul_ps(ndl, ndl); /* ndl^32 by squaring */
    s = _mm512_mul_ps(s, s), s = _mm512_mul_ps(s, s), s = _mm512_mul_ps(s, s), s = _mm512_mul_ps(s, s);
    __m512 kd = _mm512_add_ps(_mm512_set1_ps(DVR_AMBIENT), _mm512_mul_ps(_mm512_set1_ps(DVR_DIFFUSE), ndl));
    __m512 ks = _mm512_mul_ps(_mm512_set1_ps(DVR_SPECULAR), s);
    for (int ch = 1; ch < 4; ch++) e[ch] = _mm512_min_ps(_mm512_add_ps(_mm512_mul_ps(e[ch], kd), ks), one);
}

int volume_dvr_march_rays16(const dvr_march *ms, unsigned lanes_in, const dvr_voxels *vx, dvr_result *out)
{
    const dvr_march *m = &ms[__builtin_ctz(lanes_in)]; /* what the lanes share: volume, style, step */
    const volume_instance *vi = m->vi;
    const rtrt_transfer_function *tf = m->tf;
    const int skip = m->skip, early = m->early, shade = m->shade;
    const float stop_at = m->stop_at, dt = m->dt;
    const long long *G = (const long long *)(const void *)vx->g;
    const __m512 zero = _mm512_setzero_ps(), one = _mm512_set1_ps(1.0f);
    /* the lanes' rays; a lane without one copies the first (never composited) */
    float fo[3][16], fd[3][16], fi[3][16], ft0[16], fts[16], fl[3][16];
    int fn[16], fk[16];
    for (int l = 0; l < 16; l++) {
        const dvr_march *ml = (lanes_in >> l) & 1u ? &ms[l] : m;
        for (int a = 0; a < 3; a++) fo[a][l] = ml->o[a], fd[a][l] = ml->d[a], fi[a][l] = ml->inv_d[a];
        ft0[l] = ml->t0, fts[l] = ml->t_stop, fn[l] = ml->n, fk[l] = 0;
        fl[0][l] = ml->light.x, fl[1][l] = ml->light.y, fl[2][l] = ml->light.z;
    }
    __m512 o[3], d[3], lt[3], inv[3];
    m16 fin[3]; /* the jumps' 1 / d, and where it is finite */
    for (int a = 0; a < 3; a++) {
        o[a] = _mm512_loadu_ps(fo[a]), d[a] = _mm512_loadu_ps(fd[a]), lt[a] = _mm512_loadu_ps(fl[a]);
        inv[a] = _mm512_loadu_ps(fi[a]);
        fin[a] = _mm512_cmp_ps_mask(_mm512_abs_ps(inv[a]), _mm512_set1_ps(INFINITY), _CMP_LT_OQ);
    }
    const __m512 t0 = _mm512_loadu_ps(ft0), ts = _mm512_loadu_ps(fts);
    const __m512i nn = _mm512_loadu_si512((const void *)fn);
    __m512i kk = _mm512_setzero_si512();
    __m512 cr = zero, cg = zero, cb = zero, A = zero, th = _mm512_set1_ps(INFINITY);
    m16 live = (m16)lanes_in, term = 0;
    while (live) {
        __m512 mid, len, l[3];
        __m512i c[3];
        steps16(t0, ts, dt, kk, &mid, &len);
        cells16(m, o, d, mid, c, l);
        if (skip && m->dist) {
            m16 empty;
            while ((empty = live & (m16)~shown16(m, c))) {
                jump16(m, o, d, inv, fin, t0, ts, nn, c, empty, &kk);
                live &= _mm512_cmpgt_epi32_mask(nn, kk);
                if (!live) break;
                steps16(t0, ts, dt, kk, &mid, &len);
                cells16(m, o, d, mid, c, l);
            }
            if (!live) break;
        } else if (skip) {
            m16 empty = live & (m16)~shown16(m, c);
            if (empty) { /* those lanes jump, each by the scalar rule, to a sample in a visible block */
                int cx[16], cy[16], cz[16];
                _mm512_storeu_si512((void *)fk, kk);
                _mm512_storeu_si512((void *)cx, c[0]);
                _mm512_storeu_si512((void *)cy, c[1]);
                _mm512_storeu_si512((void *)cz, c[2]);
                for (unsigned todo = empty; todo; todo &= todo - 1) {
                    int j = __builtin_ctz(todo);
                    int cj[3] = {cx[j], cy[j], cz[j]};
                    size_t id;
                    int kn = dvr_skip_to(&ms[j], fk[j], cj, &id);
                    fk[j] = kn;
                    if (kn >= fn[j]) live &= (m16) ~(1u << j);
                }
                if (!live) break;
                kk = _mm512_loadu_si512((const void *)fk);
                steps16(t0, ts, dt, kk, &mid, &len);
                cells16(m, o, d, mid, c, l);
            }
        }
        __m512 val, gx, gy, gz;
        sample16(vx, G, c, l, shade, &val, &gx, &gy, &gz);
        __m512 e[4];
        tf_sample16(m, tf, val, e);
        m16 vis = _mm512_cmp_ps_mask(e[0], zero, _CMP_GT_OQ) & live;
        if (vis) {
            __m512 alpha = alpha16(m, e[0], len);
            if (shade) shade16(m, vi, gx, gy, gz, lt, e);
            /* front to back, each lane its own ray: the scalar loop's composite, in the lanes with a visible sample */
            __m512 wgt = _mm512_mul_ps(_mm512_sub_ps(one, A), alpha);
            cr = _mm512_mask_add_ps(cr, vis, cr, _mm512_mul_ps(wgt, e[1]));
            cg = _mm512_mask_add_ps(cg, vis, cg, _mm512_mul_ps(wgt, e[2]));
            cb = _mm512_mask_add_ps(cb, vis, cb, _mm512_mul_ps(wgt, e[3]));
            A = _mm512_mask_add_ps(A, vis, A, wgt);
            m16 half = vis & _mm512_cmp_ps_mask(A, _mm512_set1_ps(0.5f), _CMP_GE_OQ) &
                       _mm512_cmp_ps_mask(th, _mm512_set1_ps(INFINITY), _CMP_EQ_OQ);
            th = _mm512_mask_mov_ps(th, half, mid);
            if (early) {
                m16 stop;
                if (stop_at > 0.0f) {
                    stop = _mm512_cmp_ps_mask(A, _mm512_set1_ps(stop_at), _CMP_GE_OQ) & vis;
                } else { /* dvr_done's first test in 16 lanes; the rest for the few lanes past it */
                    stop = _mm512_cmp_ps_mask(_mm512_sub_ps(one, A), _mm512_set1_ps(0.0087f), _CMP_LT_OQ) & vis;
                    if (stop) {
                        float fa[16], fr[16], fg[16], fb[16];
                        _mm512_storeu_ps(fa, A), _mm512_storeu_ps(fr, cr), _mm512_storeu_ps(fg, cg), _mm512_storeu_ps(fb, cb);
                        for (unsigned t = stop; t; t &= t - 1) {
                            int j = __builtin_ctz(t);
                            if (!dvr_done(v3(fr[j], fg[j], fb[j]), fa[j])) stop &= (m16) ~(1u << j);
                        }
                    }
                }
                term |= stop;
                live &= (m16)~stop;
            }
        }
        kk = _mm512_add_epi32(kk, _mm512_set1_epi32(1));
        live &= _mm512_cmpgt_epi32_mask(nn, kk);
    }
    float fa[16], fr[16], fg[16], fb[16], fh[16];
    _mm512_storeu_ps(fa, A), _mm512_storeu_ps(fr, cr), _mm512_storeu_ps(fg, cg), _mm512_storeu_ps(fb, cb);
    _mm512_storeu_ps(fh, th);
    for (unsigned t = lanes_in; t; t &= t - 1) {
        int j = __builtin_ctz(t);
        out[j].c = v3(fr[j], fg[j], fb[j]);
        out[j].a = fa[j];
        out[j].t_half = fh[j];
        out[j].terminated = (term >> j) & 1u;
    }
    return 1;
}
#else
int volume_dvr_march_rays16(const dvr_march *m, unsigned lanes, const dvr_voxels *vx, dvr_result *out)
{
    (void)m, (void)lanes, (void)vx, (void)out;
    return 0; /* no AVX-512 in this build: two 8-wide marches */
}
#endif
