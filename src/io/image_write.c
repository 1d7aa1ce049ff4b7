/* image_write.c — PNG (libpng), PPM and PFM output. Every file is written
 * to a temporary name beside the target and renamed when complete, so a
 * failed or interrupted write never leaves a partial image. */
#include <errno.h>
#include <png.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "../par/context.h"
#include "../core/memory.h"
#include "../core/text.h"

typedef struct tmpfile_out {
    char tmp[4096];
    FILE *f;
} tmpfile_out;

static rtrt_status open_tmp(rtrt_context *ctx, const char *path, tmpfile_out *t)
{
    if (snprintf(t->tmp, sizeof t->tmp, "%s.tmp-%ld", path, (long)getpid()) >= (int)sizeof t->tmp)
        return ctx_fail(ctx, RTRT_ERR_INVALID_ARGUMENT, "%s: path too long", path);
    t->f = fopen(t->tmp, "wb");
    if (!t->f) return ctx_fail(ctx, RTRT_ERR_IO, "%s: cannot create: %s", path, strerror(errno));
    return RTRT_OK;
}

static rtrt_status close_tmp(rtrt_context *ctx, const char *path, tmpfile_out *t, int ok)
{
    int err = ferror(t->f);
    if (fclose(t->f) != 0) err = 1;
    if (!ok || err) {
        remove(t->tmp);
        return ctx_fail(ctx, RTRT_ERR_IO, "%s: write failed", path);
    }
    if (rename(t->tmp, path) != 0) {
        int e = errno;
        remove(t->tmp);
        return ctx_fail(ctx, RTRT_ERR_IO, "%s: cannot rename into place: %s", path, strerror(e));
    }
    return RTRT_OK;
}

static int write_png(FILE *f, const uint8_t *rgba, int w, int h)
{
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, NULL, NULL, NULL);
    if (!png) return 0;
    png_infop info = png_create_info_struct(png);
    if (!info) {
        png_destroy_write_struct(&png, NULL);
        return 0;
    }
    if (setjmp(png_jmpbuf(png))) {
        png_destroy_write_struct(&png, &info);
        return 0;
    }
    png_init_io(png, f);
    png_set_IHDR(png, info, (png_uint_32)w, (png_uint_32)h, 8, PNG_COLOR_TYPE_RGBA, PNG_INTERLACE_NONE,
                 PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_set_sRGB_gAMA_and_cHRM(png, info, PNG_sRGB_INTENT_PERCEPTUAL);
    png_write_info(png, info);
    for (int y = 0; y < h; y++) png_write_row(png, rgba + 4 * (size_t)y * w);
    png_write_end(png, NULL);
    png_destroy_write_struct(&png, &info);
    return 1;
}

static int write_ppm(FILE *f, const uint8_t *rgba, int w, int h)
{
    fprintf(f, "P6\n%d %d\n255\n", w, h);
    uint8_t *row = mem_malloc(3 * (size_t)w);
    if (!row) return 0;
    for (int y = 0; y < h; y++) {
        for (int x = 0; x < w; x++) memcpy(row + 3 * x, rgba + 4 * ((size_t)y * w + x), 3);
        fwrite(row, 3, (size_t)w, f);
    }
    mem_free(row);
    return 1;
}

rtrt_status rtrt_image_write(rtrt_context *ctx, const char *path, const uint8_t *rgba, int w, int h)
{
    int png = text_has_suffix(path, ".png"), ppm = text_has_suffix(path, ".ppm");
    if (!png && !ppm)
        return ctx_fail(ctx, RTRT_ERR_UNSUPPORTED, "%s: unknown image type (use .png or .ppm)", path);
    if (w < 1 || h < 1) return ctx_fail(ctx, RTRT_ERR_INVALID_ARGUMENT, "%s: empty image", path);
    tmpfile_out t;
    rtrt_status st = open_tmp(ctx, path, &t);
    if (st) return st;
    int ok = png ? write_png(t.f, rgba, w, h) : write_ppm(t.f, rgba, w, h);
    return close_tmp(ctx, path, &t, ok);
}

rtrt_status rtrt_image_write_fd(rtrt_context *ctx, int fd, const char *format, const uint8_t *rgba, int w, int h)
{
    int png = format && strcmp(format, "png") == 0, ppm = format && strcmp(format, "ppm") == 0;
    if (!png && !ppm)
        return ctx_fail(ctx, RTRT_ERR_UNSUPPORTED, "unknown image format '%s' (png or ppm)", format ? format : "");
    if (w < 1 || h < 1) return ctx_fail(ctx, RTRT_ERR_INVALID_ARGUMENT, "empty image");
    /* a stream of our own on a copy of the descriptor: closing it leaves the caller's open */
    int copy = dup(fd);
    FILE *f = copy >= 0 ? fdopen(copy, "wb") : NULL;
    if (!f) {
        if (copy >= 0) close(copy);
        return ctx_fail(ctx, RTRT_ERR_IO, "cannot write to descriptor %d: %s", fd, strerror(errno));
    }
    int ok = png ? write_png(f, rgba, w, h) : write_ppm(f, rgba, w, h);
    ok &= !ferror(f);
    ok &= fclose(f) == 0;
    return ok ? RTRT_OK : ctx_fail(ctx, RTRT_ERR_IO, "cannot write the image to descriptor %d", fd);
}

rtrt_status rtrt_image_write_pfm(rtrt_context *ctx, const char *path, const float *px, int w, int h, int channels)
{
    if (channels != 1 && channels != 3)
        return ctx_fail(ctx, RTRT_ERR_INVALID_ARGUMENT, "%s: PFM needs 1 or 3 channels", path);
    tmpfile_out t;
    rtrt_status st = open_tmp(ctx, path, &t);
    if (st) return st;
    /* negative scale: little-endian; rows bottom to top */
    fprintf(t.f, "%s\n%d %d\n-1.0\n", channels == 3 ? "PF" : "Pf", w, h);
    for (int y = h - 1; y >= 0; y--) fwrite(px + (size_t)channels * w * y, sizeof(float), (size_t)channels * w, t.f);
    return close_tmp(ctx, path, &t, 1);
}
