/* volume_load.c — reading volumes: raw (memory-mapped), NIfTI-1 through the
 * NIfTI C library (header; the voxels are memory-mapped, or streamed slice
 * by slice from .nii.gz through zlib), NRRD through teem. Voxels go straight
 * into bricks: the file's layout is never held twice.
 *
 * Hostile files: every input and data file must be a regular file (not a
 * directory, /dev/zero or a FIFO); a volume is allocated only once the file
 * is known to hold its voxels: mapped data by the file's size, gzip data by
 * decompressing it once to count (a 53-byte file claiming gigabytes fails at
 * its end of stream, having allocated nothing). */
#include <errno.h>
#include <fcntl.h>
#include <nifti1_io.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <teem/nrrd.h>
#include <unistd.h>
#include <zlib.h>

#include "../volume/volume.h"
#include "../core/memory.h"
#include "../core/text.h"
#include "../core/open_regular.h"

static int host_big_endian(void)
{
    const uint16_t one = 1;
    return *(const uint8_t *)&one == 0;
}

static uint64_t voxel_bytes(const rtrt_volume_desc *d)
{
    return (uint64_t)d->dims[0] * (uint64_t)d->dims[1] * (uint64_t)d->dims[2] * rtrt_voxel_type_size(d->type);
}

/* Maps [offset, offset + bytes) of the open file fd (named path in
 * messages) and bricks it into a new volume. fd stays open. */
static rtrt_status load_mapped_fd(rtrt_context *ctx, const char *path, int fd, const rtrt_volume_desc *desc,
                                  uint64_t offset, int exact_size, int swap, rtrt_volume **out)
{
    uint64_t need = voxel_bytes(desc);
    struct stat sb;
    if (fstat(fd, &sb) != 0 || !S_ISREG(sb.st_mode)) return ctx_fail(ctx, RTRT_ERR_IO, "%s: not a regular file", path);
    uint64_t size = (uint64_t)sb.st_size;
    /* offset past the end is short data too (and offset + need must not wrap) */
    if (offset > size || (exact_size ? size - offset != need : size - offset < need))
        return ctx_fail(ctx, RTRT_ERR_PARSE,
                        "%s: file has %llu bytes, but %dx%dx%d %s voxels%s need %s%llu", path,
                        (unsigned long long)size, desc->dims[0], desc->dims[1], desc->dims[2],
                        rtrt_voxel_type_name(desc->type), offset ? " after the header" : "", exact_size ? "" : "at least ",
                        (unsigned long long)(offset + need));
    rtrt_volume *v;
    rtrt_status st = volume_alloc(ctx, desc, &v);
    if (st) return st;
    /* map from the page holding the first voxel */
    long page = sysconf(_SC_PAGESIZE);
    uint64_t start = offset / (uint64_t)page * (uint64_t)page;
    size_t len = (size_t)(offset + need - start);
    void *map = mmap(NULL, len, PROT_READ, MAP_PRIVATE, fd, (off_t)start);
    if (map == MAP_FAILED) {
        rtrt_volume_destroy(v);
        return ctx_fail(ctx, RTRT_ERR_IO, "%s: cannot map: %s", path, strerror(errno));
    }
    madvise(map, len, MADV_SEQUENTIAL);
    /* brick about 64 MB of slices at a time, then drop those file pages from
     * this process, so the file and the bricks are never both resident */
    const uint8_t *voxels = (const uint8_t *)map + (offset - start);
    size_t slice = (size_t)desc->dims[0] * desc->dims[1] * rtrt_voxel_type_size(desc->type);
    int step = (int)((64u << 20) / slice);
    if (step < 1) step = 1;
    for (int z = 0; z < desc->dims[2] && !st; z += step) {
        int z1 = z + step < desc->dims[2] ? z + step : desc->dims[2];
        st = volume_store_slices(ctx, v, voxels + (size_t)z * slice, z, z1, swap);
        uintptr_t a = ((uintptr_t)(voxels + (size_t)z * slice)) / (uintptr_t)page * (uintptr_t)page;
        uintptr_t b = ((uintptr_t)(voxels + (size_t)z1 * slice)) / (uintptr_t)page * (uintptr_t)page;
        if (b > a) madvise((void *)a, b - a, MADV_DONTNEED);
    }
    munmap(map, len);
    if (!st) st = volume_finish(ctx, v);
    if (st) {
        rtrt_volume_destroy(v);
        return st;
    }
    *out = v;
    return RTRT_OK;
}

static rtrt_status load_mapped(rtrt_context *ctx, const char *path, const rtrt_volume_desc *desc, uint64_t offset,
                               int exact_size, int swap, rtrt_volume **out)
{
    const char *why = NULL;
    int fd = io_open_regular(path, &why, NULL);
    if (fd < 0) return ctx_fail(ctx, RTRT_ERR_IO, "%s: cannot open: %s", path, why);
    rtrt_status st = load_mapped_fd(ctx, path, fd, desc, offset, exact_size, swap, out);
    close(fd);
    return st;
}

rtrt_status rtrt_volume_load_raw(rtrt_context *ctx, const char *path, const rtrt_volume_desc *desc, rtrt_volume **out)
{
    *out = NULL;
    for (int a = 0; a < 3; a++)
        if (desc->dims[a] < 2 || desc->dims[a] > 65536)
            return ctx_fail(ctx, RTRT_ERR_INVALID_ARGUMENT, "%s: dimensions %dx%dx%d: each must be 2..65536", path,
                            desc->dims[0], desc->dims[1], desc->dims[2]);
    if (rtrt_voxel_type_size(desc->type) == 0) return ctx_fail(ctx, RTRT_ERR_INVALID_ARGUMENT, "%s: unknown voxel type", path);
    int swap = rtrt_voxel_type_size(desc->type) > 1 && (desc->big_endian != 0) != host_big_endian();
    return load_mapped(ctx, path, desc, desc->header_bytes, 1, swap, out);
}

/* ---- NIfTI-1 ---- */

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

/* Reads and discards up to want bytes of gz; the count it got. */
static uint64_t gz_skim(gzFile gz, uint64_t want)
{
    static _Thread_local uint8_t scratch[1u << 16];
    uint64_t got = 0;
    while (got < want) {
        uint64_t left = want - got;
        int n = gzread(gz, scratch, (unsigned)(left < sizeof scratch ? left : sizeof scratch));
        if (n <= 0) break;
        got += (uint64_t)n;
    }
    return got;
}

/* Streams slices from gz (positioned at the first voxel, `skip` bytes into
 * its decompressed stream) into bricks: one slice buffer, never the whole
 * decoded array. The stream is first decompressed once to count that it
 * holds every voxel, then rewound: the volume (zeroed, so it is touched) is
 * allocated only for data that exists. Closes gz. */
static rtrt_status load_gz_stream(rtrt_context *ctx, const char *path, gzFile gz, uint64_t skip,
                                  const rtrt_volume_desc *desc, int swap, rtrt_volume **out)
{
    gzbuffer(gz, 1u << 18);
    rtrt_volume *v = NULL;
    uint8_t *buf = NULL;
    rtrt_status st = RTRT_OK;
    uint64_t need = voxel_bytes(desc);
    if (gz_skim(gz, skip) != skip) {
        st = ctx_fail(ctx, RTRT_ERR_PARSE, "%s: truncated before the voxel data (offset %llu)", path,
                      (unsigned long long)skip);
        goto done;
    }
    uint64_t have = gz_skim(gz, need);
    if (have < need) {
        int zerr;
        const char *msg = gzerror(gz, &zerr);
        /* zlib names a gzdopen'ed stream "<fd:N>": the path is already first */
        if (msg && strncmp(msg, "<fd:", 4) == 0 && strstr(msg, ": ")) msg = strstr(msg, ": ") + 2;
        st = ctx_fail(ctx, RTRT_ERR_PARSE, "%s: truncated: %dx%dx%d %s voxels need %llu bytes, the gzip data holds %llu%s%s", path,
                      desc->dims[0], desc->dims[1], desc->dims[2], rtrt_voxel_type_name(desc->type),
                      (unsigned long long)need, (unsigned long long)have, zerr < 0 ? ": " : "", zerr < 0 ? msg : "");
        goto done;
    }
    if (gzrewind(gz) != 0 || gz_skim(gz, skip) != skip) {
        st = ctx_fail(ctx, RTRT_ERR_IO, "%s: cannot rewind the gzip data", path);
        goto done;
    }
    size_t slice = (size_t)desc->dims[0] * desc->dims[1] * rtrt_voxel_type_size(desc->type);
    buf = mem_malloc(slice);
    if (!buf) {
        st = ctx_fail(ctx, RTRT_ERR_OUT_OF_MEMORY, "out of memory");
        goto done;
    }
    if ((st = volume_alloc(ctx, desc, &v))) goto done;
    for (int z = 0; z < desc->dims[2]; z++) {
        size_t got = 0;
        while (got < slice) {
            int n = gzread(gz, buf + got, (unsigned)(slice - got > (1u << 30) ? (1u << 30) : slice - got));
            if (n <= 0) break;
            got += (size_t)n;
        }
        if (got < slice) {
            int zerr;
            const char *msg = gzerror(gz, &zerr);
            st = ctx_fail(ctx, RTRT_ERR_PARSE, "%s: truncated or corrupt at slice %d of %d%s%s", path, z, desc->dims[2],
                          zerr < 0 ? ": " : "", zerr < 0 ? msg : "");
            goto done;
        }
        volume_store_slice(v, z, buf, swap);
    }
    st = volume_finish(ctx, v);
done:
    mem_free(buf);
    gzclose(gz);
    if (st) {
        rtrt_volume_destroy(v);
        v = NULL;
    }
    *out = v;
    return st;
}

/* A gzFile of a regular file (zlib reads plain files as they are, too). */
static gzFile gz_open_regular(rtrt_context *ctx, const char *path, rtrt_status *st)
{
    const char *why = NULL;
    int fd = io_open_regular(path, &why, NULL);
    if (fd < 0) {
        *st = ctx_fail(ctx, RTRT_ERR_IO, "%s: cannot open: %s", path, why);
        return NULL;
    }
    gzFile gz = gzdopen(fd, "rb");
    if (!gz) {
        close(fd);
        *st = ctx_fail(ctx, RTRT_ERR_OUT_OF_MEMORY, "%s: cannot start zlib", path);
    }
    return gz;
}

static rtrt_status load_gz_slices(rtrt_context *ctx, const char *path, const char *data_path, uint64_t offset,
                                  const rtrt_volume_desc *desc, int swap, rtrt_volume **out)
{
    rtrt_status st = RTRT_OK;
    gzFile gz = gz_open_regular(ctx, data_path, &st);
    if (!gz) return st;
    return load_gz_stream(ctx, path, gz, offset, desc, swap, out);
}

/* The NIfTI library prints to stderr on a bad header; check the fixed
 * fields first (zlib reads plain files too) so the user gets one clear line. */
static rtrt_status nifti_precheck(rtrt_context *ctx, const char *path)
{
    rtrt_status st = RTRT_OK;
    gzFile gz = gz_open_regular(ctx, path, &st);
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

static rtrt_status load_nifti(rtrt_context *ctx, const char *path, int no_bricking, rtrt_volume **out)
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
    } else if (nim->ndim < 3 || nim->nx < 2 || nim->ny < 2 || nim->nz < 2 || nim->nx > 65536 || nim->ny > 65536 ||
               nim->nz > 65536) {
        st = ctx_fail(ctx, RTRT_ERR_PARSE, "%s: dimensions %dx%dx%d are not a 3D volume (each 2..65536)", path, nim->nx,
                      nim->ny, nim->nz);
    } else {
        for (int a = 0; a < 3; a++)
            if (!(d.spacing[a] > 0.0f) || !isfinite(d.spacing[a])) d.spacing[a] = 1.0f;
        int swap = nim->byteorder != nifti_short_order();
        uint64_t offset = (uint64_t)nim->iname_offset;
        if (text_has_suffix(nim->iname, ".gz"))
            st = load_gz_slices(ctx, path, nim->iname, offset, &d, swap, out);
        else
            st = load_mapped(ctx, nim->iname, &d, offset, 0, swap, out);
    }
    nifti_image_free(nim);
    return st;
}

/* ---- NRRD ---- */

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

static rtrt_status load_nrrd(rtrt_context *ctx, const char *path, int no_bricking, rtrt_volume **out)
{
    const char *why = NULL;
    int pfd = io_open_regular(path, &why, NULL);
    if (pfd < 0) return ctx_fail(ctx, RTRT_ERR_IO, "%s: cannot open: %s", path, why);
    /* teem leaks its parse state on some malformed magic lines (found by
     * fuzzing: "NRRD000nan4"); the magic is one fixed line, checked here */
    char magic[10] = {0};
    ssize_t got = read(pfd, magic, 9);
    close(pfd);
    if (got < 9 || memcmp(magic, "NRRD000", 7) != 0 || magic[7] < '1' || magic[7] > '5' ||
        (magic[8] != '\n' && magic[8] != '\r'))
        return ctx_fail(ctx, RTRT_ERR_PARSE, "%s: not a NRRD file (no NRRD0001..NRRD0005 magic line)", path);
    Nrrd *n = nrrdNew();
    /* teem reads the header and leaves the data file open at the voxels; raw
     * and gzip data are then mapped or streamed into bricks by us, so the
     * array is never held twice. Other encodings take teem's full read. */
    NrrdIoState *nio = nrrdIoStateNew();
    nio->skipData = 1;
    nio->keepNrrdDataFileOpen = 1;
    int full_read = 0;
reload:
    if (nrrdLoad(n, path, full_read ? NULL : nio)) {
        char *err = biffGetDone(NRRD);
        /* teem's messages run from the outermost call inward; the last line
         * says what was wrong. Drop its "[nrrd] function: " prefix. */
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
        nrrdNuke(n);
        nrrdIoStateNix(nio);
        return st;
    }
    rtrt_status st = RTRT_OK;
    rtrt_volume_desc d = {{0, 0, 0}, RTRT_VOXEL_U8, {1, 1, 1}, 0, no_bricking, 0};
    int convert = 0;
    switch (n->type) {
    case nrrdTypeUChar: d.type = RTRT_VOXEL_U8; break;
    case nrrdTypeChar: d.type = RTRT_VOXEL_I8; break;
    case nrrdTypeUShort: d.type = RTRT_VOXEL_U16; break;
    case nrrdTypeShort: d.type = RTRT_VOXEL_I16; break;
    case nrrdTypeFloat: d.type = RTRT_VOXEL_F32; break;
    case nrrdTypeInt:
    case nrrdTypeUInt:
    case nrrdTypeDouble:
        d.type = RTRT_VOXEL_F32;
        convert = 1;
        break;
    default:
        st = ctx_fail(ctx, RTRT_ERR_UNSUPPORTED, "%s: NRRD type %s is not supported", path,
                      airEnumStr(nrrdType, n->type));
    }
    if (!st && n->dim != 3)
        st = ctx_fail(ctx, RTRT_ERR_PARSE, "%s: NRRD has %u dimensions; a volume needs 3", path, n->dim);
    for (int a = 0; !st && a < 3; a++) {
        size_t sz = n->axis[a].size;
        if (sz < 2 || sz > 65536) {
            st = ctx_fail(ctx, RTRT_ERR_PARSE, "%s: axis %d has %zu samples (2..65536 allowed)", path, a, sz);
            break;
        }
        d.dims[a] = (int)sz;
        double sp = n->axis[a].spacing;
        if (!(sp > 0.0) || !isfinite(sp)) {
            sp = n->spaceDim > 0 ? nrrdSpaceVecNorm(n->spaceDim, n->axis[a].spaceDirection) : 1.0;
            if (!(sp > 0.0) || !isfinite(sp)) sp = 1.0;
        }
        d.spacing[a] = (float)sp;
    }
    if (!st && !full_read && nio->dataFile)
        st = nrrd_check_data(ctx, path, fileno(nio->dataFile), ftell(nio->dataFile), nio->encoding,
                             (uint64_t)d.dims[0] * d.dims[1] * d.dims[2],
                             (uint64_t)d.dims[0] * d.dims[1] * d.dims[2] * nrrdTypeSize[n->type]);
    if (!st && !full_read) {
        int streamable = !convert && nio->dataFile && nio->lineSkip == 0 && nio->byteSkip == 0 &&
                         (!nio->dataFNArr || nio->dataFNArr->len <= 1) &&
                         (nio->encoding == nrrdEncodingRaw || nio->encoding == nrrdEncodingGzip);
        if (!streamable) {
            /* let teem read everything (ascii, hex, bzip2, skips, odd types) */
            if (nio->dataFile) fclose(nio->dataFile);
            nio->dataFile = NULL;
            nrrdNuke(n);
            n = nrrdNew();
            full_read = 1;
            goto reload;
        }
        int fd = fileno(nio->dataFile);
        long off = ftell(nio->dataFile);
        int swap = rtrt_voxel_type_size(d.type) > 1 && nio->endian != airMyEndian();
        rtrt_volume *v = NULL;
        if (nio->encoding == nrrdEncodingRaw) {
            st = load_mapped_fd(ctx, path, fd, &d, (uint64_t)off, 0, swap, &v);
        } else {
            int gfd = dup(fd);
            gzFile gz = gfd >= 0 && lseek(gfd, off, SEEK_SET) == off ? gzdopen(gfd, "rb") : NULL;
            if (!gz) {
                if (gfd >= 0) close(gfd);
                st = ctx_fail(ctx, RTRT_ERR_IO, "%s: cannot read the gzip data", path);
            } else {
                st = load_gz_stream(ctx, path, gz, 0, &d, swap, &v);
            }
        }
        fclose(nio->dataFile);
        nio->dataFile = NULL;
        nrrdNuke(n);
        nrrdIoStateNix(nio);
        if (!st) *out = v;
        return st;
    }
    if (nio->dataFile) fclose(nio->dataFile);
    nio->dataFile = NULL;
    nrrdIoStateNix(nio);
    const void *data = n->data;
    float *conv = NULL;
    if (!st && convert) {
        size_t count = (size_t)d.dims[0] * d.dims[1] * d.dims[2];
        conv = mem_malloc(count * sizeof(float));
        if (!conv)
            st = ctx_fail(ctx, RTRT_ERR_OUT_OF_MEMORY, "out of memory");
        else
            for (size_t i = 0; i < count; i++) conv[i] = (float)nrrdDLookup[n->type](n->data, i);
        data = conv;
    }
    if (!st) {
        rtrt_volume *v;
        st = volume_alloc(ctx, &d, &v);
        if (!st && (st = volume_store_all(ctx, v, data, 0)) == RTRT_OK) st = volume_finish(ctx, v);
        if (st)
            rtrt_volume_destroy(v);
        else
            *out = v;
    }
    mem_free(conv);
    nrrdNuke(n);
    return st;
}

rtrt_status rtrt_volume_load(rtrt_context *ctx, const char *path, int no_bricking, rtrt_volume **out)
{
    *out = NULL;
    if (text_has_suffix(path, ".nii") || text_has_suffix(path, ".nii.gz") || text_has_suffix(path, ".hdr"))
        return load_nifti(ctx, path, no_bricking, out);
    if (text_has_suffix(path, ".nrrd") || text_has_suffix(path, ".nhdr")) return load_nrrd(ctx, path, no_bricking, out);
    return ctx_fail(ctx, RTRT_ERR_UNSUPPORTED,
                    "%s: unknown volume format (.nrrd, .nhdr, .nii, .nii.gz; raw files need --dims and --type)", path);
}
