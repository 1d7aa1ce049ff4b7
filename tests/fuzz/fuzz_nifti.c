/* fuzz_nifti.c — NIfTI-1 volumes through the NIfTI library and rtrt's
 * mapping and gzip streaming. The first byte picks the layout; the rest is
 * the file:
 *   0: a.nii as it is;        1: a.nii.gz, the rest gzip-compressed here;
 *   2: a.hdr (the first 348 bytes) and a.img (the rest);
 *   3: a.hdr and a.img.gz (the rest, compressed). */
#include "fuzz_util.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 1) return 0;
    int mode = data[0] & 3, no_bricking = (data[0] >> 2) & 1;
    data++, size--;
    fuzz_dir d;
    fuzz_dir_open(&d);
    const char *path;
    size_t head = size < 348 ? size : 348;
    if (mode == 0) {
        path = fuzz_dir_write(&d, "a.nii", data, size);
    } else if (mode == 1) {
        size_t n;
        uint8_t *gz = fuzz_gzip(data, size, &n);
        path = fuzz_dir_write(&d, "a.nii.gz", gz, n);
        free(gz);
    } else if (mode == 2) {
        path = fuzz_dir_write(&d, "a.hdr", data, head);
        fuzz_dir_write(&d, "a.img", data + head, size - head);
    } else {
        size_t n;
        uint8_t *gz = fuzz_gzip(data + head, size - head, &n);
        path = fuzz_dir_write(&d, "a.hdr", data, head);
        fuzz_dir_write(&d, "a.img.gz", gz, n);
        free(gz);
    }
    rtrt_context *ctx = fuzz_context();
    rtrt_volume *v = NULL;
    rtrt_status st = rtrt_volume_load(ctx, path, no_bricking, &v);
    fuzz_check_message(ctx, st);
    if (st == RTRT_OK)
        fuzz_check_volume(v);
    else if (v)
        abort();
    fuzz_dir_close(&d);
    return 0;
}
