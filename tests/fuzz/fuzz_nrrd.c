/* fuzz_nrrd.c — NRRD volumes through teem and rtrt's streaming. The first
 * byte picks the layout; the rest is the file:
 *   bit 0 clear: attached, a.nrrd holds everything (bit 1: the bytes after
 *                the header's blank line are gzip-compressed by the harness,
 *                so "encoding: gzip" meets real gzip framing);
 *   bit 0 set:   detached, a.nhdr is the text up to the first blank line and
 *                the rest is written as d.raw and, compressed, as d.gz, for a
 *                header's "data file:" line to name. */
#include "fuzz_util.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 1) return 0;
    int mode = data[0];
    data++, size--;
    size_t head = fuzz_split_blank_line(data, size);
    fuzz_dir d;
    fuzz_dir_open(&d);
    const char *path;
    size_t gz_size = 0;
    uint8_t *gz = fuzz_gzip(data + head, size - head, &gz_size);
    if (mode & 1) {
        path = fuzz_dir_write(&d, "a.nhdr", data, head);
        fuzz_dir_write(&d, "d.raw", data + head, size - head);
        fuzz_dir_write(&d, "d.gz", gz, gz_size);
    } else if (mode & 2) {
        uint8_t *all = malloc(head + gz_size + 1);
        if (!all) abort();
        memcpy(all, data, head);
        memcpy(all + head, gz, gz_size);
        path = fuzz_dir_write(&d, "a.nrrd", all, head + gz_size);
        free(all);
    } else {
        path = fuzz_dir_write(&d, "a.nrrd", data, size);
    }
    free(gz);
    rtrt_context *ctx = fuzz_context();
    rtrt_volume *v = NULL;
    rtrt_status st = rtrt_volume_load(ctx, path, (mode >> 2) & 1, &v);
    fuzz_check_message(ctx, st);
    if (st == RTRT_OK) {
        fuzz_check_volume(v);
    } else if (v) {
        abort();
    }
    fuzz_dir_close(&d);
    return 0;
}
