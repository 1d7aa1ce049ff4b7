/* image_write.c — PNG (libpng, 8 and 16 bits), PPM and PFM output. Every file is written
 * to a temporary name beside the target and renamed when complete, so a
 * failed or interrupted write never leaves a partial image. */
#include <errno.h>
#include <stdatomic.h>
#include <png.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "../par/context.h"
#include "../par/parallel_for.h"
#include "../par/pool.h"
#include <zlib.h>
#include "../core/memory.h"
#include "../core/text.h"
#include "image_tmp.h"
#include "module_load.h"

/* libpng is not linked but opened by its SONAME (CMake reads it) on the
 * first 16-bit PNG (write_png): 8-bit PNGs, every render's, are written
 * with zlib alone below, and mapping and relocating libpng cost every
 * process start its pages. The names are then macros for the slots. */
#ifndef RTRT_PNG_SONAME
#define RTRT_PNG_SONAME "libpng16.so.16"
#endif
#define PNG_API_LIST(X)                                                                                             \
    X(png_create_write_struct) X(png_create_info_struct) X(png_destroy_write_struct) X(png_set_longjmp_fn)         \
    X(png_init_io) X(png_set_compression_level) X(png_set_filter) X(png_set_IHDR) X(png_set_sRGB_gAMA_and_cHRM) \
    X(png_write_info) X(png_set_swap) X(png_write_row) X(png_write_end)

static struct png_api {
    PNG_API_LIST(LAZY_LIB_SLOT)
} png_fn;
static const char *const png_names[] = {PNG_API_LIST(LAZY_LIB_NAME)};
static lazy_lib png_lib = LAZY_LIB(RTRT_PNG_SONAME, png_names, png_fn);

#define png_create_write_struct (*png_fn.png_create_write_struct)
#define png_create_info_struct (*png_fn.png_create_info_struct)
#define png_destroy_write_struct (*png_fn.png_destroy_write_struct)
#define png_set_longjmp_fn (*png_fn.png_set_longjmp_fn)
#define png_init_io (*png_fn.png_init_io)
#define png_set_compression_level (*png_fn.png_set_compression_level)
#define png_set_filter (*png_fn.png_set_filter)
#define png_set_IHDR (*png_fn.png_set_IHDR)
#define png_set_sRGB_gAMA_and_cHRM (*png_fn.png_set_sRGB_gAMA_and_cHRM)
#define png_write_info (*png_fn.png_write_info)
#define png_set_swap (*png_fn.png_set_swap)
#define png_write_row (*png_fn.png_write_row)
#define png_write_end (*png_fn.png_write_end)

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
    if (!lazy_lib_ready(&png_lib)) return 0;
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

/* 8-bit RGBA PNG without libpng, its image data deflated in PNG8_BANDS
 * bands of rows side by side on the context's workers (pigz's way: each
 * band a raw deflate stream ended by a sync flush, the last by the final
 * block, one zlib header before them and the Adler-32s combined after):
 * deflating 1 MB at zlib's fastest level was a single thread's 2-3 ms at
 * the end of every render. The band count is fixed, not the thread count,
 * so the file's bytes are the same on any number of threads. Rows filtered
 * "up", zlib level 1 (see write_png), the same pixels; sRGB, gAMA and cHRM
 * as png_set_sRGB_gAMA_and_cHRM writes them. */
#define PNG8_BANDS 4
/* zlib's memLevel: 6 (an 8K-entry hash, 4K-symbol blocks) deflated the
 * tetra render 1.45-1.7x and the room 1.2x as fast as the default 8, into
 * files 0.3-0.5 % smaller (its head table stays in the L1 cache) */
#define PNG8_MEM_LEVEL 6
/* its state at that level, 15-bit window: ~166 KB (window, prev, head, pending) */
#define PNG8_ZLIB_STATE ((size_t)192 << 10)

/* A worker's deflater, kept for every band it takes (deflateReset between
 * them: the same bytes as a fresh stream), its zlib state carved from the
 * slot's part of the one block below. */
typedef struct png8_slot {
    z_stream z;
    uint8_t *arena, *row; /* zlib's state; one filtered row */
    size_t arena_used;
    int ready; /* deflateInit2 done */
} png8_slot;

typedef struct png8_band {
    uint8_t *out; /* the band's raw deflate stream, its place in the block (room for 4 more bytes) */
    size_t cap, size;
    uLong adler; /* of the band's filtered bytes */
    size_t raw;  /* their count */
    int y0, y1, failed;
} png8_band;

/* The whole write's memory is one block (mem_alloc_aligned: whole huge
 * pages, where each fresh 4 KiB page cost this VM ~12 us at first touch):
 * a slot a worker that takes a band (at most PNG8_BANDS), then every
 * band's worst-case stream. It was a block a band of 2 MiB pages each,
 * four times the pages to zero. */
typedef struct png8_job {
    const uint8_t *rgba;
    int w, h, bands;
    png8_band band[PNG8_BANDS];
    png8_slot slot[PNG8_BANDS];
    int slot_of[RTRT_MAX_THREADS]; /* a worker's slot + 1; 0: none yet */
    atomic_int slots_taken;
} png8_job;

static voidpf png8_zalloc(voidpf opaque, uInt items, uInt size)
{
    png8_slot *sl = opaque;
    size_t n = ((size_t)items * size + 63) & ~(size_t)63;
    /* a zlib that wants more than its state took here: from the heap */
    if (n > PNG8_ZLIB_STATE - sl->arena_used) return mem_calloc(items, size);
    void *p = sl->arena + sl->arena_used;
    sl->arena_used += n;
    return p;
}

static void png8_zfree(voidpf opaque, voidpf p)
{
    png8_slot *sl = opaque;
    if ((uint8_t *)p < sl->arena || (uint8_t *)p >= sl->arena + PNG8_ZLIB_STATE) mem_free(p);
}

static void png8_deflate(void *arg, uint32_t i, int worker)
{
    png8_job *j = arg;
    png8_band *b = &j->band[i];
    /* the worker's slot, taken on its first band: no two workers share one
     * (a worker's bands run one after another on it) */
    int *mine = &j->slot_of[worker < RTRT_MAX_THREADS ? worker : 0];
    if (*mine == 0) *mine = 1 + atomic_fetch_add_explicit(&j->slots_taken, 1, memory_order_relaxed);
    png8_slot *sl = &j->slot[*mine - 1];
    z_stream *z = &sl->z;
    int last = (int)i == j->bands - 1;
    if (!sl->ready) {
        z->zalloc = png8_zalloc;
        z->zfree = png8_zfree;
        z->opaque = sl;
        if (deflateInit2(z, 1, Z_DEFLATED, -15, PNG8_MEM_LEVEL, Z_DEFAULT_STRATEGY) != Z_OK) {
            b->failed = 1;
            return;
        }
        sl->ready = 1;
    } else if (deflateReset(z) != Z_OK) {
        b->failed = 1;
        return;
    }
    size_t row = (size_t)j->w * 4;
    uLong adler = adler32(0L, Z_NULL, 0);
    z->next_out = b->out;
    z->avail_out = (uInt)(b->cap - 4); /* 4 bytes kept for the zlib trailer */
    int zr = Z_OK;
    /* a row at a time, filtered "up" into the slot's row (the first row of
     * the image has none above it) and fed to zlib: the same stream as the
     * band's rows filtered into one buffer first */
    for (int y = b->y0; y < b->y1 && zr == Z_OK; y++) {
        uint8_t *o = sl->row;
        const uint8_t *cur = j->rgba + row * (size_t)y, *up = y > 0 ? cur - row : NULL;
        o[0] = up ? 2 : 0;
        if (up)
            for (size_t k = 0; k < row; k++) o[1 + k] = (uint8_t)(cur[k] - up[k]);
        else
            memcpy(o + 1, cur, row);
        adler = adler32(adler, o, (uInt)(row + 1));
        z->next_in = o;
        z->avail_in = (uInt)(row + 1);
        zr = deflate(z, y + 1 < b->y1 ? Z_NO_FLUSH : last ? Z_FINISH : Z_SYNC_FLUSH);
        if (z->avail_in != 0) zr = Z_BUF_ERROR; /* no room: cannot happen within the worst-case bound */
    }
    if (zr != (last ? Z_STREAM_END : Z_OK)) b->failed = 1;
    b->raw = (size_t)(b->y1 - b->y0) * (row + 1);
    b->adler = adler;
    b->size = b->cap - 4 - z->avail_out;
}

static void put32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)(v >> 24), p[1] = (uint8_t)(v >> 16), p[2] = (uint8_t)(v >> 8), p[3] = (uint8_t)v;
}

/* One chunk: length, type, data (head then rest, either may be empty), CRC. */
static int png8_chunk(FILE *f, const char *type, const uint8_t *head, size_t nhead, const uint8_t *rest, size_t nrest)
{
    uint8_t b[8];
    put32(b, (uint32_t)(nhead + nrest));
    memcpy(b + 4, type, 4);
    uLong crc = crc32(crc32(0L, Z_NULL, 0), b + 4, 4);
    if (nhead) crc = crc32(crc, head, (uInt)nhead);
    if (nrest) crc = crc32(crc, rest, (uInt)nrest);
    uint8_t c[4];
    put32(c, (uint32_t)crc);
    return fwrite(b, 1, 8, f) == 8 && (!nhead || fwrite(head, 1, nhead, f) == nhead) &&
           (!nrest || fwrite(rest, 1, nrest, f) == nrest) && fwrite(c, 1, 4, f) == 4;
}

static int write_png8(rtrt_context *ctx, FILE *f, const uint8_t *rgba, int w, int h)
{
    /* a row of 4-byte pixels and its filter byte must fit zlib's counts */
    if ((uint64_t)w * 4 + 1 > (uint64_t)UINT32_MAX / 8 || (uint64_t)h * ((uint64_t)w * 4 + 1) > (uint64_t)UINT32_MAX / 2)
        return write_png(f, rgba, 8, w, h);
    png8_job *j = mem_calloc(1, sizeof *j);
    if (!j) return 0;
    int bands = h >= 8 * PNG8_BANDS ? PNG8_BANDS : 1;
    /* the workers only when they are free: a frame in flight (the viewer's
     * double buffering) would be waited for, and frameless rendering never
     * ends by itself, so the bands would wait for ever; then they are
     * deflated here, one after another (the same bytes) */
    struct pool *p = ctx && ctx->pool && !ctx->pool->busy ? ctx->pool : NULL;
    int threads = p ? p->threads : 1, slots = threads < bands ? threads : bands;
    size_t row = (size_t)w * 4, rowcap = (row + 1 + 63) & ~(size_t)63, total = (size_t)slots * (PNG8_ZLIB_STATE + rowcap);
    j->rgba = rgba;
    j->w = w;
    j->h = h;
    j->bands = bands;
    for (int i = 0; i < bands; i++) {
        png8_band *b = &j->band[i];
        b->y0 = (int)((int64_t)h * i / bands);
        b->y1 = (int)((int64_t)h * (i + 1) / bands);
        size_t n = (size_t)(b->y1 - b->y0) * (row + 1);
        /* deflateBound before the stream exists: zlib's own formula for a
         * stored worst case, plus the sync flush's and the trailer's bytes */
        b->cap = (n + (n >> 12) + (n >> 14) + (n >> 25) + 64 + 63) & ~(size_t)63;
        total += b->cap;
    }
    uint8_t *block = mem_alloc_aligned(1, total, 64);
    int ok = block != NULL;
    if (ok) {
        uint8_t *at = block;
        for (int k = 0; k < slots; k++) {
            j->slot[k].arena = at;
            j->slot[k].row = at + PNG8_ZLIB_STATE;
            at += PNG8_ZLIB_STATE + rowcap;
        }
        for (int i = 0; i < bands; i++) {
            j->band[i].out = at;
            at += j->band[i].cap;
        }
        ok = parallel_for(p, (uint32_t)bands, png8_deflate, j) == 0;
    }
    for (int k = 0; k < slots; k++)
        if (j->slot[k].ready) deflateEnd(&j->slot[k].z);
    png8_band *band = j->band;
    uLong adler = adler32(0L, Z_NULL, 0);
    for (int i = 0; i < bands; i++) {
        ok &= !band[i].failed;
        if (ok) adler = adler32_combine(adler, band[i].adler, (z_off_t)band[i].raw);
    }
    static const uint8_t sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    uint8_t ihdr[13] = {0}, srgb[1] = {0}, gama[4], chrm[32], zhead[2] = {0x78, 0x01}, ztail[4];
    put32(ihdr, (uint32_t)w);
    put32(ihdr + 4, (uint32_t)h);
    ihdr[8] = 8; /* bits a sample */
    ihdr[9] = 6; /* RGBA */
    put32(gama, 45455);
    static const uint32_t chrm_v[8] = {31270, 32900, 64000, 33000, 30000, 60000, 15000, 6000};
    for (int i = 0; i < 8; i++) put32(chrm + 4 * i, chrm_v[i]);
    put32(ztail, (uint32_t)adler);
    ok = ok && fwrite(sig, 1, 8, f) == 8 && png8_chunk(f, "IHDR", ihdr, 13, NULL, 0) &&
         png8_chunk(f, "gAMA", gama, 4, NULL, 0) && png8_chunk(f, "sRGB", srgb, 1, NULL, 0) &&
         png8_chunk(f, "cHRM", chrm, 32, NULL, 0);
    /* the zlib stream in one IDAT a band: the header before the first, the check value after the last */
    for (int i = 0; ok && i < bands; i++) {
        uint8_t *data = band[i].out;
        size_t n = band[i].size;
        if (i == bands - 1) { /* the room png8_deflate kept */
            memcpy(data + n, ztail, 4);
            n += 4;
        }
        ok = png8_chunk(f, "IDAT", i == 0 ? zhead : NULL, i == 0 ? 2 : 0, data, n);
    }
    ok = ok && png8_chunk(f, "IEND", NULL, 0, NULL, 0);
    mem_free_aligned(block);
    mem_free(j);
    return ok;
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
    int ok = png ? write_png8(ctx, t.f, rgba, w, h) : write_ppm(t.f, rgba, w, h);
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
    int ok = png ? write_png8(ctx, f, rgba, w, h) : write_ppm(f, rgba, w, h);
    ok &= !ferror(f);
    ok &= fclose(f) == 0;
    return ok ? RTRT_OK : ctx_fail(ctx, RTRT_ERR_IO, "cannot write the image to descriptor %d", fd);
}

rtrt_status rtrt_image_write_png16(rtrt_context *ctx, const char *path, int fd, const uint16_t *rgba, int w, int h)
{
    if (w < 1 || h < 1) return ctx_fail(ctx, RTRT_ERR_INVALID_ARGUMENT, "%s: empty image", path ? path : "standard output");
    if (!lazy_lib_ready(&png_lib)) /* before any file is made */
        return ctx_fail(ctx, RTRT_ERR_UNSUPPORTED, "%s: 16-bit PNG needs libpng (Debian libpng16-16), which cannot be loaded: %s",
                        path ? path : "standard output", png_lib.why);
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
