/* image_tmp.h — the temporary file + rename every image writer goes
 * through (image_write.c), shared with writers that open files themselves
 * (image_exr.c: OpenEXR writes the temporary by name). */
#ifndef RTRT_IMAGE_TMP_H
#define RTRT_IMAGE_TMP_H

#include <stddef.h>

#include "rtrt.h"

/* The temporary name beside path (path.tmp-PID) into buf. */
rtrt_status image_tmp_path(rtrt_context *ctx, const char *path, char *buf, size_t size);
/* ok: renames tmp onto path; else (or when the rename fails) removes tmp
 * and fails with "path: write failed" / the rename's error. */
rtrt_status image_tmp_commit(rtrt_context *ctx, const char *path, const char *tmp, int ok);

#endif
