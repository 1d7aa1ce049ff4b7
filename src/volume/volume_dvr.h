/* volume_dvr.h — the volume modes that show values rather than surfaces:
 * direct volume rendering (an emission-absorption ray march through a
 * transfer function, volume_dvr.c) and slice planes (volume_slice.c), and
 * the trilinear sample both read. */
#ifndef RTRT_VOLUME_DVR_H
#define RTRT_VOLUME_DVR_H

#include "transfer_function.h"
#include "volume.h"

/* hit.sub of a volume hit that is not an isosurface: h.u holds the value
 * (MIP, SLICE) or the ray parameter where the ray leaves the volume (DVR). */
enum { VOLUME_HIT_MIP = -1, VOLUME_HIT_SLICE = -2, VOLUME_HIT_DVR = -3 };

/* The shading of DVR samples: a headlight (the light comes from the eye). */
#define DVR_AMBIENT 0.3f
#define DVR_DIFFUSE 0.7f
#define DVR_SPECULAR 0.2f
#define DVR_SHININESS 32

/* The trilinear value at p (voxel coordinates), p clamped to the volume. */
float volume_value_at(const rtrt_volume *v, const float p[3]);

/* The ray in voxel coordinates (o + t d, t the ray's own parameter) and
 * the range [t0, t1] of it inside the volume and the clip box, within
 * (r->tmin, r->tmax); 0 if the ray misses (volume_trace.c). */
int volume_ray_voxel_span(const volume_instance *vi, const rtrt_volume_style *st, const ray *r, float o[3], float d[3],
                          float *t0, float *t1);

/* volume_ray_voxel_span's o and d alone (the same bits), for a ray whose span is known. */
void volume_ray_voxel_line(const volume_instance *vi, const ray *r, float o[3], float d[3]);

/* DVR: a hit at the point where r enters the volume (t), exit in h->u,
 * sub VOLUME_HIT_DVR; the shader composites (render/shade_dvr.c). */
int volume_dvr_intersect(const volume_instance *vi, const rtrt_volume_style *st, ray *r, hit *h, uint32_t ref);

typedef struct dvr_result {
    vec3 c;         /* accumulated colour, linear light, premultiplied by opacity */
    float a;        /* accumulated opacity */
    float t_half;   /* ray parameter where a first reached 0.5; +inf if never */
    int terminated; /* stopped early: nothing behind can change the pixel by more than one level */
} dvr_result;

/* Marches r's samples between where it enters the volume (t_begin) and
 * t_end (the exit, or the closest opaque thing inside the volume). The
 * samples sit at the middle of the steps [t0 + k step, t0 + (k+1) step]
 * counted from the entry t0, the last step cut at t_end: where the march
 * stops never moves a sample, nor does skipping. */
void volume_dvr_march(const volume_instance *vi, const rtrt_volume_style *st, const ray *r, float t_begin, float t_end,
                      dvr_result *out);

/* The marches of up to DVR_PACKET rays through one volume and style (lane
 * l in `lanes`: r[l] from t_begin[l] to t_end[l], into out[l]; t_begin[l]
 * where volume_dvr_intersect found r[l] entering, h.t, and t_end[l] at
 * most the exit it found, h.u, as shade_dvr marches), each
 * exactly what volume_dvr_march gives it: 8-bit volumes on AVX2 march the
 * rays side by side, a lane a ray (volume_dvr8.c: lanes 0-7 and 8-15 each
 * a march), on AVX-512 all 16 in one (volume_dvr16.c), which pays where the
 * rays are neighbours (a 4x4 pixel block, lanes row by row: they meet the
 * same blocks and stop at about the same depth). */
#define DVR_PACKET 16
void volume_dvr_march_packet(const volume_instance *vi, const rtrt_volume_style *st, const ray *r, const float *t_begin,
                             const float *t_end, unsigned lanes, dvr_result *out);

/* on = 0: every march takes the scalar loop, 1 (the default): the 8-wide
 * AVX2 one where it can (tests compare the two). Returns whether this build
 * and CPU have the 8-wide march at all. */
int volume_dvr_set_simd(int on);

/* on = 0: packets march as two 8-wide AVX2 halves even where the 16-wide
 * AVX-512 march could run (tests compare them); 1 (the default): 16-wide
 * where it can. Returns whether this build and CPU have the 16-wide march. */
int volume_dvr_set_wide16(int on);

/* Frees what DVR cached for v (its gradient volume); rtrt_volume_destroy calls it. */
void volume_dvr_free(rtrt_volume *v);

/* SLICE: the plane's point on r inside the volume; h->u the value there. */
int volume_slice_intersect(const volume_instance *vi, const rtrt_volume_style *st, ray *r, hit *h, uint32_t ref);

/* The emissive surface of a value hit (MIP, SLICE): window and colour map. */
void volume_value_surface(const rtrt_volume_style *st, const hit *h, surface *sf);

#endif
