/* shade.c — local illumination and the recursive ray tree. */
#include "shade.h"

static vec3 from_api(rtrt_vec3 v) { return v3(v.x, v.y, v.z); }

static vec3 shade_local(trace_ctx *tc, const shade_settings *ss, const surface *sf, vec3 view_dir)
{
    const rtrt_scene *s = tc->scene;
    vec3 kd = from_api(sf->m.color), ks = from_api(sf->m.specular);
    vec3 n = sf->n;
    float f = 0.5f * (1.0f + v3_dot(n, from_api(s->ambient.up)));
    vec3 col = v3_mul(kd, v3_lerp(from_api(s->ambient.ground), from_api(s->ambient.sky), f));
    vec3 origin = v3_madd(sf->p, n, s->epsilon);
    for (uint32_t i = 0; i < s->lights_count; i++) {
        const rtrt_light *l = &s->lights[i];
        vec3 L;
        float dist;
        if (l->kind == RTRT_LIGHT_POINT) {
            L = v3_sub(from_api(l->position), sf->p);
            dist = v3_len(L);
            if (!(dist > 0.0f)) continue;
            L = v3_scale(L, 1.0f / dist);
        } else {
            L = v3_neg(from_api(l->direction));
            dist = INFINITY;
        }
        float ndl = v3_dot(n, L);
        if (ndl <= 0.0f) continue;
        if (ss->shadows) {
            ray sr = ray_make(origin, L, 0.0f, dist - 2.0f * s->epsilon);
            if (scene_occluded(tc, &sr)) continue;
        }
        vec3 lc = from_api(l->color);
        col = v3_add(col, v3_scale(v3_mul(kd, lc), ndl));
        if (sf->m.kind != RTRT_MATERIAL_DIFFUSE) {
            /* mirror of L about n, against the direction to the eye: (R . V) */
            float rv = v3_dot(v3_reflect(L, n), view_dir);
            if (rv > 0.0f) col = v3_add(col, v3_scale(v3_mul(ks, lc), powf(rv, sf->m.shininess)));
        }
    }
    return col;
}

vec3 shade_trace(trace_ctx *tc, const shade_settings *ss, ray *r, int depth, float weight, int layers,
                 shade_aov *aov)
{
    const rtrt_scene *s = tc->scene;
    hit h;
    if (!scene_intersect(tc, r, &h)) {
        if (aov) {
            aov->depth = INFINITY;
            aov->normal = v3s(0.0f);
        }
        return s->background;
    }
    surface sf;
    scene_surface(tc, r, &h, &sf);
    if (aov) {
        aov->depth = h.t; /* camera rays are unit length: t is the distance */
        aov->normal = sf.n;
    }
    if (sf.emissive) return from_api(sf.m.color);
    vec3 col = shade_local(tc, ss, &sf, r->d);
    if (sf.m.kind == RTRT_MATERIAL_METAL && depth < ss->max_depth) {
        float cos_theta = -v3_dot(r->d, sf.n);
        vec3 F = shade_schlick(from_api(sf.m.specular), cos_theta);
        float w = weight * v3_max_comp(F);
        if (w > SHADE_MIN_WEIGHT) {
            ray rr = ray_make(v3_madd(sf.p, sf.n, s->epsilon), v3_norm(v3_reflect(r->d, sf.n)), 0.0f, INFINITY);
            col = v3_add(col, v3_mul(F, shade_trace(tc, ss, &rr, depth + 1, w, layers, NULL)));
        }
    }
    if (sf.opacity < 1.0f) {
        float behind = 1.0f - sf.opacity;
        col = v3_scale(col, sf.opacity);
        if (layers < SHADE_MAX_LAYERS && weight * behind > SHADE_MIN_WEIGHT) {
            /* continue the same ray past this surface: exact for the volume's cubic */
            ray rt = *r;
            rt.tmin = h.t + s->epsilon;
            rt.tmax = INFINITY;
            col = v3_add(col, v3_scale(shade_trace(tc, ss, &rt, depth, weight * behind, layers + 1, NULL), behind));
        }
    }
    return col;
}
