/* parallel_for.h — run fn(arg, i) for i in [0, count) on the pool's workers,
 * items claimed one at a time from the same atomic job queue the frames use.
 * Used by the build steps (BVH subtrees, volume bricks, macrocells). */
#ifndef RTRT_PARALLEL_FOR_H
#define RTRT_PARALLEL_FOR_H

#include <stdint.h>

struct pool;

typedef void (*parallel_item_fn)(void *arg, uint32_t index, int worker);

/* pool may be NULL (runs serially). Returns 0, or -1 if out of memory. */
int parallel_for(struct pool *p, uint32_t count, parallel_item_fn fn, void *arg);

#endif
