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

#include <stddef.h>

#include "../core/avx8.h"
#include "../scene/scene_packet.h"
#include "ray8_aos.h"

#if defined(__AVX2__)
#include <immintrin.h>

/* Whether shade_local reads a surface's lights at all (trace_from_hit:
 * emissive surfaces return their colour; glass shades a copy of its own). */
static inline int lights_read(const surface *sf)
{
    return !sf->emissive && sf->m.kind != RTRT_MATERIAL_EMISSIVE && sf->m.kind != RTRT_MATERIAL_DIELECTRIC;
}

/* A packet's surfaces axis by axis (lane l: pixel l), written as the
 * surfaces are found and read as vectors well after (no store forwarding
 * wait, unlike gathering them): position, normal, view direction, the two
 * material colours, and per light L and n.L as point_rays8 made them. */
typedef struct pre8 {
    float px[8], py[8], pz[8], nx[8], ny[8], nz[8], vx[8], vy[8], vz[8];
    float kdx[8], kdy[8], kdz[8], ksx[8], ksy[8], ksz[8];
    float Lx[SHADE_PRE_LIGHTS][8], Ly[SHADE_PRE_LIGHTS][8], Lz[SHADE_PRE_LIGHTS][8], ndl[SHADE_PRE_LIGHTS][8];
} pre8;

/* A packet's shadow rays lane by lane as point_rays8 left them (the
 * vectors' lanes and the axis masks), made into rays only where a walk
 * will read them (shadow_rays): most tiles' leaf lists are empty, and
 * their answer is the planes' test of the vectors alone. */
typedef struct shadow8 {
    float v[14][8] __attribute__((aligned(32)));
    unsigned m0, m1, mn;
} shadow8;

/* The shadow rays of the lanes in `lanes` toward the point light at lp:
 * light_sample's d, dist and L, shade_local's n.L and origin, ray_make's
 * derived terms. Fills q8's L and ndl, soa, *sh, and where keep_L the
 * shade_pre's L and ndl of every lane; returns the lanes with dist > 0 and
 * n.L > 0 (where shade_local goes on). */
static unsigned point_rays8(pre8 *q8, unsigned lanes, vec3 lp, float eps, int li, shadow8 *sh, ray8_soa *soa,
                            shade_pre out[8], int keep_L)
{
    __m256 Px = _mm256_loadu_ps(q8->px), Py = _mm256_loadu_ps(q8->py), Pz = _mm256_loadu_ps(q8->pz);
    __m256 Nx = _mm256_loadu_ps(q8->nx), Ny = _mm256_loadu_ps(q8->ny), Nz = _mm256_loadu_ps(q8->nz);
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
    _mm256_storeu_ps(soa->dx, Lx), _mm256_storeu_ps(soa->dy, Ly), _mm256_storeu_ps(soa->dz, Lz);
    _mm256_storeu_ps(q8->Lx[li], Lx), _mm256_storeu_ps(q8->Ly[li], Ly), _mm256_storeu_ps(q8->Lz[li], Lz);
    _mm256_storeu_ps(q8->ndl[li], ndl);
    float (*v)[8] = sh->v;
    __m256 all[14] = {Lx, Ly, Lz, ndl, Ox, Oy, Oz, tmax, ix, iy, iz, Sx, Sy, Sz};
    for (int k = 0; k < 14; k++) _mm256_store_ps(v[k], all[k]);
    sh->m0 = (unsigned)_mm256_movemask_ps(k0), sh->m1 = (unsigned)_mm256_movemask_ps(k1);
    sh->mn = (unsigned)_mm256_movemask_ps(neg);
    /* shade_local reads L and n.L only where local8 does not answer it (keep_L) */
    for (unsigned todo = keep_L ? lanes : 0; todo; todo &= todo - 1) {
        int l = __builtin_ctz(todo);
        out[l].L[li] = v3(v[0][l], v[1][l], v[2][l]);
        out[l].ndl[li] = v[3][l];
    }
    return ok;
}

/* The rays of point_rays8's lanes: ray_make's fields, all eight (those
 * of lanes it did not go on with are not read). */
static void shadow_rays(const shadow8 *sh, ray sr[8])
{
    const float (*v)[8] = sh->v;
    __m256 kx, ky, kz;
    ray8_axes(avx8_lanes(sh->m0), avx8_lanes(sh->m1), avx8_lanes(sh->mn), &kx, &ky, &kz);
#define L_(k) _mm256_load_ps(v[k])
    ray8_store(sr, L_(4), L_(5), L_(6), L_(0), L_(1), L_(2), _mm256_setzero_ps(), L_(7), L_(8), L_(9), L_(10), kx, ky, kz,
               L_(11), L_(12), L_(13));
#undef L_
}

/* shade_local of the lanes in `lanes`, side by side, where every light is a
 * point light answered in pre (its L, cosine and shadow) and the ambient is
 * the two hemispheres: its operations, component by component, in its
 * order (powf lane by lane: the same libm call), so each lane's colour is
 * shade_local's bit for bit. Into pre[l].local. */
static void local8(const shade_settings *ss, const rtrt_light *lights, uint32_t nl, const pre8 *q8, unsigned lanes,
                   const unsigned lit_of[SHADE_PRE_LIGHTS], shade_pre pre[8])
{
    __m256 n[3] = {_mm256_loadu_ps(q8->nx), _mm256_loadu_ps(q8->ny), _mm256_loadu_ps(q8->nz)};
    __m256 kd[3] = {_mm256_loadu_ps(q8->kdx), _mm256_loadu_ps(q8->kdy), _mm256_loadu_ps(q8->kdz)};
    __m256 ks[3] = {_mm256_loadu_ps(q8->ksx), _mm256_loadu_ps(q8->ksy), _mm256_loadu_ps(q8->ksz)};
    __m256 v[3] = {_mm256_loadu_ps(q8->vx), _mm256_loadu_ps(q8->vy), _mm256_loadu_ps(q8->vz)};
    /* which lanes have the highlight: neither diffuse nor polished */
    unsigned phong = 0;
    for (unsigned todo = lanes; todo; todo &= todo - 1) {
        int l = __builtin_ctz(todo);
        rtrt_material_kind k = pre[l].sf.m.kind;
        if (k != RTRT_MATERIAL_DIFFUSE && k != RTRT_MATERIAL_POLISHED) phong |= 1u << l;
    }
    /* f = 0.5 (1 + n.up); amb = ground (1 - f) + sky f; col = kd amb */
    const rtrt_vec3 up = ss->ambient.up, gr = ss->ambient.ground, sk = ss->ambient.sky;
    const __m256 one = _mm256_set1_ps(1.0f);
    __m256 dn = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(n[0], _mm256_set1_ps(up.x)), _mm256_mul_ps(n[1], _mm256_set1_ps(up.y))),
                              _mm256_mul_ps(n[2], _mm256_set1_ps(up.z)));
    __m256 f = _mm256_mul_ps(_mm256_set1_ps(0.5f), _mm256_add_ps(one, dn)), f1 = _mm256_sub_ps(one, f);
    const float g3[3] = {gr.x, gr.y, gr.z}, s3[3] = {sk.x, sk.y, sk.z};
    __m256 col[3];
    for (int c = 0; c < 3; c++)
        col[c] = _mm256_mul_ps(kd[c], _mm256_add_ps(_mm256_mul_ps(_mm256_set1_ps(g3[c]), f1),
                                                   _mm256_mul_ps(_mm256_set1_ps(s3[c]), f)));
    for (uint32_t i = 0; i < nl; i++) {
        unsigned lit = lit_of[i] & lanes; /* the lanes whose bit i of pre[l].lit is set */
        if (!lit) continue;
        __m256 L[3] = {_mm256_loadu_ps(q8->Lx[i]), _mm256_loadu_ps(q8->Ly[i]), _mm256_loadu_ps(q8->Lz[i])};
        __m256 ndl = _mm256_loadu_ps(q8->ndl[i]);
        __m256 lm = avx8_lanes(lit);
        /* lc = colour (w share), w and share 1 for a point light */
        const float lc3[3] = {lights[i].color.x, lights[i].color.y, lights[i].color.z};
        const float ws = 1.0f * (1.0f / (float)1);
        __m256 lc[3];
        for (int c = 0; c < 3; c++) {
            lc[c] = _mm256_set1_ps(lc3[c] * ws);
            col[c] = _mm256_blendv_ps(col[c], _mm256_add_ps(col[c], _mm256_mul_ps(_mm256_mul_ps(kd[c], lc[c]), ndl)), lm);
        }
        unsigned spec = lit & phong;
        if (!spec) continue;
        /* rv = reflect(L, n) . view, reflect(L, n) = L - n (2 (L . n)) */
        __m256 ln = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(L[0], n[0]), _mm256_mul_ps(L[1], n[1])), _mm256_mul_ps(L[2], n[2]));
        __m256 d2 = _mm256_mul_ps(_mm256_set1_ps(2.0f), ln);
        __m256 R[3];
        for (int c = 0; c < 3; c++) R[c] = _mm256_sub_ps(L[c], _mm256_mul_ps(n[c], d2));
        __m256 rv = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(R[0], v[0]), _mm256_mul_ps(R[1], v[1])), _mm256_mul_ps(R[2], v[2]));
        spec &= (unsigned)_mm256_movemask_ps(_mm256_cmp_ps(rv, _mm256_setzero_ps(), _CMP_GT_OQ));
        if (!spec) continue;
        float rvs[8], pw[8];
        _mm256_storeu_ps(rvs, rv);
        for (int l = 0; l < 8; l++) pw[l] = (spec >> l) & 1u ? powf(rvs[l], pre[l].sf.m.shininess) : 0.0f;
        __m256 p = _mm256_loadu_ps(pw), sm = avx8_lanes(spec);
        for (int c = 0; c < 3; c++)
            col[c] = _mm256_blendv_ps(col[c], _mm256_add_ps(col[c], _mm256_mul_ps(_mm256_mul_ps(ks[c], lc[c]), p)), sm);
    }
    float cx[8], cy[8], cz[8];
    _mm256_storeu_ps(cx, col[0]), _mm256_storeu_ps(cy, col[1]), _mm256_storeu_ps(cz, col[2]);
    for (unsigned todo = lanes; todo; todo &= todo - 1) {
        int l = __builtin_ctz(todo);
        pre[l].local = v3(cx[l], cy[l], cz[l]);
        pre[l].local_ready = 1;
    }
}

void shade_prepare_tile(trace_ctx *tc, const shade_settings *ss, int n, const ray r[][8], const hit h[][8],
                        const unsigned found[], shade_pre pre[][8])
{
    const rtrt_scene *s = tc->scene;
    unsigned shaded[SHADE_TILE_PACKETS]; /* per packet, the lanes whose lights shade_local reads */
    pre8 q8[SHADE_TILE_PACKETS];
    unsigned lit_of[SHADE_TILE_PACKETS][SHADE_PRE_LIGHTS] = {{0}}; /* per packet and light, the lanes it lights */
    unsigned any = 0;
    for (int p = 0; p < n; p++) {
        shaded[p] = 0;
        for (int l = 0; l < 8; l++) {
            pre8 *q = &q8[p];
            if (!((found[p] >> l) & 1u)) {
                q->px[l] = q->py[l] = q->pz[l] = q->nx[l] = q->ny[l] = q->nz[l] = 0.0f;
                q->vx[l] = q->vy[l] = q->vz[l] = q->kdx[l] = q->kdy[l] = q->kdz[l] = q->ksx[l] = q->ksy[l] = q->ksz[l] = 0.0f;
                continue;
            }
            const surface *sf = &pre[p][l].sf;
            scene_surface(tc, &r[p][l], &h[p][l], &pre[p][l].sf);
            pre[p][l].lights = pre[p][l].lit = 0;
            pre[p][l].local_ready = 0;
            if (lights_read(sf)) shaded[p] |= 1u << l;
            q->px[l] = sf->p.x, q->py[l] = sf->p.y, q->pz[l] = sf->p.z;
            q->nx[l] = sf->n.x, q->ny[l] = sf->n.y, q->nz[l] = sf->n.z;
            q->vx[l] = r[p][l].d.x, q->vy[l] = r[p][l].d.y, q->vz[l] = r[p][l].d.z;
            q->kdx[l] = sf->m.color.x, q->kdy[l] = sf->m.color.y, q->kdz[l] = sf->m.color.z;
            q->ksx[l] = sf->m.specular.x, q->ksy[l] = sf->m.specular.y, q->ksz[l] = sf->m.specular.z;
        }
        any |= shaded[p];
    }
    /* shade_local itself, side by side below, where every light is answered here */
    int all_point = s->lights_count <= SHADE_PRE_LIGHTS && !s->env_ambient.rgb;
    for (uint32_t i = 0; all_point && i < s->lights_count; i++) all_point = s->lights[i].kind == RTRT_LIGHT_POINT;
    uint32_t nl = s->lights_count < SHADE_PRE_LIGHTS ? s->lights_count : SHADE_PRE_LIGHTS;
    for (uint32_t i = 0; any && i < nl; i++) {
        const rtrt_light *lt = &s->lights[i];
        if (lt->kind != RTRT_LIGHT_POINT) continue;
        vec3 lp = v3(lt->position.x, lt->position.y, lt->position.z);
        ray sr[8];
        shadow8 sh[SHADE_TILE_PACKETS];
        ray8_soa soa[SHADE_TILE_PACKETS];
        unsigned go[SHADE_TILE_PACKETS], all = 0;
        for (int p = 0; p < n; p++) {
            go[p] = shaded[p] ? point_rays8(&q8[p], shaded[p], lp, s->epsilon, (int)i, &sh[p], &soa[p], pre[p], !all_point)
                              : 0;
            all |= go[p];
        }
        /* one walk of the tree for the whole tile's shadow rays to this light, when they are bounded */
        scene_leaf_list list;
        list.n = -1; /* not built (the rest is written by the build) */
        if (ss->shadows && all) {
            scene_ray_bounds b;
            scene_bounds_of(soa, go, n, &b);
            scene_leaf_list_build(tc, &b, &list);
        }
        uint32_t *memo = i < SCENE_BLOCKER_LIGHTS ? &tc->blocker[i] : NULL;
        for (int p = 0; p < n; p++) {
            unsigned lit = go[p];
            if (ss->shadows && lit) {
                if (list.n) shadow_rays(&sh[p], sr); /* an empty list reads the vectors only */
                lit &= ~(list.n >= 0 ? scene_occluded_list(tc, &list, sr, &soa[p], lit, memo)
                                     : scene_occluded_packet(tc, sr, &soa[p], lit, memo));
            }
            lit_of[p][i] = lit & shaded[p];
            /* the pixels' own bits, read by shade_local only where local8 does not answer */
            for (unsigned todo = all_point ? 0 : shaded[p]; todo; todo &= todo - 1) {
                int l = __builtin_ctz(todo);
                pre[p][l].lights |= 1u << i;
                pre[p][l].lit |= ((lit >> l) & 1u) << i;
            }
        }
    }
    if (all_point)
        for (int p = 0; p < n; p++)
            if (shaded[p]) local8(ss, s->lights, s->lights_count, &q8[p], shaded[p], lit_of[p], pre[p]);
}

#else /* no AVX2 compiler: scene_packet_ok never holds */

void shade_prepare_tile(trace_ctx *tc, const shade_settings *ss, int n, const ray r[][8], const hit h[][8],
                        const unsigned found[], shade_pre pre[][8])
{
    (void)tc, (void)ss, (void)n, (void)r, (void)h, (void)found, (void)pre;
}

#endif
