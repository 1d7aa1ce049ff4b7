/* memory.c — aligned, overflow-checked allocation with a failure hook. */
#include "memory.h"

#include <stdatomic.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>

/* Off (the default), the hook costs one relaxed load per allocation; on,
 * a shared counter as well (tests only). */
static atomic_long fail_from; /* 0: off; < 0: count, never fail; n > 0: fail from the n-th */
static atomic_long made;

static int injected_failure(void)
{
    long f = atomic_load_explicit(&fail_from, memory_order_relaxed);
    if (f == 0) return 0;
    long n = atomic_fetch_add_explicit(&made, 1, memory_order_relaxed) + 1;
    return f > 0 && n >= f;
}

void mem_debug_fail_from(long n)
{
    atomic_store(&made, 0);
    atomic_store(&fail_from, n);
}

long mem_debug_count(void) { return atomic_load(&made); }

void *mem_malloc(size_t size) { return injected_failure() ? NULL : malloc(size); }

void *mem_calloc(size_t count, size_t size) { return injected_failure() ? NULL : calloc(count, size); }

void *mem_realloc(void *p, size_t size) { return injected_failure() ? NULL : realloc(p, size); }

char *mem_strdup(const char *s)
{
    size_t n = strlen(s) + 1;
    char *d = mem_malloc(n);
    return d ? memcpy(d, s, n) : NULL;
}

void mem_free(void *p) { free(p); }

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
    if (injected_failure()) return NULL;
    void *p = aligned_alloc(align, rounded);
    if (p) memset(p, 0, rounded);
    return p;
}

void mem_free_aligned(void *p) { free(p); }

void *mem_alloc_pages(size_t bytes)
{
    if (bytes == 0 || bytes == SIZE_MAX || injected_failure()) return NULL;
    void *p = mmap(NULL, bytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    return p == MAP_FAILED ? NULL : p;
}

void mem_free_pages(void *p, size_t bytes)
{
    if (p) munmap(p, bytes);
}
