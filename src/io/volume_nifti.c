/* volume_nifti.c — NIfTI-1 and NIfTI-2 volumes (.nii, .nii.gz, .hdr/.img)
 * through the NIfTI-2 C library (libnifti2, which reads both versions); the
 * voxels are memory-mapped, or streamed slice by slice from gzip data
 * (volume_load.c). The fixed header fields are checked here first, because
 * the library prints to stderr on a bad header and multiplies the
 * dimensions without an overflow check. What the header says about the
 * voxels comes with the volume: scl_slope/scl_inter as its value scale, the
 * sform (else the qform, else the pixdims) as its voxel-to-world matrix in
 * RAS, and a 4th dimension as time steps. */
#include <math.h>
#include <nifti2_io.h>
#include <string.h>
#include <zlib.h>

#include "../par/context.h"
#include "../core/text.h"
#include "module_load.h"
#include "volume_load.h"

/* libnifti2 (and its libznz) are not linked but opened on the first NIfTI
 * file (their mapping cost every process start ~1 ms of CPU): the
 * library's functions below, typed from nifti2_io.h, by the SONAME CMake
 * read (lazy_lib_ready); the names are then macros for the slots. */
#ifndef RTRT_NIFTI2_SONAME
#define RTRT_NIFTI2_SONAME "libnifti2.so.2"
#endif
#define NIFTI_API_LIST(X) \
    X(nifti_datatype_string) X(nifti_image_free) X(nifti_image_read) X(nifti_set_debug_level) X(nifti_short_order)

static struct nifti_api {
    NIFTI_API_LIST(LAZY_LIB_SLOT)
} nifti_fn;
static const char *const nifti_names[] = {NIFTI_API_LIST(LAZY_LIB_NAME)};
static lazy_lib nifti_lib = LAZY_LIB(RTRT_NIFTI2_SONAME, nifti_names, nifti_fn);

#define nifti_datatype_string (*nifti_fn.nifti_datatype_string)
#define nifti_image_free (*nifti_fn.nifti_image_free)
#define nifti_image_read (*nifti_fn.nifti_image_read)
#define nifti_set_debug_level (*nifti_fn.nifti_set_debug_level)
#define nifti_short_order (*nifti_fn.nifti_short_order)

static int nifti_type(int dt, rtrt_voxel_type *t)
{
    switch (dt) {
    case DT_UINT8: *t = RTRT_VOXEL_U8; return 0;
    case DT_INT8: *t = RTRT_VOXEL_I8; return 0;
    case DT_UINT16: *t = RTRT_VOXEL_U16; return 0;
    case DT_INT16: *t = RTRT_VOXEL_I16; return 0;
    case DT_FLOAT32: *t = RTRT_VOXEL_F32; return 0;
    case DT_FLOAT64: *t = RTRT_VOXEL_F64; return 0;
    case DT_INT32: *t = RTRT_VOXEL_I32; return 0;
    case DT_UINT32: *t = RTRT_VOXEL_U32; return 0;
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

static uint64_t get_u(const uint8_t *p, int n, int swap)
{
    uint64_t v = 0;
    memcpy(&v, p, (size_t)n); /* little-endian host */
    if (swap) v = n == 2 ? __builtin_bswap16((uint16_t)v) : n == 4 ? __builtin_bswap32((uint32_t)v) : __builtin_bswap64(v);
    return v;
}

/* The NIfTI library prints to stderr on a bad header; check the fixed
 * fields first (zlib reads plain files too) so the user gets one clear line.
 * NIfTI-1 has a 348-byte header with 16-bit dimensions, NIfTI-2 a 540-byte
 * one with 64-bit dimensions. A .hdr may be the header of an ANALYZE-style
 * pair, which needs no magic: the suffix decides whether the magic is
 * required, not which reader runs. */
static rtrt_status nifti_precheck(rtrt_context *ctx, const char *path)
{
    rtrt_status st = RTRT_OK;
    gzFile gz = vload_gz_open(ctx, path, &st);
    if (!gz) return st;
    uint8_t h[540];
    int n = gzread(gz, h, sizeof h);
    gzclose(gz);
    if (n < 348) return ctx_fail(ctx, RTRT_ERR_PARSE, "%s: too short for a NIfTI header", path);
    int32_t size;
    memcpy(&size, h, 4);
    int swapped = size != 348 && size != 540;
    if (swapped) size = (int32_t)__builtin_bswap32((uint32_t)size);
    if (size == 540) {
        if (n < 540) return ctx_fail(ctx, RTRT_ERR_PARSE, "%s: too short for a NIfTI-2 header", path);
        if (memcmp(h + 4, "n+2", 4) != 0 && memcmp(h + 4, "ni2", 4) != 0)
            return ctx_fail(ctx, RTRT_ERR_PARSE, "%s: not a NIfTI-2 file (540-byte header without magic n+2)", path);
        int64_t dim0 = (int64_t)get_u(h + 16, 8, swapped);
        if (dim0 < 3 || dim0 > 7)
            return ctx_fail(ctx, RTRT_ERR_PARSE, "%s: header declares %lld dimensions, not a 3D volume", path, (long long)dim0);
        uint64_t count = 1;
        for (int i = 1; i <= dim0; i++) {
            int64_t di = (int64_t)get_u(h + 16 + 8 * i, 8, swapped);
            if (di < 1) return ctx_fail(ctx, RTRT_ERR_PARSE, "%s: dimension %d is %lld (must be at least 1)", path, i, (long long)di);
            if (di > (1ll << 48) || (count *= (uint64_t)di) > (1ull << 48))
                return ctx_fail(ctx, RTRT_ERR_PARSE, "%s: the dimensions multiply to more than 2^48 voxels", path);
        }
        int64_t vox_offset = (int64_t)get_u(h + 168, 8, swapped);
        if (vox_offset < 0 || vox_offset > (1ll << 48))
            return ctx_fail(ctx, RTRT_ERR_PARSE, "%s: voxel offset %lld is not a file position", path, (long long)vox_offset);
        return RTRT_OK;
    }
    int magic = memcmp(h + 344, "n+1", 4) == 0 || memcmp(h + 344, "ni1", 4) == 0;
    if (size != 348 || (!magic && !text_has_suffix(path, ".hdr")))
        return ctx_fail(ctx, RTRT_ERR_PARSE, "%s: not a NIfTI file (no 348-byte header with magic n+1, nor 540 with n+2)", path);
    int16_t dim0 = (int16_t)get_u(h + 40, 2, swapped);
    if (dim0 < 3 || dim0 > 7)
        return ctx_fail(ctx, RTRT_ERR_PARSE, "%s: header declares %d dimensions, not a 3D volume", path, dim0);
    /* the library multiplies every dimension (and the voxel size) into one
     * count: refuse what it cannot hold before it does */
    uint64_t count = 1;
    for (int i = 1; i <= dim0; i++) {
        int16_t di = (int16_t)get_u(h + 40 + 2 * i, 2, swapped);
        if (di < 1) return ctx_fail(ctx, RTRT_ERR_PARSE, "%s: dimension %d is %d (must be at least 1)", path, i, di);
        count *= (uint64_t)di; /* at most 2^48 * 2^15: cannot wrap */
        if (count > (1ull << 48))
            return ctx_fail(ctx, RTRT_ERR_PARSE, "%s: the dimensions multiply to more than 2^48 voxels", path);
    }
    uint32_t u = (uint32_t)get_u(h + 108, 4, swapped);
    float vox_offset;
    memcpy(&vox_offset, &u, 4);
    if (!(vox_offset >= 0.0f && vox_offset < 2147483647.0f))
        return ctx_fail(ctx, RTRT_ERR_PARSE, "%s: voxel offset %g is not a file position", path, (double)vox_offset);
    return RTRT_OK;
}

/* The voxel-to-world matrix: sform if its code says it is set, else the
 * qform, else the pixdims (NIfTI's "method 1", no translation). */
static void nifti_matrix(const nifti_image *nim, double m[16])
{
    const nifti_dmat44 *x = nim->sform_code > 0 ? &nim->sto_xyz : nim->qform_code > 0 ? &nim->qto_xyz : NULL;
    double sp[3] = {fabs(nim->dx), fabs(nim->dy), fabs(nim->dz)};
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 4; j++)
            m[4 * i + j] = x ? x->m[i][j] : i == j ? (i < 3 ? (sp[i] > 0 && isfinite(sp[i]) ? sp[i] : 1.0) : 1.0) : 0.0;
}

rtrt_status vload_nifti(rtrt_context *ctx, const char *path, int no_bricking, rtrt_volume **out)
{
    rtrt_status pre = nifti_precheck(ctx, path);
    if (pre) return pre;
    if (!lazy_lib_ready(&nifti_lib))
        return ctx_fail(ctx, RTRT_ERR_UNSUPPORTED, "%s: libnifti2 (%s, Debian libnifti2-2) cannot be loaded: %s", path,
                        RTRT_NIFTI2_SONAME, nifti_lib.why);
    nifti_set_debug_level(0);
    nifti_image *nim = nifti_image_read(path, 0);
    if (!nim) return ctx_fail(ctx, RTRT_ERR_PARSE, "%s: not a readable NIfTI header", path);
    rtrt_volume_desc d = {{(int)nim->nx, (int)nim->ny, (int)nim->nz},
                          RTRT_VOXEL_U8,
                          {(float)fabs(nim->dx), (float)fabs(nim->dy), (float)fabs(nim->dz)},
                          0,
                          no_bricking,
                          0,
                          nim->ndim >= 4 && nim->nt > 1 && nim->nt <= RTRT_MAX_TIME_STEPS ? (int)nim->nt : 1};
    rtrt_status st = RTRT_OK;
    /* whether dimensions 5..7 hold more than one sample (a flag, not their
     * product: the library's dimensions need not be the ones checked above) */
    int beyond = 0;
    for (int i = 5; i <= nim->ndim && i < 8; i++) beyond |= nim->dim[i] > 1;
    if (nifti_type(nim->datatype, &d.type)) {
        st = ctx_fail(ctx, RTRT_ERR_UNSUPPORTED,
                      "%s: NIfTI datatype %s is not supported (u8, i8, u16, i16, i32, u32, f32, f64 are)", path,
                      nifti_datatype_string(nim->datatype));
    } else if (nim->ndim < 3 || !side_ok((int)(nim->nx < INT32_MAX ? nim->nx : 0)) ||
               !side_ok((int)(nim->ny < INT32_MAX ? nim->ny : 0)) || !side_ok((int)(nim->nz < INT32_MAX ? nim->nz : 0))) {
        st = ctx_fail(ctx, RTRT_ERR_PARSE, "%s: dimensions %lldx%lldx%lld are not a 3D volume (each %d..%d)", path,
                      (long long)nim->nx, (long long)nim->ny, (long long)nim->nz, RTRT_MIN_VOLUME_SIDE, RTRT_MAX_VOLUME_SIDE);
    } else if (beyond) {
        st = ctx_fail(ctx, RTRT_ERR_UNSUPPORTED, "%s: %lld-D data (dimensions past time); rtrt reads 3-D volumes and 4-D time series",
                      path, (long long)nim->ndim);
    } else if (nim->ndim >= 4 && (nim->nt < 1 || nim->nt > RTRT_MAX_TIME_STEPS)) {
        st = ctx_fail(ctx, RTRT_ERR_PARSE, "%s: %lld time steps (1..%d allowed)", path, (long long)nim->nt, RTRT_MAX_TIME_STEPS);
    }
    double m[16];
    nifti_matrix(nim, m);
    rtrt_volume *v = NULL;
    if (!st) {
        for (int a = 0; a < 3; a++)
            if (!(d.spacing[a] > 0.0f) || !isfinite(d.spacing[a])) d.spacing[a] = 1.0f;
        int swap = nim->byteorder != nifti_short_order();
        uint64_t offset = (uint64_t)nim->iname_offset;
        if (text_has_suffix(nim->iname, ".gz"))
            st = load_gz_slices(ctx, path, nim->iname, offset, &d, swap, &v);
        else
            st = vload_mapped(ctx, nim->iname, &d, offset, 0, swap, &v);
    }
    /* scl_slope 0 (or not finite) means "not scaled" */
    if (!st && nim->scl_slope != 0.0 && isfinite(nim->scl_slope) && isfinite(nim->scl_inter) &&
        !(nim->scl_slope == 1.0 && nim->scl_inter == 0.0))
        st = rtrt_volume_set_value_scale(ctx, v, (float)nim->scl_slope, (float)nim->scl_inter);
    /* a matrix the library could not make sense of keeps the pixdims */
    if (!st && rtrt_volume_set_transform(ctx, v, m, RTRT_WORLD_RAS) != RTRT_OK) {
        double p[16] = {d.spacing[0], 0, 0, 0, 0, d.spacing[1], 0, 0, 0, 0, d.spacing[2], 0, 0, 0, 0, 1};
        st = rtrt_volume_set_transform(ctx, v, p, RTRT_WORLD_RAS);
    }
    if (st) {
        rtrt_volume_destroy(v);
        v = NULL;
    }
    *out = v;
    nifti_image_free(nim);
    return st;
}
