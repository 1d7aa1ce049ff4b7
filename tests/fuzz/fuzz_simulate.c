/* fuzz_simulate.c — `rtrt simulate COSTS.json`: the tile-cost JSON of `rtrt
 * bench --tile-costs` as the tool reads it, with every overhead given on the
 * command line (so nothing is measured: each input runs the same), then the
 * curves it writes plotted by `rtrt plot` as a user would. */
#include "fuzz_util.h"
#include "fuzz_app.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    fuzz_dir d;
    fuzz_dir_open(&d);
    const char *in = fuzz_dir_write(&d, "costs.json", data, size);
    const char *curves = fuzz_dir_name(&d, "curves.json");
    const char *svg = fuzz_dir_name(&d, "curves.svg");
    char *argv[] = {"rtrt", "simulate", (char *)in, "--claim-ns", "40", "--serial-ns", "100", "--barrier-ns", "20",
                    "--procs", "1,2,7,64", "--schedule", "linear,static,fixed:4", "-o", (char *)curves, NULL};
    int rc = cmd_simulate((int)(sizeof argv / sizeof argv[0]) - 1, argv);
    fuzz_check_exit(rc);
    if (rc == 0 && access(curves, F_OK) == 0) {
        char *pargv[] = {"rtrt", "plot", (char *)curves, "-o", (char *)svg, NULL};
        rc = cmd_plot(5, pargv);
        fuzz_check_exit(rc);
        if (rc != 0) {
            fprintf(stderr, "fuzz: rtrt plot refused the curves rtrt simulate wrote\n");
            abort();
        }
    }
    fuzz_dir_close(&d);
    return 0;
}
