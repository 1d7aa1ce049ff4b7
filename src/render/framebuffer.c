/* framebuffer.c — allocation and the tile-major to row-major conversion. */
#include "framebuffer.h"

#include <string.h>

#include "../core/memory.h"

int fb_init(framebuffer *fb, int width, int height)
{
    memset(fb, 0, sizeof *fb);
    fb->width = width;
    fb->height = height;
    fb->tiles_x = (width + TILE_W - 1) / TILE_W;
    fb->tiles_y = (height + TILE_H - 1) / TILE_H;
    fb->tile_count = (uint32_t)fb->tiles_x * (uint32_t)fb->tiles_y;
    size_t px = (size_t)fb->tile_count * TILE_PIXELS;
    fb->accum = mem_alloc_aligned(px, 4 * sizeof(float), 128);
    if (!fb->accum) {
        fb_free(fb);
        return -1;
    }
    return 0;
}

int fb_ensure_aovs(framebuffer *fb)
{
    if (fb->depth) return 0;
    size_t px = (size_t)fb->tile_count * TILE_PIXELS;
    fb->depth = mem_alloc_aligned(px, sizeof(float), 128);
    fb->normal = mem_alloc_aligned(px, 3 * sizeof(float), 128);
    return fb->depth && fb->normal ? 0 : -1;
}

void fb_free(framebuffer *fb)
{
    mem_free_aligned(fb->accum);
    mem_free_aligned(fb->depth);
    mem_free_aligned(fb->normal);
    memset(fb, 0, sizeof *fb);
}

void fb_read_rgba(const framebuffer *fb, const uint8_t *tiled, uint8_t *out)
{
    for (int y = 0; y < fb->height; y++)
        for (int tx = 0; tx < fb->tiles_x; tx++) {
            int x0 = tx * TILE_W, n = fb->width - x0 < TILE_W ? fb->width - x0 : TILE_W;
            memcpy(out + 4 * ((size_t)y * fb->width + x0), tiled + 4 * (size_t)fb_index(fb, x0, y), 4 * (size_t)n);
        }
}

void fb_read_float(const framebuffer *fb, const float *tiled, int channels, float *out)
{
    for (int y = 0; y < fb->height; y++)
        for (int tx = 0; tx < fb->tiles_x; tx++) {
            int x0 = tx * TILE_W, n = fb->width - x0 < TILE_W ? fb->width - x0 : TILE_W;
            memcpy(out + (size_t)channels * ((size_t)y * fb->width + x0),
                   tiled + (size_t)channels * fb_index(fb, x0, y), sizeof(float) * (size_t)channels * (size_t)n);
        }
}
