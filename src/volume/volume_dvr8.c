/* volume_dvr8.c — the DVR march 8 samples at a time with AVX2.
 *
 * The scalar march (volume_dvr.c) is one long chain a sample: position,
 * cell, 8 corner loads, trilinear value, table, exp, gradient, shading,
 * composite, with a branch on the cell changing (60 % of samples at step
 * 0.5) and on the sample being visible, and the exp polynomial's 7 dependent
 * steps. Here 8 samples take each of those steps together, lane
 * by lane, and only the composite (which needs the light still let through
 * by the samples in front) walks the 8 in order, checking early termination
 * after each as the scalar loop does. Every lane does exactly the scalar
 * loop's operations in its order (IEEE single precision, no FMA: this file
 * is built with -mno-fma -ffp-contract=off, as scene_trace8.c), so each
 * sample's value, colour and opacity, and so the image, are the same bits
 * (tests/test_dvr.c simd compares the two marches).
 *
 * The 8 corners of each lane's cell come from the volume's DVR cache (4
 * int16 a voxel: twice the gradient and the value, volume_dvr.c), a
 * 16-byte load a lane for each pair along x and a few shuffles
 * (corner_pairs8: faster on this EPYC than 8-lane gathers), so a lane
 * needs no test for "same cell as before". Empty-space skipping keeps the scalar rule: a sample is
 * marched iff its level-0 macrocell is visible under the transfer
 * function, and the first sample in an empty one jumps past the largest
 * empty block around it (dvr_skip_to). Consecutive samples are sorted so 8
 * at a time (active8) and the marched ones queued, so a batch is 8 samples
 * of the ray in order, not 8 consecutive ones: empty blocks cut the MRI's
 * rays every few samples. */
#include "volume_dvr_march.h"

#ifdef __AVX2__
#include <immintrin.h>
#include <string.h>

/* dvr_exp_neg (volume_dvr.c), lane by lane: the same operations in the same order. */
static inline __m256 exp_neg8(__m256 x)
{
    __m256 y = _mm256_mul_ps(x, _mm256_set1_ps(1.44269504f));
    __m256 ok = _mm256_cmp_ps(y, _mm256_set1_ps(-125.0f), _CMP_GT_OQ);
    __m256i n = _mm256_cvttps_epi32(_mm256_sub_ps(y, _mm256_set1_ps(0.5f)));
    __m256 f = _mm256_mul_ps(_mm256_sub_ps(y, _mm256_cvtepi32_ps(n)), _mm256_set1_ps(0.69314718f));
    __m256 t = _mm256_add_ps(_mm256_set1_ps(1.0f / 120), _mm256_mul_ps(f, _mm256_set1_ps(1.0f / 720)));
    t = _mm256_add_ps(_mm256_set1_ps(1.0f / 24), _mm256_mul_ps(f, t));
    t = _mm256_add_ps(_mm256_set1_ps(1.0f / 6), _mm256_mul_ps(f, t));
    t = _mm256_add_ps(_mm256_set1_ps(0.5f), _mm256_mul_ps(f, t));
    t = _mm256_add_ps(_mm256_set1_ps(1.0f), _mm256_mul_ps(f, t));
    __m256 p = _mm256_add_ps(_mm256_set1_ps(1.0f), _mm256_mul_ps(f, t));
    __m256 two = _mm256_castsi256_ps(_mm256_slli_epi32(_mm256_add_epi32(n, _mm256_set1_epi32(127)), 23));
    return _mm256_and_ps(_mm256_mul_ps(p, two), ok);
}

/* Voxel records of 8 lanes as floats: value and gradient, the gradient as
 * the cache keeps it: twice the true one. a holds the records of lanes 0,
 * 1 | 4, 5 (a qword each), b those of 2, 3 | 6, 7. The callers halve the
 * interpolated sum once instead of each corner: every partial sum is then
 * exactly twice the scalar loop's (scaling by 2 is exact in binary
 * floating point, and these sums, multiples of at least 2^-72 below 2^20,
 * neither overflow nor come near the subnormals), so the halved sum is the
 * same bits, for 3 multiplies a sample, not 24. */
static inline void records8(__m256 a, __m256 b, __m256 *val, __m256 *gx, __m256 *gy, __m256 *gz)
{
    /* dword 0 of each voxel = gx | gy << 16, dword 1 = gz | value << 16 */
    __m256i xy = _mm256_castps_si256(_mm256_shuffle_ps(a, b, 0x88));
    __m256i zv = _mm256_castps_si256(_mm256_shuffle_ps(a, b, 0xdd));
    *gx = _mm256_cvtepi32_ps(_mm256_srai_epi32(_mm256_slli_epi32(xy, 16), 16));
    *gy = _mm256_cvtepi32_ps(_mm256_srai_epi32(xy, 16));
    *gz = _mm256_cvtepi32_ps(_mm256_srai_epi32(_mm256_slli_epi32(zv, 16), 16));
    *val = _mm256_cvtepi32_ps(_mm256_srai_epi32(zv, 16));
}

/* The two corners along x of the 8 lanes' cells at records rec (x0) and
 * rec + 1 (x1: the cache keeps them neighbours, dvr_voxels): one 16-byte
 * load a lane, lanes j and j + 4 in a register, and the low and high
 * qwords of each pair of registers are records8's a and b of x0 and of x1.
 * Half the loads and shuffles of fetching the 8 corners one by one; the
 * offsets go through memory (extracting them costs a shuffle each). */
static inline void corner_pairs8(const long long *G, __m256i rec, __m256 x0[2], __m256 x1[2])
{
    struct { int o[8]; } k;
    _mm256_storeu_si256((__m256i *)(void *)k.o, rec);
    __asm__("" : "+m"(k));
    __m256i q[4];
    for (int j = 0; j < 4; j++)
        q[j] = _mm256_inserti128_si256(_mm256_castsi128_si256(_mm_loadu_si128((const __m128i *)(const void *)(G + k.o[j]))),
                                       _mm_loadu_si128((const __m128i *)(const void *)(G + k.o[j + 4])), 1);
    x0[0] = _mm256_castsi256_ps(_mm256_unpacklo_epi64(q[0], q[1])), x0[1] = _mm256_castsi256_ps(_mm256_unpacklo_epi64(q[2], q[3]));
    x1[0] = _mm256_castsi256_ps(_mm256_unpackhi_epi64(q[0], q[1])), x1[1] = _mm256_castsi256_ps(_mm256_unpackhi_epi64(q[2], q[3]));
}

/* The table entries bin and bin + 1 of each lane, channel by channel (mu,
 * r, g, b): the two neighbouring 16-byte entries are one 32-byte load a
 * lane, then a 4x4 transpose in each half (8 loads and 16 shuffles instead
 * of 8 gathers of 8). */
static inline void table8(const rtrt_transfer_function *tf, __m256i bin, __m256 e0[4], __m256 e1[4])
{
    int bins[8];
    _mm256_storeu_si256((__m256i *)bins, bin);
    __m256 row[8];
    for (int j = 0; j < 8; j++) row[j] = _mm256_loadu_ps(tf->mrgb[bins[j]]);
    for (int h = 0; h < 2; h++) {
        __m256 q[4];
        for (int j = 0; j < 4; j++) /* the immediate must be one at -O0 too */
            q[j] = h ? _mm256_permute2f128_ps(row[j], row[j + 4], 0x31) : _mm256_permute2f128_ps(row[j], row[j + 4], 0x20);
        __m256 t0 = _mm256_unpacklo_ps(q[0], q[1]), t1 = _mm256_unpacklo_ps(q[2], q[3]);
        __m256 t2 = _mm256_unpackhi_ps(q[0], q[1]), t3 = _mm256_unpackhi_ps(q[2], q[3]);
        __m256 *e = h ? e1 : e0;
        e[0] = _mm256_shuffle_ps(t0, t1, 0x44), e[1] = _mm256_shuffle_ps(t0, t1, 0xee);
        e[2] = _mm256_shuffle_ps(t2, t3, 0x44), e[3] = _mm256_shuffle_ps(t2, t3, 0xee);
    }
}

/* The step [ta, tb] of samples kk and its middle: the scalar loop's arithmetic. */
static inline void steps8(const dvr_march *m, __m256i kk, __m256 *mid, __m256 *len)
{
    const __m256 t0 = _mm256_set1_ps(m->t0), dt = _mm256_set1_ps(m->dt);
    __m256 ta = _mm256_add_ps(t0, _mm256_mul_ps(_mm256_cvtepi32_ps(kk), dt));
    __m256 tb = _mm256_add_ps(t0, _mm256_mul_ps(_mm256_cvtepi32_ps(_mm256_add_epi32(kk, _mm256_set1_epi32(1))), dt));
    tb = _mm256_min_ps(tb, _mm256_set1_ps(m->t_stop)); /* tb < t_stop ? tb : t_stop */
    *mid = _mm256_mul_ps(_mm256_set1_ps(0.5f), _mm256_add_ps(ta, tb));
    *len = _mm256_sub_ps(tb, ta);
}

/* The cell of the samples at mid and the position in it. */
static inline void cells8(const dvr_march *m, __m256 mid, __m256i c[3], __m256 l[3])
{
    for (int a = 0; a < 3; a++) {
        __m256 p = _mm256_add_ps(_mm256_set1_ps(m->o[a]), _mm256_mul_ps(_mm256_set1_ps(m->d[a]), mid));
        /* p > 0 ? p : 0 (NaN: 0), then x < x_hi ? x : x_hi */
        __m256 x = _mm256_min_ps(_mm256_max_ps(p, _mm256_setzero_ps()), _mm256_set1_ps(m->x_hi[a]));
        c[a] = _mm256_min_epi32(_mm256_cvttps_epi32(x), _mm256_set1_epi32(m->c_hi[a]));
        l[a] = _mm256_sub_ps(x, _mm256_cvtepi32_ps(c[a]));
    }
}

/* Which of the `lanes` samples k, k+1, ... are marched (bit j: sample k+j),
 * by the scalar rule: a sample in a visible level-0 macrocell is, the first
 * in an empty one jumps to dvr_skip_to's sample. *next: the first sample
 * this does not decide. */
static inline unsigned active8(const dvr_march *m, int k, int lanes, int *next)
{
    const rtrt_volume *v = m->v;
    const macro_level *L0 = &v->macro[0];
    __m256 mid, len;
    steps8(m, _mm256_add_epi32(_mm256_set1_epi32(k), _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7)), &mid, &len);
    __m256i c[3];
    __m256 l[3];
    cells8(m, mid, c, l);
    const __m128i sh = _mm_cvtsi32_si128(L0->shift);
    __m256i bid = _mm256_srl_epi32(c[2], sh);
    bid = _mm256_add_epi32(_mm256_srl_epi32(c[1], sh), _mm256_mullo_epi32(_mm256_set1_epi32(L0->dims[1]), bid));
    bid = _mm256_add_epi32(_mm256_srl_epi32(c[0], sh), _mm256_mullo_epi32(_mm256_set1_epi32(L0->dims[0]), bid));
    unsigned all = (1u << lanes) - 1, shown = 0;
    int cx[8], cy[8], cz[8];
    _mm256_storeu_si256((__m256i *)cx, c[0]);
    _mm256_storeu_si256((__m256i *)cy, c[1]);
    _mm256_storeu_si256((__m256i *)cz, c[2]);
    if (m->vis) { /* the thread's bitmap: bit id of the word id / 32 */
        __m256i word = _mm256_i32gather_epi32((const int *)(const void *)m->vis, _mm256_srli_epi32(bid, 5), 4);
        __m256i bit = _mm256_srlv_epi32(word, _mm256_and_si256(bid, _mm256_set1_epi32(31)));
        bit = _mm256_slli_epi32(bit, 31);
        shown = (unsigned)_mm256_movemask_ps(_mm256_castsi256_ps(bit)) & all;
    } else {
        int ids[8];
        _mm256_storeu_si256((__m256i *)ids, bid);
        for (int j = 0; j < lanes; j++) shown |= (unsigned)dvr_block_visible(m, (size_t)ids[j]) << j;
    }
    unsigned act = 0;
    *next = k + lanes;
    for (int j = 0; j < lanes;) {
        unsigned from = all & (~0u << j), empty = from & ~shown;
        if (!empty) {
            act |= from;
            break;
        }
        int e = __builtin_ctz(empty);
        act |= from & ((1u << e) - 1);
        int ce[3] = {cx[e], cy[e], cz[e]};
        size_t id;
        int kn = dvr_skip_to(m, k + e, ce, &id);
        if (kn >= k + lanes) {
            *next = kn;
            break;
        }
        j = kn - k;
    }
    return act;
}

/* The cells' corner records: o3[axis][0 or 1], corner q = x (q & 1), y (q >> 1 & 1), z (q >> 2):
 * (i >> 2) * stride + (i & 3) * unit (dvr_voxels). Along x only the low
 * corner (o3[0][1] is not set): the high one is the record after it. */
static inline void corner_offsets8(const dvr_voxels *vx, const __m256i c[3], __m256i o3[3][2])
{
    const __m256i three = _mm256_set1_epi32(3);
    const int unit[3] = {1, DVR_G_ROW, DVR_G_ROW * DVR_G_BRICK};
    for (int a = 0; a < 3; a++)
        for (int i = 0; i < (a ? 2 : 1); i++) {
            __m256i ci = i ? _mm256_add_epi32(c[a], _mm256_set1_epi32(1)) : c[a];
            __m256i in = _mm256_mullo_epi32(_mm256_and_si256(ci, three), _mm256_set1_epi32(unit[a]));
            o3[a][i] = _mm256_add_epi32(_mm256_mullo_epi32(_mm256_srli_epi32(ci, 2), _mm256_set1_epi32(vx->stride[a])), in);
        }
}

/* The value (and, where shade, the gradient) at 8 points: cells c with
 * fractions l, trilinear over the 8 corners as the scalar loop weights and
 * sums them, the cache's doubled gradients halved once at the end. Inlined
 * into both marches (one ray's 8 samples, 8 rays' one sample each). */
static inline __attribute__((always_inline)) void sample8(const dvr_voxels *vx, const long long *G,
                                                          const __m256i c[3], const __m256 l[3], int shade,
                                                          __m256 *val_out, __m256 *gx_out, __m256 *gy_out,
                                                          __m256 *gz_out)
{
    const __m256 one = _mm256_set1_ps(1.0f), zero = _mm256_setzero_ps();
    __m256 w[8];
    {
        __m256 x0 = _mm256_sub_ps(one, l[0]), y0 = _mm256_sub_ps(one, l[1]), z0 = _mm256_sub_ps(one, l[2]);
        __m256 a00 = _mm256_mul_ps(x0, y0), a10 = _mm256_mul_ps(l[0], y0);
        __m256 a01 = _mm256_mul_ps(x0, l[1]), a11 = _mm256_mul_ps(l[0], l[1]);
        w[0] = _mm256_mul_ps(a00, z0), w[1] = _mm256_mul_ps(a10, z0);
        w[2] = _mm256_mul_ps(a01, z0), w[3] = _mm256_mul_ps(a11, z0);
        w[4] = _mm256_mul_ps(a00, l[2]), w[5] = _mm256_mul_ps(a10, l[2]);
        w[6] = _mm256_mul_ps(a01, l[2]), w[7] = _mm256_mul_ps(a11, l[2]);
    }
    __m256i o3[3][2];
    corner_offsets8(vx, c, o3);
    __m256 val = zero, gx = zero, gy = zero, gz = zero;
#pragma GCC unroll 4 /* the corners' loads overlap (about 4 % of the march) */
    for (int yz = 0; yz < 4; yz++) { /* corners 2 yz (x0) and 2 yz + 1 (x1), in the scalar loop's order */
        __m256 r[2][2];
        corner_pairs8(G, _mm256_add_epi32(_mm256_add_epi32(o3[0][0], o3[1][yz & 1]), o3[2][yz >> 1]), r[0], r[1]);
        for (int x = 0; x < 2; x++) {
            __m256 cv, cgx, cgy, cgz, wq = w[2 * yz + x];
            records8(r[x][0], r[x][1], &cv, &cgx, &cgy, &cgz);
            val = _mm256_add_ps(val, _mm256_mul_ps(wq, cv));
            if (shade) {
                gx = _mm256_add_ps(gx, _mm256_mul_ps(wq, cgx));
                gy = _mm256_add_ps(gy, _mm256_mul_ps(wq, cgy));
                gz = _mm256_add_ps(gz, _mm256_mul_ps(wq, cgz));
            }
        }
    }
    if (shade) { /* the cache's doubled gradients, halved once (records8) */
        const __m256 half = _mm256_set1_ps(0.5f);
        gx = _mm256_mul_ps(gx, half), gy = _mm256_mul_ps(gy, half), gz = _mm256_mul_ps(gz, half);
    }
    *val_out = val, *gx_out = gx, *gy_out = gy, *gz_out = gz;
}

/* The transfer function at the values val: tf_pos, then the table's mu and colour (e[0], e[1..3]). */
static inline void tf_sample8(const dvr_march *m, const rtrt_transfer_function *tf, __m256 val, __m256 e[4])
{
    const __m256 zero = _mm256_setzero_ps();
    __m256 x = _mm256_sub_ps(_mm256_add_ps(_mm256_mul_ps(_mm256_set1_ps(m->vs), val), _mm256_set1_ps(m->vo)),
                             _mm256_set1_ps(m->shift));
    x = _mm256_mul_ps(_mm256_sub_ps(x, _mm256_set1_ps(tf->lo)), _mm256_set1_ps(tf->scale));
    x = _mm256_min_ps(_mm256_max_ps(x, zero), _mm256_set1_ps((float)(TF_BINS - 1)));
    __m256i bin = _mm256_min_epi32(_mm256_cvttps_epi32(x), _mm256_set1_epi32(TF_BINS - 2));
    __m256 fr = _mm256_sub_ps(x, _mm256_cvtepi32_ps(bin));
    __m256 e0[4], e1[4];
    table8(tf, bin, e0, e1);
    for (int ch = 0; ch < 4; ch++) e[ch] = _mm256_add_ps(e0[ch], _mm256_mul_ps(_mm256_sub_ps(e1[ch], e0[ch]), fr));
}

/* A step's opacity, 1 - exp(-mu mu_scale len). */
static inline __m256 alpha8(const dvr_march *m, __m256 mu, __m256 len)
{
    __m256 neg_mu = _mm256_xor_ps(mu, _mm256_set1_ps(-0.0f));
    return _mm256_sub_ps(_mm256_set1_ps(1.0f), exp_neg8(_mm256_mul_ps(_mm256_mul_ps(neg_mu, _mm256_set1_ps(m->mu_scale)), len)));
}

/* The headlight (lt, per lane) through the voxel-space gradient g: the colours e[1..3] lit. */
static inline void shade8(const dvr_march *m, const volume_instance *vi, __m256 gx, __m256 gy, __m256 gz,
                          const __m256 lt[3], __m256 e[4])
{
    const __m256 one = _mm256_set1_ps(1.0f);
    __m256 wx, wy, wz;
    if (vi->oblique) {
        wx = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(_mm256_set1_ps(vi->inv[0][0]), gx),
                                         _mm256_mul_ps(_mm256_set1_ps(vi->inv[1][0]), gy)),
                           _mm256_mul_ps(_mm256_set1_ps(vi->inv[2][0]), gz));
        wy = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(_mm256_set1_ps(vi->inv[0][1]), gx),
                                         _mm256_mul_ps(_mm256_set1_ps(vi->inv[1][1]), gy)),
                           _mm256_mul_ps(_mm256_set1_ps(vi->inv[2][1]), gz));
        wz = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(_mm256_set1_ps(vi->inv[0][2]), gx),
                                         _mm256_mul_ps(_mm256_set1_ps(vi->inv[1][2]), gy)),
                           _mm256_mul_ps(_mm256_set1_ps(vi->inv[2][2]), gz));
    } else {
        wx = _mm256_mul_ps(gx, _mm256_set1_ps(m->inv_sp[0]));
        wy = _mm256_mul_ps(gy, _mm256_set1_ps(m->inv_sp[1]));
        wz = _mm256_mul_ps(gz, _mm256_set1_ps(m->inv_sp[2]));
    }
    __m256 g2 = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(wx, wx), _mm256_mul_ps(wy, wy)), _mm256_mul_ps(wz, wz));
    __m256 dl = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(wx, lt[0]), _mm256_mul_ps(wy, lt[1])), _mm256_mul_ps(wz, lt[2]));
    dl = _mm256_andnot_ps(_mm256_set1_ps(-0.0f), dl);
    __m256 ndl = _mm256_and_ps(_mm256_div_ps(dl, _mm256_sqrt_ps(g2)), _mm256_cmp_ps(g2, _mm256_set1_ps(1e-20f), _CMP_GT_OQ));
    __m256 s = _mm256_mul_ps(ndl, ndl); /* ndl^32 by squaring */
    s = _mm256_mul_ps(s, s), s = _mm256_mul_ps(s, s), s = _mm256_mul_ps(s, s), s = _mm256_mul_ps(s, s);
    __m256 kd = _mm256_add_ps(_mm256_set1_ps(DVR_AMBIENT), _mm256_mul_ps(_mm256_set1_ps(DVR_DIFFUSE), ndl));
    __m256 ks = _mm256_mul_ps(_mm256_set1_ps(DVR_SPECULAR), s);
    for (int ch = 1; ch < 4; ch++) e[ch] = _mm256_min_ps(_mm256_add_ps(_mm256_mul_ps(e[ch], kd), ks), one);
}

int volume_dvr_march8(const dvr_march *m, const dvr_voxels *vx, dvr_result *out)
{
    const volume_instance *vi = m->vi;
    const rtrt_transfer_function *tf = m->tf;
    const int n = m->n, skip = m->skip, early = m->early, shade = m->shade;
    const float stop_at = m->stop_at;
    const long long *G = (const long long *)(const void *)vx->g;
    const __m256 zero = _mm256_setzero_ps();
    vec3 C = v3s(0.0f);
    float A = 0.0f;
    /* The samples to march, in order: consecutive samples are sorted into
     * marched and skipped 8 at a time, and the marched ones queued, so a
     * batch is 8 samples however the empty blocks cut the ray (about 2 a
     * batch on the MRI if the batches were runs of consecutive samples). */
    int queue[16], queued = 0;
    for (int k = 0; k < n || queued;) {
        while (queued < 8 && k < n) {
            int lanes = n - k < 8 ? n - k : 8, next = k + lanes;
            unsigned act = skip ? active8(m, k, lanes, &next) : (1u << lanes) - 1;
            for (; act; act &= act - 1) queue[queued++] = k + __builtin_ctz(act);
            k = next;
        }
        if (!queued) break;
        int valid = queued < 8 ? queued : 8;
        for (int j = valid; j < 8; j++) queue[j] = queue[valid - 1]; /* spare lanes: a copy, never composited */
        __m256i kk = _mm256_loadu_si256((const __m256i *)queue);
        queued -= valid;
        for (int j = 0; j < queued; j++) queue[j] = queue[8 + j];
        __m256 mid, len, l[3];
        __m256i c[3];
        steps8(m, kk, &mid, &len);
        cells8(m, mid, c, l);
        __m256 val, gx, gy, gz;
        sample8(vx, G, c, l, shade, &val, &gx, &gy, &gz);
        __m256 e[4];
        tf_sample8(m, tf, val, e);
        unsigned vis = (unsigned)_mm256_movemask_ps(_mm256_cmp_ps(e[0], zero, _CMP_GT_OQ)) & ((1u << valid) - 1);
        /* (8-bit values are never NaN: the scalar loop's no-data test has nothing to do here) */
        if (!vis) continue; /* nothing visible in the batch */
        __m256 alpha = alpha8(m, e[0], len);
        if (shade) {
            const __m256 lt[3] = {_mm256_set1_ps(m->light.x), _mm256_set1_ps(m->light.y), _mm256_set1_ps(m->light.z)};
            shade8(m, vi, gx, gy, gz, lt, e);
        }
        float al[8], r[8], g[8], b[8], md[8];
        _mm256_storeu_ps(al, alpha);
        _mm256_storeu_ps(r, e[1]);
        _mm256_storeu_ps(g, e[2]);
        _mm256_storeu_ps(b, e[3]);
        _mm256_storeu_ps(md, mid);
        /* front to back, as the scalar loop: each visible sample in order */
        for (; vis; vis &= vis - 1) {
            int j = __builtin_ctz(vis);
            float wgt = (1.0f - A) * al[j];
            C = v3_add(C, v3(wgt * r[j], wgt * g[j], wgt * b[j]));
            A += wgt;
            if (A >= 0.5f && out->t_half == INFINITY) out->t_half = md[j];
            if (early && (stop_at > 0.0f ? A >= stop_at : dvr_done(C, A))) {
                out->terminated = 1;
                out->c = C;
                out->a = A;
                return 1;
            }
        }
    }
    out->c = C;
    out->a = A;
    return 1;
}

/* ---- a ray a lane ----
 * Eight neighbouring rays (a 4x2 pixel block) meet the same blocks and stop
 * at about the same depth: on the MRI's benchmark frame the lanes of such
 * packets are 91 % busy (the longest ray's samples against the sum of
 * all eight). Marched side by side, the compositing is 8-wide too (the
 * sample-at-a-time form above walks its 8 in order), no queue sorts the
 * samples, and the loop has no data-dependent branch but the lanes' jumps. */

/* The middles and lengths of samples kk of the lanes (t0, t_stop per lane). */
static inline void steps_rays8(__m256 t0, __m256 ts, float dt, __m256i kk, __m256 *mid, __m256 *len)
{
    const __m256 vdt = _mm256_set1_ps(dt);
    __m256 ta = _mm256_add_ps(t0, _mm256_mul_ps(_mm256_cvtepi32_ps(kk), vdt));
    __m256 tb = _mm256_add_ps(t0, _mm256_mul_ps(_mm256_cvtepi32_ps(_mm256_add_epi32(kk, _mm256_set1_epi32(1))), vdt));
    tb = _mm256_min_ps(tb, ts);
    *mid = _mm256_mul_ps(_mm256_set1_ps(0.5f), _mm256_add_ps(ta, tb));
    *len = _mm256_sub_ps(tb, ta);
}

/* cells8 with a ray a lane. */
static inline void cells_rays8(const dvr_march *m, const __m256 o[3], const __m256 d[3], __m256 mid, __m256i c[3], __m256 l[3])
{
    for (int a = 0; a < 3; a++) {
        __m256 p = _mm256_add_ps(o[a], _mm256_mul_ps(d[a], mid));
        __m256 x = _mm256_min_ps(_mm256_max_ps(p, _mm256_setzero_ps()), _mm256_set1_ps(m->x_hi[a]));
        c[a] = _mm256_min_epi32(_mm256_cvttps_epi32(x), _mm256_set1_epi32(m->c_hi[a]));
        l[a] = _mm256_sub_ps(x, _mm256_cvtepi32_ps(c[a]));
    }
}

/* Which lanes' cells c lie in a visible level-0 block (the vis bitmap). */
static inline unsigned shown_rays8(const dvr_march *m, const __m256i c[3])
{
    const macro_level *L0 = &m->v->macro[0];
    const __m128i sh = _mm_cvtsi32_si128(L0->shift);
    __m256i bid = _mm256_srl_epi32(c[2], sh);
    bid = _mm256_add_epi32(_mm256_srl_epi32(c[1], sh), _mm256_mullo_epi32(_mm256_set1_epi32(L0->dims[1]), bid));
    bid = _mm256_add_epi32(_mm256_srl_epi32(c[0], sh), _mm256_mullo_epi32(_mm256_set1_epi32(L0->dims[0]), bid));
    __m256i word = _mm256_i32gather_epi32((const int *)(const void *)m->vis, _mm256_srli_epi32(bid, 5), 4);
    __m256i bit = _mm256_slli_epi32(_mm256_srlv_epi32(word, _mm256_and_si256(bid, _mm256_set1_epi32(31))), 31);
    return (unsigned)_mm256_movemask_ps(_mm256_castsi256_ps(bit));
}

/* Level-l block indices of cells c (8 lanes). */
static inline __m256i block_ids8(const macro_level *L, const __m256i c[3], __m256i b[3])
{
    const __m128i sh = _mm_cvtsi32_si128(L->shift);
    for (int a = 0; a < 3; a++) b[a] = _mm256_srl_epi32(c[a], sh);
    __m256i id = _mm256_add_epi32(b[1], _mm256_mullo_epi32(_mm256_set1_epi32(L->dims[1]), b[2]));
    return _mm256_add_epi32(b[0], _mm256_mullo_epi32(_mm256_set1_epi32(L->dims[0]), id));
}

/* Bit id of the bitmap `bits`, 8 lanes, as a lane mask. */
static inline unsigned bits8(const uint32_t *bits, __m256i id)
{
    __m256i word = _mm256_i32gather_epi32((const int *)(const void *)bits, _mm256_srli_epi32(id, 5), 4);
    __m256i bit = _mm256_slli_epi32(_mm256_srlv_epi32(word, _mm256_and_si256(id, _mm256_set1_epi32(31))), 31);
    return (unsigned)_mm256_movemask_ps(_mm256_castsi256_ps(bit));
}

/* Where the lanes' rays leave the boxes [lo, hi) (cells). */
static inline __m256 box_exit8(const __m256 o[3], const __m256 inv[3], const __m256 fin[3], const __m256i lo[3],
                               const __m256i hi[3])
{
    __m256 t = _mm256_set1_ps(INFINITY);
    for (int a = 0; a < 3; a++) {
        __m256 pos = _mm256_cmp_ps(inv[a], _mm256_setzero_ps(), _CMP_GT_OQ);
        __m256 plane = _mm256_blendv_ps(_mm256_cvtepi32_ps(lo[a]), _mm256_cvtepi32_ps(hi[a]), pos);
        __m256 ta = _mm256_mul_ps(_mm256_sub_ps(plane, o[a]), inv[a]);
        ta = _mm256_blendv_ps(_mm256_set1_ps(INFINITY), ta, fin[a]); /* an axis the ray does not move along */
        t = _mm256_min_ps(ta, t);
    }
    return t;
}

/* Lanes whose cells c lie in the boxes [lo, hi). */
static inline __m256i in_box8(const __m256i c[3], const __m256i lo[3], const __m256i hi[3])
{
    __m256i in = _mm256_set1_epi32(-1);
    for (int a = 0; a < 3; a++)
        in = _mm256_and_si256(in, _mm256_andnot_si256(_mm256_cmpgt_epi32(lo[a], c[a]), _mm256_cmpgt_epi32(hi[a], c[a])));
    return in;
}

/* dvr_skip_to's jump (skip_far in volume_dvr.c) for the lanes in `empty`,
 * whose samples kk lie in cells c of empty level-0 blocks, all 8 at once:
 * each leaves the larger of its block's empty cube (the distance map) and
 * its level-1 block if that is empty, landing on the first sample past the
 * box by the step arithmetic, checked by the cells: if the sample before the
 * landing one is not in the box (rounding at a face), the landing moves back
 * (twice at most, then to the next sample, which is always right: sample kk
 * is in an empty block). Samples' cells never go backwards along an axis, so
 * every sample jumped over lies in the box: only samples of empty blocks
 * are skipped, as in skip_far, and the landing sample (in another empty
 * block or not) is classified again by the caller. */
static inline void jump8(const dvr_march *m, const __m256 o[3], const __m256 d[3], const __m256 inv[3], const __m256 fin[3],
                         __m256 t0, __m256 ts, __m256i nn, const __m256i c[3], unsigned empty, __m256i *kk)
{
    const rtrt_volume *v = m->v;
    const macro_level *L0 = &v->macro[0], *L1 = &v->macro[1];
    const __m256i lane_bit = _mm256_setr_epi32(1, 2, 4, 8, 16, 32, 64, 128), one = _mm256_set1_epi32(1);
    __m256i b[3], b1[3], lo[3], hi[3], lo1[3], hi1[3];
    __m256i id0 = block_ids8(L0, c, b), id1 = block_ids8(L1, c, b1);
    __m256i dist = _mm256_and_si256(_mm256_i32gather_epi32((const int *)(const void *)m->dist, id0, 1), _mm256_set1_epi32(0xff));
    __m256i half = _mm256_sub_epi32(dist, one);
    const __m256i e0 = _mm256_set1_epi32(L0->cells_per_block), e1 = _mm256_set1_epi32(L1->cells_per_block);
    for (int a = 0; a < 3; a++) {
        lo[a] = _mm256_mullo_epi32(_mm256_sub_epi32(b[a], half), e0);
        hi[a] = _mm256_mullo_epi32(_mm256_add_epi32(_mm256_add_epi32(b[a], half), one), e0);
        lo1[a] = _mm256_mullo_epi32(b1[a], e1);
        hi1[a] = _mm256_add_epi32(lo1[a], e1);
    }
    size_t w0 = (size_t)L0->dims[0] * (size_t)L0->dims[1] * (size_t)L0->dims[2] / 32 + 1; /* level 1's bits */
    __m256i empty1 = _mm256_cmpeq_epi32(_mm256_and_si256(_mm256_set1_epi32((int)bits8(m->vis + w0, id1)), lane_bit),
                                        _mm256_setzero_si256());
    __m256 te = box_exit8(o, inv, fin, lo, hi), te1 = box_exit8(o, inv, fin, lo1, hi1);
    /* the level-1 block where it is empty and reaches further */
    __m256i lvl1 = _mm256_and_si256(_mm256_castps_si256(_mm256_cmp_ps(te1, te, _CMP_GT_OQ)), empty1);
    for (int a = 0; a < 3; a++) lo[a] = _mm256_blendv_epi8(lo[a], lo1[a], lvl1), hi[a] = _mm256_blendv_epi8(hi[a], hi1[a], lvl1);
    te = _mm256_blendv_ps(te, te1, _mm256_castsi256_ps(lvl1));
    /* a guess at the first sample whose middle is past te (at most n) */
    __m256 g = _mm256_ceil_ps(_mm256_sub_ps(_mm256_mul_ps(_mm256_sub_ps(te, t0), _mm256_set1_ps(m->inv_dt)), _mm256_set1_ps(0.5f)));
    g = _mm256_min_ps(_mm256_max_ps(g, _mm256_setzero_ps()), _mm256_cvtepi32_ps(nn)); /* NaN: 0 */
    __m256i k1 = _mm256_add_epi32(*kk, one);
    __m256i kn = _mm256_max_epi32(_mm256_cvttps_epi32(g), k1);
    /* then the cells decide: the sample before the landing one must be in the box */
    __m256i todo = _mm256_cmpgt_epi32(_mm256_and_si256(_mm256_set1_epi32((int)empty), lane_bit), _mm256_setzero_si256());
    for (int tries = 0; tries < 3; tries++) {
        __m256i prev = _mm256_sub_epi32(kn, one);
        __m256 mid, len, l[3];
        __m256i cp[3];
        steps_rays8(t0, ts, m->dt, prev, &mid, &len);
        cells_rays8(m, o, d, mid, cp, l);
        __m256i bad = _mm256_andnot_si256(in_box8(cp, lo, hi), _mm256_and_si256(todo, _mm256_cmpgt_epi32(prev, *kk)));
        if (_mm256_testz_si256(bad, bad)) break;
        kn = _mm256_blendv_epi8(kn, tries < 2 ? prev : k1, bad); /* the third time: just past sample kk */
        if (tries == 2) break;
    }
    *kk = _mm256_blendv_epi8(*kk, kn, todo);
}

int volume_dvr_march_rays8(const dvr_march *ms, unsigned live, const dvr_voxels *vx, dvr_result *out)
{
    const dvr_march *m = &ms[__builtin_ctz(live)]; /* what the lanes share: volume, style, step */
    const volume_instance *vi = m->vi;
    const rtrt_transfer_function *tf = m->tf;
    const int skip = m->skip, early = m->early, shade = m->shade;
    const float stop_at = m->stop_at, dt = m->dt;
    const long long *G = (const long long *)(const void *)vx->g;
    const __m256 zero = _mm256_setzero_ps(), one = _mm256_set1_ps(1.0f);
    /* the lanes' rays; a lane without one copies the first (never composited) */
    float fo[3][8], fd[3][8], fi[3][8], ft0[8], fts[8], fl[3][8];
    int fn[8], fk[8];
    for (int l = 0; l < 8; l++) {
        const dvr_march *ml = (live >> l) & 1u ? &ms[l] : m;
        for (int a = 0; a < 3; a++) fo[a][l] = ml->o[a], fd[a][l] = ml->d[a], fi[a][l] = ml->inv_d[a];
        ft0[l] = ml->t0, fts[l] = ml->t_stop, fn[l] = ml->n, fk[l] = 0;
        fl[0][l] = ml->light.x, fl[1][l] = ml->light.y, fl[2][l] = ml->light.z;
    }
    __m256 o[3], d[3], lt[3];
    for (int a = 0; a < 3; a++) o[a] = _mm256_loadu_ps(fo[a]), d[a] = _mm256_loadu_ps(fd[a]), lt[a] = _mm256_loadu_ps(fl[a]);
    const __m256 t0 = _mm256_loadu_ps(ft0), ts = _mm256_loadu_ps(fts);
    const __m256i nn = _mm256_loadu_si256((const __m256i *)fn);
    /* the jumps' 1 / d, and where it is finite */
    __m256 inv[3], fin[3];
    for (int a = 0; a < 3; a++) {
        inv[a] = _mm256_loadu_ps(fi[a]);
        fin[a] = _mm256_cmp_ps(_mm256_andnot_ps(_mm256_set1_ps(-0.0f), inv[a]), _mm256_set1_ps(INFINITY), _CMP_LT_OQ);
    }
    __m256i kk = _mm256_setzero_si256();
    __m256 cr = zero, cg = zero, cb = zero, A = zero, th = _mm256_set1_ps(INFINITY);
    const unsigned lanes = live;
    unsigned term = 0;
    while (live) {
        __m256 mid, len, l[3];
        __m256i c[3];
        steps_rays8(t0, ts, dt, kk, &mid, &len);
        cells_rays8(m, o, d, mid, c, l);
        if (skip && m->dist) {
            unsigned empty;
            while ((empty = live & ~shown_rays8(m, c))) {
                jump8(m, o, d, inv, fin, t0, ts, nn, c, empty, &kk);
                live &= (unsigned)_mm256_movemask_ps(_mm256_castsi256_ps(_mm256_cmpgt_epi32(nn, kk)));
                if (!live) break;
                steps_rays8(t0, ts, dt, kk, &mid, &len);
                cells_rays8(m, o, d, mid, c, l);
            }
            if (!live) break;
        } else if (skip) {
            unsigned empty = live & ~shown_rays8(m, c);
            if (empty) { /* those lanes jump, each by the scalar rule, to a sample in a visible block */
                int cx[8], cy[8], cz[8];
                _mm256_storeu_si256((__m256i *)fk, kk);
                _mm256_storeu_si256((__m256i *)cx, c[0]);
                _mm256_storeu_si256((__m256i *)cy, c[1]);
                _mm256_storeu_si256((__m256i *)cz, c[2]);
                for (; empty; empty &= empty - 1) {
                    int j = __builtin_ctz(empty);
                    int cj[3] = {cx[j], cy[j], cz[j]};
                    size_t id;
                    int kn = dvr_skip_to(&ms[j], fk[j], cj, &id);
                    fk[j] = kn;
                    if (kn >= fn[j]) live &= ~(1u << j);
                }
                if (!live) break;
                kk = _mm256_loadu_si256((const __m256i *)fk);
                steps_rays8(t0, ts, dt, kk, &mid, &len);
                cells_rays8(m, o, d, mid, c, l);
            }
        }
        __m256 val, gx, gy, gz;
        sample8(vx, G, c, l, shade, &val, &gx, &gy, &gz);
        __m256 e[4];
        tf_sample8(m, tf, val, e);
        unsigned vis = (unsigned)_mm256_movemask_ps(_mm256_cmp_ps(e[0], zero, _CMP_GT_OQ)) & live;
        if (vis) {
            __m256 alpha = alpha8(m, e[0], len);
            if (shade) shade8(m, vi, gx, gy, gz, lt, e);
            /* front to back, each lane its own ray: the scalar loop's
             * composite, in the lanes with a visible sample */
            __m256 keep = _mm256_castsi256_ps(_mm256_cmpeq_epi32(
                _mm256_and_si256(_mm256_set1_epi32((int)vis), _mm256_setr_epi32(1, 2, 4, 8, 16, 32, 64, 128)),
                _mm256_setzero_si256()));
            __m256 wgt = _mm256_mul_ps(_mm256_sub_ps(one, A), alpha);
            cr = _mm256_blendv_ps(_mm256_add_ps(cr, _mm256_mul_ps(wgt, e[1])), cr, keep);
            cg = _mm256_blendv_ps(_mm256_add_ps(cg, _mm256_mul_ps(wgt, e[2])), cg, keep);
            cb = _mm256_blendv_ps(_mm256_add_ps(cb, _mm256_mul_ps(wgt, e[3])), cb, keep);
            A = _mm256_blendv_ps(_mm256_add_ps(A, wgt), A, keep);
            __m256 half = _mm256_andnot_ps(keep, _mm256_and_ps(_mm256_cmp_ps(A, _mm256_set1_ps(0.5f), _CMP_GE_OQ),
                                                                _mm256_cmp_ps(th, _mm256_set1_ps(INFINITY), _CMP_EQ_OQ)));
            th = _mm256_blendv_ps(th, mid, half);
            if (early) {
                unsigned stop;
                if (stop_at > 0.0f) {
                    stop = (unsigned)_mm256_movemask_ps(_mm256_cmp_ps(A, _mm256_set1_ps(stop_at), _CMP_GE_OQ)) & vis;
                } else { /* dvr_done's first test in 8 lanes; the rest for the few lanes past it */
                    __m256 rem = _mm256_sub_ps(one, A);
                    stop = (unsigned)_mm256_movemask_ps(_mm256_cmp_ps(rem, _mm256_set1_ps(0.0087f), _CMP_LT_OQ)) & vis;
                    if (stop) {
                        float fa[8], fr[8], fg[8], fb[8];
                        _mm256_storeu_ps(fa, A), _mm256_storeu_ps(fr, cr), _mm256_storeu_ps(fg, cg), _mm256_storeu_ps(fb, cb);
                        for (unsigned t = stop; t; t &= t - 1) {
                            int j = __builtin_ctz(t);
                            if (!dvr_done(v3(fr[j], fg[j], fb[j]), fa[j])) stop &= ~(1u << j);
                        }
                    }
                }
                term |= stop;
                live &= ~stop;
            }
        }
        kk = _mm256_add_epi32(kk, _mm256_set1_epi32(1));
        live &= (unsigned)_mm256_movemask_ps(_mm256_castsi256_ps(_mm256_cmpgt_epi32(nn, kk)));
    }
    float fa[8], fr[8], fg[8], fb[8], fh[8];
    _mm256_storeu_ps(fa, A), _mm256_storeu_ps(fr, cr), _mm256_storeu_ps(fg, cg), _mm256_storeu_ps(fb, cb);
    _mm256_storeu_ps(fh, th);
    for (unsigned t = lanes; t; t &= t - 1) {
        int j = __builtin_ctz(t);
        out[j].c = v3(fr[j], fg[j], fb[j]);
        out[j].a = fa[j];
        out[j].t_half = fh[j];
        out[j].terminated = (term >> j) & 1u;
    }
    return 1;
}
#else
int volume_dvr_march8(const dvr_march *m, const dvr_voxels *vx, dvr_result *out)
{
    (void)m, (void)vx, (void)out;
    return 0; /* no AVX2 in this build: the scalar march */
}

int volume_dvr_march_rays8(const dvr_march *m, unsigned lanes, const dvr_voxels *vx, dvr_result *out)
{
    (void)m, (void)lanes, (void)vx, (void)out;
    return 0;
}
#endif
