/* volume_nifti.c — NIfTI-1 volumes (.nii, .nii.gz, .hdr/.img) through the
 * NIfTI C library, which reads the header; the voxels are memory-mapped, or
 * streamed slice by slice from gzip data (volume_load.c). The fixed header
 * fields are checked here first, because the library prints to stderr on a
 * bad header and multiplies the dimensions without an overflow check. */
#include <math.h>
#include <nifti1_io.h>
#include <string.h>
#include <zlib.h>

#include "../par/context.h"
#include "../core/text.h"
#include "volume_load.h"

static int nifti_type(int dt, rtrt_voxel_type *t)
{
    switch (dt) {
    case DT_UINT8: *t = RTRT_VOXEL_U8; return 0;
    case DT_INT8: *t = RTRT_VOXEL_I8; return 0;
    case DT_UINT16: *t = RTRT_VOXEL_U16; return 0;
    case DT_INT16: *t = RTRT_VOXEL_I16; return 0;
    case DT_FLOAT32: *t = RTRT_VOXEL_F32; return 0;
    }
    return -1;
}



static rtrt_status load_gz_slices(rtrt_context *ctx, const char *path, const char *data_path, uint64_t offset,
                                  const rtrt_volume_desc *desc, int swap, rtrt_volume **out)
{
    rtrt_status st = RTRT_OK;
    gzFile gz = vload_gz_open(ctx, data_path, &st);
    if (!gz) return st;
    return vload_gz_stream(ctx, path, gz, offset, desc, swap, out);
}

static int side_ok(int n) { return n >= RTRT_MIN_VOLUME_SIDE && n <= RTRT_MAX_VOLUME_SIDE; }

/* The NIfTI library prints to stderr on a bad header; check the fixed
 * fields first (zlib reads plain files too) so the user gets one clear line.
 * A .hdr may be the header of an ANALYZE-style pair, which needs no magic:
 * the suffix decides whether the magic is required, not which reader runs. */
static rtrt_status nifti_precheck(rtrt_context *ctx, const char *path)
{
    rtrt_status st = RTRT_OK;
    gzFile gz = vload_gz_open(ctx, path, &st);
    if (!gz) return st;
    uint8_t h[348];
    int n = gzread(gz, h, sizeof h);
    gzclose(gz);
    if (n != (int)sizeof h) return ctx_fail(ctx, RTRT_ERR_PARSE, "%s: too short for a NIfTI-1 header", path);
    int32_t size;
    int16_t dim0;
    memcpy(&size, h, 4);
    memcpy(&dim0, h + 40, 2);
    int swapped = size != 348;
    if (swapped) {
        size = (int32_t)__builtin_bswap32((uint32_t)size);
        dim0 = (int16_t)__builtin_bswap16((uint16_t)dim0);
    }
    int magic = memcmp(h + 344, "n+1", 4) == 0 || memcmp(h + 344, "ni1", 4) == 0;
    if (size != 348 || (!magic && !text_has_suffix(path, ".hdr")))
        return ctx_fail(ctx, RTRT_ERR_PARSE, "%s: not a NIfTI-1 file (no 348-byte header with magic n+1)", path);
    if (dim0 < 3 || dim0 > 7)
        return ctx_fail(ctx, RTRT_ERR_PARSE, "%s: header declares %d dimensions, not a 3D volume", path, dim0);
    /* the library multiplies every dimension (and the voxel size) into one
     * count: refuse what it cannot hold before it does */
    uint64_t count = 1;
    for (int i = 1; i <= dim0; i++) {
        int16_t di;
        memcpy(&di, h + 40 + 2 * i, 2);
        if (swapped) di = (int16_t)__builtin_bswap16((uint16_t)di);
        if (di < 1) return ctx_fail(ctx, RTRT_ERR_PARSE, "%s: dimension %d is %d (must be at least 1)", path, i, di);
        count *= (uint64_t)di; /* at most 2^48 * 2^15: cannot wrap */
        if (count > (1ull << 48))
            return ctx_fail(ctx, RTRT_ERR_PARSE, "%s: the dimensions multiply to more than 2^48 voxels", path);
    }
    float vox_offset;
    memcpy(&vox_offset, h + 108, 4);
    if (swapped) {
        uint32_t u;
        memcpy(&u, &vox_offset, 4);
        u = __builtin_bswap32(u);
        memcpy(&vox_offset, &u, 4);
    }
    if (!(vox_offset >= 0.0f && vox_offset < 2147483647.0f))
        return ctx_fail(ctx, RTRT_ERR_PARSE, "%s: voxel offset %g is not a file position", path, (double)vox_offset);
    return RTRT_OK;
}

rtrt_status vload_nifti(rtrt_context *ctx, const char *path, int no_bricking, rtrt_volume **out)
{
    rtrt_status pre = nifti_precheck(ctx, path);
    if (pre) return pre;
    nifti_set_debug_level(0);
    nifti_image *nim = nifti_image_read(path, 0);
    if (!nim) return ctx_fail(ctx, RTRT_ERR_PARSE, "%s: not a readable NIfTI-1 header", path);
    rtrt_volume_desc d = {{nim->nx, nim->ny, nim->nz}, RTRT_VOXEL_U8, {fabsf(nim->dx), fabsf(nim->dy), fabsf(nim->dz)},
                          0, no_bricking, 0};
    rtrt_status st;
    if (nifti_type(nim->datatype, &d.type)) {
        st = ctx_fail(ctx, RTRT_ERR_UNSUPPORTED, "%s: NIfTI datatype %s is not supported (u8, i8, u16, i16, f32 are)",
                      path, nifti_datatype_string(nim->datatype));
    } else if (nim->ndim < 3 || !side_ok(nim->nx) || !side_ok(nim->ny) || !side_ok(nim->nz)) {
        st = ctx_fail(ctx, RTRT_ERR_PARSE, "%s: dimensions %dx%dx%d are not a 3D volume (each %d..%d)", path, nim->nx,
                      nim->ny, nim->nz, RTRT_MIN_VOLUME_SIDE, RTRT_MAX_VOLUME_SIDE);
    } else {
        for (int a = 0; a < 3; a++)
            if (!(d.spacing[a] > 0.0f) || !isfinite(d.spacing[a])) d.spacing[a] = 1.0f;
        int swap = nim->byteorder != nifti_short_order();
        uint64_t offset = (uint64_t)nim->iname_offset;
        if (text_has_suffix(nim->iname, ".gz"))
            st = load_gz_slices(ctx, path, nim->iname, offset, &d, swap, out);
        else
            st = vload_mapped(ctx, nim->iname, &d, offset, 0, swap, out);
    }
    nifti_image_free(nim);
    return st;
}

