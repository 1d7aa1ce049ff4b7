/* png_diff.c — test helper for comparing rendered images.
 *
 *   png_diff A.png          prints "size WxH colours N" (distinct colours
 *                           at 5 bits a channel)
 *   png_diff A.png B.png    adds "diff MEAN max MAX over16 K alpha MAXA":
 *                           MEAN the mean absolute difference of the R, G
 *                           and B channels (0..255 units), MAX the largest
 *                           one, K the pixels where some RGB channel differs
 *                           by more than 16, MAXA the largest alpha
 *                           difference, reported on its own.
 *
 * Colour is compared on R, G and B only and straight (not premultiplied,
 * not composited): an alpha channel that is the same everywhere would
 * otherwise dilute the mean by a quarter, and a transparent pixel could
 * hide a colour change. Images of different sizes report diff 255 max 255.
 * Exit 0, or 1 if a file cannot be read, 2 on bad usage. */
#include <png.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static unsigned char *load(const char *path, int *w, int *h)
{
    png_image img;
    memset(&img, 0, sizeof img);
    img.version = PNG_IMAGE_VERSION;
    if (!png_image_begin_read_from_file(&img, path)) return NULL;
    /* 8-bit sRGB RGBA from the simplified API is straight alpha: colour
     * values come through untouched whatever the alpha is */
    img.format = PNG_FORMAT_RGBA;
    unsigned char *buf = malloc(PNG_IMAGE_SIZE(img));
    if (!buf || !png_image_finish_read(&img, NULL, buf, 0, NULL)) {
        free(buf);
        png_image_free(&img);
        return NULL;
    }
    *w = (int)img.width;
    *h = (int)img.height;
    return buf;
}

int main(int argc, char **argv)
{
    if (argc < 2 || argc > 3) {
        fprintf(stderr, "usage: png_diff A.png [B.png]\n");
        return 2;
    }
    int w, h;
    unsigned char *a = load(argv[1], &w, &h);
    if (!a) {
        fprintf(stderr, "cannot read %s\n", argv[1]);
        return 1;
    }
    static unsigned char seen[1 << 15];
    int colours = 0;
    size_t n = (size_t)w * (size_t)h;
    for (size_t i = 0; i < n; i++) {
        unsigned k = (unsigned)(a[4 * i] >> 3) << 10 | (unsigned)(a[4 * i + 1] >> 3) << 5 | (unsigned)(a[4 * i + 2] >> 3);
        colours += !seen[k];
        seen[k] = 1;
    }
    printf("size %dx%d colours %d", w, h, colours);
    if (argc > 2) {
        int w2, h2;
        unsigned char *b = load(argv[2], &w2, &h2);
        if (!b) {
            fprintf(stderr, "cannot read %s\n", argv[2]);
            free(a);
            return 1;
        }
        if (w2 != w || h2 != h) {
            printf(" diff 255.000 max 255 over16 %zu alpha 255 (sizes differ: %dx%d)", n, w2, h2);
        } else {
            double sum = 0;
            int max = 0, max_alpha = 0;
            size_t over = 0;
            for (size_t i = 0; i < n; i++) {
                int px_max = 0;
                for (int c = 0; c < 3; c++) {
                    int d = abs(a[4 * i + c] - b[4 * i + c]);
                    sum += d;
                    px_max = d > px_max ? d : px_max;
                }
                over += px_max > 16;
                max = px_max > max ? px_max : max;
                int da = abs(a[4 * i + 3] - b[4 * i + 3]);
                max_alpha = da > max_alpha ? da : max_alpha;
            }
            printf(" diff %.3f max %d over16 %zu alpha %d", n ? sum / (3.0 * (double)n) : 0.0, max, over, max_alpha);
        }
        free(b);
    }
    printf("\n");
    free(a);
    return 0;
}
