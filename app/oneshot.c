/* oneshot.c — the process of a one-shot command (`rtrt render`): its
 * malloc heap on 2 MiB pages from the start, and its end without the
 * teardown nobody waits for.
 *
 * On this project's VMs every fresh 4 KiB page costs ~12 us at its first
 * touch (a trap to the hypervisor; MADV_POPULATE_WRITE only halves it),
 * where a 2 MiB page costs one fault and ~0.15 ms of zeroing. A tetra
 * render touched ~190 fresh heap pages on the main thread (the OBJ
 * reader's growing arrays, the normals, the scene's copies): ~2.5 ms of a
 * 25 ms process. glibc's own answer, the glibc.malloc.hugetlb tunable, is
 * read from the environment before main, so it is done here by hand, once,
 * for glibc's main heap:
 *   - the heap's free top is moved up to the next 2 MiB boundary by one
 *     block (the spacer) that is never touched past its header, so the
 *     blocks malloc hands out next start on the boundary;
 *   - the same call grows the heap past it (M_TOP_PAD), and the whole 2 MiB
 *     pages above the boundary are advised huge before any byte of them is
 *     touched (a 2 MiB range with one 4 KiB page in it stays 4 KiB pages).
 * The spacer is address space only. Under the sanitizers (their own
 * allocators) and off glibc this is a no-op. */
#include "oneshot.h"

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#if defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || __has_feature(memory_sanitizer)
#define ONESHOT_SANITIZED 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define ONESHOT_SANITIZED 1
#endif

#if defined(__GLIBC__) && !defined(ONESHOT_SANITIZED)
#include <malloc.h>
#include <sys/mman.h>
#include <unistd.h>
#define ONESHOT_GLIBC 1
#endif

#define HUGE ((uintptr_t)2 << 20)
#define HEAD_ROOM ((uintptr_t)64 << 10) /* below the boundary: the spacer's header and the top's */

#ifdef ONESHOT_GLIBC
static void *spacer;

static void heap_on_huge_pages(size_t bytes)
{
#ifdef MADV_HUGEPAGE
    /* a block bigger than the free top comes from the top: its address
     * says where the top starts */
    void *probe = malloc(HEAD_ROOM);
    if (!probe) return;
    uintptr_t top = (uintptr_t)probe - 2 * sizeof(size_t);
    free(probe); /* back into the top */
    uintptr_t a = (top + HEAD_ROOM + HUGE - 1) & ~(HUGE - 1);
    size_t whole = (bytes + HUGE - 1) & ~(HUGE - 1);
    /* one extension: the spacer up to just below a, then whole + 2 MiB more
     * (the heap grows by as much each later time: a few big steps) */
    mallopt(M_TOP_PAD, (int)(whole + HUGE));
    spacer = malloc(a - top - 4 * sizeof(size_t) - 64);
    if (!spacer) return;
    uintptr_t end = (uintptr_t)sbrk(0) & ~(HUGE - 1);
    if (end > a) (void)madvise((void *)a, end - a, MADV_HUGEPAGE); /* advice: refused is fine */
#else
    (void)bytes;
#endif
}
#endif

void oneshot_begin(void)
{
#ifdef ONESHOT_GLIBC
    /* blocks under 4 MB come from the heap and freed memory stays there for
     * the next (glibc would map and unmap each block over 128 KB, and give
     * the heap's top back): the loader's temporary arrays then reuse pages
     * already touched */
    mallopt(M_MMAP_THRESHOLD, 4 << 20);
    mallopt(M_TRIM_THRESHOLD, 64 << 20);
    heap_on_huge_pages((size_t)2 << 20);
#endif
}

void oneshot_end(int rc)
{
#ifdef ONESHOT_SANITIZED
    /* the leak checker runs at exit: everything is freed first */
    (void)rc;
#else
    /* The work is done and its output renamed into place: what is left
     * (freeing the scene, the tree, the frame buffers, joining the workers,
     * each huge block unmapped on its own) the kernel does at once at exit
     * for the whole address space; ~1-1.5 ms of a 25 ms render. exit()
     * still flushes stdio and runs the atexit handlers; the library's
     * teardown is the same code the other commands and the tests run. */
#ifdef ONESHOT_GLIBC
    free(spacer);
#endif
    exit(rc);
#endif
}
