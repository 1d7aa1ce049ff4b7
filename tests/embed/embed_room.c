/* embed_room.c — a program outside the tree using the installed librtrt:
 * renders the built-in room as `rtrt render --size 64x48 --threads 2` does
 * (same camera, same frame), writes it to argv[1] and prints the centre
 * pixel. tests/test_install.sh builds it twice, with pkg-config and with
 * find_package(rtrt), and compares both images with the tool's. The README's
 * "Use it from C" example is this file. */
#include <stdio.h>
#include <stdlib.h>

#include <rtrt.h>

int main(int argc, char **argv)
{
    const char *out = argc > 1 ? argv[1] : "room.png";
    int w = 64, h = 48;
    rtrt_context *ctx;
    rtrt_context_desc cd = {.threads = 2};
    if (rtrt_context_create(&cd, &ctx) != RTRT_OK) return 1;
    rtrt_scene *scene;
    rtrt_renderer *r;
    if (rtrt_scene_create_default(ctx, &scene) || rtrt_renderer_create(ctx, scene, w, h, &r)) {
        fprintf(stderr, "embed_room: %s\n", rtrt_context_last_error(ctx));
        return 1;
    }
    /* the tool's camera for the room (app/setup.c); zero fields: defaults */
    rtrt_frame_desc f = {.camera = {{2.9f, 2.3f, 3.3f}, {-0.1f, 1.0f, -0.2f}, {0, 1, 0}, 55.0f}};
    uint8_t *rgba = malloc(4 * (size_t)w * h);
    int rc = 1;
    if (rgba && rtrt_render_frame(r, &f) == RTRT_OK) {
        rtrt_renderer_read_rgba(r, rgba);
        const uint8_t *p = rgba + 4 * ((size_t)(h / 2) * w + w / 2);
        printf("rtrt %s: centre pixel %u %u %u %u\n", rtrt_version(), p[0], p[1], p[2], p[3]);
        rc = rtrt_image_write(ctx, out, rgba, w, h) == RTRT_OK ? 0 : 1;
    }
    if (rc) fprintf(stderr, "embed_room: %s\n", rtrt_context_last_error(ctx));
    free(rgba);
    rtrt_renderer_destroy(r);
    rtrt_scene_destroy(scene);
    rtrt_context_destroy(ctx);
    return rc;
}
