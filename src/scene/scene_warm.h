/* scene_warm.h — a committed scene's traversal data read into the calling
 * core's caches (scene_warm.c). */
#ifndef RTRT_SCENE_WARM_H
#define RTRT_SCENE_WARM_H

#include <stddef.h>

#include "scene.h"

/* Reads one byte a cache line of the arrays a frame's rays traverse, tree
 * first, at most max_bytes in all; returns the bytes covered. Reads only:
 * safe beside other readers. */
size_t scene_warm(const rtrt_scene *s, size_t max_bytes);

#endif
