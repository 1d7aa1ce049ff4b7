/* volume.h — the rtrt_volume internals: voxels in 4x4x4 bricks addressed by
 * per-axis offset tables, a two-level min/max macrocell hierarchy, and the
 * entry points the scene calls for rays that reach a volume's box. */
#ifndef RTRT_VOLUME_H
#define RTRT_VOLUME_H

#include <stddef.h>
#include <stdint.h>

#include "../geom/ray.h"
#include "../geom/surface.h"
#include "../par/context.h"

#define BRICK 4          /* voxels per brick edge: 64 u8 = one cache line */
#define MACRO_LEVELS 2
#define MACRO_RATIO 4 /* level 0 blocks are 4^3 cells; each level above groups MACRO_RATIO_UP^3 */
#define MACRO_RATIO_UP 8
_Static_assert((MACRO_RATIO & (MACRO_RATIO - 1)) == 0 && (MACRO_RATIO_UP & (MACRO_RATIO_UP - 1)) == 0,
               "macrocell edges must be powers of two");

typedef struct macro_level {
    int cells_per_block;  /* edge of one block, in cells: a power of two */
    int shift;            /* log2(cells_per_block) */
    int dims[3];          /* blocks along each axis */
    float *minmax;        /* 2 floats per block, x fastest */
} macro_level;

struct rtrt_volume {
    int dims[3];
    rtrt_voxel_type type;
    vec3 spacing;
    int bricked;
    void *data;           /* voxels in storage order */
    size_t data_bytes;
    size_t *offset[3];    /* element offset of coordinate i along each axis */
    float vmin, vmax;
    int has_nan;          /* some voxel is NaN (f32 no-data): block minima bound no ray's values */
    macro_level macro[MACRO_LEVELS];
    /* true values: value = vscale * stored + voffset (1, 0 unless the file
     * says otherwise); the stored voxels and vmin/vmax stay in stored units */
    float vscale, voffset;
    /* voxel-to-world: has_xform says xform (3 rows of a 4x4, row-major)
     * holds a matrix that is not a positive diagonal (else spacing is it) */
    int has_xform;
    double xform[3][4];
    double translation[3];  /* the file's placement of voxel (0,0,0) */
    rtrt_world_space space;
    /* time series: series[0..steps-1], series[0] is this volume; each step
     * has its own bricks and macrocells (and shares the rest above) */
    int steps;
    struct rtrt_volume **series;
    /* DVR's gradient volume, built by the first shaded march that needs it
     * (volume_dvr.c); NULL until then */
    struct dvr_gradients *_Atomic dvr_grad;
};


/* Allocates storage and offset tables for desc (no voxels yet). */
rtrt_status volume_alloc(rtrt_context *ctx, const rtrt_volume_desc *desc, rtrt_volume **out);
/* Stores z-slice z from src (desc type, x fastest; byte-swapped when swap). */
void volume_store_slice(rtrt_volume *v, int z, const void *src, int swap);
/* Slices [z0, z1) from src (slice z0 first), in parallel on the context's workers. */
rtrt_status volume_store_slices(rtrt_context *ctx, rtrt_volume *v, const void *src, int z0, int z1, int swap);
/* Slices [0, nz) from one contiguous block, in parallel on the context's workers. */
rtrt_status volume_store_all(rtrt_context *ctx, rtrt_volume *v, const void *src, int swap);
/* Value range and macrocells; call once after the voxels are stored. */
rtrt_status volume_finish(rtrt_context *ctx, rtrt_volume *v);

/* A true value (isovalue, window) in the stored units the voxels and the
 * macrocells hold (v: the volume whose value scale applies, a series'
 * first step): one conversion per ray or block, not one per voxel. Every
 * test against stored values takes it from here, so all round alike. */
static inline float volume_to_stored(const rtrt_volume *v, float value)
{
    return v->vscale == 1.0f && v->voffset == 0.0f ? value : (value - v->voffset) / v->vscale;
}

/* While an isovalue moves a little (a sweep, a drag), the cull map
 * (render/tile_cull.c) and the cell masks (volume_cellmask.c) are made for
 * the interval within 1/VOLUME_ISO_REACH of the value range round it, and
 * kept while it stays inside: a step smaller than that is a small move. */
#define VOLUME_ISO_REACH 64.0f

/* Every voxel type volume_alloc admits, with its C type: X(ENUM, T) each,
 * for the switches that read voxels as floats (volume_voxel,
 * volume_cell_corners, the cell masks' fill). */
#define VOLUME_VOXEL_TYPES(X)                                                 \
    X(RTRT_VOXEL_U8, uint8_t) X(RTRT_VOXEL_I8, int8_t) X(RTRT_VOXEL_U16, uint16_t) \
    X(RTRT_VOXEL_I16, int16_t) X(RTRT_VOXEL_F32, float) X(RTRT_VOXEL_F64, double) \
    X(RTRT_VOXEL_I32, int32_t) X(RTRT_VOXEL_U32, uint32_t)

/* Whether the range [mn, mx] meets one of the n intervals [lo[k], hi[k]]
 * (for lo = hi = iso: iso >= mn && iso <= mx, the walk's test); NaN
 * bounds meet nothing. The cull's live blocks and the cell masks' bits. */
static inline int volume_range_meets(const float *lo, const float *hi, int n, float mn, float mx)
{
    for (int k = 0; k < n; k++)
        if (hi[k] >= mn && lo[k] <= mx) return 1;
    return 0;
}

/* Value of voxel (x, y, z). */
float volume_voxel(const rtrt_volume *v, int x, int y, int z);
#define VOLUME_CORNERS_(T)                                                  \
    do {                                                                    \
        const T *d = (const T *)v->data;                                    \
        c[0] = (float)d[x0 + y0 + z0], c[1] = (float)d[x1 + y0 + z0];       \
        c[2] = (float)d[x0 + y1 + z0], c[3] = (float)d[x1 + y1 + z0];       \
        c[4] = (float)d[x0 + y0 + z1], c[5] = (float)d[x1 + y0 + z1];       \
        c[6] = (float)d[x0 + y1 + z1], c[7] = (float)d[x1 + y1 + z1];       \
    } while (0)

/* The 8 corners of cell (x, y, z), bit 0 = +x, bit 1 = +y, bit 2 = +z.
 * Inline: the traversal calls it for every cell it visits. */
__attribute__((always_inline)) static inline void volume_cell_corners(const rtrt_volume *v, int x, int y, int z, float c[8])
{
    size_t x0 = v->offset[0][x], x1 = v->offset[0][x + 1];
    size_t y0 = v->offset[1][y], y1 = v->offset[1][y + 1];
    size_t z0 = v->offset[2][z], z1 = v->offset[2][z + 1];
    switch (v->type) {
#define VOLUME_CORNERS_CASE_(E, T) \
    case E: VOLUME_CORNERS_(T); break;
        VOLUME_VOXEL_TYPES(VOLUME_CORNERS_CASE_)
#undef VOLUME_CORNERS_CASE_
    default: __builtin_unreachable(); /* volume_alloc admits no other type */
    }
}

aabb volume_world_box(const rtrt_volume *v, vec3 origin);

/* A volume placed in a scene. */
typedef struct volume_instance {
    const rtrt_volume *vol;
    vec3 origin;
    aabb box;
    rtrt_volume_style style; /* the caller's; copied into each frame */
    float mip_step;          /* rtrt_scene_set_volume_mip_step: 0 = exact MIP */
    /* world <-> voxel: world = origin + lin * voxel. oblique = 0 when lin is
     * a positive diagonal (the spacing): then rays take today's per-axis
     * division, bit for bit; else the full matrices */
    int oblique;
    float lin[3][3], inv[3][3];
} volume_instance;

/* The true-value range over every step (value scale applied). */
void volume_true_range(const rtrt_volume *v, float *lo, float *hi);
/* Fills vi's placement (origin, matrices, world box) for v at origin. */
void volume_instance_place(volume_instance *vi, const rtrt_volume *v, vec3 origin);
/* The step a style's time shows (clamped to the series). */
static inline const rtrt_volume *volume_step(const rtrt_volume *v, int time)
{
    if (v->steps <= 1 || time <= 0) return v;
    return v->series[time < v->steps ? time : v->steps - 1];
}
/* Attaches steps 1..n-1 (each allocated, stored and finished) to v, which
 * owns them from then on. */
rtrt_status volume_attach_steps(rtrt_context *ctx, rtrt_volume *v, rtrt_volume **more, int n);

/* The world ray r in voxel coordinates (o, d; same parameter t), the
 * voxel-space box the walk keeps to (clo..chi) and the part [tn, tf] of
 * the ray inside the volume and the style's clip box; 0 if it misses. The
 * one entry every volume mode takes (volume_trace.c). */
int volume_ray_to_voxel(const volume_instance *vi, const rtrt_volume_style *st, const ray *r, float o[3], float d[3],
                        float clo[3], float chi[3], float *tn, float *tf);
/* The voxel-space boxes [lo, hi] of the level-0 macrocells whose range
 * holds one of st's isovalues (volume_cull.c): the only places the
 * isosurface walk can find a first hit. Each top-level block holding an
 * isovalue comes first as level 2 (its box holds its children's), then
 * its live level-0 blocks as level 1. fn returns 0 to go on, 1 to stop,
 * 2 (for a level-2 box) to pass over its children. Returns 0 when every
 * live block was given or passed over, -1 when stopped or when st is no
 * isosurface walked through the macrocells (nothing can be said). */
typedef int (*volume_block_fn)(void *arg, int level, const int lo[3], const int hi[3]);
int volume_live_blocks(const volume_instance *vi, const rtrt_volume_style *st, volume_block_fn fn, void *arg);
/* The same, one top-level block at a time (any order, any thread: each
 * call reads only the volume): their count (-1 where st is no isosurface
 * walked through the macrocells), and top block `top`'s boxes, 0 when
 * given or passed over, -1 when fn stopped. widen > 0 gives the blocks
 * whose range meets [iso - widen, iso + widen] (true units) for some
 * isovalue: a superset, which holds every isovalue in those intervals. */
int volume_live_top_count(const volume_instance *vi, const rtrt_volume_style *st);
int volume_live_blocks_top(const volume_instance *vi, const rtrt_volume_style *st, float widen, uint32_t top,
                           volume_block_fn fn, void *arg);
/* Scene hooks (volume_trace.c). cm: the frame's cell masks for this
 * volume (volume_cellmask.h), or NULL. */
typedef struct volume_cellmask volume_cellmask;
int volume_intersect(const volume_instance *vi, const rtrt_volume_style *st, const volume_cellmask *cm, ray *r, hit *h,
                     uint32_t ref);
int volume_occluded(const volume_instance *vi, const rtrt_volume_style *st, const volume_cellmask *cm, const ray *r);
/* MIP by the macrocell walk alone, without the first pass's bound (the
 * reference that tests hold volume_intersect's MIP to, bit for bit). */
int volume_mip_reference(const volume_instance *vi, const rtrt_volume_style *st, ray *r, hit *h);
/* Whether this build has the volume kernels' AVX2 forms (isosurface walk,
 * sampled MIP, DVR march) and the CPU runs them; asked once, then cached. */
int volume_avx2(void);
/* Whether this build has the DVR march's AVX-512 form (volume_dvr16.c) and
 * the CPU runs it (AVX-512 F and DQ); asked once, then cached. */
int volume_avx512(void);
/* on = 0: the sampled MIP takes its scalar lanes, not the 8-wide AVX2 ones
 * (tests compare the two); returns whether this build and CPU have them. */
int volume_mip_set_simd(int on);
void volume_surface(const volume_instance *vi, const rtrt_volume_style *st, const hit *h, surface *sf);

#endif
