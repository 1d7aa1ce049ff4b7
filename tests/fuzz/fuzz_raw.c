/* fuzz_raw.c — raw volumes with a header and dims, as `--dims` and a scene's
 * "dims" describe them. The first 8 bytes are the description: dims - 2 for
 * x, y, z (one byte each, so 2..257), the voxel type (mod 6: 5 is an unknown
 * type), big-endian, no-bricking, and the header bytes to skip (two bytes,
 * little-endian); the rest is the file. */
#include "fuzz_util.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 8) return 0;
    rtrt_volume_desc desc;
    memset(&desc, 0, sizeof desc);
    for (int a = 0; a < 3; a++) desc.dims[a] = 2 + data[a];
    desc.type = (rtrt_voxel_type)(data[3] % 6);
    desc.big_endian = data[4] & 1;
    desc.no_bricking = data[5] & 1;
    desc.header_bytes = (size_t)data[6] | (size_t)data[7] << 8;
    fuzz_dir d;
    fuzz_dir_open(&d);
    const char *path = fuzz_dir_write(&d, "a.raw", data + 8, size - 8);
    rtrt_context *ctx = fuzz_context();
    rtrt_volume *v = NULL;
    rtrt_status st = rtrt_volume_load_raw(ctx, path, &desc, &v);
    fuzz_check_message(ctx, st);
    if (st == RTRT_OK)
        fuzz_check_volume(v);
    else if (v)
        abort();
    fuzz_dir_close(&d);
    return 0;
}
