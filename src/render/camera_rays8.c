/* camera_rays8.c — eight primary rays of a pinhole camera at once (AVX2,
 * built with scene_trace8.c's flags: -mavx2, no FMA, no contraction). The
 * tile kernel's packets used to make their rays one by one (camera_dir,
 * v3_norm, ray_prepare: seven divisions and a square root a ray, in a
 * dependent chain), a quarter of an eyelight frame. The operations here are
 * those, in the same order, each lane rounded as the scalar code rounds it
 * (divisions and square roots are correctly rounded in both), so every ray
 * is ray_make's bit for bit (test_render's packet case checks). Called only
 * where the scene traces packets, so only on CPUs with AVX2. */
#include "camera_rays8.h"

#if defined(__AVX2__)
#include <immintrin.h>

#include "ray8_aos.h"

void camera_rays8(const camera_basis *cb, const float px[8], const float py[8], ray r[8], ray8_soa *soa)
{
    const __m256 one = _mm256_set1_ps(1.0f), two = _mm256_set1_ps(2.0f), zero = _mm256_setzero_ps();
    /* camera_dir: sx = 2 px / w - 1, sy = 1 - 2 py / h */
    __m256 sx = _mm256_sub_ps(_mm256_mul_ps(_mm256_mul_ps(two, _mm256_loadu_ps(px)), _mm256_set1_ps(cb->inv_w)), one);
    __m256 sy = _mm256_sub_ps(one, _mm256_mul_ps(_mm256_mul_ps(two, _mm256_loadu_ps(py)), _mm256_set1_ps(cb->inv_h)));
    /* fwd + (right sx + up sy), axis by axis */
    __m256 d[3];
    const float f[3] = {cb->fwd.x, cb->fwd.y, cb->fwd.z}, rt[3] = {cb->right.x, cb->right.y, cb->right.z},
                up[3] = {cb->up.x, cb->up.y, cb->up.z};
    for (int a = 0; a < 3; a++)
        d[a] = _mm256_add_ps(_mm256_set1_ps(f[a]), _mm256_add_ps(_mm256_mul_ps(_mm256_set1_ps(rt[a]), sx),
                                                                 _mm256_mul_ps(_mm256_set1_ps(up[a]), sy)));
    /* v3_norm: l = sqrt((x x + y y) + z z); l > 0 ? a * (1 / l) : a */
    __m256 l = _mm256_sqrt_ps(_mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(d[0], d[0]), _mm256_mul_ps(d[1], d[1])),
                                            _mm256_mul_ps(d[2], d[2])));
    __m256 pos = _mm256_cmp_ps(l, zero, _CMP_GT_OQ);
    __m256 il = _mm256_div_ps(one, l);
    for (int a = 0; a < 3; a++) d[a] = _mm256_blendv_ps(d[a], _mm256_mul_ps(d[a], il), pos);
    /* ray_prepare */
    __m256 inv[3];
    for (int a = 0; a < 3; a++) inv[a] = _mm256_div_ps(one, d[a]);
    const __m256 absmask = _mm256_castsi256_ps(_mm256_set1_epi32(0x7fffffff));
    __m256 ax = _mm256_and_ps(d[0], absmask), ay = _mm256_and_ps(d[1], absmask), az = _mm256_and_ps(d[2], absmask);
    __m256 gxy = _mm256_cmp_ps(ax, ay, _CMP_GT_OQ), gxz = _mm256_cmp_ps(ax, az, _CMP_GT_OQ),
           gyz = _mm256_cmp_ps(ay, az, _CMP_GT_OQ);
    /* which axis is kz, as masks: x where ax > ay && ax > az, y where !(ax > ay) && ay > az, else z */
    __m256 zx = _mm256_and_ps(gxy, gxz), zy = _mm256_andnot_ps(gxy, gyz);
    __m256 dz = _mm256_blendv_ps(_mm256_blendv_ps(d[2], d[1], zy), d[0], zx);
    /* kx, ky: the next two axes after kz, swapped where d[kz] < 0 */
    __m256 nx = _mm256_blendv_ps(_mm256_blendv_ps(d[0], d[2], zy), d[1], zx); /* axis kz + 1 */
    __m256 ny = _mm256_blendv_ps(_mm256_blendv_ps(d[1], d[0], zy), d[2], zx); /* axis kz + 2 */
    __m256 neg = _mm256_cmp_ps(dz, zero, _CMP_LT_OQ);
    __m256 dkx = _mm256_blendv_ps(nx, ny, neg), dky = _mm256_blendv_ps(ny, nx, neg);
    __m256 ssx = _mm256_div_ps(dkx, dz), ssy = _mm256_div_ps(dky, dz), ssz = _mm256_div_ps(one, dz);
    if (soa) {
        _mm256_storeu_ps(soa->ox, _mm256_set1_ps(cb->eye.x));
        _mm256_storeu_ps(soa->oy, _mm256_set1_ps(cb->eye.y));
        _mm256_storeu_ps(soa->oz, _mm256_set1_ps(cb->eye.z));
        _mm256_storeu_ps(soa->ix, inv[0]);
        _mm256_storeu_ps(soa->iy, inv[1]);
        _mm256_storeu_ps(soa->iz, inv[2]);
        _mm256_storeu_ps(soa->tmin, zero);
        _mm256_storeu_ps(soa->tmax, _mm256_set1_ps(INFINITY));
        _mm256_storeu_ps(soa->dx, d[0]);
        _mm256_storeu_ps(soa->dy, d[1]);
        _mm256_storeu_ps(soa->dz, d[2]);
    }
    __m256 kx, ky, kz;
    ray8_axes(zx, zy, neg, &kx, &ky, &kz);
    ray8_store(r, _mm256_set1_ps(cb->eye.x), _mm256_set1_ps(cb->eye.y), _mm256_set1_ps(cb->eye.z), d[0], d[1], d[2],
               zero, _mm256_set1_ps(INFINITY), inv[0], inv[1], inv[2], kx, ky, kz, ssx, ssy, ssz);
}

#else /* no AVX2 compiler: never called (packets need the 8-wide tree) */

void camera_rays8(const camera_basis *cb, const float px[8], const float py[8], ray r[8], ray8_soa *soa)
{
    for (int k = 0; k < 8; k++) r[k] = ray_make(cb->eye, camera_dir(cb, px[k], py[k]), 0.0f, INFINITY);
    if (soa) ray8_soa_fill(soa, r);
}

#endif
