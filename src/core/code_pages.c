/* code_pages.c — this library's code mapped into the process ahead of use.
 *
 * On this project's VMs (a PVM guest: the hypervisor keeps its own page
 * tables for each process and fills them on first touch) the first touch
 * of each 4 KiB page of the library's code by a process costs ~2.3 us, and
 * each 16th of them a guest page fault as well (the file's pages come in
 * 16 at a time), even though the file is in the page cache. A one-shot
 * render first runs the tile kernel, the traversal and the shading inside
 * its only frame: both workers stalled on the same pages there, the first
 * ~250 us of the frame at half speed. The workers are idle for the whole
 * set-up before it (parsing, loading, building run on the master), so each
 * reads its share of the code's pages as it starts: the frame (and the
 * master's own set-up code, where it runs after) finds them mapped. The
 * pages are the file's own, shared with every process: nothing is copied
 * or allocated; ~130 pages for librtrt, ~0.3 ms of one idle core. */
#include "code_pages.h"

#include <link.h>
#include <stdint.h>

typedef struct find {
    uintptr_t self;
    int part, parts, pages;
} find;

#if defined(__has_feature)
#if __has_feature(address_sanitizer)
#define NO_ASAN __attribute__((no_sanitize("address")))
#endif
#endif
#if !defined(NO_ASAN) && defined(__SANITIZE_ADDRESS__)
#define NO_ASAN __attribute__((no_sanitize("address")))
#endif
#ifndef NO_ASAN
#define NO_ASAN
#endif

/* Share `part` of `parts` of the pages of [a, e): a run of them of its
 * own (the kernel maps a file's pages 16 at a time around a fault: two
 * workers on alternate pages would wait on each other's faults). The code
 * is not the sanitizers' memory to check: a read of it is fine. */
NO_ASAN static int touch_range(uintptr_t a, uintptr_t e, int part, int parts)
{
    uintptr_t first = a >> 12, pages = ((e + 4095) >> 12) - first;
    uintptr_t from = first + pages * (uintptr_t)part / (uintptr_t)parts;
    uintptr_t to = first + pages * (uintptr_t)(part + 1) / (uintptr_t)parts;
    unsigned sum = 0;
    for (uintptr_t p = from; p < to; p++) sum += *(volatile const unsigned char *)(p << 12 > a ? p << 12 : a);
    (void)sum;
    return (int)(to - from);
}

static int object_of(struct dl_phdr_info *info, size_t size, void *data)
{
    (void)size;
    find *f = data;
    int mine = 0;
    for (int i = 0; i < info->dlpi_phnum && !mine; i++) {
        const ElfW(Phdr) *ph = &info->dlpi_phdr[i];
        uintptr_t a = info->dlpi_addr + ph->p_vaddr;
        mine = ph->p_type == PT_LOAD && f->self >= a && f->self < a + ph->p_memsz;
    }
    if (!mine) return 0;
    /* the read-only segments (code, constants); the writable ones are
     * private pages that a read would only map as the shared zero page */
    for (int i = 0; i < info->dlpi_phnum; i++) {
        const ElfW(Phdr) *ph = &info->dlpi_phdr[i];
        if (ph->p_type != PT_LOAD || (ph->p_flags & PF_W)) continue;
        uintptr_t a = info->dlpi_addr + ph->p_vaddr;
        f->pages += touch_range(a, a + ph->p_memsz, f->part, f->parts);
    }
    return 1;
}

int code_pages_touch(int part, int parts)
{
    if (parts < 1 || part < 0 || part >= parts) return 0;
    find f = {(uintptr_t)&code_pages_touch, part, parts, 0};
    dl_iterate_phdr(object_of, &f);
    return f.pages;
}
