/* avx8.h — small AVX2 helpers the 8-lane files share (the packet walks,
 * the shadow rays' maker): horizontal least and greatest of eight lanes, a
 * lane bit mask as a vector. Only in files built with -mavx2. */
#ifndef RTRT_AVX8_H
#define RTRT_AVX8_H

#if defined(__AVX2__)
#include <immintrin.h>

/* The least of v's eight lanes. */
static inline float avx8_hmin(__m256 v)
{
    __m128 x = _mm_min_ps(_mm256_castps256_ps128(v), _mm256_extractf128_ps(v, 1));
    x = _mm_min_ps(x, _mm_shuffle_ps(x, x, 0x4e));
    x = _mm_min_ps(x, _mm_shuffle_ps(x, x, 0xb1));
    return _mm_cvtss_f32(x);
}

/* The greatest of v's eight lanes. */
static inline float avx8_hmax(__m256 v)
{
    __m128 x = _mm_max_ps(_mm256_castps256_ps128(v), _mm256_extractf128_ps(v, 1));
    x = _mm_max_ps(x, _mm_shuffle_ps(x, x, 0x4e));
    x = _mm_max_ps(x, _mm_shuffle_ps(x, x, 0xb1));
    return _mm_cvtss_f32(x);
}

/* The bits of `lanes` as a vector: all ones in lane l where bit l is set. */
static inline __m256 avx8_lanes(unsigned lanes)
{
    const __m256i bit = _mm256_setr_epi32(1, 2, 4, 8, 16, 32, 64, 128);
    return _mm256_castsi256_ps(_mm256_cmpeq_epi32(_mm256_and_si256(_mm256_set1_epi32((int)lanes), bit), bit));
}

/* The lanes of v that are finite (x - x is 0 exactly for finite x, NaN for an infinity or a NaN). */
static inline __m256 avx8_finite(__m256 v)
{
    return _mm256_cmp_ps(_mm256_sub_ps(v, v), _mm256_setzero_ps(), _CMP_EQ_OQ);
}
#endif

#endif
