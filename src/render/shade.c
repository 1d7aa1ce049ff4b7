/* shade.c — local illumination and the recursive ray tree. */
#include "shade.h"

#include "../core/rng.h"
#include "../volume/volume_dvr.h"
#include "shade_dvr.h"

static vec3 from_api(rtrt_vec3 v) { return v3(v.x, v.y, v.z); }

static inline float next_float(trace_ctx *tc)
{
    if (tc->rng_pending) { /* the pixel's seed, hashed now that a draw needs it (tile_kernel_pixel) */
        tc->rng = rng_hash3(tc->rng_seed[0], tc->rng_seed[1], tc->rng_seed[2]);
        tc->rng_pending = 0;
    }
    tc->rng = rng_hash(tc->rng + 0x9e3779b9u);
    return rng_float(tc->rng);
}

/* A point uniformly inside the unit ball. */
static vec3 in_unit_ball(trace_ctx *tc)
{
    for (int i = 0; i < 16; i++) {
        vec3 p = v3(2 * next_float(tc) - 1, 2 * next_float(tc) - 1, 2 * next_float(tc) - 1);
        if (v3_dot(p, p) <= 1.0f) return p;
    }
    return v3s(0.0f);
}

/* Unshadowed light arriving at sf from one light through direction L over
 * distance dist (both set here); 0 when the light cannot reach. For area
 * lights this is one jittered sample of the light's surface. */
static float light_sample(trace_ctx *tc, const rtrt_light *l, vec3 p, vec3 *L, float *dist)
{
    vec3 target;
    switch (l->kind) {
    case RTRT_LIGHT_DIRECTIONAL:
        *L = v3_neg(from_api(l->direction));
        *dist = INFINITY;
        return 1.0f;
    case RTRT_LIGHT_SPHERE: target = v3_madd(from_api(l->position), in_unit_ball(tc), l->radius); break;
    case RTRT_LIGHT_RECT:
        target = v3_add(from_api(l->position), v3_add(v3_scale(from_api(l->edge1), next_float(tc)),
                                                      v3_scale(from_api(l->edge2), next_float(tc))));
        break;
    default: target = from_api(l->position); break;
    }
    vec3 d = v3_sub(target, p);
    *dist = v3_len(d);
    if (!(*dist > 0.0f)) return 0.0f;
    *L = v3_scale(d, 1.0f / *dist);
    if (l->kind != RTRT_LIGHT_SPOT) return 1.0f;
    /* full inside angle - soft, nothing outside angle, smoothstep between */
    float c = -v3_dot(*L, from_api(l->direction));
    float c_out = cosf(l->spot_angle * 0.0174532925f);
    float c_in = cosf(maxf(l->spot_angle - l->spot_soft, 0.0f) * 0.0174532925f);
    float x = (c - c_out) / maxf(c_in - c_out, 1e-6f);
    x = x < 0.0f ? 0.0f : x > 1.0f ? 1.0f : x;
    return x * x * (3.0f - 2.0f * x);
}

/* pre, where not NULL, holds the answers for some lights found ahead
 * (shade_pre): those are read, not recomputed; the rest as without it. */
static vec3 shade_local(trace_ctx *tc, const shade_settings *ss, const surface *sf, vec3 view_dir,
                        const shade_pre *pre)
{
    if (pre && pre->local_ready) return pre->local;
    /* the polished base is diffuse; its coat is handled by the caller */
    const rtrt_scene *s = tc->scene;
    vec3 kd = from_api(sf->m.color), ks = from_api(sf->m.specular);
    vec3 n = sf->n;
    vec3 amb;
    if (s->env_ambient.rgb) {
        amb = texture_env(&s->env_ambient, n);
    } else {
        float f = 0.5f * (1.0f + v3_dot(n, from_api(ss->ambient.up)));
        amb = v3_lerp(from_api(ss->ambient.ground), from_api(ss->ambient.sky), f);
    }
    vec3 col = v3_mul(kd, amb);
    vec3 origin = v3_madd(sf->p, n, s->epsilon);
    for (uint32_t i = 0; i < s->lights_count; i++) {
        const rtrt_light *l = &s->lights[i];
        int area = l->kind == RTRT_LIGHT_SPHERE || l->kind == RTRT_LIGHT_RECT;
        int n_samples = area ? l->samples : 1;
        float share = 1.0f / (float)n_samples;
        for (int k = 0; k < n_samples; k++) {
            vec3 L;
            float w, ndl;
            if (pre && i < SHADE_PRE_LIGHTS && ((pre->lights >> i) & 1u)) {
                /* a point light (one sample, w 1): its answer found ahead */
                if (!((pre->lit >> i) & 1u)) continue;
                L = pre->L[i];
                ndl = pre->ndl[i];
                w = 1.0f;
            } else {
                float dist;
                w = light_sample(tc, l, sf->p, &L, &dist);
                if (w <= 0.0f) continue;
                ndl = v3_dot(n, L);
                if (ndl <= 0.0f) continue;
                if (ss->shadows) {
                    ray sr = ray_make(origin, L, 0.0f, dist - 2.0f * s->epsilon);
                    if (scene_occluded(tc, &sr, i < SCENE_BLOCKER_LIGHTS ? &tc->blocker[i] : NULL)) continue;
                }
            }
            vec3 lc = v3_scale(from_api(l->color), w * share);
            col = v3_add(col, v3_scale(v3_mul(kd, lc), ndl));
            if (sf->m.kind != RTRT_MATERIAL_DIFFUSE && sf->m.kind != RTRT_MATERIAL_POLISHED) {
                /* mirror of L about n, against the direction to the eye: (R . V) */
                float rv = v3_dot(v3_reflect(L, n), view_dir);
                if (rv > 0.0f) col = v3_add(col, v3_scale(v3_mul(ks, lc), powf(rv, sf->m.shininess)));
            }
        }
    }
    return col;
}

float shade_dielectric_reflectance(float cos_i, float eta, float *cos_t)
{
    float sin2_t = eta * eta * (1.0f - cos_i * cos_i);
    if (sin2_t >= 1.0f) {
        *cos_t = 0.0f;
        return 1.0f; /* total internal reflection */
    }
    *cos_t = sqrtf(1.0f - sin2_t);
    float r0 = (eta - 1.0f) / (eta + 1.0f);
    r0 *= r0;
    /* Schlick in terms of the angle on the optically thinner side */
    float c = eta > 1.0f ? *cos_t : cos_i;
    float m = 1.0f - c;
    return r0 + (1.0f - r0) * m * m * m * m * m;
}

float shade_fresnel_exact(float cos_i, float eta)
{
    float sin2_t = eta * eta * (1.0f - cos_i * cos_i);
    if (sin2_t >= 1.0f) return 1.0f;
    float cos_t = sqrtf(1.0f - sin2_t);
    float rs = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    float rp = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    return 0.5f * (rs * rs + rp * rp);
}

/* Glass: reflect R, refract 1 - R, and on the way out attenuate by Beer's
 * law over the distance travelled inside (the ray began at the entry). */
static vec3 shade_dielectric(trace_ctx *tc, const shade_settings *ss, const ray *r, const hit *h, const surface *sf,
                             int depth, float weight, int layers)
{
    const rtrt_scene *s = tc->scene;
    float eta = sf->inside ? sf->m.ior : 1.0f / sf->m.ior;
    float cos_i = -v3_dot(r->d, sf->n), cos_t;
    float R = shade_dielectric_reflectance(cos_i, eta, &cos_t), T = 1.0f - R;
    /* highlights of the lights on the glass */
    surface hl = *sf;
    hl.m.color = (rtrt_vec3){0, 0, 0};
    hl.m.kind = RTRT_MATERIAL_PHONG;
    vec3 col = sf->inside ? v3s(0.0f) : shade_local(tc, ss, &hl, r->d, NULL);
    if (depth < ss->max_depth) {
        if (weight * R > SHADE_MIN_WEIGHT) {
            ray rr = ray_make(v3_madd(sf->p, sf->n, s->epsilon), v3_norm(v3_reflect(r->d, sf->n)), 0.0f, INFINITY);
            col = v3_add(col, v3_scale(shade_trace(tc, ss, &rr, depth + 1, weight * R, layers, NULL), R));
        }
        if (T > 0.0f && weight * T > SHADE_MIN_WEIGHT) {
            vec3 t = v3_norm(v3_add(v3_scale(r->d, eta), v3_scale(sf->n, eta * cos_i - cos_t)));
            ray rt = ray_make(v3_madd(sf->p, sf->n, -s->epsilon), t, 0.0f, INFINITY);
            col = v3_add(col, v3_scale(shade_trace(tc, ss, &rt, depth + 1, weight * T, layers, NULL), T));
        }
    }
    if (sf->inside) {
        vec3 a = from_api(sf->m.absorb);
        col = v3_mul(col, v3(expf(-a.x * h->t), expf(-a.y * h->t), expf(-a.z * h->t)));
    }
    return col;
}

shade_settings shade_settings_for(const rtrt_scene *s, int max_depth, int shadows)
{
    return (shade_settings){max_depth, shadows, s->background, s->ambient};
}

vec3 shade_eyelight(trace_ctx *tc, ray *r, shade_aov *aov)
{
    hit h;
    return shade_eyelight_hit(tc, r, scene_intersect(tc, r, &h) ? &h : NULL, aov);
}

vec3 shade_eyelight_hit(trace_ctx *tc, const ray *r, const hit *hp, shade_aov *aov)
{
    if (!hp) {
        if (aov) {
            aov->depth = INFINITY;
            aov->normal = v3s(0.0f);
        }
        return v3s(0.0f);
    }
    surface sf;
    scene_surface(tc, r, hp, &sf);
    if (aov) {
        aov->depth = hp->t;
        aov->normal = sf.n;
    }
    return v3s(fabsf(v3_dot(sf.n, r->d)));
}

/* shade_trace's and shade_trace_hit's one body, inlined into both so the
 * single-ray path (every slice, MIP and isosurface pixel) reads its hit's
 * fields where scene_intersect stored them: no call in between and no copy
 * of the hit (a 16-byte reload of fields just stored one by one stalled on
 * store forwarding and cost the slice view ~10% of its frame). */
static inline __attribute__((always_inline)) vec3 trace_from_hit(trace_ctx *tc, const shade_settings *ss, ray *r,
                                                                 const hit *hp, const shade_pre *pre, int depth,
                                                                 float weight, int layers, shade_aov *aov)
{
    const rtrt_scene *s = tc->scene;
    if (!hp) {
        if (aov) {
            aov->depth = INFINITY;
            aov->normal = v3s(0.0f);
        }
        return s->env.rgb ? texture_env(&s->env, r->d) : ss->background;
    }
    if (__builtin_expect(hp->sub == VOLUME_HIT_DVR, 0) && PRIM_TYPE(hp->prim) == PRIM_VOLUME)
        return shade_dvr(tc, ss, r, hp, depth, weight, layers, aov);
    if ((hp->sub == VOLUME_HIT_SLICE || hp->sub == VOLUME_HIT_MIP) && PRIM_TYPE(hp->prim) == PRIM_VOLUME) {
        /* a value hit (slice, MIP) is emissive: its colour and, for the
         * AOVs, scene_surface's normal (the hit's, turned to face the ray)
         * without the rest of the surface (a slice view's pixel spent a
         * sixth of its instructions there) */
        surface vs;
        volume_value_surface(&tc->styles[PRIM_INDEX(hp->prim)], hp, &vs);
        if (aov) {
            aov->depth = hp->t;
            aov->normal = v3_dot(hp->n, r->d) > 0.0f ? v3_neg(hp->n) : hp->n;
        }
        return from_api(vs.m.color);
    }
    /* pre's surface is read where it lies (written a packet ago: a copy
     * here would be reloaded through store forwarding, field by field) */
    surface own;
    const surface *sf = pre ? &pre->sf : &own;
    if (!pre) scene_surface(tc, r, hp, &own);
    if (aov) {
        aov->depth = hp->t; /* camera rays are unit length: t is the distance */
        aov->normal = sf->n;
    }
    if (sf->emissive || sf->m.kind == RTRT_MATERIAL_EMISSIVE) return from_api(sf->m.color);
    if (sf->m.kind == RTRT_MATERIAL_DIELECTRIC) return shade_dielectric(tc, ss, r, hp, sf, depth, weight, layers);
    vec3 col = shade_local(tc, ss, sf, r->d, pre);
    if (sf->m.kind == RTRT_MATERIAL_POLISHED && depth < ss->max_depth) {
        /* the clear coat reflects F, the diffuse base shows through the rest */
        float r0 = (sf->m.ior - 1.0f) / (sf->m.ior + 1.0f);
        float F = shade_schlick(v3s(r0 * r0), -v3_dot(r->d, sf->n)).x;
        col = v3_scale(col, 1.0f - F);
        if (weight * F > SHADE_MIN_WEIGHT) {
            ray rr = ray_make(v3_madd(sf->p, sf->n, s->epsilon), v3_norm(v3_reflect(r->d, sf->n)), 0.0f, INFINITY);
            col = v3_add(col, v3_scale(shade_trace(tc, ss, &rr, depth + 1, weight * F, layers, NULL), F));
        }
    }
    if (sf->m.kind == RTRT_MATERIAL_METAL && depth < ss->max_depth) {
        float cos_theta = -v3_dot(r->d, sf->n);
        vec3 F = shade_schlick(from_api(sf->m.specular), cos_theta);
        float w = weight * v3_max_comp(F);
        if (w > SHADE_MIN_WEIGHT) {
            vec3 dir = v3_norm(v3_reflect(r->d, sf->n));
            if (sf->m.roughness > 0.0f) {
                /* a jittered lobe around the mirror direction; samples average it out */
                vec3 j = v3_norm(v3_madd(dir, in_unit_ball(tc), sf->m.roughness));
                if (v3_dot(j, sf->n) > 0.0f) dir = j;
            }
            ray rr = ray_make(v3_madd(sf->p, sf->n, s->epsilon), dir, 0.0f, INFINITY);
            col = v3_add(col, v3_mul(F, shade_trace(tc, ss, &rr, depth + 1, w, layers, NULL)));
        }
    }
    if (sf->opacity < 1.0f) {
        float behind = 1.0f - sf->opacity;
        col = v3_scale(col, sf->opacity);
        if (layers < SHADE_MAX_LAYERS && weight * behind > SHADE_MIN_WEIGHT) {
            /* continue the same ray past this surface: exact for the volume's cubic */
            ray rt = *r;
            rt.tmin = hp->t + s->epsilon;
            rt.tmax = INFINITY;
            col = v3_add(col, v3_scale(shade_trace(tc, ss, &rt, depth, weight * behind, layers + 1, NULL), behind));
        }
    }
    return col;
}

vec3 shade_trace(trace_ctx *tc, const shade_settings *ss, ray *r, int depth, float weight, int layers,
                 shade_aov *aov)
{
    hit h;
    return trace_from_hit(tc, ss, r, scene_intersect(tc, r, &h) ? &h : NULL, NULL, depth, weight, layers, aov);
}

vec3 shade_trace_hit(trace_ctx *tc, const shade_settings *ss, ray *r, const hit *hp, int depth, float weight,
                     int layers, shade_aov *aov)
{
    return trace_from_hit(tc, ss, r, hp, NULL, depth, weight, layers, aov);
}

vec3 shade_trace_pre(trace_ctx *tc, const shade_settings *ss, ray *r, const hit *h, const shade_pre *pre,
                     shade_aov *aov)
{
    return trace_from_hit(tc, ss, r, h, pre, 0, 1.0f, 0, aov);
}
