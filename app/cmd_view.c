/* cmd_view.c — `rtrt view` loads the viewer module (rtrt_view.so, linked
 * against SDL2) beside the executable or from the install's library
 * folder, so rtrt itself never needs SDL. */
#include <dlfcn.h>
#include <limits.h>
#include <string.h>
#include <unistd.h>

#include "cli.h"

#ifndef RTRT_VIEW_MODULE_DIR
#define RTRT_VIEW_MODULE_DIR "../lib/rtrt" /* the install's, relative to bin/ (CMakeLists.txt sets it) */
#endif

int cmd_view(int argc, char **argv)
{
    char path[PATH_MAX];
    ssize_t n = readlink("/proc/self/exe", path, sizeof path - 64 - sizeof RTRT_VIEW_MODULE_DIR);
    if (n <= 0) {
        fprintf(stderr, "rtrt view: cannot locate the rtrt executable\n");
        return EXIT_RUNTIME;
    }
    path[n] = '\0';
    char *slash = strrchr(path, '/');
    char *dir_end = slash ? slash + 1 : path;
    /* beside the executable (the build tree), else where the install puts
     * it: PREFIX/bin/rtrt loads PREFIX/LIBDIR/rtrt/rtrt_view.so, so an
     * installed tree can move as a whole */
    strcpy(dir_end, "rtrt_view.so");
    if (access(path, F_OK) != 0) strcpy(dir_end, RTRT_VIEW_MODULE_DIR "/rtrt_view.so");
    void *mod = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!mod) {
        const char *why = dlerror();
        fprintf(stderr, "rtrt view: the viewer is unavailable (it needs SDL2: apt-get install libsdl2-2.0-0 "
                        "libsdl2-ttf-2.0-0): %s\n", why ? why : path);
        return EXIT_RUNTIME;
    }
    int (*view_main)(int, char **) = (int (*)(int, char **))dlsym(mod, "rtrt_view_main");
    if (!view_main) {
        fprintf(stderr, "rtrt view: %s has no rtrt_view_main\n", path);
        dlclose(mod);
        return EXIT_RUNTIME;
    }
    int rc = view_main(argc, argv);
    dlclose(mod);
    return rc;
}
