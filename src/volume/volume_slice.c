/* volume_slice.c — slice planes: where a ray meets the style's plane inside
 * the volume (and its clip box), the trilinear value there; and the
 * emissive colour of value hits (MIP and slices) through the window and the
 * colour map. A slice is an opaque surface, so it meets geometry, other
 * volumes and the DVR march by depth like any other hit. */
#include <xmmintrin.h>

#include "colormap.h"
#include "volume_dvr.h"

int volume_slice_intersect(const volume_instance *vi, const rtrt_volume_style *st, ray *r, hit *h, uint32_t ref)
{
    vec3 n = v3(st->slice_normal.x, st->slice_normal.y, st->slice_normal.z);
    float den = v3_dot(n, r->d);
    if (den == 0.0f) return 0; /* parallel to the plane */
    float t = (st->slice_offset - v3_dot(n, r->o)) / den;
    if (!(t > r->tmin && t < r->tmax)) return 0;
    const rtrt_volume *v = volume_step(vi->vol, st->time);
    float o[3], d[3], p[3];
    if (!vi->oblique && !st->clip_enabled) {
        /* the common case, without the span: the ray in voxel space as
         * volume_ray_to_voxel computes it (the same divisions, so the same
         * point and value), and the plane's point tested against the volume's
         * box (a point on the box's faces counts as inside, as the span's
         * closed [t0, t1] does; only a point within rounding of a face can
         * be classified otherwise) */
        /* (four lanes at once: divps, mulps and addps round each lane as
         * the scalar division, product and sum do, and no FMA is fused, so
         * the lanes are those floats exactly; the fourth lane divides 0 by 1) */
        const rtrt_volume *v0 = vi->vol;
        __m128 org = _mm_setr_ps(vi->origin.x, vi->origin.y, vi->origin.z, 0.0f);
        __m128 sp = _mm_setr_ps(v0->spacing.x, v0->spacing.y, v0->spacing.z, 1.0f);
        __m128 ov = _mm_div_ps(_mm_sub_ps(_mm_setr_ps(r->o.x, r->o.y, r->o.z, 0.0f), org), sp);
        __m128 dv = _mm_div_ps(_mm_setr_ps(r->d.x, r->d.y, r->d.z, 0.0f), sp);
        __m128 pv = _mm_add_ps(ov, _mm_mul_ps(dv, _mm_set1_ps(t)));
        __m128 hi = _mm_setr_ps((float)(v0->dims[0] - 1), (float)(v0->dims[1] - 1), (float)(v0->dims[2] - 1), 0.0f);
        /* ordered compares: a NaN lane fails, as !(p >= 0 && p <= hi) does */
        int in = _mm_movemask_ps(_mm_and_ps(_mm_cmpge_ps(pv, _mm_setzero_ps()), _mm_cmple_ps(pv, hi)));
        if ((in & 7) != 7) return 0;
        float p4[4];
        _mm_storeu_ps(p4, pv);
        for (int a = 0; a < 3; a++) p[a] = p4[a];
    } else {
        float t0, t1;
        if (!volume_ray_voxel_span(vi, st, r, o, d, &t0, &t1)) return 0;
        if (!(t >= t0 && t <= t1)) return 0;
        for (int a = 0; a < 3; a++) p[a] = o[a] + d[a] * t;
    }
    h->t = t;
    h->u = v->vscale * volume_value_at(v, p) + v->voffset; /* the true value: windows are in true values */
    h->v = 0.0f;
    h->prim = ref;
    h->sub = VOLUME_HIT_SLICE;
    /* a unit normal (the axis slices' (1, 0, 0) and so on) is its own
     * v3_norm (sqrt 1 = 1, 1 / 1 = 1): skip the square root and division */
    vec3 un = v3_dot(n, n) == 1.0f ? n : v3_norm(n);
    h->n = den < 0.0f ? un : v3_neg(un); /* facing the ray */
    r->tmax = t;
    return 1;
}

void volume_value_surface(const rtrt_volume_style *st, const hit *h, surface *sf)
{
    float rgb[3] = {1.0f, 1.0f, 1.0f};
    if (h->sub != VOLUME_HIT_DVR) {
        float g = (h->u - st->window_lo) / (st->window_hi - st->window_lo);
        colormap_linear(st->colormap, g, rgb);
    }
    sf->m = (rtrt_material){RTRT_MATERIAL_DIFFUSE, {rgb[0], rgb[1], rgb[2]}, {0, 0, 0}, 1.0f};
    sf->emissive = 1;
    sf->opacity = 1.0f;
}
