/* ray8_aos.h — eight rays made axis by axis (the AVX2 makers: camera_rays8.c's
 * primary rays, shade_packet.c's shadow rays) stored as eight ray structs,
 * two 8x8 transposes instead of seventeen scalar stores a ray. Only in files
 * built with -mavx2. */
#ifndef RTRT_RAY8_AOS_H
#define RTRT_RAY8_AOS_H

#include <stddef.h>

#include "../geom/ray.h"

#if defined(__AVX2__)
#include <immintrin.h>

/* The ray's fields as two runs of eight 4-byte words and one more: the stores below rely on it. */
_Static_assert(offsetof(ray, o) == 0 && offsetof(ray, d) == 12 && offsetof(ray, tmin) == 24 &&
                   offsetof(ray, tmax) == 28 && offsetof(ray, inv_d) == 32 && offsetof(ray, kx) == 44 &&
                   offsetof(ray, ky) == 48 && offsetof(ray, kz) == 52 && offsetof(ray, sx) == 56 &&
                   offsetof(ray, sy) == 60 && offsetof(ray, sz) == 64 && sizeof(ray) == 68,
               "ray is 17 consecutive 4-byte fields");

/* v[i] lane j becomes v[j] lane i (moves only: the words' bits are kept). */
static inline void ray8_transpose(__m256 v[8])
{
    __m256 t0 = _mm256_unpacklo_ps(v[0], v[1]), t1 = _mm256_unpackhi_ps(v[0], v[1]);
    __m256 t2 = _mm256_unpacklo_ps(v[2], v[3]), t3 = _mm256_unpackhi_ps(v[2], v[3]);
    __m256 t4 = _mm256_unpacklo_ps(v[4], v[5]), t5 = _mm256_unpackhi_ps(v[4], v[5]);
    __m256 t6 = _mm256_unpacklo_ps(v[6], v[7]), t7 = _mm256_unpackhi_ps(v[6], v[7]);
    __m256 u0 = _mm256_shuffle_ps(t0, t2, _MM_SHUFFLE(1, 0, 1, 0)), u1 = _mm256_shuffle_ps(t0, t2, _MM_SHUFFLE(3, 2, 3, 2));
    __m256 u2 = _mm256_shuffle_ps(t1, t3, _MM_SHUFFLE(1, 0, 1, 0)), u3 = _mm256_shuffle_ps(t1, t3, _MM_SHUFFLE(3, 2, 3, 2));
    __m256 u4 = _mm256_shuffle_ps(t4, t6, _MM_SHUFFLE(1, 0, 1, 0)), u5 = _mm256_shuffle_ps(t4, t6, _MM_SHUFFLE(3, 2, 3, 2));
    __m256 u6 = _mm256_shuffle_ps(t5, t7, _MM_SHUFFLE(1, 0, 1, 0)), u7 = _mm256_shuffle_ps(t5, t7, _MM_SHUFFLE(3, 2, 3, 2));
    v[0] = _mm256_permute2f128_ps(u0, u4, 0x20), v[1] = _mm256_permute2f128_ps(u1, u5, 0x20);
    v[2] = _mm256_permute2f128_ps(u2, u6, 0x20), v[3] = _mm256_permute2f128_ps(u3, u7, 0x20);
    v[4] = _mm256_permute2f128_ps(u0, u4, 0x31), v[5] = _mm256_permute2f128_ps(u1, u5, 0x31);
    v[6] = _mm256_permute2f128_ps(u2, u6, 0x31), v[7] = _mm256_permute2f128_ps(u3, u7, 0x31);
}

/* ray_prepare's axis choice from the maker's masks (lane by lane: kz 0
 * where kz0, else 1 where kz1, else 2; kx, ky the next two axes, swapped
 * where neg) as the three int fields' words. */
static inline void ray8_axes(__m256 kz0, __m256 kz1, __m256 neg, __m256 *kx, __m256 *ky, __m256 *kz)
{
#define I_(n) _mm256_castsi256_ps(_mm256_set1_epi32(n))
    *kz = _mm256_blendv_ps(_mm256_blendv_ps(I_(2), I_(1), kz1), I_(0), kz0);
    __m256 x = _mm256_blendv_ps(_mm256_blendv_ps(I_(0), I_(2), kz1), I_(1), kz0); /* kz + 1 (mod 3) */
    __m256 y = _mm256_blendv_ps(_mm256_blendv_ps(I_(1), I_(0), kz1), I_(2), kz0); /* kz + 2 (mod 3) */
#undef I_
    *kx = _mm256_blendv_ps(x, y, neg);
    *ky = _mm256_blendv_ps(y, x, neg);
}

/* Rays r[0..7] from their fields axis by axis (lane l: ray l); the axes' words from ray8_axes. */
static inline void ray8_store(ray r[8], __m256 ox, __m256 oy, __m256 oz, __m256 dx, __m256 dy, __m256 dz, __m256 tmin,
                              __m256 tmax, __m256 ix, __m256 iy, __m256 iz, __m256 kx, __m256 ky, __m256 kz, __m256 sx,
                              __m256 sy, __m256 sz)
{
    __m256 a[8] = {ox, oy, oz, dx, dy, dz, tmin, tmax}, b[8] = {ix, iy, iz, kx, ky, kz, sx, sy};
    ray8_transpose(a);
    ray8_transpose(b);
    float szs[8];
    _mm256_storeu_ps(szs, sz);
    for (int l = 0; l < 8; l++) {
        float *w = (float *)(void *)&r[l];
        _mm256_storeu_ps(w, a[l]);
        _mm256_storeu_ps(w + 8, b[l]);
        r[l].sz = szs[l];
    }
}
#endif

#endif
