/* memory.c — aligned, overflow-checked allocation with a failure hook. */
#include "memory.h"

#include <stdatomic.h>
#include <stdint.h>
#include <malloc.h>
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

/* Big buffers (a million-triangle mesh's arrays, its BVH) are asked to be
 * backed by 2 MiB pages. Linux here gives transparent huge pages only to
 * memory that asks for them (madvise mode), and with 4 KiB pages loading
 * and building a 1M-triangle mesh spent a fifth of its time in the kernel's
 * page-fault path: one fault per 4 KiB first touched. The advice covers the
 * whole 2 MiB pages inside the block; the pages around them stay as they
 * are. Only blocks glibc serves from fresh mappings are this large, so no
 * other allocation shares the advised pages. */
#define HUGE_PAGE ((uintptr_t)2 << 20)
#define HUGE_ADVISE_MIN (4 * ((size_t)1 << 20))

static void *advise_huge(void *p, size_t size)
{
#ifdef MADV_HUGEPAGE
    if (p && size >= HUGE_ADVISE_MIN) {
        uintptr_t a = ((uintptr_t)p + HUGE_PAGE - 1) & ~(HUGE_PAGE - 1);
        uintptr_t e = ((uintptr_t)p + size) & ~(HUGE_PAGE - 1);
        if (e > a) (void)madvise((void *)a, e - a, MADV_HUGEPAGE); /* advice: refused is fine */
    }
#endif
    return p;
}

/* A big block starts on a 2 MiB boundary and fills whole 2 MiB pages:
 * malloc's own big blocks start 16 bytes into a mapping placed anywhere,
 * and the pages they share with nothing else (up to 2 MiB at each end)
 * were 4 KiB pages, a fault each: on the 1M knot a third of each 6 MB
 * vertex array and half the faults of the load. The rounding is address
 * space; a page only partly used is zeroed whole, at most one a block. */
static void *malloc_big(size_t size)
{
    if (size < HUGE_ADVISE_MIN || size > SIZE_MAX - HUGE_PAGE) return malloc(size);
    void *p = NULL;
    size_t whole = (size + HUGE_PAGE - 1) & ~(HUGE_PAGE - 1);
    return posix_memalign(&p, HUGE_PAGE, whole) ? NULL : advise_huge(p, whole);
}

void *mem_malloc(size_t size) { return injected_failure() ? NULL : malloc_big(size); }

void *mem_calloc(size_t count, size_t size)
{
    return injected_failure() ? NULL : advise_huge(calloc(count, size), mem_mul(count, size));
}

/* realloc copies a growing block into its new place before it returns,
 * so advice given afterwards would come too late for the copied part: a
 * block growing past the threshold moves into a fresh advised block here. */
void *mem_realloc(void *p, size_t size)
{
    if (injected_failure()) return NULL;
    if (!p) return malloc_big(size); /* a first allocation is one too */
    if (size < HUGE_ADVISE_MIN) return realloc(p, size);
    size_t old = malloc_usable_size(p);
    if (old >= size) return realloc(p, size);
    void *q = malloc_big(size);
    if (!q) return NULL;
    memcpy(q, p, old);
    free(p);
    return q;
}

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

/* Zeroed as before, but through calloc: a block this large comes from a
 * fresh mapping whose pages the kernel zeroes itself, and glibc knows it and
 * skips its own memset. The memset aligned_alloc + memset did was 13 % of a
 * 512x512 Tachyon-scene render's whole process, and its first touch of every
 * page another 15 % in the kernel's fault path. The pages of a large block
 * are then mapped in one call (MADV_POPULATE_WRITE, Linux 5.14; refused is
 * fine: they fault in on first use instead), as the renderer writes all of
 * its frame buffers in the first frame, where a fault per 4 KiB page on two
 * threads would cost the frame more than the one call costs here. calloc
 * has no alignment argument: the block is over-allocated by align bytes and
 * the pointer calloc gave is kept just below the aligned one, for
 * mem_free_aligned. */
#define POPULATE_MIN ((size_t)64 << 10)

static void populate(void *p, size_t size)
{
#ifdef MADV_POPULATE_WRITE
    if (size >= POPULATE_MIN) {
        uintptr_t a = ((uintptr_t)p + 4095) & ~(uintptr_t)4095, e = ((uintptr_t)p + size) & ~(uintptr_t)4095;
        if (e > a) (void)madvise((void *)a, e - a, MADV_POPULATE_WRITE);
    }
#else
    (void)p;
    (void)size;
#endif
}

/* Frame-sized blocks (the accumulation buffer, the RGBA8 targets, the AOVs)
 * are whole 2 MiB pages of their own: mapped directly, 2 MiB-aligned, advised
 * huge and populated. On this machine's VM the first touch of each 4 KiB
 * page by the process cost ~12 us even after MADV_POPULATE_WRITE had mapped
 * it (4 MiB: 10-15 ms, against 0.03 ms as two huge pages), and a render's
 * first frame paid it for the 4 MiB accumulation and the 1 MiB target: its
 * frame 14 ms against 5 ms warm. The rounding up is address space and one
 * zeroed page at most; refused advice or a failed map falls back to calloc. */
#define HUGE_BUF_MIN ((size_t)256 << 10)

/* The frame-sized blocks carry no header words: a 4 MiB accumulation
 * buffer with 128 bytes of them in front spilled into a third 2 MiB page,
 * zeroed whole for those bytes (and a header page of its own below the
 * block, 4 KiB pages in a region of their own, cost this VM more than the
 * zeroing). Their mappings are kept here instead, a slot a live block
 * (the key published last, with release order; 0: free); when every slot
 * is taken a block has its header words inside as before. */
#define HUGE_SLOTS 64
static _Atomic uintptr_t huge_key[HUGE_SLOTS];
static size_t huge_len[HUGE_SLOTS];

/* A free slot, taken (key 1 until huge_publish), or -1 when all are in use. */
static int huge_reserve(void)
{
    for (int i = 0; i < HUGE_SLOTS; i++) {
        uintptr_t none = 0;
        if (atomic_load_explicit(&huge_key[i], memory_order_relaxed) == 0 &&
            atomic_compare_exchange_strong_explicit(&huge_key[i], &none, (uintptr_t)1, memory_order_acquire,
                                                    memory_order_relaxed))
            return i;
    }
    return -1;
}

/* Slot i holds block p of len bytes from now (p NULL: the slot is free again). */
static void huge_publish(int i, void *p, size_t len)
{
    huge_len[i] = len;
    atomic_store_explicit(&huge_key[i], (uintptr_t)p, memory_order_release);
}

/* The mapping's length of a registered block p (its slot freed), or 0. */
static size_t huge_unregister(void *p)
{
    if (((uintptr_t)p & (HUGE_PAGE - 1)) != 0) return 0; /* registered blocks start on a 2 MiB boundary */
    for (int i = 0; i < HUGE_SLOTS; i++)
        if (atomic_load_explicit(&huge_key[i], memory_order_acquire) == (uintptr_t)p) {
            size_t len = huge_len[i];
            atomic_store_explicit(&huge_key[i], 0, memory_order_release);
            return len;
        }
    return 0;
}

/* A block of whole 2 MiB pages: mapped 2 MiB-aligned, advised huge and
 * populated. `head` bytes before the returned pointer are the block's
 * (0 for a registered block). */
static char *map_huge(size_t bytes, size_t head, size_t *mapped)
{
#ifdef MADV_HUGEPAGE
    if (bytes > SIZE_MAX - head - 2 * HUGE_PAGE) return NULL;
    size_t whole = (bytes + head + HUGE_PAGE - 1) & ~(HUGE_PAGE - 1), span = whole + HUGE_PAGE;
    char *m = mmap(NULL, span, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (m == MAP_FAILED) return NULL;
    uintptr_t a = ((uintptr_t)m + HUGE_PAGE - 1) & ~(HUGE_PAGE - 1);
    /* keep exactly [a, a + whole): the parts before and after go back */
    if (a > (uintptr_t)m) munmap(m, a - (uintptr_t)m);
    size_t tail = (uintptr_t)m + span - (a + whole);
    if (tail) munmap((void *)(a + whole), tail);
    (void)madvise((void *)a, whole, MADV_HUGEPAGE);
    populate((void *)a, whole);
    *mapped = whole;
    return (char *)a + head;
#else
    (void)bytes;
    (void)head;
    (void)mapped;
    return NULL;
#endif
}

/* Below p (unregistered blocks): the mapping's length (0: a calloc block)
 * and the pointer to free. */
void *mem_alloc_aligned(size_t count, size_t size, size_t align)
{
    size_t bytes = mem_mul(count, size);
    if (bytes == SIZE_MAX) return NULL;
    if (bytes == 0) bytes = align;
    if (align < sizeof(void *)) align = sizeof(void *);
    if (injected_failure()) return NULL;
    size_t mapped = 0;
    if (bytes >= HUGE_BUF_MIN && align <= 4096) {
        int slot = huge_reserve();
        size_t head = align > 64 ? align : 64; /* without a slot: the header words inside */
        char *p;
        if (slot >= 0) {
            p = map_huge(bytes, 0, &mapped);
            huge_publish(slot, p, mapped);
            if (p) return p;
        } else if ((p = map_huge(bytes, head, &mapped)) != NULL) {
            void *base = p - head;
            memcpy(p - sizeof(void *), &base, sizeof base);
            memcpy(p - 2 * sizeof(void *), &mapped, sizeof mapped);
            return p;
        }
        mapped = 0;
    }
    size_t total = bytes + align + 2 * sizeof(void *);
    if (total < bytes) return NULL;
    char *base = calloc(1, total);
    if (!base) return NULL;
    uintptr_t a = ((uintptr_t)base + 2 * sizeof(void *) + align - 1) & ~(uintptr_t)(align - 1);
    char *p = (char *)a;
    memcpy(p - sizeof(void *), &base, sizeof base);
    memcpy(p - 2 * sizeof(void *), &mapped, sizeof mapped);
    populate(advise_huge(p, bytes), bytes);
    return p;
}

void mem_free_aligned(void *p)
{
    if (!p) return;
    size_t len = huge_unregister(p);
    if (len) {
        munmap(p, len);
        return;
    }
    void *base;
    size_t mapped;
    memcpy(&base, (char *)p - sizeof(void *), sizeof base);
    memcpy(&mapped, (char *)p - 2 * sizeof(void *), sizeof mapped);
    if (mapped)
        munmap(base, mapped);
    else
        free(base);
}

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
