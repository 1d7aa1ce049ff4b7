/* test_image.c — PNG/PPM/PFM round trips; failed writes leave no file. */
#include <png.h>
#include <unistd.h>

#include "check.h"
#include "rtrt.h"

static uint8_t *read_png(const char *path, int *w, int *h)
{
    png_image img;
    memset(&img, 0, sizeof img);
    img.version = PNG_IMAGE_VERSION;
    if (!png_image_begin_read_from_file(&img, path)) return NULL;
    img.format = PNG_FORMAT_RGBA;
    uint8_t *buf = malloc(PNG_IMAGE_SIZE(img));
    if (!png_image_finish_read(&img, NULL, buf, 0, NULL)) {
        free(buf);
        return NULL;
    }
    *w = (int)img.width;
    *h = (int)img.height;
    return buf;
}

static void test_png(void)
{
    rtrt_context *ctx;
    rtrt_context_create(&(rtrt_context_desc){1, 0}, &ctx);
    const int w = 37, h = 11;
    uint8_t px[4 * 37 * 11];
    for (int i = 0; i < 4 * w * h; i++) px[i] = (uint8_t)(i * 7 + (i % 4 == 3 ? 255 : 0));
    for (int i = 3; i < 4 * w * h; i += 4) px[i] = 255;
    const char *path = "test_image_out.png";
    CHECK(rtrt_image_write(ctx, path, px, w, h) == RTRT_OK, "write: %s", rtrt_context_last_error(ctx));
    int rw = 0, rh = 0;
    uint8_t *back = read_png(path, &rw, &rh);
    CHECK(back && rw == w && rh == h && memcmp(back, px, sizeof px) == 0, "PNG round trip");
    free(back);
    remove(path);
    /* PPM: header and RGB bytes */
    CHECK(rtrt_image_write(ctx, "test_image_out.ppm", px, w, h) == RTRT_OK, "ppm");
    FILE *f = fopen("test_image_out.ppm", "rb");
    int pw = 0, ph = 0, mx = 0;
    CHECK(f && fscanf(f, "P6 %d %d %d", &pw, &ph, &mx) == 3 && pw == w && ph == h && mx == 255, "ppm header");
    if (f) {
        fgetc(f);
        uint8_t rgb[3];
        int same = 1;
        for (int i = 0; i < w * h && fread(rgb, 1, 3, f) == 3; i++) same &= memcmp(rgb, px + 4 * i, 3) == 0;
        CHECK(same, "ppm pixels");
        fclose(f);
    }
    remove("test_image_out.ppm");
    rtrt_context_destroy(ctx);
}

/* A stream on a descriptor: the same bytes as the file, the descriptor left open. */
static void test_stream(void)
{
    rtrt_context *ctx;
    rtrt_context_create(&(rtrt_context_desc){1, 0}, &ctx);
    const int w = 19, h = 7;
    uint8_t px[4 * 19 * 7];
    for (int i = 0; i < 4 * w * h; i++) px[i] = (uint8_t)(i * 13 + 5);
    for (int i = 3; i < 4 * w * h; i += 4) px[i] = 255;
    const char *fmt[2] = {"png", "ppm"}, *file[2] = {"test_stream_ref.png", "test_stream_ref.ppm"};
    for (int k = 0; k < 2; k++) {
        CHECK(rtrt_image_write(ctx, file[k], px, w, h) == RTRT_OK, "reference %s", fmt[k]);
        FILE *out = fopen("test_stream_out", "wb");
        CHECK(out && rtrt_image_write_fd(ctx, fileno(out), fmt[k], px, w, h) == RTRT_OK, "%s to a descriptor: %s", fmt[k],
              rtrt_context_last_error(ctx));
        /* still open: more can follow on it */
        CHECK(out && fputc('!', out) != EOF && fclose(out) == 0, "the descriptor was closed");
        char a[8192], b[8192];
        FILE *fa = fopen(file[k], "rb"), *fb = fopen("test_stream_out", "rb");
        size_t na = fa ? fread(a, 1, sizeof a, fa) : 0, nb = fb ? fread(b, 1, sizeof b, fb) : 0;
        if (fa) fclose(fa);
        if (fb) fclose(fb);
        CHECK(na > 50 && nb == na + 1 && memcmp(a, b, na) == 0 && b[na] == '!', "%s stream differs from the file (%zu, %zu)",
              fmt[k], na, nb);
        remove(file[k]);
    }
    remove("test_stream_out");
    CHECK(rtrt_image_write_fd(ctx, 1, "tiff", px, w, h) == RTRT_ERR_UNSUPPORTED, "unknown format accepted");
    CHECK(rtrt_image_write_fd(ctx, -1, "png", px, w, h) == RTRT_ERR_IO, "a bad descriptor accepted");
    rtrt_context_destroy(ctx);
}

/* The 8-bit PNG's bands (4 of them, deflated on the workers, each worker's
 * deflater reused for its next band): the same bytes from 1, 2, 3 and 5
 * threads, read back by libpng as the pixels written, on an image that is
 * half flat (long matches), a quarter smooth and a quarter noise (nearly
 * stored: the worst-case room of a band), with rows that do not split
 * evenly into the bands. */
static void test_bands(void)
{
    const int w = 203, h = 141;
    size_t n = (size_t)4 * w * h;
    uint8_t *px = malloc(n);
    CHECK(px != NULL, "out of memory");
    if (!px) return;
    uint32_t r = 12345u;
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++) {
            uint8_t *p = px + 4 * ((size_t)y * w + x);
            for (int c = 0; c < 3; c++) {
                r = r * 1664525u + 1013904223u;
                p[c] = y < h / 2 ? 0 : x < w / 2 ? (uint8_t)(x + y * c) : (uint8_t)(r >> 24);
            }
            p[3] = (uint8_t)(y < h / 2 ? 255 : 128 + (x & 127));
        }
    const int threads[4] = {1, 2, 3, 5};
    long size[4] = {0};
    uint8_t *file[4] = {NULL};
    for (int t = 0; t < 4; t++) {
        rtrt_context *ctx = NULL;
        CHECK(rtrt_context_create(&(rtrt_context_desc){threads[t], 0}, &ctx) == RTRT_OK, "context");
        char path[64];
        snprintf(path, sizeof path, "test_bands_%d.png", threads[t]);
        CHECK(ctx && rtrt_image_write(ctx, path, px, w, h) == RTRT_OK, "write with %d threads: %s", threads[t],
              ctx ? rtrt_context_last_error(ctx) : "");
        rtrt_context_destroy(ctx);
        int rw = 0, rh = 0;
        uint8_t *back = read_png(path, &rw, &rh);
        CHECK(back && rw == w && rh == h && memcmp(back, px, n) == 0, "%d threads: the pixels read back differ", threads[t]);
        free(back);
        FILE *f = fopen(path, "rb");
        if (f && fseek(f, 0, SEEK_END) == 0 && (size[t] = ftell(f)) > 0 && fseek(f, 0, SEEK_SET) == 0) {
            file[t] = malloc((size_t)size[t]);
            if (file[t] && fread(file[t], 1, (size_t)size[t], f) != (size_t)size[t]) size[t] = -1;
        }
        if (f) fclose(f);
        remove(path);
        CHECK(file[t] && size[t] > 0, "%d threads: cannot read the file back", threads[t]);
        /* a quarter of the image is noise: its bytes cannot shrink much */
        CHECK(size[t] > (long)(n / 8) && size[t] < (long)n, "%d threads: %ld bytes for %zu", threads[t], size[t], n);
    }
    for (int t = 1; t < 4; t++)
        CHECK(file[0] && file[t] && size[t] == size[0] && memcmp(file[t], file[0], (size_t)size[0]) == 0,
              "%d threads wrote other bytes than 1 (%ld against %ld)", threads[t], size[t], size[0]);
    for (int t = 0; t < 4; t++) free(file[t]);
    free(px);
}

static void test_pfm(void)
{
    rtrt_context *ctx;
    rtrt_context_create(&(rtrt_context_desc){1, 0}, &ctx);
    float px[3 * 4 * 2];
    for (int i = 0; i < 24; i++) px[i] = (float)i * 0.5f;
    CHECK(rtrt_image_write_pfm(ctx, "test_out.pfm", px, 4, 2, 3) == RTRT_OK, "pfm");
    FILE *f = fopen("test_out.pfm", "rb");
    char tag[3] = {0};
    int w, h;
    float scale;
    CHECK(f && fscanf(f, "%2s %d %d %f", tag, &w, &h, &scale) == 4 && strcmp(tag, "PF") == 0 && w == 4 && h == 2 &&
              scale < 0,
          "pfm header");
    if (f) {
        fgetc(f);
        float row[12];
        /* bottom row first */
        CHECK(fread(row, sizeof(float), 12, f) == 12 && row[0] == px[12] && row[11] == px[23], "pfm row order");
        fclose(f);
    }
    remove("test_out.pfm");
    CHECK(rtrt_image_write_pfm(ctx, "x.pfm", px, 4, 2, 2) == RTRT_ERR_INVALID_ARGUMENT, "2 channels refused");
    rtrt_context_destroy(ctx);
}

static void test_failures(void)
{
    rtrt_context *ctx;
    rtrt_context_create(&(rtrt_context_desc){1, 0}, &ctx);
    uint8_t px[16] = {0};
    CHECK(rtrt_image_write(ctx, "no/such/dir/out.png", px, 2, 2) == RTRT_ERR_IO &&
              strstr(rtrt_context_last_error(ctx), "no/such/dir/out.png"),
          "missing directory: '%s'", rtrt_context_last_error(ctx));
    CHECK(rtrt_image_write(ctx, "out.jpg", px, 2, 2) == RTRT_ERR_UNSUPPORTED && access("out.jpg", F_OK) != 0,
          "unknown extension");
    rtrt_context_destroy(ctx);
}

TEST_MAIN({"png", test_png}, {"bands", test_bands}, {"stream", test_stream}, {"pfm", test_pfm}, {"failures", test_failures})
