/* shade_packet.c — a packet's surfaces and point-light answers ahead of its
 * pixels' shading (shade_packet.h). Built with scene_trace8.c's flags
 * (-mavx2, no FMA, no contraction) and called only where the scene traces
 * packets, so only on CPUs with AVX2. A shadow ray costs the scalar shader
 * a square root and seven divisions in one dependent chain (light_sample's
 * 1 / dist, ray_prepare's three reciprocals and three shear terms) before
 * its walk; here one AVX2 instruction does each for eight rays. Every lane
 * is the scalar code's operations in its order, each rounded as there
 * (divisions and square roots are correctly rounded in both, and nothing
 * is fused), so every L, cosine and ray is shade_local's bit for bit. */
#include "shade_packet.h"

#include "../core/avx8.h"
#include "../scene/scene_packet.h"

#if defined(__AVX2__)
#include <immintrin.h>

/* Whether shade_local reads a surface's lights at all (trace_from_hit:
 * emissive surfaces return their colour; glass shades a copy of its own). */
static inline int lights_read(const surface *sf)
{
    return !sf->emissive && sf->m.kind != RTRT_MATERIAL_EMISSIVE && sf->m.kind != RTRT_MATERIAL_DIELECTRIC;
}

/* The shadow rays of the lanes in `lanes` toward the point light at lp:
 * light_sample's d, dist and L, shade_local's n.L and origin, ray_make's
 * derived terms. Fills L and ndl of every lane, sr[l] of the lanes it
 * returns: those with dist > 0 and n.L > 0 (where shade_local goes on). */
static unsigned point_rays8(const shade_pre pre[8], unsigned lanes, vec3 lp, float eps, int li, ray sr[8],
                            ray8_soa *soa, shade_pre out[8])
{
    float px[8], py[8], pz[8], nx[8], ny[8], nz[8];
    for (int l = 0; l < 8; l++) {
        const surface *sf = &pre[l].sf; /* lanes not in `lanes` hold whatever: their results are dropped */
        if (!((lanes >> l) & 1u)) {
            px[l] = py[l] = pz[l] = nx[l] = ny[l] = nz[l] = 0.0f;
            continue;
        }
        px[l] = sf->p.x, py[l] = sf->p.y, pz[l] = sf->p.z;
        nx[l] = sf->n.x, ny[l] = sf->n.y, nz[l] = sf->n.z;
    }
    __m256 Px = _mm256_loadu_ps(px), Py = _mm256_loadu_ps(py), Pz = _mm256_loadu_ps(pz);
    __m256 Nx = _mm256_loadu_ps(nx), Ny = _mm256_loadu_ps(ny), Nz = _mm256_loadu_ps(nz);
    /* light_sample: d = target - p, dist = |d| (v3_dot's order), L = d * (1 / dist) */
    __m256 dx = _mm256_sub_ps(_mm256_set1_ps(lp.x), Px), dy = _mm256_sub_ps(_mm256_set1_ps(lp.y), Py),
           dz = _mm256_sub_ps(_mm256_set1_ps(lp.z), Pz);
    __m256 dist = _mm256_sqrt_ps(
        _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(dx, dx), _mm256_mul_ps(dy, dy)), _mm256_mul_ps(dz, dz)));
    __m256 inv = _mm256_div_ps(_mm256_set1_ps(1.0f), dist);
    __m256 Lx = _mm256_mul_ps(dx, inv), Ly = _mm256_mul_ps(dy, inv), Lz = _mm256_mul_ps(dz, inv);
    __m256 ndl = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(Nx, Lx), _mm256_mul_ps(Ny, Ly)), _mm256_mul_ps(Nz, Lz));
    /* shade_local goes on where dist > 0 (w > 0) and !(ndl <= 0) (NaN goes on, as there) */
    __m256 go = _mm256_and_ps(_mm256_cmp_ps(dist, _mm256_setzero_ps(), _CMP_GT_OQ),
                              _mm256_cmp_ps(ndl, _mm256_setzero_ps(), _CMP_NLE_UQ));
    unsigned ok = (unsigned)_mm256_movemask_ps(go) & lanes;
    /* origin p + n eps, tmax dist - 2 eps */
    __m256 e = _mm256_set1_ps(eps);
    __m256 Ox = _mm256_add_ps(Px, _mm256_mul_ps(Nx, e)), Oy = _mm256_add_ps(Py, _mm256_mul_ps(Ny, e)),
           Oz = _mm256_add_ps(Pz, _mm256_mul_ps(Nz, e));
    __m256 tmax = _mm256_sub_ps(dist, _mm256_set1_ps(2.0f * eps));
    /* ray_prepare: reciprocals, the axis of the largest |d| (ties as its ?: chain) and the shear */
    const __m256 one = _mm256_set1_ps(1.0f), sign = _mm256_set1_ps(-0.0f);
    __m256 ix = _mm256_div_ps(one, Lx), iy = _mm256_div_ps(one, Ly), iz = _mm256_div_ps(one, Lz);
    __m256 ax = _mm256_andnot_ps(sign, Lx), ay = _mm256_andnot_ps(sign, Ly), az = _mm256_andnot_ps(sign, Lz);
    __m256 xy = _mm256_cmp_ps(ax, ay, _CMP_GT_OQ), xz = _mm256_cmp_ps(ax, az, _CMP_GT_OQ),
           yz = _mm256_cmp_ps(ay, az, _CMP_GT_OQ);
    __m256 k0 = _mm256_and_ps(xy, xz), k1 = _mm256_andnot_ps(xy, yz); /* kz = 0, kz = 1; else kz = 2 */
    /* kz 0: kx 1, ky 2; kz 1: kx 2, ky 0; kz 2: kx 0, ky 1 */
    __m256 Dz = _mm256_blendv_ps(_mm256_blendv_ps(Lz, Ly, k1), Lx, k0);
    __m256 Dx = _mm256_blendv_ps(_mm256_blendv_ps(Lx, Lz, k1), Ly, k0);
    __m256 Dy = _mm256_blendv_ps(_mm256_blendv_ps(Ly, Lx, k1), Lz, k0);
    __m256 neg = _mm256_cmp_ps(Dz, _mm256_setzero_ps(), _CMP_LT_OQ); /* d[kz] < 0: kx and ky swap */
    __m256 Sx = _mm256_div_ps(_mm256_blendv_ps(Dx, Dy, neg), Dz), Sy = _mm256_div_ps(_mm256_blendv_ps(Dy, Dx, neg), Dz);
    __m256 Sz = _mm256_div_ps(one, Dz);
    _mm256_storeu_ps(soa->ox, Ox), _mm256_storeu_ps(soa->oy, Oy), _mm256_storeu_ps(soa->oz, Oz);
    _mm256_storeu_ps(soa->ix, ix), _mm256_storeu_ps(soa->iy, iy), _mm256_storeu_ps(soa->iz, iz);
    _mm256_storeu_ps(soa->tmin, _mm256_setzero_ps()), _mm256_storeu_ps(soa->tmax, tmax);
    float v[14][8] __attribute__((aligned(32)));
    __m256 all[14] = {Lx, Ly, Lz, ndl, Ox, Oy, Oz, tmax, ix, iy, iz, Sx, Sy, Sz};
    for (int k = 0; k < 14; k++) _mm256_store_ps(v[k], all[k]);
    unsigned m0 = (unsigned)_mm256_movemask_ps(k0), m1 = (unsigned)_mm256_movemask_ps(k1),
             mn = (unsigned)_mm256_movemask_ps(neg);
    for (unsigned todo = lanes; todo; todo &= todo - 1) {
        int l = __builtin_ctz(todo);
        out[l].L[li] = v3(v[0][l], v[1][l], v[2][l]);
        out[l].ndl[li] = v[3][l];
    }
    for (unsigned todo = ok; todo; todo &= todo - 1) {
        int l = __builtin_ctz(todo);
        ray *r = &sr[l];
        r->o = v3(v[4][l], v[5][l], v[6][l]);
        r->d = v3(v[0][l], v[1][l], v[2][l]);
        r->tmin = 0.0f;
        r->tmax = v[7][l];
        r->inv_d = v3(v[8][l], v[9][l], v[10][l]);
        int kz = (m0 >> l) & 1u ? 0 : (m1 >> l) & 1u ? 1 : 2;
        int kx = kz == 2 ? 0 : kz + 1, ky = kx == 2 ? 0 : kx + 1;
        if ((mn >> l) & 1u) {
            int t = kx;
            kx = ky;
            ky = t;
        }
        r->kx = kx, r->ky = ky, r->kz = kz;
        r->sx = v[11][l], r->sy = v[12][l], r->sz = v[13][l];
    }
    return ok;
}

/* The bounds of the shadow rays of lanes go (soa), merged into the running
 * ones; a lane that is not finite clears *ok. */
static inline void bounds_add(const ray8_soa *q, unsigned go, __m256 lo[7], __m256 hi[7], int *ok)
{
    __m256 m = avx8_lanes(go), pinf = _mm256_set1_ps(INFINITY), ninf = _mm256_set1_ps(-INFINITY);
    const float *f[7] = {q->ox, q->oy, q->oz, q->ix, q->iy, q->iz, q->tmax};
    __m256 fin = m;
    for (int k = 0; k < 7; k++) {
        __m256 v = _mm256_loadu_ps(f[k]);
        fin = _mm256_and_ps(fin, avx8_finite(v));
        lo[k] = _mm256_min_ps(lo[k], _mm256_blendv_ps(pinf, v, m));
        hi[k] = _mm256_max_ps(hi[k], _mm256_blendv_ps(ninf, v, m));
    }
    if (((unsigned)_mm256_movemask_ps(fin) & go) != go) *ok = 0;
}

void shade_prepare_tile(trace_ctx *tc, const shade_settings *ss, int n, const ray r[][8], const hit h[][8],
                        const unsigned found[], shade_pre pre[][8])
{
    const rtrt_scene *s = tc->scene;
    unsigned shaded[SHADE_TILE_PACKETS]; /* per packet, the lanes whose lights shade_local reads */
    unsigned any = 0;
    for (int p = 0; p < n; p++) {
        shaded[p] = 0;
        for (unsigned todo = found[p]; todo; todo &= todo - 1) {
            int l = __builtin_ctz(todo);
            scene_surface(tc, &r[p][l], &h[p][l], &pre[p][l].sf);
            pre[p][l].lights = pre[p][l].lit = 0;
            if (lights_read(&pre[p][l].sf)) shaded[p] |= 1u << l;
        }
        any |= shaded[p];
    }
    uint32_t nl = s->lights_count < SHADE_PRE_LIGHTS ? s->lights_count : SHADE_PRE_LIGHTS;
    for (uint32_t i = 0; any && i < nl; i++) {
        const rtrt_light *lt = &s->lights[i];
        if (lt->kind != RTRT_LIGHT_POINT) continue;
        vec3 lp = v3(lt->position.x, lt->position.y, lt->position.z);
        ray sr[SHADE_TILE_PACKETS][8];
        ray8_soa soa[SHADE_TILE_PACKETS];
        unsigned go[SHADE_TILE_PACKETS], all = 0;
        __m256 lo[7], hi[7];
        for (int k = 0; k < 7; k++) lo[k] = _mm256_set1_ps(INFINITY), hi[k] = _mm256_set1_ps(-INFINITY);
        int ok = 1;
        for (int p = 0; p < n; p++) {
            go[p] = shaded[p] ? point_rays8(pre[p], shaded[p], lp, s->epsilon, (int)i, sr[p], &soa[p], pre[p]) : 0;
            if (go[p]) bounds_add(&soa[p], go[p], lo, hi, &ok);
            all |= go[p];
        }
        /* one walk of the tree for the whole tile's shadow rays to this light, when they are bounded */
        scene_shadow_list list = {-1, {0}, {0}};
        if (ss->shadows && all) {
            scene_ray_bounds b;
            b.ok = ok;
            for (int a = 0; a < 3; a++) {
                b.olo[a] = avx8_hmin(lo[a]), b.ohi[a] = avx8_hmax(hi[a]);
                b.ilo[a] = avx8_hmin(lo[3 + a]), b.ihi[a] = avx8_hmax(hi[3 + a]);
                if (!(b.ilo[a] > 0.0f || b.ihi[a] < 0.0f)) b.ok = 0; /* one sign an axis */
            }
            b.tmin_lo = 0.0f, b.tmax_hi = avx8_hmax(hi[6]);
            scene_shadow_list_build(tc, &b, &list);
        }
        uint32_t *memo = i < SCENE_BLOCKER_LIGHTS ? &tc->blocker[i] : NULL;
        for (int p = 0; p < n; p++) {
            unsigned lit = go[p];
            if (ss->shadows && lit)
                lit &= ~(list.n >= 0 ? scene_occluded_list(tc, &list, sr[p], &soa[p], lit, memo)
                                     : scene_occluded_packet(tc, sr[p], &soa[p], lit, memo));
            for (unsigned todo = shaded[p]; todo; todo &= todo - 1) {
                int l = __builtin_ctz(todo);
                pre[p][l].lights |= 1u << i;
                pre[p][l].lit |= ((lit >> l) & 1u) << i;
            }
        }
    }
}

#else /* no AVX2 compiler: scene_packet_ok never holds */

void shade_prepare_tile(trace_ctx *tc, const shade_settings *ss, int n, const ray r[][8], const hit h[][8],
                        const unsigned found[], shade_pre pre[][8])
{
    (void)tc, (void)ss, (void)n, (void)r, (void)h, (void)found, (void)pre;
}

#endif
