/* tile_frustum.h — whether a tile's primary rays can reach no leaf of the
 * 8-wide tree, so the tile kernel fills it with the miss colour without a
 * ray (tile_frustum.c: each tree node's eight child boxes against the tile's
 * frustum four at a time in double precision, AVX2). */
#ifndef RTRT_TILE_FRUSTUM_H
#define RTRT_TILE_FRUSTUM_H

#include "../accel/bvh8.h"
#include "camera.h"

/* Whether every ray of the pinhole camera cb through the pixels [x0, x1) x
 * [y0, y1), any jitter, misses every leaf box of t: 1 only where that is
 * certain (0 when in doubt). Only where the scene traces packets (so on
 * CPUs with AVX2), for a pinhole camera (not cb->ortho). */
int tile_frustum_misses(const camera_basis *cb, const bvh8 *t, int x0, int y0, int x1, int y1);

#endif
