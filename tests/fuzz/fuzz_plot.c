/* fuzz_plot.c — `rtrt plot FILE -o OUT.svg`: the trace JSON of `rtrt bench
 * --trace` and the scaling JSON of `rtrt simulate -o`, as the tool reads
 * them. Byte 0 below 128 plots the last frame, otherwise --frame (byte & 7)
 * - 1; the rest is the file. */
#include "fuzz_util.h"
#include "fuzz_app.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 1) return 0;
    char frame[16];
    snprintf(frame, sizeof frame, "%d", (data[0] & 7) - 1);
    int with_frame = data[0] >= 128;
    data++, size--;
    fuzz_dir d;
    fuzz_dir_open(&d);
    const char *in = fuzz_dir_write(&d, "in.json", data, size);
    const char *out = fuzz_dir_name(&d, "out.svg");
    char *argv[] = {"rtrt", "plot", (char *)in, "-o", (char *)out, "--frame", frame, NULL};
    fuzz_check_exit(cmd_plot(with_frame ? 7 : 5, argv));
    fuzz_dir_close(&d);
    return 0;
}
