/* fuzz_cli.c — the command line itself: `rtrt render` or `rtrt info` with
 * arguments from the input (split at newlines and NULs, at most 24 of at most
 * 200 bytes), run inside a private folder holding a 4x4x4 raw volume (v.raw),
 * a NRRD (v.nrrd) and a one-sphere scene (s.json) for them to name. render
 * always gets `--size 4x3 --spp 1 --threads 1 -o out.png` after the input's
 * arguments (the last of an option wins), so every input renders tiny. */
#include "fuzz_util.h"
#include "fuzz_app.h"

#define MAX_ARGS 24

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static const char scene[] = "{\"render\": {\"size\": [4, 3]}, \"objects\": [{\"type\": \"sphere\", "
                                "\"center\": [0, 0, 0], \"radius\": 1}]}";
    static const char nrrd_head[] = "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 4 4 4\nencoding: raw\n\n";
    if (size < 1) return 0;
    int info = data[0] & 1;
    data++, size--;
    static char args[MAX_ARGS][201];
    char *argv[MAX_ARGS + 16];
    int argc = 0;
    argv[argc++] = "rtrt";
    argv[argc++] = info ? "info" : "render";
    size_t i = 0;
    for (int a = 0; a < MAX_ARGS && i < size; a++) {
        size_t n = 0;
        while (i < size && data[i] != '\n' && data[i] != '\0') {
            if (n < 200) args[a][n++] = (char)data[i];
            i++;
        }
        i++;
        args[a][n] = '\0';
        argv[argc++] = args[a];
    }
    fuzz_dir d;
    fuzz_dir_open(&d);
    uint8_t vox[64 + sizeof nrrd_head];
    memcpy(vox, nrrd_head, sizeof nrrd_head - 1);
    for (int k = 0; k < 64; k++) vox[sizeof nrrd_head - 1 + k] = (uint8_t)(k * 4);
    fuzz_dir_write(&d, "v.raw", vox + sizeof nrrd_head - 1, 64);
    fuzz_dir_write(&d, "v.nrrd", vox, sizeof nrrd_head - 1 + 64);
    fuzz_dir_write(&d, "s.json", scene, sizeof scene - 1);
    fuzz_dir_name(&d, "out.png");
    fuzz_dir_name(&d, "out-depth.pfm");
    fuzz_dir_name(&d, "out-normal.pfm");
    char cwd[4096];
    if (!getcwd(cwd, sizeof cwd) || chdir(d.path) != 0) abort();
    if (!info) {
        char *tail[] = {"--size", "4x3", "--spp", "1", "--threads", "1", "-o", "out.png"};
        for (size_t k = 0; k < sizeof tail / sizeof tail[0]; k++) argv[argc++] = tail[k];
    }
    argv[argc] = NULL;
    int rc = info ? cmd_info(argc, argv) : cmd_render(argc, argv);
    fuzz_check_exit(rc);
    if (chdir(cwd) != 0) abort();
    fuzz_dir_close(&d);
    return 0;
}
