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
    uint64_t t0 = rtrt_now_ns();
    if ((rc = cli_setup_create(&o, &s))) return rc;
    double load_s = (rtrt_now_ns() - t0) / 1e9; /* read, convert, build the BVH or macrocells */
    struct rusage ru;
    if (!s.volume) {
        /* a scene or a mesh */
        rtrt_scene_counts c;
        rtrt_scene_count(s.scene, &c);
        rtrt_vec3 lo, hi;
        rtrt_scene_bounds(s.scene, &lo, &hi);
        size_t bytes = rtrt_scene_bytes(s.scene);
        getrusage(RUSAGE_SELF, &ru);
        if (o.json)
            printf("{\"file\": \"%s\", \"kind\": \"scene\", \"triangles\": %zu, \"spheres\": %zu, \"planes\": %zu, "
                   "\"quads\": %zu, \"boxes\": %zu, \"discs\": %zu, \"cylinders\": %zu, \"volumes\": %zu, "
                   "\"materials\": %zu, \"lights\": %zu, \"with_normals\": %zu, \"with_uvs\": %zu, "
                   "\"bounds\": [[%g, %g, %g], [%g, %g, %g]], \"memory_bytes\": %zu, \"bytes_per_triangle\": %.1f, "
                   "\"peak_rss_bytes\": %zu, \"load_seconds\": %.3f}\n",
                   o.input, c.triangles, c.spheres, c.planes, c.quads, c.boxes, c.discs, c.cylinders, c.volumes,
                   c.materials, c.lights, c.with_normals, c.with_uvs, lo.x, lo.y, lo.z, hi.x, hi.y, hi.z, bytes,
                   c.triangles ? (double)bytes / c.triangles : 0.0, (size_t)ru.ru_maxrss * 1024, load_s);
        else
            printf("%s: scene\n  %zu triangles (%zu with vertex normals, %zu with UVs), %zu spheres, %zu planes, "
                   "%zu quads, %zu boxes, %zu discs, %zu cylinders, %zu volumes\n  %zu materials, %zu lights\n"
                   "  bounds %g,%g,%g .. %g,%g,%g\n  memory %.2f MB (primitives, BVH, volumes); loaded and built in %.2f s\n",
                   o.input, c.triangles, c.with_normals, c.with_uvs, c.spheres, c.planes, c.quads, c.boxes, c.discs,
                   c.cylinders, c.volumes, c.materials, c.lights, lo.x, lo.y, lo.z, hi.x, hi.y, hi.z, bytes / 1e6, load_s);
        cli_setup_destroy(&s);
        return EXIT_OK;
    }
    rtrt_volume_desc d;
    float mn, mx;
    size_t bytes;
    rtrt_volume_info(s.volume, &d, &mn, &mx, &bytes);
    size_t raw = (size_t)d.dims[0] * d.dims[1] * d.dims[2] * volume_type_size(d.type);
    getrusage(RUSAGE_SELF, &ru);
    size_t peak = (size_t)ru.ru_maxrss * 1024; /* the whole process, file pages included */
    if (o.json)
        printf("{\"file\": \"%s\", \"kind\": \"volume\", \"dims\": [%d, %d, %d], \"type\": \"%s\", \"spacing\": [%g, %g, "
               "%g], \"min\": %g, \"max\": %g, \"raw_bytes\": %zu, \"memory_bytes\": %zu, \"peak_rss_bytes\": %zu, \"load_seconds\": %.3f, \"bricked\": %s}\n",
               o.input, d.dims[0], d.dims[1], d.dims[2], volume_type_name(d.type), d.spacing[0], d.spacing[1],
               d.spacing[2], mn, mx, raw, bytes, peak, load_s, d.no_bricking ? "false" : "true");
    else
        printf("%s: volume %dx%dx%d %s, spacing %g,%g,%g, values %g..%g\n  memory %.2f MB (%.3fx the %.2f MB of raw "
               "voxels; %s), peak resident %.2f MB while loading\n",
               o.input, d.dims[0], d.dims[1], d.dims[2], volume_type_name(d.type), d.spacing[0], d.spacing[1],
               d.spacing[2], mn, mx, bytes / 1e6, (double)bytes / raw, raw / 1e6,
               d.no_bricking ? "x-fastest" : "4x4x4 bricks", peak / 1e6);
    cli_setup_destroy(&s);
    return EXIT_OK;
}
