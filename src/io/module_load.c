/* module_load.c — finding and loading the library's modules (see
 * module_load.h). The directory comes from dladdr on this very function, so
 * an installed tree can move as a whole and a build tree works uninstalled. */
#include <dlfcn.h>
#include <stdio.h>
#include <string.h>

#include "module_load.h"

#ifndef RTRT_BUILD_MODULE_DIR
#define RTRT_BUILD_MODULE_DIR "."
#endif

void *io_module_open(const char *name, char *why, size_t cap)
{
    char dir[4096] = ".", path[4200];
    Dl_info info;
    if (dladdr((void *)io_module_open, &info) && info.dli_fname && strrchr(info.dli_fname, '/')) {
        const char *f = info.dli_fname;
        snprintf(dir, sizeof dir, "%.*s", (int)(strrchr(f, '/') - f), f);
    }
    const char *tries[3][2] = {{dir, ""}, {dir, "/rtrt"}, {RTRT_BUILD_MODULE_DIR, ""}};
    why[0] = '\0';
    for (int i = 0; i < 3; i++) {
        snprintf(path, sizeof path, "%s%s/%s", tries[i][0], tries[i][1], name);
        /* RTLD_LOCAL: the module's libraries never interpose on the process's */
        void *h = dlopen(path, RTLD_NOW | RTLD_LOCAL);
        if (h) return h;
        const char *e = dlerror();
        /* the first place's reason (beside the library), unless a later
         * place has the module and it cannot load: that one says why */
        if (e && (!why[0] || (strstr(why, "No such file") && !strstr(e, "No such file") && !strstr(e, "Not a directory"))))
            snprintf(why, cap, "%s", e);
    }
    return NULL;
}
