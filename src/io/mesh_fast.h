/* mesh_fast.h — OBJ and PLY read without assimp (mesh_fast.c): the common
 * plain files (one object, no materials) in one pass over the bytes. What
 * it does not take, assimp reads (mesh_load.c). */
#ifndef RTRT_MESH_FAST_H
#define RTRT_MESH_FAST_H

#include <assimp/mesh.h>

#include "rtrt.h"

/* What was read, in the form assimp gives it, so mesh_load.c puts it into
 * the scene through the very code assimp's meshes go through (transforms,
 * triangulation, generated normals): the two paths cannot drift apart.
 * Only the struct layout of assimp's headers is used, no assimp code. */
typedef struct mesh_fast {
    struct aiMesh mesh;
    rtrt_material material; /* the file's default material, as assimp's importer makes it */
    unsigned *corner_pool;  /* every face's mIndices point into this */
} mesh_fast;

/* *taken = 1: the file was read into out (RTRT_OK) or is broken (the error,
 * with file:line, is on ctx). *taken = 0: not a file this reader takes (a
 * material library, groups, another format, PLY properties it does not
 * know): nothing was reported, assimp reads it. */
rtrt_status mesh_fast_read(rtrt_context *ctx, const char *path, mesh_fast *out, int *taken);
void mesh_fast_free(mesh_fast *m);

/* Tests set it to read every file through assimp (the reference). */
extern int mesh_fast_disabled;

#endif
