/* fuzz_mesh.c — OBJ, PLY, STL and glTF files through rtrt's mesh loader
 * (rtrt's own OBJ/PLY reader, src/io/mesh_fast.c, or assimp for what it
 * declines and the other formats; then rtrt's checks and its own
 * transforms). The first byte picks the extension (and so the reader); the
 * rest is the file. */
#include "fuzz_util.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static const char *const names[] = {"m.obj", "m.ply", "m.stl", "m.gltf", "m.glb"};
    if (size < 1) return 0;
    const char *name = names[data[0] % 5];
    data++, size--;
    fuzz_dir d;
    fuzz_dir_open(&d);
    const char *path = fuzz_dir_write(&d, name, data, size);
    rtrt_context *ctx = fuzz_context();
    rtrt_scene *scene = NULL;
    if (rtrt_scene_create(ctx, &scene)) abort();
    rtrt_status st = rtrt_scene_add_mesh_file(scene, path, NULL, UINT32_MAX);
    fuzz_check_message(ctx, st);
    if (st == RTRT_OK) {
        st = rtrt_scene_commit(scene);
        fuzz_check_message(ctx, st);
    }
    rtrt_scene_destroy(scene);
    fuzz_dir_close(&d);
    return 0;
}
