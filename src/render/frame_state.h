/* frame_state.h — everything the workers read while rendering one frame,
 * built once when the frame is submitted: the camera basis, the shading
 * settings, a copy of every volume's style, the image size and the sample
 * numbering. A snapshot: what a user changes on the scene mid-frame is
 * seen by the next frame, never by half of this one. Every driver (the
 * framed loop, frameless rendering, and future ones: MPI ranks, packets)
 * builds one of these and hands it to the tile kernel. */
#ifndef RTRT_FRAME_STATE_H
#define RTRT_FRAME_STATE_H

#include "camera.h"
#include "shade.h"

/* tile_cull_build's map (tile_cull.h) and what it keeps to build the next. */
typedef struct frame_cull {
    /* per tile two words, bit 32 (y & 1) + x of word y >> 1: a primary ray
     * of the tile's pixel (x, y) may hit; valid while on. Anything that
     * changes the camera or the styles clears on */
    uint64_t *bits;
    /* and per cull block (tile * TILE_CULL_BLOCKS + block), a ray
     * parameter below which none of the block's primary rays can be in a
     * live macrocell: their walks start there (same hits, fewer empty
     * blocks stepped through) */
    float *start;
    size_t cap; /* tiles bits and start have room for */
    int on;
    /* what the map was last built for (camera, image, volumes' placements
     * and styles but their isovalues), key_len bytes of it; 0: nothing;
     * twice the room, the second half for the next frame's */
    unsigned char *key;
    size_t key_len, key_cap;
    /* the isovalues' intervals the map holds (per volume and isovalue lo,
     * hi and the last isovalue, true units; then per volume how far they
     * reach round the isovalues), and whether they are wider than the
     * isovalues; iso_cap in floats */
    float *iso;
    size_t iso_cap;
    int wide;
    /* the maps of the workers after the first while they build it
     * together, merged into bits and start */
    unsigned char *scratch;
    size_t scratch_cap;
} frame_cull;

typedef struct frame_state {
    int width, height;
    camera_basis cam;
    shade_settings shade;
    rtrt_volume_style *styles; /* volume_count entries, owned */
    uint32_t volume_count;
    int spp;                   /* samples this frame adds to each pixel */
    uint32_t sample_base;      /* samples accumulated before this frame (progressive) */
    int aovs;                  /* RTRT_AOV_* bits */
    rtrt_shade_mode shade_mode; /* full shading, or eyelight (primary rays only) */
    /* tile_cull_build's answer for this camera and these styles (owned;
     * dst's own in frame_state_copy, not filled there) */
    frame_cull cull;
    /* per volume, the isosurface cell masks of this state's frames
     * (volume_cellmask.h; NULL until prepared, and in copies): owned */
    volume_cellmask **cellmasks;
} frame_state;

/* Makes fs->cellmasks describe fs's styles of the scene's volumes; only
 * while no worker renders with fs. */
void frame_state_prepare_cellmasks(frame_state *fs, const rtrt_scene *scene);
/* Room for the styles of a scene with volume_count volumes; 0 or -1 (no memory). */
int frame_state_init(frame_state *fs, uint32_t volume_count);
void frame_state_free(frame_state *fs);

/* Fills fs for one frame of `scene` at width x height from desc, its zero
 * fields replaced by the defaults (RTRT_DEFAULT_*): validates the camera,
 * spp and AOV bits (an error on ctx names what is wrong) and copies the
 * scene's background and volume styles. sample_base is set to 0. */
rtrt_status frame_state_build(frame_state *fs, rtrt_context *ctx, const rtrt_scene *scene, const rtrt_frame_desc *desc,
                              int width, int height);
/* Replaces the camera only (frameless updates); -1 if it is degenerate. */
int frame_state_set_camera(frame_state *fs, const rtrt_camera *camera);
/* Re-reads the scene's background and volume styles. */
void frame_state_snapshot_scene(frame_state *fs, const rtrt_scene *scene);
/* Copies src into dst (dst initialised for the same volume count). */
void frame_state_copy(frame_state *dst, const frame_state *src);

#endif
