/* tile_cull.h — a frame's pixels that no primary ray of which can hit a
 * scene of isosurface volumes, found once a frame from the macrocells. */
#ifndef RTRT_TILE_CULL_H
#define RTRT_TILE_CULL_H

#include "../scene/scene.h"
#include "frame_state.h"

/* A tile's pixels in blocks of TILE_CULL_BW x TILE_H: the unit of the
 * primary rays' starts (frame_state.cull.start); the cull itself is per pixel. */
#define TILE_CULL_BW 4
#define TILE_CULL_BLOCKS (TILE_W / TILE_CULL_BW)

/* Fills fs->cull.bits for this frame of s (fs built, its camera and styles
 * final): a pixel's bit set where a primary ray of it may hit, clear where
 * none can (the walk would find no hit: volume_live_blocks), and
 * fs->cull.start; sets
 * fs->cull.on. Leaves cull.on 0 (no culling, every pixel traced) where it
 * cannot tell: other primitives, another volume mode, an environment map,
 * an orthographic camera, a surface block at or behind the eye, no memory. */
struct pool;
/* pool: the workers to build it with, free for the whole call (the
 * framed driver's, when no frame is in flight), or NULL (this thread). */
void tile_cull_build(frame_state *fs, const rtrt_scene *s, struct pool *pool);
/* Tests: off, tile_cull_build culls nothing (every pixel traced). */
void tile_cull_set(int on);
/* Whether pixel (x, y) of tile `tile` (x < TILE_W, y < TILE_H) may hit. */
static inline int tile_cull_live(const frame_state *fs, uint32_t tile, int x, int y)
{
    return (int)((fs->cull.bits[2 * (size_t)tile + (size_t)(y >> 1)] >> (32 * (y & 1) + x)) & 1u);
}

#endif
