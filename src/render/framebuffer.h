/* framebuffer.h — tile-major image storage. Each 32x4 tile's pixels are
 * contiguous (RGBA8: 512 bytes, 128-byte aligned), so two threads never
 * write the same cache line; converted to row-major only for output. */
#ifndef RTRT_FRAMEBUFFER_H
#define RTRT_FRAMEBUFFER_H

#include <stdint.h>

#define TILE_W 32
#define TILE_H 4
#define TILE_PIXELS (TILE_W * TILE_H)

typedef struct framebuffer {
    int width, height;
    int tiles_x, tiles_y;
    uint32_t tile_count;
    /* no RGBA8 here: each of the renderer's two frame slots has its own */
    float *accum;   /* 4 floats a pixel: running sum of samples (progressive) */
    float *depth;   /* AOVs, allocated on first use */
    float *normal;
} framebuffer;

int fb_init(framebuffer *fb, int width, int height);
void fb_free(framebuffer *fb);
int fb_ensure_aovs(framebuffer *fb);

/* Index of pixel (x, y) in tile-major order. */
static inline uint32_t fb_index(const framebuffer *fb, int x, int y)
{
    uint32_t tile = (uint32_t)(y / TILE_H) * (uint32_t)fb->tiles_x + (uint32_t)(x / TILE_W);
    return tile * TILE_PIXELS + (uint32_t)(y % TILE_H) * TILE_W + (uint32_t)(x % TILE_W);
}

/* Row-major copies for output and display. */
void fb_read_rgba(const framebuffer *fb, const uint8_t *tiled_rgba, uint8_t *out);
void fb_read_float(const framebuffer *fb, const float *tiled, int channels, float *out);

#endif
