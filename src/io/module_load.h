/* module_load.h — the library's optional parts that are loaded when a file
 * first needs them (module_load.c), so a process that never reads such a
 * file never pays for their libraries' start-up. */
#ifndef RTRT_MODULE_LOAD_H
#define RTRT_MODULE_LOAD_H

#include <stddef.h>

/* The module NAME ("rtrt_dicom.so") beside the code that calls this (the
 * directory of librtrt.so, or of a program linking the static core), in
 * its rtrt/ subdirectory (the install's LIBDIR/rtrt/), or in the build tree
 * it was built in. A handle for dlsym, kept for the life of the process;
 * NULL with why (dlerror's words) when none loads. */
void *io_module_open(const char *name, char *why, size_t cap);

/* A shared library that is not linked but opened, by its SONAME, the first
 * time a file needs it (teem, libnifti2, OpenEXRCore: mapping and relocating
 * each cost every process start ~1-3 ms of CPU, and most runs use none of
 * them). `slots` is a struct of pointers, one a name, each typed from the
 * library's own declaration (IO_LIB_SLOT); a variable's slot holds its
 * address. Zero-initialise all but the first three fields. */
typedef struct io_library {
    const char *soname;
    const char *const *names; /* `count` of them, in the order of the slots */
    void *slots;
    size_t count;
    int state; /* 0 not tried, 1 every slot set, -1 failed (why says why) */
    char why[256];
} io_library;

#define IO_LIB_SLOT(name) __typeof__(&name) name;
#define IO_LIB_NAME(name) #name,
/* io_library for the X-macro LIST of a library's names into the struct SLOTS */
#define IO_LIBRARY(soname, names, slots) {(soname), (names), &(slots), sizeof(slots) / sizeof(void *), 0, {0}}

/* Opens the library and fills its slots once (thread-safe); 1 when every
 * name was found, else 0 with lib->why (dlerror's words, or the name missing). */
int io_library_ready(io_library *lib);

#endif
