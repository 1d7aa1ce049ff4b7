/* fuzz_scene.c — scene files (JSON read through libyaml): the input is the
 * scene; the folder beside it holds a small raw volume, image and mesh that
 * a scene may name (v.raw 4x4x4 u8, t.ppm 2x2, m.obj one triangle), so the
 * paths that load them are reached too. A scene that loads is rendered at
 * 4x3 pixels with its own camera and settings (depth at most 4), so values
 * the loader let through meet the renderer: a NaN colour must not index
 * the sRGB table, and every pixel must be opaque. */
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
        rtrt_renderer *r = NULL;
        st = rtrt_renderer_create(ctx, scene, 4, 3, &r);
        fuzz_check_message(ctx, st);
        if (st == RTRT_OK) {
            rtrt_frame_desc f;
            memset(&f, 0, sizeof f);
            f.camera = set.have_camera ? set.camera : (rtrt_camera){{0, 0, 5}, {0, 0, 0}, {0, 1, 0}, 50};
            f.spp = set.spp > 0 && set.spp < 2 ? set.spp : 1;
            f.max_depth = set.max_depth > 0 && set.max_depth < 4 ? set.max_depth : 4;
            f.no_shadows = set.shadows == 0;
            st = rtrt_render_frame(r, &f);
            fuzz_check_message(ctx, st);
            if (st == RTRT_OK) {
                uint8_t rgba[4 * 4 * 3];
                rtrt_renderer_read_rgba(r, rgba);
                for (int i = 3; i < (int)sizeof rgba; i += 4)
                    if (rgba[i] != 255) abort();
            }
            rtrt_renderer_destroy(r);
        }
        rtrt_scene_destroy(scene);
    } else if (scene) {
        abort(); /* a failed load returns no scene */
    }
    fuzz_dir_close(&d);
    return 0;
}
