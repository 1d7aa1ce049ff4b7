/* image_write.c — PNG (libpng, 8 and 16 bits), PPM and PFM output. Every file is written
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
#include "image_tmp.h"

typedef struct tmpfile_out {
    char tmp[4096];
    FILE *f;
} tmpfile_out;

rtrt_status image_tmp_path(rtrt_context *ctx, const char *path, char *buf, size_t size)
{
    if (snprintf(buf, size, "%s.tmp-%ld", path, (long)getpid()) >= (int)size)
        return ctx_fail(ctx, RTRT_ERR_INVALID_ARGUMENT, "%s: path too long", path);
    return RTRT_OK;
}

rtrt_status image_tmp_commit(rtrt_context *ctx, const char *path, const char *tmp, int ok)
{
    if (!ok) {
        remove(tmp);
        return ctx_fail(ctx, RTRT_ERR_IO, "%s: write failed", path);
    }
    if (rename(tmp, path) != 0) {
        int e = errno;
        remove(tmp);
        return ctx_fail(ctx, RTRT_ERR_IO, "%s: cannot rename into place: %s", path, strerror(e));
    }
    return RTRT_OK;
}

static rtrt_status open_tmp(rtrt_context *ctx, const char *path, tmpfile_out *t)
{
    rtrt_status st = image_tmp_path(ctx, path, t->tmp, sizeof t->tmp);
    if (st) return st;
    t->f = fopen(t->tmp, "wb");
    if (!t->f) return ctx_fail(ctx, RTRT_ERR_IO, "%s: cannot create: %s", path, strerror(errno));
    return RTRT_OK;
}

static rtrt_status close_tmp(rtrt_context *ctx, const char *path, tmpfile_out *t, int ok)
{
    int err = ferror(t->f);
    if (fclose(t->f) != 0) err = 1;
    return image_tmp_commit(ctx, path, t->tmp, ok && !err);
}

/* rgba: 8-bit bytes, or 16-bit samples in host order (depth 16) */
static int write_png(FILE *f, const void *rgba, int depth, int w, int h)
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
    /* zlib's fastest level and the one "up" filter on every row: libpng's
     * default (level 6, each row tried with all five filters) took ~20 ms
     * of a 512x512 render's 80 ms whole process here; this takes ~4 ms for
     * files 1.2-1.4x as large, with the same pixels (lossless either way).
     * "up" compressed best of the single filters on the renders measured
     * (README, issue 11). */
    png_set_compression_level(png, 1);
    png_set_filter(png, PNG_FILTER_TYPE_BASE, PNG_FILTER_UP);
    png_set_IHDR(png, info, (png_uint_32)w, (png_uint_32)h, depth, PNG_COLOR_TYPE_RGBA, PNG_INTERLACE_NONE,
                 PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_set_sRGB_gAMA_and_cHRM(png, info, PNG_sRGB_INTENT_PERCEPTUAL);
    png_write_info(png, info);
    const uint16_t one = 1;
    if (depth == 16 && *(const uint8_t *)&one == 1) png_set_swap(png); /* PNG's samples are big-endian */
    size_t row = (size_t)w * 4 * (size_t)(depth / 8);
    for (int y = 0; y < h; y++) png_write_row(png, (png_const_bytep)rgba + row * (size_t)y);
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

/* A private stream on a copy of fd (closing it leaves the caller's open). */
static FILE *fd_stream(int fd)
{
    int copy = dup(fd);
    FILE *f = copy >= 0 ? fdopen(copy, "wb") : NULL;
    if (!f && copy >= 0) close(copy);
    return f;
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
    int ok = png ? write_png(t.f, rgba, 8, w, h) : write_ppm(t.f, rgba, w, h);
    return close_tmp(ctx, path, &t, ok);
}

rtrt_status rtrt_image_write_fd(rtrt_context *ctx, int fd, const char *format, const uint8_t *rgba, int w, int h)
{
    int png = format && strcmp(format, "png") == 0, ppm = format && strcmp(format, "ppm") == 0;
    if (!png && !ppm)
        return ctx_fail(ctx, RTRT_ERR_UNSUPPORTED, "unknown image format '%s' (png or ppm)", format ? format : "");
    if (w < 1 || h < 1) return ctx_fail(ctx, RTRT_ERR_INVALID_ARGUMENT, "empty image");
    FILE *f = fd_stream(fd);
    if (!f) return ctx_fail(ctx, RTRT_ERR_IO, "cannot write to descriptor %d: %s", fd, strerror(errno));
    int ok = png ? write_png(f, rgba, 8, w, h) : write_ppm(f, rgba, w, h);
    ok &= !ferror(f);
    ok &= fclose(f) == 0;
    return ok ? RTRT_OK : ctx_fail(ctx, RTRT_ERR_IO, "cannot write the image to descriptor %d", fd);
}

rtrt_status rtrt_image_write_png16(rtrt_context *ctx, const char *path, int fd, const uint16_t *rgba, int w, int h)
{
    if (w < 1 || h < 1) return ctx_fail(ctx, RTRT_ERR_INVALID_ARGUMENT, "%s: empty image", path ? path : "standard output");
    if (!path) {
        FILE *f = fd_stream(fd);
        if (!f) return ctx_fail(ctx, RTRT_ERR_IO, "cannot write to descriptor %d: %s", fd, strerror(errno));
        int ok = write_png(f, rgba, 16, w, h);
        ok &= !ferror(f);
        ok &= fclose(f) == 0;
        return ok ? RTRT_OK : ctx_fail(ctx, RTRT_ERR_IO, "cannot write the image to descriptor %d", fd);
    }
    if (!text_has_suffix(path, ".png")) return ctx_fail(ctx, RTRT_ERR_UNSUPPORTED, "%s: 16-bit images are PNG only", path);
    tmpfile_out t;
    rtrt_status st = open_tmp(ctx, path, &t);
    if (st) return st;
    return close_tmp(ctx, path, &t, write_png(t.f, rgba, 16, w, h));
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
