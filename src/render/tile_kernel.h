/* tile_kernel.h — the one place pixels are made: a pixel, or a whole 32x4
 * tile of a frame_state rendered into a target the driver hands over. The
 * kernel knows no queue, pool, barrier or renderer; the drivers (framed
 * loop, frameless, and later MPI ranks or a packet kernel) decide which
 * tiles and where they land. */
#ifndef RTRT_TILE_KERNEL_H
#define RTRT_TILE_KERNEL_H

#include "frame_state.h"
#include "framebuffer.h"

/* Tile-major buffers of one image (see framebuffer.h): the kernel writes
 * tile t's pixels at [t * TILE_PIXELS, (t + 1) * TILE_PIXELS). */
typedef struct tile_target {
    int width, height, tiles_x;
    uint8_t *rgba;  /* sRGB of the running mean: 4 bytes a pixel */
    float *accum;   /* running sum of samples: 4 floats a pixel */
    float *depth;   /* AOVs: written when the frame asks and sample 0 is in it */
    float *normal;
} tile_target;

/* The target that covers a framebuffer, with its RGBA8 in rgba. */
tile_target tile_target_of(const framebuffer *fb, uint8_t *rgba);

/* One pixel's linear colour for sample index `sample` (pixel centre for
 * sample 0, jittered after): depends on pixel and sample only, so any
 * thread, schedule or driver gives the same image. */
vec3 tile_kernel_pixel(const frame_state *fs, trace_ctx *tc, int x, int y, uint32_t sample, shade_aov *aov);

/* Renders tile `tile`: samples sample_base .. sample_base + spp - 1 of each
 * pixel, added to (or, at sample_base 0, replacing) the accumulation, and
 * the mean written as sRGB. */
void tile_kernel_render(const frame_state *fs, trace_ctx *tc, const tile_target *t, uint32_t tile);

/* Whether a frame may give pixels no primary ray of which can hit the miss
 * colour without a ray: a pinhole camera, and a miss that is one colour
 * whatever the ray (no environment map) with nothing outside the tree (no
 * unbounded shapes). */
int tile_misses_skippable(const frame_state *fs, const rtrt_scene *s);

#endif
