/* lazy_lib.h — shared libraries that are not linked but opened by their
 * SONAME the first time a file needs them (lazy_lib.c): the file readers'
 * (src/io) and the texture reader's (src/scene), below both. */
#ifndef RTRT_LAZY_LIB_H
#define RTRT_LAZY_LIB_H

#include <stddef.h>

/* A shared library that is not linked but opened, by its SONAME, the first
 * time a file needs it (teem, libnifti2, OpenEXRCore, libpng, stb_image: mapping and relocating
 * each cost every process start ~1-3 ms of CPU, and most runs use none of
 * them). `slots` is a struct of pointers, one a name, each typed from the
 * library's own declaration (LAZY_LIB_SLOT); a variable's slot holds its
 * address. Zero-initialise all but the first three fields. */
typedef struct lazy_lib {
    const char *soname;
    const char *const *names; /* `count` of them, in the order of the slots */
    void *slots;
    size_t count;
    int state; /* 0 not tried, 1 every slot set, -1 failed (why says why) */
    char why[256];
} lazy_lib;

#define LAZY_LIB_SLOT(name) __typeof__(&name) name;
#define LAZY_LIB_NAME(name) #name,
/* lazy_lib for the X-macro LIST of a library's names into the struct SLOTS */
#define LAZY_LIB(soname, names, slots) {(soname), (names), &(slots), sizeof(slots) / sizeof(void *), 0, {0}}

/* Opens the library and fills its slots once (thread-safe); 1 when every
 * name was found, else 0 with lib->why (dlerror's words, or the name missing). */
int lazy_lib_ready(lazy_lib *lib);

#endif
