/* volume_trace.c — rays through a volume: nested 3D-DDA over the macrocell
 * levels, skipping blocks whose [min, max] excludes every isovalue (or, for
 * MIP, whose max cannot beat the best value so far), down to the cells,
 * where the cubic is solved exactly. Nothing here depends on data built for
 * a particular isovalue, so the isovalue may change every frame. MIP's own
 * passes are in volume_mip.c; the walk's state and DDA in volume_trace.h. */
#include <stdatomic.h>

#include "cell.h"
#include "volume_dvr.h"
#include "volume_trace.h"

/* The isosurface walk (volume_iso_walk.h), built twice: for any CPU and
 * with AVX2. The AVX2 build rounds every operation as the other does (no
 * FMA, no contraction), so the choice changes speed, not pixels;
 * test_volume's iso_simd case renders both and compares them. */
static _Atomic int iso_simd_off;

int volume_iso_set_simd(int on)
{
    atomic_store(&iso_simd_off, !on);
    return volume_avx2();
}

static int iso_run(vtrace *vt, const rtrt_volume_style *st, float t0, float t1)
{
#ifdef RTRT_HAVE_AVX2
    if (volume_avx2() && !atomic_load_explicit(&iso_simd_off, memory_order_relaxed))
        return volume_iso_run_avx2(vt, st->no_macrocells, t0, t1);
#endif
    return volume_iso_run_base(vt, st->no_macrocells, t0, t1);
}

/* The one place a world ray meets a volume: the ray in voxel coordinates
 * (voxel (i,j,k) at integer i,j,k) with the same parameter t, so every hit
 * distance stays in world units; and the part [*tn, *tf] of it inside the
 * volume and the clip box, with the voxel-space box clo..chi the walk is
 * limited to. Every mode (isosurface, MIP, and any later one) enters the
 * volume through here. Axis-aligned volumes (vi->oblique = 0) divide by
 * the spacing per axis as rtrt always has; oblique, flipped or permuted
 * ones apply the inverse matrix, and the world clip box is cut in world
 * space. Returns 0 if the ray misses. */
/* Its first step, the ray itself in voxel coordinates, which a DVR march
 * from a known entry needs alone (volume_ray_voxel_line). */
__attribute__((always_inline)) static inline void ray_voxel_line(const volume_instance *vi, const ray *r, float o[3],
                                                                 float d[3])
{
    float org[3] = {vi->origin.x, vi->origin.y, vi->origin.z};
    float ro[3] = {r->o.x, r->o.y, r->o.z}, rd[3] = {r->d.x, r->d.y, r->d.z};
    if (vi->oblique) {
        float rel[3] = {ro[0] - org[0], ro[1] - org[1], ro[2] - org[2]};
        for (int a = 0; a < 3; a++) {
            o[a] = vi->inv[a][0] * rel[0] + vi->inv[a][1] * rel[1] + vi->inv[a][2] * rel[2];
            d[a] = vi->inv[a][0] * rd[0] + vi->inv[a][1] * rd[1] + vi->inv[a][2] * rd[2];
        }
    } else {
        const rtrt_volume *v = vi->vol;
        float sp[3] = {v->spacing.x, v->spacing.y, v->spacing.z};
        for (int a = 0; a < 3; a++) {
            /* x / 1 is x exactly: unit spacing (most raw volumes) takes no
             * divisions here, two of the nine a ray made */
            int unit = sp[a] == 1.0f;
            o[a] = unit ? ro[a] - org[a] : (ro[a] - org[a]) / sp[a];
            d[a] = unit ? rd[a] : rd[a] / sp[a];
        }
    }
}

/* The body, inline: vtrace_begin takes 1 / d from it (inv_out) rather
 * than dividing again (per-ray divisions were most of the set-up's cost). */
__attribute__((always_inline)) static inline int ray_to_voxel(const volume_instance *vi, const rtrt_volume_style *st,
                                                              const ray *r, float o[3], float d[3], float clo[3],
                                                              float chi[3], float *tn_out, float *tf_out,
                                                              float *inv_out)
{
    const rtrt_volume *v = vi->vol;
    float org[3] = {vi->origin.x, vi->origin.y, vi->origin.z};
    float ro[3] = {r->o.x, r->o.y, r->o.z}, rd[3] = {r->d.x, r->d.y, r->d.z};
    float lo_w[3] = {st->clip_lo.x, st->clip_lo.y, st->clip_lo.z}, hi_w[3] = {st->clip_hi.x, st->clip_hi.y, st->clip_hi.z};
    float tn = r->tmin, tf = r->tmax;
    ray_voxel_line(vi, r, o, d);
    if (vi->oblique) {
        for (int a = 0; a < 3; a++) {
            clo[a] = 0.0f;
            chi[a] = (float)(v->dims[a] - 1);
        }
        if (st->clip_enabled) {
            /* the world clip box: cut the ray in world space (exact), and
             * bound the walk by the box's corners in voxel space */
            float bl[3] = {INFINITY, INFINITY, INFINITY}, bh[3] = {-INFINITY, -INFINITY, -INFINITY};
            for (int k = 0; k < 8; k++) {
                float w[3] = {((k & 1) ? hi_w[0] : lo_w[0]) - org[0], ((k & 2) ? hi_w[1] : lo_w[1]) - org[1],
                              ((k & 4) ? hi_w[2] : lo_w[2]) - org[2]};
                for (int a = 0; a < 3; a++) {
                    float p = vi->inv[a][0] * w[0] + vi->inv[a][1] * w[1] + vi->inv[a][2] * w[2];
                    bl[a] = p < bl[a] ? p : bl[a];
                    bh[a] = p > bh[a] ? p : bh[a];
                }
            }
            for (int a = 0; a < 3; a++) {
                clo[a] = bl[a] > clo[a] ? bl[a] : clo[a];
                chi[a] = bh[a] < chi[a] ? bh[a] : chi[a];
                if (!(clo[a] < chi[a])) return 0;
                if (!(lo_w[a] < hi_w[a])) return 0;
                if (rd[a] == 0.0f) {
                    if (ro[a] < lo_w[a] || ro[a] > hi_w[a]) return 0;
                    continue;
                }
                float inv = 1.0f / rd[a];
                float ta = (lo_w[a] - ro[a]) * inv, tb = (hi_w[a] - ro[a]) * inv;
                if (ta > tb) {
                    float t = ta;
                    ta = tb;
                    tb = t;
                }
                tn = ta > tn ? ta : tn;
                tf = tb < tf ? tb : tf;
            }
        }
    } else {
        float sp[3] = {v->spacing.x, v->spacing.y, v->spacing.z};
        for (int a = 0; a < 3; a++) {
            clo[a] = 0.0f;
            chi[a] = (float)(v->dims[a] - 1);
            if (st->clip_enabled) {
                float l = (lo_w[a] - org[a]) / sp[a], h = (hi_w[a] - org[a]) / sp[a];
                clo[a] = l > clo[a] ? l : clo[a];
                chi[a] = h < chi[a] ? h : chi[a];
                if (!(clo[a] < chi[a])) return 0;
            }
        }
    }
    for (int a = 0; a < 3; a++) {
        float inv = 1.0f / d[a];
        if (inv_out) inv_out[a] = inv;
        float ta = (clo[a] - o[a]) * inv, tb = (chi[a] - o[a]) * inv;
        if (ta > tb) {
            float t = ta;
            ta = tb;
            tb = t;
        }
        if (d[a] == 0.0f) {
            if (o[a] < clo[a] || o[a] > chi[a]) return 0;
            continue;
        }
        tn = ta > tn ? ta : tn;
        tf = tb < tf ? tb : tf;
    }
    if (!(tn <= tf)) return 0;
    *tn_out = tn;
    *tf_out = tf;
    return 1;
}

int volume_ray_to_voxel(const volume_instance *vi, const rtrt_volume_style *st, const ray *r, float o[3], float d[3],
                        float clo[3], float chi[3], float *tn_out, float *tf_out)
{
    return ray_to_voxel(vi, st, r, o, d, clo, chi, tn_out, tf_out, NULL);
}


/* Sets up the voxel-space ray and clip ranges; returns 0 if the ray misses. */
int vtrace_begin(vtrace *vt, const volume_instance *vi, const rtrt_volume_style *st, const ray *r, int mode,
                        float *t0, float *t1)
{
    const rtrt_volume *v = volume_step(vi->vol, st->time);
    vt->v = v;
    vt->mode = mode;
    vt->iso_n = 0;
    vt->neg = 0;
    vt->cm = NULL;
    if (mode != TRACE_MIP)
        for (int k = 0; k < st->iso_count; k++) {
            if (mode == TRACE_OCCLUSION && st->iso_opacity[k] < 1.0f) continue;
            vt->iso[vt->iso_n] = volume_to_stored(vi->vol, st->iso[k]);
            vt->iso_id[vt->iso_n++] = k;
        }
    if (mode != TRACE_MIP && vt->iso_n == 0) return 0;
    float clo[3], chi[3], tn, tf;
    if (!ray_to_voxel(vi, st, r, vt->o, vt->d, clo, chi, &tn, &tf, vt->inv_d)) return 0;
    vt->cells_per_block[0] = 1;
    vt->shift[0] = 0;
    for (int l = 0; l < MACRO_LEVELS; l++) {
        vt->cells_per_block[l + 1] = v->macro[l].cells_per_block;
        vt->shift[l + 1] = v->macro[l].shift;
    }
    float dmax = maxf(fabsf(vt->d[0]), maxf(fabsf(vt->d[1]), fabsf(vt->d[2])));
    /* one division a ray: block edges are powers of two, so 1 / bs is exact
     * and (1e-3 bs) / dmax = bs (1e-3 / dmax) bit for bit (scaling by a
     * power of two commutes with rounding; a nudge below 1e-38 would not) */
    float q = 1e-3f / dmax;
    for (int l = 0; l < LEVELS; l++) {
        float bs = (float)vt->cells_per_block[l];
        union { uint32_t u; float f; } inv = {(uint32_t)(127 - vt->shift[l]) << 23};
        vt->inv_bs[l] = inv.f;
        vt->nudge[l] = bs * q;
    }
    for (int a = 0; a < 3; a++) {
        /* floor and ceiling without floorf and ceilf (libm calls or
         * ten-instruction emulations on baseline x86-64, 6 a ray: 4 % of
         * the MRI's isosurface instructions): ray_to_voxel leaves
         * 0 <= clo < 2^31 and chi < 2^31 (the volume's last index at most),
         * so truncation is floor on clo, and on chi >= 0 the ceiling is the
         * truncation plus one where it cut something off; a negative chi
         * (then clo < chi fails first, but kept exact) takes ceilf */
        int cl = (int)clo[a], ct = (int)chi[a];
        int ch = (chi[a] >= 0.0f ? ct + (chi[a] > (float)ct) : (int)ceilf(chi[a])) - 1;
        if (cl < 0) cl = 0;
        if (ch > v->dims[a] - 2) ch = v->dims[a] - 2;
        if (ch < cl) ch = cl;
        for (int l = 0; l < LEVELS; l++) {
            /* block edges are powers of two: shifts, not divisions, per ray */
            vt->lo[l][a] = cl >> vt->shift[l];
            vt->hi[l][a] = ch >> vt->shift[l];
        }
    }
    *t0 = tn;
    *t1 = tf;
    return 1;
}

void volume_ray_voxel_line(const volume_instance *vi, const ray *r, float o[3], float d[3])
{
    ray_voxel_line(vi, r, o, d);
}

int volume_ray_voxel_span(const volume_instance *vi, const rtrt_volume_style *st, const ray *r, float o[3], float d[3],
                          float *t0, float *t1)
{
    /* what vtrace_begin finds for MIP, without the walk's set-up (slices
     * ask this once a pixel: the set-up was an eighth of a slice frame) */
    float clo[3], chi[3];
    return volume_ray_to_voxel(vi, st, r, o, d, clo, chi, t0, t1);
}

/* The frame's cell masks, where they were made for vt's isovalues, each
 * inside its interval (an occlusion walk leaves out the translucent ones). */
static inline void use_cellmask(vtrace *vt, const volume_cellmask *cm)
{
    if (!cm || cm->v != vt->v || cm->iso_n != vt->iso_n) return;
    for (int k = 0; k < vt->iso_n; k++)
        if (!(vt->iso[k] >= cm->lo[k] && vt->iso[k] <= cm->hi[k])) return;
    vt->cm = cm;
}

int volume_intersect(const volume_instance *vi, const rtrt_volume_style *st, const volume_cellmask *cm, ray *r, hit *h,
                     uint32_t ref)
{
    if (st->mode == RTRT_VOLUME_MIP) return volume_mip_intersect(vi, st, r, h, ref);
    if (st->mode == RTRT_VOLUME_DVR) return volume_dvr_intersect(vi, st, r, h, ref);
    if (st->mode == RTRT_VOLUME_SLICE) return volume_slice_intersect(vi, st, r, h, ref);
    vtrace vt;
    float t0, t1;
    if (!vtrace_begin(&vt, vi, st, r, TRACE_FIRST_HIT, &t0, &t1)) return 0;
    use_cellmask(&vt, cm);
    const rtrt_volume *v = vt.v;
    if (!iso_run(&vt, st, t0, t1)) return 0;
    if (!(vt.t > r->tmin && vt.t < r->tmax)) return 0;
    float c[8], g[3];
    volume_cell_corners(v, vt.cell[0], vt.cell[1], vt.cell[2], c);
    cell_gradient(c, vt.local[0], vt.local[1], vt.local[2], g);
    /* a negative value scale turns the true value's gradient around */
    if (vi->vol->vscale < 0.0f) g[0] = -g[0], g[1] = -g[1], g[2] = -g[2];
    vec3 n;
    if (vi->oblique) {
        /* chain rule to world space: voxel = inv * (world - origin), so the
         * world gradient is inv^T times the voxel one */
        float w[3];
        for (int j = 0; j < 3; j++) w[j] = vi->inv[0][j] * g[0] + vi->inv[1][j] * g[1] + vi->inv[2][j] * g[2];
        n = v3_norm(v3(w[0], w[1], w[2]));
    } else {
        /* chain rule to world space: voxel coordinate = world / spacing */
        const rtrt_volume *p = vi->vol;
        n = v3_norm(v3(g[0] / p->spacing.x, g[1] / p->spacing.y, g[2] / p->spacing.z));
    }
    if (!(v3_dot(n, n) > 0.5f)) n = v3_neg(r->d);
    h->t = vt.t;
    h->u = h->v = 0.0f;
    h->prim = ref;
    h->sub = vt.which;
    h->n = n;
    r->tmax = vt.t;
    return 1;
}

int volume_occluded(const volume_instance *vi, const rtrt_volume_style *st, const volume_cellmask *cm, const ray *r)
{
    /* a projection casts no shadow; nor, here, do DVR and slices */
    if (st->mode != RTRT_VOLUME_ISOSURFACE) return 0;
    vtrace vt;
    float t0, t1;
    if (!vtrace_begin(&vt, vi, st, r, TRACE_OCCLUSION, &t0, &t1)) return 0;
    use_cellmask(&vt, cm);
    return iso_run(&vt, st, t0, t1) && vt.t > r->tmin && vt.t < r->tmax;
}

void volume_surface(const volume_instance *vi, const rtrt_volume_style *st, const hit *h, surface *sf)
{
    (void)vi;
    sf->n = h->n;
    if (h->sub < 0) { /* MIP, slice (DVR is composited by the shader) */
        volume_value_surface(st, h, sf);
        return;
    }
    rtrt_vec3 col = st->iso_color[h->sub];
    if (col.x == 0.0f && col.y == 0.0f && col.z == 0.0f) col = (rtrt_vec3){0.85f, 0.8f, 0.72f};
    sf->m = (rtrt_material){RTRT_MATERIAL_PHONG, col, {0.25f, 0.25f, 0.25f}, 24.0f};
    sf->emissive = 0;
    sf->opacity = st->iso_opacity[h->sub];
}
