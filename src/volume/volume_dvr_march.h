/* volume_dvr_march.h — what the scalar DVR march (volume_dvr.c) and its
 * 8-samples-at-a-time AVX2 form (volume_dvr8.c) share: one ray's march
 * parameters, the empty-space skip, the early-termination bound. Private to
 * the two files. */
#ifndef RTRT_VOLUME_DVR_MARCH_H
#define RTRT_VOLUME_DVR_MARCH_H

#include "volume_dvr.h"

/* One ray's march, in voxel coordinates: sample k sits at the middle of
 * [t0 + k dt, min(t0 + (k+1) dt, t_stop)], k < n. */
typedef struct dvr_march {
    const rtrt_volume *v;
    const volume_instance *vi;
    const rtrt_transfer_function *tf;
    float o[3], d[3], inv_d[3], inv_sp[3];
    float t0, dt, inv_dt, t_stop;
    int n;
    float x_hi[3];
    int c_hi[3];
    float vs, vo, shift; /* true = vs * stored + vo; the style's TF shift */
    float mu_scale, stop_at;
    vec3 light;
    int skip, early, shade;
    /* this thread's bitmap of the macrocells' visibility under tf and
     * shift, level 0 then level 1 (volume_dvr.c), or NULL: each block's
     * answer computed every time */
    const uint32_t *vis;
    /* with vis: level 0's distance map (volume_dvr.c, vis_distances), or NULL */
    const uint8_t *dist;
} dvr_march;

/* The distance map's cap, in level-0 blocks. */
#define DVR_DIST_CAP 8

/* Empty-space skipping for sample k in cell c: -1 if c's level-0 macrocell
 * holds something the transfer function shows (its index in *id), else
 * the first sample past the largest empty block around it (> k). */
int dvr_skip_to(const dvr_march *m, int k, const int c[3], size_t *id);

/* Whether level-0 macrocell id holds something the transfer function shows. */
int dvr_block_visible(const dvr_march *m, size_t id);

/* The early-termination table (volume_dvr.c, filled before any march). */
#define DONE_BINS 256
extern float dvr_done_rem[DONE_BINS];

/* Whether the march may stop: see the top of volume_dvr.c. */
static inline int dvr_done(const vec3 c, float a)
{
    float rem = 1.0f - a;
    if (rem >= 0.0087f) return 0; /* even at c = 1 (slope 0.44) the bound needs less */
    if (rem < 1.0f / 4096.0f) return 1;
    float m = minf(c.x, minf(c.y, c.z)) - 0.5f / 4096.0f;
    int b = m > 0.0f ? (int)(m * (float)DONE_BINS) : 0;
    b = b < DONE_BINS - 1 ? b : DONE_BINS - 1;
    return rem < dvr_done_rem[b];
}

/* DVR's per-voxel cache of an 8-bit volume (volume_dvr.c): 4 int16 a voxel
 * (a record), twice the central-difference gradient x, y, z and the stored
 * value, in bricks of DVR_G_BRICK^3 voxels whose x-rows hold DVR_G_ROW
 * records: the row's 4 voxels and a copy of the next brick's first one, so
 * voxels x and x + 1 of a row are always neighbouring records. Voxel i
 * along axis a is record (i / 4) * stride[a] + (i % 4) * unit_a, unit 1,
 * DVR_G_ROW, DVR_G_ROW * 4. */
#define DVR_G_BRICK 4
#define DVR_G_ROW (DVR_G_BRICK + 1)
#define DVR_G_RECORDS (DVR_G_ROW * DVR_G_BRICK * DVR_G_BRICK)
typedef struct dvr_voxels {
    const int16_t *g;
    int32_t stride[3]; /* a brick's step along each axis, in records */
} dvr_voxels;

/* The march of m by 8 samples at a time (AVX2; the same arithmetic lane by
 * lane as the scalar march, so the same bits): 0 where this build or CPU
 * has no AVX2 (the caller marches scalar), else 1 with *out filled. */
int volume_dvr_march8(const dvr_march *m, const dvr_voxels *vx, dvr_result *out);

/* The marches m[l] of the rays in `lanes` (at most 8, one volume and style,
 * each with n > 0), a ray a lane, one sample of each ray a step: each
 * lane does the scalar march's operations in its order, so out[l] is the
 * scalar march's result bit for bit. Empty blocks are skipped lane by lane
 * (dvr_skip_to); needs m's vis map where it skips. 0 where this build or
 * CPU has no AVX2. */
int volume_dvr_march_rays8(const dvr_march *m, unsigned lanes, const dvr_voxels *vx, dvr_result *out);

/* volume_dvr_march_rays8 with up to 16 rays (AVX-512, volume_dvr16.c): the
 * same result bit for bit. 0 where this build has no AVX-512 form (the
 * caller checks volume_avx512 for the CPU). */
int volume_dvr_march_rays16(const dvr_march *m, unsigned lanes, const dvr_voxels *vx, dvr_result *out);

#endif
