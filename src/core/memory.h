/* memory.h — aligned allocation for cache-line-clean buffers. */
#ifndef RTRT_MEMORY_H
#define RTRT_MEMORY_H

#include <stddef.h>

#define RTRT_CACHE_LINE 64

/* Zeroed memory aligned to align (a power of two); NULL on failure or overflow. */
void *mem_alloc_aligned(size_t count, size_t size, size_t align);
void mem_free_aligned(void *p);
/* count*size without overflow, or SIZE_MAX. */
size_t mem_mul(size_t count, size_t size);

#endif
