/* volume_nrrd.c — NRRD volumes (.nrrd, .nhdr with detached data) through
 * teem. teem reads the header and leaves the data file open at the voxels;
 * raw and gzip data are then mapped or streamed into bricks (volume_load.c),
 * so the array is never held twice. Every other layout (ascii, hex, bzip2,
 * skips, several data files, types rtrt converts) takes teem's full read.
 *
 * Hostile files: the magic line is checked before teem sees the file, and a
 * data file must be able to hold the voxels its header claims before teem
 * allocates them. */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <teem/nrrd.h>
#include <unistd.h>
#include <zlib.h>

/* the volume-building entry points: a fully read NRRD goes into bricks from
 * teem's array, without the public create's extra copy */
#include "../volume/volume.h"
#include "../par/context.h"
#include "../core/memory.h"
#include "../core/open_regular.h"
#include "module_load.h"
#include "volume_load.h"

/* ---- teem, opened on the first NRRD file ----
 *
 * No code links libteem: mapping and relocating it (2.8 MB, and the libbz2
 * it brings) cost every process ~3 ms of CPU at start, and most never read
 * a NRRD. What this file uses of it — functions and data alike — is looked
 * up once (lazy_lib_ready) by the SONAME CMake read from the library, each slot typed from
 * teem's own declaration. The names are then macros for the slots, so the
 * code below reads as teem's API. */
#ifndef RTRT_TEEM_SONAME
#define RTRT_TEEM_SONAME "libteem.so.2"
#endif
#define TEEM_API_LIST(X)                                                                                  \
    X(airEnumStr) X(airMyEndian) X(biffGetDone) X(nrrdBiffKey) X(nrrdIoStateNew) X(nrrdIoStateNix)       \
    X(nrrdLoad) X(nrrdNew) X(nrrdNuke) X(nrrdSpaceVecNorm) X(nrrdType) X(nrrdTypeSize) X(nrrdEncodingRaw) \
    X(nrrdEncodingAscii) X(nrrdEncodingHex) X(nrrdEncodingGzip)

static struct teem_api {
    TEEM_API_LIST(LAZY_LIB_SLOT)
} teem;
static const char *const teem_names[] = {TEEM_API_LIST(LAZY_LIB_NAME)};
static lazy_lib teem_lib = LAZY_LIB(RTRT_TEEM_SONAME, teem_names, teem);

/* from here on, teem's names are its slots: a function through its pointer,
 * a variable through its address */
#define airEnumStr (*teem.airEnumStr)
#define airMyEndian (*teem.airMyEndian)
#define biffGetDone (*teem.biffGetDone)
#define nrrdBiffKey (*teem.nrrdBiffKey)
#define nrrdIoStateNew (*teem.nrrdIoStateNew)
#define nrrdIoStateNix (*teem.nrrdIoStateNix)
#define nrrdLoad (*teem.nrrdLoad)
#define nrrdNew (*teem.nrrdNew)
#define nrrdNuke (*teem.nrrdNuke)
#define nrrdSpaceVecNorm (*teem.nrrdSpaceVecNorm)
#define nrrdType (*teem.nrrdType)
#define nrrdTypeSize (*teem.nrrdTypeSize)
#define nrrdEncodingRaw (*teem.nrrdEncodingRaw)
#define nrrdEncodingAscii (*teem.nrrdEncodingAscii)
#define nrrdEncodingHex (*teem.nrrdEncodingHex)
#define nrrdEncodingGzip (*teem.nrrdEncodingGzip)

/* teem leaks its parse state on some malformed magic lines (found by
 * fuzzing: "NRRD000nan4"); the magic is one fixed line, checked here. */
static rtrt_status nrrd_check_magic(rtrt_context *ctx, const char *path)
{
    const char *why = NULL;
    int pfd = io_open_regular(path, &why, NULL);
    if (pfd < 0) return ctx_fail(ctx, RTRT_ERR_IO, "%s: cannot open: %s", path, why);
    char magic[10] = {0};
    ssize_t got = read(pfd, magic, 9);
    close(pfd);
    if (got < 9 || memcmp(magic, "NRRD000", 7) != 0 || magic[7] < '1' || magic[7] > '5' ||
        (magic[8] != '\n' && magic[8] != '\r'))
        return ctx_fail(ctx, RTRT_ERR_PARSE, "%s: not a NRRD file (no NRRD0001..NRRD0005 magic line)", path);
    return RTRT_OK;
}

/* Why teem refused the file. Its messages run from the outermost call
 * inward; the last line says what was wrong. Its "[nrrd] function: "
 * prefix is dropped. */
static rtrt_status nrrd_fail(rtrt_context *ctx, const char *path)
{
    char *err = biffGetDone(NRRD);
    const char *why = "unknown error";
    if (err) {
        size_t len = strlen(err);
        while (len && err[len - 1] == '\n') err[--len] = '\0';
        char *last = strrchr(err, '\n');
        why = last ? last + 1 : err;
        const char *colon = strstr(why, ": ");
        if (colon && colon[2]) why = colon + 2;
    }
    rtrt_status st = ctx_fail(ctx, RTRT_ERR_PARSE, "%s: cannot read NRRD: %s", path, why);
    mem_free(err);
    return st;
}

/* The volume a NRRD header describes: voxel type, sizes, spacing (from
 * the space directions when the header gives no spacings); a 4th axis
 * after the three spatial ones is time (d->steps). *convert stays for a
 * type rtrt would have to convert (none, now: int, uint and double are
 * voxel types of their own). */
static rtrt_status nrrd_desc(rtrt_context *ctx, const char *path, const Nrrd *n, int no_bricking,
                             rtrt_volume_desc *d, int *convert)
{
    *d = (rtrt_volume_desc){{0, 0, 0}, RTRT_VOXEL_U8, {1, 1, 1}, 0, no_bricking, 0, 1};
    *convert = 0;
    switch (n->type) {
    case nrrdTypeUChar: d->type = RTRT_VOXEL_U8; break;
    case nrrdTypeChar: d->type = RTRT_VOXEL_I8; break;
    case nrrdTypeUShort: d->type = RTRT_VOXEL_U16; break;
    case nrrdTypeShort: d->type = RTRT_VOXEL_I16; break;
    case nrrdTypeFloat: d->type = RTRT_VOXEL_F32; break;
    case nrrdTypeInt: d->type = RTRT_VOXEL_I32; break;
    case nrrdTypeUInt: d->type = RTRT_VOXEL_U32; break;
    case nrrdTypeDouble: d->type = RTRT_VOXEL_F64; break;
    default:
        return ctx_fail(ctx, RTRT_ERR_UNSUPPORTED, "%s: NRRD type %s is not supported", path, airEnumStr(nrrdType, n->type));
    }
    if (n->dim != 3 && n->dim != 4)
        return ctx_fail(ctx, RTRT_ERR_PARSE, "%s: NRRD has %u dimensions; a volume needs 3 (or 4: a time series)", path, n->dim);
    if (n->dim == 4) {
        /* the time axis is the slowest one; a non-spatial first axis is
         * interleaved components (RGB, vectors), which rtrt does not show */
        if (n->spaceDim > 0 && (isnan(n->axis[0].spaceDirection[0]) || !isnan(n->axis[3].spaceDirection[0])))
            return ctx_fail(ctx, RTRT_ERR_UNSUPPORTED,
                            "%s: 4-D NRRD whose non-spatial axis is not the last; rtrt reads 3 spatial axes then time", path);
        size_t nt = n->axis[3].size;
        if (nt < 1 || nt > RTRT_MAX_TIME_STEPS)
            return ctx_fail(ctx, RTRT_ERR_PARSE, "%s: %zu time steps (1..%d allowed)", path, nt, RTRT_MAX_TIME_STEPS);
        d->steps = (int)nt;
    }
    for (int a = 0; a < 3; a++) {
        size_t sz = n->axis[a].size;
        if (sz < RTRT_MIN_VOLUME_SIDE || sz > RTRT_MAX_VOLUME_SIDE)
            return ctx_fail(ctx, RTRT_ERR_PARSE, "%s: axis %d has %zu samples (%d..%d allowed)", path, a, sz,
                            RTRT_MIN_VOLUME_SIDE, RTRT_MAX_VOLUME_SIDE);
        d->dims[a] = (int)sz;
        double sp = n->axis[a].spacing;
        if (!(sp > 0.0) || !isfinite(sp)) {
            sp = n->spaceDim > 0 ? nrrdSpaceVecNorm(n->spaceDim, n->axis[a].spaceDirection) : 1.0;
            if (!(sp > 0.0) || !isfinite(sp)) sp = 1.0;
        }
        d->spacing[a] = (float)sp;
    }
    return RTRT_OK;
}

/* The header's `space directions` and `space origin` as the volume's
 * voxel-to-world matrix (3-D spaces only; without them the spacing stays). */
static rtrt_status nrrd_orient(rtrt_context *ctx, const Nrrd *n, rtrt_volume *v)
{
    if (n->spaceDim != 3) return RTRT_OK;
    double m[16] = {0};
    m[15] = 1.0;
    for (int a = 0; a < 3; a++)
        for (int i = 0; i < 3; i++) {
            double e = n->axis[a].spaceDirection[i];
            if (!isfinite(e)) return RTRT_OK;
            m[4 * i + a] = e;
        }
    for (int i = 0; i < 3; i++) m[4 * i + 3] = isfinite(n->spaceOrigin[i]) ? n->spaceOrigin[i] : 0.0;
    rtrt_world_space space = RTRT_WORLD_UNKNOWN;
    switch (n->space) {
    case nrrdSpaceRightAnteriorSuperior:
    case nrrdSpaceRightAnteriorSuperiorTime: space = RTRT_WORLD_RAS; break;
    case nrrdSpaceLeftPosteriorSuperior:
    case nrrdSpaceLeftPosteriorSuperiorTime:
    case nrrdSpaceScannerXYZ:
    case nrrdSpaceScannerXYZTime: space = RTRT_WORLD_LPS; break;
    default: break;
    }
    if (n->space == nrrdSpaceLeftAnteriorSuperior || n->space == nrrdSpaceLeftAnteriorSuperiorTime) {
        /* LAS: flip x into RAS */
        for (int j = 0; j < 4; j++) m[j] = -m[j];
        space = RTRT_WORLD_RAS;
    }
    /* a singular matrix is the header's mistake: keep the spacing, as before */
    (void)rtrt_volume_set_transform(ctx, v, m, space);
    return RTRT_OK;
}

/* Whether the data file teem opened (fd, at off) can hold `need` bytes in
 * `encoding`; text encodings take at least a byte a value (ascii) or two a
 * byte (hex), so a tiny file cannot make teem allocate a huge array. */
static rtrt_status nrrd_check_data(rtrt_context *ctx, const char *path, int fd, long off, const NrrdEncoding *enc, uint64_t count,
                                   uint64_t need)
{
    struct stat sb;
    if (fstat(fd, &sb) != 0 || !S_ISREG(sb.st_mode))
        return ctx_fail(ctx, RTRT_ERR_IO, "%s: the NRRD data file is not a regular file", path);
    uint64_t avail = off >= 0 && (uint64_t)off <= (uint64_t)sb.st_size ? (uint64_t)sb.st_size - (uint64_t)off : 0;
    uint64_t least = enc == nrrdEncodingAscii ? count : enc == nrrdEncodingHex ? 2 * need : 0;
    if (avail < least)
        return ctx_fail(ctx, RTRT_ERR_PARSE, "%s: %llu voxels cannot fit in the %llu bytes of %s data", path,
                        (unsigned long long)count, (unsigned long long)avail, enc->name);
    if (enc == nrrdEncodingGzip) {
        /* zlib would read a plain file as it is: gzip data must say so */
        uint8_t magic[2];
        if (pread(fd, magic, 2, off) != 2 || magic[0] != 0x1f || magic[1] != 0x8b)
            return ctx_fail(ctx, RTRT_ERR_PARSE, "%s: the NRRD's data is not gzip data (encoding: gzip)", path);
    }
    return RTRT_OK;
}

/* Whether the voxels teem left open can go straight into bricks: one data
 * file, raw or gzip, nothing to skip, a type rtrt stores as it is. */
static int nrrd_streamable(const NrrdIoState *nio, int convert)
{
    return !convert && nio->dataFile && nio->lineSkip == 0 && nio->byteSkip == 0 &&
           (!nio->dataFNArr || nio->dataFNArr->len <= 1) &&
           (nio->encoding == nrrdEncodingRaw || nio->encoding == nrrdEncodingGzip);
}

/* Raw data mapped, gzip data streamed, from where teem left the data file. */
static rtrt_status nrrd_stream(rtrt_context *ctx, const char *path, const NrrdIoState *nio, const rtrt_volume_desc *d,
                               rtrt_volume **out)
{
    int fd = fileno(nio->dataFile);
    long off = ftell(nio->dataFile);
    int swap = rtrt_voxel_type_size(d->type) > 1 && nio->endian != airMyEndian();
    if (nio->encoding == nrrdEncodingRaw) return vload_mapped_fd(ctx, path, fd, d, (uint64_t)off, 0, swap, out);
    int gfd = dup(fd);
    gzFile gz = gfd >= 0 && lseek(gfd, off, SEEK_SET) == off ? gzdopen(gfd, "rb") : NULL;
    if (!gz) {
        if (gfd >= 0) close(gfd);
        return ctx_fail(ctx, RTRT_ERR_IO, "%s: cannot read the gzip data", path);
    }
    return vload_gz_stream(ctx, path, gz, 0, d, swap, out);
}

/* teem's array into bricks (every step of a series). */
static rtrt_status nrrd_store_array(rtrt_context *ctx, const Nrrd *n, const rtrt_volume_desc *d, int convert,
                                    rtrt_volume **out)
{
    (void)convert;
    return rtrt_volume_create(ctx, d, n->data, out);
}

/* Every layout the streaming path does not take: teem reads it all. */
static rtrt_status nrrd_read_whole(rtrt_context *ctx, const char *path, int no_bricking, rtrt_volume **out)
{
    Nrrd *n = nrrdNew();
    rtrt_volume_desc d;
    int convert = 0;
    rtrt_status st = nrrdLoad(n, path, NULL) ? nrrd_fail(ctx, path) : nrrd_desc(ctx, path, n, no_bricking, &d, &convert);
    if (!st) st = nrrd_store_array(ctx, n, &d, convert, out);
    if (!st) nrrd_orient(ctx, n, *out);
    nrrdNuke(n);
    return st;
}

rtrt_status vload_nrrd(rtrt_context *ctx, const char *path, int no_bricking, rtrt_volume **out)
{
    rtrt_status st = nrrd_check_magic(ctx, path);
    if (st) return st;
    if (!lazy_lib_ready(&teem_lib))
        return ctx_fail(ctx, RTRT_ERR_UNSUPPORTED, "%s: teem (%s, Debian libteem2) cannot be loaded: %s", path,
                        RTRT_TEEM_SONAME, teem_lib.why);
    /* the header first, the data file left open at the voxels */
    Nrrd *n = nrrdNew();
    NrrdIoState *nio = nrrdIoStateNew();
    nio->skipData = 1;
    nio->keepNrrdDataFileOpen = 1;
    rtrt_volume_desc d;
    int convert = 0, streamed = 0, loaded = nrrdLoad(n, path, nio) == 0;
    st = loaded ? nrrd_desc(ctx, path, n, no_bricking, &d, &convert) : nrrd_fail(ctx, path);
    if (!st && nio->dataFile)
        st = nrrd_check_data(ctx, path, fileno(nio->dataFile), ftell(nio->dataFile), nio->encoding,
                             (uint64_t)d.dims[0] * d.dims[1] * d.dims[2] * (uint64_t)d.steps,
                             (uint64_t)d.dims[0] * d.dims[1] * d.dims[2] * (uint64_t)d.steps * nrrdTypeSize[n->type]);
    if (!st && nrrd_streamable(nio, convert)) {
        st = nrrd_stream(ctx, path, nio, &d, out);
        if (!st) nrrd_orient(ctx, n, *out);
        streamed = 1;
    }
    if (loaded && nio->dataFile) fclose(nio->dataFile); /* only a loaded header hands us the data file */
    nio->dataFile = NULL;
    nrrdNuke(n);
    nrrdIoStateNix(nio);
    return st || streamed ? st : nrrd_read_whole(ctx, path, no_bricking, out);
}
