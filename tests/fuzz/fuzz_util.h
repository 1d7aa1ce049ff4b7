/* fuzz_util.h — what the libFuzzer harnesses share: a private temporary
 * folder per input (mkdtemp) holding the files a loader needs by path, all
 * removed again before the next input, and a quiet context. */
#ifndef RTRT_FUZZ_UTIL_H
#define RTRT_FUZZ_UTIL_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <zlib.h>

#include "rtrt.h"

#define FUZZ_MAX_FILES 8

typedef struct fuzz_dir {
    char path[256];
    char files[FUZZ_MAX_FILES][320];
    int count;
} fuzz_dir;

/* A new empty folder under $TMPDIR (or /tmp); aborts if none can be made:
 * a harness that cannot write its input tests nothing. */
static inline void fuzz_dir_open(fuzz_dir *d)
{
    const char *tmp = getenv("TMPDIR");
    snprintf(d->path, sizeof d->path, "%s/rtrt-fuzz-XXXXXX", tmp && *tmp ? tmp : "/tmp");
    d->count = 0;
    if (!mkdtemp(d->path)) {
        perror("fuzz: mkdtemp");
        abort();
    }
}

/* Writes bytes to NAME in the folder; the full path, valid until close. */
static inline const char *fuzz_dir_write(fuzz_dir *d, const char *name, const void *data, size_t size)
{
    if (d->count == FUZZ_MAX_FILES) abort();
    char *p = d->files[d->count++];
    snprintf(p, sizeof d->files[0], "%s/%s", d->path, name);
    FILE *f = fopen(p, "wb");
    if (!f || (size && fwrite(data, 1, size, f) != size) || fclose(f) != 0) {
        perror("fuzz: write");
        abort();
    }
    return p;
}

/* A path in the folder the code under test may create (an output file);
 * removed at close whether or not it was made. */
static inline const char *fuzz_dir_name(fuzz_dir *d, const char *name)
{
    if (d->count == FUZZ_MAX_FILES) abort();
    char *p = d->files[d->count++];
    snprintf(p, sizeof d->files[0], "%s/%s", d->path, name);
    return p;
}

/* Removes every file named above and the folder. Anything else left in it
 * (a stray temporary file of the code under test) is a finding: abort. */
static inline void fuzz_dir_close(fuzz_dir *d)
{
    for (int i = 0; i < d->count; i++) unlink(d->files[i]);
    if (rmdir(d->path) != 0) {
        fprintf(stderr, "fuzz: %s is not empty after the run (a leftover file)\n", d->path);
        abort();
    }
}

/* data as a gzip stream (malloc'ed, *out_size bytes): lets a harness hand
 * a loader valid gzip framing around fuzzed content. */
static inline uint8_t *fuzz_gzip(const uint8_t *data, size_t size, size_t *out_size)
{
    z_stream z;
    memset(&z, 0, sizeof z);
    if (deflateInit2(&z, 1, Z_DEFLATED, 31, 8, Z_DEFAULT_STRATEGY) != Z_OK) abort();
    size_t cap = deflateBound(&z, (uLong)size) + 32;
    uint8_t *out = malloc(cap);
    if (!out) abort();
    z.next_in = (Bytef *)data;
    z.avail_in = (uInt)size;
    z.next_out = out;
    z.avail_out = (uInt)cap;
    if (deflate(&z, Z_FINISH) != Z_STREAM_END) abort();
    *out_size = cap - z.avail_out;
    deflateEnd(&z);
    return out;
}

/* The offset just past the first blank line ("\n\n"), or size if none. */
static inline size_t fuzz_split_blank_line(const uint8_t *data, size_t size)
{
    for (size_t i = 0; i + 1 < size; i++)
        if (data[i] == '\n' && data[i + 1] == '\n') return i + 2;
    return size;
}

/* A loaded volume has sane dimensions; then destroyed. */
static inline void fuzz_check_volume(rtrt_volume *v)
{
    rtrt_volume_desc desc;
    size_t bytes = 0;
    rtrt_volume_info(v, &desc, NULL, NULL, &bytes);
    for (int a = 0; a < 3; a++)
        if (desc.dims[a] < 2 || desc.dims[a] > 65536) abort();
    rtrt_volume_destroy(v);
}

/* One worker thread: inputs are tiny, and the fuzzer is the parallelism.
 * One context for the whole run (starting a pool per input halved the
 * executions a second); each call's status and message are its own. */
static inline rtrt_context *fuzz_context(void)
{
    static rtrt_context *ctx;
    rtrt_context_desc cd = {1, 0};
    if (!ctx && rtrt_context_create(&cd, &ctx) != RTRT_OK) abort();
    return ctx;
}

/* A failed call must leave a one-line message. */
static inline void fuzz_check_message(rtrt_context *ctx, rtrt_status st)
{
    if (st == RTRT_OK) return;
    const char *m = rtrt_context_last_error(ctx);
    if (!m || !*m || strchr(m, '\n')) {
        fprintf(stderr, "fuzz: status %d with message '%s' (empty or several lines)\n", (int)st, m ? m : "(null)");
        abort();
    }
}

#endif
