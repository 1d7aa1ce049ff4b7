/* cmd_info.c — `rtrt info`: what a scene, mesh or volume file holds, without
 * rendering, and how its volumes are shown (the volume options applied, as
 * render would); --json prints it as one JSON line (through cJSON). */
#include <string.h>
#include <sys/resource.h>

#include "cli.h"
#include "json_out.h"

static cJSON *vec3_item(double x, double y, double z)
{
    double v[3] = {x, y, z};
    cJSON *a = cJSON_CreateArray();
    int bad = !a;
    for (int i = 0; i < 3; i++) bad |= json_push(a, json_sig(v[i], 6));
    if (bad) {
        cJSON_Delete(a);
        return NULL;
    }
    return a;
}

/* How each volume of the scene is shown, with the command line's volume
 * options applied: [{"mode": "isosurface", "iso": [80.5]}, ...]. */
static cJSON *styles_item(const rtrt_scene *scene)
{
    cJSON *a = cJSON_CreateArray();
    int bad = !a;
    for (uint32_t id = 0; id < rtrt_scene_volume_count(scene) && !bad; id++) {
        rtrt_volume_style st;
        const rtrt_volume *vol = NULL;
        cJSON *v = cJSON_CreateObject(), *iso = cJSON_CreateArray();
        bad = rtrt_scene_get_volume(scene, id, &vol, &st) != RTRT_OK || !v;
        static const char *const modes[] = {"isosurface", "mip", "dvr", "slice"};
        bad |= json_put(v, "mode", cJSON_CreateString(modes[st.mode <= RTRT_VOLUME_SLICE ? st.mode : 0]));
        if (st.mode == RTRT_VOLUME_DVR) {
            float lo, hi;
            rtrt_transfer_function_range(st.tf, &lo, &hi);
            cJSON *range = cJSON_CreateArray();
            bad |= !range || json_push(range, json_sig(lo, 6)) || json_push(range, json_sig(hi, 6));
            bad |= json_put(v, "tf_range", range);
            bad |= json_put(v, "step", json_sig(st.step, 6)) || json_put(v, "tf_shift", json_sig(st.tf_shift, 6));
        }
        float mip_step = 0.0f;
        bad |= rtrt_scene_get_volume_mip_step(scene, id, &mip_step) != RTRT_OK;
        if (st.mode == RTRT_VOLUME_MIP && mip_step > 0.0f) bad |= json_put(v, "mip_step", json_sig(mip_step, 6));
        if (st.mode == RTRT_VOLUME_MIP || st.mode == RTRT_VOLUME_SLICE)
            bad |= json_put(v, "colormap", cJSON_CreateString(rtrt_colormap_name(st.colormap)));
        for (int k = 0; k < st.iso_count && !bad; k++) bad |= json_push(iso, json_sig(st.iso[k], 6));
        bad |= json_put(v, "iso", iso);
        if (!bad && rtrt_volume_steps(vol) > 1) bad |= json_put(v, "time", json_u64((uint64_t)st.time)); /* a series' step */
        bad |= json_push(a, v);
    }
    if (bad) {
        cJSON_Delete(a);
        return NULL;
    }
    return a;
}

/* The same as text lines: "  volume 0: isosurface at 80.5". */
static void print_styles(const rtrt_scene *scene)
{
    for (uint32_t id = 0; id < rtrt_scene_volume_count(scene); id++) {
        rtrt_volume_style st;
        if (rtrt_scene_get_volume(scene, id, NULL, &st)) continue;
        if (st.mode == RTRT_VOLUME_DVR) {
            float lo, hi;
            rtrt_transfer_function_range(st.tf, &lo, &hi);
            printf("  volume %u: DVR, transfer function over %g..%g, step %g%s, shift %g\n", id, lo, hi, st.step,
                   st.step > 0 ? "" : " (half a voxel)", st.tf_shift);
            continue;
        }
        if (st.mode == RTRT_VOLUME_SLICE) {
            printf("  volume %u: slice %g,%g,%g . p = %g, window %g..%g, %s\n", id, st.slice_normal.x, st.slice_normal.y,
                   st.slice_normal.z, st.slice_offset, st.window_lo, st.window_hi, rtrt_colormap_name(st.colormap));
            continue;
        }
        printf("  volume %u: %s", id, st.mode == RTRT_VOLUME_MIP ? "MIP" : "isosurface at");
        for (int k = 0; st.mode != RTRT_VOLUME_MIP && k < st.iso_count; k++) printf("%s%g", k ? ", " : " ", st.iso[k]);
        if (st.mode == RTRT_VOLUME_MIP)
            printf(", window %g..%g%s%s", st.window_lo, st.window_hi, st.colormap ? ", " : "",
                   st.colormap ? rtrt_colormap_name(st.colormap) : "");
        float mip_step = 0.0f;
        rtrt_scene_get_volume_mip_step(scene, id, &mip_step);
        if (st.mode == RTRT_VOLUME_MIP && mip_step > 0.0f) printf(", sampled every %g voxels", mip_step);
        printf("\n");
    }
}

static int print_json(const cli_options *o, cJSON *j, int bad)
{
    bad = bad || json_out_print(stdout, j, 0);
    cJSON_Delete(j);
    if (bad) cli_error(o, "cannot print the figures (out of memory or a write error)");
    return bad ? EXIT_RUNTIME : EXIT_OK;
}

/* The backends this build has, by name. */
static cJSON *accels_item(void)
{
    cJSON *a = cJSON_CreateArray();
    for (int k = 0; a && k < RTRT_ACCEL_COUNT; k++)
        if (rtrt_accel_available((rtrt_accel_kind)k)) cJSON_AddItemToArray(a, cJSON_CreateString(rtrt_accel_name((rtrt_accel_kind)k)));
    return a;
}

/* "  accel bvh, 8-wide (this build has: bvh, embree)" */
static void print_accel(const rtrt_scene *scene)
{
    int width = rtrt_scene_bvh_width(scene);
    printf("  accel %s", rtrt_accel_name(rtrt_scene_accel(scene)));
    if (width) printf(", %d-wide %s", width, width == 8 ? "AVX2" : "SSE");
    printf(" (this build has:");
    for (int k = 0, n = 0; k < RTRT_ACCEL_COUNT; k++)
        if (rtrt_accel_available((rtrt_accel_kind)k)) printf("%s %s", n++ ? "," : "", rtrt_accel_name((rtrt_accel_kind)k));
    printf(")\n");
}

static int print_scene_json(const cli_options *o, const rtrt_scene *scene, const rtrt_scene_counts *c, rtrt_vec3 lo,
                            rtrt_vec3 hi, size_t bytes, size_t peak, double load_s)
{
    cJSON *j = cJSON_CreateObject(), *bounds = cJSON_CreateArray();
    int bad = !j;
    bad |= json_put(j, "file", cJSON_CreateString(o->input));
    bad |= json_put(j, "kind", cJSON_CreateString("scene"));
    /* one count per shape kind of the list, then the rest */
    const struct {
        const char *key;
        size_t n;
    } counts[] = {
#define COUNT_ROW_(KIND, name, plural, shading, params) {#plural, c->plural},
        RTRT_SHAPE_LIST(COUNT_ROW_, RTRT_SHAPE_NO_PARAMS_)
#undef COUNT_ROW_
        {"volumes", c->volumes}, {"materials", c->materials}, {"lights", c->lights},
        {"with_normals", c->with_normals}, {"with_uvs", c->with_uvs}};
    for (size_t k = 0; k < sizeof counts / sizeof counts[0]; k++) bad |= json_put(j, counts[k].key, json_u64(counts[k].n));
    bad |= json_push(bounds, vec3_item(lo.x, lo.y, lo.z));
    bad |= json_push(bounds, vec3_item(hi.x, hi.y, hi.z));
    bad |= json_put(j, "bounds", bounds);
    bad |= json_put(j, "memory_bytes", json_u64(bytes));
    bad |= json_put(j, "bytes_per_triangle", json_fixed(c->triangles ? (double)bytes / c->triangles : 0.0, 1));
    bad |= json_put(j, "peak_rss_bytes", json_u64(peak));
    bad |= json_put(j, "load_seconds", json_fixed(load_s, 3));
    double build_cpu_s, build_s = rtrt_scene_build_seconds(scene, &build_cpu_s);
    bad |= json_put(j, "build_ms", json_fixed(1e3 * build_s, 1));
    bad |= json_put(j, "build_cpu_ms", json_fixed(1e3 * build_cpu_s, 1));
    bad |= json_put(j, "volume_styles", styles_item(scene));
    bad |= json_put(j, "accel", cJSON_CreateString(rtrt_accel_name(rtrt_scene_accel(scene))));
    bad |= json_put(j, "bvh_width", json_u64((uint64_t)rtrt_scene_bvh_width(scene)));
    bad |= json_put(j, "accels_available", accels_item());
    return print_json(o, j, bad);
}

static const char *world_space_name(rtrt_world_space s)
{
    return s == RTRT_WORLD_RAS ? "RAS" : s == RTRT_WORLD_LPS ? "LPS" : "unknown";
}

/* The volume's true values and placement: value scale, voxel-to-world
 * matrix (4 rows), its world space and anatomical axes code, time steps. */
static int put_orientation(cJSON *j, const rtrt_volume *v)
{
    double m[16];
    float slope, inter;
    char axes[4];
    rtrt_world_space space = rtrt_volume_get_transform(v, m);
    rtrt_volume_value_scale(v, &slope, &inter);
    cJSON *mat = cJSON_CreateArray(), *scale = cJSON_CreateArray();
    int bad = !mat || !scale;
    for (int i = 0; i < 4 && !bad; i++) {
        cJSON *row = cJSON_CreateArray();
        bad |= !row;
        for (int k = 0; k < 4 && !bad; k++) bad |= json_push(row, json_sig(m[4 * i + k], 9));
        bad |= json_push(mat, row);
    }
    bad |= json_push(scale, json_sig(slope, 9));
    bad |= json_push(scale, json_sig(inter, 9));
    bad |= json_put(j, "value_scale", scale);
    bad |= json_put(j, "matrix", mat);
    bad |= json_put(j, "world_space", cJSON_CreateString(world_space_name(space)));
    bad |= json_put(j, "axes", cJSON_CreateString(rtrt_volume_axes_code(v, axes)));
    bad |= json_put(j, "steps", json_u64((uint64_t)rtrt_volume_steps(v)));
    return bad;
}

static void print_orientation(const rtrt_volume *v)
{
    double m[16];
    float slope, inter;
    char axes[4];
    rtrt_world_space space = rtrt_volume_get_transform(v, m);
    rtrt_volume_value_scale(v, &slope, &inter);
    printf("  true value = %g * stored %s %g; %d time step%s\n", slope, inter < 0 ? "-" : "+", inter < 0 ? -inter : inter,
           rtrt_volume_steps(v), rtrt_volume_steps(v) == 1 ? "" : "s");
    printf("  voxel-to-world (%s world, axes %s):\n", world_space_name(space), rtrt_volume_axes_code(v, axes));
    for (int i = 0; i < 4; i++) printf("    [%10.6g %10.6g %10.6g %10.6g]\n", m[4 * i], m[4 * i + 1], m[4 * i + 2], m[4 * i + 3]);
}

static int print_volume_json(const cli_options *o, const rtrt_scene *scene, const rtrt_volume *v, const rtrt_volume_desc *d,
                             float mn, float mx, size_t raw, size_t bytes, size_t peak, double load_s)
{
    cJSON *j = cJSON_CreateObject();
    int bad = !j;
    bad |= json_put(j, "file", cJSON_CreateString(o->input));
    bad |= json_put(j, "kind", cJSON_CreateString("volume"));
    bad |= json_put(j, "dims", cJSON_CreateIntArray(d->dims, 3));
    bad |= json_put(j, "type", cJSON_CreateString(rtrt_voxel_type_name(d->type)));
    bad |= json_put(j, "spacing", vec3_item(d->spacing[0], d->spacing[1], d->spacing[2]));
    bad |= json_put(j, "min", json_sig(mn, 6));
    bad |= json_put(j, "max", json_sig(mx, 6));
    bad |= json_put(j, "raw_bytes", json_u64(raw));
    bad |= json_put(j, "memory_bytes", json_u64(bytes));
    bad |= json_put(j, "peak_rss_bytes", json_u64(peak));
    bad |= json_put(j, "load_seconds", json_fixed(load_s, 3));
    bad |= json_put(j, "bricked", cJSON_CreateBool(!d->no_bricking));
    bad |= put_orientation(j, v);
    bad |= json_put(j, "volume_styles", styles_item(scene));
    bad |= json_put(j, "accel", cJSON_CreateString(rtrt_accel_name(rtrt_scene_accel(scene))));
    bad |= json_put(j, "bvh_width", json_u64((uint64_t)rtrt_scene_bvh_width(scene)));
    bad |= json_put(j, "accels_available", accels_item());
    return print_json(o, j, bad);
}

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
            rc = print_scene_json(&o, s.scene, &c, lo, hi, bytes, (size_t)ru.ru_maxrss * 1024, load_s);
        else {
            printf("%s: scene\n ", o.input);
            /* one count per shape kind of the list */
#define COUNT_TEXT_(KIND, name, plural, shading, params) printf(" %zu " #plural ",", c.plural);
            RTRT_SHAPE_LIST(COUNT_TEXT_, RTRT_SHAPE_NO_PARAMS_)
#undef COUNT_TEXT_
            printf(" %zu volumes\n  %zu triangles with vertex normals, %zu with UVs; %zu materials, %zu lights\n"
                   "  bounds %g,%g,%g .. %g,%g,%g\n  memory %.2f MB (primitives, BVH, volumes); loaded and built in %.2f s\n",
                   c.volumes, c.with_normals, c.with_uvs, c.materials, c.lights, lo.x, lo.y, lo.z, hi.x, hi.y, hi.z,
                   bytes / 1e6, load_s);
            print_accel(s.scene);
            print_styles(s.scene);
        }
        cli_setup_destroy(&s);
        return rc;
    }
    rtrt_volume_desc d;
    float mn, mx;
    size_t bytes;
    rtrt_volume_info(s.volume, &d, &mn, &mx, &bytes);
    size_t raw = (size_t)d.dims[0] * d.dims[1] * d.dims[2] * rtrt_voxel_type_size(d.type) * (size_t)d.steps;
    getrusage(RUSAGE_SELF, &ru);
    size_t peak = (size_t)ru.ru_maxrss * 1024; /* the whole process, file pages included */
    if (o.json)
        rc = print_volume_json(&o, s.scene, s.volume, &d, mn, mx, raw, bytes, peak, load_s);
    else {
        printf("%s: volume %dx%dx%d %s, spacing %g,%g,%g, values %g..%g\n  memory %.2f MB (%.3fx the %.2f MB of raw "
               "voxels; %s), peak resident %.2f MB while loading\n",
               o.input, d.dims[0], d.dims[1], d.dims[2], rtrt_voxel_type_name(d.type), d.spacing[0], d.spacing[1],
               d.spacing[2], mn, mx, bytes / 1e6, (double)bytes / raw, raw / 1e6,
               d.no_bricking ? "x-fastest" : "4x4x4 bricks", peak / 1e6);
        print_orientation(s.volume);
        print_accel(s.scene);
        print_styles(s.scene);
    }
    cli_setup_destroy(&s);
    return rc;
}
