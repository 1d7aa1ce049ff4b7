/* fuzz_texture.c — image files as textures and environments (stb_image,
 * behind rtrt's size caps), then lookups at fuzzed coordinates. Byte 0 picks
 * the extension, repeat or clamp, and texture or environment; bytes 1..12
 * are three floats (u, v, w: NaN and inf included) for the lookups; the rest
 * is the file. */
#include <math.h>

#include "../../src/scene/texture.h"
#include "fuzz_util.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static const char *const names[] = {"t.png", "t.jpg", "t.bmp", "t.tga", "t.hdr", "t.ppm", "t.gif", "t.psd"};
    if (size < 13) return 0;
    int mode = data[0];
    float c[3];
    memcpy(c, data + 1, sizeof c);
    data += 13, size -= 13;
    fuzz_dir d;
    fuzz_dir_open(&d);
    const char *path = fuzz_dir_write(&d, names[mode & 7], data, size);
    texture t;
    const char *why = NULL;
    if (texture_load_image(&t, path, &why) == 0) {
        if (t.width < 1 || t.height < 1 || t.width > RTRT_MAX_TEXTURE_SIDE || t.height > RTRT_MAX_TEXTURE_SIDE) abort();
        t.clamp = (mode >> 3) & 1;
        t.scale = 1;
        vec3 s = texture_sample(&t, c[0], c[1], v3(c[0], c[1], c[2]));
        vec3 e = texture_env(&t, v3(c[0], c[1], c[2]));
        /* a lookup blends texels: never NaN unless the image holds non-finite texels (HDR files may) */
        int finite = 1;
        for (size_t i = 0; i < 3 * (size_t)t.width * t.height && finite; i++) finite = isfinite(t.rgb[i]);
        if (finite && (isnan(s.x) || isnan(e.x))) {
            fprintf(stderr, "fuzz: NaN from an 8-bit image lookup at (%g, %g, %g)\n", c[0], c[1], c[2]);
            abort();
        }
        texture small;
        if (texture_downsample(&t, 32, 16, &small) == 0) texture_free(&small);
        texture_free(&t);
    } else if (!why || !*why) {
        abort();
    }
    if (mode & 16) {
        /* the public path: an environment map and an image texture in a scene */
        rtrt_context *ctx = fuzz_context();
        rtrt_scene *scene = NULL;
        if (rtrt_scene_create(ctx, &scene)) abort();
        fuzz_check_message(ctx, rtrt_scene_set_environment(scene, path));
        rtrt_texture_desc td;
        memset(&td, 0, sizeof td);
        td.kind = RTRT_TEXTURE_IMAGE;
        td.path = path;
        uint32_t id;
        fuzz_check_message(ctx, rtrt_scene_add_texture(scene, &td, &id));
        rtrt_scene_destroy(scene);
        }
    /* solid textures at the same coordinates */
    texture p;
    memset(&p, 0, sizeof p);
    p.kind = (rtrt_texture_kind)(1 + (mode >> 5) % 3);
    p.a = v3(1, 1, 1);
    p.scale = 1;
    vec3 q = texture_sample(&p, c[0], c[1], v3(c[0], c[1], c[2]));
    if (isnan(q.x)) abort();
    fuzz_dir_close(&d);
    return 0;
}
