/* volume.h — the rtrt_volume internals: voxels in 4x4x4 bricks addressed by
 * per-axis offset tables, a two-level min/max macrocell hierarchy, and the
 * entry points the scene calls for rays that reach a volume's box. */
#ifndef RTRT_VOLUME_H
#define RTRT_VOLUME_H

#include <stddef.h>
#include <stdint.h>

#include "../scene/scene.h"

#define BRICK 4          /* voxels per brick edge: 64 u8 = one cache line */
#define MACRO_LEVELS 2
#define MACRO_RATIO 8    /* level 0 blocks are 8^3 cells; each level above groups 4^3 */
#define MACRO_RATIO_UP 4

typedef struct macro_level {
    int cells_per_block;  /* edge of one block, in cells */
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
    macro_level macro[MACRO_LEVELS];
};

size_t volume_type_size(rtrt_voxel_type t);
const char *volume_type_name(rtrt_voxel_type t);
int volume_parse_type(const char *name, rtrt_voxel_type *t);

/* Allocates storage and offset tables for desc (no voxels yet). */
rtrt_status volume_alloc(rtrt_context *ctx, const rtrt_volume_desc *desc, rtrt_volume **out);
/* Stores z-slice z from src (desc type, x fastest; byte-swapped when swap). */
void volume_store_slice(rtrt_volume *v, int z, const void *src, int swap);
/* Slices [0, nz) from one contiguous block, in parallel on the context's workers. */
rtrt_status volume_store_all(rtrt_context *ctx, rtrt_volume *v, const void *src, int swap);
/* Value range and macrocells; call once after the voxels are stored. */
rtrt_status volume_finish(rtrt_context *ctx, rtrt_volume *v);

/* Value of voxel (x, y, z). */
float volume_voxel(const rtrt_volume *v, int x, int y, int z);
/* The 8 corners of cell (x, y, z), bit 0 = +x, bit 1 = +y, bit 2 = +z. */
void volume_cell_corners(const rtrt_volume *v, int x, int y, int z, float c[8]);

aabb volume_world_box(const rtrt_volume *v, vec3 origin);

/* Scene hooks (volume_trace.c). */
int volume_intersect(const volume_instance *vi, const rtrt_volume_style *st, ray *r, hit *h, uint32_t ref);
int volume_occluded(const volume_instance *vi, const rtrt_volume_style *st, const ray *r);
void volume_surface(const volume_instance *vi, const rtrt_volume_style *st, const hit *h, surface *sf);

#endif
