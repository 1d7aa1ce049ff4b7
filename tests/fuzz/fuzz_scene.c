/* fuzz_scene.c — scene files (JSON read through libyaml): the input is the
 * scene; the folder beside it holds a small raw volume, image and mesh that
 * a scene may name (v.raw 4x4x4 u8, t.ppm 2x2, m.obj one triangle), so the
 * paths that load them are reached too. */
#include "fuzz_util.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static const uint8_t ppm[] = "P6 2 2 255\n\xff\0\0\0\xff\0\0\0\xff\xff\xff\xff";
    static const char obj[] = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n";
    uint8_t raw[64];
    for (int i = 0; i < 64; i++) raw[i] = (uint8_t)(i * 4);
    fuzz_dir d;
    fuzz_dir_open(&d);
    fuzz_dir_write(&d, "v.raw", raw, sizeof raw);
    fuzz_dir_write(&d, "t.ppm", ppm, sizeof ppm - 1);
    fuzz_dir_write(&d, "m.obj", obj, sizeof obj - 1);
    const char *path = fuzz_dir_write(&d, "scene.json", data, size);
    rtrt_context *ctx = fuzz_context();
    rtrt_scene *scene = NULL;
    rtrt_scene_settings set;
    rtrt_status st = rtrt_scene_load(ctx, path, &scene, &set);
    fuzz_check_message(ctx, st);
    if (st == RTRT_OK) {
        if (!scene) abort();
        if (set.width < 0 || set.width > 32768 || set.height < 0 || set.height > 32768) abort();
        rtrt_scene_destroy(scene);
    } else if (scene) {
        abort(); /* a failed load returns no scene */
    }
    fuzz_dir_close(&d);
    return 0;
}
