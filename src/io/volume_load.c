/* volume_load.c — reading volumes: raw files (memory-mapped), and the two
 * ways every reader gets voxels into bricks: a mapped file, or a gzip
 * stream decoded slice by slice through zlib (a time series: step after
 * step). NIfTI (volume_nifti.c) and
 * NRRD (volume_nrrd.c) read their headers and come here for the voxels, so
 * the file's layout is never held twice. rtrt_volume_load (volume_by_kind.c)
 * picks the reader by rtrt_file_kind_of, where the tool and scene files
 * decide it too.
 *
 * Hostile files: every input and data file must be a regular file (not a
 * directory, /dev/zero or a FIFO); a volume is allocated only once the file
 * is known to hold its voxels: mapped data by the file's size, gzip data by
 * decompressing it once to count (a 53-byte file claiming gigabytes fails at
 * its end of stream, having allocated nothing). */
#include <errno.h>
#include <stdio.h>
#include <fcntl.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

/* the volume-building entry points (volume_alloc, volume_store_*,
 * volume_finish): a loader fills bricks as it reads, which the public
 * rtrt_volume_create (one contiguous copy) cannot */
#include "../volume/volume.h"
#include "../par/context.h"
#include "../core/memory.h"
#include "../core/open_regular.h"
#include "volume_load.h"

static int host_big_endian(void)
{
    const uint16_t one = 1;
    return *(const uint8_t *)&one == 0;
}

static uint64_t voxel_bytes(const rtrt_volume_desc *d)
{
    return (uint64_t)d->dims[0] * (uint64_t)d->dims[1] * (uint64_t)d->dims[2] * rtrt_voxel_type_size(d->type);
}

static int desc_steps(const rtrt_volume_desc *d) { return d->steps > 1 ? d->steps : 1; }

/* The volumes of a series being loaded: step 0 is the handle the caller
 * gets, the others are attached to it once all are built. */
typedef struct series_build {
    rtrt_volume **v;
    int n;
} series_build;

static rtrt_status series_begin(rtrt_context *ctx, const rtrt_volume_desc *d, series_build *sb)
{
    sb->n = desc_steps(d);
    sb->v = mem_calloc((size_t)sb->n, sizeof *sb->v);
    return sb->v ? RTRT_OK : ctx_fail(ctx, RTRT_ERR_OUT_OF_MEMORY, "out of memory");
}

/* On success *out is the series (its steps attached); else everything is freed. */
static rtrt_status series_end(rtrt_context *ctx, series_build *sb, rtrt_status st, rtrt_volume **out)
{
    if (!st && sb->v) st = volume_attach_steps(ctx, sb->v[0], sb->v + 1, sb->n);
    if (st) {
        for (int k = 0; sb->v && k < sb->n; k++) rtrt_volume_destroy(sb->v[k]);
    } else {
        *out = sb->v[0];
    }
    mem_free(sb->v);
    sb->v = NULL;
    return st;
}

rtrt_status vload_mapped_fd(rtrt_context *ctx, const char *path, int fd, const rtrt_volume_desc *desc,
                            uint64_t offset, int exact_size, int swap, rtrt_volume **out)
{
    uint64_t step_need = voxel_bytes(desc), need = step_need * (uint64_t)desc_steps(desc);
    struct stat sb;
    if (fstat(fd, &sb) != 0 || !S_ISREG(sb.st_mode)) return ctx_fail(ctx, RTRT_ERR_IO, "%s: not a regular file", path);
    uint64_t size = (uint64_t)sb.st_size;
    char steps_text[48] = "";
    if (desc_steps(desc) > 1) snprintf(steps_text, sizeof steps_text, " x %d time steps", desc_steps(desc));
    /* offset past the end is short data too (and offset + need must not wrap) */
    if (offset > size || (exact_size ? size - offset != need : size - offset < need))
        return ctx_fail(ctx, RTRT_ERR_PARSE,
                        "%s: file has %llu bytes, but %dx%dx%d%s %s voxels%s need %s%llu", path,
                        (unsigned long long)size, desc->dims[0], desc->dims[1], desc->dims[2], steps_text,
                        rtrt_voxel_type_name(desc->type), offset ? " after the header" : "", exact_size ? "" : "at least ",
                        (unsigned long long)(offset + need));
    series_build ser;
    rtrt_status st = series_begin(ctx, desc, &ser);
    if (st) return st;
    /* map from the page holding the first voxel */
    long page = sysconf(_SC_PAGESIZE);
    uint64_t start = offset / (uint64_t)page * (uint64_t)page;
    size_t len = (size_t)(offset + need - start);
    void *map = mmap(NULL, len, PROT_READ, MAP_PRIVATE, fd, (off_t)start);
    if (map == MAP_FAILED) {
        st = ctx_fail(ctx, RTRT_ERR_IO, "%s: cannot map: %s", path, strerror(errno));
        return series_end(ctx, &ser, st, out);
    }
    madvise(map, len, MADV_SEQUENTIAL);
    /* brick about 64 MB of slices at a time, then drop those file pages from
     * this process, so the file and the bricks are never both resident; a
     * time series does it step after step, each with its own macrocells */
    size_t slice = (size_t)desc->dims[0] * desc->dims[1] * rtrt_voxel_type_size(desc->type);
    int step = (int)((64u << 20) / slice);
    /* and at least 64 batches, so a progress bar moves (the batch size changes no voxel) */
    if (step > desc->dims[2] / 64) step = desc->dims[2] / 64;
    if (step < 1) step = 1;
    ctx_progress(ctx, path, 0.0);
    for (int k = 0; k < ser.n && !st; k++) {
        const uint8_t *voxels = (const uint8_t *)map + (offset - start) + (size_t)step_need * k;
        if ((st = volume_alloc(ctx, desc, &ser.v[k]))) break;
        rtrt_volume *v = ser.v[k];
        for (int z = 0; z < desc->dims[2] && !st; z += step) {
            int z1 = z + step < desc->dims[2] ? z + step : desc->dims[2];
            st = volume_store_slices(ctx, v, voxels + (size_t)z * slice, z, z1, swap);
            ctx_progress(ctx, path, 0.95 * ((double)k * desc->dims[2] + z1) / ((double)ser.n * desc->dims[2]));
            uintptr_t a = ((uintptr_t)(voxels + (size_t)z * slice)) / (uintptr_t)page * (uintptr_t)page;
            uintptr_t b = ((uintptr_t)(voxels + (size_t)z1 * slice)) / (uintptr_t)page * (uintptr_t)page;
            if (b > a) madvise((void *)a, b - a, MADV_DONTNEED);
        }
        if (!st) st = volume_finish(ctx, v);
    }
    munmap(map, len);
    ctx_progress(ctx, path, 1.0);
    return series_end(ctx, &ser, st, out);
}

rtrt_status vload_mapped(rtrt_context *ctx, const char *path, const rtrt_volume_desc *desc, uint64_t offset,
                         int exact_size, int swap, rtrt_volume **out)
{
    const char *why = NULL;
    int fd = io_open_regular(path, &why, NULL);
    if (fd < 0) return ctx_fail(ctx, RTRT_ERR_IO, "%s: cannot open: %s", path, why);
    rtrt_status st = vload_mapped_fd(ctx, path, fd, desc, offset, exact_size, swap, out);
    close(fd);
    return st;
}

rtrt_status rtrt_volume_load_raw(rtrt_context *ctx, const char *path, const rtrt_volume_desc *caller, rtrt_volume **out)
{
    *out = NULL;
    rtrt_volume_desc d; /* the fields the caller's header has (rtrt.h: how the API grows) */
    const rtrt_volume_desc *desc = CTX_DESC(ctx, CTX_DESC_VOLUME, caller, d);
    for (int a = 0; a < 3; a++)
        if (desc->dims[a] < RTRT_MIN_VOLUME_SIDE || desc->dims[a] > RTRT_MAX_VOLUME_SIDE)
            return ctx_fail(ctx, RTRT_ERR_INVALID_ARGUMENT, "%s: dimensions %dx%dx%d: each must be %d..%d", path,
                            desc->dims[0], desc->dims[1], desc->dims[2], RTRT_MIN_VOLUME_SIDE, RTRT_MAX_VOLUME_SIDE);
    if (rtrt_voxel_type_size(desc->type) == 0) return ctx_fail(ctx, RTRT_ERR_INVALID_ARGUMENT, "%s: unknown voxel type", path);
    int swap = rtrt_voxel_type_size(desc->type) > 1 && (desc->big_endian != 0) != host_big_endian();
    return vload_mapped(ctx, path, desc, desc->header_bytes, 1, swap, out);
}

/* Reads and discards up to want bytes of gz into scratch (GZ_SCRATCH
 * bytes, the caller's: a thread-local array this size was static TLS that
 * every thread of every process, and the dynamic loader at start, zeroed);
 * the count it got. */
#define GZ_SCRATCH ((size_t)1 << 16)

static uint64_t gz_skim(gzFile gz, uint64_t want, uint8_t *scratch)
{
    uint64_t got = 0;
    while (got < want) {
        uint64_t left = want - got;
        int n = gzread(gz, scratch, (unsigned)(left < GZ_SCRATCH ? left : GZ_SCRATCH));
        if (n <= 0) break;
        got += (uint64_t)n;
    }
    return got;
}

/* One slice buffer, never the whole decoded array. The stream is first
 * decompressed once to count that it holds every voxel, then rewound: the
 * volume (zeroed, so it is touched) is allocated only for data that exists. */
rtrt_status vload_gz_stream(rtrt_context *ctx, const char *path, gzFile gz, uint64_t skip,
                            const rtrt_volume_desc *desc, int swap, rtrt_volume **out)
{
    gzbuffer(gz, 1u << 18);
    series_build ser = {NULL, 0};
    uint8_t *buf = NULL;
    rtrt_status st = RTRT_OK;
    uint64_t need = voxel_bytes(desc) * (uint64_t)desc_steps(desc);
    uint8_t *scratch = mem_malloc(GZ_SCRATCH);
    if (!scratch) {
        st = ctx_fail(ctx, RTRT_ERR_OUT_OF_MEMORY, "%s: out of memory", path);
        goto done;
    }
    if (gz_skim(gz, skip, scratch) != skip) {
        st = ctx_fail(ctx, RTRT_ERR_PARSE, "%s: truncated before the voxel data (offset %llu)", path,
                      (unsigned long long)skip);
        goto done;
    }
    /* the counting pass is half the work: reported in 64 pieces */
    ctx_progress(ctx, path, 0.0);
    uint64_t have = 0, piece = need / 64 + 1;
    while (have < need) {
        uint64_t want = need - have < piece ? need - have : piece, got = gz_skim(gz, want, scratch);
        have += got;
        ctx_progress(ctx, path, 0.5 * (double)have / (double)need);
        if (got < want) break;
    }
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
    if (gzrewind(gz) != 0 || gz_skim(gz, skip, scratch) != skip) {
        st = ctx_fail(ctx, RTRT_ERR_IO, "%s: cannot rewind the gzip data", path);
        goto done;
    }
    size_t slice = (size_t)desc->dims[0] * desc->dims[1] * rtrt_voxel_type_size(desc->type);
    buf = mem_malloc(slice);
    if (!buf) {
        st = ctx_fail(ctx, RTRT_ERR_OUT_OF_MEMORY, "out of memory");
        goto done;
    }
    if ((st = series_begin(ctx, desc, &ser))) goto done;
    /* a series is its steps one after the other in the stream: each step
     * its own bricks and macrocells */
    for (int k = 0; k < ser.n; k++) {
        if ((st = volume_alloc(ctx, desc, &ser.v[k]))) goto done;
        rtrt_volume *v = ser.v[k];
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
            int64_t at = (int64_t)k * desc->dims[2] + z, all = (int64_t)ser.n * desc->dims[2];
            if ((at + 1) * 128 / all != at * 128 / all) /* 128 calls at most */
                ctx_progress(ctx, path, 0.5 + 0.45 * (double)(at + 1) / (double)all);
        }
        if ((st = volume_finish(ctx, v))) goto done;
    }
done:
    ctx_progress(ctx, path, 1.0);
    mem_free(scratch);
    mem_free(buf);
    gzclose(gz);
    *out = NULL;
    return ser.v ? series_end(ctx, &ser, st, out) : st;
}

gzFile vload_gz_open(rtrt_context *ctx, const char *path, rtrt_status *st)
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
