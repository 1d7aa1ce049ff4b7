/* image_exr.c — OpenEXR output through OpenEXR's C API (OpenEXRCore):
 * one scanline part, ZIP-compressed, holding linear RGBA (half or float)
 * and, when given, the depth AOV (depth.Z, float) and the normal AOV
 * (normal.X/Y/Z). The library converts float to half as it packs each
 * chunk, so rtrt hands it its float buffers as they are. Written to the
 * temporary name beside the target and renamed (image_tmp.h), as every
 * image is. Without OpenEXRCore at build time the calls say so. */
#include <stdio.h>
#include <string.h>

#include "../par/context.h"
#include "image_tmp.h"

#ifdef RTRT_HAVE_OPENEXR
#include <openexr.h>

#include "module_load.h"

int rtrt_exr_available(void) { return 1; }

/* OpenEXRCore is not linked but opened on the first EXR written (its
 * mapping cost every process start ~1 ms of CPU): the functions below,
 * typed from openexr.h, by the SONAME CMake read (lazy_lib_ready). The
 * names are then macros for the slots, so the code reads as the C API. */
#ifndef RTRT_OPENEXR_SONAME
#define RTRT_OPENEXR_SONAME "libOpenEXRCore-3_1.so.30"
#endif
#define EXR_API_LIST(X)                                                                                     \
    X(exr_add_channel) X(exr_add_part) X(exr_encoding_choose_default_routines) X(exr_encoding_destroy)      \
    X(exr_encoding_initialize) X(exr_encoding_run) X(exr_encoding_update) X(exr_finish)                      \
    X(exr_get_default_error_message) X(exr_get_scanlines_per_chunk) X(exr_get_user_data)                     \
    X(exr_initialize_required_attr_simple) X(exr_start_write) X(exr_write_header) X(exr_write_scanline_chunk_info)

static struct exr_api {
    EXR_API_LIST(LAZY_LIB_SLOT)
} exr_lib_fn;
static const char *const exr_names[] = {EXR_API_LIST(LAZY_LIB_NAME)};
static lazy_lib exr_lib = LAZY_LIB(RTRT_OPENEXR_SONAME, exr_names, exr_lib_fn);

#define exr_add_channel (*exr_lib_fn.exr_add_channel)
#define exr_add_part (*exr_lib_fn.exr_add_part)
#define exr_encoding_choose_default_routines (*exr_lib_fn.exr_encoding_choose_default_routines)
#define exr_encoding_destroy (*exr_lib_fn.exr_encoding_destroy)
#define exr_encoding_initialize (*exr_lib_fn.exr_encoding_initialize)
#define exr_encoding_run (*exr_lib_fn.exr_encoding_run)
#define exr_encoding_update (*exr_lib_fn.exr_encoding_update)
#define exr_finish (*exr_lib_fn.exr_finish)
#define exr_get_default_error_message (*exr_lib_fn.exr_get_default_error_message)
#define exr_get_scanlines_per_chunk (*exr_lib_fn.exr_get_scanlines_per_chunk)
#define exr_get_user_data (*exr_lib_fn.exr_get_user_data)
#define exr_initialize_required_attr_simple (*exr_lib_fn.exr_initialize_required_attr_simple)
#define exr_start_write (*exr_lib_fn.exr_start_write)
#define exr_write_header (*exr_lib_fn.exr_write_header)
#define exr_write_scanline_chunk_info (*exr_lib_fn.exr_write_scanline_chunk_info)

/* OpenEXR reports errors through a callback (its default prints them);
 * the first one of a write becomes the message of the context. */
typedef struct exr_err {
    char msg[512];
} exr_err;

static void exr_on_error(exr_const_context_t f, exr_result_t code, const char *msg)
{
    void *user = NULL;
    if (exr_get_user_data(f, &user) != EXR_ERR_SUCCESS || !user) return;
    exr_err *e = user;
    if (!e->msg[0]) snprintf(e->msg, sizeof e->msg, "%s", msg ? msg : exr_get_default_error_message(code));
}

/* One channel of the file and where its values come from in rtrt's buffers. */
typedef struct exr_chan {
    const char *name;
    const float *base; /* first value of this channel in a row-major buffer */
    int stride;        /* floats a pixel in that buffer */
    exr_pixel_type_t type;
} exr_chan;

static int chan_list(const rtrt_exr_desc *d, exr_chan *c)
{
    exr_pixel_type_t t = d->float32 ? EXR_PIXEL_FLOAT : EXR_PIXEL_HALF;
    int n = 0;
    static const char *const rgba[] = {"R", "G", "B", "A"};
    for (int k = 0; k < 4; k++) c[n++] = (exr_chan){rgba[k], d->rgba + k, 4, t};
    if (d->depth) c[n++] = (exr_chan){"depth.Z", d->depth, 1, EXR_PIXEL_FLOAT};
    static const char *const nrm[] = {"normal.X", "normal.Y", "normal.Z"};
    if (d->normal)
        for (int k = 0; k < 3; k++) c[n++] = (exr_chan){nrm[k], d->normal + k, 3, t};
    return n;
}

/* Points each channel of the encoder at the rows of the chunk it encodes. */
static int bind_chunk(exr_encode_pipeline_t *enc, const exr_chan *c, int nc, int width)
{
    for (int i = 0; i < enc->channel_count; i++) {
        exr_coding_channel_info_t *ch = &enc->channels[i];
        const exr_chan *src = NULL;
        for (int k = 0; k < nc && !src; k++)
            if (strcmp(c[k].name, ch->channel_name) == 0) src = &c[k];
        if (!src) return 0;
        ch->user_data_type = EXR_PIXEL_FLOAT;
        ch->user_bytes_per_element = sizeof(float);
        ch->user_pixel_stride = src->stride * (int)sizeof(float);
        ch->user_line_stride = src->stride * (int)sizeof(float) * width;
        ch->encode_from_ptr = (const uint8_t *)(src->base + (size_t)src->stride * width * (size_t)enc->chunk.start_y);
    }
    return 1;
}

static exr_result_t write_parts(exr_context_t f, const rtrt_exr_desc *d)
{
    exr_chan c[8];
    int nc = chan_list(d, c), part = 0;
    exr_result_t rv = exr_add_part(f, "rtrt", EXR_STORAGE_SCANLINE, &part);
    if (!rv) rv = exr_initialize_required_attr_simple(f, part, d->width, d->height, EXR_COMPRESSION_ZIP);
    for (int k = 0; k < nc && !rv; k++)
        rv = exr_add_channel(f, part, c[k].name, c[k].type, /* the lossy codecs' hint: colour is seen logarithmically */
                             !c[k].name[1] && strchr("RGB", c[k].name[0]) ? EXR_PERCEPTUALLY_LOGARITHMIC
                                                                         : EXR_PERCEPTUALLY_LINEAR, 1, 1);
    if (!rv) rv = exr_write_header(f);
    int32_t lines = 0;
    if (!rv) rv = exr_get_scanlines_per_chunk(f, part, &lines);
    exr_encode_pipeline_t enc = EXR_ENCODE_PIPELINE_INITIALIZER;
    int started = 0;
    for (int y = 0; y < d->height && !rv; y += lines) {
        exr_chunk_info_t ci;
        rv = exr_write_scanline_chunk_info(f, part, y, &ci);
        if (rv) break;
        rv = started ? exr_encoding_update(f, part, &ci, &enc) : exr_encoding_initialize(f, part, &ci, &enc);
        if (rv) break;
        if (!bind_chunk(&enc, c, nc, d->width)) {
            rv = EXR_ERR_INVALID_ARGUMENT;
            break;
        }
        if (!started) rv = exr_encoding_choose_default_routines(f, part, &enc);
        started = 1;
        if (!rv) rv = exr_encoding_run(f, part, &enc);
    }
    if (started) exr_encoding_destroy(f, &enc);
    return rv;
}

rtrt_status rtrt_image_write_exr(rtrt_context *ctx, const char *path, const rtrt_exr_desc *caller)
{
    rtrt_exr_desc local; /* the fields the caller's header has (rtrt.h: how the API grows) */
    const rtrt_exr_desc *d = caller ? CTX_DESC(ctx, CTX_DESC_EXR, caller, local) : NULL;
    if (!d || !d->rgba || d->width < 1 || d->height < 1 || d->width > RTRT_MAX_IMAGE_SIDE ||
        d->height > RTRT_MAX_IMAGE_SIDE)
        return ctx_fail(ctx, RTRT_ERR_INVALID_ARGUMENT, "%s: an EXR needs an RGBA buffer and a size of 1..%d", path,
                        RTRT_MAX_IMAGE_SIDE);
    if (!lazy_lib_ready(&exr_lib))
        return ctx_fail(ctx, RTRT_ERR_UNSUPPORTED, "%s: OpenEXR (%s, Debian libopenexr-3-1-30) cannot be loaded: %s", path,
                        RTRT_OPENEXR_SONAME, exr_lib.why);
    char tmp[4096];
    rtrt_status st = image_tmp_path(ctx, path, tmp, sizeof tmp);
    if (st) return st;
    exr_err err = {{0}};
    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    init.error_handler_fn = exr_on_error;
    init.user_data = &err;
    exr_context_t f = NULL;
    exr_result_t rv = exr_start_write(&f, tmp, EXR_WRITE_FILE_DIRECTLY, &init);
    if (!rv) rv = write_parts(f, d);
    /* finish writes the chunk offset table: a failure there fails the file */
    exr_result_t fin = f ? exr_finish(&f) : EXR_ERR_SUCCESS;
    if (!rv) rv = fin;
    if (rv) {
        remove(tmp);
        return ctx_fail(ctx, RTRT_ERR_IO, "%s: cannot write OpenEXR: %s", path,
                        err.msg[0] ? err.msg : exr_get_default_error_message(rv));
    }
    return image_tmp_commit(ctx, path, tmp, 1);
}

#else /* no OpenEXRCore in this build */

int rtrt_exr_available(void) { return 0; }

rtrt_status rtrt_image_write_exr(rtrt_context *ctx, const char *path, const rtrt_exr_desc *d)
{
    (void)d;
    return ctx_fail(ctx, RTRT_ERR_UNSUPPORTED,
                    "%s: this rtrt was built without OpenEXR (Debian: libopenexr-dev, then rebuild)", path);
}

#endif
