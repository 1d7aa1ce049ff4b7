/* shade_dvr.c — DVR volumes in the scene, composited by depth. */
#include "shade_dvr.h"

#include "../volume/volume_dvr.h"

/* Where the march of r must stop: the closest thing behind the entry (the
 * volume hidden), else its exit t_out. */
static float march_end(trace_ctx *tc, const ray *r, float t_behind, float t_out)
{
    ray probe = *r;
    probe.tmin = t_behind;
    probe.tmax = INFINITY;
    hit hb;
    float t_end = t_out;
    if (scene_intersect(tc, &probe, &hb) && hb.t < t_end) t_end = hb.t;
    return t_end;
}

/* Whether hit h is a DVR volume's entry (as trace_from_hit dispatches it). */
static inline int dvr_hit(const hit *h) { return h->sub == VOLUME_HIT_DVR && PRIM_TYPE(h->prim) == PRIM_VOLUME; }

unsigned shade_dvr_prepare(trace_ctx *tc, const ray *r, const hit *h, unsigned found, dvr_result *pre)
{
    const rtrt_scene *s = tc->scene;
    unsigned lanes = 0;
    uint32_t vol = 0;
    float t_in[DVR_PACKET], t_end[DVR_PACKET];
    for (unsigned todo = found; todo; todo &= todo - 1) {
        int l = __builtin_ctz(todo);
        if (!dvr_hit(&h[l])) continue;
        uint32_t i = PRIM_INDEX(h[l].prim);
        if (!lanes) vol = i;
        if (i != vol) continue; /* another volume: shade_dvr marches it */
        /* shade_dvr's end of the march: the probe with the volume hidden */
        uint64_t saved = tc->hidden_volumes;
        if (i < 64) tc->hidden_volumes |= (uint64_t)1 << i;
        t_in[l] = h[l].t;
        t_end[l] = march_end(tc, &r[l], i < 64 ? h[l].t : h[l].u + s->epsilon, h[l].u);
        tc->hidden_volumes = saved;
        lanes |= 1u << l;
    }
    if (lanes) volume_dvr_march_packet(&s->volumes[vol], &tc->styles[vol], r, t_in, t_end, lanes, pre);
    return lanes;
}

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
    dvr_result m;
    if (tc->dvr_pre) { /* marched ahead (shade_dvr_prepare), to the same end */
        m = *tc->dvr_pre;
        tc->dvr_pre = NULL;
    } else {
        float t_end = march_end(tc, r, t_behind, t_out);
        volume_dvr_march(&s->volumes[i], &tc->styles[i], r, t_in, t_end, &m);
    }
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
