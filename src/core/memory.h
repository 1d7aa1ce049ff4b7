/* memory.h — rtrt's own allocations: aligned buffers for cache-line-clean
 * data, overflow-checked sizes, and one place where a test can make the
 * N-th allocation fail (every error path of loading and rendering is then
 * walked under AddressSanitizer). */
#ifndef RTRT_MEMORY_H
#define RTRT_MEMORY_H

#include <stddef.h>

#define RTRT_CACHE_LINE 64

/* malloc, calloc, realloc and free with the failure hook; the library's
 * own code calls these, never the libc ones directly. */
void *mem_malloc(size_t size);
void *mem_calloc(size_t count, size_t size);
void *mem_realloc(void *p, size_t size);
char *mem_strdup(const char *s);
void mem_free(void *p);

/* Zeroed memory aligned to align (a power of two); NULL on failure or overflow.
 * Large blocks are zeroed lazily (fresh pages), so allocating costs no memset.
 * Free only with mem_free_aligned. */
void *mem_alloc_aligned(size_t count, size_t size, size_t align);
void mem_free_aligned(void *p);
/* Zeroed, page-aligned memory for big buffers (voxels): the kernel's zero
 * pages, touched lazily, instead of a memset of gigabytes before the first
 * byte is stored. Freed with the same size. */
void *mem_alloc_pages(size_t bytes);
void mem_free_pages(void *p, size_t bytes);
/* count*size without overflow, or SIZE_MAX. */
size_t mem_mul(size_t count, size_t size);

/* Test hook: n > 0: the n-th allocation from now (1 = the next) and every
 * one after it fail; n < 0: allocations are only counted; 0: off (the
 * default). Counts from all threads. */
void mem_debug_fail_from(long n);
/* Allocations made since the last mem_debug_fail_from call (with the hook on). */
long mem_debug_count(void);

#endif
