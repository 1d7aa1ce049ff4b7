/* memory.c — aligned, overflow-checked allocation. */
#include "memory.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

size_t mem_mul(size_t count, size_t size)
{
    if (size != 0 && count > SIZE_MAX / size) return SIZE_MAX;
    return count * size;
}

void *mem_alloc_aligned(size_t count, size_t size, size_t align)
{
    size_t bytes = mem_mul(count, size);
    if (bytes == SIZE_MAX) return NULL;
    if (bytes == 0) bytes = align;
    /* aligned_alloc wants a size that is a multiple of the alignment */
    size_t rounded = (bytes + align - 1) & ~(align - 1);
    if (rounded < bytes) return NULL;
    void *p = aligned_alloc(align, rounded);
    if (p) memset(p, 0, rounded);
    return p;
}

void mem_free_aligned(void *p) { free(p); }
