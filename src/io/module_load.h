/* module_load.h — the library's optional parts that are loaded when a file
 * first needs them (module_load.c), so a process that never reads such a
 * file never pays for their libraries' start-up. */
#ifndef RTRT_MODULE_LOAD_H
#define RTRT_MODULE_LOAD_H

#include <stddef.h>

#include "../core/lazy_lib.h" /* the libraries the readers open by SONAME */

/* The module NAME ("rtrt_dicom.so") beside the code that calls this (the
 * directory of librtrt.so, or of a program linking the static core), in
 * its rtrt/ subdirectory (the install's LIBDIR/rtrt/), or in the build tree
 * it was built in. A handle for dlsym, kept for the life of the process;
 * NULL with why (dlerror's words) when none loads. */
void *io_module_open(const char *name, char *why, size_t cap);

#endif
