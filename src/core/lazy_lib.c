/* lazy_lib.c — shared libraries opened by SONAME on first use (see lazy_lib.h). */
#include <dlfcn.h>
#include <pthread.h>
#include <stdio.h>

#include "lazy_lib.h"

static pthread_mutex_t lib_lock = PTHREAD_MUTEX_INITIALIZER;

static int library_open(lazy_lib *lib)
{
    void *h = dlopen(lib->soname, RTLD_NOW | RTLD_LOCAL);
    if (!h) {
        const char *e = dlerror();
        snprintf(lib->why, sizeof lib->why, "%s", e ? e : lib->soname);
        return -1;
    }
    void **slot = lib->slots; /* a struct of object and function pointers, all of void *'s size (POSIX dlsym) */
    for (size_t i = 0; i < lib->count; i++)
        if (!(slot[i] = dlsym(h, lib->names[i]))) {
            snprintf(lib->why, sizeof lib->why, "%s has no %s", lib->soname, lib->names[i]);
            return -1;
        }
    return 1;
}

int lazy_lib_ready(lazy_lib *lib)
{
    int s = __atomic_load_n(&lib->state, __ATOMIC_ACQUIRE);
    if (!s) {
        pthread_mutex_lock(&lib_lock);
        if (!(s = lib->state)) __atomic_store_n(&lib->state, s = library_open(lib), __ATOMIC_RELEASE);
        pthread_mutex_unlock(&lib_lock);
    }
    return s > 0;
}
