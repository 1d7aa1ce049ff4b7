/* cmd_info.c — `rtrt info`: what a volume file holds, without rendering. */
#include <string.h>
#include <sys/resource.h>

#include "../src/volume/volume.h"
#include "cli.h"

int cmd_info(int argc, char **argv)
{
    cli_options o;
    int rc = cli_parse(argc, argv, 2, CMD_INFO, "info", &o);
    if (rc) return rc < 0 ? EXIT_OK : rc;
    if (!o.input) {
        cli_error(&o, "needs a file (see rtrt info --help)");
        return EXIT_USAGE;
    }
    o.threads = 0;
    cli_setup s;
    if ((rc = cli_setup_create(&o, &s))) return rc;
    rtrt_volume_desc d;
    float mn, mx;
    size_t bytes;
    rtrt_volume_info(s.volume, &d, &mn, &mx, &bytes);
    size_t raw = (size_t)d.dims[0] * d.dims[1] * d.dims[2] * volume_type_size(d.type);
    struct rusage ru;
    getrusage(RUSAGE_SELF, &ru);
    size_t peak = (size_t)ru.ru_maxrss * 1024; /* the whole process, file pages included */
    if (o.json)
        printf("{\"file\": \"%s\", \"kind\": \"volume\", \"dims\": [%d, %d, %d], \"type\": \"%s\", \"spacing\": [%g, %g, "
               "%g], \"min\": %g, \"max\": %g, \"raw_bytes\": %zu, \"memory_bytes\": %zu, \"peak_rss_bytes\": %zu, \"bricked\": %s}\n",
               o.input, d.dims[0], d.dims[1], d.dims[2], volume_type_name(d.type), d.spacing[0], d.spacing[1],
               d.spacing[2], mn, mx, raw, bytes, peak, d.no_bricking ? "false" : "true");
    else
        printf("%s: volume %dx%dx%d %s, spacing %g,%g,%g, values %g..%g\n  memory %.2f MB (%.3fx the %.2f MB of raw "
               "voxels; %s), peak resident %.2f MB while loading\n",
               o.input, d.dims[0], d.dims[1], d.dims[2], volume_type_name(d.type), d.spacing[0], d.spacing[1],
               d.spacing[2], mn, mx, bytes / 1e6, (double)bytes / raw, raw / 1e6,
               d.no_bricking ? "x-fastest" : "4x4x4 bricks", peak / 1e6);
    cli_setup_destroy(&s);
    return EXIT_OK;
}
