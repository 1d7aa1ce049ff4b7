/* png_diff.c — test helper: `png_diff A.png` prints the image's size and
 * distinct colours; `png_diff A.png B.png` also the mean absolute difference
 * per channel. Exit 0, or 1 if a file cannot be read. */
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
    img.format = PNG_FORMAT_RGBA;
    unsigned char *buf = malloc(PNG_IMAGE_SIZE(img));
    if (!buf || !png_image_finish_read(&img, NULL, buf, 0, NULL)) {
        free(buf);
        return NULL;
    }
    *w = (int)img.width;
    *h = (int)img.height;
    return buf;
}

int main(int argc, char **argv)
{
    if (argc < 2) return 2;
    int w, h;
    unsigned char *a = load(argv[1], &w, &h);
    if (!a) {
        fprintf(stderr, "cannot read %s\n", argv[1]);
        return 1;
    }
    static unsigned char seen[1 << 15];
    int colours = 0;
    for (int i = 0; i < w * h; i++) {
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
            return 1;
        }
        double d = 0;
        if (w2 != w || h2 != h)
            d = 255;
        else
            for (int i = 0; i < 4 * w * h; i++) d += abs(a[i] - b[i]);
        printf(" diff %.3f", w2 == w && h2 == h ? d / (4.0 * w * h) : d);
        free(b);
    }
    printf("\n");
    free(a);
    return 0;
}
