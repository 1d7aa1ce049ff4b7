/* shade_dvr.c — DVR volumes in the scene, composited by depth. */
#include "shade_dvr.h"

#include "../volume/volume_dvr.h"

vec3 shade_dvr(trace_ctx *tc, const shade_settings *ss, ray *r, const hit *h, int depth, float weight, int layers,
               shade_aov *aov)
{
    const rtrt_scene *s = tc->scene;
    uint32_t i = PRIM_INDEX(h->prim);
    float t_in = h->t, t_out = h->u;
    uint64_t saved = tc->hidden_volumes;
    if (i < 64) tc->hidden_volumes |= (uint64_t)1 << i;
    /* past the 64 volumes the mask holds, what is behind starts at the exit
     * (geometry inside such a volume is not composited by depth) */
    float t_behind = i < 64 ? t_in : t_out + s->epsilon;
    /* where the march must stop: the closest thing behind the entry */
    ray probe = *r;
    probe.tmin = t_behind;
    probe.tmax = INFINITY;
    hit hb;
    float t_end = t_out;
    if (scene_intersect(tc, &probe, &hb) && hb.t < t_end) t_end = hb.t;
    dvr_result m;
    volume_dvr_march(&s->volumes[i], &tc->styles[i], r, t_in, t_end, &m);
    vec3 col = m.c;
    shade_aov behind = {INFINITY, v3s(0.0f)};
    if (!m.terminated && m.a < 1.0f && layers < SHADE_MAX_LAYERS) {
        ray rt = *r;
        rt.tmin = t_behind;
        rt.tmax = INFINITY;
        float through = 1.0f - m.a;
        vec3 b = shade_trace(tc, ss, &rt, depth, weight * through, layers + 1, aov ? &behind : NULL);
        col = v3_add(col, v3_scale(b, through));
    }
    tc->hidden_volumes = saved;
    if (aov) {
        if (m.t_half < INFINITY) {
            aov->depth = m.t_half;
            aov->normal = v3_neg(r->d);
        } else {
            *aov = behind;
        }
    }
    return col;
}
