/* write_formats.c — how long each output format takes to write one frame:
 * renders the built-in room once (SIZE x SIZE, 1 spp, with depth and normal
 * AOVs), then writes it REPS times in turn as 8-bit PNG, PPM, 16-bit PNG,
 * EXR half, EXR float and EXR half with the two AOV layers, and prints the
 * median milliseconds and the file size of each. The reads from the
 * renderer (8-bit, 16-bit, linear) are counted in, as `rtrt render` does them.
 * Usage: write_formats [SIZE [REPS [DIR]]]  (default 1024 5 /tmp) */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "rtrt.h"

enum { PNG8, PPM, PNG16, EXR_HALF, EXR_FLOAT, EXR_AOVS, FORMATS };
static const char *const names[FORMATS] = {"png 8-bit", "ppm", "png 16-bit", "exr half", "exr float", "exr half + depth, normal"};
static const char *const ext[FORMATS] = {"png", "ppm", "png", "exr", "exr", "exr"};

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

int main(int argc, char **argv)
{
    int side = argc > 1 ? atoi(argv[1]) : 1024, reps = argc > 2 ? atoi(argv[2]) : 5;
    const char *dir = argc > 3 ? argv[3] : "/tmp";
    if (side < 1 || reps < 1 || reps > 100) return 2;
    rtrt_context *ctx;
    rtrt_scene *scene;
    rtrt_renderer *r;
    if (rtrt_context_create(NULL, &ctx) || rtrt_scene_create_default(ctx, &scene) ||
        rtrt_renderer_create(ctx, scene, side, side, &r))
        return 1;
    rtrt_frame_desc f = {.camera = {{2.9f, 2.3f, 3.3f}, {-0.1f, 1.0f, -0.2f}, {0, 1, 0}, 55},
                         .aovs = RTRT_AOV_DEPTH | RTRT_AOV_NORMAL};
    if (rtrt_render_frame(r, &f)) return 1;
    size_t n = (size_t)side * side;
    uint8_t *rgba8 = malloc(4 * n);
    uint16_t *rgba16 = malloc(8 * n);
    float *lin = malloc(16 * n), *depth = malloc(4 * n), *normal = malloc(12 * n);
    rtrt_renderer_read_aov(r, RTRT_AOV_DEPTH, depth);
    rtrt_renderer_read_aov(r, RTRT_AOV_NORMAL, normal);
    double ms[FORMATS][100];
    long bytes[FORMATS] = {0};
    for (int k = 0; k < reps; k++)
        for (int i = 0; i < FORMATS; i++) { /* formats in turn, so drift hits all alike */
            char path[512];
            snprintf(path, sizeof path, "%s/write_formats-%d.%s", dir, i, ext[i]);
            uint64_t t0 = rtrt_now_ns();
            rtrt_status st;
            if (i == PNG8 || i == PPM) {
                rtrt_renderer_read_rgba(r, rgba8);
                st = rtrt_image_write(ctx, path, rgba8, side, side);
            } else if (i == PNG16) {
                st = rtrt_renderer_read_rgba16(r, rgba16);
                if (!st) st = rtrt_image_write_png16(ctx, path, -1, rgba16, side, side);
            } else {
                st = rtrt_renderer_read_linear(r, lin);
                rtrt_exr_desc d = {side, side, lin, i == EXR_AOVS ? depth : NULL, i == EXR_AOVS ? normal : NULL, i == EXR_FLOAT};
                if (!st) st = rtrt_image_write_exr(ctx, path, &d);
            }
            ms[i][k] = (double)(rtrt_now_ns() - t0) / 1e6;
            if (st) {
                fprintf(stderr, "write_formats: %s\n", rtrt_context_last_error(ctx));
                return 1;
            }
            struct stat sb;
            bytes[i] = stat(path, &sb) == 0 ? (long)sb.st_size : -1;
            if (k == reps - 1) remove(path);
        }
    printf("%dx%d, %d reps, median ms and file size:\n", side, side, reps);
    for (int i = 0; i < FORMATS; i++) {
        qsort(ms[i], (size_t)reps, sizeof(double), cmp_double);
        printf("  %-26s %8.1f ms  %8.2f MB\n", names[i], ms[i][reps / 2], bytes[i] / 1e6);
    }
    free(rgba8), free(rgba16), free(lin), free(depth), free(normal);
    rtrt_renderer_destroy(r);
    rtrt_scene_destroy(scene);
    rtrt_context_destroy(ctx);
    return 0;
}
