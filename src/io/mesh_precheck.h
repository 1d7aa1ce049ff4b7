/* mesh_precheck.h — a mesh file's header checked against its size before
 * assimp reads it (mesh_precheck.c). */
#ifndef RTRT_MESH_PRECHECK_H
#define RTRT_MESH_PRECHECK_H

#include "rtrt.h"

/* A regular file whose header's counts (OFF, PLY) fit its size. */
rtrt_status mesh_precheck(rtrt_context *ctx, const char *path);

#endif
